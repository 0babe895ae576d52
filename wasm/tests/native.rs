//! Native checks that the handles run the std side's experiment exactly: same seed, same
//! episode lengths as `td_transfer_lab`'s `learn_with`, and the golden values that
//! `tests/web.rs` checks under wasm.
#![cfg(not(target_arch = "wasm32"))]

use td_transfer::episode::NoTransfer;
use td_transfer::keepaway::Perception;
use td_transfer::mountain_car::{MountainCar2D, MountainCar3D};
use td_transfer_lab::mountain_car::experiment::{self as mc_transfer, Settings as LabSettings};
use td_transfer_lab::mountain_car::run::{LearningRun, learn_with};
use td_transfer_wasm::{
    Mc3dLearner, SourceTrainer, agent_stream, derive_seed, engine, mapping_description,
};

/// The shared constants of the "same numbers" check (also in tests/web.rs).
const SOURCE_SEED: u64 = 7;
const SOURCE_EPISODES: u32 = 30;
const TARGET_SEED: u64 = 11;
const TARGET_EPISODES: u32 = 4;

/// Prints the golden values: `cargo test -p td-transfer-wasm --test native -- --nocapture golden`.
fn handle_run() -> (Vec<u32>, Vec<u32>, Vec<u32>, Vec<f64>) {
    let mut trainer = SourceTrainer::new(SOURCE_SEED).unwrap();
    let source_steps = trainer.train(SOURCE_EPISODES).unwrap();
    let source = trainer.freeze().unwrap();
    let mut plain = Mc3dLearner::no_transfer(TARGET_SEED).unwrap();
    let mut va = Mc3dLearner::with_transfer("value-addition-mean", &source, TARGET_SEED).unwrap();
    for _ in 0..TARGET_EPISODES {
        plain.episode().unwrap();
        va.episode().unwrap();
    }
    (
        source_steps,
        plain.episode_steps(0),
        va.episode_steps(0),
        va.usage_shares(),
    )
}

/// The car states after [`handle_run`]'s episodes plus 1234 more steps.
fn final_states() -> (Vec<f64>, Vec<f64>) {
    let mut trainer = SourceTrainer::new(SOURCE_SEED).unwrap();
    trainer.train(SOURCE_EPISODES).unwrap();
    let source = trainer.freeze().unwrap();
    let mut plain = Mc3dLearner::no_transfer(TARGET_SEED).unwrap();
    let mut va = Mc3dLearner::with_transfer("value-addition-mean", &source, TARGET_SEED).unwrap();
    plain.step(TARGET_EPISODES * 5000 + 1234).unwrap();
    va.step(TARGET_EPISODES * 5000 + 1234).unwrap();
    (plain.state(), va.state())
}

#[test]
fn golden() {
    let (source, plain, va, shares) = handle_run();
    println!(
        "source {source:?}\nno-transfer {plain:?}\nvalue-addition-mean {va:?}\nshares {shares:?}"
    );
    let (p, v) = final_states();
    println!("no-transfer state {p:?}\nvalue-addition-mean state {v:?}");
    println!("derive_seed(1, 0) = {:#x}", derive_seed(1, 0));
    let (source, va) = keepaway_golden("full");
    println!("keepaway 3v2 {source:?}\nkeepaway 4v3 value-addition-mean {va:?}");
    let (source, va) = keepaway_golden("server");
    println!("keepaway server 3v2 {source:?}\nkeepaway server 4v3 value-addition-mean {va:?}");
}

/// The Keepaway golden run of tests/web.rs under the perception named `perception`: 3v2
/// from scratch seeded 21 for 12 episodes, then 4v3 with Value-Addition from it seeded 22
/// for 8.
fn keepaway_golden(perception: &str) -> (Vec<u32>, Vec<u32>) {
    use td_transfer_wasm::KeepawayTeam;
    let mut source = KeepawayTeam::from_scratch(3, 2, 21, perception).unwrap();
    while source.episodes() < 12 {
        source.run(1000, 12 - source.episodes()).unwrap();
    }
    let frozen = source.freeze().unwrap();
    let mut va = KeepawayTeam::with_value_addition(4, 3, &frozen, 22, perception).unwrap();
    while va.episodes() < 8 {
        va.run(1000, 8 - va.episodes()).unwrap();
    }
    (source.episode_cycles(0), va.episode_cycles(0))
}

#[test]
fn handles_equal_learn_with() {
    let (source_steps, plain, va, _) = handle_run();
    let mut src_run = LearningRun::paper_mc2d(SOURCE_EPISODES as usize);
    let (_, r) = learn_with::<MountainCar2D, _>(&src_run, SOURCE_SEED, &mut NoTransfer).unwrap();
    assert_eq!(r.steps, source_steps);

    src_run.episodes = SOURCE_EPISODES as usize;
    let (frozen, lab_source_steps) = mc_transfer::train_source(&src_run, SOURCE_SEED).unwrap();
    let table = mc_transfer::source_table(&frozen).unwrap();
    assert_eq!(lab_source_steps, source_steps);
    let settings = LabSettings::paper(SOURCE_EPISODES as usize, TARGET_EPISODES as usize);
    let (lab_plain, _) =
        mc_transfer::run_agent(mc_transfer::AGENTS[0], &table, &settings, TARGET_SEED).unwrap();
    assert_eq!(lab_plain, plain);
    let (lab_va, usage) =
        mc_transfer::run_agent(mc_transfer::AGENTS[4], &table, &settings, TARGET_SEED).unwrap();
    assert_eq!(lab_va, va);
    assert!(usage.decisions > 0);
    let t = learn_with::<MountainCar3D, _>(
        &LearningRun::paper_mc3d(TARGET_EPISODES as usize),
        TARGET_SEED,
        &mut NoTransfer,
    )
    .unwrap();
    assert_eq!(t.1.steps, plain);
}

/// The non-default reading of the "same numbers" check (also in tests/web.rs).
const READING: [&str; 3] = ["negative-infinity", "visited", "random"];

/// [`handle_run`]'s Value-Addition (mean) learner under [`READING`]: its episodes, mapping
/// shares, decisions with no mapping recognized, and its state after 1234 more steps.
fn reading_run() -> (Vec<u32>, Vec<f64>, f64, Vec<f64>) {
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
    let (steps, shares, unrecognized) = (va.episode_steps(0), va.usage_shares(), va.unrecognized());
    va.step(1234).unwrap();
    (steps, shares, unrecognized, va.state())
}

#[test]
fn a_non_default_reading_equals_the_labs_run() {
    use td_transfer::reading::{BestStart, Reading, Recognition, Ties};
    let (steps, shares, unrecognized, state) = reading_run();
    println!(
        "reading {READING:?}: steps {steps:?}\nshares {shares:?}\nunrecognized {unrecognized}\nstate {state:?}"
    );
    let src_run = LearningRun::paper_mc2d(SOURCE_EPISODES as usize);
    let (frozen, _) = mc_transfer::train_source(&src_run, SOURCE_SEED).unwrap();
    let table = mc_transfer::source_table(&frozen).unwrap();
    let mut settings = LabSettings::paper(SOURCE_EPISODES as usize, TARGET_EPISODES as usize);
    settings.reading = Reading {
        start: BestStart::NegativeInfinity,
        recognition: Recognition::Visited,
        ties: Ties::Random,
    };
    let (lab_steps, usage) =
        mc_transfer::run_agent(mc_transfer::AGENTS[4], &table, &settings, TARGET_SEED).unwrap();
    assert_eq!(lab_steps, steps);
    let chosen: u64 = usage.chosen.iter().sum();
    assert_eq!(usage.decisions - chosen, unrecognized as u64);
    for (i, s) in shares.iter().enumerate() {
        assert_eq!(
            *s,
            usage.chosen[i] as f64 / usage.decisions as f64,
            "mapping {i}"
        );
    }
    // The reading changes the run: other shares than the default's.
    let (_, _, _, default_shares) = handle_run();
    assert_ne!(shares, default_shares);
}

#[test]
fn reading_names_are_the_cores_default_first() {
    let mut trainer = SourceTrainer::new(3).unwrap();
    trainer.train(1).unwrap();
    let source = trainer.freeze().unwrap();
    assert_eq!(
        td_transfer_wasm::reading_names("recognition").unwrap(),
        ["none", "in-source-bounds", "visited"]
    );
    assert_eq!(
        td_transfer_wasm::reading_names("start").unwrap(),
        ["negative-infinity", "zero"]
    );
    assert_eq!(
        td_transfer_wasm::reading_names("ties").unwrap(),
        ["first", "random"]
    );
    let plain = Mc3dLearner::with_transfer("value-addition-mean", &source, 1).unwrap();
    assert_eq!(plain.reading(), ["negative-infinity", "none", "first"]);
    assert_eq!(plain.unrecognized(), 0.0);
}

#[test]
fn stepping_in_chunks_equals_whole_episodes() {
    let mut trainer = SourceTrainer::new(3).unwrap();
    trainer.train(5).unwrap();
    let source = trainer.freeze().unwrap();
    let mut a = Mc3dLearner::with_transfer("value-addition-mean", &source, 5).unwrap();
    let mut b = Mc3dLearner::with_transfer("value-addition-mean", &source, 5).unwrap();
    let mut ended = 0;
    while ended < 2 {
        ended += a.step(777).unwrap();
    }
    b.episode().unwrap();
    b.episode().unwrap();
    assert_eq!(a.episode_steps(0)[..2], b.episode_steps(0)[..]);
    assert!(a.last_mapping() >= 0 && a.last_mapping() < 7);
    let total: f64 = a.usage_shares().iter().sum();
    assert!((total - 1.0).abs() < 1e-9);
}

#[test]
fn seeds_and_descriptions_match_the_experiment() {
    for t in [0, 1, 42, u64::MAX] {
        for k in 0..6 {
            assert_eq!(derive_seed(t, k), td_transfer::rng::derive_seed(t, k));
        }
    }
    assert_eq!(mapping_description(0), "x←x ẋ←ẋ | 0→0 W→L E→R S→– N→–");
    assert_eq!(mapping_description(6), "x←ẏ ẋ←x | 0→R W→0 E→– S→– N→L");
    assert_eq!(mapping_description(7), "");
}

#[test]
fn agent_streams_follow_the_experiments_agent_order() {
    for (k, m) in mc_transfer::AGENTS.iter().enumerate() {
        assert_eq!(
            agent_stream(m.name()).unwrap(),
            k as u64 + 1,
            "{}",
            m.name()
        );
    }
    assert_eq!(
        td_transfer_wasm::engine::AGENT_ORDER.len(),
        mc_transfer::AGENTS.len()
    );
}

#[test]
fn time_to_threshold_equals_the_experiments() {
    // Episode lengths of real runs (both learners of handle_run) and hand-made ones.
    let (_, plain, va, _) = handle_run();
    let mut made: Vec<u32> = (0..60).map(|i| 5000 - 80 * i).collect();
    made.extend([250, 250, 250, 250, 250, 250, 250, 250, 250, 250]);
    for steps in [plain, va, made, vec![], vec![300; 9], vec![300; 10]] {
        for threshold in [
            4000.0, 3000.0, 2000.0, 1000.0, 750.0, 500.0, 400.0, 300.0, 299.9,
        ] {
            assert_eq!(
                engine::time_to_threshold(&steps, threshold, engine::THRESHOLD_WINDOW),
                mc_transfer::time_to_threshold(&steps, threshold, mc_transfer::THRESHOLD_WINDOW),
                "{steps:?} {threshold}"
            );
        }
    }
    assert_eq!(engine::THRESHOLD_WINDOW, mc_transfer::THRESHOLD_WINDOW);
    let mut l = Mc3dLearner::no_transfer(1).unwrap();
    assert!(l.time_to_threshold(1000.0).unwrap().is_empty());
    l.episode().unwrap();
    assert!(
        l.time_to_threshold(1e9).unwrap().is_empty(),
        "one episode is no window of 10"
    );
}

#[test]
fn keepaway_teams_play_the_labs_runs() {
    use td_transfer::keepaway::KeepawayConfig;
    use td_transfer::transfer::{Criterion, TransferMethod};
    use td_transfer_lab::keepaway::run as lab;
    use td_transfer_wasm::KeepawayTeam;

    let play = |team: &mut KeepawayTeam, episodes: u32| {
        let mut ended = 0;
        while ended < episodes {
            ended += team.run(1000, episodes - ended).unwrap();
        }
        team.episode_cycles(0)
    };
    // From scratch: the same episodes as learning_run.
    let mut source = KeepawayTeam::from_scratch(3, 2, 21, "full").unwrap();
    let cycles = play(&mut source, 40);
    let (eps, agents) = lab::train(KeepawayConfig::new(3, 2), 40, 21).unwrap();
    assert_eq!(cycles, eps.iter().map(|e| e.cycles).collect::<Vec<_>>());

    // Value-Addition (mean) on 4v3 from that source: the same episodes as transfer_run.
    let frozen = lab::freeze(&agents, 3, 2, None).unwrap();
    let mut va =
        KeepawayTeam::with_value_addition(4, 3, &source.freeze().unwrap(), 22, "full").unwrap();
    let cycles = play(&mut va, 25);
    let lab_eps = lab::transfer_run(
        KeepawayConfig::new(4, 3),
        &frozen,
        (3, 2),
        TransferMethod::ValueAddition(Criterion::MeanQ),
        25,
        22,
    )
    .unwrap();
    assert_eq!(cycles, lab_eps.iter().map(|e| e.cycles).collect::<Vec<_>>());

    // The highlighted players: the holder and 2 teammates of 4 keepers, 2 of 3 takers.
    va.run(1, 0).unwrap();
    while va.kept_keepers().is_empty() {
        va.run(1, 0).unwrap();
    }
    let (k, t) = (va.kept_keepers(), va.kept_takers());
    assert_eq!((k.len(), t.len()), (3, 2), "{k:?} {t:?}");
    assert!(k.iter().all(|&i| i < 4) && t.iter().all(|&i| i < 3));
    assert!(k[1..].iter().all(|&i| i != k[0]) && k[1] != k[2] && t[0] != t[1]);
    let plain = KeepawayTeam::from_scratch(4, 3, 22, "full").unwrap();
    assert!(plain.kept_keepers().is_empty());
    assert!(td_transfer_wasm::keepaway::Team::new(7, 2, Perception::Full, 1, None).is_err());
}

#[test]
fn keepaway_teams_under_server_perception_play_the_labs_runs() {
    use td_transfer::keepaway::KeepawayConfig;
    use td_transfer::transfer::{Criterion, TransferMethod};
    use td_transfer_lab::keepaway::run as lab;
    use td_transfer_wasm::KeepawayTeam;

    let play = |team: &mut KeepawayTeam, episodes: u32| {
        let mut ended = 0;
        while ended < episodes {
            ended += team.run(1000, episodes - ended).unwrap();
        }
        team.episode_cycles(0)
    };
    let server = KeepawayConfig::new(3, 2).with_perception(Perception::Server);
    let mut source = KeepawayTeam::from_scratch(3, 2, 21, "server").unwrap();
    assert_eq!(source.perception(), "server");
    let cycles = play(&mut source, 30);
    let (eps, agents) = lab::train(server, 30, 21).unwrap();
    assert_eq!(cycles, eps.iter().map(|e| e.cycles).collect::<Vec<_>>());
    // The model changes the episodes: this is not the Full run again.
    let mut full = KeepawayTeam::from_scratch(3, 2, 21, "full").unwrap();
    assert_eq!(full.perception(), "full");
    assert_ne!(play(&mut full, 30), cycles);

    let frozen = lab::freeze(&agents, 3, 2, None).unwrap();
    let mut va =
        KeepawayTeam::with_value_addition(4, 3, &source.freeze().unwrap(), 22, "server").unwrap();
    let cycles = play(&mut va, 15);
    let lab_eps = lab::transfer_run(
        KeepawayConfig::new(4, 3).with_perception(Perception::Server),
        &frozen,
        (3, 2),
        TransferMethod::ValueAddition(Criterion::MeanQ),
        15,
        22,
    )
    .unwrap();
    assert_eq!(cycles, lab_eps.iter().map(|e| e.cycles).collect::<Vec<_>>());

    // The highlighted players come from the holder's estimates: still the holder, 2 other
    // keepers and 2 takers, each once.
    va.run(1, 0).unwrap();
    while va.kept_keepers().is_empty() {
        va.run(1, 0).unwrap();
    }
    let (k, t) = (va.kept_keepers(), va.kept_takers());
    assert_eq!((k.len(), t.len()), (3, 2), "{k:?} {t:?}");
    assert!(k.iter().all(|&i| i < 4) && t.iter().all(|&i| i < 3));
    assert!(k[1..].iter().all(|&i| i != k[0]) && k[1] != k[2] && t[0] != t[1]);
}

#[test]
fn perception_names_are_the_cores_default_first() {
    let names = td_transfer_wasm::perception_names();
    assert_eq!(names, ["full", "server"]);
    assert_eq!(names[0], Perception::default().name());
    assert_eq!(names.len(), Perception::ALL.len());
    for n in &names {
        assert_eq!(Perception::from_name(n).unwrap().name(), n);
    }
}
