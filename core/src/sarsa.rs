//! Linear Sarsa(λ) with replacing traces, for MDPs and SMDPs, with the trace update done
//! lazily (the default) or eagerly (the reference).
//!
//! # References
//! - R. S. Sutton and A. G. Barto, *Reinforcement Learning: An Introduction*, 1998,
//!   §8.4 and Fig. 8.8 (linear gradient-descent Sarsa(λ) with binary features).
//! - S. P. Singh and R. S. Sutton, "Reinforcement learning with replacing eligibility
//!   traces", Machine Learning 22, 1996.
//! - P. Stone, R. S. Sutton and G. Kuhlmann, "Reinforcement learning for RoboCup-soccer
//!   keepaway", Adaptive Behavior 13(3), 2005 (the SMDP form and the `startEpisode` /
//!   `step` / `endEpisode` interface).

use crate::error::{Error, check_finite, check_len};
use crate::policy::epsilon_greedy;
use crate::qfunction::LinearQ;
use crate::traces::sealed::Update;
use crate::traces::{Lazy, TraceSettings, TraceStrategy, Traces as _};
use core::fmt;
use rand_core::Rng;

/// The most actions an agent may have (Keepaway 6v5 has 6).
pub const MAX_ACTIONS: usize = 16;

/// Sarsa(λ) settings. [`SarsaConfig::new`] gives the paper's Mountain Car 2D settings
/// (§5.1: α = 0.5, λ = 0.95, ε = 0.1 decayed ×0.99 per episode, γ = 1) and a minimum
/// trace of 0.01.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SarsaConfig {
    /// Number of actions, `1..=MAX_ACTIONS`.
    pub num_actions: usize,
    /// Active tiles per action, `n ≥ 1` (14 for the paper's Mountain Car, 32 · variables
    /// for Keepaway).
    pub tiles_per_action: usize,
    /// Step size α in `(0, ∞)`; each weight moves by `α / n · δ · e`.
    pub alpha: f64,
    /// Trace decay λ in `[0, 1]`.
    pub lambda: f64,
    /// Discount γ per time step, in `[0, 1]`; an SMDP step of τ steps discounts by γ^τ.
    pub gamma: f64,
    /// Initial exploration rate ε in `[0, 1]`.
    pub epsilon: f64,
    /// Factor in `[0, 1]` applied to ε at the end of every episode.
    pub epsilon_decay: f64,
    /// Traces below this value, in `(0, 1]`, are dropped.
    pub min_trace: f64,
}

impl SarsaConfig {
    /// The paper's MC2D settings for `num_actions` actions and `tiles_per_action` tiles.
    pub fn new(num_actions: usize, tiles_per_action: usize) -> Self {
        Self {
            num_actions,
            tiles_per_action,
            alpha: 0.5,
            lambda: 0.95,
            gamma: 1.0,
            epsilon: 0.1,
            epsilon_decay: 0.99,
            min_trace: 0.01,
        }
    }

    /// Checks every field against its documented range.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), Error> {
        let unit = |x: f64| (0.0..=1.0).contains(&x);
        let rules: [(bool, &'static str, &'static str); 8] = [
            (
                (1..=MAX_ACTIONS).contains(&self.num_actions),
                "num_actions",
                "1..=MAX_ACTIONS",
            ),
            (self.tiles_per_action >= 1, "tiles_per_action", "at least 1"),
            (
                self.alpha > 0.0 && self.alpha.is_finite(),
                "alpha",
                "a finite value > 0",
            ),
            (unit(self.lambda), "lambda", "0 <= lambda <= 1"),
            (unit(self.gamma), "gamma", "0 <= gamma <= 1"),
            (unit(self.epsilon), "epsilon", "0 <= epsilon <= 1"),
            (
                unit(self.epsilon_decay),
                "epsilon_decay",
                "0 <= epsilon_decay <= 1",
            ),
            (
                self.min_trace > 0.0 && self.min_trace <= 1.0,
                "min_trace",
                "0 < min_trace <= 1",
            ),
        ];
        match rules.iter().find(|(ok, _, _)| !ok) {
            Some(&(_, name, expected)) => Err(Error::InvalidParameter { name, expected }),
            None => Ok(()),
        }
    }
}

/// What the agent sees at a decision point.
#[derive(Debug, Clone, Copy)]
pub struct Observation<'a> {
    /// Active tile indices, action-major: the `n` tiles of action 0, then those of action
    /// 1, and so on (`num_actions · tiles_per_action` values).
    pub features: &'a [u32],
    /// Optional values added to `Q(s, a)` for every action before it is used for action
    /// selection and in the TD error (a transfer method's source values). The offsets do
    /// not learn.
    pub q_offset: Option<&'a [f64]>,
}

impl<'a> Observation<'a> {
    /// An observation without offsets.
    pub fn new(features: &'a [u32]) -> Self {
        Self {
            features,
            q_offset: None,
        }
    }

    /// The same observation with per-action offsets.
    pub fn with_offset(self, q_offset: &'a [f64]) -> Self {
        Self {
            q_offset: Some(q_offset),
            ..self
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Idle,
    /// Acting on `action`, whose combined value at the decision was `q`.
    Acting {
        action: usize,
        q: f64,
    },
}

/// A linear Sarsa(λ) agent with replacing traces that also clear the traces of the other
/// actions' active tiles (the semantics of Sutton's Mountain Car code and the keepaway
/// framework's learner).
///
/// At each decision with features `F(s, ·)` the agent
/// 1. computes `Q(s, b) = Σ_{i ∈ F(s,b)} w_i + offset_b` for every action `b` and picks `a`
///    ε-greedily ([`epsilon_greedy`]);
/// 2. for the previous decision `(s₀, a₀)` taken τ steps earlier with reward `r`, forms
///    `δ = r + γ^τ Q(s, a) − Q(s₀, a₀)` and adds `α/n · δ · e_i` to every weight;
/// 3. recomputes `Q(s, a)` with the new weights (it is the next step's `Q(s₀, a₀)`);
/// 4. multiplies every trace by `γ^τ λ` (dropping those below the minimum), clears the
///    traces of `F(s, b)` for `b ≠ a`, and sets those of `F(s, a)` to 1.
///
/// A terminal end uses `δ = r − Q(s₀, a₀)`; a truncated one (time limit) still
/// bootstraps from the next state. Every call validates its inputs before it changes
/// anything, so an error leaves the agent as it was.
///
/// # Finite weights
/// No update may take a weight beyond `±f64::MAX / (2n)` (`n` tiles per action), so every
/// action value, a sum of `n` weights, stays finite: an update that would (rewards or
/// values near `f64::MAX`) fails with [`Error::WeightOverflow`] before anything changes.
/// The check is a running bound — no weight moves by more than `|α/n · δ|` per update,
/// as traces are at most 1 — so the common case costs one addition and one comparison;
/// only when the bound reaches the limit does the learner compute the exact largest
/// weight after the update, at O(weights).
///
/// # Trace strategy
/// `S` chooses how step 2 is carried out ([`crate::traces`]): [`Lazy`], the default, adds
/// the update to a traced weight only when the weight is read or its trace ends, at
/// O(active tiles + trace lifetime) per step; [`Eager`], the reference, updates every
/// traced weight at every step, at O(live traces). The two keep the same traces bit for
/// bit and learn the same values up to floating-point rounding, so they take the same
/// actions until a rounding difference flips a near-tie. The lazy agent refuses settings
/// for which it could not be exact (see [`Lazy`]); mid-episode its stored weights
/// ([`SarsaLambda::q_function`]) lack the pending updates, which
/// [`SarsaLambda::current_weights`] includes.
///
/// # Storage
/// `W` holds the weights and `P` the trace position map, one `f64` and one `u32` per
/// weight (see [`LinearQ`]); `CAP` bounds the live traces ([`ReplacingTraces`],
/// [`LazyTraces`]).
///
/// [`ReplacingTraces`]: crate::traces::ReplacingTraces
/// [`LazyTraces`]: crate::traces::LazyTraces
/// [`Eager`]: crate::traces::Eager
pub struct SarsaLambda<W, P, const CAP: usize, S = Lazy>
where
    P: AsRef<[u32]> + AsMut<[u32]>,
    S: TraceStrategy,
{
    config: SarsaConfig,
    q: LinearQ<W>,
    traces: S::Traces<P, CAP>,
    epsilon: f64,
    phase: Phase,
    episodes: u64,
    /// An upper bound on the magnitude of every weight (pending updates included).
    peak: f64,
    /// The largest weight magnitude an update may leave: `f64::MAX / (2n)`.
    weight_limit: f64,
}

impl<W, P, const CAP: usize, S> fmt::Debug for SarsaLambda<W, P, CAP, S>
where
    W: fmt::Debug,
    P: AsRef<[u32]> + AsMut<[u32]>,
    S: TraceStrategy,
{
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("SarsaLambda")
            .field("config", &self.config)
            .field("q", &self.q)
            .field("traces", &self.traces)
            .field("epsilon", &self.epsilon)
            .field("phase", &self.phase)
            .field("episodes", &self.episodes)
            .field("peak", &self.peak)
            .finish()
    }
}

impl<W, P, const CAP: usize, S> SarsaLambda<W, P, CAP, S>
where
    W: AsRef<[f64]> + AsMut<[f64]>,
    P: AsRef<[u32]> + AsMut<[u32]>,
    S: TraceStrategy,
{
    /// A new agent with all-zero weights.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a config out of range or an empty table, and for
    /// [`Lazy`] a `CAP` below `tiles_per_action · L` or a lifetime `L` of more than
    /// [`MAX_TRACE_LIFETIME`](crate::traces::MAX_TRACE_LIFETIME) updates (γλ = 1 or nearly); [`Error::LengthMismatch`] if
    /// `positions` and `weights` differ in length.
    pub fn new(config: SarsaConfig, weights: W, positions: P) -> Result<Self, Error> {
        Self::build(config, LinearQ::zeroed(weights)?, positions)
    }

    /// An agent that starts from existing weights (for example loaded from a snapshot).
    ///
    /// # Errors
    /// As [`SarsaLambda::new`], and [`Error::NonFinite`] for a NaN or infinite weight.
    pub fn with_weights(config: SarsaConfig, weights: W, positions: P) -> Result<Self, Error> {
        Self::build(config, LinearQ::from_weights(weights)?, positions)
    }

    fn build(config: SarsaConfig, q: LinearQ<W>, positions: P) -> Result<Self, Error> {
        config.validate()?;
        check_len(
            "trace positions",
            q.weights().len(),
            positions.as_ref().len(),
        )?;
        let peak = q.weights().iter().fold(0.0, |m: f64, w| m.max(w.abs()));
        Ok(Self {
            traces: S::traces(
                TraceSettings {
                    decay: config.gamma * config.lambda,
                    min_trace: config.min_trace,
                    tiles_per_action: config.tiles_per_action,
                },
                positions,
            )?,
            config,
            q,
            epsilon: config.epsilon,
            phase: Phase::Idle,
            episodes: 0,
            peak,
            weight_limit: f64::MAX / (2.0 * config.tiles_per_action as f64),
        })
    }

    /// Starts an episode in the state described by `obs` and returns the action to execute.
    ///
    /// # Errors
    /// [`Error::EpisodeState`] if an episode is running; the input errors of
    /// [`SarsaLambda::q_values`].
    pub fn start_episode<R: Rng + ?Sized>(
        &mut self,
        obs: Observation<'_>,
        rng: &mut R,
    ) -> Result<usize, Error> {
        if self.phase != Phase::Idle {
            return Err(Error::EpisodeState {
                expected: "end the running episode before starting another",
            });
        }
        let mut q = [0.0; MAX_ACTIONS];
        let q = self.combined_values(obs, &mut q)?;
        let action = epsilon_greedy(q, self.epsilon, rng);
        let q_action = q[action];
        self.traces.clear_all(self.q.weights_mut());
        self.commit(obs, action, q_action);
        Ok(action)
    }

    /// Learns from the reward of the running decision and returns the next action.
    ///
    /// `reward` is the reward accumulated since the last decision and `duration` the
    /// number of time steps it took (1 for an MDP; the SMDP's τ, for example keepaway
    /// cycles). `obs` describes the state reached.
    ///
    /// # Errors
    /// [`Error::EpisodeState`] outside an episode; [`Error::NonFinite`] for a non-finite
    /// reward or action value; [`Error::InvalidParameter`] for a duration of 0; the input
    /// errors of [`SarsaLambda::q_values`]; [`Error::WeightOverflow`] if the update would
    /// take a weight out of range (the agent is unchanged; `rng` has made its draw).
    pub fn step<R: Rng + ?Sized>(
        &mut self,
        reward: f64,
        duration: u32,
        obs: Observation<'_>,
        rng: &mut R,
    ) -> Result<usize, Error> {
        let (action, delta, discount) = self.bootstrap(reward, duration, obs, rng)?;
        self.learn(delta, discount * self.config.lambda)?;
        let start = action * self.config.tiles_per_action;
        let tiles = &obs.features[start..start + self.config.tiles_per_action];
        let q_now = self.value_of(tiles) + obs.q_offset.map_or(0.0, |o| o[action]);
        self.commit(obs, action, q_now);
        Ok(action)
    }

    /// Ends the episode in a terminal state: learns from `δ = reward − Q(s₀, a₀)` and
    /// decays ε.
    ///
    /// # Errors
    /// [`Error::EpisodeState`] outside an episode; [`Error::NonFinite`] for a non-finite
    /// reward; [`Error::WeightOverflow`] if the update would take a weight out of range
    /// (the episode is still running, unchanged).
    pub fn end_episode(&mut self, reward: f64) -> Result<(), Error> {
        let q_prev = self.running_q()?;
        check_finite("reward", &[reward])?;
        self.finish(reward - q_prev)
    }

    /// Ends the episode because of a time limit in the non-terminal state `obs`: learns
    /// from `δ = reward + γ^τ Q(s, a) − Q(s₀, a₀)` with `a` drawn from the policy as if
    /// the episode went on (so it consumes the same random draws as [`SarsaLambda::step`]),
    /// then decays ε.
    ///
    /// # Errors
    /// As [`SarsaLambda::step`].
    pub fn truncate_episode<R: Rng + ?Sized>(
        &mut self,
        reward: f64,
        duration: u32,
        obs: Observation<'_>,
        rng: &mut R,
    ) -> Result<(), Error> {
        let (_, delta, _) = self.bootstrap(reward, duration, obs, rng)?;
        self.finish(delta)
    }

    /// Abandons the running episode without learning from its last decision (ε is not
    /// decayed; the updates of the earlier decisions stay). Does nothing outside an
    /// episode.
    pub fn abort_episode(&mut self) {
        self.traces.clear_all(self.q.weights_mut());
        self.phase = Phase::Idle;
    }

    /// Writes the combined values `Q(s, a) + offset_a` of every action into `out`
    /// (always current, pending updates included).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] if `features` is not `num_actions · tiles_per_action`
    /// long, an offset is not `num_actions` long or `out` is not; [`Error::InvalidParameter`]
    /// for a tile index outside the table; [`Error::NonFinite`] for a non-finite offset.
    pub fn q_values(&self, obs: Observation<'_>, out: &mut [f64]) -> Result<(), Error> {
        check_len("q output", self.config.num_actions, out.len())?;
        let mut q = [0.0; MAX_ACTIONS];
        let q = self.combined_values(obs, &mut q)?;
        out.copy_from_slice(q);
        Ok(())
    }

    /// Copies the weights with every update made so far into `out`: the stored weights
    /// plus, for [`Lazy`] in an episode, the pending updates of the live traces.
    /// O(weights + live traces).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `out` has one entry per weight.
    pub fn current_weights(&self, out: &mut [f64]) -> Result<(), Error> {
        let weights = self.q.weights();
        check_len("weight output", weights.len(), out.len())?;
        out.copy_from_slice(weights);
        self.traces.add_pending(out);
        Ok(())
    }

    /// The settings.
    pub fn config(&self) -> &SarsaConfig {
        &self.config
    }

    /// The current exploration rate.
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }

    /// Replaces the current exploration rate (it keeps decaying by `epsilon_decay` at
    /// every episode end), for example 0 for a frozen, greedy policy.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] unless `0 ≤ epsilon ≤ 1` (NaN included); the rate is
    /// then unchanged.
    pub fn set_epsilon(&mut self, epsilon: f64) -> Result<(), Error> {
        if !(0.0..=1.0).contains(&epsilon) {
            return Err(Error::InvalidParameter {
                name: "epsilon",
                expected: "0 <= epsilon <= 1",
            });
        }
        self.epsilon = epsilon;
        Ok(())
    }

    /// Episodes ended so far (terminated or truncated).
    pub fn episodes(&self) -> u64 {
        self.episodes
    }

    /// Whether an episode is running.
    pub fn in_episode(&self) -> bool {
        self.phase != Phase::Idle
    }

    /// The action-value function with the weights as stored: every update is included
    /// between episodes and always for [`crate::traces::Eager`]; in an episode of a [`Lazy`] agent the
    /// live traces' pending updates are not (see [`SarsaLambda::current_weights`]).
    pub fn q_function(&self) -> &LinearQ<W> {
        &self.q
    }

    /// The eligibility traces (read them through [`crate::traces::Traces`]).
    pub fn traces(&self) -> &S::Traces<P, CAP> {
        &self.traces
    }

    /// Validates a non-terminal transition, picks the next action and returns it with the
    /// TD error `r + γ^τ Q(s, a) − Q(s₀, a₀)` and the discount `γ^τ`.
    fn bootstrap<R: Rng + ?Sized>(
        &self,
        reward: f64,
        duration: u32,
        obs: Observation<'_>,
        rng: &mut R,
    ) -> Result<(usize, f64, f64), Error> {
        let q_prev = self.running_q()?;
        let discount = self.discount(reward, duration)?;
        self.traces.check_decay(discount * self.config.lambda)?;
        let mut q = [0.0; MAX_ACTIONS];
        let q = self.combined_values(obs, &mut q)?;
        let action = epsilon_greedy(q, self.epsilon, rng);
        Ok((action, reward + discount * q[action] - q_prev, discount))
    }

    fn running_q(&self) -> Result<f64, Error> {
        match self.phase {
            Phase::Acting { q, .. } => Ok(q),
            Phase::Idle => Err(Error::EpisodeState {
                expected: "start_episode before step or end",
            }),
        }
    }

    fn discount(&self, reward: f64, duration: u32) -> Result<f64, Error> {
        check_finite("reward", &[reward])?;
        match duration {
            0 => Err(Error::InvalidParameter {
                name: "duration",
                expected: "at least 1 time step",
            }),
            1 => Ok(self.config.gamma),
            _ => Ok(libm::pow(self.config.gamma, f64::from(duration))),
        }
    }

    /// The current value of `tiles` (indices already checked).
    #[inline]
    fn value_of(&self, tiles: &[u32]) -> f64 {
        let w = self.q.weights();
        tiles.iter().map(|&t| self.traces.read(w, t)).sum()
    }

    /// Validates `obs` and returns the combined values of every action, all finite.
    fn combined_values<'q>(
        &self,
        obs: Observation<'_>,
        out: &'q mut [f64; MAX_ACTIONS],
    ) -> Result<&'q [f64], Error> {
        let (actions, n) = (self.config.num_actions, self.config.tiles_per_action);
        check_len("features", actions * n, obs.features.len())?;
        self.q.check_tiles(obs.features)?;
        if let Some(offset) = obs.q_offset {
            check_len("q offset", actions, offset.len())?;
            check_finite("q offset", offset)?;
        }
        let q = &mut out[..actions];
        for (a, (v, tiles)) in q.iter_mut().zip(obs.features.chunks_exact(n)).enumerate() {
            *v = self.value_of(tiles) + obs.q_offset.map_or(0.0, |o| o[a]);
        }
        check_finite("action values", q)?;
        Ok(q)
    }

    /// Applies the TD update of `delta`, then decays the traces by `decay`; fails, having
    /// changed nothing, if a weight would leave `±weight_limit`.
    fn learn(&mut self, delta: f64, decay: f64) -> Result<(), Error> {
        let step = self.config.alpha / self.config.tiles_per_action as f64 * delta;
        // A NaN or infinite step fails the comparison and is refused by the exact path.
        let bound = self.peak + step.abs();
        self.peak = if bound <= self.weight_limit {
            bound
        } else {
            self.exact_peak_after(step)?
        };
        self.traces
            .update_then_decay(self.q.weights_mut(), step, decay);
        Ok(())
    }

    /// The largest weight magnitude after adding `step · e_i` to every weight, or
    /// [`Error::WeightOverflow`] if it exceeds the limit (the slow path of `learn`).
    #[cold]
    fn exact_peak_after(&self, step: f64) -> Result<f64, Error> {
        if !step.is_finite() {
            return Err(Error::WeightOverflow);
        }
        let w = self.q.weights();
        let mut peak = 0.0f64;
        for i in 0..w.len() as u32 {
            let after = self.traces.read(w, i) + step * self.traces.get(i);
            if !after.is_finite() || after.abs() > self.weight_limit {
                return Err(Error::WeightOverflow);
            }
            peak = peak.max(after.abs());
        }
        Ok(peak)
    }

    fn finish(&mut self, delta: f64) -> Result<(), Error> {
        self.learn(delta, 0.0)?;
        self.traces.clear_all(self.q.weights_mut());
        self.phase = Phase::Idle;
        self.epsilon *= self.config.epsilon_decay;
        self.episodes += 1;
        Ok(())
    }

    /// Makes `action` the running decision: clears the traces of the other actions' tiles
    /// and sets its own to 1.
    fn commit(&mut self, obs: Observation<'_>, action: usize, q: f64) {
        let n = self.config.tiles_per_action;
        self.traces
            .commit(self.q.weights_mut(), obs.features, n, action);
        self.phase = Phase::Acting { action, q };
    }
}
