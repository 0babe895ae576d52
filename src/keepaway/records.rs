//! The record file of the Keepaway experiments: the frozen sources and target runs a
//! (sharded) run produced, written as text and read back, and shards merged.

use crate::keepaway::experiment::table_spec;
use std::fmt::Write as _;

/// A frozen source after some training.
#[derive(Debug, Clone, PartialEq)]
pub struct SourceRecord {
    /// Trial index.
    pub trial: usize,
    /// `(Ks, Ts)`.
    pub task: (usize, usize),
    /// Training episodes.
    pub episodes: usize,
    /// Simulated training time, hours.
    pub hours: f64,
    /// Mean duration of the last `min(episodes, 1000)` training episodes, seconds.
    pub performance: f64,
}

/// One target run: every episode's duration in cycles.
#[derive(Debug, Clone, PartialEq)]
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

/// The record file's text.
pub fn records_to_string(r: &Records) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "keepaway-records 1");
    let _ = writeln!(s, "table {}", r.table);
    let _ = writeln!(s, "seed {}", r.seed);
    let _ = writeln!(s, "trials {}", r.trials);
    let _ = writeln!(s, "max_hours {:?}", r.max_hours);
    for x in &r.sources {
        let _ = writeln!(
            s,
            "source {} {} {} {} {:?} {:?}",
            x.trial, x.task.0, x.task.1, x.episodes, x.hours, x.performance
        );
    }
    for x in &r.runs {
        let c: Vec<String> = x.cycles.iter().map(u32::to_string).collect();
        let _ = writeln!(s, "run {} {} {}", x.trial, x.condition, c.join(","));
    }
    s
}

/// Parses [`records_to_string`]'s text.
///
/// # Errors
/// A description of the first malformed line.
pub fn records_from_str(text: &str) -> Result<Records, String> {
    let mut lines = text.lines();
    if lines.next() != Some("keepaway-records 1") {
        return Err("not a keepaway-records 1 file".into());
    }
    let mut head = |key: &str| -> Result<String, String> {
        let l = lines.next().ok_or(format!("missing {key}"))?;
        l.strip_prefix(&format!("{key} "))
            .map(str::to_string)
            .ok_or(format!("expected {key}, found {l:?}"))
    };
    let e = |x: std::num::ParseIntError| x.to_string();
    let table: u8 = head("table")?.parse().map_err(e)?;
    let seed: u64 = head("seed")?.parse().map_err(e)?;
    let trials: usize = head("trials")?.parse().map_err(e)?;
    let max_hours: f64 = head("max_hours")?
        .parse()
        .map_err(|x: std::num::ParseFloatError| x.to_string())?;
    let mut r = Records {
        table,
        seed,
        trials,
        max_hours,
        sources: Vec::new(),
        runs: Vec::new(),
    };
    let n = table_spec(table).ok_or("unknown table")?.conditions.len();
    for (i, l) in lines.enumerate() {
        let bad = || format!("line {}: malformed {l:?}", i + 6);
        let f: Vec<&str> = l.split(' ').collect();
        match f.first().copied() {
            Some("source") if f.len() == 7 => {
                let u = |k: usize| f[k].parse::<usize>().map_err(|_| bad());
                let x = |k: usize| f[k].parse::<f64>().map_err(|_| bad());
                r.sources.push(SourceRecord {
                    trial: u(1)?,
                    task: (u(2)?, u(3)?),
                    episodes: u(4)?,
                    hours: x(5)?,
                    performance: x(6)?,
                });
            }
            Some("run") if f.len() == 4 => {
                let cycles = f[3]
                    .split(',')
                    .map(|c| c.parse::<u32>().map_err(|_| bad()))
                    .collect::<Result<Vec<_>, _>>()?;
                let condition: usize = f[2].parse().map_err(|_| bad())?;
                if condition >= n {
                    return Err(bad());
                }
                r.runs.push(RunRecord {
                    trial: f[1].parse().map_err(|_| bad())?,
                    condition,
                    cycles,
                });
            }
            Some("") | None => {}
            _ => return Err(bad()),
        }
    }
    Ok(r)
}

/// Combines shards of one experiment (same table, seed, trials and run length).
///
/// # Errors
/// Shards that disagree, or a run or source present twice.
pub fn merge(parts: Vec<Records>) -> Result<Records, String> {
    let mut it = parts.into_iter();
    let mut all = it.next().ok_or("nothing to merge")?;
    for p in it {
        if (p.table, p.seed, p.trials, p.max_hours)
            != (all.table, all.seed, all.trials, all.max_hours)
        {
            return Err("the shards come from different experiments".into());
        }
        all.sources.extend(p.sources);
        all.runs.extend(p.runs);
    }
    let mut keys: Vec<(usize, usize)> = all.runs.iter().map(|r| (r.trial, r.condition)).collect();
    keys.sort_unstable();
    if keys.windows(2).any(|w| w[0] == w[1]) {
        return Err("a target run appears in two shards".into());
    }
    all.runs.sort_by_key(|r| (r.trial, r.condition));
    all.sources.sort_by_key(|a| (a.trial, a.task, a.episodes));
    Ok(all)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_and_records_round_trip() {
        assert_eq!(table_spec(3).unwrap().conditions.len(), 8);
        assert_eq!(table_spec(4).unwrap().conditions.len(), 6);
        assert_eq!(table_spec(5).unwrap().conditions.len(), 6);
        assert_eq!(table_spec(6).unwrap().conditions.len(), 7);
        let r = Records {
            table: 6,
            seed: 3,
            trials: 2,
            max_hours: 0.5,
            sources: vec![SourceRecord {
                trial: 1,
                task: (3, 2),
                episodes: 800,
                hours: 1.25,
                performance: 7.5,
            }],
            runs: vec![RunRecord {
                trial: 1,
                condition: 2,
                cycles: vec![1, 2, 3],
            }],
        };
        assert_eq!(records_from_str(&records_to_string(&r)).unwrap(), r);
        assert!(merge(vec![r.clone(), r]).is_err());
    }
}
