//! Long runs, ignored by default: 10^8 MC3D Sarsa(λ) steps and 10^6 keepaway episodes
//! without a panic, with finite weights, traces within their bound and a flat resident
//! set. Figures of the last real run are in `docs/hardening.md` ("Long runs").
//!
//! Run each alone, in release, so that no other test shares the process's memory:
//!
//! ```text
//! cargo test --release --test long_runs -- --ignored --nocapture --test-threads=1 mc3d
//! cargo test --release --test long_runs -- --ignored --nocapture --test-threads=1 keepaway_hand_coded
//! cargo test --release --test long_runs -- --ignored --nocapture --test-threads=1 keepaway_learning
//! ```
//!
//! `LONG_MC3D_STEPS`, `LONG_KEEPAWAY_EPISODES` and `LONG_KEEPAWAY_LEARNING_EPISODES`
//! override the lengths (defaults 10^8, 10^6 and 10^5).
//!
//! # The memory bound
//! Nothing in the loops allocates: the weight tables and trace maps are allocated and
//! written in full (so every page is resident) before the first step, and the
//! simulators, tile coders and learners keep fixed-size state. What can still grow is the
//! test harness's own state (the `eprintln!` of the progress lines, which is unbuffered)
//! and the allocator's bookkeeping, a few pages. The tests take the resident set after a
//! warm-up (the first 1 % of the run) and require every later reading to stay within
//! [`RSS_SLACK_BYTES`] of it; a leak of even one byte per step (10^8 bytes) or of one
//! small allocation per episode (10^6 × 16 bytes or more) breaks the bound.

use rand_core::SeedableRng;
use std::time::Instant;
use td_transfer::keepaway::learn::{KeepawayTiles, run_episode};
use td_transfer::keepaway::physics::server::{BALL_SPEED_MAX, PLAYER_SPEED_MAX};
use td_transfer::keepaway::{EpisodeEnd, Keepaway, KeepawayConfig, KeeperPolicy};
use td_transfer::mountain_car::MountainCar3D;
use td_transfer::tiles::{HashedTiles, JointTiling};
use td_transfer::traces::{Traces, trace_lifetime};
use td_transfer::{Observation, SarsaLambda, Xoshiro256PlusPlus};
use td_transfer_lab::keepaway::run::{TABLE_BITS, fixed_policy_episode, keeper_agents};
use td_transfer_lab::mountain_car::run::LearningRun;

/// The most the resident set may grow after the warm-up: 1 MiB (256 pages).
const RSS_SLACK_BYTES: u64 = 1 << 20;

/// The page size of x86_64 and aarch64 Linux, in bytes (`/proc/self/statm` counts pages).
const PAGE_BYTES: u64 = 4096;

/// The resident set of this process, in bytes (`/proc/self/statm`, second field).
fn rss_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("/proc/self/statm");
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .expect("statm's resident field");
    pages * PAGE_BYTES
}

fn env_or(name: &str, default: u64) -> u64 {
    std::env::var(name).map_or(default, |s| s.parse().expect(name))
}

/// Tracks the resident set: the reading at the end of the warm-up and the largest since.
struct RssWatch {
    start: u64,
    warm: Option<u64>,
    max_after_warm: u64,
}

impl RssWatch {
    fn new() -> Self {
        Self {
            start: rss_bytes(),
            warm: None,
            max_after_warm: 0,
        }
    }

    /// Reads the resident set; `warmed_up` says whether the warm-up is over.
    fn sample(&mut self, warmed_up: bool) -> u64 {
        let now = rss_bytes();
        if warmed_up {
            let warm = *self.warm.get_or_insert(now);
            self.max_after_warm = self.max_after_warm.max(now);
            assert!(
                now <= warm + RSS_SLACK_BYTES,
                "resident set grew from {warm} to {now} bytes after the warm-up"
            );
        }
        now
    }
}

const CAP: usize = 2048;

/// 10^8 steps of the paper's MC3D learner (14 tilings of the 4-D state, 2^20 hashed
/// weights, α = 0.2, λ = 0.95, ε = 0.5 decayed ×0.99 per episode, 5000-step limit) with
/// the lazy Sarsa(λ): no error, every weight finite, at most `L · 14` live traces
/// (`L = 90` the trace lifetime), resident set flat.
#[test]
#[ignore = "long run: about 10^8 steps, see the module docs for the command"]
fn mc3d_1e8_steps() {
    let total = env_or("LONG_MC3D_STEPS", 100_000_000);
    let settings = LearningRun::paper_mc3d(1);
    let config = settings.config;
    let n = config.tiles_per_action;
    let lifetime = trace_lifetime(config.gamma * config.lambda, config.min_trace).unwrap();
    let trace_bound = lifetime * n;
    let size = 1usize << 20;
    let mut agent: SarsaLambda<Vec<f64>, Vec<u32>, CAP> =
        SarsaLambda::new(config, vec![0.0; size], vec![0; size]).unwrap();
    let tiling = JointTiling::new(14).unwrap();
    let mut hashed = HashedTiles::new(20).unwrap();
    let mut env = MountainCar3D::new(settings.max_steps).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(20261212);
    let mut features = [0u32; 5 * 14];
    let mut watch = RssWatch::new();
    let warm_up = total / 100;
    let clock = Instant::now();
    let (mut steps, mut episodes, mut goals) = (0u64, 0u64, 0u64);
    let (mut max_live, mut max_w) = (0usize, 0.0f64);
    let mut next_check = 0u64;
    while steps < total {
        let s = env.reset();
        tiling
            .action_tiles(
                &mut hashed,
                &MountainCar3D::tile_inputs(s),
                5,
                &mut features,
            )
            .unwrap();
        let mut action = agent
            .start_episode(Observation::new(&features), &mut rng)
            .unwrap();
        loop {
            let t = env.step(action).unwrap();
            steps += 1;
            if t.terminated {
                agent.end_episode(t.reward).unwrap();
                goals += 1;
                break;
            }
            tiling
                .action_tiles(
                    &mut hashed,
                    &MountainCar3D::tile_inputs(t.observation),
                    5,
                    &mut features,
                )
                .unwrap();
            let obs = Observation::new(&features);
            if t.truncated {
                agent.truncate_episode(t.reward, 1, obs, &mut rng).unwrap();
                break;
            }
            action = agent.step(t.reward, 1, obs, &mut rng).unwrap();
            max_live = max_live.max(agent.traces().live());
        }
        episodes += 1;
        assert!(agent.traces().live() <= trace_bound);
        assert_eq!(agent.traces().evictions(), 0);
        if steps >= next_check || steps >= total {
            // Between episodes the lazy learner's weights hold every update.
            let w = agent.q_function().weights();
            assert!(w.iter().all(|x| x.is_finite()), "a weight is not finite");
            max_w = w.iter().fold(max_w, |m, x| m.max(x.abs()));
            let (lo, hi) = w
                .iter()
                .fold((0.0f64, 0.0f64), |(lo, hi), &x| (lo.min(x), hi.max(x)));
            let large = w.iter().filter(|x| x.abs() > 100.0).count();
            let rss = watch.sample(steps >= warm_up);
            eprintln!(
                "{steps} steps, {episodes} episodes ({goals} reached the goal), {:.1} s, \
                 max |w| {max_w:.3} (now: min {lo:.3}, max {hi:.3}, {large} above 100 in \
                 magnitude), max live traces {max_live} (bound {trace_bound}), RSS {} KiB",
                clock.elapsed().as_secs_f64(),
                rss / 1024
            );
            next_check += total / 20;
        }
    }
    let wall = clock.elapsed().as_secs_f64();
    assert!(max_live <= trace_bound);
    eprintln!(
        "MC3D lazy Sarsa(λ): {steps} steps, {episodes} episodes, {wall:.1} s wall \
         ({:.3} µs/step), max |w| = {max_w:.4}, max live traces {max_live} ≤ {trace_bound}, \
         RSS start {} KiB, after warm-up {} KiB, max after warm-up {} KiB, end {} KiB",
        wall * 1e6 / steps as f64,
        watch.start / 1024,
        watch.warm.unwrap_or(0) / 1024,
        watch.max_after_warm / 1024,
        rss_bytes() / 1024
    );
}

/// Checks the physical limits of every object after a finished episode (the tight,
/// per-cycle version is `tests/prop_keepaway.rs`).
fn check_end_state(sim: &Keepaway) {
    let ball = sim.ball();
    assert!(ball.pos.is_finite() && ball.vel.is_finite());
    // Stored velocities are after the decay: |v| ≤ speed_max · (1 + rand) · decay.
    assert!(ball.vel.norm() <= BALL_SPEED_MAX * 1.05 * 0.94 * (1.0 + 1e-12));
    for p in sim.keepers().iter().chain(sim.takers()) {
        assert!(p.body.pos.is_finite() && p.angle.is_finite());
        assert!(p.body.vel.norm() <= PLAYER_SPEED_MAX * 1.1 * 0.4 * (1.0 + 1e-12));
    }
}

/// 10^6 episodes of 4v3 keepaway with hand-coded keepers on the paper's 25 × 25 m region:
/// no error, every episode ends by a referee rule, resident set flat.
#[test]
#[ignore = "long run: 10^6 keepaway episodes, see the module docs for the command"]
fn keepaway_hand_coded_1e6_episodes() {
    let total = env_or("LONG_KEEPAWAY_EPISODES", 1_000_000);
    let config = KeepawayConfig::new(4, 3).with_policy(KeeperPolicy::HandCoded);
    let mut sim = Keepaway::new(config).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(41);
    let mut watch = RssWatch::new();
    let clock = Instant::now();
    let (mut cycles, mut ends) = (0u64, [0u64; 3]);
    for e in 1..=total {
        let ep = fixed_policy_episode(&mut sim, &mut rng).unwrap();
        assert!(ep.cycles >= 1 && ep.cycles <= config.max_cycles);
        assert_eq!(sim.ended(), Some(ep.end));
        check_end_state(&sim);
        cycles += u64::from(ep.cycles);
        ends[end_index(ep.end)] += 1;
        if e % (total / 20).max(1) == 0 || e == total {
            let rss = watch.sample(e >= total / 100);
            eprintln!(
                "{e} episodes, {:.1} sim-s, {:.1} s wall, RSS {} KiB",
                cycles as f64 / 10.0,
                clock.elapsed().as_secs_f64(),
                rss / 1024
            );
        }
    }
    report_keepaway("hand-coded 4v3", total, cycles, ends, clock, &watch);
}

fn end_index(end: EpisodeEnd) -> usize {
    match end {
        EpisodeEnd::BallOut => 0,
        EpisodeEnd::Taken => 1,
        EpisodeEnd::TimeLimit => 2,
    }
}

fn report_keepaway(
    what: &str,
    total: u64,
    cycles: u64,
    ends: [u64; 3],
    clock: Instant,
    watch: &RssWatch,
) {
    let wall = clock.elapsed().as_secs_f64();
    let [out, taken, limit] = ends;
    eprintln!(
        "keepaway {what}: {total} episodes, {:.0} sim-s (mean {:.2} s), {wall:.1} s wall \
         ({:.0} sim-s per wall-s); ends: {out} ball out, {taken} taken, {limit} time limit; \
         RSS start {} KiB, after warm-up {} KiB, max after warm-up {} KiB, end {} KiB",
        cycles as f64 / 10.0,
        cycles as f64 / 10.0 / total as f64,
        cycles as f64 / 10.0 / wall,
        watch.start / 1024,
        watch.warm.unwrap_or(0) / 1024,
        watch.max_after_warm / 1024,
        rss_bytes() / 1024
    );
}

/// 10^5 episodes (default) of 4v3 keepaway with four learning Sarsa keepers
/// ([`keeper_agents`], 2^18 weights each): no error, every weight finite, resident set
/// flat.
#[test]
#[ignore = "long run: 10^5 learning keepaway episodes, see the module docs for the command"]
fn keepaway_learning_episodes() {
    let total = env_or("LONG_KEEPAWAY_LEARNING_EPISODES", 100_000);
    let config = KeepawayConfig::new(4, 3).with_policy(KeeperPolicy::Learning);
    let mut sim = Keepaway::new(config).unwrap();
    let tiles = KeepawayTiles::new(4, 3).unwrap();
    let mut indexer = HashedTiles::new(TABLE_BITS).unwrap();
    let mut agents = keeper_agents(4, 3).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(43);
    let mut watch = RssWatch::new();
    let clock = Instant::now();
    let (mut cycles, mut ends, mut max_w) = (0u64, [0u64; 3], 0.0f64);
    for e in 1..=total {
        let ep = run_episode(&mut sim, &mut agents, &tiles, &mut indexer, &mut rng).unwrap();
        assert!(ep.cycles >= 1 && ep.cycles <= config.max_cycles);
        check_end_state(&sim);
        cycles += u64::from(ep.cycles);
        ends[end_index(ep.end)] += 1;
        if e % (total / 20).max(1) == 0 || e == total {
            for a in &agents {
                let w = a.q_function().weights();
                assert!(w.iter().all(|x| x.is_finite()), "a weight is not finite");
                max_w = w.iter().fold(max_w, |m, x| m.max(x.abs()));
                assert_eq!(a.traces().evictions(), 0);
            }
            let rss = watch.sample(e >= total / 100);
            eprintln!(
                "{e} episodes, {:.1} sim-s, {:.1} s wall, max |w| {max_w:.3}, RSS {} KiB",
                cycles as f64 / 10.0,
                clock.elapsed().as_secs_f64(),
                rss / 1024
            );
        }
    }
    report_keepaway("learning 4v3", total, cycles, ends, clock, &watch);
}
