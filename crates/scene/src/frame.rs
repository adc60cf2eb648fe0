//! Camera-relative evaluation: where the scene tree leaves the marching
//! frame.
//!
//! The shaders march in a frame whose origin is an anchor (`anchor`: the
//! eye, far from the world's origin): the ray starts at the origin, so the
//! points the march evaluates are small numbers near the camera, where
//! float32 is finest. Translations do not move the point; they add up, in
//! f64, to where the frame's origin is in their subtree; a rotation or a
//! scale maps the point on the GPU and that origin on the CPU. The first
//! node on each path that needs a point of its own (a primitive, a
//! repetition, a mirror, ...) gets it through an offset computed in f64
//! (`Anchor::offset`), so no large number is added or subtracted on the
//! GPU:
//!
//! - most nodes: `p + (the frame's origin in theirs)`, their point as the
//!   transforms above them make it;
//! - a repetition: the same, less whole periods (the same cells);
//! - a plane: the same, moved along the plane (the same distance).
//!
//! A node whose own origin is far from the anchor (a shape at the world's
//! origin seen from far away) gets a large offset and float32's spacing
//! there: as precise as the scene allows, no more. The shaders' spacing
//! floors count the largest offset (`Frame::reach`).

use glam::{DMat3, DVec3, Mat3};

use super::types::{Node, SceneFile, V3};
use marcher_interface::limits::MAX_ANCHORS;

/// Beyond this distance of the eye from the world's origin (float32's
/// spacing is 1.2e-4 there) the robust march is camera-relative. Nearer,
/// world coordinates are as fine where the pictures are, and a scene near
/// the origin renders exactly as in world coordinates.
pub const RELATIVE_BEYOND: f64 = 1024.0;

/// The origin of the frame the shaders march in, for an eye: the eye,
/// where the march is robust and the eye is far from the world's origin;
/// else the world's origin (the seed's march, `robust: false`, always).
pub fn anchor(scene: &SceneFile, eye: DVec3) -> DVec3 {
    if scene.march.robust && eye.abs().max_element() >= RELATIVE_BEYOND {
        eye
    } else {
        DVec3::ZERO
    }
}

/// How a node that leaves the marching frame gets its own point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Leave {
    /// The point in its own frame, as the tree's translations make it.
    Point,
    /// A repetition: the point moved by whole periods (the same cells).
    Repeat { period: V3 },
    /// A plane: the point moved along the plane (the same distance).
    Plane { normal: V3 },
}

/// A node leaving the marching frame: how, and where the frame's origin
/// is in the node's frame, as a function of the anchor: `m * anchor + b`
/// (the translations, rotations and scales above it, in f64).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Anchor {
    pub leave: Leave,
    pub m: DMat3,
    pub b: DVec3,
}

impl Anchor {
    /// The offset the shaders subtract from a point in the marching frame
    /// (whose origin is `anchor` in the world; rotated and scaled as the
    /// tree above the node does on the GPU) to give this node its point,
    /// computed in f64 so that it is small where the point is.
    pub fn offset(&self, anchor: DVec3) -> DVec3 {
        // The node's point is p + c.
        let c = self.m * anchor + self.b;
        match self.leave {
            Leave::Point => -c,
            Leave::Repeat { period } => {
                let reduce = |a: f64, per: f32| {
                    let per = f64::from(per);
                    if per > 0.0 {
                        a - per * (a / per).round()
                    } else {
                        a
                    }
                };
                -DVec3::new(
                    reduce(c.x, period[0]),
                    reduce(c.y, period[1]),
                    reduce(c.z, period[2]),
                )
            }
            Leave::Plane { normal } => {
                // As the code generator normalises it.
                let n = glam::Vec3::from(normal).normalize().as_dvec3();
                -n * n.dot(c)
            }
        }
    }
}

/// A rotation's matrix, as the code generator writes it: the inverse
/// rotation, which takes a point into the rotated shape's frame.
pub fn rotation(axis: V3, degrees: f32) -> Mat3 {
    let axis = glam::Vec3::from(axis).normalize();
    Mat3::from_axis_angle(axis, -degrees.to_radians())
}

/// What a node does with a point in the marching frame.
pub enum Role {
    /// Passes it on to its children (CSG, rounding).
    Keeps,
    /// Passes it on, and reads its own point for textures (a material).
    KeepsAndReads,
    /// Moves its children's frame: a translation (the point stays) or a
    /// linear map (the point is mapped on the GPU, its origin on the CPU).
    Translates(V3),
    Maps(DMat3),
    /// Needs its own point.
    Leaves(Leave),
}

pub fn role(node: &Node) -> Role {
    match node {
        Node::Translate { by, .. } => Role::Translates(by.value()),
        Node::Rotate { axis, degrees, .. } => {
            Role::Maps(rotation(*axis, degrees.value()).as_dmat3())
        }
        Node::Scale { factor, .. } => Role::Maps(DMat3::from_diagonal(DVec3::splat(
            1.0 / f64::from(factor.value()),
        ))),
        Node::Stretch { by, .. } => Role::Maps(DMat3::from_diagonal(
            DVec3::ONE / super::motion::d3(by.value()),
        )),
        Node::Repeat { period, .. } => Role::Leaves(Leave::Repeat { period: *period }),
        Node::Plane { normal, .. } => Role::Leaves(Leave::Plane { normal: *normal }),
        Node::Material { .. } | Node::Color { .. } => Role::KeepsAndReads,
        Node::Union(_)
        | Node::Pick(_)
        | Node::Intersection(_)
        | Node::Subtraction(_)
        | Node::SmoothUnion { .. }
        | Node::SmoothIntersection { .. }
        | Node::SmoothSubtraction { .. }
        | Node::Round { .. }
        | Node::Onion { .. }
        | Node::Blend { .. } => Role::Keeps,
        Node::Sphere { .. }
        | Node::Box { .. }
        | Node::RoundBox { .. }
        | Node::BoxFrame { .. }
        | Node::Torus { .. }
        | Node::CappedTorus { .. }
        | Node::Cylinder { .. }
        | Node::CappedCylinder { .. }
        | Node::Capsule { .. }
        | Node::Cone { .. }
        | Node::Octahedron { .. }
        | Node::HexPrism { .. }
        | Node::Ellipsoid { .. }
        | Node::Menger { .. }
        | Node::Mandelbulb { .. }
        | Node::Revolve { .. }
        | Node::Extrude { .. }
        | Node::Glsl { .. }
        | Node::Ref(_)
        | Node::RepeatBounded { .. }
        | Node::Mirror { .. }
        | Node::Elongate { .. }
        | Node::Twist { .. }
        | Node::Bend { .. }
        | Node::Displace { .. }
        | Node::Polar { .. }
        | Node::CellScale { .. } => Role::Leaves(Leave::Point),
    }
}

/// Where a tree leaves the marching frame: every node that does (and
/// every material, for its textures), in pre-order. The first
/// `MAX_ANCHORS` read their offsets from the uniform block; the shaders
/// compute the rest from the frame's origin in float32.
pub struct Frame<'a> {
    pub anchors: Vec<(&'a Node, Anchor)>,
}

impl<'a> Frame<'a> {
    pub fn of(root: &'a Node) -> Self {
        let mut f = Frame {
            anchors: Vec::new(),
        };
        f.visit(root, DMat3::IDENTITY, DVec3::ZERO);
        f
    }

    fn visit(&mut self, node: &'a Node, m: DMat3, b: DVec3) {
        let (m, b) = match role(node) {
            Role::Keeps => (m, b),
            Role::KeepsAndReads => {
                let leave = Leave::Point;
                self.anchors.push((node, Anchor { leave, m, b }));
                (m, b)
            }
            Role::Translates(by) => (m, b - DVec3::from(by.map(f64::from))),
            Role::Maps(map) => (map * m, map * b),
            Role::Leaves(leave) => {
                self.anchors.push((node, Anchor { leave, m, b }));
                return;
            }
        };
        for c in node.children() {
            self.visit(c, m, b);
        }
    }

    /// A node's anchor and its slot in the uniform block, by identity.
    pub fn find(&self, node: &Node) -> Option<(Option<usize>, Anchor)> {
        let i = self
            .anchors
            .iter()
            .position(|(n, _)| std::ptr::eq(*n, node))?;
        Some(((i < MAX_ANCHORS).then_some(i), self.anchors[i].1))
    }

    /// The largest offset for a frame at `anchor` (the largest coordinate):
    /// a node's point carries float32's error at |p| plus this.
    pub fn reach(&self, anchor: DVec3) -> f64 {
        self.anchors
            .iter()
            .filter(|(n, _)| !matches!(role(n), Role::KeepsAndReads))
            .map(|(_, a)| a.offset(anchor).abs().max_element())
            .fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_give_each_node_its_point() {
        let anchor = DVec3::new(100003.25, -7.5, 123456.0);
        let world = DVec3::new(100001.0, 2.0, 123450.5);
        let rel = world - anchor;
        let shift = DVec3::new(100000.0, 1.0, 123456.0);
        let (m, b) = (DMat3::IDENTITY, -shift);
        let at = |leave| rel - Anchor { leave, m, b }.offset(anchor);
        // Its point as the translations make it.
        assert!((at(Leave::Point) - (world - shift)).length() < 1e-9);
        // A repetition: the same point in its cell (x and z repeat).
        let period = [3.0f32, 0.0, 2.5];
        let q = at(Leave::Repeat { period });
        for (a, per) in [(0usize, 3.0f64), (2, 2.5)] {
            let m = |x: f64| x - per * (x / per).round();
            assert!((m(q[a]) - m((world - shift)[a])).abs() < 1e-9);
        }
        assert!((q.y - (world - shift).y).abs() < 1e-9);
        // A plane: the same distance.
        let q = at(Leave::Plane {
            normal: [0.0, 2.0, 0.0],
        });
        assert!((q.y - (world - shift).y).abs() < 1e-9);
    }

    #[test]
    fn translations_add_up_and_the_leaves_anchor() {
        let sphere = || Node::Sphere { radius: 1.0 };
        let root = Node::Union(vec![
            Node::Translate {
                by: crate::types::Anim::Fixed([1e5, 0.0, 0.0]),
                of: Box::new(Node::Translate {
                    by: crate::types::Anim::Fixed([1.0, 0.0, 0.0]),
                    of: Box::new(sphere()),
                }),
            },
            Node::Plane {
                normal: [0.0, 1.0, 0.0],
                offset: 0.0,
            },
        ]);
        let f = Frame::of(&root);
        assert_eq!(f.anchors.len(), 2);
        assert_eq!(f.anchors[0].1.b, DVec3::new(-100001.0, 0.0, 0.0));
        // Seen from next to the sphere, nothing reaches far.
        let eye = DVec3::new(100001.0, 0.0, 5.0);
        assert!(f.reach(eye) < 10.0);
        // A sphere at the world's origin reaches from there to the eye.
        let with_sphere = Node::Union(vec![root.clone(), sphere()]);
        assert!(Frame::of(&with_sphere).reach(eye) > 1e5);
        // A rotation and a scale keep the frame: the point is mapped, and
        // so is the frame's origin.
        let turned = Node::Scale {
            factor: crate::types::Anim::Fixed(2.0),
            of: Box::new(Node::Rotate {
                axis: [0.0, 1.0, 0.0],
                degrees: crate::types::Anim::Fixed(90.0),
                of: Box::new(root),
            }),
        };
        let f = Frame::of(&turned);
        assert_eq!(f.anchors.len(), 2);
        let a = f.anchors[0].1;
        // The sphere's point for a world point w: R (w / 2) - (1e5 + 1, 0, 0).
        let w = DVec3::new(3.0, 4.0, -100000.0);
        let r = rotation([0.0, 1.0, 0.0], 90.0).as_dmat3();
        let want = r * (w / 2.0) - DVec3::new(100001.0, 0.0, 0.0);
        let rel = r * ((w - eye) / 2.0);
        assert!((rel - a.offset(eye) - want).length() < 1e-6);
    }
}
