//! Where the hybrid mode's cache phase spends its time on the wgpu backend: wall time of every
//! `Device` call the phase makes (G-buffer, each gather round, the records, the direct-light
//! probes, the coverage tests, the upload), the phase's own step times (`CacheReport`), and, in a separate profiled run, GPU time
//! per kernel (timestamp queries). The gap between a gather call's wall time and its kernels' GPU
//! time is host work, submissions and read-backs.
//!
//! ```text
//! profile_cache [--scenes DIR] [--scene NAME]... [--width W --height H] [--runs N]
//!               [--gather-error E] [--gather-rounds N] [--host-merge] [--max-depth N]
//!               [--coverage-passes N] [--coverage-probe 0|1] [--cache-scale N (0 = auto)] [--bounce-chunk N] [--tail-lanes N] [--quad-tail 0|1] [--calls] [--spp N]
//!               [--pt] [--separate] [--lookups] [--host-trace FILE]
//! ```
//! `--spp N` renders N samples per pixel after the cache phase (default 1) and `--pt` renders in
//! pt mode (no cache phase); the median run's passes are listed (time since the render began,
//! mean spp, rays per pixel).
//! `--max-depth` sets the paths' depth (default the renderer's), `--bounce-chunk` the bounces
//! recorded per submission (`WgpuDevice::set_bounce_chunk`), `--tail-lanes` the lane count at
//! which the bounce loop's last paths run to the end in one kernel (`WgpuDevice::set_tail_lanes`,
//! 0 = off), `--quad-tail 0` the hybrid tail kernel with one thread a path instead of four
//! (`WgpuDevice::set_quad_tail`), `--separate` runs the bounce loops' separate stage kernels instead of the fused
//! `bounce_tail` and `bounce_tail_hybrid` (`WgpuDevice::set_fused_tail`), `--calls` lists every
//! device call
//! of the median run (kind, items, milliseconds). `--lookups` measures what a cache lookup costs
//! against a ray: the GPU time of `cache_probe` at every valid G-buffer texel against that of
//! tracing one cosine-distributed bounce ray from each (closest hit), and the same on one host
//! thread for both lookup structures (hashed grid, octree) against the kd-tree walk.
//! `--host-trace FILE` records the host's timeline of one more unprofiled run
//! (`WgpuDevice::set_host_trace`: each submission's recording time, each read-back's wait),
//! prints it summed by label and writes it to FILE as CSV: where the render's wall time exceeds
//! its kernels' GPU time, it says whether the GPU waited for the host or the host for the GPU.
//! `--host-merge` merges the gather rounds and builds the records on the host from read-back
//! samples (`WgpuDevice::set_host_merge`) instead of on the GPU.
//! Defaults: `/work/shared/scenes`, cornell-teapot and conference, 512×384 (the references'
//! size), 3 timed runs after a second of warm-up renders (the median run is printed); the host-side steps use
//! every core. Prints a table last.

use std::cell::RefCell;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use candela_core::accel::KdParams;
use candela_core::device::{CallWatcher, Device, TraversalMode, Watched, WatchedCall};
use candela_core::driver::{
    self, CacheReport, CacheSettings, Control, CoverageProbe, Host, Image, PassReport, RenderMode,
    RenderSettings,
};
use candela_core::geometry::{Hit, Ray};
use candela_core::irradiance::{GBufferTexel, IrradianceCache, LookupKind, RefineParams};
use candela_core::parallel::Join;
use candela_core::sampling::rng::{pcg_hash, to_unit_float};
use candela_core::sampling::{cosine_hemisphere, Frame};
use candela_core::scene::PreparedScene;
use candela_core::tiles::TileGrid;
use candela_core::Vec3;
use candela_cpu::ThreadJoin;
use candela_examples::best_seconds;
use candela_wgpu::{KernelTime, WgpuDevice};

struct Args {
    scenes: PathBuf,
    names: Vec<String>,
    width: u32,
    height: u32,
    runs: usize,
    refine: RefineParams,
    host_merge: bool,
    max_depth: u32,
    spp: u32,
    pt: bool,
    coverage_passes: u32,
    /// `--coverage-probe 0|1` (default: the device decides, `CoverageProbe::Auto`).
    coverage_probe: CoverageProbe,
    cache_scale: u32,
    bounce_chunk: Option<u32>,
    tail_lanes: Option<u32>,
    quad_tail: Option<bool>,
    list_calls: bool,
    separate: bool,
    lookups: bool,
    host_trace: Option<PathBuf>,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        scenes: "/work/shared/scenes".into(),
        names: Vec::new(),
        width: 512,
        height: 384,
        runs: 3,
        refine: RefineParams::default(),
        host_merge: false,
        max_depth: RenderSettings::default().max_depth,
        spp: 1,
        pt: false,
        coverage_passes: CacheSettings::default().coverage_passes,
        coverage_probe: CoverageProbe::Auto,
        cache_scale: CacheSettings::default().gbuffer_scale,
        bounce_chunk: None,
        tail_lanes: None,
        quad_tail: None,
        list_calls: false,
        separate: false,
        lookups: false,
        host_trace: None,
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
            "--host-merge" => a.host_merge = true,
            "--max-depth" => a.max_depth = num(val()?)?.max(1.0) as u32,
            "--spp" => a.spp = num(val()?)?.clamp(1.0, 65536.0) as u32,
            "--pt" => a.pt = true,
            "--coverage-passes" => a.coverage_passes = num(val()?)?.clamp(0.0, 2.0) as u32,
            "--coverage-probe" => {
                a.coverage_probe = if num(val()?)? != 0.0 {
                    CoverageProbe::On
                } else {
                    CoverageProbe::Off
                }
            }
            "--cache-scale" => a.cache_scale = num(val()?)?.clamp(0.0, 16.0) as u32,
            "--bounce-chunk" => a.bounce_chunk = Some(num(val()?)?.max(0.0) as u32),
            "--tail-lanes" => a.tail_lanes = Some(num(val()?)?.clamp(0.0, u32::MAX as f64) as u32),
            "--quad-tail" => a.quad_tail = Some(num(val()?)? != 0.0),
            "--calls" => a.list_calls = true,
            "--separate" => a.separate = true,
            "--lookups" => a.lookups = true,
            "--host-trace" => a.host_trace = Some(val()?.into()),
            "-h" | "--help" => {
                println!("profile_cache [--scenes DIR] [--scene NAME]... [--width W --height H] [--runs N] [--gather-error E] [--gather-rounds N] [--host-merge] [--max-depth N] [--coverage-passes N] [--coverage-probe 0|1] [--cache-scale N (0 = auto)] [--bounce-chunk N] [--tail-lanes N] [--quad-tail 0|1] [--calls] [--spp N] [--pt] [--separate] [--lookups] [--host-trace FILE]");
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

/// Times the cache phase's device calls (the watcher of a [`Watched`] device).
#[derive(Default)]
struct CallTimes {
    gbuffer: CallTime,
    gather: CallTime,
    /// The first-hit probes that predict the first coverage pass (`rays`: the probe rays).
    probe: CallTime,
    records: CallTime,
    trace: CallTime,
    upload: CallTime,
    /// The coverage passes' tests on the device (`rays`: the mask's words).
    coverage: CallTime,
    /// The driver's per-pass calls, by kind, in first-call order.
    pass_calls: Vec<(WatchedCall, CallTime)>,
    started: Option<Instant>,
    /// Every call: kind, items, seconds.
    log: Vec<(WatchedCall, usize, f64)>,
    pending_items: usize,
}

impl CallTimes {
    fn slot(&mut self, call: WatchedCall) -> &mut CallTime {
        match call {
            WatchedCall::GBuffer => &mut self.gbuffer,
            WatchedCall::Gather => &mut self.gather,
            WatchedCall::GatherProbe => &mut self.probe,
            WatchedCall::GatherRecords => &mut self.records,
            WatchedCall::Trace => &mut self.trace,
            WatchedCall::UploadCache => &mut self.upload,
            WatchedCall::UncoveredTexels => &mut self.coverage,
            pass_call => {
                let at = match self.pass_calls.iter().position(|(c, _)| *c == pass_call) {
                    Some(at) => at,
                    None => {
                        self.pass_calls.push((pass_call, CallTime::default()));
                        self.pass_calls.len() - 1
                    }
                };
                &mut self.pass_calls[at].1
            }
        }
    }
}

impl CallWatcher for CallTimes {
    fn before(&mut self, call: WatchedCall, items: usize) {
        let slot = self.slot(call);
        slot.calls += 1;
        slot.rays += items as u64;
        self.pending_items = items;
        self.started = Some(Instant::now());
    }
    fn after(&mut self, call: WatchedCall) {
        if let Some(t) = self.started.take() {
            let dt = t.elapsed().as_secs_f64();
            self.slot(call).seconds += dt;
            self.log.push((call, self.pending_items, dt));
        }
    }
}

/// A host with a clock and all cores for the host-side steps, that keeps the cache report.
struct Clock {
    start: Instant,
    report: RefCell<Option<(CacheReport, f64)>>,
    join: ThreadJoin,
    /// Per pass: seconds since the render began, mean spp, rays per pixel of the pass.
    passes: Vec<(f64, f64, u32)>,
}

impl Clock {
    /// Starts the clock now, with all cores for the host-side steps.
    fn new() -> Clock {
        Clock {
            start: Instant::now(),
            report: RefCell::new(None),
            join: ThreadJoin::new(0),
            passes: Vec::new(),
        }
    }
}

impl Host for Clock {
    fn now(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
    fn join(&self) -> &dyn Join {
        &self.join
    }
    fn on_cache(&mut self, report: &CacheReport, cache_s: f64) {
        *self.report.borrow_mut() = Some((*report, cache_s));
    }
    fn on_pass(
        &mut self,
        report: &PassReport,
        _snapshot: &mut dyn FnMut() -> Option<Image>,
    ) -> Control {
        self.passes
            .push((report.elapsed_s, report.spp_mean, report.rays_per_pixel));
        Control::Continue
    }
}

/// One render (hybrid: the cache phase, then the passes).
struct Run {
    render_s: f64,
    passes: Vec<(f64, f64, u32)>,
    cache_s: f64,
    report: CacheReport,
    gbuffer: CallTime,
    gather: CallTime,
    /// The first-hit probes that predict the first coverage pass (`rays`: the probe rays).
    probe: CallTime,
    records: CallTime,
    trace: CallTime,
    upload: CallTime,
    coverage: CallTime,
    pass_calls: Vec<(WatchedCall, CallTime)>,
    log: Vec<(WatchedCall, usize, f64)>,
}

/// (The device goes into the watching wrapper and comes back with the run.)
fn run_once(
    dev: WgpuDevice,
    scene: &PreparedScene,
    settings: &RenderSettings,
) -> Result<(WgpuDevice, Run), String> {
    let mut timed = Watched {
        inner: dev,
        watcher: CallTimes::default(),
    };
    let mut host = Clock::new();
    let (_, stats) =
        driver::render(&mut timed, scene, settings, &mut host).map_err(|e| e.to_string())?;
    // pt mode has no cache phase: its report stays empty.
    let (report, cache_s) = host.report.into_inner().unwrap_or_default();
    let t = timed.watcher;
    let run = Run {
        render_s: stats.render_s,
        passes: host.passes,
        cache_s,
        report,
        gbuffer: t.gbuffer,
        gather: t.gather,
        probe: t.probe,
        records: t.records,
        trace: t.trace,
        upload: t.upload,
        coverage: t.coverage,
        pass_calls: t.pass_calls,
        log: t.log,
    };
    Ok((timed.inner, run))
}

/// One line of GPU time per kernel, largest first (kernels under 0.05 ms left out).
fn gpu_time_line(label: &str, times: &mut [(&'static str, KernelTime)]) -> String {
    times.sort_by(|x, y| y.1.seconds.total_cmp(&x.1.seconds));
    let total: f64 = times.iter().map(|(_, t)| t.seconds).sum();
    let dispatches: u64 = times.iter().map(|(_, t)| t.dispatches).sum();
    let mut line = format!(
        "  {label} {:.1} ms in {dispatches} dispatches:",
        total * 1e3
    );
    for (k, t) in times.iter().filter(|(_, t)| t.seconds >= 0.5e-4) {
        let _ = write!(line, " {k} {:.1}", t.seconds * 1e3);
    }
    line
}

/// The start of a hybrid render up to the end of its cache phase (for profiling it alone), and
/// the cache it built.
fn cache_phase_only(
    mut dev: WgpuDevice,
    scene: &PreparedScene,
    settings: &RenderSettings,
) -> Result<(WgpuDevice, IrradianceCache), String> {
    let grid = TileGrid::new(settings.width, settings.height, settings.tile_size);
    let frame = driver::frame_params(scene, settings, &grid);
    let camera = scene.camera.frame(grid.width, grid.height);
    let host = Clock::new();
    dev.begin_frame(&frame, &camera, grid.slot_count())
        .map_err(|e| e.to_string())?;
    // The render's own cache phase (one round a record under the balanced schedule).
    let (cache, _, _) = driver::build_cache_staged(
        &mut dev,
        scene,
        grid.width,
        grid.height,
        settings.seed,
        &settings.cache,
        &host,
    )
    .map_err(|e| e.to_string())?;
    Ok((dev, cache))
}

/// GPU seconds of the kernels whose names start with `prefix`, in `times`.
fn kernel_seconds(times: &[(&'static str, KernelTime)], prefix: &str) -> f64 {
    times
        .iter()
        .filter(|(k, _)| k.starts_with(prefix))
        .map(|(_, t)| t.seconds)
        .sum()
}

/// Best of 3 single-thread wall times of `f` over `n` items, in ns per item.
fn host_ns_per_item(n: usize, mut f: impl FnMut() -> usize) -> f64 {
    best_seconds(3, || {
        std::hint::black_box(f());
    }) * 1e9
        / n.max(1) as f64
}

/// What a cache lookup costs against a ray (`--lookups`; the device must be profiling). The
/// queries are the frame's valid G-buffer texels; the rays are one cosine-distributed bounce
/// ray from each, traced to the closest hit.
fn lookup_cost(
    dev: WgpuDevice,
    scene: &PreparedScene,
    settings: &RenderSettings,
) -> Result<(WgpuDevice, Vec<String>), String> {
    let e = |e: candela_wgpu::WgpuError| e.to_string();
    let (mut dev, cache) = cache_phase_only(dev, scene, settings)?;
    let mut gbuf = vec![GBufferTexel::MISS; (settings.width * settings.height) as usize];
    dev.gbuffer(&mut gbuf).map_err(e)?;
    let queries: Vec<(Vec3, Vec3)> = gbuf
        .iter()
        .filter(|t| t.valid())
        .map(|t| (t.p(), t.n()))
        .collect();
    let rays: Vec<Ray> = queries
        .iter()
        .enumerate()
        .map(|(i, &(p, n))| {
            let h1 = pcg_hash(i as u32 ^ 0x5bd1_e995);
            let h2 = pcg_hash(h1);
            let l = cosine_hemisphere(to_unit_float(h1), to_unit_float(h2));
            let d = Frame::new(n).to_world(l);
            // A texel's position already lies just off its surface: rays start there.
            Ray::new(p, d, 0.0, f32::INFINITY)
        })
        .collect();
    let n = queries.len();
    // A warm-up probe and trace first (first use of their pipelines and buffers).
    dev.probe_cache(&queries).map_err(e)?;
    let mut hits = vec![Hit::MISS; n];
    dev.trace(&rays, &mut hits, TraversalMode::Merged)
        .map_err(e)?;
    dev.reset_kernel_times();
    let answers = dev.probe_cache(&queries).map_err(e)?;
    let gpu_lookup = kernel_seconds(&dev.kernel_times(), "cache_probe");
    dev.reset_kernel_times();
    dev.trace(&rays, &mut hits, TraversalMode::Merged)
        .map_err(e)?;
    let gpu_ray = kernel_seconds(&dev.kernel_times(), "traverse_intersect");
    let found = answers.iter().filter(|a| a.hit).count();
    let per = |s: f64| s * 1e9 / n.max(1) as f64;
    let mut lines = vec![format!(
        "  lookups at {n} texels ({:.1} % found a record): GPU cache_probe {:.3} ms = {:.2} ns each, bounce rays {:.3} ms = {:.2} ns each: a lookup costs {:.2} rays",
        100.0 * found as f64 / n.max(1) as f64,
        gpu_lookup * 1e3,
        per(gpu_lookup),
        gpu_ray * 1e3,
        per(gpu_ray),
        gpu_lookup / gpu_ray.max(1e-12)
    )];
    // The host, one thread: both lookup structures against the kd-tree walk.
    let octree = IrradianceCache::for_kind(
        cache.records.clone(),
        cache.params,
        LookupKind::Octree,
        &candela_core::parallel::Serial,
    );
    let ray_ns = host_ns_per_item(n, || {
        rays.iter()
            .filter(|r| scene.tree.intersect(&scene.tris, r).is_hit())
            .count()
    });
    for (label, c) in [("hashed grid", &cache), ("octree", &octree)] {
        let ns = host_ns_per_item(n, || {
            queries
                .iter()
                .filter(|(x, nn)| c.lookup(*x, *nn).is_some())
                .count()
        });
        lines.push(format!(
            "  host, one thread: {label} lookup {ns:.0} ns, bounce ray {ray_ns:.0} ns: a lookup costs {:.2} rays",
            ns / ray_ns.max(1e-9)
        ));
    }
    Ok((dev, lines))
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
    dev.set_host_merge(a.host_merge);
    if let Some(k) = a.bounce_chunk {
        dev.set_bounce_chunk(k);
    }
    if let Some(q) = a.quad_tail {
        dev.set_quad_tail(q);
    }
    if let Some(t) = a.tail_lanes {
        dev.set_tail_lanes(t);
    }
    dev.set_fused_tail(!a.separate);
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
            min_spp: a.spp,
            max_spp: a.spp,
            error: 0.0,
            // The CLI's defaults: 1 shadow ray per vertex in pt mode, the paper's 4 in hybrid.
            shadow_rays: if a.pt { 1 } else { 4 },
            mode: if a.pt {
                RenderMode::Pt
            } else {
                RenderMode::Hybrid
            },
            max_depth: a.max_depth,
            cache: CacheSettings {
                refine: a.refine,
                coverage_passes: a.coverage_passes,
                coverage_probe: a.coverage_probe,
                gbuffer_scale: a.cache_scale,
                ..CacheSettings::default()
            },
            ..RenderSettings::default()
        };
        // Warm-up renders for at least a second (pipeline creation, and the GPU's clock, which
        // idles low until it has been busy a while), then the timed runs; the median counts.
        let warm = Instant::now();
        loop {
            dev = run_once(dev, &scene, &settings)?.0;
            if warm.elapsed().as_secs_f64() >= 1.0 {
                break;
            }
        }
        let mut runs = Vec::new();
        for _ in 0..a.runs {
            let (d, run) = run_once(dev, &scene, &settings)?;
            dev = d;
            runs.push(run);
        }
        if a.pt {
            runs.sort_by(|x, y| x.render_s.total_cmp(&y.render_s));
        } else {
            runs.sort_by(|x, y| x.cache_s.total_cmp(&y.cache_s));
        }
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
            "{name} ({adapter}, {}x{}): cache phase {:.1} ms, {} records, {} gather rays{}",
            a.width,
            a.height,
            r.cache_s * 1e3,
            rep.points,
            rep.gather_rays,
            match (rep.clamped_beside, rep.probe_shrunk) {
                (true, _) => ", clamped beside the gather".to_string(),
                (false, 0) => String::new(),
                (false, n) => format!(", {n} radii below the probe's"),
            }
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
        table.push(line("hit probe", &r.probe));
        table.push(line("records", &r.records));
        table.push(line("probes", &r.trace));
        table.push(line("upload", &r.upload));
        table.push(line("covers", &r.coverage));
        table.push(format!(
            "  render {:.1} ms, passes (ms since start / spp / rays per pixel): {}",
            r.render_s * 1e3,
            r.passes
                .iter()
                .map(|(t, spp, rpp)| format!("{:.1}/{spp:.0}/{rpp}", t * 1e3))
                .collect::<Vec<_>>()
                .join(" ")
        ));
        let pass_calls: Vec<String> = r
            .pass_calls
            .iter()
            .map(|(call, c)| format!("{call:?} {}/{:.1}", c.calls, c.seconds * 1e3))
            .collect();
        table.push(format!("  pass calls (calls/ms): {}", pass_calls.join(" ")));
        if a.list_calls {
            for (call, items, dt) in &r.log {
                table.push(format!("    {call:?} {items} items {:.2} ms", dt * 1e3));
            }
        }
        // The host's timeline of one more run, unprofiled (so timed as usual).
        if let Some(path) = &a.host_trace {
            dev.set_host_trace(true);
            let run;
            (dev, run) = run_once(dev, &scene, &settings)?;
            let trace = dev.host_trace().unwrap_or_default();
            dev.set_host_trace(false);
            let path = if a.names.len() > 1 {
                path.with_extension(format!("{name}.csv"))
            } else {
                path.clone()
            };
            std::fs::write(&path, trace.to_csv())
                .map_err(|e| format!("{}: {e}", path.display()))?;
            table.push(format!(
                "  host timeline of a {:.1} ms render ({} events, {}):",
                run.render_s * 1e3,
                trace.events.len(),
                path.display()
            ));
            // The cache phase, then the passes (the trace began just before the render).
            let cache_ms = run.cache_s * 1e3;
            if !a.pt {
                table.push("   cache phase:".into());
                table.extend(
                    trace
                        .summary_between(0.0, cache_ms)
                        .lines()
                        .map(str::to_owned),
                );
            }
            table.push("   passes:".into());
            let passes = trace.summary_between(if a.pt { 0.0 } else { cache_ms }, f64::INFINITY);
            table.extend(passes.lines().map(str::to_owned));
        }
        // GPU time per kernel of one more run, profiled (read-backs after every submission make
        // its wall time meaningless).
        if dev.set_profiling(true).is_ok() {
            dev.reset_kernel_times();
            dev = run_once(dev, &scene, &settings)?.0;
            let mut times = dev.kernel_times();
            table.push(gpu_time_line("GPU time", &mut times));
            if !a.pt {
                // The passes alone: the profiled render less a profiled cache phase.
                dev.reset_kernel_times();
                dev = cache_phase_only(dev, &scene, &settings)?.0;
                let cache_times = dev.kernel_times();
                for (k, t) in times.iter_mut() {
                    if let Some((_, c)) = cache_times.iter().find(|(ck, _)| ck == k) {
                        t.seconds -= c.seconds;
                        t.dispatches = t.dispatches.saturating_sub(c.dispatches);
                    }
                }
                table.push(gpu_time_line("GPU time of the passes", &mut times));
            }
            if a.lookups && !a.pt {
                let lines;
                (dev, lines) = lookup_cost(dev, &scene, &settings)?;
                table.extend(lines);
            }
            dev.set_profiling(false).map_err(|e| e.to_string())?;
        }
    }
    println!(
        "cache phase, median of {} runs (times in ms; rounds merged on the {})",
        a.runs,
        if a.host_merge { "host" } else { "GPU" }
    );
    for l in &table {
        println!("{l}");
    }
    Ok(())
}
