//! Balanced gather refinement: the extra gather rounds decided by the render, not by a fixed
//! tolerance.
//!
//! The cache phase's upfront refinement ([`RefineSchedule::Upfront`]) gives each record the
//! rounds that bring the records' RMS error down to [`RefineParams::tolerance`]. That tolerance
//! cannot know the render: a frame that ends at a few samples per pixel pays for rounds whose
//! noise its film's noise hides, and a frame rendered to hundreds keeps a floor of frozen cache
//! noise that more samples cannot lower.
//!
//! With [`RefineSchedule::Balanced`] the cache phase gathers one round a record and keeps each
//! record's first-round statistics; the direct-light probes that weigh them
//! ([`crate::irradiance::FirstRound::weighed_error`]) are traced only once the render decides
//! to refine, so a short render never pays for them. Once
//! every tile has two samples the driver knows, from the film, its relMSE `F` after `n` samples
//! per pixel and the cache's frozen relMSE `C` ([`super::relmse_estimate`],
//! [`super::cache_relmse_estimate`]); what a sample per pixel (`R_s` rays) and a round of the
//! whole cache (`R_c`) cost; and how many samples the render plans (`n_end`, from its stopping
//! rules). `k` rounds a record leave `C/k` for `k·R_c` rays, and `n_end` samples leave the film
//! `F·n/n_end` for `n_end·R_s`. The cheapest way to any error spends where the two marginal
//! costs match:
//!
//! `k = n_end · √(C·R_s / (R_c·F·n))` ([`balanced_rounds_factor`]).
//!
//! The records' rounds follow [`RefineParams::allocate`] with the tolerance that divides their
//! RMS error by `√k` (capped at [`RefineParams::max_rounds`]); the extra rounds go through the
//! same merged gather, each record is merged with its first ([`CacheRecord::merged_with`]), the
//! lookup structures stay as they are, and the cache is uploaded again. The `n` samples taken
//! before keep the first cache's noise: `(n/n_end)²` of it in the final image. Costs are counted
//! in rays, not seconds, so the decision, and the image, do not depend on the machine's speed;
//! only a time limit brings the clock in (the driver then cuts `k` to the rounds that fit in
//! half the time left, at the cache phase's gather time a round).

use alloc::vec;
use alloc::vec::Vec;

use super::cache_phase::{direct_luminance, weighed_error_sums, GATHER_BATCH_SAMPLES};
use super::Host;
use crate::device::Device;
use crate::irradiance::{
    CachePoint, CacheRecord, FirstRound, GatherRounds, IrradianceCache, RecordParams, RefineParams,
    Stratification,
};
use crate::scene::PreparedScene;

/// When a hybrid render decides its extra gather rounds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RefineSchedule {
    /// In the cache phase, from each record's first-round error against
    /// [`RefineParams::tolerance`].
    Upfront,
    /// After the film's first two samples per pixel, from the film's error against the cache's
    /// and the cost of each (the module's documentation). The tolerance only turns refinement
    /// off (0), as [`crate::driver::CacheSettings::refines`] says.
    #[default]
    Balanced,
}

/// Rounds a record below which a balanced refinement is not worth a gather (an extra round
/// where the factor says 1.2 would cut the cache's error by a sixth).
pub const MIN_REFINE_FACTOR: f64 = 1.5;

/// What [`balanced_rounds_factor`] weighs, measured once every tile has two samples.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefineInputs {
    /// The film's relMSE estimate so far (odd/even halves).
    pub film_relmse: f64,
    /// The cache's frozen relMSE estimate so far.
    pub cache_relmse: f64,
    /// Mean samples per pixel so far.
    pub spp: f64,
    /// Mean samples per pixel the render plans in all.
    pub planned_spp: f64,
    /// Rays the passes traced so far.
    pub film_rays: u64,
    /// Rays the cache phase traced (one round a record).
    pub cache_rays: u64,
}

/// The mean rounds a record that minimise the rays to the render's error (the module's
/// documentation): `n_end·√(C·R_s/(R_c·F·n))`, 1 where an input is missing or not finite.
pub fn balanced_rounds_factor(i: &RefineInputs) -> f64 {
    let rays_per_spp = i.film_rays as f64 / i.spp;
    let k = i.planned_spp
        * libm::sqrt(i.cache_relmse * rays_per_spp / (i.cache_rays as f64 * i.film_relmse * i.spp));
    if k.is_finite() && k > 1.0 {
        k
    } else {
        1.0
    }
}

/// `factor` cut, under a time limit with `time_left` seconds left, to the rounds that fit in
/// half of them at `round_s` seconds a round (the cache phase's gather time); unchanged without
/// a limit or a measured round.
pub fn time_limited_factor(factor: f64, time_left: Option<f64>, round_s: f64) -> f64 {
    match time_left {
        Some(left) if round_s > 0.0 => factor.min(1.0 + 0.5 * left.max(0.0) / round_s),
        _ => factor,
    }
}

/// What a balanced refinement did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RefineReport {
    /// Mean samples per pixel when it ran.
    pub at_spp: f64,
    /// The samples per pixel the render planned then.
    pub planned_spp: f64,
    /// [`balanced_rounds_factor`]'s answer.
    pub factor: f64,
    /// The cache's frozen relMSE estimate before (from the film).
    pub cache_relmse: f64,
    /// The predicted fraction of the records' weighed squared error left after it (Σ se²/k over
    /// Σ se²): the cache's frozen relMSE from here on, relative to before.
    pub error_ratio: f64,
    /// Records gathered again.
    pub points: usize,
    /// Gather rays traced (every extra round).
    pub gather_rays: u64,
    /// Seconds of the gathers, the merge and the upload (host clock).
    pub seconds: f64,
}

/// What refining a cache built with one gather round a record needs: each record's point
/// (first-round random stream) and first-round statistics, which the points' direct-light
/// probes weigh once a refinement is decided. Built, beside the cache, by
/// [`super::build_cache_staged`] with [`RefineSchedule::Balanced`].
#[derive(Clone, Debug)]
pub struct Refinable {
    /// Rays the cache phase traced: the G-buffer and one gather round a record.
    pub cache_rays: u64,
    /// The device's ray counter when the cache phase ended: the passes' rays are counted from
    /// it.
    pub rays_after: u64,
    /// Record `i`'s point, with its first round's stream; round `r` draws stream
    /// `gather_stream() + r` (the cache phase reserves `max_rounds` streams a point).
    points: Vec<CachePoint>,
    /// Record `i`'s first-round statistics.
    first: Vec<FirstRound>,
    /// The frame's seed (the probes' random numbers).
    seed: u32,
    strat: Stratification,
    record: RecordParams,
    refine: RefineParams,
}

impl Refinable {
    /// Assembles the refinement state; `points` and `first` are in the cache's record order.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        cache_rays: u64,
        rays_after: u64,
        points: Vec<CachePoint>,
        first: Vec<FirstRound>,
        seed: u32,
        strat: Stratification,
        record: RecordParams,
        refine: RefineParams,
    ) -> Refinable {
        debug_assert_eq!(points.len(), first.len());
        Refinable {
            cache_rays,
            rays_after,
            points,
            first,
            seed,
            strat,
            record,
            refine,
        }
    }

    /// Each record's weighed first-round error ([`FirstRound::weighed_error`]) from its
    /// point's direct-light probe, traced now; also the probe rays.
    fn weighed<D: Device, H: Host + ?Sized>(
        &self,
        device: &mut D,
        scene: &PreparedScene,
        host: &H,
    ) -> Result<(Vec<f32>, u64), D::Error> {
        let (direct, rays) = direct_luminance(device, scene, self.seed, &self.points, host.join())?;
        let se = self
            .first
            .iter()
            .zip(&direct)
            .map(|(f, &y)| f.weighed_error(y))
            .collect();
        Ok((se, rays))
    }

    /// Whether a mean factor `factor` refines at all ([`MIN_REFINE_FACTOR`], more than one
    /// round allowed).
    pub fn refines_at(&self, factor: f64) -> bool {
        factor >= MIN_REFINE_FACTOR && self.refine.max_rounds > 1
    }

    /// Rounds per record in all (the first included) for a mean factor `factor`, given the
    /// records' weighed errors: the allocation of [`RefineParams::allocate`] at the tolerance
    /// that divides their RMS by `√factor`, at most `max_rounds`. One round everywhere where
    /// `factor` does not refine ([`Refinable::refines_at`]).
    pub fn plan(&self, weighed: &[f32], factor: f64) -> Vec<u32> {
        let n = weighed.len();
        if !self.refines_at(factor) {
            return vec![1; n];
        }
        let (sum, _, count) = weighed_error_sums(weighed, |_| 1);
        let rms = libm::sqrt(sum / count.max(1) as f64);
        if !(rms > 0.0) {
            return vec![1; n];
        }
        RefineParams {
            tolerance: (rms / libm::sqrt(factor)) as f32,
            max_rounds: self.refine.max_rounds.max(1),
        }
        .allocate(weighed)
    }

    /// Records this refinement covers (the cache's records, in order).
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether it covers no record.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Where `factor` refines ([`Refinable::refines_at`]): traces the records' direct-light
    /// probes to weigh their first-round errors, gathers the extra rounds of
    /// [`Refinable::plan`], merges each of `cache`'s records with them and uploads `cache`
    /// again; `cache` is the one built beside `self` for `scene`. Elsewhere it traces nothing.
    /// The report's `at_spp`, `planned_spp` and `cache_relmse` are left for the caller.
    pub fn refine<D: Device, H: Host + ?Sized>(
        &self,
        device: &mut D,
        scene: &PreparedScene,
        cache: &mut IrradianceCache,
        factor: f64,
        host: &H,
    ) -> Result<RefineReport, D::Error> {
        assert_eq!(cache.records.len(), self.len(), "the cache built beside it");
        let t0 = host.now();
        let mut report = RefineReport {
            factor,
            error_ratio: 1.0,
            ..RefineReport::default()
        };
        if !self.refines_at(factor) {
            return Ok(report);
        }
        let (weighed, probe_rays) = self.weighed(device, scene, host)?;
        report.gather_rays += probe_rays;
        let need = self.plan(&weighed, factor);
        let (before, after, _) = weighed_error_sums(&weighed, |i| need[i]);
        report.error_ratio = if before > 0.0 { after / before } else { 1.0 };
        let todo: Vec<usize> = (0..need.len()).filter(|&i| need[i] > 1).collect();
        if todo.is_empty() {
            report.seconds = host.now() - t0;
            return Ok(report);
        }
        let rays = self.strat.rays() as usize;
        let batch = (GATHER_BATCH_SAMPLES / rays).max(1);
        let mut merged = GatherRounds::new(host.join());
        let mut fresh = Vec::new();
        for chunk in todo.chunks(batch) {
            let round = |i: usize, r: u32| {
                let p = self.points[i];
                p.with_gather_stream(p.gather_stream().wrapping_add(r))
            };
            // Round 1 opens the batch; rounds 2.. follow in one call, each point's in order.
            let first: Vec<CachePoint> = chunk.iter().map(|&i| round(i, 1)).collect();
            device.gather_begin(&first, &self.strat, &mut merged, &mut [])?;
            let (owners, pts): (Vec<u32>, Vec<CachePoint>) = chunk
                .iter()
                .enumerate()
                .flat_map(|(j, &i)| (2..need[i]).map(move |r| (j as u32, round(i, r))))
                .unzip();
            if !owners.is_empty() {
                device.gather_rounds(&pts, &owners, &self.strat, &mut merged)?;
            }
            report.gather_rays += ((first.len() + pts.len()) * rays) as u64;
            fresh.clear();
            fresh.resize(chunk.len(), CacheRecord::default());
            device.gather_end(&self.record, &mut merged, &mut fresh)?;
            for (later, &i) in fresh.iter().zip(chunk) {
                let r = &mut cache.records[i];
                *r = r.merged_with(later, 1, need[i] - 1);
            }
        }
        device.upload_cache(cache)?;
        report.points = todo.len();
        report.seconds = host.now() - t0;
        Ok(report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn inputs() -> RefineInputs {
        RefineInputs {
            film_relmse: 1e-3,
            cache_relmse: 4e-5,
            spp: 2.0,
            planned_spp: 256.0,
            film_rays: 2_000_000,
            cache_rays: 8_000_000,
        }
    }

    #[test]
    fn balanced_factor_matches_the_marginal_costs() {
        let i = inputs();
        let k = balanced_rounds_factor(&i);
        // At the optimum a round's rays per unit of error removed equal a sample's.
        let (rs, rc) = (i.film_rays as f64 / i.spp, i.cache_rays as f64);
        let cache_marginal = rc * k * k / i.cache_relmse; // d(k·R_c)/d(C/k)
        let n = i.planned_spp;
        let film_marginal = rs * n * n / (i.film_relmse * i.spp); // d(n·R_s)/d(F·spp/n)
        assert!(
            (cache_marginal / film_marginal - 1.0).abs() < 1e-9,
            "k = {k}"
        );
        // More planned samples, a noisier cache or cheaper rounds ask for more rounds.
        let more = |f: &dyn Fn(&mut RefineInputs)| {
            let mut j = i;
            f(&mut j);
            balanced_rounds_factor(&j)
        };
        assert!((more(&|j| j.planned_spp *= 2.0) / k - 2.0).abs() < 1e-9);
        assert!((more(&|j| j.cache_relmse *= 4.0) / k - 2.0).abs() < 1e-9);
        assert!((more(&|j| j.cache_rays /= 4) / k - 2.0).abs() < 1e-9);
        // A short render asks for none.
        assert_eq!(more(&|j| j.planned_spp = 4.0), 1.0);
    }

    #[test]
    fn a_time_limit_cuts_the_rounds_to_half_the_time_left() {
        // 10 s left at 2 s a round: 2.5 more rounds at most.
        assert_eq!(time_limited_factor(8.0, Some(10.0), 2.0), 3.5);
        assert_eq!(time_limited_factor(3.0, Some(10.0), 2.0), 3.0);
        // Past the limit: nothing more.
        assert_eq!(time_limited_factor(8.0, Some(-1.0), 2.0), 1.0);
        // No limit, or no clock to time a round: unchanged.
        assert_eq!(time_limited_factor(8.0, None, 2.0), 8.0);
        assert_eq!(time_limited_factor(8.0, Some(10.0), 0.0), 8.0);
    }

    #[test]
    fn balanced_factor_is_one_without_inputs() {
        for f in [
            |j: &mut RefineInputs| j.film_relmse = 0.0,
            |j: &mut RefineInputs| j.film_relmse = f64::INFINITY,
            |j: &mut RefineInputs| j.cache_relmse = 0.0,
            |j: &mut RefineInputs| j.cache_relmse = f64::NAN,
            |j: &mut RefineInputs| j.cache_rays = 0,
            |j: &mut RefineInputs| j.spp = 0.0,
        ] {
            let mut j = inputs();
            f(&mut j);
            assert_eq!(balanced_rounds_factor(&j), 1.0, "{j:?}");
        }
    }
}
