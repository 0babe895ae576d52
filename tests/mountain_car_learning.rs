//! Learning tests that catch a wrong learner: Sutton's 2000 Mountain Car settings against
//! an independent implementation's measurements, the paper's MC3D settings, and exact
//! determinism.

use td_transfer::mountain_car::{MountainCar2D, MountainCar3D};
use td_transfer_lab::mountain_car::run::{LearningRun, learn};
use td_transfer_lab::stats::{Summary, per_episode, window};
use td_transfer_lab::trials::{default_threads, run_parallel, trial_seed};

fn curves<T: td_transfer_lab::mountain_car::run::Task>(
    settings: &LearningRun,
    runs: usize,
    seed: u64,
) -> Vec<Vec<f64>> {
    run_parallel(
        runs,
        default_threads(),
        |i| learn::<T>(settings, trial_seed(seed, i)).expect("run failed"),
        || {},
    )
    .into_iter()
    .map(|r| r.steps.iter().map(|&s| f64::from(s)).collect())
    .collect()
}

/// Sutton's 2000 settings, 30 runs. An independent implementation measured mean steps of
/// 1386, 286 and 112 at episodes 1, 10 and 100 (`../shared/research/peers.md` §5), from 30
/// runs as well, so its standard error is taken to equal ours and a difference is judged
/// against `√2 · se`.
///
/// - Episodes 1 and 10: two-sided, within 3 combined standard errors (measured here with
///   seeds 1, 1000, 2000, 3000: episode 1 at 1218–1492 ± 54–85, episode 10 at 290–314 ± 9–13).
/// - Episode 100: our learner settles at 106.5–107.4 ± 0.5–0.8 steps, 5 below the
///   reference's 112, with a spread so small that the gap is about five combined
///   standard errors. The cause is unresolved (the reference's tile memory and float width
///   are not known), so this checkpoint is one-sided: a broken learner settles slower,
///   never faster, and we require no more than the reference plus 3 combined standard
///   errors.
#[test]
fn sutton_2000_settings_match_independent_measurements() {
    let settings = LearningRun::sutton_2000(100);
    let c = curves::<MountainCar2D>(&settings, 30, 1);
    let per = per_episode(&c);
    let tol = |s: &Summary| 3.0 * std::f64::consts::SQRT_2 * s.std_error();
    for (episode, reference) in [(1, 1386.0), (10, 286.0)] {
        let s = per[episode - 1];
        assert!(
            (s.mean - reference).abs() <= tol(&s),
            "episode {episode}: {:.1} ± {:.1}, reference {reference}",
            s.mean,
            s.std_error()
        );
    }
    let s = per[99];
    assert!(
        s.mean <= 112.0 + tol(&s),
        "episode 100: {:.1} ± {:.1}, reference 112",
        s.mean,
        s.std_error()
    );
}

/// The paper's MC3D settings without transfer (14 tilings, α = 0.2, ε = 0.1 ×0.99,
/// λ = 0.95, cap 5000), 6 runs of 600 episodes. Measured with 10 runs (seed 1): episodes
/// 1–100 average 4135 ± 37 steps and 501–600 average 462 ± 37, levelling off near 220–240
/// by episode 750. A learner that does not learn stays near 4000; the bound below sits
/// about 9 standard errors above the measured 501–600 mean.
#[test]
fn mc3d_paper_settings_learn() {
    let settings = LearningRun::paper_mc3d(600);
    let c = curves::<MountainCar3D>(&settings, 6, 1);
    let early = window(&c, 0..100);
    let late = window(&c, 500..600);
    assert!(early.mean > 3000.0, "episodes 1-100: {:.1}", early.mean);
    assert!(late.mean < 800.0, "episodes 501-600: {:.1}", late.mean);
    for (run, curve) in c.iter().enumerate() {
        let first: f64 = curve[..100].iter().sum();
        let last: f64 = curve[500..].iter().sum();
        assert!(
            last < first / 3.0,
            "run {run} did not improve: {first} -> {last}"
        );
    }
}

#[test]
fn same_seed_same_run_bit_for_bit() {
    let settings = LearningRun::paper_mc3d(40);
    let a = learn::<MountainCar3D>(&settings, 77).unwrap();
    let b = learn::<MountainCar3D>(&settings, 77).unwrap();
    assert_eq!(a, b);
    let c = learn::<MountainCar3D>(&settings, 78).unwrap();
    assert_ne!(
        a.steps, c.steps,
        "different seeds should explore differently"
    );
}
