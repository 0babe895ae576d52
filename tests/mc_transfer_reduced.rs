//! A reduced Mountain Car 2D → 3D transfer experiment at a fixed seed: 4 trials, a full
//! 1600-episode source each, 300 target episodes per agent.
//!
//! The margins come from the per-trial spread of the score (time to threshold averaged
//! over the paper's thresholds, in thousands of steps) measured over 12 trials of this
//! configuration (seed 1): no transfer 600 (sd 16), random mapping 975 (sd 60), Q-value
//! reuse 410 (sd 57), Value-Addition max 618 (sd 19), Value-Addition mean 602 (sd 17).
//! With 4 trials the standard error of a difference of means is
//! `√(sd_a²/4 + sd_b²/4)`, and each check allows 3 of them.
//!
//! What the full experiment measured (README): Value-Addition with the paper's 7-mapping
//! pool learns as fast as no transfer (it mostly picks mapping 4, whose mapped source
//! states carry little guidance), Q-value reuse with Table 1's mapping is much faster,
//! and a random mapping is much slower. The checks pin those three relations.

use td_transfer_lab::mountain_car::analysis::score;
use td_transfer_lab::mountain_car::experiment::{AGENTS, Settings, run_trial};
use td_transfer_lab::stats::Summary;
use td_transfer_lab::trials::{default_threads, run_parallel};

fn se_of_difference(sd_a: f64, sd_b: f64, n: f64) -> f64 {
    (sd_a * sd_a / n + sd_b * sd_b / n).sqrt()
}

#[test]
fn reduced_experiment_keeps_the_measured_order() {
    let settings = Settings::paper(1600, 300);
    let trials = run_parallel(
        4,
        default_threads(),
        |i| run_trial(&settings, 1, i).expect("trial failed"),
        || {},
    );
    let mean_score = |name: &str| {
        let scores: Vec<f64> = trials
            .iter()
            .flat_map(|t| t.agents.iter())
            .filter(|a| a.agent == name)
            .map(|a| score(&a.steps) / 1000.0)
            .collect();
        assert_eq!(scores.len(), 4);
        Summary::of(&scores).mean
    };
    assert_eq!(AGENTS.len(), 5);
    let no_transfer = mean_score("no-transfer");
    let random = mean_score("random-mapping");
    let reuse = mean_score("q-value-reuse");
    let va_mean = mean_score("value-addition-mean");

    // Q-value reuse is faster than no transfer: measured gap 190, 3 SE = 89.
    let margin = 3.0 * se_of_difference(57.0, 16.0, 4.0);
    assert!(
        no_transfer - reuse > margin,
        "Q-value reuse {reuse:.0} vs no transfer {no_transfer:.0} (margin {margin:.0})"
    );
    // A random mapping is slower than no transfer: measured gap 375, 3 SE = 94.
    let margin = 3.0 * se_of_difference(60.0, 16.0, 4.0);
    assert!(
        random - no_transfer > margin,
        "random mapping {random:.0} vs no transfer {no_transfer:.0} (margin {margin:.0})"
    );
    // Value-Addition (mean) is within 3 SE (35) of no transfer, as measured (gap +2).
    let margin = 3.0 * se_of_difference(17.0, 16.0, 4.0);
    assert!(
        (va_mean - no_transfer).abs() < margin,
        "Value-Addition {va_mean:.0} vs no transfer {no_transfer:.0} (margin {margin:.0})"
    );
}
