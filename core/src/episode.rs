//! The one episode stepper: how an environment, a tile coder, a transfer method and a
//! Sarsa(λ) learner meet at every decision.
//!
//! Every place that runs episodes — the std experiments, the C ABI, the wasm demo and the
//! keepaway driver — goes through [`Stepper`], so they cannot drift apart.
//!
//! - [`Environment`]: a single-agent task that returns a [`Transition`] per step, with
//!   *terminated* (a terminal state: no bootstrap) and *truncated* (a time limit: the
//!   learner still bootstraps) kept apart, as in Gymnasium.
//! - [`Features`]: the tile coder from what the agent sees to the active tiles of every
//!   action (action-major, [`crate::sarsa::Observation::features`]).
//! - [`OffsetSource`]: per-action values added to the learner's Q, implemented by
//!   [`crate::transfer::Transfer`] and by [`NoTransfer`].
//! - [`Stepper`]: scratch for one decision's features and offsets (caller storage) and the
//!   decision itself; [`Episodes`] runs an [`Environment`] one step or one episode at a
//!   time on top of it.
//!
//! # Order of the random stream
//! A seed means the same run everywhere only if every draw happens in the same order.
//! This is the one place that order is specified. In an episode driven by [`Episodes`]:
//! 1. [`Environment::reset`] (start of an episode) or [`Environment::step`] may draw;
//! 2. at a decision, the [`OffsetSource`] is asked first (only
//!    [`crate::transfer::TransferMethod::RandomMapping`] draws, one
//!    [`crate::rng::uniform_below`], and Value-Addition under
//!    [`crate::reading::Ties::Random`], one when mappings tie); then [`Features`] writes
//!    the tiles (tile coders draw nothing);
//! 3. the learner draws for its ε-greedy choice ([`crate::policy::epsilon_greedy`]), in
//!    [`crate::SarsaLambda::start_episode`], [`crate::SarsaLambda::step`] and
//!    [`crate::SarsaLambda::truncate_episode`] alike;
//! 4. a terminal end ([`crate::SarsaLambda::end_episode`]) draws nothing and observes
//!    nothing.
//!
//! # References
//! - Sutton & Barto, *Reinforcement Learning: An Introduction*, 1998, Fig. 8.8 (the
//!   episode loop of linear Sarsa(λ)).
//! - Fachantidis et al., SETN 2014, Algorithm 1 (offsets computed at every decision).

use crate::error::{Error, check_len};
use crate::recognition::{NoVisits, VisitRecorder};
use crate::sarsa::{Observation, SarsaLambda};
use crate::traces::TraceStrategy;
use rand_core::Rng;

/// The result of one environment step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transition<O> {
    /// The state reached.
    pub observation: O,
    /// The reward of the step.
    pub reward: f64,
    /// A terminal state was reached: the episode is over and must not bootstrap.
    pub terminated: bool,
    /// A time limit was reached in a non-terminal state: the episode is over but the
    /// learner bootstraps from `observation`.
    pub truncated: bool,
}

/// A single-agent episodic task with discrete actions, one decision per step.
pub trait Environment {
    /// What the agent sees: the state variables, in the task's own units.
    type Observation: AsRef<[f64]>;

    /// Number of actions.
    fn num_actions(&self) -> usize;

    /// Starts an episode and returns its first state. May draw from `rng`.
    ///
    /// # Errors
    /// The task's own errors.
    fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Self::Observation, Error>;

    /// Executes `action`. May draw from `rng`.
    ///
    /// # Errors
    /// [`Error::UnknownAction`] for an action outside `0..num_actions`; the task's own
    /// errors.
    fn step<R: Rng + ?Sized>(
        &mut self,
        action: usize,
        rng: &mut R,
    ) -> Result<Transition<Self::Observation>, Error>;
}

/// A tile coder from what the agent sees (`X`) to the active tiles of every action.
pub trait Features<X: ?Sized> {
    /// Number of actions whose tiles are written.
    fn num_actions(&self) -> usize;

    /// Active tiles of one action.
    fn tiles_per_action(&self) -> usize;

    /// Writes the tiles of every action, action-major, into `out`
    /// (`num_actions · tiles_per_action` values). Draws nothing.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] for an input or `out` of the wrong length,
    /// [`Error::NonFinite`] for a NaN input, and the tile coder's errors.
    fn write(&mut self, x: &X, out: &mut [u32]) -> Result<(), Error>;
}

/// Per-action values added to the learner's Q at a decision (a transfer method's
/// source values).
pub trait OffsetSource<X: ?Sized> {
    /// Writes one offset per target action into `out` and returns the mapping used, or
    /// returns `None` (and leaves `out` unspecified) when it adds nothing.
    ///
    /// # Errors
    /// The method's errors, for example [`Error::LengthMismatch`] for an input of the
    /// wrong length.
    fn offsets<R: Rng + ?Sized>(
        &mut self,
        x: &X,
        rng: &mut R,
        out: &mut [f64],
    ) -> Result<Option<usize>, Error>;
}

/// No offsets: plain Sarsa(λ). Draws nothing; behaves exactly as a
/// [`crate::transfer::Transfer`] with [`crate::transfer::TransferMethod::NoTransfer`],
/// without needing a source or a pool.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct NoTransfer;

impl<X: ?Sized> OffsetSource<X> for NoTransfer {
    fn offsets<R: Rng + ?Sized>(
        &mut self,
        _: &X,
        _: &mut R,
        _: &mut [f64],
    ) -> Result<Option<usize>, Error> {
        Ok(None)
    }
}

impl<X: ?Sized, T: OffsetSource<X> + ?Sized> OffsetSource<X> for &mut T {
    fn offsets<R: Rng + ?Sized>(
        &mut self,
        x: &X,
        rng: &mut R,
        out: &mut [f64],
    ) -> Result<Option<usize>, Error> {
        (**self).offsets(x, rng, out)
    }
}

/// Scratch for one decision (the tiles of every action and the offsets) and the
/// decision itself, in the order of the [module docs](self).
///
/// `B` holds `num_actions · tiles_per_action` tile indices and `O` one offset per action:
/// arrays, slices or `Vec`s, as the caller provides. One stepper can serve several
/// learners that decide in turn (the keepers of a keepaway team).
///
/// `V` records the tiles of every action the learner takes ([`Stepper::with_visits`]):
/// a [`crate::recognition::VisitMap`] of a source's training, for
/// [`crate::reading::Recognition::Visited`]. The default [`NoVisits`] records nothing.
#[derive(Debug, Clone)]
pub struct Stepper<B, O, V = NoVisits> {
    features: B,
    offsets: O,
    last_mapping: Option<usize>,
    visits: V,
}

impl<B, O> Stepper<B, O>
where
    B: AsRef<[u32]> + AsMut<[u32]>,
    O: AsRef<[f64]> + AsMut<[f64]>,
{
    /// A stepper over `features` (as long as the tile coder writes) and `offsets` (one per
    /// action). The lengths are checked at every decision.
    pub fn new(features: B, offsets: O) -> Self {
        Self::with_visits(features, offsets, NoVisits)
    }
}

impl<B, O, V> Stepper<B, O, V>
where
    B: AsRef<[u32]> + AsMut<[u32]>,
    O: AsRef<[f64]> + AsMut<[f64]>,
    V: VisitRecorder,
{
    /// [`Stepper::new`] recording into `visits`, at every decision of
    /// [`Stepper::start`] and [`Stepper::step`], the tiles of the action the learner
    /// chose (every tile a TD update then reaches). A tile the recorder has no room for
    /// fails the decision before the learner sees it.
    pub fn with_visits(features: B, offsets: O, visits: V) -> Self {
        Self {
            features,
            offsets,
            last_mapping: None,
            visits,
        }
    }

    /// The visit recorder.
    pub fn visits(&self) -> &V {
        &self.visits
    }

    /// The visit recorder, to choose whose visits follow
    /// ([`VisitRecorder::select_learner`]).
    pub fn visits_mut(&mut self) -> &mut V {
        &mut self.visits
    }

    /// The stepper's parts: features, offsets and the visit recorder.
    pub fn into_parts(self) -> (B, O, V) {
        (self.features, self.offsets, self.visits)
    }

    /// Records the tiles of `action` from the last observation, `n` tiles per action.
    fn record(&mut self, action: usize, n: usize) {
        if let Some(tiles) = self.features.as_ref().get(action * n..(action + 1) * n) {
            self.visits.record(tiles);
        }
    }

    /// Observes `x`: the offsets first, then the tiles.
    fn observe<X, F, T, R>(
        &mut self,
        x: &X,
        features: &mut F,
        offsets: &mut T,
        rng: &mut R,
    ) -> Result<Observation<'_>, Error>
    where
        X: ?Sized,
        F: Features<X> + ?Sized,
        T: OffsetSource<X> + ?Sized,
        R: Rng + ?Sized,
    {
        let actions = features.num_actions();
        check_len("offsets", actions, self.offsets.as_ref().len())?;
        self.last_mapping = offsets.offsets(x, rng, self.offsets.as_mut())?;
        features.write(x, self.features.as_mut())?;
        self.visits.fits(self.features.as_ref())?;
        let obs = Observation::new(self.features.as_ref());
        Ok(match self.last_mapping {
            Some(_) => obs.with_offset(self.offsets.as_ref()),
            None => obs,
        })
    }

    /// Starts `agent`'s episode in `x` and returns the action to execute.
    ///
    /// # Errors
    /// The errors of the offsets, the features and [`SarsaLambda::start_episode`].
    pub fn start<W, P, const CAP: usize, S, X, F, T, R>(
        &mut self,
        agent: &mut SarsaLambda<W, P, CAP, S>,
        x: &X,
        features: &mut F,
        offsets: &mut T,
        rng: &mut R,
    ) -> Result<usize, Error>
    where
        W: AsRef<[f64]> + AsMut<[f64]>,
        P: AsRef<[u32]> + AsMut<[u32]>,
        S: TraceStrategy,
        X: ?Sized,
        F: Features<X> + ?Sized,
        T: OffsetSource<X> + ?Sized,
        R: Rng + ?Sized,
    {
        let obs = self.observe(x, features, offsets, rng)?;
        let action = agent.start_episode(obs, rng)?;
        self.record(action, features.tiles_per_action());
        Ok(action)
    }

    /// The next decision of `agent` in `x`, reached `duration` steps after the last one
    /// with `reward`: learns and returns the action to execute.
    ///
    /// # Errors
    /// The errors of the offsets, the features and [`SarsaLambda::step`].
    #[allow(clippy::too_many_arguments)]
    pub fn step<W, P, const CAP: usize, S, X, F, T, R>(
        &mut self,
        agent: &mut SarsaLambda<W, P, CAP, S>,
        reward: f64,
        duration: u32,
        x: &X,
        features: &mut F,
        offsets: &mut T,
        rng: &mut R,
    ) -> Result<usize, Error>
    where
        W: AsRef<[f64]> + AsMut<[f64]>,
        P: AsRef<[u32]> + AsMut<[u32]>,
        S: TraceStrategy,
        X: ?Sized,
        F: Features<X> + ?Sized,
        T: OffsetSource<X> + ?Sized,
        R: Rng + ?Sized,
    {
        let obs = self.observe(x, features, offsets, rng)?;
        let action = agent.step(reward, duration, obs, rng)?;
        self.record(action, features.tiles_per_action());
        Ok(action)
    }

    /// Ends `agent`'s episode at a time limit in the non-terminal `x`, bootstrapping from
    /// it.
    ///
    /// # Errors
    /// The errors of the offsets, the features and [`SarsaLambda::truncate_episode`].
    #[allow(clippy::too_many_arguments)]
    pub fn truncate<W, P, const CAP: usize, S, X, F, T, R>(
        &mut self,
        agent: &mut SarsaLambda<W, P, CAP, S>,
        reward: f64,
        duration: u32,
        x: &X,
        features: &mut F,
        offsets: &mut T,
        rng: &mut R,
    ) -> Result<(), Error>
    where
        W: AsRef<[f64]> + AsMut<[f64]>,
        P: AsRef<[u32]> + AsMut<[u32]>,
        S: TraceStrategy,
        X: ?Sized,
        F: Features<X> + ?Sized,
        T: OffsetSource<X> + ?Sized,
        R: Rng + ?Sized,
    {
        let obs = self.observe(x, features, offsets, rng)?;
        agent.truncate_episode(reward, duration, obs, rng)
    }

    /// The mapping the offset source used at the last decision (`None` without offsets or
    /// before the first decision).
    pub fn last_mapping(&self) -> Option<usize> {
        self.last_mapping
    }
}

/// Runs an [`Environment`] with one learner, one step or one episode per call: the
/// episode bookkeeping on top of a [`Stepper`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Episodes {
    action: Option<usize>,
    steps_in_episode: u32,
    total_steps: u64,
}

impl Episodes {
    /// No episode running yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// One environment step, starting an episode first when none is running (the learner
    /// must then be outside an episode). Returns the episode's length in steps when this
    /// step ended it.
    ///
    /// # Errors
    /// Any error of the environment, the offsets, the features or the learner. An error
    /// inside a running episode abandons it ([`SarsaLambda::abort_episode`]) and the next
    /// call starts a new one; an error while starting one (for example a learner that is
    /// already in an episode of its own) leaves the learner as it was.
    #[allow(clippy::too_many_arguments)]
    pub fn step<E, W, P, const CAP: usize, S, B, O, V, F, T, R>(
        &mut self,
        env: &mut E,
        agent: &mut SarsaLambda<W, P, CAP, S>,
        stepper: &mut Stepper<B, O, V>,
        features: &mut F,
        offsets: &mut T,
        rng: &mut R,
    ) -> Result<Option<u32>, Error>
    where
        E: Environment + ?Sized,
        W: AsRef<[f64]> + AsMut<[f64]>,
        P: AsRef<[u32]> + AsMut<[u32]>,
        S: TraceStrategy,
        B: AsRef<[u32]> + AsMut<[u32]>,
        O: AsRef<[f64]> + AsMut<[f64]>,
        V: VisitRecorder,
        F: Features<[f64]> + ?Sized,
        T: OffsetSource<[f64]> + ?Sized,
        R: Rng + ?Sized,
    {
        let mut step = || {
            let action = match self.action {
                Some(a) => a,
                None => {
                    let first = env.reset(rng)?;
                    self.steps_in_episode = 0;
                    stepper.start(agent, first.as_ref(), features, offsets, rng)?
                }
            };
            self.action = Some(action);
            let t = env.step(action, rng)?;
            self.steps_in_episode += 1;
            self.total_steps += 1;
            if t.terminated {
                agent.end_episode(t.reward)?;
            } else if t.truncated {
                let x = t.observation.as_ref();
                stepper.truncate(agent, t.reward, 1, x, features, offsets, rng)?;
            } else {
                let x = t.observation.as_ref();
                let next = stepper.step(agent, t.reward, 1, x, features, offsets, rng)?;
                self.action = Some(next);
                return Ok(None);
            }
            self.action = None;
            Ok(Some(self.steps_in_episode))
        };
        let result = step();
        if result.is_err() && self.action.take().is_some() {
            agent.abort_episode();
        }
        result
    }

    /// Runs until the running (or next) episode ends and returns its length in steps.
    ///
    /// # Errors
    /// As [`Episodes::step`].
    pub fn run<E, W, P, const CAP: usize, S, B, O, V, F, T, R>(
        &mut self,
        env: &mut E,
        agent: &mut SarsaLambda<W, P, CAP, S>,
        stepper: &mut Stepper<B, O, V>,
        features: &mut F,
        offsets: &mut T,
        rng: &mut R,
    ) -> Result<u32, Error>
    where
        E: Environment + ?Sized,
        W: AsRef<[f64]> + AsMut<[f64]>,
        P: AsRef<[u32]> + AsMut<[u32]>,
        S: TraceStrategy,
        B: AsRef<[u32]> + AsMut<[u32]>,
        O: AsRef<[f64]> + AsMut<[f64]>,
        V: VisitRecorder,
        F: Features<[f64]> + ?Sized,
        T: OffsetSource<[f64]> + ?Sized,
        R: Rng + ?Sized,
    {
        loop {
            if let Some(n) = self.step(env, agent, stepper, features, offsets, rng)? {
                return Ok(n);
            }
        }
    }

    /// Whether an episode is running.
    pub fn in_episode(&self) -> bool {
        self.action.is_some()
    }

    /// The action being executed (`None` between episodes).
    pub fn action(&self) -> Option<usize> {
        self.action
    }

    /// Steps taken in the running episode (0 between episodes).
    pub fn steps_in_episode(&self) -> u32 {
        if self.in_episode() {
            self.steps_in_episode
        } else {
            0
        }
    }

    /// Environment steps over all episodes.
    pub fn total_steps(&self) -> u64 {
        self.total_steps
    }
}
