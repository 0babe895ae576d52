//! The paper's Keepaway transfer experiments (§5.2, Tables 3–6): time-to-threshold and
//! total time, paired t-tests, both threshold settings (the paper's and a calibrated one,
//! see [`td_transfer_lab::keepaway::analysis`]) and the verdicts on the claims.
//!
//! ```text
//! cargo run --release --example keepaway_transfer -- [--table 3|4|5|6] [--trials N]
//!     [--seed S] [--max-hours H] [--threads N] [--out DIR]
//!     [--shard I/N]        run only trials with index % N == I, write DIR/records-I-of-N.jsonl
//!     [--merge FILE...]    analyse record files written by shards
//! ```
//! Defaults: Table 3, 10 trials, seed 1, 20 simulated hours per target run, all cores,
//! output in `target/keepaway_transfer/table-T/`.

use std::path::PathBuf;
use std::process::ExitCode;
use td_transfer_lab::keepaway::analysis::analyse;
use td_transfer_lab::keepaway::experiment::{run_trials, table_spec};
use td_transfer_lab::keepaway::records::{Records, merge, records_from_str, records_to_string};
use td_transfer_lab::keepaway::render::{report, write_outputs};
use td_transfer_lab::report::Progress;
use td_transfer_lab::trials::default_threads;

struct Args {
    table: u8,
    trials: usize,
    seed: u64,
    max_hours: f64,
    threads: usize,
    out: Option<PathBuf>,
    shard: Option<(usize, usize)>,
    merge: Vec<PathBuf>,
}

const USAGE: &str = "usage: keepaway_transfer [--table 3|4|5|6] [--trials N] [--seed S] \
[--max-hours H] [--threads N] [--out DIR] [--shard I/N] [--merge FILE...]";

fn parse() -> Result<Args, String> {
    let mut a = Args {
        table: 3,
        trials: 10,
        seed: 1,
        max_hours: 20.0,
        threads: default_threads(),
        out: None,
        shard: None,
        merge: Vec::new(),
    };
    let mut it = std::env::args().skip(1).peekable();
    fn val<T: std::str::FromStr>(v: Option<String>, flag: &str) -> Result<T, String>
    where
        T::Err: std::fmt::Display,
    {
        v.ok_or(format!("{flag} needs a value"))?
            .parse()
            .map_err(|e| format!("{flag}: {e}"))
    }
    while let Some(flag) = it.next() {
        match flag.as_str() {
            "--table" => a.table = val(it.next(), "--table")?,
            "--trials" => a.trials = val(it.next(), "--trials")?,
            "--seed" => a.seed = val(it.next(), "--seed")?,
            "--max-hours" => a.max_hours = val(it.next(), "--max-hours")?,
            "--threads" => a.threads = val(it.next(), "--threads")?,
            "--out" => a.out = Some(it.next().ok_or("--out needs a value")?.into()),
            "--shard" => {
                let v = it.next().ok_or("--shard needs I/N")?;
                let (i, n) = v.split_once('/').ok_or("--shard takes I/N, e.g. 0/4")?;
                let (i, n): (usize, usize) = (
                    val(Some(i.into()), "--shard")?,
                    val(Some(n.into()), "--shard")?,
                );
                if n == 0 || i >= n {
                    return Err("--shard I/N needs 0 <= I < N".into());
                }
                a.shard = Some((i, n));
            }
            "--merge" => {
                while let Some(f) = it.next_if(|f| !f.starts_with("--")) {
                    a.merge.push(f.into());
                }
                if a.merge.is_empty() {
                    return Err("--merge needs at least one record file".into());
                }
            }
            "-h" | "--help" => return Err(USAGE.into()),
            other => return Err(format!("unknown argument {other}\n{USAGE}")),
        }
    }
    if table_spec(a.table).is_none() {
        return Err("--table must be 3, 4, 5 or 6".into());
    }
    if a.trials < 2 || a.max_hours.is_nan() || a.max_hours <= 0.0 {
        return Err("need --trials >= 2 and --max-hours > 0".into());
    }
    Ok(a)
}

fn main() -> ExitCode {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let records = if args.merge.is_empty() {
        let spec = table_spec(args.table).expect("checked");
        let mine: Vec<usize> = (0..args.trials)
            .filter(|i| args.shard.is_none_or(|(s, n)| i % n == s))
            .collect();
        let out = args.out.clone().unwrap_or_else(|| {
            PathBuf::from(format!("target/keepaway_transfer/table-{}", args.table))
        });
        eprintln!(
            "keepaway_transfer: Table {}, {} of {} trials, {} conditions, {} simulated h per target run, seed {}, {} threads",
            args.table,
            mine.len(),
            args.trials,
            spec.conditions.len(),
            args.max_hours,
            args.seed,
            args.threads
        );
        let jobs = mine.len()
            * (spec.conditions.len()
                + td_transfer_lab::keepaway::experiment::source_checkpoints(&spec).len());
        let progress = Progress::new("source and target runs", jobs);
        let start = std::time::Instant::now();
        let result = run_trials(
            &spec,
            args.seed,
            &mine,
            args.max_hours,
            args.threads,
            &|| progress.tick(),
        );
        progress.finish();
        let (sources, runs) = match result {
            Ok(r) => r,
            Err(e) => {
                eprintln!("a run failed: {e}");
                return ExitCode::FAILURE;
            }
        };
        eprintln!("wall time {:.1} s", start.elapsed().as_secs_f64());
        let records = Records {
            table: args.table,
            seed: args.seed,
            trials: args.trials,
            max_hours: args.max_hours,
            sources,
            runs,
        };
        let name = match args.shard {
            Some((i, n)) => format!("records-{i}-of-{n}.jsonl"),
            None => "records.jsonl".to_string(),
        };
        if let Err(e) = std::fs::create_dir_all(&out).and_then(|()| {
            td_transfer_lab::snapshot_file::write_atomic(
                &out.join(&name),
                records_to_string(&records).as_bytes(),
            )
        }) {
            eprintln!("cannot write {}: {e}", out.join(&name).display());
            return ExitCode::FAILURE;
        }
        eprintln!("records: {}", out.join(&name).display());
        if args.shard.is_some() {
            eprintln!("shard done; combine the shards with --merge");
            return ExitCode::SUCCESS;
        }
        records
    } else {
        let mut parts = Vec::new();
        for f in &args.merge {
            match std::fs::read_to_string(f)
                .map_err(|e| e.to_string())
                .and_then(|t| records_from_str(&t).map_err(|e| e.to_string()))
            {
                Ok(p) => parts.push(p),
                Err(e) => {
                    eprintln!("{}: {e}", f.display());
                    return ExitCode::FAILURE;
                }
            }
        }
        match merge(parts) {
            Ok(m) => m,
            Err(e) => {
                eprintln!("cannot merge: {e}");
                return ExitCode::FAILURE;
            }
        }
    };
    let analysis = analyse(&records);
    if analysis.trials.len() < 2 {
        eprintln!(
            "need at least 2 complete trials, have {}",
            analysis.trials.len()
        );
        return ExitCode::FAILURE;
    }
    print!("{}", report(&analysis, &records));
    let out = args.out.unwrap_or_else(|| {
        PathBuf::from(format!("target/keepaway_transfer/table-{}", records.table))
    });
    if let Err(e) = write_outputs(&out, &analysis, &records) {
        eprintln!("cannot write outputs to {}: {e}", out.display());
        return ExitCode::FAILURE;
    }
    println!(
        "\nwrote report.txt, results.json, trials.csv and learning_curves.svg to {}",
        out.display()
    );
    ExitCode::SUCCESS
}
