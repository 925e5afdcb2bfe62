//! `candela render`.

use std::path::Path;

use candela_core::device::{Device, TraversalMode};
use candela_core::driver::{self, RenderSettings, StopReason};
use candela_core::tiles::TileSize;

use crate::args::{self, Mode, RenderArgs, Traversal};
use crate::progress::CliHost;
use crate::scene_setup;
use crate::stats::{to_json, Value};

/// Checks that `path` names an image format we write.
pub fn check_output(path: &Path) -> Result<(), String> {
    match path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
    {
        Some(e) if e == "exr" || e == "png" => Ok(()),
        _ => Err(format!(
            "-o {}: the output must end in .exr or .png",
            path.display()
        )),
    }
}

/// Runs `candela render`.
pub fn run(a: RenderArgs) -> Result<(), String> {
    let (min_spp, max_spp) = args::spp_range(a.min_spp, a.max_spp)?;
    check_output(&a.output)?;
    let total = std::time::Instant::now();
    let setup = scene_setup::load(a.scene.as_deref(), &a.camera, a.threads)?;
    for w in &setup.warnings {
        eprintln!("candela: warning: {w}");
    }
    let cache = a.cache.settings(a.backend)?;
    let mut device = crate::device_choice::open(a.backend, a.threads, &a.wgpu)?;
    device.load_scene(&setup.scene).map_err(|e| e.to_string())?;
    let settings = RenderSettings {
        width: setup.width,
        height: setup.height,
        tile_size: if a.tile_size == 8 {
            TileSize::Eight
        } else {
            TileSize::Sixteen
        },
        seed: a.seed,
        max_depth: a.max_depth,
        shadow_rays: a.shadow_rays.unwrap_or(a.mode.default_shadow_rays()),
        cache,
        mode: a.mode.render_mode(),
        error: a.error,
        min_spp,
        max_spp,
        time_limit: a.time_limit.map(|t| t as f64),
        traversal: match a.traversal {
            Traversal::Merged => TraversalMode::Merged,
            Traversal::Split => TraversalMode::Split,
        },
        ..RenderSettings::default()
    };
    let mut host = CliHost::new(a.quiet, a.threads);
    let (image, stats) = driver::render(&mut device, &setup.scene, &settings, &mut host)
        .map_err(|e| e.to_string())?;
    host.finish();
    candela_io::write_image(&a.output, image.width, image.height, &image.pixels)
        .map_err(|e| format!("-o {}: {e}", a.output.display()))?;
    let how = match stats.stop {
        StopReason::Converged => "converged",
        StopReason::TimeLimit => "time limit",
        StopReason::Interrupted => "interrupted",
    };
    if !a.quiet {
        // The cache's share of the estimate, in hybrid mode: noise more samples cannot reduce.
        let cache = if a.mode == Mode::Hybrid {
            format!(", of it the cache {:.2e}", stats.cache_error_estimate)
        } else {
            String::new()
        };
        eprintln!(
            "candela: wrote {} ({}x{}, {:.1} spp mean, {} passes, {:.2} s render, {:.1} Mrays/s, estimated relMSE {:.2e}{cache}, {how})",
            a.output.display(),
            image.width,
            image.height,
            stats.spp_mean,
            stats.passes,
            stats.render_s,
            stats.rays as f64 / stats.render_s.max(1e-9) / 1e6,
            stats.error_estimate
        );
    }
    if let Some(p) = &a.stats {
        let info = device.info();
        let json = to_json(&[
            ("backend", Value::Str(info.backend.into())),
            ("device", Value::Str(info.name)),
            (
                "mode",
                Value::Str(
                    if a.mode == Mode::Hybrid {
                        "hybrid"
                    } else {
                        "pt"
                    }
                    .into(),
                ),
            ),
            ("width", Value::Num(image.width as f64)),
            ("height", Value::Num(image.height as f64)),
            ("triangles", Value::Num(setup.scene.triangle_count() as f64)),
            ("time_s", Value::Num(total.elapsed().as_secs_f64())),
            ("build_s", Value::Num(setup.build_s)),
            ("cache_s", Value::Num(stats.cache_s)),
            ("cache_gbuffer_s", Value::Num(stats.cache_gbuffer_s)),
            ("cache_placement_s", Value::Num(stats.cache_placement_s)),
            ("cache_gather_s", Value::Num(stats.cache_gather_s)),
            ("cache_records_s", Value::Num(stats.cache_records_s)),
            ("cache_coverage_s", Value::Num(stats.cache_coverage_s)),
            ("cache_upload_s", Value::Num(stats.cache_upload_s)),
            ("cache_refine_s", Value::Num(stats.cache_refine_s)),
            ("cache_refine_factor", Value::Num(stats.cache_refine_factor)),
            ("render_s", Value::Num(stats.render_s)),
            ("rays", Value::Num(stats.rays as f64)),
            (
                "rays_per_s",
                Value::Num(stats.rays as f64 / stats.render_s.max(1e-9)),
            ),
            ("spp_mean", Value::Num(stats.spp_mean)),
            ("spp_max", Value::Num(stats.spp_max as f64)),
            ("passes", Value::Num(stats.passes as f64)),
            ("tiles", Value::Num(stats.tiles as f64)),
            ("error_estimate", Value::Num(stats.error_estimate)),
            (
                "cache_error_estimate",
                Value::Num(stats.cache_error_estimate),
            ),
            ("max_tile_error", Value::Num(stats.max_tile_error as f64)),
            ("cache_scale", Value::Num(stats.cache_scale as f64)),
            ("cache_points", Value::Num(stats.cache_points as f64)),
            (
                "cache_gather_rays",
                Value::Num(stats.cache_gather_rays as f64),
            ),
            (
                "cache_refined_points",
                Value::Num(stats.cache_refined_points as f64),
            ),
            (
                "cache_probe_shrunk",
                Value::Num(stats.cache_probe_shrunk as f64),
            ),
            ("cache_misses", Value::Num(stats.cache_misses as f64)),
            ("cache_hits", Value::Num(stats.cache_hits as f64)),
            ("invalid_samples", Value::Num(stats.invalid_samples as f64)),
            ("stop", Value::Str(how.into())),
            ("seed", Value::Num(a.seed as f64)),
            ("error_threshold", Value::Num(a.error as f64)),
        ]);
        std::fs::write(p, json).map_err(|e| format!("--stats {}: {e}", p.display()))?;
    }
    Ok(())
}
