//! A gather whose rounds are merged where its samples are: the host twin of a device that keeps
//! the merged sums next to the gather paths and sends back only records.
//!
//! The cache phase gathers a batch of points in rounds ([`super::RefineParams`]): round 0 for
//! every point, then, round by round, the points whose first round asks for more. Only the
//! first round's error estimate ([`FirstRound`]) and the finished records have to reach the
//! host; the samples in between are summed ray by ray ([`RoundMerge`]). A GPU does that in
//! device memory (`Device::gather_begin`, `gather_rounds`, `gather_end`); the default
//! implementations of those methods do it here, through [`GatherRounds`], with the samples of
//! `Device::gather`. Both sum the rounds in the same order, so a device's merged records agree
//! with these up to the rounding of its own arithmetic.

use alloc::vec::Vec;

use super::placement::CachePoint;
use super::record::{build_record_in, CacheRecord, GatherSample, RecordBasis, RecordParams};
use super::refine::{relative_standard_error, RoundMerge};
use super::stratify::Stratification;
use crate::parallel::{fill_with, for_each_piece_mut, Join, Serial};
use crate::scene::lights::luminance;

/// What the refinement needs to know about a point's first gather round.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FirstRound {
    /// The relative standard error of the round's irradiance estimate
    /// ([`relative_standard_error`]).
    pub relative_error: f32,
    /// Its indirect irradiance in luminance, `π · mean Y(L)` (samples summed in ray order).
    pub indirect_luminance: f32,
}

impl FirstRound {
    /// The statistics of one point's round, `samples[i]` being ray `i` of `strat`.
    pub fn of(samples: &[GatherSample], strat: &Stratification) -> FirstRound {
        let y = samples.iter().map(|g| luminance(g.l())).sum::<f32>();
        FirstRound {
            relative_error: relative_standard_error(samples, strat),
            indirect_luminance: core::f32::consts::PI * y / samples.len().max(1) as f32,
        }
    }

    /// The error this round passes on to the pixels its record covers: the relative error
    /// scaled by the share of indirect light in the point's whole irradiance (direct
    /// `y_direct` + indirect, in luminance).
    pub fn weighed_error(&self, y_direct: f32) -> f32 {
        let y_ind = self.indirect_luminance;
        let share = if y_ind > 0.0 {
            y_ind / (y_ind + y_direct.max(0.0))
        } else {
            0.0
        };
        self.relative_error * share
    }
}

/// The host's merged gather: the points of the batch and each one's [`RoundMerge`]. The default
/// `Device::gather_begin`, `gather_rounds` and `gather_end` keep their state here; a device that
/// merges on its own side leaves it empty.
pub struct GatherRounds<'a> {
    join: &'a dyn Join,
    strat: Option<Stratification>,
    points: Vec<CachePoint>,
    merges: Vec<RoundMerge>,
}

impl<'a> GatherRounds<'a> {
    /// An empty merge whose host work (merging, records) runs on `join`'s threads.
    pub fn new(join: &'a dyn Join) -> GatherRounds<'a> {
        GatherRounds {
            join,
            strat: None,
            points: Vec::new(),
            merges: Vec::new(),
        }
    }

    /// An empty merge on the calling thread.
    pub fn serial() -> GatherRounds<'static> {
        GatherRounds::new(&Serial)
    }

    /// Points of the batch begun last (0 before [`GatherRounds::begin`]).
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether no batch is begun (or it has no points).
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Rounds merged so far for point `i` of the batch.
    pub fn rounds(&self, i: usize) -> u32 {
        self.merges.get(i).map_or(0, RoundMerge::rounds)
    }

    /// Starts a batch from round 0 of `points` (`samples`: `strat.rays()` per point,
    /// point-major) and writes each point's [`FirstRound`] to `first` (or none, when `first` is
    /// empty).
    ///
    /// Panics unless `samples` matches `points` and `first` is empty or matches them too.
    pub fn begin(
        &mut self,
        points: &[CachePoint],
        strat: &Stratification,
        samples: &[GatherSample],
        first: &mut [FirstRound],
    ) {
        let rays = strat.rays() as usize;
        assert_eq!(samples.len(), points.len() * rays, "one sample per ray");
        assert!(
            first.is_empty() || first.len() == points.len(),
            "one FirstRound per point, or none"
        );
        self.strat = Some(*strat);
        self.points = points.to_vec();
        self.merges = Vec::with_capacity(points.len());
        self.merges.resize(points.len(), RoundMerge::new(&[]));
        for_each_piece_mut(self.join, &mut self.merges, 16, &|off, piece| {
            for (k, m) in piece.iter_mut().enumerate() {
                let i = off + k;
                *m = RoundMerge::new(&samples[i * rays..(i + 1) * rays]);
            }
        });
        // (Nothing to fill when no statistics are asked for.)
        fill_with(self.join, first, 64, &|i| {
            FirstRound::of(&samples[i * rays..(i + 1) * rays], strat)
        });
    }

    /// Adds more rounds: `samples` holds `rays` samples for each of `owners`, the batch's point
    /// each round belongs to. A point's rounds are added in the order they come (a device
    /// merging on its own side asks for them to be consecutive, so that one pass over them
    /// keeps that order).
    ///
    /// Panics if an owner is out of range or `samples` does not match.
    pub fn add(&mut self, owners: &[u32], samples: &[GatherSample]) {
        let Some(strat) = self.strat else {
            assert!(owners.is_empty(), "GatherRounds::add before begin");
            return;
        };
        let rays = strat.rays() as usize;
        assert_eq!(samples.len(), owners.len() * rays, "one sample per ray");
        let n = self.merges.len();
        // The rounds of point i are order[starts[i]..starts[i + 1]] (a counting sort by owner
        // that keeps the given order within a point).
        let mut starts = alloc::vec![0usize; n + 1];
        for &o in owners {
            assert!((o as usize) < n, "owner {o} of a batch of {n} points");
            starts[o as usize + 1] += 1;
        }
        for i in 0..n {
            starts[i + 1] += starts[i];
        }
        let mut fill = starts.clone();
        let mut order = alloc::vec![0usize; owners.len()];
        for (s, &o) in owners.iter().enumerate() {
            order[fill[o as usize]] = s;
            fill[o as usize] += 1;
        }
        for_each_piece_mut(self.join, &mut self.merges, 16, &|off, piece| {
            for (k, m) in piece.iter_mut().enumerate() {
                let i = off + k;
                for &s in &order[starts[i]..starts[i + 1]] {
                    m.add(&samples[s * rays..(s + 1) * rays]);
                }
            }
        });
    }

    /// The records of the batch's points from every round merged ([`build_record_in`]), and
    /// ends the batch.
    ///
    /// Panics unless `out` has one record per point.
    pub fn finish(&mut self, rp: &RecordParams, out: &mut [CacheRecord]) {
        assert_eq!(out.len(), self.points.len(), "one record per point");
        if let Some(strat) = self.strat {
            let basis = RecordBasis::new(&strat, rp);
            let (points, merges) = (&self.points, &self.merges);
            fill_with(self.join, out, 16, &|i| {
                build_record_in(&basis, &points[i], &merges[i].finish(), rp)
            });
        }
        self.strat = None;
        self.points.clear();
        self.merges.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::irradiance::placement::POINT_QUADTREE;
    use alloc::vec;
    use glam::Vec3;

    fn point(i: u32) -> CachePoint {
        CachePoint {
            position: [i as f32, 0.5, -1.0, 0.01],
            normal: [0.0, 1.0, 0.0, 0.0],
            pixel: [i, 0, i, POINT_QUADTREE],
        }
    }

    /// A deterministic, uneven round of point `p`: radiance and distance vary by ray and round.
    fn round(p: u32, r: u32, rays: usize) -> Vec<GatherSample> {
        (0..rays as u32)
            .map(|k| {
                let v = ((p * 7 + r * 13 + k * 29) % 17) as f32 / 8.0;
                let d = if (k + r).is_multiple_of(5) {
                    f32::INFINITY
                } else {
                    0.5 + v
                };
                GatherSample::new(Vec3::new(v, 0.5 * v, 0.25), d)
            })
            .collect()
    }

    #[test]
    fn rounds_merge_into_the_records_of_round_merge() {
        let strat = Stratification::new(4, 8).unwrap();
        let rays = strat.rays() as usize;
        let points: Vec<CachePoint> = (0..5).map(point).collect();
        let first: Vec<GatherSample> = (0..5).flat_map(|p| round(p, 0, rays)).collect();
        let mut g = GatherRounds::serial();
        let mut stats = vec![FirstRound::default(); 5];
        g.begin(&points, &strat, &first, &mut stats);
        assert_eq!(g.len(), 5);
        for p in 0..5 {
            let want = FirstRound::of(&first[p * rays..(p + 1) * rays], &strat);
            assert_eq!(stats[p], want);
        }
        // Round 1 for points 4, 1 and 3 (any order) in one call, round 2 for point 1 in the next;
        // then rounds 2 and 3 of point 4 and round 3 of point 1 in one call.
        let r1: Vec<GatherSample> = [4, 1, 3].iter().flat_map(|&p| round(p, 1, rays)).collect();
        g.add(&[4, 1, 3], &r1);
        g.add(&[1], &round(1, 2, rays));
        let r23: Vec<GatherSample> = [(4, 2), (4, 3), (1, 3)]
            .iter()
            .flat_map(|&(p, r)| round(p, r, rays))
            .collect();
        g.add(&[4, 4, 1], &r23);
        assert_eq!(
            (0..5).map(|i| g.rounds(i)).collect::<Vec<_>>(),
            [1, 4, 1, 2, 4]
        );
        let rp = RecordParams::default();
        let mut out = vec![CacheRecord::default(); 5];
        g.finish(&rp, &mut out);
        assert!(g.is_empty());
        let basis = RecordBasis::new(&strat, &rp);
        for p in 0..5u32 {
            let mut m = RoundMerge::new(&round(p, 0, rays));
            let extra: &[u32] = match p {
                1 => &[1, 2, 3],
                3 => &[1],
                4 => &[1, 2, 3],
                _ => &[],
            };
            for &r in extra {
                m.add(&round(p, r, rays));
            }
            let want = build_record_in(&basis, &points[p as usize], &m.finish(), &rp);
            assert_eq!(out[p as usize], want, "point {p}");
        }
    }

    #[test]
    fn a_batch_without_first_round_statistics_gives_the_same_records() {
        let strat = Stratification::new(4, 8).unwrap();
        let rays = strat.rays() as usize;
        let points: Vec<CachePoint> = (0..3).map(point).collect();
        let first: Vec<GatherSample> = (0..3).flat_map(|p| round(p, 0, rays)).collect();
        let rp = RecordParams::default();
        let records = |stats: &mut [FirstRound]| {
            let mut g = GatherRounds::serial();
            g.begin(&points, &strat, &first, stats);
            g.add(&[2], &round(2, 1, rays));
            let mut out = vec![CacheRecord::default(); 3];
            g.finish(&rp, &mut out);
            out
        };
        let mut stats = vec![FirstRound::default(); 3];
        assert_eq!(records(&mut []), records(&mut stats));
    }

    #[test]
    #[should_panic(expected = "one FirstRound per point, or none")]
    fn statistics_are_one_per_point_or_none() {
        let strat = Stratification::new(4, 8).unwrap();
        let rays = strat.rays() as usize;
        let points: Vec<CachePoint> = (0..3).map(point).collect();
        let first: Vec<GatherSample> = (0..3).flat_map(|p| round(p, 0, rays)).collect();
        let mut stats = vec![FirstRound::default(); 2];
        GatherRounds::serial().begin(&points, &strat, &first, &mut stats);
    }

    #[test]
    #[should_panic(expected = "owner 2 of a batch of 2 points")]
    fn owners_must_be_points_of_the_batch() {
        let strat = Stratification::new(4, 8).unwrap();
        let rays = strat.rays() as usize;
        let mut g = GatherRounds::serial();
        let mut stats = vec![FirstRound::default(); 2];
        g.begin(
            &[point(0), point(1)],
            &strat,
            &round(0, 0, 2 * rays),
            &mut stats,
        );
        g.add(&[1, 2], &round(1, 1, 2 * rays));
    }

    #[test]
    fn weighed_error_scales_by_the_indirect_share() {
        let f = FirstRound {
            relative_error: 0.1,
            indirect_luminance: 1.0,
        };
        assert_eq!(f.weighed_error(0.0), 0.1);
        assert!((f.weighed_error(3.0) - 0.025).abs() < 1e-7);
        assert_eq!(FirstRound::default().weighed_error(1.0), 0.0);
    }
}
