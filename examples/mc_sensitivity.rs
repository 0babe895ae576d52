//! Which reading of Algorithm 1 gives which verdict (issue 15): the Mountain Car 2D → 3D
//! experiment over best start × recognition × source size (and random ties for the zero
//! start), each cell the paper's five agents, with the six claims of §5.1 by Welch's and
//! by the paired t-test, Table 2, episodes to threshold and the asymptote.
//!
//! ```text
//! cargo run --release --example mc_sensitivity -- [OPTIONS]   # --help lists them
//! ```
//! The default is the issue's grid: 15 trials × 1000 target episodes for each of 2^12,
//! 2^16 and 2^20 source weights. Output goes to `target/mc_sensitivity/` unless `--out`
//! says otherwise: `records.jsonl`, `sensitivity.json`, `grid.md` and `score.svg`.
//! `--shard I/N` runs a share of the units (source size × trial) and `--merge` analyses
//! the shards' record files together.

use clap::Parser;
use clap::builder::RangedU64ValueParser;
use std::path::PathBuf;
use std::process::ExitCode;
use td_transfer_lab::formats::read_record_files;
use td_transfer_lab::mountain_car::sensitivity::{
    GridSettings, SOURCE_BITS, analyse_grid, grid_json, grid_table, merge, part_from_str, readings,
    records_to_string, run_unit, score_plot,
};
use td_transfer_lab::progress;
use td_transfer_lab::snapshot_file::write_atomic;
use td_transfer_lab::trials::{Shard, default_threads, run_parallel};

/// The Mountain Car transfer experiment over a grid of Value-Addition readings and source
/// table sizes.
#[derive(Debug, Parser)]
#[command(long_about = None)]
struct Args {
    /// Trials per source size, at least 2
    #[arg(long, value_name = "N", default_value_t = 15,
          value_parser = RangedU64ValueParser::<usize>::new().range(2..))]
    trials: usize,
    /// Target (MC3D) episodes per agent and trial, at least 10
    #[arg(long, value_name = "N", default_value_t = 1000,
          value_parser = RangedU64ValueParser::<usize>::new().range(10..))]
    episodes: usize,
    /// Source (MC2D) training episodes per trial, at least 1
    #[arg(long, value_name = "N", default_value_t = 1600,
          value_parser = RangedU64ValueParser::<usize>::new().range(1..))]
    source_episodes: usize,
    /// Source table sizes, log2, 4..=24, comma-separated
    #[arg(long, value_name = "BITS", value_delimiter = ',', default_values_t = SOURCE_BITS,
          value_parser = clap::value_parser!(u32).range(4..=24))]
    source_bits: Vec<u32>,
    /// Base seed: trial i is seeded with S + i (as mc_transfer)
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Worker threads, at least 1 [default: the available parallelism]
    #[arg(long, value_name = "N", default_value_t = default_threads(), hide_default_value = true,
          value_parser = RangedU64ValueParser::<usize>::new().range(1..))]
    threads: usize,
    /// Output directory
    #[arg(long, value_name = "DIR", default_value = "target/mc_sensitivity")]
    out: PathBuf,
    /// Also write the grid's JSON to FILE
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Run only the units with index % N == I and write DIR/records-I-of-N.jsonl
    #[arg(long, value_name = "I/N")]
    shard: Option<Shard>,
    /// Analyse record files written by shards instead of running
    #[arg(long, value_name = "FILE", num_args = 1.., conflicts_with = "shard")]
    merge: Vec<PathBuf>,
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

fn write(path: &std::path::Path, text: &str) -> Result<(), String> {
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    write_atomic(path, text.as_bytes()).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

fn run(args: Args) -> Result<(), String> {
    let (grid, units) = if args.merge.is_empty() {
        let grid = GridSettings {
            trials: args.trials,
            source_episodes: args.source_episodes,
            target_episodes: args.episodes,
            base_seed: args.seed,
            source_bits: args.source_bits.clone(),
        };
        let mine: Vec<usize> = (0..grid.units())
            .filter(|&k| args.shard.is_none_or(|s| s.contains(k)))
            .collect();
        let reads = readings();
        eprintln!(
            "mc_sensitivity: {} of {} units (source sizes 2^{:?} × {} trials), {} readings, source {} episodes, target {} episodes, seed {}, {} threads",
            mine.len(),
            grid.units(),
            grid.source_bits,
            grid.trials,
            reads.len(),
            grid.source_episodes,
            grid.target_episodes,
            grid.base_seed,
            args.threads
        );
        let started = std::time::Instant::now();
        let bar = progress::bar("units", mine.len());
        let results = run_parallel(
            mine.len(),
            args.threads,
            |k| run_unit(&grid, &reads, mine[k]),
            || bar.inc(1),
        );
        bar.finish();
        let units = results
            .into_iter()
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| format!("a unit failed: {e}"))?;
        eprintln!("ran in {:.0} s", started.elapsed().as_secs_f64());
        let name = args
            .shard
            .map_or("records.jsonl".to_string(), |s| s.records_file());
        let path = args.out.join(name);
        write(&path, &records_to_string(&grid, args.shard, &units))?;
        eprintln!("records: {}", path.display());
        if args.shard.is_some() {
            eprintln!("shard done; combine the shards with --merge");
            return Ok(());
        }
        (grid, units)
    } else {
        let parts = read_record_files(&args.merge, part_from_str)?;
        merge(parts).map_err(|e| format!("cannot merge: {e}"))?
    };
    let cells = analyse_grid(&grid, &units);
    let table = grid_table(&cells);
    print!("{table}");
    let json = grid_json(&grid, &cells, &units).map_err(|e| e.to_string())?;
    write(&args.out.join("sensitivity.json"), &json)?;
    if let Some(path) = &args.json {
        write(path, &json)?;
    }
    write(&args.out.join("grid.md"), &table)?;
    write(&args.out.join("score.svg"), &score_plot(&cells).to_svg())?;
    println!(
        "\nwrote sensitivity.json, grid.md and score.svg to {}",
        args.out.display()
    );
    Ok(())
}
