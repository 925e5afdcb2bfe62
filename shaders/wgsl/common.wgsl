// Constants and float helpers shared by every stage. Vector helpers spell out glam's evaluation
// order (`(x*x + y*y) + z*z`, `v * (1/len)`) so the GPU rounds as the CPU does where it can.

const INF_BITS: u32 = 0x7f800000u;
const SIGN_BIT: u32 = 0x80000000u;
const ABS_MASK: u32 = 0x7fffffffu;
const NO_HIT: u32 = 0xffffffffu;

// PathState flags (candela_core::integrator::path).
const PATH_ALIVE: u32 = 1u;
const PATH_SPECULAR: u32 = 2u;
const PATH_GATHER_FIRST: u32 = 4u;
const PATH_CACHED: u32 = 8u;
const PATH_GATHER: u32 = 16u;
// integrator::path::GATHER_SHADOW_RAYS.
const GATHER_SHADOW_RAYS: u32 = 1u;

// ctrl words (candela_shaders::ctrl).
const CTRL_ALIVE: u32 = 0u;
const CTRL_NEXT: u32 = 1u;
const CTRL_PENDING: u32 = 2u;
const CTRL_SHADOW: u32 = 3u;
const CTRL_INVALID: u32 = 4u;
const CTRL_WORK: u32 = 5u;
const CTRL_RAYS: u32 = 6u;
// Nonzero: fresh split-traversal states stop at any hit (occlusion queries of `bench_trace`).
const CTRL_ANY_HIT: u32 = 7u;
// Hybrid mode: irradiance-cache lookups that hit / missed this pass.
const CTRL_CACHE_HITS: u32 = 8u;
const CTRL_CACHE_MISSES: u32 = 9u;

// FrameParams::mode (candela_core::integrator::path).
const MODE_PT: u32 = 0u;
const MODE_HYBRID: u32 = 1u;

// Word offsets of the indirect dispatch arguments (`records::dispatch`).
const DISPATCH_LANES: u32 = 0u;
const DISPATCH_SCAN: u32 = 3u;
// QUAD threads a lane (bounce_finish_hybrid_quad), WG-wide workgroups.
const DISPATCH_LANES_QUAD: u32 = 6u;
// Threads a path has in bounce_finish_hybrid_quad (`records::dispatch::QUAD`).
const QUAD: u32 = 4u;
const DISPATCH_MAX_DIM: u32 = 65535u;

// PathState::result: what an ended path leaves in `results` — its radiance, and in w its cache
// noise (PathState::cache_noise: bsdf_pdf once PATH_CACHED is set, else 0).
fn path_result(p: PathState) -> vec4<f32> {
    return vec4<f32>(p.radiance, select(0.0, p.bsdf_pdf, (p.flags & PATH_CACHED) != 0u));
}

fn f_inf() -> f32 {
    return bitcast<f32>(INF_BITS);
}

fn is_finite_f(x: f32) -> bool {
    return (bitcast<u32>(x) & INF_BITS) != INF_BITS;
}

fn is_nan_f(x: f32) -> bool {
    return (bitcast<u32>(x) & ABS_MASK) > INF_BITS;
}

fn is_finite3(v: vec3<f32>) -> bool {
    return is_finite_f(v.x) && is_finite_f(v.y) && is_finite_f(v.z);
}

fn abs_f(x: f32) -> f32 {
    return bitcast<f32>(bitcast<u32>(x) & ABS_MASK);
}

fn sign_negative(x: f32) -> bool {
    return (bitcast<u32>(x) & SIGN_BIT) != 0u;
}

// candela_core::math::next_up.
fn next_up(x: f32) -> f32 {
    if is_nan_f(x) || bitcast<u32>(x) == INF_BITS {
        return x;
    }
    if x == 0.0 {
        return bitcast<f32>(1u);
    }
    let b = bitcast<u32>(x);
    if x > 0.0 {
        return bitcast<f32>(b + 1u);
    }
    return bitcast<f32>(b - 1u);
}

fn next_down(x: f32) -> f32 {
    return -next_up(-x);
}

// Rust's f32::max / f32::min on non-NaN inputs.
fn fmax(a: f32, b: f32) -> f32 {
    return select(b, a, a > b);
}

fn fmin(a: f32, b: f32) -> f32 {
    return select(b, a, a < b);
}

fn dot3(a: vec3<f32>, b: vec3<f32>) -> f32 {
    return (a.x * b.x + a.y * b.y) + a.z * b.z;
}

fn cross3(a: vec3<f32>, b: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(a.y * b.z - b.y * a.z, a.z * b.x - b.z * a.x, a.x * b.y - b.x * a.y);
}

fn length3(v: vec3<f32>) -> f32 {
    return sqrt(dot3(v, v));
}

fn normalize3(v: vec3<f32>) -> vec3<f32> {
    return v * (1.0 / length3(v));
}

// glam's normalize_or.
fn normalize_or(v: vec3<f32>, fallback: vec3<f32>) -> vec3<f32> {
    let rcp = 1.0 / length3(v);
    if is_finite_f(rcp) && rcp > 0.0 {
        return v * rcp;
    }
    return fallback;
}

// glam's max_element.
fn max_element(v: vec3<f32>) -> f32 {
    let a = select(v.y, v.x, v.x > v.y);
    return select(v.z, a, a > v.z);
}

// Rec. 709 luminance (scene::lights::luminance).
fn luminance(c: vec3<f32>) -> f32 {
    return (0.2126 * c.x + 0.7152 * c.y) + 0.0722 * c.z;
}

// 2-D Morton decode (tiles::morton).
fn morton_compact(m_in: u32) -> u32 {
    var m = m_in & 0x5555u;
    m = (m | (m >> 1u)) & 0x3333u;
    m = (m | (m >> 2u)) & 0x0F0Fu;
    return (m | (m >> 4u)) & 0x00FFu;
}

fn morton_decode(m: u32) -> vec2<u32> {
    return vec2<u32>(morton_compact(m), morton_compact(m >> 1u));
}
