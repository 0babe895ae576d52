//! The numbers of the Keepaway experiments, from a table's
//! [`Records`]: time-to-threshold and total time per run, both threshold
//! settings, means, paired t-tests and the outcome of each claim the table bears on.
//! Nothing here writes text; the report and the files are [`crate::keepaway::render`]'s.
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
//!   [`Analysis::calibration_hour`] holds the hour used).
//!
//! **Statistics.** Means and sample standard deviations over trials; paired t-tests
//! ([`paired_t_test`]) at 95 %, paired by trial (all conditions of a trial learn the target
//! from the same seed). Censored values enter the tests at their lower bound.
//!
//! The means and standard deviations are this module's own `mean` and `sd` rather than
//! [`crate::stats::Summary`]: an empty sample has mean 0 and a single value a NaN
//! deviation here (the report prints them), where `Summary` panics and gives 0.

use crate::keepaway::experiment::{Condition, Method, TableSpec, WINDOW, table_spec};
use crate::keepaway::records::Records;
use crate::stats::{PairedTest, paired_t_test};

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

/// One threshold setting's results for one condition.
#[derive(Debug, Clone, PartialEq)]
pub struct RowResult {
    /// Per trial (in [`Analysis::trials`] order): time-to-threshold (hours; the cap
    /// `max_hours` when censored) and whether it was censored.
    pub ttt: Vec<(f64, bool)>,
    /// Per trial: total time = source hours + time-to-threshold.
    pub total: Vec<f64>,
    /// Mean time-to-threshold over trials, hours (censored runs at the cap).
    pub ttt_mean: f64,
    /// Sample standard deviation of the time-to-threshold, hours (NaN for one trial).
    pub ttt_sd: f64,
    /// Mean total time over trials, hours.
    pub total_mean: f64,
    /// Sample standard deviation of the total time, hours (NaN for one trial).
    pub total_sd: f64,
    /// Censored runs.
    pub censored: usize,
    /// Paired t-test of the total time against no transfer (condition 0); `None` for
    /// condition 0 itself and for fewer than 2 trials.
    pub vs_none: Option<PairedTest>,
}

/// A claim of issue 4 item 8, as tested at one threshold setting. Condition indices are
/// into [`TableSpec::conditions`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClaimKind {
    /// Every run is censored at this threshold (runs end at `cap` hours): no claim is
    /// testable, the claims that follow compare lower bounds only.
    AllCensored {
        /// The cap, hours.
        cap: f64,
    },
    /// Table 3: transfer from 3v2 lowers the 4v3 time-to-threshold (row `best`, the row
    /// with the lowest mean, against no transfer).
    TransferLowersTime {
        /// The best transfer row.
        best: usize,
    },
    /// Table 3: total time is lower at a middle amount of source training (MM with
    /// `episodes` source episodes against no transfer).
    MiddleSourceTraining {
        /// Source episodes.
        episodes: usize,
    },
    /// Tables 4 and 5: transfer helps (row `best` against no transfer, time-to-threshold).
    TransferHelps {
        /// The best transfer row.
        best: usize,
    },
    /// Tables 4 and 5: the best 3v2 row beats the best row of a `larger` source
    /// (time-to-threshold).
    SmallSourceHelpsMore {
        /// The best 3v2 row.
        small: usize,
        /// The larger source task `(Ks, Ts)`.
        larger: (usize, usize),
        /// Its best row.
        large: usize,
    },
    /// Table 6: multiple mappings beat NA at `episodes` source episodes (total time).
    MultipleMappingsBeatNa {
        /// Source episodes.
        episodes: usize,
    },
    /// Table 6: NA does not lower total time against no transfer at `episodes` source
    /// episodes.
    NaDoesNotLowerTotal {
        /// Source episodes.
        episodes: usize,
    },
}

/// What a paired test says about a claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Outcome {
    /// Reproduced: significant at 95 % in the claim's direction (for
    /// [`ClaimKind::NaDoesNotLowerTotal`]: NA is not significantly lower).
    Reproduced,
    /// The mean difference is in the claim's direction, not significantly.
    DirectionOnly,
    /// Not reproduced (for [`ClaimKind::NaDoesNotLowerTotal`]: NA is significantly
    /// lower).
    NotReproduced,
}

/// The test behind a claim.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClaimTest {
    /// Mean of the claim's side, hours.
    pub a_mean: f64,
    /// Mean of the side it is compared with, hours.
    pub b_mean: f64,
    /// The paired t-test of `a` against `b`.
    pub test: PairedTest,
    /// The verdict.
    pub outcome: Outcome,
}

/// A claim and its test; `test` is `None` when there are too few trials (and for
/// [`ClaimKind::AllCensored`], which is a caveat, not a test).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Claim {
    /// The claim.
    pub kind: ClaimKind,
    /// Its test.
    pub test: Option<ClaimTest>,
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
    /// `claims[threshold]`: the claims this table bears on, in report order.
    pub claims: Vec<Vec<Claim>>,
    /// Per condition: mean source hours and mean source performance (NaN without source).
    pub source: Vec<(f64, f64)>,
    /// `source_by_trial[condition][k]`: source hours and performance, seconds, of trial
    /// `trials[k]` (`(0, NaN)` without source, NaN when the source is missing).
    pub source_by_trial: Vec<Vec<(f64, f64)>>,
    /// Per condition: the mean over trials of the [`WINDOW`]-episode moving average,
    /// seconds, at 200 evenly spaced hours `max_hours · i / 200`, `i = 1..=200`.
    pub mean_curves: Vec<Vec<(f64, f64)>>,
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
fn verdict(diff: f64, p: f64) -> Outcome {
    if diff < 0.0 && p < 0.05 {
        Outcome::Reproduced
    } else if diff < 0.0 {
        Outcome::DirectionOnly
    } else {
        Outcome::NotReproduced
    }
}

/// A row's summaries; its test against no transfer is left to the caller.
fn row_result(ttt: Vec<(f64, bool)>, total: Vec<f64>) -> RowResult {
    let tv: Vec<f64> = ttt.iter().map(|x| x.0).collect();
    RowResult {
        ttt_mean: mean(&tv),
        ttt_sd: sd(&tv),
        total_mean: mean(&total),
        total_sd: sd(&total),
        censored: ttt.iter().filter(|x| x.1).count(),
        vs_none: None,
        ttt,
        total,
    }
}

/// Analyses `records`: both threshold settings, per-condition summaries, paired tests
/// and the claims of issue 4 item 8 that this table bears on.
///
/// # Panics
/// If `records` name an unknown table.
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
    let source_by_trial: Vec<Vec<(f64, f64)>> = spec
        .conditions
        .iter()
        .map(|c| trials.iter().map(|&t| src_of(t, c)).collect())
        .collect();
    let source: Vec<(f64, f64)> = source_by_trial
        .iter()
        .map(|v| {
            (
                mean(&v.iter().map(|x| x.0).collect::<Vec<_>>()),
                mean(&v.iter().map(|x| x.1).collect::<Vec<_>>()),
            )
        })
        .collect();
    let results: Vec<Vec<RowResult>> = thresholds
        .iter()
        .map(|&(_, th)| {
            let mut rows: Vec<RowResult> = (0..nc)
                .map(|ci| {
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
                    let total = source_by_trial[ci]
                        .iter()
                        .zip(&ttt)
                        .map(|(s, x)| s.0 + x.0)
                        .collect();
                    row_result(ttt, total)
                })
                .collect();
            // Every transfer row is paired, trial by trial, with no transfer (row 0).
            let base_total = rows[0].total.clone();
            for r in rows.iter_mut().skip(1) {
                r.vs_none = paired_t_test(&r.total, &base_total);
            }
            rows
        })
        .collect();
    let claims = results.iter().map(|r| claims(&spec, r)).collect();
    let grid: Vec<f64> = (1..=200)
        .map(|i| records.max_hours * f64::from(i) / 200.0)
        .collect();
    let mean_curves = (0..nc)
        .map(|ci| {
            let curves: Vec<Vec<(f64, f64)>> = trials
                .iter()
                .filter_map(|&t| {
                    records
                        .runs
                        .iter()
                        .find(|r| r.trial == t && r.condition == ci)
                })
                .map(|r| moving_average(&r.cycles, WINDOW))
                .collect();
            grid.iter()
                .map(|&h| {
                    (
                        h,
                        mean(&curves.iter().map(|cv| curve_at(cv, h)).collect::<Vec<_>>()),
                    )
                })
                .collect()
        })
        .collect();
    Analysis {
        spec,
        trials,
        thresholds,
        calibration_hour,
        results,
        claims,
        source,
        source_by_trial,
        mean_curves,
    }
}

fn ttts(r: &RowResult) -> Vec<f64> {
    r.ttt.iter().map(|x| x.0).collect()
}

fn find(spec: &TableSpec, src: (usize, usize), eps: usize, m: Method) -> Option<usize> {
    spec.conditions
        .iter()
        .position(|c| c.source == Some(src) && c.source_episodes == eps && c.method == m)
}

/// `kind` tested as "`a` is lower than `b`".
fn compare(kind: ClaimKind, a: &[f64], b: &[f64]) -> Claim {
    Claim {
        kind,
        test: paired_t_test(a, b).map(|p| ClaimTest {
            a_mean: mean(a),
            b_mean: mean(b),
            test: p,
            outcome: verdict(p.mean_difference, p.p_two_sided),
        }),
    }
}

fn best_of(r: &[RowResult], rows: &[usize]) -> Option<usize> {
    rows.iter()
        .copied()
        .min_by(|&x, &y| mean(&ttts(&r[x])).total_cmp(&mean(&ttts(&r[y]))))
}

/// The claims `spec`'s table bears on, tested on the rows `r` of one threshold setting.
fn claims(spec: &TableSpec, r: &[RowResult]) -> Vec<Claim> {
    let none_t = ttts(&r[0]);
    let mut out = Vec::new();
    let mm = Method::MultipleMappings;
    let censored: usize = r.iter().map(|x| x.ttt.iter().filter(|c| c.1).count()).sum();
    let runs: usize = r.iter().map(|x| x.ttt.len()).sum();
    if censored == runs {
        out.push(Claim {
            kind: ClaimKind::AllCensored {
                cap: r[0].ttt.first().map_or(f64::NAN, |x| x.0),
            },
            test: None,
        });
    }
    match spec.table {
        3 => {
            let rows: Vec<usize> = (1..r.len()).collect();
            if let Some(b) = best_of(r, &rows) {
                out.push(compare(
                    ClaimKind::TransferLowersTime { best: b },
                    &ttts(&r[b]),
                    &none_t,
                ));
            }
            for eps in [800, 1600] {
                if let Some(m) = find(spec, (3, 2), eps, mm) {
                    out.push(compare(
                        ClaimKind::MiddleSourceTraining { episodes: eps },
                        &r[m].total,
                        &r[0].total,
                    ));
                }
            }
        }
        4 | 5 => {
            let rows: Vec<usize> = (1..r.len()).collect();
            if let Some(b) = best_of(r, &rows) {
                out.push(compare(
                    ClaimKind::TransferHelps { best: b },
                    &ttts(&r[b]),
                    &none_t,
                ));
            }
            let of = |src: (usize, usize)| -> Vec<usize> {
                (1..r.len())
                    .filter(|&i| spec.conditions[i].source == Some(src))
                    .collect()
            };
            let small = best_of(r, &of((3, 2)));
            for larger in [(4, 3), (5, 4)] {
                if let (Some(s3), Some(l)) = (small, best_of(r, &of(larger))) {
                    out.push(compare(
                        ClaimKind::SmallSourceHelpsMore {
                            small: s3,
                            larger,
                            large: l,
                        },
                        &ttts(&r[s3]),
                        &ttts(&r[l]),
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
                        ClaimKind::MultipleMappingsBeatNa { episodes: eps },
                        &r[m].total,
                        &r[na].total,
                    ));
                    out.push(Claim {
                        kind: ClaimKind::NaDoesNotLowerTotal { episodes: eps },
                        test: paired_t_test(&r[na].total, &r[0].total).map(|p| {
                            let lowered = p.mean_difference < 0.0 && p.p_two_sided < 0.05;
                            ClaimTest {
                                a_mean: mean(&r[na].total),
                                b_mean: mean(&r[0].total),
                                test: p,
                                outcome: if lowered {
                                    Outcome::NotReproduced
                                } else {
                                    Outcome::Reproduced
                                },
                            }
                        }),
                    });
                }
            }
        }
        _ => {}
    }
    out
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
}
