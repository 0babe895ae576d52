//! The paper's Mountain Car 2D → 3D transfer experiment (§5.1, Fig. 2, Table 2).
//!
//! Per trial: a source MC2D agent is trained from the trial's own seed and frozen; then
//! each of the five agents learns MC3D from its own seed: no transfer, a random mapping
//! per decision, Q-value reuse with Table 1's mapping, and Value-Addition with the max-Q
//! and with the mean-Q criterion, all over [`td_transfer::mountain_car::mapping_pool`].
//!
//! Seeds: trial `i` of base seed `b` has seed `t = b + i`; its source learns from
//! [`derive_seed`]`(t, 0)` and agent `k` (in [`AGENTS`] order) from `derive_seed(t, k + 1)`.
//!
//! Every source carries MC2D's [`MountainCar2D::observation_box`] and the visit map of
//! its training, so that any [`Reading`] can be run; the two Value-Addition agents decide
//! under [`Settings::reading`] (the other agents have no decision to read).

use crate::mountain_car::records::RecordSettings;
use crate::mountain_car::run::{LearningRun, Memory, learn_recording, learn_with};
use rayon::prelude::*;
use td_transfer::Error;
use td_transfer::episode::NoTransfer;
use td_transfer::mapping::{InterTaskMapping, StateMapping};
use td_transfer::mountain_car::{
    MAX_POSITION, MIN_POSITION, MountainCar2D, MountainCar3D, TABLE_1_MAPPING,
    clamped_mapping_pool, mapping_pool,
};
use td_transfer::qfunction::QMeta;
use td_transfer::reading::Reading;
use td_transfer::recognition::{ObservationBox, VisitMap};
use td_transfer::rng::derive_seed;
use td_transfer::tiles::HashedTiles;
use td_transfer::transfer::{Criterion, FrozenQ, Transfer, TransferMethod};
use td_transfer::value_table::ValueTable;

/// The five agents of §5.1, in the order they are run and reported.
pub const AGENTS: [TransferMethod; 5] = [
    TransferMethod::NoTransfer,
    TransferMethod::RandomMapping,
    TransferMethod::QValueReuse {
        mapping: TABLE_1_MAPPING,
    },
    TransferMethod::ValueAddition(Criterion::MaxQ),
    TransferMethod::ValueAddition(Criterion::MeanQ),
];

/// The number of mappings in the pool.
pub const POOL_SIZE: usize = 7;

/// The paper's steps-to-goal thresholds for time-to-threshold (Fig. 2's x axis).
pub const THRESHOLDS: [f64; 8] = [4000.0, 3000.0, 2000.0, 1000.0, 750.0, 500.0, 400.0, 300.0];

/// Episodes averaged by the time-to-threshold criterion.
pub const THRESHOLD_WINDOW: usize = 10;

/// Settings of the experiment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Source training (the paper: MC2D, 1600 episodes).
    pub source: LearningRun,
    /// Target learning (the paper: MC3D, α = 0.2).
    pub target: LearningRun,
    /// Use [`td_transfer::mountain_car::clamped_mapping_pool`] instead of the paper's
    /// unclamped pool (an investigation, not the paper's method).
    pub clamp_source_states: bool,
    /// The reading of Algorithm 1 the Value-Addition agents decide under.
    pub reading: Reading,
}

impl Settings {
    /// The paper's settings with `source_episodes` and `target_episodes`, under
    /// [`Reading::PAPER`].
    pub fn paper(source_episodes: usize, target_episodes: usize) -> Self {
        Self {
            source: LearningRun::paper_mc2d(source_episodes),
            target: LearningRun::paper_mc3d(target_episodes),
            clamp_source_states: false,
            reading: Reading::PAPER,
        }
    }

    /// The settings a record file describes: the paper's, with its episodes, source table
    /// size, clamping and reading.
    pub fn of(record: &RecordSettings) -> Self {
        let mut s = Self::paper(record.source_episodes, record.target_episodes);
        s.source.memory = Memory::Hashed {
            bits: record.source_bits,
        };
        s.clamp_source_states = record.clamp_source_states;
        s.reading = record.reading;
        s
    }
}

/// A frozen MC2D source with its observation box and the visit map of its training.
pub type Source = FrozenQ<Vec<f64>, Vec<u8>>;

/// How one agent's mapping choices were spread over the pool in one trial.
#[derive(Debug, Clone, PartialEq)]
pub struct Usage {
    /// Decisions recorded.
    pub decisions: u64,
    /// Decisions that chose each mapping.
    pub chosen: [u64; POOL_SIZE],
    /// Sum of the MC3D states `[x, y, ẋ, ẏ]` where each mapping was chosen.
    pub state_sum: [[f64; 4]; POOL_SIZE],
}

impl Usage {
    /// No decisions.
    pub fn empty() -> Self {
        Self {
            decisions: 0,
            chosen: [0; POOL_SIZE],
            state_sum: [[0.0; 4]; POOL_SIZE],
        }
    }

    /// Adds `other`'s counts.
    pub fn add(&mut self, other: &Usage) {
        self.decisions += other.decisions;
        for i in 0..POOL_SIZE {
            self.chosen[i] += other.chosen[i];
            for d in 0..4 {
                self.state_sum[i][d] += other.state_sum[i][d];
            }
        }
    }

    /// Share of decisions, in `[0, 1]`, that chose mapping `i`.
    pub fn share(&self, i: usize) -> f64 {
        if self.decisions == 0 {
            0.0
        } else {
            self.chosen[i] as f64 / self.decisions as f64
        }
    }

    /// Mean state where mapping `i` was chosen, if it ever was.
    pub fn mean_state(&self, i: usize) -> Option<[f64; 4]> {
        (self.chosen[i] > 0).then(|| self.state_sum[i].map(|s| s / self.chosen[i] as f64))
    }
}

/// One agent's run in one trial.
#[derive(Debug, Clone, PartialEq)]
pub struct AgentRun {
    /// The method's name ([`TransferMethod::name`]).
    pub agent: String,
    /// The trial index.
    pub trial: usize,
    /// The seed the agent learned from.
    pub seed: u64,
    /// Steps of every target episode.
    pub steps: Vec<u32>,
    /// Mapping usage (all zero for no transfer).
    pub usage: Usage,
}

/// Everything one trial measured.
#[derive(Debug, Clone, PartialEq)]
pub struct TrialResult {
    /// The trial index.
    pub trial: usize,
    /// Steps of every source episode.
    pub source_steps: Vec<u32>,
    /// One run per agent, in [`AGENTS`] order.
    pub agents: Vec<AgentRun>,
}

/// The shape of a paper-style MC2D source agent, as its tile coder describes itself
/// ([`td_transfer::qfunction::JointFeatures::meta`]).
///
/// # Errors
/// [`Error::InvalidParameter`] for a memory other than hashed tiles, 0 tilings or bits
/// out of range.
pub fn source_meta(source: &LearningRun) -> Result<QMeta, Error> {
    let bits = match source.memory {
        crate::mountain_car::run::Memory::Hashed { bits } => bits,
        _ => {
            return Err(Error::InvalidParameter {
                name: "source memory",
                expected: "hashed tiles (a frozen source is looked up read-only)",
            });
        }
    };
    Ok(MountainCar2D::features(source.num_tilings, HashedTiles::new(bits)?)?.meta())
}

/// Trains a source agent from `seed` and freezes it, with MC2D's observation box and
/// the tiles its training visited (recording changes no number of the training).
///
/// # Errors
/// Any error of learning, or a non-hashed source memory.
pub fn train_source(source: &LearningRun, seed: u64) -> Result<(Source, Vec<u32>), Error> {
    let meta = source_meta(source)?;
    let weights = meta.num_weights();
    let mut visits = VisitMap::new(vec![0u8; VisitMap::<Vec<u8>>::bytes_for(weights)], weights)?;
    let (agent, result) =
        learn_recording::<MountainCar2D, _, _>(source, seed, &mut NoTransfer, &mut visits)?;
    let frozen = FrozenQ::new(meta, agent.q_function().weights().to_vec())?
        .with_observation_box(MountainCar2D::observation_box())?
        .with_visits(visits)?;
    Ok((frozen, result.steps))
}

/// A trial's frozen source with its values tabulated over the pool's reach
/// ([`source_table`]): what the agents read (the source's values bit for bit). `V` holds
/// the source's visit map, as in [`FrozenQ`].
pub type SourceTable<'a, V = Vec<u8>> = ValueTable<'a, Vec<f64>, Vec<f64>, V>;

/// `source` tabulated over [`pool_reach`] (4.2 MB), once per trial for all its agents.
///
/// # Errors
/// None in practice for a source of [`source_meta`]'s shape; the errors of
/// [`ValueTable::new`] otherwise.
pub fn source_table<V: AsRef<[u8]>>(
    source: &FrozenQ<Vec<f64>, V>,
) -> Result<SourceTable<'_, V>, Error> {
    let bounds = pool_reach()?;
    let len = SourceTable::<V>::storage_len(source.meta(), &bounds)?;
    ValueTable::new(source, &bounds, vec![0.0; len])
}

/// Runs one agent on the target task with `source` frozen.
///
/// # Errors
/// Any error of learning or transfer.
pub fn run_agent(
    method: TransferMethod,
    source: &SourceTable,
    settings: &Settings,
    seed: u64,
) -> Result<(Vec<u32>, Usage), Error> {
    if settings.clamp_source_states {
        run_with_pool(
            method,
            source,
            &settings.target,
            settings.reading,
            seed,
            &clamped_mapping_pool(),
        )
    } else {
        run_with_pool(
            method,
            source,
            &settings.target,
            settings.reading,
            seed,
            &mapping_pool(),
        )
    }
}

fn run_with_pool<S: StateMapping>(
    method: TransferMethod,
    source: &SourceTable,
    target: &LearningRun,
    reading: Reading,
    seed: u64,
    pool: &[InterTaskMapping<S>],
) -> Result<(Vec<u32>, Usage), Error> {
    // Capacities of the paper's pool (7 mappings of a 4-variable state; a joint source has
    // no terms to cache), so that a decision's scan is sized for 7 mappings, not 128.
    let mut transfer = Transfer::<_, _, S, POOL_SIZE, 4, 0>::with_capacity(method, source, pool)?
        .with_reading(reading)?;
    let (_, result) = learn_with::<MountainCar3D, _>(target, seed, &mut transfer)?;
    let u = transfer.usage();
    let mut usage = Usage::empty();
    usage.decisions = u.decisions();
    let mut mean = [0.0; 4];
    for i in 0..POOL_SIZE {
        usage.chosen[i] = u.chosen(i);
        if u.mean_state(i, &mut mean)? {
            usage.state_sum[i] = mean.map(|m| m * u.chosen(i) as f64);
        }
    }
    Ok((result.steps, usage))
}

/// The MC2D states the paper's pool (and its clamped variant) reaches from MC3D, the box
/// over which [`source_table`] tabulates the source: a
/// mapping feeds each MC2D input from a position (in [−1.2, 0.6]) or a velocity (in
/// [−0.07, 0.07]; mappings 4 and 6 put a position into MC2D's velocity), so both inputs
/// range over [−1.2, 0.6]. With 14 tilings that is 120 × 1441 cells: 518,760 values
/// (4.2 MB) to tabulate.
///
/// # Errors
/// None in practice: the bounds are finite and ordered.
pub fn pool_reach() -> Result<ObservationBox, Error> {
    ObservationBox::new(&[MIN_POSITION; 2], &[MAX_POSITION; 2])
}

/// Runs trial `trial` of base seed `base_seed`: trains its source, then every agent.
///
/// # Errors
/// Any error of learning or transfer.
pub fn run_trial(settings: &Settings, base_seed: u64, trial: usize) -> Result<TrialResult, Error> {
    let t = crate::trials::trial_seed(base_seed, trial);
    let (source, source_steps) = train_source(&settings.source, derive_seed(t, 0))?;
    let source = source_table(&source)?;
    // The agents are independent given the source: as tasks of the caller's thread pool
    // (`crate::trials::run_parallel`), a thread that finished its trials takes the agents
    // of another instead of idling (15 trials on 2 threads would otherwise take 8 trial
    // lengths). Collected in `AGENTS` order, so no number depends on it.
    let agents = AGENTS
        .par_iter()
        .enumerate()
        .map(|(k, &method)| {
            let seed = derive_seed(t, k as u64 + 1);
            let (steps, usage) = run_agent(method, &source, settings, seed)?;
            Ok(AgentRun {
                agent: method.name().to_string(),
                trial,
                seed,
                steps,
                usage,
            })
        })
        .collect::<Result<Vec<_>, Error>>()?;
    Ok(TrialResult {
        trial,
        source_steps,
        agents,
    })
}

/// Time to threshold (Fig. 2): the first episode `e` (1-based) at which the mean steps of
/// episodes `e − window + 1 ..= e` is at or below `threshold`, with the environment steps
/// of episodes `1..=e`. `None` (censored) if no window gets there.
pub fn time_to_threshold(steps: &[u32], threshold: f64, window: usize) -> Option<(usize, u64)> {
    let mut total = 0u64;
    let mut window_sum = 0u64;
    for (e, &s) in steps.iter().enumerate() {
        total += u64::from(s);
        window_sum += u64::from(s);
        if e >= window {
            window_sum -= u64::from(steps[e - window]);
        }
        if e + 1 >= window && window_sum as f64 / window as f64 <= threshold {
            return Some((e + 1, total));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_to_threshold_by_hand() {
        let steps = [5000, 5000, 3000, 1000, 1000, 500];
        // Windows of 2: 5000, 4000, 2000, 1000, 750.
        assert_eq!(time_to_threshold(&steps, 4000.0, 2), Some((3, 13000)));
        assert_eq!(time_to_threshold(&steps, 1000.0, 2), Some((5, 15000)));
        assert_eq!(time_to_threshold(&steps, 750.0, 2), Some((6, 15500)));
        assert_eq!(time_to_threshold(&steps, 700.0, 2), None);
        assert_eq!(time_to_threshold(&steps[..1], 9000.0, 2), None);
    }
}
