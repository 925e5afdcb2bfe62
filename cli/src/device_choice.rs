//! `--backend`: the device a command runs on, chosen at run time. An enum over the concrete
//! backends (no `dyn`: the `Device` trait has associated types), delegating every stage.

use candela_core::convergence::{FilmPixel, TileEstimateSums, TileRecord};
use candela_core::device::{Device, DeviceCounters, DeviceInfo, TraversalMode};
use candela_core::geometry::{Hit, Ray};
use candela_core::integrator::FrameParams;
use candela_core::irradiance::{
    CachePoint, CacheRecord, FirstRound, GBufferTexel, GatherRounds, GatherSample, IrradianceCache,
    RecordParams, Stratification,
};
use candela_core::scene::{CameraFrame, PreparedScene};
use candela_cpu::CpuDevice;
use candela_wgpu::WgpuDevice;

use crate::args::{Backend, WgpuArgs};

/// The device of `--backend` (`threads` applies to the CPU backend, `wgpu` to the wgpu one).
pub fn open(backend: Backend, threads: usize, wgpu: &WgpuArgs) -> Result<AnyDevice, String> {
    Ok(match backend {
        Backend::Cpu => AnyDevice::Cpu(CpuDevice::new(threads)),
        Backend::Wgpu => {
            let mut d = WgpuDevice::new().map_err(|e| format!("--backend wgpu: {e}"))?;
            if let Some(lanes) = wgpu.tail_lanes {
                d.set_tail_lanes(lanes);
            }
            if let Some(bounces) = wgpu.bounce_chunk {
                d.set_bounce_chunk(bounces);
            }
            AnyDevice::Wgpu(d)
        }
    })
}

/// One of the backends.
// One device per process: the size difference of the variants costs nothing.
#[allow(clippy::large_enum_variant)]
pub enum AnyDevice {
    /// The CPU backend.
    Cpu(CpuDevice),
    /// The wgpu backend.
    Wgpu(WgpuDevice),
}

macro_rules! both {
    ($self:ident, $d:ident => $e:expr) => {
        match $self {
            AnyDevice::Cpu($d) => $e.map_err(|e| e.to_string()),
            AnyDevice::Wgpu($d) => $e.map_err(|e| e.to_string()),
        }
    };
}

impl Device for AnyDevice {
    type Error = String;

    fn info(&self) -> DeviceInfo {
        match self {
            AnyDevice::Cpu(d) => d.info(),
            AnyDevice::Wgpu(d) => d.info(),
        }
    }
    fn load_scene(&mut self, scene: &PreparedScene) -> Result<(), String> {
        both!(self, d => d.load_scene(scene))
    }
    fn begin_frame(
        &mut self,
        f: &FrameParams,
        c: &CameraFrame,
        slots: usize,
    ) -> Result<(), String> {
        both!(self, d => d.begin_frame(f, c, slots))
    }
    fn begin_pass(&mut self, f: &FrameParams, tiles: &[TileRecord]) -> Result<(), String> {
        both!(self, d => d.begin_pass(f, tiles))
    }
    fn generate_rays(&mut self) -> Result<(), String> {
        both!(self, d => d.generate_rays())
    }
    fn traverse(&mut self) -> Result<(), String> {
        both!(self, d => d.traverse())
    }
    fn intersect(&mut self) -> Result<u32, String> {
        both!(self, d => d.intersect())
    }
    fn traverse_intersect(&mut self) -> Result<(), String> {
        both!(self, d => d.traverse_intersect())
    }
    fn shadow(&mut self) -> Result<(), String> {
        both!(self, d => d.shadow())
    }
    fn shade(&mut self) -> Result<(), String> {
        both!(self, d => d.shade())
    }
    fn materials(&mut self) -> Result<(), String> {
        both!(self, d => d.materials())
    }
    fn alive_paths(&mut self) -> Result<u32, String> {
        both!(self, d => d.alive_paths())
    }
    fn run_bounces(&mut self, bounces: u32, traversal: TraversalMode) -> Result<(), String> {
        both!(self, d => d.run_bounces(bounces, traversal))
    }
    fn save(&mut self) -> Result<(), String> {
        both!(self, d => d.save())
    }
    fn read_tiles(&mut self, out: &mut [TileRecord]) -> Result<(), String> {
        both!(self, d => d.read_tiles(out))
    }
    fn read_film(&mut self, out: &mut [FilmPixel]) -> Result<(), String> {
        both!(self, d => d.read_film(out))
    }
    fn resolve_film(
        &mut self,
        counters: &[u32],
        image: Option<&mut [[f32; 3]]>,
        sums: &mut [TileEstimateSums],
    ) -> Result<bool, String> {
        both!(self, d => d.resolve_film(counters, image, sums))
    }
    fn counters(&mut self) -> Result<DeviceCounters, String> {
        both!(self, d => d.counters())
    }
    fn gbuffer_scaled(&mut self, scale: u32, out: &mut [GBufferTexel]) -> Result<(), String> {
        both!(self, d => d.gbuffer_scaled(scale, out))
    }
    fn gather(
        &mut self,
        points: &[CachePoint],
        strat: &Stratification,
        out: &mut [GatherSample],
    ) -> Result<(), String> {
        both!(self, d => d.gather(points, strat, out))
    }
    fn gather_begin(
        &mut self,
        points: &[CachePoint],
        strat: &Stratification,
        host: &mut GatherRounds<'_>,
        first: &mut [FirstRound],
    ) -> Result<(), String> {
        both!(self, d => d.gather_begin(points, strat, host, first))
    }
    fn prefers_one_gather(&self) -> bool {
        match self {
            AnyDevice::Cpu(d) => d.prefers_one_gather(),
            AnyDevice::Wgpu(d) => d.prefers_one_gather(),
        }
    }
    fn gather_min_hits(
        &mut self,
        points: &[CachePoint],
        first_index: u32,
        strat: &Stratification,
        rp: &RecordParams,
        out: &mut [f32],
    ) -> Result<(), String> {
        both!(self, d => d.gather_min_hits(points, first_index, strat, rp, out))
    }
    fn gather_rounds(
        &mut self,
        points: &[CachePoint],
        owners: &[u32],
        strat: &Stratification,
        host: &mut GatherRounds<'_>,
    ) -> Result<(), String> {
        both!(self, d => d.gather_rounds(points, owners, strat, host))
    }
    fn gather_end(
        &mut self,
        rp: &RecordParams,
        host: &mut GatherRounds<'_>,
        out: &mut [CacheRecord],
    ) -> Result<(), String> {
        both!(self, d => d.gather_end(rp, host, out))
    }
    fn upload_cache(&mut self, cache: &IrradianceCache) -> Result<(), String> {
        both!(self, d => d.upload_cache(cache))
    }
    fn uncovered_texels(
        &mut self,
        cache: &IrradianceCache,
        out: &mut [u32],
    ) -> Result<bool, String> {
        both!(self, d => d.uncovered_texels(cache, out))
    }
    fn trace(&mut self, rays: &[Ray], hits: &mut [Hit], mode: TraversalMode) -> Result<(), String> {
        both!(self, d => d.trace(rays, hits, mode))
    }
}
