//! A descriptor set with its own layout and pool: set 0 of the pipelines
//! that share it (every pass of a frame binds the same resources).

use std::sync::Arc;

use ash::vk;

use super::{Check, Device, VkResult};

pub struct DescriptorSet {
    device: Arc<Device>,
    pub layout: vk::DescriptorSetLayout,
    pool: vk::DescriptorPool,
    pub raw: vk::DescriptorSet,
}

impl DescriptorSet {
    /// One binding per entry, numbered from 0, visible to compute shaders.
    pub fn new(
        device: &Arc<Device>,
        name: &str,
        bindings: &[vk::DescriptorType],
    ) -> VkResult<Self> {
        let d = &device.raw;
        // Handles start null and are filled in as they are made, so that an
        // early return releases exactly what exists (Drop skips nulls).
        let mut this = Self {
            device: device.clone(),
            layout: vk::DescriptorSetLayout::null(),
            pool: vk::DescriptorPool::null(),
            raw: vk::DescriptorSet::null(),
        };
        let layout_bindings: Vec<_> = bindings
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
        let sizes: Vec<_> = bindings
            .iter()
            .map(|ty| vk::DescriptorPoolSize {
                ty: *ty,
                descriptor_count: 1,
            })
            .collect();
        // SAFETY: valid create infos on a live device.
        unsafe {
            this.layout = d
                .create_descriptor_set_layout(
                    &vk::DescriptorSetLayoutCreateInfo::default().bindings(&layout_bindings),
                    None,
                )
                .check(format!("creating descriptor set layout `{name}`"))?;
            this.pool = d
                .create_descriptor_pool(
                    &vk::DescriptorPoolCreateInfo::default()
                        .max_sets(1)
                        .pool_sizes(&sizes),
                    None,
                )
                .check(format!("creating descriptor pool `{name}`"))?;
            let layouts = [this.layout];
            this.raw = d
                .allocate_descriptor_sets(
                    &vk::DescriptorSetAllocateInfo::default()
                        .descriptor_pool(this.pool)
                        .set_layouts(&layouts),
                )
                .check(format!("allocating descriptor set `{name}`"))?[0];
        }
        device.set_name(this.layout, &format!("{name} layout"));
        device.set_name(this.pool, &format!("{name} pool"));
        device.set_name(this.raw, name);
        Ok(this)
    }

    /// Points `binding` at a storage image in GENERAL layout.
    pub fn bind_storage_image(&self, binding: u32, view: vk::ImageView) {
        let info = [vk::DescriptorImageInfo::default()
            .image_view(view)
            .image_layout(vk::ImageLayout::GENERAL)];
        let write = vk::WriteDescriptorSet::default()
            .dst_set(self.raw)
            .dst_binding(binding)
            .descriptor_type(vk::DescriptorType::STORAGE_IMAGE)
            .image_info(&info);
        // SAFETY: the set is not in use by a pending submission.
        unsafe { self.device.raw.update_descriptor_sets(&[write], &[]) };
    }

    /// Points `binding` at `range` bytes of a buffer from its start (a
    /// dynamic uniform buffer's window, moved by each bind's offset).
    pub fn bind_buffer_range(
        &self,
        binding: u32,
        ty: vk::DescriptorType,
        buffer: vk::Buffer,
        range: u64,
    ) {
        let info = [vk::DescriptorBufferInfo::default()
            .buffer(buffer)
            .offset(0)
            .range(range)];
        let write = vk::WriteDescriptorSet::default()
            .dst_set(self.raw)
            .dst_binding(binding)
            .descriptor_type(ty)
            .buffer_info(&info);
        // SAFETY: the set is not in use by a pending submission.
        unsafe { self.device.raw.update_descriptor_sets(&[write], &[]) };
    }

    /// Points `binding` at a whole buffer.
    pub fn bind_buffer(&self, binding: u32, ty: vk::DescriptorType, buffer: vk::Buffer) {
        self.bind_buffer_range(binding, ty, buffer, vk::WHOLE_SIZE);
    }
}

impl Drop for DescriptorSet {
    fn drop(&mut self) {
        if self.device.abandoned() {
            return; // the GPU may still be using it; see Device::abandon
        }
        // SAFETY: no submission using the set is in flight; the set goes
        // with its pool.
        unsafe {
            self.device.raw.destroy_descriptor_pool(self.pool, None);
            self.device
                .raw
                .destroy_descriptor_set_layout(self.layout, None);
        }
    }
}
