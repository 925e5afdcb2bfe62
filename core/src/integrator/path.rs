//! The state a path carries between stages, and the per-frame constants.

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

/// Path flag: the path is still being traced.
pub const PATH_ALIVE: u32 = 1;
/// Path flag: the last scattering was a delta lobe (or the ray is a camera ray), so an emitter hit
/// counts with full weight.
pub const PATH_SPECULAR: u32 = 2;
/// Path flag: an irradiance-cache gather ray before its first hit — the emission seen there is
/// direct light, which NEE handles, so it is not counted.
pub const PATH_GATHER_FIRST: u32 = 4;
/// Path flag (hybrid mode): the cache answered at this Lambertian vertex; the path ends after
/// shading.
pub const PATH_CACHED: u32 = 8;
/// Path flag: an irradiance-cache gather path (kept at every bounce): it samples
/// [`GATHER_SHADOW_RAYS`] lights per vertex, not the frame's `shadow_rays`.
pub const PATH_GATHER: u32 = 16;
/// Light samples per vertex of a gather path. One: a record averages `M·N` (and more, with
/// refinement) gather paths, so extra light samples per vertex buy less than extra paths,
/// and the camera paths' 4 (the paper's) would make the gather the cache phase's whole cost.
pub const GATHER_SHADOW_RAYS: u32 = 1;

/// Light samples per vertex of `path`: the frame's `shadow_rays`, or [`GATHER_SHADOW_RAYS`]
/// for a gather path.
#[inline]
pub fn path_shadow_rays(frame: &FrameParams, path: &PathState) -> u32 {
    if path.flags & PATH_GATHER != 0 {
        GATHER_SHADOW_RAYS
    } else {
        frame.shadow_rays
    }
}

/// [`FrameParams::mode`]: unidirectional path tracing with NEE and MIS.
pub const MODE_PT: u32 = 0;
/// [`FrameParams::mode`]: hybrid — secondary diffuse light from the irradiance cache.
pub const MODE_HYBRID: u32 = 1;

/// One path's state (64 bytes, mirrors `PathState` in WGSL).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct PathState {
    /// Path throughput β.
    pub throughput: [f32; 3],
    /// Key of the path's random stream ([`crate::sampling::PathRng`]).
    pub rng_key: u32,
    /// Radiance gathered so far.
    pub radiance: [f32; 3],
    /// Film slot of the pixel (`tile·T² + morton`).
    pub slot: u32,
    /// Bounce index of the current ray's hit (0 = camera ray); Mitsuba's `depth`.
    pub bounce: u32,
    /// `PATH_*` flags.
    pub flags: u32,
    /// Solid-angle pdf of the BSDF sample that produced the current ray (for MIS). Once the
    /// cache has answered ([`PATH_CACHED`]: the path ends and needs no pdf), the standard
    /// deviation of the cached light's luminance from the records' frozen gather noise
    /// ([`PathState::cache_noise`]).
    pub bsdf_pdf: f32,
    /// Product of relative indices of refraction crossed (for Russian roulette).
    pub eta: f32,
    /// Shutter time of the path.
    pub time: f32,
    /// Index of the path in its pass (`(k·rpp + s)·T² + m`): where its result goes.
    pub id: u32,
    /// Sample index of the path in its pixel.
    pub sample: u32,
    /// Row-major pixel index `y·W + x`.
    pub pixel: u32,
}

impl PathState {
    /// Throughput as a vector.
    #[inline]
    pub fn beta(&self) -> Vec3 {
        Vec3::from_array(self.throughput)
    }
    /// Radiance as a vector.
    #[inline]
    pub fn l(&self) -> Vec3 {
        Vec3::from_array(self.radiance)
    }
    /// True while alive.
    #[inline]
    pub fn alive(&self) -> bool {
        self.flags & PATH_ALIVE != 0
    }
    /// The standard deviation of the luminance the cache added to this path's radiance, from the
    /// records' gather noise (0 if the cache did not answer). The same noise stays in every
    /// sample of a pixel, so the film sums it per pixel apart from the radiance
    /// ([`crate::convergence::FilmPixel`]'s `w`).
    #[inline]
    pub fn cache_noise(&self) -> f32 {
        if self.flags & PATH_CACHED != 0 {
            self.bsdf_pdf
        } else {
            0.0
        }
    }
    /// The path's result as the save stage takes it: radiance, and [`PathState::cache_noise`].
    #[inline]
    pub fn result(&self) -> [f32; 4] {
        [
            self.radiance[0],
            self.radiance[1],
            self.radiance[2],
            self.cache_noise(),
        ]
    }
}

/// Per-frame constants every stage reads (48 bytes, a WGSL uniform).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct FrameParams {
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Tile edge (8 or 16).
    pub tile_edge: u32,
    /// Tiles per row.
    pub tiles_x: u32,
    /// Random seed.
    pub seed: u32,
    /// Maximum path depth (Mitsuba's `max_depth`: 1 = emitters seen directly only).
    pub max_depth: u32,
    /// Depth from which Russian roulette applies.
    pub rr_depth: u32,
    /// Shadow rays (light samples) per path vertex.
    pub shadow_rays: u32,
    /// Rays per pixel of the current pass.
    pub rays_per_pixel: u32,
    /// [`crate::scene::Features::bits`].
    pub features: u32,
    /// [`MODE_PT`] or [`MODE_HYBRID`].
    pub mode: u32,
    /// Reserved.
    pub _pad: u32,
}
