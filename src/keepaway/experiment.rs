//! The paper's Keepaway transfer experiments (§5.2, Tables 3–6) on the stand-alone
//! simulator ([`td_transfer::keepaway`]).
//!
//! **Protocol.** Per trial, each source task (3v2, 4v3 or 5v4 on 25 × 25 m) is trained once
//! with SMDP Sarsa keepers ([`crate::keepaway::run::train`]'s settings) and frozen after every
//! episode count a table asks for (so 800 and 1600 episodes of one trial share their
//! first 800 episodes, as a single learning run would). Then every condition of the table
//! learns the target task for `max_hours` simulated hours (no early stop, so any threshold
//! can be evaluated afterwards): no transfer, Value-Addition over all
//! `C(Kt−1, Ks−1)·C(Tt, Ts)` mappings with the mean-Q criterion (MM, the paper's method),
//! or Q-value reuse with the single nearest-agents mapping (NA, Table 6). Target keeper `i`
//! transfers from source keeper `i mod Ks`.
//!
//! The records of a run ([`crate::keepaway::records::Records`]) are analysed in
//! [`crate::keepaway::analysis`] (time-to-threshold, thresholds, statistics).
//!
//! **Seeds.** Trial `i` of base seed `b` has seed `t = b + i`
//! ([`crate::trials::trial_seed`]); a `Ks v Ts` source learns from
//! [`derive_seed`]`(t, 100 + 10·Ks + Ts)`, every target run from `derive_seed(t, 1)`.

use crate::keepaway::records::{RunRecord, SourceRecord};
use crate::keepaway::run::{
    KeeperOffsets, KeeperSource, KeeperTransfer, freeze, keeper_agents, keeper_indexer,
    keeper_visit_maps, term_tables,
};
use rand_core::SeedableRng;
use td_transfer::episode::NoTransfer;
use td_transfer::keepaway::learn::{
    KeepawayTiles, run_episode, run_episode_recording, run_episode_with,
};
use td_transfer::keepaway::mapping::{mapping_pool, nearest_agents};
use td_transfer::keepaway::{KeepawayConfig, KeeperPolicy, Perception};
use td_transfer::reading::Reading;
use td_transfer::recognition::PerLearner;
use td_transfer::rng::derive_seed;
use td_transfer::transfer::{Criterion, Transfer, TransferMethod};
use td_transfer::{Error, Xoshiro256PlusPlus};

/// Consecutive episodes averaged by the time-to-threshold criterion (the paper's 1000).
pub const WINDOW: usize = 1000;

/// What a table's runs are made under besides the table: Value-Addition's reading for
/// the multiple-mapping rows, and what the players perceive (in the sources' training and
/// every target run). The default is the paper's reading with [`Perception::Full`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RunOptions {
    /// The multiple-mapping rows' reading.
    pub reading: Reading,
    /// The simulator's perception model.
    pub perception: Perception,
}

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

/// [`table_spec`] of a command-line argument (`"3"` … `"6"`).
///
/// # Errors
/// A message naming the tables for anything else.
pub fn parse_table(s: &str) -> Result<TableSpec, String> {
    s.parse()
        .ok()
        .and_then(table_spec)
        .ok_or_else(|| "the tables are 3, 4, 5 and 6".into())
}

/// A run length in simulated hours from a command-line argument: a number above 0.
///
/// # Errors
/// A message for a number that is not above 0 (NaN included) or not a number.
pub fn parse_hours(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(h) if h > 0.0 => Ok(h),
        Ok(_) => Err("must be more than 0".into()),
        Err(e) => Err(e.to_string()),
    }
}

type Frozen = Vec<KeeperSource>;

/// Frozen source keepers and their task `(Ks, Ts)`.
pub type Source<'a> = (&'a [KeeperSource], (usize, usize));

/// Trains a `task` source from `seed` with `perception` and freezes it after each of
/// `checkpoints` (increasing episode counts), recording each keeper's visited tiles
/// (recording changes no number of the training).
///
/// # Errors
/// The simulator's and learners' errors.
pub fn train_source(
    task: (usize, usize),
    checkpoints: &[usize],
    perception: Perception,
    seed: u64,
) -> Result<Vec<(usize, f64, f64, Frozen)>, Error> {
    let config = KeepawayConfig::new(task.0, task.1)
        .with_policy(KeeperPolicy::Learning)
        .with_perception(perception);
    let mut sim = td_transfer::keepaway::Keepaway::new(config)?;
    let tiles = KeepawayTiles::new(task.0, task.1)?;
    let mut indexer = keeper_indexer(task.0, task.1)?;
    let mut agents = keeper_agents(task.0, task.1)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut visits = keeper_visit_maps(task.0, task.1)?;
    let mut cycles: Vec<u32> = Vec::new();
    let mut out = Vec::new();
    for &cp in checkpoints {
        while cycles.len() < cp {
            let e = run_episode_recording(
                &mut sim,
                &mut agents,
                &tiles,
                &mut indexer,
                &mut rng,
                &mut NoTransfer,
                PerLearner::new(&mut visits),
            )?;
            cycles.push(e.cycles);
        }
        let hours = cycles.iter().map(|&c| f64::from(c)).sum::<f64>() * 0.1 / 3600.0;
        let last = &cycles[cp.saturating_sub(WINDOW)..];
        let perf = last.iter().map(|&c| f64::from(c)).sum::<f64>() * 0.1 / last.len().max(1) as f64;
        out.push((
            cp,
            hours,
            perf,
            freeze(&agents, task.0, task.1, Some(&visits))?,
        ));
    }
    Ok(out)
}

/// Learns `target` for `max_hours` simulated hours from `seed`, using `source` (frozen
/// keepers of a `(Ks, Ts)` task) as `method` says, under `options` (the multiple
/// mappings' reading, the perception); returns the episode durations in cycles.
///
/// # Errors
/// The simulator's, learners' and transfer's errors; a reading whose recognition the
/// sources cannot answer ([`td_transfer::transfer::Transfer::with_reading`]).
pub fn target_run(
    target: (usize, usize),
    source: Option<Source<'_>>,
    method: Method,
    options: RunOptions,
    max_hours: f64,
    seed: u64,
) -> Result<Vec<u32>, Error> {
    let mut observer = Observer {
        on_offsets: &mut |_| {},
        after_episode: &mut |_, _| {},
    };
    target_run_observed(
        target,
        source,
        method,
        options,
        max_hours,
        seed,
        &mut observer,
    )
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
    options: RunOptions,
    max_hours: f64,
    seed: u64,
    observer: &mut Observer<'_>,
) -> Result<Vec<u32>, Error> {
    let (k, t) = target;
    let config = KeepawayConfig::new(k, t)
        .with_policy(KeeperPolicy::Learning)
        .with_perception(options.perception);
    let mut sim = td_transfer::keepaway::Keepaway::new(config)?;
    let tiles = KeepawayTiles::new(k, t)?;
    let mut indexer = keeper_indexer(k, t)?;
    let mut agents = keeper_agents(k, t)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let limit = (max_hours * super::CYCLES_PER_HOUR as f64) as u64;
    let mut cycles = Vec::new();
    let mut total = 0u64;
    let mut transfers: Vec<KeeperTransfer<'_>> = Vec::new();
    let tables = match source {
        Some((frozen, _)) if method != Method::NoTransfer => term_tables(frozen)?,
        _ => Vec::new(),
    };
    if let (Some((_, src)), false) = (source, method == Method::NoTransfer) {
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
            transfers.push(
                Transfer::new(tm, &tables[i % tables.len()], pool.clone())?
                    .with_reading(options.reading)?,
            );
        }
    }
    let on_offsets = &mut *observer.on_offsets;
    let mut offsets = KeeperOffsets::new(transfers, k + t, seed, |o: &[f64]| on_offsets(o));
    while total < limit {
        let e = if offsets.transfers().is_empty() {
            run_episode(&mut sim, &mut agents, &tiles, &mut indexer, &mut rng)?
        } else {
            run_episode_with(
                &mut sim,
                &mut agents,
                &tiles,
                &mut indexer,
                &mut rng,
                &mut offsets,
            )?
        };
        total += u64::from(e.cycles);
        cycles.push(e.cycles);
        (observer.after_episode)(total, offsets.transfers());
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

/// Trains and freezes the sources that `trials` (trial indices) of `spec` need, with
/// `perception`, on `threads` threads; `on_done` is called after each source task of
/// each trial.
///
/// # Errors
/// The first error of any job.
pub fn train_sources(
    spec: &TableSpec,
    seed: u64,
    trials: &[usize],
    perception: Perception,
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
                perception,
                derive_seed(ts, 100 + 10 * task.0 as u64 + task.1 as u64),
            )
        },
        on_done,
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
/// every target run, under `options`; `on_done` is called after each job (sources and
/// runs).
///
/// # Errors
/// The first error of any job.
pub fn run_trials(
    spec: &TableSpec,
    seed: u64,
    trials: &[usize],
    options: RunOptions,
    max_hours: f64,
    threads: usize,
    on_done: &(dyn Fn() + Sync),
) -> Result<(Vec<SourceRecord>, Vec<RunRecord>), Error> {
    let sources = train_sources(spec, seed, trials, options.perception, threads, on_done)?;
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
            target_run(
                spec.target,
                src,
                c.method,
                options,
                max_hours,
                target_seed(seed, tr),
            )
        },
        on_done,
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
