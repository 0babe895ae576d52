//! Keepaway on the std side: heap-backed keeper learners, policy measurements and
//! learning runs over the core's simulator ([`td_transfer::keepaway`]).

use rand_core::{Rng, SeedableRng};
use td_transfer::episode::OffsetSource;
use td_transfer::keepaway::learn::{
    EpisodeSummary, KeepawayTiles, KeeperView, NUM_TILINGS, run_episode, run_episode_with,
    sarsa_config,
};
use td_transfer::keepaway::mapping::{KeepawayMapping, mapping_pool};
use td_transfer::keepaway::state::{check_counts, state_len};
use td_transfer::keepaway::{EpisodeEnd, Keepaway, KeepawayConfig, KeeperPolicy, Step};
use td_transfer::mapping::InterTaskMapping;
use td_transfer::recognition::VisitMap;
use td_transfer::term_table::TermTable;
use td_transfer::tiles::{HashedTiles, TabulatedTiles};
use td_transfer::transfer::{FrozenQ, Transfer, TransferMethod};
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
    train(config, episodes, seed).map(|(eps, _)| eps)
}

/// A learning run that also returns the trained keepers.
///
/// # Errors
/// The simulator's and learners' errors.
pub fn train(
    config: KeepawayConfig,
    episodes: usize,
    seed: u64,
) -> Result<(Vec<EpisodeSummary>, Vec<KeeperAgent>), Error> {
    train_while(config, seed, |eps| eps.len() < episodes)
}

/// A learning run that plays another episode while `go_on(episodes so far)` is true
/// (checked before each episode, so `go_on(&[])` false plays none). The episodes are
/// those of [`learning_run`] with the same seed: a run stopped by any rule is a prefix
/// of a longer one.
///
/// # Errors
/// The simulator's and learners' errors.
pub fn learning_run_while(
    config: KeepawayConfig,
    seed: u64,
    go_on: impl FnMut(&[EpisodeSummary]) -> bool,
) -> Result<Vec<EpisodeSummary>, Error> {
    train_while(config, seed, go_on).map(|(eps, _)| eps)
}

/// [`train`] with [`learning_run_while`]'s stopping rule.
fn train_while(
    config: KeepawayConfig,
    seed: u64,
    mut go_on: impl FnMut(&[EpisodeSummary]) -> bool,
) -> Result<(Vec<EpisodeSummary>, Vec<KeeperAgent>), Error> {
    let config = config.with_policy(KeeperPolicy::Learning);
    let mut sim = Keepaway::new(config)?;
    let tiles = KeepawayTiles::new(config.keepers, config.takers)?;
    let mut indexer = keeper_indexer(config.keepers, config.takers)?;
    let mut agents = keeper_agents(config.keepers, config.takers)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut eps = Vec::new();
    while go_on(&eps) {
        eps.push(run_episode(
            &mut sim,
            &mut agents,
            &tiles,
            &mut indexer,
            &mut rng,
        )?);
    }
    Ok((eps, agents))
}

/// A frozen source keeper: its weights, its task's observation box and, when its
/// training recorded one, the visit map of its tiles.
pub type KeeperSource = FrozenQ<Vec<f64>, Vec<u8>>;

/// One all-clear visit map per keeper of a `keepers` v `takers` task's tables, for
/// [`td_transfer::keepaway::learn::run_episode_recording`].
///
/// # Errors
/// [`Error::InvalidParameter`] for counts out of range.
pub fn keeper_visit_maps(keepers: usize, takers: usize) -> Result<Vec<VisitMap<Vec<u8>>>, Error> {
    check_counts(keepers, takers)?;
    let weights = 1usize << TABLE_BITS;
    (0..keepers)
        .map(|_| VisitMap::new(vec![0; VisitMap::<Vec<u8>>::bytes_for(weights)], weights))
        .collect()
}

/// The frozen Q-functions of trained keepers of a `keepers` v `takers` task, with the
/// task's observation box on the 25 × 25 m region ([`KeepawayConfig::observation_box`])
/// and, if given, each keeper's visit map (`visits[i]` for keeper `i`).
///
/// # Errors
/// The errors of [`KeepawayTiles::q_meta`], [`FrozenQ::new`] and
/// [`FrozenQ::with_visits`]; [`Error::LengthMismatch`] unless there is one map per agent.
pub fn freeze(
    agents: &[KeeperAgent],
    keepers: usize,
    takers: usize,
    visits: Option<&[VisitMap<Vec<u8>>]>,
) -> Result<Vec<KeeperSource>, Error> {
    let meta = KeepawayTiles::new(keepers, takers)?.q_meta(TABLE_BITS)?;
    // The sources learn on the paper's 25 × 25 m region (`KeepawayConfig::new`).
    let bounds = KeepawayConfig::new(keepers, takers).observation_box()?;
    if let Some(v) = visits
        && v.len() != agents.len()
    {
        return Err(Error::LengthMismatch {
            what: "visit maps",
            expected: agents.len(),
            actual: v.len(),
        });
    }
    agents
        .iter()
        .enumerate()
        .map(|(i, a)| {
            FrozenQ::new(meta, a.q_function().weights().to_vec())?
                .with_observation_box(bounds)?
                .with_optional_visits(visits.map(|v| v[i].clone()))
        })
        .collect()
}

/// The keepers' weight-index source for a `keepers` v `takers` task: [`HashedTiles`] of
/// 2^[`TABLE_BITS`] entries with the tiles of values up to [`TERM_TABLE_WIDTHS`] tile
/// widths tabulated ([`TabulatedTiles`]; the same indices, copied instead of hashed).
///
/// # Errors
/// [`Error::InvalidParameter`] for counts outside 2..=6 keepers, 1..=5 takers.
pub fn keeper_indexer(keepers: usize, takers: usize) -> Result<TabulatedTiles<Vec<u32>>, Error> {
    check_counts(keepers, takers)?;
    let vars = state_len(keepers, takers);
    // Coordinates 0..=TERM_TABLE_WIDTHS: every value below that many widths.
    let coords = TERM_TABLE_WIDTHS as usize + 1;
    let len = TabulatedTiles::<Vec<u32>>::storage_len(NUM_TILINGS, vars, keepers, coords).ok_or(
        Error::InvalidParameter {
            name: "tabulated tiles shape",
            expected: "a table whose size fits usize",
        },
    )?;
    TabulatedTiles::new(
        HashedTiles::new(TABLE_BITS)?,
        NUM_TILINGS,
        vars,
        keepers,
        coords,
        vec![0; len],
    )
}

/// Tile widths from 0 of every source variable whose terms [`term_tables`] tabulate:
/// 18 covers angles up to 180° at 10° and distances up to 54 m at 3 m (the field's
/// diagonal is 35.4 m); a value beyond is computed from the weights, with the same result.
pub const TERM_TABLE_WIDTHS: u32 = 18;

/// A frozen source keeper with its terms tabulated ([`TermTable`]).
pub type SourceTable<'a> = TermTable<'a, Vec<f64>, Vec<f64>, Vec<u8>>;

/// The source keepers' [`SourceTable`]s, [`TERM_TABLE_WIDTHS`] wide: the values of the
/// frozen keepers bit for bit, at a table read per term.
///
/// # Errors
/// The errors of [`TermTable::new`] (a source that is not per-variable).
pub fn term_tables(sources: &[KeeperSource]) -> Result<Vec<SourceTable<'_>>, Error> {
    sources
        .iter()
        .map(|f| {
            let len = SourceTable::storage_len(f.meta(), TERM_TABLE_WIDTHS).ok_or(
                Error::InvalidParameter {
                    name: "term table widths",
                    expected: "a table whose size fits usize",
                },
            )?;
            TermTable::new(f, TERM_TABLE_WIDTHS, vec![0.0; len])
        })
        .collect()
}

/// One target keeper's transfer: its source keeper's table and the mapping pool.
pub type KeeperTransfer<'a> =
    Transfer<&'a SourceTable<'a>, Vec<InterTaskMapping<KeepawayMapping>>, KeepawayMapping>;

/// The keepers' transfers as the keepaway driver's offset source: keeper `i` maps the
/// positions it sees ([`Keepaway::positions`]) through `transfers[i]`. The mappings draw
/// from their own stream (seeded `seed ^ 0x9e37_79b9_7f4a_7c15`), not the simulator's, so
/// a transfer method that draws (a random mapping) leaves the learning run's stream as it
/// is; `on_offsets` sees every offset vector added.
pub struct KeeperOffsets<'a, F> {
    transfers: Vec<KeeperTransfer<'a>>,
    positions: Vec<f64>,
    rng: Xoshiro256PlusPlus,
    on_offsets: F,
}

impl<F> std::fmt::Debug for KeeperOffsets<'_, F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("KeeperOffsets")
            .field("keepers", &self.transfers.len())
            .finish_non_exhaustive()
    }
}

impl<'a, F: FnMut(&[f64])> KeeperOffsets<'a, F> {
    /// The offsets of `transfers` (one per target keeper) on a task with `players`
    /// players in all, for a run seeded `seed`.
    pub fn new(
        transfers: Vec<KeeperTransfer<'a>>,
        players: usize,
        seed: u64,
        on_offsets: F,
    ) -> Self {
        Self {
            transfers,
            positions: vec![0.0; 2 * players],
            rng: Xoshiro256PlusPlus::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15),
            on_offsets,
        }
    }

    /// The keepers' transfers, whose [`Transfer::usage`] counts the mappings chosen.
    pub fn transfers(&self) -> &[KeeperTransfer<'a>] {
        &self.transfers
    }
}

impl<F: FnMut(&[f64])> OffsetSource<KeeperView<'_>> for KeeperOffsets<'_, F> {
    fn offsets<R: Rng + ?Sized>(
        &mut self,
        x: &KeeperView<'_>,
        _: &mut R,
        out: &mut [f64],
    ) -> Result<Option<usize>, Error> {
        x.sim.positions(x.keeper, &mut self.positions)?;
        let used = self.transfers[x.keeper].offsets(&self.positions, &mut self.rng, out)?;
        if used.is_some() {
            (self.on_offsets)(out);
        }
        Ok(used)
    }
}

/// A learning run on `target` where target keeper `i` adds the offsets of `method` from
/// source keeper `i mod Ks` (`sources` frozen on a `source` = (Ks, Ts) task) over all
/// `C(Kt−1, Ks−1)·C(Tt, Ts)` mappings, which read the positions seen by the keeper.
///
/// # Errors
/// The simulator's, learners' and transfer's errors.
pub fn transfer_run(
    target: KeepawayConfig,
    sources: &[KeeperSource],
    source: (usize, usize),
    method: TransferMethod,
    episodes: usize,
    seed: u64,
) -> Result<Vec<EpisodeSummary>, Error> {
    let config = target.with_policy(KeeperPolicy::Learning);
    let (k, t) = (config.keepers, config.takers);
    let pool: Vec<InterTaskMapping<_>> = mapping_pool((k, t), source)?.iter().copied().collect();
    let tables = term_tables(sources)?;
    let transfers = (0..k)
        .map(|i| Transfer::new(method, &tables[i % tables.len()], pool.clone()))
        .collect::<Result<Vec<_>, _>>()?;
    let mut offsets = KeeperOffsets::new(transfers, k + t, seed, |_: &[f64]| {});
    let mut sim = Keepaway::new(config)?;
    let tiles = KeepawayTiles::new(k, t)?;
    let mut indexer = keeper_indexer(k, t)?;
    let mut agents = keeper_agents(k, t)?;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..episodes)
        .map(|_| {
            run_episode_with(
                &mut sim,
                &mut agents,
                &tiles,
                &mut indexer,
                &mut rng,
                &mut offsets,
            )
        })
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
