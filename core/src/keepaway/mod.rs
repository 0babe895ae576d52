//! Keepaway: K keepers keep the ball from T takers inside a rectangle, on a stand-alone
//! re-implementation of the RoboCup soccer server's physics with the UT keepaway
//! framework's referee, skills, state variables and policies.
//!
//! **Description.** Keepers try to keep possession as long as possible; takers try to
//! take the ball or force it out of the region (Stone, Sutton & Kuhlmann, "Reinforcement
//! learning for RoboCup-soccer keepaway", Adaptive Behavior 13(3), 2005; Stone,
//! Kuhlmann, Taylor & Liu, RoboCup 2005; the domain of Fachantidis et al., SETN 2014,
//! §4.1). Only the keeper with the ball makes decisions; every other player follows a
//! fixed behaviour. The physics are those of rcssserver 13 ([`physics::server`]), the
//! referee that of rcssserver ≥ 10.0.4's `KeepawayRef`, the behaviours those of the
//! framework's `KeepawayPlayer.cc`, deciding either from the exact state
//! ([`Perception::Full`]) or each from its own world model built from the server's
//! quantised sees and the teammates' messages ([`Perception::Server`], [`perception`]).
//! Stamina is not modelled: it stays full, as on rcssserver 12.x (where
//! the framework's `stamina_inc_max = 3500` restores more per cycle than a dash uses) and
//! on 14.0 and later (whose keepaway referee also restores it at each episode start).
//! rcssserver 13.x differs: it caps recovery by a per-player stamina capacity (148,600 by
//! default) that its keepaway referee never refills, which this simulator does not model
//! (`docs/notes/keepaway-perception-sources.md`, §11, from the servers' code).
//!
//! **Region.** `length × width` m centred on (0, 0), x along the length; 25 × 25 by
//! default (the paper's), any size in `[5, 100]` m. From 2v1 to 6v5
//! ([`MAX_KEEPERS`], [`MAX_TAKERS`]). One cycle is 100 ms.
//!
//! **Observation** of the keeper with the ball, K1 (`4K + 2T − 3` variables,
//! [`state::state_from_sorted`]); teammates K2..K_K and takers T1..T_T are sorted by
//! distance to K1, C is the region's centre; for 3v2 there are 13:
//!
//! | index (3v2) | meaning | min | max | unit |
//! |---|---|---|---|---|
//! | 0 | dist(K1, C) | 0 | ½·diagonal | m |
//! | 1 … K−1 (1–2) | dist(K1, K_i) | 0 | diagonal | m |
//! | K … K+T−1 (3–4) | dist(K1, T_j) | 0 | diagonal | m |
//! | next K−1 (5–6) | dist(K_i, C) | 0 | ½·diagonal | m |
//! | next T (7–8) | dist(T_j, C) | 0 | ½·diagonal | m |
//! | next K−1 (9–10) | min_j dist(K_i, T_j) | 0 | diagonal | m |
//! | last K−1 (11–12) | min_j ang(K_i, K1, T_j), at K1 | 0 | 180 | degrees |
//!
//! (Players may stand slightly outside the region, so distances can exceed these bounds
//! by a few metres.) Mappings read the positions instead ([`mapping`]).
//!
//! **Actions** (`K`): 0 = HoldBall; `a ≥ 1` = pass to the `a`-th closest teammate. A
//! pass that needs several kicks is carried on without a new decision while the ball
//! stays kickable (as the framework does, with no limit on the kicks).
//!
//! **Transition**, per cycle: every player picks one command (dash, turn or kick) from
//! the state at the start of the cycle; turns apply at once, dashes and kicks add
//! accelerations; then ball, keepers and takers move (accel and speed clipped, polar noise,
//! decay), overlaps are resolved ([`physics::collide`]) and the referee runs.
//!
//! **Reward** of a decision: the time until the same keeper's next decision or the
//! episode's end, in seconds (cycles × 0.1; the framework uses cycles, which only
//! rescales Q). γ = 1.
//!
//! **Start** ([`Keepaway::reset`], `KeepawayRef::resetField`): keeper slots start at a
//! random slot and go round the list: slot 0 at (−L/2 + U(0, 3), −W/2 + U(0, 3)), slot 1 at
//! (L/2 − U(0, 3), −W/2 + U(0, 3)), slot 2 at (L/2 − U(0, 3), W/2 − U(0, 3)), slots ≥ 3 at
//! (U(−1, 1), U(−1, 1)); every taker at (−L/2 + U(0, 3), W/2 − U(0, 3)); the ball at rest at
//! (−L/2 + 4, −W/2 + 4). Velocities are zeroed, body directions kept.
//!
//! **Episode end.** *Terminated* when, after a cycle, the ball is not strictly inside the
//! region ([`EpisodeEnd::BallOut`]) or takers have been within the kickable area
//! (1.085 m) of the ball for 4 cycles since a keeper alone last was
//! ([`EpisodeEnd::Taken`]; the count is not reset while nobody is near the ball).
//! *Truncated* after `max_cycles` ([`EpisodeEnd::TimeLimit`]).
//!
//! # Choices where the sources differ or are silent
//! - **Server version**: rcssserver 13 defaults (player speed 1.05 m/cycle, ball speed 3.0
//!   m/cycle, kick_rand 0.1 with the v12+ polar kick and movement noise, single-leg dash
//!   with powers −100..100); the seed paper (2014) most likely ran v13–v15. The referee
//!   is that of ≥ 10.0.4 (4 cycles within 1.085 m), not 9.4.5's 5 cycles.
//! - **Perception**: [`Perception::Full`] by default, the exact state every cycle (as
//!   RoboCup# and the full-state option of later forks); episodes with good passing are
//!   longer than on the server. [`Perception::Server`] models the server's sees every
//!   150 ms, the framework's world model, say and hear, and the timing of commands
//!   (see [`perception`] for every choice and `keepaway_calibrate` for its figures).
//! - **Pass end speed** 1.2 m/cycle (the compiled default; `player.conf` is not loaded by
//!   `keepaway.sh`), `player_when_to_kick` 0.85.
//! - **Reward** in seconds, tile widths 3 m and 10° by default (the papers); the widths
//!   of the framework's code are [`learn::framework_tile_widths`].
//! - **K1** is the deciding keeper (the one with the ball in its kickable area); when two
//!   keepers can kick, each decides with itself as K1, as each framework client does.
//! - **Simplifications of the UvA skills**, each documented where it is made:
//!   interception is a scan of the ball's free roll-out with a turn-then-dash cycle
//!   count ([`skills::cycles_to_reach`]); a ball in an opponent's kickable area is chased
//!   where it is ([`skills::intercept`]); `moveToPos` accepts a lateral miss below 0.5 m
//!   near its target ([`skills::move_to`]).
//!
//! # Modules
//! [`physics`] (server model), [`perception`] (what each player knows), [`skills`]
//! (player skills), [`state`] (state variables and the hand-coded policy), [`learn`] (tile coding and the SMDP Sarsa driver),
//! [`mapping`] (3v2 ← 4v3 … mappings).

pub mod learn;
pub mod mapping;
pub mod perception;
pub mod physics;
pub mod skills;
pub mod state;

use crate::error::{Error, check_finite, check_len};
use crate::rng::{uniform_below, uniform_f64};
pub use perception::Perception;
use perception::{Message, Truth, Who, WorldModel};
use physics::{Body, Command, Player, Vec2, server::KICKABLE_AREA};
use rand_core::Rng;
use skills::View;
use state::{MAX_STATE, check_counts, sort_by_distance, state_len};

/// The most keepers (6v5).
pub const MAX_KEEPERS: usize = 6;
/// The most takers (6v5).
pub const MAX_TAKERS: usize = 5;
/// Cycles a taker must be within the kickable area to take the ball (rcssserver ≥ 10.0.4).
pub const TURNOVER_CYCLES: u32 = 4;
/// Holding distance ratio of the keepers' HoldBall (`holdBall(0.7)`).
pub const KEEPER_HOLD_RATIO: f64 = 0.7;

/// How keepers with the ball choose their action.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum KeeperPolicy {
    /// The decision is supplied from outside ([`Keepaway::decide`]).
    Learning,
    /// Uniformly random among the K actions (one `uniform_below(K)` per decision).
    Random,
    /// Always HoldBall.
    AlwaysHold,
    /// [`state::hand_coded_action`].
    HandCoded,
}

/// The task: counts, region and keeper policy.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KeepawayConfig {
    /// Keepers K, 2..=6.
    pub keepers: usize,
    /// Takers T, 1..=5.
    pub takers: usize,
    /// Region length along x, m, in [5, 100].
    pub length: f64,
    /// Region width along y, m, in [5, 100].
    pub width: f64,
    /// The keepers' policy.
    pub policy: KeeperPolicy,
    /// Truncation limit, cycles (≥ 1).
    pub max_cycles: u32,
    /// How the players perceive the field ([`perception`]); [`Perception::Full`] by
    /// default.
    pub perception: Perception,
}

impl KeepawayConfig {
    /// `keepers` v `takers` on the paper's 25 × 25 m region with learning keepers and a
    /// one-hour (36 000-cycle) limit.
    pub fn new(keepers: usize, takers: usize) -> Self {
        Self {
            keepers,
            takers,
            length: 25.0,
            width: 25.0,
            policy: KeeperPolicy::Learning,
            max_cycles: 36_000,
            perception: Perception::Full,
        }
    }

    /// The declared ranges of the keeper state variables (the table of the
    /// [module docs](self)): distances to the centre up to half the region's diagonal,
    /// between players up to the diagonal, angles up to 180°. The box of
    /// [`crate::reading::Recognition::InSourceBounds`] for a keepaway source; a state with
    /// a player outside the region can lie outside it.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for counts out of range.
    pub fn observation_box(&self) -> Result<crate::recognition::ObservationBox, Error> {
        let (k, t) = (self.keepers, self.takers);
        check_counts(k, t)?;
        let diagonal = libm::hypot(self.length, self.width);
        let half = 0.5 * diagonal;
        let n = state_len(k, t);
        let mut high = [0.0; MAX_STATE];
        for (i, h) in high[..n].iter_mut().enumerate() {
            *h = if state::is_angle(k, t, i) {
                180.0
            } else if i == 0 || (k + t..2 * k + 2 * t - 1).contains(&i) {
                // dist(K1, C), then dist(K_i, C) and dist(T_j, C).
                half
            } else {
                diagonal
            };
        }
        crate::recognition::ObservationBox::new(&[0.0; MAX_STATE][..n], &high[..n])
    }

    /// The same task with a `size × size` m region.
    pub fn with_region(self, size: f64) -> Self {
        Self {
            length: size,
            width: size,
            ..self
        }
    }

    /// The same task with another policy.
    pub fn with_policy(self, policy: KeeperPolicy) -> Self {
        Self { policy, ..self }
    }

    /// The same task with another perception model.
    pub fn with_perception(self, perception: Perception) -> Self {
        Self { perception, ..self }
    }

    /// Number of state variables, `4K + 2T − 3`.
    pub fn state_len(&self) -> usize {
        state_len(self.keepers, self.takers)
    }

    /// Number of keeper actions, K.
    pub fn num_actions(&self) -> usize {
        self.keepers
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming the first field out of range.
    pub fn validate(&self) -> Result<(), Error> {
        check_counts(self.keepers, self.takers)?;
        let size_ok = |s: f64| (5.0..=100.0).contains(&s);
        if !size_ok(self.length) || !size_ok(self.width) {
            return Err(Error::InvalidParameter {
                name: "region",
                expected: "length and width in [5, 100] m",
            });
        }
        if self.max_cycles == 0 {
            return Err(Error::InvalidParameter {
                name: "max_cycles",
                expected: "at least 1",
            });
        }
        Ok(())
    }
}

/// Why an episode ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EpisodeEnd {
    /// The ball left the region (the framework's log code `o`).
    BallOut,
    /// A taker held the ball for 4 cycles (`t`).
    Taken,
    /// `max_cycles` passed (truncation, not a terminal state).
    TimeLimit,
}

/// The result of [`Keepaway::step`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// A learning keeper has the ball and must decide before the cycle can run: read its
    /// state ([`Keepaway::state_vars`]) and call [`Keepaway::decide`].
    Decision {
        /// The keeper, an index into [`Keepaway::keepers`].
        keeper: usize,
        /// Cycles since this keeper's previous decision (its SMDP reward × 10), `None`
        /// for its first decision of the episode.
        since_last: Option<u32>,
    },
    /// One cycle ran; the episode goes on.
    Cycle,
    /// The cycle ended the episode; call [`Keepaway::reset`] to start the next.
    Ended(EpisodeEnd),
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
struct KeeperMemory {
    last_decision: Option<u32>,
    last_action: usize,
    last_kick_cycle: Option<u32>,
    /// The action for the current cycle, if already chosen.
    now: Option<usize>,
}

/// The simulator: ball, keepers, takers, referee and keeper bookkeeping, in fixed-size
/// arrays (no allocation). Deterministic for a seed: every random draw comes from the
/// `rng` passed to [`Keepaway::reset`] and [`Keepaway::step`], in a fixed order.
#[derive(Debug, Clone)]
pub struct Keepaway {
    config: KeepawayConfig,
    ball: Body,
    keepers: [Player; MAX_KEEPERS],
    takers: [Player; MAX_TAKERS],
    memory: [KeeperMemory; MAX_KEEPERS],
    cycle: u32,
    take_time: u32,
    ended: Option<EpisodeEnd>,
    /// The GetOpen grid of the current cycle, kept so that scoring it each cycle writes
    /// only the entries it reads (no clearing or copying of its 2.6 KB).
    field: skills::OpenField,
    /// Server cycles since the simulator was made (not reset between episodes): the
    /// clock of the see pattern ([`perception::sees`]).
    time: u64,
    /// Whether the world models have been updated for the current cycle.
    perceived: bool,
    /// [`Perception::Server`]: each player's world model, keepers then takers.
    models: [WorldModel; MAX_KEEPERS + MAX_TAKERS],
    /// What each player said last cycle (heard this cycle), keepers then takers.
    said: [Message; MAX_KEEPERS + MAX_TAKERS],
    /// Each player's kick of the last cycle (power, direction) if the server executed it.
    kicks: [Option<(f64, f64)>; MAX_KEEPERS + MAX_TAKERS],
}

impl Keepaway {
    /// A simulator for `config`; call [`Keepaway::reset`] (or [`Keepaway::set_layout`])
    /// before stepping. Until then [`Keepaway::ended`] reports
    /// [`EpisodeEnd::TimeLimit`] and [`Keepaway::step`] fails.
    ///
    /// # Errors
    /// The errors of [`KeepawayConfig::validate`].
    pub fn new(config: KeepawayConfig) -> Result<Self, Error> {
        config.validate()?;
        Ok(Self {
            config,
            ball: Body::default(),
            keepers: [Player::default(); MAX_KEEPERS],
            takers: [Player::default(); MAX_TAKERS],
            memory: [KeeperMemory::default(); MAX_KEEPERS],
            cycle: 0,
            take_time: 0,
            ended: Some(EpisodeEnd::TimeLimit),
            field: skills::OpenField::empty(),
            time: 0,
            perceived: false,
            models: [const { WorldModel::new() }; MAX_KEEPERS + MAX_TAKERS],
            said: [Message::default(); MAX_KEEPERS + MAX_TAKERS],
            kicks: [None; MAX_KEEPERS + MAX_TAKERS],
        })
    }

    /// The task.
    pub fn config(&self) -> &KeepawayConfig {
        &self.config
    }

    /// Starts an episode from the framework's start layout (see the module docs). Draws
    /// one `uniform_below(K)` and then two `uniform_f64` per keeper and per taker.
    pub fn reset<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let (hl, hw) = (self.config.length / 2.0, self.config.width / 2.0);
        let k = self.config.keepers;
        let mut slot = uniform_below(rng, k as u64) as usize;
        for p in &mut self.keepers[..k] {
            let (u, v) = (3.0 * uniform_f64(rng), 3.0 * uniform_f64(rng));
            let pos = match slot {
                0 => Vec2::new(-hl + u, -hw + v),
                1 => Vec2::new(hl - u, -hw + v),
                2 => Vec2::new(hl - u, hw - v),
                _ => Vec2::new(u * 2.0 / 3.0 - 1.0, v * 2.0 / 3.0 - 1.0),
            };
            p.body = Body {
                pos,
                ..Body::default()
            };
            slot = (slot + 1) % k;
        }
        for p in &mut self.takers[..self.config.takers] {
            let (u, v) = (3.0 * uniform_f64(rng), 3.0 * uniform_f64(rng));
            p.body = Body {
                pos: Vec2::new(-hl + u, hw - v),
                ..Body::default()
            };
        }
        self.ball = Body {
            pos: Vec2::new(-hl + 4.0, -hw + 4.0),
            ..Body::default()
        };
        self.restart();
    }

    /// Starts an episode from a given layout (for tests and demonstrations): positions in
    /// m, velocities in m/cycle, body directions in degrees.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless there are K keepers and T takers;
    /// [`Error::NonFinite`] for a NaN or infinite value.
    pub fn set_layout(
        &mut self,
        keepers: &[Player],
        takers: &[Player],
        ball: Body,
    ) -> Result<(), Error> {
        check_len("keepers", self.config.keepers, keepers.len())?;
        check_len("takers", self.config.takers, takers.len())?;
        let finite = |b: &Body| b.pos.is_finite() && b.vel.is_finite() && b.accel.is_finite();
        if !finite(&ball) || !keepers.iter().chain(takers).all(|p| finite(&p.body)) {
            return Err(Error::NonFinite { what: "layout" });
        }
        for p in keepers.iter().chain(takers) {
            check_finite("body direction", &[p.angle])?;
        }
        self.keepers[..keepers.len()].copy_from_slice(keepers);
        self.takers[..takers.len()].copy_from_slice(takers);
        for p in self.keepers.iter_mut().chain(self.takers.iter_mut()) {
            p.angle = physics::normalize_deg(p.angle);
            p.body.accel = Vec2::default();
        }
        self.ball = ball;
        self.ball.accel = Vec2::default();
        self.restart();
        // A layout set from outside starts afresh: nothing said before it is heard.
        self.said = [Message::default(); MAX_KEEPERS + MAX_TAKERS];
        Ok(())
    }

    fn restart(&mut self) {
        self.memory = [KeeperMemory::default(); MAX_KEEPERS];
        self.cycle = 0;
        self.take_time = 0;
        self.ended = None;
        // The referee's reset message wipes every world model (`resetEpisode`); what was
        // said in the cycle before is still heard in the next (§9.8 of the notes).
        for m in &mut self.models {
            m.wipe();
        }
        self.kicks = [None; MAX_KEEPERS + MAX_TAKERS];
        self.perceived = false;
    }

    /// The ball.
    pub fn ball(&self) -> &Body {
        &self.ball
    }

    /// The K keepers.
    pub fn keepers(&self) -> &[Player] {
        &self.keepers[..self.config.keepers]
    }

    /// The T takers.
    pub fn takers(&self) -> &[Player] {
        &self.takers[..self.config.takers]
    }

    /// Length of [`Keepaway::write_frame`]'s output: `4 + 3 (K + T)`.
    pub fn frame_len(&self) -> usize {
        4 + 3 * (self.config.keepers + self.config.takers)
    }

    /// Writes one drawable frame as plain floats (for a C caller or a browser typed
    /// array): `[ball.x, ball.y, ball.vx, ball.vy]` (m, m/cycle), then `[x, y, angle]`
    /// (m, m, degrees) of every keeper in index order, then of every taker.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `out` has [`Keepaway::frame_len`] values.
    pub fn write_frame(&self, out: &mut [f64]) -> Result<(), Error> {
        check_len("frame", self.frame_len(), out.len())?;
        let b = &self.ball;
        out[..4].copy_from_slice(&[b.pos.x, b.pos.y, b.vel.x, b.vel.y]);
        for (o, p) in out[4..]
            .chunks_exact_mut(3)
            .zip(self.keepers().iter().chain(self.takers()))
        {
            o.copy_from_slice(&[p.body.pos.x, p.body.pos.y, p.angle]);
        }
        Ok(())
    }

    /// Under [`Perception::Server`], the world model of a player (`keeper` says which team,
    /// `index` which of its players): what it believes of the field. `None` under
    /// [`Perception::Full`] or for an index out of range.
    pub fn world_model(&self, keeper: bool, index: usize) -> Option<&WorldModel> {
        let (base, n) = if keeper {
            (0, self.config.keepers)
        } else {
            (MAX_KEEPERS, self.config.takers)
        };
        (self.config.perception == Perception::Server && index < n)
            .then(|| &self.models[base + index])
    }

    /// Cycles since the episode started.
    pub fn cycle(&self) -> u32 {
        self.cycle
    }

    /// Episode duration so far, seconds.
    pub fn seconds(&self) -> f64 {
        f64::from(self.cycle) * physics::server::CYCLE_SECONDS
    }

    /// How the episode ended, if it has.
    pub fn ended(&self) -> Option<EpisodeEnd> {
        self.ended
    }

    /// Cycles the takers have held the ball (the referee's turnover counter).
    pub fn take_cycles(&self) -> u32 {
        self.take_time
    }

    /// Cycles since keeper `k`'s last decision, `None` if it has not decided this episode
    /// or `k` is out of range (its final SMDP reward × 10 at the episode's end).
    pub fn cycles_since_decision(&self, k: usize) -> Option<u32> {
        if k >= self.config.keepers {
            return None;
        }
        self.memory[k].last_decision.map(|c| self.cycle - c)
    }

    fn view(&self) -> View<'_> {
        View {
            ball: &self.ball,
            keepers: self.keepers(),
            takers: self.takers(),
            half: Vec2::new(self.config.length / 2.0, self.config.width / 2.0),
        }
    }

    fn check_keeper(&self, keeper: usize) -> Result<(), Error> {
        if keeper < self.config.keepers {
            Ok(())
        } else {
            Err(Error::InvalidParameter {
                name: "keeper",
                expected: "an index below the number of keepers",
            })
        }
    }

    /// What keeper `keeper` decides from: the true state under [`Perception::Full`], its
    /// world model under [`Perception::Server`].
    fn seen_by(&self, keeper: usize) -> View<'_> {
        match self.config.perception {
            Perception::Full => self.view(),
            Perception::Server => {
                let half = Vec2::new(self.config.length / 2.0, self.config.width / 2.0);
                self.models[keeper].view(self.config.keepers, self.config.takers, half)
            }
        }
    }

    /// Keeper indices of `view` sorted by distance to `keeper` (itself first) and taker
    /// indices sorted by distance to `keeper`.
    fn sorted(view: &View<'_>, keeper: usize) -> ([usize; MAX_KEEPERS], [usize; MAX_TAKERS]) {
        let (k, t) = (view.keepers.len(), view.takers.len());
        let me = view.keepers[keeper].body.pos;
        let mut kp = [Vec2::default(); MAX_KEEPERS];
        let mut tp = [Vec2::default(); MAX_TAKERS];
        for (d, p) in kp.iter_mut().zip(view.keepers) {
            *d = p.body.pos;
        }
        for (d, p) in tp.iter_mut().zip(view.takers) {
            *d = p.body.pos;
        }
        let mut ki = [0, 1, 2, 3, 4, 5];
        let mut ti = [0, 1, 2, 3, 4];
        sort_by_distance(&kp[..k], me, &mut ki[..k]);
        // `keeper` first even if another keeper stands on the same spot.
        if let Some(pos) = ki[..k].iter().position(|&i| i == keeper) {
            ki[..=pos].rotate_right(1);
        }
        sort_by_distance(&tp[..t], me, &mut ti[..t]);
        (ki, ti)
    }

    /// Writes the positions seen by `keeper` as ball holder K1, sorted as the state
    /// variables are: `[K1.x, K1.y, K2.x, K2.y, …, K_K.y, T1.x, T1.y, …, T_T.y]`
    /// (`2(K + T)` values, m): the observation [`mapping::KeepawayMapping`] reads.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for an unknown keeper; [`Error::LengthMismatch`] for
    /// an `out` of the wrong length.
    pub fn positions(&self, keeper: usize, out: &mut [f64]) -> Result<(), Error> {
        self.check_keeper(keeper)?;
        let (k, t) = (self.config.keepers, self.config.takers);
        check_len("positions", 2 * (k + t), out.len())?;
        let view = self.seen_by(keeper);
        let (ki, ti) = Self::sorted(&view, keeper);
        let players = ki[..k]
            .iter()
            .map(|&i| view.keepers[i].body.pos)
            .chain(ti[..t].iter().map(|&j| view.takers[j].body.pos));
        for (o, p) in out.chunks_exact_mut(2).zip(players) {
            o[0] = p.x;
            o[1] = p.y;
        }
        Ok(())
    }

    /// Writes the `4K + 2T − 3` state variables with `keeper` as the ball holder K1.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] for an unknown keeper; [`Error::LengthMismatch`] for
    /// an `out` of the wrong length.
    pub fn state_vars(&self, keeper: usize, out: &mut [f64]) -> Result<(), Error> {
        self.check_keeper(keeper)?;
        let (k, t) = (self.config.keepers, self.config.takers);
        let view = self.seen_by(keeper);
        let (ki, ti) = Self::sorted(&view, keeper);
        let mut kp = [Vec2::default(); MAX_KEEPERS];
        let mut tp = [Vec2::default(); MAX_TAKERS];
        for (p, &i) in kp.iter_mut().zip(&ki[..k]) {
            *p = view.keepers[i].body.pos;
        }
        for (p, &j) in tp.iter_mut().zip(&ti[..t]) {
            *p = view.takers[j].body.pos;
        }
        state::state_from_sorted(&kp[..k], &tp[..t], out)
    }

    /// Supplies the decision of a learning keeper after [`Step::Decision`].
    ///
    /// # Errors
    /// [`Error::UnknownAction`] for `action ≥ K`; [`Error::EpisodeState`] unless `keeper`
    /// is waiting for a decision this cycle.
    pub fn decide(&mut self, keeper: usize, action: usize) -> Result<(), Error> {
        self.check_keeper(keeper)?;
        if action >= self.config.keepers {
            return Err(Error::UnknownAction {
                action,
                actions: self.config.keepers,
            });
        }
        if self.ended.is_some()
            || self.memory[keeper].now.is_some()
            || !self.kickable(keeper)
            || self.continues_pass(keeper)
        {
            return Err(Error::EpisodeState {
                expected: "decide only for the keeper of the last Step::Decision",
            });
        }
        self.record_decision(keeper, action);
        Ok(())
    }

    /// Whether keeper `keeper` can kick the ball as it perceives it (under
    /// [`Perception::Server`]: its estimate, with the ball known).
    fn kickable(&self, keeper: usize) -> bool {
        let me = self.keepers[keeper].body.pos;
        match self.config.perception {
            Perception::Full => me.dist(self.ball.pos) < KICKABLE_AREA,
            Perception::Server => {
                let m = &self.models[keeper];
                m.ball_known(self.time) && me.dist(m.ball().pos) < KICKABLE_AREA
            }
        }
    }

    fn continues_pass(&self, keeper: usize) -> bool {
        let m = &self.memory[keeper];
        m.last_action > 0 && m.last_kick_cycle.is_some_and(|c| c + 1 == self.cycle)
    }

    fn record_decision(&mut self, keeper: usize, action: usize) {
        let m = &mut self.memory[keeper];
        m.last_decision = Some(self.cycle);
        m.last_action = action;
        m.now = Some(action);
    }

    /// Runs the keeper decisions of the current cycle and, once all are made, the cycle.
    ///
    /// # Errors
    /// [`Error::EpisodeState`] after the episode has ended (call [`Keepaway::reset`]).
    pub fn step<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Step, Error> {
        if self.ended.is_some() {
            return Err(Error::EpisodeState {
                expected: "reset before stepping a finished episode",
            });
        }
        if let Some(decision) = self.prepare_cycle(rng)? {
            return Ok(decision);
        }
        self.run_cycle(rng);
        Ok(match self.ended {
            Some(end) => Step::Ended(end),
            None => Step::Cycle,
        })
    }

    /// The start of a cycle: the world models' update (once per cycle) and the decisions
    /// of the keepers that can kick; a learning keeper's decision is returned.
    fn prepare_cycle<R: Rng + ?Sized>(&mut self, rng: &mut R) -> Result<Option<Step>, Error> {
        let (k, t) = (self.config.keepers, self.config.takers);
        let server = self.config.perception == Perception::Server;
        if server && !self.perceived {
            self.perceive(rng);
        }
        for i in 0..k {
            if self.memory[i].now.is_some() || !self.kickable(i) {
                continue;
            }
            if self.continues_pass(i) {
                self.memory[i].now = Some(self.memory[i].last_action);
                continue;
            }
            let me = Who {
                keeper: true,
                index: i,
            };
            if server && !self.models[i].players_known(me, k, t, self.time) {
                // `keeperStateVars` fails on a player not seen for 13 cycles: the
                // framework holds the ball without a learning step.
                let m = &mut self.memory[i];
                m.now = Some(0);
                m.last_action = 0;
                continue;
            }
            let action = match self.config.policy {
                KeeperPolicy::Learning => {
                    return Ok(Some(Step::Decision {
                        keeper: i,
                        since_last: self.cycles_since_decision(i),
                    }));
                }
                KeeperPolicy::Random => uniform_below(rng, k as u64) as usize,
                KeeperPolicy::AlwaysHold => 0,
                KeeperPolicy::HandCoded => {
                    let mut s = [0.0; MAX_STATE];
                    let s = &mut s[..state_len(k, t)];
                    self.state_vars(i, s)?;
                    state::hand_coded_action(k, t, s)?
                }
            };
            self.record_decision(i, action);
        }
        Ok(None)
    }

    fn keeper_command(
        &self,
        i: usize,
        scene: &skills::Scene,
        fastest: (usize, u32, Vec2),
        field: &skills::OpenField,
    ) -> Command {
        let view = self.view();
        let p = &self.keepers[i];
        if let Some(action) = self.memory[i].now {
            if action == 0 {
                return skills::hold_ball(p, &self.ball, self.takers(), KEEPER_HOLD_RATIO);
            }
            let (ki, _) = Self::sorted(&view, i);
            let target = self.keepers[ki[action]].body.pos;
            return skills::pass_to(p, &self.ball, target, self.takers());
        }
        if fastest.0 == i {
            // The interception point is the one the fastest-to-ball scan found.
            scene.keeper_intercept(&view, i, fastest.1, fastest.2)
        } else {
            skills::get_open(&view, i, field)
        }
    }

    fn run_cycle<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let (k, t) = (self.config.keepers, self.config.takers);
        let (kc, tc) = match self.config.perception {
            Perception::Full => self.full_commands(),
            Perception::Server => self.server_commands(),
        };
        for (i, &c) in kc.iter().enumerate().take(k) {
            physics::apply_command(&mut self.keepers[i], &mut self.ball, c, rng);
        }
        for (j, &c) in tc.iter().enumerate().take(t) {
            physics::apply_command(&mut self.takers[j], &mut self.ball, c, rng);
        }
        physics::move_ball(&mut self.ball, rng);
        for p in self.keepers[..k]
            .iter_mut()
            .chain(self.takers[..t].iter_mut())
        {
            physics::move_player(&mut p.body, rng);
        }
        self.resolve_collisions();
        for m in &mut self.memory[..k] {
            if m.now.take().is_some() {
                m.last_kick_cycle = Some(self.cycle);
            }
        }
        self.cycle += 1;
        self.time += 1;
        self.perceived = false;
        self.referee();
    }

    /// Every player's command under [`Perception::Full`], with whether each keeper's
    /// is a pass kick.
    fn full_commands(&mut self) -> ([Command; MAX_KEEPERS], [Command; MAX_TAKERS]) {
        let (k, t) = (self.config.keepers, self.config.takers);
        // Every command is chosen from the state at the start of the cycle, so what
        // several skills read (the ball's roll-out, distances to the ball, the keepers'
        // interception scans) is computed once here.
        let view = View {
            ball: &self.ball,
            keepers: &self.keepers[..k],
            takers: &self.takers[..t],
            half: Vec2::new(self.config.length / 2.0, self.config.width / 2.0),
        };
        let scene = skills::Scene::new(&view);
        let fastest = scene.fastest_keeper(&view);
        self.field.score(&view, scene.path().at(fastest.1));
        let mut kc = [Command::None; MAX_KEEPERS];
        for (i, c) in kc.iter_mut().enumerate().take(k) {
            *c = self.keeper_command(i, &scene, fastest, &self.field);
        }
        let mut tc = [Command::None; MAX_TAKERS];
        let mut mark = None;
        for (j, c) in tc.iter_mut().enumerate().take(t) {
            *c = scene.taker(&view, j, fastest.0, &mut mark);
        }
        (kc, tc)
    }

    /// The player of world model `o` (keepers at `0..MAX_KEEPERS`, takers after).
    fn who(o: usize) -> Who {
        if o < MAX_KEEPERS {
            Who {
                keeper: true,
                index: o,
            }
        } else {
            Who {
                keeper: false,
                index: o - MAX_KEEPERS,
            }
        }
    }

    /// The world model indices in use: keepers, then takers.
    fn model_indices(&self) -> impl Iterator<Item = usize> + use<> {
        (0..self.config.keepers).chain(MAX_KEEPERS..MAX_KEEPERS + self.config.takers)
    }

    /// The true state of the player `who` (for physics, the referee and the server's own
    /// tests; never for a world model's decision).
    fn truth(&self, who: Who) -> &Player {
        if who.keeper {
            &self.keepers[who.index]
        } else {
            &self.takers[who.index]
        }
    }

    /// [`Perception::Server`]: every world model's body sense, see (in see cycles) and
    /// hearing for the current cycle, in the documented order of draws.
    fn perceive<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        let (k, t) = (self.config.keepers, self.config.takers);
        let now = self.time;
        for o in self.model_indices() {
            let who = Self::who(o);
            let truth_me = *self.truth(who);
            self.models[o].sense(who, &truth_me, self.kicks[o], k, t, now);
        }
        if perception::sees(now) {
            let truth = Truth {
                ball: &self.ball,
                keepers: &self.keepers[..k],
                takers: &self.takers[..t],
            };
            for o in self.model_indices() {
                self.models[o].see(Self::who(o), &truth, now, rng);
            }
        }
        for o in self.model_indices() {
            self.models[o].settle(Self::who(o), k, t);
        }
        for o in self.model_indices() {
            let who = Self::who(o);
            let (base, n) = if who.keeper { (0, k) } else { (MAX_KEEPERS, t) };
            let mut said = [(0, &self.said[0]); MAX_KEEPERS];
            let mut count = 0;
            for i in (0..n).filter(|&i| i != who.index) {
                said[count] = (i, &self.said[base + i]);
                count += 1;
            }
            if let Some(from) = perception::pick(&said[..count], rng) {
                let msg = self.said[base + from];
                self.models[o].hear(who, from, &msg, now);
            }
        }
        self.perceived = true;
    }

    /// Every player's command under [`Perception::Server`], each from its own world model,
    /// as sent (whole numbers); records what each says and which kicks the server will
    /// execute.
    fn server_commands(&mut self) -> ([Command; MAX_KEEPERS], [Command; MAX_TAKERS]) {
        let (k, t) = (self.config.keepers, self.config.takers);
        let half = Vec2::new(self.config.length / 2.0, self.config.width / 2.0);
        let now = self.time;
        let mut kc = [Command::None; MAX_KEEPERS];
        let mut tc = [Command::None; MAX_TAKERS];
        for (i, c) in kc.iter_mut().enumerate().take(k) {
            let me = Who {
                keeper: true,
                index: i,
            };
            let cmd = if let Some(action) = self.memory[i].now {
                let view = self.models[i].view(k, t, half);
                let p = &view.keepers[i];
                if action == 0 {
                    skills::hold_ball(p, view.ball, view.takers, KEEPER_HOLD_RATIO)
                } else {
                    let (ki, _) = Self::sorted(&view, i);
                    let target = view.keepers[ki[action]].body.pos;
                    skills::pass_to(p, view.ball, target, view.takers)
                }
            } else if !self.models[i].ball_known(now) {
                self.models[i].search(me, now)
            } else {
                let view = self.models[i].view(k, t, half);
                let scene = skills::Scene::new(&view);
                let fastest = scene.fastest_keeper(&view);
                if fastest.0 == i {
                    scene.keeper_intercept(&view, i, fastest.1, fastest.2)
                } else {
                    // The kept grid, scored for this keeper's view (see `field`).
                    self.field.score(&view, scene.path().at(fastest.1));
                    skills::get_open(&view, i, &self.field)
                }
            };
            *c = perception::as_sent(cmd);
        }
        for (j, c) in tc.iter_mut().enumerate().take(t) {
            let o = MAX_KEEPERS + j;
            let me = Who {
                keeper: false,
                index: j,
            };
            let cmd = if !self.models[o].ball_known(now) {
                self.models[o].search(me, now)
            } else {
                let view = self.models[o].view(k, t, half);
                let scene = skills::Scene::new(&view);
                let fastest = scene.fastest_keeper(&view);
                scene.taker(&view, j, fastest.0, &mut None)
            };
            *c = perception::as_sent(cmd);
        }
        let commands = kc[..k].iter().chain(&tc[..t]).copied();
        for (o, cmd) in self.model_indices().zip(commands) {
            let who = Self::who(o);
            self.said[o] = self.models[o].say(who, cmd, k, t, now);
            let me = self.truth(who);
            // The server's test in `Player::kick`, as `physics::apply_command` makes it.
            self.kicks[o] = match cmd {
                Command::Kick(p, d)
                    if p.is_finite()
                        && d.is_finite()
                        && physics::kick_power_rate(me, self.ball.pos) > 0.0 =>
                {
                    Some((p, d))
                }
                _ => None,
            };
        }
        (kc, tc)
    }

    fn resolve_collisions(&mut self) {
        let (k, t) = (self.config.keepers, self.config.takers);
        let n = 1 + k + t;
        let mut bodies = [Body::default(); 1 + MAX_KEEPERS + MAX_TAKERS];
        let mut radii = [physics::server::PLAYER_SIZE; 1 + MAX_KEEPERS + MAX_TAKERS];
        radii[0] = physics::server::BALL_SIZE;
        bodies[0] = self.ball;
        for i in 0..k {
            bodies[1 + i] = self.keepers[i].body;
        }
        for j in 0..t {
            bodies[1 + k + j] = self.takers[j].body;
        }
        physics::collide(&mut bodies[..n], &radii[..n]);
        self.ball = bodies[0];
        for i in 0..k {
            self.keepers[i].body = bodies[1 + i];
        }
        for j in 0..t {
            self.takers[j].body = bodies[1 + k + j];
        }
    }

    /// `KeepawayRef::analyse` after a cycle.
    fn referee(&mut self) {
        let (hl, hw) = (self.config.length / 2.0, self.config.width / 2.0);
        let b = self.ball.pos;
        if !(libm::fabs(b.x) < hl && libm::fabs(b.y) < hw) {
            self.ended = Some(EpisodeEnd::BallOut);
            return;
        }
        if self.take_time >= TURNOVER_CYCLES {
            self.ended = Some(EpisodeEnd::Taken);
            return;
        }
        let near = |p: &Player| p.body.pos.dist(b) < KICKABLE_AREA;
        if self.takers().iter().any(near) {
            self.take_time += 1;
        } else if self.keepers().iter().any(near) {
            self.take_time = 0;
        }
        if self.cycle >= self.config.max_cycles {
            self.ended = Some(EpisodeEnd::TimeLimit);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Xoshiro256PlusPlus;
    use rand_core::SeedableRng;

    /// Moves every object but player `o` (a world-model index) by metres and gives it
    /// another velocity and body direction.
    fn scramble(sim: &mut Keepaway, o: usize, rng: &mut Xoshiro256PlusPlus) {
        let mut shake = |b: &mut Body| {
            b.pos += Vec2::new(8.0 * uniform_f64(rng) - 4.0, 8.0 * uniform_f64(rng) - 4.0);
            b.vel = Vec2::new(uniform_f64(rng) - 0.5, uniform_f64(rng) - 0.5);
        };
        shake(&mut sim.ball);
        let (k, t) = (sim.config.keepers, sim.config.takers);
        for i in (0..k).filter(|&i| i != o) {
            shake(&mut sim.keepers[i].body);
            sim.keepers[i].angle = normalize(sim.keepers[i].angle + 90.0);
        }
        for j in (0..t).filter(|&j| MAX_KEEPERS + j != o) {
            shake(&mut sim.takers[j].body);
            sim.takers[j].angle = normalize(sim.takers[j].angle - 90.0);
        }
    }

    fn normalize(a: f64) -> f64 {
        physics::normalize_deg(a)
    }

    /// The command of player `o` this cycle, after the cycle's perception and decisions.
    fn command_of(sim: &mut Keepaway, o: usize, rng: &mut Xoshiro256PlusPlus) -> Command {
        sim.prepare_cycle(rng).unwrap();
        let (kc, tc) = sim.server_commands();
        if o < MAX_KEEPERS {
            kc[o]
        } else {
            tc[o - MAX_KEEPERS]
        }
    }

    /// Under `Server` a player decides from its world model alone: in a cycle without a
    /// see, scrambling the true state of every other object changes none of its commands
    /// (its own true state is its body sense). The check is meaningful: the same scramble
    /// in a see cycle changes commands.
    #[test]
    fn server_players_decide_from_their_world_models_only() {
        for (k, t, policy) in [
            (3, 2, KeeperPolicy::HandCoded),
            (4, 3, KeeperPolicy::AlwaysHold),
            (6, 5, KeeperPolicy::HandCoded),
        ] {
            let config = KeepawayConfig::new(k, t)
                .with_policy(policy)
                .with_perception(Perception::Server);
            let mut sim = Keepaway::new(config).unwrap();
            let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
            let mut noise = Xoshiro256PlusPlus::seed_from_u64(6);
            sim.reset(&mut rng);
            let (mut blind, mut seeing_changed) = (0, 0);
            for _ in 0..4000 {
                if sim.ended().is_some() {
                    sim.reset(&mut rng);
                }
                let see = perception::sees(sim.time);
                for o in sim.model_indices() {
                    let mut a = sim.clone();
                    let mut b = sim.clone();
                    scramble(&mut b, o, &mut noise);
                    let (mut ra, mut rb) = (rng.clone(), rng.clone());
                    let (ca, cb) = (
                        command_of(&mut a, o, &mut ra),
                        command_of(&mut b, o, &mut rb),
                    );
                    if see {
                        seeing_changed += usize::from(ca != cb);
                    } else {
                        assert_eq!(ca, cb, "{k}v{t} player {o} at time {}", sim.time);
                        blind += 1;
                    }
                }
                sim.step(&mut rng).unwrap();
            }
            assert!(blind > 1000, "{blind}");
            assert!(seeing_changed > 100, "{seeing_changed}");
        }
    }

    /// Under `Server`, right after a see every player that sees the ball within 20 m (where
    /// the see carries the ball's change information, so no message heard the same cycle
    /// replaces it) has the ball where the server's quantisation puts it: at the seen
    /// distance `q` (`exp(rint(10 ln d) / 10)` to 0.1 m, `d` the true one) in a direction
    /// rounded to whole degrees, so at most `√(q² + d² − 2qd cos 0.5°)` from the ball. It
    /// runs the whole server path of `step` (sense, see, settle, hear, the commands from the
    /// world models) over a few episodes; short enough for Miri, which skips the test above.
    #[test]
    fn after_a_see_every_world_model_has_the_ball_within_the_quantisation() {
        let cycles = if cfg!(miri) { 40 } else { 3000 };
        let config = KeepawayConfig::new(3, 2)
            .with_policy(KeeperPolicy::HandCoded)
            .with_perception(Perception::Server);
        let mut sim = Keepaway::new(config).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        sim.reset(&mut rng);
        let (mut checked, mut far) = (0, 0);
        for _ in 0..cycles {
            if sim.ended().is_some() {
                sim.reset(&mut rng);
            }
            assert!(sim.prepare_cycle(&mut rng).unwrap().is_none());
            if perception::sees(sim.time) {
                for o in sim.model_indices() {
                    let d = sim.ball.pos.dist(sim.truth(Keepaway::who(o)).body.pos);
                    let q = perception::quantized_distance(d);
                    if q > 20.0 {
                        far += 1;
                        continue;
                    }
                    let cos = libm::cos(0.5f64.to_radians());
                    let bound = libm::sqrt(q * q + d * d - 2.0 * q * d * cos) + 1e-9;
                    let err = sim.models[o].ball().pos.dist(sim.ball.pos);
                    assert!(
                        err <= bound,
                        "player {o} at time {}: {err} m off at {d} m (bound {bound})",
                        sim.time
                    );
                    assert!(sim.models[o].ball_known(sim.time));
                    checked += 1;
                }
            }
            sim.run_cycle(&mut rng);
        }
        // Two sees in three cycles, five players each, most within 20 m.
        assert!(
            checked > cycles * 2 / 3 * 5 * 3 / 4,
            "{checked}, {far} beyond 20 m"
        );
    }
}
