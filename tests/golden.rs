//! The seed scene against a golden image.
//!
//! Tolerances were set on lavapipe (Mesa 22.3, LLVM 15, 2 cores), where the
//! render is bit-identical from run to run. They leave room for another
//! driver's rounding along sphere-traced rays (an edge pixel may flip between
//! sponge and ground) while failing on any change to geometry, lighting or
//! colour: moving the light by a tenth of a second of its swing, or turning
//! off shadows or glow, each exceeds them (see `tolerances_catch_changes`).
//!
//! To refresh the golden after an intended change of look:
//! `MARCHER_UPDATE_GOLDEN=1 cargo test --test golden`, then look at it.

mod common;

use marcher::render::Frame;
use marcher::scene::Scene;

const GOLDEN: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/golden/seed_160x90_t1.png"
);
const W: u32 = 160;
const H: u32 = 90;
/// Mean per-pixel difference (mean over RGB, 0..255).
const MEAN_TOLERANCE: f32 = 1.0;
/// 99th percentile of the per-pixel difference.
const P99_TOLERANCE: f32 = 12.0;

struct Diff {
    mean: f32,
    p99: f32,
}

fn diff(frame: &Frame, golden: &image::RgbaImage) -> Diff {
    assert_eq!((frame.width, frame.height), golden.dimensions());
    let rgb = |p: &[u8]| [p[0], p[1], p[2]];
    let (mean, p99) = common::mean_and_p99(
        frame.rgba.chunks(4).map(rgb),
        golden.as_raw().chunks(4).map(rgb),
    );
    Diff { mean, p99 }
}

fn within(d: &Diff) -> bool {
    d.mean <= MEAN_TOLERANCE && d.p99 <= P99_TOLERANCE
}

#[test]
fn seed_matches_golden() {
    let device = common::device();
    let frame = common::render(&device, &Scene::seed(), W, H, 1.0);
    if std::env::var_os("MARCHER_UPDATE_GOLDEN").is_some() {
        marcher::output::write_png(GOLDEN.as_ref(), W, H, &frame.rgba, true).unwrap();
    }
    let golden = image::open(GOLDEN)
        .expect("tests/golden/seed_160x90_t1.png")
        .to_rgba8();
    let d = diff(&frame, &golden);
    assert!(
        within(&d),
        "seed render differs from the golden: mean {:.3} (tolerance {MEAN_TOLERANCE}), \
         p99 {:.3} (tolerance {P99_TOLERANCE})",
        d.mean,
        d.p99
    );
}

/// The tolerances are tight enough to notice real changes.
#[test]
fn tolerances_catch_changes() {
    let device = common::device();
    let golden = image::open(GOLDEN).unwrap().to_rgba8();
    let no_shadows = Scene::seed().without_effect("Shadows");
    let no_glow = Scene::seed().without_effect("Glow");
    let cases = [
        ("light moved (t = 1.02)", Scene::seed(), 1.02),
        ("no shadows", no_shadows, 1.0),
        ("no glow", no_glow, 1.0),
    ];
    for (what, scene, t) in cases {
        let frame = common::render(&device, &scene, W, H, t);
        let d = diff(&frame, &golden);
        eprintln!("{what}: mean {:.3}, p99 {:.3}", d.mean, d.p99);
        assert!(
            !within(&d),
            "{what}: passed the golden tolerances (mean {:.3}, p99 {:.3})",
            d.mean,
            d.p99
        );
    }
}

/// Against the seed program's own frame (WebGL, t = 1, 640x360), which CI
/// has beside the checkout in `shared/`. On lavapipe the mean difference is
/// about 1.1 levels of 255 and the 99th percentile about 26: the ground,
/// light and sponge faces agree to the level, and what differs is the halo's
/// brightest pixel at the silhouettes and the shading inside the cavities.
#[test]
fn close_to_the_seed_programs_own_frame() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../shared/seed-frame-t1.png");
    let Ok(seed) = image::open(path) else {
        eprintln!("skipped: {path} is not here");
        return;
    };
    let seed = seed.to_rgba8();
    let device = common::device();
    let frame = common::render(&device, &Scene::seed(), 640, 360, 1.0);
    let d = diff(&frame, &seed);
    eprintln!(
        "against the seed's frame: mean {:.3}, p99 {:.3}",
        d.mean, d.p99
    );
    assert!(
        d.mean <= 1.5 && d.p99 <= 32.0,
        "mean {:.3}, p99 {:.3} against the seed's frame",
        d.mean,
        d.p99
    );
}
