//! Calibration of the keepaway simulator against the public references.
//!
//! One run, one JSON record (issue 16, item 3;
//! [`td_transfer_lab::keepaway::calibration`] defines the figures):
//!
//! ```text
//! cargo run --release --example keepaway_calibrate -- --keepers 3 --takers 2 --region 20 \
//!     --policy hand-coded --perception full --episodes 1000 --seed 1 --json hand-coded.json
//! cargo run --release --example keepaway_calibrate -- --policy learning --hours 20
//! ```
//!
//! The Markdown report of every table (random, always-hold and hand-coded keepers on
//! 3v2 20 × 20 and 25 × 25 and on the larger tasks, a 3v2 learning curve, a reduced 4v3
//! transfer run):
//!
//! ```text
//! cargo run --release --example keepaway_calibrate -- report [EPISODES] [LEARNING_EPISODES]
//! ```
//!
//! `--help` and `report --help` describe the options.

use clap::builder::RangedU64ValueParser;
use clap::error::ErrorKind;
use clap::{CommandFactory, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use td_transfer::keepaway::{KeepawayConfig, KeeperPolicy};
use td_transfer::transfer::{Criterion, TransferMethod};
use td_transfer_lab::formats::to_json_pretty;
use td_transfer_lab::keepaway::calibration::{
    CROSSING_WINDOW, CalibrationPolicy, CalibrationSpec, Perception, calibrate,
    first_crossing_hours, parse_learning_hours, parse_region,
};
use td_transfer_lab::keepaway::run::{
    DurationStats, freeze, learning_curve, learning_run, measure_policy, train, transfer_run,
};
use td_transfer_lab::reading::parse_named;
use td_transfer_lab::snapshot_file::write_atomic;

/// What `--episodes` and `--hours` mean, and what the record holds.
const RUN_LENGTH_HELP: &str = "\
Run length:
  random, hold, hand-coded  exactly --episodes episodes (default 1000); --hours is refused.
  learning                  until the first limit given: --hours simulated hours (the run
                            stops after the episode that reaches them) or --episodes
                            episodes; with neither, 20 h (the logged server run on 3v2
                            20 x 20 that the crossings are compared with).

Record (JSON on stdout, or in --json FILE):
  {\"keepers\", \"takers\", \"region\", \"policy\", \"perception\", \"mean_s\", \"sd_s\",
   \"ball_out_share\", \"episodes\", \"crossings_h\": {\"8\", \"10\", \"12\"}}
  Fixed policies: mean_s, sd_s, ball_out_share over all episodes; crossings_h is null.
  learning: mean_s, sd_s, ball_out_share over the last 1000 episodes (all, if fewer);
  episodes counts all; crossings_h holds the simulated hours at which the mean of the
  last 1000 episodes (full windows only) first reaches 8, 10 and 12 s, null if never.

Perception: full (the exact state every cycle) or server (the soccer server's sees every
150 ms and each player's own world model; docs: td_transfer::keepaway::perception).

The Markdown tables of every policy and task: keepaway_calibrate report --help";

/// Calibration of the keepaway simulator: one keeper policy on one task, summarised as a
/// JSON record beside the public references (3v2 20 x 20 on rcssserver: random 5-6.5 s,
/// always-hold shorter, hand-coded 8-9 s, learning 8 / 10 / 12 s after 3.0 / 8.4 / 19.7 h).
#[derive(Debug, Parser)]
#[command(
    name = "keepaway_calibrate",
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true,
    after_long_help = RUN_LENGTH_HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    run: RunArgs,
}

/// One calibration run.
#[derive(Debug, clap::Args)]
struct RunArgs {
    /// Keepers K, 2..=6
    #[arg(long, value_name = "K", default_value_t = 3,
          value_parser = RangedU64ValueParser::<usize>::new().range(2..=6))]
    keepers: usize,
    /// Takers T, 1..=5
    #[arg(long, value_name = "T", default_value_t = 2,
          value_parser = RangedU64ValueParser::<usize>::new().range(1..=5))]
    takers: usize,
    /// Side of the square region, m, in [5, 100]
    #[arg(long, value_name = "M", default_value_t = 20.0, value_parser = parse_region,
          allow_negative_numbers = true)]
    region: f64,
    /// The keepers' policy
    #[arg(long, value_enum, required = true)]
    policy: Option<CalibrationPolicy>,
    /// What the players perceive: full or server
    #[arg(long, value_name = "NAME", default_value = "full",
          value_parser = parse_named::<Perception>)]
    perception: Perception,
    /// Episodes, at least 1: a fixed policy's count (default 1000), a learning run's cap
    #[arg(long, value_name = "N",
          value_parser = RangedU64ValueParser::<usize>::new().range(1..))]
    episodes: Option<usize>,
    /// Simulated hours of a learning run, above 0 (default 20 unless --episodes is given)
    #[arg(long, value_name = "H", value_parser = parse_learning_hours,
          allow_negative_numbers = true)]
    hours: Option<f64>,
    /// Seed of the simulator and the learners
    #[arg(long, value_name = "S", default_value_t = 1)]
    seed: u64,
    /// Write the record to FILE (atomically) instead of stdout
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The Markdown tables: random, always-hold and hand-coded keepers on 3v2 (20 x 20,
    /// 25 x 25) and on 4v3-6v5, a 3v2 20 x 20 learning curve, a reduced 4v3 transfer run
    Report(ReportArgs),
}

/// The Markdown report's run lengths.
#[derive(Debug, clap::Args)]
struct ReportArgs {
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
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Report(args)) => report(args).map_err(|e| e.to_string()),
        None => run(cli.run),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// One calibration run, its record on stdout or in `--json`.
fn run(args: RunArgs) -> Result<(), String> {
    let policy = args
        .policy
        .expect("clap requires --policy without a subcommand");
    if args.hours.is_some() && policy != CalibrationPolicy::Learning {
        Cli::command()
            .error(
                ErrorKind::ArgumentConflict,
                "--hours applies to --policy learning only; a fixed policy plays --episodes episodes",
            )
            .exit();
    }
    let spec = CalibrationSpec {
        keepers: args.keepers,
        takers: args.takers,
        region: args.region,
        policy,
        perception: args.perception,
        episodes: args.episodes,
        hours: args.hours,
        seed: args.seed,
    };
    let record = calibrate(&spec).map_err(|e| e.to_string())?;
    let text = to_json_pretty(&record).map_err(|e| e.to_string())? + "\n";
    match args.json {
        Some(path) => write_atomic(&path, text.as_bytes())
            .map_err(|e| format!("writing {}: {e}", path.display())),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}

/// Prints every table.
fn report(args: ReportArgs) -> Result<(), td_transfer::Error> {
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
    for threshold in [8.0, 9.0, 10.0, 11.0, 12.0] {
        match first_crossing_hours(&eps, CROSSING_WINDOW, threshold) {
            Some(h) => println!("1000-episode mean first reaches {threshold} s after {h:.2} h"),
            None => println!("1000-episode mean never reaches {threshold} s"),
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

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(args: &[&str]) -> Result<Cli, clap::Error> {
        Cli::try_parse_from(std::iter::once("keepaway_calibrate").chain(args.iter().copied()))
    }

    #[test]
    fn the_issues_flags_parse() {
        let cli = parse(&[
            "--keepers",
            "4",
            "--takers",
            "3",
            "--region",
            "25",
            "--policy",
            "hand-coded",
            "--perception",
            "server",
            "--episodes",
            "10",
            "--seed",
            "7",
            "--json",
            "out.json",
        ])
        .unwrap();
        assert!(cli.command.is_none());
        let r = cli.run;
        assert_eq!((r.keepers, r.takers, r.region), (4, 3, 25.0));
        assert_eq!(r.policy, Some(CalibrationPolicy::HandCoded));
        assert_eq!(r.perception, Perception::Server);
        assert_eq!((r.episodes, r.hours, r.seed), (Some(10), None, 7));
        assert_eq!(r.json.as_deref(), Some(std::path::Path::new("out.json")));
    }

    #[test]
    fn defaults_are_the_reference_task() {
        let r = parse(&["--policy", "learning"]).unwrap().run;
        assert_eq!((r.keepers, r.takers, r.region, r.seed), (3, 2, 20.0, 1));
        assert_eq!(r.perception, Perception::Full);
        assert_eq!((r.episodes, r.hours), (None, None));
    }

    #[test]
    fn bad_flags_are_usage_errors() {
        for args in [
            &[][..],
            &["--policy", "greedy"],
            &["--policy", "hold", "--perception", "partial"],
            &["--policy", "hold", "--keepers", "7"],
            &["--policy", "hold", "--keepers", "1"],
            &["--policy", "hold", "--takers", "0"],
            &["--policy", "hold", "--takers", "6"],
            &["--policy", "hold", "--region", "0"],
            &["--policy", "hold", "--region", "-20"],
            &["--policy", "hold", "--region", "NaN"],
            &["--policy", "hold", "--episodes", "0"],
            &["--policy", "learning", "--hours", "0"],
            &["--policy", "learning", "--hours", "inf"],
            &["report", "--policy", "hold"],
            &["report", "0"],
        ] {
            let e = parse(args).expect_err(&format!("{args:?}"));
            assert_eq!(e.exit_code(), 2, "{args:?}: {e}");
        }
    }

    #[test]
    fn report_keeps_the_positional_lengths() {
        let cli = parse(&["report", "1000", "12000"]).unwrap();
        match cli.command {
            Some(Command::Report(a)) => {
                assert_eq!((a.episodes, a.learning_episodes), (1000, 12000))
            }
            None => panic!("no report"),
        }
    }

    #[test]
    fn help_documents_the_run_lengths() {
        Cli::command().debug_assert();
        let help = Cli::command().render_long_help().to_string();
        for needle in ["--hours", "crossings_h", "null", "server", "report"] {
            assert!(help.contains(needle), "{needle}");
        }
    }
}
