//! Shared setup of the `wgpu_*` tests: the device (or a printed skip when no adapter at all can
//! be created; under `CI=true` a missing adapter fails, so a broken lavapipe install cannot
//! hide), a random-ray generator and scene helpers.

#![allow(dead_code)]

use candela_core::accel::KdParams;
use candela_core::device::TraversalMode;
use candela_core::geometry::Ray;
use candela_core::scene::PreparedScene;
use candela_core::Vec3;
use candela_wgpu::{MergedKernel, WgpuDevice};

/// Every traversal kernel a test runs on the GPU: merged per ray (the default, indirect bounce
/// loop), merged persistent threads, and the split leaf-list kernels.
pub const TRAVERSALS: [(&str, TraversalMode, MergedKernel); 3] = [
    ("merged", TraversalMode::Merged, MergedKernel::PerRay),
    (
        "persistent",
        TraversalMode::Merged,
        MergedKernel::Persistent,
    ),
    ("split", TraversalMode::Split, MergedKernel::PerRay),
];

/// The wgpu device, or `None` (with a notice) when no adapter exists outside CI.
pub fn device() -> Option<WgpuDevice> {
    match WgpuDevice::new() {
        Ok(d) => {
            eprintln!("wgpu adapter: {}", d.adapter_info().name);
            Some(d)
        }
        Err(e) => {
            if std::env::var("CI").is_ok_and(|v| v == "true") {
                panic!("CI=true but no wgpu adapter: {e} (is mesa-vulkan-drivers installed?)");
            }
            eprintln!("SKIPPED: no wgpu adapter on this machine ({e})");
            None
        }
    }
}

/// xorshift32 in [0, 1).
pub struct Rnd(pub u32);

impl Rnd {
    /// Next number.
    pub fn f(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        (self.0 >> 8) as f32 / 16_777_216.0
    }
    /// A point in the box.
    pub fn in_box(&mut self, lo: Vec3, hi: Vec3) -> Vec3 {
        lo + (hi - lo) * Vec3::new(self.f(), self.f(), self.f())
    }
}

/// The built-in Cornell teapot, prepared.
pub fn builtin() -> PreparedScene {
    let loaded = candela_io::builtin_scene();
    PreparedScene::new(&loaded.scene, &KdParams::default()).expect("built-in scene")
}

/// `n` random rays between random points of (a slightly enlarged) scene box; some start
/// inside, some outside, with mixed lengths and a few axis-aligned directions.
pub fn random_rays(scene: &PreparedScene, n: usize, seed: u32) -> Vec<Ray> {
    let b = scene.tree.bounds;
    let pad = (b.max - b.min) * 0.2;
    let (lo, hi) = (b.min - pad, b.max + pad);
    let mut r = Rnd(seed | 1);
    (0..n)
        .map(|i| {
            let o = r.in_box(lo, hi);
            let mut d = r.in_box(lo, hi) - o;
            if i % 17 == 0 {
                // Axis-aligned: exercises zero direction components and in-plane rays.
                d = Vec3::new(d.x, 0.0, 0.0);
            }
            let t_max = if i % 3 == 0 { 1.0 } else { f32::INFINITY };
            Ray::new(o, d, 0.0, t_max)
        })
        .collect()
}

/// Reads a `candela trace` ray file if it exists.
pub fn read_rays(path: &std::path::Path) -> Option<Vec<Ray>> {
    let bytes = std::fs::read(path).ok()?;
    Some(
        bytes
            .chunks_exact(32)
            .map(|c| {
                let mut r = [0f32; 8];
                for (i, v) in r.iter_mut().enumerate() {
                    *v = f32::from_le_bytes([c[4 * i], c[4 * i + 1], c[4 * i + 2], c[4 * i + 3]]);
                }
                Ray::from_record(r)
            })
            .collect(),
    )
}
