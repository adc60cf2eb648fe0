//! Distance functions on the CPU, in f64, written from each shape's
//! geometry where that is short (sphere, box, plane, torus, cylinder,
//! capsule) and otherwise from the published exact formulas, to check the
//! GPU library against.

use glam::{DVec2, DVec3};

pub fn sphere(p: DVec3, r: f64) -> f64 {
    p.length() - r
}

pub fn box3(p: DVec3, b: DVec3) -> f64 {
    let q = p.abs() - b;
    q.max(DVec3::ZERO).length() + q.max_element().min(0.0)
}

pub fn round_box(p: DVec3, b: DVec3, r: f64) -> f64 {
    box3(p, b - DVec3::splat(r)) - r
}

/// The union of the twelve edge bars of a box.
pub fn box_frame(p: DVec3, b: DVec3, e: f64) -> f64 {
    // Each bar is a box along one axis at (±b ∓ e) on the other two.
    let mut d = f64::INFINITY;
    for axis in 0..3 {
        for sa in [-1.0, 1.0] {
            for sb in [-1.0, 1.0] {
                let (a1, a2) = ((axis + 1) % 3, (axis + 2) % 3);
                let mut c = DVec3::ZERO;
                c[a1] = sa * (b[a1] - e);
                c[a2] = sb * (b[a2] - e);
                let mut half = DVec3::splat(e);
                half[axis] = b[axis];
                d = d.min(box3(p - c, half));
            }
        }
    }
    d
}

pub fn plane(p: DVec3, n: DVec3, offset: f64) -> f64 {
    p.dot(n.normalize()) - offset
}

pub fn torus(p: DVec3, major: f64, minor: f64) -> f64 {
    DVec2::new(DVec2::new(p.x, p.z).length() - major, p.y).length() - minor
}

/// Distance to the arc of the torus within `angle` of +Y in the XY plane,
/// minus the tube radius: the nearest point of the arc is the nearest
/// point of the circle when it lies on the arc, else an end point.
pub fn capped_torus(p: DVec3, major: f64, minor: f64, angle_deg: f64) -> f64 {
    let a = angle_deg.to_radians();
    let q = DVec3::new(p.x.abs(), p.y, p.z);
    let theta = q.x.atan2(q.y); // angle from +Y
    let on_arc = if theta <= a {
        let c = DVec2::new(q.x, q.y).normalize_or_zero() * major;
        (q - DVec3::new(c.x, c.y, 0.0)).length()
    } else {
        let end = DVec3::new(a.sin() * major, a.cos() * major, 0.0);
        (q - end).length()
    };
    on_arc - minor
}

pub fn cylinder(p: DVec3, r: f64) -> f64 {
    DVec2::new(p.x, p.z).length() - r
}

pub fn capped_cylinder(p: DVec3, r: f64, h: f64) -> f64 {
    let d = DVec2::new(DVec2::new(p.x, p.z).length(), p.y).abs() - DVec2::new(r, h);
    d.max_element().min(0.0) + d.max(DVec2::ZERO).length()
}

pub fn capsule(p: DVec3, a: DVec3, b: DVec3, r: f64) -> f64 {
    let (pa, ba) = (p - a, b - a);
    let h = (pa.dot(ba) / ba.dot(ba)).clamp(0.0, 1.0);
    (pa - ba * h).length() - r
}

/// Capped cone along Y in the (radial, height) half plane: the distance
/// to its profile polygon, negative inside.
pub fn cone(p: DVec3, r1: f64, r2: f64, h: f64) -> f64 {
    let q = DVec2::new(DVec2::new(p.x, p.z).length(), p.y);
    let poly = [
        DVec2::new(0.0, -h),
        DVec2::new(r1, -h),
        DVec2::new(r2, h),
        DVec2::new(0.0, h),
    ];
    // The axis (the last edge) is not a boundary of the solid.
    polygon_2d(q, &poly, 3)
}

/// Signed distance to a convex polygon (counter-clockwise) in 2D; edge
/// `skip` (if in range) counts for inside/outside but not for distance.
fn polygon_2d(q: DVec2, poly: &[DVec2], skip: usize) -> f64 {
    let mut d = f64::INFINITY;
    let mut inside = true;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (e, w) = (b - a, q - a);
        let t = (w.dot(e) / e.dot(e)).clamp(0.0, 1.0);
        if i != skip {
            d = d.min((w - e * t).length());
        }
        if e.perp_dot(w) < 0.0 {
            inside = false;
        }
    }
    if inside {
        -d
    } else {
        d
    }
}

/// Octahedron |x|+|y|+|z| = s: exact distance via the nearest point on
/// its faces, edges or vertices in the positive octant.
pub fn octahedron(p: DVec3, s: f64) -> f64 {
    let q = p.abs();
    let m = q.x + q.y + q.z - s;
    // Inside: distance to the face plane (all faces are equally inclined).
    if m <= 0.0 {
        return m / 3f64.sqrt();
    }
    // Outside: nearest point on the triangle (s,0,0), (0,s,0), (0,0,s).
    triangle_distance(
        q,
        DVec3::new(s, 0.0, 0.0),
        DVec3::new(0.0, s, 0.0),
        DVec3::new(0.0, 0.0, s),
    )
}

/// Distance from p to a triangle.
fn triangle_distance(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let n = (b - a).cross(c - a).normalize();
    let proj = p - n * (p - a).dot(n);
    let inside = [(a, b), (b, c), (c, a)]
        .iter()
        .all(|(u, v)| (*v - *u).cross(proj - *u).dot(n) >= 0.0);
    if inside {
        return (p - proj).length();
    }
    [(a, b), (b, c), (c, a)]
        .iter()
        .map(|(u, v)| {
            let e = *v - *u;
            let t = ((p - *u).dot(e) / e.dot(e)).clamp(0.0, 1.0);
            (p - (*u + e * t)).length()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Hexagonal prism along Z: a regular hexagon of apothem `r` (flat sides
/// at ±r on Y), half length `h`.
pub fn hex_prism(p: DVec3, r: f64, h: f64) -> f64 {
    let circ = r / (30f64.to_radians().cos());
    let hex: Vec<DVec2> = (0..6)
        .map(|i| {
            let a = (i as f64) * 60f64.to_radians();
            DVec2::new(a.cos(), a.sin()) * circ
        })
        .collect();
    let d2 = polygon_2d(DVec2::new(p.x, p.y), &hex, usize::MAX);
    let d = DVec2::new(d2, p.z.abs() - h);
    d.max_element().min(0.0) + d.max(DVec2::ZERO).length()
}

/// Menger sponge reference: the same iteration as the shader, in f64.
pub fn menger(p: DVec3, s: f64, iterations: u32) -> (f64, f64) {
    let (d, level, _) = menger_margin(p, s, iterations);
    (d, level)
}

/// Also returns the smallest gap between a carving's distance and the
/// distance it was compared with: where it is tiny, f32 and f64 may pick
/// different levels for the same distance.
pub fn menger_margin(p: DVec3, s: f64, iterations: u32) -> (f64, f64, f64) {
    let p = p / s;
    let mut d = box3(p, DVec3::ONE);
    let mut level = 0.0;
    let mut scale = 1.0;
    let mut margin = f64::INFINITY;
    for i in 0..iterations {
        let a = (p * scale).rem_euclid(DVec3::splat(2.0)) - DVec3::ONE;
        scale *= 3.0;
        let r = (DVec3::ONE - 3.0 * a.abs()).abs();
        let c = (r.x.max(r.y).min(r.y.max(r.z)).min(r.z.max(r.x)) - 1.0) / scale;
        margin = margin.min((c - d).abs());
        if c > d {
            d = c;
            level = f64::from(i + 1);
        }
    }
    (d * s, level, margin * s)
}

/// Rotates p by `deg` degrees about a unit axis (Rodrigues).
pub fn rotate(p: DVec3, axis: DVec3, deg: f64) -> DVec3 {
    let k = axis.normalize();
    let (s, c) = deg.to_radians().sin_cos();
    p * c + k.cross(p) * s + k * k.dot(p) * (1.0 - c)
}
