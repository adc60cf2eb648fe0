//! Which passes a scene needs, and their shaders compiled for it.

use anyhow::Result;

use crate::scene::types::EffectKind;
use crate::scene::Scene;

/// One pass's SPIR-V.
#[derive(Clone, Debug)]
pub struct PassShader {
    pub name: &'static str,
    pub spirv: Vec<u32>,
}

/// The passes a scene needs, in dispatch order: the primary march and the
/// composite always, the others only for the effects the scene lists.
pub fn pass_names(scene: &Scene) -> Vec<&'static str> {
    let mut v = vec!["primary"];
    if scene.has_effect(EffectKind::Shadows) {
        v.push("shadow");
    }
    if scene.has_effect(EffectKind::AmbientOcclusion) {
        v.push("ao");
    }
    if scene.has_effect(EffectKind::Reflections) {
        v.push("reflect");
    }
    v.push("composite");
    v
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
                        .compile(&format!("{name}.comp"), defines)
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
