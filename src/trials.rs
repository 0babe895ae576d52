//! Independent trials run in parallel with reproducible seeds, and the `--shard I/N`
//! split of an experiment's trials over several jobs.

use rayon::iter::{IntoParallelIterator, ParallelIterator};
use std::fmt;
use std::str::FromStr;

/// The seed of trial `index` of an experiment seeded with `base`: `base + index`
/// (wrapping). The core expands every seed through SplitMix64, so neighbouring seeds
/// give unrelated streams.
pub fn trial_seed(base: u64, index: usize) -> u64 {
    base.wrapping_add(index as u64)
}

/// Runs `run(i)` for every `i` in `0..count` on a local rayon thread pool and returns the
/// results in index order, whatever order the trials finish in. `on_done()` is called
/// after each trial, from the thread that finished it (for progress output).
///
/// The pool has `threads` threads, but never more than `count` (an idle thread would
/// only cost its stack) and at least one; it is dropped on return, and rayon's global
/// pool is not used. With one thread the trials run one after another in index order.
/// Every trial's result depends on its index alone, so the thread count changes no
/// number.
///
/// # Panics
/// When the operating system refuses to start the threads, and when `run` or `on_done`
/// panics (the panic is passed on once the other trials have stopped).
pub fn run_parallel<T, F, P>(count: usize, threads: usize, run: F, on_done: P) -> Vec<T>
where
    T: Send,
    F: Fn(usize) -> T + Sync,
    P: Fn() + Sync,
{
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.clamp(1, count.max(1)))
        .thread_name(|i| format!("trial-{i}"))
        .build()
        .unwrap_or_else(|e| panic!("cannot start {threads} trial threads: {e}"));
    pool.install(|| {
        (0..count)
            .into_par_iter()
            .map(|i| {
                let value = run(i);
                on_done();
                value
            })
            .collect()
    })
}

/// The number of worker threads to use: the machine's available parallelism.
pub fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Shard `index` of `count` (`--shard I/N`): the trials whose index is `index` modulo
/// `count`, so `count` jobs with shards `0/N` … `N-1/N` run every trial exactly once.
///
/// Parsed from `I/N` with `0 <= I < N` ([`FromStr`]) and printed the same way
/// ([`fmt::Display`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    /// Shard `index` of `count`; `None` unless `index < count`.
    pub fn new(index: usize, count: usize) -> Option<Self> {
        (index < count).then_some(Self { index, count })
    }

    /// Whether trial `trial` belongs to this shard.
    pub fn contains(self, trial: usize) -> bool {
        trial % self.count == self.index
    }

    /// The name of this shard's record file, `records-I-of-N.jsonl`.
    pub fn records_file(self) -> String {
        format!("records-{}-of-{}.jsonl", self.index, self.count)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;

    /// `I/N` with whole numbers `0 <= I < N`, e.g. `0/4`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("'{s}' is not I/N (e.g. 0/4)"))?;
        let whole = |part: &str| {
            part.parse::<usize>()
                .map_err(|e| format!("'{part}' in '{s}' is not a whole number: {e}"))
        };
        let (index, count) = (whole(i)?, whole(n)?);
        Self::new(index, count).ok_or_else(|| format!("'{s}' needs 0 <= I < N"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;
    use std::sync::atomic::{AtomicUsize, Ordering};
    use std::time::Duration;

    #[test]
    fn results_come_back_in_order_when_early_trials_finish_last() {
        let finished = Mutex::new(Vec::new());
        let done = AtomicUsize::new(0);
        let out = run_parallel(
            12,
            3,
            |i| {
                // Trial 0 is the slowest, trial 11 the fastest.
                std::thread::sleep(Duration::from_millis(5 * (12 - i as u64)));
                finished.lock().unwrap().push(i);
                i * i
            },
            || {
                done.fetch_add(1, Ordering::Relaxed);
            },
        );
        assert_eq!(out, (0..12).map(|i| i * i).collect::<Vec<_>>());
        assert_eq!(done.load(Ordering::Relaxed), 12);
        assert_eq!(finished.into_inner().unwrap().len(), 12);
        assert!(run_parallel(0, 4, |i| i, || {}).is_empty());
    }

    #[test]
    fn one_thread_runs_the_trials_one_after_another() {
        let running = AtomicUsize::new(0);
        let started = Mutex::new(Vec::new());
        let caller = std::thread::current().id();
        let out = run_parallel(
            20,
            1,
            |i| {
                assert_eq!(
                    running.fetch_add(1, Ordering::SeqCst),
                    0,
                    "trial {i} overlaps"
                );
                assert_ne!(std::thread::current().id(), caller, "runs on the pool");
                started.lock().unwrap().push(i);
                std::thread::sleep(Duration::from_millis(1));
                running.fetch_sub(1, Ordering::SeqCst);
                i
            },
            || {},
        );
        assert_eq!(out, (0..20).collect::<Vec<_>>());
        assert_eq!(started.into_inner().unwrap(), out);
    }

    #[test]
    fn the_pool_has_the_requested_threads_up_to_the_trial_count() {
        let sizes =
            |count, threads| run_parallel(count, threads, |_| rayon::current_num_threads(), || {});
        assert_eq!(sizes(8, 2), [2; 8]);
        assert_eq!(sizes(3, 8), [3; 3]);
        assert_eq!(sizes(2, 0), [1; 2]);
    }

    #[test]
    fn shards_parse_split_and_print() {
        let s: Shard = "1/3".parse().unwrap();
        assert_eq!(s, Shard::new(1, 3).unwrap());
        assert_eq!(s.to_string(), "1/3");
        assert_eq!(s.records_file(), "records-1-of-3.jsonl");
        let mine: Vec<usize> = (0..8).filter(|&i| s.contains(i)).collect();
        assert_eq!(mine, [1, 4, 7]);
        for bad in ["3/2", "2/2", "0/0", "1", "a/2", "1/b", "-1/2", "1/2/3", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
        assert_eq!(
            "3/2".parse::<Shard>().unwrap_err(),
            "'3/2' needs 0 <= I < N"
        );
    }
}
