//! `candela bench`: renders at a ladder of error thresholds (adaptive) or fixed sample counts,
//! measures each image against a reference, and writes the speed-against-error table
//! (`PREFIX.csv`) and its plot (`PREFIX.png`, see [`crate::plot`]).
//!
//! Each point also says how honest the stopping rule is: the renderer's own relMSE estimate
//! (from the odd/even halves, variance only) over the relMSE measured against the reference.
//! A ratio near 1 means the threshold stops where it should; below 1 the estimate is optimistic
//! (bias, or reference noise, that the halves cannot see).

use std::fmt::Write as _;
use std::path::PathBuf;

/// The threshold ladder when neither `--thresholds` nor `--spp` is given.
const DEFAULT_THRESHOLDS: [f32; 6] = [0.4, 0.2, 0.1, 0.05, 0.025, 0.0125];

use candela_core::device::Device;
use candela_core::driver::{self, ClockHost, Host, RenderSettings, StopReason};
use candela_core::metrics;
use candela_core::parallel::Join;
use candela_cpu::ThreadJoin;

use crate::args::{self, BenchArgs, Mode};
use crate::scene_setup;

/// One measured point.
#[derive(Clone, Debug)]
pub struct Point {
    /// "threshold" or "spp".
    pub kind: &'static str,
    /// The ladder value (error threshold or spp).
    pub value: f64,
    /// Seed.
    pub seed: u32,
    /// Render seconds.
    pub time_s: f64,
    /// Mean spp.
    pub spp_mean: f64,
    /// Rays traced.
    pub rays: u64,
    /// Measured errors.
    pub err: metrics::ImageError,
    /// The renderer's own relMSE estimate.
    pub estimated: f64,
}

/// Seconds of untimed warm-up renders before a ladder (at least one render).
const WARM_UP_S: f64 = 1.0;

/// Time at which a log-log interpolation of (time, relMSE) first reaches `target`.
pub fn time_to(points: &[(f64, f64)], target: f64) -> Option<f64> {
    let mut p: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(t, e)| *t > 0.0 && *e > 0.0)
        .collect();
    p.sort_by(|a, b| a.0.total_cmp(&b.0));
    for w in p.windows(2) {
        let ((t0, e0), (t1, e1)) = (w[0], w[1]);
        if e0 >= target && e1 <= target {
            if e0 == e1 {
                return Some(t0);
            }
            let f = (target.ln() - e0.ln()) / (e1.ln() - e0.ln());
            return Some((t0.ln() + f * (t1.ln() - t0.ln())).exp());
        }
    }
    p.first().filter(|(_, e)| *e <= target).map(|(t, _)| *t)
}

/// Runs `candela bench`.
pub fn run(a: BenchArgs) -> Result<(), String> {
    let (min_spp, max_spp) = args::spp_range(a.min_spp, a.max_spp)?;
    // The image error already names the file.
    let (rw, rh, reference) =
        candela_io::read_exr(&a.reference).map_err(|e| format!("--reference: {e}"))?;
    let setup = scene_setup::load(a.scene.as_deref(), &a.camera, a.threads)?;
    let (w, h) = (setup.width, setup.height);
    let reference = if (rw, rh) == (w, h) {
        reference
    } else if rw % w == 0 && rh % h == 0 && rw / w == rh / h {
        metrics::downsample_box(rw, rh, &reference, rw / w).2
    } else {
        return Err(format!(
            "--reference {}: {rw}x{rh} is not an integer multiple of the render size {w}x{h}",
            a.reference.display()
        ));
    };
    let compare = a
        .compare
        .as_deref()
        .map(crate::plot::read_compare_csv)
        .transpose()?
        .unwrap_or_default();
    let cache = a.cache.settings(a.backend)?;
    let mut device = crate::device_choice::open(a.backend, a.threads, &a.wgpu)?;
    device.load_scene(&setup.scene).map_err(|e| e.to_string())?;
    let info = device.info();
    let ladder = ladder(&a.thresholds, &a.spp);
    // The render settings of one ladder step (`kind` "threshold" or "spp") and seed.
    let settings = |kind: &str, value: f64, seed: u32| {
        let mut s = RenderSettings {
            width: w,
            height: h,
            seed,
            shadow_rays: a.shadow_rays.unwrap_or(a.mode.default_shadow_rays()),
            cache,
            mode: a.mode.render_mode(),
            min_spp,
            max_spp,
            time_limit: a.time_limit.map(|t| t as f64),
            ..RenderSettings::default()
        };
        if kind == "threshold" {
            s.error = value as f32;
        } else {
            s.min_spp = value as u32;
            s.max_spp = value as u32;
        }
        s
    };
    // One host for every render: its worker threads start here, outside the timed renders.
    let mut host = BenchHost::new(a.threads);
    // Untimed 1-spp renders first, for at least WARM_UP_S: pipeline creation and first-use
    // allocations are a per-process cost, which would otherwise land on the first ladder step
    // alone, and a GPU idles at a low clock until it has been busy for a while (an H200 at
    // 345 MHz before, 1155 MHz after half a second of renders: BENCHMARKS §6, session 17).
    if let Some(&(kind, _)) = ladder.first() {
        let mut warm = settings(kind, 1.0, 1);
        (warm.min_spp, warm.max_spp, warm.error) = (1, 1, 0.0);
        let t = std::time::Instant::now();
        let mut renders = 0;
        while renders == 0 || t.elapsed().as_secs_f64() < WARM_UP_S {
            driver::render(&mut device, &setup.scene, &warm, &mut host)
                .map_err(|e| e.to_string())?;
            renders += 1;
        }
        eprintln!(
            "warm-up: {renders} 1-spp renders, {:.3} s (not counted)",
            t.elapsed().as_secs_f64()
        );
    }
    let mut points = Vec::new();
    for &(kind, value) in &ladder {
        for seed in 0..a.seeds {
            let s = settings(kind, value, seed + 1);
            let t = std::time::Instant::now();
            let (img, stats) = driver::render(&mut device, &setup.scene, &s, &mut host)
                .map_err(|e| e.to_string())?;
            let time_s = t.elapsed().as_secs_f64();
            let err = metrics::compare(&img.pixels, &reference);
            // Hybrid mode: the cache's frozen share of the estimate, and the balanced
            // refinement's rounds a record where it decided.
            let cache = if a.mode == Mode::Hybrid {
                let refine = if stats.cache_refine_factor > 0.0 {
                    format!(
                        ", refined ×{:.2} in {:.2} s",
                        stats.cache_refine_factor, stats.cache_refine_s
                    )
                } else {
                    String::new()
                };
                format!(", cache {:.3e}{refine}", stats.cache_error_estimate)
            } else {
                String::new()
            };
            eprintln!(
                "{kind} {value:<8} seed {} : {time_s:>8.3} s, {:>7.1} spp, relMSE {:.3e} (estimated {:.3e}, ×{:.2}{cache}){}",
                seed + 1,
                stats.spp_mean,
                err.relmse,
                stats.error_estimate,
                stats.error_estimate / err.relmse,
                if stats.stop == StopReason::TimeLimit { ", time limit" } else { "" }
            );
            points.push(Point {
                kind,
                value,
                seed: seed + 1,
                time_s,
                spp_mean: stats.spp_mean,
                rays: stats.rays,
                err,
                estimated: stats.error_estimate,
            });
        }
    }
    let mut csv = String::from(
        "backend,mode,kind,threshold,seed,time_s,spp_mean,rays,relmse,rmse,mae,estimated_error,estimate_ratio,device,build_s\n",
    );
    for p in &points {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{:.4},{:.2},{},{:.6e},{:.6e},{:.6e},{:.6e},{:.4},\"{}\",{:.4}",
            info.backend,
            if a.mode == Mode::Hybrid {
                "hybrid"
            } else {
                "pt"
            },
            p.kind,
            p.value,
            p.seed,
            p.time_s,
            p.spp_mean,
            p.rays,
            p.err.relmse,
            p.err.rmse,
            p.err.mae,
            p.estimated,
            p.estimated / p.err.relmse,
            info.name,
            setup.build_s
        );
    }
    let csv_path = PathBuf::from(format!("{}.csv", a.output.display()));
    std::fs::write(&csv_path, csv).map_err(|e| format!("-o {}: {e}", csv_path.display()))?;
    let mode = if a.mode == Mode::Hybrid {
        "hybrid"
    } else {
        "pt"
    };
    let mut curves = Vec::new();
    for kind in ["threshold", "spp"] {
        let pts: Vec<(f64, f64)> = points
            .iter()
            .filter(|p| p.kind == kind)
            .map(|p| (p.time_s, p.err.relmse))
            .collect();
        if pts.is_empty() {
            continue;
        }
        curves.push(crate::plot::Curve {
            label: format!("{} {mode} {kind}", info.backend),
            points: mean_per_value(&points, kind),
        });
        let mut ratios: Vec<f64> = points
            .iter()
            .filter(|p| p.kind == kind)
            .map(|p| p.estimated / p.err.relmse)
            .filter(|r| r.is_finite())
            .collect();
        ratios.sort_by(f64::total_cmp);
        if let (Some(lo), Some(hi)) = (ratios.first(), ratios.last()) {
            eprintln!(
                "{kind} ladder: estimated/measured relMSE median {:.2} (range {lo:.2}–{hi:.2})",
                ratios[ratios.len() / 2]
            );
        }
        let fmt = |t: Option<f64>| t.map_or("not reached".to_string(), |t| format!("{t:.2} s"));
        eprintln!(
            "{kind} ladder: time to relMSE 1e-2 {}, 1e-3 {}, 1e-4 {}",
            fmt(time_to(&pts, 1e-2)),
            fmt(time_to(&pts, 1e-3)),
            fmt(time_to(&pts, 1e-4))
        );
    }
    let png_path = PathBuf::from(format!("{}.png", a.output.display()));
    let legend = crate::plot::write_png(&png_path, &curves, &compare)
        .map_err(|e| format!("-o {}: {e}", png_path.display()))?;
    eprintln!(
        "wrote {} and {} ({})",
        csv_path.display(),
        png_path.display(),
        legend.join("; ")
    );
    Ok(())
}

/// The curve of one ladder kind: per ladder value, the mean time and mean relMSE over seeds.
fn mean_per_value(points: &[Point], kind: &str) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64, f64, u32)> = Vec::new(); // value, Σtime, Σrelmse, n
    for p in points.iter().filter(|p| p.kind == kind) {
        match out.iter_mut().find(|o| o.0 == p.value) {
            Some(o) => {
                o.1 += p.time_s;
                o.2 += p.err.relmse;
                o.3 += 1;
            }
            None => out.push((p.value, p.time_s, p.err.relmse, 1)),
        }
    }
    out.iter()
        .map(|&(_, t, e, n)| (t / n as f64, e / n as f64))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_in_log_log() {
        let pts = [(1.0, 1e-2), (10.0, 1e-3), (100.0, 1e-4)];
        assert!((time_to(&pts, 1e-3).unwrap() - 10.0).abs() < 1e-9);
        assert!((time_to(&pts, 10f64.powf(-2.5)).unwrap() - 10f64.sqrt()).abs() < 1e-9);
        assert_eq!(time_to(&pts, 1e-5), None);
    }
}

/// The points to render: the given thresholds, then the given sample counts; with neither, the
/// default threshold ladder.
fn ladder(thresholds: &[f32], spp: &[u32]) -> Vec<(&'static str, f64)> {
    let thresholds: &[f32] = if thresholds.is_empty() && spp.is_empty() {
        &DEFAULT_THRESHOLDS
    } else {
        thresholds
    };
    thresholds
        .iter()
        .map(|&t| ("threshold", t as f64))
        .chain(spp.iter().map(|&s| ("spp", s as f64)))
        .collect()
}

#[cfg(test)]
mod ladder_tests {
    use super::*;

    #[test]
    fn spp_alone_renders_no_threshold_points() {
        assert_eq!(ladder(&[], &[4, 8]), vec![("spp", 4.0), ("spp", 8.0)]);
    }

    #[test]
    fn neither_gives_the_default_thresholds_and_both_give_both() {
        assert_eq!(ladder(&[], &[]).len(), DEFAULT_THRESHOLDS.len());
        assert_eq!(
            ladder(&[0.5], &[2]),
            vec![("threshold", 0.5f32 as f64), ("spp", 2.0)]
        );
    }
}

/// The bench's host: a clock, and threads for the cache phase's host-side steps (as the render
/// command's host has).
struct BenchHost {
    clock: ClockHost,
    join: ThreadJoin,
}

impl BenchHost {
    fn new(threads: usize) -> BenchHost {
        BenchHost {
            clock: ClockHost::new(),
            join: ThreadJoin::new(threads),
        }
    }
}

impl Host for BenchHost {
    fn now(&self) -> f64 {
        self.clock.now()
    }
    fn join(&self) -> &dyn Join {
        &self.join
    }
}
