//! Keepaway state computation on arbitrary positions: the free functions of
//! `keepaway::state` (`state_len`, `is_angle`, `angle_at`, `check_counts`,
//! `state_from_sorted`, `hand_coded_action`), `Keepaway::set_layout` with arbitrary
//! players followed by `positions` / `state_vars` for every keeper and a few simulator
//! cycles, and `KeepawayTiles` (the state's tile coding) on arbitrary state vectors.
//!
//! Invariants:
//! - nothing panics, whatever the counts, lengths and floats; bad input is an `Error`;
//! - `state_from_sorted` accepts exactly 2..=6 keepers, 1..=5 takers, an output of
//!   `state_len` values and finite positions, and then writes distances `≥ 0` and angles
//!   in `[0, 180]`, none NaN, for positions below 1e150 m in magnitude (finite positions
//!   so large that a distance overflows give ∞ or NaN; see docs/hardening.md);
//! - `positions(k)` starts with keeper `k` and lists every player once; `state_vars(k)`
//!   is `state_from_sorted` of those positions;
//! - `hand_coded_action` returns an action below K;
//! - every feature index is below the indexer's table size.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rand_core::SeedableRng;
use td_transfer::Error;
use td_transfer::Xoshiro256PlusPlus;
use td_transfer::keepaway::learn::{KeepawayTiles, framework_tile_widths};
use td_transfer::keepaway::physics::{Body, Player, Vec2};
use td_transfer::keepaway::state::{
    MAX_STATE, angle_at, check_counts, hand_coded_action, is_angle, state_from_sorted, state_len,
};
use td_transfer::keepaway::{
    Keepaway, KeepawayConfig, KeeperPolicy, MAX_KEEPERS, MAX_TAKERS, Step,
};
use td_transfer::tiles::{HashedTiles, TileIndexer};
use td_transfer_fuzz::Input;

fn counts_ok(k: usize, t: usize) -> bool {
    (2..=MAX_KEEPERS).contains(&k) && (1..=MAX_TAKERS).contains(&t)
}

fn vec2(input: &mut Input<'_>) -> Vec2 {
    Vec2::new(input.f64(), input.f64())
}

/// Whether every coordinate is small enough (|x| ≤ 1e150) that no distance or dot
/// product overflows.
fn tame(points: &[Vec2]) -> bool {
    points
        .iter()
        .all(|p| p.x.abs() <= 1e150 && p.y.abs() <= 1e150)
}

/// Distances are `≥ 0` and angles in `[0, 180]`. For positions so large that the
/// arithmetic overflows (`tame` is false) a value may be ∞ or NaN instead.
fn check_state_ranges(k: usize, t: usize, state: &[f64], tame: bool) {
    for (i, &v) in state.iter().enumerate() {
        if !tame && !v.is_finite() {
            continue;
        }
        assert!(!v.is_nan(), "variable {i} is NaN for tame positions");
        if is_angle(k, t, i) {
            assert!((0.0..=180.0).contains(&v), "angle {i} = {v}");
        } else {
            assert!(v >= 0.0, "distance {i} = {v}");
        }
    }
}

fn free_functions(input: &mut Input<'_>) {
    let k = input.count(MAX_KEEPERS + 1);
    let t = input.count(MAX_TAKERS + 1);
    let i = input.count(40);
    // The size helpers take any counts.
    let _ = state_len(k, t);
    let _ = is_angle(k, t, i);
    assert_eq!(check_counts(k, t).is_ok(), counts_ok(k, t));

    let (at, a, b) = (vec2(input), vec2(input), vec2(input));
    let ang = angle_at(at, a, b);
    if tame(&[at, a, b]) {
        assert!((0.0..=180.0).contains(&ang), "angle_at = {ang}");
    }

    let nk = input.length_near(k.min(8), 8);
    let nt = input.length_near(t.min(8), 8);
    let keepers: Vec<Vec2> = (0..nk).map(|_| vec2(input)).collect();
    let takers: Vec<Vec2> = (0..nt).map(|_| vec2(input)).collect();
    let right = if counts_ok(nk, nt) {
        state_len(nk, nt)
    } else {
        0
    };
    let len = input.length_near(right, MAX_STATE + 2);
    let mut out = vec![-7.0; len];
    let finite = keepers.iter().chain(&takers).all(|p| p.is_finite());
    match state_from_sorted(&keepers, &takers, &mut out) {
        Ok(()) => {
            assert!(counts_ok(nk, nt) && len == right && finite);
            let all: Vec<Vec2> = keepers.iter().chain(&takers).copied().collect();
            check_state_ranges(nk, nt, &out, tame(&all));
            // The hand-coded policy on the state it came from.
            let action = hand_coded_action(nk, nt, &out).expect("hand-coded action");
            assert!(action < nk);
        }
        Err(Error::InvalidParameter { .. }) => assert!(!counts_ok(nk, nt)),
        Err(Error::LengthMismatch { .. }) => assert!(counts_ok(nk, nt) && len != right),
        Err(Error::NonFinite { .. }) => assert!(!finite),
        Err(e) => panic!("state_from_sorted: {e:?}"),
    }

    // The hand-coded policy on arbitrary state vectors.
    let sl = input.length_near(
        if counts_ok(k, t) { state_len(k, t) } else { 0 },
        MAX_STATE + 2,
    );
    let state: Vec<f64> = (0..sl).map(|_| input.f64()).collect();
    if let Ok(action) = hand_coded_action(k, t, &state) {
        assert!(counts_ok(k, t) && action < k);
    }

    // Tile widths and the tile coding of a state vector.
    let wl = input.length_near(
        if counts_ok(k, t) { state_len(k, t) } else { 0 },
        MAX_STATE + 2,
    );
    let mut widths = vec![0.0; wl];
    if framework_tile_widths(k, t, &mut widths).is_ok() {
        assert!(widths.iter().all(|w| w.is_finite() && *w > 0.0));
    }
    let tiles = if input.bool() {
        let widths: Vec<f64> = (0..wl).map(|_| input.f64()).collect();
        KeepawayTiles::with_widths(k, t, &widths)
    } else {
        KeepawayTiles::new(k, t)
    };
    let Ok(tiles) = tiles else {
        return;
    };
    assert!(counts_ok(k, t));
    let _ = tiles.q_meta(input.param_u32(32));
    let Ok(mut h) = HashedTiles::new(1 + input.below(20) as u32) else {
        unreachable!()
    };
    let n = state_len(k, t);
    let state: Vec<f64> = (0..input.length_near(n, MAX_STATE + 2))
        .map(|_| input.f64())
        .collect();
    let right = k * tiles.tiles_per_action();
    let mut features = vec![u32::MAX; input.length_near(right, right + 2)];
    match tiles.features(&mut h, &state, &mut features) {
        Ok(()) => assert!(features.iter().all(|&f| (f as usize) < h.table_size())),
        // Checked before anything is written: lengths and a non-finite state.
        Err(Error::LengthMismatch { .. }) => assert!(features.iter().all(|&f| f == u32::MAX)),
        Err(Error::NonFinite { .. }) if state.iter().any(|x| !x.is_finite()) => {
            assert!(features.iter().all(|&f| f == u32::MAX))
        }
        // A finite state over a tiny width scales to ∞ (NonFinite) or past 2^53; the
        // tile coder finds that variable by variable, after writing the earlier ones.
        Err(Error::NonFinite { .. }) | Err(Error::CoordinateOutOfRange) => {}
        Err(e) => panic!("features: {e:?}"),
    }
}

fn player(input: &mut Input<'_>) -> Player {
    Player {
        body: Body {
            pos: vec2(input),
            vel: if input.bool() {
                vec2(input)
            } else {
                Vec2::default()
            },
            accel: Vec2::default(),
        },
        angle: input.f64(),
    }
}

fn simulator(input: &mut Input<'_>) {
    let k = 2 + input.below(MAX_KEEPERS - 1);
    let t = 1 + input.below(MAX_TAKERS);
    let policy = match input.u8() % 4 {
        0 => KeeperPolicy::Learning,
        1 => KeeperPolicy::Random,
        2 => KeeperPolicy::AlwaysHold,
        _ => KeeperPolicy::HandCoded,
    };
    let mut config = KeepawayConfig::new(k, t).with_policy(policy);
    if input.bool() {
        config = config.with_region(input.f64());
    }
    let Ok(mut sim) = Keepaway::new(config) else {
        return;
    };
    let nk = input.length_near(k, MAX_KEEPERS + 1);
    let nt = input.length_near(t, MAX_TAKERS + 1);
    let keepers: Vec<Player> = (0..nk).map(|_| player(input)).collect();
    let takers: Vec<Player> = (0..nt).map(|_| player(input)).collect();
    let ball = Body {
        pos: vec2(input),
        vel: vec2(input),
        accel: Vec2::default(),
    };
    if sim.set_layout(&keepers, &takers, ball).is_err() {
        return;
    }
    assert_eq!((nk, nt), (k, t));
    let n = state_len(k, t);
    for keeper in 0..k + 1 {
        let mut pos = [0.0; 2 * (MAX_KEEPERS + MAX_TAKERS)];
        let mut state = [0.0; MAX_STATE];
        let pr = sim.positions(keeper, &mut pos[..2 * (k + t)]);
        let sr = sim.state_vars(keeper, &mut state[..n]);
        if keeper == k {
            assert!(pr.is_err() && sr.is_err());
            continue;
        }
        pr.expect("positions");
        sr.expect("state_vars");
        let me = keepers[keeper].body.pos;
        assert_eq!(
            (pos[0].to_bits(), pos[1].to_bits()),
            (me.x.to_bits(), me.y.to_bits())
        );
        let at = |i: usize| Vec2::new(pos[2 * i], pos[2 * i + 1]);
        let sorted_k: Vec<Vec2> = (0..k).map(at).collect();
        let sorted_t: Vec<Vec2> = (k..k + t).map(at).collect();
        // Every player appears once.
        for p in keepers.iter().map(|p| p.body.pos) {
            assert!(
                sorted_k
                    .iter()
                    .any(|q| q.x.to_bits() == p.x.to_bits() && q.y.to_bits() == p.y.to_bits())
            );
        }
        let mut again = [0.0; MAX_STATE];
        state_from_sorted(&sorted_k, &sorted_t, &mut again[..n]).expect("state of positions");
        for (a, b) in state[..n].iter().zip(&again[..n]) {
            assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
        }
        let all: Vec<Vec2> = keepers.iter().chain(&takers).map(|p| p.body.pos).collect();
        check_state_ranges(k, t, &state[..n], tame(&all));
    }
    // A few cycles from this layout: the simulator must not panic on extreme layouts.
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(u64::from(input.u8()));
    for _ in 0..input.below(40) {
        match sim.step(&mut rng) {
            Ok(Step::Decision { keeper, .. }) => {
                let action = input.below(k + 1);
                match sim.decide(keeper, action) {
                    Ok(()) => assert!(action < k),
                    Err(_) => {
                        if action >= k || sim.decide(keeper, 0).is_err() {
                            return;
                        }
                    }
                }
            }
            Ok(Step::Cycle) => {}
            Ok(Step::Ended(_)) | Err(_) => return,
        }
    }
}

fuzz_target!(|data: &[u8]| {
    let mut input = Input::new(data);
    if input.bool() {
        free_functions(&mut input);
    } else {
        simulator(&mut input);
    }
});
