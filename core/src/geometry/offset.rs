//! Robust ray-origin offsetting (Wächter & Binder 2019, Ray Tracing Gems ch. 6).

use glam::Vec3;

/// Moves `p` off the surface along `n` (unit geometric normal, already turned to the side the new
/// ray leaves on) by a distance that scales with the coordinates' magnitude.
pub fn offset_ray_origin(_p: Vec3, _n: Vec3) -> Vec3 {
    todo!("offset")
}
