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
/// one cycle allows.
pub fn move_to(p: &Player, target: Vec2, turn_deg: f64) -> Command {
    let rel = target - next_pos(p);
    let d = rel.norm();
    if d < 0.05 {
        return Command::None;
    }
    let ang = normalize_deg(rel.dir() - p.angle);
    // Near the target a lateral miss below 0.5 m is accepted rather than turning each
    // cycle (with full state every cycle the framework's fixed threshold makes players
    // chasing a jiggling ball turn forever).
    let turn_deg = turn_deg.max(libm::atan2(0.5, d).to_degrees());
    if libm::fabs(ang) > turn_deg {
        return Command::Turn(turn_moment(p, ang));
    }
    let forward = d * libm::cos(ang.to_radians());
    Command::Dash((forward / DASH_POWER_RATE).clamp(MIN_POWER, MAX_POWER))
}

/// Cycles `p` needs to bring `target` within its kickable area (with a safety buffer of
/// a sixth of the kickable margin): the turns needed, then dashes at full power from its
/// current forward speed, each speed capped at 1.05 m/cycle and decayed by 0.4.
pub fn cycles_to_reach(p: &Player, target: Vec2) -> u32 {
    count_cycles_to_reach(p, target, u32::MAX)
}

/// [`cycles_to_reach`], counting no further than `limit + 1`: the interception scan only
/// asks whether the count is at most `limit`, and stopping there saves most of the loop.
fn count_cycles_to_reach(p: &Player, target: Vec2, limit: u32) -> u32 {
    let rel = target - p.body.pos;
    let reach = KICKABLE_AREA - KICKABLE_MARGIN / 6.0;
    let mut left = rel.norm() - reach;
    if left <= 0.0 {
        return 0;
    }
    let mut speed = p.body.vel.norm();
    // Every cycle below shortens `left` by at most the larger of the current and the
    // maximum speed, so a target farther than `limit` such steps is out of reach without
    // the direction (an atan2) or the loops; the margin covers the loops' rounding.
    if limit < u32::MAX && left > f64::from(limit) * speed.max(PLAYER_SPEED_MAX) + 1e-9 {
        return limit.saturating_add(1);
    }
    let ang = libm::fabs(normalize_deg(rel.dir() - p.angle));
    let mut cycles = 0;
    let mut ang_left = if ang > GET_OPEN_TURN_DEG { ang } else { 0.0 };
    while ang_left > 0.0 && cycles < 4 {
        ang_left -= MAX_MOMENT / (1.0 + INERTIA_MOMENT * speed);
        left -= speed;
        speed *= PLAYER_DECAY;
        cycles += 1;
    }
    let mut forward = if ang_left <= 0.0 && cycles == 0 {
        speed
    } else {
        0.0
    };
    while left > 0.0 && cycles < 200 && cycles <= limit {
        forward = (forward + MAX_POWER * DASH_POWER_RATE).min(PLAYER_SPEED_MAX);
        left -= forward;
        forward *= PLAYER_DECAY;
        cycles += 1;
    }
    cycles
}

/// The first cycle `i ≤ 30` at which `p` can reach the ball's predicted position, and that
/// position (the last scanned one when none is reachable: `(31, ball after 30 cycles)`).
pub fn intercept_point(p: &Player, ball: &Body) -> (u32, Vec2) {
    for i in 1..=INTERCEPT_HORIZON {
        let b = predict_ball(ball, i);
        if count_cycles_to_reach(p, b, i) <= i {
            return (i, b);
        }
    }
    (INTERCEPT_HORIZON + 1, predict_ball(ball, INTERCEPT_HORIZON))
}

/// `intercept`: if the ball will be kickable next cycle anyway, turn toward it; if an
/// opponent of `p` controls the ball (it is in one of `opponents`' kickable areas), go
/// to where the ball is, since its free roll-out does not predict a dribbled ball; otherwise
/// move to the interception point.
pub fn intercept(p: &Player, ball: &Body, opponents: &[Player]) -> Command {
    let me = next_pos(p);
    let b1 = predict_ball(ball, 1);
    if me.dist(b1) < KICKABLE_AREA - KICKABLE_MARGIN / 6.0 {
        return turn_body_to(p, b1);
    }
    let controlled = opponents
        .iter()
        .any(|o| o.body.pos.dist(ball.pos) < KICKABLE_AREA);
    if controlled {
        return move_to(p, ball.pos, GET_OPEN_TURN_DEG);
    }
    let (_, target) = intercept_point(p, ball);
    move_to(p, target, GET_OPEN_TURN_DEG)
}

/// The index of the player of `set` with the fewest interception cycles (ties: lowest
/// index), with its cycles.
pub fn fastest_to_ball(set: &[Player], ball: &Body) -> (usize, u32) {
    let mut best = (0, u32::MAX);
    for (i, p) in set.iter().enumerate() {
        let (c, _) = intercept_point(p, ball);
        if c < best.1 {
            best = (i, c);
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

/// `freezeBall`: the kick that cancels the ball's velocity (as far as 100 power allows).
pub fn freeze_ball(p: &Player, ball: &Body) -> Command {
    let rate = kick_power_rate(p, ball.pos);
    if rate <= 0.0 {
        return Command::None;
    }
    let need = ball.vel * -1.0;
    Command::Kick((need.norm() / rate).min(MAX_POWER), need.dir() - p.angle)
}

/// `holdBall(dist_ratio)`: keep the ball on the side away from the nearest opponent
/// (within 5 m, 45° off the line from the opponent, away from its body direction), or in
/// front when no opponent is near; when the ball already rests near that point, turn
/// toward (52.5, 0) as the framework does.
pub fn hold_ball(p: &Player, ball: &Body, opponents: &[Player], dist_ratio: f64) -> Command {
    let me = p.body.pos;
    let near = opponents
        .iter()
        .map(|o| (o, o.body.pos.dist(ball.pos)))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    let mut ang = 0.0;
    if let Some((opp, _)) = near
        && opp.body.pos.dist(me) < 5.0
    {
        let away = (me - opp.body.pos).dir();
        let side = normalize_deg(opp.angle - away);
        let sign = if side > 0.0 { -1.0 } else { 1.0 };
        ang = normalize_deg(away + sign * 45.0 - p.angle);
    }
    let dist = PLAYER_SIZE + BALL_SIZE + KICKABLE_MARGIN * dist_ratio;
    let point = next_pos(p) + Vec2::polar(dist, p.angle + ang);
    let b1 = predict_ball(ball, 1);
    if b1.dist(point) < 0.3 && b1.dist(next_pos(p)) < 0.85 * KICKABLE_AREA {
        let turn = turn_body_to(p, Vec2::new(52.5, 0.0));
        if let Command::Turn(m) = turn
            && libm::fabs(m) > 1.0
        {
            return turn;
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

/// `directPass` / `kickTo(target, 1.2)`: one kick when the needed power is at most 105
/// (130 with an opponent within 2 m), a full-power kick when the ideal speed exceeds the
/// ball's maximum, otherwise a repositioning kick (the multi-kick pass, continued next
/// cycle). Returns the command and whether it sent the ball toward `target`.
pub fn pass_to(p: &Player, ball: &Body, target: Vec2, opponents: &[Player]) -> (Command, bool) {
    let rate = kick_power_rate(p, ball.pos);
    if rate <= 0.0 {
        return (Command::None, false);
    }
    let to = target - ball.pos;
    let speed = kick_speed_to_travel(to.norm(), PASS_END_SPEED);
    let vel_des = Vec2::polar(speed.min(BALL_SPEED_MAX), to.dir());
    let need = vel_des - ball.vel;
    let power = need.norm() / rate;
    // A kick through the kicker's own body would collide: reposition instead.
    let blocked = (ball.pos + vel_des).dist(next_pos(p)) < PLAYER_SIZE + BALL_SIZE;
    if !blocked {
        if speed > BALL_SPEED_MAX {
            if rate * MAX_POWER > 0.85 * BALL_ACCEL_MAX {
                return (Command::Kick(MAX_POWER, need.dir() - p.angle), true);
            }
            if rate > 0.85 * KICK_POWER_RATE {
                return (freeze_ball(p, ball), false);
            }
        } else {
            let pressed = opponents.iter().any(|o| o.body.pos.dist(p.body.pos) < 2.0);
            let limit = if pressed { 1.30 } else { 1.05 } * MAX_POWER;
            if power <= limit {
                return (
                    Command::Kick(power.min(MAX_POWER), need.dir() - p.angle),
                    true,
                );
            }
        }
    }
    (kick_close_to_body(p, ball, 0.0, 0.16), false)
}

/// Whether `q` lies in the cone from `from` to `to` (ratio [`CONE_RATIO`]): its
/// projection falls between the ends, closer to `from` than `to` is, and its distance to
/// the segment is below 0.3 × the distance of the projection from `from`.
pub fn in_cone(from: Vec2, to: Vec2, q: Vec2) -> bool {
    let axis = to - from;
    let len = axis.norm();
    if len <= 0.0 {
        return false;
    }
    let u = axis * (1.0 / len);
    let along = (q - from).dot(u);
    if along <= 0.0 || along >= len || q.dist(from) >= len {
        return false;
    }
    let perp = libm::fabs((q - from).x * u.y - (q - from).y * u.x);
    perp < CONE_RATIO * along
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

/// The GetOpen grid scored once per cycle for every keeper that gets open: which of the
/// 25 points have a pass lane from the receiving point free of takers (the same for every
/// keeper), and each player's `1/dist` to each free point, from which a keeper's
/// congestion is summed over the others in the order keepers then takers.
#[derive(Debug, Clone)]
pub struct OpenField {
    points: [Vec2; 25],
    free: [bool; 25],
    inverse: [[f64; 25]; MAX_KEEPERS + MAX_TAKERS],
    players: usize,
}

impl OpenField {
    /// Scores the grid of `view` for passes received at `from`.
    pub fn new(view: &View<'_>, from: Vec2) -> Self {
        let points = get_open_grid(view.half);
        let mut free = [true; 25];
        for (f, &point) in free.iter_mut().zip(&points) {
            *f = !view.takers.iter().any(|t| in_cone(from, point, t.body.pos));
        }
        let mut inverse = [[0.0; 25]; MAX_KEEPERS + MAX_TAKERS];
        let players = view.keepers.iter().chain(view.takers.iter());
        for (row, o) in inverse.iter_mut().zip(players) {
            for ((inv, &point), _) in row.iter_mut().zip(&points).zip(&free).filter(|p| *p.1) {
                let d = o.body.pos.dist(point);
                // A player standing exactly on a point adds nothing, as in the framework.
                if d > 0.0 {
                    *inv = 1.0 / d;
                }
            }
        }
        Self {
            points,
            free,
            inverse,
            players: (view.keepers.len() + view.takers.len()).min(MAX_KEEPERS + MAX_TAKERS),
        }
    }

    /// The free point with the least congestion `Σ 1/dist` over every player but keeper
    /// `me` (ties: the first in grid order); the region's centre when no point is free.
    pub fn best_for(&self, me: usize) -> Vec2 {
        let mut best = (f64::INFINITY, Vec2::default());
        for (j, &point) in self.points.iter().enumerate() {
            if !self.free[j] {
                continue;
            }
            let mut congestion = 0.0;
            for (o, row) in self.inverse[..self.players].iter().enumerate() {
                if o != me {
                    congestion += row[j];
                }
            }
            if congestion < best.0 {
                best = (congestion, point);
            }
        }
        best.1
    }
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

/// The taker behaviour of `KeepawayPlayer::taker()` for taker `me`, given the keeper
/// fastest to the ball ([`fastest_to_ball`] of the keepers, computed once per cycle).
///
/// 1. ball kickable and `me` the taker closest to the ball: hold it (ratio 0.3);
/// 2. with more than two takers, a taker not among the two closest to the ball marks the
///    most open keeper (fewest takers in the cone from the keeper fastest to the ball):
///    to 4 m from it toward the ball (minus the framework's 1 m in x), facing the ball
///    within 2 m of that point;
/// 3. if another taker is the player closest to the ball and can kick it, face the ball;
/// 4. otherwise intercept.
pub fn taker(view: &View<'_>, me: usize, fastest_keeper: usize) -> Command {
    let p = &view.takers[me];
    let ball = view.ball;
    let d_me = p.body.pos.dist(ball.pos);
    let closer = |i: usize| {
        let d = view.takers[i].body.pos.dist(ball.pos);
        d < d_me || (d == d_me && i < me)
    };
    let rank = (0..view.takers.len())
        .filter(|&i| i != me && closer(i))
        .count();
    if d_me < KICKABLE_AREA && rank == 0 {
        return hold_ball(p, ball, view.keepers, 0.3);
    }
    if view.takers.len() > 2 && rank >= 2 {
        let with_ball = fastest_keeper;
        let from = view.keepers[with_ball].body.pos;
        let mut best = (usize::MAX, with_ball);
        for (k, keeper) in view.keepers.iter().enumerate() {
            if k == with_ball {
                continue;
            }
            let n = view
                .takers
                .iter()
                .filter(|t| in_cone(from, keeper.body.pos, t.body.pos))
                .count();
            if n < best.0 {
                best = (n, k);
            }
        }
        let o = view.keepers[best.1].body.pos;
        let base = o - Vec2::new(1.0, 0.0);
        let mark = base + Vec2::polar(4.0, (ball.pos - base).dir());
        if p.body.pos.dist(mark) < 2.0 {
            return turn_body_to(p, ball.pos);
        }
        return move_to(p, mark, 25.0);
    }
    let closest_player_is_taker = view.takers.iter().enumerate().any(|(i, t)| {
        i != me && {
            let d = t.body.pos.dist(ball.pos);
            d < KICKABLE_AREA && view.keepers.iter().all(|k| k.body.pos.dist(ball.pos) > d)
        }
    });
    if closest_player_is_taker {
        return turn_body_to(p, ball.pos);
    }
    intercept(p, ball, view.keepers)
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
    fn intercept_counts_turns_and_dashes() {
        let p = Player::default();
        assert_eq!(cycles_to_reach(&p, Vec2::new(0.9, 0.0)), 0);
        let ahead = cycles_to_reach(&p, Vec2::new(5.0, 0.0));
        let behind = cycles_to_reach(&p, Vec2::new(-5.0, 0.0));
        assert!(ahead >= 4 && behind == ahead + 1, "{ahead} {behind}");
    }
}
