//! Learns Mountain Car without transfer and prints the learning curve.
//!
//! ```text
//! cargo run --release --example mc3d_learn -- [OPTIONS]   # --help lists the options
//! ```
//! `mc3d` is the paper's target task without transfer (§5.1), `mc2d` its source task, and
//! `sutton2000` the settings of Sutton's 2000 Mountain Car code. Runs go in parallel;
//! progress goes to stderr and the curve to stdout.

use clap::builder::RangedU64ValueParser;
use clap::{Parser, ValueEnum};
use std::process::ExitCode;
use td_transfer::mountain_car::{MountainCar2D, MountainCar3D};
use td_transfer_lab::mountain_car::run::{LearningRun, RunResult, learn};
use td_transfer_lab::progress;
use td_transfer_lab::stats::{Summary, per_episode, window};
use td_transfer_lab::trials::{default_threads, run_parallel, trial_seed};

/// Learns Mountain Car without transfer and prints the learning curve: mean steps to the
/// goal per episode and per window of episodes, with standard errors over the runs.
#[derive(Debug, Parser)]
#[command(
    long_about = None,
    after_help = "Runs go in parallel; progress goes to stderr when it is a terminal, the curve to stdout."
)]
struct Args {
    /// The task and its settings
    #[arg(long, value_enum, default_value_t = Task::Mc3d)]
    task: Task,
    /// Independent runs, at least 1
    #[arg(long, value_name = "N", default_value_t = 10,
          value_parser = RangedU64ValueParser::<usize>::new().range(1..))]
    runs: usize,
    /// Episodes per run, at least 1
    #[arg(long, value_name = "N", default_value_t = 500,
          value_parser = RangedU64ValueParser::<usize>::new().range(1..))]
    episodes: usize,
    /// Base seed: run i is seeded with S + i
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Worker threads, at least 1 [default: the available parallelism]
    #[arg(long, value_name = "N", default_value_t = default_threads(), hide_default_value = true,
          value_parser = RangedU64ValueParser::<usize>::new().range(1..))]
    threads: usize,
}

/// `--task`.
#[derive(Debug, Clone, Copy, ValueEnum)]
enum Task {
    /// The paper's target task without transfer (§5.1)
    Mc3d,
    /// The paper's source task
    Mc2d,
    /// The settings of Sutton's 2000 Mountain Car code
    Sutton2000,
}

fn main() -> ExitCode {
    let args = Args::parse();
    let (settings, run): (LearningRun, fn(&LearningRun, u64) -> _) = match args.task {
        Task::Mc3d => (
            LearningRun::paper_mc3d(args.episodes),
            learn::<MountainCar3D>,
        ),
        Task::Mc2d => (
            LearningRun::paper_mc2d(args.episodes),
            learn::<MountainCar2D>,
        ),
        Task::Sutton2000 => (
            LearningRun::sutton_2000(args.episodes),
            learn::<MountainCar2D>,
        ),
    };
    let task = args.task.to_possible_value().expect("no task is skipped");
    eprintln!(
        "{}: {} runs x {} episodes, seed {}, {} threads",
        task.get_name(),
        args.runs,
        args.episodes,
        args.seed,
        args.threads
    );
    let started = std::time::Instant::now();
    let bar = progress::bar("runs", args.runs);
    let results: Vec<Result<RunResult, _>> = run_parallel(
        args.runs,
        args.threads,
        |i| run(&settings, trial_seed(args.seed, i)),
        || bar.inc(1),
    );
    bar.finish();
    let mut curves = Vec::new();
    for r in results {
        match r {
            Ok(r) => {
                curves.push(r.steps.iter().map(|&s| f64::from(s)).collect::<Vec<_>>());
            }
            Err(e) => {
                eprintln!("a run failed: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    let per = per_episode(&curves);
    println!(
        "# steps to goal per episode, mean ± standard error over {} runs",
        args.runs
    );
    println!("{:>8} {:>10} {:>9}", "episode", "mean", "se");
    let mut marks: Vec<usize> = [
        1, 2, 5, 10, 20, 50, 100, 200, 300, 400, 500, 750, 1000, 1600,
    ]
    .into_iter()
    .filter(|&e| e <= args.episodes)
    .collect();
    if marks.last() != Some(&args.episodes) {
        marks.push(args.episodes);
    }
    for e in marks {
        let s: Summary = per[e - 1];
        println!("{e:>8} {:>10.1} {:>9.1}", s.mean, s.std_error());
    }
    println!("# window means (episodes first..last), mean ± standard error of the run means");
    let width = 100.min(args.episodes);
    for start in (0..args.episodes).step_by(width) {
        let end = (start + width).min(args.episodes);
        let s = window(&curves, start..end);
        println!(
            "{:>4}..{:<5} {:>10.1} {:>9.1}",
            start + 1,
            end,
            s.mean,
            s.std_error()
        );
    }
    eprintln!("wall time {:.1} s", started.elapsed().as_secs_f64());
    ExitCode::SUCCESS
}
