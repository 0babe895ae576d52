//! The keepaway perception through C (issue 16, item 5): the constants and names are the
//! core's, bad input is a typed status with the valid names in the last error, the
//! perception changes only between episodes, and a Server-perception run through C is
//! the core's, bit for bit.

use super::keepaway::{
    BITS, Summary, c_episode, core_agents, core_episode, first_decision, keeper_agent, ok, sim,
    weights,
};
use super::*;
use crate::keepaway::*;
use rand_core::SeedableRng;
use std::ffi::{CStr, CString};
use tdt_core::Xoshiro256PlusPlus;
use tdt_core::keepaway::{Keepaway, KeepawayConfig, Perception};

/// The simulator's perception, read through C.
fn perception_of(s: *const tdt_keepaway) -> u32 {
    let mut p = 77;
    // Safety: a live handle and a valid out-parameter.
    ok(unsafe { tdt_keepaway_perception(s, &mut p) });
    p
}

/// The code C gets for `name`, or the failing status.
fn from_name(name: &CStr) -> Result<u32, tdt_status> {
    let mut p = 77;
    // Safety: a NUL-terminated string and a valid out-parameter.
    match unsafe { tdt_keepaway_perception_from_name(name.as_ptr(), &mut p) } {
        tdt_status::Ok => Ok(p),
        s => {
            assert_eq!(p, 77, "a failed call wrote its out-parameter");
            Err(s)
        }
    }
}

#[test]
fn perception_constants_and_names_are_the_cores() {
    let codes = [TDT_KEEPAWAY_PERCEPTION_FULL, TDT_KEEPAWAY_PERCEPTION_SERVER];
    assert_eq!(Perception::ALL.len(), codes.len());
    for (&p, &code) in Perception::ALL.iter().zip(&codes) {
        let name = CString::new(p.name()).unwrap();
        assert_eq!(from_name(&name), Ok(code), "{}", p.name());
        let back = tdt_keepaway_perception_name(code);
        assert!(!back.is_null());
        // Safety: a non-NULL result is a static NUL-terminated string.
        assert_eq!(unsafe { CStr::from_ptr(back) }.to_str(), Ok(p.name()));
    }
    assert!(tdt_keepaway_perception_name(2).is_null());
    assert!(tdt_keepaway_perception_name(u32::MAX).is_null());
    // A new simulator perceives the full state, the core's default.
    assert_eq!(Perception::default(), Perception::Full);
    let s = sim(3, 2, 1);
    assert_eq!(perception_of(s), TDT_KEEPAWAY_PERCEPTION_FULL);
    // Safety: a live handle, freed once.
    unsafe { tdt_keepaway_free(s) };
}

#[test]
fn unknown_perception_names_and_nulls_are_typed_errors() {
    for bad in ["", "Server", "FULL", "noisy", "server ", "full\u{e9}"] {
        let name = CString::new(bad).unwrap();
        assert_eq!(
            from_name(&name),
            Err(tdt_status::InvalidParameter),
            "{bad:?}"
        );
        let e = last_error();
        assert!(
            e.contains("full, server") && e.contains(&format!("`{bad}`")),
            "{bad:?}: {e}"
        );
    }
    // Not UTF-8.
    let latin1 = CString::new(vec![b's', 0xe9, b'r']).unwrap();
    assert_eq!(from_name(&latin1), Err(tdt_status::InvalidParameter));
    assert!(last_error().contains("UTF-8"), "{}", last_error());
    let server = CString::new("server").unwrap();
    let mut p = 77u32;
    // Safety: NULLs on purpose; otherwise valid pointers.
    unsafe {
        assert_eq!(
            tdt_keepaway_perception_from_name(ptr::null(), &mut p),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_keepaway_perception_from_name(server.as_ptr(), ptr::null_mut()),
            tdt_status::NullPointer
        );
        assert_eq!(p, 77);
        assert_eq!(
            tdt_keepaway_set_perception(ptr::null_mut(), TDT_KEEPAWAY_PERCEPTION_SERVER),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_keepaway_perception(ptr::null(), &mut p),
            tdt_status::NullPointer
        );
        assert_eq!(p, 77);
    }
    let s = sim(3, 2, 1);
    // Safety: a live handle; NULL and bad values on purpose.
    unsafe {
        assert_eq!(
            tdt_keepaway_perception(s, ptr::null_mut()),
            tdt_status::NullPointer
        );
        for bad in [2, 3, u32::MAX] {
            assert_eq!(
                tdt_keepaway_set_perception(s, bad),
                tdt_status::InvalidParameter
            );
            assert!(last_error().contains("TDT_KEEPAWAY_PERCEPTION_"));
            assert_eq!(perception_of(s), TDT_KEEPAWAY_PERCEPTION_FULL);
        }
        tdt_keepaway_free(s);
    }
}

#[test]
fn the_perception_changes_only_between_episodes() {
    let s = sim(3, 2, 5);
    // Safety: a live handle and valid out-parameters.
    unsafe {
        // Before the first reset, to either model and back; the same model again changes
        // nothing.
        for p in [
            TDT_KEEPAWAY_PERCEPTION_SERVER,
            TDT_KEEPAWAY_PERCEPTION_SERVER,
            TDT_KEEPAWAY_PERCEPTION_FULL,
        ] {
            ok(tdt_keepaway_set_perception(s, p));
            assert_eq!(perception_of(s), p);
        }
        // During an episode (of the cheaper full model, for Miri): refused, even to the
        // model it has, and the episode goes on as it was.
        let keeper = first_decision(s);
        let (mut c0, mut s0) = (0, 0.0);
        ok(tdt_keepaway_time(s, &mut c0, &mut s0));
        for p in [TDT_KEEPAWAY_PERCEPTION_SERVER, TDT_KEEPAWAY_PERCEPTION_FULL] {
            assert_eq!(tdt_keepaway_set_perception(s, p), tdt_status::EpisodeState);
            assert!(
                last_error().contains("between episodes"),
                "{}",
                last_error()
            );
            assert_eq!(perception_of(s), TDT_KEEPAWAY_PERCEPTION_FULL);
        }
        let (mut c1, mut s1) = (0, 0.0);
        ok(tdt_keepaway_time(s, &mut c1, &mut s1));
        assert_eq!(c1, c0);
        ok(tdt_keepaway_decide(s, keeper, 0));
        // Hold until the episode ends; then the change is allowed.
        loop {
            let mut e = core::mem::MaybeUninit::uninit();
            ok(tdt_keepaway_step(s, e.as_mut_ptr()));
            let e: tdt_keepaway_event = e.assume_init();
            match e.kind {
                TDT_KEEPAWAY_DECISION => ok(tdt_keepaway_decide(s, e.keeper, 0)),
                TDT_KEEPAWAY_ENDED => break,
                _ => {}
            }
        }
        ok(tdt_keepaway_set_perception(
            s,
            TDT_KEEPAWAY_PERCEPTION_SERVER,
        ));
        assert_eq!(perception_of(s), TDT_KEEPAWAY_PERCEPTION_SERVER);
        // A fresh simulator: no episode until a reset.
        let mut e = core::mem::MaybeUninit::uninit();
        assert_eq!(
            tdt_keepaway_step(s, e.as_mut_ptr()),
            tdt_status::EpisodeState
        );
        tdt_keepaway_free(s);
    }
}

/// Learning 3v2 keepers through C on a simulator seeded `seed` whose perception is set
/// to `first` for `n` episodes and then to `then` for `n` more; the episodes and the
/// keepers' weights.
fn c_run(seed: u64, first: u32, then: u32, n: usize) -> (Vec<Summary>, Vec<Vec<u64>>) {
    let s = sim(3, 2, seed);
    let agents: Vec<_> = (0..3).map(|i| keeper_agent(3, 2, BITS, 300 + i)).collect();
    let mut runs = Vec::new();
    for p in [first, then] {
        // Safety: a live handle between episodes.
        ok(unsafe { tdt_keepaway_set_perception(s, p) });
        // Safety: live handles of a 3v2 task.
        runs.extend((0..n).map(|_| unsafe { c_episode(s, &agents, &[], 3, 2) }));
    }
    let w = agents.iter().map(|&a| weights(a)).collect();
    // Safety: live handles, each freed once.
    unsafe {
        for a in agents {
            tdt_agent_free(a);
        }
        tdt_keepaway_free(s);
    }
    (runs, w)
}

/// The same on the core: `Keepaway::new(config.with_perception(p))` for each new model
/// (the same model goes on on the same simulator), one generator seeded `seed`
/// throughout (the C handle's).
fn core_run(
    seed: u64,
    first: Perception,
    then: Perception,
    n: usize,
) -> (Vec<Summary>, Vec<Vec<u64>>) {
    let mut sim_rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let (mut agents, mut rngs) = core_agents(3, 2, &[300, 301, 302]);
    let mut unused = Xoshiro256PlusPlus::seed_from_u64(0);
    let mut runs = Vec::new();
    let mut core_sim = Keepaway::new(KeepawayConfig::new(3, 2).with_perception(first)).unwrap();
    for p in [first, then] {
        if core_sim.config().perception != p {
            core_sim = Keepaway::new(KeepawayConfig::new(3, 2).with_perception(p)).unwrap();
        }
        runs.extend((0..n).map(|_| {
            core_episode(
                &mut core_sim,
                &mut sim_rng,
                &mut agents,
                &mut rngs,
                &mut [],
                &mut unused,
            )
        }));
    }
    let w = agents
        .iter()
        .map(|a| {
            a.q_function()
                .weights()
                .iter()
                .map(|x| x.to_bits())
                .collect()
        })
        .collect();
    (runs, w)
}

#[test]
fn server_perception_through_c_is_the_core_run_bit_for_bit() {
    use Perception::{Full, Server};
    const FULL: u32 = TDT_KEEPAWAY_PERCEPTION_FULL;
    const SERVER: u32 = TDT_KEEPAWAY_PERCEPTION_SERVER;
    let (seed, n) = (31u64, 6);
    let same = |c: (Vec<Summary>, Vec<Vec<u64>>), r: (Vec<Summary>, Vec<Vec<u64>>), what| {
        assert_eq!(c.0, r.0, "{what}: episodes (cycles, end, decisions)");
        assert!(c.1 == r.1, "{what}: the keepers' weights differ");
        c.0
    };
    // Server throughout (the second call keeps the simulator and its server clock), then
    // Full after Server and Server after Full (each change a fresh simulator on the same
    // generator).
    let server = same(
        c_run(seed, SERVER, SERVER, n),
        core_run(seed, Server, Server, n),
        "server",
    );
    same(
        c_run(seed, SERVER, FULL, n),
        core_run(seed, Server, Full, n),
        "server, then full",
    );
    let full_then_server = same(
        c_run(seed, FULL, SERVER, n),
        core_run(seed, Full, Server, n),
        "full, then server",
    );
    // The models give other episodes: the comparison is not of two Full runs.
    let full = same(
        c_run(seed, FULL, FULL, n),
        core_run(seed, Full, Full, n),
        "full",
    );
    assert_ne!(server, full);
    assert_eq!(full_then_server[..n], full[..n]);
    assert_ne!(full_then_server[n..], full[n..]);
    assert!(server.iter().map(|r| r.2).sum::<u32>() > 0);
}
