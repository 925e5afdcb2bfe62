//! Ray geometry shared by every backend: rays and hits (the `trace` file records), the watertight
//! ray–triangle test, the robust slab test and ray-origin offsetting.

pub mod offset;
pub mod ray;
pub mod slab;
pub mod triangle;

pub use offset::{offset_ray_origin, offset_ray_origin_bounded};
pub use ray::{Hit, Ray};
pub use triangle::{intersect_triangle, point_error_bound, RayPrecomp, TriVerts};
