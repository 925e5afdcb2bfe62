//! Neighbour clamping (Křivánek, Bouatouch, Pattanaik & Žára 2006, *Making radiance and
//! irradiance caching practical: adaptive caching and neighbor clamping*, EGSR; ALGORITHMS §9
//! "Radius safeguards"): `R_i ≤ R_j + |p_i − p_j|` for every pair, so that a record next to a
//! small-radius neighbour (one that saw nearby geometry) cannot reach over it.
//!
//! With batch placement all records exist before clamping, so one *Jacobi* pass computes the
//! exact closure: `R_i' = min(R_i, min_j R_j + d_ij)` from the unclamped radii already satisfies
//! `R_i' ≤ R_j' + d_ij` for all pairs, in both directions, because `d` obeys the triangle
//! inequality (`R_i' ≤ R_k + d_ik ≤ R_k + d_kj + d_ij = R_j' + d_ij` for the `k` that set
//! `R_j'`). The only neighbours that can bind satisfy `d_ij < R_i`; they are found in a dense
//! grid of record positions (cells of the median radius, records listed by cell), whose cells are
//! skipped when their nearest point and smallest radius cannot beat the bound found so far. A
//! pass reads only the old radii, so it parallelises (and runs on a GPU) unchanged, and it is
//! deterministic.

use alloc::vec;
use alloc::vec::Vec;

use glam::Vec3;

use super::bucket_lists::BucketLists;
use super::record::CacheRecord;
use crate::math;
use crate::parallel::{fill_with, Join, Serial};

/// Applies neighbour clamping to `records[i].position[3]` (the validity radius `R_i`). It may
/// take a radius below the record's `R⁻` (a neighbour's `R⁻` plus the distance bounds it).
/// Call it before building the lookup structures.
pub fn clamp_neighbours(records: &mut [CacheRecord]) {
    clamp_neighbours_with(records, &Serial);
}

/// Most cells the clamping grid has per record (the cell grows beyond the median radius to keep
/// to it).
const CELLS_PER_RECORD: f32 = 8.0;

/// [`clamp_neighbours`] with the records' new radii computed in parallel through `join` (the
/// same radii as the serial pass).
pub fn clamp_neighbours_with(records: &mut [CacheRecord], join: &dyn Join) {
    let n = records.len();
    if n < 2 {
        return;
    }
    let old: Vec<f32> = records.iter().map(|r| r.radius()).collect();
    let pos: Vec<Vec3> = records.iter().map(|r| r.p()).collect();
    let Some(grid) = CellGrid::new(&pos, &old, join) else {
        return;
    };
    let mut new = vec![0.0f32; n];
    fill_with(join, &mut new, 256, &|i| grid.clamped(&pos, &old, i));
    for (r, v) in records.iter_mut().zip(new) {
        r.position[3] = v;
    }
}

/// Record indices by cell of a dense grid over the records with finite positions.
struct CellGrid {
    lo: Vec3,
    cell: f32,
    inv_cell: f32,
    /// How far a record may lie outside its cell's box through rounding.
    pad: f32,
    dims: [u32; 3],
    /// The records of each cell (cells x fastest).
    lists: BucketLists,
    /// Smallest radius in each cell (infinity when empty).
    min_radius: Vec<f32>,
}

impl CellGrid {
    /// `None` when no record has a positive, finite radius (nothing to clamp). The cell of each
    /// record and the smallest radius of each cell are computed in pieces through `join`.
    fn new(pos: &[Vec3], radius: &[f32], join: &dyn Join) -> Option<CellGrid> {
        let valid = |i: usize| pos[i].is_finite();
        let mut sorted: Vec<f32> = (0..pos.len())
            .filter(|&i| valid(i) && radius[i] > 0.0 && radius[i].is_finite())
            .map(|i| radius[i])
            .collect();
        if sorted.is_empty() {
            return None;
        }
        // The median alone: the value at rank len/2 is the same whatever the order around it.
        let mid = sorted.len() / 2;
        sorted.select_nth_unstable_by(mid, f32::total_cmp);
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        for i in (0..pos.len()).filter(|&i| valid(i)) {
            lo = lo.min(pos[i]);
            hi = hi.max(pos[i]);
        }
        let extent = (hi - lo).max(Vec3::splat(f32::MIN_POSITIVE));
        // The median radius, grown until the grid has at most CELLS_PER_RECORD cells a record.
        let budget = (sorted.len() as f32 * CELLS_PER_RECORD).max(64.0);
        let mut cell = sorted[mid].max(extent.max_element() * 1e-6);
        let cells = |c: f32| {
            let d = extent / c + Vec3::ONE;
            d.x * d.y * d.z
        };
        if cells(cell) > budget {
            cell *= math::powf(cells(cell) / budget, 1.0 / 3.0);
            while cells(cell) > budget {
                cell *= 1.25;
            }
        }
        let dim = |e: f32| (math::floor(e / cell) as u32).saturating_add(1);
        let dims = [dim(extent.x), dim(extent.y), dim(extent.z)];
        let mut g = CellGrid {
            lo,
            cell,
            inv_cell: 1.0 / cell,
            pad: cell * 1e-3 + lo.abs().max(hi.abs()).max_element() * 1e-6,
            dims,
            lists: BucketLists::new(&[], 0),
            min_radius: Vec::new(),
        };
        // Records without a finite position get no cell (a key past the last one).
        let cells = (dims[0] * dims[1] * dims[2]) as usize;
        let mut cell_of = vec![0u32; pos.len()];
        fill_with(join, &mut cell_of, 1024, &|i| {
            if valid(i) {
                g.cell_index(pos[i])
            } else {
                u32::MAX
            }
        });
        let lists = BucketLists::new(&cell_of, cells);
        let mut min_radius = vec![0.0f32; cells];
        fill_with(join, &mut min_radius, 4096, &|c| {
            lists
                .get(c)
                .iter()
                .fold(f32::INFINITY, |m, &i| m.min(radius[i as usize]))
        });
        g.lists = lists;
        g.min_radius = min_radius;
        Some(g)
    }

    /// Cell coordinate of `v` along each axis, clamped into the grid.
    fn coords(&self, v: Vec3) -> [u32; 3] {
        let c = (v - self.lo) * self.inv_cell;
        let at = |x: f32, d: u32| (math::floor(x.max(0.0)) as u32).min(d - 1);
        [
            at(c.x, self.dims[0]),
            at(c.y, self.dims[1]),
            at(c.z, self.dims[2]),
        ]
    }

    fn cell_index(&self, p: Vec3) -> u32 {
        let [x, y, z] = self.coords(p);
        self.flat(x, y, z)
    }

    /// The index of cell `(x, y, z)`.
    fn flat(&self, x: u32, y: u32, z: u32) -> u32 {
        (z * self.dims[1] + y) * self.dims[0] + x
    }

    /// `min(R_i, min_j R_j + d_ij)` over the other records with a finite position (`R_i` itself
    /// for a record without a positive radius or a finite position).
    fn clamped(&self, pos: &[Vec3], old: &[f32], i: usize) -> f32 {
        let ri = old[i];
        if !(ri > 0.0) || !pos[i].is_finite() {
            return ri;
        }
        let p = pos[i];
        let mut best = ri;
        let a = self.coords(p - Vec3::splat(ri));
        let b = self.coords(p + Vec3::splat(ri));
        let (cell, pad) = (self.cell, Vec3::splat(self.pad));
        for z in a[2]..=b[2] {
            for y in a[1]..=b[1] {
                for x in a[0]..=b[0] {
                    let c = self.flat(x, y, z) as usize;
                    // Nothing in the cell can beat `best`: its smallest radius plus the distance
                    // to its nearest point is already as large. (The box is padded for records
                    // that rounding put in this cell from just outside it, so that skipping
                    // never changes the minimum.)
                    let c_lo = self.lo + Vec3::new(x as f32, y as f32, z as f32) * cell;
                    let nearest = p.clamp(c_lo - pad, c_lo + Vec3::splat(cell) + pad);
                    if self.min_radius[c] + p.distance(nearest) >= best {
                        continue;
                    }
                    for &j in self.lists.get(c) {
                        let j = j as usize;
                        if j != i {
                            best = best.min(old[j] + p.distance(pos[j]));
                        }
                    }
                }
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::random_set;
    use super::*;
    use crate::parallel::ReversedJoin;

    /// The definition, pair by pair: `min(R_i, min_{j≠i} R_j + d_ij)`.
    fn brute_force(recs: &[CacheRecord]) -> Vec<f32> {
        (0..recs.len())
            .map(|i| {
                let ri = recs[i].radius();
                if !(ri > 0.0) {
                    return ri;
                }
                (0..recs.len()).filter(|&j| j != i).fold(ri, |b, j| {
                    b.min(recs[j].radius() + recs[i].p().distance(recs[j].p()))
                })
            })
            .collect()
    }

    #[test]
    fn clamping_equals_the_pairwise_definition_bit_for_bit() {
        // Random sets at three offsets from the origin (far ones round cell boxes most), with
        // radii from tiny to a whole-scene one and a tight cluster: the grid's cell skipping
        // must never change the minimum.
        for (seed, offset) in [(1u32, 0.0f32), (2, 1e3), (3, -3e4)] {
            let mut recs = random_set(1500, seed);
            for (i, r) in recs.iter_mut().enumerate() {
                r.position[0] += offset;
                r.position[1] -= offset * 0.5;
                if i % 53 == 0 {
                    r.position[3] = 1e-4;
                }
                if i % 211 == 0 {
                    r.position[3] = 10.0;
                }
                if i % 7 == 0 {
                    let c = r.p() * 1e-3 + Vec3::new(offset + 1.0, 1.0 - offset * 0.5, 0.0);
                    r.position[..3].copy_from_slice(&c.to_array());
                }
            }
            let want = brute_force(&recs);
            for join in [&Serial as &dyn Join, &ReversedJoin(4)] {
                let mut got = recs.clone();
                clamp_neighbours_with(&mut got, join);
                for (i, (g, w)) in got.iter().zip(&want).enumerate() {
                    assert_eq!(g.radius().to_bits(), w.to_bits(), "seed {seed}, record {i}");
                }
            }
        }
    }

    #[test]
    fn irradiance_neighbour_clamping_property() {
        let mut recs = random_set(2000, 3);
        // A few tiny radii (records in corners) among the big ones.
        for i in (0..recs.len()).step_by(97) {
            recs[i].position[3] = 0.005;
        }
        let before: Vec<f32> = recs.iter().map(|r| r.radius()).collect();
        let violations = |recs: &[CacheRecord]| {
            let mut v = 0;
            for a in recs {
                for b in recs {
                    if a.radius() > b.radius() + a.p().distance(b.p()) + 1e-5 {
                        v += 1;
                    }
                }
            }
            v
        };
        assert!(violations(&recs) > 100, "the test set must need clamping");
        clamp_neighbours(&mut recs);
        assert_eq!(violations(&recs), 0);
        let mut shrunk = 0;
        for (r, b) in recs.iter().zip(&before) {
            assert!(r.radius() <= *b);
            shrunk += (r.radius() < *b) as u32;
        }
        assert!(shrunk > 50);
        // Idempotent: a second pass changes nothing.
        let once: Vec<f32> = recs.iter().map(|r| r.radius()).collect();
        clamp_neighbours(&mut recs);
        let twice: Vec<f32> = recs.iter().map(|r| r.radius()).collect();
        for (a, b) in once.iter().zip(&twice) {
            assert!((a - b).abs() <= 1e-6 * a);
        }
    }
}
