//! The hybrid mode's cache phase (PAPER §5.2, ALGORITHMS §9): G-buffer → quadtree placement →
//! gather → records → neighbour clamping → lookup structures → coverage passes → upload.

use alloc::vec;
use alloc::vec::Vec;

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

/// What the cache phase built.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CacheReport {
    /// Records in the cache.
    pub points: usize,
    /// Records added by the coverage passes.
    pub coverage_points: usize,
    /// Gather rays traced.
    pub gather_rays: u64,
}

fn gather_records<D: Device>(
    device: &mut D,
    points: &[CachePoint],
    strat: &Stratification,
    rp: &RecordParams,
) -> Result<Vec<CacheRecord>, D::Error> {
    let rays = strat.rays() as usize;
    let mut samples = vec![GatherSample::default(); points.len() * rays];
    device.gather(points, strat, &mut samples)?;
    Ok(points
        .iter()
        .zip(samples.chunks_exact(rays))
        .map(|(p, s)| build_record_with(p, strat, s, rp))
        .collect())
}

/// Runs the cache phase for a `width`×`height` frame already begun on `device`, and uploads the
/// cache. The frame must have been started with `begin_frame`.
pub fn build_cache<D: Device>(
    device: &mut D,
    width: u32,
    height: u32,
    seed: u32,
    s: &CacheSettings,
) -> Result<(IrradianceCache, CacheReport), D::Error> {
    let mut gbuf = vec![GBufferTexel::MISS; (width * height) as usize];
    device.gbuffer(&mut gbuf)?;
    // Stratification::new refuses counts that are not whole warps; fall back to 8 × 16.
    let strat = Stratification::new(s.strata.0, s.strata.1)
        .unwrap_or_else(|| Stratification::new(8, 16).expect("8 x 16 = 128 rays is valid"));
    let points = place_points(&gbuf, width, height, &s.placement, seed);
    let mut records = gather_records(device, &points, &strat, &s.record)?;
    clamp_neighbours(&mut records);
    let mut cache = IrradianceCache::new(records, s.interp);
    cache.kind = s.lookup;
    let mut report = CacheReport {
        points: points.len(),
        coverage_points: 0,
        gather_rays: points.len() as u64 * strat.rays() as u64,
    };
    for _ in 0..s.coverage_passes.min(2) {
        let extra = coverage_pass(&cache, &gbuf, width, height, &s.placement);
        if extra.is_empty() {
            break;
        }
        let more = gather_records(device, &extra, &strat, &s.record)?;
        cache.extend(&more);
        report.coverage_points += extra.len();
        report.gather_rays += extra.len() as u64 * strat.rays() as u64;
    }
    report.points = cache.records.len();
    device.upload_cache(&cache)?;
    Ok((cache, report))
}
