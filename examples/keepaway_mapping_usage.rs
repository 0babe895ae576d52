//! Which mappings Value-Addition chooses in a Keepaway table's MM conditions
//! ([`td_transfer_lab::keepaway::usage`]). The runs are the table's own (same sources and
//! seeds as `keepaway_transfer` with the same `--seed` and `--max-hours`).
//!
//! ```text
//! cargo run --release --example keepaway_mapping_usage -- [OPTIONS]   # --help lists them
//! ```
//! Defaults: Table 6, 10 trials, seed 1, 20 simulated hours per run, all cores, output
//! (`report.txt`, `usage.csv`, `na_share.svg`) in `target/keepaway_mapping_usage/table-T/`.

use clap::Parser;
use clap::builder::RangedU64ValueParser;
use std::path::PathBuf;
use std::process::ExitCode;
use td_transfer::keepaway::Perception;
use td_transfer_lab::keepaway::experiment::{
    Method, TableSpec, parse_hours, parse_table, source_checkpoints,
};
use td_transfer_lab::keepaway::render::{usage_report, write_usage_outputs};
use td_transfer_lab::keepaway::usage::{mapping_usage, summarise};
use td_transfer_lab::progress;
use td_transfer_lab::reading::parse_named;
use td_transfer_lab::trials::default_threads;

/// Which mappings Value-Addition chooses in a Keepaway table's multiple-mapping (MM)
/// conditions, with the same sources and seeds as keepaway_transfer.
#[derive(Debug, Parser)]
#[command(
    long_about = None,
    after_help = "Writes report.txt, usage.csv and na_share.svg to --out and prints the report. Progress goes to stderr when it is a terminal."
)]
struct Args {
    /// The paper's table to run: 3, 4, 5 or 6
    #[arg(long, value_name = "T", default_value = "6", value_parser = parse_table)]
    table: TableSpec,
    /// Independent trials, at least 1
    #[arg(long, value_name = "N", default_value_t = 10,
          value_parser = RangedU64ValueParser::<usize>::new().range(1..))]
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
    /// Output directory [default: target/keepaway_mapping_usage/table-T]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// What the players perceive, in source training and target runs: full or server
    #[arg(long, value_name = "NAME", default_value = "full",
          value_parser = parse_named::<Perception>)]
    perception: Perception,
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

/// Runs the table's sources and MM conditions and writes the usage outputs; the error is
/// the message to print.
fn run(args: Args) -> Result<(), String> {
    let spec = &args.table;
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from(format!(
            "target/keepaway_mapping_usage/table-{}",
            spec.table
        ))
    });
    let trials: Vec<usize> = (0..args.trials).collect();
    let sources = source_checkpoints(spec).len();
    let mm = spec
        .conditions
        .iter()
        .filter(|c| c.method == Method::MultipleMappings)
        .count();
    eprintln!(
        "keepaway_mapping_usage: Table {}, {} trials, {mm} MM conditions, {} simulated h per run, seed {}, {} threads, perception {}",
        spec.table,
        args.trials,
        args.max_hours,
        args.seed,
        args.threads,
        args.perception.name()
    );
    let bar = progress::bar("source and target runs", args.trials * (sources + mm));
    let start = std::time::Instant::now();
    let usage = mapping_usage(
        spec,
        args.seed,
        &trials,
        args.max_hours,
        args.perception,
        args.threads,
        &|| bar.inc(1),
    );
    bar.finish();
    let usage = usage.map_err(|e| format!("a run failed: {e}"))?;
    eprintln!("wall time {:.1} s", start.elapsed().as_secs_f64());
    let summaries = summarise(spec, &usage).map_err(|e| format!("cannot summarise: {e}"))?;
    let text = usage_report(spec, &summaries, args.trials, args.perception)
        .map_err(|e| format!("cannot summarise: {e}"))?;
    print!("{text}");
    write_usage_outputs(&out, spec, &usage, &summaries, args.trials, args.perception)
        .map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    eprintln!("outputs: {}", out.display());
    Ok(())
}
