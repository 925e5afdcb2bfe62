//! How many paths are still alive after each bounce of one pass, pt against hybrid, on the CPU
//! backend (the same stages and random streams as the GPU's, so the same counts). On a GPU the
//! last bounces of a pass are latency, not throughput: a bounce with a few hundred live paths
//! costs about what a full one costs (BENCHMARKS.md §6, session 6), so the length of the
//! census's tail says how much of a pass is waiting.
//!
//! ```text
//! lane_census [SCENE.obj] [--width W --height H] [--spp N] [--max-depth N] [--shadow-rays N]
//! ```
//! Defaults: the built-in scene, 512×384, 1 spp, the renderer's depth. Prints, per bounce, the
//! live paths in each mode, then the deepest bounce any path reached.

use candela_core::accel::KdParams;
use candela_core::convergence::TileRecord;
use candela_core::device::Device;
use candela_core::driver::{self, RenderMode, RenderSettings};
use candela_core::scene::PreparedScene;
use candela_core::tiles::TileGrid;
use candela_cpu::CpuDevice;

fn main() {
    if let Err(e) = run() {
        eprintln!("lane_census: {e}");
        std::process::exit(1);
    }
}

/// Live paths after each bounce of one pass of `spp` rays per pixel over the whole image.
fn census(
    dev: &mut CpuDevice,
    scene: &PreparedScene,
    s: &RenderSettings,
    spp: u32,
) -> Result<Vec<u32>, String> {
    let e = |e: candela_cpu::CpuError| e.to_string();
    let grid = TileGrid::new(s.width, s.height, s.tile_size);
    let mut frame = driver::frame_params(scene, s, &grid);
    let camera = scene.camera.frame(grid.width, grid.height);
    dev.begin_frame(&frame, &camera, grid.slot_count())
        .map_err(e)?;
    if s.mode == RenderMode::Hybrid {
        driver::build_cache(dev, scene, grid.width, grid.height, s.seed, &s.cache).map_err(e)?;
    }
    frame.rays_per_pixel = spp;
    let tiles: Vec<TileRecord> = (0..grid.tile_count())
        .map(|i| TileRecord {
            samples: spp,
            ..TileRecord::new(i)
        })
        .collect();
    dev.begin_pass(&frame, &tiles).map_err(e)?;
    dev.generate_rays().map_err(e)?;
    let mut alive = vec![dev.alive_paths().map_err(e)?];
    for _ in 0..frame.max_depth {
        dev.traverse_intersect().map_err(e)?;
        dev.shadow().map_err(e)?;
        dev.shade().map_err(e)?;
        dev.materials().map_err(e)?;
        let n = dev.alive_paths().map_err(e)?;
        alive.push(n);
        if n == 0 {
            break;
        }
    }
    Ok(alive)
}

fn run() -> Result<(), String> {
    let (mut obj, mut s, mut spp) = (None, RenderSettings::default(), 1u32);
    s.width = 512;
    s.height = 384;
    let mut it = std::env::args().skip(1);
    while let Some(a) = it.next() {
        let mut num = |flag: &str| -> Result<u32, String> {
            let v = it.next().ok_or(format!("{flag} needs a value"))?;
            v.parse().map_err(|e| format!("{flag} {v}: {e}"))
        };
        match a.as_str() {
            "--width" => s.width = num("--width")?.max(1),
            "--height" => s.height = num("--height")?.max(1),
            "--spp" => spp = num("--spp")?.max(1),
            "--max-depth" => s.max_depth = num("--max-depth")?.max(1),
            "--shadow-rays" => s.shadow_rays = num("--shadow-rays")?.max(1),
            "-h" | "--help" => {
                println!("lane_census [SCENE.obj] [--width W --height H] [--spp N] [--max-depth N] [--shadow-rays N]");
                return Ok(());
            }
            _ if a.starts_with("--") => return Err(format!("unknown flag {a}")),
            _ => obj = Some(a),
        }
    }
    let loaded = match &obj {
        Some(p) => {
            candela_io::load_obj(std::path::Path::new(p)).map_err(|e| format!("{p}: {e}"))?
        }
        None => candela_io::builtin_scene(),
    };
    let scene =
        PreparedScene::new(&loaded.scene, &KdParams::default()).map_err(|e| e.to_string())?;
    let mut dev = CpuDevice::new(0);
    dev.load_scene(&scene).map_err(|e| e.to_string())?;
    let pt = census(
        &mut dev,
        &scene,
        &RenderSettings {
            mode: RenderMode::Pt,
            ..s
        },
        spp,
    )?;
    let hy = census(
        &mut dev,
        &scene,
        &RenderSettings {
            mode: RenderMode::Hybrid,
            ..s
        },
        spp,
    )?;
    println!(
        "{}, {}x{}, {spp} spp: live paths after each bounce",
        obj.as_deref().unwrap_or("built-in cornell-teapot"),
        s.width,
        s.height
    );
    println!("{:>6} {:>10} {:>10}", "bounce", "pt", "hybrid");
    for b in 0..pt.len().max(hy.len()) {
        let cell = |v: &[u32]| v.get(b).map_or(String::from("-"), |n| n.to_string());
        println!("{b:>6} {:>10} {:>10}", cell(&pt), cell(&hy));
    }
    Ok(())
}
