//! The driver's host-side work lent to the host's threads (`Host::join`): the film's two error
//! estimates, its resolve into an image and the cache phase's direct-light probe rays give the
//! same values, bit for bit, whatever the thread count, and the estimates and the resolve still
//! say what they mean (the plain per-pixel definitions, edge tiles cut by the image border).

use candela_core::convergence::error::{pixel_cache_relmse, pixel_relmse_estimate};
use candela_core::convergence::FilmPixel;
use candela_core::device::Device;
use candela_core::driver::{
    cache_relmse_estimate, cache_relmse_estimate_with, direct_probe_rays_with, relmse_estimate,
    relmse_estimate_with, render, resolve, resolve_with, RenderMode, RenderSettings, SilentHost,
};
use candela_core::irradiance::{place_points, GBufferTexel};
use candela_core::parallel::{Join, Serial};
use candela_core::sampling::rng::{pcg_hash, to_unit_float};
use candela_core::scene::PreparedScene;
use candela_core::tiles::{TileGrid, TileSize};
use candela_cpu::{CpuDevice, ThreadJoin};
use candela_tests::harness::{begin_frame, ThreadedHost};

/// The built-in scene, prepared.
fn builtin() -> PreparedScene {
    let loaded = candela_io::builtin_scene();
    PreparedScene::new(&loaded.scene, &Default::default()).expect("built-in scene")
}

/// A 37×23 film in 8×8 tiles (edge tiles cut on both axes), sums from a hash, counters 0..6.
fn film() -> (TileGrid, Vec<FilmPixel>, Vec<u32>) {
    let grid = TileGrid::new(37, 23, TileSize::Eight);
    let mut s = 11u32;
    let mut u = || {
        s = pcg_hash(s);
        to_unit_float(s)
    };
    let film = (0..grid.slot_count())
        .map(|_| FilmPixel {
            odd: [u() * 3.0, u(), u() * 0.1, u() * 0.05],
            even: [u() * 3.0, u(), u() * 0.1, u() * 0.05],
        })
        .collect();
    let counters = (0..grid.tile_count()).map(|t| t % 7).collect();
    (grid, film, counters)
}

/// The mean of `f` over the image's pixels where it is finite, pixel by pixel.
fn plain_mean(
    grid: &TileGrid,
    film: &[FilmPixel],
    counters: &[u32],
    f: fn(&FilmPixel, u32) -> f32,
) -> f64 {
    let (mut sum, mut count) = (0.0f64, 0usize);
    for y in 0..grid.height {
        for x in 0..grid.width {
            let n = counters[((y / 8) * grid.tiles_x + x / 8) as usize];
            let e = f(&film[grid.slot_of(x, y)], n);
            if e.is_finite() {
                sum += e as f64;
                count += 1;
            }
        }
    }
    sum / count as f64
}

#[test]
fn film_estimates_and_resolve_do_not_depend_on_threads() {
    let (grid, film, counters) = film();
    let threads = ThreadJoin::new(4);
    for join in [&Serial as &dyn Join, &threads] {
        let e = relmse_estimate_with(&grid, &film, &counters, join);
        let c = cache_relmse_estimate_with(&grid, &film, &counters, join);
        assert_eq!(
            e.to_bits(),
            relmse_estimate(&grid, &film, &counters).to_bits()
        );
        assert_eq!(
            c.to_bits(),
            cache_relmse_estimate(&grid, &film, &counters).to_bits()
        );
        let want_e = plain_mean(&grid, &film, &counters, pixel_relmse_estimate);
        let want_c = plain_mean(&grid, &film, &counters, pixel_cache_relmse);
        assert!((e - want_e).abs() <= 1e-12 * want_e, "{e} against {want_e}");
        assert!((c - want_c).abs() <= 1e-12 * want_c, "{c} against {want_c}");
        let img = resolve_with(&grid, &film, &counters, join);
        assert_eq!(img, resolve(&grid, &film, &counters));
        assert_eq!(img.pixels.len(), 37 * 23);
        for y in 0..grid.height {
            for x in 0..grid.width {
                let n = counters[((y / 8) * grid.tiles_x + x / 8) as usize];
                let want = film[grid.slot_of(x, y)].mean(n).to_array();
                assert_eq!(
                    img.pixels[(y * grid.width + x) as usize],
                    want,
                    "pixel {x},{y}"
                );
            }
        }
    }
}

#[test]
fn direct_probe_rays_do_not_depend_on_threads() {
    let scene = builtin();
    let s = RenderSettings {
        width: 160,
        height: 120,
        mode: RenderMode::Hybrid,
        ..RenderSettings::default()
    };
    let mut dev = CpuDevice::new(1);
    dev.load_scene(&scene).unwrap();
    begin_frame(&mut dev, &scene, &s);
    let mut gbuf = vec![GBufferTexel::MISS; 160 * 120];
    dev.gbuffer(&mut gbuf).unwrap();
    let points = place_points(&gbuf, 160, 120, &s.cache.placement, s.seed);
    assert!(
        points.len() > 300,
        "{} points: too few for several pieces",
        points.len()
    );
    let (rays, gains) = direct_probe_rays_with(&scene, s.seed, &points, &Serial);
    assert!(rays.len() > points.len(), "{} probe rays", rays.len());
    let (rays4, gains4) = direct_probe_rays_with(&scene, s.seed, &points, &ThreadJoin::new(4));
    assert_eq!(gains, gains4);
    assert_eq!(rays, rays4);
    // Each point's probes in order: point indices never decrease.
    assert!(gains.windows(2).all(|w| w[0].0 <= w[1].0));
}

/// A whole hybrid render (cache phase, balanced refinement's hold, the end's estimates and
/// resolve) with a threaded host gives the serial host's image and estimates.
#[test]
fn hybrid_render_does_not_depend_on_host_threads() {
    let scene = builtin();
    let s = RenderSettings {
        width: 48,
        height: 40,
        mode: RenderMode::Hybrid,
        min_spp: 4,
        max_spp: 4,
        ..RenderSettings::default()
    };
    let device = || {
        let mut dev = CpuDevice::new(2);
        dev.load_scene(&scene).unwrap();
        dev
    };
    let (img, stats) = render(&mut device(), &scene, &s, &mut SilentHost).unwrap();
    let mut threaded = ThreadedHost(ThreadJoin::new(4));
    let (img4, stats4) = render(&mut device(), &scene, &s, &mut threaded).unwrap();
    assert_eq!(img, img4);
    assert!(stats.error_estimate.is_finite() && stats.error_estimate > 0.0);
    assert_eq!(
        stats.error_estimate.to_bits(),
        stats4.error_estimate.to_bits()
    );
    assert_eq!(
        stats.cache_error_estimate.to_bits(),
        stats4.cache_error_estimate.to_bits()
    );
    assert_eq!(stats.cache_refine_factor, stats4.cache_refine_factor);
}
