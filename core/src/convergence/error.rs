//! The per-pixel error estimate from the odd/even sample sums.
//!
//! Each pixel keeps `SUM_odd` and `SUM_even`, split by *sample index parity*, so with an even
//! sample count `n` both halves hold `n/2` independent samples. For independent samples
//! `E|m_o − m_e| = 2·sqrt(2/π)·SE(m) ≈ 1.6·SE(m)`: the half-mean difference is a noisy standard-error
//! estimate. Candela's metric is the relative form of that estimate, per channel:
//!
//! ```text
//! e_p = (1/3) Σ_c |m_o,c − m_e,c| / sqrt(m_c² + 0.01),      m = (m_o + m_e)/2
//! ```
//!
//! Why this metric: it is the per-pixel, per-channel term of DESIGN.md's relMSE
//! (`(x − r)² / (r² + 0.01)`) with the half-mean difference standing in for `x − r`, so
//! `E[e_p] ≈ 1.6 · sqrt(relMSE_p)` and a threshold `E` bounds each pixel's relMSE near
//! `(E/1.6)²`. The `0.01` keeps near-black pixels on an absolute scale (no endless sampling of
//! noise nobody sees) and bright pixels on a relative one (the light's anti-aliased edges do not
//! soak up the budget as they do under an absolute or `sqrt(m)`-normalised metric, which we tried
//! first). The tile's `max_diff` is the **max** over its pixels, so one noisy pixel keeps the
//! whole tile alive (the paper's choice, conservative on purpose).

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use crate::math;

/// The film record of one pixel (32 bytes, mirrors `FilmPixel` in WGSL): radiance sums of the
/// odd- and even-indexed samples in rgb; in w, the sums of the same samples' cache noise
/// ([`crate::integrator::PathState::cache_noise`], hybrid mode), which the halves share and
/// their difference cannot see ([`pixel_cache_relmse`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct FilmPixel {
    /// Sum over odd sample indices.
    pub odd: [f32; 4],
    /// Sum over even sample indices.
    pub even: [f32; 4],
}

impl FilmPixel {
    /// Odd sum as a vector.
    pub fn odd(&self) -> Vec3 {
        Vec3::new(self.odd[0], self.odd[1], self.odd[2])
    }
    /// Even sum as a vector.
    pub fn even(&self) -> Vec3 {
        Vec3::new(self.even[0], self.even[1], self.even[2])
    }
    /// The pixel mean after `n` samples.
    pub fn mean(&self, n: u32) -> Vec3 {
        if n == 0 {
            Vec3::ZERO
        } else {
            (self.odd() + self.even()) / n as f32
        }
    }
    /// Half-means `(m_odd, m_even)` after `n` samples (`n_even = ceil(n/2)`, `n_odd = floor(n/2)`).
    pub fn half_means(&self, n: u32) -> (Vec3, Vec3) {
        let n_even = n.div_ceil(2);
        let n_odd = n / 2;
        let mo = if n_odd > 0 {
            self.odd() / n_odd as f32
        } else {
            Vec3::ZERO
        };
        let me = if n_even > 0 {
            self.even() / n_even as f32
        } else {
            Vec3::ZERO
        };
        (mo, me)
    }
}

/// `e_p` of a pixel after `n` samples (see the module docs); +inf when `n < 2`.
#[inline]
pub fn pixel_error(p: &FilmPixel, n: u32) -> f32 {
    if n < 2 {
        return f32::INFINITY;
    }
    let (mo, me) = p.half_means(n);
    let d = (mo - me).abs();
    let m = (mo + me) * 0.5;
    let rel = |d: f32, m: f32| d / math::sqrt(m * m + 0.01);
    let e = (rel(d.x, m.x) + rel(d.y, m.y) + rel(d.z, m.z)) / 3.0;
    if e.is_nan() {
        f32::INFINITY
    } else {
        e
    }
}

/// Estimated relMSE contribution of a pixel: `Var(m) ≈ (m_o − m_e)²/4` per channel, divided by
/// `m² + 0.01` as in DESIGN.md's relMSE. Averaged over the image it predicts the relMSE that a
/// comparison with a noise-free reference would measure (variance only: bias is invisible).
pub fn pixel_relmse_estimate(p: &FilmPixel, n: u32) -> f32 {
    if n < 2 {
        return f32::INFINITY;
    }
    let (mo, me) = p.half_means(n);
    let m = p.mean(n);
    let d = mo - me;
    let v = d * d * 0.25;
    (v.x / (m.x * m.x + 0.01) + v.y / (m.y * m.y + 0.01) + v.z / (m.z * m.z + 0.01)) / 3.0
}

/// Estimated relMSE contribution of a pixel from the irradiance cache's frozen noise: every
/// sample of the pixel carries the same records' gather error, so the error of the mean is the
/// mean of the samples' cache noise `σ̄ = (w_odd + w_even)/n` (luminance), not `σ/√n`. Spread
/// over the channels in the pixel's own proportions (`σ_c = σ̄·m_c / Y(m)`), divided by
/// `m_c² + 0.01` as in [`pixel_relmse_estimate`]. 0 in pt mode.
pub fn pixel_cache_relmse(p: &FilmPixel, n: u32) -> f32 {
    if n == 0 {
        return 0.0;
    }
    let sd = (p.odd[3] + p.even[3]) / n as f32;
    if !(sd > 0.0) {
        return 0.0;
    }
    let m = p.mean(n);
    let y = crate::scene::lights::luminance(m);
    if !(y > 0.0) {
        return 0.0;
    }
    let s = m * (sd / y);
    let v = s * s;
    let r = (v.x / (m.x * m.x + 0.01) + v.y / (m.y * m.y + 0.01) + v.z / (m.z * m.z + 0.01)) / 3.0;
    if r.is_finite() {
        r
    } else {
        0.0
    }
}

/// One tile's sums of the two per-pixel error estimates over its image pixels, as a device
/// reduces them where the film lies ([`crate::device::Device::resolve_film`]; 16 bytes, the
/// words `film_resolve` writes in WGSL). The driver adds the tiles' sums in tile order.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct TileEstimateSums {
    /// Σ [`pixel_relmse_estimate`] over the tile's pixels where it is finite.
    pub relmse_sum: f32,
    /// The pixels in `relmse_sum`.
    pub relmse_pixels: u32,
    /// Σ [`pixel_cache_relmse`] over the tile's pixels (always finite).
    pub cache_sum: f32,
    /// The pixels in `cache_sum`: every image pixel of the tile.
    pub cache_pixels: u32,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn constant_pixel_has_zero_error() {
        let c = [0.3, 0.2, 0.1, 0.0];
        let p = FilmPixel {
            odd: c.map(|x| x * 8.0),
            even: c.map(|x| x * 8.0),
        };
        assert_eq!(pixel_error(&p, 16), 0.0);
        assert_eq!(pixel_relmse_estimate(&p, 16), 0.0);
        assert_eq!(pixel_error(&p, 1), f32::INFINITY);
    }

    #[test]
    fn cache_noise_is_the_mean_of_the_samples_noise_relative_to_the_pixel() {
        // A grey pixel of mean 0.5 over 8 samples, each with cache noise 0.05 (luminance).
        let p = FilmPixel {
            odd: [2.0, 2.0, 2.0, 0.2],
            even: [2.0, 2.0, 2.0, 0.2],
        };
        let want = 0.05f32 * 0.05 / (0.25 + 0.01);
        assert!((pixel_cache_relmse(&p, 8) - want).abs() <= 1e-6 * want);
        // The half-means agree: the variance estimate sees none of it.
        assert_eq!(pixel_relmse_estimate(&p, 8), 0.0);
        // No noise, no samples, a black pixel: 0.
        assert_eq!(pixel_cache_relmse(&FilmPixel::default(), 8), 0.0);
        assert_eq!(pixel_cache_relmse(&p, 0), 0.0);
        let black = FilmPixel {
            odd: [0.0, 0.0, 0.0, 0.2],
            even: [0.0; 4],
        };
        assert_eq!(pixel_cache_relmse(&black, 8), 0.0);
    }

    #[test]
    fn black_pixel_is_finite() {
        let p = FilmPixel::default();
        assert_eq!(pixel_error(&p, 32), 0.0);
    }
}
