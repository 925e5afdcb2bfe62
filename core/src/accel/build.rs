//! The O(N log N) SAH builder (Wald & Havran 2006) with perfect splits.
//!
//! Every node owns one event list per axis, each sorted by `(position, type)` with
//! `end < planar < start` at equal positions. An event is one `u64`:
//!
//! | bits  | field |
//! |-------|-------|
//! | 63–32 | position as an order-preserving `u32` key (so integer order = float order) |
//! | 31–30 | type: 0 end, 1 planar, 2 start |
//! | 29–0  | triangle index |
//!
//! so sorting the integers sorts the events, ties included, deterministically. A node sweeps
//! its three lists once to find the cheapest plane (ALGORITHMS.md §1), classifies triangles as
//! left-only, right-only or both from the events on the split axis, and then splits the lists in
//! linear time: events of one-sided triangles are filtered (still sorted), while the straddling
//! triangles are re-clipped to each child, and only their new events are sorted and merged in.
//!
//! Candidate positions are always f32 values (clipped bounds rounded outward), the value the
//! node stores, and the children's voxels use exactly that value, so builder and traverser
//! agree on every plane.

use alloc::vec::Vec;

use super::clip::{split_bounds, tri_bounds, Bounds};
use super::node::{KdNode, MAX_NODE_FIELD};
use super::{Join, KdParams, KdStats, KdTree, MAX_DEPTH};
use crate::geometry::TriVerts;
use crate::math::{floor, log2, Aabb};
use glam::Vec3;

const END: u64 = 0;
const PLANAR: u64 = 1;
const START: u64 = 2;
const TRI_MASK: u64 = (1 << 30) - 1;

/// The largest triangle index an event can carry.
const MAX_TRIS: usize = 1 << 30;

// Per-triangle classification for the current split. `Builder::side` holds
// `(epoch << 2) | LEFT/RIGHT`; a value from an older epoch means BOTH, so no pass is needed to
// reset the array before each split.
const BOTH: u32 = 0;
const LEFT: u32 = 1;
const RIGHT: u32 = 2;

/// Order-preserving key of a float (no NaN; −0.0 must already be +0.0).
#[inline(always)]
fn key_of(f: f32) -> u32 {
    let b = f.to_bits();
    if b & 0x8000_0000 != 0 {
        !b
    } else {
        b | 0x8000_0000
    }
}

/// Inverse of [`key_of`].
#[inline(always)]
fn pos_of(k: u32) -> f32 {
    f32::from_bits(if k & 0x8000_0000 != 0 {
        k & 0x7fff_ffff
    } else {
        !k
    })
}

#[inline(always)]
fn event(pos: f32, ty: u64, tri: u32) -> u64 {
    ((key_of(pos) as u64) << 32) | (ty << 30) | tri as u64
}

#[inline(always)]
fn ev_key(e: u64) -> u32 {
    (e >> 32) as u32
}

#[inline(always)]
fn ev_type(e: u64) -> u64 {
    (e >> 30) & 3
}

#[inline(always)]
fn ev_tri(e: u64) -> u32 {
    (e & TRI_MASK) as u32
}

/// Appends the events of a triangle with bounds `b` to the three per-axis lists.
#[inline]
fn push_events(out: &mut [Vec<u64>; 3], b: &Bounds, tri: u32) {
    for (k, list) in out.iter_mut().enumerate() {
        if b[0][k] == b[1][k] {
            list.push(event(b[0][k], PLANAR, tri));
        } else {
            list.push(event(b[0][k], START, tri));
            list.push(event(b[1][k], END, tri));
        }
    }
}

fn surface_area(b: &Bounds) -> f32 {
    let e = [b[1][0] - b[0][0], b[1][1] - b[0][1], b[1][2] - b[0][2]];
    2.0 * (e[0] * e[1] + e[1] * e[2] + e[2] * e[0])
}

/// True when the triangle has zero area (collinear or repeated vertices), tested in f64.
fn is_degenerate(t: &TriVerts) -> bool {
    let p = |v: &[f32; 4]| [v[0] as f64, v[1] as f64, v[2] as f64];
    let (a, b, c) = (p(&t.p0), p(&t.p1), p(&t.p2));
    let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ];
    n == [0.0; 3]
}

/// The depth bound `round(8 + 1.3·log2 N)`, capped at [`MAX_DEPTH`].
pub(super) fn default_depth_bound(n: usize) -> u32 {
    let d = floor(8.0 + 1.3 * log2(n.max(1) as f32) + 0.5);
    (d as u32).min(MAX_DEPTH)
}

/// The chosen plane.
#[derive(Clone, Copy, Debug)]
struct Split {
    axis: usize,
    key: u32,
    pos: f32,
    /// Planar triangles lying in the plane go left.
    planar_left: bool,
    cost: f32,
    n_left: u32,
    n_right: u32,
}

/// A node's events: one buffer holding the axis-0, axis-1 and axis-2 lists back to back
/// (`len` entries each). The buffer may be longer than that (recycled buffers are never
/// shrunk, so refilling them needs no clearing).
struct Events {
    ev: Vec<u64>,
    len: [usize; 3],
}

/// A sentinel above every event, ending the lists of new events.
const SENTINEL: u64 = u64::MAX;

impl Events {
    #[inline]
    fn total(&self) -> usize {
        self.len[0] + self.len[1] + self.len[2]
    }
    #[inline]
    fn axis(&self, k: usize) -> &[u64] {
        let start = match k {
            0 => 0,
            1 => self.len[0],
            _ => self.len[0] + self.len[1],
        };
        &self.ev[start..start + self.len[k]]
    }
}

struct Builder<'a> {
    tris: &'a [TriVerts],
    kt: f32,
    ki: f32,
    bonus: f32,
    max_depth: u32,
    /// Per-triangle `(epoch << 2) | side` of the current split.
    side: Vec<u32>,
    epoch: u32,
    nodes: Vec<KdNode>,
    leaf_tris: Vec<u32>,
    stats: KdStats,
    /// Σ cost·SA(node), divided by SA(root) at the end.
    sah: f64,
    // Scratch reused by every node (each node is done with it before its children run).
    both: Vec<u32>,
    new_left: [Vec<u64>; 3],
    new_right: [Vec<u64>; 3],
    /// Event buffers of finished nodes, recycled for new children.
    pool: Vec<Vec<u64>>,
    /// Runs subtrees in parallel (see [`KdTree::build_with`]); `None` for a serial build.
    join: Option<&'a dyn Join>,
}

/// Subtrees smaller than this are never handed to [`Join`]: not worth a thread.
const PARALLEL_MIN_TRIS: u32 = 4096;

/// Builds the tree (see the module docs), splitting the top `par_levels` levels of real splits
/// into parallel subtrees through `join` when given.
pub(super) fn build(
    tris: &[TriVerts],
    params: &KdParams,
    join: Option<&dyn Join>,
    par_levels: u32,
) -> KdTree {
    let mut stats = KdStats::default();
    let mut bounds = Aabb::EMPTY;
    let mut lists: [Vec<u64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
    for l in lists.iter_mut() {
        l.reserve(2 * tris.len().min(MAX_TRIS));
    }
    let mut n = 0usize;
    for (i, t) in tris.iter().enumerate() {
        let finite = t.p0[..3]
            .iter()
            .chain(&t.p1[..3])
            .chain(&t.p2[..3])
            .all(|c| c.is_finite());
        if !finite || i >= MAX_TRIS {
            stats.invalid += 1;
            continue;
        }
        if is_degenerate(t) {
            stats.degenerate += 1;
            continue;
        }
        let b = tri_bounds(t);
        bounds.grow(Vec3::from_array(b[0]));
        bounds.grow(Vec3::from_array(b[1]));
        push_events(&mut lists, &b, i as u32);
        n += 1;
    }
    let depth_bound = match params.max_depth {
        Some(d) => d.min(MAX_DEPTH),
        None => default_depth_bound(n),
    };
    let mut b = Builder {
        tris,
        kt: params.traversal_cost,
        ki: params.intersection_cost,
        bonus: params.empty_bonus,
        max_depth: depth_bound,
        side: alloc::vec![0; tris.len().min(MAX_TRIS)],
        epoch: 0,
        nodes: Vec::new(),
        leaf_tris: Vec::new(),
        stats,
        sah: 0.0,
        both: Vec::new(),
        new_left: [Vec::new(), Vec::new(), Vec::new()],
        new_right: [Vec::new(), Vec::new(), Vec::new()],
        pool: Vec::new(),
        join,
    };
    let root: Bounds = if n == 0 {
        [[0.0; 3]; 2]
    } else {
        [bounds.min.to_array(), bounds.max.to_array()]
    };
    let mut ev = Vec::with_capacity(lists.iter().map(Vec::len).sum());
    let mut len = [0; 3];
    for (k, l) in lists.iter_mut().enumerate() {
        l.sort_unstable();
        len[k] = l.len();
        ev.extend_from_slice(l);
        *l = Vec::new();
    }
    b.node(Events { ev, len }, n as u32, root, 0, par_levels);

    let root_sa = surface_area(&root) as f64;
    b.stats.sah_cost = if root_sa > 0.0 {
        (b.sah / root_sa) as f32
    } else {
        b.ki * n as f32
    };
    b.stats.nodes = b.nodes.len() as u32;
    b.stats.leaf_refs = b.leaf_tris.len() as u32;
    KdTree {
        nodes: b.nodes,
        leaf_tris: b.leaf_tris,
        bounds: if n == 0 { Aabb::EMPTY } else { bounds },
        depth_bound,
        stats: b.stats,
    }
}

impl Builder<'_> {
    /// Builds the subtree for `vox` holding `n` triangles described by `events`.
    /// A fresh builder for a subtree run on another thread (its own scratch, nodes and leaf
    /// list, spliced in by [`Builder::splice`]).
    fn fork(&self) -> Self {
        Builder {
            tris: self.tris,
            kt: self.kt,
            ki: self.ki,
            bonus: self.bonus,
            max_depth: self.max_depth,
            side: alloc::vec![0; self.side.len()],
            epoch: 0,
            nodes: Vec::new(),
            leaf_tris: Vec::new(),
            stats: KdStats::default(),
            sah: 0.0,
            both: Vec::new(),
            new_left: [Vec::new(), Vec::new(), Vec::new()],
            new_right: [Vec::new(), Vec::new(), Vec::new()],
            pool: Vec::new(),
            join: self.join,
        }
    }

    /// Appends a forked builder's subtree (built as if it started at node 0 with an empty leaf
    /// list) after the current nodes, relocating child and leaf indices.
    fn splice(&mut self, sub: Builder<'_>) {
        let (node_base, leaf_base) = (self.nodes.len() as u32, self.leaf_tris.len() as u32);
        self.nodes.extend(sub.nodes.iter().map(|n| {
            if n.is_leaf() {
                KdNode::leaf(n.first() + leaf_base, n.count())
            } else {
                KdNode::inner(n.axis(), n.split(), n.above_child() + node_base)
            }
        }));
        self.leaf_tris.extend_from_slice(&sub.leaf_tris);
        self.stats.leaves += sub.stats.leaves;
        self.stats.empty_leaves += sub.stats.empty_leaves;
        self.stats.depth = self.stats.depth.max(sub.stats.depth);
        self.sah += sub.sah;
    }

    /// Builds the subtree for `vox` holding `n` triangles described by `events`; the next
    /// `par` real splits of large nodes run their two children in parallel.
    fn node(&mut self, events: Events, n: u32, vox: Bounds, depth: u32, par: u32) {
        let sa = surface_area(&vox) as f64;
        let split =
            if n == 0 || depth >= self.max_depth || self.nodes.len() >= MAX_NODE_FIELD as usize {
                None
            } else {
                self.find_split(&events, n, &vox)
                    .filter(|s| s.cost < self.ki * n as f32)
            };
        let Some(split) = split else {
            self.leaf(&events, depth, sa);
            if events.ev.capacity() > 0 {
                self.pool.push(events.ev);
            }
            return;
        };
        let (mut lvox, mut rvox) = (vox, vox);
        lvox[1][split.axis] = split.pos;
        rvox[0][split.axis] = split.pos;
        let empty = || Events {
            ev: Vec::new(),
            len: [0; 3],
        };
        // An empty-space cut moves every triangle, unclipped, to one side: that child's event
        // lists are the parent's, handed over without a copy.
        let (left, right) = if split.n_left == 0 {
            (empty(), events)
        } else if split.n_right == 0 {
            (events, empty())
        } else {
            let children = self.partition(&events, &split, &vox);
            self.pool.push(events.ev);
            children
        };
        let index = self.nodes.len();
        self.nodes.push(KdNode::leaf(0, 0));
        self.sah += self.kt as f64 * sa;
        let parallel = par > 0 && split.n_left.min(split.n_right) >= PARALLEL_MIN_TRIS;
        let above = match self.join {
            Some(join) if parallel => {
                let (mut lb, mut rb) = (self.fork(), self.fork());
                let (mut left, mut right) = (Some(left), Some(right));
                let (nl, nr, d) = (split.n_left, split.n_right, depth + 1);
                join.join(
                    &mut || {
                        if let Some(ev) = left.take() {
                            lb.node(ev, nl, lvox, d, par - 1);
                        }
                    },
                    &mut || {
                        if let Some(ev) = right.take() {
                            rb.node(ev, nr, rvox, d, par - 1);
                        }
                    },
                );
                self.splice(lb);
                let above = self.nodes.len() as u32;
                self.splice(rb);
                above
            }
            _ => {
                self.node(left, split.n_left, lvox, depth + 1, par);
                let above = self.nodes.len() as u32;
                self.node(right, split.n_right, rvox, depth + 1, par);
                above
            }
        };
        self.nodes[index] = KdNode::inner(split.axis as u32, split.pos, above);
    }

    fn leaf(&mut self, events: &Events, depth: u32, sa: f64) {
        let first = self.leaf_tris.len();
        // Each triangle has exactly one start or planar event per axis.
        self.leaf_tris.extend(
            events
                .axis(0)
                .iter()
                .filter(|&&e| ev_type(e) != END)
                .map(|&e| ev_tri(e)),
        );
        self.leaf_tris[first..].sort_unstable();
        let count = (self.leaf_tris.len() - first) as u32;
        self.nodes.push(KdNode::leaf(first as u32, count));
        self.stats.leaves += 1;
        if count == 0 {
            self.stats.empty_leaves += 1;
        }
        self.stats.depth = self.stats.depth.max(depth);
        self.sah += self.ki as f64 * count as f64 * sa;
    }

    /// The cheapest plane strictly inside `vox`, from one sweep over each axis's events.
    fn find_split(&self, events: &Events, n: u32, vox: &Bounds) -> Option<Split> {
        let ext = [
            vox[1][0] - vox[0][0],
            vox[1][1] - vox[0][1],
            vox[1][2] - vox[0][2],
        ];
        let sa = surface_area(vox);
        if !(sa > 0.0 && sa < f32::INFINITY) {
            return None;
        }
        let inv_sa = 1.0 / sa;
        let (kt, ki, bonus) = (self.kt, self.ki, self.bonus);
        let cost = |pl: f32, pr: f32, nl: u32, nr: u32| {
            let c = kt + ki * (pl * nl as f32 + pr * nr as f32);
            if nl == 0 || nr == 0 {
                c * bonus
            } else {
                c
            }
        };
        let mut best: Option<Split> = None;
        let mut best_cost = f32::INFINITY;
        for k in 0..3 {
            let ev = events.axis(k);
            let (e1, e2) = (ext[(k + 1) % 3], ext[(k + 2) % 3]);
            // SA(child)/SA(voxel) = cap_term + (distance to the plane)·perim_term.
            let cap_term = 2.0 * e1 * e2 * inv_sa;
            let perim_term = 2.0 * (e1 + e2) * inv_sa;
            let (lo, hi) = (vox[0][k], vox[1][k]);
            let (lo_key, hi_key) = (key_of(lo + 0.0), key_of(hi + 0.0));
            let (mut nl, mut nr) = (0u32, n);
            let mut i = 0;
            while i < ev.len() {
                let key = ev_key(ev[i]);
                // Counts of end / planar / start events at this position (branch-free).
                let (mut p_end, mut p_planar, mut p_start) = (0u32, 0u32, 0u32);
                while i < ev.len() && ev_key(ev[i]) == key {
                    let ty = ev_type(ev[i]);
                    p_end += (ty == END) as u32;
                    p_planar += (ty == PLANAR) as u32;
                    p_start += (ty == START) as u32;
                    i += 1;
                }
                nr -= p_planar + p_end;
                // Only planes strictly inside the voxel: boundary planes cut off nothing.
                if key > lo_key && key < hi_key {
                    let pos = pos_of(key);
                    let pl = cap_term + (pos - lo) * perim_term;
                    let pr = cap_term + (hi - pos) * perim_term;
                    let c_left = cost(pl, pr, nl + p_planar, nr);
                    let (c, planar_left) = if p_planar == 0 {
                        (c_left, true)
                    } else {
                        let c_right = cost(pl, pr, nl, nr + p_planar);
                        if c_left <= c_right {
                            (c_left, true)
                        } else {
                            (c_right, false)
                        }
                    };
                    if c < best_cost {
                        best_cost = c;
                        let (n_left, n_right) = if planar_left {
                            (nl + p_planar, nr)
                        } else {
                            (nl, nr + p_planar)
                        };
                        best = Some(Split {
                            axis: k,
                            key,
                            pos: pos_of(key),
                            planar_left,
                            cost: c,
                            n_left,
                            n_right,
                        });
                    }
                }
                nl += p_start + p_planar;
            }
        }
        best
    }

    /// Classifies the node's triangles against `split` and builds the children's event lists.
    fn partition(&mut self, events: &Events, split: &Split, vox: &Bounds) -> (Events, Events) {
        self.epoch += 1;
        let tag = self.epoch << 2;
        let (sk, planar_left) = (split.key, split.planar_left);
        let side = &mut self.side;
        let axis_ev = events.axis(split.axis);
        // One branch-free pass over the split axis classifies every triangle. A start precedes
        // its end, so at an end beyond the plane the triangle is right-only iff its start
        // already said so; otherwise it straddles and is recorded once, at its end.
        self.both.clear();
        self.both.resize(axis_ev.len() + 1, 0);
        let both = &mut self.both[..];
        let mut nb = 0usize;
        for &e in axis_ev {
            let (key, tri, ty) = (ev_key(e), ev_tri(e) as usize, ev_type(e));
            let old = side[tri];
            let planar_goes_left = key < sk || (key == sk && planar_left);
            let to_left = (ty == END && key <= sk) || (ty == PLANAR && planar_goes_left);
            let to_right = (ty == START && key >= sk) || (ty == PLANAR && !planar_goes_left);
            let straddles = ty == END && key > sk && old != (tag | RIGHT);
            side[tri] = if to_left {
                tag | LEFT
            } else if to_right {
                tag | RIGHT
            } else {
                old
            };
            both[nb] = tri as u32;
            nb += straddles as usize;
        }
        self.both.truncate(nb);
        // Straddling triangles: clip to the voxel once, cut at the plane, make fresh events.
        for k in 0..3 {
            self.new_left[k].clear();
            self.new_right[k].clear();
        }
        for &t in &self.both {
            let (lb, rb) = split_bounds(&self.tris[t as usize], vox, split.axis, split.pos);
            push_events(&mut self.new_left, &lb, t);
            push_events(&mut self.new_right, &rb, t);
        }
        let (mut n_new_l, mut n_new_r) = (0, 0);
        for k in 0..3 {
            if self.both.len() > 1 {
                self.new_left[k].sort_unstable();
                self.new_right[k].sort_unstable();
            }
            n_new_l += self.new_left[k].len();
            n_new_r += self.new_right[k].len();
            self.new_left[k].push(SENTINEL);
            self.new_right[k].push(SENTINEL);
        }
        // Branch-free filter of the one-sided events (still sorted) into both children, with
        // the new events merged in front of the first old event above them.
        let total = events.total();
        let mut lbuf = self.pool.pop().unwrap_or_default();
        let mut rbuf = self.pool.pop().unwrap_or_default();
        if lbuf.len() < total + n_new_l {
            lbuf.resize(total + n_new_l, 0);
        }
        if rbuf.len() < total + n_new_r {
            rbuf.resize(total + n_new_r, 0);
        }
        let side = &self.side[..];
        // Plain slices, so the loop keeps pointers and lengths in registers.
        let (lb, rb) = (&mut lbuf[..], &mut rbuf[..]);
        let (mut li, mut ri) = (0usize, 0usize);
        let (mut llen, mut rlen) = ([0; 3], [0; 3]);
        for k in 0..3 {
            let (l0, r0) = (li, ri);
            let (nl, nr) = (&self.new_left[k][..], &self.new_right[k][..]);
            let (mut jl, mut jr) = (0usize, 0usize);
            for &e in events.axis(k) {
                while nl[jl] < e {
                    lb[li] = nl[jl];
                    li += 1;
                    jl += 1;
                }
                while nr[jr] < e {
                    rb[ri] = nr[jr];
                    ri += 1;
                    jr += 1;
                }
                let v = side[ev_tri(e) as usize];
                let c = if v & !3 == tag { v & 3 } else { BOTH };
                lb[li] = e;
                rb[ri] = e;
                li += (c == LEFT) as usize;
                ri += (c == RIGHT) as usize;
            }
            for &x in &nl[jl..nl.len() - 1] {
                lb[li] = x;
                li += 1;
            }
            for &x in &nr[jr..nr.len() - 1] {
                rb[ri] = x;
                ri += 1;
            }
            llen[k] = li - l0;
            rlen[k] = ri - r0;
        }
        (
            Events {
                ev: lbuf,
                len: llen,
            },
            Events {
                ev: rbuf,
                len: rlen,
            },
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_preserve_order() {
        let xs = [-1e30f32, -2.5, -1e-40, 0.0, 1e-40, 1.0, 3.5, 1e30];
        for w in xs.windows(2) {
            assert!(key_of(w[0]) < key_of(w[1]));
        }
        for x in xs {
            assert_eq!(pos_of(key_of(x)), x);
        }
        // Event order: position first, then end < planar < start, then triangle.
        assert!(event(1.0, START, 0) < event(1.5, END, 0));
        assert!(event(1.0, END, 9) < event(1.0, PLANAR, 0));
        assert!(event(1.0, PLANAR, 9) < event(1.0, START, 0));
    }

    #[test]
    fn depth_bound_formula() {
        assert_eq!(default_depth_bound(1), 8);
        assert_eq!(default_depth_bound(1024), 21);
        // The conference room: 277,564 valid triangles → round(8 + 1.3·18.08) = 32.
        assert_eq!(default_depth_bound(277_564), 32);
        assert_eq!(default_depth_bound(usize::MAX >> 1), MAX_DEPTH);
    }
}
