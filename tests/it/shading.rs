//! The look follows its formulas, measured in rendered pixels against the
//! formulas computed on the CPU in f64: where a soft shadow's penumbra
//! lies (and where halving k moves it), and how a smooth union blends its
//! two materials' colours.

use crate::common;

use glam::DVec3;
use marcher::render::Frame;
use marcher::scene::motion::View;

/// The camera ray through the centre of pixel (x, y), as the shader casts
/// it (`cameraRay` in shaders/inc/frame.glsl).
fn camera_ray(view: &View, x: u32, y: u32, width: u32, height: u32) -> DVec3 {
    let u = (2.0 * (f64::from(x) + 0.5) - f64::from(width)) / f64::from(width);
    let v = -(2.0 * (f64::from(y) + 0.5) - f64::from(height)) / f64::from(width);
    let t = f64::from(view.tan_half_fov);
    (view.forward.as_dvec3() + t * (u * view.right.as_dvec3() + v * view.up.as_dvec3())).normalize()
}

fn red_and_blue(frame: &Frame, x: u32, y: u32) -> (f64, f64) {
    let c = common::rgb(frame, x, y);
    (f64::from(c[0]), f64::from(c[2]))
}

// ------------------------------------------------------------ the penumbra

/// A unit sphere at (0, 2, 0) over the plane y = 0, lit by a directional
/// light from above and to +X: its shadow falls around x = -1, and the
/// test looks at the shadow's far edge, near x = -2.1. Only ambient and
/// diffuse light, so a ground pixel is 0.2 + 0.8 (n . l) visibility.
fn penumbra_scene(k: f32) -> String {
    format!(
        "Scene(
            camera: LookAt(eye: (-2.2, 7, 2), target: (-2.2, 0, 0), fov: 50),
            lights: [Directional(direction: Static((-0.5, -1, 0)))],
            effects: [Shadows(Soft(k: {k}))],
            lighting: (ambient: 0.2, diffuse: 0.8, specular: 0),
            march: (max_steps: 300, max_distance: 60, hit_epsilon: 0.0005, shadow_steps: 400),
            root: Union([
                Plane(normal: (0, 1, 0), offset: 0),
                Translate(by: (0, 2, 0), of: Sphere(radius: 1)),
            ]),
        )"
    )
}

const CENTRE: DVec3 = DVec3::new(0.0, 2.0, 0.0);

fn scene_distance(q: DVec3) -> f64 {
    q.y.min((q - CENTRE).length() - 1.0)
}

/// The soft-shadow formula, `clamp(min over t of k d(p + t l) / t, 0, 1)`
/// along the ray to the light, with the minimum found by sampling the ray
/// densely (rather than at the march's steps).
fn visibility_formula(p: DVec3, l: DVec3, k: f64) -> f64 {
    // The shader leaves the surface by four hit epsilons first.
    let start = p + DVec3::Y * 4.0 * 0.0005;
    let mut res: f64 = 1.0;
    let mut t = 1e-4;
    while t < 20.0 {
        let d = scene_distance(start + l * t);
        if d < 0.0005 {
            return 0.0;
        }
        res = res.min(k * d / t);
        t += (d * 0.05).clamp(1e-4, 0.01);
    }
    res.clamp(0.0, 1.0)
}

/// Along one image row across the far edge of the shadow: each ground
/// pixel's x and its visibility, measured (from the pixel's level) and
/// from the formula.
struct Profile {
    x: Vec<f64>,
    measured: Vec<f64>,
    formula: Vec<f64>,
}

fn penumbra_profile(device: &std::sync::Arc<marcher::vulkan::Device>, k: f32) -> Profile {
    let (w, h) = (320, 180);
    let scene = common::scene(&penumbra_scene(k));
    let frame = common::render(device, &scene, w, h, 0.0);
    let view = scene.view(0.0);
    let l = DVec3::new(0.5, 1.0, 0.0).normalize();
    let eye = view.eye;
    let y = h / 2;
    let mut p = Profile {
        x: vec![],
        measured: vec![],
        formula: vec![],
    };
    for x in 0..w {
        let rd = camera_ray(&view, x, y, w, h);
        let ground = eye + rd * (-eye.y / rd.y);
        // Only ground between the shadow's middle and the lit floor, not
        // hidden behind the sphere.
        if !(-3.2..=-1.2).contains(&ground.x) {
            continue;
        }
        let c = common::rgb(&frame, x, y);
        let level = f64::from(c[0]) / 255.0;
        p.x.push(ground.x);
        p.measured.push((level - 0.2) / (0.8 * l.y));
        p.formula.push(visibility_formula(ground, l, f64::from(k)));
    }
    p
}

/// Where a profile, read from the umbra outward (x decreasing), first
/// reaches half visibility, interpolated between pixels.
fn half_way(x: &[f64], v: &[f64]) -> f64 {
    // x increases along the row; the umbra is at the high end.
    for i in (1..x.len()).rev() {
        if v[i] < 0.5 && v[i - 1] >= 0.5 {
            let s = (0.5 - v[i]) / (v[i - 1] - v[i]);
            return x[i] + s * (x[i - 1] - x[i]);
        }
    }
    panic!("no half-visible point in {v:?}");
}

#[test]
fn the_penumbra_lies_where_the_soft_shadow_formula_puts_it() {
    let device = common::device();
    let sharp = penumbra_profile(&device, 8.0);
    let soft = penumbra_profile(&device, 4.0);
    let pixel = (sharp.x[1] - sharp.x[0]).abs();
    for (name, p) in [("k = 8", &sharp), ("k = 4", &soft)] {
        // The whole profile, pixel by pixel, within 4% of full light
        // (a level is 0.55%).
        let worst = p
            .measured
            .iter()
            .zip(&p.formula)
            .map(|(m, f)| (m - f).abs())
            .fold(0.0, f64::max);
        assert!(
            worst < 0.04,
            "{name}: measured visibility {:?} against the formula's {:?} (worst {worst})",
            p.measured,
            p.formula
        );
        // It crosses from umbra to full light within the row.
        assert!(p.measured.iter().any(|&v| v < 0.05), "{name}: no umbra");
        assert!(
            p.measured.iter().any(|&v| v > 0.95),
            "{name}: no full light"
        );
    }
    // The half-visible edge, measured and by the formula, and how far
    // halving k moves it outward.
    let edge = |p: &Profile| (half_way(&p.x, &p.measured), half_way(&p.x, &p.formula));
    let (sharp_m, sharp_f) = edge(&sharp);
    let (soft_m, soft_f) = edge(&soft);
    eprintln!(
        "edge at k = 8: {sharp_m:.4} (formula {sharp_f:.4}); at k = 4: {soft_m:.4} \
         (formula {soft_f:.4}); a pixel is {pixel:.4}"
    );
    // Within a pixel: the march samples the ray at its steps, which finds
    // a minimum slightly above the dense one (measured on lavapipe: 0.1
    // pixel at k = 8, 0.6 at k = 4, where the ray passes farther out).
    assert!((sharp_m - sharp_f).abs() < pixel, "k = 8: edge off");
    assert!((soft_m - soft_f).abs() < pixel, "k = 4: edge off");
    let (moved, should) = (sharp_m - soft_m, sharp_f - soft_f);
    assert!(
        should > 4.0 * pixel,
        "the test's geometry moves the edge too little"
    );
    assert!(
        (moved - should).abs() < 0.1 * should,
        "halving k moved the edge by {moved:.4}, the formula says {should:.4}"
    );
}

// ------------------------------------------------------- the colour blend

/// A red and a blue sphere melted by a smooth union, lit by ambient light
/// alone, so that a pixel's colour is its surface's blended colour.
const BLEND: &str = "Scene(
    camera: LookAt(eye: (0, 0, 5), target: (0, 0, 0), fov: 40),
    materials: { \"red\": (color: (1, 0, 0)), \"blue\": (color: (0, 0, 1)) },
    lighting: (ambient: 1, diffuse: 0, specular: 0),
    root: SmoothUnion(radius: 0.8, of: [
        Translate(by: (-0.7, 0, 0), of: Material(name: \"red\", of: Sphere(radius: 0.6))),
        Translate(by: (0.7, 0, 0), of: Material(name: \"blue\", of: Sphere(radius: 0.6))),
    ]),
)";

/// The smooth union's distance and the weight of its first child (the
/// polynomial smooth minimum, as documented for `SmoothUnion`).
fn smooth_union(p: DVec3) -> (f64, f64) {
    let a = (p - DVec3::new(-0.7, 0.0, 0.0)).length() - 0.6;
    let b = (p - DVec3::new(0.7, 0.0, 0.0)).length() - 0.6;
    let k = 0.8;
    let h = (0.5 + 0.5 * (b - a) / k).clamp(0.0, 1.0);
    (b + (a - b) * h - k * h * (1.0 - h), h)
}

/// The red share at the surface a ray meets, sphere-traced in f64.
fn red_share(eye: DVec3, rd: DVec3) -> Option<f64> {
    let mut t = 0.0;
    for _ in 0..1000 {
        let (d, h) = smooth_union(eye + rd * t);
        if d < 1e-7 {
            return Some(h);
        }
        t += d;
        if t > 20.0 {
            break;
        }
    }
    None
}

#[test]
fn a_smooth_union_blends_its_colours_as_its_weight_says() {
    let device = common::device();
    let (w, h) = (161, 61); // odd: a pixel centre on each axis
    let scene = common::scene(BLEND);
    let frame = common::render(&device, &scene, w, h, 0.0);
    let view = scene.view(0.0);
    let y = h / 2; // the row through both centres
    let mut blended = 0;
    for x in 0..w {
        let rd = camera_ray(&view, x, y, w, h);
        let (r, b) = red_and_blue(&frame, x, y);
        match red_share(view.eye, rd) {
            None => assert!(r + b < 1.0, "pixel {x}: background expected, got {r}, {b}"),
            Some(share) => {
                let (want_r, want_b) = (255.0 * share, 255.0 * (1.0 - share));
                assert!(
                    (r - want_r).abs() <= 2.0 && (b - want_b).abs() <= 2.0,
                    "pixel {x}: red {r} blue {b}, the blend weight {share:.4} says \
                     {want_r:.1}, {want_b:.1}"
                );
                if (0.1..0.9).contains(&share) {
                    blended += 1;
                }
            }
        }
    }
    // The blend spans a good part of the row, and half way across it (the
    // middle of the image, by symmetry) the colour is half and half.
    assert!(blended >= 10, "only {blended} pixels blend the two colours");
    let (r, b) = red_and_blue(&frame, w / 2, y);
    assert!(
        (r - 127.5).abs() <= 2.0 && (b - 127.5).abs() <= 2.0,
        "half way: red {r}, blue {b}"
    );
}

// ------------------------------------------------------------------- fog

/// A white floor under a directional light straight down (lit to exactly
/// white, so without fog every floor pixel is the same), seen towards the
/// horizon through a blue haze: each floor pixel of the centre column is
/// mix(fog, white, exp(-density t)) within 2 levels, t the distance to the
/// floor along its ray (in f64 here), and the sky is the fog as far as the
/// longest ray.
#[test]
fn fog_fades_towards_its_colour_with_distance_along_the_ray() {
    let device = common::device();
    let scene = |fog: &str| {
        common::scene(&format!(
            "Scene(
                camera: LookAt(eye: (0, 1, 0), target: (0, 0.2, -10), fov: 60),
                lights: [Directional(direction: Static((0, -1, 0)))],
                lighting: (ambient: 0.3, diffuse: 0.7, specular: 0),
                background: (0.9, 0.1, 0.1),
                effects: [{fog}],
                root: Plane(normal: (0, 1, 0), offset: 0),
            )"
        ))
    };
    let (w, h) = (41, 81);
    let density = 0.1;
    let fog = [0.2, 0.4, 0.8];
    let background = [0.9, 0.1, 0.1];
    let hazy = scene(&format!(
        "Fog(color: ({}, {}, {}), density: {density})",
        fog[0], fog[1], fog[2]
    ));
    let frame = common::render(&device, &hazy, w, h, 0.0);
    let clear = common::render(&device, &scene(""), w, h, 0.0);
    let view = hazy.view(0.0);
    let (mut floor, mut sky) = (0, 0);
    for y in 0..h {
        let rd = camera_ray(&view, w / 2, y, w, h);
        let got = common::rgb(&frame, w / 2, y);
        let far = f64::from(hazy.file.march.max_distance);
        let want: Vec<f64> = if rd.y < -1e-3 {
            let t = -view.eye.y / rd.y;
            if t > 0.9 * far {
                continue; // past the longest ray, near the horizon
            }
            floor += 1;
            let keep = (-density * t).exp();
            // Without fog, lit to white.
            assert_eq!(common::rgb(&clear, w / 2, y), [255.0; 3], "row {y}");
            fog.iter()
                .map(|f| 255.0 * (f * (1.0 - keep) + keep))
                .collect()
        } else if rd.y > 1e-3 {
            sky += 1;
            // The fog as far as the longest ray, over the background.
            let keep = (-density * far).exp();
            fog.iter()
                .zip(background)
                .map(|(f, b)| 255.0 * (f * (1.0 - keep) + b * keep))
                .collect()
        } else {
            continue;
        };
        for c in 0..3 {
            assert!(
                (f64::from(got[c]) - want[c]).abs() <= 2.0,
                "row {y}: {got:?}, the fog says {want:?}"
            );
        }
    }
    assert!(floor > 20 && sky > 10, "{floor} floor rows, {sky} sky rows");
    // Without a colour the fog is the background.
    let plain = scene(&format!("Fog(density: {density})"));
    let frame = common::render(&device, &plain, w, h, 0.0);
    let top = common::rgb(&frame, w / 2, 0);
    assert!(
        (top[0] - 229.5).abs() <= 1.0 && (top[2] - 25.5).abs() <= 1.0,
        "{top:?}"
    );
}
