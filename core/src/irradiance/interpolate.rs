//! Weights and interpolation (ALGORITHMS §9 "Interpolation"; the interpolation of Křivánek et
//! al.'s 2008 course, which the paper cites as [12]).
//!
//! `E(x, n) = Σ w_i · max(0, E_i + (n_i × n)·∇_r E_i + (x − p_i)·∇_t E_i) / Σ w_i`, used only if
//! `Σ w_i ≥ w_min`, with the bounded weight of Tabellion & Lamorlette 2004:
//! `w_i = 1 − κ · max(|x − p_i| / (R_i/2), sqrt(1 − n·n_i) / sqrt(1 − cos 10°))`, and a
//! two-sided form of Ward's "in front" rejection, the *plane test*: a record is not used when it
//! lies off the surface through `x`,
//! `|(x − p_i)·(n + n_i)/2| > |x − p_i|·(s + sin(θ_i/2)) + ε·R_i + ρ` (`θ_i` the angle between `n`
//! and `n_i`, [`InterpParams::plane_slope`] `s`, [`InterpParams::plane_floor`] `ε`, and the
//! rounding allowance `ρ` = [`PLANE_ROUNDING`] × the largest coordinate of `x` and `p_i`).
//!
//! On a smooth surface the chord `x − p_i` is nearly perpendicular to the mean normal (exactly, on
//! a sphere), so the test binds only where two records with nearly the same normal sit on
//! different layers: a ceiling and an emitter 1 cm below it, whose records cover the gap between
//! them with the open room's light unless rejected (cornell-teapot, BENCHMARKS §6 session 13).
//! Ward's one-sided `(x − p_i)·(n + n_i)/2 < −0.05·R_i` lets that gap through wherever the layers
//! are closer than `0.05·R_i`, and a record *behind* `x` (the gap's, seen from the emitter) through
//! always. The allowance `sin(θ_i/2)` is the chord's elevation on a sphere whose normals turn by
//! `θ_i`: a surface that curves or has noisy normals (a scanned mesh) keeps its records.
//!
//! A lookup structure only decides *which* records it offers to a [`Selection`]; the selection
//! keeps the `max_records` best (largest weight, ties to the lower index) and sums them in index
//! order, so every structure returns the brute-force value exactly.

use core::f32::consts::FRAC_1_SQRT_2;

use glam::Vec3;

use super::record::CacheRecord;
use super::SQRT_ONE_MINUS_COS_10;
use crate::math;
use crate::scene::lights::luminance;

/// The plane test's allowance for rounding, relative to the largest coordinate of the two points
/// (`2⁻¹⁸ = 32·f32::EPSILON`): hit points and cache points carry absolute errors of a few units in
/// the last place of their coordinates, which far from the origin (a room 2e6 across, 1e9 away)
/// exceed `plane_floor·R_i`.
pub const PLANE_ROUNDING: f32 = 32.0 * f32::EPSILON;

/// The most records one lookup can use (the size of a [`Selection`]).
pub const MAX_RECORDS_CAP: usize = 64;

/// Interpolation parameters (shared by all lookup structures and the GPU).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InterpParams {
    /// κ of the Tabellion–Lamorlette weight: the influence radius is `R/(2κ)`. Default 1
    /// (ALGORITHMS: 1–2).
    pub kappa: f32,
    /// Smallest `Σw` for a hit; below it the lookup is a miss. Default 0.2 (one record at 80 %
    /// of its influence radius, or a few at their rims).
    pub w_min: f32,
    /// Records used per lookup at most (≤ [`MAX_RECORDS_CAP`]). Default 32.
    pub max_records: u32,
    /// Extrapolate with the gradients. Default on.
    pub use_gradients: bool,
    /// `s` of the plane test: how far (as a slope, beyond what the normals' turn explains) a
    /// record may lie off the surface through the lookup point. Default 0.05 (Ward's δ, but
    /// relative to the distance instead of `R_i`, and on both sides).
    pub plane_slope: f32,
    /// `ε` of the plane test, relative to `R_i`: the offset always tolerated, so that rounding
    /// cannot reject a record at the lookup point itself. Default 1e-3.
    pub plane_floor: f32,
    /// `1/sqrt(1 − cos θ_max)`: the normal term reaches 1 at `θ_max`. Default θ_max = 10°.
    pub normal_scale: f32,
}

impl Default for InterpParams {
    fn default() -> Self {
        InterpParams {
            kappa: 1.0,
            w_min: 0.2,
            max_records: 32,
            use_gradients: true,
            plane_slope: 0.05,
            plane_floor: 1e-3,
            normal_scale: 1.0 / SQRT_ONE_MINUS_COS_10,
        }
    }
}

impl InterpParams {
    /// The influence radius `R_i/(2κ)` of a record: its weight is 0 beyond.
    #[inline]
    pub fn influence(&self, rec: &CacheRecord) -> f32 {
        rec.radius() / (2.0 * self.kappa)
    }

    /// `(r_min, r_max)` in footprints for [`super::build_record`] so that the influence radius
    /// covers `min_px..max_px` pixels of the record's footprint (ALGORITHMS: 3–20 px).
    pub fn radius_bounds(&self, min_px: f32, max_px: f32) -> (f32, f32) {
        (2.0 * self.kappa * min_px, 2.0 * self.kappa * max_px)
    }

    /// The same parameters with the normal term reaching 1 at `deg` degrees.
    pub fn with_normal_tolerance_deg(self, deg: f32) -> InterpParams {
        InterpParams {
            normal_scale: 1.0 / math::sqrt(1.0 - math::cos(deg.to_radians())),
            ..self
        }
    }
}

/// The Tabellion–Lamorlette weight of `rec` at `(x, n)` (0 = unused), with the plane test (the
/// module's formula).
#[inline]
pub fn weight(rec: &CacheRecord, x: Vec3, n: Vec3, p: &InterpParams) -> f32 {
    let r = rec.radius();
    if !(r > 0.0) {
        return 0.0;
    }
    let d = x - rec.p();
    let ni = rec.n();
    // Cheap conservative pre-tests (no square roots), with a margin so that they only reject
    // records the exact formula below would give w = 0 anyway: results stay bit-identical.
    let reach = 0.5 * r / p.kappa;
    let cos_lim = 1.0 - 1.0 / (p.kappa * p.normal_scale * p.kappa * p.normal_scale);
    if d.length_squared() > reach * reach * 1.0001 || n.dot(ni) < cos_lim - 1e-4 {
        return 0.0;
    }
    let dist = d.length();
    // sqrt(1 − n·n_i) = √2·sin(θ_i/2): the normal term's and the plane test's angle.
    let turn = math::sqrt((1.0 - n.dot(ni)).max(0.0));
    let off_plane = (0.5 * d.dot(n + ni)).abs();
    let rounding = PLANE_ROUNDING * x.abs().max_element().max(rec.p().abs().max_element());
    if off_plane > dist * (p.plane_slope + turn * FRAC_1_SQRT_2) + p.plane_floor * r + rounding {
        return 0.0;
    }
    let e_pos = dist * 2.0 / r;
    let e_nrm = turn * p.normal_scale;
    (1.0 - p.kappa * e_pos.max(e_nrm)).max(0.0)
}

/// The record's extrapolated irradiance at `(x, n)`:
/// `max(0, E_i + (n_i × n)·∇_r E_i + (x − p_i)·∇_t E_i)` per channel.
#[inline]
pub fn contribution(rec: &CacheRecord, x: Vec3, n: Vec3) -> Vec3 {
    let rot = rec.n().cross(n);
    let d = x - rec.p();
    let e = rec.e();
    Vec3::new(
        e.x + rot.dot(rec.rot(0)) + d.dot(rec.trans(0)),
        e.y + rot.dot(rec.rot(1)) + d.dot(rec.trans(1)),
        e.z + rot.dot(rec.rot(2)) + d.dot(rec.trans(2)),
    )
    .max(Vec3::ZERO)
}

/// The records one lookup uses: at most `cap` of them, the largest weights (ties: lower index).
/// A GPU keeps the same fixed-size array in registers.
#[derive(Clone, Debug)]
pub struct Selection {
    w: [f32; MAX_RECORDS_CAP],
    idx: [u32; MAX_RECORDS_CAP],
    len: usize,
    cap: usize,
    /// Records whose weight was evaluated (a cost statistic).
    pub visited: u32,
}

impl Selection {
    /// An empty selection keeping at most `cap` (clamped to 1..=[`MAX_RECORDS_CAP`]) records.
    pub fn new(cap: u32) -> Selection {
        Selection {
            w: [0.0; MAX_RECORDS_CAP],
            idx: [0; MAX_RECORDS_CAP],
            len: 0,
            cap: (cap as usize).clamp(1, MAX_RECORDS_CAP),
            visited: 0,
        }
    }

    /// Evaluates record `i`'s weight at `(x, n)` and keeps it if it is among the best.
    #[inline]
    pub fn consider(
        &mut self,
        records: &[CacheRecord],
        i: u32,
        x: Vec3,
        n: Vec3,
        p: &InterpParams,
    ) {
        self.visited += 1;
        let w = weight(&records[i as usize], x, n, p);
        if w > 0.0 {
            self.offer(i, w);
        }
    }

    /// Offers record `i` with weight `w > 0`. Until `cap` records are kept this appends; after,
    /// the kept set is a binary min-heap on `(w, −index)` (root = worst kept record), so an offer
    /// costs O(1) when rejected and O(log cap) when it replaces the root.
    pub fn offer(&mut self, i: u32, w: f32) {
        if self.len < self.cap {
            self.w[self.len] = w;
            self.idx[self.len] = i;
            self.len += 1;
            if self.len == self.cap {
                // Heapify once when the selection fills up.
                for s in (0..self.len / 2).rev() {
                    self.sift_down(s);
                }
            }
            return;
        }
        if Self::better(w, i, self.w[0], self.idx[0]) {
            self.w[0] = w;
            self.idx[0] = i;
            self.sift_down(0);
        }
    }

    /// `(wa, ia)` ranks above `(wb, ib)`: larger weight, ties to the lower index.
    #[inline]
    fn better(wa: f32, ia: u32, wb: f32, ib: u32) -> bool {
        wa > wb || (wa == wb && ia < ib)
    }

    fn sift_down(&mut self, mut s: usize) {
        loop {
            let (l, r) = (2 * s + 1, 2 * s + 2);
            let mut worst = s;
            // The heap's root is its worst entry: move the worse child up.
            if l < self.len && Self::better(self.w[worst], self.idx[worst], self.w[l], self.idx[l])
            {
                worst = l;
            }
            if r < self.len && Self::better(self.w[worst], self.idx[worst], self.w[r], self.idx[r])
            {
                worst = r;
            }
            if worst == s {
                return;
            }
            self.w.swap(s, worst);
            self.idx.swap(s, worst);
            s = worst;
        }
    }

    /// The kept record indices, ascending. Ends the selection (no more offers).
    pub fn indices(&mut self) -> &[u32] {
        self.sort();
        &self.idx[..self.len]
    }

    fn sort(&mut self) {
        // Insertion sort by index (≤ 64 entries), carrying the weights.
        for a in 1..self.len {
            let (wi, ii) = (self.w[a], self.idx[a]);
            let mut b = a;
            while b > 0 && self.idx[b - 1] > ii {
                self.w[b] = self.w[b - 1];
                self.idx[b] = self.idx[b - 1];
                b -= 1;
            }
            self.w[b] = wi;
            self.idx[b] = ii;
        }
    }

    /// `Σ w_i` over the kept records, summed in index order: bit for bit the first value of
    /// [`Selection::finish`], without evaluating any contribution. Ends the selection.
    pub fn weight_sum(&mut self) -> f32 {
        self.sort();
        let mut sw = 0.0;
        for &w in &self.w[..self.len] {
            sw += w;
        }
        sw
    }

    /// `(Σ w_i, Σ w_i·E_i(x, n))` over the kept records, summed in index order. Ends the
    /// selection.
    pub fn finish(
        &mut self,
        records: &[CacheRecord],
        x: Vec3,
        n: Vec3,
        p: &InterpParams,
    ) -> (f32, Vec3) {
        let (sw, se, _) = self.finish_with_noise(records, x, n, p);
        (sw, se)
    }

    /// [`Selection::finish`] and `Σ w_i²·(s_i·Y(E_i))²`, the variance of `Σ w_i·E_i`'s
    /// luminance that the records' gather noise gives it (`s_i` =
    /// [`CacheRecord::rel_std_error`], `Y` the luminance; the records' gathers are independent).
    /// A record whose error is not finite adds nothing (its noise is unknown). Ends the
    /// selection.
    pub fn finish_with_noise(
        &mut self,
        records: &[CacheRecord],
        x: Vec3,
        n: Vec3,
        p: &InterpParams,
    ) -> (f32, Vec3, f32) {
        self.sort();
        let mut sw = 0.0;
        let mut se = Vec3::ZERO;
        let mut var = 0.0;
        for s in 0..self.len {
            let rec = &records[self.idx[s] as usize];
            let e = if p.use_gradients {
                contribution(rec, x, n)
            } else {
                rec.e()
            };
            let w = self.w[s];
            sw += w;
            se += e * w;
            let sd = rec.rel_std_error() * luminance(rec.e());
            if sd.is_finite() {
                var += (w * sd) * (w * sd);
            }
        }
        (sw, se, var)
    }
}

/// Relative margin around `w_min` inside which [`CoverageTest`] leaves the decision to the exact
/// selection. It only has to exceed the rounding error of two float sums of at most
/// [`MAX_RECORDS_CAP`] positive terms (`2·γ₆₃ ≈ 7.5e-6`); a wider band costs nothing measurable,
/// because weight sums that close to `w_min` are rare.
const COVER_MARGIN: f32 = 1e-4;

/// The weight-only hit test behind [`CacheLookup::covers`]: it accumulates the weights of the
/// offered records in visit order (no selection, no contributions) and answers as soon as the
/// answer is certain.
///
/// The lookup's own test is `Σw ≥ w_min` over the `cap` largest weights, summed in record-index
/// order. Let `V` be the positive weights seen so far. While `|V| ≤ cap`, the final selection
/// dominates `V` term by term (its `i`-th largest weight is at least `V`'s `i`-th largest), so its
/// exact sum is at least `V`'s. Both float sums (ours in visit order, the lookup's in index order)
/// are within a relative `γ₆₃ < 4e-6` of the exact ones, so
///
/// * `Σ_visit ≥ w_min·(1 + 1e-4)` with `|V| ≤ cap` proves a hit (stop there);
/// * after the last record, `|V| ≤ cap` means the selection is all of `V`, and
///   `Σ_visit < w_min·(1 − 1e-4)` proves a miss.
///
/// Anything else (more than `cap` positive weights, a sum inside the margin, a `w_min` that is
/// not a positive normal float) is left undecided for the exact selection. The decision is
/// therefore the lookup's, bit for bit.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CoverageTest {
    sum: f32,
    count: u32,
    /// The largest weight seen and its record (`u32::MAX`: none).
    best_w: f32,
    best: u32,
    cap: u32,
    hi: f32,
    lo: f32,
    /// The bounds may be used (`w_min` is a positive, finite, normal float).
    bounded: bool,
}

impl CoverageTest {
    /// A test for `p.w_min` and `p.max_records` (clamped as [`Selection::new`] clamps it).
    #[inline]
    pub(crate) fn new(p: &InterpParams) -> CoverageTest {
        let w_min = p.w_min;
        CoverageTest {
            sum: 0.0,
            count: 0,
            best_w: 0.0,
            best: u32::MAX,
            cap: p.max_records.clamp(1, MAX_RECORDS_CAP as u32),
            hi: w_min * (1.0 + COVER_MARGIN),
            lo: w_min * (1.0 - COVER_MARGIN),
            bounded: (f32::MIN_POSITIVE..f32::MAX / 2.0).contains(&w_min),
        }
    }

    /// Evaluates record `i`'s weight at `(x, n)` (exactly as [`Selection::consider`] does) and
    /// returns `true` once `Σw ≥ w_min` is certain: the walk may stop.
    #[inline]
    pub(crate) fn consider(
        &mut self,
        records: &[CacheRecord],
        i: u32,
        x: Vec3,
        n: Vec3,
        p: &InterpParams,
    ) -> bool {
        let w = weight(&records[i as usize], x, n, p);
        if w > 0.0 {
            if w > self.best_w {
                (self.best_w, self.best) = (w, i);
            }
            self.count += 1;
            self.sum += w;
            return self.bounded && self.count <= self.cap && self.sum >= self.hi;
        }
        false
    }

    /// After the walk (without an early stop): `Some(false)` for a certain miss, `None` when
    /// only the exact selection can tell.
    #[inline]
    pub(crate) fn verdict(&self) -> Option<bool> {
        if self.bounded && self.count <= self.cap && self.sum < self.lo {
            Some(false)
        } else {
            None
        }
    }
}

/// [`CacheLookup::covers_hinted`] for a structure whose candidate walk is `walk`: `walk` offers
/// records to the test until it returns `true` and reports whether it stopped early. Undecided
/// cases fall back to `s.coverage(..) >= w_min`.
///
/// The hint first: if record `h` alone has `w_h ≥ w_min`, the lookup's sum is at least `w_h`
/// (its selection keeps `h` or only records of weight `≥ w_h`, and a float sum of non-negative
/// terms, in any order, is at least each of them), so it is a hit, exactly. This relies on the
/// [`CacheLookup::select`] contract that every record with `w > 0` is offered.
#[inline]
pub(crate) fn covers_with<L: CacheLookup + ?Sized>(
    s: &L,
    records: &[CacheRecord],
    x: Vec3,
    n: Vec3,
    p: &InterpParams,
    hint: &mut u32,
    walk: impl FnOnce(&mut CoverageTest) -> bool,
) -> bool {
    if let Some(rec) = records.get(*hint as usize) {
        if weight(rec, x, n, p) >= p.w_min {
            return true;
        }
    }
    let mut t = CoverageTest::new(p);
    let stopped = walk(&mut t);
    *hint = t.best;
    if stopped {
        return true;
    }
    match t.verdict() {
        Some(v) => v,
        None => s.coverage(records, x, n, p) >= p.w_min,
    }
}

/// A structure that finds the records around a query point.
pub trait CacheLookup {
    /// Offers every record that may have `w > 0` at `(x, n)`, each at most once, to `sel`
    /// (through [`Selection::consider`]).
    fn select(
        &self,
        records: &[CacheRecord],
        x: Vec3,
        n: Vec3,
        p: &InterpParams,
        sel: &mut Selection,
    );

    /// References (record indices) the structure stores.
    fn references(&self) -> usize;

    /// `(Σw, E)`: the weight sum and the interpolated irradiance (0 if `Σw = 0`).
    fn interpolate(
        &self,
        records: &[CacheRecord],
        x: Vec3,
        n: Vec3,
        p: &InterpParams,
    ) -> (f32, Vec3) {
        let mut sel = Selection::new(p.max_records);
        self.select(records, x, n, p, &mut sel);
        let (sw, se) = sel.finish(records, x, n, p);
        (sw, if sw > 0.0 { se / sw } else { Vec3::ZERO })
    }

    /// The interpolated irradiance, or `None` on a miss (`Σw < w_min` or no record).
    fn lookup(&self, records: &[CacheRecord], x: Vec3, n: Vec3, p: &InterpParams) -> Option<Vec3> {
        let (sw, e) = self.interpolate(records, x, n, p);
        (sw > 0.0 && sw >= p.w_min).then_some(e)
    }

    /// [`CacheLookup::lookup`] and the standard deviation of the answer's luminance from the
    /// records' frozen gather noise, `√(Σ w_i²·(s_i·Y(E_i))²) / Σ w_i`
    /// ([`Selection::finish_with_noise`]). The irradiance is bit for bit `lookup`'s.
    fn lookup_with_noise(
        &self,
        records: &[CacheRecord],
        x: Vec3,
        n: Vec3,
        p: &InterpParams,
    ) -> Option<(Vec3, f32)> {
        let mut sel = Selection::new(p.max_records);
        self.select(records, x, n, p, &mut sel);
        let (sw, se, var) = sel.finish_with_noise(records, x, n, p);
        (sw > 0.0 && sw >= p.w_min).then(|| (se / sw, math::sqrt(var) / sw))
    }

    /// `Σw` at `(x, n)` (over the kept records; bit for bit [`CacheLookup::interpolate`]'s first
    /// value, without evaluating contributions).
    fn coverage(&self, records: &[CacheRecord], x: Vec3, n: Vec3, p: &InterpParams) -> f32 {
        let mut sel = Selection::new(p.max_records);
        self.select(records, x, n, p, &mut sel);
        sel.weight_sum()
    }

    /// Whether `Σw ≥ w_min` at `(x, n)`: exactly `self.coverage(records, x, n, p) >= p.w_min`,
    /// the coverage pass's test (for `w_min > 0` also exactly `self.lookup(..).is_some()`).
    /// [`CacheLookup::covers_hinted`] without a hint.
    fn covers(&self, records: &[CacheRecord], x: Vec3, n: Vec3, p: &InterpParams) -> bool {
        let mut no_hint = u32::MAX;
        self.covers_hinted(records, x, n, p, &mut no_hint)
    }

    /// [`CacheLookup::covers`] with a hint: `hint` names a record likely to cover `(x, n)` on
    /// its own (any value is allowed; `u32::MAX` for none). The answer never depends on it. When
    /// the structure is walked, `hint` becomes the record of largest weight there (`u32::MAX` if
    /// none), a good hint for a neighbouring query.
    ///
    /// The structures in this module answer from the weights alone: the hinted record first,
    /// then a walk over the same candidates [`CacheLookup::select`] offers that stops as soon as
    /// the answer is certain (no selection, no interpolation, no allocation), falling back to
    /// the exact selection only when the weight sum lies within a relative 1e-4 of `w_min` or
    /// more than `max_records` records have `w > 0`. This default is the exact test and ignores
    /// the hint.
    fn covers_hinted(
        &self,
        records: &[CacheRecord],
        x: Vec3,
        n: Vec3,
        p: &InterpParams,
        hint: &mut u32,
    ) -> bool {
        let _ = hint;
        self.coverage(records, x, n, p) >= p.w_min
    }
}

/// Every record, in index order: the reference the structures are tested against.
#[derive(Clone, Copy, Debug, Default)]
pub struct BruteForce;

impl CacheLookup for BruteForce {
    fn select(
        &self,
        records: &[CacheRecord],
        x: Vec3,
        n: Vec3,
        p: &InterpParams,
        sel: &mut Selection,
    ) {
        for i in 0..records.len() as u32 {
            sel.consider(records, i, x, n, p);
        }
    }
    fn references(&self) -> usize {
        0
    }
    fn covers_hinted(
        &self,
        records: &[CacheRecord],
        x: Vec3,
        n: Vec3,
        p: &InterpParams,
        hint: &mut u32,
    ) -> bool {
        covers_with(self, records, x, n, p, hint, |t| {
            (0..records.len() as u32).any(|i| t.consider(records, i, x, n, p))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::rng::{pcg_hash, to_unit_float};
    use alloc::vec::Vec;

    fn rnd(s: &mut u32) -> f32 {
        *s = pcg_hash(*s);
        to_unit_float(*s)
    }

    #[test]
    fn irradiance_weight_shape() {
        let p = InterpParams::default();
        let r = CacheRecord::constant(Vec3::ZERO, Vec3::Z, Vec3::ONE, 2.0);
        assert_eq!(weight(&r, Vec3::ZERO, Vec3::Z, &p), 1.0);
        // Influence radius R/(2κ) = 1.
        assert!((weight(&r, Vec3::new(0.5, 0.0, 0.0), Vec3::Z, &p) - 0.5).abs() < 1e-6);
        assert_eq!(weight(&r, Vec3::new(1.01, 0.0, 0.0), Vec3::Z, &p), 0.0);
        // 10° of normal difference is the edge.
        let n10 = Vec3::new(math::sin(0.17), 0.0, math::cos(0.17));
        assert!(weight(&r, Vec3::ZERO, n10, &p) > 0.0);
        let n11 = Vec3::new(math::sin(0.19), 0.0, math::cos(0.19));
        assert_eq!(weight(&r, Vec3::ZERO, n11, &p), 0.0);
        // Off the plane through x, on either side: |h| > s·|d| + ε·R.
        assert_eq!(weight(&r, Vec3::new(0.0, 0.0, -0.15), Vec3::Z, &p), 0.0);
        assert_eq!(weight(&r, Vec3::new(0.0, 0.0, 0.15), Vec3::Z, &p), 0.0);
        // A parallel layer 0.1 away, seen from 0.5: 0.1 > 0.05·0.5 + 0.001·2.
        assert_eq!(weight(&r, Vec3::new(0.5, 0.0, 0.1), Vec3::Z, &p), 0.0);
        assert_eq!(weight(&r, Vec3::new(0.5, 0.0, -0.1), Vec3::Z, &p), 0.0);
        // 0.02 away is within the slope: used, with the weight of its distance.
        let near = weight(&r, Vec3::new(0.5, 0.0, 0.02), Vec3::Z, &p);
        assert!((near - (1.0 - Vec3::new(0.5, 0.0, 0.02).length())).abs() < 1e-6);
        // The floor: at the record itself, an offset below ε·R = 0.002 is rounding.
        assert!(weight(&r, Vec3::new(0.0, 0.0, 0.0015), Vec3::Z, &p) > 0.0);
        assert_eq!(weight(&r, Vec3::new(0.0, 0.0, 0.0025), Vec3::Z, &p), 0.0);
        let k2 = InterpParams { kappa: 2.0, ..p };
        assert_eq!(weight(&r, Vec3::new(0.6, 0.0, 0.0), Vec3::Z, &k2), 0.0);
    }

    /// The plane test binds only off the surface: a record on a smooth surface within the normal
    /// tolerance (an ellipsoid of axes 1, 2 and 4, random nearby pairs) gets exactly the weight
    /// it gets without the test, and never one on a layer above or below the surface.
    #[test]
    fn irradiance_plane_test_keeps_smooth_surfaces_only() {
        let axes = Vec3::new(1.0, 2.0, 4.0);
        let on = |u: f32, v: f32| {
            let p = Vec3::new(
                math::cos(u) * math::cos(v),
                math::sin(u) * math::cos(v),
                math::sin(v),
            ) * axes;
            (p, (p / (axes * axes)).normalize())
        };
        let p = InterpParams::default();
        let no_test = InterpParams {
            plane_slope: f32::INFINITY,
            ..p
        };
        let mut s = 11u32;
        let mut pairs = 0;
        for _ in 0..20000 {
            let (u, v) = (
                rnd(&mut s) * core::f32::consts::TAU,
                rnd(&mut s) * 2.8 - 1.4,
            );
            let (du, dv) = ((rnd(&mut s) - 0.5) * 0.3, (rnd(&mut s) - 0.5) * 0.3);
            let (pi, ni) = on(u, v);
            let (x, n) = on(u + du, v + dv);
            let dist = (x - pi).length();
            // x at 3/4 of the record's influence radius R/2.
            let rec = CacheRecord::constant(pi, ni, Vec3::ONE, dist * 8.0 / 3.0);
            let w = weight(&rec, x, n, &no_test);
            if w == 0.0 {
                continue; // beyond the normal tolerance
            }
            pairs += 1;
            assert_eq!(weight(&rec, x, n, &p), w, "{pi} {ni} / {x} {n}");
            // A layer above or below, 20 % of the distance away (more than s + sin 5°): never.
            for side in [-0.2, 0.2] {
                assert_eq!(weight(&rec, x + n * (side * dist), n, &p), 0.0);
            }
        }
        assert!(pairs > 5000, "{pairs}");
    }

    /// The frozen noise of a lookup: one record's `s·Y(E)`; `n` independent records of the same
    /// weight and error average it down by `√n`; a record of unknown error adds none; and the
    /// irradiance is `lookup`'s, bit for bit.
    #[test]
    fn irradiance_lookup_noise_combines_independent_records() {
        let p = InterpParams::default();
        let e = Vec3::new(2.0, 1.0, 0.5);
        let y = luminance(e);
        let rec = |x: f32, s: f32| {
            let mut r = CacheRecord::constant(Vec3::new(x, 0.0, 0.0), Vec3::Z, e, 1.0);
            r.trans_grad[0][3] = s;
            r
        };
        let at = Vec3::new(0.0, 0.1, 0.0);
        let one = [rec(0.0, 0.05)];
        let (got, sd) = BruteForce.lookup_with_noise(&one, at, Vec3::Z, &p).unwrap();
        assert_eq!(Some(got), BruteForce.lookup(&one, at, Vec3::Z, &p));
        assert!((sd - 0.05 * y).abs() <= 1e-6 * y, "{sd}");
        // Four records at the same distance from the query: the same weight each.
        let four: Vec<_> = [(0.1, 0.1), (-0.1, 0.1), (0.0, 0.2), (0.0, 0.0)]
            .iter()
            .map(|&(dx, dy)| {
                let mut r = rec(dx, 0.05);
                r.position[1] = dy;
                r
            })
            .collect();
        let (got, sd) = BruteForce
            .lookup_with_noise(&four, at, Vec3::Z, &p)
            .unwrap();
        assert_eq!(Some(got), BruteForce.lookup(&four, at, Vec3::Z, &p));
        assert!((sd - 0.05 * y / 2.0).abs() <= 1e-5 * y, "{sd}");
        // Unknown (infinite) errors add nothing; an exact record lowers the noise.
        let mixed = [rec(0.0, f32::INFINITY), rec(0.0, 0.05)];
        let (_, sd) = BruteForce
            .lookup_with_noise(&mixed, at, Vec3::Z, &p)
            .unwrap();
        assert!((sd - 0.05 * y / 2.0).abs() <= 1e-5 * y, "{sd}");
        assert!(BruteForce
            .lookup_with_noise(&one, Vec3::new(5.0, 0.0, 0.0), Vec3::Z, &p)
            .is_none());
    }

    /// Records on the plane z = 0 carrying the exact linear field `E(x) = a + G·x`: the
    /// interpolation must reproduce it everywhere (with gradients), and a constant one too.
    #[test]
    fn irradiance_interpolation_reproduces_constant_and_linear_fields() {
        let a = Vec3::new(2.0, 3.0, 4.0);
        let g = [
            Vec3::new(0.3, -0.2, 0.0),
            Vec3::new(-0.1, 0.4, 0.0),
            Vec3::new(0.25, 0.05, 0.0),
        ];
        let field = |x: Vec3| Vec3::new(a.x + g[0].dot(x), a.y + g[1].dot(x), a.z + g[2].dot(x));
        let mut s = 5u32;
        let mut lin = Vec::new();
        let mut cst = Vec::new();
        for _ in 0..400 {
            let p = Vec3::new(rnd(&mut s) * 4.0 - 2.0, rnd(&mut s) * 4.0 - 2.0, 0.0);
            let rad = 0.6 + rnd(&mut s);
            let mut r = CacheRecord::constant(p, Vec3::Z, field(p), rad);
            for (c, gc) in g.iter().enumerate() {
                r.set_gradients(c, Vec3::ZERO, *gc);
            }
            lin.push(r);
            cst.push(CacheRecord::constant(p, Vec3::Z, a, rad));
        }
        let p = InterpParams::default();
        let mut hits = 0;
        for _ in 0..500 {
            let x = Vec3::new(rnd(&mut s) * 3.0 - 1.5, rnd(&mut s) * 3.0 - 1.5, 0.0);
            if let Some(e) = BruteForce.lookup(&lin, x, Vec3::Z, &p) {
                assert!(
                    (e - field(x)).abs().max_element() < 1e-5,
                    "{e} vs {}",
                    field(x)
                );
                hits += 1;
            }
            let e = BruteForce.lookup(&cst, x, Vec3::Z, &p).unwrap();
            assert!((e - a).abs().max_element() < 1e-5);
        }
        assert!(hits > 450);
        // Without gradients the linear field is *not* reproduced (so the test can fail).
        let no_g = InterpParams {
            use_gradients: false,
            ..p
        };
        let x = Vec3::new(0.3, -0.7, 0.0);
        let e0 = BruteForce.lookup(&lin, x, Vec3::Z, &no_g).unwrap();
        let e1 = BruteForce.lookup(&lin, x, Vec3::Z, &p).unwrap();
        assert!((e1 - field(x)).abs().max_element() < 1e-5);
        assert!((e0 - field(x)).abs().max_element() > 1e-3);
    }

    #[test]
    fn irradiance_selection_keeps_the_best_and_misses_are_none() {
        let mut sel = Selection::new(3);
        for (i, w) in [(5, 0.1), (2, 0.5), (9, 0.5), (1, 0.3), (7, 0.9), (4, 0.5)] {
            sel.offer(i, w);
        }
        assert_eq!(sel.indices(), &[2, 4, 7]);
        // Against a sort-based reference, with many ties.
        let mut s = 3u32;
        for cap in [1u32, 5, 32, 64] {
            let offers: Vec<(u32, f32)> = (0..300u32)
                .map(|i| (i * 7 % 300, (rnd(&mut s) * 10.0) as u32 as f32 + 1.0))
                .collect();
            let mut sel = Selection::new(cap);
            for &(i, w) in &offers {
                sel.offer(i, w);
            }
            let mut reference = offers.clone();
            reference.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
            let mut want: Vec<u32> = reference.iter().take(cap as usize).map(|o| o.0).collect();
            want.sort_unstable();
            assert_eq!(sel.indices(), &want[..], "cap {cap}");
        }
        let recs = [CacheRecord::constant(Vec3::ZERO, Vec3::Z, Vec3::ONE, 1.0)];
        let p = InterpParams::default();
        assert!(BruteForce
            .lookup(&recs, Vec3::new(5.0, 0.0, 0.0), Vec3::Z, &p)
            .is_none());
        // Σw = 0.1 < w_min = 0.2: a miss, although one record is in range.
        let x = Vec3::new(0.45, 0.0, 0.0);
        assert!((BruteForce.coverage(&recs, x, Vec3::Z, &p) - 0.1).abs() < 1e-6);
        assert!(BruteForce.lookup(&recs, x, Vec3::Z, &p).is_none());
        assert!(BruteForce.lookup(&recs, x * 0.5, Vec3::Z, &p).is_some());
    }
}
