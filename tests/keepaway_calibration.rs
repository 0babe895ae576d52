//! The calibration record (`keepaway_calibrate`'s JSON) against the lab's own runs: a
//! fixed policy's figures are `measure_policy`'s, a learning run's are `learning_run`'s
//! with the run length the record documents.

use td_transfer::keepaway::learn::EpisodeSummary;
use td_transfer::keepaway::{KeepawayConfig, KeeperPolicy};
use td_transfer_lab::keepaway::calibration::{
    CalibrationPolicy, CalibrationSpec, Crossings, calibrate,
};
use td_transfer_lab::keepaway::run::{DurationStats, learning_run, measure_policy};

#[test]
fn fixed_policies_report_measure_policys_figures() {
    for (policy, keeper_policy, region) in [
        (CalibrationPolicy::HandCoded, KeeperPolicy::HandCoded, 20.0),
        (CalibrationPolicy::Random, KeeperPolicy::Random, 25.0),
        (CalibrationPolicy::Hold, KeeperPolicy::AlwaysHold, 20.0),
    ] {
        let spec = CalibrationSpec {
            region,
            episodes: Some(40),
            seed: 7,
            ..CalibrationSpec::reference(policy)
        };
        let record = calibrate(&spec).unwrap();
        let config = KeepawayConfig::new(3, 2).with_region(region);
        let stats = DurationStats::of(&measure_policy(config, keeper_policy, 40, 7).unwrap());
        assert_eq!(record.episodes, 40);
        assert_eq!(record.mean_s, stats.mean_seconds, "{policy:?}");
        assert_eq!(record.sd_s, stats.sd_seconds, "{policy:?}");
        assert_eq!(record.ball_out_share, stats.out_fraction, "{policy:?}");
        assert_eq!(record.crossings_h, None);
        assert_eq!(
            (record.keepers, record.takers, record.region),
            (3, 2, region)
        );
        assert_eq!(record.policy, policy);
        let json = serde_json::to_value(record).unwrap();
        assert!(json["crossings_h"].is_null());
    }
}

#[test]
fn a_learning_run_capped_by_episodes_is_learning_runs() {
    let spec = CalibrationSpec {
        episodes: Some(30),
        seed: 3,
        ..CalibrationSpec::reference(CalibrationPolicy::Learning)
    };
    let record = calibrate(&spec).unwrap();
    let eps = learning_run(KeepawayConfig::new(3, 2).with_region(20.0), 30, 3).unwrap();
    // Fewer episodes than the 1000-episode window: the figures cover them all.
    let stats = DurationStats::of(&eps);
    assert_eq!(record.episodes, 30);
    assert_eq!(record.mean_s, stats.mean_seconds);
    assert_eq!(record.sd_s, stats.sd_seconds);
    assert_eq!(record.ball_out_share, stats.out_fraction);
    // No full window, so no crossing: present, every threshold null.
    let none = Crossings {
        h8: None,
        h10: None,
        h12: None,
    };
    assert_eq!(record.crossings_h, Some(none));
    let json = serde_json::to_value(record).unwrap();
    assert_eq!(
        json["crossings_h"],
        serde_json::json!({"8": null, "10": null, "12": null})
    );
}

#[test]
fn a_learning_run_capped_by_hours_stops_after_the_episode_that_reaches_them() {
    let hours = 0.02; // 720 cycles.
    let spec = CalibrationSpec {
        hours: Some(hours),
        seed: 5,
        ..CalibrationSpec::reference(CalibrationPolicy::Learning)
    };
    let record = calibrate(&spec).unwrap();
    let n = record.episodes;
    let eps = learning_run(KeepawayConfig::new(3, 2).with_region(20.0), n, 5).unwrap();
    let cycles = |e: &[EpisodeSummary]| e.iter().map(|e| u64::from(e.cycles)).sum::<u64>();
    assert!(cycles(&eps) >= 720, "{n} episodes, {} cycles", cycles(&eps));
    assert!(cycles(&eps[..n - 1]) < 720);
    assert_eq!(record.mean_s, DurationStats::of(&eps).mean_seconds);
    // Both limits: whichever comes first.
    let both = calibrate(&CalibrationSpec {
        episodes: Some(n - 1),
        ..spec
    })
    .unwrap();
    assert_eq!(both.episodes, n - 1);
    let longer = calibrate(&CalibrationSpec {
        episodes: Some(n + 5),
        ..spec
    })
    .unwrap();
    assert_eq!(longer, record);
    assert!(record.ball_out_share >= 0.0 && record.ball_out_share <= 1.0);
}

/// The committed calibration records (`docs/keepaway-calibration/`) are what the simulator
/// gives today: each is rerun from its own task, policy, perception and run length (seed 1)
/// and compared field by field.
#[test]
fn committed_calibration_records_reproduce() {
    use td_transfer_lab::keepaway::calibration::CalibrationRecord;
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/keepaway-calibration");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "json") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let want: CalibrationRecord = serde_json::from_str(&text).unwrap();
        let learning = want.policy == CalibrationPolicy::Learning;
        let spec = CalibrationSpec {
            keepers: want.keepers,
            takers: want.takers,
            region: want.region,
            policy: want.policy,
            perception: want.perception,
            episodes: (!learning).then_some(want.episodes),
            hours: learning.then_some(20.0),
            seed: 1,
        };
        assert_eq!(calibrate(&spec).unwrap(), want, "{}", path.display());
        checked += 1;
    }
    assert_eq!(checked, 8, "two perceptions × four policies");
}
