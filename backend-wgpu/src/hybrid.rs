//! Hybrid mode on the GPU (PAPER §5.2, ALGORITHMS §9): the device's half of the irradiance
//! cache, mirroring the CPU backend stage for stage.
//!
//! | `Device` method | GPU work | CPU twin |
//! |---|---|---|
//! | `gbuffer_scaled` | `gbuffer` kernel, one texel per block of pixels, read back in batches | `integrator::gbuffer_texel` |
//! | `gather` | `gather_generate` (bit-identical random keys and strata), then the pt stages bounce by bounce (merged traversal, then stages 4–6 and the compaction fused in `bounce_tail` where the device allows, as in pt mode), `gather_first_hit` after the first traversal, `save_flush` + `gather_finish`; batches of the frame's lane capacity | `integrator::generate_gather` + the CPU backend's gather loop |
//! | `gather_begin`, `gather_rounds`, `gather_end` | the gather batches of `gather`, each ending with `gather_merge` (samples summed ray by ray into the batch's sums, which stay on the GPU); `gather_round_stats` (first-round error and indirect luminance, read back) and `gather_records` (the records, read back); [`WgpuDevice::set_host_merge`] sends the samples to the host instead | `irradiance::GatherRounds` (the trait's default methods) |
//! | `upload_cache` | records, hash grid and [`CacheInfo`] to the GPU ([`CacheBuffers`]) | `IrradianceCache` |
//! | `shade` (hybrid frame with a cache) | `shade_hybrid`: the shade stage plus the lookup of `irradiance.wgsl`, hits and misses counted in `ctrl` | `integrator::shade(.., Some(cache))` |
//!
//! The hybrid kernels ([`Kernel::HYBRID`]) are compiled and bound only once a render calls one
//! of these, so a pt render runs (and builds) no cache code. Their buffers (bindings 20–26) live
//! here, not in the frame; their bind groups are added to the frame's table on demand.

use std::collections::HashSet;

use candela_core::device::{host_gather_begin, host_gather_rounds, Device};
use candela_core::integrator::MODE_HYBRID;
use candela_core::irradiance::{
    CachePoint, CacheRecord, FirstRound, GBufferGrid, GBufferTexel, GatherRounds, GatherSample,
    HashGrid, IrradianceCache, RadiusEstimate, RecordBasis, RecordParams, Stratification,
    MAX_RECORDS_CAP, REF_LEVEL_SHIFT,
};
use candela_core::Vec3;
use candela_shaders::records::{
    ctrl, CacheInfo, HybridParams, NO_OWNERS, RECORD_DAMP_TRANSLATION, RECORD_GRADIENT_LIMIT,
    RECORD_HARMONIC_MEAN,
};
use candela_shaders::Kernel;

use crate::error::WgpuError;
use crate::gpu::Gpu;
use crate::{MergedKernel, Op, WgpuDevice};

/// Most G-buffer texels one batch reads back (32 MB per batch at 32 bytes each).
const GBUFFER_BATCH: u64 = 1 << 20;

/// The irradiance cache on the GPU: what `shade_hybrid` and `cache_probe` read.
///
/// The GPU always looks records up through the **hash grid**, whatever
/// [`IrradianceCache::kind`] says: every lookup structure offers each record with `w > 0` to the
/// same selection (the `max_records` largest weights, ties to the lower index, summed in index
/// order), so brute force, the octree and the grid give identical answers by construction
/// (`core/src/irradiance/cache.rs` tests it), and the grid is the one that suits a GPU.
pub struct CacheBuffers {
    /// `array<CacheRecord>` (binding 24).
    pub records: wgpu::Buffer,
    /// `array<u32>` (binding 25): `[first, count]` per bucket, then the references.
    pub grid: wgpu::Buffer,
    /// The [`CacheInfo`] uniform (binding 26).
    pub info_buf: wgpu::Buffer,
    /// Its contents.
    pub info: CacheInfo,
}

/// One answer of [`WgpuDevice::probe_cache`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CacheProbe {
    /// `Σw` over the kept records (`CacheLookup::interpolate`'s first value).
    pub weight_sum: f32,
    /// The interpolated irradiance (0 when `Σw = 0`).
    pub irradiance: Vec3,
    /// The lookup's verdict: `Σw > 0` and `Σw ≥ w_min` (`IrradianceCache::lookup` is `Some`).
    pub hit: bool,
    /// The standard deviation of the irradiance's luminance from the records' gather noise
    /// (`IrradianceCache::lookup_with_noise`; 0 when `Σw = 0`).
    pub noise: f32,
}

/// A storage buffer and how many elements it holds.
struct Sized {
    buf: wgpu::Buffer,
    elems: u64,
}

/// The hybrid mode's device state.
#[derive(Default)]
pub(crate) struct Hybrid {
    /// `HybridParams` uniform (binding 20).
    params: Option<wgpu::Buffer>,
    /// G-buffer batch output (binding 21), texels.
    gbuf: Option<Sized>,
    /// Texels of the frame's last G-buffer when it was rendered in one batch (so `gbuf` holds
    /// all of it, for the coverage test); `None` otherwise.
    gbuf_whole: Option<u32>,
    /// Gather points or probe queries (binding 22).
    points: Option<Sized>,
    /// Gather samples or probe answers (binding 23), vec4s.
    samples: Option<Sized>,
    /// The uploaded cache (bindings 24–26).
    cache: Option<CacheBuffers>,
    /// Merged gather: per-ray sums (binding 27), rounds and owners (28), results (29).
    sums: Option<Sized>,
    meta: Option<Sized>,
    result: Option<Sized>,
    /// The merged gather batch in progress.
    job: Option<MergedJob>,
    /// Hybrid kernels whose bind groups in the frame's table use the current buffers.
    bound: HashSet<Kernel>,
    /// Cache lookups that hit, since `begin_frame`.
    pub(crate) hits: u64,
    /// Lookups that missed, since `begin_frame`.
    pub(crate) misses: u64,
}

impl Hybrid {
    /// A new frame: no cache (as the CPU device), counters at zero.
    pub(crate) fn begin_frame(&mut self) {
        self.cache = None;
        self.gbuf_whole = None;
        self.job = None;
        self.bound.clear();
        self.hits = 0;
        self.misses = 0;
    }

    /// Adds one pass's `ctrl` words.
    pub(crate) fn account(&mut self, words: &[u32]) {
        self.hits += words[ctrl::CACHE_HITS] as u64;
        self.misses += words[ctrl::CACHE_MISSES] as u64;
    }

    /// The buffer behind hybrid binding `b`, if it exists.
    fn resource(&self, b: u32) -> Option<&wgpu::Buffer> {
        match b {
            20 => self.params.as_ref(),
            21 => self.gbuf.as_ref().map(|s| &s.buf),
            22 => self.points.as_ref().map(|s| &s.buf),
            23 => self.samples.as_ref().map(|s| &s.buf),
            24 => self.cache.as_ref().map(|c| &c.records),
            25 => self.cache.as_ref().map(|c| &c.grid),
            26 => self.cache.as_ref().map(|c| &c.info_buf),
            27 => self.sums.as_ref().map(|s| &s.buf),
            28 => self.meta.as_ref().map(|s| &s.buf),
            29 => self.result.as_ref().map(|s| &s.buf),
            _ => None,
        }
    }

    /// Makes sure `slot` holds at least `elems` elements of `elem_bytes` (limit-checked); a new
    /// buffer invalidates the hybrid bind groups.
    fn ensure(
        gpu: &Gpu,
        slot: &mut Option<Sized>,
        bound: &mut HashSet<Kernel>,
        what: &'static str,
        elems: u64,
        elem_bytes: u64,
    ) -> Result<(), WgpuError> {
        if slot.as_ref().is_some_and(|s| s.elems >= elems) {
            return Ok(());
        }
        let buf = gpu.scoped(|| gpu.storage(what, elems.max(1) * elem_bytes))?;
        *slot = Some(Sized { buf, elems });
        bound.clear();
        Ok(())
    }
}

/// Where a gather batch's samples go once its paths are done.
enum BatchEnd<'a> {
    /// Read back into the caller's slice (`Device::gather`), ray `base + i` to element
    /// `base + i`.
    ReadBack(&'a mut [GatherSample]),
    /// Folded into the merged gather's sums (`gather_merge`); `owners_at` as in
    /// [`HybridParams::owners_at`].
    Merge {
        /// Word of `gather_meta` with the owner of the call's point 0, or [`NO_OWNERS`].
        owners_at: u32,
    },
}

/// The merged gather batch begun by `gather_begin` (its sums, rounds and points live in the
/// hybrid buffers until `gather_end`).
#[derive(Clone, Debug)]
struct MergedJob {
    /// The batch's points (also in `gather_points[..n]`; kept here in case that buffer grows).
    points: Vec<CachePoint>,
    strat: Stratification,
}

/// The gather's buffers that the merged gather sizes itself.
#[derive(Clone, Copy)]
enum Buf {
    /// `gather_points` (binding 22): a gather's points; in a merged gather the batch's points,
    /// then a call's round points.
    Points,
    /// `gather_sums` (binding 27), vec4 per (point, ray).
    Sums,
    /// `gather_meta` (binding 28), u32 words.
    Meta,
    /// `gather_result` (binding 29), vec4s.
    Result,
}

/// The batch uniform of a gather dispatch over rays (or points) `base .. base + count`.
fn gather_params(
    strat: &Stratification,
    base: u32,
    count: u32,
    points_at: u32,
    owners_at: u32,
) -> HybridParams {
    let (block_j, block_k) = strat.block();
    HybridParams {
        base,
        count,
        points_at,
        rays_per_point: strat.rays(),
        strat_m: strat.m,
        strat_n: strat.n,
        block_j,
        block_k,
        owners_at,
        ..HybridParams::default()
    }
}

/// `grid` is the grid of `records` for the weights of `kappa` (else it is rebuilt).
fn grid_fits(grid: &HashGrid, records: &[CacheRecord], kappa: f32) -> bool {
    let mask = (1u32 << REF_LEVEL_SHIFT) - 1;
    grid.kappa == kappa
        && grid.cells.len() == grid.header.info[0] as usize + 1
        && grid
            .cells
            .iter()
            .all(|c| c[0] as usize + c[1] as usize <= grid.refs.len())
        && grid
            .refs
            .iter()
            .all(|&r| ((r & mask) as usize) < records.len())
}

impl WgpuDevice {
    /// Builds the hybrid pipelines if the current ones lack them (checking the device's
    /// storage-buffer limit first), then the bind groups of `kernels` where they are missing or
    /// stale.
    fn ensure_hybrid(&mut self, kernels: &[Kernel]) -> Result<(), WgpuError> {
        let allowed = self.gpu.limits.max_storage_buffers_per_shader_stage;
        for k in Kernel::HYBRID {
            let needed = k.storage_bindings() as u32;
            if needed > allowed {
                return Err(WgpuError::TooManyStorageBuffers {
                    kernel: k.entry_point(),
                    needed,
                    allowed,
                });
            }
        }
        let programs = self
            .programs
            .as_mut()
            .ok_or(WgpuError::NotReady("hybrid pipelines"))?;
        if !Kernel::HYBRID.iter().all(|&k| programs.has(k)) {
            programs.add(&self.gpu, &Kernel::HYBRID)?;
            // The fused bounce where the device allows its storage buffers (else the hybrid
            // passes run the separate stages).
            let fused: Vec<Kernel> = Kernel::HYBRID_FUSED
                .into_iter()
                .filter(|k| k.storage_bindings() as u32 <= allowed)
                .collect();
            programs.add(&self.gpu, &fused)?;
        }
        let programs = self
            .programs
            .as_ref()
            .ok_or(WgpuError::NotReady("hybrid pipelines"))?;
        let scene = self
            .scene
            .as_ref()
            .ok_or(WgpuError::NotReady("hybrid bind groups"))?;
        let frame = self
            .frame
            .as_mut()
            .ok_or(WgpuError::NotReady("hybrid bind groups"))?;
        let hybrid = &mut self.hybrid;
        for &k in kernels {
            if hybrid.bound.contains(&k) && frame.group(k, 0).is_some() {
                continue;
            }
            for p in 0..2 {
                let group = self.gpu.scoped(|| {
                    let mut entries = Vec::with_capacity(k.bindings().len());
                    for &b in k.bindings() {
                        let buf = frame
                            .shared_resource(b, p, scene)
                            .or_else(|| hybrid.resource(b))
                            .ok_or(WgpuError::NotReady("hybrid buffer"))?;
                        entries.push(wgpu::BindGroupEntry {
                            binding: b,
                            resource: buf.as_entire_binding(),
                        });
                    }
                    Ok(self
                        .gpu
                        .device
                        .create_bind_group(&wgpu::BindGroupDescriptor {
                            label: Some(k.entry_point()),
                            layout: &programs.get(k).layout,
                            entries: &entries,
                        }))
                })?;
                frame.insert_group(k, p, group);
            }
            hybrid.bound.insert(k);
        }
        Ok(())
    }

    /// Writes the batch uniform (creating it on first use).
    fn write_hybrid_params(&mut self, p: &HybridParams) -> Result<(), WgpuError> {
        if self.hybrid.params.is_none() {
            self.hybrid.params = Some(
                self.gpu
                    .uniform("hybrid params", std::mem::size_of::<HybridParams>() as u64),
            );
            self.hybrid.bound.clear();
        }
        let buf = self
            .hybrid
            .params
            .as_ref()
            .ok_or(WgpuError::NotReady("hybrid params"))?;
        self.gpu.queue.write_buffer(buf, 0, bytemuck::bytes_of(p));
        Ok(())
    }

    fn ensure_points(&mut self, elems: u64) -> Result<(), WgpuError> {
        self.ensure_buffer(Buf::Points, elems)
    }

    /// Makes sure gather buffer `which` holds at least `elems` elements (a new buffer starts
    /// empty; [`WgpuDevice::grow_merged`] keeps the contents).
    fn ensure_buffer(&mut self, which: Buf, elems: u64) -> Result<(), WgpuError> {
        let h = &mut self.hybrid;
        let (slot, what, bytes) = match which {
            Buf::Points => (
                &mut h.points,
                "gather points",
                std::mem::size_of::<CachePoint>() as u64,
            ),
            Buf::Sums => (&mut h.sums, "gather sums", 16),
            Buf::Meta => (&mut h.meta, "gather meta", 4),
            Buf::Result => (&mut h.result, "gather results", 16),
        };
        Hybrid::ensure(&self.gpu, slot, &mut h.bound, what, elems, bytes)
    }

    /// Makes sure merged-gather buffer `which` holds at least `elems` elements, keeping what the
    /// batch has stored in it: the points are uploaded again from the job's copy, and the round
    /// counts copied over on the GPU.
    fn grow_merged(&mut self, which: Buf, elems: u64) -> Result<(), WgpuError> {
        let old = match which {
            Buf::Points => self.hybrid.points.as_ref(),
            Buf::Sums => self.hybrid.sums.as_ref(),
            Buf::Meta => self.hybrid.meta.as_ref(),
            Buf::Result => self.hybrid.result.as_ref(),
        };
        if old.is_some_and(|s| s.elems >= elems) {
            return Ok(());
        }
        let kept = old.map(|s| s.buf.clone());
        self.ensure_buffer(which, elems)?;
        match which {
            Buf::Points => {
                if let (Some(job), Some(pts)) = (&self.hybrid.job, &self.hybrid.points) {
                    self.gpu
                        .queue
                        .write_buffer(&pts.buf, 0, bytemuck::cast_slice(&job.points));
                }
            }
            Buf::Meta => {
                if let (Some(job), Some(old), Some(new)) =
                    (&self.hybrid.job, kept, &self.hybrid.meta)
                {
                    let mut enc =
                        self.gpu
                            .device
                            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                                label: Some("grow gather meta"),
                            });
                    let bytes = (job.points.len() as u64 * 4).div_ceil(4) * 4;
                    if bytes > 0 {
                        enc.copy_buffer_to_buffer(&old, 0, &new.buf, 0, bytes);
                    }
                    self.gpu.queue.submit([enc.finish()]);
                }
            }
            Buf::Sums | Buf::Result => {}
        }
        Ok(())
    }

    fn ensure_samples(&mut self, elems: u64) -> Result<(), WgpuError> {
        let h = &mut self.hybrid;
        Hybrid::ensure(
            &self.gpu,
            &mut h.samples,
            &mut h.bound,
            "gather samples",
            elems,
            std::mem::size_of::<GatherSample>() as u64,
        )
    }

    fn sized<'a>(
        slot: &'a Option<Sized>,
        what: &'static str,
    ) -> Result<&'a wgpu::Buffer, WgpuError> {
        slot.as_ref()
            .map(|s| &s.buf)
            .ok_or(WgpuError::NotReady(what))
    }

    /// The shade kernel the current pass runs: `shade_hybrid` in a hybrid frame once a cache is
    /// uploaded (its pipeline and bind groups made sure of), else the path-tracing `shade` — as
    /// the CPU's `shade` does a lookup only with a cache in hybrid mode. Anything that records
    /// the shade stage must take its kernel from here.
    pub(crate) fn shade_kernel(&mut self) -> Result<Kernel, WgpuError> {
        let hybrid_frame = self.params.is_some_and(|p| p.mode == MODE_HYBRID);
        if !hybrid_frame || self.hybrid.cache.is_none() {
            return Ok(Kernel::Shade);
        }
        // (With the bounce loop's tail kernel of the hybrid shade stage, the one
        // `set_quad_tail` selects, and its fused bounce where compiled.)
        let tail = self.hybrid_tail_kernel();
        self.ensure_hybrid(&[Kernel::ShadeHybrid, tail])?;
        if self
            .programs
            .as_ref()
            .is_some_and(|p| p.has(Kernel::BounceTailHybrid))
        {
            self.ensure_hybrid(&[Kernel::BounceTailHybrid])?;
        }
        Ok(Kernel::ShadeHybrid)
    }

    /// `Device::gbuffer`: one `gbuffer` dispatch and read-back per batch of at most
    /// [`GBUFFER_BATCH`] texels (fewer where the adapter's binding limit is smaller).
    pub(crate) fn gbuffer_impl(
        &mut self,
        scale: u32,
        out: &mut [GBufferTexel],
    ) -> Result<(), WgpuError> {
        let params = self.params.ok_or(WgpuError::NotReady("gbuffer"))?;
        self.frame_ref("gbuffer")?;
        let grid = GBufferGrid::new(params.width, params.height, scale);
        if out.len() != grid.texels() {
            return Err(WgpuError::SizeMismatch("gbuffer output"));
        }
        if out.is_empty() {
            return Ok(());
        }
        let texel = std::mem::size_of::<GBufferTexel>() as u64;
        let limit = self
            .gpu
            .limits
            .max_storage_buffer_binding_size
            .min(self.gpu.limits.max_buffer_size)
            / texel;
        let batch = (out.len() as u64).min(GBUFFER_BATCH).min(limit).max(1) as usize;
        {
            let h = &mut self.hybrid;
            Hybrid::ensure(
                &self.gpu,
                &mut h.gbuf,
                &mut h.bound,
                "g-buffer",
                batch as u64,
                texel,
            )?;
        }
        self.write_hybrid_params(&HybridParams::default())?;
        self.ensure_hybrid(&[Kernel::GBuffer])?;
        for (b, texels) in out.chunks_mut(batch).enumerate() {
            let n = texels.len() as u32;
            self.write_hybrid_params(&HybridParams {
                base: (b * batch) as u32,
                count: n,
                gbuf_scale: grid.scale,
                gbuf_width: grid.width(),
                ..HybridParams::default()
            })?;
            self.submit("gbuffer", &[Op::Run(Kernel::GBuffer, n)])?;
            let buf = Self::sized(&self.hybrid.gbuf, "g-buffer")?;
            self.gpu
                .read_into(buf, 0, bytemuck::cast_slice_mut(texels))?;
        }
        self.hybrid.gbuf_whole = (batch == out.len()).then_some(out.len() as u32);
        self.rays += out.len() as u64;
        Ok(())
    }

    /// `Device::uncovered_texels`: uploads `cache`, then `cache_covers` tests every texel of the
    /// G-buffer still in its buffer and the mask comes back (one bit a texel). `false` (the
    /// host tests instead) where the G-buffer took more than one batch or the mask would not
    /// fit the frame's shadow-mask buffer, which holds it.
    pub(crate) fn uncovered_texels_impl(
        &mut self,
        cache: &IrradianceCache,
        out: &mut [u32],
    ) -> Result<bool, WgpuError> {
        let Some(n) = self.hybrid.gbuf_whole else {
            return Ok(false);
        };
        let words = (n as usize).div_ceil(32);
        if out.len() < words {
            return Err(WgpuError::SizeMismatch("uncovered_texels mask"));
        }
        let frame = self.frame_ref("uncovered_texels")?;
        if words > frame.capacity as usize {
            return Ok(false);
        }
        let masks = frame.masks.clone();
        self.upload_cache_impl(cache)?;
        if n == 0 {
            return Ok(true);
        }
        self.ensure_hybrid(&[Kernel::CacheCovers])?;
        self.write_hybrid_params(&HybridParams {
            base: 0,
            count: n,
            ..HybridParams::default()
        })?;
        self.submit("cache covers", &[Op::Run(Kernel::CacheCovers, n)])?;
        self.gpu
            .read_into(&masks, 0, bytemuck::cast_slice_mut(&mut out[..words]))?;
        Ok(true)
    }

    /// `Device::gather`: the gather rays in batches of the frame's lane capacity
    /// ([`WgpuDevice::gather_batches`]), each batch's samples read back into `out`.
    pub(crate) fn gather_impl(
        &mut self,
        points: &[CachePoint],
        strat: &Stratification,
        out: &mut [GatherSample],
    ) -> Result<(), WgpuError> {
        let per = strat.rays() as usize;
        if out.len() != points.len() * per {
            return Err(WgpuError::SizeMismatch("gather output"));
        }
        if out.is_empty() {
            return Ok(());
        }
        self.ensure_points(points.len() as u64)?;
        let pts = Self::sized(&self.hybrid.points, "gather points")?;
        self.gpu
            .queue
            .write_buffer(pts, 0, bytemuck::cast_slice(points));
        self.gather_batches(points.len(), 0, strat, BatchEnd::ReadBack(out))
    }

    /// The gather paths of `n_points` points already uploaded to `gather_points` from slot
    /// `points_at`, in batches of the frame's lane capacity. Each batch starts its paths with
    /// `gather_generate` (lane `i` = gather ray `base + i`, so the lanes are in slot order),
    /// records the first-hit distances after the first traversal, runs the pt stages until no
    /// path is alive (at most `max_depth` bounces, as the CPU backend; the fused `bounce_tail`
    /// from the second bounce on where pt mode uses it), and ends with `save_flush` +
    /// `gather_finish`, which leave one `GatherSample` per ray; `end` says where they go. Rays
    /// are counted as the CPU counts them: gather rays, shadow rays, continuations. The frame's
    /// lanes and `ctrl` words are reused, so a pass in progress loses its state (the driver
    /// gathers between `begin_frame` and the first pass).
    fn gather_batches(
        &mut self,
        n_points: usize,
        points_at: u32,
        strat: &Stratification,
        mut end: BatchEnd<'_>,
    ) -> Result<(), WgpuError> {
        let per = strat.rays() as usize;
        let total = n_points * per;
        let params = self.params.ok_or(WgpuError::NotReady("gather"))?;
        let capacity = self.frame_ref("gather")?.capacity as usize;
        if total == 0 {
            return Ok(());
        }
        let batch = capacity.max(1);
        self.ensure_samples(batch as u64)?;
        self.write_hybrid_params(&HybridParams::default())?;
        let mut kernels = vec![
            Kernel::GatherGenerate,
            Kernel::GatherFirstHit,
            Kernel::GatherFinish,
        ];
        if matches!(end, BatchEnd::Merge { .. }) {
            kernels.push(Kernel::GatherMerge);
        }
        self.ensure_hybrid(&kernels)?;
        for base in (0..total).step_by(batch) {
            // A pass left open (the batch before, or earlier work) is accounted for before the
            // ctrl words are reused. The last batch's stays open: the caller's next read-back
            // takes its counters along (`read_with_counters`).
            self.account_pass()?;
            let n = (total - base).min(batch) as u32;
            let owners_at = match end {
                BatchEnd::Merge { owners_at } => owners_at,
                BatchEnd::ReadBack(_) => NO_OWNERS,
            };
            self.write_hybrid_params(&gather_params(strat, base as u32, n, points_at, owners_at))?;
            self.open_gather_batch(n, "gather")?;
            self.submit("gather generate", &[Op::Run(Kernel::GatherGenerate, n)])?;
            // After the first bounce (which records the first hits) the merged per-ray kernel
            // runs the rest with indirect dispatch, like `run_bounces` (pt shading: gather
            // paths never read the cache).
            let indirect = self.merged == MergedKernel::PerRay && self.bounce_chunk > 0;
            for bounce in 0..params.max_depth {
                if bounce == 1 && indirect {
                    self.bounces_indirect(params.max_depth - 1, Kernel::Shade)?;
                    break;
                }
                if bounce > 0 && self.alive_paths()? == 0 {
                    break;
                }
                let alive = self.alive;
                let mut ops = self.merged_ops(alive);
                if bounce == 0 {
                    ops.push(Op::Run(Kernel::GatherFirstHit, alive));
                }
                ops.extend([
                    Op::Run(Kernel::Shadow, alive),
                    Op::Run(Kernel::Shade, alive),
                    Op::Run(Kernel::Materials, alive),
                ]);
                ops.extend(WgpuDevice::compaction(alive));
                self.submit("gather bounce", &ops)?;
            }
            // `self.alive` bounds the survivors (the kernels read the exact count).
            let mut ops = vec![
                Op::Run(Kernel::SaveFlush, self.alive),
                Op::Run(Kernel::GatherFinish, n),
            ];
            if matches!(end, BatchEnd::Merge { .. }) {
                ops.push(Op::Run(Kernel::GatherMerge, n));
            }
            self.submit("gather finish", &ops)?;
            if let BatchEnd::ReadBack(out) = &mut end {
                let buf = Self::sized(&self.hybrid.samples, "gather samples")?.clone();
                let samples = &mut out[base..base + n as usize];
                self.read_with_counters(&buf, 0, bytemuck::cast_slice_mut(samples))?;
            }
            self.rays += n as u64;
        }
        self.alive = 0;
        self.split_fresh = true;
        Ok(())
    }

    /// Opens a gather batch of `n` lanes as a pass: `ctrl`'s words zeroed but the lane count,
    /// which `gather_generate` fills.
    fn open_gather_batch(&mut self, n: u32, what: &'static str) -> Result<(), WgpuError> {
        let mut words = [0u32; ctrl::WORDS];
        words[ctrl::ALIVE] = n;
        let f = self.frame_ref(what)?;
        self.gpu
            .queue
            .write_buffer(&f.ctrl, 0, bytemuck::cast_slice(&words));
        self.alive = n;
        self.pass_open = true;
        self.split_fresh = true;
        Ok(())
    }

    /// `Device::gather_min_hits` (the points' random numbers at `first_index` on in the call,
    /// `HybridParams::index_base`): the gather's first traversal alone, in the batches
    /// `gather_batches` would trace (`gather_generate`, the merged traversal and
    /// `gather_first_hit`, so the same rays and distances), each batch folded into every
    /// point's smallest elevated first-round distance (`gather_min_hit`, in `gather_result`);
    /// one read-back of a float a point at the end. A merged gather begun before keeps its
    /// sums (its points are uploaded again by `gather_end`).
    pub(crate) fn gather_min_hits_impl(
        &mut self,
        points: &[CachePoint],
        first_index: u32,
        strat: &Stratification,
        rp: &RecordParams,
        out: &mut [f32],
    ) -> Result<(), WgpuError> {
        if out.len() != points.len() {
            return Err(WgpuError::SizeMismatch("gather_min_hits output"));
        }
        if points.is_empty() {
            return Ok(());
        }
        let per = strat.rays() as usize;
        let total = points.len() * per;
        let capacity = self.frame_ref("gather_min_hits")?.capacity as usize;
        let batch = capacity.max(1);
        self.ensure_points(points.len() as u64)?;
        self.ensure_buffer(Buf::Result, points.len() as u64)?;
        self.ensure_samples(batch as u64)?;
        self.write_hybrid_params(&HybridParams::default())?;
        self.ensure_hybrid(&[
            Kernel::GatherGenerate,
            Kernel::GatherFirstHit,
            Kernel::GatherMinHit,
        ])?;
        let pts = Self::sized(&self.hybrid.points, "gather points")?;
        self.gpu
            .queue
            .write_buffer(pts, 0, bytemuck::cast_slice(points));
        for base in (0..total).step_by(batch) {
            self.account_pass()?;
            let n = (total - base).min(batch) as u32;
            let mut p = gather_params(strat, base as u32, n, 0, NO_OWNERS);
            p.sin_elevation = RecordBasis::sin_elevation(rp);
            p.index_base = first_index;
            self.write_hybrid_params(&p)?;
            self.open_gather_batch(n, "gather_min_hits")?;
            // The points this batch's rays belong to.
            let first = base / per;
            let last = (base + n as usize - 1) / per;
            let mut ops = vec![Op::Run(Kernel::GatherGenerate, n)];
            ops.extend(self.merged_ops(n));
            ops.extend([
                Op::Run(Kernel::GatherFirstHit, n),
                Op::Run(Kernel::GatherMinHit, (last - first + 1) as u32),
            ]);
            self.submit("gather probe", &ops)?;
            self.rays += n as u64;
        }
        self.alive = 0;
        self.split_fresh = true;
        let mut v = vec![[0.0f32; 4]; points.len()];
        let buf = Self::sized(&self.hybrid.result, "gather results")?.clone();
        self.read_with_counters(&buf, 0, bytemuck::cast_slice_mut(&mut v))?;
        for (o, r) in out.iter_mut().zip(&v) {
            *o = r[0];
        }
        Ok(())
    }

    /// `Device::gather_begin`: round 0 of `points`, merged into the batch's sums on the GPU
    /// (`gather_merge`); the points stay in `gather_points[..n]` for the records, and the first
    /// round's statistics (`gather_round_stats`), when `first` asks for them, are the only
    /// read-back. With
    /// [`WgpuDevice::set_host_merge`] on, the samples go to the host instead
    /// ([`candela_core::device::host_gather_begin`]).
    pub(crate) fn gather_begin_impl(
        &mut self,
        points: &[CachePoint],
        strat: &Stratification,
        host: &mut GatherRounds<'_>,
        first: &mut [FirstRound],
    ) -> Result<(), WgpuError> {
        self.hybrid.job = None;
        if self.host_merge {
            return host_gather_begin(self, points, strat, host, first);
        }
        let n = points.len();
        if !first.is_empty() && first.len() != n {
            return Err(WgpuError::SizeMismatch("gather_begin statistics"));
        }
        let per = strat.rays() as u64;
        // Slots: the batch's points (and round counts), then a call's round points (and
        // owners); `gather_rounds` grows them where a call brings more.
        self.ensure_buffer(Buf::Points, 2 * n as u64)?;
        self.ensure_buffer(Buf::Sums, n as u64 * per)?;
        self.ensure_buffer(Buf::Meta, 2 * n as u64)?;
        self.ensure_buffer(Buf::Result, 9 * n as u64)?;
        if n == 0 {
            self.hybrid.job = Some(MergedJob {
                points: Vec::new(),
                strat: *strat,
            });
            return Ok(());
        }
        let pts = Self::sized(&self.hybrid.points, "gather points")?;
        self.gpu
            .queue
            .write_buffer(pts, 0, bytemuck::cast_slice(points));
        self.gather_batches(
            n,
            0,
            strat,
            BatchEnd::Merge {
                owners_at: NO_OWNERS,
            },
        )?;
        // No statistics asked for: no kernel and no read-back (the last batch's counters then
        // ride along with the records' read-back in `gather_end`).
        if !first.is_empty() {
            self.ensure_hybrid(&[Kernel::GatherRoundStats])?;
            self.write_hybrid_params(&gather_params(strat, 0, n as u32, 0, NO_OWNERS))?;
            self.submit(
                "gather round stats",
                &[Op::Run(Kernel::GatherRoundStats, n as u32)],
            )?;
            let mut stats = vec![[0.0f32; 4]; n];
            let buf = Self::sized(&self.hybrid.result, "gather results")?.clone();
            self.read_with_counters(&buf, 0, bytemuck::cast_slice_mut(&mut stats))?;
            for (f, v) in first.iter_mut().zip(&stats) {
                *f = FirstRound {
                    relative_error: v[0],
                    indirect_luminance: v[1],
                };
            }
        }
        self.hybrid.job = Some(MergedJob {
            points: points.to_vec(),
            strat: *strat,
        });
        Ok(())
    }

    /// `Device::gather_rounds`: more rounds for `owners` (points of the batch, each one's rounds
    /// consecutive), their points in the slots after the batch's, folded into the sums on the
    /// GPU in the order given; nothing is read back.
    pub(crate) fn gather_rounds_impl(
        &mut self,
        points: &[CachePoint],
        owners: &[u32],
        strat: &Stratification,
        host: &mut GatherRounds<'_>,
    ) -> Result<(), WgpuError> {
        if self.host_merge {
            return host_gather_rounds(self, points, owners, strat, host);
        }
        let n = match &self.hybrid.job {
            Some(job) if job.strat != *strat => {
                return Err(WgpuError::SizeMismatch(
                    "gather_rounds stratification (not the batch's)",
                ))
            }
            Some(job) => job.points.len(),
            None => return Err(WgpuError::NotReady("gather_rounds (no gather_begin)")),
        };
        if owners.len() != points.len() {
            return Err(WgpuError::SizeMismatch("gather_rounds owners"));
        }
        // Each owner in range, and its rounds in one run (gather_merge adds a run in one lane).
        let mut done = vec![false; n];
        for (k, &o) in owners.iter().enumerate() {
            let continues = k > 0 && owners[k - 1] == o;
            match done.get_mut(o as usize) {
                Some(d) if continues || !*d => *d = true,
                _ => {
                    return Err(WgpuError::SizeMismatch(
                        "gather_rounds owners (out of range, or a point's rounds not consecutive)",
                    ))
                }
            }
        }
        if points.is_empty() {
            return Ok(());
        }
        let at = n as u64;
        let m = points.len() as u64;
        self.grow_merged(Buf::Points, at + m)?;
        self.grow_merged(Buf::Meta, at + m)?;
        let pts = Self::sized(&self.hybrid.points, "gather points")?;
        self.gpu.queue.write_buffer(
            pts,
            at * std::mem::size_of::<CachePoint>() as u64,
            bytemuck::cast_slice(points),
        );
        let meta = Self::sized(&self.hybrid.meta, "gather meta")?;
        self.gpu
            .queue
            .write_buffer(meta, at * 4, bytemuck::cast_slice(owners));
        let at = at as u32;
        self.gather_batches(points.len(), at, strat, BatchEnd::Merge { owners_at: at })
    }

    /// `Device::gather_end`: the batch's records built on the GPU from the merged sums
    /// (`gather_records`) and read back (144 bytes per point).
    pub(crate) fn gather_end_impl(
        &mut self,
        rp: &RecordParams,
        host: &mut GatherRounds<'_>,
        out: &mut [CacheRecord],
    ) -> Result<(), WgpuError> {
        if self.host_merge {
            host.finish(rp, out);
            return Ok(());
        }
        let job = self
            .hybrid
            .job
            .take()
            .ok_or(WgpuError::NotReady("gather_end (no gather_begin)"))?;
        if out.len() != job.points.len() {
            return Err(WgpuError::SizeMismatch("gather_end records"));
        }
        if out.is_empty() {
            return Ok(());
        }
        let n = job.points.len() as u32;
        // The batch's points again (a plain `gather` in between may have used the slots).
        let pts = Self::sized(&self.hybrid.points, "gather points")?;
        self.gpu
            .queue
            .write_buffer(pts, 0, bytemuck::cast_slice(&job.points));
        self.ensure_hybrid(&[Kernel::GatherRecords])?;
        let mut p = gather_params(&job.strat, 0, n, 0, NO_OWNERS);
        p.record_flags = (if rp.estimate == RadiusEstimate::HarmonicMean {
            RECORD_HARMONIC_MEAN
        } else {
            0
        }) | (if rp.gradient_limit {
            RECORD_GRADIENT_LIMIT
        } else {
            0
        }) | (if rp.damp_translation {
            RECORD_DAMP_TRANSLATION
        } else {
            0
        });
        p.r_min = rp.r_min;
        p.r_max = rp.r_max;
        p.sin_elevation = RecordBasis::sin_elevation(rp);
        self.write_hybrid_params(&p)?;
        self.submit("gather records", &[Op::Run(Kernel::GatherRecords, n)])?;
        let buf = Self::sized(&self.hybrid.result, "gather results")?.clone();
        self.read_with_counters(&buf, 0, bytemuck::cast_slice_mut(out))?;
        Ok(())
    }

    /// `Device::upload_cache`: the records, the hash grid (rebuilt here if it does not belong
    /// to the records and `params.kappa`) and the [`CacheInfo`] uniform. The GPU looks up
    /// through the grid whatever `cache.kind` is (see [`CacheBuffers`]). Fails with
    /// [`WgpuError::Limit`] when the records or the grid exceed a binding, and with
    /// [`WgpuError::TooManyStorageBuffers`] when the device cannot bind what `shade_hybrid`
    /// needs.
    pub(crate) fn upload_cache_impl(&mut self, cache: &IrradianceCache) -> Result<(), WgpuError> {
        if self.scene.is_none() {
            return Err(WgpuError::NotReady("upload_cache"));
        }
        let n = cache.records.len();
        if n >= 1 << REF_LEVEL_SHIFT {
            return Err(WgpuError::SizeMismatch(
                "upload_cache (more records than a grid reference can index)",
            ));
        }
        let p = &cache.params;
        let rebuilt;
        let grid = if grid_fits(&cache.grid, &cache.records, p.kappa) {
            &cache.grid
        } else {
            rebuilt = HashGrid::build(&cache.records, p.kappa);
            &rebuilt
        };
        let mut words: Vec<u32> = Vec::with_capacity(grid.cells.len() * 2 + grid.refs.len());
        words.extend(grid.cells.iter().flatten());
        words.extend_from_slice(&grid.refs);
        let info = CacheInfo {
            grid_origin: grid.header.origin,
            grid_info: grid.header.info,
            kappa: p.kappa,
            w_min: p.w_min,
            plane_slope: p.plane_slope,
            plane_floor: p.plane_floor,
            normal_scale: p.normal_scale,
            // Exactly the expression of `irradiance::weight`.
            cos_lim: 1.0 - 1.0 / (p.kappa * p.normal_scale * p.kappa * p.normal_scale),
            max_records: p.max_records.clamp(1, MAX_RECORDS_CAP as u32),
            use_gradients: p.use_gradients as u32,
            refs_base: (grid.cells.len() * 2) as u32,
            record_count: n as u32,
            bucket_count: grid.cells.len() as u32,
            _pad1: 0,
        };
        let gpu = &self.gpu;
        let buffers = gpu.scoped(|| {
            let records =
                gpu.storage_init("irradiance records", bytemuck::cast_slice(&cache.records))?;
            let grid = gpu.storage_init("irradiance grid", bytemuck::cast_slice(&words))?;
            let info_buf = gpu.uniform("irradiance info", std::mem::size_of::<CacheInfo>() as u64);
            gpu.queue
                .write_buffer(&info_buf, 0, bytemuck::bytes_of(&info));
            Ok(CacheBuffers {
                records,
                grid,
                info_buf,
                info,
            })
        })?;
        self.hybrid.cache = Some(buffers);
        self.hybrid.bound.clear();
        // Build the hybrid pipelines now, so that a device that cannot run them says so here.
        self.ensure_hybrid(&[])
    }

    /// The uploaded cache, if any.
    pub fn cache_buffers(&self) -> Option<&CacheBuffers> {
        self.hybrid.cache.as_ref()
    }

    /// Test and debugging hook: irradiance-cache lookups at `(x, n)` pairs through the same
    /// WGSL function `shade_hybrid` calls (`cache_lookup`), on the uploaded cache. Needs
    /// `begin_frame` and `upload_cache` first; batches of the frame's lane capacity.
    pub fn probe_cache(&mut self, queries: &[(Vec3, Vec3)]) -> Result<Vec<CacheProbe>, WgpuError> {
        if self.hybrid.cache.is_none() {
            return Err(WgpuError::NotReady("probe_cache (no cache uploaded)"));
        }
        let capacity = self.frame_ref("probe_cache")?.capacity as usize;
        let mut answers = Vec::with_capacity(queries.len());
        if queries.is_empty() {
            return Ok(answers);
        }
        let batch = capacity.max(1);
        self.ensure_points(batch as u64)?;
        self.ensure_samples(2 * batch as u64)?;
        self.write_hybrid_params(&HybridParams::default())?;
        self.ensure_hybrid(&[Kernel::CacheProbe])?;
        for (b, qs) in queries.chunks(batch).enumerate() {
            let pts: Vec<CachePoint> = qs
                .iter()
                .map(|(x, n)| CachePoint {
                    position: [x.x, x.y, x.z, 0.0],
                    normal: [n.x, n.y, n.z, 0.0],
                    pixel: [0; 4],
                })
                .collect();
            let buf = Self::sized(&self.hybrid.points, "probe queries")?;
            self.gpu
                .queue
                .write_buffer(buf, 0, bytemuck::cast_slice(&pts));
            let n = qs.len() as u32;
            self.write_hybrid_params(&HybridParams {
                base: (b * batch) as u32,
                count: n,
                ..HybridParams::default()
            })?;
            self.submit("cache probe", &[Op::Run(Kernel::CacheProbe, n)])?;
            let buf = Self::sized(&self.hybrid.samples, "probe answers")?;
            let bytes = self.gpu.read(buf, 0, n as u64 * 32)?;
            let v: &[[f32; 4]] = bytemuck::cast_slice(&bytes);
            answers.extend(v.chunks_exact(2).map(|a| CacheProbe {
                weight_sum: a[0][3],
                irradiance: Vec3::new(a[0][0], a[0][1], a[0][2]),
                hit: a[1][0] > 0.5,
                noise: a[1][1],
            }));
        }
        Ok(answers)
    }
}
