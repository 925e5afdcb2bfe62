//! The cache as the renderer holds it: records plus both lookup structures, and the coverage
//! pass (after Frolov, Vostryakov, Kharlamov & Galaktionov 2013, *Implementing irradiance cache
//! in a GPU realistic renderer*, which inserts records predictively in large batches).

use alloc::vec::Vec;

use glam::Vec3;

use super::clamp::clamp_neighbours_with;
use super::gbuffer::{EdgeMap, GBufferTexel, EDGE_NONE};
use super::hash_grid::HashGrid;
use super::interpolate::{BruteForce, CacheLookup, InterpParams};
use super::octree::Octree;
use super::placement::{CachePoint, PlacementParams, POINT_COVERAGE};
use super::record::CacheRecord;
use crate::parallel::{concat_jobs, Join, Serial};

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

/// Records, the lookup structures over them, and the interpolation parameters they were built
/// for (the structures depend on `params.kappa`: rebuild with [`IrradianceCache::new`] when it
/// changes).
#[derive(Clone, Debug)]
pub struct IrradianceCache {
    /// The records (after [`super::clamp_neighbours`]).
    pub records: Vec<CacheRecord>,
    /// The multiple-reference octree (empty when built by [`IrradianceCache::for_kind`] for
    /// another kind; [`IrradianceCache::structure`] then falls back to brute force).
    pub octree: Octree,
    /// The hashed grid.
    pub grid: HashGrid,
    /// Interpolation parameters.
    pub params: InterpParams,
    /// The structure [`IrradianceCache::lookup`] dispatches to. Default: the hash grid.
    pub kind: LookupKind,
    /// Whether `octree` is built over `records`.
    octree_built: bool,
}

impl IrradianceCache {
    /// Builds both structures over `records`.
    pub fn new(records: Vec<CacheRecord>, params: InterpParams) -> IrradianceCache {
        IrradianceCache::new_with(records, params, &Serial)
    }

    /// [`IrradianceCache::new`], building the two structures at the same time through `join`.
    pub fn new_with(
        records: Vec<CacheRecord>,
        params: InterpParams,
        join: &dyn Join,
    ) -> IrradianceCache {
        let (octree, grid) = build_structures(&records, params.kappa, join);
        IrradianceCache {
            records,
            octree,
            grid,
            params,
            kind: LookupKind::HashGrid,
            octree_built: true,
        }
    }

    /// A cache that looks up through `kind`, building only what it needs: the hash grid
    /// always (the GPU backends upload it), the octree only for [`LookupKind::Octree`] (its
    /// build costs about twice the grid's and nothing else reads it). [`IrradianceCache::extend`]
    /// keeps that choice.
    pub fn for_kind(
        records: Vec<CacheRecord>,
        params: InterpParams,
        kind: LookupKind,
        join: &dyn Join,
    ) -> IrradianceCache {
        if kind == LookupKind::Octree {
            let mut c = IrradianceCache::new_with(records, params, join);
            c.kind = kind;
            return c;
        }
        let grid = HashGrid::build(&records, params.kappa);
        IrradianceCache {
            octree: Octree::build(&[], params.kappa),
            records,
            grid,
            params,
            kind,
            octree_built: false,
        }
    }

    /// A cache that looks up through the hash grid `grid`, which must be the grid
    /// [`HashGrid::build`] gives for `records` and `params.kappa` (built elsewhere, e.g. beside
    /// a device call, over records with the same positions and radii).
    pub fn with_grid(
        records: Vec<CacheRecord>,
        grid: HashGrid,
        params: InterpParams,
    ) -> IrradianceCache {
        IrradianceCache {
            octree: Octree::build(&[], params.kappa),
            records,
            grid,
            params,
            kind: LookupKind::HashGrid,
            octree_built: false,
        }
    }

    /// Appends `more` (e.g. the coverage pass's records) and rebuilds the structures.
    pub fn extend(&mut self, more: &[CacheRecord]) {
        self.extend_with(more, &Serial);
    }

    /// [`IrradianceCache::extend`], rebuilding the two structures at the same time through
    /// `join`.
    pub fn extend_with(&mut self, more: &[CacheRecord], join: &dyn Join) {
        self.records.extend_from_slice(more);
        self.rebuild(join);
    }

    /// Appends `more` and applies neighbour clamping ([`clamp_neighbours_with`]) to all the
    /// records, old and new, before rebuilding the structures: a coverage record that saw nearby
    /// geometry (one in a thin gap) bounds the records around it as a first-pass record does, and
    /// is bounded by them.
    pub fn extend_clamped_with(&mut self, more: &[CacheRecord], join: &dyn Join) {
        self.records.extend_from_slice(more);
        clamp_neighbours_with(&mut self.records, join);
        self.rebuild(join);
    }

    /// Rebuilds the lookup structures over `records` (both, or the grid alone as built).
    fn rebuild(&mut self, join: &dyn Join) {
        if self.octree_built {
            (self.octree, self.grid) = build_structures(&self.records, self.params.kappa, join);
        } else {
            self.grid = HashGrid::build(&self.records, self.params.kappa);
        }
    }

    /// The structure `kind` names (brute force for an octree that was not built: the same
    /// answers).
    pub fn structure(&self, kind: LookupKind) -> &dyn CacheLookup {
        match kind {
            LookupKind::BruteForce => &BruteForce,
            LookupKind::Octree if self.octree_built => &self.octree,
            LookupKind::Octree => &BruteForce,
            LookupKind::HashGrid => &self.grid,
        }
    }

    /// Interpolated indirect irradiance at `(x, n)`, `None` on a miss (`Σw < w_min`).
    pub fn lookup(&self, x: Vec3, n: Vec3) -> Option<Vec3> {
        self.structure(self.kind)
            .lookup(&self.records, x, n, &self.params)
    }

    /// [`IrradianceCache::lookup`] and the standard deviation of the answer's luminance that the
    /// records' gather noise leaves in it ([`CacheLookup::lookup_with_noise`]).
    pub fn lookup_with_noise(&self, x: Vec3, n: Vec3) -> Option<(Vec3, f32)> {
        self.structure(self.kind)
            .lookup_with_noise(&self.records, x, n, &self.params)
    }

    /// `Σw` at `(x, n)`.
    pub fn coverage(&self, x: Vec3, n: Vec3) -> f32 {
        self.structure(self.kind)
            .coverage(&self.records, x, n, &self.params)
    }

    /// The host's verdicts at every texel of `gbuf` as a mask in the layout of
    /// [`crate::device::Device::uncovered_texels`]: [`mask_bit`] `i` set where texel `i` is
    /// valid and not covered ([`IrradianceCache::covers`]). For tests and benchmarks: the cache
    /// phase's host pass walks the blocks instead ([`coverage_pass_with`]).
    pub fn uncovered_mask(&self, gbuf: &[GBufferTexel]) -> Vec<u32> {
        let mut mask = alloc::vec![0u32; gbuf.len().div_ceil(32)];
        for (i, t) in gbuf.iter().enumerate() {
            if t.valid() && !self.covers(t.p(), t.n()) {
                mask[i / 32] |= 1 << (i % 32);
            }
        }
        mask
    }

    /// Whether `(x, n)` is covered, `Σw ≥ w_min`: exactly `self.coverage(x, n) >= w_min` (and,
    /// for `w_min > 0`, exactly `self.lookup(x, n).is_some()`), but computed from the weights
    /// alone, over the same candidates, stopping as soon as the answer is certain
    /// ([`CacheLookup::covers`]).
    pub fn covers(&self, x: Vec3, n: Vec3) -> bool {
        self.structure(self.kind)
            .covers(&self.records, x, n, &self.params)
    }

    /// [`IrradianceCache::covers`] with a hint carried from query to query: start with
    /// `u32::MAX`; the answer never depends on it ([`CacheLookup::covers_hinted`]). Neighbouring
    /// queries (adjacent pixels) are usually covered by the record the previous one found.
    pub fn covers_hinted(&self, x: Vec3, n: Vec3, hint: &mut u32) -> bool {
        self.structure(self.kind)
            .covers_hinted(&self.records, x, n, &self.params, hint)
    }
}

/// A block size `(bw, bh)` and its [`block_order`].
type BlockOrder = ((u32, u32), Vec<(u32, u32)>);

/// Pixel offsets of a `bw × bh` block in the order the coverage pass tries them: by squared
/// distance to the block centre `(bw/2, bh/2)`, ties in row-major order.
fn block_order(bw: u32, bh: u32) -> Vec<(u32, u32)> {
    let (cx, cy) = (bw / 2, bh / 2);
    let mut order: Vec<(u32, u32)> = (0..bh).flat_map(|y| (0..bw).map(move |x| (x, y))).collect();
    order.sort_by_key(|&(x, y)| {
        let d2 = (x.abs_diff(cx) as u64).pow(2) + (y.abs_diff(cy) as u64).pow(2);
        (d2, y, x)
    });
    order
}

/// The octree and the hash grid over `records`, built side by side through `join`.
fn build_structures(records: &[CacheRecord], kappa: f32, join: &dyn Join) -> (Octree, HashGrid) {
    let (mut octree, mut grid) = (None, None);
    join.join(
        &mut || octree = Some(Octree::build(records, kappa)),
        &mut || grid = Some(HashGrid::build(records, kappa)),
    );
    match (octree, grid) {
        (Some(o), Some(g)) => (o, g),
        // A `Join` must run both closures; build here what one that did not left out.
        (o, g) => (
            o.unwrap_or_else(|| Octree::build(records, kappa)),
            g.unwrap_or_else(|| HashGrid::build(records, kappa)),
        ),
    }
}

/// The coverage pass: finds the pixels of the G-buffer where `Σw < w_min` and returns new points
/// there, at most one per `coverage_block_px²` block: the uncovered pixel nearest the block
/// centre (ties: row-major order), preferring pixels away from discontinuities (a thin feature
/// made only of flagged pixels still gets one). Gather the points, build their records, add them
/// with [`IrradianceCache::extend_clamped_with`] (which clamps old and new records together), and
/// repeat at most twice (ALGORITHMS §9). Deterministic.
///
/// Each block tries its unflagged pixels in that order, then its flagged ones, and stops at the
/// first uncovered one, so a pixel is tested at most once and a block that gets a point usually
/// tests only a few; the test is [`IrradianceCache::covers_hinted`] (weights only, early exit,
/// the previous pixel's best record tried first). The points are exactly those of scanning every
/// pixel with [`IrradianceCache::coverage`].
pub fn coverage_pass(
    cache: &IrradianceCache,
    gbuf: &[GBufferTexel],
    width: u32,
    height: u32,
    p: &PlacementParams,
) -> Vec<CachePoint> {
    let edges = p.edge_map(gbuf, width, height);
    coverage_pass_with(cache, gbuf, &edges, p, &Serial)
}

/// [`coverage_pass`] over the G-buffer's edge map `edges` (`p.edge_map(gbuf, ..)`, computed
/// once for every pass), with the rows of blocks tested in parallel through `join` (the same
/// points, in the same order).
pub fn coverage_pass_with(
    cache: &IrradianceCache,
    gbuf: &[GBufferTexel],
    edges: &EdgeMap,
    p: &PlacementParams,
    join: &dyn Join,
) -> Vec<CachePoint> {
    let width = edges.width;
    coverage_points(gbuf, edges, p, join, &|_, _, _, _| true, &|x, y, hint| {
        let t = &gbuf[(y * width + x) as usize];
        t.valid() && !cache.covers_hinted(t.p(), t.n(), hint)
    })
}

/// [`coverage_pass_with`] from a mask of the uncovered texels that a device computed
/// ([`crate::device::Device::uncovered_texels`]: bit `i % 32` of `mask[i / 32]` for texel `i`),
/// instead of testing each texel against the cache on the host. The same points as
/// [`coverage_pass_with`] wherever the device's verdicts are the host's.
pub fn coverage_pass_from_mask(
    mask: &[u32],
    gbuf: &[GBufferTexel],
    edges: &EdgeMap,
    p: &PlacementParams,
    join: &dyn Join,
) -> Vec<CachePoint> {
    let width = edges.width;
    assert!(
        mask.len() * 32 >= gbuf.len(),
        "coverage mask shorter than the G-buffer"
    );
    let block_has_any = |bx: u32, by: u32, bw: u32, bh: u32| {
        (by..by + bh).any(|y| any_bit(mask, (y * width + bx) as usize, bw as usize))
    };
    coverage_points(gbuf, edges, p, join, &block_has_any, &|x, y, _| {
        mask_bit(mask, (y * width + x) as usize)
    })
}

/// Bit `i` of a texel mask (bit `i % 32` of word `i / 32`: the layout of
/// [`crate::device::Device::uncovered_texels`] and [`IrradianceCache::uncovered_mask`]).
#[inline]
pub fn mask_bit(mask: &[u32], i: usize) -> bool {
    mask[i / 32] & (1 << (i % 32)) != 0
}

/// Whether any of bits `start .. start + len` of `mask` is set (bit `i % 32` of word `i / 32`).
fn any_bit(mask: &[u32], start: usize, len: usize) -> bool {
    let end = start + len;
    let mut i = start;
    while i < end {
        let (word, bit) = (i / 32, i % 32);
        let take = (32 - bit).min(end - i);
        let bits = (mask[word] >> bit) & (u32::MAX >> (32 - take));
        if bits != 0 {
            return true;
        }
        i += take;
    }
    false
}

/// The coverage pass's points, `uncovered(x, y, hint)` telling whether pixel `(x, y)` needs a
/// record (`hint` as in [`IrradianceCache::covers_hinted`], carried along a row of blocks).
/// A block for which `may_be_uncovered(x, y, width, height)` says `false` is skipped (it must
/// say `true` wherever `uncovered` would find a pixel).
fn coverage_points(
    gbuf: &[GBufferTexel],
    edges: &EdgeMap,
    p: &PlacementParams,
    join: &dyn Join,
    may_be_uncovered: &(dyn Fn(u32, u32, u32, u32) -> bool + Sync),
    uncovered: &(dyn Fn(u32, u32, &mut u32) -> bool + Sync),
) -> Vec<CachePoint> {
    let (width, height) = (edges.width, edges.height);
    let b = p.coverage_block_px.max(1);
    let block_rows = height.div_ceil(b) as usize;
    let row = |r: usize| -> Vec<CachePoint> {
        let by = r as u32 * b;
        // Visit orders per block size (at most two in a row: full and right column).
        let mut orders: Vec<BlockOrder> = Vec::new();
        let mut out = Vec::new();
        let mut hint = u32::MAX;
        for bx in (0..width).step_by(b as usize) {
            let dims = ((bx + b).min(width) - bx, (by + b).min(height) - by);
            if !may_be_uncovered(bx, by, dims.0, dims.1) {
                continue;
            }
            let k = match orders.iter().position(|o| o.0 == dims) {
                Some(k) => k,
                None => {
                    orders.push((dims, block_order(dims.0, dims.1)));
                    orders.len() - 1
                }
            };
            let order = &orders[k].1;
            let mut first_uncovered = |flagged: bool| {
                order
                    .iter()
                    .map(|&(dx, dy)| (bx + dx, by + dy))
                    .find(|&(x, y)| {
                        (edges.at(x, y) != EDGE_NONE) == flagged && uncovered(x, y, &mut hint)
                    })
            };
            if let Some((x, y)) = first_uncovered(false).or_else(|| first_uncovered(true)) {
                out.push(CachePoint::from_texel(
                    &gbuf[(y * width + x) as usize],
                    x,
                    y,
                    width,
                    POINT_COVERAGE,
                ));
            }
        }
        out
    };
    concat_jobs(join, block_rows, &row)
}

#[cfg(test)]
mod tests {
    use super::super::analytic::AnalyticScene;
    use super::super::clamp::clamp_neighbours;
    use super::super::placement::place_points;
    use super::super::record::build_record;
    use super::super::stratify::Stratification;
    use super::super::test_util::random_set;
    use super::*;
    use crate::sampling::rng::{pcg_hash, to_unit_float};

    const KINDS: [LookupKind; 3] = [
        LookupKind::BruteForce,
        LookupKind::Octree,
        LookupKind::HashGrid,
    ];

    /// The coverage pass as it was before [`IrradianceCache::covers`]: every valid pixel of a block
    /// gets a full interpolation's `Σw`, the smallest `(flagged, distance²)` wins (first in
    /// row-major order on ties). The oracle of [`coverage_pass`].
    fn coverage_pass_reference(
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
                let mut best: Option<(bool, u32, u32, u32)> = None;
                for y in by..y1 {
                    for x in bx..x1 {
                        let t = &gbuf[(y * width + x) as usize];
                        if !t.valid() {
                            continue;
                        }
                        // `Σw` as the old `coverage` computed it: the full interpolation.
                        let (sw, _) = cache.structure(cache.kind).interpolate(
                            &cache.records,
                            t.p(),
                            t.n(),
                            &cache.params,
                        );
                        if sw >= cache.params.w_min {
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

    /// `covers` is the lookup's hit/miss for every structure, at random queries, with the
    /// record cap binding or not, and with `w_min` set exactly at (and one ULP around) the
    /// query's own weight sum, where an early exit on a differently ordered sum would go wrong.
    #[test]
    fn irradiance_covers_matches_lookup() {
        let recs = random_set(3000, 5);
        let mut s = 1234u32;
        let mut r = || {
            s = pcg_hash(s);
            to_unit_float(s)
        };
        let (mut hits, mut misses, mut edge) = (0u32, 0u32, 0u32);
        for kappa in [1.0f32, 2.0] {
            let base = InterpParams {
                kappa,
                ..InterpParams::default()
            };
            let mut cache = IrradianceCache::new(recs.clone(), base);
            // Hints carried from query to query, per structure and parameter set.
            let mut carried = [[u32::MAX; 7]; 3];
            let (mut prev_x, mut prev_n) = (Vec3::ZERO, Vec3::Z);
            for q in 0..1500usize {
                let x = Vec3::new(r() * 4.2 - 0.1, r() * 4.2 - 0.1, r() * 0.2);
                let x = match q % 3 {
                    0 => x,
                    1 => Vec3::new(x.z, x.x, x.y),
                    _ => Vec3::new(x.x, x.z, x.y),
                };
                // Normals up to ~12° off the planes' (the normal term cuts off at 10°).
                let tilt = Vec3::new(r() - 0.5, r() - 0.5, r() - 0.5) * 0.4;
                let n = ([Vec3::Z, Vec3::X, Vec3::Y][q % 3] + tilt).normalize();
                // Every other query next to the previous one, where the carried hint is good.
                let (x, n) = if q % 2 == 1 {
                    let dx = (x - Vec3::splat(2.0)) * 0.01;
                    (prev_x + dx, (prev_n + tilt * 0.02).normalize())
                } else {
                    (x, n)
                };
                (prev_x, prev_n) = (x, n);
                let random_hint = (r() * 3000.0) as u32;
                for max_records in [32u32, 4, 1, 64] {
                    let mut ps =
                        [0.2f32, 0.05, 0.6, 1.5, 4.0, 1e-30, 0.0].map(|w_min| InterpParams {
                            max_records,
                            w_min,
                            ..base
                        });
                    let sw = BruteForce.coverage(&recs, x, n, &ps[0]);
                    if sw > 0.0 {
                        // Knife edges: w_min = Σw (a hit) and one ULP above (a miss) / below.
                        for (k, bits) in [sw.to_bits(), sw.to_bits() + 1, sw.to_bits() - 1]
                            .into_iter()
                            .enumerate()
                        {
                            ps[4 + k].w_min = f32::from_bits(bits);
                        }
                    }
                    for (j, p) in ps.iter().enumerate() {
                        let want = BruteForce.coverage(&recs, x, n, p) >= p.w_min;
                        if p.w_min > 0.0 {
                            assert_eq!(want, BruteForce.lookup(&recs, x, n, p).is_some());
                        }
                        for (k, kind) in KINDS.into_iter().enumerate() {
                            let st = cache.structure(kind);
                            let got = st.covers(&cache.records, x, n, p);
                            assert_eq!(got, want, "{kind:?} query {q} at {x} {n}, {p:?}, Σw {sw}");
                            for mut h in [random_hint, 3000, u32::MAX] {
                                let c = st.covers_hinted(&cache.records, x, n, p, &mut h);
                                assert_eq!(c, want, "{kind:?} query {q}, {p:?}, hint");
                            }
                            if max_records == 32 {
                                let h = &mut carried[k][j];
                                let c = st.covers_hinted(&cache.records, x, n, p, h);
                                assert_eq!(c, want, "{kind:?} query {q}, {p:?}, carried hint");
                            }
                            if p.w_min > 0.0 {
                                let l = cache.structure(kind).lookup(&cache.records, x, n, p);
                                assert_eq!(got, l.is_some());
                            }
                        }
                        hits += want as u32;
                        misses += !want as u32;
                        edge += (p.w_min == sw) as u32;
                    }
                }
                // The cache's own dispatch.
                for kind in KINDS {
                    cache.kind = kind;
                    assert_eq!(
                        cache.covers(x, n),
                        cache.coverage(x, n) >= cache.params.w_min
                    );
                    assert_eq!(cache.covers(x, n), cache.lookup(x, n).is_some());
                }
            }
        }
        assert!(
            hits > 10_000 && misses > 10_000 && edge > 2_000,
            "{hits} {misses} {edge}"
        );
    }

    /// A cache over the records of `pts` (all of them, or every third for a patchy one).
    fn cornell_cache(scene: &AnalyticScene, pts: &[CachePoint], patchy: bool) -> IrradianceCache {
        let ip = InterpParams::default();
        let (r_min, r_max) = ip.radius_bounds(3.0, 20.0);
        let strat = Stratification::default();
        let mut recs: Vec<CacheRecord> = pts
            .iter()
            .enumerate()
            .filter(|(i, _)| !patchy || i % 3 == 0)
            .map(|(i, pt)| {
                let s = scene.gather(pt, &strat, 1, i as u32);
                build_record(pt, &strat, &s, r_min, r_max)
            })
            .collect();
        clamp_neighbours(&mut recs);
        IrradianceCache::new(recs, ip)
    }

    /// The coverage pass picks exactly the points of the full scan, for every structure, block
    /// size (including partial blocks at the image border) and a dense and a patchy cache.
    #[test]
    fn a_cache_for_one_kind_answers_like_the_full_one() {
        let recs = random_set(2000, 9);
        let (first, rest) = recs.split_at(1500);
        let p = InterpParams::default();
        let mut full = IrradianceCache::new(first.to_vec(), p);
        full.extend(rest);
        let mut s = 77u32;
        let mut r = || {
            s = pcg_hash(s);
            to_unit_float(s)
        };
        let queries: Vec<(Vec3, Vec3)> = (0..400)
            .map(|_| {
                let x = Vec3::new(r() * 4.0, r() * 4.0, r() * 0.2);
                (
                    x,
                    (Vec3::Z + Vec3::new(r() - 0.5, r() - 0.5, 0.0) * 0.2).normalize(),
                )
            })
            .collect();
        for kind in KINDS {
            let mut one = IrradianceCache::for_kind(first.to_vec(), p, kind, &Serial);
            one.extend(rest);
            assert_eq!(one.kind, kind);
            assert_eq!(
                one.grid.bytes(),
                full.grid.bytes(),
                "{kind:?}: the grid is always built"
            );
            assert_eq!(
                kind == LookupKind::Octree,
                one.octree.bytes() == full.octree.bytes()
            );
            for &(x, n) in &queries {
                full.kind = kind;
                // Every kind of `one`, built or not, answers as the full cache.
                for other in KINDS {
                    let got = one.structure(other).lookup(&one.records, x, n, &p);
                    let want = full.structure(other).lookup(&full.records, x, n, &p);
                    assert_eq!(got, want, "{kind:?} cache, {other:?} lookup at {x}");
                }
                assert_eq!(one.lookup(x, n), full.lookup(x, n));
            }
        }
    }

    #[test]
    fn irradiance_coverage_pass_matches_full_scan() {
        let scene = AnalyticScene::cornell();
        let (w, h) = (101u32, 77u32);
        let g = scene.gbuffer(w, h);
        let pts = place_points(&g, w, h, &PlacementParams::default(), 1);
        let mut total = 0;
        for patchy in [false, true] {
            let mut cache = cornell_cache(&scene, &pts, patchy);
            for block in [1u32, 3, 4, 8] {
                let pp = PlacementParams {
                    coverage_block_px: block,
                    ..PlacementParams::default()
                };
                for kind in KINDS {
                    cache.kind = kind;
                    let want = coverage_pass_reference(&cache, &g, w, h, &pp);
                    assert_eq!(
                        coverage_pass(&cache, &g, w, h, &pp),
                        want,
                        "{kind:?}, block {block}, patchy {patchy}"
                    );
                    total += want.len();
                }
                // A higher w_min: more blocks get a point.
                cache.params.w_min = 0.7;
                let want = coverage_pass_reference(&cache, &g, w, h, &pp);
                assert_eq!(coverage_pass(&cache, &g, w, h, &pp), want);
                total += want.len();
                cache.params.w_min = InterpParams::default().w_min;
            }
        }
        assert!(total > 1000, "{total}");
    }

    #[test]
    fn any_bit_reads_ranges_across_words() {
        let mask = [0u32, 1 << 31, 0, 1, 0];
        assert!(!any_bit(&mask, 0, 32));
        assert!(!any_bit(&mask, 0, 63));
        assert!(any_bit(&mask, 0, 64));
        assert!(any_bit(&mask, 63, 1));
        assert!(!any_bit(&mask, 64, 32));
        assert!(any_bit(&mask, 90, 7));
        assert!(!any_bit(&mask, 97, 60));
        assert!(!any_bit(&mask, 10, 0));
        for start in 0..150 {
            for len in 0..10 {
                let want = (start..start + len).any(|i| mask_bit(&mask, i));
                assert_eq!(any_bit(&mask, start, len), want, "{start} {len}");
            }
        }
    }

    /// A mask of the host's own verdicts gives the host pass's points; a texel flipped in the
    /// mask moves its block's point there.
    #[test]
    fn irradiance_coverage_pass_from_a_mask_matches_the_host_test() {
        let scene = AnalyticScene::cornell();
        let (w, h) = (101u32, 77u32);
        let g = scene.gbuffer(w, h);
        let pts = place_points(&g, w, h, &PlacementParams::default(), 1);
        let cache = cornell_cache(&scene, &pts, true);
        let pp = PlacementParams::default();
        let edges = pp.edge_map(&g, w, h);
        let mut mask = cache.uncovered_mask(&g);
        let want = coverage_pass_with(&cache, &g, &edges, &pp, &Serial);
        assert!(!want.is_empty());
        assert_eq!(
            coverage_pass_from_mask(&mask, &g, &edges, &pp, &Serial),
            want
        );
        // Mark a covered texel uncovered: its block, which had no point, gets one there.
        let b = pp.coverage_block_px;
        let (x, y) = (0..w * h)
            .map(|i| (i % w, i / w))
            .find(|&(x, y)| {
                let i = (y * w + x) as usize;
                let (bx, by) = (x / b * b, y / b * b);
                g[i].valid()
                    && edges.at(x, y) == EDGE_NONE
                    && !want
                        .iter()
                        .any(|q| q.pixel[0] / b * b == bx && q.pixel[1] / b * b == by)
            })
            .expect("a covered block");
        let i = (y * w + x) as usize;
        mask[i / 32] |= 1 << (i % 32);
        let got = coverage_pass_from_mask(&mask, &g, &edges, &pp, &Serial);
        assert_eq!(got.len(), want.len() + 1);
        assert!(got.iter().any(|q| (q.pixel[0], q.pixel[1]) == (x, y)));
    }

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
