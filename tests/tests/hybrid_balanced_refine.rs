//! The balanced gather refinement (`RefineSchedule::Balanced`, the default): the render decides
//! the cache's extra gather rounds once every tile has two samples, from the film's error
//! against the cache's frozen error and the cost of each in rays.
//!
//! - A short render gathers no extra round: its image is bit for bit the one of a cache phase
//!   that refines nothing (the same first round, the same random streams), and it traces no
//!   direct-light probe (the cache phase that weighs its records upfront traces one per light
//!   sample, at most `DIRECT_PROBE_SAMPLES` a record).
//! - A long render gathers them: the cache's frozen noise falls by about the predicted ratio,
//!   the difference between two seeds falls with it, and the error estimate still explains that
//!   difference.
//!
//! On every backend (the CPU with both traversals, and the wgpu backend where a device exists).

use candela_core::driver::cache_phase::DIRECT_PROBE_SAMPLES;
use candela_core::driver::{CacheSettings, RefineSchedule, RenderMode, RenderSettings};
use candela_core::irradiance::RefineParams;
use candela_core::scene::{Material, PreparedScene};
use candela_core::Vec3;
use candela_tests::harness::for_each_backend;
use candela_tests::relmse_between;
use candela_tests::scenes::{fixed_spp, lit_room};

const W: u32 = 96;
const H: u32 = 72;

/// A noisy cache (32 gather rays a record), so that a long render has frozen noise to remove.
fn settings(spp: u32, seed: u32, schedule: RefineSchedule, tolerance: f32) -> RenderSettings {
    RenderSettings {
        mode: RenderMode::Hybrid,
        cache: CacheSettings {
            strata: (4, 8),
            refine: RefineParams {
                tolerance,
                max_rounds: 8,
            },
            refine_schedule: schedule,
            ..CacheSettings::default()
        },
        ..fixed_spp(W, H, spp, seed)
    }
}

/// The balanced schedule, and the same first round refined by nothing: an upfront tolerance no
/// record misses keeps one round everywhere, with the same streams and direct-light probes.
fn balanced(spp: u32, seed: u32) -> RenderSettings {
    settings(spp, seed, RefineSchedule::Balanced, 0.03)
}
fn unrefined(spp: u32, seed: u32) -> RenderSettings {
    settings(spp, seed, RefineSchedule::Upfront, 1e6)
}

fn scene() -> PreparedScene {
    lit_room(
        Material::lambert(Vec3::splat(0.7)),
        8.0,
        Vec3::new(0.0, -0.3, 0.0),
        70.0,
    )
}

#[test]
fn a_short_render_gathers_no_extra_round() {
    let scene = scene();
    for_each_backend(|be| {
        let (a, sa) = be.render(&scene, &balanced(4, 1));
        let (b, sb) = be.render(&scene, &unrefined(4, 1));
        eprintln!(
            "{}: factor {:.2}, refined {}, rays {} / {}",
            be.name(),
            sa.cache_refine_factor,
            sa.cache_refined_points,
            sa.rays,
            sb.rays
        );
        assert!(sa.cache_refine_factor >= 1.0, "{}: a decision", be.name());
        assert_eq!(sa.cache_refined_points, 0, "{}", be.name());
        assert_eq!(sa.cache_refine_s, 0.0, "{}", be.name());
        // The same rays in the passes; the cache's differ by the upfront phase's probes (which
        // `trace` does not add to the device's ray count).
        assert_eq!(sa.rays, sb.rays, "{}: the same rays", be.name());
        let probes = sb.cache_gather_rays - sa.cache_gather_rays;
        assert!(probes > 0, "{}: the upfront phase probes", be.name());
        assert!(
            probes <= DIRECT_PROBE_SAMPLES as u64 * sb.cache_points as u64,
            "{}: {probes} probe rays for {} records",
            be.name(),
            sb.cache_points
        );
        assert!(a.pixels == b.pixels, "{}: the same image", be.name());
    });
}

#[test]
fn a_long_render_refines_and_its_estimate_still_holds() {
    let scene = scene();
    for_each_backend(|be| {
        let spp = 64;
        let (a, sa) = be.render(&scene, &balanced(spp, 1));
        let (b, sb) = be.render(&scene, &balanced(spp, 2));
        let (c, sc) = be.render(&scene, &unrefined(spp, 1));
        let (d, sd) = be.render(&scene, &unrefined(spp, 2));
        let refined = relmse_between(&a.pixels, &b.pixels);
        let plain = relmse_between(&c.pixels, &d.pixels);
        let estimated = sa.error_estimate + sb.error_estimate;
        let cache = sa.cache_error_estimate + sb.cache_error_estimate;
        let cache_plain = sc.cache_error_estimate + sd.cache_error_estimate;
        eprintln!(
            "{}: factor {:.2} / {:.2}, refined {} of {} records; between seeds {refined:.3e} \
             refined, {plain:.3e} not; estimated {estimated:.3e} (×{:.2}); cache {cache:.3e} \
             against {cache_plain:.3e}",
            be.name(),
            sa.cache_refine_factor,
            sb.cache_refine_factor,
            sa.cache_refined_points,
            sa.cache_points,
            estimated / refined
        );
        assert!(sa.cache_refine_factor >= 2.0, "{}: refines", be.name());
        assert!(
            sa.cache_refined_points > sa.cache_points / 2,
            "{}",
            be.name()
        );
        assert!(
            sa.cache_gather_rays > 2 * sc.cache_gather_rays,
            "{}",
            be.name()
        );
        assert!(
            cache < 0.5 * cache_plain,
            "{}: the frozen noise falls ({cache:.3e} against {cache_plain:.3e})",
            be.name()
        );
        assert!(
            refined < 0.7 * plain,
            "{}: seeds differ less ({refined:.3e} against {plain:.3e})",
            be.name()
        );
        let ratio = estimated / refined;
        assert!(
            (0.7..1.4).contains(&ratio),
            "{}: estimated {estimated:.3e} against {refined:.3e} between seeds",
            be.name()
        );
    });
}
