//! What makes a picture less than trustworthy is counted on the GPU and
//! said: rays that ran out of steps (shaded as hits next to a surface,
//! shown as background otherwise) and NaN or infinite pixels, in `Frame`'s
//! tally, `render`'s warnings and `profile`'s report.

use crate::common;
use marcher::render::FromScene;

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
         march: (method: Plain, max_steps: 1), root: Sphere(radius: 1))",
    );
    let (t, _) = tally(&scene, 40, 30);
    assert_eq!(
        t,
        Tally {
            exhausted_misses: 40 * 30,
            ..Tally::default()
        }
    );
    // With the steps it needs, none.
    let enough = common::scene(
        "Scene(camera: LookAt(eye: (0, 0, 8), target: (0, 0, 0), fov: 60), \
         march: (method: Plain, max_steps: 200), root: Sphere(radius: 1))",
    );
    assert_eq!(tally(&enough, 40, 30).0, Tally::default());
}

/// A floor seen close to grazing, with too few steps: plain sphere
/// tracing's rays creep along it and run out next to it. Those are shaded
/// as floor (not sky) and counted apart; with enough steps the same pixels
/// hit outright. The fast method starts each ray just above the plane, an
/// exact distance where nothing else is near, and finds the same floor with
/// the few steps.
#[test]
fn rays_out_of_steps_next_to_a_surface_are_shaded_as_hits() {
    let with = |method: &str, steps: u32| {
        format!(
            "Scene(camera: LookAt(eye: (0, 0.05, 0), target: (0, 0.02, -10), fov: 60), \
             background: (0, 0, 1), materials: {{ \"floor\": (color: (1, 0, 0)) }}, \
             march: (method: {method}, max_steps: {steps}, max_distance: 30, hit_epsilon: 0.0005), \
             root: Material(name: \"floor\", of: Plane(normal: (0, 1, 0), offset: 0)))"
        )
    };
    let text = |steps: u32| with("Plain", steps);
    let (w, h) = (48, 32);
    let (few, few_rgba) = tally(&common::scene(&text(24)), w, h);
    let (many, many_rgba) = tally(&common::scene(&text(2000)), w, h);
    let (fast, fast_rgba) = tally(&common::scene(&with("Fast", 24)), w, h);
    assert_eq!(fast, Tally::default(), "{fast:?}");
    let red = |rgba: &[u8]| rgba.chunks(4).filter(|p| p[0] > p[2]).count();
    assert_eq!(
        red(&fast_rgba),
        red(&many_rgba),
        "the fast method's floor, 24 steps"
    );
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
fn render_warns_about_exhausted_rays_nonfinite_pixels_and_epsilons_out_of_scale() {
    let dir = tempfile::tempdir().unwrap();
    let render = |text: &str| {
        let scene = dir.path().join("s.ron");
        std::fs::write(&scene, text).unwrap();
        Command::new(env!("CARGO_BIN_EXE_marcher"))
            .args(["render", scene.to_str().unwrap(), "-o"])
            .arg(dir.path().join("o.png"))
            .args(["--width", "40", "--height", "30", "--force"])
            .output()
            .unwrap()
    };
    let run = |text: &str| {
        let o = render(text);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let err = run(
        "Scene(camera: LookAt(eye: (0, 0, 8), target: (0, 0, 0), fov: 60), \
                   march: (method: Plain, max_steps: 1), root: Sphere(radius: 1))",
    );
    assert!(
        err.contains("warning: 1200 rays (100.00% of pixels) ran out of steps"),
        "{err}"
    );
    // Lights whose sum overflows float once rendered NaN pixels, warned
    // of; they are refused now (`gallery::an_infinite_pixel_is_caught`
    // holds the count of non-finite pixels, and the warning's words are
    // `Tally::warnings`').
    let o = render(
        "Scene(lights: [Point(position: Static((0, 5, 5)), intensity: 3e38), \
         Point(position: Static((0, 5, 5)), intensity: 3e38)], root: Sphere(radius: 2))",
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("the brightest a light may be"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // Epsilons out of scale: below float32's spacing where the scene is
    // (1e-9 at 9 units, where the spacing is 1e-6), and larger than the
    // whole scene (every ray hits where it starts).
    let err = run("Scene(march: (hit_epsilon: 1e-9), root: Sphere(radius: 1))");
    assert!(
        err.contains("warning: the hit epsilon 0.000000001 is below float32's spacing"),
        "{err}"
    );
    let err = run(
        "Scene(camera: LookAt(eye: (0, 0, 0.0008), target: (0, 0, 0), fov: 60), \
         march: (hit_epsilon: 0.001, max_distance: 0.01), root: Sphere(radius: 0.0001))",
    );
    assert!(
        err.contains("warning: 1200 rays (100.00% of pixels) hit where they started"),
        "{err}"
    );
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

fn mean_difference(a: &[u8], b: &[u8]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| f64::from(x.abs_diff(*y)))
        .sum::<f64>()
        / a.len() as f64
}

/// A point light 1e20 away (whose squared distance overflows float32)
/// lights as the directional light it approximates; it used to light
/// nothing.
#[test]
fn a_far_point_light_lights_as_the_directional_light_it_approximates() {
    // The hard case in scenes/, and the same with its light replaced.
    let far_text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/hard/far_light.ron"),
    )
    .unwrap();
    let far_light = "Point(position: Static((1e20, 2e20, 1e20)))";
    assert!(far_text.contains(far_light));
    let text = |light: &str| far_text.replace(far_light, light);
    let (w, h) = (64, 36);
    let (far, far_rgba) = tally(&common::scene(&far_text), w, h);
    let (_, sun_rgba) = tally(
        &common::scene(&text("Directional(direction: Static((-1, -2, -1)))")),
        w,
        h,
    );
    assert_eq!(far.nonfinite_pixels, 0);
    let d = mean_difference(&far_rgba, &sun_rgba);
    assert!(d < 0.5, "mean difference {d} levels");
    // And it is lit at all: brighter than ambient alone.
    let (_, dark) = tally(
        &common::scene(&text("Point(position: Static((0, -50, 0)), intensity: 0)")),
        w,
        h,
    );
    assert!(mean_difference(&far_rgba, &dark) > 10.0);
}

/// A distance flat around the surface (a zero gradient) gives the normal
/// facing the ray, not NaN.
#[test]
fn a_zero_gradient_gives_a_defined_normal() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("flat.glsl"),
        "float sdf(vec3 p) {\n    float d = length(p) - 1.0;\n    return d > 0.01 ? d : 0.0;\n}\n",
    )
    .unwrap();
    let scene = Scene::from_source(
        "Scene(camera: LookAt(eye: (0, 0, 4), target: (0, 0, 0), fov: 60), \
         root: Glsl(file: \"flat.glsl\", lipschitz: 1))",
        &dir.path().join("s.ron"),
    )
    .unwrap();
    let (t, rgba) = tally(&scene, 32, 32);
    assert_eq!(t.nonfinite_pixels, 0, "{t:?}");
    // The middle of the ball faces the eye: lit, not background.
    let mid = (16 * 32 + 16) * 4;
    assert!(rgba[mid] > 60, "{:?}", &rgba[mid..mid + 4]);
}

/// A `Glsl` node that is NaN in a slab: no surface there, whichever side
/// of a union it is on (its material paints nothing else), and counted.
#[test]
fn a_nan_distance_is_no_surface_and_is_counted() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("slab.glsl"),
        "float sdf(vec3 p) {\n    if (abs(p.y - 0.5) < 0.2) {\n        return log(-1.0 - abs(p.x));\n    }\n    \
         return length(p - vec3(0.0, 0.5, 0.0)) - 0.8;\n}\n",
    )
    .unwrap();
    let scene = |first: &str, second: &str| {
        Scene::from_source(
            &format!(
                "Scene(camera: LookAt(eye: (0, 1.5, 4), target: (0, 0.3, 0), fov: 60), \
                 materials: {{ \"red\": (color: (1, 0, 0)), \"blue\": (color: (0, 0, 1)) }}, \
                 root: Union([{first}, {second}]))"
            ),
            &dir.path().join("s.ron"),
        )
        .unwrap()
    };
    let ball = "Material(name: \"red\", of: Glsl(file: \"slab.glsl\", lipschitz: 1))";
    let floor = "Material(name: \"blue\", of: Plane(normal: (0, 1, 0), offset: -0.5))";
    let (a, a_rgba) = tally(&scene(ball, floor), 64, 36);
    let (b, b_rgba) = tally(&scene(floor, ball), 64, 36);
    assert!(a.nonfinite_distances > 0, "{a:?}");
    assert_eq!(a.nonfinite_pixels + b.nonfinite_pixels, 0);
    assert_eq!(
        common::pixels_differing(&a_rgba, &b_rgba, 2),
        0,
        "the union's order changed the picture"
    );
}

/// The seed moved far from the origin (geometry, camera and light by D on
/// every axis) renders as the seed at the origin: the march is relative
/// to the eye, so float32's spacing far away (0.008 at 1e5, 1 at 1e7)
/// never enters. Before anything was done, at 1e5 shadow rays started
/// inside the surfaces they left: 52% of pixels off by more than 32
/// levels, ambient light only; with only the spacing floors, 1e5 held to
/// a mean of 1.2 levels and 1e6 did not.
#[test]
fn the_seed_far_from_the_origin_renders_as_at_the_origin() {
    let moved = |d: f32| {
        let text = marcher::scene::SEED_SOURCE
            .replace(
                "camera: Orbit(target: (0, 0, 0)",
                &format!("camera: Orbit(target: ({d}, {d}, {d})"),
            )
            .replace(
                "centre: (0, 10, 0)",
                &format!("centre: ({d}, {}, {d})", d + 10.0),
            )
            .replace(
                "    root: Union([",
                &format!("    root: Translate(by: ({d}, {d}, {d}), of: Union(["),
            )
            .replace("\n    ]),\n)", "\n    ])),\n)");
        assert!(text.contains("Translate"), "the seed's text changed");
        common::scene(&text)
    };
    let device = common::device();
    let (w, h) = (160, 90);
    let origin = common::render(&device, &Scene::seed(), w, h, 1.0);
    // The hard case in scenes/ is the seed so moved.
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/hard/far_1e5.ron");
    let case = Scene::load(&file).unwrap();
    assert_eq!(
        case.file,
        moved(1e5).file,
        "{} is not the seed moved by 1e5",
        file.display()
    );
    // Camera-relative (scene::frame): as at the origin to 1e7, where the
    // scene file's own float32 numbers still place everything exactly
    // (measured: mean 0.000 levels at each). At 1e8 they cannot: the
    // light's centre, 1e8 + 10, is read as 1e8 + 8.
    for d in [1e4, 1e5, 1e6, 1e7] {
        let far = common::render(&device, &moved(d), w, h, 1.0);
        let mean = mean_difference(&origin.rgba, &far.rgba);
        assert!(mean < 0.1, "at {d}: mean difference {mean:.2} levels");
        assert_eq!(far.tally.nonfinite_pixels, 0);
    }
}
