//! Material evaluation, importance sampling and pdfs, in the local shading frame (normal = +z).
//!
//! Conventions: `wo` points toward the viewer, `wi` toward the light, both unit, both away from
//! the surface. Opaque materials are two-sided: when `wo.z < 0` both directions are mirrored to
//! the front (Mitsuba's `twosided`). Dielectrics are two-sided by nature: `wo.z < 0` means the
//! viewer is inside (index `ior`), outside is 1.0.

use glam::Vec3;

use crate::scene::Material;

/// `f(wo, wi)·|cos θ_i|` and the solid-angle pdf of sampling `wi` given `wo`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfEval {
    /// BSDF value times |cos θ_i|.
    pub value: Vec3,
    /// Solid-angle pdf of [`sample`] producing `wi`.
    pub pdf: f32,
}

/// A sampled direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfSample {
    /// Sampled incident direction (local frame).
    pub wi: Vec3,
    /// `f·|cos θ_i| / pdf` (for delta lobes: the lobe's weight).
    pub weight: Vec3,
    /// Solid-angle pdf (1 for delta lobes, by convention, with `delta` set).
    pub pdf: f32,
    /// True for a Dirac lobe (mirror, smooth glass): no light sampling, no MIS.
    pub delta: bool,
    /// Relative index of refraction crossed (η_i/η_o for a refraction, 1 for a reflection), for
    /// Russian roulette (`q = min(max(β)·η², 0.95)`).
    pub eta: f32,
}

/// Evaluates the material (zero for delta lobes).
pub fn eval(_m: &Material, _wo: Vec3, _wi: Vec3) -> BsdfEval {
    todo!("bsdf eval")
}

/// Samples `wi` from `u` in [0,1)³; `None` when the sample carries no energy.
pub fn sample(_m: &Material, _wo: Vec3, _u: [f32; 3]) -> Option<BsdfSample> {
    todo!("bsdf sample")
}
