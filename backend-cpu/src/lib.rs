//! # candela-cpu
//!
//! The scalar CPU [`Device`] of Candela. Each of the seven stages is a plain loop over the
//! pass's live paths, calling the per-path reference functions of
//! [`candela_core::integrator`] and [`candela_core::accel`], split across threads with
//! `std::thread::scope` ([`parallel`]). Images do not depend on the thread count: random
//! numbers are keyed by pixel, sample, bounce and dimension, never by thread.
//!
//! ```no_run
//! use candela_core::{accel::KdParams, driver, scene::{PreparedScene, Scene}};
//! use candela_core::device::Device;
//! # fn scene() -> Scene { Scene::default() }
//! let prepared = PreparedScene::new(&scene(), &KdParams::default()).unwrap();
//! let mut device = candela_cpu::CpuDevice::new(0);
//! device.load_scene(&prepared).unwrap();
//! let settings = driver::RenderSettings { width: 320, height: 240, ..Default::default() };
//! let (image, stats) = driver::render(&mut device, &prepared, &settings, &mut driver::SilentHost).unwrap();
//! ```

pub mod parallel;
pub use parallel::ThreadJoin;
mod stages;
mod wavefront;

use std::sync::Arc;

use candela_core::convergence::{FilmPixel, TileRecord};
use candela_core::device::{
    min_hits_of_distances, Device, DeviceCounters, DeviceInfo, TraversalMode,
};
use candela_core::geometry::{Hit, Ray};
use candela_core::integrator::FrameParams;
use candela_core::irradiance::{
    CachePoint, GBufferGrid, GBufferTexel, GatherSample, IrradianceCache, RecordParams,
    Stratification,
};
use candela_core::scene::{CameraFrame, PreparedScene};

use wavefront::Wavefront;

/// Errors of the CPU device (only misuse: it has no device to lose).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CpuError {
    /// A stage was called before `load_scene` / `begin_frame`.
    NotReady(&'static str),
    /// A buffer passed in has the wrong length.
    SizeMismatch(&'static str),
}

impl std::fmt::Display for CpuError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            CpuError::NotReady(what) => write!(f, "cpu device: {what} called before it was set up"),
            CpuError::SizeMismatch(what) => write!(f, "cpu device: {what} has the wrong length"),
        }
    }
}

impl std::error::Error for CpuError {}

/// Paths per pass: 1024 tiles of 16×16 at one ray per pixel.
pub const DEFAULT_MAX_PATHS: u32 = 1024 * 256;

/// The CPU device.
pub struct CpuDevice {
    threads: usize,
    max_paths: u32,
    scene: Option<Arc<PreparedScene>>,
    frame: Option<FrameParams>,
    camera: Option<CameraFrame>,
    film: Vec<FilmPixel>,
    tiles: Vec<TileRecord>,
    wave: Wavefront,
    cache: Option<Arc<IrradianceCache>>,
    counters: DeviceCounters,
}

impl CpuDevice {
    /// A device using `threads` threads (0 = all available cores).
    pub fn new(threads: usize) -> CpuDevice {
        let threads = if threads == 0 {
            parallel::default_threads()
        } else {
            threads
        };
        CpuDevice {
            threads,
            max_paths: DEFAULT_MAX_PATHS,
            scene: None,
            frame: None,
            camera: None,
            film: Vec::new(),
            tiles: Vec::new(),
            wave: Wavefront::default(),
            cache: None,
            counters: DeviceCounters::default(),
        }
    }

    /// Changes the ray budget of a pass (the paper's `TMAX · T²`).
    pub fn with_max_paths(mut self, max_paths: u32) -> CpuDevice {
        self.max_paths = max_paths.max(64);
        self
    }

    /// Threads in use.
    pub fn threads(&self) -> usize {
        self.threads
    }

    fn ready(&self, what: &'static str) -> Result<(Arc<PreparedScene>, FrameParams), CpuError> {
        match (&self.scene, self.frame) {
            (Some(s), Some(f)) => Ok((s.clone(), f)),
            _ => Err(CpuError::NotReady(what)),
        }
    }
}

/// The CPU's model name from `/proc/cpuinfo` (Linux), or a generic name.
pub fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|n| n.trim().to_string())
        })
        .unwrap_or_else(|| format!("{} CPU", std::env::consts::ARCH))
}

impl Device for CpuDevice {
    type Error = CpuError;

    fn info(&self) -> DeviceInfo {
        DeviceInfo {
            backend: "cpu",
            name: format!("{} ({} threads)", cpu_name(), self.threads),
            max_paths: self.max_paths,
        }
    }

    fn load_scene(&mut self, scene: &PreparedScene) -> Result<(), CpuError> {
        self.scene = Some(Arc::new(scene.clone()));
        Ok(())
    }

    fn begin_frame(
        &mut self,
        frame: &FrameParams,
        camera: &CameraFrame,
        slots: usize,
    ) -> Result<(), CpuError> {
        self.frame = Some(*frame);
        self.camera = Some(*camera);
        self.film.clear();
        self.film.resize(slots, FilmPixel::default());
        self.counters = DeviceCounters::default();
        self.cache = None;
        Ok(())
    }

    fn begin_pass(&mut self, frame: &FrameParams, tiles: &[TileRecord]) -> Result<(), CpuError> {
        if self.frame.is_none() {
            return Err(CpuError::NotReady("begin_pass"));
        }
        self.frame = Some(*frame);
        self.tiles.clear();
        self.tiles.extend_from_slice(tiles);
        Ok(())
    }

    fn generate_rays(&mut self) -> Result<(), CpuError> {
        let (_, frame) = self.ready("generate_rays")?;
        let camera = self.camera.ok_or(CpuError::NotReady("generate_rays"))?;
        self.counters.rays +=
            stages::generate(self.threads, &frame, &camera, &self.tiles, &mut self.wave);
        Ok(())
    }

    fn traverse(&mut self) -> Result<(), CpuError> {
        let (scene, _) = self.ready("traverse")?;
        stages::traverse(self.threads, &scene, &mut self.wave);
        Ok(())
    }

    fn intersect(&mut self) -> Result<u32, CpuError> {
        let (scene, _) = self.ready("intersect")?;
        Ok(stages::intersect(self.threads, &scene, &mut self.wave))
    }

    fn traverse_intersect(&mut self) -> Result<(), CpuError> {
        let (scene, _) = self.ready("traverse_intersect")?;
        stages::traverse_intersect(self.threads, &scene, &mut self.wave);
        Ok(())
    }

    fn shadow(&mut self) -> Result<(), CpuError> {
        let (scene, frame) = self.ready("shadow")?;
        self.counters.rays += stages::shadow(self.threads, &scene, &frame, &mut self.wave);
        Ok(())
    }

    fn shade(&mut self) -> Result<(), CpuError> {
        let (scene, frame) = self.ready("shade")?;
        let (hits, misses) = stages::shade(
            self.threads,
            &scene,
            &frame,
            self.cache.as_deref(),
            &mut self.wave,
        );
        self.counters.cache_hits += hits;
        self.counters.cache_misses += misses;
        Ok(())
    }

    fn materials(&mut self) -> Result<(), CpuError> {
        let (scene, frame) = self.ready("materials")?;
        self.counters.rays += stages::materials(self.threads, &scene, &frame, &mut self.wave);
        Ok(())
    }

    /// Stages 2–6 per bounce: the traversal stage, then shadow, shade and materials fused lane
    /// by lane (`stages::bounce`: one vertex per lane and bounce) — the same results, bit for
    /// bit, as [`candela_core::device::step_bounces`] running the stages one by one.
    fn run_bounces(&mut self, bounces: u32, traversal: TraversalMode) -> Result<(), CpuError> {
        let (scene, frame) = self.ready("run_bounces")?;
        for _bounce in 0..bounces {
            if self.wave.len() == 0 {
                break;
            }
            match traversal {
                TraversalMode::Merged => {
                    stages::traverse_intersect(self.threads, &scene, &mut self.wave)
                }
                TraversalMode::Split => {
                    // The kd-restart rounds of step_bounces.
                    for _round in 0..4096 {
                        stages::traverse(self.threads, &scene, &mut self.wave);
                        if stages::intersect(self.threads, &scene, &mut self.wave) == 0 {
                            break;
                        }
                    }
                }
            }
            let c = stages::bounce(
                self.threads,
                &scene,
                &frame,
                self.cache.as_deref(),
                &mut self.wave,
            );
            self.counters.rays += c.rays;
            self.counters.cache_hits += c.cache_hits;
            self.counters.cache_misses += c.cache_misses;
        }
        Ok(())
    }

    fn alive_paths(&mut self) -> Result<u32, CpuError> {
        Ok(self.wave.len() as u32)
    }

    fn save(&mut self) -> Result<(), CpuError> {
        let (_, frame) = self.ready("save")?;
        self.counters.invalid_samples += stages::save(
            self.threads,
            &frame,
            &mut self.tiles,
            &mut self.film,
            &mut self.wave,
        );
        Ok(())
    }

    fn read_tiles(&mut self, out: &mut [TileRecord]) -> Result<(), CpuError> {
        if out.len() != self.tiles.len() {
            return Err(CpuError::SizeMismatch("read_tiles output"));
        }
        out.copy_from_slice(&self.tiles);
        Ok(())
    }

    fn read_film(&mut self, out: &mut [FilmPixel]) -> Result<(), CpuError> {
        if out.len() != self.film.len() {
            return Err(CpuError::SizeMismatch("read_film output"));
        }
        out.copy_from_slice(&self.film);
        Ok(())
    }

    fn counters(&mut self) -> Result<DeviceCounters, CpuError> {
        Ok(self.counters)
    }

    fn gbuffer_scaled(&mut self, scale: u32, out: &mut [GBufferTexel]) -> Result<(), CpuError> {
        let (scene, frame) = self.ready("gbuffer")?;
        let camera = self.camera.ok_or(CpuError::NotReady("gbuffer"))?;
        let grid = GBufferGrid::new(frame.width, frame.height, scale);
        if out.len() != grid.texels() {
            return Err(CpuError::SizeMismatch("gbuffer output"));
        }
        self.counters.rays += out.len() as u64;
        stages::gbuffer(self.threads, &scene, &grid, &camera, out);
        Ok(())
    }

    fn gather(
        &mut self,
        points: &[CachePoint],
        strat: &Stratification,
        out: &mut [GatherSample],
    ) -> Result<(), CpuError> {
        let (scene, frame) = self.ready("gather")?;
        if out.len() != points.len() * strat.rays() as usize {
            return Err(CpuError::SizeMismatch("gather output"));
        }
        self.counters.rays += stages::gather(self.threads, &scene, &frame, points, strat, out);
        Ok(())
    }

    fn gather_min_hits(
        &mut self,
        points: &[CachePoint],
        first_index: u32,
        strat: &Stratification,
        rp: &RecordParams,
        out: &mut [f32],
    ) -> Result<(), CpuError> {
        let (scene, frame) = self.ready("gather_min_hits")?;
        if out.len() != points.len() {
            return Err(CpuError::SizeMismatch("gather_min_hits output"));
        }
        let mut dist = vec![0.0f32; points.len() * strat.rays() as usize];
        self.counters.rays += stages::gather_first_hits(
            self.threads,
            &scene,
            &frame,
            points,
            first_index,
            strat,
            &mut dist,
        );
        min_hits_of_distances(strat, rp, &dist, out);
        Ok(())
    }

    fn upload_cache(&mut self, cache: &IrradianceCache) -> Result<(), CpuError> {
        self.cache = Some(Arc::new(cache.clone()));
        Ok(())
    }

    fn trace(
        &mut self,
        rays: &[Ray],
        hits: &mut [Hit],
        mode: TraversalMode,
    ) -> Result<(), CpuError> {
        let scene = self.scene.clone().ok_or(CpuError::NotReady("trace"))?;
        if rays.len() != hits.len() {
            return Err(CpuError::SizeMismatch("trace hits"));
        }
        stages::trace(self.threads, &scene, rays, hits, mode);
        Ok(())
    }
}
