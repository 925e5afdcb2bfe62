//! The predicted coverage pass (`CacheSettings::coverage_probe`, `--coverage-probe`) on the CPU
//! backend, built-in scene:
//! - a first-hit probe gives each point the smallest elevated first-round distance its gathered
//!   record is built from, bit for bit, whether the device traces only the first hits (the CPU
//!   backend) or whole gather paths (the trait's default);
//! - the cache phase with the probe places exactly the records of the one without it (the same
//!   coverage points) where the gradient limit is off, in one gather instead of two;
//! - with it on (the default), the few radii it cuts below their prediction leave few holes;
//! - radii that come out below their prediction are counted.

use std::cell::Cell;
use std::rc::Rc;

use candela_core::accel::KdParams;
use candela_core::device::{host_gather_min_hits, CallWatcher, Device, Watched, WatchedCall};
use candela_core::driver::{
    build_cache, build_cache_staged, CacheReport, CacheSettings, CoverageProbe, RefineSchedule,
    RenderMode, RenderSettings, SilentHost,
};
use candela_core::irradiance::{
    clamp_neighbours, place_points, probe_radius, CacheRecord, FirstRound, GBufferTexel,
    GatherRounds, HashGrid, IrradianceCache, PlacementParams, RecordParams, RefineParams,
    Stratification,
};
use candela_core::parallel::Serial;
use candela_core::scene::PreparedScene;
use candela_cpu::CpuDevice;
use candela_tests::harness::begin_frame;

const W: u32 = 96;
const H: u32 = 72;

fn builtin() -> PreparedScene {
    let loaded = candela_io::builtin_scene();
    PreparedScene::new(&loaded.scene, &KdParams::default()).unwrap()
}

fn settings(probe: CoverageProbe) -> RenderSettings {
    RenderSettings {
        width: W,
        height: H,
        seed: 3,
        mode: RenderMode::Hybrid,
        shadow_rays: 4,
        cache: CacheSettings {
            coverage_probe: probe,
            ..CacheSettings::default()
        },
        ..RenderSettings::default()
    }
}

/// Counts the cache phase's gathers, probes and coverage tests.
#[derive(Default)]
struct Calls {
    gathers: Rc<Cell<u32>>,
    probes: Rc<Cell<u32>>,
    coverage_tests: Rc<Cell<u32>>,
}

impl CallWatcher for Calls {
    fn before(&mut self, call: WatchedCall, _items: usize) {
        let c = match call {
            WatchedCall::Gather => &self.gathers,
            WatchedCall::GatherProbe => &self.probes,
            WatchedCall::UncoveredTexels => &self.coverage_tests,
            _ => return,
        };
        c.set(c.get() + 1);
    }
}

/// The cache phase of `s` on a watched CPU device, as a render runs it (`build_cache_staged`:
/// the balanced refinement waits for the film, so each record has its first round alone) or,
/// with `upfront`, refined in the phase (`build_cache`): the cache, its report, and the gather,
/// probe and coverage-test calls.
fn cache_phase(
    scene: &PreparedScene,
    s: &RenderSettings,
    upfront: bool,
) -> (IrradianceCache, CacheReport, [u32; 3]) {
    let calls = Calls::default();
    let (g, p, c) = (
        calls.gathers.clone(),
        calls.probes.clone(),
        calls.coverage_tests.clone(),
    );
    let mut dev = Watched {
        inner: CpuDevice::new(0),
        watcher: calls,
    };
    dev.load_scene(scene).unwrap();
    begin_frame(&mut dev, scene, s);
    let (cache, report) = if upfront {
        build_cache(&mut dev, scene, W, H, s.seed, &s.cache).unwrap()
    } else {
        let (cache, report, _) =
            build_cache_staged(&mut dev, scene, W, H, s.seed, &s.cache, &SilentHost).unwrap();
        (cache, report)
    };
    (cache, report, [g.get(), p.get(), c.get()])
}

#[test]
fn the_probe_gives_the_distances_the_gathered_records_use() {
    let scene = builtin();
    let s = settings(CoverageProbe::On);
    let mut dev = CpuDevice::new(0);
    dev.load_scene(&scene).unwrap();
    begin_frame(&mut dev, &scene, &s);
    let mut gbuf = vec![GBufferTexel::MISS; (W * H) as usize];
    dev.gbuffer(&mut gbuf).unwrap();
    let points: Vec<_> = place_points(&gbuf, W, H, &PlacementParams::default(), s.seed)
        .iter()
        .enumerate()
        .map(|(i, p)| p.with_gather_stream(8 * i as u32))
        .collect();
    assert!(points.len() > 100, "{} points", points.len());
    let strat = Stratification::new(8, 16).unwrap();
    // Without the gradient limit a record's radius is the probe's prediction exactly.
    let rp = RecordParams {
        gradient_limit: false,
        ..RecordParams::default()
    };
    let mut probe = vec![0.0f32; points.len()];
    dev.gather_min_hits(&points, 0, &strat, &rp, &mut probe)
        .unwrap();
    let mut whole = vec![0.0f32; points.len()];
    host_gather_min_hits(&mut dev, &points, 0, &strat, &rp, &mut whole).unwrap();
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(&probe),
        bits(&whole),
        "first hits alone against whole gather paths"
    );
    // The tail of the list probed on its own, at its index in the call, gives the same hits,
    // through either path.
    let k = points.len() / 3;
    let mut tail = vec![0.0f32; points.len() - k];
    dev.gather_min_hits(&points[k..], k as u32, &strat, &rp, &mut tail)
        .unwrap();
    assert_eq!(bits(&tail), bits(&probe[k..]), "first_index");
    host_gather_min_hits(&mut dev, &points[k..], k as u32, &strat, &rp, &mut tail).unwrap();
    assert_eq!(bits(&tail), bits(&probe[k..]), "first_index, whole paths");
    // The gathered records (merged on the host, as the cache phase merges them).
    let mut merged = GatherRounds::new(&Serial);
    dev.gather_begin(&points, &strat, &mut merged, &mut Vec::<FirstRound>::new())
        .unwrap();
    let mut records = vec![CacheRecord::default(); points.len()];
    dev.gather_end(&rp, &mut merged, &mut records).unwrap();
    let mut hits = 0;
    for ((p, rec), &m) in points.iter().zip(&records).zip(&probe) {
        assert_eq!(rec.rot_grad[2][3].to_bits(), m.to_bits(), "r_min_hit");
        assert_eq!(
            rec.radius().to_bits(),
            probe_radius(p, m, &rp).unwrap().to_bits()
        );
        hits += m.is_finite() as usize;
    }
    assert!(
        hits * 2 > points.len(),
        "{hits} of {} points hit",
        points.len()
    );
    // With the gradient limit a record's radius never exceeds the prediction.
    let rp = RecordParams::default();
    let mut merged = GatherRounds::new(&Serial);
    dev.gather_begin(&points, &strat, &mut merged, &mut Vec::<FirstRound>::new())
        .unwrap();
    dev.gather_end(&rp, &mut merged, &mut records).unwrap();
    for ((p, rec), &m) in points.iter().zip(&records).zip(&probe) {
        assert!(rec.radius() <= probe_radius(p, m, &rp).unwrap());
    }
}

#[test]
fn the_predicted_coverage_pass_places_the_same_records_in_one_gather() {
    let scene = builtin();
    // Without the gradient limit every radius is predicted exactly.
    let exact = |probe| {
        let mut s = settings(probe);
        s.cache.record.gradient_limit = false;
        s
    };
    let (off, off_report, off_calls) = cache_phase(&scene, &exact(CoverageProbe::Off), false);
    let (on, on_report, on_calls) = cache_phase(&scene, &exact(CoverageProbe::On), false);
    eprintln!("off: {off_report:?} {off_calls:?}\non: {on_report:?} {on_calls:?}");
    // The CPU backend's gathers are not latency-bound: `Auto` does not probe there.
    let (_, auto_report, auto_calls) = cache_phase(&scene, &exact(CoverageProbe::Auto), false);
    assert_eq!(auto_calls, off_calls);
    assert_eq!(auto_report.points, off_report.points);

    assert!(
        off_report.coverage_points > 0,
        "no coverage pass to predict"
    );
    assert_eq!(on_report.probe_shrunk, 0);
    assert_eq!(on_report.points, off_report.points);
    assert_eq!(on_report.coverage_points, off_report.coverage_points);
    // The same points (the records' positions), in the same order: placement, then coverage.
    let pos = |c: &IrradianceCache| c.records.iter().map(|r| r.p()).collect::<Vec<_>>();
    assert_eq!(pos(&on), pos(&off));
    // The placement's records are the same records bit for bit (before clamping, which the
    // coverage records' other random numbers can move: their index in the gather call differs).
    let n1 = off_report.points - off_report.coverage_points;
    let unclamped = |c: &IrradianceCache| {
        c.records[..n1]
            .iter()
            .map(|r| (r.e(), r.normal[3]))
            .collect::<Vec<_>>()
    };
    assert_eq!(unclamped(&on), unclamped(&off));
    // With every radius predicted, the clamping and the grid were built beside the gather: they
    // are the ones the gathered records give.
    assert!(on_report.clamped_beside && !off_report.clamped_beside);
    let mut records = on.records.clone();
    for r in &mut records {
        // The radius before neighbour clamping, as build_record_in clamped it.
        r.position[3] = r.normal[3].clamp(r.r_lo(), r.r_hi().max(r.r_lo()));
    }
    clamp_neighbours(&mut records);
    let radii = |c: &[CacheRecord]| c.iter().map(|r| r.radius().to_bits()).collect::<Vec<_>>();
    assert_eq!(radii(&records), radii(&on.records));
    let grid = HashGrid::build(&records, on.params.kappa);
    assert_eq!(grid.cells, on.grid.cells);
    assert_eq!(grid.refs, on.grid.refs);
    assert_eq!(grid.header, on.grid.header);
    // One gather and two probes (the placement's, then the pass's own points) instead of two
    // gathers; one coverage test either way.
    assert_eq!(off_calls, [2, 0, 1]);
    assert_eq!(on_calls, [1, 2, 1]);
    assert_eq!(
        on_report.gather_rays,
        off_report.gather_rays + (off_report.points as u64) * 128,
        "the probes trace every point's first round once more, first hits only"
    );
    // Counted apart, so that a refinement does not take them for a round's cost.
    assert_eq!(on_report.probe_rays, (off_report.points as u64) * 128);
    assert_eq!(off_report.probe_rays, 0);
}

/// Texels of `s`'s G-buffer that `cache` leaves uncovered.
fn uncovered(scene: &PreparedScene, s: &RenderSettings, cache: &IrradianceCache) -> usize {
    let mut dev = CpuDevice::new(0);
    dev.load_scene(scene).unwrap();
    begin_frame(&mut dev, scene, s);
    let mut gbuf = vec![GBufferTexel::MISS; (W * H) as usize];
    dev.gbuffer(&mut gbuf).unwrap();
    cache
        .uncovered_mask(&gbuf)
        .iter()
        .map(|w| w.count_ones() as usize)
        .sum()
}

#[test]
fn with_the_gradient_limit_the_prediction_leaves_few_holes() {
    let scene = builtin();
    let s_off = settings(CoverageProbe::Off);
    let s_on = settings(CoverageProbe::On);
    let (off, off_report, _) = cache_phase(&scene, &s_off, false);
    let (on, on_report, calls) = cache_phase(&scene, &s_on, false);
    let (holes_off, holes_on) = (
        uncovered(&scene, &s_off, &off),
        uncovered(&scene, &s_on, &on),
    );
    eprintln!(
        "records off {} on {} ({} radii below the prediction); uncovered texels off {holes_off} \
         on {holes_on} of {}",
        off_report.points,
        on_report.points,
        on_report.probe_shrunk,
        W * H
    );
    assert_eq!(calls, [1, 2, 1]);
    // A radius below its prediction sends the clamping after the gather.
    assert!(on_report.probe_shrunk == 0 || !on_report.clamped_beside);
    // Here the gradient limit cuts a few radii: their holes are left to the lookups' fallback.
    assert!(on_report.probe_shrunk * 50 < on_report.points);
    assert!(on_report.points.abs_diff(off_report.points) * 50 < off_report.points);
    assert!(
        holes_on <= holes_off + (W * H) as usize / 200,
        "{holes_on} uncovered texels against {holes_off}"
    );
}

#[test]
fn radii_below_the_prediction_are_counted() {
    let scene = builtin();
    // Merged rounds of upfront refinement give some records other (smaller) radii than their
    // first round's.
    let mut s = settings(CoverageProbe::On);
    s.cache.refine_schedule = RefineSchedule::Upfront;
    s.cache.refine = RefineParams {
        tolerance: 0.005,
        max_rounds: 4,
    };
    let (_, report, calls) = cache_phase(&scene, &s, true);
    eprintln!("{report:?} {calls:?}");
    assert!(report.refined_points > 0, "nothing refined");
    assert!(report.probe_shrunk > 0, "no radius shrank");
    // The two probes and the one coverage test; no pass on the gathered records.
    assert_eq!(calls[1..], [2, 1]);
}
