//! Running the independent parts of a stage at the same time, only when they are large.
//!
//! A helper thread costs little on an idle machine (tens of microseconds) but, on a loaded
//! one, its first time slice can come milliseconds later, while the calling thread waits
//! for it: a 2,000-sample sketch then spent most of its time in such waits (measured with
//! `benches/delaunay_floor.py` at load average 13 on 2 cores). So the stages split work
//! over threads only above a size where the work itself takes milliseconds, and use as
//! many threads as the machine has ([`max_threads`]), never a fixed number. Results never
//! depend on the number of threads: the parts are independent and their results are put
//! together in a fixed order.

use std::ops::Range;

/// The most threads a stage uses ([`crate::parallel::max_threads`]: `ALPHACONTOURS_THREADS`
/// or the machine's available parallelism).
pub fn max_threads() -> usize {
    crate::parallel::max_threads()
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
    std::thread::scope(|sc| {
        let h = sc.spawn(a);
        let rb = b();
        match h.join() {
            Ok(ra) => (ra, rb),
            Err(e) => std::panic::resume_unwind(e),
        }
    })
}

/// `f` on `0..n` cut into contiguous chunks, one per thread (at most [`max_threads`], and
/// one chunk per `min_chunk` items at least), the first on the calling thread; the
/// results in chunk order. With one chunk, `f(0..n)` on the calling thread.
pub fn map_chunks<R: Send>(
    n: usize,
    min_chunk: usize,
    f: impl Fn(Range<usize>) -> R + Sync,
) -> Vec<R> {
    let threads = (n / min_chunk.max(1)).clamp(1, max_threads());
    if threads == 1 {
        return vec![f(0..n)];
    }
    let bounds: Vec<usize> = (0..=threads).map(|k| n * k / threads).collect();
    std::thread::scope(|sc| {
        let f = &f;
        let handles: Vec<_> = bounds[1..]
            .windows(2)
            .map(|w| {
                let r = w[0]..w[1];
                sc.spawn(move || f(r))
            })
            .collect();
        let mut out = Vec::with_capacity(threads);
        out.push(f(bounds[0]..bounds[1]));
        for h in handles {
            match h.join() {
                Ok(r) => out.push(r),
                Err(e) => std::panic::resume_unwind(e),
            }
        }
        out
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_cover_in_order() {
        for n in [0usize, 1, 7, 100, 1001] {
            for min_chunk in [1usize, 10, 1000] {
                let parts = map_chunks(n, min_chunk, |r| r.collect::<Vec<_>>());
                assert_eq!(parts.concat(), (0..n).collect::<Vec<_>>());
                assert!(parts.len() <= max_threads().max(1));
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
}
