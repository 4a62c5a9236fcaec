//! Process CPU time, for timing on a loaded machine: wall time also counts
//! the time other processes held the cores, CPU time does not (cache
//! sharing with them still slows the code).
//!
//! Read from `/proc/self/task/*/schedstat` (every thread's time on a CPU,
//! in ns): threads that have exited are not counted, so a reading can be
//! smaller than an earlier one when a thread exits in between; compare
//! readings across a span in which the process's threads live on (a rayon
//! pool does). Idle rayon workers spin briefly between jobs, which counts,
//! so for several threads it slightly overstates the work.

/// CPU time of this process so far [ns]; `None` where `/proc` has no
/// schedstat (not Linux).
pub fn process_cpu_ns() -> Option<u64> {
    let ns: Vec<u64> = std::fs::read_dir("/proc/self/task")
        .ok()?
        .filter_map(|t| std::fs::read_to_string(t.ok()?.path().join("schedstat")).ok())
        .filter_map(|s| s.split_whitespace().next()?.parse().ok())
        .collect();
    (!ns.is_empty()).then(|| ns.iter().sum())
}

/// CPU time of this process so far [s]; `None` where `/proc` has no
/// schedstat.
pub fn process_cpu_seconds() -> Option<f64> {
    process_cpu_ns().map(|ns| ns as f64 * 1e-9)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// This thread's CPU time [ns].
    fn own_ns() -> Option<u64> {
        let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
        s.split_whitespace().next()?.parse().ok()
    }

    #[test]
    fn the_process_clock_counts_this_threads_time() {
        let Some(own0) = own_ns() else {
            return; // no /proc: nothing to read
        };
        // run until this thread has 5 ms more on a CPU (it counts only
        // while it runs, so the loop ends on any load)
        let mut x = 0u64;
        let mut own1 = own0;
        while own1 < own0 + 5_000_000 {
            for k in 0..10_000u64 {
                x = std::hint::black_box(x.wrapping_mul(6364136223846793005).wrapping_add(k));
            }
            own1 = own_ns().unwrap_or(u64::MAX);
        }
        // the sum over the live threads holds this one's time, read later:
        // other test threads may exit meanwhile, so no bound from above
        let total = process_cpu_ns().unwrap_or(0);
        assert!(total >= own1, "process {total} ns, this thread {own1} ns");
        assert!(process_cpu_seconds().is_some_and(|s| s >= own1 as f64 * 1e-9));
    }
}
