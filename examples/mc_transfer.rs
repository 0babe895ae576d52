//! The paper's Mountain Car 2D → 3D transfer experiment (§5.1): five agents, time to
//! threshold (Fig. 2), Welch t-tests, Table 2 and a verdict on each claim.
//!
//! ```text
//! cargo run --release --example mc_transfer -- [--full] [--trials N] [--episodes N]
//!     [--source-episodes N] [--seed S] [--threads N] [--out DIR]
//!     [--shard I/N]                 run only trials with index % N == I, write DIR/records-I-of-N.jsonl
//!     [--merge FILE...]             analyse record files written by shards
//!     [--clamp-source-states]       clamp mapped source states to MC2D's bounds (an
//!                                   investigation, not the paper's method)
//! ```
//! The default (8 trials, 600 target episodes) takes a few minutes on 2 cores; `--full`
//! is the paper's scale (15 trials) with 1000 target episodes. Output goes to
//! `target/mc_transfer/` unless `--out` says otherwise.

use std::path::PathBuf;
use std::process::ExitCode;
use td_transfer_lab::mountain_car::analysis::analyse;
use td_transfer_lab::mountain_car::experiment::{Settings, run_trial};
use td_transfer_lab::mountain_car::records::{
    RecordSettings, merge, records_from_str, records_to_string,
};
use td_transfer_lab::mountain_car::render::{report, write_outputs};
use td_transfer_lab::report::Progress;
use td_transfer_lab::trials::{default_threads, run_parallel};

struct Args {
    trials: usize,
    episodes: usize,
    source_episodes: usize,
    seed: u64,
    threads: usize,
    out: PathBuf,
    shard: Option<(usize, usize)>,
    merge: Vec<PathBuf>,
    clamp: bool,
}

const USAGE: &str = "usage: mc_transfer [--full] [--trials N] [--episodes N] [--source-episodes N] \
[--seed S] [--threads N] [--out DIR] [--shard I/N] [--merge FILE...] [--clamp-source-states]";

fn parse() -> Result<Args, String> {
    let mut a = Args {
        trials: 8,
        episodes: 600,
        source_episodes: 1600,
        seed: 1,
        threads: default_threads(),
        out: PathBuf::from("target/mc_transfer"),
        shard: None,
        merge: Vec::new(),
        clamp: false,
    };
    let mut it = std::env::args().skip(1).peekable();
    let num = |v: Option<String>, flag: &str| -> Result<u64, String> {
        v.ok_or(format!("{flag} needs a value"))?
            .parse()
            .map_err(|e| format!("{flag}: {e}"))
    };
    while let Some(flag) = it.next() {
        match flag.as_str() {
            "--full" => {
                a.trials = 15;
                a.episodes = 1000;
            }
            "--clamp-source-states" => a.clamp = true,
            "--trials" => a.trials = num(it.next(), "--trials")? as usize,
            "--episodes" => a.episodes = num(it.next(), "--episodes")? as usize,
            "--source-episodes" => {
                a.source_episodes = num(it.next(), "--source-episodes")? as usize
            }
            "--seed" => a.seed = num(it.next(), "--seed")?,
            "--threads" => a.threads = num(it.next(), "--threads")? as usize,
            "--out" => a.out = it.next().ok_or("--out needs a value")?.into(),
            "--shard" => {
                let v = it.next().ok_or("--shard needs I/N")?;
                let (i, n) = v.split_once('/').ok_or("--shard takes I/N, e.g. 0/4")?;
                let (i, n): (usize, usize) = (
                    i.parse().map_err(|e| format!("--shard: {e}"))?,
                    n.parse().map_err(|e| format!("--shard: {e}"))?,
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
    if a.trials < 2 || a.episodes < 10 || a.source_episodes == 0 {
        return Err("need --trials >= 2, --episodes >= 10 and --source-episodes >= 1".into());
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
    let (settings, trials) = if args.merge.is_empty() {
        let record = RecordSettings {
            source_episodes: args.source_episodes,
            target_episodes: args.episodes,
            base_seed: args.seed,
            clamp_source_states: args.clamp,
        };
        let mut settings = Settings::paper(args.source_episodes, args.episodes);
        settings.clamp_source_states = args.clamp;
        let mine: Vec<usize> = (0..args.trials)
            .filter(|i| args.shard.is_none_or(|(s, n)| i % n == s))
            .collect();
        eprintln!(
            "mc_transfer: {} of {} trials, source {} episodes, target {} episodes, seed {}, {} threads",
            mine.len(),
            args.trials,
            args.source_episodes,
            args.episodes,
            args.seed,
            args.threads
        );
        let progress = Progress::new("trials", mine.len());
        let results = run_parallel(
            mine.len(),
            args.threads,
            |k| run_trial(&settings, args.seed, mine[k]),
            |_, _| progress.tick(),
        );
        progress.finish();
        let mut trials = Vec::new();
        for r in results {
            match r {
                Ok(t) => trials.push(t),
                Err(e) => {
                    eprintln!("a trial failed: {e}");
                    return ExitCode::FAILURE;
                }
            }
        }
        let name = match args.shard {
            Some((i, n)) => format!("records-{i}-of-{n}.jsonl"),
            None => "records.jsonl".to_string(),
        };
        if let Err(e) = std::fs::create_dir_all(&args.out).and_then(|()| {
            td_transfer_lab::snapshot_file::write_atomic(
                &args.out.join(&name),
                records_to_string(&record, &trials).as_bytes(),
            )
        }) {
            eprintln!("cannot write {}: {e}", args.out.join(&name).display());
            return ExitCode::FAILURE;
        }
        eprintln!("records: {}", args.out.join(&name).display());
        if args.shard.is_some() {
            eprintln!("shard done; combine the shards with --merge");
            return ExitCode::SUCCESS;
        }
        (record, trials)
    } else {
        let mut parts = Vec::new();
        for f in &args.merge {
            let parsed = std::fs::read_to_string(f)
                .map_err(|e| e.to_string())
                .and_then(|t| records_from_str(&t).map_err(|e| e.to_string()));
            match parsed {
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
    if trials.len() < 2 {
        eprintln!("need at least 2 trials to analyse, have {}", trials.len());
        return ExitCode::FAILURE;
    }
    let analysis = analyse(settings, &trials);
    print!("{}", report(&analysis));
    if let Err(e) = write_outputs(&args.out, &analysis, &trials) {
        eprintln!("cannot write outputs to {}: {e}", args.out.display());
        return ExitCode::FAILURE;
    }
    println!(
        "\nwrote report.txt, results.json, time_to_threshold.csv, curves.csv and two SVG plots to {}",
        args.out.display()
    );
    ExitCode::SUCCESS
}
