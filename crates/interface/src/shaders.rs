//! Shader code: the SPIR-V compiled by `build.rs`, and the run-time compile
//! path over the same sources (embedded in the binary) for generated code.

mod table {
    include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
}

use crate::shader_compile::{compile_compute, CompileRequest};

/// Source of a file under `shaders/`, e.g. `inc/sdf.glsl`.
pub fn source(name: &str) -> Option<&'static str> {
    table::SOURCES
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, s)| *s)
}

/// The build-time SPIR-V of a shipped shader, e.g. `primary.comp`.
pub fn precompiled(name: &str) -> Option<Vec<u32>> {
    let bytes = table::PRECOMPILED.iter().find(|(n, _)| *n == name)?.1;
    // `build.rs` wrote the words little-endian.
    Some(
        bytes
            .chunks_exact(4)
            .map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]))
            .collect(),
    )
}

/// Compiles GLSL at run time. `source` may include any shipped file; extra
/// files (generated code, a user's GLSL) are looked up in `extra` first.
pub fn compile(
    name: &str,
    source_text: &str,
    extra: &[(String, String)],
    defines: &[(&str, &str)],
) -> Result<Vec<u32>, String> {
    let lookup = |include: &str| {
        extra
            .iter()
            .find(|(n, _)| n == include)
            .map(|(_, s)| s.clone())
            .or_else(|| source(include).map(str::to_string))
    };
    compile_compute(
        &CompileRequest {
            name,
            source: source_text,
            defines,
            optimize: true,
        },
        &lookup,
    )
}
