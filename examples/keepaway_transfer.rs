//! The paper's Keepaway transfer experiments (§5.2, Tables 3–6): time-to-threshold and
//! total time, paired t-tests, both threshold settings (the paper's and a calibrated one,
//! see [`td_transfer_lab::keepaway::analysis`]) and the verdicts on the claims.
//!
//! ```text
//! cargo run --release --example keepaway_transfer -- [OPTIONS]   # --help lists the options
//! ```
//! Defaults: Table 3, 10 trials, seed 1, 20 simulated hours per target run, all cores,
//! output in `target/keepaway_transfer/table-T/`. `--shard I/N` runs a share of the
//! trials and `--merge` analyses the shards' record files together.

use clap::Parser;
use clap::builder::RangedU64ValueParser;
use std::path::PathBuf;
use std::process::ExitCode;
use td_transfer::keepaway::Perception;
use td_transfer_lab::formats::read_record_files;
use td_transfer_lab::keepaway::analysis::analyse;
use td_transfer_lab::keepaway::experiment::{
    RunOptions, TableSpec, parse_hours, parse_table, run_trials, source_checkpoints,
};
use td_transfer_lab::keepaway::records::{
    Records, merge, part_from_str, records_to_string, shard_records_to_string,
};
use td_transfer_lab::keepaway::render::{report, write_outputs};
use td_transfer_lab::progress;
use td_transfer_lab::reading::{ReadingArgs, describe, parse_named};
use td_transfer_lab::trials::{Shard, default_threads};

/// The paper's Keepaway transfer experiments (§5.2, Tables 3–6): time-to-threshold and
/// total time, paired t-tests, the paper's and a calibrated threshold, and the verdicts.
#[derive(Debug, Parser)]
#[command(
    long_about = None,
    after_help = "Writes records.jsonl, report.txt, results.json, trials.csv and learning_curves.svg to --out, and prints the report. Progress goes to stderr when it is a terminal."
)]
struct Args {
    /// The paper's table to run: 3, 4, 5 or 6
    #[arg(long, value_name = "T", default_value = "3", value_parser = parse_table)]
    table: TableSpec,
    /// Independent trials, at least 2
    #[arg(long, value_name = "N", default_value_t = 10,
          value_parser = RangedU64ValueParser::<usize>::new().range(2..))]
    trials: usize,
    /// Base seed: trial i is seeded with S + i
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Simulated hours per target run, more than 0
    #[arg(long, value_name = "H", default_value_t = 20.0, value_parser = parse_hours, allow_negative_numbers = true)]
    max_hours: f64,
    /// Worker threads, at least 1 [default: the available parallelism]
    #[arg(long, value_name = "N", default_value_t = default_threads(), hide_default_value = true,
          value_parser = RangedU64ValueParser::<usize>::new().range(1..))]
    threads: usize,
    /// Output directory [default: target/keepaway_transfer/table-T]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Run only the trials with index % N == I (0 <= I < N) and write
    /// DIR/records-I-of-N.jsonl
    #[arg(long, value_name = "I/N")]
    shard: Option<Shard>,
    /// Analyse record files written by shards instead of running trials (the table is
    /// the records')
    #[arg(long, value_name = "FILE", num_args = 1.., conflicts_with = "shard")]
    merge: Vec<PathBuf>,
    #[command(flatten)]
    reading: ReadingArgs,
    /// What the players perceive, in source training and target runs: full (the exact
    /// state every cycle) or server (the soccer server's sees and each player's world
    /// model)
    #[arg(long, value_name = "NAME", default_value = "full",
          value_parser = parse_named::<Perception>)]
    perception: Perception,
}

/// The default output directory of table `table`.
fn default_out(table: u8) -> PathBuf {
    PathBuf::from(format!("target/keepaway_transfer/table-{table}"))
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{e}");
            ExitCode::FAILURE
        }
    }
}

/// Runs (or merges) the trials, then analyses and writes the outputs; the error is the
/// message to print.
fn run(args: Args) -> Result<(), String> {
    let spec = &args.table;
    let records = if args.merge.is_empty() {
        let mine: Vec<usize> = (0..args.trials)
            .filter(|&i| args.shard.is_none_or(|s| s.contains(i)))
            .collect();
        let out = args.out.clone().unwrap_or_else(|| default_out(spec.table));
        eprintln!(
            "keepaway_transfer: Table {}, {} of {} trials, {} conditions, {} simulated h per target run, seed {}, {} threads; multiple mappings: {}; perception: {}",
            spec.table,
            mine.len(),
            args.trials,
            spec.conditions.len(),
            args.max_hours,
            args.seed,
            args.threads,
            describe(args.reading.reading()),
            args.perception.name()
        );
        let jobs = mine.len() * (spec.conditions.len() + source_checkpoints(spec).len());
        let bar = progress::bar("source and target runs", jobs);
        let start = std::time::Instant::now();
        let result = run_trials(
            spec,
            args.seed,
            &mine,
            RunOptions {
                reading: args.reading.reading(),
                perception: args.perception,
            },
            args.max_hours,
            args.threads,
            &|| bar.inc(1),
        );
        bar.finish();
        let (sources, runs) = result.map_err(|e| format!("a run failed: {e}"))?;
        eprintln!("wall time {:.1} s", start.elapsed().as_secs_f64());
        let records = Records {
            table: spec.table,
            seed: args.seed,
            trials: args.trials,
            max_hours: args.max_hours,
            reading: args.reading.reading(),
            perception: args.perception,
            sources,
            runs,
        };
        let (path, text) = match args.shard {
            None => ("records.jsonl".into(), records_to_string(&records)),
            Some(s) => (s.records_file(), shard_records_to_string(&records, s)),
        };
        let path = out.join(path);
        std::fs::create_dir_all(&out)
            .and_then(|()| td_transfer_lab::snapshot_file::write_atomic(&path, text.as_bytes()))
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        eprintln!("records: {}", path.display());
        if args.shard.is_some() {
            eprintln!("shard done; combine the shards with --merge");
            return Ok(());
        }
        records
    } else {
        let parts = read_record_files(&args.merge, part_from_str)?;
        merge(parts).map_err(|e| format!("cannot merge: {e}"))?
    };
    let analysis = analyse(&records);
    if analysis.trials.len() < 2 {
        return Err(format!(
            "need at least 2 complete trials, have {}",
            analysis.trials.len()
        ));
    }
    print!("{}", report(&analysis, &records));
    let out = args.out.unwrap_or_else(|| default_out(records.table));
    write_outputs(&out, &analysis, &records)
        .map_err(|e| format!("cannot write outputs to {}: {e}", out.display()))?;
    println!(
        "\nwrote report.txt, results.json, trials.csv and learning_curves.svg to {}",
        out.display()
    );
    Ok(())
}
