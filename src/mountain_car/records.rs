//! The record file of the Mountain Car transfer experiment: versioned JSON Lines that
//! shards write and a merge reads back, so that trials run on several machines can be
//! analysed together.
//!
//! # Format (version 2)
//!
//! UTF-8 JSON Lines ([`crate::formats`]): a header object on line 1, then one object per
//! line, every line ended by `\n`. Floats are JSON numbers in the shortest form that reads
//! back to the same `f64`; a non-finite one is the string `"NaN"`, `"inf"` or `"-inf"`.
//!
//! The header, e.g.
//! `{"format":"td-transfer/mc_transfer-records","version":2,"lines":18,"source_episodes":1600,"target_episodes":300,"base_seed":1,"clamp_source_states":false}`:
//!
//! | field | type | meaning |
//! |---|---|---|
//! | `format` | string | always [`FORMAT`] |
//! | `version` | integer | [`VERSION`] |
//! | `lines` | integer | record lines after the header (a shorter file is truncated) |
//! | `source_episodes` | integer | MC2D source training episodes per trial |
//! | `target_episodes` | integer | MC3D target episodes per agent |
//! | `base_seed` | integer | base seed (0 to 2⁶⁴ − 1) |
//! | `clamp_source_states` | boolean | mapped source states clamped to MC2D's bounds |
//! | `source_bits` | integer | log2 of the source's weight table; absent: 20 |
//! | `start`, `recognition`, `ties` | strings | Value-Addition's reading ([`crate::reading`]); each absent when the default's (`negative-infinity`, `none`, `first`) |
//! | `trials` | integer | shard files only: trials of the whole experiment |
//! | `shard` | string | shard files only: `"I/N"`, the `--shard` that wrote the file |
//!
//! A file without `shard` holds a whole run. A merge ([`merge`]) uses `trials` and
//! `shard` to refuse a set of shard files with a shard missing or repeated; readers of
//! files written before these two fields existed read such files as whole runs.
//!
//! A `source` line per trial, before that trial's `agent` lines, e.g.
//! `{"kind":"source","trial":0,"steps":[1347,1106,601]}`:
//!
//! | field | type | meaning |
//! |---|---|---|
//! | `trial` | integer | trial index |
//! | `steps` | integers | steps of every source episode |
//!
//! An `agent` line per agent run, e.g.
//! `{"kind":"agent","agent":"no-transfer","trial":0,"seed":168607,"steps":[5000,4213],"decisions":0,"chosen":[0,0,0,0,0,0,0],"state_sum":[[0.0,0.0,0.0,0.0],…]}`:
//!
//! | field | type | meaning |
//! |---|---|---|
//! | `agent` | string | the method's name |
//! | `trial` | integer | trial index |
//! | `seed` | integer | the seed the agent learned from (0 to 2⁶⁴ − 1) |
//! | `steps` | integers | steps of every target episode |
//! | `decisions` | integer | mapping decisions recorded |
//! | `chosen` | 7 integers | decisions that chose each mapping of the pool |
//! | `state_sum` | 7 × 4 floats | per mapping, the sum of the MC3D states `[x, y, ẋ, ẏ]` (the task's position and velocity units) where it was chosen |
//!
//! Version 1 was a space-separated text format (`# td-transfer mc_transfer records v1`);
//! `examples/convert_records.rs` converts it.

use crate::formats::{Real, RecordsError, read_json_lines, write_json_lines};
use crate::mountain_car::experiment::{AgentRun, POOL_SIZE, TrialResult, Usage};
use crate::trials::{Shard, ShardPart, check_shard_set};
use serde::{Deserialize, Serialize};
use td_transfer::reading::Reading;

/// The `"format"` of the header line.
pub const FORMAT: &str = "td-transfer/mc_transfer-records";

/// The format version this build writes and reads.
pub const VERSION: u32 = 2;

/// The settings a record file was made with; shards merge only when these agree.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RecordSettings {
    /// Source training episodes.
    pub source_episodes: usize,
    /// Target episodes per agent.
    pub target_episodes: usize,
    /// Base seed.
    pub base_seed: u64,
    /// Whether mapped source states were clamped to MC2D's bounds.
    pub clamp_source_states: bool,
    /// log2 of the source's weight table (the paper's setup: 20, left out of the header
    /// then).
    #[serde(
        default = "paper_source_bits",
        skip_serializing_if = "is_paper_source_bits"
    )]
    pub source_bits: u32,
    /// Value-Addition's reading ([`crate::reading::header`]).
    #[serde(flatten, with = "crate::reading::header")]
    pub reading: Reading,
}

impl RecordSettings {
    /// The paper's setup (2^20 source weights, [`Reading::PAPER`]) with these episodes,
    /// seed and clamping.
    pub fn paper(
        source_episodes: usize,
        target_episodes: usize,
        base_seed: u64,
        clamp_source_states: bool,
    ) -> Self {
        Self {
            source_episodes,
            target_episodes,
            base_seed,
            clamp_source_states,
            source_bits: PAPER_SOURCE_BITS,
            reading: Reading::PAPER,
        }
    }
}

/// log2 of the paper's source table size.
pub const PAPER_SOURCE_BITS: u32 = 20;

fn paper_source_bits() -> u32 {
    PAPER_SOURCE_BITS
}

fn is_paper_source_bits(bits: &u32) -> bool {
    *bits == PAPER_SOURCE_BITS
}

/// The header's settings (after `format`, `version` and `lines`); the shard fields are
/// written by shards only, so a whole run's header is the settings alone.
#[derive(Debug, Serialize, Deserialize)]
struct Header {
    #[serde(flatten)]
    settings: RecordSettings,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    trials: Option<usize>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    shard: Option<Shard>,
}

/// One record file as a merge sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// The settings the file was made with.
    pub settings: RecordSettings,
    /// The file's shard and the trial count of the whole experiment; `None` for a whole
    /// run.
    pub shard: Option<(Shard, usize)>,
    /// The trials the file holds, in file order.
    pub trials: Vec<TrialResult>,
}

/// A record line.
#[derive(Debug, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum Line {
    Source {
        trial: usize,
        steps: Vec<u32>,
    },
    Agent {
        agent: String,
        trial: usize,
        seed: u64,
        steps: Vec<u32>,
        decisions: u64,
        chosen: [u64; POOL_SIZE],
        /// Boxed: the other variant is small.
        state_sum: Box<[[Real; 4]; POOL_SIZE]>,
    },
}

/// Writes `trials` as a record file (format version 2, see the module docs): the header
/// with `settings`, then per trial a `source` line and one `agent` line per agent run.
pub fn records_to_string(settings: &RecordSettings, trials: &[TrialResult]) -> String {
    write_records(settings, None, trials)
}

/// Writes the record file of shard `shard` of an experiment of `total` trials, holding
/// `trials` (the shard's): [`records_to_string`]'s text with `trials` and `shard` in the
/// header.
pub fn shard_records_to_string(
    settings: &RecordSettings,
    shard: Shard,
    total: usize,
    trials: &[TrialResult],
) -> String {
    write_records(settings, Some((shard, total)), trials)
}

/// The record file's text, with a shard tag when `shard` is given.
fn write_records(
    settings: &RecordSettings,
    shard: Option<(Shard, usize)>,
    trials: &[TrialResult],
) -> String {
    let header = Header {
        settings: *settings,
        trials: shard.map(|(_, total)| total),
        shard: shard.map(|(s, _)| s),
    };
    let mut lines = Vec::new();
    for t in trials {
        lines.push(Line::Source {
            trial: t.trial,
            steps: t.source_steps.clone(),
        });
        for a in &t.agents {
            lines.push(Line::Agent {
                agent: a.agent.clone(),
                trial: a.trial,
                seed: a.seed,
                steps: a.steps.clone(),
                decisions: a.usage.decisions,
                chosen: a.usage.chosen,
                state_sum: Box::new(a.usage.state_sum.map(|s| s.map(Real))),
            });
        }
    }
    write_json_lines(FORMAT, VERSION, &header, &lines)
}

/// Parses a record file back into its settings and trials (a shard tag is read and
/// dropped; [`part_from_str`] keeps it).
///
/// # Errors
/// As [`part_from_str`].
pub fn records_from_str(text: &str) -> Result<(RecordSettings, Vec<TrialResult>), RecordsError> {
    part_from_str(text).map(|p| (p.settings, p.trials))
}

/// Parses a record file, whole run or shard, for [`merge`].
///
/// # Errors
/// A [`RecordsError`] for a file that is empty, of another format or version, truncated,
/// or has a line that does not parse (an unknown `kind`, a missing or extra field, a
/// usage of the wrong size); [`RecordsError::Invalid`] for a header with only one of
/// `trials` and `shard`, or an `agent` line without an earlier `source` line of its
/// trial.
pub fn part_from_str(text: &str) -> Result<Part, RecordsError> {
    let (header, lines): (Header, Vec<(usize, Line)>) = read_json_lines(text, FORMAT, VERSION)?;
    let shard = match (header.shard, header.trials) {
        (Some(s), Some(total)) => Some((s, total)),
        (None, None) => None,
        _ => {
            return Err(RecordsError::Invalid {
                line: 1,
                message: "a header needs both `shard` and `trials`, or neither".into(),
            });
        }
    };
    let mut trials: Vec<TrialResult> = Vec::new();
    for (n, line) in lines {
        match line {
            Line::Source { trial, steps } => trials.push(TrialResult {
                trial,
                source_steps: steps,
                agents: Vec::new(),
            }),
            Line::Agent {
                agent,
                trial,
                seed,
                steps,
                decisions,
                chosen,
                state_sum,
            } => {
                let t = trials
                    .iter_mut()
                    .rev()
                    .find(|t| t.trial == trial)
                    .ok_or_else(|| RecordsError::Invalid {
                        line: n,
                        message: format!("agent line for trial {trial} before its source line"),
                    })?;
                let usage = Usage {
                    decisions,
                    chosen,
                    state_sum: state_sum.map(|s| s.map(|x| x.0)),
                };
                t.agents.push(AgentRun {
                    agent,
                    trial,
                    seed,
                    steps,
                    usage,
                });
            }
        }
    }
    Ok(Part {
        settings: header.settings,
        shard,
        trials,
    })
}

/// Combines the record files of one experiment: either one whole run's file, or every
/// shard `0/N` … `N-1/N` once, made with the same settings, each holding exactly its own
/// trials ([`check_shard_set`]). The trials come out in trial order.
///
/// # Errors
/// [`RecordsError::Shards`] naming the first problem: no files, files of different
/// splits or settings, shards missing or repeated, or a file whose trials are not its
/// shard's.
pub fn merge(parts: Vec<Part>) -> Result<(RecordSettings, Vec<TrialResult>), RecordsError> {
    let summary: Vec<ShardPart> = parts
        .iter()
        .map(|p| {
            let (shard, total) = p.shard.unwrap_or((Shard::WHOLE, p.trials.len()));
            let s = p.settings;
            ShardPart {
                shard,
                total,
                settings: vec![
                    ("source_episodes", s.source_episodes.to_string()),
                    ("target_episodes", s.target_episodes.to_string()),
                    ("base_seed", s.base_seed.to_string()),
                    ("clamp_source_states", s.clamp_source_states.to_string()),
                    ("source_bits", s.source_bits.to_string()),
                    ("reading", crate::reading::describe(s.reading)),
                ],
                trials: p.trials.iter().map(|t| t.trial).collect(),
            }
        })
        .collect();
    check_shard_set(&summary)?;
    let settings = parts[0].settings;
    let mut trials: Vec<TrialResult> = parts.into_iter().flat_map(|p| p.trials).collect();
    trials.sort_by_key(|t| t.trial);
    Ok((settings, trials))
}
