//! Session 13 (a throwaway example, kept here as the record of how BENCHMARKS §6's "share of the
//! candidate weight the plane test removes" was measured; copy it to
//! examples/src/bin/plane_test_share.rs and run
//! `OBJ=../shared/scenes/<scene>/<scene>.obj cargo run --release -p candela-examples --bin
//! plane_test_share`). Builds the hybrid cache of the scene at 512×384 on the CPU, then, for
//! every 4th pixel in x and y, weighs every record at the pixel's G-buffer texel with and
//! without the plane test and prints the share of the weight the test removes.
use candela_core::accel::KdParams;
use candela_core::device::Device;
use candela_core::driver::{self, RenderMode, RenderSettings};
use candela_core::irradiance::{weight, GBufferTexel};
use candela_core::scene::PreparedScene;
use candela_core::tiles::TileGrid;
use candela_cpu::CpuDevice;

fn main() {
    let loaded = match std::env::var("OBJ") {
        Ok(o) => candela_io::load_obj(std::path::Path::new(&o)).expect("OBJ loads"),
        Err(_) => candela_io::builtin_scene(),
    };
    let scene = PreparedScene::new(&loaded.scene, &KdParams::default()).expect("scene");
    let s = RenderSettings {
        width: 512,
        height: 384,
        mode: RenderMode::Hybrid,
        ..RenderSettings::default()
    };
    let (w, h) = (s.width, s.height);
    let mut dev = CpuDevice::new(0);
    dev.load_scene(&scene).expect("load");
    let grid = TileGrid::new(w, h, s.tile_size);
    let frame = driver::frame_params(&scene, &s, &grid);
    let camera = scene.camera.frame(w, h);
    dev.begin_frame(&frame, &camera, grid.slot_count()).expect("frame");
    let (cache, _) = driver::build_cache(&mut dev, &scene, w, h, 1, &s.cache).expect("cache");
    let mut gbuf = vec![GBufferTexel::MISS; (w * h) as usize];
    dev.gbuffer(&mut gbuf).expect("gbuffer");
    let mut without = cache.params;
    without.plane_slope = f32::INFINITY;
    let (mut all, mut removed) = (0.0f64, 0.0f64);
    for y in (0..h).step_by(4) {
        for x in (0..w).step_by(4) {
            let t = gbuf[(y * w + x) as usize];
            if !t.valid() {
                continue;
            }
            for rec in &cache.records {
                let wt = weight(rec, t.p(), t.n(), &without) as f64;
                all += wt;
                if wt > 0.0 && weight(rec, t.p(), t.n(), &cache.params) == 0.0 {
                    removed += wt;
                }
            }
        }
    }
    println!("plane test removes {:.5} of the candidate weight", removed / all);
}
