//! Lowering a checked scene file into the tree the code generator takes:
//! every `Ref` replaced by a copy of its definition, and every `Color` node
//! made a `Material` node of a material of that colour. Runs after
//! `validate`, so names exist and no definition refers to itself; what the
//! lowering grows past a limit is refused here, at the root.

use std::path::Path;

use super::error::SceneError;
use super::source::shown;
use super::types::*;

use marcher_interface::limits::{MAX_DEPTH, MAX_MATERIALS, MAX_NODES};

/// Replaces every `Ref` in the root with a copy of its definition (and the
/// references in that, in turn); validated first, so every name exists and
/// no definition refers to itself. A tree that grows past the node or depth
/// limit by it is refused, at the root.
pub fn expand_refs(scene: &mut SceneFile, source: &str, file: &Path) -> Result<(), SceneError> {
    fn expand(
        node: &mut Node,
        defs: &std::collections::BTreeMap<String, Node>,
        count: &mut usize,
        depth: usize,
    ) -> Result<(), String> {
        if let Node::Ref(name) = node {
            let mut copy = defs
                .get(name.as_str())
                .cloned()
                .ok_or_else(|| format!("there is no definition `{}`", shown(name)))?;
            expand(&mut copy, defs, count, depth)?;
            *node = copy;
            return Ok(());
        }
        *count += 1;
        if *count > MAX_NODES {
            return Err(format!(
                "with its definitions in place of their references the scene has more than \
                 {MAX_NODES} nodes"
            ));
        }
        if depth > MAX_DEPTH {
            return Err(format!(
                "with its definitions in place of their references the tree is nested deeper \
                 than {MAX_DEPTH} levels"
            ));
        }
        for c in node.children_mut() {
            expand(c, defs, count, depth + 1)?;
        }
        Ok(())
    }
    let at_root = |message: String| {
        let (line, col) = super::parse::find_field(source, "root")
            .map_or((1, 1), |i| super::source::line_col(source.as_bytes(), i));
        SceneError {
            file: file.to_path_buf(),
            line,
            col,
            message,
        }
    };
    if !scene.defs.is_empty() {
        let mut count = 0;
        let mut root = scene.root.clone();
        expand(&mut root, &scene.defs, &mut count, 1).map_err(at_root)?;
        // Scales through definitions multiply as well as written ones.
        fn scales(node: &Node, outer: f64) -> Result<(), String> {
            let inner = super::validate::composed_scale(outer, node)
                .map_err(|e| format!("{} (with its definitions in place): {e}", node.name()))?;
            node.children()
                .into_iter()
                .try_for_each(|c| scales(c, inner))
        }
        scales(&root, 1.0).map_err(at_root)?;
        let mut refused = None;
        root.walk(&mut |n| {
            if refused.is_some() || !matches!(n, Node::Twist { .. } | Node::Bend { .. }) {
                return;
            }
            if let Err(e) = super::validate::turn(n) {
                refused = Some(format!("{} (with its definitions in place): {e}", n.name()));
            }
        });
        if let Some(e) = refused {
            return Err(at_root(e));
        }
        scene.root = root;
    }
    colours_to_materials(scene).map_err(at_root)
}

/// Makes each `Color` node a `Material` node of a material of that colour
/// (one per colour, named for it: `(1, 0.5, 0)`), and refuses a scene whose
/// materials then number more than the limit.
fn colours_to_materials(scene: &mut SceneFile) -> Result<(), String> {
    fn convert(node: &mut Node, made: &mut Vec<(String, V3)>) {
        if let Node::Color { color, of } = node {
            let name = super::validate::vector(*color, 4);
            if !made.iter().any(|(n, _)| *n == name) {
                made.push((name.clone(), *color));
            }
            let of = std::mem::replace(of, Box::new(Node::Union(vec![])));
            *node = Node::Material { name, of };
        }
        for c in node.children_mut() {
            convert(c, made);
        }
    }
    let mut made = Vec::new();
    convert(&mut scene.root, &mut made);
    for (name, color) in made {
        scene
            .materials
            .entry(name)
            .or_insert_with(|| Material::of_color(color));
    }
    if scene.materials.len() > MAX_MATERIALS {
        return Err(format!(
            "{} materials with the colours written on shapes (each colour is one); at most \
             {MAX_MATERIALS} are supported",
            scene.materials.len()
        ));
    }
    Ok(())
}
