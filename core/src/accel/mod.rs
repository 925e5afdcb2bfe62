//! The SAH kd-tree (Wald & Havran 2006): O(N log N) build with perfect splits, a flat 8-byte
//! node array plus a leaf index list, stack traversal and the paper's leaf-list traversal with
//! kd-restart.
//!
//! | file | job |
//! |---|---|
//! | `node.rs` | the 8-byte [`KdNode`] and its accessors |
//! | `clip.rs` | perfect-split bounds: Sutherland–Hodgman clipping in f64 |
//! | `build.rs` | the event-sweep builder |
//! | `traverse.rs` | the stack walk ([`KdTree::intersect`], [`KdTree::occluded`]) and the shared robustness rules |
//! | `counters.rs` | per-ray traversal work counters for the counted walk ([`KdTree::intersect_counted`]) |
//! | `leaf_list.rs` | the paper's traversal/intersection kernels over GPU-storable state |
//!
//! Triangles are referenced by their index in the slice given to [`KdTree::build`]; the same
//! slice must be passed to the queries. Zero-area triangles and triangles with NaN or infinite
//! coordinates are dropped by the build (and counted), so they are never hit.
//!
//! Ray semantics for every query: hits with `ray.t_min < t <= ray.t_max`; the closest wins, and
//! equal `t` goes to the lower triangle index. Invalid rays ([`Ray::is_valid`]) miss.

use alloc::vec::Vec;

use crate::geometry::{Hit, Ray, TriVerts};
use crate::math::Aabb;

mod build;
mod clip;
pub mod counters;
pub mod leaf_list;
mod node;
#[cfg(test)]
pub(crate) mod test_meshes;
#[cfg(test)]
mod tests;
pub mod traverse;

pub use counters::{NoCount, TraceCounter, TraceCounts};
pub use leaf_list::{
    intersect_leaves, traverse_leaves, LeafList, TraceState, LEAF_LIST_LEN, MAX_RESTARTS,
};
pub use node::KdNode;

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
    /// SAH cost of the tree: `Σ_inner K_T·SA(n)/SA(root) + Σ_leaf K_I·N(l)·SA(l)/SA(root)`
    /// (without the empty-space bonus).
    pub sah_cost: f32,
    /// Zero-area triangles dropped before the build.
    pub degenerate: u32,
    /// Triangles with NaN or infinite coordinates dropped before the build.
    pub invalid: u32,
}

/// A built kd-tree.
#[derive(Clone, Debug, Default)]
pub struct KdTree {
    /// Nodes, root first.
    pub nodes: Vec<KdNode>,
    /// Triangle indices referenced by leaves (ascending within each leaf).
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

pub use crate::parallel::Join;

/// Buckets of [`KdTree::leaf_histogram`]: leaves with 0..=15 triangles, then 16 or more.
pub const LEAF_HISTOGRAM_BUCKETS: usize = 17;

/// What [`KdTree::check_structure`] found wrong with a tree that was not built by
/// [`KdTree::build`] (or was modified after).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TreeError {
    /// The tree has no nodes.
    Empty,
    /// Inner node `node`'s children are not both after it and inside the node list (a walk
    /// could cycle or read past the end).
    Child {
        /// The node.
        node: u32,
    },
    /// Leaf `node`'s triangle range leaves `leaf_tris`, or names a triangle past the scene's.
    Leaf {
        /// The node.
        node: u32,
    },
}

impl core::fmt::Display for TreeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            TreeError::Empty => write!(f, "kd-tree has no nodes"),
            TreeError::Child { node } => {
                write!(
                    f,
                    "kd-tree node {node}: a child is not after it in the node list"
                )
            }
            TreeError::Leaf { node } => {
                write!(f, "kd-tree leaf {node}: triangle range out of bounds")
            }
        }
    }
}

impl KdTree {
    /// Checks the invariants every walk relies on to end and to stay in bounds: each inner
    /// node's children (`i + 1` and `above_child`) come after it and exist, and each leaf's
    /// range lies in `leaf_tris` and names triangles below `tri_count`. A tree from
    /// [`KdTree::build`] always passes; a hand-made one with a cycle would make every
    /// traversal (CPU or GPU) loop forever.
    pub fn check_structure(&self, tri_count: u32) -> Result<(), TreeError> {
        let n = self.nodes.len() as u64;
        if n == 0 {
            return Err(TreeError::Empty);
        }
        for (i, node) in self.nodes.iter().enumerate() {
            let node_id = i as u32;
            if node.is_leaf() {
                let (first, count) = (node.first() as u64, node.count() as u64);
                let refs = self.leaf_tris.get(first as usize..(first + count) as usize);
                if !refs.is_some_and(|r| r.iter().all(|&t| t < tri_count)) {
                    return Err(TreeError::Leaf { node: node_id });
                }
            } else {
                let above = node.above_child() as u64;
                if i as u64 + 1 >= n || above <= i as u64 || above >= n {
                    return Err(TreeError::Child { node: node_id });
                }
            }
        }
        Ok(())
    }

    /// Builds the tree over `tris`.
    pub fn build(tris: &[TriVerts], params: &KdParams) -> KdTree {
        build::build(tris, params, None, 0)
    }
    /// [`KdTree::build`] with the upper subtrees built in parallel through `join` (about four
    /// subtrees per thread). The tree is the same as the serial build's, node for node (the
    /// SAH statistic may differ in the last bits: it is summed in another order).
    pub fn build_with(tris: &[TriVerts], params: &KdParams, join: &dyn Join) -> KdTree {
        let threads = join.threads().max(1);
        let levels = if threads <= 1 {
            0
        } else {
            usize::BITS - (threads - 1).leading_zeros() + 2
        };
        build::build(tris, params, Some(join), levels)
    }
    /// Closest hit in `(ray.t_min, ray.t_max]`.
    pub fn intersect(&self, tris: &[TriVerts], ray: &Ray) -> Hit {
        traverse::trace(self, tris, ray, false)
    }
    /// True when anything lies in `(ray.t_min, ray.t_max]`.
    pub fn occluded(&self, tris: &[TriVerts], ray: &Ray) -> bool {
        traverse::trace(self, tris, ray, true).is_hit()
    }
    /// [`KdTree::intersect`] (or, with `any_hit`, the walk of [`KdTree::occluded`]) with the
    /// traversal work of this ray: the same hit, plus its [`TraceCounts`].
    pub fn intersect_counted(
        &self,
        tris: &[TriVerts],
        ray: &Ray,
        any_hit: bool,
    ) -> (Hit, TraceCounts) {
        let mut c = TraceCounts::default();
        let h = traverse::trace_counted(self, tris, ray, any_hit, &mut c);
        (h, c)
    }
    /// Closest hit through the paper's leaf-list kernels with kd-restart
    /// ([`traverse_leaves`] / [`intersect_leaves`] in a loop). Equal to [`KdTree::intersect`].
    pub fn intersect_restart(&self, tris: &[TriVerts], ray: &Ray) -> Hit {
        leaf_list::run(self, tris, ray, TraceState::new(ray)).hit()
    }
    /// Occlusion through the leaf-list kernels. Equal to [`KdTree::occluded`].
    pub fn occluded_restart(&self, tris: &[TriVerts], ray: &Ray) -> bool {
        leaf_list::run(self, tris, ray, TraceState::new_occlusion(ray))
            .hit()
            .is_hit()
    }
    /// Leaf counts by size: entry `i < 16` counts leaves with `i` triangles, entry 16 those with
    /// 16 or more.
    pub fn leaf_histogram(&self) -> [u32; LEAF_HISTOGRAM_BUCKETS] {
        let mut h = [0u32; LEAF_HISTOGRAM_BUCKETS];
        for n in self.nodes.iter().filter(|n| n.is_leaf()) {
            h[(n.count() as usize).min(LEAF_HISTOGRAM_BUCKETS - 1)] += 1;
        }
        h
    }
}
