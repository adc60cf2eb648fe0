//! The hard cases of `scenes/hard/`: each rendered and compared with a
//! truth (the seed at the origin for the far and scaled ones, the explicit
//! union of the copies for repetition, a march with many more steps, the
//! plain surface for a thin shell), and each shown to fail with the naive
//! setting (`march.robust: false`: no float-spacing floors, rays out of
//! steps as background, one copy per cell, the plain shadow budget; or the
//! seed's own epsilon or 64 shadow steps), so the suite proves it can fail.
//! `tests/it/check.rs` runs `marcher check` on every one of them.

use crate::common;

use marcher::render::Frame;
use marcher::scene::types::{Method, Node};
use marcher::scene::Scene;

const W: u32 = 160;
const H: u32 = 90;

fn load(name: &str) -> Scene {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name);
    Scene::load(&path).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn frame(scene: &Scene) -> Frame {
    let device = common::device();
    common::require_validation(&device);
    common::render(&device, scene, W, H, 1.0)
}

/// The share (%) of pixels off by more than 8 levels in some channel.
fn off(a: &Frame, b: &Frame) -> f64 {
    100.0 * common::pixels_differing(&a.rgba, &b.rgba, 8) as f64 / f64::from(W * H)
}

fn with(scene: &Scene, edit: impl FnOnce(&mut Scene)) -> Scene {
    let mut s = scene.clone();
    edit(&mut s);
    s
}

fn naive(scene: &Scene) -> Scene {
    with(scene, |s| {
        s.file.march.robust = false;
        s.file.march.method = Method::Plain;
    })
}

/// The case against its truth: within `good` % as marcher renders it, with
/// every march method (the fast and relaxed ones each against its truth
/// marched the same way: a strict march from the same first steps agrees
/// with a short one where both stop early), and past `bad` % with the
/// naive setting.
fn holds(name: &str, case: &Scene, naive: &Scene, truth: &Scene, good: f64, bad: f64) {
    let method = |s: &Scene, m: Method| with(s, |s| s.file.march.method = m);
    let against_own = |m: Method| off(&frame(&method(case, m)), &frame(&method(truth, m)));
    let fast = against_own(Method::Fast);
    let relaxed = against_own(Method::Relaxed);
    let t = frame(&method(truth, Method::Plain));
    let robust = off(&frame(&method(case, Method::Plain)), &t);
    let plain = off(&frame(naive), &t);
    println!(
        "{name}: {robust:.2}% of pixels off the truth (fast {fast:.2}%, relaxed {relaxed:.2}%), naive {plain:.2}%"
    );
    assert!(
        robust <= good,
        "{name}: {robust:.2}% off (naive {plain:.2}%)"
    );
    assert!(fast <= good, "{name}: the fast method is {fast:.2}% off");
    assert!(
        relaxed <= good,
        "{name}: the relaxed method is {relaxed:.2}% off"
    );
    assert!(
        plain >= bad,
        "{name}: the naive setting is only {plain:.2}% off"
    );
}

/// More steps than the case could need, for a truth.
fn strict(scene: &Scene) -> Scene {
    with(scene, |s| {
        s.file.march.max_steps *= 10;
        s.file.march.shadow_steps = 4000;
    })
}

#[test]
fn far_from_the_origin_renders_as_the_seed_at_the_origin() {
    let seed = load("seed.ron");
    let t = frame(&seed);
    // At 1e4 float32 still holds, naive or not (the issue's own finding).
    let near = load("hard/far_1e4.ron");
    assert!(off(&frame(&near), &t) < 0.1);
    assert!(off(&frame(&naive(&near)), &t) < 1.0);
    // At 1e5 and 1e7 the camera-relative march is the seed's picture;
    // in world coordinates (the naive march) most pixels are off.
    holds(
        "far_1e5",
        &load("hard/far_1e5.ron"),
        &naive(&load("hard/far_1e5.ron")),
        &seed,
        0.1,
        20.0,
    );
    holds(
        "far_1e7",
        &load("hard/far_1e7.ron"),
        &naive(&load("hard/far_1e7.ron")),
        &seed,
        0.1,
        20.0,
    );
}

#[test]
fn the_seed_scaled_up_and_down_renders_as_the_seed() {
    let seed = load("seed.ron");
    let up = load("hard/scaled_1e4.ron");
    holds("scaled_1e4", &up, &naive(&up), &seed, 1.5, 10.0);
    // Down: with the seed's epsilon, larger than the scene, every ray hits
    // where it starts.
    let down = load("hard/scaled_1e-4.ron");
    let seeds_epsilon = with(&down, |s| s.file.march.hit_epsilon = 0.001);
    holds("scaled_1e-4", &down, &seeds_epsilon, &seed, 1.0, 50.0);
}

/// Every repetition replaced by the explicit union of its copies (endless
/// ones over `reach` copies either way).
fn explicit(node: &mut Node, reach: i32) {
    for c in node.children_mut() {
        explicit(c, reach);
    }
    let copies = |period: [f32; 3], lo: [i32; 3], hi: [i32; 3], of: &Node| {
        let mut v = Vec::new();
        for i in lo[0]..=hi[0] {
            for j in lo[1]..=hi[1] {
                for k in lo[2]..=hi[2] {
                    v.push(Node::Translate {
                        by: [
                            period[0] * i as f32,
                            period[1] * j as f32,
                            period[2] * k as f32,
                        ]
                        .into(),
                        of: Box::new(of.clone()),
                    });
                }
            }
        }
        Node::Union(v)
    };
    let replaced = match node {
        Node::RepeatBounded { period, limit, of } => {
            let l = limit.map(|x| x as i32);
            Some(copies(*period, l.map(|x| -x), l, of))
        }
        Node::Repeat { period, of } => {
            let r = period.map(|p| if p == 0.0 { 0 } else { reach });
            Some(copies(*period, r.map(|x| -x), r, of))
        }
        _ => None,
    };
    if let Some(r) = replaced {
        *node = r;
    }
}

#[test]
fn shapes_across_their_cell_walls_render_as_the_union_of_their_copies() {
    let case = load("hard/repeat_across.ron");
    let truth = with(&case, |s| explicit(&mut s.file.root, 25));
    holds("repeat_across", &case, &naive(&case), &truth, 1.5, 5.0);
}

#[test]
fn shadows_reach_their_light() {
    // A low sun: with a budget that reaches, as a 4000-step march; with
    // the seed's 64 steps (and its plain march: the fast one starts the
    // shadow rays near what they can meet, and 64 are then enough), cut
    // off, and said.
    let sun = load("hard/low_sun.ron");
    let seeds = with(&sun, |s| {
        s.file.march.shadow_steps = 64;
        s.file.march.robust = false;
        s.file.march.method = Method::Plain;
    });
    holds("low_sun", &sun, &seeds, &strict(&sun), 1.0, 3.0);
    let short = with(&sun, |s| {
        s.file.march.shadow_steps = 64;
        s.file.march.method = Method::Plain;
    });
    let f = frame(&short);
    assert!(f.tally.exhausted_shadows > 0, "{:?}", f.tally);
    // A light inside a closed sphere lights nothing outside it.
    let enclosed = load("hard/enclosed_light.ron");
    holds(
        "enclosed_light",
        &enclosed,
        &naive(&enclosed),
        &strict(&enclosed),
        1.5,
        5.0,
    );
    let dark = with(&enclosed, |s| {
        if let marcher::scene::types::Light::Point { intensity, .. } = &mut s.file.lights[0] {
            *intensity = 0.0;
        }
    });
    let leak = off(&frame(&enclosed), &frame(&dark));
    assert!(leak < 1.5, "{leak:.2}% of pixels lit by the enclosed light");
}

#[test]
fn a_far_point_light_fails_when_its_distance_is_squared() {
    let far = load("hard/far_light.ron");
    let t = frame(&far);
    let plain = frame(&naive(&far));
    // Squared, the distance overflows and the light is gone.
    assert!(off(&t, &plain) > 30.0, "{}", off(&t, &plain));
}

#[test]
fn thin_and_deep_features_are_hit_where_a_strict_march_hits_them() {
    for (name, good, bad) in [
        ("hard/thin_sheets.ron", 0.5, 1.5),
        ("hard/deep_menger.ron", 0.5, 0.6),
        ("hard/warn/close_mandelbulb.ron", 10.0, 30.0),
    ] {
        let case = load(name);
        holds(name, &case, &naive(&case), &strict(&case), good, bad);
    }
}

#[test]
fn an_eye_inside_a_solid_and_a_glow_gives_a_defined_picture() {
    let case = load("hard/camera_inside.ron");
    let f = frame(&case);
    assert_eq!(f.tally.nonfinite_pixels, 0, "{:?}", f.tally);
    assert_eq!(f.tally.exhausted_misses, 0, "{:?}", f.tally);
    // Every ray starts inside the room: no pixel is background.
    let background = [0u8, 0, 0];
    assert!(f.rgba.chunks(4).all(|p| p[..3] != background));
    // A tiny move of the eye changes nothing much.
    let moved = with(&case, |s| {
        if let marcher::scene::types::Camera::LookAt { eye, .. } = &mut s.file.camera {
            eye[0] += 1e-4;
        }
    });
    assert!(off(&f, &frame(&moved)) < 0.5);
}

/// Not solved: a shell thinner than the normal's taps shades in rings
/// (`check` fails `normals` on it: tests/it/check.rs). The smaller normal
/// epsilon `check` points to renders it as the plain ball.
#[test]
fn a_thin_shell_needs_the_normal_epsilon_check_asks_for() {
    let onion = load("hard/warn/thin_onion.ron");
    let fine = with(&onion, |s| s.file.march.normal_epsilon = Some(1e-6));
    let ball = with(&onion, |s| {
        if let Node::Union(v) = &mut s.file.root {
            v[0] = Node::Sphere { radius: 1.0 };
        }
    });
    holds("thin_onion", &fine, &onion, &ball, 1.0, 10.0);
}

/// CSG seams: two boxes sharing a face render as the one box they make,
/// and a box cut flush at its end as the shorter box left. No naive
/// setting differs here (both marches meet the same exact distances); the
/// case guards the seams against what changes next.
#[test]
fn csg_seams_render_as_the_shapes_they_equal() {
    let case = load("hard/csg_seams.ron");
    let truth = with(&case, |s| {
        let Node::Union(v) = &mut s.file.root else {
            panic!("the case's root is a union")
        };
        let b = |x: f32, hx: f32| Node::Translate {
            by: [x, 0.0, 0.0].into(),
            of: Box::new(Node::Box {
                size: [hx, 0.5, 0.5],
            }),
        };
        v[1] = Node::Material {
            name: "clay".into(),
            of: Box::new(b(-1.0, 1.0)),
        };
        v[2] = Node::Material {
            name: "clay".into(),
            of: Box::new(b(1.25, 0.5)),
        };
    });
    for method in [Method::Plain, Method::Fast, Method::Relaxed] {
        let m = |s: &Scene| with(s, |s| s.file.march.method = method);
        let seams = off(&frame(&m(&case)), &frame(&m(&truth)));
        println!("csg_seams ({method:?}): {seams:.2}% of pixels off the single boxes");
        assert!(seams <= 0.5, "{method:?}: {seams:.2}% off");
    }
}

#[test]
fn degenerate_epsilons_are_floored_and_still_make_the_seed() {
    let seed = load("seed.ron");
    let case = load("hard/warn/degenerate.ron");
    // Without the floors, an epsilon of 1e-30 hits nothing and a normal
    // from taps at the point itself is no normal.
    holds("degenerate", &case, &naive(&case), &seed, 5.0, 20.0);
}
