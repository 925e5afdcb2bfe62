//! GPU time per kernel from timestamp queries (`wgpu::Features::TIMESTAMP_QUERY`).
//!
//! When profiling is on, every compute pass a submission records writes a timestamp at its
//! beginning and end; after the submission the pairs are resolved, read back and added to the
//! kernel's total. Reading back waits for the GPU, so profiled renders are slower in wall time:
//! the totals are GPU execution time of each kernel, not the render's wall time.

use std::collections::BTreeMap;

use candela_shaders::Kernel;

use crate::error::WgpuError;
use crate::gpu::Gpu;

/// Timestamp pairs one submission may record (two queries each).
pub const MAX_PASSES: u32 = 2048;

/// Accumulated GPU time of one kernel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KernelTime {
    /// Dispatches timed.
    pub dispatches: u64,
    /// Total GPU seconds between the passes' begin and end timestamps.
    pub seconds: f64,
}

/// The query set, its resolve buffer and the totals.
pub struct Profiler {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    /// Nanoseconds per timestamp tick.
    period_ns: f64,
    /// Kernels of the timestamp pairs recorded in the open submission, in order.
    pending: Vec<Kernel>,
    totals: BTreeMap<&'static str, KernelTime>,
}

impl Profiler {
    /// A profiler, if the device was created with `TIMESTAMP_QUERY`.
    pub fn new(gpu: &Gpu) -> Result<Profiler, WgpuError> {
        if !gpu
            .device
            .features()
            .contains(wgpu::Features::TIMESTAMP_QUERY)
        {
            return Err(WgpuError::Unsupported(
                "kernel profiling (the device lacks TIMESTAMP_QUERY)",
            ));
        }
        let queries = gpu.device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("kernel timestamps"),
            ty: wgpu::QueryType::Timestamp,
            count: 2 * MAX_PASSES,
        });
        let resolve = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("timestamp resolve"),
            size: 2 * MAX_PASSES as u64 * wgpu::QUERY_SIZE as u64,
            usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        Ok(Profiler {
            queries,
            resolve,
            period_ns: gpu.queue.get_timestamp_period() as f64,
            pending: Vec::new(),
            totals: BTreeMap::new(),
        })
    }

    /// The timestamp writes of the next compute pass, running `k`; `None` once the submission
    /// holds [`MAX_PASSES`] timed passes (later passes go untimed).
    pub fn pass_writes(&mut self, k: Kernel) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
        let n = self.pending.len() as u32;
        if n >= MAX_PASSES {
            return None;
        }
        self.pending.push(k);
        Some(wgpu::ComputePassTimestampWrites {
            query_set: &self.queries,
            beginning_of_pass_write_index: Some(2 * n),
            end_of_pass_write_index: Some(2 * n + 1),
        })
    }

    /// Resolves the open submission's timestamps into the resolve buffer (call before finishing
    /// the encoder).
    pub fn resolve(&self, enc: &mut wgpu::CommandEncoder) {
        let n = self.pending.len() as u32;
        if n > 0 {
            enc.resolve_query_set(&self.queries, 0..2 * n, &self.resolve, 0);
        }
    }

    /// Reads the resolved timestamps back (after the submission) and adds them to the totals.
    pub fn collect(&mut self, gpu: &Gpu) -> Result<(), WgpuError> {
        let n = self.pending.len();
        if n == 0 {
            return Ok(());
        }
        let bytes = gpu.read(&self.resolve, 0, (2 * n * wgpu::QUERY_SIZE as usize) as u64)?;
        let ticks: &[u64] = bytemuck::cast_slice(&bytes);
        for (i, k) in self.pending.drain(..).enumerate() {
            let (t0, t1) = (ticks[2 * i], ticks[2 * i + 1]);
            let t = self.totals.entry(k.entry_point()).or_default();
            t.dispatches += 1;
            t.seconds += t1.saturating_sub(t0) as f64 * self.period_ns * 1e-9;
        }
        Ok(())
    }

    /// Totals per kernel entry point since the last [`Profiler::reset`].
    pub fn totals(&self) -> Vec<(&'static str, KernelTime)> {
        self.totals.iter().map(|(k, v)| (*k, *v)).collect()
    }

    /// Clears the totals.
    pub fn reset(&mut self) {
        self.totals.clear();
    }
}
