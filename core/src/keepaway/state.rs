//! The keepaway framework's state variables (`keeperStateVars`) and the hand-coded
//! keeper policy, computed from player positions.

use super::physics::Vec2;
use super::{MAX_KEEPERS, MAX_TAKERS};
use crate::error::{Error, check_finite, check_len};

/// Number of state variables for `k` keepers and `t` takers: `4k + 2t − 3`.
///
/// Meaningful for the counts [`check_counts`] accepts; for others the arithmetic
/// saturates (0 for no players) instead of overflowing.
pub const fn state_len(k: usize, t: usize) -> usize {
    k.saturating_mul(4)
        .saturating_add(t.saturating_mul(2))
        .saturating_sub(3)
}

/// The most state variables (6v5: 31).
pub const MAX_STATE: usize = state_len(MAX_KEEPERS, MAX_TAKERS);

/// Whether state variable `i` of a `k`-keeper, `t`-taker task is an angle (degrees);
/// every other variable is a distance (m).
pub fn is_angle(k: usize, t: usize, i: usize) -> bool {
    let n = state_len(k, t);
    let first_angle = n.saturating_sub(k.saturating_sub(1));
    i >= first_angle && i < n
}

/// The angle at `at` between the rays to `a` and to `b`, degrees in [0, 180]; 0 when a
/// ray has length 0.
pub fn angle_at(at: Vec2, a: Vec2, b: Vec2) -> f64 {
    let (u, v) = (a - at, b - at);
    let n = u.norm() * v.norm();
    if n <= 0.0 {
        return 0.0;
    }
    libm::acos((u.dot(v) / n).clamp(-1.0, 1.0)).to_degrees()
}

/// Writes the state variables for keepers and takers already sorted by distance to the
/// ball holder (`keepers[0]` is the holder K1), with the region's centre at (0, 0):
///
/// 1. dist(K1, C); 2. dist(K1, K_i), i = 2..K; 3. dist(K1, T_j); 4. dist(K_i, C);
/// 5. dist(T_j, C); 6. min_j dist(K_i, T_j); 7. min_j ang(K_i, K1, T_j) in degrees.
///
/// # Errors
/// [`Error::InvalidParameter`] for fewer than 2 keepers or 1 taker or more than
/// 6 keepers or 5 takers; [`Error::LengthMismatch`] unless `out` has `4K + 2T − 3` values;
/// [`Error::NonFinite`] for a NaN position.
pub fn state_from_sorted(keepers: &[Vec2], takers: &[Vec2], out: &mut [f64]) -> Result<(), Error> {
    let (k, t) = (keepers.len(), takers.len());
    check_counts(k, t)?;
    check_len("state", state_len(k, t), out.len())?;
    for p in keepers.iter().chain(takers) {
        check_finite("position", &[p.x, p.y])?;
    }
    let c = Vec2::default();
    let k1 = keepers[0];
    let mut i = 0;
    let mut put = |v: f64| {
        out[i] = v;
        i += 1;
    };
    put(k1.dist(c));
    keepers[1..].iter().for_each(|p| put(k1.dist(*p)));
    takers.iter().for_each(|p| put(k1.dist(*p)));
    keepers[1..].iter().for_each(|p| put(p.dist(c)));
    takers.iter().for_each(|p| put(p.dist(c)));
    for p in &keepers[1..] {
        put(takers
            .iter()
            .map(|q| p.dist(*q))
            .fold(f64::INFINITY, f64::min));
    }
    for p in &keepers[1..] {
        put(takers
            .iter()
            .map(|q| angle_at(k1, *p, *q))
            .fold(f64::INFINITY, f64::min));
    }
    Ok(())
}

/// Checks `2 ≤ k ≤ 6` and `1 ≤ t ≤ 5`.
///
/// # Errors
/// [`Error::InvalidParameter`] otherwise.
pub fn check_counts(k: usize, t: usize) -> Result<(), Error> {
    if (2..=MAX_KEEPERS).contains(&k) && (1..=MAX_TAKERS).contains(&t) {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name: "players",
            expected: "2..=6 keepers and 1..=5 takers",
        })
    }
}

/// Sorts `idx` (player indices into `pos`) by distance to `from`, ties by index.
pub(crate) fn sort_by_distance(pos: &[Vec2], from: Vec2, idx: &mut [usize]) {
    idx.sort_unstable_by(|&a, &b| {
        pos[a]
            .dist(from)
            .total_cmp(&pos[b].dist(from))
            .then(a.cmp(&b))
    });
}

/// The hand-coded keeper policy of Stone, Sutton & Kuhlmann (2005) from a state vector
/// of `k` keepers and `t` takers: hold when the nearest taker is farther than 5 m;
/// otherwise the action with the highest score, hold scoring 90 and pass to teammate
/// `i` scoring `4 · min dist(K_i, T) [m] + min ang(K_i, K1, T) [°]` (ties: lower action).
///
/// # Errors
/// As [`check_counts`]; [`Error::LengthMismatch`] for a state of the wrong length.
pub fn hand_coded_action(k: usize, t: usize, state: &[f64]) -> Result<usize, Error> {
    check_counts(k, t)?;
    check_len("state", state_len(k, t), state.len())?;
    let dist_t1 = state[k];
    if dist_t1 > 5.0 {
        return Ok(0);
    }
    let min_dist = 2 * k + 2 * t - 1;
    let min_ang = min_dist + (k - 1);
    let mut best = (90.0, 0);
    for i in 1..k {
        let score = 4.0 * state[min_dist + i - 1] + state[min_ang + i - 1];
        if score > best.0 {
            best = (score, i);
        }
    }
    Ok(best.1)
}
