//! Only the effects a scene calls for: an effect the scene does not list
//! is not in its SPIR-V and costs no distance evaluations, and settings
//! that change no code are uniforms that change the picture without a
//! recompile.

use crate::common;
use marcher::render::FromScene;

use marcher::render::Params;
use marcher::render::{CompiledScene, Renderer, DEFAULT_WORKGROUP};
use marcher::scene::types::EffectKind;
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
    CompiledScene::new(scene)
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
    assert!(with.has_effect(EffectKind::Shadows));
    let without = with.without_effect(EffectKind::Shadows);
    let (a, b) = (passes(&with), passes(&without));
    let names = |p: &[(&'static str, Vec<u32>)]| p.iter().map(|(n, _)| *n).collect::<Vec<&str>>();
    assert_eq!(names(&a), ["background", "primary", "composite"]);
    assert_eq!(names(&b), ["background", "primary", "composite"]);
    // The shadow march lives in the composite where there are shadows: a
    // loop bounded by a uniform (no optimiser can unroll it away) around
    // an inlined copy of the sponge's own loop, inside the loop over
    // lights, which the composite without shadows lacks. The other passes
    // have the same loops either way: no shadow march hides in them.
    let of = |p: &[(&'static str, Vec<u32>)], name: &str| -> Vec<u32> {
        p.iter().find(|(n, _)| *n == name).unwrap().1.clone()
    };
    assert!(loops(&of(&a, "composite")) >= loops(&of(&b, "composite")) + 2);
    for pass in ["background", "primary"] {
        assert_eq!(loops(&of(&a, pass)), loops(&of(&b, pass)), "{pass}");
    }
    // The primary pass is the very same code.
    assert_eq!(of(&a, "primary"), of(&b, "primary"));
}

#[test]
fn every_listed_effect_is_code_and_every_unlisted_one_is_not() {
    for (scene, effect) in [
        ("seed", EffectKind::Glow),
        ("seed", EffectKind::Attenuation),
        ("mirrors", EffectKind::Reflections),
        ("csg", EffectKind::AmbientOcclusion),
        ("csg", EffectKind::AntiAliasing),
        ("csg", EffectKind::Shadows),
    ] {
        let with = gallery(scene);
        assert!(with.has_effect(effect), "{scene} lists no {effect:?}");
        let without = with.without_effect(effect);
        let (a, b) = (passes(&with), passes(&without));
        assert!(
            total_words(&a) > total_words(&b),
            "{scene}: removing {effect:?} left the SPIR-V as large"
        );
        assert_ne!(with.generate().source, without.generate().source);
    }
}

/// A sky: the horizon's colour at the horizon, the zenith's overhead,
/// the sun's disc where the directional light comes from (and nowhere
/// else), seen in a mirror floor, and fog without a colour fading to the
/// horizon; compiled only when listed.
#[test]
fn a_sky_has_its_colours_where_they_belong_and_its_sun_where_the_light_comes_from() {
    use marcher::scene::motion::View;
    let device = common::device();
    common::require_validation(&device);
    let (w, h) = (160, 90);
    let text = |effects: &str| {
        format!(
            "(camera: LookAt(eye: (0, 1, 0), target: (0, 1.3, -5), fov: 90),
              lights: [Directional(direction: (0.2, -0.3, 1), color: (1, 0.9, 0.7))],
              materials: {{ \"mirror\": (color: (0.2, 0.2, 0.2), reflectivity: 1, diffuse: 0, specular: 0, ambient: 0) }},
              effects: [{effects}],
              background: (1, 0, 1),
              root: Material(name: \"mirror\", of: Plane(normal: (0, 1, 0))))"
        )
    };
    let sky =
        "Sky(zenith: (0.1, 0.3, 0.9), horizon: (0.9, 0.85, 0.7), sun: 3), Reflections(bounces: 1)";
    let scene = common::scene(&text(sky));
    let frame = common::render(&device, &scene, w, h, 1.0);
    let view = View::look_at(
        glam::DVec3::new(0.0, 1.0, 0.0),
        glam::DVec3::new(0.0, 1.3, -5.0),
        90.0,
    );
    // The sun: opposite the light's travel, far off.
    let to_sun = -glam::DVec3::new(0.2, -0.3, 1.0).normalize();
    let (sx, sy) = view.project(view.eye + to_sun * 1000.0, w, h).unwrap();
    let sun = common::mean_rgb(&frame, sx, sy, 0);
    assert!(
        sun.iter().all(|&c| c > 250.0),
        "the sun at ({sx}, {sy}) is {sun:?}"
    );
    // The sky's top row leans to the zenith's blue, the row at the horizon
    // (y at the eye's height: projected straight ahead) to the horizon's.
    let (_, hy) = view
        .project(glam::DVec3::new(0.0, 1.0, -1000.0), w, h)
        .unwrap();
    let top = common::mean_rgb(&frame, 20.0, 0.0, 0);
    let horizon = common::mean_rgb(&frame, 20.0, hy - 2.0, 0);
    assert!(top[2] > top[0] + 60.0, "top {top:?}");
    assert!(
        horizon[0] > 190.0 && horizon[0] > horizon[2],
        "horizon {horizon:?}"
    );
    // The mirror floor shows the sky (not the magenta background).
    let floor = common::mean_rgb(&frame, 20.0, (h - 5) as f32, 0);
    assert!(
        floor[1] > 60.0 && floor[0] < floor[1] + 80.0,
        "floor {floor:?}"
    );
    // Away from the sun, no sun: the column left of it, far off, is sky.
    let off = common::mean_rgb(&frame, 5.0, sy, 0);
    assert!(off.iter().any(|&c| c < 240.0), "{off:?}");
    // Fog with no colour goes to the horizon's, not the background's.
    let fogged = common::render(
        &device,
        &common::scene(&text(&format!("{sky}, Fog(density: 5)"))),
        w,
        h,
        1.0,
    );
    let c = common::mean_rgb(&fogged, 20.0, (h - 5) as f32, 0);
    assert!(
        (c[0] - 0.9 * 255.0).abs() < 6.0 && (c[2] - 0.7 * 255.0).abs() < 6.0,
        "{c:?}"
    );
    // Without the effect: the background, and no sky in the code.
    let plain = common::scene(&text("Reflections(bounces: 1)"));
    let top = common::rgb(&common::render(&device, &plain, w, h, 1.0), 20, 0);
    assert_eq!(top, [255.0, 0.0, 255.0]);
    assert!(!plain.generate().source.contains("#define SKY 1"));
    assert!(scene.generate().source.contains("#define SKY 1"));
    common::assert_no_validation_errors(&device);
}

/// A lens: what is at the focus distance is as sharp as through a pinhole
/// (taken with as many anti-aliasing samples), what is nearer blurs;
/// compiled only when listed.
#[test]
fn depth_of_field_keeps_the_focus_sharp_and_blurs_the_rest() {
    use marcher::scene::motion::View;
    let device = common::device();
    common::require_validation(&device);
    let (w, h) = (160, 90);
    let text = |effect: &str| {
        format!(
            "(camera: LookAt(eye: (0, 1, 0), target: (0, 1, -10), fov: 60),
              lights: [Directional(direction: (-0.3, -1, -0.5))],
              effects: [{effect}],
              background: (0.5, 0.6, 0.75),
              root: Union([
                Translate(by: (-1.2, 1, -3), of: Color(color: (1, 0.2, 0.1), of: Sphere(radius: 0.5))),
                Translate(by: (0.8, 1, -6), of: Color(color: (0.2, 0.8, 0.2), of: Sphere(radius: 0.8))),
              ]))"
        )
    };
    let lens = common::scene(&text("DepthOfField(aperture: 0.15, focus: 6, samples: 16)"));
    let pinhole = common::scene(&text("AntiAliasing(samples: 16)"));
    assert_eq!(lens.samples(), 16);
    let a = common::render(&device, &lens, w, h, 1.0);
    let b = common::render(&device, &pinhole, w, h, 1.0);
    let view = View::look_at(
        glam::DVec3::new(0.0, 1.0, 0.0),
        glam::DVec3::new(0.0, 1.0, -10.0),
        60.0,
    );
    // Each sphere's right edge, where a blur shows most.
    let edge = |x: f64, z: f64| {
        let (px, py) = view.project(glam::DVec3::new(x, 1.0, z), w, h).unwrap();
        // The mean over the window of each pixel's difference.
        let mut d = 0.0;
        let mut n = 0.0;
        for dy in -2..=2 {
            for dx in -2..=2 {
                let (x, y) = ((px as i32 + dx) as u32, (py as i32 + dy) as u32);
                let (p, q) = (common::rgb(&a, x, y), common::rgb(&b, x, y));
                d += (0..3).map(|k| (p[k] - q[k]).abs()).sum::<f32>() / 3.0;
                n += 1.0;
            }
        }
        d / n
    };
    let focused = edge(0.8 + 0.8, -6.0);
    let near = edge(-1.2 + 0.5, -3.0);
    println!("at the focus {focused:.1} levels off the pinhole, nearer {near:.1}");
    assert!(near > 15.0, "the near sphere is not blurred: {near:.1}");
    assert!(
        focused < 0.25 * near,
        "the sphere in focus blurred: {focused:.1} (near {near:.1})"
    );
    assert!(!pinhole.generate().source.contains("#define DOF 1"));
    assert!(lens.generate().source.contains("#define DOF 1"));
    common::assert_no_validation_errors(&device);
}

#[test]
fn an_unlisted_effect_costs_no_evaluations() {
    let device = common::device();
    let (w, h) = (96, 54);
    let evals = |scene: &Scene| -> u64 {
        let compiled = CompiledScene::with(scene, true).unwrap();
        let mut r = Renderer::new(&device, &compiled, [w, h], DEFAULT_WORKGROUP).unwrap();
        let f = r.frame(&Params::from_scene(scene, 1.0)).unwrap();
        f.evals.unwrap().iter().map(|&e| u64::from(e)).sum()
    };
    let with = evals(&Scene::seed());
    let without = evals(&Scene::seed().without_effect(EffectKind::Shadows));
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
    let compiled = CompiledScene::new(&base).unwrap();
    let mut r = Renderer::new(&device, &compiled, [64, 36], DEFAULT_WORKGROUP).unwrap();
    let a = r.frame(&Params::from_scene(&base, 1.0)).unwrap();
    let b = r.frame(&Params::from_scene(&brighter, 1.0)).unwrap();
    let changed = common::pixels_differing(&a.rgba, &b.rgba, 0);
    assert!(changed > 64 * 36 / 2, "only {changed} pixels changed");
    common::assert_no_validation_errors(&device);
}

/// The seed scene with one of the viewer panel's controls moved, as the
/// panel moves it (each control of `src/view/panel.rs` but the camera and
/// render-scale ones, which the viewer tests drive), and whether the
/// picture changes: every control must change it visibly.
#[test]
fn every_panel_control_changes_the_seed_picture() {
    use marcher::scene::types::{Effect, NormalEstimator, Shadows};
    type Edit = fn(&mut Scene);
    fn effect(scene: &mut Scene, f: impl Fn(&mut Effect)) {
        scene.file.effects.iter_mut().for_each(f);
    }
    fn add(scene: &mut Scene, e: Effect) {
        scene.file.effects.push(e);
    }
    fn drop(scene: &mut Scene, kind: EffectKind) {
        scene.file.effects.retain(|e| e.kind() != kind);
    }
    let ao = Effect::AmbientOcclusion {
        samples: 5,
        distance: 0.5,
        strength: 1.0,
    };
    let controls: Vec<(&str, Edit)> = vec![
        ("time", |_| {}),
        ("ambient", |s| s.file.lighting.ambient = 0.8),
        ("diffuse", |s| s.file.lighting.diffuse = 0.2),
        ("specular", |s| s.file.lighting.specular = 2.0),
        ("shininess", |s| s.file.lighting.shininess = 2.0),
        ("Shadows off", |s| drop(s, EffectKind::Shadows)),
        ("hard shadows", |s| {
            effect(s, |e| {
                if let Effect::Shadows(k) = e {
                    *k = Shadows::Hard
                }
            })
        }),
        ("improved shadows", |s| {
            effect(s, |e| {
                if let Effect::Shadows(k) = e {
                    *k = Shadows::Improved { k: 32.0 }
                }
            })
        }),
        ("penumbra k", |s| {
            effect(s, |e| {
                if let Effect::Shadows(Shadows::Soft { k }) = e {
                    *k = 2.0
                }
            })
        }),
        ("Glow off", |s| drop(s, EffectKind::Glow)),
        ("glow intensity", |s| {
            effect(s, |e| {
                if let Effect::Glow { intensity, .. } = e {
                    *intensity = 3.0
                }
            })
        }),
        ("glow radius", |s| {
            effect(s, |e| {
                if let Effect::Glow { radius, .. } = e {
                    *radius = 1.5
                }
            })
        }),
        ("Attenuation off", |s| drop(s, EffectKind::Attenuation)),
        ("attenuation", |s| {
            effect(s, |e| {
                if let Effect::Attenuation { coefficient } = e {
                    *coefficient = 0.3
                }
            })
        }),
        ("Reflections on", |s| {
            add(s, Effect::Reflections { bounces: 2 });
            s.make_reflective();
        }),
        ("AmbientOcclusion on", |s| {
            add(
                s,
                Effect::AmbientOcclusion {
                    samples: 5,
                    distance: 0.5,
                    strength: 1.0,
                },
            )
        }),
        ("AntiAliasing on", |s| {
            add(s, Effect::AntiAliasing { samples: 4 })
        }),
        ("hit epsilon", |s| s.file.march.hit_epsilon = 0.1),
        ("step cap", |s| s.file.march.max_steps = 12),
        ("ray length", |s| s.file.march.max_distance = 8.0),
        ("shadow steps", |s| s.file.march.shadow_steps = 4),
    ];
    // The normal estimator changes what a frame costs (3, 4 or 6 extra
    // evaluations), not what the seed looks like: its flat faces give the
    // same normal every way (2 pixels of 5184 differ by more than 2
    // levels). It only has to draw the same scene.
    let normals: Vec<(&str, Edit)> = vec![
        ("forward normals", |s| {
            s.file.march.normal = NormalEstimator::Forward
        }),
        ("central normals", |s| {
            s.file.march.normal = NormalEstimator::Central
        }),
    ];
    // AO's own sliders, on top of AO switched on.
    let ao_controls: Vec<(&str, Edit)> = vec![
        ("AO samples", |s| {
            effect(s, |e| {
                if let Effect::AmbientOcclusion { samples, .. } = e {
                    *samples = 1
                }
            })
        }),
        ("AO distance", |s| {
            effect(s, |e| {
                if let Effect::AmbientOcclusion { distance, .. } = e {
                    *distance = 2.0
                }
            })
        }),
        ("AO strength", |s| {
            effect(s, |e| {
                if let Effect::AmbientOcclusion { strength, .. } = e {
                    *strength = 4.0
                }
            })
        }),
    ];
    let device = common::device();
    let (w, h) = (96, 54);
    let render = |scene: &Scene, time: f32| common::render(&device, scene, w, h, time).rgba;
    let changed = |a: &[u8], b: &[u8]| common::pixels_differing(a, b, 2);
    let mut unchanged = Vec::new();
    for (base, list) in [
        (Scene::seed(), &controls),
        (
            {
                let mut s = Scene::seed();
                add(&mut s, ao.clone());
                s
            },
            &ao_controls,
        ),
    ] {
        let before = render(&base, 1.0);
        for (name, edit) in list.iter() {
            let mut scene = base.clone();
            edit(&mut scene);
            let time = if *name == "time" { 3.0 } else { 1.0 };
            let n = changed(&before, &render(&scene, time));
            println!("{name}: {n} of {} pixels changed", w * h);
            // One pixel in two hundred, at least.
            if n < (w * h / 200) as usize {
                unchanged.push(format!("{name} ({n} pixels)"));
            }
        }
    }
    assert!(
        unchanged.is_empty(),
        "controls that change nothing visible: {unchanged:?}"
    );
    let before = render(&Scene::seed(), 1.0);
    for (name, edit) in normals {
        let mut scene = Scene::seed();
        edit(&mut scene);
        let n = changed(&before, &render(&scene, 1.0));
        assert!(n < (w * h / 100) as usize, "{name}: {n} pixels changed");
    }
    common::assert_no_validation_errors(&device);
}

/// Lights 4 to 7 have their own visibility buffer: the seed's light as the
/// fifth of five (the first four dark) must cast the same shadows, and so
/// give the same picture, as the seed's light alone.
#[test]
fn a_fifth_light_casts_its_shadows() {
    use marcher::scene::types::Light;
    let one = Scene::seed();
    let mut five = one.clone();
    let light = five.file.lights[0].clone();
    let mut dark = light.clone();
    match &mut dark {
        Light::Point { intensity, .. } | Light::Directional { intensity, .. } => *intensity = 0.0,
    }
    five.file.lights = vec![dark.clone(), dark.clone(), dark.clone(), dark, light];
    assert_ne!(one.generate().source, five.generate().source);
    let device = common::device();
    let render = |scene: &Scene| common::render(&device, scene, 96, 54, 1.0).rgba;
    let (a, b) = (render(&one), render(&five));
    let differ = common::pixels_differing(&a, &b, 1);
    assert!(differ < 20, "{differ} pixels differ");
    // And the shadows are there: without them the same five lights differ.
    let unshadowed = render(&five.without_effect(EffectKind::Shadows));
    let differ = common::pixels_differing(&b, &unshadowed, 0);
    assert!(
        differ > 200,
        "only {differ} pixels show the fifth light's shadows"
    );
    common::assert_no_validation_errors(&device);
}
