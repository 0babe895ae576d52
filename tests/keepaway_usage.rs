//! The mapping-usage study reruns the table's own runs and counts every choice.

use td_transfer::keepaway::Perception;
use td_transfer_lab::keepaway::experiment::{Condition, Method, RunOptions, TableSpec, run_trials};
use td_transfer_lab::keepaway::records::RunRecord;
use td_transfer_lab::keepaway::usage::{RunUsage, effective_mappings, mapping_usage, summarise};

fn reduced_spec() -> TableSpec {
    let row = |source, source_episodes, method| Condition {
        source,
        source_episodes,
        method,
        paper_total_hours: f64::NAN,
    };
    TableSpec {
        table: 6,
        target: (4, 3),
        paper_threshold: 9.0,
        paper_no_transfer_hours: 13.38,
        conditions: vec![
            row(None, 0, Method::NoTransfer),
            row(Some((3, 2)), 60, Method::MultipleMappings),
            row(Some((3, 2)), 60, Method::NearestAgents),
            row(Some((3, 2)), 120, Method::MultipleMappings),
        ],
    }
}

#[test]
fn usage_runs_are_the_tables_runs_and_count_every_choice() {
    let spec = reduced_spec();
    let (seed, hours) = (7, 0.08);
    for &perception in Perception::ALL {
        let options = RunOptions {
            perception,
            ..RunOptions::default()
        };
        let (_, runs) = run_trials(&spec, seed, &[0, 1], options, hours, 2, &|| {}).unwrap();
        let usage = mapping_usage(&spec, seed, &[0, 1], hours, perception, 2, &|| {}).unwrap();
        check_usage(&spec, &runs, &usage);
    }
}

fn check_usage(spec: &TableSpec, runs: &[RunRecord], usage: &[RunUsage]) {
    // Only the MM conditions, once per trial.
    assert_eq!(usage.len(), 4);
    for u in usage {
        assert_eq!(
            spec.conditions[u.condition].method,
            Method::MultipleMappings
        );
        let table_run = runs
            .iter()
            .find(|r| r.trial == u.trial && r.condition == u.condition)
            .unwrap();
        assert_eq!(u.cycles, table_run.cycles, "observing changed the run");
        assert_eq!(u.per_hour.len(), 1, "a 0.08 h run fits in its first hour");
        let totals = u.totals();
        assert_eq!(totals.len(), 9, "4v3 from 3v2 has 9 mappings");
        // Every keeper decision goes through Value-Addition; each episode has at least
        // one decision, and no decision chooses more than one mapping.
        let choices: u64 = totals.iter().sum();
        assert!(choices >= u.cycles.len() as u64, "{choices} choices");
        let decisions_bound: u64 = u.cycles.iter().map(|&c| u64::from(c)).sum();
        assert!(choices <= decisions_bound, "more choices than cycles");
    }
    let s = summarise(spec, usage).unwrap();
    assert_eq!(
        s.iter().map(|x| x.condition).collect::<Vec<_>>(),
        vec![1, 3]
    );
    for x in &s {
        assert_eq!(x.mappings, 9);
        assert!((0.0..=1.0).contains(&x.na_share.mean));
        assert!(x.effective.mean >= 1.0 && x.effective.mean <= 9.0);
        assert!(x.top.0 < 9 && x.top.1 > 0.0 && x.top.1 <= 1.0);
        // NA keeps both the closest taker and the closest teammate.
        assert!(x.closest_taker.mean >= x.na_share.mean);
        assert!(x.closest_mate.mean >= x.na_share.mean);
        assert!(x.closest_taker.mean <= 1.0 && x.closest_mate.mean <= 1.0);
        // Rewards are positive durations, so a trained source values hold above 0.
        assert!(x.hold_offset.mean.is_finite() && x.hold_offset.mean > 0.0);
        assert!(x.episode_seconds.mean > 0.0);
    }
    assert!((effective_mappings(&[1, 1]) - 2.0).abs() < 1e-12);
}
