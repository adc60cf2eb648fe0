//! A mutation fuzzer that runs in `cargo test`, on the CPU alone: thousands
//! of mutants of every gallery scene (byte edits, token swaps, extreme
//! numbers, deep nesting, long and odd names) go through parsing,
//! validation, code generation and the uniform block, and mutants of a
//! valid `Glsl` file (every confinement rule among them) through the
//! file's checks. None may panic or hang; a mutant that is refused is
//! refused with a location; one that is accepted produces shaders that
//! compile (checked for a sample of the distinct ones: shaderc takes a
//! tenth of a second a pass).
//!
//! Deterministic: the mutants come from a fixed seed, so a failure names a
//! mutant that reproduces.

use crate::common;
use marcher::render::FromScene;
use marcher::render::Params;

use std::collections::HashSet;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::mpsc;
use std::time::Duration;

use marcher::scene::{user_glsl, Scene};

/// Mutants of each gallery scene.
const SCENE_MUTANTS: usize = 600;
/// Mutants of the `Glsl` file.
const GLSL_MUTANTS: usize = 3000;
/// Accepted, distinct mutants of each scene whose shaders are compiled.
const COMPILED_PER_SCENE: usize = 5;
/// Accepted, distinct `Glsl` mutants compiled into a whole scene.
const COMPILED_GLSL: usize = 30;
/// A mutant taking longer than this counts as a hang.
const HANG: Duration = Duration::from_secs(20);

/// A small, fixed random source (PCG-style LCG, high bits).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
    fn pick<'a, T>(&mut self, v: &'a [T]) -> &'a T {
        &v[self.below(v.len())]
    }
}

/// Splits text into tokens (words, numbers, strings, single characters)
/// and the white space between them, so that a token edit keeps the rest.
fn tokens(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut v = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let start = i;
        let c = b[i];
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        if c.is_ascii_alphanumeric() || c == b'_' || c == b'.' || c == b'-' {
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b"_.-+".contains(&b[i])) {
                i += 1;
            }
        } else if c == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += 1;
            }
            i = (i + 1).min(b.len());
        } else {
            i += text[i..].chars().next().map_or(1, char::len_utf8);
        }
        v.push((start, i));
    }
    v
}

const EXTREME: &[&str] = &[
    "0",
    "-0",
    "1e38",
    "-1e38",
    "3.4028235e38",
    "1e39",
    "-1e39",
    "1e-45",
    "1e-38",
    "NaN",
    "inf",
    "-inf",
    "4294967295",
    "4294967296",
    "18446744073709551616",
    "-1",
    "-2147483649",
    "1e308",
    "0.0000001",
    "65",
    "1000000",
    "0x10",
    "1_000",
];

/// One mutant of a scene's text.
fn mutate(text: &str, rng: &mut Rng) -> String {
    let toks = tokens(text);
    let tok = |rng: &mut Rng| toks[rng.below(toks.len())];
    match rng.below(10) {
        // Byte edits: replace, insert or delete.
        0 | 1 => {
            let mut b = text.as_bytes().to_vec();
            for _ in 0..1 + rng.below(3) {
                let i = rng.below(b.len());
                let byte = *rng.pick(b"(){}[],:\"-.0123456789eE_ \n#/\\aZ\x00\x7f");
                match rng.below(3) {
                    0 => b[i] = byte,
                    1 => b.insert(i, byte),
                    _ => {
                        b.remove(i);
                    }
                }
            }
            String::from_utf8_lossy(&b).into_owned()
        }
        // Token swap, duplication, deletion.
        2 | 3 => {
            let (a, b) = (tok(rng), tok(rng));
            let (a, b) = if a.0 <= b.0 { (a, b) } else { (b, a) };
            match rng.below(3) {
                0 if a.1 <= b.0 => format!(
                    "{}{}{}{}{}",
                    &text[..a.0],
                    &text[b.0..b.1],
                    &text[a.1..b.0],
                    &text[a.0..a.1],
                    &text[b.1..]
                ),
                1 => format!("{}{}", &text[..a.1], &text[a.0..]),
                _ => format!("{}{}", &text[..a.0], &text[a.1..]),
            }
        }
        // Extreme numbers in place of a number.
        4 | 5 => {
            let numbers: Vec<_> = toks
                .iter()
                .filter(|(s, _)| {
                    text.as_bytes()[*s].is_ascii_digit() || text.as_bytes()[*s] == b'-'
                })
                .collect();
            let mut out = text.to_string();
            if let Some(&&(s, e)) = numbers.get(rng.below(numbers.len())) {
                let number = EXTREME[rng.below(EXTREME.len())];
                out.replace_range(s..e, number);
            }
            out
        }
        // Deep nesting around the root.
        6 => {
            let depth = *rng.pick(&[10, 60, 63, 64, 65, 100, 1000, 20000]);
            let (open, close) = *rng.pick(&[
                ("Translate(by: (0, 0, 0), of: ", ")"),
                ("Union([", "])"),
                ("SmoothUnion(radius: 0.1, of: [", "])"),
                ("Round(radius: 0.0, of: ", ")"),
                ("(", ")"),
                ("[", "]"),
            ]);
            match text.find("root:") {
                Some(r) => {
                    let body_start = r + "root:".len();
                    // The root runs to the matching bracket of what follows;
                    // wrapping its first token is enough to nest.
                    let (s, _) = toks
                        .iter()
                        .copied()
                        .find(|(s, _)| *s >= body_start)
                        .unwrap_or((body_start, body_start));
                    let end = matching_end(text, s);
                    format!(
                        "{}{}{}{}{}",
                        &text[..s],
                        open.repeat(depth),
                        &text[s..end],
                        close.repeat(depth),
                        &text[end..]
                    )
                }
                None => text.to_string(),
            }
        }
        // Long and odd names in place of a word or a string.
        7 | 8 => {
            let words: Vec<_> = toks
                .iter()
                .filter(|(s, _)| {
                    let c = text.as_bytes()[*s];
                    c.is_ascii_alphabetic() || c == b'"'
                })
                .collect();
            let name = match rng.below(5) {
                0 => "x".repeat(100_000),
                1 => "\"a\nb\u{7}c\"".to_string(),
                2 => "\"\u{1F600}\u{202E}\"".to_string(),
                3 => format!("\"{}\"", "n".repeat(5000)),
                _ => "Sphere".to_string(),
            };
            let mut out = text.to_string();
            if let Some(&&(s, e)) = words.get(rng.below(words.len())) {
                out.replace_range(s..e, &name);
            }
            out
        }
        // Truncation.
        _ => {
            let mut cut = rng.below(text.len());
            while !text.is_char_boundary(cut) {
                cut -= 1;
            }
            text[..cut].to_string()
        }
    }
}

/// Where the bracketed value starting at `s` ends (just after it), or the
/// end of the token there.
fn matching_end(text: &str, s: usize) -> usize {
    let b = text.as_bytes();
    let mut depth = 0i32;
    for (i, &c) in b.iter().enumerate().skip(s) {
        match c {
            b'(' | b'[' | b'{' => depth += 1,
            b')' | b']' | b'}' => {
                depth -= 1;
                if depth <= 0 {
                    return i + 1;
                }
            }
            b',' if depth == 0 => return i,
            _ => {}
        }
    }
    b.len()
}

/// What became of one mutant.
enum Outcome {
    /// Refused with this error.
    Refused(String),
    /// Accepted: a hash of the generated code, and the scene to compile.
    Accepted(u64, Box<Scene>),
}

/// Runs `f` on each input on a worker thread, returning each input with
/// its result; fails on a panic, and on a hang (no answer within `HANG`),
/// naming the input.
fn run_all<T: Send + 'static, R: Send + 'static>(
    inputs: Vec<T>,
    describe: fn(&T) -> String,
    f: fn(&T) -> R,
) -> Vec<(T, R)> {
    let (tx, rx) = mpsc::channel();
    let worker = std::thread::spawn(move || {
        for input in inputs {
            match catch_unwind(AssertUnwindSafe(|| f(&input))) {
                Ok(r) => {
                    let _ = tx.send(Ok((input, r)));
                }
                Err(_) => {
                    let _ = tx.send(Err(describe(&input)));
                    return;
                }
            }
        }
    });
    let mut out = Vec::new();
    loop {
        match rx.recv_timeout(HANG) {
            Ok(Ok(r)) => out.push(r),
            Ok(Err(what)) => panic!("panicked on the mutant {what}"),
            Err(mpsc::RecvTimeoutError::Disconnected) => break,
            Err(mpsc::RecvTimeoutError::Timeout) => {
                panic!(
                    "a mutant took over {HANG:?} (a hang?) after {} mutants",
                    out.len()
                )
            }
        }
    }
    worker.join().unwrap();
    out
}

fn shown(text: &str) -> String {
    let t: String = text.chars().take(300).collect();
    format!("{t:?} ({} bytes)", text.len())
}

/// Every refusal says where: `file:line:col: ` with line and column > 0,
/// or (for a whole file) `file: `; and in one short line.
fn assert_located(error: &str, file: &str, mutant: &str) {
    let rest = error
        .strip_prefix(file)
        .unwrap_or_else(|| panic!("error without the file: {error}\nmutant: {}", shown(mutant)));
    let located = rest.starts_with(": ") || {
        let mut parts = rest.trim_start_matches(':').splitn(3, ':');
        let line = parts.next().and_then(|l| l.parse::<usize>().ok());
        let col = parts.next().and_then(|c| c.parse::<usize>().ok());
        matches!((line, col), (Some(l), Some(c)) if l > 0 && c > 0)
    };
    assert!(
        located,
        "unlocated error: {error}\nmutant: {}",
        shown(mutant)
    );
    assert!(
        !error.contains('\n') && error.len() < 1000,
        "an error must be one short line: {}",
        shown(error)
    );
}

fn hash(text: &str) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    text.hash(&mut h);
    h.finish()
}

#[test]
fn mutated_scenes_are_refused_with_a_location_or_compile() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("mutant.ron");
    let mut inputs = Vec::new();
    let mut rng = Rng(0x5eed);
    let files = common::scene_files();
    for (k, file) in files.iter().enumerate() {
        let text = std::fs::read_to_string(file).unwrap();
        // The `Glsl` files a scene names, beside the mutants.
        for e in std::fs::read_dir(file.parent().unwrap()).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|e| e == "glsl") {
                std::fs::copy(&p, dir.path().join(p.file_name().unwrap())).unwrap();
            }
        }
        for _ in 0..SCENE_MUTANTS {
            inputs.push((k, path.clone(), mutate(&text, &mut rng)));
        }
    }
    let n = inputs.len();
    let outcomes = run_all(
        inputs,
        |(_, _, m)| shown(m),
        |(_, path, m)| match Scene::from_source(m, path) {
            Err(e) => Outcome::Refused(e.to_string()),
            Ok(scene) => {
                // The uniform block and the view at awkward times.
                for t in [0.0, 1.0, -1e30, 3.0e38] {
                    let _ = Params::from_scene(&scene, t);
                    let _ = scene.view(t);
                }
                Outcome::Accepted(hash(&scene.generate().source), Box::new(scene))
            }
        },
    );
    let file = path.display().to_string();
    // A few distinct accepted mutants of each gallery scene are compiled.
    let mut seen = HashSet::new();
    let mut to_compile: Vec<Vec<Box<Scene>>> = files.iter().map(|_| Vec::new()).collect();
    let mut taken = 0;
    for ((k, _, mutant), o) in outcomes {
        match o {
            Outcome::Refused(e) => assert_located(&e, &file, &mutant),
            Outcome::Accepted(code, scene) => {
                taken += 1;
                if seen.insert(code) && to_compile[k].len() < COMPILED_PER_SCENE {
                    to_compile[k].push(scene);
                }
            }
        }
    }
    let mut compiled = 0;
    for scene in to_compile.iter().flatten() {
        if let Err(e) = marcher::render::compile_passes(scene, compiled % 2 == 1) {
            panic!("an accepted scene mutant does not compile: {e:#}");
        }
        compiled += 1;
    }
    let refused = n - taken;
    eprintln!(
        "{n} scene mutants: {refused} refused with a location, {taken} accepted, {compiled} \
         distinct ones compiled"
    );
    assert!(
        n >= 2000 && refused > n / 4 && taken > n / 10,
        "{refused} / {taken}"
    );
    // (A scene whose mutants are mostly refused or alike may give one
    // fewer distinct accepted mutant.)
    assert!(
        compiled >= (COMPILED_PER_SCENE - 1) * files.len(),
        "{compiled} compiled for {} scenes",
        files.len()
    );
}

/// A valid `Glsl` file with what user files hold: constants, helpers,
/// overloads, loops, comments, the distance library.
const VALID_GLSL: &str = "// A twisted, rounded box with a ripple.\n\
const float PI = 3.14159265;\n\
const vec3 SIZE = vec3(0.6, 0.4, 0.6);\n\
float ripple(float x) { return 0.02 * sin(8.0 * PI * x); }\n\
float ripple(vec2 v) { return ripple(v.x) + ripple(v.y); }\n\
vec3 twist(vec3 p, float k) {\n\
    float c = cos(k * p.y), s = sin(k * p.y);\n\
    return vec3(c * p.x - s * p.z, p.y, s * p.x + c * p.z);\n\
}\n\
float sdf(vec3 p) {\n\
    vec3 q = twist(p, 0.5);\n\
    float d = sdRoundBox(q, SIZE, 0.1);\n\
    for (int i = 0; i < 2; i++) {\n\
        d += ripple(q.xz) * 0.5;\n\
    }\n\
    return d;\n\
}\n";

/// Lines that each break one confinement rule, inserted as a line of
/// their own: the file must be refused at that line.
const RULE_BREAKERS: &[&str] = &[
    "#define min max",
    "#define mapD(p) 0.0",
    "#undef SDF_GLSL",
    "#line 1 \"primary.comp\"",
    "#extension GL_EXT_debug_printf : enable",
    "#version 450",
    "#if 0",
    "#endif",
    "#include \"inc/march.glsl\"",
    "#include \"user/0.glsl\"",
    "  # pragma optimize(off)",
    "layout(set = 0, binding = 0) buffer B { float x[]; };",
    "layout(std140) uniform U { float u; };",
    "uniform float u;",
    "buffer float b;",
    "shared float s[4];",
    "in vec3 v;",
    "out vec3 w;",
    "float global = 1.0;",
    "vec3 g;",
    "struct S { float a; };",
    "void main() {}",
    "float marcher_u0_x(float a) { return a; }",
    "float gl_thing(float a) { return a; }",
    "float a__b(float a) { return a; }",
    "float min(float a, float b) { return a; }",
    "float f(float a) { return a; } \\",
    "precision highp float;",
    "invariant gl_Position;",
    "/* never closed",
];

/// One mutant of the `Glsl` file, and the line a rule breaker went to.
fn mutate_glsl(rng: &mut Rng) -> (String, Option<usize>) {
    let text = VALID_GLSL;
    if rng.below(3) == 0 {
        let lines: Vec<&str> = text.lines().collect();
        let at = rng.below(lines.len() + 1);
        // Only between top-level items (the function bodies' lines are
        // fair too: every breaker is refused inside a function as well,
        // except that a declaration there is a local).
        let breaker = *rng.pick(RULE_BREAKERS);
        let inside = {
            let before = lines[..at].join("\n");
            before.matches('{').count() > before.matches('}').count()
        };
        if inside && !breaker.starts_with(['#', ' ', '/']) && !breaker.contains('\\') {
            return (text.to_string(), None);
        }
        let mut v: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
        v.insert(at, breaker.to_string());
        return (v.join("\n") + "\n", Some(at + 1));
    }
    (mutate(text, rng), None)
}

#[test]
fn mutated_glsl_files_are_refused_in_the_users_terms_or_compile() {
    let dir = tempfile::tempdir().unwrap();
    let scene_path = dir.path().join("s.ron");
    let scene_text = "Scene(root: Union([Glsl(file: \"u.glsl\", lipschitz: 2), \
                      Translate(by: (2, 0, 0), of: Glsl(file: \"u.glsl\", lipschitz: 2))]))";
    std::fs::write(&scene_path, scene_text).unwrap();
    let mut rng = Rng(0x91c1);
    let mutants: Vec<(String, Option<usize>)> =
        (0..GLSL_MUTANTS).map(|_| mutate_glsl(&mut rng)).collect();
    let started = std::time::Instant::now();
    let outcomes = run_all(
        mutants,
        |(m, _)| shown(m),
        |(m, _)| {
            // The file's checks on their own (what `Scene::load` runs).
            match user_glsl::confine(m, 0).and_then(|c| user_glsl::check(m, &c, 0).map(|_| c)) {
                Ok(c) => Ok(c.text),
                Err(e) => Err(e),
            }
        },
    );
    eprintln!("checks: {:?}", started.elapsed());
    let mut accepted = Vec::new();
    let (mut refused, mut rules) = (0, 0);
    for ((mutant, breaker), o) in &outcomes {
        match o {
            Err(e) => {
                refused += 1;
                let whole_file = e.line == 0 && e.message.contains("does not define");
                assert!(
                    (e.line > 0 && e.col > 0) || whole_file,
                    "unlocated: {e:?}\nmutant: {}",
                    shown(mutant)
                );
                for theirs in ["marcher_u", "inc/", "scene.glsl", "check.comp", "primary"] {
                    assert!(
                        !e.message.contains(theirs) || mutant.contains(theirs),
                        "marcher's names in the user's error: {e:?}\nmutant: {}",
                        shown(mutant)
                    );
                }
                if let Some(line) = breaker {
                    rules += 1;
                    // The rule fires at the breaker's line, or the file was
                    // already wrong before it (a block comment opened there
                    // leaves the file unclosed from that line).
                    assert!(
                        e.line == *line,
                        "the breaker at line {line} was refused at {e:?}\nmutant: {}",
                        shown(mutant)
                    );
                }
            }
            Ok(confined) => {
                let confined = confined.clone();
                assert!(
                    breaker.is_none(),
                    "a rule breaker at line {breaker:?} was accepted:\n{mutant}"
                );
                accepted.push((mutant.clone(), confined));
            }
        }
    }
    // Accepted files join a whole scene, through the files on disk, used by
    // two nodes, and its shaders compile.
    let mut seen = HashSet::new();
    let mut compiled = 0;
    for (mutant, confined) in &accepted {
        if compiled == COMPILED_GLSL {
            break;
        }
        if !seen.insert(confined.clone()) {
            continue;
        }
        std::fs::write(dir.path().join("u.glsl"), mutant).unwrap();
        let scene = Scene::load(&scene_path)
            .unwrap_or_else(|e| panic!("accepted alone, refused in a scene: {e}\n{mutant}"));
        marcher::render::compile_passes(&scene, false).unwrap_or_else(|e| {
            panic!("accepted, but the scene does not compile: {e:#}\n{mutant}")
        });
        compiled += 1;
    }
    eprintln!(
        "{GLSL_MUTANTS} Glsl mutants: {refused} refused in the user's terms ({rules} rule breakers \
         among them), {} accepted, {compiled} distinct ones compiled in a scene",
        accepted.len()
    );
    assert!(rules > GLSL_MUTANTS / 5 && accepted.len() > GLSL_MUTANTS / 10);
    assert_eq!(compiled, COMPILED_GLSL);
}
