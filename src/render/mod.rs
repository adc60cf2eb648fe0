//! The renderer: owns the pipeline, the storage image and the buffers, and
//! turns frame parameters into pixels and a GPU time.

pub mod params;
pub mod probe;

pub use params::Params;
pub use probe::Probe;

use std::sync::Arc;

use anyhow::{Context as _, Result};
use ash::vk;

use crate::scene::Scene;
use crate::vulkan::{
    Buffer, BufferDesc, Commands, ComputePipeline, Device, Image, ImageDesc, PipelineDesc,
    TimestampPool,
};

/// The default workgroup: 64 invocations, a multiple of every common
/// subgroup size (lavapipe's is 8).
pub const DEFAULT_WORKGROUP: [u32; 2] = [8, 8];

/// What a renderer is made for.
#[derive(Clone, Debug)]
pub struct RenderDesc {
    pub width: u32,
    pub height: u32,
    pub workgroup: [u32; 2],
    /// SPIR-V of the frame's compute shader.
    pub spirv: Vec<u32>,
    /// Whether the shader counts distance evaluations per pixel (compiled
    /// in only then, so counting costs nothing otherwise).
    pub count_evals: bool,
}

impl RenderDesc {
    /// Compiles the frame shader for a scene.
    pub fn for_scene(scene: &Scene, width: u32, height: u32) -> Result<Self> {
        Self::for_scene_with(scene, width, height, false)
    }

    /// As `for_scene`, with the evaluation counter compiled in or not.
    pub fn for_scene_with(
        scene: &Scene,
        width: u32,
        height: u32,
        count_evals: bool,
    ) -> Result<Self> {
        let defines: &[(&str, &str)] = if count_evals {
            &[("COUNT_EVALS", "1")]
        } else {
            &[]
        };
        let spirv = scene.compile("frame.comp", defines).map_err(|e| {
            let what = format!(
                "compiling the frame shader for {}: {e}",
                scene.path.display()
            );
            if e.in_user_file {
                crate::error::bad_input(what)
            } else {
                anyhow::anyhow!(what)
            }
        })?;
        Ok(Self {
            width,
            height,
            workgroup: DEFAULT_WORKGROUP,
            spirv,
            count_evals,
        })
    }
}

/// One rendered frame, read back to the host.
pub struct Frame {
    pub width: u32,
    pub height: u32,
    /// RGBA8, rows top to bottom, tightly packed.
    pub rgba: Vec<u8>,
    /// GPU time of the frame's dispatches, where the device has timestamps.
    pub gpu_ms: Option<f64>,
    /// Distance evaluations per pixel, where the renderer counts them.
    pub evals: Option<Vec<u32>>,
}

impl Frame {
    /// Pixels whose colour came out NaN or infinite (alpha 0).
    pub fn invalid_pixels(&self) -> usize {
        self.rgba.chunks(4).filter(|p| p[3] == 0).count()
    }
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

pub struct Renderer {
    device: Arc<Device>,
    pipeline: ComputePipeline,
    image: Image,
    params: Buffer,
    readback: Buffer,
    /// One u32 per pixel: distance evaluations, when counted.
    counts: Buffer,
    count_evals: bool,
    commands: Commands,
    timestamps: Option<TimestampPool>,
}

impl Renderer {
    pub fn new(device: &Arc<Device>, desc: &RenderDesc) -> Result<Self> {
        check_extent(device, desc.width, desc.height).map_err(anyhow::Error::msg)?;
        check_workgroup(device, desc.workgroup).map_err(anyhow::Error::msg)?;
        let pipeline = ComputePipeline::new(
            device,
            &PipelineDesc {
                name: "frame",
                spirv: &desc.spirv,
                bindings: &[
                    vk::DescriptorType::STORAGE_IMAGE,
                    vk::DescriptorType::UNIFORM_BUFFER,
                    vk::DescriptorType::STORAGE_BUFFER,
                ],
                workgroup: desc.workgroup,
            },
        )?;
        let image = Image::new(
            device,
            &ImageDesc::storage_2d("frame image", desc.width, desc.height),
        )?;
        let params = Buffer::new(
            device,
            &BufferDesc::uniform("params", std::mem::size_of::<Params>() as u64),
        )?;
        let readback = Buffer::new(
            device,
            &BufferDesc::readback(
                "readback",
                u64::from(desc.width) * u64::from(desc.height) * 4,
            ),
        )?;
        let counts = Buffer::new(
            device,
            &BufferDesc {
                name: "evaluation counts",
                // A single word when not counting: the binding must exist.
                size: if desc.count_evals {
                    u64::from(desc.width) * u64::from(desc.height) * 4
                } else {
                    4
                },
                usage: vk::BufferUsageFlags::STORAGE_BUFFER,
                location: gpu_allocator::MemoryLocation::GpuToCpu,
            },
        )?;
        pipeline.bind_storage_image(0, image.view);
        pipeline.bind_buffer(1, vk::DescriptorType::UNIFORM_BUFFER, params.raw);
        pipeline.bind_buffer(2, vk::DescriptorType::STORAGE_BUFFER, counts.raw);
        Ok(Self {
            commands: Commands::new(device, "frame commands")?,
            timestamps: TimestampPool::new(device, "frame timestamps", 2)?,
            device: device.clone(),
            pipeline,
            image,
            params,
            readback,
            counts,
            count_evals: desc.count_evals,
        })
    }

    pub fn device(&self) -> &Arc<Device> {
        &self.device
    }

    /// Renders one frame and reads it back.
    pub fn frame(&mut self, params: &Params) -> Result<Frame> {
        let vk::Extent2D { width, height } = self.image.extent;
        let mut params = *params;
        params.counts[2] = width;
        params.counts[3] = height;
        self.params.write(params.as_bytes());

        let cmd = self.commands.begin()?;
        self.record(cmd);
        self.commands
            .submit_and_wait()
            .context("rendering a frame")?;

        let gpu_ms = match &self.timestamps {
            Some(t) => {
                let stamps = t.read_ns()?;
                Some(TimestampPool::elapsed_ns(&stamps, 0, 1) / 1e6)
            }
            None => None,
        };
        let size = (width * height * 4) as usize;
        Ok(Frame {
            width,
            height,
            rgba: self.readback.mapped()[..size].to_vec(),
            gpu_ms,
            evals: self
                .count_evals
                .then(|| bytemuck::cast_slice::<u8, u32>(&self.counts.mapped()[..size]).to_vec()),
        })
    }

    fn record(&self, cmd: vk::CommandBuffer) {
        let d = &self.device.raw;
        let vk::Extent2D { width, height } = self.image.extent;
        let range = Image::color_range();
        let to_general = vk::ImageMemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::empty())
            .dst_access_mask(vk::AccessFlags::SHADER_WRITE)
            .old_layout(vk::ImageLayout::UNDEFINED)
            .new_layout(vk::ImageLayout::GENERAL)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(self.image.raw)
            .subresource_range(range);
        let to_transfer = vk::ImageMemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::SHADER_WRITE)
            .dst_access_mask(vk::AccessFlags::TRANSFER_READ)
            .old_layout(vk::ImageLayout::GENERAL)
            .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .image(self.image.raw)
            .subresource_range(range);
        let to_host = vk::BufferMemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::TRANSFER_WRITE)
            .dst_access_mask(vk::AccessFlags::HOST_READ)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .buffer(self.readback.raw)
            .offset(0)
            .size(vk::WHOLE_SIZE);
        let counts_to_host = vk::BufferMemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::SHADER_WRITE)
            .dst_access_mask(vk::AccessFlags::HOST_READ)
            .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
            .buffer(self.counts.raw)
            .offset(0)
            .size(vk::WHOLE_SIZE);
        let copy = vk::BufferImageCopy::default()
            .buffer_row_length(0)
            .buffer_image_height(0)
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D {
                width,
                height,
                depth: 1,
            });
        // SAFETY: cmd is recording; every handle is owned by self and alive.
        unsafe {
            if let Some(t) = &self.timestamps {
                t.reset(cmd);
            }
            d.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::TOP_OF_PIPE,
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::DependencyFlags::empty(),
                &[],
                &[],
                &[to_general],
            );
            if let Some(t) = &self.timestamps {
                t.write(cmd, 0, vk::PipelineStageFlags::TOP_OF_PIPE);
            }
            self.pipeline.dispatch(cmd, width, height);
            if let Some(t) = &self.timestamps {
                t.write(cmd, 1, vk::PipelineStageFlags::BOTTOM_OF_PIPE);
            }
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
                &[],
                &[to_host, counts_to_host],
                &[],
            );
        }
    }
}
