//! Which mappings Value-Addition chooses in the Keepaway experiments.
//!
//! Value-Addition over many mappings did worse than Q-value reuse with the single
//! nearest-agents (NA) mapping in Table 6, and worse with more source training and more
//! mappings in Tables 3–5. The paper's criterion picks, at each decision, the mapping
//! whose recomputed source state has the highest mean source Q-value; this module records
//! which mapping that is, so that the explanation can be checked against counts rather
//! than guessed.
//!
//! [`mapping_usage`] reruns the Value-Addition (MM) conditions of a table with the
//! experiment's own sources and seeds ([`crate::keepaway::experiment`]), so every run here
//! is the run of the table, episode for episode, and counts per simulated hour how often
//! each keeper chose each mapping. [`UsageSummary`] condenses a condition: the share of
//! decisions that chose the NA mapping (pool index 0, see
//! [`td_transfer::keepaway::mapping::mapping_pool`]), the effective number of mappings
//! `exp(H)` of the choice distribution (1 when one mapping is always chosen, `|X|` when all
//! are chosen equally often), the most chosen mapping, and the value Value-Addition added to
//! hold per decision beside the run's mean episode duration (the scale of the target
//! keepers' own Q-values). The report and files of these numbers are
//! [`crate::keepaway::render::usage_report`] and
//! [`crate::keepaway::render::write_usage_outputs`].

use crate::keepaway::CYCLES_PER_HOUR;
use crate::keepaway::experiment::{
    Method, Observer, RunOptions, TableSpec, target_run_observed, target_seed, train_sources,
};
use crate::keepaway::run::KeeperTransfer;
use crate::stats::Summary;
use td_transfer::Error;
use td_transfer::keepaway::Perception;
use td_transfer::keepaway::mapping::{KeepawayMapping, mapping_pool};

/// The mapping choices of one target run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunUsage {
    /// Trial index.
    pub trial: usize,
    /// Index into [`TableSpec::conditions`].
    pub condition: usize,
    /// `per_hour[h][m]`: decisions, summed over keepers, that chose mapping `m` in
    /// episodes ending in simulated hour `[h, h + 1)` of the run (the last episode, which
    /// ends after `max_hours`, in the last hour).
    pub per_hour: Vec<Vec<u64>>,
    /// Sum over the run's decisions of the value Value-Addition added to hold (the source
    /// keeper's Q-value of hold in the chosen mapped state), seconds.
    pub hold_offset_sum: f64,
    /// Episode durations, cycles (the same as the table's run).
    pub cycles: Vec<u32>,
}

impl RunUsage {
    /// Choices of each mapping over the whole run.
    pub fn totals(&self) -> Vec<u64> {
        let n = self.per_hour.first().map_or(0, Vec::len);
        let mut t = vec![0; n];
        for hour in &self.per_hour {
            for (a, b) in t.iter_mut().zip(hour) {
                *a += b;
            }
        }
        t
    }
}

fn sum_chosen(transfers: &[KeeperTransfer<'_>], out: &mut [u64]) {
    out.fill(0);
    for t in transfers {
        for (m, o) in out.iter_mut().enumerate() {
            *o += t.usage().chosen(m);
        }
    }
}

/// Reruns the Value-Addition (MM) conditions of `spec` for `trials` (trial indices) with
/// the experiment's sources and seeds (base `seed`), `max_hours` simulated hours each,
/// the paper's reading and `perception`, on `threads` threads; `on_done` is called after
/// each source task and each run.
///
/// # Errors
/// The simulator's, learners' and transfer's errors.
pub fn mapping_usage(
    spec: &TableSpec,
    seed: u64,
    trials: &[usize],
    max_hours: f64,
    perception: Perception,
    threads: usize,
    on_done: &(dyn Fn() + Sync),
) -> Result<Vec<RunUsage>, Error> {
    let sources = train_sources(spec, seed, trials, perception, threads, on_done)?;
    let runs: Vec<(usize, usize)> = trials
        .iter()
        .flat_map(|&tr| {
            spec.conditions
                .iter()
                .enumerate()
                .filter(|(_, c)| c.method == Method::MultipleMappings)
                .map(move |(ci, _)| (tr, ci))
        })
        .collect();
    let results = crate::trials::run_parallel(
        runs.len(),
        threads,
        |j| {
            let (tr, ci) = runs[j];
            let c = &spec.conditions[ci];
            let task = c.source.expect("MM conditions have a source");
            let n = mapping_pool(spec.target, task)?.len();
            let mut per_hour: Vec<Vec<u64>> = Vec::new();
            let last_hour = (max_hours.ceil() as usize).max(1) - 1;
            let mut now = vec![0u64; n];
            let mut before = vec![0u64; n];
            let mut on_episode = |cycles: u64, transfers: &[KeeperTransfer<'_>]| {
                sum_chosen(transfers, &mut now);
                // The last episode ends past `max_hours`; it counts in the last hour.
                let hour = (((cycles - 1) / CYCLES_PER_HOUR) as usize).min(last_hour);
                per_hour.resize_with(per_hour.len().max(hour + 1), || vec![0; n]);
                for ((h, a), b) in per_hour[hour].iter_mut().zip(&now).zip(&before) {
                    *h += a - b;
                }
                before.copy_from_slice(&now);
            };
            let mut hold_offset_sum = 0.0;
            let mut on_offsets = |offsets: &[f64]| hold_offset_sum += offsets[0];
            let mut observer = Observer {
                on_offsets: &mut on_offsets,
                after_episode: &mut on_episode,
            };
            let cycles = target_run_observed(
                spec.target,
                sources.source(tr, c),
                c.method,
                RunOptions {
                    perception,
                    ..RunOptions::default()
                },
                max_hours,
                target_seed(seed, tr),
                &mut observer,
            )?;
            Ok(RunUsage {
                trial: tr,
                condition: ci,
                per_hour,
                hold_offset_sum,
                cycles,
            })
        },
        on_done,
    );
    results.into_iter().collect()
}

/// `exp` of the Shannon entropy (nats) of the choice counts `counts`: the number of
/// equally used mappings that would be as spread out. 0 for no choices.
pub fn effective_mappings(counts: &[u64]) -> f64 {
    let total: u64 = counts.iter().sum();
    if total == 0 {
        return 0.0;
    }
    let h: f64 = counts
        .iter()
        .filter(|&&c| c > 0)
        .map(|&c| {
            let p = c as f64 / total as f64;
            -p * p.ln()
        })
        .sum();
    h.exp()
}

fn share(count: u64, total: u64) -> f64 {
    if total == 0 {
        f64::NAN
    } else {
        count as f64 / total as f64
    }
}

/// One condition's usage over its trials.
#[derive(Debug, Clone, PartialEq)]
pub struct UsageSummary {
    /// Index into [`TableSpec::conditions`].
    pub condition: usize,
    /// Mappings in the pool, `|X|`.
    pub mappings: usize,
    /// Share of decisions choosing the NA mapping, over trials (each trial's whole run).
    pub na_share: Summary,
    /// Effective number of mappings ([`effective_mappings`]), over trials.
    pub effective: Summary,
    /// Share of decisions whose mapping keeps the taker closest to the holder, over trials.
    pub closest_taker: Summary,
    /// Share of decisions whose mapping keeps the holder's closest teammate, over trials.
    pub closest_mate: Summary,
    /// Mean value added to hold per decision, seconds, over trials.
    pub hold_offset: Summary,
    /// Mean episode duration of the run, seconds, over trials (the scale of the target
    /// keepers' own Q-values).
    pub episode_seconds: Summary,
    /// The mapping chosen most often over all trials and its share of all decisions.
    pub top: (usize, f64),
    /// Mean over trials of the NA share in each simulated hour; a trial without decisions
    /// in an hour is left out of it (NaN when every trial is).
    pub na_share_by_hour: Vec<f64>,
}

/// Summarises the runs of each MM condition of `spec` in `usage`.
///
/// # Errors
/// The errors of [`mapping_pool`] (none for a table's own tasks).
pub fn summarise(spec: &TableSpec, usage: &[RunUsage]) -> Result<Vec<UsageSummary>, Error> {
    let mut out = Vec::new();
    for (ci, c) in spec.conditions.iter().enumerate() {
        let runs: Vec<&RunUsage> = usage.iter().filter(|u| u.condition == ci).collect();
        let Some(task) = c.source.filter(|_| !runs.is_empty()) else {
            continue;
        };
        let pool = mapping_pool(spec.target, task)?;
        let totals: Vec<Vec<u64>> = runs.iter().map(|r| r.totals()).collect();
        let mappings = totals[0].len();
        let na: Vec<f64> = totals.iter().map(|t| share(t[0], t.iter().sum())).collect();
        let keeping = |keeps: &dyn Fn(&KeepawayMapping) -> bool| -> Vec<f64> {
            totals
                .iter()
                .map(|t| {
                    let kept = t
                        .iter()
                        .zip(&pool)
                        .filter(|(_, m)| keeps(&m.state))
                        .map(|(n, _)| n)
                        .sum();
                    share(kept, t.iter().sum())
                })
                .collect()
        };
        let closest_taker = keeping(&|m| m.takers().any(|r| r == 0));
        let closest_mate = keeping(&|m| m.teammates().any(|r| r == 1));
        let hold_offset: Vec<f64> = runs
            .iter()
            .zip(&totals)
            .map(|(r, t)| r.hold_offset_sum / t.iter().sum::<u64>() as f64)
            .collect();
        let episode_seconds: Vec<f64> = runs
            .iter()
            .map(|r| {
                let cycles: u64 = r.cycles.iter().map(|&c| u64::from(c)).sum();
                cycles as f64 * 0.1 / r.cycles.len() as f64
            })
            .collect();
        let eff: Vec<f64> = totals.iter().map(|t| effective_mappings(t)).collect();
        let mut pooled = vec![0u64; mappings];
        for t in &totals {
            for (p, c) in pooled.iter_mut().zip(t) {
                *p += c;
            }
        }
        let all: u64 = pooled.iter().sum();
        let top = pooled
            .iter()
            .enumerate()
            .max_by_key(|&(i, &c)| (c, std::cmp::Reverse(i)))
            .map_or((0, f64::NAN), |(i, &c)| (i, share(c, all)));
        let hours = runs.iter().map(|r| r.per_hour.len()).max().unwrap_or(0);
        let na_share_by_hour = (0..hours)
            .map(|h| {
                let v: Vec<f64> = runs
                    .iter()
                    .filter_map(|r| r.per_hour.get(h))
                    .map(|c| share(c[0], c.iter().sum()))
                    .filter(|x| x.is_finite())
                    .collect();
                if v.is_empty() {
                    f64::NAN
                } else {
                    v.iter().sum::<f64>() / v.len() as f64
                }
            })
            .collect();
        out.push(UsageSummary {
            condition: ci,
            mappings,
            na_share: Summary::of(&na),
            effective: Summary::of(&eff),
            closest_taker: Summary::of(&closest_taker),
            closest_mate: Summary::of(&closest_mate),
            hold_offset: Summary::of(&hold_offset),
            episode_seconds: Summary::of(&episode_seconds),
            top,
            na_share_by_hour,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn effective_mappings_on_hand_numbers() {
        assert_eq!(effective_mappings(&[]), 0.0);
        assert_eq!(effective_mappings(&[0, 7, 0]), 1.0);
        assert!((effective_mappings(&[5, 5, 5, 5]) - 4.0).abs() < 1e-12);
        // p = (3/4, 1/4): H = 0.5623351446 nats.
        assert!((effective_mappings(&[3, 1]) - 0.562_335_144_6_f64.exp()).abs() < 1e-9);
    }
}
