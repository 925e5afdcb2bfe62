//! ALGORITHMS.md §13.6, NaN and Inf inputs: rays with NaN or infinite origins, directions or
//! ranges, zero directions and inverted ranges miss on every backend and never hang; scenes
//! with NaN or infinite vertices, normals, materials or camera are rejected by validation with
//! the element at fault; a zero-area light gives a black, finite image.

use std::time::Instant;

use candela_core::accel::KdParams;
use candela_core::geometry::Ray;
use candela_core::scene::{Material, PreparedScene, SceneError};
use candela_core::Vec3;
use candela_tests::harness::{all_finite, for_each_backend};
use candela_tests::meshes::Mesh;
use candela_tests::scenes::{fixed_spp, SceneBuilder};

fn box_scene() -> SceneBuilder {
    let mut b = SceneBuilder::new();
    let m = b.material(Material::default_grey());
    b.mesh(
        &Mesh::cube(Vec3::splat(-1.0), Vec3::splat(1.0)).flipped(),
        m,
    );
    b
}

#[test]
fn non_finite_rays_miss_and_terminate() {
    let scene = box_scene().prepare();
    let (nan, inf) = (f32::NAN, f32::INFINITY);
    let o = Vec3::new(0.1, 0.2, 0.3);
    let d = Vec3::new(0.3, -0.5, 0.8);
    let bad = [
        Ray::new(Vec3::new(nan, 0.0, 0.0), d, 0.0, inf),
        Ray::new(Vec3::new(0.0, inf, 0.0), d, 0.0, inf),
        Ray::new(Vec3::new(0.0, 0.0, -inf), d, 0.0, inf),
        Ray::new(Vec3::splat(nan), Vec3::splat(nan), nan, nan),
        Ray::new(o, Vec3::new(nan, 0.0, 1.0), 0.0, inf),
        Ray::new(o, Vec3::new(0.0, inf, 0.0), 0.0, inf),
        Ray::new(o, Vec3::new(inf, -inf, inf), 0.0, inf),
        Ray::new(o, Vec3::ZERO, 0.0, inf),
        Ray::new(o, Vec3::new(-0.0, 0.0, -0.0), 0.0, inf),
        Ray::new(o, d, nan, inf),
        Ray::new(o, d, 0.0, nan),
        Ray::new(o, d, inf, inf),
        Ray::new(o, d, -inf, inf),
        Ray::new(o, d, 5.0, 1.0),
        Ray::new(o, d, -1.0, inf),
        Ray::new(o, Vec3::new(f32::MIN_POSITIVE, 0.0, 0.0) * 1e-3, 0.0, inf),
        Ray::new(o, Vec3::splat(f32::MAX), 0.0, inf),
    ];
    // Denormal and huge directions are valid rays: they must either hit the box (which
    // surrounds the origin) or be reported as invalid; everything else must miss.
    let must_miss = bad.len() - 2;
    let mut rays: Vec<Ray> = bad.iter().copied().cycle().take(bad.len() * 600).collect();
    let control = Ray::new(o, d, 0.0, inf);
    rays.push(control);
    for_each_backend(|be| {
        let start = Instant::now();
        let hits = be.trace(&scene, &rays);
        let secs = start.elapsed().as_secs_f64();
        assert!(
            secs < 10.0,
            "{}: {} bad rays took {secs:.1} s",
            be.name(),
            rays.len()
        );
        // (Compare by position: NaN rays are not equal to themselves.)
        let checked = rays.iter().zip(&hits).enumerate();
        for (_, (r, h)) in checked.filter(|(i, _)| i % bad.len() < must_miss && *i < rays.len() - 1)
        {
            assert!(!h.is_hit(), "{}: invalid ray {r:?} hit {h:?}", be.name());
            assert_eq!(h.t, f32::INFINITY, "{}: miss record of {r:?}", be.name());
        }
        for (r, h) in rays.iter().zip(&hits) {
            assert!(
                !h.is_hit() || h.t.is_finite(),
                "{}: {r:?} gave {h:?}",
                be.name()
            );
        }
        assert!(
            hits.last().unwrap().is_hit(),
            "{}: the control ray missed",
            be.name()
        );
    });
}

#[test]
fn validation_names_the_non_finite_element() {
    let good = box_scene().scene();
    let prepare = |s: &candela_core::scene::Scene| PreparedScene::new(s, &KdParams::default());
    assert!(prepare(&good).is_ok());

    let mut s = good.clone();
    s.positions[5] = Vec3::new(0.0, f32::NAN, 0.0);
    assert_eq!(
        prepare(&s).unwrap_err(),
        SceneError::NonFinitePosition { vertex: 5 }
    );
    let mut s = good.clone();
    s.positions[2].z = f32::NEG_INFINITY;
    assert_eq!(
        prepare(&s).unwrap_err(),
        SceneError::NonFinitePosition { vertex: 2 }
    );

    let mut s = good.clone();
    s.normals.push(Vec3::new(f32::INFINITY, 0.0, 0.0));
    assert_eq!(
        prepare(&s).unwrap_err(),
        SceneError::NonFiniteNormal { normal: 0 }
    );

    for bad in [
        Material::lambert(Vec3::new(0.5, f32::NAN, 0.5)),
        Material::lambert(Vec3::splat(0.5)).with_emission(Vec3::new(f32::INFINITY, 1.0, 1.0)),
        Material::lambert(Vec3::splat(-0.5)),
        Material::glass(f32::NAN, 0.0),
        Material::glass(0.0, 0.0),
        Material::conductor(Vec3::ONE, f32::INFINITY),
    ] {
        let mut s = good.clone();
        s.materials.push(bad);
        let e = prepare(&s).unwrap_err();
        assert!(
            matches!(e, SceneError::InvalidMaterial { material: 1, .. }),
            "{bad:?}: {e:?}"
        );
    }

    for set in [
        |c: &mut candela_core::scene::Camera| c.eye.x = f32::NAN,
        |c: &mut candela_core::scene::Camera| c.look_at = c.eye,
        |c: &mut candela_core::scene::Camera| c.up = Vec3::ZERO,
        |c: &mut candela_core::scene::Camera| c.vfov_deg = 180.0,
        |c: &mut candela_core::scene::Camera| c.vfov_deg = f32::NAN,
        |c: &mut candela_core::scene::Camera| c.aperture_radius = f32::INFINITY,
        |c: &mut candela_core::scene::Camera| c.shutter = [1.0, 0.0],
    ] {
        let mut s = good.clone();
        set(&mut s.camera);
        let e = prepare(&s).unwrap_err();
        assert!(matches!(e, SceneError::InvalidCamera { .. }), "{e:?}");
    }
}

#[test]
fn zero_area_light_gives_a_black_finite_image() {
    let mut b = box_scene();
    let light = b.material(Material::lambert(Vec3::ZERO).with_emission(Vec3::splat(100.0)));
    let p = Vec3::new(0.0, 0.9, 0.0);
    b.tri(p, p + Vec3::X * 0.5, p + Vec3::X, light); // collinear: zero area
    b.tri(p, p, p, light);
    b.camera(
        Vec3::new(0.0, 0.0, 0.5),
        Vec3::new(0.0, 0.5, -0.5),
        Vec3::Y,
        60.0,
    );
    let scene = b.prepare();
    assert!(scene.lights.is_empty());
    for_each_backend(|be| {
        let (img, stats) = be.render(&scene, &fixed_spp(16, 16, 4, 1));
        assert!(
            all_finite(&img) && stats.invalid_samples == 0,
            "{}",
            be.name()
        );
        assert!(
            img.pixels.iter().all(|p| *p == [0.0; 3]),
            "{}: not black",
            be.name()
        );
    });
}
