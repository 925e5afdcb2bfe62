//! Hybrid mode where the cache has little or nothing to work with: an empty scene, a scene
//! without lights, images one pixel wide or high, and a view with no Lambertian surface in it
//! (a mirror room), where no record can be placed. Black where there is no light, finite
//! everywhere, and without records every lookup misses, so the image is the pt image.

use candela_core::driver::{RenderMode, RenderSettings};
use candela_core::scene::{Material, PreparedScene};
use candela_core::Vec3;
use candela_tests::harness::{all_finite, for_each_backend};
use candela_tests::meshes::Mesh;
use candela_tests::scenes::{fixed_spp, lit_room, SceneBuilder};

fn settings(mode: RenderMode, width: u32, height: u32) -> RenderSettings {
    RenderSettings {
        mode,
        ..fixed_spp(width, height, 4, 3)
    }
}

/// The lit room of [`lit_room`], walls Lambertian or mirrors, looking at a corner away from the
/// sphere: with mirror walls no first hit is Lambertian.
fn room(mirror_walls: bool) -> PreparedScene {
    let wall = if mirror_walls {
        Material::mirror(Vec3::splat(0.9))
    } else {
        Material::lambert(Vec3::splat(0.6))
    };
    lit_room(wall, 8.0, Vec3::new(-0.9, 0.5, -1.0), 30.0)
}

#[test]
fn hybrid_renders_black_without_geometry_or_light() {
    let empty = SceneBuilder::new().prepare();
    let mut b = SceneBuilder::new();
    let m = b.material(Material::lambert(Vec3::splat(0.8)));
    b.mesh(
        &Mesh::cube(Vec3::splat(-2.0), Vec3::splat(2.0)).flipped(),
        m,
    );
    b.camera(Vec3::new(0.0, 0.5, 1.8), Vec3::ZERO, Vec3::Y, 60.0);
    let unlit = b.prepare();
    for_each_backend(|be| {
        for (scene, (w, h), what) in [
            (&empty, (20, 12), "empty"),
            (&empty, (1, 1), "empty, 1×1"),
            (&unlit, (16, 16), "unlit"),
        ] {
            let (img, stats) = be.render(scene, &settings(RenderMode::Hybrid, w, h));
            let what = format!("{} {what}", be.name());
            assert!(
                img.pixels.iter().all(|p| *p == [0.0; 3]),
                "{what}: not black"
            );
            assert_eq!(stats.invalid_samples, 0, "{what}");
        }
    });
}

#[test]
fn hybrid_handles_images_one_pixel_wide_or_high() {
    let scene = room(false);
    for_each_backend(|be| {
        for (w, h) in [(1, 1), (1, 7), (300, 1), (17, 3)] {
            let (img, stats) = be.render(&scene, &settings(RenderMode::Hybrid, w, h));
            let what = format!("{} {w}×{h}", be.name());
            assert!(all_finite(&img) && stats.invalid_samples == 0, "{what}");
            assert_eq!((img.width, img.height), (w, h), "{what}");
            assert!(
                stats.cache_points > 0 && stats.cache_hits > 0,
                "{what}: no cache"
            );
            assert!(img.pixels.iter().any(|p| p[0] > 0.0), "{what}: black");
        }
    });
}

#[test]
fn hybrid_without_lambertian_first_hits_is_path_tracing() {
    let scene = room(true);
    for_each_backend(|be| {
        let (hy, stats) = be.render(&scene, &settings(RenderMode::Hybrid, 33, 33));
        let (pt, _) = be.render(&scene, &settings(RenderMode::Pt, 33, 33));
        let what = be.name();
        assert_eq!(stats.cache_points, 0, "{what}: a record on a mirror");
        assert_eq!(stats.cache_hits, 0, "{what}");
        assert!(
            stats.cache_misses > 0,
            "{what}: the sphere seen in the mirrors"
        );
        assert_eq!(
            hy.pixels, pt.pixels,
            "{what}: hybrid without records is not pt"
        );
    });
}
