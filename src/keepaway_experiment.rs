//! The paper's Keepaway transfer experiments (§5.2, Tables 3–6) on the stand-alone
//! simulator ([`td_transfer::keepaway`]).
//!
//! **Protocol.** Per trial, each source task (3v2, 4v3 or 5v4 on 25 × 25 m) is trained once
//! with SMDP Sarsa keepers ([`crate::keepaway::train`]'s settings) and frozen after every
//! episode count a table asks for (so 800 and 1600 episodes of one trial share their
//! first 800 episodes, as a single learning run would). Then every condition of the table
//! learns the target task for `max_hours` simulated hours (no early stop, so any threshold
//! can be evaluated afterwards): no transfer, Value-Addition over all
//! `C(Kt−1, Ks−1)·C(Tt, Ts)` mappings with the mean-Q criterion (MM, the paper's method),
//! or Q-value reuse with the single nearest-agents mapping (NA, Table 6). Target keeper `i`
//! transfers from source keeper `i mod Ks`.
//!
//! **Time-to-threshold** ([`time_to_threshold`]): the simulated target-task time, in hours,
//! at the end of the first window of [`WINDOW`] consecutive episodes whose mean duration
//! exceeds the threshold. **Total time** adds the source's simulated training time. A run
//! whose window never exceeds the threshold within `max_hours` is *censored*: it is
//! reported with its run length (a lower bound) and counted, never dropped.
//!
//! **Thresholds.** Two settings are reported:
//! - *paper*: the paper's thresholds (4v3 9 s, 5v4 8.5 s, 6v5 8 s);
//! - *calibrated*: the threshold the no-transfer learners of this run reach, on average,
//!   after the paper's no-transfer time-to-threshold (13.38 h for 4v3, 26.30 h for 5v4,
//!   45.66 h for 6v5) — the mean over trials of the no-transfer 1000-episode moving average
//!   at that hour — so that learning without transfer is exactly as slow, in simulated
//!   hours, as on the paper's server. When `max_hours` is shorter than 4/3 of the paper's
//!   time, the calibration hour is `0.75 · max_hours` instead (a smaller-scale setting;
//!   [`Analysis::text`] prints the hour used).
//!
//! **Statistics.** Means and sample standard deviations over trials; paired t-tests
//! ([`paired_t_test`]) at 95 %, paired by trial (all conditions of a trial learn the target
//! from the same seed). Censored values enter the tests at their lower bound.
//!
//! **Seeds.** Trial `i` of base seed `b` has seed `t = b + i`
//! ([`crate::trials::trial_seed`]); a `Ks v Ts` source learns from
//! [`derive_seed`]`(t, 100 + 10·Ks + Ts)`, every target run from `derive_seed(t, 1)`.

use crate::keepaway::{TABLE_BITS, freeze, keeper_agents};
use crate::mc_transfer::derive_seed;
use crate::plot::{Plot, Series};
use crate::report::{Json, write_csv, write_json};
use crate::stats::paired_t_test;
use rand_core::SeedableRng;
use std::fmt::Write as _;
use std::path::Path;
use td_transfer::keepaway::learn::{KeepawayTiles, run_episode, run_episode_with};
use td_transfer::keepaway::mapping::{KeepawayMapping, mapping_pool, nearest_agents};
use td_transfer::keepaway::{KeepawayConfig, KeeperPolicy};
use td_transfer::mapping::InterTaskMapping;
use td_transfer::tiles::HashedTiles;
use td_transfer::transfer::{Criterion, FrozenQ, Transfer, TransferMethod};
use td_transfer::{Error, Xoshiro256PlusPlus};

/// Consecutive episodes averaged by the time-to-threshold criterion (the paper's 1000).
pub const WINDOW: usize = 1000;

/// How a target run uses its source.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    /// Plain SMDP Sarsa, no source.
    NoTransfer,
    /// Value-Addition (mean-Q) over every automatic mapping (the paper's method).
    MultipleMappings,
    /// Q-value reuse with the nearest-agents mapping only (Table 6's NA).
    NearestAgents,
}

impl Method {
    /// Short name for files and tables.
    pub fn name(&self) -> &'static str {
        match self {
            Method::NoTransfer => "none",
            Method::MultipleMappings => "MM",
            Method::NearestAgents => "NA",
        }
    }
}

/// One row of a table: a source task trained for some episodes and a method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Condition {
    /// Source task `(Ks, Ts)`; `None` without transfer.
    pub source: Option<(usize, usize)>,
    /// Source training episodes (0 without transfer).
    pub source_episodes: usize,
    /// How the source is used.
    pub method: Method,
    /// The paper's total time for this row, hours.
    pub paper_total_hours: f64,
}

impl Condition {
    /// E.g. `"3v2 1600 MM"` or `"no transfer"`.
    pub fn label(&self) -> String {
        match self.source {
            None => "no transfer".into(),
            Some((k, t)) => format!("{k}v{t} {} {}", self.source_episodes, self.method.name()),
        }
    }
}

/// One of the paper's Tables 3–6.
#[derive(Debug, Clone, PartialEq)]
pub struct TableSpec {
    /// 3, 4, 5 or 6.
    pub table: u8,
    /// Target task `(Kt, Tt)`.
    pub target: (usize, usize),
    /// The paper's threshold, seconds.
    pub paper_threshold: f64,
    /// The paper's no-transfer time-to-threshold, simulated hours.
    pub paper_no_transfer_hours: f64,
    /// Rows; the first is no transfer.
    pub conditions: Vec<Condition>,
}

fn row(source: (usize, usize), episodes: usize, method: Method, paper: f64) -> Condition {
    Condition {
        source: Some(source),
        source_episodes: episodes,
        method,
        paper_total_hours: paper,
    }
}

/// The specification of Table `table` (3–6); `None` otherwise.
pub fn table_spec(table: u8) -> Option<TableSpec> {
    let none = |paper| Condition {
        source: None,
        source_episodes: 0,
        method: Method::NoTransfer,
        paper_total_hours: paper,
    };
    let mm = Method::MultipleMappings;
    let (target, threshold, nt, rest): (_, _, f64, Vec<Condition>) = match table {
        3 => (
            (4, 3),
            9.0,
            13.38,
            [
                (100, 13.30),
                (200, 12.82),
                (400, 12.80),
                (800, 12.01),
                (1600, 8.21),
                (2500, 12.44),
                (3200, 14.95),
            ]
            .into_iter()
            .map(|(e, p)| row((3, 2), e, mm, p))
            .collect(),
        ),
        4 => (
            (5, 4),
            8.5,
            26.30,
            vec![
                row((3, 2), 1600, mm, 20.27),
                row((3, 2), 2500, mm, 17.31),
                row((3, 2), 3200, mm, 15.60),
                row((4, 3), 4000, mm, 17.59),
                row((4, 3), 6000, mm, 21.58),
            ],
        ),
        5 => (
            (6, 5),
            8.0,
            45.66,
            vec![
                row((3, 2), 1600, mm, 36.50),
                row((3, 2), 3200, mm, 14.67),
                row((4, 3), 4000, mm, 40.86),
                row((5, 4), 3500, mm, 50.55),
                // In the text, not in the paper's table: no paper number.
                row((5, 4), 8000, mm, f64::NAN),
            ],
        ),
        6 => (
            (4, 3),
            9.0,
            13.38,
            [
                (800, 15.52, 12.01),
                (1600, 16.92, 8.21),
                (2500, 18.63, 12.44),
            ]
            .into_iter()
            .flat_map(|(e, na, m)| {
                [
                    row((3, 2), e, Method::NearestAgents, na),
                    row((3, 2), e, mm, m),
                ]
            })
            .collect(),
        ),
        _ => return None,
    };
    let mut conditions = vec![none(nt)];
    conditions.extend(rest);
    Some(TableSpec {
        table,
        target,
        paper_threshold: threshold,
        paper_no_transfer_hours: nt,
        conditions,
    })
}

/// Time-to-threshold in hours: the cumulated duration of episodes `0..=j` for the first
/// `j ≥ window − 1` whose last `window` episodes (`cycles` of 100 ms each) have a mean
/// duration strictly above `threshold` seconds; `None` if there is none.
pub fn time_to_threshold(cycles: &[u32], threshold: f64, window: usize) -> Option<f64> {
    let window = window.max(1);
    let (mut total, mut sum) = (0u64, 0u64);
    for (j, &c) in cycles.iter().enumerate() {
        total += u64::from(c);
        sum += u64::from(c);
        if j >= window {
            sum -= u64::from(cycles[j - window]);
        }
        if j + 1 >= window && sum as f64 * 0.1 / window as f64 > threshold {
            return Some(total as f64 * 0.1 / 3600.0);
        }
    }
    None
}

/// Cumulated hours and the moving average (seconds) over the last `≤ window` episodes,
/// one point per episode.
pub fn moving_average(cycles: &[u32], window: usize) -> Vec<(f64, f64)> {
    let window = window.max(1);
    let (mut total, mut sum) = (0u64, 0u64);
    let mut out = Vec::with_capacity(cycles.len());
    for (j, &c) in cycles.iter().enumerate() {
        total += u64::from(c);
        sum += u64::from(c);
        if j >= window {
            sum -= u64::from(cycles[j - window]);
        }
        let n = (j + 1).min(window) as f64;
        out.push((total as f64 * 0.1 / 3600.0, sum as f64 * 0.1 / n));
    }
    out
}

/// The moving average of `curve` ([`moving_average`]) at hour `h`: the last point at or
/// before `h` (NaN before the first).
pub fn curve_at(curve: &[(f64, f64)], h: f64) -> f64 {
    let i = curve.partition_point(|p| p.0 <= h);
    if i == 0 { f64::NAN } else { curve[i - 1].1 }
}

/// A frozen source after some training.
#[derive(Debug, Clone, PartialEq)]
pub struct SourceRecord {
    /// Trial index.
    pub trial: usize,
    /// `(Ks, Ts)`.
    pub task: (usize, usize),
    /// Training episodes.
    pub episodes: usize,
    /// Simulated training time, hours.
    pub hours: f64,
    /// Mean duration of the last `min(episodes, 1000)` training episodes, seconds.
    pub performance: f64,
}

/// One target run: every episode's duration in cycles.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRecord {
    /// Trial index.
    pub trial: usize,
    /// Index into [`TableSpec::conditions`].
    pub condition: usize,
    /// Episode durations, cycles of 100 ms.
    pub cycles: Vec<u32>,
}

/// Everything a (sharded) run produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Records {
    /// Table 3–6.
    pub table: u8,
    /// Base seed.
    pub seed: u64,
    /// Trials of the whole experiment (a shard holds some of them).
    pub trials: usize,
    /// Length of every target run, simulated hours.
    pub max_hours: f64,
    /// Frozen sources.
    pub sources: Vec<SourceRecord>,
    /// Target runs.
    pub runs: Vec<RunRecord>,
}

type Frozen = Vec<FrozenQ<Vec<f64>>>;

/// Frozen source keepers and their task `(Ks, Ts)`.
pub type Source<'a> = (&'a [FrozenQ<Vec<f64>>], (usize, usize));

/// One target keeper's transfer: its frozen source keeper and the mapping pool.
pub type KeeperTransfer<'a> =
    Transfer<&'a FrozenQ<Vec<f64>>, Vec<InterTaskMapping<KeepawayMapping>>, KeepawayMapping>;

/// Trains a `task` source from `seed` and freezes it after each of `checkpoints`
/// (increasing episode counts).
///
/// # Errors
/// The simulator's and learners' errors.
pub fn train_source(
    task: (usize, usize),
    checkpoints: &[usize],
    seed: u64,
) -> Result<Vec<(usize, f64, f64, Frozen)>, Error> {
    let config = KeepawayConfig::new(task.0, task.1).with_policy(KeeperPolicy::Learning);
    let mut sim = td_transfer::keepaway::Keepaway::new(config)?;
    let tiles = KeepawayTiles::new(task.0, task.1)?;
    let mut indexer = HashedTiles::new(TABLE_BITS)?;
    let mut agents = keeper_agents(task.0, task.1)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut cycles: Vec<u32> = Vec::new();
    let mut out = Vec::new();
    for &cp in checkpoints {
        while cycles.len() < cp {
            cycles.push(run_episode(&mut sim, &mut agents, &tiles, &mut indexer, &mut rng)?.cycles);
        }
        let hours = cycles.iter().map(|&c| f64::from(c)).sum::<f64>() * 0.1 / 3600.0;
        let last = &cycles[cp.saturating_sub(WINDOW)..];
        let perf = last.iter().map(|&c| f64::from(c)).sum::<f64>() * 0.1 / last.len().max(1) as f64;
        out.push((cp, hours, perf, freeze(&agents, task.0, task.1)?));
    }
    Ok(out)
}

/// Learns `target` for `max_hours` simulated hours from `seed`, using `source` (frozen
/// keepers of a `(Ks, Ts)` task) as `method` says; returns the episode durations in cycles.
///
/// # Errors
/// The simulator's, learners' and transfer's errors.
pub fn target_run(
    target: (usize, usize),
    source: Option<Source<'_>>,
    method: Method,
    max_hours: f64,
    seed: u64,
) -> Result<Vec<u32>, Error> {
    let mut observer = Observer {
        on_offsets: &mut |_| {},
        after_episode: &mut |_, _| {},
    };
    target_run_observed(target, source, method, max_hours, seed, &mut observer)
}

/// What [`target_run_observed`] reports while it runs.
pub struct Observer<'o> {
    /// Called with the offsets (seconds, one per target action, hold first) that a
    /// keeper's transfer added at a decision; not called where it added none.
    pub on_offsets: &'o mut dyn FnMut(&[f64]),
    /// Called after every episode with the simulated cycles learnt so far and the keepers'
    /// transfers (empty without transfer; keeper `i`'s is `transfers[i]`, whose
    /// [`Transfer::usage`] counts the mappings it chose).
    pub after_episode: &'o mut dyn FnMut(u64, &[KeeperTransfer<'_>]),
}

impl std::fmt::Debug for Observer<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Observer").finish_non_exhaustive()
    }
}

/// [`target_run`], reporting to `observer`. Observing does not change the run: the same
/// seed gives the same episodes.
///
/// # Errors
/// As [`target_run`].
pub fn target_run_observed(
    target: (usize, usize),
    source: Option<Source<'_>>,
    method: Method,
    max_hours: f64,
    seed: u64,
    observer: &mut Observer<'_>,
) -> Result<Vec<u32>, Error> {
    let (k, t) = target;
    let config = KeepawayConfig::new(k, t).with_policy(KeeperPolicy::Learning);
    let mut sim = td_transfer::keepaway::Keepaway::new(config)?;
    let tiles = KeepawayTiles::new(k, t)?;
    let mut indexer = HashedTiles::new(TABLE_BITS)?;
    let mut agents = keeper_agents(k, t)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut mapping_rng = Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
    let limit = (max_hours * 36_000.0) as u64;
    let mut cycles = Vec::new();
    let mut total = 0u64;
    let mut transfers: Vec<KeeperTransfer<'_>> = Vec::new();
    if let (Some((frozen, src)), false) = (source, method == Method::NoTransfer) {
        let (pool, tm): (Vec<_>, _) = match method {
            Method::NearestAgents => (
                vec![nearest_agents(target, src)?],
                TransferMethod::QValueReuse { mapping: 0 },
            ),
            _ => (
                mapping_pool(target, src)?.iter().copied().collect(),
                TransferMethod::ValueAddition(Criterion::MeanQ),
            ),
        };
        for i in 0..k {
            transfers.push(Transfer::new(tm, &frozen[i % frozen.len()], pool.clone())?);
        }
    }
    let mut positions = vec![0.0; 2 * (k + t)];
    while total < limit {
        let e = if transfers.is_empty() {
            run_episode(&mut sim, &mut agents, &tiles, &mut indexer, &mut rng)?
        } else {
            run_episode_with(
                &mut sim,
                &mut agents,
                &tiles,
                &mut indexer,
                &mut rng,
                |sim, keeper, out| {
                    sim.positions(keeper, &mut positions)?;
                    let used = transfers[keeper].offsets(&positions, &mut mapping_rng, out)?;
                    if used.is_some() {
                        (observer.on_offsets)(out);
                    }
                    Ok(used.is_some())
                },
            )?
        };
        total += u64::from(e.cycles);
        cycles.push(e.cycles);
        (observer.after_episode)(total, &transfers);
    }
    Ok(cycles)
}

/// The source tasks of `spec` with the increasing episode counts each needs.
pub fn source_checkpoints(spec: &TableSpec) -> Vec<((usize, usize), Vec<usize>)> {
    let mut out: Vec<((usize, usize), Vec<usize>)> = Vec::new();
    for c in &spec.conditions {
        if let Some(task) = c.source {
            match out.iter_mut().find(|(t, _)| *t == task) {
                Some((_, eps)) => eps.push(c.source_episodes),
                None => out.push((task, vec![c.source_episodes])),
            }
        }
    }
    for (_, eps) in &mut out {
        eps.sort_unstable();
        eps.dedup();
    }
    out
}

/// The frozen sources of some trials of a table ([`train_sources`]).
#[derive(Debug, Clone)]
pub struct TrainedSources {
    /// One record per (trial, task, episode count).
    pub records: Vec<SourceRecord>,
    frozen: Vec<(usize, (usize, usize), usize, Frozen)>,
}

impl TrainedSources {
    /// The source of `condition` in trial `trial`: `None` without transfer.
    ///
    /// # Panics
    /// If that source was not trained (the trial or condition is not of this table).
    pub fn source(&self, trial: usize, condition: &Condition) -> Option<Source<'_>> {
        condition.source.map(|task| {
            let f = self
                .frozen
                .iter()
                .find(|f| f.0 == trial && f.1 == task && f.2 == condition.source_episodes)
                .expect("every source was trained");
            (f.3.as_slice(), task)
        })
    }
}

/// Trains and freezes the sources that `trials` (trial indices) of `spec` need, on
/// `threads` threads; `on_done` is called after each source task of each trial.
///
/// # Errors
/// The first error of any job.
pub fn train_sources(
    spec: &TableSpec,
    seed: u64,
    trials: &[usize],
    threads: usize,
    on_done: &(dyn Fn() + Sync),
) -> Result<TrainedSources, Error> {
    let tasks = source_checkpoints(spec);
    let jobs: Vec<(usize, usize)> = trials
        .iter()
        .flat_map(|&tr| (0..tasks.len()).map(move |s| (tr, s)))
        .collect();
    let trained = crate::trials::run_parallel(
        jobs.len(),
        threads,
        |j| {
            let (tr, s) = jobs[j];
            let (task, ref eps) = tasks[s];
            let ts = crate::trials::trial_seed(seed, tr);
            train_source(
                task,
                eps,
                derive_seed(ts, 100 + 10 * task.0 as u64 + task.1 as u64),
            )
        },
        |_, _| on_done(),
    );
    let mut out = TrainedSources {
        records: Vec::new(),
        frozen: Vec::new(),
    };
    for (j, r) in trained.into_iter().enumerate() {
        let (tr, s) = jobs[j];
        for (episodes, hours, performance, f) in r? {
            out.records.push(SourceRecord {
                trial: tr,
                task: tasks[s].0,
                episodes,
                hours,
                performance,
            });
            out.frozen.push((tr, tasks[s].0, episodes, f));
        }
    }
    Ok(out)
}

/// The seed of every target run of trial `trial` (all conditions share it, which pairs
/// the t-tests).
pub fn target_seed(seed: u64, trial: usize) -> u64 {
    derive_seed(crate::trials::trial_seed(seed, trial), 1)
}

/// Runs `trials` (trial indices) of `spec` on `threads` threads: the sources first, then
/// every target run; `on_done` is called after each job (sources and runs).
///
/// # Errors
/// The first error of any job.
pub fn run_trials(
    spec: &TableSpec,
    seed: u64,
    trials: &[usize],
    max_hours: f64,
    threads: usize,
    on_done: &(dyn Fn() + Sync),
) -> Result<(Vec<SourceRecord>, Vec<RunRecord>), Error> {
    let sources = train_sources(spec, seed, trials, threads, on_done)?;
    let runs: Vec<(usize, usize)> = trials
        .iter()
        .flat_map(|&tr| (0..spec.conditions.len()).map(move |c| (tr, c)))
        .collect();
    let results = crate::trials::run_parallel(
        runs.len(),
        threads,
        |j| {
            let (tr, ci) = runs[j];
            let c = &spec.conditions[ci];
            let src = sources.source(tr, c);
            target_run(spec.target, src, c.method, max_hours, target_seed(seed, tr))
        },
        |_, _| on_done(),
    );
    let mut out = Vec::new();
    for (j, r) in results.into_iter().enumerate() {
        out.push(RunRecord {
            trial: runs[j].0,
            condition: runs[j].1,
            cycles: r?,
        });
    }
    Ok((sources.records, out))
}

/// The record file's text.
pub fn records_to_string(r: &Records) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "keepaway-records 1");
    let _ = writeln!(s, "table {}", r.table);
    let _ = writeln!(s, "seed {}", r.seed);
    let _ = writeln!(s, "trials {}", r.trials);
    let _ = writeln!(s, "max_hours {:?}", r.max_hours);
    for x in &r.sources {
        let _ = writeln!(
            s,
            "source {} {} {} {} {:?} {:?}",
            x.trial, x.task.0, x.task.1, x.episodes, x.hours, x.performance
        );
    }
    for x in &r.runs {
        let c: Vec<String> = x.cycles.iter().map(u32::to_string).collect();
        let _ = writeln!(s, "run {} {} {}", x.trial, x.condition, c.join(","));
    }
    s
}

/// Parses [`records_to_string`]'s text.
///
/// # Errors
/// A description of the first malformed line.
pub fn records_from_str(text: &str) -> Result<Records, String> {
    let mut lines = text.lines();
    if lines.next() != Some("keepaway-records 1") {
        return Err("not a keepaway-records 1 file".into());
    }
    let mut head = |key: &str| -> Result<String, String> {
        let l = lines.next().ok_or(format!("missing {key}"))?;
        l.strip_prefix(&format!("{key} "))
            .map(str::to_string)
            .ok_or(format!("expected {key}, found {l:?}"))
    };
    let e = |x: std::num::ParseIntError| x.to_string();
    let table: u8 = head("table")?.parse().map_err(e)?;
    let seed: u64 = head("seed")?.parse().map_err(e)?;
    let trials: usize = head("trials")?.parse().map_err(e)?;
    let max_hours: f64 = head("max_hours")?
        .parse()
        .map_err(|x: std::num::ParseFloatError| x.to_string())?;
    let mut r = Records {
        table,
        seed,
        trials,
        max_hours,
        sources: Vec::new(),
        runs: Vec::new(),
    };
    let n = table_spec(table).ok_or("unknown table")?.conditions.len();
    for (i, l) in lines.enumerate() {
        let bad = || format!("line {}: malformed {l:?}", i + 6);
        let f: Vec<&str> = l.split(' ').collect();
        match f.first().copied() {
            Some("source") if f.len() == 7 => {
                let u = |k: usize| f[k].parse::<usize>().map_err(|_| bad());
                let x = |k: usize| f[k].parse::<f64>().map_err(|_| bad());
                r.sources.push(SourceRecord {
                    trial: u(1)?,
                    task: (u(2)?, u(3)?),
                    episodes: u(4)?,
                    hours: x(5)?,
                    performance: x(6)?,
                });
            }
            Some("run") if f.len() == 4 => {
                let cycles = f[3]
                    .split(',')
                    .map(|c| c.parse::<u32>().map_err(|_| bad()))
                    .collect::<Result<Vec<_>, _>>()?;
                let condition: usize = f[2].parse().map_err(|_| bad())?;
                if condition >= n {
                    return Err(bad());
                }
                r.runs.push(RunRecord {
                    trial: f[1].parse().map_err(|_| bad())?,
                    condition,
                    cycles,
                });
            }
            Some("") | None => {}
            _ => return Err(bad()),
        }
    }
    Ok(r)
}

/// Combines shards of one experiment (same table, seed, trials and run length).
///
/// # Errors
/// Shards that disagree, or a run or source present twice.
pub fn merge(parts: Vec<Records>) -> Result<Records, String> {
    let mut it = parts.into_iter();
    let mut all = it.next().ok_or("nothing to merge")?;
    for p in it {
        if (p.table, p.seed, p.trials, p.max_hours)
            != (all.table, all.seed, all.trials, all.max_hours)
        {
            return Err("the shards come from different experiments".into());
        }
        all.sources.extend(p.sources);
        all.runs.extend(p.runs);
    }
    let mut keys: Vec<(usize, usize)> = all.runs.iter().map(|r| (r.trial, r.condition)).collect();
    keys.sort_unstable();
    if keys.windows(2).any(|w| w[0] == w[1]) {
        return Err("a target run appears in two shards".into());
    }
    all.runs.sort_by_key(|r| (r.trial, r.condition));
    all.sources.sort_by_key(|a| (a.trial, a.task, a.episodes));
    Ok(all)
}

/// One threshold setting's results for one condition.
#[derive(Debug, Clone, PartialEq)]
pub struct RowResult {
    /// Per trial (in [`Analysis::trials`] order): time-to-threshold (hours; the cap
    /// `max_hours` when censored) and whether it was censored.
    pub ttt: Vec<(f64, bool)>,
    /// Per trial: total time = source hours + time-to-threshold.
    pub total: Vec<f64>,
}

/// The analysis of a table's records.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// The table.
    pub spec: TableSpec,
    /// Trials with every condition present, increasing.
    pub trials: Vec<usize>,
    /// `(name, threshold seconds)`: paper, then calibrated.
    pub thresholds: Vec<(String, f64)>,
    /// Calibration hour of the calibrated threshold.
    pub calibration_hour: f64,
    /// `results[threshold][condition]`.
    pub results: Vec<Vec<RowResult>>,
    /// Per condition: mean source hours and mean source performance (NaN without source).
    pub source: Vec<(f64, f64)>,
    /// Printable report: tables, tests and claims.
    pub text: String,
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}

fn sd(x: &[f64]) -> f64 {
    if x.len() < 2 {
        return f64::NAN;
    }
    let m = mean(x);
    (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (x.len() - 1) as f64).sqrt()
}

/// The verdict on a claim from a mean difference (negative = the claim's direction) and
/// its paired p-value.
fn verdict(diff: f64, p: f64) -> &'static str {
    if diff < 0.0 && p < 0.05 {
        "REPRODUCED"
    } else if diff < 0.0 {
        "direction only (not significant): NOT REPRODUCED"
    } else {
        "NOT REPRODUCED"
    }
}

/// Analyses `records`: both threshold settings, tables, paired tests and the claims of
/// issue 4 item 8 that this table bears on.
pub fn analyse(records: &Records) -> Analysis {
    let spec = table_spec(records.table).expect("records name a known table");
    let nc = spec.conditions.len();
    let mut trials: Vec<usize> = records.runs.iter().map(|r| r.trial).collect();
    trials.sort_unstable();
    trials.dedup();
    trials.retain(|&t| {
        (0..nc).all(|c| {
            records
                .runs
                .iter()
                .any(|r| r.trial == t && r.condition == c)
        })
    });
    let run = |t: usize, c: usize| {
        records
            .runs
            .iter()
            .find(|r| r.trial == t && r.condition == c)
            .expect("present")
    };
    let src_of = |t: usize, c: &Condition| -> (f64, f64) {
        match c.source {
            None => (0.0, f64::NAN),
            Some(task) => records
                .sources
                .iter()
                .find(|s| s.trial == t && s.task == task && s.episodes == c.source_episodes)
                .map_or((f64::NAN, f64::NAN), |s| (s.hours, s.performance)),
        }
    };
    let calibration_hour = if records.max_hours >= spec.paper_no_transfer_hours * 4.0 / 3.0 {
        spec.paper_no_transfer_hours
    } else {
        0.75 * records.max_hours
    };
    let nt_at: Vec<f64> = trials
        .iter()
        .map(|&t| curve_at(&moving_average(&run(t, 0).cycles, WINDOW), calibration_hour))
        .collect();
    let calibrated = mean(&nt_at);
    let thresholds = vec![
        ("paper".to_string(), spec.paper_threshold),
        ("calibrated".to_string(), calibrated),
    ];
    let source: Vec<(f64, f64)> = spec
        .conditions
        .iter()
        .map(|c| {
            let v: Vec<(f64, f64)> = trials.iter().map(|&t| src_of(t, c)).collect();
            (
                mean(&v.iter().map(|x| x.0).collect::<Vec<_>>()),
                mean(&v.iter().map(|x| x.1).collect::<Vec<_>>()),
            )
        })
        .collect();
    let results: Vec<Vec<RowResult>> = thresholds
        .iter()
        .map(|&(_, th)| {
            spec.conditions
                .iter()
                .enumerate()
                .map(|(ci, c)| {
                    let ttt: Vec<(f64, bool)> = trials
                        .iter()
                        .map(|&t| {
                            let cy = &run(t, ci).cycles;
                            match time_to_threshold(cy, th, WINDOW) {
                                Some(h) => (h, false),
                                // Censored: the cap, a lower bound (runs end just after it).
                                None => (records.max_hours, true),
                            }
                        })
                        .collect();
                    let total = trials
                        .iter()
                        .zip(&ttt)
                        .map(|(&t, x)| src_of(t, c).0 + x.0)
                        .collect();
                    RowResult { ttt, total }
                })
                .collect()
        })
        .collect();
    let mut a = Analysis {
        spec,
        trials,
        thresholds,
        calibration_hour,
        results,
        source,
        text: String::new(),
    };
    a.text = render(&a, records);
    a
}

fn ttts(r: &RowResult) -> Vec<f64> {
    r.ttt.iter().map(|x| x.0).collect()
}

fn render(a: &Analysis, rec: &Records) -> String {
    let mut s = String::new();
    let spec = &a.spec;
    let (k, t) = spec.target;
    let _ = writeln!(
        s,
        "Table {} — target {k}v{t} on 25x25 m, {} trials (seed {}), every target run {} simulated h, window {WINDOW} episodes",
        spec.table,
        a.trials.len(),
        rec.seed,
        rec.max_hours
    );
    let _ = writeln!(
        s,
        "thresholds: paper = {} s (the paper's); calibrated = {:.3} s (mean no-transfer 1000-episode average at {:.2} h; the paper's no-transfer time-to-threshold is {} h)",
        spec.paper_threshold, a.thresholds[1].1, a.calibration_hour, spec.paper_no_transfer_hours
    );
    for (ti, (name, th)) in a.thresholds.iter().enumerate() {
        let _ = writeln!(s, "\n### {name} threshold {th:.3} s\n");
        let _ = writeln!(
            s,
            "| condition | source train h | source perf s | time-to-thr h | sd | total h | sd | censored | paired p vs none (total) | paper total h |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
        let base = &a.results[ti][0];
        for (ci, c) in spec.conditions.iter().enumerate() {
            let r = &a.results[ti][ci];
            let tv = ttts(r);
            let cens = r.ttt.iter().filter(|x| x.1).count();
            let p = if ci == 0 {
                "-".to_string()
            } else {
                paired_t_test(&r.total, &base.total).map_or("-".into(), |p| {
                    format!("{:.3} ({:+.2} h)", p.p_two_sided, p.mean_difference)
                })
            };
            let ge = if cens > 0 { "≥" } else { "" };
            let _ = writeln!(
                s,
                "| {} | {:.2} | {} | {ge}{:.2} | {:.2} | {ge}{:.2} | {:.2} | {cens}/{} | {p} | {:.2} |",
                c.label(),
                a.source[ci].0,
                if a.source[ci].1.is_nan() {
                    "-".to_string()
                } else {
                    format!("{:.2}", a.source[ci].1)
                },
                mean(&tv),
                sd(&tv),
                mean(&r.total),
                sd(&r.total),
                r.ttt.len(),
                c.paper_total_hours
            );
        }
        let _ = writeln!(s, "\nclaims ({name} threshold):");
        for line in claims(a, ti) {
            let _ = writeln!(s, "- {line}");
        }
    }
    s
}

fn find(spec: &TableSpec, src: (usize, usize), eps: usize, m: Method) -> Option<usize> {
    spec.conditions
        .iter()
        .position(|c| c.source == Some(src) && c.source_episodes == eps && c.method == m)
}

fn compare(name: &str, a: &[f64], b: &[f64], what: &str) -> String {
    match paired_t_test(a, b) {
        Some(p) => format!(
            "{name}: {:.2} vs {:.2} h {what} (mean difference {:+.2} h, paired p = {:.3}) — {}",
            mean(a),
            mean(b),
            p.mean_difference,
            p.p_two_sided,
            verdict(p.mean_difference, p.p_two_sided)
        ),
        None => format!("{name}: too few trials to test"),
    }
}

fn best_of(a: &Analysis, ti: usize, rows: &[usize]) -> Option<usize> {
    rows.iter()
        .copied()
        .min_by(|&x, &y| mean(&ttts(&a.results[ti][x])).total_cmp(&mean(&ttts(&a.results[ti][y]))))
}

fn claims(a: &Analysis, ti: usize) -> Vec<String> {
    let spec = &a.spec;
    let r = &a.results[ti];
    let none_t = ttts(&r[0]);
    let mut out = Vec::new();
    let mm = Method::MultipleMappings;
    let censored: usize = r.iter().map(|x| x.ttt.iter().filter(|c| c.1).count()).sum();
    let runs: usize = r.iter().map(|x| x.ttt.len()).sum();
    if censored == runs {
        out.push(format!(
            "every run is censored at this threshold (cap {:.2} h): no claim is testable; the lines below compare lower bounds only",
            a.results[ti][0].ttt.first().map_or(f64::NAN, |x| x.0)
        ));
    }
    match spec.table {
        3 => {
            let rows: Vec<usize> = (1..r.len()).collect();
            if let Some(b) = best_of(a, ti, &rows) {
                out.push(compare(
                    &format!(
                        "transfer from 3v2 lowers 4v3 time-to-threshold (best row {})",
                        spec.conditions[b].label()
                    ),
                    &ttts(&r[b]),
                    &none_t,
                    "time-to-threshold",
                ));
            }
            for eps in [800, 1600] {
                if let Some(m) = find(spec, (3, 2), eps, mm) {
                    out.push(compare(
                        &format!(
                            "total time lower at a middle amount of source training ({eps} episodes; the paper's best is 1600)"
                        ),
                        &r[m].total,
                        &r[0].total,
                        "total",
                    ));
                }
            }
        }
        4 | 5 => {
            let rows: Vec<usize> = (1..r.len()).collect();
            if let Some(b) = best_of(a, ti, &rows) {
                out.push(compare(
                    &format!(
                        "transfer helps {}v{} (best row {})",
                        spec.target.0,
                        spec.target.1,
                        spec.conditions[b].label()
                    ),
                    &ttts(&r[b]),
                    &none_t,
                    "time-to-threshold",
                ));
            }
            let of = |src: (usize, usize)| -> Vec<usize> {
                (1..r.len())
                    .filter(|&i| spec.conditions[i].source == Some(src))
                    .collect()
            };
            let small = best_of(a, ti, &of((3, 2)));
            for larger in [(4, 3), (5, 4)] {
                if let (Some(s3), Some(l)) = (small, best_of(a, ti, &of(larger))) {
                    out.push(compare(
                        &format!(
                            "a small source helps more: best 3v2 row ({}) vs best {}v{} row ({})",
                            spec.conditions[s3].label(),
                            larger.0,
                            larger.1,
                            spec.conditions[l].label()
                        ),
                        &ttts(&r[s3]),
                        &ttts(&r[l]),
                        "time-to-threshold",
                    ));
                }
            }
        }
        6 => {
            for eps in [800, 1600, 2500] {
                if let (Some(na), Some(m)) = (
                    find(spec, (3, 2), eps, Method::NearestAgents),
                    find(spec, (3, 2), eps, mm),
                ) {
                    out.push(compare(
                        &format!("multiple mappings beat NA at {eps} episodes (total time)"),
                        &r[m].total,
                        &r[na].total,
                        "total",
                    ));
                    let line = match paired_t_test(&r[na].total, &r[0].total) {
                        Some(p) => {
                            let lowered = p.mean_difference < 0.0 && p.p_two_sided < 0.05;
                            format!(
                                "NA does not lower total time at {eps} episodes: NA {:.2} vs none {:.2} h (paired p = {:.3}) — {}",
                                mean(&r[na].total),
                                mean(&r[0].total),
                                p.p_two_sided,
                                if lowered {
                                    "NOT REPRODUCED (NA is significantly lower)"
                                } else {
                                    "REPRODUCED"
                                }
                            )
                        }
                        None => "NA vs none: too few trials".into(),
                    };
                    out.push(line);
                }
            }
        }
        _ => {}
    }
    out
}

/// Writes `trials.csv`, `results.json`, `learning_curves.svg` and `report.txt` to `dir`.
///
/// # Errors
/// I/O errors.
pub fn write_outputs(dir: &Path, a: &Analysis, rec: &Records) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let spec = &a.spec;
    let mut rows = Vec::new();
    let mut jtrials = Vec::new();
    for (ti, (tname, th)) in a.thresholds.iter().enumerate() {
        for (ci, c) in spec.conditions.iter().enumerate() {
            for (k, &trial) in a.trials.iter().enumerate() {
                let r = &a.results[ti][ci];
                let src = c.source.map_or((0.0, f64::NAN), |task| {
                    rec.sources
                        .iter()
                        .find(|s| {
                            s.trial == trial && s.task == task && s.episodes == c.source_episodes
                        })
                        .map_or((f64::NAN, f64::NAN), |s| (s.hours, s.performance))
                });
                let episodes = rec
                    .runs
                    .iter()
                    .find(|x| x.trial == trial && x.condition == ci)
                    .map_or(0, |x| x.cycles.len());
                rows.push(vec![
                    spec.table.to_string(),
                    trial.to_string(),
                    c.label(),
                    c.source.map_or("-".into(), |(k, t)| format!("{k}v{t}")),
                    c.source_episodes.to_string(),
                    c.method.name().to_string(),
                    format!("{:.4}", src.0),
                    format!("{:.4}", src.1),
                    tname.clone(),
                    format!("{th:.4}"),
                    format!("{:.4}", r.ttt[k].0),
                    r.ttt[k].1.to_string(),
                    format!("{:.4}", r.total[k]),
                    episodes.to_string(),
                ]);
                jtrials.push(Json::obj([
                    ("trial", Json::from(trial)),
                    ("condition", Json::from(c.label())),
                    ("method", Json::from(c.method.name())),
                    ("source_episodes", Json::from(c.source_episodes)),
                    ("source_hours", Json::Num(src.0)),
                    ("source_performance_s", Json::Num(src.1)),
                    ("threshold_kind", Json::from(tname.as_str())),
                    ("threshold_s", Json::Num(*th)),
                    ("time_to_threshold_h", Json::Num(r.ttt[k].0)),
                    ("censored", Json::Bool(r.ttt[k].1)),
                    ("total_h", Json::Num(r.total[k])),
                    ("target_episodes", Json::from(episodes)),
                ]));
            }
        }
    }
    write_csv(
        &dir.join("trials.csv"),
        &[
            "table",
            "trial",
            "condition",
            "source",
            "source_episodes",
            "method",
            "source_hours",
            "source_performance_s",
            "threshold_kind",
            "threshold_s",
            "time_to_threshold_h",
            "censored",
            "total_h",
            "target_episodes",
        ],
        &rows,
    )?;
    let json = Json::obj([
        ("table", Json::from(usize::from(spec.table))),
        (
            "target",
            Json::from(format!("{}v{}", spec.target.0, spec.target.1)),
        ),
        ("seed", Json::Num(rec.seed as f64)),
        ("max_hours", Json::Num(rec.max_hours)),
        ("window", Json::from(WINDOW)),
        ("calibration_hour", Json::Num(a.calibration_hour)),
        (
            "thresholds",
            Json::Arr(
                a.thresholds
                    .iter()
                    .map(|(n, v)| {
                        Json::obj([("kind", Json::from(n.as_str())), ("seconds", Json::Num(*v))])
                    })
                    .collect(),
            ),
        ),
        ("trials", Json::Arr(jtrials)),
    ]);
    write_json(&dir.join("results.json"), &json)?;
    let mut plot = Plot::new(
        format!(
            "Table {}: {}v{} learning curves (mean of {} trials)",
            spec.table,
            spec.target.0,
            spec.target.1,
            a.trials.len()
        ),
        "simulated target hours",
        "mean episode duration over the last 1000 episodes (s)",
    );
    let grid: Vec<f64> = (1..=200)
        .map(|i| rec.max_hours * f64::from(i) / 200.0)
        .collect();
    for (ci, c) in spec.conditions.iter().enumerate() {
        let curves: Vec<Vec<(f64, f64)>> = a
            .trials
            .iter()
            .filter_map(|&t| rec.runs.iter().find(|r| r.trial == t && r.condition == ci))
            .map(|r| moving_average(&r.cycles, WINDOW))
            .collect();
        let pts = grid
            .iter()
            .map(|&h| {
                (
                    h,
                    mean(&curves.iter().map(|cv| curve_at(cv, h)).collect::<Vec<_>>()),
                )
            })
            .collect();
        plot.series.push(Series::new(c.label(), pts));
    }
    for (n, th) in &a.thresholds {
        plot.series.push(Series::new(
            format!("{n} threshold {th:.2} s"),
            vec![(0.0, *th), (rec.max_hours, *th)],
        ));
    }
    std::fs::write(dir.join("learning_curves.svg"), plot.to_svg())?;
    std::fs::write(dir.join("report.txt"), &a.text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_to_threshold_on_hand_numbers() {
        // 5, 15, 15, 5 s; window 2: means 10 (after ep 2), 15, 10.
        let c = [50, 150, 150, 50];
        assert_eq!(time_to_threshold(&c, 9.0, 2), Some(20.0 / 3600.0));
        assert_eq!(time_to_threshold(&c, 12.0, 2), Some(35.0 / 3600.0));
        assert_eq!(time_to_threshold(&c, 15.0, 2), None); // strictly above
        assert_eq!(time_to_threshold(&c, 4.0, 5), None); // window never full
        let ma = moving_average(&c, 2);
        assert_eq!(ma[0], (5.0 / 3600.0, 5.0));
        assert_eq!(ma[3].1, 10.0);
        assert_eq!(curve_at(&ma, 36.0 / 3600.0), 15.0);
        assert!(curve_at(&ma, 0.0).is_nan());
    }

    #[test]
    fn tables_and_records_round_trip() {
        assert_eq!(table_spec(3).unwrap().conditions.len(), 8);
        assert_eq!(table_spec(4).unwrap().conditions.len(), 6);
        assert_eq!(table_spec(5).unwrap().conditions.len(), 6);
        assert_eq!(table_spec(6).unwrap().conditions.len(), 7);
        let r = Records {
            table: 6,
            seed: 3,
            trials: 2,
            max_hours: 0.5,
            sources: vec![SourceRecord {
                trial: 1,
                task: (3, 2),
                episodes: 800,
                hours: 1.25,
                performance: 7.5,
            }],
            runs: vec![RunRecord {
                trial: 1,
                condition: 2,
                cycles: vec![1, 2, 3],
            }],
        };
        assert_eq!(records_from_str(&records_to_string(&r)).unwrap(), r);
        assert!(merge(vec![r.clone(), r]).is_err());
    }
}
