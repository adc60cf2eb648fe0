//! The renderer: the passes' pipelines on one descriptor set, the G-buffer
//! they share, the output image and its readback. `frame` records every
//! pass through `record_pass`, which brackets the dispatch with
//! timestamps, so no pass goes untimed.

use std::sync::Arc;

use anyhow::{Context as _, Result};
use ash::vk;
use gpu_allocator::MemoryLocation;

use super::{check_extent, check_workgroup, Frame, Params, PassTime, RenderDesc};
use crate::vulkan::{
    Buffer, BufferDesc, Commands, ComputePipeline, DescriptorSet, Device, Image, ImageDesc,
    PipelineDesc, TimestampPool,
};

/// Bytes per pixel of each per-pixel buffer, by binding (see frame.glsl).
const COUNTS: u64 = 4;
const GBUFFER: u64 = 48;
const VISIBILITY: u64 = 32;
const OCCLUSION: u64 = 4;
const REFLECTED: u64 = 16;
const ACCUM: u64 = 16;
const DEPTH: u64 = 4;

struct Pass {
    name: &'static str,
    pipeline: ComputePipeline,
}

pub struct Renderer {
    device: Arc<Device>,
    // Pipelines before the set they use, so they are destroyed first.
    passes: Vec<Pass>,
    set: DescriptorSet,
    image: Image,
    params: Buffer,
    readback: Buffer,
    counts: Buffer,
    depth: Buffer,
    _per_pixel: Vec<Buffer>,
    samples: u32,
    instrumented: bool,
    /// Whether frames write timestamps (see `set_timing`).
    timing: bool,
    commands: Commands,
    timestamps: Option<TimestampPool>,
}

impl Renderer {
    pub fn new(device: &Arc<Device>, desc: &RenderDesc) -> Result<Self> {
        check_extent(device, desc.width, desc.height).map_err(anyhow::Error::msg)?;
        check_workgroup(device, desc.workgroup).map_err(anyhow::Error::msg)?;
        let pixels = u64::from(desc.width) * u64::from(desc.height);
        let has = |name: &str| desc.passes.iter().any(|p| p.name == name);

        use vk::DescriptorType as T;
        let set = DescriptorSet::new(
            device,
            "frame set",
            &[
                T::STORAGE_IMAGE,
                T::UNIFORM_BUFFER,
                T::STORAGE_BUFFER,
                T::STORAGE_BUFFER,
                T::STORAGE_BUFFER,
                T::STORAGE_BUFFER,
                T::STORAGE_BUFFER,
                T::STORAGE_BUFFER,
                T::STORAGE_BUFFER,
            ],
        )?;
        let mut passes = Vec::new();
        for p in &desc.passes {
            let pipeline = ComputePipeline::new(
                device,
                &PipelineDesc {
                    name: p.name,
                    spirv: &p.spirv,
                    set: &set,
                    push_constants: 4,
                    workgroup: desc.workgroup,
                },
            )?;
            passes.push(Pass {
                name: p.name,
                pipeline,
            });
        }

        let image = Image::new(
            device,
            &ImageDesc::storage_2d("frame image", desc.width, desc.height),
        )?;
        let params = Buffer::new(
            device,
            &BufferDesc::uniform("params", std::mem::size_of::<Params>() as u64),
        )?;
        let readback = Buffer::new(device, &BufferDesc::readback("readback", pixels * 4))?;
        // A buffer the frame's passes do not use still has to be bound: it
        // gets one word.
        let storage = |name: &str, bytes: u64, used: bool, location| {
            Buffer::new(
                device,
                &BufferDesc {
                    name,
                    size: if used { pixels * bytes } else { 16 },
                    usage: vk::BufferUsageFlags::STORAGE_BUFFER,
                    location,
                },
            )
        };
        let counts = storage(
            "evaluation counts",
            COUNTS,
            desc.instrumented,
            MemoryLocation::GpuToCpu,
        )?;
        let depth = storage("depth", DEPTH, desc.instrumented, MemoryLocation::GpuToCpu)?;
        let per_pixel = vec![
            storage("g-buffer", GBUFFER, true, MemoryLocation::GpuOnly)?,
            storage(
                "visibility",
                VISIBILITY,
                has("shadow"),
                MemoryLocation::GpuOnly,
            )?,
            storage("occlusion", OCCLUSION, has("ao"), MemoryLocation::GpuOnly)?,
            storage(
                "reflected",
                REFLECTED,
                has("reflect"),
                MemoryLocation::GpuOnly,
            )?,
            storage("accumulation", ACCUM, true, MemoryLocation::GpuOnly)?,
        ];
        set.bind_storage_image(0, image.view);
        set.bind_buffer(1, T::UNIFORM_BUFFER, params.raw);
        set.bind_buffer(2, T::STORAGE_BUFFER, counts.raw);
        for (i, b) in per_pixel.iter().enumerate() {
            set.bind_buffer(3 + i as u32, T::STORAGE_BUFFER, b.raw);
        }
        set.bind_buffer(8, T::STORAGE_BUFFER, depth.raw);
        let stamps = 2 * passes.len() as u32 * desc.samples;
        Ok(Self {
            commands: Commands::new(device, "frame commands")?,
            timestamps: TimestampPool::new(device, "pass timestamps", stamps)?,
            device: device.clone(),
            passes,
            set,
            image,
            params,
            readback,
            counts,
            depth,
            _per_pixel: per_pixel,
            samples: desc.samples,
            instrumented: desc.instrumented,
            timing: true,
        })
    }

    pub fn device(&self) -> &Arc<Device> {
        &self.device
    }

    /// The passes this renderer dispatches, in order.
    pub fn pass_names(&self) -> Vec<&'static str> {
        self.passes.iter().map(|p| p.name).collect()
    }

    /// The image the passes write (GENERAL layout after `record_into`).
    pub fn image(&self) -> &Image {
        &self.image
    }

    /// Renders a frame into the image and waits for it, without reading it
    /// back (the viewer blits it). The image ends in GENERAL layout; `times`
    /// then gives the GPU times. A submission of its own, so that its
    /// timestamps are taken as headless ones are.
    /// Returns the wall-clock milliseconds from submission to completion.
    pub fn render(&mut self, params: &Params) -> Result<f64> {
        self.write_params(params);
        let cmd = self.commands.begin()?;
        self.record_passes(cmd);
        let start = std::time::Instant::now();
        self.commands
            .submit_and_wait()
            .context("rendering a frame")?;
        Ok(start.elapsed().as_secs_f64() * 1e3)
    }

    fn write_params(&mut self, params: &Params) {
        let vk::Extent2D { width, height } = self.image.extent;
        let mut params = *params;
        params.counts[2] = width;
        params.counts[3] = height;
        self.params.write(params.as_bytes());
    }

    /// Renders one frame and reads it back.
    pub fn frame(&mut self, params: &Params) -> Result<Frame> {
        let vk::Extent2D { width, height } = self.image.extent;
        self.write_params(params);
        let cmd = self.commands.begin()?;
        self.record_passes(cmd);
        self.record_readback(cmd);
        self.commands
            .submit_and_wait()
            .context("rendering a frame")?;
        let (gpu_ms, passes) = self.times()?;
        let size = (width * height * 4) as usize;
        Ok(Frame {
            width,
            height,
            rgba: self.readback.mapped()[..size].to_vec(),
            gpu_ms,
            passes,
            evals: self
                .instrumented
                .then(|| bytemuck::cast_slice::<u8, u32>(&self.counts.mapped()[..size]).to_vec()),
            depth: self
                .instrumented
                .then(|| bytemuck::cast_slice::<u8, f32>(&self.depth.mapped()[..size]).to_vec()),
        })
    }

    /// Turns timestamps off and on. Lavapipe (Mesa 22.3) keeps some 37 KB
    /// for every timestamp written, for good, so a viewer that runs for
    /// hours writes them only while they are shown.
    pub fn set_timing(&mut self, on: bool) {
        self.timing = on;
    }

    fn stamps(&self) -> Option<&TimestampPool> {
        self.timestamps.as_ref().filter(|_| self.timing)
    }

    /// The last finished frame's GPU time, in total and per pass.
    pub fn times(&self) -> Result<(Option<f64>, Vec<PassTime>)> {
        let Some(t) = self.stamps() else {
            return Ok((None, vec![]));
        };
        let ns = t.read_ns()?;
        let mut passes: Vec<PassTime> = self
            .passes
            .iter()
            .map(|p| PassTime {
                name: p.name,
                ms: 0.0,
            })
            .collect();
        for (k, pair) in ns.chunks(2).enumerate() {
            passes[k % self.passes.len()].ms += (pair[1] - pair[0]).max(0.0) / 1e6;
        }
        let total = (ns[ns.len() - 1] - ns[0]).max(0.0) / 1e6;
        Ok((Some(total), passes))
    }

    /// Debug label, timestamps around the dispatch, and a barrier that
    /// makes its writes visible to the next pass: what every pass gets. The
    /// closing timestamp comes after the barrier, so that the pass is timed
    /// to its completion even where a driver (lavapipe) writes a
    /// BOTTOM_OF_PIPE timestamp as soon as a dispatch is queued.
    fn record_pass(&self, cmd: vk::CommandBuffer, pass: &Pass, sample: u32, stamp: u32) {
        let vk::Extent2D { width, height } = self.image.extent;
        self.device.begin_label(cmd, pass.name);
        if let Some(t) = self.stamps() {
            t.write(cmd, stamp, vk::PipelineStageFlags::TOP_OF_PIPE);
        }
        pass.pipeline
            .dispatch(cmd, &sample.to_le_bytes(), width, height);
        // Toward the next pass, and toward the copy or blit of the image
        // after the last one.
        let barrier = vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::SHADER_WRITE)
            .dst_access_mask(
                vk::AccessFlags::SHADER_READ
                    | vk::AccessFlags::SHADER_WRITE
                    | vk::AccessFlags::TRANSFER_READ,
            );
        // SAFETY: cmd is recording outside a render pass.
        unsafe {
            self.device.raw.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::PipelineStageFlags::COMPUTE_SHADER | vk::PipelineStageFlags::TRANSFER,
                vk::DependencyFlags::empty(),
                &[barrier],
                &[],
                &[],
            );
        }
        if let Some(t) = self.stamps() {
            t.write(cmd, stamp + 1, vk::PipelineStageFlags::BOTTOM_OF_PIPE);
        }
        self.device.end_label(cmd);
    }

    /// A barrier on the output image.
    pub fn image_barrier(
        &self,
        src: vk::AccessFlags,
        dst: vk::AccessFlags,
        old: vk::ImageLayout,
        new: vk::ImageLayout,
    ) -> vk::ImageMemoryBarrier<'static> {
        vk::ImageMemoryBarrier::default()
            .src_access_mask(src)
            .dst_access_mask(dst)
            .old_layout(old)
            .new_layout(new)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(self.image.raw)
            .subresource_range(Image::color_range())
    }

    /// The image made writable, then every pass for every sample.
    fn record_passes(&self, cmd: vk::CommandBuffer) {
        let to_general = self.image_barrier(
            vk::AccessFlags::empty(),
            vk::AccessFlags::SHADER_WRITE,
            vk::ImageLayout::UNDEFINED,
            vk::ImageLayout::GENERAL,
        );
        // SAFETY: cmd is recording; every handle is owned by self and alive.
        unsafe {
            if let Some(t) = self.stamps() {
                t.reset(cmd);
            }
            self.device.raw.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::TOP_OF_PIPE,
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &[to_general],
            );
        }
        // Every pass's pipeline has the same set layout and push-constant
        // range, so one bind serves them all.
        if let Some(first) = self.passes.first() {
            first.pipeline.bind_set(cmd, &self.set);
        }
        let mut stamp = 0;
        for sample in 0..self.samples {
            for pass in &self.passes {
                self.record_pass(cmd, pass, sample, stamp);
                stamp += 2;
            }
        }
    }

    /// The image copied to the readback buffer, visible to the host.
    fn record_readback(&self, cmd: vk::CommandBuffer) {
        let d = &self.device.raw;
        let to_transfer = self.image_barrier(
            vk::AccessFlags::SHADER_WRITE,
            vk::AccessFlags::TRANSFER_READ,
            vk::ImageLayout::GENERAL,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
        );
        let to_host = vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::TRANSFER_WRITE | vk::AccessFlags::SHADER_WRITE)
            .dst_access_mask(vk::AccessFlags::HOST_READ);
        let copy = Image::whole_copy(self.image.extent);
        // SAFETY: cmd is recording; every handle is owned by self and alive.
        unsafe {
            d.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::PipelineStageFlags::TRANSFER,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &[to_transfer],
            );
            d.cmd_copy_image_to_buffer(
                cmd,
                self.image.raw,
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                self.readback.raw,
                &[copy],
            );
            d.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::TRANSFER | vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &[to_host],
                &[],
                &[],
            );
        }
    }
}
