//! # candela-wgpu
//!
//! The GPU [`Device`] of Candela: the seven stages of PAPER §4.1 as WGSL compute kernels
//! (`candela-shaders`) on wgpu, tested against the CPU backend.
//!
//! * **Lanes as structure of arrays.** Rays, paths, hits, shadow masks and the split
//!   traversal's states and leaf lists live in separate storage buffers, allocated once per
//!   frame ([`frame`]). After ray generation and after every bounce an order-preserving
//!   prefix-sum compaction moves the live lanes into the other half of a ping-pong pair, so
//!   dead paths occupy no threads and the Morton coherence of the rays survives.
//! * **Traversal.** The merged traverse+intersect kernel (one ray per thread, or persistent
//!   threads fetching batches from an atomic counter, [`MergedKernel`]) and the paper's split
//!   kernels (leaf lists + kd-restart), selected per render by
//!   [`TraversalMode`].
//! * **Only what the scene needs.** Pipelines are specialised with the scene's feature bits
//!   (pipeline-overridable constants), and the traversal stack is sized by the tree's depth
//!   bound.
//! * **Limits and errors.** Every buffer is checked against the adapter's limits before it is
//!   created; validation and out-of-memory errors are caught with error scopes and returned as
//!   [`WgpuError`], never panicked on.
//!
//! ```no_run
//! use candela_core::{accel::KdParams, driver, scene::{PreparedScene, Scene}};
//! use candela_core::device::Device;
//! # fn scene() -> Scene { Scene::default() }
//! let prepared = PreparedScene::new(&scene(), &KdParams::default()).unwrap();
//! let mut device = candela_wgpu::WgpuDevice::new().unwrap();
//! device.load_scene(&prepared).unwrap();
//! let settings = driver::RenderSettings { width: 320, height: 240, ..Default::default() };
//! let (image, stats) = driver::render(&mut device, &prepared, &settings, &mut driver::SilentHost).unwrap();
//! ```

pub mod error;
pub mod frame;
pub mod gpu;
pub mod host_trace;
pub mod hybrid;
pub mod profile;
pub mod programs;
pub mod scene;

use candela_core::convergence::{FilmPixel, TileEstimateSums, TileRecord};
use candela_core::device::{Device, DeviceCounters, DeviceInfo, TraversalMode};
use candela_core::geometry::{Hit, Ray};
use candela_core::integrator::{FrameParams, PathState};
use candela_core::irradiance::{
    CachePoint, CacheRecord, FirstRound, GBufferTexel, GatherRounds, GatherSample, IrradianceCache,
    RecordParams, Stratification,
};
use candela_core::scene::{CameraFrame, PreparedScene};
use candela_shaders::records::{ctrl, dispatch};
use candela_shaders::Kernel;

pub use error::WgpuError;
use frame::FrameBuffers;
use gpu::Gpu;
use host_trace::HostEventKind;
pub use host_trace::HostTrace;
pub use profile::KernelTime;
use profile::Profiler;
use programs::Programs;
pub use programs::{KernelOptions, DEFAULT_STACK_CAP};
use scene::SceneBuffers;

/// Paths per pass by default (4096 tiles of 16×16 at one ray per pixel), lowered to what the
/// adapter's limits allow.
pub const DEFAULT_MAX_PATHS: u32 = 1 << 20;

/// Paths per pass on discrete and integrated GPUs (about 1 GB of lane buffers): enough for
/// `rays_per_pixel` to reach 4 at 1024×768, so each pass keeps the whole GPU busy.
pub const LARGE_GPU_MAX_PATHS: u32 = 1 << 22;

/// Default of [`WgpuDevice::set_tail_lanes`]: a quarter of the threads an H100 keeps resident,
/// so that the tail kernel's lanes all run at once.
pub const DEFAULT_TAIL_LANES: u32 = 1 << 16;

/// Default of [`WgpuDevice::set_bounce_chunk`]: two bounces a submission, so that the last few
/// paths reach the tail kernel after four bounces rather than eight (BENCHMARKS.md §6, session
/// 23: pt, the gathers and the hybrid passes all gain from it on an H100).
pub const DEFAULT_BOUNCE_CHUNK: u32 = 2;

/// Workgroup width of the per-lane kernels (`WG` in `bindings.wgsl`).
const WG: u32 = 64;
/// Workgroup width of the compaction kernels (`SCAN_WG`).
const SCAN_WG: u32 = 256;
/// Workgroup width of the persistent kernel (`PERSISTENT_WG`).
const PERSISTENT_WG: u32 = 64;
/// Rays per batch of the persistent kernel (`PERSISTENT_BATCH`: one per thread).
const BATCH: u32 = 64;

/// Which merged traverse+intersect kernel [`TraversalMode::Merged`] runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum MergedKernel {
    /// One ray per thread.
    #[default]
    PerRay,
    /// Persistent threads: a fixed number of workgroups fetch ray batches from an atomic
    /// counter.
    Persistent,
}

/// The rays, paths, hits and shadow masks of the live lanes, on the host (test and debug hook:
/// run one stage on both backends from the same input).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LaneData {
    /// Current rays.
    pub rays: Vec<Ray>,
    /// Path states.
    pub paths: Vec<PathState>,
    /// Closest hits.
    pub hits: Vec<Hit>,
    /// Shadow masks.
    pub masks: Vec<u32>,
}

/// One dispatch of a recorded sequence.
#[derive(Clone, Copy)]
enum Op {
    /// Kernel over `items` items (threads, or workgroups for `Save`/single-group kernels).
    Run(Kernel, u32),
    /// Kernel over the current lane count, with the workgroup counts `compact_finish` wrote at
    /// word `at` of the dispatch-argument buffer (`records::dispatch`).
    RunIndirect(Kernel, usize),
    /// Zero control word `w`.
    Clear(usize),
    /// Flip the ping-pong parity (after a compaction).
    Flip,
}

/// The wgpu device.
pub struct WgpuDevice {
    gpu: Gpu,
    max_paths: u32,
    merged: MergedKernel,
    persistent_groups: u32,
    programs: Option<Programs>,
    scene: Option<SceneBuffers>,
    frame: Option<FrameBuffers>,
    params: Option<FrameParams>,
    n_tiles: u32,
    parity: usize,
    /// Upper bound of the live lanes (exact after `alive_paths`).
    alive: u32,
    split_fresh: bool,
    pass_open: bool,
    rays: u64,
    invalid: u64,
    /// Hybrid mode: the cache, its buffers and counters (`hybrid.rs`).
    hybrid: hybrid::Hybrid,
    /// Bounces recorded per submission by `run_bounces`.
    bounce_chunk: u32,
    /// `run_bounces` shades with the fused `bounce_tail` kernel where it is compiled.
    fused_tail: bool,
    /// Live lanes at or below which the fused bounce loop hands its paths to `bounce_finish`.
    tail_lanes: u32,
    /// The hybrid tail runs four threads a path (`bounce_finish_hybrid_quad`).
    quad_tail: bool,
    /// How the kernels are compiled (runtime checks, mailbox).
    options: KernelOptions,
    profiler: Option<Profiler>,
    /// The merged gather sends its samples to the host ([`WgpuDevice::set_host_merge`]).
    host_merge: bool,
}

impl WgpuDevice {
    /// Creates its own adapter (high performance, any backend) and device, with the adapter's
    /// full limits.
    pub fn new() -> Result<WgpuDevice, WgpuError> {
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle());
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            force_fallback_adapter: false,
            compatible_surface: None,
            apply_limit_buckets: false,
        }))
        .map_err(|e| WgpuError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        // Timestamps only feed the optional kernel profiler; ask for them where they exist.
        let features = adapter.features() & wgpu::Features::TIMESTAMP_QUERY;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("candela"),
            required_features: features,
            required_limits: adapter.limits(),
            experimental_features: wgpu::ExperimentalFeatures::default(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| WgpuError::RequestDevice(e.to_string()))?;
        Ok(WgpuDevice::wrap(Gpu::new(device, queue, info, true)))
    }

    /// The same as [`WgpuDevice::new`] (for harnesses that spell out that it blocks).
    pub fn new_blocking() -> Result<WgpuDevice, WgpuError> {
        WgpuDevice::new()
    }

    /// Uses a device the host already owns (its limits as requested by the host). Errors of
    /// Candela's work are caught with error scopes; the host's uncaptured-error handler is left
    /// alone.
    pub fn from_device(
        device: wgpu::Device,
        queue: wgpu::Queue,
        adapter_info: wgpu::AdapterInfo,
    ) -> WgpuDevice {
        WgpuDevice::wrap(Gpu::new(device, queue, adapter_info, false))
    }

    fn wrap(gpu: Gpu) -> WgpuDevice {
        // The largest lane buffer (a leaf list per lane) must fit one binding.
        let by_limit = gpu
            .limits
            .max_storage_buffer_binding_size
            .min(gpu.limits.max_buffer_size)
            / std::mem::size_of::<candela_core::accel::LeafList>() as u64;
        // A big GPU needs millions of paths in flight (an H100 holds ~2.7e5 resident threads);
        // a software rasteriser (lavapipe) gains nothing from them and would only pay the memory.
        let wanted = if gpu.info.device_type == wgpu::DeviceType::Cpu {
            DEFAULT_MAX_PATHS
        } else {
            LARGE_GPU_MAX_PATHS
        };
        let max_paths = (wanted as u64).min(by_limit).max(256) as u32;
        WgpuDevice {
            gpu,
            max_paths: max_paths / 256 * 256,
            merged: MergedKernel::default(),
            // 32 two-warp workgroups per SM on a 132-SM H100.
            persistent_groups: 4224,
            programs: None,
            scene: None,
            frame: None,
            params: None,
            n_tiles: 0,
            parity: 0,
            alive: 0,
            split_fresh: true,
            pass_open: false,
            rays: 0,
            invalid: 0,
            bounce_chunk: DEFAULT_BOUNCE_CHUNK,
            fused_tail: true,
            tail_lanes: DEFAULT_TAIL_LANES,
            quad_tail: true,
            options: KernelOptions::default(),
            profiler: None,
            host_merge: false,
            hybrid: hybrid::Hybrid::default(),
        }
    }

    /// Changes the ray budget of a pass (the paper's `TMAX · T²`); takes effect at the next
    /// `begin_frame`.
    pub fn with_max_paths(mut self, max_paths: u32) -> WgpuDevice {
        self.max_paths = max_paths.clamp(256, self.max_paths.max(256)) / 256 * 256;
        self
    }

    /// Where the merged gather (`Device::gather_begin`, `gather_rounds`, `gather_end`) merges
    /// its rounds and builds its records: on the GPU (the default; only statistics and records
    /// are read back), or, with `on`, on the host from read-back samples, as the trait's default
    /// methods do (for comparisons and benchmarks).
    pub fn set_host_merge(&mut self, on: bool) {
        self.host_merge = on;
    }

    /// Selects the merged kernel.
    pub fn set_merged_kernel(&mut self, k: MergedKernel) {
        self.merged = k;
    }

    /// The merged kernel in use.
    pub fn merged_kernel(&self) -> MergedKernel {
        self.merged
    }

    /// Workgroups the persistent kernel launches (at most).
    pub fn set_persistent_groups(&mut self, groups: u32) {
        self.persistent_groups = groups.max(1);
    }

    /// Turns per-kernel GPU timing on or off (needs `TIMESTAMP_QUERY`, which
    /// [`WgpuDevice::new`] requests where the adapter has it). Timing waits for the GPU after
    /// every submission: use it to see where GPU time goes, not to time renders.
    pub fn set_profiling(&mut self, on: bool) -> Result<(), WgpuError> {
        self.profiler = if on {
            Some(Profiler::new(&self.gpu)?)
        } else {
            None
        };
        Ok(())
    }

    /// Starts recording a fresh host timeline ([`HostTrace`]: each submission's recording time
    /// and each read-back's wait), or stops (`false`). Unlike [`WgpuDevice::set_profiling`] it
    /// adds no waits, so it shows where the GPU idles in a render timed as usual.
    pub fn set_host_trace(&mut self, on: bool) {
        self.gpu.set_host_trace(on);
    }

    /// The host timeline since [`WgpuDevice::set_host_trace`], if one is recorded.
    pub fn host_trace(&self) -> Option<HostTrace> {
        self.gpu.host_trace()
    }

    /// GPU seconds and dispatch counts per kernel entry point since profiling was turned on
    /// (or [`WgpuDevice::reset_kernel_times`]); empty when profiling is off.
    pub fn kernel_times(&self) -> Vec<(&'static str, KernelTime)> {
        self.profiler.as_ref().map_or(Vec::new(), |p| p.totals())
    }

    /// Clears the per-kernel totals.
    pub fn reset_kernel_times(&mut self) {
        if let Some(p) = self.profiler.as_mut() {
            p.reset();
        }
    }

    /// Bounces [`Device::run_bounces`] records per submission with indirect dispatch (default
    /// [`DEFAULT_BOUNCE_CHUNK`]); 0 selects the stage-by-stage loop that reads the lane count
    /// back before every bounce ([`candela_core::device::step_bounces`], kept for comparison).
    /// Between submissions it checks, without stalling the GPU, whether the paths have all
    /// ended.
    pub fn set_bounce_chunk(&mut self, bounces: u32) {
        self.bounce_chunk = bounces;
    }

    /// Whether the indirect bounce loop runs stages 4–6 and the compaction as one kernel
    /// (`bounce_tail`, or `bounce_tail_hybrid` in the hybrid passes; default on) or as the
    /// five separate kernels (kept for comparison). Both give the same image bit for bit; the
    /// fused kernels need 10 (hybrid: 12) storage buffers per stage, and a device allowing
    /// fewer always runs the separate kernels.
    pub fn set_fused_tail(&mut self, on: bool) {
        self.fused_tail = on;
    }

    /// Live lanes at or below which the indirect bounce loop (fused pt, or hybrid shading) stops
    /// dispatching bounce by bounce and runs each remaining path to its end in one thread
    /// (`bounce_finish`, `bounce_finish_hybrid`; the same image bit for bit). In a closed, lit
    /// scene a few paths of a batch survive Russian roulette to the depth cap, and each of those
    /// last bounces costs the latency of its dispatches for a handful of rays. A loop that starts
    /// with at most `lanes` paths is the tail kernel alone (one dispatch: a megakernel, so
    /// `u32::MAX` renders every pass that way). 0 turns it off; default [`DEFAULT_TAIL_LANES`].
    pub fn set_tail_lanes(&mut self, lanes: u32) {
        self.tail_lanes = lanes;
    }

    /// Whether the hybrid passes' tail kernel runs four threads a path
    /// (`bounce_finish_hybrid_quad`, the default) or one (`bounce_finish_hybrid`). The four
    /// split each vertex's light samples, so that a lone path's bounce waits on one shadow ray
    /// instead of four; the image is the same bit for bit.
    pub fn set_quad_tail(&mut self, on: bool) {
        self.quad_tail = on;
    }

    /// The hybrid passes' tail kernel [`WgpuDevice::set_quad_tail`] selects.
    fn hybrid_tail_kernel(&self) -> Kernel {
        if self.quad_tail {
            Kernel::BounceFinishHybridQuad
        } else {
            Kernel::BounceFinishHybrid
        }
    }

    /// Whether [`Device::run_bounces`] runs the fused `bounce_tail` kernel in pt mode (on, and
    /// compiled for the current scene: the device allows its storage buffers).
    pub fn uses_fused_tail(&self) -> bool {
        self.fused_tail
            && self
                .programs
                .as_ref()
                .is_some_and(|p| p.has(Kernel::BounceTail))
    }

    /// Whether the hybrid passes run the fused `bounce_tail_hybrid` kernel (on with
    /// [`WgpuDevice::set_fused_tail`], and compiled: the device allows its 12 storage buffers,
    /// and a hybrid render has built the hybrid kernels).
    pub fn uses_fused_hybrid(&self) -> bool {
        self.fused_tail
            && self
                .programs
                .as_ref()
                .is_some_and(|p| p.has(Kernel::BounceTailHybrid))
    }

    /// Compiles the kernels without wgpu's shader runtime checks (injected bounds checks and
    /// loop bounding) from the next frame on; [`WgpuDevice::enable_runtime_checks`] undoes it.
    /// For measuring what the checks cost (BENCHMARKS.md).
    ///
    /// # Safety
    /// The scene must come from [`PreparedScene::new`] unmodified (its material, emitter and
    /// normal indices in range): the kernels range-check node, leaf, triangle, lane and path
    /// indices themselves but trust those tables. An out-of-range read without checks is
    /// undefined behaviour on the GPU.
    #[allow(unsafe_code)] // the one unsafe knob of the backend: see programs.rs
    pub unsafe fn disable_runtime_checks(&mut self) {
        self.options.runtime_checks = false;
    }

    /// Restores the shader runtime checks (the default).
    pub fn enable_runtime_checks(&mut self) {
        self.options.runtime_checks = true;
    }

    /// Compiles the kernels without wgpu's loop bounding (the default; the bounds checks stay)
    /// from the next frame on. Loop bounding adds a counter to every loop of every kernel, the
    /// traversal's inner loop included, so that a loop that never ends cannot be miscompiled;
    /// the kernels' loops end without it on any scene `load_scene` accepts:
    /// * counted loops run over `u32` ranges, heap sifts and binary searches move strictly;
    /// * a kd-tree descent ends at a leaf because children come after their parent, which
    ///   `load_scene` checks ([`candela_core::accel::KdTree::check_structure`], refusing
    ///   others with [`WgpuError::BadTree`]); a walk pops each node at most once, takes at
    ///   most [`MAX_RESTARTS`](candela_core::accel::MAX_RESTARTS) restarts, and at most four
    ///   side-mask passes;
    /// * the persistent kernel's batches come from a counter that only grows.
    pub fn disable_loop_bounding(&mut self) {
        self.options.loop_bounding = false;
    }

    /// Compiles the kernels with wgpu's loop bounding from the next frame on (belt and braces
    /// for a modified kernel; costs a few per cent of traversal speed).
    pub fn enable_loop_bounding(&mut self) {
        self.options.loop_bounding = true;
    }

    /// Whether traversal keeps an 8-entry mailbox of tested triangles per ray (default off: it
    /// lives in local memory and costs more than the re-tests it saves).
    /// Either way the hits are the same; the pipelines are rebuilt at their next use.
    pub fn set_mailbox(&mut self, on: bool) {
        self.options.mailbox = on;
    }

    /// Caps the traversal stack at `entries` per thread (`None`: the tree's depth bound; default
    /// [`DEFAULT_STACK_CAP`]); deeper walks restart (kd-restart) and find the same hits. The
    /// pipelines are rebuilt at their next use.
    pub fn set_stack_cap(&mut self, entries: Option<u32>) {
        self.options.stack_cap = entries;
    }

    /// How the kernels are compiled.
    pub fn kernel_options(&self) -> KernelOptions {
        self.options
    }

    /// The device's limits.
    pub fn limits(&self) -> &wgpu::Limits {
        &self.gpu.limits
    }

    /// The adapter's description.
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.gpu.info
    }

    /// The wgpu device (for hosts that share it).
    pub fn wgpu_device(&self) -> &wgpu::Device {
        &self.gpu.device
    }

    /// Blocks until all queued GPU work is done (for timing).
    pub fn wait_idle(&self) -> Result<(), WgpuError> {
        self.gpu.wait()
    }

    // ---- internals ----

    fn frame_ref(&self, what: &'static str) -> Result<&FrameBuffers, WgpuError> {
        self.frame.as_ref().ok_or(WgpuError::NotReady(what))
    }

    /// Makes sure pipelines exist for the scene's stack size and `features`.
    fn ensure_programs(&mut self, features: u32) -> Result<(), WgpuError> {
        let scene = self
            .scene
            .as_ref()
            .ok_or(WgpuError::NotReady("pipelines"))?;
        let want = scene.features | features;
        let stack = self
            .options
            .stack_cap
            .map_or(scene.stack, |c| scene.stack.min(c.max(1)));
        let ok = self.programs.as_ref().is_some_and(|p| {
            p.stack == stack && p.features & want == want && p.options == self.options
        });
        if !ok {
            self.programs = Some(Programs::new(&self.gpu, stack, want, self.options)?);
            if let Some(f) = self.frame.as_mut() {
                f.bind(
                    &self.gpu,
                    self.programs
                        .as_ref()
                        .ok_or(WgpuError::NotReady("pipelines"))?,
                    scene,
                )?;
            }
        }
        Ok(())
    }

    /// Makes sure frame buffers exist with at least `lanes` lanes and `slots` film pixels.
    /// A fresh frame reuses the previous frame's buffers when they are as large (only the
    /// film accumulates across passes, so only it is cleared): allocating and zeroing ~1 GB of
    /// lane buffers per frame cost a quarter of a 64-spp frame on an H100.
    fn ensure_frame(&mut self, slots: u32, lanes: u32, fresh: bool) -> Result<(), WgpuError> {
        if fresh {
            if let Some(f) = self
                .frame
                .as_ref()
                .filter(|f| f.capacity >= lanes && f.slots == slots && f.is_bound())
            {
                let mut enc =
                    self.gpu
                        .device
                        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                            label: Some("new frame"),
                        });
                enc.clear_buffer(&f.film, 0, None);
                enc.clear_buffer(&f.ctrl, 0, None);
                self.gpu.queue.submit([enc.finish()]);
                self.parity = 0;
                return Ok(());
            }
        }
        let have = self
            .frame
            .as_ref()
            .is_some_and(|f| f.capacity >= lanes && (f.slots == slots || !fresh));
        if !have || fresh {
            let slots = if fresh {
                slots
            } else {
                self.frame.as_ref().map_or(slots, |f| f.slots)
            };
            let cap = lanes.max(self.frame.as_ref().map_or(0, |f| f.capacity));
            let mut f = FrameBuffers::new(&self.gpu, slots, cap)?;
            if let (Some(p), Some(s)) = (&self.programs, &self.scene) {
                f.bind(&self.gpu, p, s)?;
            }
            if let (Some(old), false) = (&self.frame, fresh) {
                // Growing mid-frame: keep the film and the camera.
                let mut enc =
                    self.gpu
                        .device
                        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                            label: Some("grow"),
                        });
                if old.slots == f.slots {
                    enc.copy_buffer_to_buffer(
                        &old.film,
                        0,
                        &f.film,
                        0,
                        old.film.size().min(f.film.size()),
                    );
                }
                enc.copy_buffer_to_buffer(&old.camera, 0, &f.camera, 0, old.camera.size());
                self.gpu.queue.submit([enc.finish()]);
            }
            // A grown frame keeps the frame constants (the camera is rewritten by begin_frame;
            // growing mid-frame keeps the film as well, see ensure_frame's callers).
            if let Some(params) = self.params {
                self.gpu
                    .queue
                    .write_buffer(&f.frame, 0, bytemuck::bytes_of(&params));
            }
            self.frame = Some(f);
            self.parity = 0;
        }
        Ok(())
    }

    fn write_ctrl(&self, words: &[(usize, u32)]) -> Result<(), WgpuError> {
        let f = self.frame_ref("ctrl")?;
        for &(w, v) in words {
            self.gpu
                .queue
                .write_buffer(&f.ctrl, (w * 4) as u64, bytemuck::bytes_of(&v));
        }
        Ok(())
    }

    fn read_ctrl(&self) -> Result<[u32; ctrl::WORDS], WgpuError> {
        let f = self.frame_ref("ctrl")?;
        let bytes = self.gpu.read(&f.ctrl, 0, (ctrl::WORDS * 4) as u64)?;
        let mut out = [0u32; ctrl::WORDS];
        out.copy_from_slice(bytemuck::cast_slice(&bytes));
        Ok(out)
    }

    /// Encodes and submits `ops` (one compute pass per kernel; timed when profiling is on).
    fn submit(&mut self, label: &str, ops: &[Op]) -> Result<(), WgpuError> {
        self.submit_indexed(label, ops).map(|_| ())
    }

    /// [`WgpuDevice::submit`], returning the submission.
    fn submit_indexed(
        &mut self,
        label: &str,
        ops: &[Op],
    ) -> Result<wgpu::SubmissionIndex, WgpuError> {
        let programs = self
            .programs
            .as_ref()
            .ok_or(WgpuError::NotReady("dispatch"))?;
        let f = self.frame.as_ref().ok_or(WgpuError::NotReady("dispatch"))?;
        if !f.is_bound() {
            return Err(WgpuError::NotReady("dispatch (no scene bound)"));
        }
        let mut parity = self.parity;
        let gpu = &self.gpu;
        let profiler = &mut self.profiler;
        let began = std::time::Instant::now();
        let index = gpu.scoped(|| {
            let mut enc = gpu
                .device
                .create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) });
            for op in ops {
                let (k, size) = match *op {
                    Op::Clear(w) => {
                        enc.clear_buffer(&f.ctrl, (w * 4) as u64, Some(4));
                        continue;
                    }
                    Op::Flip => {
                        parity ^= 1;
                        continue;
                    }
                    Op::Run(k, items) => {
                        if items == 0 && !matches!(k, Kernel::CompactSums | Kernel::CompactFinish) {
                            continue;
                        }
                        let groups = match k {
                            Kernel::CompactSums | Kernel::CompactFinish => (1, 1),
                            Kernel::Save => (items.max(1), 1),
                            // One workgroup per tile, split in 2-D past 65535.
                            Kernel::FilmResolve => gpu.groups(items, 1),
                            Kernel::CompactScan | Kernel::CompactScatter => {
                                gpu.groups(items, SCAN_WG)
                            }
                            Kernel::TraverseIntersectPersistent | Kernel::OcclusionPersistent => {
                                gpu.groups(items, PERSISTENT_WG)
                            }
                            _ => gpu.groups(items, WG),
                        };
                        (k, Ok(groups))
                    }
                    Op::RunIndirect(k, at) => (k, Err((at * 4) as u64)),
                };
                let group = f
                    .group(k, parity)
                    .ok_or(WgpuError::NotReady("bind group"))?;
                let timestamp_writes = profiler.as_mut().and_then(|p| p.pass_writes(k));
                let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some(k.entry_point()),
                    timestamp_writes,
                });
                pass.set_pipeline(&programs.get(k).pipeline);
                pass.set_bind_group(0, group, &[]);
                match size {
                    Ok((x, y)) => pass.dispatch_workgroups(x, y, 1),
                    Err(offset) => pass.dispatch_workgroups_indirect(&f.dispatch, offset),
                }
            }
            if let Some(p) = profiler.as_ref() {
                p.resolve(&mut enc);
            }
            Ok(gpu.queue.submit([enc.finish()]))
        })?;
        let commands = ops.iter().filter(|op| !matches!(op, Op::Flip)).count();
        gpu.trace_event(HostEventKind::Submit, label, commands as u64, began);
        if let Some(p) = self.profiler.as_mut() {
            p.collect(&self.gpu)?;
        }
        self.parity = parity;
        Ok(index)
    }

    /// One bounce of the merged path with indirect dispatch: every kernel covers the lane count
    /// the previous compaction left, which the host never reads.
    const BOUNCE_INDIRECT: [Op; 9] = [
        Op::RunIndirect(Kernel::TraverseIntersect, dispatch::LANES),
        Op::RunIndirect(Kernel::Shadow, dispatch::LANES),
        Op::RunIndirect(Kernel::Shade, dispatch::LANES),
        Op::RunIndirect(Kernel::Materials, dispatch::LANES),
        Op::RunIndirect(Kernel::CompactScan, dispatch::SCAN),
        Op::Run(Kernel::CompactSums, 1),
        Op::RunIndirect(Kernel::CompactScatter, dispatch::SCAN),
        Op::Run(Kernel::CompactFinish, 1),
        Op::Flip,
    ];

    /// Writes indirect arguments covering `n` lanes (an upper bound of the live lanes: the
    /// kernels check the exact count).
    /// One bounce of the indirect loop with stages 4–6 and the compaction fused
    /// (`bounce_tail` appends the surviving lanes; `compact_finish` publishes their count).
    const BOUNCE_FUSED: [Op; 5] = [
        Op::RunIndirect(Kernel::TraverseIntersect, dispatch::LANES),
        Op::Clear(ctrl::NEXT),
        Op::RunIndirect(Kernel::BounceTail, dispatch::LANES),
        Op::Run(Kernel::CompactFinish, 1),
        Op::Flip,
    ];

    fn write_dispatch_args(&self, n: u32) -> Result<(), WgpuError> {
        let f = self.frame_ref("dispatch args")?;
        let mut words = [0u32; dispatch::WORDS];
        let quad = n.saturating_mul(dispatch::QUAD);
        for (at, items, wg) in [
            (dispatch::LANES, n, WG),
            (dispatch::SCAN, n, SCAN_WG),
            (dispatch::LANES_QUAD, quad, WG),
        ] {
            let (x, y) = self.gpu.groups(items, wg);
            words[at..at + 3].copy_from_slice(&[x, y, 1]);
        }
        self.gpu
            .queue
            .write_buffer(&f.dispatch, 0, bytemuck::cast_slice(&words));
        Ok(())
    }

    /// Queues a copy of the lane count into a small map-readable buffer, behind everything
    /// submitted so far.
    fn probe_alive(&self) -> Result<(wgpu::Buffer, wgpu::SubmissionIndex), WgpuError> {
        let f = self.frame_ref("probe")?;
        let began = std::time::Instant::now();
        let staging = self.gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("alive probe"),
            size: 4,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let mut enc = self
            .gpu
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("alive probe"),
            });
        enc.copy_buffer_to_buffer(&f.ctrl, (ctrl::ALIVE * 4) as u64, &staging, 0, 4);
        let index = self.gpu.queue.submit([enc.finish()]);
        self.gpu
            .trace_event(HostEventKind::Submit, "alive probe", 1, began);
        Ok((staging, index))
    }

    /// Waits for a probe's submission (not for later ones) and returns the lane count it saw.
    fn read_probe(&self, probe: (wgpu::Buffer, wgpu::SubmissionIndex)) -> Result<u32, WgpuError> {
        let (staging, index) = probe;
        let bytes = self.gpu.map_read("alive probe", &staging, index)?;
        Ok(u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]))
    }

    fn compaction(n: u32) -> [Op; 5] {
        [
            Op::Run(Kernel::CompactScan, n),
            Op::Run(Kernel::CompactSums, 1),
            Op::Run(Kernel::CompactScatter, n),
            Op::Run(Kernel::CompactFinish, 1),
            Op::Flip,
        ]
    }

    fn merged_ops(&self, n: u32) -> Vec<Op> {
        self.merged_trace_ops(n, false)
    }

    /// The merged kernel's dispatches for `n` rays, closest hit or (`any_hit`) occlusion.
    fn merged_trace_ops(&self, n: u32, any_hit: bool) -> Vec<Op> {
        match self.merged {
            MergedKernel::PerRay => {
                let k = if any_hit {
                    Kernel::Occlusion
                } else {
                    Kernel::TraverseIntersect
                };
                vec![Op::Run(k, n)]
            }
            MergedKernel::Persistent => {
                let groups = n.div_ceil(BATCH).min(self.persistent_groups);
                let k = if any_hit {
                    Kernel::OcclusionPersistent
                } else {
                    Kernel::TraverseIntersectPersistent
                };
                vec![Op::Clear(ctrl::WORK), Op::Run(k, groups * PERSISTENT_WG)]
            }
        }
    }

    /// Adds the pass's counters to the frame totals (once per pass).
    fn account_pass(&mut self) -> Result<(), WgpuError> {
        if !self.pass_open {
            return Ok(());
        }
        // The ctrl words alone: `read_with_counters` with nothing else to read.
        let ctrl = self.frame_ref("account_pass")?.ctrl.clone();
        self.read_with_counters(&ctrl, 0, &mut [])
    }

    /// Adds the pass's counters, read from the ctrl words `c`, to the frame totals and closes
    /// the pass.
    fn account_ctrl(&mut self, c: &[u32; ctrl::WORDS]) {
        self.rays += c[ctrl::RAYS] as u64 + c[ctrl::SHADOW] as u64;
        self.invalid += c[ctrl::INVALID] as u64;
        self.hybrid.account(c);
        self.pass_open = false;
    }

    /// Reads `dst.len()` bytes at `offset` of `src`, and, while a pass is open, its ctrl words
    /// in the same read-back (accounting for them and closing the pass): the host waits for the
    /// GPU once where a read and [`WgpuDevice::account_pass`] would wait twice.
    pub(crate) fn read_with_counters(
        &mut self,
        src: &wgpu::Buffer,
        offset: u64,
        dst: &mut [u8],
    ) -> Result<(), WgpuError> {
        if !self.pass_open {
            return self.gpu.read_into(src, offset, dst);
        }
        let f = self.frame_ref("read_with_counters")?;
        let mut c = [0u32; ctrl::WORDS];
        self.gpu.read_many_into(&mut [
            (src, offset, dst),
            (&f.ctrl, 0, bytemuck::cast_slice_mut(&mut c)),
        ])?;
        self.account_ctrl(&c);
        Ok(())
    }

    /// `Device::resolve_film`: `film_resolve` over every tile of the frame (the tiles' counts
    /// uploaded to the shadow-mask buffer), then one read-back of the tiles' sums (from the
    /// scan buffer) and, with `image`, of the image (from the results buffer, rgb + a pad word
    /// per pixel). Declines (`false`) where the frame's lane buffers are too small for the
    /// image or the sums.
    fn resolve_film_impl(
        &mut self,
        counters: &[u32],
        image: Option<&mut [[f32; 3]]>,
        sums: &mut [TileEstimateSums],
    ) -> Result<bool, WgpuError> {
        let params = self.params.ok_or(WgpuError::NotReady("resolve_film"))?;
        let f = self.frame_ref("resolve_film")?;
        let tiles = params.tiles_x * params.height.div_ceil(params.tile_edge.max(1));
        let pixels = params.width as u64 * params.height as u64;
        if counters.len() != tiles as usize || sums.len() != tiles as usize {
            return Err(WgpuError::SizeMismatch("resolve_film tiles"));
        }
        if image.as_ref().is_some_and(|img| img.len() as u64 != pixels) {
            return Err(WgpuError::SizeMismatch("resolve_film image"));
        }
        let cap = f.capacity as u64;
        if 4 * tiles as u64 > cap
            || pixels > cap
            || !self
                .programs
                .as_ref()
                .is_some_and(|p| p.has(Kernel::FilmResolve))
        {
            return Ok(false);
        }
        if tiles == 0 {
            return Ok(true);
        }
        let (masks, scan, results) = (f.masks.clone(), f.scan.clone(), f.results.clone());
        self.gpu
            .queue
            .write_buffer(&masks, 0, bytemuck::cast_slice(counters));
        self.submit("film resolve", &[Op::Run(Kernel::FilmResolve, tiles)])?;
        match image {
            Some(img) => {
                let mut rgba = vec![[0.0f32; 4]; pixels as usize];
                self.gpu.read_many_into(&mut [
                    (&scan, 0, bytemuck::cast_slice_mut(sums)),
                    (&results, 0, bytemuck::cast_slice_mut(&mut rgba)),
                ])?;
                for (o, p) in img.iter_mut().zip(&rgba) {
                    *o = [p[0], p[1], p[2]];
                }
            }
            None => self
                .gpu
                .read_into(&scan, 0, bytemuck::cast_slice_mut(sums))?,
        }
        Ok(true)
    }

    /// Traces the `n` rays already uploaded to the ray buffer with the merged kernel or the
    /// split traverse ⇄ intersect rounds (kd-restart) — shared by `trace` and `bench_trace`.
    /// `any_hit` picks the occlusion kernels (the split kernels read the `ANY_HIT` ctrl word,
    /// which the callers set).
    fn trace_uploaded(
        &mut self,
        n: u32,
        mode: TraversalMode,
        any_hit: bool,
        label: &'static str,
    ) -> Result<(), WgpuError> {
        match mode {
            TraversalMode::Merged => {
                let ops = self.merged_trace_ops(n, any_hit);
                self.submit(label, &ops)?;
            }
            TraversalMode::Split => {
                self.split_fresh = true;
                for _ in 0..candela_core::accel::MAX_RESTARTS + 1 {
                    self.traverse()?;
                    if self.intersect()? == 0 {
                        break;
                    }
                }
            }
        }
        Ok(())
    }

    /// Benchmark hook: uploads `rays` once (at most `max_paths` of them), then traces them
    /// `repeats` times with `mode` — for the closest hit, or with `any_hit` for occlusion (the
    /// first hit found) — and returns the mean seconds per repetition of GPU work (the merged
    /// kernels' repetitions in one submission; the split kernels' per-round pending-count
    /// read-backs included; uploads excluded).
    pub fn bench_trace(
        &mut self,
        rays: &[Ray],
        mode: TraversalMode,
        repeats: u32,
        any_hit: bool,
    ) -> Result<f64, WgpuError> {
        if self.scene.is_none() {
            return Err(WgpuError::NotReady("bench_trace"));
        }
        self.ensure_programs(0)?;
        let n = rays.len().min(self.max_paths as usize);
        let slots = self.frame.as_ref().map_or(1, |f| f.slots);
        self.ensure_frame(slots, n as u32, false)?;
        let f = self.frame_ref("bench_trace")?;
        self.gpu
            .queue
            .write_buffer(&f.rays[self.parity], 0, bytemuck::cast_slice(&rays[..n]));
        self.write_ctrl(&[(ctrl::ALIVE, n as u32), (ctrl::ANY_HIT, any_hit as u32)])?;
        self.alive = n as u32;
        self.gpu.wait()?;
        let start = std::time::Instant::now();
        match mode {
            // All repetitions in one submission, as the renderer records its bounces: the
            // figure is the kernels' throughput, not the host's submission rate.
            TraversalMode::Merged => {
                let one = self.merged_trace_ops(n as u32, any_hit);
                let ops: Vec<Op> = (0..repeats.max(1)).flat_map(|_| one.clone()).collect();
                self.submit("bench", &ops)?;
            }
            TraversalMode::Split => {
                for _ in 0..repeats.max(1) {
                    self.trace_uploaded(n as u32, mode, any_hit, "bench")?;
                }
            }
        }
        self.gpu.wait()?;
        let secs = start.elapsed().as_secs_f64() / repeats.max(1) as f64;
        self.write_ctrl(&[(ctrl::ANY_HIT, 0)])?;
        Ok(secs)
    }

    /// Occlusion queries: `hits[i]` is some hit of ray `i` (not necessarily the closest) or a
    /// miss, through the same kernels as [`Device::trace`] with the any-hit exit.
    pub fn occlusion(
        &mut self,
        rays: &[Ray],
        hits: &mut [Hit],
        mode: TraversalMode,
    ) -> Result<(), WgpuError> {
        self.trace_rays(rays, hits, mode, true)
    }

    fn trace_rays(
        &mut self,
        rays: &[Ray],
        hits: &mut [Hit],
        mode: TraversalMode,
        any_hit: bool,
    ) -> Result<(), WgpuError> {
        if rays.len() != hits.len() {
            return Err(WgpuError::SizeMismatch("trace hits"));
        }
        if self.scene.is_none() {
            return Err(WgpuError::NotReady("trace"));
        }
        self.ensure_programs(0)?;
        // A pass left open (a gather batch's) is accounted for before its ctrl words are reused.
        self.account_pass()?;
        // The render's lanes are reused (a frame in progress loses its pass state).
        let chunk = self.max_paths as usize;
        let slots = self.frame.as_ref().map_or(1, |f| f.slots);
        self.ensure_frame(slots, (rays.len().min(chunk)) as u32, false)?;
        let cap = self.frame_ref("trace")?.capacity as usize;
        for (rs, hs) in rays.chunks(cap).zip(hits.chunks_mut(cap)) {
            let n = rs.len() as u32;
            let f = self.frame_ref("trace")?;
            self.gpu
                .queue
                .write_buffer(&f.rays[self.parity], 0, bytemuck::cast_slice(rs));
            self.write_ctrl(&[(ctrl::ALIVE, n), (ctrl::ANY_HIT, any_hit as u32)])?;
            self.alive = n;
            self.trace_uploaded(n, mode, any_hit, "trace")?;
            let f = self.frame_ref("trace")?;
            self.gpu
                .read_into(&f.hits, 0, bytemuck::cast_slice_mut(hs))?;
        }
        self.write_ctrl(&[(ctrl::ANY_HIT, 0)])
    }

    /// The indirect bounce loop of [`Device::run_bounces`] (merged per-ray traversal, `shade`
    /// as stage 5): the dispatch arguments must cover the live lanes (`write_dispatch_args`, or
    /// a compaction just before).
    pub(crate) fn bounces_indirect(
        &mut self,
        bounces: u32,
        shade: Kernel,
    ) -> Result<(), WgpuError> {
        // The fused bounce of this shade stage: `bounce_tail` (pt) or `bounce_tail_hybrid`.
        let fused = match shade {
            Kernel::Shade if self.uses_fused_tail() => Some(Kernel::BounceTail),
            Kernel::ShadeHybrid if self.uses_fused_hybrid() => Some(Kernel::BounceTailHybrid),
            _ => None,
        };
        // The tail kernel of this shade stage: pt shading in the fused loop, or the hybrid
        // shade stage (whose kernel `shade_kernel` has made sure of).
        let finish = match shade {
            Kernel::Shade if fused.is_some() => Some(Kernel::BounceFinish),
            Kernel::ShadeHybrid => Some(self.hybrid_tail_kernel()),
            _ => None,
        }
        .filter(|&k| self.programs.as_ref().is_some_and(|p| p.has(k)));
        // The tail kernel runs a path until it ends, at most to the depth cap: allowed when
        // `bounces` reaches the cap from the current bounce (run_bounces from the first bounce,
        // the gather from its second).
        let max_depth = self.params.map_or(0, |p| p.max_depth);
        let finish = finish.filter(|_| self.tail_lanes > 0 && bounces + 1 >= max_depth);
        // One bounce's ops, with this frame's kernel in the template's shading slot.
        let (template, slot, kernel): (&[Op], Kernel, Kernel) = match fused {
            Some(f) => (&WgpuDevice::BOUNCE_FUSED, Kernel::BounceTail, f),
            None => (&WgpuDevice::BOUNCE_INDIRECT, Kernel::Shade, shade),
        };
        let bounce: Vec<Op> = template
            .iter()
            .map(|&op| match op {
                Op::RunIndirect(k, at) if k == slot => Op::RunIndirect(kernel, at),
                op => op,
            })
            .collect();
        // Few enough lanes from the start (`self.alive` bounds them): the whole loop is the tail
        // kernel, one dispatch and no lane-count read-backs.
        if let (Some(k), true) = (finish, bounces > 0 && self.alive <= self.tail_lanes) {
            self.submit_bounce_finish(k)?;
            self.split_fresh = true;
            return Ok(());
        }
        let mut done = 0;
        let mut previous = None;
        while done < bounces {
            let k = self.bounce_chunk.min(bounces - done);
            let ops: Vec<Op> = (0..k).flat_map(|_| bounce.iter().copied()).collect();
            self.submit("bounces", &ops)?;
            done += k;
            let probe = self.probe_alive()?;
            if let Some(p) = previous.replace(probe) {
                let alive = self.read_probe(p)?;
                if alive == 0 {
                    break;
                }
                // Few paths left (at most `alive`, counted a chunk ago): each runs to its end in
                // one thread. Only where these bounces are the paths' last (they end at the
                // depth cap anyway), so that the tail kernel cannot run past `bounces`.
                if let (Some(k), true) = (finish, done < bounces && alive <= self.tail_lanes) {
                    self.submit_bounce_finish(k)?;
                    break;
                }
            }
        }
        self.split_fresh = true;
        Ok(())
    }

    /// The bounce loop's tail ([`WgpuDevice::set_tail_lanes`]): `bounce_finish` (or
    /// `bounce_finish_hybrid`) over the live lanes, then a lane count of 0 (`compact_finish` with
    /// nothing appended).
    const BOUNCE_FINISH: [Op; 3] = [
        Op::RunIndirect(Kernel::BounceFinish, dispatch::LANES),
        Op::Clear(ctrl::NEXT),
        Op::Run(Kernel::CompactFinish, 1),
    ];

    /// Submits [`WgpuDevice::BOUNCE_FINISH`] with tail kernel `k` (`bounce_finish`,
    /// `bounce_finish_hybrid` or, over four threads a lane, `bounce_finish_hybrid_quad`).
    fn submit_bounce_finish(&mut self, k: Kernel) -> Result<(), WgpuError> {
        let mut ops = WgpuDevice::BOUNCE_FINISH;
        let args = match k {
            Kernel::BounceFinishHybridQuad => dispatch::LANES_QUAD,
            _ => dispatch::LANES,
        };
        ops[0] = Op::RunIndirect(k, args);
        self.submit("bounce finish", &ops)
    }

    // ---- host hooks (tests, debugging) ----

    /// Reads the live lanes (the first `alive_paths()` of them).
    pub fn read_lanes(&mut self) -> Result<LaneData, WgpuError> {
        let n = self.alive_paths()? as u64;
        let f = self.frame_ref("read_lanes")?;
        let p = self.parity;
        let rays = self.gpu.read(&f.rays[p], 0, n * 32)?;
        let paths = self.gpu.read(&f.paths[p], 0, n * 64)?;
        let hits = self.gpu.read(&f.hits, 0, n * 16)?;
        let masks = self.gpu.read(&f.masks, 0, n * 4)?;
        Ok(LaneData {
            rays: bytemuck::cast_slice(&rays).to_vec(),
            paths: bytemuck::cast_slice(&paths).to_vec(),
            hits: bytemuck::cast_slice(&hits).to_vec(),
            masks: bytemuck::cast_slice(&masks).to_vec(),
        })
    }

    /// Replaces the live lanes (all four arrays must have the same length, at most the frame's
    /// capacity).
    pub fn write_lanes(&mut self, lanes: &LaneData) -> Result<(), WgpuError> {
        let n = lanes.rays.len();
        if lanes.paths.len() != n || lanes.hits.len() != n || lanes.masks.len() != n {
            return Err(WgpuError::SizeMismatch("write_lanes arrays"));
        }
        let f = self.frame_ref("write_lanes")?;
        if n > f.capacity as usize {
            return Err(WgpuError::SizeMismatch(
                "write_lanes (more lanes than the frame holds)",
            ));
        }
        let p = self.parity;
        let q = &self.gpu.queue;
        q.write_buffer(&f.rays[p], 0, bytemuck::cast_slice(&lanes.rays));
        q.write_buffer(&f.paths[p], 0, bytemuck::cast_slice(&lanes.paths));
        q.write_buffer(&f.hits, 0, bytemuck::cast_slice(&lanes.hits));
        q.write_buffer(&f.masks, 0, bytemuck::cast_slice(&lanes.masks));
        self.write_ctrl(&[(ctrl::ALIVE, n as u32)])?;
        self.alive = n as u32;
        self.split_fresh = true;
        Ok(())
    }

    /// The per-path results of the pass so far (radiance by path id, `w` unused).
    pub fn read_results(&mut self, count: usize) -> Result<Vec<[f32; 4]>, WgpuError> {
        let f = self.frame_ref("read_results")?;
        if count > f.capacity as usize {
            return Err(WgpuError::SizeMismatch("read_results count"));
        }
        let bytes = self.gpu.read(&f.results, 0, count as u64 * 16)?;
        Ok(bytemuck::cast_slice(&bytes).to_vec())
    }
}

impl Device for WgpuDevice {
    type Error = WgpuError;

    fn info(&self) -> DeviceInfo {
        DeviceInfo {
            backend: "wgpu",
            name: format!("{} ({:?})", self.gpu.info.name, self.gpu.info.backend),
            max_paths: self.max_paths,
        }
    }

    fn load_scene(&mut self, scene: &PreparedScene) -> Result<(), WgpuError> {
        let s = SceneBuffers::upload(&self.gpu, scene)?;
        self.scene = Some(s);
        let extra = self.programs.as_ref().map_or(0, |p| p.features);
        self.ensure_programs(extra & ((1 << 5) | (1 << 6)))?;
        if let (Some(f), Some(p), Some(s)) = (self.frame.as_mut(), &self.programs, &self.scene) {
            f.bind(&self.gpu, p, s)?;
        }
        Ok(())
    }

    fn begin_frame(
        &mut self,
        frame: &FrameParams,
        camera: &CameraFrame,
        slots: usize,
    ) -> Result<(), WgpuError> {
        if self.scene.is_none() {
            return Err(WgpuError::NotReady("begin_frame"));
        }
        // The camera may need lens or motion code the scene's features did not ask for.
        let cam_bits = (if camera.v0[3] > 0.0 { 1 << 5 } else { 0 })
            | (if camera.v1[3] > 0.0 { 1 << 6 } else { 0 });
        self.ensure_programs(frame.features | cam_bits)?;
        let slots = u32::try_from(slots).map_err(|_| WgpuError::SizeMismatch("film slots"))?;
        self.params = Some(*frame);
        self.ensure_frame(slots, self.max_paths, true)?;
        let f = self.frame_ref("begin_frame")?;
        self.gpu
            .queue
            .write_buffer(&f.frame, 0, bytemuck::bytes_of(frame));
        self.gpu
            .queue
            .write_buffer(&f.camera, 0, bytemuck::bytes_of(camera));
        self.rays = 0;
        self.invalid = 0;
        self.hybrid.begin_frame();
        self.pass_open = false;
        Ok(())
    }

    fn begin_pass(&mut self, frame: &FrameParams, tiles: &[TileRecord]) -> Result<(), WgpuError> {
        self.account_pass()?;
        let f = self.frame_ref("begin_pass")?;
        let t2 = (frame.tile_edge * frame.tile_edge) as u64;
        let total = tiles.len() as u64 * frame.rays_per_pixel.max(1) as u64 * t2;
        if total > f.capacity as u64 {
            let total = u32::try_from(total).map_err(|_| WgpuError::SizeMismatch("pass size"))?;
            let slots = f.slots;
            self.ensure_frame(slots, total, false)?;
        }
        self.params = Some(*frame);
        let f = self.frame_ref("begin_pass")?;
        if tiles.len() as u64 * 16 > f.tiles.size() {
            return Err(WgpuError::SizeMismatch("begin_pass tiles"));
        }
        self.gpu
            .queue
            .write_buffer(&f.frame, 0, bytemuck::bytes_of(frame));
        self.gpu
            .queue
            .write_buffer(&f.tiles, 0, bytemuck::cast_slice(tiles));
        let mut words = [0u32; ctrl::WORDS];
        words[ctrl::ALIVE] = total as u32;
        self.gpu
            .queue
            .write_buffer(&f.ctrl, 0, bytemuck::cast_slice(&words));
        self.n_tiles = tiles.len() as u32;
        self.alive = total as u32;
        self.pass_open = true;
        Ok(())
    }

    fn generate_rays(&mut self) -> Result<(), WgpuError> {
        let n = self.alive;
        let mut ops = vec![Op::Run(Kernel::Generate, n)];
        ops.extend(WgpuDevice::compaction(n));
        self.submit("generate", &ops)?;
        self.split_fresh = true;
        Ok(())
    }

    fn traverse(&mut self) -> Result<(), WgpuError> {
        let n = self.alive;
        let mut ops = Vec::new();
        if self.split_fresh {
            ops.push(Op::Run(Kernel::TraceInit, n));
            self.split_fresh = false;
        }
        ops.push(Op::Run(Kernel::Traverse, n));
        self.submit("traverse", &ops)
    }

    fn intersect(&mut self) -> Result<u32, WgpuError> {
        let n = self.alive;
        self.submit(
            "intersect",
            &[Op::Clear(ctrl::PENDING), Op::Run(Kernel::Intersect, n)],
        )?;
        Ok(self.read_ctrl()?[ctrl::PENDING])
    }

    fn traverse_intersect(&mut self) -> Result<(), WgpuError> {
        let ops = self.merged_ops(self.alive);
        self.submit("traverse_intersect", &ops)
    }

    fn shadow(&mut self) -> Result<(), WgpuError> {
        self.submit("shadow", &[Op::Run(Kernel::Shadow, self.alive)])
    }

    fn shade(&mut self) -> Result<(), WgpuError> {
        let k = self.shade_kernel()?;
        self.submit("shade", &[Op::Run(k, self.alive)])
    }

    fn materials(&mut self) -> Result<(), WgpuError> {
        let n = self.alive;
        let mut ops = vec![Op::Run(Kernel::Materials, n)];
        ops.extend(WgpuDevice::compaction(n));
        self.submit("materials", &ops)?;
        self.split_fresh = true;
        Ok(())
    }

    fn alive_paths(&mut self) -> Result<u32, WgpuError> {
        let n = self.read_ctrl()?[ctrl::ALIVE];
        self.alive = n;
        Ok(n)
    }

    /// Merged per-ray traversal: `bounce_chunk` bounces per submission, all kernels dispatched
    /// indirectly from the lane count the last compaction wrote. While chunk `c` runs the host
    /// reads the count chunk `c − 1` left (that wait never idles the GPU) and stops once it is
    /// zero, so at most one chunk of empty dispatches is wasted. Split and persistent traversal
    /// keep the stage-by-stage loop.
    fn run_bounces(&mut self, bounces: u32, traversal: TraversalMode) -> Result<(), WgpuError> {
        if traversal != TraversalMode::Merged
            || self.merged != MergedKernel::PerRay
            || self.bounce_chunk == 0
        {
            return candela_core::device::step_bounces(self, bounces, traversal);
        }
        if self.alive == 0 || bounces == 0 {
            return Ok(());
        }
        self.write_dispatch_args(self.alive)?;
        // Hybrid frames shade with the cache (`shade_hybrid`).
        let shade = self.shade_kernel()?;
        self.bounces_indirect(bounces, shade)
    }

    fn save(&mut self) -> Result<(), WgpuError> {
        self.submit(
            "save",
            &[
                Op::Run(Kernel::SaveFlush, self.alive),
                Op::Run(Kernel::Save, self.n_tiles),
            ],
        )
    }

    fn read_tiles(&mut self, out: &mut [TileRecord]) -> Result<(), WgpuError> {
        if out.len() != self.n_tiles as usize {
            return Err(WgpuError::SizeMismatch("read_tiles output"));
        }
        // The tiles and the pass's counters in one read-back.
        let tiles = self.frame_ref("read_tiles")?.tiles.clone();
        self.read_with_counters(&tiles, 0, bytemuck::cast_slice_mut(out))
    }

    fn read_film(&mut self, out: &mut [FilmPixel]) -> Result<(), WgpuError> {
        let f = self.frame_ref("read_film")?;
        if out.len() != f.slots as usize {
            return Err(WgpuError::SizeMismatch("read_film output"));
        }
        self.gpu
            .read_into(&f.film, 0, bytemuck::cast_slice_mut(out))?;
        Ok(())
    }

    fn resolve_film(
        &mut self,
        counters: &[u32],
        image: Option<&mut [[f32; 3]]>,
        sums: &mut [TileEstimateSums],
    ) -> Result<bool, WgpuError> {
        self.resolve_film_impl(counters, image, sums)
    }

    fn counters(&mut self) -> Result<DeviceCounters, WgpuError> {
        self.account_pass()?;
        Ok(DeviceCounters {
            rays: self.rays,
            invalid_samples: self.invalid,
            cache_hits: self.hybrid.hits,
            cache_misses: self.hybrid.misses,
        })
    }

    fn gbuffer_scaled(&mut self, scale: u32, out: &mut [GBufferTexel]) -> Result<(), WgpuError> {
        self.gbuffer_impl(scale, out)
    }

    fn gather(
        &mut self,
        points: &[CachePoint],
        strat: &Stratification,
        out: &mut [GatherSample],
    ) -> Result<(), WgpuError> {
        self.gather_impl(points, strat, out)
    }

    fn gather_begin(
        &mut self,
        points: &[CachePoint],
        strat: &Stratification,
        host: &mut GatherRounds<'_>,
        first: &mut [FirstRound],
    ) -> Result<(), WgpuError> {
        self.gather_begin_impl(points, strat, host, first)
    }

    fn gather_rounds(
        &mut self,
        points: &[CachePoint],
        owners: &[u32],
        strat: &Stratification,
        host: &mut GatherRounds<'_>,
    ) -> Result<(), WgpuError> {
        self.gather_rounds_impl(points, owners, strat, host)
    }

    /// A GPU gather's time is mostly its latency chain (the last paths' bounces), so one
    /// gather of the placement's and the first coverage pass's points beats two.
    fn prefers_one_gather(&self) -> bool {
        true
    }

    fn gather_min_hits(
        &mut self,
        points: &[CachePoint],
        first_index: u32,
        strat: &Stratification,
        rp: &RecordParams,
        out: &mut [f32],
    ) -> Result<(), WgpuError> {
        self.gather_min_hits_impl(points, first_index, strat, rp, out)
    }

    fn gather_end(
        &mut self,
        rp: &RecordParams,
        host: &mut GatherRounds<'_>,
        out: &mut [CacheRecord],
    ) -> Result<(), WgpuError> {
        self.gather_end_impl(rp, host, out)
    }

    fn uncovered_texels(
        &mut self,
        cache: &IrradianceCache,
        out: &mut [u32],
    ) -> Result<bool, WgpuError> {
        self.uncovered_texels_impl(cache, out)
    }

    /// Uploads the records and the hash grid; the GPU looks up through the grid whatever
    /// `cache.kind` is (identical answers by construction, see [`hybrid::CacheBuffers`]).
    fn upload_cache(&mut self, cache: &IrradianceCache) -> Result<(), WgpuError> {
        self.upload_cache_impl(cache)
    }

    fn trace(
        &mut self,
        rays: &[Ray],
        hits: &mut [Hit],
        mode: TraversalMode,
    ) -> Result<(), WgpuError> {
        self.trace_rays(rays, hits, mode, false)
    }
}
