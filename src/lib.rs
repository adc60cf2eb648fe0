//! marcher: sphere tracing of signed distance function scenes in a Vulkan
//! compute shader.
//!
//! Data flows one way: a `scene::Scene` is read and checked, the renderer
//! makes `render::Params` of it for a time and size, and the
//! `render::Renderer` dispatches the compute passes over the `vulkan` layer
//! and reads the image back; `output` writes it. See docs/architecture.md.

#![warn(clippy::undocumented_unsafe_blocks)]

// Links the glslang archives that Debian's shaderc needs (see the crate).
use glslang_link as _;

pub mod app;
pub mod check;
pub mod cli;
pub mod clip;
pub mod error;
pub mod interrupt;
pub mod job;
pub mod limits;
pub mod output;
pub mod profile;
pub mod render;
pub mod scene;
pub mod shader_compile;
pub mod view;
pub mod vulkan;
