//! Full renders on the GPU: against the CPU render of the same seed, and against the Mitsuba
//! reference.
//!
//! Why not bit-identical: both backends draw the same random numbers for the same path vertex,
//! and traversal is bit-identical, but `sin`, `cos` and possibly fused multiply-adds round
//! differently on the GPU. A difference of one ulp in a direction can flip a Russian-roulette
//! decision, a dielectric lobe choice or an edge-grazing hit, and then that path (and so its
//! pixel's sample) differs completely. So the test allows a small fraction of pixels to differ
//! by a lot, and requires every other pixel to agree to float rounding.

mod wgpu_common;

use candela_core::device::{Device, TraversalMode};
use candela_core::driver::{self, RenderSettings, SilentHost};
use candela_cpu::CpuDevice;
use candela_tests::{assert_mean_close, data, mean_rgb, relmse};
use candela_wgpu::MergedKernel;
use wgpu_common::{builtin, device, TRAVERSALS};

/// Per-pixel tolerance: |gpu − cpu| <= REL·max(|cpu|, 0.05) per channel.
const REL: f32 = 1e-3;
/// Fraction of pixels allowed beyond it (whole paths that diverged, see the module docs).
const MAX_DIFFERING: f64 = 0.02;

fn settings(spp: u32, seed: u32, traversal: TraversalMode) -> RenderSettings {
    RenderSettings {
        width: 64,
        height: 48,
        seed,
        min_spp: spp,
        max_spp: spp,
        error: 0.0,
        traversal,
        ..RenderSettings::default()
    }
}

#[test]
fn gpu_render_matches_cpu_render_of_the_same_seed() {
    let Some(mut gpu) = device() else { return };
    let scene = builtin();
    let mut cpu = CpuDevice::new(0);
    cpu.load_scene(&scene).unwrap();
    gpu.load_scene(&scene).unwrap();
    let s = settings(8, 3, TraversalMode::Merged);
    let (ci, cs) = driver::render(&mut cpu, &scene, &s, &mut SilentHost).unwrap();
    for (label, mode, kernel) in TRAVERSALS {
        gpu.set_merged_kernel(kernel);
        let s = settings(8, 3, mode);
        let (gi, gs) = driver::render(&mut gpu, &scene, &s, &mut SilentHost).unwrap();
        assert_eq!(gs.passes, cs.passes, "{label}: passes");
        assert_eq!(gs.spp_max, cs.spp_max, "{label}: spp");
        assert_eq!(gs.invalid_samples, 0, "{label}: non-finite samples");
        let mut differing = 0usize;
        let mut exact = 0usize;
        for (c, g) in ci.pixels.iter().zip(&gi.pixels) {
            if c == g {
                exact += 1;
            }
            let bad = (0..3).any(|k| (g[k] - c[k]).abs() > REL * c[k].abs().max(0.05));
            differing += bad as usize;
        }
        let n = ci.pixels.len();
        let frac = differing as f64 / n as f64;
        let rays_rel = (gs.rays as f64 - cs.rays as f64).abs() / cs.rays as f64;
        eprintln!(
            "{label}: {exact}/{n} pixels bit-identical, {differing} beyond tolerance ({:.2} %), rays gpu {} cpu {}, relMSE vs cpu {:.2e}",
            100.0 * frac,
            gs.rays,
            cs.rays,
            relmse(&gi.pixels, &ci.pixels)
        );
        assert!(
            frac <= MAX_DIFFERING,
            "{label}: {differing} of {n} pixels differ"
        );
        assert!(rays_rel < 0.01, "{label}: ray counts differ by {rays_rel}");
    }
}

#[test]
fn gpu_render_matches_mitsuba_reference() {
    let Some(mut gpu) = device() else { return };
    let (w, h, reference) =
        candela_io::read_exr(&data("cornell-teapot/reference-128x96.exr")).unwrap();
    assert_eq!((w, h), (128, 96));
    let scene = builtin();
    gpu.load_scene(&scene).unwrap();
    // Adaptive, as the CPU test, but with a lower sample cap to stay short on lavapipe.
    let s = RenderSettings {
        width: 128,
        height: 96,
        seed: 1,
        min_spp: 32,
        max_spp: 256,
        error: 0.1,
        ..RenderSettings::default()
    };
    let (img, stats) = driver::render(&mut gpu, &scene, &s, &mut SilentHost).unwrap();
    assert_eq!(stats.invalid_samples, 0);
    let e = relmse(&img.pixels, &reference);
    let (m, r) = (mean_rgb(&img.pixels), mean_rgb(&reference));
    eprintln!(
        "{:.1} spp mean, relMSE {e:.3e} (estimated {:.2e}), mean {m:?} vs reference {r:?}",
        stats.spp_mean, stats.error_estimate
    );
    // 256 spp cap: the noise floor is ~3e-4; bias of a few % would show far above 2e-3.
    assert!(e <= 2e-3, "relMSE {e:.3e} > 2e-3");
    assert_mean_close(&img.pixels, &reference, 0.02);
}

/// The indirect-dispatch bounce loop (chunks of 1, 3 and 4 bounces per submission, with stages
/// 4–6 fused into `bounce_tail` or as separate kernels, the fused loop's last paths run to the
/// end by `bounce_finish` or not) does the same arithmetic on the same
/// paths as the stage-by-stage loop that reads the lane count back before every bounce, so the
/// images, pass counts and ray counts are bit-identical (the fused kernel's lane order differs
/// between workgroups, but every path writes its result by id).
#[test]
fn indirect_bounce_loop_matches_stepwise_loop_bit_for_bit() {
    let Some(mut gpu) = device() else { return };
    let scene = builtin();
    gpu.load_scene(&scene).unwrap();
    gpu.set_merged_kernel(MergedKernel::PerRay);
    // max_depth 6 with chunks of 4 also covers a final partial chunk.
    let s = RenderSettings {
        max_depth: 6,
        ..settings(4, 11, TraversalMode::Merged)
    };
    gpu.set_bounce_chunk(0);
    let (step_img, step_stats) = driver::render(&mut gpu, &scene, &s, &mut SilentHost).unwrap();
    // The fused loop hands its last paths to `bounce_finish` once at most `tail` lanes are
    // left: never (0), after some bounces (6000 of the 64×48×4 lanes), from the first bounce
    // (u32::MAX: a megakernel), and by default (these passes are small enough for the first).
    for (fused, tail) in [
        (true, 0),
        (true, 6000),
        (true, u32::MAX),
        (true, candela_wgpu::DEFAULT_TAIL_LANES),
        (false, 0),
    ] {
        gpu.set_fused_tail(fused);
        gpu.set_tail_lanes(tail);
        for chunk in [1, 2, 3, 4] {
            gpu.set_bounce_chunk(chunk);
            gpu.set_host_trace(true);
            let (img, stats) = driver::render(&mut gpu, &scene, &s, &mut SilentHost).unwrap();
            let case = format!("fused {fused}, tail {tail}, chunk {chunk}");
            assert_eq!(stats.rays, step_stats.rays, "{case}: rays");
            assert_eq!(stats.passes, step_stats.passes, "{case}: passes");
            assert!(img.pixels == step_img.pixels, "{case}: images differ");
            // Which loop ran: bounce by bounce, the tail kernel after some, or only the tail.
            let trace = gpu.host_trace().expect("host trace on");
            gpu.set_host_trace(false);
            let count = |label: &str| trace.events.iter().filter(|e| e.label == label).count();
            let (bounces, finish) = (count("bounces"), count("bounce finish"));
            match (fused, tail) {
                (false, _) | (true, 0) => assert_eq!(finish, 0, "{case}"),
                // With longer chunks the lane count arrives too late to stop 6 bounces early.
                (true, 6000) => assert!(
                    bounces > 0 && (chunk > 1 || finish > 0),
                    "{case}: {bounces} {finish}"
                ),
                _ => assert!(bounces == 0 && finish > 0, "{case}: {bounces} {finish}"),
            }
        }
    }
    gpu.set_fused_tail(true);
    gpu.set_tail_lanes(candela_wgpu::DEFAULT_TAIL_LANES);
}

/// Kernel profiling: every kernel of a pt render is timed once per dispatch, with positive GPU
/// time for the traversal, bounce by bounce and as one kernel; or, on an adapter without
/// timestamps, a clear refusal.
#[test]
fn kernel_profiler_times_every_stage_or_refuses_clearly() {
    let Some(mut gpu) = device() else { return };
    let scene = builtin();
    gpu.load_scene(&scene).unwrap();
    gpu.set_merged_kernel(MergedKernel::PerRay);
    if let Err(e) = gpu.set_profiling(true) {
        assert!(e.to_string().contains("TIMESTAMP_QUERY"), "{e}");
        return;
    }
    let s = settings(2, 5, TraversalMode::Merged);
    // Separate stages, then fused (where the device allows `bounce_tail`'s 10 storage buffers,
    // as lavapipe and the discrete GPUs do).
    let separate: &[&str] = &[
        "shadow",
        "shade",
        "materials",
        "compact_scan",
        "compact_scatter",
    ];
    // The bounce loop bounce by bounce (these small passes would otherwise run as the tail
    // kernel alone).
    gpu.set_tail_lanes(0);
    for fused in [false, true] {
        gpu.set_fused_tail(fused);
        gpu.reset_kernel_times();
        let (_, stats) = driver::render(&mut gpu, &scene, &s, &mut SilentHost).unwrap();
        let times = gpu.kernel_times();
        for (k, t) in &times {
            eprintln!(
                "fused {fused}: {k:>32}: {:>4} dispatches, {:.3} ms",
                t.dispatches,
                t.seconds * 1e3
            );
        }
        let find = |name: &str| times.iter().find(|(k, _)| *k == name).map(|(_, t)| *t);
        let get = |name: &str| find(name).unwrap_or_else(|| panic!("{name} not timed: {times:?}"));
        let fused_used = fused && gpu.uses_fused_tail();
        if fused && gpu.limits().max_storage_buffers_per_shader_stage >= 10 {
            assert!(fused_used, "bounce_tail not compiled");
        }
        let stages: &[&str] = if fused_used {
            &["bounce_tail"]
        } else {
            separate
        };
        for name in ["generate", "traverse_intersect", "compact_finish", "save"]
            .iter()
            .chain(stages)
        {
            let t = get(name);
            assert!(t.dispatches >= stats.passes as u64, "{name}: {t:?}");
            assert!(t.seconds.is_finite() && t.seconds >= 0.0, "{name}: {t:?}");
        }
        if fused_used {
            // (The compaction after ray generation still runs the scan kernels.)
            for name in ["shadow", "shade", "materials"] {
                assert!(find(name).is_none(), "fused loop ran {name}");
            }
        }
        assert!(get("traverse_intersect").seconds > 0.0);
    }
    // As one kernel: after ray generation, `bounce_finish` alone traces and shades.
    gpu.set_tail_lanes(candela_wgpu::DEFAULT_TAIL_LANES);
    if gpu.uses_fused_tail() {
        gpu.reset_kernel_times();
        let (_, stats) = driver::render(&mut gpu, &scene, &s, &mut SilentHost).unwrap();
        let times = gpu.kernel_times();
        let find = |name: &str| times.iter().find(|(k, _)| *k == name).map(|(_, t)| *t);
        let finish = find("bounce_finish").expect("bounce_finish timed");
        assert!(finish.dispatches >= stats.passes as u64 && finish.seconds > 0.0);
        for name in ["traverse_intersect", "bounce_tail"] {
            assert!(find(name).is_none(), "the megakernel pass ran {name}");
        }
    }
    gpu.set_profiling(false).unwrap();
}

/// Frames on one device reuse its buffers (only the film and the counters are cleared): a
/// frame rendered after others, of another size and mode, is bit-identical to the same frame
/// on a fresh device.
#[test]
fn a_reused_device_renders_each_frame_as_a_fresh_one() {
    let Some(mut fresh) = device() else { return };
    let Some(mut reused) = device() else { return };
    let scene = builtin();
    fresh.load_scene(&scene).unwrap();
    reused.load_scene(&scene).unwrap();
    let s = settings(4, 21, TraversalMode::Merged);
    let (want, want_stats) = driver::render(&mut fresh, &scene, &s, &mut SilentHost).unwrap();
    let other = RenderSettings {
        width: 40,
        height: 32,
        ..settings(8, 5, TraversalMode::Merged)
    };
    driver::render(&mut reused, &scene, &other, &mut SilentHost).unwrap();
    driver::render(&mut reused, &scene, &s, &mut SilentHost).unwrap();
    let (got, got_stats) = driver::render(&mut reused, &scene, &s, &mut SilentHost).unwrap();
    assert!(got.pixels == want.pixels, "a reused device's frame differs");
    assert_eq!(got_stats.rays, want_stats.rays);
    assert_eq!(got_stats.passes, want_stats.passes);
}

/// `resolve_film` against the host's reduction of the same film read back: after a hybrid
/// render (cache noise in the film's w) of frames with partial tiles, the GPU's image equals
/// `driver::resolve` to float rounding (1e-6 relative), each tile's pixel counts are exact and
/// its two error sums agree to 1e-5 relative, with the tiles' sample counts as the render left
/// them and again with counts of 0 (a black image, no finite relMSE estimate), 1 (none either)
/// and odd counts mixed in. The render's own `error_estimate` (now reduced on the GPU) is the
/// host's from the read-back film to 1e-5.
#[test]
fn gpu_film_resolve_matches_the_host_resolve() {
    use candela_core::convergence::error::{pixel_cache_relmse, pixel_relmse_estimate};
    use candela_core::convergence::{FilmPixel, TileEstimateSums};
    use candela_core::driver::RenderMode;
    use candela_core::tiles::TileGrid;
    let Some(mut gpu) = device() else { return };
    let scene = builtin();
    gpu.load_scene(&scene).unwrap();
    for (w, h, spp) in [(64u32, 48u32, 4u32), (37, 21, 3)] {
        let s = RenderSettings {
            width: w,
            height: h,
            mode: RenderMode::Hybrid,
            shadow_rays: 4,
            ..settings(spp, 9, TraversalMode::Merged)
        };
        let (img, stats) = driver::render(&mut gpu, &scene, &s, &mut SilentHost).unwrap();
        let grid = TileGrid::new(w, h, s.tile_size);
        let tiles = grid.tile_count() as usize;
        let mut film = vec![FilmPixel::default(); grid.slot_count()];
        gpu.read_film(&mut film).unwrap();
        // Every tile took the same count (the doubling passes may overshoot `spp`).
        assert_eq!(stats.spp_mean, stats.spp_max as f64);
        let rendered = vec![stats.spp_max; tiles];
        let host_error = driver::relmse_estimate(&grid, &film, &rendered)
            + driver::cache_relmse_estimate(&grid, &film, &rendered);
        assert!(
            (stats.error_estimate - host_error).abs() <= 1e-5 * host_error,
            "{w}x{h}: error estimate {} against the host's {host_error}",
            stats.error_estimate
        );
        let mixed: Vec<u32> = (0..tiles as u32)
            .map(|t| [0, 1, spp, 2, 5][t as usize % 5])
            .collect();
        for (k, counters) in [rendered, mixed].into_iter().enumerate() {
            let mut got = vec![[0.0f32; 3]; (w * h) as usize];
            let mut sums = vec![TileEstimateSums::default(); tiles];
            assert!(gpu
                .resolve_film(&counters, Some(&mut got), &mut sums)
                .unwrap());
            // The render's image is this same reduction.
            assert!(
                k > 0 || got == img.pixels,
                "{w}x{h}: the render's image differs"
            );
            let want = driver::resolve(&grid, &film, &counters);
            for (i, (g, c)) in got.iter().zip(&want.pixels).enumerate() {
                for k in 0..3 {
                    assert!(
                        (g[k] - c[k]).abs() <= 1e-6 * c[k].abs() + 1e-12,
                        "{w}x{h} pixel {i}: {g:?} against {c:?}"
                    );
                }
            }
            for (t, got) in sums.iter().enumerate() {
                let n = counters[t];
                let mut want = TileEstimateSums::default();
                let (mut fs, mut cs) = (0.0f64, 0.0f64);
                for m in 0..grid.size.pixels() {
                    if grid.pixel_of(t as u32, m).is_some() {
                        let px = &film[t * grid.size.pixels() as usize + m as usize];
                        let e = pixel_relmse_estimate(px, n);
                        if e.is_finite() {
                            fs += e as f64;
                            want.relmse_pixels += 1;
                        }
                        cs += pixel_cache_relmse(px, n) as f64;
                        want.cache_pixels += 1;
                    }
                }
                assert_eq!(
                    (got.relmse_pixels, got.cache_pixels),
                    (want.relmse_pixels, want.cache_pixels),
                    "{w}x{h} tile {t} (n = {n})"
                );
                assert!(
                    (got.relmse_sum as f64 - fs).abs() <= 1e-5 * fs + 1e-12,
                    "{w}x{h} tile {t}: relMSE sum {} against {fs}",
                    got.relmse_sum
                );
                assert!(
                    (got.cache_sum as f64 - cs).abs() <= 1e-5 * cs + 1e-12,
                    "{w}x{h} tile {t}: cache sum {} against {cs}",
                    got.cache_sum
                );
            }
        }
    }
}
