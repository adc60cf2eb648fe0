//! The passes of a frame, declared once in `PASSES` (name, shader, the
//! effect that enables it, the bindings it reads and writes), which passes
//! a scene needs, and their shaders compiled for it. The renderer sizes the
//! per-pixel buffers from the table, dispatches and times the passes in its
//! order; the profiler and the sweep report them by its names.

use anyhow::Result;

use super::bindings::Binding;
use crate::scene::types::EffectKind;
use crate::scene::Scene;

/// One pass of a frame.
#[derive(Clone, Copy, Debug)]
pub struct Pass {
    /// Its name in timings, labels and tables.
    pub name: &'static str,
    /// Its compute shader under `shaders/`.
    pub shader: &'static str,
    /// The effect that calls for it; `None` for the passes every frame has.
    pub effect: Option<EffectKind>,
    pub reads: &'static [Binding],
    pub writes: &'static [Binding],
}

/// Every pass, in dispatch order. Every pass also reads the uniform block
/// and adds to the evaluation counts where a renderer is instrumented.
pub const PASSES: &[Pass] = &[
    Pass {
        name: "primary",
        shader: "primary.comp",
        effect: None,
        reads: &[],
        writes: &[Binding::GBuffer, Binding::Depth],
    },
    Pass {
        name: "shadow",
        shader: "shadow.comp",
        effect: Some(EffectKind::Shadows),
        reads: &[Binding::GBuffer],
        writes: &[Binding::Visibility, Binding::Visibility2],
    },
    Pass {
        name: "ao",
        shader: "ao.comp",
        effect: Some(EffectKind::AmbientOcclusion),
        reads: &[Binding::GBuffer],
        writes: &[Binding::Occlusion],
    },
    Pass {
        name: "reflect",
        shader: "reflect.comp",
        effect: Some(EffectKind::Reflections),
        reads: &[Binding::GBuffer],
        writes: &[Binding::Reflected],
    },
    Pass {
        name: "composite",
        shader: "composite.comp",
        effect: None,
        reads: &[
            Binding::GBuffer,
            Binding::Visibility,
            Binding::Visibility2,
            Binding::Occlusion,
            Binding::Reflected,
        ],
        writes: &[Binding::Accum, Binding::Output],
    },
];

/// The pass of a name.
pub fn pass(name: &str) -> Option<&'static Pass> {
    PASSES.iter().find(|p| p.name == name)
}

/// One pass's SPIR-V.
#[derive(Clone, Debug)]
pub struct PassShader {
    pub name: &'static str,
    pub spirv: Vec<u32>,
}

/// The passes a scene needs, in dispatch order: the primary march and the
/// composite always, the others only for the effects the scene lists.
pub fn pass_names(scene: &Scene) -> Vec<&'static str> {
    PASSES
        .iter()
        .filter(|p| p.effect.is_none_or(|e| scene.has_effect(e)))
        .map(|p| p.name)
        .collect()
}

/// Compiles every pass the scene needs, in parallel (shaderc takes a tenth
/// of a second or so for each).
pub fn compile(scene: &Scene, instrumented: bool) -> Result<Vec<PassShader>> {
    let defines: &[(&str, &str)] = if instrumented {
        &[("COUNT_EVALS", "1"), ("WRITE_DEPTH", "1")]
    } else {
        &[]
    };
    let names = pass_names(scene);
    let results: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = names
            .iter()
            .map(|name| {
                s.spawn(move || {
                    scene
                        .compile(pass(name).expect("a pass of the table").shader, defines)
                        .map(|spirv| PassShader { name, spirv })
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("a shader compile thread panicked"))
            .collect()
    });
    results
        .into_iter()
        .map(|r| {
            r.map_err(|e| {
                let what = format!("compiling the shaders for {}: {e}", scene.path.display());
                if e.in_user_file {
                    crate::error::bad_input(what)
                } else {
                    anyhow::anyhow!(what)
                }
            })
        })
        .collect()
}
