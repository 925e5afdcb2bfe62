//! Stratified cosine-weighted gather directions (Ward, Rubinstein & Clear 1988), laid out in
//! coherent warps (PAPER §5.2: "rays from one point are packed into coherent groups of 32·k").
//!
//! The hemisphere is cut into `M` rings (`j`, polar) × `N` sectors (`k`, azimuth) of equal
//! projected solid angle: `θ_j = asin sqrt((j+ξ₁)/M)`, `φ_k = 2π(k+ξ₂)/N`. Every ray index maps to
//! one stratum. Ray indices are grouped in warps of 32; each warp covers a compact `bj × bk` block
//! of strata (`bj·bk = 32`, the block shape chosen so that its polar and azimuthal extents are
//! about equal), traversed in a serpentine so that neighbouring lanes are neighbouring strata. A
//! warp therefore traces a tight cone instead of a whole ring.

use glam::Vec3;

use crate::math;
use crate::sampling::rng::{pcg_hash, to_unit_float};
use crate::sampling::warp::Frame;

/// Lanes in one coherent ray group (one warp).
pub const WARP: u32 = 32;

/// `M × N` strata per cache point: `M` polar rings, `N` azimuthal sectors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stratification {
    /// Polar rings (`j = 0..M`, `j = 0` around the normal).
    pub m: u32,
    /// Azimuthal sectors (`k = 0..N`).
    pub n: u32,
}

impl Default for Stratification {
    /// `M = 8, N = 32`: 256 rays = 8 warps (ALGORITHMS §9).
    fn default() -> Self {
        Stratification { m: 8, n: 32 }
    }
}

impl Stratification {
    /// `M × N` strata; `None` unless both are > 0 and `M·N` is a multiple of 32.
    pub fn new(m: u32, n: u32) -> Option<Stratification> {
        (m > 0 && n > 0 && (m * n) & (WARP - 1) == 0).then_some(Stratification { m, n })
    }

    /// Rays per point, `M·N`.
    #[inline]
    pub fn rays(&self) -> u32 {
        self.m * self.n
    }

    /// The `(bj, bk)` block of strata one warp covers. `bj | M`, `bk | N`, `bj·bk = 32` whenever
    /// `M·N` is a multiple of 32 (then `v₂(M) + v₂(N) ≥ 5`, so such a split exists); among the
    /// splits, the one whose polar extent `bj/M · π/2` is closest to its azimuthal arc
    /// `bk/N · 2π · sin 45°`. Otherwise one ring per group (`(1, N)`).
    pub fn block(&self) -> (u32, u32) {
        let mut best = (1, self.n);
        let mut best_cost = f32::INFINITY;
        for a in 0..=5u32 {
            let (bj, bk) = (1u32 << a, 1u32 << (5 - a));
            if self.m & (bj - 1) != 0 || self.n & (bk - 1) != 0 {
                continue;
            }
            let polar = bj as f32 / self.m as f32 * core::f32::consts::FRAC_PI_2;
            let azim = bk as f32 / self.n as f32
                * core::f32::consts::TAU
                * core::f32::consts::FRAC_1_SQRT_2;
            let cost = (polar / azim).max(azim / polar);
            if cost < best_cost {
                best_cost = cost;
                best = (bj, bk);
            }
        }
        best
    }

    /// The stratum `(j, k)` of ray index `ray` (`ray < M·N`).
    pub fn stratum(&self, ray: u32) -> (u32, u32) {
        let (bj, bk) = self.block();
        let lanes = bj * bk;
        let (g, l) = (ray / lanes, ray % lanes);
        let blocks_k = self.n / bk;
        let (gj, gk) = (g / blocks_k, g % blocks_k);
        let dj = l / bk;
        let r = l % bk;
        // Serpentine inside the block: odd rows run backwards, so lane l and l+1 always touch.
        let dk = if dj % 2 == 1 { bk - 1 - r } else { r };
        (gj * bj + dj, gk * bk + dk)
    }

    /// The ray index of stratum `(j, k)`; the inverse of [`Stratification::stratum`].
    pub fn ray_index(&self, j: u32, k: u32) -> u32 {
        let (bj, bk) = self.block();
        let blocks_k = self.n / bk;
        let (gj, dj) = (j / bj, j % bj);
        let (gk, dk) = (k / bk, k % bk);
        let r = if dj % 2 == 1 { bk - 1 - dk } else { dk };
        (gj * blocks_k + gk) * (bj * bk) + dj * bk + r
    }

    /// Cosine-weighted direction of ray `ray` in the local frame (z = normal), jittered inside its
    /// stratum by `(u1, u2) ∈ [0,1)²`: `θ = asin sqrt((j+u1)/M)`, `φ = 2π(k+u2)/N`.
    pub fn direction(&self, ray: u32, u1: f32, u2: f32) -> Vec3 {
        let (j, k) = self.stratum(ray);
        let s2 = ((j as f32 + u1) / self.m as f32).min(1.0);
        let sin_t = math::sqrt(s2);
        let cos_t = math::sqrt((1.0 - s2).max(0.0));
        let phi = core::f32::consts::TAU * (k as f32 + u2) / self.n as f32;
        Vec3::new(sin_t * math::cos(phi), sin_t * math::sin(phi), cos_t)
    }

    /// [`Stratification::direction`] in world space, in the frame `Frame::new(normal)` that
    /// [`crate::irradiance::build_record`] assumes. `normal` must be unit length.
    pub fn world_direction(&self, normal: Vec3, ray: u32, u1: f32, u2: f32) -> Vec3 {
        Frame::new(normal).to_world(self.direction(ray, u1, u2))
    }
}

/// The stratum jitter `(u1, u2)` of ray `ray` of cache point `point` for a frame `seed`
/// (counter-based PCG hash, so any device reproduces it).
pub fn jitter(seed: u32, point: u32, ray: u32) -> (f32, f32) {
    let k = pcg_hash(pcg_hash(seed ^ 0x1C0F_FEE5) ^ point);
    let a = pcg_hash(k ^ (ray << 1));
    let b = pcg_hash(k ^ ((ray << 1) | 1));
    (to_unit_float(a), to_unit_float(b))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn irradiance_strata_are_a_bijection() {
        for (m, n) in [
            (8, 32),
            (4, 8),
            (16, 64),
            (3, 32),
            (6, 16),
            (32, 1),
            (1, 32),
            (12, 8),
        ] {
            let s = Stratification::new(m, n).unwrap();
            let (bj, bk) = s.block();
            assert_eq!(bj * bk, 32, "{m}x{n}");
            let mut seen = alloc::vec![false; (m * n) as usize];
            for ray in 0..s.rays() {
                let (j, k) = s.stratum(ray);
                assert!(j < m && k < n);
                assert_eq!(s.ray_index(j, k), ray);
                assert!(!core::mem::replace(&mut seen[(j * n + k) as usize], true));
            }
        }
        assert!(Stratification::new(5, 5).is_none());
    }

    #[test]
    fn irradiance_warps_are_coherent_and_lanes_adjacent() {
        let s = Stratification::default();
        assert_eq!(s.block(), (4, 8));
        for ray in 0..s.rays() {
            // Neighbouring lanes of one warp are neighbouring strata.
            if ray % WARP != WARP - 1 {
                let (j0, k0) = s.stratum(ray);
                let (j1, k1) = s.stratum(ray + 1);
                assert_eq!(j0.abs_diff(j1) + k0.abs_diff(k1), 1, "ray {ray}");
            }
        }
        // Every warp spans a cone much tighter than a ring (which spans 180°).
        for w in 0..s.rays() / WARP {
            let dirs: alloc::vec::Vec<Vec3> = (0..WARP)
                .map(|l| s.direction(w * WARP + l, 0.5, 0.5))
                .collect();
            let mut min_cos = 1.0f32;
            for a in &dirs {
                for b in &dirs {
                    min_cos = min_cos.min(a.dot(*b));
                }
            }
            assert!(
                min_cos > math::cos(100f32.to_radians()),
                "warp {w}: {min_cos}"
            );
        }
    }

    #[test]
    fn irradiance_directions_are_cosine_distributed() {
        let s = Stratification::new(8, 32).unwrap();
        let mut mean_cos = 0.0f64;
        let mut count = 0;
        for p in 0..64 {
            for ray in 0..s.rays() {
                let (u1, u2) = jitter(7, p, ray);
                let d = s.direction(ray, u1, u2);
                assert!((d.length() - 1.0).abs() < 1e-5 && d.z >= 0.0);
                let (j, k) = s.stratum(ray);
                let s2 = 1.0 - d.z * d.z;
                assert!(s2 * 8.0 >= j as f32 - 1e-4 && s2 * 8.0 <= (j + 1) as f32 + 1e-4);
                let mut phi = math::atan2(d.y, d.x);
                if phi < 0.0 {
                    phi += core::f32::consts::TAU;
                }
                let kk = phi / core::f32::consts::TAU * 32.0;
                assert!(kk >= k as f32 - 1e-3 && kk <= (k + 1) as f32 + 1e-3);
                mean_cos += d.z as f64;
                count += 1;
            }
        }
        // E[cos θ] under the cosine density is 2/3.
        assert!((mean_cos / count as f64 - 2.0 / 3.0).abs() < 2e-3);
        let n = Vec3::new(0.3, -0.5, 0.8).normalize();
        let w = s.world_direction(n, 3, 0.5, 0.5);
        assert!((w.dot(n) - s.direction(3, 0.5, 0.5).z).abs() < 1e-5);
    }
}
