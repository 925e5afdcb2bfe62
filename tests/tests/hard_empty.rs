//! Empty scenes, scenes without lights, and a camera inside geometry: black images, no panic,
//! and every ray a miss where there is nothing to hit.

use candela_core::geometry::Ray;
use candela_core::scene::Material;
use candela_core::Vec3;
use candela_tests::harness::{all_finite, for_each_backend};
use candela_tests::meshes::Mesh;
use candela_tests::rng::TestRng;
use candela_tests::scenes::{fixed_spp, SceneBuilder};

fn assert_black(img: &candela_core::driver::Image, what: &str) {
    let lit = img.pixels.iter().filter(|p| **p != [0.0; 3]).count();
    assert_eq!(lit, 0, "{what}: {lit} pixels are not black");
}

#[test]
fn empty_scene_renders_black_and_traces_misses() {
    let scene = SceneBuilder::new().prepare();
    assert_eq!(scene.triangle_count(), 0);
    let mut rng = TestRng::new(31);
    let rays: Vec<Ray> = (0..256)
        .map(|_| Ray::new(rng.unit_vector(), rng.unit_vector(), 0.0, f32::INFINITY))
        .collect();
    for_each_backend(|be| {
        assert!(
            be.trace(&scene, &rays).iter().all(|h| !h.is_hit()),
            "{}",
            be.name()
        );
        let (img, stats) = be.render(&scene, &fixed_spp(20, 12, 2, 1));
        assert_eq!((img.width, img.height), (20, 12));
        assert_black(&img, &be.name());
        assert_eq!(stats.invalid_samples, 0);
        // With materials but no triangles, and with a single-pixel image.
        let (img, _) = be.render(&scene, &fixed_spp(1, 1, 1, 1));
        assert_black(&img, &be.name());
    });
}

#[test]
fn scene_without_lights_is_black() {
    let mut b = SceneBuilder::new();
    let m = b.material(Material::lambert(Vec3::splat(0.8)));
    let glass = b.material(Material::glass(1.5, 0.0));
    let metal = b.material(Material::conductor(Vec3::splat(0.9), 0.2));
    b.mesh(
        &Mesh::cube(Vec3::splat(-2.0), Vec3::splat(2.0)).flipped(),
        m,
    );
    b.mesh(
        &Mesh::icosphere(1).transformed(0.5, Vec3::new(-0.6, 0.0, 0.0)),
        glass,
    );
    b.mesh(
        &Mesh::icosphere(1).transformed(0.5, Vec3::new(0.6, 0.0, 0.0)),
        metal,
    );
    b.camera(Vec3::new(0.0, 0.5, 1.8), Vec3::ZERO, Vec3::Y, 60.0);
    let scene = b.prepare();
    assert!(scene.lights.is_empty());
    for_each_backend(|be| {
        let (img, stats) = be.render(&scene, &fixed_spp(16, 16, 4, 1));
        assert_black(&img, &be.name());
        assert_eq!(stats.invalid_samples, 0);
    });
}

#[test]
fn camera_inside_a_solid_object_sees_its_inside() {
    // The camera sits inside a closed, lit-from-outside sphere: it sees the sphere's inner
    // faces, which no light reaches. Black, finite, and every camera ray hits the sphere.
    for eye in [
        Vec3::ZERO,
        Vec3::new(0.0, 0.0, 0.999),
        Vec3::new(0.3, -0.2, 0.1),
    ] {
        let mut b = SceneBuilder::new();
        let m = b.material(Material::lambert(Vec3::splat(0.7)));
        let light = b.material(Material::lambert(Vec3::ZERO).with_emission(Vec3::splat(5.0)));
        b.mesh(&Mesh::icosphere(2), m);
        // Big lights outside on every side, facing the sphere.
        b.mesh(
            &Mesh::cube(Vec3::splat(-3.0), Vec3::splat(3.0)).flipped(),
            light,
        );
        b.camera(eye, eye + Vec3::new(0.2, 0.1, -1.0), Vec3::Y, 80.0);
        let scene = b.prepare();
        let frame = scene.camera.frame(8, 8);
        let rays: Vec<Ray> = (0..64)
            .map(|i| {
                let (o, d, _) =
                    frame.generate((i % 8) as f32 + 0.5, (i / 8) as f32 + 0.5, [0.5; 2], 0.0);
                Ray::new(o, d, 0.0, f32::INFINITY)
            })
            .collect();
        for_each_backend(|be| {
            let hits = be.trace(&scene, &rays);
            assert!(
                hits.iter().all(|h| h.is_hit() && h.triangle < 320),
                "{}: camera ray escaped",
                be.name()
            );
            let (img, stats) = be.render(&scene, &fixed_spp(16, 16, 4, 2));
            assert!(all_finite(&img) && stats.invalid_samples == 0);
            assert_black(&img, &format!("{} eye {eye}", be.name()));
        });
    }
}
