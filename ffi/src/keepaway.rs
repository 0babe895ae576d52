//! Keepaway: the simulator and its perception model, the learner's tile features and
//! settings, and Value-Addition over the keepaway subset mappings, which read the
//! players' positions so that a C or C++ keepaway player needs no geometry of its own.

use crate::agent::tdt_sarsa_config;
use crate::boundary::{
    Out, free_handle, guard, handle, handle_mut, index, input, into_handle, output, try_vec,
};
use crate::status::{Fail, tdt_status};
use crate::transfer::{Frozen, apply_reading, method, named, reading_from, tdt_source};
use core::ffi::c_char;
use rand_core::SeedableRng;
use tdt_core::Xoshiro256PlusPlus;
use tdt_core::keepaway::learn::{KeepawayTiles, NUM_TILINGS, framework_tile_widths, sarsa_config};
use tdt_core::keepaway::mapping::{KeepawayMapping, mapping_pool};
use tdt_core::keepaway::state::check_counts;
use tdt_core::keepaway::{EpisodeEnd, Keepaway, KeepawayConfig, KeeperPolicy, Perception, Step};
use tdt_core::mapping::InterTaskMapping;
use tdt_core::tiles::HashedTiles;
use tdt_core::transfer::Transfer;

/// Keeper policy: the keeper with the ball waits for `tdt_keepaway_decide`.
pub const TDT_KEEPAWAY_POLICY_LEARNING: u32 = 0;
/// Keeper policy: uniformly random actions.
pub const TDT_KEEPAWAY_POLICY_RANDOM: u32 = 1;
/// Keeper policy: always HoldBall.
pub const TDT_KEEPAWAY_POLICY_ALWAYS_HOLD: u32 = 2;
/// Keeper policy: the framework's hand-coded policy.
pub const TDT_KEEPAWAY_POLICY_HAND_CODED: u32 = 3;

/// Perception (`tdt_keepaway_set_perception`): every player knows the exact state of
/// every object every cycle (the core's `Perception::Full`, name `"full"`; the default).
pub const TDT_KEEPAWAY_PERCEPTION_FULL: u32 = 0;
/// Perception: the soccer server's quantised sees every 150 ms, each player's own world
/// model of the UT keepaway framework, say and hear (the core's `Perception::Server`,
/// name `"server"`; `td_transfer::keepaway::perception` documents the model).
pub const TDT_KEEPAWAY_PERCEPTION_SERVER: u32 = 1;

/// `tdt_keepaway_event::kind`: a learning keeper must decide (`tdt_keepaway_decide`).
pub const TDT_KEEPAWAY_DECISION: u32 = 0;
/// `tdt_keepaway_event::kind`: one cycle ran, the episode goes on.
pub const TDT_KEEPAWAY_CYCLE: u32 = 1;
/// `tdt_keepaway_event::kind`: the cycle ended the episode (`tdt_keepaway_reset` next).
pub const TDT_KEEPAWAY_ENDED: u32 = 2;

/// `tdt_keepaway_event::end`: the episode has not ended.
pub const TDT_KEEPAWAY_END_NONE: u32 = 0;
/// `tdt_keepaway_event::end`: the ball left the region (terminal).
pub const TDT_KEEPAWAY_END_BALL_OUT: u32 = 1;
/// `tdt_keepaway_event::end`: a taker took the ball (terminal).
pub const TDT_KEEPAWAY_END_TAKEN: u32 = 2;
/// `tdt_keepaway_event::end`: the cycle limit passed (truncation: bootstrap).
pub const TDT_KEEPAWAY_END_TIME_LIMIT: u32 = 3;

/// The most keepers (6v5).
pub const TDT_KEEPAWAY_MAX_KEEPERS: u32 = 6;
/// The most takers (6v5).
pub const TDT_KEEPAWAY_MAX_TAKERS: u32 = 5;
/// One-dimensional tilings per state variable of the keepaway features.
pub const TDT_KEEPAWAY_NUM_TILINGS: u32 = 32;
/// Tile width of a distance variable, m.
pub const TDT_KEEPAWAY_DISTANCE_TILE_WIDTH: f64 = 3.0;
/// Tile width of an angle variable, degrees.
pub const TDT_KEEPAWAY_ANGLE_TILE_WIDTH: f64 = 10.0;
/// log2 of the weight table of a keeper learner in the Rust experiments.
pub const TDT_KEEPAWAY_TABLE_BITS: u32 = 18;
/// Cycles per episode before truncation (one simulated hour).
pub const TDT_KEEPAWAY_MAX_CYCLES: u32 = 36_000;

/// What `tdt_keepaway_step` did.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct tdt_keepaway_event {
    /// `TDT_KEEPAWAY_DECISION`, `TDT_KEEPAWAY_CYCLE` or `TDT_KEEPAWAY_ENDED`.
    pub kind: u32,
    /// For a decision: the keeper (index into the simulator's keepers) that decides.
    pub keeper: u32,
    /// For a decision: whether this keeper decided before in this episode.
    pub has_previous: bool,
    /// For a decision with `has_previous`: cycles since that decision (the SMDP reward is
    /// `cycles · 0.1` s over `cycles` steps).
    pub since_last: u32,
    /// For an end: a `TDT_KEEPAWAY_END_*` value; `TDT_KEEPAWAY_END_NONE` otherwise.
    pub end: u32,
}

/// A keepaway simulator (the core's `td_transfer::keepaway::Keepaway`) and its own
/// xoshiro256++ generator. Create with `tdt_keepaway_new`, free with `tdt_keepaway_free`.
#[derive(Debug)]
pub struct tdt_keepaway {
    sim: Keepaway,
    rng: Xoshiro256PlusPlus,
}

type KPool = Vec<InterTaskMapping<KeepawayMapping>>;

/// A transfer method bound to a copy of a keepaway source Q-function and the pool of all
/// subset mappings from a `Kt v Tt` target to a `Ks v Ts` source, reading the target
/// keeper's positions (`tdt_keepaway_positions`). Create with
/// `tdt_keepaway_transfer_new`, free with `tdt_keepaway_transfer_free`.
#[derive(Debug)]
pub struct tdt_keepaway_transfer {
    transfer: Transfer<Frozen, KPool, KeepawayMapping>,
    rng: Xoshiro256PlusPlus,
}

fn counts(keepers: u32, takers: u32) -> Result<(usize, usize), Fail> {
    let (k, t) = (index(keepers), index(takers));
    check_counts(k, t)?;
    Ok((k, t))
}

fn policy(policy: u32) -> Result<KeeperPolicy, Fail> {
    Ok(match policy {
        TDT_KEEPAWAY_POLICY_LEARNING => KeeperPolicy::Learning,
        TDT_KEEPAWAY_POLICY_RANDOM => KeeperPolicy::Random,
        TDT_KEEPAWAY_POLICY_ALWAYS_HOLD => KeeperPolicy::AlwaysHold,
        TDT_KEEPAWAY_POLICY_HAND_CODED => KeeperPolicy::HandCoded,
        p => {
            return Err(Fail::new(
                tdt_status::InvalidParameter,
                format_args!("keeper policy {p} is not a TDT_KEEPAWAY_POLICY_* value"),
            ));
        }
    })
}

fn perception(perception: u32) -> Result<Perception, Fail> {
    match perception {
        TDT_KEEPAWAY_PERCEPTION_FULL => Ok(Perception::Full),
        TDT_KEEPAWAY_PERCEPTION_SERVER => Ok(Perception::Server),
        p => Err(Fail::new(
            tdt_status::InvalidParameter,
            format_args!(
                "perception {p} is not a TDT_KEEPAWAY_PERCEPTION_* value \
                 (0 = full, 1 = server)"
            ),
        )),
    }
}

fn perception_code(perception: Perception) -> u32 {
    match perception {
        Perception::Full => TDT_KEEPAWAY_PERCEPTION_FULL,
        Perception::Server => TDT_KEEPAWAY_PERCEPTION_SERVER,
    }
}

fn end_code(end: EpisodeEnd) -> u32 {
    match end {
        EpisodeEnd::BallOut => TDT_KEEPAWAY_END_BALL_OUT,
        EpisodeEnd::Taken => TDT_KEEPAWAY_END_TAKEN,
        EpisodeEnd::TimeLimit => TDT_KEEPAWAY_END_TIME_LIMIT,
    }
}

/// Creates a `keepers` v `takers` keepaway task (2..=6 keepers, 1..=5 takers) on a
/// `region_m × region_m` m region (5..=100; the paper's is 25) with keeper policy `policy`
/// (`TDT_KEEPAWAY_POLICY_*`), truncated after `TDT_KEEPAWAY_MAX_CYCLES` cycles, whose
/// generator is seeded with `seed`, and stores it in `*out_sim`. Its players perceive the
/// exact state (`TDT_KEEPAWAY_PERCEPTION_FULL`; `tdt_keepaway_set_perception` chooses the
/// soccer server's model instead). Call `tdt_keepaway_reset` before stepping.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` (counts, region —
/// NaN included — or policy out of range). On error `*out_sim` is not written.
///
/// # Safety
/// `out_sim` must be valid for one write (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_new(
    keepers: u32,
    takers: u32,
    region_m: f64,
    policy: u32,
    seed: u64,
    out_sim: *mut *mut tdt_keepaway,
) -> tdt_status {
    guard(|| {
        let out = Out::new("out_sim", out_sim)?;
        let (k, t) = counts(keepers, takers)?;
        let config = KeepawayConfig::new(k, t)
            .with_region(region_m)
            .with_policy(self::policy(policy)?);
        let sim = Keepaway::new(config)?;
        let handle = tdt_keepaway {
            sim,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        };
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(into_handle(handle)) };
        Ok(())
    })
}

/// Frees a keepaway simulator. NULL does nothing.
///
/// # Safety
/// `sim` must be NULL or a handle from `tdt_keepaway_new` that was not freed yet.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_free(sim: *mut tdt_keepaway) {
    // Safety: the caller's promise is passed on.
    unsafe { free_handle(sim) }
}

/// Stores in `*out_perception` the `TDT_KEEPAWAY_PERCEPTION_*` value named `name`:
/// `"full"` or `"server"` (the core's `Perception::from_name`; case-sensitive), for hosts
/// that take the model's name from a command line or a configuration file.
///
/// Errors: `TDT_STATUS_NULL_POINTER`; `TDT_STATUS_INVALID_PARAMETER` for an unknown name
/// or one that is not UTF-8 (the last error, `tdt_last_error_message`, names it and lists
/// the valid ones: "full, server"). On error `*out_perception` is not written.
///
/// # Safety
/// `name` must be NULL or a NUL-terminated string; `out_perception` must be valid for one
/// write (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_perception_from_name(
    name: *const c_char,
    out_perception: *mut u32,
) -> tdt_status {
    guard(|| {
        let out = Out::new("out_perception", out_perception)?;
        // Safety: the caller promises a NUL-terminated string.
        let p = unsafe { named("perception", name, Perception::from_name) }?;
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(perception_code(p)) };
        Ok(())
    })
}

/// The name of perception `perception` (`TDT_KEEPAWAY_PERCEPTION_*`) as a static
/// NUL-terminated string, `"full"` or `"server"`, or NULL for a value that is no
/// perception. The caller must not free it.
#[unsafe(no_mangle)]
pub extern "C" fn tdt_keepaway_perception_name(perception: u32) -> *const c_char {
    let name: &'static [u8] = match perception {
        TDT_KEEPAWAY_PERCEPTION_FULL => b"full\0",
        TDT_KEEPAWAY_PERCEPTION_SERVER => b"server\0",
        _ => return core::ptr::null(),
    };
    name.as_ptr().cast()
}

/// Makes the simulator's players perceive the field by `perception`
/// (`TDT_KEEPAWAY_PERCEPTION_FULL`, the default of `tdt_keepaway_new`, or
/// `TDT_KEEPAWAY_PERCEPTION_SERVER`). Only between episodes: before the first
/// `tdt_keepaway_reset`, or after `tdt_keepaway_step` reported `TDT_KEEPAWAY_ENDED`.
/// Under the server's perception each player decides from its own world model, and
/// `tdt_keepaway_state_vars` and `tdt_keepaway_positions` describe the keeper's model
/// (what it decides from); physics, the referee and `tdt_keepaway_frame` use the true
/// state.
///
/// A new perception gives a fresh simulator, as `tdt_keepaway_new` makes it with the same
/// counts, region and policy and this perception: no episode (reset before stepping),
/// the server's clock (the 150 ms see pattern) back at cycle 0 and empty world models.
/// The simulator's generator is kept as it is, so `tdt_keepaway_new(…, seed, &sim)` then
/// `tdt_keepaway_set_perception(sim, TDT_KEEPAWAY_PERCEPTION_SERVER)` plays the core's
/// `Keepaway::new(config.with_perception(Perception::Server))` driven by
/// `Xoshiro256PlusPlus::seed_from_u64(seed)`, bit for bit. Setting the perception the
/// simulator already has changes nothing.
///
/// Errors: `TDT_STATUS_NULL_POINTER`; `TDT_STATUS_INVALID_PARAMETER` (not a
/// `TDT_KEEPAWAY_PERCEPTION_*` value); `TDT_STATUS_EPISODE_STATE` (an episode is in
/// progress: end it, by stepping to `TDT_KEEPAWAY_ENDED`, first). On error the simulator
/// is unchanged.
///
/// # Safety
/// `sim` must be NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_set_perception(
    sim: *mut tdt_keepaway,
    perception: u32,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let sim = unsafe { handle_mut("sim", sim) }?;
        let p = self::perception(perception)?;
        if sim.sim.ended().is_none() {
            return Err(Fail::new(
                tdt_status::EpisodeState,
                format_args!(
                    "the perception can change only between episodes: an episode is in \
                     progress (step it to TDT_KEEPAWAY_ENDED first)"
                ),
            ));
        }
        if sim.sim.config().perception != p {
            sim.sim = Keepaway::new(sim.sim.config().with_perception(p))?;
        }
        Ok(())
    })
}

/// Stores the simulator's perception (`TDT_KEEPAWAY_PERCEPTION_*`) in `*out_perception`.
///
/// Errors: `TDT_STATUS_NULL_POINTER`.
///
/// # Safety
/// `sim` must be NULL or a live handle; `out_perception` must be valid for one write
/// (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_perception(
    sim: *const tdt_keepaway,
    out_perception: *mut u32,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let sim = unsafe { handle("sim", sim) }?;
        let out = Out::new("out_perception", out_perception)?;
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(perception_code(sim.sim.config().perception)) };
        Ok(())
    })
}

/// Stores the task's sizes: state variables `4K + 2T − 3` (`*out_state_len`), actions `K`
/// (`*out_actions`), positions `2 (K + T)` (`*out_positions_len`) and frame values
/// `4 + 3 (K + T)` (`*out_frame_len`).
///
/// # Safety
/// `sim` must be NULL or a live handle; each output must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_shape(
    sim: *const tdt_keepaway,
    out_state_len: *mut usize,
    out_actions: *mut u32,
    out_positions_len: *mut usize,
    out_frame_len: *mut usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let sim = unsafe { handle("sim", sim) }?;
        let state_len = Out::new("out_state_len", out_state_len)?;
        let actions = Out::new("out_actions", out_actions)?;
        let positions = Out::new("out_positions_len", out_positions_len)?;
        let frame = Out::new("out_frame_len", out_frame_len)?;
        let c = sim.sim.config();
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { state_len.set(c.state_len()) };
        // Safety: as above.
        unsafe { actions.set(c.num_actions() as u32) };
        // Safety: as above.
        unsafe { positions.set(2 * (c.keepers + c.takers)) };
        // Safety: as above.
        unsafe { frame.set(sim.sim.frame_len()) };
        Ok(())
    })
}

/// Starts an episode from the framework's random start layout, drawing from the
/// simulator's generator.
///
/// Errors: `TDT_STATUS_NULL_POINTER`.
///
/// # Safety
/// `sim` must be NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_reset(sim: *mut tdt_keepaway) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let sim = unsafe { handle_mut("sim", sim) }?;
        sim.sim.reset(&mut sim.rng);
        Ok(())
    })
}

/// Runs the current cycle's keeper decisions and, once all are made, the cycle, and
/// describes what happened in `*out_event`. With `TDT_KEEPAWAY_DECISION` nothing has run:
/// read the keeper's state (`tdt_keepaway_state_vars`, `tdt_keepaway_positions`), call
/// `tdt_keepaway_decide`, then step again.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_EPISODE_STATE` (the episode ended, or
/// was never started: reset first). On error the simulator is unchanged.
///
/// # Safety
/// `sim` must be NULL or a live handle; `out_event` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_step(
    sim: *mut tdt_keepaway,
    out_event: *mut tdt_keepaway_event,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let sim = unsafe { handle_mut("sim", sim) }?;
        let out = Out::new("out_event", out_event)?;
        let mut event = tdt_keepaway_event {
            kind: TDT_KEEPAWAY_CYCLE,
            keeper: 0,
            has_previous: false,
            since_last: 0,
            end: TDT_KEEPAWAY_END_NONE,
        };
        match sim.sim.step(&mut sim.rng)? {
            Step::Decision { keeper, since_last } => {
                event.kind = TDT_KEEPAWAY_DECISION;
                event.keeper = keeper as u32;
                event.has_previous = since_last.is_some();
                event.since_last = since_last.unwrap_or(0);
            }
            Step::Cycle => {}
            Step::Ended(end) => {
                event.kind = TDT_KEEPAWAY_ENDED;
                event.end = end_code(end);
            }
        }
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(event) };
        Ok(())
    })
}

/// Supplies the decision of `keeper` after a `TDT_KEEPAWAY_DECISION` event: 0 = HoldBall,
/// `a ≥ 1` = pass to the `a`-th closest teammate.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` (unknown keeper),
/// `TDT_STATUS_UNKNOWN_ACTION` (`action ≥ K`), `TDT_STATUS_EPISODE_STATE` (the keeper is not
/// waiting for a decision). On error the simulator is unchanged.
///
/// # Safety
/// `sim` must be NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_decide(
    sim: *mut tdt_keepaway,
    keeper: u32,
    action: u32,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let sim = unsafe { handle_mut("sim", sim) }?;
        sim.sim.decide(index(keeper), index(action))?;
        Ok(())
    })
}

/// Writes the `4K + 2T − 3` state variables seen by `keeper` as the ball holder into `out`
/// (distances in m, angles in degrees; the framework's order).
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` (unknown keeper),
/// `TDT_STATUS_LENGTH_MISMATCH`.
///
/// # Safety
/// `sim` must be NULL or a live handle; `out` valid for `out_len` writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_state_vars(
    sim: *const tdt_keepaway,
    keeper: u32,
    out: *mut f64,
    out_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let sim = unsafe { handle("sim", sim) }?;
        // Safety: the caller promises a valid array.
        let out = unsafe { output("out", out, out_len) }?;
        staged(out, |tmp| sim.sim.state_vars(index(keeper), tmp))
    })
}

/// Writes the positions seen by `keeper` as the ball holder into `out`:
/// `[K1.x, K1.y, K2.x, K2.y, …, T1.x, T1.y, …]` (`2 (K + T)` values, m), teammates and
/// takers sorted by distance to K1: the observation of `tdt_keepaway_transfer_offsets`.
///
/// Errors: as `tdt_keepaway_state_vars`.
///
/// # Safety
/// `sim` must be NULL or a live handle; `out` valid for `out_len` writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_positions(
    sim: *const tdt_keepaway,
    keeper: u32,
    out: *mut f64,
    out_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let sim = unsafe { handle("sim", sim) }?;
        // Safety: the caller promises a valid array.
        let out = unsafe { output("out", out, out_len) }?;
        staged(out, |tmp| sim.sim.positions(index(keeper), tmp))
    })
}

/// Writes one drawable frame into `out` (`4 + 3 (K + T)` values): `[ball.x, ball.y,
/// ball.vx, ball.vy]` (m, m/cycle), then `[x, y, body angle°]` of every keeper in index
/// order, then of every taker.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_LENGTH_MISMATCH`.
///
/// # Safety
/// `sim` must be NULL or a live handle; `out` valid for `out_len` writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_frame(
    sim: *const tdt_keepaway,
    out: *mut f64,
    out_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let sim = unsafe { handle("sim", sim) }?;
        // Safety: the caller promises a valid array.
        let out = unsafe { output("out", out, out_len) }?;
        staged(out, |tmp| sim.sim.write_frame(tmp))
    })
}

/// Runs `write` into scratch space and copies it to `out` only on success.
fn staged(
    out: &mut [f64],
    write: impl FnOnce(&mut [f64]) -> Result<(), tdt_core::Error>,
) -> Result<(), Fail> {
    let mut tmp = try_vec("output", 0.0, out.len())?;
    write(&mut tmp)?;
    out.copy_from_slice(&tmp);
    Ok(())
}

/// Stores the cycles (of 100 ms) since the episode started in `*out_cycle` and the
/// duration in seconds in `*out_seconds`.
///
/// # Safety
/// `sim` must be NULL or a live handle; each output must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_time(
    sim: *const tdt_keepaway,
    out_cycle: *mut u32,
    out_seconds: *mut f64,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let sim = unsafe { handle("sim", sim) }?;
        let cycle = Out::new("out_cycle", out_cycle)?;
        let seconds = Out::new("out_seconds", out_seconds)?;
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { cycle.set(sim.sim.cycle()) };
        // Safety: as above.
        unsafe { seconds.set(sim.sim.seconds()) };
        Ok(())
    })
}

/// Stores in `*out_decided` whether `keeper` decided in this episode and, if so, in
/// `*out_cycles` the cycles since its last decision (at the episode's end: its final SMDP
/// reward × 10; `*out_cycles` is not written otherwise).
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` (unknown keeper).
///
/// # Safety
/// `sim` must be NULL or a live handle; each output must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_cycles_since_decision(
    sim: *const tdt_keepaway,
    keeper: u32,
    out_decided: *mut bool,
    out_cycles: *mut u32,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let sim = unsafe { handle("sim", sim) }?;
        let decided = Out::new("out_decided", out_decided)?;
        let cycles = Out::new("out_cycles", out_cycles)?;
        let k = index(keeper);
        if k >= sim.sim.config().keepers {
            return Err(Fail::new(
                tdt_status::InvalidParameter,
                format_args!("keeper {k} is not below the number of keepers"),
            ));
        }
        let since = sim.sim.cycles_since_decision(k);
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { decided.set(since.is_some()) };
        if let Some(c) = since {
            // Safety: as above.
            unsafe { cycles.set(c) };
        }
        Ok(())
    })
}

/// Fills `*out` with the keepaway learner's settings for `keepers` v `takers` (the
/// framework's `LinearSarsaAgent`: `K` actions, `32 (4K + 2T − 3)` tiles per action,
/// α = 0.125, λ = 0, γ = 1, ε = 0.01 not decayed, minimum trace 0.01), `table_bits`
/// `TDT_KEEPAWAY_TABLE_BITS` and seed 0.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` (counts).
///
/// # Safety
/// `out` must be valid for one write (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_sarsa_config(
    keepers: u32,
    takers: u32,
    out: *mut tdt_sarsa_config,
) -> tdt_status {
    guard(|| {
        let out = Out::new("out", out)?;
        let (k, t) = counts(keepers, takers)?;
        let c = sarsa_config(k, t);
        let config = tdt_sarsa_config {
            num_actions: c.num_actions as u32,
            tiles_per_action: c.tiles_per_action as u32,
            alpha: c.alpha,
            lambda: c.lambda,
            gamma: c.gamma,
            epsilon: c.epsilon,
            epsilon_decay: c.epsilon_decay,
            min_trace: c.min_trace,
            table_bits: TDT_KEEPAWAY_TABLE_BITS,
            seed: 0,
        };
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(config) };
        Ok(())
    })
}

/// Writes the tile width of each of the `4K + 2T − 3` state variables (3 m for a distance,
/// 10° for an angle) into `out`: the widths to give `tdt_agent_save` with
/// `TDT_LAYOUT_PER_VARIABLE` and `TDT_KEEPAWAY_NUM_TILINGS` tilings.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` (counts),
/// `TDT_STATUS_LENGTH_MISMATCH`.
///
/// # Safety
/// `out` must be valid for `out_len` writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_tile_widths(
    keepers: u32,
    takers: u32,
    out: *mut f64,
    out_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a valid array.
        let out = unsafe { output("out", out, out_len) }?;
        let (k, t) = counts(keepers, takers)?;
        let tiles = KeepawayTiles::new(k, t)?;
        let w = tiles.widths();
        if w.len() != out.len() {
            return Err(tdt_core::Error::LengthMismatch {
                what: "tile widths",
                expected: w.len(),
                actual: out.len(),
            }
            .into());
        }
        out.copy_from_slice(w);
        Ok(())
    })
}

/// Writes the learner's features of a `keepers` v `takers` state (`4K + 2T − 3` values, as
/// `tdt_keepaway_state_vars` writes them) into `out` (`K · 32 (4K + 2T − 3)` indices,
/// action-major, the layout `tdt_agent_step` expects): each variable divided by its width
/// (3 m or 10°) is tiled by 32 one-dimensional tilings with the ints `[action, variable]`
/// and hashed into a table of `2^hash_bits` weights, as the core's `KeepawayTiles` over
/// `HashedTiles`.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` (counts or
/// `hash_bits` outside `1..=32`), `TDT_STATUS_LENGTH_MISMATCH`, `TDT_STATUS_NON_FINITE`,
/// `TDT_STATUS_COORDINATE_OUT_OF_RANGE`. On error `out` is not written.
///
/// # Safety
/// The arrays must be valid for their lengths.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_features(
    keepers: u32,
    takers: u32,
    hash_bits: u32,
    state: *const f64,
    state_len: usize,
    out: *mut u32,
    out_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises valid arrays.
        let state = unsafe { input("state", state, state_len) }?;
        // Safety: as above.
        let out = unsafe { output("out", out, out_len) }?;
        let (k, t) = counts(keepers, takers)?;
        write_features(&KeepawayTiles::new(k, t)?, hash_bits, state, out)
    })
}

/// The tiles of `state` under `tiles` into `out`, which is written only on success.
fn write_features(
    tiles: &KeepawayTiles,
    hash_bits: u32,
    state: &[f64],
    out: &mut [u32],
) -> Result<(), Fail> {
    let mut indexer = HashedTiles::new(hash_bits)?;
    let mut tmp = try_vec("features", 0u32, out.len())?;
    tiles.features(&mut indexer, state, &mut tmp)?;
    out.copy_from_slice(&tmp);
    Ok(())
}

/// Writes the tile widths the UT keepaway framework gives its learner for `keepers` v
/// `takers` (`WorldModel::keeperStateRangesAndResolutions`, with its integer divisions:
/// for 3v2 `2, 2, 3, 2, 3, 2, 3, 3, 3, 4, 4, 10, 10`; where the framework divides by zero,
/// for 2 keepers or 1 taker, 3 m) into `out` (`4K + 2T − 3` values, m or degrees), the
/// core's `keepaway::learn::framework_tile_widths`. Pass them to
/// `tdt_keepaway_features_with_widths`, or take the framework's own `resolutions`.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` (counts),
/// `TDT_STATUS_LENGTH_MISMATCH`. On error `out` is not written.
///
/// # Safety
/// `out` must be valid for `out_len` writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_framework_tile_widths(
    keepers: u32,
    takers: u32,
    out: *mut f64,
    out_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a valid array.
        let out = unsafe { output("out", out, out_len) }?;
        let (k, t) = counts(keepers, takers)?;
        let mut tmp = [0.0; tdt_core::qfunction::MAX_INPUTS];
        let n = KeepawayTiles::new(k, t)?.widths().len();
        let tmp = &mut tmp[..n];
        framework_tile_widths(k, t, tmp)?;
        if out.len() != n {
            return Err(tdt_core::Error::LengthMismatch {
                what: "tile widths",
                expected: n,
                actual: out.len(),
            }
            .into());
        }
        out.copy_from_slice(tmp);
        Ok(())
    })
}

/// As `tdt_keepaway_features`, with the caller's tile width for each of the `4K + 2T − 3`
/// state variables (`widths`, m or degrees, finite and positive; for example the
/// framework's `resolutions` or `tdt_keepaway_framework_tile_widths`) instead of 3 m / 10°.
///
/// Errors: those of `tdt_keepaway_features`; `TDT_STATUS_LENGTH_MISMATCH` (widths);
/// `TDT_STATUS_INVALID_PARAMETER` (a width that is not finite and positive). On error
/// `out` is not written.
///
/// # Safety
/// The arrays must be valid for their lengths.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_features_with_widths(
    keepers: u32,
    takers: u32,
    hash_bits: u32,
    widths: *const f64,
    widths_len: usize,
    state: *const f64,
    state_len: usize,
    out: *mut u32,
    out_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises valid arrays.
        let widths = unsafe { input("widths", widths, widths_len) }?;
        // Safety: as above.
        let state = unsafe { input("state", state, state_len) }?;
        // Safety: as above.
        let out = unsafe { output("out", out, out_len) }?;
        let (k, t) = counts(keepers, takers)?;
        write_features(
            &KeepawayTiles::with_widths(k, t, widths)?,
            hash_bits,
            state,
            out,
        )
    })
}

/// Binds transfer method `method` (`TDT_METHOD_*`; Q-value reuse uses the nearest-agents
/// mapping, pool index 0) to a copy of `source` (a keeper of a `source_keepers` v
/// `source_takers` task, saved with `TDT_LAYOUT_PER_VARIABLE`) and to all
/// `C(Kt − 1, Ks − 1) · C(Tt, Ts)` subset mappings from a `target_keepers` v
/// `target_takers` task (the core's `keepaway::mapping::mapping_pool`: teammate subsets
/// outermost, then taker subsets, the first the nearest-agents mapping), and stores the
/// new handle in `*out_transfer`. `seed` seeds the generator `TDT_METHOD_RANDOM_MAPPING`
/// draws from. `source` may be freed afterwards.
///
/// Errors: `TDT_STATUS_NULL_POINTER`; `TDT_STATUS_INVALID_PARAMETER` (an unknown method,
/// counts out of range, a source larger than the target, a source whose actions or state
/// variables are not those of `Ks v Ts`); `TDT_STATUS_TABLE_FULL` (more than
/// `TDT_MAX_MAPPINGS` mappings); `TDT_STATUS_OUT_OF_MEMORY`. On error `*out_transfer` is
/// not written.
///
/// # Safety
/// `source` must be NULL or a live handle; `out_transfer` must be valid for one write
/// (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_transfer_new(
    source: *const tdt_source,
    target_keepers: u32,
    target_takers: u32,
    source_keepers: u32,
    source_takers: u32,
    method: u32,
    seed: u64,
    out_transfer: *mut *mut tdt_keepaway_transfer,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let source = unsafe { handle("source", source) }?;
        let out = Out::new("out_transfer", out_transfer)?;
        let method = self::method(method, 0)?;
        let target = counts(target_keepers, target_takers)?;
        let src = counts(source_keepers, source_takers)?;
        let maps = mapping_pool(target, src)?;
        let mut pool = KPool::new();
        pool.try_reserve_exact(maps.len()).map_err(|_| {
            Fail::new(
                tdt_status::OutOfMemory,
                format_args!("cannot allocate the pool"),
            )
        })?;
        pool.extend(maps.iter().copied());
        let transfer = Transfer::new(method, source.frozen()?, pool)?;
        let handle = tdt_keepaway_transfer {
            transfer,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        };
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(into_handle(handle)) };
        Ok(())
    })
}

/// Sets the reading of Algorithm 1 the keepaway transfer's Value-Addition decides under,
/// by names, as `tdt_transfer_set_reading` does (the same names, defaults and errors):
/// `"in-source-bounds"` needs a source snapshot with an observation box, `"visited"` one
/// with a visit map.
///
/// Errors: `TDT_STATUS_NULL_POINTER`; `TDT_STATUS_INVALID_PARAMETER` (an unknown name:
/// the last error lists the valid ones); `TDT_STATUS_RECOGNITION_UNAVAILABLE`. On error
/// the transfer is unchanged.
///
/// # Safety
/// `transfer` must be NULL or a live handle; `start`, `recognition` and `ties` NULL or
/// NUL-terminated strings.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_transfer_set_reading(
    transfer: *mut tdt_keepaway_transfer,
    start: *const c_char,
    recognition: *const c_char,
    ties: *const c_char,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let t = unsafe { handle_mut("transfer", transfer) }?;
        // Safety: the caller promises NUL-terminated strings.
        let reading = unsafe { reading_from(start, recognition, ties) }?;
        apply_reading(&mut t.transfer, reading)
    })
}

/// Frees a keepaway transfer. NULL does nothing.
///
/// # Safety
/// `transfer` must be NULL or a handle from `tdt_keepaway_transfer_new` that was not
/// freed yet.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_transfer_free(transfer: *mut tdt_keepaway_transfer) {
    // Safety: the caller's promise is passed on.
    unsafe { free_handle(transfer) }
}

/// Writes the offsets for the target keeper whose positions are `positions` (`2 (Kt + Tt)`
/// values from `tdt_keepaway_positions`) into `out`, one per target action (`Kt`), to be
/// passed to `tdt_agent_start_episode` / `_step` / `_truncate_episode`, and records the
/// choice in the usage statistics. When `out_mapping` is not NULL it receives the pool
/// index used, or −1 for no transfer.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_LENGTH_MISMATCH`,
/// `TDT_STATUS_NON_FINITE` (a NaN or infinite position). On error nothing is written or
/// recorded.
///
/// # Safety
/// `transfer` must be NULL or a live handle; the arrays valid for their lengths;
/// `out_mapping` NULL (not wanted) or valid for one write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_transfer_offsets(
    transfer: *mut tdt_keepaway_transfer,
    positions: *const f64,
    positions_len: usize,
    out: *mut f64,
    out_len: usize,
    out_mapping: *mut i32,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let t = unsafe { handle_mut("transfer", transfer) }?;
        // Safety: the caller promises valid arrays.
        let positions = unsafe { input("positions", positions, positions_len) }?;
        // Safety: as above.
        let out = unsafe { output("out", out, out_len) }?;
        let out_mapping = if out_mapping.is_null() {
            None
        } else {
            Some(Out::new("out_mapping", out_mapping)?)
        };
        let mut tmp = [0.0; tdt_core::sarsa::MAX_ACTIONS];
        let tmp = tmp.get_mut(..out.len()).ok_or_else(|| {
            Fail::from(tdt_core::Error::LengthMismatch {
                what: "offsets",
                expected: t.transfer.pool()[0].action.target_actions(),
                actual: out.len(),
            })
        })?;
        let used = t.transfer.offsets(positions, &mut t.rng, tmp)?;
        out.copy_from_slice(tmp);
        if let Some(o) = out_mapping {
            // Safety: checked by `Out::new`; valid by the caller's promise.
            unsafe { o.set(used.map_or(-1, |m| m as i32)) };
        }
        Ok(())
    })
}

/// Reads one value of a live keepaway transfer into `out`.
///
/// # Safety
/// `transfer` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
unsafe fn getter<T>(
    transfer: *const tdt_keepaway_transfer,
    out: *mut T,
    read: impl FnOnce(&tdt_keepaway_transfer) -> Result<T, Fail>,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let t = unsafe { handle("transfer", transfer) }?;
        let out = Out::new("out", out)?;
        let value = read(t)?;
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(value) };
        Ok(())
    })
}

fn check_mapping(t: &tdt_keepaway_transfer, mapping: usize) -> Result<(), Fail> {
    let n = t.transfer.pool().len();
    if mapping < n {
        Ok(())
    } else {
        Err(Fail::new(
            tdt_status::InvalidParameter,
            format_args!("mapping {mapping} is outside the pool of {n}"),
        ))
    }
}

/// Stores the number of mappings in the pool in `*out`.
///
/// # Safety
/// `transfer` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_transfer_num_mappings(
    transfer: *const tdt_keepaway_transfer,
    out: *mut usize,
) -> tdt_status {
    // Safety: the caller's promises are passed on.
    unsafe { getter(transfer, out, |t| Ok(t.transfer.pool().len())) }
}

/// Stores the number of decisions recorded (calls of `tdt_keepaway_transfer_offsets` that
/// used a mapping) in `*out`.
///
/// # Safety
/// `transfer` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_transfer_usage_decisions(
    transfer: *const tdt_keepaway_transfer,
    out: *mut u64,
) -> tdt_status {
    // Safety: the caller's promises are passed on.
    unsafe { getter(transfer, out, |t| Ok(t.transfer.usage().decisions())) }
}

/// Stores in `*out` how many decisions chose mapping `mapping`.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` (outside the pool).
///
/// # Safety
/// `transfer` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_transfer_usage_chosen(
    transfer: *const tdt_keepaway_transfer,
    mapping: usize,
    out: *mut u64,
) -> tdt_status {
    // Safety: the caller's promises are passed on.
    unsafe {
        getter(transfer, out, |t| {
            check_mapping(t, mapping)?;
            Ok(t.transfer.usage().chosen(mapping))
        })
    }
}

/// Stores in `*out` the share of decisions, in `[0, 1]`, that chose mapping `mapping` (0
/// before any decision).
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` (outside the pool).
///
/// # Safety
/// `transfer` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_transfer_usage_share(
    transfer: *const tdt_keepaway_transfer,
    mapping: usize,
    out: *mut f64,
) -> tdt_status {
    // Safety: the caller's promises are passed on.
    unsafe {
        getter(transfer, out, |t| {
            check_mapping(t, mapping)?;
            Ok(t.transfer.usage().share(mapping))
        })
    }
}

/// Describes mapping `mapping`: writes the kept teammates' distance ranks (1 = closest to
/// the ball holder; `Ks − 1` values) into `out_teammates` and the kept takers' ranks
/// (0 = closest; `Ts` values) into `out_takers`.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` (outside the pool),
/// `TDT_STATUS_LENGTH_MISMATCH`. On error nothing is written.
///
/// # Safety
/// `transfer` must be NULL or a live handle; the arrays valid for their lengths.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_keepaway_transfer_mapping(
    transfer: *const tdt_keepaway_transfer,
    mapping: usize,
    out_teammates: *mut u32,
    teammates_len: usize,
    out_takers: *mut u32,
    takers_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let t = unsafe { handle("transfer", transfer) }?;
        // Safety: the caller promises valid arrays.
        let mates = unsafe { output("out_teammates", out_teammates, teammates_len) }?;
        // Safety: as above.
        let takers = unsafe { output("out_takers", out_takers, takers_len) }?;
        check_mapping(t, mapping)?;
        let m = &t.transfer.pool()[mapping].state;
        let len = |what, expected: usize, actual: usize| -> Result<(), Fail> {
            if expected == actual {
                Ok(())
            } else {
                Err(tdt_core::Error::LengthMismatch {
                    what,
                    expected,
                    actual,
                }
                .into())
            }
        };
        len("teammates", m.teammates().count(), mates.len())?;
        len("takers", m.takers().count(), takers.len())?;
        for (d, r) in mates.iter_mut().zip(m.teammates()) {
            *d = r as u32;
        }
        for (d, r) in takers.iter_mut().zip(m.takers()) {
            *d = r as u32;
        }
        Ok(())
    })
}

// The number of tilings is the core's.
const _: () = assert!(TDT_KEEPAWAY_NUM_TILINGS == NUM_TILINGS);
