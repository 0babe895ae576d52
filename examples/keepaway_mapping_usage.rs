//! Which mappings Value-Addition chooses in a Keepaway table's MM conditions
//! ([`td_transfer_lab::keepaway::usage`]). The runs are the table's own (same sources and
//! seeds as `keepaway_transfer` with the same `--seed` and `--max-hours`).
//!
//! ```text
//! cargo run --release --example keepaway_mapping_usage -- [--table 3|4|5|6] [--trials N]
//!     [--seed S] [--max-hours H] [--threads N] [--out DIR]
//! ```
//! Defaults: Table 6, 10 trials, seed 1, 20 simulated hours per run, all cores, output
//! (`report.txt`, `usage.csv`, `na_share.svg`) in `target/keepaway_mapping_usage/table-T/`.

use std::path::PathBuf;
use std::process::ExitCode;
use td_transfer_lab::keepaway::experiment::table_spec;
use td_transfer_lab::keepaway::render::{usage_report, write_usage_outputs};
use td_transfer_lab::keepaway::usage::{mapping_usage, summarise};
use td_transfer_lab::report::Progress;
use td_transfer_lab::trials::default_threads;

const USAGE: &str = "usage: keepaway_mapping_usage [--table 3|4|5|6] [--trials N] [--seed S] \
[--max-hours H] [--threads N] [--out DIR]";

struct Args {
    table: u8,
    trials: usize,
    seed: u64,
    max_hours: f64,
    threads: usize,
    out: Option<PathBuf>,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        table: 6,
        trials: 10,
        seed: 1,
        max_hours: 20.0,
        threads: default_threads(),
        out: None,
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        let bad = |e: &dyn std::fmt::Display| format!("{flag}: {e}");
        match flag.as_str() {
            "--table" => a.table = value()?.parse().map_err(|e| bad(&e))?,
            "--trials" => a.trials = value()?.parse().map_err(|e| bad(&e))?,
            "--seed" => a.seed = value()?.parse().map_err(|e| bad(&e))?,
            "--max-hours" => a.max_hours = value()?.parse().map_err(|e| bad(&e))?,
            "--threads" => a.threads = value()?.parse().map_err(|e| bad(&e))?,
            "--out" => a.out = Some(value()?.into()),
            "-h" | "--help" => return Err(USAGE.into()),
            other => return Err(format!("unknown argument {other}\n{USAGE}")),
        }
    }
    if table_spec(a.table).is_none() {
        return Err("--table must be 3, 4, 5 or 6".into());
    }
    if a.trials == 0 || a.max_hours.is_nan() || a.max_hours <= 0.0 {
        return Err("need --trials >= 1 and --max-hours > 0".into());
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
    let spec = table_spec(args.table).expect("checked");
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "target/keepaway_mapping_usage/table-{}",
            args.table
        ))
    });
    let trials: Vec<usize> = (0..args.trials).collect();
    let sources = td_transfer_lab::keepaway::experiment::source_checkpoints(&spec).len();
    let mm = spec
        .conditions
        .iter()
        .filter(|c| c.method == td_transfer_lab::keepaway::experiment::Method::MultipleMappings)
        .count();
    eprintln!(
        "keepaway_mapping_usage: Table {}, {} trials, {mm} MM conditions, {} simulated h per run, seed {}, {} threads",
        args.table, args.trials, args.max_hours, args.seed, args.threads
    );
    let progress = Progress::new("source and target runs", args.trials * (sources + mm));
    let start = std::time::Instant::now();
    let usage = mapping_usage(
        &spec,
        args.seed,
        &trials,
        args.max_hours,
        args.threads,
        &|| progress.tick(),
    );
    progress.finish();
    let usage = match usage {
        Ok(u) => u,
        Err(e) => {
            eprintln!("a run failed: {e}");
            return ExitCode::FAILURE;
        }
    };
    eprintln!("wall time {:.1} s", start.elapsed().as_secs_f64());
    let summaries = match summarise(&spec, &usage) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("cannot summarise: {e}");
            return ExitCode::FAILURE;
        }
    };
    match usage_report(&spec, &summaries, args.trials) {
        Ok(text) => print!("{text}"),
        Err(e) => {
            eprintln!("cannot summarise: {e}");
            return ExitCode::FAILURE;
        }
    }
    if let Err(e) = write_usage_outputs(&out, &spec, &usage, &summaries, args.trials) {
        eprintln!("cannot write {}: {e}", out.display());
        return ExitCode::FAILURE;
    }
    eprintln!("outputs: {}", out.display());
    ExitCode::SUCCESS
}
