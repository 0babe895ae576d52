//! Sarsa(λ) agents that own their weights and their random number generator.

use crate::boundary::{
    Out, free_handle, guard, handle, handle_mut, input, into_handle, optional_input, output, path,
    try_vec,
};
use crate::io;
use crate::status::{Fail, tdt_status};
use core::ffi::c_char;
use rand_core::SeedableRng;
use std::borrow::Cow;
use tdt_core::policy::epsilon_greedy;
use tdt_core::qfunction::{MAX_INPUTS, QMeta, TileLayout};
use tdt_core::recognition::{ObservationBox, VisitMap, VisitRecorder};
use tdt_core::snapshot::{self, Extras};
use tdt_core::traces::Traces;
use tdt_core::{Observation, SarsaConfig, SarsaLambda, Xoshiro256PlusPlus};

/// Live-trace capacity of an agent (that of the Rust experiments). An agent's lazy traces
/// never evict: `tiles_per_action` times the trace lifetime (the decisions until
/// `(λγ)^k < min_trace`: 90 for the paper's Mountain Car settings, 1 for λ = 0) must fit.
pub const TDT_TRACE_CAPACITY: usize = 2048;

/// The most actions an agent may have.
pub const TDT_MAX_ACTIONS: usize = 16;

/// The most state variables a snapshot (and a frozen source) may have.
pub const TDT_MAX_INPUTS: usize = 32;

/// Snapshot layout: all state variables tiled together, ints `[action]`.
pub const TDT_LAYOUT_JOINT: u32 = 0;
/// Snapshot layout: each state variable tiled alone, ints `[action, variable]`.
pub const TDT_LAYOUT_PER_VARIABLE: u32 = 1;

/// Settings of a Sarsa(λ) agent. `tdt_sarsa_config_init` fills in the paper's Mountain
/// Car settings.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct tdt_sarsa_config {
    /// Number of actions, `1..=TDT_MAX_ACTIONS`.
    pub num_actions: u32,
    /// Active tiles per action `n ≥ 1` (the number of tilings of a joint tiling).
    pub tiles_per_action: u32,
    /// Step size α > 0 (finite); each weight moves by `α / n · δ · e`.
    pub alpha: f64,
    /// Trace decay λ in `[0, 1]`.
    pub lambda: f64,
    /// Discount γ per time step in `[0, 1]`.
    pub gamma: f64,
    /// Initial exploration rate ε in `[0, 1]`.
    pub epsilon: f64,
    /// Factor in `[0, 1]` applied to ε at the end of every episode.
    pub epsilon_decay: f64,
    /// Traces below this value, in `(0, 1]`, are dropped.
    pub min_trace: f64,
    /// log2 of the number of weights, `1..=32` (the agent allocates `2^table_bits`
    /// doubles and as many `uint32_t`).
    pub table_bits: u32,
    /// Seed of the agent's xoshiro256++ generator (seeded through SplitMix64, as the
    /// core's `Xoshiro256PlusPlus::seed_from_u64`).
    pub seed: u64,
}

/// The core's default learner: lazy traces.
type Learner = SarsaLambda<Vec<f64>, Vec<u32>, TDT_TRACE_CAPACITY>;

/// A Sarsa(λ) agent: its weights, traces and random number generator. Create with
/// `tdt_agent_new`, free with `tdt_agent_free`. Not thread-safe: use one handle from one
/// thread at a time.
pub struct tdt_agent {
    learner: Learner,
    pub(crate) rng: Xoshiro256PlusPlus,
    table_bits: u32,
    /// Off: decisions are drawn from the policy and nothing is learned
    /// (`tdt_agent_set_learning`).
    learning: bool,
    /// The tile coder set by `tdt_agent_set_tile_coder`, used by the `_described` saves
    /// and checked by loads.
    coder: Option<QMeta>,
    /// The tiles of the actions taken while learning, once `tdt_agent_record_visits`
    /// turned recording on; saved with the snapshot.
    visits: Option<VisitMap<Vec<u8>>>,
    /// Whether decisions are recorded into `visits`.
    recording: bool,
    /// The task's observation box from `tdt_agent_set_observation_box`; saved with the
    /// snapshot.
    observation_box: Option<ObservationBox>,
}

/// Where an agent's decisions are recorded: its visit map while recording, else nowhere.
#[derive(Debug)]
pub(crate) struct AgentVisits<'a>(Option<&'a mut VisitMap<Vec<u8>>>);

impl VisitRecorder for AgentVisits<'_> {
    fn fits(&self, tiles: &[u32]) -> Result<(), tdt_core::Error> {
        self.0.as_ref().map_or(Ok(()), |v| v.fits(tiles))
    }
    fn record(&mut self, tiles: &[u32]) {
        if let Some(v) = &mut self.0 {
            v.record(tiles);
        }
    }
}

impl core::fmt::Debug for tdt_agent {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("tdt_agent")
            .field("config", self.learner.config())
            .field("table_bits", &self.table_bits)
            .field("episodes", &self.learner.episodes())
            .finish_non_exhaustive()
    }
}

fn core_config(c: &tdt_sarsa_config) -> SarsaConfig {
    SarsaConfig {
        num_actions: c.num_actions as usize,
        tiles_per_action: c.tiles_per_action as usize,
        alpha: c.alpha,
        lambda: c.lambda,
        gamma: c.gamma,
        epsilon: c.epsilon,
        epsilon_decay: c.epsilon_decay,
        min_trace: c.min_trace,
    }
}

fn table_len(bits: u32) -> Result<usize, Fail> {
    if (1..=32).contains(&bits) {
        1usize.checked_shl(bits).ok_or_else(|| {
            Fail::new(
                tdt_status::OutOfMemory,
                format_args!("2^{bits} weights do not fit this platform"),
            )
        })
    } else {
        Err(Fail::new(
            tdt_status::InvalidParameter,
            format_args!("parameter `table_bits` is invalid: expected 1..=32"),
        ))
    }
}

impl tdt_agent {
    /// The learner, its generator, log2 of its table size and its visit recorder, for
    /// the episode runner (which learns, so it refuses an agent whose learning is off).
    pub(crate) fn parts(
        &mut self,
    ) -> Result<(&mut Learner, &mut Xoshiro256PlusPlus, u32, AgentVisits<'_>), Fail> {
        if !self.learning {
            return Err(Fail::new(
                tdt_status::InvalidParameter,
                format_args!("the agent's learning is off (tdt_agent_set_learning)"),
            ));
        }
        let visits = AgentVisits(self.visits.as_mut().filter(|_| self.recording));
        Ok((&mut self.learner, &mut self.rng, self.table_bits, visits))
    }

    /// A learning decision on `features`: `decide` gives the learner's action, whose
    /// tiles are then recorded while recording is on. A tile outside the table fails
    /// before the learner is asked.
    fn decide(
        &mut self,
        features: &[u32],
        decide: impl FnOnce(&mut Learner, &mut Xoshiro256PlusPlus) -> Result<usize, tdt_core::Error>,
    ) -> Result<u32, Fail> {
        let n = self.learner.config().tiles_per_action;
        let mut visits = AgentVisits(self.visits.as_mut().filter(|_| self.recording));
        visits.fits(features)?;
        let action = decide(&mut self.learner, &mut self.rng)?;
        if let Some(tiles) = features.get(action * n..(action + 1) * n) {
            visits.record(tiles);
        }
        Ok(action as u32)
    }

    /// What the agent's snapshot carries besides the weights: the observation box (which
    /// must have one range per variable of `meta`) and the visits, when set.
    fn extras(&self, meta: &QMeta) -> Result<Extras<'_>, Fail> {
        if let Some(b) = &self.observation_box
            && b.len() != meta.num_inputs as usize
        {
            return Err(Fail::new(
                tdt_status::InvalidParameter,
                format_args!(
                    "the observation box has {} variables, the tile coder {}",
                    b.len(),
                    meta.num_inputs
                ),
            ));
        }
        Ok(Extras {
            observation_box: self.observation_box.as_ref(),
            visits: self.visits.as_ref().map(VisitMap::as_bytes),
        })
    }

    /// The snapshot's length in bytes with the agent's extras.
    fn snapshot_len(&self, meta: &QMeta) -> Result<usize, Fail> {
        Ok(snapshot::encoded_len_with(meta, self.extras(meta)?))
    }

    /// Writes the snapshot with the agent's extras into `buf`, which must hold
    /// [`tdt_agent::snapshot_len`] bytes; returns the length written.
    fn save_into(&self, meta: &QMeta, buf: &mut [u8]) -> Result<usize, Fail> {
        let extras = self.extras(meta)?;
        let needed = snapshot::encoded_len_with(meta, extras);
        if buf.len() < needed {
            return Err(Fail::new(
                tdt_status::BufferTooSmall,
                format_args!(
                    "output buffer has {} bytes, the snapshot needs {needed}",
                    buf.len()
                ),
            ));
        }
        Ok(snapshot::encode_with(
            meta,
            &self.current_weights()?,
            extras,
            buf,
        )?)
    }

    /// An action drawn ε-greedily from the combined values of `obs`, without learning.
    fn act(&mut self, obs: Observation<'_>, epsilon: f64) -> Result<u32, Fail> {
        let mut q = [0.0; TDT_MAX_ACTIONS];
        let q = &mut q[..self.learner.config().num_actions];
        self.learner.q_values(obs, q)?;
        Ok(epsilon_greedy(q, epsilon, &mut self.rng) as u32)
    }

    /// The tile coder set by `tdt_agent_set_tile_coder`.
    fn coder(&self) -> Result<QMeta, Fail> {
        self.coder.ok_or_else(|| {
            Fail::new(
                tdt_status::EpisodeState,
                format_args!("no tile coder described: call tdt_agent_set_tile_coder first"),
            )
        })
    }

    fn build(config: SarsaConfig, weights: Option<Vec<f64>>, bits: u32) -> Result<Learner, Fail> {
        config.validate()?;
        let len = table_len(bits)?;
        let positions = try_vec("trace positions", 0u32, len)?;
        Ok(match weights {
            Some(w) => SarsaLambda::with_weights(config, w, positions)?,
            None => SarsaLambda::new(config, try_vec("weights", 0.0, len)?, positions)?,
        })
    }

    /// The snapshot description of this agent's Q-function with the given tile coder.
    fn meta(&self, layout: u32, num_tilings: u32, widths: &[f64]) -> Result<QMeta, Fail> {
        let layout = match layout {
            TDT_LAYOUT_JOINT => TileLayout::Joint,
            TDT_LAYOUT_PER_VARIABLE => TileLayout::PerVariable,
            _ => {
                return Err(Fail::new(
                    tdt_status::InvalidParameter,
                    format_args!(
                        "layout {layout} is neither TDT_LAYOUT_JOINT nor TDT_LAYOUT_PER_VARIABLE"
                    ),
                ));
            }
        };
        if widths.is_empty() || widths.len() > MAX_INPUTS {
            return Err(Fail::new(
                tdt_status::InvalidParameter,
                format_args!("{} tile widths: expected 1..=TDT_MAX_INPUTS", widths.len()),
            ));
        }
        let mut tile_widths = [1.0; MAX_INPUTS];
        tile_widths[..widths.len()].copy_from_slice(widths);
        let meta = QMeta {
            num_actions: self.learner.config().num_actions as u32,
            num_tilings,
            layout,
            hash_bits: self.table_bits,
            num_inputs: widths.len() as u32,
            tile_widths,
        };
        meta.validate().map_err(|e| {
            Fail::new(
                tdt_status::InvalidParameter,
                format_args!("tile coder description: {e}"),
            )
        })?;
        if meta.tiles_per_action() != self.learner.config().tiles_per_action {
            return Err(Fail::new(
                tdt_status::InvalidParameter,
                format_args!(
                    "the tile coder has {} tiles per action, the agent {}",
                    meta.tiles_per_action(),
                    self.learner.config().tiles_per_action
                ),
            ));
        }
        Ok(meta)
    }

    fn encode(&self, meta: &QMeta) -> Result<Vec<u8>, Fail> {
        let mut bytes = try_vec("snapshot", 0u8, self.snapshot_len(meta)?)?;
        self.save_into(meta, &mut bytes)?;
        Ok(bytes)
    }

    /// The weights with every update so far: the stored ones between episodes, and in an
    /// episode a copy with the pending updates of the lazy traces applied.
    fn current_weights(&self) -> Result<Cow<'_, [f64]>, Fail> {
        let stored = self.learner.q_function().weights();
        if !self.learner.in_episode() {
            return Ok(Cow::Borrowed(stored));
        }
        let mut weights = try_vec("weights", 0.0, stored.len())?;
        self.learner.current_weights(&mut weights)?;
        Ok(Cow::Owned(weights))
    }

    /// Replaces the weights with those of the snapshot `bytes`, or changes nothing.
    fn load(&mut self, bytes: &[u8]) -> Result<(), Fail> {
        if self.learner.in_episode() {
            return Err(Fail::new(
                tdt_status::EpisodeState,
                format_args!("wrong episode phase: end the running episode before loading"),
            ));
        }
        let meta = snapshot::decode_meta(bytes)?;
        let config = *self.learner.config();
        if meta.num_actions as usize != config.num_actions
            || meta.hash_bits != self.table_bits
            || meta.tiles_per_action() != config.tiles_per_action
        {
            return Err(Fail::new(
                tdt_status::SnapshotMismatch,
                format_args!(
                    "snapshot has {} actions, {} tiles per action and 2^{} weights; the agent {}, {} and 2^{}",
                    meta.num_actions,
                    meta.tiles_per_action(),
                    meta.hash_bits,
                    config.num_actions,
                    config.tiles_per_action,
                    self.table_bits
                ),
            ));
        }
        if let Some(coder) = self.coder
            && coder != meta
        {
            return Err(Fail::new(
                tdt_status::SnapshotMismatch,
                format_args!(
                    "the snapshot's tile coder (layout, tilings or widths) is not the one set with tdt_agent_set_tile_coder"
                ),
            ));
        }
        let mut weights = try_vec("weights", 0.0, meta.num_weights())?;
        snapshot::decode_weights(bytes, &mut weights)?;
        let epsilon = self.learner.epsilon();
        let mut learner = Self::build(config, Some(weights), self.table_bits)?;
        learner.set_epsilon(epsilon)?;
        self.learner = learner;
        Ok(())
    }
}

fn observation<'a>(features: &'a [u32], offsets: Option<&'a [f64]>) -> Observation<'a> {
    let obs = Observation::new(features);
    match offsets {
        Some(o) => obs.with_offset(o),
        None => obs,
    }
}

/// Fills `*out` with the paper's Mountain Car settings for `num_actions` actions and
/// `tiles_per_action` tiles (§5.1: α = 0.5, λ = 0.95, γ = 1, ε = 0.1 decayed ×0.99 per
/// episode, minimum trace 0.01), `table_bits` 20 and seed 0. The values are not checked
/// here; `tdt_agent_new` checks them.
///
/// Errors: `TDT_STATUS_NULL_POINTER`.
///
/// # Safety
/// `out` must be valid for one write (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_sarsa_config_init(
    num_actions: u32,
    tiles_per_action: u32,
    out: *mut tdt_sarsa_config,
) -> tdt_status {
    guard(|| {
        let out = Out::new("out", out)?;
        let c = SarsaConfig::new(num_actions as usize, tiles_per_action as usize);
        let config = tdt_sarsa_config {
            num_actions,
            tiles_per_action,
            alpha: c.alpha,
            lambda: c.lambda,
            gamma: c.gamma,
            epsilon: c.epsilon,
            epsilon_decay: c.epsilon_decay,
            min_trace: c.min_trace,
            table_bits: 20,
            seed: 0,
        };
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(config) };
        Ok(())
    })
}

/// Creates an agent with all-zero weights and stores it in `*out_agent`.
///
/// The agent updates its weights lazily (the core's default learner): a step costs
/// O(active tiles + trace lifetime) and gives the eager reference's values up to rounding.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` (a field out of its
/// range, named in the last error; also settings whose traces do not fit: a trace
/// lifetime above 512 decisions, as for λγ = 1, or `tiles_per_action` times the lifetime
/// above `TDT_TRACE_CAPACITY`), `TDT_STATUS_OUT_OF_MEMORY`. On error `*out_agent` is not
/// written.
///
/// # Safety
/// `config` must be valid for one read (NULL is `TDT_STATUS_NULL_POINTER`); `out_agent`
/// must be valid for one write (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_new(
    config: *const tdt_sarsa_config,
    out_agent: *mut *mut tdt_agent,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a valid config.
        let config = unsafe { handle("config", config) }?;
        let out = Out::new("out_agent", out_agent)?;
        let learner = tdt_agent::build(core_config(config), None, config.table_bits)?;
        let agent = tdt_agent {
            learner,
            rng: Xoshiro256PlusPlus::seed_from_u64(config.seed),
            table_bits: config.table_bits,
            learning: true,
            coder: None,
            visits: None,
            recording: false,
            observation_box: None,
        };
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(into_handle(agent)) };
        Ok(())
    })
}

/// Frees an agent. NULL does nothing.
///
/// # Safety
/// `agent` must be NULL or a handle from `tdt_agent_new` that was not freed yet.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_free(agent: *mut tdt_agent) {
    // Safety: the caller's promise is passed on.
    unsafe { free_handle(agent) }
}

/// Starts an episode and stores the action to execute in `*out_action`.
///
/// `features` holds `num_actions · tiles_per_action` tile indices, action-major (see
/// `tdt_action_tiles_hashed`). `offsets` is NULL or `num_actions` values added to every
/// action's Q (a transfer method's offsets, from `tdt_transfer_offsets`); `n_offsets` is
/// ignored when it is NULL.
///
/// With learning off (`tdt_agent_set_learning`) the action is drawn ε-greedily from the
/// current values and no episode is started or needed (the same holds for `_step`,
/// `_truncate_episode` and `_end_episode`, which then learn nothing).
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_EPISODE_STATE` (an episode is running),
/// `TDT_STATUS_LENGTH_MISMATCH`, `TDT_STATUS_INVALID_PARAMETER` (a tile index outside the
/// table), `TDT_STATUS_NON_FINITE` (an offset). On error the agent is unchanged.
///
/// # Safety
/// `agent` must be NULL or a live handle; the arrays valid for their lengths;
/// `out_action` must be valid for one write (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_start_episode(
    agent: *mut tdt_agent,
    features: *const u32,
    n_features: usize,
    offsets: *const f64,
    n_offsets: usize,
    out_action: *mut u32,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle_mut("agent", agent) }?;
        // Safety: the caller promises valid arrays.
        let features = unsafe { input("features", features, n_features) }?;
        // Safety: as above.
        let offsets = unsafe { optional_input("offsets", offsets, n_offsets) }?;
        let out = Out::new("out_action", out_action)?;
        let obs = observation(features, offsets);
        let action = if agent.learning {
            agent.decide(features, |l, rng| l.start_episode(obs, rng))?
        } else {
            agent.act(obs, agent.learner.epsilon())?
        };
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(action) };
        Ok(())
    })
}

/// Learns from `reward`, accumulated over `duration ≥ 1` time steps since the last
/// decision, in the non-terminal state described by `features` (and `offsets`, as in
/// `tdt_agent_start_episode`), and stores the next action in `*out_action`.
///
/// Errors: as `tdt_agent_start_episode`, with `TDT_STATUS_EPISODE_STATE` outside an
/// episode, `TDT_STATUS_NON_FINITE` for a NaN or infinite reward,
/// `TDT_STATUS_INVALID_PARAMETER` for a duration of 0 and `TDT_STATUS_WEIGHT_OVERFLOW`
/// when the update would take a weight beyond `DBL_MAX / (2 · tiles_per_action)` (the
/// range in which every Q stays finite; rewards near `DBL_MAX` do that). On error the
/// agent is unchanged (the generator may have made its draw).
///
/// # Safety
/// As `tdt_agent_start_episode`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_step(
    agent: *mut tdt_agent,
    reward: f64,
    duration: u32,
    features: *const u32,
    n_features: usize,
    offsets: *const f64,
    n_offsets: usize,
    out_action: *mut u32,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle_mut("agent", agent) }?;
        // Safety: the caller promises valid arrays.
        let features = unsafe { input("features", features, n_features) }?;
        // Safety: as above.
        let offsets = unsafe { optional_input("offsets", offsets, n_offsets) }?;
        let out = Out::new("out_action", out_action)?;
        let obs = observation(features, offsets);
        let action = if agent.learning {
            agent.decide(features, |l, rng| l.step(reward, duration, obs, rng))?
        } else {
            agent.act(obs, agent.learner.epsilon())?
        };
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(action) };
        Ok(())
    })
}

/// Ends the episode in a terminal state (no bootstrap): learns from
/// `δ = reward − Q(s₀, a₀)` and decays ε.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_EPISODE_STATE` (no episode),
/// `TDT_STATUS_NON_FINITE`, `TDT_STATUS_WEIGHT_OVERFLOW` (as `tdt_agent_step`; the episode
/// keeps running). On error the agent is unchanged.
///
/// # Safety
/// `agent` must be NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_end_episode(agent: *mut tdt_agent, reward: f64) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle_mut("agent", agent) }?;
        if agent.learning {
            agent.learner.end_episode(reward)?;
        }
        Ok(())
    })
}

/// Ends the episode because of a time limit in the non-terminal state described by
/// `features` (and `offsets`): it still bootstraps from that state, drawing the next
/// action from the policy as `tdt_agent_step` would (the same random draws), then decays
/// ε. The drawn action is not executed and not returned.
///
/// Errors: as `tdt_agent_step`. On error the agent is unchanged.
///
/// # Safety
/// `agent` must be NULL or a live handle; the arrays valid for their lengths.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_truncate_episode(
    agent: *mut tdt_agent,
    reward: f64,
    duration: u32,
    features: *const u32,
    n_features: usize,
    offsets: *const f64,
    n_offsets: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle_mut("agent", agent) }?;
        // Safety: the caller promises valid arrays.
        let features = unsafe { input("features", features, n_features) }?;
        // Safety: as above.
        let offsets = unsafe { optional_input("offsets", offsets, n_offsets) }?;
        let obs = observation(features, offsets);
        if agent.learning {
            agent
                .learner
                .truncate_episode(reward, duration, obs, &mut agent.rng)?;
        } else {
            agent.learner.q_values(
                obs,
                &mut [0.0; TDT_MAX_ACTIONS][..agent.learner.config().num_actions],
            )?;
        }
        Ok(())
    })
}

/// Abandons the running episode without learning (ε is not decayed). Does nothing outside
/// an episode.
///
/// Errors: `TDT_STATUS_NULL_POINTER`.
///
/// # Safety
/// `agent` must be NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_abort_episode(agent: *mut tdt_agent) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle_mut("agent", agent) }?;
        agent.learner.abort_episode();
        Ok(())
    })
}

/// Writes `Q(s, a) + offset_a` for every action into `out` (`out_len == num_actions`).
///
/// Errors: as `tdt_agent_start_episode` (without the episode check).
///
/// # Safety
/// `agent` must be NULL or a live handle; the arrays valid for their lengths.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_q_values(
    agent: *const tdt_agent,
    features: *const u32,
    n_features: usize,
    offsets: *const f64,
    n_offsets: usize,
    out: *mut f64,
    out_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle("agent", agent) }?;
        // Safety: the caller promises valid arrays.
        let features = unsafe { input("features", features, n_features) }?;
        // Safety: as above.
        let offsets = unsafe { optional_input("offsets", offsets, n_offsets) }?;
        // Safety: as above.
        let out = unsafe { output("out", out, out_len) }?;
        agent
            .learner
            .q_values(observation(features, offsets), out)?;
        Ok(())
    })
}

/// Stores the current exploration rate ε in `*out`.
///
/// # Safety
/// `agent` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_epsilon(agent: *const tdt_agent, out: *mut f64) -> tdt_status {
    // Safety: the caller's promises are passed on.
    unsafe { getter(agent, out, |a| a.learner.epsilon()) }
}

/// Stores the number of episodes ended (terminated or truncated) in `*out`.
///
/// # Safety
/// `agent` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_episodes(agent: *const tdt_agent, out: *mut u64) -> tdt_status {
    // Safety: the caller's promises are passed on.
    unsafe { getter(agent, out, |a| a.learner.episodes()) }
}

/// Stores the number of times the trace list was full and evicted a trace in `*out`:
/// always 0, since `tdt_agent_new` refuses settings whose traces could not fit.
///
/// # Safety
/// `agent` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_evictions(agent: *const tdt_agent, out: *mut u64) -> tdt_status {
    // Safety: the caller's promises are passed on.
    unsafe { getter(agent, out, |a| a.learner.traces().evictions()) }
}

/// Stores the number of weights, `2^table_bits`, in `*out`.
///
/// # Safety
/// `agent` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_num_weights(
    agent: *const tdt_agent,
    out: *mut usize,
) -> tdt_status {
    // Safety: the caller's promises are passed on.
    unsafe { getter(agent, out, |a| a.learner.q_function().weights().len()) }
}

/// Copies the weights, with every update so far (mid-episode too), into `out` (`out_len`
/// must be the number of weights).
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_LENGTH_MISMATCH`.
///
/// # Safety
/// `agent` must be NULL or a live handle; `out` valid for `out_len` writes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_weights(
    agent: *const tdt_agent,
    out: *mut f64,
    out_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle("agent", agent) }?;
        // Safety: the caller promises a valid array.
        let out = unsafe { output("out", out, out_len) }?;
        agent.learner.current_weights(out)?;
        Ok(())
    })
}

/// Stores in `*out_len` the size in bytes of the agent's snapshot with the tile coder
/// described by `layout` (`TDT_LAYOUT_JOINT` or `TDT_LAYOUT_PER_VARIABLE`),
/// `num_tilings` and one tile width per state variable (`tile_widths`, `n_inputs` in
/// `1..=TDT_MAX_INPUTS`, each finite and > 0, in the variable's own unit).
///
/// The snapshot is format version 1 unless the agent has an observation box
/// (`tdt_agent_set_observation_box`) or a visit map (`tdt_agent_record_visits`); then it
/// is version 2 and carries them, so that a source loaded from it
/// (`tdt_source_from_bytes`) can recognize states (`tdt_transfer_set_reading`). Every
/// save function writes the same bytes.
///
/// Errors: `TDT_STATUS_NULL_POINTER`; `TDT_STATUS_INVALID_PARAMETER` for a description out
/// of range, whose tiles per action differ from the agent's, or with another number of
/// state variables than the agent's observation box.
///
/// # Safety
/// `agent` must be NULL or a live handle; `tile_widths` valid for `n_inputs` reads;
/// `out_len` must be valid for one write (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_snapshot_len(
    agent: *const tdt_agent,
    layout: u32,
    num_tilings: u32,
    tile_widths: *const f64,
    n_inputs: usize,
    out_len: *mut usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle("agent", agent) }?;
        // Safety: the caller promises a valid array.
        let widths = unsafe { input("tile_widths", tile_widths, n_inputs) }?;
        let out = Out::new("out_len", out_len)?;
        let meta = agent.meta(layout, num_tilings, widths)?;
        let len = agent.snapshot_len(&meta)?;
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(len) };
        Ok(())
    })
}

/// Writes the agent's Q-function as a snapshot (the core's documented, versioned format
/// `td_transfer::snapshot`, with the tile coder described as in `tdt_agent_snapshot_len`)
/// into `buf` and its length into `*out_len`.
///
/// Errors: those of `tdt_agent_snapshot_len`; `TDT_STATUS_BUFFER_TOO_SMALL` (nothing
/// written) when `buf_len` is less than the snapshot's length.
///
/// # Safety
/// `agent` must be NULL or a live handle; `tile_widths` valid for `n_inputs` reads; `buf`
/// valid for `buf_len` writes; `out_len` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_save(
    agent: *const tdt_agent,
    layout: u32,
    num_tilings: u32,
    tile_widths: *const f64,
    n_inputs: usize,
    buf: *mut u8,
    buf_len: usize,
    out_len: *mut usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle("agent", agent) }?;
        // Safety: the caller promises valid arrays.
        let widths = unsafe { input("tile_widths", tile_widths, n_inputs) }?;
        // Safety: as above.
        let buf = unsafe { output("buf", buf, buf_len) }?;
        let out = Out::new("out_len", out_len)?;
        let meta = agent.meta(layout, num_tilings, widths)?;
        let written = agent.save_into(&meta, buf)?;
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(written) };
        Ok(())
    })
}

/// Writes the agent's snapshot (as `tdt_agent_save`) to the file `path` atomically: a
/// temporary file in the same directory is written, flushed and renamed over `path`, so
/// the file holds the old or the whole new snapshot, never a part.
///
/// Errors: those of `tdt_agent_snapshot_len`; `TDT_STATUS_IO_ERROR`;
/// `TDT_STATUS_OUT_OF_MEMORY`.
///
/// # Safety
/// `agent` must be NULL or a live handle; `tile_widths` valid for `n_inputs` reads; `path`
/// NULL or a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_save_file(
    agent: *const tdt_agent,
    layout: u32,
    num_tilings: u32,
    tile_widths: *const f64,
    n_inputs: usize,
    path: *const c_char,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle("agent", agent) }?;
        // Safety: the caller promises a valid array.
        let widths = unsafe { input("tile_widths", tile_widths, n_inputs) }?;
        // Safety: the caller promises a NUL-terminated string.
        let path = unsafe { self::path("path", path) }?;
        let meta = agent.meta(layout, num_tilings, widths)?;
        io::write_atomic(&path, &agent.encode(&meta)?)
    })
}

/// Replaces the agent's weights with those of the snapshot in `buf` (either format
/// version; a version-2 snapshot's observation box and visits are not loaded into the
/// agent, `tdt_source_from_bytes` reads them). The agent restarts as a new agent with
/// these weights would (traces cleared, episode count 0), except that ε keeps its current
/// value (set by `tdt_agent_set_epsilon` or decayed so far; the snapshot holds no ε); its
/// random number generator and its own visit map and observation box continue.
///
/// Errors: `TDT_STATUS_NULL_POINTER`; `TDT_STATUS_EPISODE_STATE` (an episode is running);
/// `TDT_STATUS_SNAPSHOT_TRUNCATED`, `_CORRUPT`, `_UNSUPPORTED_VERSION`, `_INVALID`;
/// `TDT_STATUS_SNAPSHOT_MISMATCH` (another number of actions, tiles per action or weights);
/// `TDT_STATUS_OUT_OF_MEMORY`. On error the agent is unchanged.
///
/// # Safety
/// `agent` must be NULL or a live handle; `buf` valid for `buf_len` reads.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_load(
    agent: *mut tdt_agent,
    buf: *const u8,
    buf_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle_mut("agent", agent) }?;
        // Safety: the caller promises a valid array.
        let bytes = unsafe { input("buf", buf, buf_len) }?;
        agent.load(bytes)
    })
}

/// `tdt_agent_load` from the file `path`.
///
/// Only a regular file is read, never more than its header declares: the fixed header is
/// checked first, and a file whose size is not the length the header declares is refused
/// before the rest is read.
///
/// Errors: those of `tdt_agent_load`; `TDT_STATUS_IO_ERROR` (also for a path that is not
/// a regular file: a FIFO, a device, a directory; never blocks on one). On error the
/// agent is unchanged.
///
/// # Safety
/// `agent` must be NULL or a live handle; `path` NULL or a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_load_file(
    agent: *mut tdt_agent,
    path: *const c_char,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle_mut("agent", agent) }?;
        // Safety: the caller promises a NUL-terminated string.
        let path = unsafe { self::path("path", path) }?;
        let bytes = io::read_snapshot(&path)?;
        agent.load(&bytes)
    })
}

/// Reads one value of a live agent into `out`.
///
/// # Safety
/// `agent` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
/// Sets the exploration rate ε of the agent's policy to `epsilon` (0 = greedy); it keeps
/// decaying by the configured factor at every episode end. A later load keeps it.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` (outside `[0, 1]`, NaN
/// included; ε is then unchanged).
///
/// # Safety
/// `agent` must be NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_set_epsilon(agent: *mut tdt_agent, epsilon: f64) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle_mut("agent", agent) }?;
        agent.learner.set_epsilon(epsilon)?;
        Ok(())
    })
}

/// Turns learning on or off. Off, `tdt_agent_start_episode` and `tdt_agent_step` draw
/// actions ε-greedily (set ε to 0 for a greedy policy) without changing a weight, and
/// `tdt_agent_end_episode` and `tdt_agent_truncate_episode` do nothing but check their
/// arguments; turning learning off abandons a running episode as `tdt_agent_abort_episode`
/// does. Back on, the next episode starts with `tdt_agent_start_episode`. The episode
/// runners (`tdt_mc_run_episode`, …) refuse an agent whose learning is off. New agents
/// learn.
///
/// Errors: `TDT_STATUS_NULL_POINTER`.
///
/// # Safety
/// `agent` must be NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_set_learning(
    agent: *mut tdt_agent,
    learning: bool,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle_mut("agent", agent) }?;
        if !learning {
            agent.learner.abort_episode();
        }
        agent.learning = learning;
        Ok(())
    })
}

/// Stores in `*out` whether the agent learns (`tdt_agent_set_learning`).
///
/// Errors: `TDT_STATUS_NULL_POINTER`.
///
/// # Safety
/// `agent` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_learning(agent: *const tdt_agent, out: *mut bool) -> tdt_status {
    // Safety: the caller's promises are passed on.
    unsafe { getter(agent, out, |a| a.learning) }
}

/// Stores in `*out_action` a greedy action for the state described by `features` (and
/// `offsets`, as in `tdt_agent_start_episode`): one with the largest combined value, ties
/// broken uniformly at random from the agent's generator. Changes no weight, trace or
/// episode, in any phase.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_LENGTH_MISMATCH`,
/// `TDT_STATUS_INVALID_PARAMETER` (a tile index outside the table),
/// `TDT_STATUS_NON_FINITE` (an offset). On error nothing is written.
///
/// # Safety
/// `agent` must be NULL or a live handle; the arrays valid for their lengths;
/// `out_action` must be valid for one write (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_greedy_action(
    agent: *mut tdt_agent,
    features: *const u32,
    n_features: usize,
    offsets: *const f64,
    n_offsets: usize,
    out_action: *mut u32,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle_mut("agent", agent) }?;
        // Safety: the caller promises valid arrays.
        let features = unsafe { input("features", features, n_features) }?;
        // Safety: as above.
        let offsets = unsafe { optional_input("offsets", offsets, n_offsets) }?;
        let out = Out::new("out_action", out_action)?;
        let action = agent.act(observation(features, offsets), 0.0)?;
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(action) };
        Ok(())
    })
}

/// Describes the agent's tile coder once (as `tdt_agent_save` takes it: a
/// `TDT_LAYOUT_*`, the number of tilings and one width per state variable), so that
/// `tdt_agent_save_described` and `tdt_agent_save_file_described` need no description and
/// every later load must match it (`TDT_STATUS_SNAPSHOT_MISMATCH` otherwise).
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` (as
/// `tdt_agent_snapshot_len`). On error the description is unchanged.
///
/// # Safety
/// `agent` must be NULL or a live handle; `tile_widths` valid for `n_inputs` reads.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_set_tile_coder(
    agent: *mut tdt_agent,
    layout: u32,
    num_tilings: u32,
    tile_widths: *const f64,
    n_inputs: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle_mut("agent", agent) }?;
        // Safety: the caller promises a valid array.
        let widths = unsafe { input("tile_widths", tile_widths, n_inputs) }?;
        agent.coder = Some(agent.meta(layout, num_tilings, widths)?);
        Ok(())
    })
}

/// As `tdt_agent_save` with the tile coder of `tdt_agent_set_tile_coder`; with `buf`
/// NULL and `buf_len` 0 it only stores the length needed in `*out_len`.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_EPISODE_STATE` (no tile coder set),
/// `TDT_STATUS_BUFFER_TOO_SMALL` (nothing written but `*out_len`, the length needed),
/// `TDT_STATUS_OUT_OF_MEMORY`.
///
/// # Safety
/// `agent` must be NULL or a live handle; `buf` valid for `buf_len` writes (NULL with 0);
/// `out_len` must be valid for one write (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_save_described(
    agent: *const tdt_agent,
    buf: *mut u8,
    buf_len: usize,
    out_len: *mut usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle("agent", agent) }?;
        // Safety: the caller promises a valid array.
        let buf = unsafe { output("buf", buf, buf_len) }?;
        let out = Out::new("out_len", out_len)?;
        let meta = agent.coder()?;
        let needed = agent.snapshot_len(&meta)?;
        if buf.len() < needed {
            // Safety: checked by `Out::new`; valid by the caller's promise.
            unsafe { out.set(needed) };
            return Err(Fail::new(
                tdt_status::BufferTooSmall,
                format_args!(
                    "output buffer has {} bytes, the snapshot needs {needed}",
                    buf.len()
                ),
            ));
        }
        let written = agent.save_into(&meta, buf)?;
        // Safety: as above.
        unsafe { out.set(written) };
        Ok(())
    })
}

/// As `tdt_agent_save_file` with the tile coder of `tdt_agent_set_tile_coder`.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_EPISODE_STATE` (no tile coder set),
/// `TDT_STATUS_INVALID_PARAMETER` (a path that is not UTF-8), `TDT_STATUS_IO_ERROR`,
/// `TDT_STATUS_OUT_OF_MEMORY`. The file is replaced atomically, or left as it was.
///
/// # Safety
/// `agent` must be NULL or a live handle; `path` NULL or a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_save_file_described(
    agent: *const tdt_agent,
    path: *const c_char,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle("agent", agent) }?;
        // Safety: the caller promises a NUL-terminated string.
        let path = unsafe { self::path("path", path) }?;
        let meta = agent.coder()?;
        io::write_atomic(&path, &agent.encode(&meta)?)
    })
}

unsafe fn getter<T>(
    agent: *const tdt_agent,
    out: *mut T,
    read: impl FnOnce(&tdt_agent) -> T,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle("agent", agent) }?;
        let out = Out::new("out", out)?;
        let value = read(agent);
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(value) };
        Ok(())
    })
}

/// Turns the recording of visits on or off. While it is on, every learning decision
/// (`tdt_agent_start_episode`, `tdt_agent_step`, and the decisions of
/// `tdt_mountain_car_run_episode`) marks the tiles of the action chosen, the tiles its TD
/// update reaches, in the agent's visit map of `2^table_bits` bits (allocated, all clear,
/// the first time recording is turned on; `2^table_bits / 8` bytes). Off, the map is kept
/// and saved but no longer grows. Decisions with learning off are never recorded. The
/// snapshots of an agent with a visit map carry it (format version 2), for the `visited`
/// recognition of `tdt_transfer_set_reading`; this is the record the Rust experiments
/// keep of a source's training.
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_OUT_OF_MEMORY` (recording stays off).
///
/// # Safety
/// `agent` must be NULL or a live handle.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_record_visits(
    agent: *mut tdt_agent,
    record: bool,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle_mut("agent", agent) }?;
        if record && agent.visits.is_none() {
            let weights = table_len(agent.table_bits)?;
            let bytes = try_vec("visit map", 0u8, VisitMap::<Vec<u8>>::bytes_for(weights))?;
            agent.visits = Some(VisitMap::new(bytes, weights)?);
        }
        agent.recording = record;
        Ok(())
    })
}

/// Stores in `*out` how many of the agent's weights were visited while recording
/// (`tdt_agent_record_visits`; 0 if it never was).
///
/// Errors: `TDT_STATUS_NULL_POINTER`.
///
/// # Safety
/// `agent` must be NULL or a live handle; `out` must be valid for one write (NULL is
/// `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_visited_weights(
    agent: *const tdt_agent,
    out: *mut usize,
) -> tdt_status {
    // Safety: the caller's promises are passed on.
    unsafe { getter(agent, out, |a| a.visits.as_ref().map_or(0, VisitMap::count)) }
}

/// Sets the observation box of the agent's task, variable `i` in
/// `[low[i], high[i]]` in its own units (`n_inputs` in `1..=TDT_MAX_INPUTS`, as many as
/// the tile coder's inputs when saving), which its snapshots then carry (format version
/// 2) for the `in-source-bounds` recognition of `tdt_transfer_set_reading`.
/// `tdt_mountain_car_observation_box` gives Mountain Car 2D's.
///
/// Errors: `TDT_STATUS_NULL_POINTER`; `TDT_STATUS_INVALID_PARAMETER` (no variable or more
/// than `TDT_MAX_INPUTS`, a `low[i] > high[i]`); `TDT_STATUS_NON_FINITE` (a NaN or
/// infinite bound). On error the agent is unchanged.
///
/// # Safety
/// `agent` must be NULL or a live handle; `low` and `high` valid for `n_inputs` reads.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_agent_set_observation_box(
    agent: *mut tdt_agent,
    low: *const f64,
    high: *const f64,
    n_inputs: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a live handle.
        let agent = unsafe { handle_mut("agent", agent) }?;
        // Safety: the caller promises valid arrays.
        let low = unsafe { input("low", low, n_inputs) }?;
        // Safety: as above.
        let high = unsafe { input("high", high, n_inputs) }?;
        agent.observation_box = Some(ObservationBox::new(low, high)?);
        Ok(())
    })
}
