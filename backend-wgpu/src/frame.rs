//! Per-frame buffers, allocated once in `begin_frame` and reused by every pass: the uniforms,
//! the control words, the pass's tiles, the film, and the structure-of-arrays lane buffers
//! (rays and paths twice, for the compaction's ping-pong). Also the bind groups of every kernel
//! for both ping-pong parities.

use std::collections::HashMap;

use candela_core::accel::{LeafList, TraceState};
use candela_core::convergence::{FilmPixel, TileRecord};
use candela_core::geometry::{Hit, Ray};
use candela_core::integrator::{FrameParams, PathState};
use candela_core::scene::CameraFrame;
use candela_shaders::records::{ctrl, dispatch};
use candela_shaders::Kernel;

use crate::error::WgpuError;
use crate::gpu::Gpu;
use crate::programs::Programs;
use crate::scene::SceneBuffers;

/// Bytes one lane occupies across all lane buffers.
pub const LANE_BYTES: u64 = (2 * std::mem::size_of::<Ray>()
    + 2 * std::mem::size_of::<PathState>()
    + std::mem::size_of::<Hit>()
    + 4
    + std::mem::size_of::<TraceState>()
    + std::mem::size_of::<LeafList>()
    + 4
    + 16) as u64;

/// The buffers of one frame.
pub struct FrameBuffers {
    /// Lanes the buffers hold.
    pub capacity: u32,
    /// Film pixels.
    pub slots: u32,
    /// `FrameParams` uniform.
    pub frame: wgpu::Buffer,
    /// `CameraFrame` uniform.
    pub camera: wgpu::Buffer,
    /// Control words (`records::ctrl`).
    pub ctrl: wgpu::Buffer,
    /// The pass's tiles.
    pub tiles: wgpu::Buffer,
    /// The film.
    pub film: wgpu::Buffer,
    /// Per-path results by path id.
    pub results: wgpu::Buffer,
    /// Rays, twice (ping-pong).
    pub rays: [wgpu::Buffer; 2],
    /// Paths, twice (ping-pong).
    pub paths: [wgpu::Buffer; 2],
    /// Closest hits.
    pub hits: wgpu::Buffer,
    /// Shadow masks.
    pub masks: wgpu::Buffer,
    /// Split traversal states.
    pub trace: wgpu::Buffer,
    /// Split traversal leaf lists.
    pub leaves: wgpu::Buffer,
    /// Compaction: per-lane local prefix and flag.
    pub scan: wgpu::Buffer,
    /// Compaction: block totals, then block offsets.
    pub block_sums: wgpu::Buffer,
    /// Indirect dispatch arguments for the current lane count (`records::dispatch`).
    pub dispatch: wgpu::Buffer,
    groups: HashMap<(Kernel, usize), wgpu::BindGroup>,
}

impl FrameBuffers {
    /// Allocates a frame of `slots` film pixels and `capacity` lanes, checking every buffer
    /// against the adapter's limits first.
    pub fn new(gpu: &Gpu, slots: u32, capacity: u32) -> Result<FrameBuffers, WgpuError> {
        let cap = capacity.max(1) as u64;
        let sz = |n: usize| n as u64 * cap;
        gpu.check_binding(
            "film",
            slots as u64 * std::mem::size_of::<FilmPixel>() as u64,
        )?;
        gpu.check_binding("leaf-list buffer", sz(std::mem::size_of::<LeafList>()))?;
        gpu.check_binding("path buffer", sz(std::mem::size_of::<PathState>()))?;
        gpu.scoped(|| {
            let max_tiles = (cap / 64 + 1) * std::mem::size_of::<TileRecord>() as u64;
            let blocks = cap.div_ceil(256) + 1;
            Ok(FrameBuffers {
                capacity: capacity.max(1),
                slots,
                frame: gpu.uniform("frame", std::mem::size_of::<FrameParams>() as u64),
                camera: gpu.uniform("camera", std::mem::size_of::<CameraFrame>() as u64),
                ctrl: gpu.storage("ctrl", (ctrl::WORDS * 4) as u64)?,
                tiles: gpu.storage("tiles", max_tiles)?,
                film: gpu.storage(
                    "film",
                    slots as u64 * std::mem::size_of::<FilmPixel>() as u64,
                )?,
                results: gpu.storage("results", sz(16))?,
                rays: [
                    gpu.storage("rays", sz(std::mem::size_of::<Ray>()))?,
                    gpu.storage("rays", sz(std::mem::size_of::<Ray>()))?,
                ],
                paths: [
                    gpu.storage("paths", sz(std::mem::size_of::<PathState>()))?,
                    gpu.storage("paths", sz(std::mem::size_of::<PathState>()))?,
                ],
                hits: gpu.storage("hits", sz(std::mem::size_of::<Hit>()))?,
                masks: gpu.storage("masks", sz(4))?,
                trace: gpu.storage("trace states", sz(std::mem::size_of::<TraceState>()))?,
                leaves: gpu.storage("leaf lists", sz(std::mem::size_of::<LeafList>()))?,
                scan: gpu.storage("scan", sz(4))?,
                block_sums: gpu.storage("block sums", blocks * 4)?,
                dispatch: gpu.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("dispatch args"),
                    size: (dispatch::WORDS * 4) as u64,
                    usage: wgpu::BufferUsages::STORAGE
                        | wgpu::BufferUsages::INDIRECT
                        | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
                groups: HashMap::new(),
            })
        })
    }

    /// (Re)creates the bind groups of every kernel for both parities.
    pub fn bind(
        &mut self,
        gpu: &Gpu,
        programs: &Programs,
        scene: &SceneBuffers,
    ) -> Result<(), WgpuError> {
        let mut groups = HashMap::new();
        gpu.scoped(|| {
            let fused = Kernel::FUSED.into_iter().filter(|&k| programs.has(k));
            for k in Kernel::ALL.into_iter().chain(fused) {
                for parity in 0..2 {
                    let entries: Vec<wgpu::BindGroupEntry> = k
                        .bindings()
                        .iter()
                        .map(|&b| wgpu::BindGroupEntry {
                            binding: b,
                            resource: self.resource(b, parity, scene).as_entire_binding(),
                        })
                        .collect();
                    let g = gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some(k.entry_point()),
                        layout: &programs.get(k).layout,
                        entries: &entries,
                    });
                    groups.insert((k, parity), g);
                }
            }
            Ok(())
        })?;
        self.groups = groups;
        Ok(())
    }

    fn resource<'a>(&'a self, binding: u32, p: usize, scene: &'a SceneBuffers) -> &'a wgpu::Buffer {
        match binding {
            0 => &self.frame,
            1 => &self.camera,
            2 => &scene.info_buf,
            3 => &self.ctrl,
            4 => &scene.tris,
            5 => &scene.scene_u,
            6 => &scene.scene_f,
            7 => &self.tiles,
            8 => &self.film,
            9 => &self.results,
            10 => &self.rays[p],
            11 => &self.paths[p],
            12 => &self.hits,
            13 => &self.masks,
            14 => &self.trace,
            15 => &self.leaves,
            16 => &self.rays[1 - p],
            17 => &self.paths[1 - p],
            18 => &self.scan,
            40 => &self.dispatch,
            _ => &self.block_sums,
        }
    }

    /// The bind group of `k` at ping-pong parity `p`.
    pub fn group(&self, k: Kernel, p: usize) -> Option<&wgpu::BindGroup> {
        self.groups.get(&(k, p))
    }

    /// True once [`FrameBuffers::bind`] has run.
    pub fn is_bound(&self) -> bool {
        !self.groups.is_empty()
    }

    // ---- hybrid mode (`crate::hybrid`) ----

    /// The frame's or scene's buffer behind `binding` at parity `p`; `None` for the hybrid-mode
    /// bindings (`candela_shaders::HYBRID_BINDINGS`), which `crate::hybrid` owns.
    pub(crate) fn shared_resource<'a>(
        &'a self,
        binding: u32,
        p: usize,
        scene: &'a SceneBuffers,
    ) -> Option<&'a wgpu::Buffer> {
        (!candela_shaders::HYBRID_BINDINGS.contains(&binding))
            .then(|| self.resource(binding, p, scene))
    }

    /// Adds (or replaces) the bind group of a kernel [`FrameBuffers::bind`] does not make (the
    /// hybrid kernels). [`FrameBuffers::bind`] drops them again.
    pub(crate) fn insert_group(&mut self, k: Kernel, p: usize, group: wgpu::BindGroup) {
        self.groups.insert((k, p), group);
    }
}
