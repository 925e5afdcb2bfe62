//! The furnace of `hard_albedo.rs` in hybrid mode: an inward-facing emitting icosphere of
//! Lambert albedo ρ, seen from inside, whose radiance is `L_e·(1 − ρ^D)/(1 − ρ)` everywhere
//! for maximum depth D. The field is constant, so interpolation adds nothing and what is
//! checked is the cache's share of the light: the gather's depth budget (a record at a first
//! hit holds path lengths 3..D), that the first hit of a gather ray counts no emission (the
//! direct light is the light samples'), the `π` of `E = π·mean L`, and that cache light and
//! light samples are not counted twice.
//!
//! One bias is known and bounded here, not removed: a lookup at a vertex past the first one
//! (after a cache miss fell back to path tracing, or past a mirror) answers with a record
//! gathered for a first hit, so it holds the path lengths one bounce deeper too, up to `D + b`
//! at bounce `b`. One bounce more is `ρ^D·(1 − ρ)/(1 − ρ^D)` of such a sample's light: 1e-10 at
//! ρ = 0.5 and 1.2 % at ρ = 0.95 for the default depth of 32, times the share of samples that
//! look up past their first vertex (≈ 10 % here). It shows in a white room cut at depth 8, where
//! each such lookup is one bounce of eight too bright: +0.45 % over the image (five seeds, +0.30
//! to +0.59 %), +5.5 % without coverage passes, where half the lookups miss.

use candela_core::driver::{RenderMode, RenderSettings};
use candela_tests::harness::{all_finite, for_each_backend, pixel_stats};
use candela_tests::scenes::{self, fixed_spp};

/// Renders the furnace in hybrid mode and checks each channel's mean against the analytic
/// radiance to `tol` (relative): the pixels share cache records, so their spread understates
/// the mean's error and a fixed tolerance stands in for a multiple of it.
fn furnace(rho: f32, le: f32, max_depth: u32, tol: f64) {
    let (scene, want) = scenes::furnace(rho, le, max_depth);
    let settings = RenderSettings {
        max_depth,
        mode: RenderMode::Hybrid,
        ..fixed_spp(32, 24, 8, 7)
    };
    for_each_backend(|be| {
        let (img, stats) = be.render(&scene, &settings);
        let what = format!("{} ρ = {rho}, D = {max_depth}", be.name());
        assert!(all_finite(&img) && stats.invalid_samples == 0, "{what}");
        assert!(
            stats.cache_points > 0 && stats.cache_hits > 0,
            "{what}: no cache"
        );
        if max_depth == 1 {
            assert!(
                img.pixels.iter().all(|p| *p == [le; 3]),
                "{what}: D = 1 is not exactly L_e"
            );
            return;
        }
        for c in 0..3 {
            let (mean, _, _) = pixel_stats(&img, c);
            if c == 0 {
                eprintln!("{what}: mean {mean:.5}, expected {want:.5}");
            }
            assert!(
                (mean / want - 1.0).abs() <= tol,
                "{what}: mean {mean} vs {want} (tolerance {tol})"
            );
        }
    });
}

#[test]
fn hybrid_furnace_matches_the_analytic_radiance() {
    // Measured: +0.03 % (ρ = 0.5) and −0.28 to +0.36 % over five seeds (ρ = 0.95).
    furnace(0.5, 1.0, 32, 0.01);
    furnace(0.95, 0.5, 32, 0.01);
}

#[test]
fn hybrid_furnace_depth_budget() {
    // D = 1: emission only. D = 2: light samples only, the records hold nothing. D = 3: one
    // bounce from the records (measured −0.13 % and −0.10 %).
    furnace(0.95, 0.5, 1, 0.0);
    furnace(0.5, 2.0, 2, 0.01);
    furnace(0.5, 2.0, 3, 0.01);
}

#[test]
fn hybrid_furnace_deep_lookups_stay_within_their_bound() {
    // The bias of the module docs, +0.45 % here: bounded so that it cannot grow unseen.
    furnace(1.0, 0.25, 8, 0.015);
}
