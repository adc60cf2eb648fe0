//! Structural checks on the seed scene that a black, blank or wrong image
//! cannot pass. Places are found by projecting world points with the
//! scene's own camera, not by pixel coordinates copied from a render.

use crate::common;
use marcher::render::FromScene;

use common::{luminance, mean_rgb, rgb};
use glam::Vec3;
use marcher::render::Params;
use marcher::scene::types::EffectKind;
use marcher::scene::Scene;

const W: u32 = 320;
const H: u32 = 180;
const T: f32 = 1.0;

#[test]
fn sky_is_dark() {
    let device = common::device();
    let frame = common::render(&device, &Scene::seed(), W, H, T);
    // The camera looks down at the scene; the top tenth of the image is sky.
    let mut max = 0.0f32;
    for y in 0..H / 10 {
        for x in 0..W {
            max = max.max(rgb(&frame, x, y).into_iter().fold(0.0, f32::max));
        }
    }
    assert!(max < 8.0, "sky pixel as bright as {max}");
    // ...and not because the image is black: the bottom tenth is lit ground.
    let mut sum = 0.0;
    for y in H - H / 10..H {
        for x in 0..W {
            sum += luminance(rgb(&frame, x, y));
        }
    }
    let ground = sum / (W * (H / 10)) as f32;
    assert!(ground > 60.0, "the ground below is dark too ({ground:.0})");
}

#[test]
fn sponges_are_red_dominant() {
    let device = common::device();
    let scene = Scene::seed();
    let frame = common::render(&device, &scene, W, H, T);
    let view = scene.view(T);
    for x in [-6.0, 0.0, 6.0] {
        let (px, py) = view.project(glam::DVec3::new(x, 0.0, 0.0), W, H).unwrap();
        let [r, g, b] = mean_rgb(&frame, px, py, 2);
        assert!(
            r > 100.0 && r > 2.0 * b && r > 4.0 * g,
            "sponge at x = {x} (pixel {px:.0},{py:.0}) is not red-dominant: {r:.0},{g:.0},{b:.0}"
        );
    }
}

/// Where the ray from the light through `p` meets the ground plane.
fn shadow_on_ground(light: Vec3, p: Vec3) -> Vec3 {
    let ground = -3.0;
    let s = (light.y - ground) / (light.y - p.y);
    light + (p - light) * s
}

#[test]
fn ground_is_lit_and_the_shadow_is_darker() {
    let device = common::device();
    let scene = Scene::seed();
    let frame = common::render(&device, &scene, W, H, T);
    let view = scene.view(T);
    // The block's light is relative to the eye (the march is camera-relative).
    let params = Params::from_scene(&scene, T);
    let light = Vec3::from(params.lights[0].position) + Vec3::from(params.anchor);
    let shadow = shadow_on_ground(light, Vec3::ZERO);
    // Three units toward the camera from the shadow's centre, clear of
    // every sponge's shadow.
    let lit = shadow + Vec3::new(0.0, 0.0, 3.0);
    let (sx, sy) = view.project(shadow.as_dvec3(), W, H).unwrap();
    let (lx, ly) = view.project(lit.as_dvec3(), W, H).unwrap();
    let dark = luminance(mean_rgb(&frame, sx, sy, 1));
    let bright = luminance(mean_rgb(&frame, lx, ly, 1));
    assert!(
        bright > 90.0,
        "lit ground at ({lx:.0},{ly:.0}) is only {bright:.0}"
    );
    assert!(
        dark < 0.5 * bright,
        "the shadow at ({sx:.0},{sy:.0}) ({dark:.0}) is not clearly darker than lit ground ({bright:.0})"
    );

    // The same place without shadows is lit: the darkness is the shadow's.
    let unshadowed = Scene::seed().without_effect(EffectKind::Shadows);
    let frame = common::render(&device, &unshadowed, W, H, T);
    let without = luminance(mean_rgb(&frame, sx, sy, 1));
    assert!(
        without > 2.0 * dark,
        "turning shadows off left {without:.0} (was {dark:.0})"
    );
}

#[test]
fn glow_makes_pixels_beside_a_sponge_pinker_and_leaves_the_rest() {
    let device = common::device();
    let with = common::render(&device, &Scene::seed(), W, H, T);
    let scene = Scene::seed().without_effect(EffectKind::Glow);
    let without = common::render(&device, &scene, W, H, T);

    let red = |x: u32, y: u32| {
        let [r, g, b] = rgb(&without, x, y);
        r > 40.0 && r > 2.0 * (g + b)
    };
    // Pixels within 2 of a sponge pixel but not on a sponge in either image.
    let (mut beside, mut beside_gain, mut far, mut far_change) = (0, 0.0, 0, 0.0f32);
    for y in 2..H - 2 {
        for x in 2..W - 2 {
            if red(x, y) {
                continue;
            }
            let near = (y - 2..=y + 2).any(|yy| (x - 2..=x + 2).any(|xx| red(xx, yy)));
            let [_, g1, b1] = rgb(&with, x, y);
            let [_, g0, b0] = rgb(&without, x, y);
            if near {
                beside += 1;
                beside_gain += (g1 + b1) - (g0 + b0);
            } else {
                let ten = (y.saturating_sub(10)..(y + 10).min(H))
                    .any(|yy| (x.saturating_sub(10)..(x + 10).min(W)).any(|xx| red(xx, yy)));
                if !ten {
                    far += 1;
                    far_change = far_change.max(((g1 + b1) - (g0 + b0)).abs());
                }
            }
        }
    }
    assert!(beside > 100, "too few pixels beside the sponges ({beside})");
    let gain = beside_gain / beside as f32;
    assert!(
        gain > 20.0,
        "glow adds only {gain:.1} to green + blue beside the sponges"
    );
    assert!(far > 10_000);
    assert!(
        far_change <= 1.0,
        "glow changed a pixel far from any sponge by {far_change}"
    );
}

/// The shared blocks, member by member: every name and offset in the
/// compiled SPIR-V (read with spirq) equals the Rust struct's, from which
/// the GLSL was generated, nested structs and array strides included: the
/// uniform block, the push constants and the tally. A Rust member the
/// shaders' std140 or std430 rules would place elsewhere fails here.
#[test]
fn the_shared_blocks_are_the_same_in_rust_and_glsl() {
    use marcher::interface::bindings::Binding;
    use marcher::interface::blocks::{BoundParams, LightParams, MaterialParams, Push, Tally};
    use marcher::interface::layout::Block;
    use spirq::ty::{StructType, Type};
    use spirq::var::Variable;

    fn rust<B: Block>() -> Vec<(String, usize)> {
        B::members()
            .into_iter()
            .map(|m| (m.name.to_string(), m.offset))
            .collect()
    }
    let layout = |s: &StructType| -> Vec<(String, usize)> {
        s.members
            .iter()
            .map(|m| (m.name.clone().unwrap_or_default(), m.offset.unwrap()))
            .collect()
    };
    // Each nested struct's name, members and size.
    type Layout = Vec<(String, usize)>;
    let nested: [(&str, Layout, usize); 3] = [
        (
            "LightParams",
            rust::<LightParams>(),
            size_of::<LightParams>(),
        ),
        (
            "MaterialParams",
            rust::<MaterialParams>(),
            size_of::<MaterialParams>(),
        ),
        (
            "BoundParams",
            rust::<BoundParams>(),
            size_of::<BoundParams>(),
        ),
    ];

    // The composite pass reads the whole block, lights and materials too,
    // and adds to the tally; compiled without optimization, which would
    // strip the names.
    let generated = Scene::seed().generate();
    let spirv = marcher::interface::shader_compile::compile_compute(
        &marcher::interface::shader_compile::CompileRequest {
            name: "composite.comp",
            source: marcher::interface::shaders::source("composite.comp").unwrap(),
            defines: &[],
            optimize: false,
        },
        &|name| match name {
            "scene.glsl" => Some(generated.source.clone()),
            n => marcher::interface::shaders::source(n).map(str::to_string),
        },
    )
    .expect("composite compiles");
    let entries = spirq::ReflectConfig::new()
        .spv(spirv.as_slice())
        .ref_all_rscs(true)
        .reflect()
        .expect("spirq reads the SPIR-V");
    let descriptor = |binding: Binding| {
        entries[0]
            .vars
            .iter()
            .find_map(|v| match v {
                Variable::Descriptor { desc_bind, ty, .. }
                    if desc_bind.set() == 0 && desc_bind.bind() == binding.index() =>
                {
                    Some(ty.clone())
                }
                _ => None,
            })
            .unwrap_or_else(|| panic!("no block at set 0, {binding:?}'s binding"))
    };

    let Type::Struct(block) = descriptor(Binding::Params) else {
        panic!("the uniform block is not a struct")
    };
    assert_eq!(layout(&block), rust::<Params>(), "Params");
    let mut arrays = 0;
    for (m, r) in block.members.iter().zip(Params::members()) {
        let Type::Array(a) = &m.ty else { continue };
        arrays += 1;
        let stride = a.stride.unwrap_or_else(|| panic!("{}: no stride", r.name));
        assert_eq!(
            a.nelement.map(|n| n as usize * stride),
            Some(r.size),
            "{}: length times stride",
            r.name
        );
        if let Type::Struct(element) = &*a.element_ty {
            let name = element.name.clone().unwrap_or_default();
            let (_, members, size) = nested
                .iter()
                .find(|(n, ..)| *n == name)
                .unwrap_or_else(|| panic!("{}: an array of unknown {name}", r.name));
            assert_eq!(stride, *size, "{}: stride", r.name);
            assert_eq!(&layout(element), members, "{}: {name}", r.name);
        }
    }
    assert_eq!(
        arrays, 6,
        "lights, materials, anchors, bounds, motion slots and instances are arrays"
    );
    // The block ends where Rust's struct does.
    let last = Params::members().pop().unwrap();
    assert_eq!(last.offset + last.size, size_of::<Params>());

    let Type::Struct(tally) = descriptor(Binding::Tally) else {
        panic!("the tally is not a struct")
    };
    let Type::Array(counters) = &tally.members[0].ty else {
        panic!("the tally is not an array")
    };
    assert_eq!(
        (counters.nelement, counters.stride),
        (Some(Tally::members().len() as u32), Some(4)),
        "the tally: one uint a counter"
    );

    let push = entries[0]
        .vars
        .iter()
        .find_map(|v| match v {
            Variable::PushConstant {
                ty: Type::Struct(s),
                ..
            } => Some(s.clone()),
            _ => None,
        })
        .expect("the push constants");
    assert_eq!(layout(&push), rust::<Push>(), "Push");
}
