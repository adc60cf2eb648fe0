//! Confining a `Glsl` node's file to a distance function. The file may
//! hold functions and `const` values and nothing else: no preprocessor
//! directive, no declaration with a layout, storage or interface qualifier,
//! no variable outside a function, no `struct`, no `main`. It may call GLSL's
//! built-in functions and marcher's distance library (`shaders/inc/sdf.glsl`,
//! the prelude); every other name in it is made private to it by renaming
//! (`helper` in the file `user/2.glsl` becomes `marcher_u2_helper`), so that
//! no macro or function of marcher's can change its meaning and two files,
//! or one file used by two nodes, cannot collide.
//!
//! The confined text is then compiled on its own against the prelude, so
//! that every mistake in it is reported at its file, line and column before
//! it joins the scene's shaders.

use std::collections::HashSet;
use std::sync::OnceLock;

use super::source::{shown, SourceError};
use marcher_interface::shader_compile::{compile_compute, CompileRequest};

/// The prefix of marcher's names for the user's: reserved in user files.
pub const PREFIX: &str = "marcher_";

/// The name a user file's identifier gets in marcher's code.
pub fn private_name(file: usize, name: &str) -> String {
    format!("{PREFIX}u{file}_{name}")
}

/// The name of file `file`'s distance function in marcher's code.
pub fn sdf_name(file: usize) -> String {
    private_name(file, "sdf")
}

/// The include name of a confined file.
pub fn include_name(file: usize) -> String {
    format!("user/{file}.glsl")
}

/// The scene's time in seconds, as a user file reads it (Shadertoy's
/// name), and what it becomes in marcher's code: a function of the
/// uniform block's time, which a file can read and not write.
pub const TIME: &str = "iTime";
const TIME_CALL: &str = "marcher_time()";

/// Whether a confined file reads the time.
pub fn reads_time(confined: &str) -> bool {
    confined.contains(TIME_CALL)
}

/// The definition of `TIME_CALL` in the scene's shaders.
pub const TIME_FN: &str = "float marcher_time() {\n    return P.time;\n}\n";

/// Types, statements and qualifiers a function body may use.
const KEYWORDS: &[&str] = &[
    "const", "bool", "int", "uint", "float", "double", "void", "vec2", "vec3", "vec4", "bvec2",
    "bvec3", "bvec4", "ivec2", "ivec3", "ivec4", "uvec2", "uvec3", "uvec4", "dvec2", "dvec3",
    "dvec4", "mat2", "mat3", "mat4", "mat2x2", "mat2x3", "mat2x4", "mat3x2", "mat3x3", "mat3x4",
    "mat4x2", "mat4x3", "mat4x4", "dmat2", "dmat3", "dmat4", "if", "else", "for", "while", "do",
    "break", "continue", "return", "switch", "case", "default", "true", "false", "in", "out",
    "inout", "highp", "mediump", "lowp", "precise",
];

/// GLSL's built-in functions that make sense in a distance function.
const BUILTINS: &[&str] = &[
    "radians",
    "degrees",
    "sin",
    "cos",
    "tan",
    "asin",
    "acos",
    "atan",
    "sinh",
    "cosh",
    "tanh",
    "asinh",
    "acosh",
    "atanh",
    "pow",
    "exp",
    "log",
    "exp2",
    "log2",
    "sqrt",
    "inversesqrt",
    "abs",
    "sign",
    "floor",
    "trunc",
    "round",
    "roundEven",
    "ceil",
    "fract",
    "mod",
    "modf",
    "min",
    "max",
    "clamp",
    "mix",
    "step",
    "smoothstep",
    "isnan",
    "isinf",
    "floatBitsToInt",
    "floatBitsToUint",
    "intBitsToFloat",
    "uintBitsToFloat",
    "fma",
    "frexp",
    "ldexp",
    "packUnorm2x16",
    "packSnorm2x16",
    "packUnorm4x8",
    "packSnorm4x8",
    "unpackUnorm2x16",
    "unpackSnorm2x16",
    "unpackUnorm4x8",
    "unpackSnorm4x8",
    "packHalf2x16",
    "unpackHalf2x16",
    "packDouble2x32",
    "unpackDouble2x32",
    "length",
    "distance",
    "dot",
    "cross",
    "normalize",
    "faceforward",
    "reflect",
    "refract",
    "matrixCompMult",
    "outerProduct",
    "transpose",
    "determinant",
    "inverse",
    "lessThan",
    "lessThanEqual",
    "greaterThan",
    "greaterThanEqual",
    "equal",
    "notEqual",
    "any",
    "all",
    "not",
    "uaddCarry",
    "usubBorrow",
    "umulExtended",
    "imulExtended",
    "bitfieldExtract",
    "bitfieldInsert",
    "bitfieldReverse",
    "bitCount",
    "findLSB",
    "findMSB",
];

/// Words that declare what a distance function has no business with:
/// interfaces, storage, shader stages' qualifiers.
const FORBIDDEN: &[(&str, &str)] = &[
    ("layout", "a layout qualifier"),
    ("uniform", "a uniform declaration"),
    ("buffer", "a buffer declaration"),
    ("shared", "a shared variable"),
    ("attribute", "an attribute"),
    ("varying", "a varying"),
    ("struct", "a struct"),
    ("precision", "a precision statement"),
    ("invariant", "an invariant qualifier"),
    ("subroutine", "a subroutine"),
    ("coherent", "a memory qualifier"),
    ("volatile", "a memory qualifier"),
    ("restrict", "a memory qualifier"),
    ("readonly", "a memory qualifier"),
    ("writeonly", "a memory qualifier"),
    ("centroid", "an interpolation qualifier"),
    ("flat", "an interpolation qualifier"),
    ("smooth", "an interpolation qualifier"),
    ("noperspective", "an interpolation qualifier"),
    ("patch", "a tessellation qualifier"),
    ("sample", "an interpolation qualifier"),
    ("discard", "`discard`"),
];

/// The prelude a user file is compiled against, and its function names.
fn prelude_names() -> &'static HashSet<String> {
    static NAMES: OnceLock<HashSet<String>> = OnceLock::new();
    NAMES.get_or_init(|| {
        // The prelude's own directives (its include guard) are not code.
        let text: String = prelude()
            .lines()
            .filter(|l| !l.trim_start().starts_with('#'))
            .collect::<Vec<_>>()
            .join("\n");
        let tokens = lex(&text).expect("the prelude lexes");
        let mut names: HashSet<&str> = HashSet::new();
        let mut depth = 0i32;
        for w in tokens.windows(3) {
            match w[0].text {
                "{" => depth += 1,
                "}" => depth -= 1,
                _ => {}
            }
            if depth == 0 && w[0].kind == Kind::Word && w[1].kind == Kind::Word && w[2].text == "("
            {
                names.insert(w[1].text);
            }
        }
        names.into_iter().map(str::to_string).collect()
    })
}

fn prelude() -> &'static str {
    marcher_interface::shaders::source("inc/sdf.glsl").expect("sdf.glsl is shipped")
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Word,
    Number,
    Punct,
}

#[derive(Clone, Copy, Debug)]
struct Token<'a> {
    kind: Kind,
    text: &'a str,
    /// Byte offset in the file.
    at: usize,
}

fn error_at(text: &str, at: usize, message: String) -> SourceError {
    let (line, col) = super::source::line_col(text.as_bytes(), at);
    SourceError { line, col, message }
}

/// Splits ASCII GLSL into words, numbers and punctuation, skipping
/// comments and white space; a preprocessor directive, a line continuation
/// or an unterminated comment is an error.
fn lex(text: &str) -> Result<Vec<Token<'_>>, SourceError> {
    let b = text.as_bytes();
    let mut tokens = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let start = i;
        if c.is_ascii_whitespace() {
            i += 1;
        } else if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                if b[i] == b'\\' && continues_line(b, i) {
                    return Err(error_at(
                        text,
                        i,
                        "a backslash at the end of a comment continues it onto the next line; \
                         remove it"
                            .into(),
                    ));
                }
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            match text[i + 2..].find("*/") {
                Some(end) => {
                    let body = &b[i..i + 2 + end];
                    if let Some(k) =
                        (0..body.len()).find(|&k| body[k] == b'\\' && continues_line(b, i + k))
                    {
                        return Err(error_at(
                            text,
                            i + k,
                            "a backslash at the end of a line continues it; remove it".into(),
                        ));
                    }
                    i += 2 + end + 2;
                }
                None => {
                    return Err(error_at(
                        text,
                        i,
                        "this comment is never closed (no `*/`)".into(),
                    ))
                }
            }
        } else if c == b'#' {
            let end = b[i..]
                .iter()
                .position(|&x| x == b'\n')
                .map_or(b.len(), |k| i + k);
            let directive = text[i..end].trim();
            return Err(error_at(
                text,
                i,
                format!(
                    "a Glsl file may not use the preprocessor (`{}`): it holds functions and \
                     `const` values only",
                    shown(directive)
                ),
            ));
        } else if c == b'\\' {
            return Err(error_at(
                text,
                i,
                "a backslash has no meaning in GLSL code".into(),
            ));
        } else if c.is_ascii_alphabetic() || c == b'_' {
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                i += 1;
            }
            tokens.push(Token {
                kind: Kind::Word,
                text: &text[start..i],
                at: start,
            });
        } else if c.is_ascii_digit() || (c == b'.' && b.get(i + 1).is_some_and(u8::is_ascii_digit))
        {
            while i < b.len() {
                let x = b[i];
                let exponent_sign = (x == b'+' || x == b'-')
                    && i > start
                    && matches!(b[i - 1], b'e' | b'E')
                    && !text[start..i].starts_with("0x")
                    && !text[start..i].starts_with("0X");
                if x.is_ascii_alphanumeric() || x == b'.' || x == b'_' || exponent_sign {
                    i += 1;
                } else {
                    break;
                }
            }
            tokens.push(Token {
                kind: Kind::Number,
                text: &text[start..i],
                at: start,
            });
        } else {
            i += 1;
            tokens.push(Token {
                kind: Kind::Punct,
                text: &text[start..i],
                at: start,
            });
        }
    }
    Ok(tokens)
}

/// Whether the backslash at `i` ends its line (a line continuation).
fn continues_line(b: &[u8], i: usize) -> bool {
    let rest = &b[i + 1..];
    rest.starts_with(b"\n") || rest.starts_with(b"\r\n")
}

/// A user's file made ready for marcher's shaders.
#[derive(Clone, Debug, PartialEq)]
pub struct Confined {
    /// The text with every private name renamed; lines and comments kept,
    /// so compiler lines are the file's lines.
    pub text: String,
}

/// Checks a user file's text against the rules, and renames its names for
/// file number `file`.
pub fn confine(text: &str, file: usize) -> Result<Confined, SourceError> {
    if let Some(e) = super::source::non_ascii(text) {
        return Err(e);
    }
    let tokens = lex(text)?;
    within_limits(text, &tokens)?;
    let builtins: HashSet<&str> = BUILTINS.iter().copied().collect();
    let keywords: HashSet<&str> = KEYWORDS.iter().copied().collect();
    for t in &tokens {
        if t.kind != Kind::Word {
            continue;
        }
        if let Some((_, what)) = FORBIDDEN.iter().find(|(w, _)| *w == t.text) {
            return Err(error_at(
                text,
                t.at,
                format!(
                    "a Glsl file may not hold {what} (`{}`): it holds functions and `const` \
                     values only",
                    t.text
                ),
            ));
        }
        if t.text.starts_with(PREFIX) || t.text.starts_with("gl_") || t.text.contains("__") {
            return Err(error_at(
                text,
                t.at,
                format!(
                    "`{}` is a reserved name (names beginning with `{PREFIX}` are marcher's, \
                     those beginning with `gl_` or holding `__` are GLSL's)",
                    shown(t.text)
                ),
            ));
        }
    }
    let declared = top_level(text, &tokens, &builtins, &keywords)?;

    let mut out = String::with_capacity(text.len() + 16 * tokens.len());
    let mut last = 0;
    for (k, t) in tokens.iter().enumerate() {
        let after_dot = k > 0 && tokens[k - 1].text == ".";
        if t.kind == Kind::Word && !after_dot && t.text == TIME {
            // Single-character tokens: `=` not followed by `=`, `+=` and
            // the like, `++`/`--` either side, or a type before it.
            let text_at = |j: usize| tokens.get(j).map_or("", |t| t.text);
            let next = (text_at(k + 1), text_at(k + 2));
            let prev = if k > 0 {
                (text_at(k - 1), if k > 1 { text_at(k - 2) } else { "" })
            } else {
                ("", "")
            };
            let assigned = (next.0 == "=" && next.1 != "=")
                || (["+", "-", "*", "/", "%"].contains(&next.0) && next.1 == "=")
                || (next.0 == next.1 && ["+", "-"].contains(&next.0))
                || (prev.0 == prev.1 && ["+", "-"].contains(&prev.0))
                || (k > 0
                    && tokens[k - 1].kind == Kind::Word
                    && keywords.contains(prev.0)
                    && !["return", "else", "case", "do"].contains(&prev.0));
            if next.0 == "(" {
                return Err(error_at(
                    text,
                    t.at,
                    format!("`{TIME}` is a number (the scene's time in seconds), not a function: write `{TIME}`"),
                ));
            }
            if assigned {
                return Err(error_at(
                    text,
                    t.at,
                    format!(
                        "`{TIME}` is the scene's time in seconds: a file reads it, and cannot set \
                         or declare it"
                    ),
                ));
            }
            // The scene's time, read only (a call: nothing can assign it).
            out.push_str(&text[last..t.at]);
            out.push_str(TIME_CALL);
            last = t.at + t.text.len();
            continue;
        }
        let rename = t.kind == Kind::Word
            && !after_dot
            && !keywords.contains(t.text)
            && !builtins.contains(t.text)
            && (declared.contains(t.text) || !prelude_names().contains(t.text));
        if rename {
            out.push_str(&text[last..t.at]);
            out.push_str(&private_name(file, t.text));
            last = t.at + t.text.len();
        }
    }
    out.push_str(&text[last..]);
    Ok(Confined { text: out })
}

/// Refuses what the shader compiler cannot be trusted with: brackets
/// nested too deep, a statement too long (the compiler recurses on the
/// expression tree, and a deep one overflows its stack), too many
/// functions, an array size past the limit. One pass over the tokens.
fn within_limits(text: &str, tokens: &[Token<'_>]) -> Result<(), SourceError> {
    use marcher_interface::limits::{
        MAX_GLSL_ARRAY, MAX_GLSL_FUNCTIONS, MAX_GLSL_NESTING, MAX_GLSL_STATEMENT_TOKENS,
    };
    // For each token, the next `)`, `;`, `{` or `}` from it on: where a
    // parameter list ends (one pass from the back).
    let mut next_stop = vec![tokens.len(); tokens.len() + 1];
    for k in (0..tokens.len()).rev() {
        next_stop[k] = match tokens[k].text {
            ")" | ";" | "{" | "}" => k,
            _ => next_stop[k + 1],
        };
    }
    let mut depth = 0usize;
    let mut statement = 0usize;
    let mut functions = 0usize;
    for (k, t) in tokens.iter().enumerate() {
        match t.text {
            "(" | "[" | "{" => {
                depth += 1;
                if depth > MAX_GLSL_NESTING {
                    return Err(error_at(
                        text,
                        t.at,
                        format!("brackets nested more than {MAX_GLSL_NESTING} deep"),
                    ));
                }
            }
            ")" | "]" | "}" => depth = depth.saturating_sub(1),
            _ => {}
        }
        statement = if matches!(t.text, ";" | "{" | "}") {
            0
        } else {
            statement + 1
        };
        if statement > MAX_GLSL_STATEMENT_TOKENS {
            return Err(error_at(
                text,
                t.at,
                format!(
                    "a statement of more than {MAX_GLSL_STATEMENT_TOKENS} tokens; split it \
                     (a long sum into partial sums, say)"
                ),
            ));
        }
        // A function: a word and `(` at the top level whose parameter
        // list's `)` is followed by `{` (a definition).
        if depth == 1 && t.text == "(" && k > 0 && tokens[k - 1].kind == Kind::Word {
            let close = next_stop[k];
            let defined = tokens.get(close).is_some_and(|c| c.text == ")")
                && tokens.get(close + 1).is_some_and(|n| n.text == "{");
            if defined {
                functions += 1;
                if functions > MAX_GLSL_FUNCTIONS {
                    return Err(error_at(
                        text,
                        tokens[k - 1].at,
                        format!("more than {MAX_GLSL_FUNCTIONS} functions"),
                    ));
                }
            }
        }
        // `[N]` with a literal N: an array's size (or an index, which an
        // array of at most the limit cannot take either).
        if t.text == "[" && tokens.get(k + 2).is_some_and(|c| c.text == "]") {
            if let Some(n) = tokens.get(k + 1).filter(|n| n.kind == Kind::Number) {
                if integer(n.text).is_none_or(|size| size > MAX_GLSL_ARRAY) {
                    return Err(error_at(
                        text,
                        n.at,
                        format!(
                            "an array size or index of {}; arrays hold at most \
                             {MAX_GLSL_ARRAY} elements",
                            shown(n.text)
                        ),
                    ));
                }
            }
        }
    }
    Ok(())
}

/// An integer literal's value as GLSL reads it: decimal, `0x` hexadecimal
/// or `0` octal, with an optional `u`; `None` for anything else (a float).
fn integer(literal: &str) -> Option<u64> {
    let digits = literal.trim_end_matches(['u', 'U']);
    if let Some(hex) = digits
        .strip_prefix("0x")
        .or_else(|| digits.strip_prefix("0X"))
    {
        u64::from_str_radix(hex, 16).ok()
    } else if digits.len() > 1 && digits.starts_with('0') {
        u64::from_str_radix(&digits[1..], 8).ok()
    } else {
        digits.parse().ok()
    }
}

/// Checks the file's top level: functions and `const` values only, no
/// `main`, no built-in redefined, and `float sdf(vec3)` defined. Returns
/// the names declared there.
fn top_level<'a>(
    text: &str,
    tokens: &[Token<'a>],
    builtins: &HashSet<&str>,
    keywords: &HashSet<&str>,
) -> Result<HashSet<&'a str>, SourceError> {
    let mut declared = HashSet::new();
    let mut has_sdf = false;
    let mut i = 0;
    let end_of_file = text.len();
    while i < tokens.len() {
        let first = tokens[i];
        match first.text {
            ";" => {
                i += 1;
                continue;
            }
            "}" | ")" | "]" => {
                return Err(error_at(
                    text,
                    first.at,
                    format!("`{}` closes nothing", first.text),
                ))
            }
            _ => {}
        }
        // The item's head: up to a `(` (a function), or a `;` or `=` (a value).
        let head_end = (i..tokens.len())
            .find(|&k| matches!(tokens[k].text, "(" | ";" | "=" | "{"))
            .ok_or_else(|| {
                error_at(
                    text,
                    first.at,
                    "this declaration is never finished (no `;` or body)".into(),
                )
            })?;
        let stop = tokens[head_end];
        if first.text == "const" {
            // const TYPE NAME [= ...] {, NAME [= ...]} ;
            let end = item_end(text, tokens, i)?;
            let mut k = i + 1;
            while k < end && (keywords.contains(tokens[k].text) && tokens[k].text != "const") {
                k += 1;
            }
            k = skip_brackets(tokens, k, end);
            let mut names = Vec::new();
            while k < end {
                let t = tokens[k];
                if t.kind != Kind::Word {
                    return Err(error_at(
                        text,
                        t.at,
                        format!("expected the constant's name, found `{}`", shown(t.text)),
                    ));
                }
                names.push(t);
                // On to the next name after a `,` at depth 0.
                let mut depth = 0i32;
                k += 1;
                while k < end {
                    match tokens[k].text {
                        "(" | "[" | "{" => depth += 1,
                        ")" | "]" | "}" => depth -= 1,
                        "," if depth == 0 => break,
                        _ => {}
                    }
                    k += 1;
                }
                k += 1;
            }
            if names.is_empty() {
                return Err(error_at(
                    text,
                    first.at,
                    "a `const` declaration needs a name".into(),
                ));
            }
            for n in names {
                check_declared_name(text, n, builtins, keywords)?;
                declared.insert(n.text);
            }
            i = end + 1;
            continue;
        }
        if stop.text == "(" && head_end >= i + 2 && tokens[head_end - 1].kind == Kind::Word {
            let name = tokens[head_end - 1];
            check_declared_name(text, name, builtins, keywords)?;
            if name.text == "main" {
                return Err(error_at(
                    text,
                    name.at,
                    "a Glsl file may not define `main`: marcher's shaders have their own; \
                     define `float sdf(vec3 p)`"
                        .into(),
                ));
            }
            let close = matching(text, tokens, head_end)?;
            if name.text == "sdf" {
                let params: Vec<&str> = tokens[head_end + 1..close]
                    .iter()
                    .map(|t| t.text)
                    .filter(|t| !matches!(*t, "in" | "const" | "highp" | "mediump" | "lowp"))
                    .collect();
                let returns_float = tokens[i..head_end - 1].iter().any(|t| t.text == "float")
                    && !tokens[i..head_end - 1].iter().any(|t| t.text == "[");
                if returns_float
                    && params.len() == 2
                    && params[0] == "vec3"
                    && tokens.get(close + 1).is_some_and(|t| t.text == "{")
                {
                    has_sdf = true;
                }
            }
            declared.insert(name.text);
            match tokens.get(close + 1).map(|t| t.text) {
                Some("{") => {
                    i = matching(text, tokens, close + 1)? + 1;
                }
                Some(";") => i = close + 2,
                _ => {
                    let at = tokens.get(close + 1).map_or(end_of_file, |t| t.at);
                    return Err(error_at(
                        text,
                        at,
                        format!(
                            "expected the body of `{}` (a `{{`) or a `;`",
                            shown(name.text)
                        ),
                    ));
                }
            }
            continue;
        }
        let what = if stop.text == "{" {
            "a block".to_string()
        } else {
            let name = tokens[i..head_end]
                .iter()
                .rev()
                .find(|t| t.kind == Kind::Word)
                .map_or(first.text, |t| t.text);
            format!("a variable (`{}`)", shown(name))
        };
        return Err(error_at(
            text,
            first.at,
            format!(
                "a Glsl file holds functions and `const` values only; this is {what} outside a \
                 function (make it `const`, or move it into one)"
            ),
        ));
    }
    if !has_sdf {
        return Err(SourceError {
            line: 0,
            col: 0,
            message: "the Glsl file does not define `float sdf(vec3 p)`".into(),
        });
    }
    Ok(declared)
}

fn check_declared_name(
    text: &str,
    name: Token<'_>,
    builtins: &HashSet<&str>,
    keywords: &HashSet<&str>,
) -> Result<(), SourceError> {
    if builtins.contains(name.text) || keywords.contains(name.text) {
        return Err(error_at(
            text,
            name.at,
            format!(
                "`{}` is GLSL's own; give yours another name",
                shown(name.text)
            ),
        ));
    }
    if name.kind != Kind::Word {
        return Err(error_at(
            text,
            name.at,
            format!("expected a name, found `{}`", shown(name.text)),
        ));
    }
    Ok(())
}

/// Skips `[...]` groups from `k`.
fn skip_brackets(tokens: &[Token<'_>], mut k: usize, end: usize) -> usize {
    while k < end && tokens[k].text == "[" {
        let mut depth = 0;
        while k < end {
            match tokens[k].text {
                "[" => depth += 1,
                "]" => {
                    depth -= 1;
                    if depth == 0 {
                        break;
                    }
                }
                _ => {}
            }
            k += 1;
        }
        k += 1;
    }
    k
}

/// The index of the `;` that ends the declaration starting at `i`, at
/// bracket depth 0.
fn item_end(text: &str, tokens: &[Token<'_>], i: usize) -> Result<usize, SourceError> {
    let mut depth = 0i32;
    for (k, t) in tokens.iter().enumerate().skip(i) {
        match t.text {
            "(" | "[" | "{" => depth += 1,
            ")" | "]" | "}" => depth -= 1,
            ";" if depth == 0 => return Ok(k),
            _ => {}
        }
        if depth < 0 {
            return Err(error_at(text, t.at, format!("`{}` closes nothing", t.text)));
        }
    }
    Err(error_at(
        text,
        tokens[i].at,
        "this declaration is never finished (no `;`)".into(),
    ))
}

/// The index of the bracket that closes the one at `open`.
fn matching(text: &str, tokens: &[Token<'_>], open: usize) -> Result<usize, SourceError> {
    let mut stack: Vec<&str> = Vec::new();
    for (k, t) in tokens.iter().enumerate().skip(open) {
        match t.text {
            "(" | "[" | "{" => stack.push(t.text),
            ")" | "]" | "}" => {
                let want = match t.text {
                    ")" => "(",
                    "]" => "[",
                    _ => "{",
                };
                if stack.pop() != Some(want) {
                    return Err(error_at(
                        text,
                        t.at,
                        format!("`{}` does not match what it closes", t.text),
                    ));
                }
                if stack.is_empty() {
                    return Ok(k);
                }
            }
            _ => {}
        }
    }
    Err(error_at(
        text,
        tokens[open].at,
        format!("this `{}` is never closed", tokens[open].text),
    ))
}

/// Compiles a confined file on its own against the prelude, so that an
/// error in it is reported in its terms: the file's line, the column of
/// the name the compiler complains about, the user's names.
pub fn check(original: &str, confined: &Confined, file: usize) -> Result<(), SourceError> {
    let main = format!(
        "#version 460\nlayout(local_size_x = 1) in;\n#include \"inc/sdf.glsl\"\n\
         float marcher_time() {{ return 0.0; }}\n\
         #include \"{}\"\nlayout(std430, binding = 0) buffer Out {{ float marcher_out[]; }};\n\
         void main() {{ marcher_out[0] = {}(vec3(gl_GlobalInvocationID)); }}\n",
        include_name(file),
        sdf_name(file)
    );
    // Bounded by the compile timeout, as every run-time compile is.
    use marcher_interface::shaders::{within_compile_timeout, NoAnswer};
    let text = confined.text.clone();
    let compiled = within_compile_timeout(move || {
        let includes = |name: &str| match name {
            "inc/sdf.glsl" => Some(prelude().to_string()),
            n if n == include_name(file) => Some(text.clone()),
            _ => None,
        };
        compile_compute(
            &CompileRequest {
                name: "check.comp",
                source: &main,
                defines: &[],
                optimize: false,
            },
            &includes,
        )
    });
    let whole = |message: String| SourceError {
        line: 1,
        col: 1,
        message,
    };
    match compiled {
        Ok(Ok(_)) => Ok(()),
        Ok(Err(message)) => Err(located(original, &message, file)),
        Err(NoAnswer::Late(seconds)) => Err(whole(format!(
            "the file took more than {seconds} s to compile (MARCHER_COMPILE_TIMEOUT sets the \
             most a compile may take)"
        ))),
        Err(NoAnswer::Other(message)) => Err(whole(message)),
    }
}

/// The first error of a compiler message about user file `file`, in the
/// user's terms.
pub fn located(original: &str, message: &str, file: usize) -> SourceError {
    let tag = format!("{}:", include_name(file));
    let lines: Vec<&str> = original.lines().collect();
    for m in message.lines() {
        let Some(rest) = m.split_once(&tag).map(|(_, r)| r) else {
            continue;
        };
        let Some((num, what)) = rest.split_once(':') else {
            continue;
        };
        let Ok(line) = num.trim().parse::<usize>() else {
            continue;
        };
        let what = unrename(what.trim(), file);
        let what = what
            .strip_prefix("error: ")
            .or_else(|| what.strip_prefix("warning: "))
            .unwrap_or(&what);
        // glslang names no token for a syntax error: `'' :  syntax error`.
        let what = what.strip_prefix("'' :").unwrap_or(what).trim().to_string();
        // The column of the first quoted word the message names, on that line.
        let source_line = lines.get(line.saturating_sub(1)).copied().unwrap_or("");
        let col = what
            .split('\'')
            .skip(1)
            .step_by(2)
            .map(str::trim)
            .filter(|w| !w.is_empty())
            .find_map(|w| find_word(source_line, w))
            .or_else(|| source_line.find(|c: char| !c.is_whitespace()))
            .map_or(1, |c| c + 1);
        // A name the compiler quotes is cut as every echoed name is.
        let message = what
            .split('\'')
            .enumerate()
            .map(|(i, part)| {
                if i % 2 == 1 {
                    shown(part)
                } else {
                    part.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("'");
        let message = if message.contains("Recursion detected") {
            "a function calls itself, directly or through others: GLSL has no recursion".into()
        } else {
            message
        };
        return SourceError {
            line: line.max(1),
            col,
            message,
        };
    }
    // No line of the user's file named: the compiler failed on the whole
    // (recursion, a linker error, an internal one). Said in the user's
    // terms, with nothing of marcher's own stand-in shader.
    let said = unrename(message.trim(), file).replace('\n', "; ");
    let said = said
        .replace("check.comp: ", "")
        .replace("check.comp", "")
        .replace("error: ", "");
    let message = if said.contains("Recursion detected") || said.contains("recursion") {
        "a function calls itself, directly or through others: GLSL has no recursion".to_string()
    } else {
        let cut: String = said.chars().take(200).collect();
        format!("the shader compiler refused the file: {}", cut.trim())
    };
    SourceError {
        line: 0,
        col: 0,
        message,
    }
}

/// The byte column of `word` on a line, as a whole word where it is one.
fn find_word(line: &str, word: &str) -> Option<usize> {
    let is_ident = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let b = line.as_bytes();
    let mut from = 0;
    while let Some(k) = line[from..].find(word) {
        let at = from + k;
        let before = at.checked_sub(1).map(|j| b[j]);
        let after = b.get(at + word.len()).copied();
        let word_like = word.bytes().all(is_ident);
        if !word_like || (!before.is_some_and(is_ident) && !after.is_some_and(is_ident)) {
            return Some(at);
        }
        from = at + 1;
    }
    None
}

/// A message with marcher's private names turned back into the user's.
pub fn unrename(message: &str, file: usize) -> String {
    message
        .replace(&private_name(file, ""), "")
        .replace(TIME_CALL, TIME)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SPHERE: &str = "float sdf(vec3 p) { return length(p) - 1.0; }\n";

    fn refused(text: &str) -> SourceError {
        match confine(text, 0) {
            Ok(c) => match check(text, &c, 0) {
                Ok(()) => panic!("accepted: {text}"),
                Err(e) => e,
            },
            Err(e) => e,
        }
    }

    #[test]
    fn names_are_made_private_and_the_library_stays_reachable() {
        let text = "const float R = 0.5;\nfloat helper(float x) { return x * R; }\n\
                    float sdf(vec3 p) { return min(sdBox(p, vec3(1.0)), helper(p.x)); }\n";
        let c = confine(text, 3).unwrap();
        assert!(c.text.contains("const float marcher_u3_R = 0.5;"));
        assert!(
            c.text.contains("marcher_u3_helper(marcher_u3_p.x)"),
            "{}",
            c.text
        );
        assert!(
            c.text.contains("sdBox(marcher_u3_p, vec3(1.0))"),
            "{}",
            c.text
        );
        assert!(c.text.contains("float marcher_u3_sdf(vec3 marcher_u3_p)"));
        // Swizzles are not names.
        assert!(c.text.contains("marcher_u3_p.x"));
        assert_eq!(c.text.lines().count(), text.lines().count());
        check(text, &c, 3).unwrap();
    }

    #[test]
    fn a_library_function_redefined_is_the_files_own() {
        let text = "float sdBox(vec3 p, vec3 b) { return 0.0; }\n\
                    float sdf(vec3 p) { return sdBox(p, vec3(1.0)); }\n";
        let c = confine(text, 0).unwrap();
        assert!(c.text.contains("marcher_u0_sdBox(marcher_u0_p, vec3(1.0))"));
        check(text, &c, 0).unwrap();
    }

    #[test]
    fn every_rule_is_located() {
        for (text, line, col, want) in [
            (
                "#define min max\n",
                1,
                1,
                "may not use the preprocessor (`#define min max`)",
            ),
            (
                "float sdf(vec3 p) {\n  return 0.0;\n}\n  #if 0\n",
                4,
                3,
                "preprocessor",
            ),
            ("#include \"inc/march.glsl\"\n", 1, 1, "preprocessor"),
            (
                "layout(set = 0, binding = 0) buffer B { float x[]; };\n",
                1,
                1,
                "layout qualifier",
            ),
            ("uniform float u;\n", 1, 1, "uniform declaration"),
            (
                "float g = 1.0;\nfloat sdf(vec3 p) { return g; }\n",
                1,
                1,
                "a variable (`g`)",
            ),
            (
                "float sdf(vec3 p) { return 0.0; }\nvoid main() {}\n",
                2,
                6,
                "may not define `main`",
            ),
            (
                "float sdf(vec3 p) { return marcher_u1_sdf(p); }\n",
                1,
                28,
                "reserved name",
            ),
            (
                "float sdf(vec3 p) { return gl_WorkGroupID.x; }\n",
                1,
                28,
                "reserved",
            ),
            ("struct S { float a; };\n", 1, 1, "a struct"),
            ("float min(float a) { return a; }\n", 1, 7, "GLSL's own"),
            (
                "/* open\nfloat sdf(vec3 p) { return 0.0; }\n",
                1,
                1,
                "never closed",
            ),
            ("// a \\\n#define x\n", 1, 6, "continues it"),
            (
                "float sdf(vec3 p) {\n    return lenght(p) - 1.0;\n}\n",
                2,
                12,
                "'lenght'",
            ),
            (
                "float sdf(vec3 p) {\n    return P.march.x;\n}\n",
                2,
                12,
                "'P'",
            ),
            (
                "float sdf(vec3 p) {\n  return 1.0\n}\n",
                3,
                1,
                "syntax error",
            ),
        ] {
            let e = refused(text);
            assert!(e.message.contains(want), "{text:?}: {e:?}");
            assert_eq!((e.line, e.col), (line, col), "{text:?}: {e:?}");
            assert!(!e.message.contains(&private_name(0, "")), "{text:?}: {e:?}");
        }
        let e = refused("float other(vec3 p) { return 0.0; }\n");
        assert!(e.message.contains("does not define `float sdf(vec3 p)`"));
        let e = refused("vec2 sdf(vec3 p) { return vec2(0.0); }\n");
        assert!(e.message.contains("does not define"));
    }

    #[test]
    fn the_time_is_read_and_never_written() {
        for ok in [
            "float sdf(vec3 p) { return length(p) - 1.0 - 0.1 * sin(iTime); }\n",
            "float sdf(vec3 p) { float t = iTime; if (iTime == 1.0) { t = 2.0; } return p.y - t; }\n",
            "float sdf(vec3 p) { return iTime + p.y; }\n",
        ] {
            let c = confine(ok, 0).unwrap();
            assert!(reads_time(&c.text), "{}", c.text);
            check(ok, &c, 0).unwrap();
        }
        for bad in [
            "float sdf(vec3 p) { iTime = 1.0; return p.y; }\n",
            "float sdf(vec3 p) { iTime += 1.0; return p.y; }\n",
            "float sdf(vec3 p) { iTime++; return p.y; }\n",
            "float sdf(vec3 p) { float iTime = 1.0; return p.y; }\n",
            "float sdf(vec3 p) { return p.y - iTime(); }\n",
            "const float iTime = 1.0;\nfloat sdf(vec3 p) { return p.y; }\n",
        ] {
            let e = confine(bad, 0).map(|_| ()).unwrap_err();
            assert!(
                e.message.contains("`iTime` is the scene's time")
                    || e.message.contains("not a function"),
                "{bad}: {}",
                e.message
            );
        }
    }

    #[test]
    fn the_sphere_is_accepted() {
        let c = confine(SPHERE, 0).unwrap();
        check(SPHERE, &c, 0).unwrap();
    }
}
