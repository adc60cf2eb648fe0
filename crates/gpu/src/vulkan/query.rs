//! Timestamp queries: a pool of `count` timestamps, read back as
//! nanoseconds (ticks times `timestampPeriod`).

use std::sync::Arc;

use ash::vk;

use super::{Check, Device, VkResult};

pub struct TimestampPool {
    device: Arc<Device>,
    pool: vk::QueryPool,
    count: u32,
    period_ns: f64,
    valid_mask: u64,
}

impl TimestampPool {
    /// `None` where the device cannot write timestamps on its compute queue.
    pub fn new(device: &Arc<Device>, name: &str, count: u32) -> VkResult<Option<Self>> {
        if !device.adapter.timestamps {
            return Ok(None);
        }
        // SAFETY: plain queries and a valid create info on a live device.
        let families = unsafe {
            device
                .instance
                .raw
                .get_physical_device_queue_family_properties(device.adapter.raw)
        };
        let bits = families[device.queue_family as usize].timestamp_valid_bits;
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(count);
        // SAFETY: valid create info on a live device.
        let pool = unsafe { device.raw.create_query_pool(&info, None) }
            .check(format!("creating query pool `{name}`"))?;
        device.set_name(pool, name);
        Ok(Some(Self {
            device: device.clone(),
            pool,
            count,
            period_ns: f64::from(device.adapter.limits.timestamp_period),
            valid_mask: if bits >= 64 {
                u64::MAX
            } else {
                (1u64 << bits) - 1
            },
        }))
    }

    /// Resets every query; record before the first `write` of a frame.
    pub fn reset(&self, cmd: vk::CommandBuffer) {
        // SAFETY: cmd is recording outside a render pass.
        unsafe {
            self.device
                .raw
                .cmd_reset_query_pool(cmd, self.pool, 0, self.count)
        };
    }

    pub fn write(&self, cmd: vk::CommandBuffer, index: u32, stage: vk::PipelineStageFlags) {
        // SAFETY: index < count (callers index by their own pass list).
        unsafe {
            self.device
                .raw
                .cmd_write_timestamp(cmd, stage, self.pool, index)
        };
    }

    /// Reads every timestamp in nanoseconds, waiting for them to be written.
    pub fn read_ns(&self) -> VkResult<Vec<f64>> {
        let mut ticks = vec![0u64; self.count as usize];
        // SAFETY: the buffer holds `count` 64-bit results.
        unsafe {
            self.device.raw.get_query_pool_results(
                self.pool,
                0,
                &mut ticks,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .check("reading timestamps")?;
        Ok(ticks
            .iter()
            .map(|t| (t & self.valid_mask) as f64 * self.period_ns)
            .collect())
    }

    /// Nanoseconds between two timestamps read by `read_ns`, never negative.
    pub fn elapsed_ns(stamps: &[f64], from: usize, to: usize) -> f64 {
        (stamps[to] - stamps[from]).max(0.0)
    }
}

impl Drop for TimestampPool {
    fn drop(&mut self) {
        if self.device.abandoned() {
            return; // the GPU may still be using it; see Device::abandon
        }
        // SAFETY: no submission using the pool is in flight.
        unsafe { self.device.raw.destroy_query_pool(self.pool, None) };
    }
}
