//! Checks made after parsing: value ranges, names that must exist, and the
//! limits on the tree's size. Each error names the node and field, and
//! where the node starts in the file.

use std::collections::BTreeSet;
use std::path::Path;

use super::error::SceneError;
use super::parse::{node_positions, string_position};
use super::source::shown;
use super::types::*;

use marcher_interface::limits::*;

struct Checker<'a> {
    file: &'a Path,
    positions: Vec<(String, usize, usize)>,
    next: usize,
    nodes: usize,
    materials: &'a BTreeSet<String>,
    defs: &'a BTreeSet<String>,
    def_trees: &'a std::collections::BTreeMap<String, Node>,
    /// The materials whose texture reads the repetition's cell.
    per_cell: BTreeSet<String>,
    /// What is valid but worth saying, at its node (`Scene::notes`).
    notes: Vec<SceneError>,
    /// How many repetitions are around the node being checked, where that
    /// is known (None in a definition: its place is its references').
    repetitions: Option<usize>,
    /// The product of the scales around the node being checked (in a
    /// definition, of those inside it; `lower` checks them in place).
    scale: f64,
    /// The nearest node around the one being checked whose code is made
    /// from its child's bounds once (a repetition, a twist, a bend): below
    /// it nothing may move.
    frozen: Option<&'static str>,
}

type Check = Result<(), String>;

fn positive(field: &str, v: f32) -> Check {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(format!("{field} must be a positive number, not {v}"))
    }
}

fn non_negative(field: &str, v: f32) -> Check {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(format!("{field} must be zero or more, not {v}"))
    }
}

fn finite(field: &str, v: &[f32]) -> Check {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(format!("{field} must be finite, not {v:?}"))
    }
}

/// A vector as a scene file writes it, `(1, 0.5, 0)`: each component to
/// `decimals` places, trailing zeros dropped.
pub(crate) fn vector(v: V3, decimals: usize) -> String {
    let n = |x: f32| {
        if x != 0.0 && (x.abs() >= 1e6 || x.abs() < 0.1f32.powi(decimals as i32)) {
            return number(x);
        }
        let s = format!("{x:.decimals$}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    };
    format!("({}, {}, {})", n(v[0]), n(v[1]), n(v[2]))
}

/// A number for a message: as written where that is short, with an
/// exponent where it is very large or small (1e30, not 31 digits).
pub fn number<T>(x: T) -> String
where
    T: Copy + Into<f64> + std::fmt::Display + std::fmt::LowerExp,
{
    let v: f64 = x.into();
    if v.is_finite() && v != 0.0 && (v.abs() >= 1e6 || v.abs() < 1e-4) {
        format!("{x:e}")
    } else {
        format!("{x}")
    }
}

/// Each component finite and zero or more.
fn non_negative3(field: &str, v: V3) -> Check {
    finite(field, &v)?;
    if v.iter().any(|x| *x < 0.0) {
        return Err(format!(
            "{field} {v:?} has a negative component; each must be zero or more"
        ));
    }
    Ok(())
}

/// A colour: each component finite, zero or more, and at most `MAX_COLOR`.
fn colour(field: &str, v: &V3) -> Check {
    non_negative3(field, *v)?;
    if v.iter().any(|x| *x > MAX_COLOR) {
        return Err(format!(
            "{field} {v:?} has a component above {MAX_COLOR}, the largest a colour may have"
        ));
    }
    Ok(())
}

/// A light's (or the glow's, `what`) colour and intensity: the colour a
/// colour, the intensity zero or more, and their product at most
/// `MAX_LIGHT` in each component (past it, lighting overflows float and the
/// frame would be NaN).
fn light_colour(what: &str, color: &V3, intensity: f32) -> Check {
    colour("color", color)?;
    non_negative("intensity", intensity)?;
    let brightest = color.iter().fold(0f32, |m, c| m.max(*c));
    if f64::from(brightest) * f64::from(intensity) > f64::from(MAX_LIGHT) {
        return Err(format!(
            "color times intensity reaches {:e}, past {MAX_LIGHT:e}, the brightest {what} may \
             be (lighting past it overflows)",
            f64::from(brightest) * f64::from(intensity)
        ));
    }
    Ok(())
}

/// "there is no WHAT `name`; " and then `lead` and the names there are, or
/// `none` where there are none.
fn unknown(what: &str, name: &str, known: &BTreeSet<String>, lead: &str, none: &str) -> String {
    let listed = if known.is_empty() {
        none.to_string()
    } else {
        let names: Vec<String> = known.iter().map(|k| format!("`{}`", shown(k))).collect();
        format!("{lead}{}", names.join(", "))
    };
    format!("there is no {what} `{}`; {listed}", shown(name))
}

fn positive3(field: &str, v: V3) -> Check {
    if v.iter().all(|x| x.is_finite() && *x > 0.0) {
        Ok(())
    } else {
        Err(format!("{field} must be positive on every axis, not {v:?}"))
    }
}

fn nonzero3(field: &str, v: V3) -> Check {
    finite(field, &v)?;
    if v.iter().map(|x| x * x).sum::<f32>() > 1e-12 {
        Ok(())
    } else {
        Err(format!("{field} must not be the zero vector"))
    }
}

fn at_most(field: &str, v: u32, lo: u32, hi: u32) -> Check {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(format!("{field} must be from {lo} to {hi}, not {v}"))
    }
}

fn count(name: &str, v: &[Node], min: usize) -> Check {
    if v.len() >= min {
        Ok(())
    } else {
        Err(format!(
            "{name} needs at least {min} shape{}, it has {}",
            if min == 1 { "" } else { "s" },
            v.len()
        ))
    }
}

impl Checker<'_> {
    fn error_at(&self, line: usize, col: usize, message: String) -> SceneError {
        SceneError {
            file: self.file.to_path_buf(),
            line,
            col,
            message,
        }
    }

    fn node(&mut self, node: &Node, depth: usize) -> Result<(), SceneError> {
        let name = node.name();
        // The next written node of this name is this one (pre-order).
        let (line, col) = match self.positions[self.next.min(self.positions.len())..]
            .iter()
            .position(|(n, _, _)| n == name)
        {
            Some(i) => {
                let at = self.next + i;
                self.next = at + 1;
                (self.positions[at].1, self.positions[at].2)
            }
            None => (1, 1),
        };
        self.nodes += 1;
        if self.nodes > MAX_NODES {
            return Err(self.error_at(
                line,
                col,
                format!("the scene has more than {MAX_NODES} nodes"),
            ));
        }
        if depth > MAX_DEPTH {
            return Err(self.error_at(
                line,
                col,
                format!("{name}: the tree is nested deeper than {MAX_DEPTH} levels"),
            ));
        }
        if let Err(message) = self.fields(node) {
            return Err(self.error_at(line, col, format!("{name}: {message}")));
        }
        if let Some(note) = note(node)
            .or_else(|| self.no_cell(node))
            .or_else(|| loop_jump(node))
            .or_else(|| match node {
                Node::Color { color, .. } => byte_scale("color", color),
                _ => None,
            })
        {
            let note = self.error_at(line, col, format!("{name}: {note}"));
            self.notes.push(note);
        }
        let repeats = matches!(node, Node::Repeat { .. } | Node::RepeatBounded { .. });
        let outer = self.repetitions;
        if repeats {
            self.repetitions = outer.map(|n| n + 1);
        }
        if let Some(around) = self.frozen {
            let moves = crate::motion::node_moves(node)
                || matches!(node, Node::Ref(r) if self.ref_moves(r, 0));
            if moves {
                return Err(self.error_at(
                    line,
                    col,
                    format!(
                        "{name}: nothing may move inside a {around} (its code is made from the \
                         bounds of what it holds, once): move the {around} itself, or put the \
                         moving shape beside it"
                    ),
                ));
            }
        }
        let outer_frozen = self.frozen;
        if let Node::Repeat { .. }
        | Node::RepeatBounded { .. }
        | Node::Polar { .. }
        | Node::Twist { .. }
        | Node::Bend { .. } = node
        {
            self.frozen = Some(name);
        }
        let outer_scale = self.scale;
        self.scale = composed_scale(outer_scale, node)
            .map_err(|message| self.error_at(line, col, format!("{name}: {message}")))?;
        for child in node.children() {
            self.node(child, depth + 1)?;
        }
        self.repetitions = outer;
        self.scale = outer_scale;
        self.frozen = outer_frozen;
        Ok(())
    }

    /// Whether the definition `name` (or one it refers to) holds a moving
    /// value; `depth` stops a cycle, which `cycles` reports.
    fn ref_moves(&self, name: &str, depth: usize) -> bool {
        let Some(tree) = self.def_trees.get(name) else {
            return false;
        };
        depth < MAX_DEPTH
            && tree.any(&mut |n| match n {
                Node::Ref(r) => self.ref_moves(r, depth + 1),
                n => crate::motion::node_moves(n),
            })
    }

    /// A node that reads the cell of the repetition around it (or a
    /// reference to a definition holding one) with none around it: every
    /// copy of it is the same.
    fn no_cell(&self, node: &Node) -> Option<String> {
        const NONE_AROUND: &str =
            "reads the cell of a Repeat or RepeatBounded around it, and there is none";
        if self.repetitions != Some(0) {
            return None;
        }
        if let Node::Ref(name) = node {
            let def = self.def_trees.get(name)?;
            let (what, reader) = self.uncelled(def, &mut BTreeSet::from([name.clone()]))?;
            return Some(format!(
                "its definition `{}` holds a {} that {NONE_AROUND}: {what}; put the \
                 reference inside a repetition",
                shown(name),
                reader.name()
            ));
        }
        let what = self.cell_reader(node)?;
        Some(format!(
            "it {NONE_AROUND}: {what}; put it inside a repetition"
        ))
    }

    /// What goes wrong where `node` reads a repetition's cell and has none.
    fn cell_reader(&self, node: &Node) -> Option<&'static str> {
        match node {
            Node::Pick(_) => Some("every copy is its first shape"),
            Node::CellScale { .. } => Some("every copy has the same size"),
            Node::Material { name, .. } if self.per_cell.contains(name) => {
                Some("a PerCell texture gives every copy the same colour")
            }
            _ => None,
        }
    }

    /// The first node in `node` (through references not yet `seen`) that
    /// reads a cell outside any repetition within it.
    fn uncelled<'n>(
        &'n self,
        node: &'n Node,
        seen: &mut BTreeSet<String>,
    ) -> Option<(&'static str, &'n Node)> {
        if let Some(what) = self.cell_reader(node) {
            return Some((what, node));
        }
        match node {
            Node::Repeat { .. } | Node::RepeatBounded { .. } => None,
            Node::Ref(name) if seen.insert(name.clone()) => {
                self.uncelled(self.def_trees.get(name)?, seen)
            }
            _ => node
                .children()
                .into_iter()
                .find_map(|c| self.uncelled(c, seen)),
        }
    }

    fn fields(&self, node: &Node) -> Check {
        match node {
            Node::Sphere { radius } => positive("radius", *radius),
            Node::Box { size } => positive3("size", *size),
            Node::RoundBox { size, radius } => {
                positive3("size", *size)?;
                non_negative("radius", *radius)?;
                let min = size.iter().cloned().fold(f32::INFINITY, f32::min);
                if *radius > min {
                    return Err(format!(
                        "radius {radius} is larger than the smallest half size {min}"
                    ));
                }
                Ok(())
            }
            Node::BoxFrame { size, thickness } => {
                positive3("size", *size)?;
                positive("thickness", *thickness)?;
                // A bar thicker than the box is no frame: the distance
                // then describes a box grown by the difference.
                let min = size.iter().cloned().fold(f32::INFINITY, f32::min);
                if *thickness > min {
                    return Err(format!(
                        "thickness {thickness} is larger than the smallest half size {min}: \
                         a frame's bars fit inside its box"
                    ));
                }
                Ok(())
            }
            Node::Plane { normal, offset } => {
                nonzero3("normal", *normal)?;
                finite("offset", &[*offset])
            }
            Node::Torus { major, minor } => {
                positive("major", *major)?;
                positive("minor", *minor)
            }
            Node::CappedTorus {
                major,
                minor,
                angle,
            } => {
                positive("major", *major)?;
                positive("minor", *minor)?;
                if !(angle.is_finite() && *angle > 0.0 && *angle <= 180.0) {
                    return Err(format!("angle must be in (0, 180] degrees, not {angle}"));
                }
                Ok(())
            }
            Node::Cylinder { radius } => positive("radius", *radius),
            Node::CappedCylinder { radius, height } => {
                positive("radius", *radius)?;
                positive("height", *height)
            }
            Node::Capsule { a, b, radius } => {
                finite("a", a)?;
                finite("b", b)?;
                positive("radius", *radius)
            }
            Node::Cone {
                bottom,
                top,
                height,
            } => {
                non_negative("bottom", *bottom)?;
                non_negative("top", *top)?;
                positive("height", *height)?;
                if *bottom == 0.0 && *top == 0.0 {
                    return Err("bottom and top radii are both zero".into());
                }
                Ok(())
            }
            Node::Octahedron { size } => positive("size", *size),
            Node::HexPrism { radius, height } => {
                positive("radius", *radius)?;
                positive("height", *height)
            }
            Node::Ellipsoid { radii } => positive3("radii", *radii),
            Node::Menger { size, iterations } => {
                positive("size", *size)?;
                at_most("iterations", *iterations, 0, MAX_MENGER_ITERATIONS)
            }
            Node::Mandelbulb { power, iterations } => {
                let (lo, hi) = MANDELBULB_POWERS;
                if !(power.is_finite() && *power >= lo && *power <= hi) {
                    return Err(format!("power must be from {lo} to {hi}, not {power}"));
                }
                at_most("iterations", *iterations, 1, MAX_MANDELBULB_ITERATIONS)
            }
            Node::Revolve { offset, of } => {
                non_negative("offset", *offset)?;
                shape2d(of, 0)
            }
            Node::Extrude { height, of } => {
                positive("height", *height)?;
                shape2d(of, 0)
            }
            Node::Glsl { lipschitz, .. } => positive("lipschitz", *lipschitz),
            Node::Ref(name) if !self.defs.contains(name) => Err(unknown(
                "definition",
                name,
                self.defs,
                "`defs` has ",
                "the scene has no `defs`",
            )),
            Node::Ref(_) => Ok(()),
            Node::Union(v) => count("Union", v, 1),
            Node::Pick(v) => count("Pick", v, 1),
            Node::Intersection(v) => count("Intersection", v, 1),
            Node::Subtraction(v) => count("Subtraction", v, 2),
            Node::SmoothUnion { radius, of } | Node::SmoothIntersection { radius, of } => {
                over_time("radius", radius, positive)?;
                count("it", of, 1)
            }
            Node::SmoothSubtraction { radius, of } => {
                over_time("radius", radius, positive)?;
                count("it", of, 2)
            }
            Node::Round { radius, .. } => non_negative("radius", *radius),
            Node::Onion { thickness, .. } => positive("thickness", *thickness),
            Node::Blend { amount, .. } => over_time("amount", amount, |field, amount| {
                if amount.is_finite() && (0.0..=1.0).contains(&amount) {
                    Ok(())
                } else {
                    Err(format!("{field} must be from 0 to 1, not {amount}"))
                }
            }),
            Node::Translate { by, .. } => anim3("by", by, true, None),
            Node::Rotate { axis, degrees, .. } => {
                nonzero3("axis", *axis)?;
                anim("degrees", degrees)
            }
            Node::Scale { factor, .. } => over_time("factor", factor, positive),
            Node::Stretch { by, .. } => anim3("by", by, false, Some(positive3)),
            Node::Repeat { period, .. } => {
                for v in period {
                    non_negative("period", *v)?;
                }
                Ok(())
            }
            Node::RepeatBounded { period, limit, .. } => {
                for v in period {
                    non_negative("period", *v)?;
                }
                for l in limit {
                    at_most("limit", *l, 0, MAX_REPEAT_LIMIT)?;
                }
                Ok(())
            }
            Node::Elongate { by, .. } => non_negative3("by", *by),
            Node::Twist { rate, of } | Node::Bend { rate, of } => {
                over_time("rate", rate, |f, v| finite(f, &[v]))?;
                // (Through a reference, checked once it is expanded.)
                if contains_ref(of) {
                    Ok(())
                } else {
                    turn(node)
                }
            }
            Node::CellScale { min, max, .. } => {
                positive("min", *min)?;
                positive("max", *max)?;
                if min > max {
                    return Err(format!("min ({min}) is more than max ({max})"));
                }
                Ok(())
            }
            Node::Displace { amount, scale, .. } => {
                non_negative("amount", *amount)?;
                positive("scale", *scale)?;
                let l = super::lipschitz::displace_stretch(*amount, *scale);
                stretch(
                    &format!(
                        "an amount of {} over a scale of {}",
                        number(*amount),
                        number(*scale)
                    ),
                    l,
                    "a smaller amount or a larger scale",
                )
            }
            Node::Mirror { axes, .. } => {
                if axes.is_empty() {
                    Err("axes must name at least one of X, Y, Z".into())
                } else {
                    Ok(())
                }
            }
            Node::Polar { count, .. } => at_most("count", *count, 1, MAX_POLAR_COUNT),
            Node::Color { color, .. } => colour("color", color),
            Node::Material { name, .. } => {
                if self.materials.contains(name) {
                    Ok(())
                } else {
                    Err(unknown(
                        "material",
                        name,
                        self.materials,
                        "the scene defines ",
                        "the scene defines none",
                    ))
                }
            }
        }
    }
}

/// Checks everything that parsing cannot. Errors point at the node
/// (or the section) they are about.
/// Checks a parsed scene against its source (for positions); returns the
/// notes on what is valid but costs or surprises (see `note`).
pub fn validate(
    scene: &SceneFile,
    source: &str,
    file: &Path,
) -> Result<Vec<SceneError>, SceneError> {
    let top = |message: String, what: &str| {
        let (line, col) = string_position(source, what, 0)
            .or_else(|| {
                source
                    .find(what)
                    .map(|i| super::source::line_col(source.as_bytes(), i))
            })
            .unwrap_or((1, 1));
        SceneError {
            file: file.to_path_buf(),
            line,
            col,
            message,
        }
    };
    if scene.lights.len() > MAX_LIGHTS {
        return Err(top(
            format!(
                "{} lights; at most {MAX_LIGHTS} are supported",
                scene.lights.len()
            ),
            "lights",
        ));
    }
    if scene.materials.len() > MAX_MATERIALS {
        return Err(top(
            format!(
                "{} materials; at most {MAX_MATERIALS} are supported",
                scene.materials.len()
            ),
            "materials",
        ));
    }
    for (name, m) in &scene.materials {
        material(m).map_err(|e| top(format!("material `{}`: {e}", shown(name)), name))?;
    }
    effects(&scene.effects).map_err(|e| top(e, "effects"))?;
    march(&scene.march).map_err(|e| top(e, "march"))?;
    lighting(&scene.lighting).map_err(|e| top(e, "lighting"))?;
    camera(&scene.camera).map_err(|e| top(format!("camera: {e}"), "camera"))?;
    for l in &scene.lights {
        light(l).map_err(|e| top(format!("light: {e}"), "lights"))?;
    }
    colour("background", &scene.background).map_err(|e| top(e, "background"))?;

    let names: BTreeSet<String> = scene.materials.keys().cloned().collect();
    let def_names: BTreeSet<String> = scene.defs.keys().cloned().collect();
    // The trees in the order the file writes them, so that each node is
    // matched with its own position.
    let at = |field: &str| super::parse::find_field(source, field).unwrap_or(usize::MAX);
    let (root_at, defs_at) = (at("root"), at("defs"));
    let (root_positions, def_positions) = (
        node_positions(source),
        super::parse::field_node_positions(source, "defs"),
    );
    let positions = if defs_at < root_at {
        [def_positions, root_positions].concat()
    } else {
        [root_positions, def_positions].concat()
    };
    let mut checker = Checker {
        file,
        positions,
        next: 0,
        nodes: 0,
        materials: &names,
        defs: &def_names,
        def_trees: &scene.defs,
        per_cell: scene
            .materials
            .iter()
            .filter(|(_, m)| matches!(m.texture, Some(Texture::PerCell { .. })))
            .map(|(name, _)| name.clone())
            .collect(),
        notes: Vec::new(),
        repetitions: None,
        scale: 1.0,
        frozen: None,
    };
    let mut defs: Vec<(&String, &Node)> = scene.defs.iter().collect();
    defs.sort_by_key(|(name, _)| def_position(source, name));
    let root = |checker: &mut Checker| {
        checker.repetitions = Some(0);
        let checked = checker.node(&scene.root, 1);
        checker.repetitions = None;
        checked
    };
    if defs_at < root_at {
        for (_, d) in &defs {
            checker.node(d, 1)?;
        }
        root(&mut checker)?;
    } else {
        root(&mut checker)?;
        for (_, d) in &defs {
            checker.node(d, 1)?;
        }
    }
    // Colours outside the tree written as bytes, each said at its section.
    let mut byte_notes = Vec::new();
    for (name, m) in &scene.materials {
        if let Anim::Fixed(c) = &m.color {
            if let Some(n) = byte_scale("color", c) {
                byte_notes.push(top(format!("material `{}`: {n}", shown(name)), name));
            }
        }
    }
    if let Some(n) = byte_scale("background", &scene.background) {
        byte_notes.push(top(n, "background"));
    }
    for l in &scene.lights {
        let (Light::Point { color, .. } | Light::Directional { color, .. }) = l;
        if let Some(n) = byte_scale("a light's color", color) {
            byte_notes.push(top(n, "lights"));
        }
    }
    checker.notes.extend(byte_notes);
    cycles(scene).map_err(|(from, to, message)| {
        let (line, col) = ref_position(source, def_position(source, &from), &to);
        SceneError {
            file: file.to_path_buf(),
            line,
            col,
            message,
        }
    })?;
    Ok(checker.notes)
}

/// The loaded tree's moving values fit their uniform slots, and a scene
/// whose tree moves has every marching-frame offset in the uniform block
/// (past `MAX_ANCHORS` they are written into the code, at one time).
pub fn moving_tree(scene: &SceneFile, source: &str, file: &Path) -> Result<(), SceneError> {
    let mut slots = 0;
    scene
        .root
        .walk(&mut |n| slots += crate::motion::slot_count(n));
    let at = |message: String| {
        let i = super::parse::find_field(source, "root").unwrap_or(0);
        let (line, col) = super::source::line_col(source.as_bytes(), i);
        SceneError {
            file: file.to_path_buf(),
            line,
            col,
            message,
        }
    };
    if slots > MAX_MOTION_SLOTS {
        return Err(at(format!(
            "the tree's moving values take {slots} uniform slots, more than the \
             {MAX_MOTION_SLOTS} there are (a translation, scale or radius takes one, a rotation \
             three; each copy of a definition its own)"
        )));
    }
    if slots > 0 {
        let anchors = super::frame::Frame::of(&scene.root).anchors.len();
        if anchors > MAX_ANCHORS {
            return Err(at(format!(
                "a tree that moves may hold at most {MAX_ANCHORS} shapes, materials and \
                 repetitions that leave the marching frame (this one holds {anchors}): \
                 group shapes under fewer nodes, or keep the tree still"
            )));
        }
    }
    Ok(())
}

/// Where the definition of `name` is written (its quoted name after
/// `defs:`), as a byte offset.
fn def_position(source: &str, name: &str) -> usize {
    let from = super::parse::find_field(source, "defs").unwrap_or(0);
    source[from..]
        .find(&format!("{name:?}"))
        .map_or(usize::MAX, |i| from + i)
}

/// The line and column of the first `Ref("name")` written after `after`.
fn ref_position(source: &str, after: usize, name: &str) -> (usize, usize) {
    let quoted = format!("{name:?}");
    let mut from = after.min(source.len());
    while let Some(i) = source[from..].find(&quoted) {
        let at = from + i;
        let before = source[..at].trim_end();
        if let Some(open) = before.strip_suffix('(') {
            if open.trim_end().ends_with("Ref") {
                let start = open.trim_end().len() - 3;
                return super::source::line_col(source.as_bytes(), start);
            }
        }
        from = at + quoted.len();
    }
    (1, 1)
}

/// The definitions that refer to themselves, directly or through others:
/// `Err((definition, the name it refers to, message))` for the first cycle.
fn cycles(scene: &SceneFile) -> Result<(), (String, String, String)> {
    fn refs(node: &Node, out: &mut Vec<String>) {
        if let Node::Ref(name) = node {
            out.push(name.clone());
        }
        for c in node.children() {
            refs(c, out);
        }
    }
    fn visit(
        name: &str,
        scene: &SceneFile,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Result<(), (String, String, String)> {
        if done.contains(name) {
            return Ok(());
        }
        path.push(name.to_string());
        let mut out = Vec::new();
        if let Some(def) = scene.defs.get(name) {
            refs(def, &mut out);
        }
        for to in out {
            if let Some(at) = path.iter().position(|n| *n == to) {
                let cycle: Vec<String> = path[at..]
                    .iter()
                    .chain(std::iter::once(&to))
                    .map(|n| format!("`{}`", shown(n)))
                    .collect();
                return Err((
                    name.to_string(),
                    to.clone(),
                    format!(
                        "Ref: the definition `{}` refers to itself: {}",
                        shown(&to),
                        cycle.join(" -> ")
                    ),
                ));
            }
            visit(&to, scene, path, done)?;
        }
        path.pop();
        done.insert(name.to_string());
        Ok(())
    }
    let mut done = BTreeSet::new();
    for name in scene.defs.keys() {
        visit(name, scene, &mut Vec::new(), &mut done)?;
    }
    Ok(())
}

/// The product of the scales around `node`'s children: `outer` times its
/// own factor where it scales. Scales multiply, so factors each valid
/// alone can together leave float32 (1e30 twice is 1e60): past
/// `MAX_COMPOSED_SCALE` either way the scene renders nothing it can trust.
pub(crate) fn composed_scale(outer: f64, node: &Node) -> Result<f64, String> {
    let Node::Scale { factor, .. } = node else {
        return Ok(outer);
    };
    // A moving factor at its least and its most (`fields` has refused one
    // without either); what goes on is the one further from 1.
    let (lo, hi) = crate::motion::range(factor).unwrap_or((1.0, 1.0));
    let (lo, hi) = (outer * f64::from(lo), outer * f64::from(hi));
    let scale = if hi.ln().abs() >= lo.ln().abs() {
        hi
    } else {
        lo
    };
    let most = f64::from(MAX_COMPOSED_SCALE);
    if hi > most || lo < 1.0 / most {
        return Err(format!(
            "with the scales around it, its shape is scaled by {scale:.1e}; scales together \
             must stay between {:.0e} and {most:.0e} (float32's range: beyond, distances \
             overflow and the picture is empty)",
            1.0 / most
        ));
    }
    Ok(scale)
}

/// Why a `Twist` or `Bend` of an unbounded shape is refused.
const UNBOUNDED_TURN: &str = "its shape needs bounds (its reach from the axis sets the \
     bound), and a plane, cylinder, endless repetition or Glsl node has none";

/// A twist or bend: its shape has bounds, and the stretch they give is one
/// a march can use.
pub(crate) fn turn(node: &Node) -> Check {
    let (Node::Twist { rate, .. } | Node::Bend { rate, .. }) = node else {
        return Ok(());
    };
    // A moving rate at its steepest (`fields` has refused one without end).
    let (lo, hi) = crate::motion::range(rate).unwrap_or((0.0, 0.0));
    let steepest = if hi.abs() >= lo.abs() { hi } else { lo };
    let Some((reach, l)) = super::lipschitz::turn_at(node, steepest) else {
        return Err(UNBOUNDED_TURN.into());
    };
    stretch(
        &format!(
            "a rate of {} degrees a unit over a shape reaching {} from the axis",
            number(steepest),
            number(reach)
        ),
        l,
        "a lower rate or a smaller shape",
    )
}

/// A deformation's stretch `l` (what its distance is divided by), from
/// `what`, is at most MAX_STRETCH.
fn stretch(what: &str, l: f32, fix: &str) -> Check {
    if l.is_finite() && l <= MAX_STRETCH {
        Ok(())
    } else {
        Err(format!(
            "{what} divides the distance by {} (at most {MAX_STRETCH}: beyond, each step is \
             less than a thousandth of the way and hits land that many hit epsilons short of \
             the surface); {fix}",
            number(l)
        ))
    }
}

/// A 2D profile's values: sizes positive, points finite, 3 to 64 of them,
/// nested no deeper than the tree may be.
fn shape2d(s: &Shape2D, depth: usize) -> Check {
    if depth > MAX_DEPTH {
        return Err(format!(
            "the profile is nested deeper than {MAX_DEPTH} levels"
        ));
    }
    let list = |v: &[Shape2D], what: &str, min: usize| -> Check {
        if v.len() < min {
            return Err(format!(
                "{what} needs at least {min} shapes, it has {}",
                v.len()
            ));
        }
        v.iter().try_for_each(|c| shape2d(c, depth + 1))
    };
    match s {
        Shape2D::Circle { radius } => positive("radius", *radius),
        Shape2D::Rect { size } => positive("size", size[0]).and_then(|_| positive("size", size[1])),
        Shape2D::RoundRect { size, radius } => {
            positive("size", size[0])?;
            positive("size", size[1])?;
            non_negative("radius", *radius)?;
            if *radius > size[0].min(size[1]) {
                return Err(format!(
                    "radius {radius} is more than the smaller half size {}",
                    size[0].min(size[1])
                ));
            }
            Ok(())
        }
        Shape2D::Polygon { points } => {
            if !(3..=64).contains(&points.len()) {
                return Err(format!(
                    "a Polygon has 3 to 64 points, not {}",
                    points.len()
                ));
            }
            points.iter().try_for_each(|p| finite("a point", p))
        }
        Shape2D::Union2D(v) => list(v, "Union2D", 1),
        Shape2D::Intersection2D(v) => list(v, "Intersection2D", 1),
        Shape2D::Subtraction2D(v) => list(v, "Subtraction2D", 2),
        Shape2D::Translate2D { by, of } => {
            finite("by", by)?;
            shape2d(of, depth + 1)
        }
        Shape2D::Round2D { radius, of } => {
            non_negative("radius", *radius)?;
            shape2d(of, depth + 1)
        }
        Shape2D::Onion2D { thickness, of } => {
            positive("thickness", *thickness)?;
            shape2d(of, depth + 1)
        }
    }
}

/// A colour that looks written on a 0-255 scale (whole numbers, one past
/// 10: no light is meant ten times as bright as white): taken as asked,
/// and said.
fn byte_scale(field: &str, c: &V3) -> Option<String> {
    let looks = c.iter().any(|&x| x > 10.0)
        && c.iter()
            .all(|&x| x.fract() == 0.0 && (0.0..=255.0).contains(&x));
    looks.then(|| {
        format!(
            "{field} {} looks like a 0-255 colour; colours here go from 0 to 1 (above 1 is \
             brighter than white): {} is the same colour",
            vector(*c, 1),
            vector(c.map(|x| x / 255.0), 3)
        )
    })
}

/// A looped track of keyframes whose last key is not its first jumps
/// back once a loop: said, as it is seldom meant.
fn loop_jump(node: &Node) -> Option<String> {
    use crate::motion::AnimRef;
    fn jumps<T: crate::motion::Moves>(a: &Anim<T>) -> bool {
        matches!(a, Anim::Moving(Motion::Keyframes { keys, looped: true, .. })
            if keys.len() > 1 && keys[0].1.to_d() != keys[keys.len() - 1].1.to_d())
    }
    crate::motion::node_anims(node).into_iter().find_map(|a| {
        let j = match a {
            AnimRef::Number(a) => jumps(a),
            AnimRef::Vector(a) => jumps(a),
        };
        j.then(|| {
            "its looped keyframes end away from their first key, so the value jumps back to \
             it at each loop (end on the first key's value for a closed loop)"
                .to_string()
        })
    })
}

/// Whether a reference is anywhere in the subtree.
fn contains_ref(node: &Node) -> bool {
    node.any(&mut |n| matches!(n, Node::Ref(_)))
}

/// What a valid node does that its author may not expect: a repeated
/// child larger than its cell (drawn whole, by evaluating the copies in
/// the neighbouring cells it reaches, which costs evaluations, or cut at
/// the cell walls by the naive march).
fn note(node: &Node) -> Option<String> {
    if let Node::Polar { count, axis, of } = node {
        let b = super::bounds::bounds(of)?;
        let reach = match super::bounds::polar_copies_needed(*count, *axis, Some(b)) {
            Some(0) => return None,
            Some(_) => {
                "each copy is also evaluated in the neighbouring wedges it reaches (more \
                 evaluations a step)"
            }
            None => "it reaches more than 3 wedges past its own, where it is cut",
        };
        return Some(format!(
            "the repeated shape, from {} to {}, reaches past its wedge ({} degrees): \
             {reach}; the shape nearer its wedge's middle, or fewer copies, keeps \
             them apart",
            vector(b.min.to_array(), 3),
            vector(b.max.to_array(), 3),
            number(360.0 / *count as f32),
        ));
    }
    let (Node::Repeat { period, of } | Node::RepeatBounded { period, of, .. }) = node else {
        return None;
    };
    let b = super::bounds::bounds(of)?;
    let reach = match super::bounds::copies_needed(*period, Some(b)) {
        Some(r) if r.iter().all(|a| a == &[0, 0]) => return None,
        Some(_) => {
            "each copy is also evaluated in the neighbouring cells it reaches (more \
                    evaluations a step)"
        }
        None => "it reaches more than 3 cells past its own, where it is cut",
    };
    Some(format!(
        "the repeated shape, from {} to {}, reaches past its cell (the period {} around the \
         origin): {reach}; a larger period, or the shape centred, keeps the copies apart",
        vector(b.min.to_array(), 3),
        vector(b.max.to_array(), 3),
        vector(*period, 4),
    ))
}

fn material(m: &Material) -> Check {
    anim3(
        "color",
        &m.color,
        false,
        Some(|f: &str, c: V3| colour(f, &c)),
    )?;
    over_time("emission", &m.emission, coefficient)?;
    for (f, v) in [
        ("ambient", m.ambient),
        ("diffuse", m.diffuse),
        ("specular", m.specular),
    ] {
        coefficient(f, v)?;
    }
    if let Some(s) = m.shininess {
        positive("shininess", s)?;
    }
    if !(0.0..=1.0).contains(&m.reflectivity) {
        return Err(format!(
            "reflectivity must be from 0 to 1, not {}",
            m.reflectivity
        ));
    }
    match &m.texture {
        None => Ok(()),
        Some(Texture::Checker { other, scale, .. })
        | Some(Texture::Stripes { other, scale, .. }) => {
            colour("texture colour", other)?;
            positive("texture scale", *scale)
        }
        Some(Texture::FractalLevel { colors }) => palette("FractalLevel", colors),
        Some(Texture::PerCell { colors }) => palette("PerCell", colors),
    }
}

/// A texture's list of colours: 1 to MAX_LEVEL_COLORS, each finite.
fn palette(texture: &str, colors: &[V3]) -> Check {
    if colors.is_empty() || colors.len() > MAX_LEVEL_COLORS {
        return Err(format!(
            "{texture} needs 1 to {MAX_LEVEL_COLORS} colours, not {}",
            colors.len()
        ));
    }
    colors
        .iter()
        .try_for_each(|c| colour(&format!("{texture} colour"), c))
}

fn effects(list: &[Effect]) -> Check {
    let mut seen = BTreeSet::new();
    for e in list {
        let name = e.kind().name();
        if !seen.insert(name) {
            return Err(format!("effect {name} is listed twice"));
        }
        let r = match e {
            Effect::Shadows(Shadows::Hard) => Ok(()),
            Effect::Shadows(Shadows::Soft { k } | Shadows::Improved { k }) => positive("k", *k),
            Effect::Reflections { bounces } => at_most("bounces", *bounces, 1, MAX_BOUNCES),
            Effect::Glow {
                color,
                intensity,
                radius,
            } => light_colour("the glow", color, *intensity)
                .and_then(|_| positive("radius", *radius)),
            Effect::Attenuation { coefficient } => non_negative("coefficient", *coefficient),
            Effect::Fog { color, density } => color
                .as_ref()
                .map_or(Ok(()), |c| colour("color", c))
                .and_then(|_| non_negative("density", *density)),
            Effect::AmbientOcclusion {
                samples,
                distance,
                strength,
            } => at_most("samples", *samples, 1, MAX_AO_SAMPLES)
                .and_then(|_| positive("distance", *distance))
                .and_then(|_| non_negative("strength", *strength)),
            Effect::AntiAliasing { samples } => at_most("samples", *samples, 1, MAX_AA_SAMPLES),
            Effect::Sky {
                zenith,
                horizon,
                ground,
                sun,
                glow,
            } => colour("zenith", zenith)
                .and_then(|_| colour("horizon", horizon))
                .and_then(|_| ground.as_ref().map_or(Ok(()), |g| colour("ground", g)))
                .and_then(|_| non_negative("sun", *sun))
                .and_then(|_| {
                    if *sun > 45.0 {
                        Err(format!("sun {sun} degrees across is more than 45"))
                    } else {
                        Ok(())
                    }
                })
                .and_then(|_| coefficient("glow", *glow)),
            Effect::DepthOfField {
                aperture,
                focus,
                samples,
            } => at_most("samples", *samples, 1, MAX_BLUR_SAMPLES)
                .and_then(|_| non_negative("aperture", *aperture))
                .and_then(|_| positive("focus", *focus)),
            Effect::MotionBlur { shutter, samples } => {
                at_most("samples", *samples, 1, MAX_BLUR_SAMPLES)
                    .and_then(|_| positive("shutter", *shutter))
                    .and_then(|_| {
                        if *shutter > 10.0 {
                            Err(format!("shutter {shutter} s is more than 10 s"))
                        } else {
                            Ok(())
                        }
                    })
            }
        };
        r.map_err(|m| format!("effect {name}: {m}"))?;
    }
    // Anti-aliasing, the lens and motion blur multiply a pixel's samples.
    let total: u64 = list
        .iter()
        .map(|e| match e {
            Effect::AntiAliasing { samples }
            | Effect::DepthOfField { samples, .. }
            | Effect::MotionBlur { samples, .. } => u64::from(*samples),
            _ => 1,
        })
        .product();
    if total > u64::from(MAX_PIXEL_SAMPLES) {
        return Err(format!(
            "AntiAliasing, DepthOfField and MotionBlur take {total} samples a pixel together \
             (each one's samples times the others'), more than {MAX_PIXEL_SAMPLES}"
        ));
    }
    Ok(())
}

fn march(m: &March) -> Check {
    at_most("march.max_steps", m.max_steps, 1, MAX_STEPS)?;
    at_most("march.shadow_steps", m.shadow_steps, 1, MAX_STEPS)?;
    positive("march.max_distance", m.max_distance)?;
    positive("march.hit_epsilon", m.hit_epsilon)?;
    if let Some(e) = m.normal_epsilon {
        positive("march.normal_epsilon", e)?;
    }
    if let Some(e) = m.shadow_epsilon {
        positive("march.shadow_epsilon", e)?;
    }
    non_negative("march.relative_epsilon", m.relative_epsilon)
}

fn lighting(l: &Lighting) -> Check {
    coefficient("lighting.ambient", l.ambient)?;
    coefficient("lighting.diffuse", l.diffuse)?;
    coefficient("lighting.specular", l.specular)?;
    positive("lighting.shininess", l.shininess)
}

/// A lighting coefficient (the scene's, or a material's multiplier of it):
/// zero or more and at most `MAX_COLOR`, so that with bounded colours and
/// lights no lit colour overflows.
fn coefficient(field: &str, v: f32) -> Check {
    non_negative(field, v)?;
    if v > MAX_COLOR {
        return Err(format!(
            "{field} {v} is above {MAX_COLOR}, the most it may be"
        ));
    }
    Ok(())
}

fn fov(v: f32) -> Check {
    if v.is_finite() && v > 0.0 && v < 180.0 {
        Ok(())
    } else {
        Err(format!("fov must be between 0 and 180 degrees, not {v}"))
    }
}

fn camera(c: &Camera) -> Check {
    match c {
        Camera::Orbit {
            target,
            distance,
            pitch,
            speed,
            phase,
            fov: f,
        } => {
            finite("target", target)?;
            positive("distance", *distance)?;
            finite("pitch, speed and phase", &[*pitch, *speed, *phase])?;
            if pitch.abs() >= std::f32::consts::FRAC_PI_2 {
                return Err(format!(
                    "pitch {pitch} looks straight up or down; keep it within ±1.57 radians"
                ));
            }
            fov(*f)
        }
        Camera::LookAt {
            eye,
            target,
            fov: f,
        } => {
            finite("eye", eye)?;
            finite("target", target)?;
            let d = [target[0] - eye[0], target[1] - eye[1], target[2] - eye[2]];
            nonzero3("target - eye", d)?;
            if d[0].abs() < 1e-6 && d[2].abs() < 1e-6 {
                return Err("the eye looks straight up or down; move it off the vertical".into());
            }
            fov(*f)
        }
        Camera::Path { keys, fov: f, .. } => {
            if keys.is_empty() {
                return Err("a path needs at least one key".into());
            }
            for k in keys {
                finite("key", &[k.time])?;
                finite("eye", &k.eye)?;
                finite("target", &k.target)?;
            }
            if keys.windows(2).any(|w| w[1].time <= w[0].time) {
                return Err("key times must increase".into());
            }
            fov(*f)
        }
    }
}

/// A motion in itself: finite numbers, keys in order; an orbit only where
/// a point moves (`point`).
fn motion<T: crate::motion::Moves>(field: &str, m: &Motion<T>, point: bool) -> Check {
    let fin = |what: &str, v: T| {
        let d = v.to_d();
        if d.is_finite() {
            Ok(())
        } else {
            Err(format!("{field}: {what} must be finite"))
        }
    };
    match m {
        Motion::Static(v) => fin("the value", *v),
        Motion::Orbit {
            centre,
            radius,
            speed,
            phase,
        } => {
            if !point {
                return Err(format!(
                    "{field}: an Orbit moves a point (a translation, a light); a number, a \
                     colour or a stretch moves by Swing, Keyframes or Drift"
                ));
            }
            finite(&format!("{field}: the orbit's centre"), centre)?;
            finite(
                &format!("{field}: the orbit's radius, speed and phase"),
                &[*radius, *speed, *phase],
            )
        }
        Motion::Swing {
            centre,
            amplitude,
            rate,
            phase,
        } => {
            fin("the swing's centre", *centre)?;
            fin("the swing's amplitude", *amplitude)?;
            finite(
                &format!("{field}: the swing's rate and phase"),
                &[*rate, *phase],
            )
        }
        Motion::Keyframes { keys, .. } => {
            if keys.is_empty() {
                return Err(format!("{field}: keyframes need at least one key"));
            }
            if keys.windows(2).any(|w| w[1].0 <= w[0].0) {
                return Err(format!("{field}: key times must increase"));
            }
            keys.iter().try_for_each(|(t, v)| {
                finite(&format!("{field}: a key's time"), &[*t])?;
                fin("a key's value", *v)
            })
        }
        Motion::Drift { from, rate } => {
            fin("the drift's start", *from)?;
            fin("the drift's rate", *rate)
        }
    }
}

/// Why a value that drifts is refused where a bound applies.
fn drifts(field: &str) -> String {
    format!(
        "{field} drifts without end, past the values it may take; a Swing or looped Keyframes \
         keep it within them"
    )
}

/// A number that may move and takes any finite value.
fn anim(field: &str, a: &Anim<f32>) -> Check {
    match a {
        Anim::Fixed(v) => finite(field, &[*v]),
        Anim::Moving(m) => motion(field, m, false),
    }
}

/// A number that may move, `check` holding at the least and the most it
/// takes (so at every time); one that drifts without end is refused
/// where a check bounds it.
fn over_time(field: &str, a: &Anim<f32>, check: impl Fn(&str, f32) -> Check) -> Check {
    anim(field, a)?;
    match crate::motion::range(a) {
        Some((lo, hi)) => check(field, lo).and_then(|_| check(field, hi)),
        None => Err(drifts(field)),
    }
}

/// A vector that may move: finite, an orbit only where it is a point, and
/// `check` (where given) at its least and most on each axis.
fn anim3(field: &str, a: &Anim<V3>, point: bool, check: Option<fn(&str, V3) -> Check>) -> Check {
    match a {
        Anim::Fixed(v) => finite(field, v)?,
        Anim::Moving(m) => motion(field, m, point)?,
    }
    let Some(check) = check else {
        return Ok(());
    };
    match crate::motion::range3(a) {
        Some((lo, hi)) => check(field, lo).and_then(|_| check(field, hi)),
        None => Err(drifts(field)),
    }
}

fn light(l: &Light) -> Check {
    match l {
        Light::Point {
            position,
            color,
            intensity,
        } => {
            anim3("position", position, true, None)?;
            light_colour("a light", color, *intensity)
        }
        Light::Directional {
            direction,
            color,
            intensity,
        } => {
            anim3("direction", direction, true, None)?;
            match direction {
                Anim::Fixed(d) | Anim::Moving(Motion::Static(d)) => nonzero3("direction", *d)?,
                // A circle through the origin has no direction there.
                Anim::Moving(Motion::Orbit { centre, radius, .. }) => {
                    let off = (centre[0].hypot(centre[2]) - radius.abs()).abs();
                    if centre[1] == 0.0 && off <= 1e-6 * radius.abs().max(1.0) {
                        return Err(
                            "direction: the orbit passes through (0, 0, 0), where a light has \
                             no direction; move its centre off the plane or change its radius"
                                .into(),
                        );
                    }
                }
                // A drift passes through it where every axis is 0 at once.
                Anim::Moving(Motion::Drift { from, rate }) => {
                    let mut at: Option<f64> = None;
                    let mut through = true;
                    for c in 0..3 {
                        let (f, r) = (f64::from(from[c]), f64::from(rate[c]));
                        if r == 0.0 {
                            through &= f == 0.0;
                        } else {
                            let t = -f / r;
                            through &= at.is_none_or(|a| (a - t).abs() <= 1e-9 * t.abs().max(1.0));
                            at = Some(t);
                        }
                    }
                    if through {
                        return Err(format!(
                            "direction: the drift passes through (0, 0, 0) (at t = {} s), where \
                             a light has no direction",
                            number(at.unwrap_or(0.0) as f32)
                        ));
                    }
                }
                // What moves otherwise stays within its range on each axis:
                // a range holding (0, 0, 0) may pass through it.
                moving => {
                    if let Some((lo, hi)) = crate::motion::range3(moving) {
                        if (0..3).all(|c| lo[c] <= 0.0 && hi[c] >= 0.0) {
                            return Err(format!(
                                "direction: it moves from {} to {} on its axes, a range that \
                                 holds (0, 0, 0), where a light has no direction; keep one axis \
                                 away from 0 (a sun that circles: `Orbit(centre: (0, -1, 0), \
                                 radius: 1, speed: 0.2)`)",
                                vector(lo, 3),
                                vector(hi, 3)
                            ));
                        }
                    }
                }
            }
            light_colour("a light", color, *intensity)
        }
    }
}
