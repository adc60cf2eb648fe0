//! `march.method: Fast` (rays cut to the top-level bounds) against plain
//! sphere tracing: the gallery's pictures within 2% of pixels (different
//! first steps land differently on a fractal's detail and in mirrors),
//! never more evaluations on any scene. The hard cases check it against
//! their truths (`tests/hard.rs`). The evaluations are the measure of work
//! here; times are `marcher profile`'s, never a test's.

mod common;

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
        let off =
            100.0 * common::pixels_differing(&plain.rgba, &fast.rgba, 8) as f64 / f64::from(W * H);
        let (p, f) = (mean_evals(&plain), mean_evals(&fast));
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        println!(
            "{name}: {off:.2}% of pixels off by more than 8 levels, evaluations {p:.1} -> {f:.1}"
        );
        let hard = path.components().any(|c| c.as_os_str() == "hard");
        report.push((name, off, p, f, hard));
    }
    common::assert_no_validation_errors(&device);
    for (name, off, p, f, hard) in &report {
        assert!(*hard || *off <= 2.0, "{name}: fast is {off:.2}% off plain");
        assert!(
            f <= &(p * 1.001),
            "{name}: fast took {f:.1} evaluations, plain {p:.1}"
        );
    }
    // The seed: its sky and the floor beside its sponges cost nothing.
    let (_, _, p, f, _) = report.iter().find(|r| r.0 == "seed").unwrap();
    assert!(
        f / p < 0.6,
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
