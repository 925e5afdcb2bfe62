//! The device interface: the seven stages of PAPER §4.1 as batch operations over
//! device-resident buffers.
//!
//! A device owns *execution* only. The driver ([`crate::driver`]) owns every policy decision —
//! which tiles run, how many samples, when to stop — and calls the stages in this order per pass:
//!
//! ```text
//! begin_pass(tiles, rpp) → generate_rays
//! run_bounces(max_depth):          (provided: step_bounces, or the device's own loop)
//!     repeat for each bounce while alive_paths() > 0:
//!         traverse_intersect        (merged kernel)   or   traverse ⇄ intersect until 0 pending
//!         shadow → shade → materials
//! save → read_tiles
//! ```
//!
//! [`Device::run_bounces`] has a default built from the stages ([`step_bounces`]); a GPU
//! overrides it to record the bounces with indirect dispatch and never wait for the lane count.
//!
//! A new backend needs nothing beyond this trait. Stage methods may queue work (a GPU records
//! dispatches) as long as the `read_*` methods and `alive_paths` return results that reflect
//! everything queued before them.

use alloc::string::String;

use crate::convergence::{FilmPixel, TileEstimateSums, TileRecord};
use crate::geometry::{Hit, Ray};
use crate::integrator::FrameParams;
use crate::irradiance::{
    first_round_distance, CachePoint, CacheRecord, FirstRound, GBufferTexel, GatherRounds,
    GatherSample, IrradianceCache, RecordBasis, RecordParams, Stratification,
};
use crate::scene::{CameraFrame, PreparedScene};

/// What a device is and how much it holds.
#[derive(Clone, Debug, PartialEq)]
pub struct DeviceInfo {
    /// Backend name (`"cpu"`, `"wgpu"`).
    pub backend: &'static str,
    /// Adapter or CPU name.
    pub name: String,
    /// Paths one pass may hold (the ray budget `TMAX · T²`).
    pub max_paths: u32,
}

/// How traversal and intersection are scheduled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum TraversalMode {
    /// The merged traverse+intersect kernel (full stack traversal per ray).
    #[default]
    Merged,
    /// The paper's split kernels: traversal collects a leaf list, intersection tests it,
    /// unresolved rays go back to traversal (kd-restart).
    Split,
}

/// Running totals a device keeps since `begin_frame`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DeviceCounters {
    /// Rays traced: camera, continuation, shadow and gather rays.
    pub rays: u64,
    /// Non-finite samples replaced by zero in the save stage.
    pub invalid_samples: u64,
    /// Irradiance-cache lookups that found valid records.
    pub cache_hits: u64,
    /// Lookups that found none (the vertex fell back to path tracing).
    pub cache_misses: u64,
}

/// Runs up to `bounces` bounces through the individual stages, polling
/// [`Device::alive_paths`] before each (the default of [`Device::run_bounces`]).
pub fn step_bounces<D: Device + ?Sized>(
    device: &mut D,
    bounces: u32,
    traversal: TraversalMode,
) -> Result<(), D::Error> {
    for _bounce in 0..bounces {
        if device.alive_paths()? == 0 {
            break;
        }
        match traversal {
            TraversalMode::Merged => device.traverse_intersect()?,
            TraversalMode::Split => {
                // kd-restart loop; every round resolves or advances each ray.
                for _round in 0..4096 {
                    device.traverse()?;
                    if device.intersect()? == 0 {
                        break;
                    }
                }
            }
        }
        device.shadow()?;
        device.shade()?;
        device.materials()?;
    }
    Ok(())
}

/// [`Device::gather_begin`]'s default: round 0 through [`Device::gather`], merged on the host
/// (`host`). A device that merges on its own side may still call this (to compare the two).
pub fn host_gather_begin<D: Device + ?Sized>(
    device: &mut D,
    points: &[CachePoint],
    strat: &Stratification,
    host: &mut GatherRounds<'_>,
    first: &mut [FirstRound],
) -> Result<(), D::Error> {
    let mut samples = alloc::vec![GatherSample::default(); points.len() * strat.rays() as usize];
    device.gather(points, strat, &mut samples)?;
    host.begin(points, strat, &samples, first);
    Ok(())
}

/// [`Device::gather_rounds`]'s default: the rounds through [`Device::gather`], merged on the
/// host.
pub fn host_gather_rounds<D: Device + ?Sized>(
    device: &mut D,
    points: &[CachePoint],
    owners: &[u32],
    strat: &Stratification,
    host: &mut GatherRounds<'_>,
) -> Result<(), D::Error> {
    let mut samples = alloc::vec![GatherSample::default(); points.len() * strat.rays() as usize];
    device.gather(points, strat, &mut samples)?;
    host.add(owners, &samples);
    Ok(())
}

/// [`Device::gather_min_hits`]'s default: the whole first round through [`Device::gather`],
/// of which only the first-hit distances are kept (with `first_index` > 0 the points go behind
/// that many copies of the first, so that they draw their numbers at the right index).
pub fn host_gather_min_hits<D: Device + ?Sized>(
    device: &mut D,
    points: &[CachePoint],
    first_index: u32,
    strat: &Stratification,
    rp: &RecordParams,
    out: &mut [f32],
) -> Result<(), D::Error> {
    let per = strat.rays() as usize;
    let skip = if points.is_empty() {
        0
    } else {
        first_index as usize
    };
    let mut padded = alloc::vec![points.first().copied().unwrap_or_default(); skip];
    padded.extend_from_slice(points);
    let mut samples = alloc::vec![GatherSample::default(); padded.len() * per];
    device.gather(&padded, strat, &mut samples)?;
    let samples = &samples[skip * per..];
    let dist: alloc::vec::Vec<f32> = samples.iter().map(|s| s.r()).collect();
    min_hits_of_distances(strat, rp, &dist, out);
    Ok(())
}

/// Each point's [`RecordBasis::min_elevated_distance`] from the raw first-hit distances of its
/// rays (`dist`, point-major, `+∞` for a miss), into `out`. What a device that traces only the
/// first hits ([`Device::gather_min_hits`]) hands back.
pub fn min_hits_of_distances(
    strat: &Stratification,
    rp: &RecordParams,
    dist: &[f32],
    out: &mut [f32],
) {
    let per = strat.rays() as usize;
    let basis = RecordBasis::new(strat, rp);
    let mut row = alloc::vec![0.0f32; per];
    for (o, d) in out.iter_mut().zip(dist.chunks_exact(per)) {
        for (r, &x) in row.iter_mut().zip(d) {
            *r = first_round_distance(x);
        }
        *o = basis.min_elevated_distance(&row);
    }
}

/// A rendering device: the seven stages plus uploads and read-backs.
pub trait Device {
    /// The device's error (out of memory, device lost, limits exceeded).
    type Error: core::fmt::Debug + core::fmt::Display;

    /// Name, backend and capacity.
    fn info(&self) -> DeviceInfo;
    /// Uploads the scene (triangles, normals, materials, lights, kd-tree). Called once per scene.
    fn load_scene(&mut self, scene: &PreparedScene) -> Result<(), Self::Error>;
    /// Starts a frame: allocates and clears the film for `frame` (`slots` film pixels) and sets
    /// the camera.
    fn begin_frame(
        &mut self,
        frame: &FrameParams,
        camera: &CameraFrame,
        slots: usize,
    ) -> Result<(), Self::Error>;
    /// Uploads the tiles of the next pass and its `rays_per_pixel` (`frame.rays_per_pixel`).
    fn begin_pass(&mut self, frame: &FrameParams, tiles: &[TileRecord]) -> Result<(), Self::Error>;

    /// Stage 1: primary rays for every (tile, sample, pixel) slot of the pass.
    fn generate_rays(&mut self) -> Result<(), Self::Error>;
    /// Stage 2: traversal, collecting each pending ray's next non-empty leaves.
    fn traverse(&mut self) -> Result<(), Self::Error>;
    /// Stage 3: intersection over the collected leaves. Returns the rays still unresolved (they
    /// go back to [`Device::traverse`]).
    fn intersect(&mut self) -> Result<u32, Self::Error>;
    /// Stages 2+3 merged: closest hits for every live ray in one kernel.
    fn traverse_intersect(&mut self) -> Result<(), Self::Error>;
    /// Stage 4: light samples and their shadow rays.
    fn shadow(&mut self) -> Result<(), Self::Error>;
    /// Stage 5: emission and direct light.
    fn shade(&mut self) -> Result<(), Self::Error>;
    /// Stage 6: continuation rays, Russian roulette, termination and compaction.
    fn materials(&mut self) -> Result<(), Self::Error>;
    /// Paths still alive after the last [`Device::materials`] (or [`Device::generate_rays`]).
    fn alive_paths(&mut self) -> Result<u32, Self::Error>;
    /// Stage 7: accumulation into the film and the tiles' `max_diff`.
    fn save(&mut self) -> Result<(), Self::Error>;

    /// Stages 2–6 for up to `bounces` bounces of the pass's live paths, stopping early once none
    /// is alive. The default runs the stages one by one ([`step_bounces`]); a device may run the
    /// same stages without reading the lane count back between bounces.
    fn run_bounces(&mut self, bounces: u32, traversal: TraversalMode) -> Result<(), Self::Error> {
        step_bounces(self, bounces, traversal)
    }

    /// The pass's tiles after [`Device::save`] (counter advanced, `max_diff` measured).
    fn read_tiles(&mut self, out: &mut [TileRecord]) -> Result<(), Self::Error>;
    /// The whole film (slot order).
    fn read_film(&mut self, out: &mut [FilmPixel]) -> Result<(), Self::Error>;
    /// Totals since `begin_frame`.
    fn counters(&mut self) -> Result<DeviceCounters, Self::Error>;

    /// Hybrid mode, G-buffer pass at `1/scale` of the frame's resolution ([`crate::irradiance::GBufferGrid`]
    /// with the frame's size and `scale`): `out[y·w + x]` is the first hit through the centre
    /// of the frame's `scale`×`scale` block `(x, y)` ([`crate::integrator::gbuffer_texel`]),
    /// `w` the grid's width; `out` holds the grid's texels. Needs `begin_frame` first.
    fn gbuffer_scaled(&mut self, scale: u32, out: &mut [GBufferTexel]) -> Result<(), Self::Error>;
    /// [`Device::gbuffer_scaled`] at full resolution: `out[y·W + x]` is the first hit through
    /// the centre of pixel `(x, y)`.
    fn gbuffer(&mut self, out: &mut [GBufferTexel]) -> Result<(), Self::Error> {
        self.gbuffer_scaled(1, out)
    }
    /// Hybrid mode, gather: traces `strat.rays()` gather paths per point
    /// ([`crate::integrator::generate_gather`]) through the path-tracing stages (pt mode) and
    /// writes one sample per ray, point-major: radiance and first-hit distance.
    fn gather(
        &mut self,
        points: &[CachePoint],
        strat: &Stratification,
        out: &mut [GatherSample],
    ) -> Result<(), Self::Error>;
    /// Hybrid mode, merged gather, step 1 of 3: round 0 of every point of a batch
    /// ([`Device::gather`]'s paths), its samples kept where they were traced, and each point's
    /// [`FirstRound`] statistics written to `first`: one per point, or none (`first` empty) when
    /// the caller needs no statistics, so that a device can skip them. The batch lasts until
    /// [`Device::gather_end`]; other calls may come in between (the cache phase traces its
    /// direct-light probes there). `host` holds the batch for the default implementation, which
    /// merges on the host ([`GatherRounds`], over the samples of [`Device::gather`]); a device
    /// that merges on its own side leaves it untouched.
    fn gather_begin(
        &mut self,
        points: &[CachePoint],
        strat: &Stratification,
        host: &mut GatherRounds<'_>,
        first: &mut [FirstRound],
    ) -> Result<(), Self::Error> {
        host_gather_begin(self, points, strat, host, first)
    }
    /// Hybrid mode, first-hit probe of a gather: for each of `points`, the smallest first-hit
    /// distance among its round-0 gather rays whose ring counts for the radius
    /// ([`RecordBasis::min_elevated_distance`], after [`first_round_distance`]), `+∞` where
    /// none hits. The rays are those [`Device::gather`] traces for point `i` at index
    /// `first_index + i` of its call (a point's random numbers depend on its index in the call
    /// and its gather stream). The cache phase predicts records' radii from it, and so their
    /// coverage, before it gathers ([`crate::irradiance::probe_radius`]). A device that can
    /// trace only the first hits should: the default traces whole gather paths.
    fn gather_min_hits(
        &mut self,
        points: &[CachePoint],
        first_index: u32,
        strat: &Stratification,
        rp: &RecordParams,
        out: &mut [f32],
    ) -> Result<(), Self::Error> {
        host_gather_min_hits(self, points, first_index, strat, rp, out)
    }
    /// Whether one gather of many points costs this device less than two gathers of their
    /// halves plus a first-hit probe of the first half: a device whose gathers are bound by
    /// their latency chain (the bounces of the last few paths, read-backs between steps) rather
    /// than by the rays, as a GPU's are. The cache phase then predicts its first coverage pass
    /// ([`crate::driver::CoverageProbe::Auto`]). Default `false`.
    fn prefers_one_gather(&self) -> bool {
        false
    }
    /// Merged gather, step 2 (any number of times): more rounds, `points[i]` being a round of
    /// the batch's point `owners[i]` with that round's own random stream
    /// ([`CachePoint::with_gather_stream`]). A point's rounds must be consecutive in `owners`;
    /// they are summed ray by ray into the batch's merge ([`crate::irradiance::RoundMerge`]) in
    /// the order given, after the rounds of earlier calls.
    fn gather_rounds(
        &mut self,
        points: &[CachePoint],
        owners: &[u32],
        strat: &Stratification,
        host: &mut GatherRounds<'_>,
    ) -> Result<(), Self::Error> {
        host_gather_rounds(self, points, owners, strat, host)
    }
    /// Merged gather, step 3: the batch's records from every round merged
    /// ([`crate::irradiance::build_record_in`] with `rp`), one per point in batch order; ends
    /// the batch.
    fn gather_end(
        &mut self,
        rp: &RecordParams,
        host: &mut GatherRounds<'_>,
        out: &mut [CacheRecord],
    ) -> Result<(), Self::Error> {
        host.finish(rp, out);
        Ok(())
    }
    /// The film resolved where it lies, after the passes so far: each tile's sums of the two
    /// per-pixel error estimates into `sums` (one per tile, tile order; [`TileEstimateSums`]),
    /// and with `image`, every pixel's mean, row-major (what [`crate::driver::resolve`] gives),
    /// tile `t` having `counters[t]` samples per pixel. Returns `false` where the device has
    /// nothing faster than reading the film back ([`Device::read_film`]) for the host to
    /// reduce, leaving `sums` and `image` alone; the default.
    fn resolve_film(
        &mut self,
        counters: &[u32],
        image: Option<&mut [[f32; 3]]>,
        sums: &mut [TileEstimateSums],
    ) -> Result<bool, Self::Error> {
        let _ = (counters, image, sums);
        Ok(false)
    }

    /// Hybrid mode: the cache the shading stage looks up from now on.
    fn upload_cache(&mut self, cache: &IrradianceCache) -> Result<(), Self::Error>;

    /// Hybrid mode, coverage pass: uploads `cache` ([`Device::upload_cache`]) and marks the
    /// texels of the last [`Device::gbuffer`] call that it leaves uncovered: bit `i % 32` of
    /// `out[i / 32]` is set where texel `i` is valid and a lookup there misses, the verdict the
    /// device's own shading gives, and clear elsewhere (every word of the mask is written) ([`crate::irradiance::coverage_pass_from_mask`] turns the mask
    /// into points). `out` holds at least one word for each 32 of those texels. Returns `false` where the device
    /// has nothing faster than the host's test ([`crate::irradiance::coverage_pass_with`]),
    /// leaving `out` and the uploaded cache alone; the default.
    fn uncovered_texels(
        &mut self,
        cache: &IrradianceCache,
        out: &mut [u32],
    ) -> Result<bool, Self::Error> {
        let _ = (cache, out);
        Ok(false)
    }

    /// Closest hits of arbitrary rays through the device's traversal and intersection (for
    /// `candela trace` and cross-backend tests).
    fn trace(
        &mut self,
        rays: &[Ray],
        hits: &mut [Hit],
        mode: TraversalMode,
    ) -> Result<(), Self::Error>;
}

/// The calls a [`Watched`] device reports: those of the hybrid cache phase, `trace`, and the
/// driver's per-pass calls.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WatchedCall {
    /// [`Device::gbuffer`].
    GBuffer,
    /// [`Device::gather`], [`Device::gather_begin`] and [`Device::gather_rounds`] (items: the
    /// gather rays).
    Gather,
    /// [`Device::gather_min_hits`] (items: the probe rays).
    GatherProbe,
    /// [`Device::gather_end`] (items: the records).
    GatherRecords,
    /// [`Device::trace`].
    Trace,
    /// [`Device::upload_cache`].
    UploadCache,
    /// [`Device::uncovered_texels`] (items: the mask's words).
    UncoveredTexels,
    /// [`Device::begin_pass`] (items: the pass's tiles).
    BeginPass,
    /// [`Device::generate_rays`].
    GenerateRays,
    /// [`Device::run_bounces`] (items: the bounces asked for).
    RunBounces,
    /// [`Device::save`].
    Save,
    /// [`Device::read_tiles`] (items: the tiles).
    ReadTiles,
    /// [`Device::read_film`] (items: the film slots).
    ReadFilm,
    /// [`Device::resolve_film`] (items: the tiles).
    ResolveFilm,
    /// [`Device::counters`].
    Counters,
}

/// What a [`Watched`] device tells around each [`WatchedCall`] (for timing or instrumenting a
/// device without writing out the whole [`Device`] trait).
pub trait CallWatcher {
    /// Before `call`, with its size: G-buffer texels, gather samples, rays, or 0 for the upload.
    fn before(&mut self, call: WatchedCall, items: usize);
    /// After `call` returned (successfully or not).
    fn after(&mut self, call: WatchedCall) {
        let _ = call;
    }
}

/// `inner` with every call forwarded unchanged, and the [`WatchedCall`]s reported to `watcher`.
pub struct Watched<D, W> {
    /// The device doing the work.
    pub inner: D,
    /// Who hears about the watched calls.
    pub watcher: W,
}

impl<D: Device, W: CallWatcher> Watched<D, W> {
    fn watch<T>(&mut self, call: WatchedCall, items: usize, f: impl FnOnce(&mut D) -> T) -> T {
        self.watcher.before(call, items);
        let r = f(&mut self.inner);
        self.watcher.after(call);
        r
    }
}

impl<D: Device, W: CallWatcher> Device for Watched<D, W> {
    type Error = D::Error;
    fn info(&self) -> DeviceInfo {
        self.inner.info()
    }
    fn load_scene(&mut self, scene: &PreparedScene) -> Result<(), Self::Error> {
        self.inner.load_scene(scene)
    }
    fn begin_frame(
        &mut self,
        frame: &FrameParams,
        camera: &CameraFrame,
        slots: usize,
    ) -> Result<(), Self::Error> {
        self.inner.begin_frame(frame, camera, slots)
    }
    fn begin_pass(&mut self, frame: &FrameParams, tiles: &[TileRecord]) -> Result<(), Self::Error> {
        self.watch(WatchedCall::BeginPass, tiles.len(), |d| {
            d.begin_pass(frame, tiles)
        })
    }
    fn generate_rays(&mut self) -> Result<(), Self::Error> {
        self.watch(WatchedCall::GenerateRays, 0, |d| d.generate_rays())
    }
    fn traverse(&mut self) -> Result<(), Self::Error> {
        self.inner.traverse()
    }
    fn intersect(&mut self) -> Result<u32, Self::Error> {
        self.inner.intersect()
    }
    fn traverse_intersect(&mut self) -> Result<(), Self::Error> {
        self.inner.traverse_intersect()
    }
    fn shadow(&mut self) -> Result<(), Self::Error> {
        self.inner.shadow()
    }
    fn shade(&mut self) -> Result<(), Self::Error> {
        self.inner.shade()
    }
    fn materials(&mut self) -> Result<(), Self::Error> {
        self.inner.materials()
    }
    fn alive_paths(&mut self) -> Result<u32, Self::Error> {
        self.inner.alive_paths()
    }
    fn save(&mut self) -> Result<(), Self::Error> {
        self.watch(WatchedCall::Save, 0, |d| d.save())
    }
    fn run_bounces(&mut self, bounces: u32, traversal: TraversalMode) -> Result<(), Self::Error> {
        self.watch(WatchedCall::RunBounces, bounces as usize, |d| {
            d.run_bounces(bounces, traversal)
        })
    }
    fn read_tiles(&mut self, out: &mut [TileRecord]) -> Result<(), Self::Error> {
        self.watch(WatchedCall::ReadTiles, out.len(), |d| d.read_tiles(out))
    }
    fn read_film(&mut self, out: &mut [FilmPixel]) -> Result<(), Self::Error> {
        self.watch(WatchedCall::ReadFilm, out.len(), |d| d.read_film(out))
    }
    fn resolve_film(
        &mut self,
        counters: &[u32],
        image: Option<&mut [[f32; 3]]>,
        sums: &mut [TileEstimateSums],
    ) -> Result<bool, Self::Error> {
        self.watch(WatchedCall::ResolveFilm, sums.len(), |d| {
            d.resolve_film(counters, image, sums)
        })
    }
    fn counters(&mut self) -> Result<DeviceCounters, Self::Error> {
        self.watch(WatchedCall::Counters, 0, |d| d.counters())
    }
    fn gbuffer_scaled(&mut self, scale: u32, out: &mut [GBufferTexel]) -> Result<(), Self::Error> {
        self.watch(WatchedCall::GBuffer, out.len(), |d| {
            d.gbuffer_scaled(scale, out)
        })
    }
    fn gather(
        &mut self,
        points: &[CachePoint],
        strat: &Stratification,
        out: &mut [GatherSample],
    ) -> Result<(), Self::Error> {
        self.watch(WatchedCall::Gather, out.len(), |d| {
            d.gather(points, strat, out)
        })
    }
    fn gather_begin(
        &mut self,
        points: &[CachePoint],
        strat: &Stratification,
        host: &mut GatherRounds<'_>,
        first: &mut [FirstRound],
    ) -> Result<(), Self::Error> {
        let items = points.len() * strat.rays() as usize;
        self.watch(WatchedCall::Gather, items, |d| {
            d.gather_begin(points, strat, host, first)
        })
    }
    fn prefers_one_gather(&self) -> bool {
        self.inner.prefers_one_gather()
    }
    fn gather_min_hits(
        &mut self,
        points: &[CachePoint],
        first_index: u32,
        strat: &Stratification,
        rp: &RecordParams,
        out: &mut [f32],
    ) -> Result<(), Self::Error> {
        let items = points.len() * strat.rays() as usize;
        self.watch(WatchedCall::GatherProbe, items, |d| {
            d.gather_min_hits(points, first_index, strat, rp, out)
        })
    }
    fn gather_rounds(
        &mut self,
        points: &[CachePoint],
        owners: &[u32],
        strat: &Stratification,
        host: &mut GatherRounds<'_>,
    ) -> Result<(), Self::Error> {
        let items = points.len() * strat.rays() as usize;
        self.watch(WatchedCall::Gather, items, |d| {
            d.gather_rounds(points, owners, strat, host)
        })
    }
    fn gather_end(
        &mut self,
        rp: &RecordParams,
        host: &mut GatherRounds<'_>,
        out: &mut [CacheRecord],
    ) -> Result<(), Self::Error> {
        self.watch(WatchedCall::GatherRecords, out.len(), |d| {
            d.gather_end(rp, host, out)
        })
    }
    fn upload_cache(&mut self, cache: &IrradianceCache) -> Result<(), Self::Error> {
        self.watch(WatchedCall::UploadCache, 0, |d| d.upload_cache(cache))
    }
    fn uncovered_texels(
        &mut self,
        cache: &IrradianceCache,
        out: &mut [u32],
    ) -> Result<bool, Self::Error> {
        self.watch(WatchedCall::UncoveredTexels, out.len(), |d| {
            d.uncovered_texels(cache, out)
        })
    }
    fn trace(
        &mut self,
        rays: &[Ray],
        hits: &mut [Hit],
        mode: TraversalMode,
    ) -> Result<(), Self::Error> {
        self.watch(WatchedCall::Trace, rays.len(), |d| {
            d.trace(rays, hits, mode)
        })
    }
}
