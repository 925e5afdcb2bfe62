//! ALGORITHMS.md §13.4, scales from 1e-4 to 1e6 and far from the origin: one scene (a closed
//! room, an icosphere and a box) scaled by 1e-4, 1 and 1e6, and translated 1000 scene sizes
//! away. Hits agree with the f64 brute force on the same f32 geometry; secondary rays spawned
//! with the core's offset never hit their own triangle and find what exact arithmetic finds;
//! and the rendered images (camera scaled and moved too) agree up to noise, in pt mode and in
//! hybrid mode, whose cache must place the same records at every scale (down to 1e-6).

use candela_core::driver::{RenderMode, RenderSettings};
use candela_core::geometry::{offset_ray_origin, Ray};
use candela_core::scene::{Material, PreparedScene};
use candela_core::Vec3;
use candela_tests::brute::brute_f64;
use candela_tests::harness::{for_each_backend, pixel_stats};
use candela_tests::meshes::Mesh;
use candela_tests::rng::TestRng;
use candela_tests::scenes::{fixed_spp, SceneBuilder};

/// The test scene scaled by `s` and moved by `t`; the light is a ceiling quad.
fn scene(s: f32, t: Vec3) -> PreparedScene {
    let mut b = SceneBuilder::new();
    let wall = b.material(Material::lambert(Vec3::splat(0.6)));
    let red = b.material(Material::lambert(Vec3::new(0.7, 0.2, 0.2)));
    let light = b.material(Material::lambert(Vec3::ZERO).with_emission(Vec3::splat(8.0)));
    let at = |p: Vec3| p * s + t;
    b.mesh(
        &Mesh::cube(Vec3::splat(-1.0), Vec3::splat(1.0))
            .flipped()
            .transformed(s, t),
        wall,
    );
    b.mesh(
        &Mesh::icosphere(2).transformed(0.4 * s, at(Vec3::new(0.3, -0.6, 0.1))),
        red,
    );
    b.mesh(
        &Mesh::cube(Vec3::new(-0.8, -1.0, -0.6), Vec3::new(-0.3, -0.2, -0.1)).transformed(s, t),
        wall,
    );
    let l = |x: f32, z: f32| at(Vec3::new(x, 0.999, z));
    // Counter-clockwise seen from below: the light faces down into the room.
    b.quad(
        l(-0.3, -0.3),
        l(0.3, -0.3),
        l(0.3, 0.3),
        l(-0.3, 0.3),
        light,
    );
    b.camera(
        at(Vec3::new(0.1, 0.2, 0.95)),
        at(Vec3::new(0.0, -0.4, -1.0)),
        Vec3::Y,
        70.0,
    );
    b.prepare()
}

fn configs() -> Vec<(f32, Vec3)> {
    let mut v = Vec::new();
    for s in [1e-4f32, 1.0, 1e6] {
        v.push((s, Vec3::ZERO));
        v.push((s, Vec3::new(1e3, -2e3, 1.5e3) * s));
    }
    v
}

fn ulp(x: f32) -> f32 {
    f32::from_bits(x.abs().to_bits() + 1) - x.abs()
}

/// Rays from random points inside the room at random interior points of random triangles.
fn aimed_rays(scene: &PreparedScene, s: f32, t: Vec3, rng: &mut TestRng) -> Vec<Ray> {
    (0..1500)
        .map(|_| {
            let tri = (rng.unit() * scene.tris.len() as f64) as usize;
            let [a, b, c] = scene.tris[tri].points();
            let u = rng.range(0.05, 0.9) as f32;
            let v = rng.range(0.05, 0.95 - u as f64) as f32;
            let target = a * (1.0 - u - v) + b * u + c * v;
            let o = t + Vec3::new(
                rng.range(-0.9, 0.9) as f32,
                rng.range(0.0, 0.9) as f32,
                rng.range(-0.9, 0.9) as f32,
            ) * s;
            Ray::new(o, target - o, 0.0, f32::INFINITY)
        })
        .collect()
}

/// Is the exact hit away from every edge (barycentrics ≥ `band`)?
fn clear_of_edges(h: &candela_tests::brute::Hit64, band: f64) -> bool {
    h.u >= band && h.v >= band && 1.0 - h.u - h.v >= band
}

#[test]
fn hits_and_secondary_rays_match_exact_arithmetic_at_every_scale() {
    for (s, t) in configs() {
        let scene = scene(s, t);
        let far = t != Vec3::ZERO;
        // Coordinates carry ~1e-7 relative error at the origin, 1000× more a thousand scene
        // sizes away: treat hits that close to an edge as ambiguous.
        let band = if far { 2e-3 } else { 1e-5 };
        let mut rng = TestRng::new(51);
        let rays = aimed_rays(&scene, s, t, &mut rng);
        for_each_backend(|be| {
            let name = format!("{} scale {s:e} offset {t}", be.name());
            let hits = be.trace(&scene, &rays);
            let mut secondary = Vec::new();
            let mut checked = 0;
            for (r, h) in rays.iter().zip(&hits) {
                let Some(e) = brute_f64(&scene, r) else {
                    panic!("{name}: exact arithmetic misses {r:?}");
                };
                assert!(h.is_hit(), "{name}: {r:?} missed, exact hit {e:?}");
                // 1e-5 of the scene size plus 16 ULPs of the coordinates.
                let pos_tol = 1e-5 * s as f64 + 16.0 * ulp(r.o().abs().max_element() + s) as f64;
                let dt = (h.t as f64 - e.t).abs() * r.d().length() as f64;
                assert!(
                    dt <= pos_tol,
                    "{name}: {r:?} t {} vs exact {} ({dt:e} off)",
                    h.t,
                    e.t
                );
                if clear_of_edges(&e, band) {
                    assert_eq!(h.triangle, e.triangle, "{name}: {r:?}");
                    checked += 1;
                }
                // A reflected ray from the hit point, offset to the side it came from.
                let [a, b, c] = scene.tris[h.triangle as usize].points();
                let p = a * (1.0 - h.u - h.v) + b * h.u + c * h.v;
                let n = (b - a).cross(c - a).normalize();
                let side = if n.dot(r.d()) < 0.0 { n } else { -n };
                let d = rng.hemisphere(side);
                secondary.push((
                    h.triangle,
                    Ray::new(offset_ray_origin(p, side), d, 0.0, f32::INFINITY),
                ));
            }
            assert!(
                checked > rays.len() * 9 / 10,
                "{name}: only {checked} clear hits"
            );
            let rays2: Vec<Ray> = secondary.iter().map(|x| x.1).collect();
            let hits2 = be.trace(&scene, &rays2);
            for ((src, r), h) in secondary.iter().zip(&hits2) {
                assert_ne!(
                    h.triangle, *src,
                    "{name}: {r:?} hit its own triangle at t = {}",
                    h.t
                );
                // The room is closed: every secondary ray hits something, where exact
                // arithmetic says.
                let e = brute_f64(&scene, r).unwrap_or_else(|| panic!("{name}: {r:?} escapes"));
                assert!(h.is_hit(), "{name}: secondary {r:?} escaped the room");
                if clear_of_edges(&e, band) && e.t * (r.d().length() as f64) > (s * 1e-3) as f64 {
                    assert_eq!(h.triangle, e.triangle, "{name}: secondary {r:?}");
                }
            }
        });
    }
}

/// Renders each configuration with the same seed and compares it with the scale-1 image at the
/// origin: the same sample sequence on the same geometry up to rounding, so the means agree to
/// a few standard errors and the images nearly pixel by pixel (relMSE between them < 2e-3;
/// paths that rounding sends elsewhere give ~1e-3).
fn images_agree(configs: &[(f32, Vec3)]) {
    images_agree_with(configs, &fixed_spp(24, 24, 16, 6), 2e-3);
}

/// [`images_agree`] with these settings and relMSE bound; a hybrid render must also place as
/// many cache records (within 2 %) as the scale-1 one.
fn images_agree_with(configs: &[(f32, Vec3)], settings: &RenderSettings, max_relmse: f64) {
    for_each_backend(|be| {
        let (base, base_stats) = be.render(&scene(1.0, Vec3::ZERO), settings);
        let (m0, _, se0) = pixel_stats(&base, 1);
        assert!(m0 > 0.05, "{}: the room is dark ({m0})", be.name());
        for &(s, t) in configs {
            let (img, stats) = be.render(&scene(s, t), settings);
            assert_eq!(stats.invalid_samples, 0);
            let (m, _, _) = pixel_stats(&img, 1);
            let rel = candela_tests::relmse(&img.pixels, &base.pixels);
            let what = format!("{} scale {s:e} offset {t}", be.name());
            eprintln!(
                "{what}: mean {m:.4} vs {m0:.4}, relMSE to scale 1: {rel:.2e}, records {} vs {}",
                stats.cache_points, base_stats.cache_points
            );
            assert!((m - m0).abs() <= 4.0 * se0, "{what}: mean {m} vs {m0}");
            assert!(
                rel < max_relmse,
                "{what}: relMSE {rel} to the scale-1 image"
            );
            let (n, n0) = (stats.cache_points as f64, base_stats.cache_points as f64);
            assert!(
                (n - n0).abs() <= 0.02 * n0,
                "{what}: {n} cache records, {n0} at scale 1"
            );
        }
    });
}

#[test]
fn images_agree_across_scales_when_the_camera_scales_too() {
    let far = Vec3::new(1e3, -2e3, 1.5e3);
    images_agree(&[
        (1.0, far),
        (1e6, Vec3::ZERO),
        (1e6, far * 1e6),
        (1e-4, far * 1e-4),
    ]);
}

#[test]
fn tiny_scene_at_the_origin_renders_like_the_unit_scene() {
    // Wächter & Binder's offset_ray_origin moves coordinates below 1/32 by a fixed 1.5e-5 · n:
    // in a scene 1e-4 across, secondary rays started far off their surface (through thin walls,
    // past contact points; relMSE 4.6e-3 to the unit scene, mean +1.7 %). The renderer now
    // offsets by each hit point's own error bound, which scales with the triangle.
    images_agree(&[(1e-4, Vec3::ZERO), (1e-6, Vec3::ZERO)]);
}

#[test]
fn hybrid_images_agree_across_scales() {
    // The cache points' gather and probe rays used to start a Wächter–Binder offset off their
    // surface, 1.5e-5 near the origin: outside a room 2e-6 across (its image came out half as
    // bright, relMSE 0.19 to the unit room) and 7 % of one 2e-4 across (relMSE 9.6e-4, other
    // records). They now start past each point's own error bound: 4e-14 and 4e-14.
    let far = Vec3::new(1e3, -2e3, 1.5e3);
    let mut settings = fixed_spp(48, 32, 8, 6);
    settings.mode = RenderMode::Hybrid;
    images_agree_with(
        &[(1e-6, Vec3::ZERO), (1e-4, Vec3::ZERO), (1e6, far * 1e6)],
        &settings,
        1e-4,
    );
}
