//! The CPU device's own bounce loop (`CpuDevice::run_bounces`: the traversal stage, then
//! shadow, shade and materials fused lane by lane with one vertex per lane and bounce) gives
//! the same film, tiles and counters, bit for bit, as the stages run one by one
//! (`candela_core::device::step_bounces`), for merged and split traversal, in pt and hybrid mode.

use candela_core::accel::KdParams;
use candela_core::convergence::{FilmPixel, TileRecord};
use candela_core::device::{step_bounces, Device, DeviceCounters, TraversalMode};
use candela_core::driver::{build_cache, RenderMode, RenderSettings};
use candela_core::scene::PreparedScene;
use candela_cpu::CpuDevice;
use candela_tests::harness::begin_frame;

/// Two passes of 2 samples per pixel over every tile of a 64×48 frame of the built-in scene;
/// returns the film as bits, the tiles and the counters.
fn render(
    scene: &PreparedScene,
    mode: RenderMode,
    traversal: TraversalMode,
    fused: bool,
) -> (Vec<u32>, Vec<TileRecord>, DeviceCounters) {
    let settings = RenderSettings {
        width: 64,
        height: 48,
        mode,
        ..RenderSettings::default()
    };
    let mut dev = CpuDevice::new(2);
    dev.load_scene(scene).unwrap();
    let (mut frame, grid) = begin_frame(&mut dev, scene, &settings);
    if mode == RenderMode::Hybrid {
        build_cache(
            &mut dev,
            scene,
            settings.width,
            settings.height,
            settings.seed,
            &settings.cache,
        )
        .unwrap();
    }
    let mut tiles: Vec<TileRecord> = (0..grid.tile_count())
        .map(|i| TileRecord {
            samples: 2,
            ..TileRecord::new(i)
        })
        .collect();
    frame.rays_per_pixel = 2;
    for _pass in 0..2 {
        dev.begin_pass(&frame, &tiles).unwrap();
        dev.generate_rays().unwrap();
        if fused {
            dev.run_bounces(frame.max_depth, traversal).unwrap();
        } else {
            step_bounces(&mut dev, frame.max_depth, traversal).unwrap();
        }
        dev.save().unwrap();
        dev.read_tiles(&mut tiles).unwrap();
    }
    let mut film = vec![FilmPixel::default(); grid.slot_count()];
    dev.read_film(&mut film).unwrap();
    let bits = film
        .iter()
        .flat_map(|p| p.odd.iter().chain(&p.even).map(|x| x.to_bits()))
        .collect();
    (bits, tiles, dev.counters().unwrap())
}

#[test]
fn fused_bounce_loop_equals_the_stages_one_by_one() {
    let loaded = candela_io::builtin_scene();
    let scene = PreparedScene::new(&loaded.scene, &KdParams::default()).unwrap();
    for mode in [RenderMode::Pt, RenderMode::Hybrid] {
        for traversal in [TraversalMode::Merged, TraversalMode::Split] {
            let (film, tiles, counters) = render(&scene, mode, traversal, true);
            let (film_s, tiles_s, counters_s) = render(&scene, mode, traversal, false);
            assert!(
                film.iter().any(|&b| b != 0),
                "{mode:?} {traversal:?}: empty film"
            );
            assert!(film == film_s, "{mode:?} {traversal:?}: films differ");
            assert_eq!(
                tiles
                    .iter()
                    .map(|t| t.max_diff.to_bits())
                    .collect::<Vec<_>>(),
                tiles_s
                    .iter()
                    .map(|t| t.max_diff.to_bits())
                    .collect::<Vec<_>>(),
                "{mode:?} {traversal:?}"
            );
            assert_eq!(counters, counters_s, "{mode:?} {traversal:?}");
            if mode == RenderMode::Hybrid {
                assert!(counters.cache_hits > 0, "{counters:?}");
            }
        }
    }
}
