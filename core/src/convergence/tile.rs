//! The tile record that travels between driver and device every pass.

use bytemuck::{Pod, Zeroable};

/// The paper's `Tile { index, max_diff, counter }`, plus the samples to take this pass
/// (16 bytes, mirrors `TileRecord` in WGSL).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct TileRecord {
    /// Tile index in the grid (its film slots are `index·T² ..`).
    pub index: u32,
    /// Samples already taken per pixel (the same for every pixel of the tile).
    pub counter: u32,
    /// Largest per-pixel error estimate over the tile after the last save (+inf before the first
    /// test).
    pub max_diff: f32,
    /// Samples per pixel this pass (`rays_per_pixel`, clamped so `counter` never passes max spp).
    pub samples: u32,
}

impl TileRecord {
    /// A fresh tile.
    pub fn new(index: u32) -> TileRecord {
        TileRecord {
            index,
            counter: 0,
            max_diff: f32::INFINITY,
            samples: 0,
        }
    }
}
