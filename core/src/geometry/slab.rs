//! Robust ray–box slab test (Ize 2013, *Robust BVH ray traversal*, JCGT 2(2); PBRT-v3 §3.9.2).
//!
//! Every comparison is written out so that a NaN (from `0·∞` when a direction component is ±0
//! and the origin lies exactly on a slab plane) never updates the interval: that axis is then
//! ignored, the conservative answer for a ray running along a face. `f32::min`/`max` would pick
//! the non-NaN operand and WGSL's `min`/`max` leave NaN implementation-defined, so neither is
//! used. The "direction is negative" flag comes from the sign bit of `inv_dir`, so `1/(−0.0) =
//! −∞` swaps like any negative direction.

use glam::Vec3;

use crate::math::{gamma, Aabb};

/// `1 + 2γ(3)`: widens the far distance to cover the rounding of the subtraction and of the
/// multiplication by the rounded reciprocal.
pub const SLAB_FAR_SCALE: f32 = 1.0 + 2.0 * gamma(3);

/// Clips `[t_min, t_max]` against `bounds` for the ray `org + t·dir` with `inv_dir = 1/dir`
/// (component-wise). Returns the entry and exit distances, or `None` when the ray misses.
///
/// The caller rejects NaN rays first: a NaN `inv_dir` is ignored on every axis and would make
/// the box look hit over the whole interval.
#[inline]
pub fn slab(bounds: &Aabb, org: Vec3, inv_dir: Vec3, t_min: f32, t_max: f32) -> Option<(f32, f32)> {
    let (lo, hi) = (bounds.min.to_array(), bounds.max.to_array());
    let (o, inv) = (org.to_array(), inv_dir.to_array());
    let mut t0 = t_min;
    let mut t1 = t_max;
    for i in 0..3 {
        let mut tn = (lo[i] - o[i]) * inv[i];
        let mut tf = (hi[i] - o[i]) * inv[i];
        if inv[i].is_sign_negative() {
            core::mem::swap(&mut tn, &mut tf);
        }
        tf *= SLAB_FAR_SCALE;
        // NaN compares false and leaves the interval alone.
        if tn > t0 {
            t0 = tn;
        }
        if tf < t1 {
            t1 = tf;
        }
        if t0 > t1 {
            return None;
        }
    }
    Some((t0, t1))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> Aabb {
        Aabb {
            min: Vec3::ZERO,
            max: Vec3::ONE,
        }
    }

    fn inv(d: Vec3) -> Vec3 {
        Vec3::ONE / d
    }

    #[test]
    fn hit_and_miss() {
        let b = unit_box();
        let d = Vec3::new(1.0, 0.0, 0.0);
        let (t0, t1) = slab(&b, Vec3::new(-1.0, 0.5, 0.5), inv(d), 0.0, f32::INFINITY).unwrap();
        assert_eq!(t0, 1.0);
        assert!((2.0..2.000001).contains(&t1));
        assert!(slab(&b, Vec3::new(-1.0, 1.5, 0.5), inv(d), 0.0, f32::INFINITY).is_none());
        // Box behind the ray.
        assert!(slab(&b, Vec3::new(2.0, 0.5, 0.5), inv(d), 0.0, f32::INFINITY).is_none());
        // Interval ends before the box.
        assert!(slab(&b, Vec3::new(-1.0, 0.5, 0.5), inv(d), 0.0, 0.5).is_none());
        // Empty box.
        assert!(slab(&Aabb::EMPTY, Vec3::ZERO, inv(Vec3::ONE), 0.0, f32::INFINITY).is_none());
    }

    #[test]
    fn signed_zero_directions() {
        let b = unit_box();
        for d in [
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, -0.0, 0.0),
            Vec3::new(1.0, 0.0, -0.0),
            Vec3::new(1.0, -0.0, -0.0),
        ] {
            // Inside the slabs of the zero axes: hit over [1, 2].
            let (t0, t1) = slab(&b, Vec3::new(-1.0, 0.5, 0.5), inv(d), 0.0, 10.0).unwrap();
            assert_eq!(t0, 1.0, "{d}");
            assert!((2.0..2.00001).contains(&t1), "{d}");
            // Outside a zero-direction slab: never enters, whatever the zero's sign.
            assert!(slab(&b, Vec3::new(-1.0, -0.5, 0.5), inv(d), 0.0, 10.0).is_none());
            assert!(slab(&b, Vec3::new(-1.0, 1.5, 0.5), inv(d), 0.0, 10.0).is_none());
        }
        // Negative direction: the sign bit of inv swaps near and far.
        let d = Vec3::new(-1.0, -0.0, 0.0);
        let (t0, t1) = slab(&b, Vec3::new(2.0, 0.5, 0.5), inv(d), 0.0, 10.0).unwrap();
        assert_eq!(t0, 1.0);
        assert!((2.0..2.00001).contains(&t1));
    }

    #[test]
    fn origin_on_a_face() {
        let b = unit_box();
        // Running exactly along the face y = 0 with d.y = ±0: 0·∞ = NaN is ignored (hit).
        for dy in [0.0f32, -0.0] {
            let d = Vec3::new(1.0, dy, 0.0);
            for y in [0.0f32, 1.0] {
                let r = slab(&b, Vec3::new(-1.0, y, 0.5), inv(d), 0.0, 10.0);
                let (t0, t1) = r.unwrap_or_else(|| panic!("y={y} dy={dy}"));
                assert_eq!(t0, 1.0);
                assert!(t1 >= 2.0);
            }
        }
        // Origin on the entry face, pointing in: entry at t = 0.
        let d = Vec3::new(1.0, 0.25, 0.0);
        let (t0, t1) = slab(&b, Vec3::new(0.0, 0.5, 0.5), inv(d), 0.0, 10.0).unwrap();
        assert_eq!(t0, 0.0);
        assert!(t1 >= 1.0);
        // Origin on the exit face, pointing out: a single point (t = 0) is still inside.
        let (t0, t1) = slab(&b, Vec3::new(1.0, 0.5, 0.5), inv(d), 0.0, 10.0).unwrap();
        assert_eq!(t0, 0.0);
        assert!((0.0..1e-6).contains(&t1));
        // Origin on a corner, running along an edge (two zero components).
        let d = Vec3::new(-0.0, 0.0, 1.0);
        let (t0, t1) = slab(&b, Vec3::new(1.0, 0.0, -1.0), inv(d), 0.0, 10.0).unwrap();
        assert_eq!(t0, 1.0);
        assert!(t1 >= 2.0);
    }

    #[test]
    fn far_distance_is_conservative() {
        // Random-ish rays through a box far from the origin: the true exit (computed in f64)
        // never exceeds the returned t1.
        let b = Aabb {
            min: Vec3::new(1e4, -3.0, 7.5),
            max: Vec3::new(1e4 + 0.37, 11.0, 7.5001),
        };
        let mut s = 0x1234_5678u32;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            s as f32 / u32::MAX as f32
        };
        for _ in 0..10_000 {
            let c = b.min + (b.max - b.min) * Vec3::new(rnd(), rnd(), rnd());
            let o = c + Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * 50.0;
            let d = c - o;
            if let Some((_, t1)) = slab(&b, o, inv(d), 0.0, f32::INFINITY) {
                let mut exit = f64::INFINITY;
                for i in 0..3 {
                    let (lo, hi) = (b.min[i] as f64, b.max[i] as f64);
                    let (oi, di) = (o[i] as f64, d[i] as f64);
                    let f = ((lo - oi) / di).max((hi - oi) / di);
                    exit = exit.min(f);
                }
                assert!(t1 as f64 >= exit, "t1 {t1} < exit {exit}");
            } else {
                panic!("ray aimed at the box missed it");
            }
        }
    }
}
