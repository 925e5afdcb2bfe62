//! Watertight ray–triangle intersection (Woop, Benthin & Wald 2013, JCGT 2(1)).

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use super::Ray;

/// A triangle's three vertex positions, GPU layout (48 bytes; `w` components are zero).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct TriVerts {
    /// Vertex 0.
    pub p0: [f32; 4],
    /// Vertex 1.
    pub p1: [f32; 4],
    /// Vertex 2.
    pub p2: [f32; 4],
}

impl TriVerts {
    /// From three points.
    pub fn new(a: Vec3, b: Vec3, c: Vec3) -> TriVerts {
        TriVerts {
            p0: a.extend(0.0).to_array(),
            p1: b.extend(0.0).to_array(),
            p2: c.extend(0.0).to_array(),
        }
    }
    /// The three points.
    #[inline]
    pub fn points(&self) -> [Vec3; 3] {
        [self.p0, self.p1, self.p2].map(|p| Vec3::new(p[0], p[1], p[2]))
    }
    /// Unnormalised geometric normal `(p1−p0)×(p2−p0)` (front = counter-clockwise).
    pub fn normal(&self) -> Vec3 {
        let [a, b, c] = self.points();
        (b - a).cross(c - a)
    }
    /// Area.
    pub fn area(&self) -> f32 {
        0.5 * self.normal().length()
    }
}

/// Per-ray constants of the watertight test.
#[derive(Clone, Copy, Debug)]
pub struct RayPrecomp {
    /// Ray origin.
    pub org: Vec3,
    /// Permuted axes (kz = dominant direction axis).
    pub k: [usize; 3],
    /// Shear constants Sx, Sy, Sz.
    pub s: [f32; 3],
}

impl RayPrecomp {
    /// Precomputes the shear for `ray`.
    pub fn new(_ray: &Ray) -> RayPrecomp {
        todo!("watertight test: ray precomputation")
    }
}

/// Tests `tri` against the ray; returns `(t, u, v)` for a hit with `t_min < t <= t_best`.
pub fn intersect_triangle(
    _pre: &RayPrecomp,
    _tri: &TriVerts,
    _t_min: f32,
    _t_best: f32,
) -> Option<(f32, f32, f32)> {
    todo!("watertight test")
}
