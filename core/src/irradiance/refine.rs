//! Error-driven gather refinement: a record's irradiance carries the noise of its gather, and
//! that noise is frozen into every pixel the record covers (the per-pixel odd/even estimate
//! cannot see it). After the first round of `M·N` rays, each point's relative standard error
//! is estimated from its own samples; points above the tolerance are gathered again, in
//! independent rounds of the same stratification (each with its own random stream,
//! [`super::CachePoint::with_gather_stream`]),
//! as many rounds as meet the tolerance at the least cost, within the round cap. The rounds are
//! merged stratum by stratum before the record is built, so irradiance, gradients and radius
//! all see every ray.
//!
//! Rounds: a point's error falls as `1/√k` with `k` rounds; [`RefineParams::allocate`] gives
//! the batch the fewest rounds that bring its RMS error to the tolerance. A scene with weak,
//! smooth indirect light (a lit Cornell box) needs one round almost everywhere; a closed room of
//! bright diffuse walls lit by small lamps needs several where its indirect light is all there
//! is (contact shadows, ceilings).

use alloc::vec::Vec;

use super::record::GatherSample;
use super::stratify::Stratification;

/// When to gather again.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RefineParams {
    /// Target RMS relative standard error `τ` of the records' irradiance (luminance, weighed by
    /// the indirect share of each point's light), over the records of a gather batch. 0 turns
    /// refinement off (one round everywhere).
    pub tolerance: f32,
    /// Rounds per point at most (the first included), ≥ 1.
    pub max_rounds: u32,
}

impl Default for RefineParams {
    /// 3 % RMS, at most 8 rounds (BENCHMARKS §6: what the conference room needs to keep its
    /// frozen cache noise near 1e-4 relMSE; a lit Cornell box pays ~35 % more gather rays).
    fn default() -> Self {
        RefineParams {
            tolerance: 0.03,
            max_rounds: 8,
        }
    }
}

impl RefineParams {
    /// One round everywhere.
    pub const OFF: RefineParams = RefineParams {
        tolerance: 0.0,
        max_rounds: 1,
    };

    /// Rounds per point, the first included, given the relative standard errors `se` of the
    /// points' first rounds: the fewest rounds in all that bring the mean of `se²/k` down to
    /// `τ²`. Minimising `Σ k` under that constraint gives `k ∝ se` (a Lagrange multiplier
    /// argument), so `k_i = ⌈clamp(c·se_i, 1, max_rounds)⌉` with the smallest `c` that meets
    /// the target (found by bisection; if even the cap everywhere cannot, every point gets the
    /// rounds the cap allows it). A batch already under the target gets one round everywhere:
    /// a scene whose cache noise does not show spends nothing. A non-finite `se` counts as the
    /// largest finite one.
    pub fn allocate(&self, se: &[f32]) -> Vec<u32> {
        let cap = self.max_rounds.max(1);
        let n = se.len();
        if !(self.tolerance > 0.0) || cap == 1 || n == 0 {
            return alloc::vec![1; n];
        }
        let finite_max = se
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0f32, f32::max);
        let se: Vec<f64> = se
            .iter()
            .map(|&v| if v.is_finite() { v.max(0.0) } else { finite_max } as f64)
            .collect();
        let target = (self.tolerance as f64) * (self.tolerance as f64);
        let rounds = |c: f64| {
            se.iter()
                .map(move |&v| libm::ceil((c * v).clamp(1.0, cap as f64)))
        };
        let mean_err = |c: f64| {
            se.iter()
                .zip(rounds(c))
                .map(|(v, k)| v * v / k)
                .sum::<f64>()
                / n as f64
        };
        if mean_err(0.0) <= target {
            return alloc::vec![1; n];
        }
        // mean_err falls as c grows; above c_hi every point is at the cap.
        let smallest = se
            .iter()
            .copied()
            .filter(|&v| v > 0.0)
            .fold(f64::INFINITY, f64::min);
        let (mut lo, mut hi) = (0.0f64, cap as f64 / smallest.max(1e-30));
        if mean_err(hi) <= target {
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if mean_err(mid) <= target {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
        }
        rounds(hi).map(|k| k as u32).collect()
    }
}

/// Rec. 709 luminance of a sample's radiance (`scene::lights::luminance`), widened for the sums.
#[inline]
fn luminance(s: &GatherSample) -> f64 {
    crate::scene::lights::luminance(s.l()) as f64
}

/// Relative standard error of the irradiance estimate `E = π · mean L` of one gather, sample
/// `i` being ray `i` of `strat`: the collapsed-strata estimator (Cochran, *Sampling
/// Techniques*, §5A.12), which pairs azimuthal neighbours `(j, 2k)`, `(j, 2k+1)` and takes
/// `V(mean) = Σ_pairs (L_a − L_b)² / n²` over the luminance, so that the variance the
/// stratification removes is not counted (an i.i.d. estimate would ask a smoothly lit gather
/// for several times the rays it needs). 0 for an all-black gather, `+inf` for a black mean
/// with nonzero samples (impossible with non-negative radiance) or a sample count that does not
/// match `strat`.
pub fn relative_standard_error(samples: &[GatherSample], strat: &Stratification) -> f32 {
    let n = samples.len();
    let (m_rings, n_sectors) = (strat.m as usize, strat.n as usize);
    if n != m_rings * n_sectors {
        return f32::INFINITY;
    }
    let mut y = alloc::vec![0.0f64; n];
    for (i, s) in samples.iter().enumerate() {
        let (j, k) = strat.stratum(i as u32);
        y[j as usize * n_sectors + k as usize] = luminance(s);
    }
    paired_relative_error(m_rings, n_sectors, |jk| y[jk])
}

/// [`relative_standard_error`] of `m × n` strata given each stratum's luminance `y(j·n + k)`:
/// the one estimator behind the refinement's first-round errors and the records' own
/// ([`super::CacheRecord::rel_std_error`], over the merged rounds). `+inf` unless `m·n ≥ 2` and
/// `n` is even.
pub(crate) fn paired_relative_error(m: usize, n: usize, y: impl Fn(usize) -> f64) -> f32 {
    let count = m * n;
    if count < 2 || !n.is_multiple_of(2) {
        return f32::INFINITY;
    }
    let (mut total, mut pairs) = (0.0f64, 0.0f64);
    for jk in (0..count).step_by(2) {
        let (a, b) = (y(jk), y(jk + 1));
        // One term at a time: the sum in stratum order.
        total += a;
        total += b;
        pairs += (a - b) * (a - b);
    }
    let mean = total / count as f64;
    let var = pairs / (count * count) as f64;
    if var == 0.0 {
        return 0.0;
    }
    if !(mean > 0.0) {
        return f32::INFINITY;
    }
    (libm::sqrt(var) / mean) as f32
}

/// Running merge of independent rounds of one point's gather (same stratification), ray by
/// ray: the radiance is the mean, the hit distance the harmonic mean (`K / Σ 1/r`, so the
/// `1/r` terms of the translational gradient keep their expectation; `+inf` only if every
/// round missed). Holds one round's worth of samples whatever the number of rounds.
#[derive(Clone, Debug)]
pub struct RoundMerge {
    /// Per ray: rgb Σ L, w Σ 1/r.
    sums: Vec<[f32; 4]>,
    rounds: u32,
}

impl RoundMerge {
    /// Starts from the first round.
    pub fn new(first: &[GatherSample]) -> RoundMerge {
        let mut m = RoundMerge {
            sums: alloc::vec![[0.0; 4]; first.len()],
            rounds: 0,
        };
        m.add(first);
        m
    }

    /// Adds a round (as long as the first).
    pub fn add(&mut self, round: &[GatherSample]) {
        debug_assert_eq!(round.len(), self.sums.len());
        for (acc, s) in self.sums.iter_mut().zip(round) {
            for (a, l) in acc.iter_mut().zip(&s.radiance[..3]) {
                *a += l;
            }
            let d = s.radiance[3];
            // A NaN or negative distance counts as a miss, as in build_record_with.
            if d >= 0.0 {
                acc[3] += 1.0 / d.max(1e-12);
            }
        }
        self.rounds += 1;
    }

    /// Rounds merged so far.
    pub fn rounds(&self) -> u32 {
        self.rounds
    }

    /// The merged samples.
    pub fn finish(&self) -> Vec<GatherSample> {
        let k = self.rounds.max(1) as f32;
        self.sums
            .iter()
            .map(|a| GatherSample {
                radiance: [
                    a[0] / k,
                    a[1] / k,
                    a[2] / k,
                    if a[3] > 0.0 { k / a[3] } else { f32::INFINITY },
                ],
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec;
    use glam::Vec3;

    fn samples(values: &[f32], r: f32) -> Vec<GatherSample> {
        values
            .iter()
            .map(|&v| GatherSample::new(Vec3::splat(v), r))
            .collect()
    }

    #[test]
    fn stratified_standard_error_pairs_azimuthal_neighbours() {
        // 2 rings × 2 sectors: pairs (ring 0: a, b), (ring 1: c, d) by stratum.
        let strat = Stratification::new(2, 16).unwrap();
        let n = 32usize;
        let mut v = vec![0.0f32; n];
        for (i, vi) in v.iter_mut().enumerate() {
            let (j, k) = strat.stratum(i as u32);
            // Sector pairs differ by 1 in ring 0 and by 3 in ring 1, around a mean of 10.
            let sign = if k % 2 == 0 { -0.5 } else { 0.5 };
            *vi = 10.0 + sign * if j == 0 { 1.0 } else { 3.0 };
        }
        let se = relative_standard_error(&samples(&v, 1.0), &strat);
        // 8 pairs of difference 1 and 8 of difference 3: Σ = 8 + 72 = 80; sqrt(80)/32/10.
        let want = 80.0f32.sqrt() / 32.0 / 10.0;
        assert!((se - want).abs() < 1e-6, "{se} vs {want}");
        // A smooth ramp across the rings has no pair differences: the stratification removes
        // it, where an i.i.d. estimate would not.
        let ramp: Vec<f32> = (0..n)
            .map(|i| 1.0 + strat.stratum(i as u32).0 as f32)
            .collect();
        assert_eq!(relative_standard_error(&samples(&ramp, 1.0), &strat), 0.0);
        assert_eq!(
            relative_standard_error(&samples(&[0.0; 32], 1.0), &strat),
            0.0
        );
        assert!(relative_standard_error(&samples(&[1.0; 8], 1.0), &strat).is_infinite());
    }

    fn mean_err(se: &[f32], k: &[u32]) -> f32 {
        se.iter()
            .zip(k)
            .map(|(s, &k)| s * s / k as f32)
            .sum::<f32>()
            / se.len() as f32
    }

    #[test]
    fn allocation_meets_the_target_with_rounds_proportional_to_the_error() {
        let p = RefineParams {
            tolerance: 0.02,
            max_rounds: 8,
        };
        // Already under the target: one round everywhere, even for the noisier points.
        let calm = [0.01f32, 0.03, 0.005, 0.015];
        assert!(mean_err(&calm, &[1; 4]) <= 0.0004);
        assert_eq!(p.allocate(&calm), vec![1; 4]);
        // Uniformly twice the target: four rounds each.
        assert_eq!(p.allocate(&[0.04; 5]), vec![4; 5]);
        // Mixed: the target is met, noisier points get more rounds, none beyond the cap.
        let mixed = [0.01f32, 0.02, 0.04, 0.08, 0.06, 0.0, 0.03];
        let k = p.allocate(&mixed);
        assert!(mean_err(&mixed, &k) <= 0.0004 * 1.0001, "{k:?}");
        assert!(k.iter().all(|&r| (1..=8).contains(&r)));
        assert!(
            k[3] >= k[4] && k[4] >= k[2] && k[2] >= k[1] && k[1] >= k[0],
            "{k:?}"
        );
        assert_eq!(k[5], 1);
        // Unreachable: everything at the cap.
        assert_eq!(p.allocate(&[0.5; 3]), vec![8; 3]);
        // Non-finite estimates count as the largest finite one.
        let k = p.allocate(&[f32::INFINITY, 0.08, f32::NAN]);
        assert_eq!(k[0], k[1]);
        assert_eq!(k[2], k[1]);
        assert_eq!(RefineParams::OFF.allocate(&[10.0, 1.0]), vec![1, 1]);
        assert!(p.allocate(&[]).is_empty());
    }

    #[test]
    fn merging_averages_radiance_and_takes_the_harmonic_mean_distance() {
        let a = samples(&[1.0, 4.0], 1.0);
        let mut b = samples(&[3.0, 0.0], 3.0);
        b[1].radiance[3] = f32::INFINITY; // a miss
        let merged = |rounds: &[&[GatherSample]]| {
            let mut m = RoundMerge::new(rounds[0]);
            for r in &rounds[1..] {
                m.add(r);
            }
            m.finish()
        };
        let m = merged(&[&a, &b]);
        assert_eq!(m[0].l(), Vec3::splat(2.0));
        assert!((m[0].r() - 1.5).abs() < 1e-6); // 2 / (1 + 1/3)
        assert_eq!(m[1].l(), Vec3::splat(2.0));
        assert!((m[1].r() - 2.0).abs() < 1e-6); // 2 / (1 + 0)
        let misses = samples(&[1.0], f32::INFINITY);
        assert!(merged(&[&misses, &misses])[0].r().is_infinite());
        assert_eq!(merged(&[&a]), a);
        assert!(RoundMerge::new(&[]).finish().is_empty());
    }
}
