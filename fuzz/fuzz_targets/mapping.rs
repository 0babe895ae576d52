//! Inter-task mapping construction with arbitrary sizes and indices: `IndexStateMapping`,
//! `ClampedStateMapping`, `ActionMapping`, `InterTaskMapping`, and the keepaway
//! mappings (`KeepawayMapping::new`, `mapping_count`, `mapping_pool`, `nearest_agents`).
//!
//! Invariants:
//! - nothing panics; invalid sizes and indices are `Error`s;
//! - a mapping that was built reports the sizes it was built with, and every index it
//!   hands out is in range (`sources()` below the target length, `source_action(b)` below
//!   the source's action count for every `b`);
//! - `map_state` copies exactly `target[from[i]]`, rejects wrong lengths without writing,
//!   and a clamped mapping's output stays within its bounds (NaN stays NaN);
//! - `is_injective` agrees with a direct count;
//! - a keepaway pool has `mapping_count` distinct mappings, starts with the
//!   nearest-agents mapping, and each one's action mapping is injective and maps hold to
//!   hold.
#![no_main]

use libfuzzer_sys::fuzz_target;
use td_transfer::Error;
use td_transfer::keepaway::mapping::{
    KeepawayMapping, mapping_count, mapping_pool, nearest_agents,
};
use td_transfer::keepaway::state::state_len;
use td_transfer::keepaway::{MAX_KEEPERS, MAX_TAKERS};
use td_transfer::mapping::{
    ActionMapping, ClampedStateMapping, IndexStateMapping, InterTaskMapping, StateMapping,
};
use td_transfer::qfunction::MAX_INPUTS;
use td_transfer::sarsa::MAX_ACTIONS;
use td_transfer::transfer::MAX_MAPPINGS;
use td_transfer_fuzz::Input;

fn check_map_state<S: StateMapping>(
    input: &mut Input<'_>,
    m: &S,
    expect: &dyn Fn(&[f64]) -> Vec<f64>,
) {
    let (t, s) = (m.target_len(), m.source_len());
    let tl = input.length_near(t, 2 * MAX_INPUTS);
    let sl = input.length_near(s, 2 * MAX_INPUTS);
    let target: Vec<f64> = (0..tl).map(|_| input.f64()).collect();
    let mut source = vec![f64::from_bits(0x7FF8_0000_0000_1234); sl];
    match m.map_state(&target, &mut source) {
        Ok(()) => {
            assert_eq!((tl, sl), (t, s));
            let want = expect(&target);
            assert_eq!(want.len(), s);
            for (a, b) in source.iter().zip(&want) {
                assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
            }
        }
        Err(Error::LengthMismatch { .. }) => {
            assert!((tl, sl) != (t, s));
            assert!(source.iter().all(|x| x.to_bits() == 0x7FF8_0000_0000_1234));
        }
        Err(e) => panic!("map_state: unexpected {e:?}"),
    }
}

fn index_mappings(input: &mut Input<'_>) {
    let target_len = input.count(MAX_INPUTS + 2);
    let n = input.count(MAX_INPUTS + 2).min(4 * MAX_INPUTS);
    let from: Vec<usize> = (0..n).map(|_| input.count(MAX_INPUTS + 2)).collect();
    let m = IndexStateMapping::new(target_len, &from);
    let valid = !from.is_empty()
        && from.len() <= MAX_INPUTS
        && (1..=MAX_INPUTS).contains(&target_len)
        && from.iter().all(|&i| i < target_len);
    let Ok(m) = m else {
        assert!(!valid, "valid mapping rejected: {target_len} {from:?}");
        return;
    };
    assert!(valid, "invalid mapping accepted: {target_len} {from:?}");
    assert_eq!(m.target_len(), target_len);
    assert_eq!(m.source_len(), from.len());
    assert!(m.sources().eq(from.iter().copied()));
    let from2 = from.clone();
    check_map_state(input, &m, &move |t: &[f64]| {
        from2.iter().map(|&i| t[i]).collect()
    });

    // Clamped.
    let bl = input.length_near(from.len(), MAX_INPUTS + 1);
    let low: Vec<f64> = (0..bl).map(|_| input.f64()).collect();
    let hl = input.length_near(from.len(), MAX_INPUTS + 1);
    let high: Vec<f64> = (0..hl).map(|_| input.f64()).collect();
    match ClampedStateMapping::new(m, &low, &high) {
        Ok(c) => {
            assert_eq!((bl, hl), (from.len(), from.len()));
            assert!(low.iter().zip(&high).all(|(l, h)| l <= h));
            assert_eq!(c.target_len(), m.target_len());
            assert_eq!(c.source_len(), m.source_len());
            let (from3, lo, hi) = (from.clone(), low.clone(), high.clone());
            check_map_state(input, &c, &move |t: &[f64]| {
                from3
                    .iter()
                    .zip(lo.iter().zip(&hi))
                    .map(|(&i, (l, h))| t[i].clamp(*l, *h))
                    .collect()
            });
        }
        Err(_) => assert!(
            (bl, hl) != (from.len(), from.len())
                || low
                    .iter()
                    .zip(&high)
                    .any(|(l, h)| l.is_nan() || h.is_nan() || l > h)
        ),
    }
}

fn action_mappings(input: &mut Input<'_>) {
    let target_actions = input.count(MAX_ACTIONS + 1);
    let source_actions = input.count(MAX_ACTIONS + 1);
    let len = input.length_near(target_actions.min(4 * MAX_ACTIONS), 4 * MAX_ACTIONS);
    let to: Vec<Option<usize>> = (0..len)
        .map(|_| {
            if input.u8() < 40 {
                None
            } else {
                Some(input.count(MAX_ACTIONS + 1))
            }
        })
        .collect();
    let valid = (1..=MAX_ACTIONS).contains(&target_actions)
        && (1..=MAX_ACTIONS).contains(&source_actions)
        && to.len() == target_actions
        && to.iter().flatten().all(|&a| a < source_actions);
    let Ok(m) = ActionMapping::new(target_actions, source_actions, &to) else {
        assert!(!valid, "valid action mapping rejected");
        return;
    };
    assert!(valid, "invalid action mapping accepted");
    assert_eq!(m.target_actions(), target_actions);
    assert_eq!(m.source_actions(), source_actions);
    for b in 0..MAX_ACTIONS + 4 {
        let a = m.source_action(b);
        assert_eq!(a, to.get(b).copied().flatten());
        if let Some(a) = a {
            assert!(a < source_actions);
        }
    }
    let probe = input.count(usize::MAX);
    if probe >= target_actions {
        assert_eq!(m.source_action(probe), None);
    }
    let mut seen = [0u32; MAX_ACTIONS];
    to.iter().flatten().for_each(|&a| seen[a] += 1);
    assert_eq!(m.is_injective(), seen.iter().all(|&c| c <= 1));

    // A whole inter-task mapping from an identity state mapping.
    if let Ok(s) = IndexStateMapping::new(1, &[0]) {
        let itm = InterTaskMapping::new(s, m);
        assert_eq!(itm.action, m);
        assert_eq!(itm.state, s);
    }
}

fn keepaway_mappings(input: &mut Input<'_>) {
    let pick = |input: &mut Input<'_>, max: usize| input.count(max + 1);
    let target = (pick(input, MAX_KEEPERS), pick(input, MAX_TAKERS));
    let source = (pick(input, MAX_KEEPERS), pick(input, MAX_TAKERS));
    let counts_ok =
        |(k, t): (usize, usize)| (2..=MAX_KEEPERS).contains(&k) && (1..=MAX_TAKERS).contains(&t);
    let pair_ok =
        counts_ok(target) && counts_ok(source) && source.0 <= target.0 && source.1 <= target.1;

    let count = mapping_count(target, source);
    assert_eq!(
        count.is_ok(),
        pair_ok,
        "mapping_count({target:?}, {source:?}) = {count:?}"
    );
    let na = nearest_agents(target, source);
    assert_eq!(na.is_ok(), pair_ok);

    // An explicit mapping with arbitrary ranks.
    let nm = input.length_near(source.0.saturating_sub(1).min(8), 8);
    let mates: Vec<usize> = (0..nm).map(|_| input.count(MAX_KEEPERS + 1)).collect();
    let nt = input.length_near(source.1.min(8), 8);
    let takers: Vec<usize> = (0..nt).map(|_| input.count(MAX_TAKERS + 1)).collect();
    let increasing = |v: &[usize], lo: usize, hi: usize| {
        v.iter().all(|&r| r >= lo && r < hi) && v.windows(2).all(|w| w[0] < w[1])
    };
    let explicit = KeepawayMapping::new(target, source, &mates, &takers);
    let explicit_ok = pair_ok
        && mates.len() == source.0 - 1
        && takers.len() == source.1
        && increasing(&mates, 1, target.0)
        && increasing(&takers, 0, target.1);
    assert_eq!(
        explicit.is_ok(),
        explicit_ok,
        "{target:?} {source:?} {mates:?} {takers:?}"
    );
    if let Ok(m) = explicit {
        assert!(m.teammates().eq(mates.iter().copied()));
        assert!(m.takers().eq(takers.iter().copied()));
        assert_eq!(m.target_len(), 2 * (target.0 + target.1));
        assert_eq!(m.source_len(), state_len(source.0, source.1));
        let a = m
            .action_mapping()
            .expect("action mapping of a valid keepaway mapping");
        assert!(a.is_injective());
        assert_eq!(a.source_action(0), Some(0));
        for (j, &r) in mates.iter().enumerate() {
            assert_eq!(a.source_action(r), Some(j + 1));
        }
        // Positions of the target task, arbitrary floats: state or a typed error.
        let tl = input.length_near(m.target_len(), 2 * m.target_len() + 2);
        let pos: Vec<f64> = (0..tl).map(|_| input.f64()).collect();
        let mut out = vec![0.0; input.length_near(m.source_len(), 40)];
        match m.map_state(&pos, &mut out) {
            // Only the kept players are read, so a NaN elsewhere is fine.
            Ok(()) => {}
            Err(Error::NonFinite { .. }) => assert!(pos.iter().any(|x| !x.is_finite())),
            Err(Error::LengthMismatch { .. }) => {
                assert!(tl != m.target_len() || out.len() != m.source_len())
            }
            Err(e) => panic!("keepaway map_state: {e:?}"),
        }
    }

    if let Ok(count) = count {
        let pool = mapping_pool(target, source);
        if count > MAX_MAPPINGS {
            assert_eq!(pool.unwrap_err(), Error::TableFull);
            return;
        }
        let pool = pool.expect("pool of a valid pair");
        assert_eq!(pool.len(), count);
        assert_eq!(pool[0], na.expect("nearest agents of a valid pair"));
        for (i, m) in pool.iter().enumerate() {
            assert!(m.action.is_injective());
            assert_eq!(m.action.source_action(0), Some(0));
            assert_eq!(m.action.target_actions(), target.0);
            assert_eq!(m.action.source_actions(), source.0);
            assert_eq!(m.state.source_len(), state_len(source.0, source.1));
            assert!(pool[..i].iter().all(|o| o != m), "duplicate mapping");
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let mut input = Input::new(data);
    match input.u8() % 3 {
        0 => index_mappings(&mut input),
        1 => action_mappings(&mut input),
        _ => keepaway_mappings(&mut input),
    }
});
