//! The default Sarsa(λ) with lazy traces against the eager reference: the same Q-values up
//! to a rounding bound over a long replayed sequence with SMDP durations, the same traces
//! bit for bit, bit-identical weights when λ = 0 (keepaway's setting), and statistically
//! indistinguishable MC3D learning curves over 30 seeds.

use rand_core::SeedableRng;
use td_transfer::episode::NoTransfer;
use td_transfer::mountain_car::MountainCar3D;
use td_transfer::recognition::NoVisits;
use td_transfer::rng::{uniform_below, uniform_f64};
use td_transfer::tiles::HashedTiles;
use td_transfer::traces::{Eager, Lazy, TraceStrategy, Traces, trace_lifetime};
use td_transfer::{Observation, SarsaConfig, SarsaLambda, Xoshiro256PlusPlus};
use td_transfer_lab::mountain_car::run::run_episode;
use td_transfer_lab::stats::welch_t_test;
use td_transfer_lab::trials::{default_threads, run_parallel, trial_seed};

const CAP: usize = td_transfer_lab::mountain_car::run::TRACE_CAP;
type Agent<S> = SarsaLambda<Vec<f64>, Vec<u32>, CAP, S>;

fn agent<S: TraceStrategy>(config: SarsaConfig, table: usize) -> Agent<S> {
    SarsaLambda::new(config, vec![0.0; table], vec![0; table]).unwrap()
}

/// Replays one fixed sequence of (features, action, reward, duration, episode end) through
/// both learners. ε = 1 makes the action a function of the random stream alone, so both
/// see the same decisions. The sequence uses a small table (2^10 weights, 5 × 14 active
/// tiles) so that traces are often replaced, cleared by other actions, and expire, and
/// SMDP durations of 1–3 steps with γ < 1, so that the decay varies from step to step.
///
/// The bound: both learners add the same products `a_u = step_u · p_j` to a weight (`p_j`
/// the trace, bit for bit the same); the lazy one sums the at most `L` terms of one trace
/// lifetime first (error ≤ `L·ε·Σ_window |a_u|`) and adds the sum once, the eager one adds
/// them one by one (error ≤ `ε·(|w| + |a_u|)` each). One weight's windows are disjoint and
/// it gets at most `K` additions in `K` steps, so a weight is off by at most
/// `ε·((2L + 2)·Σ_k |step_k| + 2·K·W)` (`W` the largest |weight| so far) and a Q-value
/// (`n` weights) by `n` times that. `L` is the lifetime at the largest decay, γλ; a longer
/// duration only shortens a trace's life.
#[test]
fn replayed_sequence_gives_the_same_q_values_within_rounding() {
    const N: usize = 14;
    const ACTIONS: usize = 5;
    const TABLE: usize = 1 << 10;
    let mut config = SarsaConfig::new(ACTIONS, N);
    config.alpha = 0.2;
    config.epsilon = 1.0;
    config.epsilon_decay = 1.0;
    config.gamma = 0.99;
    let mut eager = agent::<Eager>(config, TABLE);
    let mut lazy = agent::<Lazy>(config, TABLE);
    let d = config.gamma * config.lambda;
    let l = trace_lifetime(d, config.min_trace).unwrap() as f64;
    let mut w_max = 0.0f64;
    let (mut rng_e, mut rng_l) = (
        Xoshiro256PlusPlus::seed_from_u64(7),
        Xoshiro256PlusPlus::seed_from_u64(7),
    );
    let mut seq = Xoshiro256PlusPlus::seed_from_u64(8);
    let mut features = [0u32; ACTIONS * N];
    let draw = |seq: &mut Xoshiro256PlusPlus, f: &mut [u32]| {
        for x in f.iter_mut() {
            *x = uniform_below(seq, TABLE as u64) as u32;
        }
    };
    let (mut qe, mut ql) = ([0.0; ACTIONS], [0.0; ACTIONS]);
    let (mut steps, mut episodes, mut abs_steps, mut worst, mut worst_ratio) =
        (0u64, 0u64, 0.0f64, 0.0f64, 0.0f64);
    let (mut we_now, mut wl_now) = (vec![0.0; TABLE], vec![0.0; TABLE]);
    let mut q_prev = 0.0;
    let mut in_episode = false;
    while steps < 200_000 {
        draw(&mut seq, &mut features);
        let obs = Observation::new(&features);
        eager.q_values(obs, &mut qe).unwrap();
        lazy.q_values(obs, &mut ql).unwrap();
        w_max = eager
            .q_function()
            .weights()
            .iter()
            .fold(w_max, |m, w| m.max(w.abs()));
        let per_weight = f64::EPSILON * ((2.0 * l + 2.0) * abs_steps + 2.0 * steps as f64 * w_max);
        let tol = N as f64 * per_weight;
        for (a, b) in qe.iter().zip(&ql) {
            let diff = (a - b).abs();
            worst = worst.max(diff);
            if tol > 0.0 {
                worst_ratio = worst_ratio.max(diff / tol);
            }
            assert!(diff <= tol, "step {steps}: {a} vs {b}, bound {tol:e}");
        }
        if !in_episode {
            let a = eager.start_episode(obs, &mut rng_e).unwrap();
            assert_eq!(lazy.start_episode(obs, &mut rng_l).unwrap(), a);
            eager.q_values(obs, &mut qe).unwrap();
            q_prev = qe[a];
            in_episode = true;
            continue;
        }
        let reward = if uniform_f64(&mut seq) < 0.9 {
            -1.0
        } else {
            5.0 * uniform_f64(&mut seq)
        };
        let duration = [1, 1, 2, 3][uniform_below(&mut seq, 4) as usize];
        let end = uniform_below(&mut seq, 400);
        let delta_bound =
            reward.abs() + qe.iter().fold(0.0f64, |m, q| m.max(q.abs())) + q_prev.abs();
        abs_steps += config.alpha / N as f64 * delta_bound;
        steps += 1;
        match end {
            0 => {
                eager.end_episode(reward).unwrap();
                lazy.end_episode(reward).unwrap();
                in_episode = false;
                episodes += 1;
                // Between episodes the lazy weights are complete.
                let we = eager.q_function().weights();
                let wl = lazy.q_function().weights();
                for (x, y) in we.iter().zip(wl) {
                    assert!((x - y).abs() <= per_weight, "weights {x} vs {y}");
                }
            }
            1 => {
                eager
                    .truncate_episode(reward, duration, obs, &mut rng_e)
                    .unwrap();
                lazy.truncate_episode(reward, duration, obs, &mut rng_l)
                    .unwrap();
                in_episode = false;
                episodes += 1;
            }
            _ => {
                let a = eager.step(reward, duration, obs, &mut rng_e).unwrap();
                assert_eq!(lazy.step(reward, duration, obs, &mut rng_l).unwrap(), a);
                eager.q_values(obs, &mut qe).unwrap();
                q_prev = qe[a];
                if steps % 97 == 0 {
                    // Mid-episode, the lazy weights with their pending updates.
                    eager.current_weights(&mut we_now).unwrap();
                    lazy.current_weights(&mut wl_now).unwrap();
                    for (x, y) in we_now.iter().zip(&wl_now) {
                        assert!((x - y).abs() <= per_weight, "weights {x} vs {y}");
                    }
                }
            }
        }
        assert_eq!(eager.traces().live(), lazy.traces().live(), "step {steps}");
    }
    assert_eq!(eager.traces().evictions(), 0);
    assert!(episodes > 500, "{episodes} episodes");
    eprintln!(
        "{steps} steps, {episodes} episodes: largest |Q_eager − Q_lazy| = {worst:e}, \
         at most {worst_ratio:.2e} of the rounding bound"
    );
}

/// The traces themselves are the eager ones, bit for bit, step by step, SMDP durations
/// (a decay that varies per step) included.
#[test]
fn traces_are_the_eager_traces() {
    let mut config = SarsaConfig::new(2, 2);
    config.lambda = 0.5;
    config.gamma = 0.9;
    config.epsilon = 1.0;
    let mut e: SarsaLambda<[f64; 8], [u32; 8], 16, Eager> =
        SarsaLambda::new(config, [0.0; 8], [0; 8]).unwrap();
    let mut l: SarsaLambda<[f64; 8], [u32; 8], 16> =
        SarsaLambda::new(config, [0.0; 8], [0; 8]).unwrap();
    let (mut re, mut rl) = (
        Xoshiro256PlusPlus::seed_from_u64(1),
        Xoshiro256PlusPlus::seed_from_u64(1),
    );
    let mut seq = Xoshiro256PlusPlus::seed_from_u64(2);
    let mut f = [0u32; 4];
    let mut draw = |f: &mut [u32; 4]| {
        f.iter_mut()
            .for_each(|x| *x = uniform_below(&mut seq, 8) as u32);
        1 + uniform_below(&mut seq, 3) as u32
    };
    draw(&mut f);
    e.start_episode(Observation::new(&f), &mut re).unwrap();
    l.start_episode(Observation::new(&f), &mut rl).unwrap();
    for _ in 0..1000 {
        let duration = draw(&mut f);
        e.step(-1.0, duration, Observation::new(&f), &mut re)
            .unwrap();
        l.step(-1.0, duration, Observation::new(&f), &mut rl)
            .unwrap();
        for i in 0..8 {
            assert_eq!(e.traces().get(i), l.traces().get(i));
        }
        assert_eq!(e.traces().live(), l.traces().live());
    }
}

/// With λ = 0 (keepaway's learner) a trace lives one update, so the lazy learner adds each
/// update to its weight exactly as the eager one does: the two agree bit for bit, weights
/// and actions, with keepaway's sizes (3 actions × 416 tiles, SMDP durations, ε = 0.01,
/// γ = 1) and with γ < 1.
#[test]
fn lambda_zero_is_bit_identical() {
    const ACTIONS: usize = 3;
    const N: usize = 416;
    const TABLE: usize = 1 << 12;
    for gamma in [1.0, 0.9] {
        let mut config = SarsaConfig::new(ACTIONS, N);
        (config.alpha, config.lambda, config.gamma) = (0.125, 0.0, gamma);
        (config.epsilon, config.epsilon_decay) = (0.01, 1.0);
        let mut eager = agent::<Eager>(config, TABLE);
        let mut lazy = agent::<Lazy>(config, TABLE);
        let (mut rng_e, mut rng_l) = (
            Xoshiro256PlusPlus::seed_from_u64(3),
            Xoshiro256PlusPlus::seed_from_u64(3),
        );
        let mut seq = Xoshiro256PlusPlus::seed_from_u64(4);
        let mut features = vec![0u32; ACTIONS * N];
        let mut in_episode = false;
        for step in 0..20_000 {
            for x in features.iter_mut() {
                // A narrow range, so that the learned values matter to the choice.
                *x = uniform_below(&mut seq, 600) as u32;
            }
            let obs = Observation::new(&features);
            let cycles = 1 + uniform_below(&mut seq, 20) as u32;
            let reward = 0.1 * f64::from(cycles);
            if !in_episode {
                let a = eager.start_episode(obs, &mut rng_e).unwrap();
                assert_eq!(lazy.start_episode(obs, &mut rng_l).unwrap(), a);
                in_episode = true;
            } else if uniform_below(&mut seq, 50) == 0 {
                eager.end_episode(reward).unwrap();
                lazy.end_episode(reward).unwrap();
                in_episode = false;
            } else {
                let a = eager.step(reward, cycles, obs, &mut rng_e).unwrap();
                assert_eq!(lazy.step(reward, cycles, obs, &mut rng_l).unwrap(), a);
            }
            let (we, wl) = (eager.q_function().weights(), lazy.q_function().weights());
            assert!(
                we.iter().zip(wl).all(|(x, y)| x.to_bits() == y.to_bits()),
                "gamma {gamma}, step {step}"
            );
        }
        assert_eq!(rng_e, rng_l);
    }
}

/// One MC3D run of `episodes` episodes with the paper's settings (14 tilings, 2^20 weights,
/// α = 0.2, λ = 0.95, ε = 0.5 decayed ×0.99 — `LearningRun::paper_mc3d`) with trace
/// strategy `S`; returns the steps of each episode.
fn mc3d_curve<S: TraceStrategy>(seed: u64, episodes: usize) -> Vec<f64> {
    let settings = td_transfer_lab::mountain_car::run::LearningRun::paper_mc3d(episodes);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut features = MountainCar3D::features(14, HashedTiles::new(20).unwrap()).unwrap();
    let mut env = MountainCar3D::new(settings.max_steps).unwrap();
    let mut agent = agent::<S>(settings.config, 1 << 20);
    (0..episodes)
        .map(|_| {
            let steps = run_episode(
                &mut env,
                &mut agent,
                &mut features,
                &mut NoTransfer,
                NoVisits,
                &mut rng,
            );
            f64::from(steps.unwrap())
        })
        .collect()
}

/// 30 seeds × 200 MC3D episodes per learner: the per-seed mean steps of episodes 1–200 do
/// not differ significantly (Welch, two-sided, 5 %), and the two learners' first episodes
/// are identical (no rounding difference has flipped a choice yet).
#[test]
fn mc3d_learning_curves_are_indistinguishable() {
    const SEEDS: usize = 30;
    const EPISODES: usize = 200;
    let runs = run_parallel(
        2 * SEEDS,
        default_threads(),
        |i| {
            let seed = trial_seed(
                std::env::var("LAZY_SEED").map_or(77, |s| s.parse().unwrap()),
                i / 2,
            );
            if i % 2 == 0 {
                mc3d_curve::<Eager>(seed, EPISODES)
            } else {
                mc3d_curve::<Lazy>(seed, EPISODES)
            }
        },
        || {},
    );
    let mean = |c: &Vec<f64>| c.iter().sum::<f64>() / c.len() as f64;
    let eager: Vec<f64> = runs.iter().step_by(2).map(mean).collect();
    let lazy: Vec<f64> = runs.iter().skip(1).step_by(2).map(mean).collect();
    let identical = (0..SEEDS)
        .filter(|&s| runs[2 * s] == runs[2 * s + 1])
        .count();
    let first_same = (0..SEEDS)
        .filter(|&s| runs[2 * s][0] == runs[2 * s + 1][0])
        .count();
    let w = welch_t_test(&eager, &lazy).expect("welch");
    eprintln!(
        "MC3D, {SEEDS} seeds × {EPISODES} episodes: eager {:.1}, lazy {:.1} mean steps, \
         Welch t = {:.3}, p = {:.3}; {identical} seeds identical throughout, {first_same} \
         with an identical first episode",
        mean(&eager),
        mean(&lazy),
        w.t,
        w.p_two_sided
    );
    assert!(w.p_two_sided > 0.05, "curves differ: p = {}", w.p_two_sided);
    assert!(
        first_same >= SEEDS / 2,
        "only {first_same} identical first episodes"
    );
}
