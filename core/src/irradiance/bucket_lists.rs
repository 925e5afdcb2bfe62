//! Indices listed by bucket with a counting sort: the layout both spatial grids of the cache
//! build use (the hash grid's buckets, neighbour clamping's cells).

use alloc::vec;
use alloc::vec::Vec;

/// `keys[i]`'s indices `i` grouped by key, in ascending `i` within a bucket (the sort is
/// stable). Keys at or above the bucket count are left out.
pub(crate) struct BucketLists {
    /// `start[b]..start[b + 1]` indexes `items` for bucket `b`.
    start: Vec<u32>,
    items: Vec<u32>,
}

impl BucketLists {
    /// Lists the indices of `keys` by key, for keys below `buckets`.
    pub(crate) fn new(keys: &[u32], buckets: usize) -> BucketLists {
        let mut start = vec![0u32; buckets + 1];
        for &k in keys.iter().filter(|&&k| (k as usize) < buckets) {
            start[k as usize + 1] += 1;
        }
        for b in 0..buckets {
            start[b + 1] += start[b];
        }
        let mut fill = start.clone();
        let mut items = vec![0u32; start[buckets] as usize];
        for (i, &k) in keys.iter().enumerate() {
            if (k as usize) < buckets {
                items[fill[k as usize] as usize] = i as u32;
                fill[k as usize] += 1;
            }
        }
        BucketLists { start, items }
    }

    /// The indices in bucket `b`.
    pub(crate) fn get(&self, b: usize) -> &[u32] {
        &self.items[self.start[b] as usize..self.start[b + 1] as usize]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_every_index_once_by_key_in_order() {
        let keys = [3u32, 0, 3, u32::MAX, 1, 0, 5];
        let l = BucketLists::new(&keys, 4);
        assert_eq!(l.get(0), &[1, 5]);
        assert_eq!(l.get(1), &[4]);
        assert!(l.get(2).is_empty());
        assert_eq!(l.get(3), &[0, 2]);
    }
}
