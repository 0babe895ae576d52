//! The Sarsa(λ) update on small hand-computed cases, for both trace strategies: every
//! case runs once with the default lazy traces and once with the eager reference.

use rand_core::SeedableRng;
use td_transfer::traces::{Eager, Lazy, TraceStrategy, Traces};
use td_transfer::{Error, Observation, SarsaConfig, SarsaLambda, Xoshiro256PlusPlus};

type Tiny<S> = SarsaLambda<[f64; 8], [u32; 8], 16, S>;

/// Runs a case for both strategies.
macro_rules! both {
    ($($case:ident),* $(,)?) => {$(
        mod $case {
            #[test]
            fn lazy() {
                super::$case::<td_transfer::traces::Lazy>();
            }
            #[test]
            fn eager() {
                super::$case::<td_transfer::traces::Eager>();
            }
        }
    )*};
}

both!(
    one_step_and_terminal_end_by_hand,
    smdp_step_discounts_by_gamma_to_the_duration,
    truncation_bootstraps_and_offsets_enter_the_td_error,
    bad_input_is_a_typed_error_and_changes_nothing,
    huge_rewards_are_refused_and_leave_the_weights_finite,
    a_weight_at_the_limit_takes_the_exact_path,
);

/// 2 actions × 2 tiles, α = 0.5 (so α/n = 0.25), λ = 0.5, γ = 0.9, ε = 0.
fn config() -> SarsaConfig {
    let mut c = SarsaConfig::new(2, 2);
    c.alpha = 0.5;
    c.lambda = 0.5;
    c.gamma = 0.9;
    c.epsilon = 0.0;
    c.epsilon_decay = 0.5;
    c
}

fn agent<S: TraceStrategy>(weights: [f64; 8]) -> Tiny<S> {
    SarsaLambda::with_weights(config(), weights, [0; 8]).unwrap()
}

/// The weights with every update so far; between episodes also the stored ones.
fn weights<S: TraceStrategy>(a: &Tiny<S>) -> [f64; 8] {
    let mut w = [0.0; 8];
    a.current_weights(&mut w).unwrap();
    if !a.in_episode() {
        assert_eq!(a.q_function().weights(), &w);
    }
    w
}

fn traces<S: TraceStrategy>(a: &Tiny<S>) -> [f64; 8] {
    core::array::from_fn(|i| a.traces().get(i as u32))
}

fn one_step_and_terminal_end_by_hand<S: TraceStrategy>() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
    let mut w = [0.0; 8];
    w[0] = 1.0;
    w[5] = 0.5;
    let mut a = agent::<S>(w);
    // s0: action 0 has tiles {0, 1}, action 1 has {2, 3}. Q = [1, 0] -> action 0.
    let s0 = [0, 1, 2, 3];
    assert_eq!(a.start_episode(Observation::new(&s0), &mut rng).unwrap(), 0);
    assert_eq!((a.traces().get(0), a.traces().get(1)), (1.0, 1.0));

    // s1: action 0 {1, 4}, action 1 {5, 6}. Q = [0, 0.5] -> action 1.
    // δ = 2 + 0.9·0.5 − 1 = 1.45; each traced weight moves by 0.25·1.45 = 0.3625.
    let s1 = [1, 4, 5, 6];
    assert_eq!(a.step(2.0, 1, Observation::new(&s1), &mut rng).unwrap(), 1);
    let w = weights(&a);
    assert!((w[0] - 1.3625).abs() < 1e-15);
    assert!((w[1] - 0.3625).abs() < 1e-15);
    // Traces decay by γλ = 0.45; tile 1 is an active tile of the unchosen action 0 at s1
    // and is cleared; the chosen action's tiles are set to 1.
    assert!((a.traces().get(0) - 0.45).abs() < 1e-15);
    assert_eq!(a.traces().get(1), 0.0);
    assert_eq!((a.traces().get(5), a.traces().get(6)), (1.0, 1.0));

    // Terminal: δ = −1 − Q(s1, 1) = −1 − 0.5 = −1.5, step 0.25·(−1.5) = −0.375.
    a.end_episode(-1.0).unwrap();
    let w = weights(&a);
    assert!((w[0] - (1.3625 - 0.375 * 0.45)).abs() < 1e-15);
    assert!((w[1] - 0.3625).abs() < 1e-15);
    assert!((w[5] - 0.125).abs() < 1e-15);
    assert!((w[6] + 0.375).abs() < 1e-15);
    assert_eq!(a.traces().live(), 0);
    assert_eq!(a.epsilon(), 0.0);
    assert_eq!(a.episodes(), 1);
}

fn smdp_step_discounts_by_gamma_to_the_duration<S: TraceStrategy>() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
    let mut w = [0.0; 8];
    w[0] = 1.0;
    w[5] = 0.5;
    let mut a = agent::<S>(w);
    a.start_episode(Observation::new(&[0, 1, 2, 3]), &mut rng)
        .unwrap();
    // τ = 3: δ = 2 + 0.9³·0.5 − 1 = 1.3645, and traces decay by 0.9³·0.5 = 0.3645.
    a.step(2.0, 3, Observation::new(&[1, 4, 5, 6]), &mut rng)
        .unwrap();
    let w = weights(&a);
    assert!((w[0] - (1.0 + 0.25 * 1.3645)).abs() < 1e-14);
    assert!((a.traces().get(0) - 0.3645).abs() < 1e-15);
}

fn truncation_bootstraps_and_offsets_enter_the_td_error<S: TraceStrategy>() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
    let mut a = agent::<S>([0.0; 8]);
    // Offsets make action 1 greedy at s0: Q = [0, 2].
    let off0 = [0.0, 2.0];
    assert_eq!(
        a.start_episode(Observation::new(&[0, 1, 2, 3]).with_offset(&off0), &mut rng)
            .unwrap(),
        1
    );
    // Truncated at s1 with offsets [3, 0]: a' = 0, δ = −1 + 0.9·3 − 2 = −0.3.
    let off1 = [3.0, 0.0];
    a.truncate_episode(
        -1.0,
        1,
        Observation::new(&[4, 5, 6, 7]).with_offset(&off1),
        &mut rng,
    )
    .unwrap();
    let w = weights(&a);
    assert!((w[2] - 0.25 * -0.3).abs() < 1e-15);
    assert!((w[3] - 0.25 * -0.3).abs() < 1e-15);
    // Offsets never learn and the other weights are untouched.
    assert_eq!(w[0] + w[1] + w[4] + w[5] + w[6] + w[7], 0.0);
    assert_eq!(a.episodes(), 1);
    assert_eq!(a.epsilon(), 0.0);
}

fn bad_input_is_a_typed_error_and_changes_nothing<S: TraceStrategy>() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
    let mut a = agent::<S>([0.0; 8]);
    let ok = [0, 1, 2, 3];
    assert!(matches!(
        a.step(0.0, 1, Observation::new(&ok), &mut rng),
        Err(Error::EpisodeState { .. })
    ));
    assert!(matches!(
        a.start_episode(Observation::new(&[0, 1, 2]), &mut rng),
        Err(Error::LengthMismatch { .. })
    ));
    assert!(matches!(
        a.start_episode(Observation::new(&[0, 1, 2, 8]), &mut rng),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        a.start_episode(
            Observation::new(&ok).with_offset(&[f64::NAN, 0.0]),
            &mut rng
        ),
        Err(Error::NonFinite { .. })
    ));
    a.start_episode(Observation::new(&ok), &mut rng).unwrap();
    let before = traces(&a);
    assert!(matches!(
        a.step(f64::NAN, 1, Observation::new(&ok), &mut rng),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        a.step(0.0, 0, Observation::new(&ok), &mut rng),
        Err(Error::InvalidParameter { .. })
    ));
    assert_eq!(traces(&a), before);
    assert_eq!(weights(&a), [0.0; 8]);
    assert!(a.in_episode());
    assert!(Tiny::<S>::with_weights(config(), [f64::INFINITY; 8], [0; 8]).is_err());
    let mut bad = config();
    bad.lambda = 1.5;
    assert_eq!(
        Tiny::<S>::new(bad, [0.0; 8], [0; 8]).unwrap_err(),
        Error::InvalidParameter {
            name: "lambda",
            expected: "0 <= lambda <= 1"
        }
    );
}

/// Rewards of ±1.7e308 (finite) once left weights infinite (issue 17, D6). Every update
/// that would take a weight beyond `f64::MAX / (2n)` is refused with a typed error that
/// leaves weights, traces and phase as they were; the rest are applied.
fn huge_rewards_are_refused_and_leave_the_weights_finite<S: TraceStrategy>() {
    let limit = f64::MAX / 4.0;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
    let mut a = agent::<S>([0.0; 8]);
    let states: [[u32; 4]; 3] = [[0, 1, 2, 3], [1, 4, 5, 6], [7, 6, 0, 2]];
    let (mut refused, mut applied) = (0, 0);
    for i in 0..60 {
        let s = states[i % 3];
        let reward = if i % 4 < 2 { 1.7e308 } else { -1.7e308 };
        if !a.in_episode() {
            a.start_episode(Observation::new(&s), &mut rng).unwrap();
        }
        let (w0, e0) = (weights(&a), traces(&a));
        let result = if i % 7 == 6 {
            a.end_episode(reward)
        } else {
            a.step(reward, 1, Observation::new(&s), &mut rng)
                .map(|_| ())
        };
        match result {
            Ok(()) => applied += 1,
            Err(e) => {
                assert_eq!(e, Error::WeightOverflow);
                assert_eq!((weights(&a), traces(&a)), (w0, e0));
                assert!(a.in_episode());
                refused += 1;
            }
        }
        assert!(
            weights(&a).iter().all(|w| w.abs() <= limit),
            "{:?}",
            weights(&a)
        );
        let mut q = [0.0; 2];
        a.q_values(Observation::new(&s), &mut q).unwrap();
        assert!(q.iter().all(|v| v.is_finite()));
    }
    assert!(
        refused > 0 && applied > 0,
        "{refused} refused, {applied} applied"
    );
    // The agent still works: a new episode starts (it reported NON_FINITE before the fix).
    a.abort_episode();
    a.start_episode(Observation::new(&states[0]), &mut rng)
        .unwrap();
}

/// A weight exactly at the limit makes the running bound fail; the exact path sees that
/// the update does not touch it and applies the step.
fn a_weight_at_the_limit_takes_the_exact_path<S: TraceStrategy>() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(0);
    let mut w = [0.0; 8];
    w[7] = f64::MAX / 4.0;
    let mut a = agent::<S>(w);
    a.start_episode(Observation::new(&[0, 1, 2, 3]), &mut rng)
        .unwrap();
    a.step(2.0, 1, Observation::new(&[1, 4, 5, 6]), &mut rng)
        .unwrap();
    assert!((weights(&a)[0] - 0.5).abs() < 1e-15);
    assert_eq!(weights(&a)[7], f64::MAX / 4.0);
    // Moving the weight at the limit outwards is refused: δ = 1.7e308 − f64::MAX / 4 > 0.
    let mut a = agent::<S>(w);
    a.start_episode(Observation::new(&[7, 1, 2, 3]), &mut rng)
        .unwrap();
    assert_eq!(
        a.step(1.7e308, 1, Observation::new(&[1, 4, 5, 6]), &mut rng),
        Err(Error::WeightOverflow)
    );
}

/// The lazy traces refuse what they could not compute exactly; the eager ones accept it.
#[test]
fn lazy_traces_refuse_settings_they_cannot_run_exactly() {
    let mut endless = config();
    (endless.lambda, endless.gamma) = (1.0, 1.0);
    let mut long = config();
    (long.lambda, long.gamma) = (0.95, 1.0);
    // γλ = 1: a trace never decays below the minimum.
    assert_eq!(
        Tiny::<Lazy>::new(endless, [0.0; 8], [0; 8]).unwrap_err(),
        Error::InvalidParameter {
            name: "trace lifetime",
            expected: "at most MAX_TRACE_LIFETIME updates for lazy traces (lambda · gamma < 1)"
        }
    );
    // 2 tiles · 90 decisions do not fit 16 entries.
    assert!(matches!(
        Tiny::<Lazy>::new(long, [0.0; 8], [0; 8]),
        Err(Error::InvalidParameter { name: "CAP", .. })
    ));
    assert!(Tiny::<Eager>::new(endless, [0.0; 8], [0; 8]).is_ok());
    assert!(Tiny::<Eager>::new(long, [0.0; 8], [0; 8]).is_ok());
}
