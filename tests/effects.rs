//! Only the effects a scene calls for: an effect the scene does not list
//! is not in its SPIR-V and costs no distance evaluations, and settings
//! that change no code are uniforms that change the picture without a
//! recompile.

mod common;

use marcher::render::{RenderDesc, Renderer};
use marcher::scene::Scene;

/// The SPIR-V opcode of OpLoopMerge: one per loop the shader kept.
const OP_LOOP_MERGE: u32 = 246;

fn loops(spirv: &[u32]) -> usize {
    // Instructions start after the 5-word header; each starts with
    // (word count << 16) | opcode.
    let mut i = 5;
    let mut n = 0;
    while i < spirv.len() {
        let (count, op) = ((spirv[i] >> 16) as usize, spirv[i] & 0xffff);
        if op == OP_LOOP_MERGE {
            n += 1;
        }
        i += count.max(1);
    }
    n
}

/// Each pass the scene dispatches, with its SPIR-V.
fn passes(scene: &Scene) -> Vec<(&'static str, Vec<u32>)> {
    RenderDesc::for_scene(scene, 8, 8)
        .unwrap()
        .passes
        .into_iter()
        .map(|p| (p.name, p.spirv))
        .collect()
}

fn total_words(p: &[(&'static str, Vec<u32>)]) -> usize {
    p.iter().map(|(_, s)| s.len()).sum()
}

fn gallery(name: &str) -> Scene {
    Scene::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenes/{name}.ron")),
    )
    .unwrap()
}

#[test]
fn a_scene_without_shadows_has_no_shadow_march() {
    let with = Scene::seed();
    assert!(with.has_effect("Shadows"));
    let without = with.without_effect("Shadows");
    let (a, b) = (passes(&with), passes(&without));
    let names = |p: &[(&'static str, Vec<u32>)]| p.iter().map(|(n, _)| *n).collect::<Vec<&str>>();
    assert_eq!(names(&a), ["primary", "shadow", "composite"]);
    assert_eq!(names(&b), ["primary", "composite"]);
    // The shadow march lives in the shadow pass: a loop bounded by a
    // uniform (no optimiser can unroll it away) around an inlined copy of
    // the sponge's own loop, inside the loop over lights. The other passes
    // have the same loops either way: no shadow march hides in them.
    assert!(loops(&a[1].1) >= 2);
    assert_eq!(loops(&a[0].1), loops(&b[0].1));
    assert_eq!(loops(&a[2].1), loops(&b[1].1));
    // The primary pass is the very same code.
    assert_eq!(a[0].1, b[0].1);
}

#[test]
fn every_listed_effect_is_code_and_every_unlisted_one_is_not() {
    for (scene, effect) in [
        ("seed", "Glow"),
        ("seed", "Attenuation"),
        ("mirrors", "Reflections"),
        ("csg", "AmbientOcclusion"),
        ("csg", "AntiAliasing"),
        ("csg", "Shadows"),
    ] {
        let with = gallery(scene);
        assert!(with.has_effect(effect), "{scene} lists no {effect}");
        let without = with.without_effect(effect);
        let (a, b) = (passes(&with), passes(&without));
        assert!(
            total_words(&a) > total_words(&b),
            "{scene}: removing {effect} left the SPIR-V as large"
        );
        assert_ne!(with.generate().source, without.generate().source);
    }
}

#[test]
fn an_unlisted_effect_costs_no_evaluations() {
    let device = common::device();
    let (w, h) = (96, 54);
    let evals = |scene: &Scene| -> u64 {
        let desc = RenderDesc::for_scene_with(scene, w, h, true).unwrap();
        let mut r = Renderer::new(&device, &desc).unwrap();
        let f = r.frame(&scene.params(1.0, w, h)).unwrap();
        f.evals.unwrap().iter().map(|&e| u64::from(e)).sum()
    };
    let with = evals(&Scene::seed());
    let without = evals(&Scene::seed().without_effect("Shadows"));
    // Shadow rays march toward the light from every lit pixel: a large
    // share of the frame's work, and all of it gone without the effect.
    assert!(
        without as f64 <= 0.85 * with as f64,
        "evaluations with shadows {with}, without {without}"
    );
    common::assert_no_validation_errors(&device);
}

#[test]
fn uniform_settings_change_the_picture_without_new_code() {
    let base = Scene::seed();
    let mut brighter = base.clone();
    brighter.file.lighting.ambient = 0.6;
    brighter.file.lighting.specular = 0.9;
    for e in &mut brighter.file.effects {
        if let marcher::scene::types::Effect::Glow {
            intensity, color, ..
        } = e
        {
            *intensity = 2.0;
            *color = [0.2, 1.0, 0.3];
        }
    }
    // The same code...
    assert_eq!(base.generate().source, brighter.generate().source);
    // ...drawn by the same pipeline, with only the uniforms changed.
    let device = common::device();
    let desc = RenderDesc::for_scene(&base, 64, 36).unwrap();
    let mut r = Renderer::new(&device, &desc).unwrap();
    let a = r.frame(&base.params(1.0, 64, 36)).unwrap();
    let b = r.frame(&brighter.params(1.0, 64, 36)).unwrap();
    let changed = a
        .rgba
        .chunks(4)
        .zip(b.rgba.chunks(4))
        .filter(|(x, y)| x != y)
        .count();
    assert!(changed > 64 * 36 / 2, "only {changed} pixels changed");
    common::assert_no_validation_errors(&device);
}
