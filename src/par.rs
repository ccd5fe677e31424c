//! Whether the engine may hand work to a second thread (the CSV rows, the filter's joints, the two feet's
//! features and SVM probabilities of long takes).
//!
//! `FOOTPLANT_THREADS=1` keeps everything on the calling thread. On a machine whose cores are all busy, a
//! helper thread first waits for its turn, and for the 5-50 ms pieces of a detection that wait can cost more
//! than the thread saves (docs/benchmarks.md measures both). Unset, or any other value: a second thread where
//! the work is long enough and the machine has more than one core.

use std::sync::OnceLock;

/// True when a second thread may be used.
pub fn parallel() -> bool {
    static P: OnceLock<bool> = OnceLock::new();
    *P.get_or_init(|| {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let asked = std::env::var("FOOTPLANT_THREADS")
            .ok()
            .and_then(|v| v.trim().parse::<usize>().ok());
        cores > 1 && asked != Some(1)
    })
}
