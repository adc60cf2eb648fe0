//! What marcher's shaders and its CPU side agree on, defined once: the
//! limits arrays are sized by (`limits`), the descriptor set's bindings and
//! per-pixel buffers (`bindings`), the uniform block, the frame's counters
//! and the push constants (`blocks`, laid out by `layout`), the shader sources with the SPIR-V
//! `build.rs` compiled of them (`shaders`), and the compiler every shader
//! goes through (`shader_compile`), which gives each compile the limits and
//! bindings as `#define`s and the generated declarations as includes.
//!
//! The lowest layer: it knows nothing of scenes or of Vulkan.

// Links the glslang archives that Debian's shaderc needs (see the crate).
use glslang_link as _;

pub mod bindings;
pub mod blocks;
pub mod layout;
pub mod limits;
pub mod shader_compile;
pub mod shaders;
