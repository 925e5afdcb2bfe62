//! Splitting a batch across threads with `std::thread::scope`.
//!
//! The batch is cut into many small chunks handed out from a shared queue, so threads that get
//! cheap rays take more chunks (dynamic load balancing). Results never depend on the thread
//! count: every element is processed by the same function with the same inputs.

use std::sync::Mutex;

/// Elements per chunk: small enough to balance, large enough to amortise the queue.
const CHUNK: usize = 1024;

/// Runs `f(offset, chunk)` over `data` on `threads` threads and sums the returned counters.
pub fn for_chunks<T: Send>(
    threads: usize,
    data: &mut [T],
    f: impl Fn(usize, &mut [T]) -> u64 + Sync,
) -> u64 {
    for_chunks_of(threads, CHUNK, data, f)
}

fn for_chunks_of<T: Send>(
    threads: usize,
    chunk: usize,
    data: &mut [T],
    f: impl Fn(usize, &mut [T]) -> u64 + Sync,
) -> u64 {
    if data.is_empty() {
        return 0;
    }
    if threads <= 1 || data.len() <= chunk {
        return f(0, data);
    }
    let queue: Mutex<Vec<(usize, &mut [T])>> = Mutex::new(
        data.chunks_mut(chunk)
            .enumerate()
            .map(|(i, c)| (i * chunk, c))
            .rev()
            .collect(),
    );
    let total = std::sync::atomic::AtomicU64::new(0);
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                let mut sum = 0;
                loop {
                    let next = queue.lock().unwrap_or_else(|e| e.into_inner()).pop();
                    let Some((off, chunk)) = next else { break };
                    sum += f(off, chunk);
                }
                total.fetch_add(sum, std::sync::atomic::Ordering::Relaxed);
            });
        }
    });
    total.into_inner()
}

/// Runs `f(a[i], b[i])` over two equally long slices on `threads` threads (chunked at the same
/// offsets) and sums the returned counters.
pub fn for_chunks2<A: Send, B: Send>(
    threads: usize,
    a: &mut [A],
    b: &mut [B],
    f: impl Fn(&mut A, &mut B) -> u64 + Sync,
) -> u64 {
    assert_eq!(a.len(), b.len(), "for_chunks2: slices differ in length");
    let mut pairs: Vec<(&mut [A], &mut [B])> =
        a.chunks_mut(CHUNK).zip(b.chunks_mut(CHUNK)).collect();
    for_chunks_of(threads, 1, &mut pairs, |_, chunk| {
        let mut sum = 0;
        for (ca, cb) in chunk.iter_mut() {
            for (x, y) in ca.iter_mut().zip(cb.iter_mut()) {
                sum += f(x, y);
            }
        }
        sum
    })
}

/// [`candela_core::parallel::Join`] on a persistent pool of `threads` worker threads (rayon's
/// work-stealing `join`). Hosts lend it to the kd-tree build
/// ([`candela_core::accel::KdTree::build_with`]) and to the cache phase
/// ([`candela_core::driver::Host::join`]).
///
/// The threads are started once, when the join is made, and parked between calls: a fork costs
/// a queue push that an idle worker steals, not a thread start. The cache phase's host steps
/// fork a few dozen times each on ≈ 0.1–3 ms of work, so spawning a thread per fork (as this
/// type did before) cost more than the work it split.
pub struct ThreadJoin {
    threads: usize,
    /// `None` for one thread (every join runs serially on the caller).
    pool: Option<rayon::ThreadPool>,
}

impl std::fmt::Debug for ThreadJoin {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ThreadJoin")
            .field("threads", &self.threads)
            .finish()
    }
}

impl ThreadJoin {
    /// A join over `threads` threads (0: the machine's available parallelism). Falls back to
    /// running serially if the operating system refuses the worker threads.
    pub fn new(threads: usize) -> ThreadJoin {
        let threads = if threads == 0 {
            default_threads()
        } else {
            threads
        };
        let pool = (threads > 1)
            .then(|| {
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .thread_name(|i| format!("candela-host-{i}"))
                    .build()
                    .ok()
            })
            .flatten();
        ThreadJoin {
            threads: if pool.is_some() { threads } else { 1 },
            pool,
        }
    }
}

impl candela_core::parallel::Join for ThreadJoin {
    fn join(&self, a: &mut (dyn FnMut() + Send), b: &mut (dyn FnMut() + Send)) {
        match &self.pool {
            // Already on one of the pool's workers (a nested fork): push `b` for a thief, run
            // `a` here.
            Some(pool) if pool.current_thread_index().is_some() => {
                rayon::join(&mut *a, &mut *b);
            }
            // From outside: hand both to the pool and wait.
            Some(pool) => {
                pool.join(&mut *a, &mut *b);
            }
            None => {
                a();
                b();
            }
        }
    }
    fn threads(&self) -> usize {
        self.threads
    }
    /// `background` runs on a thread of its own (a scoped one, not one of the pool's: handing
    /// it to the pool wakes every idle worker, and on a host with as many workers as cores
    /// they take cores from the calling thread), `here` on the calling thread; the call returns
    /// when both are done.
    fn beside(&self, background: &mut (dyn FnMut() + Send), here: &mut dyn FnMut()) {
        if self.pool.is_none() {
            background();
            here();
            return;
        }
        // Shared with the thread, so that the work still runs (here) if no thread starts.
        let job = std::sync::Mutex::new(background);
        let run = || (job.lock().unwrap_or_else(|e| e.into_inner()))();
        std::thread::scope(|s| {
            let spawned = std::thread::Builder::new()
                .name("candela-beside".into())
                .spawn_scoped(s, run)
                .is_ok();
            here();
            if !spawned {
                run();
            }
        });
    }
}

/// The machine's available parallelism (1 if unknown).
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_element_is_visited_once() {
        let mut v = vec![0u32; 10_000];
        let n = for_chunks(3, &mut v, |off, c| {
            for (i, x) in c.iter_mut().enumerate() {
                *x += (off + i) as u32;
            }
            c.len() as u64
        });
        assert_eq!(n, 10_000);
        assert!(v.iter().enumerate().all(|(i, &x)| x == i as u32));
    }

    #[test]
    fn beside_runs_the_background_on_another_thread_and_both_to_the_end() {
        use candela_core::parallel::Join;
        for threads in [1, 3] {
            let join = ThreadJoin::new(threads);
            let here_id = std::thread::current().id();
            let (mut bg, mut fg) = (None, 0u64);
            join.beside(
                &mut || {
                    bg = Some((std::thread::current().id(), (0..1000u64).sum::<u64>()));
                },
                &mut || fg = (0..100u64).sum(),
            );
            let (bg_id, bg_sum) = bg.expect("the background ran");
            assert_eq!((bg_sum, fg), (499_500, 4_950));
            assert_eq!(bg_id == here_id, join.threads() == 1, "{threads} threads");
        }
    }

    #[test]
    fn thread_join_runs_both_closures_on_up_to_its_threads() {
        use candela_core::parallel::{fill_with, Join};
        let join = ThreadJoin::new(3);
        assert_eq!(join.threads(), 3);
        let (mut a, mut b) = (0, 0);
        join.join(&mut || a += 1, &mut || b += 2);
        assert_eq!((a, b), (1, 2));
        let mut v = vec![0u64; 5000];
        fill_with(&join, &mut v, 7, &|i| (i as u64) * (i as u64));
        assert!(v.iter().enumerate().all(|(i, &x)| x == (i * i) as u64));
        // Nested forks (fill_with splits recursively) run on the pool's own workers.
        let mut w = vec![0u64; 5000];
        join.join(
            &mut || fill_with(&join, &mut v, 7, &|i| i as u64),
            &mut || fill_with(&join, &mut w, 7, &|i| 2 * i as u64),
        );
        assert!(v.iter().enumerate().all(|(i, &x)| x == i as u64));
        assert!(w.iter().enumerate().all(|(i, &x)| x == 2 * i as u64));
        // One thread: serial, on the caller.
        let serial = ThreadJoin::new(1);
        assert_eq!(serial.threads(), 1);
        let (mut a, mut b) = (0, 0);
        serial.join(&mut || a += 1, &mut || b += 2);
        assert_eq!((a, b), (1, 2));
    }
}
