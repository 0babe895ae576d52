//! Converts version 1 text record files (`records.txt`, `records-I-of-N.txt`) of
//! `mc_transfer` and `keepaway_transfer` to the version 2 JSON Lines files
//! (`records.jsonl`) that both now write and read.
//!
//! ```text
//! cargo run --release --example convert_records -- IN.txt OUT.jsonl
//! ```
//!
//! The kind of file is told from its first line. Every value is carried over exactly
//! (the v1 floats are Rust's shortest round-trip decimals, parsed back to the same
//! `f64`s); the converter reads its own output back and refuses to write anything that
//! does not compare equal to what it read.

use std::process::ExitCode;
use td_transfer_lab::keepaway::records::{self as kr, Records, RunRecord, SourceRecord};
use td_transfer_lab::mountain_car::experiment::{AgentRun, POOL_SIZE, TrialResult, Usage};
use td_transfer_lab::mountain_car::records::{self as mr, RecordSettings};

/// The first line of a v1 Mountain Car record file.
const MC_V1: &str = "# td-transfer mc_transfer records v1";
/// The first line of a v1 Keepaway record file.
const KEEPAWAY_V1: &str = "keepaway-records 1";

/// One value of a v1 field; `what` names it in the error.
fn one<T: std::str::FromStr>(field: Option<&str>, what: &str) -> Result<T, String> {
    let field = field.ok_or(format!("missing {what}"))?;
    field.parse().map_err(|_| format!("bad {what} {field:?}"))
}

/// A comma-separated v1 list.
fn list<T: std::str::FromStr>(field: Option<&str>, what: &str) -> Result<Vec<T>, String> {
    let field = field.ok_or(format!("missing {what}"))?;
    field
        .split(',')
        .map(|v| v.parse().map_err(|_| format!("bad {what} value {v:?}")))
        .collect()
}

/// Parses a v1 Mountain Car record file (`settings`, `source`, `agent` and `end` lines).
fn mc_v1(text: &str) -> Result<(RecordSettings, Vec<TrialResult>), String> {
    let mut settings = None;
    let mut trials: Vec<TrialResult> = Vec::new();
    let mut complete = false;
    for (n, line) in text.lines().enumerate().skip(1) {
        let at = |e: String| format!("line {}: {e}", n + 1);
        if complete {
            return Err(at("data after the end line".into()));
        }
        let mut f = line.split_whitespace();
        match f.next() {
            None => {}
            Some("settings") => {
                settings = Some(RecordSettings::paper(
                    one(f.next(), "source episodes").map_err(at)?,
                    one(f.next(), "target episodes").map_err(at)?,
                    one(f.next(), "seed").map_err(at)?,
                    one::<u8>(f.next(), "clamp flag").map_err(at)? == 1,
                ));
            }
            Some("source") => trials.push(TrialResult {
                trial: one(f.next(), "trial").map_err(at)?,
                source_steps: list(f.next(), "source steps").map_err(at)?,
                agents: Vec::new(),
            }),
            Some("agent") => {
                let agent: String = one(f.next(), "agent").map_err(at)?;
                let trial: usize = one(f.next(), "trial").map_err(at)?;
                let seed = one(f.next(), "seed").map_err(at)?;
                let steps = list(f.next(), "steps").map_err(at)?;
                let mut usage = Usage::empty();
                usage.decisions = one(f.next(), "decisions").map_err(at)?;
                let chosen: Vec<u64> = list(f.next(), "usage counts").map_err(at)?;
                let sums: Vec<f64> = list(f.next(), "usage state sums").map_err(at)?;
                if chosen.len() != POOL_SIZE || sums.len() != 4 * POOL_SIZE {
                    return Err(at("usage has the wrong number of values".into()));
                }
                usage.chosen.copy_from_slice(&chosen);
                for (i, s) in usage.state_sum.iter_mut().enumerate() {
                    s.copy_from_slice(&sums[4 * i..4 * i + 4]);
                }
                let t = trials
                    .iter_mut()
                    .rev()
                    .find(|t| t.trial == trial)
                    .ok_or_else(|| at(format!("agent of trial {trial} before its source")))?;
                t.agents.push(AgentRun {
                    agent,
                    trial,
                    seed,
                    steps,
                    usage,
                });
            }
            Some("end") => {
                let count: usize = one(f.next(), "trial count").map_err(at)?;
                if count != trials.len() {
                    return Err(at(format!(
                        "end counts {count} trials, found {}",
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
    Ok((settings.ok_or("no settings line")?, trials))
}

/// Parses a v1 Keepaway record file (four header lines, then `source` and `run` lines).
fn keepaway_v1(text: &str) -> Result<Records, String> {
    let mut lines = text.lines().enumerate().skip(1);
    let mut head = |key: &str| -> Result<String, String> {
        let (n, l) = lines.next().ok_or(format!("missing {key}"))?;
        l.strip_prefix(&format!("{key} "))
            .map(str::to_string)
            .ok_or(format!("line {}: expected {key}, found {l:?}", n + 1))
    };
    let table = one(Some(&head("table")?), "table")?;
    let seed = one(Some(&head("seed")?), "seed")?;
    let trials = one(Some(&head("trials")?), "trials")?;
    let max_hours = one(Some(&head("max_hours")?), "max_hours")?;
    let mut r = Records {
        table,
        seed,
        trials,
        max_hours,
        // Version-1 files predate the readings: they were made under the default.
        reading: td_transfer::reading::Reading::PAPER,
        perception: td_transfer::keepaway::Perception::Full,
        sources: Vec::new(),
        runs: Vec::new(),
    };
    for (n, l) in lines {
        let at = |e: String| format!("line {}: {e}", n + 1);
        let f: Vec<&str> = l.split(' ').collect();
        let field = |k: usize| f.get(k).copied();
        match f[0] {
            "source" if f.len() == 7 => r.sources.push(SourceRecord {
                trial: one(field(1), "trial").map_err(at)?,
                task: (
                    one(field(2), "keepers").map_err(at)?,
                    one(field(3), "takers").map_err(at)?,
                ),
                episodes: one(field(4), "episodes").map_err(at)?,
                hours: one(field(5), "hours").map_err(at)?,
                performance: one(field(6), "performance").map_err(at)?,
            }),
            "run" if f.len() == 4 => r.runs.push(RunRecord {
                trial: one(field(1), "trial").map_err(at)?,
                condition: one(field(2), "condition").map_err(at)?,
                cycles: list(field(3), "cycles").map_err(at)?,
            }),
            "" => {}
            _ => return Err(at(format!("malformed {l:?}"))),
        }
    }
    Ok(r)
}

/// The v2 text of a v1 file, checked by reading it back.
fn convert(text: &str) -> Result<String, String> {
    let first = text.lines().next().unwrap_or("");
    if first == MC_V1 {
        let (settings, trials) = mc_v1(text)?;
        let out = mr::records_to_string(&settings, &trials);
        let back = mr::records_from_str(&out).map_err(|e| e.to_string())?;
        if back != (settings, trials) {
            return Err("the converted file does not read back equal".into());
        }
        Ok(out)
    } else if first == KEEPAWAY_V1 {
        let records = keepaway_v1(text)?;
        let out = kr::records_to_string(&records);
        // The v2 reader also checks the table and every run's condition.
        let back = kr::records_from_str(&out).map_err(|e| e.to_string())?;
        if back != records {
            return Err("the converted file does not read back equal".into());
        }
        Ok(out)
    } else {
        Err(format!(
            "line 1: not a v1 record file (expected {MC_V1:?} or {KEEPAWAY_V1:?})"
        ))
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [input, output] = args.as_slice() else {
        eprintln!("usage: convert_records IN.txt OUT.jsonl");
        return ExitCode::from(2);
    };
    let converted = std::fs::read_to_string(input)
        .map_err(|e| e.to_string())
        .and_then(|t| convert(&t));
    match converted {
        Ok(text) => match std::fs::write(output, text) {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("{output}: {e}");
                ExitCode::FAILURE
            }
        },
        Err(e) => {
            eprintln!("{input}: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MC: &str = include_str!("../tests/data/records-v1/mc_transfer.txt");
    const KEEPAWAY: &str = include_str!("../tests/data/records-v1/keepaway.txt");

    #[test]
    fn mountain_car_fixture_converts_value_for_value() {
        let (settings, trials) = mr::records_from_str(&convert(MC).unwrap()).unwrap();
        assert_eq!(settings, mc_v1(MC).unwrap().0);
        assert_eq!(
            (settings.source_episodes, settings.target_episodes),
            (3, 10)
        );
        assert_eq!(trials, mc_v1(MC).unwrap().1);
        assert_eq!(trials.len(), 2);
        assert_eq!(trials[0].source_steps, [1347, 1106, 601]);
        assert_eq!(trials[0].agents[0].seed, 16_860_738_450_190_168_606);
        assert!(trials.iter().all(|t| t.agents.len() == 5));
    }

    #[test]
    fn keepaway_fixture_converts_value_for_value() {
        let r = kr::records_from_str(&convert(KEEPAWAY).unwrap()).unwrap();
        assert_eq!(r, keepaway_v1(KEEPAWAY).unwrap());
        assert_eq!((r.table, r.seed, r.trials, r.max_hours), (6, 1, 10, 20.0));
        assert_eq!(r.sources[0].hours, 1.782_555_555_555_555_7);
        assert_eq!(r.sources[0].performance, 8.021_500_000_000_001);
        assert_eq!(r.runs[2].cycles[..3], [47, 75, 52]);
    }

    #[test]
    fn broken_v1_files_are_refused() {
        assert!(convert("").is_err());
        assert!(convert(&MC.replacen("records v1", "records v9", 1)).is_err());
        assert!(
            convert(&MC.replace("end 2\n", ""))
                .unwrap_err()
                .contains("truncated")
        );
        let e = convert(&KEEPAWAY.replace("run 0 2 ", "run 0 9 ")).unwrap_err();
        assert!(e.contains("condition 9 of table 6"), "{e}");
        let e = convert(&KEEPAWAY.replace("max_hours 20.0", "max_hours x")).unwrap_err();
        assert!(e.contains("max_hours"), "{e}");
    }
}
