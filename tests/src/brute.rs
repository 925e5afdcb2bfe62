//! Brute-force reference intersectors: every triangle against every ray, no acceleration
//! structure. `brute_f32` runs the core's own watertight test (so a disagreement is the
//! traversal's fault), `brute_f64` is an independent double-precision Möller–Trumbore on the
//! exact f32 inputs (so a disagreement is a precision problem).

use candela_core::geometry::{intersect_triangle, Hit, Ray, RayPrecomp, TriVerts};
use candela_core::scene::PreparedScene;

/// Closest hit over all triangles with the core's f32 watertight test; equal `t` keeps the lower
/// triangle index. Invalid rays miss.
///
/// Triangles of exactly zero area (collinear or repeated vertices, decided in f64 as the kd-tree
/// build decides it) are skipped, as the build drops them: the f32 test alone can report a hit
/// on such a triangle, because the shear of the projection rounds its zero area away.
pub fn brute_f32(scene: &PreparedScene, ray: &Ray) -> Hit {
    if !ray.is_valid() {
        return Hit::MISS;
    }
    let pre = RayPrecomp::new(ray);
    let mut best = Hit::MISS;
    let mut t_best = ray.t_max;
    for (i, tri) in scene.tris.iter().enumerate() {
        if is_degenerate(tri) {
            continue;
        }
        if let Some((t, u, v)) = intersect_triangle(&pre, tri, ray.t_min, t_best) {
            if t < best.t || (t == best.t && (i as u32) < best.triangle) {
                best = Hit {
                    t,
                    triangle: i as u32,
                    u,
                    v,
                };
                t_best = t;
            }
        }
    }
    best
}

/// True when the triangle's vertices are collinear or repeated in exact (f64) arithmetic.
pub fn is_degenerate(tri: &TriVerts) -> bool {
    let (a, b, c) = (wide(tri.p0), wide(tri.p1), wide(tri.p2));
    cross(sub(b, a), sub(c, a)) == [0.0; 3]
}

/// A double-precision hit: `t`, triangle and barycentrics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit64 {
    /// Ray parameter.
    pub t: f64,
    /// Triangle index.
    pub triangle: u32,
    /// Barycentric weight of `v1`.
    pub u: f64,
    /// Barycentric weight of `v2`.
    pub v: f64,
}

type V3 = [f64; 3];

fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn wide(p: [f32; 4]) -> V3 {
    [p[0] as f64, p[1] as f64, p[2] as f64]
}

/// Ray–triangle in f64 (Möller–Trumbore, two-sided, edges inclusive): `(t, u, v)` for
/// `t_min < t <= t_max`.
pub fn intersect_f64(o: V3, d: V3, p: [V3; 3], t_min: f64, t_max: f64) -> Option<(f64, f64, f64)> {
    let e1 = sub(p[1], p[0]);
    let e2 = sub(p[2], p[0]);
    let q = cross(d, e2);
    let det = dot(e1, q);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let inv = 1.0 / det;
    let s = sub(o, p[0]);
    let u = dot(s, q) * inv;
    let r = cross(s, e1);
    let v = dot(d, r) * inv;
    if u < 0.0 || v < 0.0 || u + v > 1.0 {
        return None;
    }
    let t = dot(e2, r) * inv;
    (t > t_min && t <= t_max).then_some((t, u, v))
}

/// Closest hit over all triangles in f64 (ties keep the lower index); `None` for a miss.
pub fn brute_f64(scene: &PreparedScene, ray: &Ray) -> Option<Hit64> {
    let o = ray.origin.map(|c| c as f64);
    let d = ray.dir.map(|c| c as f64);
    let mut best: Option<Hit64> = None;
    for (i, tri) in scene.tris.iter().enumerate() {
        let p = [wide(tri.p0), wide(tri.p1), wide(tri.p2)];
        let t_max = best.map_or(ray.t_max as f64, |b| b.t);
        if let Some((t, u, v)) = intersect_f64(o, d, p, ray.t_min as f64, t_max) {
            if best.is_none_or(|b| t < b.t) {
                best = Some(Hit64 {
                    t,
                    triangle: i as u32,
                    u,
                    v,
                });
            }
        }
    }
    best
}

/// Checks a backend's hit against the f32 brute force: the same hit/miss answer, `t` equal to
/// `1e-6` relative, and the same triangle unless the brute force finds the backend's triangle
/// at the same `t` (an exact tie between coplanar or edge-sharing triangles). Returns a
/// description of the first difference.
///
/// Where the f32 test and exact arithmetic disagree (a ray 1 ULP outside an edge whose edge
/// function underflows to 0 and so counts as inside, near the denormals), the exact answer of
/// [`brute_f64`] is accepted as well.
///
/// A ray that starts on a surface may or may not see that surface at `t` ≈ 0, depending on
/// rounding (a kd-tree that places the surface on the far side of the plane the ray leaves never
/// tests it). So a brute-force hit closer to the origin than a few ULPs of the origin's
/// coordinates is ambiguous: then the answer of the brute force beyond that distance is accepted
/// too.
pub fn check_against_brute(scene: &PreparedScene, ray: &Ray, got: &Hit) -> Result<(), String> {
    let first = compare(scene, ray, got);
    if first.is_ok() {
        return first;
    }
    let want = brute_f32(scene, ray);
    let ulp = |x: f32| f32::from_bits(x.abs().to_bits() + 1) - x.abs();
    let t_amb = 16.0 * ulp(ray.o().abs().max_element().max(f32::MIN_POSITIVE)) / ray.d().length();
    if want.is_hit() && want.t <= t_amb {
        let beyond = Ray {
            t_min: t_amb.max(ray.t_min),
            ..*ray
        };
        if compare(scene, &beyond, got).is_ok() {
            return Ok(());
        }
    }
    let exact = brute_f64(scene, ray);
    let agrees = match exact {
        None => !got.is_hit(),
        Some(e) => {
            got.triangle == e.triangle
                && (got.t as f64 - e.t).abs() <= 1e-6 * e.t.abs() + f32::MIN_POSITIVE as f64
        }
    };
    if agrees {
        return Ok(());
    }
    first
}

fn compare(scene: &PreparedScene, ray: &Ray, got: &Hit) -> Result<(), String> {
    let want = brute_f32(scene, ray);
    if want.is_hit() != got.is_hit() {
        return Err(format!(
            "ray {ray:?}: brute force {want:?}, backend {got:?}"
        ));
    }
    if !want.is_hit() {
        return Ok(());
    }
    let close = |a: f32, b: f32| (a - b).abs() <= 1e-6 * a.abs().max(b.abs()) + f32::MIN_POSITIVE;
    if !close(want.t, got.t) {
        return Err(format!(
            "ray {ray:?}: t {} vs brute force {}",
            got.t, want.t
        ));
    }
    if want.triangle != got.triangle {
        // Accept only a genuine tie: the backend's triangle is hit at the same t.
        let pre = RayPrecomp::new(ray);
        let tri = &scene.tris[got.triangle as usize];
        let alt = intersect_triangle(&pre, tri, ray.t_min, ray.t_max);
        if !alt.is_some_and(|(t, _, _)| close(t, want.t)) {
            return Err(format!(
                "ray {ray:?}: triangle {} vs brute force {}",
                got.triangle, want.triangle
            ));
        }
    }
    Ok(())
}
