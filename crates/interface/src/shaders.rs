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

/// How long a run-time compile may take, unless `MARCHER_COMPILE_TIMEOUT`
/// (seconds) says otherwise: far beyond the largest scene the limits let
/// through (1000 distinct spheres: 19 s on lavapipe's 2 cores), short of
/// looking like a hang.
const DEFAULT_COMPILE_TIMEOUT_S: f64 = 300.0;

/// The compile timeout, or what is wrong with `MARCHER_COMPILE_TIMEOUT`.
pub fn compile_timeout() -> Result<std::time::Duration, String> {
    let Some(raw) = std::env::var_os("MARCHER_COMPILE_TIMEOUT") else {
        return Ok(std::time::Duration::from_secs_f64(
            DEFAULT_COMPILE_TIMEOUT_S,
        ));
    };
    let text = raw.to_string_lossy();
    match text.trim().parse::<f64>() {
        Ok(s) if s.is_finite() && (0.1..=86_400.0).contains(&s) => {
            Ok(std::time::Duration::from_secs_f64(s))
        }
        _ => Err(format!(
            "MARCHER_COMPILE_TIMEOUT={}: give the seconds a shader compile may take, from 0.1 to \
             86400",
            text.escape_debug()
        )),
    }
}

/// Compiles GLSL at run time, on a thread of its own, giving up after the
/// compile timeout with a message (the compiler cannot be stopped: its
/// thread is left to finish and its answer dropped). `source` may include
/// any shipped file; extra files (generated code, a user's GLSL) are looked
/// up in `extra` first.
pub fn compile(
    name: &str,
    source_text: &str,
    extra: &[(String, String)],
    defines: &[(&str, &str)],
) -> Result<Vec<u32>, String> {
    let owned = (
        name.to_string(),
        source_text.to_string(),
        extra.to_vec(),
        defines
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect::<Vec<_>>(),
    );
    let compiled = within_compile_timeout(move || {
        let (name, source, extra, defines) = owned;
        let defines: Vec<(&str, &str)> = defines
            .iter()
            .map(|(k, v)| (k.as_str(), v.as_str()))
            .collect();
        compile_now(&name, &source, &extra, &defines)
    });
    match compiled {
        Ok(result) => result,
        Err(NoAnswer::Late(seconds)) => Err(format!(
            "compiling `{name}` took more than {seconds} s (MARCHER_COMPILE_TIMEOUT sets the most \
             a compile may take): the scene's code is too large to compile in time; fewer \
             distinct shapes compile faster (copies of one shape compile as one loop)"
        )),
        Err(NoAnswer::Other(message)) => Err(message),
    }
}

/// Why work bounded by the compile timeout gave no answer: past the
/// timeout (its seconds), or another reason (said).
pub enum NoAnswer {
    Late(f64),
    Other(String),
}

/// Runs `work` (a compile) on a thread of its own and waits for it at most
/// the compile timeout. The compiler cannot be stopped: past the timeout
/// its thread is left to finish and its answer dropped.
pub fn within_compile_timeout<T: Send + 'static>(
    work: impl FnOnce() -> T + Send + 'static,
) -> Result<T, NoAnswer> {
    let timeout = compile_timeout().map_err(NoAnswer::Other)?;
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::Builder::new()
        .name("shader compile".into())
        .spawn(move || {
            let _ = tx.send(work());
        })
        .map_err(|e| {
            NoAnswer::Other(format!(
                "could not start a thread for the shader compiler: {e}"
            ))
        })?;
    rx.recv_timeout(timeout).map_err(|e| match e {
        std::sync::mpsc::RecvTimeoutError::Timeout => NoAnswer::Late(timeout.as_secs_f64()),
        std::sync::mpsc::RecvTimeoutError::Disconnected => {
            NoAnswer::Other("the shader compiler stopped without an answer".into())
        }
    })
}

fn compile_now(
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
