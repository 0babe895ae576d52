//! A team of learning keepers on the core's Keepaway simulator, advanced one 100 ms cycle
//! per call, for the page's real-time view.
//!
//! [`Team::cycle`] is [`td_transfer::keepaway::learn::run_episode_with`]'s loop body, run
//! one cycle at a time: the same calls in the same order on the same generator, so a team
//! seeded `s` plays `td_transfer_lab::keepaway::run::learning_run` (from scratch) or
//! `transfer_run` (with a transfer method) seeded `s` with the same perception model
//! (`full` or `server`, [`Perception`]) episode for episode, which the native tests
//! check. The learners' settings are the lab's: the framework's Sarsa
//! ([`sarsa_config`]), 2^18 hashed weights per keeper, a 1024-entry trace list.

use alloc::rc::Rc;
use alloc::vec;
use alloc::vec::Vec;

use rand_core::{Rng, SeedableRng};
use td_transfer::episode::{OffsetSource, Stepper};
use td_transfer::keepaway::learn::{KeepawayTiles, KeeperFeatures, KeeperView, sarsa_config};
use td_transfer::keepaway::mapping::{KeepawayMapping, mapping_pool};
use td_transfer::keepaway::{EpisodeEnd, Keepaway, KeepawayConfig, KeeperPolicy, Perception, Step};
use td_transfer::mapping::InterTaskMapping;
use td_transfer::tiles::HashedTiles;
use td_transfer::transfer::{FrozenQ, Transfer, TransferMethod};
use td_transfer::{Error, SarsaLambda, Xoshiro256PlusPlus};

use crate::engine::SharedSource;

/// log2 of each keeper's weight table (the lab's `TABLE_BITS`).
pub const TABLE_BITS: u32 = 18;
/// Live-trace capacity of a keeper learner (the lab's keepaway `TRACE_CAP`).
pub const TRACE_CAP: usize = 1024;
/// The seed of the transfer methods' own stream is the run's seed XOR this (as the lab's
/// `KeeperOffsets`), so that a method that draws leaves the run's stream as it is.
pub const MAPPING_STREAM: u64 = 0x9e37_79b9_7f4a_7c15;

/// A keeper learner with heap-backed weights and trace positions.
pub type KeeperAgent = SarsaLambda<Vec<f64>, Vec<u32>, TRACE_CAP>;
/// The subset mappings of a target task to a source task.
pub type Pool = Vec<InterTaskMapping<KeepawayMapping>>;

/// Frozen keepers of a source task: keeper `i` of a target team transfers from
/// `keepers[i mod Ks]`.
#[derive(Debug, Clone)]
pub struct SourceTeam {
    /// The source task, (keepers, takers).
    pub task: (usize, usize),
    /// One frozen Q-function per source keeper.
    pub keepers: Vec<SharedSource>,
}

/// The keepers' transfers, one per target keeper, over the positions that keeper sees.
#[derive(Debug)]
struct KeeperTransfers {
    transfers: Vec<Transfer<SharedSource, Pool, KeepawayMapping>>,
    positions: Vec<f64>,
    rng: Xoshiro256PlusPlus,
}

/// No offsets, or the keepers' transfers.
#[derive(Debug)]
struct TeamOffsets(Option<KeeperTransfers>);

impl OffsetSource<KeeperView<'_>> for TeamOffsets {
    fn offsets<R: Rng + ?Sized>(
        &mut self,
        x: &KeeperView<'_>,
        _: &mut R,
        out: &mut [f64],
    ) -> Result<Option<usize>, Error> {
        let Some(t) = &mut self.0 else {
            return Ok(None);
        };
        x.sim.positions(x.keeper, &mut t.positions)?;
        t.transfers[x.keeper].offsets(&t.positions, &mut t.rng, out)
    }
}

/// A team of K learning keepers against T hand-coded takers on the paper's 25 × 25 m
/// region, one episode after another, every player perceiving the field by one
/// [`Perception`] model.
#[derive(Debug)]
pub struct Team {
    sim: Keepaway,
    tiles: KeepawayTiles,
    indexer: HashedTiles,
    agents: Vec<KeeperAgent>,
    stepper: Stepper<Vec<u32>, Vec<f64>>,
    offsets: TeamOffsets,
    pool: Pool,
    rng: Xoshiro256PlusPlus,
    in_episode: bool,
    finished: Vec<u32>,
    kept_keepers: Vec<u32>,
    kept_takers: Vec<u32>,
    positions: Vec<f64>,
}

impl Team {
    /// Zero-weight keepers of a `keepers` v `takers` task (2..=6 v 1..=5) whose players
    /// perceive the field by `perception` ([`KeepawayConfig::perception`]), seeded
    /// `seed`, learning from scratch (`source` `None`) or adding `method`'s offsets from
    /// `source`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for counts out of range or a source task larger than
    /// the target; the errors of [`Transfer::new`].
    pub fn new(
        keepers: usize,
        takers: usize,
        perception: Perception,
        seed: u64,
        transfer: Option<(TransferMethod, &SourceTeam)>,
    ) -> Result<Self, Error> {
        let config = KeepawayConfig::new(keepers, takers)
            .with_policy(KeeperPolicy::Learning)
            .with_perception(perception);
        config.validate()?;
        let sim = Keepaway::new(config)?;
        let tiles = KeepawayTiles::new(keepers, takers)?;
        let size = 1usize << TABLE_BITS;
        let agents = (0..keepers)
            .map(|_| {
                SarsaLambda::new(
                    sarsa_config(keepers, takers),
                    vec![0.0; size],
                    vec![0; size],
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        let (offsets, pool) = match transfer {
            None => (None, Vec::new()),
            Some((method, source)) => {
                let pool: Pool = mapping_pool((keepers, takers), source.task)?
                    .iter()
                    .copied()
                    .collect();
                let transfers = (0..keepers)
                    .map(|i| {
                        let s = source.keepers[i % source.keepers.len()].clone();
                        Transfer::new(method, s, pool.clone())
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                let t = KeeperTransfers {
                    transfers,
                    positions: vec![0.0; 2 * (keepers + takers)],
                    rng: Xoshiro256PlusPlus::seed_from_u64(seed ^ MAPPING_STREAM),
                };
                (Some(t), pool)
            }
        };
        Ok(Self {
            stepper: Stepper::new(
                vec![0; keepers * tiles.tiles_per_action()],
                vec![0.0; keepers],
            ),
            indexer: HashedTiles::new(TABLE_BITS)?,
            sim,
            tiles,
            agents,
            offsets: TeamOffsets(offsets),
            pool,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
            in_episode: false,
            finished: Vec::new(),
            kept_keepers: Vec::new(),
            kept_takers: Vec::new(),
            positions: vec![0.0; 2 * (keepers + takers)],
        })
    }

    /// One simulator cycle (starting an episode first if none is running); returns the
    /// episode's duration in cycles when this cycle ended it.
    ///
    /// # Errors
    /// The simulator's, learners' and transfer's errors; after one the team should be
    /// dropped.
    pub fn cycle(&mut self) -> Result<Option<u32>, Error> {
        if !self.in_episode {
            for a in &mut self.agents {
                a.abort_episode();
            }
            self.sim.reset(&mut self.rng);
            self.in_episode = true;
            self.kept_keepers.clear();
            self.kept_takers.clear();
        }
        let mut features = KeeperFeatures {
            tiles: &self.tiles,
            indexer: &mut self.indexer,
        };
        match self.sim.step(&mut self.rng)? {
            Step::Cycle => Ok(None),
            Step::Decision { keeper, since_last } => {
                let view = KeeperView {
                    sim: &self.sim,
                    keeper,
                };
                let agent = &mut self.agents[keeper];
                let action = match since_last {
                    Some(c) if agent.in_episode() => self.stepper.step(
                        agent,
                        f64::from(c) * 0.1,
                        c.max(1),
                        &view,
                        &mut features,
                        &mut self.offsets,
                        &mut self.rng,
                    )?,
                    _ => self.stepper.start(
                        agent,
                        &view,
                        &mut features,
                        &mut self.offsets,
                        &mut self.rng,
                    )?,
                };
                self.note_mapping(keeper)?;
                self.sim.decide(keeper, action)?;
                Ok(None)
            }
            Step::Ended(end) => {
                for (i, agent) in self.agents.iter_mut().enumerate() {
                    if !agent.in_episode() {
                        continue;
                    }
                    let c = self.sim.cycles_since_decision(i).unwrap_or(0);
                    if end == EpisodeEnd::TimeLimit {
                        let view = KeeperView {
                            sim: &self.sim,
                            keeper: i,
                        };
                        self.stepper.truncate(
                            agent,
                            f64::from(c) * 0.1,
                            c.max(1),
                            &view,
                            &mut features,
                            &mut self.offsets,
                            &mut self.rng,
                        )?;
                    } else {
                        agent.end_episode(f64::from(c) * 0.1)?;
                    }
                }
                self.in_episode = false;
                let n = self.sim.cycle();
                self.finished.push(n);
                Ok(Some(n))
            }
        }
    }

    /// Records which players the mapping chosen at `keeper`'s decision keeps: the holder,
    /// the teammates and takers of the mapping's distance ranks, as player indices.
    ///
    /// The ranks are of the positions `keeper` decides from: the true ones under
    /// [`Perception::Full`], its world model's estimates under [`Perception::Server`].
    /// Each ranked position is given to the player of its team, not yet kept, whose true
    /// position is closest to it: under Full that is the player standing there.
    fn note_mapping(&mut self, keeper: usize) -> Result<(), Error> {
        self.kept_keepers.clear();
        self.kept_takers.clear();
        let Some(m) = self.stepper.last_mapping().and_then(|i| self.pool.get(i)) else {
            return Ok(());
        };
        let k = self.sim.config().keepers;
        self.sim.positions(keeper, &mut self.positions)?;
        let nearest =
            |players: &[td_transfer::keepaway::physics::Player], kept: &[u32], p: &[f64]| {
                let mut best: Option<(u32, f64)> = None;
                for (i, q) in players.iter().enumerate() {
                    let i = i as u32;
                    let (dx, dy) = (q.body.pos.x - p[0], q.body.pos.y - p[1]);
                    let d = dx * dx + dy * dy;
                    if !kept.contains(&i) && best.is_none_or(|(_, b)| d < b) {
                        best = Some((i, d));
                    }
                }
                best.map(|(i, _)| i)
            };
        self.kept_keepers.push(keeper as u32);
        for r in m.state.teammates() {
            let p = &self.positions[2 * r..2 * r + 2];
            if let Some(i) = nearest(self.sim.keepers(), &self.kept_keepers, p) {
                self.kept_keepers.push(i);
            }
        }
        for r in m.state.takers() {
            let p = &self.positions[2 * (k + r)..2 * (k + r) + 2];
            if let Some(i) = nearest(self.sim.takers(), &self.kept_takers, p) {
                self.kept_takers.push(i);
            }
        }
        Ok(())
    }

    /// The simulator.
    pub fn sim(&self) -> &Keepaway {
        &self.sim
    }

    /// Durations, in cycles of 100 ms, of the finished episodes.
    pub fn finished(&self) -> &[u32] {
        &self.finished
    }

    /// The keepers (the deciding one first) kept by the mapping of the last decision;
    /// empty without transfer.
    pub fn kept_keepers(&self) -> &[u32] {
        &self.kept_keepers
    }

    /// The takers kept by the mapping of the last decision; empty without transfer.
    pub fn kept_takers(&self) -> &[u32] {
        &self.kept_takers
    }

    /// Whether an episode is running.
    pub fn in_episode(&self) -> bool {
        self.in_episode
    }

    /// Freezes the keepers' current weights as a transfer source.
    ///
    /// # Errors
    /// The errors of [`KeepawayTiles::q_meta`] and [`FrozenQ::new`].
    pub fn freeze(&self) -> Result<SourceTeam, Error> {
        let meta = self.tiles.q_meta(TABLE_BITS)?;
        let cfg = self.sim.config();
        let keepers = self
            .agents
            .iter()
            .map(|a| {
                let mut w = vec![0.0; a.q_function().weights().len()];
                a.current_weights(&mut w)?;
                Ok(SharedSource(Rc::new(FrozenQ::new(meta, w)?)))
            })
            .collect::<Result<Vec<_>, Error>>()?;
        Ok(SourceTeam {
            task: (cfg.keepers, cfg.takers),
            keepers,
        })
    }
}
