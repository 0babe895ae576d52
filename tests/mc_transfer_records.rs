//! Record files of the Mountain Car transfer experiment: round trip, shard merge and
//! malformed input.

use td_transfer_lab::mountain_car::experiment::{AgentRun, TrialResult, Usage};
use td_transfer_lab::mountain_car::records::{
    RecordSettings, merge, records_from_str, records_to_string,
};

fn settings() -> RecordSettings {
    RecordSettings {
        source_episodes: 3,
        target_episodes: 2,
        base_seed: 42,
        clamp_source_states: false,
    }
}

fn trial(i: usize) -> TrialResult {
    let mut usage = Usage::empty();
    usage.decisions = 10;
    usage.chosen[4] = 7;
    usage.chosen[0] = 3;
    usage.state_sum[4] = [-0.1, 0.2, 1e-3, -0.0];
    usage.state_sum[0] = [0.1 + 0.2, -1.2, 0.07, 5e-324];
    TrialResult {
        trial: i,
        source_steps: vec![5000, 400, 106],
        agents: vec![AgentRun {
            agent: "value-addition-mean".into(),
            trial: i,
            seed: u64::MAX - i as u64,
            steps: vec![4999, 1234],
            usage,
        }],
    }
}

#[test]
fn records_round_trip_exactly() {
    let trials = vec![trial(0), trial(1)];
    let text = records_to_string(&settings(), &trials);
    let (s, back) = records_from_str(&text).unwrap();
    assert_eq!(s, settings());
    assert_eq!(back, trials);
}

#[test]
fn shards_merge_in_trial_order_and_conflicts_are_refused() {
    let a = (settings(), vec![trial(1)]);
    let b = (settings(), vec![trial(0), trial(2)]);
    let (_, merged) = merge(vec![a.clone(), b.clone()]).unwrap();
    assert_eq!(
        merged.iter().map(|t| t.trial).collect::<Vec<_>>(),
        [0, 1, 2]
    );
    assert!(
        merge(vec![a.clone(), a.clone()]).is_err(),
        "a repeated trial"
    );
    let mut other = settings();
    other.base_seed = 7;
    assert!(
        merge(vec![a, (other, vec![trial(3)])]).is_err(),
        "different settings"
    );
    assert!(merge(Vec::new()).is_err());
}

#[test]
fn malformed_records_are_reported_with_their_line() {
    let good = records_to_string(&settings(), &[trial(0)]);
    assert!(records_from_str("").is_err());
    assert!(records_from_str(&good.replacen("records v1", "records v9", 1)).is_err());
    let bad_steps = good.replace("4999,1234", "4999,x");
    let e = records_from_str(&bad_steps).unwrap_err();
    assert!(e.contains("line 4"), "{e}");
    let orphan = good.replace("source 0", "source 5");
    assert!(
        records_from_str(&orphan)
            .unwrap_err()
            .contains("before its source line")
    );
    let short_usage = good.replace(" 10 3,", " 10 ");
    assert!(records_from_str(&short_usage).is_err());
    let unknown = good.replace("end 1", "bogus 1 2\nend 1");
    assert!(
        records_from_str(&unknown)
            .unwrap_err()
            .contains("unknown record")
    );
    let cut_at_a_line = good.replace("end 1\n", "");
    assert!(
        records_from_str(&cut_at_a_line)
            .unwrap_err()
            .contains("truncated")
    );
    assert!(records_from_str(&good.replace("end 1", "end 2")).is_err());
    assert!(records_from_str(&format!("{good}source 9 1\n")).is_err());
}
