//! ALGORITHMS.md §13.10, albedo 0 and 1 and furnace tests, in `--mode pt`.
//!
//! * ρ = 0 everywhere: the image is exactly the visible emission (one-sided: an emitter seen
//!   from behind is black), and black elsewhere — no NaN from Russian roulette.
//! * Furnace: a closed icosphere of Lambert albedo ρ whose inside emits `L_e` (one-sided, facing
//!   in), seen from inside. The radiance is `L_e·(1 − ρ^D)/(1 − ρ)` everywhere for maximum depth
//!   D (DESIGN.md's convention: D = 1 sees emitters directly only, so the image is exactly
//!   `L_e`). Checked for ρ = 0.5 and 0.95 at D = 32, for D = 2, and for ρ = 1 at D = 8 (where
//!   roulette from depth 5 must stay unbiased): the image mean must lie within 5 standard errors
//!   of the answer (the standard error estimated from the spread of the independent pixels, and
//!   required to be below 1 % so the check has teeth).
//! * ρ = 1 in an open white Cornell box: finite, no invalid samples.

use candela_core::scene::Material;
use candela_core::Vec3;
use candela_tests::harness::{all_finite, for_each_backend, pixel_stats};
use candela_tests::meshes::Mesh;
use candela_tests::scenes::{self, fixed_spp, SceneBuilder};

#[test]
fn albedo_zero_shows_exactly_the_visible_emission() {
    let le = Vec3::new(3.0, 2.0, 0.5);
    let mut b = SceneBuilder::new();
    let black = b.material(Material::lambert(Vec3::ZERO));
    let light = b.material(Material::lambert(Vec3::ZERO).with_emission(le));
    let p = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    // Left half: an emitter facing the camera (+z). Right half: one facing away. Behind both,
    // a black wall; the camera looks down -z.
    b.quad(
        p(-4., -4., 0.),
        p(0., -4., 0.),
        p(0., 4., 0.),
        p(-4., 4., 0.),
        light,
    );
    b.quad(
        p(0., -4., 0.),
        p(0., 4., 0.),
        p(4., 4., 0.),
        p(4., -4., 0.),
        light,
    );
    b.quad(
        p(-9., -9., -1.),
        p(9., -9., -1.),
        p(9., 9., -1.),
        p(-9., 9., -1.),
        black,
    );
    b.camera(p(0., 0., 3.), p(0., 0., 0.), Vec3::Y, 60.0);
    let scene = b.prepare();
    for_each_backend(|be| {
        let (img, stats) = be.render(&scene, &fixed_spp(32, 32, 4, 1));
        assert_eq!(stats.invalid_samples, 0);
        for y in 0..32 {
            for x in 0..32 {
                let px = img.pixels[y * 32 + x];
                // Columns 0–15 see the front face (x < 0), 16–31 the back face; the middle
                // columns straddle nothing (the split is at the image centre).
                let want = if x < 16 { le.to_array() } else { [0.0; 3] };
                assert_eq!(px, want, "{}: pixel ({x}, {y})", be.name());
            }
        }
    });
}

/// Renders the furnace of [`scenes::furnace`] and checks it against its analytic radiance.
fn furnace(rho: f32, le: f32, max_depth: u32, size: u32, spp: u32) {
    let (scene, want) = scenes::furnace(rho, le, max_depth);
    for_each_backend(|be| {
        let settings = candela_core::driver::RenderSettings {
            max_depth,
            ..fixed_spp(size, size, spp, 7)
        };
        let (img, stats) = be.render(&scene, &settings);
        assert!(
            all_finite(&img) && stats.invalid_samples == 0,
            "{}",
            be.name()
        );
        for c in 0..3 {
            let (mean, _, se) = pixel_stats(&img, c);
            if c == 0 {
                eprintln!(
                    "{} ρ={rho} D={max_depth}: mean {mean:.5} ± {se:.5}, expected {want:.5}",
                    be.name()
                );
            }
            if max_depth == 1 {
                assert!(
                    img.pixels.iter().all(|p| p[c] == le),
                    "{}: D = 1 is not exactly L_e",
                    be.name()
                );
                continue;
            }
            assert!(
                se < 0.01 * want,
                "{}: too noisy to test ({se} vs {want})",
                be.name()
            );
            assert!(
                (mean - want).abs() <= 5.0 * se,
                "{}: ρ = {rho}, D = {max_depth}: mean {mean} vs {want} (se {se})",
                be.name()
            );
        }
    });
}

#[test]
fn furnace_half_albedo() {
    furnace(0.5, 1.0, 32, 32, 8);
}

#[test]
fn furnace_high_albedo() {
    furnace(0.95, 0.5, 32, 24, 32);
}

#[test]
fn furnace_depth_one_sees_only_emission_and_depth_two_one_bounce() {
    furnace(0.95, 0.5, 1, 16, 2);
    furnace(0.5, 2.0, 2, 24, 8);
}

#[test]
fn furnace_white_walls_roulette_is_unbiased() {
    furnace(1.0, 0.25, 8, 24, 16);
}

#[test]
fn white_cornell_box_is_finite() {
    let mut b = SceneBuilder::new();
    let white = b.material(Material::lambert(Vec3::ONE));
    let light = b.material(Material::lambert(Vec3::ONE).with_emission(Vec3::splat(10.0)));
    let p = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    b.quad(
        p(0., 0., 0.),
        p(1., 0., 0.),
        p(1., 0., 1.),
        p(0., 0., 1.),
        white,
    );
    b.quad(
        p(0., 1., 0.),
        p(0., 1., 1.),
        p(1., 1., 1.),
        p(1., 1., 0.),
        white,
    );
    b.quad(
        p(0., 0., 0.),
        p(0., 1., 0.),
        p(1., 1., 0.),
        p(1., 0., 0.),
        white,
    );
    b.quad(
        p(0., 0., 0.),
        p(0., 0., 1.),
        p(0., 1., 1.),
        p(0., 1., 0.),
        white,
    );
    b.quad(
        p(1., 0., 0.),
        p(1., 1., 0.),
        p(1., 1., 1.),
        p(1., 0., 1.),
        white,
    );
    let l = |x: f32, z: f32| p(x, 0.999, z);
    b.quad(l(0.4, 0.4), l(0.6, 0.4), l(0.6, 0.6), l(0.4, 0.6), light);
    b.mesh(&Mesh::cube(p(0.2, 0.0, 0.3), p(0.45, 0.4, 0.55)), white);
    b.camera(p(0.5, 0.5, 2.4), p(0.5, 0.5, 0.0), Vec3::Y, 40.0);
    let scene = b.prepare();
    for_each_backend(|be| {
        let (img, stats) = be.render(&scene, &fixed_spp(24, 24, 8, 2));
        assert!(all_finite(&img), "{}: non-finite pixel", be.name());
        assert_eq!(stats.invalid_samples, 0, "{}", be.name());
        let (mean, _, _) = pixel_stats(&img, 1);
        assert!(mean > 0.1 && mean < 100.0, "{}: mean {mean}", be.name());
    });
}
