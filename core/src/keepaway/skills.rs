//! Player skills of the UT keepaway framework (`BasicPlayer.cc`, UvA Trilearn base) with
//! full, noiseless state: movement, interception, HoldBall, pass kicks, GetOpen and the
//! takers' marking.

use super::physics::{
    Body, Command, Player, Vec2, kick_power_rate, normalize_deg, predict_ball, server::*,
};
use super::{MAX_KEEPERS, MAX_TAKERS};

/// Angle in degrees beyond which `moveToPos` turns instead of dashing when getting open
/// (the framework's `when_to_turn` of 7°).
pub const GET_OPEN_TURN_DEG: f64 = 7.0;
/// Pass end speed: a pass is kicked so that the ball arrives with this speed, m/cycle
/// (`PlayerSettings.cc` compiled default 1.2).
pub const PASS_END_SPEED: f64 = 1.2;
/// Cycles of ball movement scanned for an interception point (`player_when_to_intercept`).
pub const INTERCEPT_HORIZON: u32 = 30;
/// Half-width ratio of the pass cone: a player blocks the lane from `a` to `b` when its
/// distance to the segment is below 0.3 × its distance along it from `a`.
pub const CONE_RATIO: f64 = 0.3;

/// What a skill sees: the ball and every player, in field coordinates (m, m/cycle).
#[derive(Debug, Clone, Copy)]
pub struct View<'a> {
    /// The ball.
    pub ball: &'a Body,
    /// The keepers.
    pub keepers: &'a [Player],
    /// The takers.
    pub takers: &'a [Player],
    /// Half length (x) and half width (y) of the keepaway region, m.
    pub half: Vec2,
}

/// The team a player belongs to, which fixes the frame its skills think in (the UvA
/// world model's, with its own goal on the left): the keepers start the server first
/// and play on the left, in the field's frame; the takers play on the right, whose frame
/// is the field's turned by 180°.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    /// The keepers.
    Left,
    /// The takers.
    Right,
}

impl Side {
    /// The field direction, degrees, of the direction `deg` of the side's own frame.
    pub fn field_dir(self, deg: f64) -> f64 {
        match self {
            Side::Left => normalize_deg(deg),
            Side::Right => normalize_deg(deg + 180.0),
        }
    }

    /// The x coordinate, m, of the field point `v` in the side's own frame.
    pub fn own_x(self, v: Vec2) -> f64 {
        match self {
            Side::Left => v.x,
            Side::Right => -v.x,
        }
    }
}

/// Where `p` will be next cycle without a command, m.
pub fn next_pos(p: &Player) -> Vec2 {
    p.body.pos + p.body.vel
}

/// The turn moment that turns `p` by `deg` degrees, compensating the inertia.
pub fn turn_moment(p: &Player, deg: f64) -> f64 {
    normalize_deg(deg) * (1.0 + INERTIA_MOMENT * p.body.vel.norm())
}

/// Turns the body toward `target` (seen from the next position).
pub fn turn_body_to(p: &Player, target: Vec2) -> Command {
    let ang = (target - next_pos(p)).dir() - p.angle;
    Command::Turn(turn_moment(p, ang))
}

/// `moveToPos`: turn if the target is more than `turn_deg` degrees off the body
/// direction, else dash with the power that brings the player as close to the target as
/// one cycle allows ([`dash_power_for`] over one cycle).
pub fn move_to(p: &Player, target: Vec2, turn_deg: f64) -> Command {
    move_to_in(p, target, turn_deg, 1)
}

/// `getPowerForDash`: the dash power that paces `p` to cover its forward distance to
/// `target` in `cycles` (at least 1) dashes: the first speed of a series decaying by 0.4
/// per cycle that sums to that distance, capped at 1.05 m/cycle, less the forward speed
/// it already has, over the 0.006 m/cycle² per power unit, within [−100, 100].
pub fn dash_power_for(p: &Player, target: Vec2, cycles: u32) -> f64 {
    let u = Vec2::polar(1.0, p.angle);
    let dist = (target - p.body.pos).dot(u);
    let n = f64::from(cycles.max(1));
    let first = dist * (1.0 - PLAYER_DECAY) / (1.0 - libm::pow(PLAYER_DECAY, n));
    let accel = first.min(PLAYER_SPEED_MAX) - p.body.vel.dot(u);
    (accel / DASH_POWER_RATE).clamp(MIN_POWER, MAX_POWER)
}

/// [`move_to`] arriving in `cycles`: the same turn, a dash paced by [`dash_power_for`].
pub fn move_to_in(p: &Player, target: Vec2, turn_deg: f64, cycles: u32) -> Command {
    let rel = target - next_pos(p);
    let d = rel.norm();
    if d < 0.05 {
        return Command::None;
    }
    let ang = normalize_deg(rel.dir() - p.angle);
    // Near the target a lateral miss below 0.5 m is accepted rather than turning each
    // cycle (with full state every cycle the framework's fixed threshold makes players
    // chasing a jiggling ball turn forever): turn when `|ang|` exceeds both `turn_deg` and
    // atan2(0.5, d). For d ≥ 0.05 m the latter is below 85°, so only an angle between
    // `turn_deg` and 90° needs the atan2.
    let off = libm::fabs(ang);
    if off > turn_deg && (off > 90.0 || off > libm::atan2(0.5, d).to_degrees()) {
        return Command::Turn(turn_moment(p, ang));
    }
    Command::Dash(dash_power_for(p, target, cycles))
}

/// Cycles `p` needs to bring `target` within its kickable area (1.085 m, the
/// `getMaximalKickDist` of `predictNrCyclesToPoint`): the turns needed, then dashes at full power from its
/// current forward speed, each speed capped at 1.05 m/cycle and decayed by 0.4.
pub fn cycles_to_reach(p: &Player, target: Vec2) -> u32 {
    Runner::new(p).count(target, u32::MAX)
}

/// Speed gained by a full-power dash, m/cycle (0.6).
const DASH_GAIN: f64 = MAX_POWER * DASH_POWER_RATE;

/// Cycles of dashes whose [`dash_cover`] reads from a table (more than the scan's 30).
const DASH_TABLE: usize = 32;

/// `Σ_{k<n} 0.4^k` for `n < 32`, by repeated multiplication in a const evaluation.
const DECAY_SUMS: [f64; DASH_TABLE] = {
    let mut table = [0.0; DASH_TABLE];
    let mut power = 1.0;
    let mut n = 1;
    while n < DASH_TABLE {
        table[n] = table[n - 1] + power;
        power *= PLAYER_DECAY;
        n += 1;
    }
    table
};

/// How far `n < 32` full-power dashes go when the first reaches speed `1 + e` m/cycle, in
/// exact arithmetic (to within 1e-13 m): the k-th dash goes `1 + e·0.4^(k−1)` (the speed
/// approaches its fixed point 0.6 / (1 − 0.4) = 1 m/cycle, below the 1.05 cap once the first
/// dash is under it), so `n` dashes go `n + e·Σ_{k<n} 0.4^k`.
fn dash_cover(n: u32, e: f64) -> f64 {
    f64::from(n) + e * DECAY_SUMS[n as usize]
}

/// How far the counting loops may drift from [`dash_cover`] and the turn sums through
/// rounding (below 1e-13 m for distances under a kilometre), with a wide margin: a target
/// within this distance of a bound is decided by the loops themselves.
const COVER_MARGIN: f64 = 1e-9;

/// Distance within which [`cycles_to_reach`] counts a target reached, m: the kickable
/// area, as the framework's interception counts.
const REACH: f64 = KICKABLE_AREA;

/// A player as the interception scan sees it: what [`cycles_to_reach`] needs of it that
/// does not depend on the target, computed once per scan instead of once per cycle of the
/// ball's roll-out.
#[derive(Debug, Clone, Copy)]
struct Runner {
    pos: Vec2,
    angle: f64,
    /// `|velocity|`, m/cycle.
    speed: f64,
    /// Bounds on how far the player gets in `n` cycles, whatever its direction; `None`
    /// for a speed above 1.05 m/cycle (only an external push gives one), for which they
    /// are not proven.
    cover: Option<Cover>,
}

/// The bounds of [`Runner::cover`]. With `s = speed ≤ 1.05`, no turn needed gives the most
/// cover: the dashes from speed `s`, each at least as long as the same cycle's turn
/// (`s·0.4^(k−1)`) or dash from rest of a player that turns first. More turns give less
/// (a turn covers less than the dash it delays), so the least cover is that of the
/// turns needed for 180° (the largest angle) followed by dashes from rest.
#[derive(Debug, Clone, Copy)]
struct Cover {
    /// `e` of [`dash_cover`] for dashes from speed `s`.
    dash_from_speed: f64,
    /// Turns needed for 180°.
    turns: u32,
    /// How far those turns go (the speed decaying), m.
    turned: f64,
}

impl Runner {
    fn new(p: &Player) -> Self {
        let speed = p.body.vel.norm();
        let cover = (speed <= PLAYER_SPEED_MAX).then(|| {
            let (mut ang_left, mut v, mut turns, mut turned) = (MAX_MOMENT, speed, 0, 0.0);
            while ang_left > 0.0 && turns < 4 {
                ang_left -= MAX_MOMENT / (1.0 + INERTIA_MOMENT * v);
                turned += v;
                v *= PLAYER_DECAY;
                turns += 1;
            }
            Cover {
                dash_from_speed: (speed + DASH_GAIN).min(PLAYER_SPEED_MAX) - 1.0,
                turns,
                turned,
            }
        });
        Self {
            pos: p.body.pos,
            angle: p.angle,
            speed,
            cover,
        }
    }

    /// Whether [`Runner::count`] for a target at `rel`, `left = |rel| − REACH` m away,
    /// is at most `limit`: decided from the bounds of [`Cover`] without the direction (an
    /// atan2) or the loops unless the distance lies within [`COVER_MARGIN`] of them.
    fn decide(&self, rel: Vec2, left: f64, limit: u32) -> bool {
        if left <= 0.0 {
            return true;
        }
        // `count`'s own bound first, so that every answer below agrees with its loops.
        if (limit as usize) >= DASH_TABLE
            || left > f64::from(limit) * self.speed.max(PLAYER_SPEED_MAX) + 1e-9
        {
            return self.count_rel(rel, limit) <= limit;
        }
        if let Some(c) = self.cover {
            if left > dash_cover(limit, c.dash_from_speed) + COVER_MARGIN {
                return false;
            }
            if c.turns <= limit
                && left < c.turned + dash_cover(limit - c.turns, DASH_GAIN - 1.0) - COVER_MARGIN
            {
                return true;
            }
        }
        // The direction decides: `count` with its dashes summed by `dash_cover` unless the
        // sum lies within the margin of the distance left.
        let (mut cycles, mut left, mut forward) = self.turn(rel, left);
        if cycles > limit {
            return false;
        }
        if left <= 0.0 {
            return true;
        }
        let sum = dash_cover(
            limit - cycles,
            (forward + DASH_GAIN).min(PLAYER_SPEED_MAX) - 1.0,
        );
        if left < sum - COVER_MARGIN {
            return true;
        }
        if left > sum + COVER_MARGIN {
            return false;
        }
        while left > 0.0 && cycles <= limit {
            forward = (forward + DASH_GAIN).min(PLAYER_SPEED_MAX);
            left -= forward;
            forward *= PLAYER_DECAY;
            cycles += 1;
        }
        cycles <= limit
    }

    /// [`cycles_to_reach`], counting no further than `limit + 1`: the interception scan
    /// only asks whether the count is at most `limit`, and stopping there saves most of
    /// the loop.
    fn count(&self, target: Vec2, limit: u32) -> u32 {
        self.count_rel(target - self.pos, limit)
    }

    /// [`Runner::count`] for a target at `rel`.
    fn count_rel(&self, rel: Vec2, limit: u32) -> u32 {
        let left = rel.norm() - REACH;
        if left <= 0.0 {
            return 0;
        }
        let speed = self.speed;
        // Every cycle below shortens `left` by at most the larger of the current and the
        // maximum speed, so a target farther than `limit` such steps is out of reach
        // without the direction (an atan2) or the loops; the margin covers the loops'
        // rounding.
        if limit < u32::MAX && left > f64::from(limit) * speed.max(PLAYER_SPEED_MAX) + 1e-9 {
            return limit.saturating_add(1);
        }
        let (mut cycles, mut left, mut forward) = self.turn(rel, left);
        while left > 0.0 && cycles < 200 && cycles <= limit {
            forward = (forward + DASH_GAIN).min(PLAYER_SPEED_MAX);
            left -= forward;
            forward *= PLAYER_DECAY;
            cycles += 1;
        }
        cycles
    }

    /// The turns toward a target at `rel` with `left` m to go: the cycles they take, the
    /// distance left after them, and the forward speed the dashes start from.
    fn turn(&self, rel: Vec2, mut left: f64) -> (u32, f64, f64) {
        let mut speed = self.speed;
        let ang = libm::fabs(normalize_deg(rel.dir() - self.angle));
        let mut cycles = 0;
        let mut ang_left = if ang > GET_OPEN_TURN_DEG { ang } else { 0.0 };
        while ang_left > 0.0 && cycles < 4 {
            ang_left -= MAX_MOMENT / (1.0 + INERTIA_MOMENT * speed);
            left -= speed;
            speed *= PLAYER_DECAY;
            cycles += 1;
        }
        let forward = if ang_left <= 0.0 && cycles == 0 {
            speed
        } else {
            0.0
        };
        (cycles, left, forward)
    }

    /// The first cycle `c ≤ last` (at most 30) that [`Runner::decide`] accepts for `path.at(c)`.
    ///
    /// A cycle is out of reach whenever `left > c·v + 1e-9` (`count`'s first bound, `v`
    /// the larger of the speed and 1.05 m/cycle). From one cycle to the next, `left`
    /// shrinks by at most the ball's travel and the bound grows by `v`, so the cycles
    /// before that slack is used up are skipped without their norms. The rounding of the
    /// positions is below 1e-11 m for the coordinates where this is used (a [`BallPath`]
    /// and a player within 10 km); the margin is 1e-9 m.
    fn first_reach(&self, path: &BallPath, last: u32) -> Option<u32> {
        let last = last.min(INTERCEPT_HORIZON);
        let v = self.speed.max(PLAYER_SPEED_MAX);
        let skip = path.tame && self.pos.x.abs() < 1e4 && self.pos.y.abs() < 1e4;
        let mut c = 1;
        while c <= last {
            let rel = path.at(c) - self.pos;
            let left = rel.norm() - REACH;
            if self.decide(rel, left, c) {
                return Some(c);
            }
            let mut slack = left - (f64::from(c) * v + 1e-9) - 1e-9;
            c += 1;
            if skip {
                while c <= last {
                    slack -= v + path.speed * BALL_STEPS[c as usize];
                    if slack <= 0.0 {
                        break;
                    }
                    c += 1;
                }
            }
        }
        None
    }

    /// [`intercept_point`] on a roll-out.
    fn intercept_point(&self, path: &BallPath) -> (u32, Vec2) {
        match self.first_reach(path, INTERCEPT_HORIZON) {
            Some(c) => (c, path.at(c)),
            None => (INTERCEPT_HORIZON + 1, path.at(INTERCEPT_HORIZON)),
        }
    }
}

/// An upper bound on the ball's free travel from cycle `n − 1` to `n`, in units of its
/// velocity: `0.94^(n−1)` with a relative allowance of 1e-12 for the rounding of the
/// roll-out's table.
const BALL_STEPS: [f64; INTERCEPT_HORIZON as usize + 1] = {
    let mut table = [0.0; INTERCEPT_HORIZON as usize + 1];
    let mut power = 1.0;
    let mut n = 1;
    while n <= INTERCEPT_HORIZON as usize {
        table[n] = power * (1.0 + 1e-12);
        power *= BALL_DECAY;
        n += 1;
    }
    table
};

/// The ball's free roll-out over the interception horizon, [`predict_ball`] for 0 to 30
/// cycles: computed once per cycle, read by every player's interception scan.
#[derive(Debug, Clone)]
pub struct BallPath {
    at: [Vec2; INTERCEPT_HORIZON as usize + 1],
    /// `|velocity|`, m/cycle.
    speed: f64,
    /// Whether the coordinates are small enough (within 10 km, under 100 m/cycle) for
    /// the skipping of [`Runner::first_reach`].
    tame: bool,
}

impl BallPath {
    /// The roll-out of `ball`.
    pub fn new(ball: &Body) -> Self {
        let mut at = [Vec2::default(); INTERCEPT_HORIZON as usize + 1];
        for (n, a) in (0..).zip(at.iter_mut()) {
            *a = predict_ball(ball, n);
        }
        let speed = ball.vel.norm();
        Self {
            at,
            speed,
            tame: ball.pos.x.abs() < 1e4 && ball.pos.y.abs() < 1e4 && speed < 100.0,
        }
    }

    /// [`predict_ball`] after `n ≤ 30` cycles (the position after 30 cycles for a larger
    /// `n`).
    pub fn at(&self, n: u32) -> Vec2 {
        self.at[n.min(INTERCEPT_HORIZON) as usize]
    }
}

/// The first cycle `i ≤ 30` at which `p` can reach the ball's predicted position, and that
/// position (the last scanned one when none is reachable: `(31, ball after 30 cycles)`).
pub fn intercept_point(p: &Player, ball: &Body) -> (u32, Vec2) {
    Runner::new(p).intercept_point(&BallPath::new(ball))
}

/// [`intercept_point`] on a precomputed roll-out of the ball.
pub fn intercept_point_on(p: &Player, path: &BallPath) -> (u32, Vec2) {
    Runner::new(p).intercept_point(path)
}

/// `intercept(false)` for player `p` of `side` against `opponents`: `interceptClose`
/// ([`intercept_close`]) when the ball is reached within 3 cycles or an opponent controls
/// it (is within its kickable area; the ball's free roll-out does not predict a dribbled
/// ball, so the simulator then goes to where the ball is); otherwise the interception
/// point of [`intercept_point`], reached with dashes paced to arrive on the cycle the scan
/// found (the horizon's 31 when none), or, when `p` drifts within 0.5 m of it anyway, a
/// turn to the direction 0° of its own frame.
pub fn intercept(p: &Player, ball: &Body, opponents: &[Player], side: Side) -> Command {
    let controlled = opponents
        .iter()
        .any(|o| o.body.pos.dist(ball.pos) < KICKABLE_AREA);
    let next = [predict_ball(ball, 1), predict_ball(ball, 2)];
    intercept_with(p, ball, next, opponents, controlled, side, || {
        intercept_point(p, ball)
    })
}

/// [`intercept`] given the ball's positions after 1 and 2 cycles, whether an opponent
/// controls the ball, and the interception cycle and point (asked for only when needed).
fn intercept_with(
    p: &Player,
    ball: &Body,
    next: [Vec2; 2],
    opponents: &[Player],
    controlled: bool,
    side: Side,
    target: impl FnOnce() -> (u32, Vec2),
) -> Command {
    let close = intercept_close(p, ball, next, opponents, side);
    if controlled {
        return close.unwrap_or_else(|| move_to(p, ball.pos, GET_OPEN_TURN_DEG));
    }
    let (cycles, point) = target();
    if cycles < 3
        && let Some(c) = close
    {
        return c;
    }
    // Where `p` ends without commands after up to 4 cycles (its speed decaying by 0.4).
    let n = f64::from(cycles.min(4));
    let drift = p.body.vel * ((1.0 - libm::pow(PLAYER_DECAY, n)) / (1.0 - PLAYER_DECAY));
    if (p.body.pos + drift).dist(point) < 0.5 {
        return turn_body_to(p, p.body.pos + Vec2::polar(1.0, side.field_dir(0.0)));
    }
    move_to_in(p, point, GET_OPEN_TURN_DEG, cycles)
}

/// Where `p` is after one dash of `power` (noiseless, the speed capped at 1.05 m/cycle), m.
fn after_dash(p: &Player, power: f64) -> Vec2 {
    let mut vel = p.body.vel + Vec2::polar(power * DASH_POWER_RATE, p.angle);
    if vel.norm() > PLAYER_SPEED_MAX {
        vel = vel.with_norm(PLAYER_SPEED_MAX);
    }
    p.body.pos + vel
}

/// `interceptClose` for `p` of `side`, the ball `next` after 1 and 2 cycles; `None` when
/// it finds no command (the ball farther than 3 player and 2 ball cycles, or no sequence
/// ends near it).
///
/// The one-dash interception is a dash to where the body line next cycle meets the
/// circle of `0.3 + 0.085 + 0.7/6` m around the ball (of the two, the one farther forward
/// in the side's frame, then the other), else a dash toward the ball, kept if it ends
/// within 0.95 × 1.085 m of the ball; with an opponent within 3 m of `p` it is taken at
/// once. Otherwise a turn to the side's 0° that leaves the ball within 0.8 × 1.085 m after
/// one (or two) turns is taken when it ends within 25° of 0°; failing that, when `p` faces
/// more than 25° away, a dash that stops it if that keeps the ball near after 2 cycles;
/// then the turn, then the dash. (The framework's deliberate collision with the ball,
/// `collideWithBall`, is not modelled.)
pub fn intercept_close(
    p: &Player,
    ball: &Body,
    next: [Vec2; 2],
    opponents: &[Player],
    side: Side,
) -> Option<Command> {
    let far = 3.0 * PLAYER_SPEED_MAX + (1.0 + BALL_DECAY) * BALL_SPEED_MAX + KICKABLE_AREA;
    if p.body.pos.dist(ball.pos) > far {
        return None;
    }
    let [b1, b2] = next;
    let me1 = next_pos(p);
    let near_after_dash =
        |power: f64| after_dash(p, libm::trunc(power)).dist(b1) < 0.95 * KICKABLE_AREA;
    let mut dash1 = None;
    // The body line next cycle against the circle around the ball: |me1 + t·u − b1| = r.
    let u = Vec2::polar(1.0, p.angle);
    let w = me1 - b1;
    let r = PLAYER_SIZE + BALL_SIZE + KICKABLE_MARGIN / 6.0;
    let (half_b, c) = (u.dot(w), w.dot(w) - r * r);
    let disc = half_b * half_b - c;
    if disc >= 0.0 {
        let root = libm::sqrt(disc);
        let (mut s1, mut s2) = (me1 + u * (-half_b - root), me1 + u * (-half_b + root));
        if side.own_x(s2) > side.own_x(s1) {
            core::mem::swap(&mut s1, &mut s2);
        }
        for s in [s1, s2] {
            let power = dash_power_for(p, s, 1);
            if near_after_dash(power) {
                dash1 = Some(Command::Dash(power));
                break;
            }
        }
    }
    if dash1.is_none() {
        let power = dash_power_for(p, b1, 1);
        if near_after_dash(power) {
            dash1 = Some(Command::Dash(power));
        }
    }
    let opponent_close = opponents.iter().any(|o| o.body.pos.dist(p.body.pos) < 3.0);
    if opponent_close && dash1.is_some() {
        return dash1;
    }
    let des = side.field_dir(0.0);
    let safe = 0.8 * KICKABLE_AREA;
    let turn = turn_body_to(p, me1 + Vec2::polar(1.0, des));
    // The body direction after a turn toward `des` at speed `speed` (noiseless).
    let turned = |angle: f64, speed: f64| {
        let m = (normalize_deg(des - angle) * (1.0 + INERTIA_MOMENT * speed))
            .clamp(-MAX_MOMENT, MAX_MOMENT);
        normalize_deg(angle + m / (1.0 + INERTIA_MOMENT * speed))
    };
    let aligned = |angle: f64| libm::fabs(normalize_deg(des - angle)) < 25.0;
    let mut turn_ok = None;
    let body1 = turned(p.angle, p.body.vel.norm());
    if me1.dist(b1) < safe {
        turn_ok = Some(turn);
        if aligned(body1) {
            return turn_ok;
        }
    }
    let v1 = p.body.vel * PLAYER_DECAY;
    if (me1 + v1).dist(b2) < safe {
        turn_ok = Some(turn);
        if aligned(turned(body1, v1.norm())) {
            return turn_ok;
        }
    }
    if !aligned(p.angle) {
        let power = dash_power_for(p, p.body.pos, 1);
        if after_dash(p, power).dist(b2) < safe {
            return Some(Command::Dash(power));
        }
    }
    turn_ok.or(dash1)
}

/// The index of the player of `set` with the fewest interception cycles (ties: lowest
/// index), with its cycles.
pub fn fastest_to_ball(set: &[Player], ball: &Body) -> (usize, u32) {
    let (i, c, _) = fastest_on(set, &BallPath::new(ball));
    (i, c)
}

/// [`fastest_to_ball`] on a precomputed roll-out, with the fastest player's interception
/// point (that of [`intercept_point`]; the ball after 30 cycles for an empty `set`).
fn fastest_on(set: &[Player], path: &BallPath) -> (usize, u32, Vec2) {
    let mut best = (0, u32::MAX, path.at(INTERCEPT_HORIZON));
    for (i, p) in set.iter().enumerate() {
        // Only a player strictly faster than the best so far changes the answer, so its
        // scan stops before the best's cycle (the first player scans the whole horizon).
        let last = best.1.saturating_sub(1).min(INTERCEPT_HORIZON);
        if last == 0 {
            break;
        }
        if let Some(c) = Runner::new(p).first_reach(path, last) {
            best = (i, c, path.at(c));
        } else if best.1 == u32::MAX {
            best = (i, INTERCEPT_HORIZON + 1, path.at(INTERCEPT_HORIZON));
        }
    }
    best
}

/// `kickBallCloseToBody(ang, ratio)`: kick the ball to the point at
/// `0.385 + 0.7·ratio` m from the next position, `ang` degrees off the body direction;
/// stop the ball first when the kick cannot reach it and it moves faster than 0.1 m/cycle.
pub fn kick_close_to_body(p: &Player, ball: &Body, ang: f64, ratio: f64) -> Command {
    let rate = kick_power_rate(p, ball.pos);
    if rate <= 0.0 {
        return Command::None;
    }
    let dist = PLAYER_SIZE + BALL_SIZE + KICKABLE_MARGIN * ratio;
    let target = next_pos(p) + Vec2::polar(dist, p.angle + ang);
    let need = target - ball.pos - ball.vel;
    let power = need.norm() / rate;
    if power > MAX_POWER && ball.vel.norm() > 0.1 {
        return freeze_ball(p, ball);
    }
    Command::Kick(power.min(MAX_POWER), need.dir() - p.angle)
}

/// `freezeBall`: the kick that cancels the ball's velocity (as far as 100 power allows),
/// kept when the ball it leaves (predicted as the framework does, with the power and
/// direction truncated to whole numbers) lies within 0.8 × 1.085 m of `p` next cycle;
/// otherwise the kick toward the point `min(0.7 × 1.085, d − 0.1)` m from `p`'s next
/// position on the line to the ball (`d` that distance, m), which keeps the ball close
/// while `p` moves ([`accelerate_ball_to`]).
pub fn freeze_ball(p: &Player, ball: &Body) -> Command {
    let rate = kick_power_rate(p, ball.pos);
    if rate <= 0.0 {
        return Command::None;
    }
    let power = (ball.vel.norm() / rate).min(MAX_POWER);
    let dir = normalize_deg(ball.vel.dir() + 180.0 - p.angle);
    let mut vel = ball.vel
        + Vec2::polar(
            rate * libm::trunc(power),
            normalize_deg(libm::trunc(dir) + p.angle),
        );
    if vel.norm() > BALL_SPEED_MAX {
        vel = vel.with_norm(BALL_SPEED_MAX);
    }
    let me = next_pos(p);
    if (ball.pos + vel).dist(me) < 0.8 * KICKABLE_AREA {
        return Command::Kick(power, dir);
    }
    let to = ball.pos - me;
    let keep = me + Vec2::polar((0.7 * KICKABLE_AREA).min(to.norm() - 0.1), to.dir());
    accelerate_ball_to(p, ball, keep - ball.pos)
}

/// `accelerateBallToVelocity`: the kick that gives the ball the velocity `vel_des`
/// (m/cycle) when the acceleration needed is below 2.7 m/cycle² and at most 100 power;
/// otherwise a full-power kick whose direction is corrected for the ball's velocity
/// across `vel_des`, so that the ball leaves along `vel_des`, slower.
pub fn accelerate_ball_to(p: &Player, ball: &Body, vel_des: Vec2) -> Command {
    let rate = kick_power_rate(p, ball.pos);
    if rate <= 0.0 {
        return Command::None;
    }
    let need = vel_des - ball.vel;
    if need.norm() < BALL_ACCEL_MAX {
        let power = need.norm() / rate;
        if power <= MAX_POWER {
            return Command::Kick(power, normalize_deg(need.dir() - p.angle));
        }
    }
    let dir = full_power_dir(rate, ball.vel, vel_des);
    Command::Kick(MAX_POWER, normalize_deg(dir - p.angle))
}

/// The field direction, degrees, of a full-power kick (`rate × 100` m/cycle) that sends a
/// ball moving at `ball_vel` along `vel_des`: `vel_des`'s direction less the asin of the
/// ball's speed across it over the kick's (clamped to ±90°, as `asinDeg`).
fn full_power_dir(rate: f64, ball_vel: Vec2, vel_des: Vec2) -> f64 {
    let dir = vel_des.dir();
    let u = Vec2::polar(1.0, dir);
    let across = u.x * ball_vel.y - u.y * ball_vel.x;
    let ratio = (across / (rate * MAX_POWER)).clamp(-1.0, 1.0);
    dir - libm::asin(ratio).to_degrees()
}

/// `holdBall(dist_ratio)` for a keeper ([`hold_ball_on`] on the left side).
pub fn hold_ball(p: &Player, ball: &Body, opponents: &[Player], dist_ratio: f64) -> Command {
    hold_ball_on(p, ball, opponents, dist_ratio, Side::Left)
}

/// `holdBall(dist_ratio)` for `p` of `side`: keep the ball 45° off the line from the
/// opponent closest to the ball when that opponent is within 5 m of the ball, on the side
/// away from its body direction, else straight ahead ([`kick_close_to_body`]). When the
/// ball already lies within 0.3 m of the point `dist_ratio` m from `p` in that direction
/// (the framework takes the body-relative angle as a direction of its own frame), and a
/// turn toward the opponents' goal, (52.5, 0) in the side's frame, leaves it within
/// 0.85 × 1.085 m next cycle, that turn instead.
pub fn hold_ball_on(
    p: &Player,
    ball: &Body,
    opponents: &[Player],
    dist_ratio: f64,
    side: Side,
) -> Command {
    let me = p.body.pos;
    let near = opponents
        .iter()
        .map(|o| (o, o.body.pos.dist(ball.pos)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    let mut ang = 0.0;
    if let Some((opp, d)) = near
        && d < 5.0
    {
        let away = (me - opp.body.pos).dir();
        let heading = normalize_deg(opp.angle - away);
        let sign = if heading > 0.0 { -1.0 } else { 1.0 };
        ang = normalize_deg(away + sign * 45.0 - p.angle);
    }
    if ball
        .pos
        .dist(me + Vec2::polar(dist_ratio, side.field_dir(ang)))
        < 0.3
    {
        let goal = Vec2::new(side.own_x(Vec2::new(52.5, 0.0)), 0.0);
        if predict_ball(ball, 1).dist(next_pos(p)) < 0.85 * KICKABLE_AREA {
            return turn_body_to(p, goal);
        }
    }
    kick_close_to_body(p, ball, ang, dist_ratio)
}

/// The initial speed, m/cycle, for the ball to travel `d` m and arrive at `end` m/cycle
/// (`getKickSpeedToTravel`): `end · r^round(n)` with `r = 1/0.94` and
/// `n = log(d(r−1)/end + 1) / log r`.
pub fn kick_speed_to_travel(d: f64, end: f64) -> f64 {
    let r = 1.0 / BALL_DECAY;
    let n = libm::log(d * (r - 1.0) / end + 1.0) / libm::log(r);
    end * libm::pow(r, libm::round(n))
}

/// `directPass` / `kickTo(target, 1.2)`: the ball's desired velocity is
/// [`kick_speed_to_travel`] toward `target`, shortened (or lengthened) by the player and
/// ball radii when kicking it so would send it through the kicker's body next cycle.
/// When that speed exceeds the ball's 3 m/cycle, a full-power kick along it
/// ([`accelerate_ball_to`]) if the ball would leave faster than 0.85 × 2.7 m/cycle, else
/// [`freeze_ball`] when the ball lies well for a kick (power rate above 0.85 × 0.027),
/// else a repositioning kick; otherwise [`accelerate_ball_to`] when the power needed is at
/// most 105 (130 with an opponent within 2 m of the ball), else a repositioning kick
/// ([`kick_close_to_body`] at 0°, ratio 0.16; the pass goes on next cycle).
pub fn pass_to(p: &Player, ball: &Body, target: Vec2, opponents: &[Player]) -> Command {
    let rate = kick_power_rate(p, ball.pos);
    if rate <= 0.0 {
        return Command::None;
    }
    let to = target - ball.pos;
    let mut vel_des = Vec2::polar(kick_speed_to_travel(to.norm(), PASS_END_SPEED), to.dir());
    let body = PLAYER_SIZE + BALL_SIZE;
    if next_pos(p).dist(ball.pos + vel_des) < body {
        // Stop short of the body's projection on the ball's line, or pass beyond it.
        let along = libm::fabs((p.body.pos - ball.pos).dot(vel_des.with_norm(1.0)));
        let len = if vel_des.norm() < along {
            along - body
        } else {
            along + body
        };
        vel_des = Vec2::polar(len, vel_des.dir());
    }
    let opponent_near_ball = opponents.iter().any(|o| o.body.pos.dist(ball.pos) < 2.0);
    if vel_des.norm() > BALL_SPEED_MAX {
        let dir = full_power_dir(rate, ball.vel, vel_des);
        let leaves = (ball.vel + Vec2::polar(rate * MAX_POWER, dir)).norm();
        if leaves > 0.85 * BALL_ACCEL_MAX {
            return accelerate_ball_to(p, ball, vel_des);
        }
        if rate > 0.85 * KICK_POWER_RATE {
            return freeze_ball(p, ball);
        }
        return kick_close_to_body(p, ball, 0.0, 0.16);
    }
    let power = (vel_des - ball.vel).norm() / rate;
    if power <= 1.05 * MAX_POWER || (opponent_near_ball && power <= 1.30 * MAX_POWER) {
        return accelerate_ball_to(p, ball, vel_des);
    }
    kick_close_to_body(p, ball, 0.0, 0.16)
}

/// Whether `q` lies in the cone from `from` to `to` (ratio [`CONE_RATIO`]): its
/// projection falls between the ends, closer to `from` than `to` is, and its distance to
/// the segment is below 0.3 × the distance of the projection from `from`.
pub fn in_cone(from: Vec2, to: Vec2, q: Vec2) -> bool {
    Cone::new(from, to).is_some_and(|c| c.contains(Seen::new(from, q)))
}

/// A point as seen from a cone's apex: its offset `q − from` and that offset's length
/// (`q.dist(from)`), computed once per point when many cones share the apex.
#[derive(Debug, Clone, Copy)]
struct Seen {
    rel: Vec2,
    dist: f64,
}

impl Seen {
    fn new(from: Vec2, q: Vec2) -> Self {
        let rel = q - from;
        Self {
            rel,
            dist: rel.norm(),
        }
    }
}

/// The part of [`in_cone`] that depends only on the cone: its axis length and unit axis,
/// so that testing several players against one cone costs no square root or division.
#[derive(Debug, Clone, Copy)]
struct Cone {
    len: f64,
    u: Vec2,
}

impl Cone {
    /// `None` for a cone of length 0 (which contains nothing).
    fn new(from: Vec2, to: Vec2) -> Option<Self> {
        let axis = to - from;
        let len = axis.norm();
        if len <= 0.0 {
            return None;
        }
        Some(Self {
            len,
            u: axis * (1.0 / len),
        })
    }

    /// [`in_cone`] for a point seen from the cone's apex, with the same operations.
    fn contains(&self, q: Seen) -> bool {
        // The distance test first: it needs no product (the three tests are pure, so
        // their order changes nothing but the work).
        if q.dist >= self.len {
            return false;
        }
        let along = q.rel.dot(self.u);
        if along <= 0.0 || along >= self.len {
            return false;
        }
        let perp = libm::fabs(q.rel.x * self.u.y - q.rel.y * self.u.x);
        perp < CONE_RATIO * along
    }
}

/// The 25 GetOpen candidate points: a 5 × 5 grid over the region with a 15 % border
/// (15, 32.5, 50, 67.5 and 85 % of each side), m.
pub fn get_open_grid(half: Vec2) -> [Vec2; 25] {
    let f = [-0.7, -0.35, 0.0, 0.35, 0.7];
    let mut out = [Vec2::default(); 25];
    for (i, o) in out.iter_mut().enumerate() {
        *o = Vec2::new(f[i % 5] * half.x, f[i / 5] * half.y);
    }
    out
}

/// Relative bound on how far [`OpenField`]'s estimate of a congestion (the sum over every
/// player, less one term) may lie from the sum over the others added in order: both err by
/// at most 11 roundings of the sum of every term, below 2.5e-15 of it.
const CONGESTION_TOLERANCE: f64 = 1e-12;

/// The GetOpen grid scored once per cycle for every keeper that gets open: which of the
/// 25 points have a pass lane from the receiving point free of takers (the same for every
/// keeper), and each player's `1/dist` to each free point, from which a keeper's
/// congestion is summed over the others in the order keepers then takers.
#[derive(Debug, Clone)]
pub struct OpenField {
    /// [`get_open_grid`] of `grid_half`, kept while the region stays the same.
    grid: [Vec2; 25],
    grid_half: Vec2,
    /// The free points in grid order; the first `count` are used.
    free: [Vec2; 25],
    count: usize,
    /// `inverse[o][c]`: player `o`'s `1/dist` to free point `c`, 0 on the point.
    inverse: [[f64; 25]; MAX_KEEPERS + MAX_TAKERS],
    /// `Σ_o inverse[o][c]` over every player, in any order (only an estimate is needed).
    total: [f64; 25],
    players: usize,
}

impl OpenField {
    /// Scores the grid of `view` for passes received at `from`.
    pub fn new(view: &View<'_>, from: Vec2) -> Self {
        let mut field = Self::empty();
        field.score(view, from);
        field
    }

    /// A field with no free point, to be scored with [`OpenField::score`].
    pub const fn empty() -> Self {
        Self {
            grid: [Vec2::new(0.0, 0.0); 25],
            grid_half: Vec2::new(f64::NAN, f64::NAN),
            free: [Vec2::new(0.0, 0.0); 25],
            count: 0,
            inverse: [[0.0; 25]; MAX_KEEPERS + MAX_TAKERS],
            total: [0.0; 25],
            players: 0,
        }
    }

    /// Scores the grid of `view` for passes received at `from` in place: only the entries
    /// of the free points and the players present are written, and only those are read
    /// (so a field kept from cycle to cycle is neither cleared nor copied).
    pub fn score(&mut self, view: &View<'_>, from: Vec2) {
        if self.grid_half != view.half {
            self.grid = get_open_grid(view.half);
            self.grid_half = view.half;
        }
        // Every lane starts at `from`: each taker's offset from it is computed once, each
        // lane's axis once, instead of both for every (point, taker) pair.
        let mut seen = [Seen {
            rel: Vec2::default(),
            dist: 0.0,
        }; MAX_TAKERS];
        for (s, t) in seen.iter_mut().zip(view.takers) {
            *s = Seen::new(from, t.body.pos);
        }
        let seen = &seen[..view.takers.len().min(MAX_TAKERS)];
        let mut count = 0;
        for &point in &self.grid {
            if !lane_blocked(from, point, seen) {
                self.free[count] = point;
                count += 1;
            }
        }
        self.count = count;
        self.players = (view.keepers.len() + view.takers.len()).min(MAX_KEEPERS + MAX_TAKERS);
        let (free, total) = (&self.free[..count], &mut self.total[..count]);
        total.fill(0.0);
        for (row, o) in self
            .inverse
            .iter_mut()
            .zip(view.keepers.iter().chain(view.takers))
        {
            for ((inv, t), &point) in row.iter_mut().zip(total.iter_mut()).zip(free) {
                let d = o.body.pos.dist(point);
                // A player standing exactly on a point adds nothing, as in the framework.
                *inv = if d > 0.0 { 1.0 / d } else { 0.0 };
                *t += *inv;
            }
        }
    }

    /// The free point with the least congestion `Σ 1/dist` over every player but keeper
    /// `me` (ties: the first in grid order); the region's centre when no point is free.
    pub fn best_for(&self, me: usize) -> Vec2 {
        // The congestions are the sums over the others in player order (the framework's
        // numbers). Each is first estimated as the total less `me`'s term, within
        // `CONGESTION_TOLERANCE` of it; only the points whose estimate could be the least
        // are summed in order, which gives the same minimum and the same first point at
        // it. A non-finite estimate compares false and is always summed.
        const NOBODY: [f64; 25] = [0.0; 25];
        let count = self.count.min(25);
        let players = self.players.min(MAX_KEEPERS + MAX_TAKERS);
        // `t − 0.0` is `t`: a `me` who is no player subtracts nothing.
        let mine = if me < players {
            &self.inverse[me]
        } else {
            &NOBODY
        };
        // One pass: a point whose lower bound exceeds the least upper bound so far cannot
        // be the least (the final least upper bound is no larger); the others are kept,
        // in grid order, and summed exactly at the end.
        let mut least = f64::INFINITY;
        let mut kept = [(0usize, 0.0f64); 25];
        let mut n = 0;
        for (c, (&t, &m)) in self.total[..count].iter().zip(&mine[..count]).enumerate() {
            let (e, tol) = (t - m, CONGESTION_TOLERANCE * t);
            if e + tol < least {
                least = e + tol;
            }
            let low = e - tol;
            // (`least` is never NaN; a NaN bound is kept.)
            if low <= least || low.is_nan() {
                kept[n] = (c, low);
                n += 1;
            }
        }
        let mut best = (f64::INFINITY, Vec2::default());
        for &(c, low) in &kept[..n] {
            if low > least {
                continue;
            }
            let mut congestion = 0.0;
            for (o, row) in self.inverse[..players].iter().enumerate() {
                if o != me {
                    congestion += row[c];
                }
            }
            if congestion < best.0 {
                best = (congestion, self.free[c]);
            }
        }
        best.1
    }
}

/// Whether a taker seen from `from` blocks the lane to `point` ([`in_cone`] for each):
/// no taker can when every taker is at least as far from `from` as the point, which
/// spares the lane's unit axis (a division).
fn lane_blocked(from: Vec2, point: Vec2, seen: &[Seen]) -> bool {
    let axis = point - from;
    let len = axis.norm();
    if len <= 0.0 || !seen.iter().any(|q| q.dist < len) {
        return false;
    }
    let cone = Cone {
        len,
        u: axis * (1.0 / len),
    };
    seen.iter().any(|&q| cone.contains(q))
}

/// `getOpenForPassFromInRectangle`: the grid point with the least congestion
/// `Σ 1/dist(player, point)` over every other player, among the points whose pass lane
/// from `from` holds no taker; the region's centre when none is free.
pub fn get_open_point(view: &View<'_>, me: usize, from: Vec2) -> Vec2 {
    OpenField::new(view, from).best_for(me)
}

/// Where the keepers that get open expect the pass from: the ball's position when the
/// keeper fastest to it, `fastest_cycles` away, gets there (the scan's horizon at most).
pub fn pass_origin(ball: &Body, fastest_cycles: u32) -> Vec2 {
    predict_ball(ball, fastest_cycles.min(INTERCEPT_HORIZON))
}

/// GetOpen for keeper `me`: stand at its least-congested free point of `field` (scored
/// for passes from [`pass_origin`]); within 1.5 m of it, face the ball.
pub fn get_open(view: &View<'_>, me: usize, field: &OpenField) -> Command {
    let p = &view.keepers[me];
    let point = field.best_for(me);
    if p.body.pos.dist(point) < 1.5 {
        turn_body_to(p, view.ball.pos)
    } else {
        move_to(p, point, GET_OPEN_TURN_DEG)
    }
}

/// What the players' skills read in one cycle, computed once for all of them: the ball's
/// roll-out and every player's distance to the ball (the same numbers each skill would
/// compute for itself; [`taker`] alone needs the takers' distances once per taker).
#[derive(Debug, Clone)]
pub struct Scene {
    path: BallPath,
    keeper_ball: [f64; MAX_KEEPERS],
    taker_ball: [f64; MAX_TAKERS],
    keepers: usize,
    takers: usize,
}

impl Scene {
    /// The scene of `view`.
    pub fn new(view: &View<'_>) -> Self {
        let ball = view.ball.pos;
        let mut keeper_ball = [0.0; MAX_KEEPERS];
        for (d, p) in keeper_ball.iter_mut().zip(view.keepers) {
            *d = p.body.pos.dist(ball);
        }
        let mut taker_ball = [0.0; MAX_TAKERS];
        for (d, p) in taker_ball.iter_mut().zip(view.takers) {
            *d = p.body.pos.dist(ball);
        }
        Self {
            path: BallPath::new(view.ball),
            keeper_ball,
            taker_ball,
            keepers: view.keepers.len().min(MAX_KEEPERS),
            takers: view.takers.len().min(MAX_TAKERS),
        }
    }

    /// The ball's roll-out.
    pub fn path(&self) -> &BallPath {
        &self.path
    }

    /// [`fastest_to_ball`] of the keepers, with the fastest keeper's interception point.
    pub fn fastest_keeper(&self, view: &View<'_>) -> (usize, u32, Vec2) {
        fastest_on(view.keepers, &self.path)
    }

    /// [`intercept`] for keeper `me` against the takers, given its interception cycle and
    /// point (from [`Scene::fastest_keeper`]).
    pub fn keeper_intercept(
        &self,
        view: &View<'_>,
        me: usize,
        cycles: u32,
        point: Vec2,
    ) -> Command {
        let controlled = self.taker_ball[..self.takers]
            .iter()
            .any(|&d| d < KICKABLE_AREA);
        intercept_with(
            &view.keepers[me],
            view.ball,
            [self.path.at(1), self.path.at(2)],
            view.takers,
            controlled,
            Side::Left,
            || (cycles, point),
        )
    }

    /// [`taker`] for taker `me`; `mark` holds the marking of rule 2 once a taker has
    /// needed it (the same for every marking taker of the cycle; pass `None` at first).
    pub fn taker(
        &self,
        view: &View<'_>,
        me: usize,
        fastest_keeper: usize,
        mark: &mut Option<Mark>,
    ) -> Command {
        let p = &view.takers[me];
        let ball = view.ball;
        let takers = &self.taker_ball[..self.takers];
        let keepers = &self.keeper_ball[..self.keepers];
        let d_me = takers[me];
        let closer = |i: usize| {
            let d = takers[i];
            d < d_me || (d == d_me && i < me)
        };
        let rank = (0..takers.len()).filter(|&i| i != me && closer(i)).count();
        if d_me < KICKABLE_AREA && rank == 0 {
            return hold_ball_on(p, ball, view.keepers, 0.3, Side::Right);
        }
        if takers.len() > 2 && rank >= 2 {
            let mark = *mark.get_or_insert_with(|| Mark::new(view, fastest_keeper));
            return mark.command(p, ball.pos);
        }
        let closest_player_is_taker = takers
            .iter()
            .enumerate()
            .any(|(i, &d)| i != me && d < KICKABLE_AREA && keepers.iter().all(|&k| k > d));
        if closest_player_is_taker {
            return turn_body_to(p, ball.pos);
        }
        let controlled = keepers.iter().any(|&d| d < KICKABLE_AREA);
        intercept_with(
            p,
            ball,
            [self.path.at(1), self.path.at(2)],
            view.keepers,
            controlled,
            Side::Right,
            || intercept_point_on(p, &self.path),
        )
    }
}

/// The marking of [`taker`]'s rule 2 (`markMostOpenOpponent` with `mark(o, 4.0,
/// MARK_BALL)`): the most open keeper and the point 4 m from it toward the ball.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mark {
    /// Position of the marked keeper, m.
    pub keeper: Vec2,
    /// Where the marking taker stands, m.
    pub point: Vec2,
}

impl Mark {
    /// The most open keeper is the one with the fewest takers in the cone from `with_ball`
    /// (the keeper fastest to the ball) to it. The framework scans its opponents from the
    /// highest number down and keeps the first with the fewest (a strict `<`), so ties go
    /// to the highest index; the keeper `with_ball` takes part with its zero-length cone,
    /// which holds no taker, so it is marked whenever no keeper of a higher index has a free
    /// lane. The framework moves the keeper's position 1 m toward its own goal first
    /// (`getMarkingPosition`: `x − 1` in the taker's frame); the takers play on the right,
    /// whose frame is the field's turned by 180°, so that is `x + 1` here.
    pub fn new(view: &View<'_>, with_ball: usize) -> Self {
        let from = view.keepers[with_ball].body.pos;
        let mut seen = [Seen {
            rel: Vec2::default(),
            dist: 0.0,
        }; MAX_TAKERS];
        for (s, t) in seen.iter_mut().zip(view.takers) {
            *s = Seen::new(from, t.body.pos);
        }
        let seen = &seen[..view.takers.len().min(MAX_TAKERS)];
        let mut best = (usize::MAX, with_ball);
        for (k, keeper) in view.keepers.iter().enumerate().rev() {
            let n = Cone::new(from, keeper.body.pos)
                .map_or(0, |c| seen.iter().filter(|&&q| c.contains(q)).count());
            if n < best.0 {
                best = (n, k);
            }
        }
        let keeper = view.keepers[best.1].body.pos;
        let base = keeper + Vec2::new(1.0, 0.0);
        Self {
            keeper,
            point: base + Vec2::polar(4.0, (view.ball.pos - base).dir()),
        }
    }

    /// `mark` for taker `p` with the ball at `ball`: within 2 m of the point, turn to 80°
    /// off the direction of the marked keeper, on the side of the ball (so that keeper and
    /// ball stay in view); farther, move to the point (turning beyond 25°).
    pub fn command(&self, p: &Player, ball: Vec2) -> Command {
        let me = p.body.pos;
        if me.dist(self.point) >= 2.0 {
            return move_to(p, self.point, 25.0);
        }
        let to_keeper = (self.keeper - me).dir();
        let to_ball = (ball - me).dir();
        let side = if angle_in_interval(to_ball, to_keeper, normalize_deg(to_keeper + 180.0)) {
            80.0
        } else {
            -80.0
        };
        turn_body_to(p, me + Vec2::polar(1.0, normalize_deg(to_keeper + side)))
    }
}

/// `isAngInInterval`: whether `ang` lies strictly inside the arc going counter-clockwise
/// from `min` to `max` (all in degrees, in (−180, 180]).
fn angle_in_interval(ang: f64, min: f64, max: f64) -> bool {
    let full = |a: f64| if a < 0.0 { a + 360.0 } else { a };
    let (ang, min, max) = (full(ang), full(min), full(max));
    if min < max {
        min < ang && ang < max
    } else {
        !(max < ang && ang < min)
    }
}

/// The taker behaviour of `KeepawayPlayer::taker()` for taker `me`, given the keeper
/// fastest to the ball ([`fastest_to_ball`] of the keepers, computed once per cycle).
///
/// 1. ball kickable and `me` the taker closest to the ball: hold it (ratio 0.3);
/// 2. with more than two takers, a taker not among the two closest to the ball marks the
///    most open keeper ([`Mark`]): to 4 m from it toward the ball, turned 80° off the
///    keeper within 2 m of that point;
/// 3. if another taker is the player closest to the ball and can kick it, face the ball;
/// 4. otherwise intercept.
pub fn taker(view: &View<'_>, me: usize, fastest_keeper: usize) -> Command {
    Scene::new(view).taker(view, me, fastest_keeper, &mut None)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pass_speeds_match_the_framework() {
        for (d, v) in [(5.0, 1.54), (10.0, 1.85), (15.0, 2.09), (25.0, 2.85)] {
            assert!(
                (kick_speed_to_travel(d, PASS_END_SPEED) - v).abs() < 0.01,
                "{d} m"
            );
        }
    }

    #[test]
    fn cone_and_grid() {
        let (a, b) = (Vec2::new(0.0, 0.0), Vec2::new(10.0, 0.0));
        assert!(in_cone(a, b, Vec2::new(5.0, 1.0)));
        assert!(!in_cone(a, b, Vec2::new(5.0, 2.0)));
        assert!(!in_cone(a, b, Vec2::new(-1.0, 0.0)));
        assert!(!in_cone(a, b, Vec2::new(11.0, 0.0)));
        let g = get_open_grid(Vec2::new(10.0, 12.5));
        assert_eq!(g[0], Vec2::new(-7.0, -8.75));
        assert_eq!(g[12], Vec2::new(0.0, 0.0));
        assert_eq!(g[24], Vec2::new(7.0, 8.75));
    }

    #[test]
    fn marking_follows_the_framework_scan() {
        let at = |x, y| {
            let mut p = Player::default();
            p.body.pos = Vec2::new(x, y);
            p
        };
        let keepers = [at(0.0, 0.0), at(10.0, 0.0), at(0.0, 10.0)];
        let ball = Body {
            pos: Vec2::new(-3.0, 0.0),
            ..Body::default()
        };
        let half = Vec2::new(12.5, 12.5);
        // Both lanes from keeper 0 blocked: the keeper with the ball is the most open.
        let takers = [at(5.0, 0.5), at(0.5, 5.0), at(3.0, 3.0)];
        let view = View {
            ball: &ball,
            keepers: &keepers,
            takers: &takers,
            half,
        };
        let mark = Mark::new(&view, 0);
        assert_eq!(mark.keeper, keepers[0].body.pos);
        // 1 m toward the takers' own goal (+x on the field), then 4 m toward the ball.
        assert!(mark.point.dist(Vec2::new(-3.0, 0.0)) < 1e-12, "{mark:?}");
        // Every lane free: ties go to the highest index.
        let takers = [at(-5.0, -5.0), at(-6.0, -5.0), at(-7.0, -5.0)];
        let view = View {
            takers: &takers,
            ..view
        };
        assert_eq!(Mark::new(&view, 0).keeper, keepers[2].body.pos);
        // Near the point, the taker turns 80° off the keeper toward the ball's side.
        let m = Mark {
            keeper: Vec2::new(10.0, 0.0),
            point: Vec2::new(0.0, 0.0),
        };
        let turn = |ball| match m.command(&Player::default(), ball) {
            Command::Turn(a) => a,
            c => panic!("{c:?}"),
        };
        assert!((turn(Vec2::new(5.0, 5.0)) - 80.0).abs() < 1e-9);
        assert!((turn(Vec2::new(5.0, -5.0)) + 80.0).abs() < 1e-9);
    }

    #[test]
    fn intercept_counts_turns_and_dashes() {
        let p = Player::default();
        assert_eq!(cycles_to_reach(&p, Vec2::new(0.9, 0.0)), 0);
        let ahead = cycles_to_reach(&p, Vec2::new(5.0, 0.0));
        let behind = cycles_to_reach(&p, Vec2::new(-5.0, 0.0));
        assert!(ahead >= 4 && behind == ahead + 1, "{ahead} {behind}");
    }

    /// A small deterministic generator for the equivalence tests (uniform in [0, 1)).
    fn unit(state: &mut u64) -> f64 {
        *state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (*state >> 11) as f64 / (1u64 << 53) as f64
    }

    fn random_player(state: &mut u64) -> Player {
        // Mostly the speeds play gives (≤ 0.5 m/cycle), some pushed above the 1.05 cap.
        let top = if unit(state) < 0.1 { 3.0 } else { 0.5 };
        let vel = Vec2::polar(top * unit(state), 360.0 * unit(state) - 180.0);
        let mut p = Player::default();
        p.body.pos = Vec2::new(30.0 * unit(state) - 15.0, 30.0 * unit(state) - 15.0);
        p.body.vel = vel;
        p.angle = 360.0 * unit(state) - 180.0;
        p
    }

    fn reaches(r: &Runner, target: Vec2, limit: u32) -> bool {
        let rel = target - r.pos;
        r.decide(rel, rel.norm() - REACH, limit)
    }

    fn random_ball(state: &mut u64) -> Body {
        Body {
            pos: Vec2::new(30.0 * unit(state) - 15.0, 30.0 * unit(state) - 15.0),
            vel: Vec2::polar(3.0 * unit(state), 360.0 * unit(state) - 180.0),
            ..Body::default()
        }
    }

    #[test]
    fn reach_bounds_agree_with_the_count() {
        let mut state = 7;
        for _ in 0..2_000 {
            let p = random_player(&mut state);
            let r = Runner::new(&p);
            let dir = 360.0 * unit(&mut state) - 180.0;
            // A sweep through every distance band, then targets at random.
            for step in 0..400 {
                let t = p.body.pos + Vec2::polar(0.1 * f64::from(step), dir);
                for limit in 0..=INTERCEPT_HORIZON {
                    assert_eq!(
                        reaches(&r, t, limit),
                        r.count(t, limit) <= limit,
                        "{p:?} {t:?} {limit}"
                    );
                }
            }
            for _ in 0..50 {
                let t = Vec2::new(
                    40.0 * unit(&mut state) - 20.0,
                    40.0 * unit(&mut state) - 20.0,
                );
                let limit = (unit(&mut state) * 31.0) as u32;
                assert_eq!(reaches(&r, t, limit), r.count(t, limit) <= limit);
            }
        }
    }

    #[test]
    fn interception_on_a_path_is_the_direct_scan() {
        let mut state = 11;
        for _ in 0..5_000 {
            let p = random_player(&mut state);
            let ball = random_ball(&mut state);
            let path = BallPath::new(&ball);
            // The reference: the scan with the full count at every cycle.
            let mut direct = (
                INTERCEPT_HORIZON + 1,
                predict_ball(&ball, INTERCEPT_HORIZON),
            );
            for i in 1..=INTERCEPT_HORIZON {
                let b = predict_ball(&ball, i);
                if cycles_to_reach(&p, b) <= i {
                    direct = (i, b);
                    break;
                }
            }
            assert_eq!(intercept_point_on(&p, &path), direct);
            assert_eq!(intercept_point(&p, &ball), direct);
        }
    }

    #[test]
    fn fastest_to_ball_is_the_least_scan() {
        let mut state = 13;
        for n in 0..4_000 {
            let set: [Player; MAX_KEEPERS] = core::array::from_fn(|_| random_player(&mut state));
            let set = &set[..1 + n % MAX_KEEPERS];
            let ball = random_ball(&mut state);
            let mut naive = (0, u32::MAX, Vec2::default());
            for (i, p) in set.iter().enumerate() {
                let (c, point) = intercept_point(p, &ball);
                if c < naive.1 {
                    naive = (i, c, point);
                }
            }
            assert_eq!(fastest_on(set, &BallPath::new(&ball)), naive);
            assert_eq!(fastest_to_ball(set, &ball), (naive.0, naive.1));
        }
    }

    /// GetOpen as first written: every (point, taker) cone tested with `in_cone`, every
    /// free point's congestion summed over the others in player order.
    fn get_open_point_reference(view: &View<'_>, me: usize, from: Vec2) -> Vec2 {
        let mut best = (f64::INFINITY, Vec2::default());
        for point in get_open_grid(view.half) {
            if view.takers.iter().any(|t| in_cone(from, point, t.body.pos)) {
                continue;
            }
            let mut congestion = 0.0;
            for (o, p) in view.keepers.iter().chain(view.takers).enumerate() {
                let d = p.body.pos.dist(point);
                if o != me && d > 0.0 {
                    congestion += 1.0 / d;
                }
            }
            if congestion < best.0 {
                best = (congestion, point);
            }
        }
        best.1
    }

    #[test]
    fn get_open_matches_the_per_point_reference() {
        let mut state = 17;
        let half = Vec2::new(12.5, 12.5);
        let grid = get_open_grid(half);
        for n in 0..20_000 {
            let (k, t) = (2 + n % 5, 1 + n % 5);
            let mut players = [Player::default(); MAX_KEEPERS + MAX_TAKERS];
            for i in 0..k + t {
                let kind = unit(&mut state);
                players[i].body.pos = if kind < 0.1 {
                    // On a grid point (a zero distance).
                    grid[(unit(&mut state) * 25.0) as usize]
                } else if kind < 0.4 && i > 0 {
                    // The mirror image of another player (equal congestions).
                    let q = players[i - 1].body.pos;
                    Vec2::new(-q.x, q.y)
                } else {
                    Vec2::new(
                        26.0 * unit(&mut state) - 13.0,
                        26.0 * unit(&mut state) - 13.0,
                    )
                };
            }
            let (keepers, takers) = players[..k + t].split_at(k);
            let ball = Body::default();
            let view = View {
                ball: &ball,
                keepers,
                takers,
                half,
            };
            let from = if unit(&mut state) < 0.2 {
                Vec2::new(0.0, 0.0)
            } else {
                keepers[0].body.pos
            };
            let field = OpenField::new(&view, from);
            for me in 0..=k {
                assert_eq!(
                    field.best_for(me),
                    get_open_point_reference(&view, me, from),
                    "{n} {me}"
                );
            }
        }
    }
}
