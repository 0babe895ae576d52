//! What each player knows of the field: [`Perception::Full`] (the exact state every cycle)
//! or [`Perception::Server`] (the soccer server's sensors and the framework's world model).
//!
//! # The `Server` model
//! Every player keeps its own [`WorldModel`] and decides from it alone; physics and the
//! referee use the true state. The facts below are from rcssserver 13.2.2 and the UT
//! keepaway framework (players on UvA Trilearn) as `docs/notes/keepaway-perception-sources.md`
//! records them, with its section numbers (§).
//!
//! **Launch** (§1): `keepaway.sh` starts the server with `visible_angle=360` and the
//! default quantisation steps, `synch_mode=0`; players speak protocol 12.
//!
//! **When players see** (§2–3.1): the framework first requests narrow/low views to find the
//! server's 300 ms frame, then normal/high, which sends a see every 150 ms: in every three
//! cycles a see right after the cycle's step, one 50 ms later, and none. All players lock
//! to the same frame. Here the server time (cycles since the simulator was made, not reset
//! between episodes, since one server process runs a whole experiment) decides:
//! a see in cycles with `time % 3` of 0 or 1, none when it is 2 (the phase constant is
//! not in any source; 0 is this model's choice). A see describes the state after the
//! cycle's step in both see cycles, so both carry the same information.
//!
//! **What a see holds** (§3.2–3.3), for every other object (the 360° cone contains all):
//! distance `qd = q(exp(q(ln(d + 1e-10), 0.1)), 0.1)` with `q(v, s) = rint(v/s)·s`, and the
//! direction relative to the body rounded to a whole degree (the neck is kept aligned with
//! the body: the framework's players only turn the neck to align it). Unless dropped, also
//! the distance change `qd·q(Δv·e/d, 0.02)` and the direction change `q(deg(Δv×e/d), 0.1)`
//! (°/cycle), and for players the body direction relative to the observer's, rounded. An
//! object beyond 20 m loses its velocity (and a player its number) with probability
//! `(qd − 20)/20`, one draw each; a player beyond 40 m also its team with probability
//! `(qd − 40)/20`, drawn first. A draw is made only when the probability is strictly
//! between 0 and 1: `uniform_f64 < p`.
//!
//! **The world model** (§9):
//! - *Own state* is the true one. The body sensor gives speed to 0.01 m/cycle and
//!   direction to 1°, and the particle filter over about 50 flags localises within a few
//!   centimetres and well under a degree (§9.3, an estimate, not measured); this model neglects those errors.
//! - *After a see* (§9.3): a seen object's position is `me + polar(qd, dir + body)`; a
//!   velocity from the change information is `dist_chg·u + rad(dir_chg)·qd·u⊥` plus mine;
//!   players' speeds at or above 1.1 × 1.05 m/cycle are set to 1.05; the body direction is
//!   `body_dir + mine`. A ball velocity is averaged with the prediction when both axes
//!   agree within `2·ball_rand·|v_pred|`; it is 0 when an opponent is within 1.085 m of
//!   the seen ball and I am not; above 1.05 × 3 m/cycle it is scaled to 3. An object seen
//!   without velocity keeps its predicted one. A player seen without a number takes the
//!   slot of the closest estimate of its team (either team without a team) not seen in
//!   this see, with age ≤ 11, within 7.5 m and within `age·1.05 + 2` m; else the first
//!   slot of age > 11; else it is dropped. It gets velocity 0 (a see without number has no
//!   change information) and keeps its slot's body direction. The ghost removal of §9.3
//!   step 5 has nothing to remove with a 360° view and is not modelled.
//! - *Every cycle, before the see* (§9.4): the ball rolls one cycle (`pos += v; v ×= 0.94`,
//!   v = 0 if it ends within 1.085 m of the closest opponent), unless I kicked last cycle,
//!   the server executed the kick and my estimate had the ball kickable: then the ball gets
//!   my kick as I sent it, without noise (clipped to 3 m/cycle), moves and decays. Other
//!   players seen within 12 cycles move: teammates `pos += v; v ×= 0.4`, except
//!   teammate number 1 (index 0 of the own team), which the UvA code never extrapolates;
//!   the opponent fastest to my ball estimate moves 0.3 m toward it; the other opponents
//!   move 0.25 m along my x axis in the sign of the ball's x velocity (0.5 m beyond
//!   1 m/cycle), `v ×= 0.4`. Takers play from the right side, so their x axis is the
//!   field's −x. The collision inference of §9.4 is not modelled.
//! - *Confidence* is `1 − age/100`, the age being the cycles since the object was last
//!   seen (§9.1): the ball is lost at age ≥ 11 (conf < 0.90); players older than 12 cycles
//!   (conf < 0.88) are not extrapolated, and a keeper whose estimate holds one computes no
//!   state (it holds the ball without a learning step).
//! - *A lost ball* (§9.5): the player turns 60° a cycle to search for it; the side, chosen
//!   when the last search was more than 3 cycles ago, is +60° when the last estimate of the
//!   ball lies within 180° counter-clockwise of the body direction, else −60°.
//! - *Episode start* (§9.8): every estimate's age is wiped (positions kept), so players
//!   search or act on what they hear until their first see.
//!
//! **Say and hear** (§5): every player says every cycle, in at most 10 characters: the
//! ball (6 characters; when seen this cycle with velocity within 20 m, or seen within 3 m,
//! or within 1.085 m and my command sends it beyond 1.085 m of my next position: after a
//! pass kick the predicted ball, otherwise the estimate, velocity 0 when kickable), the
//! closest opponent seen this cycle within 3 m (4 characters) and, when 7 or fewer
//! characters are used, my next position (3 characters). Values are coded in 73 steps over
//! x ∈ [−53, 53), y ∈ [−34, 34), v ∈ [−2.7, 2.7) in the sender's frame and decoded to the
//! lower edge of the step. Each player hears, in the next cycle after its see, one
//! message drawn uniformly (`uniform_below`, only among two or more) from the teammates
//! that spoke, and applies it as the framework does (§5.3): the ball when it has never
//! been seen since the episode start, or its velocity information is more than 3 cycles
//! old, or older than the message's and more than 0.3 m/cycle off, while more than 3 m
//! away; an opponent or the speaker when not seen in the last 3 or 2 cycles.
//!
//! **Timing** (§2.4, §8): the server executes the first body command it receives between
//! two steps, on the state after the earlier step. The framework sends right after a see
//! or, in a cycle without one, 61 ms after the body sense; with no network delay every
//! command arrives within the cycle, so none acts late or is lost (the framework's "holes"
//! cannot occur, §8.3). What timing changes is what a decision is made from: in the cycle
//! without a see, estimates extrapolated from the previous cycle. One decision per cycle is
//! taken, after the see when there is one (§8.2 reads a second, reward-0 learning step in
//! some see cycles from the code; it was never observed and is not modelled). A kick is
//! executed only if the true ball is within the true kickable area (1.085 m); otherwise
//! it uses up the cycle's command ([`super::physics::apply_command`]). Commands go out as
//! the framework formats them (§9.7): whole numbers, truncated toward zero.
//!
//! **Random draws**, once per cycle before any decision, from the simulator's one
//! generator: for each player (keepers in index order, then takers) its see's draws, ball
//! first, then the other players in index order (keepers, then takers); then for each
//! player in the same order its hearing draw.

use super::physics::{Body, Command, Player, Vec2, kick_power_rate, normalize_deg, server::*};
use super::skills::{View, fastest_to_ball, turn_moment};
use super::{MAX_KEEPERS, MAX_TAKERS};
use crate::error::Error;
use crate::rng::{uniform_below, uniform_f64};
use rand_core::Rng;

/// How players perceive the field.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Perception {
    /// The exact state of every object every cycle (the simulator's first model).
    #[default]
    Full,
    /// The server's quantised sees every 150 ms, the framework's world model, say and
    /// hear (see the [module docs](self)).
    Server,
}

impl Perception {
    /// Every model, in declaration order.
    pub const ALL: &'static [Perception] = &[Perception::Full, Perception::Server];

    /// The model's name: `full` or `server`.
    pub fn name(self) -> &'static str {
        match self {
            Perception::Full => "full",
            Perception::Server => "server",
        }
    }

    /// The model named `name`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] listing the valid names (full, server).
    pub fn from_name(name: &str) -> Result<Self, Error> {
        match name {
            "full" => Ok(Perception::Full),
            "server" => Ok(Perception::Server),
            _ => Err(Error::InvalidParameter {
                name: "perception",
                expected: "one of full, server",
            }),
        }
    }
}

/// Whether `time` (server cycles) is a cycle with a see (two of every three).
pub fn sees(time: u64) -> bool {
    time % 3 != 2
}

/// The server's `Quantize`: `rint(v / q) · q` (ties to even).
fn quantize(v: f64, q: f64) -> f64 {
    libm::rint(v / q) * q
}

/// The server's quantised distance of an object `d` m away (player and ball step 0.1).
pub fn quantized_distance(d: f64) -> f64 {
    quantize(libm::exp(quantize(libm::log(d + 1e-10), 0.1)), 0.1)
}

/// The server's `decide(p)`: true for `p ≥ 1`, false for `p ≤ 0`, else one draw.
fn decide<R: Rng + ?Sized>(rng: &mut R, p: f64) -> bool {
    if p >= 1.0 {
        true
    } else if p <= 0.0 {
        false
    } else {
        uniform_f64(rng) < p
    }
}

/// The framework's confidence in an estimate `age` cycles old (`None`: never seen).
fn confidence(age: Option<u64>) -> f64 {
    match age {
        None => 0.0,
        Some(a) => (1.0 - a as f64 / 100.0).max(0.0),
    }
}

/// Whether an estimate last seen at `at` is extrapolated at `now` (confidence ≥ 0.88,
/// an age of at most 12 cycles).
fn recent(at: Option<u64>, now: u64) -> bool {
    at.is_some_and(|a| now.saturating_sub(a) <= 12)
}

/// One polar observation relative to the observer, as the framework reconstructs it: the
/// position, and the velocity when the change information came with it.
struct Observed {
    pos: Vec2,
    vel: Option<Vec2>,
    qd: f64,
}

/// Observes `obj` from `me` (the true states); `with_change` says whether the change
/// information is sent.
fn observe(me: &Player, obj: &Body, with_change: impl FnOnce(f64) -> bool) -> Observed {
    let rel = obj.pos - me.body.pos;
    let d = rel.norm();
    let qd = quantized_distance(d);
    let dir = libm::rint(normalize_deg(rel.dir() - me.angle));
    let global = dir + me.angle;
    let pos = me.body.pos + Vec2::polar(qd, global);
    let vel = with_change(qd).then(|| {
        let (mut dist_chg, mut dir_chg) = (0.0, 0.0);
        if d > 0.0 {
            let dv = obj.vel - me.body.vel;
            let e = rel * (1.0 / d);
            dist_chg = qd * quantize(dv.dot(e) / d, 0.02);
            let raw = ((dv.y * e.x - dv.x * e.y) / d).to_degrees();
            dir_chg = if raw == 0.0 { 0.0 } else { quantize(raw, 0.1) };
        }
        Vec2::polar(dist_chg, global)
            + Vec2::polar(dir_chg.to_radians() * qd, global + 90.0)
            + me.body.vel
    });
    Observed { pos, vel, qd }
}

/// One other player as a see reports it.
#[derive(Debug, Clone, Copy, Default)]
struct SeenPlayer {
    keeper: bool,
    index: usize,
    pos: Vec2,
    /// From the change information (players seen with their number).
    vel: Option<Vec2>,
    /// Body direction, degrees (used for players seen with their number).
    angle: f64,
    /// The team, when the see gives it.
    team: Option<bool>,
    /// Whether the see gives the number.
    numbered: bool,
}

/// What one player said in a cycle (decoded as its hearers read it, in field
/// coordinates).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Message {
    /// The ball's position and velocity, and the cycles they are old (0 or 1).
    pub ball: Option<(Vec2, Vec2, u32)>,
    /// An opponent's index and position.
    pub opponent: Option<(usize, Vec2)>,
    /// The speaker's next position.
    pub own: Option<Vec2>,
}

impl Message {
    fn is_empty(&self) -> bool {
        self.ball.is_none() && self.opponent.is_none() && self.own.is_none()
    }
}

/// One value through the say encoder's 73 steps over `[lo, hi)`, decoded to the step's
/// lower edge.
fn code(v: f64, lo: f64, hi: f64) -> f64 {
    let step = libm::floor((v - lo) / (hi - lo) * 73.0).clamp(0.0, 72.0);
    step / 73.0 * (hi - lo) + lo
}

/// A position through the encoder, in the frame of a player whose x axis is `flip`·x.
fn code_pos(p: Vec2, flip: f64) -> Vec2 {
    Vec2::new(
        flip * code(flip * p.x, -53.0, 53.0),
        flip * code(flip * p.y, -34.0, 34.0),
    )
}

/// A velocity through the encoder, in the frame of a player whose x axis is `flip`·x.
fn code_vel(v: Vec2, flip: f64) -> Vec2 {
    Vec2::new(
        flip * code(flip * v.x, -2.7, 2.7),
        flip * code(flip * v.y, -2.7, 2.7),
    )
}

/// The ball after one cycle of `kick` by `me`, as the client predicts it: `v + polar(rate
/// · power, dir + body)` clipped to 3 m/cycle, then moved and decayed, without noise.
fn kicked_ball(me: &Player, ball: &Body, power: f64, dir: f64) -> Body {
    let rate = kick_power_rate(me, ball.pos);
    let mut v = ball.vel + Vec2::polar(rate * power, dir + me.angle);
    if v.norm() > BALL_SPEED_MAX {
        v = v.with_norm(BALL_SPEED_MAX);
    }
    Body {
        pos: ball.pos + v,
        vel: v * BALL_DECAY,
        accel: Vec2::default(),
    }
}

/// A player's own position next cycle after `command`, as the client predicts it.
fn next_own(me: &Player, command: Command) -> Vec2 {
    let mut v = me.body.vel;
    if let Command::Dash(p) = command {
        v += Vec2::polar(p * DASH_POWER_RATE, me.angle);
        if v.norm() > PLAYER_SPEED_MAX {
            v = v.with_norm(PLAYER_SPEED_MAX);
        }
    }
    me.body.pos + v
}

/// A command as the framework's player sends it: powers and angles truncated toward zero
/// to whole numbers (`SoccerCommand`'s `%d` formats), the kick direction normalised first.
pub fn as_sent(command: Command) -> Command {
    match command {
        Command::None => Command::None,
        Command::Dash(p) => Command::Dash(libm::trunc(p.clamp(MIN_POWER, MAX_POWER))),
        Command::Turn(m) => Command::Turn(libm::trunc(m.clamp(-MAX_MOMENT, MAX_MOMENT))),
        Command::Kick(p, d) => Command::Kick(
            libm::trunc(p.clamp(0.0, MAX_POWER)),
            libm::trunc(normalize_deg(d)),
        ),
    }
}

/// One player's side and index: its teammates and opponents.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Who {
    /// A keeper (else a taker).
    pub keeper: bool,
    /// Index among its team.
    pub index: usize,
}

impl Who {
    /// The x axis of the player's own frame in field x: +1 for keepers (left side), −1
    /// for takers (right side, the UvA frame rotated by 180°).
    fn flip(self) -> f64 {
        if self.keeper { 1.0 } else { -1.0 }
    }
}

/// The true state a see observes.
#[derive(Debug, Clone, Copy)]
pub struct Truth<'a> {
    /// The ball.
    pub ball: &'a Body,
    /// The keepers.
    pub keepers: &'a [Player],
    /// The takers.
    pub takers: &'a [Player],
}

/// One player's estimate of the field (see the [module docs](self)); ages are counted in
/// server cycles from the times stored here.
#[derive(Debug, Clone)]
pub struct WorldModel {
    ball: Body,
    keepers: [Player; MAX_KEEPERS],
    takers: [Player; MAX_TAKERS],
    /// Server time the ball was last seen (or the time a heard ball is dated to).
    ball_at: Option<u64>,
    /// Server time of the ball's last velocity information from a see.
    ball_change_at: Option<u64>,
    keeper_at: [Option<u64>; MAX_KEEPERS],
    taker_at: [Option<u64>; MAX_TAKERS],
    /// Server time and side (+1 or −1) of the last search turn.
    search: Option<(u64, f64)>,
    /// The opponents' dead reckoning of this cycle, not applied yet: the ball estimate it
    /// reads and the server time. A see that observes every opponent with its number
    /// overwrites all it would write, so it is applied only when something reads it
    /// ([`WorldModel::settle`]); the result is the same as applying it at once.
    pending: Option<(Body, u64)>,
}

impl WorldModel {
    /// A model that has seen nothing.
    pub const fn new() -> Self {
        const P: Player = Player {
            body: Body {
                pos: Vec2::new(0.0, 0.0),
                vel: Vec2::new(0.0, 0.0),
                accel: Vec2::new(0.0, 0.0),
            },
            angle: 0.0,
        };
        Self {
            ball: Body {
                pos: Vec2::new(0.0, 0.0),
                vel: Vec2::new(0.0, 0.0),
                accel: Vec2::new(0.0, 0.0),
            },
            keepers: [P; MAX_KEEPERS],
            takers: [P; MAX_TAKERS],
            ball_at: None,
            ball_change_at: None,
            keeper_at: [None; MAX_KEEPERS],
            taker_at: [None; MAX_TAKERS],
            search: None,
            pending: None,
        }
    }

    /// The episode-start wipe (`resetEpisode`): nothing counts as seen; estimates stay.
    pub fn wipe(&mut self) {
        self.ball_at = None;
        self.ball_change_at = None;
        self.keeper_at = [None; MAX_KEEPERS];
        self.taker_at = [None; MAX_TAKERS];
    }

    /// The estimate as a skill reads it, with `k` keepers, `t` takers and the region's
    /// half sizes.
    pub fn view(&self, k: usize, t: usize, half: Vec2) -> View<'_> {
        View {
            ball: &self.ball,
            keepers: &self.keepers[..k],
            takers: &self.takers[..t],
            half,
        }
    }

    /// The ball's estimate.
    pub fn ball(&self) -> &Body {
        &self.ball
    }

    /// Whether the ball is known at server time `now` (confidence ≥ 0.90, `ball_conf_thr`).
    pub fn ball_known(&self, now: u64) -> bool {
        confidence(self.ball_at.map(|t| now.saturating_sub(t))) >= 0.90
    }

    /// Whether every player of the first `k` keepers and `t` takers other than `me` is
    /// estimated with confidence ≥ 0.88 (`player_conf_thr`), as the state variables need.
    pub fn players_known(&self, me: Who, k: usize, t: usize, now: u64) -> bool {
        let ok = |at: Option<u64>| confidence(at.map(|a| now.saturating_sub(a))) >= 0.88;
        let keepers = self.keeper_at[..k]
            .iter()
            .enumerate()
            .all(|(i, &a)| (me.keeper && i == me.index) || ok(a));
        let takers = self.taker_at[..t]
            .iter()
            .enumerate()
            .all(|(j, &a)| (!me.keeper && j == me.index) || ok(a));
        keepers && takers
    }

    fn own_mut(&mut self, me: Who) -> &mut Player {
        if me.keeper {
            &mut self.keepers[me.index]
        } else {
            &mut self.takers[me.index]
        }
    }

    fn own(&self, me: Who) -> &Player {
        if me.keeper {
            &self.keepers[me.index]
        } else {
            &self.takers[me.index]
        }
    }

    /// The body sense and dead reckoning of one cycle (before the see): `truth_me` is the
    /// player's true state now, `kick` its kick of the last cycle if the server executed
    /// it.
    pub fn sense(
        &mut self,
        me: Who,
        truth_me: &Player,
        kick: Option<(f64, f64)>,
        k: usize,
        t: usize,
        now: u64,
    ) {
        let before = *self.own(me);
        let (mates, mate_at, opps) = if me.keeper {
            (
                &mut self.keepers[..k],
                &self.keeper_at[..k],
                &self.takers[..t],
            )
        } else {
            (
                &mut self.takers[..t],
                &self.taker_at[..t],
                &self.keepers[..k],
            )
        };
        let prior_ball = self.ball;
        let kicked = kick.filter(|_| prior_ball.pos.dist(before.body.pos) < KICKABLE_AREA);
        self.ball = match kicked {
            Some((power, dir)) => kicked_ball(&before, &prior_ball, power, dir),
            None => {
                let mut b = prior_ball;
                b.pos += b.vel;
                b.vel = b.vel * BALL_DECAY;
                let closest = opps
                    .iter()
                    .map(|o| o.body.pos.dist(b.pos))
                    .min_by(f64::total_cmp);
                if closest.is_some_and(|d| d < KICKABLE_AREA) {
                    b.vel = Vec2::default();
                }
                b
            }
        };
        for (i, (m, &at)) in mates.iter_mut().zip(mate_at).enumerate() {
            if i == me.index || i == 0 || !recent(at, now) {
                continue;
            }
            m.body.pos += m.body.vel;
            m.body.vel = m.body.vel * PLAYER_DECAY;
        }
        // The opponents' heuristic reads the ball's prior estimate.
        self.pending = Some((prior_ball, now));
        let own = self.own_mut(me);
        *own = *truth_me;
        own.body.accel = Vec2::default();
    }

    /// Applies the opponents' dead reckoning of [`WorldModel::sense`] if it is pending:
    /// the opponent fastest to the prior ball estimate moves 0.3 m toward it, the others
    /// 0.25 m (0.5 m) along my x axis in the sign of the ball's x velocity; `v ×= 0.4`.
    pub fn settle(&mut self, me: Who, k: usize, t: usize) {
        let Some((prior_ball, now)) = self.pending.take() else {
            return;
        };
        let flip = me.flip();
        let (opps, opp_at) = if me.keeper {
            (&mut self.takers[..t], &self.taker_at[..t])
        } else {
            (&mut self.keepers[..k], &self.keeper_at[..k])
        };
        let fastest = fastest_to_ball(opps, &prior_ball).0;
        let ball_vx = flip * prior_ball.vel.x;
        let shift = flip
            * if ball_vx > 0.0 {
                if ball_vx > 1.0 { 0.5 } else { 0.25 }
            } else if ball_vx < -1.0 {
                -0.5
            } else {
                -0.25
            };
        for (j, (o, &at)) in opps.iter_mut().zip(opp_at).enumerate() {
            if !recent(at, now) {
                continue;
            }
            if j == fastest {
                let to = prior_ball.pos - o.body.pos;
                o.body.pos += to.with_norm(to.norm().min(0.3));
            } else {
                o.body.pos.x += shift;
            }
            o.body.vel = o.body.vel * PLAYER_DECAY;
        }
    }

    /// A see at server time `now` of the true state (see the [module docs](self)).
    pub fn see<R: Rng + ?Sized>(&mut self, me: Who, truth: &Truth<'_>, now: u64, rng: &mut R) {
        let (k, t) = (truth.keepers.len(), truth.takers.len());
        let mine = if me.keeper {
            truth.keepers[me.index]
        } else {
            truth.takers[me.index]
        };
        // The draws in the documented order: ball, then keepers, then takers.
        let ball = observe(&mine, truth.ball, |qd| !decide(rng, (qd - 20.0) / 20.0));
        // Every player is observed (with its draws) before any estimate changes, so that
        // the pending dead reckoning is applied only if the see leaves some of it standing.
        let mut seen = [SeenPlayer::default(); MAX_KEEPERS + MAX_TAKERS];
        let mut n = 0;
        let players = truth
            .keepers
            .iter()
            .enumerate()
            .map(|(i, p)| (true, i, p))
            .chain(truth.takers.iter().enumerate().map(|(j, p)| (false, j, p)));
        for (keeper, index, p) in players {
            if keeper == me.keeper && index == me.index {
                continue;
            }
            let mut team_known = true;
            let mut numbered = true;
            let o = observe(&mine, &p.body, |qd| {
                team_known = !decide(rng, (qd - 40.0) / 20.0);
                numbered = team_known && !decide(rng, (qd - 20.0) / 20.0);
                numbered
            });
            seen[n] = SeenPlayer {
                keeper,
                index,
                pos: o.pos,
                vel: o.vel,
                angle: normalize_deg(libm::rint(normalize_deg(p.angle - mine.angle)) + mine.angle),
                team: team_known.then_some(keeper),
                numbered,
            };
            n += 1;
        }
        let seen = &seen[..n];
        if seen.iter().all(|p| p.numbered || p.keeper == me.keeper) {
            // Every opponent is seen with its number: the see overwrites all that the
            // pending dead reckoning would write.
            self.pending = None;
        } else {
            self.settle(me, k, t);
        }
        let mut unknown = [(Vec2::default(), None::<bool>); MAX_KEEPERS + MAX_TAKERS];
        let mut unknowns = 0;
        let mut seen_k = [false; MAX_KEEPERS];
        let mut seen_t = [false; MAX_TAKERS];
        for p in seen {
            if !p.numbered {
                unknown[unknowns] = (p.pos, p.team);
                unknowns += 1;
                continue;
            }
            let (est, at) = if p.keeper {
                seen_k[p.index] = true;
                (&mut self.keepers[p.index], &mut self.keeper_at[p.index])
            } else {
                seen_t[p.index] = true;
                (&mut self.takers[p.index], &mut self.taker_at[p.index])
            };
            est.body.pos = p.pos;
            let mut v = p.vel.unwrap_or(est.body.vel);
            if v.norm() >= 1.1 * PLAYER_SPEED_MAX {
                v = v.with_norm(PLAYER_SPEED_MAX);
            }
            est.body.vel = v;
            est.angle = p.angle;
            *at = Some(now);
        }
        for &(pos, team) in &unknown[..unknowns] {
            self.map_unknown(me, pos, team, &mut seen_k[..k], &mut seen_t[..t], now);
        }
        // The ball after the players: its velocity rule reads the opponents just seen.
        let prior = self.ball.vel;
        let mut v = match ball.vel {
            Some(seen) => {
                let tol = 2.0 * BALL_RAND * prior.norm();
                self.ball_change_at = Some(now);
                if libm::fabs(seen.x - prior.x) <= tol && libm::fabs(seen.y - prior.y) <= tol {
                    (seen + prior) * 0.5
                } else {
                    seen
                }
            }
            None => prior,
        };
        let opps = if me.keeper {
            &self.takers[..t]
        } else {
            &self.keepers[..k]
        };
        let pressed = opps
            .iter()
            .any(|o| o.body.pos.dist(ball.pos) < KICKABLE_AREA);
        if pressed && ball.qd > KICKABLE_AREA {
            v = Vec2::default();
        } else if v.norm() > 1.05 * BALL_SPEED_MAX {
            v = v.with_norm(BALL_SPEED_MAX);
        }
        self.ball.pos = ball.pos;
        self.ball.vel = v;
        self.ball_at = Some(now);
        *self.own_mut(me) = mine;
        self.own_mut(me).body.accel = Vec2::default();
    }

    /// `mapUnknownPlayers` for one player seen at `pos` without a number, of team `team`
    /// (`Some(true)` keepers, `None` either).
    fn map_unknown(
        &mut self,
        me: Who,
        pos: Vec2,
        team: Option<bool>,
        seen_k: &mut [bool],
        seen_t: &mut [bool],
        now: u64,
    ) {
        let age = |at: Option<u64>| at.map(|a| now.saturating_sub(a));
        let mut best: Option<(f64, bool, usize)> = None;
        let mut empty: Option<(bool, usize)> = None;
        for keeper in [true, false] {
            if team.is_some_and(|t| t != keeper) {
                continue;
            }
            let (est, at, seen): (&[Player], &[Option<u64>], &[bool]) = if keeper {
                (&self.keepers, &self.keeper_at, seen_k)
            } else {
                (&self.takers, &self.taker_at, seen_t)
            };
            for (i, (p, &s)) in est.iter().zip(seen).enumerate() {
                if (keeper == me.keeper && i == me.index) || s {
                    continue;
                }
                match age(at[i]) {
                    Some(a) if a <= 11 => {
                        let d = p.body.pos.dist(pos);
                        if d < 7.5
                            && d < a as f64 * PLAYER_SPEED_MAX + 2.0
                            && best.is_none_or(|b| d < b.0)
                        {
                            best = Some((d, keeper, i));
                        }
                    }
                    _ => {
                        if empty.is_none() {
                            empty = Some((keeper, i));
                        }
                    }
                }
            }
        }
        let Some((keeper, i)) = best.map(|b| (b.1, b.2)).or(empty) else {
            return;
        };
        let (p, at) = if keeper {
            seen_k[i] = true;
            (&mut self.keepers[i], &mut self.keeper_at[i])
        } else {
            seen_t[i] = true;
            (&mut self.takers[i], &mut self.taker_at[i])
        };
        p.body.pos = pos;
        p.body.vel = Vec2::default();
        *at = Some(now);
    }

    /// What the player says after choosing `command` at server time `now` (see the
    /// [module docs](self)).
    pub fn say(&self, me: Who, command: Command, k: usize, t: usize, now: u64) -> Message {
        let flip = me.flip();
        let mine = self.own(me);
        let next = next_own(mine, command);
        let ball = &self.ball;
        let d = ball.pos.dist(mine.body.pos);
        let kickable = d < KICKABLE_AREA;
        let after = match command {
            Command::Kick(p, dir) if kickable => kicked_ball(mine, ball, p, dir).pos,
            _ => ball.pos + ball.vel,
        };
        let seen_now = self.ball_at == Some(now);
        let mut msg = Message::default();
        let mut size = 0;
        if (self.ball_change_at == Some(now) && d < 20.0)
            || (seen_now && d < 3.0)
            || (kickable && after.dist(next) > KICKABLE_AREA)
        {
            let (pos, vel, age) = match command {
                Command::Kick(p, dir) if kickable => {
                    let b = kicked_ball(mine, ball, p, dir);
                    if b.pos.dist(next) > KICKABLE_AREA + 0.2 {
                        (b.pos, b.vel, 0)
                    } else {
                        (ball.pos, Vec2::default(), 1)
                    }
                }
                _ if kickable => (ball.pos, Vec2::default(), 1),
                _ => (ball.pos, ball.vel, 1),
            };
            msg.ball = Some((code_pos(pos, flip), code_vel(vel, flip), age));
            size += 6;
        }
        let (opps, opp_at) = if me.keeper {
            (&self.takers[..t], &self.taker_at[..t])
        } else {
            (&self.keepers[..k], &self.keeper_at[..k])
        };
        let close = opps
            .iter()
            .zip(opp_at)
            .enumerate()
            .filter(|(_, (_, at))| **at == Some(now))
            .map(|(j, (o, _))| (j, o.body.pos, o.body.pos.dist(mine.body.pos)))
            .filter(|o| o.2 < 3.0)
            .min_by(|a, b| a.2.total_cmp(&b.2));
        if let Some((j, pos, _)) = close {
            msg.opponent = Some((j, code_pos(pos, flip)));
            size += 4;
        }
        if size <= 7 {
            msg.own = Some(code_pos(next, flip));
        }
        msg
    }

    /// Applies a message heard at server time `now` from teammate `from` (§5.3).
    pub fn hear(&mut self, me: Who, from: usize, msg: &Message, now: u64) {
        if let Some((mut pos, mut vel, cycles)) = msg.ball {
            for _ in 0..cycles {
                pos += vel;
                vel = vel * BALL_DECAY;
            }
            let mine = self.own(me).body.pos;
            let far = self.ball.pos.dist(mine) > 3.0;
            let change_age = self.ball_change_at.map(|a| now.saturating_sub(a));
            let differs = vel.dist(self.ball.vel) > 0.3;
            let apply = self.ball_at.is_none()
                || (change_age.is_none_or(|a| a > 3) && far)
                || (change_age.is_none_or(|a| a > u64::from(cycles)) && differs && far);
            let conf = (1.0 - f64::from(cycles) / 100.0) - 0.01;
            let current = confidence(self.ball_at.map(|a| now.saturating_sub(a)));
            if apply && (current < conf || differs) {
                self.ball.pos = pos;
                self.ball.vel = vel;
                // The framework dates it `(1 − conf)·100` cycles back: 2 for a 1-cycle-old
                // message, 1 for a fresh one.
                self.ball_at = Some(now.saturating_sub(u64::from(cycles) + 1));
            }
        }
        let (opps, opp_at) = if me.keeper {
            (&mut self.takers[..], &mut self.taker_at[..])
        } else {
            (&mut self.keepers[..], &mut self.keeper_at[..])
        };
        if let Some((j, pos)) = msg.opponent
            && j < opps.len()
            && confidence(opp_at[j].map(|a| now.saturating_sub(a))) < 0.98
        {
            opps[j].body.pos = pos;
            opps[j].body.vel = Vec2::default();
            opp_at[j] = Some(now.saturating_sub(2));
        }
        let (mates, mate_at) = if me.keeper {
            (&mut self.keepers[..], &mut self.keeper_at[..])
        } else {
            (&mut self.takers[..], &mut self.taker_at[..])
        };
        if let Some(pos) = msg.own
            && from < mates.len()
            && from != me.index
            && confidence(mate_at[from].map(|a| now.saturating_sub(a))) < 0.99
        {
            mates[from].body.pos = pos;
            mates[from].body.vel = Vec2::default();
            mate_at[from] = Some(now.saturating_sub(1));
        }
    }

    /// `searchBall`: a 60° turn toward the side where the ball was last estimated (the side
    /// kept while searching continues), at server time `now`.
    pub fn search(&mut self, me: Who, now: u64) -> Command {
        let mine = *self.own(me);
        let side = match self.search {
            Some((at, side)) if now.saturating_sub(at) <= 3 => side,
            _ => {
                let to_ball = normalize_deg((self.ball.pos - mine.body.pos).dir() - mine.angle);
                if (0.0..=180.0).contains(&to_ball) {
                    1.0
                } else {
                    -1.0
                }
            }
        };
        self.search = Some((now, side));
        Command::Turn(turn_moment(&mine, side * 60.0))
    }
}

impl Default for WorldModel {
    fn default() -> Self {
        Self::new()
    }
}

/// Picks the message a player hears among `said` (one per teammate, the player's own
/// excluded by the caller): uniformly among the non-empty ones, one draw when two or
/// more spoke. Returns the speaker's index.
pub fn pick<R: Rng + ?Sized>(said: &[(usize, &Message)], rng: &mut R) -> Option<usize> {
    let n = said.iter().filter(|(_, m)| !m.is_empty()).count();
    if n == 0 {
        return None;
    }
    let chosen = uniform_below(rng, n as u64) as usize;
    said.iter()
        .filter(|(_, m)| !m.is_empty())
        .nth(chosen)
        .map(|(i, _)| *i)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_list_the_valid_ones() {
        for p in Perception::ALL {
            assert_eq!(Perception::from_name(p.name()), Ok(*p));
        }
        assert_eq!(
            Perception::from_name("noisy"),
            Err(Error::InvalidParameter {
                name: "perception",
                expected: "one of full, server",
            })
        );
    }

    #[test]
    fn distances_are_quantised_as_the_server_does() {
        // ln(10) = 2.3026 → 2.3 → e^2.3 = 9.974 → 10.0.
        assert!((quantized_distance(10.0) - 10.0).abs() < 1e-12);
        // ln(20) = 2.9957 → 3.0 → e^3 = 20.0855 → 20.1.
        assert!((quantized_distance(20.0) - 20.1).abs() < 1e-12);
        // Within the 5 % the logarithmic step allows.
        for i in 1..400 {
            let d = 0.1 * f64::from(i);
            assert!((quantized_distance(d) - d).abs() <= 0.052 * d + 0.05, "{d}");
        }
    }

    #[test]
    fn the_say_code_decodes_to_the_lower_edge() {
        let x = code(0.0, -53.0, 53.0);
        assert!(x <= 0.0 && x > -106.0 / 73.0);
        assert_eq!(code(1e9, -2.7, 2.7), 72.0 / 73.0 * 5.4 - 2.7);
        assert_eq!(code(-1e9, -2.7, 2.7), -2.7);
        // A taker codes in its mirrored frame: its bias points the other way in field x.
        assert!(code_pos(Vec2::new(0.0, 0.0), -1.0).x >= 0.0);
    }

    #[test]
    fn commands_are_sent_as_whole_numbers() {
        assert_eq!(as_sent(Command::Dash(57.9)), Command::Dash(57.0));
        assert_eq!(as_sent(Command::Turn(-33.7)), Command::Turn(-33.0));
        assert_eq!(as_sent(Command::Turn(400.0)), Command::Turn(180.0));
        assert_eq!(
            as_sent(Command::Kick(99.99, 270.5)),
            Command::Kick(99.0, -89.0)
        );
    }

    #[test]
    fn sees_come_in_two_of_three_cycles() {
        let n = (0..300).filter(|&t| sees(t)).count();
        assert_eq!(n, 200);
    }
}
