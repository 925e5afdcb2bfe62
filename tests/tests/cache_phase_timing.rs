//! The hybrid cache phase's step times (`CacheReport`'s `*_s`, carried into `RenderStats` as
//! `cache_*_s`): measured with the host's clock, never negative, each charged to its own step
//! (their sum is at most `cache_s`), handed to `Host::on_cache` once, and 0 in pt mode.
//!
//! The clock is fake and shared by the host and a watcher of the CPU device's calls: every reading
//! advances it by one tick (1 µs), so each timed step lasts at least a tick, and the device's
//! G-buffer, gather, upload and record-building (`gather_end`) calls advance it by 1 s, 10 s per
//! call, 100 s and 1000 s per call. A step timed
//! over the wrong interval (a gather counted as record building, say) shows up as seconds where
//! only ticks belong.

use std::cell::Cell;
use std::rc::Rc;

use candela_core::accel::KdParams;

use candela_core::device::{CallWatcher, Device, Watched, WatchedCall};
use candela_core::driver::{self, CacheReport, Host, RenderMode, RenderSettings, RenderStats};
use candela_core::scene::PreparedScene;
use candela_cpu::CpuDevice;

const TICK: f64 = 1e-6;
const GBUFFER: f64 = 1.0;
const GATHER: f64 = 10.0;
const UPLOAD: f64 = 100.0;
const RECORDS: f64 = 1000.0;

/// A host reading the shared clock (one tick per reading), and a record of `on_cache` calls.
struct FakeClockHost {
    clock: Rc<Cell<f64>>,
    cache_reports: Vec<(CacheReport, f64)>,
}

impl Host for FakeClockHost {
    fn now(&self) -> f64 {
        let t = self.clock.get() + TICK;
        self.clock.set(t);
        t
    }
    fn on_cache(&mut self, report: &CacheReport, cache_s: f64) {
        self.cache_reports.push((*report, cache_s));
    }
}

/// Advances the shared clock in the CPU device's cache-phase calls (wrapped in [`Watched`]).
struct SlowCache {
    clock: Rc<Cell<f64>>,
    gathers: u32,
    record_calls: u32,
}

impl CallWatcher for SlowCache {
    fn before(&mut self, call: WatchedCall, _items: usize) {
        let s = match call {
            WatchedCall::GBuffer => GBUFFER,
            WatchedCall::Gather => {
                self.gathers += 1;
                GATHER
            }
            WatchedCall::GatherRecords => {
                self.record_calls += 1;
                RECORDS
            }
            WatchedCall::UploadCache => UPLOAD,
            // Tracing and the passes' calls take no time on this clock.
            _ => 0.0,
        };
        self.clock.set(self.clock.get() + s);
    }
}

/// A 48×32, 2 spp render of the built-in scene; the stats, the host and the gather calls.
fn render(mode: RenderMode) -> (RenderStats, FakeClockHost, (u32, u32)) {
    let loaded = candela_io::builtin_scene();
    let scene = PreparedScene::new(&loaded.scene, &KdParams::default()).unwrap();
    let clock = Rc::new(Cell::new(0.0));
    let mut dev = Watched {
        inner: CpuDevice::new(2),
        watcher: SlowCache {
            clock: clock.clone(),
            gathers: 0,
            record_calls: 0,
        },
    };
    dev.load_scene(&scene).unwrap();
    let settings = RenderSettings {
        width: 48,
        height: 32,
        mode,
        shadow_rays: 4,
        min_spp: 2,
        max_spp: 2,
        ..RenderSettings::default()
    };
    let mut host = FakeClockHost {
        clock,
        cache_reports: Vec::new(),
    };
    let (_, stats) = driver::render(&mut dev, &scene, &settings, &mut host).unwrap();
    (stats, host, (dev.watcher.gathers, dev.watcher.record_calls))
}

fn steps(s: &RenderStats) -> [(&'static str, f64); 6] {
    [
        ("gbuffer", s.cache_gbuffer_s),
        ("placement", s.cache_placement_s),
        ("gather", s.cache_gather_s),
        ("records", s.cache_records_s),
        ("coverage", s.cache_coverage_s),
        ("upload", s.cache_upload_s),
    ]
}

#[test]
fn hybrid_cache_step_times_are_disjoint_parts_of_cache_s() {
    let (stats, host, (gathers, record_calls)) = render(RenderMode::Hybrid);
    let steps = steps(&stats);
    eprintln!("cache_s {} s, steps {steps:?}", stats.cache_s);
    assert!(stats.cache_points > 0, "no cache records");
    for (name, t) in steps {
        assert!(t.is_finite() && t >= 0.0, "{name}: {t} s");
        // A step that was timed at all lasts at least one tick.
        assert!(t >= TICK * 0.999, "{name} was not timed: {t} s");
    }
    assert!(stats.cache_gather_s > 0.0, "gather_s = 0");
    // Each device call's seconds land in its own step, and only there (the CPU steps see ticks).
    assert!(gathers >= 1, "no gather calls");
    assert!(record_calls >= 1, "no gather_end calls");
    let slop = 1e-3; // far more than the ticks of one render's cache phase
    let expect = [
        ("gbuffer", GBUFFER),
        ("placement", 0.0),
        ("gather", GATHER * gathers as f64),
        ("records", RECORDS * record_calls as f64),
        ("coverage", 0.0),
        ("upload", UPLOAD),
    ];
    for ((name, t), (_, want)) in steps.iter().zip(expect) {
        assert!(
            *t >= want && *t < want + slop,
            "{name}: {t} s, expected {want} s (+ ticks)"
        );
    }
    let sum: f64 = steps.iter().map(|(_, t)| t).sum();
    assert!(
        sum <= stats.cache_s + 1e-12,
        "the steps add up to {sum} s, more than cache_s = {} s",
        stats.cache_s
    );
    // The host heard the same report once, before the first pass.
    assert_eq!(host.cache_reports.len(), 1);
    let (r, cache_s) = host.cache_reports[0];
    assert_eq!(cache_s, stats.cache_s);
    assert_eq!(r.points, stats.cache_points);
    assert_eq!(
        [
            r.gbuffer_s,
            r.placement_s,
            r.gather_s,
            r.records_s,
            r.coverage_s,
            r.upload_s
        ],
        steps.map(|(_, t)| t)
    );
    assert!((r.steps_s() - sum).abs() < 1e-12);
}

#[test]
fn pt_mode_has_no_cache_times() {
    let (stats, host, gathers) = render(RenderMode::Pt);
    assert_eq!(gathers, (0, 0));
    assert_eq!(stats.cache_s, 0.0);
    for (name, t) in steps(&stats) {
        assert_eq!(t, 0.0, "{name}");
    }
    assert!(host.cache_reports.is_empty());
}
