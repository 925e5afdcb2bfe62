//! Fork-join parallelism lent by the host. Core never spawns threads (it is `no_std`); a
//! host that has them implements [`Join`] (with `std::thread::scope` or a thread pool), and
//! the kd-tree build and the cache phase's host-side steps split their work through it.
//! Every helper here gives the same result whatever the thread count: each element is
//! computed by the same function from the same inputs, and outputs keep their order.

use alloc::vec::Vec;

/// Runs two closures, possibly at the same time, and returns when both have finished: the
/// one thing a parallel step needs from its host. Each closure must be called exactly once.
pub trait Join: Sync {
    /// Runs `a` and `b` (in parallel or one after the other) and returns when both are done.
    fn join(&self, a: &mut (dyn FnMut() + Send), b: &mut (dyn FnMut() + Send));
    /// How many threads the host will use (sizes the number of parallel pieces).
    fn threads(&self) -> usize;
    /// Runs `background` (on another thread, where the host has one) while `here` runs on the
    /// calling thread, and returns when both are done: host work hidden behind a device call
    /// that `here` makes (so `here` need not be `Send`). Default: `background`, then `here`.
    fn beside(&self, background: &mut (dyn FnMut() + Send), here: &mut dyn FnMut()) {
        background();
        here();
    }
}

/// A [`Join`] without threads: `a`, then `b`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Serial;

impl Join for Serial {
    fn join(&self, a: &mut (dyn FnMut() + Send), b: &mut (dyn FnMut() + Send)) {
        a();
        b();
    }
    fn threads(&self) -> usize {
        1
    }
}

/// Pieces per thread: enough that a thread with cheap pieces takes more of them.
const PIECES_PER_THREAD: usize = 4;

/// Calls `f(offset, piece)` on consecutive pieces of `items` (together exactly `items`, each
/// at least `min_piece` long but the last), through `join`: about
/// `4 · join.threads()` pieces, one piece when the host is serial.
pub fn for_each_piece_mut<T: Send>(
    join: &dyn Join,
    items: &mut [T],
    min_piece: usize,
    f: &(dyn Fn(usize, &mut [T]) + Sync),
) {
    let threads = join.threads().max(1);
    let piece = if threads == 1 {
        items.len()
    } else {
        items
            .len()
            .div_ceil(threads * PIECES_PER_THREAD)
            .max(min_piece)
    };
    split(join, items, 0, piece.max(1), f);
}

fn split<T: Send>(
    join: &dyn Join,
    items: &mut [T],
    offset: usize,
    piece: usize,
    f: &(dyn Fn(usize, &mut [T]) + Sync),
) {
    if items.len() <= piece {
        if !items.is_empty() {
            f(offset, items);
        }
        return;
    }
    // Cut at a piece boundary near the middle, so the pieces do not depend on the recursion.
    let mid = items.len().div_ceil(2).div_ceil(piece) * piece;
    let (left, right) = items.split_at_mut(mid);
    join.join(&mut || split(join, left, offset, piece, f), &mut || {
        split(join, right, offset + mid, piece, f)
    });
}

/// `out[i] = f(i)` for every index of `out`, through `join` (see [`for_each_piece_mut`]).
pub fn fill_with<T: Send>(
    join: &dyn Join,
    out: &mut [T],
    min_piece: usize,
    f: &(dyn Fn(usize) -> T + Sync),
) {
    for_each_piece_mut(join, out, min_piece, &|offset, piece| {
        for (i, slot) in piece.iter_mut().enumerate() {
            *slot = f(offset + i);
        }
    });
}

/// `f(0) ++ f(1) ++ … ++ f(n − 1)`: the outputs of `n` independent jobs, concatenated in job
/// order, run through `join`.
pub fn concat_jobs<T: Send>(
    join: &dyn Join,
    n: usize,
    f: &(dyn Fn(usize) -> Vec<T> + Sync),
) -> Vec<T> {
    let mut parts: Vec<Vec<T>> = (0..n).map(|_| Vec::new()).collect();
    fill_with(join, &mut parts, 1, f);
    parts.into_iter().flatten().collect()
}

/// A [`Join`] for tests: it claims `.0` threads (so the helpers cut that many pieces) and runs
/// its closures one after the other, the second first, so that a result that depended on the
/// pieces or their order would show.
#[cfg(test)]
pub(crate) struct ReversedJoin(pub usize);

#[cfg(test)]
impl Join for ReversedJoin {
    fn join(&self, a: &mut (dyn FnMut() + Send), b: &mut (dyn FnMut() + Send)) {
        b();
        a();
    }
    fn beside(&self, background: &mut (dyn FnMut() + Send), here: &mut dyn FnMut()) {
        here();
        background();
    }
    fn threads(&self) -> usize {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use alloc::vec;
    use core::sync::atomic::{AtomicUsize, Ordering};

    /// Runs `b` before `a` and claims 6 threads: the helpers must not depend on the order.
    struct Backwards(AtomicUsize);

    impl Join for Backwards {
        fn join(&self, a: &mut (dyn FnMut() + Send), b: &mut (dyn FnMut() + Send)) {
            self.0.fetch_add(1, Ordering::Relaxed);
            b();
            a();
        }
        fn threads(&self) -> usize {
            6
        }
    }

    #[test]
    fn pieces_cover_every_item_once_in_any_order() {
        for len in [0usize, 1, 5, 23, 24, 25, 1000] {
            let j = Backwards(AtomicUsize::new(0));
            let mut v = vec![0u32; len];
            for_each_piece_mut(&j, &mut v, 3, &|off, piece| {
                let last = off + piece.len() == len;
                assert!(
                    piece.len() >= 3 || last,
                    "{len}: piece {} at {off}",
                    piece.len()
                );
                for (i, x) in piece.iter_mut().enumerate() {
                    *x += (off + i) as u32 + 1;
                }
            });
            assert!(v.iter().enumerate().all(|(i, &x)| x == i as u32 + 1));
            if len >= 100 {
                assert!(j.0.load(Ordering::Relaxed) > 4, "{len}: too few splits");
            }
        }
    }

    #[test]
    fn serial_host_makes_one_piece() {
        let mut calls = AtomicUsize::new(0);
        let mut v = vec![1u8; 777];
        for_each_piece_mut(&Serial, &mut v, 1, &|_, piece| {
            assert_eq!(piece.len(), 777);
            calls.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(*calls.get_mut(), 1);
    }

    #[test]
    fn concat_keeps_job_order() {
        let j = Backwards(AtomicUsize::new(0));
        let out = concat_jobs(&j, 10, &|i| vec![i; i % 3]);
        let serial = concat_jobs(&Serial, 10, &|i| vec![i; i % 3]);
        assert_eq!(out, serial);
        assert_eq!(out, [1, 2, 2, 4, 5, 5, 7, 8, 8]);
    }
}
