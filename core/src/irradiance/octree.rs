//! The paper's multiple-reference octree (PAPER §5.2 and Fig. 7; the irradiance-cache octree of
//! Pharr & Humphreys, *Physically Based Rendering* (2004), reference [11]), flattened for a GPU.
//!
//! A record is referenced in every node its influence box overlaps, at the first depth where the
//! node's side is no larger than the box's (or at [`OCTREE_MAX_DEPTH`]). Every reference of a
//! record therefore sits at one depth, so a query, which walks the single root-to-leaf path
//! through its point and evaluates every record on the way, sees each record at most once. The
//! walk is stackless: a node stores where its children start and which of the eight exist.

use alloc::vec;
use alloc::vec::Vec;

use bytemuck::{Pod, Zeroable};
use glam::Vec3;

use super::interpolate::{covers_with, CacheLookup, InterpParams, Selection};
use super::record::CacheRecord;

/// Deepest level (the root is depth 0), as in PBRT's octree.
pub const OCTREE_MAX_DEPTH: u32 = 16;

/// One flat octree node. 16 bytes; WGSL: `struct OctreeNode { first_ref: u32, ref_count: u32,
/// first_child: u32, child_mask: u32 }`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct OctreeNode {
    /// First reference in [`Octree::refs`].
    pub first_ref: u32,
    /// Number of references.
    pub ref_count: u32,
    /// Index of the first existing child; child `c` (bit 0: +x half, bit 1: +y, bit 2: +z) is at
    /// `first_child + popcount(child_mask & ((1 << c) − 1))`.
    pub first_child: u32,
    /// Bit `c` set when child `c` exists.
    pub child_mask: u32,
}

/// The flat multiple-reference octree.
#[derive(Clone, Debug, Default)]
pub struct Octree {
    /// Nodes, breadth first, root at 0; the children of a node are contiguous.
    pub nodes: Vec<OctreeNode>,
    /// Record indices, per node ascending.
    pub refs: Vec<u32>,
    /// xyz: the root cube's lower corner. w: its side.
    pub bounds: [f32; 4],
    /// The κ it was built for (influence radius `R/(2κ)`).
    pub kappa: f32,
}

struct Tmp {
    children: [u32; 8],
    refs: Vec<u32>,
}

#[inline]
fn child_lo(lo: Vec3, half: f32, c: u32) -> Vec3 {
    Vec3::new(
        if c & 1 != 0 { lo.x + half } else { lo.x },
        if c & 2 != 0 { lo.y + half } else { lo.y },
        if c & 4 != 0 { lo.z + half } else { lo.z },
    )
}

impl Octree {
    /// Builds the octree over `records` for influence radii `R/(2κ)`.
    pub fn build(records: &[CacheRecord], kappa: f32) -> Octree {
        let infl: Vec<f32> = records
            .iter()
            .map(|r| r.radius() / (2.0 * kappa) * (1.0 + 1e-5))
            .collect();
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        for (r, &ri) in records.iter().zip(&infl) {
            if ri > 0.0 {
                lo = lo.min(r.p() - Vec3::splat(ri));
                hi = hi.max(r.p() + Vec3::splat(ri));
            }
        }
        if !(lo.x <= hi.x) {
            return Octree {
                nodes: vec![OctreeNode::default()],
                refs: Vec::new(),
                bounds: [0.0, 0.0, 0.0, 0.0],
                kappa,
            };
        }
        let side = (hi - lo).max_element() * (1.0 + 1e-5);
        let mut tmp = vec![Tmp {
            children: [u32::MAX; 8],
            refs: Vec::new(),
        }];
        for (i, (r, &ri)) in records.iter().zip(&infl).enumerate() {
            if ri > 0.0 {
                let (blo, bhi) = (r.p() - Vec3::splat(ri), r.p() + Vec3::splat(ri));
                insert(&mut tmp, 0, lo, side, 0, i as u32, blo, bhi, 2.0 * ri);
            }
        }
        // Flatten breadth first so that siblings are contiguous.
        let mut nodes = Vec::with_capacity(tmp.len());
        let mut refs = Vec::new();
        let mut order = vec![0u32];
        let mut head = 0;
        nodes.push(OctreeNode::default());
        while head < order.len() {
            let t = &tmp[order[head] as usize];
            let first_child = order.len() as u32;
            let mut mask = 0;
            for c in 0..8 {
                if t.children[c] != u32::MAX {
                    mask |= 1 << c;
                    order.push(t.children[c]);
                    nodes.push(OctreeNode::default());
                }
            }
            nodes[head] = OctreeNode {
                first_ref: refs.len() as u32,
                ref_count: t.refs.len() as u32,
                first_child: if mask != 0 { first_child } else { 0 },
                child_mask: mask,
            };
            refs.extend_from_slice(&t.refs);
            head += 1;
        }
        Octree {
            nodes,
            refs,
            bounds: [lo.x, lo.y, lo.z, side],
            kappa,
        }
    }

    /// Calls `f` with the index of every node on the root-to-leaf path through `x`.
    #[inline]
    pub fn walk(&self, x: Vec3, mut f: impl FnMut(&OctreeNode)) {
        self.walk_until(x, |nd| {
            f(nd);
            false
        });
    }

    /// [`Octree::walk`] that stops as soon as `f` returns `true`; returns whether it stopped
    /// early.
    #[inline]
    pub fn walk_until(&self, x: Vec3, mut f: impl FnMut(&OctreeNode) -> bool) -> bool {
        let mut lo = Vec3::new(self.bounds[0], self.bounds[1], self.bounds[2]);
        let mut side = self.bounds[3];
        let hi = lo + Vec3::splat(side);
        if !(x.cmpge(lo).all() && x.cmple(hi).all()) {
            return false;
        }
        let mut node = 0usize;
        loop {
            let nd = &self.nodes[node];
            if f(nd) {
                return true;
            }
            if nd.child_mask == 0 {
                return false;
            }
            let half = side * 0.5;
            let c = (x.x >= lo.x + half) as u32
                | ((x.y >= lo.y + half) as u32) << 1
                | ((x.z >= lo.z + half) as u32) << 2;
            if nd.child_mask & (1 << c) == 0 {
                return false;
            }
            node = (nd.first_child + (nd.child_mask & ((1 << c) - 1)).count_ones()) as usize;
            lo = child_lo(lo, half, c);
            side = half;
        }
    }

    /// Bytes the GPU copy takes (nodes and references).
    pub fn bytes(&self) -> usize {
        self.nodes.len() * core::mem::size_of::<OctreeNode>() + self.refs.len() * 4
    }

    /// The depth of the deepest node.
    pub fn depth(&self) -> u32 {
        // Breadth-first order: follow the last node's ancestry through the first-child links.
        let mut depth = vec![0u32; self.nodes.len()];
        for (i, nd) in self.nodes.iter().enumerate() {
            for k in 0..nd.child_mask.count_ones() {
                depth[(nd.first_child + k) as usize] = depth[i] + 1;
            }
        }
        depth.into_iter().max().unwrap_or(0)
    }
}

fn insert(
    tmp: &mut Vec<Tmp>,
    node: usize,
    lo: Vec3,
    side: f32,
    depth: u32,
    rec: u32,
    blo: Vec3,
    bhi: Vec3,
    box_side: f32,
) {
    if depth == OCTREE_MAX_DEPTH || side <= box_side {
        tmp[node].refs.push(rec);
        return;
    }
    let half = side * 0.5;
    for c in 0..8u32 {
        let clo = child_lo(lo, half, c);
        // The child's extent as the walk sees it: [clo, clo + half] (closed on both sides, so
        // that a point on a split plane finds every record that overlaps it).
        let chi = Vec3::new(
            if c & 1 != 0 { lo.x + side } else { lo.x + half },
            if c & 2 != 0 { lo.y + side } else { lo.y + half },
            if c & 4 != 0 { lo.z + side } else { lo.z + half },
        );
        if blo.cmple(chi).all() && bhi.cmpge(clo).all() {
            let mut ch = tmp[node].children[c as usize];
            if ch == u32::MAX {
                ch = tmp.len() as u32;
                tmp.push(Tmp {
                    children: [u32::MAX; 8],
                    refs: Vec::new(),
                });
                tmp[node].children[c as usize] = ch;
            }
            insert(
                tmp,
                ch as usize,
                clo,
                half,
                depth + 1,
                rec,
                blo,
                bhi,
                box_side,
            );
        }
    }
}

impl CacheLookup for Octree {
    fn select(
        &self,
        records: &[CacheRecord],
        x: Vec3,
        n: Vec3,
        p: &InterpParams,
        sel: &mut Selection,
    ) {
        self.walk(x, |nd| {
            for &r in &self.refs[nd.first_ref as usize..(nd.first_ref + nd.ref_count) as usize] {
                sel.consider(records, r, x, n, p);
            }
        });
    }

    fn references(&self) -> usize {
        self.refs.len()
    }

    fn covers_hinted(
        &self,
        records: &[CacheRecord],
        x: Vec3,
        n: Vec3,
        p: &InterpParams,
        hint: &mut u32,
    ) -> bool {
        covers_with(self, records, x, n, p, hint, |t| {
            self.walk_until(x, |nd| {
                self.refs[nd.first_ref as usize..(nd.first_ref + nd.ref_count) as usize]
                    .iter()
                    .any(|&r| t.consider(records, r, x, n, p))
            })
        })
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::super::interpolate::BruteForce;
    use super::super::test_util::random_set;
    use super::*;
    use crate::sampling::rng::{pcg_hash, to_unit_float};

    #[test]
    fn irradiance_octree_matches_brute_force() {
        let recs = random_set(3000, 2);
        let p = InterpParams::default();
        let o = Octree::build(&recs, p.kappa);
        let ratio = o.references() as f32 / recs.len() as f32;
        // The paper: 5–10× more references than points. Report ours.
        std::println!(
            "octree: {} records, {} references ({ratio:.1}×), {} nodes, depth {}",
            recs.len(),
            o.references(),
            o.nodes.len(),
            o.depth()
        );
        assert!(ratio >= 1.0);
        let mut s = 9u32;
        let mut r = || {
            s = pcg_hash(s);
            to_unit_float(s)
        };
        let mut hits = 0;
        for q in 0..4000 {
            let x = Vec3::new(r() * 4.2 - 0.1, r() * 4.2 - 0.1, r() * 0.002);
            let x = match q % 3 {
                0 => x,
                1 => Vec3::new(x.z, x.x, x.y),
                _ => Vec3::new(x.x, x.z, x.y),
            };
            let n = [Vec3::Z, Vec3::X, Vec3::Y][q % 3];
            let a = BruteForce.interpolate(&recs, x, n, &p);
            assert_eq!(a, o.interpolate(&recs, x, n, &p), "query {q} at {x}");
            hits += (a.0 > 0.0) as u32;
            let p4 = InterpParams {
                max_records: 4,
                ..p
            };
            assert_eq!(
                BruteForce.interpolate(&recs, x, n, &p4),
                o.interpolate(&recs, x, n, &p4)
            );
        }
        assert!(hits > 3000, "{hits}");
        // Each record appears at most once on any path.
        let mut seen = vec![0u32; recs.len()];
        for q in 0..200u32 {
            let x = Vec3::new(r() * 4.0, r() * 4.0, 0.0);
            o.walk(x, |nd| {
                for &i in &o.refs[nd.first_ref as usize..(nd.first_ref + nd.ref_count) as usize] {
                    assert_ne!(seen[i as usize], q + 1, "record {i} twice on one path");
                    seen[i as usize] = q + 1;
                }
            });
        }
        assert_eq!(core::mem::size_of::<OctreeNode>(), 16);
    }
}
