//! Stack traversal (Havran's recursive traversal in iterative form, ALGORITHMS.md §2) and the
//! pieces the leaf-list traversal shares with it: the per-ray constants, the inner-node step and
//! the leaf test.
//!
//! Robustness rules, all of which the leaf-list kernels follow too:
//!
//! 1. Intervals are inclusive: a child whose interval is a single point is still visited.
//! 2. A hit is never rejected for lying beyond the current leaf; `t_best` only stops the walk
//!    early. (Perfect splits store a triangle only in the leaves it overlaps, so its hit can lie
//!    a rounding error past the leaf's exit.)
//! 3. Equal `t` goes to the lower triangle index, and the walk stops only when the best hit lies
//!    inside the current leaf's interval by more than the rounding of the exit distance
//!    ([`hit_is_final`]): a hit on or next to the exit plane may tie with, or be a rounding
//!    error behind, a triangle of the next leaf (rays aimed at vertices and edges on split
//!    planes), so the next leaf is tested too.
//! 4. The near/far decisions at a plane are conservative: the computed crossing `t` carries a
//!    relative error of up to `γ(3)`, so a side is skipped only when `t` is beyond the interval
//!    by more than [`PLANE_MARGIN`]; in between, both sides are visited (the split point clamped
//!    into the interval). This keeps rays aimed exactly at vertices and edges that lie on split
//!    planes from slipping between leaves.
//! 5. A ray lying *in* a split plane (`d[a] == 0`, `o[a] == split`) touches both children over
//!    the same interval. Visiting both in one walk would break the ray order that the early
//!    exit of rule 3 and kd-restart rely on, so instead each walk (a *pass*) takes one side, chosen
//!    per axis by a side mask, and records which axes had such planes. Further passes then cover
//!    the other side choices (at most 4 passes: at most two direction components are zero), each
//!    in ray order, with the best hit carried over. Ordinary rays need one pass.
//! 6. The stack holds [`STACK_SIZE`] entries, one per level at most, and the builder caps depth
//!    at that. Should a (hand-made) tree ever overflow it, the walk drops the stack at the next
//!    leaf and restarts from the root past that leaf (kd-restart) instead of losing nodes.

use super::counters::{NoCount, TraceCounter};
use super::node::KdNode;
use super::KdTree;
use crate::geometry::slab::slab;
use crate::geometry::{intersect_triangle, Hit, Ray, RayPrecomp, TriVerts};
use crate::math::{gamma, next_up};
use glam::Vec3;

/// Traversal stack capacity (= [`super::MAX_DEPTH`]).
pub const STACK_SIZE: usize = 64;

/// A side of a split plane is skipped only when the crossing is beyond the interval by more
/// than this relative factor (`1 + 4γ(3)`; rule 4 of the module docs).
pub const PLANE_MARGIN: f32 = 1.0 + 4.0 * gamma(3);

/// Per-ray constants of the traversal: origin, direction and reciprocal direction as
/// 4-element arrays (the 4th lane unused, so `axis & 3` indexing needs no bounds check), and the
/// triangle test's shear.
#[derive(Clone, Copy, Debug)]
pub struct TravRay {
    /// Origin.
    pub org: [f32; 4],
    /// Direction.
    pub dir: [f32; 4],
    /// `1 / dir` per component (±∞ for zero components).
    pub inv: [f32; 4],
    /// Start of the valid interval.
    pub t_min: f32,
    /// End of the valid interval.
    pub t_max: f32,
    /// Watertight-test constants.
    pub pre: RayPrecomp,
}

impl TravRay {
    /// The constants for `ray`, or `None` for an invalid ray (NaN/∞ components, zero direction,
    /// bad interval), which every tracer reports as a miss.
    #[inline]
    pub fn new(ray: &Ray) -> Option<TravRay> {
        if !ray.is_valid() {
            return None;
        }
        let (o, d) = (ray.origin, ray.dir);
        Some(TravRay {
            org: [o[0], o[1], o[2], 0.0],
            dir: [d[0], d[1], d[2], 0.0],
            inv: [1.0 / d[0], 1.0 / d[1], 1.0 / d[2], 0.0],
            t_min: ray.t_min,
            t_max: ray.t_max,
            pre: RayPrecomp::new(ray),
        })
    }

    /// Entry and exit of `[t_min', t_max]` through the tree's bounds.
    #[inline]
    pub fn clip(&self, tree: &KdTree, t_min: f32) -> Option<(f32, f32)> {
        let v = |a: [f32; 4]| Vec3::new(a[0], a[1], a[2]);
        slab(&tree.bounds, v(self.org), v(self.inv), t_min, self.t_max)
    }
}

/// What the walk does at an inner node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Step {
    /// Visit only this child, over the same interval.
    One(u32),
    /// Visit `near` over `[t0, t_split]`, later `far` over `[t_split, t1]`.
    Split {
        /// Child on the origin's side.
        near: u32,
        /// The other child.
        far: u32,
        /// Where the ray crosses the plane, clamped into `[t0, t1]`.
        t_split: f32,
    },
}

/// True when a hit at `t_best` cannot be beaten by anything beyond a leaf that ends at `t_exit`
/// (rule 3): `t_best` lies before the exit by more than the exit's rounding error.
#[inline(always)]
pub fn hit_is_final(t_best: f32, t_exit: f32) -> bool {
    t_best * PLANE_MARGIN < t_exit
}

/// The decision at inner node `node` (index `index`) for the interval `[t0, t1]`.
///
/// A ray lying in the plane takes the child given by bit `axis` of `side_mask` (0 below,
/// 1 above) and sets that bit in `seen` (rule 5).
#[inline(always)]
pub fn inner_step(
    node: KdNode,
    index: u32,
    r: &TravRay,
    t0: f32,
    t1: f32,
    side_mask: u32,
    seen: &mut u32,
) -> Step {
    let a = (node.axis() & 3) as usize;
    let s = node.split();
    let (o, d) = (r.org[a], r.dir[a]);
    let (below, above) = (index + 1, node.above_child());
    if o == s && d == 0.0 {
        *seen |= 1 << a;
        return Step::One(if side_mask & (1 << a) != 0 {
            above
        } else {
            below
        });
    }
    let below_first = o < s || (o == s && d < 0.0);
    let (near, far) = if below_first {
        (below, above)
    } else {
        (above, below)
    };
    // Parallel and off the plane, or starting on it: the far side is never entered.
    if d == 0.0 || o == s {
        return Step::One(near);
    }
    // s − o ≠ 0 and inv ≠ 0, so t is never NaN (it can be ±∞ for a denormal direction). Its
    // sign is exact (a rounded difference keeps its sign), so `t <= 0` needs no margin.
    let t = (s - o) * r.inv[a];
    if t <= 0.0 || t > t1 * PLANE_MARGIN {
        Step::One(near)
    } else if t * PLANE_MARGIN < t0 {
        Step::One(far)
    } else {
        let t_split = if t < t0 {
            t0
        } else if t > t1 {
            t1
        } else {
            t
        };
        Step::Split { near, far, t_split }
    }
}

/// The next side mask to walk after `mask`, given the axes `seen` to have in-plane nodes
/// (rule 5): the next larger mask using only seen axes, or `None` when all are done.
#[inline]
pub fn next_side_mask(mask: u32, seen: u32) -> Option<u32> {
    if seen == 0 {
        return None;
    }
    ((mask + 1)..8).find(|m| m & !seen == 0)
}

/// Tests the triangles of leaf `node` and keeps the closest hit in `best` (`t_best` is its `t`,
/// or the ray's `t_max` while nothing is hit). Equal `t` goes to the lower triangle index.
/// Returns true when this leaf improved the hit. Indices outside `tris` are skipped.
#[inline(always)]
pub fn test_leaf(
    tree: &KdTree,
    tris: &[TriVerts],
    r: &TravRay,
    node: KdNode,
    best: &mut Hit,
    t_best: &mut f32,
    any_hit: bool,
) -> bool {
    test_leaf_counted(
        tree,
        tris,
        r,
        u32::MAX,
        node,
        best,
        t_best,
        any_hit,
        &mut NoCount,
    )
}

/// [`test_leaf`] reporting the leaf (`index` is its node index, only passed on to `counter`)
/// and each triangle test to `counter`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn test_leaf_counted<C: TraceCounter>(
    tree: &KdTree,
    tris: &[TriVerts],
    r: &TravRay,
    index: u32,
    node: KdNode,
    best: &mut Hit,
    t_best: &mut f32,
    any_hit: bool,
    counter: &mut C,
) -> bool {
    counter.leaf(index, node);
    let (first, count) = (node.first() as usize, node.count() as usize);
    let ids = tree.leaf_tris.get(first..first + count).unwrap_or(&[]);
    let mut found = false;
    for &id in ids {
        let Some(tri) = tris.get(id as usize) else {
            continue;
        };
        counter.triangle(id);
        if let Some((t, u, v)) = intersect_triangle(&r.pre, tri, r.t_min, *t_best) {
            // intersect_triangle guarantees t <= t_best.
            if t < *t_best || id < best.triangle {
                *best = Hit {
                    t,
                    triangle: id,
                    u,
                    v,
                };
                *t_best = t;
                found = true;
                if any_hit {
                    return true;
                }
            }
        }
    }
    found
}

/// One traversal stack entry: a node still to visit and its ray interval (12 bytes; WGSL keeps it
/// as a `vec3<u32>` with the distances bitcast).
#[derive(Clone, Copy, Debug, Default)]
struct Entry {
    node: u32,
    t0: f32,
    t1: f32,
}

/// The stack walk: closest hit (or, with `any_hit`, the first hit found).
pub fn trace(tree: &KdTree, tris: &[TriVerts], ray: &Ray, any_hit: bool) -> Hit {
    trace_counted(tree, tris, ray, any_hit, &mut NoCount)
}

/// [`trace`] reporting its work to `counter` (a [`TraceCounts`](super::TraceCounts) for
/// per-ray totals). The same walk, decision for decision: the hit equals [`trace`]'s, and with
/// [`NoCount`] this is [`trace`] (always inlined, so `trace` keeps the uncounted walk's code).
#[inline(always)]
pub fn trace_counted<C: TraceCounter>(
    tree: &KdTree,
    tris: &[TriVerts],
    ray: &Ray,
    any_hit: bool,
    counter: &mut C,
) -> Hit {
    let Some(r) = TravRay::new(ray) else {
        return Hit::MISS;
    };
    let mut best = Hit::MISS;
    let mut t_best = r.t_max;
    let (mut mask, mut seen) = (0u32, 0u32);
    loop {
        walk(
            tree,
            tris,
            &r,
            mask,
            &mut seen,
            &mut best,
            &mut t_best,
            any_hit,
            counter,
        );
        if any_hit && best.is_hit() {
            break;
        }
        match next_side_mask(mask, seen) {
            Some(m) => mask = m,
            None => break,
        }
    }
    finish(best)
}

/// One pass of the stack walk with in-plane side choice `mask`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn walk<C: TraceCounter>(
    tree: &KdTree,
    tris: &[TriVerts],
    r: &TravRay,
    mask: u32,
    seen: &mut u32,
    best: &mut Hit,
    t_best: &mut f32,
    any_hit: bool,
    counter: &mut C,
) {
    let Some((mut t0, mut t1)) = r.clip(tree, r.t_min) else {
        return;
    };
    counter.walk();
    let scene_t1 = t1;
    let nodes = &tree.nodes[..];
    let mut stack = [Entry::default(); STACK_SIZE];
    let mut sp = 0usize;
    let mut overflow = false;
    let mut index = 0u32;
    loop {
        let Some(mut node) = nodes.get(index as usize).copied() else {
            return;
        };
        while !node.is_leaf() {
            let step = inner_step(node, index, r, t0, t1, mask, seen);
            counter.inner_step(index, node, r, &step);
            match step {
                Step::One(c) => index = c,
                Step::Split { near, far, t_split } => {
                    if sp < STACK_SIZE {
                        stack[sp] = Entry {
                            node: far,
                            t0: t_split,
                            t1,
                        };
                        sp += 1;
                        counter.push(sp);
                    } else {
                        overflow = true;
                    }
                    index = near;
                    t1 = t_split;
                }
            }
            node = match nodes.get(index as usize) {
                Some(n) => *n,
                None => return,
            };
        }
        if test_leaf_counted(tree, tris, r, index, node, best, t_best, any_hit, counter) && any_hit
        {
            return;
        }
        // Every pending entry starts at or after this leaf's exit (no in-plane double visits,
        // rule 5), so a hit strictly inside the interval is final.
        if hit_is_final(*t_best, t1) {
            return;
        }
        if overflow {
            // kd-restart past this leaf: the dropped entry lies before everything on the stack.
            counter.overflow_restart();
            overflow = false;
            sp = 0;
            index = 0;
            t0 = if t1 > t0 { t1 } else { next_up(t0) };
            t1 = scene_t1;
            if t0 > t1 {
                return;
            }
            continue;
        }
        if sp == 0 {
            return;
        }
        sp -= 1;
        let e = stack[sp & (STACK_SIZE - 1)];
        (index, t0, t1) = (e.node, e.t0, e.t1);
    }
}

#[inline(always)]
fn finish(best: Hit) -> Hit {
    if best.is_hit() {
        best
    } else {
        Hit::MISS
    }
}
