//! marcher: sphere tracing of signed distance function scenes in a Vulkan
//! compute shader.
//!
//! Data flows one way: a `scene::Scene` gives `render::Params` for a time and
//! size; the `render::Renderer` dispatches the compute shader over the
//! `vulkan` layer and reads the image back; `output` writes it.

// Links the glslang archives that Debian's shaderc needs (see the crate).
use glslang_link as _;

pub mod app;
pub mod cli;
pub mod error;
pub mod interrupt;
pub mod limits;
pub mod output;
pub mod profile;
pub mod render;
pub mod scene;
pub mod shader_compile;
pub mod view;
pub mod vulkan;
