//! A scene written back with what was tuned (the viewer's save key): the
//! file's own text, each top-level setting whose value changed written anew
//! in the format's words, and everything else (the tree, the definitions,
//! the comments, the settings left alone) exactly as it was.

use std::ops::Range;
use std::path::Path;

use serde::Serialize;

use super::error::SceneError;
use super::parse::parse;
use super::types::SceneFile;

/// The settings a tuned scene may change, in the order a new one is
/// written (before `root`, where the file lacks it).
const SETTINGS: [&str; 7] = [
    "camera",
    "lights",
    "materials",
    "effects",
    "lighting",
    "march",
    "background",
];

/// `original` (the text of the file read from `path`) with the settings of
/// `tuned` that differ from the file's written in their place. The result
/// is read back and must give `tuned`'s settings and the file's tree: an
/// error says where it does not (which would be marcher's bug).
pub fn tuned_source(original: &str, path: &Path, tuned: &SceneFile) -> Result<String, SceneError> {
    let before = parse(original, path)?;
    // A `Color` node's material is made at load: it is written only where
    // it was tuned (and then, being named, it overrides the colour's).
    let mut lowered = before.clone();
    super::lower::expand_refs(&mut lowered, original, path)?;
    let mut tuned = tuned.clone();
    tuned.materials.retain(|name, m| {
        before.materials.contains_key(name) || lowered.materials.get(name) != Some(m)
    });
    let tuned = &tuned;
    let fields = top_fields(original).ok_or_else(|| SceneError {
        file: path.to_path_buf(),
        line: 1,
        col: 1,
        message: "the scene's settings could not be found in its text to write them back".into(),
    })?;
    // Written as the file reads: with its extensions, its line endings.
    let ext = fields.extensions;
    let crlf = original.contains("\r\n");
    let setting = |file: &SceneFile, name: &str| {
        let text = setting(file, name, ext);
        if crlf {
            text.replace('\n', "\r\n")
        } else {
            text
        }
    };
    let newline = if crlf { "\r\n" } else { "\n" };
    // (where, what): replacements of a value's text, or insertions.
    let mut edits: Vec<(Range<usize>, String)> = Vec::new();
    for name in SETTINGS {
        let (now, was) = (setting(tuned, name), setting(&before, name));
        if now == was {
            continue;
        }
        match fields.iter().find(|f| f.name == name) {
            Some(f) => edits.push((f.value.clone(), now)),
            None => {
                // Before `root` (or the closing parenthesis): on a line
                // of its own where `root` starts one, else beside it.
                let at = fields
                    .iter()
                    .find(|f| f.name == "root")
                    .map_or(fields.close, |f| f.name_at);
                let line = line_start(original, at);
                if original[line..at].trim().is_empty() {
                    edits.push((line..line, format!("    {name}: {now},{newline}")));
                } else {
                    edits.push((at..at, format!("{name}: {now}, ")));
                }
            }
        }
    }
    // From the end, so that offsets hold; of insertions at one place the
    // last first, so that they come out in SETTINGS' order.
    let mut edits: Vec<(usize, (Range<usize>, String))> = edits.into_iter().enumerate().collect();
    edits.sort_by_key(|(k, (r, _))| std::cmp::Reverse((r.start, *k)));
    let mut out = original.to_string();
    for (_, (range, text)) in edits {
        out.replace_range(range, &text);
    }
    let after = parse(&out, path)?;
    let wrong = SETTINGS
        .iter()
        .find(|n| setting(&after, n) != setting(tuned, n))
        .map(|n| n.to_string())
        .or_else(|| {
            (after.root != before.root || after.defs != before.defs).then(|| "root".into())
        });
    if let Some(name) = wrong {
        return Err(SceneError {
            file: path.to_path_buf(),
            line: 1,
            col: 1,
            message: format!("written back, the scene's `{name}` read differently (marcher's bug)"),
        });
    }
    Ok(out)
}

/// A setting of `file` as the format writes it, indented for a field of
/// the top-level `Scene(...)`.
fn setting(file: &SceneFile, name: &str, ext: ron::extensions::Extensions) -> String {
    match name {
        "camera" => ron_text(&file.camera, ext),
        "lights" => ron_text(&file.lights, ext),
        "materials" => ron_text(&file.materials, ext),
        "effects" => ron_text(&file.effects, ext),
        "lighting" => ron_text(&file.lighting, ext),
        "march" => ron_text(&file.march, ext),
        "background" => ron_text(&file.background, ext),
        _ => unreachable!("one of SETTINGS"),
    }
}

/// RON as a person writes it: optional values plainly, vectors on one
/// line, nesting past two levels on one line, four spaces an indent, and
/// whole numbers without a point.
fn ron_text<T: Serialize>(value: &T, extensions: ron::extensions::Extensions) -> String {
    let config = ron::ser::PrettyConfig::new()
        .depth_limit(3)
        .indentor("    ")
        .new_line("\n")
        .separate_tuple_members(false)
        .compact_arrays(false)
        .extensions(extensions | ron::extensions::Extensions::IMPLICIT_SOME);
    let text = ron::ser::to_string_pretty(value, config).expect("settings always serialize");
    // The file's own header says which extensions it reads with: none here.
    let mut text = text.as_str();
    while let Some(rest) = text.strip_prefix("#![enable(") {
        text = rest.split_once(')').map_or("", |(_, r)| r);
        text = text.strip_prefix(']').unwrap_or(text).trim_start();
    }
    let text = text.to_string();
    let text = whole_numbers(&text);
    // Inside `Scene(`: every line after the first one level deeper.
    text.replace('\n', "\n    ")
}

/// `1.0` as `1` (as the scene files are written), outside strings; not
/// `-0.0`, which as `-0` would read back as an integer's zero, unsigned.
fn whole_numbers(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    // Copied in slices between the points dropped (whole characters).
    let mut from = 0;
    let mut in_string = false;
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if in_string {
            if c == b'\\' {
                i += 2;
                continue;
            }
            in_string = c != b'"';
        } else if c == b'"' {
            in_string = true;
        } else if c == b'.'
            && b.get(i + 1) == Some(&b'0')
            && !b
                .get(i + 2)
                .is_some_and(|d| d.is_ascii_alphanumeric() || *d == b'.')
            && i > 0
            && b[i - 1].is_ascii_digit()
            && !in_identifier(b, i)
            && !negative_zero(b, i)
        {
            out.push_str(&text[from..i]);
            from = i + 2;
            i += 2;
            continue;
        }
        i += 1;
    }
    out.push_str(&text[from.min(text.len())..]);
    out
}

/// Whether the digits before `point` end a name (`x0.0`), not a number.
fn in_identifier(b: &[u8], point: usize) -> bool {
    let start = b[..point]
        .iter()
        .rposition(|d| !d.is_ascii_digit())
        .map_or(0, |k| k + 1);
    start > 0 && (b[start - 1].is_ascii_alphabetic() || b[start - 1] == b'_')
}

/// Whether the number whose point is at `point` is `-0.0`.
fn negative_zero(b: &[u8], point: usize) -> bool {
    point >= 2
        && b[point - 1] == b'0'
        && b[point - 2] == b'-'
        && !(point >= 3 && b[point - 3].is_ascii_alphanumeric())
}

/// A field of the top-level `Scene(...)`: its name's offset and its
/// value's text.
struct Field {
    name: String,
    name_at: usize,
    value: Range<usize>,
}

struct Fields {
    list: Vec<Field>,
    /// The offset of the closing parenthesis.
    close: usize,
    /// The extensions the file's `#![enable(...)]` header names.
    extensions: ron::extensions::Extensions,
}

impl std::ops::Deref for Fields {
    type Target = [Field];
    fn deref(&self) -> &[Field] {
        &self.list
    }
}

/// The line's start at or before `at`.
fn line_start(text: &str, at: usize) -> usize {
    text[..at].rfind('\n').map_or(0, |i| i + 1)
}

/// The top-level fields of a RON scene (one that parses): a scan over its
/// tokens that skips comments and strings and counts brackets.
fn top_fields(text: &str) -> Option<Fields> {
    let b = text.as_bytes();
    let mut i = 0;
    let mut depth = 0usize;
    let mut list: Vec<Field> = Vec::new();
    // In a value at depth 1: where it started and where its last token ended.
    let mut value: Option<(usize, usize)> = None;
    let mut name: Option<(String, usize)> = None;
    let mut extensions = ron::extensions::Extensions::empty();
    while i < b.len() {
        let c = b[i];
        // Trivia: whitespace (RON's: Unicode's pattern whitespace), comments
        // and the extension attributes.
        let ch = text[i..].chars().next()?;
        if ch.is_whitespace() || matches!(ch, '\u{200E}' | '\u{200F}') {
            i += ch.len_utf8();
            continue;
        }
        if text[i..].starts_with("//") {
            i = text[i..].find('\n').map_or(b.len(), |n| i + n);
            continue;
        }
        if text[i..].starts_with("/*") {
            // RON's block comments nest.
            let mut nest = 0usize;
            while i < b.len() {
                if text[i..].starts_with("/*") {
                    nest += 1;
                    i += 2;
                } else if text[i..].starts_with("*/") {
                    nest -= 1;
                    i += 2;
                    if nest == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            continue;
        }
        if depth == 0 && text[i..].starts_with("#!") {
            let end = i + text[i..].find(']')? + 1;
            let inside = text[i..end].split_once('(').map_or("", |(_, r)| r);
            for ident in inside.trim_end_matches([')', ']']).split(',') {
                if let Some(e) = ron::extensions::Extensions::from_ident(ident.trim()) {
                    extensions |= e;
                }
            }
            i = end;
            continue;
        }
        let start = i;
        // One token.
        match c {
            b'"' => i = string_end(b, i + 1)?,
            // A raw identifier (`r#camera`): the name without its `r#`.
            b'r' if b.get(i + 1) == Some(&b'#')
                && b.get(i + 2)
                    .is_some_and(|&n| n.is_ascii_alphanumeric() || n == b'_') =>
            {
                i += 2;
                let from = i;
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
                if depth == 1 && name.is_none() {
                    name = Some((text[from..i].to_string(), start));
                    continue;
                }
            }
            b'r' if b.get(i + 1).is_some_and(|&n| n == b'"' || n == b'#') => {
                let hashes = b[i + 1..].iter().take_while(|&&h| h == b'#').count();
                let close = format!("\"{}", "#".repeat(hashes));
                let body = i + 2 + hashes;
                i = body + text.get(body..)?.find(&close)? + close.len();
            }
            b'\'' => {
                i += 1;
                if b.get(i) == Some(&b'\\') {
                    i += 1;
                }
                i += text.get(i..)?.chars().next()?.len_utf8();
                if b.get(i) != Some(&b'\'') {
                    return None;
                }
                i += 1;
            }
            b'(' | b'[' | b'{' => {
                depth += 1;
                i += 1;
            }
            b')' | b']' | b'}' => {
                if depth == 1 {
                    if let (Some((n, at)), Some((v0, v1))) = (name.take(), value.take()) {
                        list.push(Field {
                            name: n,
                            name_at: at,
                            value: v0..v1,
                        });
                    }
                    return Some(Fields {
                        list,
                        close: i,
                        extensions,
                    });
                }
                depth = depth.checked_sub(1)?;
                i += 1;
            }
            b',' if depth == 1 => {
                if let (Some((n, at)), Some((v0, v1))) = (name.take(), value.take()) {
                    list.push(Field {
                        name: n,
                        name_at: at,
                        value: v0..v1,
                    });
                }
                i += 1;
                continue;
            }
            c if c.is_ascii_alphanumeric() || c == b'_' => {
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
                if depth == 1 && name.is_none() {
                    // A field's name, then its colon.
                    name = Some((text[start..i].to_string(), start));
                    continue;
                }
            }
            b':' if depth == 1 && value.is_none() => {
                i += 1;
                continue;
            }
            _ => i += text[i..].chars().next()?.len_utf8(),
        }
        if depth >= 1 && name.is_some() {
            let v0 = value.map_or(start, |(v0, _)| v0);
            value = Some((v0, i));
        }
    }
    None
}

/// The offset after the closing quote of a string whose body starts at `i`.
fn string_end(b: &[u8], mut i: usize) -> Option<usize> {
    while i < b.len() {
        match b[i] {
            b'\\' => i += 2,
            b'"' => return Some(i + 1),
            _ => i += 1,
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::types::{Anim, Camera, Effect, Light};

    const SEED: &str = include_str!("../../../scenes/seed.ron");

    fn seed() -> SceneFile {
        parse(SEED, Path::new("seed.ron")).unwrap()
    }

    #[test]
    fn nothing_tuned_is_the_file_byte_for_byte() {
        assert_eq!(
            tuned_source(SEED, Path::new("seed.ron"), &seed()).unwrap(),
            SEED
        );
    }

    #[test]
    fn tuned_settings_are_written_and_the_rest_kept() {
        let mut f = seed();
        let Light::Point {
            color, intensity, ..
        } = &mut f.lights[0]
        else {
            panic!("the seed's light is a point")
        };
        *color = [1.0, 0.5, 0.25];
        *intensity = 2.5;
        let m = f.materials.get_mut("ground").unwrap();
        m.color = Anim::Fixed([0.2, 0.4, 0.6]);
        m.reflectivity = 0.75;
        f.lighting.ambient = 0.35;
        f.effects.push(Effect::Fog {
            color: None,
            density: 0.1,
        });
        f.camera = Camera::LookAt {
            eye: [1.5, 2.0, -3.0],
            target: [0.0, 0.0, 0.0],
            fov: 60.0,
        };
        f.background = [0.1, 0.2, 0.3];
        let out = tuned_source(SEED, Path::new("seed.ron"), &f).unwrap();
        let back = parse(&out, Path::new("seed.ron")).unwrap();
        assert_eq!(back, f, "{out}");
        // What was not tuned, and the comments in it, as it was.
        assert!(out.contains(
            "    root: Union([\n        Material(name: \"ground\", of: Plane(normal: (0, 1, 0), offset: -3)),"
        ));
        assert!(out.starts_with("// The seed scene"));
        assert!(out.contains(
            "    march: (max_steps: 100, max_distance: 40, hit_epsilon: 0.001, shadow_steps: 64),"
        ));
        // Readable: a plain camera, whole numbers without a point, a
        // colour that is not `Some`, the background before `root`.
        assert!(out.contains("LookAt(\n"), "{out}");
        assert!(out.contains("eye: (1.5, 2, -3)"), "{out}");
        assert!(out.contains("Fog(\n"), "{out}");
        assert!(!out.contains("Some"), "{out}");
        let bg = out.find("background: (0.1, 0.2, 0.3),").expect(&out);
        assert!(bg < out.find("root:").unwrap());
    }

    #[test]
    fn fields_are_found_past_comments_strings_and_brackets() {
        let text = "#![enable(implicit_some)]\n/* a ( comment /* nested ) */ */\nScene(\n  \
                    camera: LookAt(eye: (0, 0, 5), target: (0, 0, 0)), // ) ,\n  \
                    materials: {\"a,)\": (color: (1, 1, 1))},\n  root: Sphere(radius: 1)\n)\n";
        let f = top_fields(text).unwrap();
        let names: Vec<&str> = f.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["camera", "materials", "root"]);
        assert_eq!(
            &text[f[0].value.clone()],
            "LookAt(eye: (0, 0, 5), target: (0, 0, 0))"
        );
        assert_eq!(&text[f[1].value.clone()], "{\"a,)\": (color: (1, 1, 1))}");
        assert_eq!(&text[f[2].value.clone()], "Sphere(radius: 1)");
        assert_eq!(&text[f.close..], ")\n");
    }

    #[test]
    fn settings_go_in_on_one_line_too() {
        let path = Path::new("one.ron");
        for text in [
            "Scene(root: Sphere(radius: 1))",
            "Scene(root: Sphere(radius: 1), lighting: (ambient: 0.1))",
            "Scene(\n    root: Sphere(radius: 1)\n)",
        ] {
            let mut f = parse(text, path).unwrap();
            f.background = [0.5, 0.5, 0.5];
            f.lighting.diffuse = 0.25;
            let out = tuned_source(text, path, &f).unwrap();
            assert_eq!(parse(&out, path).unwrap(), f, "{out}");
        }
    }

    /// Every variant a setting can hold, from the format's examples, written
    /// into a scene that lacked it and read back the same.
    #[test]
    fn every_variant_of_every_setting_is_written_as_it_reads() {
        let path = Path::new("v.ron");
        let base = "Scene(\n    root: Sphere(radius: 1),\n)\n";
        let mut seen = 0;
        for (name, e) in crate::examples::EXAMPLES {
            let setting = match *name {
                "Shadows" | "Hard" | "Reflections" | "Glow" | "Attenuation" | "Fog"
                | "AmbientOcclusion" | "AntiAliasing" | "MotionBlur" | "Sky" | "DepthOfField" => {
                    format!("effects: [{e}]")
                }
                "Soft" | "Improved" => format!("effects: [Shadows({e})]"),
                "Orbit" | "LookAt" | "Path" => format!("camera: {e}"),
                "Point" | "Directional" => format!("lights: [{e}]"),
                "Static" | "Swing" | "Keyframes" | "Drift" => format!(
                    "lights: [Point(position: {e})], materials: {{\"m\": (color: {e}, \
                     emission: Swing(centre: 1, amplitude: 0.5, rate: 2, phase: 1))}}"
                ),
                "Checker" | "Stripes" | "FractalLevel" | "PerCell" => {
                    format!("materials: {{\"t\": (shininess: 4, texture: {e})}}")
                }
                _ => continue,
            };
            seen += 1;
            let want = parse(&format!("Scene({setting}, root: Sphere(radius: 1))"), path)
                .unwrap_or_else(|err| panic!("{name}: {err}"));
            let out = tuned_source(base, path, &want).unwrap_or_else(|err| panic!("{name}: {err}"));
            assert_eq!(parse(&out, path).unwrap(), want, "{name}: {out}");
        }
        assert!(seen >= 25, "{seen}");
    }

    /// Each gallery scene written back untouched is itself, byte for byte;
    /// with every setting changed it reads back as changed, its tree (Refs,
    /// Glsl files, colours on shapes) the same.
    #[test]
    fn every_gallery_scene_is_written_back_as_tuned() {
        let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes"));
        let mut n = 0;
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_none_or(|e| e != "ron") {
                continue;
            }
            n += 1;
            let scene = crate::Scene::load(&path).unwrap();
            let same = tuned_source(&scene.source, &path, &scene.file).unwrap();
            assert_eq!(same, scene.source, "{}", path.display());
            let mut f = scene.file.clone();
            f.camera = Camera::LookAt {
                eye: [1.25, 2.5, 7.0],
                target: [0.0, 0.5, 0.0],
                fov: 55.0,
            };
            for l in &mut f.lights {
                let (Light::Point {
                    intensity, color, ..
                }
                | Light::Directional {
                    intensity, color, ..
                }) = l;
                *intensity *= 1.5;
                *color = [0.9, 0.8, 0.7];
            }
            for m in f.materials.values_mut() {
                m.reflectivity = 0.4;
                if let Anim::Fixed(c) = &mut m.color {
                    c[0] *= 0.5;
                }
            }
            f.lighting.specular = 0.33;
            f.march.max_steps += 7;
            f.background = [0.05, 0.1, 0.2];
            f.effects
                .retain(|e| !matches!(e, Effect::Attenuation { .. }));
            f.effects.push(Effect::Attenuation { coefficient: 0.02 });
            let out = tuned_source(&scene.source, &path, &f).unwrap();
            let back = crate::Scene::from_source(&out, &path)
                .unwrap_or_else(|e| panic!("{}: {e}\n{out}", path.display()));
            assert_eq!(back.file, f, "{}: {out}", path.display());
        }
        assert!(n >= 10, "{n} scenes");
    }

    /// Files an adversarial pass wrote (each changed, written back and read
    /// again as changed): non-ASCII names, a negative zero in a moving
    /// value's place, raw identifiers, RON's Unicode whitespace, the
    /// explicit-struct-names extension, CRLF line endings, and numbers at
    /// float32's ends.
    #[test]
    fn hostile_files_are_written_back_as_they_read() {
        let path = Path::new("h.ron");
        let cases = [
            "Scene(materials: {\"\u{e9}mail\u{1F600}\": (emission: 6)}, root: Sphere(radius: 1))",
            "Scene(lights: [Point(position: (-0.0, 5, 3), intensity: 20)], root: Sphere(radius: 1))",
            "Scene(r#camera: LookAt(eye: (0, 0, 5), target: (0, 0, 0)), r#root: Sphere(radius: 1))",
            "Scene(camera\u{2028}: LookAt(eye: (0, 0, 5), target: (0, 0, 0)),\u{85}root\u{200E}: Sphere(radius: 1))",
            "#![enable(explicit_struct_names)]\nScene(lighting: Lighting(shininess: 500), root: Sphere(radius: 1))",
            "Scene(\r\n    lighting: (ambient: 0.1),\r\n    root: Sphere(radius: 1),\r\n)\r\n",
            "Scene(lights: [Point(position: (1e30, -1e-30, 3.4028235e38))], root: Sphere(radius: 1))",
        ];
        for text in cases {
            let mut f = parse(text, path).unwrap_or_else(|e| panic!("{text:?}: {e}"));
            f.lighting.diffuse = 0.3;
            for m in f.materials.values_mut() {
                m.reflectivity = 0.5;
            }
            for l in &mut f.lights {
                let (Light::Point { intensity, .. } | Light::Directional { intensity, .. }) = l;
                *intensity = 7.0;
            }
            f.camera = Camera::LookAt {
                eye: [0.0, -0.0, 4.0],
                target: [0.0, 0.0, 0.0],
                fov: 45.0,
            };
            let out = tuned_source(text, path, &f).unwrap_or_else(|e| panic!("{text:?}: {e}"));
            assert_eq!(parse(&out, path).unwrap(), f, "{text:?} -> {out:?}");
            if text.contains('\r') {
                assert!(!out.replace("\r\n", "").contains('\n'), "{out:?}");
            }
        }
        // Settings a file lacked go in in the format's order.
        let text = "Scene(\n    root: Sphere(radius: 1),\n)\n";
        let mut f = parse(text, path).unwrap();
        f.camera = Camera::LookAt {
            eye: [0.0, 0.0, 4.0],
            target: [0.0, 0.0, 0.0],
            fov: 45.0,
        };
        f.lights[0] = Light::Directional {
            direction: Anim::Fixed([0.0, -1.0, 0.0]),
            color: [1.0; 3],
            intensity: 1.0,
        };
        let out = tuned_source(text, path, &f).unwrap();
        assert!(
            out.find("camera:").unwrap() < out.find("lights:").unwrap(),
            "{out}"
        );
    }

    #[test]
    fn whole_numbers_lose_their_point_and_strings_keep_theirs() {
        assert_eq!(
            whole_numbers("(1.0, -2.0, 0.05, 10.0e3)"),
            "(1, -2, 0.05, 10.0e3)"
        );
        assert_eq!(whole_numbers("\"v1.0\": (x: 3.0)"), "\"v1.0\": (x: 3)");
        assert_eq!(
            whole_numbers("(-0.0, 10.0, x0.0, \"\u{e9}1.0\", 2.0)"),
            "(-0.0, 10, x0.0, \"\u{e9}1.0\", 2)"
        );
    }
}
