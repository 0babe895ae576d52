//! Records, analysis and output of the Mountain Car transfer experiment
//! ([`crate::mc_transfer`]): a line-based record file that shards write and a merge
//! reads, time-to-threshold tables, Welch t-tests, Table 2, the verdict on each of the
//! paper's claims, and CSV, JSON and SVG files.

use crate::mc_transfer::{
    AGENTS, AgentRun, POOL_SIZE, THRESHOLD_WINDOW, THRESHOLDS, TrialResult, Usage,
    time_to_threshold,
};
use crate::plot::{Plot, Series};
use crate::report::{Json, write_csv};
use crate::stats::Summary;
use crate::stats::welch_t_test;
use std::fmt::Write as _;
use std::path::Path;
use td_transfer::mountain_car::MAPPING_KINDS;

/// The first line of a record file.
pub const RECORDS_HEADER: &str = "# td-transfer mc_transfer records v1";

/// The settings a record file was made with; shards merge only when these agree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RecordSettings {
    /// Source training episodes.
    pub source_episodes: usize,
    /// Target episodes per agent.
    pub target_episodes: usize,
    /// Base seed.
    pub base_seed: u64,
    /// Whether mapped source states were clamped to MC2D's bounds.
    pub clamp_source_states: bool,
}

fn join<T: ToString>(values: impl IntoIterator<Item = T>) -> String {
    values
        .into_iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join(",")
}

/// Writes `trials` as a record file: a `settings` line, one `source` line per trial and
/// one `agent` line per agent run (steps, then usage counts and state sums), and an
/// `end <trials>` line that tells a complete file from a truncated one.
pub fn records_to_string(settings: &RecordSettings, trials: &[TrialResult]) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "{RECORDS_HEADER}");
    let _ = writeln!(
        out,
        "settings {} {} {} {}",
        settings.source_episodes,
        settings.target_episodes,
        settings.base_seed,
        u8::from(settings.clamp_source_states)
    );
    for t in trials {
        let _ = writeln!(out, "source {} {}", t.trial, join(&t.source_steps));
        for a in &t.agents {
            let sums = a.usage.state_sum.iter().flatten();
            let _ = writeln!(
                out,
                "agent {} {} {} {} {} {} {}",
                a.agent,
                a.trial,
                a.seed,
                join(&a.steps),
                a.usage.decisions,
                join(a.usage.chosen),
                join(sums)
            );
        }
    }
    let _ = writeln!(out, "end {}", trials.len());
    out
}

fn parse_list<T: std::str::FromStr>(field: Option<&str>, what: &str) -> Result<Vec<T>, String> {
    let field = field.ok_or(format!("missing {what}"))?;
    field
        .split(',')
        .map(|v| v.parse().map_err(|_| format!("bad {what} value {v:?}")))
        .collect()
}

fn parse_one<T: std::str::FromStr>(field: Option<&str>, what: &str) -> Result<T, String> {
    let field = field.ok_or(format!("missing {what}"))?;
    field.parse().map_err(|_| format!("bad {what} {field:?}"))
}

/// Parses a record file back into its settings and trials.
///
/// # Errors
/// A message naming the line for a missing header, an unknown record, a malformed field,
/// an agent line without its trial's source line, or a missing or wrong `end` line.
pub fn records_from_str(text: &str) -> Result<(RecordSettings, Vec<TrialResult>), String> {
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, h)) if h == RECORDS_HEADER => {}
        _ => {
            return Err(format!(
                "not a record file (first line must be {RECORDS_HEADER:?})"
            ));
        }
    }
    let mut settings = None;
    let mut trials: Vec<TrialResult> = Vec::new();
    let mut complete = false;
    for (n, line) in lines {
        if complete {
            return Err(format!("line {}: data after the end line", n + 1));
        }
        let at = |e: String| format!("line {}: {e}", n + 1);
        let mut f = line.split_whitespace();
        match f.next() {
            None => {}
            Some("settings") => {
                settings = Some(RecordSettings {
                    source_episodes: parse_one(f.next(), "source episodes").map_err(at)?,
                    target_episodes: parse_one(f.next(), "target episodes").map_err(at)?,
                    base_seed: parse_one(f.next(), "seed").map_err(at)?,
                    clamp_source_states: parse_one::<u8>(f.next(), "clamp flag").map_err(at)? == 1,
                });
            }
            Some("source") => {
                let trial = parse_one(f.next(), "trial").map_err(at)?;
                let source_steps = parse_list(f.next(), "source steps").map_err(at)?;
                trials.push(TrialResult {
                    trial,
                    source_steps,
                    agents: Vec::new(),
                });
            }
            Some("agent") => {
                let agent: String = parse_one(f.next(), "agent").map_err(at)?;
                let trial: usize = parse_one(f.next(), "trial").map_err(at)?;
                let seed = parse_one(f.next(), "seed").map_err(at)?;
                let steps = parse_list(f.next(), "steps").map_err(at)?;
                let decisions = parse_one(f.next(), "decisions").map_err(at)?;
                let chosen: Vec<u64> = parse_list(f.next(), "usage counts").map_err(at)?;
                let sums: Vec<f64> = parse_list(f.next(), "usage state sums").map_err(at)?;
                if chosen.len() != POOL_SIZE || sums.len() != 4 * POOL_SIZE {
                    return Err(at("usage has the wrong number of values".into()));
                }
                let mut usage = Usage::empty();
                usage.decisions = decisions;
                usage.chosen.copy_from_slice(&chosen);
                for (i, s) in usage.state_sum.iter_mut().enumerate() {
                    s.copy_from_slice(&sums[4 * i..4 * i + 4]);
                }
                let t = trials
                    .iter_mut()
                    .rev()
                    .find(|t| t.trial == trial)
                    .ok_or_else(|| {
                        at(format!(
                            "agent line for trial {trial} before its source line"
                        ))
                    })?;
                t.agents.push(AgentRun {
                    agent,
                    trial,
                    seed,
                    steps,
                    usage,
                });
            }
            Some("end") => {
                let count: usize = parse_one(f.next(), "trial count").map_err(at)?;
                if count != trials.len() {
                    return Err(at(format!(
                        "end line counts {count} trials, the file has {}",
                        trials.len()
                    )));
                }
                complete = true;
            }
            Some(other) => return Err(at(format!("unknown record {other:?}"))),
        }
    }
    if !complete {
        return Err("the file ends without its end line (truncated?)".into());
    }
    let settings = settings.ok_or("no settings line")?;
    Ok((settings, trials))
}

/// Combines shards: the settings must agree and each trial must appear once.
///
/// # Errors
/// A message on disagreeing settings or a repeated trial.
pub fn merge(
    parts: Vec<(RecordSettings, Vec<TrialResult>)>,
) -> Result<(RecordSettings, Vec<TrialResult>), String> {
    let mut iter = parts.into_iter();
    let (settings, mut trials) = iter.next().ok_or("nothing to merge")?;
    for (s, t) in iter {
        if s != settings {
            return Err(format!(
                "shards disagree on settings: {settings:?} vs {s:?}"
            ));
        }
        trials.extend(t);
    }
    trials.sort_by_key(|t| t.trial);
    if trials.windows(2).any(|w| w[0].trial == w[1].trial) {
        return Err("a trial appears in more than one shard".into());
    }
    Ok((settings, trials))
}

/// One agent's time to one threshold in one trial.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reach {
    /// Target episodes until the threshold (all episodes when censored).
    pub episodes: usize,
    /// Environment steps until the threshold (all steps when censored).
    pub steps: u64,
    /// The run ended before its 10-episode mean reached the threshold.
    pub censored: bool,
}

/// Time to `threshold` for one run, with a censored run counted at its whole length.
pub fn reach(steps: &[u32], threshold: f64) -> Reach {
    match time_to_threshold(steps, threshold, THRESHOLD_WINDOW) {
        Some((episodes, steps)) => Reach {
            episodes,
            steps,
            censored: false,
        },
        None => Reach {
            episodes: steps.len(),
            steps: steps.iter().map(|&s| u64::from(s)).sum(),
            censored: true,
        },
    }
}

/// The per-trial summary score of a run: its time to threshold in environment steps,
/// averaged over [`THRESHOLDS`] (the area under Fig. 2's curve divided by the number of
/// thresholds); censored thresholds count at the run's whole length, a lower bound.
pub fn score(steps: &[u32]) -> f64 {
    THRESHOLDS
        .iter()
        .map(|&t| reach(steps, t).steps as f64)
        .sum::<f64>()
        / THRESHOLDS.len() as f64
}

fn runs_of<'a>(trials: &'a [TrialResult], agent: &str) -> Vec<&'a AgentRun> {
    trials
        .iter()
        .flat_map(|t| t.agents.iter())
        .filter(|a| a.agent == agent)
        .collect()
}

fn agent_names() -> Vec<&'static str> {
    AGENTS.iter().map(|a| a.name()).collect()
}

/// A claim of the paper and what we measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Verdict {
    /// The claim in a few words.
    pub claim: String,
    /// "reproduced", "not reproduced", or a qualified reading.
    pub verdict: String,
    /// The numbers behind it.
    pub evidence: String,
}

/// The full analysis of a set of trials.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// The settings.
    pub settings: RecordSettings,
    /// Number of trials.
    pub trials: usize,
    /// The text report (tables and verdicts).
    pub text: String,
    /// The verdicts.
    pub verdicts: Vec<Verdict>,
    /// JSON of every trial and the summary.
    pub json: Json,
}

const VA_MEAN: &str = "value-addition-mean";
const VA_MAX: &str = "value-addition-max";
const NO_TRANSFER: &str = "no-transfer";
const RANDOM: &str = "random-mapping";
const REUSE: &str = "q-value-reuse";

fn compare(a: &str, b: &str, trials: &[TrialResult]) -> (Summary, Summary, Option<f64>) {
    let sa: Vec<f64> = runs_of(trials, a).iter().map(|r| score(&r.steps)).collect();
    let sb: Vec<f64> = runs_of(trials, b).iter().map(|r| score(&r.steps)).collect();
    let p = welch_t_test(&sa, &sb).map(|w| w.p_two_sided);
    (Summary::of(&sa), Summary::of(&sb), p)
}

fn fmt_p(p: Option<f64>) -> String {
    match p {
        None => "n/a".into(),
        Some(p) if p < 0.001 => format!("{p:.0e}"),
        Some(p) => format!("{p:.3}"),
    }
}

/// Mean steps over the last 100 target episodes (or all, when fewer) of a run.
pub fn asymptote(steps: &[u32]) -> f64 {
    let tail = &steps[steps.len().saturating_sub(100)..];
    tail.iter().map(|&s| f64::from(s)).sum::<f64>() / tail.len().max(1) as f64
}

/// Analyses the trials: tables, tests and verdicts.
///
/// # Panics
/// If `trials` is empty.
pub fn analyse(settings: RecordSettings, trials: &[TrialResult]) -> Analysis {
    assert!(!trials.is_empty(), "no trials to analyse");
    let names = agent_names();
    let mut text = String::new();
    let n = trials.len();
    let _ = writeln!(
        text,
        "Mountain Car 2D -> 3D transfer: {n} trials, source {} episodes, target {} episodes, base seed {}{}\n",
        settings.source_episodes,
        settings.target_episodes,
        settings.base_seed,
        if settings.clamp_source_states {
            ", mapped source states clamped to MC2D's bounds (not the paper's method)"
        } else {
            ""
        }
    );

    let _ = writeln!(
        text,
        "Time to threshold: target-task environment steps (thousands) until the mean of the last {THRESHOLD_WINDOW} episodes is at or below the threshold;\nmean ± sd over trials that reached it, [reached/trials]; '-' when none did."
    );
    let _ = write!(text, "{:<22}", "threshold (steps)");
    for t in THRESHOLDS {
        let _ = write!(text, "{:>17}", t);
    }
    let _ = writeln!(text);
    for name in &names {
        let runs = runs_of(trials, name);
        let _ = write!(text, "{name:<22}");
        for t in THRESHOLDS {
            let reached: Vec<f64> = runs
                .iter()
                .map(|r| reach(&r.steps, t))
                .filter(|r| !r.censored)
                .map(|r| r.steps as f64 / 1000.0)
                .collect();
            let cell = if reached.is_empty() {
                format!("- [0/{}]", runs.len())
            } else {
                let s = Summary::of(&reached);
                format!(
                    "{:.0}±{:.0} [{}/{}]",
                    s.mean,
                    s.std_dev,
                    reached.len(),
                    runs.len()
                )
            };
            let _ = write!(text, "{cell:>17}");
        }
        let _ = writeln!(text);
    }

    let _ = writeln!(
        text,
        "\nWelch t-tests, Value-Addition (mean) against each agent, time to threshold in steps (censored runs at their full length):"
    );
    let _ = write!(text, "{:<22}", "p-value at threshold");
    for t in THRESHOLDS {
        let _ = write!(text, "{:>9}", t);
    }
    let _ = writeln!(text, "{:>12}", "score");
    let va_runs = runs_of(trials, VA_MEAN);
    for name in names.iter().filter(|&&n| n != VA_MEAN) {
        let other = runs_of(trials, name);
        let _ = write!(text, "{name:<22}");
        for t in THRESHOLDS {
            let a: Vec<f64> = va_runs
                .iter()
                .map(|r| reach(&r.steps, t).steps as f64)
                .collect();
            let b: Vec<f64> = other
                .iter()
                .map(|r| reach(&r.steps, t).steps as f64)
                .collect();
            let _ = write!(
                text,
                "{:>9}",
                fmt_p(welch_t_test(&a, &b).map(|w| w.p_two_sided))
            );
        }
        let (_, _, p) = compare(VA_MEAN, name, trials);
        let _ = writeln!(text, "{:>12}", fmt_p(p));
    }

    let _ = writeln!(
        text,
        "\nScore = time to threshold averaged over the {} thresholds (thousands of steps; lower is better), mean ± standard error:",
        THRESHOLDS.len()
    );
    for name in &names {
        let s: Vec<f64> = runs_of(trials, name)
            .iter()
            .map(|r| score(&r.steps) / 1000.0)
            .collect();
        let s = Summary::of(&s);
        let _ = writeln!(text, "  {name:<22} {:>9.1} ± {:.1}", s.mean, s.std_error());
    }

    let _ = writeln!(
        text,
        "\nAsymptote = mean steps over the last 100 target episodes, mean ± standard error; Welch p against Value-Addition (mean):"
    );
    let va_tail: Vec<f64> = va_runs.iter().map(|r| asymptote(&r.steps)).collect();
    for name in &names {
        let tail: Vec<f64> = runs_of(trials, name)
            .iter()
            .map(|r| asymptote(&r.steps))
            .collect();
        let s = Summary::of(&tail);
        let p = if *name == VA_MEAN {
            None
        } else {
            welch_t_test(&va_tail, &tail).map(|w| w.p_two_sided)
        };
        let _ = writeln!(
            text,
            "  {name:<22} {:>8.1} ± {:.1}   p = {}",
            s.mean,
            s.std_error(),
            fmt_p(p)
        );
    }

    let mut table2 = Vec::new();
    for agent in [VA_MEAN, VA_MAX] {
        let mut total = Usage::empty();
        for r in runs_of(trials, agent) {
            total.add(&r.usage);
        }
        let _ = writeln!(
            text,
            "\nTable 2 for {agent}: share of decisions and mean MC3D state where each mapping was chosen ({} decisions)",
            total.decisions
        );
        let _ = writeln!(
            text,
            "{:>3} {:<18} {:>7} {:>8} {:>8} {:>10} {:>10}",
            "#", "kind", "share%", "mean x", "mean y", "mean vx", "mean vy"
        );
        let mut rows = Vec::new();
        for (i, kind) in MAPPING_KINDS.iter().enumerate() {
            let share = 100.0 * total.share(i);
            let m = total.mean_state(i);
            let cells = m.map_or("-".to_string(), |m| {
                format!("{:>8.3} {:>8.3} {:>10.5} {:>10.5}", m[0], m[1], m[2], m[3])
            });
            let _ = writeln!(text, "{i:>3} {kind:<18} {share:>7.1} {cells}");
            rows.push(Json::Obj(vec![
                ("mapping".into(), Json::Num(i as f64)),
                ("kind".into(), Json::Str((*kind).into())),
                ("share".into(), Json::Num(total.share(i))),
                (
                    "mean_state".into(),
                    m.map_or(Json::Null, |m| {
                        Json::Arr(m.iter().map(|&v| Json::Num(v)).collect())
                    }),
                ),
            ]));
        }
        table2.push((agent.to_string(), Json::Arr(rows), total));
    }

    // The claims of §5.1.
    let mut verdicts = Vec::new();
    let significance = |better: bool, p: Option<f64>| match (better, p) {
        (true, Some(p)) if p < 0.05 => "reproduced",
        (true, _) => "direction reproduced, not significant",
        (false, _) => "not reproduced",
    };
    let (va, nt, p) = compare(VA_MEAN, NO_TRANSFER, trials);
    verdicts.push(Verdict {
        claim: "Value-Addition (mean) beats no transfer (p < 0.05)".into(),
        verdict: significance(va.mean < nt.mean, p).into(),
        evidence: format!(
            "score {:.0} vs {:.0} steps, Welch p = {}",
            va.mean,
            nt.mean,
            fmt_p(p)
        ),
    });
    let (rm, nt2, p) = compare(RANDOM, NO_TRANSFER, trials);
    verdicts.push(Verdict {
        claim: "a random mapping is worse than no transfer".into(),
        verdict: significance(rm.mean > nt2.mean, p).into(),
        evidence: format!(
            "score {:.0} vs {:.0} steps, Welch p = {}",
            rm.mean,
            nt2.mean,
            fmt_p(p)
        ),
    });
    let (va2, mx, p) = compare(VA_MEAN, VA_MAX, trials);
    verdicts.push(Verdict {
        claim: "the mean criterion beats the max criterion (p < 0.05)".into(),
        verdict: significance(va2.mean < mx.mean, p).into(),
        evidence: format!(
            "score {:.0} vs {:.0} steps, Welch p = {}",
            va2.mean,
            mx.mean,
            fmt_p(p)
        ),
    });
    let (va3, qr, p) = compare(VA_MEAN, REUSE, trials);
    let at_least = if va3.mean <= qr.mean {
        "reproduced"
    } else if p.is_some_and(|p| p < 0.05) {
        "not reproduced"
    } else {
        "not reproduced in the mean, difference not significant"
    };
    verdicts.push(Verdict {
        claim: "Value-Addition is at least as good as Q-value reuse with Table 1's mapping".into(),
        verdict: at_least.into(),
        evidence: format!(
            "score {:.0} vs {:.0} steps, Welch p = {}",
            va3.mean,
            qr.mean,
            fmt_p(p)
        ),
    });
    let usage = &table2[0].2;
    let non_intuitive_actions: f64 = [5, 6].iter().map(|&i| usage.share(i)).sum();
    let intuitive: f64 = (0..4).map(|i| usage.share(i)).sum();
    verdicts.push(Verdict {
        claim: "Value-Addition never selects mappings with non-intuitive actions".into(),
        verdict: if usage.chosen[5] + usage.chosen[6] == 0 {
            "reproduced"
        } else {
            "not reproduced"
        }
        .into(),
        evidence: format!(
            "mappings 5 and 6 chosen in {:.2}% of decisions",
            100.0 * non_intuitive_actions
        ),
    });
    verdicts.push(Verdict {
        claim: "Value-Addition selects intuitive mappings most of the time (paper: 59.8%)".into(),
        verdict: if intuitive > 0.5 {
            "reproduced"
        } else {
            "not reproduced"
        }
        .into(),
        evidence: format!(
            "mappings 0-3 chosen in {:.1}% of decisions",
            100.0 * intuitive
        ),
    });
    let _ = writeln!(text, "\nClaims of §5.1:");
    for v in &verdicts {
        let _ = writeln!(text, "  [{}] {}: {}", v.verdict, v.claim, v.evidence);
    }

    let json = Json::Obj(vec![
        (
            "settings".into(),
            Json::Obj(vec![
                (
                    "source_episodes".into(),
                    Json::Num(settings.source_episodes as f64),
                ),
                (
                    "target_episodes".into(),
                    Json::Num(settings.target_episodes as f64),
                ),
                (
                    "base_seed".into(),
                    Json::Str(settings.base_seed.to_string()),
                ),
                ("trials".into(), Json::Num(n as f64)),
                (
                    "clamp_source_states".into(),
                    Json::Bool(settings.clamp_source_states),
                ),
                (
                    "thresholds".into(),
                    Json::Arr(THRESHOLDS.iter().map(|&t| Json::Num(t)).collect()),
                ),
            ]),
        ),
        (
            "verdicts".into(),
            Json::Arr(
                verdicts
                    .iter()
                    .map(|v| {
                        Json::Obj(vec![
                            ("claim".into(), Json::Str(v.claim.clone())),
                            ("verdict".into(), Json::Str(v.verdict.clone())),
                            ("evidence".into(), Json::Str(v.evidence.clone())),
                        ])
                    })
                    .collect(),
            ),
        ),
        (
            "table2".into(),
            Json::Obj(
                table2
                    .iter()
                    .map(|(a, j, _)| (a.clone(), j.clone()))
                    .collect(),
            ),
        ),
        (
            "runs".into(),
            Json::Arr(
                trials
                    .iter()
                    .flat_map(|t| t.agents.iter())
                    .map(|r| {
                        Json::Obj(vec![
                            ("agent".into(), Json::Str(r.agent.clone())),
                            ("trial".into(), Json::Num(r.trial as f64)),
                            ("seed".into(), Json::Str(r.seed.to_string())),
                            (
                                "time_to_threshold".into(),
                                Json::Arr(
                                    THRESHOLDS
                                        .iter()
                                        .map(|&t| {
                                            let x = reach(&r.steps, t);
                                            Json::Obj(vec![
                                                ("threshold".into(), Json::Num(t)),
                                                ("episodes".into(), Json::Num(x.episodes as f64)),
                                                ("steps".into(), Json::Num(x.steps as f64)),
                                                ("censored".into(), Json::Bool(x.censored)),
                                            ])
                                        })
                                        .collect(),
                                ),
                            ),
                            (
                                "steps".into(),
                                Json::Arr(
                                    r.steps.iter().map(|&s| Json::Num(f64::from(s))).collect(),
                                ),
                            ),
                        ])
                    })
                    .collect(),
            ),
        ),
    ]);
    Analysis {
        settings,
        trials: n,
        text,
        verdicts,
        json,
    }
}

/// Fig. 2: mean time to threshold (thousands of steps, over trials that reached it)
/// against the threshold, one line per agent, with ± standard-error bands.
pub fn time_to_threshold_plot(trials: &[TrialResult]) -> Plot {
    let mut plot = Plot::new(
        "Mountain Car 3D: time to threshold (Fig. 2)",
        "threshold (steps to goal, mean of 10 episodes)",
        "target training time (thousands of steps)",
    );
    for name in agent_names() {
        let runs = runs_of(trials, name);
        let mut points = Vec::new();
        let mut err = Vec::new();
        for t in THRESHOLDS {
            let reached: Vec<f64> = runs
                .iter()
                .map(|r| reach(&r.steps, t))
                .filter(|r| !r.censored)
                .map(|r| r.steps as f64 / 1000.0)
                .collect();
            if reached.is_empty() {
                points.push((t, f64::NAN));
                err.push(f64::NAN);
            } else {
                let s = Summary::of(&reached);
                points.push((t, s.mean));
                err.push(s.std_error());
            }
        }
        plot.series.push(Series::new(name, points).with_y_err(err));
    }
    plot
}

/// Learning curves: steps per episode, mean over trials in windows of 10 episodes.
pub fn learning_curve_plot(trials: &[TrialResult]) -> Plot {
    let mut plot = Plot::new(
        "Mountain Car 3D learning curves (10-episode means)",
        "target episode",
        "steps to goal",
    );
    plot.log_y = true;
    for name in agent_names() {
        let runs = runs_of(trials, name);
        let len = runs.iter().map(|r| r.steps.len()).min().unwrap_or(0);
        let points = (0..len / 10)
            .map(|w| {
                let sum: f64 = runs
                    .iter()
                    .map(|r| {
                        r.steps[w * 10..w * 10 + 10]
                            .iter()
                            .map(|&s| f64::from(s))
                            .sum::<f64>()
                    })
                    .sum();
                ((w * 10 + 10) as f64, sum / (10 * runs.len()) as f64)
            })
            .collect();
        plot.series.push(Series::new(name, points));
    }
    plot
}

/// Writes `report.txt`, `results.json`, `time_to_threshold.csv`, `curves.csv`,
/// `time_to_threshold.svg` and `learning_curves.svg` into `dir`.
///
/// # Errors
/// Any I/O error.
pub fn write_outputs(
    dir: &Path,
    analysis: &Analysis,
    trials: &[TrialResult],
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    std::fs::write(dir.join("report.txt"), &analysis.text)?;
    std::fs::write(dir.join("results.json"), analysis.json.to_string_pretty())?;
    let mut rows = Vec::new();
    let mut curve_rows = Vec::new();
    for r in trials.iter().flat_map(|t| t.agents.iter()) {
        for t in THRESHOLDS {
            let x = reach(&r.steps, t);
            rows.push(vec![
                r.agent.clone(),
                r.trial.to_string(),
                r.seed.to_string(),
                t.to_string(),
                x.episodes.to_string(),
                x.steps.to_string(),
                x.censored.to_string(),
            ]);
        }
        for (e, s) in r.steps.iter().enumerate() {
            curve_rows.push(vec![
                r.agent.clone(),
                r.trial.to_string(),
                (e + 1).to_string(),
                s.to_string(),
            ]);
        }
    }
    write_csv(
        &dir.join("time_to_threshold.csv"),
        &[
            "agent",
            "trial",
            "seed",
            "threshold",
            "episodes",
            "steps",
            "censored",
        ],
        &rows,
    )?;
    write_csv(
        &dir.join("curves.csv"),
        &["agent", "trial", "episode", "steps"],
        &curve_rows,
    )?;
    std::fs::write(
        dir.join("time_to_threshold.svg"),
        time_to_threshold_plot(trials).to_svg(),
    )?;
    std::fs::write(
        dir.join("learning_curves.svg"),
        learning_curve_plot(trials).to_svg(),
    )?;
    Ok(())
}
