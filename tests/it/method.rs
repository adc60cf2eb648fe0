//! `march.method: Fast` (rays cut to the top-level bounds) and `Relaxed`
//! (over-relaxed steps too) against plain sphere tracing: the gallery's
//! pictures within 2% of pixels (different first steps land differently on
//! a fractal's detail and in mirrors), fast never with more evaluations on
//! any scene, relaxed never with more than 2% over fast's. The hard cases
//! check both against their truths (`tests/it/hard.rs`). The evaluations are
//! the measure of work here; times are `marcher profile`'s, never a test's.

use crate::common;

use marcher::render::Frame;
use marcher::scene::types::Method;
use marcher::scene::Scene;

const W: u32 = 96;
const H: u32 = 54;

fn with_method(scene: &Scene, method: Method) -> Scene {
    let mut s = scene.clone();
    s.file.march.method = method;
    s
}

fn mean_evals(f: &Frame) -> f64 {
    let e = f.evals.as_deref().unwrap();
    e.iter().map(|&x| f64::from(x)).sum::<f64>() / e.len() as f64
}

#[test]
fn the_fast_method_draws_the_plain_picture_with_fewer_evaluations() {
    let device = common::device();
    common::require_validation(&device);
    let mut report = Vec::new();
    for path in common::scene_files() {
        let scene = Scene::load(&path).unwrap();
        let plain = common::instrumented(&device, &with_method(&scene, Method::Plain), W, H);
        let fast = common::instrumented(&device, &with_method(&scene, Method::Fast), W, H);
        let relaxed = common::instrumented(&device, &with_method(&scene, Method::Relaxed), W, H);
        let off = |f: &Frame| {
            100.0 * common::pixels_differing(&plain.rgba, &f.rgba, 8) as f64 / f64::from(W * H)
        };
        let (p, f, r) = (mean_evals(&plain), mean_evals(&fast), mean_evals(&relaxed));
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let (off_fast, off_relaxed) = (off(&fast), off(&relaxed));
        println!(
            "{name}: {off_fast:.2}% of pixels off by more than 8 levels (relaxed {off_relaxed:.2}%), evaluations {p:.1} -> {f:.1} (relaxed {r:.1})"
        );
        let hard = path.components().any(|c| c.as_os_str() == "hard");
        report.push((name, off_fast, off_relaxed, p, f, r, hard));
    }
    common::assert_no_validation_errors(&device);
    for (name, off_fast, off_relaxed, p, f, r, hard) in &report {
        assert!(
            *hard || *off_fast <= 2.0,
            "{name}: fast is {off_fast:.2}% off plain"
        );
        assert!(
            *hard || *off_relaxed <= 2.0,
            "{name}: relaxed is {off_relaxed:.2}% off plain"
        );
        assert!(
            f <= &(p * 1.001),
            "{name}: fast took {f:.1} evaluations, plain {p:.1}"
        );
        // Relaxed steps are only taken where they save (overlap failures
        // cost one evaluation each, repaid by the longer steps around).
        assert!(
            r <= &(f * 1.02),
            "{name}: relaxed took {r:.1} evaluations, fast {f:.1}"
        );
    }
    // The seed: its sky and the floor beside its sponges cost nothing,
    // the floor's rays and normals (an exact plane, nothing else near)
    // next to nothing: at most a fifth of plain's evaluations (0.19).
    let (_, _, _, p, f, _, _) = report.iter().find(|r| r.0 == "seed").unwrap();
    assert!(
        f / p <= 0.2,
        "seed: {f:.1} evaluations against plain's {p:.1}"
    );
}

/// The grazing floor that plain sphere tracing cannot finish in its step
/// budget (`scenes/hard/warn/grazing.ron`): the fast method starts each
/// ray where it reaches the floor's half-space; a tenth as many run out
/// (the rays nearest the horizon, shaded as floor), none shown as sky.
#[test]
fn the_fast_method_settles_rays_grazing_a_floor() {
    let device = common::device();
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/hard/warn/grazing.ron");
    let scene = Scene::load(&path).unwrap();
    assert_eq!(scene.file.march.method, Method::Plain);
    let plain = common::instrumented(&device, &scene, W, H).tally;
    let fast = common::instrumented(&device, &with_method(&scene, Method::Fast), W, H).tally;
    let out = |t: &marcher::render::Tally| t.exhausted_hits + t.exhausted_misses;
    assert!(out(&plain) > W * H / 10, "plain: {plain:?}");
    assert!(
        out(&fast) * 10 <= out(&plain),
        "fast: {fast:?}, plain: {plain:?}"
    );
    assert_eq!(fast.exhausted_misses, 0, "fast: {fast:?}");
}

/// Shadow rays leaving the floor are not marched (`leavesHalfSpace` in
/// inc/bounds.glsl): on a floor alone the shadows cost the fast method no
/// evaluation at all, where plain sphere tracing creeps up from the floor
/// at every pixel. A low light, whose soft shadow the floor darkens itself
/// (k times the slope is below 1), comes out as plain sphere tracing's
/// with steps enough to reach the light (4000): the floor's share of the
/// penumbra is known without marching. (Plain with its 64 steps does not
/// get there: over half the pixels are off; printed.)
#[test]
fn shadow_rays_leaving_the_floor_cost_nothing() {
    let device = common::device();
    let floor = |shadows: &str, march: &str| {
        common::scene(&format!(
            "Scene(camera: LookAt(eye: (0, 1, 0), target: (0, 0.6, -4), fov: 70), \
             lights: [Point(position: Static((0, 0.2, -12)), intensity: 10)], \
             effects: [{shadows}], march: ({march}), \
             root: Plane(normal: (0, 1, 0), offset: 0))"
        ))
    };
    let soft = "Shadows(Soft(k: 32))";
    let fast = common::instrumented(&device, &floor(soft, "method: Fast"), W, H);
    let unshadowed = common::instrumented(&device, &floor("", "method: Fast"), W, H);
    let plain = common::instrumented(&device, &floor(soft, "method: Plain"), W, H);
    // Plain with steps enough to reach the light along the floor.
    let truth = floor(soft, "method: Plain, shadow_steps: 4000");
    let truth = common::instrumented(&device, &truth, W, H);
    let (f, u, p) = (
        mean_evals(&fast),
        mean_evals(&unshadowed),
        mean_evals(&plain),
    );
    assert_eq!(f, u, "fast with shadows {f:.2} evaluations, without {u:.2}");
    assert!(p > u + 3.0, "plain's shadows cost only {:.2}", p - u);
    // The floor darkens itself towards the horizon: the shadowed picture
    // is not the unshadowed one, and both methods agree.
    let darker = common::pixels_differing(&fast.rgba, &unshadowed.rgba, 8);
    assert!(darker > (W * H / 10) as usize, "{darker} pixels darkened");
    let off = common::pixels_differing(&fast.rgba, &truth.rgba, 8);
    let plain_off = common::pixels_differing(&plain.rgba, &truth.rgba, 8);
    println!("off the long march: fast {off} pixels, plain {plain_off}");
    assert!(
        off * 100 <= (W * H) as usize,
        "{off} pixels off the long march's"
    );
}

/// The gallery's moving scenes at several times: the regions the fast
/// method cuts rays to are the host's at each frame's time, so it draws
/// plain sphere tracing's picture as the shapes move, with fewer
/// evaluations.
#[test]
fn the_fast_method_follows_moving_shapes() {
    use marcher::render::{CompiledScene, FromScene, Params, Renderer, DEFAULT_WORKGROUP};
    let device = common::device();
    common::require_validation(&device);
    let at = |scene: &Scene, t: f32| {
        Renderer::new(
            &device,
            &CompiledScene::with(scene, true).unwrap(),
            [W, H],
            DEFAULT_WORKGROUP,
        )
        .unwrap()
        .frame_at(&Params::shutter(scene, t, None))
        .unwrap()
    };
    for name in ["bounce", "pendulums"] {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenes/{name}.ron"));
        let scene = Scene::load(&path).unwrap();
        for t in [0.0, 0.45, 1.7, 3.1] {
            let plain = at(&with_method(&scene, Method::Plain), t);
            let fast = at(&with_method(&scene, Method::Fast), t);
            let off = 100.0 * common::pixels_differing(&plain.rgba, &fast.rgba, 8) as f64
                / f64::from(W * H);
            let (p, f) = (mean_evals(&plain), mean_evals(&fast));
            println!("{name} at t = {t}: {off:.2}% off plain, evaluations {p:.1} -> {f:.1}");
            assert!(off <= 2.0, "{name} at t = {t}: fast is {off:.2}% off plain");
            assert!(
                f <= p * 1.001,
                "{name} at t = {t}: fast {f:.1}, plain {p:.1}"
            );
        }
    }
    common::assert_no_validation_errors(&device);
}

/// On a floor with nothing else near, a camera ray of the fast method is
/// one evaluation (it starts just under the hit tolerance above the exact
/// plane) and its normal none (the plane's own): with the composite's one
/// look-up of the material, two a pixel. Plain sphere tracing creeps down
/// to the same floor, and the pictures agree.
#[test]
fn a_floor_alone_costs_two_evaluations_a_pixel() {
    let device = common::device();
    let text = |method: &str| {
        format!(
            "Scene(camera: LookAt(eye: (0, 2, 0), target: (0, 0, -6), fov: 80), \
             background: (0, 1, 0), \
             materials: {{ \"floor\": (color: (1, 0, 0)), \"ball\": (color: (0, 0, 1)) }}, \
             march: (method: {method}), \
             root: Union([Material(name: \"floor\", of: Plane(normal: (0, 1, 0), offset: 0)), \
                          Material(name: \"ball\", of: Translate(by: (0, 1, -6), of: Sphere(radius: 1)))]))"
        )
    };
    let fast = common::instrumented(&device, &common::scene(&text("Fast")), W, H);
    let plain = common::instrumented(&device, &common::scene(&text("Plain")), W, H);
    let evals = fast.evals.as_deref().unwrap();
    let floor: Vec<usize> = fast
        .rgba
        .chunks(4)
        .enumerate()
        .filter(|(_, p)| p[0] > 100 && p[1] < 50 && p[2] < 50)
        .map(|(i, _)| i)
        .collect();
    assert!(
        floor.len() > (W * H / 3) as usize,
        "{} floor pixels",
        floor.len()
    );
    let two = floor.iter().filter(|&&i| evals[i] == 2).count();
    // All but the floor around the ball, where its box is near.
    assert!(
        two * 10 >= floor.len() * 9,
        "{two} of {} floor pixels at two evaluations",
        floor.len()
    );
    let (f, p) = (mean_evals(&fast), mean_evals(&plain));
    assert!(f * 3.0 < p, "fast {f:.1}, plain {p:.1}");
    let off = common::pixels_differing(&plain.rgba, &fast.rgba, 2);
    assert!(off * 500 <= (W * H) as usize, "{off} pixels off plain's");
}

/// A tilted floor far from the origin: float32's rounding of the floor's
/// region (its normal and offset from a translation of 5e4) puts it
/// millimetres from the plane the shaders evaluate from the eye, more than
/// a hit tolerance. Without the region's slack the fast method started
/// rays under the floor (2% of pixels off plain's, a checker in holes) and
/// sorted tiles by the wrong plane; with it, the fast picture is plain's.
#[test]
fn a_tilted_floor_far_from_the_origin_draws_as_plain() {
    let device = common::device();
    let text = |method: &str| {
        format!(
            "Scene(camera: LookAt(eye: (12345.6, 54323.7, 33338.3), target: (12345.6, 54321.7, 33328.3), fov: 70), \
             lights: [Directional(direction: (0.3, -1, 0.2))], \
             materials: {{ \"floor\": (color: (0.8, 0.8, 0.8), texture: Checker(other: (0.2, 0.2, 0.3), scale: 0.5)), \
                          \"ball\": (color: (0.9, 0.3, 0.2)) }}, \
             effects: [Shadows(Soft(k: 16))], march: (method: {method}, max_steps: 400), \
             root: Translate(by: (12345.6, 54321.7, 33333.3), of: Union([ \
                 Material(name: \"floor\", of: Plane(normal: (0.3, 1, 0.2), offset: 0)), \
                 Material(name: \"ball\", of: Translate(by: (0, 1, -5), of: Sphere(radius: 1)))])))"
        )
    };
    let fast = common::instrumented(&device, &common::scene(&text("Fast")), W, H);
    let plain = common::instrumented(&device, &common::scene(&text("Plain")), W, H);
    let off = common::pixels_differing(&plain.rgba, &fast.rgba, 8);
    assert!(
        off * 500 <= (W * H) as usize,
        "{off} of {} pixels off plain's",
        W * H
    );
    assert!(mean_evals(&fast) < mean_evals(&plain));
}
