//! Process CPU time, for timing on a loaded machine: wall time also counts
//! the time other processes held the cores, CPU time does not (cache
//! sharing with them still slows the code).
//!
//! Read from `/proc/self/task/*/schedstat` (every thread's time on a CPU,
//! in ns): threads that have exited are not counted, and idle rayon
//! workers spin briefly between jobs, which counts, so for several threads
//! it slightly overstates the work.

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

    #[test]
    fn cpu_time_never_runs_backwards() {
        let Some(t0) = process_cpu_ns() else {
            return; // no /proc: nothing to read
        };
        let t1 = process_cpu_ns().unwrap_or(0);
        assert!(t1 >= t0, "{t0} ns then {t1} ns");
        assert!(process_cpu_seconds().is_some_and(|s| s >= t0 as f64 * 1e-9));
    }
}
