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
    /// Sub-pixel x jitter (bounce 0 only).
    PixelX = 0,
    /// Sub-pixel y jitter.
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

#[cfg(test)]
mod tests {
    use super::*;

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
}
