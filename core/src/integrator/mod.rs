//! The per-path work of the seven stages — the CPU reference every backend mirrors.
//!
//! Estimator (`--mode pt`): unidirectional path tracing with next-event estimation and multiple
//! importance sampling (power heuristic), Russian roulette from depth 5, maximum depth 32 — the
//! reference's (Mitsuba 3 `path`) estimator, so the two agree in expectation.
//!
//! Stage order for one pass (driven by [`crate::driver`]):
//! 1. [`generate`] — a camera ray per (tile, sample, Morton pixel) slot;
//! 2. and 3. traversal + intersection ([`crate::accel`]) — closest hits;
//! 4. [`shadow`] — `shadow_rays` light samples per vertex, their occlusion as a bit mask;
//! 5. [`shade`] — emission (MIS-weighted) and the unoccluded direct light;
//! 6. [`materials`] — BSDF sampling of the continuation ray, Russian roulette, termination;
//! 7. [`save_tile`] — each pixel adds its paths into its odd/even sums; the tile's `max_diff`.

pub mod cache_stages;
pub mod path;
pub mod stages;

pub use cache_stages::{gbuffer_texel, generate_gather, texel_from_hit};
pub use path::{FrameParams, PathState, MODE_HYBRID, MODE_PT};
pub use stages::{
    generate, materials, materials_at, path_vertex, save_tile, shade, shade_at, shadow, shadow_at,
    vertex, CacheUse, Vertex,
};
