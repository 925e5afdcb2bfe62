//! Radiance scales from 1e-20 to 1e12: light transport is linear in the emitted radiance, so a
//! room lit 1e12 times brighter (or 1e-20 times as bright) must render 1e12 times brighter,
//! with the same paths and, in hybrid mode, the same cache: every decision (Russian roulette,
//! light selection, placement, refinement, the lookups' validity) must depend on relative
//! quantities only. Both modes, every backend.

use candela_core::driver::RenderMode;
use candela_core::scene::{Material, PreparedScene};
use candela_core::Vec3;
use candela_tests::harness::for_each_backend;
use candela_tests::meshes::Mesh;
use candela_tests::scenes::{fixed_spp, SceneBuilder};

/// A closed room with a sphere, lit by a ceiling quad of radiance `le`.
fn room(le: f32) -> PreparedScene {
    let mut b = SceneBuilder::new();
    let wall = b.material(Material::lambert(Vec3::splat(0.6)));
    let red = b.material(Material::lambert(Vec3::new(0.7, 0.2, 0.2)));
    let light = b.material(Material::lambert(Vec3::ZERO).with_emission(Vec3::splat(le)));
    b.mesh(
        &Mesh::cube(Vec3::splat(-1.0), Vec3::splat(1.0)).flipped(),
        wall,
    );
    b.mesh(
        &Mesh::icosphere(2).transformed(0.4, Vec3::new(0.3, -0.6, 0.1)),
        red,
    );
    let l = |x: f32, z: f32| Vec3::new(x, 0.999, z);
    // Counter-clockwise seen from below: the light faces down into the room.
    b.quad(
        l(-0.3, -0.3),
        l(0.3, -0.3),
        l(0.3, 0.3),
        l(-0.3, 0.3),
        light,
    );
    b.camera(
        Vec3::new(0.1, 0.2, 0.95),
        Vec3::new(0.0, -0.4, -1.0),
        Vec3::Y,
        70.0,
    );
    b.prepare()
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
