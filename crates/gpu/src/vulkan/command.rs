//! A command pool with one primary command buffer and the fence that says
//! when its last submission finished.

use std::sync::{Arc, OnceLock};

use ash::vk;

use super::{Check, Device, VkError, VkResult};

/// How long a submission may take before marcher gives up on it, unless
/// `MARCHER_FRAME_TIMEOUT` (seconds) says otherwise: far beyond any frame a
/// CPU driver renders, short of looking like a hang.
const DEFAULT_FRAME_TIMEOUT_S: f64 = 120.0;

/// The frame timeout in nanoseconds, or what is wrong with
/// `MARCHER_FRAME_TIMEOUT`.
pub fn frame_timeout() -> Result<u64, String> {
    static TIMEOUT: OnceLock<Result<u64, String>> = OnceLock::new();
    TIMEOUT
        .get_or_init(|| {
            let Some(raw) = std::env::var_os("MARCHER_FRAME_TIMEOUT") else {
                return Ok((DEFAULT_FRAME_TIMEOUT_S * 1e9) as u64);
            };
            let text = raw.to_string_lossy();
            match text.trim().parse::<f64>() {
                Ok(s) if s.is_finite() && (0.1..=86_400.0).contains(&s) => Ok((s * 1e9) as u64),
                _ => Err(format!(
                    "MARCHER_FRAME_TIMEOUT={text}: give the seconds to wait for a frame, \
                     from 0.1 to 86400"
                )),
            }
        })
        .clone()
}

/// An on/off environment variable: `None` when unset or empty, `1`, `on`
/// or `true` for on, `0`, `off` or `false` for off (any case), and what is
/// wrong with anything else.
pub fn env_switch(name: &str) -> Result<Option<bool>, String> {
    let Some(raw) = std::env::var_os(name) else {
        return Ok(None);
    };
    let text = raw.to_string_lossy();
    match text.trim().to_ascii_lowercase().as_str() {
        "" => Ok(None),
        "1" | "on" | "true" => Ok(Some(true)),
        "0" | "off" | "false" => Ok(Some(false)),
        _ => Err(format!(
            "{name}={}: give 1 or 0 (on or off, true or false), or leave it unset",
            text.escape_debug()
        )),
    }
}

/// Every environment variable marcher reads, checked: what is wrong with
/// the first that is set to something marcher cannot take.
pub fn check_environment() -> Result<(), String> {
    frame_timeout()?;
    marcher_interface::shaders::compile_timeout()?;
    for name in ["MARCHER_VALIDATION", "MARCHER_SORT_TILES"] {
        env_switch(name)?;
    }
    Ok(())
}

/// The frame timeout; `app::run` has checked `MARCHER_FRAME_TIMEOUT`.
pub fn frame_timeout_ns() -> u64 {
    frame_timeout().unwrap_or((DEFAULT_FRAME_TIMEOUT_S * 1e9) as u64)
}

pub struct Commands {
    device: Arc<Device>,
    pool: vk::CommandPool,
    pub cmd: vk::CommandBuffer,
    fence: vk::Fence,
}

impl Commands {
    pub fn new(device: &Arc<Device>, name: &str) -> VkResult<Self> {
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(device.queue_family)
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid create infos on a live device; on failure what was
        // made so far is released by Drop (null handles are ignored).
        let mut this = Self {
            device: device.clone(),
            // SAFETY: valid create info on a live device.
            pool: unsafe { device.raw.create_command_pool(&pool_info, None) }
                .check(format!("creating command pool `{name}`"))?,
            cmd: vk::CommandBuffer::null(),
            fence: vk::Fence::null(),
        };
        let alloc = vk::CommandBufferAllocateInfo::default()
            .command_pool(this.pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool was just created on this device.
        this.cmd = unsafe { device.raw.allocate_command_buffers(&alloc) }
            .check(format!("allocating command buffer `{name}`"))?[0];
        // SAFETY: valid create info on a live device.
        this.fence = unsafe {
            device
                .raw
                .create_fence(&vk::FenceCreateInfo::default(), None)
        }
        .check(format!("creating fence `{name}`"))?;
        device.set_name(this.pool, name);
        device.set_name(this.cmd, name);
        device.set_name(this.fence, &format!("{name} fence"));
        Ok(this)
    }

    /// The pool, for a library that records uploads of its own (the UI).
    pub fn pool(&self) -> vk::CommandPool {
        self.pool
    }

    /// Resets the command buffer and begins a one-time recording.
    pub fn begin(&self) -> VkResult<vk::CommandBuffer> {
        let info = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: the previous submission was waited for in submit_and_wait.
        unsafe {
            self.device
                .raw
                .reset_command_buffer(self.cmd, vk::CommandBufferResetFlags::empty())
                .check("resetting a command buffer")?;
            self.device
                .raw
                .begin_command_buffer(self.cmd, &info)
                .check("beginning a command buffer")?;
        }
        Ok(self.cmd)
    }

    /// Ends recording, submits, and waits for the GPU to finish.
    pub fn submit_and_wait(&self) -> VkResult<()> {
        self.submit_and_wait_with(&[], &[], &[])
    }

    /// As `submit_and_wait`, waiting on and signalling semaphores (a
    /// swapchain image's).
    pub fn submit_and_wait_with(
        &self,
        waits: &[vk::Semaphore],
        wait_stages: &[vk::PipelineStageFlags],
        signals: &[vk::Semaphore],
    ) -> VkResult<()> {
        let cmds = [self.cmd];
        let submit = [vk::SubmitInfo::default()
            .command_buffers(&cmds)
            .wait_semaphores(waits)
            .wait_dst_stage_mask(wait_stages)
            .signal_semaphores(signals)];
        // SAFETY: the buffer is in the recording state (begin was called).
        unsafe {
            let d = &self.device.raw;
            d.end_command_buffer(self.cmd)
                .check("ending a command buffer")?;
            d.reset_fences(&[self.fence]).check("resetting a fence")?;
            self.device.watch(
                d.queue_submit(self.device.queue, &submit, self.fence)
                    .check("submitting a frame"),
            )?;
            let timeout = frame_timeout_ns();
            match d.wait_for_fences(&[self.fence], true, timeout) {
                // Still running: a hang, or a lost device that does not say
                // so. Nothing more is waited for or destroyed.
                Err(vk::Result::TIMEOUT) => {
                    return self
                        .device
                        .watch(Err(VkError::Timeout(timeout as f64 / 1e9)));
                }
                r => self.device.watch(r.check("waiting for a frame"))?,
            }
        }
        Ok(())
    }
}

impl Drop for Commands {
    fn drop(&mut self) {
        if self.device.abandoned() {
            return; // the GPU may still be using it; see Device::abandon
        }
        // SAFETY: submissions are always waited for, so nothing is in flight.
        unsafe {
            self.device.raw.destroy_fence(self.fence, None);
            self.device.raw.destroy_command_pool(self.pool, None);
        }
    }
}
