//! Mountain Car learning runs: a heap-backed Sarsa(λ) agent over joint tilings, driven
//! episode by episode, with the settings of Sutton's 2000 code and of the paper (§5.1).

use rand_core::{Rng, SeedableRng};
use td_transfer::episode::{Environment, Episodes, NoTransfer, OffsetSource, Stepper};
use td_transfer::mountain_car::{MountainCar2D, MountainCar3D, PAPER_MAX_STEPS};
use td_transfer::qfunction::JointFeatures;
use td_transfer::recognition::{NoVisits, VisitRecorder};
use td_transfer::tiles::{HashedTiles, IndexHashTable, PythonModTiles, TileIndexer};
use td_transfer::traces::TraceStrategy;
use td_transfer::{Error, SarsaConfig, SarsaLambda, Xoshiro256PlusPlus};

/// Live-trace capacity of the heap agents. With λ = 0.95 and a minimum trace of 0.01 a
/// trace lives 90 decisions, so at most 14 · 90 = 1260 traces are live, which the lazy
/// traces require to fit; 2048 leaves room for other settings.
pub const TRACE_CAP: usize = 2048;

/// A Sarsa(λ) agent (the default, lazy traces) whose weights and trace map live on the
/// heap.
pub type HeapSarsa = SarsaLambda<Vec<f64>, Vec<u32>, TRACE_CAP>;

/// A zero-initialised [`HeapSarsa`] over `table_size` weights.
///
/// # Errors
/// The errors of [`SarsaLambda::new`].
pub fn heap_agent(config: SarsaConfig, table_size: usize) -> Result<HeapSarsa, Error> {
    SarsaLambda::new(config, vec![0.0; table_size], vec![0; table_size])
}

/// How tile coordinates become weight indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Memory {
    /// The fixed version-1 hash into `2^bits` weights (the default).
    Hashed {
        /// log2 of the table size.
        bits: u32,
    },
    /// tiles3 with an integer table size: CPython's tuple hash modulo `m`, with silent
    /// collisions (the memory model of Sutton's 2000 code, `hash % MEMORY_SIZE`).
    Modulo {
        /// The table's size.
        m: u32,
    },
    /// tiles3's index hash table with this many indices (no collisions until it fills).
    Iht {
        /// The table's size.
        capacity: u32,
    },
}

/// Settings of one learning run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearningRun {
    /// Tilings of the joint state.
    pub num_tilings: u32,
    /// The learner; `tiles_per_action` must equal `num_tilings`.
    pub config: SarsaConfig,
    /// Tile memory.
    pub memory: Memory,
    /// Step cap per episode.
    pub max_steps: u32,
    /// Episodes to run.
    pub episodes: usize,
}

impl LearningRun {
    /// Sutton's 2000 Mountain Car code: 10 tilings of 9 × 9, a memory of 10000, α = 0.5,
    /// λ = 0.9, ε = 0, γ = 1, no step cap (a cap of 10^6 is never reached).
    pub fn sutton_2000(episodes: usize) -> Self {
        let mut config = SarsaConfig::new(MountainCar2D::ACTIONS, 10);
        config.lambda = 0.9;
        config.epsilon = 0.0;
        config.epsilon_decay = 1.0;
        Self {
            num_tilings: 10,
            config,
            memory: Memory::Iht { capacity: 10_000 },
            max_steps: 1_000_000,
            episodes,
        }
    }

    /// The paper's source task (§5.1): MC2D with 14 tilings, α = 0.5, ε = 0.1 ×0.99 per
    /// episode, λ = 0.95, a 5000-step cap, 2^20 hashed weights.
    pub fn paper_mc2d(episodes: usize) -> Self {
        Self {
            num_tilings: 14,
            config: SarsaConfig::new(MountainCar2D::ACTIONS, 14),
            memory: Memory::Hashed { bits: 20 },
            max_steps: PAPER_MAX_STEPS,
            episodes,
        }
    }

    /// The paper's target task without transfer (§5.1): MC3D with 14 tilings of the 4-D
    /// state and α = 0.2, otherwise as [`LearningRun::paper_mc2d`].
    pub fn paper_mc3d(episodes: usize) -> Self {
        let mut config = SarsaConfig::new(MountainCar3D::ACTIONS, 14);
        config.alpha = 0.2;
        Self {
            num_tilings: 14,
            config,
            memory: Memory::Hashed { bits: 20 },
            max_steps: PAPER_MAX_STEPS,
            episodes,
        }
    }
}

/// What one run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// Steps of every episode, in order (a truncated episode counts `max_steps`).
    pub steps: Vec<u32>,
    /// [`weight_digest`] of the final weights, so two runs can be compared bit for bit.
    pub weight_digest: u64,
}

/// FNV-1a over the IEEE-754 bit patterns of `weights`, in order: equal digests mean
/// (barring a 2^-64 accident) bit-identical weights.
pub fn weight_digest(weights: &[f64]) -> u64 {
    weights.iter().fold(0xCBF2_9CE4_8422_2325, |h, w| {
        w.to_bits()
            .to_le_bytes()
            .iter()
            .fold(h, |h, &b| (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01B3))
    })
}

/// The two Mountain Car tasks as the learning runs build them.
pub trait Task: Environment + Sized {
    /// Number of state variables.
    const INPUTS: usize;

    /// A task with this step cap.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for a cap of 0.
    fn with_cap(max_steps: u32) -> Result<Self, Error>;

    /// The task's tile coder: `num_tilings` joint tilings of its scaled state over
    /// `indexer`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for 0 tilings.
    fn features<I: TileIndexer>(num_tilings: u32, indexer: I) -> Result<JointFeatures<I>, Error>;
}

impl Task for MountainCar2D {
    const INPUTS: usize = 2;
    fn with_cap(max_steps: u32) -> Result<Self, Error> {
        MountainCar2D::new(max_steps)
    }
    fn features<I: TileIndexer>(num_tilings: u32, indexer: I) -> Result<JointFeatures<I>, Error> {
        MountainCar2D::features(num_tilings, indexer)
    }
}

impl Task for MountainCar3D {
    const INPUTS: usize = 4;
    fn with_cap(max_steps: u32) -> Result<Self, Error> {
        MountainCar3D::new(max_steps)
    }
    fn features<I: TileIndexer>(num_tilings: u32, indexer: I) -> Result<JointFeatures<I>, Error> {
        MountainCar3D::features(num_tilings, indexer)
    }
}

/// Runs one episode through the core's stepper ([`td_transfer::episode`]) and returns
/// its length in steps. `offsets` is consulted at every decision, in the order the
/// stepper specifies, and its values join the agent's; `visits` records the tiles of
/// every action taken ([`td_transfer::episode::Stepper::with_visits`]; recording draws
/// nothing and changes no number). Any trace strategy (the lazy default or the eager
/// reference) learns the same way.
///
/// # Errors
/// Any error of the task, the tiling, the offsets or the agent; a visit map smaller than
/// the tile table.
pub fn run_episode<E, I, O, V, S, R>(
    env: &mut E,
    agent: &mut SarsaLambda<Vec<f64>, Vec<u32>, TRACE_CAP, S>,
    features: &mut JointFeatures<I>,
    offsets: &mut O,
    visits: V,
    rng: &mut R,
) -> Result<u32, Error>
where
    E: Environment,
    I: TileIndexer,
    O: OffsetSource<[f64]> + ?Sized,
    V: VisitRecorder,
    S: TraceStrategy,
    R: Rng + ?Sized,
{
    let mut stepper = Stepper::with_visits(
        vec![0u32; agent.config().num_actions * agent.config().tiles_per_action],
        vec![0.0; agent.config().num_actions],
        visits,
    );
    Episodes::new().run(env, agent, &mut stepper, features, offsets, rng)
}

/// One independent learning run of `settings.episodes` episodes from `seed`.
///
/// # Errors
/// Any error of the task, the tiling or the agent (none for the presets).
pub fn learn<T: Task>(settings: &LearningRun, seed: u64) -> Result<RunResult, Error> {
    learn_with::<T, _>(settings, seed, &mut NoTransfer).map(|(_, r)| r)
}

/// [`learn`] with per-decision offsets (a transfer method), returning the trained agent
/// too.
///
/// # Errors
/// Any error of the task, the tiling, the offsets or the agent.
pub fn learn_with<T: Task, O: OffsetSource<[f64]> + ?Sized>(
    settings: &LearningRun,
    seed: u64,
    offsets: &mut O,
) -> Result<(HeapSarsa, RunResult), Error> {
    learn_recording::<T, _, _>(settings, seed, offsets, &mut NoVisits)
}

/// [`learn_with`] recording into `visits` the tiles of every action the agent takes.
///
/// # Errors
/// As [`learn_with`]; a visit map smaller than the tile table.
pub fn learn_recording<T: Task, O: OffsetSource<[f64]> + ?Sized, V: VisitRecorder>(
    settings: &LearningRun,
    seed: u64,
    offsets: &mut O,
    visits: &mut V,
) -> Result<(HeapSarsa, RunResult), Error> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut env = T::with_cap(settings.max_steps)?;
    let mut hashed;
    let mut modulo;
    let mut iht;
    let indexer: &mut dyn TileIndexer = match settings.memory {
        Memory::Hashed { bits } => {
            hashed = HashedTiles::new(bits)?;
            &mut hashed
        }
        Memory::Modulo { m } => {
            modulo = PythonModTiles { m };
            &mut modulo
        }
        Memory::Iht { capacity } => {
            let max_len = 2 + T::INPUTS;
            let (k, s) = IndexHashTable::<Vec<i64>, Vec<u32>>::storage_lengths(capacity, max_len);
            iht = IndexHashTable::new(capacity, max_len, vec![0; k], vec![0; s])?;
            &mut iht
        }
    };
    let mut agent = heap_agent(settings.config, indexer.table_size())?;
    let mut features = T::features(settings.num_tilings, indexer)?;
    let mut steps = Vec::with_capacity(settings.episodes);
    for _ in 0..settings.episodes {
        steps.push(run_episode(
            &mut env,
            &mut agent,
            &mut features,
            offsets,
            &mut *visits,
            &mut rng,
        )?);
    }
    let result = RunResult {
        steps,
        weight_digest: weight_digest(agent.q_function().weights()),
    };
    Ok((agent, result))
}
