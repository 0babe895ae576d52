//! The output of the Keepaway experiments: a table's report (tables, paired tests and
//! claims), `trials.csv`, `results.json` and `learning_curves.svg` from an
//! [`Analysis`], and the mapping-usage report and files from
//! [`UsageSummary`]s. Every number shown was computed by
//! [`crate::keepaway::analysis`] or [`crate::keepaway::usage`]; this module only formats.

use crate::formats::{to_json_pretty, write_csv};
use crate::keepaway::analysis::{Analysis, Claim, ClaimKind, ClaimTest, Outcome};
use crate::keepaway::experiment::{TableSpec, WINDOW};
use crate::keepaway::records::Records;
use crate::keepaway::usage::{RunUsage, UsageSummary};
use crate::plot::{Plot, Series};
use serde::Serialize;
use std::fmt::Write as _;
use std::path::Path;
use td_transfer::Error;
use td_transfer::keepaway::Perception;
use td_transfer::keepaway::mapping::{KeepawayMapping, mapping_pool};

// ---- A table's report and files ----

/// The report of a table: per threshold setting, one row per condition (source, time to
/// threshold, total time, censoring, the paired test against no transfer) and the claims.
/// `rec` are the records `a` was computed from.
pub fn report(a: &Analysis, rec: &Records) -> String {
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
    // The default reading is left unsaid, so that reports of it read as before.
    if rec.reading != td_transfer::reading::Reading::PAPER {
        let _ = writeln!(
            s,
            "multiple mappings decide under the reading: {}",
            crate::reading::describe(rec.reading)
        );
    }
    let _ = write!(s, "{}", perception_line(rec.perception));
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
        for (ci, c) in spec.conditions.iter().enumerate() {
            let r = &a.results[ti][ci];
            let cens = r.censored;
            let p = r.vs_none.map_or("-".into(), |p| {
                format!("{:.3} ({:+.2} h)", p.p_two_sided, p.mean_difference)
            });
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
                r.ttt_mean,
                r.ttt_sd,
                r.total_mean,
                r.total_sd,
                r.ttt.len(),
                c.paper_total_hours
            );
        }
        let _ = writeln!(s, "\nclaims ({name} threshold):");
        for claim in &a.claims[ti] {
            let _ = writeln!(s, "- {}", claim_line(spec, claim));
        }
    }
    s
}

fn verdict_text(outcome: Outcome) -> &'static str {
    match outcome {
        Outcome::Reproduced => "REPRODUCED",
        Outcome::DirectionOnly => "direction only (not significant): NOT REPRODUCED",
        Outcome::NotReproduced => "NOT REPRODUCED",
    }
}

fn compared(name: &str, test: Option<&ClaimTest>, what: &str) -> String {
    match test {
        Some(c) => format!(
            "{name}: {:.2} vs {:.2} h {what} (mean difference {:+.2} h, paired p = {:.3}) — {}",
            c.a_mean,
            c.b_mean,
            c.test.mean_difference,
            c.test.p_two_sided,
            verdict_text(c.outcome)
        ),
        None => format!("{name}: too few trials to test"),
    }
}

/// One claim as a line of the report.
pub fn claim_line(spec: &TableSpec, claim: &Claim) -> String {
    let label = |i: usize| spec.conditions[i].label();
    let test = claim.test.as_ref();
    const TTT: &str = "time-to-threshold";
    match claim.kind {
        ClaimKind::AllCensored { cap } => format!(
            "every run is censored at this threshold (cap {cap:.2} h): no claim is testable; the lines below compare lower bounds only"
        ),
        ClaimKind::TransferLowersTime { best } => compared(
            &format!(
                "transfer from 3v2 lowers 4v3 time-to-threshold (best row {})",
                label(best)
            ),
            test,
            TTT,
        ),
        ClaimKind::MiddleSourceTraining { episodes } => compared(
            &format!(
                "total time lower at a middle amount of source training ({episodes} episodes; the paper's best is 1600)"
            ),
            test,
            "total",
        ),
        ClaimKind::TransferHelps { best } => compared(
            &format!(
                "transfer helps {}v{} (best row {})",
                spec.target.0,
                spec.target.1,
                label(best)
            ),
            test,
            TTT,
        ),
        ClaimKind::SmallSourceHelpsMore {
            small,
            larger,
            large,
        } => compared(
            &format!(
                "a small source helps more: best 3v2 row ({}) vs best {}v{} row ({})",
                label(small),
                larger.0,
                larger.1,
                label(large)
            ),
            test,
            TTT,
        ),
        ClaimKind::MultipleMappingsBeatNa { episodes } => compared(
            &format!("multiple mappings beat NA at {episodes} episodes (total time)"),
            test,
            "total",
        ),
        ClaimKind::NaDoesNotLowerTotal { episodes } => match test {
            Some(c) => format!(
                "NA does not lower total time at {episodes} episodes: NA {:.2} vs none {:.2} h (paired p = {:.3}) — {}",
                c.a_mean,
                c.b_mean,
                c.test.p_two_sided,
                match c.outcome {
                    Outcome::NotReproduced => "NOT REPRODUCED (NA is significantly lower)",
                    _ => "REPRODUCED",
                }
            ),
            None => "NA vs none: too few trials".into(),
        },
    }
}

/// `results.json`'s document.
#[derive(Debug, Serialize)]
struct ResultsJson<'a> {
    table: u8,
    target: String,
    /// Written as the `f64` nearest the seed, as the first results files were.
    seed: f64,
    max_hours: f64,
    /// The multiple-mapping rows' reading, each field absent when the default's.
    #[serde(flatten, with = "crate::reading::header")]
    reading: td_transfer::reading::Reading,
    /// Absent for full perception, so results of the first model read as before.
    #[serde(
        skip_serializing_if = "super::is_full",
        with = "crate::reading::by_name"
    )]
    perception: Perception,
    window: usize,
    calibration_hour: f64,
    thresholds: Vec<ThresholdJson<'a>>,
    trials: Vec<TrialJson<'a>>,
}

#[derive(Debug, Serialize)]
struct ThresholdJson<'a> {
    kind: &'a str,
    seconds: f64,
}

#[derive(Debug, Serialize)]
struct TrialJson<'a> {
    trial: usize,
    condition: String,
    method: &'static str,
    source_episodes: usize,
    source_hours: f64,
    source_performance_s: f64,
    threshold_kind: &'a str,
    threshold_s: f64,
    time_to_threshold_h: f64,
    censored: bool,
    total_h: f64,
    target_episodes: usize,
}

/// Writes `trials.csv`, `results.json`, `learning_curves.svg` and `report.txt` to `dir`;
/// `rec` are the records `a` was computed from.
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
                let src = a.source_by_trial[ci][k];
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
                jtrials.push(TrialJson {
                    trial,
                    condition: c.label(),
                    method: c.method.name(),
                    source_episodes: c.source_episodes,
                    source_hours: src.0,
                    source_performance_s: src.1,
                    threshold_kind: tname,
                    threshold_s: *th,
                    time_to_threshold_h: r.ttt[k].0,
                    censored: r.ttt[k].1,
                    total_h: r.total[k],
                    target_episodes: episodes,
                });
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
    let json = ResultsJson {
        table: spec.table,
        target: format!("{}v{}", spec.target.0, spec.target.1),
        seed: rec.seed as f64,
        max_hours: rec.max_hours,
        reading: rec.reading,
        perception: rec.perception,
        window: WINDOW,
        calibration_hour: a.calibration_hour,
        thresholds: a
            .thresholds
            .iter()
            .map(|(kind, seconds)| ThresholdJson {
                kind,
                seconds: *seconds,
            })
            .collect(),
        trials: jtrials,
    };
    let mut text = to_json_pretty(&json)?;
    text.push('\n');
    std::fs::write(dir.join("results.json"), text)?;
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
    for (c, pts) in spec.conditions.iter().zip(&a.mean_curves) {
        plot.series.push(Series::new(c.label(), pts.clone()));
    }
    for (n, th) in &a.thresholds {
        plot.series.push(Series::new(
            format!("{n} threshold {th:.2} s"),
            vec![(0.0, *th), (rec.max_hours, *th)],
        ));
    }
    std::fs::write(dir.join("learning_curves.svg"), plot.to_svg())?;
    std::fs::write(dir.join("report.txt"), report(a, rec))
}

// ---- Mapping usage (`crate::keepaway::usage`) ----

/// `"mates 1,3 takers 0,2"`: the distance ranks a mapping keeps (teammate 1 is the
/// closest to the holder, taker 0 the closest).
pub fn describe(m: &KeepawayMapping) -> String {
    let list = |v: Vec<usize>| v.iter().map(usize::to_string).collect::<Vec<_>>().join(",");
    format!(
        "mates {} takers {}",
        list(m.teammates().collect()),
        list(m.takers().collect())
    )
}

/// The report line naming a perception other than full (full is left unsaid, so that
/// reports of it read as before the choice existed).
fn perception_line(perception: Perception) -> String {
    if super::is_full(&perception) {
        String::new()
    } else {
        format!(
            "players perceive: {} (the soccer server's sees and each player's world model)\n",
            perception.name()
        )
    }
}

/// The mapping-usage report: one row per MM condition of
/// [`crate::keepaway::usage::summarise`]'s output, over `trials` trials.
///
/// # Errors
/// The errors of [`mapping_pool`] (none for a table's own tasks).
pub fn usage_report(
    spec: &TableSpec,
    summaries: &[UsageSummary],
    trials: usize,
    perception: Perception,
) -> Result<String, Error> {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Table {}: mappings chosen by Value-Addition (mean-Q) on {}v{}, {} trials",
        spec.table, spec.target.0, spec.target.1, trials
    );
    let _ = write!(s, "{}", perception_line(perception));
    let _ = writeln!(
        s,
        "| condition | mappings | NA share | effective mappings | keeps closest taker | keeps closest teammate | added to hold s | mean episode s | most chosen | its share | NA share, first hour | NA share, last hour |"
    );
    let _ = writeln!(
        s,
        "|---|---:|---:|---:|---:|---:|---:|---:|---|---:|---:|---:|"
    );
    for u in summaries {
        let c = &spec.conditions[u.condition];
        let pool = mapping_pool(spec.target, c.source.expect("MM has a source"))?;
        let top = pool
            .get(u.top.0)
            .map_or_else(|| "-".into(), |m| describe(&m.state));
        let _ = writeln!(
            s,
            "| {} | {} | {:.3} ± {:.3} | {:.2} ± {:.2} | {:.3} ± {:.3} | {:.3} ± {:.3} | {:.2} ± {:.2} | {:.2} ± {:.2} | {}{} | {:.3} | {:.3} | {:.3} |",
            c.label(),
            u.mappings,
            u.na_share.mean,
            u.na_share.std_dev,
            u.effective.mean,
            u.effective.std_dev,
            u.closest_taker.mean,
            u.closest_taker.std_dev,
            u.closest_mate.mean,
            u.closest_mate.std_dev,
            u.hold_offset.mean,
            u.hold_offset.std_dev,
            u.episode_seconds.mean,
            u.episode_seconds.std_dev,
            top,
            if u.top.0 == 0 { " (NA)" } else { "" },
            u.top.1,
            u.na_share_by_hour.first().copied().unwrap_or(f64::NAN),
            u.na_share_by_hour.last().copied().unwrap_or(f64::NAN),
        );
    }
    let _ = writeln!(
        s,
        "NA share: decisions choosing the nearest-agents mapping / all decisions (uniform choice would give 1/mappings); \
effective mappings: exp(entropy) of the choice counts; keeps closest taker / teammate: share of decisions whose \
mapping keeps the taker (teammate) closest to the holder (uniform choice: Ts/Tt and (Ks-1)/(Kt-1)); \
added to hold: mean source Q-value of hold that Value-Addition added per decision; mean episode: \
the run's mean episode duration; mean ± sd over trials."
    );
    Ok(s)
}

/// Writes `usage.csv` (trial, condition, hour, mapping, kept ranks, choices; zero counts
/// left out), `report.txt` ([`usage_report`]) and `na_share.svg` (NA share per simulated
/// hour) into `dir`; `summaries` are [`crate::keepaway::usage::summarise`]'s of `usage`.
///
/// # Errors
/// File-system errors; a mapping-pool error as [`std::io::ErrorKind::InvalidInput`].
pub fn write_usage_outputs(
    dir: &Path,
    spec: &TableSpec,
    usage: &[RunUsage],
    summaries: &[UsageSummary],
    trials: usize,
    perception: Perception,
) -> std::io::Result<()> {
    let invalid = |e: Error| std::io::Error::new(std::io::ErrorKind::InvalidInput, e.to_string());
    std::fs::create_dir_all(dir)?;
    let mut rows = Vec::new();
    for u in usage {
        let c = &spec.conditions[u.condition];
        let pool =
            mapping_pool(spec.target, c.source.expect("MM has a source")).map_err(invalid)?;
        for (h, counts) in u.per_hour.iter().enumerate() {
            for (m, &n) in counts.iter().enumerate().filter(|(_, n)| **n > 0) {
                rows.push(vec![
                    u.trial.to_string(),
                    c.label(),
                    h.to_string(),
                    m.to_string(),
                    pool.get(m).map_or_else(String::new, |p| describe(&p.state)),
                    n.to_string(),
                ]);
            }
        }
    }
    write_csv(
        &dir.join("usage.csv"),
        &["trial", "condition", "hour", "mapping", "kept", "choices"],
        &rows,
    )?;
    std::fs::write(
        dir.join("report.txt"),
        usage_report(spec, summaries, trials, perception).map_err(invalid)?,
    )?;
    let mut plot = Plot::new(
        format!(
            "Table {} ({}v{}): Value-Addition choices of the NA mapping",
            spec.table, spec.target.0, spec.target.1
        ),
        "simulated target hours",
        "share of decisions",
    );
    for u in summaries {
        let points = u
            .na_share_by_hour
            .iter()
            .enumerate()
            .map(|(h, &y)| (h as f64 + 0.5, y))
            .collect();
        plot.series.push(Series::new(
            format!(
                "{} (uniform {:.3})",
                spec.conditions[u.condition].label(),
                1.0 / u.mappings as f64
            ),
            points,
        ));
    }
    std::fs::write(dir.join("na_share.svg"), plot.to_svg())
}
