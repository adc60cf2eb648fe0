//! GLSL to SPIR-V through shaderc, shared by `build.rs` (which compiles every
//! shipped shader so a GLSL error fails the build) and by the renderer's
//! run-time path (scene code generated at run time). Include files are looked
//! up in a table of (name, source) pairs, so the same resolver serves files on
//! disk at build time and sources embedded in the binary at run time.

/// One compile request: the file's name (for messages and relative includes),
/// its source, `#define`s, and whether to optimize (a compile made only to
/// find errors need not).
pub struct CompileRequest<'a> {
    pub name: &'a str,
    pub source: &'a str,
    pub defines: &'a [(&'a str, &'a str)],
    pub optimize: bool,
}

/// The stack a compile runs on. glslang recurses on the expression tree
/// (and a 2 MiB thread's stack overflowed on a long sum, ending the
/// process); the scene crate also bounds what a `Glsl` file may give it.
const COMPILE_STACK: usize = 64 << 20;

/// Compiles a compute shader. `includes` maps include names (relative to the
/// shader root, e.g. `inc/sdf.glsl`) to their sources. On failure the error is
/// shaderc's message, which names file and line. It runs on a thread of its
/// own with a deep stack.
pub fn compile_compute(
    req: &CompileRequest<'_>,
    includes: &(dyn Fn(&str) -> Option<String> + Sync),
) -> Result<Vec<u32>, String> {
    std::thread::scope(|s| {
        std::thread::Builder::new()
            .name("shader compile".into())
            .stack_size(COMPILE_STACK)
            .spawn_scoped(s, || compile_here(req, includes))
            .map_err(|e| format!("could not start a thread for the shader compiler: {e}"))?
            .join()
            .map_err(|_| "the shader compiler's thread panicked".to_string())?
    })
}

fn compile_here(
    req: &CompileRequest<'_>,
    includes: &(dyn Fn(&str) -> Option<String> + Sync),
) -> Result<Vec<u32>, String> {
    let compiler = compiler()?;
    let mut options = shaderc::CompileOptions::new()
        .map_err(|e| format!("could not create shaderc options: {e}"))?;
    options.set_target_env(
        shaderc::TargetEnv::Vulkan,
        shaderc::EnvVersion::Vulkan1_2 as u32,
    );
    options.set_source_language(shaderc::SourceLanguage::GLSL);
    options.set_optimization_level(if req.optimize {
        shaderc::OptimizationLevel::Performance
    } else {
        shaderc::OptimizationLevel::Zero
    });
    options.set_warnings_as_errors();
    for (k, v) in shared_defines() {
        options.add_macro_definition(&k, Some(&v));
    }
    for (k, v) in req.defines {
        options.add_macro_definition(k, Some(v));
    }
    options.set_include_callback(|requested, kind, requester, _depth| {
        let name = resolve_include(requested, kind, requester);
        match generated(&name).or_else(|| includes(&name)) {
            Some(content) => Ok(shaderc::ResolvedInclude {
                resolved_name: name,
                content,
            }),
            None => Err(format!(
                "include file `{requested}` not found (looked for `{name}`)"
            )),
        }
    });
    let artifact = compiler
        .compile_into_spirv(
            req.source,
            shaderc::ShaderKind::Compute,
            req.name,
            "main",
            Some(&options),
        )
        .map_err(|e| e.to_string())?;
    Ok(artifact.as_binary().to_vec())
}

/// What every compile is given defined: the limits, the binding numbers
/// and the tally's counter indices.
pub fn shared_defines() -> Vec<(String, String)> {
    crate::limits::shader_defines()
        .into_iter()
        .chain(crate::bindings::shader_defines())
        .map(|(k, v)| (k.to_string(), v))
        .chain(crate::blocks::tally_defines())
        .collect()
}

/// The generated includes: the per-pixel buffers' declarations and the
/// shared blocks', from their Rust definitions.
fn generated(name: &str) -> Option<String> {
    use crate::blocks;
    match name {
        crate::bindings::GLSL_INCLUDE => Some(crate::bindings::glsl_declarations()),
        blocks::GLSL_PARAMS => Some(blocks::glsl_params()),
        blocks::GLSL_TALLY => Some(blocks::glsl_tally()),
        blocks::GLSL_PUSH => Some(blocks::glsl_push()),
        _ => None,
    }
}

/// The process's one compiler. glslang sets itself up (its built-in
/// symbol tables, about 70 ms) whenever a compiler is created while no
/// other exists, so a compiler per compile would pay that every time.
/// shaderc's compiler may be used from several threads at once.
fn compiler() -> Result<&'static shaderc::Compiler, String> {
    static COMPILER: std::sync::OnceLock<Option<shaderc::Compiler>> = std::sync::OnceLock::new();
    COMPILER
        .get_or_init(|| shaderc::Compiler::new().ok())
        .as_ref()
        .ok_or_else(|| "could not start the shaderc compiler".to_string())
}

/// `#include "x"` is relative to the including file's folder; `#include <x>`
/// is relative to the shader root.
fn resolve_include(requested: &str, kind: shaderc::IncludeType, requester: &str) -> String {
    match kind {
        shaderc::IncludeType::Standard => requested.to_string(),
        shaderc::IncludeType::Relative => {
            let dir = match requester.rfind('/') {
                Some(i) => &requester[..=i],
                None => "",
            };
            normalize(&format!("{dir}{requested}"))
        }
    }
}

/// Folds `a/../b` and `./` so that names match the include table's keys.
fn normalize(path: &str) -> String {
    let mut parts: Vec<&str> = Vec::new();
    for part in path.split('/') {
        match part {
            "" | "." => {}
            ".." => {
                parts.pop();
            }
            p => parts.push(p),
        }
    }
    parts.join("/")
}
