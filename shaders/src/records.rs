//! GPU-only records shared by the WGSL sources and the wgpu backend (the scene-wide records
//! live in `candela-core`).

use bytemuck::{Pod, Zeroable};

/// Where each packed scene array starts, and the per-scene constants (64 bytes, a uniform;
/// mirrors `SceneInfo` in `types.wgsl`).
///
/// `scene_u` (u32 words) holds the kd nodes (2 words each) from 0, then the leaf triangle
/// indices at `leaf_base`, the triangle materials at `tri_material_base` and the emitters
/// (2 words each) at `emitter_base`. `scene_f` (vec4) holds the materials (3 each) from 0 and the
/// shading normals (3 per triangle) at `normals_base` (`u32::MAX` when there are none).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct SceneInfo {
    /// Tree bounds min (xyz); w: `1 / Σ area·luminance` of the emitters (0 without lights).
    pub bounds_min: [f32; 4],
    /// Tree bounds max (xyz).
    pub bounds_max: [f32; 4],
    /// kd nodes.
    pub node_count: u32,
    /// First word of the leaf triangle list.
    pub leaf_base: u32,
    /// Entries of the leaf triangle list.
    pub leaf_count: u32,
    /// First word of the per-triangle material indices.
    pub tri_material_base: u32,
    /// First word of the emitter table.
    pub emitter_base: u32,
    /// Emitters.
    pub emitter_count: u32,
    /// First vec4 of the shading normals, `u32::MAX` without normals.
    pub normals_base: u32,
    /// Triangles.
    pub tri_count: u32,
}

const _: () = assert!(core::mem::size_of::<SceneInfo>() == 64);

/// Indices of the words of the `ctrl` buffer (`CTRL_*` in `common.wgsl`).
pub mod ctrl {
    /// Lanes the next stage runs over.
    pub const ALIVE: usize = 0;
    /// The compacted count (written by the scan, moved to `ALIVE` by `compact_finish`).
    pub const NEXT: usize = 1;
    /// Rays still unresolved after the last split intersection round.
    pub const PENDING: usize = 2;
    /// Shadow rays traced this pass.
    pub const SHADOW: usize = 3;
    /// Non-finite samples replaced by zero this pass.
    pub const INVALID: usize = 4;
    /// The persistent-threads work counter.
    pub const WORK: usize = 5;
    /// Camera and continuation rays made this pass.
    pub const RAYS: usize = 6;
    /// Nonzero: the split kernels' fresh trace states return any hit instead of the closest
    /// (occlusion queries; the merged kernels have `occlusion` entry points, and the render's
    /// shadow stage has its own any-hit loop).
    pub const ANY_HIT: usize = 7;
    /// Hybrid mode: irradiance-cache lookups that found records this pass.
    pub const CACHE_HITS: usize = 8;
    /// Hybrid mode: lookups that found none (the vertex fell back to path tracing) this pass.
    pub const CACHE_MISSES: usize = 9;
    /// Words in the buffer.
    pub const WORDS: usize = 10;
}

/// Word offsets of the indirect dispatch arguments (`DISPATCH_*` in `common.wgsl`), each an
/// `(x, y, 1)` triple written by `compact_finish` for the new lane count.
pub mod dispatch {
    /// Per-lane kernels (`WG`-wide workgroups).
    pub const LANES: usize = 0;
    /// Compaction scan and scatter (`SCAN_WG`-wide workgroups).
    pub const SCAN: usize = 3;
    /// [`QUAD`] threads a lane (`bounce_finish_hybrid_quad`, `WG`-wide workgroups).
    pub const LANES_QUAD: usize = 6;
    /// Threads a path has in `bounce_finish_hybrid_quad` (`QUAD` in `common.wgsl`).
    pub const QUAD: u32 = 4;
    /// Words in the buffer.
    pub const WORDS: usize = 9;
}

/// The irradiance cache's uniform (hybrid mode; mirrors `CacheInfo` in `types.wgsl`, 80 bytes):
/// the hash grid's header (`candela_core::irradiance::HashGridHeader`, 32 bytes) and the
/// interpolation parameters (`InterpParams`) the shade stage needs.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct CacheInfo {
    /// `HashGridHeader::origin`: xyz grid origin, w level-0 cell side `c₀`.
    pub grid_origin: [f32; 4],
    /// `HashGridHeader::info`: bucket mask, level bits, κ (f32 bits), `1/c₀` (f32 bits).
    pub grid_info: [u32; 4],
    /// κ of the weight (influence radius `R/(2κ)`).
    pub kappa: f32,
    /// Smallest `Σw` of a hit.
    pub w_min: f32,
    /// `s` of the plane test (`InterpParams::plane_slope`).
    pub plane_slope: f32,
    /// `1/sqrt(1 − cos θ_max)`.
    pub normal_scale: f32,
    /// The weight's normal pre-test bound `1 − 1/(κ·s·κ·s)` (`s` = `normal_scale`), computed on
    /// the host exactly as `irradiance::weight` computes it.
    pub cos_lim: f32,
    /// Records one lookup keeps, clamped to `1..=MAX_RECORDS_CAP`.
    pub max_records: u32,
    /// 1: extrapolate with the gradients.
    pub use_gradients: u32,
    /// First word of the references in the grid buffer (after `2 · buckets` cell words).
    pub refs_base: u32,
    /// Records.
    pub record_count: u32,
    /// Buckets of the grid.
    pub bucket_count: u32,
    /// `ε` of the plane test (`InterpParams::plane_floor`).
    pub plane_floor: f32,
    /// Padding to 16 bytes.
    pub _pad1: u32,
}

const _: () = assert!(core::mem::size_of::<CacheInfo>() == 80);

/// The hybrid-mode kernels' batch uniform (mirrors `HybridParams` in `types.wgsl`, 64 bytes):
/// which slice of the G-buffer, the gather rays or the probe queries one dispatch covers, and
/// what the merged gather's kernels need (where the round's owners are, the record options).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct HybridParams {
    /// First item of the batch (row-major texel, point-major gather ray, query, or point).
    pub base: u32,
    /// Items in the batch.
    pub count: u32,
    /// Slot of `gather_points` that holds the call's point 0 (gather).
    pub points_at: u32,
    /// Gather rays per point, `M·N`.
    pub rays_per_point: u32,
    /// Polar rings `M`.
    pub strat_m: u32,
    /// Azimuthal sectors `N`.
    pub strat_n: u32,
    /// Rings of one warp's block of strata (`Stratification::block().0`).
    pub block_j: u32,
    /// Sectors of one warp's block (`Stratification::block().1`).
    pub block_k: u32,
    /// Merged gather: the word of `gather_meta` that holds the owner of the call's point 0, or
    /// [`NO_OWNERS`] for round 0 (point `i` is its own owner).
    pub owners_at: u32,
    /// Record options: [`RECORD_HARMONIC_MEAN`], [`RECORD_GRADIENT_LIMIT`],
    /// [`RECORD_DAMP_TRANSLATION`].
    pub record_flags: u32,
    /// `RecordParams::r_min` (pixel footprints).
    pub r_min: f32,
    /// `RecordParams::r_max` (pixel footprints).
    pub r_max: f32,
    /// `sin(RecordParams::min_elevation_deg)`, as `RecordBasis` computes it.
    pub sin_elevation: f32,
    /// G-buffer: frame pixels a texel along each axis (`GBufferGrid::scale`; 0 reads as 1).
    pub gbuf_scale: u32,
    /// G-buffer: texels a row (`GBufferGrid::width`).
    pub gbuf_width: u32,
    /// Gather: added to a point's index in the call where its random numbers are drawn (a
    /// first-hit probe of points that sit further on in the gather call they will be traced in).
    pub index_base: u32,
}

const _: () = assert!(core::mem::size_of::<HybridParams>() == 64);

/// [`HybridParams::owners_at`] of round 0: every point owns its own samples.
pub const NO_OWNERS: u32 = u32::MAX;
/// [`HybridParams::record_flags`]: Ward's harmonic-mean radius (`RadiusEstimate::HarmonicMean`).
pub const RECORD_HARMONIC_MEAN: u32 = 1;
/// [`HybridParams::record_flags`]: `RecordParams::gradient_limit`.
pub const RECORD_GRADIENT_LIMIT: u32 = 2;
/// [`HybridParams::record_flags`]: `RecordParams::damp_translation`.
pub const RECORD_DAMP_TRANSLATION: u32 = 4;
