//! # candela-shaders
//!
//! The WGSL sources of Candela's GPU stages (PAPER §4.1): one file per stage plus shared
//! modules, exposed as `&'static str`s and assembled by plain concatenation into one source per
//! stage file ([`source`]). The Rust twin of every function is in `candela-core`; the WGSL
//! mirrors it line by line, and the shared records in `types.wgsl` mirror core's `#[repr(C)]`
//! structs (checked by `tests/layout.rs` with naga's layouter).
//!
//! | module | job |
//! |---|---|
//! | `types.wgsl` | the shared records |
//! | `common.wgsl` | constants, float helpers in glam's evaluation order, Morton decode |
//! | `features.wgsl` | pipeline-overridable `HAS_*` constants ([`feature_constants`]) |
//! | `rng.wgsl` | the counter-based random numbers, bit for bit |
//! | `warp.wgsl` | sample warps and the shading frame |
//! | `camera.wgsl` | primary rays |
//! | `geometry.wgsl` | watertight triangle test, slab test, origin offsetting |
//! | `kdtree.wgsl` | stack traversal and the leaf-list kernels with kd-restart |
//! | `bsdf.wgsl` | the five material models |
//! | `surface.wgsl` | scene access: materials, surface points |
//! | `lights.wgsl` | emitter sampling, next-event samples, MIS |
//! | `vertex_steps.wgsl` | stages 4 and 6 at one vertex (shadow mask, continuation), for the separate and the fused kernels; the fused kernels' compacting append |
//! | `bindings.wgsl` | every buffer binding (a kernel binds the subset it uses, [`Kernel::bindings`]) |
//! | `irradiance.wgsl` | hybrid mode only ([`HYBRID_SHARED`]): the irradiance-cache lookup (hash grid, weights, selection) |
//!
//! Stage files: `generate`, `compact`, `trace_merged`, `trace_persistent`, `traverse`,
//! `intersect`, `shadow`, `shade`, `materials`, `save`, `bounce` (stages 4–6 fused with the
//! compaction, [`Kernel::FUSED`]), and `hybrid` (the hybrid mode's G-buffer,
//! gather, cached-shading and probe kernels, [`Kernel::HYBRID`], and its fused bounce,
//! [`Kernel::HYBRID_FUSED`]).

pub mod records;

pub use records::SceneInfo;

/// A named WGSL source file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Module {
    /// File name without extension.
    pub name: &'static str,
    /// WGSL text.
    pub source: &'static str,
}

macro_rules! wgsl {
    ($($(#[$m:meta])* $id:ident = $file:literal;)*) => {
        $($(#[$m])* pub const $id: Module = Module {
            name: $file,
            source: include_str!(concat!("../wgsl/", $file, ".wgsl")),
        };)*
        /// Every WGSL file, shared modules first.
        pub const ALL: &[Module] = &[$($id),*];
    };
}

wgsl! {
    /// Shared records.
    TYPES = "types";
    /// Constants and float helpers.
    COMMON = "common";
    /// Pipeline-overridable feature constants.
    FEATURES = "features";
    /// Random numbers.
    RNG = "rng";
    /// Sample warps.
    WARP = "warp";
    /// The camera.
    CAMERA = "camera";
    /// Ray geometry.
    GEOMETRY = "geometry";
    /// kd-tree traversal.
    KDTREE = "kdtree";
    /// Materials.
    BSDF = "bsdf";
    /// Scene access.
    SURFACE = "surface";
    /// Light sampling.
    LIGHTS = "lights";
    /// Stages 4 and 6 at one vertex, shared by the separate and the fused kernels.
    VERTEX_STEPS = "vertex_steps";
    /// Buffer bindings.
    BINDINGS = "bindings";
    /// Stage 1.
    GENERATE = "generate";
    /// Stream compaction.
    COMPACT = "compact";
    /// Stages 2+3 merged.
    TRACE_MERGED = "trace_merged";
    /// Stages 2+3 merged, persistent threads.
    TRACE_PERSISTENT = "trace_persistent";
    /// Stage 2 (split).
    TRAVERSE = "traverse";
    /// Stage 3 (split).
    INTERSECT = "intersect";
    /// Stage 4.
    SHADOW = "shadow";
    /// Stage 5.
    SHADE = "shade";
    /// Stage 6.
    MATERIALS = "materials";
    /// Stage 7.
    SAVE = "save";
    /// Stages 4–6 fused, with the compacting append (the indirect bounce loop).
    BOUNCE = "bounce";
    /// Hybrid mode: the irradiance-cache lookup (shared by the hybrid kernels only).
    IRRADIANCE = "irradiance";
    /// Hybrid mode: G-buffer, gather, shading with the cache, lookup probe.
    HYBRID = "hybrid";
}

/// The shared modules every stage source starts with (after the prelude).
pub const SHARED: &[Module] = &[
    TYPES,
    COMMON,
    FEATURES,
    RNG,
    WARP,
    CAMERA,
    GEOMETRY,
    KDTREE,
    BSDF,
    SURFACE,
    LIGHTS,
    VERTEX_STEPS,
    BINDINGS,
];

/// The stage files.
pub const STAGES: &[Module] = &[
    GENERATE,
    COMPACT,
    TRACE_MERGED,
    TRACE_PERSISTENT,
    TRAVERSE,
    INTERSECT,
    SHADOW,
    SHADE,
    MATERIALS,
    SAVE,
    BOUNCE,
    HYBRID,
];

/// Modules only the [`HYBRID`] stage file adds after [`SHARED`] (so that no path-tracing stage
/// carries cache code).
pub const HYBRID_SHARED: &[Module] = &[IRRADIANCE];

/// The traversal stack size used when none is given (`accel::MAX_DEPTH`).
pub const DEFAULT_STACK: u32 = 64;

/// The generated prelude: `KD_STACK`, the per-thread traversal stack size (the tree's depth
/// bound, clamped to 1..=64).
pub fn prelude(stack: u32) -> String {
    format!(
        "// Generated prelude.\nconst KD_STACK: u32 = {}u;\n\n",
        stack.clamp(1, 64)
    )
}

/// The full source of stage file `stage`: prelude, shared modules (plus [`HYBRID_SHARED`] for
/// [`HYBRID`]), stage file.
pub fn source(stage: Module, stack: u32) -> String {
    let mut s = prelude(stack);
    let extra: &[Module] = if stage == HYBRID { HYBRID_SHARED } else { &[] };
    for m in SHARED.iter().chain(extra).chain(std::iter::once(&stage)) {
        s.push_str("// ---- ");
        s.push_str(m.name);
        s.push_str(".wgsl ----\n");
        s.push_str(m.source);
        s.push('\n');
    }
    s
}

/// Binding numbers of `bindings.wgsl` that are uniforms.
pub const UNIFORM_BINDINGS: &[u32] = &[0, 1, 2, 20, 26];
/// Binding numbers of `bindings.wgsl` that are read-only storage.
pub const READ_ONLY_BINDINGS: &[u32] = &[4, 5, 6, 22, 24, 25];

/// The bindings of `bindings.wgsl` only the hybrid kernels use (20–29: batch uniform, G-buffer,
/// gather points and samples, cache records, grid and uniform, the merged gather's sums, rounds
/// and results).
pub const HYBRID_BINDINGS: std::ops::RangeInclusive<u32> = 20..=29;

/// One compute entry point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Kernel {
    /// Stage 1.
    Generate,
    /// Compaction: workgroup scans of the alive flags.
    CompactScan,
    /// Compaction: scan of the block totals.
    CompactSums,
    /// Compaction: the scatter.
    CompactScatter,
    /// Compaction: publish the new lane count.
    CompactFinish,
    /// Stages 2+3 merged.
    TraverseIntersect,
    /// Stages 2+3 merged, persistent threads.
    TraverseIntersectPersistent,
    /// Stages 2+3 merged, any hit (occlusion queries).
    Occlusion,
    /// Stages 2+3 merged, persistent threads, any hit.
    OcclusionPersistent,
    /// Split traversal: fresh trace states.
    TraceInit,
    /// Stage 2.
    Traverse,
    /// Stage 3.
    Intersect,
    /// Stage 4.
    Shadow,
    /// Stage 5.
    Shade,
    /// Stage 6.
    Materials,
    /// Stage 7: end the surviving paths.
    SaveFlush,
    /// Stage 7: accumulate and reduce per tile.
    Save,
    /// After the passes: the film's image and each tile's error-estimate sums.
    FilmResolve,
    /// Stages 4–6 fused, appending the surviving lanes (compaction without the scan kernels).
    BounceTail,
    /// The bounce loop's tail: each remaining path traced to its end in one thread.
    BounceFinish,
    /// Hybrid mode: one G-buffer texel per pixel of a batch.
    GBuffer,
    /// Hybrid mode: the gather paths of a batch (`integrator::generate_gather`).
    GatherGenerate,
    /// Hybrid mode: the first-hit distance of each gather ray (after the first traversal).
    GatherFirstHit,
    /// Hybrid mode, first-hit probe: each point's smallest elevated first-hit distance.
    GatherMinHit,
    /// Hybrid mode: the batch's gather samples (after the last bounce).
    GatherFinish,
    /// Hybrid mode, merged gather: folds the batch's samples into the per-ray sums.
    GatherMerge,
    /// Hybrid mode, merged gather: each point's first-round statistics.
    GatherRoundStats,
    /// Hybrid mode, merged gather: each point's record from the merged sums.
    GatherRecords,
    /// Hybrid mode, stage 5: shading with irradiance-cache lookups.
    ShadeHybrid,
    /// Hybrid mode: the bounce loop's tail with the cache lookups (each remaining path traced to
    /// its end in one thread).
    BounceFinishHybrid,
    /// Hybrid mode: [`Kernel::BounceFinishHybrid`] with four threads a path, which split each
    /// vertex's light samples (the same image, bit for bit).
    BounceFinishHybridQuad,
    /// Hybrid mode: cache lookups at host-given points (tests, debugging).
    CacheProbe,
    /// Hybrid mode: stages 4–6 fused with the cache lookups, appending the surviving lanes
    /// ([`Kernel::BounceTail`] with the hybrid shade stage).
    BounceTailHybrid,
    /// Hybrid mode, coverage pass: one bit per G-buffer texel, set where the cache misses.
    CacheCovers,
}

impl Kernel {
    /// Every path-tracing kernel: what every scene compiles and binds. The hybrid mode's
    /// kernels are [`Kernel::HYBRID`].
    pub const ALL: [Kernel; 18] = [
        Kernel::Generate,
        Kernel::CompactScan,
        Kernel::CompactSums,
        Kernel::CompactScatter,
        Kernel::CompactFinish,
        Kernel::TraverseIntersect,
        Kernel::TraverseIntersectPersistent,
        Kernel::Occlusion,
        Kernel::OcclusionPersistent,
        Kernel::TraceInit,
        Kernel::Traverse,
        Kernel::Intersect,
        Kernel::Shadow,
        Kernel::Shade,
        Kernel::Materials,
        Kernel::SaveFlush,
        Kernel::Save,
        Kernel::FilmResolve,
    ];

    /// The hybrid mode's kernels (stage file `hybrid`), built only once a render needs them.
    /// [`Kernel::ShadeHybrid`] binds 10 storage buffers, more than WebGPU's default limit of 8.
    pub const HYBRID: [Kernel; 13] = [
        Kernel::GBuffer,
        Kernel::GatherGenerate,
        Kernel::GatherFirstHit,
        Kernel::GatherMinHit,
        Kernel::GatherFinish,
        Kernel::GatherMerge,
        Kernel::GatherRoundStats,
        Kernel::GatherRecords,
        Kernel::ShadeHybrid,
        Kernel::BounceFinishHybrid,
        Kernel::BounceFinishHybridQuad,
        Kernel::CacheProbe,
        Kernel::CacheCovers,
    ];

    /// Kernels of the fused bounce loop, compiled only where the device allows `bounce_tail`'s
    /// 10 storage buffers (more than WebGPU's default limit of 8; `bounce_finish`, its tail,
    /// binds 7); without them the bounce loop runs the separate stages.
    pub const FUSED: [Kernel; 2] = [Kernel::BounceTail, Kernel::BounceFinish];

    /// The hybrid mode's fused bounce kernel, compiled only where the device allows its 12
    /// storage buffers; without it the hybrid passes run the separate stages.
    pub const HYBRID_FUSED: [Kernel; 1] = [Kernel::BounceTailHybrid];

    /// Whether the kernel is one of [`Kernel::HYBRID`] or [`Kernel::HYBRID_FUSED`].
    pub fn is_hybrid(self) -> bool {
        Kernel::HYBRID.contains(&self) || Kernel::HYBRID_FUSED.contains(&self)
    }

    /// Storage buffers (not uniforms) the kernel binds.
    pub fn storage_bindings(self) -> usize {
        self.bindings()
            .iter()
            .filter(|b| !UNIFORM_BINDINGS.contains(b))
            .count()
    }

    /// The WGSL entry point (also the pipeline label).
    pub fn entry_point(self) -> &'static str {
        match self {
            Kernel::Generate => "generate",
            Kernel::CompactScan => "compact_scan",
            Kernel::CompactSums => "compact_sums",
            Kernel::CompactScatter => "compact_scatter",
            Kernel::CompactFinish => "compact_finish",
            Kernel::TraverseIntersect => "traverse_intersect",
            Kernel::TraverseIntersectPersistent => "traverse_intersect_persistent",
            Kernel::Occlusion => "occlusion",
            Kernel::OcclusionPersistent => "occlusion_persistent",
            Kernel::TraceInit => "trace_init",
            Kernel::Traverse => "traverse",
            Kernel::Intersect => "intersect",
            Kernel::Shadow => "shadow",
            Kernel::Shade => "shade",
            Kernel::Materials => "materials",
            Kernel::SaveFlush => "save_flush",
            Kernel::Save => "save",
            Kernel::FilmResolve => "film_resolve",
            Kernel::BounceTail => "bounce_tail",
            Kernel::BounceFinish => "bounce_finish",
            Kernel::GBuffer => "gbuffer",
            Kernel::GatherGenerate => "gather_generate",
            Kernel::GatherFirstHit => "gather_first_hit",
            Kernel::GatherMinHit => "gather_min_hit",
            Kernel::GatherFinish => "gather_finish",
            Kernel::GatherMerge => "gather_merge",
            Kernel::GatherRoundStats => "gather_round_stats",
            Kernel::GatherRecords => "gather_records",
            Kernel::ShadeHybrid => "shade_hybrid",
            Kernel::BounceFinishHybrid => "bounce_finish_hybrid",
            Kernel::BounceFinishHybridQuad => "bounce_finish_hybrid_quad",
            Kernel::CacheProbe => "cache_probe",
            Kernel::BounceTailHybrid => "bounce_tail_hybrid",
            Kernel::CacheCovers => "cache_covers",
        }
    }

    /// The stage file that holds it.
    pub fn module(self) -> Module {
        match self {
            Kernel::Generate => GENERATE,
            Kernel::CompactScan
            | Kernel::CompactSums
            | Kernel::CompactScatter
            | Kernel::CompactFinish => COMPACT,
            Kernel::TraverseIntersect | Kernel::Occlusion => TRACE_MERGED,
            Kernel::TraverseIntersectPersistent | Kernel::OcclusionPersistent => TRACE_PERSISTENT,
            Kernel::TraceInit | Kernel::Traverse => TRAVERSE,
            Kernel::Intersect => INTERSECT,
            Kernel::Shadow => SHADOW,
            Kernel::Shade => SHADE,
            Kernel::Materials => MATERIALS,
            Kernel::SaveFlush | Kernel::Save | Kernel::FilmResolve => SAVE,
            Kernel::BounceTail | Kernel::BounceFinish => BOUNCE,
            Kernel::GBuffer
            | Kernel::GatherGenerate
            | Kernel::GatherFirstHit
            | Kernel::GatherMinHit
            | Kernel::GatherFinish
            | Kernel::GatherMerge
            | Kernel::GatherRoundStats
            | Kernel::GatherRecords
            | Kernel::ShadeHybrid
            | Kernel::BounceFinishHybrid
            | Kernel::BounceFinishHybridQuad
            | Kernel::CacheProbe
            | Kernel::BounceTailHybrid
            | Kernel::CacheCovers => HYBRID,
        }
    }

    /// The bindings (of `bindings.wgsl`) the entry point uses, ascending. `tests/bindings.rs`
    /// checks these against naga's analysis of the entry point.
    pub fn bindings(self) -> &'static [u32] {
        match self {
            Kernel::Generate => &[0, 1, 3, 7, 10, 11],
            Kernel::CompactScan => &[3, 11, 18, 19],
            Kernel::CompactSums => &[3, 19],
            Kernel::CompactScatter => &[3, 9, 10, 11, 16, 17, 18, 19],
            Kernel::CompactFinish => &[3, 40],
            Kernel::TraverseIntersect
            | Kernel::TraverseIntersectPersistent
            | Kernel::Occlusion
            | Kernel::OcclusionPersistent => &[2, 3, 4, 5, 10, 12],
            Kernel::TraceInit => &[3, 10, 12, 14],
            Kernel::Traverse => &[2, 3, 5, 10, 14, 15],
            Kernel::Intersect => &[2, 3, 4, 5, 10, 12, 14, 15],
            Kernel::Shadow => &[0, 2, 3, 4, 5, 6, 10, 11, 12, 13],
            Kernel::Shade => &[0, 2, 3, 4, 5, 6, 10, 11, 12, 13],
            Kernel::Materials => &[0, 2, 3, 4, 5, 6, 10, 11, 12],
            Kernel::SaveFlush => &[3, 9, 11],
            Kernel::Save => &[0, 3, 7, 8, 9],
            Kernel::FilmResolve => &[0, 8, 9, 13, 18],
            Kernel::BounceTail => &[0, 2, 3, 4, 5, 6, 9, 10, 11, 12, 16, 17],
            Kernel::BounceFinish => &[0, 2, 3, 4, 5, 6, 9, 10, 11],
            Kernel::GBuffer => &[0, 1, 2, 4, 5, 6, 20, 21],
            Kernel::GatherGenerate => &[0, 10, 11, 20, 22],
            Kernel::GatherFirstHit => &[3, 11, 12, 23],
            Kernel::GatherMinHit => &[20, 23, 29],
            Kernel::GatherFinish => &[9, 20, 23],
            Kernel::GatherMerge => &[20, 23, 27, 28],
            Kernel::GatherRoundStats => &[20, 27, 29],
            Kernel::GatherRecords => &[20, 22, 27, 28, 29],
            Kernel::ShadeHybrid => &[0, 2, 3, 4, 5, 6, 10, 11, 12, 13, 24, 25, 26],
            Kernel::BounceFinishHybrid | Kernel::BounceFinishHybridQuad => {
                &[0, 2, 3, 4, 5, 6, 9, 10, 11, 24, 25, 26]
            }
            Kernel::CacheProbe => &[20, 22, 23, 24, 25, 26],
            Kernel::BounceTailHybrid => &[0, 2, 3, 4, 5, 6, 9, 10, 11, 12, 16, 17, 24, 25, 26],
            Kernel::CacheCovers => &[13, 20, 21, 24, 25, 26],
        }
    }
}

/// The `HAS_*` override values for a `candela_core`-style feature bit mask (bit 0 glossy,
/// 1 mirror, 2 glass, 4 shading normals, 5 depth of field, 6 motion blur), as
/// `(name, value)` pairs for `PipelineCompilationOptions::constants`.
pub fn feature_constants(bits: u32) -> [(&'static str, f64); 6] {
    let b = |i: u32| if bits & (1 << i) != 0 { 1.0 } else { 0.0 };
    [
        ("HAS_GLOSSY", b(0)),
        ("HAS_MIRROR", b(1)),
        ("HAS_GLASS", b(2)),
        ("HAS_NORMALS", b(4)),
        ("HAS_DOF", b(5)),
        ("HAS_MOTION", b(6)),
    ]
}
