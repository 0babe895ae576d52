//! The handles under wasm (run by `wasm-bindgen-test-runner` in Node): the same seed gives
//! the same numbers as the native run.
//!
//! The golden values were printed natively by
//! `cargo test -p td-transfer-wasm --test native -- --nocapture golden`; the native test
//! `handles_equal_learn_with` checks that they are those of `td_transfer_lab`'s
//! `learn_with` and `mc_transfer::run_agent` with the paper's settings.
#![cfg(target_arch = "wasm32")]

use td_transfer_wasm::{
    Mc3dLearner, SourceTrainer, derive_seed, mapping_description, mapping_kind, pool_size,
};
use wasm_bindgen_test::wasm_bindgen_test;

const SOURCE_SEED: u64 = 7;
const SOURCE_EPISODES: u32 = 30;
const TARGET_SEED: u64 = 11;
const TARGET_EPISODES: u32 = 4;

const GOLDEN_SOURCE: [u32; 30] = [
    1373, 1375, 650, 401, 535, 419, 422, 458, 280, 193, 258, 244, 210, 244, 264, 202, 170, 186,
    155, 156, 182, 123, 108, 111, 193, 111, 117, 175, 189, 121,
];
const GOLDEN_TARGET: [u32; 4] = [5000, 5000, 5000, 5000];
const GOLDEN_SHARES: [f64; 7] = [
    0.004149170165966807,
    0.002299540091981604,
    0.009298140371925615,
    0.032993401319736056,
    0.9345130973805239,
    0.0,
    0.016746650669866026,
];
const GOLDEN_PLAIN_STATE: [f64; 4] = [
    -0.450889807348613,
    -1.186511956432252,
    0.011153096347527449,
    0.006754965570873073,
];
const GOLDEN_VA_STATE: [f64; 4] = [
    -0.8178989880534939,
    -0.4329518243784158,
    0.010767569579360892,
    0.028542728641132473,
];

#[wasm_bindgen_test]
fn same_numbers_as_native() {
    let mut trainer = SourceTrainer::new(SOURCE_SEED).unwrap();
    assert_eq!(trainer.train(SOURCE_EPISODES).unwrap(), GOLDEN_SOURCE);
    assert_eq!(trainer.episodes(), SOURCE_EPISODES);
    let source = trainer.freeze().unwrap();
    let mut plain = Mc3dLearner::no_transfer(TARGET_SEED).unwrap();
    let mut va = Mc3dLearner::with_transfer("value-addition-mean", &source, TARGET_SEED).unwrap();
    for _ in 0..TARGET_EPISODES {
        plain.episode().unwrap();
        va.episode().unwrap();
    }
    assert_eq!(plain.episode_steps(0), GOLDEN_TARGET);
    assert_eq!(va.episode_steps(0), GOLDEN_TARGET);
    assert_eq!(va.usage_shares(), GOLDEN_SHARES);
    assert_eq!(plain.usage_shares(), [0.0; 7]);
    assert_eq!(plain.last_mapping(), -1);
}

#[wasm_bindgen_test]
fn stepped_states_are_bit_identical() {
    let mut trainer = SourceTrainer::new(SOURCE_SEED).unwrap();
    trainer.train(SOURCE_EPISODES).unwrap();
    let source = trainer.freeze().unwrap();
    let mut plain = Mc3dLearner::no_transfer(TARGET_SEED).unwrap();
    let mut va = Mc3dLearner::with_transfer("value-addition-mean", &source, TARGET_SEED).unwrap();
    // In uneven chunks, to cross episode ends inside a call.
    let total = TARGET_EPISODES * 5000 + 1234;
    let mut done = 0;
    let mut ended = 0;
    while done < total {
        let k = 997.min(total - done);
        plain.step(k).unwrap();
        ended += va.step(k).unwrap();
        done += k;
    }
    assert_eq!(ended, TARGET_EPISODES);
    assert_eq!(plain.state(), GOLDEN_PLAIN_STATE);
    assert_eq!(va.state(), GOLDEN_VA_STATE);
    assert_eq!(va.steps_in_episode(), 1234);
    assert_eq!(va.total_steps(), f64::from(total));
}

/// A non-default reading of Algorithm 1 (tests/native.rs checks that these are the lab's
/// numbers under it): Value-Addition (mean) of the run above, its mapping shares and its
/// state after 1234 more steps.
const READING: [&str; 3] = ["negative-infinity", "visited", "random"];
const GOLDEN_READING_SHARES: [f64; 7] = [
    0.10812837432513497,
    0.29424115176964605,
    0.21970605878824234,
    0.2471505698860228,
    0.011047790441911618,
    0.11017796440711858,
    0.009548090381923615,
];
const GOLDEN_READING_STATE: [f64; 4] = [
    -0.19765137125609458,
    -0.5619024876656544,
    -0.021305886630598677,
    0.043067001063563044,
];

#[wasm_bindgen_test]
fn same_numbers_as_native_under_a_non_default_reading() {
    let mut trainer = SourceTrainer::new(SOURCE_SEED).unwrap();
    trainer.train(SOURCE_EPISODES).unwrap();
    let source = trainer.freeze().unwrap();
    let [start, recognition, ties] = READING;
    let mut va = Mc3dLearner::with_reading(
        "value-addition-mean",
        &source,
        TARGET_SEED,
        start,
        recognition,
        ties,
    )
    .unwrap();
    assert_eq!(va.reading(), READING);
    for _ in 0..TARGET_EPISODES {
        va.episode().unwrap();
    }
    assert_eq!(va.episode_steps(0), GOLDEN_TARGET);
    assert_eq!(va.usage_shares(), GOLDEN_READING_SHARES);
    assert_eq!(va.unrecognized(), 0.0);
    va.step(1234).unwrap();
    assert_eq!(va.state(), GOLDEN_READING_STATE);
}

#[wasm_bindgen_test]
fn bad_reading_names_are_errors() {
    let trainer = SourceTrainer::new(1).unwrap();
    let source = trainer.freeze().unwrap();
    for [s, r, t] in [
        ["0", "none", "first"],
        ["zero", "seen", "first"],
        ["zero", "none", "last"],
    ] {
        assert!(Mc3dLearner::with_reading("value-addition-mean", &source, 1, s, r, t).is_err());
    }
    assert!(td_transfer_wasm::reading_names("order").is_err());
}

#[wasm_bindgen_test]
fn unknown_method_is_an_error() {
    let trainer = SourceTrainer::new(1).unwrap();
    let source = trainer.freeze().unwrap();
    assert!(Mc3dLearner::with_transfer("value-subtraction", &source, 1).is_err());
    let va = Mc3dLearner::with_transfer("q-value-reuse", &source, 1).unwrap();
    assert_eq!(va.method(), "q-value-reuse");
}

#[wasm_bindgen_test]
fn pool_description() {
    assert_eq!(pool_size(), 7);
    assert_eq!(mapping_kind(0), "intuitive");
    assert_eq!(mapping_kind(6), "not intuitive");
    assert_eq!(mapping_description(0), "x←x ẋ←ẋ | 0→0 W→L E→R S→– N→–");
    assert_eq!(derive_seed(1, 0), 0x08b4_fda8_c892_b50e);
}

/// Printed by the native `golden` test (`keepaway_golden`); the native
/// `keepaway_teams_play_the_labs_runs` checks the handles against the lab's runs.
const GOLDEN_KEEPAWAY_3V2: [u32; 12] = [41, 60, 62, 55, 33, 75, 46, 38, 40, 50, 68, 44];
const GOLDEN_KEEPAWAY_4V3_VA: [u32; 8] = [53, 56, 40, 54, 56, 50, 50, 65];

/// The same run under the soccer server's perception (`keepaway_golden("server")`;
/// the native `keepaway_teams_under_server_perception_play_the_labs_runs` checks the
/// handles under it against the lab's runs).
const GOLDEN_KEEPAWAY_SERVER_3V2: [u32; 12] = [66, 45, 26, 43, 28, 30, 45, 47, 39, 31, 45, 32];
const GOLDEN_KEEPAWAY_SERVER_4V3_VA: [u32; 8] = [49, 60, 45, 38, 56, 32, 43, 45];

#[wasm_bindgen_test]
fn keepaway_teams_give_the_native_episodes() {
    use td_transfer_wasm::KeepawayTeam;
    for (perception, golden_3v2, golden_4v3) in [
        ("full", GOLDEN_KEEPAWAY_3V2, GOLDEN_KEEPAWAY_4V3_VA),
        (
            "server",
            GOLDEN_KEEPAWAY_SERVER_3V2,
            GOLDEN_KEEPAWAY_SERVER_4V3_VA,
        ),
    ] {
        let mut source = KeepawayTeam::from_scratch(3, 2, 21, perception).unwrap();
        assert_eq!(source.perception(), perception);
        while source.episodes() < 12 {
            source.run(1000, 12 - source.episodes()).unwrap();
        }
        assert_eq!(source.episode_cycles(0), golden_3v2, "{perception}");
        let frozen = source.freeze().unwrap();
        let mut va = KeepawayTeam::with_value_addition(4, 3, &frozen, 22, perception).unwrap();
        while va.episodes() < 8 {
            va.run(1000, 8 - va.episodes()).unwrap();
        }
        assert_eq!(va.episode_cycles(0), golden_4v3, "{perception}");
        assert_eq!(va.frame().len(), 2 + 2 * 7);
    }
    assert!(KeepawayTeam::from_scratch(7, 2, 1, "full").is_err());
}

#[wasm_bindgen_test]
fn unknown_perception_names_are_errors_listing_the_valid_ones() {
    use td_transfer_wasm::KeepawayTeam;
    assert_eq!(td_transfer_wasm::perception_names(), ["full", "server"]);
    let source = KeepawayTeam::from_scratch(3, 2, 1, "full")
        .unwrap()
        .freeze()
        .unwrap();
    for bad in ["", "Server", "noisy"] {
        let errors = [
            KeepawayTeam::from_scratch(3, 2, 1, bad).unwrap_err(),
            KeepawayTeam::with_value_addition(4, 3, &source, 1, bad).unwrap_err(),
        ];
        for e in errors {
            // A JS Error's debug text is "Error: MESSAGE" and its stack.
            let text = format!("{:?}", wasm_bindgen::JsValue::from(e));
            assert!(
                text.contains(&format!("unknown perception {bad:?}"))
                    && text.contains("expected one of full, server"),
                "{text}"
            );
        }
    }
}
