//! Evaluates a scene's distance functions at given points on the GPU (the
//! `probe.comp` kernel), so tests can check them against the CPU.

use crate::render::{FromScene, Params};
use std::sync::Arc;

use anyhow::{Context as _, Result};
use ash::vk;
use gpu_allocator::MemoryLocation;

use crate::vulkan::{
    Buffer, BufferDesc, Commands, ComputePipeline, DescriptorSet, Device, PipelineDesc,
};
use marcher_interface::bindings::{Binding, ProbeBinding};
use marcher_scene::Scene;

/// One probed point: the march's distance, `mapM`'s distance (they must
/// agree), the material index (-1 for none) and the orbit trap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    pub distance: f32,
    pub material_distance: f32,
    pub material: f32,
    pub trap: f32,
}

pub struct Probe {
    device: Arc<Device>,
    // The pipeline before the set it uses, so it is destroyed first.
    pipeline: ComputePipeline,
    set: DescriptorSet,
    params: Buffer,
    commands: Commands,
    scene: Scene,
    time: f32,
}

const WORKGROUP: u32 = 64;

/// The probe's set in binding order: its two buffers and the uniform block.
fn set_types() -> [vk::DescriptorType; 3] {
    let mut types = [vk::DescriptorType::STORAGE_BUFFER; 3];
    types[Binding::Params.index() as usize] = vk::DescriptorType::UNIFORM_BUFFER;
    debug_assert!(
        [ProbeBinding::Results.index(), ProbeBinding::Points.index()]
            .iter()
            .all(|&i| i < 3 && i != Binding::Params.index())
    );
    types
}

impl Probe {
    pub fn new(device: &Arc<Device>, scene: &Scene) -> Result<Self> {
        let spirv = scene
            .compile("probe.comp", &[])
            .map_err(|e| anyhow::anyhow!("compiling the probe shader: {e}"))?;
        let set = DescriptorSet::new(device, "probe set", &set_types())?;
        let pipeline = ComputePipeline::new(
            device,
            &PipelineDesc {
                name: "probe",
                spirv: &spirv,
                set: &set,
                push_constants: 0,
                workgroup: [WORKGROUP, 1],
            },
        )?;
        let mut params = Buffer::new(
            device,
            &BufferDesc::uniform(
                "probe params",
                std::mem::size_of::<crate::render::Params>() as u64,
            ),
        )?;
        params.write(world_params(scene, 0.0).as_bytes());
        set.bind_buffer(
            Binding::Params.index(),
            vk::DescriptorType::UNIFORM_BUFFER,
            params.raw,
        );
        Ok(Self {
            commands: Commands::new(device, "probe commands")?,
            device: device.clone(),
            pipeline,
            set,
            params,
            scene: scene.clone(),
            time: 0.0,
        })
    }

    /// The scene time the next evaluations are at (0 at first): where its
    /// moving shapes are, and what its `Glsl` files read as `iTime`.
    pub fn at_time(&mut self, t: f32) -> &mut Self {
        self.time = t;
        self
    }

    /// Evaluates the scene at each point.
    pub fn eval(&mut self, points: &[[f32; 3]]) -> Result<Vec<Sample>> {
        if points.is_empty() {
            return Ok(vec![]);
        }
        let n = points.len() as u64;
        let mut input = Buffer::new(
            &self.device,
            &BufferDesc {
                name: "probe points",
                size: n * 16,
                usage: vk::BufferUsageFlags::STORAGE_BUFFER,
                location: MemoryLocation::CpuToGpu,
            },
        )?;
        let output = Buffer::new(
            &self.device,
            &BufferDesc {
                name: "probe results",
                size: n * 16,
                usage: vk::BufferUsageFlags::STORAGE_BUFFER,
                location: MemoryLocation::GpuToCpu,
            },
        )?;
        let flat: Vec<f32> = points
            .iter()
            .flat_map(|p| [p[0], p[1], p[2], 0.0])
            .collect();
        input.write(bytemuck::cast_slice(&flat));
        self.params
            .write(world_params(&self.scene, self.time).as_bytes());
        self.set.bind_buffer(
            ProbeBinding::Results.index(),
            vk::DescriptorType::STORAGE_BUFFER,
            output.raw,
        );
        self.set.bind_buffer(
            ProbeBinding::Points.index(),
            vk::DescriptorType::STORAGE_BUFFER,
            input.raw,
        );

        let cmd = self.commands.begin()?;
        self.pipeline.bind_set(cmd, &self.set);
        self.pipeline.dispatch(cmd, &[], points.len() as u32, 1);
        let barrier = vk::MemoryBarrier::default()
            .src_access_mask(vk::AccessFlags::SHADER_WRITE)
            .dst_access_mask(vk::AccessFlags::HOST_READ);
        // SAFETY: cmd is recording.
        unsafe {
            self.device.raw.cmd_pipeline_barrier(
                cmd,
                vk::PipelineStageFlags::COMPUTE_SHADER,
                vk::PipelineStageFlags::HOST,
                vk::DependencyFlags::empty(),
                &[barrier],
                &[],
                &[],
            );
        }
        self.commands
            .submit_and_wait()
            .context("probing the scene")?;
        let values: &[f32] = bytemuck::cast_slice(&output.mapped()[..(n * 16) as usize]);
        Ok(values
            .chunks(4)
            .map(|v| Sample {
                distance: v[0],
                material_distance: v[1],
                material: v[2],
                trap: v[3],
            })
            .collect())
    }
}

/// The block with the world's origin as the frame's: the probe's points
/// are world points.
fn world_params(scene: &Scene, t: f32) -> Params {
    let view = marcher_scene::motion::view(&scene.file.camera, t);
    Params::anchored(scene, t, &view, glam::DVec3::ZERO)
}
