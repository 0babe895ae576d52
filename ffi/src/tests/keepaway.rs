//! The keepaway functions: bad input from C, and an episode through C that is the
//! core's, bit for bit.

use super::*;
use crate::keepaway::*;
use rand_core::SeedableRng;
use tdt_core::keepaway::learn::{KeepawayTiles, sarsa_config};
use tdt_core::keepaway::mapping::{KeepawayMapping, mapping_pool};
use tdt_core::keepaway::{EpisodeEnd, Keepaway, KeepawayConfig, Step};
use tdt_core::mapping::InterTaskMapping;
use tdt_core::tiles::HashedTiles;
use tdt_core::transfer::{Criterion, FrozenQ, Transfer, TransferMethod};
use tdt_core::{Observation, SarsaLambda, Xoshiro256PlusPlus};

pub(super) fn ok(s: tdt_status) {
    assert_eq!(s, tdt_status::Ok, "{}", last_error());
}

pub(super) fn sim(k: u32, t: u32, seed: u64) -> *mut tdt_keepaway {
    let mut p = ptr::null_mut();
    // Safety: a valid out-parameter.
    ok(unsafe { tdt_keepaway_new(k, t, 25.0, TDT_KEEPAWAY_POLICY_LEARNING, seed, &mut p) });
    p
}

pub(super) fn keeper_agent(k: u32, t: u32, bits: u32, seed: u64) -> *mut tdt_agent {
    let mut c = core::mem::MaybeUninit::<tdt_sarsa_config>::uninit();
    // Safety: a valid out-parameter.
    ok(unsafe { tdt_keepaway_sarsa_config(k, t, c.as_mut_ptr()) });
    // Safety: written on success.
    let mut c = unsafe { c.assume_init() };
    c.table_bits = bits;
    c.seed = seed;
    let mut p = ptr::null_mut();
    // Safety: valid pointers.
    ok(unsafe { tdt_agent_new(&c, &mut p) });
    p
}

pub(super) fn weights(agent: *const tdt_agent) -> Vec<u64> {
    let mut n = 0;
    // Safety: live handle, valid out-parameter.
    ok(unsafe { tdt_agent_num_weights(agent, &mut n) });
    let mut w = vec![0.0; n];
    // Safety: live handle, valid array.
    ok(unsafe { tdt_agent_weights(agent, w.as_mut_ptr(), n) });
    w.iter().map(|x| x.to_bits()).collect()
}

/// Steps until the first decision and returns its keeper.
pub(super) fn first_decision(s: *mut tdt_keepaway) -> u32 {
    // Safety: a live handle.
    ok(unsafe { tdt_keepaway_reset(s) });
    loop {
        let mut e = core::mem::MaybeUninit::uninit();
        // Safety: live handle, valid out-parameter.
        ok(unsafe { tdt_keepaway_step(s, e.as_mut_ptr()) });
        // Safety: written on success.
        let e = unsafe { e.assume_init() };
        assert_ne!(e.kind, TDT_KEEPAWAY_ENDED);
        if e.kind == TDT_KEEPAWAY_DECISION {
            return e.keeper;
        }
    }
}

#[test]
fn bad_simulator_input_returns_statuses_and_writes_nothing() {
    let mut p = ptr::null_mut();
    // Safety: NULL out-parameter and invalid arguments are what is tested.
    unsafe {
        assert_eq!(
            tdt_keepaway_new(3, 2, 25.0, 0, 1, ptr::null_mut()),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_keepaway_new(7, 2, 25.0, 0, 1, &mut p),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_keepaway_new(3, 0, 25.0, 0, 1, &mut p),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_keepaway_new(3, 2, f64::NAN, 0, 1, &mut p),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_keepaway_new(3, 2, 25.0, 4, 1, &mut p),
            tdt_status::InvalidParameter
        );
        assert!(p.is_null());
        // Use after a failed create: NULL handles are reported.
        let mut e = core::mem::MaybeUninit::uninit();
        assert_eq!(
            tdt_keepaway_step(p, e.as_mut_ptr()),
            tdt_status::NullPointer
        );
        assert_eq!(tdt_keepaway_reset(p), tdt_status::NullPointer);
        assert_eq!(tdt_keepaway_decide(p, 0, 0), tdt_status::NullPointer);
        tdt_keepaway_free(p);
    }
    let s = sim(3, 2, 7);
    // Safety: a live handle and the arrays of their lengths, or NULLs on purpose.
    unsafe {
        let mut e = tdt_keepaway_event {
            kind: 77,
            keeper: 77,
            has_previous: true,
            since_last: 77,
            end: 77,
        };
        let before = e;
        // Never reset: stepping is an episode-phase error.
        assert_eq!(tdt_keepaway_step(s, &mut e), tdt_status::EpisodeState);
        assert_eq!(e, before);
        assert_eq!(
            tdt_keepaway_step(s, ptr::null_mut()),
            tdt_status::NullPointer
        );
        let keeper = first_decision(s);
        let mut st = [9.0; 13];
        assert_eq!(
            tdt_keepaway_state_vars(s, keeper, st.as_mut_ptr(), 12),
            tdt_status::LengthMismatch
        );
        assert_eq!(
            tdt_keepaway_state_vars(s, 3, st.as_mut_ptr(), 13),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_keepaway_state_vars(s, keeper, ptr::null_mut(), 13),
            tdt_status::NullPointer
        );
        assert_eq!(st, [9.0; 13]);
        // A buffer that really has the wrong length (11 for 10 positions): a 10-value
        // buffer passed as 11 breaks the documented contract, and Miri reports the slice
        // formed from it as undefined behaviour.
        let mut pos = [9.0; 11];
        assert_eq!(
            tdt_keepaway_positions(s, keeper, pos.as_mut_ptr(), 11),
            tdt_status::LengthMismatch
        );
        assert_eq!(pos, [9.0; 11]);
        let mut frame = [9.0; 19];
        assert_eq!(
            tdt_keepaway_frame(s, frame.as_mut_ptr(), 18),
            tdt_status::LengthMismatch
        );
        ok(tdt_keepaway_frame(s, frame.as_mut_ptr(), 19));
        // Unknown action, unknown keeper, a keeper that is not deciding.
        assert_eq!(tdt_keepaway_decide(s, keeper, 3), tdt_status::UnknownAction);
        assert_eq!(
            tdt_keepaway_decide(s, keeper, u32::MAX),
            tdt_status::UnknownAction
        );
        assert_eq!(tdt_keepaway_decide(s, 9, 0), tdt_status::InvalidParameter);
        let other = (keeper + 1) % 3;
        assert_eq!(tdt_keepaway_decide(s, other, 0), tdt_status::EpisodeState);
        ok(tdt_keepaway_decide(s, keeper, 0));
        assert_eq!(tdt_keepaway_decide(s, keeper, 0), tdt_status::EpisodeState);
        let (mut decided, mut cycles) = (false, 55u32);
        assert_eq!(
            tdt_keepaway_cycles_since_decision(s, 3, &mut decided, &mut cycles),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_keepaway_cycles_since_decision(s, 0, ptr::null_mut(), &mut cycles),
            tdt_status::NullPointer
        );
        let (mut sl, mut a, mut pl, mut fl) = (0usize, 0u32, 0usize, 0usize);
        ok(tdt_keepaway_shape(s, &mut sl, &mut a, &mut pl, &mut fl));
        assert_eq!((sl, a, pl, fl), (13, 3, 10, 19));
        assert_eq!(
            tdt_keepaway_shape(s, &mut sl, ptr::null_mut(), &mut pl, &mut fl),
            tdt_status::NullPointer
        );
        let (mut c, mut secs) = (0u32, 0.0);
        ok(tdt_keepaway_time(s, &mut c, &mut secs));
        assert_eq!(secs, f64::from(c) * 0.1);
        tdt_keepaway_free(s);
    }
}

#[test]
fn bad_feature_input_returns_statuses_and_writes_nothing() {
    let state = [1.0; 13];
    let mut out = vec![7u32; 3 * 416];
    // Safety: arrays of the lengths given, or NULLs on purpose.
    unsafe {
        ok(tdt_keepaway_features(
            3,
            2,
            18,
            state.as_ptr(),
            13,
            out.as_mut_ptr(),
            out.len(),
        ));
        let good = out.clone();
        let mut bad = state;
        bad[4] = f64::NAN;
        out.fill(7);
        assert_eq!(
            tdt_keepaway_features(3, 2, 18, bad.as_ptr(), 13, out.as_mut_ptr(), out.len()),
            tdt_status::NonFinite
        );
        bad[4] = f64::INFINITY;
        assert_eq!(
            tdt_keepaway_features(3, 2, 18, bad.as_ptr(), 13, out.as_mut_ptr(), out.len()),
            tdt_status::NonFinite
        );
        assert_eq!(
            tdt_keepaway_features(3, 2, 18, state.as_ptr(), 12, out.as_mut_ptr(), out.len()),
            tdt_status::LengthMismatch
        );
        assert_eq!(
            tdt_keepaway_features(3, 2, 18, state.as_ptr(), 13, out.as_mut_ptr(), 416),
            tdt_status::LengthMismatch
        );
        assert_eq!(
            tdt_keepaway_features(3, 2, 0, state.as_ptr(), 13, out.as_mut_ptr(), out.len()),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_keepaway_features(1, 2, 18, state.as_ptr(), 13, out.as_mut_ptr(), out.len()),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_keepaway_features(3, 2, 18, ptr::null(), 13, out.as_mut_ptr(), out.len()),
            tdt_status::NullPointer
        );
        assert!(out.iter().all(|&x| x == 7));
        // The core's features.
        let mut core = vec![0u32; 3 * 416];
        KeepawayTiles::new(3, 2)
            .unwrap()
            .features(&mut HashedTiles::new(18).unwrap(), &state, &mut core)
            .unwrap();
        assert_eq!(good, core);
        let mut w = [0.0; 13];
        assert_eq!(
            tdt_keepaway_tile_widths(3, 2, w.as_mut_ptr(), 12),
            tdt_status::LengthMismatch
        );
        ok(tdt_keepaway_tile_widths(3, 2, w.as_mut_ptr(), 13));
        assert_eq!(w, KeepawayTiles::new(3, 2).unwrap().widths());
        assert_eq!(
            tdt_keepaway_sarsa_config(3, 2, ptr::null_mut()),
            tdt_status::NullPointer
        );
    }
}

/// A keepaway source of a `k` v `t` task (an untrained agent's snapshot).
fn source(k: u32, t: u32) -> *mut tdt_source {
    let a = keeper_agent(k, t, 12, 1);
    let n = (4 * k + 2 * t - 3) as usize;
    let mut w = vec![0.0; n];
    let mut len = 0;
    // Safety: live handles and arrays of their lengths.
    unsafe {
        ok(tdt_keepaway_tile_widths(k, t, w.as_mut_ptr(), n));
        ok(tdt_agent_snapshot_len(
            a,
            TDT_LAYOUT_PER_VARIABLE,
            32,
            w.as_ptr(),
            n,
            &mut len,
        ));
        let mut bytes = vec![0u8; len];
        ok(tdt_agent_save(
            a,
            TDT_LAYOUT_PER_VARIABLE,
            32,
            w.as_ptr(),
            n,
            bytes.as_mut_ptr(),
            len,
            &mut len,
        ));
        tdt_agent_free(a);
        let mut s = ptr::null_mut();
        ok(tdt_source_from_bytes(bytes.as_ptr(), len, &mut s));
        s
    }
}

#[test]
fn bad_transfer_input_returns_statuses_and_writes_nothing() {
    let src = source(3, 2);
    let mut tr = ptr::null_mut();
    // Safety: live handles and arrays of their lengths, or NULLs on purpose.
    unsafe {
        let m = TDT_METHOD_VALUE_ADDITION_MEAN;
        assert_eq!(
            tdt_keepaway_transfer_new(ptr::null(), 4, 3, 3, 2, m, 0, &mut tr),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_keepaway_transfer_new(src, 4, 3, 3, 2, m, 0, ptr::null_mut()),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_keepaway_transfer_new(src, 4, 3, 3, 2, 9, 0, &mut tr),
            tdt_status::InvalidParameter
        );
        // A source larger than the target, and a source of another task than named.
        assert_eq!(
            tdt_keepaway_transfer_new(src, 3, 1, 3, 2, m, 0, &mut tr),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_keepaway_transfer_new(src, 4, 3, 2, 1, m, 0, &mut tr),
            tdt_status::InvalidParameter
        );
        assert!(tr.is_null());
        let mut pos = [0.0; 14];
        let mut off = [5.0; 4];
        let mut chosen = 42;
        assert_eq!(
            tdt_keepaway_transfer_offsets(tr, pos.as_ptr(), 14, off.as_mut_ptr(), 4, &mut chosen),
            tdt_status::NullPointer
        );
        ok(tdt_keepaway_transfer_new(src, 4, 3, 3, 2, m, 0, &mut tr));
        tdt_source_free(src);
        let mut n = 0;
        ok(tdt_keepaway_transfer_num_mappings(tr, &mut n));
        assert_eq!(n, 9);
        for (i, x) in pos.iter_mut().enumerate() {
            *x = i as f64 - 6.0;
        }
        assert_eq!(
            tdt_keepaway_transfer_offsets(tr, pos.as_ptr(), 13, off.as_mut_ptr(), 4, &mut chosen),
            tdt_status::LengthMismatch
        );
        assert_eq!(
            tdt_keepaway_transfer_offsets(tr, pos.as_ptr(), 14, off.as_mut_ptr(), 3, &mut chosen),
            tdt_status::LengthMismatch
        );
        // An output that really holds 99 values: `off` (4 values) passed as 99 would break
        // the documented contract, which Miri reports as undefined behaviour.
        let mut long = [5.0; 99];
        assert_eq!(
            tdt_keepaway_transfer_offsets(tr, pos.as_ptr(), 14, long.as_mut_ptr(), 99, &mut chosen),
            tdt_status::LengthMismatch
        );
        assert_eq!(long, [5.0; 99]);
        pos[5] = f64::NAN;
        assert_eq!(
            tdt_keepaway_transfer_offsets(tr, pos.as_ptr(), 14, off.as_mut_ptr(), 4, &mut chosen),
            tdt_status::NonFinite
        );
        pos[5] = f64::NEG_INFINITY;
        assert_eq!(
            tdt_keepaway_transfer_offsets(tr, pos.as_ptr(), 14, off.as_mut_ptr(), 4, &mut chosen),
            tdt_status::NonFinite
        );
        assert_eq!(
            tdt_keepaway_transfer_offsets(tr, ptr::null(), 14, off.as_mut_ptr(), 4, &mut chosen),
            tdt_status::NullPointer
        );
        assert_eq!((off, chosen), ([5.0; 4], 42));
        let mut d = 0;
        ok(tdt_keepaway_transfer_usage_decisions(tr, &mut d));
        assert_eq!(d, 0);
        pos[5] = -1.0;
        ok(tdt_keepaway_transfer_offsets(
            tr,
            pos.as_ptr(),
            14,
            off.as_mut_ptr(),
            4,
            &mut chosen,
        ));
        assert_eq!(
            (off, chosen),
            ([0.0; 4], 0),
            "a zero source ties: the first"
        );
        ok(tdt_keepaway_transfer_usage_decisions(tr, &mut d));
        assert_eq!(d, 1);
        let (mut c, mut share) = (0u64, 0.0);
        ok(tdt_keepaway_transfer_usage_chosen(tr, 0, &mut c));
        ok(tdt_keepaway_transfer_usage_share(tr, 0, &mut share));
        assert_eq!((c, share), (1, 1.0));
        assert_eq!(
            tdt_keepaway_transfer_usage_chosen(tr, 9, &mut c),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_keepaway_transfer_usage_share(tr, 0, ptr::null_mut()),
            tdt_status::NullPointer
        );
        let (mut mates, mut takers) = ([0u32; 2], [0u32; 2]);
        ok(tdt_keepaway_transfer_mapping(
            tr,
            8,
            mates.as_mut_ptr(),
            2,
            takers.as_mut_ptr(),
            2,
        ));
        let core = mapping_pool((4, 3), (3, 2)).unwrap()[8].state;
        assert_eq!(
            mates.map(|x| x as usize).to_vec(),
            core.teammates().collect::<Vec<_>>()
        );
        assert_eq!(
            takers.map(|x| x as usize).to_vec(),
            core.takers().collect::<Vec<_>>()
        );
        assert_eq!(
            tdt_keepaway_transfer_mapping(tr, 8, mates.as_mut_ptr(), 1, takers.as_mut_ptr(), 2),
            tdt_status::LengthMismatch
        );
        assert_eq!(
            tdt_keepaway_transfer_mapping(tr, 9, mates.as_mut_ptr(), 2, takers.as_mut_ptr(), 2),
            tdt_status::InvalidParameter
        );
        tdt_keepaway_transfer_free(tr);
        tdt_keepaway_transfer_free(ptr::null_mut());
        tdt_keepaway_free(ptr::null_mut());
    }
}

pub(super) const BITS: u32 = 16;

pub(super) type CoreAgent = SarsaLambda<Vec<f64>, Vec<u32>, TDT_TRACE_CAPACITY>;

/// A core transfer over the keepaway pool.
pub(super) type CoreTransfer =
    Transfer<FrozenQ<Vec<f64>>, Vec<InterTaskMapping<KeepawayMapping>>, KeepawayMapping>;

/// What one episode did: cycles, end, decisions.
pub(super) type Summary = (u32, u32, u32);

/// One episode through the C functions, in the order of the core's
/// `keepaway::learn::run_episode_with` (state, features, offsets, agent, decide).
///
/// # Safety
/// Live handles of a `k` v `t` task.
pub(super) unsafe fn c_episode(
    s: *mut tdt_keepaway,
    agents: &[*mut tdt_agent],
    transfers: &[*mut tdt_keepaway_transfer],
    k: u32,
    t: u32,
) -> Summary {
    let n = (4 * k + 2 * t - 3) as usize;
    let npos = 2 * (k + t) as usize;
    let nf = k as usize * 32 * n;
    let mut state = vec![0.0; n];
    let mut pos = vec![0.0; npos];
    let mut feats = vec![0u32; nf];
    let mut off = vec![0.0; k as usize];
    let mut in_episode = vec![false; agents.len()];
    let mut decisions = 0;
    // Safety: the caller's promise; every array has the length passed with it.
    unsafe {
        let observe =
            |i: u32, state: &mut [f64], feats: &mut [u32], off: &mut [f64], pos: &mut [f64]| {
                ok(tdt_keepaway_state_vars(s, i, state.as_mut_ptr(), n));
                ok(tdt_keepaway_features(
                    k,
                    t,
                    BITS,
                    state.as_ptr(),
                    n,
                    feats.as_mut_ptr(),
                    nf,
                ));
                if transfers.is_empty() {
                    return ptr::null();
                }
                ok(tdt_keepaway_positions(s, i, pos.as_mut_ptr(), npos));
                ok(tdt_keepaway_transfer_offsets(
                    transfers[i as usize],
                    pos.as_ptr(),
                    npos,
                    off.as_mut_ptr(),
                    off.len(),
                    ptr::null_mut(),
                ));
                off.as_ptr()
            };
        ok(tdt_keepaway_reset(s));
        loop {
            let mut e = core::mem::MaybeUninit::uninit();
            ok(tdt_keepaway_step(s, e.as_mut_ptr()));
            let e: tdt_keepaway_event = e.assume_init();
            match e.kind {
                TDT_KEEPAWAY_CYCLE => {}
                TDT_KEEPAWAY_DECISION => {
                    let i = e.keeper;
                    let o = observe(i, &mut state, &mut feats, &mut off, &mut pos);
                    let a = agents[i as usize];
                    let mut action = 0;
                    if e.has_previous && in_episode[i as usize] {
                        let c = e.since_last;
                        ok(tdt_agent_step(
                            a,
                            f64::from(c) * 0.1,
                            c.max(1),
                            feats.as_ptr(),
                            nf,
                            o,
                            k as usize,
                            &mut action,
                        ));
                    } else {
                        ok(tdt_agent_start_episode(
                            a,
                            feats.as_ptr(),
                            nf,
                            o,
                            k as usize,
                            &mut action,
                        ));
                        in_episode[i as usize] = true;
                    }
                    ok(tdt_keepaway_decide(s, i, action));
                    decisions += 1;
                }
                TDT_KEEPAWAY_ENDED => {
                    for (i, &a) in agents.iter().enumerate() {
                        if !in_episode[i] {
                            continue;
                        }
                        let (mut decided, mut c) = (false, 0u32);
                        ok(tdt_keepaway_cycles_since_decision(
                            s,
                            i as u32,
                            &mut decided,
                            &mut c,
                        ));
                        assert!(decided);
                        if e.end == TDT_KEEPAWAY_END_TIME_LIMIT {
                            let o = observe(i as u32, &mut state, &mut feats, &mut off, &mut pos);
                            ok(tdt_agent_truncate_episode(
                                a,
                                f64::from(c) * 0.1,
                                c.max(1),
                                feats.as_ptr(),
                                nf,
                                o,
                                k as usize,
                            ));
                        } else {
                            ok(tdt_agent_end_episode(a, f64::from(c) * 0.1));
                        }
                    }
                    let (mut cycle, mut secs) = (0, 0.0);
                    ok(tdt_keepaway_time(s, &mut cycle, &mut secs));
                    return (cycle, e.end, decisions);
                }
                other => panic!("unknown event kind {other}"),
            }
        }
    }
}

fn end_code(end: EpisodeEnd) -> u32 {
    match end {
        EpisodeEnd::BallOut => TDT_KEEPAWAY_END_BALL_OUT,
        EpisodeEnd::Taken => TDT_KEEPAWAY_END_TAKEN,
        EpisodeEnd::TimeLimit => TDT_KEEPAWAY_END_TIME_LIMIT,
    }
}

/// The same episode on the core, with the generators the C handles own: the
/// simulator's (seeded `seed`) and one per agent. The core's `run_episode` threads a
/// single generator through the simulator and every keeper, which C handles, each
/// owning its own, cannot reproduce; this loop is `run_episode_with` with that one
/// difference.
#[allow(clippy::too_many_arguments)]
pub(super) fn core_episode(
    sim: &mut Keepaway,
    sim_rng: &mut Xoshiro256PlusPlus,
    agents: &mut [CoreAgent],
    rngs: &mut [Xoshiro256PlusPlus],
    transfers: &mut [CoreTransfer],
    transfer_rng: &mut Xoshiro256PlusPlus,
) -> Summary {
    let cfg = *sim.config();
    let (k, t) = (cfg.keepers, cfg.takers);
    let tiles = KeepawayTiles::new(k, t).unwrap();
    let mut indexer = HashedTiles::new(BITS).unwrap();
    let n = cfg.state_len();
    let mut state = vec![0.0; n];
    let mut pos = vec![0.0; 2 * (k + t)];
    let mut feats = vec![0u32; k * tiles.tiles_per_action()];
    let mut off = vec![0.0; k];
    for a in agents.iter_mut() {
        a.abort_episode();
    }
    sim.reset(sim_rng);
    let mut decisions = 0;
    loop {
        match sim.step(sim_rng).unwrap() {
            Step::Cycle => {}
            Step::Decision { keeper, since_last } => {
                sim.state_vars(keeper, &mut state).unwrap();
                tiles.features(&mut indexer, &state, &mut feats).unwrap();
                let mut obs = Observation::new(&feats);
                if !transfers.is_empty() {
                    sim.positions(keeper, &mut pos).unwrap();
                    transfers[keeper]
                        .offsets(&pos, transfer_rng, &mut off)
                        .unwrap();
                    obs = obs.with_offset(&off);
                }
                let agent = &mut agents[keeper];
                let rng = &mut rngs[keeper];
                let action = match since_last {
                    Some(c) if agent.in_episode() => {
                        agent.step(f64::from(c) * 0.1, c.max(1), obs, rng).unwrap()
                    }
                    _ => agent.start_episode(obs, rng).unwrap(),
                };
                sim.decide(keeper, action).unwrap();
                decisions += 1;
            }
            Step::Ended(end) => {
                for (i, agent) in agents.iter_mut().enumerate() {
                    if !agent.in_episode() {
                        continue;
                    }
                    let c = sim.cycles_since_decision(i).unwrap_or(0);
                    if end == EpisodeEnd::TimeLimit {
                        sim.state_vars(i, &mut state).unwrap();
                        tiles.features(&mut indexer, &state, &mut feats).unwrap();
                        let mut obs = Observation::new(&feats);
                        if !transfers.is_empty() {
                            sim.positions(i, &mut pos).unwrap();
                            transfers[i].offsets(&pos, transfer_rng, &mut off).unwrap();
                            obs = obs.with_offset(&off);
                        }
                        agent
                            .truncate_episode(f64::from(c) * 0.1, c.max(1), obs, &mut rngs[i])
                            .unwrap();
                    } else {
                        agent.end_episode(f64::from(c) * 0.1).unwrap();
                    }
                }
                return (sim.cycle(), end_code(end), decisions);
            }
        }
    }
}

pub(super) fn core_agents(
    k: usize,
    t: usize,
    seeds: &[u64],
) -> (Vec<CoreAgent>, Vec<Xoshiro256PlusPlus>) {
    let size = 1usize << BITS;
    let agents = seeds
        .iter()
        .map(|_| SarsaLambda::new(sarsa_config(k, t), vec![0.0; size], vec![0; size]).unwrap())
        .collect();
    let rngs = seeds
        .iter()
        .map(|&s| Xoshiro256PlusPlus::seed_from_u64(s))
        .collect();
    (agents, rngs)
}

#[test]
fn keepaway_3v2_then_value_addition_on_4v3_through_c_is_the_core_run_bit_for_bit() {
    let (seed, source_episodes, target_episodes) = (11u64, 12, 6);
    // 3v2 through C.
    let s = sim(3, 2, seed);
    let c_agents: Vec<_> = (0..3).map(|i| keeper_agent(3, 2, BITS, 100 + i)).collect();
    let c_runs: Vec<Summary> = (0..source_episodes)
        // Safety: live handles of a 3v2 task.
        .map(|_| unsafe { c_episode(s, &c_agents, &[], 3, 2) })
        .collect();
    // 3v2 on the core.
    let mut core_sim = Keepaway::new(KeepawayConfig::new(3, 2)).unwrap();
    let mut sim_rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let (mut agents, mut rngs) = core_agents(3, 2, &[100, 101, 102]);
    let mut unused = Xoshiro256PlusPlus::seed_from_u64(0);
    let core_runs: Vec<Summary> = (0..source_episodes)
        .map(|_| {
            core_episode(
                &mut core_sim,
                &mut sim_rng,
                &mut agents,
                &mut rngs,
                &mut [],
                &mut unused,
            )
        })
        .collect();
    assert_eq!(c_runs, core_runs);
    assert!(c_runs.iter().map(|r| r.2).sum::<u32>() > 0);
    for (c, r) in c_agents.iter().zip(&agents) {
        let core: Vec<u64> = r
            .q_function()
            .weights()
            .iter()
            .map(|x| x.to_bits())
            .collect();
        assert_eq!(weights(*c), core);
    }
    // Sources through C (snapshots) and on the core (frozen weights).
    let mut widths = [0.0; 13];
    // Safety: an array of its length.
    ok(unsafe { tdt_keepaway_tile_widths(3, 2, widths.as_mut_ptr(), 13) });
    let meta = KeepawayTiles::new(3, 2).unwrap().q_meta(BITS).unwrap();
    let mut c_transfers = Vec::new();
    let mut core_transfers = Vec::new();
    for i in 0..4 {
        let a = c_agents[i % 3];
        let mut len = 0;
        // Safety: live handles and arrays of their lengths.
        let src = unsafe {
            ok(tdt_agent_snapshot_len(
                a,
                TDT_LAYOUT_PER_VARIABLE,
                32,
                widths.as_ptr(),
                13,
                &mut len,
            ));
            let mut bytes = vec![0u8; len];
            ok(tdt_agent_save(
                a,
                TDT_LAYOUT_PER_VARIABLE,
                32,
                widths.as_ptr(),
                13,
                bytes.as_mut_ptr(),
                len,
                &mut len,
            ));
            let mut src = ptr::null_mut();
            ok(tdt_source_from_bytes(bytes.as_ptr(), len, &mut src));
            src
        };
        let mut tr = ptr::null_mut();
        // Safety: a live source and a valid out-parameter.
        ok(unsafe {
            tdt_keepaway_transfer_new(src, 4, 3, 3, 2, TDT_METHOD_VALUE_ADDITION_MEAN, 5, &mut tr)
        });
        // Safety: a live handle, freed once.
        unsafe { tdt_source_free(src) };
        c_transfers.push(tr);
        let frozen = FrozenQ::new(meta, agents[i % 3].q_function().weights().to_vec()).unwrap();
        let pool = mapping_pool((4, 3), (3, 2))
            .unwrap()
            .iter()
            .copied()
            .collect();
        core_transfers.push(
            Transfer::new(
                TransferMethod::ValueAddition(Criterion::MeanQ),
                frozen,
                pool,
            )
            .unwrap(),
        );
    }
    // 4v3 with Value-Addition through C and on the core.
    let s4 = sim(4, 3, seed + 1);
    let c4: Vec<_> = (0..4).map(|i| keeper_agent(4, 3, BITS, 200 + i)).collect();
    let c_runs: Vec<Summary> = (0..target_episodes)
        // Safety: live handles of a 4v3 task.
        .map(|_| unsafe { c_episode(s4, &c4, &c_transfers, 4, 3) })
        .collect();
    let mut core_sim = Keepaway::new(KeepawayConfig::new(4, 3)).unwrap();
    let mut sim_rng = Xoshiro256PlusPlus::seed_from_u64(seed + 1);
    let mut tr_rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let (mut agents4, mut rngs4) = core_agents(4, 3, &[200, 201, 202, 203]);
    let core_runs: Vec<Summary> = (0..target_episodes)
        .map(|_| {
            core_episode(
                &mut core_sim,
                &mut sim_rng,
                &mut agents4,
                &mut rngs4,
                &mut core_transfers,
                &mut tr_rng,
            )
        })
        .collect();
    assert_eq!(c_runs, core_runs);
    for (c, r) in c4.iter().zip(&agents4) {
        let core: Vec<u64> = r
            .q_function()
            .weights()
            .iter()
            .map(|x| x.to_bits())
            .collect();
        assert_eq!(weights(*c), core);
    }
    for (c, r) in c_transfers.iter().zip(&core_transfers) {
        for m in 0..9 {
            let mut chosen = 0;
            // Safety: a live handle and a valid out-parameter.
            ok(unsafe { tdt_keepaway_transfer_usage_chosen(*c, m, &mut chosen) });
            assert_eq!(chosen, r.usage().chosen(m));
        }
    }
    // Safety: live handles, each freed once.
    unsafe {
        for a in c_agents.into_iter().chain(c4) {
            tdt_agent_free(a);
        }
        for tr in c_transfers {
            tdt_keepaway_transfer_free(tr);
        }
        tdt_keepaway_free(s);
        tdt_keepaway_free(s4);
    }
}

#[test]
fn keepaway_transfer_readings_by_name() {
    let src = source(3, 2);
    let mut tr = ptr::null_mut();
    let name = |s: &str| std::ffi::CString::new(s).unwrap();
    let (zero, neg, none, first) = (
        name("zero"),
        name("negative-infinity"),
        name("none"),
        name("first"),
    );
    // Safety: live handles and NUL-terminated strings, or NULLs on purpose.
    unsafe {
        ok(tdt_keepaway_transfer_new(
            src,
            4,
            3,
            3,
            2,
            TDT_METHOD_VALUE_ADDITION_MEAN,
            0,
            &mut tr,
        ));
        tdt_source_free(src);
        let set = |tr, s: &std::ffi::CString, r: &str, t: &std::ffi::CString| {
            let r = name(r);
            tdt_keepaway_transfer_set_reading(tr, s.as_ptr(), r.as_ptr(), t.as_ptr())
        };
        assert_eq!(
            tdt_keepaway_transfer_set_reading(
                ptr::null_mut(),
                zero.as_ptr(),
                none.as_ptr(),
                first.as_ptr()
            ),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_keepaway_transfer_set_reading(tr, zero.as_ptr(), ptr::null(), first.as_ptr()),
            tdt_status::NullPointer
        );
        assert_eq!(set(tr, &zero, "seen", &first), tdt_status::InvalidParameter);
        assert!(
            last_error().contains("none, in-source-bounds, visited"),
            "{}",
            last_error()
        );
        // A version-1 source (an agent saved without a box or visits).
        assert_eq!(
            set(tr, &zero, "visited", &first),
            tdt_status::RecognitionUnavailable
        );
        assert_eq!(
            set(tr, &neg, "in-source-bounds", &first),
            tdt_status::RecognitionUnavailable
        );
        ok(set(tr, &zero, "none", &first));
        let mut pos = [0.0; 14];
        for (i, p) in pos.iter_mut().enumerate() {
            *p = (i as f64 * 1.7) % 9.0 - 4.0;
        }
        let mut off = [0.0; 4];
        let mut chosen = -2;
        ok(tdt_keepaway_transfer_offsets(
            tr,
            pos.as_ptr(),
            14,
            off.as_mut_ptr(),
            4,
            &mut chosen,
        ));
        assert!(
            chosen >= 0,
            "an untrained source's values are 0: the zero start keeps the first"
        );
        tdt_keepaway_transfer_free(tr);
    }
}
