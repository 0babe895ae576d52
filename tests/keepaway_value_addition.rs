//! Value-Addition over a per-variable (separable) keepaway source: the default decision,
//! which computes each distinct (variable, value) source term once, against the naive
//! loop over every mapping (issue 4, item 9; issue 7, item 2; the static term plan of
//! issue 14).

use rand_core::SeedableRng;
use td_transfer::Xoshiro256PlusPlus;
use td_transfer::keepaway::mapping::mapping_pool;
use td_transfer::keepaway::{Keepaway, KeepawayConfig, KeeperPolicy, Step};
use td_transfer::mapping::InterTaskMapping;
use td_transfer::rng::uniform_f64;
use td_transfer::transfer::{Criterion, SourceQ, Transfer, TransferMethod};
use td_transfer_lab::keepaway::run::{freeze, train};

/// Positions (holder first) from hand-coded play, and as many drawn uniformly over a
/// region larger than the field, so that the test sees both the states the experiments
/// meet and arbitrary ones.
fn positions(target: (usize, usize), count: usize, seed: u64) -> Vec<Vec<f64>> {
    let config = KeepawayConfig::new(target.0, target.1).with_policy(KeeperPolicy::HandCoded);
    let mut sim = Keepaway::new(config).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    sim.reset(&mut rng);
    let len = 2 * (target.0 + target.1);
    let mut out = Vec::new();
    while out.len() < count {
        if let Step::Ended(_) = sim.step(&mut rng).unwrap() {
            sim.reset(&mut rng);
            continue;
        }
        let mut p = vec![0.0; len];
        sim.positions(out.len() % target.0, &mut p).unwrap();
        out.push(p);
    }
    for _ in 0..count {
        out.push(
            (0..len)
                .map(|_| 40.0 * uniform_f64(&mut rng) - 20.0)
                .collect(),
        );
    }
    out
}

fn check(target: (usize, usize), source: (usize, usize), criterion: Criterion) {
    let (_, agents) = train(KeepawayConfig::new(source.0, source.1), 150, 11).unwrap();
    let frozen = freeze(&agents, source.0, source.1, None).unwrap();
    assert!(frozen[0].is_separable());
    let pool: Vec<InterTaskMapping<_>> = mapping_pool(target, source)
        .unwrap()
        .iter()
        .copied()
        .collect();
    let mut cached = Transfer::new(
        TransferMethod::ValueAddition(criterion),
        &frozen[0],
        &pool[..],
    )
    .unwrap();
    let mut naive = cached.clone();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(5);
    let (mut a, mut b) = (vec![0.0; target.0], vec![0.0; target.0]);
    let pairs = pool.len() * frozen[0].num_inputs();
    let mut distinct = 0;
    let states = positions(target, 300, 7);
    for (i, s) in states.iter().enumerate() {
        let ma = cached.offsets(s, &mut rng, &mut a).unwrap();
        let mb = naive.offsets_naive(s, &mut rng, &mut b).unwrap();
        assert_eq!(ma, mb, "state {i}");
        let (ab, bb): (Vec<u64>, Vec<u64>) = (
            a.iter().map(|x| x.to_bits()).collect(),
            b.iter().map(|x| x.to_bits()).collect(),
        );
        assert_eq!(ab, bb, "state {i}");
        assert!(cached.distinct_terms() <= pairs);
        distinct += cached.distinct_terms();
    }
    // The default decision goes by the pool's static term plan.
    let quantities = cached
        .planned_quantities()
        .expect("keepaway pools have a plan");
    assert!(
        quantities < pairs / 2,
        "{quantities} quantities of {pairs} pairs"
    );
    if (target, source) == ((6, 5), (3, 2)) {
        assert_eq!(quantities, 193);
    }
    assert_eq!(cached.usage(), naive.usage());
    // The cache must be doing its job: far fewer terms than (mapping, variable) pairs.
    let mean = distinct as f64 / states.len() as f64;
    assert!(mean < 0.5 * pairs as f64, "{mean} distinct of {pairs}");
}

#[test]
fn cached_equals_naive_6v5_from_3v2() {
    check((6, 5), (3, 2), Criterion::MeanQ);
}

#[test]
fn cached_equals_naive_4v3_from_3v2_max_criterion() {
    check((4, 3), (3, 2), Criterion::MaxQ);
}

#[test]
fn cached_equals_naive_6v5_from_4v3() {
    check((6, 5), (4, 3), Criterion::MeanQ);
}
