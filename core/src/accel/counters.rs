//! Traversal work counters: the [`TraceCounter`] hooks that
//! [`trace_counted`](super::traverse::trace_counted) calls at every step of the stack walk, the
//! no-op [`NoCount`] that the ordinary queries use (every hook is empty and inlined away, so
//! [`KdTree::intersect`](super::KdTree::intersect) compiles to the uncounted walk), and the
//! per-ray totals [`TraceCounts`].

use super::node::KdNode;
use super::traverse::{Step, TravRay};

/// Hooks called by the stack walk. Every method defaults to doing nothing, so an implementation
/// only overrides what it records.
pub trait TraceCounter {
    /// A walk (one side-mask pass, rule 5 of [`super::traverse`]) enters the tree: the ray's
    /// interval overlapped the scene bounds.
    #[inline(always)]
    fn walk(&mut self) {}
    /// The walk took decision `step` at inner node `node` (index `index`) for ray `r`.
    #[inline(always)]
    fn inner_step(&mut self, _index: u32, _node: KdNode, _r: &TravRay, _step: &Step) {}
    /// A far child was pushed; `depth` is the stack depth after the push.
    #[inline(always)]
    fn push(&mut self, _depth: usize) {}
    /// The walk reached leaf `node` (index `index`) and is about to test its triangles.
    #[inline(always)]
    fn leaf(&mut self, _index: u32, _node: KdNode) {}
    /// Triangle `id` goes through the ray–triangle test.
    #[inline(always)]
    fn triangle(&mut self, _id: u32) {}
    /// The stack overflowed and the walk restarts from the root past the current leaf.
    #[inline(always)]
    fn overflow_restart(&mut self) {}
}

/// The counter that counts nothing (the ordinary, uncounted traversal).
#[derive(Clone, Copy, Debug, Default)]
pub struct NoCount;

impl TraceCounter for NoCount {}

/// Traversal work of one ray (or, summed, of many), as counted by
/// [`trace_counted`](super::traverse::trace_counted).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TraceCounts {
    /// Walks that entered the tree: 1 for an ordinary ray, up to 4 for a ray lying in split
    /// planes (each extra walk is a side-mask restart), 0 for a ray missing the scene bounds.
    pub walks: u32,
    /// Inner-node decisions.
    pub inner_steps: u32,
    /// Inner-node decisions that visit both children (a push, or a dropped push on overflow).
    pub split_steps: u32,
    /// Decisions at a plane containing the ray (`o == split`, `d == 0` on the axis): the side
    /// mask chooses the child, and another walk is scheduled.
    pub in_plane_steps: u32,
    /// Decisions at a plane through the ray's origin with the ray leaving it (`o == split`,
    /// `d != 0`): only the child the ray heads into is visited.
    pub origin_on_plane_steps: u32,
    /// Leaves reached (empty ones included).
    pub leaves_visited: u32,
    /// Leaves reached that hold triangles.
    pub leaves_nonempty: u32,
    /// Ray–triangle tests.
    pub tris_tested: u32,
    /// Stack pushes.
    pub pushes: u32,
    /// Deepest stack.
    pub max_stack: u32,
    /// Restarts from the root after a stack overflow.
    pub overflow_restarts: u32,
}

impl TraceCounts {
    /// Side-mask restarts: walks after the first.
    pub fn side_mask_restarts(&self) -> u32 {
        self.walks.saturating_sub(1)
    }
    /// Adds `other` into `self` (`max_stack` takes the larger).
    pub fn accumulate(&mut self, other: &TraceCounts) {
        self.walks += other.walks;
        self.inner_steps += other.inner_steps;
        self.split_steps += other.split_steps;
        self.in_plane_steps += other.in_plane_steps;
        self.origin_on_plane_steps += other.origin_on_plane_steps;
        self.leaves_visited += other.leaves_visited;
        self.leaves_nonempty += other.leaves_nonempty;
        self.tris_tested += other.tris_tested;
        self.pushes += other.pushes;
        self.max_stack = self.max_stack.max(other.max_stack);
        self.overflow_restarts += other.overflow_restarts;
    }
}

impl TraceCounter for TraceCounts {
    #[inline]
    fn walk(&mut self) {
        self.walks += 1;
    }
    #[inline]
    fn inner_step(&mut self, _index: u32, node: KdNode, r: &TravRay, step: &Step) {
        self.inner_steps += 1;
        let a = (node.axis() & 3) as usize;
        if r.org[a] == node.split() {
            if r.dir[a] == 0.0 {
                self.in_plane_steps += 1;
            } else {
                self.origin_on_plane_steps += 1;
            }
        }
        if matches!(step, Step::Split { .. }) {
            self.split_steps += 1;
        }
    }
    #[inline]
    fn push(&mut self, depth: usize) {
        self.pushes += 1;
        self.max_stack = self.max_stack.max(depth as u32);
    }
    #[inline]
    fn leaf(&mut self, _index: u32, node: KdNode) {
        self.leaves_visited += 1;
        self.leaves_nonempty += (node.count() > 0) as u32;
    }
    #[inline]
    fn triangle(&mut self, _id: u32) {
        self.tris_tested += 1;
    }
    #[inline]
    fn overflow_restart(&mut self) {
        self.overflow_restarts += 1;
    }
}
