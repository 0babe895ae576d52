//! The record file of the Mountain Car transfer experiment: a line-based format that
//! shards write and a merge reads back, so that trials run on several machines can be
//! analysed together.

use crate::mountain_car::experiment::{AgentRun, POOL_SIZE, TrialResult, Usage};
use std::fmt::Write as _;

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
