//! BSDF tests: sample/eval/pdf consistency, chi-square tests of the sampled distributions,
//! normalisation, white furnace, reciprocity, Fresnel and glass edge cases, robustness.
//!
//! All random numbers come from the fixed-seed counter-based [`PathRng`], so every run draws the
//! same samples; the statistical thresholds are set so that a correct implementation passes with
//! a wide margin while a wrong pdf, Jacobian or weight fails (each test was checked against
//! deliberately broken variants while it was written).

use alloc::vec;
use alloc::vec::Vec;
use core::f32::consts::TAU;
use core::f64::consts::PI as PI64;

use glam::Vec3;

use super::*;
use crate::math;
use crate::sampling::rng::PathRng;

// ---------------------------------------------------------------------------------------------
// helpers

/// Three uniform numbers for sample `i` of stream `seed`.
fn rand3(seed: u32, i: u32) -> [f32; 3] {
    let r = PathRng::new(seed, i, 0);
    [r.get(0, 5), r.get(0, 6), r.get(0, 7)]
}

/// Unit direction from polar angle `theta` (from +z) and azimuth `phi`.
fn dir(theta: f32, phi: f32) -> Vec3 {
    Vec3::new(
        math::sin(theta) * math::cos(phi),
        math::sin(theta) * math::sin(phi),
        math::cos(theta),
    )
}

fn dir64(theta: f64, phi: f64) -> Vec3 {
    Vec3::new(
        (libm::sin(theta) * libm::cos(phi)) as f32,
        (libm::sin(theta) * libm::sin(phi)) as f32,
        libm::cos(theta) as f32,
    )
}

fn rel(a: f32, b: f32) -> f32 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-30)
}

fn finite3(v: Vec3) -> bool {
    v.x.is_finite() && v.y.is_finite() && v.z.is_finite()
}

/// `∫ f(ω) dω` over the polar band `θ ∈ [t0, t1]` (all azimuths) by the midpoint rule in
/// `(θ, φ)`, accumulated in f64.
fn integrate_band(t0: f64, t1: f64, nt: usize, np: usize, f: &mut dyn FnMut(Vec3) -> f64) -> f64 {
    let (dt, dp) = ((t1 - t0) / nt as f64, 2.0 * PI64 / np as f64);
    let mut sum = 0.0;
    for a in 0..nt {
        let t = t0 + (a as f64 + 0.5) * dt;
        let w = libm::sin(t) * dt * dp;
        for b in 0..np {
            let p = (b as f64 + 0.5) * dp;
            sum += f(dir64(t, p)) * w;
        }
    }
    sum
}

/// `∫ f(ω) dω` over the whole sphere.
fn integrate_sphere(nt: usize, np: usize, f: &mut dyn FnMut(Vec3) -> f64) -> f64 {
    integrate_band(0.0, PI64, nt, np, f)
}

/// A spread of viewing directions: normal, oblique, grazing, exactly horizontal-adjacent, and
/// the same from below.
fn view_dirs() -> Vec<Vec3> {
    let mut v = vec![
        Vec3::Z,
        dir(0.3, 0.4),
        dir(0.8, 2.0),
        dir(1.2, -1.0),
        dir(1.5, 0.7),
        // cosθ ≈ 1e-3 and ≈ 1e-5: grazing.
        Vec3::new(0.999_999_5, 0.0, 1e-3).normalize(),
        Vec3::new(0.6, 0.8, 1e-5).normalize(),
    ];
    let below: Vec<Vec3> = v.iter().map(|w| Vec3::new(w.y, w.x, -w.z)).collect();
    v.extend(below);
    v
}

fn non_delta_materials() -> Vec<(&'static str, Material)> {
    vec![
        ("lambert", Material::lambert(Vec3::new(0.2, 0.5, 0.9))),
        (
            "conductor a=1e-3",
            Material::conductor(Vec3::new(0.9, 0.6, 0.3), 1e-3),
        ),
        ("conductor a=0.05", Material::conductor(Vec3::ONE, 0.05)),
        ("conductor a=0.3", Material::conductor(Vec3::ONE, 0.3)),
        ("conductor a=1", Material::conductor(Vec3::ONE, 1.0)),
        ("rough glass 1.5 a=1e-3", Material::glass(1.5, 1e-3)),
        ("rough glass 1.5 a=0.1", Material::glass(1.5, 0.1)),
        ("rough glass 1.5 a=0.5", Material::glass(1.5, 0.5)),
        ("rough glass 1.5 a=1", Material::glass(1.5, 1.0)),
        ("rough glass 1.33 a=0.3", Material::glass(1.33, 0.3)),
        ("rough glass 0.7 a=0.3", Material::glass(0.7, 0.3)),
    ]
}

// ---------------------------------------------------------------------------------------------
// sample ↔ eval ↔ pdf consistency

#[test]
fn sample_weight_and_pdf_match_eval() {
    for (name, m) in non_delta_materials() {
        for wo in view_dirs() {
            // With α = 1e-3 the lobe is ~1e-3 rad wide: at grazing incidence one f32 ulp of `wi`
            // moves the half vector by a sizeable fraction of the lobe width, so the pdf recomputed
            // from the rounded `wi` differs from the sampled-m pdf (tens of percent at cosθ = 1e-5).
            // `value/pdf = G1(wi)` is well conditioned, so the weight is still checked there.
            let pdf_tol = if wo.z.abs() >= 0.01 || m.alpha >= 0.1 {
                1e-3
            } else {
                0.5
            };
            let mut checked = 0;
            for k in 0..4000 {
                let Some(s) = sample(&m, wo, rand3(11, k)) else {
                    continue;
                };
                assert!(!s.delta, "{name}");
                let e = eval(&m, wo, s.wi);
                assert!(
                    finite3(e.value) && e.pdf.is_finite(),
                    "{name} {wo} {s:?} {e:?}"
                );
                assert_eq!(pdf(&m, wo, s.wi), e.pdf, "{name}");
                if pdf_tol > 1e-3 && e.pdf == 0.0 {
                    continue;
                }
                assert!(
                    rel(s.pdf, e.pdf) < pdf_tol,
                    "{name} wo={wo} wi={} pdf sample {} eval {}",
                    s.wi,
                    s.pdf,
                    e.pdf
                );
                for c in 0..3 {
                    let w = e.value[c] / e.pdf;
                    assert!(
                        rel(s.weight[c], w) < 1e-3,
                        "{name} wo={wo} wi={} weight {} eval/pdf {}",
                        s.wi,
                        s.weight,
                        w
                    );
                }
                checked += 1;
            }
            // Not vacuous: except at the extreme grazing angle most samples succeed.
            if wo.z.abs() > 0.01 {
                assert!(checked > 2000, "{name} wo={wo}: only {checked} samples");
            }
        }
    }
}

#[test]
fn delta_lobes_evaluate_to_zero() {
    let wo = dir(0.5, 0.3);
    for m in [Material::mirror(Vec3::ONE), Material::glass(1.5, 0.0)] {
        let s = sample(&m, wo, [0.3, 0.6, 0.9]).unwrap();
        assert!(s.delta && s.pdf == 1.0);
        assert_eq!(eval(&m, wo, s.wi), BsdfEval::ZERO);
        assert_eq!(pdf(&m, wo, s.wi), 0.0);
    }
}

// ---------------------------------------------------------------------------------------------
// chi-square: does `sample` draw from the density `eval().pdf` reports?

/// Wilson–Hilferty normal deviate of a χ² statistic with `dof` degrees of freedom.
fn chi2_z(chi2: f64, dof: f64) -> f64 {
    let v = 2.0 / (9.0 * dof);
    (libm::cbrt(chi2 / dof) - (1.0 - v)) / libm::sqrt(v)
}

/// Bins 100k samples over `(cosθ, φ)` (10×20 bins over the hemisphere of `wo` for opaque lobes,
/// 20×20 over the sphere for glass) plus one bin for "no sample", integrates the pdf over each
/// bin numerically and returns the Wilson–Hilferty z score of the χ² statistic (pooled bins with
/// an expected count below 5, as usual).
fn chi2_score(m: &Material, wo: Vec3, seed: u32) -> f64 {
    let glass = m.kind() == MaterialKind::RoughGlass;
    let (nz, np) = if glass { (20, 20) } else { (10, 20) };
    let (z0, z1) = if glass { (-1.0, 1.0) } else { (0.0, 1.0) };
    // Opaque lobes reflect on wo's side: bin in the frame flipped to the front.
    let flip = if !glass && wo.z < 0.0 { -1.0 } else { 1.0 };
    let n = 100_000u32;
    let mut observed = vec![0.0f64; nz * np + 1];
    for k in 0..n {
        match sample(m, wo, rand3(seed, k)) {
            Some(s) => {
                assert!(!s.delta);
                let z = (s.wi.z * flip) as f64;
                let p = libm::atan2(s.wi.y as f64, s.wi.x as f64).rem_euclid(2.0 * PI64);
                let iz = (((z - z0) / (z1 - z0)) * nz as f64).clamp(0.0, nz as f64 - 1.0) as usize;
                let ip = ((p / (2.0 * PI64)) * np as f64).clamp(0.0, np as f64 - 1.0) as usize;
                observed[iz * np + ip] += 1.0;
            }
            None => observed[nz * np] += 1.0,
        }
    }
    // Expected counts: integrate the pdf over each bin, in θ so that peaks near the poles are
    // resolved (midpoint cells: 48 θ × 16 φ per bin, 400 θ in the two polar rows, where a
    // normal-incidence lobe sits).
    let mut expected = vec![0.0f64; nz * np + 1];
    let mut total = 0.0;
    for iz in 0..nz {
        let za = z0 + (z1 - z0) * iz as f64 / nz as f64;
        let zb = z0 + (z1 - z0) * (iz + 1) as f64 / nz as f64;
        let (ta, tb) = (libm::acos(zb), libm::acos(za));
        for ip in 0..np {
            let (pa, pb) = (
                2.0 * PI64 * ip as f64 / np as f64,
                2.0 * PI64 * (ip + 1) as f64 / np as f64,
            );
            let kt = if iz == 0 || iz == nz - 1 { 400 } else { 48 };
            let kp = 16;
            let (dt, dp) = ((tb - ta) / kt as f64, (pb - pa) / kp as f64);
            let mut sum = 0.0;
            for a in 0..kt {
                let t = ta + (a as f64 + 0.5) * dt;
                for b in 0..kp {
                    let p = pa + (b as f64 + 0.5) * dp;
                    let mut w = dir64(t, p);
                    w.z *= flip;
                    sum += pdf(m, wo, w) as f64 * libm::sin(t) * dt * dp;
                }
            }
            expected[iz * np + ip] = sum * n as f64;
            total += sum;
        }
    }
    expected[nz * np] = (1.0 - total).max(0.0) * n as f64;
    // Pool the sparse bins.
    let (mut chi2, mut bins) = (0.0, 0usize);
    let (mut pool_o, mut pool_e) = (0.0, 0.0);
    for (o, e) in observed.iter().zip(&expected) {
        if *e < 5.0 {
            pool_o += o;
            pool_e += e;
        } else {
            chi2 += (o - e) * (o - e) / e;
            bins += 1;
        }
    }
    if pool_e > 0.0 {
        chi2 += (pool_o - pool_e) * (pool_o - pool_e) / pool_e;
        bins += 1;
    } else {
        assert!(pool_o == 0.0, "samples where the pdf is zero");
    }
    chi2_z(chi2, (bins - 1) as f64)
}

fn chi2_cases() -> Vec<(&'static str, Material)> {
    vec![
        ("lambert", Material::lambert(Vec3::splat(0.5))),
        ("conductor a=0.2", Material::conductor(Vec3::ONE, 0.2)),
        ("conductor a=0.5", Material::conductor(Vec3::ONE, 0.5)),
        ("conductor a=1", Material::conductor(Vec3::ONE, 1.0)),
        ("rough glass 1.5 a=0.2", Material::glass(1.5, 0.2)),
        ("rough glass 1.5 a=0.5", Material::glass(1.5, 0.5)),
        ("rough glass 1.5 a=1", Material::glass(1.5, 1.0)),
        ("rough glass 0.7 a=0.4", Material::glass(0.7, 0.4)),
    ]
}

#[test]
fn chi_square_sampling_matches_pdf() {
    let wos = [
        dir(0.0, 0.0),
        dir(0.7, 1.0),
        dir(1.35, 4.0),
        Vec3::new(0.5, -0.3, -0.8).normalize(),
        Vec3::new(-0.2, 0.9, -0.3).normalize(),
    ];
    let mut seed = 100;
    for (name, m) in chi2_cases() {
        for wo in wos {
            seed += 1;
            let z = chi2_score(&m, wo, seed);
            // z > 4.0 ⇔ p < 3e-5.
            assert!(z < 4.0, "{name} wo={wo}: chi-square z = {z}");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// normalisation

#[test]
fn ggx_d_and_vndf_are_normalised() {
    for alpha in [0.05f32, 0.2, 0.6, 1.0] {
        // ∫ D(m) cosθ_m dm = 1 (projected microfacet area = macro area).
        let nd = integrate_band(0.0, PI64 / 2.0, 4000, 1, &mut |m| {
            (ggx::d(m, alpha) * m.z) as f64
        });
        assert!((nd - 1.0).abs() < 2e-3, "alpha {alpha}: ∫D cos = {nd}");
        // ∫ D_wo(m) dm = 1: the visible projected area equals cosθ_o (this ties G1 to D).
        for wo in [Vec3::Z, dir(0.6, 0.2), dir(1.3, 2.0), dir(1.55, -1.0)] {
            let nv = integrate_band(0.0, PI64 / 2.0, 1500, 256, &mut |m| {
                ggx::vndf_pdf(wo, m, alpha) as f64
            });
            assert!(
                (nv - 1.0).abs() < 3e-3,
                "alpha {alpha} wo {wo}: ∫D_wo = {nv}"
            );
        }
    }
}

#[test]
fn lambda_and_g1_agree() {
    for alpha in [1e-3f32, 0.3, 1.0] {
        for t in [0.0f32, 0.3, 1.0, 1.5, 1.57] {
            let v = dir(t, 0.7);
            let g = ggx::g1(v, Vec3::Z, alpha);
            let l = ggx::lambda(v, alpha);
            assert!(rel(g, 1.0 / (1.0 + l)) < 1e-5, "alpha {alpha} theta {t}");
            // Textbook form (−1 + sqrt(1 + α² tan²θ))/2 where it is well conditioned.
            if alpha * math::tan(t) > 0.05 {
                let tan = math::tan(t);
                let lt = 0.5 * (-1.0 + math::sqrt(1.0 + alpha * alpha * tan * tan));
                assert!(rel(l, lt) < 1e-3, "alpha {alpha} theta {t}: {l} vs {lt}");
            }
            assert!(g <= 1.0);
            let g2 = ggx::g2(v, dir(0.4, 1.0), Vec3::Z, alpha);
            assert!(rel(g2, g * ggx::g1(dir(0.4, 1.0), Vec3::Z, alpha)) < 1e-6);
        }
    }
    // Back-facing microfacet: χ⁺ = 0.
    assert_eq!(ggx::g1(dir(0.3, 0.0), -Vec3::Z, 0.5), 0.0);
}

#[test]
fn lambert_pdf_integrates_to_one() {
    let m = Material::lambert(Vec3::ONE);
    for wo in [Vec3::Z, dir(1.0, 0.5), -dir(0.4, 0.1)] {
        let p = integrate_sphere(2000, 64, &mut |wi| pdf(&m, wo, wi) as f64);
        assert!((p - 1.0).abs() < 1e-3, "∫pdf = {p}");
    }
}

#[test]
fn rough_glass_pdf_integrates_to_one() {
    // Reflection + transmission together; at moderate roughness almost nothing leaves the sampler
    // as `None`, so the integral is 1 up to that loss (which the chi-square test accounts for).
    for (ior, alpha) in [(1.5f32, 0.2f32), (1.5, 0.5), (1.33, 0.3), (0.7, 0.3)] {
        let m = Material::glass(ior, alpha);
        for wo in [Vec3::Z, dir(0.5, 0.5), -dir(0.3, 1.0)] {
            let p = integrate_sphere(3000, 256, &mut |wi| pdf(&m, wo, wi) as f64);
            let lost = (0..20_000)
                .filter(|&k| sample(&m, wo, rand3(5, k)).is_none())
                .count() as f64
                / 20_000.0;
            assert!(
                p <= 1.0 + 3e-3,
                "ior {ior} alpha {alpha} wo {wo}: ∫pdf = {p}"
            );
            assert!(
                (p + lost - 1.0).abs() < 0.01,
                "ior {ior} alpha {alpha} wo {wo}: ∫pdf = {p}, lost {lost}"
            );
            if wo.z > 0.0 && ior > 1.0 && alpha <= 0.3 {
                assert!(p > 0.98, "ior {ior} alpha {alpha} wo {wo}: ∫pdf = {p}");
            }
        }
    }
}

// ---------------------------------------------------------------------------------------------
// white furnace

#[test]
fn furnace_lambert_reflects_everything() {
    let m = Material::lambert(Vec3::ONE);
    for wo in [Vec3::Z, dir(1.2, 0.0), -dir(0.5, 2.0)] {
        let e = integrate_sphere(2000, 64, &mut |wi| eval(&m, wo, wi).value.x as f64);
        assert!((e - 1.0).abs() < 0.01, "∫ f cos = {e}");
        let s = sample(&m, wo, [0.3, 0.2, 0.0]).unwrap();
        assert_eq!(s.weight, Vec3::ONE);
    }
}

/// Mean sample weight (the Monte Carlo estimate of `∫ f cos dω`), with stratified `u` shared
/// across calls (common random numbers).
fn mean_weight(m: &Material, wo: Vec3, n: u32, unscale_eta: bool) -> f64 {
    let side = (n as f32).sqrt() as u32;
    let mut sum = 0.0;
    for a in 0..side {
        for b in 0..side {
            let j = rand3(77, a * side + b);
            let u = [
                (a as f32 + j[0]) / side as f32,
                (b as f32 + j[1]) / side as f32,
                j[2],
            ];
            if let Some(s) = sample(m, wo, u) {
                let k = if unscale_eta { s.eta * s.eta } else { 1.0 };
                sum += (s.weight.x * k) as f64;
            }
        }
    }
    sum / (side * side) as f64
}

#[test]
fn furnace_conductor_loses_energy_with_roughness() {
    for wo in [Vec3::Z, dir(0.8, 0.3), dir(1.3, 1.0), -dir(1.1, 0.0)] {
        let mut last = f64::INFINITY;
        for alpha in [0.01f32, 0.1, 0.3, 0.6, 1.0] {
            let m = Material::conductor(Vec3::ONE, alpha);
            let e = mean_weight(&m, wo, 200 * 200, false);
            assert!(e <= 1.0, "alpha {alpha} wo {wo}: {e}");
            assert!(e < last, "alpha {alpha} wo {wo}: {e} ≥ {last}");
            if alpha <= 0.01 {
                assert!(e > 0.995, "alpha {alpha} wo {wo}: {e}");
            }
            // Independent quadrature where the lobe is wide enough for the grid.
            if alpha >= 0.3 {
                let q = integrate_sphere(1500, 256, &mut |wi| eval(&m, wo, wi).value.x as f64);
                assert!(
                    (q - e).abs() < 0.01,
                    "alpha {alpha} wo {wo}: MC {e} vs grid {q}"
                );
            }
            last = e;
        }
    }
    // α = 1 makes D = 1/π, so at normal incidence ∫ f cos = (1/4π) ∫ 2cosθ/(1 + cosθ) dω = 1 − ln 2.
    let e = mean_weight(
        &Material::conductor(Vec3::ONE, 1.0),
        Vec3::Z,
        200 * 200,
        false,
    );
    assert!((e - (1.0 - core::f64::consts::LN_2)).abs() < 2e-3, "{e}");
}

#[test]
fn conductor_weights_never_exceed_albedo() {
    let kd = Vec3::new(1.0, 0.7, 0.2);
    for alpha in [1e-3f32, 0.05, 0.3, 1.0] {
        let m = Material::conductor(kd, alpha);
        for wo in view_dirs() {
            for k in 0..3000 {
                if let Some(s) = sample(&m, wo, rand3(3, k)) {
                    assert!(s.weight.cmple(kd).all(), "{alpha} {wo} {s:?}");
                    assert!(s.weight.cmpge(Vec3::ZERO).all());
                    // wi on the viewer's side.
                    assert!(s.wi.z * wo.z > 0.0);
                }
            }
        }
    }
}

#[test]
fn furnace_rough_glass_conserves_energy_without_eta_scale() {
    for ior in [1.5f32, 1.33, 0.7] {
        for wo in [
            Vec3::Z,
            dir(0.7, 0.3),
            dir(1.3, 0.0),
            -dir(0.4, 1.0),
            -dir(1.2, 2.0),
        ] {
            let mut last = f64::INFINITY;
            for alpha in [0.01f32, 0.1, 0.4, 1.0] {
                let m = Material::glass(ior, alpha);
                let e = mean_weight(&m, wo, 200 * 200, true);
                assert!(e <= 1.0 + 1e-6, "ior {ior} alpha {alpha} wo {wo}: {e}");
                assert!(
                    e <= last + 2e-3,
                    "ior {ior} alpha {alpha} wo {wo}: {e} > {last}"
                );
                if alpha <= 0.01 {
                    assert!(e > 0.995, "ior {ior} alpha {alpha} wo {wo}: {e}");
                }
                if alpha >= 0.4 {
                    // Quadrature of f_r cos + f_t cos · eta² (undoing the radiance scale).
                    let eta = if wo.z < 0.0 { 1.0 / ior } else { ior };
                    let q = integrate_sphere(2000, 256, &mut |wi| {
                        let v = eval(&m, wo, wi).value.x as f64;
                        if wi.z * wo.z < 0.0 {
                            v * (eta * eta) as f64
                        } else {
                            v
                        }
                    });
                    assert!(
                        (q - e).abs() < 0.01,
                        "ior {ior} alpha {alpha} wo {wo}: {e} vs {q}"
                    );
                }
                last = e;
            }
        }
    }
}

#[test]
fn furnace_smooth_glass_fresnel_split() {
    // Reflection frequency is F, and reflect + transmit·eta² = 1 on every sample.
    let m = Material::glass(1.5, 0.0);
    for wo in [Vec3::Z, dir(1.0, 0.0), -dir(0.5, 0.0)] {
        let eta = if wo.z < 0.0 { 1.0 / 1.5 } else { 1.5 };
        let (f, _) = fresnel(wo.z.abs(), eta);
        let n = 100_000;
        let mut reflected = 0;
        for k in 0..n {
            let s = sample(&m, wo, rand3(9, k)).unwrap();
            let back = s.wi.z * wo.z > 0.0;
            if back {
                reflected += 1;
                assert_eq!((s.weight.x, s.eta), (1.0, 1.0));
            } else {
                assert!(rel(s.weight.x * s.eta * s.eta, 1.0) < 1e-6);
                assert_eq!(s.eta, eta);
            }
        }
        let frac = reflected as f32 / n as f32;
        let sigma = (f * (1.0 - f) / n as f32).sqrt();
        assert!(
            (frac - f).abs() < 5.0 * sigma + 1e-6,
            "F {f}, frequency {frac}"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// reciprocity

#[test]
fn reflection_lobes_are_reciprocal() {
    let mats = [
        Material::lambert(Vec3::splat(0.7)),
        Material::conductor(Vec3::ONE, 0.05),
        Material::conductor(Vec3::ONE, 0.4),
        Material::conductor(Vec3::ONE, 1.0),
        Material::glass(1.5, 0.3),
        Material::glass(1.5, 0.8),
    ];
    for m in mats {
        for k in 0..500 {
            let u = rand3(21, k);
            let a = dir(1.5 * u[0], TAU * u[1]);
            let v = rand3(22, k);
            let b = dir(1.5 * v[0], TAU * v[1]);
            // f(a,b) = value(a,b)/cos b must equal f(b,a) = value(b,a)/cos a, on both faces.
            for s in [1.0f32, -1.0] {
                let (a, b) = (a * s, b * s);
                let fab = eval(&m, a, b).value.x / b.z.abs();
                let fba = eval(&m, b, a).value.x / a.z.abs();
                assert!(rel(fab, fba) < 2e-3, "{m:?} {a} {b}: {fab} vs {fba}");
            }
        }
    }
}

#[test]
fn rough_transmission_obeys_generalised_reciprocity() {
    // Radiance-mode BTDF: f(o→i)/η_o² = f(i→o)/η_i² (Veach 1997, §5.2).
    let ior = 1.5;
    let m = Material::glass(ior, 0.3);
    let mut nonzero = 0;
    for k in 0..2000 {
        let u = rand3(31, k);
        let o = dir(1.5 * u[0], TAU * u[1]);
        let v = rand3(32, k);
        let i = -dir(1.5 * v[0], TAU * v[1]);
        let f_oi = eval(&m, o, i).value.x / i.z.abs();
        let f_io = eval(&m, i, o).value.x / o.z.abs();
        // o outside (η_o = 1), i inside (η_i = ior). Near the critical angle (seen from inside)
        // 1 − F is steep in i·h, so f32 rounding of the dot products alone limits the agreement.
        let h = -(o + i * ior).normalize();
        let t = 1.0 - fresnel(o.dot(h).max(0.0), ior).0;
        if f_oi > 1e-6 {
            nonzero += 1;
            let tol = if t > 0.1 { 1e-3 } else { 0.1 };
            assert!(
                rel(f_oi, f_io / (ior * ior)) < tol,
                "{o} {i}: {f_oi} {f_io}"
            );
        } else {
            assert!(f_io < 1e-5);
        }
    }
    assert!(nonzero > 500);
}

// ---------------------------------------------------------------------------------------------
// Fresnel and glass edge cases

/// Transmittance from the transmission amplitudes (Born & Wolf): an independent check of `F`.
fn transmittance64(c: f64, eta: f64) -> f64 {
    let ct2 = 1.0 - (1.0 - c * c) / (eta * eta);
    if ct2 < 0.0 {
        return 0.0;
    }
    let ct = libm::sqrt(ct2);
    let ts = 2.0 * c / (c + eta * ct);
    let tp = 2.0 * c / (eta * c + ct);
    eta * ct / c * 0.5 * (ts * ts + tp * tp)
}

#[test]
fn fresnel_normal_incidence_and_energy() {
    for eta in [1.5f32, 1.33, 2.4, 1.0 / 1.5, 1.0] {
        let (f, ct) = fresnel(1.0, eta);
        let f0 = ((eta - 1.0) / (eta + 1.0)).powi(2);
        assert!((f - f0).abs() < 1e-6, "eta {eta}: {f} vs {f0}");
        assert_eq!(ct, 1.0);
        for k in 1..200 {
            let c = k as f32 / 200.0;
            let (f, ct) = fresnel(c, eta);
            let t = transmittance64(c as f64, eta as f64);
            assert!(
                (f as f64 + t - 1.0).abs() < 1e-5,
                "eta {eta} cos {c}: F {f} T {t}"
            );
            // Snell: η_o sinθ_o = η_i sinθ_t.
            if ct > 0.0 {
                let (so, st) = ((1.0 - c * c).sqrt(), (1.0 - ct * ct).sqrt());
                assert!((so - eta * st).abs() < 1e-4, "eta {eta} cos {c}");
            }
        }
    }
    // Grazing: total reflection, except index-matched.
    assert_eq!(fresnel(0.0, 1.5).0, 1.0);
    assert_eq!(fresnel(0.0, 1.0 / 1.5).0, 1.0);
    assert_eq!(fresnel(0.0, 1.0).0, 0.0);
}

#[test]
fn total_internal_reflection_around_the_critical_angle() {
    let ior = 1.5f32;
    let crit = math::asin(1.0 / ior);
    for (alpha, rough) in [(0.0f32, false), (1e-3, true)] {
        let m = Material::glass(ior, alpha);
        // Inside, just beyond the critical angle: everything reflects with weight 1.
        for d in [1e-3f32, 0.01, 0.3] {
            // A rough surface tilts microfacets by ~α, so TIR is certain only past ~10α.
            if rough && d < 10.0 * alpha {
                continue;
            }
            let wo = -dir(crit + d, 0.4);
            let (f, ct) = fresnel(wo.z.abs(), 1.0 / ior);
            if !rough {
                assert_eq!((f, ct), (1.0, 0.0), "delta {d}");
            }
            for k in 0..200 {
                let Some(s) = sample(&m, wo, rand3(41, k)) else {
                    assert!(rough);
                    continue;
                };
                assert!(s.wi.z < 0.0, "TIR must reflect, delta {d}");
                assert_eq!(s.eta, 1.0);
                if !rough {
                    assert_eq!(s.weight, Vec3::ONE);
                }
            }
        }
        // Just inside the critical angle: some light escapes, nearly tangentially.
        let wo = -dir(crit - 0.01, 0.4);
        let (f, ct) = fresnel(wo.z.abs(), 1.0 / ior);
        assert!(
            f < 1.0 && f > 0.3 && ct > 0.0 && ct < 0.2,
            "F {f} cos_t {ct}"
        );
        let s = sample(&m, wo, [0.5, 0.5, 0.999_99]).unwrap();
        assert!(s.wi.z > 0.0 && finite3(s.weight));
        assert!((s.wi.length() - 1.0).abs() < 1e-5);
        assert!(rel(s.eta, 1.0 / ior) < 1e-6);
        if !rough {
            // Radiance grows by ior² leaving the denser medium.
            assert!(rel(s.weight.x, ior * ior) < 1e-5);
        }
    }
}

#[test]
fn smooth_glass_refracts_by_snell() {
    let ior = 1.5f32;
    let m = Material::glass(ior, 0.0);
    for wo in [
        Vec3::Z,
        dir(0.5, 1.0),
        dir(1.4, -2.0),
        -dir(0.3, 0.5),
        -dir(0.7, 3.0),
    ] {
        let s = sample(&m, wo, [0.0, 0.0, 0.999_999]).unwrap();
        let (eta_o, eta_i) = if wo.z > 0.0 { (1.0, ior) } else { (ior, 1.0) };
        assert!(s.wi.z * wo.z < 0.0);
        assert!((s.wi.length() - 1.0).abs() < 1e-5);
        let so = Vec3::new(wo.x, wo.y, 0.0).length();
        let si = Vec3::new(s.wi.x, s.wi.y, 0.0).length();
        assert!((eta_o * so - eta_i * si).abs() < 1e-5);
        // Same plane of incidence, opposite tangential direction.
        assert!(Vec3::new(wo.x, wo.y, 0.0).dot(Vec3::new(s.wi.x, s.wi.y, 0.0)) <= 0.0);
        assert!(rel(s.weight.x, (eta_o / eta_i).powi(2)) < 1e-6);
        assert!(rel(s.eta, eta_i / eta_o) < 1e-6);
        // And the mirror direction for the reflected lobe.
        let r = sample(&m, wo, [0.0, 0.0, 0.0]).unwrap();
        assert_eq!(r.wi, Vec3::new(-wo.x, -wo.y, wo.z));
    }
}

#[test]
fn index_matched_glass_is_invisible() {
    for m in [
        Material::glass(1.0, 0.0),
        Material::glass(1.0, 0.3),
        Material::glass(1.0, 1e-3),
    ] {
        let mut wos = view_dirs();
        wos.push(Vec3::new(1.0, 0.0, 0.0));
        for wo in wos {
            for k in 0..64 {
                let s = sample(&m, wo, rand3(51, k)).unwrap();
                assert_eq!(s.wi, -wo, "{m:?}");
                assert_eq!(s.weight, Vec3::ONE);
                assert_eq!(s.eta, 1.0);
                assert!(s.delta);
            }
            assert_eq!(eval(&m, wo, -wo), BsdfEval::ZERO);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// basic forms, two-sidedness, robustness

#[test]
fn lambert_matches_closed_form() {
    let rho = Vec3::new(0.1, 0.5, 0.9);
    let m = Material::lambert(rho);
    let (wo, wi) = (dir(0.4, 0.1), dir(1.0, 2.5));
    let e = eval(&m, wo, wi);
    assert!(
        (e.value - rho * wi.z / core::f32::consts::PI)
            .abs()
            .max_element()
            < 1e-7
    );
    assert!(rel(e.pdf, wi.z / core::f32::consts::PI) < 1e-6);
    assert_eq!(eval(&m, wo, -wi), BsdfEval::ZERO);
}

#[test]
fn conductor_matches_closed_form() {
    // f cos = Kd D(h) G1(o) G1(i) / (4 cosθ_o), evaluated independently with the textbook forms.
    let alpha = 0.35f32;
    let kd = Vec3::new(0.8, 0.6, 0.4);
    let m = Material::conductor(kd, alpha);
    let (wo, wi) = (dir(0.6, 0.2), dir(0.9, 2.9));
    let h = (wo + wi).normalize();
    let a2 = alpha * alpha;
    let d = a2 / (core::f32::consts::PI * (h.z * h.z * (a2 - 1.0) + 1.0).powi(2));
    let g1 = |v: Vec3| {
        let t2 = (1.0 - v.z * v.z) / (v.z * v.z);
        2.0 / (1.0 + (1.0 + a2 * t2).sqrt())
    };
    let expect = kd * d * g1(wo) * g1(wi) / (4.0 * wo.z);
    let e = eval(&m, wo, wi);
    for c in 0..3 {
        assert!(
            rel(e.value[c], expect[c]) < 1e-4,
            "{} vs {}",
            e.value,
            expect
        );
    }
    let pdf_expect = d * g1(wo) / (4.0 * wo.z);
    assert!(rel(e.pdf, pdf_expect) < 1e-4);
}

#[test]
fn opaque_lobes_are_two_sided() {
    let flip = |v: Vec3| Vec3::new(v.x, v.y, -v.z);
    for m in [
        Material::lambert(Vec3::splat(0.6)),
        Material::conductor(Vec3::ONE, 0.3),
    ] {
        for k in 0..200 {
            let u = rand3(61, k);
            let wo = dir(1.5 * u[0], TAU * u[1]);
            let v = rand3(62, k);
            let wi = dir(1.5 * v[0], TAU * v[1]);
            let front = eval(&m, wo, wi);
            assert_eq!(front, eval(&m, flip(wo), flip(wi)));
            assert_eq!(eval(&m, wo, flip(wi)), BsdfEval::ZERO);
            assert_eq!(eval(&m, flip(wo), wi), BsdfEval::ZERO);
            if let Some(s) = sample(&m, flip(wo), u) {
                assert!(s.wi.z < 0.0);
            }
        }
    }
    let mirror = Material::mirror(Vec3::splat(0.9));
    let wo = -dir(0.3, 1.0);
    let s = sample(&mirror, wo, [0.0; 3]).unwrap();
    assert_eq!(s.wi, Vec3::new(-wo.x, -wo.y, wo.z));
    assert_eq!(s.weight, Vec3::splat(0.9));
}

#[test]
fn no_nan_or_inf_anywhere() {
    let mut mats = non_delta_materials();
    mats.push(("mirror", Material::mirror(Vec3::ONE)));
    mats.push(("glass", Material::glass(1.5, 0.0)));
    mats.push(("glass 0.7", Material::glass(0.7, 0.0)));
    mats.push((
        "conductor a=1e-3 exact",
        Material::conductor(Vec3::ONE, 1e-3),
    ));
    let mut wos = view_dirs();
    wos.extend([
        Vec3::X,
        Vec3::new(0.0, 1.0, 0.0),
        -Vec3::Z,
        Vec3::new(1.0, 0.0, 1e-7).normalize(),
        Vec3::new(1.0, 0.0, -1e-7).normalize(),
        Vec3::new(1e-7, 0.0, 1.0).normalize(),
    ]);
    let mut us: Vec<[f32; 3]> = (0..500).map(|k| rand3(71, k)).collect();
    let one = 1.0 - f32::EPSILON / 2.0;
    for a in [0.0, 0.5, one] {
        for b in [0.0, 0.25, one] {
            for c in [0.0, one] {
                us.push([a, b, c]);
            }
        }
    }
    for (name, m) in &mats {
        for &wo in &wos {
            for &u in &us {
                if let Some(s) = sample(m, wo, u) {
                    assert!(
                        finite3(s.weight) && finite3(s.wi),
                        "{name} {wo} {u:?} {s:?}"
                    );
                    assert!(s.pdf.is_finite() && s.pdf > 0.0, "{name} {wo} {u:?} {s:?}");
                    assert!(s.weight.cmpge(Vec3::ZERO).all(), "{name} {wo} {u:?} {s:?}");
                    assert!(s.eta.is_finite() && s.eta > 0.0);
                    assert!(
                        (s.wi.length() - 1.0).abs() < 1e-4,
                        "{name} {wo} {u:?} {s:?}"
                    );
                    // Weights are bounded: ≤ 1 for reflection, ≤ 1/eta² for refraction.
                    let bound = (1.0 / (s.eta * s.eta)).max(1.0) * (1.0 + 1e-6);
                    assert!(s.weight.max_element() <= bound, "{name} {wo} {u:?} {s:?}");
                    let e = eval(m, wo, s.wi);
                    assert!(finite3(e.value) && e.pdf.is_finite() && e.pdf >= 0.0);
                }
                let wi = dir(6.0 * u[0], TAU * u[1]);
                let e = eval(m, wo, wi);
                assert!(
                    finite3(e.value) && e.pdf.is_finite(),
                    "{name} {wo} {wi} {e:?}"
                );
                assert!(e.pdf >= 0.0 && e.value.cmpge(Vec3::ZERO).all());
            }
        }
    }
}
