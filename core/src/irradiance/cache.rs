//! The cache as the renderer holds it: records plus both lookup structures, and the coverage
//! pass (after Frolov, Vostryakov, Kharlamov & Galaktionov 2013, *Implementing irradiance cache
//! in a GPU realistic renderer*, which inserts records predictively in large batches).

use alloc::vec::Vec;

use glam::Vec3;

use super::gbuffer::{GBufferTexel, EDGE_NONE};
use super::hash_grid::HashGrid;
use super::interpolate::{BruteForce, CacheLookup, InterpParams};
use super::octree::Octree;
use super::placement::{CachePoint, PlacementParams, POINT_COVERAGE};
use super::record::CacheRecord;

/// Which structure [`IrradianceCache::lookup`] uses. All three give identical results.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LookupKind {
    /// Every record (reference and tests).
    BruteForce,
    /// The paper's multiple-reference octree.
    Octree,
    /// The hashed multi-level grid (ALGORITHMS' recommendation).
    #[default]
    HashGrid,
}

/// Records, both lookup structures over them, and the interpolation parameters they were built
/// for (the structures depend on `params.kappa`: rebuild with [`IrradianceCache::new`] when it
/// changes).
#[derive(Clone, Debug)]
pub struct IrradianceCache {
    /// The records (after [`super::clamp_neighbours`]).
    pub records: Vec<CacheRecord>,
    /// The multiple-reference octree.
    pub octree: Octree,
    /// The hashed grid.
    pub grid: HashGrid,
    /// Interpolation parameters.
    pub params: InterpParams,
    /// The structure [`IrradianceCache::lookup`] dispatches to. Default: the hash grid.
    pub kind: LookupKind,
}

impl IrradianceCache {
    /// Builds both structures over `records`.
    pub fn new(records: Vec<CacheRecord>, params: InterpParams) -> IrradianceCache {
        let octree = Octree::build(&records, params.kappa);
        let grid = HashGrid::build(&records, params.kappa);
        IrradianceCache {
            records,
            octree,
            grid,
            params,
            kind: LookupKind::HashGrid,
        }
    }

    /// Appends `more` (e.g. the coverage pass's records) and rebuilds the structures.
    pub fn extend(&mut self, more: &[CacheRecord]) {
        self.records.extend_from_slice(more);
        self.octree = Octree::build(&self.records, self.params.kappa);
        self.grid = HashGrid::build(&self.records, self.params.kappa);
    }

    /// The structure `kind` names.
    pub fn structure(&self, kind: LookupKind) -> &dyn CacheLookup {
        match kind {
            LookupKind::BruteForce => &BruteForce,
            LookupKind::Octree => &self.octree,
            LookupKind::HashGrid => &self.grid,
        }
    }

    /// Interpolated indirect irradiance at `(x, n)`, `None` on a miss (`Σw < w_min`).
    pub fn lookup(&self, x: Vec3, n: Vec3) -> Option<Vec3> {
        self.structure(self.kind)
            .lookup(&self.records, x, n, &self.params)
    }

    /// `Σw` at `(x, n)`.
    pub fn coverage(&self, x: Vec3, n: Vec3) -> f32 {
        self.structure(self.kind)
            .coverage(&self.records, x, n, &self.params)
    }
}

/// The coverage pass: evaluates `Σw` at every valid pixel of the G-buffer and returns new points
/// where `Σw < w_min`, at most one per `coverage_block_px²` block: the uncovered pixel nearest
/// the block centre, preferring pixels away from discontinuities (a thin feature made only of
/// flagged pixels still gets one). Gather the points, build their records, clamp,
/// [`IrradianceCache::extend`], and repeat at most twice (ALGORITHMS §9). Deterministic.
pub fn coverage_pass(
    cache: &IrradianceCache,
    gbuf: &[GBufferTexel],
    width: u32,
    height: u32,
    p: &PlacementParams,
) -> Vec<CachePoint> {
    let edges = p.edge_map(gbuf, width, height);
    let b = p.coverage_block_px.max(1);
    let mut out = Vec::new();
    for by in (0..height).step_by(b as usize) {
        for bx in (0..width).step_by(b as usize) {
            let (x1, y1) = ((bx + b).min(width), (by + b).min(height));
            let (cx, cy) = (bx + (x1 - bx) / 2, by + (y1 - by) / 2);
            // (flagged, squared distance, x, y): the smallest wins.
            let mut best: Option<(bool, u32, u32, u32)> = None;
            for y in by..y1 {
                for x in bx..x1 {
                    let t = &gbuf[(y * width + x) as usize];
                    if !t.valid() || cache.coverage(t.p(), t.n()) >= cache.params.w_min {
                        continue;
                    }
                    let cand = (
                        edges.at(x, y) != EDGE_NONE,
                        x.abs_diff(cx).pow(2) + y.abs_diff(cy).pow(2),
                        x,
                        y,
                    );
                    if best.is_none_or(|b| (cand.0, cand.1) < (b.0, b.1)) {
                        best = Some(cand);
                    }
                }
            }
            if let Some((_, _, x, y)) = best {
                out.push(CachePoint::from_texel(
                    &gbuf[(y * width + x) as usize],
                    x,
                    y,
                    width,
                    POINT_COVERAGE,
                ));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::super::analytic::AnalyticScene;
    use super::super::clamp::clamp_neighbours;
    use super::super::placement::place_points;
    use super::super::record::build_record;
    use super::super::stratify::Stratification;
    use super::*;

    #[test]
    fn irradiance_cache_pipeline_and_coverage_pass() {
        let scene = AnalyticScene::cornell();
        let (w, h) = (96u32, 72u32);
        let g = scene.gbuffer(w, h);
        let pp = PlacementParams::default();
        let ip = InterpParams::default();
        let (r_min, r_max) = ip.radius_bounds(3.0, 20.0);
        let strat = Stratification::default();
        let build = |pts: &[CachePoint], first: u32| -> Vec<CacheRecord> {
            pts.iter()
                .enumerate()
                .map(|(i, pt)| {
                    let s = scene.gather(pt, &strat, 1, first + i as u32);
                    build_record(pt, &strat, &s, r_min, r_max)
                })
                .collect()
        };
        let pts = place_points(&g, w, h, &pp, 1);
        let mut recs = build(&pts, 0);
        clamp_neighbours(&mut recs);
        let mut cache = IrradianceCache::new(recs, ip);
        let uncovered = |c: &IrradianceCache| {
            g.iter()
                .filter(|t| t.valid() && c.coverage(t.p(), t.n()) < c.params.w_min)
                .count()
        };
        let before = uncovered(&cache);
        let mut total = cache.records.len() as u32;
        for _ in 0..2 {
            let more = coverage_pass(&cache, &g, w, h, &pp);
            if more.is_empty() {
                break;
            }
            let mut recs = cache.records.clone();
            recs.extend(build(&more, total));
            total += more.len() as u32;
            clamp_neighbours(&mut recs);
            cache = IrradianceCache::new(recs, ip);
        }
        let after = uncovered(&cache);
        let valid = g.iter().filter(|t| t.valid()).count();
        assert!(
            after < before / 4 + valid / 200,
            "uncovered {before} → {after} of {valid}"
        );
        // The three structures agree at every pixel.
        for t in g.iter().filter(|t| t.valid()) {
            let a = cache.structure(LookupKind::BruteForce).interpolate(
                &cache.records,
                t.p(),
                t.n(),
                &ip,
            );
            assert_eq!(
                a,
                cache
                    .structure(LookupKind::Octree)
                    .interpolate(&cache.records, t.p(), t.n(), &ip)
            );
            assert_eq!(
                a,
                cache.structure(LookupKind::HashGrid).interpolate(
                    &cache.records,
                    t.p(),
                    t.n(),
                    &ip
                )
            );
        }
        // Lookups return plausible values (the analytic field is ≤ 1 everywhere: E ≤ π).
        for t in g.iter().filter(|t| t.valid()) {
            if let Some(e) = cache.lookup(t.p(), t.n()) {
                assert!(e.min_element() >= 0.0 && e.max_element() < 4.0, "{e}");
            }
        }
    }
}
