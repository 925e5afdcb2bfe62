// Ray geometry (candela_core::geometry): validity, the watertight triangle test with
// canonical edge order, the robust slab test and ray-origin offsetting.

// gamma(3) = 3ε/(1 − 3ε), ε = 2^-24.
const GAMMA3: f32 = 1.788139627478813e-7;
// geometry::slab::SLAB_FAR_SCALE = 1 + 2γ(3).
const SLAB_FAR_SCALE: f32 = 1.0000003576278687;
// accel::traverse::PLANE_MARGIN = 1 + 4γ(3).
const PLANE_MARGIN: f32 = 1.0000007152557373;

// Ray::is_valid.
fn ray_is_valid(r: Ray) -> bool {
    let finite = is_finite3(r.origin) && is_finite3(r.dir);
    let nonzero = r.dir.x != 0.0 || r.dir.y != 0.0 || r.dir.z != 0.0;
    return finite && nonzero && is_finite_f(r.t_min) && !is_nan_f(r.t_max) && r.t_min >= 0.0
        && r.t_min <= r.t_max;
}

// RayPrecomp: permuted axes and shear constants.
struct RayPrecomp {
    k: vec3<u32>,
    s: vec3<f32>,
    org_k: vec3<f32>,
}

fn ray_precomp(org: vec3<f32>, d: vec3<f32>) -> RayPrecomp {
    let a = abs(d);
    var kz = 2u;
    if a.x >= a.y && a.x >= a.z {
        kz = 0u;
    } else if a.y >= a.z {
        kz = 1u;
    }
    var kx = select(kz + 1u, 0u, kz == 2u);
    var ky = select(kx + 1u, 0u, kx == 2u);
    if d[kz] < 0.0 {
        let t = kx;
        kx = ky;
        ky = t;
    }
    let s = vec3<f32>(d[kx] / d[kz], d[ky] / d[kz], 1.0 / d[kz]);
    return RayPrecomp(vec3<u32>(kx, ky, kz), s, vec3<f32>(org[kx], org[ky], org[kz]));
}

// The ray's origin, from its permuted copy.
fn ray_origin_of(pre: RayPrecomp) -> vec3<f32> {
    var o: vec3<f32>;
    o[pre.k.x] = pre.org_k.x;
    o[pre.k.y] = pre.org_k.y;
    o[pre.k.z] = pre.org_k.z;
    return o;
}

// The one projection every vertex goes through (bit-identical for shared vertices).
fn project(pre: RayPrecomp, v: vec4<f32>) -> vec3<f32> {
    let ax = v[pre.k.x] - pre.org_k.x;
    let ay = v[pre.k.y] - pre.org_k.y;
    let az = v[pre.k.z] - pre.org_k.z;
    return vec3<f32>(ax - pre.s.x * az, ay - pre.s.y * az, pre.s.z * az);
}

// The edge function p.x·q.y − p.y·q.x with its endpoints in canonical (lexicographic) order,
// negated when swapped: both triangles sharing an edge run the same instructions, so FMA
// contraction cannot open a crack (ALGORITHMS.md §3).
fn edge_fn(p: vec3<f32>, q: vec3<f32>) -> f32 {
    let q_first = (q.x < p.x) || ((q.x == p.x) && (q.y < p.y));
    let a = select(p, q, q_first);
    let b = select(q, p, q_first);
    let e = a.x * b.y - a.y * b.x;
    return bitcast<f32>(bitcast<u32>(e) ^ select(0u, SIGN_BIT, q_first));
}

struct TriHit {
    ok: bool,
    t: f32,
    u: f32,
    v: f32,
}

// geometry::intersect_triangle: a hit with t_min < t <= t_best.
fn intersect_triangle(pre: RayPrecomp, tri: TriVerts, t_min: f32, t_best: f32) -> TriHit {
    var out = TriHit(false, 0.0, 0.0, 0.0);
    let a = project(pre, tri.p0);
    let b = project(pre, tri.p1);
    let c = project(pre, tri.p2);
    let u = edge_fn(c, b);
    let v = edge_fn(a, c);
    let w = edge_fn(b, a);
    if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
        return out;
    }
    let det = u + v + w;
    if det == 0.0 {
        return out;
    }
    let t_scaled = (u * a.z + v * b.z) + w * c.z;
    let sign = bitcast<u32>(det) & SIGN_BIT;
    let abs_det = bitcast<f32>(bitcast<u32>(det) ^ sign);
    let t_signed = bitcast<f32>(bitcast<u32>(t_scaled) ^ sign);
    if !(t_signed > t_min * abs_det * RANGE_LO && t_signed <= t_best * abs_det * RANGE_HI) {
        return out;
    }
    let inv = 1.0 / det;
    let t = t_scaled * inv;
    if !(t > t_min && t <= t_best && is_finite_f(t)) {
        return out;
    }
    if t <= t_error_bound(a, b, c, vec3<f32>(u, v, w), inv, pre.s.z) && near_hit_may_be_own_surface(pre, tri) {
        return out;
    }
    out.ok = true;
    out.t = t;
    out.u = v * inv;
    out.v = w * inv;
    return out;
}

struct Interval {
    ok: bool,
    t0: f32,
    t1: f32,
}

// geometry::slab::slab. Comparisons are written out: NaN never updates the interval.
fn slab(lo: vec3<f32>, hi: vec3<f32>, o: vec3<f32>, inv: vec3<f32>, t_min: f32, t_max: f32) -> Interval {
    var t0 = t_min;
    var t1 = t_max;
    for (var i = 0u; i < 3u; i++) {
        var tn = (lo[i] - o[i]) * inv[i];
        var tf = (hi[i] - o[i]) * inv[i];
        if sign_negative(inv[i]) {
            let t = tn;
            tn = tf;
            tf = t;
        }
        tf = tf * SLAB_FAR_SCALE;
        if tn > t0 {
            t0 = tn;
        }
        if tf < t1 {
            t1 = tf;
        }
        if t0 > t1 {
            return Interval(false, t0, t1);
        }
    }
    return Interval(true, t0, t1);
}

fn max3_abs(v: vec3<f32>) -> f32 {
    return fmax(fmax(abs_f(v.x), abs_f(v.y)), abs_f(v.z));
}

// geometry::triangle's gamma(n) = n·u / (1 − n·u), u = 2^-24.
fn gamma_n(n: f32) -> f32 {
    let u = 5.9604645e-8;
    return n * u / (1.0 - n * u);
}

// geometry::triangle::t_error_bound (PBRT-v3 §3.9.6, δx and δy from the unscaled z): a hit no
// farther than the error of its own t is rejected (offset origins rely on it).
fn t_error_bound(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>, e: vec3<f32>, inv_det: f32, sz: f32) -> f32 {
    let max_zt = max3_abs(vec3<f32>(a.z, b.z, c.z));
    let max_xt = max3_abs(vec3<f32>(a.x, b.x, c.x));
    let max_yt = max3_abs(vec3<f32>(a.y, b.y, c.y));
    let max_zu = max_zt / abs_f(sz) * 1.0000001192092896;
    let delta_z = gamma_n(3.0) * max_zt;
    let delta_x = gamma_n(5.0) * (max_xt + max_zu);
    let delta_y = gamma_n(5.0) * (max_yt + max_zu);
    let delta_e = 2.0 * (gamma_n(2.0) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
    let max_e = max3_abs(e);
    return 3.0 * (gamma_n(3.0) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) * abs_f(inv_det);
}

// geometry::point_error_bound: 4ε · the largest vertex coordinate (ε = 2^-23).
fn point_error_bound(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> f32 {
    return 4.7683716e-7 * fmax(fmax(max3_abs(a), max3_abs(b)), max3_abs(c));
}

// geometry::triangle::near_hit_may_be_own_surface: the origin within 20ε · the largest
// coordinate (of the triangle and the origin) of the triangle's plane, plus the plane distance's
// own error, and no proof from the plane distance and the direction that the ray heads into the
// plane from in front.
fn near_hit_may_be_own_surface(pre: RayPrecomp, tri: TriVerts) -> bool {
    let a = tri.p0.xyz;
    let e1 = tri.p1.xyz - a;
    let e2 = tri.p2.xyz - a;
    let o = ray_origin_of(pre);
    let to = o - a;
    let n = cross3(e1, e2);
    let m = fmax(fmax(fmax(max3_abs(a), max3_abs(tri.p1.xyz)), max3_abs(tri.p2.xyz)), max3_abs(o));
    let p = abs(e1);
    let q = abs(e2);
    let abs_cross = vec3<f32>(p.y * q.z + p.z * q.y, p.z * q.x + p.x * q.z, p.x * q.y + p.y * q.x);
    let plane = dot3(n, to);
    let slack = 4.7683716e-7 * dot3(abs_cross, abs(to));
    if abs_f(plane) > 2.3841858e-6 * m * length3(n) + slack {
        return false;
    }
    var d: vec3<f32>;
    d[pre.k.x] = pre.s.x;
    d[pre.k.y] = pre.s.y;
    d[pre.k.z] = 1.0;
    let toward = dot3(n, d) * pre.s.z;
    let plane_sure = abs_f(plane) > 2.0 * slack;
    let toward_sure = abs_f(toward) > 9.536743e-7 * dot3(abs_cross, abs(d)) * abs_f(pre.s.z);
    let heading_in = plane_sure && toward_sure && ((plane < 0.0) != (toward < 0.0));
    return !heading_in;
}

// geometry::offset::offset_ray_origin_bounded (PBRT-v3 §3.9.5): past the error box along n,
// then one more ULP away on each axis.
fn offset_ray_origin_bounded(p: vec3<f32>, err: f32, n: vec3<f32>) -> vec3<f32> {
    let fin = is_finite_f(p.x) && is_finite_f(p.y) && is_finite_f(p.z)
        && is_finite_f(n.x) && is_finite_f(n.y) && is_finite_f(n.z);
    if !fin {
        return p;
    }
    let d = err * ((abs_f(n.x) + abs_f(n.y)) + abs_f(n.z));
    let q = p + n * d;
    var out: vec3<f32>;
    for (var i = 0u; i < 3u; i++) {
        if n[i] > 0.0 {
            out[i] = next_up(q[i]);
        } else if n[i] < 0.0 {
            out[i] = next_down(q[i]);
        } else {
            out[i] = q[i];
        }
    }
    return out;
}

// geometry::triangle's range-test slack: 1 ± 4ε (ε = 2^-23).
const RANGE_HI: f32 = 1.0000004768371582;
const RANGE_LO: f32 = 0.9999995231628418;
