//! Compute pipelines whose workgroup size is set by specialization
//! constants 0 and 1, on a shared descriptor set layout, with an optional
//! push-constant block.

use std::sync::Arc;

use ash::vk;

use super::{Check, DescriptorSet, Device, VkResult};

pub struct PipelineDesc<'a> {
    pub name: &'a str,
    pub spirv: &'a [u32],
    /// Set 0 of the pipeline.
    pub set: &'a DescriptorSet,
    /// Bytes of push constants (0 for none).
    pub push_constants: u32,
    /// Workgroup width and height (`local_size_x_id = 0`, `local_size_y_id = 1`).
    pub workgroup: [u32; 2],
}

pub struct ComputePipeline {
    device: Arc<Device>,
    pub raw: vk::Pipeline,
    pub layout: vk::PipelineLayout,
    pub workgroup: [u32; 2],
    push_constants: u32,
}

impl ComputePipeline {
    pub fn new(device: &Arc<Device>, desc: &PipelineDesc<'_>) -> VkResult<Self> {
        let d = &device.raw;
        let name = desc.name;
        let mut this = Self {
            device: device.clone(),
            raw: vk::Pipeline::null(),
            layout: vk::PipelineLayout::null(),
            workgroup: desc.workgroup,
            push_constants: desc.push_constants,
        };
        let set_layouts = [desc.set.layout];
        let ranges = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::COMPUTE,
            offset: 0,
            size: desc.push_constants,
        }];
        let mut layout_info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
        if desc.push_constants > 0 {
            layout_info = layout_info.push_constant_ranges(&ranges);
        }
        // SAFETY: valid create infos on a live device; on failure Drop
        // releases what exists (null handles are ignored).
        unsafe {
            this.layout = d
                .create_pipeline_layout(&layout_info, None)
                .check(format!("creating the pipeline layout of `{name}`"))?;
            let module = d
                .create_shader_module(
                    &vk::ShaderModuleCreateInfo::default().code(desc.spirv),
                    None,
                )
                .check(format!("creating the shader module of `{name}`"))?;
            let entries = [
                vk::SpecializationMapEntry {
                    constant_id: 0,
                    offset: 0,
                    size: 4,
                },
                vk::SpecializationMapEntry {
                    constant_id: 1,
                    offset: 4,
                    size: 4,
                },
            ];
            let data: Vec<u8> = desc
                .workgroup
                .iter()
                .flat_map(|v| v.to_le_bytes())
                .collect();
            let spec = vk::SpecializationInfo::default()
                .map_entries(&entries)
                .data(&data);
            let stage = vk::PipelineShaderStageCreateInfo::default()
                .stage(vk::ShaderStageFlags::COMPUTE)
                .module(module)
                .name(c"main")
                .specialization_info(&spec);
            let info = [vk::ComputePipelineCreateInfo::default()
                .stage(stage)
                .layout(this.layout)];
            let created = d.create_compute_pipelines(vk::PipelineCache::null(), &info, None);
            d.destroy_shader_module(module, None);
            this.raw = created
                .map_err(|(_, r)| r)
                .check(format!("creating compute pipeline `{name}`"))?[0];
        }
        device.set_name(this.raw, name);
        device.set_name(this.layout, &format!("{name} layout"));
        Ok(this)
    }

    /// Binds `set` as set 0 for this pipeline and every pipeline of a
    /// compatible layout dispatched after it in `cmd`, so passes that share
    /// a set bind it once a frame.
    pub fn bind_set(&self, cmd: vk::CommandBuffer, set: &DescriptorSet) {
        self.bind_set_at(cmd, set, &[]);
    }

    /// `bind_set` with the offsets of its dynamic buffers, in binding order.
    pub fn bind_set_at(&self, cmd: vk::CommandBuffer, set: &DescriptorSet, offsets: &[u32]) {
        // SAFETY: cmd is recording; the set's bindings were written.
        unsafe {
            self.device.raw.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::COMPUTE,
                self.layout,
                0,
                &[set.raw],
                offsets,
            );
        }
    }

    /// Binds the pipeline, pushes `constants`, and dispatches enough
    /// workgroups to cover `width` x `height` invocations. Set 0 must have
    /// been bound (`bind_set`) with this or a compatible layout.
    pub fn dispatch(&self, cmd: vk::CommandBuffer, constants: &[u8], width: u32, height: u32) {
        let [wx, wy] = self.workgroup;
        self.dispatch_groups(cmd, constants, [width.div_ceil(wx), height.div_ceil(wy)]);
    }

    /// As `dispatch`, with the count of workgroups given.
    pub fn dispatch_groups(&self, cmd: vk::CommandBuffer, constants: &[u8], groups: [u32; 2]) {
        // SAFETY: cmd is recording; set 0 is bound.
        unsafe {
            let d = &self.device.raw;
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, self.raw);
            if self.push_constants > 0 {
                d.cmd_push_constants(
                    cmd,
                    self.layout,
                    vk::ShaderStageFlags::COMPUTE,
                    0,
                    &constants[..self.push_constants as usize],
                );
            }
            d.cmd_dispatch(cmd, groups[0], groups[1], 1);
        }
    }
}

impl Drop for ComputePipeline {
    fn drop(&mut self) {
        if self.device.abandoned() {
            return; // the GPU may still be using it; see Device::abandon
        }
        // SAFETY: nothing using the pipeline is in flight; null handles are ignored.
        unsafe {
            self.device.raw.destroy_pipeline(self.raw, None);
            self.device.raw.destroy_pipeline_layout(self.layout, None);
        }
    }
}
