//! Neighbour clamping (Křivánek, Bouatouch, Pattanaik & Žára 2006, *Making radiance and
//! irradiance caching practical: adaptive caching and neighbor clamping*, EGSR; ALGORITHMS §9
//! "Radius safeguards"): `R_i ≤ R_j + |p_i − p_j|` for every pair, so that a record next to a
//! small-radius neighbour (one that saw nearby geometry) cannot reach over it.
//!
//! With batch placement all records exist before clamping, so one *Jacobi* pass computes the
//! exact closure: `R_i' = min(R_i, min_j R_j + d_ij)` from the unclamped radii already satisfies
//! `R_i' ≤ R_j' + d_ij` for all pairs, in both directions, because `d` obeys the triangle
//! inequality (`R_i' ≤ R_k + d_ik ≤ R_k + d_kj + d_ij = R_j' + d_ij` for the `k` that set
//! `R_j'`). The only neighbours that can bind satisfy `d_ij < R_i`; they are found with a
//! uniform hash grid of record positions. A pass reads only the old radii, so it parallelises
//! (and runs on a GPU) unchanged, and it is deterministic.

use alloc::vec;
use alloc::vec::Vec;

use glam::Vec3;
use hashbrown::HashMap;

use super::record::CacheRecord;
use crate::math;
use crate::parallel::{fill_with, Join, Serial};

/// Applies neighbour clamping to `records[i].position[3]` (the validity radius `R_i`). It may
/// take a radius below the record's `R⁻` (a neighbour's `R⁻` plus the distance bounds it).
/// Call it before building the lookup structures.
pub fn clamp_neighbours(records: &mut [CacheRecord]) {
    clamp_neighbours_with(records, &Serial);
}

/// [`clamp_neighbours`] with the records' new radii computed in parallel through `join` (the
/// same radii as the serial pass).
pub fn clamp_neighbours_with(records: &mut [CacheRecord], join: &dyn Join) {
    let n = records.len();
    if n < 2 {
        return;
    }
    let old: Vec<f32> = records.iter().map(|r| r.radius()).collect();
    let pos: Vec<Vec3> = records.iter().map(|r| r.p()).collect();
    let mut sorted: Vec<f32> = old.iter().copied().filter(|r| *r > 0.0).collect();
    if sorted.is_empty() {
        return;
    }
    sorted.sort_unstable_by(f32::total_cmp);
    let cell = sorted[sorted.len() / 2];
    let key = |p: Vec3| -> (i32, i32, i32) {
        (
            math::floor(p.x / cell) as i32,
            math::floor(p.y / cell) as i32,
            math::floor(p.z / cell) as i32,
        )
    };
    let mut grid: HashMap<(i32, i32, i32), Vec<u32>> = HashMap::new();
    for (i, p) in pos.iter().enumerate() {
        grid.entry(key(*p)).or_default().push(i as u32);
    }
    let mut new = vec![0.0f32; n];
    let clamped = |i: usize| -> f32 {
        let ri = old[i];
        if !(ri > 0.0) {
            return ri;
        }
        let mut best = ri;
        let mut visit = |j: usize| {
            if j != i {
                best = best.min(old[j] + pos[i].distance(pos[j]));
            }
        };
        let a = key(pos[i] - Vec3::splat(ri));
        let b = key(pos[i] + Vec3::splat(ri));
        let cells = (b.0 - a.0 + 1) as u64 * (b.1 - a.1 + 1) as u64 * (b.2 - a.2 + 1) as u64;
        if cells > n as u64 {
            (0..n).for_each(&mut visit);
        } else {
            for z in a.2..=b.2 {
                for y in a.1..=b.1 {
                    for x in a.0..=b.0 {
                        if let Some(list) = grid.get(&(x, y, z)) {
                            for &j in list {
                                visit(j as usize);
                            }
                        }
                    }
                }
            }
        }
        best
    };
    fill_with(join, &mut new, 256, &clamped);
    for (r, v) in records.iter_mut().zip(new) {
        r.position[3] = v;
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_util::random_set;
    use super::*;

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
