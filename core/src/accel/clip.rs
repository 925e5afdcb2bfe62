//! Perfect-split bounds: a triangle clipped to a voxel (Sutherland–Hodgman in f64).
//!
//! The bounds come back as f32 rounded outward and intersected with the voxel, so they are
//! conservative and every candidate plane they produce is a value the node can store exactly.

use crate::geometry::TriVerts;
use crate::math::{next_down, next_up};

/// An axis-aligned box as `[min, max]` corner arrays (the builder's voxel type).
pub(super) type Bounds = [[f32; 3]; 2];

/// The largest clipped polygon: a triangle cut by 6 planes gains at most one vertex per plane.
const MAX_VERTS: usize = 9;

/// The largest f32 not above `x`.
#[inline]
pub(super) fn round_down(x: f64) -> f32 {
    let f = x as f32;
    if f as f64 > x {
        next_down(f)
    } else {
        f
    }
}

/// The smallest f32 not below `x`.
#[inline]
pub(super) fn round_up(x: f64) -> f32 {
    let f = x as f32;
    if (f as f64) < x {
        next_up(f)
    } else {
        f
    }
}

/// The triangle's own bounding box.
#[inline]
pub(super) fn tri_bounds(t: &TriVerts) -> Bounds {
    let (mut lo, mut hi) = ([0.0f32; 3], [0.0f32; 3]);
    for (k, (l, h)) in lo.iter_mut().zip(hi.iter_mut()).enumerate() {
        let (a, c, d) = (t.p0[k], t.p1[k], t.p2[k]);
        // +0.0 turns −0.0 into +0.0, so equal positions get equal event keys.
        *l = a.min(c).min(d) + 0.0;
        *h = a.max(c).max(d) + 0.0;
    }
    [lo, hi]
}

/// Keeps the part of `poly[..n]` with `sign·(x[axis] − plane) >= 0`; returns the new count.
fn clip_plane(
    poly: &[[f64; 3]; MAX_VERTS],
    n: usize,
    out: &mut [[f64; 3]; MAX_VERTS],
    axis: usize,
    plane: f64,
    keep_above: bool,
) -> usize {
    let inside = |p: &[f64; 3]| {
        if keep_above {
            p[axis] >= plane
        } else {
            p[axis] <= plane
        }
    };
    let mut m = 0;
    for i in 0..n {
        let a = &poly[i];
        let b = &poly[if i + 1 == n { 0 } else { i + 1 }];
        let (ia, ib) = (inside(a), inside(b));
        if ia && m < MAX_VERTS {
            out[m] = *a;
            m += 1;
        }
        if ia != ib && m < MAX_VERTS {
            // Edge crosses the plane: add the crossing, with the plane coordinate set exactly.
            let s = (plane - a[axis]) / (b[axis] - a[axis]);
            let mut p = [0.0; 3];
            for k in 0..3 {
                p[k] = a[k] + (b[k] - a[k]) * s;
            }
            p[axis] = plane;
            out[m] = p;
            m += 1;
        }
    }
    m
}

/// Bounds of `tri ∩ voxel`, rounded outward to f32 and intersected with the voxel.
///
/// When the clipped polygon comes out empty (only possible through rounding, for a triangle the
/// caller knows touches the voxel) the triangle's own bounds intersected with the voxel are used.
#[cfg(test)]
pub(super) fn clipped_bounds(tri: &TriVerts, voxel: &Bounds) -> Bounds {
    let tb = tri_bounds(tri);
    let mut poly = [[0.0f64; 3]; MAX_VERTS];
    let n = clip_polygon(tri, &tb, voxel, &mut poly);
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in &poly[..n] {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    finish_bounds(lo, hi, &tb, voxel)
}

/// The polygon `tri ∩ voxel` in f64 (vertices in order); returns the vertex count (0 when the
/// clip came out empty).
fn clip_polygon(
    tri: &TriVerts,
    tb: &Bounds,
    voxel: &Bounds,
    poly: &mut [[f64; 3]; MAX_VERTS],
) -> usize {
    let mut tmp = [[0.0f64; 3]; MAX_VERTS];
    for (dst, src) in poly.iter_mut().zip([&tri.p0, &tri.p1, &tri.p2]) {
        *dst = [src[0] as f64, src[1] as f64, src[2] as f64];
    }
    let mut n = 3;
    // Ping-pong between the two buffers; `in_tmp` says where the current polygon is.
    let mut in_tmp = false;
    for axis in 0..3 {
        for (needed, plane, keep_above) in [
            (tb[0][axis] < voxel[0][axis], voxel[0][axis], true),
            (tb[1][axis] > voxel[1][axis], voxel[1][axis], false),
        ] {
            if needed && n > 0 {
                n = if in_tmp {
                    clip_plane(&tmp, n, poly, axis, plane as f64, keep_above)
                } else {
                    clip_plane(poly, n, &mut tmp, axis, plane as f64, keep_above)
                };
                in_tmp = !in_tmp;
            }
        }
    }
    if in_tmp {
        poly[..n].copy_from_slice(&tmp[..n]);
    }
    n
}

/// f64 bounds rounded outward to f32 and intersected with `voxel`; an empty box falls back to
/// `tb ∩ voxel` (and to the voxel itself on an axis where even that is empty).
fn finish_bounds(lo: [f64; 3], hi: [f64; 3], tb: &Bounds, voxel: &Bounds) -> Bounds {
    let mut out = [[0.0f32; 3]; 2];
    if !(lo[0] <= hi[0] && lo[1] <= hi[1] && lo[2] <= hi[2]) {
        for k in 0..3 {
            out[0][k] = tb[0][k].max(voxel[0][k]);
            out[1][k] = tb[1][k].min(voxel[1][k]);
            if out[0][k] > out[1][k] {
                out[0][k] = voxel[0][k];
                out[1][k] = voxel[1][k];
            }
        }
        return out;
    }
    for k in 0..3 {
        out[0][k] = round_down(lo[k]).max(voxel[0][k]) + 0.0;
        out[1][k] = round_up(hi[k]).min(voxel[1][k]) + 0.0;
    }
    out
}

/// Clipped bounds of a straddling triangle in both children of `voxel` split at `pos` on
/// `axis`: the triangle is clipped to the parent voxel once and the polygon is then cut by the
/// plane. Returns (below, above).
pub(super) fn split_bounds(
    tri: &TriVerts,
    voxel: &Bounds,
    axis: usize,
    pos: f32,
) -> (Bounds, Bounds) {
    let tb = tri_bounds(tri);
    let mut poly = [[0.0f64; 3]; MAX_VERTS];
    let n = clip_polygon(tri, &tb, voxel, &mut poly);
    let (mut lvox, mut rvox) = (*voxel, *voxel);
    lvox[1][axis] = pos;
    rvox[0][axis] = pos;
    let plane = pos as f64;
    let (mut llo, mut lhi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    let (mut rlo, mut rhi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    let grow = |lo: &mut [f64; 3], hi: &mut [f64; 3], p: &[f64; 3]| {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    };
    for i in 0..n {
        let a = &poly[i];
        let b = &poly[if i + 1 == n { 0 } else { i + 1 }];
        if a[axis] <= plane {
            grow(&mut llo, &mut lhi, a);
        }
        if a[axis] >= plane {
            grow(&mut rlo, &mut rhi, a);
        }
        if (a[axis] < plane && b[axis] > plane) || (a[axis] > plane && b[axis] < plane) {
            let s = (plane - a[axis]) / (b[axis] - a[axis]);
            let mut p = [0.0; 3];
            for k in 0..3 {
                p[k] = a[k] + (b[k] - a[k]) * s;
            }
            p[axis] = plane;
            grow(&mut llo, &mut lhi, &p);
            grow(&mut rlo, &mut rhi, &p);
        }
    }
    (
        finish_bounds(llo, lhi, &tb, &lvox),
        finish_bounds(rlo, rhi, &tb, &rvox),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn clips_to_the_voxel() {
        let t = TriVerts::new(
            Vec3::ZERO,
            Vec3::new(4.0, 0.0, 0.0),
            Vec3::new(0.0, 4.0, 0.0),
        );
        // Box x in [1, 2], y in [0, 10]: the clipped piece is x ∈ [1,2], y ∈ [0, 3].
        let v = [[1.0, 0.0, -1.0], [2.0, 10.0, 1.0]];
        let b = clipped_bounds(&t, &v);
        assert_eq!(b, [[1.0, 0.0, 0.0], [2.0, 3.0, 0.0]]);
        // A box cutting off the corner region above the hypotenuse sees only the touching point.
        let v = [[2.0, 2.0, -1.0], [3.0, 3.0, 1.0]];
        let b = clipped_bounds(&t, &v);
        assert_eq!(b, [[2.0, 2.0, 0.0], [2.0, 2.0, 0.0]]);
        // Planar stays planar under clipping (z exactly 0).
        let t = TriVerts::new(
            Vec3::new(0.1, 0.3, 0.7),
            Vec3::new(5.3, 0.2, 0.7),
            Vec3::new(0.4, 6.1, 0.7),
        );
        let v = [[1.0, 1.0, 0.0], [2.0, 2.0, 1.0]];
        let b = clipped_bounds(&t, &v);
        assert_eq!((b[0][2], b[1][2]), (0.7, 0.7));
        assert!(b[0][0] >= 1.0 && b[1][0] <= 2.0 && b[0][1] >= 1.0 && b[1][1] <= 2.0);
    }

    #[test]
    fn split_matches_clipping_each_child() {
        let mut seed = 1u32;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 17;
            seed ^= seed << 5;
            (seed >> 8) as f32 / 16_777_216.0 * 4.0 - 2.0
        };
        let voxel = [[-1.0, -1.0, -1.0], [1.0, 1.5, 1.0]];
        for i in 0..2000 {
            let v = |r: &mut dyn FnMut() -> f32| Vec3::new(r(), r(), r());
            let t = TriVerts::new(v(&mut rnd), v(&mut rnd), v(&mut rnd));
            let (axis, pos) = (i % 3, 0.25);
            let (l, r) = split_bounds(&t, &voxel, axis, pos);
            let (mut lv, mut rv) = (voxel, voxel);
            lv[1][axis] = pos;
            rv[0][axis] = pos;
            let (cl, cr) = (clipped_bounds(&t, &lv), clipped_bounds(&t, &rv));
            // Same up to one f32 step of outward rounding.
            for (a, b) in [(l, cl), (r, cr)] {
                for k in 0..3 {
                    assert!(
                        (a[0][k] - b[0][k]).abs() <= 1e-6 && (a[1][k] - b[1][k]).abs() <= 1e-6,
                        "{a:?} {b:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn outward_rounding() {
        let x = 0.1f64;
        assert!((round_down(x) as f64) <= x && (round_up(x) as f64) >= x);
        assert_eq!(round_up(x), next_up(round_down(x)));
        assert_eq!(round_down(0.5), 0.5);
        assert_eq!(round_up(0.5), 0.5);
    }
}
