//! A thin gap between two parallel surfaces: the built-in scene's (cornell-teapot's) emitter is a
//! quad 1 cm below the ceiling, and at 512×384 one row of pixels looks into the gap between
//! them, where the ceiling sees almost only the back of the emitter: its irradiance is ≈ 1/15 of
//! the open ceiling's 5 mm away, and it falls over the last 2 cm before the gap (its rim).
//!
//! The cache used to fill that row from the records of the open ceiling and of the emitter's
//! underside (the old one-sided "in front" test let a layer 1 cm away through, so the row was
//! covered and the coverage pass put no record there; and coverage records were not clamped):
//! the cached irradiance there was up to 17× too bright (RMS relative error 7.0 over the gap
//! and its rim, 203 pixels), 57 % of the whole image's relMSE at 256 spp. Now (the plane test,
//! and coverage records clamped with the rest) it is within 0.11 RMS, the worst pixel 1.6×, and
//! 30 of the 203 lookups miss and are path traced.

use candela_core::accel::KdParams;
use candela_core::device::Device;
use candela_core::driver::{self, RenderMode, RenderSettings};
use candela_core::irradiance::{
    build_record, CachePoint, GBufferTexel, GatherSample, Stratification,
};
use candela_core::scene::lights::luminance;
use candela_core::scene::PreparedScene;
use candela_core::Vec3;
use candela_cpu::CpuDevice;
use candela_tests::harness::begin_frame;

/// The built-in emitter's footprint in x and z (from the scene's OBJ, McGuire's Cornell box: the
/// emitter at y = 1.98, the ceiling at 1.99), grown by the 2-cm rim outside the gap where the
/// ceiling's irradiance falls toward the gap's.
const GAP_AND_RIM_X: (f32, f32) = (-0.24 - RIM, 0.23 + RIM);
const GAP_AND_RIM_Z: (f32, f32) = (-0.22 - RIM, 0.16 + RIM);
const RIM: f32 = 0.02;
/// Between the emitter and the ceiling: a texel above it is on the ceiling.
const BETWEEN_LIGHT_AND_CEILING: f32 = 1.985;

/// Irradiance at a G-buffer texel from a 32 × 64-ray gather, twice (4096 paths).
fn gathered(dev: &mut CpuDevice, t: &GBufferTexel, x: u32, y: u32, w: u32) -> Vec3 {
    let strat = Stratification::new(32, 64).unwrap();
    let mut e = Vec3::ZERO;
    for k in 0..2u32 {
        let pt = CachePoint::from_texel(t, x, y, w, 0).with_gather_stream(7000 + k);
        let mut out = vec![GatherSample::new(Vec3::ZERO, 0.0); strat.rays() as usize];
        dev.gather(&[pt], &strat, &mut out).unwrap();
        e += build_record(&pt, &strat, &out, 0.0, f32::INFINITY).e() * 0.5;
    }
    e
}

#[test]
fn cached_irradiance_in_a_thin_gap_is_the_gaps_own() {
    let loaded = candela_io::builtin_scene();
    let scene = PreparedScene::new(&loaded.scene, &KdParams::default()).unwrap();
    let settings = RenderSettings {
        width: 512,
        height: 384,
        mode: RenderMode::Hybrid,
        ..RenderSettings::default()
    };
    let (w, h) = (settings.width, settings.height);
    let mut dev = CpuDevice::new(0);
    dev.load_scene(&scene).unwrap();
    begin_frame(&mut dev, &scene, &settings);
    let (cache, report) = driver::build_cache(&mut dev, &scene, w, h, 1, &settings.cache).unwrap();
    let mut gbuf = vec![GBufferTexel::MISS; (w * h) as usize];
    dev.gbuffer(&mut gbuf).unwrap();

    let (mut gap, mut hits, mut sum_sq, mut worst) = (0, 0, 0.0f64, 0.0f64);
    for y in 0..h {
        for x in 0..w {
            let t = gbuf[(y * w + x) as usize];
            let p = t.p();
            let on_ceiling_at_gap = t.valid()
                && p.y > BETWEEN_LIGHT_AND_CEILING
                && (GAP_AND_RIM_X.0..GAP_AND_RIM_X.1).contains(&p.x)
                && (GAP_AND_RIM_Z.0..GAP_AND_RIM_Z.1).contains(&p.z);
            if !on_ceiling_at_gap {
                continue;
            }
            gap += 1;
            let truth = luminance(gathered(&mut dev, &t, x, y, w)) as f64;
            if let Some(e) = cache.lookup(p, t.n()) {
                let rel = luminance(e) as f64 / truth - 1.0;
                hits += 1;
                sum_sq += rel * rel;
                worst = worst.max(rel.abs());
            }
        }
    }
    let rms = (sum_sq / hits.max(1) as f64).sqrt();
    eprintln!(
        "{gap} pixels in the gap or its rim, {hits} cache hits: RMS relative error {rms:.3}, worst {worst:.2} ({} records)",
        report.points
    );
    assert!(gap >= 150, "only {gap} pixels see the gap or its rim");
    assert!(
        hits * 2 >= gap,
        "most lookups in the gap miss ({hits} of {gap})"
    );
    assert!(
        rms < 0.35,
        "cached irradiance in the gap: RMS relative error {rms:.3}"
    );
    assert!(
        worst < 2.0,
        "cached irradiance in the gap: worst relative error {worst:.2}"
    );
}
