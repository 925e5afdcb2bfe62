//! Error-driven gather refinement (`irradiance::refine`, the cache phase's extra rounds) on the
//! CPU backend and the built-in scene:
//!
//! * the stratified error estimate of one 128-ray gather predicts that gather's actual error
//!   against a 4096-ray gather of the same point (RMS over the points, within a factor of 2);
//! * merging `k` independent rounds cuts the actual error about as `1/√k`;
//! * the cache phase gathers again exactly where its tolerance asks, and not at all when
//!   refinement is off.

use candela_core::device::Device;
use candela_core::driver::{build_cache, RenderMode, RenderSettings};
use candela_core::irradiance::{
    place_points, relative_standard_error, CachePoint, CacheRecord, GBufferTexel, GatherSample,
    PlacementParams, RefineParams, RoundMerge, Stratification,
};
use candela_core::scene::lights::luminance;
use candela_core::scene::PreparedScene;
use candela_cpu::CpuDevice;
use candela_tests::harness::begin_frame;

const W: u32 = 64;
const H: u32 = 48;

fn settings(refine: RefineParams) -> RenderSettings {
    let mut s = RenderSettings {
        width: W,
        height: H,
        seed: 3,
        mode: RenderMode::Hybrid,
        ..RenderSettings::default()
    };
    s.cache.refine = refine;
    s
}

fn scene() -> PreparedScene {
    let loaded = candela_io::builtin_scene();
    PreparedScene::new(&loaded.scene, &Default::default()).expect("built-in scene")
}

fn begin(dev: &mut CpuDevice, scene: &PreparedScene, s: &RenderSettings) {
    dev.load_scene(scene).unwrap();
    begin_frame(dev, scene, s);
}

/// Luminance of `E = π · mean L` of one gather.
fn e_lum(g: &[GatherSample]) -> f64 {
    std::f64::consts::PI * g.iter().map(|s| luminance(s.l()) as f64).sum::<f64>() / g.len() as f64
}

/// `rounds` independent 128-ray gathers of each point, by point.
fn gathers(
    dev: &mut CpuDevice,
    points: &[CachePoint],
    strat: &Stratification,
    rounds: u32,
    stream0: u32,
) -> Vec<Vec<Vec<GatherSample>>> {
    let per = strat.rays() as usize;
    let mut out = vec![Vec::new(); points.len()];
    for r in 0..rounds {
        let pts: Vec<_> = points
            .iter()
            .enumerate()
            .map(|(i, p)| p.with_gather_stream(stream0 + (i as u32) * 64 + r))
            .collect();
        let mut s = vec![GatherSample::default(); pts.len() * per];
        dev.gather(&pts, strat, &mut s).unwrap();
        for (i, g) in s.chunks_exact(per).enumerate() {
            out[i].push(g.to_vec());
        }
    }
    out
}

#[test]
fn stratified_estimate_predicts_the_gather_error_and_rounds_reduce_it() {
    let scene = scene();
    let s = settings(RefineParams::OFF);
    let mut dev = CpuDevice::new(0);
    begin(&mut dev, &scene, &s);
    let mut gbuf = vec![GBufferTexel::MISS; (W * H) as usize];
    dev.gbuffer(&mut gbuf).unwrap();
    let points: Vec<_> = place_points(&gbuf, W, H, &PlacementParams::default(), 1)
        .into_iter()
        .step_by(4)
        .take(40)
        .collect();
    assert!(points.len() >= 20, "{} points", points.len());
    let strat = Stratification::new(8, 16).unwrap();
    // Truth: 32 rounds (4096 rays) per point, from streams no test round uses.
    let truth: Vec<f64> = gathers(&mut dev, &points, &strat, 32, 1 << 16)
        .iter()
        .map(|rounds| {
            let refs: Vec<&[GatherSample]> = rounds.iter().map(|g| g.as_slice()).collect();
            let mut m = RoundMerge::new(refs[0]);
            for g in &refs[1..] {
                m.add(g);
            }
            e_lum(&m.finish())
        })
        .collect();
    let test = gathers(&mut dev, &points, &strat, 4, 0);
    let (mut pred2, mut act1, mut act4) = (0.0f64, 0.0f64, 0.0f64);
    for (rounds, &t) in test.iter().zip(&truth) {
        assert!(t > 0.0);
        let one = &rounds[0];
        let se = relative_standard_error(one, &strat) as f64;
        pred2 += se * se;
        act1 += ((e_lum(one) - t) / t).powi(2);
        let mut m = RoundMerge::new(&rounds[0]);
        for g in &rounds[1..] {
            m.add(g);
        }
        assert_eq!(m.rounds(), 4);
        act4 += ((e_lum(&m.finish()) - t) / t).powi(2);
    }
    let n = points.len() as f64;
    let (pred, a1, a4) = ((pred2 / n).sqrt(), (act1 / n).sqrt(), (act4 / n).sqrt());
    eprintln!(
        "{} points: predicted RMS relative error {pred:.4}, actual {a1:.4} (1 round), {a4:.4} (4 rounds)",
        points.len()
    );
    // The truth has its own error (1/√32 of a round's), small against these.
    assert!(
        pred > 0.5 * a1 && pred < 2.0 * a1,
        "estimate {pred} vs actual {a1}"
    );
    // 1/√4 = 0.5 in expectation; 40 points leave some spread.
    assert!(a4 < 0.7 * a1 && a4 > 0.3 * a1, "4 rounds: {a4} vs {a1}");
}

#[test]
fn cache_phase_gathers_again_only_where_the_tolerance_asks() {
    let scene = scene();
    let build = |refine: RefineParams| {
        let s = settings(refine);
        let mut dev = CpuDevice::new(0);
        begin(&mut dev, &scene, &s);
        build_cache(&mut dev, &scene, W, H, s.seed, &s.cache)
            .unwrap()
            .1
    };
    let off = build(RefineParams::OFF);
    assert_eq!(off.refined_points, 0);
    assert_eq!(off.gather_rays, off.points as u64 * 128, "off: one round");
    let strict = build(RefineParams {
        tolerance: 0.005,
        max_rounds: 3,
    });
    let loose = build(RefineParams {
        tolerance: 0.5,
        max_rounds: 3,
    });
    eprintln!(
        "off {} points; strict {} points, {} refined, {} rays; loose {} refined",
        off.points, strict.points, strict.refined_points, strict.gather_rays, loose.refined_points
    );
    assert!(strict.refined_points * 2 > strict.points, "{strict:?}");
    // At most 3 rounds per point, plus the direct-light probes (8 rays per point at most).
    assert!(strict.gather_rays <= strict.points as u64 * (3 * 128 + 8));
    assert!(strict.gather_rays > off.gather_rays);
    assert!(loose.refined_points * 10 < loose.points, "{loose:?}");
}

/// Gather paths sample `GATHER_SHADOW_RAYS` lights per vertex whatever the frame's
/// `shadow_rays` (the camera paths' count): the same points give the same samples and the same
/// ray count with 1 and 4 shadow rays per camera vertex.
#[test]
fn gather_paths_ignore_the_frames_shadow_ray_count() {
    let scene = scene();
    let run = |shadow_rays: u32| {
        let s = RenderSettings {
            shadow_rays,
            ..settings(RefineParams::OFF)
        };
        let mut dev = CpuDevice::new(0);
        begin(&mut dev, &scene, &s);
        let mut gbuf = vec![GBufferTexel::MISS; (W * H) as usize];
        dev.gbuffer(&mut gbuf).unwrap();
        let points: Vec<_> = place_points(&gbuf, W, H, &PlacementParams::default(), 1)
            .into_iter()
            .step_by(7)
            .collect();
        let strat = Stratification::new(8, 16).unwrap();
        let before = dev.counters().unwrap().rays;
        let mut out = vec![GatherSample::default(); points.len() * 128];
        dev.gather(&points, &strat, &mut out).unwrap();
        (out, dev.counters().unwrap().rays - before)
    };
    let (one, rays_one) = run(1);
    let (four, rays_four) = run(4);
    assert!(
        one.iter().any(|g| g.l().max_element() > 0.0),
        "no light gathered"
    );
    assert!(
        one == four,
        "gather samples depend on the frame's shadow rays"
    );
    assert_eq!(rays_one, rays_four);
}

/// A host lending threads to the cache phase's host-side steps (records, neighbour clamping,
/// lookup structures, coverage passes) gets the same cache, record for record, as a serial one.
#[test]
fn cache_phase_host_threads_change_nothing() {
    use candela_core::driver::{build_cache_timed, Host, SilentHost};
    use candela_cpu::ThreadJoin;
    use candela_tests::harness::ThreadedHost;
    let scene = scene();
    let s = settings(RefineParams::default());
    let build = |host: &dyn Host| {
        let mut dev = CpuDevice::new(2);
        begin(&mut dev, &scene, &s);
        build_cache_timed(&mut dev, &scene, W, H, s.seed, &s.cache, host).unwrap()
    };
    let (serial, serial_report) = build(&SilentHost);
    let (threaded, threaded_report) = build(&ThreadedHost(ThreadJoin::new(4)));
    assert!(serial_report.coverage_points > 0, "{serial_report:?}");
    assert_eq!(serial_report, threaded_report);
    assert_eq!(serial.records, threaded.records);
}

/// Coverage passes (`CacheSettings::coverage_passes`, `--coverage-passes`): each pass keeps the
/// records before it (their radii at most shrunk, by neighbour clamping with the new ones) and
/// adds records, and leaves fewer G-buffer texels uncovered (`Σw < w_min`); with none, the cache
/// is the first pass's alone.
#[test]
fn coverage_passes_add_records_where_pixels_are_uncovered() {
    let scene = scene();
    let build = |passes: u32| {
        let mut s = settings(RefineParams::OFF);
        s.cache.coverage_passes = passes;
        let mut dev = CpuDevice::new(0);
        begin(&mut dev, &scene, &s);
        let mut gbuf = vec![GBufferTexel::MISS; (W * H) as usize];
        dev.gbuffer(&mut gbuf).unwrap();
        let (cache, report) = build_cache(&mut dev, &scene, W, H, s.seed, &s.cache).unwrap();
        let uncovered = gbuf
            .iter()
            .filter(|t| t.valid() && cache.coverage(t.p(), t.n()) < cache.params.w_min)
            .count();
        (cache, report, uncovered)
    };
    let runs: Vec<_> = (0..=2).map(build).collect();
    for (p, (_, r, u)) in runs.iter().enumerate() {
        eprintln!(
            "{p} coverage passes: {} records ({} from coverage), {u} texels uncovered",
            r.points, r.coverage_points
        );
    }
    let (c0, r0, u0) = &runs[0];
    assert_eq!(r0.coverage_points, 0);
    assert!(
        *u0 > 0,
        "the first pass alone covers everything: nothing to test"
    );
    for k in 1..=2 {
        let (prev, rp, up) = &runs[k - 1];
        let (cur, rc, uc) = &runs[k];
        assert!(rc.points >= rp.points && rc.coverage_points >= rp.coverage_points);
        for (i, (a, b)) in cur.records.iter().zip(&prev.records).enumerate() {
            let unclamped = |r: &CacheRecord| CacheRecord {
                position: [r.position[0], r.position[1], r.position[2], 0.0],
                ..*r
            };
            assert_eq!(unclamped(a), unclamped(b), "pass {k}, record {i}");
            assert!(a.radius() <= b.radius(), "pass {k}, record {i} grew");
        }
        assert!(uc <= up, "pass {k}: {uc} uncovered texels, {up} before");
    }
    assert!(runs[1].1.coverage_points > 0 && runs[1].2 < *u0);
    assert_eq!(c0.records.len(), r0.points);
}
