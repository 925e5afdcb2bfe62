//! Where the hybrid mode's cache phase spends its time on the wgpu backend: wall time of every
//! `Device` call the phase makes (G-buffer, each gather batch, the direct-light probes, the
//! upload), the phase's own step times (`CacheReport`), and, in a separate profiled run, GPU time
//! per kernel (timestamp queries). The gap between a gather call's wall time and its kernels' GPU
//! time is host work, submissions and read-backs.
//!
//! ```text
//! profile_cache [--scenes DIR] [--scene NAME]... [--width W --height H] [--runs N]
//!               [--gather-error E] [--gather-rounds N]
//! ```
//! Defaults: `/work/shared/scenes`, cornell-teapot and conference, 512×384 (the references'
//! size), 3 timed runs after one warm-up (the median run is printed). Prints a table last.

use std::cell::RefCell;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use candela_core::accel::KdParams;
use candela_core::convergence::{FilmPixel, TileRecord};
use candela_core::device::{Device, DeviceCounters, DeviceInfo, TraversalMode};
use candela_core::driver::{self, CacheReport, CacheSettings, Host, RenderMode, RenderSettings};
use candela_core::geometry::{Hit, Ray};
use candela_core::integrator::FrameParams;
use candela_core::irradiance::{
    CachePoint, GBufferTexel, GatherSample, IrradianceCache, RefineParams, Stratification,
};
use candela_core::scene::{CameraFrame, PreparedScene};
use candela_wgpu::WgpuDevice;

struct Args {
    scenes: PathBuf,
    names: Vec<String>,
    width: u32,
    height: u32,
    runs: usize,
    refine: RefineParams,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        scenes: "/work/shared/scenes".into(),
        names: Vec::new(),
        width: 512,
        height: 384,
        runs: 3,
        refine: RefineParams::default(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut val = || it.next().ok_or(format!("{flag} needs a value"));
        let num = |s: String| s.parse::<f64>().map_err(|e| format!("{flag} {s}: {e}"));
        match flag.as_str() {
            "--scenes" => a.scenes = val()?.into(),
            "--scene" => a.names.push(val()?),
            "--width" => a.width = num(val()?)?.max(1.0) as u32,
            "--height" => a.height = num(val()?)?.max(1.0) as u32,
            "--runs" => a.runs = num(val()?)?.max(1.0) as usize,
            "--gather-error" => a.refine.tolerance = num(val()?)? as f32,
            "--gather-rounds" => a.refine.max_rounds = num(val()?)?.clamp(1.0, 64.0) as u32,
            "-h" | "--help" => {
                println!("profile_cache [--scenes DIR] [--scene NAME]... [--width W --height H] [--runs N] [--gather-error E] [--gather-rounds N]");
                std::process::exit(0);
            }
            _ => return Err(format!("unknown flag {flag}")),
        }
    }
    if a.names.is_empty() {
        a.names = vec!["cornell-teapot".into(), "conference".into()];
    }
    Ok(a)
}

/// Calls and wall seconds of one kind of `Device` call.
#[derive(Clone, Copy, Default)]
struct CallTime {
    calls: u32,
    seconds: f64,
    /// Gather rays or traced rays of those calls.
    rays: u64,
}

/// A device that forwards every call to `inner` and times the cache phase's calls.
struct Timed<'a> {
    inner: &'a mut WgpuDevice,
    gbuffer: CallTime,
    gather: CallTime,
    trace: CallTime,
    upload: CallTime,
}

impl<'a> Timed<'a> {
    fn new(inner: &'a mut WgpuDevice) -> Self {
        Timed {
            inner,
            gbuffer: CallTime::default(),
            gather: CallTime::default(),
            trace: CallTime::default(),
            upload: CallTime::default(),
        }
    }
}

fn timed<T>(slot: &mut CallTime, rays: u64, f: impl FnOnce() -> T) -> T {
    let t = Instant::now();
    let r = f();
    slot.calls += 1;
    slot.seconds += t.elapsed().as_secs_f64();
    slot.rays += rays;
    r
}

impl Device for Timed<'_> {
    type Error = candela_wgpu::WgpuError;
    fn info(&self) -> DeviceInfo {
        self.inner.info()
    }
    fn load_scene(&mut self, scene: &PreparedScene) -> Result<(), Self::Error> {
        self.inner.load_scene(scene)
    }
    fn begin_frame(
        &mut self,
        frame: &FrameParams,
        camera: &CameraFrame,
        slots: usize,
    ) -> Result<(), Self::Error> {
        self.inner.begin_frame(frame, camera, slots)
    }
    fn begin_pass(&mut self, frame: &FrameParams, tiles: &[TileRecord]) -> Result<(), Self::Error> {
        self.inner.begin_pass(frame, tiles)
    }
    fn generate_rays(&mut self) -> Result<(), Self::Error> {
        self.inner.generate_rays()
    }
    fn traverse(&mut self) -> Result<(), Self::Error> {
        self.inner.traverse()
    }
    fn intersect(&mut self) -> Result<u32, Self::Error> {
        self.inner.intersect()
    }
    fn traverse_intersect(&mut self) -> Result<(), Self::Error> {
        self.inner.traverse_intersect()
    }
    fn shadow(&mut self) -> Result<(), Self::Error> {
        self.inner.shadow()
    }
    fn shade(&mut self) -> Result<(), Self::Error> {
        self.inner.shade()
    }
    fn materials(&mut self) -> Result<(), Self::Error> {
        self.inner.materials()
    }
    fn alive_paths(&mut self) -> Result<u32, Self::Error> {
        self.inner.alive_paths()
    }
    fn save(&mut self) -> Result<(), Self::Error> {
        self.inner.save()
    }
    fn run_bounces(&mut self, bounces: u32, traversal: TraversalMode) -> Result<(), Self::Error> {
        self.inner.run_bounces(bounces, traversal)
    }
    fn read_tiles(&mut self, out: &mut [TileRecord]) -> Result<(), Self::Error> {
        self.inner.read_tiles(out)
    }
    fn read_film(&mut self, out: &mut [FilmPixel]) -> Result<(), Self::Error> {
        self.inner.read_film(out)
    }
    fn counters(&mut self) -> Result<DeviceCounters, Self::Error> {
        self.inner.counters()
    }
    fn gbuffer(&mut self, out: &mut [GBufferTexel]) -> Result<(), Self::Error> {
        let inner = &mut *self.inner;
        timed(&mut self.gbuffer, out.len() as u64, || inner.gbuffer(out))
    }
    fn gather(
        &mut self,
        points: &[CachePoint],
        strat: &Stratification,
        out: &mut [GatherSample],
    ) -> Result<(), Self::Error> {
        let inner = &mut *self.inner;
        timed(&mut self.gather, out.len() as u64, || {
            inner.gather(points, strat, out)
        })
    }
    fn upload_cache(&mut self, cache: &IrradianceCache) -> Result<(), Self::Error> {
        let inner = &mut *self.inner;
        timed(&mut self.upload, 0, || inner.upload_cache(cache))
    }
    fn trace(
        &mut self,
        rays: &[Ray],
        hits: &mut [Hit],
        mode: TraversalMode,
    ) -> Result<(), Self::Error> {
        let inner = &mut *self.inner;
        timed(&mut self.trace, rays.len() as u64, || {
            inner.trace(rays, hits, mode)
        })
    }
}

/// A host with a clock that keeps the cache report.
struct Clock {
    start: Instant,
    report: RefCell<Option<(CacheReport, f64)>>,
}

impl Host for Clock {
    fn now(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
    fn on_cache(&mut self, report: &CacheReport, cache_s: f64) {
        *self.report.borrow_mut() = Some((*report, cache_s));
    }
}

/// One hybrid render of one sample per pixel, which is the cache phase and one pass.
struct Run {
    cache_s: f64,
    report: CacheReport,
    gbuffer: CallTime,
    gather: CallTime,
    trace: CallTime,
    upload: CallTime,
}

fn run_once(
    dev: &mut WgpuDevice,
    scene: &PreparedScene,
    settings: &RenderSettings,
) -> Result<Run, String> {
    let mut timed = Timed::new(dev);
    let mut host = Clock {
        start: Instant::now(),
        report: RefCell::new(None),
    };
    driver::render(&mut timed, scene, settings, &mut host).map_err(|e| e.to_string())?;
    let (report, cache_s) = host
        .report
        .into_inner()
        .ok_or("the render ran no cache phase")?;
    Ok(Run {
        cache_s,
        report,
        gbuffer: timed.gbuffer,
        gather: timed.gather,
        trace: timed.trace,
        upload: timed.upload,
    })
}

fn main() {
    if let Err(e) = run() {
        eprintln!("profile_cache: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let a = parse()?;
    let mut dev = WgpuDevice::new().map_err(|e| e.to_string())?;
    let adapter = dev.info().name;
    let mut table = Vec::new();
    for name in &a.names {
        let obj = a.scenes.join(name).join(format!("{name}.obj"));
        let loaded = candela_io::load_obj(&obj).map_err(|e| format!("{}: {e}", obj.display()))?;
        let scene =
            PreparedScene::new(&loaded.scene, &KdParams::default()).map_err(|e| e.to_string())?;
        dev.load_scene(&scene).map_err(|e| e.to_string())?;
        let settings = RenderSettings {
            width: a.width,
            height: a.height,
            seed: 1,
            min_spp: 1,
            max_spp: 1,
            error: 0.0,
            shadow_rays: 4,
            mode: RenderMode::Hybrid,
            cache: CacheSettings {
                refine: a.refine,
                ..CacheSettings::default()
            },
            ..RenderSettings::default()
        };
        // Warm-up (pipeline creation), then the timed runs; the median cache phase counts.
        run_once(&mut dev, &scene, &settings)?;
        let mut runs = Vec::new();
        for _ in 0..a.runs {
            runs.push(run_once(&mut dev, &scene, &settings)?);
        }
        runs.sort_by(|x, y| x.cache_s.total_cmp(&y.cache_s));
        let r = &runs[runs.len() / 2];
        let rep = &r.report;
        let line = |label: &str, c: &CallTime| {
            format!(
                "  {label:<9} {:>3} calls {:>8.1} ms {:>11} rays {:>7.1} M/s",
                c.calls,
                c.seconds * 1e3,
                c.rays,
                c.rays as f64 / c.seconds.max(1e-12) / 1e6
            )
        };
        table.push(format!(
            "{name} ({adapter}, {}x{}): cache phase {:.1} ms, {} records, {} gather rays",
            a.width,
            a.height,
            r.cache_s * 1e3,
            rep.points,
            rep.gather_rays
        ));
        table.push(format!(
            "  steps: gbuffer {:.1} placement {:.1} gather {:.1} records {:.1} coverage {:.1} upload {:.1} ms",
            rep.gbuffer_s * 1e3,
            rep.placement_s * 1e3,
            rep.gather_s * 1e3,
            rep.records_s * 1e3,
            rep.coverage_s * 1e3,
            rep.upload_s * 1e3
        ));
        table.push(line("gbuffer", &r.gbuffer));
        table.push(line("gather", &r.gather));
        table.push(line("probes", &r.trace));
        table.push(line("upload", &r.upload));
        // GPU time per kernel of one more run, profiled (read-backs after every submission make
        // its wall time meaningless).
        if dev.set_profiling(true).is_ok() {
            dev.reset_kernel_times();
            run_once(&mut dev, &scene, &settings)?;
            let mut times = dev.kernel_times();
            dev.set_profiling(false).map_err(|e| e.to_string())?;
            times.sort_by(|x, y| y.1.seconds.total_cmp(&x.1.seconds));
            let total: f64 = times.iter().map(|(_, t)| t.seconds).sum();
            let mut prof = format!("  GPU time {:.1} ms:", total * 1e3);
            for (k, t) in &times {
                let _ = write!(prof, " {k} {:.1}", t.seconds * 1e3);
            }
            table.push(prof);
        }
    }
    println!("cache phase, median of {} runs (times in ms)", a.runs);
    for l in &table {
        println!("{l}");
    }
    Ok(())
}
