//! Lambertian diffuse reflection (Mitsuba 3 `diffuse` inside `twosided`).
//!
//! `f = ρ/π`; cosine-weighted sampling (`pdf = cosθ_i/π`, ALGORITHMS.md §10), so the sample weight
//! is exactly `ρ`.

use core::f32::consts::FRAC_1_PI;

use glam::Vec3;

use super::{BsdfEval, BsdfSample};
use crate::sampling::warp::cosine_hemisphere;

/// `f·cosθ_i` and pdf; zero unless `wo` and `wi` are strictly on the same side.
pub(super) fn eval(albedo: Vec3, wo: Vec3, wi: Vec3) -> BsdfEval {
    // Two-sided: mirror both directions to the front when the viewer is behind.
    let s = if wo.z < 0.0 { -1.0 } else { 1.0 };
    let (cos_o, cos_i) = (wo.z * s, wi.z * s);
    if cos_o <= 0.0 || cos_i <= 0.0 {
        return BsdfEval::ZERO;
    }
    let pdf = cos_i * FRAC_1_PI;
    BsdfEval {
        value: albedo * pdf,
        pdf,
    }
}

/// Cosine-weighted sample on `wo`'s side.
pub(super) fn sample(albedo: Vec3, wo: Vec3, u: [f32; 3]) -> Option<BsdfSample> {
    if wo.z == 0.0 {
        return None;
    }
    let s = if wo.z < 0.0 { -1.0 } else { 1.0 };
    // `u[0] < 1` keeps `z = sqrt(1 − u[0]) > 0`.
    let local = cosine_hemisphere(u[0], u[1]);
    Some(BsdfSample {
        wi: Vec3::new(local.x, local.y, local.z * s),
        weight: albedo,
        pdf: local.z * FRAC_1_PI,
        delta: false,
        eta: 1.0,
    })
}
