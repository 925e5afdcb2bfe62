//! Materials, in `DESIGN.md`'s convention (which is also the references' Mitsuba 3 mapping).

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// The closed set of surface models. Every material is single-lobe.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MaterialKind {
    /// Lambertian diffuse, reflectance `albedo`, two-sided.
    Lambert = 0,
    /// GGX rough conductor with Fresnel = 1, tinted by `albedo`, roughness `alpha`, two-sided.
    Conductor = 1,
    /// Perfect mirror, reflectance `albedo`, two-sided.
    Mirror = 2,
    /// Smooth dielectric of index `ior` (outside 1.0).
    Glass = 3,
    /// Rough (GGX) dielectric of index `ior`, roughness `alpha`.
    RoughGlass = 4,
}

impl MaterialKind {
    /// From the `kind` word of a [`Material`]; unknown values read as Lambert.
    pub fn from_u32(k: u32) -> MaterialKind {
        match k {
            1 => MaterialKind::Conductor,
            2 => MaterialKind::Mirror,
            3 => MaterialKind::Glass,
            4 => MaterialKind::RoughGlass,
            _ => MaterialKind::Lambert,
        }
    }
    /// True for lobes that are a Dirac delta (no light sampling, no MIS).
    pub fn is_delta(self) -> bool {
        matches!(self, MaterialKind::Mirror | MaterialKind::Glass)
    }
}

/// A material record, shared with the GPU (48 bytes, mirrors `Material` in WGSL).
///
/// Any material may also emit: `emission` > 0 makes the triangle a one-sided area light emitting
/// from its front (counter-clockwise) face with radiance `emission`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct Material {
    /// A [`MaterialKind`] as `u32`.
    pub kind: u32,
    /// GGX roughness α (conductor, rough glass).
    pub alpha: f32,
    /// Index of refraction (glass).
    pub ior: f32,
    /// Reserved, zero.
    pub _pad: u32,
    /// Reflectance (rgb, w unused).
    pub albedo: [f32; 4],
    /// Emitted radiance (rgb, w unused).
    pub emission: [f32; 4],
}

impl Material {
    fn new(kind: MaterialKind, albedo: Vec3, alpha: f32, ior: f32) -> Material {
        Material {
            kind: kind as u32,
            alpha,
            ior,
            _pad: 0,
            albedo: albedo.extend(0.0).to_array(),
            emission: [0.0; 4],
        }
    }
    /// Lambertian diffuse.
    pub fn lambert(albedo: Vec3) -> Material {
        Material::new(MaterialKind::Lambert, albedo, 1.0, 1.0)
    }
    /// GGX rough conductor (Fresnel = 1), α clamped to at least 1e-3 as in DESIGN.md.
    pub fn conductor(albedo: Vec3, alpha: f32) -> Material {
        Material::new(MaterialKind::Conductor, albedo, alpha.max(1e-3), 1.0)
    }
    /// Perfect mirror.
    pub fn mirror(reflectance: Vec3) -> Material {
        Material::new(MaterialKind::Mirror, reflectance, 0.0, 1.0)
    }
    /// Smooth (`alpha == 0`) or rough dielectric.
    pub fn glass(ior: f32, alpha: f32) -> Material {
        if alpha > 0.0 {
            Material::new(MaterialKind::RoughGlass, Vec3::ONE, alpha.max(1e-3), ior)
        } else {
            Material::new(MaterialKind::Glass, Vec3::ONE, 0.0, ior)
        }
    }
    /// The default for faces without a material: grey Lambert, Kd 0.8.
    pub fn default_grey() -> Material {
        Material::lambert(Vec3::splat(0.8))
    }
    /// Adds emission (a one-sided area light on the front face).
    pub fn with_emission(mut self, radiance: Vec3) -> Material {
        self.emission = radiance.extend(0.0).to_array();
        self
    }
    /// The material kind.
    pub fn kind(&self) -> MaterialKind {
        MaterialKind::from_u32(self.kind)
    }
    /// Reflectance as a vector.
    pub fn albedo(&self) -> Vec3 {
        Vec3::new(self.albedo[0], self.albedo[1], self.albedo[2])
    }
    /// Emitted radiance as a vector.
    pub fn emission(&self) -> Vec3 {
        Vec3::new(self.emission[0], self.emission[1], self.emission[2])
    }
    /// True when the material emits.
    pub fn is_emissive(&self) -> bool {
        self.emission[..3].iter().any(|&c| c > 0.0)
    }
}

impl Default for Material {
    fn default() -> Self {
        Material::default_grey()
    }
}
