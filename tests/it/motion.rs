//! Scenes that move: the moving values of a tree are the host's, frame by
//! frame (uniform slots, and bounds, regions and the marching frame from
//! the tree at that time), so a moving scene draws at each time what the
//! same scene standing still there draws; far from the origin too; a
//! `Glsl` file reads the time; motion blur is the mean of sharp frames at
//! its times and leaves a still scene as it is.

use crate::common;

use std::path::Path;

use marcher::render::{CompiledScene, Frame};
use marcher::scene::types::Effect;
use marcher::scene::Scene;

const W: u32 = 128;
const H: u32 = 72;

fn gallery(name: &str) -> Scene {
    Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenes/{name}.ron"))).unwrap()
}

/// The scene with its tree and materials fixed where they are at `t`
/// (literals in its code, not slots).
fn still_at(scene: &Scene, t: f32) -> Scene {
    let mut s = scene.clone();
    s.file = scene.file.at(t);
    s
}

fn share_off(a: &Frame, b: &Frame, levels: u8) -> f64 {
    100.0 * common::pixels_differing(&a.rgba, &b.rgba, levels) as f64
        / f64::from(a.width * a.height)
}

#[test]
fn a_moving_scene_draws_at_each_time_what_it_draws_standing_still_there() {
    let device = common::device();
    common::require_validation(&device);
    for name in ["bounce", "pendulums"] {
        let scene = gallery(name);
        assert!(scene.moves());
        let mut frames = Vec::new();
        for t in [0.0, 0.37, 1.3, 2.9] {
            let moving = common::render(&device, &scene, W, H, t);
            let still = common::render(&device, &still_at(&scene, t), W, H, t);
            let off = share_off(&moving, &still, 2);
            println!("{name} at t = {t}: {off:.3}% of pixels off by more than 2 levels");
            assert!(
                off <= 0.1,
                "{name} at t = {t}: {off:.3}% off the still scene"
            );
            frames.push(moving);
        }
        // And it does move: each time's picture is another.
        for w in frames.windows(2) {
            assert!(
                share_off(&w[0], &w[1], 8) > 0.5,
                "{name}: two times draw the same"
            );
        }
    }
    common::assert_no_validation_errors(&device);
}

/// A sphere swinging about a point 1e5 from the origin, seen from near it,
/// draws what the same scene about the origin draws: its moving offset is
/// added in f64 on the host like a still one's.
#[test]
fn a_shape_moving_far_from_the_origin_is_drawn_as_near_it() {
    let device = common::device();
    let at = |x: f64| {
        common::scene(&format!(
            "(camera: LookAt(eye: ({x}, 1, 4), target: ({x}, 0, 0), fov: 60),
              lights: [Point(position: ({}, 5, 3))],
              effects: [Shadows(Soft(k: 16))],
              root: Union([
                Translate(by: ({x}, -1, 0), of: Box(size: (3, 0.1, 3))),
                Translate(by: Swing(centre: ({x}, 0, 0), amplitude: (1, 0.3, 0), rate: 2), of: Sphere(radius: 0.5)),
              ]))",
            x + 2.0
        ))
    };
    let (far, near) = (at(1e5), at(0.0));
    for t in [0.3, 1.1] {
        let a = common::render(&device, &far, W, H, t);
        let b = common::render(&device, &near, W, H, t);
        let off = share_off(&a, &b, 8);
        println!("t = {t}: {off:.3}% of pixels off by more than 8 levels");
        assert!(off <= 0.5, "t = {t}: {off:.3}% off the scene at the origin");
    }
}

#[test]
fn a_glsl_file_reads_the_time() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("ripple.glsl"),
        "float sdf(vec3 p) {\n    float r = length(p.xz);\n    \
         return p.y - 0.15 * sin(4.0 * r - 3.0 * iTime) / (1.0 + r);\n}\n",
    )
    .unwrap();
    let path = dir.path().join("ripple.ron");
    std::fs::write(
        &path,
        "(camera: LookAt(eye: (0, 3, 6), target: (0, 0, 0), fov: 60),
          lights: [Directional(direction: (-0.3, -1, -0.4))],
          root: Glsl(file: \"ripple.glsl\", lipschitz: 1.5))",
    )
    .unwrap();
    let scene = Scene::load(&path).unwrap();
    assert!(scene.moves() && scene.time_readers().len() == 1);
    let device = common::device();
    let a = common::render(&device, &scene, W, H, 0.0);
    let b = common::render(&device, &scene, W, H, 0.5);
    assert!(share_off(&a, &b, 8) > 5.0, "the ripple did not move");
    // `check` samples the declared bound at several times and it holds.
    let out = common::marcher(&[
        "check",
        path.to_str().unwrap(),
        "--width",
        "64",
        "--height",
        "36",
    ]);
    let text = common::stdout(&out);
    assert!(out.status.success(), "{text}{}", common::stderr(&out));
    assert!(
        text.contains("pass  lipschitz  the Glsl node `ripple.glsl`"),
        "{text}"
    );
    // The time is read only.
    std::fs::write(
        dir.path().join("ripple.glsl"),
        "float sdf(vec3 p) {\n    iTime = 1.0;\n    return p.y;\n}\n",
    )
    .unwrap();
    let e = Scene::load(&path).unwrap_err().to_string();
    assert!(e.contains("ripple.glsl:2:") && e.contains("iTime"), "{e}");
    assert!(!e.contains("marcher_"), "{e}");
}

fn with_blur(scene: &Scene, shutter: f32, samples: u32) -> Scene {
    let mut s = scene.clone();
    s.file.effects.push(Effect::MotionBlur { shutter, samples });
    s
}

#[test]
fn motion_blur_is_the_mean_of_sharp_frames_at_its_times() {
    let device = common::device();
    common::require_validation(&device);
    let scene = common::scene(
        "(camera: LookAt(eye: (0, 1, 5), target: (0, 0.5, 0), fov: 60),
          lights: [Point(position: (2, 5, 3))],
          effects: [Shadows(Soft(k: 16))],
          root: Union([
            Plane(normal: (0, 1, 0)),
            Translate(by: Keyframes(keys: [(0, (-1.5, 0.5, 0)), (1, (1.5, 0.5, 0))]),
                      of: Color(color: (1, 0.3, 0.1), of: Sphere(radius: 0.5))),
          ]))",
    );
    // Only where declared: one time, one sample, no blur in the code.
    let sharp = CompiledScene::new(&scene).unwrap();
    assert_eq!((sharp.times, sharp.samples), (1, 1));
    let blurred_scene = with_blur(&scene, 0.2, 4);
    let blurred = CompiledScene::new(&blurred_scene).unwrap();
    assert_eq!((blurred.times, blurred.samples), (4, 4));
    let t = 0.5;
    let times = blurred_scene.shutter_times(t);
    assert_eq!(times.len(), 4);
    // Stratified: each quarter of the 0.2 s shutter's middle, centred on t.
    for (k, s) in times.iter().enumerate() {
        let want = t + 0.2 * ((k as f32 + 0.5) / 4.0 - 0.5);
        assert!((s - want).abs() < 1e-6, "{times:?}");
    }
    let frame = common::render(&device, &blurred_scene, W, H, t);
    let sharp: Vec<Frame> = times
        .iter()
        .map(|&s| common::render(&device, &scene, W, H, s))
        .collect();
    let mut worst = 0.0f32;
    let mut off = 0;
    for (i, px) in frame.rgba.chunks(4).enumerate() {
        for (c, &level) in px.iter().take(3).enumerate() {
            let mean = sharp
                .iter()
                .map(|f| f32::from(f.rgba[4 * i + c]))
                .sum::<f32>()
                / sharp.len() as f32;
            let d = (f32::from(level) - mean).abs();
            worst = worst.max(d);
            // Each sharp frame is rounded to a level before the mean.
            if d > 1.5 {
                off += 1;
            }
        }
    }
    println!("blurred against the mean of the sharp frames: worst {worst} levels, {off} channels past 1.5");
    assert!(off == 0, "{off} channels off the mean (worst {worst})");
    // The blur is there: the ball's streak differs from the sharp middle.
    let middle = common::render(&device, &scene, W, H, t);
    assert!(share_off(&frame, &middle, 8) > 1.0);

    // A still scene is unchanged by it.
    let still = still_at(&scene, t);
    let a = common::render(&device, &still, W, H, t);
    let b = common::render(&device, &with_blur(&still, 0.2, 4), W, H, t);
    let off = share_off(&a, &b, 1);
    assert!(
        off == 0.0,
        "motion blur changed a still scene: {off:.3}% of pixels"
    );
    common::assert_no_validation_errors(&device);
}

#[test]
fn a_loop_that_closes_late_is_refused_with_its_length() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("late.ron");
    std::fs::write(
        &path,
        "(camera: LookAt(eye: (0, 1, 5), target: (0, 0, 0)),
          lights: [Point(position: Swing(centre: (0, 5, 0), amplitude: (2, 0, 0), rate: 2))],
          root: Translate(by: Keyframes(keys: [(0, (0, 0, 0)), (0.5, (0, 1, 0)), (1, (0, 0, 0))], looped: true),
                          of: Sphere(radius: 1)))",
    )
    .unwrap();
    let out_png = dir.path().join("late.png");
    let args = |extra: &[&str]| {
        let mut v = vec![
            "render",
            path.to_str().unwrap(),
            "-o",
            out_png.to_str().unwrap(),
        ];
        v.extend_from_slice(extra);
        v.extend_from_slice(&["--width", "32", "--height", "18", "--fps", "1"]);
        v.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let run = |extra: &[&str]| {
        let a = args(extra);
        common::marcher(&a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    let out = run(&["--loop"]);
    let e = common::stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{e}");
    assert!(
        e.contains("light 0 every 3.1416 s")
            && e.contains("they line up only after 355.")
            && e.contains("355 frames at 1 fps"),
        "{e}"
    );
    assert!(common::files_in(dir.path())
        .iter()
        .all(|f| !f.ends_with(".png")));
    // Asked for by length, it renders.
    let out = run(&["--frames", "2"]);
    assert!(out.status.success(), "{}", common::stderr(&out));
}

/// `check` passes on the two moving gallery scenes at times across their
/// motion (each check itself sampling the Lipschitz bound at four times).
#[test]
fn check_passes_on_the_moving_gallery_at_several_times() {
    use marcher::check::{check, CheckConfig, Verdict};
    let device = common::device();
    for name in ["bounce", "pendulums"] {
        let scene = gallery(name);
        for time in [0.2, 1.0, 2.7] {
            let cfg = CheckConfig {
                width: 96,
                height: 54,
                time,
            };
            for f in check(&device, &scene, &cfg).unwrap() {
                assert!(
                    f.verdict == Verdict::Pass,
                    "{name} at t = {time}: {} {}",
                    f.check,
                    f.what
                );
            }
        }
    }
}

/// A union of many copies of one shape is compiled as a loop over a table
/// of their offsets (`codegen::instance_groups`): the picture is the one
/// the copies written out give (a `Round` of radius 0 around each shape
/// stops them being taken as copies), in the marching frame and outside
/// it (under a `Mirror`), near the origin and 1e5 from it, with materials
/// and a glow; and the code does not grow with the copies.
#[test]
fn copies_of_a_shape_draw_as_written_out() {
    let device = common::device();
    common::require_validation(&device);
    let scene_of = |at: f64, written_out: bool, mirrored: bool| {
        let mut kids = Vec::new();
        for i in 0..40 {
            let (x, z) = ((i % 8) as f64 * 0.9 - 3.2, (i / 8) as f64 * 0.9 - 1.8);
            let y = 0.3 * ((i * 7) % 5) as f64;
            let shape = if i % 2 == 0 {
                "Material(name: \"glass\", of: Sphere(radius: 0.3))"
            } else {
                "Material(name: \"lamp\", of: Box(size: (0.2, 0.3, 0.2)))"
            };
            let shape = if written_out {
                format!("Round(radius: 0, of: {shape})")
            } else {
                shape.to_string()
            };
            kids.push(format!(
                "Translate(by: ({}, {y}, {z}), of: {shape})",
                x + at
            ));
        }
        let union = format!("Union([{}])", kids.join(", "));
        let root = if mirrored {
            format!("Translate(by: ({at}, 0, 0), of: Mirror(axes: [Z], of: Translate(by: ({}, 0, 0), of: {union})))", -at)
        } else {
            union
        };
        common::scene(&format!(
            "(camera: LookAt(eye: ({}, 3, 6), target: ({at}, 0.3, 0), fov: 60),
              lights: [Point(position: ({}, 6, 4))],
              materials: {{ \"glass\": (color: (0.3, 0.6, 1)), \"lamp\": (color: (1, 0.8, 0.3), glow: true) }},
              effects: [Shadows(Soft(k: 16)), Glow(radius: 0.2)],
              root: Union([Translate(by: ({at}, -0.3, 0), of: Box(size: (5, 0.05, 3))), {root}]))",
            at + 1.0,
            at + 2.0
        ))
    };
    for (at, mirrored) in [(0.0, false), (1e5, false), (1e7, false), (0.0, true)] {
        let looped = scene_of(at, false, mirrored);
        let written = scene_of(at, true, mirrored);
        let groups = marcher::scene::codegen::instance_groups(&looped.file.root);
        assert_eq!(groups.len(), 2, "two shapes, twenty copies each");
        assert_eq!(groups[0].in_frame, !mirrored);
        assert!(marcher::scene::codegen::instance_groups(&written.file.root).is_empty());
        // The loop's code is a fraction of the written-out one's.
        let (a, b) = (
            looped.generate().source.len(),
            written.generate().source.len(),
        );
        assert!(a * 3 < b, "{a} bytes of code against {b}");
        let fa = common::render(&device, &looped, W, H, 1.0);
        let fb = common::render(&device, &written, W, H, 1.0);
        let off = share_off(&fa, &fb, 2);
        println!("at {at} (mirrored: {mirrored}): {off:.3}% of pixels off by more than 2 levels");
        assert!(off <= 0.1, "at {at}, mirrored {mirrored}: {off:.3}% off");
        assert!(
            share_off(
                &fa,
                &common::render(&device, &scene_of(at, false, !mirrored), W, H, 1.0),
                8
            ) > 1.0
        );
    }
    common::assert_no_validation_errors(&device);
}

/// `Polar` copies whose shape is wider than its wedge are seen in the
/// wedges they reach, as a grid repetition's are in the cells they reach:
/// the picture is the explicit union of the turned copies (it lost their
/// corners before), and `check` and the load say so.
#[test]
fn polar_copies_wider_than_their_wedge_are_whole() {
    let device = common::device();
    common::require_validation(&device);
    let frame = |root: &str| {
        common::scene(&format!(
            "(camera: LookAt(eye: (0, 8, 6), target: (0, 0, 0), fov: 60),
              lights: [Point(position: (3, 8, 4))],
              root: Union([Plane(normal: (0, 1, 0), offset: -0.3), {root}]))"
        ))
    };
    // Squares set off their wedge's middle (17 degrees round, reaching 29,
    // in wedges of 45): each one's far corner is in the next wedge, clear
    // of the next square.
    let shape = "Translate(by: (3, 0, 0.9), of: Box(size: (0.5, 0.3, 0.5)))";
    let polar = frame(&format!("Polar(count: 8, of: {shape})"));
    let copies: Vec<String> = (0..8)
        .map(|j| format!("Rotate(axis: (0, 1, 0), degrees: {}, of: {shape})", 45 * j))
        .collect();
    let union = frame(&format!("Union([{}])", copies.join(", ")));
    let a = common::render(&device, &polar, W, H, 1.0);
    let b = common::render(&device, &union, W, H, 1.0);
    let off = share_off(&a, &b, 8);
    println!("polar against the explicit union: {off:.3}% of pixels off");
    assert!(off <= 0.2, "{off:.3}% of pixels off the explicit union");
    // The naive march keeps the one copy (and its cut corners): the test
    // sees the difference.
    let mut naive = polar.clone();
    naive.file.march.robust = false;
    let mut naive_union = union.clone();
    naive_union.file.march.robust = false;
    let c = common::render(&device, &naive, W, H, 1.0);
    let d = common::render(&device, &naive_union, W, H, 1.0);
    assert!(share_off(&c, &d, 8) > 0.5, "the cut corners do not show");
    // The load's note and `check` name it.
    let note = polar
        .notes
        .iter()
        .map(|n| n.to_string())
        .collect::<Vec<_>>()
        .join("\n");
    assert!(note.contains("Polar") && note.contains("wedge"), "{note}");
    use marcher::check::{check, CheckConfig};
    let findings = check(
        &device,
        &polar,
        &CheckConfig {
            width: 64,
            height: 36,
            time: 1.0,
        },
    )
    .unwrap();
    let rep = findings.iter().find(|f| f.check == "repetition").unwrap();
    assert!(rep.what.contains("wedge"), "{}", rep.what);
}

/// What a second adversarial pass over motion found, each held: a blurred
/// frame's rays out of steps counted at every time, not the first alone; a
/// spin past float32's degrees still turning; a light direction that
/// passes through (0, 0, 0) refused; `--loop` on a scene whose motion is a
/// Glsl file's said so; motion blur's times and sequence frames float32
/// cannot tell apart refused; a smooth track of 20000 keys loaded in linear
/// time (it took minutes).
#[test]
fn motion_holds_against_a_second_adversarial_pass() {
    let device = common::device();
    // The shape is away at the first of four times, there at the others.
    let away = common::scene(
        "(camera: LookAt(eye: (0, 1, 6), target: (0, 0, 0), fov: 60), march: (max_steps: 3),
          effects: [MotionBlur(shutter: 0.2, samples: 4)],
          root: Translate(by: Keyframes(keys: [(0.9, (0, 0, 0)), (0.96, (0, 0, 0)), (0.97, (100, 0, 0)),
                                               (1.03, (100, 0, 0)), (1.04, (0, 0, 0)), (1.1, (0, 0, 0))]),
                          of: Union([Sphere(radius: 1), Torus(major: 2, minor: 0.1)])))",
    );
    let f = common::render(&device, &away, 64, 36, 1.07);
    let pixels = 64 * 36 * away.tally_times();
    assert!(
        !f.tally.warnings(pixels).is_empty(),
        "no warning: {:?}",
        f.tally
    );
    // A spin of 1e39 degrees is a spin (float32 would make it NaN).
    let spin = common::scene(
        "(camera: LookAt(eye: (0, 1, 5), target: (0, 0, 0)),
          root: Rotate(axis: (0, 1, 0), degrees: Drift(rate: 1e38), of: Box(size: (1, 0.5, 0.5))))",
    );
    let f = common::render(&device, &spin, 64, 36, 10.0);
    assert!(f.rgba.chunks(4).any(|p| p[0] > 40), "the box is gone");
    // A light's direction through (0, 0, 0).
    for d in [
        "Drift(from: (1, -1, 0), rate: (-1, 1, 0))",
        "Swing(centre: (0, 0, 0), amplitude: (0, 1, 0), rate: 1)",
        "Keyframes(keys: [(0, (0, -1, 0)), (1, (0, 1, 0))])",
    ] {
        let text = format!("Scene(lights: [Directional(direction: {d})], root: Sphere(radius: 1))");
        let e = marcher::scene::Scene::from_source(&text, Path::new("l.ron"))
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(e.contains("where a light has no direction"), "{d}: {e}");
    }
    // A sun circling off the origin is taken.
    common::scene("Scene(lights: [Directional(direction: Orbit(centre: (0, -1, 0), radius: 1, speed: 1))], root: Sphere(radius: 1))");
    // 20000 smooth keys on a bounded value load in seconds.
    let keys: Vec<String> = (0..20_000)
        .map(|i| {
            format!(
                "({}, {:.3})",
                f64::from(i) * 0.001,
                1.0 + 0.5 * (f64::from(i) * 0.37).sin()
            )
        })
        .collect();
    let text = format!(
        "Scene(root: Scale(factor: Keyframes(keys: [{}], interpolation: Smooth, looped: true), of: Sphere(radius: 1)))",
        keys.join(", ")
    );
    let start = std::time::Instant::now();
    marcher::scene::Scene::from_source(&text, Path::new("k.ron")).unwrap();
    assert!(
        start.elapsed().as_secs() < 20,
        "{:?} to load",
        start.elapsed()
    );

    let dir = tempfile::tempdir().unwrap();
    // --loop where only a Glsl file moves.
    std::fs::write(
        dir.path().join("r.glsl"),
        "float sdf(vec3 p) { return length(p) - 1.0 - 0.1 * sin(iTime); }\n",
    )
    .unwrap();
    let scene = dir.path().join("r.ron");
    std::fs::write(
        &scene,
        "Scene(camera: LookAt(eye: (0, 1, 5), target: (0, 0, 0)), root: Glsl(file: \"r.glsl\", lipschitz: 1))",
    )
    .unwrap();
    let out = dir.path().join("r.gif");
    let o = common::marcher(&[
        "render",
        scene.to_str().unwrap(),
        "--loop",
        "-o",
        out.to_str().unwrap(),
    ]);
    let e = common::stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(e.contains("`r.glsl`, which reads iTime"), "{e}");
    // Times float32 cannot tell apart: blur at 1e7 s, frames 0.2 s apart at 2e6 s.
    let blur = dir.path().join("b.ron");
    std::fs::write(
        &blur,
        "Scene(effects: [MotionBlur(shutter: 0.1, samples: 8)], root: Sphere(radius: 1))",
    )
    .unwrap();
    let png = dir.path().join("b.png");
    let o = common::marcher(&[
        "render",
        blur.to_str().unwrap(),
        "--time",
        "10000013",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        common::stderr(&o).contains("would land on a few instants"),
        "{}",
        common::stderr(&o)
    );
    let o = common::marcher(&[
        "render",
        "--time",
        "2097153",
        "--frames",
        "6",
        "--fps",
        "5",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        common::stderr(&o).contains("unevenly apart"),
        "{}",
        common::stderr(&o)
    );
    assert!(!png.exists());
}

/// A wide `Polar` child holding a `Glsl` node (with bounds, through an
/// intersection) is emitted once per wedge it reaches, each copy with its
/// own file (the counter of user files starts over for each).
#[test]
fn a_wide_polar_child_with_a_glsl_node_compiles_and_draws() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("b.glsl"),
        "float sdf(vec3 p) { return length(p) - 0.6; }\n",
    )
    .unwrap();
    let path = dir.path().join("p.ron");
    std::fs::write(
        &path,
        "(camera: LookAt(eye: (0, 8, 6), target: (0, 0, 0), fov: 60),
          root: Union([
            Polar(count: 8, of: Translate(by: (3, 0, 0.9), of: Intersection([Glsl(file: \"b.glsl\", lipschitz: 1), Box(size: (0.5, 0.3, 0.5))]))),
            Translate(by: (0, 0, 0), of: Glsl(file: \"b.glsl\", lipschitz: 1)),
          ]))",
    )
    .unwrap();
    let scene = Scene::load(&path).unwrap();
    let device = common::device();
    let f = common::render(&device, &scene, 64, 36, 1.0);
    assert!(f.rgba.chunks(4).any(|p| p[0] > 30), "nothing drawn");
}

/// `Polar` about X and about Z: the explicit union of the copies turned
/// about that axis, with a shape wider than its wedge (its neighbours'
/// copies seen, as about Y).
#[test]
fn polar_about_every_axis_is_the_union_of_its_turned_copies() {
    let device = common::device();
    common::require_validation(&device);
    for (axis, v, eye, shape) in [
        (
            "Z",
            "(0, 0, 1)",
            "(0.5, 0.7, 9)",
            "Translate(by: (3, 0.9, 0), of: Box(size: (0.5, 0.5, 0.3)))",
        ),
        (
            "X",
            "(1, 0, 0)",
            "(9, 0.5, 0.7)",
            "Translate(by: (0, 3, 0.9), of: Box(size: (0.3, 0.5, 0.5)))",
        ),
    ] {
        let frame = |root: &str| {
            common::scene(&format!(
                "(camera: LookAt(eye: {eye}, target: (0, 0, 0), fov: 60),
                  lights: [Point(position: (3, 8, 6))],
                  root: {root})"
            ))
        };
        let polar = frame(&format!("Polar(count: 8, axis: {axis}, of: {shape})"));
        let copies: Vec<String> = (0..8)
            .map(|j| format!("Rotate(axis: {v}, degrees: {}, of: {shape})", 45 * j))
            .collect();
        let union = frame(&format!("Union([{}])", copies.join(", ")));
        let a = common::render(&device, &polar, W, H, 1.0);
        let b = common::render(&device, &union, W, H, 1.0);
        let off = share_off(&a, &b, 8);
        println!("polar about {axis} against the explicit union: {off:.3}% of pixels off");
        assert!(off <= 0.2, "about {axis}: {off:.3}% off");
        assert!(
            a.rgba.chunks(4).any(|p| p[0] > 40),
            "about {axis}: nothing drawn"
        );
    }
    common::assert_no_validation_errors(&device);
}
