//! Timestamp queries: with profiling on, each run of consecutive passes of one step gets a
//! compute pass of its own with a timestamp at either end (for `nettear bench`).

use crate::error::{Error, Result};

/// Most timed groups per frame.
const MAX_GROUPS: u32 = 32;

pub struct Profiler {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f64,
}

impl Profiler {
    /// A profiler, where the adapter offers timestamp queries.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Option<Self> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        let bytes = 2 * MAX_GROUPS as u64 * 8;
        let buffer = |label, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes,
                usage,
                mapped_at_creation: false,
            })
        };
        Some(Self {
            queries: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("stage timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2 * MAX_GROUPS,
            }),
            resolve: buffer(
                "timestamp resolve",
                wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            ),
            readback: buffer(
                "timestamp readback",
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            ),
            period_ns: queue.get_timestamp_period() as f64,
        })
    }

    /// The timestamp writes of compute pass `group`.
    pub fn writes(&self, group: usize) -> wgpu::ComputePassTimestampWrites<'_> {
        wgpu::ComputePassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(2 * group as u32),
            end_of_pass_write_index: Some(2 * group as u32 + 1),
        }
    }

    /// Copies the timestamps of `groups` compute passes where [`Profiler::read`] finds them.
    pub fn resolve(&self, enc: &mut wgpu::CommandEncoder, groups: usize) {
        let queries = 2 * groups as u32;
        enc.resolve_query_set(&self.queries, 0..queries, &self.resolve, 0);
        enc.copy_buffer_to_buffer(&self.resolve, 0, &self.readback, 0, queries as u64 * 8);
    }

    /// Milliseconds of each of the submitted frame's compute passes, labelled.
    pub fn read(
        &self,
        device: &wgpu::Device,
        labels: &[&'static str],
    ) -> Result<Vec<(&'static str, f64)>> {
        let slice = self.readback.slice(..labels.len() as u64 * 16);
        slice.map_async(wgpu::MapMode::Read, |_| {});
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| Error::Gpu(format!("reading timestamps: {e}")))?;
        let view = slice
            .get_mapped_range()
            .map_err(|e| Error::Gpu(format!("reading timestamps: {e}")))?;
        let ticks: &[u64] = bytemuck::cast_slice(&view);
        let ms = labels
            .iter()
            .enumerate()
            .map(|(g, label)| {
                let ticks = ticks[2 * g + 1].saturating_sub(ticks[2 * g]);
                (*label, ticks as f64 * self.period_ns / 1e6)
            })
            .collect();
        drop(view);
        self.readback.unmap();
        Ok(ms)
    }
}
