//! The uniform block every pass reads, laid out as std140 (vec4s only, so
//! Rust and GLSL agree without padding rules). Mirrors `shaders/inc/params.glsl`.

use bytemuck::{Pod, Zeroable};

pub const MAX_LIGHTS: usize = 8;
pub const MAX_MATERIALS: usize = 16;
pub const MAX_LEVEL_COLORS: usize = 6;

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct LightParams {
    /// xyz: position, or direction of travel; w: 0 point, 1 directional.
    pub pos: [f32; 4],
    /// rgb: colour times intensity.
    pub color: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct MaterialParams {
    /// rgb: colour; a: emission.
    pub color: [f32; 4],
    /// rgb: a texture's second colour; a: reflectivity.
    pub other: [f32; 4],
    /// ambient, diffuse, specular multipliers; shininess (0: the scene's).
    pub coeffs: [f32; 4],
    /// texture scale, glows (0/1), fractal level colour count, -.
    pub extra: [f32; 4],
    pub levels: [[f32; 4]; MAX_LEVEL_COLORS],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct Params {
    /// xyz: eye; w: tan(horizontal fov / 2).
    pub cam_pos: [f32; 4],
    pub cam_right: [f32; 4],
    pub cam_up: [f32; 4],
    pub cam_fwd: [f32; 4],
    /// ambient, diffuse, specular, shininess.
    pub phong: [f32; 4],
    /// hit epsilon, max ray length, normal epsilon, time.
    pub march: [f32; 4],
    /// rgb: glow colour; a: intensity.
    pub glow: [f32; 4],
    /// glow radius, attenuation coefficient, shadow k, AO distance.
    pub effects: [f32; 4],
    /// AO strength, hit epsilon per unit of pixel footprint, shadow epsilon
    /// (0: the hit epsilon), -.
    pub effects2: [f32; 4],
    pub background: [f32; 4],
    /// max steps, shadow max steps, width, height.
    pub counts: [u32; 4],
    pub lights: [LightParams; MAX_LIGHTS],
    pub materials: [MaterialParams; MAX_MATERIALS],
}

impl Params {
    pub fn as_bytes(&self) -> &[u8] {
        bytemuck::bytes_of(self)
    }
}

// The GLSL block's size: 11 vec4s, 2 per light, 10 per material.
const _: () =
    assert!(std::mem::size_of::<Params>() == 16 * (11 + 2 * MAX_LIGHTS + 10 * MAX_MATERIALS));
