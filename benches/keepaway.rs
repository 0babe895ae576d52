//! Criterion benchmarks of Keepaway (issue 4, item 9; issue 7):
//! - `keepaway/4v3_hand_coded_one_simulated_second`: ten cycles (one simulated second)
//!   of 4v3 on 25 × 25 m with the hand-coded keepers, episodes restarted as they end;
//!   simulated seconds per wall second = 1 s / the reported time;
//! - `keepaway/6v5_from_3v2_value_addition_decision_100_mappings_{naive,cached,planned}`:
//!   one Value-Addition (mean-Q) decision of a 6v5 keeper from a 3v2 source (trained 300
//!   episodes, 32 tilings per variable, 2^18 weights) over all 100 mappings, on positions
//!   recorded from hand-coded 6v5 play: `Transfer::offsets_naive` (every mapping's 13
//!   variables × 3 actions × 32 tilings), `Transfer::offsets` over mappings without
//!   quantity ids, which computes each distinct (variable, value) term once per decision
//!   (the term cache), and the default `Transfer::offsets`, which maps each of the pool's
//!   193 quantities once by the static term plan and takes its term from the cache
//!   (`tests/keepaway_value_addition.rs` and `tests/capacities.rs` prove them equal bit
//!   for bit);
//! - `…_term_table_cached`, `…_term_table`: the last two over the source's `TermTable` (the
//!   experiments' form; `tests/term_table.rs` proves it equal bit for bit).
//!
//! Run with `cargo bench --bench keepaway`.

use criterion::{Criterion as Bench, criterion_group, criterion_main};
use rand_core::SeedableRng;
use std::hint::black_box;
use td_transfer::Xoshiro256PlusPlus;
use td_transfer::keepaway::Perception;

#[path = "support/keepaway.rs"]
#[allow(dead_code, unreachable_pub, missing_docs)]
mod support;
use support::{Decision6v5, HandCoded4v3};

fn simulation(c: &mut Bench) {
    let mut sim = HandCoded4v3::new(Perception::Full);
    c.bench_function("keepaway/4v3_hand_coded_one_simulated_second", |b| {
        b.iter(|| black_box(sim.one_second()))
    });
    let mut sim = HandCoded4v3::new(Perception::Server);
    c.bench_function(
        "keepaway/4v3_hand_coded_one_simulated_second_server_perception",
        |b| b.iter(|| black_box(sim.one_second())),
    );
}

/// Times `decide` on the recorded positions in turn.
fn bench_decision(
    c: &mut Bench,
    d: &Decision6v5,
    form: &str,
    mut decide: impl FnMut(&[f64], &mut Xoshiro256PlusPlus, &mut [f64]),
) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(2);
    let mut out = [0.0; 6];
    let mut i = 0;
    let name = format!("keepaway/6v5_from_3v2_value_addition_decision_100_mappings_{form}");
    c.bench_function(&name, |b| {
        b.iter(|| {
            i += 1;
            decide(black_box(&d.positions[i & 1023]), &mut rng, &mut out);
            black_box(&out);
        })
    });
}

fn decision(c: &mut Bench) {
    let d = Decision6v5::new();
    let mut va = d.transfer();
    bench_decision(c, &d, "naive", |s, r, o| {
        va.offsets_naive(s, r, o).unwrap();
    });
    let mut va = d.transfer_unplanned();
    bench_decision(c, &d, "cached", |s, r, o| {
        va.offsets(s, r, o).unwrap();
    });
    let mut va = d.transfer();
    bench_decision(c, &d, "planned", |s, r, o| {
        va.offsets(s, r, o).unwrap();
    });
    let table = d.table();
    let mut va = d.transfer_from_unplanned(&table);
    bench_decision(c, &d, "term_table_cached", |s, r, o| {
        va.offsets(s, r, o).unwrap();
    });
    let mut va = d.transfer_from(&table);
    bench_decision(c, &d, "term_table", |s, r, o| {
        va.offsets(s, r, o).unwrap();
    });
}

criterion_group!(benches, simulation, decision);
criterion_main!(benches);
