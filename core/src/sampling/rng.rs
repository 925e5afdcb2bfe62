//! The counter-based generator (PCG hash, Jarzynski & Olano 2020, *Hash functions for GPU
//! rendering*, JCGT 9(3)).

/// One round of the PCG output permutation (`pcg` in Jarzynski & Olano).
#[inline(always)]
pub fn pcg_hash(v: u32) -> u32 {
    let state = v.wrapping_mul(747796405).wrapping_add(2891336453);
    let word = ((state >> ((state >> 28).wrapping_add(4))) ^ state).wrapping_mul(277803737);
    (word >> 22) ^ word
}

/// Maps 32 random bits to a float in [0, 1) with 24 bits of precision.
#[inline(always)]
pub fn to_unit_float(bits: u32) -> f32 {
    (bits >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Which random dimension of a path vertex a number is for. The numbering is part of the
/// cross-backend contract: WGSL uses the same constants.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum Dim {
    /// Reserved: the sub-pixel position was drawn here; it now comes from [`pixel_jitter`].
    PixelX = 0,
    /// Reserved, as [`Dim::PixelX`].
    PixelY = 1,
    /// Lens u.
    LensU = 2,
    /// Lens v.
    LensV = 3,
    /// Shutter time.
    Time = 4,
    /// BSDF sample, first number.
    Bsdf0 = 5,
    /// BSDF sample, second number.
    Bsdf1 = 6,
    /// BSDF sample, lobe choice (dielectric reflect/refract).
    Bsdf2 = 7,
    /// Russian roulette.
    Roulette = 8,
    /// First of the light-sample numbers: shadow ray `k` uses `Light + 3k .. Light + 3k + 2`.
    Light = 16,
}

/// The random-number stream of one path: (seed, pixel, sample) are fixed, (bounce, dimension)
/// index the numbers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PathRng {
    key: u32,
}

impl PathRng {
    /// The stream of sample `sample` of pixel `pixel` (row-major `y·width + x`) for `seed`.
    #[inline]
    pub fn new(seed: u32, pixel: u32, sample: u32) -> PathRng {
        let k = pcg_hash(seed ^ 0x9E37_79B9);
        let k = pcg_hash(k ^ pixel);
        PathRng {
            key: pcg_hash(k ^ sample),
        }
    }
    /// The raw key (what a GPU path state stores).
    pub fn key(&self) -> u32 {
        self.key
    }
    /// A stream from a stored key.
    pub fn from_key(key: u32) -> PathRng {
        PathRng { key }
    }
    /// Random bits for `(bounce, dim)`.
    #[inline]
    pub fn bits(&self, bounce: u32, dim: u32) -> u32 {
        pcg_hash(self.key ^ pcg_hash((bounce << 8) | (dim & 0xFF)))
    }
    /// Uniform float in [0, 1) for `(bounce, dim)`.
    #[inline]
    pub fn get(&self, bounce: u32, dim: u32) -> f32 {
        to_unit_float(self.bits(bounce, dim))
    }
    /// Uniform float for a named dimension.
    #[inline]
    pub fn at(&self, bounce: u32, dim: Dim) -> f32 {
        self.get(bounce, dim as u32)
    }
}

/// Sobol's second dimension of point `i` in 0.32 fixed point: the XOR of the generator
/// matrix's columns (the Pascal matrix mod 2: `v₀ = 2³¹`, `v_{k+1} = v_k ⊕ (v_k >> 1)`) over the
/// set bits of `i`. The first dimension is the van der Corput sequence, `i.reverse_bits()`.
#[inline]
pub fn sobol_second_dim(mut i: u32) -> u32 {
    let (mut v, mut x) = (1u32 << 31, 0u32);
    while i != 0 {
        if i & 1 != 0 {
            x ^= v;
        }
        i >>= 1;
        v ^= v >> 1;
    }
    x
}

/// A nested uniform (Owen) scramble of `x` in 0.32 fixed point (Laine & Karras 2011's hash,
/// as Burley 2020, *Practical hash-based Owen scrambling*, applies it): with the bits reversed,
/// adding the seed and XORing in multiples by even constants flips each bit by a function of
/// the seed and of the bits above it only. So a net stays a net, and each point is uniform on
/// `[0, 1)` whatever `x` was.
#[inline]
pub fn owen_scramble(x: u32, seed: u32) -> u32 {
    let mut y = x.reverse_bits().wrapping_add(seed);
    for c in OWEN_STEPS {
        y ^= y.wrapping_mul(c);
    }
    y.reverse_bits()
}

/// The even multipliers of [`owen_scramble`] (Laine & Karras's).
pub const OWEN_STEPS: [u32; 4] = [0x6C50_B47C, 0xB82F_1E52, 0xC7AF_E638, 0x8D22_F6E6];

/// The sub-pixel position in `[0, 1)²` of sample `sample` of pixel `pixel`.
///
/// The even-indexed and the odd-indexed samples of a pixel each follow the 2D Sobol sequence
/// (a (0,2)-sequence: any first `2^m` of its points put one in each of `2^m` equal strips across
/// either axis, and in each cell of every `2^a × 2^b` grid of that many cells), each half
/// Owen-scrambled with seeds of its own drawn from `(seed, pixel, parity)`. So:
/// - every sample is uniform on the pixel, and the pixel's mean stays unbiased;
/// - a half's samples cover the pixel far more evenly than independent ones, so edges (an
///   emitter's outline, a silhouette) converge faster: at 8 samples a half, an edge's coverage
///   error is ≈ 4× smaller in mean square, at random angles and axis-aligned alike (the test
///   below asserts 3× at random angles);
/// - the two halves are independent of each other, so the odd/even error estimate
///   ([`crate::convergence::error`]) still measures the error of their mean: `(m_o − m_e)²/4`
///   estimates it without bias, as with independent samples. One sequence over all samples
///   would put the even samples in one half of the pixel and the odd ones in the other, and
///   the estimate would see the pixel's own gradient as noise that never falls.
///
/// Integer arithmetic only, so WGSL's `pixel_jitter` (`rng.wgsl`) gives the same bits.
#[inline]
pub fn pixel_jitter(seed: u32, pixel: u32, sample: u32) -> (f32, f32) {
    let half = pcg_hash(pcg_hash(pcg_hash(seed ^ 0x2C1B_3C6D) ^ pixel) ^ (sample & 1));
    let (sx, sy) = (pcg_hash(half ^ 0x5851_F42D), pcg_hash(half ^ 0x1405_7B7E));
    let i = sample >> 1;
    (
        to_unit_float(owen_scramble(i.reverse_bits(), sx)),
        to_unit_float(owen_scramble(sobol_second_dim(i), sy)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::{vec, vec::Vec};

    #[test]
    fn unit_floats_stay_below_one() {
        assert!(to_unit_float(u32::MAX) < 1.0);
        assert_eq!(to_unit_float(0), 0.0);
    }

    #[test]
    fn streams_are_uniform_and_distinct() {
        let mut hist = [0u32; 16];
        let n = 1 << 16;
        for i in 0..n {
            let r = PathRng::new(7, i, 3);
            hist[(r.get(2, 5) * 16.0) as usize] += 1;
        }
        let expect = n as f32 / 16.0;
        for h in hist {
            assert!((h as f32 - expect).abs() < 5.0 * expect.sqrt(), "{hist:?}");
        }
        let a = PathRng::new(1, 10, 0);
        let b = PathRng::new(1, 10, 1);
        assert_ne!(a.get(0, 0), b.get(0, 0));
    }

    /// A random straight edge across pixel `pixel` (through a random point, at a random angle)
    /// and the area of the pixel below it (found on a fine grid).
    struct Edge {
        point: (f32, f32),
        normal: (f32, f32),
        area: f32,
    }

    impl Edge {
        fn of(pixel: u32) -> Edge {
            let r = PathRng::new(99, pixel, 0);
            let a = r.get(0, 0) * core::f32::consts::TAU;
            let mut edge = Edge {
                point: (r.get(0, 1), r.get(0, 2)),
                normal: (libm::cosf(a), libm::sinf(a)),
                area: 0.0,
            };
            let g = 64;
            edge.area = (0..g * g)
                .filter(|i| edge.below(((i % g) as f32 / g as f32, (i / g) as f32 / g as f32)))
                .count() as f32
                / (g * g) as f32;
            edge
        }

        fn below(&self, (x, y): (f32, f32)) -> bool {
            (x - self.point.0) * self.normal.0 + (y - self.point.1) * self.normal.1 < 0.0
        }

        /// The fraction of `samples` below the edge.
        fn coverage(&self, samples: impl Iterator<Item = (f32, f32)>) -> f32 {
            let (mut hit, mut n) = (0, 0);
            for p in samples {
                hit += self.below(p) as u32;
                n += 1;
            }
            hit as f32 / n as f32
        }
    }

    #[test]
    fn pixel_jitter_is_uniform_for_every_sample() {
        for sample in [0, 1, 6, 1001] {
            let mut hist = [0u32; 16];
            let n = 1 << 15;
            for pixel in 0..n {
                let (x, y) = pixel_jitter(5, pixel, sample);
                assert!((0.0..1.0).contains(&x) && (0.0..1.0).contains(&y));
                hist[(x * 4.0) as usize * 4 + (y * 4.0) as usize] += 1;
            }
            let expect = n as f32 / 16.0;
            for h in hist {
                assert!(
                    (h as f32 - expect).abs() < 5.0 * expect.sqrt(),
                    "{sample}: {hist:?}"
                );
            }
        }
    }

    #[test]
    fn pixel_jitter_covers_an_edge_better_than_independent_samples() {
        // Eight samples of one half (even indices), over many pixels with random edges.
        let (mut sobol, mut independent) = (0.0f64, 0.0f64);
        for pixel in 0..4000 {
            let edge = Edge::of(pixel);
            let c = edge.coverage((0..8).map(|i| pixel_jitter(3, pixel, 2 * i)));
            sobol += ((c - edge.area) as f64).powi(2);
            let rng = |i: u32| PathRng::new(3, pixel, i);
            let c = edge.coverage((0..8).map(|i| (rng(i).get(0, 0), rng(i).get(0, 1))));
            independent += ((c - edge.area) as f64).powi(2);
        }
        assert!(
            sobol * 3.0 < independent,
            "Sobol {sobol} against independent {independent}"
        );
    }

    #[test]
    fn pixel_jitter_halves_are_independent_so_the_odd_even_estimate_holds() {
        // Per pixel: the odd and even halves' coverage of a random edge (4 samples each). Their
        // errors must be uncorrelated, and (m_o − m_e)²/4 must estimate the squared error of
        // their mean without bias.
        let (mut estimate, mut actual, mut cross, mut sq) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        let pixels = 20_000;
        for pixel in 0..pixels {
            let edge = Edge::of(pixel);
            let half = |parity: u32| {
                edge.coverage((0..4).map(|i| pixel_jitter(11, pixel, 2 * i + parity)))
            };
            let (ce, co, area) = (half(0), half(1), edge.area);
            let (ee, eo) = ((ce - area) as f64, (co - area) as f64);
            estimate += ((co - ce) as f64).powi(2) / 4.0;
            actual += ((ee + eo) / 2.0).powi(2);
            cross += ee * eo;
            sq += (ee * ee + eo * eo) / 2.0;
        }
        let corr = cross / sq;
        assert!(corr.abs() < 0.05, "halves correlate: {corr}");
        let ratio = estimate / actual;
        assert!((0.9..1.1).contains(&ratio), "estimate / actual {ratio}");
    }

    #[test]
    fn scrambled_sobol_points_form_nets() {
        // Any first 2^m points of a scrambled half put one point in each cell of every
        // 2^a × 2^(m−a) grid.
        for seeds in [(0, 0), (0x1234_5678, 0x9ABC_DEF0), (u32::MAX, 7)] {
            for m in 1..=7u32 {
                let n = 1u32 << m;
                let points: Vec<(u32, u32)> = (0..n)
                    .map(|i| {
                        let x = owen_scramble(i.reverse_bits(), seeds.0);
                        (x, owen_scramble(sobol_second_dim(i), seeds.1))
                    })
                    .collect();
                for a in 0..=m {
                    let mut cells = vec![0u32; n as usize];
                    for &(x, y) in &points {
                        let cut = |v: u32, bits: u32| v.checked_shr(32 - bits).unwrap_or(0);
                        let (cx, cy) = (cut(x, a), cut(y, m - a));
                        cells[(cx << (m - a) | cy) as usize] += 1;
                    }
                    assert!(cells.iter().all(|&c| c == 1), "m {m}, a {a}: {cells:?}");
                }
            }
        }
    }
}
