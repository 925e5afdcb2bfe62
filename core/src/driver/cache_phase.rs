//! The hybrid mode's cache phase (PAPER §5.2, ALGORITHMS §9): G-buffer → edge map and quadtree
//! placement → merged gather (round 0, then more rounds where a gather's own error estimate asks
//! for them, merged where they are traced) → records → neighbour clamping → lookup structures →
//! coverage passes (their records clamped with the others) → upload. With
//! [`RefineSchedule::Balanced`] (the default) the phase gathers one round a record and hands the
//! driver what it needs to refine the cache once the film has two samples per pixel
//! ([`super::cache_refine`]).

use alloc::vec;
use alloc::vec::Vec;

use super::cache_refine::{Refinable, RefineSchedule};
use super::{Host, SilentHost};
use crate::device::{Device, TraversalMode};
use crate::geometry::{Hit, Ray};
use crate::integrator::cache_stages::direct_probe;
use crate::irradiance::{
    clamp_neighbours_with, coverage_pass_from_mask, coverage_pass_with, coverage_stand_in,
    place_points_with, probe_radius, CachePoint, CacheRecord, EdgeMap, FirstRound, GBufferGrid,
    GBufferTexel, GatherRounds, HashGrid, InterpParams, IrradianceCache, LookupKind,
    PlacementParams, RadiusEstimate, RecordParams, RefineParams, Stratification,
};
use crate::parallel::{concat_jobs, Join, Serial};
use crate::scene::lights::luminance;
use crate::scene::PreparedScene;

/// Whether the cache phase predicts its first coverage pass (`CacheSettings::coverage_probe`).
///
/// A record's radius comes from its first round's first-hit distances alone wherever the
/// gradient limit does not cut it. So a first-hit probe of the placement's gather rays
/// ([`Device::gather_min_hits`]) gives the first records' radii before they are gathered, the
/// coverage test on stand-ins with those radii finds the first coverage pass's points, and the
/// placement's and the pass's points are gathered together: one gather instead of two. A
/// further pass (`coverage_passes` 2) tests the gathered records, as without the probe.
///
/// Where the gradient limit (or, refining upfront, merged rounds) makes a gathered radius
/// smaller than its probe's, the texels only the larger radius reached stay uncovered; lookups
/// there fall back to path tracing (`cache_misses`), as they do wherever a coverage pass leaves
/// a hole. [`CacheReport::probe_shrunk`] counts those records: none of cornell-teapot's 6,037
/// at 512×384, and of conference's 10,504; 3 of the built-in scene's 352 at 96×72. With radii by
/// [`RadiusEstimate::HarmonicMean`], or off, every coverage pass tests gathered records.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CoverageProbe {
    /// Where the device's gathers are latency-bound ([`Device::prefers_one_gather`]): GPUs.
    #[default]
    Auto,
    /// Always (where the radius estimate allows).
    On,
    /// Never.
    Off,
}

impl CoverageProbe {
    /// Whether to probe on `device`.
    pub fn applies<D: Device + ?Sized>(self, device: &D) -> bool {
        match self {
            CoverageProbe::Auto => device.prefers_one_gather(),
            CoverageProbe::On => true,
            CoverageProbe::Off => false,
        }
    }
}

/// Irradiance-cache parameters of a hybrid render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CacheSettings {
    /// Gather strata per point: `M·N = 32·k` rays (default 8 × 16 = 128).
    pub strata: (u32, u32),
    /// Frame pixels a G-buffer texel along each axis for placement and the coverage passes
    /// ([`GBufferGrid`]): 1 = every pixel, 0 = [`GBufferGrid::auto`] (the default: full
    /// resolution up to 512×384, coarser above, so a 1024×768 frame places on 512×384 texels).
    pub gbuffer_scale: u32,
    /// Quadtree placement.
    pub placement: PlacementParams,
    /// Record radius and gradient options.
    pub record: RecordParams,
    /// Interpolation weights and the miss threshold.
    pub interp: InterpParams,
    /// Which lookup structure host-side shading (the CPU backend) uses; GPU devices walk the
    /// hashed grid whatever this says. Default: the grid. The octree answers the same and costs
    /// the CPU's passes ≈ 20 % less on cornell-teapot (BENCHMARKS §6, session 11), so the CLI
    /// picks it for the CPU backend.
    pub lookup: LookupKind,
    /// Coverage passes after the first gather (0–2; default 1, with
    /// [`PlacementParams::coverage_block_px`]'s 2×2 blocks).
    pub coverage_passes: u32,
    /// Whether the first coverage pass is predicted before anything is gathered
    /// ([`CoverageProbe`]; default: where the device says it pays).
    pub coverage_probe: CoverageProbe,
    /// More gather rounds where a record's own error estimate asks for them.
    pub refine: RefineParams,
    /// When those rounds are decided: in the cache phase against `refine.tolerance`, or by the
    /// render once the film's error can be weighed against the cache's (the default).
    pub refine_schedule: RefineSchedule,
}

impl Default for CacheSettings {
    fn default() -> Self {
        CacheSettings {
            strata: (8, 16),
            gbuffer_scale: 0,
            placement: PlacementParams::default(),
            record: RecordParams::default(),
            interp: InterpParams::default(),
            lookup: LookupKind::HashGrid,
            coverage_passes: 1,
            coverage_probe: CoverageProbe::Auto,
            refine: RefineParams::default(),
            refine_schedule: RefineSchedule::default(),
        }
    }
}

impl CacheSettings {
    /// The G-buffer grid of a `width`×`height` frame these settings place on.
    pub fn gbuffer_grid(&self, width: u32, height: u32) -> GBufferGrid {
        match self.gbuffer_scale {
            0 => GBufferGrid::auto(width, height),
            s => GBufferGrid::new(width, height, s),
        }
    }

    /// Whether extra gather rounds can happen at all (`refine` allows more than one).
    pub fn refines(&self) -> bool {
        self.refine.max_rounds > 1 && self.refine.tolerance > 0.0
    }
}

/// What the cache phase built, and where its time went.
///
/// The `*_s` fields are seconds measured with the host clock ([`Host::now`]) passed to
/// [`build_cache_timed`]; they are disjoint, so their sum is at most the whole phase (the rest
/// is bookkeeping between the steps). [`build_cache`] has no clock and leaves them 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CacheReport {
    /// Records in the cache.
    pub points: usize,
    /// Frame pixels a G-buffer texel along each axis, as placed ([`GBufferGrid::scale`]: the
    /// settings' scale, or the one `auto` chose; 0 where no phase ran).
    pub gbuffer_scale: u32,
    /// Records added by the coverage passes.
    pub coverage_points: usize,
    /// Records whose gathered radius came out smaller than the first-hit probe had predicted
    /// ([`CoverageProbe`]; the gradient limit or merged rounds cut it), so that the predicted
    /// coverage pass may have left holes near them; 0 without the probe.
    pub probe_shrunk: usize,
    /// Whether the final neighbour clamping and hash grid were built over the probes' stand-ins
    /// beside the gather (every gathered radius was its prediction), not after it.
    pub clamped_beside: bool,
    /// Rays traced for the cache: every gather round, and the direct-light probes that weigh
    /// the first round's noise where the phase refines itself ([`RefineSchedule::Upfront`]; a
    /// balanced refinement traces them when it refines, [`Refinable::refine`]).
    pub gather_rays: u64,
    /// Of `gather_rays`, the first-hit probes' ([`CoverageProbe`]): traced once, not a
    /// round's cost.
    pub probe_rays: u64,
    /// Points gathered in more than one round ([`RefineParams`]).
    pub refined_points: usize,
    /// Σ over the refinement's points of the squared weighed first-round error estimate.
    pub error_first_sq: f64,
    /// The same after the extra rounds (`se²/k`).
    pub error_final_sq: f64,
    /// Points in those sums (0 with refinement off).
    pub error_points: usize,
    /// Seconds rendering and reading back the G-buffer (`Device::gbuffer`).
    pub gbuffer_s: f64,
    /// Seconds of the edge map and the first pass's quadtree placement
    /// ([`crate::irradiance::place_points_with`]).
    pub placement_s: f64,
    /// Seconds tracing and merging gather rounds (`Device::gather_begin` and `gather_rounds`,
    /// the direct-light probes between them; the first pass and the coverage passes together).
    pub gather_s: f64,
    /// Seconds turning the merged gathers into records ([`Device::gather_end`], on the device
    /// or the host), clamping neighbours ([`clamp_neighbours_with`]) and building the lookup
    /// structures ([`IrradianceCache::for_kind`] and [`IrradianceCache::extend_with`]), over all
    /// passes.
    pub records_s: f64,
    /// Seconds of the coverage passes' tests and placement ([`coverage_pass_with`], on the
    /// placement's edge map), with the first-hit probe that predicts the first pass
    /// ([`CoverageProbe`]) and its stand-in records; their gathers count in
    /// `gather_s` and their records in `records_s`.
    pub coverage_s: f64,
    /// Seconds uploading the cache to the device (`Device::upload_cache`).
    pub upload_s: f64,
}

impl CacheReport {
    /// RMS weighed relative error of the records' irradiance after their first round and after
    /// refinement (estimates; `None` with refinement off).
    pub fn record_error(&self) -> Option<(f64, f64)> {
        (self.error_points > 0).then(|| {
            let n = self.error_points as f64;
            (
                libm::sqrt(self.error_first_sq / n),
                libm::sqrt(self.error_final_sq / n),
            )
        })
    }

    /// The sum of the sub-step times (at most the whole phase's time).
    pub fn steps_s(&self) -> f64 {
        self.gbuffer_s
            + self.placement_s
            + self.gather_s
            + self.records_s
            + self.coverage_s
            + self.upload_s
    }
}

/// Gather rays per merged-gather batch at most (4 Mi rays: enough paths to fill a large GPU;
/// a device keeps 64 MiB of per-ray sums for them).
pub(super) const GATHER_BATCH_SAMPLES: usize = 1 << 22;

/// Light samples per point of the direct-light probe that weighs a record's noise.
pub const DIRECT_PROBE_SAMPLES: u32 = 8;

/// The direct-light probe rays of `points`: [`DIRECT_PROBE_SAMPLES`] light samples each
/// ([`direct_probe`]), and beside each ray its point's index and the luminance it brings where
/// nothing blocks it. Built in pieces of points through `join`: the same rays in the same order
/// whatever the thread count.
pub fn direct_probe_rays_with(
    scene: &PreparedScene,
    seed: u32,
    points: &[CachePoint],
    join: &dyn Join,
) -> (Vec<Ray>, Vec<(u32, f32)>) {
    const PIECE: usize = 256;
    let piece = |c: usize| -> Vec<(Ray, (u32, f32))> {
        let lo = c * PIECE;
        let mut out = Vec::with_capacity(PIECE * DIRECT_PROBE_SAMPLES as usize);
        for (i, p) in points.iter().enumerate().skip(lo).take(PIECE) {
            for k in 0..DIRECT_PROBE_SAMPLES {
                if let Some((ray, e)) = direct_probe(scene, seed, p, i as u32, k) {
                    out.push((ray, (i as u32, luminance(e))));
                }
            }
        }
        out
    };
    concat_jobs(join, points.len().div_ceil(PIECE), &piece)
        .into_iter()
        .unzip()
}

/// Luminance of the direct irradiance at each of `points`, from [`DIRECT_PROBE_SAMPLES`] light
/// samples each ([`direct_probe_rays_with`]) traced through the device; also the number of rays.
pub(super) fn direct_luminance<D: Device>(
    device: &mut D,
    scene: &PreparedScene,
    seed: u32,
    points: &[CachePoint],
    join: &dyn Join,
) -> Result<(Vec<f32>, u64), D::Error> {
    let (rays, gains) = direct_probe_rays_with(scene, seed, points, join);
    let mut hits = vec![Hit::MISS; rays.len()];
    if !rays.is_empty() {
        device.trace(&rays, &mut hits, TraversalMode::Merged)?;
    }
    let mut out = vec![0.0f32; points.len()];
    for (h, &(i, y)) in hits.iter().zip(&gains) {
        if !h.is_hit() {
            out[i as usize] += y;
        }
    }
    for y in &mut out {
        *y /= DIRECT_PROBE_SAMPLES as f32;
    }
    Ok((out, rays.len() as u64))
}

/// What [`gather_records`] needs besides the points.
struct GatherJob<'a> {
    scene: &'a PreparedScene,
    seed: u32,
    strat: &'a Stratification,
    settings: &'a CacheSettings,
}

/// Σ se² and Σ se²/k over the finite weighed errors `se` with `rounds(i)` rounds each, and
/// their count: the records' squared error before and after their extra rounds.
pub(super) fn weighed_error_sums(se: &[f32], rounds: impl Fn(usize) -> u32) -> (f64, f64, usize) {
    let (mut first, mut last, mut count) = (0.0f64, 0.0f64, 0usize);
    for (i, &e) in se.iter().enumerate() {
        if e.is_finite() {
            let e2 = (e as f64) * (e as f64);
            first += e2;
            last += e2 / rounds(i) as f64;
            count += 1;
        }
    }
    (first, last, count)
}

/// What a balanced refinement needs of each record, in record order: its point (first-round
/// stream) and its first round's statistics (the direct-light probes that weigh them wait
/// until a refinement is decided: [`Refinable::refine`]).
#[derive(Default)]
struct Deferred {
    points: Vec<CachePoint>,
    first: Vec<FirstRound>,
}

/// Gathers `points` (their random streams numbered from `*next_stream`) and builds their
/// records, through the device's merged gather ([`Device::gather_begin`], `gather_rounds`,
/// `gather_end`): round 0 everywhere, then, in one call, the extra rounds
/// [`RefineParams::allocate`] gives each batch from its points' weighed first-round errors
/// ([`FirstRound::weighed_error`], from the points' direct-light probes). With `deferred` the
/// first round is all: the points and their first-round statistics are appended there for the
/// driver's balanced refinement, and no probe is traced. Adds the rounds (and the probes) to
/// `report.gather_s`, the record building to `report.records_s`.
fn gather_records<D: Device, H: Host + ?Sized>(
    device: &mut D,
    host: &H,
    points: &[CachePoint],
    job: &GatherJob<'_>,
    next_stream: &mut u32,
    report: &mut CacheReport,
    mut deferred: Option<&mut Deferred>,
) -> Result<Vec<CacheRecord>, D::Error> {
    let (strat, s) = (job.strat, job.settings);
    let rays = strat.rays() as usize;
    let batch = (GATHER_BATCH_SAMPLES / rays).max(1);
    let max_rounds = s.refine.max_rounds.max(1);
    let mut records = Vec::with_capacity(points.len());
    let mut merged = GatherRounds::new(host.join());
    for chunk in points.chunks(batch) {
        let t0 = host.now();
        // Point i of the chunk draws streams base + i·max_rounds + round.
        let base = *next_stream;
        *next_stream = base.wrapping_add((chunk.len() as u32).wrapping_mul(max_rounds));
        let stream = |i: usize, round: u32| base.wrapping_add(i as u32 * max_rounds + round);
        let first: Vec<CachePoint> = chunk
            .iter()
            .enumerate()
            .map(|(i, p)| p.with_gather_stream(stream(i, 0)))
            .collect();
        // The first round's statistics only where they decide further rounds.
        let refine = s.refines();
        let mut stats = vec![FirstRound::default(); if refine { chunk.len() } else { 0 }];
        device.gather_begin(&first, strat, &mut merged, &mut stats)?;
        report.gather_rays += (chunk.len() * rays) as u64;
        // Further rounds where the first one's own error estimate asks for them.
        let need: Vec<u32> = if let (true, Some(d)) = (refine, deferred.as_deref_mut()) {
            d.points.extend_from_slice(&first);
            d.first.extend_from_slice(&stats);
            vec![1; chunk.len()]
        } else if refine {
            let (direct, probe_rays) =
                direct_luminance(device, job.scene, job.seed, &first, host.join())?;
            report.gather_rays += probe_rays;
            let se: Vec<f32> = stats
                .iter()
                .zip(&direct)
                .map(|(f, &y)| f.weighed_error(y))
                .collect();
            let need = s.refine.allocate(&se);
            let (first, last, count) = weighed_error_sums(&se, |i| need[i]);
            report.error_first_sq += first;
            report.error_final_sq += last;
            report.error_points += count;
            need
        } else {
            vec![1; chunk.len()]
        };
        report.refined_points += need.iter().filter(|&&k| k > 1).count();
        // Every extra round in one call, a point's rounds consecutive and in round order.
        let (owners, pts): (Vec<u32>, Vec<CachePoint>) = need
            .iter()
            .enumerate()
            .flat_map(|(i, &k)| {
                (1..k).map(move |round| (i as u32, chunk[i].with_gather_stream(stream(i, round))))
            })
            .unzip();
        if !owners.is_empty() {
            device.gather_rounds(&pts, &owners, strat, &mut merged)?;
            report.gather_rays += (pts.len() * rays) as u64;
        }
        let t1 = host.now();
        let start = records.len();
        records.resize(start + chunk.len(), CacheRecord::default());
        device.gather_end(&s.record, &mut merged, &mut records[start..])?;
        let t2 = host.now();
        report.gather_s += t1 - t0;
        report.records_s += t2 - t1;
    }
    Ok(records)
}

/// What [`predict_coverage`] found: each point's smallest elevated first-round distance
/// ([`Device::gather_min_hits`]) and the first coverage pass's points.
type PredictedPass = (Vec<f32>, Vec<CachePoint>);

/// The first-hit probe of `points`, which sit at `at..` of the list [`gather_records`] will
/// gather: each point's rays are the ones that call traces first for it (its chunk of
/// [`GATHER_BATCH_SAMPLES`] rays, its index in the chunk's device call, its round-0 stream
/// `index·max_rounds`). Adds the probe rays to `report.gather_rays`.
fn probe_min_hits<D: Device>(
    device: &mut D,
    points: &[CachePoint],
    at: usize,
    job: &GatherJob<'_>,
    report: &mut CacheReport,
) -> Result<Vec<f32>, D::Error> {
    let (strat, s) = (job.strat, job.settings);
    let rays = strat.rays() as usize;
    let batch = (GATHER_BATCH_SAMPLES / rays).max(1);
    let max_rounds = s.refine.max_rounds.max(1);
    let mut min_hits = vec![f32::INFINITY; points.len()];
    let mut done = 0;
    while done < points.len() {
        let g = at + done;
        // Up to the end of `g`'s chunk.
        let n = (batch - g % batch).min(points.len() - done);
        let first: Vec<CachePoint> = points[done..done + n]
            .iter()
            .enumerate()
            .map(|(i, p)| p.with_gather_stream(((g + i) as u32).wrapping_mul(max_rounds)))
            .collect();
        device.gather_min_hits(
            &first,
            (g % batch) as u32,
            strat,
            &s.record,
            &mut min_hits[done..done + n],
        )?;
        report.gather_rays += (n * rays) as u64;
        report.probe_rays += (n * rays) as u64;
        done += n;
    }
    Ok(min_hits)
}

/// Stand-in records of `points` for their smallest first-round distances `min_hits`
/// ([`coverage_stand_in`]); `None` where the radius estimate cannot be predicted.
fn stand_ins(
    points: &[CachePoint],
    min_hits: &[f32],
    rp: &RecordParams,
) -> Option<Vec<CacheRecord>> {
    let mut out = Vec::with_capacity(points.len());
    for (p, &r) in points.iter().zip(min_hits) {
        out.push(coverage_stand_in(p, r, rp)?);
    }
    Some(out)
}

/// The first coverage pass, predicted before `points` are gathered
/// ([`CoverageProbe`]): their first rounds' first-hit distances ([`probe_min_hits`]) give each
/// a stand-in record with the radius its gather will give it wherever the gradient limit does
/// not cut it ([`coverage_stand_in`]); the stand-ins are clamped as records are and the coverage
/// test runs on them (on the device where it can). Returns the distances and the pass's points;
/// `None` where the settings' radius estimate cannot be predicted.
#[allow(clippy::too_many_arguments)]
fn predict_coverage<D: Device, H: Host + ?Sized>(
    device: &mut D,
    host: &H,
    points: &[CachePoint],
    job: &GatherJob<'_>,
    gbuf: &[GBufferTexel],
    edges: &EdgeMap,
    mask: &mut [u32],
    report: &mut CacheReport,
) -> Result<Option<PredictedPass>, D::Error> {
    let s = job.settings;
    if s.record.estimate != RadiusEstimate::MinDistance {
        return Ok(None);
    }
    let min_hits = probe_min_hits(device, points, 0, job, report)?;
    let Some(records) = stand_ins(points, &min_hits, &s.record) else {
        return Ok(None);
    };
    let cache = clamped_cache(records, s, host);
    let extra = coverage_points(device, host, &cache, gbuf, edges, mask, s)?;
    Ok(Some((min_hits, extra)))
}

/// `records` clamped against each other ([`clamp_neighbours_with`]) in a cache with the
/// structures `s.lookup` needs.
fn clamped_cache<H: Host + ?Sized>(
    mut records: Vec<CacheRecord>,
    s: &CacheSettings,
    host: &H,
) -> IrradianceCache {
    clamp_neighbours_with(&mut records, host.join());
    IrradianceCache::for_kind(records, s.interp, s.lookup, host.join())
}

/// A coverage pass's points for `cache`: the device's own verdicts where it has them (a GPU
/// tests every texel at once, `mask` receiving them), else the host's test.
#[allow(clippy::too_many_arguments)]
fn coverage_points<D: Device, H: Host + ?Sized>(
    device: &mut D,
    host: &H,
    cache: &IrradianceCache,
    gbuf: &[GBufferTexel],
    edges: &EdgeMap,
    mask: &mut [u32],
    s: &CacheSettings,
) -> Result<Vec<CachePoint>, D::Error> {
    Ok(if device.uncovered_texels(cache, mask)? {
        coverage_pass_from_mask(mask, gbuf, edges, &s.placement, host.join())
    } else {
        coverage_pass_with(cache, gbuf, edges, &s.placement, host.join())
    })
}

/// Gathers `points` ([`gather_records`]) and clamps their records, building the lookup
/// structures. With `predicted` (every point's smallest elevated first-round distance, from the
/// probes) and the hash grid to look up through, the points' stand-ins
/// ([`coverage_stand_in`]) are made, clamped and gridded on another thread while the device
/// gathers ([`Join::beside`]), and their radii and grid are used wherever every gathered radius
/// is its stand-in's, bit for bit (the clamped radii and the grid depend on positions and radii
/// alone); elsewhere the records are clamped after the gather, as without the prediction.
#[allow(clippy::too_many_arguments)]
fn gather_and_clamp<D: Device, H: Host + ?Sized>(
    device: &mut D,
    host: &H,
    points: &[CachePoint],
    predicted: Option<Vec<f32>>,
    job: &GatherJob<'_>,
    next_stream: &mut u32,
    report: &mut CacheReport,
    deferred: Option<&mut Deferred>,
) -> Result<IrradianceCache, D::Error> {
    let s = job.settings;
    // The records whose gathered radius came out below the prediction.
    let shrunk = |records: &[CacheRecord], radii: &[f32]| {
        records
            .iter()
            .zip(radii)
            .filter(|(r, &p)| r.radius() < p)
            .count()
    };
    let Some(min_hits) = predicted
        .as_deref()
        .filter(|_| s.lookup == LookupKind::HashGrid)
    else {
        let records = gather_records(device, host, points, job, next_stream, report, deferred)?;
        let t0 = host.now();
        if let Some(m) = &predicted {
            let radii: Vec<f32> = points
                .iter()
                .zip(m)
                .map(|(p, &r)| probe_radius(p, r, &s.record).unwrap_or(f32::INFINITY))
                .collect();
            report.probe_shrunk = shrunk(&records, &radii);
        }
        let cache = clamped_cache(records, s, host);
        report.records_s += host.now() - t0;
        return Ok(cache);
    };
    // Beside the gather, on one thread (spread over all of them, it would slow the calling
    // thread's recording and submitting of the gather): the stand-ins' radii before and after
    // clamping, and their grid.
    let kappa = s.interp.kappa;
    let mut beside: Option<(Vec<f32>, Vec<CacheRecord>, HashGrid)> = None;
    let mut gathered = None;
    let mut deferred = deferred;
    host.join().beside(
        &mut || {
            if let Some(mut recs) = stand_ins(points, min_hits, &s.record) {
                let radii = recs.iter().map(|r| r.radius()).collect();
                clamp_neighbours_with(&mut recs, &Serial);
                let grid = HashGrid::build(&recs, kappa);
                beside = Some((radii, recs, grid));
            }
        },
        &mut || {
            gathered = Some(gather_records(
                device,
                host,
                points,
                job,
                next_stream,
                report,
                deferred.as_deref_mut(),
            ));
        },
    );
    let mut records = gathered.expect("beside runs both")?;
    let t0 = host.now();
    let mut prebuilt = None;
    if let Some((radii, clamped, grid)) = beside {
        report.probe_shrunk = shrunk(&records, &radii);
        let exact = records
            .iter()
            .zip(&radii)
            .all(|(r, &p)| r.radius().to_bits() == p.to_bits());
        if exact {
            for (r, c) in records.iter_mut().zip(&clamped) {
                r.position[3] = c.position[3];
            }
            prebuilt = Some(grid);
        }
    }
    report.clamped_beside = prebuilt.is_some();
    let cache = match prebuilt {
        Some(grid) => IrradianceCache::with_grid(records, grid, s.interp),
        None => clamped_cache(records, s, host),
    };
    report.records_s += host.now() - t0;
    Ok(cache)
}

/// Runs the cache phase for a `width`×`height` frame already begun on `device`, and uploads the
/// cache. The frame must have been started with `begin_frame`.
///
/// This builds the whole cache at once: with no film to weigh the cache against, a
/// [`RefineSchedule::Balanced`] setting refines upfront as [`RefineSchedule::Upfront`] does
/// (the driver's renders use [`build_cache_staged`]). The report's step times are 0: this is
/// [`build_cache_timed`] with [`SilentHost`]'s clock.
pub fn build_cache<D: Device>(
    device: &mut D,
    scene: &PreparedScene,
    width: u32,
    height: u32,
    seed: u32,
    s: &CacheSettings,
) -> Result<(IrradianceCache, CacheReport), D::Error> {
    build_cache_timed(device, scene, width, height, seed, s, &SilentHost)
}

/// [`build_cache`], timing each step with `host`'s clock (see [`CacheReport`]'s `*_s` fields).
pub fn build_cache_timed<D: Device, H: Host + ?Sized>(
    device: &mut D,
    scene: &PreparedScene,
    width: u32,
    height: u32,
    seed: u32,
    s: &CacheSettings,
    host: &H,
) -> Result<(IrradianceCache, CacheReport), D::Error> {
    build_cache_phase(device, scene, width, height, seed, s, host, None)
}

/// The cache phase of a render: [`build_cache_timed`], except that with
/// [`RefineSchedule::Balanced`] (and refinement on) it gathers one round a record and returns,
/// beside the cache, the [`Refinable`] state the driver refines it with once the film can be
/// weighed against it ([`super::cache_refine`]); `None` where the cache is final.
pub fn build_cache_staged<D: Device, H: Host + ?Sized>(
    device: &mut D,
    scene: &PreparedScene,
    width: u32,
    height: u32,
    seed: u32,
    s: &CacheSettings,
    host: &H,
) -> Result<(IrradianceCache, CacheReport, Option<Refinable>), D::Error> {
    if s.refine_schedule == RefineSchedule::Upfront || !s.refines() {
        let (cache, report) = build_cache_timed(device, scene, width, height, seed, s, host)?;
        return Ok((cache, report, None));
    }
    let rays0 = device.counters()?.rays;
    let mut deferred = Deferred::default();
    let (cache, report) = build_cache_phase(
        device,
        scene,
        width,
        height,
        seed,
        s,
        host,
        Some(&mut deferred),
    )?;
    let rays_after = device.counters()?.rays;
    let strat = gather_stratification(s);
    // A round of the cache costs its gathers' rays, not the probes' (traced once).
    let refinable = Refinable::new(
        rays_after
            .saturating_sub(rays0)
            .saturating_sub(report.probe_rays),
        rays_after,
        deferred.points,
        deferred.first,
        seed,
        strat,
        s.record,
        s.refine,
    );
    Ok((cache, report, Some(refinable)))
}

/// The settings' stratification (8 × 16 where theirs is not whole warps, which
/// [`Stratification::new`] refuses).
fn gather_stratification(s: &CacheSettings) -> Stratification {
    Stratification::new(s.strata.0, s.strata.1)
        .unwrap_or_else(|| Stratification::new(8, 16).expect("8 x 16 = 128 rays is valid"))
}

/// The steps of the cache phase, `deferred` collecting each record's point and first-round
/// error instead of refining (see [`gather_records`]).
#[allow(clippy::too_many_arguments)]
fn build_cache_phase<D: Device, H: Host + ?Sized>(
    device: &mut D,
    scene: &PreparedScene,
    width: u32,
    height: u32,
    seed: u32,
    s: &CacheSettings,
    host: &H,
    mut deferred: Option<&mut Deferred>,
) -> Result<(IrradianceCache, CacheReport), D::Error> {
    let mut report = CacheReport::default();
    let t0 = host.now();
    let grid = s.gbuffer_grid(width, height);
    report.gbuffer_scale = grid.scale;
    let mut gbuf = vec![GBufferTexel::MISS; grid.texels()];
    device.gbuffer_scaled(grid.scale, &mut gbuf)?;
    let t1 = host.now();
    report.gbuffer_s = t1 - t0;
    let strat = gather_stratification(s);
    // One edge map for the placement and the coverage passes.
    let edges = s
        .placement
        .edge_map_with(&gbuf, grid.width(), grid.height(), host.join());
    let points = place_points_with(&gbuf, &edges, &s.placement, seed);
    report.placement_s = host.now() - t1;
    let job = GatherJob {
        scene,
        seed,
        strat: &strat,
        settings: s,
    };
    let mut mask = vec![0u32; gbuf.len().div_ceil(32)];
    let mut passes = s.coverage_passes.min(2);
    // The first coverage pass predicted from a first-hit probe: its points are gathered with
    // the placement's, and, probed too, give every stand-in the final clamping and grid are
    // built from beside the gather.
    let mut points = points;
    let mut predicted = None;
    if passes > 0 && s.coverage_probe.applies(device) && !points.is_empty() {
        let t0 = host.now();
        if let Some((mut min_hits, extra)) = predict_coverage(
            device,
            host,
            &points,
            &job,
            &gbuf,
            &edges,
            &mut mask,
            &mut report,
        )? {
            report.coverage_points += extra.len();
            min_hits.extend(probe_min_hits(
                device,
                &extra,
                points.len(),
                &job,
                &mut report,
            )?);
            points.extend_from_slice(&extra);
            predicted = Some(min_hits);
            passes -= 1;
        }
        report.coverage_s += host.now() - t0;
    }
    let mut next_stream = 0u32;
    let mut cache = gather_and_clamp(
        device,
        host,
        &points,
        predicted,
        &job,
        &mut next_stream,
        &mut report,
        deferred.as_deref_mut(),
    )?;
    report.points = points.len();
    for _ in 0..passes {
        let t0 = host.now();
        let extra = coverage_points(device, host, &cache, &gbuf, &edges, &mut mask, s)?;
        report.coverage_s += host.now() - t0;
        if extra.is_empty() {
            break;
        }
        let more = gather_records(
            device,
            host,
            &extra,
            &job,
            &mut next_stream,
            &mut report,
            deferred.as_deref_mut(),
        )?;
        let t0 = host.now();
        cache.extend_clamped_with(&more, host.join());
        report.records_s += host.now() - t0;
        report.coverage_points += extra.len();
    }
    report.points = cache.records.len();
    let t0 = host.now();
    device.upload_cache(&cache)?;
    report.upload_s = host.now() - t0;
    Ok((cache, report))
}
