//! The distance-function library, checked on the GPU through the probe
//! kernel: each primitive against its distance computed on the CPU (in
//! f64), each combination and domain operator likewise, materials through
//! CSG, and the invariant of them all: no distance ever exceeds the true
//! one (Lipschitz constant at most 1).

use crate::common;

use common::reference as r;
use glam::DVec3;

/// Compares GPU distances with a reference at a few hundred points, half
/// of them near the surface (where mistakes in a formula show most).
fn check(name: &str, root: &str, reference: impl Fn(DVec3) -> f64) {
    let device = common::device();
    let scene = common::scene(&format!("Scene(root: {root})"));
    let mut pts = common::points(400, [0.0; 3], 2.2, name.len() as u64);
    // Points pulled onto the surface along the reference's own gradient.
    let near: Vec<[f32; 3]> = pts
        .iter()
        .take(200)
        .map(|p| {
            let mut q = DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
            for _ in 0..4 {
                let h = 1e-5;
                let g = DVec3::new(
                    reference(q + DVec3::X * h) - reference(q - DVec3::X * h),
                    reference(q + DVec3::Y * h) - reference(q - DVec3::Y * h),
                    reference(q + DVec3::Z * h) - reference(q - DVec3::Z * h),
                ) / (2.0 * h);
                q -= g.normalize_or_zero() * reference(q) * 0.97;
            }
            [q.x as f32, q.y as f32, q.z as f32]
        })
        .collect();
    pts.extend(near);
    let got = common::probe(&device, &scene, &pts);
    let mut worst = (0.0f64, [0.0f32; 3], 0.0f64, 0.0f32);
    for (p, s) in pts.iter().zip(&got) {
        let want = reference(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64));
        let err = (s.distance as f64 - want).abs();
        if err > worst.0 {
            worst = (err, *p, want, s.distance);
        }
        assert_eq!(
            s.distance, s.material_distance,
            "{name}: mapD and mapM disagree at {p:?}"
        );
    }
    let (err, p, want, got) = worst;
    assert!(
        err < 2e-4,
        "{name}: at {p:?} the GPU gives {got}, the reference {want} (error {err:e})"
    );
}

#[test]
fn primitives_match_their_exact_distances() {
    check("sphere", "Sphere(radius: 1.1)", |p| r::sphere(p, 1.1));
    check("box", "Box(size: (1, 0.5, 0.8))", |p| {
        r::box3(p, DVec3::new(1.0, 0.5, 0.8))
    });
    check(
        "round box",
        "RoundBox(size: (1, 0.5, 0.8), radius: 0.2)",
        |p| r::round_box(p, DVec3::new(1.0, 0.5, 0.8), 0.2),
    );
    check(
        "box frame",
        "BoxFrame(size: (1, 0.8, 0.6), thickness: 0.1)",
        |p| r::box_frame(p, DVec3::new(1.0, 0.8, 0.6), 0.1),
    );
    check("plane", "Plane(normal: (1, 2, -0.5), offset: 0.3)", |p| {
        r::plane(p, DVec3::new(1.0, 2.0, -0.5), 0.3)
    });
    check("torus", "Torus(major: 1, minor: 0.3)", |p| {
        r::torus(p, 1.0, 0.3)
    });
    check(
        "capped torus",
        "CappedTorus(major: 1, minor: 0.25, angle: 120)",
        |p| r::capped_torus(p, 1.0, 0.25, 120.0),
    );
    check("cylinder", "Cylinder(radius: 0.7)", |p| r::cylinder(p, 0.7));
    check(
        "capped cylinder",
        "CappedCylinder(radius: 0.7, height: 1.2)",
        |p| r::capped_cylinder(p, 0.7, 1.2),
    );
    check(
        "capsule",
        "Capsule(a: (-0.5, -0.8, 0.2), b: (0.6, 0.9, -0.1), radius: 0.4)",
        |p| {
            r::capsule(
                p,
                DVec3::new(-0.5, -0.8, 0.2),
                DVec3::new(0.6, 0.9, -0.1),
                0.4,
            )
        },
    );
    check("cone", "Cone(bottom: 1, top: 0.3, height: 0.9)", |p| {
        r::cone(p, 1.0, 0.3, 0.9)
    });
    check("pointed cone", "Cone(bottom: 0.8, height: 1)", |p| {
        r::cone(p, 0.8, 0.0, 1.0)
    });
    check("octahedron", "Octahedron(size: 1.2)", |p| {
        r::octahedron(p, 1.2)
    });
    check("hex prism", "HexPrism(radius: 0.8, height: 1.1)", |p| {
        r::hex_prism(p, 0.8, 1.1)
    });
    check("menger", "Menger(size: 1.3, iterations: 3)", |p| {
        r::menger(p, 1.3, 3).0
    });
}

#[test]
fn combinations_and_transforms_match() {
    let a = |p: DVec3| r::sphere(p - DVec3::new(0.4, 0.0, 0.0), 0.8);
    let b = |p: DVec3| r::box3(p + DVec3::new(0.3, 0.1, 0.0), DVec3::new(0.6, 0.7, 0.5));
    let sa = "Translate(by: (0.4, 0, 0), of: Sphere(radius: 0.8))";
    let sb = "Translate(by: (-0.3, -0.1, 0), of: Box(size: (0.6, 0.7, 0.5)))";
    check("union", &format!("Union([{sa}, {sb}])"), |p| a(p).min(b(p)));
    check(
        "intersection",
        &format!("Intersection([{sa}, {sb}])"),
        |p| a(p).max(b(p)),
    );
    check("subtraction", &format!("Subtraction([{sa}, {sb}])"), |p| {
        a(p).max(-b(p))
    });
    let k = 0.3;
    let smin = |x: f64, y: f64| {
        let h = (0.5 + 0.5 * (y - x) / k).clamp(0.0, 1.0);
        y + (x - y) * h - k * h * (1.0 - h)
    };
    check(
        "smooth union",
        &format!("SmoothUnion(radius: 0.3, of: [{sa}, {sb}])"),
        |p| smin(a(p), b(p)),
    );
    check(
        "smooth intersection",
        &format!("SmoothIntersection(radius: 0.3, of: [{sa}, {sb}])"),
        |p| -smin(-a(p), -b(p)),
    );
    check(
        "smooth subtraction",
        &format!("SmoothSubtraction(radius: 0.3, of: [{sa}, {sb}])"),
        |p| -smin(-a(p), b(p)),
    );
    check("round", &format!("Round(radius: 0.15, of: {sb})"), |p| {
        b(p) - 0.15
    });
    check("onion", &format!("Onion(thickness: 0.1, of: {sa})"), |p| {
        a(p).abs() - 0.1
    });
    check(
        "blend",
        &format!("Blend(amount: 0.3, a: {sa}, b: {sb})"),
        |p| 0.7 * a(p) + 0.3 * b(p),
    );
    check(
        "rotate",
        "Rotate(axis: (1, 1, 0), degrees: 40, of: Box(size: (1, 0.3, 0.5)))",
        |p| {
            r::box3(
                r::rotate(p, DVec3::new(1.0, 1.0, 0.0), -40.0),
                DVec3::new(1.0, 0.3, 0.5),
            )
        },
    );
    check(
        "scale",
        "Scale(factor: 0.5, of: Torus(major: 2, minor: 0.6))",
        |p| r::torus(p / 0.5, 2.0, 0.6) * 0.5,
    );
}

#[test]
fn domain_operators_match() {
    let cell = |v: f64, period: f64| {
        if period > 0.0 {
            v - period * (v / period).round()
        } else {
            v
        }
    };
    check(
        "repeat",
        "Repeat(period: (2, 0, 3), of: Sphere(radius: 0.5))",
        |p| r::sphere(DVec3::new(cell(p.x, 2.0), p.y, cell(p.z, 3.0)), 0.5),
    );
    check(
        "bounded repeat",
        "RepeatBounded(period: (1.5, 0, 0), limit: (1, 0, 0), of: Sphere(radius: 0.4))",
        |p| {
            let k = (p.x / 1.5).round().clamp(-1.0, 1.0);
            r::sphere(DVec3::new(p.x - 1.5 * k, p.y, p.z), 0.4)
        },
    );
    // A sphere elongated along Y is a capsule; along X and Z, a disc with a
    // rounded rim (the distance of the point moved into the clamp).
    check(
        "elongate",
        "Elongate(by: (0, 1, 0), of: Sphere(radius: 0.5))",
        |p| {
            r::capsule(
                p,
                DVec3::new(0.0, -1.0, 0.0),
                DVec3::new(0.0, 1.0, 0.0),
                0.5,
            )
        },
    );
    check(
        "elongate two axes",
        "Elongate(by: (0.7, 0, 0.4), of: Sphere(radius: 0.3))",
        |p| {
            let h = DVec3::new(0.7, 0.0, 0.4);
            r::sphere(p - p.clamp(-h, h), 0.3)
        },
    );
    // A stretched sphere: the sphere's distance at the unstretched point
    // times the smallest factor (a bound, below the ellipsoid's distance).
    check(
        "stretch",
        "Stretch(by: (1, 2, 0.5), of: Sphere(radius: 0.6))",
        |p| r::sphere(p / DVec3::new(1.0, 2.0, 0.5), 0.6) * 0.5,
    );
    check(
        "mirror",
        "Mirror(axes: [X, Z], of: Translate(by: (0.8, 0, 0.5), of: Sphere(radius: 0.3)))",
        |p| {
            r::sphere(
                DVec3::new(p.x.abs(), p.y, p.z.abs()) - DVec3::new(0.8, 0.0, 0.5),
                0.3,
            )
        },
    );
    check(
        "polar",
        "Polar(count: 6, of: Translate(by: (1.4, 0, 0), of: Sphere(radius: 0.3)))",
        |p| {
            // The distance to the nearest of the six copies.
            (0..6)
                .map(|i| {
                    let a = i as f64 * std::f64::consts::TAU / 6.0;
                    r::sphere(p - DVec3::new(1.4 * a.cos(), 0.0, 1.4 * a.sin()), 0.3)
                })
                .fold(f64::INFINITY, f64::min)
        },
    );
}

/// Twist: within the cylinder its box reaches, each slice is the box
/// turned as `Rotate` turns it by rate × y degrees, its distance divided
/// by the twist's stretch; outside, the distance to the cylinder and the
/// projected point's added as squares (`twistDistance`).
#[test]
fn twist_turns_each_slice_as_rotate_would() {
    let size = DVec3::new(0.3, 1.0, 0.6);
    let reach = 0.3f64.hypot(0.6);
    let rate = 50.0f64;
    let a = rate.to_radians() * reach;
    let stretch = 0.5 * (a + (a * a + 4.0).sqrt());
    assert!(
        (f64::from(marcher::scene::lipschitz::twist_stretch(50.0, reach as f32)) - stretch).abs()
            < 1e-6
    );
    check(
        "twist",
        "Twist(rate: 50, of: Box(size: (0.3, 1, 0.6)))",
        |p| {
            turned(p, DVec3::Y, reach, |q| {
                r::box3(r::rotate(q, DVec3::Y, -rate * q.y), size) / stretch
            })
        },
    );
}

/// A twist's or bend's distance (`ontoCylinder` and `turnedDistance` in
/// inc/sdf.glsl): within `reach` of the axis the turned distance `inside`
/// gives; outside, p moved onto the cylinder and the way there added as
/// squares to what is left of the distance there.
fn turned(p: DVec3, axis: DVec3, reach: f64, inside: impl Fn(DVec3) -> f64) -> f64 {
    let along = axis * p.dot(axis);
    let across = p - along;
    let outside = (across.length() - reach).max(0.0);
    if outside > 0.0 {
        let q = along + across * (reach / across.length());
        outside.hypot(inside(q).max(0.0))
    } else {
        inside(p)
    }
}

/// Bend: each slice at x is the box turned about Z by rate × x degrees,
/// over the bend's stretch, and outside the cylinder about Z as the twist.
#[test]
fn bend_turns_each_slice_about_z() {
    let size = DVec3::new(1.0, 0.2, 0.3);
    let reach = 1.0f64.hypot(0.2);
    let rate = 40.0f64;
    let stretch = 1.0 + rate.to_radians() * reach;
    check(
        "bend",
        "Bend(rate: 40, of: Box(size: (1, 0.2, 0.3)))",
        |p| {
            turned(p, DVec3::Z, reach, |q| {
                r::box3(r::rotate(q, DVec3::Z, -rate * q.x), size) / stretch
            })
        },
    );
}

/// Displace moves a sphere's surface by at most its amount, and its
/// distance is the displaced field over 1 + 3 sqrt(3) amount / scale.
#[test]
fn displace_stays_within_its_amount() {
    let device = common::device();
    let scene =
        common::scene("Scene(root: Displace(amount: 0.1, scale: 0.25, of: Sphere(radius: 1)))");
    let l = 1.0 + 3.0 * 3f64.sqrt() * 0.1 / 0.25;
    let pts = common::points(3000, [0.0; 3], 1.8, 5);
    let got = common::probe(&device, &scene, &pts);
    let mut moved = 0.0f64;
    for (p, s) in pts.iter().zip(&got) {
        let q = DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64);
        let undisplaced = r::sphere(q, 1.0);
        let noise = f64::from(s.distance) * l - undisplaced;
        assert!(noise.abs() <= 0.1 + 1e-4, "at {p:?} moved by {noise}");
        moved = moved.max(noise.abs());
    }
    // Not a sphere: the noise moves it by a good part of its amount.
    assert!(moved > 0.05, "moved by at most {moved}");
}

const BOUNDED: [&str; 17] = [
    "Ellipsoid(radii: (1.2, 0.5, 0.8))",
    "Menger(size: 1.2, iterations: 4)",
    "SmoothUnion(radius: 0.5, of: [Sphere(radius: 0.7), Translate(by: (0.9, 0, 0), of: Box(size: (0.5, 0.5, 0.5)))])",
    "SmoothSubtraction(radius: 0.2, of: [Box(size: (1, 1, 1)), Sphere(radius: 1.2)])",
    "Blend(amount: 0.5, a: Octahedron(size: 1), b: Torus(major: 1, minor: 0.2))",
    "Scale(factor: 0.3, of: Onion(thickness: 0.05, of: Sphere(radius: 2)))",
    "Polar(count: 7, of: Translate(by: (1, 0, 0), of: Box(size: (0.2, 0.3, 0.2))))",
    "Rotate(axis: (0, 1, 1), degrees: 77, of: HexPrism(radius: 0.5, height: 1))",
    "CappedTorus(major: 1, minor: 0.2, angle: 60)",
    "Cone(bottom: 1, top: 0, height: 1)",
    "BoxFrame(size: (1, 1, 1), thickness: 0.05)",
    "Subtraction([Menger(size: 1, iterations: 2), Cylinder(radius: 0.3)])",
    "Twist(rate: 90, of: Box(size: (0.3, 1.2, 0.7)))",
    "Twist(rate: -200, of: Translate(by: (0.4, 0, 0), of: Torus(major: 0.5, minor: 0.15)))",
    "Displace(amount: 0.15, scale: 0.3, of: Box(size: (0.8, 0.8, 0.8)))",
    "Bend(rate: 60, of: Box(size: (1.2, 0.15, 0.3)))",
    "Bend(rate: -150, of: Translate(by: (0, 0.3, 0), of: Capsule(a: (-0.8, 0, 0), b: (0.8, 0, 0), radius: 0.2)))",
];

/// The invariant itself: around a point at distance d from the scene, the
/// ball of radius d holds no surface (every point in it is outside), and
/// around a point at depth d the ball is all inside. Checked at sample
/// points in each ball, for every node that is only a bound, and for the
/// Mandelbulb's estimate outside the set.
#[test]
fn no_distance_reaches_past_a_surface() {
    let device = common::device();
    let mut roots: Vec<&str> = BOUNDED.to_vec();
    roots.push("Mandelbulb(power: 8, iterations: 8)");
    for root in roots {
        let fractal = root.starts_with("Mandelbulb");
        let scene = common::scene(&format!("Scene(root: {root})"));
        let centres = common::points(300, [0.0; 3], 1.6, 17);
        let d = common::probe(&device, &scene, &centres);
        // 20 points in each centre's ball, scaled to just inside it.
        let offsets = common::points(300 * 20, [0.0; 3], 1.0, 23);
        let mut inner = Vec::new();
        for (i, o) in offsets.iter().enumerate() {
            let c = centres[i / 20];
            let r = d[i / 20].distance.abs() * 0.995;
            let l = (o[0] * o[0] + o[1] * o[1] + o[2] * o[2]).sqrt().max(1e-6);
            let s = r / l.max(1.0);
            inner.push([c[0] + o[0] * s, c[1] + o[1] * s, c[2] + o[2] * s]);
        }
        let di = common::probe(&device, &scene, &inner);
        for (i, q) in di.iter().enumerate() {
            let outside = d[i / 20].distance > 0.0;
            if fractal && !outside {
                continue; // the estimate is no distance inside the set
            }
            assert!(
                (q.distance > -1e-5) == outside || q.distance.abs() < 1e-5,
                "{root}: {:?} at distance {} from {:?} is on the wrong side ({})",
                inner[i],
                d[i / 20].distance,
                centres[i / 20],
                q.distance
            );
        }
    }
}

/// A stronger property of all but the fractal estimate: |d(a) - d(b)| <=
/// |a - b| for nearby pairs (Lipschitz constant at most 1), which with d = 0
/// on the surface keeps every step inside empty space.
#[test]
fn no_node_changes_faster_than_distance() {
    let device = common::device();
    let roots = [
        "Octahedron(size: 1)",
        "Torus(major: 1, minor: 0.3)",
        "RoundBox(size: (1, 0.5, 0.7), radius: 0.1)",
        "Union([Sphere(radius: 0.5), Translate(by: (0.7, 0.2, 0), of: Box(size: (0.4, 0.4, 0.4)))])",
        "Repeat(period: (1.5, 0, 1.5), of: Sphere(radius: 0.4))",
        "Mirror(axes: [Y], of: Translate(by: (0, 0.6, 0), of: Sphere(radius: 0.4)))",
    ];
    for root in roots.iter().chain(&BOUNDED) {
        let scene = common::scene(&format!("Scene(root: {root})"));
        let a = common::points(2000, [0.0; 3], 1.6, 7);
        let dirs = common::points(2000, [0.0; 3], 1.0, 11);
        let step = 0.02f32;
        let b: Vec<[f32; 3]> = a
            .iter()
            .zip(&dirs)
            .map(|(p, d)| {
                let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-6);
                [
                    p[0] + step * d[0] / l,
                    p[1] + step * d[1] / l,
                    p[2] + step * d[2] / l,
                ]
            })
            .collect();
        let da = common::probe(&device, &scene, &a);
        let db = common::probe(&device, &scene, &b);
        let worst = da
            .iter()
            .zip(&db)
            .map(|(x, y)| (x.distance - y.distance).abs() / step)
            .fold(0.0f32, f32::max);
        assert!(
            worst <= 1.0 + 2e-3,
            "{root}: distance changes {worst:.4} times as fast as the point moves"
        );
    }
}

#[test]
fn the_ellipsoid_is_inside_where_its_equation_says() {
    let device = common::device();
    let scene = common::scene("Scene(root: Ellipsoid(radii: (1.2, 0.5, 0.8)))");
    let pts = common::points(1000, [0.0; 3], 1.5, 3);
    for (p, s) in pts.iter().zip(common::probe(&device, &scene, &pts)) {
        let k = (p[0] / 1.2).powi(2) + (p[1] / 0.5).powi(2) + (p[2] / 0.8).powi(2);
        if (k - 1.0).abs() > 1e-3 {
            assert_eq!(s.distance < 0.0, k < 1.0, "at {p:?}: {}", s.distance);
        }
    }
}

#[test]
fn materials_pass_through_csg() {
    let device = common::device();
    let scene = common::scene(
        r#"Scene(
            materials: { "a": (color: (1, 0, 0)), "b": (color: (0, 1, 0)), "c": (color: (0, 0, 1)) },
            root: Union([
                Subtraction([
                    Material(name: "a", of: Box(size: (1, 1, 1))),
                    Material(name: "b", of: Sphere(radius: 0.6)),
                ]),
                Translate(by: (4, 0, 0), of: Material(name: "c", of: Union([
                    Sphere(radius: 0.5),
                    Translate(by: (0, 2, 0), of: Material(name: "a", of: Sphere(radius: 0.5))),
                ]))),
                Translate(by: (-4, 0, 0), of: SmoothUnion(radius: 0.5, of: [
                    Translate(by: (-0.5, 0, 0), of: Material(name: "b", of: Sphere(radius: 0.5))),
                    Translate(by: (0.5, 0, 0), of: Material(name: "c", of: Sphere(radius: 0.5))),
                ])),
                Translate(by: (0, -4, 0), of: Sphere(radius: 0.5)),
            ]),
        )"#,
    );
    let cases: [([f32; 3], f32, &str); 7] = [
        ([1.05, 0.0, 0.0], 0.0, "the box's face is the box's"),
        ([0.0, 0.0, 0.0], 1.0, "the carved cavity is the sphere's"),
        ([4.0, 0.55, 0.0], 2.0, "a shape below a material takes it"),
        (
            [4.0, 2.55, 0.0],
            0.0,
            "an inner material wins over an outer one",
        ),
        ([-4.7, 0.3, 0.0], 1.0, "a smooth union is b's near b"),
        ([-3.3, 0.3, 0.0], 2.0, "and c's near c"),
        ([0.0, -3.4, 0.0], -1.0, "no material anywhere above: none"),
    ];
    let pts: Vec<[f32; 3]> = cases.iter().map(|c| c.0).collect();
    for (s, (p, want, why)) in common::probe(&device, &scene, &pts).iter().zip(cases) {
        assert_eq!(s.material, want, "{why} (at {p:?})");
    }
}

#[test]
fn the_sponge_reports_the_level_that_carved_it() {
    let device = common::device();
    let scene = common::scene("Scene(root: Menger(size: 1, iterations: 3))");
    let pts = common::points(500, [0.0; 3], 1.2, 5);
    let mut seen = [false; 4];
    for (p, s) in pts.iter().zip(common::probe(&device, &scene, &pts)) {
        let (d, level, margin) =
            r::menger_margin(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64), 1.0, 3);
        if margin > 1e-4 {
            assert!((s.distance as f64 - d).abs() < 1e-5, "at {p:?}");
            assert_eq!(s.trap as f64, level, "at {p:?}");
            seen[level as usize] = true;
        }
    }
    assert!(
        seen.iter().all(|s| *s),
        "not every level was sampled: {seen:?}"
    );
}

/// `Pick` in a repetition: each cell keeps the child `cell_pick` says (the
/// shader's hash and the CPU's agree), both children appear, and a cell
/// reached as a neighbour's copy (a child wider than its cell) makes the
/// same pick as from inside it.
#[test]
fn a_pick_keeps_one_child_per_cell_by_its_index() {
    use marcher::scene::codegen::cell_pick;
    let device = common::device();
    let radii = [0.2f32, 0.4, 0.6];
    let pick = format!(
        "Pick([{}])",
        radii
            .iter()
            .map(|r| format!("Sphere(radius: {r})"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    // Inside its cell (period 2) and reaching past it (a child offset to
    // the cell wall, so the neighbours' copies are evaluated too).
    for (offset, root) in [
        (0.0, format!("Repeat(period: (2, 0, 2), of: {pick})")),
        (
            0.9,
            format!("Repeat(period: (2, 0, 2), of: Translate(by: (0.9, 0, 0), of: {pick}))"),
        ),
    ] {
        let scene = common::scene(&format!("Scene(root: {root})"));
        let mut points = Vec::new();
        let mut cells = Vec::new();
        for x in -4..4 {
            for z in -4..4 {
                // Above the sphere's centre: the distance is 0.9 - radius
                // (no other copy is nearer there).
                points.push([2.0 * x as f32 + offset, 0.9, 2.0 * z as f32]);
                cells.push([x, 0, z]);
            }
        }
        // Past the cell wall, in the next cell: the nearest sphere is
        // still this cell's, reached as the neighbour's copy (0.7 from its
        // centre; the next cell's is 1.3 away, never nearer).
        let mut expect: Vec<f32> = vec![0.9; points.len()];
        if offset > 0.0 {
            for x in -4..4 {
                for z in -4..4 {
                    points.push([2.0 * x as f32 + 1.6, 0.0, 2.0 * z as f32]);
                    cells.push([x, 0, z]);
                    expect.push(0.7);
                }
            }
        }
        let got = common::probe(&device, &scene, &points);
        let mut seen = [0; 3];
        for ((s, c), e) in got.iter().zip(&cells).zip(&expect) {
            let want = cell_pick(*c, 3) as usize;
            seen[want] += 1;
            assert!(
                (s.distance - (e - radii[want])).abs() < 1e-4,
                "cell {c:?} (offset {offset}): distance {}, its pick is {want}",
                s.distance
            );
        }
        assert!(seen.iter().all(|n| *n >= 10), "picks {seen:?}");
    }
}

/// CellScale scales each cell's copy by its own factor from the cell's
/// hash (`cell_value`, salt 2): above each sphere's centre the distance is
/// 0.9 - 0.5 f; the factors spread over the range.
#[test]
fn cell_scale_gives_each_cell_its_own_size() {
    use marcher::scene::codegen::cell_value;
    let device = common::device();
    let scene = common::scene(
        "Scene(root: Repeat(period: (2, 0, 2), of: CellScale(min: 0.4, max: 1.2, of: Sphere(radius: 0.5))))",
    );
    let mut points = Vec::new();
    let mut cells = Vec::new();
    for x in -5..5 {
        for z in -5..5 {
            points.push([2.0 * x as f32, 0.9, 2.0 * z as f32]);
            cells.push([x, 0, z]);
        }
    }
    let got = common::probe(&device, &scene, &points);
    let (mut lo, mut hi) = (f32::INFINITY, 0.0f32);
    for (s, c) in got.iter().zip(&cells) {
        let f = 0.4 + 0.8 * cell_value(*c, 2);
        lo = lo.min(f);
        hi = hi.max(f);
        assert!(
            (s.distance - (0.9 - 0.5 * f)).abs() < 1e-4,
            "cell {c:?}: distance {}, its factor {f}",
            s.distance
        );
    }
    assert!(hi - lo > 0.5, "factors from {lo} to {hi}");
}

/// A PerCell texture gives each cell of the repetition one colour of its
/// palette, read back as the albedo AOV of a grid of spheres seen from
/// above: every hit is one of the colours, each colour a good share.
#[test]
fn per_cell_colours_each_cell_from_its_palette() {
    let device = common::device();
    let palette = [[1.0f32, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut scene = common::scene(
        "Scene(camera: LookAt(eye: (0.01, 30, 0), target: (0, 0, 0), fov: 60), \
         materials: {\"paint\": (color: (1, 1, 1), texture: PerCell(colors: [(1, 0, 0), (0, 1, 0), (0, 0, 1)]))}, \
         root: Repeat(period: (2, 0, 2), of: Material(name: \"paint\", of: Sphere(radius: 0.8))))",
    );
    scene.file.aov = true;
    let frame = common::render(&device, &scene, 96, 96, 1.0);
    let albedo = &frame.aov.as_ref().unwrap().albedo;
    let mut count = [0usize; 3];
    for a in albedo.iter().filter(|a| a[3] > 0.5) {
        let k = palette
            .iter()
            .position(|c| (0..3).all(|i| (c[i] - a[i]).abs() < 1e-3))
            .unwrap_or_else(|| panic!("albedo {a:?} is none of the palette"));
        count[k] += 1;
    }
    let hits: usize = count.iter().sum();
    assert!(hits > 96 * 96 / 4, "{hits} hits");
    assert!(
        count.iter().all(|&n| n * 6 > hits),
        "colours {count:?} of {hits} hits"
    );
}

/// Revolved and extruded 2D profiles, each against the exact distance of
/// the 3D shape it makes (a revolved rectangle is a capped cylinder, an
/// offset circle a torus, an extruded rectangle a box) and against the
/// formula for a polygon's prism; 2D operations too.
#[test]
fn profiles_revolved_and_extruded_match_their_shapes() {
    let boxd = |q: DVec3, b: DVec3| {
        let d = q.abs() - b;
        d.max(DVec3::ZERO).length() + d.x.max(d.y.max(d.z)).min(0.0)
    };
    check(
        "revolved rectangle",
        "Revolve(of: Rect(size: (0.5, 1)))",
        |p| {
            let d = glam::DVec2::new(glam::DVec2::new(p.x, p.z).length() - 0.5, p.y.abs() - 1.0);
            d.max(glam::DVec2::ZERO).length() + d.x.max(d.y).min(0.0)
        },
    );
    check(
        "revolved offset circle",
        "Revolve(offset: 1, of: Circle(radius: 0.25))",
        |p| glam::DVec2::new(glam::DVec2::new(p.x, p.z).length() - 1.0, p.y).length() - 0.25,
    );
    check(
        "extruded rectangle",
        "Extrude(height: 0.3, of: Rect(size: (0.8, 0.5)))",
        |p| boxd(p, DVec3::new(0.8, 0.5, 0.3)),
    );
    // A square as a polygon, extruded: the box again.
    check(
        "extruded polygon",
        "Extrude(height: 0.4, of: Polygon(points: [(-0.6, -0.6), (0.6, -0.6), (0.6, 0.6), (-0.6, 0.6)]))",
        |p| boxd(p, DVec3::new(0.6, 0.6, 0.4)),
    );
    // 2D operations: a square minus a moved square, revolved.
    check(
        "revolved 2D subtraction",
        "Revolve(of: Subtraction2D([Rect(size: (1, 1)), Translate2D(by: (1, 1), of: Rect(size: (0.5, 0.5)))]))",
        |p| {
            let q = glam::DVec2::new(glam::DVec2::new(p.x, p.z).length(), p.y);
            let rect = |q: glam::DVec2, b: glam::DVec2| {
                let d = q.abs() - b;
                d.max(glam::DVec2::ZERO).length() + d.x.max(d.y).min(0.0)
            };
            rect(q, glam::DVec2::splat(1.0)).max(-rect(q - glam::DVec2::splat(1.0), glam::DVec2::splat(0.5)))
        },
    );
}
