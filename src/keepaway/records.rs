//! The record file of the Keepaway experiments: the frozen sources and target runs a
//! (sharded) run produced, written as versioned JSON Lines and read back, and shards
//! merged.
//!
//! # Format (version 2)
//!
//! UTF-8 JSON Lines ([`crate::formats`]): a header object on line 1, then one object per
//! line, every line ended by `\n`. Floats are JSON numbers in the shortest form that reads
//! back to the same `f64`; a non-finite one is the string `"NaN"`, `"inf"` or `"-inf"`.
//!
//! The header, e.g.
//! `{"format":"td-transfer/keepaway-records","version":2,"lines":154,"table":3,"seed":1,"trials":10,"max_hours":20.0}`:
//!
//! | field | type | meaning |
//! |---|---|---|
//! | `format` | string | always [`FORMAT`] |
//! | `version` | integer | [`VERSION`] |
//! | `lines` | integer | record lines after the header (a shorter file is truncated) |
//! | `table` | integer | the paper's table, 3–6 |
//! | `seed` | integer | base seed (0 to 2⁶⁴ − 1) |
//! | `trials` | integer | trials of the whole experiment (a shard holds some of them) |
//! | `max_hours` | float | length of every target run, simulated hours |
//!
//! A `source` line, one per (trial, source task, training episodes), e.g.
//! `{"kind":"source","trial":0,"task":[3,2],"episodes":100,"hours":0.18,"performance":6.5}`:
//!
//! | field | type | meaning |
//! |---|---|---|
//! | `trial` | integer | trial index |
//! | `task` | `[Ks, Ts]` | keepers and takers of the source task |
//! | `episodes` | integer | training episodes of this frozen source |
//! | `hours` | float | simulated training time, hours |
//! | `performance` | float | mean duration of the last `min(episodes, 1000)` training episodes, seconds |
//!
//! A `run` line, one per (trial, condition), e.g.
//! `{"kind":"run","trial":0,"condition":2,"cycles":[52,62,41]}`:
//!
//! | field | type | meaning |
//! |---|---|---|
//! | `trial` | integer | trial index |
//! | `condition` | integer | index into the table's [`TableSpec::conditions`](crate::keepaway::experiment::TableSpec::conditions) |
//! | `cycles` | integers | every target episode's duration, cycles of 100 ms |
//!
//! The writer puts all `source` lines before the `run` lines; the reader takes them in
//! any order. Version 1 was a space-separated text format (`keepaway-records 1`);
//! `examples/convert_records.rs` converts it.

use crate::formats::{RecordsError, read_json_lines, write_json_lines};
use crate::keepaway::experiment::table_spec;
use serde::{Deserialize, Serialize};

/// The `"format"` of the header line.
pub const FORMAT: &str = "td-transfer/keepaway-records";

/// The format version this build writes and reads.
pub const VERSION: u32 = 2;

/// A frozen source after some training.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SourceRecord {
    /// Trial index.
    pub trial: usize,
    /// `(Ks, Ts)`.
    pub task: (usize, usize),
    /// Training episodes.
    pub episodes: usize,
    /// Simulated training time, hours.
    #[serde(with = "crate::formats::real")]
    pub hours: f64,
    /// Mean duration of the last `min(episodes, 1000)` training episodes, seconds.
    #[serde(with = "crate::formats::real")]
    pub performance: f64,
}

/// One target run: every episode's duration in cycles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunRecord {
    /// Trial index.
    pub trial: usize,
    /// Index into [`TableSpec::conditions`](crate::keepaway::experiment::TableSpec::conditions).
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

/// The header's settings (after `format`, `version` and `lines`).
#[derive(Debug, Serialize, Deserialize)]
struct Header {
    table: u8,
    seed: u64,
    trials: usize,
    #[serde(with = "crate::formats::real")]
    max_hours: f64,
}

/// A record line as written.
#[derive(Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
enum LineRef<'a> {
    Source(&'a SourceRecord),
    Run(&'a RunRecord),
}

/// A record line as read.
#[derive(Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
enum Line {
    Source(SourceRecord),
    Run(RunRecord),
}

/// The record file's text (format version 2, see the module docs).
pub fn records_to_string(r: &Records) -> String {
    let header = Header {
        table: r.table,
        seed: r.seed,
        trials: r.trials,
        max_hours: r.max_hours,
    };
    let lines: Vec<LineRef<'_>> = r
        .sources
        .iter()
        .map(LineRef::Source)
        .chain(r.runs.iter().map(LineRef::Run))
        .collect();
    write_json_lines(FORMAT, VERSION, &header, &lines)
}

/// Parses [`records_to_string`]'s text.
///
/// # Errors
/// A [`RecordsError`] for a file that is empty, of another format or version, truncated,
/// or has a line that does not parse; [`RecordsError::Invalid`] for an unknown table or
/// a run of a condition the table does not have.
pub fn records_from_str(text: &str) -> Result<Records, RecordsError> {
    let (h, lines): (Header, Vec<(usize, Line)>) = read_json_lines(text, FORMAT, VERSION)?;
    let conditions = table_spec(h.table)
        .ok_or_else(|| RecordsError::Invalid {
            line: 1,
            message: format!("unknown table {}", h.table),
        })?
        .conditions
        .len();
    let mut r = Records {
        table: h.table,
        seed: h.seed,
        trials: h.trials,
        max_hours: h.max_hours,
        sources: Vec::new(),
        runs: Vec::new(),
    };
    for (line, record) in lines {
        match record {
            Line::Source(s) => r.sources.push(s),
            Line::Run(x) if x.condition >= conditions => {
                return Err(RecordsError::Invalid {
                    line,
                    message: format!(
                        "condition {} of table {}, which has {conditions}",
                        x.condition, h.table
                    ),
                });
            }
            Line::Run(x) => r.runs.push(x),
        }
    }
    Ok(r)
}

/// Combines shards of one experiment (same table, seed, trials and run length): runs
/// sorted by (trial, condition), sources by (trial, task, episodes).
///
/// # Errors
/// [`RecordsError::Merge`] for no shards, shards that disagree, or a run or source
/// present twice.
pub fn merge(parts: Vec<Records>) -> Result<Records, RecordsError> {
    let fail = |m: &str| RecordsError::Merge(m.into());
    let mut it = parts.into_iter();
    let mut all = it.next().ok_or_else(|| fail("nothing to merge"))?;
    for p in it {
        if (p.table, p.seed, p.trials, p.max_hours.to_bits())
            != (all.table, all.seed, all.trials, all.max_hours.to_bits())
        {
            return Err(fail("the shards come from different experiments"));
        }
        all.sources.extend(p.sources);
        all.runs.extend(p.runs);
    }
    all.runs.sort_by_key(|r| (r.trial, r.condition));
    if all
        .runs
        .windows(2)
        .any(|w| (w[0].trial, w[0].condition) == (w[1].trial, w[1].condition))
    {
        return Err(fail("a target run appears in two shards"));
    }
    all.sources.sort_by_key(|a| (a.trial, a.task, a.episodes));
    if all
        .sources
        .windows(2)
        .any(|w| (w[0].trial, w[0].task, w[0].episodes) == (w[1].trial, w[1].task, w[1].episodes))
    {
        return Err(fail("a frozen source appears in two shards"));
    }
    Ok(all)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Records {
        Records {
            table: 6,
            seed: u64::MAX,
            trials: 2,
            max_hours: 0.5,
            sources: vec![SourceRecord {
                trial: 1,
                task: (3, 2),
                episodes: 800,
                hours: 0.1 + 0.2,
                performance: 5e-324,
            }],
            runs: vec![
                RunRecord {
                    trial: 1,
                    condition: 2,
                    cycles: vec![1, 2, u32::MAX],
                },
                RunRecord {
                    trial: 1,
                    condition: 0,
                    cycles: Vec::new(),
                },
            ],
        }
    }

    #[test]
    fn tables_and_records_round_trip() {
        assert_eq!(table_spec(3).unwrap().conditions.len(), 8);
        assert_eq!(table_spec(4).unwrap().conditions.len(), 6);
        assert_eq!(table_spec(5).unwrap().conditions.len(), 6);
        assert_eq!(table_spec(6).unwrap().conditions.len(), 7);
        let r = sample();
        let text = records_to_string(&r);
        assert!(text.starts_with(
            "{\"format\":\"td-transfer/keepaway-records\",\"version\":2,\"lines\":3,\"table\":6,"
        ));
        assert!(text.contains(
            "\n{\"kind\":\"source\",\"trial\":1,\"task\":[3,2],\"episodes\":800,\"hours\":0.30000000000000004,\"performance\":5e-324}\n"
        ));
        assert_eq!(records_from_str(&text).unwrap(), r);
        let mut odd = r.clone();
        odd.max_hours = f64::INFINITY;
        odd.sources[0].hours = -0.0;
        odd.sources[0].performance = f64::NAN;
        let back = records_from_str(&records_to_string(&odd)).unwrap();
        assert_eq!(back.max_hours, f64::INFINITY);
        assert_eq!(back.sources[0].hours.to_bits(), (-0.0f64).to_bits());
        assert!(back.sources[0].performance.is_nan());
    }

    #[test]
    fn bad_files_are_typed_errors_with_their_line() {
        let text = records_to_string(&sample());
        let err = |t: &str| records_from_str(t).unwrap_err().to_string();
        assert!(
            err("keepaway-records 1\ntable 6\n")
                .contains("not a td-transfer/keepaway-records file")
        );
        assert!(err(&text.replace("\"version\":2", "\"version\":1")).contains("version 1"));
        assert!(
            err(&text.replace("\"table\":6", "\"table\":9")).starts_with("line 1: unknown table 9")
        );
        let e = err(&text.replace("\"condition\":2", "\"condition\":7"));
        assert!(e.starts_with("line 3: condition 7 of table 6"), "{e}");
        let e = err(&text.replace(
            "\"kind\":\"run\",\"trial\":1,\"condition\":2",
            "\"kind\":\"walk\",\"trial\":1,\"condition\":2",
        ));
        assert!(e.starts_with("line 3: unknown variant `walk`"), "{e}");
        let e = err(&text.replace("[1,2,", "[1,-2,"));
        assert!(e.starts_with("line 3:"), "{e}");
        let e = err(&text.replace("\"episodes\":800", "\"episodes\":800,\"extra\":1"));
        assert!(e.starts_with("line 2: unknown field `extra`"), "{e}");
        let cut = &text[..text.len() - 10];
        assert!(matches!(
            records_from_str(cut),
            Err(RecordsError::Truncated { .. })
        ));
        let last_line = text.trim_end().rfind('\n').unwrap() + 1;
        assert!(matches!(
            records_from_str(&text[..last_line]),
            Err(RecordsError::Truncated {
                expected: 3,
                found: 2
            })
        ));
    }

    #[test]
    fn shards_merge_in_order_and_conflicts_are_refused() {
        let r = sample();
        let mut other = r.clone();
        other.sources[0].trial = 0;
        other.runs = vec![RunRecord {
            trial: 0,
            condition: 5,
            cycles: vec![9],
        }];
        let m = merge(vec![r.clone(), other.clone()]).unwrap();
        let keys: Vec<_> = m.runs.iter().map(|x| (x.trial, x.condition)).collect();
        assert_eq!(keys, [(0, 5), (1, 0), (1, 2)]);
        assert_eq!(
            m.sources.iter().map(|s| s.trial).collect::<Vec<_>>(),
            [0, 1]
        );
        assert!(merge(vec![r.clone(), r.clone()]).is_err(), "repeated runs");
        let mut sources_only = r.clone();
        sources_only.runs.clear();
        assert!(
            merge(vec![r.clone(), sources_only]).is_err(),
            "a repeated source"
        );
        let mut longer = other;
        longer.max_hours = 1.0;
        assert!(matches!(
            merge(vec![r, longer]),
            Err(RecordsError::Merge(_))
        ));
        assert!(merge(Vec::new()).is_err());
    }
}
