//! Property test: over random tasks, seeds, start layouts and keeper policies, the keepaway
//! simulator keeps every object inside the physical limits of the server model it
//! implements (`td_transfer::keepaway::physics`), and every episode ends exactly when
//! the referee's rules say, as recomputed here from the positions after each cycle.
//!
//! # The limits
//! Per cycle every object moves by `move_body`: the acceleration is clipped, the velocity
//! `v` is clipped to `speed_max`, polar noise of length at most `rand · |v|` is added, the
//! object moves by the result and keeps it times `decay`; collisions then multiply the
//! velocity of a colliding object by −0.1. So the stored velocity `vel` satisfies
//! `|vel| / decay ≤ speed_max · (1 + rand)`: the speed limit of the server's rules with its
//! noise (ball 3.0 m/cycle · 1.05, player 1.05 m/cycle · 1.1). A move changes a position by
//! at most that, and the collision pass (at most 10 rounds) by at most the largest
//! half-overlap correction per round, `min_distance / 2 + 0.0005` m (0.3005 m for two
//! players, 0.1930 m for the ball and a player), so by at most 10 times that. The floating
//! point slack is a relative `1e-12`: each quantity passes through fewer than 20 roundings
//! of at most `2^-53` each.

use proptest::prelude::*;
use rand_core::SeedableRng;
use td_transfer::Xoshiro256PlusPlus;
use td_transfer::keepaway::physics::server::{
    BALL_DECAY, BALL_RAND, BALL_SIZE, BALL_SPEED_MAX, KICKABLE_AREA, PLAYER_DECAY, PLAYER_RAND,
    PLAYER_SIZE, PLAYER_SPEED_MAX,
};
use td_transfer::keepaway::physics::{Body, Player, Vec2};
use td_transfer::keepaway::state::{is_angle, state_len};
use td_transfer::keepaway::{
    EpisodeEnd, Keepaway, KeepawayConfig, KeeperPolicy, Perception, Step, TURNOVER_CYCLES,
};

const SLACK: f64 = 1.0 + 1e-12;

/// `(x, y, vx, vy, body direction)` of one object of a start layout (see [`Case::layout`]).
type LayoutEntry = (f64, f64, f64, f64, f64);

#[derive(Debug, Clone)]
struct Case {
    keepers: usize,
    takers: usize,
    length: f64,
    width: f64,
    policy: KeeperPolicy,
    perception: Perception,
    max_cycles: u32,
    seed: u64,
    episodes: usize,
    /// A start layout for the first episode instead of the framework's: unit-square
    /// coordinates scaled to the region (up to 2 m outside), velocities as fractions of
    /// the limits, any body direction.
    layout: Option<Vec<LayoutEntry>>,
}

fn case() -> impl Strategy<Value = Case> {
    (
        (2usize..=6).prop_flat_map(|k| (Just(k), 1..k)),
        prop_oneof![Just(25.0), 5.0f64..=100.0],
        prop_oneof![Just(None), (5.0f64..=100.0).prop_map(Some)],
        prop_oneof![
            Just(KeeperPolicy::Learning),
            Just(KeeperPolicy::Random),
            Just(KeeperPolicy::AlwaysHold),
            Just(KeeperPolicy::HandCoded)
        ],
        prop_oneof![Just(Perception::Full), Just(Perception::Server)],
        prop_oneof![1u32..=50, 51u32..=1000],
        any::<u64>(),
        1usize..=2,
        proptest::option::of(proptest::collection::vec(
            (
                -0.6f64..0.6,
                -0.6f64..0.6,
                -1.0f64..1.0,
                -1.0f64..1.0,
                -1.0e3f64..1.0e3,
            ),
            1 + 6 + 5,
        )),
    )
        .prop_map(
            |(
                (keepers, takers),
                length,
                width,
                policy,
                perception,
                max_cycles,
                seed,
                episodes,
                layout,
            )| Case {
                keepers,
                takers,
                length,
                width: width.unwrap_or(length),
                policy,
                perception,
                max_cycles,
                seed,
                episodes,
                layout,
            },
        )
}

/// A body from unit-square coordinates and velocity fractions (within `|vel| / decay ≤
/// speed_max · (1 + rand)`, so the limits hold from the start).
fn body(c: &Case, (x, y, vx, vy, _): LayoutEntry, vmax: f64) -> Body {
    let v = Vec2::new(vx, vy) * (vmax / 2f64.sqrt());
    Body {
        pos: Vec2::new(x * (c.length + 4.0) / 1.2, y * (c.width + 4.0) / 1.2),
        vel: v,
        accel: Vec2::default(),
    }
}

/// The largest stored speed and per-cycle displacement of an object.
struct Limits {
    vel: f64,
    step: f64,
}

const BALL: Limits = Limits {
    vel: BALL_SPEED_MAX * (1.0 + BALL_RAND) * BALL_DECAY,
    step: BALL_SPEED_MAX * (1.0 + BALL_RAND) + 10.0 * ((BALL_SIZE + PLAYER_SIZE) / 2.0 + 0.0005),
};

const PLAYER: Limits = Limits {
    vel: PLAYER_SPEED_MAX * (1.0 + PLAYER_RAND) * PLAYER_DECAY,
    step: PLAYER_SPEED_MAX * (1.0 + PLAYER_RAND) + 10.0 * (PLAYER_SIZE + 0.0005),
};

fn check_body(what: &str, now: &Body, before: &Body, lim: &Limits) -> Result<(), TestCaseError> {
    prop_assert!(
        now.pos.is_finite() && now.vel.is_finite(),
        "{what}: {now:?}"
    );
    prop_assert!(
        now.vel.norm() <= lim.vel * SLACK,
        "{what}: speed {} above {}",
        now.vel.norm(),
        lim.vel
    );
    let moved = now.pos.dist(before.pos);
    prop_assert!(
        moved <= lim.step * SLACK,
        "{what}: moved {moved} m in one cycle, limit {}",
        lim.step
    );
    Ok(())
}

fn check_angle(what: &str, p: &Player) -> Result<(), TestCaseError> {
    prop_assert!(
        p.angle > -180.0 && p.angle <= 180.0,
        "{what}: body direction {}",
        p.angle
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn objects_stay_within_physical_limits_and_episodes_end_by_the_rules(c in case()) {
        let config = KeepawayConfig {
            keepers: c.keepers,
            takers: c.takers,
            length: c.length,
            width: c.width,
            policy: c.policy,
            max_cycles: c.max_cycles,
            perception: c.perception,
        };
        let mut sim = Keepaway::new(config).unwrap();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(c.seed);
        let mut decide_rng = Xoshiro256PlusPlus::seed_from_u64(!c.seed);
        let (k, t) = (c.keepers, c.takers);
        let (hl, hw) = (c.length / 2.0, c.width / 2.0);
        for episode in 0..c.episodes {
            match (&c.layout, episode) {
                (Some(l), 0) => {
                    let players: Vec<Player> = l[1..1 + k + t]
                        .iter()
                        .map(|&p| Player {
                            body: body(&c, p, PLAYER.vel),
                            angle: p.4,
                        })
                        .collect();
                    sim.set_layout(&players[..k], &players[k..], body(&c, l[0], BALL.vel))
                        .unwrap();
                }
                _ => sim.reset(&mut rng),
            }
            let mut take = 0u32;
            let mut cycles = 0u32;
            let mut ball = *sim.ball();
            let mut players: Vec<Player> = sim.keepers().iter().chain(sim.takers()).copied().collect();
            for p in &players {
                check_angle("start", p)?;
            }
            let end = loop {
                prop_assert!(cycles < c.max_cycles, "no end after max_cycles");
                let step = sim.step(&mut rng).unwrap();
                if let Step::Decision { keeper, .. } = step {
                    prop_assert_eq!(c.policy, KeeperPolicy::Learning);
                    // The keeper can kick the ball as it perceives it.
                    let ball = match sim.world_model(true, keeper) {
                        Some(m) => m.ball().pos,
                        None => sim.ball().pos,
                    };
                    prop_assert!(sim.keepers()[keeper].body.pos.dist(ball) < KICKABLE_AREA);
                    let mut s = vec![f64::NAN; state_len(k, t)];
                    sim.state_vars(keeper, &mut s).unwrap();
                    for (i, &x) in s.iter().enumerate() {
                        prop_assert!(x.is_finite() && x >= 0.0, "state var {i} = {x}");
                        if is_angle(k, t, i) {
                            prop_assert!(x <= 180.0, "angle {i} = {x}");
                        }
                    }
                    let action = td_transfer::rng::uniform_below(&mut decide_rng, k as u64) as usize;
                    sim.decide(keeper, action).unwrap();
                    continue;
                }
                cycles += 1;
                prop_assert_eq!(sim.cycle(), cycles);
                check_body("ball", sim.ball(), &ball, &BALL)?;
                let now: Vec<Player> = sim.keepers().iter().chain(sim.takers()).copied().collect();
                for (i, (p, q)) in now.iter().zip(&players).enumerate() {
                    check_body(&format!("player {i}"), &p.body, &q.body, &PLAYER)?;
                    check_angle(&format!("player {i}"), p)?;
                }
                ball = *sim.ball();
                players = now;
                // The referee (KeepawayRef::analyse) recomputed from the positions.
                let b = ball.pos;
                let expected = if !(b.x.abs() < hl && b.y.abs() < hw) {
                    Some(EpisodeEnd::BallOut)
                } else if take >= TURNOVER_CYCLES {
                    Some(EpisodeEnd::Taken)
                } else {
                    let near = |p: &Player| p.body.pos.dist(b) < KICKABLE_AREA;
                    if players[k..].iter().any(near) {
                        take += 1;
                    } else if players[..k].iter().any(near) {
                        take = 0;
                    }
                    (cycles >= c.max_cycles).then_some(EpisodeEnd::TimeLimit)
                };
                prop_assert_eq!(sim.take_cycles(), take);
                match step {
                    Step::Ended(end) => {
                        prop_assert_eq!(Some(end), expected, "cycle {}", cycles);
                        break end;
                    }
                    Step::Cycle => prop_assert_eq!(expected, None, "cycle {}", cycles),
                    Step::Decision { .. } => unreachable!(),
                }
            };
            prop_assert_eq!(sim.ended(), Some(end));
            prop_assert!(sim.step(&mut rng).is_err(), "stepping a finished episode");
        }
    }
}
