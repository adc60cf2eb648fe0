//! Every scene against a golden image of its own.
//!
//! Each scene under `scenes/` (subfolders too) has a small golden,
//! `tests/golden/NAME_96x54_t1.png` (a scene in a subfolder `hard/x.ron` is
//! `hard_x_...`), and the seed one at 160x90 besides. Two tolerances, on
//! the same per-pixel error (the mean over RGB of the difference in levels):
//!
//! - on lavapipe, where renders are bit-identical from run to run, nearly
//!   exact: a mean under 0.05 levels and at most 0.2% of pixels more than
//!   2 levels off in any channel;
//! - on any other driver, the portable one: a mean under 1 level and a 99th
//!   percentile under 12, room for another driver's rounding along
//!   sphere-traced rays (an edge pixel may flip between two surfaces).
//!
//! `every_golden_catches_a_small_change` shows, for every scene, that the
//! tolerance in force fails on small deliberate changes (a quarter pixel of
//! camera motion, 3% less diffuse light, the light moved by 1% of its
//! distance, a penumbra a quarter narrower).
//!
//! To refresh the goldens after an intended change of look, render them
//! again and look at every one before committing:
//! `MARCHER_UPDATE_GOLDEN=1 cargo test --test it golden::`. A scene without a
//! golden fails until one is made this way.

use crate::common;
use marcher::render::FromScene;

use common::{diff, Tolerance};

use std::path::{Path, PathBuf};
use std::sync::Arc;

use marcher::render::params::Params;
use marcher::render::Frame;
use marcher::scene::types::EffectKind;
use marcher::scene::Scene;
use marcher::vulkan::Device;

const W: u32 = 96;
const H: u32 = 54;
const T: f32 = 1.0;

fn manifest() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// One golden: a scene file rendered at a size at time `T`.
struct Case {
    scene: PathBuf,
    width: u32,
    height: u32,
}

impl Case {
    /// `scenes/hard/x.ron` at 96x54 is `tests/golden/hard_x_96x54_t1.png`.
    fn golden(&self) -> PathBuf {
        let rel = self
            .scene
            .strip_prefix(manifest().join("scenes"))
            .unwrap()
            .with_extension("");
        let name = rel.to_string_lossy().replace(['/', '\\'], "_");
        manifest().join(format!(
            "tests/golden/{name}_{}x{}_t1.png",
            self.width, self.height
        ))
    }
}

fn cases() -> Vec<Case> {
    let mut v: Vec<Case> = common::scene_files()
        .into_iter()
        .map(|scene| Case {
            scene,
            width: W,
            height: H,
        })
        .collect();
    v.push(Case {
        scene: manifest().join("scenes/seed.ron"),
        width: 160,
        height: 90,
    });
    v
}

fn render_with(
    device: &Arc<Device>,
    scene: &Scene,
    w: u32,
    h: u32,
    change: impl FnMut(&mut Params),
) -> Frame {
    common::render_with(device, scene, w, h, T, change)
}

fn load(path: &Path) -> Scene {
    Scene::load(path).unwrap_or_else(|e| panic!("{e}"))
}

fn read_golden(case: &Case) -> image::RgbaImage {
    let path = case.golden();
    image::open(&path)
        .unwrap_or_else(|e| {
            panic!(
                "{}: no golden ({e}); make it with MARCHER_UPDATE_GOLDEN=1 cargo test --test \
                 it golden::, and look at it",
                path.display()
            )
        })
        .to_rgba8()
}

#[test]
fn every_scene_matches_its_golden() {
    let device = common::device();
    let tolerance = Tolerance::for_device(&device);
    let update = std::env::var_os("MARCHER_UPDATE_GOLDEN").is_some();
    let mut failed = Vec::new();
    for case in cases() {
        let scene = load(&case.scene);
        let frame = render_with(&device, &scene, case.width, case.height, |_| {});
        if update {
            marcher::output::write_png(&case.golden(), case.width, case.height, &frame.rgba, true)
                .unwrap();
        }
        let d = diff(&frame, &read_golden(&case));
        eprintln!("{}: {d:?}", case.golden().display());
        if !tolerance.holds(&d) {
            failed.push(format!(
                "{}: mean {:.3}, p99 {:.3}, {:.2}% of pixels off by more than 2 levels \
                 ({tolerance:?} tolerance)",
                case.golden().display(),
                d.mean,
                d.p99,
                100.0 * d.over2
            ));
        }
    }
    assert!(
        failed.is_empty(),
        "differs from the golden:\n{}",
        failed.join("\n")
    );
}

/// No golden without a scene (a renamed scene leaves none behind).
#[test]
fn every_golden_has_its_scene() {
    let wanted: Vec<PathBuf> = cases().iter().map(Case::golden).collect();
    for e in std::fs::read_dir(manifest().join("tests/golden")).unwrap() {
        let p = e.unwrap().path();
        assert!(
            wanted.contains(&p),
            "{}: a golden of no scene (remove it)",
            p.display()
        );
    }
}

/// Small deliberate changes, each of which the tolerance must catch.
type Change = (&'static str, Box<dyn Fn(&mut Params)>);

fn small_changes(scene: &Scene) -> Vec<Change> {
    let mut v: Vec<Change> = vec![
        (
            "the eye moved a quarter pixel sideways",
            Box::new(|p: &mut Params| {
                // A pixel spans 2 tan(fov/2) / width at unit distance; a
                // quarter of that at the eye's distance from the origin,
                // which the gallery's cameras look at or near.
                // (The eye in the world: the march is camera-relative.)
                let e: [f32; 3] = std::array::from_fn(|k| p.eye[k] + p.anchor[k]);
                let dist = (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt().max(1.0);
                let step = 0.25 * 2.0 * p.tan_half_fov / W as f32 * dist;
                for k in 0..3 {
                    p.eye[k] += p.right[k] * step;
                }
            }),
        ),
        (
            "3% less diffuse light",
            Box::new(|p: &mut Params| p.diffuse *= 0.97),
        ),
        (
            "the first light moved by 1% of its distance",
            Box::new(|p: &mut Params| {
                let directional = p.lights[0].directional > 0.5;
                let eye = p.eye;
                let l = &mut p.lights[0].position;
                if directional {
                    // Directional: turned by about half a degree.
                    let n = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2]).sqrt();
                    l[0] += 0.01 * n;
                } else {
                    let d = ((l[0] - eye[0]).powi(2)
                        + (l[1] - eye[1]).powi(2)
                        + (l[2] - eye[2]).powi(2))
                    .sqrt();
                    l[0] += 0.01 * d;
                }
            }),
        ),
    ];
    if Params::from_scene(scene, T).shadow_k > 0.0 {
        v.push((
            "a penumbra a quarter narrower (soft shadow k times 4/3)",
            Box::new(|p: &mut Params| p.shadow_k *= 4.0 / 3.0),
        ));
    }
    v
}

/// Guards the test above: for every scene, each small change fails the
/// tolerance in force.
#[test]
fn every_golden_catches_a_small_change() {
    let device = common::device();
    let tolerance = Tolerance::for_device(&device);
    let mut passed = Vec::new();
    for case in cases().iter().filter(|c| c.width == W) {
        let scene = load(&case.scene);
        let golden = read_golden(case);
        // A picture with no pixel lit by a light (an eye inside a solid, a
        // light enclosed by one: hard cases) cannot show a change of the
        // light; every other must.
        let dark = render_with(&device, &scene, W, H, |p| {
            for l in p.lights.iter_mut() {
                l.color = [0.0; 3];
            }
        });
        if tolerance.holds(&diff(&dark, &golden)) {
            eprintln!("{}: no pixel is lit by a light", case.scene.display());
            continue;
        }
        for (what, change) in small_changes(&scene) {
            let frame = render_with(&device, &scene, W, H, change);
            let d = diff(&frame, &golden);
            eprintln!("{} with {what}: {d:?}", case.scene.display());
            if tolerance.holds(&d) {
                passed.push(format!(
                    "{} with {what}: mean {:.3}, p99 {:.3}, {:.2}% over 2 levels",
                    case.scene.display(),
                    d.mean,
                    d.p99,
                    100.0 * d.over2
                ));
            }
        }
    }
    assert!(
        passed.is_empty(),
        "changes the {tolerance:?} tolerance let through:\n{}",
        passed.join("\n")
    );
}

/// The portable tolerance, looser, still fails on real changes to the
/// seed: moving the light by a tenth of a second of its swing, or turning
/// off shadows or glow.
#[test]
fn the_portable_tolerance_catches_real_changes() {
    let device = common::device();
    let case = Case {
        scene: manifest().join("scenes/seed.ron"),
        width: 160,
        height: 90,
    };
    let golden = read_golden(&case);
    let seed = Scene::seed();
    let later = Params::from_scene(&seed, T + 0.02);
    let cases: [(&str, Scene, Change); 3] = [
        (
            "light moved (t = 1.02)",
            seed.clone(),
            ("", Box::new(move |p: &mut Params| *p = later)),
        ),
        (
            "no shadows",
            seed.without_effect(EffectKind::Shadows),
            ("", Box::new(|_| {})),
        ),
        (
            "no glow",
            seed.without_effect(EffectKind::Glow),
            ("", Box::new(|_| {})),
        ),
    ];
    for (what, scene, (_, change)) in cases {
        let frame = render_with(&device, &scene, case.width, case.height, change);
        let d = diff(&frame, &golden);
        eprintln!("{what}: {d:?}");
        assert!(
            !Tolerance::Portable.holds(&d),
            "{what}: passed the portable tolerance ({d:?})"
        );
    }
}

/// Against the seed program's own frame (WebGL, t = 1, 640x360), kept in
/// the repository as test data. On lavapipe the mean difference is about
/// 1.1 levels of 255 and the 99th percentile about 26: the ground, light
/// and sponge faces agree to the level, and what differs is the halo's
/// brightest pixel at the silhouettes and the shading inside the cavities.
#[test]
fn close_to_the_seed_programs_own_frame() {
    let path = manifest().join("tests/data/seed-frame-t1.png");
    let seed = image::open(&path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgba8();
    let device = common::device();
    let frame = common::render(&device, &Scene::seed(), 640, 360, 1.0);
    let d = diff(&frame, &seed);
    eprintln!("against the seed's frame: {d:?}");
    assert!(
        d.mean <= 1.5 && d.p99 <= 32.0,
        "mean {:.3}, p99 {:.3} against the seed's frame",
        d.mean,
        d.p99
    );
}

/// Wrapping a scene's root in a transform that does nothing leaves its
/// picture as it was, glow included: a transform passes on its child's
/// glowing part, not the whole child (which made the seed's floor glow).
#[test]
fn an_identity_wrapper_changes_no_picture() {
    use marcher::scene::types::Node;
    let device = common::device();
    type Wrap = fn(Node) -> Node;
    let wrappers: [(&str, Wrap); 5] = [
        ("Translate by 0", |n| Node::Translate {
            by: [0.0; 3].into(),
            of: Box::new(n),
        }),
        ("Rotate by 0 degrees", |n| Node::Rotate {
            axis: [0.0, 1.0, 0.0],
            degrees: 0.0.into(),
            of: Box::new(n),
        }),
        ("Scale by 1", |n| Node::Scale {
            factor: 1.0.into(),
            of: Box::new(n),
        }),
        ("Round by 0", |n| Node::Round {
            radius: 0.0,
            of: Box::new(n),
        }),
        ("a Union of one", |n| Node::Union(vec![n])),
    ];
    for path in common::scene_files() {
        let scene = load(&path);
        let plain = render_with(&device, &scene, 96, 54, |_| {});
        for (what, wrap) in &wrappers {
            let mut wrapped = scene.clone();
            wrapped.file.root = wrap(scene.file.root.clone());
            let frame = render_with(&device, &wrapped, 96, 54, |_| {});
            let off = common::pixels_differing(&plain.rgba, &frame.rgba, 2);
            assert!(
                off == 0,
                "{}: {what} around the root changes {off} of {} pixels",
                path.display(),
                plain.rgba.len() / 4
            );
        }
    }
}
