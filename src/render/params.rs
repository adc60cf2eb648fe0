//! The uniform block every pass reads, `shaders/inc/params.glsl`, with
//! named members on both sides. The layout is std140 without padding
//! rules to remember: members are grouped four 4-byte values to a 16-byte
//! row (a vec3 and a scalar, or four scalars), and structs are whole rows.
//! `tests/structure.rs` reads the member offsets out of the compiled
//! SPIR-V and compares them, name by name, with these.
//!
//! Built from a scene by `Params::from_scene`: the scene layer knows
//! nothing of this layout. Every optional value of the scene file is
//! resolved here, so the shaders read plain numbers.

use bytemuck::{Pod, Zeroable};
use glam::{DVec3, Vec3};

pub use crate::limits::{MAX_ANCHORS, MAX_BOUNDS, MAX_LEVEL_COLORS, MAX_LIGHTS, MAX_MATERIALS};
use crate::scene::bounds::{self, Region};
use crate::scene::frame::{self, Frame};
use crate::scene::motion::{self, View};
use crate::scene::types::{Effect, Light, Shadows, Texture};
use crate::scene::Scene;

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct LightParams {
    /// A point light's position, or a directional light's direction of travel.
    pub position: [f32; 3],
    /// 1 for a directional light, 0 for a point light.
    pub directional: f32,
    /// Colour times intensity.
    pub color: [f32; 3],
    pub unused: f32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct MaterialParams {
    pub color: [f32; 3],
    pub emission: f32,
    /// A texture's second colour.
    pub second_color: [f32; 3],
    pub reflectivity: f32,
    /// Multipliers of the scene's lighting terms.
    pub ambient: f32,
    pub diffuse: f32,
    pub specular: f32,
    /// The material's, or the scene's where it gives none.
    pub shininess: f32,
    /// A texture's cell width.
    pub texture_scale: f32,
    /// 1 where the Glow effect gathers around it.
    pub glows: f32,
    /// How many of `levels` a fractal-level texture uses.
    pub level_count: f32,
    pub unused: f32,
    /// rgb: the colour of each fractal level.
    pub levels: [[f32; 4]; MAX_LEVEL_COLORS],
}

/// A top-level region a ray is cut to (`scene::bounds::Region`), in the
/// marching frame. A box: `lo` and `hi` its corners, `lo.w` 0. A
/// half-space `dot(p, n) <= offset`: `lo` = (n, 1), `hi.x` the offset,
/// `hi.y` how much of it the nodes above the plane add (`grown`).
/// `hi.w` 1 where a glowing material reaches it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct BoundParams {
    pub lo: [f32; 4],
    pub hi: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct Params {
    /// The eye, in the frame the shaders march in: the origin in the
    /// robust march, which is camera-relative (`scene::frame`).
    pub eye: [f32; 3],
    /// tan(horizontal field of view / 2).
    pub tan_half_fov: f32,
    /// Unit vectors of the view.
    pub right: [f32; 3],
    /// Scene time in seconds.
    pub time: f32,
    pub up: [f32; 3],
    pub hit_epsilon: f32,
    pub forward: [f32; 3],
    /// The longest ray marched.
    pub max_distance: f32,
    /// The scene's lighting terms.
    pub ambient: f32,
    pub diffuse: f32,
    pub specular: f32,
    /// For shapes without a material.
    pub shininess: f32,
    pub glow_color: [f32; 3],
    pub glow_intensity: f32,
    pub background: [f32; 3],
    pub glow_radius: f32,
    /// The normal estimator's offset (the hit epsilon where not given).
    pub normal_epsilon: f32,
    /// Attenuation per unit of distance.
    pub attenuation: f32,
    /// Soft shadows' penumbra factor.
    pub shadow_k: f32,
    pub ao_distance: f32,
    pub ao_strength: f32,
    /// Hit epsilon per unit of pixel footprint (the relative epsilon).
    pub footprint_epsilon: f32,
    /// The shadow march's hit epsilon (the hit epsilon where not given).
    pub shadow_epsilon: f32,
    pub max_steps: u32,
    pub shadow_steps: u32,
    /// The size of what is dispatched (the renderer's, which it writes
    /// in itself).
    pub width: u32,
    pub height: u32,
    pub unused: u32,
    /// Where the dispatched pixels sit in the whole image, and the whole
    /// image's size, which the camera's rays span: a tile of a poster
    /// (`tile`); the renderer makes it the dispatch when the size is 0.
    pub origin_x: u32,
    pub origin_y: u32,
    pub image_width: u32,
    pub image_height: u32,
    /// What the fog fades toward (the background where the scene gives no
    /// colour), and its density per unit of distance along the camera ray.
    pub fog_color: [f32; 3],
    pub fog_density: f32,
    /// The marching frame's origin in the world (rounded to f32).
    pub anchor: [f32; 3],
    /// The largest offset's largest coordinate: a point carries float32's
    /// error at |p| plus this (`scene::frame::Frame::reach`).
    pub anchor_reach: f32,
    pub lights: [LightParams; MAX_LIGHTS],
    pub materials: [MaterialParams; MAX_MATERIALS],
    /// xyz: each anchoring node's offset (`scene::frame::Anchor::offset`),
    /// computed in f64.
    pub anchors: [[f32; 4]; MAX_ANCHORS],
    pub bounds: [BoundParams; MAX_BOUNDS],
}

impl Params {
    pub fn as_bytes(&self) -> &[u8] {
        bytemuck::bytes_of(self)
    }

    /// The same block for the pixels from `origin` of an image of `size`:
    /// every pixel's rays are the ones it has in the whole image.
    pub fn tile(mut self, origin: [u32; 2], size: [u32; 2]) -> Self {
        [self.origin_x, self.origin_y] = origin;
        [self.image_width, self.image_height] = size;
        self
    }

    /// The block for `scene` at time `t` (seconds). The image size is the
    /// renderer's, which it writes in (`width`, `height`) itself.
    pub fn from_scene(scene: &Scene, t: f32) -> Self {
        Self::from_view(scene, t, &motion::view(&scene.file.camera, t))
    }

    /// The block with another view than the scene's camera (the viewer's),
    /// marched in the frame `scene::frame::anchor` picks for its eye.
    pub fn from_view(scene: &Scene, t: f32, view: &View) -> Self {
        Self::anchored(scene, t, view, frame::anchor(&scene.file, view.eye))
    }

    /// The block with the frame's origin at `anchor` in the world.
    pub fn anchored(scene: &Scene, t: f32, view: &View, anchor: DVec3) -> Self {
        let f = &scene.file;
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
                Effect::Reflections { .. } | Effect::AntiAliasing { .. } => {}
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
                color: m.color,
                emission: m.emission,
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
        let frame = Frame::of(&f.root);
        for (slot, (_, a)) in p.anchors.iter_mut().zip(&frame.anchors) {
            *slot = a.offset(anchor).as_vec3().extend(0.0).to_array();
        }
        p.anchor_reach = frame.reach(anchor) as f32;
        let regions = bounds::marched_regions(f).unwrap_or_default();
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
                } => BoundParams {
                    lo: normal.extend(1.0).to_array(),
                    hi: [
                        (f64::from(offset) - normal.as_dvec3().dot(anchor)) as f32,
                        grown,
                        0.0,
                        glows,
                    ],
                },
            };
        }
        p
    }
}
