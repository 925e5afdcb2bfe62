//! GPU-only records shared by the WGSL sources and the wgpu backend (the scene-wide records
//! live in `candela-core`).

use bytemuck::{Pod, Zeroable};

/// Where each packed scene array starts, and the per-scene constants (64 bytes, a uniform;
/// mirrors `SceneInfo` in `types.wgsl`).
///
/// `scene_u` (u32 words) holds the kd nodes (2 words each) from 0, then the leaf triangle
/// indices at `leaf_base`, the triangle materials at `tri_material_base` and the emitters
/// (2 words each) at `emitter_base`. `scene_f` (vec4) holds the materials (3 each) from 0 and the
/// shading normals (3 per triangle) at `normals_base` (`u32::MAX` when there are none).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct SceneInfo {
    /// Tree bounds min (xyz); w: `1 / Σ area·luminance` of the emitters (0 without lights).
    pub bounds_min: [f32; 4],
    /// Tree bounds max (xyz).
    pub bounds_max: [f32; 4],
    /// kd nodes.
    pub node_count: u32,
    /// First word of the leaf triangle list.
    pub leaf_base: u32,
    /// Entries of the leaf triangle list.
    pub leaf_count: u32,
    /// First word of the per-triangle material indices.
    pub tri_material_base: u32,
    /// First word of the emitter table.
    pub emitter_base: u32,
    /// Emitters.
    pub emitter_count: u32,
    /// First vec4 of the shading normals, `u32::MAX` without normals.
    pub normals_base: u32,
    /// Triangles.
    pub tri_count: u32,
}

const _: () = assert!(core::mem::size_of::<SceneInfo>() == 64);

/// Indices of the words of the `ctrl` buffer (`CTRL_*` in `common.wgsl`).
pub mod ctrl {
    /// Lanes the next stage runs over.
    pub const ALIVE: usize = 0;
    /// The compacted count (written by the scan, moved to `ALIVE` by `compact_finish`).
    pub const NEXT: usize = 1;
    /// Rays still unresolved after the last split intersection round.
    pub const PENDING: usize = 2;
    /// Shadow rays traced this pass.
    pub const SHADOW: usize = 3;
    /// Non-finite samples replaced by zero this pass.
    pub const INVALID: usize = 4;
    /// The persistent-threads work counter.
    pub const WORK: usize = 5;
    /// Camera and continuation rays made this pass.
    pub const RAYS: usize = 6;
    /// Reserved.
    pub const TOTAL: usize = 7;
    /// Words in the buffer.
    pub const WORDS: usize = 8;
}
