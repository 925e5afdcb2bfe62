//! ALGORITHMS.md §13.12, glass edge cases: an index-matched object (IOR = 1) vanishes from the
//! image exactly; total internal reflection beyond the critical angle keeps light that would
//! have to leave the glass at a grazing angle inside it.

use candela_core::driver::RenderSettings;
use candela_core::scene::{Material, PreparedScene};
use candela_core::Vec3;
use candela_tests::harness::{all_finite, for_each_backend};
use candela_tests::meshes::Mesh;
use candela_tests::scenes::{fixed_spp, SceneBuilder};

/// A black-bodied emitter wall of radiance `le` behind an optional glass cube of index `ior`.
fn backdrop_scene(ior: Option<f32>, le: f32) -> PreparedScene {
    let mut b = SceneBuilder::new();
    let light = b.material(Material::lambert(Vec3::ZERO).with_emission(Vec3::splat(le)));
    let p = |x: f32, y: f32| Vec3::new(x, y, -2.0);
    b.quad(
        p(-20., -20.),
        p(20., -20.),
        p(20., 20.),
        p(-20., 20.),
        light,
    );
    if let Some(ior) = ior {
        let glass = b.material(Material::glass(ior, 0.0));
        b.mesh(
            &Mesh::cube(Vec3::new(-0.5, -0.5, -1.0), Vec3::new(0.5, 0.5, 0.0)),
            glass,
        );
        b.mesh(
            &Mesh::icosphere(2).transformed(0.4, Vec3::new(0.6, 0.3, 0.5)),
            glass,
        );
    }
    b.camera(
        Vec3::new(0.3, 0.4, 3.0),
        Vec3::new(0.0, 0.0, -1.0),
        Vec3::Y,
        45.0,
    );
    b.prepare()
}

#[test]
fn index_matched_glass_vanishes() {
    let le = 1.75;
    for_each_backend(|be| {
        let (plain, _) = be.render(&backdrop_scene(None, le), &fixed_spp(24, 24, 4, 5));
        assert!(
            plain.pixels.iter().all(|p| *p == [le; 3]),
            "{}: backdrop",
            be.name()
        );
        // IOR 1: no reflection (F = 0 exactly), no bending: the image is the backdrop's.
        let (matched, stats) = be.render(&backdrop_scene(Some(1.0), le), &fixed_spp(24, 24, 4, 5));
        assert_eq!(stats.invalid_samples, 0);
        let off = matched.pixels.iter().filter(|p| **p != [le; 3]).count();
        assert_eq!(off, 0, "{}: IOR 1 glass visible in {off} pixels", be.name());
        // Control: real glass does show (edges reflect the black surroundings).
        let (real, _) = be.render(&backdrop_scene(Some(1.5), le), &fixed_spp(24, 24, 4, 5));
        let off = real.pixels.iter().filter(|p| **p != [le; 3]).count();
        assert!(off > 20, "{}: IOR 1.5 glass invisible", be.name());
    });
}

/// A thick glass slab (z in [0, 1], ±100 wide) with an emitter plane above it facing down;
/// the camera sits inside the glass and looks up at `angle_deg` from the normal.
fn inside_slab(angle_deg: f32) -> PreparedScene {
    let mut b = SceneBuilder::new();
    let glass = b.material(Material::glass(1.5, 0.0));
    let light = b.material(Material::lambert(Vec3::ZERO).with_emission(Vec3::ONE));
    b.mesh(
        &Mesh::cube(Vec3::new(-100.0, -100.0, 0.0), Vec3::new(100.0, 100.0, 1.0)),
        glass,
    );
    let p = |x: f32, y: f32| Vec3::new(x, y, 2.0);
    b.quad(
        p(-1e4, -1e4),
        p(-1e4, 1e4),
        p(1e4, 1e4),
        p(1e4, -1e4),
        light,
    );
    let eye = Vec3::new(0.0, 0.0, 0.5);
    let a = angle_deg.to_radians();
    b.camera(eye, eye + Vec3::new(a.sin(), 0.0, a.cos()), Vec3::Y, 8.0);
    b.prepare()
}

#[test]
fn total_internal_reflection_beyond_the_critical_angle() {
    // Critical angle of 1.5 → 1: asin(1/1.5) = 41.8°. Looking up at 60° ± 4° from the normal,
    // every ray reflects totally, forever (until the depth limit): exactly black. At 0° most
    // light gets through: T = 1 − 0.04 at normal incidence, times 1.5² from the radiance
    // scaling into the denser medium.
    let settings = RenderSettings {
        max_depth: 12,
        ..fixed_spp(12, 12, 8, 9)
    };
    for_each_backend(|be| {
        let (tir, stats) = be.render(&inside_slab(60.0), &settings);
        assert!(all_finite(&tir) && stats.invalid_samples == 0);
        assert!(
            tir.pixels.iter().all(|p| *p == [0.0; 3]),
            "{}: light escaped TIR",
            be.name()
        );
        let (through, _) = be.render(&inside_slab(0.0), &settings);
        let mean =
            through.pixels.iter().map(|p| p[1] as f64).sum::<f64>() / through.pixels.len() as f64;
        let want = 0.96 * 2.25;
        assert!(
            (mean - want).abs() < 0.1 * want,
            "{}: normal incidence {mean} vs ~{want}",
            be.name()
        );
    });
}
