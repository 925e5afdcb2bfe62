//! A full CPU render of the built-in scene (cornell-teapot) at 128×96 against Mitsuba 3's
//! reference (`tests/data/cornell-teapot/reference-128x96.exr`: the 512×384, 24,576 spp
//! reference box-downsampled 4×4, see that folder's README).

use candela_core::accel::KdParams;
use candela_core::device::{Device, TraversalMode};
use candela_core::driver::{self, RenderSettings, SilentHost};
use candela_core::scene::PreparedScene;
use candela_cpu::CpuDevice;
use candela_tests::{assert_mean_close, data, mean_rgb, relmse};

fn render(
    spp: (u32, u32, f32),
    seed: u32,
    threads: usize,
    traversal: TraversalMode,
) -> Vec<[f32; 3]> {
    let loaded = candela_io::builtin_scene();
    let scene = PreparedScene::new(&loaded.scene, &KdParams::default()).unwrap();
    let mut dev = CpuDevice::new(threads);
    dev.load_scene(&scene).unwrap();
    let settings = RenderSettings {
        width: 128,
        height: 96,
        seed,
        min_spp: spp.0,
        max_spp: spp.1,
        error: spp.2,
        traversal,
        ..RenderSettings::default()
    };
    let (img, stats) = driver::render(&mut dev, &scene, &settings, &mut SilentHost).unwrap();
    assert!(stats.spp_max <= spp.1 && stats.spp_mean >= spp.0 as f64);
    eprintln!(
        "{:.1} spp mean, {} spp max, {:.2e} estimated relMSE",
        stats.spp_mean, stats.spp_max, stats.error_estimate
    );
    assert_eq!(stats.invalid_samples, 0, "non-finite samples");
    img.pixels
}

#[test]
fn cpu_render_matches_mitsuba_reference() {
    let (w, h, reference) =
        candela_io::read_exr(&data("cornell-teapot/reference-128x96.exr")).unwrap();
    assert_eq!((w, h), (128, 96));
    // Adaptive: most pixels converge early, the anti-aliased edges of the light take the most.
    let img = render((64, 16384, 0.05), 1, 0, TraversalMode::Merged);
    let e = relmse(&img, &reference);
    let (m, r) = (mean_rgb(&img), mean_rgb(&reference));
    eprintln!("relMSE {e:.3e}, mean {m:?} vs reference {r:?}");
    assert!(e <= 1e-4, "relMSE {e:.3e} > 1e-4");
    assert_mean_close(&img, &reference, 0.01);
}

#[test]
fn image_does_not_depend_on_thread_count_or_traversal_kernel() {
    let a = render((4, 4, 0.0), 7, 1, TraversalMode::Merged);
    let b = render((4, 4, 0.0), 7, 2, TraversalMode::Merged);
    assert!(a == b, "1 and 2 threads differ");
    let c = render((4, 4, 0.0), 7, 2, TraversalMode::Split);
    let differing = a.iter().zip(&c).filter(|(x, y)| x != y).count();
    // Split traversal finds the same closest hits; exact float ties could pick another leaf's
    // copy of the same triangle, which gives the identical hit, so images must match exactly.
    assert_eq!(
        differing, 0,
        "merged and split traversal disagree on {differing} pixels"
    );
}
