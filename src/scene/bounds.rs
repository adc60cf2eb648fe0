//! Conservative axis-aligned bounds of a node's shape, in the node's own
//! frame: every point where its distance is negative lies inside. `None`
//! where the shape is unbounded (a plane, an infinite cylinder, endless
//! repetition) or unknown (a user's `Glsl` function).
//!
//! The code generator uses them to know whether a repeated child stays in
//! its cell; `marcher check` to report the ones that do not, and the scene's
//! size against its epsilons.

use glam::{Mat3, Vec3};

use super::types::{Method, Node, SceneFile};
use crate::limits::MAX_BOUNDS;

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

    fn union(self, o: Self) -> Self {
        Self {
            min: self.min.min(o.min),
            max: self.max.max(o.max),
        }
    }

    fn intersection(self, o: Self) -> Self {
        Self {
            min: self.min.max(o.min),
            max: self.max.min(o.max).max(self.min.max(o.min)),
        }
    }

    fn grown(self, r: f32) -> Self {
        let r = Vec3::splat(r.max(0.0));
        Self {
            min: self.min - r,
            max: self.max + r,
        }
    }

    fn moved(self, by: Vec3) -> Self {
        Self {
            min: self.min + by,
            max: self.max + by,
        }
    }

    /// The box around this one turned by `m`.
    fn turned(self, m: Mat3) -> Self {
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
        Node::Plane { .. } | Node::Cylinder { .. } | Node::Glsl { .. } | Node::Ref(_) => {
            return None
        }
        Node::Union(v) | Node::Pick(v) => all(v)?,
        Node::SmoothUnion { radius, of } => all(of)?.grown(*radius),
        // Inside every member: a member's bounds are enough.
        Node::Intersection(v) | Node::SmoothIntersection { of: v, .. } => {
            v.iter().filter_map(bounds).reduce(Aabb::intersection)?
        }
        Node::Subtraction(v) | Node::SmoothSubtraction { of: v, .. } => bounds(v.first()?)?,
        Node::Round { radius, of } => bounds(of)?.grown(*radius),
        Node::Onion { thickness, of } => bounds(of)?.grown(*thickness),
        // Negative only where one of the two is.
        Node::Blend { a, b, .. } => bounds(a)?.union(bounds(b)?),
        Node::Translate { by, of } => bounds(of)?.moved(v(*by)),
        Node::Rotate { axis, degrees, of } => {
            let axis = v(*axis).try_normalize()?;
            bounds(of)?.turned(Mat3::from_axis_angle(axis, degrees.to_radians()))
        }
        Node::Stretch { by, of } => {
            let b = bounds(of)?;
            let f = v(*by);
            Aabb {
                min: b.min * f,
                max: b.max * f,
            }
        }
        Node::Scale { factor, of } => {
            let b = bounds(of)?;
            let f = factor.abs();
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

/// Where a top-level shape of the scene can be, in world coordinates: a
/// ray is marched only where it crosses one (`Method::Fast`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Region {
    /// Inside a box.
    Box { aabb: Aabb, glows: bool },
    /// Where `dot(p, normal) <= offset` (a plane's solid side). `grown`:
    /// how much of the offset the nodes above add (rounding, a shell, a
    /// smooth union's blend), so that the plane's surface, where no other
    /// shape is near, lies within `2 grown` below the offset.
    HalfSpace {
        normal: Vec3,
        offset: f32,
        grown: f32,
        glows: bool,
    },
}

impl Region {
    pub fn glows(&self) -> bool {
        match self {
            Region::Box { glows, .. } | Region::HalfSpace { glows, .. } => *glows,
        }
    }
}

/// The regions rays are cut to in this scene: its top-level shapes'
/// (`regions`) with the fast method, where there are at most
/// `MAX_BOUNDS`; `None` where rays are marched whole.
pub fn marched_regions(scene: &SceneFile) -> Option<Vec<Region>> {
    if scene.march.method == Method::Plain {
        return None;
    }
    let glowing = |m: &str| scene.materials.get(m).is_some_and(|m| m.glow);
    regions(&scene.root, &glowing).filter(|r| !r.is_empty() && r.len() <= MAX_BOUNDS)
}

/// A bounded repetition is split into its copies' boxes up to this many.
const MAX_SPLIT: u32 = 8;

/// The regions of the scene's top-level shapes (the members of unions at
/// the root, through materials and translations, a bounded repetition's
/// copies each), or `None` where one is unbounded (a `Glsl` node, endless
/// repetition): then every ray must be marched whole. `glows` marks the
/// regions a glowing material reaches, which the glow is gathered around.
pub fn regions(root: &Node, glowing: &dyn Fn(&str) -> bool) -> Option<Vec<Region>> {
    let mut out = Vec::new();
    let to_world = Place {
        m: Mat3::IDENTITY,
        by: Vec3::ZERO,
    };
    collect(root, to_world, 0.0, false, glowing, &mut out)?;
    Some(out)
}

/// A node's frame in the world: `world = m * local + by` (rotations and
/// uniform scales, so a box stays a box around the shape and a plane a
/// plane). `grow` (world units) is what the nodes above add around it
/// (rounding, a shell, a smooth union's blend).
#[derive(Clone, Copy)]
struct Place {
    m: Mat3,
    by: Vec3,
}

impl Place {
    fn then(self, m: Mat3, by: Vec3) -> Self {
        Place {
            m: self.m * m,
            by: self.by + self.m * by,
        }
    }

    fn boxed(self, b: Aabb, grow: f32) -> Aabb {
        b.turned(self.m).moved(self.by).grown(grow)
    }

    /// A length in the node's frame, in the world's.
    fn world(self, length: f32) -> f32 {
        (self.m * Vec3::X).length() * length
    }
}

fn collect(
    node: &Node,
    at: Place,
    grow: f32,
    glows: bool,
    glowing: &dyn Fn(&str) -> bool,
    out: &mut Vec<Region>,
) -> Option<()> {
    match node {
        Node::Union(v) => {
            for n in v {
                collect(n, at, grow, glows, glowing, out)?;
            }
        }
        Node::SmoothUnion { radius, of } => {
            for n in of {
                collect(n, at, grow + at.world(*radius), glows, glowing, out)?;
            }
        }
        // Both stay within their amount of their child's surface.
        Node::Round { radius: r, of } | Node::Onion { thickness: r, of } => {
            collect(of, at, grow + at.world(*r), glows, glowing, out)?
        }
        Node::Material { name, of } => collect(of, at, grow, glowing(name), glowing, out)?,
        // (A loaded scene has none: each is a material by then.)
        Node::Color { of, .. } => collect(of, at, grow, false, glowing, out)?,
        Node::Translate { by, of } => collect(
            of,
            at.then(Mat3::IDENTITY, Vec3::from(*by)),
            grow,
            glows,
            glowing,
            out,
        )?,
        Node::Rotate { axis, degrees, of } => {
            let axis = Vec3::from(*axis).try_normalize()?;
            let r = Mat3::from_axis_angle(axis, degrees.to_radians());
            collect(of, at.then(r, Vec3::ZERO), grow, glows, glowing, out)?
        }
        Node::Scale { factor, of } => {
            let f = Mat3::from_diagonal(Vec3::splat(*factor));
            collect(of, at.then(f, Vec3::ZERO), grow, glows, glowing, out)?
        }
        Node::Plane { normal, offset } => {
            // dot(x, n) <= offset in the plane's frame is
            // dot(w, m n / |m n|) <= |m n| offset + dot(by, m n / |m n|).
            let mn = at.m * Vec3::from(*normal).normalize();
            let n = mn.try_normalize()?;
            out.push(Region::HalfSpace {
                normal: n,
                offset: mn.length() * offset + n.dot(at.by) + grow,
                grown: grow,
                glows: glows || contains_glow(node, glowing),
            });
        }
        Node::RepeatBounded { period, limit, of }
            if limit.iter().map(|l| 2 * l + 1).product::<u32>() <= MAX_SPLIT =>
        {
            let b = bounds(of)?;
            let glows = glows || contains_glow(of, glowing);
            let [lx, ly, lz] = limit.map(|l| l as i32);
            for x in -lx..=lx {
                for y in -ly..=ly {
                    for z in -lz..=lz {
                        let j = Vec3::new(x as f32, y as f32, z as f32);
                        out.push(Region::Box {
                            aabb: at.boxed(b.moved(Vec3::from(*period) * j), grow),
                            glows,
                        });
                    }
                }
            }
        }
        _ => out.push(Region::Box {
            aabb: at.boxed(bounds(node)?, grow),
            glows: glows || contains_glow(node, glowing),
        }),
    }
    Some(())
}

/// Whether a node's distance is at least the distance to its bounds
/// wherever it is outside them: so at a point farther than `m` from its
/// bounds it is more than `m` (exact distances, and the operators that
/// keep that; not the estimates, the deformations divided by their
/// stretch, nor the smooth and blended combinations, whose distances may
/// fall below it). `false` where that is not known.
pub fn exact_outside(node: &Node) -> bool {
    match node {
        // Exact distances (sdf.glsl), the Menger sponge's exact outside
        // its box.
        Node::Sphere { .. }
        | Node::Box { .. }
        | Node::RoundBox { .. }
        | Node::BoxFrame { .. }
        | Node::Torus { .. }
        | Node::CappedTorus { .. }
        | Node::CappedCylinder { .. }
        | Node::Capsule { .. }
        | Node::Cone { .. }
        | Node::Octahedron { .. }
        | Node::HexPrism { .. }
        | Node::Menger { .. } => true,
        // Bounds of unknown looseness, or none.
        Node::Ellipsoid { .. }
        | Node::Mandelbulb { .. }
        | Node::Glsl { .. }
        | Node::Ref(_)
        | Node::Plane { .. }
        | Node::Cylinder { .. } => false,
        // The least of the members, each above its own bounds, so above
        // their union's; a pick is one member a cell.
        Node::Union(v) | Node::Pick(v) => v.iter().all(exact_outside),
        // At least the first, whose bounds are the node's.
        Node::Subtraction(v) => v.first().is_some_and(exact_outside),
        // The child less the amount, the bounds grown by it (growing a
        // box by r brings no point more than r nearer); a shell is at
        // least its child less its thickness.
        Node::Round { of, .. } | Node::Onion { of, .. } => exact_outside(of),
        // Distances kept (or scaled with the bounds), and the bounds moved
        // or turned with the shape (a turned box's box holds it); a bounded
        // repetition's copy is at least as far as the nearest copy's box,
        // a mirrored point as far from the child's box as the point from
        // the mirrored box, and a point turned into its sector as far from
        // the child's box as the point from that copy's, which the
        // cylinder of every copy holds.
        Node::Translate { of, .. }
        | Node::Rotate { of, .. }
        | Node::Scale { of, .. }
        | Node::RepeatBounded { of, .. }
        | Node::Mirror { of, .. }
        | Node::Polar { of, .. }
        | Node::Material { of, .. }
        | Node::Color { of, .. } => exact_outside(of),
        // An intersection's bounds are the members' boxes' overlap, which
        // can be farther than either member; the rest are divided by a
        // stretch, blended, or not bounded.
        Node::Intersection(_)
        | Node::SmoothUnion { .. }
        | Node::SmoothIntersection { .. }
        | Node::SmoothSubtraction { .. }
        | Node::Blend { .. }
        | Node::Stretch { .. }
        | Node::Twist { .. }
        | Node::Bend { .. }
        | Node::Displace { .. }
        | Node::Repeat { .. }
        | Node::Elongate { .. }
        | Node::CellScale { .. } => false,
    }
}

/// The members of the root's union that the passes' variants for tiles
/// whose rays come near no box (`render::tiles`) leave out of their
/// distance functions: those within boxes whose distance is exact outside
/// them. On such a tile the march stays within a half-space's margin and
/// every such member is beyond the box's, so the least distance is a
/// half-space's, the same with or without them. None where a half-space
/// glows (its glow is gathered beyond the margin), where the scene's rays
/// are not cut to regions, or where no half-space would be left.
pub fn left_out_of_half_space_tiles(scene: &SceneFile) -> Vec<&Node> {
    let Some(regions) = marched_regions(scene) else {
        return Vec::new();
    };
    if regions
        .iter()
        .any(|r| matches!(r, Region::HalfSpace { glows: true, .. }))
    {
        return Vec::new();
    }
    let Node::Union(members) = &scene.root else {
        return Vec::new();
    };
    let boxed =
        |n: &Node| regions_of(n).is_some_and(|r| r.iter().all(|r| matches!(r, Region::Box { .. })));
    let (out, kept): (Vec<&Node>, Vec<&Node>) =
        members.iter().partition(|n| boxed(n) && exact_outside(n));
    if kept.is_empty() {
        return Vec::new();
    }
    out
}

/// A member's regions, glowing or not.
fn regions_of(node: &Node) -> Option<Vec<Region>> {
    regions(node, &|_| false)
}

/// Whether a glowing material is anywhere in the subtree.
fn contains_glow(node: &Node, glowing: &dyn Fn(&str) -> bool) -> bool {
    node.any(&mut |n| matches!(n, Node::Material { name, .. } if glowing(name)))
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
            by: [1.0, 0.0, 0.0],
            of: Box::new(sphere(0.5)),
        };
        let b = bounds(&moved).unwrap();
        assert_eq!(b.min, Vec3::new(0.5, -0.5, -0.5));
        let turned = Node::Rotate {
            axis: [0.0, 1.0, 0.0],
            degrees: 45.0,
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
            by: [0.3, 0.0, 0.0],
            of: Box::new(sphere(0.4)),
        });
        assert_eq!(
            copies_needed([1.0, 0.0, 0.0], offset),
            Some([[-1, 1], [0, 0], [0, 0]])
        );
        // Ten cells long: more than is worth unrolling.
        assert_eq!(copies_needed([1.0, 0.0, 0.0], bounds(&sphere(5.0))), None);
    }

    #[test]
    fn floor_tiles_leave_out_the_members_whose_distance_holds_outside_their_boxes() {
        let mut seed = crate::scene::Scene::seed().file;
        let out = left_out_of_half_space_tiles(&seed);
        assert_eq!(out.len(), 1);
        assert!(matches!(out[0], Node::Material { name, .. } if name == "sponge"));
        // Twisted, its distance divided by its stretch: kept.
        let Node::Union(members) = &mut seed.root else {
            panic!("the seed's root is a union")
        };
        let sponge = members.pop().unwrap();
        members.push(Node::Twist {
            rate: 90.0,
            of: Box::new(sponge.clone()),
        });
        assert!(left_out_of_half_space_tiles(&seed).is_empty());
        // A glowing floor's glow reaches past the margin; plain sphere
        // tracing cuts no rays.
        let Node::Union(members) = &mut seed.root else {
            unreachable!()
        };
        members.pop();
        members.push(sponge);
        seed.materials.get_mut("ground").unwrap().glow = true;
        assert!(left_out_of_half_space_tiles(&seed).is_empty());
        seed.materials.get_mut("ground").unwrap().glow = false;
        assert_eq!(left_out_of_half_space_tiles(&seed).len(), 1);
        seed.march.method = Method::Plain;
        assert!(left_out_of_half_space_tiles(&seed).is_empty());
        assert!(!exact_outside(&Node::Intersection(vec![sphere(1.0)])));
        assert!(exact_outside(&Node::Round {
            radius: 0.1,
            of: Box::new(sphere(1.0))
        }));
        assert!(exact_outside(&Node::Polar {
            count: 5,
            of: Box::new(sphere(1.0))
        }));
        assert!(!exact_outside(&Node::Polar {
            count: 5,
            of: Box::new(Node::Ellipsoid {
                radii: [1.0, 2.0, 1.0]
            })
        }));
    }

    #[test]
    fn the_seeds_regions_are_its_floor_and_three_sponges() {
        let seed = crate::scene::Scene::seed();
        let r = regions(&seed.file.root, &|m| m == "sponge").unwrap();
        assert_eq!(r.len(), 4);
        assert_eq!(
            r[0],
            Region::HalfSpace {
                normal: Vec3::Y,
                offset: -3.0,
                grown: 0.0,
                glows: false
            }
        );
        for (k, x) in [-6.0, 0.0, 6.0].into_iter().enumerate() {
            assert_eq!(
                r[k + 1],
                Region::Box {
                    aabb: Aabb::centred(Vec3::ONE).moved(Vec3::new(x, 0.0, 0.0)),
                    glows: true
                }
            );
        }
        // Unbounded: a Glsl node anywhere at the top.
        let glsl = Node::Union(vec![
            sphere(1.0),
            Node::Glsl {
                file: "a.glsl".into(),
                lipschitz: 1.0,
            },
        ]);
        assert!(regions(&glsl, &|_| false).is_none());
    }
}
