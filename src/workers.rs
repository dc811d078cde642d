//! The render's worker threads: a rayon pool, each thread pinned to a CPU of its own
//! when the pool has exactly one thread per CPU the process may run on.
//!
//! Why pin. A worker that waits for work sleeps, and is woken when another pushes
//! some. Linux places a woken thread on an idle CPU when it sees one; in a virtual
//! machine, where an idle CPU is halted and likely reads as preempted, the woken
//! worker can be queued behind the busy thread that woke it until the next load
//! balancing moves it: a few milliseconds, most of a short render. On the benchmark machine (a
//! KVM guest, 2 CPUs) the second worker of an unpinned pool started 1.5–4.7 ms late
//! in about one render in five, and a pinned pool started both within 0.1 ms
//! (docs/benchmarks.md, "Worker threads pinned to CPUs").
//!
//! When not to. A pool smaller than the CPUs it may use is left to the scheduler: it
//! cannot know which CPUs are free, and two such renders pinned to the same CPUs
//! would share them while others idle. A larger pool is not pinned either. Nor is a
//! pool when pinning is turned off (`--no-pin`), or off Linux.

/// A render's thread pool, and the CPUs its workers are pinned to, thread i to
/// `cpus[i]` (empty when they are not pinned).
pub struct Workers {
    pub pool: rayon::ThreadPool,
    pub cpus: Vec<usize>,
}

/// A pool of `threads` workers (the CPUs the process may use, when None), each with
/// a stack of `stack` bytes, pinned when `pin` allows and the pool has one thread
/// per usable CPU.
pub fn workers(threads: Option<usize>, stack: usize, pin: bool) -> Result<Workers, rayon::ThreadPoolBuildError> {
    let mut builder = rayon::ThreadPoolBuilder::new().stack_size(stack);
    if let Some(n) = threads {
        builder = builder.num_threads(n);
    }
    let pool = builder.build()?;
    // Counted on the pool as built: rayon's default counts a cgroup's CPU quota
    // (and RAYON_NUM_THREADS), so it may be fewer than the usable CPUs.
    let usable = usable_cpus();
    if !pin || pool.current_num_threads() != usable.len() {
        return Ok(Workers { pool, cpus: Vec::new() });
    }
    // Pinning is a hint: a CPU that cannot be had leaves its worker free, and then
    // the pool is reported unpinned.
    let pinned = pool.broadcast(|ctx| pin_current_thread(usable[ctx.index()]).is_ok());
    let cpus = if pinned.iter().all(|&p| p) { usable } else { Vec::new() };
    Ok(Workers { pool, cpus })
}

/// The CPUs this process may run on, ascending (its affinity mask), or none where
/// that cannot be read.
#[cfg(target_os = "linux")]
pub fn usable_cpus() -> Vec<usize> {
    use nix::sched::{CpuSet, sched_getaffinity};
    match sched_getaffinity(nix::unistd::Pid::from_raw(0)) {
        Ok(set) => (0..CpuSet::count())
            .filter(|&c| set.is_set(c).unwrap_or(false))
            .collect(),
        Err(_) => Vec::new(),
    }
}

#[cfg(not(target_os = "linux"))]
pub fn usable_cpus() -> Vec<usize> {
    Vec::new()
}

#[cfg(target_os = "linux")]
fn pin_current_thread(cpu: usize) -> nix::Result<()> {
    use nix::sched::{CpuSet, sched_setaffinity};
    let mut set = CpuSet::new();
    set.set(cpu)?;
    // Pid 0: the calling thread.
    sched_setaffinity(nix::unistd::Pid::from_raw(0), &set)
}

#[cfg(not(target_os = "linux"))]
fn pin_current_thread(_cpu: usize) -> Result<(), ()> {
    Err(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The CPUs each worker of `w` may run on, by thread index.
    fn masks(w: &Workers) -> Vec<Vec<usize>> {
        w.pool.broadcast(|_| usable_cpus())
    }

    #[test]
    fn a_pool_of_one_thread_per_usable_cpu_has_each_pinned_to_its_own() {
        let usable = usable_cpus();
        if usable.is_empty() {
            eprintln!("skipped: this system does not say which CPUs the process may use");
            return;
        }
        let w = workers(Some(usable.len()), 1 << 20, true).unwrap();
        assert_eq!(w.cpus, usable);
        let expected: Vec<Vec<usize>> = usable.iter().map(|&c| vec![c]).collect();
        assert_eq!(masks(&w), expected);
    }

    #[test]
    fn other_pools_are_left_to_the_scheduler() {
        let usable = usable_cpus();
        let mut cases = vec![(usable.len().max(1), false), (usable.len() + 1, true)];
        if usable.len() > 1 {
            cases.push((usable.len() - 1, true));
        }
        for (threads, pin) in cases {
            let w = workers(Some(threads), 1 << 20, pin).unwrap();
            assert!(w.cpus.is_empty(), "{threads} threads, pin {pin}");
            for mask in masks(&w) {
                assert_eq!(mask, usable, "{threads} threads, pin {pin}");
            }
        }
    }
}
