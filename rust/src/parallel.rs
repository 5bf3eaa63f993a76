//! How many threads the stages use, and contiguous chunks of work run on them.
//!
//! The number of threads is the machine's ([`std::thread::available_parallelism`]), or
//! the environment variable `ALPHACONTOURS_THREADS` when set to a positive integer (read
//! once per process, here only; `1` runs everything on the calling thread). Results never
//! depend on the number of threads: the parts are independent and their results are put
//! together in a fixed order (every parallel loop works on contiguous chunks whose
//! results are concatenated in order).
//!
//! A helper thread costs little on an idle machine (tens of microseconds) but, on a loaded
//! one, its first time slice can come milliseconds later, while the calling thread waits
//! for it: a 2,000-sample sketch then spent most of its time in such waits (measured with
//! `benches/delaunay_floor.py` at load average 13 on 2 cores). So the stages split work
//! over threads only above a size where the work itself takes milliseconds
//! ([`worker_threads`], the `min_chunk` of [`map_even_chunks`], the `parallel` flag of
//! [`join`]).

use std::ops::Range;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;

/// The environment variable that caps the number of threads.
pub const THREADS_ENV: &str = "ALPHACONTOURS_THREADS";

/// The most threads a stage uses: `ALPHACONTOURS_THREADS` if it is a positive integer,
/// else the machine's available parallelism (1 if unknown).
pub fn max_threads() -> usize {
    static MAX: OnceLock<usize> = OnceLock::new();
    *MAX.get_or_init(|| {
        std::env::var(THREADS_ENV)
            .ok()
            .and_then(|v| v.trim().parse::<usize>().ok())
            .filter(|&n| n > 0)
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
    })
}

/// Helper threads started by [`join`] and [`map_chunks`] in this process.
static HELPERS: AtomicUsize = AtomicUsize::new(0);

/// The number of helper threads the stages (and the mesher) have started in this process
/// so far: 0 while everything ran on the calling thread (always with
/// `ALPHACONTOURS_THREADS=1`). A diagnostic; the results never depend on it.
pub fn helper_threads_started() -> usize {
    HELPERS.load(Ordering::Relaxed)
}

/// Number of threads for a loop over `work` items: 1 below `min_work`, else one thread
/// per `min_work / 2` items up to [`max_threads`].
pub fn worker_threads(work: usize, min_work: usize) -> usize {
    if work < min_work {
        return 1;
    }
    (2 * work / min_work.max(1)).clamp(1, max_threads())
}

/// `threads + 1` increasing boundaries splitting `0..n` into `threads` contiguous chunks
/// of about equal `weight` (`cumulative(i)`: the total weight of items `0..i`,
/// non-decreasing); chunks may be empty.
pub fn chunk_bounds(n: usize, threads: usize, cumulative: impl Fn(usize) -> usize) -> Vec<usize> {
    let threads = threads.max(1);
    let total = cumulative(n);
    let mut bounds = vec![0];
    let mut i = 0;
    for k in 1..threads {
        let target = total / threads * k + total % threads * k / threads;
        while i < n && cumulative(i) < target {
            i += 1;
        }
        bounds.push(i);
    }
    bounds.push(n);
    bounds
}

/// `f` on each chunk `bounds[k]..bounds[k + 1]` (see [`chunk_bounds`]), the first on the
/// calling thread and the others on scoped threads; the results in chunk order. A panic
/// on a helper thread is resumed on the calling thread.
pub fn map_chunks<R: Send>(bounds: &[usize], f: impl Fn(Range<usize>) -> R + Sync) -> Vec<R> {
    let ranges: Vec<Range<usize>> = bounds.windows(2).map(|w| w[0]..w[1]).collect();
    if ranges.len() <= 1 {
        return ranges.into_iter().map(&f).collect();
    }
    HELPERS.fetch_add(ranges.len() - 1, Ordering::Relaxed);
    std::thread::scope(|sc| {
        let f = &f;
        let handles: Vec<_> = ranges[1..]
            .iter()
            .map(|r| {
                let r = r.clone();
                sc.spawn(move || f(r))
            })
            .collect();
        let mut out = vec![f(ranges[0].clone())];
        for h in handles {
            match h.join() {
                Ok(r) => out.push(r),
                Err(e) => std::panic::resume_unwind(e),
            }
        }
        out
    })
}

/// `(a(), b())`, `a` on a helper thread while `b` runs on the calling thread when
/// `parallel` holds and more than one thread is allowed, else one after the other on the
/// calling thread. A panic on the helper thread is resumed on the calling thread.
pub fn join<A: Send, B>(
    parallel: bool,
    a: impl FnOnce() -> A + Send,
    b: impl FnOnce() -> B,
) -> (A, B) {
    if !parallel || max_threads() < 2 {
        let ra = a();
        return (ra, b());
    }
    HELPERS.fetch_add(1, Ordering::Relaxed);
    std::thread::scope(|sc| {
        let h = sc.spawn(a);
        let rb = b();
        match h.join() {
            Ok(ra) => (ra, rb),
            Err(e) => std::panic::resume_unwind(e),
        }
    })
}

/// `f` on `0..n` cut into contiguous chunks of about equal length, one per thread (at most
/// [`max_threads`], and one chunk per `min_chunk` items at least), the first on the
/// calling thread ([`map_chunks`]); the results in chunk order. With one chunk, `f(0..n)`
/// on the calling thread.
pub fn map_even_chunks<R: Send>(
    n: usize,
    min_chunk: usize,
    f: impl Fn(Range<usize>) -> R + Sync,
) -> Vec<R> {
    let threads = (n / min_chunk.max(1)).clamp(1, max_threads());
    let bounds: Vec<usize> = (0..=threads).map(|k| n * k / threads).collect();
    map_chunks(&bounds, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_cover_in_order_with_balanced_weight() {
        let w = [5usize, 1, 1, 1, 1, 1, 5, 0, 0, 1];
        let cum = |i: usize| w[..i].iter().sum::<usize>();
        for threads in 1..6 {
            let b = chunk_bounds(w.len(), threads, cum);
            assert_eq!(b.len(), threads + 1);
            assert_eq!((b[0], b[threads]), (0, w.len()));
            assert!(b.windows(2).all(|p| p[0] <= p[1]), "{b:?}");
            let parts = map_chunks(&b, |r| r.collect::<Vec<_>>());
            assert_eq!(parts.concat(), (0..w.len()).collect::<Vec<_>>());
        }
        assert_eq!(chunk_bounds(0, 3, |_| 0), vec![0, 0, 0, 0]);
    }

    #[test]
    fn thread_counts() {
        assert_eq!(worker_threads(10, 100), 1);
        assert!(worker_threads(100, 100) >= 1);
        assert!(worker_threads(100, 100) <= 2.min(max_threads()).max(1));
        assert!(worker_threads(1 << 30, 100) == max_threads());
    }

    #[test]
    fn even_chunks_cover_in_order() {
        for n in [0usize, 1, 7, 100, 1001] {
            for min_chunk in [0usize, 1, 10, 1000] {
                let parts = map_even_chunks(n, min_chunk, |r| r.collect::<Vec<_>>());
                assert_eq!(parts.concat(), (0..n).collect::<Vec<_>>());
                assert!(!parts.is_empty() && parts.len() <= max_threads().max(1));
                if n < 2 * min_chunk.max(1) {
                    assert_eq!(parts.len(), 1, "n {n}, min_chunk {min_chunk}");
                }
            }
        }
    }

    #[test]
    fn join_gives_both_results_either_way() {
        for parallel in [false, true] {
            let (a, b) = join(parallel, || 1 + 1, || "b");
            assert_eq!((a, b), (2, "b"));
        }
    }

    #[test]
    #[should_panic(expected = "helper")]
    fn join_resumes_the_helper_panic() {
        let _ = join(true, || panic!("helper"), || 1);
    }
}
