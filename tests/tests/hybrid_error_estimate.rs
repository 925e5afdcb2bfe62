//! The hybrid image's error estimate counts the irradiance cache's frozen noise.
//!
//! Every sample of a pixel reads the same records, so their gather noise is the same in the odd
//! and the even half of the film and the half-difference estimate cannot see it. The records
//! carry their gather's relative standard error, each lookup its interpolated share, and the
//! film sums it per pixel (`RenderStats::cache_error_estimate`). Two renders with different
//! seeds have independent caches and independent samples, so the relMSE between them is the sum
//! of their two estimates. The cache here is made noisy on purpose (32 gather rays a record, no
//! refinement) and the film quiet (32 spp): without the cache term the estimate would explain
//! well under half of the difference.

use candela_core::driver::{CacheSettings, RenderMode, RenderSettings};
use candela_core::irradiance::RefineParams;
use candela_core::scene::Material;
use candela_core::Vec3;
use candela_tests::harness::for_each_backend;
use candela_tests::relmse_between;
use candela_tests::scenes::{fixed_spp, lit_room};

const W: u32 = 96;
const H: u32 = 72;

fn settings(mode: RenderMode, seed: u32) -> RenderSettings {
    RenderSettings {
        mode,
        cache: CacheSettings {
            strata: (4, 8),
            refine: RefineParams::OFF,
            ..CacheSettings::default()
        },
        ..fixed_spp(W, H, 32, seed)
    }
}

#[test]
fn hybrid_error_estimate_predicts_the_difference_between_seeds() {
    let scene = lit_room(
        Material::lambert(Vec3::splat(0.7)),
        8.0,
        Vec3::new(0.0, -0.3, 0.0),
        70.0,
    );
    for_each_backend(|be| {
        let (a, sa) = be.render(&scene, &settings(RenderMode::Hybrid, 1));
        let (b, sb) = be.render(&scene, &settings(RenderMode::Hybrid, 2));
        let measured = relmse_between(&a.pixels, &b.pixels);
        let estimated = sa.error_estimate + sb.error_estimate;
        let cache = sa.cache_error_estimate + sb.cache_error_estimate;
        let ratio = estimated / measured;
        eprintln!(
            "{}: between seeds {measured:.3e}, estimated {estimated:.3e} (×{ratio:.2}), of it the cache {cache:.3e}",
            be.name()
        );
        assert!(
            sa.cache_hits > 10 * sa.cache_misses,
            "the cache misses too often"
        );
        assert!(
            cache > 0.5 * estimated,
            "{}: the cache noise should dominate ({cache:.3e} of {estimated:.3e})",
            be.name()
        );
        assert!(
            (0.7..1.4).contains(&ratio),
            "{}: estimated {estimated:.3e} against {measured:.3e} between seeds",
            be.name()
        );
        // pt has no cache and no cache term.
        let (_, sp) = be.render(&scene, &settings(RenderMode::Pt, 1));
        assert_eq!(sp.cache_error_estimate, 0.0, "{}", be.name());
        assert!(sp.error_estimate > 0.0 && sp.error_estimate.is_finite());
    });
}
