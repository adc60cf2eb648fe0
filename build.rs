//! Compiles every shipped compute shader under `shaders/` to SPIR-V, so a GLSL
//! error fails `cargo build` with shaderc's message, and writes a table of all
//! shader sources for the run-time compile path.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use glslang_link as _;

#[path = "src/shader_compile.rs"]
mod shader_compile;

fn main() {
    let root = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap()).join("shaders");
    let out = PathBuf::from(std::env::var("OUT_DIR").unwrap());
    println!("cargo:rerun-if-changed=shaders");

    let mut files = Vec::new();
    collect(&root, &root, &mut files);
    files.sort();
    for (name, _) in &files {
        println!("cargo:rerun-if-changed=shaders/{name}");
    }

    let lookup = |name: &str| {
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
        let req = shader_compile::CompileRequest {
            name,
            source: &source,
            defines: &[],
        };
        match shader_compile::compile_compute(&req, &lookup) {
            Ok(words) => {
                let spv = out.join(format!("{}.spv", name.replace('/', "_")));
                let bytes: Vec<u8> = words.iter().flat_map(|w| w.to_le_bytes()).collect();
                std::fs::write(&spv, bytes).unwrap();
                writeln!(
                    spirv,
                    "    ({name:?}, include_bytes!({:?})),",
                    spv.display()
                )
                .unwrap();
            }
            Err(message) => {
                // cargo shows a failing build script's stderr in full.
                eprintln!("error: shader `shaders/{name}` failed to compile:\n{message}");
                failed = true;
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
