// Every buffer a stage may bind (group 0). A pipeline's layout holds only the bindings its
// entry point uses, so no path-tracing stage binds more than 8 storage buffers (the default
// limit); the hybrid shade stage binds 10 (checked against the adapter before it is built).

@group(0) @binding(0) var<uniform> frame: FrameParams;
@group(0) @binding(1) var<uniform> camera: CameraFrame;
@group(0) @binding(2) var<uniform> scene_info: SceneInfo;
// CTRL_* words: lane counts and counters.
@group(0) @binding(3) var<storage, read_write> ctrl: array<atomic<u32>>;
@group(0) @binding(4) var<storage, read> tris: array<TriVerts>;
// kd nodes (2 words each), leaf triangle indices, triangle materials, emitters (2 words each).
@group(0) @binding(5) var<storage, read> scene_u: array<u32>;
// Materials (3 vec4 each), then shading normals (3 vec4 per triangle).
@group(0) @binding(6) var<storage, read> scene_f: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> tiles: array<TileRecord>;
@group(0) @binding(8) var<storage, read_write> film: array<FilmPixel>;
// Radiance of every path of the pass, by path id.
@group(0) @binding(9) var<storage, read_write> results: array<vec4<f32>>;
// The live lanes (structure of arrays, compacted after every bounce).
@group(0) @binding(10) var<storage, read_write> rays: array<Ray>;
@group(0) @binding(11) var<storage, read_write> paths: array<PathState>;
@group(0) @binding(12) var<storage, read_write> hits: array<Hit>;
@group(0) @binding(13) var<storage, read_write> masks: array<u32>;
@group(0) @binding(14) var<storage, read_write> trace_states: array<TraceState>;
@group(0) @binding(15) var<storage, read_write> leaf_lists: array<LeafList>;
// Compaction targets (the other half of the ping-pong pair).
@group(0) @binding(16) var<storage, read_write> rays_out: array<Ray>;
@group(0) @binding(17) var<storage, read_write> paths_out: array<PathState>;
@group(0) @binding(18) var<storage, read_write> scan: array<u32>;
@group(0) @binding(19) var<storage, read_write> block_sums: array<u32>;
// Hybrid mode (irradiance cache), bound only by the hybrid kernels (Kernel::HYBRID).
// The batch of the G-buffer, gather or probe dispatch.
@group(0) @binding(20) var<uniform> hybrid: HybridParams;
// G-buffer output, one texel per pixel of the batch.
@group(0) @binding(21) var<storage, read_write> gbuf_out: array<GBufferTexel>;
// Gather points (the call's from points_at; a merged gather keeps its batch's points in front),
// or probe queries.
@group(0) @binding(22) var<storage, read> gather_points: array<CachePoint>;
// One GatherSample (radiance, first-hit distance) per gather ray of the batch, or probe answers.
@group(0) @binding(23) var<storage, read_write> gather_out: array<vec4<f32>>;
// The uploaded cache: records, the hash grid (cells, then references) and its uniform.
@group(0) @binding(24) var<storage, read> cache_records: array<CacheRecord>;
@group(0) @binding(25) var<storage, read> cache_grid: array<u32>;
@group(0) @binding(26) var<uniform> cache_info: CacheInfo;
// Merged gather: per (point, ray) of the batch, rgb Σ L and w Σ 1/r over the rounds so far.
@group(0) @binding(27) var<storage, read_write> gather_sums: array<vec4<f32>>;
// Merged gather: the rounds of each point of the batch, then the owners of the call's points.
@group(0) @binding(28) var<storage, read_write> gather_meta: array<u32>;
// Merged gather: per point, the first round's statistics (one vec4) or the record (nine).
@group(0) @binding(29) var<storage, read_write> gather_result: array<vec4<f32>>;
// Indirect dispatch arguments for the lane count (`DISPATCH_*` offsets): written by
// `compact_finish`, read by `dispatch_workgroups_indirect` (never bound with ctrl's readers).
@group(0) @binding(40) var<storage, read_write> dispatch_args: array<u32>;

// Workgroup size of the per-lane kernels.
const WG: u32 = 64u;

// Linear lane index of a (possibly 2-D) dispatch of `wg`-wide workgroups.
fn lane_index(gid: vec3<u32>, nwg: vec3<u32>, wg: u32) -> u32 {
    return gid.y * nwg.x * wg + gid.x;
}

fn lane_count() -> u32 {
    return atomicLoad(&ctrl[CTRL_ALIVE]);
}

// Whether the split kernels' fresh trace states answer occlusion (any hit) instead of the
// closest hit (the merged kernels have separate occlusion entry points).
fn trace_any_hit() -> bool {
    return atomicLoad(&ctrl[CTRL_ANY_HIT]) != 0u;
}
