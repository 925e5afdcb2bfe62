//! The backend-generic test harness: every hard case is written once against [`TestBackend`]
//! and runs on every entry of [`backends`].
//!
//! A backend is anything implementing `candela_core::device::Device`; [`DeviceBackend`] adapts
//! one. To put a new backend under the whole suite, add it to [`backends`] (see the marked
//! place there) — no test needs to change.

use candela_core::device::{Device, TraversalMode};
use candela_core::driver::{self, Host, Image, RenderSettings, RenderStats, SilentHost};
use candela_core::geometry::{Hit, Ray};
use candela_core::integrator::FrameParams;
use candela_core::parallel::Join;
use candela_core::scene::PreparedScene;
use candela_core::tiles::TileGrid;
use candela_cpu::{CpuDevice, ThreadJoin};

/// What a hard case needs from a backend: closest hits of a ray batch, and a full render.
pub trait TestBackend {
    /// A short name for failure messages (`"cpu"`, `"cpu-split"`, `"wgpu"`).
    fn name(&self) -> String;
    /// Uploads `scene` and returns the closest hit of every ray (`Hit::MISS` for misses).
    fn trace(&mut self, scene: &PreparedScene, rays: &[Ray]) -> Vec<Hit>;
    /// Uploads `scene` and renders it with `settings` through the core driver.
    fn render(&mut self, scene: &PreparedScene, settings: &RenderSettings) -> (Image, RenderStats);
}

/// Any [`Device`] as a [`TestBackend`], with a fixed traversal scheduling.
pub struct DeviceBackend<D: Device> {
    name: String,
    traversal: TraversalMode,
    device: D,
}

impl<D: Device> DeviceBackend<D> {
    /// Wraps `device`; `traversal` is used for both tracing and rendering.
    pub fn new(name: &str, traversal: TraversalMode, device: D) -> DeviceBackend<D> {
        DeviceBackend {
            name: name.to_string(),
            traversal,
            device,
        }
    }
}

impl<D: Device> TestBackend for DeviceBackend<D> {
    fn name(&self) -> String {
        self.name.clone()
    }

    fn trace(&mut self, scene: &PreparedScene, rays: &[Ray]) -> Vec<Hit> {
        let name = &self.name;
        self.device
            .load_scene(scene)
            .unwrap_or_else(|e| panic!("{name}: load_scene: {e}"));
        let mut hits = vec![Hit::MISS; rays.len()];
        self.device
            .trace(rays, &mut hits, self.traversal)
            .unwrap_or_else(|e| panic!("{name}: trace: {e}"));
        hits
    }

    fn render(&mut self, scene: &PreparedScene, settings: &RenderSettings) -> (Image, RenderStats) {
        let name = &self.name;
        self.device
            .load_scene(scene)
            .unwrap_or_else(|e| panic!("{name}: load_scene: {e}"));
        let settings = RenderSettings {
            traversal: self.traversal,
            ..*settings
        };
        driver::render(&mut self.device, scene, &settings, &mut SilentHost)
            .unwrap_or_else(|e| panic!("{name}: render: {e}"))
    }
}

/// Every backend the suite runs on. The CPU backend is listed twice, once per traversal
/// scheduling (merged kernel, and the paper's split kernels with kd-restart), since the two
/// are separate code paths that must give identical answers.
pub fn backends() -> Vec<Box<dyn TestBackend>> {
    #[allow(unused_mut)]
    let mut list: Vec<Box<dyn TestBackend>> = vec![
        Box::new(DeviceBackend::new(
            "cpu",
            TraversalMode::Merged,
            CpuDevice::new(0),
        )),
        Box::new(DeviceBackend::new(
            "cpu-split",
            TraversalMode::Split,
            CpuDevice::new(0),
        )),
    ];

    // The wgpu backend, on whatever adapter the machine has (lavapipe in CI). Without one the
    // GPU cases are skipped — except in CI, where a missing adapter is a broken install.
    match (
        candela_wgpu::WgpuDevice::new_blocking(),
        candela_wgpu::WgpuDevice::new_blocking(),
    ) {
        (Ok(merged), Ok(split)) => {
            list.push(Box::new(DeviceBackend::new(
                "wgpu",
                TraversalMode::Merged,
                merged,
            )));
            list.push(Box::new(DeviceBackend::new(
                "wgpu-split",
                TraversalMode::Split,
                split,
            )));
        }
        (Err(e), _) | (_, Err(e)) => {
            assert!(
                std::env::var_os("CI").is_none(),
                "CI has no wgpu adapter: {e}"
            );
            eprintln!("SKIPPED wgpu backend: {e}");
        }
    }

    list
}

/// Runs `case` on every backend, naming the backend in any panic.
pub fn for_each_backend(mut case: impl FnMut(&mut dyn TestBackend)) {
    for mut b in backends() {
        eprintln!("backend {}", b.name());
        case(b.as_mut());
    }
}

/// Mean, sample standard deviation and the standard error of the mean of one channel over all
/// pixels (pixels are independent estimates, so `se` is the statistical uncertainty of `mean`).
pub fn pixel_stats(img: &Image, channel: usize) -> (f64, f64, f64) {
    let n = img.pixels.len() as f64;
    let mean = img.pixels.iter().map(|p| p[channel] as f64).sum::<f64>() / n;
    let var = img
        .pixels
        .iter()
        .map(|p| (p[channel] as f64 - mean).powi(2))
        .sum::<f64>()
        / (n - 1.0).max(1.0);
    (mean, var.sqrt(), (var / n).sqrt())
}

/// True when every channel of every pixel is finite.
pub fn all_finite(img: &Image) -> bool {
    img.pixels.iter().flatten().all(|c| c.is_finite())
}

/// `begin_frame` on `dev` (its scene already loaded) for a frame of `s`, as the driver begins
/// one; returns the frame constants and the tile grid, for tests that drive the stages or the
/// cache phase themselves.
pub fn begin_frame<D: Device>(
    dev: &mut D,
    scene: &PreparedScene,
    s: &RenderSettings,
) -> (FrameParams, TileGrid)
where
    D::Error: std::fmt::Debug,
{
    let grid = TileGrid::new(s.width, s.height, s.tile_size);
    let frame = driver::frame_params(scene, s, &grid);
    let camera = scene.camera.frame(grid.width, grid.height);
    dev.begin_frame(&frame, &camera, grid.slot_count()).unwrap();
    (frame, grid)
}

/// A host that lends [`ThreadJoin`]'s threads to the driver's and the cache phase's host-side
/// steps, and has no clock (its `now` is always 0).
pub struct ThreadedHost(pub ThreadJoin);

impl Host for ThreadedHost {
    fn now(&self) -> f64 {
        0.0
    }
    fn join(&self) -> &dyn Join {
        &self.0
    }
}
