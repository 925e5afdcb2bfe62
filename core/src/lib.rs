//! # candela-core
//!
//! The `#![no_std]` heart of Candela, a hybrid irradiance-cache + coherent adaptive path tracer
//! (see `PAPER.md`). It holds everything that is *policy* and *data*, and nothing that is
//! *execution*:
//!
//! | module | job |
//! |---|---|
//! | [`math`] | float shims (std or libm), axis-aligned boxes |
//! | [`geometry`] | rays, hits, watertight ray–triangle test, robust slab test, ray-origin offsetting |
//! | [`scene`] | meshes, materials, camera, emitters, validation, [`scene::Features`], the packed upload form |
//! | [`accel`] | the SAH kd-tree: O(N log N) build, flat nodes, stack and leaf-list traversal |
//! | [`sampling`] | the counter-based random numbers shared by every backend, sample warps |
//! | [`bsdf`] | material evaluation, importance sampling and pdfs |
//! | [`tiles`] | Morton order inside 16×16 (or 8×8) tiles |
//! | [`convergence`] | the paper's odd/even error estimate, tile records and the adaptive pass schedule |
//! | [`irradiance`] | the irradiance cache: screen-space placement, gather strata, records with gradients, neighbour clamping, interpolation, octree and hash-grid lookups |
//! | [`integrator`] | the per-path work of each of the seven stages: the CPU reference every backend mirrors |
//! | [`device`] | the `Device` trait: the seven stages as batch operations |
//! | [`driver`] | the render loop, generic over any `Device` |
//! | [`metrics`] | relMSE, RMSE, MAE against a reference; box downsampling |
//! | [`parallel`] | fork-join parallelism lent by the host ([`parallel::Join`]) for the kd build and the cache phase's host steps |
//!
//! A backend (`candela-cpu`, `candela-wgpu`) only executes stages; the driver here decides what
//! runs, on which tiles, and when to stop.
#![no_std]
#![forbid(unsafe_code)]

extern crate alloc;
#[cfg(feature = "std")]
extern crate std;

pub mod accel;
pub mod bsdf;
pub mod convergence;
pub mod device;
pub mod driver;
pub mod geometry;
pub mod integrator;
pub mod irradiance;
pub mod math;
pub mod metrics;
pub mod parallel;
pub mod sampling;
pub mod scene;
pub mod tiles;

pub use glam::{Vec2, Vec3, Vec3A};
