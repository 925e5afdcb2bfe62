//! The flat 8-byte kd-tree node (PBRT layout) and its accessors.
//!
//! `word0` holds the split position's f32 bits (inner node) or the first index into
//! [`KdTree::leaf_tris`](super::KdTree::leaf_tris) (leaf). `word1 = (above_child_or_count << 2) |
//! axis` with axis 3 marking a leaf. The "below" child of an inner node is always the next node,
//! so the layout is depth-first. WGSL reads a node as one `vec2<u32>`.

use bytemuck::{Pod, Zeroable};

/// The axis value that marks a leaf.
pub const LEAF_AXIS: u32 = 3;

/// The largest child index or leaf triangle count a node can hold (30 bits).
pub const MAX_NODE_FIELD: u32 = (1 << 30) - 1;

/// A flat kd-tree node (8 bytes, PBRT layout): `word0` = split position bits (inner) or first
/// index into [`KdTree::leaf_tris`](super::KdTree::leaf_tris) (leaf); `word1 =
/// (above_child_or_count << 2) | axis`, axis 3 = leaf. The below child is the next node.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq, Pod, Zeroable)]
pub struct KdNode {
    /// Split bits or first leaf index.
    pub word0: u32,
    /// Child / count and axis.
    pub word1: u32,
}

impl KdNode {
    /// An inner node splitting `axis` (0..3) at `split`; `above` is the index of the child on the
    /// `+axis` side (the other child is the next node).
    #[inline]
    pub fn inner(axis: u32, split: f32, above: u32) -> KdNode {
        debug_assert!(axis < 3 && above <= MAX_NODE_FIELD);
        KdNode {
            word0: split.to_bits(),
            word1: (above << 2) | axis,
        }
    }
    /// A leaf holding `leaf_tris[first .. first + count]`.
    #[inline]
    pub fn leaf(first: u32, count: u32) -> KdNode {
        debug_assert!(count <= MAX_NODE_FIELD);
        KdNode {
            word0: first,
            word1: (count << 2) | LEAF_AXIS,
        }
    }
    /// The split axis, or 3 for a leaf.
    #[inline(always)]
    pub fn axis(&self) -> u32 {
        self.word1 & 3
    }
    /// True for a leaf.
    #[inline(always)]
    pub fn is_leaf(&self) -> bool {
        self.axis() == LEAF_AXIS
    }
    /// The split position of an inner node.
    #[inline(always)]
    pub fn split(&self) -> f32 {
        f32::from_bits(self.word0)
    }
    /// The above (`+axis`) child of an inner node.
    #[inline(always)]
    pub fn above_child(&self) -> u32 {
        self.word1 >> 2
    }
    /// First index into the leaf triangle list (leaf).
    #[inline(always)]
    pub fn first(&self) -> u32 {
        self.word0
    }
    /// Number of triangles in a leaf.
    #[inline(always)]
    pub fn count(&self) -> u32 {
        self.word1 >> 2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_round_trips() {
        assert_eq!(core::mem::size_of::<KdNode>(), 8);
        let n = KdNode::inner(2, -1.25, 12345);
        assert!(!n.is_leaf());
        assert_eq!((n.axis(), n.split(), n.above_child()), (2, -1.25, 12345));
        let l = KdNode::leaf(77, MAX_NODE_FIELD);
        assert!(l.is_leaf());
        assert_eq!((l.first(), l.count()), (77, MAX_NODE_FIELD));
        assert_eq!(bytemuck::bytes_of(&l).len(), 8);
    }
}
