//! The passes of a frame, declared once in `PASSES` (name, shader, the
//! effect that enables it, the bindings it reads and writes), which passes
//! a scene needs, and their shaders compiled for it. The renderer sizes the
//! per-pixel buffers from the table, dispatches and times the passes in its
//! order; the profiler and the sweep report them by its names.

use anyhow::Result;

use marcher_interface::bindings::Binding;
use marcher_scene::types::EffectKind;
use marcher_scene::Scene;

/// One pass of a frame.
#[derive(Clone, Copy, Debug)]
pub struct Pass {
    /// Its name in timings, labels and tables.
    pub name: &'static str,
    /// Its compute shader under `shaders/`.
    pub shader: &'static str,
    /// What calls for it.
    pub needs: Needs,
    pub reads: &'static [Binding],
    pub writes: &'static [Binding],
    /// The workgroup tiles it is dispatched over.
    pub tiles: Tiles,
    /// Which of its tiles run its variant instead: the pass built for
    /// tiles whose rays the host found pass every box (`SEES_BOXES` 0),
    /// without the box regions' ray tests, which would find nothing there,
    /// and without the members within boxes whose distance the scene's
    /// code may leave out there (`regions::left_out_of_half_space_tiles`).
    pub variant: Option<Variant>,
    /// Whether it marches rays (camera, shadow, reflected): the passes a
    /// marching method changes. The others (the background, occlusion's
    /// few taps, lighting) do the same work a pixel under any method.
    pub marches: bool,
    /// Whether it marches the shadow rays where the scene has shadows (the
    /// composite: a pass of their own, writing each light's visibility for
    /// the composite to read, made the seed's frame about a third longer
    /// on lavapipe, for the same rays).
    pub marches_shadows: bool,
}

impl Pass {
    /// Whether it marches rays in this scene's frames.
    pub fn marches_in(&self, scene: &Scene) -> bool {
        self.marches || (self.marches_shadows && scene.has_effect(EffectKind::Shadows))
    }

    /// The tiles its variant serves in this scene's frames: where it
    /// marches the shadow rays, only those whose shadow rays also keep
    /// clear of every box.
    pub fn variant_in(&self, scene: &Scene) -> Option<Variant> {
        match self.variant {
            Some(_) if self.marches_shadows && scene.has_effect(EffectKind::Shadows) => {
                Some(Variant::ShadowRaysPassBoxes)
            }
            v => v,
        }
    }
}

/// Which tiles a pass's variant runs on (`render::tiles`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// Those whose camera rays come near no box (only the half-spaces).
    CameraRaysPassBoxes,
    /// Those, where also every shadow ray toward every light keeps clear
    /// of every box.
    ShadowRaysPassBoxes,
}

/// Which of a frame's workgroup tiles a pass runs on (`render::tiles`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tiles {
    /// Those some camera ray of which can come near the scene's regions:
    /// every tile where the scene has none (plain sphere tracing).
    Marched,
    /// The others, whose pixels are all misses with no glow.
    Empty,
    /// All of them.
    All,
}

/// What makes a frame dispatch a pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Needs {
    /// Every frame.
    Always,
    /// A scene that lists the effect.
    Effect(EffectKind),
    /// A render that writes passes for compositing (`--aov`).
    Aov,
    /// A scene whose rays are cut to its regions (`scene::bounds`), so
    /// that some tiles may meet none, and no debug view, which would draw
    /// their pixels otherwise.
    Regions,
}

impl Needs {
    fn met_by(self, scene: &Scene) -> bool {
        match self {
            Needs::Always => true,
            Needs::Effect(e) => scene.has_effect(e),
            Needs::Aov => scene.file.aov,
            Needs::Regions => region_count(scene) > 0,
        }
    }
}

/// Every pass, in dispatch order. Every pass also reads the uniform block
/// and adds to the evaluation counts where a renderer is instrumented.
pub const PASSES: &[Pass] = &[
    Pass {
        name: "background",
        shader: "background.comp",
        needs: Needs::Regions,
        reads: &[],
        writes: &[
            Binding::GBuffer,
            Binding::Depth,
            Binding::Accum,
            Binding::Output,
        ],
        tiles: Tiles::Empty,
        variant: None,
        marches: false,
        marches_shadows: false,
    },
    Pass {
        name: "primary",
        shader: "primary.comp",
        needs: Needs::Always,
        reads: &[],
        writes: &[Binding::GBuffer, Binding::Depth],
        tiles: Tiles::Marched,
        variant: Some(Variant::CameraRaysPassBoxes),
        marches: true,
        marches_shadows: false,
    },
    Pass {
        name: "ao",
        shader: "ao.comp",
        needs: Needs::Effect(EffectKind::AmbientOcclusion),
        reads: &[Binding::GBuffer],
        writes: &[Binding::Occlusion],
        tiles: Tiles::Marched,
        variant: None,
        marches: false,
        marches_shadows: false,
    },
    Pass {
        name: "reflect",
        shader: "reflect.comp",
        needs: Needs::Effect(EffectKind::Reflections),
        reads: &[Binding::GBuffer],
        writes: &[Binding::Reflected],
        tiles: Tiles::Marched,
        variant: None,
        marches: true,
        marches_shadows: false,
    },
    Pass {
        name: "composite",
        shader: "composite.comp",
        needs: Needs::Always,
        reads: &[Binding::GBuffer, Binding::Occlusion, Binding::Reflected],
        writes: &[Binding::Accum, Binding::Output],
        tiles: Tiles::Marched,
        variant: Some(Variant::CameraRaysPassBoxes),
        marches: false,
        marches_shadows: true,
    },
    Pass {
        name: "aov",
        shader: "aov.comp",
        needs: Needs::Aov,
        reads: &[Binding::GBuffer],
        writes: &[Binding::Albedo, Binding::Geometry],
        tiles: Tiles::All,
        variant: None,
        marches: false,
        marches_shadows: false,
    },
];

/// How many regions the scene's rays are cut to, where its tiles are
/// sorted by them: 0 for plain sphere tracing, and under a debug view.
pub fn region_count(scene: &Scene) -> u32 {
    if scene.file.debug.is_some() {
        return 0;
    }
    marcher_scene::regions::marched_regions(&scene.file).map_or(0, |r| r.len() as u32)
}

/// What sorting a scene's frames' tiles takes.
pub fn sorting(scene: &Scene) -> super::tiles::Sorting {
    use marcher_scene::types::{Effect, Shadows};
    let shadows = scene.file.effects.iter().find_map(|e| match e {
        Effect::Shadows(s) => Some(*s),
        _ => None,
    });
    // Through a lens, a pixel's rays leave from across the aperture, not
    // the eye the host sorts tiles from: every tile is marched.
    if scene.has_effect(marcher_scene::types::EffectKind::DepthOfField) {
        return super::tiles::Sorting::default();
    }
    super::tiles::Sorting {
        regions: region_count(scene),
        shadow_lights: shadows.map_or(0, |_| scene.file.lights.len() as u32),
        soft_shadows: matches!(
            shadows,
            Some(Shadows::Soft { .. } | Shadows::Improved { .. })
        ),
    }
}

/// The pass of a name.
pub fn pass(name: &str) -> Option<&'static Pass> {
    PASSES.iter().find(|p| p.name == name)
}

/// One pass's SPIR-V, and its variant's where the scene has one.
#[derive(Clone, Debug)]
pub struct PassShader {
    pub name: &'static str,
    pub spirv: Vec<u32>,
    /// The variant's SPIR-V, and the tiles it serves in this scene.
    pub variant: Option<(Vec<u32>, Variant)>,
}

/// Whether a scene's passes have their variants: where its tiles are
/// sorted and it has both boxes and half-spaces, so that a tile may see a
/// half-space and no box.
fn has_variants(scene: &Scene) -> bool {
    use marcher_scene::regions::Region;
    scene.file.debug.is_none()
        && marcher_scene::regions::marched_regions(&scene.file).is_some_and(|r| {
            r.iter().any(|r| matches!(r, Region::Box { .. }))
                && r.iter().any(|r| matches!(r, Region::HalfSpace { .. }))
        })
}

/// The passes a scene needs, in dispatch order: the primary march and the
/// composite always, the others only for the effects the scene lists (and
/// the compositing passes' where a render asks for them).
pub fn pass_names(scene: &Scene) -> Vec<&'static str> {
    PASSES
        .iter()
        .filter(|p| p.needs.met_by(scene))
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
    let variants = has_variants(scene);
    let leaves_members_out =
        !marcher_scene::regions::left_out_of_half_space_tiles(&scene.file).is_empty();
    let results: Vec<_> = std::thread::scope(|s| {
        let handles: Vec<_> = names
            .iter()
            .map(|name| {
                s.spawn(move || {
                    let def = pass(name).expect("a pass of the table");
                    let start = std::time::Instant::now();
                    let spirv = scene.compile(def.shader, defines)?;
                    log::debug!(
                        "compiled `{name}` to SPIR-V in {:.0} ms ({} words)",
                        start.elapsed().as_secs_f64() * 1e3,
                        spirv.len()
                    );
                    // A pass that marches leaves out the boxes' ray tests,
                    // one that does not only the members left out.
                    let variant = match def.variant_in(scene) {
                        Some(tiles)
                            if variants && (def.marches_in(scene) || leaves_members_out) =>
                        {
                            let mut d = defines.to_vec();
                            d.push(("SEES_BOXES", "0"));
                            Some((scene.compile(def.shader, &d)?, tiles))
                        }
                        _ => None,
                    };
                    Ok::<_, marcher_scene::CompileError>(PassShader {
                        name,
                        spirv,
                        variant,
                    })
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
            // Still a `CompileError`, so the program can tell the user's
            // mistake (`in_user_file`) from its own.
            r.map_err(|e| {
                anyhow::Error::new(marcher_scene::CompileError {
                    message: format!("compiling the shaders for {}: {e}", scene.path.display()),
                    in_user_file: e.in_user_file,
                })
            })
        })
        .collect()
}
