//! The renderer: a frame is a sequence of compute passes (primary march,
//! shadows, ambient occlusion, reflections, composite), only those the
//! scene needs, each dispatched and timed on its own; the image is read
//! back with the GPU time of every pass.

pub mod aov;
pub mod bindings;
pub mod params;
pub mod passes;
pub mod probe;
mod renderer;
pub mod tiles;

pub use params::Params;
pub use passes::{compile as compile_passes, pass_names, PassShader};
pub use probe::Probe;
pub use renderer::{Renderer, Target};

use anyhow::Result;

use crate::scene::Scene;
use crate::vulkan::Device;

/// The default workgroup: 64 invocations, a multiple of every common
/// subgroup size (lavapipe's is 8).
pub const DEFAULT_WORKGROUP: [u32; 2] = [8, 8];

/// A scene compiled: everything a renderer needs of it, at no image size.
/// A renderer is made from one, an extent and a workgroup.
#[derive(Clone, Debug)]
pub struct CompiledScene {
    /// The passes, in dispatch order, compiled for the scene.
    pub passes: Vec<PassShader>,
    /// Anti-aliasing samples per pixel: each runs every pass once.
    pub samples: u32,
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

/// What a frame counts as it renders (the pixels' first sample): rays
/// that ran out of steps, and pixels whose colour came out NaN or
/// infinite. A ray that runs out of steps next to a surface (within two
/// pixel widths) is shaded as a hit; the others are shown as misses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Tally {
    /// Rays out of steps far from any surface: shown as background.
    pub exhausted_misses: u32,
    /// Rays out of steps next to a surface: shaded as hits.
    pub exhausted_hits: u32,
    pub nonfinite_pixels: u32,
    /// Evaluations of a `Glsl` node that returned NaN or infinity (taken
    /// as no surface there).
    pub nonfinite_distances: u32,
    /// Pixels with a shadow ray out of steps before its light (blocked
    /// next to geometry, lit otherwise).
    pub exhausted_shadows: u32,
    /// Hit pixels whose normal turns by more than 10 degrees, and whose
    /// gradient grows by a third, with taps ten times closer: taps that
    /// straddle a feature thinner than they are apart. Counted only by an
    /// instrumented renderer (`check`, `profile`), 0 otherwise.
    pub unstable_normals: u32,
    /// Rays that hit where they started: the eye inside a solid, or within
    /// the hit epsilon of a surface (an epsilon larger than the scene).
    pub hits_at_start: u32,
}

impl Tally {
    /// The frame's warnings, one line each, for `pixels` pixels (empty when
    /// the frame can be trusted on these counts).
    pub fn warnings(&self, pixels: u64) -> Vec<String> {
        let share = |n: u32| 100.0 * f64::from(n) / pixels.max(1) as f64;
        let mut v = Vec::new();
        let out = self.exhausted_misses + self.exhausted_hits;
        if out > 0 {
            v.push(format!(
                "{out} {} ({:.2}% of pixels) ran out of steps before reaching a surface or their \
                 length: {} next to a surface were shaded as hits, {} shown as background; more \
                 `march.max_steps` (or a larger hit epsilon) would settle them",
                if out == 1 { "ray" } else { "rays" },
                share(out),
                self.exhausted_hits,
                self.exhausted_misses
            ));
        }
        if u64::from(self.hits_at_start) * 2 > pixels {
            v.push(format!(
                "{} rays ({:.2}% of pixels) hit where they started: the eye is inside a solid, or \
                 within the hit epsilon of a surface (an epsilon larger than the scene's \
                 features makes every ray hit at once)",
                self.hits_at_start,
                share(self.hits_at_start)
            ));
        }
        if self.exhausted_shadows > 0 {
            v.push(format!(
                "{} {} ({:.2}%) had a shadow ray run out of steps before its light (blocked \
                 next to geometry, lit otherwise); more `march.shadow_steps` would settle them",
                self.exhausted_shadows,
                if self.exhausted_shadows == 1 {
                    "pixel"
                } else {
                    "pixels"
                },
                share(self.exhausted_shadows)
            ));
        }
        if self.nonfinite_distances > 0 {
            v.push(format!(
                "a Glsl node returned NaN or infinity at {} evaluations (taken as no surface \
                 there); its distance function is not defined everywhere",
                self.nonfinite_distances
            ));
        }
        if self.nonfinite_pixels > 0 {
            v.push(format!(
                "{} {} ({:.2}%) came out NaN or infinite (transparent in the PNG)",
                self.nonfinite_pixels,
                if self.nonfinite_pixels == 1 {
                    "pixel"
                } else {
                    "pixels"
                },
                share(self.nonfinite_pixels)
            ));
        }
        v
    }

    /// The sum of two frames' counts.
    pub fn add(&mut self, other: &Tally) {
        self.exhausted_misses += other.exhausted_misses;
        self.exhausted_hits += other.exhausted_hits;
        self.nonfinite_pixels += other.nonfinite_pixels;
        self.nonfinite_distances += other.nonfinite_distances;
        self.exhausted_shadows += other.exhausted_shadows;
        self.unstable_normals += other.unstable_normals;
        self.hits_at_start += other.hits_at_start;
    }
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
