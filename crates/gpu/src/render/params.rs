//! The uniform block (`marcher_interface::blocks::Params`, where it is
//! defined and its GLSL generated) made of a scene: `Params::from_scene`
//! (with `FromScene` in scope) resolves every optional value of the scene
//! file (an epsilon that defaults to the hit epsilon, a material's
//! shininess) on the CPU, so the shaders read plain numbers, and computes in
//! f64 what is positional. The scene layer knows nothing of this layout.

use glam::{DVec3, Vec3};

pub use marcher_interface::blocks::{
    BoundParams, LightParams, MaterialParams, Params, MAX_ANCHORS, MAX_BOUNDS, MAX_LEVEL_COLORS,
    MAX_LIGHTS, MAX_MATERIALS,
};
use marcher_scene::frame::{self, Frame};
use marcher_scene::motion::{self, View};
use marcher_scene::regions::{self, Region};
use marcher_scene::types::{Effect, Light, Shadows, Texture};
use marcher_scene::Scene;

/// The uniform block of a scene, for a time and a view.
pub trait FromScene: Sized {
    /// The block for `scene` at time `t` (seconds). The image size is the
    /// renderer's, which it writes in (`width`, `height`) itself.
    fn from_scene(scene: &Scene, t: f32) -> Self;
    /// The block with another view than the scene's camera (the viewer's),
    /// marched in the frame `scene::frame::anchor` picks for its eye.
    fn from_view(scene: &Scene, t: f32, view: &View) -> Self;
    /// The block with the frame's origin at `anchor` in the world.
    fn anchored(scene: &Scene, t: f32, view: &View, anchor: DVec3) -> Self;
    /// The blocks of a frame at `t`, one for each of its times
    /// (`Scene::shutter_times`: one without motion blur), each with the
    /// camera, lights and shapes where they are then; `view` in place of
    /// the scene's camera (the viewer's, which does not move in a frame).
    fn shutter(scene: &Scene, t: f32, view: Option<&View>) -> Vec<Self>;
}

impl FromScene for Params {
    fn from_scene(scene: &Scene, t: f32) -> Self {
        Self::from_view(scene, t, &motion::view(&scene.file.camera, t))
    }

    fn from_view(scene: &Scene, t: f32, view: &View) -> Self {
        Self::anchored(scene, t, view, frame::anchor(&scene.file, view.eye))
    }

    fn shutter(scene: &Scene, t: f32, view: Option<&View>) -> Vec<Self> {
        scene
            .shutter_times(t)
            .into_iter()
            .map(|s| match view {
                Some(v) => Self::from_view(scene, s, v),
                None => Self::from_scene(scene, s),
            })
            .collect()
    }

    fn anchored(scene: &Scene, t: f32, view: &View, anchor: DVec3) -> Self {
        // The tree and materials where they are at `t`: bounds, regions and
        // the marching frame's offsets are the host's at each frame's time.
        let still;
        let f = if motion::tree_moves(&scene.file) {
            still = scene.file.at(t);
            &still
        } else {
            &scene.file
        };
        let mut p = Params {
            eye: (view.eye - anchor).as_vec3().to_array(),
            anchor: anchor.as_vec3().to_array(),
            tan_half_fov: view.tan_half_fov,
            right: view.right.to_array(),
            time: t,
            up: view.up.to_array(),
            hit_epsilon: f.march.hit_epsilon,
            forward: view.forward.to_array(),
            max_distance: f.march.max_distance,
            ambient: f.lighting.ambient,
            diffuse: f.lighting.diffuse,
            specular: f.lighting.specular,
            shininess: f.lighting.shininess,
            background: f.background,
            normal_epsilon: f.march.normal_epsilon.unwrap_or(f.march.hit_epsilon),
            footprint_epsilon: f.march.relative_epsilon,
            shadow_epsilon: f.march.shadow_epsilon.unwrap_or(f.march.hit_epsilon),
            max_steps: f.march.max_steps,
            shadow_steps: f.march.shadow_steps,
            ..Default::default()
        };
        for e in &f.effects {
            match e {
                Effect::Glow {
                    color,
                    intensity,
                    radius,
                } => {
                    p.glow_color = *color;
                    p.glow_intensity = *intensity;
                    p.glow_radius = *radius;
                }
                Effect::Attenuation { coefficient } => p.attenuation = *coefficient,
                Effect::Fog { color, density } => {
                    p.fog_color = color.unwrap_or(f.background);
                    p.fog_density = *density;
                }
                Effect::Shadows(Shadows::Soft { k } | Shadows::Improved { k }) => p.shadow_k = *k,
                Effect::Shadows(Shadows::Hard) => {}
                Effect::AmbientOcclusion {
                    distance, strength, ..
                } => {
                    p.ao_distance = *distance;
                    p.ao_strength = *strength;
                }
                Effect::Sky {
                    zenith,
                    horizon,
                    ground,
                    sun,
                    glow,
                } => {
                    p.sky_zenith = *zenith;
                    p.sky_horizon = *horizon;
                    p.sky_ground = ground.unwrap_or((Vec3::from(*horizon) * 0.5).to_array());
                    p.sun_cos = (sun.to_radians() * 0.5).cos();
                    p.sun_glow = *glow;
                }
                Effect::DepthOfField {
                    aperture, focus, ..
                } => {
                    p.lens_radius = *aperture;
                    p.focus_distance = *focus;
                }
                Effect::Reflections { .. }
                | Effect::AntiAliasing { .. }
                | Effect::MotionBlur { .. } => {}
            }
        }
        // The sun: the first directional light; fog without a colour of its
        // own fades to the sky's horizon.
        p.sun_light = -1.0;
        if let Some(Effect::Sky { horizon, .. }) =
            f.effects.iter().find(|e| matches!(e, Effect::Sky { .. }))
        {
            if let Some(i) = f
                .lights
                .iter()
                .position(|l| matches!(l, Light::Directional { .. }))
            {
                p.sun_light = i as f32;
            }
            if let Some(Effect::Fog { color: None, .. }) =
                f.effects.iter().find(|e| matches!(e, Effect::Fog { .. }))
            {
                p.fog_color = *horizon;
            }
        }
        for (slot, light) in p.lights.iter_mut().zip(&f.lights) {
            let (at, directional, color, intensity) = match light {
                Light::Point {
                    position,
                    color,
                    intensity,
                } => (position, 0.0, color, intensity),
                Light::Directional {
                    direction,
                    color,
                    intensity,
                } => (direction, 1.0, color, intensity),
            };
            let at = motion::position(at, t);
            *slot = LightParams {
                position: if directional == 0.0 {
                    (at - anchor).as_vec3().to_array()
                } else {
                    at.as_vec3().to_array()
                },
                directional,
                color: (Vec3::from(*color) * *intensity).to_array(),
                unused: 0.0,
            };
        }
        for (slot, m) in p.materials.iter_mut().zip(f.materials.values()) {
            let mut mp = MaterialParams {
                color: motion::at(&m.color, t),
                emission: motion::at(&m.emission, t),
                reflectivity: m.reflectivity,
                ambient: m.ambient,
                diffuse: m.diffuse,
                specular: m.specular,
                shininess: m.shininess.unwrap_or(f.lighting.shininess),
                texture_scale: 1.0,
                glows: if m.glow { 1.0 } else { 0.0 },
                level_count: 1.0,
                ..Default::default()
            };
            match &m.texture {
                Some(Texture::Checker { other, scale, .. })
                | Some(Texture::Stripes { other, scale, .. }) => {
                    mp.second_color = *other;
                    mp.texture_scale = *scale;
                }
                Some(Texture::FractalLevel { colors }) | Some(Texture::PerCell { colors }) => {
                    for (l, c) in mp.levels.iter_mut().zip(colors) {
                        *l = Vec3::from(*c).extend(1.0).to_array();
                    }
                    mp.level_count = colors.len().min(MAX_LEVEL_COLORS) as f32;
                }
                None => {}
            }
            *slot = mp;
        }
        for (slot, v) in p
            .motion
            .iter_mut()
            .zip(motion::slot_values(&scene.file.root, t))
        {
            *slot = v;
        }
        // (The groups are the loaded tree's, the values the tree's now.)
        let groups = marcher_scene::codegen::instance_groups(&scene.file.root);
        for (slot, v) in p
            .instances
            .iter_mut()
            .zip(marcher_scene::codegen::instance_values(
                &f.root, &groups, anchor,
            ))
        {
            *slot = v;
        }
        let frame = Frame::of(&f.root);
        for (slot, (_, a)) in p.anchors.iter_mut().zip(&frame.anchors) {
            *slot = a.offset(anchor).as_vec3().extend(0.0).to_array();
        }
        p.anchor_reach = frame.reach(anchor) as f32;
        let regions = regions::marched_regions(f).unwrap_or_default();
        for (slot, r) in p.bounds.iter_mut().zip(&regions) {
            let glows = if r.glows() { 1.0 } else { 0.0 };
            let rel = |v: Vec3| (v.as_dvec3() - anchor).as_vec3();
            *slot = match *r {
                Region::Box { aabb, .. } => BoundParams {
                    lo: rel(aabb.min).extend(0.0).to_array(),
                    hi: rel(aabb.max).extend(glows).to_array(),
                },
                Region::HalfSpace {
                    normal,
                    offset,
                    grown,
                    ..
                } => {
                    // Where the plane is in the marching frame (from the
                    // region's f64 plane), and how far from it the shaders'
                    // float32 may put the scene's: a normal a few ulps off
                    // over a ray's length and the nodes' offsets from the
                    // eye, and the frame's rounding of its distance.
                    let near = (offset - normal.dot(anchor)) as f32;
                    let reach = f.march.max_distance + p.anchor_reach;
                    let slack = 4.0 * f32::EPSILON * (reach + near.abs());
                    BoundParams {
                        lo: normal.as_vec3().extend(1.0).to_array(),
                        hi: [near, grown, slack, glows],
                    }
                }
            };
        }
        p
    }
}
