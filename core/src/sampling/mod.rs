//! Random numbers and sample warps shared by every backend.
//!
//! Random numbers are *counter-based*: a number is a hash of (seed, pixel, sample index, bounce,
//! dimension), so any backend, thread count or batch order gives the same value for the same
//! path vertex. WGSL mirrors [`rng`] bit for bit.

pub mod rng;
pub mod warp;

pub use rng::{owen_scramble, pixel_jitter, sobol_second_dim, Dim, PathRng};
pub use warp::{concentric_disk, cosine_hemisphere, orthonormal_basis, uniform_triangle, Frame};
