//! The WGSL records have exactly the size, alignment and member offsets of their Rust twins
//! (naga's layouter against `size_of`/`align_of`/`offset_of!`); the Rust side is the source.

use std::mem::{align_of, offset_of, size_of};

use candela_shaders::{source, TRACE_MERGED};

struct Layouts {
    module: naga::Module,
    layouter: naga::proc::Layouter,
}

impl Layouts {
    fn new() -> Layouts {
        let src = source(TRACE_MERGED, 64);
        let module = naga::front::wgsl::parse_str(&src).expect("parses");
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).expect("layouts");
        Layouts { module, layouter }
    }

    /// (size, alignment, [(member, offset)]) of WGSL struct `name`.
    fn get(&self, name: &str) -> (u32, u32, Vec<(String, u32)>) {
        let (h, ty) = self
            .module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no WGSL struct {name}"));
        let naga::TypeInner::Struct { members, .. } = &ty.inner else {
            panic!("{name} is not a struct");
        };
        let l = &self.layouter[h];
        let m = members
            .iter()
            .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
            .collect();
        (l.size, l.alignment.round_up(1), m)
    }
}

macro_rules! check {
    ($l:expr, $name:literal, $ty:ty, [$($field:ident),* $(,)?]) => {{
        let (size, align, members) = $l.get($name);
        assert_eq!(size as usize, size_of::<$ty>(), "{}: size", $name);
        // Rust may be less aligned (arrays of f32 vs vec4), never more.
        assert!(align as usize >= align_of::<$ty>(), "{}: alignment {align}", $name);
        assert_eq!(size % align, 0, "{}: size not a multiple of its alignment", $name);
        let rust: Vec<(String, u32)> =
            vec![$((stringify!($field).to_string(), offset_of!($ty, $field) as u32)),*];
        assert_eq!(members, rust, "{}: members", $name);
    }};
}

#[test]
fn wgsl_records_match_rust() {
    use candela_core::accel::{KdNode, LeafList, TraceState};
    use candela_core::convergence::{FilmPixel, TileRecord};
    use candela_core::geometry::{Hit, Ray, TriVerts};
    use candela_core::integrator::{FrameParams, PathState};
    use candela_core::scene::lights::EmitterEntry;
    use candela_core::scene::{CameraFrame, Material, TriNormals};
    use candela_shaders::SceneInfo;

    let l = Layouts::new();
    {
        use candela_core::irradiance::{CachePoint, CacheRecord, GBufferTexel};
        use candela_shaders::records::{CacheInfo, HybridParams};
        check!(l, "GBufferTexel", GBufferTexel, [position, normal]);
        check!(l, "CachePoint", CachePoint, [position, normal, pixel]);
        check!(
            l,
            "CacheRecord",
            CacheRecord,
            [position, normal, irradiance, rot_grad, trans_grad]
        );
        check!(
            l,
            "CacheInfo",
            CacheInfo,
            [
                grid_origin,
                grid_info,
                kappa,
                w_min,
                plane_slope,
                normal_scale,
                cos_lim,
                max_records,
                use_gradients,
                refs_base,
                record_count,
                bucket_count,
                plane_floor,
                _pad1
            ]
        );
        check!(
            l,
            "HybridParams",
            HybridParams,
            [
                base,
                count,
                points_at,
                rays_per_point,
                strat_m,
                strat_n,
                block_j,
                block_k,
                owners_at,
                record_flags,
                r_min,
                r_max,
                sin_elevation,
                gbuf_scale,
                gbuf_width,
                index_base
            ]
        );
        // CacheInfo's first 32 bytes are the hash grid's header.
        assert_eq!(
            std::mem::size_of::<candela_core::irradiance::HashGridHeader>(),
            offset_of!(CacheInfo, kappa)
        );
    }
    check!(l, "Ray", Ray, [origin, t_min, dir, t_max]);
    check!(l, "Hit", Hit, [t, triangle, u, v]);
    check!(l, "TriVerts", TriVerts, [p0, p1, p2]);
    check!(l, "TriNormals", TriNormals, [n0, n1, n2]);
    check!(
        l,
        "Material",
        Material,
        [kind, alpha, ior, _pad, albedo, emission]
    );
    check!(
        l,
        "CameraFrame",
        CameraFrame,
        [eye0, u0, v0, w0, eye1, u1, v1, w1, size]
    );
    check!(
        l,
        "FrameParams",
        FrameParams,
        [
            width,
            height,
            tile_edge,
            tiles_x,
            seed,
            max_depth,
            rr_depth,
            shadow_rays,
            rays_per_pixel,
            features,
            mode,
            _pad
        ]
    );
    check!(
        l,
        "PathState",
        PathState,
        [
            throughput, rng_key, radiance, slot, bounce, flags, bsdf_pdf, eta, time, id, sample,
            pixel
        ]
    );
    check!(
        l,
        "TileRecord",
        TileRecord,
        [index, counter, max_diff, samples]
    );
    check!(l, "FilmPixel", FilmPixel, [odd, even]);
    check!(l, "KdNode", KdNode, [word0, word1]);
    check!(l, "EmitterEntry", EmitterEntry, [triangle, cdf]);
    check!(l, "LeafList", LeafList, [leaves, t_exit, count, exhausted]);
    check!(
        l,
        "TraceState",
        TraceState,
        [best, t_cur, restarts, done, flags]
    );
    check!(
        l,
        "SceneInfo",
        SceneInfo,
        [
            bounds_min,
            bounds_max,
            node_count,
            leaf_base,
            leaf_count,
            tri_material_base,
            emitter_base,
            emitter_count,
            normals_base,
            tri_count
        ]
    );
}

#[test]
fn wgsl_constants_match_rust() {
    let src = candela_shaders::COMMON.source;
    let konst = |name: &str| -> u32 {
        let line = src
            .lines()
            .find(|l| l.starts_with(&format!("const {name}: u32 = ")))
            .unwrap_or_else(|| panic!("no const {name}"));
        let v = line.split('=').nth(1).unwrap().trim().trim_end_matches(';');
        v.trim_end_matches('u').parse().unwrap()
    };
    use candela_core::integrator::path::{
        GATHER_SHADOW_RAYS, PATH_ALIVE, PATH_CACHED, PATH_GATHER, PATH_GATHER_FIRST, PATH_SPECULAR,
    };
    use candela_shaders::records::ctrl;
    assert_eq!(konst("PATH_ALIVE"), PATH_ALIVE);
    assert_eq!(konst("PATH_SPECULAR"), PATH_SPECULAR);
    assert_eq!(konst("PATH_GATHER_FIRST"), PATH_GATHER_FIRST);
    assert_eq!(konst("PATH_CACHED"), PATH_CACHED);
    assert_eq!(konst("PATH_GATHER"), PATH_GATHER);
    assert_eq!(konst("GATHER_SHADOW_RAYS"), GATHER_SHADOW_RAYS);
    assert_eq!(konst("CTRL_ALIVE") as usize, ctrl::ALIVE);
    assert_eq!(konst("CTRL_NEXT") as usize, ctrl::NEXT);
    assert_eq!(konst("CTRL_PENDING") as usize, ctrl::PENDING);
    assert_eq!(konst("CTRL_SHADOW") as usize, ctrl::SHADOW);
    assert_eq!(konst("CTRL_INVALID") as usize, ctrl::INVALID);
    assert_eq!(konst("CTRL_WORK") as usize, ctrl::WORK);
    assert_eq!(konst("CTRL_RAYS") as usize, ctrl::RAYS);
    assert_eq!(konst("CTRL_CACHE_HITS") as usize, ctrl::CACHE_HITS);
    assert_eq!(konst("CTRL_CACHE_MISSES") as usize, ctrl::CACHE_MISSES);
    use candela_shaders::records::dispatch;
    assert_eq!(konst("DISPATCH_LANES") as usize, dispatch::LANES);
    assert_eq!(konst("DISPATCH_SCAN") as usize, dispatch::SCAN);
    assert_eq!(konst("DISPATCH_LANES_QUAD") as usize, dispatch::LANES_QUAD);
    assert_eq!(konst("QUAD"), dispatch::QUAD);
    assert_eq!(konst("MODE_PT"), candela_core::integrator::MODE_PT);
    assert_eq!(konst("MODE_HYBRID"), candela_core::integrator::MODE_HYBRID);
    let hex = |src: &str, name: &str| -> u32 {
        let line = src
            .lines()
            .find(|l| l.starts_with(&format!("const {name}: u32 = ")))
            .unwrap_or_else(|| panic!("no const {name}"));
        let v = line.split('=').nth(1).unwrap().trim().trim_end_matches(';');
        u32::from_str_radix(v.trim_start_matches("0x").trim_end_matches('u'), 16).unwrap()
    };
    assert_eq!(
        hex(candela_shaders::HYBRID.source, "GATHER_SEED_SALT"),
        candela_core::integrator::cache_stages::GATHER_SEED_SALT
    );
    assert_eq!(
        hex(candela_shaders::HYBRID.source, "GATHER_STREAM_MIX"),
        candela_core::integrator::cache_stages::GATHER_STREAM_MIX
    );
    let irr = candela_shaders::IRRADIANCE.source;
    let line = irr
        .lines()
        .find(|l| l.starts_with("const SEL_CAP"))
        .unwrap();
    assert!(line.contains(&format!(
        "= {}u;",
        candela_core::irradiance::MAX_RECORDS_CAP
    )));
    let line = irr
        .lines()
        .find(|l| l.starts_with("const REF_LEVEL_SHIFT"))
        .unwrap();
    assert!(line.contains(&format!(
        "= {}u;",
        candela_core::irradiance::REF_LEVEL_SHIFT
    )));
    assert_eq!(
        hex(irr, "REF_INDEX_MASK"),
        (1 << candela_core::irradiance::REF_LEVEL_SHIFT) - 1
    );
    let kd = candela_shaders::KDTREE.source;
    let line = kd
        .lines()
        .find(|l| l.starts_with("const LEAF_LIST_LEN"))
        .unwrap();
    assert!(line.contains(&format!("= {}u;", candela_core::accel::LEAF_LIST_LEN)));
    let line = kd
        .lines()
        .find(|l| l.starts_with("const MAX_RESTARTS"))
        .unwrap();
    assert!(line.contains(&format!("= {}u;", candela_core::accel::MAX_RESTARTS)));
}
