//! Physical device choice, the logical device with one compute queue, and
//! the memory allocator. `Device` owns the `Instance`, so dropping the last
//! `Arc<Device>` releases allocator, device and instance in that order.

use std::ffi::CStr;
use std::mem::ManuallyDrop;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use ash::{ext::debug_utils, vk};
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};

use super::{Check, Instance, VkError, VkResult};

/// A physical device as `marcher devices` shows it.
#[derive(Clone, Debug)]
pub struct Adapter {
    pub index: usize,
    pub raw: vk::PhysicalDevice,
    pub name: String,
    pub kind: vk::PhysicalDeviceType,
    pub api_version: u32,
    pub limits: vk::PhysicalDeviceLimits,
    /// The first queue family with compute, if any.
    pub compute_family: Option<u32>,
    /// Timestamps can be written on that queue family.
    pub timestamps: bool,
}

impl Adapter {
    pub fn kind_name(&self) -> &'static str {
        match self.kind {
            vk::PhysicalDeviceType::DISCRETE_GPU => "discrete GPU",
            vk::PhysicalDeviceType::INTEGRATED_GPU => "integrated GPU",
            vk::PhysicalDeviceType::VIRTUAL_GPU => "virtual GPU",
            vk::PhysicalDeviceType::CPU => "CPU",
            _ => "other",
        }
    }

    pub fn api_version_string(&self) -> String {
        let v = self.api_version;
        format!(
            "{}.{}.{}",
            vk::api_version_major(v),
            vk::api_version_minor(v),
            vk::api_version_patch(v)
        )
    }

    /// Preference when none is named: discrete, integrated, virtual, CPU.
    fn rank(&self) -> u32 {
        match self.kind {
            vk::PhysicalDeviceType::DISCRETE_GPU => 0,
            vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
            vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
            vk::PhysicalDeviceType::CPU => 3,
            _ => 4,
        }
    }
}

/// `--device`: an index into `marcher devices`, or a case-insensitive part of a name.
#[derive(Clone, Debug, PartialEq)]
pub enum DeviceSelector {
    Index(usize),
    Name(String),
}

impl std::str::FromStr for DeviceSelector {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        if s.trim().is_empty() {
            return Err("a device needs an index or a name".into());
        }
        Ok(match s.parse::<usize>() {
            Ok(i) => Self::Index(i),
            Err(_) => Self::Name(s.to_string()),
        })
    }
}

/// Lists the physical devices the loader sees.
pub fn adapters(instance: &Instance) -> VkResult<Vec<Adapter>> {
    // SAFETY: plain queries on a live instance.
    let devices =
        unsafe { instance.raw.enumerate_physical_devices() }.check("listing physical devices")?;
    let mut out = Vec::with_capacity(devices.len());
    for (index, raw) in devices.into_iter().enumerate() {
        // SAFETY: a plain query on a physical device the instance listed.
        let props = unsafe { instance.raw.get_physical_device_properties(raw) };
        // SAFETY: a plain query on a physical device the instance listed.
        let families = unsafe {
            instance
                .raw
                .get_physical_device_queue_family_properties(raw)
        };
        let compute = families
            .iter()
            .position(|f| f.queue_flags.contains(vk::QueueFlags::COMPUTE));
        let timestamps = compute
            .map(|i| families[i].timestamp_valid_bits > 0 && props.limits.timestamp_period > 0.0)
            .unwrap_or(false);
        out.push(Adapter {
            index,
            raw,
            name: props
                .device_name_as_c_str()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_else(|_| "(unnamed)".into()),
            kind: props.device_type,
            api_version: props.api_version,
            limits: props.limits,
            compute_family: compute.map(|i| i as u32),
            timestamps,
        });
    }
    Ok(out)
}

/// Picks the named device, or the most capable one with a compute queue.
pub fn choose(adapters: &[Adapter], selector: Option<&DeviceSelector>) -> Result<Adapter, String> {
    let usable = || adapters.iter().filter(|a| a.compute_family.is_some());
    let listing = || {
        adapters
            .iter()
            .map(|a| format!("{}: {}", a.index, a.name))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let found = match selector {
        None => usable().min_by_key(|a| a.rank()),
        Some(DeviceSelector::Index(i)) => adapters.iter().find(|a| a.index == *i),
        Some(DeviceSelector::Name(n)) => {
            let n = n.to_lowercase();
            adapters.iter().find(|a| a.name.to_lowercase().contains(&n))
        }
    };
    match (found, selector) {
        (Some(a), _) if a.compute_family.is_some() => Ok(a.clone()),
        (Some(a), _) => Err(format!(
            "device {} ({}) has no compute queue",
            a.index, a.name
        )),
        (None, None) => Err("no Vulkan device with a compute queue".into()),
        (None, Some(DeviceSelector::Index(i))) => Err(format!(
            "there is no device {i}; the devices are: {}",
            listing()
        )),
        (None, Some(DeviceSelector::Name(n))) => Err(format!(
            "no device's name contains `{n}`; the devices are: {}",
            listing()
        )),
    }
}

pub struct Device {
    pub raw: ash::Device,
    pub adapter: Adapter,
    pub queue: vk::Queue,
    pub queue_family: u32,
    /// Shared (an `Arc`) with the UI renderer, which allocates its own.
    allocator: ManuallyDrop<Arc<Mutex<Allocator>>>,
    debug_utils: Option<debug_utils::Device>,
    /// Set once the device is lost or hung (see `abandon`).
    abandoned: AtomicBool,
    /// Last field: destroyed after the device in `Drop`.
    pub instance: ManuallyDrop<Instance>,
}

impl Device {
    /// A device with extra device extensions (the swapchain, for a window).
    pub fn with_extensions(
        instance: Instance,
        adapter: Adapter,
        extensions: &[&CStr],
    ) -> VkResult<Arc<Self>> {
        let queue_family = adapter.compute_family.ok_or(VkError::NoDevice)?;
        let priorities = [1.0];
        let queue_info = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
            .queue_priorities(&priorities)];
        // SAFETY: a plain query on a live instance.
        let available = unsafe {
            instance
                .raw
                .enumerate_device_extension_properties(adapter.raw)
        }
        .check("listing device extensions")?;
        for e in extensions {
            if !available
                .iter()
                .any(|x| x.extension_name_as_c_str() == Ok(*e))
            {
                return Err(VkError::MissingExtension(e.to_string_lossy().into_owned()));
            }
        }
        // The frame's output image is written without a format in the
        // shader, so that the viewer can hand it a BGRA swapchain image.
        // SAFETY: a plain query on a live instance.
        let supported = unsafe { instance.raw.get_physical_device_features(adapter.raw) };
        if supported.shader_storage_image_write_without_format == vk::FALSE {
            return Err(VkError::MissingFeature {
                device: adapter.name.clone(),
                feature: "shaderStorageImageWriteWithoutFormat",
            });
        }
        let features =
            vk::PhysicalDeviceFeatures::default().shader_storage_image_write_without_format(true);
        let names: Vec<*const i8> = extensions.iter().map(|e| e.as_ptr()).collect();
        let info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_extension_names(&names)
            .enabled_features(&features);
        // SAFETY: the adapter came from this instance; info outlives the call.
        let raw = unsafe { instance.raw.create_device(adapter.raw, &info, None) }
            .check(format!("creating a logical device on {}", adapter.name))?;
        // SAFETY: the queue family was requested in the create info above.
        let queue = unsafe { raw.get_device_queue(queue_family, 0) };

        let mut debug_settings = gpu_allocator::AllocatorDebugSettings::default();
        debug_settings.log_leaks_on_shutdown = true;
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: instance.raw.clone(),
            device: raw.clone(),
            physical_device: adapter.raw,
            debug_settings,
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(source) => {
                // SAFETY: the device was just made here and nothing else holds it.
                unsafe { raw.destroy_device(None) };
                return Err(VkError::Alloc {
                    name: "allocator".into(),
                    source,
                });
            }
        };
        let debug_utils = instance
            .debug_utils()
            .then(|| debug_utils::Device::new(&instance.raw, &raw));
        let device = Arc::new(Self {
            raw,
            adapter,
            queue,
            queue_family,
            allocator: ManuallyDrop::new(Arc::new(Mutex::new(allocator))),
            debug_utils,
            abandoned: AtomicBool::new(false),
            instance: ManuallyDrop::new(instance),
        });
        device.set_name(device.queue, "compute queue");
        Ok(device)
    }

    /// Makes an instance (validation as `InstanceDesc::default` says) and a
    /// device on the chosen adapter.
    pub fn open(selector: Option<&DeviceSelector>) -> VkResult<Arc<Self>> {
        let instance = Instance::new(&super::InstanceDesc::default())?;
        Self::open_on(instance, selector, &[])
    }

    /// A device on the chosen adapter of a given instance.
    pub fn open_on(
        instance: Instance,
        selector: Option<&DeviceSelector>,
        extensions: &[&CStr],
    ) -> VkResult<Arc<Self>> {
        let all = adapters(&instance)?;
        if all.is_empty() {
            return Err(VkError::NoDevice);
        }
        let adapter = choose(&all, selector).map_err(VkError::NoSuchDevice)?;
        log::info!("using device {}: {}", adapter.index, adapter.name);
        Self::with_extensions(instance, adapter, extensions)
    }

    /// The allocator itself, for a library that allocates on its own (the UI).
    pub fn shared_allocator(&self) -> Arc<Mutex<Allocator>> {
        Arc::clone(&self.allocator)
    }

    pub fn allocator(&self) -> MutexGuard<'_, Allocator> {
        // A poisoned lock only means another thread panicked mid-allocation;
        // the allocator's state is still consistent enough to free into.
        self.allocator.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Names an object for validation messages and debuggers.
    pub fn set_name<H: vk::Handle>(&self, handle: H, name: &str) {
        let Some(utils) = &self.debug_utils else {
            return;
        };
        let Ok(name) = std::ffi::CString::new(name) else {
            return;
        };
        let info = vk::DebugUtilsObjectNameInfoEXT::default()
            .object_handle(handle)
            .object_name(&name);
        // SAFETY: the handle belongs to this device. Naming is best effort.
        let _ = unsafe { utils.set_debug_utils_object_name(&info) };
    }

    /// Opens a debug label around commands (shown by debuggers and in
    /// validation messages); a no-op without debug utils.
    pub fn begin_label(&self, cmd: vk::CommandBuffer, name: &str) {
        let (Some(utils), Ok(name)) = (&self.debug_utils, std::ffi::CString::new(name)) else {
            return;
        };
        let label = vk::DebugUtilsLabelEXT::default().label_name(&name);
        // SAFETY: cmd is recording on this device.
        unsafe { utils.cmd_begin_debug_utils_label(cmd, &label) };
    }

    pub fn end_label(&self, cmd: vk::CommandBuffer) {
        if let Some(utils) = &self.debug_utils {
            // SAFETY: matches a begin_label on the same command buffer.
            unsafe { utils.cmd_end_debug_utils_label(cmd) };
        }
    }

    pub fn wait_idle(&self) -> VkResult<()> {
        if self.abandoned() {
            return Ok(());
        }
        // SAFETY: a plain call on a live device.
        self.watch(unsafe { self.raw.device_wait_idle() }.check("waiting for the device"))
    }

    /// Gives the device up: it was lost, or a submission never finished.
    /// From then on nothing waits on it and nothing it may still be using
    /// is destroyed (a hung CPU driver is still running the frame); the
    /// error goes up to `main`, which says so and exits.
    pub fn abandon(&self) {
        self.abandoned.store(true, Ordering::SeqCst);
    }

    pub fn abandoned(&self) -> bool {
        self.abandoned.load(Ordering::SeqCst)
    }

    /// Passes `result` on, abandoning the device where it says the device
    /// was lost or hung.
    pub fn watch<T>(&self, result: VkResult<T>) -> VkResult<T> {
        if matches!(result, Err(VkError::DeviceLost(_) | VkError::Timeout(_))) {
            self.abandon();
        }
        result
    }
}

impl Drop for Device {
    fn drop(&mut self) {
        if self.abandoned() {
            // Leaked on purpose: the process exits with the error.
            return;
        }
        // SAFETY: every resource holds an Arc<Device>, so none is left. The
        // allocator frees its memory blocks before the device goes.
        unsafe {
            let _ = self.raw.device_wait_idle();
            if Arc::strong_count(&self.allocator) > 1 {
                log::error!(
                    "the allocator outlives the device: a UI renderer was not dropped first"
                );
            }
            ManuallyDrop::drop(&mut self.allocator);
            self.raw.destroy_device(None);
            ManuallyDrop::drop(&mut self.instance);
        }
    }
}
