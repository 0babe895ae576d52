//! Criterion benchmarks of Keepaway (issue 4, item 9):
//! - `keepaway/4v3_hand_coded_one_simulated_second`: ten cycles (one simulated second)
//!   of 4v3 on 25 × 25 m with the hand-coded keepers, episodes restarted as they end;
//!   simulated seconds per wall second = 1 s / the reported time;
//! - `keepaway/6v5_from_3v2_value_addition_decision_100_mappings_{naive,cached}`: one
//!   Value-Addition (mean-Q) decision of a 6v5 keeper from a 3v2 source (trained 300
//!   episodes, 32 tilings per variable, 2^18 weights) over all 100 mappings, on positions
//!   recorded from hand-coded 6v5 play: `Transfer::offsets_naive` (every mapping's 13
//!   variables × 3 actions × 32 tilings) and the default `Transfer::offsets`, which
//!   computes each distinct (variable, value) term once (`tests/keepaway_value_addition.rs`
//!   proves the two equal bit for bit).
//!
//! Run with `cargo bench --bench keepaway`.

use criterion::{Criterion as Bench, criterion_group, criterion_main};
use rand_core::SeedableRng;
use std::hint::black_box;
use td_transfer::Xoshiro256PlusPlus;
use td_transfer::keepaway::mapping::mapping_pool;
use td_transfer::keepaway::{Keepaway, KeepawayConfig, KeeperPolicy, Step};
use td_transfer::mapping::InterTaskMapping;
use td_transfer::transfer::{Criterion, Transfer, TransferMethod};
use td_transfer_lab::keepaway::{freeze, train};

fn simulation(c: &mut Bench) {
    let mut sim =
        Keepaway::new(KeepawayConfig::new(4, 3).with_policy(KeeperPolicy::HandCoded)).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
    sim.reset(&mut rng);
    c.bench_function("keepaway/4v3_hand_coded_one_simulated_second", |b| {
        b.iter(|| {
            for _ in 0..10 {
                if let Step::Ended(_) = sim.step(&mut rng).unwrap() {
                    sim.reset(&mut rng);
                }
            }
            black_box(sim.cycle());
        })
    });
}

fn decision(c: &mut Bench) {
    let (_, agents) = train(KeepawayConfig::new(3, 2), 300, 7).unwrap();
    let frozen = freeze(&agents, 3, 2).unwrap();
    let pool: Vec<InterTaskMapping<_>> = mapping_pool((6, 5), (3, 2))
        .unwrap()
        .iter()
        .copied()
        .collect();
    assert_eq!(pool.len(), 100);
    let mut sim =
        Keepaway::new(KeepawayConfig::new(6, 5).with_policy(KeeperPolicy::HandCoded)).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    sim.reset(&mut rng);
    let mut states = Vec::new();
    let mut buf = vec![0.0; 22];
    while states.len() < 1024 {
        if let Step::Ended(_) = sim.step(&mut rng).unwrap() {
            sim.reset(&mut rng);
            continue;
        }
        sim.positions(0, &mut buf).unwrap();
        states.push(buf.clone());
    }
    let mut va = Transfer::new(
        TransferMethod::ValueAddition(Criterion::MeanQ),
        &frozen[0],
        &pool[..],
    )
    .unwrap();
    let mut out = [0.0; 6];
    let mut i = 0;
    c.bench_function(
        "keepaway/6v5_from_3v2_value_addition_decision_100_mappings_naive",
        |b| {
            b.iter(|| {
                i += 1;
                va.offsets_naive(black_box(&states[i & 1023]), &mut rng, &mut out)
                    .unwrap();
                black_box(&out);
            })
        },
    );
    c.bench_function(
        "keepaway/6v5_from_3v2_value_addition_decision_100_mappings_cached",
        |b| {
            b.iter(|| {
                i += 1;
                va.offsets(black_box(&states[i & 1023]), &mut rng, &mut out)
                    .unwrap();
                black_box(&out);
            })
        },
    );
}

criterion_group!(benches, simulation, decision);
criterion_main!(benches);
