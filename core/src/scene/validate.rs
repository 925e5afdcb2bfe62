//! Scene validation: what a host hands in is checked once, then trusted by every stage.

use core::fmt;

use super::{Scene, NO_NORMAL};

/// Why a scene was rejected. Each variant names the element at fault.
#[derive(Clone, Debug, PartialEq)]
pub enum SceneError {
    /// A vertex position has a NaN or infinite coordinate.
    NonFinitePosition {
        /// Vertex index.
        vertex: usize,
    },
    /// A shading normal has a NaN or infinite component.
    NonFiniteNormal {
        /// Normal index.
        normal: usize,
    },
    /// A triangle references a vertex that does not exist.
    VertexOutOfRange {
        /// Triangle index.
        triangle: usize,
        /// The bad vertex index.
        vertex: u32,
    },
    /// A triangle references a shading normal that does not exist.
    NormalOutOfRange {
        /// Triangle index.
        triangle: usize,
        /// The bad normal index.
        normal: u32,
    },
    /// A triangle references a material that does not exist.
    MaterialOutOfRange {
        /// Triangle index.
        triangle: usize,
        /// The bad material index.
        material: u32,
    },
    /// A material parameter is NaN, infinite or out of its range.
    InvalidMaterial {
        /// Material index.
        material: usize,
        /// Which parameter.
        parameter: &'static str,
    },
    /// A camera parameter is NaN, infinite or out of its range.
    InvalidCamera {
        /// Which parameter.
        parameter: &'static str,
    },
    /// The scene has more triangles than 32-bit indices can number.
    TooManyTriangles,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SceneError::NonFinitePosition { vertex } => {
                write!(f, "vertex {vertex} has a NaN or infinite coordinate")
            }
            SceneError::NonFiniteNormal { normal } => {
                write!(f, "normal {normal} has a NaN or infinite component")
            }
            SceneError::VertexOutOfRange { triangle, vertex } => {
                write!(f, "triangle {triangle} references missing vertex {vertex}")
            }
            SceneError::NormalOutOfRange { triangle, normal } => {
                write!(f, "triangle {triangle} references missing normal {normal}")
            }
            SceneError::MaterialOutOfRange { triangle, material } => {
                write!(
                    f,
                    "triangle {triangle} references missing material {material}"
                )
            }
            SceneError::InvalidMaterial {
                material,
                parameter,
            } => {
                write!(f, "material {material}: invalid {parameter}")
            }
            SceneError::InvalidCamera { parameter } => write!(f, "camera: invalid {parameter}"),
            SceneError::TooManyTriangles => write!(f, "more than 2^32 - 2 triangles"),
        }
    }
}

impl core::error::Error for SceneError {}

/// What validation found that is legal but worth knowing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SceneReport {
    /// Zero-area triangles (kept in the numbering, never hit).
    pub degenerate_triangles: usize,
    /// Triangles whose shading normals were zero-length (shaded flat instead).
    pub flat_fallback_triangles: usize,
    /// Emissive triangles.
    pub emissive_triangles: usize,
}

/// Largest accepted emitted radiance component: sums of many such samples stay far from f32
/// overflow.
pub const MAX_EMISSION: f32 = 1e18;
/// Largest accepted reflectance component (above 1 a surface creates energy; allowed for
/// artistic use, bounded so throughput cannot overflow).
pub const MAX_ALBEDO: f32 = 1000.0;

fn finite3(v: glam::Vec3) -> bool {
    v.is_finite()
}

/// Checks every index, every number and the camera.
pub fn validate(scene: &Scene) -> Result<SceneReport, SceneError> {
    if scene.triangles.len() >= u32::MAX as usize - 1 {
        return Err(SceneError::TooManyTriangles);
    }
    if let Some(vertex) = scene.positions.iter().position(|p| !finite3(*p)) {
        return Err(SceneError::NonFinitePosition { vertex });
    }
    if let Some(normal) = scene.normals.iter().position(|n| !finite3(*n)) {
        return Err(SceneError::NonFiniteNormal { normal });
    }
    for (material, m) in scene.materials.iter().enumerate() {
        let bad = |parameter| {
            Err(SceneError::InvalidMaterial {
                material,
                parameter,
            })
        };
        if !m
            .albedo
            .iter()
            .all(|c| c.is_finite() && (0.0..=MAX_ALBEDO).contains(c))
        {
            return bad("reflectance (Kd/Ks): must lie in [0, 1000]");
        }
        // Finite is not enough: radiance near f32::MAX overflows the film sums (found by fuzzing).
        if !m
            .emission
            .iter()
            .all(|c| c.is_finite() && (0.0..=MAX_EMISSION).contains(c))
        {
            return bad("emission (Ke): must lie in [0, 1e18]");
        }
        if !(m.alpha.is_finite() && m.alpha >= 0.0) {
            return bad("roughness (Pr)");
        }
        if !(m.ior.is_finite() && m.ior > 0.0) {
            return bad("index of refraction (Ni)");
        }
    }
    let mut report = SceneReport::default();
    let (np, nn, nm) = (
        scene.positions.len() as u32,
        scene.normals.len() as u32,
        scene.materials.len() as u32,
    );
    for (triangle, t) in scene.triangles.iter().enumerate() {
        if let Some(&vertex) = t.vertices.iter().find(|&&v| v >= np) {
            return Err(SceneError::VertexOutOfRange { triangle, vertex });
        }
        if t.normals[0] != NO_NORMAL {
            if let Some(&normal) = t.normals.iter().find(|&&n| n >= nn) {
                return Err(SceneError::NormalOutOfRange { triangle, normal });
            }
            if t.normals
                .iter()
                .any(|&n| scene.normals[n as usize].length_squared() == 0.0)
            {
                report.flat_fallback_triangles += 1;
            }
        }
        if t.material >= nm {
            return Err(SceneError::MaterialOutOfRange {
                triangle,
                material: t.material,
            });
        }
        let [a, b, c] = scene.triangle_positions(triangle);
        if (b - a).cross(c - a).length_squared() == 0.0 {
            report.degenerate_triangles += 1;
        } else if scene.materials[t.material as usize].is_emissive() {
            report.emissive_triangles += 1;
        }
    }
    let c = &scene.camera;
    let cam_bad = |parameter| Err(SceneError::InvalidCamera { parameter });
    if !(c.eye.is_finite() && c.look_at.is_finite() && c.up.is_finite()) {
        return cam_bad("eye/look-at/up (not finite)");
    }
    if c.eye == c.look_at {
        return cam_bad("look-at (equal to eye)");
    }
    if c.up.cross(c.look_at - c.eye).length_squared() == 0.0 {
        return cam_bad("up (zero or parallel to the view direction)");
    }
    if !(c.vfov_deg > 0.0 && c.vfov_deg < 180.0) {
        return cam_bad("fov (must lie strictly between 0 and 180 degrees)");
    }
    if !(c.aperture_radius.is_finite() && c.aperture_radius >= 0.0) {
        return cam_bad("aperture (must be finite and >= 0)");
    }
    if c.aperture_radius > 0.0 && !(c.focus_distance.is_finite() && c.focus_distance > 0.0) {
        return cam_bad("focus distance (must be finite and > 0)");
    }
    if !(c.shutter[0].is_finite() && c.shutter[1].is_finite() && c.shutter[0] <= c.shutter[1]) {
        return cam_bad("shutter (open must be <= close, both finite)");
    }
    if let Some((e, l)) = c.motion {
        if !(e.is_finite() && l.is_finite()) || e == l {
            return cam_bad("motion end pose");
        }
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Material, Triangle};
    use glam::Vec3;

    fn one_triangle(m: Material) -> Scene {
        Scene {
            positions: alloc::vec![Vec3::ZERO, Vec3::X, Vec3::Y],
            triangles: alloc::vec![Triangle::flat([0, 1, 2], 0)],
            materials: alloc::vec![m],
            ..Scene::default()
        }
    }

    #[test]
    fn rejects_bad_numbers_and_names_them() {
        let huge =
            one_triangle(Material::lambert(Vec3::ONE).with_emission(Vec3::new(9.0, 0.0, 3.4e38)));
        assert!(matches!(
            validate(&huge),
            Err(SceneError::InvalidMaterial { material: 0, .. })
        ));
        let nan = one_triangle(Material::lambert(Vec3::new(f32::NAN, 0.0, 0.0)));
        assert!(validate(&nan).is_err());
        let mut bad_index = one_triangle(Material::default());
        bad_index.triangles[0].vertices[2] = 7;
        assert_eq!(
            validate(&bad_index),
            Err(SceneError::VertexOutOfRange {
                triangle: 0,
                vertex: 7
            })
        );
        let mut fov = one_triangle(Material::default());
        fov.camera.vfov_deg = 180.0;
        assert!(matches!(
            validate(&fov),
            Err(SceneError::InvalidCamera { .. })
        ));
    }

    #[test]
    fn counts_degenerate_triangles_without_rejecting_them() {
        let mut s = one_triangle(Material::default());
        s.positions.push(Vec3::new(2.0, 0.0, 0.0));
        s.triangles.push(Triangle::flat([0, 1, 3], 0)); // collinear
        assert_eq!(validate(&s).unwrap().degenerate_triangles, 1);
    }
}
