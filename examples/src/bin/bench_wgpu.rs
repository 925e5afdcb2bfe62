//! GPU benchmark: Mrays/s of the traversal kernels (split, merged, persistent threads) on
//! primary, diffuse-bounce and shadow rays, and path-tracing samples/s plus time to relMSE
//! 1e-3 / 1e-4 against the references, on cornell-teapot and conference; pt samples/s at depth
//! 8 and 32 for the bounce-loop variants, and GPU time per kernel. Prints a table last
//! and writes CSV files to `--out`.
//!
//! ```text
//! bench_wgpu [--scenes DIR] [--references DIR] [--out DIR] [--width W --height H]
//!            [--time-budget S] [--repeats N] [--throughput-spp N] [--rays-only] [--stack-cap N] [--scene NAME]...
//! ```
//! Defaults: `/work/shared/scenes`, `/work/shared/references`, `bench-wgpu-out`, 1024×768,
//! 120 s of rendering per scene, 40 repetitions per ray kernel (fewer give GPU clocks no time
//! to settle: 5 repetitions measured the conference rays 5x too slow), timed five times (the
//! median counts); the bounce-loop variants run three interleaved trials (median). Headless; needs no Rust
//! toolchain at run time.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

use candela_core::accel::KdParams;
use candela_core::device::{Device, TraversalMode};
use candela_core::driver::{self, RenderMode, RenderSettings, SilentHost};
use candela_core::geometry::{Hit, Ray};
use candela_core::metrics;
use candela_core::scene::PreparedScene;
use candela_core::Vec3;
use candela_examples::ray_sets::{
    primary_rays, primary_rays_per_pixel, secondary_rays, SecondaryRays,
};
use candela_wgpu::{KernelTime, MergedKernel, WgpuDevice, DEFAULT_STACK_CAP};

struct Args {
    scenes: PathBuf,
    references: PathBuf,
    out: PathBuf,
    width: u32,
    height: u32,
    budget: f64,
    repeats: u32,
    /// Only the ray-kernel table (no pt throughput, lookups or time-to-error ladders).
    rays_only: bool,
    /// Traversal stack cap for everything after the ray-kernel table (`set_stack_cap`; `None`:
    /// the tree's depth bound).
    stack_cap: Option<u32>,
    throughput_spp: u32,
    names: Vec<String>,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        scenes: "/work/shared/scenes".into(),
        references: "/work/shared/references".into(),
        out: "bench-wgpu-out".into(),
        width: 1024,
        height: 768,
        budget: 120.0,
        repeats: 40,
        rays_only: false,
        stack_cap: Some(DEFAULT_STACK_CAP),
        throughput_spp: 64,
        names: Vec::new(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut val = || it.next().ok_or(format!("{flag} needs a value"));
        let num = |s: String| s.parse::<f64>().map_err(|e| format!("{flag} {s}: {e}"));
        match flag.as_str() {
            "--scenes" => a.scenes = val()?.into(),
            "--references" => a.references = val()?.into(),
            "--out" => a.out = val()?.into(),
            "--width" => a.width = num(val()?)? as u32,
            "--height" => a.height = num(val()?)? as u32,
            "--time-budget" => a.budget = num(val()?)?,
            "--repeats" => a.repeats = num(val()?)?.max(1.0) as u32,
            "--scene" => a.names.push(val()?),
            "--throughput-spp" => a.throughput_spp = num(val()?)?.max(1.0) as u32,
            "--rays-only" => a.rays_only = true,
            "--stack-cap" => a.stack_cap = Some(num(val()?)? as u32).filter(|&c| c > 0),
            "-h" | "--help" => {
                println!("bench_wgpu [--scenes DIR] [--references DIR] [--out DIR] [--width W --height H] [--time-budget S] [--repeats N] [--throughput-spp N] [--rays-only] [--stack-cap N] [--scene NAME]...");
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

/// The ray-kernel table's columns: name, traversal mode, merged kernel. The name's suffix
/// sets the variant's options (see the table's header line).
const RAY_KERNELS: [(&str, TraversalMode, MergedKernel); 6] = [
    ("split", TraversalMode::Split, MergedKernel::PerRay),
    ("merged", TraversalMode::Merged, MergedKernel::PerRay),
    (
        "persistent",
        TraversalMode::Merged,
        MergedKernel::Persistent,
    ),
    (
        "merged+fullstack",
        TraversalMode::Merged,
        MergedKernel::PerRay,
    ),
    ("merged+lb", TraversalMode::Merged, MergedKernel::PerRay),
    (
        "merged-unchecked",
        TraversalMode::Merged,
        MergedKernel::PerRay,
    ),
];

fn time_to(points: &[(f64, f64)], target: f64) -> Option<f64> {
    for w in points.windows(2) {
        let ((t0, e0), (t1, e1)) = (w[0], w[1]);
        if e0 >= target && e1 <= target && e0 > 0.0 && e1 > 0.0 {
            if e0 == e1 {
                return Some(t0);
            }
            let f = (target.ln() - e0.ln()) / (e1.ln() - e0.ln());
            return Some((t0.ln() + f * (t1.ln() - t0.ln())).exp());
        }
    }
    points
        .first()
        .filter(|(_, e)| *e <= target)
        .map(|(t, _)| *t)
}

/// The profiler's totals, most GPU time first, with their sum in seconds.
fn by_gpu_time(
    mut times: Vec<(&'static str, KernelTime)>,
) -> (f64, Vec<(&'static str, KernelTime)>) {
    times.sort_by(|x, y| y.1.seconds.total_cmp(&x.1.seconds));
    (times.iter().map(|(_, t)| t.seconds).sum(), times)
}

/// Samples/s of fixed-spp pt renders at depth 8 and 32 for the bounce-loop variants, then one
/// profiled render at depth 8: GPU time per kernel (timestamp queries).
fn throughput(
    dev: &mut WgpuDevice,
    scene: &PreparedScene,
    name: &str,
    a: &Args,
    csv: &mut String,
    table: &mut Vec<String>,
) -> Result<(), String> {
    let adapter = dev.info().name;
    let pixels = (a.width * a.height) as f64;
    // Enough samples for ~1 s per render on an H100 on cornell-teapot.
    let spp = a.throughput_spp;
    let settings = |depth: u32| RenderSettings {
        width: a.width,
        height: a.height,
        seed: 1,
        min_spp: spp,
        max_spp: spp,
        error: 0.0,
        max_depth: depth,
        ..RenderSettings::default()
    };
    let mut line = format!("{name:<15}");
    const VARIANTS: [&str; 5] = ["step", "separate", "fused", "lb", "unchecked"];
    for depth in [8u32, 32] {
        // Three trials, the variants interleaved within each, so that a GPU clock change hits
        // every variant alike; the median trial is reported.
        let mut trials: Vec<[f64; VARIANTS.len()]> = Vec::with_capacity(3);
        let mut rays = [0u64; VARIANTS.len()];
        for _ in 0..3 {
            let mut row = [0.0f64; VARIANTS.len()];
            for (vi, variant) in VARIANTS.iter().enumerate() {
                match *variant {
                    "step" => dev.set_bounce_chunk(0),
                    _ => dev.set_bounce_chunk(candela_wgpu::DEFAULT_BOUNCE_CHUNK),
                }
                dev.set_fused_tail(*variant != "separate");
                dev.enable_runtime_checks();
                dev.disable_loop_bounding();
                match *variant {
                    // SAFETY: the scene comes straight from PreparedScene::new.
                    #[allow(unsafe_code)]
                    "unchecked" => unsafe { dev.disable_runtime_checks() },
                    "lb" => dev.enable_loop_bounding(),
                    _ => {}
                }
                // Warm-up (pipeline creation after a checks change), then the timed render.
                let warm = RenderSettings {
                    min_spp: 1,
                    max_spp: 1,
                    ..settings(depth)
                };
                driver::render(dev, scene, &warm, &mut SilentHost).map_err(|e| e.to_string())?;
                let t = Instant::now();
                let (_, st) = driver::render(dev, scene, &settings(depth), &mut SilentHost)
                    .map_err(|e| e.to_string())?;
                row[vi] = t.elapsed().as_secs_f64();
                rays[vi] = st.rays;
            }
            trials.push(row);
        }
        for (vi, variant) in VARIANTS.iter().enumerate() {
            let mut t = [trials[0][vi], trials[1][vi], trials[2][vi]];
            t.sort_by(f64::total_cmp);
            let secs = t[1];
            let sps = spp as f64 * pixels / secs;
            let rps = rays[vi] as f64 / secs;
            eprintln!(
                "{name} throughput depth {depth} {variant:9} {spp} spp {secs:.3} s (trials {:.3}/{:.3}/{:.3}) {:.1} M samples/s {:.0} Mrays/s",
                t[0],
                t[1],
                t[2],
                sps / 1e6,
                rps / 1e6
            );
            let _ = writeln!(
                csv,
                "\"{adapter}\",{name},{variant},{depth},{spp},{secs:.4},{sps:.1},{rps:.1}"
            );
            let _ = write!(line, " d{depth} {variant} {:.1}", sps / 1e6);
        }
    }
    dev.enable_runtime_checks();
    dev.disable_loop_bounding();
    dev.set_fused_tail(true);
    dev.set_bounce_chunk(candela_wgpu::DEFAULT_BOUNCE_CHUNK);
    table.push(line);
    // Where the GPU time goes (timestamps around every compute pass).
    if dev.set_profiling(true).is_ok() {
        let s = RenderSettings {
            max_spp: spp.min(16),
            min_spp: spp.min(16),
            ..settings(8)
        };
        driver::render(dev, scene, &s, &mut SilentHost).map_err(|e| e.to_string())?;
        let (total, sorted) = by_gpu_time(dev.kernel_times());
        dev.set_profiling(false).map_err(|e| e.to_string())?;
        let mut prof = format!(
            "{name:<15} GPU time by kernel, depth 8, {} spp, {:.1} ms:",
            spp.min(16),
            total * 1e3
        );
        for (k, t) in &sorted {
            let _ = write!(prof, " {k} {:.1}%", 100.0 * t.seconds / total);
            let _ = writeln!(
                csv,
                "\"{adapter}\",{name},kernel:{k},8,{},{:.6},{},",
                spp.min(16),
                t.seconds,
                t.dispatches
            );
        }
        table.push(prof);
    }
    Ok(())
}

/// GPU cost of one irradiance-cache lookup (the `cache_lookup` WGSL function `shade_hybrid`
/// calls, timed through the `cache_probe` kernel with timestamps) at the visible points of the
/// primary rays, against the cost of one diffuse ray of the merged kernel, and the kernel
/// profile of a hybrid render.
fn lookup_cost(
    dev: &mut WgpuDevice,
    scene: &PreparedScene,
    name: &str,
    a: &Args,
    (primary, hits): (&[Ray], &[Hit]),
    diffuse_mrays: f64,
    table: &mut Vec<String>,
) -> Result<(), String> {
    let s = RenderSettings {
        width: a.width,
        height: a.height,
        seed: 1,
        min_spp: 4,
        max_spp: 4,
        error: 0.0,
        mode: RenderMode::Hybrid,
        ..RenderSettings::default()
    };
    if dev.set_profiling(true).is_err() {
        return Ok(());
    }
    let (_, st) =
        driver::render(dev, scene, &s, &mut driver::ClockHost::new()).map_err(|e| e.to_string())?;
    let (total, sorted) = by_gpu_time(dev.kernel_times());
    let mut prof = format!(
        "{name:<15} hybrid 4 spp (profiled, so slower): {} records, cache {:.2} s, {} hits / {} misses; GPU time by kernel {:.1} ms:",
        st.cache_points,
        st.cache_s,
        st.cache_hits,
        st.cache_misses,
        total * 1e3
    );
    for (k, t) in sorted.iter().take(8) {
        let _ = write!(prof, " {k} {:.1}%", 100.0 * t.seconds / total);
    }
    table.push(prof);
    // The cache of that render stays uploaded: look it up at every visible point.
    let queries: Vec<(Vec3, Vec3)> = primary
        .iter()
        .zip(hits)
        .filter(|(_, h)| h.is_hit())
        .map(|(r, h)| {
            let sp = scene.surface(h.triangle, h.u, h.v);
            let n = if sp.ng.dot(r.d()) < 0.0 {
                sp.ng
            } else {
                -sp.ng
            };
            (sp.p, n)
        })
        .collect();
    dev.probe_cache(&queries).map_err(|e| e.to_string())?; // warm-up
    dev.reset_kernel_times();
    let answers = dev.probe_cache(&queries).map_err(|e| e.to_string())?;
    let probe = dev
        .kernel_times()
        .into_iter()
        .find(|(k, _)| *k == "cache_probe")
        .map_or(f64::NAN, |(_, t)| t.seconds);
    dev.set_profiling(false).map_err(|e| e.to_string())?;
    let ns_lookup = probe * 1e9 / queries.len().max(1) as f64;
    let ns_ray = 1e3 / diffuse_mrays;
    table.push(format!(
        "{name:<15} GPU cache lookup: {ns_lookup:.2} ns per lookup ({} queries, {:.1} % hits) = {:.2} diffuse rays ({ns_ray:.2} ns per ray, merged kernel)",
        queries.len(),
        100.0 * answers.iter().filter(|p| p.hit).count() as f64 / answers.len().max(1) as f64,
        ns_lookup / ns_ray
    ));
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("bench_wgpu: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let a = parse()?;
    std::fs::create_dir_all(&a.out).map_err(|e| format!("--out {}: {e}", a.out.display()))?;
    let mut dev = WgpuDevice::new().map_err(|e| e.to_string())?;
    let adapter = dev.info().name;
    eprintln!("adapter: {adapter}");
    let mut rays_csv = String::from("adapter,scene,rays,kernel,count,seconds,mrays_per_s\n");
    let mut pt_csv = String::from("adapter,scene,width,height,spp,seconds,samples_per_s,relmse\n");
    let mut table = Vec::new();
    let mut tp_csv =
        String::from("adapter,scene,variant,max_depth,spp,seconds,samples_per_s,rays_per_s\n");
    let mut tp_table = Vec::new();
    for name in &a.names {
        let obj = a.scenes.join(name).join(format!("{name}.obj"));
        let loaded = candela_io::load_obj(&obj).map_err(|e| format!("{}: {e}", obj.display()))?;
        let t = Instant::now();
        let scene =
            PreparedScene::new(&loaded.scene, &KdParams::default()).map_err(|e| e.to_string())?;
        eprintln!(
            "{name}: {} triangles, kd-tree {:.2} s",
            scene.triangle_count(),
            t.elapsed().as_secs_f64()
        );
        dev.load_scene(&scene).map_err(|e| e.to_string())?;
        // Ray sets.
        let primary = primary_rays(&scene, a.width, a.height);
        let mut hits = vec![Hit::MISS; primary.len()];
        dev.trace(&primary, &mut hits, TraversalMode::Merged)
            .map_err(|e| e.to_string())?;
        let SecondaryRays { bounce, shadow, .. } = secondary_rays(&scene, &primary, &hits);
        // One primary pass of a render at 4 samples per pixel (3.1M rays at 1024x768; the
        // renderer's passes hold up to `max_paths` lanes).
        let primary4 = primary_rays_per_pixel(&scene, a.width, a.height, 4);
        let mut row = vec![name.clone()];
        let mut diffuse_mrays = f64::NAN;
        for (set, rays) in [
            ("primary", &primary),
            ("primary4", &primary4),
            ("diffuse", &bounce),
            ("shadow", &shadow),
        ] {
            for &(kernel, mode, mk) in &RAY_KERNELS {
                dev.set_merged_kernel(mk);
                dev.set_stack_cap(if kernel.ends_with("+fullstack") {
                    None
                } else {
                    DEFAULT_STACK_CAP.into()
                });
                match kernel {
                    // SAFETY: the scene comes straight from PreparedScene::new.
                    #[allow(unsafe_code)]
                    "merged-unchecked" => unsafe { dev.disable_runtime_checks() },
                    "merged+lb" => dev.enable_loop_bounding(),
                    _ => {}
                }
                // Warm-up for at least 0.3 s (the pipelines were just rebuilt, and an idle GPU
                // clocks down; with one warm-up launch the short cornell-teapot sets varied 2x
                // between columns in session 4), then the timed repetitions.
                // Shadow rays are occlusion queries (any hit); the others want the closest hit.
                let any_hit = set == "shadow";
                let warm = Instant::now();
                while warm.elapsed().as_secs_f64() < 0.3 {
                    dev.bench_trace(rays, mode, a.repeats, any_hit)
                        .map_err(|e| e.to_string())?;
                }
                // Median of five timed runs of `repeats` launches each.
                let mut trials = [0.0f64; 5];
                for t in &mut trials {
                    *t = dev
                        .bench_trace(rays, mode, a.repeats, any_hit)
                        .map_err(|e| e.to_string())?;
                }
                trials.sort_by(f64::total_cmp);
                let s = trials[2];
                let n = rays.len().min(dev.info().max_paths as usize);
                let mr = n as f64 / s / 1e6;
                eprintln!(
                    "{name} {set:8} {kernel:10} {n} rays {:.4} s {mr:.2} Mrays/s",
                    s
                );
                let _ = writeln!(
                    rays_csv,
                    "\"{adapter}\",{name},{set},{kernel},{n},{s:.6},{mr:.3}"
                );
                row.push(format!("{mr:.1}"));
                if set == "diffuse" && kernel == "merged" {
                    diffuse_mrays = mr;
                }
                dev.enable_runtime_checks();
                dev.disable_loop_bounding();
            }
        }
        dev.set_stack_cap(a.stack_cap);
        dev.set_merged_kernel(MergedKernel::PerRay);
        if a.rays_only {
            row.extend(["-".to_string(), "-".to_string(), "-".to_string()]);
            table.push(row);
            continue;
        }
        throughput(&mut dev, &scene, name, &a, &mut tp_csv, &mut tp_table)?;
        lookup_cost(
            &mut dev,
            &scene,
            name,
            &a,
            (&primary, &hits),
            diffuse_mrays,
            &mut tp_table,
        )?;
        // Path tracing: doubling fixed-spp renders until the time budget is spent.
        let reference_path = a.references.join(name).join("512x384/reference.exr");
        let reference = candela_io::read_exr(&reference_path).ok();
        let mut points = Vec::new();
        let mut spent = 0.0;
        let mut spp = 1;
        let mut sps = 0.0;
        while spent < a.budget && spp <= 65536 {
            let s = RenderSettings {
                width: a.width,
                height: a.height,
                seed: 1,
                min_spp: spp,
                max_spp: spp,
                error: 0.0,
                ..RenderSettings::default()
            };
            let t = Instant::now();
            let (img, _) =
                driver::render(&mut dev, &scene, &s, &mut SilentHost).map_err(|e| e.to_string())?;
            let secs = t.elapsed().as_secs_f64();
            spent += secs;
            sps = spp as f64 * (a.width * a.height) as f64 / secs;
            let rel = match &reference {
                Some((rw, rh, r)) if *rw * 2 == a.width && *rh * 2 == a.height => {
                    let (_, _, small) = metrics::downsample_box(a.width, a.height, &img.pixels, 2);
                    metrics::compare(&small, r).relmse
                }
                Some((rw, rh, r)) if *rw == a.width && *rh == a.height => {
                    metrics::compare(&img.pixels, r).relmse
                }
                _ => f64::NAN,
            };
            eprintln!(
                "{name} pt {spp:6} spp {secs:8.2} s {:.3e} samples/s relMSE {rel:.3e}",
                sps
            );
            let _ = writeln!(
                pt_csv,
                "\"{adapter}\",{name},{},{},{spp},{secs:.4},{sps:.1},{rel:.6e}",
                a.width, a.height
            );
            points.push((secs, rel));
            spp *= 2;
        }
        let fmt = |t: Option<f64>| t.map_or("n/r".to_string(), |t| format!("{t:.1}"));
        row.push(format!("{:.2}", sps / 1e6));
        row.push(fmt(time_to(&points, 1e-3)));
        row.push(fmt(time_to(&points, 1e-4)));
        table.push(row);
    }
    for (file, body) in [
        ("rays.csv", &rays_csv),
        ("pt.csv", &pt_csv),
        ("throughput.csv", &tp_csv),
    ] {
        let p = a.out.join(file);
        std::fs::write(&p, body).map_err(|e| format!("{}: {e}", p.display()))?;
    }
    let kernels: Vec<&str> = RAY_KERNELS.iter().map(|k| k.0).collect();
    println!("adapter: {adapter}; Mrays/s by kernel ({}; lb = with wgpu's loop bounding (off by default), unchecked = without any shader runtime checks, merged = the renderer's default kernel (16-entry traversal stack), fullstack = a stack as deep as the tree); primary4 = 4 rays per pixel, one primary pass of a 4-spp render; shadow rays any-hit; pt at {}x{}, depth 32; times in s (n/r = not reached in the budget)", kernels.join("/"), a.width, a.height);
    let k = RAY_KERNELS.len();
    let w = 7 * k;
    println!(
        "{:<15} {:>w$} {:>w$} {:>w$} {:>w$} {:>9} {:>8} {:>8}",
        "scene", "primary", "primary4", "diffuse", "shadow", "Msamp/s", "t(1e-3)", "t(1e-4)"
    );
    for r in &table {
        let sets: Vec<String> = (0..4)
            .map(|i| r[1 + i * k..1 + (i + 1) * k].join("/"))
            .collect();
        println!(
            "{:<15} {:>w$} {:>w$} {:>w$} {:>w$} {:>9} {:>8} {:>8}",
            r[0],
            sets[0],
            sets[1],
            sets[2],
            sets[3],
            r[1 + 4 * k],
            r[2 + 4 * k],
            r[3 + 4 * k]
        );
    }
    println!("pt throughput at {}x{}, M samples/s (variants: step = lane count read back every bounce; separate = 4 bounces per submission, indirect dispatch, stages 4-6 and the compaction as 5 kernels; fused = the same with them fused into bounce_tail, the default; lb = fused with wgpu's loop bounding (off by default); unchecked = fused without any shader runtime checks)", a.width, a.height);
    for r in &tp_table {
        println!("{r}");
    }
    println!("csv: {}", a.out.display());
    Ok(())
}
