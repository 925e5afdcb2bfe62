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
