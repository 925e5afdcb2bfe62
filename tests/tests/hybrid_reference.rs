//! Hybrid mode (irradiance cache + path tracing) against the Mitsuba reference and against
//! pt mode on the built-in scene (cornell-teapot) at 128×96.
//!
//! The hybrid image is biased (interpolated secondary diffuse light); the bound asserted here,
//! relMSE ≤ 3e-4 against the reference (pt mode reaches < 1e-4, see `render_reference.rs`),
//! is the bias target, and the image mean must stay within 2% of the reference's.

use candela_core::accel::KdParams;
use candela_core::device::Device;
use candela_core::driver::{self, RenderMode, RenderSettings, SilentHost};
use candela_core::scene::PreparedScene;
use candela_cpu::CpuDevice;
use candela_tests::{assert_mean_close, data, mean_rgb, relmse};

#[test]
fn hybrid_render_converges_to_the_reference_within_the_stated_bias() {
    let (w, h, reference) =
        candela_io::read_exr(&data("cornell-teapot/reference-128x96.exr")).unwrap();
    assert_eq!((w, h), (128, 96));
    let loaded = candela_io::builtin_scene();
    let scene = PreparedScene::new(&loaded.scene, &KdParams::default()).unwrap();
    let mut dev = CpuDevice::new(0);
    dev.load_scene(&scene).unwrap();
    let settings = RenderSettings {
        width: 128,
        height: 96,
        seed: 3,
        mode: RenderMode::Hybrid,
        shadow_rays: 4,
        min_spp: 64,
        max_spp: 8192,
        error: 0.03,
        ..RenderSettings::default()
    };
    let (img, stats) = driver::render(&mut dev, &scene, &settings, &mut SilentHost).unwrap();
    let e = relmse(&img.pixels, &reference);
    let (m, r) = (mean_rgb(&img.pixels), mean_rgb(&reference));
    eprintln!(
        "hybrid: relMSE {e:.3e} (estimated variance part {:.3e}), {:.1} spp, {} cache points, {} hits, {} misses, mean {m:?} vs {r:?}",
        stats.error_estimate, stats.spp_mean, stats.cache_points, stats.cache_hits, stats.cache_misses
    );
    assert!(
        stats.cache_points > 50,
        "too few cache points: {}",
        stats.cache_points
    );
    // Coverage: how often a lookup finds no record, on a render with the same samples in every
    // pixel (the adaptive render above puts its samples where the error is, which is where the
    // misses' path-traced fallback is, so its ratio says more about the allocation).
    let uniform = RenderSettings {
        min_spp: 16,
        max_spp: 16,
        ..settings
    };
    let (_, even) = driver::render(&mut dev, &scene, &uniform, &mut SilentHost).unwrap();
    eprintln!(
        "16 spp everywhere: {} hits, {} misses",
        even.cache_hits, even.cache_misses
    );
    assert!(
        even.cache_hits > 10 * even.cache_misses,
        "the cache misses too often"
    );
    assert!(e <= 3e-4, "hybrid relMSE {e:.3e} > 3e-4");
    assert_mean_close(&img.pixels, &reference, 0.02);
}
