//! Learns Mountain Car without transfer and prints the learning curve.
//!
//! ```text
//! cargo run --release --example mc3d_learn -- [--task mc3d|mc2d|sutton2000]
//!     [--runs 10] [--episodes 500] [--seed 1] [--threads N]
//! ```
//! `mc3d` is the paper's target task without transfer (§5.1), `mc2d` its source task, and
//! `sutton2000` the settings of Sutton's 2000 Mountain Car code. Runs go in parallel;
//! progress goes to stderr and the curve to stdout.

use std::process::ExitCode;
use td_transfer::mountain_car::{MountainCar2D, MountainCar3D};
use td_transfer_lab::mountain_car::run::{LearningRun, RunResult, learn};
use td_transfer_lab::report::Progress;
use td_transfer_lab::stats::{Summary, per_episode, window};
use td_transfer_lab::trials::{default_threads, run_parallel, trial_seed};

struct Args {
    task: String,
    runs: usize,
    episodes: usize,
    seed: u64,
    threads: usize,
}

fn parse() -> Result<Args, String> {
    let mut args = Args {
        task: "mc3d".into(),
        runs: 10,
        episodes: 500,
        seed: 1,
        threads: default_threads(),
    };
    let mut it = std::env::args().skip(1);
    while let Some(flag) = it.next() {
        let mut value = || it.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--task" => args.task = value()?,
            "--runs" => args.runs = value()?.parse().map_err(|e| format!("--runs: {e}"))?,
            "--episodes" => {
                args.episodes = value()?.parse().map_err(|e| format!("--episodes: {e}"))?
            }
            "--seed" => args.seed = value()?.parse().map_err(|e| format!("--seed: {e}"))?,
            "--threads" => {
                args.threads = value()?.parse().map_err(|e| format!("--threads: {e}"))?
            }
            "-h" | "--help" => {
                return Err(
                    "usage: mc3d_learn [--task mc3d|mc2d|sutton2000] [--runs N] \
                            [--episodes N] [--seed S] [--threads N]"
                        .into(),
                );
            }
            other => return Err(format!("unknown argument {other} (try --help)")),
        }
    }
    if args.runs == 0 || args.episodes == 0 {
        return Err("--runs and --episodes must be at least 1".into());
    }
    Ok(args)
}

fn main() -> ExitCode {
    let args = match parse() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("{e}");
            return ExitCode::from(2);
        }
    };
    let (settings, run): (LearningRun, fn(&LearningRun, u64) -> _) = match args.task.as_str() {
        "mc3d" => (
            LearningRun::paper_mc3d(args.episodes),
            learn::<MountainCar3D>,
        ),
        "mc2d" => (
            LearningRun::paper_mc2d(args.episodes),
            learn::<MountainCar2D>,
        ),
        "sutton2000" => (
            LearningRun::sutton_2000(args.episodes),
            learn::<MountainCar2D>,
        ),
        other => {
            eprintln!("unknown task {other}: use mc3d, mc2d or sutton2000");
            return ExitCode::from(2);
        }
    };
    eprintln!(
        "{}: {} runs x {} episodes, seed {}, {} threads",
        args.task, args.runs, args.episodes, args.seed, args.threads
    );
    let started = std::time::Instant::now();
    let progress = Progress::new("runs", args.runs);
    let results: Vec<Result<RunResult, _>> = run_parallel(
        args.runs,
        args.threads,
        |i| run(&settings, trial_seed(args.seed, i)),
        |_, _| progress.tick(),
    );
    progress.finish();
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
