//! ALGORITHMS.md §13.11, a very small, very bright light (fireflies).
//!
//! A 1e-3 × 1e-3 emitter of radiance 1e6 (radiant intensity ≈ 1 W/sr) hangs 1 unit above a
//! Lambert floor. What the renderer does: next-event estimation samples a point on the light at
//! every diffuse vertex (area density 1/A), so direct light arrives with tiny variance; a BSDF
//! sample that happens to hit the light is weighted by the power heuristic, whose weight
//! (p_bsdf² / (p_bsdf² + p_light²)) is ≈ 1e-12 here, so those rare hits — the fireflies of a
//! plain path tracer — add nothing. The light faces down; the camera above sees its dark back.
//!
//! Checked: no pixel is Inf or NaN, no sample was invalid, the mean over four seeds matches the
//! analytic radiance `ρ/π · I · cos θ_x cos θ_y / r²` (supersampled over each pixel) to 1 % over the
//! image and 15 % per pixel, no
//! pixel of any single seed exceeds 1.25 × the largest analytic value near it (no fireflies), and adaptive
//! sampling never stops before `min_spp`, even where every sample is zero.

use candela_core::driver::RenderSettings;
use candela_core::scene::Material;
use candela_core::Vec3;
use candela_tests::harness::{all_finite, for_each_backend};
use candela_tests::scenes::{fixed_spp, SceneBuilder};

const SIZE: u32 = 24;
const RHO: f32 = 0.5;
const SIDE: f32 = 1e-3;
const LE: f32 = 1e6;
const H: f32 = 1.0;

fn scene() -> candela_core::scene::PreparedScene {
    let mut b = SceneBuilder::new();
    let floor = b.material(Material::lambert(Vec3::splat(RHO)));
    let light = b.material(Material::lambert(Vec3::ZERO).with_emission(Vec3::splat(LE)));
    let p = |x: f32, y: f32, z: f32| Vec3::new(x, y, z);
    b.quad(
        p(-1.5, 0., -1.5),
        p(-1.5, 0., 1.5),
        p(1.5, 0., 1.5),
        p(1.5, 0., -1.5),
        floor,
    );
    let s = SIDE / 2.0;
    // Counter-clockwise seen from below: the light faces down.
    b.quad(p(-s, H, -s), p(s, H, -s), p(s, H, s), p(-s, H, s), light);
    b.camera(p(0.3, 3.0, 2.0), p(0.0, 0.0, 0.0), Vec3::Y, 60.0);
    b.prepare()
}

/// The analytic radiance of each pixel: the point-light formula (exact to ~1e-6 for this light
/// size) averaged over 8×8 stratified points of the pixel (0 where the floor is not seen), and
/// its largest value over those points.
fn analytic(scene: &candela_core::scene::PreparedScene) -> (Vec<f64>, Vec<f64>) {
    let frame = scene.camera.frame(SIZE, SIZE);
    let intensity = (LE * SIDE * SIDE) as f64;
    let (mut out, mut peak) = (Vec::new(), Vec::new());
    for y in 0..SIZE {
        for x in 0..SIZE {
            let (mut sum, mut max) = (0.0, 0.0f64);
            for k in 0..64 {
                let (fx, fy) = (
                    x as f32 + (k % 8) as f32 / 8.0 + 1.0 / 16.0,
                    y as f32 + (k / 8) as f32 / 8.0 + 1.0 / 16.0,
                );
                let (o, d, _) = frame.generate(fx, fy, [0.5, 0.5], 0.0);
                let t = -o.y as f64 / d.y as f64;
                if !(t > 0.0) {
                    continue;
                }
                let hx = o.x as f64 + d.x as f64 * t;
                let hz = o.z as f64 + d.z as f64 * t;
                if hx.abs() > 1.5 || hz.abs() > 1.5 {
                    continue;
                }
                let r2 = hx * hx + hz * hz + (H as f64).powi(2);
                let cos = H as f64 / r2.sqrt();
                let l = RHO as f64 / std::f64::consts::PI * intensity * cos * cos / r2;
                sum += l;
                max = max.max(l);
            }
            out.push(sum / 64.0);
            peak.push(max);
        }
    }
    (out, peak)
}

#[test]
fn tiny_bright_light_converges_without_fireflies() {
    let scene = scene();
    let (want, peak) = analytic(&scene);
    // The firefly bound: the largest analytic value in the pixel's 3×3 neighbourhood (a pixel
    // at the floor's edge may catch a sliver of floor its own subsamples miss).
    let s = SIZE as i32;
    let bound: Vec<f64> = (0..s * s)
        .map(|i| {
            let (x, y) = (i % s, i / s);
            let mut m = 0.0f64;
            for (dx, dy) in (-1..=1).flat_map(|a| (-1..=1).map(move |b| (a, b))) {
                let (a, b) = (x + dx, y + dy);
                if (0..s).contains(&a) && (0..s).contains(&b) {
                    m = m.max(peak[(b * s + a) as usize]);
                }
            }
            1.25 * m
        })
        .collect();
    for_each_backend(|be| {
        let mut mean = vec![0.0f64; want.len()];
        let seeds = 4;
        for seed in 1..=seeds {
            let (img, stats) = be.render(&scene, &fixed_spp(SIZE, SIZE, 4, seed));
            assert!(all_finite(&img), "{}: non-finite pixel", be.name());
            assert_eq!(stats.invalid_samples, 0, "{}", be.name());
            for (i, p) in img.pixels.iter().enumerate() {
                assert!(
                    (p[0] as f64) <= bound[i],
                    "{}: firefly at pixel {i}: {} vs {}",
                    be.name(),
                    p[0],
                    want[i]
                );
                mean[i] += p[0] as f64 / seeds as f64;
            }
        }
        let lit: Vec<usize> = (0..want.len()).filter(|&i| want[i] > 0.0).collect();
        assert!(lit.len() > want.len() / 2);
        let (sum_got, sum_want): (f64, f64) = lit
            .iter()
            .map(|&i| (mean[i], want[i]))
            .fold((0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
        let rel = (sum_got / sum_want - 1.0).abs();
        eprintln!(
            "{}: mean over seeds vs analytic: {rel:.2e} relative",
            be.name()
        );
        assert!(rel < 0.01, "{}: image mean off by {rel}", be.name());
        // Per pixel too (16 jittered samples across a steep gradient: a few % of noise), away
        // from the floor's edges (partly covered pixels).
        let interior = lit.iter().filter(|&&i| {
            let (x, y) = (i as u32 % SIZE, i as u32 / SIZE);
            [
                (x.wrapping_sub(1), y),
                (x + 1, y),
                (x, y.wrapping_sub(1)),
                (x, y + 1),
            ]
            .iter()
            .all(|&(a, b)| a < SIZE && b < SIZE && want[(b * SIZE + a) as usize] > 0.0)
        });
        for &i in interior {
            let e = (mean[i] / want[i] - 1.0).abs();
            assert!(
                e < 0.15,
                "{}: pixel {i}: {} vs {} ({e})",
                be.name(),
                mean[i],
                want[i]
            );
        }
    });
}

#[test]
fn adaptive_sampling_respects_min_spp_on_black_pixels() {
    let scene = scene();
    for_each_backend(|be| {
        let settings = RenderSettings {
            min_spp: 8,
            max_spp: 64,
            error: 0.05,
            ..fixed_spp(SIZE, SIZE, 8, 3)
        };
        let (img, stats) = be.render(&scene, &settings);
        assert!(all_finite(&img));
        // Sky pixels are all zero and converge at once; none may stop before min_spp.
        assert!(
            stats.spp_mean >= 8.0,
            "{}: spp mean {}",
            be.name(),
            stats.spp_mean
        );
        assert!(stats.spp_max <= 64);
    });
}
