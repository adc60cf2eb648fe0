//! marcher: sphere tracing of signed distance function scenes in a Vulkan
//! compute shader.
//!
//! This crate is the program: the command line, the commands, the viewer,
//! the profiler, render jobs and the files they write. The layers below are
//! crates of their own, re-exported here under the names the program uses:
//! `interface` (what the shaders and the CPU agree on), `scene` (read,
//! checked, turned into GLSL), and `render` and `vulkan` (the GPU layer).
//! Data flows one way: a `scene::Scene` is read and checked, the renderer
//! makes `render::Params` of it for a time and size, and the
//! `render::Renderer` dispatches the compute passes over the `vulkan` layer
//! and reads the image back; `output` writes it. See docs/architecture.md.

#![warn(clippy::undocumented_unsafe_blocks)]

pub use marcher_gpu::{render, vulkan};
pub use marcher_interface as interface;
pub use marcher_scene as scene;

pub mod aov;
pub mod app;
pub mod check;
pub mod cli;
pub mod clip;
pub mod error;
pub mod interrupt;
pub mod job;
pub mod output;
pub mod profile;
pub mod view;
