// Shared GPU records. Each struct mirrors a `#[repr(C)]` Pod struct on the Rust side (member
// for member; `shaders/tests/layout.rs` checks sizes, alignments and offsets with naga's
// layouter). No `bool`; `vec3` only where Rust has `[f32; 3]` followed by a 4-byte member.

// candela_core::geometry::Ray (32 bytes).
struct Ray {
    origin: vec3<f32>,
    t_min: f32,
    dir: vec3<f32>,
    t_max: f32,
}

// candela_core::geometry::Hit (16 bytes).
struct Hit {
    t: f32,
    triangle: u32,
    u: f32,
    v: f32,
}

// candela_core::geometry::TriVerts (48 bytes).
struct TriVerts {
    p0: vec4<f32>,
    p1: vec4<f32>,
    p2: vec4<f32>,
}

// candela_core::scene::TriNormals (48 bytes).
struct TriNormals {
    n0: vec4<f32>,
    n1: vec4<f32>,
    n2: vec4<f32>,
}

// candela_core::scene::Material (48 bytes).
struct Material {
    kind: u32,
    alpha: f32,
    ior: f32,
    _pad: u32,
    albedo: vec4<f32>,
    emission: vec4<f32>,
}

// candela_core::scene::CameraFrame (144 bytes).
struct CameraFrame {
    eye0: vec4<f32>,
    u0: vec4<f32>,
    v0: vec4<f32>,
    w0: vec4<f32>,
    eye1: vec4<f32>,
    u1: vec4<f32>,
    v1: vec4<f32>,
    w1: vec4<f32>,
    size: vec4<u32>,
}

// candela_core::integrator::FrameParams (48 bytes).
struct FrameParams {
    width: u32,
    height: u32,
    tile_edge: u32,
    tiles_x: u32,
    seed: u32,
    max_depth: u32,
    rr_depth: u32,
    shadow_rays: u32,
    rays_per_pixel: u32,
    features: u32,
    mode: u32,
    _pad: u32,
}

// candela_core::integrator::PathState (64 bytes).
struct PathState {
    throughput: vec3<f32>,
    rng_key: u32,
    radiance: vec3<f32>,
    slot: u32,
    bounce: u32,
    flags: u32,
    bsdf_pdf: f32,
    eta: f32,
    time: f32,
    id: u32,
    sample: u32,
    pixel: u32,
}

// candela_core::convergence::TileRecord (16 bytes).
struct TileRecord {
    index: u32,
    counter: u32,
    max_diff: f32,
    samples: u32,
}

// candela_core::convergence::FilmPixel (32 bytes).
struct FilmPixel {
    odd: vec4<f32>,
    even: vec4<f32>,
}

// candela_core::accel::KdNode (8 bytes). Stored as two words of `scene_u`.
struct KdNode {
    word0: u32,
    word1: u32,
}

// candela_core::scene::lights::EmitterEntry (8 bytes). Stored as two words of `scene_u`.
struct EmitterEntry {
    triangle: u32,
    cdf: f32,
}

// candela_core::accel::LeafList (72 bytes).
struct LeafList {
    leaves: array<u32, 8>,
    t_exit: array<f32, 8>,
    count: u32,
    exhausted: u32,
}

// candela_core::accel::TraceState (32 bytes).
struct TraceState {
    best: Hit,
    t_cur: f32,
    restarts: u32,
    done: u32,
    flags: u32,
}

// candela_shaders::SceneInfo (64 bytes): where each packed array starts and the per-scene
// constants.
struct SceneInfo {
    // Tree bounds (xyz); bounds_min.w = 1 / total emitted power (0 without lights).
    bounds_min: vec4<f32>,
    bounds_max: vec4<f32>,
    // Words of `scene_u`: nodes at 0 (2 words each), then leaf_tris, tri_material, emitters.
    node_count: u32,
    leaf_base: u32,
    leaf_count: u32,
    tri_material_base: u32,
    emitter_base: u32,
    emitter_count: u32,
    // Vec4s of `scene_f`: materials at 0 (3 each), then normals (3 per triangle).
    normals_base: u32,
    tri_count: u32,
}

// ---- hybrid mode (irradiance cache) ----

// candela_core::irradiance::GBufferTexel (32 bytes). position.xyz: the hit point just off its
// surface (texel_from_hit); position.w: 1 = valid Lambertian hit; normal.w: the pixel footprint.
struct GBufferTexel {
    position: vec4<f32>,
    normal: vec4<f32>,
}

// candela_core::irradiance::CachePoint (48 bytes). position.w: footprint; pixel: x, y, y·W + x,
// kind.
struct CachePoint {
    position: vec4<f32>,
    normal: vec4<f32>,
    pixel: vec4<u32>,
}

// candela_core::irradiance::CacheRecord (144 bytes). position.w: radius R; gradients one row
// per colour channel (xyz).
struct CacheRecord {
    position: vec4<f32>,
    normal: vec4<f32>,
    irradiance: vec4<f32>,
    rot_grad: array<vec4<f32>, 3>,
    trans_grad: array<vec4<f32>, 3>,
}

// candela_shaders::records::CacheInfo (80 bytes): the hash grid's header
// (irradiance::HashGridHeader) and the interpolation parameters.
struct CacheInfo {
    // xyz: grid origin; w: level-0 cell side c0.
    grid_origin: vec4<f32>,
    // bucket mask, bit l = level l holds records, kappa (f32 bits), 1/c0 (f32 bits).
    grid_info: vec4<u32>,
    kappa: f32,
    w_min: f32,
    plane_slope: f32,
    normal_scale: f32,
    cos_lim: f32,
    max_records: u32,
    use_gradients: u32,
    // Words of `cache_grid`: [first, count] per bucket from 0, references from refs_base.
    refs_base: u32,
    record_count: u32,
    bucket_count: u32,
    plane_floor: f32,
    _pad1: u32,
}

// candela_shaders::records::HybridParams (64 bytes): the slice one hybrid dispatch covers, and
// the merged gather's owners and record options.
struct HybridParams {
    base: u32,
    count: u32,
    points_at: u32,
    rays_per_point: u32,
    strat_m: u32,
    strat_n: u32,
    block_j: u32,
    block_k: u32,
    owners_at: u32,
    record_flags: u32,
    r_min: f32,
    r_max: f32,
    sin_elevation: f32,
    gbuf_scale: u32,
    gbuf_width: u32,
    index_base: u32,
}
