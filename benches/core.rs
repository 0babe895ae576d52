//! Criterion benchmarks of the core's hot paths (issue 2):
//! - `tiles/joint_4d_14_tilings_2^20`: the 14 active tiles of an MC3D state (4 floats plus
//!   the action as an int) hashed into 2^20 entries;
//! - `sarsa/mc3d_step_2^20`: one full MC3D Sarsa(λ) step — environment, tiles of all 5
//!   actions, action values, ε-greedy choice, trace update and weight update — with 14
//!   tilings, λ = 0.95, 2^20 weights, after a warm-up that fills the trace list.
//!
//! - `transfer/value_addition_decision_7_mappings`: one Value-Addition (mean) decision over
//!   the paper's pool of 7 MC3D → MC2D mappings with a 14-tiling, 2^20 source;
//! - `sarsa/mc3d_step_value_addition_2^20`: the MC3D step above with that decision added,
//!   to compare against `sarsa/mc3d_step_2^20`.
//!
//! Run with `cargo bench --bench core`.

use criterion::{Criterion as Bench, criterion_group, criterion_main};
use rand_core::SeedableRng;
use std::hint::black_box;
use td_transfer::mountain_car::MountainCar3D;
use td_transfer::mountain_car::mapping_pool;
use td_transfer::rng::uniform_f64;
use td_transfer::tiles::{HashedTiles, JointTiling};
use td_transfer::transfer::{Criterion, FrozenQ, Transfer, TransferMethod};
use td_transfer::{Observation, Xoshiro256PlusPlus};
use td_transfer_lab::mc_transfer::source_meta;
use td_transfer_lab::mountain_car::{HeapSarsa, LearningRun, NoOffsets, Offsets, heap_agent};

fn tile_coding(c: &mut Bench) {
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

struct Mc3dLoop<O> {
    offsets: O,
    offset: [f64; 5],
    has_offset: bool,
    env: MountainCar3D,
    agent: HeapSarsa,
    tiling: JointTiling,
    indexer: HashedTiles,
    rng: Xoshiro256PlusPlus,
    features: [u32; 70],
    action: usize,
}

impl<O: Offsets> Mc3dLoop<O> {
    fn new(offsets: O) -> Self {
        let settings = LearningRun::paper_mc3d(1);
        let mut s = Self {
            offsets,
            offset: [0.0; 5],
            has_offset: false,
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

    fn observe(&mut self, state: [f64; 4]) {
        self.has_offset = self
            .offsets
            .offsets(&state, &mut self.rng, &mut self.offset)
            .unwrap();
        let obs = MountainCar3D::tile_inputs(state);
        self.tiling
            .action_tiles(&mut self.indexer, &obs, 5, &mut self.features)
            .unwrap();
    }

    fn start(&mut self) {
        let state = self.env.reset();
        self.observe(state);
        let o = view(&self.features, &self.offset, self.has_offset);
        self.action = self.agent.start_episode(o, &mut self.rng).unwrap();
    }

    fn step(&mut self) {
        let t = self.env.step(self.action).unwrap();
        if t.terminated {
            self.agent.end_episode(t.reward).unwrap();
            return self.start();
        }
        self.observe(t.observation);
        let o = view(&self.features, &self.offset, self.has_offset);
        if t.truncated {
            self.agent
                .truncate_episode(t.reward, 1, o, &mut self.rng)
                .unwrap();
            return self.start();
        }
        self.action = self.agent.step(t.reward, 1, o, &mut self.rng).unwrap();
    }
}

fn view<'a>(features: &'a [u32], offset: &'a [f64], has_offset: bool) -> Observation<'a> {
    let o = Observation::new(features);
    if has_offset { o.with_offset(offset) } else { o }
}

/// A frozen 14-tiling MC2D source with weights drawn uniformly from [-100, 0), standing in
/// for a trained one (the cost of a lookup does not depend on the values).
fn source() -> FrozenQ<Vec<f64>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    let meta = source_meta(&LearningRun::paper_mc2d(1)).unwrap();
    let weights = (0..meta.num_weights())
        .map(|_| -100.0 * uniform_f64(&mut rng))
        .collect();
    FrozenQ::new(meta, weights).unwrap()
}

fn warm<O: Offsets>(l: &mut Mc3dLoop<O>) {
    for _ in 0..20_500 {
        l.step();
    }
    eprintln!("live traces after warm-up: {}", l.agent.traces().live());
}

fn sarsa_step(c: &mut Bench) {
    let mut l = Mc3dLoop::new(NoOffsets);
    warm(&mut l);
    c.bench_function("sarsa/mc3d_step_2^20", |b| b.iter(|| l.step()));
    let src = source();
    let pool = mapping_pool();
    let va = Transfer::new(
        TransferMethod::ValueAddition(Criterion::MeanQ),
        &src,
        &pool[..],
    )
    .unwrap();
    let mut l = Mc3dLoop::new(va);
    warm(&mut l);
    c.bench_function("sarsa/mc3d_step_value_addition_2^20", |b| {
        b.iter(|| l.step())
    });
}

fn value_addition_decision(c: &mut Bench) {
    let src = source();
    let pool = mapping_pool();
    let mut va = Transfer::new(
        TransferMethod::ValueAddition(Criterion::MeanQ),
        &src,
        &pool[..],
    )
    .unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    let states: Vec<[f64; 4]> = (0..4096)
        .map(|_| {
            let p = -1.2 + 1.8 * uniform_f64(&mut rng);
            let q = -1.2 + 1.8 * uniform_f64(&mut rng);
            let v = -0.07 + 0.14 * uniform_f64(&mut rng);
            let w = -0.07 + 0.14 * uniform_f64(&mut rng);
            [p, q, v, w]
        })
        .collect();
    let mut out = [0.0; 5];
    let mut i = 0;
    c.bench_function("transfer/value_addition_decision_7_mappings", |b| {
        b.iter(|| {
            i += 1;
            va.offsets(black_box(&states[i & 4095]), &mut rng, &mut out)
                .unwrap();
            black_box(&out);
        })
    });
}

criterion_group!(benches, tile_coding, value_addition_decision, sarsa_step);
criterion_main!(benches);
