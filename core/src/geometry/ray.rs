//! Rays and hits, in the binary layout of `candela trace` (`DESIGN.md`).

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// A ray segment `origin + t·dir` for `t` in `[t_min, t_max]`.
///
/// Layout (32 bytes): the `candela trace` ray record — origin xyz, direction xyz, tmin, tmax —
/// is `[origin, dir, t_min, t_max]`; this struct stores `t_min` after the origin so it maps onto two
/// `vec4<f32>` in WGSL. Use [`Ray::from_record`] / [`Ray::to_record`] for the file order.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct Ray {
    /// Origin.
    pub origin: [f32; 3],
    /// Start of the valid interval.
    pub t_min: f32,
    /// Direction (need not be unit length; `t` is measured in units of it).
    pub dir: [f32; 3],
    /// End of the valid interval (may be +inf).
    pub t_max: f32,
}

impl Ray {
    /// A ray from `origin` along `dir` over `[t_min, t_max]`.
    pub fn new(origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Ray {
        Ray {
            origin: origin.to_array(),
            t_min,
            dir: dir.to_array(),
            t_max,
        }
    }
    /// Origin as a vector.
    #[inline]
    pub fn o(&self) -> Vec3 {
        Vec3::from_array(self.origin)
    }
    /// Direction as a vector.
    #[inline]
    pub fn d(&self) -> Vec3 {
        Vec3::from_array(self.dir)
    }
    /// From a `trace` file record: origin xyz, direction xyz, tmin, tmax.
    pub fn from_record(r: [f32; 8]) -> Ray {
        Ray {
            origin: [r[0], r[1], r[2]],
            t_min: r[6],
            dir: [r[3], r[4], r[5]],
            t_max: r[7],
        }
    }
    /// To a `trace` file record.
    pub fn to_record(&self) -> [f32; 8] {
        let (o, d) = (self.origin, self.dir);
        [o[0], o[1], o[2], d[0], d[1], d[2], self.t_min, self.t_max]
    }
    /// True when every component is finite, the direction is non-zero and `t_min <= t_max`
    /// (`t_max` may be +inf). Invalid rays are reported as misses by every tracer.
    pub fn is_valid(&self) -> bool {
        let finite = self
            .origin
            .iter()
            .chain(self.dir.iter())
            .all(|c| c.is_finite());
        finite
            && self.dir.iter().any(|&c| c != 0.0)
            && self.t_min.is_finite()
            && !self.t_max.is_nan()
            && self.t_min >= 0.0
            && self.t_min <= self.t_max
    }
}

/// A closest hit: the `candela trace` hit record `(t, triangle, u, v)`.
///
/// The hit point is `(1−u−v)·v0 + u·v1 + v·v2`; a miss has `triangle == u32::MAX` and `t = +inf`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct Hit {
    /// Ray parameter of the hit.
    pub t: f32,
    /// Triangle index in scene order, `u32::MAX` for a miss.
    pub triangle: u32,
    /// Barycentric weight of `v1`.
    pub u: f32,
    /// Barycentric weight of `v2`.
    pub v: f32,
}

impl Hit {
    /// The miss record.
    pub const MISS: Hit = Hit {
        t: f32::INFINITY,
        triangle: u32::MAX,
        u: 0.0,
        v: 0.0,
    };
    /// True when something was hit.
    #[inline]
    pub fn is_hit(&self) -> bool {
        self.triangle != u32::MAX
    }
}
