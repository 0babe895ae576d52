//! Calibration of the keepaway simulator against the public references: one task, one
//! keeper policy, one perception model, summarised as a [`CalibrationRecord`] (the JSON
//! record of issue 16, item 3, written by `examples/keepaway_calibrate.rs`).
//!
//! # Run length
//! - Fixed policies (`random`, `hold`, `hand-coded`) play exactly `episodes` episodes
//!   ([`DEFAULT_EPISODES`] unless given); a limit in hours is refused
//!   ([`CalibrationError::HoursForFixedPolicy`]), since their figures are per episode.
//! - `learning` plays until the first limit given is reached: `hours` simulated hours (the
//!   run stops after the episode that reaches them, as the experiments' target runs do) or
//!   `episodes` episodes. With neither it learns [`DEFAULT_LEARNING_HOURS`] h, the length
//!   of the logged server run on 3v2 20 × 20 that the crossings are compared with.
//!
//! # What the record's figures are
//! - Fixed policies: `mean_s`, `sd_s` and `ball_out_share` over all `episodes` episodes
//!   ([`DurationStats`]); `crossings_h` is `null`, so every record has the same keys.
//! - `learning`: `mean_s`, `sd_s` and `ball_out_share` over the last
//!   [`CROSSING_WINDOW`] episodes (all of them in a shorter run), the keepers as learnt at
//!   the end; `episodes` counts every episode played. `crossings_h` gives, for 8, 10 and
//!   12 s, the simulated hours (from the run's start to the end of the episode) at which
//!   the mean of the last [`CROSSING_WINDOW`] episodes first reaches (≥) the threshold,
//!   counting only full windows ([`first_crossing_hours`]); `null` when never reached.
//!
//! # Perception
//! [`Perception::Full`] (every player sees the exact state every cycle) or
//! [`Perception::Server`] (the server's sees and the framework's world model,
//! [`td_transfer::keepaway::perception`]).
//!
//! # References
//! - P. Stone, R. S. Sutton, G. Kuhlmann (2005), "Reinforcement Learning for RoboCup
//!   Soccer Keepaway", Adaptive Behavior 13(3): the random, always-hold and hand-coded
//!   keepers and the 1000-episode moving average of the learning curves.
//! - `tools/example.kwy` of the keepaway framework, a logged 3v2 20 × 20 learning run on
//!   rcssserver: 8 / 10 / 12 s after 3.0 / 8.4 / 19.7 h.

use super::CYCLES_PER_HOUR;
use super::run::{DurationStats, learning_run_while, measure_policy};
use serde::{Deserialize, Serialize};
use std::fmt;
pub use td_transfer::keepaway::Perception;
use td_transfer::keepaway::learn::EpisodeSummary;
use td_transfer::keepaway::{KeepawayConfig, KeeperPolicy};

/// Episodes of a fixed policy when none are given (the calibration tables' 1000).
pub const DEFAULT_EPISODES: usize = 1000;

/// Simulated hours of a learning run when neither limit is given (the logged server
/// run's length, `tools/example.kwy`).
pub const DEFAULT_LEARNING_HOURS: f64 = 20.0;

/// Episodes of the moving average whose crossings are reported (Stone, Sutton &
/// Kuhlmann 2005's learning curves).
pub const CROSSING_WINDOW: usize = 1000;

/// The thresholds of `crossings_h`, seconds.
pub const CROSSING_THRESHOLDS_S: [f64; 3] = [8.0, 10.0, 12.0];

/// The keepers' policy, by the names of the command line and the record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum CalibrationPolicy {
    /// Uniformly random among the K actions (the simulator's `KeeperPolicy::Random`).
    Random,
    /// Always HoldBall (`KeeperPolicy::AlwaysHold`).
    Hold,
    /// The hand-coded keepers of Stone, Sutton & Kuhlmann (`KeeperPolicy::HandCoded`).
    HandCoded,
    /// Sarsa(λ) keepers learning from zero weights (`KeeperPolicy::Learning`).
    Learning,
}

impl CalibrationPolicy {
    /// The simulator's policy.
    pub fn keeper_policy(self) -> KeeperPolicy {
        match self {
            Self::Random => KeeperPolicy::Random,
            Self::Hold => KeeperPolicy::AlwaysHold,
            Self::HandCoded => KeeperPolicy::HandCoded,
            Self::Learning => KeeperPolicy::Learning,
        }
    }
}

/// One calibration run: the task, the policy, the perception, the run length and the seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CalibrationSpec {
    /// Keepers K, 2..=6.
    pub keepers: usize,
    /// Takers T, 1..=5.
    pub takers: usize,
    /// Side of the square region, m, in [5, 100].
    pub region: f64,
    /// The keepers' policy.
    pub policy: CalibrationPolicy,
    /// What the players perceive.
    pub perception: Perception,
    /// Episodes: exactly this many for a fixed policy, at most this many when learning.
    pub episodes: Option<usize>,
    /// Simulated hours of a learning run, finite and above 0 (refused for fixed policies).
    pub hours: Option<f64>,
    /// Seed of the simulator's (and the learners') generator.
    pub seed: u64,
}

impl CalibrationSpec {
    /// `policy` on 3v2 in a 20 × 20 m region (the references' task) with full perception,
    /// the default run length and seed 1.
    pub fn reference(policy: CalibrationPolicy) -> Self {
        Self {
            keepers: 3,
            takers: 2,
            region: 20.0,
            policy,
            perception: Perception::Full,
            episodes: None,
            hours: None,
            seed: 1,
        }
    }

    /// The simulator's task.
    pub fn config(&self) -> KeepawayConfig {
        KeepawayConfig::new(self.keepers, self.takers)
            .with_region(self.region)
            .with_policy(self.policy.keeper_policy())
            .with_perception(self.perception)
    }
}

/// The simulated hours at which the 1000-episode average first reaches 8, 10 and 12 s;
/// `None` where it never does. Serialised with the thresholds as keys.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Crossings {
    /// Hours to 8 s.
    #[serde(rename = "8")]
    pub h8: Option<f64>,
    /// Hours to 10 s.
    #[serde(rename = "10")]
    pub h10: Option<f64>,
    /// Hours to 12 s.
    #[serde(rename = "12")]
    pub h12: Option<f64>,
}

impl Crossings {
    /// The crossings of [`CROSSING_THRESHOLDS_S`] by the [`CROSSING_WINDOW`]-episode
    /// average of `eps`.
    pub fn of(eps: &[EpisodeSummary]) -> Self {
        let [h8, h10, h12] =
            CROSSING_THRESHOLDS_S.map(|s| first_crossing_hours(eps, CROSSING_WINDOW, s));
        Self { h8, h10, h12 }
    }
}

/// The record of one calibration run (the keys of issue 16, item 3, in its order).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CalibrationRecord {
    /// Keepers K.
    pub keepers: usize,
    /// Takers T.
    pub takers: usize,
    /// Side of the square region, m.
    pub region: f64,
    /// The keepers' policy.
    pub policy: CalibrationPolicy,
    /// What the players perceived.
    #[serde(with = "crate::reading::by_name")]
    pub perception: Perception,
    /// Mean episode duration, s (a learning run's last [`CROSSING_WINDOW`] episodes).
    pub mean_s: f64,
    /// Standard deviation of the duration, s (the same episodes).
    pub sd_s: f64,
    /// Fraction of those episodes that ended with the ball out of the region, in [0, 1].
    pub ball_out_share: f64,
    /// Episodes played.
    pub episodes: usize,
    /// Learning only (`null` for fixed policies): hours to 8, 10 and 12 s.
    pub crossings_h: Option<Crossings>,
}

/// Why a calibration could not run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CalibrationError {
    /// A limit in hours was given for a fixed policy, which plays a number of episodes.
    HoursForFixedPolicy(CalibrationPolicy),
    /// A run length out of range: episodes below 1, hours not finite and above 0.
    RunLength {
        /// What is wrong.
        expected: &'static str,
    },
    /// The simulator's or the learners' error (a task out of range among them).
    Simulation(td_transfer::Error),
}

impl fmt::Display for CalibrationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::HoursForFixedPolicy(_) => f.write_str(
                "--hours applies to the learning policy only; a fixed policy plays --episodes episodes",
            ),
            Self::RunLength { expected } => write!(f, "run length: expected {expected}"),
            Self::Simulation(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for CalibrationError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Simulation(e) => Some(e),
            _ => None,
        }
    }
}

impl From<td_transfer::Error> for CalibrationError {
    fn from(e: td_transfer::Error) -> Self {
        Self::Simulation(e)
    }
}

/// The simulated hours, from the first episode's start to the end of episode `i`, at the
/// first `i` whose `window`-episode mean duration (episodes `i + 1 − window ..= i`) is at
/// least `threshold_s` seconds; `None` if no full window reaches it (a run shorter than
/// `window` has none, and `window` 0 is treated as 1).
///
/// Sums are kept in whole cycles, so a mean exactly at the threshold counts as reached
/// for any threshold that is a whole number of tenths of a second (the float running sum
/// of [`super::run::learning_curve`] can land an ulp below).
pub fn first_crossing_hours(
    eps: &[EpisodeSummary],
    window: usize,
    threshold_s: f64,
) -> Option<f64> {
    let window = window.max(1);
    // mean ≥ threshold ⇔ Σ cycles ≥ threshold · 10 cycles/s · window.
    let needed = threshold_s * 10.0 * window as f64;
    let (mut total, mut in_window) = (0u64, 0u64);
    for (i, e) in eps.iter().enumerate() {
        total += u64::from(e.cycles);
        in_window += u64::from(e.cycles);
        if i >= window {
            in_window -= u64::from(eps[i - window].cycles);
        }
        if i + 1 >= window && in_window as f64 >= needed {
            return Some(total as f64 / CYCLES_PER_HOUR as f64);
        }
    }
    None
}

/// A region side from a command-line argument, m: a number in [5, 100] (the simulator's
/// range, [`KeepawayConfig::validate`]).
///
/// # Errors
/// A message for anything else (NaN and infinities included).
pub fn parse_region(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(m) if (5.0..=100.0).contains(&m) => Ok(m),
        Ok(_) => Err("must be in [5, 100] m".into()),
        Err(e) => Err(e.to_string()),
    }
}

/// A learning run's length from a command-line argument, simulated hours: a finite
/// number above 0.
///
/// # Errors
/// A message for anything else (NaN and infinities included).
pub fn parse_learning_hours(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(h) if h.is_finite() && h > 0.0 => Ok(h),
        Ok(_) => Err("must be finite and more than 0".into()),
        Err(e) => Err(e.to_string()),
    }
}

/// Runs `spec` and summarises it: a fixed policy through [`measure_policy`], learning
/// through [`learning_run_while`] (the episodes of
/// [`super::run::learning_run`] with the same seed). See the [module docs](self) for the
/// run lengths and what each figure covers.
///
/// # Errors
/// [`CalibrationError::HoursForFixedPolicy`], [`CalibrationError::RunLength`], each
/// before any episode; [`CalibrationError::Simulation`] for a task the simulator refuses
/// ([`KeepawayConfig::validate`]) and for the simulator's and learners' errors.
pub fn calibrate(spec: &CalibrationSpec) -> Result<CalibrationRecord, CalibrationError> {
    if spec.episodes == Some(0) {
        return Err(CalibrationError::RunLength {
            expected: "at least 1 episode",
        });
    }
    if let Some(h) = spec.hours
        && !(h.is_finite() && h > 0.0)
    {
        return Err(CalibrationError::RunLength {
            expected: "hours finite and above 0",
        });
    }
    let config = spec.config();
    config.validate()?;
    let (eps, measured, crossings_h) = match spec.policy {
        CalibrationPolicy::Learning => {
            let hours = match (spec.episodes, spec.hours) {
                (None, None) => Some(DEFAULT_LEARNING_HOURS),
                (_, h) => h,
            };
            // As the experiments' target runs: play while fewer cycles than the limit.
            let limit = hours.map(|h| (h * CYCLES_PER_HOUR as f64) as u64);
            let mut cycles = 0u64;
            let eps = learning_run_while(config, spec.seed, |eps| {
                if let Some(e) = eps.last() {
                    cycles += u64::from(e.cycles);
                }
                spec.episodes.is_none_or(|n| eps.len() < n) && limit.is_none_or(|l| cycles < l)
            })?;
            let last = DurationStats::of(&eps[eps.len().saturating_sub(CROSSING_WINDOW)..]);
            let crossings = Crossings::of(&eps);
            (eps, last, Some(crossings))
        }
        fixed => {
            if spec.hours.is_some() {
                return Err(CalibrationError::HoursForFixedPolicy(fixed));
            }
            let n = spec.episodes.unwrap_or(DEFAULT_EPISODES);
            let eps = measure_policy(config, fixed.keeper_policy(), n, spec.seed)?;
            let stats = DurationStats::of(&eps);
            (eps, stats, None)
        }
    };
    Ok(CalibrationRecord {
        keepers: spec.keepers,
        takers: spec.takers,
        region: spec.region,
        policy: spec.policy,
        perception: spec.perception,
        mean_s: measured.mean_seconds,
        sd_s: measured.sd_seconds,
        ball_out_share: measured.out_fraction,
        episodes: eps.len(),
        crossings_h,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use td_transfer::keepaway::EpisodeEnd;

    /// Episodes of the given durations in cycles.
    fn eps(cycles: &[u32]) -> Vec<EpisodeSummary> {
        cycles
            .iter()
            .map(|&c| EpisodeSummary {
                cycles: c,
                end: EpisodeEnd::Taken,
                decisions: 0,
            })
            .collect()
    }

    #[test]
    fn crossing_reached_at_the_first_full_window_above() {
        // Windows of 2: means 5, 7.5, 9, 11 s; 8 s is first reached by episodes 3–4.
        let e = eps(&[40, 60, 90, 90, 130]);
        let h = first_crossing_hours(&e, 2, 8.0);
        assert_eq!(h, Some(280.0 / 36_000.0));
        assert_eq!(first_crossing_hours(&e, 2, 11.0), Some(410.0 / 36_000.0));
    }

    #[test]
    fn crossing_never_reached_is_none() {
        let e = eps(&[40, 60, 90, 90, 130]);
        assert_eq!(first_crossing_hours(&e, 2, 11.5), None);
        assert_eq!(first_crossing_hours(&[], 2, 8.0), None);
        // A window longer than the run never fills, whatever the durations.
        assert_eq!(first_crossing_hours(&eps(&[500, 500]), 3, 8.0), None);
    }

    #[test]
    fn crossing_exactly_at_the_threshold_counts() {
        // Mean of the window exactly 10 s (95 + 105 cycles), and of three equal tenths that
        // a float running sum would not hit exactly (0.1 · 3 ≠ 0.3).
        let e = eps(&[10, 95, 105]);
        assert_eq!(first_crossing_hours(&e, 2, 10.0), Some(210.0 / 36_000.0));
        assert_eq!(first_crossing_hours(&e, 2, 10.1), None);
        let tenths = eps(&[1, 1, 1]);
        assert_eq!(first_crossing_hours(&tenths, 3, 0.1), Some(3.0 / 36_000.0));
    }

    #[test]
    fn crossing_window_of_one_is_the_episode_itself() {
        let e = eps(&[50, 120, 30]);
        assert_eq!(first_crossing_hours(&e, 1, 12.0), Some(170.0 / 36_000.0));
        assert_eq!(first_crossing_hours(&e, 0, 12.0), Some(170.0 / 36_000.0));
    }

    fn record(crossings_h: Option<Crossings>) -> CalibrationRecord {
        CalibrationRecord {
            keepers: 3,
            takers: 2,
            region: 20.0,
            policy: CalibrationPolicy::HandCoded,
            perception: Perception::Full,
            mean_s: 16.5,
            sd_s: 10.25,
            ball_out_share: 0.375,
            episodes: 1000,
            crossings_h,
        }
    }

    #[test]
    fn json_has_exactly_the_issues_keys_in_order() {
        let text = serde_json::to_string(&record(None)).unwrap();
        assert_eq!(
            text,
            r#"{"keepers":3,"takers":2,"region":20.0,"policy":"hand-coded","perception":"full","mean_s":16.5,"sd_s":10.25,"ball_out_share":0.375,"episodes":1000,"crossings_h":null}"#
        );
    }

    #[test]
    fn json_crossings_are_keyed_by_threshold_with_null_for_never() {
        let r = CalibrationRecord {
            policy: CalibrationPolicy::Learning,
            ..record(Some(Crossings {
                h8: Some(2.5),
                h10: Some(4.75),
                h12: None,
            }))
        };
        let v: serde_json::Value = serde_json::to_value(r).unwrap();
        let keys: Vec<&str> = v.as_object().unwrap().keys().map(String::as_str).collect();
        let mut expected = [
            "keepers",
            "takers",
            "region",
            "policy",
            "perception",
            "mean_s",
            "sd_s",
            "ball_out_share",
            "episodes",
            "crossings_h",
        ];
        expected.sort_unstable();
        assert_eq!(keys, expected, "serde_json::Map sorts its keys");
        assert_eq!(v["policy"], "learning");
        assert_eq!(
            v["crossings_h"],
            serde_json::json!({"8": 2.5, "10": 4.75, "12": null})
        );
        let back: CalibrationRecord = serde_json::from_value(v).unwrap();
        assert_eq!(back, r);
    }

    #[test]
    fn policy_and_perception_names() {
        use clap::ValueEnum;
        for (p, name) in [
            (CalibrationPolicy::Random, "random"),
            (CalibrationPolicy::Hold, "hold"),
            (CalibrationPolicy::HandCoded, "hand-coded"),
            (CalibrationPolicy::Learning, "learning"),
        ] {
            assert_eq!(serde_json::to_value(p).unwrap(), name);
            assert_eq!(p.to_possible_value().unwrap().get_name(), name);
        }
        for p in Perception::ALL {
            let r = CalibrationRecord {
                perception: *p,
                ..record(None)
            };
            let json = serde_json::to_value(r).unwrap();
            assert_eq!(json["perception"], p.name());
            assert_eq!(
                serde_json::from_value::<CalibrationRecord>(json).unwrap(),
                r
            );
        }
    }

    #[test]
    fn parsers_take_the_simulators_ranges() {
        assert_eq!(parse_region("20"), Ok(20.0));
        assert_eq!(parse_region("5"), Ok(5.0));
        assert_eq!(parse_region("100"), Ok(100.0));
        for bad in ["4.9", "0", "-20", "NaN", "inf", "100.5", "twenty"] {
            assert!(parse_region(bad).is_err(), "{bad}");
        }
        assert_eq!(parse_learning_hours("0.5"), Ok(0.5));
        for bad in ["0", "-1", "NaN", "inf", "x"] {
            assert!(parse_learning_hours(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn refusals_come_before_any_episode() {
        let hours = CalibrationSpec {
            hours: Some(1.0),
            ..CalibrationSpec::reference(CalibrationPolicy::Random)
        };
        assert_eq!(
            calibrate(&hours),
            Err(CalibrationError::HoursForFixedPolicy(
                CalibrationPolicy::Random
            ))
        );
        for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let bad = CalibrationSpec {
                hours: Some(h),
                ..CalibrationSpec::reference(CalibrationPolicy::Learning)
            };
            assert!(matches!(
                calibrate(&bad),
                Err(CalibrationError::RunLength { .. })
            ));
        }
        let none = CalibrationSpec {
            episodes: Some(0),
            ..CalibrationSpec::reference(CalibrationPolicy::Hold)
        };
        assert!(matches!(
            calibrate(&none),
            Err(CalibrationError::RunLength { .. })
        ));
        for (keepers, takers, region) in [(7, 2, 20.0), (3, 0, 20.0), (3, 2, 4.0), (3, 2, f64::NAN)]
        {
            let bad = CalibrationSpec {
                keepers,
                takers,
                region,
                ..CalibrationSpec::reference(CalibrationPolicy::Hold)
            };
            assert!(matches!(
                calibrate(&bad),
                Err(CalibrationError::Simulation(
                    td_transfer::Error::InvalidParameter { .. }
                ))
            ));
        }
    }
}
