//! Buffers with their memory from the allocator.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::{Check, Device, VkError, VkResult};

#[derive(Clone, Debug)]
pub struct BufferDesc<'a> {
    pub name: &'a str,
    pub size: u64,
    pub usage: vk::BufferUsageFlags,
    pub location: MemoryLocation,
}

impl<'a> BufferDesc<'a> {
    /// A host-visible uniform buffer written by the CPU each frame.
    pub fn uniform(name: &'a str, size: u64) -> Self {
        Self {
            name,
            size,
            usage: vk::BufferUsageFlags::UNIFORM_BUFFER,
            location: MemoryLocation::CpuToGpu,
        }
    }

    /// A host-visible buffer the GPU copies results into.
    pub fn readback(name: &'a str, size: u64) -> Self {
        Self {
            name,
            size,
            usage: vk::BufferUsageFlags::TRANSFER_DST,
            location: MemoryLocation::GpuToCpu,
        }
    }
}

pub struct Buffer {
    device: Arc<Device>,
    pub raw: vk::Buffer,
    allocation: Option<Allocation>,
}

impl Buffer {
    pub fn new(device: &Arc<Device>, desc: &BufferDesc<'_>) -> VkResult<Self> {
        let info = vk::BufferCreateInfo::default()
            .size(desc.size)
            .usage(desc.usage)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        // SAFETY: valid create info on a live device.
        let raw = unsafe { device.raw.create_buffer(&info, None) }
            .check(format!("creating buffer `{}`", desc.name))?;
        // SAFETY: a plain query on the buffer just created.
        let requirements = unsafe { device.raw.get_buffer_memory_requirements(raw) };
        let allocation = device.allocator().allocate(&AllocationCreateDesc {
            name: desc.name,
            requirements,
            location: desc.location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: the buffer was just created here, bound to nothing.
                unsafe { device.raw.destroy_buffer(raw, None) };
                return Err(VkError::Alloc {
                    name: desc.name.into(),
                    source,
                });
            }
        };
        // SAFETY: the allocation was made for this buffer's requirements.
        if let Err(e) = unsafe {
            device
                .raw
                .bind_buffer_memory(raw, allocation.memory(), allocation.offset())
        } {
            let _ = device.allocator().free(allocation);
            // SAFETY: the buffer was just created here; its memory is freed first.
            unsafe { device.raw.destroy_buffer(raw, None) };
            return Err(e).check(format!("binding memory to buffer `{}`", desc.name));
        }
        device.set_name(raw, desc.name);
        Ok(Self {
            device: device.clone(),
            raw,
            allocation: Some(allocation),
        })
    }

    /// The mapped bytes of a host-visible buffer.
    pub fn mapped(&self) -> &[u8] {
        self.allocation
            .as_ref()
            .and_then(|a| a.mapped_slice())
            .expect("buffer is not host-visible")
    }

    /// Copies `data` to the start of a host-visible buffer.
    pub fn write(&mut self, data: &[u8]) {
        let slice = self
            .allocation
            .as_mut()
            .and_then(|a| a.mapped_slice_mut())
            .expect("buffer is not host-visible");
        slice[..data.len()].copy_from_slice(data);
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        if self.device.abandoned() {
            return; // the GPU may still be using it; see Device::abandon
        }
        if let Some(allocation) = self.allocation.take() {
            if let Err(e) = self.device.allocator().free(allocation) {
                log::error!("freeing a buffer's memory failed: {e}");
            }
        }
        // SAFETY: the caller waited for the GPU to finish with it (frames end
        // on a fence wait before anything is dropped).
        unsafe { self.device.raw.destroy_buffer(self.raw, None) };
    }
}
