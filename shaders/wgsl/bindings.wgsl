// Every buffer a stage may bind (group 0). A pipeline's layout holds only the bindings its
// entry point uses, so no stage binds more than 8 storage buffers (the default limit).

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

// Workgroup size of the per-lane kernels.
const WG: u32 = 64u;

// Linear lane index of a (possibly 2-D) dispatch of `wg`-wide workgroups.
fn lane_index(gid: vec3<u32>, nwg: vec3<u32>, wg: u32) -> u32 {
    return gid.y * nwg.x * wg + gid.x;
}

fn lane_count() -> u32 {
    return atomicLoad(&ctrl[CTRL_ALIVE]);
}
