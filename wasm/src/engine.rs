//! The episode loop behind the handles, in plain Rust (no JavaScript types), so that it
//! runs and is tested natively too.
//!
//! [`Runner`] advances one environment step per call but consumes its random stream exactly
//! as `td_transfer_lab::mountain_car::learn_with` does: the generator is
//! `Xoshiro256PlusPlus::seed_from_u64(seed)`; at every decision the transfer offsets are
//! computed first and the tile features second; an episode starts with
//! [`SarsaLambda::start_episode`], ends with [`SarsaLambda::end_episode`] at the goal and
//! with [`SarsaLambda::truncate_episode`] at the step cap.

use alloc::boxed::Box;
use alloc::rc::Rc;
use alloc::vec;
use alloc::vec::Vec;

use rand_core::SeedableRng;
use td_transfer::mapping::{IndexStateMapping, InterTaskMapping};
use td_transfer::mountain_car::{
    MountainCar2D, MountainCar3D, PAPER_MAX_STEPS, POSITION_TILE_WIDTH, Transition,
    VELOCITY_TILE_WIDTH, mapping_pool,
};
use td_transfer::rng::splitmix64;
use td_transfer::snapshot::{MAX_INPUTS, QMeta, TileLayout};
use td_transfer::tiles::{HashedTiles, JointTiling, TileIndexer};
use td_transfer::transfer::{FrozenQ, SourceQ, Transfer, TransferMethod};
use td_transfer::{Error, Observation, SarsaConfig, SarsaLambda, Xoshiro256PlusPlus};

/// Live-trace capacity, the same as the std side's `TRACE_CAP` (a lazy agent needs
/// `tiles_per_action · trace lifetime` entries: 14 · 90 with the paper's settings).
pub const TRACE_CAP: usize = 2048;

/// Number of mappings in [`mapping_pool`].
pub const POOL_SIZE: usize = 7;

/// A Sarsa(λ) agent (the default, lazy traces) with heap-backed weights and trace
/// positions.
pub type HeapSarsa = SarsaLambda<Vec<f64>, Vec<u32>, TRACE_CAP>;

/// The pool type of the MC3D → MC2D transfer.
pub type Pool = [InterTaskMapping<IndexStateMapping>; POOL_SIZE];

/// Settings of a learner: the paper's §5.1 values by default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Tilings of the joint state (the paper: 14).
    pub num_tilings: u32,
    /// The learner's parameters.
    pub config: SarsaConfig,
    /// log2 of the hashed weight table's size (the paper's runs: 20).
    pub hash_bits: u32,
    /// Step cap per episode (the paper: 5000).
    pub max_steps: u32,
}

impl Settings {
    /// The paper's source task: MC2D, 14 tilings, α = 0.5, ε = 0.1 × 0.99 per episode,
    /// λ = 0.95, 2^20 hashed weights, a 5000-step cap (`LearningRun::paper_mc2d`).
    pub fn paper_mc2d() -> Self {
        Self {
            num_tilings: 14,
            config: SarsaConfig::new(MountainCar2D::ACTIONS, 14),
            hash_bits: 20,
            max_steps: PAPER_MAX_STEPS,
        }
    }

    /// The paper's target task: MC3D, as [`Settings::paper_mc2d`] but α = 0.2
    /// (`LearningRun::paper_mc3d`).
    pub fn paper_mc3d() -> Self {
        let mut config = SarsaConfig::new(MountainCar3D::ACTIONS, 14);
        config.alpha = 0.2;
        Self {
            num_tilings: 14,
            config,
            hash_bits: 20,
            max_steps: PAPER_MAX_STEPS,
        }
    }
}

/// The two Mountain Car tasks behind one interface.
pub trait Task: Sized {
    /// The observation.
    type Obs: AsRef<[f64]> + Copy;
    /// Number of actions.
    const ACTIONS: usize;
    /// A task capped at `max_steps`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a cap of 0.
    fn with_cap(max_steps: u32) -> Result<Self, Error>;
    /// Starts an episode and returns its first state.
    fn reset(&mut self) -> Self::Obs;
    /// One step: (state, reward, terminated, truncated).
    ///
    /// # Errors
    /// The task's step errors.
    fn step(&mut self, action: usize) -> Result<(Self::Obs, f64, bool, bool), Error>;
    /// A state in tile units.
    fn tile_inputs(obs: Self::Obs) -> Self::Obs;
    /// The current state.
    fn state(&self) -> Self::Obs;
}

fn split<const N: usize>(t: Transition<N>) -> ([f64; N], f64, bool, bool) {
    (t.observation, t.reward, t.terminated, t.truncated)
}

impl Task for MountainCar2D {
    type Obs = [f64; 2];
    const ACTIONS: usize = MountainCar2D::ACTIONS;
    fn with_cap(max_steps: u32) -> Result<Self, Error> {
        MountainCar2D::new(max_steps)
    }
    fn reset(&mut self) -> [f64; 2] {
        MountainCar2D::reset(self)
    }
    fn step(&mut self, action: usize) -> Result<([f64; 2], f64, bool, bool), Error> {
        MountainCar2D::step(self, action).map(split)
    }
    fn tile_inputs(obs: [f64; 2]) -> [f64; 2] {
        MountainCar2D::tile_inputs(obs)
    }
    fn state(&self) -> [f64; 2] {
        MountainCar2D::state(self)
    }
}

impl Task for MountainCar3D {
    type Obs = [f64; 4];
    const ACTIONS: usize = MountainCar3D::ACTIONS;
    fn with_cap(max_steps: u32) -> Result<Self, Error> {
        MountainCar3D::new(max_steps)
    }
    fn reset(&mut self) -> [f64; 4] {
        MountainCar3D::reset(self)
    }
    fn step(&mut self, action: usize) -> Result<([f64; 4], f64, bool, bool), Error> {
        MountainCar3D::step(self, action).map(split)
    }
    fn tile_inputs(obs: [f64; 4]) -> [f64; 4] {
        MountainCar3D::tile_inputs(obs)
    }
    fn state(&self) -> [f64; 4] {
        MountainCar3D::state(self)
    }
}

/// A frozen MC2D source shared by several learners without copying its weights.
#[derive(Debug, Clone)]
pub struct SharedSource(pub Rc<FrozenQ<Vec<f64>>>);

impl SourceQ for SharedSource {
    fn num_actions(&self) -> usize {
        self.0.num_actions()
    }
    fn num_inputs(&self) -> usize {
        self.0.num_inputs()
    }
    fn values(&self, state: &[f64], out: &mut [f64]) -> Result<(), Error> {
        self.0.values(state, out)
    }
}

/// Per-decision Q offsets: nothing, or a transfer method over the pool.
#[derive(Debug, Clone)]
pub enum Offsets {
    /// Plain Sarsa(λ).
    None,
    /// A transfer method bound to a frozen source and [`mapping_pool`].
    Transfer(Box<Transfer<SharedSource, Pool, IndexStateMapping>>),
}

impl Offsets {
    /// Binds `method` to `source` and the paper's pool.
    ///
    /// # Errors
    /// The errors of [`Transfer::new`].
    pub fn transfer(method: TransferMethod, source: SharedSource) -> Result<Self, Error> {
        Transfer::new(method, source, mapping_pool()).map(|t| Offsets::Transfer(Box::new(t)))
    }

    /// Writes the offsets of `state` into `out`; returns the mapping used, `None` when
    /// there are no offsets.
    ///
    /// # Errors
    /// The errors of [`Transfer::offsets`].
    pub fn offsets(
        &mut self,
        state: &[f64],
        rng: &mut Xoshiro256PlusPlus,
        out: &mut [f64],
    ) -> Result<Option<usize>, Error> {
        match self {
            Offsets::None => Ok(None),
            Offsets::Transfer(t) => t.offsets(state, rng, out),
        }
    }

    /// The share, in `[0, 1]`, of decisions that chose each mapping (all 0 without
    /// transfer).
    pub fn shares(&self) -> [f64; POOL_SIZE] {
        let mut s = [0.0; POOL_SIZE];
        if let Offsets::Transfer(t) = self {
            for (i, v) in s.iter_mut().enumerate() {
                *v = t.usage().share(i);
            }
        }
        s
    }

    /// Decisions recorded by the transfer method (0 without transfer).
    pub fn decisions(&self) -> u64 {
        match self {
            Offsets::None => 0,
            Offsets::Transfer(t) => t.usage().decisions(),
        }
    }
}

/// A learner on task `T`, advanced one environment step at a time.
#[derive(Debug)]
pub struct Runner<T: Task> {
    rng: Xoshiro256PlusPlus,
    tiling: JointTiling,
    indexer: HashedTiles,
    env: T,
    agent: HeapSarsa,
    features: Vec<u32>,
    offset: Vec<f64>,
    has_offset: bool,
    action: usize,
    running: bool,
    steps_in_episode: u32,
    total_steps: u64,
    finished: Vec<u32>,
    last_mapping: Option<usize>,
}

impl<T: Task> Runner<T> {
    /// A fresh zero-weight learner with its own generator seeded from `seed`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for settings out of range.
    pub fn new(settings: &Settings, seed: u64) -> Result<Self, Error> {
        let rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let tiling = JointTiling::new(settings.num_tilings)?;
        let env = T::with_cap(settings.max_steps)?;
        let indexer = HashedTiles::new(settings.hash_bits)?;
        let n = indexer.table_size();
        let agent = SarsaLambda::new(settings.config, vec![0.0; n], vec![0; n])?;
        Ok(Self {
            rng,
            tiling,
            indexer,
            env,
            agent,
            features: vec![0; T::ACTIONS * settings.num_tilings as usize],
            offset: vec![0.0; T::ACTIONS],
            has_offset: false,
            action: 0,
            running: false,
            steps_in_episode: 0,
            total_steps: 0,
            finished: Vec::new(),
            last_mapping: None,
        })
    }

    fn observe(&mut self, obs: T::Obs, offsets: &mut Offsets) -> Result<(), Error> {
        let mapping = offsets.offsets(obs.as_ref(), &mut self.rng, &mut self.offset)?;
        self.has_offset = mapping.is_some();
        self.last_mapping = mapping;
        self.tiling.action_tiles(
            &mut self.indexer,
            T::tile_inputs(obs).as_ref(),
            T::ACTIONS,
            &mut self.features,
        )
    }

    /// One environment step (starting an episode first if none is running). Returns the
    /// episode's length in steps when this step ended it.
    ///
    /// # Errors
    /// Any error of the task, the tiling, the offsets or the agent; after an error the
    /// learner should be dropped.
    pub fn step(&mut self, offsets: &mut Offsets) -> Result<Option<u32>, Error> {
        if !self.running {
            let obs = self.env.reset();
            self.observe(obs, offsets)?;
            let o = Observation {
                features: &self.features,
                q_offset: self.has_offset.then_some(&self.offset[..]),
            };
            self.action = self.agent.start_episode(o, &mut self.rng)?;
            self.running = true;
            self.steps_in_episode = 0;
        }
        let (obs, reward, terminated, truncated) = self.env.step(self.action)?;
        self.steps_in_episode += 1;
        self.total_steps += 1;
        if terminated {
            self.agent.end_episode(reward)?;
            return Ok(Some(self.finish()));
        }
        self.observe(obs, offsets)?;
        let o = Observation {
            features: &self.features,
            q_offset: self.has_offset.then_some(&self.offset[..]),
        };
        if truncated {
            self.agent.truncate_episode(reward, 1, o, &mut self.rng)?;
            return Ok(Some(self.finish()));
        }
        self.action = self.agent.step(reward, 1, o, &mut self.rng)?;
        Ok(None)
    }

    fn finish(&mut self) -> u32 {
        self.running = false;
        self.finished.push(self.steps_in_episode);
        self.steps_in_episode
    }

    /// Runs until the running (or next) episode ends and returns its length.
    ///
    /// # Errors
    /// As [`Runner::step`].
    pub fn episode(&mut self, offsets: &mut Offsets) -> Result<u32, Error> {
        loop {
            if let Some(n) = self.step(offsets)? {
                return Ok(n);
            }
        }
    }

    /// Steps of every finished episode, in order (a truncated one counts the cap).
    pub fn finished(&self) -> &[u32] {
        &self.finished
    }

    /// Steps taken in the running episode (0 between episodes).
    pub fn steps_in_episode(&self) -> u32 {
        if self.running {
            self.steps_in_episode
        } else {
            0
        }
    }

    /// Environment steps over all episodes.
    pub fn total_steps(&self) -> u64 {
        self.total_steps
    }

    /// The task's current state.
    pub fn state(&self) -> T::Obs {
        self.env.state()
    }

    /// The action being executed.
    pub fn action(&self) -> usize {
        self.action
    }

    /// The mapping chosen at the last decision (`None` without transfer or before the
    /// first decision).
    pub fn last_mapping(&self) -> Option<usize> {
        self.last_mapping
    }

    /// The agent.
    pub fn agent(&self) -> &HeapSarsa {
        &self.agent
    }
}

/// The snapshot description of a source trained with `settings` on MC2D.
pub fn mc2d_meta(settings: &Settings) -> QMeta {
    let mut tile_widths = [1.0; MAX_INPUTS];
    tile_widths[0] = POSITION_TILE_WIDTH;
    tile_widths[1] = VELOCITY_TILE_WIDTH;
    QMeta {
        num_actions: MountainCar2D::ACTIONS as u32,
        num_tilings: settings.num_tilings,
        layout: TileLayout::Joint,
        hash_bits: settings.hash_bits,
        num_inputs: 2,
        tile_widths,
    }
}

/// Freezes an MC2D learner's weights, with every update so far (mid-episode too), as a
/// transfer source.
///
/// # Errors
/// The errors of [`FrozenQ::new`] (none for settings the runner accepted).
pub fn freeze(runner: &Runner<MountainCar2D>, settings: &Settings) -> Result<SharedSource, Error> {
    let mut weights = vec![0.0; runner.agent.q_function().weights().len()];
    runner.agent.current_weights(&mut weights)?;
    Ok(SharedSource(Rc::new(FrozenQ::new(
        mc2d_meta(settings),
        weights,
    )?)))
}

/// The seed of stream `stream` of a trial seeded `trial_seed`, as the std experiment
/// derives it: `splitmix64(trial_seed XOR splitmix64(stream))` (stream 0 is the source,
/// stream k + 1 the k-th agent of the experiment's agent list).
pub fn derive_seed(trial_seed: u64, stream: u64) -> u64 {
    let mut s = stream;
    let mut t = trial_seed ^ splitmix64(&mut s);
    splitmix64(&mut t)
}
