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
//! framework's `KeepawayPlayer.cc` with full, noiseless state (no 150 ms vision, no
//! communication). Stamina is not modelled: it stays full, as on rcssserver 12.x (where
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
//! - **Perception**: full, exact state every cycle (as RoboCup# and the full-state
//!   option of later forks); the real players see every 150 ms with noise. Episodes with
//!   good passing are therefore longer than on the server (see the calibration example).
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
//! [`physics`] (server model), [`skills`] (player skills), [`state`] (state variables
//! and the hand-coded policy), [`learn`] (tile coding and the SMDP Sarsa driver),
//! [`mapping`] (3v2 ← 4v3 … mappings).

pub mod learn;
pub mod mapping;
pub mod physics;
pub mod skills;
pub mod state;

use crate::error::{Error, check_finite, check_len};
use crate::rng::{uniform_below, uniform_f64};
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
        Ok(())
    }

    fn restart(&mut self) {
        self.memory = [KeeperMemory::default(); MAX_KEEPERS];
        self.cycle = 0;
        self.take_time = 0;
        self.ended = None;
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

    /// Keeper indices sorted by distance to `keeper` (itself first) and taker indices
    /// sorted by distance to `keeper`.
    fn sorted(&self, keeper: usize) -> ([usize; MAX_KEEPERS], [usize; MAX_TAKERS]) {
        let (k, t) = (self.config.keepers, self.config.takers);
        let me = self.keepers[keeper].body.pos;
        let mut kp = [Vec2::default(); MAX_KEEPERS];
        let mut tp = [Vec2::default(); MAX_TAKERS];
        for (d, p) in kp.iter_mut().zip(self.keepers()) {
            *d = p.body.pos;
        }
        for (d, p) in tp.iter_mut().zip(self.takers()) {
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
        let (ki, ti) = self.sorted(keeper);
        let players = ki[..k]
            .iter()
            .map(|&i| self.keepers[i].body.pos)
            .chain(ti[..t].iter().map(|&j| self.takers[j].body.pos));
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
        let (ki, ti) = self.sorted(keeper);
        let mut kp = [Vec2::default(); MAX_KEEPERS];
        let mut tp = [Vec2::default(); MAX_TAKERS];
        for (p, &i) in kp.iter_mut().zip(&ki[..k]) {
            *p = self.keepers[i].body.pos;
        }
        for (p, &j) in tp.iter_mut().zip(&ti[..t]) {
            *p = self.takers[j].body.pos;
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

    fn kickable(&self, keeper: usize) -> bool {
        self.keepers[keeper].body.pos.dist(self.ball.pos) < KICKABLE_AREA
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
        let (k, t) = (self.config.keepers, self.config.takers);
        for i in 0..k {
            if self.memory[i].now.is_some() || !self.kickable(i) {
                continue;
            }
            if self.continues_pass(i) {
                self.memory[i].now = Some(self.memory[i].last_action);
                continue;
            }
            let action = match self.config.policy {
                KeeperPolicy::Learning => {
                    return Ok(Step::Decision {
                        keeper: i,
                        since_last: self.cycles_since_decision(i),
                    });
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
        self.run_cycle(rng);
        Ok(match self.ended {
            Some(end) => Step::Ended(end),
            None => Step::Cycle,
        })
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
            let (ki, _) = self.sorted(i);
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
        self.referee();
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
