//! 2D images with a view, for storage writes and copies.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::{Check, Device, VkError, VkResult};

#[derive(Clone, Debug)]
pub struct ImageDesc<'a> {
    pub name: &'a str,
    pub extent: vk::Extent2D,
    pub format: vk::Format,
    pub usage: vk::ImageUsageFlags,
}

impl<'a> ImageDesc<'a> {
    /// An RGBA8 image a compute shader writes and the host reads back.
    pub fn storage_2d(name: &'a str, width: u32, height: u32) -> Self {
        Self {
            name,
            extent: vk::Extent2D { width, height },
            format: vk::Format::R8G8B8A8_UNORM,
            usage: vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC,
        }
    }
}

pub struct Image {
    device: Arc<Device>,
    pub raw: vk::Image,
    pub view: vk::ImageView,
    pub extent: vk::Extent2D,
    allocation: Option<Allocation>,
}

impl Image {
    pub fn new(device: &Arc<Device>, desc: &ImageDesc<'_>) -> VkResult<Self> {
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D {
                width: desc.extent.width,
                height: desc.extent.height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: valid create info on a live device.
        let raw = unsafe { device.raw.create_image(&info, None) }
            .check(format!("creating image `{}`", desc.name))?;
        // SAFETY: a plain query on the image just created.
        let requirements = unsafe { device.raw.get_image_memory_requirements(raw) };
        let allocation = device.allocator().allocate(&AllocationCreateDesc {
            name: desc.name,
            requirements,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: the image was just created here, bound to nothing.
                unsafe { device.raw.destroy_image(raw, None) };
                return Err(VkError::Alloc {
                    name: desc.name.into(),
                    source,
                });
            }
        };
        let mut image = Self {
            device: device.clone(),
            raw,
            view: vk::ImageView::null(),
            extent: desc.extent,
            allocation: None,
        };
        // SAFETY: the allocation was made for this image's requirements.
        let bound = unsafe {
            device
                .raw
                .bind_image_memory(raw, allocation.memory(), allocation.offset())
        };
        image.allocation = Some(allocation);
        bound.check(format!("binding memory to image `{}`", desc.name))?;

        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(desc.format)
            .subresource_range(Self::color_range());
        // SAFETY: valid create info for the image just created and bound.
        image.view = unsafe { device.raw.create_image_view(&view_info, None) }
            .check(format!("creating a view of image `{}`", desc.name))?;
        device.set_name(raw, desc.name);
        device.set_name(image.view, &format!("{} view", desc.name));
        Ok(image)
    }

    /// The whole of a 2D colour image of `extent`, copied to the start of a
    /// tightly packed buffer.
    pub fn whole_copy(extent: vk::Extent2D) -> vk::BufferImageCopy {
        vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D {
                width: extent.width,
                height: extent.height,
                depth: 1,
            })
    }

    pub fn color_range() -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            base_mip_level: 0,
            level_count: 1,
            base_array_layer: 0,
            layer_count: 1,
        }
    }

    /// A barrier on the whole of a 2D colour image (this one or another,
    /// such as a swapchain's), on one queue family.
    pub fn barrier(
        image: vk::Image,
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
            .image(image)
            .subresource_range(Self::color_range())
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        if self.device.abandoned() {
            return; // the GPU may still be using it; see Device::abandon
        }
        // SAFETY: the GPU is done with the image (frames end on a fence wait);
        // null handles are ignored by vkDestroy*.
        unsafe {
            self.device.raw.destroy_image_view(self.view, None);
            self.device.raw.destroy_image(self.raw, None);
        }
        if let Some(allocation) = self.allocation.take() {
            if let Err(e) = self.device.allocator().free(allocation) {
                log::error!("freeing an image's memory failed: {e}");
            }
        }
    }
}
