//! Calibration of the keepaway simulator: mean episode durations of the random,
//! always-hold and hand-coded keepers on 3v2 (20 × 20 and 25 × 25 m) and on the larger
//! tasks, a learning curve beside the public references, and a reduced 4v3 transfer run.
//!
//! `cargo run --release --example keepaway_calibrate -- [EPISODES] [LEARNING_EPISODES]`
//! (`--help` describes them).

use clap::Parser;
use clap::builder::RangedU64ValueParser;
use std::process::ExitCode;
use td_transfer::keepaway::{KeepawayConfig, KeeperPolicy};
use td_transfer::transfer::{Criterion, TransferMethod};
use td_transfer_lab::keepaway::run::{
    DurationStats, freeze, learning_curve, learning_run, measure_policy, train, transfer_run,
};

/// Calibration of the keepaway simulator: mean episode durations of the random,
/// always-hold and hand-coded keepers, a 3v2 learning curve beside the public references,
/// and a reduced 4v3 transfer run. Prints Markdown tables.
#[derive(Debug, Parser)]
#[command(long_about = None)]
struct Args {
    /// Episodes per keeper policy and task, at least 1
    #[arg(value_name = "EPISODES", default_value_t = 1000,
          value_parser = RangedU64ValueParser::<usize>::new().range(1..))]
    episodes: usize,
    /// Episodes of the 3v2 learning run, at least 1 (the 4v3 source trains
    /// min(this, 1600) episodes)
    #[arg(value_name = "LEARNING_EPISODES", default_value_t = 3000,
          value_parser = RangedU64ValueParser::<usize>::new().range(1..))]
    learning_episodes: usize,
}

fn main() -> ExitCode {
    match calibrate(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("a run failed: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Prints every table.
fn calibrate(args: Args) -> Result<(), td_transfer::Error> {
    let (episodes, learn_eps) = (args.episodes, args.learning_episodes);
    println!("3v2 keepaway, {episodes} episodes per policy (seed 1)\n");
    println!("| region | policy | mean s | sd s | ball out | reference (3v2, 20x20, rcssserver) |");
    println!("|---|---|---|---|---|---|");
    for size in [20.0, 25.0] {
        let config = KeepawayConfig::new(3, 2).with_region(size);
        for (policy, name, reference) in [
            (KeeperPolicy::Random, "random", "about 5-6.5 s"),
            (
                KeeperPolicy::AlwaysHold,
                "always hold",
                "shorter than random",
            ),
            (KeeperPolicy::HandCoded, "hand-coded", "about 8-9 s"),
        ] {
            let s = DurationStats::of(&measure_policy(config, policy, episodes, 1)?);
            println!(
                "| {size}x{size} | {name} | {:.2} | {:.2} | {:.0} % | {} |",
                s.mean_seconds,
                s.sd_seconds,
                100.0 * s.out_fraction,
                if size == 20.0 {
                    reference
                } else {
                    "longer than on 20x20"
                }
            );
        }
    }
    println!(
        "\nLarger tasks on 25x25, {episodes} episodes (seed 2): mean s (simulated s per wall s)\n"
    );
    println!("| task | random | always hold | hand-coded |");
    println!("|---|---|---|---|");
    for (k, t) in [(4, 3), (5, 4), (6, 5)] {
        let mut row = format!("| {k}v{t} |");
        for policy in [
            KeeperPolicy::Random,
            KeeperPolicy::AlwaysHold,
            KeeperPolicy::HandCoded,
        ] {
            let start = std::time::Instant::now();
            let eps = measure_policy(KeepawayConfig::new(k, t), policy, episodes, 2)?;
            let wall = start.elapsed().as_secs_f64();
            let s = DurationStats::of(&eps);
            let sim: f64 = eps.iter().map(|e| e.seconds()).sum();
            row += &format!(" {:.2} ({:.0}x) |", s.mean_seconds, sim / wall);
        }
        println!("{row}");
    }
    println!(
        "\nLearning 3v2 on 20x20, {learn_eps} episodes (seed 1), moving average of 1000 episodes"
    );
    println!(
        "reference (example.kwy, real server): 8 s after 3.0 h, 10 s after 8.4 h, 12 s after 19.7 h\n"
    );
    println!("| episodes | simulated hours | mean s (last ≤1000) |");
    println!("|---|---|---|");
    let eps = learning_run(KeepawayConfig::new(3, 2).with_region(20.0), learn_eps, 1)?;
    let every = (learn_eps / 10).max(1);
    for (i, (h, m)) in learning_curve(&eps, 1000, every).into_iter().enumerate() {
        println!("| {} | {h:.2} | {m:.2} |", (i + 1) * every);
    }
    let full: Vec<(f64, f64)> = learning_curve(&eps, 1000, 1)
        .into_iter()
        .skip(999)
        .collect();
    for threshold in [8.0, 9.0, 10.0, 11.0, 12.0] {
        match full.iter().find(|(_, m)| *m > threshold) {
            Some((h, _)) => println!("1000-episode mean first above {threshold} s after {h:.2} h"),
            None => println!("1000-episode mean never above {threshold} s"),
        }
    }
    let source_eps = learn_eps.min(1600);
    println!(
        "\nReduced 4v3 transfer on 25x25 (seed 3): 3v2 source trained {source_eps} episodes on 25x25"
    );
    let (_, source) = train(KeepawayConfig::new(3, 2), source_eps, 3)?;
    let frozen = freeze(&source, 3, 2, None)?;
    for method in [
        TransferMethod::NoTransfer,
        TransferMethod::QValueReuse { mapping: 0 },
        TransferMethod::ValueAddition(Criterion::MeanQ),
    ] {
        let eps = transfer_run(KeepawayConfig::new(4, 3), &frozen, (3, 2), method, 1000, 3)?;
        let first = DurationStats::of(&eps[..200]);
        let last = DurationStats::of(&eps[800..]);
        println!(
            "{:>22}: mean of episodes 1-200 {:.2} s, 801-1000 {:.2} s",
            method.name(),
            first.mean_seconds,
            last.mean_seconds
        );
    }
    Ok(())
}
