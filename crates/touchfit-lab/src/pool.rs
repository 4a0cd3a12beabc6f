//! The worker threads of a demo or a sweep: how many a caller may ask for, checked here so
//! that a library caller meets the same bound as the command line.

use crate::LabError;

/// Most simulations at once: far above the cores of any one machine (each simulation is one
/// thread); a larger request spent a minute creating threads (`--jobs 100000`).
pub const MAX_JOBS: usize = 256;

/// A rayon pool of `jobs` threads (`None`: one per core), `jobs` within [1, [`MAX_JOBS`]].
pub fn worker_pool(jobs: Option<usize>) -> Result<rayon::ThreadPool, LabError> {
    let n = jobs.unwrap_or_else(rayon::current_num_threads).max(1);
    if let Some(j) = jobs.filter(|j| !(1..=MAX_JOBS).contains(j)) {
        return Err(LabError::Argument {
            argument: "--jobs",
            message: format!("must be in [1, {MAX_JOBS}], found {j}"),
        });
    }
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .map_err(|e| LabError::Argument {
            argument: "--jobs",
            message: format!("cannot start {n} worker threads: {e}"),
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pool_has_the_threads_asked_for_within_the_bound() {
        assert_eq!(worker_pool(Some(3)).unwrap().current_num_threads(), 3);
        assert!(worker_pool(None).unwrap().current_num_threads() >= 1);
        for bad in [0, MAX_JOBS + 1, 100_000] {
            let e = worker_pool(Some(bad)).unwrap_err().to_string();
            assert!(e.contains("--jobs") && e.contains(&bad.to_string()), "{e}");
        }
    }
}
