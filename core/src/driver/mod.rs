//! The render driver: the paper's adaptive loop (PAPER §5.1) over any [`Device`].
//!
//! The driver owns all policy: the tile schedule, `rays_per_pixel`, the stopping rules (error
//! threshold, min/max spp, time limit, host interrupt) and the bounce loop. The host sees every
//! pass through [`Host::on_pass`] — progress, estimated error, an on-demand snapshot of the image —
//! and may stop the render there; the image it has is returned either way.

pub mod cache_phase;
pub mod cache_refine;

use alloc::vec;
use alloc::vec::Vec;

pub use cache_phase::{
    build_cache, build_cache_staged, build_cache_timed, direct_probe_rays_with, CacheReport,
    CacheSettings, CoverageProbe,
};
pub use cache_refine::{
    balanced_rounds_factor, time_limited_factor, Refinable, RefineInputs, RefineReport,
    RefineSchedule,
};

use crate::convergence::error::{pixel_cache_relmse, pixel_relmse_estimate};
use crate::convergence::{FilmPixel, Schedule, ScheduleSettings, TileEstimateSums, TileRecord};
use crate::device::{Device, TraversalMode};
use crate::integrator::{FrameParams, MODE_HYBRID, MODE_PT};
use crate::parallel::{concat_jobs, fill_with, Join, Serial};
use crate::scene::PreparedScene;
use crate::tiles::{TileGrid, TileSize};

/// The integrator. The library's default is the unbiased reference, `Pt`; the `candela`
/// command line defaults to `Hybrid`, which reaches a given error sooner (BENCHMARKS §6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum RenderMode {
    /// Unidirectional path tracing with NEE and MIS (unbiased).
    #[default]
    Pt,
    /// Irradiance cache for the secondary diffuse light, path tracing for everything else.
    Hybrid,
}

/// Everything a render needs besides the scene and the device.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Tile size (16×16 default).
    pub tile_size: TileSize,
    /// Random seed.
    pub seed: u32,
    /// Maximum path depth (Mitsuba's convention; 32 matches the references).
    pub max_depth: u32,
    /// Depth from which Russian roulette applies (5 matches the references).
    pub rr_depth: u32,
    /// Shadow rays per path vertex (1–32).
    pub shadow_rays: u32,
    /// Error threshold on a tile's `max_diff` (see [`crate::convergence::error`]).
    pub error: f32,
    /// Samples per pixel before a tile may stop.
    pub min_spp: u32,
    /// Samples per pixel after which a tile stops.
    pub max_spp: u32,
    /// Largest `rays_per_pixel` the doubling rule may reach.
    pub max_rays_per_pixel: u32,
    /// Wall-clock limit in seconds (checked after every pass), measured with [`Host::now`].
    pub time_limit: Option<f64>,
    /// Traversal scheduling.
    pub traversal: TraversalMode,
    /// The integrator.
    pub mode: RenderMode,
    /// Irradiance-cache parameters (hybrid mode).
    pub cache: CacheSettings,
}

impl Default for RenderSettings {
    fn default() -> Self {
        RenderSettings {
            width: 1024,
            height: 768,
            tile_size: TileSize::Sixteen,
            seed: 0,
            max_depth: 32,
            rr_depth: 5,
            shadow_rays: 1,
            error: 0.02,
            min_spp: 16,
            max_spp: 4096,
            max_rays_per_pixel: 256,
            time_limit: None,
            traversal: TraversalMode::Merged,
            mode: RenderMode::Pt,
            cache: CacheSettings::default(),
        }
    }
}

/// Why the render ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StopReason {
    /// Every tile met the error threshold or reached max spp.
    Converged,
    /// The time limit passed.
    TimeLimit,
    /// The host asked to stop.
    Interrupted,
}

/// What the host hears after every pass.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PassReport {
    /// Pass number, from 1.
    pub pass: u32,
    /// Tiles still active after the pass.
    pub active_tiles: u32,
    /// All tiles.
    pub total_tiles: u32,
    /// `rays_per_pixel` of the pass.
    pub rays_per_pixel: u32,
    /// Mean samples per pixel so far.
    pub spp_mean: f64,
    /// Largest `max_diff` over the active tiles (what the threshold is compared with).
    pub max_tile_error: f32,
    /// Rays traced so far.
    pub rays: u64,
    /// Seconds since the render started.
    pub elapsed_s: f64,
}

/// The host's answer to a pass.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Control {
    /// Keep rendering.
    Continue,
    /// Stop now and return the image so far.
    Stop,
}

/// A linear RGB image, row-major, top row first.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Image {
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
    /// Pixels.
    pub pixels: Vec<[f32; 3]>,
}

/// The embedding host: a clock and a progress callback.
pub trait Host {
    /// Monotonic seconds (any origin). Hosts without a clock return 0 (no time limit).
    fn now(&self) -> f64;
    /// Called after each pass. `snapshot` reads the current image from the device on demand.
    fn on_pass(
        &mut self,
        report: &PassReport,
        snapshot: &mut dyn FnMut() -> Option<Image>,
    ) -> Control {
        let _ = (report, snapshot);
        Control::Continue
    }
    /// Called once after the cache phase of a hybrid render, before the first pass, with what
    /// it built and its step times (measured with [`Host::now`]).
    fn on_cache(&mut self, report: &CacheReport, cache_s: f64) {
        let _ = (report, cache_s);
    }
    /// Called once in a hybrid render with [`RefineSchedule::Balanced`], when the driver has
    /// weighed the cache against the film (after the pass that gave every tile two samples):
    /// what the refinement did (`points` 0 where it judged none worth its rays).
    fn on_cache_refine(&mut self, report: &RefineReport) {
        let _ = report;
    }
    /// The threads the host lends the cache phase's host-side steps (records, neighbour
    /// clamping, lookup structures, coverage passes); results do not depend on it. Default:
    /// none ([`Serial`]).
    fn join(&self) -> &dyn Join {
        &Serial
    }
}

/// A host with no clock and no callback.
pub struct SilentHost;
impl Host for SilentHost {
    fn now(&self) -> f64 {
        0.0
    }
}

/// Render statistics (the `--stats` fields the driver knows).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderStats {
    /// Passes run.
    pub passes: u32,
    /// Tiles in the grid.
    pub tiles: u32,
    /// Mean samples per pixel.
    pub spp_mean: f64,
    /// Largest samples per pixel.
    pub spp_max: u32,
    /// Rays traced (camera, continuation and shadow).
    pub rays: u64,
    /// Render seconds (from the host clock).
    pub render_s: f64,
    /// Largest tile `max_diff` at the end.
    pub max_tile_error: f32,
    /// Estimated relMSE of the image: the film's variance from the odd/even halves, plus
    /// `cache_error_estimate` (bias is invisible to both).
    pub error_estimate: f64,
    /// Of `error_estimate`: the irradiance cache's frozen gather noise, which every sample of a
    /// pixel shares, so that the halves cannot see it and more samples do not reduce it (0 in
    /// pt mode; [`cache_relmse_estimate`]).
    pub cache_error_estimate: f64,
    /// Non-finite samples replaced by zero.
    pub invalid_samples: u64,
    /// Why it stopped.
    pub stop: StopReason,
    /// Seconds spent building the irradiance cache (0 in pt mode), included in `render_s`: the
    /// cache phase and the balanced refinement (`cache_refine_s`).
    pub cache_s: f64,
    /// Of `cache_s`: seconds rendering and reading back the G-buffer.
    pub cache_gbuffer_s: f64,
    /// Of `cache_s`: seconds of the first pass's quadtree placement.
    pub cache_placement_s: f64,
    /// Of `cache_s`: seconds tracing gather rays (first pass and coverage passes).
    pub cache_gather_s: f64,
    /// Of `cache_s`: seconds building records, clamping neighbours and building the lookup
    /// structures (all passes).
    pub cache_records_s: f64,
    /// Of `cache_s`: seconds of the coverage passes' CPU placement.
    pub cache_coverage_s: f64,
    /// Of `cache_s`: seconds uploading the cache to the device.
    pub cache_upload_s: f64,
    /// Of `cache_s`: seconds of the balanced refinement between passes (its gathers, merges and
    /// upload; 0 where none ran).
    pub cache_refine_s: f64,
    /// The balanced refinement's mean rounds a record ([`balanced_rounds_factor`]; 1 where none
    /// ran, 0 without a balanced decision).
    pub cache_refine_factor: f64,
    /// Frame pixels a texel of the cache's G-buffer along each axis (`--cache-scale`, auto's
    /// choice resolved; 0 in pt mode).
    pub cache_scale: u32,
    /// Records in the irradiance cache.
    pub cache_points: usize,
    /// Gather rays traced for the cache (every round of every record, the balanced
    /// refinement's included).
    pub cache_gather_rays: u64,
    /// Records gathered in more than one round (their first gather was too noisy), upfront or
    /// by the balanced refinement.
    pub cache_refined_points: usize,
    /// Records whose gathered radius came out below the first-hit probe's prediction
    /// ([`CacheReport::probe_shrunk`]; 0 without the probe).
    pub cache_probe_shrunk: usize,
    /// Cache lookups that found records.
    pub cache_hits: u64,
    /// Cache lookups that found none and fell back to path tracing.
    pub cache_misses: u64,
}

/// Frame constants for these settings.
pub fn frame_params(scene: &PreparedScene, s: &RenderSettings, grid: &TileGrid) -> FrameParams {
    FrameParams {
        width: s.width,
        height: s.height,
        tile_edge: s.tile_size.edge(),
        tiles_x: grid.tiles_x,
        seed: s.seed,
        max_depth: s.max_depth.max(1),
        rr_depth: s.rr_depth,
        shadow_rays: s.shadow_rays.clamp(1, 32),
        rays_per_pixel: 1,
        features: scene.features.bits(),
        mode: match s.mode {
            RenderMode::Pt => MODE_PT,
            RenderMode::Hybrid => MODE_HYBRID,
        },
        _pad: 0,
    }
}

/// Resolves a film into an image, each pixel the mean of its tile's `counter` samples.
pub fn resolve(grid: &TileGrid, film: &[FilmPixel], counters: &[u32]) -> Image {
    resolve_with(grid, film, counters, &Serial)
}

/// [`resolve`] with the rows of tiles resolved in parallel through `join` (the same image).
pub fn resolve_with(
    grid: &TileGrid,
    film: &[FilmPixel],
    counters: &[u32],
    join: &dyn Join,
) -> Image {
    let t2 = grid.size.pixels();
    let e = grid.size.edge();
    // The image rows a row of tiles covers, in row-major order.
    let band = |ty: usize| -> Vec<[f32; 3]> {
        let y0 = ty as u32 * e;
        let rows = (grid.height - y0).min(e);
        let mut out = vec![[0.0f32; 3]; (rows * grid.width) as usize];
        for tx in 0..grid.tiles_x {
            let tile = ty as u32 * grid.tiles_x + tx;
            let n = counters[tile as usize];
            for m in 0..t2 {
                if let Some((x, y)) = grid.pixel_of(tile, m) {
                    let p = film[(tile * t2 + m) as usize].mean(n);
                    out[((y - y0) * grid.width + x) as usize] = p.to_array();
                }
            }
        }
        out
    };
    let tiles_y = grid.tiles_y as usize;
    Image {
        width: grid.width,
        height: grid.height,
        pixels: concat_jobs(join, tiles_y, &band),
    }
}

/// Renders `scene` (already uploaded with [`Device::load_scene`]) on `device`.
pub fn render<D: Device, H: Host>(
    device: &mut D,
    scene: &PreparedScene,
    settings: &RenderSettings,
    host: &mut H,
) -> Result<(Image, RenderStats), D::Error> {
    let start = host.now();
    let grid = TileGrid::new(
        settings.width.max(1),
        settings.height.max(1),
        settings.tile_size,
    );
    let t2 = settings.tile_size.pixels();
    let mut frame = frame_params(scene, settings, &grid);
    let camera = scene.camera.frame(grid.width, grid.height);
    device.begin_frame(&frame, &camera, grid.slot_count())?;
    let (mut cache_s, mut cache) = (0.0, CacheReport::default());
    let (mut refinable, mut built) = (None, None);
    let mut refined = RefineReport::default();
    if settings.mode == RenderMode::Hybrid {
        let t0 = host.now();
        let (c, report, r) = build_cache_staged(
            device,
            scene,
            grid.width,
            grid.height,
            settings.seed,
            &settings.cache,
            host,
        )?;
        cache_s = host.now() - t0;
        cache = report;
        if r.is_some() {
            (refinable, built) = (r, Some(c));
        }
        host.on_cache(&cache, cache_s);
    }
    let tmax = (device.info().max_paths / t2).max(1);
    let mut schedule = Schedule::new(
        grid.tile_count(),
        ScheduleSettings {
            tmax,
            error: settings.error,
            min_spp: settings.min_spp,
            max_spp: settings.max_spp,
            max_rays_per_pixel: settings.max_rays_per_pixel,
        },
    );
    if refinable.is_some() {
        // The balanced refinement weighs the film at two samples per pixel.
        schedule.hold_at(2);
    }
    let mut counters = vec![0u32; grid.tile_count() as usize];
    // Allocated on first use: a device that resolves its own film needs none.
    let mut film: Vec<FilmPixel> = Vec::new();
    let mut passes = 0;
    let mut stop = StopReason::Converged;
    let mut batch_out: Vec<TileRecord> = Vec::new();
    while !schedule.is_finished() {
        let batch = schedule.next_batch();
        frame.rays_per_pixel = schedule.rays_per_pixel();
        device.begin_pass(&frame, &batch)?;
        device.generate_rays()?;
        device.run_bounces(frame.max_depth, settings.traversal)?;
        device.save()?;
        batch_out.clear();
        batch_out.resize(batch.len(), TileRecord::new(0));
        device.read_tiles(&mut batch_out)?;
        for t in &batch_out {
            counters[t.index as usize] = t.counter;
        }
        schedule.finish_batch(&batch_out);
        passes += 1;

        let elapsed = host.now() - start;
        let rays = device.counters()?.rays;
        let report = PassReport {
            pass: passes,
            active_tiles: schedule.active_len() as u32,
            total_tiles: grid.tile_count(),
            rays_per_pixel: frame.rays_per_pixel,
            spp_mean: spp_mean(&grid, &counters),
            max_tile_error: max_active_error(&schedule),
            rays,
            elapsed_s: elapsed,
        };
        let mut snapshot = || -> Option<Image> {
            let mut f = vec![FilmPixel::default(); grid.slot_count()];
            device.read_film(&mut f).ok()?;
            Some(resolve(&grid, &f, &counters))
        };
        if host.on_pass(&report, &mut snapshot) == Control::Stop {
            stop = StopReason::Interrupted;
        } else if settings.time_limit.is_some_and(|t| elapsed >= t) {
            stop = StopReason::TimeLimit;
        }
        if stop != StopReason::Converged {
            schedule.stop_all();
            break;
        }
        // The balanced refinement, once, when every tile has two samples.
        if refinable.is_some() && !schedule.is_finished() && counters.iter().all(|&c| c >= 2) {
            let r = refinable.take().expect("checked");
            let mut irradiance = built.take().expect("built beside it");
            schedule.release();
            let (film_relmse, cache_relmse) =
                film_estimates(device, &grid, &counters, &mut film, None, host.join())?;
            let spp = report.spp_mean;
            let inputs = RefineInputs {
                film_relmse,
                cache_relmse,
                spp,
                planned_spp: planned_spp(
                    &grid,
                    &schedule,
                    spp,
                    elapsed - cache_s,
                    settings.time_limit.map(|t| t - elapsed),
                ),
                film_rays: rays.saturating_sub(r.rays_after),
                cache_rays: r.cache_rays,
            };
            let factor = time_limited_factor(
                balanced_rounds_factor(&inputs),
                settings.time_limit.map(|t| t - elapsed),
                cache.gather_s,
            );
            refined = r.refine(device, scene, &mut irradiance, factor, host)?;
            refined.at_spp = spp;
            refined.planned_spp = inputs.planned_spp;
            refined.cache_relmse = inputs.cache_relmse;
            cache_s += refined.seconds;
            host.on_cache_refine(&refined);
        }
    }
    let mut image = Image {
        width: grid.width,
        height: grid.height,
        pixels: Vec::new(),
    };
    let (film_error, cache_error) = film_estimates(
        device,
        &grid,
        &counters,
        &mut film,
        Some(&mut image),
        host.join(),
    )?;
    let totals = device.counters()?;
    let (rays, invalid) = (totals.rays, totals.invalid_samples);
    let stats = RenderStats {
        passes,
        tiles: grid.tile_count(),
        spp_mean: spp_mean(&grid, &counters),
        spp_max: counters.iter().copied().max().unwrap_or(0),
        rays,
        render_s: host.now() - start,
        max_tile_error: schedule
            .all_tiles()
            .map(|t| t.max_diff)
            .fold(0.0f32, f32::max),
        error_estimate: film_error + cache_error,
        cache_error_estimate: cache_error,
        invalid_samples: invalid,
        stop,
        cache_s,
        cache_gbuffer_s: cache.gbuffer_s,
        cache_placement_s: cache.placement_s,
        cache_gather_s: cache.gather_s,
        cache_records_s: cache.records_s,
        cache_coverage_s: cache.coverage_s,
        cache_upload_s: cache.upload_s,
        cache_refine_s: refined.seconds,
        cache_refine_factor: refined.factor,
        cache_scale: cache.gbuffer_scale,
        cache_points: cache.points,
        cache_gather_rays: cache.gather_rays + refined.gather_rays,
        cache_refined_points: cache.refined_points + refined.points,
        cache_probe_shrunk: cache.probe_shrunk,
        cache_hits: totals.cache_hits,
        cache_misses: totals.cache_misses,
    };
    Ok((image, stats))
}

/// The mean samples per pixel the render will have taken when its stopping rules end it, as
/// far as they can be told now (`spp` taken in `film_s` seconds of passes): each finished tile
/// its count; each active one `max_spp` if `min_spp = max_spp`, else the count at which its
/// error, falling as `1/√n`, meets the threshold, within `[min_spp, max_spp]`; no more than
/// `time_left` seconds leave room for at the rate so far.
fn planned_spp(
    grid: &TileGrid,
    schedule: &Schedule,
    spp: f64,
    film_s: f64,
    time_left: Option<f64>,
) -> f64 {
    let st = schedule.settings();
    let (lo, hi) = (st.min_spp as f64, st.max_spp.max(st.min_spp) as f64);
    let (mut sum, mut pixels) = (0.0f64, 0.0f64);
    for t in schedule.all_tiles() {
        let n = t.counter as f64;
        let planned = if schedule.tile_finished(t) {
            n
        } else if lo >= hi {
            hi
        } else {
            let ratio = t.max_diff as f64 / st.error as f64;
            let want = n * ratio * ratio;
            if want.is_finite() {
                want.clamp(lo, hi)
            } else {
                hi
            }
        };
        let area = image_pixels(grid, t.index) as f64;
        sum += planned * area;
        pixels += area;
    }
    let mut planned = sum / pixels.max(1.0);
    if let Some(left) = time_left {
        if film_s > 0.0 {
            planned = planned.min(spp * (1.0 + left.max(0.0) / film_s));
        }
    }
    planned.max(spp)
}

fn max_active_error(s: &Schedule) -> f32 {
    s.all_tiles()
        .filter(|t| !s.tile_finished(t))
        .map(|t| t.max_diff)
        .fold(0.0f32, f32::max)
}

/// Mean samples per *image* pixel (padding excluded).
fn spp_mean(grid: &TileGrid, counters: &[u32]) -> f64 {
    let mut sum = 0.0f64;
    for (tile, &n) in counters.iter().enumerate() {
        sum += n as f64 * image_pixels(grid, tile as u32) as f64;
    }
    sum / (grid.width as f64 * grid.height as f64)
}

/// The image pixels of tile `tile` (edge tiles are cut by the image border).
fn image_pixels(grid: &TileGrid, tile: u32) -> u32 {
    let e = grid.size.edge();
    let (tx, ty) = (tile % grid.tiles_x, tile / grid.tiles_x);
    (grid.width - tx * e).min(e) * (grid.height - ty * e).min(e)
}

/// The image-wide relMSE the odd/even halves predict.
pub fn relmse_estimate(grid: &TileGrid, film: &[FilmPixel], counters: &[u32]) -> f64 {
    relmse_estimate_with(grid, film, counters, &Serial)
}

/// [`relmse_estimate`] with the tiles summed in parallel through `join` (the same value).
pub fn relmse_estimate_with(
    grid: &TileGrid,
    film: &[FilmPixel],
    counters: &[u32],
    join: &dyn Join,
) -> f64 {
    image_mean(grid, film, counters, join, &pixel_relmse_estimate)
}

/// The image-wide relMSE the irradiance cache's frozen noise adds
/// ([`crate::convergence::error::pixel_cache_relmse`]; 0 in pt mode).
pub fn cache_relmse_estimate(grid: &TileGrid, film: &[FilmPixel], counters: &[u32]) -> f64 {
    cache_relmse_estimate_with(grid, film, counters, &Serial)
}

/// [`cache_relmse_estimate`] with the tiles summed in parallel through `join` (the same value).
pub fn cache_relmse_estimate_with(
    grid: &TileGrid,
    film: &[FilmPixel],
    counters: &[u32],
    join: &dyn Join,
) -> f64 {
    image_mean(grid, film, counters, join, &pixel_cache_relmse)
}

/// The film's relMSE estimate and the cache's ([`relmse_estimate`], [`cache_relmse_estimate`])
/// after the passes so far, and with `image`, the image ([`resolve`]): reduced by the device
/// where it can ([`Device::resolve_film`]), else from the film read back into `film` (one slot
/// per film slot) on `join`'s threads.
fn film_estimates<D: Device>(
    device: &mut D,
    grid: &TileGrid,
    counters: &[u32],
    film: &mut Vec<FilmPixel>,
    image: Option<&mut Image>,
    join: &dyn Join,
) -> Result<(f64, f64), D::Error> {
    let mut sums = vec![TileEstimateSums::default(); grid.tile_count() as usize];
    let mut pixels = match &image {
        Some(_) => vec![[0.0f32; 3]; (grid.width * grid.height) as usize],
        None => Vec::new(),
    };
    let wanted = image.is_some().then_some(&mut pixels[..]);
    if device.resolve_film(counters, wanted, &mut sums)? {
        if let Some(img) = image {
            img.pixels = pixels;
        }
        // The tiles' sums in tile order, as image_mean adds its own.
        let mean = |s: f64, n: u64| if n == 0 { f64::INFINITY } else { s / n as f64 };
        let (mut fs, mut fn_, mut cs, mut cn) = (0.0f64, 0u64, 0.0f64, 0u64);
        for t in &sums {
            fs += t.relmse_sum as f64;
            fn_ += t.relmse_pixels as u64;
            cs += t.cache_sum as f64;
            cn += t.cache_pixels as u64;
        }
        return Ok((mean(fs, fn_), mean(cs, cn)));
    }
    if film.len() != grid.slot_count() {
        *film = vec![FilmPixel::default(); grid.slot_count()];
    }
    device.read_film(film)?;
    if let Some(img) = image {
        *img = resolve_with(grid, film, counters, join);
    }
    Ok((
        relmse_estimate_with(grid, film, counters, join),
        cache_relmse_estimate_with(grid, film, counters, join),
    ))
}

/// The mean of a per-pixel figure over the image's pixels where it is finite (`+inf` if none).
/// Each tile's sum and count come first, then the tiles' in tile order, so the value does not
/// depend on how `join` splits the tiles.
fn image_mean(
    grid: &TileGrid,
    film: &[FilmPixel],
    counters: &[u32],
    join: &dyn Join,
    per_pixel: &(dyn Fn(&FilmPixel, u32) -> f32 + Sync),
) -> f64 {
    let t2 = grid.size.pixels();
    let edge = grid.size.edge();
    let mut tiles = vec![(0.0f64, 0u32); grid.tile_count() as usize];
    fill_with(join, &mut tiles, 64, &|tile| {
        let tile = tile as u32;
        let n = counters[tile as usize];
        let slots = &film[(tile * t2) as usize..((tile + 1) * t2) as usize];
        let (tx, ty) = (tile % grid.tiles_x, tile / grid.tiles_x);
        let inside = (tx + 1) * edge <= grid.width && (ty + 1) * edge <= grid.height;
        let (mut sum, mut count) = (0.0f64, 0u32);
        for (m, px) in slots.iter().enumerate() {
            if inside || grid.pixel_of(tile, m as u32).is_some() {
                let e = per_pixel(px, n);
                if e.is_finite() {
                    sum += e as f64;
                    count += 1;
                }
            }
        }
        (sum, count)
    });
    let (sum, count) = tiles.iter().fold((0.0f64, 0usize), |(s, c), &(ts, tc)| {
        (s + ts, c + tc as usize)
    });
    if count == 0 {
        f64::INFINITY
    } else {
        sum / count as f64
    }
}

/// A host with a wall clock and no callback (needs the `std` feature).
#[cfg(feature = "std")]
pub struct ClockHost(std::time::Instant);

#[cfg(feature = "std")]
impl ClockHost {
    /// Starts the clock now.
    pub fn new() -> ClockHost {
        ClockHost(std::time::Instant::now())
    }
}

#[cfg(feature = "std")]
impl Default for ClockHost {
    fn default() -> Self {
        ClockHost::new()
    }
}

#[cfg(feature = "std")]
impl Host for ClockHost {
    fn now(&self) -> f64 {
        self.0.elapsed().as_secs_f64()
    }
}
