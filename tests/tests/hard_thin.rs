//! ALGORITHMS.md §13.7, very thin geometry: a slab 1e-5 thick (of a 1-unit scene) is hit on
//! both faces in the right order, from either side and at any angle; secondary rays leaving
//! the first face cross to the second; and a glass sheet of that thickness transmits what the
//! two-interface formula says, with nothing leaking past it.

use candela_core::driver::RenderSettings;
use candela_core::geometry::{offset_ray_origin, offset_ray_origin_bounded, Ray};
use candela_core::scene::{Material, PreparedScene};
use candela_core::Vec3;
use candela_tests::brute::brute_f64;
use candela_tests::harness::{for_each_backend, pixel_stats};
use candela_tests::meshes::Mesh;
use candela_tests::rng::TestRng;
use candela_tests::scenes::{fixed_spp, SceneBuilder};

const THICK: f32 = 1e-5;

/// A closed slab `[-0.5, 0.5]² × [z0, z0 + THICK]` (12 triangles: 8–9 bottom, 10–11 top).
fn slab(z0: f32, material: Material) -> PreparedScene {
    let mut b = SceneBuilder::new();
    let m = b.material(material);
    b.mesh(
        &Mesh::cube(Vec3::new(-0.5, -0.5, z0), Vec3::new(0.5, 0.5, z0 + THICK)),
        m,
    );
    b.prepare()
}

fn is_top(t: u32) -> bool {
    t == 10 || t == 11
}
fn is_bottom(t: u32) -> bool {
    t == 8 || t == 9
}

#[test]
fn both_faces_are_hit_in_order() {
    for z0 in [0.0f32, 0.1, -0.7, 3.0] {
        let scene = slab(z0, Material::default_grey());
        let mut rng = TestRng::new(41);
        let mut rays = Vec::new();
        for k in 0..2000 {
            let target = Vec3::new(
                rng.range(-0.45, 0.45) as f32,
                rng.range(-0.45, 0.45) as f32,
                z0,
            );
            let from_above = k % 2 == 0;
            let n = if from_above { Vec3::Z } else { -Vec3::Z };
            let o = target + rng.hemisphere(n) * 2.0;
            rays.push((Ray::new(o, target - o, 0.0, f32::INFINITY), from_above));
        }
        for_each_backend(|be| {
            let first = be.trace(&scene, &rays.iter().map(|r| r.0).collect::<Vec<_>>());
            // The same rays again, starting just past the first hit (t_min = its t).
            let second_rays: Vec<Ray> = rays
                .iter()
                .zip(&first)
                .map(|((r, _), h)| Ray { t_min: h.t, ..*r })
                .collect();
            let second = be.trace(&scene, &second_rays);
            for (((r, above), h1), h2) in rays.iter().zip(&first).zip(&second) {
                let (near, far) = if *above {
                    (is_top as fn(u32) -> bool, is_bottom as fn(u32) -> bool)
                } else {
                    (is_bottom as fn(u32) -> bool, is_top as fn(u32) -> bool)
                };
                assert!(
                    near(h1.triangle),
                    "{} z0 {z0}: first hit {h1:?} of {r:?}",
                    be.name()
                );
                assert!(
                    far(h2.triangle),
                    "{} z0 {z0}: second hit {h2:?} of {r:?}",
                    be.name()
                );
                // Both distances agree with exact arithmetic.
                let e1 = brute_f64(&scene, r).unwrap();
                assert!(
                    (h1.t as f64 - e1.t).abs() <= 1e-6 * e1.t,
                    "{}: t1 {} vs {}",
                    be.name(),
                    h1.t,
                    e1.t
                );
                let gap = (h2.t - h1.t) * r.d().length();
                let cos = (r.d().z / r.d().length()).abs();
                assert!(
                    (gap - THICK / cos).abs() <= 0.05 * THICK / cos + 1e-6,
                    "{} z0 {z0}: faces {gap} apart along {r:?}",
                    be.name()
                );
            }
        });
    }
}

/// How a transmitted ray's origin leaves the top face.
#[derive(Clone, Copy, Debug)]
enum Spawn {
    /// The Wächter–Binder offset on the exact face point ([`offset_ray_origin`]).
    Ulps,
    /// As the renderer spawns: a barycentric point of a top-face triangle, offset past its
    /// rounding-error bound ([`offset_ray_origin_bounded`]).
    ErrorBound,
}

/// Spawns 500 transmitted rays on the top face of a slab at `z0` toward -z and returns how many
/// do not meet the bottom face next.
fn skipping_rays(be: &mut dyn candela_tests::harness::TestBackend, z0: f32, spawn: Spawn) -> usize {
    let scene = slab(z0, Material::default_grey());
    let mut rng = TestRng::new(42);
    let mut rays = Vec::new();
    let mut offset = 0.0f32;
    for k in 0..500 {
        let d = rng.hemisphere(-Vec3::Z);
        let (x, y) = (rng.range(0.05, 0.45) as f32, rng.range(0.05, 0.45) as f32);
        let o = match spawn {
            Spawn::Ulps => offset_ray_origin(Vec3::new(x - 0.5, y - 0.5, z0 + THICK), -Vec3::Z),
            Spawn::ErrorBound => {
                let tri = &scene.tris[10 + k % 2];
                let (p, err) = tri.point_with_error(x, y);
                offset_ray_origin_bounded(p, err, -Vec3::Z)
            }
        };
        offset = offset.max((z0 + THICK) - o.z);
        rays.push(Ray::new(o, d, 0.0, f32::INFINITY));
    }
    let hits = be.trace(&scene, &rays);
    let skipped = hits.iter().filter(|h| !is_bottom(h.triangle)).count();
    eprintln!(
        "{} z0 {z0} ({spawn:?}): offset up to {offset:.2e}, {skipped} of 500 skip the far face",
        be.name()
    );
    skipped
}

#[test]
fn secondary_rays_cross_to_the_far_face() {
    // A ray spawned on the top face toward -z (a transmitted ray) must meet the bottom face
    // next, not start beyond it. The offset is 1/65536 · n below |z| = 1/32 and 256 ULPs of the
    // coordinate above: 1.9e-6 at 0.1, 3.8e-6 at 0.2.
    for_each_backend(|be| {
        // (Not at 0: the fixed offset there, 1.5e-5, exceeds the slab; see below.)
        for z0 in [0.1f32, 0.2, -0.2] {
            assert_eq!(
                skipping_rays(be, z0, Spawn::Ulps),
                0,
                "{}: slab at z = {z0}",
                be.name()
            );
        }
    });
}

#[test]
fn secondary_rays_cross_a_thin_slab_anywhere() {
    // ALGORITHMS §13.7 asks for a slab 1e-5 of the scene size thick to be crossed face by face
    // wherever it sits. With Wächter & Binder's constants (origin 1/32, float scale 1/65536,
    // int scale 256) a transmitted ray starts past the far face once the slab lies near 0 or
    // at |z| ≥ ~0.4 in a unit scene, and so skips it (and a glass sheet there would leak). The
    // renderer's offset follows the hit point's own error bound: 4.8e-7 to 2.9e-6 here.
    for_each_backend(|be| {
        for z0 in [0.0f32, 0.5, 1.0, 3.0, -3.0] {
            let skipped = skipping_rays(be, z0, Spawn::ErrorBound);
            assert_eq!(skipped, 0, "{}: slab at z = {z0}", be.name());
        }
        // The ULP offset does skip it there (so the slab does test the offset).
        assert!(skipping_rays(be, 0.0, Spawn::Ulps) > 0);
        assert!(skipping_rays(be, 3.0, Spawn::Ulps) > 0);
    });
}

#[test]
fn thin_glass_sheet_transmits_the_two_interface_amount() {
    // A 1e-5 glass sheet (IOR 1.5) between the camera and an emitter of radiance 1, seen at
    // near-normal incidence: with R = 0.04 per interface and all inter-reflections, the
    // transmitted radiance is (1 − R)/(1 + R) = 0.923 (the radiance scalings in and out cancel).
    let mut b = SceneBuilder::new();
    let glass = b.material(Material::glass(1.5, 0.0));
    let light = b.material(Material::lambert(Vec3::ZERO).with_emission(Vec3::ONE));
    let z0 = 0.1;
    b.mesh(
        &Mesh::cube(Vec3::new(-5.0, -5.0, z0), Vec3::new(5.0, 5.0, z0 + THICK)),
        glass,
    );
    let p = |x: f32, y: f32| Vec3::new(x, y, -1.0);
    b.quad(
        p(-50., -50.),
        p(50., -50.),
        p(50., 50.),
        p(-50., 50.),
        light,
    );
    b.camera(
        Vec3::new(0.0, 0.0, 2.0),
        Vec3::new(0.0, 0.0, 0.0),
        Vec3::Y,
        2.0,
    );
    let scene = b.prepare();
    let r = 0.04f64;
    let want = (1.0 - r) / (1.0 + r);
    for_each_backend(|be| {
        let settings = RenderSettings {
            max_depth: 24,
            ..fixed_spp(16, 16, 32, 4)
        };
        let (img, stats) = be.render(&scene, &settings);
        assert_eq!(stats.invalid_samples, 0);
        let (mean, _, se) = pixel_stats(&img, 0);
        eprintln!(
            "{}: sheet transmits {mean:.4} ± {se:.4}, expected {want:.4}",
            be.name()
        );
        assert!(
            (mean - want).abs() <= 5.0 * se + 1e-3,
            "{}: {mean} vs {want}",
            be.name()
        );
        // Each sample is 0 (reflected away) or the transmitted radiance; never above it.
        assert!(
            img.pixels.iter().all(|p| p[0] <= 1.0 + 1e-4),
            "{}: more than the light",
            be.name()
        );
    });
}
