//! marcher's GPU layer: `vulkan`, one file per Vulkan object (RAII, debug
//! labels, validation), and `render`, the passes of a frame over a scene's
//! compiled shaders: the uniform block made of a scene, the renderer that
//! dispatches and times each pass, and the probe that tests distances.
//!
//! It uses the scene and the GPU interface below it; the program above it
//! writes files, parses flags and opens windows.

#![warn(clippy::undocumented_unsafe_blocks)]

pub mod render;
pub mod vulkan;
