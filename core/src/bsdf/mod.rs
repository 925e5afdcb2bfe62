//! Material evaluation, importance sampling and pdfs, in the local shading frame (normal = +z).
//!
//! Conventions: `wo` points toward the viewer, `wi` toward the light, both unit, both away from
//! the surface. Opaque materials are two-sided: when `wo.z < 0` both directions are mirrored to
//! the front (Mitsuba's `twosided`). Dielectrics are two-sided by nature: `wo.z < 0` means the
//! viewer is inside (index `ior`), outside is 1.0.
//!
//! Every lobe matches its Mitsuba 3 counterpart in expectation (DESIGN.md's material table,
//! ALGORITHMS.md §10), for radiance transport:
//!
//! | kind | module | Mitsuba 3 |
//! |---|---|---|
//! | Lambert | `lambert` | `twosided(diffuse)` |
//! | Conductor | `conductor` | `twosided(roughconductor)`, GGX, `material: none`, `sample_visible: true` |
//! | Mirror | `mirror` | `twosided(conductor)`, `material: none` |
//! | Glass | `dielectric` | `dielectric` |
//! | RoughGlass | `dielectric` | `roughdielectric`, GGX, `sample_visible: true` |
//!
//! The contract between the three entry points: for a non-delta sample `s = sample(m, wo, u)`,
//! `eval(m, wo, s.wi)` returns `pdf == s.pdf` and `value == s.weight·s.pdf` (up to rounding), so
//! a path tracer can combine BSDF and light sampling with MIS. The code is kept free of
//! dynamic dispatch and data-dependent loops so that the WGSL port mirrors it line by line.

pub mod ggx;

mod conductor;
mod dielectric;
mod lambert;
mod mirror;

#[cfg(test)]
mod tests;

pub use dielectric::fresnel;

use glam::Vec3;

use crate::scene::{Material, MaterialKind};

/// `f(wo, wi)·|cos θ_i|` and the solid-angle pdf of sampling `wi` given `wo`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BsdfEval {
    /// BSDF value times |cos θ_i|.
    pub value: Vec3,
    /// Solid-angle pdf of [`sample`] producing `wi`.
    pub pdf: f32,
}

impl BsdfEval {
    /// No contribution and zero density (delta lobes, impossible configurations).
    pub const ZERO: BsdfEval = BsdfEval {
        value: Vec3::ZERO,
        pdf: 0.0,
    };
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
    /// Russian roulette (`q = min(max(β)·η², 0.95)`). This is Mitsuba 3's `bs.eta` (`eta_it`):
    /// `ior` when entering glass, `1/ior` when leaving.
    pub eta: f32,
}

/// Evaluates the material (zero for delta lobes).
pub fn eval(m: &Material, wo: Vec3, wi: Vec3) -> BsdfEval {
    match m.kind() {
        MaterialKind::Lambert => lambert::eval(m.albedo(), wo, wi),
        MaterialKind::Conductor => conductor::eval(m.albedo(), m.alpha, wo, wi),
        MaterialKind::Mirror | MaterialKind::Glass => BsdfEval::ZERO,
        MaterialKind::RoughGlass => dielectric::eval_rough(m.ior, m.alpha, wo, wi),
    }
}

/// Samples `wi` from `u` in [0,1)³; `None` when the sample carries no energy.
///
/// `u[0], u[1]` pick the direction (or microfacet normal), `u[2]` picks the dielectric lobe
/// (`Dim::Bsdf0..Bsdf2`).
pub fn sample(m: &Material, wo: Vec3, u: [f32; 3]) -> Option<BsdfSample> {
    match m.kind() {
        MaterialKind::Lambert => lambert::sample(m.albedo(), wo, u),
        MaterialKind::Conductor => conductor::sample(m.albedo(), m.alpha, wo, u),
        MaterialKind::Mirror => mirror::sample(m.albedo(), wo),
        MaterialKind::Glass => dielectric::sample_smooth(m.ior, wo, u),
        MaterialKind::RoughGlass => dielectric::sample_rough(m.ior, m.alpha, wo, u),
    }
}

/// The solid-angle pdf of [`sample`] producing `wi` from `wo` (0 for delta lobes); the same
/// number as `eval(m, wo, wi).pdf`.
pub fn pdf(m: &Material, wo: Vec3, wi: Vec3) -> f32 {
    eval(m, wo, wi).pdf
}
