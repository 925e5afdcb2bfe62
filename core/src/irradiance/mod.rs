//! The irradiance cache of the hybrid mode (PAPER §5.2, ALGORITHMS §9): everything that is an
//! *algorithm*; the devices only render the G-buffer and trace the gather rays.
//!
//! # One frame, step by step
//!
//! | step | who | what | here |
//! |---|---|---|---|
//! | 1 | device | G-buffer: first camera hit through every pixel centre | [`GBufferTexel`] |
//! | 2 | core | screen-space quadtree (Wang et al. 2009) + jittered extras | [`place_points`] |
//! | 3 | device | `M·N = 32·k` gather rays per point, coherent strata per warp | [`Stratification`], [`jitter`], [`GatherSample`] |
//! | 3b | core + device | more rounds where a gather's own error estimate is above the tolerance, merged where the samples are (only records come back) | [`RefineParams`], [`RoundMerge`], [`GatherRounds`] |
//! | 4 | core | irradiance, radius, rotational and translational gradients | [`build_record`] |
//! | 5 | core | neighbour clamping (Křivánek et al. 2006) | [`clamp_neighbours`] |
//! | 6 | core | lookup structures over the records | [`IrradianceCache::new`] ([`Octree`], [`HashGrid`]) |
//! | 7 | core (+ device) | coverage pass (after Frolov et al. 2013): new points where `Σw < w_min` (a GPU tests the texels, [`crate::device::Device::uncovered_texels`]); back to step 3, at most twice | [`coverage_pass`], [`coverage_pass_from_mask`] |
//! | 8 | device | upload `records`, `grid` (or `octree`); shading calls the lookup | [`CacheLookup`] |
//!
//! All records the GPU reads are `#[repr(C)]` bytemuck `Pod` structs made of 16-byte `[f32; 4]`
//! / `[u32; 4]` rows (WGSL `vec4` friendly): [`GBufferTexel`], [`CachePoint`], [`GatherSample`],
//! [`CacheRecord`], [`OctreeNode`], [`HashGridHeader`].
//!
//! # Conventions
//!
//! * Gather directions are in the local frame `crate::sampling::warp::Frame::new(n)` of the point's
//!   normal (z = n). A device must build world directions with exactly that frame
//!   ([`Stratification::world_direction`]), because [`build_record`] turns the gradients back
//!   into world space with it.
//! * Gather sample `i` of a point belongs to ray index `i` of [`Stratification`] (the ray → stratum
//!   map is [`Stratification::stratum`]).
//! * Radii: `R` (the record's validity radius, world units) is clamped to `[R⁻, R⁺] =
//!   [r_min, r_max] × footprint`; the weight reaches zero at the *influence radius* `R/(2κ)`
//!   (Tabellion & Lamorlette 2004). [`InterpParams::radius_bounds`] turns a wanted influence
//!   radius in pixels into `(r_min, r_max)`.
//! * Lookups never visit a record twice, and when more than `max_records` records have `w > 0`
//!   they keep the `max_records` largest weights (ties: lower index), then sum in record-index
//!   order. That makes brute force, octree and hash grid agree bit for bit, on any device.

mod analytic;
mod bucket_lists;
mod cache;
mod clamp;
mod gather_rounds;
mod gbuffer;
mod hash_grid;
mod interpolate;
mod octree;
mod placement;
mod record;
mod refine;
mod stratify;

pub use analytic::AnalyticScene;
pub use cache::{
    coverage_pass, coverage_pass_from_mask, coverage_pass_with, mask_bit, IrradianceCache,
    LookupKind,
};
pub use clamp::{clamp_neighbours, clamp_neighbours_with};
pub use gather_rounds::{FirstRound, GatherRounds};
pub use gbuffer::{
    footprint, raycast, raycast_gbuffer, AnalyticCamera, AnalyticShape, EdgeMap, GBufferGrid,
    GBufferTexel, CACHE_GBUFFER_TEXELS, EDGE_BORDER, EDGE_CREASE, EDGE_INVALID, EDGE_NONE,
    EDGE_SILHOUETTE,
};
pub use hash_grid::{HashGrid, HashGridHeader, HashGridParams, REF_LEVEL_SHIFT};
pub use interpolate::{
    contribution, weight, BruteForce, CacheLookup, InterpParams, Selection, MAX_RECORDS_CAP,
    PLANE_ROUNDING,
};
pub use octree::{Octree, OctreeNode, OCTREE_MAX_DEPTH};
pub use placement::{
    place_points, place_points_with, CachePoint, PlacementParams, POINT_COVERAGE, POINT_EXTRA,
    POINT_QUADTREE,
};
pub use record::{
    build_record, build_record_in, build_record_with, coverage_stand_in, first_round_distance,
    probe_radius, CacheRecord, GatherSample, RadiusEstimate, RecordBasis, RecordParams,
};
pub use refine::{relative_standard_error, RefineParams, RoundMerge};
pub use stratify::{jitter, Stratification, WARP};

/// `sqrt(1 − cos 10°)`: the normal term of the Tabellion–Lamorlette weight reaches 1 at 10°.
pub const SQRT_ONE_MINUS_COS_10: f32 = 0.123_257_68;

#[cfg(test)]
mod test_util;
