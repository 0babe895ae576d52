//! Criterion benchmarks of the core's hot paths (issues 2 and 7):
//! - `tiles/joint_4d_14_tilings_2^20`: the 14 active tiles of an MC3D state (4 floats plus
//!   the action as an int) hashed into 2^20 entries; `…_5_actions_…`: the 70 tiles of all
//!   five actions (what a learner step computes);
//! - `tiles/mc3d_trajectory_5_actions_2^20`: the same over consecutive states of an MC3D
//!   episode under random actions; `…_memo`: through a `TileMemo`, which finishes only the
//!   tilings whose coordinates moved (what `JointFeatures` does);
//! - `tiles/per_variable_1d_32_tilings_19_vars_2^20`: Keepaway's 1-D tilings, 32 per
//!   variable, over 19 variables (4v3's state);
//! - `sarsa/mc3d_step_2^{16,20}`: one full MC3D step of the default Sarsa(λ) (lazy traces)
//!   — environment, tiles of all 5 actions, action values, ε-greedy choice, trace and
//!   weight update — with 14 tilings and λ = 0.95, after a warm-up that fills the trace
//!   list; `sarsa/mc3d_step_eager_2^{16,20}`: the same with the eager reference traces;
//! - `transfer/value_addition_decision_7_mappings_{naive,cached}`: one Value-Addition
//!   (mean) decision over the paper's pool of 7 MC3D → MC2D mappings with a 14-tiling,
//!   2^20 source;
//! - `transfer/value_addition_decision_7_mappings_value_table`: the same decision with the
//!   source tabulated over the pool's reach (`td_transfer::value_table`, as
//!   `mc_transfer` runs it);
//! - `sarsa/mc3d_step_value_addition_2^20`: the default step with that decision added;
//!   `…_value_table_2^20` with the tabulated source.
//!
//! Run with `cargo bench --bench core`; `cargo run --release --example bench_summary`
//! prints the same workloads as one table of medians and ratios.

use criterion::{Criterion as Bench, criterion_group, criterion_main};
use rand_core::SeedableRng;
use std::hint::black_box;
use td_transfer::Xoshiro256PlusPlus;
use td_transfer::episode::NoTransfer;
use td_transfer::mountain_car::{MountainCar3D, mapping_pool};
use td_transfer::rng::uniform_f64;
use td_transfer::tiles::{HashedTiles, JointTiling, PerVariableTiling, TileIndexer, TileMemo};
use td_transfer::transfer::{Criterion, MountainCarTransfer, TransferMethod};
use td_transfer_lab::mountain_car::experiment::source_table;

#[path = "support/mc3d.rs"]
#[allow(dead_code, unreachable_pub, missing_docs)]
mod mc3d;
use mc3d::{Mc3dLoop, mc3d_states, mc3d_trajectory, source};
use td_transfer::traces::{Eager, Lazy, Traces};

fn tile_coding(c: &mut Bench) {
    let states: Vec<[f64; 4]> = mc3d_states(4096, 1)
        .into_iter()
        .map(MountainCar3D::tile_inputs)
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
    let mut all = [0u32; 70];
    c.bench_function("tiles/joint_4d_14_tilings_5_actions_2^20", |b| {
        b.iter(|| {
            let s = &states[i & 4095];
            i += 1;
            tiling
                .action_tiles(&mut indexer, black_box(s), 5, &mut all)
                .unwrap();
            black_box(&all);
        })
    });
    let walk: Vec<[f64; 4]> = mc3d_trajectory(4096, 2)
        .into_iter()
        .map(MountainCar3D::tile_inputs)
        .collect();
    c.bench_function("tiles/mc3d_trajectory_5_actions_2^20", |b| {
        b.iter(|| {
            let s = black_box(&walk[i & 4095]);
            i += 1;
            indexer.joint_action_tiles(14, s, 5, &mut all).unwrap();
            black_box(&all);
        })
    });
    let mut memo = TileMemo::new();
    c.bench_function("tiles/mc3d_trajectory_5_actions_2^20_memo", |b| {
        b.iter(|| {
            let s = black_box(&walk[i & 4095]);
            i += 1;
            indexer
                .joint_action_tiles_memo(14, s, 5, &mut memo, &mut all)
                .unwrap();
            black_box(&all);
        })
    });
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
    let kv: Vec<[f64; 19]> = (0..1024)
        .map(|_| core::array::from_fn(|_| 40.0 * uniform_f64(&mut rng)))
        .collect();
    let per = PerVariableTiling::new(32).unwrap();
    let mut out = vec![0u32; 32 * 19];
    c.bench_function("tiles/per_variable_1d_32_tilings_19_vars_2^20", |b| {
        b.iter(|| {
            let s = &kv[i & 1023];
            i += 1;
            per.tiles(&mut indexer, black_box(s), &[(i % 3) as i64], &mut out)
                .unwrap();
            black_box(&out);
        })
    });
}

fn sarsa_step(c: &mut Bench) {
    for bits in [16, 20] {
        let mut l = Mc3dLoop::<Eager, _>::new(NoTransfer, bits);
        eprintln!(
            "eager live traces after warm-up: {}",
            l.agent.traces().live()
        );
        c.bench_function(&format!("sarsa/mc3d_step_eager_2^{bits}"), |b| {
            b.iter(|| l.step())
        });
        let mut l = Mc3dLoop::<Lazy, _>::new(NoTransfer, bits);
        eprintln!(
            "default (lazy) live traces after warm-up: {}",
            l.agent.traces().live()
        );
        c.bench_function(&format!("sarsa/mc3d_step_2^{bits}"), |b| {
            b.iter(|| l.step())
        });
    }
    let src = source();
    let pool = mapping_pool();
    let va = MountainCarTransfer::with_capacity(
        TransferMethod::ValueAddition(Criterion::MeanQ),
        &src,
        &pool[..],
    )
    .unwrap();
    let mut l = Mc3dLoop::<Lazy, _>::new(va, 20);
    c.bench_function("sarsa/mc3d_step_value_addition_2^20", |b| {
        b.iter(|| l.step())
    });
    let table = source_table(&src).unwrap();
    let va = MountainCarTransfer::with_capacity(
        TransferMethod::ValueAddition(Criterion::MeanQ),
        &table,
        &pool[..],
    )
    .unwrap();
    let mut l = Mc3dLoop::<Lazy, _>::new(va, 20);
    c.bench_function("sarsa/mc3d_step_value_addition_value_table_2^20", |b| {
        b.iter(|| l.step())
    });
}

fn value_addition_decision(c: &mut Bench) {
    let src = source();
    let pool = mapping_pool();
    let mut va = MountainCarTransfer::with_capacity(
        TransferMethod::ValueAddition(Criterion::MeanQ),
        &src,
        &pool[..],
    )
    .unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    let states = mc3d_states(4096, 2);
    let mut out = [0.0; 5];
    let mut i = 0;
    c.bench_function("transfer/value_addition_decision_7_mappings_naive", |b| {
        b.iter(|| {
            i += 1;
            va.offsets_naive(black_box(&states[i & 4095]), &mut rng, &mut out)
                .unwrap();
            black_box(&out);
        })
    });
    c.bench_function("transfer/value_addition_decision_7_mappings_cached", |b| {
        b.iter(|| {
            i += 1;
            va.offsets(black_box(&states[i & 4095]), &mut rng, &mut out)
                .unwrap();
            black_box(&out);
        })
    });
    let table = source_table(&src).unwrap();
    let mut va = MountainCarTransfer::with_capacity(
        TransferMethod::ValueAddition(Criterion::MeanQ),
        &table,
        &pool[..],
    )
    .unwrap();
    c.bench_function(
        "transfer/value_addition_decision_7_mappings_value_table",
        |b| {
            b.iter(|| {
                i += 1;
                va.offsets(black_box(&states[i & 4095]), &mut rng, &mut out)
                    .unwrap();
                black_box(&out);
            })
        },
    );
}

criterion_group!(benches, tile_coding, value_addition_decision, sarsa_step);
criterion_main!(benches);
