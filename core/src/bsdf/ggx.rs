//! The GGX (Trowbridge–Reitz) microfacet distribution: normal distribution `D`, Smith `Λ`, `G1`,
//! the separable `G2`, and visible-normal (VNDF) sampling with its pdf.
//!
//! Sources: Trowbridge & Reitz 1975; Walter, Marschner, Li & Torrance 2007, *Microfacet models for
//! refraction through rough surfaces* (EGSR), eq. 33 for `D`; Heitz 2014, *Understanding the
//! masking-shadowing function in microfacet-based BRDFs* (JCGT 3(2)), eq. 72 for `Λ`; Heitz 2018,
//! *Sampling the GGX distribution of visible normals* (JCGT 7(4)), listing 1 for the sampler.
//!
//! All functions work in the local frame (macro normal `n = +z`) and are isotropic (one `α`).
//! Every expression is written in a cancellation-free form so that `α = 1e-3`, `α = 1`, grazing
//! directions and directions exactly along `±z` give finite results; see each function.

use core::f32::consts::{PI, TAU};

use glam::Vec3;

use crate::math;

/// The normal distribution `D(m) = α² / (π ((n·m)²(α² − 1) + 1)²)` for `m.z > 0`, else 0.
///
/// Evaluated as `α² / (π (m_x² + m_y² + α² m_z²)²)`, which is the same for unit `m`
/// (`(n·m)²(α² − 1) + 1 = sin²θ_m + α² cos²θ_m`) but never subtracts nearly equal numbers, so it
/// stays accurate for `α = 1e-3` near the peak. The denominator is at least `α⁴ |m|⁴`.
#[inline]
pub fn d(m: Vec3, alpha: f32) -> f32 {
    let a2 = alpha * alpha;
    let t = m.x * m.x + m.y * m.y + a2 * m.z * m.z;
    let value = a2 / (PI * t * t);
    if m.z > 0.0 {
        value
    } else {
        0.0
    }
}

/// `sqrt(v_z² + α²(v_x² + v_y²))`, the common square root of `Λ` and `G1` (`|v_z|·sqrt(1 + α² tan²θ_v)`).
#[inline]
fn root(v: Vec3, alpha: f32) -> f32 {
    math::sqrt(v.z * v.z + alpha * alpha * (v.x * v.x + v.y * v.y))
}

/// Smith's `Λ(v) = (−1 + sqrt(1 + α² tan²θ_v)) / 2` (Heitz 2014, eq. 72).
///
/// Evaluated as `α²(v_x² + v_y²) / (2|v_z| (root + |v_z|))`, free of cancellation for small
/// `α tanθ`; `+∞` for a horizontal `v`. The BSDFs use [`g1`] / [`g1_over_cos`], which never divide by
/// `v_z`; this is here for reference and tests.
#[inline]
pub fn lambda(v: Vec3, alpha: f32) -> f32 {
    let xy = alpha * alpha * (v.x * v.x + v.y * v.y);
    let z = v.z.abs();
    xy / (2.0 * z * (root(v, alpha) + z))
}

/// `G1(v) / |cos θ_v| = 2 / (|v_z| + sqrt(v_z² + α²(v_x² + v_y²)))`, without the `χ⁺` factor.
///
/// Finite for every unit `v`, including horizontal ones (where it is `2/α`), so the VNDF pdf
/// `G1(ω_o)·(ω_o·m)·D(m)/cos θ_o` can be formed without dividing by `cos θ_o`.
#[inline]
pub fn g1_over_cos(v: Vec3, alpha: f32) -> f32 {
    2.0 / (v.z.abs() + root(v, alpha))
}

/// Smith's masking `G1(v, m) = χ⁺((v·m)(v·n)) / (1 + Λ(v))`.
///
/// `1/(1 + Λ) = 2|v_z| / (|v_z| + sqrt(v_z² + α²(v_x² + v_y²)))` (multiply out the conjugate), which
/// is exactly 1 along `±z`, 0 at the horizon and never above 1 in floating point (the root is at
/// least `|v_z|`). `χ⁺` is Mitsuba's "can't see the back of a microfacet from the front" test.
#[inline]
pub fn g1(v: Vec3, m: Vec3, alpha: f32) -> f32 {
    let value = v.z.abs() * g1_over_cos(v, alpha);
    if v.dot(m) * v.z > 0.0 {
        value
    } else {
        0.0
    }
}

/// The separable Smith shadowing-masking `G2 = G1(ω_o, m)·G1(ω_i, m)`, as Mitsuba 3 uses (not the
/// height-correlated form).
#[inline]
pub fn g2(wo: Vec3, wi: Vec3, m: Vec3, alpha: f32) -> f32 {
    g1(wo, m, alpha) * g1(wi, m, alpha)
}

/// Samples a microfacet normal from the distribution of normals visible from `wo`
/// (`D_wo(m) = G1(wo, m) max(0, wo·m) D(m) / wo_z`; Heitz 2018, listing 1).
///
/// `wo` must be unit with `wo.z > 0`. The result is unit with `m.z ≥ 0` (`m.z = 0` has zero density
/// and [`d`] is 0 there, so callers reject it through a zero pdf).
pub fn sample_vndf(wo: Vec3, alpha: f32, u1: f32, u2: f32) -> Vec3 {
    // Stretch the view direction into the configuration where the microsurface is a
    // hemisphere of radius 1.
    let vh = Vec3::new(alpha * wo.x, alpha * wo.y, wo.z).normalize();
    // Orthonormal basis around vh (T1 is arbitrary when vh is +z).
    let l2 = vh.x * vh.x + vh.y * vh.y;
    let t1 = if l2 > 0.0 {
        Vec3::new(-vh.y, vh.x, 0.0) * (1.0 / math::sqrt(l2))
    } else {
        Vec3::X
    };
    let t2 = vh.cross(t1);
    // A uniform point on the disk, squeezed onto the projection of the visible half-sphere.
    let r = math::sqrt(u1);
    let phi = TAU * u2;
    let p1 = r * math::cos(phi);
    let p2 = r * math::sin(phi);
    let s = 0.5 * (1.0 + vh.z);
    let p2 = (1.0 - s) * math::sqrt((1.0 - p1 * p1).max(0.0)) + s * p2;
    // Lift onto the hemisphere, then unstretch.
    let nh = t1 * p1 + t2 * p2 + vh * math::sqrt((1.0 - p1 * p1 - p2 * p2).max(0.0));
    Vec3::new(alpha * nh.x, alpha * nh.y, nh.z.max(0.0)).normalize()
}

/// The density of [`sample_vndf`] in `m` (solid angle of `m`): `G1(wo, m)·max(0, wo·m)·D(m)/wo_z`,
/// for `wo.z > 0`.
#[inline]
pub fn vndf_pdf(wo: Vec3, m: Vec3, alpha: f32) -> f32 {
    g1_over_cos(wo, alpha) * wo.dot(m).max(0.0) * d(m, alpha)
}

/// Mirror reflection of `v` about the unit normal `m`: `2(v·m)m − v`.
#[inline]
pub fn reflect(v: Vec3, m: Vec3) -> Vec3 {
    m * (2.0 * v.dot(m)) - v
}
