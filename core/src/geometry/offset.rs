//! Robust ray-origin offsetting, two ways.
//!
//! * [`offset_ray_origin_bounded`] (PBRT-v3 §3.9.5): a point computed from a triangle's
//!   barycentrics carries a conservative bound on its rounding error
//!   ([`super::TriVerts::point_with_error`]); it is moved along the normal just past that bound.
//!   The offset follows the triangle's own coordinates, so it stays tiny on thin geometry far
//!   from the origin and never becomes a fixed distance near it. It relies on the triangle test
//!   rejecting hits closer than its own `t` error ([`super::intersect_triangle`]). The renderer
//!   spawns its rays this way.
//! * [`offset_ray_origin`] (Wächter & Binder 2019, *A fast and robust method for avoiding
//!   self-intersection*, Ray Tracing Gems ch. 6): the point is moved by a number of ULPs
//!   proportional to each normal component (an integer add on the float's bit pattern), and near
//!   the origin by a small fixed offset. It needs no error bound, so it serves points that have
//!   none: the fixed ray sets compared with Embree. Its 256 ULPs (and 1.5e-5 near the origin)
//!   exceed a slab 1e-5 thick, and a scene 1e-4 across, so the renderer no longer uses it (the
//!   hybrid mode's cache points are moved off their surface the bounded way when the G-buffer
//!   is made: `integrator::cache_stages::texel_from_hit`).
//!
//! Compute `p` from the barycentrics, not from `o + t·d`: it lies much closer to the plane.

use glam::Vec3;

use crate::math::{next_down, next_up};

/// Moves `p`, whose coordinates are each within `err` of the exact surface point, off the
/// surface along `n` (unit geometric normal, turned to the side the new ray leaves on): by
/// `err·(|n.x| + |n.y| + |n.z|)` along `n`, the farthest the error box reaches along the normal,
/// each coordinate then rounded one more ULP away from `p`.
///
/// Non-finite input is returned unchanged; `err` must be finite and non-negative.
#[inline]
pub fn offset_ray_origin_bounded(p: Vec3, err: f32, n: Vec3) -> Vec3 {
    if !(p.is_finite() && n.is_finite()) {
        return p;
    }
    let d = err * (n.x.abs() + n.y.abs() + n.z.abs());
    let q = p + n * d;
    // Round away from the surface: the add above may have rounded back toward it.
    let away = |q: f32, n: f32| {
        if n > 0.0 {
            next_up(q)
        } else if n < 0.0 {
            next_down(q)
        } else {
            q
        }
    };
    Vec3::new(away(q.x, n.x), away(q.y, n.y), away(q.z, n.z))
}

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
    fn bounded_offset_moves_past_the_error_box_only() {
        for scale in [1e-6f32, 1e-4, 1.0, 1e3, 1e6] {
            let p = Vec3::new(0.3, -0.7, 0.11) * scale;
            let n = Vec3::new(0.48, 0.6, -0.64);
            let err = 1e-6 * scale;
            let q = offset_ray_origin_bounded(p, err, n);
            let dp = q - p;
            // Past the error box's farthest reach along n, and not much farther.
            let reach = err * (0.48 + 0.6 + 0.64);
            assert!(dp.dot(n) > reach * 0.999, "scale {scale}: {dp}");
            assert!(
                dp.length() <= 1.01 * reach + 4e-7 * scale,
                "scale {scale}: {dp}"
            );
            for i in 0..3 {
                assert!(dp[i] * n[i] > 0.0, "scale {scale}, axis {i}");
            }
        }
        // With no error the point still leaves by one ULP on each axis the normal points along.
        let q =
            offset_ray_origin_bounded(Vec3::new(1.0, -2.0, 0.0), 0.0, Vec3::new(0.6, -0.8, 0.0));
        assert!(q.x > 1.0 && q.y < -2.0 && q.z == 0.0);
        // Non-finite input stays put.
        let q = offset_ray_origin_bounded(Vec3::new(f32::NAN, 1.0, 1.0), 1e-6, Vec3::X);
        assert!(q.x.is_nan() && q.y == 1.0);
    }

    /// Triangles at many scales and positions, far from the origin and straddling it, long and
    /// thin ones and axis-aligned ones included: rays leaving a barycentric point offset by its
    /// own error bound, over the hemisphere and at grazing angles, never hit their own triangle.
    #[test]
    fn bounded_offset_rays_do_not_self_intersect() {
        let mut s = 0x2545_f491u32;
        let mut rnd = || {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            s as f32 / u32::MAX as f32
        };
        let (mut self_hits, mut rays) = (0, 0);
        for scale in [1e-5f32, 1e-2, 1.0, 1e3, 1e6] {
            for k in 0..3000 {
                // Every third triangle straddles the origin; the others sit up to 20 sizes off.
                let off = if k % 3 == 0 { 0.0 } else { 20.0 };
                let base = Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * off * scale;
                let mut v = || base + Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5) * scale;
                let (a, b) = (v(), v());
                // Every fifth one is a sliver.
                let c = if k % 5 == 0 {
                    a + (b - a) * 0.37 + v() * 1e-3
                } else {
                    v()
                };
                // Every seventh one lies in an axis plane, where the plane distance is exact
                // and a near hit is kept whenever the signs prove the ray heads in.
                let (b, c) = if k % 7 == 3 {
                    (b.with_z(a.z), c.with_z(a.z))
                } else {
                    (b, c)
                };
                let tri = TriVerts::new(a, b, c);
                let ng = tri.normal().normalize();
                if !ng.is_finite() {
                    continue;
                }
                let (u, w) = (rnd() * 0.5, rnd() * 0.5);
                let (p, err) = tri.point_with_error(u, w);
                for side in [1.0f32, -1.0] {
                    let n = ng * side;
                    let o = offset_ray_origin_bounded(p, err, n);
                    for grazing in [false, true] {
                        let mut d = Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5);
                        if grazing {
                            // Nearly in the plane, tilted off it by 1e-3 to 1e-6 radians.
                            d = (d - n * d.dot(n)).normalize() + n * 10f32.powf(-3.0 - 3.0 * rnd());
                        } else if d.dot(n) < 0.0 {
                            d = -d;
                        }
                        let r = Ray::new(o, d, 0.0, f32::INFINITY);
                        rays += 1;
                        if intersect_triangle(&RayPrecomp::new(&r), &tri, 0.0, f32::INFINITY)
                            .is_some()
                        {
                            self_hits += 1;
                        }
                    }
                }
            }
        }
        assert!(rays > 50_000);
        assert_eq!(self_hits, 0, "of {rays} rays");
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
