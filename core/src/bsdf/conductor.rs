//! GGX rough conductor with Fresnel = 1, tinted by `Kd` (Mitsuba 3 `roughconductor`,
//! `distribution: ggx`, `material: none`, `sample_visible: true`, inside `twosided`).
//!
//! `f = Kd·D(h)·G2/(4 cosθ_i cosθ_o)` with `h = normalize(ω_o + ω_i)` and the separable Smith
//! `G2` (Walter et al. 2007; ALGORITHMS.md §10). `m` is drawn from the visible normals of `ω_o`
//! (Heitz 2018), so with `pdf(ω_i) = D_ωo(m)/(4 ω_o·m) = (G1(ω_o)/cosθ_o)·D(m)/4` the weight is
//! `Kd·G2/G1(ω_o) = Kd·G1(ω_i, m) ≤ Kd`.

use glam::Vec3;

use super::ggx;
use super::{BsdfEval, BsdfSample};

/// `f·cosθ_i` and pdf; zero unless `wo` and `wi` are strictly on the same side.
pub(super) fn eval(albedo: Vec3, alpha: f32, wo: Vec3, wi: Vec3) -> BsdfEval {
    // Two-sided: mirror both directions to the front when the viewer is behind.
    let s = if wo.z < 0.0 { -1.0 } else { 1.0 };
    let o = Vec3::new(wo.x, wo.y, wo.z * s);
    let i = Vec3::new(wi.x, wi.y, wi.z * s);
    if o.z <= 0.0 || i.z <= 0.0 {
        return BsdfEval::ZERO;
    }
    // Both are above the horizon, so |o + i| > 0 and h.z > 0.
    let h = (o + i).normalize();
    // pdf = D_o(h)/(4 o·h) = G1(o)/cosθ_o · D(h)/4  (the o·h factors cancel).
    let pdf = ggx::g1_over_cos(o, alpha) * ggx::d(h, alpha) * 0.25;
    // value = D G1(o) G1(i) / (4 cosθ_o) = pdf · G1(i).
    // (For a reflection h·o = h·i > 0, so χ⁺ only guards against rounding.)
    let g1_i = ggx::g1(i, h, alpha);
    let value = albedo * (pdf * g1_i);
    if pdf > 0.0 && g1_i > 0.0 && o.dot(h) > 0.0 {
        BsdfEval { value, pdf }
    } else {
        BsdfEval::ZERO
    }
}

/// VNDF sample; `None` when the reflected direction falls below the horizon.
pub(super) fn sample(albedo: Vec3, alpha: f32, wo: Vec3, u: [f32; 3]) -> Option<BsdfSample> {
    let s = if wo.z < 0.0 { -1.0 } else { 1.0 };
    let o = Vec3::new(wo.x, wo.y, wo.z * s);
    if o.z <= 0.0 {
        return None;
    }
    let m = ggx::sample_vndf(o, alpha, u[0], u[1]);
    let i = ggx::reflect(o, m);
    let pdf = ggx::g1_over_cos(o, alpha) * ggx::d(m, alpha) * 0.25;
    // G1(i, m) is 0 for i below the horizon (i·m = o·m ≥ 0 but i.z ≤ 0).
    let g1_i = ggx::g1(i, m, alpha);
    if pdf <= 0.0 || g1_i <= 0.0 || o.dot(m) <= 0.0 {
        return None;
    }
    Some(BsdfSample {
        wi: Vec3::new(i.x, i.y, i.z * s),
        weight: albedo * g1_i,
        pdf,
        delta: false,
        eta: 1.0,
    })
}
