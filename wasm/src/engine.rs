//! The learners behind the handles, in plain Rust (no JavaScript types), so that they run
//! and are tested natively too.
//!
//! [`Runner`] advances one environment step per call through the core's episode stepper
//! ([`td_transfer::episode`]), the same one `td_transfer_lab::mountain_car::run::learn_with`
//! runs, so the random stream is consumed in the order specified there; the generator is
//! `Xoshiro256PlusPlus::seed_from_u64(seed)`.

use alloc::boxed::Box;
use alloc::rc::Rc;
use alloc::vec;
use alloc::vec::Vec;

use rand_core::{Rng, SeedableRng};
use td_transfer::episode::{Environment, Episodes, OffsetSource, Stepper};
use td_transfer::mapping::{IndexStateMapping, InterTaskMapping};
use td_transfer::mountain_car::{MountainCar2D, MountainCar3D, PAPER_MAX_STEPS, mapping_pool};
use td_transfer::qfunction::JointFeatures;
use td_transfer::reading::{Reading, Recognition};
use td_transfer::recognition::{VisitMap, VisitRecorder};
use td_transfer::tiles::{HashedTiles, TileIndexer};
use td_transfer::transfer::{FrozenQ, SourceQ, Transfer, TransferMethod};
use td_transfer::{Error, SarsaConfig, SarsaLambda, Xoshiro256PlusPlus};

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

/// The two Mountain Car tasks as the handles build and show them.
pub trait Task: Environment + Sized {
    /// A task capped at `max_steps`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a cap of 0.
    fn with_cap(max_steps: u32) -> Result<Self, Error>;
    /// The task's tile coder over `indexer`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for 0 tilings.
    fn features(
        num_tilings: u32,
        indexer: HashedTiles,
    ) -> Result<JointFeatures<HashedTiles>, Error>;
    /// The current state.
    fn state(&self) -> Self::Observation;
}

impl Task for MountainCar2D {
    fn with_cap(max_steps: u32) -> Result<Self, Error> {
        MountainCar2D::new(max_steps)
    }
    fn features(
        num_tilings: u32,
        indexer: HashedTiles,
    ) -> Result<JointFeatures<HashedTiles>, Error> {
        MountainCar2D::features(num_tilings, indexer)
    }
    fn state(&self) -> [f64; 2] {
        MountainCar2D::state(self)
    }
}

impl Task for MountainCar3D {
    fn with_cap(max_steps: u32) -> Result<Self, Error> {
        MountainCar3D::new(max_steps)
    }
    fn features(
        num_tilings: u32,
        indexer: HashedTiles,
    ) -> Result<JointFeatures<HashedTiles>, Error> {
        MountainCar3D::features(num_tilings, indexer)
    }
    fn state(&self) -> [f64; 4] {
        MountainCar3D::state(self)
    }
}

/// A frozen source shared by several learners without copying its weights; `V` holds
/// the visit map of its training (the MC2D sources trained here record one, see
/// [`freeze`]).
#[derive(Debug, Clone)]
pub struct SharedSource<V = &'static [u8]>(pub Rc<FrozenQ<Vec<f64>, V>>);

impl<V: AsRef<[u8]>> SourceQ for SharedSource<V> {
    fn num_actions(&self) -> usize {
        self.0.num_actions()
    }
    fn num_inputs(&self) -> usize {
        self.0.num_inputs()
    }
    fn values(&self, state: &[f64], out: &mut [f64]) -> Result<(), Error> {
        self.0.values(state, out)
    }
    fn can_recognize(&self, recognition: Recognition) -> bool {
        self.0.can_recognize(recognition)
    }
    fn recognizes(&self, state: &[f64], recognition: Recognition) -> Result<bool, Error> {
        self.0.recognizes(state, recognition)
    }
}

/// An MC2D source with its observation box and visit map.
pub type Mc2dSource = SharedSource<Vec<u8>>;

/// Where a [`Runner`]'s stepper records the tiles of the actions its learner takes:
/// into a visit map for a source ([`Runner::recording`]), nowhere for a target.
#[derive(Debug, Clone)]
pub struct Visits(Option<VisitMap<Vec<u8>>>);

impl VisitRecorder for Visits {
    fn fits(&self, tiles: &[u32]) -> Result<(), Error> {
        self.0.as_ref().map_or(Ok(()), |v| v.fits(tiles))
    }
    fn record(&mut self, tiles: &[u32]) {
        if let Some(v) = &mut self.0 {
            v.record(tiles);
        }
    }
}

/// Per-decision Q offsets: nothing, or a transfer method over the pool.
#[derive(Debug, Clone)]
pub enum Offsets {
    /// Plain Sarsa(λ).
    None,
    /// A transfer method bound to a frozen source and [`mapping_pool`].
    Transfer(Box<Transfer<Mc2dSource, Pool, IndexStateMapping>>),
}

impl Offsets {
    /// Binds `method` to `source` and the paper's pool, Value-Addition deciding under
    /// `reading`.
    ///
    /// # Errors
    /// The errors of [`Transfer::new`] and [`Transfer::with_reading`].
    pub fn transfer(
        method: TransferMethod,
        source: Mc2dSource,
        reading: Reading,
    ) -> Result<Self, Error> {
        Transfer::new(method, source, mapping_pool())?
            .with_reading(reading)
            .map(|t| Offsets::Transfer(Box::new(t)))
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

    /// Decisions at which no mapping was recognized, so nothing was added (0 without
    /// transfer and under the recognition `none`).
    pub fn unrecognized(&self) -> u64 {
        match self {
            Offsets::None => 0,
            Offsets::Transfer(t) => t.usage().unrecognized(),
        }
    }

    /// The reading Value-Addition decides under ([`Reading::PAPER`] without transfer).
    pub fn reading(&self) -> Reading {
        match self {
            Offsets::None => Reading::PAPER,
            Offsets::Transfer(t) => t.reading(),
        }
    }
}

impl OffsetSource<[f64]> for Offsets {
    fn offsets<R: Rng + ?Sized>(
        &mut self,
        x: &[f64],
        rng: &mut R,
        out: &mut [f64],
    ) -> Result<Option<usize>, Error> {
        match self {
            Offsets::None => Ok(None),
            Offsets::Transfer(t) => t.offsets(x, rng, out),
        }
    }
}

/// A learner on task `T`, advanced one environment step at a time.
#[derive(Debug)]
pub struct Runner<T: Task> {
    rng: Xoshiro256PlusPlus,
    features: JointFeatures<HashedTiles>,
    env: T,
    agent: HeapSarsa,
    stepper: Stepper<Vec<u32>, Vec<f64>, Visits>,
    episodes: Episodes,
    finished: Vec<u32>,
}

impl<T: Task> Runner<T> {
    /// A fresh zero-weight learner with its own generator seeded from `seed`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for settings out of range.
    pub fn new(settings: &Settings, seed: u64) -> Result<Self, Error> {
        Self::build(settings, seed, false)
    }

    /// [`Runner::new`] recording the tiles of every action its learner takes (the
    /// visit map a source carries for the `visited` recognition; the numbers are the
    /// same).
    ///
    /// # Errors
    /// As [`Runner::new`].
    pub fn recording(settings: &Settings, seed: u64) -> Result<Self, Error> {
        Self::build(settings, seed, true)
    }

    fn build(settings: &Settings, seed: u64, record: bool) -> Result<Self, Error> {
        let features = T::features(settings.num_tilings, HashedTiles::new(settings.hash_bits)?)?;
        let n = features.indexer().table_size();
        let env = T::with_cap(settings.max_steps)?;
        let actions = env.num_actions();
        let visits = if record {
            Some(VisitMap::new(
                vec![0u8; VisitMap::<Vec<u8>>::bytes_for(n)],
                n,
            )?)
        } else {
            None
        };
        Ok(Self {
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            agent: SarsaLambda::new(settings.config, vec![0.0; n], vec![0; n])?,
            stepper: Stepper::with_visits(
                vec![0; actions * settings.num_tilings as usize],
                vec![0.0; actions],
                Visits(visits),
            ),
            features,
            env,
            episodes: Episodes::new(),
            finished: Vec::new(),
        })
    }

    /// One environment step (starting an episode first if none is running). Returns the
    /// episode's length in steps when this step ended it.
    ///
    /// # Errors
    /// Any error of the task, the tiling, the offsets or the agent; after an error the
    /// learner should be dropped.
    pub fn step(&mut self, offsets: &mut Offsets) -> Result<Option<u32>, Error> {
        let ended = self.episodes.step(
            &mut self.env,
            &mut self.agent,
            &mut self.stepper,
            &mut self.features,
            offsets,
            &mut self.rng,
        )?;
        if let Some(n) = ended {
            self.finished.push(n);
        }
        Ok(ended)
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
        self.episodes.steps_in_episode()
    }

    /// Environment steps over all episodes.
    pub fn total_steps(&self) -> u64 {
        self.episodes.total_steps()
    }

    /// The task's current state.
    pub fn state(&self) -> T::Observation {
        self.env.state()
    }

    /// The action being executed (0 between episodes).
    pub fn action(&self) -> usize {
        self.episodes.action().unwrap_or(0)
    }

    /// The mapping chosen at the last decision (`None` without transfer or before the
    /// first decision).
    pub fn last_mapping(&self) -> Option<usize> {
        self.stepper.last_mapping()
    }

    /// The agent.
    pub fn agent(&self) -> &HeapSarsa {
        &self.agent
    }
}

/// Freezes an MC2D learner's weights, with every update so far (mid-episode too), as a
/// transfer source; its shape (tilings, tile widths, hash bits) is that of the learner's
/// own tile coder. It carries what every recognition needs, as the lab's sources do
/// (`td_transfer_lab::mountain_car::experiment::train_source`): MC2D's observation box
/// and the runner's visit map so far.
///
/// # Errors
/// [`Error::InvalidParameter`] for a runner that does not record its visits (made with
/// [`Runner::new`], not [`Runner::recording`]); the errors of [`FrozenQ::new`] (none for
/// settings the runner accepted).
pub fn freeze(runner: &Runner<MountainCar2D>) -> Result<Mc2dSource, Error> {
    let Some(visits) = runner.stepper.visits().0.clone() else {
        return Err(Error::InvalidParameter {
            name: "runner",
            expected: "a runner recording its visits (Runner::recording)",
        });
    };
    let mut weights = vec![0.0; runner.agent.q_function().weights().len()];
    runner.agent.current_weights(&mut weights)?;
    Ok(SharedSource(Rc::new(
        FrozenQ::new(runner.features.meta(), weights)?
            .with_observation_box(MountainCar2D::observation_box())?
            .with_visits(visits)?,
    )))
}

/// The window, in episodes, of [`time_to_threshold`] (the experiment's `THRESHOLD_WINDOW`).
pub const THRESHOLD_WINDOW: usize = 10;

/// Time to threshold as the Mountain Car experiment defines it (Fig. 2): the first episode
/// `e` (1-based) at which the mean length of episodes `e − window + 1 ..= e` is at or below
/// `threshold` steps, with the environment steps of episodes `1..=e`; `None` while no
/// window has got there (or for a window of 0).
pub fn time_to_threshold(steps: &[u32], threshold: f64, window: usize) -> Option<(usize, u64)> {
    if window == 0 {
        return None;
    }
    let mut total = 0u64;
    let mut sum = 0u64;
    for (e, &s) in steps.iter().enumerate() {
        total += u64::from(s);
        sum += u64::from(s);
        if let Some(old) = e.checked_sub(window) {
            sum -= u64::from(steps[old]);
        }
        // Compare sums, not means, so that no rounding enters: sum ≤ threshold · window.
        if e + 1 >= window && sum as f64 <= threshold * window as f64 {
            return Some((e + 1, total));
        }
    }
    None
}

/// The Mountain Car experiment's agents in its order (`mc_transfer`'s `AGENTS`): agent `k`
/// of trial `t` learns from `derive_seed(t, k + 1)`.
pub const AGENT_ORDER: [&str; 5] = [
    "no-transfer",
    "random-mapping",
    "q-value-reuse",
    "value-addition-max",
    "value-addition-mean",
];
