//! Shared helpers of the irradiance tests.

use alloc::vec::Vec;

use glam::Vec3;

use super::record::CacheRecord;
use crate::math;
use crate::sampling::rng::{pcg_hash, to_unit_float};

/// Random records on three planes with radii over several octaves, and random queries
/// on and near the planes.
pub fn random_set(n: usize, seed: u32) -> Vec<CacheRecord> {
    let mut s = seed;
    let mut r = move || {
        s = pcg_hash(s);
        to_unit_float(s)
    };
    (0..n)
        .map(|_| {
            let plane = (r() * 3.0) as usize;
            let (u, v) = (r() * 4.0, r() * 4.0);
            let (p, nrm) = match plane {
                0 => (Vec3::new(u, v, 0.0), Vec3::Z),
                1 => (Vec3::new(0.0, u, v), Vec3::X),
                _ => (Vec3::new(u, 0.0, v), Vec3::Y),
            };
            let rad = 0.05 * math::powf(2.0, r() * 4.0);
            let e = Vec3::new(r(), r(), r()) + Vec3::splat(0.1);
            let mut rec = CacheRecord::constant(p, nrm, e, rad);
            rec.set_gradients(
                0,
                Vec3::new(r(), r(), r()) * 0.1,
                Vec3::new(r(), r(), 0.0) * 0.2,
            );
            rec
        })
        .collect()
}
