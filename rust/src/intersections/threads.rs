//! How many threads the bulk queries use.

/// Number of threads for a bulk query over `work` items: 2 when the machine has 2 or more
/// cores and `work >= min_work`, else 1. Results never depend on it.
pub(crate) fn worker_threads(work: usize, min_work: usize) -> usize {
    if work < min_work {
        return 1;
    }
    std::thread::available_parallelism()
        .map(|n| n.get().min(2))
        .unwrap_or(1)
}
