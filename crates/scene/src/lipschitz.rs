//! The deformations' Lipschitz bounds: how much a twist, a bend or a
//! displacement can stretch a length, which its distance is divided by so
//! that it stays a lower bound (the code generator divides, `validate`
//! refuses a stretch past `MAX_STRETCH`, `check` measures it).

use super::bounds;
use super::types::Node;

/// A twist's or bend's reach from its axis (from its shape's bounds) and
/// the stretch its distance is divided by; None for other nodes and for a
/// shape without bounds.
pub fn turn(node: &Node) -> Option<(f32, f32)> {
    match node {
        Node::Twist { rate, .. } | Node::Bend { rate, .. } => turn_at(node, rate.value()),
        _ => None,
    }
}

/// `turn` with the rate at `rate` degrees a unit (a moving rate's, at a
/// frame's time or at its steepest).
pub fn turn_at(node: &Node, rate: f32) -> Option<(f32, f32)> {
    match node {
        Node::Twist { of, .. } => {
            let reach = bounds::axial_reach(&bounds::bounds(of)?);
            Some((reach, twist_stretch(rate, reach)))
        }
        Node::Bend { of, .. } => {
            let reach = bounds::z_reach(&bounds::bounds(of)?);
            Some((reach, bend_stretch(rate, reach)))
        }
        _ => None,
    }
}

/// The most a twist of `rate` degrees per unit stretches a length within
/// `reach` of its axis, which its distance is divided by. Untwisting moves
/// a point across the slice by rate (radians) times its radius for each
/// unit it moves along the axis: a shear by a = rate r, whose largest
/// singular value is (a + sqrt(a^2 + 4)) / 2 (the often quoted
/// sqrt(1 + a^2) is the longest column, not the most it stretches).
pub fn twist_stretch(rate: f32, reach: f32) -> f32 {
    let a = (rate.to_radians() * reach).abs();
    0.5 * (a + (a * a + 4.0).sqrt())
}

/// The most a bend of `rate` degrees per unit stretches a length within
/// `reach` of its axis: unbending adds to a step along X the turn's
/// rate (radians) times the point's offset across, a rank-one change
/// I + a w e_x^T with |a| <= rate r, at most 1 + rate r long, and that
/// long where w lies along X (at x = 0, |y| = reach).
pub fn bend_stretch(rate: f32, reach: f32) -> f32 {
    1.0 + (rate.to_radians() * reach).abs()
}

/// What `Displace` divides by: 1 plus the noise's steepest slope
/// (3 sqrt(3) per lattice unit, `valueNoise` in sdf.glsl) times the amount
/// over the scale.
pub fn displace_stretch(amount: f32, scale: f32) -> f32 {
    1.0 + 3.0 * 3f32.sqrt() * amount / scale
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The twist's stretch is the most its untwisting map lengthens a
    /// step: in the slice's radial, tangential and axial directions its
    /// Jacobian is the identity with a = rate r added where a step along
    /// the axis moves the point tangentially. The longest |J v| over unit
    /// steps v, searched, against the formula (and above sqrt(1 + a^2)).
    #[test]
    fn the_twist_divides_by_its_largest_stretch() {
        for (rate, reach) in [
            (10.0f32, 1.0f32),
            (90.0, 0.76),
            (-200.0, 0.65),
            (720.0, 2.0),
        ] {
            let a = f64::from(rate.to_radians() * reach).abs();
            let most = (0..100_000)
                .map(|i| {
                    let t = std::f64::consts::PI * f64::from(i) / 100_000.0;
                    let (vt, vy) = (t.cos(), t.sin());
                    (vt + a * vy).hypot(vy)
                })
                .fold(0.0, f64::max);
            let got = f64::from(twist_stretch(rate, reach));
            assert!(
                (got - most).abs() < 1e-4 * most,
                "a = {a}: {got} against {most}"
            );
            assert!(got > (1.0 + a * a).sqrt(), "a = {a}");
        }
    }

    /// The bend's stretch: the largest singular value of the unbending
    /// map's Jacobian (by differences, in f64) over the disc of radius
    /// `reach` about Z, against the formula.
    #[test]
    fn the_bend_divides_by_its_largest_stretch() {
        for (rate, reach) in [(20.0f32, 1.0f32), (-90.0, 0.7), (300.0, 1.5)] {
            let k = f64::from(rate.to_radians());
            let unbend = |x: f64, y: f64| {
                let (s, c) = (-k * x).sin_cos();
                (c * x - s * y, s * x + c * y)
            };
            let mut most = 0.0f64;
            let n = 300;
            for i in 0..=n {
                for j in 0..=n {
                    let x = f64::from(reach) * (2.0 * f64::from(i) / f64::from(n) - 1.0);
                    let y = f64::from(reach) * (2.0 * f64::from(j) / f64::from(n) - 1.0);
                    if x.hypot(y) > f64::from(reach) {
                        continue;
                    }
                    let h = 1e-6;
                    let (a0, b0) = unbend(x, y);
                    let (ax, bx) = unbend(x + h, y);
                    let (ay, by) = unbend(x, y + h);
                    let m = [(ax - a0) / h, (ay - a0) / h, (bx - b0) / h, (by - b0) / h];
                    // The largest singular value of [[m0, m1], [m2, m3]].
                    let t = m.iter().map(|v| v * v).sum::<f64>();
                    let det = m[0] * m[3] - m[1] * m[2];
                    let s = (0.5 * (t + (t * t - 4.0 * det * det).max(0.0).sqrt())).sqrt();
                    most = most.max(s);
                }
            }
            let got = f64::from(bend_stretch(rate, reach));
            assert!(
                most <= got * (1.0 + 1e-4),
                "{rate}, {reach}: {most} above {got}"
            );
            assert!(
                most >= got * (1.0 - 1e-3),
                "{rate}, {reach}: {most} well below {got}"
            );
        }
    }
}
