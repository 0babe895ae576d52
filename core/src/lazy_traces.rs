//! Lazy replacing traces: the Sarsa(λ) update of [`crate::traces::ReplacingTraces`] at a
//! cost of O(active tiles) per step instead of O(live traces), and the agent built on it,
//! [`LazySarsaLambda`].
//!
//! # The idea
//! With a constant decay `d = γλ` a replacing trace set to 1 at step `s` is
//! `p_j = 1·d·…·d` (`j` factors) at the update of step `s + 1 + j`, until it falls below the
//! minimum trace after `L` updates (`L` is fixed by `d` and the minimum). The eager learner
//! adds `step_u · p_(u−s−1)` to the weight at every update. Every live trace set at the same
//! step `s` has the same pending sum `T_s = Σ_u step_u · p_(u−s−1)`, and at most `L + 1`
//! set steps are live at a time, so the lazy learner keeps the `L + 1` sums `T_s` in a ring
//! (one vectorisable pass of `L + 1` multiply-adds per step) and, per live trace, the step
//! it was set at. A weight's current value is `w_i + T_(s_i)`, computed in O(1) when it is
//! read; `T_(s_i)` is added to the weight when its trace is replaced or cleared, when it
//! expires after `L` updates, and at the end of the episode. A step therefore costs
//! O(active tiles + L) instead of O(live traces) ≈ O(active tiles · L), with no random
//! memory access for the traces that are merely decaying.
//!
//! Live traces sit in a ring in the order they were set, so the expired ones are always at
//! its head. A trace replaced or cleared early leaves a dead entry behind, dropped when
//! it reaches the head. The ring never holds more than `L · n` entries (`n` tiles are set
//! per step), so `CAP ≥ L · n` guarantees that no trace is ever evicted, which is the
//! regime in which the eager learner never evicts either and the two compute the same
//! function (up to rounding).
//!
//! # Rounding
//! The traces are the eager learner's bit for bit (`p_j` is tabulated by the same repeated
//! multiplication), and so is each term `step_u · p_j`; only the order of the additions
//! differs (`w + (a_1 + a_2 + …)` instead of `((w + a_1) + a_2) + …`), so a weight differs
//! from the eager one by at most about `(L + 1)·ε·Σ_u |step_u|` per trace lifetime
//! (`tests/lazy_equivalence.rs` checks a bound of this form on 2·10^5 steps). The lazy
//! value depends only on the steps since the trace was set, never on an absolute clock, so
//! two weights with the same history stay exactly equal, as in the eager learner: exact
//! ties between actions, which ε-greedy breaks at random, survive.

use crate::error::{Error, check_finite, check_len};
use crate::policy::epsilon_greedy;
use crate::qfunction::LinearQ;
use crate::sarsa::{MAX_ACTIONS, Observation, SarsaConfig};
use rand_core::Rng;

/// The longest trace lifetime, in updates, that [`LazyTraces`] supports (with λ = 0.95,
/// γ = 1 and a minimum trace of 0.01 it is 90).
pub const MAX_TRACE_LIFETIME: usize = 512;

const ABSENT: u32 = u32::MAX;
const SUMS: usize = MAX_TRACE_LIFETIME + 1;

#[derive(Debug, Clone, Copy)]
struct Entry {
    /// The weight, or [`ABSENT`] for a dead entry.
    index: u32,
    /// The slot of its pending sum: `set_at mod (L + 1)`.
    sum: u32,
    /// The step at which the trace was set to 1.
    set_at: u64,
}

const EMPTY: Entry = Entry {
    index: ABSENT,
    sum: 0,
    set_at: 0,
};

/// The number of updates a trace set to 1 takes part in before the eager learner drops
/// it: the first `j ≥ 1` with `1·d·d·…·d` (`j` factors, multiplied in that order) below
/// `min_trace`, or `None` if it exceeds [`MAX_TRACE_LIFETIME`].
pub fn trace_lifetime(decay: f64, min_trace: f64) -> Option<usize> {
    let mut trace = 1.0f64;
    for j in 1..=MAX_TRACE_LIFETIME {
        trace *= decay;
        if trace < min_trace {
            return Some(j);
        }
    }
    None
}

/// Replacing traces with a constant decay whose weight updates are applied lazily.
///
/// # Storage
/// `CAP` ring entries inline (16 bytes each), three tables of `MAX_TRACE_LIFETIME + 1`
/// to `2·(MAX_TRACE_LIFETIME + 1)` floats (16 KiB), and a caller-provided position map `P`
/// of one `u32` per weight.
#[derive(Debug)]
pub struct LazyTraces<P, const CAP: usize> {
    ring: [Entry; CAP],
    head: usize,
    len: usize,
    alive: usize,
    position: P,
    now: u64,
    /// `now mod m`.
    cursor: usize,
    /// `m = L + 1` pending sums.
    m: usize,
    lifetime: u64,
    /// `pow[j] = p_j`, `j ≤ L`.
    pow: [f64; SUMS],
    /// `coef[y] = f((m − 1 − y) mod m)` for `y < 2m − 1`, with `f(0) = 0` and
    /// `f(a) = p_(a−1)`: the coefficients of the `m` sums, read from offset `m − 1 − cursor`.
    coef: [f64; 2 * SUMS],
    /// The pending sums, `sums[s mod m] = T_s`.
    sums: [f64; SUMS],
}

impl<P: AsRef<[u32]> + AsMut<[u32]>, const CAP: usize> LazyTraces<P, CAP> {
    /// Empty traces over `position.len()` weights with decay `decay` per update; `position`
    /// is overwritten. `tiles_per_step` is the most traces set per step.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `decay` is not in `[0, 1)`, `min_trace` not in
    /// `(0, 1]`, the lifetime exceeds [`MAX_TRACE_LIFETIME`], `CAP` is below
    /// `lifetime · tiles_per_step`, or the map has `u32::MAX` entries or more.
    pub fn new(
        decay: f64,
        min_trace: f64,
        tiles_per_step: usize,
        mut position: P,
    ) -> Result<Self, Error> {
        let bad = |name, expected| Err(Error::InvalidParameter { name, expected });
        if !(0.0..1.0).contains(&decay) {
            return bad("lambda · gamma", "in [0, 1) for lazy traces");
        }
        if !(min_trace > 0.0 && min_trace <= 1.0) {
            return bad("min_trace", "0 < min_trace <= 1");
        }
        let Some(lifetime) = trace_lifetime(decay, min_trace) else {
            return bad("trace lifetime", "at most MAX_TRACE_LIFETIME updates");
        };
        if lifetime.saturating_mul(tiles_per_step.max(1)) > CAP {
            return bad("CAP", "at least tiles_per_action · trace lifetime");
        }
        if position.as_ref().len() >= ABSENT as usize {
            return bad("trace storage", "fewer than u32::MAX weights");
        }
        let m = lifetime + 1;
        let mut pow = [0.0; SUMS];
        let mut p = 1.0f64;
        for x in pow[..m].iter_mut() {
            *x = p;
            p *= decay;
        }
        let mut coef = [0.0; 2 * SUMS];
        for (y, c) in coef[..2 * m - 1].iter_mut().enumerate() {
            let age = (m - 1 + m - y % m) % m;
            *c = if age == 0 { 0.0 } else { pow[age - 1] };
        }
        position.as_mut().fill(ABSENT);
        Ok(Self {
            ring: [EMPTY; CAP],
            head: 0,
            len: 0,
            alive: 0,
            position,
            now: 0,
            cursor: 0,
            m,
            lifetime: lifetime as u64,
            pow,
            coef,
            sums: [0.0; SUMS],
        })
    }

    /// The number of updates a trace takes part in.
    pub fn lifetime(&self) -> usize {
        self.lifetime as usize
    }

    /// The number of live traces.
    pub fn live(&self) -> usize {
        self.alive
    }

    /// The trace of weight `index` (0 when it has none or is out of range): the eager
    /// learner's value, bit for bit.
    pub fn get(&self, index: u32) -> f64 {
        match self.position.as_ref().get(index as usize) {
            Some(&slot) if slot != ABSENT => {
                self.pow[(self.now - self.ring[slot as usize].set_at) as usize]
            }
            _ => 0.0,
        }
    }

    /// Weight `index` with its pending update; `index` must be below the table size.
    #[inline]
    pub(crate) fn read(&self, weights: &[f64], index: u32) -> f64 {
        let slot = self.position.as_ref()[index as usize];
        let w = weights[index as usize];
        if slot == ABSENT {
            w
        } else {
            w + self.sums[self.ring[slot as usize].sum as usize]
        }
    }

    /// Applies the pending update of the live entry in `slot` and kills it.
    #[inline]
    fn retire(&mut self, weights: &mut [f64], slot: usize) {
        let e = self.ring[slot];
        weights[e.index as usize] += self.sums[e.sum as usize];
        self.position.as_mut()[e.index as usize] = ABSENT;
        self.ring[slot].index = ABSENT;
        self.alive -= 1;
    }

    /// One update `w_i += step · e_i` for every live trace, then the decay (the lazy
    /// [`crate::traces::ReplacingTraces`]' `update_then_decay` with the constant decay).
    pub(crate) fn update_then_decay(&mut self, weights: &mut [f64], step: f64) {
        let m = self.m;
        self.now += 1;
        self.cursor = if self.cursor + 1 == m {
            0
        } else {
            self.cursor + 1
        };
        let off = m - 1 - self.cursor;
        for (t, c) in self.sums[..m].iter_mut().zip(&self.coef[off..off + m]) {
            *t += step * c;
        }
        // Expired traces (set `lifetime` updates ago) are at the head.
        while self.len > 0 {
            let head = self.ring[self.head];
            if head.set_at + self.lifetime > self.now {
                break;
            }
            if head.index != ABSENT {
                self.retire(weights, self.head);
            }
            self.head = if self.head + 1 == CAP {
                0
            } else {
                self.head + 1
            };
            self.len -= 1;
        }
    }

    /// Drops the trace of `index`, if any, applying its pending update.
    #[inline]
    pub(crate) fn clear(&mut self, weights: &mut [f64], index: u32) {
        let slot = self.position.as_ref()[index as usize];
        if slot != ABSENT {
            self.retire(weights, slot as usize);
        }
    }

    /// Sets the trace of `index` to 1 (replacing), applying its pending update first.
    #[inline]
    pub(crate) fn set(&mut self, weights: &mut [f64], index: u32) {
        self.clear(weights, index);
        if self.len == CAP {
            // Unreachable when CAP ≥ lifetime · tiles per step (checked by `new`); kept so
            // that a misuse degrades to an early expiry rather than a panic.
            let head = self.head;
            if self.ring[head].index != ABSENT {
                self.retire(weights, head);
            }
            self.head = if head + 1 == CAP { 0 } else { head + 1 };
            self.len -= 1;
        }
        let mut slot = self.head + self.len;
        if slot >= CAP {
            slot -= CAP;
        }
        // The sum of this step's traces starts at 0 (its previous user expired at the
        // last update).
        self.sums[self.cursor] = 0.0;
        self.ring[slot] = Entry {
            index,
            sum: self.cursor as u32,
            set_at: self.now,
        };
        self.len += 1;
        self.alive += 1;
        self.position.as_mut()[index as usize] = slot as u32;
    }

    /// Applies every pending update and keeps the traces (their pending sums restart from
    /// zero).
    pub(crate) fn flush(&mut self, weights: &mut [f64]) {
        let mut slot = self.head;
        for _ in 0..self.len {
            let e = self.ring[slot];
            if e.index != ABSENT {
                weights[e.index as usize] += self.sums[e.sum as usize];
            }
            slot = if slot + 1 == CAP { 0 } else { slot + 1 };
        }
        self.sums.fill(0.0);
    }

    /// Applies every pending update and drops every trace.
    pub(crate) fn clear_all(&mut self, weights: &mut [f64]) {
        let mut slot = self.head;
        for _ in 0..self.len {
            if self.ring[slot].index != ABSENT {
                self.retire(weights, slot);
            }
            slot = if slot + 1 == CAP { 0 } else { slot + 1 };
        }
        self.head = 0;
        self.len = 0;
        self.now = 0;
        self.cursor = 0;
        self.sums.fill(0.0);
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Phase {
    Idle,
    Acting { action: usize, q: f64 },
}

/// [`crate::SarsaLambda`] with lazy traces ([`LazyTraces`]): the same learner (replacing
/// traces that also clear the other actions' active tiles, a minimum trace, ε-greedy
/// choice with the same random draws), at O(active tiles) per step.
///
/// Differences from [`crate::SarsaLambda`]:
/// - it needs a constant decay per step: `γλ < 1`, and a duration of 1 per step unless
///   γ = 1 (SMDP steps with γ < 1 take [`crate::SarsaLambda`]);
/// - `CAP` must hold `tiles_per_action · L` entries, `L` the trace lifetime
///   ([`trace_lifetime`]), so no trace is ever evicted;
/// - [`LazySarsaLambda::q_function`] includes every update only between episodes (or
///   after [`LazySarsaLambda::flush`]); [`LazySarsaLambda::q_values`] is always current.
///
/// Its action values agree with the eager learner's up to rounding, so a run can differ
/// from the eager run once a rounding difference flips a near-tie.
#[derive(Debug)]
pub struct LazySarsaLambda<W, P, const CAP: usize> {
    config: SarsaConfig,
    q: LinearQ<W>,
    traces: LazyTraces<P, CAP>,
    epsilon: f64,
    phase: Phase,
    episodes: u64,
}

impl<W, P, const CAP: usize> LazySarsaLambda<W, P, CAP>
where
    W: AsRef<[f64]> + AsMut<[f64]>,
    P: AsRef<[u32]> + AsMut<[u32]>,
{
    /// A new agent with all-zero weights.
    ///
    /// # Errors
    /// As [`crate::SarsaLambda::new`], and the errors of [`LazyTraces::new`].
    pub fn new(config: SarsaConfig, weights: W, positions: P) -> Result<Self, Error> {
        Self::build(config, LinearQ::zeroed(weights)?, positions)
    }

    /// An agent that starts from existing weights.
    ///
    /// # Errors
    /// As [`LazySarsaLambda::new`], and [`Error::NonFinite`] for a NaN or infinite weight.
    pub fn with_weights(config: SarsaConfig, weights: W, positions: P) -> Result<Self, Error> {
        Self::build(config, LinearQ::from_weights(weights)?, positions)
    }

    fn build(config: SarsaConfig, q: LinearQ<W>, positions: P) -> Result<Self, Error> {
        config.validate()?;
        check_len(
            "trace positions",
            q.weights().len(),
            positions.as_ref().len(),
        )?;
        let decay = config.gamma * config.lambda;
        Ok(Self {
            traces: LazyTraces::new(decay, config.min_trace, config.tiles_per_action, positions)?,
            config,
            q,
            epsilon: config.epsilon,
            phase: Phase::Idle,
            episodes: 0,
        })
    }

    /// As [`crate::SarsaLambda::start_episode`].
    ///
    /// # Errors
    /// As [`crate::SarsaLambda::start_episode`].
    pub fn start_episode<R: Rng + ?Sized>(
        &mut self,
        obs: Observation<'_>,
        rng: &mut R,
    ) -> Result<usize, Error> {
        if self.phase != Phase::Idle {
            return Err(Error::EpisodeState {
                expected: "end the running episode before starting another",
            });
        }
        let mut q = [0.0; MAX_ACTIONS];
        let q = self.combined_values(obs, &mut q)?;
        let action = epsilon_greedy(q, self.epsilon, rng);
        let qa = q[action];
        self.traces.clear_all(self.q.weights_mut());
        self.commit(obs, action, qa);
        Ok(action)
    }

    /// As [`crate::SarsaLambda::step`].
    ///
    /// # Errors
    /// As [`crate::SarsaLambda::step`], and [`Error::InvalidParameter`] for a duration
    /// other than 1 when γ < 1.
    pub fn step<R: Rng + ?Sized>(
        &mut self,
        reward: f64,
        duration: u32,
        obs: Observation<'_>,
        rng: &mut R,
    ) -> Result<usize, Error> {
        let (action, delta) = self.bootstrap(reward, duration, obs, rng)?;
        self.learn(delta);
        let start = action * self.config.tiles_per_action;
        let tiles = &obs.features[start..start + self.config.tiles_per_action];
        let q_now = self.value_of(tiles) + obs.q_offset.map_or(0.0, |o| o[action]);
        self.commit(obs, action, q_now);
        Ok(action)
    }

    /// As [`crate::SarsaLambda::end_episode`].
    ///
    /// # Errors
    /// As [`crate::SarsaLambda::end_episode`].
    pub fn end_episode(&mut self, reward: f64) -> Result<(), Error> {
        let q_prev = self.running_q()?;
        check_finite("reward", &[reward])?;
        self.finish(reward - q_prev);
        Ok(())
    }

    /// As [`crate::SarsaLambda::truncate_episode`].
    ///
    /// # Errors
    /// As [`LazySarsaLambda::step`].
    pub fn truncate_episode<R: Rng + ?Sized>(
        &mut self,
        reward: f64,
        duration: u32,
        obs: Observation<'_>,
        rng: &mut R,
    ) -> Result<(), Error> {
        let (_, delta) = self.bootstrap(reward, duration, obs, rng)?;
        self.finish(delta);
        Ok(())
    }

    /// As [`crate::SarsaLambda::abort_episode`]: the updates already made stay (they are
    /// applied to the weights), the traces are dropped.
    pub fn abort_episode(&mut self) {
        self.traces.clear_all(self.q.weights_mut());
        self.phase = Phase::Idle;
    }

    /// Applies every pending update to the weights, so that
    /// [`LazySarsaLambda::q_function`] is current mid-episode. O(live traces); it changes
    /// nothing the agent computes (up to rounding).
    pub fn flush(&mut self) {
        self.traces.flush(self.q.weights_mut());
    }

    /// As [`crate::SarsaLambda::q_values`] (always current).
    ///
    /// # Errors
    /// As [`crate::SarsaLambda::q_values`].
    pub fn q_values(&self, obs: Observation<'_>, out: &mut [f64]) -> Result<(), Error> {
        check_len("q output", self.config.num_actions, out.len())?;
        let mut q = [0.0; MAX_ACTIONS];
        let q = self.combined_values(obs, &mut q)?;
        out.copy_from_slice(q);
        Ok(())
    }

    /// The settings.
    pub fn config(&self) -> &SarsaConfig {
        &self.config
    }

    /// The current exploration rate.
    pub fn epsilon(&self) -> f64 {
        self.epsilon
    }

    /// Episodes ended so far (terminated or truncated).
    pub fn episodes(&self) -> u64 {
        self.episodes
    }

    /// Whether an episode is running.
    pub fn in_episode(&self) -> bool {
        self.phase != Phase::Idle
    }

    /// The weights as stored: every update is included between episodes and after
    /// [`LazySarsaLambda::flush`]; mid-episode the live traces' pending updates are not.
    pub fn q_function(&self) -> &LinearQ<W> {
        &self.q
    }

    /// The lazy traces.
    pub fn traces(&self) -> &LazyTraces<P, CAP> {
        &self.traces
    }

    /// Evictions of a full trace list: always 0 (`CAP` is checked to suffice).
    pub fn evictions(&self) -> u64 {
        0
    }

    fn value_of(&self, tiles: &[u32]) -> f64 {
        let w = self.q.weights();
        tiles.iter().map(|&t| self.traces.read(w, t)).sum()
    }

    fn bootstrap<R: Rng + ?Sized>(
        &self,
        reward: f64,
        duration: u32,
        obs: Observation<'_>,
        rng: &mut R,
    ) -> Result<(usize, f64), Error> {
        let q_prev = self.running_q()?;
        check_finite("reward", &[reward])?;
        let discount = match duration {
            0 => {
                return Err(Error::InvalidParameter {
                    name: "duration",
                    expected: "at least 1 time step",
                });
            }
            1 => self.config.gamma,
            _ if self.config.gamma == 1.0 => 1.0,
            _ => {
                return Err(Error::InvalidParameter {
                    name: "duration",
                    expected: "1 when gamma < 1 (SMDP steps take SarsaLambda)",
                });
            }
        };
        let mut q = [0.0; MAX_ACTIONS];
        let q = self.combined_values(obs, &mut q)?;
        let action = epsilon_greedy(q, self.epsilon, rng);
        Ok((action, reward + discount * q[action] - q_prev))
    }

    fn running_q(&self) -> Result<f64, Error> {
        match self.phase {
            Phase::Acting { q, .. } => Ok(q),
            Phase::Idle => Err(Error::EpisodeState {
                expected: "start_episode before step or end",
            }),
        }
    }

    fn combined_values<'q>(
        &self,
        obs: Observation<'_>,
        out: &'q mut [f64; MAX_ACTIONS],
    ) -> Result<&'q [f64], Error> {
        let (actions, n) = (self.config.num_actions, self.config.tiles_per_action);
        check_len("features", actions * n, obs.features.len())?;
        self.q.check_tiles(obs.features)?;
        if let Some(offset) = obs.q_offset {
            check_len("q offset", actions, offset.len())?;
            check_finite("q offset", offset)?;
        }
        let q = &mut out[..actions];
        for (a, (v, tiles)) in q.iter_mut().zip(obs.features.chunks_exact(n)).enumerate() {
            *v = self.value_of(tiles) + obs.q_offset.map_or(0.0, |o| o[a]);
        }
        check_finite("action values", q)?;
        Ok(q)
    }

    fn learn(&mut self, delta: f64) {
        let step = self.config.alpha / self.config.tiles_per_action as f64 * delta;
        self.traces.update_then_decay(self.q.weights_mut(), step);
    }

    fn finish(&mut self, delta: f64) {
        self.learn(delta);
        self.traces.clear_all(self.q.weights_mut());
        self.phase = Phase::Idle;
        self.epsilon *= self.config.epsilon_decay;
        self.episodes += 1;
    }

    fn commit(&mut self, obs: Observation<'_>, action: usize, q: f64) {
        let n = self.config.tiles_per_action;
        let weights = self.q.weights_mut();
        for (b, tiles) in obs.features.chunks_exact(n).enumerate() {
            if b != action {
                for &t in tiles {
                    self.traces.clear(weights, t);
                }
            }
        }
        for &t in &obs.features[action * n..(action + 1) * n] {
            self.traces.set(weights, t);
        }
        self.phase = Phase::Acting { action, q };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lifetime_matches_repeated_multiplication() {
        assert_eq!(trace_lifetime(0.95, 0.01), Some(90));
        assert_eq!(trace_lifetime(0.5, 1.0), Some(1));
        assert_eq!(trace_lifetime(0.999_99, 0.01), None);
    }

    #[test]
    fn rejects_too_small_capacity_and_bad_decay() {
        assert!(LazyTraces::<[u32; 4], 100>::new(0.95, 0.01, 2, [0; 4]).is_err());
        assert!(LazyTraces::<[u32; 4], 180>::new(0.95, 0.01, 2, [0; 4]).is_ok());
        assert!(LazyTraces::<[u32; 4], 180>::new(-0.1, 0.01, 2, [0; 4]).is_err());
        assert!(LazyTraces::<[u32; 4], 180>::new(0.0, 0.01, 2, [0; 4]).is_ok());
        assert!(LazyTraces::<[u32; 4], 180>::new(1.0, 0.01, 2, [0; 4]).is_err());
    }
}
