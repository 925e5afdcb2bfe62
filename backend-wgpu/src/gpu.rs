//! The device, queue and adapter facts, plus the few helpers every other module uses: error
//! scopes, limit-checked buffer creation, read-back and dispatch sizing.

use std::sync::{Arc, Mutex};
use std::time::Instant;

use crate::error::WgpuError;
use crate::host_trace::{HostEventKind, HostTrace};

/// Smallest storage buffer: larger than any record a shader reads as an array element.
pub const MIN_STORAGE_BYTES: u64 = 256;

/// A wgpu device with its queue, adapter info and limits.
pub struct Gpu {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The adapter it came from.
    pub info: wgpu::AdapterInfo,
    /// The device's limits.
    pub limits: wgpu::Limits,
    /// Errors that escaped every scope (only when we own the device).
    uncaptured: Arc<Mutex<Vec<String>>>,
    /// The host timeline, while one is recorded ([`Gpu::set_host_trace`]).
    trace: Mutex<Option<HostTrace>>,
}

impl Gpu {
    /// Wraps a device; when `own` is set, uncaptured errors are recorded instead of panicking.
    pub fn new(
        device: wgpu::Device,
        queue: wgpu::Queue,
        info: wgpu::AdapterInfo,
        own: bool,
    ) -> Gpu {
        let uncaptured = Arc::new(Mutex::new(Vec::new()));
        if own {
            let sink = uncaptured.clone();
            device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
                if let Ok(mut v) = sink.lock() {
                    v.push(e.to_string());
                }
            }));
        }
        let limits = device.limits();
        Gpu {
            device,
            queue,
            info,
            limits,
            uncaptured,
            trace: Mutex::new(None),
        }
    }

    /// Starts recording a fresh host timeline (`on`), or stops and drops it.
    pub fn set_host_trace(&self, on: bool) {
        if let Ok(mut t) = self.trace.lock() {
            *t = on.then(HostTrace::default);
        }
    }

    /// The host timeline recorded so far (recording goes on), if one is on.
    pub fn host_trace(&self) -> Option<HostTrace> {
        self.trace.lock().ok().and_then(|t| t.clone())
    }

    /// Adds an event that began at `began` and ends now to the timeline, if one is recorded.
    pub fn trace_event(&self, kind: HostEventKind, label: &str, size: u64, began: Instant) {
        if let Ok(mut t) = self.trace.lock() {
            if let Some(t) = t.as_mut() {
                t.record(kind, label, size, began);
            }
        }
    }

    /// Runs `f` inside validation and out-of-memory error scopes; any error becomes `Err`.
    pub fn scoped<T>(&self, f: impl FnOnce() -> Result<T, WgpuError>) -> Result<T, WgpuError> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let val = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let r = f();
        let e_val = pollster::block_on(val.pop());
        let e_oom = pollster::block_on(oom.pop());
        if let Some(e) = e_val.or(e_oom) {
            return Err(e.into());
        }
        if let Ok(mut v) = self.uncaptured.lock() {
            if let Some(e) = v.drain(..).next() {
                return Err(WgpuError::Device(e));
            }
        }
        r
    }

    /// Refuses a buffer of `bytes` that a shader binds whole, naming the limit it breaks.
    pub fn check_binding(&self, what: &'static str, bytes: u64) -> Result<(), WgpuError> {
        if bytes > self.limits.max_buffer_size {
            return Err(WgpuError::Limit {
                what,
                limit: "max_buffer_size",
                needed: bytes,
                allowed: self.limits.max_buffer_size,
            });
        }
        if bytes > self.limits.max_storage_buffer_binding_size {
            return Err(WgpuError::Limit {
                what,
                limit: "max_storage_buffer_binding_size",
                needed: bytes,
                allowed: self.limits.max_storage_buffer_binding_size,
            });
        }
        Ok(())
    }

    /// A storage buffer of at least `bytes` (rounded up to 16), limit-checked. Never smaller than
    /// [`MIN_STORAGE_BYTES`]: a shader's runtime array needs room for one element even when the
    /// scene has none (an empty scene binds empty triangle and node arrays).
    pub fn storage(&self, what: &'static str, bytes: u64) -> Result<wgpu::Buffer, WgpuError> {
        let size = bytes.max(MIN_STORAGE_BYTES).div_ceil(16) * 16;
        self.check_binding(what, size)?;
        Ok(self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(what),
            size,
            usage: wgpu::BufferUsages::STORAGE
                | wgpu::BufferUsages::COPY_DST
                | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        }))
    }

    /// A storage buffer holding `data` (padded, never smaller than [`MIN_STORAGE_BYTES`]).
    pub fn storage_init(&self, what: &'static str, data: &[u8]) -> Result<wgpu::Buffer, WgpuError> {
        let b = self.storage(what, data.len() as u64)?;
        if !data.is_empty() {
            let mut padded = data.to_vec();
            padded.resize(data.len().div_ceil(4) * 4, 0);
            self.queue.write_buffer(&b, 0, &padded);
        }
        Ok(b)
    }

    /// A uniform buffer of `bytes`.
    pub fn uniform(&self, what: &'static str, bytes: u64) -> wgpu::Buffer {
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(what),
            size: bytes.max(16).div_ceil(16) * 16,
            // COPY_SRC: a frame that grows mid-frame copies its camera into the new buffers.
            usage: wgpu::BufferUsages::UNIFORM
                | wgpu::BufferUsages::COPY_DST
                | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        })
    }

    /// Copies `size` bytes at `offset` of `src` back to the host (waits for the GPU).
    pub fn read(&self, src: &wgpu::Buffer, offset: u64, size: u64) -> Result<Vec<u8>, WgpuError> {
        let mut data = vec![0u8; size as usize];
        self.read_into(src, offset, &mut data)?;
        Ok(data)
    }

    /// Copies `dst.len()` bytes at `offset` of `src` straight into `dst` (waits for the GPU):
    /// one copy out of the mapped staging buffer, no intermediate allocation. The staging
    /// buffer is made for this read and dropped after it: a 64 MB read-back buffer kept alive
    /// across gathers made the H100 cache phase 5x slower (BENCHMARKS.md §6, session 5).
    pub fn read_into(
        &self,
        src: &wgpu::Buffer,
        offset: u64,
        dst: &mut [u8],
    ) -> Result<(), WgpuError> {
        self.read_many_into(&mut [(src, offset, dst)])
    }

    /// [`Gpu::read_into`] for several ranges at once: every `(src, offset, dst)` is copied into
    /// one staging buffer in one submission, and mapped once, so the host waits for the GPU once.
    /// Sizes and offsets must be multiples of 4 bytes.
    pub fn read_many_into(
        &self,
        ranges: &mut [(&wgpu::Buffer, u64, &mut [u8])],
    ) -> Result<(), WgpuError> {
        let total: u64 = ranges.iter().map(|r| r.2.len() as u64).sum();
        if total == 0 {
            return Ok(());
        }
        let began = Instant::now();
        let staging = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("readback"),
            size: total,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("readback"),
            });
        let mut at = 0u64;
        for (src, offset, dst) in ranges.iter() {
            let size = dst.len() as u64;
            if size > 0 {
                enc.copy_buffer_to_buffer(src, *offset, &staging, at, size);
            }
            at += size;
        }
        let index = self.queue.submit([enc.finish()]);
        self.trace_event(
            HostEventKind::Submit,
            "readback",
            ranges.len() as u64,
            began,
        );
        let mut parts: Vec<&mut [u8]> = ranges.iter_mut().map(|r| &mut *r.2).collect();
        self.map_read_parts("readback", &staging, index, &mut parts)
    }

    /// Maps `staging` (a `MAP_READ` buffer written by submission `index`), waiting for that
    /// submission only, and returns its bytes; `what` names the wait in the host timeline.
    pub fn map_read(
        &self,
        what: &str,
        staging: &wgpu::Buffer,
        index: wgpu::SubmissionIndex,
    ) -> Result<Vec<u8>, WgpuError> {
        let mut data = vec![0u8; staging.size() as usize];
        self.map_read_parts(what, staging, index, &mut [&mut data])?;
        Ok(data)
    }

    /// Maps as many bytes of `staging` (written by submission `index`) as `parts` hold in all,
    /// waiting for that submission only, copies them into the parts one after another, and
    /// unmaps.
    fn map_read_parts(
        &self,
        what: &str,
        staging: &wgpu::Buffer,
        index: wgpu::SubmissionIndex,
        parts: &mut [&mut [u8]],
    ) -> Result<(), WgpuError> {
        let began = Instant::now();
        let size: u64 = parts.iter().map(|p| p.len() as u64).sum();
        let (tx, rx) = std::sync::mpsc::channel();
        staging.map_async(wgpu::MapMode::Read, ..size, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(index),
                timeout: None,
            })
            .map_err(|e| WgpuError::Device(e.to_string()))?;
        match rx.recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(WgpuError::Device(format!("map failed: {e}"))),
            Err(_) => return Err(WgpuError::Device("map callback never ran".into())),
        }
        {
            let view = staging
                .slice(..size)
                .get_mapped_range()
                .map_err(|e| WgpuError::Device(e.to_string()))?;
            let mut at = 0usize;
            for p in parts.iter_mut() {
                p.copy_from_slice(&view[at..at + p.len()]);
                at += p.len();
            }
        }
        staging.unmap();
        self.trace_event(HostEventKind::Wait, what, size, began);
        Ok(())
    }

    /// Waits until the queue is idle.
    pub fn wait(&self) -> Result<(), WgpuError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| WgpuError::Device(e.to_string()))
    }

    /// Workgroup counts covering `items` items with `wg`-wide workgroups, spilling into y past
    /// the per-dimension limit (shaders compute `y·nx·wg + x`).
    pub fn groups(&self, items: u32, wg: u32) -> (u32, u32) {
        let g = items.div_ceil(wg).max(1);
        let max = self.limits.max_compute_workgroups_per_dimension.max(1);
        if g <= max {
            (g, 1)
        } else {
            (max, g.div_ceil(max))
        }
    }
}
