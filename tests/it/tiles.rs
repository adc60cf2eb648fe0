//! The workgroup tiles no camera ray of which comes near the scene's
//! regions (`render::tiles`) go to the background pass alone. Whatever the
//! scene, the size, the workgroup or the part of a poster, the frame is the
//! one every tile marched gives, byte for byte, with the same evaluation
//! counts and depths; and there are such tiles (the seed's sky), so that
//! the comparison is not between two frames that marched everything.

use crate::common;
use marcher::render::FromScene;

use marcher::render::tiles::Sorting;
use marcher::render::{CompiledScene, Frame, Params, Renderer, DEFAULT_WORKGROUP};
use marcher::scene::types::Effect;
use marcher::scene::Scene;

/// The frame with the tiles sorted and with every tile marched, and how
/// many tiles were empty in the first.
fn both(
    scene: &Scene,
    size: [u32; 2],
    workgroup: [u32; 2],
    params: &Params,
) -> (Frame, Frame, u32) {
    both_at(scene, size, workgroup, std::slice::from_ref(params))
}

/// `both`, with a block for each of motion blur's times.
fn both_at(
    scene: &Scene,
    size: [u32; 2],
    workgroup: [u32; 2],
    params: &[Params],
) -> (Frame, Frame, u32) {
    let device = common::device();
    let sorted = CompiledScene::with(scene, true).unwrap();
    let mut all = sorted.clone();
    all.sorting = Sorting::default();
    let mut r = Renderer::new(&device, &sorted, size, workgroup).unwrap();
    let a = r.frame_at(params).unwrap();
    let empty = r.empty_tiles();
    let b = Renderer::new(&device, &all, size, workgroup)
        .unwrap()
        .frame_at(params)
        .unwrap();
    (a, b, empty)
}

fn assert_same(what: &str, a: &Frame, b: &Frame) {
    let off = common::pixels_differing(&a.rgba, &b.rgba, 0);
    assert_eq!(
        off, 0,
        "{what}: {off} pixels differ from every tile marched"
    );
    assert_eq!(a.evals, b.evals, "{what}: evaluation counts differ");
    assert_eq!(a.depth, b.depth, "{what}: depths differ");
    assert_eq!(a.tally, b.tally, "{what}: tallies differ");
}

#[test]
fn every_scene_draws_the_same_with_its_empty_tiles_left_to_the_background() {
    let device = common::device();
    common::require_validation(&device);
    let mut seen = Vec::new();
    for path in common::scene_files() {
        let scene = Scene::load(&path).unwrap();
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let params = Params::from_scene(&scene, 1.0);
        let (a, b, empty) = both(&scene, [160, 90], DEFAULT_WORKGROUP, &params);
        assert_same(&name, &a, &b);
        seen.push((name, empty));
    }
    common::assert_no_validation_errors(&device);
    println!("empty tiles of 240: {seen:?}");
    let empty: u32 = seen.iter().map(|(_, e)| e).sum();
    assert!(empty >= 240, "few scenes left tiles empty: {seen:?}");
    // The eye inside a solid sees it everywhere.
    let inside = seen.iter().find(|(n, _)| n == "camera_inside").unwrap().1;
    assert_eq!(inside, 0, "{seen:?}");
}

/// The moving gallery scenes at several times: the tiles are sorted by the
/// regions where the shapes are at each frame's time.
#[test]
fn moving_scenes_draw_the_same_at_every_time() {
    let device = common::device();
    common::require_validation(&device);
    for name in ["bounce", "pendulums"] {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenes/{name}.ron"));
        let scene = Scene::load(&path).unwrap();
        for t in [0.0, 0.45, 1.7, 3.1] {
            let params = Params::from_scene(&scene, t);
            let (a, b, empty) = both(&scene, [160, 90], DEFAULT_WORKGROUP, &params);
            assert_same(&format!("{name} at t = {t}"), &a, &b);
            println!("{name} at t = {t}: {empty} empty tiles");
        }
    }
    common::assert_no_validation_errors(&device);
}

/// Motion blur's times sorted at once: each tile as the most any time
/// needs, the shapes and the camera moving over the shutter.
#[test]
fn blurred_frames_draw_the_same_with_their_tiles_sorted_over_the_shutter() {
    let device = common::device();
    common::require_validation(&device);
    let blur = |name: &str, shutter: f32| {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenes/{name}.ron"));
        let mut s = Scene::load(&path).unwrap();
        s.file.effects.push(Effect::MotionBlur {
            shutter,
            samples: 3,
        });
        s
    };
    // The ball falls and the seed's camera turns a quarter radian.
    for (scene, t) in [(blur("bounce", 0.3), 0.9), (blur("seed", 0.5), 1.0)] {
        let params = Params::shutter(&scene, t, None);
        assert_eq!(params.len(), 3);
        let (a, b, empty) = both_at(&scene, [160, 90], DEFAULT_WORKGROUP, &params);
        assert_same(
            &format!("{} blurred at t = {t}", scene.path.display()),
            &a,
            &b,
        );
        assert!(empty > 0, "no tile was left to the background");
    }
    common::assert_no_validation_errors(&device);
}

#[test]
fn tiles_that_see_only_the_floor_draw_the_same_without_the_boxes_members() {
    // Shapes standing on the floor and just above it, seen low and close
    // (floor hits next to them, rays grazing past them); a twisted column,
    // whose distance is divided by its stretch and may fall below its
    // box's, is kept in the floor tiles' code. And the seed relaxed, whose
    // relaxed steps are held back by the glow's distance (kept whole).
    let low = common::scene(
        "Scene(
            camera: Orbit(target: (0, 0.3, 0), distance: 4, pitch: 0.12, speed: 0.3, fov: 70),
            lights: [Point(position: Static((3, 5, 2)))],
            effects: [Shadows(Soft(k: 16))],
            march: (max_steps: 200, shadow_steps: 128),
            root: Union([
                Plane(normal: (0, 1, 0), offset: 0),
                Translate(by: (0, 0.5, 0), of: Box(size: (0.5, 0.5, 0.5))),
                Translate(by: (1.3, 0.305, 0.4), of: Sphere(radius: 0.3)),
                Translate(by: (-1.2, 0.204, 0.6), of: RoundBox(size: (0.3, 0.2, 0.3), radius: 0.05)),
                Translate(by: (-0.6, 0.8, -1.2), of: Twist(rate: 120, of: Box(size: (0.2, 0.8, 0.2)))),
            ]),
        )",
    );
    let mut relaxed = Scene::seed();
    relaxed.file.march.method = marcher::scene::types::Method::Relaxed;
    for (what, scene, left_out) in [("low", &low, 3), ("relaxed seed", &relaxed, 1)] {
        assert_eq!(
            marcher::scene::regions::left_out_of_half_space_tiles(&scene.file).len(),
            left_out,
            "{what}"
        );
        for t in [0.0, 1.0, 2.5] {
            let params = Params::from_scene(scene, t);
            let (a, b, _) = both(scene, [160, 90], DEFAULT_WORKGROUP, &params);
            assert_same(&format!("{what} at t = {t}"), &a, &b);
        }
    }
}

#[test]
fn a_poster_part_another_workgroup_and_antialiasing_draw_the_same() {
    let mut scene = Scene::seed();
    // Four samples a pixel (the background pass writes each one's share).
    scene.file.effects.push(Effect::AntiAliasing { samples: 4 });
    let params = Params::from_scene(&scene, 1.0);
    let (a, b, empty) = both(&scene, [150, 85], [16, 4], &params);
    assert_same("150x85 in 16x4 workgroups, 4 samples", &a, &b);
    assert!(empty >= 20, "{empty} tiles of 240 empty");
    // A part of a 640x360 poster, from (16, 40), whose rays are the whole
    // image's: its top in the sky, its bottom on the first sponge.
    let part = params.tile([16, 40], [640, 360]);
    let (a, b, empty) = both(&scene, [200, 100], DEFAULT_WORKGROUP, &part);
    assert_same("a poster's part", &a, &b);
    assert!(empty >= 20, "{empty} tiles of 325 empty");
    common::assert_no_validation_errors(&common::device());
}

#[test]
fn a_glow_reaches_past_its_shape_into_tiles_that_would_be_empty_without_it() {
    // A sphere of radius 0.5 seen from 5 away, glowing 0.6 further out:
    // its glow spans about twice its width, so tiles beside the
    // sphere see only the glow. Were the glow's reach not counted, those
    // would be drawn as background.
    let scene = common::scene(
        r#"Scene(
            camera: LookAt(eye: (0, 0, 5), target: (0, 0, 0), fov: 60),
            materials: {"g": (glow: true)},
            effects: [Glow(color: (1, 0.5, 0.2), intensity: 1, radius: 0.6)],
            root: Material(name: "g", of: Sphere(radius: 0.5)),
        )"#,
    );
    let params = Params::from_scene(&scene, 1.0);
    let (a, b, empty) = both(&scene, [64, 36], DEFAULT_WORKGROUP, &params);
    assert_same("a glow", &a, &b);
    assert!((2..=30).contains(&empty), "{empty} tiles of 40 empty");
    common::assert_no_validation_errors(&common::device());
}

#[test]
fn the_environment_turns_the_sorting_on_and_off() {
    // (Lavapipe, a CPU device, sorts them by default: tests/it/profile.rs.)
    // Sorted, a frame has a background pass; unsorted, none, and the same
    // evaluations.
    let passes = |sort: &str| {
        let o = common::marcher_env(
            &[
                "profile", "--width", "64", "--height", "36", "--frames", "1", "--warmup", "0",
                "--json",
            ],
            &[("MARCHER_SORT_TILES", sort)],
        );
        assert!(o.status.success(), "{}", common::stderr(&o));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        let names: Vec<String> = v["passes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["name"].as_str().unwrap().to_string())
            .collect();
        (names, v["evals_per_pixel_mean"].as_f64().unwrap())
    };
    let (sorted, evals) = passes("1");
    let (unsorted, same) = passes("0");
    assert_eq!(sorted, ["background", "primary", "composite"]);
    assert_eq!(unsorted, ["primary", "composite"]);
    assert_eq!(evals, same);
}
