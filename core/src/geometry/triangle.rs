//! Watertight ray–triangle intersection (Woop, Benthin & Wald 2013, JCGT 2(1)).
//!
//! The ray is turned into a shear transform that maps its direction onto `+z`; each vertex is
//! projected through one helper ([`RayPrecomp`] + `project`), so a vertex shared by several
//! triangles gets bit-identical 2-D coordinates in all of them. The three 2-D edge functions
//! then decide inside/outside. Two rules make the test gap-free along shared edges:
//!
//! * exact zeros count as inside (a ray through an edge or vertex hits at least one triangle);
//! * every vertex is projected through the same helper, so a shared edge's endpoints have the
//!   same 2-D coordinates in both triangles, and the two triangles evaluate that edge as
//!   `a·b − c·d` and `c·d − a·b`: exact negatives in IEEE arithmetic (both products round the
//!   same, and round-to-nearest is symmetric), so a point cannot be outside both.
//!
//! **GPU port.** A GPU compiler may contract `a·b − c·d` into an FMA (SPIR-V allows it, WGSL
//! cannot forbid it), and `fma(a,b,−cd)` is not the negation of `fma(c,d,−ab)`. A port must
//! therefore evaluate each edge with its endpoints in a canonical order (the lexicographically
//! smaller projected point first) and negate the result when the triangle's own order is the
//! other one, so both triangles run the identical instruction sequence (ALGORITHMS.md §3).
//! [`intersect_triangle_canonical`] is that form and is what the WGSL mirrors. Rust never
//! contracts, so on the CPU the canonical form returns the same values as
//! [`intersect_triangle`] (zeros may differ in sign only), which a test checks; the CPU uses the
//! plain form because the ordering costs 25–45 % of ray throughput (data-dependent branches).
//!
//! There is no back-face culling: walls block light from both sides.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use super::Ray;

/// A triangle's three vertex positions, GPU layout (48 bytes; `w` components are zero).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct TriVerts {
    /// Vertex 0.
    pub p0: [f32; 4],
    /// Vertex 1.
    pub p1: [f32; 4],
    /// Vertex 2.
    pub p2: [f32; 4],
}

impl TriVerts {
    /// From three points.
    pub fn new(a: Vec3, b: Vec3, c: Vec3) -> TriVerts {
        TriVerts {
            p0: a.extend(0.0).to_array(),
            p1: b.extend(0.0).to_array(),
            p2: c.extend(0.0).to_array(),
        }
    }
    /// The three points.
    #[inline]
    pub fn points(&self) -> [Vec3; 3] {
        [self.p0, self.p1, self.p2].map(|p| Vec3::new(p[0], p[1], p[2]))
    }
    /// Unnormalised geometric normal `(p1−p0)×(p2−p0)` (front = counter-clockwise).
    pub fn normal(&self) -> Vec3 {
        let [a, b, c] = self.points();
        (b - a).cross(c - a)
    }
    /// Area.
    pub fn area(&self) -> f32 {
        0.5 * self.normal().length()
    }
    /// The point at barycentrics `(u, v)` (the weights of `p1` and `p2`), computed as
    /// `(p0·w + p1·u) + p2·v` with `w = 1 − u − v`, and a bound on each coordinate's rounding
    /// error ([`point_error_bound`]), for [`super::offset_ray_origin_bounded`].
    #[inline]
    pub fn point_with_error(&self, u: f32, v: f32) -> (Vec3, f32) {
        let [a, b, c] = self.points();
        let w = 1.0 - u - v;
        ((a * w + b * u) + c * v, point_error_bound(a, b, c))
    }
}

/// Bound on the rounding error of each coordinate of a point interpolated from the vertices
/// `a`, `b`, `c` with barycentrics in `[0, 1]`: `4·ε·max |coordinate|` (ε = 2⁻²³, so 8 unit
/// roundoffs; the interpolation's three products and two sums cost at most 5, the weight
/// `1 − u − v`, rounded twice, 2 more). The shaders compute the same bound
/// (`point_error_bound`).
#[inline]
pub fn point_error_bound(a: Vec3, b: Vec3, c: Vec3) -> f32 {
    4.0 * f32::EPSILON * max_coordinate(a, b, c)
}

/// The largest coordinate magnitude of three points.
#[inline(always)]
fn max_coordinate(a: Vec3, b: Vec3, c: Vec3) -> f32 {
    a.abs().max(b.abs()).max(c.abs()).max_element()
}

/// How close (in units of ε times the largest coordinate of the triangle and the origin) a ray's
/// origin must lie to a triangle's plane for [`t_error_bound`] to apply. A spawned origin lies
/// at most 15.6 of them off its own surface: the point's own error (γ₇ per coordinate, 6.1
/// along the normal), the offset past it (6.9), the rounding of that add and the last ULP
/// (2.6). Anything farther from the plane has a `t` whose sign is not in doubt.
const SPAWN_BAND: f32 = 20.0;

/// Whether a hit on `tri` closer than its `t` error bound may be the surface the ray left, and
/// so must be rejected: the ray's origin lies within [`SPAWN_BAND`] of `tri`'s plane (widened by
/// the rounding error of the plane distance itself, large for slivers, whose normal is
/// ill-conditioned), and the plane distance and the direction do not prove that the origin lies
/// in front of the plane with the ray heading into it.
///
/// The proof is what keeps a ray that starts within rounding of a *different* surface — at a
/// concave corner, a wall 1e-7 away — hitting it: there `n·(o − a)` and `n·d` are computed to
/// within a few roundoffs (exactly, for an axis-aligned wall), while the sheared `t`'s bound is
/// about 235 roundoffs of the vertices' spread. A ray spawned off `tri` itself leaves the side
/// it was offset to, so the signs can never prove it is heading in (the stress test of
/// `geometry::offset` checks it).
#[inline(always)]
fn near_hit_may_be_own_surface(pre: &RayPrecomp, tri: &TriVerts) -> bool {
    let [a, b, c] = tri.points();
    let (e1, e2, to) = (b - a, c - a, pre.org - a);
    let n = e1.cross(e2);
    let m = max_coordinate(a, b, c).max(pre.org.abs().max_element());
    // n·x rounds (with the differences before it) by at most a few unit roundoffs of the sum
    // of its terms' magnitudes, |e1|×|e2| (each product of the cross product taken positive)
    // dotted with |x|: large for a sliver seen edge-on, not for a needle seen from its normal.
    let (p, q) = (e1.abs(), e2.abs());
    let abs_cross = Vec3::new(
        p.y * q.z + p.z * q.y,
        p.z * q.x + p.x * q.z,
        p.x * q.y + p.y * q.x,
    );
    let plane = n.dot(to);
    let slack = 4.0 * f32::EPSILON * abs_cross.dot(to.abs());
    if plane.abs() > SPAWN_BAND * f32::EPSILON * m * n.length() + slack {
        return false;
    }
    // The direction, up to its positive length 1/|Sz|: (Sx, Sy, 1) unpermuted, times sign(Sz).
    let mut d = [0.0f32; 3];
    d[pre.k[0] & 3] = pre.s[0];
    d[pre.k[1] & 3] = pre.s[1];
    d[pre.k[2] & 3] = 1.0;
    let d = Vec3::from_array(d);
    let toward = n.dot(d) * pre.s[2];
    // Twice the rounding bounds: the proof must hold with room to spare.
    let plane_sure = plane.abs() > 2.0 * slack;
    let toward_sure = toward.abs() > 8.0 * f32::EPSILON * abs_cross.dot(d.abs()) * pre.s[2].abs();
    let heading_in = plane_sure && toward_sure && (plane < 0.0) != (toward < 0.0);
    !heading_in
}

/// `γₙ = n·u / (1 − n·u)`, u = 2⁻²⁴ the unit roundoff (PBRT-v3 §3.9.2).
#[inline(always)]
fn gamma(n: f32) -> f32 {
    let u = f32::EPSILON * 0.5;
    n * u / (1.0 - n * u)
}

/// PBRT-v3's bound (§3.9.6) on the error of the `t` that the watertight test computes from the
/// projected vertices and the edge values: a hit at or below it may lie behind the origin, so
/// it is rejected when the origin lies on the triangle's plane up to a spawned ray's offset
/// ([`near_hit_may_be_own_surface`]). Offset origins ([`super::offset_ray_origin_bounded`])
/// rely on this. The bound is loose (≈ 235 unit roundoffs of the vertices' spread for a unit
/// direction): applied to every hit it would reject the far face of a slab 1e-5 thick and a
/// unit across at ordinary angles.
///
/// One change makes it independent of the direction's length: the sheared `x = aₓ − Sₓ·a_z`
/// rounds with `a_z` before its scaling by `S_z = 1/d_z` (|Sₓ| ≤ 1 on the dominant axis), so
/// δₓ takes the unscaled `max |a_z|`, where PBRT takes the scaled one (the same for unit
/// directions; for a direction 1e-4 long it made the bound 1e4 times too large, and for a long
/// one too small).
#[inline(always)]
fn t_error_bound(
    a: Projected,
    b: Projected,
    c: Projected,
    e: [f32; 3],
    inv_det: f32,
    sz: f32,
) -> f32 {
    let max3 = |x: f32, y: f32, z: f32| x.abs().max(y.abs()).max(z.abs());
    let max_zt = max3(a.z, b.z, c.z);
    let max_xt = max3(a.x, b.x, c.x);
    let max_yt = max3(a.y, b.y, c.y);
    // max |a_z| before scaling, with one rounding more to cover the division.
    let max_zu = max_zt / sz.abs() * (1.0 + f32::EPSILON);
    let delta_z = gamma(3.0) * max_zt;
    let delta_x = gamma(5.0) * (max_xt + max_zu);
    let delta_y = gamma(5.0) * (max_yt + max_zu);
    let delta_e = 2.0 * (gamma(2.0) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
    let max_e = max3(e[0], e[1], e[2]);
    3.0 * (gamma(3.0) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) * inv_det.abs()
}

/// Per-ray constants of the watertight test.
#[derive(Clone, Copy, Debug)]
pub struct RayPrecomp {
    /// Ray origin.
    pub org: Vec3,
    /// Permuted axes `[kx, ky, kz]` (kz = dominant direction axis).
    pub k: [usize; 3],
    /// Shear constants Sx, Sy, Sz. All NaN for an invalid ray, which makes every test fail.
    pub s: [f32; 3],
    /// The origin in permuted order: `[org[kx], org[ky], org[kz]]`.
    pub org_k: [f32; 3],
}

impl RayPrecomp {
    /// Precomputes the shear for `ray`. A ray with a NaN or infinite component or a zero
    /// direction gets NaN shear constants, so [`intersect_triangle`] never reports a hit for it.
    #[inline]
    pub fn new(ray: &Ray) -> RayPrecomp {
        let d = ray.dir;
        let a = d.map(|c| f32::from_bits(c.to_bits() & 0x7fff_ffff));
        // Dominant axis; ties go to the lower axis so the choice is deterministic.
        let kz = if a[0] >= a[1] && a[0] >= a[2] {
            0
        } else if a[1] >= a[2] {
            1
        } else {
            2
        };
        let mut kx = if kz == 2 { 0 } else { kz + 1 };
        let mut ky = if kx == 2 { 0 } else { kx + 1 };
        // Keep the winding of the projected triangle: a negative z swaps the x/y roles.
        if d[kz] < 0.0 {
            core::mem::swap(&mut kx, &mut ky);
        }
        let finite = ray.origin.iter().chain(d.iter()).all(|c| c.is_finite());
        let s = if finite && d[kz] != 0.0 {
            [d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]]
        } else {
            [f32::NAN; 3]
        };
        let o = ray.origin;
        RayPrecomp {
            org: Vec3::from_array(o),
            k: [kx, ky, kz],
            s,
            org_k: [o[kx], o[ky], o[kz]],
        }
    }
}

/// A vertex in the ray's sheared space: 2-D position and the scaled depth `Sz·(v−o)[kz]`.
#[derive(Clone, Copy)]
struct Projected {
    x: f32,
    y: f32,
    z: f32,
}

/// The one projection every vertex goes through (bit-identical for shared vertices).
#[inline(always)]
fn project(pre: &RayPrecomp, v: &[f32; 4]) -> Projected {
    // `& 3` lets the compiler drop the bounds checks (k is always < 3).
    let ax = v[pre.k[0] & 3] - pre.org_k[0];
    let ay = v[pre.k[1] & 3] - pre.org_k[1];
    let az = v[pre.k[2] & 3] - pre.org_k[2];
    Projected {
        x: ax - pre.s[0] * az,
        y: ay - pre.s[1] * az,
        z: pre.s[2] * az,
    }
}

/// The 2-D edge function `p.x·q.y − p.y·q.x`.
#[inline(always)]
fn edge(p: Projected, q: Projected) -> f32 {
    p.x * q.y - p.y * q.x
}

/// [`edge`] with the endpoints in canonical (lexicographic) order, negated when they were
/// swapped: the FMA-proof form a GPU port must use.
#[inline(always)]
fn edge_canonical(p: Projected, q: Projected) -> f32 {
    let q_first = q.x < p.x || (q.x == p.x && q.y < p.y);
    if q_first {
        -(q.x * p.y - q.y * p.x)
    } else {
        p.x * q.y - p.y * q.x
    }
}

/// Tests `tri` against the ray; returns `(t, u, v)` for a hit with `t_min < t <= t_best`, where
/// `u` is the barycentric weight of `p1` and `v` that of `p2`.
///
/// Two-sided; exact zeros of the edge functions count as inside; a triangle whose projection
/// has zero area is never hit. A hit no farther than the bound on its own `t`'s rounding error
/// (PBRT-v3 §3.9.6), on a triangle whose plane passes within a spawned ray's offset of the
/// origin, is rejected, since it may lie behind the origin, unless the plane distance and the
/// direction prove the ray heads into the plane from in front
/// (`near_hit_may_be_own_surface`): that, with [`super::offset_ray_origin_bounded`], keeps
/// spawned rays off their own surface. Any NaN along the way (NaN ray, NaN or infinite vertex)
/// makes a comparison false and so rejects the hit. Ties at `t == t_best` are accepted so the
/// caller can keep the lower triangle index.
#[inline]
pub fn intersect_triangle(
    pre: &RayPrecomp,
    tri: &TriVerts,
    t_min: f32,
    t_best: f32,
) -> Option<(f32, f32, f32)> {
    intersect_with(pre, tri, t_min, t_best, edge)
}

/// [`intersect_triangle`] with canonically ordered edge evaluation (see the module docs): the
/// form the WGSL kernels mirror. Same answers as [`intersect_triangle`] on the CPU.
#[inline]
pub fn intersect_triangle_canonical(
    pre: &RayPrecomp,
    tri: &TriVerts,
    t_min: f32,
    t_best: f32,
) -> Option<(f32, f32, f32)> {
    intersect_with(pre, tri, t_min, t_best, edge_canonical)
}

/// Slack of the division-free range pre-test (4 ULPs each way; the rounding of `T/det` and of
/// `t·|det|` is at most 1.5 ULPs).
const RANGE_HI: f32 = 1.0 + 4.0 * f32::EPSILON;
const RANGE_LO: f32 = 1.0 - 4.0 * f32::EPSILON;

#[inline(always)]
fn intersect_with(
    pre: &RayPrecomp,
    tri: &TriVerts,
    t_min: f32,
    t_best: f32,
    edge: impl Fn(Projected, Projected) -> f32,
) -> Option<(f32, f32, f32)> {
    let a = project(pre, &tri.p0);
    let b = project(pre, &tri.p1);
    let c = project(pre, &tri.p2);
    // U, V, W are the weights of p0, p1, p2 (signed twice-areas of the sub-triangles).
    let u = edge(c, b);
    let v = edge(a, c);
    let w = edge(b, a);
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return None;
    }
    let det = u + v + w;
    if det == 0.0 {
        return None;
    }
    let t_scaled = u * a.z + v * b.z + w * c.z;
    // Range test without the division, t_min·|det| < T·sign(det) <= t_best·|det|, widened by a
    // few ULPs: it only culls. The decision is taken on the returned t below, so a triangle hit
    // at exactly t_best is never lost to the rounding of t_best·|det| (ties must reach the
    // caller's lower-index rule whatever order the triangles are tested in).
    let sign = det.to_bits() & 0x8000_0000;
    let abs_det = f32::from_bits(det.to_bits() ^ sign);
    let t_signed = f32::from_bits(t_scaled.to_bits() ^ sign);
    if !(t_signed > t_min * abs_det * RANGE_LO && t_signed <= t_best * abs_det * RANGE_HI) {
        return None;
    }
    let inv = 1.0 / det;
    let t = t_scaled * inv;
    // The exact test on the value returned: t_min < t <= t_best.
    if !(t > t_min && t <= t_best && t < f32::INFINITY) {
        return None;
    }
    // Only candidates get here; the bound still costs ≈ 5–10 % of primary-ray throughput on
    // the CPU (BENCHMARKS §7). The plane test runs only for the few hits within it.
    if t <= t_error_bound(a, b, c, [u, v, w], inv, pre.s[2])
        && near_hit_may_be_own_surface(pre, tri)
    {
        return None;
    }
    Some((t, v * inv, w * inv))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::accel::test_meshes::{self, Mesh};
    use crate::math::next_up;

    fn ray(o: Vec3, d: Vec3) -> Ray {
        Ray::new(o, d, 0.0, f32::INFINITY)
    }

    /// Number of triangles of `mesh` the ray hits (brute force), with the CPU and the
    /// canonical (GPU) form; they must agree.
    fn hits(mesh: &Mesh, r: &Ray) -> usize {
        let pre = RayPrecomp::new(r);
        let n = mesh
            .tris
            .iter()
            .filter(|t| intersect_triangle(&pre, t, r.t_min, r.t_max).is_some())
            .count();
        let m = mesh
            .tris
            .iter()
            .filter(|t| intersect_triangle_canonical(&pre, t, r.t_min, r.t_max).is_some())
            .count();
        assert_eq!(n, m);
        n
    }

    #[test]
    fn basic_hit_and_barycentrics() {
        let tri = TriVerts::new(
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        );
        let r = ray(Vec3::new(0.25, 0.5, 2.0), Vec3::new(0.0, 0.0, -1.0));
        let (t, u, v) = intersect_triangle(&RayPrecomp::new(&r), &tri, 0.0, f32::INFINITY).unwrap();
        assert_eq!(t, 2.0);
        assert!((u - 0.25).abs() < 1e-7 && (v - 0.5).abs() < 1e-7, "{u} {v}");
        // Two-sided: from below too.
        let r = ray(Vec3::new(0.25, 0.5, -3.0), Vec3::new(0.0, 0.0, 1.0));
        let (t, u, v) = intersect_triangle(&RayPrecomp::new(&r), &tri, 0.0, f32::INFINITY).unwrap();
        assert_eq!(t, 3.0);
        assert!((u - 0.25).abs() < 1e-7 && (v - 0.5).abs() < 1e-7);
        // Interval: t_min exclusive, t_best inclusive.
        let pre = RayPrecomp::new(&r);
        assert!(intersect_triangle(&pre, &tri, 3.0, 10.0).is_none());
        assert!(intersect_triangle(&pre, &tri, 0.0, 3.0).is_some());
        assert!(intersect_triangle(&pre, &tri, 0.0, 2.9999998).is_none());
        // Outside.
        let r = ray(Vec3::new(0.75, 0.5, 2.0), Vec3::new(0.0, 0.0, -1.0));
        assert!(intersect_triangle(&RayPrecomp::new(&r), &tri, 0.0, f32::INFINITY).is_none());
    }

    /// A triangle hit at exactly `t_best` is reported whatever the rounding of `t_best·|det|`
    /// (the tie rule depends on it).
    #[test]
    fn hits_at_exactly_t_best_are_kept() {
        let mut r = test_meshes::Rng(3);
        let mut checked = 0;
        for _ in 0..20_000 {
            let tri = TriVerts::new(r.vec(-1.0, 1.0), r.vec(-1.0, 1.0), r.vec(-1.0, 1.0));
            let o = r.vec(-3.0, 3.0);
            let [a, b, c] = tri.points();
            let ray = Ray::new(o, (a + b + c) / 3.0 - o, 0.0, f32::INFINITY);
            let pre = RayPrecomp::new(&ray);
            if let Some((t, _, _)) = intersect_triangle(&pre, &tri, 0.0, f32::INFINITY) {
                assert_eq!(intersect_triangle(&pre, &tri, 0.0, t).map(|h| h.0), Some(t));
                assert_eq!(intersect_triangle(&pre, &tri, t, f32::INFINITY), None);
                assert_eq!(
                    intersect_triangle(&pre, &tri, 0.0, crate::math::next_down(t)),
                    None
                );
                checked += 1;
            }
        }
        assert!(checked > 10_000);
    }

    #[test]
    fn nan_and_degenerate_inputs_never_hit() {
        let tri = TriVerts::new(Vec3::ZERO, Vec3::X, Vec3::Y);
        let o = Vec3::new(0.2, 0.2, 1.0);
        for d in [
            Vec3::new(f32::NAN, 0.0, -1.0),
            Vec3::ZERO,
            Vec3::new(0.0, 0.0, f32::NEG_INFINITY),
        ] {
            let r = ray(o, d);
            assert!(intersect_triangle(&RayPrecomp::new(&r), &tri, 0.0, f32::INFINITY).is_none());
        }
        let r = ray(Vec3::new(f32::NAN, 0.2, 1.0), -Vec3::Z);
        assert!(intersect_triangle(&RayPrecomp::new(&r), &tri, 0.0, f32::INFINITY).is_none());
        let pre = RayPrecomp::new(&ray(o, -Vec3::Z));
        let nan_tri = TriVerts::new(Vec3::new(f32::NAN, 0.0, 0.0), Vec3::X, Vec3::Y);
        assert!(intersect_triangle(&pre, &nan_tri, 0.0, f32::INFINITY).is_none());
        let inf_tri = TriVerts::new(Vec3::new(f32::INFINITY, 0.0, 0.0), Vec3::X, Vec3::Y);
        assert!(intersect_triangle(&pre, &inf_tri, 0.0, f32::INFINITY).is_none());
        // Zero-area triangles (collinear, repeated vertex) are never hit, even dead on.
        for t in [
            TriVerts::new(Vec3::ZERO, Vec3::X, Vec3::X * 2.0),
            TriVerts::new(Vec3::new(0.2, 0.2, 0.0), Vec3::new(0.2, 0.2, 0.0), Vec3::Y),
        ] {
            let r = ray(Vec3::new(0.2, 0.2, 1.0), -Vec3::Z);
            assert!(intersect_triangle(&RayPrecomp::new(&r), &t, 0.0, f32::INFINITY).is_none());
        }
    }

    #[test]
    fn edge_is_exactly_antisymmetric() {
        let mut r = test_meshes::Rng(42);
        for _ in 0..100_000 {
            let p = Projected {
                x: r.next() - 0.5,
                y: (r.next() - 0.5) * 1e3,
                z: 0.0,
            };
            let q = Projected {
                x: (r.next() - 0.5) * 1e-3,
                y: r.next() - 0.5,
                z: 0.0,
            };
            assert_eq!(edge(p, q), -edge(q, p));
            assert_eq!(edge(p, q), edge_canonical(p, q));
            assert_eq!(
                edge_canonical(p, q).to_bits(),
                (-edge_canonical(q, p)).to_bits()
            );
        }
    }

    /// The canonical (GPU) form answers exactly like the CPU form, on random rays and on rays
    /// aimed at shared edges and vertices.
    #[test]
    fn canonical_form_agrees() {
        let mut r = test_meshes::Rng(7);
        let mesh = test_meshes::icosphere(2).translated(Vec3::new(3.0, -1e3, 0.5));
        let mut checked = 0;
        for target in mesh.targets() {
            for k in 0..2 {
                let dir = test_meshes::dir_through(target, mesh.centre, k);
                let o = target - dir * (3.0 + r.next()) * mesh.radius;
                let ray = Ray::new(o, target - o, 0.0, f32::INFINITY);
                let pre = RayPrecomp::new(&ray);
                for t in &mesh.tris {
                    let a = intersect_triangle(&pre, t, 0.0, f32::INFINITY);
                    let b = intersect_triangle_canonical(&pre, t, 0.0, f32::INFINITY);
                    assert_eq!(a, b, "{ray:?} {t:?}");
                    checked += a.is_some() as u32;
                }
            }
        }
        assert!(checked > 1000);
    }

    /// Rays aimed exactly at vertices, edge midpoints and points just beside edges of closed
    /// meshes: from outside every ray toward the mesh centre must hit at least once; from inside
    /// (at the centre) every ray must hit. Also translated by 1e5.
    #[test]
    fn closed_meshes_are_watertight() {
        for offset in [Vec3::ZERO, Vec3::splat(1e5), Vec3::new(-1e5, 3.0e4, 7.0)] {
            for mesh in [
                test_meshes::icosphere(3),
                test_meshes::cube(),
                test_meshes::fan_pyramid(17),
            ] {
                let mesh = mesh.translated(offset);
                let (mut tested, mut leaks) = (0, 0);
                for target in mesh.targets() {
                    // From inside.
                    let r = ray(mesh.centre, target - mesh.centre);
                    tested += 1;
                    if hits(&mesh, &r) == 0 {
                        leaks += 1;
                    }
                    // From outside, along a few directions through the target.
                    for k in 0..4 {
                        let dir = test_meshes::dir_through(target, mesh.centre, k);
                        let o = target - dir * (4.0 * mesh.radius);
                        let r = ray(o, target - o);
                        tested += 1;
                        if hits(&mesh, &r) == 0 {
                            leaks += 1;
                        }
                    }
                }
                assert_eq!(leaks, 0, "{} leaks of {tested} at offset {offset}", leaks);
            }
        }
    }

    #[test]
    fn rays_in_the_plane_and_one_ulp_off() {
        // A unit quad in z = 0.5, rays parallel to it at z = 0.5 ± 1 ULP and in it.
        let z = 0.5f32;
        let q = test_meshes::quad_z(z, 0.0, 0.0, 1.0, 1.0);
        for zz in [z, next_up(z), crate::math::next_down(z)] {
            for d in [Vec3::X, Vec3::new(1.0, 0.3, 0.0), Vec3::new(-0.0, 1.0, 0.0)] {
                let r = ray(Vec3::new(-1.0, 0.25, zz), d);
                let pre = RayPrecomp::new(&r);
                // A ray in or parallel to the plane never "hits" the face (its projection has
                // zero area).
                assert!(q
                    .iter()
                    .all(|t| intersect_triangle(&pre, t, 0.0, f32::INFINITY).is_none()));
            }
        }
        // Rays with ±0.0 components hitting straight on.
        for d in [
            Vec3::new(0.0, 0.0, -1.0),
            Vec3::new(-0.0, -0.0, -1.0),
            Vec3::new(-0.0, 0.0, 1.0),
        ] {
            let o = Vec3::new(0.5, 0.5, z - d.z);
            let r = ray(o, d);
            let pre = RayPrecomp::new(&r);
            let n = q
                .iter()
                .filter(|t| {
                    intersect_triangle(&pre, t, 0.0, f32::INFINITY).is_some_and(|h| h.0 == 1.0)
                })
                .count();
            // The diagonal (0,0)-(1,1) passes through (0.5,0.5): both halves report it.
            assert_eq!(n, 2, "{d}");
        }
    }

    /// Rays that start within rounding of a wall (1e-7 off it, as at a floor/wall corner) and
    /// head into it hit it, at every backend's test (the canonical form too), even though the
    /// hit lies within the sheared `t`'s error bound: the plane distance proves it. A ray that
    /// starts exactly in the wall's plane, or heads away, does not.
    #[test]
    fn near_hits_on_another_surface_are_kept() {
        // The wall x = 1, facing -x (two triangles spanning y, z in [0, 1] x [-1, 1]).
        let (p00, p01) = (Vec3::new(1.0, 0.0, -1.0), Vec3::new(1.0, 0.0, 1.0));
        let (p10, p11) = (Vec3::new(1.0, 1.0, -1.0), Vec3::new(1.0, 1.0, 1.0));
        let wall = [TriVerts::new(p00, p10, p11), TriVerts::new(p00, p11, p01)];
        let near = 1.0 - f32::EPSILON * 0.5; // 6e-8 in front of the wall
        let cases = [
            // Bounce rays 52083-like and a grazing one, all heading into the wall.
            (
                Vec3::new(near, 3.487_62e-4, -0.998_398),
                Vec3::new(0.475_97, 0.861_715, -0.175_78),
            ),
            (Vec3::new(near, 0.3, 0.2), Vec3::new(0.05, 0.9, 0.1)),
            (Vec3::new(near, 0.7, -0.4), Vec3::new(1.0, 0.0, 0.0)),
        ];
        for (o, d) in cases {
            let pre = RayPrecomp::new(&ray(o, d));
            let t_plain = wall
                .iter()
                .find_map(|t| intersect_triangle(&pre, t, 0.0, f32::INFINITY));
            let t_canon = wall
                .iter()
                .find_map(|t| intersect_triangle_canonical(&pre, t, 0.0, f32::INFINITY));
            // A t this small next to coordinates of 1 has a few per cent of rounding error.
            let expect = (1.0 - near) / d.x;
            for hit in [t_plain, t_canon] {
                let (t, _, _) = hit.unwrap_or_else(|| panic!("{o} {d}: the wall was missed"));
                assert!((t - expect).abs() <= 0.05 * expect, "{t} vs {expect}");
            }
            // Heading away from it, or starting in its plane: no hit.
            let away = RayPrecomp::new(&ray(o, -d));
            let on = RayPrecomp::new(&ray(Vec3::new(1.0, o.y, o.z), d));
            for pre in [away, on] {
                assert!(wall
                    .iter()
                    .all(|t| intersect_triangle(&pre, t, 0.0, f32::INFINITY).is_none()));
            }
        }
    }
}
