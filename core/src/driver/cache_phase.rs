//! The hybrid mode's cache phase (PAPER §5.2, ALGORITHMS §9): G-buffer → quadtree placement →
//! gather → records → neighbour clamping → lookup structures → coverage passes → upload.

use alloc::vec;
use alloc::vec::Vec;

use super::{Host, SilentHost};
use crate::device::Device;
use crate::irradiance::{
    build_record_with, clamp_neighbours, coverage_pass, place_points, CachePoint, CacheRecord,
    GBufferTexel, GatherSample, InterpParams, IrradianceCache, LookupKind, PlacementParams,
    RecordParams, Stratification,
};

/// Irradiance-cache parameters of a hybrid render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CacheSettings {
    /// Gather strata per point: `M·N = 32·k` rays (default 8 × 16 = 128).
    pub strata: (u32, u32),
    /// Quadtree placement.
    pub placement: PlacementParams,
    /// Record radius and gradient options.
    pub record: RecordParams,
    /// Interpolation weights and the miss threshold.
    pub interp: InterpParams,
    /// Which lookup structure shading uses.
    pub lookup: LookupKind,
    /// Coverage passes after the first gather (0–2).
    pub coverage_passes: u32,
}

impl Default for CacheSettings {
    fn default() -> Self {
        CacheSettings {
            strata: (8, 16),
            placement: PlacementParams::default(),
            record: RecordParams::default(),
            interp: InterpParams::default(),
            lookup: LookupKind::HashGrid,
            coverage_passes: 2,
        }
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
    /// Records added by the coverage passes.
    pub coverage_points: usize,
    /// Gather rays traced.
    pub gather_rays: u64,
    /// Seconds rendering and reading back the G-buffer (`Device::gbuffer`).
    pub gbuffer_s: f64,
    /// Seconds of the first pass's quadtree placement ([`place_points`]).
    pub placement_s: f64,
    /// Seconds tracing gather rays (every `Device::gather` call: the first pass and the coverage
    /// passes together).
    pub gather_s: f64,
    /// Seconds turning gather samples into records ([`build_record_with`]), clamping neighbours
    /// ([`clamp_neighbours`]) and building the lookup structures ([`IrradianceCache::new`] and
    /// [`IrradianceCache::extend`]), over all passes.
    pub records_s: f64,
    /// Seconds of the coverage passes' CPU placement ([`coverage_pass`]); their gathers count in
    /// `gather_s` and their records in `records_s`.
    pub coverage_s: f64,
    /// Seconds uploading the cache to the device (`Device::upload_cache`).
    pub upload_s: f64,
}

impl CacheReport {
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

/// Gathers `points`, adding the device time to `report.gather_s` and the record building to
/// `report.records_s`.
fn gather_records<D: Device, H: Host + ?Sized>(
    device: &mut D,
    host: &H,
    points: &[CachePoint],
    strat: &Stratification,
    rp: &RecordParams,
    report: &mut CacheReport,
) -> Result<Vec<CacheRecord>, D::Error> {
    let t0 = host.now();
    let rays = strat.rays() as usize;
    let mut samples = vec![GatherSample::default(); points.len() * rays];
    device.gather(points, strat, &mut samples)?;
    let t1 = host.now();
    let records = points
        .iter()
        .zip(samples.chunks_exact(rays))
        .map(|(p, s)| build_record_with(p, strat, s, rp))
        .collect();
    let t2 = host.now();
    report.gather_s += t1 - t0;
    report.records_s += t2 - t1;
    Ok(records)
}

/// Runs the cache phase for a `width`×`height` frame already begun on `device`, and uploads the
/// cache. The frame must have been started with `begin_frame`.
///
/// The report's step times are 0: this is [`build_cache_timed`] with [`SilentHost`]'s clock.
pub fn build_cache<D: Device>(
    device: &mut D,
    width: u32,
    height: u32,
    seed: u32,
    s: &CacheSettings,
) -> Result<(IrradianceCache, CacheReport), D::Error> {
    build_cache_timed(device, width, height, seed, s, &SilentHost)
}

/// [`build_cache`], timing each step with `host`'s clock (see [`CacheReport`]'s `*_s` fields).
pub fn build_cache_timed<D: Device, H: Host + ?Sized>(
    device: &mut D,
    width: u32,
    height: u32,
    seed: u32,
    s: &CacheSettings,
    host: &H,
) -> Result<(IrradianceCache, CacheReport), D::Error> {
    let mut report = CacheReport::default();
    let t0 = host.now();
    let mut gbuf = vec![GBufferTexel::MISS; (width * height) as usize];
    device.gbuffer(&mut gbuf)?;
    let t1 = host.now();
    report.gbuffer_s = t1 - t0;
    // Stratification::new refuses counts that are not whole warps; fall back to 8 × 16.
    let strat = Stratification::new(s.strata.0, s.strata.1)
        .unwrap_or_else(|| Stratification::new(8, 16).expect("8 x 16 = 128 rays is valid"));
    let points = place_points(&gbuf, width, height, &s.placement, seed);
    report.placement_s = host.now() - t1;
    let mut records = gather_records(device, host, &points, &strat, &s.record, &mut report)?;
    let t0 = host.now();
    clamp_neighbours(&mut records);
    let mut cache = IrradianceCache::new(records, s.interp);
    cache.kind = s.lookup;
    report.records_s += host.now() - t0;
    report.points = points.len();
    report.gather_rays = points.len() as u64 * strat.rays() as u64;
    for _ in 0..s.coverage_passes.min(2) {
        let t0 = host.now();
        let extra = coverage_pass(&cache, &gbuf, width, height, &s.placement);
        report.coverage_s += host.now() - t0;
        if extra.is_empty() {
            break;
        }
        let more = gather_records(device, host, &extra, &strat, &s.record, &mut report)?;
        let t0 = host.now();
        cache.extend(&more);
        report.records_s += host.now() - t0;
        report.coverage_points += extra.len();
        report.gather_rays += extra.len() as u64 * strat.rays() as u64;
    }
    report.points = cache.records.len();
    let t0 = host.now();
    device.upload_cache(&cache)?;
    report.upload_s = host.now() - t0;
    Ok((cache, report))
}
