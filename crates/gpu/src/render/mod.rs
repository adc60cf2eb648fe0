//! Rendering a scene: a frame is a sequence of compute passes (`passes`:
//! background, primary march, shadows, ambient occlusion, reflections,
//! compositing passes, composite), only those the scene needs, each
//! dispatched over the workgroup tiles it runs on (`tiles`) and timed on its
//! own; the image is read back with the GPU time of every pass, the tally
//! and, where asked for, counts, depths and the compositing buffers
//! (`Frame`, `aov`). `params` makes the uniform block of a scene,
//! `CompiledScene` holds the passes' SPIR-V, `Renderer` runs them, and the
//! `probe` evaluates a scene's distance at given points, for tests.

pub mod aov;
pub use marcher_interface::bindings;
pub mod params;
pub mod passes;
pub mod probe;
mod renderer;
pub mod tiles;

pub use marcher_interface::blocks::Tally;
pub use params::{FromScene, Params};
pub use passes::{compile as compile_passes, pass_names, PassShader};
pub use probe::Probe;
pub use renderer::{Renderer, Target};

use anyhow::Result;

use crate::vulkan::Device;
use marcher_scene::Scene;

/// The default workgroup: 64 invocations, a multiple of every common
/// subgroup size (lavapipe's is 8).
pub const DEFAULT_WORKGROUP: [u32; 2] = [8, 8];

/// A scene compiled: everything a renderer needs of it, at no image size.
/// A renderer is made from one, an extent and a workgroup.
#[derive(Clone, Debug)]
pub struct CompiledScene {
    /// The passes, in dispatch order, compiled for the scene.
    pub passes: Vec<PassShader>,
    /// Samples per pixel (anti-aliasing's at each of motion blur's times):
    /// each runs every pass once.
    pub samples: u32,
    /// Motion blur's times per frame (1 without it): the samples are in as
    /// many runs, each with its own uniform block.
    pub times: u32,
    /// Whether the shaders count distance evaluations per pixel and write
    /// each pixel's depth (compiled in only then, so that measuring costs
    /// nothing otherwise).
    pub instrumented: bool,
    /// What sorting the frame's tiles takes (`tiles`).
    pub sorting: tiles::Sorting,
    /// Says "same code": equal for two compiles exactly when their SPIR-V
    /// is, so a scene whose change only moves uniforms keeps its pipelines.
    pub key: CodeKey,
}

/// What decides a scene's code: the generated source, the samples per
/// pixel, the instrumentation and the passes.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct CodeKey {
    source: String,
    samples: u32,
    instrumented: bool,
    /// The passes dispatched (what turns a pass on need not be in the
    /// source: `--aov`'s is not).
    passes: Vec<&'static str>,
}

impl CodeKey {
    /// The key of a scene's code, without compiling it.
    pub fn of(scene: &Scene, instrumented: bool) -> Self {
        Self {
            source: scene.generate().source,
            samples: scene.samples(),
            instrumented,
            passes: passes::pass_names(scene),
        }
    }
}

impl CompiledScene {
    /// Compiles the passes a scene needs.
    pub fn new(scene: &Scene) -> Result<Self> {
        Self::with(scene, false)
    }

    /// As `new`, instrumented (evaluation counts and depth) or not.
    pub fn with(scene: &Scene, instrumented: bool) -> Result<Self> {
        Ok(Self {
            passes: passes::compile(scene, instrumented)?,
            samples: scene.samples(),
            times: scene.shutter_times(0.0).len() as u32,
            instrumented,
            sorting: passes::sorting(scene),
            key: CodeKey::of(scene, instrumented),
        })
    }
}

/// GPU time of one pass in a frame, over all its samples.
#[derive(Clone, Debug, PartialEq)]
pub struct PassTime {
    pub name: &'static str,
    pub ms: f64,
}

/// One rendered frame, read back to the host.
#[derive(Clone, Debug)]
pub struct Frame {
    pub width: u32,
    pub height: u32,
    /// RGBA8, rows top to bottom, tightly packed.
    pub rgba: Vec<u8>,
    /// GPU time from the first pass's start to the last one's end, where
    /// the device has timestamps.
    pub gpu_ms: Option<f64>,
    /// Each pass's GPU time, in dispatch order (empty without timestamps).
    pub passes: Vec<PassTime>,
    /// What the frame counted that makes it less than trustworthy.
    pub tally: Tally,
    /// Distance evaluations per pixel, where the renderer is instrumented.
    pub evals: Option<Vec<u32>>,
    /// Distance along each pixel's centre ray (-1 for a miss), likewise.
    pub depth: Option<Vec<f32>>,
    /// The compositing passes' buffers, where the scene was compiled with
    /// them (`--aov`).
    pub aov: Option<aov::Buffers>,
}

impl Frame {
    /// Pixels whose colour came out NaN or infinite (alpha 0).
    pub fn invalid_pixels(&self) -> usize {
        self.rgba.chunks(4).filter(|p| p[3] == 0).count()
    }
}

/// The most pixels a frame may have on this device: its largest storage
/// buffer must hold each per-pixel buffer (16 bytes a pixel at most; on
/// lavapipe, 128 MiB: 8.4 million pixels, a little more than 3840x2160).
pub fn max_pixels(device: &Device) -> u64 {
    u64::from(device.adapter.limits.max_storage_buffer_range) / bindings::most_bytes_per_pixel()
}

/// Checks an image size against the device before anything is allocated.
pub fn check_extent(device: &Device, width: u32, height: u32) -> Result<(), String> {
    let max = device.adapter.limits.max_image_dimension2_d;
    if width == 0 || height == 0 {
        return Err(format!("the image size {width}x{height} is empty"));
    }
    if width > max || height > max {
        return Err(format!(
            "the image size {width}x{height} is beyond this device's limit of {max} pixels a side \
             ({})",
            device.adapter.name
        ));
    }
    // Each per-pixel buffer is bound whole (see `max_pixels`).
    let bytes = u64::from(width) * u64::from(height) * bindings::most_bytes_per_pixel();
    let range = u64::from(device.adapter.limits.max_storage_buffer_range);
    if bytes > range {
        return Err(format!(
            "the image size {width}x{height} needs {} MB per-pixel buffers, beyond the largest \
             storage buffer of {} ({} MB, so at most {} pixels)",
            bytes / 1_000_000,
            device.adapter.name,
            range / 1_000_000,
            max_pixels(device)
        ));
    }
    Ok(())
}

/// Checks a workgroup size against the device's compute limits.
pub fn check_workgroup(device: &Device, [x, y]: [u32; 2]) -> Result<(), String> {
    let limits = &device.adapter.limits;
    let [max_x, max_y, _] = limits.max_compute_work_group_size;
    let max_inv = limits.max_compute_work_group_invocations;
    if x == 0 || y == 0 {
        return Err(format!("the workgroup {x}x{y} is empty"));
    }
    if x > max_x || y > max_y {
        return Err(format!(
            "the workgroup {x}x{y} is beyond this device's maxComputeWorkGroupSize of {max_x}x{max_y}"
        ));
    }
    if u64::from(x) * u64::from(y) > u64::from(max_inv) {
        return Err(format!(
            "the workgroup {x}x{y} has {} invocations, beyond this device's \
             maxComputeWorkGroupInvocations of {max_inv}",
            u64::from(x) * u64::from(y)
        ));
    }
    Ok(())
}
