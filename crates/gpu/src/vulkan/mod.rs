//! The Vulkan layer: one file per object kind, each owning its handles and
//! releasing them on drop. Every resource holds an `Arc<Device>`, so the
//! device (and the allocator inside it, dropped first) outlives everything
//! made from it, and the instance outlives the device.

mod buffer;
mod command;
mod descriptor;
mod device;
mod image;
mod instance;
mod pipeline;
mod query;
mod swapchain;

pub use buffer::{Buffer, BufferDesc};
pub use command::{check_environment, env_switch, frame_timeout, frame_timeout_ns, Commands};
pub use descriptor::DescriptorSet;
pub use device::{adapters, choose, Adapter, Device, DeviceSelector};
pub use image::{Image, ImageDesc};
pub use instance::{Instance, InstanceDesc, ValidationCounts};
pub use pipeline::{ComputePipeline, PipelineDesc};
pub use query::TimestampPool;
pub use swapchain::{Surface, Swapchain};

use ash::vk;

/// What can go wrong below the renderer. Device loss is kept apart because
/// the only thing to do about it is to stop and say so.
#[derive(Debug, thiserror::Error)]
pub enum VkError {
    #[error(
        "could not load the Vulkan loader ({0}); install the Debian packages libvulkan1 and \
         mesa-vulkan-drivers (scripts/setup.sh does)"
    )]
    Loader(String),
    #[error(
        "no Vulkan device found; install the Debian package mesa-vulkan-drivers for lavapipe, \
         the CPU driver (scripts/setup.sh does)"
    )]
    NoDevice,
    #[error("{0} cannot present to this window (no surface support on its compute queue)")]
    NoPresent(String),
    /// The window went away under the swapchain (destroyed from outside).
    #[error("the window's surface is gone")]
    SurfaceLost,
    #[error("the Vulkan driver lacks the extension {0}")]
    MissingExtension(String),
    #[error("{device} lacks the feature {feature}, which marcher needs")]
    MissingFeature {
        device: String,
        feature: &'static str,
    },
    /// `--device` named nothing that exists: the user's mistake, not the system's.
    #[error("{0}")]
    NoSuchDevice(String),
    #[error(
        "the Vulkan device was lost while {0} (the driver gave up on the GPU, as it does after \
         a frame that runs too long); marcher stops"
    )]
    DeviceLost(String),
    #[error(
        "the GPU did not finish a frame within {0} s, so marcher gave up on it: a hang (a \
         distance function that never returns?) or a driver fault; MARCHER_FRAME_TIMEOUT sets \
         the wait in seconds"
    )]
    Timeout(f64),
    #[error("{what} failed: {result:?}")]
    Call { what: String, result: vk::Result },
    #[error("could not allocate memory for `{name}`: {source}")]
    Alloc {
        name: String,
        source: gpu_allocator::AllocationError,
    },
}

pub type VkResult<T> = Result<T, VkError>;

/// Attaches what was being done to a raw Vulkan result.
pub(crate) trait Check<T> {
    fn check(self, what: impl Into<String>) -> VkResult<T>;
}

impl<T> Check<T> for Result<T, vk::Result> {
    fn check(self, what: impl Into<String>) -> VkResult<T> {
        self.map_err(|result| match result {
            vk::Result::ERROR_DEVICE_LOST => VkError::DeviceLost(what.into()),
            vk::Result::ERROR_SURFACE_LOST_KHR => VkError::SurfaceLost,
            result => VkError::Call {
                what: what.into(),
                result,
            },
        })
    }
}
