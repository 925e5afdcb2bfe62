// Sample warps and the local shading frame (candela_core::sampling::warp).

const PI: f32 = 3.14159265358979323846;
const TAU: f32 = 6.28318530717958647692;
const FRAC_1_PI: f32 = 0.318309886183790671538;
const FRAC_PI_2: f32 = 1.57079632679489661923;
const FRAC_PI_4: f32 = 0.785398163397448309616;

fn concentric_disk(u1: f32, u2: f32) -> vec2<f32> {
    let a = 2.0 * u1 - 1.0;
    let b = 2.0 * u2 - 1.0;
    if a == 0.0 && b == 0.0 {
        return vec2<f32>(0.0);
    }
    var r: f32;
    var phi: f32;
    if abs(a) > abs(b) {
        r = a;
        phi = FRAC_PI_4 * (b / a);
    } else {
        r = b;
        phi = FRAC_PI_2 - FRAC_PI_4 * (a / b);
    }
    return vec2<f32>(r * cos(phi), r * sin(phi));
}

fn cosine_hemisphere(u1: f32, u2: f32) -> vec3<f32> {
    let r = sqrt(u1);
    let phi = TAU * u2;
    return vec3<f32>(r * cos(phi), r * sin(phi), sqrt(fmax(1.0 - u1, 0.0)));
}

fn uniform_triangle(u1: f32, u2: f32) -> vec3<f32> {
    let s = sqrt(u1);
    return vec3<f32>(1.0 - s, s * (1.0 - u2), s * u2);
}

struct Frame {
    s: vec3<f32>,
    t: vec3<f32>,
    n: vec3<f32>,
}

// Duff et al. 2017 (warp::orthonormal_basis).
fn frame_new(n: vec3<f32>) -> Frame {
    let sign = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    let s = vec3<f32>(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    let t = vec3<f32>(b, sign + n.y * n.y * a, -n.y);
    return Frame(s, t, n);
}

fn to_local(f: Frame, v: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot3(v, f.s), dot3(v, f.t), dot3(v, f.n));
}

fn to_world(f: Frame, v: vec3<f32>) -> vec3<f32> {
    return (f.s * v.x + f.t * v.y) + f.n * v.z;
}
