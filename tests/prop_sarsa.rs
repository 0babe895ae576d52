//! Property test: the default (lazy) Sarsa(λ) and the eager reference
//! (`SarsaLambda<_, _, _, traces::Eager>`) agree on random sequences of (features,
//! offsets, reward, duration, episode end) within a rounding bound that is carried along
//! the sequence.
//!
//! # The bound
//! ε = 1 makes both learners draw the same action from the same random stream, so they
//! see the same decisions; any difference between them is rounding, and the test bounds it
//! step by step (first order in the unit roundoff `u = f64::EPSILON / 2`; the test uses
//! `f64::EPSILON`, twice that, which also covers the second-order terms for the at most
//! 10^3 operations per weight here).
//!
//! Let `s = α/n · δ` be a step. Each learner adds `s · p_j` to every weight with a live
//! trace `p_j ≤ 1`, and `p_j` is the same in both, bit for bit (same repeated
//! multiplication). The two learners' steps differ, because their TD errors
//! `δ = r + γ^τ Q(s', a') − Q(s, a)` are computed from their own (rounded) Q-values; the
//! test recomputes both δ's from the Q-values each learner reports (the same expressions
//! the learners evaluate) and so knows `|s_lazy − s_eager|` at every step. After `K`
//! updates a weight therefore differs by at most
//!
//! `B = Σ_k |s_lazy,k − s_eager,k| + ε·((2L + 4)·S + 2·K·W)`,
//!
//! where the first term is the exact propagation of the two step sequences and the second
//! the rounding of the updates themselves (the derivation of
//! `tests/lazy_equivalence.rs`, with the products' own rounding added: the lazy learner
//! sums at most `L` products into a pending sum (≤ `L·ε·Σ|a|`), rounds each product
//! (`ε·Σ|a|`) and adds the sum to the weight once per trace lifetime (`ε·(W + Σ|a|)`); the
//! eager one rounds each product and each addition (`ε·(2·Σ|a| + K·W)`)); `L` is the trace
//! lifetime, `S = Σ_k max(|s_lazy,k|, |s_eager,k|)` and `W` the largest weight magnitude
//! so far. A Q-value sums `n` weights (`n · B`), each learner rounds that sum
//! (`(n − 1)·ε·n·W` each), the lazy learner rounds each weight's read `w + T`
//! (`ε·(W + S)` per tile) and both add the offset (`ε·|Q|` each):
//!
//! `|Q_lazy − Q_eager| ≤ n·B + 2·n²·ε·W + n·ε·(W + S) + 2·ε·|Q|`.
//!
//! The propagated term only ever holds differences already observed and bounded, so the
//! first step at which the lazy learner computes something else than the eager one (a
//! missed or doubled update is at least `α/n · |δ| · min_trace`, many orders above the
//! rounding terms) fails the check.

use proptest::prelude::*;
use rand_core::SeedableRng;
use td_transfer::traces::{self, Traces, trace_lifetime};
use td_transfer::{Observation, SarsaConfig, SarsaLambda, Xoshiro256PlusPlus};

const CAP: usize = 1024;
const MAX_ACTIONS: usize = 5;
const MAX_TILES: usize = 8;

#[derive(Debug, Clone)]
struct Setup {
    actions: usize,
    tiles: usize,
    table_bits: u32,
    alpha: f64,
    lambda: f64,
    gamma: f64,
    min_trace: f64,
    seed: u64,
}

#[derive(Debug, Clone)]
enum End {
    /// The episode goes on.
    Step,
    /// A terminal state.
    Terminal,
    /// A time limit: bootstraps from the next state.
    Truncated,
}

#[derive(Debug, Clone)]
struct Op {
    /// Raw tile indices, reduced modulo the table size.
    features: Vec<u32>,
    offsets: Option<Vec<f64>>,
    reward: f64,
    /// Time steps of the transition (used only when γ = 1: the lazy learner takes SMDP
    /// steps only without discounting).
    duration: u32,
    end: End,
}

fn setup() -> impl Strategy<Value = Setup> {
    (
        1usize..=MAX_ACTIONS,
        1usize..=MAX_TILES,
        3u32..=9,
        0.01f64..=1.0,
        prop_oneof![Just(0.0), Just(0.95), 0.0f64..=0.95],
        prop_oneof![Just(1.0), 0.5f64..1.0],
        prop_oneof![Just(0.01), 0.01f64..=1.0],
        any::<u64>(),
    )
        .prop_map(
            |(actions, tiles, table_bits, alpha, lambda, gamma, min_trace, seed)| Setup {
                actions,
                tiles,
                table_bits,
                alpha,
                lambda,
                gamma,
                min_trace,
                seed,
            },
        )
}

fn op() -> impl Strategy<Value = Op> {
    (
        proptest::collection::vec(any::<u32>(), MAX_ACTIONS * MAX_TILES),
        proptest::option::weighted(0.3, proptest::collection::vec(-10.0f64..10.0, MAX_ACTIONS)),
        prop_oneof![4 => Just(-1.0), 1 => -10.0f64..10.0],
        1u32..=4,
        prop_oneof![40 => Just(End::Step), 1 => Just(End::Terminal), 1 => Just(End::Truncated)],
    )
        .prop_map(|(features, offsets, reward, duration, end)| Op {
            features,
            offsets,
            reward,
            duration,
            end,
        })
}

type Eager = SarsaLambda<Vec<f64>, Vec<u32>, CAP, traces::Eager>;
type Lazy = SarsaLambda<Vec<f64>, Vec<u32>, CAP>;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn lazy_and_eager_sarsa_agree_within_rounding(
        s in setup(),
        ops in proptest::collection::vec(op(), 1..400),
    ) {
        let (na, n) = (s.actions, s.tiles);
        let size = 1usize << s.table_bits;
        let mut config = SarsaConfig::new(na, n);
        config.alpha = s.alpha;
        config.lambda = s.lambda;
        config.gamma = s.gamma;
        config.min_trace = s.min_trace;
        config.epsilon = 1.0;
        config.epsilon_decay = 1.0;
        let mut eager: Eager = SarsaLambda::new(config, vec![0.0; size], vec![0; size]).unwrap();
        let mut lazy: Lazy = SarsaLambda::new(config, vec![0.0; size], vec![0; size]).unwrap();
        let l = trace_lifetime(s.gamma * s.lambda, s.min_trace).unwrap() as f64;
        let (mut rng_e, mut rng_l) = (
            Xoshiro256PlusPlus::seed_from_u64(s.seed),
            Xoshiro256PlusPlus::seed_from_u64(s.seed),
        );
        let eps = f64::EPSILON;
        let nf = n as f64;
        // Σ|Δs|, S, K and W of the module docs.
        let (mut propagated, mut abs_steps, mut updates, mut w_max) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        // Q(s, a) of the running decision in each learner.
        let (mut prev_e, mut prev_l) = (0.0f64, 0.0f64);
        let mut running = false;
        let (mut qe, mut ql) = ([0.0; MAX_ACTIONS], [0.0; MAX_ACTIONS]);
        for op in &ops {
            let features: Vec<u32> = op.features[..na * n]
                .iter()
                .map(|&f| f % size as u32)
                .collect();
            let mut obs = Observation::new(&features);
            if let Some(o) = &op.offsets {
                obs = obs.with_offset(&o[..na]);
            }
            let (qe, ql) = (&mut qe[..na], &mut ql[..na]);
            eager.q_values(obs, qe).unwrap();
            lazy.q_values(obs, ql).unwrap();
            w_max = eager.q_function().weights().iter().fold(w_max, |m, w| m.max(w.abs()));
            let b = propagated + eps * ((2.0 * l + 4.0) * abs_steps + 2.0 * updates * w_max);
            let w_bound = w_max + b;
            let q_round = 2.0 * nf * nf * eps * w_bound + nf * eps * (w_bound + abs_steps);
            for (x, y) in qe.iter().zip(ql.iter()) {
                let tol = nf * b + q_round + 2.0 * eps * x.abs().max(y.abs());
                prop_assert!((x - y).abs() <= tol, "Q {x} vs {y}, bound {tol:e}");
            }
            if !running {
                let a = eager.start_episode(obs, &mut rng_e).unwrap();
                prop_assert_eq!(lazy.start_episode(obs, &mut rng_l).unwrap(), a);
                prev_e = qe[a];
                prev_l = ql[a];
                running = true;
                continue;
            }
            let duration = if s.gamma == 1.0 { op.duration } else { 1 };
            let discount = if s.gamma == 1.0 { 1.0 } else { s.gamma };
            // The TD errors each learner computes (the action is known only after the
            // call; ε = 1 makes it the same in both).
            let step = |delta: f64| s.alpha / nf * delta;
            let (delta_e, delta_l) = match op.end {
                End::Terminal => {
                    eager.end_episode(op.reward).unwrap();
                    lazy.end_episode(op.reward).unwrap();
                    running = false;
                    (op.reward - prev_e, op.reward - prev_l)
                }
                End::Truncated | End::Step => {
                    // Draw the action on a copy of the stream to know which Q bootstraps.
                    let a = if let End::Truncated = op.end {
                        let mut probe = rng_e.clone();
                        eager.truncate_episode(op.reward, duration, obs, &mut rng_e).unwrap();
                        lazy.truncate_episode(op.reward, duration, obs, &mut rng_l).unwrap();
                        running = false;
                        td_transfer::policy::epsilon_greedy(qe, 1.0, &mut probe)
                    } else {
                        let a = eager.step(op.reward, duration, obs, &mut rng_e).unwrap();
                        prop_assert_eq!(lazy.step(op.reward, duration, obs, &mut rng_l).unwrap(), a);
                        a
                    };
                    let d = (
                        op.reward + discount * qe[a] - prev_e,
                        op.reward + discount * ql[a] - prev_l,
                    );
                    if running {
                        // The running decision's Q after the update, as each learner stores it.
                        let (mut qe2, mut ql2) = ([0.0; MAX_ACTIONS], [0.0; MAX_ACTIONS]);
                        eager.q_values(obs, &mut qe2[..na]).unwrap();
                        lazy.q_values(obs, &mut ql2[..na]).unwrap();
                        prev_e = qe2[a];
                        prev_l = ql2[a];
                    }
                    d
                }
            };
            let (se, sl) = (step(delta_e), step(delta_l));
            propagated += (sl - se).abs() + eps * (sl.abs() + se.abs());
            abs_steps += se.abs().max(sl.abs());
            updates += 1.0;
            prop_assert_eq!(eager.traces().live(), lazy.traces().live());
            prop_assert_eq!(eager.traces().evictions(), 0);
            if !running {
                // Between episodes the lazy weights hold every update.
                let b = propagated + eps * ((2.0 * l + 4.0) * abs_steps + 2.0 * updates * w_max);
                for (x, y) in eager.q_function().weights().iter().zip(lazy.q_function().weights()) {
                    prop_assert!((x - y).abs() <= b, "weight {x} vs {y}, bound {b:e}");
                }
            }
        }
    }
}
