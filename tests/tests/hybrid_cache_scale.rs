//! The cache placed on a coarser G-buffer (`CacheSettings::gbuffer_scale`, `--cache-scale`):
//! the scaled G-buffer is the G-buffer of a smaller frame, the cache built on it is that
//! frame's cache (about `1/scale²` of the records), and a render with it still converges to the
//! Mitsuba reference within the bias, on the built-in scene (CPU backend).

use candela_core::accel::KdParams;
use candela_core::device::Device;
use candela_core::driver::SilentHost;
use candela_core::driver::{self, build_cache, CacheSettings, RenderMode, RenderSettings};
use candela_core::irradiance::{GBufferGrid, GBufferTexel};
use candela_core::metrics::downsample_box;
use candela_core::scene::PreparedScene;
use candela_cpu::CpuDevice;
use candela_tests::harness::begin_frame;
use candela_tests::{assert_mean_close, data, relmse};

fn builtin() -> PreparedScene {
    let loaded = candela_io::builtin_scene();
    PreparedScene::new(&loaded.scene, &KdParams::default()).unwrap()
}

fn hybrid(width: u32, height: u32, scale: u32) -> RenderSettings {
    RenderSettings {
        width,
        height,
        seed: 5,
        mode: RenderMode::Hybrid,
        shadow_rays: 4,
        cache: CacheSettings {
            gbuffer_scale: scale,
            ..CacheSettings::default()
        },
        ..RenderSettings::default()
    }
}

/// The G-buffer of `s`'s frame at `scale`, from the CPU device.
fn gbuffer(
    dev: &mut CpuDevice,
    scene: &PreparedScene,
    s: &RenderSettings,
    scale: u32,
) -> Vec<GBufferTexel> {
    begin_frame(dev, scene, s);
    let grid = GBufferGrid::new(s.width, s.height, scale);
    let mut g = vec![GBufferTexel::MISS; grid.texels()];
    dev.gbuffer_scaled(scale, &mut g).unwrap();
    g
}

/// At scale 2 a 2w×2h frame's texel `(x, y)` is the ray through the corner shared by pixels
/// `(2x, 2y)` … `(2x+1, 2y+1)`, which is the centre of pixel `(x, y)` of a w×h frame with the
/// same camera: the same first hit (validity, position, normal) to float rounding, with the
/// smaller frame's footprint. Up to 0.2 % of texels may differ where the ray grazes an edge
/// between surfaces. A frame that does not divide by the scale keeps its last, clipped blocks.
#[test]
fn a_scaled_gbuffer_is_the_gbuffer_of_a_smaller_frame() {
    let scene = builtin();
    let extent = (scene.tree.bounds.max - scene.tree.bounds.min).max_element();
    let mut dev = CpuDevice::new(0);
    dev.load_scene(&scene).unwrap();
    let (w, h) = (64u32, 48u32);
    let small = gbuffer(&mut dev, &scene, &hybrid(w, h, 1), 1);
    let coarse = gbuffer(&mut dev, &scene, &hybrid(2 * w, 2 * h, 1), 2);
    assert_eq!(coarse.len(), small.len());
    let (mut differ, mut valid) = (0, 0);
    for (a, b) in small.iter().zip(&coarse) {
        valid += a.valid() as usize;
        let same = a.valid() == b.valid()
            && (!a.valid()
                || ((a.p() - b.p()).abs().max_element() <= 1e-5 * extent
                    && (a.n() - b.n()).abs().max_element() <= 1e-5
                    && (a.footprint() - b.footprint()).abs() <= 1e-5 * a.footprint()));
        differ += (!same) as usize;
    }
    assert!(
        valid > small.len() / 2,
        "the built-in scene is mostly Lambertian"
    );
    assert!(
        differ * 500 <= small.len(),
        "{differ} of {} texels differ",
        small.len()
    );
    // 2w+1 × 2h+1 at scale 2: one more column and row, each a clipped block of one pixel whose
    // texel is that pixel's own (its centre).
    let odd = gbuffer(&mut dev, &scene, &hybrid(2 * w + 1, 2 * h + 1, 1), 2);
    assert_eq!(odd.len(), ((w + 1) * (h + 1)) as usize);
    let full = gbuffer(&mut dev, &scene, &hybrid(2 * w + 1, 2 * h + 1, 1), 1);
    let last = (2 * h) as usize * (2 * w + 1) as usize + (2 * w) as usize;
    let (a, b) = (full[last], odd[odd.len() - 1]);
    assert_eq!(
        (a.position, a.normal[..3].to_vec()),
        (b.position, b.normal[..3].to_vec())
    );
    assert_eq!(b.footprint(), 2.0 * a.footprint());
    // One G-buffer ray a texel.
    begin_frame(&mut dev, &scene, &hybrid(2 * w, 2 * h, 1));
    let mut g = vec![GBufferTexel::MISS; (w * h) as usize];
    dev.gbuffer_scaled(2, &mut g).unwrap();
    assert_eq!(dev.counters().unwrap().rays, (w * h) as u64);
    // A buffer of the full frame's size is the wrong size at scale 2.
    let mut wrong = vec![GBufferTexel::MISS; (4 * w * h) as usize];
    assert!(dev.gbuffer_scaled(2, &mut wrong).is_err());
}

/// The cache phase at scale 2 places on a quarter of the texels: its records are within 15 % of
/// the count the half-size frame's own cache has (the same 637 here), and under 40 % of the
/// full-resolution cache's (36 % here).
#[test]
fn a_scaled_cache_has_the_records_of_the_smaller_frame() {
    let scene = builtin();
    let mut dev = CpuDevice::new(0);
    dev.load_scene(&scene).unwrap();
    let mut records = |s: &RenderSettings| {
        begin_frame(&mut dev, &scene, s);
        build_cache(&mut dev, &scene, s.width, s.height, s.seed, &s.cache)
            .unwrap()
            .1
            .points
    };
    let full = records(&hybrid(192, 144, 1));
    let scaled = records(&hybrid(192, 144, 2));
    let small = records(&hybrid(96, 72, 1));
    eprintln!("records: full {full}, scale 2 {scaled}, half-size frame {small}");
    assert!(scaled * 100 <= full * 40, "{scaled} against {full}");
    assert!(
        (scaled as f64 - small as f64).abs() <= 0.15 * small as f64,
        "{scaled} against {small}"
    );
}

/// A 256×192 hybrid render with the cache at scale 2 (placed on 128×96 texels), box-filtered
/// down to 128×96, against the 128×96 reference: relMSE ≤ 3e-4 (the bias target, as
/// `hybrid_reference.rs` asserts at scale 1), the image mean within 2 %, and the cache still
/// answers more than 10 lookups for each miss.
#[test]
fn a_render_with_a_scaled_cache_converges_to_the_reference() {
    let (rw, rh, reference) =
        candela_io::read_exr(&data("cornell-teapot/reference-128x96.exr")).unwrap();
    assert_eq!((rw, rh), (128, 96));
    let scene = builtin();
    let mut dev = CpuDevice::new(0);
    dev.load_scene(&scene).unwrap();
    let settings = RenderSettings {
        min_spp: 32,
        max_spp: 32,
        ..hybrid(256, 192, 2)
    };
    let (img, stats) = driver::render(&mut dev, &scene, &settings, &mut SilentHost).unwrap();
    let (w, h, down) = downsample_box(img.width, img.height, &img.pixels, 2);
    assert_eq!((w, h), (128, 96));
    let e = relmse(&down, &reference);
    eprintln!(
        "scale 2: relMSE {e:.3e} at 128x96, {} cache points, {} hits, {} misses",
        stats.cache_points, stats.cache_hits, stats.cache_misses
    );
    assert_eq!(stats.cache_scale, 2, "the scale the stats report");
    assert!(stats.cache_points > 50);
    assert!(
        stats.cache_hits > 10 * stats.cache_misses,
        "the cache misses too often"
    );
    assert!(e <= 3e-4, "relMSE {e:.3e} > 3e-4");
    assert_mean_close(&down, &reference, 0.02);
}
