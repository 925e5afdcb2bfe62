//! The SAH kd-tree (Wald & Havran 2006): O(N log N) build with perfect splits, a flat 8-byte
//! node array plus a leaf index list, stack traversal and the paper's leaf-list traversal with
//! kd-restart.

use alloc::vec::Vec;

use crate::geometry::{Hit, Ray, TriVerts};
use crate::math::Aabb;
use bytemuck::{Pod, Zeroable};

/// A flat kd-tree node (8 bytes, PBRT layout): `word0` = split position bits (inner) or first
/// index into [`KdTree::leaf_tris`] (leaf); `word1 = (above_child_or_count << 2) | axis`, axis 3
/// = leaf. The below child is the next node.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct KdNode {
    /// Split bits or first leaf index.
    pub word0: u32,
    /// Child / count and axis.
    pub word1: u32,
}

/// Build parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KdParams {
    /// Cost of one traversal step (K_T).
    pub traversal_cost: f32,
    /// Cost of one triangle test (K_I).
    pub intersection_cost: f32,
    /// λ for splits with an empty side (1 − bonus).
    pub empty_bonus: f32,
    /// Depth bound; `None` = `round(8 + 1.3·log2 N)` capped at [`MAX_DEPTH`].
    pub max_depth: Option<u32>,
}

impl Default for KdParams {
    fn default() -> Self {
        KdParams {
            traversal_cost: 15.0,
            intersection_cost: 20.0,
            empty_bonus: 0.8,
            max_depth: None,
        }
    }
}

/// The traversal stack capacity, and so the largest depth bound.
pub const MAX_DEPTH: u32 = 64;

/// Build statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KdStats {
    /// Nodes.
    pub nodes: u32,
    /// Leaves (empty ones included).
    pub leaves: u32,
    /// Empty leaves.
    pub empty_leaves: u32,
    /// Deepest leaf.
    pub depth: u32,
    /// Triangle references in leaves.
    pub leaf_refs: u32,
    /// SAH cost of the tree.
    pub sah_cost: f32,
    /// Zero-area triangles dropped before the build.
    pub degenerate: u32,
}

/// A built kd-tree.
#[derive(Clone, Debug, Default)]
pub struct KdTree {
    /// Nodes, root first.
    pub nodes: Vec<KdNode>,
    /// Triangle indices referenced by leaves.
    pub leaf_tris: Vec<u32>,
    /// Scene bounds.
    pub bounds: Aabb,
    /// The depth bound used (sizes traversal stacks).
    pub depth_bound: u32,
    /// Statistics.
    pub stats: KdStats,
}

impl Default for Aabb {
    fn default() -> Self {
        Aabb::EMPTY
    }
}

impl KdTree {
    /// Builds the tree over `tris`.
    pub fn build(_tris: &[TriVerts], _params: &KdParams) -> KdTree {
        todo!("kd build")
    }
    /// Closest hit in `[ray.t_min, ray.t_max]`.
    pub fn intersect(&self, _tris: &[TriVerts], _ray: &Ray) -> Hit {
        todo!("kd intersect")
    }
    /// True when anything lies in `[ray.t_min, ray.t_max]`.
    pub fn occluded(&self, _tris: &[TriVerts], _ray: &Ray) -> bool {
        todo!("kd occluded")
    }
}
