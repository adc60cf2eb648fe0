//! The renderer: the passes' pipelines (and their floor tiles' variants)
//! on one descriptor set built from the interface's binding table, the
//! per-pixel buffers they share, the tally, the tile list it sorts before
//! each frame, the output image and its readback. `frame` records every
//! pass through `record_pass`, which brackets its dispatches with
//! timestamps, so no pass goes untimed.

use std::sync::Arc;

use anyhow::{Context as _, Result};
use ash::vk;
use gpu_allocator::MemoryLocation;

use super::passes::{Tiles, Variant};
use super::tiles::{Sorting, TileList};
use super::{check_extent, check_workgroup, CompiledScene, Frame, Params, PassTime, Tally};
use crate::vulkan::{
    Buffer, BufferDesc, Commands, ComputePipeline, DescriptorSet, Device, Image, ImageDesc,
    PipelineDesc, TimestampPool,
};
use marcher_interface::bindings::{Binding, Kind};

use marcher_interface::blocks::{Push, PUSH_BYTES, TALLY_BYTES};

struct Pass {
    name: &'static str,
    tiles: Tiles,
    pipeline: ComputePipeline,
    /// The variant, and which of the pass's tiles it takes.
    variant: Option<(ComputePipeline, Variant)>,
}

/// An image of the renderer's size that a frame's composite pass writes in
/// place of the renderer's own: in the viewer, the swapchain image.
#[derive(Clone, Copy, Debug)]
pub struct Target {
    pub image: vk::Image,
    pub view: vk::ImageView,
    pub extent: vk::Extent2D,
}

pub struct Renderer {
    device: Arc<Device>,
    // Pipelines before the set they use, so they are destroyed first.
    passes: Vec<Pass>,
    set: DescriptorSet,
    image: Image,
    params: Buffer,
    readback: Buffer,
    /// The per-pixel buffers, by binding.
    per_pixel: Vec<(Binding, Buffer)>,
    /// The frame's counters (`Tally`), zeroed before each frame.
    tally: Buffer,
    /// The frame's workgroup tiles (`tiles`), sorted before each frame.
    tile_buffer: Buffer,
    tiles: TileList,
    sorting: Sorting,
    workgroup: [u32; 2],
    samples: u32,
    /// Motion blur's times, each a run of `samples / times` samples with
    /// its own uniform block, `params_stride` bytes apart in `params`.
    times: u32,
    params_stride: u64,
    instrumented: bool,
    /// Whether the compositing pass runs (and its buffers are read back).
    aov: bool,
    /// The view bound as the output image (binding 0).
    bound: vk::ImageView,
    commands: Commands,
    timestamps: Option<TimestampPool>,
}

impl Renderer {
    /// A renderer for a compiled scene at `width` x `height`, dispatched in
    /// workgroups of `workgroup`.
    pub fn new(
        device: &Arc<Device>,
        scene: &CompiledScene,
        [width, height]: [u32; 2],
        workgroup: [u32; 2],
    ) -> Result<Self> {
        check_extent(device, width, height).map_err(anyhow::Error::msg)?;
        check_workgroup(device, workgroup).map_err(anyhow::Error::msg)?;
        let pixels = u64::from(width) * u64::from(height);
        // A binding is used where a pass of this frame reads or writes it
        // (the instrumentation's only where the renderer is instrumented).
        let used = |b: Binding| {
            if b.instrumentation() {
                return scene.instrumented;
            }
            scene.passes.iter().any(|p| {
                super::passes::pass(p.name)
                    .is_some_and(|def| def.reads.contains(&b) || def.writes.contains(&b))
            })
        };

        use vk::DescriptorType as T;
        let types: Vec<vk::DescriptorType> = Binding::ALL
            .iter()
            .map(|b| match b.kind() {
                Kind::StorageImage => T::STORAGE_IMAGE,
                // One block for each of motion blur's times, picked by
                // the offset the set is bound with.
                Kind::Uniform => T::UNIFORM_BUFFER_DYNAMIC,
                Kind::PerPixel { .. } | Kind::Tally | Kind::Tiles => T::STORAGE_BUFFER,
            })
            .collect();
        let set = DescriptorSet::new(device, "frame set", &types)?;
        let mut passes = Vec::new();
        let sorting = if super::tiles::sorted_on(device.adapter.kind) {
            scene.sorting
        } else {
            Sorting::default()
        };
        // Unsorted, every tile is marched: no background pass, no variants.
        let sorted = sorting.regions > 0;
        for p in &scene.passes {
            let def = super::passes::pass(p.name).expect("a pass of the table");
            if def.tiles == Tiles::Empty && !sorted {
                continue;
            }
            let pipeline = |spirv: &[u32]| {
                let start = std::time::Instant::now();
                let made = ComputePipeline::new(
                    device,
                    &PipelineDesc {
                        name: p.name,
                        spirv,
                        set: &set,
                        push_constants: PUSH_BYTES,
                        workgroup,
                    },
                );
                log::debug!(
                    "the driver made `{}`'s pipeline in {:.0} ms",
                    p.name,
                    start.elapsed().as_secs_f64() * 1e3
                );
                made
            };
            let variant = match &p.variant {
                Some((spirv, tiles)) if sorted => Some((pipeline(spirv)?, *tiles)),
                _ => None,
            };
            passes.push(Pass {
                name: p.name,
                tiles: def.tiles,
                pipeline: pipeline(&p.spirv)?,
                variant,
            });
        }

        let image = Image::new(device, &ImageDesc::storage_2d("frame image", width, height))?;
        let block = std::mem::size_of::<Params>() as u64;
        let range = u64::from(device.adapter.limits.max_uniform_buffer_range);
        anyhow::ensure!(
            block <= range,
            "marcher's uniform block is {block} bytes, more than {}'s largest uniform buffer \
             ({range} bytes)",
            device.adapter.name
        );
        let align = device
            .adapter
            .limits
            .min_uniform_buffer_offset_alignment
            .max(1);
        let params_stride = block.div_ceil(align) * align;
        let times = scene.times.max(1);
        let params = Buffer::new(
            device,
            &BufferDesc::uniform("params", params_stride * u64::from(times)),
        )?;
        let readback = Buffer::new(device, &BufferDesc::readback("readback", pixels * 4))?;
        let mut per_pixel = Vec::new();
        let mut tally = None;
        let mut tile_buffer = None;
        let tile_count = u64::from(width.div_ceil(workgroup[0]) * height.div_ceil(workgroup[1]));
        // A storage buffer for a binding, bound.
        let storage = |b: Binding, size: u64, location: MemoryLocation| -> Result<Buffer> {
            let buffer = Buffer::new(
                device,
                &BufferDesc {
                    name: b.label(),
                    size,
                    usage: vk::BufferUsageFlags::STORAGE_BUFFER,
                    location,
                },
            )?;
            set.bind_buffer(b.index(), T::STORAGE_BUFFER, buffer.raw);
            Ok(buffer)
        };
        for b in Binding::ALL {
            match b.kind() {
                Kind::Tiles => {
                    tile_buffer = Some(storage(b, tile_count * 4, MemoryLocation::CpuToGpu)?)
                }
                Kind::Tally => tally = Some(storage(b, TALLY_BYTES, MemoryLocation::GpuToCpu)?),
                Kind::StorageImage => set.bind_storage_image(b.index(), image.view),
                Kind::Uniform => {
                    set.bind_buffer_range(b.index(), T::UNIFORM_BUFFER_DYNAMIC, params.raw, block)
                }
                Kind::PerPixel { bytes } => {
                    // A buffer the frame's passes do not use still has to
                    // be bound: it gets one word. The instrumentation's are
                    // read back.
                    let size = if used(b) { pixels * bytes } else { 16 };
                    let location = if b.read_back() {
                        MemoryLocation::GpuToCpu
                    } else {
                        MemoryLocation::GpuOnly
                    };
                    per_pixel.push((b, storage(b, size, location)?));
                }
            }
        }
        let stamps = 2 * passes.len() as u32 * scene.samples;
        let bound = image.view;
        Ok(Self {
            commands: Commands::new(device, "frame commands")?,
            timestamps: TimestampPool::new(device, "pass timestamps", stamps)?,
            device: device.clone(),
            passes,
            set,
            image,
            params,
            readback,
            per_pixel,
            tally: tally.expect("the table has a tally"),
            tile_buffer: tile_buffer.expect("the table has a tile list"),
            tiles: TileList::default(),
            sorting,
            workgroup,
            samples: scene.samples,
            times,
            params_stride,
            instrumented: scene.instrumented,
            aov: scene.passes.iter().any(|p| p.name == "aov"),
            bound,
        })
    }

    fn buffer(&self, binding: Binding) -> &Buffer {
        &self
            .per_pixel
            .iter()
            .find(|(b, _)| *b == binding)
            .expect("every per-pixel binding has a buffer")
            .1
    }

    /// How many of the last frame's workgroup tiles went to the background
    /// pass alone, no camera ray of theirs coming near the scene (`tiles`).
    pub fn empty_tiles(&self) -> u32 {
        self.tiles.empty()
    }

    /// The passes this renderer dispatches, in order.
    pub fn pass_names(&self) -> Vec<&'static str> {
        self.passes.iter().map(|p| p.name).collect()
    }

    /// The image the passes write (GENERAL layout after `render`).
    pub fn image(&self) -> &Image {
        &self.image
    }

    /// Renders a frame into the renderer's image, or into `target`, and
    /// waits for it, without reading it back (the viewer blits the image or
    /// presents the target). The written image ends in GENERAL layout;
    /// `times` then gives the GPU times. A submission of its own, so that
    /// its timestamps are taken as headless ones are; with `wait`, it waits
    /// on that semaphore (a swapchain image's acquisition) before computing.
    /// Returns the wall-clock milliseconds from submission to completion.
    pub fn render(
        &mut self,
        params: &Params,
        target: Option<Target>,
        wait: Option<vk::Semaphore>,
    ) -> Result<f64> {
        self.render_at(std::slice::from_ref(params), target, wait)
    }

    /// `render` with a block for each of motion blur's times
    /// (`FromScene::shutter`); one block serves them all.
    pub fn render_at(
        &mut self,
        params: &[Params],
        target: Option<Target>,
        wait: Option<vk::Semaphore>,
    ) -> Result<f64> {
        let (image, view) = match target {
            Some(t) if t.extent != self.image.extent => anyhow::bail!(
                "a {}x{} target for a {}x{} renderer",
                t.extent.width,
                t.extent.height,
                self.image.extent.width,
                self.image.extent.height
            ),
            Some(t) => (t.image, t.view),
            None => (self.image.raw, self.image.view),
        };
        if view != self.bound {
            // No submission of this renderer is pending (each is waited for).
            self.set.bind_storage_image(Binding::Output.index(), view);
            self.bound = view;
        }
        self.write_params(params);
        let cmd = self.commands.begin()?;
        self.record_passes(cmd, image);
        let start = std::time::Instant::now();
        let waits: Vec<vk::Semaphore> = wait.into_iter().collect();
        let stages = vec![vk::PipelineStageFlags::COMPUTE_SHADER; waits.len()];
        self.commands
            .submit_and_wait_with(&waits, &stages, &[])
            .context("rendering a frame")?;
        Ok(start.elapsed().as_secs_f64() * 1e3)
    }

    fn write_params(&mut self, all: &[Params]) {
        let vk::Extent2D { width, height } = self.image.extent;
        let sized = |p: &Params| {
            let mut p = *p;
            p.width = width;
            p.height = height;
            if p.image_width == 0 {
                p = p.tile([0, 0], [width, height]);
            }
            p
        };
        assert!(!all.is_empty(), "a frame has a uniform block");
        // One block for every time where one is given.
        let blocks: Vec<Params> = (0..self.times as usize)
            .map(|time| sized(all.get(time).unwrap_or(&all[0])))
            .collect();
        let mut bytes = vec![0u8; (self.params_stride * u64::from(self.times)) as usize];
        for (time, p) in blocks.iter().enumerate() {
            let at = time * self.params_stride as usize;
            bytes[at..at + std::mem::size_of::<Params>()].copy_from_slice(p.as_bytes());
        }
        self.params.write(&bytes);
        // Host writes before the submission are visible to the frame.
        // (Unsorted, the list is every tile in order, written once.)
        if self.sorting.regions > 0 || self.tiles.tiles.is_empty() {
            // Over motion blur's times: each tile as the most any needs.
            self.tiles =
                TileList::sorted_over(&blocks, self.sorting, [width, height], self.workgroup);
            self.tile_buffer
                .write(bytemuck::cast_slice(&self.tiles.tiles));
        }
        self.tally.write(&[0; TALLY_BYTES as usize]);
    }

    /// What the last finished frame counted.
    pub fn tally(&self) -> Tally {
        bytemuck::pod_read_unaligned(&self.tally.mapped()[..TALLY_BYTES as usize])
    }

    /// Renders one frame and reads it back.
    pub fn frame(&mut self, params: &Params) -> Result<Frame> {
        self.frame_at(std::slice::from_ref(params))
    }

    /// `frame` with a block for each of motion blur's times
    /// (`FromScene::shutter`); one block serves them all.
    pub fn frame_at(&mut self, params: &[Params]) -> Result<Frame> {
        let vk::Extent2D { width, height } = self.image.extent;
        if self.bound != self.image.view {
            self.set
                .bind_storage_image(Binding::Output.index(), self.image.view);
            self.bound = self.image.view;
        }
        self.write_params(params);
        let cmd = self.commands.begin()?;
        self.record_passes(cmd, self.image.raw);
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
            tally: self.tally(),
            evals: self.instrumented.then(|| {
                bytemuck::cast_slice::<u8, u32>(&self.buffer(Binding::Counts).mapped()[..size])
                    .to_vec()
            }),
            depth: self.instrumented.then(|| {
                bytemuck::cast_slice::<u8, f32>(&self.buffer(Binding::Depth).mapped()[..size])
                    .to_vec()
            }),
            aov: self.aov.then(|| {
                let read = |b: Binding| {
                    bytemuck::cast_slice::<u8, [f32; 4]>(&self.buffer(b).mapped()[..size * 4])
                        .to_vec()
                };
                super::aov::Buffers {
                    albedo: read(Binding::Albedo),
                    geometry: read(Binding::Geometry),
                }
            }),
        })
    }

    fn stamps(&self) -> Option<&TimestampPool> {
        self.timestamps.as_ref()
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
        self.device.begin_label(cmd, pass.name);
        if let Some(t) = self.stamps() {
            // Lavapipe takes a timestamp's time only when the command queue
            // is next flushed, which a barrier does (and a timestamp of any
            // stage but TOP_OF_PIPE, before itself): without this barrier
            // the opening stamp would read the time after the dispatch, and
            // every pass would show the next one's time. On a GPU it waits
            // for nothing (the last pass's barrier already did).
            t.write(cmd, stamp, vk::PipelineStageFlags::COMPUTE_SHADER);
            // SAFETY: cmd is recording outside a render pass.
            unsafe {
                self.device.raw.cmd_pipeline_barrier(
                    cmd,
                    vk::PipelineStageFlags::COMPUTE_SHADER,
                    vk::PipelineStageFlags::COMPUTE_SHADER,
                    vk::DependencyFlags::empty(),
                    &[],
                    &[],
                    &[],
                );
            }
        }
        // The stretch of the tile list the pass covers, a workgroup a tile
        // (rows of at most 65535, the least limit a device may have).
        let all = self.tiles.tiles.len() as u32;
        let (first, count) = match pass.tiles {
            Tiles::Marched => (0, self.tiles.marched),
            Tiles::Empty => (self.tiles.marched, self.tiles.empty()),
            Tiles::All => (0, all),
        };
        // The variant takes the part of them the host found it serves.
        let split = match pass.variant {
            Some((_, Variant::CameraRaysPassBoxes)) => self.tiles.boxes.clamp(first, first + count),
            Some((_, Variant::ShadowRaysPassBoxes)) => {
                self.tiles.shadowed.clamp(first, first + count)
            }
            None => first + count,
        };
        let dispatch = |pipeline: &ComputePipeline, from: u32, to: u32| {
            let count = to - from;
            if count > 0 {
                let row = count.min(65535);
                let push = Push {
                    sample_index: sample,
                    tile_first: from,
                    tile_count: count,
                };
                pipeline.dispatch_groups(
                    cmd,
                    bytemuck::bytes_of(&push),
                    [row, count.div_ceil(row)],
                );
            }
        };
        dispatch(&pass.pipeline, first, split);
        if let Some((variant, _)) = &pass.variant {
            dispatch(variant, split, first + count);
        }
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

    /// A barrier on the renderer's own output image.
    pub fn image_barrier(
        &self,
        src: vk::AccessFlags,
        dst: vk::AccessFlags,
        old: vk::ImageLayout,
        new: vk::ImageLayout,
    ) -> vk::ImageMemoryBarrier<'static> {
        Image::barrier(self.image.raw, src, dst, old, new)
    }

    /// The output image made writable, then every pass for every sample.
    fn record_passes(&self, cmd: vk::CommandBuffer, image: vk::Image) {
        // From the compute stage, which is where a submission waits for a
        // swapchain image: the layout change comes after that wait.
        let to_general = Image::barrier(
            image,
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
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &[to_general],
            );
        }
        // Every pass's pipeline has the same set layout and push-constant
        // range, so one bind serves them all (for each of motion blur's
        // times, at its block).
        let per_time = (self.samples / self.times).max(1);
        let mut stamp = 0;
        for sample in 0..self.samples {
            if sample % per_time == 0 {
                if let Some(first) = self.passes.first() {
                    let offset = u64::from(sample / per_time) * self.params_stride;
                    first.pipeline.bind_set_at(cmd, &self.set, &[offset as u32]);
                }
            }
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
