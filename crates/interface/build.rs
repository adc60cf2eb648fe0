//! Compiles every shipped compute shader under `shaders/` to SPIR-V, so a GLSL
//! error fails `cargo build` with shaderc's message, and writes a table of all
//! shader sources for the run-time compile path.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glslang_link as _;

#[path = "src/shader_compile.rs"]
mod shader_compile;
// The limits the shaders size arrays by (`shader_compile` defines them).
#[allow(dead_code)]
#[path = "src/limits.rs"]
mod limits;
// And the frame's binding numbers and shared blocks, whose declarations
// it generates.
#[allow(dead_code)]
#[path = "src/bindings.rs"]
mod bindings;
#[allow(dead_code)]
#[path = "src/blocks.rs"]
mod blocks;
#[allow(dead_code)]
#[path = "src/layout.rs"]
mod layout;

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap()).join("shaders");
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    println!("cargo:rerun-if-changed=shaders");
    println!("cargo:rerun-if-changed=src/limits.rs");
    println!("cargo:rerun-if-changed=src/bindings.rs");
    println!("cargo:rerun-if-changed=src/blocks.rs");
    println!("cargo:rerun-if-changed=src/layout.rs");
    println!("cargo:rerun-if-changed=src/shader_compile.rs");

    let mut files = Vec::new();
    collect(&root, &root, &mut files);
    files.sort();
    for (name, _) in &files {
        println!("cargo:rerun-if-changed=shaders/{name}");
    }

    // Shaders that include the generated `scene.glsl` are compiled against
    // a stand-in, once per set of effect switches, so every branch of the
    // shared code is checked.
    let lookup = |name: &str| {
        let name = if name == "scene.glsl" {
            "build_scene.glsl"
        } else {
            name
        };
        files
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, p)| std::fs::read_to_string(p).unwrap())
    };
    let mut table = String::from("/// Every file under `shaders/`: (name, source).\npub const SOURCES: &[(&str, &str)] = &[\n");
    let mut spirv = String::from("/// Every shipped compute shader, compiled at build time: (name, SPIR-V bytes).\npub const PRECOMPILED: &[(&str, &[u8])] = &[\n");
    let mut failed = false;
    for (name, path) in &files {
        writeln!(table, "    ({name:?}, include_str!({:?})),", path.display()).unwrap();
        if !name.ends_with(".comp") {
            continue;
        }
        let source = std::fs::read_to_string(path).unwrap();
        let variants: &[(&str, &[(&str, &str)])] = if source.contains("<scene.glsl>") {
            VARIANTS
        } else {
            &[("", &[])]
        };
        for (variant, defines) in variants {
            let req = shader_compile::CompileRequest {
                name,
                source: &source,
                defines,
                optimize: true,
            };
            let key = format!("{name}{variant}");
            match shader_compile::compile_compute(&req, &lookup) {
                Ok(words) => {
                    let file = format!("{}.spv", key.replace(['/', '[', ']'], "_"));
                    let spv = out.join(file);
                    let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
                    std::fs::write(&spv, bytes).unwrap();
                    let line = format!("    ({key:?}, include_bytes!({:?})),", spv.display());
                    writeln!(spirv, "{line}").unwrap();
                }
                Err(message) => {
                    // cargo shows a failing build script's stderr in full.
                    eprintln!("error: shader `shaders/{key}` failed to compile:\n{message}");
                    failed = true;
                }
            }
        }
    }
    table.push_str("];\n");
    spirv.push_str("];\n");
    if failed {
        std::process::exit(1);
    }
    std::fs::write(out.join("shaders.rs"), table + &spirv).unwrap();
}

/// Effect switches the scene-dependent shaders are compiled with: the
/// stand-in's defaults, everything off, and everything on; each debug view
/// and the naive march in one of them.
const VARIANTS: &[(&str, &[(&str, &str)])] = &[
    ("", &[]),
    (
        "[off]",
        &[
            ("SHADOW_MODE", "0"),
            ("GLOW", "0"),
            ("ATTENUATION", "0"),
            ("FOG", "0"),
            ("NORMAL_METHOD", "0"),
            ("LIGHT_COUNT", "0"),
            ("ROBUST", "0"),
            ("DEBUG_VIEW", "3"),
        ],
    ),
    (
        "[on]",
        &[
            ("SHADOW_MODE", "3"),
            ("REFLECTION_BOUNCES", "2"),
            ("AO_SAMPLES", "5"),
            ("AA_SAMPLES", "4"),
            ("NORMAL_METHOD", "1"),
            ("LIGHT_COUNT", "8"),
            ("BOUNDS_COUNT", "4"),
            ("DEBUG_VIEW", "1"),
        ],
    ),
    (
        "[hard]",
        &[
            ("SHADOW_MODE", "1"),
            ("DEBUG_VIEW", "2"),
            ("BOUNDS_COUNT", "1"),
        ],
    ),
    (
        "[count]",
        &[
            ("COUNT_EVALS", "1"),
            ("WRITE_DEPTH", "1"),
            ("DEBUG_VIEW", "4"),
        ],
    ),
];

fn collect(root: &Path, dir: &Path, out: &mut Vec<(String, PathBuf)>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            collect(root, &path, out);
        } else if matches!(
            path.extension().and_then(|e| e.to_str()),
            Some("comp" | "glsl")
        ) {
            let name = path
                .strip_prefix(root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            out.push((name, path));
        }
    }
}
