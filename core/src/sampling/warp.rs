//! Sample warps: disks, hemispheres, triangles, and the local shading frame.

use glam::{Vec2, Vec3};

use crate::math;

/// Shirley–Chiu concentric map from [0,1)² to the unit disk.
pub fn concentric_disk(u1: f32, u2: f32) -> Vec2 {
    let a = 2.0 * u1 - 1.0;
    let b = 2.0 * u2 - 1.0;
    if a == 0.0 && b == 0.0 {
        return Vec2::ZERO;
    }
    let (r, phi) = if a.abs() > b.abs() {
        (a, core::f32::consts::FRAC_PI_4 * (b / a))
    } else {
        (
            b,
            core::f32::consts::FRAC_PI_2 - core::f32::consts::FRAC_PI_4 * (a / b),
        )
    };
    Vec2::new(r * math::cos(phi), r * math::sin(phi))
}

/// Cosine-weighted direction about +z; pdf = cosθ/π.
pub fn cosine_hemisphere(u1: f32, u2: f32) -> Vec3 {
    let r = math::sqrt(u1);
    let phi = core::f32::consts::TAU * u2;
    Vec3::new(
        r * math::cos(phi),
        r * math::sin(phi),
        math::sqrt((1.0 - u1).max(0.0)),
    )
}

/// Uniform barycentrics `(b0, b1, b2)` on a triangle.
pub fn uniform_triangle(u1: f32, u2: f32) -> [f32; 3] {
    let s = math::sqrt(u1);
    [1.0 - s, s * (1.0 - u2), s * u2]
}

/// Branchless orthonormal basis around unit `n` (Duff et al. 2017, *Building an orthonormal basis,
/// revisited*, JCGT 6(1)).
pub fn orthonormal_basis(n: Vec3) -> (Vec3, Vec3) {
    let sign = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    (
        Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
        Vec3::new(b, sign + n.y * n.y * a, -n.y),
    )
}

/// A local frame: `n` is +z.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// Tangent (+x).
    pub s: Vec3,
    /// Bitangent (+y).
    pub t: Vec3,
    /// Normal (+z).
    pub n: Vec3,
}

impl Frame {
    /// The frame around unit `n`.
    pub fn new(n: Vec3) -> Frame {
        let (s, t) = orthonormal_basis(n);
        Frame { s, t, n }
    }
    /// World → local.
    #[inline]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }
    /// Local → world.
    #[inline]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.s * v.x + self.t * v.y + self.n * v.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn basis_is_orthonormal() {
        for n in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            Vec3::new(0.3, -0.5, 0.8).normalize(),
        ] {
            let f = Frame::new(n);
            assert!((f.s.length() - 1.0).abs() < 1e-5);
            assert!(f.s.dot(f.t).abs() < 1e-5 && f.s.dot(n).abs() < 1e-5);
            assert!((f.s.cross(f.t) - n).length() < 1e-5);
        }
    }

    #[test]
    fn disk_and_triangle_samples_are_in_range() {
        for i in 0..64 {
            for j in 0..64 {
                let (u, v) = (i as f32 / 64.0, j as f32 / 64.0);
                assert!(concentric_disk(u, v).length() <= 1.0 + 1e-6);
                let b = uniform_triangle(u, v);
                assert!(b.iter().all(|&x| x >= 0.0) && (b.iter().sum::<f32>() - 1.0).abs() < 1e-6);
                assert!(cosine_hemisphere(u, v).z >= 0.0);
            }
        }
    }
}
