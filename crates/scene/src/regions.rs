//! The fast method's regions: where the scene's top-level shapes can be
//! (boxes from `bounds`, and the half-spaces of planes), which rays are cut
//! to, and the members of the root union that the code for tiles seeing only
//! a floor may leave out (`exact_outside`).

use glam::{DMat3, DVec3, Vec3};

use super::bounds::{bounds, Aabb};
use super::types::{Method, Node, SceneFile};
use marcher_interface::limits::MAX_BOUNDS;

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
    /// (In f64: a plane far from the origin and tilted is placed to well
    /// under a hit tolerance of the one the shaders evaluate from the eye,
    /// which float32 world coordinates would miss by millimetres.)
    HalfSpace {
        normal: DVec3,
        offset: f64,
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
        m: DMat3::IDENTITY,
        by: DVec3::ZERO,
    };
    collect(root, to_world, 0.0, false, glowing, &mut out)?;
    Some(out)
}

/// A node's frame in the world: `world = m * local + by` (rotations and
/// uniform scales, so a box stays a box around the shape and a plane a
/// plane), in f64. `grow` (world units) is what the nodes above add around
/// it (rounding, a shell, a smooth union's blend).
#[derive(Clone, Copy)]
struct Place {
    m: DMat3,
    by: DVec3,
}

impl Place {
    fn then(self, m: DMat3, by: DVec3) -> Self {
        Place {
            m: self.m * m,
            by: self.by + self.m * by,
        }
    }

    fn boxed(self, b: Aabb, grow: f32) -> Aabb {
        b.turned(self.m.as_mat3())
            .moved(self.by.as_vec3())
            .grown(grow)
    }

    /// A length in the node's frame, in the world's.
    fn world(self, length: f32) -> f32 {
        (self.m * DVec3::X).length() as f32 * length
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
                collect(n, at, grow + at.world(radius.value()), glows, glowing, out)?;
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
            at.then(DMat3::IDENTITY, Vec3::from(by.value()).as_dvec3()),
            grow,
            glows,
            glowing,
            out,
        )?,
        Node::Rotate { axis, degrees, of } => {
            let axis = Vec3::from(*axis).as_dvec3().try_normalize()?;
            let r = DMat3::from_axis_angle(axis, f64::from(degrees.value()).to_radians());
            collect(of, at.then(r, DVec3::ZERO), grow, glows, glowing, out)?
        }
        Node::Scale { factor, of } => {
            let f = DMat3::from_diagonal(DVec3::splat(f64::from(factor.value())));
            collect(of, at.then(f, DVec3::ZERO), grow, glows, glowing, out)?
        }
        Node::Plane { normal, offset } => {
            // dot(x, n) <= offset in the plane's frame is
            // dot(w, m n / |m n|) <= |m n| offset + dot(by, m n / |m n|).
            let mn = at.m * Vec3::from(*normal).as_dvec3().try_normalize()?;
            let n = mn.try_normalize()?;
            out.push(Region::HalfSpace {
                normal: n,
                offset: mn.length() * f64::from(*offset) + n.dot(at.by) + f64::from(grow),
                grown: grow,
                glows: glows || contains_glow(node, glowing),
            });
        }
        Node::RepeatBounded { period, limit, of }
            if limit.iter().map(|&l| 2 * u64::from(l) + 1).product::<u64>()
                <= u64::from(MAX_SPLIT) =>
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
        | Node::Menger { .. }
        | Node::Revolve { .. }
        | Node::Extrude { .. } => true,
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
    fn floor_tiles_leave_out_the_members_whose_distance_holds_outside_their_boxes() {
        let mut seed = crate::Scene::seed().file;
        let out = left_out_of_half_space_tiles(&seed);
        assert_eq!(out.len(), 1);
        assert!(matches!(out[0], Node::Material { name, .. } if name == "sponge"));
        // Twisted, its distance divided by its stretch: kept.
        let Node::Union(members) = &mut seed.root else {
            panic!("the seed's root is a union")
        };
        let sponge = members.pop().unwrap();
        members.push(Node::Twist {
            rate: crate::types::Anim::Fixed(90.0),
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
            axis: crate::types::Axis::Y,
            of: Box::new(sphere(1.0))
        }));
        assert!(!exact_outside(&Node::Polar {
            count: 5,
            axis: crate::types::Axis::Y,
            of: Box::new(Node::Ellipsoid {
                radii: [1.0, 2.0, 1.0]
            })
        }));
    }

    #[test]
    fn the_seeds_regions_are_its_floor_and_three_sponges() {
        let seed = crate::Scene::seed();
        let r = regions(&seed.file.root, &|m| m == "sponge").unwrap();
        assert_eq!(r.len(), 4);
        assert_eq!(
            r[0],
            Region::HalfSpace {
                normal: DVec3::Y,
                offset: -3.0,
                grown: 0.0,
                glows: false,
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
