//! One row of a keepaway table, alone: trains the row's source, then runs its target
//! learning run, so that a profiler sees one row's target run (for instruction counts,
//! `valgrind --tool=callgrind --toggle-collect='*target_run_observed*'`; see
//! `benches/RESULTS.md`).
//!
//! ```text
//! cargo run --release --example keepaway_row -- --target 6v5 --source 3v2 --method MM --hours 0.1
//! ```

use clap::{Parser, ValueEnum};
use std::process::ExitCode;
use std::time::Instant;
use td_transfer::keepaway::Perception;
use td_transfer_lab::keepaway::experiment::{
    Method, RunOptions, parse_hours, target_run, train_source,
};
use td_transfer_lab::reading::parse_named;

/// A keepaway task `KvT` from a command-line argument.
fn parse_task(s: &str) -> Result<(usize, usize), String> {
    let bad = || format!("{s:?} is not a task like 4v3 (2..=6 keepers, 1..=5 takers)");
    let (k, t) = s.split_once('v').ok_or_else(bad)?;
    let (k, t): (usize, usize) = (k.parse().map_err(|_| bad())?, t.parse().map_err(|_| bad())?);
    if (2..=6).contains(&k) && (1..=5).contains(&t) {
        Ok((k, t))
    } else {
        Err(bad())
    }
}

/// A target run's method.
#[derive(Debug, Clone, Copy, ValueEnum)]
enum RowMethod {
    /// No transfer
    None,
    /// Value-Addition (mean-Q) over every mapping
    #[value(name = "MM")]
    Mm,
    /// Q-value reuse with the nearest-agents mapping
    #[value(name = "NA")]
    Na,
}

/// Trains a source, then runs one target learning run, and prints the wall time of each.
#[derive(Debug, Parser)]
struct Args {
    /// The target task, e.g. 6v5
    #[arg(long, value_name = "KvT", value_parser = parse_task, default_value = "4v3")]
    target: (usize, usize),
    /// The source task, e.g. 3v2 (ignored without transfer)
    #[arg(long, value_name = "KvT", value_parser = parse_task, default_value = "3v2")]
    source: (usize, usize),
    /// How the target uses the source
    #[arg(long, value_enum, default_value = "MM")]
    method: RowMethod,
    /// Source training episodes
    #[arg(long, value_name = "N", default_value_t = 400)]
    source_episodes: usize,
    /// Simulated hours of the target run, more than 0
    #[arg(long, value_name = "H", default_value_t = 0.1, value_parser = parse_hours, allow_negative_numbers = true)]
    hours: f64,
    /// Seed of the source (S) and the target run (S + 1)
    #[arg(long, value_name = "S", default_value_t = 5)]
    seed: u64,
    /// What the players perceive: full or server
    #[arg(long, value_name = "NAME", default_value = "full",
          value_parser = parse_named::<Perception>)]
    perception: Perception,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let method = match args.method {
        RowMethod::None => Method::NoTransfer,
        RowMethod::Mm => Method::MultipleMappings,
        RowMethod::Na => Method::NearestAgents,
    };
    let start = Instant::now();
    let trained = match method {
        Method::NoTransfer => Ok(Vec::new()),
        _ => train_source(
            args.source,
            &[args.source_episodes],
            args.perception,
            args.seed,
        ),
    };
    let trained = match trained {
        Ok(t) => t,
        Err(e) => {
            eprintln!("source training failed: {e}");
            return ExitCode::FAILURE;
        }
    };
    let source_s = start.elapsed().as_secs_f64();
    let src = trained.first().map(|f| (f.3.as_slice(), args.source));
    let start = Instant::now();
    match target_run(
        args.target,
        src,
        method,
        RunOptions {
            perception: args.perception,
            ..RunOptions::default()
        },
        args.hours,
        args.seed + 1,
    ) {
        Ok(cycles) => {
            println!(
                "source {source_s:.2} s wall; target {:.2} s wall for {} h ({} episodes)",
                start.elapsed().as_secs_f64(),
                args.hours,
                cycles.len()
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("target run failed: {e}");
            ExitCode::FAILURE
        }
    }
}
