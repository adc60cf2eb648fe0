//! A window's surface and its swapchain. The surface is destroyed before
//! the instance (it holds the device, which owns the instance), the
//! swapchain before the surface.

use std::sync::Arc;

use ash::{khr, vk};
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};

use super::{frame_timeout_ns, Check, Device, VkError, VkResult};

pub struct Surface {
    /// Held so the instance (owned by the device) outlives the surface.
    device: Arc<Device>,
    pub loader: khr::surface::Instance,
    pub raw: vk::SurfaceKHR,
}

impl Surface {
    pub fn new(
        device: &Arc<Device>,
        window: &(impl HasDisplayHandle + HasWindowHandle),
    ) -> VkResult<Self> {
        let inst = &device.instance;
        let (display, handle) = match (window.display_handle(), window.window_handle()) {
            (Ok(d), Ok(w)) => (d.as_raw(), w.as_raw()),
            _ => return Err(VkError::MissingExtension("a window handle".into())),
        };
        // SAFETY: the handles belong to a live window that outlives the
        // surface (the viewer drops the surface before the window).
        let raw =
            unsafe { ash_window::create_surface(&inst.entry, &inst.raw, display, handle, None) }
                .check("creating a window surface")?;
        let loader = khr::surface::Instance::new(&inst.entry, &inst.raw);
        // SAFETY: plain query; the queue family is the device's.
        let supported = unsafe {
            loader.get_physical_device_surface_support(device.adapter.raw, device.queue_family, raw)
        }
        .unwrap_or(false);
        let this = Self {
            device: device.clone(),
            loader,
            raw,
        };
        if !supported {
            return Err(VkError::NoPresent(device.adapter.name.clone()));
        }
        Ok(this)
    }
}

impl Drop for Surface {
    fn drop(&mut self) {
        if self.device.abandoned() {
            return; // see Device::abandon
        }
        // SAFETY: every swapchain of this surface was destroyed first.
        unsafe { self.loader.destroy_surface(self.raw, None) };
    }
}

pub struct Swapchain {
    device: Arc<Device>,
    loader: khr::swapchain::Device,
    pub raw: vk::SwapchainKHR,
    pub images: Vec<vk::Image>,
    pub views: Vec<vk::ImageView>,
    pub format: vk::Format,
    pub extent: vk::Extent2D,
    /// The images allow storage writes, so a compute pass can write them
    /// directly instead of through a blit.
    pub storage: bool,
}

impl Swapchain {
    /// A swapchain for a window of `width` x `height`; `vsync` picks FIFO,
    /// otherwise mailbox or immediate where offered. `old` is retired.
    pub fn new(
        device: &Arc<Device>,
        surface: &Surface,
        width: u32,
        height: u32,
        vsync: bool,
        old: vk::SwapchainKHR,
    ) -> VkResult<Self> {
        let pd = device.adapter.raw;
        // SAFETY: plain queries on a live surface.
        let caps = unsafe {
            surface
                .loader
                .get_physical_device_surface_capabilities(pd, surface.raw)
        }
        .check("reading the surface's capabilities")?;
        // SAFETY: a plain query on a live physical device and surface.
        let formats = unsafe {
            surface
                .loader
                .get_physical_device_surface_formats(pd, surface.raw)
        }
        .check("listing the surface's formats")?;
        // SAFETY: a plain query on a live physical device and surface.
        let modes = unsafe {
            surface
                .loader
                .get_physical_device_surface_present_modes(pd, surface.raw)
        }
        .check("listing the surface's present modes")?;
        // UNORM, like the headless PNGs: the renderer's colours are display
        // values already.
        let format = formats
            .iter()
            .find(|f| f.format == vk::Format::B8G8R8A8_UNORM)
            .or_else(|| {
                formats
                    .iter()
                    .find(|f| f.format == vk::Format::R8G8B8A8_UNORM)
            })
            .or(formats.first())
            .copied()
            .ok_or_else(|| VkError::NoPresent(device.adapter.name.clone()))?;
        let present_mode = if vsync {
            vk::PresentModeKHR::FIFO
        } else {
            [vk::PresentModeKHR::MAILBOX, vk::PresentModeKHR::IMMEDIATE]
                .into_iter()
                .find(|m| modes.contains(m))
                .unwrap_or(vk::PresentModeKHR::FIFO)
        };
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: width.clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: height.clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        let mut count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        // SAFETY: a plain query.
        let format_features = unsafe {
            device
                .instance
                .raw
                .get_physical_device_format_properties(pd, format.format)
        }
        .optimal_tiling_features;
        let storage = caps
            .supported_usage_flags
            .contains(vk::ImageUsageFlags::STORAGE)
            && format_features.contains(vk::FormatFeatureFlags::STORAGE_IMAGE);
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT
            | vk::ImageUsageFlags::TRANSFER_DST
            | (caps.supported_usage_flags & vk::ImageUsageFlags::TRANSFER_SRC)
            | if storage {
                vk::ImageUsageFlags::STORAGE
            } else {
                vk::ImageUsageFlags::empty()
            };
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(surface.raw)
            .min_image_count(count)
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(usage)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
            .present_mode(present_mode)
            .clipped(true)
            .old_swapchain(old);
        let loader = khr::swapchain::Device::new(&device.instance.raw, &device.raw);
        // SAFETY: valid create info; the old swapchain is retired by it.
        let raw =
            unsafe { loader.create_swapchain(&info, None) }.check("creating the swapchain")?;
        let images =
            // SAFETY: the swapchain was just created by this loader.
            unsafe { loader.get_swapchain_images(raw) }.check("getting swapchain images")?;
        let mut this = Self {
            device: device.clone(),
            loader,
            raw,
            images,
            views: Vec::new(),
            format: format.format,
            extent,
            storage,
        };
        for (i, image) in this.images.iter().enumerate() {
            let view_info = vk::ImageViewCreateInfo::default()
                .image(*image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(format.format)
                .subresource_range(super::Image::color_range());
            // SAFETY: valid create info for an image of the live swapchain.
            let view = unsafe { device.raw.create_image_view(&view_info, None) }
                .check("creating a swapchain image view")?;
            device.set_name(*image, &format!("swapchain image {i}"));
            device.set_name(view, &format!("swapchain view {i}"));
            this.views.push(view);
        }
        device.set_name(raw, "swapchain");
        Ok(this)
    }

    /// Whether screenshots can be copied out of the swapchain's images.
    pub fn can_copy_out(&self, surface: &Surface) -> bool {
        // SAFETY: a plain query.
        unsafe {
            surface
                .loader
                .get_physical_device_surface_capabilities(self.device.adapter.raw, surface.raw)
        }
        .map(|c| {
            c.supported_usage_flags
                .contains(vk::ImageUsageFlags::TRANSFER_SRC)
        })
        .unwrap_or(false)
    }

    /// The next image to draw into, or `None` when the swapchain no longer
    /// fits the window and must be made again.
    pub fn acquire(&self, signal: vk::Semaphore) -> VkResult<Option<u32>> {
        // SAFETY: the semaphore is unsignalled (each frame waits on it).
        match unsafe {
            self.loader
                .acquire_next_image(self.raw, frame_timeout_ns(), signal, vk::Fence::null())
        } {
            Ok((index, _suboptimal)) => Ok(Some(index)),
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(None),
            Err(vk::Result::TIMEOUT | vk::Result::NOT_READY) => self
                .device
                .watch(Err(VkError::Timeout(frame_timeout_ns() as f64 / 1e9))),
            Err(e) => self
                .device
                .watch(Err(e).check("acquiring a swapchain image")),
        }
    }

    /// Presents an image; `false` when the swapchain must be made again.
    pub fn present(&self, index: u32, wait: vk::Semaphore) -> VkResult<bool> {
        let swapchains = [self.raw];
        let indices = [index];
        let waits = [wait];
        let info = vk::PresentInfoKHR::default()
            .wait_semaphores(&waits)
            .swapchains(&swapchains)
            .image_indices(&indices);
        // SAFETY: the image was acquired and rendered this frame.
        match unsafe { self.loader.queue_present(self.device.queue, &info) } {
            Ok(false) => Ok(true),
            Ok(true) | Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(false),
            Err(e) => self.device.watch(Err(e).check("presenting a frame")),
        }
    }
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        if self.device.abandoned() {
            return; // the GPU may still be using it; see Device::abandon
        }
        // SAFETY: the device is idle (the viewer waits before remaking or
        // dropping the swapchain).
        unsafe {
            for v in &self.views {
                self.device.raw.destroy_image_view(*v, None);
            }
            self.loader.destroy_swapchain(self.raw, None);
        }
    }
}
