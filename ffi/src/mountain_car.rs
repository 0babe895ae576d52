//! Mountain Car 2D and 3D, so that a C host can run the experiments itself.

use crate::agent::tdt_agent;
use crate::boundary::{
    Out, free_handle, guard, handle, handle_mut, index, input, into_handle, optional_handle_mut,
    output, try_vec,
};
use crate::status::{Fail, tdt_status};
use crate::transfer::tdt_transfer;
use tdt_core::episode::{Environment, Episodes, NoTransfer, Stepper};
use tdt_core::mountain_car::{MountainCar2D, MountainCar3D};
use tdt_core::qfunction::JointFeatures;
use tdt_core::tiles::HashedTiles;

/// Tile width of a position, in position units (1.7 / 8).
pub const TDT_MC_POSITION_TILE_WIDTH: f64 = 0.2125;
/// Tile width of a velocity, in velocity units (0.14 / 8).
pub const TDT_MC_VELOCITY_TILE_WIDTH: f64 = 0.0175;
/// The paper's step cap per episode.
pub const TDT_MC_PAPER_MAX_STEPS: u32 = 5000;

/// The result of one Mountain Car step.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct tdt_mc_transition {
    /// The reward of the step (−1).
    pub reward: f64,
    /// The goal was reached: the episode is over and must not bootstrap
    /// (`tdt_agent_end_episode`).
    pub terminated: bool,
    /// The step cap was reached without the goal: the episode is over but bootstraps
    /// (`tdt_agent_truncate_episode`).
    pub truncated: bool,
}

/// One episode of `env` (see [`tdt_mountain_car::run_episode`]).
fn episode<E: Environment>(
    env: &mut E,
    agent: &mut tdt_agent,
    transfer: Option<&mut tdt_transfer>,
    features: fn(u32, HashedTiles) -> Result<JointFeatures<HashedTiles>, tdt_core::Error>,
) -> Result<u32, Fail> {
    let (learner, rng, bits, visits) = agent.parts()?;
    let config = *learner.config();
    if config.num_actions != env.num_actions() {
        return Err(Fail::new(
            tdt_status::LengthMismatch,
            format_args!(
                "the agent has {} actions, the task {}",
                config.num_actions,
                env.num_actions()
            ),
        ));
    }
    let tilings = u32::try_from(config.tiles_per_action).map_err(|_| {
        Fail::new(
            tdt_status::InvalidParameter,
            format_args!("{} tiles per action", config.tiles_per_action),
        )
    })?;
    let mut features = features(tilings, HashedTiles::new(bits)?)?;
    let mut stepper = Stepper::with_visits(
        try_vec(
            "features",
            0u32,
            config.num_actions * config.tiles_per_action,
        )?,
        try_vec("offsets", 0.0, config.num_actions)?,
        visits,
    );
    let mut episodes = Episodes::new();
    let steps = match transfer {
        Some(t) => episodes.run(
            env,
            learner,
            &mut stepper,
            &mut features,
            t.method_mut(),
            rng,
        ),
        None => episodes.run(
            env,
            learner,
            &mut stepper,
            &mut features,
            &mut NoTransfer,
            rng,
        ),
    }?;
    Ok(steps)
}

#[derive(Debug)]
enum Env {
    D2(MountainCar2D),
    D3(MountainCar3D),
}

/// Mountain Car 2D (state `[x, ẋ]`, actions Left, Neutral, Right) or 3D (state
/// `[x, y, ẋ, ẏ]`, actions Neutral, West, East, South, North), as in the core's
/// `td_transfer::mountain_car`. Create with `tdt_mountain_car_new`, free with
/// `tdt_mountain_car_free`.
#[derive(Debug)]
pub struct tdt_mountain_car {
    env: Env,
}

impl tdt_mountain_car {
    /// Runs one episode with `agent`'s learner through the core's episode stepper: the
    /// paper's tile coder of the task with the learner's `tiles_per_action` tilings over
    /// its `2^table_bits` hashed weights, and `transfer`'s offsets (drawing from the
    /// agent's generator) when there is one.
    pub(crate) fn run_episode(
        &mut self,
        agent: &mut tdt_agent,
        transfer: Option<&mut tdt_transfer>,
    ) -> Result<u32, Fail> {
        match &mut self.env {
            Env::D2(e) => episode(e, agent, transfer, MountainCar2D::features),
            Env::D3(e) => episode(e, agent, transfer, MountainCar3D::features),
        }
    }

    fn state_len(&self) -> usize {
        match self.env {
            Env::D2(_) => 2,
            Env::D3(_) => 4,
        }
    }

    fn state(&self, out: &mut [f64]) -> Result<(), Fail> {
        check(self.state_len(), out.len())?;
        match &self.env {
            Env::D2(e) => out.copy_from_slice(&e.state()),
            Env::D3(e) => out.copy_from_slice(&e.state()),
        }
        Ok(())
    }
}

fn check(expected: usize, actual: usize) -> Result<(), Fail> {
    if expected == actual {
        Ok(())
    } else {
        Err(tdt_core::Error::LengthMismatch {
            what: "state",
            expected,
            actual,
        }
        .into())
    }
}

/// Creates Mountain Car with `dimensions` 2 or 3, capped at `max_steps ≥ 1` steps per
/// episode, in its start state, and stores it in `*out_env`.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER`.
///
/// # Safety
/// `out_env` must be valid for one write (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_mountain_car_new(
    dimensions: u32,
    max_steps: u32,
    out_env: *mut *mut tdt_mountain_car,
) -> tdt_status {
    guard(|| {
        let out = Out::new("out_env", out_env)?;
        let env = match dimensions {
            2 => Env::D2(MountainCar2D::new(max_steps)?),
            3 => Env::D3(MountainCar3D::new(max_steps)?),
            d => {
                return Err(Fail::new(
                    tdt_status::InvalidParameter,
                    format_args!("Mountain Car has 2 or 3 dimensions, not {d}"),
                ));
            }
        };
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(into_handle(tdt_mountain_car { env })) };
        Ok(())
    })
}

/// Frees a Mountain Car. NULL does nothing.
///
/// # Safety
/// `env` must be NULL or a handle from `tdt_mountain_car_new` that was not freed yet.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_mountain_car_free(env: *mut tdt_mountain_car) {
    // Safety: the caller's promise is passed on.
    unsafe { free_handle(env) }
}

/// Stores the state length (2 or 4) in `*out_state_len` and the number of actions (3 or
/// 5) in `*out_actions`.
///
/// # Safety
/// `env` must be NULL or a live handle; each output must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_mountain_car_shape(
    env: *const tdt_mountain_car,
    out_state_len: *mut usize,
    out_actions: *mut u32,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let env = unsafe { handle("env", env) }?;
        let len = Out::new("out_state_len", out_state_len)?;
        let actions = Out::new("out_actions", out_actions)?;
        let n = match env.env {
            Env::D2(_) => MountainCar2D::ACTIONS,
            Env::D3(_) => MountainCar3D::ACTIONS,
        };
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { len.set(env.state_len()) };
        // Safety: as above.
        unsafe { actions.set(n as u32) };
        Ok(())
    })
}

/// Starts an episode at rest (x = −0.5 in 2D; x = y = −π/6 in 3D) and writes the state
/// into `out_state` (`state_len` values).
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_LENGTH_MISMATCH` (the episode is not
/// reset then).
///
/// # Safety
/// `env` must be NULL or a live handle; `out_state` valid for `state_len` writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_mountain_car_reset(
    env: *mut tdt_mountain_car,
    out_state: *mut f64,
    state_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let env = unsafe { handle_mut("env", env) }?;
        // Safety: the caller promises a valid array.
        let out = unsafe { output("out_state", out_state, state_len) }?;
        check(env.state_len(), out.len())?;
        match &mut env.env {
            Env::D2(e) => out.copy_from_slice(&e.reset()),
            Env::D3(e) => out.copy_from_slice(&e.reset()),
        }
        Ok(())
    })
}

/// Starts an episode in `state` (`state_len` values: positions in [−1.2, 0.6], velocities
/// in [−0.07, 0.07]).
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_LENGTH_MISMATCH`,
/// `TDT_STATUS_NON_FINITE`, `TDT_STATUS_INVALID_PARAMETER` (out of bounds). On error the
/// task is unchanged.
///
/// # Safety
/// `env` must be NULL or a live handle; `state` valid for `state_len` reads.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_mountain_car_reset_to(
    env: *mut tdt_mountain_car,
    state: *const f64,
    state_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let env = unsafe { handle_mut("env", env) }?;
        // Safety: the caller promises a valid array.
        let state = unsafe { input("state", state, state_len) }?;
        check(env.state_len(), state.len())?;
        match &mut env.env {
            Env::D2(e) => e.reset_to([state[0], state[1]]).map(drop)?,
            Env::D3(e) => e
                .reset_to([state[0], state[1], state[2], state[3]])
                .map(drop)?,
        }
        Ok(())
    })
}

/// Runs one whole episode of `env` with `agent`, through the same episode stepper as the
/// Rust experiments (`td_transfer::episode`), and stores its length in steps in
/// `*out_steps`. The task is reset first. The features are the paper's tile coder of the
/// task: the agent's `tiles_per_action` joint tilings of the state divided by
/// `TDT_MC_POSITION_TILE_WIDTH` / `TDT_MC_VELOCITY_TILE_WIDTH`, hashed into the agent's
/// `2^table_bits` weights. `transfer` is NULL for none; its offsets join the agent's at
/// every decision, and `TDT_METHOD_RANDOM_MAPPING` draws from the agent's generator. A
/// seed therefore gives the Rust run's episode, bit for bit. While the agent records
/// visits (`tdt_agent_record_visits`) every decision's chosen tiles are recorded, as the
/// Rust experiments record a source's training.
///
/// Errors: `TDT_STATUS_NULL_POINTER` (`env`, `agent`, `out_steps`),
/// `TDT_STATUS_LENGTH_MISMATCH` (the agent's or the transfer's actions or state do not fit
/// the task), `TDT_STATUS_EPISODE_STATE` (the agent is in an episode: end or abort it
/// first), `TDT_STATUS_NON_FINITE` (a diverged learner). An error before the first step
/// changes nothing; an error later abandons the agent's episode (its earlier updates
/// stay), and `*out_steps` is written only on success.
///
/// # Safety
/// `env`, `agent` must be NULL or live handles; `transfer` NULL or a live handle;
/// `out_steps` must be valid for one write (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_mountain_car_run_episode(
    env: *mut tdt_mountain_car,
    agent: *mut tdt_agent,
    transfer: *mut tdt_transfer,
    out_steps: *mut u32,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises live handles or NULL.
        let env = unsafe { handle_mut("env", env) }?;
        // Safety: as above.
        let agent = unsafe { handle_mut("agent", agent) }?;
        // Safety: as above.
        let transfer = unsafe { optional_handle_mut("transfer", transfer) }?;
        let out = Out::new("out_steps", out_steps)?;
        let steps = env.run_episode(agent, transfer)?;
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(steps) };
        Ok(())
    })
}

/// Applies `action` for one step, writes the state reached into `out_state` and the
/// reward and episode end into `*out_transition`.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_LENGTH_MISMATCH`,
/// `TDT_STATUS_UNKNOWN_ACTION`, `TDT_STATUS_EPISODE_STATE` (the episode ended: reset
/// first). On error the task is unchanged.
///
/// # Safety
/// `env` must be NULL or a live handle; `out_state` valid for `state_len` writes;
/// `out_transition` must be valid for one write (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_mountain_car_step(
    env: *mut tdt_mountain_car,
    action: u32,
    out_state: *mut f64,
    state_len: usize,
    out_transition: *mut tdt_mc_transition,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let env = unsafe { handle_mut("env", env) }?;
        // Safety: the caller promises a valid array.
        let out = unsafe { output("out_state", out_state, state_len) }?;
        let transition = Out::new("out_transition", out_transition)?;
        check(env.state_len(), out.len())?;
        let a = index(action);
        let (reward, terminated, truncated) = match &mut env.env {
            Env::D2(e) => {
                let t = e.step(a)?;
                out.copy_from_slice(&t.observation);
                (t.reward, t.terminated, t.truncated)
            }
            Env::D3(e) => {
                let t = e.step(a)?;
                out.copy_from_slice(&t.observation);
                (t.reward, t.terminated, t.truncated)
            }
        };
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe {
            transition.set(tdt_mc_transition {
                reward,
                terminated,
                truncated,
            })
        };
        Ok(())
    })
}

/// Writes the current state into `out_state`.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_LENGTH_MISMATCH`.
///
/// # Safety
/// `env` must be NULL or a live handle; `out_state` valid for `state_len` writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_mountain_car_state(
    env: *const tdt_mountain_car,
    out_state: *mut f64,
    state_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let env = unsafe { handle("env", env) }?;
        // Safety: the caller promises a valid array.
        let out = unsafe { output("out_state", out_state, state_len) }?;
        env.state(out)
    })
}

/// Stores the steps taken in this episode in `*out`.
///
/// # Safety
/// `env` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_mountain_car_steps(
    env: *const tdt_mountain_car,
    out: *mut u32,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let env = unsafe { handle("env", env) }?;
        let out = Out::new("out", out)?;
        let steps = match &env.env {
            Env::D2(e) => e.steps(),
            Env::D3(e) => e.steps(),
        };
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(steps) };
        Ok(())
    })
}

/// Writes `state` in tile units into `out` (positions / `TDT_MC_POSITION_TILE_WIDTH`,
/// velocities / `TDT_MC_VELOCITY_TILE_WIDTH`): the floats to give
/// `tdt_action_tiles_hashed`.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_LENGTH_MISMATCH`,
/// `TDT_STATUS_NON_FINITE`.
///
/// # Safety
/// `env` must be NULL or a live handle; the arrays valid for their lengths.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_mountain_car_tile_inputs(
    env: *const tdt_mountain_car,
    state: *const f64,
    state_len: usize,
    out: *mut f64,
    out_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let env = unsafe { handle("env", env) }?;
        // Safety: the caller promises valid arrays.
        let state = unsafe { input("state", state, state_len) }?;
        // Safety: as above.
        let out = unsafe { output("out", out, out_len) }?;
        check(env.state_len(), state.len())?;
        check(env.state_len(), out.len())?;
        if !state.iter().all(|x| x.is_finite()) {
            return Err(tdt_core::Error::NonFinite { what: "state" }.into());
        }
        match env.env {
            Env::D2(_) => out.copy_from_slice(&MountainCar2D::tile_inputs([state[0], state[1]])),
            Env::D3(_) => out.copy_from_slice(&MountainCar3D::tile_inputs([
                state[0], state[1], state[2], state[3],
            ])),
        }
        Ok(())
    })
}

/// Writes the observation box of the task into `out_low` and `out_high` (`n` values
/// each, the state's length): for Mountain Car 2D positions in [−1.2, 0.6] and
/// velocities in [−0.07, 0.07] (`td_transfer::mountain_car::MountainCar2D::
/// observation_box`), the box to give `tdt_agent_set_observation_box` when training a
/// source.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_LENGTH_MISMATCH`,
/// `TDT_STATUS_INVALID_PARAMETER` (Mountain Car 3D: the core declares a box only for the
/// source task, 2D). On error nothing is written.
///
/// # Safety
/// `env` must be NULL or a live handle; the arrays valid for `n` writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_mountain_car_observation_box(
    env: *const tdt_mountain_car,
    out_low: *mut f64,
    out_high: *mut f64,
    n: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let env = unsafe { handle("env", env) }?;
        // Safety: the caller promises valid arrays.
        let low = unsafe { output("out_low", out_low, n) }?;
        // Safety: as above.
        let high = unsafe { output("out_high", out_high, n) }?;
        check(env.state_len(), n)?;
        let Env::D2(_) = env.env else {
            return Err(Fail::new(
                tdt_status::InvalidParameter,
                format_args!("the core declares an observation box for Mountain Car 2D only"),
            ));
        };
        let b = MountainCar2D::observation_box();
        low.copy_from_slice(b.low());
        high.copy_from_slice(b.high());
        Ok(())
    })
}
