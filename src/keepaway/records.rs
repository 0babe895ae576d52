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
//! | `start`, `recognition`, `ties` | strings | the multiple-mapping rows' Value-Addition reading ([`crate::reading`]); each absent when the default's |
//! | `perception` | string | the players' perception ([`td_transfer::keepaway::perception`]), `server`; absent for `full` |
//! | `shard` | string | shard files only: `"I/N"`, the `--shard` that wrote the file |
//!
//! A file without `shard` holds a whole run. A merge ([`merge`]) uses it to refuse a set
//! of shard files with a shard missing or repeated; readers of files written before the
//! field existed read such files as whole runs.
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
use crate::keepaway::experiment::{source_checkpoints, table_spec};
use crate::trials::{Shard, ShardPart, ShardSetError, check_shard_set};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use td_transfer::keepaway::Perception;
use td_transfer::reading::Reading;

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
    /// Value-Addition's reading for the multiple-mapping rows.
    pub reading: Reading,
    /// What the players perceive, in the sources' training and every target run.
    pub perception: Perception,
    /// Frozen sources.
    pub sources: Vec<SourceRecord>,
    /// Target runs.
    pub runs: Vec<RunRecord>,
}

/// One record file as a merge sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Part {
    /// The file's shard; `None` for a whole run.
    pub shard: Option<Shard>,
    /// What the file holds.
    pub records: Records,
}

/// The header's settings (after `format`, `version` and `lines`).
#[derive(Debug, Serialize, Deserialize)]
struct Header {
    table: u8,
    seed: u64,
    trials: usize,
    #[serde(with = "crate::formats::real")]
    max_hours: f64,
    #[serde(flatten, with = "crate::reading::header")]
    reading: Reading,
    /// Left out for [`Perception::Full`], so files of the first model read (and
    /// fingerprint) as before the choice existed.
    #[serde(
        default,
        skip_serializing_if = "super::is_full",
        with = "crate::reading::by_name"
    )]
    perception: Perception,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    shard: Option<Shard>,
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
    write_records(r, None)
}

/// The record file of shard `shard`, holding `r` (the shard's trials):
/// [`records_to_string`]'s text with `shard` in the header.
pub fn shard_records_to_string(r: &Records, shard: Shard) -> String {
    write_records(r, Some(shard))
}

/// The record file's text, with a shard tag when `shard` is given.
fn write_records(r: &Records, shard: Option<Shard>) -> String {
    let header = Header {
        table: r.table,
        seed: r.seed,
        trials: r.trials,
        max_hours: r.max_hours,
        reading: r.reading,
        perception: r.perception,
        shard,
    };
    let lines: Vec<LineRef<'_>> = r
        .sources
        .iter()
        .map(LineRef::Source)
        .chain(r.runs.iter().map(LineRef::Run))
        .collect();
    write_json_lines(FORMAT, VERSION, &header, &lines)
}

/// Parses [`records_to_string`]'s text (a shard tag is read and dropped;
/// [`part_from_str`] keeps it).
///
/// # Errors
/// As [`part_from_str`].
pub fn records_from_str(text: &str) -> Result<Records, RecordsError> {
    part_from_str(text).map(|p| p.records)
}

/// Parses a record file, whole run or shard, for [`merge`].
///
/// # Errors
/// A [`RecordsError`] for a file that is empty, of another format or version, truncated,
/// or has a line that does not parse; [`RecordsError::Invalid`] for an unknown table or
/// a run of a condition the table does not have.
pub fn part_from_str(text: &str) -> Result<Part, RecordsError> {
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
        reading: h.reading,
        perception: h.perception,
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
    Ok(Part {
        shard: h.shard,
        records: r,
    })
}

/// Combines the record files of one experiment (same table, seed, trials and run
/// length): either one whole run's file, or every shard `0/N` … `N-1/N` once, each
/// holding exactly its own trials, every trial with a run of each of the table's
/// conditions and each of its frozen sources once ([`check_shard_set`]). Runs come out
/// sorted by (trial, condition), sources by (trial, task, episodes).
///
/// # Errors
/// [`RecordsError::Shards`] naming the first problem: no files, files of different
/// splits or settings, shards missing or repeated, a trial only partly in its file, or
/// a file whose trials are not its shard's.
pub fn merge(parts: Vec<Part>) -> Result<Records, RecordsError> {
    let mut summary = Vec::with_capacity(parts.len());
    for p in &parts {
        let shard = p.shard.unwrap_or(Shard::WHOLE);
        summary.push(ShardPart {
            shard,
            total: p.records.trials,
            settings: vec![
                ("table", p.records.table.to_string()),
                ("seed", p.records.seed.to_string()),
                ("max_hours", p.records.max_hours.to_string()),
                ("reading", crate::reading::describe(p.records.reading)),
                ("perception", p.records.perception.name().to_string()),
            ],
            trials: whole_trials(&p.records, shard)?,
        });
    }
    check_shard_set(&summary)?;
    let mut it = parts.into_iter().map(|p| p.records);
    let mut all = it.next().expect("check_shard_set refuses no files");
    for p in it {
        all.sources.extend(p.sources);
        all.runs.extend(p.runs);
    }
    all.runs.sort_by_key(|r| (r.trial, r.condition));
    all.sources.sort_by_key(|a| (a.trial, a.task, a.episodes));
    Ok(all)
}

/// The trials `r` holds (read from the file of shard `shard`), after checking that each
/// has one run per condition of the table and one record per frozen source of the
/// table's checkpoints, no more and no fewer.
fn whole_trials(r: &Records, shard: Shard) -> Result<Vec<usize>, ShardSetError> {
    /// A frozen source's key: (task, training episodes).
    type SourceKey = ((usize, usize), usize);
    let spec = table_spec(r.table).expect("the reader refuses unknown tables");
    let mut want: Vec<SourceKey> = source_checkpoints(&spec)
        .into_iter()
        .flat_map(|(task, eps)| eps.into_iter().map(move |e| (task, e)))
        .collect();
    want.sort_unstable();
    let mut by_trial: BTreeMap<usize, (Vec<usize>, Vec<SourceKey>)> = BTreeMap::new();
    for x in &r.runs {
        by_trial.entry(x.trial).or_default().0.push(x.condition);
    }
    for s in &r.sources {
        by_trial
            .entry(s.trial)
            .or_default()
            .1
            .push((s.task, s.episodes));
    }
    let conditions: Vec<usize> = (0..spec.conditions.len()).collect();
    for (&trial, (runs, srcs)) in &mut by_trial {
        runs.sort_unstable();
        srcs.sort_unstable();
        let partial = |what: String| ShardSetError::PartialTrial { shard, trial, what };
        if *runs != conditions {
            return Err(partial(format!(
                "runs of conditions {runs:?}, the table has conditions 0 to {}, one run each",
                conditions.len() - 1
            )));
        }
        if *srcs != want {
            return Err(partial(format!(
                "frozen sources (task, episodes) {srcs:?}, the table needs {want:?}, one each"
            )));
        }
    }
    Ok(by_trial.into_keys().collect())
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
            reading: Reading::PAPER,
            perception: Perception::Full,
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
    fn a_non_default_reading_is_named_in_the_header() {
        let default = records_to_string(&sample());
        assert!(!default.lines().next().unwrap().contains("start"));
        let mut r = sample();
        r.reading = Reading {
            ties: td_transfer::reading::Ties::Random,
            ..Reading::LITERAL
        };
        let text = records_to_string(&r);
        let head = text.lines().next().unwrap();
        assert!(head.contains(r#""start":"zero""#) && head.contains(r#""ties":"random""#));
        assert!(
            !head.contains("recognition"),
            "the default recognition is left out"
        );
        assert_eq!(records_from_str(&text).unwrap(), r);
        let bad = text.replacen(r#""start":"zero""#, r#""start":"one""#, 1);
        let e = records_from_str(&bad).unwrap_err().to_string();
        assert!(e.contains("zero, negative-infinity"), "{e}");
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

    /// Trial `trial` of Table 6 complete: its frozen sources and a run per condition.
    fn table_6_trial(trial: usize) -> (Vec<SourceRecord>, Vec<RunRecord>) {
        let spec = table_spec(6).unwrap();
        let sources = source_checkpoints(&spec)
            .into_iter()
            .flat_map(|(task, eps)| eps.into_iter().map(move |episodes| (task, episodes)))
            .map(|(task, episodes)| SourceRecord {
                trial,
                task,
                episodes,
                hours: 0.5,
                performance: 6.0,
            })
            .collect();
        let runs = (0..spec.conditions.len())
            .rev()
            .map(|condition| RunRecord {
                trial,
                condition,
                cycles: vec![50 + trial as u32],
            })
            .collect();
        (sources, runs)
    }

    /// Shard `shard` of a Table 6 run of `trials` trials, as read from its file.
    fn table_6_shard(shard: Shard, trials: usize) -> Part {
        let mut r = Records {
            table: 6,
            seed: 3,
            trials,
            max_hours: 0.25,
            reading: Reading::PAPER,
            perception: Perception::Full,
            sources: Vec::new(),
            runs: Vec::new(),
        };
        for t in shard.trials(trials) {
            let (s, x) = table_6_trial(t);
            r.sources.extend(s);
            r.runs.extend(x);
        }
        part_from_str(&shard_records_to_string(&r, shard)).unwrap()
    }

    #[test]
    fn shards_merge_in_order_and_conflicts_are_refused() {
        let sh = |i| Shard::new(i, 2).unwrap();
        let (a, b) = (table_6_shard(sh(1), 3), table_6_shard(sh(0), 3));
        assert_eq!(a.shard, Some(sh(1)));
        let m = merge(vec![a.clone(), b.clone()]).unwrap();
        let keys: Vec<_> = m.runs.iter().map(|x| (x.trial, x.condition)).collect();
        let want: Vec<_> = (0..3).flat_map(|t| (0..7).map(move |c| (t, c))).collect();
        assert_eq!(keys, want);
        assert!(m.sources.windows(2).all(|w| w[0].trial <= w[1].trial));
        assert_eq!(m.sources.len(), 3 * a.records.sources.len());
        let shards = |r: Result<Records, RecordsError>| match r {
            Err(RecordsError::Shards(e)) => e,
            other => panic!("{other:?}"),
        };
        assert_eq!(
            shards(merge(vec![b.clone(), b.clone()])),
            ShardSetError::Incomplete {
                count: 2,
                missing: vec![1],
                repeated: vec![0]
            }
        );
        let mut no_run = a.clone();
        no_run.records.runs.retain(|x| x.condition != 4);
        let e = shards(merge(vec![b.clone(), no_run]));
        assert!(
            matches!(e, ShardSetError::PartialTrial { shard, trial: 1, .. } if shard == sh(1)),
            "{e:?}"
        );
        assert!(
            e.to_string()
                .contains("runs of conditions [0, 1, 2, 3, 5, 6]"),
            "{e}"
        );
        let mut twice = a.clone();
        twice.records.sources.push(twice.records.sources[0].clone());
        let e = shards(merge(vec![b.clone(), twice]));
        assert!(
            e.to_string()
                .contains("holds part of trial 1: frozen sources"),
            "{e}"
        );
        let mut longer = a.clone();
        longer.records.max_hours = 1.0;
        assert!(matches!(
            shards(merge(vec![b, longer])),
            ShardSetError::Settings {
                file: 1,
                field: "max_hours",
                ..
            }
        ));
        assert_eq!(shards(merge(Vec::new())), ShardSetError::Empty);
    }
}
