//! The paper's split traversal (PAPER.md §4.1, ALGORITHMS.md §2 "The paper's leaf list"):
//! a traversal kernel that records the non-empty leaves a ray passes through, and an
//! intersection kernel that tests them, with kd-restart in between. Both are plain per-ray
//! functions over `#[repr(C)]` `Pod` records so the GPU can keep the state in buffers; the WGSL
//! kernels mirror them line by line.
//!
//! # Protocol
//!
//! Per ray, a [`TraceState`] lives across kernel launches and a [`LeafList`] is the hand-off
//! from traversal to intersection:
//!
//! 1. [`TraceState::new`] (or [`TraceState::new_occlusion`] for shadow rays) sets
//!    `t_cur = ray.t_min`, `best = MISS`. Invalid rays start `done`.
//! 2. [`traverse_leaves`] restarts from the root over `[t_cur, ray.t_max]` and walks the tree
//!    exactly as the stack traversal does, recording up to [`LEAF_LIST_LEN`] non-empty leaves
//!    `(leaf, t_exit)` in ray order. An empty leaf passed after a recorded one extends that
//!    leaf's `t_exit` (the early-out test then sees the same exits as the stack walk); an empty
//!    leaf before any recorded one ends the walk if the best hit of earlier rounds lies before
//!    its exit. `exhausted = 1` says nothing lies beyond the recorded leaves.
//! 3. [`intersect_leaves`] tests the leaves in order with the ray's own `[t_min, t_best]`,
//!    keeping `best` in the state, and resolves the ray at the first leaf whose exit lies safely
//!    beyond the best hit ([`super::traverse::hit_is_final`], so that ties and
//!    rounding-level neighbours on the exit plane still reach the next leaf), at the first hit
//!    for occlusion rays, or when the list was exhausted. Otherwise it advances `t_cur = max(t_exit_last, next_up(t_cur))` (the
//!    guard: a re-traversal can recompute an exit a ULP smaller and would otherwise loop) and
//!    returns `false`: the ray goes back to step 2.
//! 4. A ray lying exactly in split planes walks one *pass* per side choice (rule 5 of
//!    [`super::traverse`]): `traverse_leaves` records in the state which axes had in-plane
//!    nodes, and when a pass resolves without a final answer `intersect_leaves` starts the next
//!    side mask at `t_cur = ray.t_min`, keeping `best`. Ordinary rays have one pass.
//! 5. After [`MAX_RESTARTS`] rounds the ray is resolved with what it has and the
//!    [`TRUNCATED`] flag set (never reached by sane trees: each round passes at least one leaf).
//!
//! Because the tested leaves, their exits and the tie rule are those of the stack walk,
//! [`KdTree::intersect_restart`] returns exactly what [`KdTree::intersect`] does; the tests check
//! this on every ray.
//!
//! A stack overflow (only possible for hand-made trees deeper than [`STACK_SIZE`]) ends the list
//! at the next leaf, empty or not, without `exhausted`: the next round restarts past it.

use bytemuck::{Pod, Zeroable};

use super::traverse::{
    hit_is_final, inner_step, next_side_mask, test_leaf, Step, TravRay, STACK_SIZE,
};
use super::KdTree;
use crate::geometry::{Hit, Ray, TriVerts};
use crate::math::next_up;

/// Leaves per list (`L` in the paper): 8 leaves × 8 bytes per ray.
pub const LEAF_LIST_LEN: usize = 8;

/// Restart rounds after which a ray is resolved with what it has.
pub const MAX_RESTARTS: u32 = 4096;

/// [`TraceState::flags`]: stop at the first hit (shadow / occlusion ray).
pub const ANY_HIT: u32 = 1;
/// [`TraceState::flags`]: resolved by the restart cap, not by the walk.
pub const TRUNCATED: u32 = 2;
/// [`TraceState::flags`]: bits `SIDE_SHIFT..SIDE_SHIFT + 3` hold the current pass's side mask.
pub const SIDE_SHIFT: u32 = 8;
/// [`TraceState::flags`]: bits `SEEN_SHIFT..SEEN_SHIFT + 3` hold the axes found to have
/// in-plane nodes.
pub const SEEN_SHIFT: u32 = 12;

/// The leaves one traversal round found (72 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct LeafList {
    /// Node indices of the leaves, in ray order.
    pub leaves: [u32; LEAF_LIST_LEN],
    /// Where the ray leaves each of them (extended over empty leaves that follow).
    pub t_exit: [f32; LEAF_LIST_LEN],
    /// Valid entries.
    pub count: u32,
    /// 1 when nothing lies beyond the recorded leaves.
    pub exhausted: u32,
}

/// A ray's progress across traversal/intersection rounds (32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct TraceState {
    /// Best hit so far ([`Hit::MISS`] while none).
    pub best: Hit,
    /// Where the next traversal round starts.
    pub t_cur: f32,
    /// Rounds done.
    pub restarts: u32,
    /// 1 once resolved.
    pub done: u32,
    /// [`ANY_HIT`], [`TRUNCATED`], the side mask (bits 8–10) and seen axes (bits 12–14).
    pub flags: u32,
}

impl TraceState {
    /// State for a closest-hit query.
    pub fn new(ray: &Ray) -> TraceState {
        TraceState {
            best: Hit::MISS,
            t_cur: ray.t_min,
            restarts: 0,
            done: (!ray.is_valid()) as u32,
            flags: 0,
        }
    }
    /// State for an occlusion query (resolves at the first hit).
    pub fn new_occlusion(ray: &Ray) -> TraceState {
        TraceState {
            flags: ANY_HIT,
            ..TraceState::new(ray)
        }
    }
    /// The result so far: the best hit, or [`Hit::MISS`].
    pub fn hit(&self) -> Hit {
        if self.best.is_hit() {
            self.best
        } else {
            Hit::MISS
        }
    }
    /// The in-plane side mask of the current pass.
    #[inline]
    pub fn side_mask(&self) -> u32 {
        (self.flags >> SIDE_SHIFT) & 7
    }
    /// The axes found to have in-plane nodes so far.
    #[inline]
    pub fn seen(&self) -> u32 {
        (self.flags >> SEEN_SHIFT) & 7
    }
    /// `t_best` of the walk: the best hit's `t`, or `ray.t_max` while nothing is hit.
    #[inline]
    fn t_best(&self, ray: &Ray) -> f32 {
        if self.best.is_hit() {
            self.best.t
        } else {
            ray.t_max
        }
    }
}

/// Traversal kernel: restarts from the root at `state.t_cur` and records up to
/// [`LEAF_LIST_LEN`] non-empty leaves in `list` (see the module docs).
pub fn traverse_leaves(tree: &KdTree, ray: &Ray, state: &mut TraceState, list: &mut LeafList) {
    *list = LeafList::zeroed();
    list.exhausted = 1;
    if state.done != 0 {
        return;
    }
    let Some(r) = TravRay::new(ray) else {
        return;
    };
    let Some((t0, t1)) = r.clip(tree, state.t_cur) else {
        return;
    };
    let t_best = state.t_best(ray);
    let mask = state.side_mask();
    let mut seen = state.seen();
    traverse_pass(tree, &r, t0, t1, t_best, mask, &mut seen, list);
    state.flags |= seen << SEEN_SHIFT;
}

/// One traversal round of one pass (the body of [`traverse_leaves`]).
#[inline(always)]
fn traverse_pass(
    tree: &KdTree,
    r: &TravRay,
    mut t0: f32,
    mut t1: f32,
    t_best: f32,
    mask: u32,
    seen: &mut u32,
    list: &mut LeafList,
) {
    let nodes = &tree.nodes[..];
    let mut stack = [[0u32; 3]; STACK_SIZE];
    let mut sp = 0usize;
    let mut overflow = false;
    let mut index = 0u32;
    let mut count = 0usize;
    while let Some(mut node) = nodes.get(index as usize).copied() {
        while !node.is_leaf() {
            match inner_step(node, index, r, t0, t1, mask, seen) {
                Step::One(c) => index = c,
                Step::Split { near, far, t_split } => {
                    if sp < STACK_SIZE {
                        stack[sp] = [far, t_split.to_bits(), t1.to_bits()];
                        sp += 1;
                    } else {
                        overflow = true;
                    }
                    index = near;
                    t1 = t_split;
                }
            }
            node = match nodes.get(index as usize) {
                Some(n) => *n,
                None => {
                    list.count = count as u32;
                    return;
                }
            };
        }
        if node.count() > 0 || overflow {
            list.leaves[count] = index;
            list.t_exit[count] = t1;
            count += 1;
            if count == LEAF_LIST_LEN || overflow {
                list.exhausted = (sp == 0 && !overflow) as u32;
                break;
            }
        } else if count == 0 {
            if hit_is_final(t_best, t1) {
                break;
            }
        } else {
            list.t_exit[count - 1] = t1;
        }
        if sp == 0 {
            break;
        }
        sp -= 1;
        let e = stack[sp & (STACK_SIZE - 1)];
        (index, t0, t1) = (e[0], f32::from_bits(e[1]), f32::from_bits(e[2]));
    }
    list.count = count as u32;
}

/// Intersection kernel: tests the listed leaves in order and returns `true` once the ray is
/// resolved (its answer is [`TraceState::hit`]); `false` sends it back to [`traverse_leaves`]
/// with `t_cur` advanced.
pub fn intersect_leaves(
    tree: &KdTree,
    tris: &[TriVerts],
    ray: &Ray,
    state: &mut TraceState,
    list: &LeafList,
) -> bool {
    if state.done != 0 {
        return true;
    }
    let Some(r) = TravRay::new(ray) else {
        state.done = 1;
        return true;
    };
    let any_hit = state.flags & ANY_HIT != 0;
    if resolve_round(tree, tris, &r, state, list, any_hit) {
        // This pass is over: the ray is done unless in-plane nodes call for another pass.
        if !(any_hit && state.best.is_hit()) {
            if let Some(m) = next_side_mask(state.side_mask(), state.seen()) {
                state.flags = (state.flags & !(7 << SIDE_SHIFT)) | (m << SIDE_SHIFT);
                state.t_cur = ray.t_min;
                return count_restart(state);
            }
        }
        state.done = 1;
        return true;
    }
    // Same pass, from past the last listed leaf.
    let n = (list.count as usize).min(LEAF_LIST_LEN);
    let t_last = if n > 0 {
        list.t_exit[n - 1]
    } else {
        state.t_cur
    };
    let guard = next_up(state.t_cur);
    state.t_cur = if t_last > guard { t_last } else { guard };
    count_restart(state)
}

/// Counts a restart round; on reaching the cap marks the ray done and truncated (returns true).
#[inline]
fn count_restart(state: &mut TraceState) -> bool {
    state.restarts += 1;
    if state.restarts >= MAX_RESTARTS {
        state.flags |= TRUNCATED;
        state.done = 1;
        return true;
    }
    false
}

/// Tests the listed leaves; true when the current pass is resolved.
#[inline(always)]
fn resolve_round(
    tree: &KdTree,
    tris: &[TriVerts],
    r: &TravRay,
    state: &mut TraceState,
    list: &LeafList,
    any_hit: bool,
) -> bool {
    let mut best = state.best;
    let mut t_best = if best.is_hit() { best.t } else { r.t_max };
    let n = (list.count as usize).min(LEAF_LIST_LEN);
    for i in 0..n {
        let Some(&node) = tree.nodes.get(list.leaves[i] as usize) else {
            continue;
        };
        if !node.is_leaf() {
            continue;
        }
        let found = test_leaf(tree, tris, r, node, &mut best, &mut t_best, any_hit);
        if (found && any_hit) || hit_is_final(t_best, list.t_exit[i]) {
            state.best = best;
            return true;
        }
    }
    state.best = best;
    list.exhausted != 0
}

/// Runs [`traverse_leaves`] and [`intersect_leaves`] in turn until the ray is resolved.
pub(super) fn run(
    tree: &KdTree,
    tris: &[TriVerts],
    ray: &Ray,
    mut state: TraceState,
) -> TraceState {
    let mut list = LeafList::zeroed();
    loop {
        traverse_leaves(tree, ray, &mut state, &mut list);
        if intersect_leaves(tree, tris, ray, &mut state, &list) {
            return state;
        }
    }
}
