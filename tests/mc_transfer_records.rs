//! Record files of the Mountain Car transfer experiment: round trip, shard merge,
//! malformed input and floats that JSON cannot spell.

use td_transfer_lab::formats::RecordsError;
use td_transfer_lab::mountain_car::experiment::{AgentRun, TrialResult, Usage};
use td_transfer_lab::mountain_car::records::{
    Part, RecordSettings, merge, part_from_str, records_from_str, records_to_string,
    shard_records_to_string,
};
use td_transfer_lab::trials::Shard;

fn settings() -> RecordSettings {
    RecordSettings::paper(3, 2, 42, false)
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

/// The file of shard `index`/`count` of a `total`-trial run, read back.
fn shard(index: usize, count: usize, total: usize, s: RecordSettings) -> Part {
    let sh = Shard::new(index, count).unwrap();
    let trials: Vec<TrialResult> = sh.trials(total).map(trial).collect();
    part_from_str(&shard_records_to_string(&s, sh, total, &trials)).unwrap()
}

#[test]
fn shards_merge_in_trial_order_and_conflicts_are_refused() {
    let a = shard(1, 2, 3, settings());
    let b = shard(0, 2, 3, settings());
    assert_eq!(b.shard, Some((Shard::new(0, 2).unwrap(), 3)));
    let (s, merged) = merge(vec![a.clone(), b.clone()]).unwrap();
    assert_eq!(s, settings());
    assert_eq!(
        merged.iter().map(|t| t.trial).collect::<Vec<_>>(),
        [0, 1, 2]
    );
    assert!(
        matches!(
            merge(vec![a.clone(), a.clone()]),
            Err(RecordsError::Shards(_))
        ),
        "a repeated shard"
    );
    let mut other = settings();
    other.base_seed = 7;
    assert!(
        matches!(
            merge(vec![a, shard(0, 2, 3, other)]),
            Err(RecordsError::Shards(_))
        ),
        "different settings"
    );
    assert!(matches!(merge(Vec::new()), Err(RecordsError::Shards(_))));
}

#[test]
fn malformed_records_are_reported_with_their_line() {
    let good = records_to_string(&settings(), &[trial(0)]);
    let err = |t: &str| records_from_str(t).unwrap_err().to_string();
    assert!(matches!(records_from_str(""), Err(RecordsError::Empty)));
    assert!(
        err("# td-transfer mc_transfer records v1\nsettings 3 2 42 0\n").contains("line 1: not a")
    );
    assert!(matches!(
        records_from_str(&good.replacen("\"version\":2", "\"version\":9", 1)),
        Err(RecordsError::Version { found: 9, .. })
    ));
    let e = err(&good.replace("4999,1234", "4999,\"x\""));
    assert!(e.starts_with("line 3: "), "{e}");
    let orphan = good.replace(
        "\"kind\":\"source\",\"trial\":0",
        "\"kind\":\"source\",\"trial\":5",
    );
    let e = err(&orphan);
    assert!(
        e.starts_with("line 3: agent line for trial 0 before its source line"),
        "{e}"
    );
    let short_usage = good.replace("\"chosen\":[3,", "\"chosen\":[");
    assert!(err(&short_usage).starts_with("line 3: "));
    let unknown = good.replace("\"kind\":\"agent\"", "\"kind\":\"bogus\"");
    assert!(err(&unknown).contains("unknown variant `bogus`"));
    let last = good.trim_end().rfind('\n').unwrap() + 1;
    assert!(err(&good[..last]).contains("truncated"));
    assert!(err(&good[..good.len() - 3]).contains("truncated"));
    assert!(err(&good.replace("\"lines\":2", "\"lines\":3")).contains("truncated"));
    assert!(err(&good.replace("\"lines\":2", "\"lines\":1")).starts_with("line 3: more lines"));
}

#[test]
fn odd_floats_survive_the_file() {
    let mut t = trial(0);
    t.agents[0].usage.state_sum[1] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -5e-324];
    let text = records_to_string(&settings(), std::slice::from_ref(&t));
    assert!(
        text.contains("[\"NaN\",\"inf\",\"-inf\",-5e-324]"),
        "{text}"
    );
    assert!(
        text.contains("[0.30000000000000004,-1.2,0.07,5e-324]"),
        "{text}"
    );
    assert!(text.contains("[-0.1,0.2,0.001,-0.0]"), "{text}");
    let (_, back) = records_from_str(&text).unwrap();
    let got = back[0].agents[0].usage.state_sum;
    let want = t.agents[0].usage.state_sum;
    for (g, w) in got.iter().flatten().zip(want.iter().flatten()) {
        assert!(
            g.to_bits() == w.to_bits() || (g.is_nan() && w.is_nan()),
            "{g} vs {w}"
        );
    }
}
