//! Compute pipelines whose workgroup size is set by specialization
//! constants 0 and 1, with one descriptor set of their own.

use std::sync::Arc;

use ash::vk;

use super::{Check, Device, VkResult};

pub struct PipelineDesc<'a> {
    pub name: &'a str,
    pub spirv: &'a [u32],
    /// Descriptor types of bindings 0, 1, ... in set 0.
    pub bindings: &'a [vk::DescriptorType],
    /// Workgroup width and height (`local_size_x_id = 0`, `local_size_y_id = 1`).
    pub workgroup: [u32; 2],
}

pub struct ComputePipeline {
    device: Arc<Device>,
    pub raw: vk::Pipeline,
    pub layout: vk::PipelineLayout,
    set_layout: vk::DescriptorSetLayout,
    pool: vk::DescriptorPool,
    pub set: vk::DescriptorSet,
    pub workgroup: [u32; 2],
    name: String,
}

impl ComputePipeline {
    pub fn new(device: &Arc<Device>, desc: &PipelineDesc<'_>) -> VkResult<Self> {
        let d = &device.raw;
        // Handles start null and are filled in as they are made, so that an
        // early return releases exactly what exists (Drop skips nulls).
        let mut this = Self {
            device: device.clone(),
            raw: vk::Pipeline::null(),
            layout: vk::PipelineLayout::null(),
            set_layout: vk::DescriptorSetLayout::null(),
            pool: vk::DescriptorPool::null(),
            set: vk::DescriptorSet::null(),
            workgroup: desc.workgroup,
            name: desc.name.to_string(),
        };
        let bindings: Vec<_> = desc
            .bindings
            .iter()
            .enumerate()
            .map(|(i, ty)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i as u32)
                    .descriptor_type(*ty)
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        let name = desc.name;
        // SAFETY: valid create infos on a live device.
        unsafe {
            this.set_layout = d
                .create_descriptor_set_layout(
                    &vk::DescriptorSetLayoutCreateInfo::default().bindings(&bindings),
                    None,
                )
                .check(format!("creating the descriptor set layout of `{name}`"))?;
            let set_layouts = [this.set_layout];
            this.layout = d
                .create_pipeline_layout(
                    &vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts),
                    None,
                )
                .check(format!("creating the pipeline layout of `{name}`"))?;

            let sizes: Vec<_> = desc
                .bindings
                .iter()
                .map(|ty| vk::DescriptorPoolSize {
                    ty: *ty,
                    descriptor_count: 1,
                })
                .collect();
            this.pool = d
                .create_descriptor_pool(
                    &vk::DescriptorPoolCreateInfo::default()
                        .max_sets(1)
                        .pool_sizes(&sizes),
                    None,
                )
                .check(format!("creating the descriptor pool of `{name}`"))?;
            this.set = d
                .allocate_descriptor_sets(
                    &vk::DescriptorSetAllocateInfo::default()
                        .descriptor_pool(this.pool)
                        .set_layouts(&set_layouts),
                )
                .check(format!("allocating the descriptor set of `{name}`"))?[0];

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
        device.set_name(this.set_layout, &format!("{name} set layout"));
        device.set_name(this.pool, &format!("{name} descriptor pool"));
        device.set_name(this.set, &format!("{name} descriptor set"));
        Ok(this)
    }

    /// Points binding `binding` at a storage image in GENERAL layout.
    pub fn bind_storage_image(&self, binding: u32, view: vk::ImageView) {
        let info = [vk::DescriptorImageInfo::default()
            .image_view(view)
            .image_layout(vk::ImageLayout::GENERAL)];
        let write = vk::WriteDescriptorSet::default()
            .dst_set(self.set)
            .dst_binding(binding)
            .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
            .image_info(&info);
        // SAFETY: the set is not in use by a pending submission.
        unsafe { self.device.raw.update_descriptor_sets(&[write], &[]) };
    }

    /// Points binding `binding` at a whole buffer.
    pub fn bind_buffer(&self, binding: u32, ty: vk::DescriptorType, buffer: vk::Buffer) {
        let info = [vk::DescriptorBufferInfo::default()
            .buffer(buffer)
            .offset(0)
            .range(vk::WHOLE_SIZE)];
        let write = vk::WriteDescriptorSet::default()
            .dst_set(self.set)
            .dst_binding(binding)
            .descriptor_type(ty)
            .buffer_info(&info);
        // SAFETY: the set is not in use by a pending submission.
        unsafe { self.device.raw.update_descriptor_sets(&[write], &[]) };
    }

    /// Binds the pipeline and its set and dispatches enough workgroups to
    /// cover `width` x `height` invocations.
    pub fn dispatch(&self, cmd: vk::CommandBuffer, width: u32, height: u32) {
        let [wx, wy] = self.workgroup;
        // SAFETY: cmd is recording; the set's bindings were written.
        unsafe {
            let d = &self.device.raw;
            d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::COMPUTE, self.raw);
            d.cmd_bind_descriptor_sets(
                cmd,
                vk::PipelineBindPoint::COMPUTE,
                self.layout,
                0,
                &[self.set],
                &[],
            );
            d.cmd_dispatch(cmd, width.div_ceil(wx), height.div_ceil(wy), 1);
        }
    }

    pub fn name(&self) -> &str {
        &self.name
    }
}

impl Drop for ComputePipeline {
    fn drop(&mut self) {
        // SAFETY: nothing using the pipeline is in flight; null handles are ignored.
        unsafe {
            let d = &self.device.raw;
            d.destroy_pipeline(self.raw, None);
            d.destroy_descriptor_pool(self.pool, None);
            d.destroy_pipeline_layout(self.layout, None);
            d.destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}
