//! The soccer server's per-cycle physics: vectors, objects, commands, movement with noise
//! and decay, and collisions (rcssserver 13 defaults, single-leg dash).

use crate::rng::uniform_f64;
use rand_core::Rng;

/// A point or vector on the field, in metres (or metres per cycle for a velocity).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Vec2 {
    /// x coordinate, m.
    pub x: f64,
    /// y coordinate, m.
    pub y: f64,
}

impl Vec2 {
    /// The vector `(x, y)`.
    pub const fn new(x: f64, y: f64) -> Self {
        Self { x, y }
    }

    /// The vector of length `r` in direction `deg` (degrees, 0 = +x, 90 = +y).
    pub fn polar(r: f64, deg: f64) -> Self {
        let a = deg.to_radians();
        Self::new(r * libm::cos(a), r * libm::sin(a))
    }

    /// Length, in the vector's unit. The square root of the squared sum (correctly
    /// rounded by IEEE 754, so the same on every platform) rather than `hypot`, which
    /// rescales to avoid overflow at a cost the per-cycle scans feel; field coordinates are
    /// far below the 1e150 m where the squares would overflow.
    pub fn norm(self) -> f64 {
        libm::sqrt(self.x * self.x + self.y * self.y)
    }

    /// Direction in degrees, in (−180, 180]; 0 for the zero vector.
    pub fn dir(self) -> f64 {
        libm::atan2(self.y, self.x).to_degrees()
    }

    /// Distance to `other`.
    pub fn dist(self, other: Self) -> f64 {
        (self - other).norm()
    }

    /// Dot product.
    pub fn dot(self, other: Self) -> f64 {
        self.x * other.x + self.y * other.y
    }

    /// `self` scaled to length `len` (the zero vector stays zero).
    pub fn with_norm(self, len: f64) -> Self {
        let n = self.norm();
        if n > 0.0 { self * (len / n) } else { self }
    }

    /// Whether both coordinates are finite.
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
}

impl core::ops::Add for Vec2 {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y)
    }
}

impl core::ops::Sub for Vec2 {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y)
    }
}

impl core::ops::Mul<f64> for Vec2 {
    type Output = Self;
    fn mul(self, k: f64) -> Self {
        Self::new(self.x * k, self.y * k)
    }
}

impl core::ops::AddAssign for Vec2 {
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

/// An angle in degrees normalised into (−180, 180].
pub fn normalize_deg(a: f64) -> f64 {
    // `fmod(a, 360)` is `a` itself (sign of zero included) when `|a| < 360`, as for almost
    // every angle here (differences of two normalised angles), so only larger or
    // non-finite ones take the call.
    let mut a = if libm::fabs(a) < 360.0 {
        a
    } else {
        libm::fmod(a, 360.0)
    };
    if a > 180.0 {
        a -= 360.0;
    } else if a <= -180.0 {
        a += 360.0;
    }
    a
}

/// Server parameters of rcssserver 13.x (the defaults of `serverparam.cpp` for the
/// single-leg dash model, before the v14 omnidirectional dash). Lengths in m, speeds in
/// m/cycle, accelerations in m/cycle², angles in degrees, powers in server units.
pub mod server {
    /// Radius of the ball, m.
    pub const BALL_SIZE: f64 = 0.085;
    /// Ball velocity decay per cycle.
    pub const BALL_DECAY: f64 = 0.94;
    /// Ball movement noise as a fraction of its speed.
    pub const BALL_RAND: f64 = 0.05;
    /// Maximum ball speed, m/cycle (2.7 before v12).
    pub const BALL_SPEED_MAX: f64 = 3.0;
    /// Maximum ball acceleration, m/cycle².
    pub const BALL_ACCEL_MAX: f64 = 2.7;
    /// Radius of a player, m.
    pub const PLAYER_SIZE: f64 = 0.3;
    /// Player velocity decay per cycle.
    pub const PLAYER_DECAY: f64 = 0.4;
    /// Player movement and turn noise as a fraction.
    pub const PLAYER_RAND: f64 = 0.1;
    /// Maximum player speed, m/cycle (1.2 in v11, 1.0 in v9/v10).
    pub const PLAYER_SPEED_MAX: f64 = 1.05;
    /// Maximum player acceleration, m/cycle².
    pub const PLAYER_ACCEL_MAX: f64 = 1.0;
    /// Acceleration per unit of dash power, m/cycle².
    pub const DASH_POWER_RATE: f64 = 0.006;
    /// Ball acceleration per unit of kick power, m/cycle², before the falloffs.
    pub const KICK_POWER_RATE: f64 = 0.027;
    /// Kickable margin beyond the player's and ball's radii, m.
    pub const KICKABLE_MARGIN: f64 = 0.7;
    /// Kickable area: a player may kick the ball within this distance of its centre, m
    /// (player size + ball size + kickable margin = 1.085).
    pub const KICKABLE_AREA: f64 = PLAYER_SIZE + BALL_SIZE + KICKABLE_MARGIN;
    /// Turn inertia: a turn of moment m turns by m / (1 + inertia · speed).
    pub const INERTIA_MOMENT: f64 = 5.0;
    /// Kick noise factor (0 before v12).
    pub const KICK_RAND: f64 = 0.1;
    /// Largest dash and kick power.
    pub const MAX_POWER: f64 = 100.0;
    /// Smallest dash power (backward dashes).
    pub const MIN_POWER: f64 = -100.0;
    /// Largest turn moment, degrees.
    pub const MAX_MOMENT: f64 = 180.0;
    /// Length of one cycle, seconds.
    pub const CYCLE_SECONDS: f64 = 0.1;
}

use server::*;

/// One moving object: position (m), velocity (m/cycle) and the acceleration (m/cycle²)
/// commanded in the current cycle.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Body {
    /// Position, m.
    pub pos: Vec2,
    /// Velocity after the last cycle's decay, m/cycle.
    pub vel: Vec2,
    /// Acceleration accumulated this cycle, m/cycle².
    pub accel: Vec2,
}

/// A player: a [`Body`] with a body direction in degrees.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Player {
    /// Position, velocity and acceleration.
    pub body: Body,
    /// Body direction, degrees in (−180, 180].
    pub angle: f64,
}

/// One command of a player for one cycle (the server accepts one of dash, turn or kick).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Command {
    /// Do nothing.
    #[default]
    None,
    /// Dash with this power (clipped to [−100, 100]) along the body direction.
    Dash(f64),
    /// Turn by this moment, degrees (clipped to [−180, 180]).
    Turn(f64),
    /// Kick with this power (clipped to [0, 100]) in this direction relative to the
    /// body, degrees.
    Kick(f64, f64),
}

fn symmetric<R: Rng + ?Sized>(rng: &mut R, r: f64) -> f64 {
    (2.0 * uniform_f64(rng) - 1.0) * r
}

/// The kick power rate of `player` for the ball at `ball`: `0.027 · (1 − 0.25·dir_diff/180
/// − 0.25·gap/0.7)`, in m/cycle² per power unit; 0 when the ball is not kickable.
pub fn kick_power_rate(player: &Player, ball: Vec2) -> f64 {
    let rel = ball - player.body.pos;
    let dist = rel.norm();
    if dist > KICKABLE_AREA {
        return 0.0;
    }
    let dir_diff = libm::fabs(normalize_deg(rel.dir() - player.angle));
    let gap = (dist - PLAYER_SIZE - BALL_SIZE).max(0.0);
    KICK_POWER_RATE * (1.0 - 0.25 * dir_diff / 180.0 - 0.25 * gap / KICKABLE_MARGIN)
}

/// Applies one command of `player` (turns change the body direction at once; dashes and
/// kicks add accelerations). Random draws: a turn draws one [`uniform_f64`]; a kick that
/// reaches the ball draws two.
pub fn apply_command<R: Rng + ?Sized>(
    player: &mut Player,
    ball: &mut Body,
    command: Command,
    rng: &mut R,
) {
    match command {
        Command::None => {}
        Command::Dash(p) => {
            let p = if p.is_finite() {
                p.clamp(MIN_POWER, MAX_POWER)
            } else {
                0.0
            };
            player.body.accel += Vec2::polar(p * DASH_POWER_RATE, player.angle);
        }
        Command::Turn(m) => {
            let m = if m.is_finite() {
                m.clamp(-MAX_MOMENT, MAX_MOMENT)
            } else {
                0.0
            };
            let noise = 1.0 + symmetric(rng, PLAYER_RAND);
            let turned = noise * m / (1.0 + INERTIA_MOMENT * player.body.vel.norm());
            player.angle = normalize_deg(player.angle + turned);
        }
        Command::Kick(p, dir) => {
            let rate = kick_power_rate(player, ball.pos);
            if rate <= 0.0 || !p.is_finite() || !dir.is_finite() {
                return;
            }
            let p = p.clamp(0.0, MAX_POWER);
            let rel = ball.pos - player.body.pos;
            let dir_diff = libm::fabs(normalize_deg(rel.dir() - player.angle));
            let gap = (rel.norm() - PLAYER_SIZE - BALL_SIZE).max(0.0);
            let eff = p * rate;
            // rcssserver ≥ 12: polar noise scaled by the kick's position and ball speed.
            let pos_rate = 0.5 + 0.25 * (dir_diff / 180.0 + gap / KICKABLE_MARGIN);
            let speed_rate = 0.5 + 0.5 * ball.vel.norm() / (BALL_SPEED_MAX * BALL_DECAY);
            let max_rand = KICK_RAND * (p / MAX_POWER) * (pos_rate + speed_rate);
            let r = uniform_f64(rng) * max_rand;
            let a = symmetric(rng, 180.0);
            ball.accel += Vec2::polar(eff, player.angle + dir) + Vec2::polar(r, a);
        }
    }
}

/// Moves one object through one cycle: clip the acceleration, add it, clip the speed,
/// add the polar noise `U(0, rand·|v|)` in a uniform direction (two draws), move, decay.
pub fn move_body<R: Rng + ?Sized>(
    b: &mut Body,
    accel_max: f64,
    speed_max: f64,
    rand: f64,
    decay: f64,
    rng: &mut R,
) {
    let a = if b.accel.norm() > accel_max {
        b.accel.with_norm(accel_max)
    } else {
        b.accel
    };
    let mut v = b.vel + a;
    if v.norm() > speed_max {
        v = v.with_norm(speed_max);
    }
    let r = uniform_f64(rng) * rand * v.norm();
    let dir = symmetric(rng, 180.0);
    v += Vec2::polar(r, dir);
    b.pos += v;
    b.vel = v * decay;
    b.accel = Vec2::default();
}

/// Resolves overlaps after movement, as the server's `Stadium::collisions`: for at most 10
/// rounds, every overlapping pair (ball–player closer than 0.385 m, players closer than
/// 0.6 m) is pushed apart symmetrically about its midpoint to the sum of the radii plus
/// 1 mm (corrections of several pairs averaged); afterwards every object that collided has
/// its velocity multiplied by −0.1. Coincident centres separate along +x (the server draws
/// a random direction). `bodies[0]` is the ball; `radii` gives every radius.
pub fn collide(bodies: &mut [Body], radii: &[f64]) {
    const MAX_BODIES: usize = 1 + 6 + 5;
    let n = bodies.len().min(radii.len()).min(MAX_BODIES);
    let mut collided = [false; MAX_BODIES];
    for _ in 0..10 {
        let mut shift = [Vec2::default(); MAX_BODIES];
        let mut count = [0u32; MAX_BODIES];
        let mut any = false;
        for i in 0..n {
            for j in i + 1..n {
                let min = radii[i] + radii[j];
                let d = bodies[j].pos - bodies[i].pos;
                let dist = d.norm();
                if dist >= min {
                    continue;
                }
                any = true;
                let unit = if dist > 0.0 {
                    d * (1.0 / dist)
                } else {
                    Vec2::new(1.0, 0.0)
                };
                let mid = bodies[i].pos + d * 0.5;
                let half = min / 2.0 + 0.0005;
                shift[i] += (mid - unit * half) - bodies[i].pos;
                shift[j] += (mid + unit * half) - bodies[j].pos;
                count[i] += 1;
                count[j] += 1;
            }
        }
        if !any {
            break;
        }
        for i in 0..n {
            if count[i] > 0 {
                bodies[i].pos += shift[i] * (1.0 / f64::from(count[i]));
                collided[i] = true;
            }
        }
    }
    for i in 0..n {
        if collided[i] {
            bodies[i].vel = bodies[i].vel * -0.1;
        }
    }
}

/// Moves the ball (accel ≤ 2.7, speed ≤ 3.0, rand 0.05, decay 0.94).
pub fn move_ball<R: Rng + ?Sized>(b: &mut Body, rng: &mut R) {
    move_body(
        b,
        BALL_ACCEL_MAX,
        BALL_SPEED_MAX,
        BALL_RAND,
        BALL_DECAY,
        rng,
    );
}

/// Moves a player (accel ≤ 1.0, speed ≤ 1.05, rand 0.1, decay 0.4).
pub fn move_player<R: Rng + ?Sized>(b: &mut Body, rng: &mut R) {
    move_body(
        b,
        PLAYER_ACCEL_MAX,
        PLAYER_SPEED_MAX,
        PLAYER_RAND,
        PLAYER_DECAY,
        rng,
    );
}

/// Cycles of free ball movement whose travel factor [`ball_travel`] reads from a table.
const BALL_TRAVEL_CYCLES: usize = 64;

/// `Σ_{j<n} 0.94^j` for `n < 64`, the powers by repeated multiplication in a const
/// evaluation (IEEE arithmetic, the same on every platform).
const BALL_TRAVEL: [f64; BALL_TRAVEL_CYCLES] = {
    let mut table = [0.0; BALL_TRAVEL_CYCLES];
    let mut power = 1.0;
    let mut n = 1;
    while n < BALL_TRAVEL_CYCLES {
        power *= BALL_DECAY;
        table[n] = (1.0 - power) / (1.0 - BALL_DECAY);
        n += 1;
    }
    table
};

/// How far a free ball travels in `n` cycles, in units of its current velocity:
/// `(1 − 0.94^n) / (1 − 0.94)`. The interception scans evaluate it for every cycle of
/// their horizon, so the first 64 values come from a table.
pub fn ball_travel(n: u32) -> f64 {
    match BALL_TRAVEL.get(n as usize) {
        Some(&k) => k,
        None => (1.0 - libm::pow(BALL_DECAY, f64::from(n))) / (1.0 - BALL_DECAY),
    }
}

/// The ball's position after `n` cycles without kicks or noise, m.
pub fn predict_ball(ball: &Body, n: u32) -> Vec2 {
    ball.pos + ball.vel * ball_travel(n)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Xoshiro256PlusPlus;
    use rand_core::SeedableRng;

    #[test]
    fn ball_travel_table_matches_the_closed_form() {
        for n in 0..80u32 {
            let exact = (1.0 - libm::pow(BALL_DECAY, f64::from(n))) / (1.0 - BALL_DECAY);
            assert!(
                (ball_travel(n) - exact).abs() <= 1e-13 * exact.max(1.0),
                "{n}"
            );
        }
        assert_eq!(ball_travel(0), 0.0);
        assert_eq!(ball_travel(1), 1.0);
    }

    #[test]
    fn kick_rate_falls_off_with_direction_and_distance() {
        let p = Player::default();
        let front = kick_power_rate(&p, Vec2::new(PLAYER_SIZE + BALL_SIZE, 0.0));
        assert!((front - KICK_POWER_RATE).abs() < 1e-15);
        let behind = kick_power_rate(&p, Vec2::new(-(PLAYER_SIZE + BALL_SIZE + 0.7), 0.0));
        assert!((behind - KICK_POWER_RATE * 0.5).abs() < 1e-12);
        assert_eq!(kick_power_rate(&p, Vec2::new(1.2, 0.0)), 0.0);
    }

    #[test]
    fn full_dashes_approach_the_speed_limit() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        let mut p = Player::default();
        let mut ball = Body::default();
        for _ in 0..20 {
            apply_command(&mut p, &mut ball, Command::Dash(100.0), &mut rng);
            let before = p.body.vel;
            move_body(
                &mut p.body,
                PLAYER_ACCEL_MAX,
                PLAYER_SPEED_MAX,
                0.0,
                PLAYER_DECAY,
                &mut rng,
            );
            assert!((before + Vec2::new(0.6, 0.0)).norm() >= p.body.vel.norm());
        }
        // Steady state without noise: v = 0.6 / (1 − 0.4) = 1.0 m/cycle before decay.
        assert!((p.body.vel.norm() / PLAYER_DECAY - 1.0).abs() < 1e-6);
    }

    #[test]
    fn collisions_separate_and_bounce() {
        let mut b = [
            Body {
                pos: Vec2::new(0.0, 0.0),
                vel: Vec2::new(1.0, 0.0),
                ..Body::default()
            },
            Body {
                pos: Vec2::new(0.2, 0.0),
                ..Body::default()
            },
        ];
        collide(&mut b, &[BALL_SIZE, PLAYER_SIZE]);
        assert!(b[0].pos.dist(b[1].pos) >= BALL_SIZE + PLAYER_SIZE);
        assert!(
            (b[0].pos.x + b[1].pos.x - 0.2).abs() < 1e-12,
            "about the midpoint"
        );
        assert_eq!(b[0].vel, Vec2::new(-0.1, 0.0));
    }

    #[test]
    fn angles_normalise() {
        assert_eq!(normalize_deg(190.0), -170.0);
        assert_eq!(normalize_deg(-180.0), 180.0);
        assert_eq!(normalize_deg(540.0), 180.0);
        assert!((Vec2::polar(2.0, 90.0).y - 2.0).abs() < 1e-15);
    }
}
