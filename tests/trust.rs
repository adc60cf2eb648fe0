//! What makes a picture less than trustworthy is counted on the GPU and
//! said: rays that ran out of steps (shaded as hits next to a surface,
//! shown as background otherwise) and NaN or infinite pixels, in `Frame`'s
//! tally, `render`'s warnings and `profile`'s report.

mod common;

use std::process::Command;

use marcher::render::{CompiledScene, Params, Renderer, Tally, DEFAULT_WORKGROUP};
use marcher::scene::Scene;

fn tally(scene: &Scene, w: u32, h: u32) -> (Tally, Vec<u8>) {
    let device = common::device();
    let mut r = Renderer::new(
        &device,
        &CompiledScene::new(scene).unwrap(),
        [w, h],
        DEFAULT_WORKGROUP,
    )
    .unwrap();
    let f = r.frame(&Params::from_scene(scene, 1.0)).unwrap();
    common::assert_no_validation_errors(&device);
    (f.tally, f.rgba)
}

/// One step a ray: every ray that does not start on the sphere runs out of
/// steps far from it, so the count is exactly the pixels.
#[test]
fn every_exhausted_ray_is_counted() {
    let scene = common::scene(
        "Scene(camera: LookAt(eye: (0, 0, 8), target: (0, 0, 0), fov: 60), \
         march: (max_steps: 1), root: Sphere(radius: 1))",
    );
    let (t, _) = tally(&scene, 40, 30);
    assert_eq!(
        t,
        Tally {
            exhausted_misses: 40 * 30,
            exhausted_hits: 0,
            nonfinite_pixels: 0
        }
    );
    // With the steps it needs, none.
    let enough = common::scene(
        "Scene(camera: LookAt(eye: (0, 0, 8), target: (0, 0, 0), fov: 60), \
         march: (max_steps: 200), root: Sphere(radius: 1))",
    );
    assert_eq!(tally(&enough, 40, 30).0, Tally::default());
}

/// A floor seen close to grazing, with too few steps: rays creep along it
/// and run out next to it. Those are shaded as floor (not sky) and counted
/// apart; with enough steps the same pixels hit outright.
#[test]
fn rays_out_of_steps_next_to_a_surface_are_shaded_as_hits() {
    let text = |steps: u32| {
        format!(
            "Scene(camera: LookAt(eye: (0, 0.05, 0), target: (0, 0.02, -10), fov: 60), \
             background: (0, 0, 1), materials: {{ \"floor\": (color: (1, 0, 0)) }}, \
             march: (max_steps: {steps}, max_distance: 30, hit_epsilon: 0.0005), \
             root: Material(name: \"floor\", of: Plane(normal: (0, 1, 0), offset: 0)))"
        )
    };
    let (w, h) = (48, 32);
    let (few, few_rgba) = tally(&common::scene(&text(24)), w, h);
    let (many, many_rgba) = tally(&common::scene(&text(2000)), w, h);
    assert!(few.exhausted_hits > 20, "{few:?}");
    assert_eq!(many, Tally::default(), "{many:?}");
    // Sky is blue, floor red. Every pixel that is floor when converged is
    // floor with too few steps too, or counted as an exhausted miss: none
    // goes wrong unsaid. And no more floor than converged but for the two
    // rows at the horizon, where a ray passes within two pixel widths of
    // the floor without meeting it before its length.
    let floor = |rgba: &[u8]| rgba.chunks(4).filter(|p| p[0] > p[2]).count();
    let (a, b) = (floor(&few_rgba), floor(&many_rgba));
    assert!(
        b <= a + few.exhausted_misses as usize && a <= b + 2 * w as usize,
        "{a} floor pixels with too few steps and {few:?}, {b} converged"
    );
    assert!(a >= few.exhausted_hits as usize);
}

/// `render` says so, in one line each, with the numbers; a clean frame
/// says nothing.
#[test]
fn render_warns_about_exhausted_rays_and_nonfinite_pixels() {
    let dir = tempfile::tempdir().unwrap();
    let run = |text: &str| {
        let scene = dir.path().join("s.ron");
        std::fs::write(&scene, text).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
            .args(["render", scene.to_str().unwrap(), "-o"])
            .arg(dir.path().join("o.png"))
            .args(["--width", "40", "--height", "30", "--force"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let err = run(
        "Scene(camera: LookAt(eye: (0, 0, 8), target: (0, 0, 0), fov: 60), \
                   march: (max_steps: 1), root: Sphere(radius: 1))",
    );
    assert!(
        err.contains("warning: 1200 rays (100.00% of pixels) ran out of steps"),
        "{err}"
    );
    let err = run(
        "Scene(lights: [Point(position: Static((0, 5, 5)), intensity: 3e38), \
         Point(position: Static((0, 5, 5)), intensity: 3e38)], root: Sphere(radius: 2))",
    );
    assert!(err.contains("came out NaN or infinite"), "{err}");
    let err = run("Scene(root: Sphere(radius: 1))");
    assert!(!err.contains("warning"), "{err}");
}

/// `profile` reports the shares.
#[test]
fn profile_reports_the_shares() {
    let o = Command::new(env!("CARGO_BIN_EXE_marcher"))
        .args([
            "profile", "--width", "32", "--height", "18", "--frames", "1", "--warmup", "0",
        ])
        .output()
        .unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        out.contains("rays out of steps: ") && out.contains("NaN or infinite: 0.00%"),
        "{out}"
    );
}
