//! Robust ray-origin offsetting (Wächter & Binder 2019, *A fast and robust method for avoiding
//! self-intersection*, Ray Tracing Gems ch. 6).
//!
//! The point is moved along the normal by a number of ULPs proportional to each normal
//! component (an integer add on the float's bit pattern), so the offset scales with the
//! coordinate's magnitude. Near the origin, where ULPs get tiny, a small fixed offset is used
//! instead. Compute `p` from the barycentrics, not from `o + t·d`: it lies much closer to the
//! plane.

use glam::Vec3;

/// Below this magnitude a coordinate is offset by a fixed amount instead of by ULPs.
const ORIGIN: f32 = 1.0 / 32.0;
/// The fixed offset (times the normal component) near the origin.
const FLOAT_SCALE: f32 = 1.0 / 65536.0;
/// ULPs per unit of normal component.
const INT_SCALE: f32 = 256.0;

/// Moves `p` off the surface along `n` (unit geometric normal, already turned to the side the new
/// ray leaves on) by a distance that scales with the coordinates' magnitude.
///
/// Non-finite coordinates are returned unchanged.
#[inline]
pub fn offset_ray_origin(p: Vec3, n: Vec3) -> Vec3 {
    let (p, n) = (p.to_array(), n.to_array());
    let mut out = [0.0f32; 3];
    for i in 0..3 {
        // `as` saturates and maps NaN to 0, so a bad normal cannot wrap the bit pattern.
        let k = (INT_SCALE * n[i]) as i32;
        let bits = p[i].to_bits() as i32;
        // For negative p the magnitude grows with the bit pattern, so the step is negated.
        let stepped = f32::from_bits(bits.wrapping_add(if p[i] < 0.0 { -k } else { k }) as u32);
        let abs = f32::from_bits(p[i].to_bits() & 0x7fff_ffff);
        out[i] = if !p[i].is_finite() {
            p[i]
        } else if abs < ORIGIN {
            p[i] + FLOAT_SCALE * n[i]
        } else {
            stepped
        };
    }
    Vec3::from_array(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{intersect_triangle, Ray, RayPrecomp, TriVerts};

    #[test]
    fn moves_to_the_normal_side_at_every_scale() {
        for scale in [1e-4f32, 1.0, 1e3, 1e6] {
            let p = Vec3::new(0.3, -0.7, 0.11) * scale;
            let n = Vec3::new(0.48, 0.6, -0.64);
            let q = offset_ray_origin(p, n);
            let dp = q - p;
            assert!(dp.dot(n) > 0.0, "scale {scale}: {dp}");
            // Each coordinate moves in the direction of its normal component.
            for i in 0..3 {
                assert!(dp[i] * n[i] >= 0.0, "scale {scale}, axis {i}");
            }
            // And only by a small relative amount.
            assert!(dp.length() <= 1e-4 * scale.max(1.0), "scale {scale}: {dp}");
        }
        // Negative coordinates move the right way too.
        let q = offset_ray_origin(Vec3::new(-5.0, -5.0, -5.0), Vec3::new(1.0, -1.0, 0.0));
        assert!(q.x > -5.0 && q.y < -5.0 && q.z == -5.0);
        // Near zero the fixed offset is used.
        let q = offset_ray_origin(Vec3::ZERO, Vec3::Z);
        assert_eq!(q, Vec3::new(0.0, 0.0, 1.0 / 65536.0));
        // Non-finite input stays put (no wrap into NaN patterns of other values).
        let q = offset_ray_origin(Vec3::new(f32::INFINITY, 1.0, 1.0), Vec3::X);
        assert_eq!(q.x, f32::INFINITY);
    }

    #[test]
    fn offset_rays_do_not_self_intersect() {
        // Triangles at many scales and positions; rays leaving the offset hit point over the
        // hemisphere never hit their own triangle.
        let mut s = 0x9e37_79b9u32;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            s as f32 / u32::MAX as f32
        };
        let mut self_hits = 0;
        for scale in [1e-4f32, 1.0, 1e4, 1e6] {
            for _ in 0..2000 {
                let base = Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * 10.0 * scale;
                let a = base + Vec3::new(rnd(), rnd(), rnd()) * scale;
                let b = base + Vec3::new(rnd(), rnd(), rnd()) * scale;
                let c = base + Vec3::new(rnd(), rnd(), rnd()) * scale;
                let tri = TriVerts::new(a, b, c);
                let ng = tri.normal().normalize();
                if !ng.is_finite() {
                    continue;
                }
                let (u, v) = (rnd() * 0.5, rnd() * 0.5);
                let p = a * (1.0 - u - v) + b * u + c * v;
                for side in [1.0f32, -1.0] {
                    let n = ng * side;
                    let o = offset_ray_origin(p, n);
                    let mut d = Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5);
                    if d.dot(n) < 0.0 {
                        d = -d;
                    }
                    let r = Ray::new(o, d, 0.0, f32::INFINITY);
                    if intersect_triangle(&RayPrecomp::new(&r), &tri, 0.0, f32::INFINITY).is_some()
                    {
                        self_hits += 1;
                    }
                }
            }
        }
        assert_eq!(self_hits, 0);
    }
}
