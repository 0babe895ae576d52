//! The merge of sharded runs refuses every set of record files that is not each shard
//! `0/N` … `N-1/N` of one run exactly once, with a typed error naming the shard (issue
//! 14: a failed Slurm array task is resubmitted alone, and a merge must not quietly
//! analyse fewer trials or count one twice).

use td_transfer_lab::formats::RecordsError;
use td_transfer_lab::mountain_car::experiment::{AgentRun, TrialResult, Usage};
use td_transfer_lab::mountain_car::records::{
    Part, RecordSettings, merge, part_from_str, records_from_str, records_to_string,
    shard_records_to_string,
};
use td_transfer_lab::trials::{Shard, ShardPart, ShardSetError, check_shard_set};

fn shard(i: usize, n: usize) -> Shard {
    Shard::new(i, n).unwrap()
}

/// What a merge sees of shard `i`/`n` of a `total`-trial run holding its own trials.
fn summary(i: usize, n: usize, total: usize) -> ShardPart {
    ShardPart {
        shard: shard(i, n),
        total,
        settings: vec![("seed", "1".into()), ("episodes", "20".into())],
        trials: shard(i, n).trials(total).collect(),
    }
}

#[test]
fn shards_hold_every_nth_trial_and_read_back_from_their_spelling() {
    assert_eq!(shard(1, 3).trials(8).collect::<Vec<_>>(), [1, 4, 7]);
    assert_eq!(shard(4, 5).trials(3).count(), 0);
    assert_eq!(Shard::WHOLE.trials(3).collect::<Vec<_>>(), [0, 1, 2]);
    assert_eq!(serde_json::to_string(&shard(2, 7)).unwrap(), "\"2/7\"");
    assert_eq!(
        serde_json::from_str::<Shard>("\"2/7\"").unwrap(),
        shard(2, 7)
    );
    let e = serde_json::from_str::<Shard>("\"7/7\"").unwrap_err();
    assert!(e.to_string().contains("needs 0 <= I < N"), "{e}");
}

#[test]
fn a_complete_set_in_any_order_passes() {
    let parts = [summary(2, 3, 8), summary(0, 3, 8), summary(1, 3, 8)];
    assert_eq!(check_shard_set(&parts), Ok(()));
    assert_eq!(check_shard_set(&[summary(0, 1, 4)]), Ok(()));
    // More shards than trials: the spare shards hold none and are still needed.
    let spare: Vec<_> = (0..4).map(|i| summary(i, 4, 2)).collect();
    assert_eq!(check_shard_set(&spare), Ok(()));
    assert!(matches!(
        check_shard_set(&spare[..3]),
        Err(ShardSetError::Incomplete { missing, .. }) if missing == [3]
    ));
}

#[test]
fn missing_and_repeated_shards_are_named() {
    let e = check_shard_set(&[summary(0, 4, 8), summary(3, 4, 8)]).unwrap_err();
    assert_eq!(
        e,
        ShardSetError::Incomplete {
            count: 4,
            missing: vec![1, 2],
            repeated: vec![]
        }
    );
    assert_eq!(
        e.to_string(),
        "incomplete set of 4 shards: missing 1/4, 2/4 (rerun each with --shard I/4 and \
         the other flags unchanged)"
    );
    let e = check_shard_set(&[summary(0, 3, 8), summary(2, 3, 8), summary(0, 3, 8)]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "incomplete set of 3 shards: missing 1/3 (rerun --shard 1/3 with the other flags \
         unchanged); given more than once: 0/3"
    );
    let e = check_shard_set(&[summary(1, 2, 4), summary(0, 2, 4), summary(1, 2, 4)]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "incomplete set of 2 shards: given more than once: 1/2"
    );
    assert_eq!(check_shard_set(&[]), Err(ShardSetError::Empty));
}

#[test]
fn shards_of_other_splits_or_settings_are_refused() {
    let e = check_shard_set(&[summary(0, 2, 4), summary(1, 2, 4), summary(1, 3, 4)]).unwrap_err();
    assert_eq!(
        e,
        ShardSetError::Counts {
            first: shard(0, 2),
            file: 2,
            other: shard(1, 3)
        }
    );
    assert!(e.to_string().contains("record file 3 is shard 1/3"), "{e}");
    let mut seeded = summary(1, 2, 4);
    seeded.settings[0].1 = "9".into();
    let e = check_shard_set(&[summary(0, 2, 4), seeded]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "record file 2 (shard 1/2) has seed = 9 but record file 1 has seed = 1: the shards \
         come from different runs"
    );
    let e = check_shard_set(&[summary(0, 2, 4), summary(1, 2, 6)]).unwrap_err();
    assert!(
        matches!(e, ShardSetError::Settings { field: "trials", ref first, ref found, .. }
            if first == "4" && found == "6"),
        "{e:?}"
    );
}

#[test]
fn a_file_with_trials_not_its_shards_is_refused() {
    let mut odd = summary(1, 2, 6);
    odd.trials = vec![1, 2, 5, 5];
    let e = check_shard_set(&[summary(0, 2, 6), odd]).unwrap_err();
    assert_eq!(
        e,
        ShardSetError::Trials {
            shard: shard(1, 2),
            missing: vec![3],
            unexpected: vec![2, 5]
        }
    );
    assert_eq!(
        e.to_string(),
        "the record file of shard 1/2 lacks trials 3 and holds trials 2, 5 that are not \
         its own or appear twice"
    );
    let mut beyond = summary(0, 1, 2);
    beyond.trials.push(2);
    assert!(matches!(
        check_shard_set(&[beyond]),
        Err(ShardSetError::Trials { unexpected, .. }) if unexpected == [2]
    ));
}

fn settings(base_seed: u64) -> RecordSettings {
    RecordSettings::paper(3, 2, base_seed, false)
}

fn trial(i: usize) -> TrialResult {
    TrialResult {
        trial: i,
        source_steps: vec![400, 106 + i as u32],
        agents: vec![AgentRun {
            agent: "no-transfer".into(),
            trial: i,
            seed: 42 + i as u64,
            steps: vec![4999, 1234],
            usage: Usage::empty(),
        }],
    }
}

/// Shard `i`/`n` of a 5-trial Mountain Car run, written and read back.
fn mc_shard(i: usize, n: usize, base_seed: u64) -> Part {
    let trials: Vec<TrialResult> = shard(i, n).trials(5).map(trial).collect();
    let text = shard_records_to_string(&settings(base_seed), shard(i, n), 5, &trials);
    part_from_str(&text).unwrap()
}

fn merge_error(parts: Vec<Part>) -> ShardSetError {
    match merge(parts) {
        Err(RecordsError::Shards(e)) => e,
        other => panic!("not a shard set error: {other:?}"),
    }
}

#[test]
fn mountain_car_shard_files_merge_only_as_a_complete_set() {
    let all: Vec<TrialResult> = (0..5).map(trial).collect();
    let parts: Vec<Part> = [2, 0, 1].iter().map(|&i| mc_shard(i, 3, 1)).collect();
    assert_eq!(merge(parts.clone()).unwrap(), (settings(1), all.clone()));
    let e = merge_error(vec![parts[0].clone(), parts[1].clone()]);
    assert_eq!(
        e,
        ShardSetError::Incomplete {
            count: 3,
            missing: vec![1],
            repeated: vec![]
        }
    );
    let e = merge_error(vec![parts[0].clone(), parts[1].clone(), parts[1].clone()]);
    assert!(e.to_string().contains("given more than once: 0/3"), "{e}");
    let e = merge_error(vec![parts[0].clone(), parts[1].clone(), mc_shard(1, 3, 2)]);
    assert!(
        e.to_string()
            .starts_with("record file 3 (shard 1/3) has base_seed = 2"),
        "{e}"
    );
    let whole = part_from_str(&records_to_string(&settings(1), &all)).unwrap();
    assert_eq!(whole.shard, None);
    assert_eq!(merge(vec![whole.clone()]).unwrap(), (settings(1), all));
    let e = merge_error(vec![parts[1].clone(), whole]);
    assert!(matches!(e, ShardSetError::Counts { other, .. } if other == Shard::WHOLE));
    // A shard file's trial cut away.
    let mut short = mc_shard(1, 3, 1);
    short.trials.pop();
    let e = merge_error(vec![parts[0].clone(), parts[1].clone(), short]);
    assert_eq!(e.to_string(), "the record file of shard 1/3 lacks trials 4");
}

#[test]
fn only_shard_files_carry_the_shard_fields() {
    let trials = [trial(1)];
    let whole = records_to_string(&settings(1), &trials);
    let head = whole.lines().next().unwrap();
    assert!(
        !head.contains("shard") && !head.contains("trials"),
        "{head}"
    );
    let text = shard_records_to_string(&settings(1), shard(1, 3), 5, &trials);
    let head = text.lines().next().unwrap();
    assert!(
        head.ends_with(",\"clamp_source_states\":false,\"trials\":5,\"shard\":\"1/3\"}"),
        "{head}"
    );
    // The shard fields change nothing else in the file, and a plain reader drops them.
    assert_eq!(
        text.split_once('\n').unwrap().1,
        whole.split_once('\n').unwrap().1
    );
    assert_eq!(
        records_from_str(&text).unwrap(),
        (settings(1), trials.to_vec())
    );
    for broken in [
        text.replace(",\"trials\":5", ""),
        text.replace(",\"shard\":\"1/3\"", ""),
    ] {
        let e = part_from_str(&broken).unwrap_err().to_string();
        assert_eq!(
            e,
            "line 1: a header needs both `shard` and `trials`, or neither"
        );
    }
    let e = part_from_str(&text.replace("\"1/3\"", "\"3/3\"")).unwrap_err();
    assert!(e.to_string().contains("'3/3' needs 0 <= I < N"), "{e}");
}
