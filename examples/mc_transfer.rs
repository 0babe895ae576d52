//! The paper's Mountain Car 2D → 3D transfer experiment (§5.1): five agents, time to
//! threshold (Fig. 2), Welch t-tests, Table 2 and a verdict on each claim.
//!
//! ```text
//! cargo run --release --example mc_transfer -- [OPTIONS]   # --help lists the options
//! ```
//! The default (8 trials, 600 target episodes) takes a few minutes on 2 cores; `--full`
//! is the paper's scale (15 trials) with 1000 target episodes. Output goes to
//! `target/mc_transfer/` unless `--out` says otherwise. `--shard I/N` runs a share of the
//! trials and `--merge` analyses the shards' record files together.

use clap::Parser;
use clap::builder::RangedU64ValueParser;
use std::path::PathBuf;
use std::process::ExitCode;
use td_transfer_lab::formats::read_record_files;
use td_transfer_lab::mountain_car::analysis::analyse;
use td_transfer_lab::mountain_car::experiment::{Settings, run_trial};
use td_transfer_lab::mountain_car::records::{
    PAPER_SOURCE_BITS, RecordSettings, merge, part_from_str, records_to_string,
    shard_records_to_string,
};
use td_transfer_lab::mountain_car::render::{report, write_outputs};
use td_transfer_lab::progress;
use td_transfer_lab::reading::{ReadingArgs, describe};
use td_transfer_lab::trials::{Shard, default_threads, run_parallel};

/// The paper's Mountain Car 2D → 3D transfer experiment (§5.1): five agents, time to
/// threshold, Welch t-tests, Table 2 and a verdict on each claim.
#[derive(Debug, Parser)]
#[command(
    long_about = None,
    after_help = "Writes records.jsonl, report.txt, results.json, time_to_threshold.csv, curves.csv and two SVG plots to --out, and prints the report. Progress goes to stderr when it is a terminal."
)]
struct Args {
    /// The paper's scale: 15 trials of 1000 target episodes (an explicit --trials or
    /// --episodes wins)
    #[arg(long)]
    full: bool,
    /// Independent trials, at least 2 [default: 8, or 15 with --full]
    #[arg(long, value_name = "N", value_parser = RangedU64ValueParser::<usize>::new().range(2..))]
    trials: Option<usize>,
    /// Target (MC3D) episodes per agent and trial, at least 10 [default: 600, or 1000 with
    /// --full]
    #[arg(long, value_name = "N", value_parser = RangedU64ValueParser::<usize>::new().range(10..))]
    episodes: Option<usize>,
    /// Source (MC2D) training episodes per trial, at least 1
    #[arg(long, value_name = "N", default_value_t = 1600,
          value_parser = RangedU64ValueParser::<usize>::new().range(1..))]
    source_episodes: usize,
    /// Base seed: trial i is seeded with S + i
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Worker threads, at least 1 [default: the available parallelism]
    #[arg(long, value_name = "N", default_value_t = default_threads(), hide_default_value = true,
          value_parser = RangedU64ValueParser::<usize>::new().range(1..))]
    threads: usize,
    /// Output directory
    #[arg(long, value_name = "DIR", default_value = "target/mc_transfer")]
    out: PathBuf,
    /// Run only the trials with index % N == I (0 <= I < N) and write
    /// DIR/records-I-of-N.jsonl
    #[arg(long, value_name = "I/N")]
    shard: Option<Shard>,
    /// Analyse record files written by shards instead of running trials
    #[arg(long, value_name = "FILE", num_args = 1.., conflicts_with = "shard")]
    merge: Vec<PathBuf>,
    /// Clamp mapped source states to MC2D's bounds (an investigation, not the paper's
    /// method)
    #[arg(long = "clamp-source-states")]
    clamp: bool,
    /// log2 of the source's weight table, 4..=24 (the paper does not say; 20 is this
    /// project's default)
    #[arg(long, value_name = "BITS", default_value_t = PAPER_SOURCE_BITS,
          value_parser = clap::value_parser!(u32).range(4..=24))]
    source_bits: u32,
    #[command(flatten)]
    reading: ReadingArgs,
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
    let (settings, trials) = if args.merge.is_empty() {
        let n_trials = args.trials.unwrap_or(if args.full { 15 } else { 8 });
        let episodes = args.episodes.unwrap_or(if args.full { 1000 } else { 600 });
        let record = RecordSettings {
            source_bits: args.source_bits,
            reading: args.reading.reading(),
            ..RecordSettings::paper(args.source_episodes, episodes, args.seed, args.clamp)
        };
        let settings = Settings::of(&record);
        let mine: Vec<usize> = (0..n_trials)
            .filter(|&i| args.shard.is_none_or(|s| s.contains(i)))
            .collect();
        eprintln!(
            "mc_transfer: {} of {n_trials} trials, source {} episodes (2^{} weights), target {episodes} episodes, seed {}, {} threads; Value-Addition: {}",
            mine.len(),
            args.source_episodes,
            args.source_bits,
            args.seed,
            args.threads,
            describe(record.reading)
        );
        let bar = progress::bar("trials", mine.len());
        let results = run_parallel(
            mine.len(),
            args.threads,
            |k| run_trial(&settings, args.seed, mine[k]),
            || bar.inc(1),
        );
        bar.finish();
        let trials = results
            .into_iter()
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| format!("a trial failed: {e}"))?;
        let (path, text) = match args.shard {
            None => ("records.jsonl".into(), records_to_string(&record, &trials)),
            Some(s) => (
                s.records_file(),
                shard_records_to_string(&record, s, n_trials, &trials),
            ),
        };
        let path = args.out.join(path);
        std::fs::create_dir_all(&args.out)
            .and_then(|()| td_transfer_lab::snapshot_file::write_atomic(&path, text.as_bytes()))
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        eprintln!("records: {}", path.display());
        if args.shard.is_some() {
            eprintln!("shard done; combine the shards with --merge");
            return Ok(());
        }
        (record, trials)
    } else {
        let parts = read_record_files(&args.merge, part_from_str)?;
        merge(parts).map_err(|e| format!("cannot merge: {e}"))?
    };
    if trials.len() < 2 {
        return Err(format!(
            "need at least 2 trials to analyse, have {}",
            trials.len()
        ));
    }
    let analysis = analyse(settings, &trials);
    print!("{}", report(&analysis));
    write_outputs(&args.out, &analysis, &trials)
        .map_err(|e| format!("cannot write outputs to {}: {e}", args.out.display()))?;
    println!(
        "\nwrote report.txt, results.json, time_to_threshold.csv, curves.csv and two SVG plots to {}",
        args.out.display()
    );
    Ok(())
}
