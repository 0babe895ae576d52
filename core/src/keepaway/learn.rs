//! Tile coding of the keepaway state and the SMDP Sarsa driver: one learner per keeper,
//! a decision whenever a keeper has the ball, reward = seconds until that keeper's next
//! decision.
//!
//! # References
//! Stone, Sutton & Kuhlmann, Adaptive Behavior 13(3), 2005 (the SMDP formulation and the
//! learner's settings); the keepaway framework's `LinearSarsaAgent` (α = 0.125, ε = 0.01,
//! λ = 0, γ = 1, 32 one-dimensional tilings per variable); Fachantidis et al., SETN 2014,
//! §4.1 (tile widths 3 m and 10°).

use super::state::{MAX_STATE, is_angle, state_len};
use super::{EpisodeEnd, Keepaway, MAX_KEEPERS, Step};
use crate::episode::{Features, NoTransfer, OffsetSource, Stepper};
use crate::error::{Error, check_len};
use crate::recognition::{NoVisits, VisitRecorder};
use crate::sarsa::{SarsaConfig, SarsaLambda};
use crate::tiles::{PerVariableTiling, TileIndexer};
use rand_core::Rng;

/// One-dimensional tilings per state variable.
pub const NUM_TILINGS: u32 = 32;
/// Tile width of a distance variable, m.
pub const DISTANCE_TILE_WIDTH: f64 = 3.0;
/// Tile width of an angle variable, degrees.
pub const ANGLE_TILE_WIDTH: f64 = 10.0;
/// The most active tiles of one action (6v5: 32 × 31).
pub const MAX_TILES_PER_ACTION: usize = NUM_TILINGS as usize * MAX_STATE;

/// The learner's settings for `keepers` keepers and `takers` takers: K actions,
/// `32 · (4K + 2T − 3)` tiles per action, α = 0.125, λ = 0, γ = 1, ε = 0.01 (not
/// decayed), minimum trace 0.01.
pub fn sarsa_config(keepers: usize, takers: usize) -> SarsaConfig {
    SarsaConfig {
        num_actions: keepers,
        tiles_per_action: NUM_TILINGS as usize * state_len(keepers, takers),
        alpha: 0.125,
        lambda: 0.0,
        gamma: 1.0,
        epsilon: 0.01,
        epsilon_decay: 1.0,
        min_trace: 0.01,
    }
}

/// Turns a keepaway state into the active tiles of every action: variable `v` divided by
/// its width (the same division as [`crate::transfer::FrozenQ`]) (3 m or 10°) is tiled by 32 one-dimensional tilings with the ints
/// `[action, v]`, as the framework's `GetTiles1(…, state[v]/width[v], a, v)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeepawayTiles {
    keepers: usize,
    takers: usize,
    tiling: PerVariableTiling,
    width: [f64; MAX_STATE],
}

impl KeepawayTiles {
    /// The tile coder of a `keepers` v `takers` task.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for counts outside 2..=6 keepers, 1..=5 takers.
    pub fn new(keepers: usize, takers: usize) -> Result<Self, Error> {
        super::state::check_counts(keepers, takers)?;
        let mut width = [0.0; MAX_STATE];
        for (i, w) in width
            .iter_mut()
            .enumerate()
            .take(state_len(keepers, takers))
        {
            *w = if is_angle(keepers, takers, i) {
                ANGLE_TILE_WIDTH
            } else {
                DISTANCE_TILE_WIDTH
            };
        }
        Ok(Self {
            keepers,
            takers,
            tiling: PerVariableTiling::new(NUM_TILINGS)?,
            width,
        })
    }

    /// The tile coder with explicit widths, one per state variable (m or degrees), for
    /// example [`framework_tile_widths`].
    ///
    /// # Errors
    /// As [`KeepawayTiles::new`]; [`Error::LengthMismatch`] unless there are
    /// `4K + 2T − 3` widths; [`Error::InvalidParameter`] for a width that is not finite
    /// and positive.
    pub fn with_widths(keepers: usize, takers: usize, widths: &[f64]) -> Result<Self, Error> {
        let mut tiles = Self::new(keepers, takers)?;
        check_len("tile widths", state_len(keepers, takers), widths.len())?;
        if widths.iter().any(|w| !(w.is_finite() && *w > 0.0)) {
            return Err(Error::InvalidParameter {
                name: "tile widths",
                expected: "finite widths > 0",
            });
        }
        tiles.width[..widths.len()].copy_from_slice(widths);
        Ok(tiles)
    }

    /// The tile width of each state variable (m or degrees).
    pub fn widths(&self) -> &[f64] {
        &self.width[..state_len(self.keepers, self.takers)]
    }

    /// The frozen-Q description of a learner trained with this coder over
    /// [`crate::tiles::HashedTiles`] of `2^hash_bits` weights, for transfer.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] when the task has more than
    /// [`crate::qfunction::MAX_INPUTS`] state variables (32: every task up to 6v5 fits).
    pub fn q_meta(&self, hash_bits: u32) -> Result<crate::qfunction::QMeta, Error> {
        let n = state_len(self.keepers, self.takers);
        if n > crate::qfunction::MAX_INPUTS {
            return Err(Error::InvalidParameter {
                name: "source task",
                expected: "at most MAX_INPUTS state variables",
            });
        }
        let mut tile_widths = [1.0; crate::qfunction::MAX_INPUTS];
        tile_widths[..n].copy_from_slice(self.widths());
        Ok(crate::qfunction::QMeta {
            num_actions: self.keepers as u32,
            num_tilings: NUM_TILINGS,
            layout: crate::qfunction::TileLayout::PerVariable,
            hash_bits,
            num_inputs: n as u32,
            tile_widths,
        })
    }

    /// Active tiles per action, `32 · (4K + 2T − 3)`.
    pub fn tiles_per_action(&self) -> usize {
        self.tiling
            .active_tiles(state_len(self.keepers, self.takers))
    }

    /// Writes the tiles of every action, action-major (the layout of
    /// [`Observation::features`](crate::sarsa::Observation::features)), into `out` (`K · tiles_per_action` values).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] for a state or `out` of the wrong length,
    /// [`Error::NonFinite`] for a NaN state, and the indexer's errors.
    pub fn features<I: TileIndexer + ?Sized>(
        &self,
        indexer: &mut I,
        state: &[f64],
        out: &mut [u32],
    ) -> Result<(), Error> {
        let n = state_len(self.keepers, self.takers);
        check_len("state", n, state.len())?;
        check_len(
            "features",
            self.keepers * self.tiles_per_action(),
            out.len(),
        )?;
        crate::error::check_finite("state", state)?;
        let mut scaled = [0.0; MAX_STATE];
        for ((s, x), w) in scaled.iter_mut().zip(state).zip(&self.width) {
            *s = x / w;
        }
        self.tiling
            .action_tiles(indexer, &scaled[..n], self.keepers, out)
    }
}

/// Writes the widths the keepaway framework's code passes to its learner
/// (`keeperStateRangesAndResolutions`, with C++ integer division) instead of the papers'
/// 3 m / 10°: 2 m for dist(K1, C), for dist(K1, K_i) and dist(K_i, C) except the farthest
/// teammate's 3 m; 3 m for dist(K1, T_j), except 2 m for T1 when T = 2; 3 m for
/// dist(T_j, C); 4 m for the minimum taker distances; 10° for the angles. Where the
/// framework divides by zero (K = 2 or T = 1) the 3 m width is used.
///
/// # Errors
/// As [`KeepawayTiles::new`]; [`Error::LengthMismatch`] for an `out` of the wrong length.
pub fn framework_tile_widths(keepers: usize, takers: usize, out: &mut [f64]) -> Result<(), Error> {
    super::state::check_counts(keepers, takers)?;
    let (k, t) = (keepers, takers);
    check_len("tile widths", state_len(k, t), out.len())?;
    let mate = |i: usize| if i + 1 == k - 1 { 3.0 } else { 2.0 };
    let mut i = 0;
    let mut put = |w: f64| {
        out[i] = w;
        i += 1;
    };
    put(2.0);
    (0..k - 1).for_each(|m| put(mate(m)));
    (0..t).for_each(|j| put(if j == 0 && t == 2 { 2.0 } else { 3.0 }));
    (0..k - 1).for_each(|m| put(mate(m)));
    (0..t).for_each(|_| put(3.0));
    (0..k - 1).for_each(|_| put(4.0));
    (0..k - 1).for_each(|_| put(ANGLE_TILE_WIDTH));
    Ok(())
}

/// What one episode did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EpisodeSummary {
    /// Duration, cycles of 100 ms.
    pub cycles: u32,
    /// How it ended.
    pub end: EpisodeEnd,
    /// Keeper decisions made.
    pub decisions: u32,
}

impl EpisodeSummary {
    /// Duration, seconds.
    pub fn seconds(&self) -> f64 {
        f64::from(self.cycles) * 0.1
    }
}

/// What keeper `keeper` sees at its decision: the simulator, from which the tile coder
/// reads the keeper's state variables ([`Keepaway::state_vars`]) and a transfer method the
/// positions it maps ([`Keepaway::positions`]).
#[derive(Debug, Clone, Copy)]
pub struct KeeperView<'a> {
    /// The simulator at the decision.
    pub sim: &'a Keepaway,
    /// The deciding keeper, `0..K`.
    pub keeper: usize,
}

/// [`KeepawayTiles`] over a borrowed indexer, as the [`Features`] of a [`KeeperView`].
#[derive(Debug)]
pub struct KeeperFeatures<'a, I: ?Sized> {
    /// The tile coder.
    pub tiles: &'a KeepawayTiles,
    /// The weight-index source.
    pub indexer: &'a mut I,
}

impl<I: TileIndexer + ?Sized> Features<KeeperView<'_>> for KeeperFeatures<'_, I> {
    fn num_actions(&self) -> usize {
        self.tiles.keepers
    }

    fn tiles_per_action(&self) -> usize {
        self.tiles.tiles_per_action()
    }

    fn write(&mut self, x: &KeeperView<'_>, out: &mut [u32]) -> Result<(), Error> {
        let n = state_len(self.tiles.keepers, self.tiles.takers);
        let mut state = [0.0; MAX_STATE];
        x.sim.state_vars(x.keeper, &mut state[..n])?;
        self.tiles.features(self.indexer, &state[..n], out)
    }
}

/// Runs one episode from [`Keepaway::reset`] with learning keeper `k` driven by
/// `agents[k]` and no transfer. See [`run_episode_with`].
///
/// # Errors
/// As [`run_episode_with`].
pub fn run_episode<W, P, const CAP: usize, I, R>(
    sim: &mut Keepaway,
    agents: &mut [SarsaLambda<W, P, CAP>],
    tiles: &KeepawayTiles,
    indexer: &mut I,
    rng: &mut R,
) -> Result<EpisodeSummary, Error>
where
    W: AsRef<[f64]> + AsMut<[f64]>,
    P: AsRef<[u32]> + AsMut<[u32]>,
    I: TileIndexer + ?Sized,
    R: Rng + ?Sized,
{
    run_episode_with(sim, agents, tiles, indexer, rng, &mut NoTransfer)
}

/// Runs one episode from [`Keepaway::reset`], every decision through one
/// [`Stepper`] (the order of [`crate::episode`]): at each decision of keeper `k`,
/// `offsets` is asked for per-action values added to the learner's Q (a transfer method,
/// which sees a [`KeeperView`]), the state variables are tiled, and `agents[k]` starts its
/// episode or learns from `r = cycles/10` s over `cycles` steps and picks the action. At
/// the end every keeper that decided learns from the time since its last decision
/// (terminal), or bootstraps from its current state after a time limit.
///
/// With a policy other than [`super::KeeperPolicy::Learning`] the agents are not used.
///
/// # Errors
/// [`Error::LengthMismatch`] unless there are K agents whose configs fit `tiles`; the
/// errors of the agents, of `offsets` and of the indexer.
pub fn run_episode_with<W, P, const CAP: usize, I, R, T>(
    sim: &mut Keepaway,
    agents: &mut [SarsaLambda<W, P, CAP>],
    tiles: &KeepawayTiles,
    indexer: &mut I,
    rng: &mut R,
    offsets: &mut T,
) -> Result<EpisodeSummary, Error>
where
    W: AsRef<[f64]> + AsMut<[f64]>,
    P: AsRef<[u32]> + AsMut<[u32]>,
    I: TileIndexer + ?Sized,
    R: Rng + ?Sized,
    T: for<'v> OffsetSource<KeeperView<'v>> + ?Sized,
{
    run_episode_recording(sim, agents, tiles, indexer, rng, offsets, NoVisits)
}

/// [`run_episode_with`] recording the tiles of every action keeper `k` takes through
/// `visits` selected to learner `k` ([`crate::recognition::PerLearner`] keeps one
/// [`crate::recognition::VisitMap`] per keeper). Recording draws nothing and changes no
/// number of the episode.
///
/// # Errors
/// As [`run_episode_with`]; a recorder without room for a keeper or its tiles.
pub fn run_episode_recording<W, P, const CAP: usize, I, R, T, V>(
    sim: &mut Keepaway,
    agents: &mut [SarsaLambda<W, P, CAP>],
    tiles: &KeepawayTiles,
    indexer: &mut I,
    rng: &mut R,
    offsets: &mut T,
    visits: V,
) -> Result<EpisodeSummary, Error>
where
    W: AsRef<[f64]> + AsMut<[f64]>,
    P: AsRef<[u32]> + AsMut<[u32]>,
    I: TileIndexer + ?Sized,
    R: Rng + ?Sized,
    T: for<'v> OffsetSource<KeeperView<'v>> + ?Sized,
    V: VisitRecorder,
{
    let cfg = *sim.config();
    let (k, t) = (cfg.keepers, cfg.takers);
    check_len("agents", k, agents.len())?;
    if tiles.keepers != k || tiles.takers != t {
        return Err(Error::InvalidParameter {
            name: "tiles",
            expected: "a tile coder of the simulator's task",
        });
    }
    for a in agents.iter_mut() {
        check_len(
            "agent tiles per action",
            tiles.tiles_per_action(),
            a.config().tiles_per_action,
        )?;
        check_len("agent actions", k, a.config().num_actions)?;
        a.abort_episode();
    }
    let mut feats = [0u32; MAX_KEEPERS * MAX_TILES_PER_ACTION];
    let mut off = [0.0; MAX_KEEPERS];
    let mut stepper = Stepper::with_visits(
        &mut feats[..k * tiles.tiles_per_action()],
        &mut off[..k],
        visits,
    );
    let mut features = KeeperFeatures { tiles, indexer };
    sim.reset(rng);
    let mut decisions = 0;
    loop {
        match sim.step(rng)? {
            Step::Cycle => {}
            Step::Decision { keeper, since_last } => {
                let view = KeeperView { sim, keeper };
                let agent = &mut agents[keeper];
                stepper.visits_mut().select_learner(keeper)?;
                let action = match since_last {
                    Some(c) if agent.in_episode() => stepper.step(
                        agent,
                        f64::from(c) * 0.1,
                        c.max(1),
                        &view,
                        &mut features,
                        offsets,
                        rng,
                    )?,
                    _ => stepper.start(agent, &view, &mut features, offsets, rng)?,
                };
                sim.decide(keeper, action)?;
                decisions += 1;
            }
            Step::Ended(end) => {
                for (i, agent) in agents.iter_mut().enumerate() {
                    if !agent.in_episode() {
                        continue;
                    }
                    let c = sim.cycles_since_decision(i).unwrap_or(0);
                    if end == EpisodeEnd::TimeLimit {
                        let view = KeeperView { sim, keeper: i };
                        stepper.truncate(
                            agent,
                            f64::from(c) * 0.1,
                            c.max(1),
                            &view,
                            &mut features,
                            offsets,
                            rng,
                        )?;
                    } else {
                        agent.end_episode(f64::from(c) * 0.1)?;
                    }
                }
                return Ok(EpisodeSummary {
                    cycles: sim.cycle(),
                    end,
                    decisions,
                });
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tiles::HashedTiles;

    #[test]
    fn widths_and_features() {
        let mut w = [0.0; 13];
        framework_tile_widths(3, 2, &mut w).unwrap();
        assert_eq!(
            w,
            [
                2.0, 2.0, 3.0, 2.0, 3.0, 2.0, 3.0, 3.0, 3.0, 4.0, 4.0, 10.0, 10.0
            ]
        );
        let tiles = KeepawayTiles::new(3, 2).unwrap();
        assert_eq!(tiles.tiles_per_action(), 416);
        let mut h = HashedTiles::new(20).unwrap();
        let mut f = [0u32; 3 * 416];
        let mut s = [1.0; 13];
        tiles.features(&mut h, &s, &mut f).unwrap();
        assert_ne!(f[..416], f[416..832]);
        s[3] = f64::NAN;
        assert!(tiles.features(&mut h, &s, &mut f).is_err());
        assert!(tiles.features(&mut h, &s[..12], &mut f).is_err());
        assert!(KeepawayTiles::with_widths(3, 2, &[0.0; 13]).is_err());
        assert!(KeepawayTiles::with_widths(3, 2, &w).is_ok());
        assert_eq!(sarsa_config(3, 2).tiles_per_action, 416);
        sarsa_config(6, 5).validate().unwrap();
    }
}
