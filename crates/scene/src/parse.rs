//! Reading a scene file: RON syntax and type errors come back with the
//! file, line and column, what was expected and the offending text.

use std::path::Path;

use super::error::SceneError;
use super::source::{line_col, LineCursor};

use super::types::SceneFile;

/// How deep RON may nest. A tree level takes two to four RON levels
/// (`Union([...])`, `SmoothUnion(radius: .., of: [...])`), so this leaves
/// room for the deepest tree of every kind of node, and the validator's
/// count of tree levels is the one limit a user meets.
const RON_RECURSION_LIMIT: usize = 6 * marcher_interface::limits::MAX_DEPTH + 16;

/// Parses scene text; `file` names it in errors.
pub fn parse(source: &str, file: &Path) -> Result<SceneFile, SceneError> {
    // Optional fields are written plainly (`shininess: 8`, not `Some(8)`).
    ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        // Room for the deepest tree validation allows (a few levels of
        // RON per node); what is deeper is reported in the same words.
        .with_recursion_limit(RON_RECURSION_LIMIT)
        .from_str::<SceneFile>(source)
        .map_err(|e| {
            if e.code.to_string().contains("untagged enum Anim") {
                if let Some(better) = anim_error(source, file, &e.span.start) {
                    return better;
                }
            }
            let start = e.span.start;
            let found = offending_text(source, &e.span);
            let mut message = match e.code {
                ron::Error::ExceededRecursionLimit => format!(
                    "the scene is nested deeper than {} levels",
                    marcher_interface::limits::MAX_DEPTH
                ),
                // RON's advice to write `r#16` for a number where a
                // field's name goes misleads: say what was there.
                ron::Error::SuggestRawIdentifier(_) => "expected a field's name".to_string(),
                code => quoted_shown(&code.to_string()),
            };
            if !found.is_empty() && !message.contains(&found) {
                message.push_str(&format!(", found `{found}`"));
            }
            let (before, after) = source.split_at(byte_at(source, &start));
            if let Some(hint) = hint(&message, after.trim_start(), before) {
                message.push_str("; ");
                message.push_str(&hint);
            }
            SceneError {
                file: file.to_path_buf(),
                line: start.line,
                col: start.col,
                message,
            }
        })
}

/// The fields that take a vector or a motion of one (the rest of the
/// motion-taking fields take a number).
const VECTOR_FIELDS: &[&str] = &["by", "color", "position", "direction"];

/// A value that is neither a plain value nor a motion (serde reports only
/// that it matched neither, at its end): which field it is, what it takes
/// with an example of each form, and, where it is written as a motion, what
/// is wrong inside it, at its own line and column.
fn anim_error(source: &str, file: &Path, end: &ron::error::Position) -> Option<SceneError> {
    let end = byte_at(source, end);
    let bytes = source.as_bytes();
    // The value's start: back over its brackets to the name before them.
    let start = if matches!(bytes.get(end), Some(b')' | b']')) {
        let mut depth = 0i32;
        let mut i = end as isize;
        while i >= 0 {
            match bytes[i as usize] {
                b')' | b']' => depth += 1,
                b'(' | b'[' => depth -= 1,
                _ => {}
            }
            if depth == 0 {
                break;
            }
            i -= 1;
        }
        let mut s = i.max(0) as usize;
        while s > 0 && (bytes[s - 1].is_ascii_alphanumeric() || bytes[s - 1] == b'_') {
            s -= 1;
        }
        s
    } else {
        // A word or a string: back to the colon before it.
        let colon = source[..end].rfind(':')?;
        let gap = &source[colon + 1..end];
        colon + 1 + (gap.len() - gap.trim_start().len())
    };
    let value = source.get(start..=end.min(source.len().saturating_sub(1)))?;
    let before = source[..start].trim_end().strip_suffix(':')?.trim_end();
    let field = before
        .rsplit(|c: char| !(c.is_alphanumeric() || c == '_'))
        .next()
        .unwrap_or("");
    let vector = VECTOR_FIELDS.contains(&field);
    let forms = if vector {
        "a vector `(x, y, z)` or a motion of one: `Swing(centre: (0, 1, 0), amplitude: (0, 0.5, \
         0), rate: 3)`, `Keyframes(keys: [(0, (0, 0, 0)), (1, (0, 1, 0))], looped: true)`, \
         `Drift(rate: (1, 0, 0))` or, for a point, `Orbit(centre: (0, 1, 0), radius: 2, speed: 1)`"
    } else {
        "a number or a motion of one: `Swing(centre: 0, amplitude: 30, rate: 2)`, \
         `Keyframes(keys: [(0, 0), (1, 90)], looped: true)` or `Drift(rate: 45)`"
    };
    let (line, col) = line_col(bytes, start);
    let options = ron::Options::default()
        .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME)
        .with_recursion_limit(RON_RECURSION_LIMIT);
    let inner = if vector {
        options
            .from_str::<super::types::Motion<super::types::V3>>(value)
            .err()
    } else {
        options.from_str::<super::types::Motion<f32>>(value).err()
    };
    let written_as_motion = value.starts_with(|c: char| c.is_ascii_uppercase());
    let (line, col, detail) = match inner {
        Some(e) if written_as_motion => {
            let at = e.span.start;
            let (l, c) = if at.line <= 1 {
                (line, col + at.col.saturating_sub(1))
            } else {
                (line + at.line - 1, at.col)
            };
            (l, c, format!(": {}", quoted_shown(&e.code.to_string())))
        }
        _ => (line, col, String::new()),
    };
    // A vector where one number goes.
    let hint = match (vector, value.starts_with('(')) {
        (false, true) if field == "factor" => {
            "; `Scale` takes one number (a uniform scale, whose distance is exact); for a factor \
             on each axis use `Stretch(by: (x, y, z), of: ...)`"
        }
        (false, true) => "; this is one number, not a vector",
        _ => "",
    };
    Some(SceneError {
        file: file.to_path_buf(),
        line,
        col,
        message: format!("`{field}` takes {forms}{detail}{hint}"),
    })
}

/// What a newcomer most likely meant, for the RON errors a scene written
/// from other tools' habits runs into; `before` is the text before the
/// error, `next` the first character from it on.
fn hint(message: &str, after: &str, before: &str) -> Option<String> {
    let next = after.chars().next();
    let field = before
        .trim_end()
        .strip_suffix(':')
        .map(|b| b.trim_end())
        .and_then(|b| {
            b.rsplit(|c: char| !(c.is_alphanumeric() || c == '_'))
                .next()
        });
    if next == Some('[') && message.contains("Expected opening `(`") {
        return Some("vectors and colours are written in parentheses: (x, y, z)".into());
    }
    if next == Some('(') && message.contains("Expected float") {
        return Some(
            match field {
                Some("factor") => {
                    "`Scale` takes one number (a uniform scale, whose distance is exact); for a \
                     factor on each axis use `Stretch(by: (x, y, z), of: ...)`"
                }
                _ => "this is one number, not a vector",
            }
            .into(),
        );
    }
    // The variant whose parentheses the mistake is in (`Soft(` of
    // `Shadows(Soft(16))`), or the one written just before it (`Shadows]`).
    let open = before.trim_end().strip_suffix('(').map(|b| {
        b.rsplit(|c: char| !(c.is_alphanumeric() || c == '_'))
            .next()
            .unwrap_or("")
    });
    let bare = before
        .trim_end()
        .rsplit(|c: char| !(c.is_alphanumeric() || c == '_'))
        .next()
        .filter(|w| w.starts_with(|c: char| c.is_ascii_uppercase()));
    let word: String = after
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect();
    // A number or a bare name where named fields go.
    if message.contains("expected a field's name") || message.contains("Expected identifier") {
        if let Some(e) = open.and_then(super::examples::example) {
            return Some(format!(
                "`{}` takes named fields, as in `{e}`",
                open.unwrap_or_default()
            ));
        }
    }
    if message.contains("Expected opening `(`") {
        // A name where a vector goes: `axis: Y`.
        if word.starts_with(|c: char| c.is_ascii_uppercase()) && field.is_some() {
            let f = field.unwrap_or_default();
            let axis = match word.as_str() {
                "X" => Some("(1, 0, 0)"),
                "Y" => Some("(0, 1, 0)"),
                "Z" => Some("(0, 0, 1)"),
                _ => None,
            };
            return Some(match axis {
                Some(v) => format!("`{f}` is a vector here: for the {word} axis write `{v}`"),
                None => format!("`{f}` is a vector, written `(x, y, z)`"),
            });
        }
        // A variant with its parentheses left out: `Shadows` alone.
        if let Some(e) = bare.and_then(super::examples::example) {
            return Some(format!(
                "`{}` takes its settings in parentheses, as in `{e}`",
                bare.unwrap_or_default()
            ));
        }
        // A number or name where a vector goes.
        if let Some(f) = field {
            if next.is_some_and(|c| c.is_ascii_digit() || c == '-' || c == '.') {
                return Some(format!("`{f}` is a vector, written `(x, y, z)`"));
            }
        }
    }
    if message.contains("Expected opening `[`") {
        if let Some(f) = field {
            return Some(match f {
                "axes" => "`axes` is a list in brackets, as in `[X]` or `[X, Z]`".into(),
                _ => format!("`{f}` is a list in brackets: `[...]`"),
            });
        }
    }
    // A misnamed variant: the one meant, where one is close, with its form.
    if let Some(rest) = message.split("Unexpected variant named `").nth(1) {
        let wrong = rest.split('`').next().unwrap_or("");
        let listed = rest.split("expected one of").nth(1).unwrap_or("");
        let names: Vec<&str> = listed.split('`').skip(1).step_by(2).collect();
        let (w, lower) = (wrong.to_lowercase(), |n: &str| n.to_lowercase());
        // Two edits away, or the same first four letters.
        let close = |n: &str| {
            let d = distance(&w, &lower(n));
            let head: String = w.chars().take(4).collect();
            let prefix = head.chars().count() >= 4 && lower(n).starts_with(&head);
            (d <= 2 && d < w.len()) || prefix
        };
        let best = names
            .iter()
            .filter(|n| close(n))
            .map(|n| (distance(&w, &lower(n)), *n))
            .min();
        if let Some((_, name)) = best {
            {
                return Some(match super::examples::example(name) {
                    Some(e) => format!("did you mean `{name}`? as in `{e}`"),
                    None => format!("did you mean `{name}`?"),
                });
            }
        }
    }
    None
}

/// The edit distance between two words (Levenshtein), for a misspelt name.
fn distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut prev = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let here = row[j + 1];
            row[j + 1] = (row[j + 1] + 1)
                .min(row[j] + 1)
                .min(prev + usize::from(ca != *cb));
            prev = here;
        }
    }
    row[b.len()]
}

/// The byte offset of a RON position (1-based line, column in characters).
fn byte_at(source: &str, at: &ron::error::Position) -> usize {
    let mut offset = 0;
    for (i, line) in source.split_inclusive('\n').enumerate() {
        if i + 1 == at.line {
            return offset + char_to_byte(line, at.col.saturating_sub(1));
        }
        offset += line.len();
    }
    source.len()
}

/// A RON message with the names it quotes (`...`) escaped and shortened,
/// so a 100 kB field name does not make a 100 kB error.
fn quoted_shown(message: &str) -> String {
    message
        .split('`')
        .enumerate()
        .map(|(i, part)| {
            if i % 2 == 1 {
                super::source::shown(part)
            } else {
                part.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("`")
}

/// The source between a span's ends (at most one line of it), or the word
/// at its start.
fn offending_text(source: &str, span: &ron::error::Span) -> String {
    let Some(line) = source.lines().nth(span.start.line.saturating_sub(1)) else {
        return String::new();
    };
    let start = char_to_byte(line, span.start.col.saturating_sub(1));
    let text = if span.end.line == span.start.line && span.end.col > span.start.col {
        let end = char_to_byte(line, span.end.col.saturating_sub(1));
        &line[start..end.max(start)]
    } else {
        let rest = &line[start..];
        let end = rest
            .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == '.' || c == '-'))
            .unwrap_or(rest.len());
        &rest[..end]
    };
    // A string's span may start inside its quotes and end past them: the
    // text is shown between backticks without either.
    super::source::shown(text.trim().trim_matches('"'))
}

fn char_to_byte(line: &str, chars: usize) -> usize {
    line.char_indices()
        .nth(chars)
        .map(|(i, _)| i)
        .unwrap_or(line.len())
}

/// Where each node of the tree under `root:` starts, in the order the file
/// writes them: (variant name, line, column). RON writes a tree in pre-order,
/// so this lines up with a pre-order walk of the parsed nodes, which lets
/// checks made after parsing point at the node they are about.
pub fn node_positions(source: &str) -> Vec<(String, usize, usize)> {
    field_node_positions(source, "root")
}

/// As `node_positions`, for the trees under another field (`defs:`).
pub fn field_node_positions(source: &str, field: &str) -> Vec<(String, usize, usize)> {
    let mut out = Vec::new();
    let Some(root) = find_field(source, field) else {
        return out;
    };
    let bytes = source.as_bytes();
    let mut lines = LineCursor::new(bytes);
    let mut i = root;
    let mut depth = 0i32;
    let mut started = false;
    while i < bytes.len() {
        let c = bytes[i];
        match c {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => {
                i += 2;
                while i + 1 < bytes.len() && !(bytes[i] == b'*' && bytes[i + 1] == b'/') {
                    i += 1;
                }
                i += 2;
                continue;
            }
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    if bytes[i] == b'\\' {
                        i += 1;
                    }
                    i += 1;
                }
            }
            b'(' | b'[' | b'{' => {
                depth += 1;
                started = true;
            }
            b')' | b']' | b'}' => {
                depth -= 1;
                if started && depth <= 0 {
                    break;
                }
            }
            c if c.is_ascii_uppercase() => {
                let start = i;
                while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                    i += 1;
                }
                let name = &source[start..i];
                let mut j = i;
                while j < bytes.len() && bytes[j].is_ascii_whitespace() {
                    j += 1;
                }
                if bytes.get(j) == Some(&b'(') {
                    let (line, col) = lines.line_col(start);
                    out.push((name.to_string(), line, col));
                }
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    out
}

/// Byte offset just after `name:` at the top level of the scene struct.
pub fn find_field(source: &str, name: &str) -> Option<usize> {
    let mut from = 0;
    while let Some(i) = source[from..].find(name) {
        let at = from + i;
        let before = source[..at].chars().next_back();
        let after = source[at + name.len()..].trim_start();
        if !before.is_some_and(|c| c.is_alphanumeric() || c == '_') && after.starts_with(':') {
            return Some(at + name.len());
        }
        from = at + name.len();
    }
    None
}

/// Line and column of the first `"text"` string literal after `after`
/// (a byte offset), for errors about a name the file refers to.
pub fn string_position(source: &str, text: &str, after: usize) -> Option<(usize, usize)> {
    let quoted = format!("{text:?}");
    let i = source.get(after..)?.find(&quoted)? + after;
    Some(line_col(source.as_bytes(), i))
}
