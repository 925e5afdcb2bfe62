//! The cache phase's host-side steps, serial against threaded: record building, neighbour
//! clamping, the two lookup structures, the edge map, the quadtree placement, the direct-light
//! probe rays, one coverage pass (and its walk alone, from a device's mask), and the film's two
//! error estimates and its resolve (what the balanced refinement's hold and the end of a render
//! compute), on the records of a
//! real scene (G-buffer, quadtree placement and one 128-ray gather per point on the CPU
//! backend). These steps run on the host whichever device gathers, so on a GPU they are most of
//! the cache phase that is not tracing (BENCHMARKS.md §6).
//!
//! ```text
//! bench_cache_host [SCENE.obj] [--width W --height H] [--threads N]
//! ```
//! Defaults: the built-in scene, 512×384, every core. Prints the best of 5 runs per step, in ms.

use candela_core::accel::KdParams;
use candela_core::convergence::FilmPixel;
use candela_core::device::Device;
use candela_core::driver::{
    cache_relmse_estimate_with, direct_probe_rays_with, frame_params, relmse_estimate_with,
    resolve_with, RenderMode, RenderSettings,
};
use candela_core::irradiance::{
    build_record_in, clamp_neighbours_with, coverage_pass_from_mask, coverage_pass_with,
    place_points, place_points_with, CacheRecord, GBufferTexel, GatherSample, HashGrid,
    IrradianceCache, Octree, RecordBasis, RoundMerge, Stratification,
};
use candela_core::parallel::{fill_with, Join, Serial};
use candela_core::scene::PreparedScene;
use candela_core::tiles::TileGrid;
use candela_cpu::{CpuDevice, ThreadJoin};
use candela_examples::best_seconds;

fn main() {
    if let Err(e) = run() {
        eprintln!("bench_cache_host: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), String> {
    let (mut obj, mut width, mut height, mut threads) = (None, 512u32, 384u32, 0usize);
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut num = |flag: &str| -> Result<u32, String> {
            let v = it.next().ok_or(format!("{flag} needs a value"))?;
            v.parse().map_err(|e| format!("{flag} {v}: {e}"))
        };
        match a.as_str() {
            "--width" => width = num("--width")?.max(1),
            "--height" => height = num("--height")?.max(1),
            "--threads" => threads = num("--threads")? as usize,
            "-h" | "--help" => {
                println!("bench_cache_host [SCENE.obj] [--width W --height H] [--threads N]");
                return Ok(());
            }
            _ if a.starts_with("--") => return Err(format!("unknown flag {a}")),
            _ => obj = Some(a),
        }
    }
    let (name, loaded) = match &obj {
        Some(p) => (
            p.clone(),
            candela_io::load_obj(std::path::Path::new(p)).map_err(|e| format!("{p}: {e}"))?,
        ),
        None => (
            "built-in cornell-teapot".into(),
            candela_io::builtin_scene(),
        ),
    };
    let scene =
        PreparedScene::new(&loaded.scene, &KdParams::default()).map_err(|e| e.to_string())?;
    let s = RenderSettings {
        width,
        height,
        mode: RenderMode::Hybrid,
        ..RenderSettings::default()
    };
    let mut dev = CpuDevice::new(threads);
    dev.load_scene(&scene).map_err(|e| e.to_string())?;
    let grid = TileGrid::new(width, height, s.tile_size);
    let camera = scene.camera.frame(grid.width, grid.height);
    dev.begin_frame(&frame_params(&scene, &s, &grid), &camera, grid.slot_count())
        .map_err(|e| e.to_string())?;
    let mut gbuf = vec![GBufferTexel::MISS; (width * height) as usize];
    dev.gbuffer(&mut gbuf).map_err(|e| e.to_string())?;
    let points = place_points(&gbuf, width, height, &s.cache.placement, s.seed);
    let strat = Stratification::new(8, 16).ok_or("8 x 16 strata")?;
    let rays = strat.rays() as usize;
    let first: Vec<_> = points
        .iter()
        .enumerate()
        .map(|(i, p)| p.with_gather_stream(i as u32))
        .collect();
    let mut samples = vec![GatherSample::default(); first.len() * rays];
    dev.gather(&first, &strat, &mut samples)
        .map_err(|e| e.to_string())?;
    let merges: Vec<RoundMerge> = samples.chunks_exact(rays).map(RoundMerge::new).collect();
    let basis = RecordBasis::new(&strat, &s.cache.record);

    let threaded = ThreadJoin::new(threads);
    println!(
        "{name}, {width}x{height}: {} points, {rays} gather rays each; best of 5, ms (serial / {} threads)",
        points.len(),
        threaded.threads()
    );
    let joins: [&dyn Join; 2] = [&Serial, &threaded];
    let mut rows: Vec<(&str, [f64; 2])> = Vec::new();
    let mut time = |label: &'static str, f: &mut dyn FnMut(&dyn Join)| {
        let mut t = [0.0; 2];
        for (k, j) in joins.iter().enumerate() {
            t[k] = best_seconds(5, || f(*j)) * 1e3;
        }
        rows.push((label, t));
    };
    let mut records = vec![CacheRecord::default(); points.len()];
    time("records (merge + build_record_in)", &mut |j| {
        fill_with(j, &mut records, 16, &|i| {
            build_record_in(&basis, &first[i], &merges[i].finish(), &s.cache.record)
        })
    });
    let unclamped = records.clone();
    time("clamp_neighbours", &mut |j| {
        records.clone_from(&unclamped);
        clamp_neighbours_with(&mut records, j);
    });
    let kappa = s.cache.interp.kappa;
    time("octree build", &mut |_| {
        std::hint::black_box(Octree::build(&records, kappa));
    });
    time("hash grid build", &mut |_| {
        std::hint::black_box(HashGrid::build(&records, kappa));
    });
    let mut cache = IrradianceCache::new(records.clone(), s.cache.interp);
    time("IrradianceCache::new (both)", &mut |j| {
        cache = IrradianceCache::new_with(records.clone(), s.cache.interp, j);
    });
    time("edge map", &mut |j| {
        std::hint::black_box(s.cache.placement.edge_map_with(&gbuf, width, height, j));
    });
    let edges = s.cache.placement.edge_map(&gbuf, width, height);
    time("placement (given the edge map)", &mut |_| {
        std::hint::black_box(place_points_with(&gbuf, &edges, &s.cache.placement, s.seed));
    });
    time("direct-light probe rays", &mut |j| {
        std::hint::black_box(direct_probe_rays_with(&scene, s.seed, &first, j));
    });
    // A film of 2 samples a pixel with made-up sums: the estimates' cost does not depend on them.
    let film: Vec<FilmPixel> = (0..grid.slot_count())
        .map(|i| {
            let v = (i % 97) as f32 * 0.01;
            FilmPixel {
                odd: [v, 0.5 * v, 0.2, 0.001],
                even: [0.3, v, 0.1 + v, 0.002],
            }
        })
        .collect();
    let counters = vec![2u32; grid.tile_count() as usize];
    time("film estimates (relMSE + cache)", &mut |j| {
        std::hint::black_box(
            relmse_estimate_with(&grid, &film, &counters, j)
                + cache_relmse_estimate_with(&grid, &film, &counters, j),
        );
    });
    time("film resolve (the image)", &mut |j| {
        std::hint::black_box(resolve_with(&grid, &film, &counters, j));
    });
    let mut extra = 0;
    time("coverage pass (given the edge map)", &mut |j| {
        extra = coverage_pass_with(&cache, &gbuf, &edges, &s.cache.placement, j).len();
    });
    // The walk alone, from a mask of the same verdicts (what a GPU's coverage test returns).
    let mask = cache.uncovered_mask(&gbuf);
    time("coverage walk (given a GPU's mask)", &mut |j| {
        std::hint::black_box(coverage_pass_from_mask(
            &mask,
            &gbuf,
            &edges,
            &s.cache.placement,
            j,
        ));
    });
    for (label, [a, b]) in &rows {
        println!("  {label:<36} {a:>8.2} {b:>8.2}  ({:.1}x)", a / b.max(1e-9));
    }
    let total: [f64; 2] = [0, 1].map(|k| {
        rows.iter()
            .filter(|r| !r.0.ends_with("build"))
            .map(|r| r.1[k])
            .sum()
    });
    println!(
        "  {:<36} {:>8.2} {:>8.2}  (coverage pass found {extra} points)",
        "sum (without the separate builds)", total[0], total[1]
    );
    Ok(())
}
