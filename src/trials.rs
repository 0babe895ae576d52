//! Independent trials run in parallel with reproducible seeds, and the `--shard I/N`
//! split of an experiment's trials over several jobs.

use rayon::iter::{IndexedParallelIterator, IntoParallelIterator, ParallelIterator};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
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
        // Every trial its own task: without the cap, rayon folds runs of neighbouring
        // trials sequentially in one piece, which cannot be stolen, so a thread that
        // finished its share sat idle while the other ran the rest (Table 3 used 0.93 of
        // 2 cores). The results are collected in index order either way.
        (0..count)
            .into_par_iter()
            .with_max_len(1)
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
/// ([`fmt::Display`]); record files hold it as that string.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub struct Shard {
    index: usize,
    count: usize,
}

impl Shard {
    /// Shard `index` of `count`; `None` unless `index < count`.
    pub fn new(index: usize, count: usize) -> Option<Self> {
        (index < count).then_some(Self { index, count })
    }

    /// The whole experiment as one shard, `0/1`: what a record file without a shard tag
    /// holds.
    pub const WHOLE: Self = Self { index: 0, count: 1 };

    /// `I`, in `0..N`.
    pub fn index(self) -> usize {
        self.index
    }

    /// `N`, at least 1.
    pub fn count(self) -> usize {
        self.count
    }

    /// Whether trial `trial` belongs to this shard.
    pub fn contains(self, trial: usize) -> bool {
        trial % self.count == self.index
    }

    /// The trials of an experiment of `trials` trials that this shard runs, in order.
    pub fn trials(self, trials: usize) -> impl Iterator<Item = usize> {
        (self.index..trials).step_by(self.count)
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

impl Serialize for Shard {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de> Deserialize<'de> for Shard {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        String::deserialize(d)?
            .parse()
            .map_err(serde::de::Error::custom)
    }
}

/// What a merge knows of one record file: its shard, the trial count of the experiment
/// it belongs to, the settings it was made with, and the trials it holds completely.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ShardPart {
    /// The file's shard ([`Shard::WHOLE`] for a file without a shard tag).
    pub shard: Shard,
    /// Trials of the whole experiment.
    pub total: usize,
    /// The settings that must agree between shards, as (name, value) pairs in a fixed
    /// order (the total is compared separately).
    pub settings: Vec<(&'static str, String)>,
    /// The indices of the trials the file holds, in any order; a trial held twice is
    /// listed twice.
    pub trials: Vec<usize>,
}

/// Why record files are not the complete set of shards of one experiment. Files are
/// numbered from 0 in the order given to the merge; messages count from 1.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ShardSetError {
    /// No record files.
    Empty,
    /// Two files belong to splits into different numbers of shards (a file without a
    /// shard tag is a whole run, `0/1`).
    Counts {
        /// The first file's shard.
        first: Shard,
        /// The position of the file that differs.
        file: usize,
        /// Its shard.
        other: Shard,
    },
    /// A file was made with other settings than the first file.
    Settings {
        /// The position of the file that differs.
        file: usize,
        /// Its shard.
        shard: Shard,
        /// The setting's name as the record header spells it.
        field: &'static str,
        /// The first file's value.
        first: String,
        /// This file's value.
        found: String,
    },
    /// Shards of the split are absent or given more than once.
    Incomplete {
        /// `N`, the shards of the split.
        count: usize,
        /// Shard indices no file holds, ascending.
        missing: Vec<usize>,
        /// Shard indices more than one file holds, ascending.
        repeated: Vec<usize>,
    },
    /// A file's trials are not its shard's (`I`, `I + N`, … below the total).
    Trials {
        /// The file's shard.
        shard: Shard,
        /// Trials of the shard the file lacks, ascending.
        missing: Vec<usize>,
        /// Trials the file holds that are not the shard's, or holds twice, ascending.
        unexpected: Vec<usize>,
    },
    /// A file holds some of a trial's records but not all of them (or one twice).
    PartialTrial {
        /// The file's shard.
        shard: Shard,
        /// The trial.
        trial: usize,
        /// What is absent or repeated.
        what: String,
    },
}

/// `items` joined by ", ".
fn list<T: fmt::Display>(items: impl IntoIterator<Item = T>) -> String {
    items
        .into_iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join(", ")
}

impl fmt::Display for ShardSetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Empty => write!(f, "no record files to merge"),
            Self::Counts { first, file, other } => write!(
                f,
                "record file 1 is shard {first} but record file {} is shard {other}: \
                 they belong to splits into {} and {} shards (a file without a shard tag \
                 is a whole run, 0/1)",
                file + 1,
                first.count,
                other.count
            ),
            Self::Settings {
                file,
                shard,
                field,
                first,
                found,
            } => write!(
                f,
                "record file {} (shard {shard}) has {field} = {found} but record file 1 \
                 has {field} = {first}: the shards come from different runs",
                file + 1
            ),
            Self::Incomplete {
                count,
                missing,
                repeated,
            } => {
                let n = *count;
                let names = |v: &[usize]| list(v.iter().map(|&i| format!("{i}/{n}")));
                write!(f, "incomplete set of {n} shards:")?;
                if let [i] = missing[..] {
                    write!(
                        f,
                        " missing {i}/{n} (rerun --shard {i}/{n} with the other flags unchanged)"
                    )?;
                } else if !missing.is_empty() {
                    write!(
                        f,
                        " missing {} (rerun each with --shard I/{n} and the other flags unchanged)",
                        names(missing)
                    )?;
                }
                if !missing.is_empty() && !repeated.is_empty() {
                    f.write_str(";")?;
                }
                if !repeated.is_empty() {
                    write!(f, " given more than once: {}", names(repeated))?;
                }
                Ok(())
            }
            Self::Trials {
                shard,
                missing,
                unexpected,
            } => {
                write!(f, "the record file of shard {shard}")?;
                if !missing.is_empty() {
                    write!(f, " lacks trials {}", list(missing))?;
                }
                if !missing.is_empty() && !unexpected.is_empty() {
                    f.write_str(" and")?;
                }
                if !unexpected.is_empty() {
                    write!(
                        f,
                        " holds trials {} that are not its own or appear twice",
                        list(unexpected)
                    )?;
                }
                Ok(())
            }
            Self::PartialTrial { shard, trial, what } => write!(
                f,
                "the record file of shard {shard} holds part of trial {trial}: {what}"
            ),
        }
    }
}

impl std::error::Error for ShardSetError {}

/// Checks that `parts` are each shard `0/N` … `N-1/N` of one experiment exactly once,
/// made with the same settings, each holding exactly its own trials. Checks run in that
/// order (split, settings, shard set, trials), and the first that fails is reported.
///
/// # Errors
/// The [`ShardSetError`] of the first check that fails.
pub fn check_shard_set(parts: &[ShardPart]) -> Result<(), ShardSetError> {
    let first = parts.first().ok_or(ShardSetError::Empty)?;
    let n = first.shard.count;
    if let Some((file, p)) = parts.iter().enumerate().find(|(_, p)| p.shard.count != n) {
        return Err(ShardSetError::Counts {
            first: first.shard,
            file,
            other: p.shard,
        });
    }
    let with_total = |p: &ShardPart| {
        let mut s = vec![("trials", p.total.to_string())];
        s.extend(p.settings.iter().cloned());
        s
    };
    let reference = with_total(first);
    for (file, p) in parts.iter().enumerate().skip(1) {
        let mine = with_total(p);
        if let Some(((field, a), (_, b))) = reference.iter().zip(&mine).find(|(a, b)| a != b) {
            return Err(ShardSetError::Settings {
                file,
                shard: p.shard,
                field,
                first: a.clone(),
                found: b.clone(),
            });
        }
    }
    let mut held = vec![0_usize; n];
    for p in parts {
        held[p.shard.index] += 1;
    }
    let which =
        |keep: fn(usize) -> bool| -> Vec<usize> { (0..n).filter(|&i| keep(held[i])).collect() };
    let (missing, repeated) = (which(|k| k == 0), which(|k| k > 1));
    if !missing.is_empty() || !repeated.is_empty() {
        return Err(ShardSetError::Incomplete {
            count: n,
            missing,
            repeated,
        });
    }
    for p in parts {
        let mut have = p.trials.clone();
        have.sort_unstable();
        let want: Vec<usize> = p.shard.trials(p.total).collect();
        let missing: Vec<usize> = want
            .iter()
            .copied()
            .filter(|t| have.binary_search(t).is_err())
            .collect();
        let mut unexpected: Vec<usize> = have
            .windows(2)
            .filter(|w| w[0] == w[1])
            .map(|w| w[0])
            .chain(
                have.iter()
                    .copied()
                    .filter(|t| !p.shard.contains(*t) || *t >= p.total),
            )
            .collect();
        unexpected.sort_unstable();
        unexpected.dedup();
        if !missing.is_empty() || !unexpected.is_empty() {
            return Err(ShardSetError::Trials {
                shard: p.shard,
                missing,
                unexpected,
            });
        }
    }
    Ok(())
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
