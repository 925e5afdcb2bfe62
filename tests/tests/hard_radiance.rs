//! Radiance scales from 1e-20 to 1e12: light transport is linear in the emitted radiance, so a
//! room lit 1e12 times brighter (or 1e-20 times as bright) must render 1e12 times brighter,
//! with the same paths and, in hybrid mode, the same cache: every decision (Russian roulette,
//! light selection, placement, refinement, the lookups' validity) must depend on relative
//! quantities only. Both modes, every backend.

use candela_core::driver::RenderMode;
use candela_core::scene::{Material, PreparedScene};
use candela_core::Vec3;
use candela_tests::harness::for_each_backend;
use candela_tests::scenes::{fixed_spp, lit_room};

/// The lit room of [`lit_room`], its ceiling light of radiance `le`.
fn room(le: f32) -> PreparedScene {
    lit_room(
        Material::lambert(Vec3::splat(0.6)),
        le,
        Vec3::new(0.0, -0.4, -1.0),
        70.0,
    )
}

#[test]
fn images_scale_with_the_emitted_radiance() {
    for mode in [RenderMode::Pt, RenderMode::Hybrid] {
        let mut settings = fixed_spp(40, 30, 4, 6);
        settings.mode = mode;
        for_each_backend(|be| {
            let (base, base_stats) = be.render(&room(8.0), &settings);
            for k in [1e-20f32, 1e-6, 1e12] {
                let (img, stats) = be.render(&room(8.0 * k), &settings);
                let what = format!("{mode:?} {} radiance ×{k:e}", be.name());
                assert_eq!(stats.invalid_samples, 0, "{what}");
                let unscaled: Vec<[f32; 3]> = img.pixels.iter().map(|p| p.map(|c| c / k)).collect();
                // Only the rounding of the scaled products differs: ~1e-14 measured.
                let rel = candela_tests::relmse(&unscaled, &base.pixels);
                eprintln!("{what}: relMSE {rel:.2e} to the unscaled image");
                assert!(rel < 1e-10, "{what}: relMSE {rel}");
                assert_eq!(stats.rays, base_stats.rays, "{what}: rays");
                assert_eq!(stats.cache_points, base_stats.cache_points, "{what}");
                assert_eq!(stats.cache_misses, base_stats.cache_misses, "{what}");
            }
        });
    }
}
