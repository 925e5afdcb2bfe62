//! Dielectric interfaces: smooth (Mitsuba 3 `dielectric`) and rough GGX (Mitsuba 3
//! `roughdielectric`, `distribution: ggx`, `sample_visible: true`), both for radiance transport
//! (paths traced from the camera), outside index 1.0.
//!
//! Notation (ALGORITHMS.md §10): `η_o` is the index on `ω_o`'s (viewer's) side, `η_i` the index on
//! the side `ω_i` leaves into, and `eta = η_i/η_o` the relative index of the crossing (Mitsuba's
//! `eta_it`). `wo.z < 0` means the viewer is inside (`η_o = ior`).
//!
//! Radiance scaling: a refracted camera path carries radiance from a medium of index `η_i` into
//! one of index `η_o`, which scales radiance by `(η_o/η_i)² = 1/eta²` — Mitsuba 3 multiplies the
//! transmission weight by `eta_ti² = 1/eta_it²` when `ctx.mode == TransportMode::Radiance` (in
//! both `dielectric::sample` and `roughdielectric::eval/sample`), and so do we. Without that
//! factor reflection + transmission conserve energy exactly (smooth) or up to the single-scattering
//! loss (rough). [`BsdfSample::eta`] is Mitsuba's `bs.eta`: `eta_it = η_i/η_o` for a refraction, 1
//! for a reflection, so a path's product of `eta`s is `η_last/η_camera` and Russian roulette's
//! `max(β)·η²` undoes the radiance scaling.
//!
//! Glass ignores `albedo` (Mitsuba's `specular_reflectance`/`specular_transmittance` default to 1,
//! which is what the MTL mapping uses).

use glam::Vec3;

use super::ggx;
use super::{BsdfEval, BsdfSample};
use crate::math;

/// Exact unpolarised Fresnel reflectance of a dielectric interface, and `|cos θ_t|`.
///
/// `cos_o` is `|cos θ|` on the incident (viewer's) side, `eta = η_i/η_o` (transmitted over
/// incident). Returns `(F, cos θ_t)` with `cos θ_t ≥ 0`; total internal reflection gives `(1, 0)`.
///
/// Formulas (ALGORITHMS.md §10, Born & Wolf §1.5, divided through by `η_o`):
/// `cos²θ_t = 1 − (1 − cos²θ)/eta²`, `r_s = (cos θ − eta cos θ_t)/(cos θ + eta cos θ_t)`,
/// `r_p = (eta cos θ − cos θ_t)/(eta cos θ + cos θ_t)`, `F = (r_s² + r_p²)/2`.
/// `cos²θ_t` is formed as `cos²θ/eta² + (1 − 1/eta²)`, which is exactly `cos²θ` for `eta = 1`, so an
/// index-matched interface gives exactly `F = 0` and `cos θ_t = cos θ` (the object vanishes).
/// Grazing incidence (`cos θ = 0`) gives `F = 1` except for `eta = 1` (0, Mitsuba's
/// `index_matched` special case); the denominators are clamped to stay finite there.
#[inline]
pub fn fresnel(cos_o: f32, eta: f32) -> (f32, f32) {
    let inv = 1.0 / eta;
    let inv2 = inv * inv;
    let cos_t2 = inv2 * (cos_o * cos_o) + (1.0 - inv2);
    let cos_t = math::sqrt(cos_t2.max(0.0));
    let rs = (cos_o - eta * cos_t) / (cos_o + eta * cos_t).max(f32::MIN_POSITIVE);
    let rp = (eta * cos_o - cos_t) / (eta * cos_o + cos_t).max(f32::MIN_POSITIVE);
    let f = (0.5 * (rs * rs + rp * rp)).min(1.0);
    if cos_t2 < 0.0 {
        (1.0, 0.0)
    } else {
        (f, cos_t)
    }
}

/// `eta = η_i/η_o` seen from `wo`: `ior` entering from outside, `1/ior` leaving.
#[inline]
fn relative_eta(ior: f32, wo: Vec3) -> f32 {
    if wo.z < 0.0 {
        1.0 / ior
    } else {
        ior
    }
}

/// Smooth dielectric: reflect with probability `F` (weight 1), else refract by Snell's law with
/// weight `1/eta² = (η_o/η_i)²`. TIR always reflects. Both lobes are Dirac deltas.
pub(super) fn sample_smooth(ior: f32, wo: Vec3, u: [f32; 3]) -> Option<BsdfSample> {
    let s = if wo.z < 0.0 { -1.0 } else { 1.0 };
    let eta = relative_eta(ior, wo);
    let (f, cos_t) = fresnel(wo.z * s, eta);
    let reflect = u[2] < f;
    let inv = 1.0 / eta;
    // Refraction about n = ±z: the tangential part scales by 1/eta, the normal part flips side.
    // For eta = 1 this is exactly -wo (cos_t == |wo.z|, see `fresnel`).
    let wi = if reflect {
        Vec3::new(-wo.x, -wo.y, wo.z)
    } else {
        Vec3::new(-inv * wo.x, -inv * wo.y, -s * cos_t)
    };
    Some(BsdfSample {
        wi,
        weight: Vec3::splat(if reflect { 1.0 } else { inv * inv }),
        pdf: 1.0,
        delta: true,
        eta: if reflect { 1.0 } else { eta },
    })
}

/// The index-matched (`ior = 1`) rough interface: the microsurface refracts nothing, so light
/// passes straight through. Mitsuba 3 refuses `int_ior == ext_ior` for `roughdielectric`; we make
/// it invisible like the smooth case (a Dirac pass-through with weight 1, `eval` zero).
fn pass_through(wo: Vec3) -> BsdfSample {
    BsdfSample {
        wi: -wo,
        weight: Vec3::ONE,
        pdf: 1.0,
        delta: true,
        eta: 1.0,
    }
}

/// Lobe probability, half-vector Jacobian `dω_m/dω_i` and radiance scale of a rough-dielectric
/// configuration, in the frame where `o.z > 0` (Walter et al. 2007, eqs. 14 and 17):
/// reflection `(F, 1/(4 o·m), 1)`, refraction `(1 − F, eta²|i·m|/(o·m + eta i·m)², 1/eta²)`.
#[inline]
fn lobe(reflect: bool, f: f32, eta: f32, om: f32, im: f32) -> (f32, f32, f32) {
    let denom = om + eta * im;
    if reflect {
        (f, 0.25 / om, 1.0)
    } else {
        (
            1.0 - f,
            eta * eta * im.abs() / (denom * denom),
            1.0 / (eta * eta),
        )
    }
}

/// Rough dielectric (Walter et al. 2007 with the separable Smith `G2`):
///
/// `f_r·cosθ_i = F D G2 / (4 cosθ_o)`, `h = normalize(ω_o + ω_i)`;
/// `f_t·cosθ_i = |ω_i·h||ω_o·h|/cosθ_o · η_o²(1 − F) D G2/(η_i ω_i·h + η_o ω_o·h)²`,
/// `h = ±normalize(η_o ω_o + η_i ω_i)` oriented to `+n`. This is ALGORITHMS.md §10's `f_t`, and
/// Mitsuba 3's `roughdielectric::eval` in radiance mode (its Walter-form expression with
/// `η = eta` in the numerator, times the radiance scale `1/eta²`, which cancels that `η²`).
/// The pdf is `P(lobe)·D_ωo(h)·|dω_h/dω_i|`, `F = F(ω_o·h)`.
pub(super) fn eval_rough(ior: f32, alpha: f32, wo: Vec3, wi: Vec3) -> BsdfEval {
    if ior == 1.0 {
        return BsdfEval::ZERO;
    }
    // Work where the viewer is above: negating every vector (and so n) keeps all dot products,
    // and D, Λ, G1 are even, so this is Mitsuba's `mulsign(wi, cos_theta_i)` convention.
    let s = if wo.z < 0.0 { -1.0 } else { 1.0 };
    let (o, i) = (wo * s, wi * s);
    if o.z <= 0.0 || i.z == 0.0 {
        return BsdfEval::ZERO;
    }
    let eta = relative_eta(ior, wo);
    let reflect = i.z > 0.0;
    // Generalised half vector; it is nonzero because eta != 1.
    let h = o + i * if reflect { 1.0 } else { eta };
    let m = h.normalize() * if h.z < 0.0 { -1.0 } else { 1.0 };
    let (om, im) = (o.dot(m), i.dot(m));
    // Both directions must see the front of m from their own side of the macrosurface.
    if om <= 0.0 || im * i.z <= 0.0 {
        return BsdfEval::ZERO;
    }
    let (f, _) = fresnel(om, eta);
    let (p_lobe, jacobian, scale) = lobe(reflect, f, eta, om, im);
    let pdf = p_lobe * ggx::vndf_pdf(o, m, alpha) * jacobian;
    // value/pdf = G1(i, m)·scale = G2/G1(o)·scale, the weight `sample_rough` returns.
    let g1_i = i.z.abs() * ggx::g1_over_cos(i, alpha);
    let value = pdf * g1_i * scale;
    if pdf > 0.0 && value > 0.0 {
        BsdfEval {
            value: Vec3::splat(value),
            pdf,
        }
    } else {
        BsdfEval::ZERO
    }
}

/// Samples `m` from the visible normals of `ω_o`, then reflects with probability `F(ω_o·m)` or
/// refracts through `m`. Weights `G2/G1(ω_o) = G1(ω_i, m)` (reflection) and
/// `G1(ω_i, m)/eta²` (refraction); `None` when the direction ends on the wrong side.
pub(super) fn sample_rough(ior: f32, alpha: f32, wo: Vec3, u: [f32; 3]) -> Option<BsdfSample> {
    if ior == 1.0 {
        return Some(pass_through(wo));
    }
    let s = if wo.z < 0.0 { -1.0 } else { 1.0 };
    let o = wo * s;
    if o.z <= 0.0 {
        return None;
    }
    let eta = relative_eta(ior, wo);
    let m = ggx::sample_vndf(o, alpha, u[0], u[1]);
    let om = o.dot(m);
    if om <= 0.0 {
        return None;
    }
    let (f, cos_t) = fresnel(om, eta);
    let reflect = u[2] < f;
    let inv = 1.0 / eta;
    // Refraction through m (Walter et al. 2007, eq. 40): i = (o·m/eta − cosθ_t) m − o/eta,
    // so i·m = −cosθ_t and o + eta·i ∝ m.
    let i = if reflect {
        ggx::reflect(o, m)
    } else {
        m * (om * inv - cos_t) - o * inv
    };
    let im = i.dot(m);
    let (p_lobe, jacobian, scale) = lobe(reflect, f, eta, om, im);
    let pdf = p_lobe * ggx::vndf_pdf(o, m, alpha) * jacobian;
    // χ⁺ in G1 rejects a reflection below the horizon and a refraction back up.
    let g1_i = ggx::g1(i, m, alpha);
    if pdf.is_nan() || pdf <= 0.0 || g1_i <= 0.0 {
        return None;
    }
    Some(BsdfSample {
        wi: i * s,
        weight: Vec3::splat(g1_i * scale),
        pdf,
        delta: false,
        eta: if reflect { 1.0 } else { eta },
    })
}
