//! Conservative axis-aligned bounds of a node's shape, in the node's own
//! frame: every point where its distance is negative lies inside. `None`
//! where the shape is unbounded (a plane, an infinite cylinder, endless
//! repetition) or unknown (a user's `Glsl` function).
//!
//! The code generator uses them to know whether a repeated child stays in
//! its cell; `marcher check` to report the ones that do not, and the scene's
//! size against its epsilons; `regions` to find where the fast method
//! marches.

use glam::{Mat3, Vec3};

use super::types::Node;
use crate::types::Axis;

/// A box from `min` to `max`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    /// The box from `-h` to `h`.
    pub fn centred(h: Vec3) -> Self {
        Self { min: -h, max: h }
    }

    pub(crate) fn union(self, o: Self) -> Self {
        Self {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    pub(crate) fn intersection(self, o: Self) -> Self {
        Self {
            min: self.min.max(o.min),
            max: self.max.min(o.max).max(self.min.max(o.min)),
        }
    }

    pub(crate) fn grown(self, r: f32) -> Self {
        let r = Vec3::splat(r.max(0.0));
        Self {
            min: self.min - r,
            max: self.max + r,
        }
    }

    pub(crate) fn moved(self, by: Vec3) -> Self {
        Self {
            min: self.min + by,
            max: self.max + by,
        }
    }

    /// The box around this one turned by `m`.
    pub(crate) fn turned(self, m: Mat3) -> Self {
        let centre = (self.min + self.max) * 0.5;
        let half = (self.max - self.min) * 0.5;
        let abs = Mat3::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs());
        let c = m * centre;
        let h = abs * half;
        Self {
            min: c - h,
            max: c + h,
        }
    }

    /// The largest distance of the box from the origin along each axis.
    pub fn reach(&self) -> Vec3 {
        self.min.abs().max(self.max.abs())
    }

    /// The length of its longest side.
    pub fn size(&self) -> f32 {
        (self.max - self.min).max_element()
    }
}

/// The bounds of `node`'s shape in its own frame.
pub fn bounds(node: &Node) -> Option<Aabb> {
    let v = |a: [f32; 3]| Vec3::from(a);
    let c = Aabb::centred;
    Some(match node {
        Node::Sphere { radius } => c(Vec3::splat(*radius)),
        Node::Box { size } | Node::RoundBox { size, .. } | Node::BoxFrame { size, .. } => {
            c(v(*size))
        }
        Node::Torus { major, minor } => c(Vec3::new(major + minor, *minor, major + minor)),
        // In the XY plane.
        Node::CappedTorus { major, minor, .. } => {
            c(Vec3::new(major + minor, major + minor, *minor))
        }
        Node::CappedCylinder { radius, height } => c(Vec3::new(*radius, *height, *radius)),
        Node::Capsule { a, b, radius } => Aabb {
            min: v(*a).min(v(*b)),
            max: v(*a).max(v(*b)),
        }
        .grown(*radius),
        Node::Cone {
            bottom,
            top,
            height,
        } => {
            let r = bottom.abs().max(top.abs());
            c(Vec3::new(r, *height, r))
        }
        Node::Octahedron { size } => c(Vec3::splat(*size)),
        // A side at `radius`, so a corner at radius / cos 30°.
        Node::HexPrism { radius, height } => {
            let r = radius / 30f32.to_radians().cos();
            c(Vec3::new(r, r, *height))
        }
        Node::Ellipsoid { radii } => c(v(*radii).abs()),
        Node::Menger { size, .. } => c(Vec3::splat(*size)),
        // Its distance estimate is the distance to this sphere outside it.
        Node::Mandelbulb { .. } => c(Vec3::splat(1.25)),
        // The profile's x from the axis: out to offset + its largest x.
        Node::Revolve { offset, of } => {
            let ([_, y0], [x1, y1]) = bounds2(of)?;
            let r = (offset + x1).max(0.0);
            Aabb {
                min: Vec3::new(-r, y0, -r),
                max: Vec3::new(r, y1, r),
            }
        }
        Node::Extrude { height, of } => {
            let ([x0, y0], [x1, y1]) = bounds2(of)?;
            Aabb {
                min: Vec3::new(x0, y0, -height),
                max: Vec3::new(x1, y1, *height),
            }
        }
        Node::Plane { .. } | Node::Cylinder { .. } | Node::Glsl { .. } | Node::Ref(_) => {
            return None
        }
        Node::Union(v) | Node::Pick(v) => all(v)?,
        Node::SmoothUnion { radius, of } => all(of)?.grown(radius.value()),
        // Inside every member: a member's bounds are enough.
        Node::Intersection(v) | Node::SmoothIntersection { of: v, .. } => {
            v.iter().filter_map(bounds).reduce(Aabb::intersection)?
        }
        Node::Subtraction(v) | Node::SmoothSubtraction { of: v, .. } => bounds(v.first()?)?,
        Node::Round { radius, of } => bounds(of)?.grown(*radius),
        Node::Onion { thickness, of } => bounds(of)?.grown(*thickness),
        // Negative only where one of the two is.
        Node::Blend { a, b, .. } => bounds(a)?.union(bounds(b)?),
        Node::Translate { by, of } => bounds(of)?.moved(v(by.value())),
        Node::Rotate { axis, degrees, of } => {
            let axis = v(*axis).try_normalize()?;
            bounds(of)?.turned(Mat3::from_axis_angle(axis, degrees.value().to_radians()))
        }
        Node::Stretch { by, of } => {
            let b = bounds(of)?;
            let f = v(by.value());
            Aabb {
                min: b.min * f,
                max: b.max * f,
            }
        }
        Node::Scale { factor, of } => {
            let b = bounds(of)?;
            let f = factor.value().abs();
            Aabb {
                min: b.min * f,
                max: b.max * f,
            }
        }
        // Endless on the axes it repeats along.
        Node::Repeat { period, of } if period.iter().all(|p| *p == 0.0) => bounds(of)?,
        Node::Repeat { .. } => return None,
        Node::RepeatBounded { period, limit, of } => {
            let b = bounds(of)?;
            let spread =
                v(*period).abs() * Vec3::new(limit[0] as f32, limit[1] as f32, limit[2] as f32);
            Aabb {
                min: b.min - spread,
                max: b.max + spread,
            }
        }
        Node::Mirror { axes, of } => {
            let mut b = bounds(of)?;
            for a in axes {
                let i = a.index();
                let r = b.max[i].max(-b.min[i]).max(0.0);
                b.min[i] = -r;
                b.max[i] = r;
            }
            b
        }
        Node::Elongate { by, of } => {
            let b = bounds(of)?;
            let h = v(*by).abs();
            Aabb {
                min: b.min - h,
                max: b.max + h,
            }
        }
        // Turned about its axis: within the cylinder the child reaches.
        Node::Polar {
            of,
            axis: axis @ (Axis::X | Axis::Z),
            ..
        } => {
            let b = bounds(of)?;
            let r = b.reach();
            let (i, j, k) = polar_plane(*axis);
            let reach = r[i].hypot(r[j]);
            let mut min = Vec3::splat(-reach);
            let mut max = Vec3::splat(reach);
            min[k] = b.min[k];
            max[k] = b.max[k];
            Aabb { min, max }
        }
        // Turned about Y: within the cylinder the child reaches.
        Node::Polar { of, .. } | Node::Twist { of, .. } => {
            let b = bounds(of)?;
            let xz = axial_reach(&b);
            Aabb {
                min: Vec3::new(-xz, b.min.y, -xz),
                max: Vec3::new(xz, b.max.y, xz),
            }
        }
        // Each copy between its bounds times min and times max.
        Node::CellScale { min, max, of } => {
            let b = bounds(of)?;
            Aabb {
                min: (b.min * *min).min(b.min * *max),
                max: (b.max * *min).max(b.max * *max),
            }
        }
        // Turned about Z: within the cylinder along Z the child reaches.
        Node::Bend { of, .. } => {
            let b = bounds(of)?;
            let xy = z_reach(&b);
            Aabb {
                min: Vec3::new(-xy, -xy, b.min.z),
                max: Vec3::new(xy, xy, b.max.z),
            }
        }
        Node::Displace { amount, of, .. } => bounds(of)?.grown(amount.abs()),
        Node::Material { of, .. } | Node::Color { of, .. } => bounds(of)?,
    })
}

/// How far from the Y axis a box reaches.
pub fn axial_reach(b: &Aabb) -> f32 {
    let r = b.reach();
    r.x.hypot(r.z)
}

/// How far from the Z axis a box reaches.
pub fn z_reach(b: &Aabb) -> f32 {
    let r = b.reach();
    r.x.hypot(r.y)
}

/// The bounds of all of `v`, when each has some.
fn all(v: &[Node]) -> Option<Aabb> {
    let mut it = v.iter().map(bounds);
    let first = it.next()??;
    it.try_fold(first, |acc, b| Some(acc.union(b?)))
}

/// Which copies of a repeated child a point in a cell must see, on each
/// axis: the cell offsets `j` whose copy's bounds reach into the cell or
/// the half cell around it. `[0, 0]` where the child stays inside its cell
/// (the classic repetition, one copy); `None` where the child's bounds are
/// unknown or it spans more than `MAX_REACH` cells either way.
pub fn copies_needed(period: [f32; 3], child: Option<Aabb>) -> Option<[[i32; 2]; 3]> {
    const MAX_REACH: i32 = 3;
    let b = child?;
    let mut out = [[0, 0]; 3];
    for a in 0..3 {
        let p = period[a].abs();
        if p == 0.0 {
            continue;
        }
        if b.min[a] >= -p / 2.0 && b.max[a] <= p / 2.0 {
            continue;
        }
        // Copy j spans [min + j p, max + j p]; it is needed where that
        // meets [-p, p].
        let lo = ((-p - b.max[a]) / p).ceil() as i32;
        let hi = ((p - b.min[a]) / p).floor() as i32;
        if lo < -MAX_REACH || hi > MAX_REACH {
            return None;
        }
        out[a] = [lo.min(0), hi.max(0)];
    }
    Some(out)
}

/// A 2D profile's box: its least and most (x, y). `None` for an empty one
/// (an intersection with nothing in common).
pub fn bounds2(s: &super::types::Shape2D) -> Option<([f32; 2], [f32; 2])> {
    use super::types::Shape2D as S;
    let grow = |b: ([f32; 2], [f32; 2]), r: f32| {
        let r = r.abs();
        ([b.0[0] - r, b.0[1] - r], [b.1[0] + r, b.1[1] + r])
    };
    Some(match s {
        S::Circle { radius } => ([-radius.abs(); 2], [radius.abs(); 2]),
        S::Rect { size } | S::RoundRect { size, .. } => (
            [-size[0].abs(), -size[1].abs()],
            [size[0].abs(), size[1].abs()],
        ),
        S::Polygon { points } => {
            let mut lo = [f32::INFINITY; 2];
            let mut hi = [f32::NEG_INFINITY; 2];
            for p in points {
                for a in 0..2 {
                    lo[a] = lo[a].min(p[a]);
                    hi[a] = hi[a].max(p[a]);
                }
            }
            (lo, hi)
        }
        S::Union2D(v) => v.iter().filter_map(bounds2).reduce(|a, b| {
            (
                [a.0[0].min(b.0[0]), a.0[1].min(b.0[1])],
                [a.1[0].max(b.1[0]), a.1[1].max(b.1[1])],
            )
        })?,
        S::Subtraction2D(v) => bounds2(v.first()?)?,
        S::Intersection2D(v) => {
            let b = v.iter().filter_map(bounds2).reduce(|a, b| {
                (
                    [a.0[0].max(b.0[0]), a.0[1].max(b.0[1])],
                    [a.1[0].min(b.1[0]), a.1[1].min(b.1[1])],
                )
            })?;
            if b.0[0] > b.1[0] || b.0[1] > b.1[1] {
                return None;
            }
            b
        }
        S::Translate2D { by, of } => {
            let b = bounds2(of)?;
            (
                [b.0[0] + by[0], b.0[1] + by[1]],
                [b.1[0] + by[0], b.1[1] + by[1]],
            )
        }
        S::Round2D { radius, of } => grow(bounds2(of)?, *radius),
        S::Onion2D { thickness, of } => grow(bounds2(of)?, *thickness),
    })
}

/// A `Polar` axis's plane, as the indices (a, b) of the coordinates its
/// angle is atan(b, a) of, and the axis's own index: about Y (x, z), about
/// X (y, z), about Z (x, y).
pub fn polar_plane(axis: Axis) -> (usize, usize, usize) {
    match axis {
        Axis::Y => (0, 2, 1),
        Axis::X => (1, 2, 0),
        Axis::Z => (0, 1, 2),
    }
}

/// How many wedges either side a `Polar` copy must also be seen in: the
/// folded point is in the wedge of angle 2 pi / count about +X, and the
/// copy in wedge j spans the child's angles about Y turned by j wedges; it
/// is needed where that meets the wedge and one wedge either side. 0 where
/// the child stays in its wedge; `None` where its bounds are unknown or it
/// reaches more than `MAX_POLAR_REACH` wedges away (and there are more
/// copies than that either side).
pub fn polar_copies_needed(count: u32, axis: Axis, child: Option<Aabb>) -> Option<u32> {
    const MAX_POLAR_REACH: u32 = 3;
    // The child's box in the plane's coordinates, as if about Y.
    let c = child?;
    let (i, j, _) = polar_plane(axis);
    let b = Aabb {
        min: Vec3::new(c.min[i], 0.0, c.min[j]),
        max: Vec3::new(c.max[i], 0.0, c.max[j]),
    };
    let wedge = std::f32::consts::TAU / count.max(1) as f32;
    let half = 0.5 * wedge;
    // The child's angles about Y: from its corners where it lies off the
    // axis on the +X side, the whole turn where it reaches the axis.
    let widest = if b.min.x <= 0.0 {
        std::f32::consts::PI
    } else {
        [b.min.z, b.max.z]
            .iter()
            .map(|&z| z.atan2(b.min.x).abs())
            .fold(0.0f32, f32::max)
    };
    if widest <= half {
        return Some(0);
    }
    // Half the copies either side are all of them.
    let n = (((widest + half) / wedge).ceil() as u32).min(count / 2);
    (n <= MAX_POLAR_REACH).then_some(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(r: f32) -> Node {
        Node::Sphere { radius: r }
    }

    #[test]
    fn transforms_move_and_turn_the_box() {
        let moved = Node::Translate {
            by: crate::types::Anim::Fixed([1.0, 0.0, 0.0]),
            of: Box::new(sphere(0.5)),
        };
        let b = bounds(&moved).unwrap();
        assert_eq!(b.min, Vec3::new(0.5, -0.5, -0.5));
        let turned = Node::Rotate {
            axis: [0.0, 1.0, 0.0],
            degrees: crate::types::Anim::Fixed(45.0),
            of: Box::new(Node::Box {
                size: [1.0, 1.0, 1.0],
            }),
        };
        let b = bounds(&turned).unwrap();
        assert!((b.max.x - 2f32.sqrt()).abs() < 1e-5, "{b:?}");
        assert!(bounds(&Node::Plane {
            normal: [0.0, 1.0, 0.0],
            offset: 0.0
        })
        .is_none());
    }

    #[test]
    fn a_child_inside_its_cell_needs_one_copy_and_one_across_the_wall_its_neighbours() {
        let inside = bounds(&sphere(0.4));
        assert_eq!(copies_needed([1.0, 0.0, 0.0], inside), Some([[0, 0]; 3]));
        // Offset by 0.3: it reaches 0.7, past the wall at 0.5.
        let offset = bounds(&Node::Translate {
            by: crate::types::Anim::Fixed([0.3, 0.0, 0.0]),
            of: Box::new(sphere(0.4)),
        });
        assert_eq!(
            copies_needed([1.0, 0.0, 0.0], offset),
            Some([[-1, 1], [0, 0], [0, 0]])
        );
        // Ten cells long: more than is worth unrolling.
        assert_eq!(copies_needed([1.0, 0.0, 0.0], bounds(&sphere(5.0))), None);
    }
}
