//! Criterion benchmarks of the core's hot paths (issue 2):
//! - `tiles/joint_4d_14_tilings_2^20`: the 14 active tiles of an MC3D state (4 floats plus
//!   the action as an int) hashed into 2^20 entries;
//! - `sarsa/mc3d_step_2^20`: one full MC3D Sarsa(λ) step — environment, tiles of all 5
//!   actions, action values, ε-greedy choice, trace update and weight update — with 14
//!   tilings, λ = 0.95, 2^20 weights, after a warm-up that fills the trace list.
//!
//! Run with `cargo bench --bench core`.

use criterion::{Criterion, criterion_group, criterion_main};
use rand_core::SeedableRng;
use std::hint::black_box;
use td_transfer::mountain_car::MountainCar3D;
use td_transfer::rng::uniform_f64;
use td_transfer::tiles::{HashedTiles, JointTiling};
use td_transfer::{Observation, Xoshiro256PlusPlus};
use td_transfer_lab::mountain_car::{HeapSarsa, LearningRun, heap_agent};

fn tile_coding(c: &mut Criterion) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    let states: Vec<[f64; 4]> = (0..4096)
        .map(|_| {
            let p = |r: &mut Xoshiro256PlusPlus| -1.2 + 1.8 * uniform_f64(r);
            let v = |r: &mut Xoshiro256PlusPlus| -0.07 + 0.14 * uniform_f64(r);
            MountainCar3D::tile_inputs([p(&mut rng), p(&mut rng), v(&mut rng), v(&mut rng)])
        })
        .collect();
    let tiling = JointTiling::new(14).unwrap();
    let mut indexer = HashedTiles::new(20).unwrap();
    let mut out = [0u32; 14];
    let mut i = 0;
    c.bench_function("tiles/joint_4d_14_tilings_2^20", |b| {
        b.iter(|| {
            let s = &states[i & 4095];
            i += 1;
            tiling
                .tiles(&mut indexer, black_box(s), &[(i % 5) as i64], &mut out)
                .unwrap();
            black_box(&out);
        })
    });
}

struct Mc3dLoop {
    env: MountainCar3D,
    agent: HeapSarsa,
    tiling: JointTiling,
    indexer: HashedTiles,
    rng: Xoshiro256PlusPlus,
    features: [u32; 70],
    action: usize,
}

impl Mc3dLoop {
    fn new() -> Self {
        let settings = LearningRun::paper_mc3d(1);
        let mut s = Self {
            env: MountainCar3D::new(settings.max_steps).unwrap(),
            agent: heap_agent(settings.config, 1 << 20).unwrap(),
            tiling: JointTiling::new(14).unwrap(),
            indexer: HashedTiles::new(20).unwrap(),
            rng: Xoshiro256PlusPlus::seed_from_u64(5),
            features: [0; 70],
            action: 0,
        };
        s.start();
        s
    }

    fn start(&mut self) {
        let obs = MountainCar3D::tile_inputs(self.env.reset());
        self.tiling
            .action_tiles(&mut self.indexer, &obs, 5, &mut self.features)
            .unwrap();
        self.action = self
            .agent
            .start_episode(Observation::new(&self.features), &mut self.rng)
            .unwrap();
    }

    fn step(&mut self) {
        let t = self.env.step(self.action).unwrap();
        if t.terminated {
            self.agent.end_episode(t.reward).unwrap();
            return self.start();
        }
        let obs = MountainCar3D::tile_inputs(t.observation);
        self.tiling
            .action_tiles(&mut self.indexer, &obs, 5, &mut self.features)
            .unwrap();
        let o = Observation::new(&self.features);
        if t.truncated {
            self.agent
                .truncate_episode(t.reward, 1, o, &mut self.rng)
                .unwrap();
            return self.start();
        }
        self.action = self.agent.step(t.reward, 1, o, &mut self.rng).unwrap();
    }
}

fn sarsa_step(c: &mut Criterion) {
    let mut l = Mc3dLoop::new();
    for _ in 0..20_500 {
        l.step();
    }
    eprintln!("live traces after warm-up: {}", l.agent.traces().live());
    c.bench_function("sarsa/mc3d_step_2^20", |b| b.iter(|| l.step()));
}

criterion_group!(benches, tile_coding, sarsa_step);
criterion_main!(benches);
