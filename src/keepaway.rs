//! Keepaway on the std side: heap-backed keeper learners, policy measurements and
//! learning runs over the core's simulator ([`td_transfer::keepaway`]).

use rand_core::SeedableRng;
use td_transfer::keepaway::learn::{EpisodeSummary, KeepawayTiles, run_episode, sarsa_config};
use td_transfer::keepaway::{EpisodeEnd, Keepaway, KeepawayConfig, KeeperPolicy, Step};
use td_transfer::tiles::HashedTiles;
use td_transfer::{Error, SarsaLambda, Xoshiro256PlusPlus};

/// Live-trace capacity of a keeper learner (λ = 0 keeps one decision's tiles live:
/// 32 × 31 for 6v5).
pub const TRACE_CAP: usize = 1024;

/// A keeper learner whose weights and trace map live on the heap.
pub type KeeperAgent = SarsaLambda<Vec<f64>, Vec<u32>, TRACE_CAP>;

/// Weight-table size of each keeper learner as a power of two (2^18 weights).
pub const TABLE_BITS: u32 = 18;

/// Mean and spread of episode durations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DurationStats {
    /// Episodes measured.
    pub episodes: usize,
    /// Mean duration, seconds.
    pub mean_seconds: f64,
    /// Standard deviation of the duration, seconds.
    pub sd_seconds: f64,
    /// Fraction of episodes that ended with the ball out of the region.
    pub out_fraction: f64,
}

impl DurationStats {
    /// Summarises episode summaries.
    pub fn of(eps: &[EpisodeSummary]) -> Self {
        let n = eps.len().max(1) as f64;
        let mean = eps.iter().map(|e| e.seconds()).sum::<f64>() / n;
        let var = eps
            .iter()
            .map(|e| (e.seconds() - mean).powi(2))
            .sum::<f64>()
            / (n - 1.0).max(1.0);
        let out = eps.iter().filter(|e| e.end == EpisodeEnd::BallOut).count() as f64 / n;
        Self {
            episodes: eps.len(),
            mean_seconds: mean,
            sd_seconds: var.sqrt(),
            out_fraction: out,
        }
    }
}

/// One episode of a fixed (non-learning) policy from the start layout.
///
/// # Errors
/// The simulator's errors; [`Error::InvalidParameter`] for the learning policy.
pub fn fixed_policy_episode(
    sim: &mut Keepaway,
    rng: &mut Xoshiro256PlusPlus,
) -> Result<EpisodeSummary, Error> {
    sim.reset(rng);
    loop {
        match sim.step(rng)? {
            Step::Cycle => {}
            Step::Decision { .. } => {
                return Err(Error::InvalidParameter {
                    name: "policy",
                    expected: "a fixed keeper policy",
                });
            }
            Step::Ended(end) => {
                return Ok(EpisodeSummary {
                    cycles: sim.cycle(),
                    end,
                    decisions: 0,
                });
            }
        }
    }
}

/// Runs `episodes` episodes of `policy` on `config`'s task with the seed `seed`.
///
/// # Errors
/// The simulator's errors.
pub fn measure_policy(
    config: KeepawayConfig,
    policy: KeeperPolicy,
    episodes: usize,
    seed: u64,
) -> Result<Vec<EpisodeSummary>, Error> {
    let mut sim = Keepaway::new(config.with_policy(policy))?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..episodes)
        .map(|_| fixed_policy_episode(&mut sim, &mut rng))
        .collect()
}

/// K learning keepers (one zero-initialised [`KeeperAgent`] per keeper) with the paper's
/// settings ([`sarsa_config`]).
///
/// # Errors
/// The errors of [`SarsaLambda::new`].
pub fn keeper_agents(keepers: usize, takers: usize) -> Result<Vec<KeeperAgent>, Error> {
    let size = 1usize << TABLE_BITS;
    (0..keepers)
        .map(|_| {
            SarsaLambda::new(
                sarsa_config(keepers, takers),
                vec![0.0; size],
                vec![0; size],
            )
        })
        .collect()
}

/// A learning run: `episodes` episodes of Sarsa keepers on `config`'s task.
///
/// # Errors
/// The simulator's and learners' errors.
pub fn learning_run(
    config: KeepawayConfig,
    episodes: usize,
    seed: u64,
) -> Result<Vec<EpisodeSummary>, Error> {
    let config = config.with_policy(KeeperPolicy::Learning);
    let mut sim = Keepaway::new(config)?;
    let tiles = KeepawayTiles::new(config.keepers, config.takers)?;
    let mut indexer = HashedTiles::new(TABLE_BITS)?;
    let mut agents = keeper_agents(config.keepers, config.takers)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..episodes)
        .map(|_| run_episode(&mut sim, &mut agents, &tiles, &mut indexer, &mut rng))
        .collect()
}

/// Moving average of episode durations over `window` episodes, against cumulated
/// simulated hours: `(hours at the window's end, mean seconds)`, one point every
/// `every` episodes once the window is full (or from the start when it is shorter).
pub fn learning_curve(eps: &[EpisodeSummary], window: usize, every: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut hours = 0.0;
    let mut sum = 0.0;
    for (i, e) in eps.iter().enumerate() {
        hours += e.seconds() / 3600.0;
        sum += e.seconds();
        if i >= window {
            sum -= eps[i - window].seconds();
        }
        let n = (i + 1).min(window);
        if (i + 1) % every.max(1) == 0 {
            out.push((hours, sum / n as f64));
        }
    }
    out
}
