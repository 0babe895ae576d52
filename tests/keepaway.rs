//! Keepaway simulator: determinism, referee, start layout, skills, state variables,
//! mappings, bad input and a learning smoke test.

use rand_core::SeedableRng;
use td_transfer::keepaway::mapping::{mapping_count, mapping_pool, nearest_agents};
use td_transfer::keepaway::physics::{Body, Player, Vec2};
use td_transfer::keepaway::skills::{View, get_open_point, in_cone};
use td_transfer::keepaway::state::hand_coded_action;
use td_transfer::keepaway::{EpisodeEnd, Keepaway, KeepawayConfig, KeeperPolicy, Step};
use td_transfer::mapping::StateMapping;
use td_transfer::{Error, Xoshiro256PlusPlus};
use td_transfer_lab::keepaway::run::{DurationStats, learning_run, measure_policy};

fn player(x: f64, y: f64, angle: f64) -> Player {
    Player {
        body: Body {
            pos: Vec2::new(x, y),
            ..Body::default()
        },
        angle,
    }
}

fn ball_at(x: f64, y: f64, vx: f64, vy: f64) -> Body {
    Body {
        pos: Vec2::new(x, y),
        vel: Vec2::new(vx, vy),
        ..Body::default()
    }
}

#[test]
fn same_seed_same_episodes() {
    let cfg = KeepawayConfig::new(4, 3);
    for policy in [KeeperPolicy::Random, KeeperPolicy::HandCoded] {
        let a = measure_policy(cfg, policy, 40, 7).unwrap();
        let b = measure_policy(cfg, policy, 40, 7).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, measure_policy(cfg, policy, 40, 8).unwrap());
    }
    let a = learning_run(KeepawayConfig::new(3, 2), 30, 3).unwrap();
    assert_eq!(a, learning_run(KeepawayConfig::new(3, 2), 30, 3).unwrap());
}

#[test]
fn start_layout_follows_the_referee() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    for (k, t) in [(3, 2), (6, 5)] {
        let mut sim = Keepaway::new(KeepawayConfig::new(k, t)).unwrap();
        for _ in 0..20 {
            sim.reset(&mut rng);
            let h = 12.5;
            let within = |p: Vec2, cx: f64, cy: f64, r: f64| {
                (p.x - cx).abs() <= r + 1e-12 && (p.y - cy).abs() <= r + 1e-12
            };
            let mut corners = [0; 3];
            let mut centre = 0;
            for p in sim.keepers() {
                let q = p.body.pos;
                assert_eq!(p.body.vel, Vec2::default());
                if within(q, -h + 1.5, -h + 1.5, 1.5) {
                    corners[0] += 1;
                } else if within(q, h - 1.5, -h + 1.5, 1.5) {
                    corners[1] += 1;
                } else if within(q, h - 1.5, h - 1.5, 1.5) {
                    corners[2] += 1;
                } else {
                    assert!(within(q, 0.0, 0.0, 1.0), "{q:?}");
                    centre += 1;
                }
            }
            assert_eq!(corners, [1, 1, 1]);
            assert_eq!(centre, k - 3);
            for p in sim.takers() {
                assert!(within(p.body.pos, -h + 1.5, h - 1.5, 1.5));
            }
            assert_eq!(sim.ball().pos, Vec2::new(-h + 4.0, -h + 4.0));
            assert_eq!(sim.ball().vel, Vec2::default());
        }
    }
}

#[test]
fn ball_out_ends_the_episode() {
    let mut sim =
        Keepaway::new(KeepawayConfig::new(2, 1).with_policy(KeeperPolicy::AlwaysHold)).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let keepers = [player(0.0, 0.0, 0.0), player(-5.0, 5.0, 0.0)];
    let takers = [player(-10.0, -10.0, 0.0)];
    sim.set_layout(&keepers, &takers, ball_at(11.5, 0.0, 2.5, 0.0))
        .unwrap();
    assert_eq!(
        sim.step(&mut rng).unwrap(),
        Step::Ended(EpisodeEnd::BallOut)
    );
    assert_eq!(sim.cycle(), 1);
    assert!(matches!(
        sim.step(&mut rng),
        Err(Error::EpisodeState { .. })
    ));
}

#[test]
fn a_taker_holding_the_ball_for_four_cycles_takes_it() {
    let mut sim =
        Keepaway::new(KeepawayConfig::new(2, 1).with_policy(KeeperPolicy::AlwaysHold)).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let keepers = [player(8.0, 8.0, 0.0), player(-8.0, 8.0, 0.0)];
    let takers = [player(0.0, 0.0, 0.0)];
    sim.set_layout(&keepers, &takers, ball_at(0.5, 0.0, 0.0, 0.0))
        .unwrap();
    let mut steps = 0;
    let end = loop {
        steps += 1;
        match sim.step(&mut rng).unwrap() {
            Step::Ended(e) => break e,
            _ => assert!(sim.take_cycles() <= 4),
        }
    };
    assert_eq!(end, EpisodeEnd::Taken);
    assert_eq!(steps, 5, "counted on cycles 1-4, declared on cycle 5");
}

#[test]
fn a_pass_reaches_its_teammate() {
    let mut sim = Keepaway::new(KeepawayConfig::new(2, 1).with_region(25.0)).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    let keepers = [player(-5.0, 0.0, 0.0), player(5.0, 0.0, 180.0)];
    let takers = [player(-10.0, 10.0, 0.0)];
    sim.set_layout(&keepers, &takers, ball_at(-4.4, 0.0, 0.0, 0.0))
        .unwrap();
    assert_eq!(
        sim.step(&mut rng).unwrap(),
        Step::Decision {
            keeper: 0,
            since_last: None
        }
    );
    assert!(matches!(sim.decide(0, 2), Err(Error::UnknownAction { .. })));
    assert!(sim.decide(1, 1).is_err(), "keeper 1 has no ball");
    sim.decide(0, 1).unwrap();
    let next = loop {
        match sim.step(&mut rng).unwrap() {
            Step::Decision { keeper, .. } => break keeper,
            Step::Ended(e) => panic!("episode ended ({e:?}) before the pass arrived"),
            Step::Cycle => assert!(sim.cycle() < 40),
        }
    };
    assert_eq!(next, 1);
    assert!(sim.cycle() >= 5);
}

#[test]
fn get_open_avoids_a_covered_lane() {
    let ball = ball_at(-7.0, -7.0, 0.0, 0.0);
    let keepers = [player(-7.0, -7.5, 0.0), player(0.0, -5.0, 0.0)];
    let half = Vec2::new(10.0, 10.0);
    let free = View {
        ball: &ball,
        keepers: &keepers,
        takers: &[],
        half,
    };
    let from = ball.pos;
    assert_eq!(get_open_point(&free, 1, from), Vec2::new(7.0, 7.0));
    let takers = [player(1.0, 1.0, 0.0)];
    let covered = View {
        takers: &takers,
        ..free
    };
    assert!(in_cone(from, Vec2::new(7.0, 7.0), takers[0].body.pos));
    let p = get_open_point(&covered, 1, from);
    assert_ne!(p, Vec2::new(7.0, 7.0));
    assert!(!in_cone(from, p, takers[0].body.pos));
}

#[test]
fn state_variables_of_a_hand_built_position() {
    let mut sim = Keepaway::new(KeepawayConfig::new(3, 2)).unwrap();
    let keepers = [
        player(-6.0, 0.0, 0.0),
        player(0.0, 0.0, 0.0),
        player(3.0, 4.0, 0.0),
    ];
    let takers = [player(4.0, 0.0, 0.0), player(0.0, 2.0, 0.0)];
    sim.set_layout(&keepers, &takers, ball_at(0.5, 0.0, 0.0, 0.0))
        .unwrap();
    let mut s = [0.0; 13];
    sim.state_vars(1, &mut s).unwrap();
    let a = |x: f64, y: f64| (x * x + y * y).sqrt();
    let expected = [
        0.0,
        5.0,
        6.0,
        2.0,
        4.0,
        5.0,
        6.0,
        2.0,
        4.0,
        a(3.0, 2.0),
        a(6.0, 2.0),
        90.0 - 4f64.atan2(3.0).to_degrees(),
        90.0,
    ];
    for (i, (x, e)) in s.iter().zip(expected).enumerate() {
        assert!((x - e).abs() < 1e-9, "variable {i}: {x} vs {e}");
    }
    // Hand-coded: the nearest taker is 2 m away; pass to K3 scores 4·6.32 + 90 > 90.
    assert_eq!(hand_coded_action(3, 2, &s).unwrap(), 2);
    let mut pos = [0.0; 10];
    sim.positions(1, &mut pos).unwrap();
    assert_eq!(pos, [0.0, 0.0, 3.0, 4.0, -6.0, 0.0, 0.0, 2.0, 4.0, 0.0]);
    let mut frame = vec![0.0; sim.frame_len()];
    sim.write_frame(&mut frame).unwrap();
    assert_eq!(frame.len(), 19);
    assert_eq!(frame[..7], [0.5, 0.0, 0.0, 0.0, -6.0, 0.0, 0.0]);
    assert_eq!(frame[16..], [0.0, 2.0, 0.0]);
    assert!(sim.write_frame(&mut frame[..18]).is_err());
    // The 3v2 → 3v2 nearest-agents mapping recomputes the same state from positions.
    let na = nearest_agents((3, 2), (3, 2)).unwrap();
    let mut mapped = [0.0; 13];
    na.state.map_state(&pos, &mut mapped).unwrap();
    assert_eq!(mapped, s);
    assert!(sim.state_vars(3, &mut s).is_err());
    assert!(sim.state_vars(0, &mut s[..12]).is_err());
}

#[test]
fn mapping_counts_and_actions() {
    for (target, source, n) in [
        ((4, 3), (3, 2), 9),
        ((6, 5), (3, 2), 100),
        ((6, 5), (5, 4), 25),
        ((6, 5), (4, 3), 100),
    ] {
        assert_eq!(mapping_count(target, source).unwrap(), n);
        let pool = mapping_pool(target, source).unwrap();
        assert_eq!(pool.len(), n);
        assert_eq!(pool[0], nearest_agents(target, source).unwrap());
        for m in &pool {
            assert_eq!(m.state.target_len(), 2 * (target.0 + target.1));
            assert_eq!(m.state.source_len(), 4 * source.0 + 2 * source.1 - 3);
            assert_eq!(m.action.source_action(0), Some(0));
            for (j, r) in m.state.teammates().enumerate() {
                assert_eq!(m.action.source_action(r), Some(j + 1));
            }
            assert!(m.action.is_injective());
        }
        for (i, a) in pool.iter().enumerate() {
            for b in &pool[i + 1..] {
                assert_ne!(a.state, b.state);
            }
        }
    }
    assert!(mapping_count((3, 2), (4, 3)).is_err());
    assert!(mapping_count((7, 2), (3, 2)).is_err());
    // 4v3 → 3v2, keeping teammates 2 and 3 and takers 1 and 3 (ranks 1, 2 and 0, 2).
    let pool = mapping_pool((4, 3), (3, 2)).unwrap();
    let m = pool
        .iter()
        .find(|m| m.state.teammates().eq([2, 3]) && m.state.takers().eq([0, 2]))
        .unwrap();
    assert_eq!(m.action.source_action(1), None);
    assert_eq!(m.action.source_action(2), Some(1));
    assert_eq!(m.action.source_action(3), Some(2));
    let mut sim = Keepaway::new(KeepawayConfig::new(4, 3)).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    sim.reset(&mut rng);
    let mut pos = [0.0; 14];
    sim.positions(0, &mut pos).unwrap();
    let mut src = [0.0; 13];
    m.state.map_state(&pos, &mut src).unwrap();
    let mut small = Keepaway::new(KeepawayConfig::new(3, 2)).unwrap();
    let pick = |i: usize| player(pos[2 * i], pos[2 * i + 1], 0.0);
    small
        .set_layout(
            &[pick(0), pick(2), pick(3)],
            &[pick(4), pick(6)],
            *sim.ball(),
        )
        .unwrap();
    let mut direct = [0.0; 13];
    small.state_vars(0, &mut direct).unwrap();
    assert_eq!(src, direct);
    assert!(m.state.map_state(&pos[..13], &mut src).is_err());
}

#[test]
fn bad_input_is_an_error() {
    assert!(Keepaway::new(KeepawayConfig::new(7, 2)).is_err());
    assert!(Keepaway::new(KeepawayConfig::new(3, 0)).is_err());
    assert!(Keepaway::new(KeepawayConfig::new(3, 2).with_region(f64::NAN)).is_err());
    let mut sim = Keepaway::new(KeepawayConfig::new(2, 1)).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    assert!(sim.step(&mut rng).is_err(), "no episode before reset");
    let k = [player(0.0, 0.0, 0.0), player(f64::NAN, 0.0, 0.0)];
    assert!(matches!(
        sim.set_layout(&k, &[player(1.0, 1.0, 0.0)], ball_at(0.0, 0.0, 0.0, 0.0)),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        sim.set_layout(&k[..1], &[], ball_at(0.0, 0.0, 0.0, 0.0)),
        Err(Error::LengthMismatch { .. })
    ));
    assert!(hand_coded_action(3, 2, &[0.0; 12]).is_err());
}

#[test]
fn learning_keepers_beat_random_keepers() {
    let cfg = KeepawayConfig::new(3, 2).with_region(20.0);
    let random = DurationStats::of(&measure_policy(cfg, KeeperPolicy::Random, 300, 11).unwrap());
    let eps = learning_run(cfg, 900, 11).unwrap();
    let late = DurationStats::of(&eps[600..]);
    assert!(
        late.mean_seconds > random.mean_seconds + 0.5,
        "learned {:.2} s vs random {:.2} s",
        late.mean_seconds,
        random.mean_seconds
    );
}

#[test]
fn reduced_transfer_run_is_deterministic_and_uses_the_source() {
    use td_transfer::transfer::{Criterion, TransferMethod};
    use td_transfer_lab::keepaway::run::{freeze, train, transfer_run};
    let (_, source) = train(KeepawayConfig::new(3, 2), 150, 4).unwrap();
    let frozen = freeze(&source, 3, 2, None).unwrap();
    let va = TransferMethod::ValueAddition(Criterion::MeanQ);
    let run = |m| transfer_run(KeepawayConfig::new(4, 3), &frozen, (3, 2), m, 60, 4).unwrap();
    let a = run(va);
    assert_eq!(a.len(), 60);
    assert_eq!(a, run(va));
    assert_ne!(a, run(TransferMethod::NoTransfer));
}

#[test]
fn same_seed_same_positions_cycle_by_cycle() {
    let cfg = KeepawayConfig::new(6, 5).with_policy(KeeperPolicy::HandCoded);
    let (mut a, mut b) = (Keepaway::new(cfg).unwrap(), Keepaway::new(cfg).unwrap());
    let (mut ra, mut rb) = (
        Xoshiro256PlusPlus::seed_from_u64(21),
        Xoshiro256PlusPlus::seed_from_u64(21),
    );
    a.reset(&mut ra);
    b.reset(&mut rb);
    for _ in 0..300 {
        let (sa, sb) = (a.step(&mut ra).unwrap(), b.step(&mut rb).unwrap());
        assert_eq!(sa, sb);
        assert_eq!(a.ball(), b.ball());
        assert_eq!(a.keepers(), b.keepers());
        assert_eq!(a.takers(), b.takers());
        if let Step::Ended(_) = sa {
            a.reset(&mut ra);
            b.reset(&mut rb);
        }
    }
}
