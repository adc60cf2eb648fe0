//! The layers of docs/architecture.md, held: each crate depends only on the
//! crates below it (read from `cargo metadata`, so a dependency added to a
//! manifest fails here), the scene crate and the fuzz target on nothing of
//! Vulkan or windows, and inside the program crate no module names one of a
//! floor above its own.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// Each workspace crate, lowest first, with the marcher crates it may use.
const CRATES: &[(&str, &[&str])] = &[
    ("marcher-interface", &[]),
    ("marcher-scene", &["marcher-interface"]),
    ("marcher-gpu", &["marcher-interface", "marcher-scene"]),
    (
        "marcher",
        &["marcher-interface", "marcher-scene", "marcher-gpu"],
    ),
];

/// What the layers below the GPU layer never link: Vulkan, windows, the UI.
const GPU_CRATES: &[&str] = &[
    "ash",
    "ash-window",
    "gpu-allocator",
    "winit",
    "egui",
    "egui-winit",
    "egui-ash-renderer",
    "raw-window-handle",
];

/// The program crate's floors, highest first: a file may name modules of
/// its own floor and those below, never one above.
const FLOORS: &[(&str, &[&str])] = &[
    ("commands", &["main.rs", "cli.rs", "app.rs"]),
    (
        "viewer, profiler, jobs",
        &["view/", "profile/", "job.rs", "clip.rs", "check.rs"],
    ),
    (
        "shared",
        &["aov.rs", "error.rs", "interrupt.rs", "output.rs"],
    ),
];

/// The normal (not dev, not build) dependencies of each package of a
/// manifest, by `cargo metadata`.
fn dependencies(manifest: &Path) -> BTreeMap<String, Vec<String>> {
    let out = std::process::Command::new(env!("CARGO"))
        .args([
            "metadata",
            "--format-version",
            "1",
            "--no-deps",
            "--offline",
        ])
        .arg("--manifest-path")
        .arg(manifest)
        .output()
        .expect("cargo metadata runs");
    assert!(
        out.status.success(),
        "cargo metadata: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let meta: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    meta["packages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let deps = p["dependencies"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|d| d["kind"].is_null())
                .map(|d| d["name"].as_str().unwrap().to_string())
                .collect();
            (p["name"].as_str().unwrap().to_string(), deps)
        })
        .collect()
}

#[test]
fn each_crate_uses_only_the_crates_below_it() {
    let deps = dependencies(&Path::new(ROOT).join("Cargo.toml"));
    for (name, allowed) in CRATES {
        let uses = deps
            .get(*name)
            .unwrap_or_else(|| panic!("{name} is not in the workspace"));
        for d in uses.iter().filter(|d| d.starts_with("marcher")) {
            assert!(
                allowed.contains(&d.as_str()),
                "{name} depends on {d}, a crate at or above its own layer"
            );
        }
        if matches!(*name, "marcher-interface" | "marcher-scene") {
            for d in uses {
                assert!(
                    !GPU_CRATES.contains(&d.as_str()),
                    "{name} depends on {d}: below the GPU layer nothing links Vulkan or windows"
                );
            }
        }
    }
    // The fuzz target builds the scene crate alone.
    let fuzz = dependencies(&Path::new(ROOT).join("fuzz/Cargo.toml"));
    let target = &fuzz["marcher-fuzz"];
    assert!(target.contains(&"marcher-scene".to_string()), "{target:?}");
    for d in target {
        assert!(
            d == "marcher-scene" || !d.starts_with("marcher"),
            "the fuzz target depends on {d}"
        );
    }
}

/// The floor a source file (relative to `src/`) is on.
fn floor_of(file: &str) -> Option<usize> {
    FLOORS.iter().position(|(_, members)| {
        members.iter().any(|m| {
            if m.ends_with('/') {
                file.starts_with(m)
            } else {
                file == *m
            }
        })
    })
}

/// The floor of a top-level module of the program crate (`cli`, `view`),
/// `None` for the crates re-exported from below (`scene`, `render`, ...).
fn floor_of_module(module: &str) -> Option<usize> {
    floor_of(&format!("{module}.rs")).or_else(|| floor_of(&format!("{module}/")))
}

/// A file's code lines (comments left out), each numbered from 1, with a
/// construct that `opens` on one line read together with the lines after
/// it up to the one that `closes` it.
fn joined(
    text: &str,
    opens: impl Fn(&str) -> bool,
    closes: impl Fn(&str) -> bool,
) -> Vec<(usize, String)> {
    let mut lines: Vec<(usize, String)> = Vec::new();
    let mut open = false;
    for (n, line) in text.lines().enumerate() {
        let code = line.split("//").next().unwrap_or("");
        match lines.last_mut() {
            Some((_, so_far)) if open => so_far.push_str(code),
            _ => {
                lines.push((n + 1, code.to_string()));
                open = opens(code.trim_start());
            }
        }
        if open && closes(code) {
            open = false;
        }
    }
    lines
}

/// Every `crate::MODULE` a file's code names (comments left out), with the
/// line it is on, that lies on a floor above `floor`.
fn upward_names(text: &str, floor: usize) -> Vec<(usize, String)> {
    let mut found = Vec::new();
    // A `use` that rustfmt wraps over lines read as one line (at its first).
    let lines = joined(
        text,
        |code| code.starts_with("use ") || code.starts_with("pub use "),
        |code| code.contains(';'),
    );
    for (n, code) in &lines {
        let n = *n;
        let code = code.as_str();
        let mut rest = code;
        while let Some(i) = rest.find("crate::") {
            rest = &rest[i + "crate::".len()..];
            let module: String = rest
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            if floor_of_module(&module).is_some_and(|f| f < floor) {
                found.push((n, module));
            }
        }
        // `use crate::{a, b}`: each name in the braces.
        if let Some(i) = code.find("crate::{") {
            for module in code[i + "crate::{".len()..]
                .split(['}', ','])
                .map(|s| s.trim().split("::").next().unwrap_or(""))
            {
                if floor_of_module(module).is_some_and(|f| f < floor) {
                    found.push((n, module.to_string()));
                }
            }
        }
    }
    found
}

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

#[test]
fn no_module_of_the_program_names_one_on_a_floor_above_it() {
    let src = Path::new(ROOT).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut broken = Vec::new();
    for path in &files {
        let rel = path
            .strip_prefix(&src)
            .unwrap()
            .to_string_lossy()
            .replace('\\', "/");
        if rel == "lib.rs" {
            continue; // declares the modules; names none
        }
        let floor = floor_of(&rel).unwrap_or_else(|| {
            panic!("src/{rel} is on no floor: add it to FLOORS and docs/architecture.md")
        });
        let text = std::fs::read_to_string(path).unwrap();
        for (line, module) in upward_names(&text, floor) {
            broken.push(format!(
                "src/{rel}:{line} ({}) names crate::{module} ({})",
                FLOORS[floor].0,
                FLOORS[floor_of_module(&module).unwrap()].0
            ));
        }
    }
    assert!(
        broken.is_empty(),
        "imports up a floor:\n{}",
        broken.join("\n")
    );
}

/// The check itself finds what it is for: a job naming the command line,
/// in either form of `use`, and not a comment that mentions it.
#[test]
fn the_floor_check_finds_an_upward_import() {
    let jobs = floor_of("job.rs").unwrap();
    assert_eq!(
        upward_names("use crate::cli::RenderConfig;\n", jobs),
        [(1, "cli".to_string())]
    );
    assert_eq!(
        upward_names("use crate::{output, app::run};\n", jobs),
        [(1, "app".to_string())]
    );
    assert!(upward_names("// see crate::cli\nuse crate::output;\n", jobs).is_empty());
    assert!(upward_names("use crate::scene::Scene;\n", floor_of("error.rs").unwrap()).is_empty());
    assert_eq!(
        upward_names(
            "    crate::view::run(cfg)\n",
            floor_of("output.rs").unwrap()
        ),
        [(1, "view".to_string())]
    );
}

/// The scene crate builds without clap (the fuzz target and the GPU layer
/// take it so): every `clap` in its sources is in an attribute behind its
/// `clap` feature. (`cargo test` builds it with the program, which turns
/// the feature on, so only this sees a derive that forgot it.)
#[test]
fn the_scene_crate_names_clap_only_behind_its_feature() {
    let src = Path::new(ROOT).join("crates/scene/src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    let mut bare = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        // Attributes read whole, however rustfmt wrapped them.
        let pieces = joined(
            &text,
            |code| code.starts_with("#["),
            |code| code.trim_end().ends_with(']'),
        );
        for (line, piece) in pieces {
            if piece.contains("clap") && !piece.contains("feature = \"clap\"") {
                bare.push(format!("{}:{line}: {}", path.display(), piece.trim()));
            }
        }
    }
    assert!(
        bare.is_empty(),
        "clap outside the feature:\n{}",
        bare.join("\n")
    );
}
