//! Independent trials run in parallel with reproducible seeds.

use std::sync::atomic::{AtomicUsize, Ordering};

/// The seed of trial `index` of an experiment seeded with `base`: `base + index`
/// (wrapping). The core expands every seed through SplitMix64, so neighbouring seeds
/// give unrelated streams.
pub fn trial_seed(base: u64, index: usize) -> u64 {
    base.wrapping_add(index as u64)
}

/// Runs `run(i)` for every `i` in `0..count` on up to `threads` threads and returns the
/// results in index order. `on_done(finished, count)` is called after each trial, from
/// the worker that finished it (for progress output).
pub fn run_parallel<T, F, P>(count: usize, threads: usize, run: F, on_done: P) -> Vec<T>
where
    T: Send,
    F: Fn(usize) -> T + Sync,
    P: Fn(usize, usize) + Sync,
{
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let mut slots: Vec<Option<T>> = (0..count).map(|_| None).collect();
    let results = std::sync::Mutex::new(&mut slots);
    std::thread::scope(|scope| {
        for _ in 0..threads.clamp(1, count.max(1)) {
            scope.spawn(|| {
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i >= count {
                        break;
                    }
                    let value = run(i);
                    results.lock().expect("a trial panicked")[i] = Some(value);
                    on_done(done.fetch_add(1, Ordering::Relaxed) + 1, count);
                }
            });
        }
    });
    slots
        .into_iter()
        .map(|s| s.expect("every trial ran"))
        .collect()
}

/// The number of worker threads to use: the machine's available parallelism.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn results_come_back_in_order() {
        let out = run_parallel(17, 3, |i| i * i, |_, _| {});
        assert_eq!(out, (0..17).map(|i| i * i).collect::<Vec<_>>());
    }
}
