//! The scene tree as GLSL: `mapD` (distance), `mapDG` (distance and the
//! distance to glowing surfaces, for the march) and `mapM` (distance, orbit
//! trap and blended surface, evaluated once per shaded point), plus the
//! `#define`s that compile in exactly the effects the scene lists.
//!
//! The code is in single-assignment form: node k writes `dk` (and `tk`,
//! `sk`), and a transform writes its point to `pk`. Names from the file
//! never reach the GLSL: materials are indices, a user's file is included
//! under a generated name. Numbers are printed with Rust's shortest
//! round-trip form, which GLSL reads back to the same `f32`.

use std::fmt::Write as _;

use super::bounds;
use super::frame::{self, Frame, Role};
use super::lipschitz::{displace_stretch, turn};
use super::regions;
use super::types::*;
use super::user_glsl;

/// Generated source for one scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Generated {
    /// `scene.glsl`, included by the frame and probe shaders.
    pub source: String,
    /// User files, as (include name, source): `user/0.glsl`, ...
    pub user_files: Vec<(String, String)>,
}

/// What the generator needs beyond the tree.
pub struct Inputs<'a> {
    pub scene: &'a SceneFile,
    /// Index of each material by name (the order of the uniform array).
    pub material_index: &'a dyn Fn(&str) -> usize,
    /// The `Glsl` files' confined sources (`user_glsl`), each once.
    pub user_sources: &'a [String],
    /// For each `Glsl` node in pre-order, its file's index.
    pub user_nodes: &'a [usize],
}

pub fn num(x: f32) -> String {
    // Debug prints the shortest string that reads back as the same f32, and
    // always with a `.` or an exponent, as GLSL needs for a float literal.
    format!("{x:?}")
}

fn v3(v: V3) -> String {
    format!("vec3({}, {}, {})", num(v[0]), num(v[1]), num(v[2]))
}

/// The `#define`s for the effects and knobs that change code.
pub fn defines(scene: &SceneFile) -> Vec<(String, String)> {
    let mut shadow_mode = 0;
    let mut bounces = 0;
    let mut glow = 0;
    let mut attenuation = 0;
    let mut fog = 0;
    let mut ao = 0;
    let mut aa = 1;
    let mut blur = 1;
    let mut sky = 0;
    let mut lens = 0;
    for e in &scene.effects {
        match e {
            Effect::Shadows(s) => shadow_mode = s.method().shader_mode(),
            Effect::Reflections { bounces: b } => bounces = *b,
            Effect::Glow { .. } => glow = 1,
            Effect::Attenuation { .. } => attenuation = 1,
            Effect::Fog { .. } => fog = 1,
            Effect::AmbientOcclusion { samples, .. } => ao = *samples,
            Effect::AntiAliasing { samples } => aa = *samples,
            Effect::MotionBlur { samples, .. } => blur = *samples,
            Effect::Sky { .. } => sky = 1,
            Effect::DepthOfField { samples, .. } => lens = *samples,
        }
    }
    // Glow with nothing to glow is no effect at all.
    if !scene.materials.values().any(|m| m.glow) {
        glow = 0;
    }
    let normal = match scene.march.normal {
        NormalEstimator::Forward => 0,
        NormalEstimator::Central => 1,
        NormalEstimator::Tetrahedral => 2,
    };
    [
        ("SHADOW_MODE", shadow_mode),
        ("REFLECTION_BOUNCES", bounces),
        ("GLOW", glow),
        ("ATTENUATION", attenuation),
        ("FOG", fog),
        ("AO_SAMPLES", ao),
        // Every sample a pixel takes (anti-aliasing's at each of motion
        // blur's times), and how many of them are spread over the pixel.
        ("AA_SAMPLES", aa * lens.max(1) * blur),
        ("AA_JITTER", aa * lens.max(1)),
        ("DOF", u32::from(lens > 0)),
        ("SKY", sky),
        ("NORMAL_METHOD", normal),
        // A constant bound for the light loops: compilers unroll them, and
        // lavapipe then indexes nothing per lane (measured: the composite
        // and shadow passes some 15% faster on the seed).
        ("LIGHT_COUNT", scene.lights.len() as u32),
        ("ROBUST", u32::from(scene.march.robust)),
        // Over-relaxed camera and reflection rays (the relaxed method),
        // where every distance is a bound.
        (
            "RELAX",
            u32::from(
                scene.march.method == super::types::Method::Relaxed && !estimates(&scene.root),
            ),
        ),
        // The top-level bounds rays are cut to (the fast method).
        (
            "BOUNDS_COUNT",
            regions::marched_regions(scene).map_or(0, |r| r.len() as u32),
        ),
        ("DEBUG_VIEW", scene.debug.map_or(0, |d| d.shader_value())),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect()
}

/// The hard combinations of distances.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Fold {
    Union,
    Intersection,
    /// The first minus the others.
    Subtraction,
}

/// Whether the shapes below a node glow (the nearest material above says).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Glow {
    All,
    None,
}

struct Gen<'a> {
    inputs: &'a Inputs<'a>,
    /// The tree in pre-order, and the unions' loops over copies.
    order: &'a [&'a Node],
    instances: &'a [InstanceGroup],
    /// The first uniform slot (`P.motion`) of each node whose values move
    /// (`motion::slot_values` fills them in the same order).
    slots: &'a std::collections::HashMap<*const Node, usize>,
    /// Where the tree leaves the camera-relative frame.
    frame: &'a Frame<'a>,
    /// The node being emitted gets its point in that frame.
    in_frame: bool,
    out: String,
    next: usize,
    user: usize,
    /// Emit surfaces (for mapM).
    surfaces: bool,
    /// Emit glow distances (for mapDG): the variable holding each node's.
    glow: bool,
    /// The next 2D profile value's number (`shape2d`).
    next2d: usize,
    /// The cell index (a vec3 expression) of the nearest repetition above
    /// the node being emitted, for `Pick`.
    cell: Option<String>,
    /// Members of the root's union left out (`left_out_of_half_space_tiles`).
    leave_out: &'a [&'a Node],
}

impl Gen<'_> {
    fn id(&mut self) -> usize {
        self.next += 1;
        self.next
    }

    fn line(&mut self, s: &str) {
        self.out.push_str("    ");
        self.out.push_str(s);
        self.out.push('\n');
    }

    /// Emits `node` evaluated at point variable `p`; returns its id k, and
    /// the name of its glow distance (when glow distances are emitted).
    fn node(&mut self, node: &Node, p: &str, inherited: Glow) -> (usize, Option<String>) {
        let k = self.id();
        let framed = self.in_frame;
        let (p, anchored) = self.leave_frame(k, node, p);
        let out = self.node_at(k, node, &p, anchored, inherited);
        self.in_frame = framed;
        out
    }

    /// Where a node in the marching frame leaves it (`scene::frame`): its
    /// point, and whether the translations above it are already in it.
    fn leave_frame(&mut self, k: usize, node: &Node, p: &str) -> (String, bool) {
        if !self.in_frame {
            return (p.to_string(), false);
        }
        match frame::role(node) {
            Role::Keeps | Role::KeepsAndReads => (p.to_string(), false),
            // Its child's frame moves with it (`node_at` maps the point).
            Role::Translates(_) | Role::Maps(_) => (p.to_string(), true),
            Role::Leaves(_) => {
                self.in_frame = false;
                let own = self.own_point(node, p);
                self.line(&format!("vec3 a{k} = {own};"));
                (format!("a{k}"), true)
            }
        }
    }

    /// A node's own point, from the marching frame's `p`: through its
    /// offset in the uniform block, or past the block's slots in float32.
    fn own_point(&self, node: &Node, p: &str) -> String {
        let (slot, anchor) = self
            .frame
            .find(node)
            .expect("the frame lists every leaving node");
        match slot {
            Some(i) => format!("{p} - P.anchors[{i}].xyz"),
            None => {
                // The frame's origin in the node's, m * anchor + b.
                let m = anchor.m.as_mat3().to_cols_array().map(num).join(", ");
                let b = v3(anchor.b.as_vec3().to_array());
                format!("({p} + (mat3({m}) * P.anchor + {b}))")
            }
        }
    }

    fn node_at(
        &mut self,
        k: usize,
        node: &Node,
        p: &str,
        anchored: bool,
        inherited: Glow,
    ) -> (usize, Option<String>) {
        let s = self.surfaces;
        match node {
            Node::Sphere { radius } => {
                self.leaf(k, &format!("sdSphere({p}, {})", num(*radius)), inherited)
            }
            Node::Box { size } => self.leaf(k, &format!("sdBox({p}, {})", v3(*size)), inherited),
            Node::RoundBox { size, radius } => self.leaf(
                k,
                &format!("sdRoundBox({p}, {}, {})", v3(*size), num(*radius)),
                inherited,
            ),
            Node::BoxFrame { size, thickness } => self.leaf(
                k,
                &format!("sdBoxFrame({p}, {}, {})", v3(*size), num(*thickness)),
                inherited,
            ),
            Node::Plane { normal, offset } => {
                let n = glam::Vec3::from(*normal).normalize();
                self.leaf(
                    k,
                    &format!("sdPlane({p}, {}, {})", v3(n.to_array()), num(*offset)),
                    inherited,
                )
            }
            Node::Torus { major, minor } => self.leaf(
                k,
                &format!("sdTorus({p}, vec2({}, {}))", num(*major), num(*minor)),
                inherited,
            ),
            Node::CappedTorus {
                major,
                minor,
                angle,
            } => {
                let (sn, cs) = angle.to_radians().sin_cos();
                self.leaf(
                    k,
                    &format!(
                        "sdCappedTorus({p}, vec2({}, {}), {}, {})",
                        num(sn),
                        num(cs),
                        num(*major),
                        num(*minor)
                    ),
                    inherited,
                )
            }
            Node::Cylinder { radius } => {
                self.leaf(k, &format!("sdCylinder({p}, {})", num(*radius)), inherited)
            }
            Node::CappedCylinder { radius, height } => self.leaf(
                k,
                &format!("sdCappedCylinder({p}, {}, {})", num(*radius), num(*height)),
                inherited,
            ),
            Node::Capsule { a, b, radius } => self.leaf(
                k,
                &format!("sdCapsule({p}, {}, {}, {})", v3(*a), v3(*b), num(*radius)),
                inherited,
            ),
            Node::Cone {
                bottom,
                top,
                height,
            } => self.leaf(
                k,
                &format!(
                    "sdCone({p}, {}, {}, {})",
                    num(*bottom),
                    num(*top),
                    num(*height)
                ),
                inherited,
            ),
            Node::Octahedron { size } => {
                self.leaf(k, &format!("sdOctahedron({p}, {})", num(*size)), inherited)
            }
            Node::HexPrism { radius, height } => self.leaf(
                k,
                &format!("sdHexPrism({p}, vec2({}, {}))", num(*radius), num(*height)),
                inherited,
            ),
            Node::Ellipsoid { radii } => {
                self.leaf(k, &format!("sdEllipsoid({p}, {})", v3(*radii)), inherited)
            }
            Node::Menger { size, iterations } => self.leaf2(
                k,
                &format!("sdMenger({p}, {}, {iterations})", num(*size)),
                inherited,
            ),
            Node::Mandelbulb { power, iterations } => self.leaf2(
                k,
                &format!("sdMandelbulb({p}, {}, {iterations})", num(*power)),
                inherited,
            ),
            Node::Revolve { offset, of } => {
                self.line(&format!(
                    "vec2 q{k} = vec2(length({p}.xz) - {}, {p}.y);",
                    num(*offset)
                ));
                let e = self.shape2d(k, of, &format!("q{k}"));
                self.leaf(k, &e, inherited)
            }
            Node::Extrude { height, of } => {
                let e = self.shape2d(k, of, &format!("{p}.xy"));
                self.line(&format!(
                    "vec2 x{k} = vec2({e}, abs({p}.z) - {});",
                    num(*height)
                ));
                self.leaf(
                    k,
                    &format!("min(max(x{k}.x, x{k}.y), 0.0) + length(max(x{k}, 0.0))"),
                    inherited,
                )
            }
            Node::Ref(_) | Node::Color { .. } => {
                unreachable!("a loaded scene's references and colours are expanded")
            }
            Node::Glsl { lipschitz, .. } => {
                let file = self.inputs.user_nodes[self.user];
                self.user += 1;
                self.leaf(
                    k,
                    &format!(
                        "userDistance({}({p}) / {})",
                        user_glsl::sdf_name(file),
                        num(*lipschitz)
                    ),
                    inherited,
                )
            }
            Node::Union(v) => self.union(k, node, v, p, inherited),
            Node::Pick(v) => self.pick(k, v, p, inherited),
            Node::CellScale { min, max, of } => {
                let cell = self.cell.clone().unwrap_or_else(|| "vec3(0.0)".into());
                let (lo, hi) = (num(*min), num(*max));
                self.line(&format!(
                    "float f{k} = mix({lo}, {hi}, cellValue({cell}, 2u));"
                ));
                self.line(&format!("vec3 p{k} = {p} / f{k};"));
                self.wrap(k, of, inherited, &format!(" * f{k}"))
            }
            Node::Intersection(v) => self.fold(k, v, p, inherited, Fold::Intersection),
            Node::Subtraction(v) => self.fold(k, v, p, inherited, Fold::Subtraction),
            Node::SmoothUnion { radius, of } => {
                let r = self.number(node, radius);
                self.smooth(k, of, p, inherited, "opSmoothUnion", &r)
            }
            Node::SmoothIntersection { radius, of } => {
                let r = self.number(node, radius);
                self.smooth(k, of, p, inherited, "opSmoothIntersection", &r)
            }
            Node::SmoothSubtraction { radius, of } => {
                let r = self.number(node, radius);
                self.smooth(k, of, p, inherited, "opSmoothSubtraction", &r)
            }
            Node::Round { radius, of } => {
                let (c, g) = self.node(of, p, inherited);
                self.pass(k, c, &format!("d{c} - {}", num(*radius)));
                // The glowing part grows with the rest.
                let g = g.map(|g| self.glow_value(k, &format!("{g} - {}", num(*radius))));
                (k, g)
            }
            Node::Onion { thickness, of } => {
                let (c, g) = self.node(of, p, inherited);
                self.pass(k, c, &format!("abs(d{c}) - {}", num(*thickness)));
                let g = g.map(|g| self.glow_value(k, &format!("abs({g}) - {}", num(*thickness))));
                (k, g)
            }
            Node::Blend { amount, a, b } => {
                let (ca, ga) = self.node(a, p, inherited);
                let (cb, gb) = self.node(b, p, inherited);
                let t = self.number(node, amount);
                self.line(&format!("float d{k} = mix(d{ca}, d{cb}, {t});"));
                if s {
                    self.line(&format!("float t{k} = mix(t{ca}, t{cb}, {t});"));
                    self.line(&format!("Surface s{k} = mixSurface(s{ca}, s{cb}, {t});"));
                }
                (k, ga.or(gb).map(|_| format!("d{k}")))
            }
            Node::Translate { by, of } => {
                if anchored {
                    // In the marching frame: the offsets below count it.
                    self.line(&format!("vec3 p{k} = {p};"));
                } else {
                    let by = self.vector(node, by);
                    self.line(&format!("vec3 p{k} = {p} - {by};"));
                }
                self.wrap(k, of, inherited, "")
            }
            Node::Rotate { axis, degrees, of } => {
                // The inverse rotation moves the point into the shape's frame.
                let m = match self.slot(node) {
                    Some(s) => format!(
                        "mat3(P.motion[{s}].xyz, P.motion[{}].xyz, P.motion[{}].xyz)",
                        s + 1,
                        s + 2
                    ),
                    None => {
                        let c = frame::rotation(*axis, degrees.value()).to_cols_array();
                        let cols: Vec<String> = c.iter().map(|x| num(*x)).collect();
                        format!("mat3({})", cols.join(", "))
                    }
                };
                self.line(&format!("vec3 p{k} = {m} * {p};"));
                self.wrap(k, of, inherited, "")
            }
            Node::Stretch { by, of } => {
                let (by, least) = match self.slot(node) {
                    Some(s) => (format!("P.motion[{s}].xyz"), format!("P.motion[{s}].w")),
                    None => {
                        let v = by.value();
                        (v3(v), num(v.iter().cloned().fold(f32::INFINITY, f32::min)))
                    }
                };
                self.line(&format!("vec3 p{k} = {p} / {by};"));
                self.wrap(k, of, inherited, &format!(" * {least}"))
            }
            Node::Scale { factor, of } => {
                let f = self.number(node, factor);
                self.line(&format!("vec3 p{k} = {p} / {f};"));
                self.wrap(k, of, inherited, &format!(" * {f}"))
            }
            Node::Repeat { period, of } => match self.reach(*period, of) {
                Some(reach) => self.repeat_across(k, p, *period, None, of, reach, inherited),
                None => {
                    self.line(&format!("vec3 p{k} = {p};"));
                    self.line(&format!("pRepeat(p{k}, {});", v3(*period)));
                    if self.reads_cell(of) {
                        self.line(&format!("vec3 c{k} = repeatCell({p}, {});", v3(*period)));
                        self.in_cell(format!("c{k}"), |g| g.wrap(k, of, inherited, ""))
                    } else {
                        self.wrap(k, of, inherited, "")
                    }
                }
            },
            Node::RepeatBounded { period, limit, of } => {
                let l = limit.map(|v| v as f32);
                match self.reach(*period, of) {
                    Some(reach) => self.repeat_across(k, p, *period, Some(l), of, reach, inherited),
                    None => {
                        self.line(&format!("vec3 p{k} = {p};"));
                        self.line(&format!(
                            "pRepeatBounded(p{k}, {}, {});",
                            v3(*period),
                            v3(l)
                        ));
                        if self.reads_cell(of) {
                            self.line(&format!(
                                "vec3 c{k} = clamp(repeatCell({p}, {}), -{}, {});",
                                v3(*period),
                                v3(l),
                                v3(l)
                            ));
                            self.in_cell(format!("c{k}"), |g| g.wrap(k, of, inherited, ""))
                        } else {
                            self.wrap(k, of, inherited, "")
                        }
                    }
                }
            }
            Node::Elongate { by, of } => {
                let h = v3(*by);
                self.line(&format!("vec3 p{k} = {p} - clamp({p}, -{h}, {h});"));
                self.wrap(k, of, inherited, "")
            }
            Node::Twist { rate, of } | Node::Bend { rate, of } => {
                let (reach, stretch) = turn(node).expect("validated: bounded");
                let op = if matches!(node, Node::Twist { .. }) {
                    "opTwist"
                } else {
                    "opBend"
                };
                let (rate, reach, stretch) = match self.slot(node) {
                    // The host's rate (radians), reach and stretch at the
                    // frame's time.
                    Some(s) => (
                        format!("P.motion[{s}].x"),
                        format!("P.motion[{s}].y"),
                        format!("P.motion[{s}].z"),
                    ),
                    None => (num(rate.value().to_radians()), num(reach), num(stretch)),
                };
                self.turn(k, op, &rate, &reach, &stretch, of, p, inherited)
            }
            Node::Displace { amount, scale, of } => {
                let (c, g) = self.node(of, p, inherited);
                let (a, l) = (num(*amount), num(displace_stretch(*amount, *scale)));
                self.line(&format!(
                    "float n{k} = {a} * valueNoise({p} / {});",
                    num(*scale)
                ));
                self.pass(k, c, &format!("(d{c} + n{k}) / {l}"));
                let g = g.map(|g| self.glow_value(k, &format!("({g} + n{k}) / {l}")));
                (k, g)
            }
            Node::Mirror { axes, of } => {
                self.line(&format!("vec3 p{k} = {p};"));
                for a in axes {
                    let c = ["x", "y", "z"][a.index()];
                    self.line(&format!("p{k}.{c} = abs(p{k}.{c});"));
                }
                self.wrap(k, of, inherited, "")
            }
            Node::Polar { count, axis, of } => {
                self.line(&format!("vec3 p{k} = {p};"));
                // The plane the copies turn in, as a swizzle (a, b).
                let (ia, ib, _) = bounds::polar_plane(*axis);
                let (ca, cb) = (["x", "y", "z"][ia], ["x", "y", "z"][ib]);
                if *axis == Axis::Y {
                    self.line(&format!("pPolar(p{k}, {});", num(*count as f32)));
                } else {
                    self.line(&format!(
                        "{{ vec2 q = p{k}.{ca}{cb}; pPolar2(q, {}); p{k}.{ca}{cb} = q; }}",
                        num(*count as f32)
                    ));
                }
                let reach = if self.inputs.scene.march.robust {
                    bounds::polar_copies_needed(*count, *axis, bounds::bounds(of)).unwrap_or(0)
                } else {
                    0
                };
                if reach == 0 {
                    return self.wrap(k, of, inherited, "");
                }
                // A child wider than its wedge: the copies in the wedges it
                // reaches, each at the folded point turned back by its turn.
                let wedge = std::f32::consts::TAU / *count as f32;
                let mut kids = Vec::new();
                // Each copy's user files are the same nodes' (as in
                // `repeat_across`): the counter starts over for each.
                let user = self.user;
                for j in -(reach as i32)..=reach as i32 {
                    self.user = user;
                    let (s, c) = (j as f32 * wedge).sin_cos();
                    let (s, c) = (num(s), num(c));
                    let w = j + reach as i32;
                    self.line(&format!("vec3 w{k}_{w} = p{k};"));
                    self.line(&format!(
                        "w{k}_{w}.{ca}{cb} = vec2(({c}) * p{k}.{ca} + ({s}) * p{k}.{cb}, -({s}) * p{k}.{ca} + ({c}) * p{k}.{cb});"
                    ));
                    kids.push(self.node(of, &format!("w{k}_{}", j + reach as i32), inherited));
                }
                self.fold_kids(k, &kids, Fold::Union)
            }
            Node::Material { name, of } => {
                let index = (self.inputs.material_index)(name);
                // Its textures' object point, where it is in the marching
                // frame, through its offset.
                let object = if self.in_frame {
                    format!("({})", self.own_point(node, p))
                } else {
                    p.to_string()
                };
                let glows = self.inputs.scene.materials[name].glow;
                let here = if glows { Glow::All } else { Glow::None };
                let (c, g) = self.node(of, p, here);
                self.line(&format!("float d{k} = d{c};"));
                if s {
                    self.line(&format!("float t{k} = t{c};"));
                    // The repetition's cell, for a PerCell texture.
                    let cell = self.cell.clone().unwrap_or_else(|| "vec3(0.0)".into());
                    // An inner material wins over this one.
                    self.line(&format!(
                        "Surface s{k} = s{c}.id < 0.0 ? material{index}(pw0, {object}, t{c}, {cell}) : s{c};"
                    ));
                }
                (k, g)
            }
        }
    }

    /// A 2D profile's distance at the 2D point `q`, as lines written and the
    /// name of the value (`e{k}_{n}`): the helpers of sdf.glsl, a polygon's
    /// edges written out (Quilez's winding test).
    fn shape2d(&mut self, k: usize, s: &Shape2D, q: &str) -> String {
        let n = self.next2d;
        self.next2d += 1;
        let e = format!("e{k}_{n}");
        let v2 = |v: [f32; 2]| format!("vec2({}, {})", num(v[0]), num(v[1]));
        match s {
            Shape2D::Circle { radius } => {
                self.line(&format!("float {e} = length({q}) - {};", num(*radius)));
            }
            Shape2D::Rect { size } => {
                self.line(&format!("float {e} = sdRect({q}, {});", v2(*size)));
            }
            Shape2D::RoundRect { size, radius } => {
                self.line(&format!(
                    "float {e} = sdRoundRect({q}, {}, {});",
                    v2(*size),
                    num(*radius)
                ));
            }
            Shape2D::Polygon { points } => {
                let m = points.len();
                self.line(&format!(
                    "float {e}d = dot({q} - {}, {q} - {}); float {e}s = 1.0;",
                    v2(points[0]),
                    v2(points[0])
                ));
                for i in 0..m {
                    let j = (i + m - 1) % m;
                    let (vi, vj) = (v2(points[i]), v2(points[j]));
                    self.line(&format!(
                        "{{ vec2 ed = {vj} - {vi}; vec2 w = {q} - {vi}; \
                         vec2 b = w - ed * clamp(dot(w, ed) / dot(ed, ed), 0.0, 1.0); \
                         {e}d = min({e}d, dot(b, b)); \
                         bvec3 c = bvec3({q}.y >= {vi}.y, {q}.y < {vj}.y, ed.x * w.y > ed.y * w.x); \
                         if (all(c) || all(not(c))) {{ {e}s = -{e}s; }} }}"
                    ));
                }
                self.line(&format!("float {e} = {e}s * sqrt({e}d);"));
            }
            Shape2D::Union2D(v) | Shape2D::Intersection2D(v) | Shape2D::Subtraction2D(v) => {
                let parts: Vec<String> = v.iter().map(|c| self.shape2d(k, c, q)).collect();
                let mut acc = parts[0].clone();
                for p in &parts[1..] {
                    acc = match s {
                        Shape2D::Union2D(_) => format!("min({acc}, {p})"),
                        Shape2D::Intersection2D(_) => format!("max({acc}, {p})"),
                        _ => format!("max({acc}, -({p}))"),
                    };
                }
                self.line(&format!("float {e} = {acc};"));
            }
            Shape2D::Translate2D { by, of } => {
                let c = self.shape2d(k, of, &format!("({q} - {})", v2(*by)));
                self.line(&format!("float {e} = {c};"));
            }
            Shape2D::Round2D { radius, of } => {
                let c = self.shape2d(k, of, q);
                self.line(&format!("float {e} = {c} - {};", num(*radius)));
            }
            Shape2D::Onion2D { thickness, of } => {
                let c = self.shape2d(k, of, q);
                self.line(&format!("float {e} = abs({c}) - {};", num(*thickness)));
            }
        }
        e
    }

    /// The node's first uniform slot, where its values move.
    fn slot(&self, node: &Node) -> Option<usize> {
        self.slots.get(&(node as *const Node)).copied()
    }

    /// A number of the node: its slot's where it moves, else the literal.
    fn number(&self, node: &Node, a: &Anim<f32>) -> String {
        match self.slot(node) {
            Some(s) => format!("P.motion[{s}].x"),
            None => num(a.value()),
        }
    }

    /// A vector of the node, likewise.
    fn vector(&self, node: &Node, a: &Anim<V3>) -> String {
        match self.slot(node) {
            Some(s) => format!("P.motion[{s}].xyz"),
            None => v3(a.value()),
        }
    }

    /// A leaf's glow distance follows from the glow it inherits.
    fn glow_of(&self, k: usize, inherited: Glow) -> Option<String> {
        (self.glow && inherited == Glow::All).then(|| format!("d{k}"))
    }

    fn leaf(&mut self, k: usize, expr: &str, inherited: Glow) -> (usize, Option<String>) {
        self.line(&format!("float d{k} = {expr};"));
        if self.surfaces {
            self.line(&format!("float t{k} = 0.0;"));
            self.line(&format!("Surface s{k} = noSurface();"));
        }
        (k, self.glow_of(k, inherited))
    }

    /// A leaf returning (distance, trap).
    fn leaf2(&mut self, k: usize, expr: &str, inherited: Glow) -> (usize, Option<String>) {
        self.line(&format!("vec2 r{k} = {expr};"));
        self.line(&format!("float d{k} = r{k}.x;"));
        if self.surfaces {
            self.line(&format!("float t{k} = r{k}.y;"));
            self.line(&format!("Surface s{k} = noSurface();"));
        }
        (k, self.glow_of(k, inherited))
    }

    /// A node that changes its child's distance by an expression.
    fn pass(&mut self, k: usize, c: usize, expr: &str) {
        self.line(&format!("float d{k} = {expr};"));
        if self.surfaces {
            self.line(&format!("float t{k} = t{c};"));
            self.line(&format!("Surface s{k} = s{c};"));
        }
    }

    /// A transform: the child at point `p{k}`, its distance times `scale`.
    fn wrap(
        &mut self,
        k: usize,
        of: &Node,
        inherited: Glow,
        scale: &str,
    ) -> (usize, Option<String>) {
        let (c, g) = self.node(of, &format!("p{k}"), inherited);
        self.pass(k, c, &format!("d{c}{scale}"));
        // The child's glowing part, moved the same way (not the whole
        // child: a transform above a union with one glowing member must not
        // make the others glow).
        let g = g.map(|g| {
            if scale.is_empty() {
                g
            } else {
                self.glow_value(k, &format!("{g}{scale}"))
            }
        });
        (k, g)
    }

    /// A twist or bend (`op`, inc/sdf.glsl): the child at the turned-back
    /// point, its distance over the turn's `stretch` within the cylinder
    /// of radius `reach` and added as squares to the way there outside.
    #[allow(clippy::too_many_arguments)]
    fn turn(
        &mut self,
        k: usize,
        op: &str,
        rate: &str,
        reach: &str,
        s: &str,
        of: &Node,
        p: &str,
        inherited: Glow,
    ) -> (usize, Option<String>) {
        self.line(&format!("vec4 w{k} = {op}({p}, {rate}, {reach});"));
        self.line(&format!("vec3 p{k} = w{k}.xyz;"));
        let (c, g) = self.node(of, &format!("p{k}"), inherited);
        self.pass(k, c, &format!("turnedDistance(d{c} / {s}, w{k}.w)"));
        let g = g.map(|g| self.glow_value(k, &format!("turnedDistance({g} / {s}, w{k}.w)")));
        (k, g)
    }

    /// Names a node's glow distance `g{k}`.
    fn glow_value(&mut self, k: usize, expr: &str) -> String {
        self.line(&format!("float g{k} = {expr};"));
        format!("g{k}")
    }

    /// Which neighbouring copies a repeated child needs, where it reaches
    /// past its cell and the march is robust; `None` for the classic
    /// repetition (one copy: the child stays in its cell, or its bounds
    /// are unknown).
    fn reach(&self, period: V3, of: &Node) -> Option<[[i32; 2]; 3]> {
        if !self.inputs.scene.march.robust {
            return None;
        }
        let needed = bounds::copies_needed(period, bounds::bounds(of));
        // Cells that pick different shapes: the distance jumps at the walls
        // unless the neighbours' shapes are evaluated too (at least the
        // adjacent cell on each repeated axis).
        let needed = match (needed, self.reads_cell(of)) {
            (Some(mut r), true) => {
                for (a, reach) in r.iter_mut().enumerate() {
                    if period[a] != 0.0 {
                        *reach = [reach[0].min(-1), reach[1].max(1)];
                    }
                }
                Some(r)
            }
            (r, _) => r,
        };
        needed.filter(|r| r.iter().any(|a| a != &[0, 0]))
    }

    /// Repetition of a child that reaches past its cell: the union of the
    /// copies in the neighbouring cells it reaches into (`reach`, from its
    /// bounds), so that a shape crossing a wall is whole; and, as every
    /// copy further away lies beyond the half cell around this one, the
    /// distance capped at the distance to there (a bound, never below half
    /// a cell; a loose cap would read as a near occluder to soft shadows,
    /// so it also counts the child's extent on the axes that do not
    /// repeat). `limit` for bounded repetition: copies past it are the end
    /// copy again.
    #[allow(clippy::too_many_arguments)]
    fn repeat_across(
        &mut self,
        k: usize,
        p: &str,
        period: V3,
        limit: Option<V3>,
        of: &Node,
        reach: [[i32; 2]; 3],
        inherited: Glow,
    ) -> (usize, Option<String>) {
        let per = v3(period);
        self.line(&format!("vec3 c{k} = repeatCell({p}, {per});"));
        if let Some(l) = limit {
            self.line(&format!("c{k} = clamp(c{k}, -{}, {});", v3(l), v3(l)));
        }
        self.line(&format!("vec3 x{k} = {p} - {per} * c{k};"));
        let user = self.user;
        let mut kids = Vec::new();
        for jx in reach[0][0]..=reach[0][1] {
            for jy in reach[1][0]..=reach[1][1] {
                for jz in reach[2][0]..=reach[2][1] {
                    let n = kids.len();
                    let j = v3([jx as f32, jy as f32, jz as f32]);
                    let cell = match limit {
                        Some(l) => format!("clamp(c{k} + {j}, -{}, {})", v3(l), v3(l)),
                        None => format!("c{k} + {j}"),
                    };
                    self.line(&format!("vec3 c{k}_{n} = {cell};"));
                    self.line(&format!("vec3 p{k}_{n} = {p} - {per} * c{k}_{n};"));
                    // Each copy is the same code, the same user files.
                    self.user = user;
                    let kid = self.in_cell(format!("c{k}_{n}"), |g| {
                        g.node(of, &format!("p{k}_{n}"), inherited)
                    });
                    kids.push(kid);
                }
            }
        }
        let (_, g) = self.fold_kids(k, &kids, Fold::Union);
        // Copies further along a crossing axis lie beyond the half cell
        // around this one on that axis, and within the child's bounds on
        // the axes that do not repeat: the distance to there, per axis.
        let child = bounds::bounds(of).expect("a reach is found from bounds");
        let axis = ["x", "y", "z"];
        let mut caps = Vec::new();
        for (a, r) in reach.iter().enumerate() {
            if r == &[0, 0] {
                continue;
            }
            let parts: Vec<String> = (0..3)
                .map(|b| {
                    let c = axis[b];
                    if b == a {
                        let half = num(period[a].abs() * 0.5);
                        format!("{half} + abs({half} - abs(x{k}.{c}))")
                    } else if period[b] == 0.0 {
                        format!(
                            "max(max({} - x{k}.{c}, x{k}.{c} - {}), 0.0)",
                            num(child.min[b]),
                            num(child.max[b])
                        )
                    } else {
                        "0.0".into()
                    }
                })
                .collect();
            caps.push(format!("length(vec3({}))", parts.join(", ")));
        }
        for cap in caps {
            self.line(&format!("d{k} = min(d{k}, {cap});"));
        }
        (k, g)
    }

    fn reads_cell(&self, node: &Node) -> bool {
        reads_cell(node, &self.inputs.scene.materials)
    }

    /// Emits `f` with `cell` as the nearest repetition's cell.
    fn in_cell<T>(&mut self, cell: String, f: impl FnOnce(&mut Self) -> T) -> T {
        let outer = self.cell.replace(cell);
        let r = f(self);
        self.cell = outer;
        r
    }

    /// One of the children, by a hash of the nearest repetition's cell:
    /// only the one kept is evaluated (each child's code in its own branch),
    /// its distance, surface and glow.
    fn pick(&mut self, k: usize, v: &[Node], p: &str, inherited: Glow) -> (usize, Option<String>) {
        match &self.cell {
            Some(cell) => {
                let line = format!("int i{k} = cellPick({cell}, {});", v.len());
                self.line(&line);
            }
            None => self.line(&format!("int i{k} = 0;")),
        }
        // Whether a child glows is known once it is emitted, inside its
        // branch: where glow is emitted at all, the pick has a glow
        // distance, FAR for a child that does not glow.
        let any_glow = self.glow;
        self.line(&format!("float d{k} = FAR;"));
        if self.surfaces {
            self.line(&format!("float t{k} = 0.0;"));
            self.line(&format!("Surface s{k} = noSurface();"));
        }
        if any_glow {
            self.line(&format!("float g{k} = FAR;"));
        }
        for (j, n) in v.iter().enumerate() {
            self.line(&format!("if (i{k} == {j}) {{"));
            let (c, g) = self.node(n, p, inherited);
            let mut then = format!("d{k} = d{c};");
            if self.surfaces {
                then.push_str(&format!(" t{k} = t{c}; s{k} = s{c};"));
            }
            if any_glow {
                // A child that does not glow is far from glowing.
                then.push_str(&format!(" g{k} = {};", g.unwrap_or_else(|| "FAR".into())));
            }
            self.line(&then);
            self.line("}");
        }
        (k, any_glow.then(|| format!("g{k}")))
    }

    /// Emits the children of a combination, less those left out.
    fn kids(&mut self, v: &[Node], p: &str, inherited: Glow) -> Vec<(usize, Option<String>)> {
        let leave_out = self.leave_out;
        v.iter()
            .filter(|n| !leave_out.iter().any(|l| std::ptr::eq(*l, *n)))
            .map(|n| self.node(n, p, inherited))
            .collect()
    }

    /// A union: its members, but each set of `INSTANCES` or more copies of
    /// one shape at still offsets (`instance_groups`) as one loop over a
    /// table of them in the uniform block, so that the code (and its
    /// compile) grows with the shapes, not with their copies. A loop takes
    /// every copy, on tiles that leave members out too (a left-out member's
    /// distance is never the least there: the same picture).
    fn union(
        &mut self,
        k: usize,
        node: &Node,
        v: &[Node],
        p: &str,
        inherited: Glow,
    ) -> (usize, Option<String>) {
        let groups: Vec<&InstanceGroup> = self
            .instances
            .iter()
            .filter(|g| std::ptr::eq(self.order[g.union], node))
            .collect();
        let looped: std::collections::HashSet<*const Node> = groups
            .iter()
            .flat_map(|g| g.members.iter().map(|&m| self.order[m] as *const Node))
            .collect();
        let leave_out = self.leave_out;
        // A member written twice, the same in every way, is one member: its
        // distance, surface and glow are the other's.
        let mut seen = std::collections::HashSet::new();
        let mut kids: Vec<(usize, Option<String>)> = v
            .iter()
            .filter(|n| !looped.contains(&(*n as *const Node)))
            .filter(|n| !leave_out.iter().any(|l| std::ptr::eq(*l, *n)))
            .filter(|n| !repeats_nothing(n) || seen.insert(format!("{n:?}")))
            .map(|n| self.node(n, p, inherited))
            .collect();
        for g in groups {
            kids.push(self.instances(g, p, inherited));
        }
        self.fold_kids(k, &kids, Fold::Union)
    }

    /// Copies of one shape as a loop over `P.instances` (`instance_values`
    /// fills it): each copy's own point (in the marching frame, the frame's
    /// origin in the copy's frame, `m * anchor + b`, from the host's f64
    /// offsets; outside it, the point less the copy's offset), the shape
    /// emitted once, outside the frame, and its distances, surfaces and
    /// glow folded as a union's.
    fn instances(
        &mut self,
        g: &InstanceGroup,
        p: &str,
        inherited: Glow,
    ) -> (usize, Option<String>) {
        let j = self.id();
        let n = g.members.len();
        let base = g.base;
        // In the frame, each copy's offset from the frame's origin (f64 on
        // the host, as an anchor's); outside it, the copy's translation.
        let point = format!("({p} - P.instances[{base} + i{j}].xyz)");
        self.line(&format!("float d{j} = FAR;"));
        if self.surfaces {
            self.line(&format!("float t{j} = 0.0;"));
            self.line(&format!("Surface s{j} = noSurface();"));
        }
        if self.glow {
            self.line(&format!("float g{j} = FAR;"));
        }
        self.line(&format!("for (int i{j} = 0; i{j} < {n}; i{j}++) {{"));
        self.line(&format!("vec3 q{j} = {point};"));
        let framed = self.in_frame;
        self.in_frame = false;
        let shape = instance_of(self.order[g.members[0]]).expect("a group's member is a copy");
        let (c, glow) = self.node(shape, &format!("q{j}"), inherited);
        self.in_frame = framed;
        if self.surfaces {
            self.line(&format!(
                "if (d{c} < d{j}) {{ d{j} = d{c}; t{j} = t{c}; s{j} = s{c}; }}"
            ));
        } else {
            self.line(&format!("d{j} = min(d{j}, d{c});"));
        }
        if let Some(glow) = &glow {
            self.line(&format!("g{j} = min(g{j}, {glow});"));
        }
        self.line("}");
        (j, glow.map(|_| format!("g{j}")))
    }

    fn fold(
        &mut self,
        k: usize,
        v: &[Node],
        p: &str,
        inherited: Glow,
        op: Fold,
    ) -> (usize, Option<String>) {
        let kids = self.kids(v, p, inherited);
        self.fold_kids(k, &kids, op)
    }

    /// Folds emitted children (their ids and glow distances) into node k.
    fn fold_kids(
        &mut self,
        k: usize,
        kids: &[(usize, Option<String>)],
        op: Fold,
    ) -> (usize, Option<String>) {
        let (first, _) = kids[0];
        self.line(&format!("float d{k} = d{first};"));
        if self.surfaces {
            self.line(&format!("float t{k} = t{first};"));
            self.line(&format!("Surface s{k} = s{first};"));
        }
        for (c, _) in &kids[1..] {
            let (cond, value) = match op {
                Fold::Union => (format!("d{c} < d{k}"), format!("d{c}")),
                Fold::Intersection => (format!("d{c} > d{k}"), format!("d{c}")),
                Fold::Subtraction => (format!("-d{c} > d{k}"), format!("-d{c}")),
            };
            if self.surfaces {
                self.line(&format!(
                    "if ({cond}) {{ d{k} = {value}; t{k} = t{c}; s{k} = s{c}; }}"
                ));
            } else {
                self.line(&format!(
                    "d{k} = {}(d{k}, {value});",
                    if op == Fold::Union { "min" } else { "max" }
                ));
            }
        }
        let glows: Vec<&String> = kids.iter().filter_map(|(_, g)| g.as_ref()).collect();
        let g = if glows.is_empty() {
            None
        } else if op == Fold::Union {
            // A union glows where its glowing members are.
            let mut e = glows[0].clone();
            for g in &glows[1..] {
                e = format!("min({e}, {g})");
            }
            self.line(&format!("float g{k} = {e};"));
            Some(format!("g{k}"))
        } else {
            Some(format!("d{k}"))
        };
        (k, g)
    }

    fn smooth(
        &mut self,
        k: usize,
        v: &[Node],
        p: &str,
        inherited: Glow,
        op: &str,
        radius: &str,
    ) -> (usize, Option<String>) {
        let kids = self.kids(v, p, inherited);
        let (first, _) = kids[0];
        self.line(&format!("float d{k} = d{first};"));
        if self.surfaces {
            self.line(&format!("float t{k} = t{first};"));
            self.line(&format!("Surface s{k} = s{first};"));
        }
        for (c, _) in &kids[1..] {
            self.line(&format!("vec2 h{k}_{c} = {op}(d{k}, d{c}, {radius});"));
            self.line(&format!("d{k} = h{k}_{c}.x;"));
            if self.surfaces {
                self.line(&format!("t{k} = mix(t{c}, t{k}, h{k}_{c}.y);"));
                self.line(&format!("s{k} = mixSurface(s{c}, s{k}, h{k}_{c}.y);"));
            }
        }
        let glows: Vec<&String> = kids.iter().filter_map(|(_, g)| g.as_ref()).collect();
        let g = if glows.is_empty() {
            None
        } else if glows.len() < kids.len() && op == "opSmoothUnion" {
            // Only some members glow: the glow is theirs, as in a union.
            let mut e = glows[0].clone();
            for g in &glows[1..] {
                e = format!("min({e}, {g})");
            }
            Some(self.glow_value(k, &e))
        } else {
            Some(format!("d{k}"))
        };
        (k, g)
    }
}

/// One material's surface function: its colour (textured), coefficients
/// and flags, read from the uniform array. Each field is read where it is
/// used: a local copy of the struct (`MaterialParams m = P.materials[i]`)
/// made lavapipe copy its whole level-colour array to memory for the
/// texture's per-pixel index, 7 of the composite pass's 23 ms on the seed
/// at 640x360.
fn material_fn(index: usize, m: &Material) -> String {
    let mut f = String::new();
    let _ = writeln!(
        f,
        "Surface material{index}(vec3 pw, vec3 po, float trap, vec3 cell) {{"
    );
    let m_ = format!("P.materials[{index}]");
    let color = match &m.texture {
        None => format!("{m_}.color"),
        Some(Texture::Checker { space, .. }) => {
            let q = if *space == Space::World { "pw" } else { "po" };
            let _ = writeln!(f, "    vec3 q = floor({q} / {m_}.texture_scale);");
            format!("(mod(q.x + q.y + q.z, 2.0) < 1.0 ? {m_}.color : {m_}.second_color)")
        }
        Some(Texture::Stripes { space, axis, .. }) => {
            let q = if *space == Space::World { "pw" } else { "po" };
            let c = ["x", "y", "z"][axis.index()];
            let _ = writeln!(f, "    float q = floor({q}.{c} / {m_}.texture_scale);");
            format!("(mod(q, 2.0) < 1.0 ? {m_}.color : {m_}.second_color)")
        }
        Some(Texture::FractalLevel { .. }) => {
            let _ = writeln!(
                f,
                "    int level = clamp(int(trap + 0.5), 0, int({m_}.level_count) - 1);"
            );
            format!("{m_}.levels[level].rgb")
        }
        Some(Texture::PerCell { .. }) => {
            format!("{m_}.levels[cellHash(cell, 1u) % uint({m_}.level_count)].rgb")
        }
    };
    let _ = writeln!(
        f,
        "    return Surface({color}, {m_}.emission, vec4({m_}.ambient, {m_}.diffuse, {m_}.specular, {m_}.shininess), {m_}.reflectivity, {m_}.glows, {index}.0);\n}}"
    );
    f
}

/// `sceneSpans`: each top-level region's stretch of a ray (`inc/bounds.glsl`),
/// the kind written out rather than read from the uniform block (a branch
/// on a uniform alone makes lavapipe recompile the shader per dispatch).
/// A half-space the ray leaves is dropped (a glowing one kept where the
/// glow is gathered); `sceneLeftPenumbra` gives their share of a soft
/// shadow.
fn spans_fn(regions: &[regions::Region]) -> String {
    let mut f = String::from(
        "#ifndef SEES_BOXES\n#define SEES_BOXES 1\n#endif\n\n\
         // Each top-level region's stretch of ro + t rd; glowing ones within `glow` more,\n\
         // exact planes' from `inner` above them where it is not negative (halfSpaceMargin).\n\
         void sceneSpans(vec3 ro, vec3 rd, float margin, float glow, float inner, out vec2 spans[BOUNDS_COUNT]) {\n    \
         vec3 inv = inverseDirection(rd);\n",
    );
    // The same in every pass's variant (SEES_BOXES or not): a normal taken
    // from it is the same on every tile.
    let mut alone = String::from(
        "// Whether p is within `reach` of one exact plane and farther from every other\n\
         // region (its normal in `n`): see nearHalfSpace.\n\
         bool sceneAlonePlane(vec3 p, float reach, out vec3 n) {\n    \
         int alone = 0;\n    n = vec3(0.0);\n",
    );
    let mut left = String::from(
        "// The least distance / t to the half-spaces sceneSpans drops, over 0 < t <= len.\n\
         float sceneLeftPenumbra(vec3 ro, vec3 rd, float len) {\n    float least = FAR;\n",
    );
    for (i, r) in regions.iter().enumerate() {
        let margin = if r.glows() { "margin + glow" } else { "margin" };
        let span = match r {
            // (None in a pass's variant for tiles whose rays are known on
            // the host to pass every box: render::tiles.)
            regions::Region::Box { .. } => {
                let _ = writeln!(alone, "    nearBox(P.bounds[{i}], p, reach, alone);");
                format!(
                    "#if SEES_BOXES\n    spans[{i}] = boxSpan(P.bounds[{i}], ro, inv, {margin});\n\
                     #else\n    spans[{i}] = vec2(1.0, 0.0);\n#endif"
                )
            }
            regions::Region::HalfSpace { .. } => {
                let drop = if r.glows() { "glow == 0.0" } else { "true" };
                let _ = writeln!(
                    left,
                    "    least = min(least, leftPenumbra(P.bounds[{i}], ro, rd, len));"
                );
                let _ = writeln!(
                    alone,
                    "    nearHalfSpace(P.bounds[{i}], p, reach, alone, n);"
                );
                format!(
                    "    spans[{i}] = halfSpaceSpan(P.bounds[{i}], ro, rd, \
                     halfSpaceMargin(P.bounds[{i}], {margin}, inner), {drop});"
                )
            }
        };
        let _ = writeln!(f, "{span}");
    }
    f.push_str("}\n\n");
    left.push_str("    return least;\n}\n\n");
    alone.push_str("    return alone == 1;\n}\n\n");
    f.push_str(&left);
    f.push_str(&alone);
    f
}

/// Generates `scene.glsl`.
pub fn generate(inputs: &Inputs<'_>) -> Generated {
    let scene = inputs.scene;
    let mut src = String::from(
        "// Generated by marcher from a scene file; edits here are lost.\n\
         #ifndef SCENE_GLSL\n#define SCENE_GLSL\n\n",
    );
    for (k, v) in defines(scene) {
        let _ = writeln!(src, "#define {k} {v}");
    }
    src.push_str("\n#include \"inc/params.glsl\"\n#include \"inc/sdf.glsl\"\n#include \"inc/surface.glsl\"\n#include \"inc/bounds.glsl\"\n\n");
    if let Some(regions) = regions::marched_regions(scene) {
        src.push_str(&spans_fn(&regions));
    }

    let user_files: Vec<(String, String)> = inputs
        .user_sources
        .iter()
        .enumerate()
        .map(|(i, s)| (user_glsl::include_name(i), s.clone()))
        .collect();
    // Each file once; its names are private to it (`user_glsl`), so no
    // macro or function of marcher's can reach into it. The time it reads
    // is the frame's (each motion-blur sample's).
    if !user_files.is_empty() {
        src.push_str(user_glsl::TIME_FN);
    }
    for (name, _) in &user_files {
        let _ = writeln!(src, "#include <{name}>");
    }

    for (i, m) in scene.materials.values().enumerate() {
        src.push_str(&material_fn(i, m));
        src.push('\n');
    }

    let root_glow = Glow::None;
    let frame = Frame::of(&scene.root);
    let slots = super::motion::slots(&scene.root);
    let order = preorder(&scene.root);
    let instances = instance_groups(&scene.root);
    let body = |surfaces: bool, glow: bool, leave_out: &[&Node]| {
        let mut g = Gen {
            inputs,
            order: &order,
            instances: &instances,
            slots: &slots,
            frame: &frame,
            in_frame: true,
            out: String::new(),
            next: 0,
            next2d: 0,
            user: 0,
            surfaces,
            glow,
            cell: None,
            leave_out,
        };
        let (k, gl) = g.node(&scene.root, "p0", root_glow);
        (g.out, k, gl)
    };
    let map_d = |leave_out: &[&Node]| {
        let (code, k, _) = body(false, false, leave_out);
        format!("float mapD(vec3 p0) {{\n    EVAL_COUNT();\n{code}    return d{k};\n}}\n\n")
    };
    let map_dg = |leave_out: &[&Node]| {
        let (code, k, gl) = body(false, true, leave_out);
        let glow = gl.unwrap_or_else(|| "FAR".into());
        format!(
            "// (distance, distance to glowing surfaces)\nvec2 mapDG(vec3 p0) {{\n    EVAL_COUNT();\n{code}    return vec2(d{k}, {glow});\n}}\n\n"
        )
    };
    let map_m = |leave_out: &[&Node]| {
        let (code, k, _) = body(true, false, leave_out);
        format!(
            "SceneHit mapM(vec3 p0) {{\n    EVAL_COUNT();\n    vec3 pw0 = p0 + P.anchor;\n{code}    return SceneHit(d{k}, t{k}, s{k}.id < 0.0 ? noSurface() : s{k});\n}}\n\n"
        )
    };
    let left_out = regions::left_out_of_half_space_tiles(scene);
    let whole_dg = map_dg(&[]);
    let whole = [map_d(&[]), whole_dg.clone(), map_m(&[])].concat();
    if left_out.is_empty() {
        src.push_str(&whole);
    } else {
        // A relaxed step is held back short of a glow by the glowing
        // surfaces' distance, which the members left out would give.
        let _ = write!(
            src,
            "// On tiles whose rays come near no box (the passes' variants,\n\
             // SEES_BOXES 0: render::tiles), the members within boxes are left out:\n\
             // there the least distance is a half-space's with them or without\n\
             // (scene::regions::left_out_of_half_space_tiles).\n\
             #if SEES_BOXES\n{whole}#else\n{}#if RELAX && GLOW\n{}#else\n{}#endif\n{}#endif\n",
            map_d(&left_out),
            whole_dg,
            map_dg(&left_out),
            map_m(&left_out),
        );
    }
    src.push_str("#endif\n");
    Generated {
        source: src,
        user_files,
    }
}

/// Whether a member may be dropped as the duplicate of another: not where
/// its code counts on being emitted (a user's file, whose nodes are
/// numbered in order; a moving value, whose slots are the node's).
fn repeats_nothing(n: &Node) -> bool {
    !n.any(&mut |m| matches!(m, Node::Glsl { .. }) || super::motion::node_moves(m))
}

/// How many copies of one shape a union's loop takes at the least (fewer
/// are written out, as before).
pub const INSTANCES: usize = 16;

/// The shape a union member copies, where it is a copy: `Translate(by: a
/// still offset, of: X)`, X's root a node with a point of its own (a
/// primitive, or a material over one: a node the marching frame lists),
/// and nothing in X moving, reading a definition or a user's file.
fn instance_of(node: &Node) -> Option<&Node> {
    let Node::Translate {
        by: Anim::Fixed(_),
        of,
    } = node
    else {
        return None;
    };
    let x: &Node = of;
    let own_point = matches!(
        frame::role(x),
        Role::Leaves(frame::Leave::Point) | Role::KeepsAndReads
    );
    let plain = !x.any(&mut |n| {
        super::motion::node_moves(n) || matches!(n, Node::Glsl { .. } | Node::Ref(_))
    });
    (own_point && plain).then_some(x)
}

/// A union's copies of one shape that its code loops over, as pre-order
/// indices of the tree (the same in the tree at any time, `SceneFile::at`).
#[derive(Clone, Debug, PartialEq)]
pub struct InstanceGroup {
    pub union: usize,
    /// The copies (`Translate` members), in the order the file writes them.
    pub members: Vec<usize>,
    /// Whether the union is in the marching frame (its table holds the
    /// copies' frame offsets, after the frame's matrix) or outside it (the
    /// copies' offsets).
    pub in_frame: bool,
    /// Its first slot in `P.instances`.
    pub base: usize,
}

impl InstanceGroup {
    /// The slots it takes: one a copy.
    pub fn slots(&self) -> usize {
        self.members.len()
    }
}

/// The tree's nodes in pre-order (the indices `InstanceGroup` uses).
pub fn preorder(root: &Node) -> Vec<&Node> {
    let mut v = Vec::new();
    fn visit<'a>(n: &'a Node, v: &mut Vec<&'a Node>) {
        v.push(n);
        for c in n.children() {
            visit(c, v);
        }
    }
    visit(root, &mut v);
    v
}

/// Every union's groups of `INSTANCES` or more copies of one shape, in
/// pre-order, while they fit `MAX_INSTANCE_SLOTS` (past, the copies are
/// written out).
pub fn instance_groups(root: &Node) -> Vec<InstanceGroup> {
    use marcher_interface::limits::MAX_INSTANCE_SLOTS;
    let order = preorder(root);
    let index: std::collections::HashMap<*const Node, usize> = order
        .iter()
        .enumerate()
        .map(|(i, n)| (*n as *const Node, i))
        .collect();
    let mut out = Vec::new();
    let mut used = 0;
    // Whether each node is in the marching frame: until a node that
    // leaves it, as the code generator goes.
    let mut framed = vec![true; order.len()];
    for (i, n) in order.iter().enumerate() {
        let inside = framed[i] && !matches!(frame::role(n), Role::Leaves(_));
        for c in n.children() {
            framed[index[&(c as *const Node)]] = inside;
        }
        let Node::Union(v) = n else { continue };
        let mut groups: Vec<Vec<usize>> = Vec::new();
        let mut key_of: std::collections::HashMap<String, usize> = Default::default();
        for m in v {
            if let Some(x) = instance_of(m) {
                let g = *key_of.entry(format!("{x:?}")).or_insert_with(|| {
                    groups.push(Vec::new());
                    groups.len() - 1
                });
                groups[g].push(index[&(m as *const Node)]);
            }
        }
        for members in groups.into_iter().filter(|g| g.len() >= INSTANCES) {
            let g = InstanceGroup {
                union: i,
                members,
                in_frame: framed[i],
                base: used,
            };
            if used + g.slots() > MAX_INSTANCE_SLOTS {
                continue;
            }
            used += g.slots();
            out.push(g);
        }
    }
    out
}

/// What `P.instances` holds for the groups of `instance_groups(root)`, from
/// the tree at a frame's time (`still`, the same tree with every motion
/// fixed) and the marching frame's origin `anchor`: in the frame, each
/// copy's offset from that origin (`frame::Anchor::offset`, in f64, small
/// where the copy is near the eye); outside it, each copy's translation.
pub fn instance_values(
    still: &Node,
    groups: &[InstanceGroup],
    anchor: glam::DVec3,
) -> Vec<[f32; 4]> {
    let order = preorder(still);
    let frame = Frame::of(still);
    let mut out = Vec::new();
    for g in groups {
        let shape = |m: usize| instance_of(order[m]).expect("a group's member is a copy");
        if g.in_frame {
            let anchors: Vec<frame::Anchor> = g
                .members
                .iter()
                .map(|&m| frame.find(shape(m)).expect("a copy leaves the frame").1)
                .collect();
            out.extend(
                anchors
                    .iter()
                    .map(|a| a.offset(anchor).as_vec3().extend(0.0).to_array()),
            );
        } else {
            out.extend(g.members.iter().map(|&m| match order[m] {
                Node::Translate { by, .. } => {
                    let b = by.value();
                    [b[0], b[1], b[2], 0.0]
                }
                _ => unreachable!("a group's member is a translation"),
            }));
        }
    }
    out
}

/// Whether the subtree has a distance that is an estimate rather than a
/// bound everywhere (a Mandelbulb's, loose close to its surface, or a Glsl
/// node's, only as good as its declared bound): over-relaxed steps, which
/// trust the distance at two points, are not taken there.
fn estimates(node: &Node) -> bool {
    node.any(&mut |n| matches!(n, Node::Mandelbulb { .. } | Node::Glsl { .. }))
}

/// Whether anything in the subtree reads the cell of the repetition above
/// it (a `Pick`, a `CellScale`, a material with a `PerCell` texture): the
/// repetition then names its cells, and evaluates its neighbours' copies,
/// which differ from this cell's.
fn reads_cell(node: &Node, materials: &std::collections::BTreeMap<String, Material>) -> bool {
    node.any(&mut |n| match n {
        Node::Pick(_) | Node::CellScale { .. } => true,
        Node::Material { name, .. } => materials
            .get(name)
            .is_some_and(|m| matches!(m.texture, Some(Texture::PerCell { .. }))),
        _ => false,
    })
}

/// Which of `count` children a `Pick` keeps in the repetition cell `c`:
/// the shaders' `cellPick` (shaders/inc/sdf.glsl), computed the same way,
/// for tests and tools that need to know a cell's pick.
pub fn cell_pick(c: [i32; 3], count: u32) -> u32 {
    cell_hash(c, 0) % count
}

/// `cellHash` in inc/sdf.glsl: a cell's hash, `salt` per use.
pub fn cell_hash(c: [i32; 3], salt: u32) -> u32 {
    let q = c.map(|x| x.wrapping_add(32768) as u32);
    let mut h = q[0].wrapping_mul(1_597_334_677)
        ^ q[1].wrapping_mul(3_812_015_801)
        ^ q[2].wrapping_mul(2_798_796_415)
        ^ salt.wrapping_mul(2_654_435_769);
    h = (h ^ (h >> 15)).wrapping_mul(2_246_822_519);
    h ^= h >> 13;
    h
}

/// `cellValue` in inc/sdf.glsl: a cell's value in [0, 1).
pub fn cell_value(c: [i32; 3], salt: u32) -> f32 {
    (cell_hash(c, salt) >> 8) as f32 / 16_777_216.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_read_back_exactly() {
        for x in [0.1f32, 1.0, -3.0, 1e-7, 123456.79, f32::MIN_POSITIVE, 0.3] {
            let s = num(x);
            assert!(
                s.contains('.') || s.contains('e'),
                "{s} is not a GLSL float"
            );
            assert_eq!(s.parse::<f32>().unwrap(), x);
        }
    }
}
