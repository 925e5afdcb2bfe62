//! Hybrid mode (irradiance cache) on the GPU against the CPU backend, stage by stage and end to
//! end, on the built-in scene (and one scene whose cache stays empty).
//!
//! | what | compared | tolerance |
//! |---|---|---|
//! | G-buffer | validity, position, normal, footprint per pixel | see [`gbuffer_matches_the_cpu_gbuffer`] |
//! | gather | one `GatherSample` per ray; batched = unbatched on the GPU | see [`gather_matches_the_cpu_gather`] |
//! | first-hit probe | `gather_min_hits` vs the GPU's own records and the CPU's probe | see [`gather_min_hits_give_the_gathered_records_distances`] |
//! | merged gather | rounds merged and records built on the GPU vs on the host, from the same samples | see [`merged_gather_on_the_gpu_matches_host_merging`] |
//! | lookups | `probe_cache` vs `IrradianceCache::lookup` (all three lookup kinds) | see [`gpu_cache_lookups_match_the_cpu_lookups`] |
//! | coverage test | `uncovered_texels` (`cache_covers`) vs `IrradianceCache::covers` per texel | see [`gpu_coverage_mask_matches_the_host_coverage_test`] |
//! | shade | `shade_hybrid` vs `integrator::shade(.., Some(cache))` per lane, hit/miss counts | see [`hybrid_shade_stage_matches_the_cpu_stage`] |
//! | render | the driver's hybrid render, GPU vs CPU, same seed | see [`hybrid_render_matches_cpu_render_of_the_same_seed`] |
//! | empty cache | no record, every lookup misses and falls back to pt | see [`hybrid_render_with_an_empty_cache_falls_back_to_path_tracing`] |
//! | tail kernels | the bounce loop's tail in one kernel vs bounce by bounce, bit for bit | see [`hybrid_tail_kernels_match_the_bounce_by_bounce_loop`] |
//!
//! Why not bit-identical: the random numbers, strata, traversal and the hash grid's cells are
//! identical on both sides, but `sin`, `cos`, `tan`, `atan2`, square roots and divisions may
//! round differently on the GPU (and the GPU may fuse multiply-adds), so positions and
//! directions differ in the last bits. Such a difference can send a ray grazing an edge to the
//! neighbouring triangle or flip a Russian-roulette decision, and then that path differs
//! completely. Every comparison therefore allows a small, stated fraction of outliers and
//! requires everything else to agree to float rounding.

mod wgpu_common;

use candela_core::convergence::TileRecord;
use candela_core::device::{Device, DeviceCounters};
use candela_core::driver::{
    self, build_cache, CoverageProbe, RenderMode, RenderSettings, SilentHost,
};
use candela_core::integrator::{self, CacheUse};
use candela_core::irradiance::{
    mask_bit, place_points, CachePoint, CacheRecord, FirstRound, GBufferGrid, GBufferTexel,
    GatherRounds, GatherSample, HashGrid, InterpParams, IrradianceCache, LookupKind,
    PlacementParams, RadiusEstimate, RecordParams, Stratification,
};
use candela_core::scene::PreparedScene;
use candela_core::Vec3;
use candela_cpu::CpuDevice;
use candela_tests::harness::begin_frame;
use candela_tests::relmse;
use candela_wgpu::WgpuDevice;
use wgpu_common::{builtin, device, Rnd, TRAVERSALS};

const W: u32 = 96;
const H: u32 = 72;

fn close(a: f32, b: f32, rel: f32, abs: f32) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + abs
}

fn settings(seed: u32) -> RenderSettings {
    RenderSettings {
        width: W,
        height: H,
        seed,
        mode: RenderMode::Hybrid,
        shadow_rays: 4,
        ..RenderSettings::default()
    }
}

/// The CPU's cache for `s` (the whole cache phase on the CPU device).
fn cpu_cache(scene: &PreparedScene, s: &RenderSettings) -> IrradianceCache {
    let mut cpu = CpuDevice::new(0);
    cpu.load_scene(scene).unwrap();
    begin_frame(&mut cpu, scene, s);
    let (cache, report) =
        build_cache(&mut cpu, scene, s.width, s.height, s.seed, &s.cache).unwrap();
    eprintln!(
        "cpu cache: {} records ({} from coverage passes)",
        report.points, report.coverage_points
    );
    cache
}

/// G-buffer, at full resolution and at scale 5: every texel's validity (a Lambertian first hit)
/// must agree except where the texel's ray grazes an edge between surfaces of different
/// materials (≤ 0.2 % of texels); where both are valid, positions agree to 1e-5 of the scene's extent, unit normals
/// to 1e-5, footprints to 1e-5 relative (they go through `tan(atan2(·))` on the GPU) — except
/// the same edge pixels, which may hit the neighbouring triangle (counted in the same 0.2 %).
#[test]
fn gbuffer_matches_the_cpu_gbuffer() {
    // Every pixel, then blocks of 5×5 pixels (96×72 does not divide by 5: the last column and
    // row are clipped blocks).
    for scale in [1, 5] {
        gbuffer_matches_the_cpu_gbuffer_at(scale);
    }
}

fn gbuffer_matches_the_cpu_gbuffer_at(scale: u32) {
    let Some(mut gpu) = device() else { return };
    let scene = builtin();
    let s = settings(1);
    let mut cpu = CpuDevice::new(0);
    cpu.load_scene(&scene).unwrap();
    gpu.load_scene(&scene).unwrap();
    begin_frame(&mut cpu, &scene, &s);
    begin_frame(&mut gpu, &scene, &s);
    let n = GBufferGrid::new(W, H, scale).texels();
    let mut cg = vec![GBufferTexel::MISS; n];
    let mut gg = vec![GBufferTexel::MISS; n];
    cpu.gbuffer_scaled(scale, &mut cg).unwrap();
    gpu.gbuffer_scaled(scale, &mut gg).unwrap();
    let extent = (scene.tree.bounds.max - scene.tree.bounds.min).max_element();
    let (mut differ, mut exact, mut valid) = (0, 0, 0);
    for (i, (c, g)) in cg.iter().zip(&gg).enumerate() {
        exact += (c == g) as usize;
        valid += c.valid() as usize;
        let ok = c.valid() == g.valid()
            && (!c.valid()
                || ((c.p() - g.p()).abs().max_element() <= 1e-5 * extent
                    && (c.n() - g.n()).abs().max_element() <= 1e-5
                    && close(c.footprint(), g.footprint(), 1e-5, 0.0)));
        if !ok {
            eprintln!("pixel {i}: cpu {c:?} gpu {g:?}");
            differ += 1;
        }
    }
    eprintln!(
        "gbuffer at scale {scale}: {valid} valid of {n}, {exact} bit-identical, {differ} differ"
    );
    assert!(valid > n / 2, "the built-in scene is mostly Lambertian");
    assert!(differ * 500 <= n, "{differ} of {n} texels differ");
    // A G-buffer ray per pixel, as the CPU counts them.
    assert_eq!(gpu.counters().unwrap().rays, n as u64);
    assert_eq!(cpu.counters().unwrap().rays, n as u64);
}

/// Gather: the GPU's samples are bit-identical whatever the batch size (the gather rays are
/// keyed by point and ray index only). Against the CPU: the first-hit distance `r` agrees to
/// 1e-4 relative on ≥ 99.5 % of the rays (a ray whose direction differs in the last bit may
/// graze past an edge to another surface); the radiance agrees to 1e-3 relative (+1e-5) on
/// ≥ 99 % (a path that took a different roulette or lobe decision, or hit another triangle,
/// differs entirely); the points' irradiance `π·mean L` agrees to 2 % on ≥ 97 % of the points
/// and to 0.2 % on average over all of them; the ray counts (gather, shadow and continuation
/// rays) to 1 %. (On lavapipe every ray agrees and the mean |ΔE|/E is ~1e-7; the allowances
/// are for GPUs with coarser `sin`/`cos`.)
#[test]
fn gather_matches_the_cpu_gather() {
    let Some(gpu) = device() else { return };
    // 1792 lanes: a batch boundary falls inside a point's 128 rays; this device also runs
    // stages 4-6 as separate kernels, the other one fused (`bounce_tail`, where allowed).
    let mut gpu_small = gpu.with_max_paths(256 * 7);
    gpu_small.set_fused_tail(false);
    let Some(mut gpu) = device() else { return };
    let scene = builtin();
    let s = settings(2);
    let mut cpu = CpuDevice::new(0);
    cpu.load_scene(&scene).unwrap();
    gpu.load_scene(&scene).unwrap();
    gpu_small.load_scene(&scene).unwrap();
    begin_frame(&mut cpu, &scene, &s);
    begin_frame(&mut gpu, &scene, &s);
    begin_frame(&mut gpu_small, &scene, &s);
    let mut gbuf = vec![GBufferTexel::MISS; (W * H) as usize];
    cpu.gbuffer(&mut gbuf).unwrap();
    let all = place_points(&gbuf, W, H, &PlacementParams::default(), s.seed);
    // Every third point keeps the test short while covering the whole image; each gets its own
    // gather stream (as the cache phase numbers them), which both backends must apply alike.
    let points: Vec<_> = all
        .iter()
        .step_by(3)
        .enumerate()
        .map(|(i, p)| p.with_gather_stream(5 + 8 * i as u32))
        .collect();
    let strat = Stratification::new(8, 16).unwrap();
    let per = strat.rays() as usize;
    // Another stream of the same points is another, independent gather.
    {
        let few: Vec<_> = points[..4].to_vec();
        let other: Vec<_> = few.iter().map(|p| p.with_gather_stream(1 << 20)).collect();
        let (mut a, mut b) = (
            vec![GatherSample::default(); 4 * per],
            vec![GatherSample::default(); 4 * per],
        );
        cpu.gather(&few, &strat, &mut a).unwrap();
        cpu.gather(&other, &strat, &mut b).unwrap();
        // (Rays that escape give (0, inf) in both: only hits count.)
        let hits = a.iter().filter(|x| x.r().is_finite()).count();
        let same = a
            .iter()
            .zip(&b)
            .filter(|(x, y)| x.r().is_finite() && x == y)
            .count();
        assert!(hits > 0 && same * 10 < hits, "{same} of {hits} hits repeat");
    }
    let n = points.len() * per;
    let mut cs = vec![GatherSample::default(); n];
    let mut gs = vec![GatherSample::default(); n];
    let mut gs_small = vec![GatherSample::default(); n];
    let r0 = (cpu.counters().unwrap().rays, gpu.counters().unwrap().rays);
    cpu.gather(&points, &strat, &mut cs).unwrap();
    gpu.gather(&points, &strat, &mut gs).unwrap();
    gpu_small.gather(&points, &strat, &mut gs_small).unwrap();
    let (cr, gr) = (
        cpu.counters().unwrap().rays - r0.0,
        gpu.counters().unwrap().rays - r0.1,
    );
    // The comparison covers the fused bounce tail (bounces after the first) wherever the device can run it.
    if gpu.limits().max_storage_buffers_per_shader_stage >= 10 {
        assert!(gpu.uses_fused_tail() && !gpu_small.uses_fused_tail());
    }
    assert!(
        gs == gs_small,
        "gpu gather depends on the batch size or on the fused tail"
    );
    assert_eq!(gpu_small.counters().unwrap().rays, gr);

    let (mut exact, mut r_bad, mut l_bad) = (0, 0, 0);
    for (c, g) in cs.iter().zip(&gs) {
        exact += (c == g) as usize;
        let r_ok = (c.r().is_infinite() && g.r().is_infinite()) || close(c.r(), g.r(), 1e-4, 0.0);
        r_bad += !r_ok as usize;
        let l_ok = (0..3).all(|k| close(c.l()[k], g.l()[k], 1e-3, 1e-5));
        l_bad += !l_ok as usize;
    }
    let e = |s: &[GatherSample]| -> Vec<Vec3> {
        s.chunks(per)
            .map(|c| c.iter().map(|g| g.l()).sum::<Vec3>() * (std::f32::consts::PI / per as f32))
            .collect()
    };
    let (ce, ge) = (e(&cs), e(&gs));
    let mut e_bad = 0;
    let (mut sum_c, mut sum_diff) = (0.0f64, 0.0f64);
    for (c, g) in ce.iter().zip(&ge) {
        e_bad += !(0..3).all(|k| close(c[k], g[k], 0.02, 1e-4)) as usize;
        sum_c += c.element_sum() as f64;
        sum_diff += (*c - *g).abs().element_sum() as f64;
    }
    eprintln!(
        "gather: {} points, {n} rays, {exact} bit-identical, r differs on {r_bad}, L on {l_bad}; \
         E differs by > 2 % on {e_bad} points, mean |ΔE| / E = {:.2e}; rays cpu {cr} gpu {gr}",
        points.len(),
        sum_diff / sum_c
    );
    assert!(points.len() > 50, "too few points: {}", points.len());
    assert!(
        r_bad * 200 <= n,
        "first-hit distances differ on {r_bad} of {n} rays"
    );
    assert!(l_bad * 100 <= n, "radiance differs on {l_bad} of {n} rays");
    assert!(
        e_bad * 100 <= 3 * points.len(),
        "E differs on {e_bad} points"
    );
    assert!(
        sum_diff / sum_c < 2e-3,
        "mean |ΔE| / E = {}",
        sum_diff / sum_c
    );
    assert!(
        (gr as f64 - cr as f64).abs() <= 0.01 * cr as f64,
        "rays: gpu {gr} cpu {cr}"
    );
}

/// The first-hit probe on the GPU (`gather_min_hits`: the gather's first traversal, then
/// `gather_min_hit`) gives each point the smallest elevated distance the GPU's own gathered
/// record takes, bit for bit, and so, without the gradient limit, the record's radius; whatever
/// the lane batch size (1792 lanes puts a batch boundary inside a point's 128 rays). Against the
/// CPU's probe the distances agree to 1e-4 relative on all but 1 % of the points (a grazing ray
/// may hit another triangle on the GPU, see the module's note).
#[test]
fn gather_min_hits_give_the_gathered_records_distances() {
    let Some(gpu) = device() else { return };
    let mut gpu_small = gpu.with_max_paths(256 * 7);
    let Some(mut gpu) = device() else { return };
    let scene = builtin();
    let s = settings(4);
    let mut cpu = CpuDevice::new(0);
    cpu.load_scene(&scene).unwrap();
    gpu.load_scene(&scene).unwrap();
    gpu_small.load_scene(&scene).unwrap();
    begin_frame(&mut cpu, &scene, &s);
    begin_frame(&mut gpu, &scene, &s);
    begin_frame(&mut gpu_small, &scene, &s);
    let mut gbuf = vec![GBufferTexel::MISS; (W * H) as usize];
    cpu.gbuffer(&mut gbuf).unwrap();
    let points: Vec<CachePoint> = place_points(&gbuf, W, H, &PlacementParams::default(), s.seed)
        .iter()
        .step_by(2)
        .enumerate()
        .map(|(i, p)| p.with_gather_stream(8 * i as u32))
        .collect();
    assert!(points.len() > 100, "too few points: {}", points.len());
    let strat = Stratification::new(8, 16).unwrap();
    let rp = RecordParams {
        gradient_limit: false,
        ..RecordParams::default()
    };
    let probe = |dev: &mut dyn FnMut(&mut [f32])| {
        let mut out = vec![f32::NAN; points.len()];
        dev(&mut out);
        out
    };
    let g = probe(&mut |o| gpu.gather_min_hits(&points, 0, &strat, &rp, o).unwrap());
    let g_small = probe(&mut |o| {
        gpu_small
            .gather_min_hits(&points, 0, &strat, &rp, o)
            .unwrap()
    });
    let c = probe(&mut |o| cpu.gather_min_hits(&points, 0, &strat, &rp, o).unwrap());
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(&g),
        bits(&g_small),
        "the probe depends on the batch size"
    );
    // The tail of the list on its own, at its index in the call (`HybridParams::index_base`).
    let k = points.len() / 3;
    let mut tail = vec![f32::NAN; points.len() - k];
    gpu.gather_min_hits(&points[k..], k as u32, &strat, &rp, &mut tail)
        .unwrap();
    assert_eq!(bits(&tail), bits(&g[k..]), "first_index");
    // The GPU's own records (merged and built on the GPU), one round each.
    let mut host = GatherRounds::serial();
    gpu.gather_begin(&points, &strat, &mut host, &mut [])
        .unwrap();
    let mut records = vec![CacheRecord::default(); points.len()];
    gpu.gather_end(&rp, &mut host, &mut records).unwrap();
    for (i, (rec, &m)) in records.iter().zip(&g).enumerate() {
        assert_eq!(
            rec.rot_grad[2][3].to_bits(),
            m.to_bits(),
            "point {i}: r_min_hit"
        );
        let predicted = candela_core::irradiance::probe_radius(&points[i], m, &rp).unwrap();
        assert_eq!(
            rec.radius().to_bits(),
            predicted.to_bits(),
            "point {i}: radius"
        );
    }
    let (mut hits, mut bad) = (0, 0);
    for (&a, &b) in g.iter().zip(&c) {
        hits += a.is_finite() as usize;
        let ok = (a.is_infinite() && b.is_infinite()) || close(a, b, 1e-4, 0.0);
        bad += !ok as usize;
    }
    eprintln!(
        "probe: {} points, {hits} with an elevated hit, {bad} differ from the CPU",
        points.len()
    );
    assert!(hits * 2 > points.len());
    assert!(
        bad * 100 <= points.len(),
        "{bad} of {} points",
        points.len()
    );
}

/// One merged gather of `points` through `dev`'s `gather_begin` / `gather_rounds` /
/// `gather_end`: round 0 for all; then, in one call, round 1 for every second point and rounds
/// 1 to 3 for every fifth (a point's rounds consecutive); then round 4 for every third point.
/// With `stats` off it asks for no first-round statistics.
fn merged_gather(
    dev: &mut WgpuDevice,
    points: &[CachePoint],
    strat: &Stratification,
    rp: &RecordParams,
    stats: bool,
) -> (Vec<FirstRound>, Vec<CacheRecord>) {
    let mut host = GatherRounds::serial();
    let mut first = vec![FirstRound::default(); if stats { points.len() } else { 0 }];
    dev.gather_begin(points, strat, &mut host, &mut first)
        .unwrap();
    let round = |i: u32, r: u32| points[i as usize].with_gather_stream(1000 + 5 * i + r);
    let mut owners = Vec::new();
    let mut pts = Vec::new();
    for i in 0..points.len() as u32 {
        let rounds = if i % 5 == 0 {
            3
        } else if i % 2 == 0 {
            1
        } else {
            0
        };
        for r in 1..=rounds {
            owners.push(i);
            pts.push(round(i, r));
        }
    }
    dev.gather_rounds(&pts, &owners, strat, &mut host).unwrap();
    let owners: Vec<u32> = (0..points.len() as u32).step_by(3).collect();
    let pts: Vec<CachePoint> = owners.iter().map(|&i| round(i, 4)).collect();
    dev.gather_rounds(&pts, &owners, strat, &mut host).unwrap();
    let mut records = vec![CacheRecord::default(); points.len()];
    dev.gather_end(rp, &mut host, &mut records).unwrap();
    (first, records)
}

/// The merged gather on the GPU (sums, round counts, first-round statistics and records all
/// computed in WGSL) against the host's merging of the same device's read-back samples
/// (`set_host_merge`, the trait's default methods): the samples are bit-identical (the GPU
/// gather is deterministic), so only the arithmetic after them may differ — statistics to
/// 1e-4 relative (the host sums the error estimate in f64), irradiance and radii to 1e-5 (and
/// 1e-4 where a radius comes from the gradient limit), gradients to 1e-3 of their own size
/// plus 1e-4 of their scale (`E` for ∇_r, `E / R⁻` for ∇_t: they are sums of differences
/// around the hemisphere, which cancel, and `⟨tan θ⟩_j` goes through `asin` on the GPU).
/// Both radius estimates are checked. Merged on the GPU, the records are bit-identical
/// whatever the lane batch size, and the same (with the same rays) when no first-round
/// statistics are asked for. Bad owners (out of range, a point's rounds not consecutive),
/// statistics of the wrong length and a missing `gather_begin` are errors, not panics.
#[test]
fn merged_gather_on_the_gpu_matches_host_merging() {
    let Some(gpu) = device() else { return };
    let mut gpu_small = gpu.with_max_paths(256 * 7);
    let Some(mut gpu) = device() else { return };
    let scene = builtin();
    let s = settings(3);
    gpu.load_scene(&scene).unwrap();
    gpu_small.load_scene(&scene).unwrap();
    begin_frame(&mut gpu, &scene, &s);
    begin_frame(&mut gpu_small, &scene, &s);
    let mut gbuf = vec![GBufferTexel::MISS; (W * H) as usize];
    gpu.gbuffer(&mut gbuf).unwrap();
    let points: Vec<CachePoint> = place_points(&gbuf, W, H, &PlacementParams::default(), s.seed)
        .iter()
        .step_by(2)
        .enumerate()
        .map(|(i, p)| p.with_gather_stream(1000 + 5 * i as u32))
        .collect();
    assert!(points.len() > 100, "too few points: {}", points.len());
    let strat = Stratification::new(8, 16).unwrap();
    for estimate in [RadiusEstimate::MinDistance, RadiusEstimate::HarmonicMean] {
        let rp = RecordParams {
            estimate,
            ..RecordParams::default()
        };
        gpu.set_host_merge(true);
        let (first_h, rec_h) = merged_gather(&mut gpu, &points, &strat, &rp, true);
        let (_, rec_h_bare) = merged_gather(&mut gpu, &points, &strat, &rp, false);
        gpu.set_host_merge(false);
        let r0 = gpu.counters().unwrap().rays;
        let (first_d, rec_d) = merged_gather(&mut gpu, &points, &strat, &rp, true);
        let r1 = gpu.counters().unwrap().rays;
        let (_, rec_d_bare) = merged_gather(&mut gpu, &points, &strat, &rp, false);
        let r2 = gpu.counters().unwrap().rays;
        let (_, rec_small) = merged_gather(&mut gpu_small, &points, &strat, &rp, true);
        assert!(rec_d == rec_small, "GPU records depend on the batch size");
        // Without first-round statistics the records (and the rays traced) are the same.
        assert!(
            rec_h_bare == rec_h && rec_d_bare == rec_d,
            "records depend on the statistics"
        );
        assert_eq!(r2 - r1, r1 - r0, "rays with and without statistics");
        for (i, (h, d)) in first_h.iter().zip(&first_d).enumerate() {
            assert!(
                close(h.relative_error, d.relative_error, 1e-4, 1e-7)
                    && close(h.indirect_luminance, d.indirect_luminance, 1e-5, 1e-9),
                "point {i}: first round host {h:?} gpu {d:?}"
            );
        }
        let v = |a: [f32; 4]| Vec3::new(a[0], a[1], a[2]);
        let mut exact = 0;
        for (i, (h, d)) in rec_h.iter().zip(&rec_d).enumerate() {
            exact += (h == d) as usize;
            let e = h.e().max_element().max(1e-6);
            let ok_vec = |a: Vec3, b: Vec3, scale: f32| {
                (a - b).length() <= 1e-3 * a.length().max(b.length()) + 1e-4 * scale
            };
            let mut ok = h.position[..3] == d.position[..3]
                && (h.n() - d.n()).length() <= 1e-6
                && (h.e() - d.e()).length() <= 1e-5 * e
                && close(h.radius(), d.radius(), 1e-4, 0.0)
                && close(h.normal[3], d.normal[3], 1e-4, 0.0)
                && close(h.r_lo(), d.r_lo(), 1e-6, 0.0)
                && close(h.r_hi(), d.r_hi(), 1e-6, 0.0)
                && h.rot_grad[1][3] == d.rot_grad[1][3]
                && (h.rot_grad[2][3] == d.rot_grad[2][3]
                    || close(h.rot_grad[2][3], d.rot_grad[2][3], 1e-5, 0.0))
                && (h.rel_std_error() == d.rel_std_error()
                    || close(h.rel_std_error(), d.rel_std_error(), 1e-4, 1e-7));
            for c in 0..3 {
                ok &= ok_vec(v(h.rot_grad[c]), v(d.rot_grad[c]), e)
                    && ok_vec(v(h.trans_grad[c]), v(d.trans_grad[c]), e / h.r_lo());
            }
            assert!(ok, "{estimate:?}, point {i}: host {h:?}\ngpu {d:?}");
        }
        eprintln!(
            "merged gather ({estimate:?}): {} points, {exact} records bit-identical",
            points.len()
        );
    }
    // Contract errors are errors.
    let mut host = GatherRounds::serial();
    let mut rec = vec![CacheRecord::default(); 2];
    assert!(gpu
        .gather_end(&RecordParams::default(), &mut host, &mut rec)
        .is_err());
    let mut first = vec![FirstRound::default(); 1];
    assert!(gpu
        .gather_begin(&points[..2], &strat, &mut host, &mut first)
        .is_err());
    let mut first = vec![FirstRound::default(); 2];
    gpu.gather_begin(&points[..2], &strat, &mut host, &mut first)
        .unwrap();
    let three = [points[0], points[1], points[0]];
    assert!(gpu
        .gather_rounds(&three, &[0, 1, 0], &strat, &mut host)
        .is_err());
    assert!(gpu
        .gather_rounds(&points[..1], &[2], &strat, &mut host)
        .is_err());
    gpu.gather_end(&RecordParams::default(), &mut host, &mut rec)
        .unwrap();
}

/// The fused bounce kernels (`bounce_tail`, `bounce_tail_hybrid`) and the bounce loop's tail
/// kernels (`bounce_finish` in the gather, `bounce_finish_hybrid` and its four-threads-a-path
/// `bounce_finish_hybrid_quad` in the hybrid passes) change nothing: against the separate stage
/// kernels bounce by bounce, the hybrid render's image, rays and cache hits and misses are
/// bit-identical with the fused kernels, and with either tail kernel after some bounces, from
/// the first bounce and by default (lookups that miss make paths that go on past the first
/// vertex, so the tail has work).
#[test]
fn hybrid_fused_and_tail_kernels_match_the_separate_stages() {
    let Some(mut gpu) = device() else { return };
    let scene = builtin();
    gpu.load_scene(&scene).unwrap();
    let s = RenderSettings {
        min_spp: 4,
        max_spp: 4,
        error: 0.0,
        ..settings(6)
    };
    gpu.set_fused_tail(false);
    gpu.set_tail_lanes(0);
    gpu.set_bounce_chunk(1);
    let (want, ws) = driver::render(&mut gpu, &scene, &s, &mut SilentHost).unwrap();
    assert!(!gpu.uses_fused_hybrid());
    assert!(ws.cache_hits > 0 && ws.cache_misses > 0, "{ws:?}");
    gpu.set_fused_tail(true);
    for tail in [0, 1000, u32::MAX, candela_wgpu::DEFAULT_TAIL_LANES] {
        for (chunk, quad) in [(1, false), (1, true), (2, true), (4, false), (4, true)] {
            gpu.set_tail_lanes(tail);
            gpu.set_bounce_chunk(chunk);
            gpu.set_quad_tail(quad);
            let (img, st) = driver::render(&mut gpu, &scene, &s, &mut SilentHost).unwrap();
            // The fused hybrid bounce runs wherever the device allows its storage buffers.
            let allowed = gpu.limits().max_storage_buffers_per_shader_stage;
            assert_eq!(gpu.uses_fused_hybrid(), allowed >= 12, "{allowed}");
            let case = format!("fused, tail {tail}, chunk {chunk}, quad tail {quad}");
            assert!(img.pixels == want.pixels, "{case}: images differ");
            assert_eq!(
                (st.rays, st.cache_hits, st.cache_misses, st.cache_points),
                (ws.rays, ws.cache_hits, ws.cache_misses, ws.cache_points),
                "{case}"
            );
        }
    }
    gpu.set_tail_lanes(candela_wgpu::DEFAULT_TAIL_LANES);
    gpu.set_bounce_chunk(candela_wgpu::DEFAULT_BOUNCE_CHUNK);
    gpu.set_quad_tail(true);
}

/// The coverage pass's test on the GPU (`uncovered_texels`, kernel `cache_covers`): at every
/// texel of the GPU's own G-buffer its bit says what `IrradianceCache::covers` says on the host,
/// except where `Σw` lies within 1e-4 of `w_min` (≤ 0.1 % of texels); the cache it uploads is
/// the one shading then reads; and without a G-buffer in the frame it declines (`false`).
#[test]
fn gpu_coverage_mask_matches_the_host_coverage_test() {
    let Some(mut gpu) = device() else { return };
    let scene = builtin();
    let s = settings(5);
    let mut cache = cpu_cache(&scene, &s);
    // Fewer records than the phase builds, so that some texels are left uncovered.
    cache.records.truncate(cache.records.len() * 2 / 3);
    cache = IrradianceCache::new(cache.records, cache.params);
    gpu.load_scene(&scene).unwrap();
    begin_frame(&mut gpu, &scene, &s);
    let mut mask = vec![0u32; ((W * H) as usize).div_ceil(32)];
    assert!(
        !gpu.uncovered_texels(&cache, &mut mask).unwrap(),
        "no G-buffer yet"
    );
    let mut gbuf = vec![GBufferTexel::MISS; (W * H) as usize];
    gpu.gbuffer(&mut gbuf).unwrap();
    assert!(gpu.uncovered_texels(&cache, &mut mask).unwrap());
    let host = cache.uncovered_mask(&gbuf);
    let (mut uncovered, mut valid, mut differ) = (0, 0, 0);
    for (i, t) in gbuf.iter().enumerate() {
        let (gpu_says, host_says) = (mask_bit(&mask, i), mask_bit(&host, i));
        valid += t.valid() as usize;
        uncovered += host_says as usize;
        if gpu_says != host_says {
            let sw = cache.coverage(t.p(), t.n());
            assert!(
                (sw - cache.params.w_min).abs() <= 1e-4,
                "texel {i}: host Σw {sw}, gpu says uncovered {gpu_says}"
            );
            differ += 1;
        }
    }
    eprintln!("coverage mask: {valid} valid texels, {uncovered} uncovered, {differ} differ");
    assert!(
        uncovered > 20 && uncovered * 2 < valid,
        "{uncovered} of {valid}"
    );
    assert!(differ * 1000 <= gbuf.len(), "{differ} verdicts differ");
    // The uploaded cache is the one looked up.
    let t = gbuf
        .iter()
        .find(|t| t.valid() && cache.covers(t.p(), t.n()))
        .unwrap();
    let a = gpu.probe_cache(&[(t.p(), t.n())]).unwrap();
    assert!(a[0].hit);
    // A new frame has no G-buffer: the host tests.
    begin_frame(&mut gpu, &scene, &s);
    assert!(!gpu.uncovered_texels(&cache, &mut mask).unwrap());
}

/// Queries at every valid G-buffer texel, at points a few footprints off them with tilted
/// normals (partial coverage, the rim of the weights), and at random points of the scene box
/// (mostly misses).
fn queries(gbuf: &[GBufferTexel], scene: &PreparedScene) -> Vec<(Vec3, Vec3)> {
    let mut r = Rnd(17);
    let mut q = Vec::new();
    for t in gbuf.iter().filter(|t| t.valid()) {
        q.push((t.p(), t.n()));
        let off = Vec3::new(r.f() - 0.5, r.f() - 0.5, r.f() - 0.5) * (8.0 * t.footprint());
        let tilt = Vec3::new(r.f() - 0.5, r.f() - 0.5, r.f() - 0.5) * 0.3;
        q.push((t.p() + off, (t.n() + tilt).normalize()));
    }
    let b = scene.tree.bounds;
    for _ in 0..2000 {
        let n = Vec3::new(r.f() - 0.5, r.f() - 0.5, r.f() - 0.5).normalize_or(Vec3::Y);
        q.push((r.in_box(b.min, b.max), n));
    }
    q
}

/// Lookups on the GPU equal `IrradianceCache::lookup` for every lookup kind the CPU can use
/// (the GPU always walks its hash grid). Tolerances: the hit/miss verdict agrees on all queries
/// but those whose `Σw` lies within 1e-4 of `w_min` (at most 0.1 % of them: the GPU's square
/// roots and divisions may round the weights differently); where both hit, `Σw` agrees to 1e-4
/// relative and `E` to 1e-4 relative (+1e-6). The candidate records are exactly the CPU's (same
/// cells), so a record lost or found twice would break these by far more. Also: a cache whose
/// grid does not match its records is re-gridded on upload, and other interpolation
/// parameters (4 records, no gradients) are honoured.
#[test]
fn gpu_cache_lookups_match_the_cpu_lookups() {
    let Some(mut gpu) = device() else { return };
    let scene = builtin();
    let s = settings(3);
    let mut cache = cpu_cache(&scene, &s);
    gpu.load_scene(&scene).unwrap();
    begin_frame(&mut gpu, &scene, &s);
    let mut gbuf = vec![GBufferTexel::MISS; (W * H) as usize];
    gpu.gbuffer(&mut gbuf).unwrap();
    let q = queries(&gbuf, &scene);

    let check = |gpu: &mut WgpuDevice, cache: &IrradianceCache, label: &str| {
        gpu.upload_cache(cache).unwrap();
        let answers = gpu.probe_cache(&q).unwrap();
        assert_eq!(answers.len(), q.len());
        let (mut hits, mut verdict_bad, mut value_bad, mut noisy) = (0, 0, 0, 0);
        for (i, (&(x, n), a)) in q.iter().zip(&answers).enumerate() {
            let want = cache.lookup(x, n);
            let (sw, e) =
                cache
                    .structure(cache.kind)
                    .interpolate(&cache.records, x, n, &cache.params);
            hits += want.is_some() as usize;
            if want.is_some() != a.hit {
                assert!(
                    (sw - cache.params.w_min).abs() <= 1e-4,
                    "{label}: query {i} at {x}: cpu Σw {sw} hit {} / gpu Σw {} hit {}",
                    want.is_some(),
                    a.weight_sum,
                    a.hit
                );
                verdict_bad += 1;
                continue;
            }
            if let Some(e_cpu) = want {
                let (_, sd) = cache.lookup_with_noise(x, n).unwrap();
                noisy += (sd > 0.0) as usize;
                let ok = close(sw, a.weight_sum, 1e-4, 0.0)
                    && (0..3).all(|k| close(e_cpu[k], a.irradiance[k], 1e-4, 1e-6))
                    && close(sd, a.noise, 1e-4, 1e-7);
                if !ok {
                    eprintln!(
                        "{label}: query {i}: cpu ({sw}, {e}) gpu ({}, {})",
                        a.weight_sum, a.irradiance
                    );
                }
                value_bad += !ok as usize;
            }
        }
        eprintln!(
            "{label}: {} queries, {hits} hits on the cpu, verdicts differ on {verdict_bad}, values on {value_bad}",
            q.len()
        );
        assert!(hits * 3 > q.len(), "{label}: too few hits ({hits})");
        assert!(hits < q.len(), "{label}: no misses");
        assert!(
            verdict_bad * 1000 <= q.len(),
            "{label}: {verdict_bad} verdicts differ"
        );
        assert_eq!(value_bad, 0, "{label}: {value_bad} lookups differ");
        assert!(
            noisy * 2 > hits,
            "{label}: the records carry no gather noise"
        );
        answers
    };

    let base = check(&mut gpu, &cache, "hash grid");
    for kind in [LookupKind::Octree, LookupKind::BruteForce] {
        cache.kind = kind;
        let a = check(&mut gpu, &cache, &format!("{kind:?}"));
        assert!(
            a == base,
            "{kind:?}: the GPU's answers changed with the CPU's lookup kind"
        );
    }
    cache.kind = LookupKind::HashGrid;
    // A grid that does not belong to the records: rebuilt on upload, same answers.
    // (The CPU answers by brute force: its own lookup would walk the stale grid.)
    let mut stale = cache.clone();
    stale.grid = HashGrid::default();
    stale.kind = LookupKind::BruteForce;
    let a = check(&mut gpu, &stale, "stale grid");
    assert!(a == base, "the re-gridded cache answers differently");
    // Fewer records per lookup, no gradients.
    let mut other = cache.clone();
    other.params = InterpParams {
        max_records: 4,
        use_gradients: false,
        ..cache.params
    };
    let a = check(&mut gpu, &other, "4 records, no gradients");
    assert!(a != base, "the interpolation parameters were ignored");
}

/// `shade_hybrid` on the GPU's lanes equals `integrator::shade` with the same cache on the same
/// lanes, over three bounces: radiance to 1e-4 relative (+1e-6) and the path flags (`CACHED`
/// at a hit) on ≥ 99.5 % of the lanes (the lookup's verdict may flip where `Σw` rounds across
/// `w_min`, see the lookup test; emission and light samples round as in `wgpu_stages.rs`);
/// cache hits and misses counted by the GPU (ctrl atomics, `counters()`) equal the CPU's
/// `CacheUse` counts to 0.2 %.
#[test]
fn hybrid_shade_stage_matches_the_cpu_stage() {
    let Some(mut gpu) = device() else { return };
    let scene = builtin();
    let s = settings(4);
    let cache = cpu_cache(&scene, &s);
    gpu.load_scene(&scene).unwrap();
    let (mut frame, grid) = begin_frame(&mut gpu, &scene, &s);
    gpu.upload_cache(&cache).unwrap();
    frame.rays_per_pixel = 2;
    let tiles: Vec<TileRecord> = (0..grid.tile_count())
        .map(|i| TileRecord {
            index: i,
            counter: 0,
            max_diff: f32::INFINITY,
            samples: 2,
        })
        .collect();
    gpu.begin_pass(&frame, &tiles).unwrap();
    gpu.generate_rays().unwrap();
    let (mut cpu_hits, mut cpu_misses, mut lanes, mut bad) = (0u64, 0u64, 0usize, 0usize);
    for bounce in 0..3 {
        if gpu.alive_paths().unwrap() == 0 {
            break;
        }
        gpu.traverse_intersect().unwrap();
        gpu.shadow().unwrap();
        let before = gpu.read_lanes().unwrap();
        gpu.shade().unwrap();
        let after = gpu.read_lanes().unwrap();
        let n = before.paths.len();
        let mut bounce_bad = 0;
        for i in 0..n {
            let mut p = before.paths[i];
            match integrator::shade(
                &scene,
                &frame,
                &mut p,
                &before.rays[i],
                &before.hits[i],
                before.masks[i],
                Some(&cache),
            ) {
                CacheUse::Hit => cpu_hits += 1,
                CacheUse::Miss => cpu_misses += 1,
                CacheUse::None => {}
            }
            let g = &after.paths[i];
            let ok = p.flags == g.flags
                && (0..3).all(|k| close(p.radiance[k], g.radiance[k], 1e-4, 1e-6));
            bounce_bad += !ok as usize;
        }
        eprintln!("bounce {bounce}: {n} lanes, {bounce_bad} differ");
        lanes += n;
        bad += bounce_bad;
        gpu.materials().unwrap();
    }
    let DeviceCounters {
        cache_hits,
        cache_misses,
        ..
    } = gpu.counters().unwrap();
    eprintln!(
        "shade: {bad} of {lanes} lanes differ; cache hits gpu {cache_hits} cpu {cpu_hits}, misses gpu {cache_misses} cpu {cpu_misses}"
    );
    assert!(
        cpu_hits > 1000 && cpu_misses > 0,
        "the test must see hits and misses"
    );
    assert!(bad * 200 <= lanes, "{bad} of {lanes} lanes differ");
    let near = |a: u64, b: u64| (a as f64 - b as f64).abs() <= 0.002 * b.max(1) as f64;
    assert!(
        near(cache_hits, cpu_hits),
        "hits gpu {cache_hits} cpu {cpu_hits}"
    );
    assert!(
        near(cache_misses, cpu_misses),
        "misses gpu {cache_misses} cpu {cpu_misses}"
    );
}

/// Per-pixel tolerance of the render comparison: |gpu − cpu| ≤ REL·max(|cpu|, 0.05).
const REL: f32 = 0.01;
/// Fraction of pixels allowed beyond it.
const MAX_DIFFERING: f64 = 0.03;

/// The driver's whole hybrid render (cache phase and passes) on the GPU against the CPU's of
/// the same seed, 8 spp at 96×72, 4 shadow rays, with each traversal scheduling (and the merged
/// one again with the first coverage pass gathered after the first records, not predicted).
/// Both caches come from the same points and
/// rays, but a gather path that diverged (see the module docs) changes its record's
/// irradiance, radius and gradients a little — over every pixel that interpolates the record —
/// and a changed radius can move the coverage passes' extra points. So the bound is looser than
/// `wgpu_render.rs`'s pt test: `REL` = 1 % per pixel with at most `MAX_DIFFERING` = 3 % of the
/// pixels beyond it, relMSE between the two images below 1e-3, record counts within 2 %, cache
/// hits and misses within 2 % (of the hits). (On lavapipe no pixel is beyond 1 %, the relMSE is
/// ~1e-9 and the counts are equal.) A GPU shading without the cache (pt at 8 spp: no hits,
/// 70 % of the pixels beyond 1 %, relMSE 7e-3) or with a wrong weight differs by far more.
#[test]
fn hybrid_render_matches_cpu_render_of_the_same_seed() {
    let Some(mut gpu) = device() else { return };
    let scene = builtin();
    let mut cpu = CpuDevice::new(0);
    cpu.load_scene(&scene).unwrap();
    gpu.load_scene(&scene).unwrap();
    // Both backends predict the first coverage pass (the GPU's default) or neither does (the
    // CPU's): `Auto` would pick differently on each, and the coverage records would draw other
    // random numbers.
    for (probe, traversals) in [
        (CoverageProbe::On, &TRAVERSALS[..]),
        (CoverageProbe::Off, &TRAVERSALS[..1]),
    ] {
        let mut s = RenderSettings {
            min_spp: 8,
            max_spp: 8,
            error: 0.0,
            ..settings(5)
        };
        s.cache.coverage_probe = probe;
        let (ci, cs) = driver::render(&mut cpu, &scene, &s, &mut SilentHost).unwrap();
        assert!(
            cs.cache_hits > 10 * cs.cache_misses,
            "the cpu cache misses too often"
        );
        // The indirect bounce loop (merged), and the stage-by-stage loop (persistent, split).
        for &(label, traversal, kernel) in traversals {
            let label = &format!("{label}, probe {probe:?}");
            gpu.set_merged_kernel(kernel);
            let s = RenderSettings { traversal, ..s };
            let (gi, gs) = driver::render(&mut gpu, &scene, &s, &mut SilentHost).unwrap();
            let n = ci.pixels.len();
            let (mut differing, mut exact) = (0usize, 0usize);
            for (c, g) in ci.pixels.iter().zip(&gi.pixels) {
                exact += (c == g) as usize;
                differing +=
                    (0..3).any(|k| (g[k] - c[k]).abs() > REL * c[k].abs().max(0.05)) as usize;
            }
            let e = relmse(&gi.pixels, &ci.pixels);
            eprintln!(
            "{label}: {exact}/{n} pixels bit-identical, {differing} beyond {REL} ({:.2} %), relMSE gpu vs cpu {e:.2e}; \
             cache points gpu {} cpu {}, hits gpu {} cpu {}, misses gpu {} cpu {}, rays gpu {} cpu {}",
            100.0 * differing as f64 / n as f64,
            gs.cache_points,
            cs.cache_points,
            gs.cache_hits,
            cs.cache_hits,
            gs.cache_misses,
            cs.cache_misses,
            gs.rays,
            cs.rays
        );
            assert_eq!(gs.passes, cs.passes, "{label}: passes");
            assert_eq!(gs.spp_max, cs.spp_max, "{label}: spp");
            assert_eq!(gs.invalid_samples, 0, "{label}: non-finite samples");
            assert!(
                (gs.cache_points as f64 - cs.cache_points as f64).abs()
                    <= 0.02 * cs.cache_points as f64,
                "{label}: cache points gpu {} cpu {}",
                gs.cache_points,
                cs.cache_points
            );
            let near = |a: u64, b: u64| (a as f64 - b as f64).abs() <= 0.02 * cs.cache_hits as f64;
            assert!(near(gs.cache_hits, cs.cache_hits), "{label}: cache hits");
            assert!(
                near(gs.cache_misses, cs.cache_misses),
                "{label}: cache misses"
            );
            assert!(
                (differing as f64) <= MAX_DIFFERING * n as f64,
                "{label}: {differing} of {n} pixels differ"
            );
            assert!(e < 1e-3, "{label}: relMSE gpu vs cpu {e:.2e}");
            // The cache's frozen noise, summed on both sides from the same records.
            assert!(cs.cache_error_estimate > 0.0, "{label}: no cache noise");
            assert!(
                (gs.cache_error_estimate - cs.cache_error_estimate).abs()
                    <= 0.02 * cs.cache_error_estimate,
                "{label}: cache noise gpu {:.4e} cpu {:.4e}",
                gs.cache_error_estimate,
                cs.cache_error_estimate
            );
        }
    }
}

/// A mirror floor under a Lambertian ceiling the camera sees only in the mirror: the G-buffer has
/// no Lambertian pixel, so the cache has no record, every lookup (at the ceiling, behind the
/// mirror) misses and falls back to path tracing. Both backends must agree on that: no records,
/// no hits, the same misses (±0.5 %), and the same image (`REL`/`MAX_DIFFERING` as above).
#[test]
fn hybrid_render_with_an_empty_cache_falls_back_to_path_tracing() {
    use candela_core::accel::KdParams;
    use candela_core::scene::{Camera, Material, Scene, Triangle};
    let Some(mut gpu) = device() else { return };
    let v = Vec3::new;
    let s = Scene {
        positions: vec![
            // Mirror floor (y = 0).
            v(-2.0, 0.0, -2.0),
            v(2.0, 0.0, -2.0),
            v(2.0, 0.0, 2.0),
            v(-2.0, 0.0, 2.0),
            // Lambertian ceiling (y = 2).
            v(-3.0, 2.0, -3.0),
            v(3.0, 2.0, -3.0),
            v(3.0, 2.0, 3.0),
            v(-3.0, 2.0, 3.0),
            // A light under the ceiling, facing it.
            v(-0.3, 1.9, -0.3),
            v(0.3, 1.9, -0.3),
            v(0.0, 1.9, 0.3),
        ],
        materials: vec![
            Material::mirror(Vec3::splat(0.9)),
            Material::lambert(Vec3::new(0.7, 0.6, 0.5)),
            Material::lambert(Vec3::ZERO).with_emission(Vec3::splat(20.0)),
        ],
        triangles: vec![
            Triangle::flat([0, 2, 1], 0),
            Triangle::flat([0, 3, 2], 0),
            Triangle::flat([4, 5, 6], 1),
            Triangle::flat([4, 6, 7], 1),
            Triangle::flat([8, 10, 9], 2),
        ],
        camera: Camera {
            eye: v(0.0, 0.6, 3.0),
            look_at: v(0.0, 0.0, 0.0),
            ..Camera::default()
        },
        ..Scene::default()
    };
    let scene = PreparedScene::new(&s, &KdParams::default()).unwrap();
    let mut cpu = CpuDevice::new(0);
    cpu.load_scene(&scene).unwrap();
    gpu.load_scene(&scene).unwrap();
    let rs = RenderSettings {
        width: 48,
        height: 32,
        min_spp: 4,
        max_spp: 4,
        error: 0.0,
        ..settings(6)
    };
    let (ci, cs) = driver::render(&mut cpu, &scene, &rs, &mut SilentHost).unwrap();
    let (gi, gs) = driver::render(&mut gpu, &scene, &rs, &mut SilentHost).unwrap();
    let n = ci.pixels.len();
    let differing = ci
        .pixels
        .iter()
        .zip(&gi.pixels)
        .filter(|(c, g)| (0..3).any(|k| (g[k] - c[k]).abs() > REL * c[k].abs().max(0.05)))
        .count();
    eprintln!(
        "empty cache: points gpu {} cpu {}, misses gpu {} cpu {}, {differing} of {n} pixels differ, relMSE {:.2e}",
        gs.cache_points,
        cs.cache_points,
        gs.cache_misses,
        cs.cache_misses,
        relmse(&gi.pixels, &ci.pixels)
    );
    assert_eq!((cs.cache_points, gs.cache_points), (0, 0));
    assert_eq!((cs.cache_hits, gs.cache_hits), (0, 0));
    assert!(
        cs.cache_misses > n as u64 / 2,
        "the ceiling must be looked up"
    );
    assert!(
        (gs.cache_misses as f64 - cs.cache_misses as f64).abs() <= 0.005 * cs.cache_misses as f64,
        "misses gpu {} cpu {}",
        gs.cache_misses,
        cs.cache_misses
    );
    assert!(gi.pixels.iter().flatten().any(|&c| c > 0.0), "black image");
    assert!(
        (differing as f64) <= MAX_DIFFERING * n as f64,
        "{differing} of {n} pixels differ"
    );
}
