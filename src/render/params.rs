//! The uniform block every pass reads, laid out as std140 (vec4s only, so
//! Rust and GLSL agree without padding rules). Mirrors `shaders/inc/params.glsl`.

use bytemuck::{Pod, Zeroable};

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct Params {
    /// xyz: eye; w: tan(horizontal fov / 2).
    pub cam_pos: [f32; 4],
    pub cam_right: [f32; 4],
    pub cam_up: [f32; 4],
    pub cam_fwd: [f32; 4],
    pub light_pos: [f32; 4],
    pub light_color: [f32; 4],
    /// rgb: glow colour; a: intensity.
    pub glow: [f32; 4],
    /// ambient, diffuse, specular, shininess.
    pub phong: [f32; 4],
    /// hit epsilon, max ray length, glow radius, attenuation coefficient.
    pub march: [f32; 4],
    /// penumbra k, -, -, -.
    pub shadow: [f32; 4],
    /// max steps, shadow max steps, width, height.
    pub counts: [u32; 4],
    /// shadows on, attenuation on, glow on, -.
    pub flags: [u32; 4],
}

impl Params {
    pub fn as_bytes(&self) -> &[u8] {
        bytemuck::bytes_of(self)
    }
}

/// The GLSL block's size, checked against the Rust struct at compile time.
const _: () = assert!(std::mem::size_of::<Params>() == 12 * 16);
