//! The per-variable mapping API behind Value-Addition's static term plan (issue 14):
//! `StateMapping::map_variable` writes what `map_state` writes, bit for bit, and mappings
//! with equal `variable_id`s for a variable write equal values, so the plan's one term per
//! quantity is every pair's term.

use rand_core::SeedableRng;
use td_transfer::Xoshiro256PlusPlus;
use td_transfer::error::Error;
use td_transfer::keepaway::mapping::mapping_pool;
use td_transfer::mapping::{
    ClampedStateMapping, IndexStateMapping, InterTaskMapping, StateMapping,
};
use td_transfer::rng::uniform_f64;

/// Every keepaway pool the experiments and the library build: target (K, T) from source.
const POOLS: [((usize, usize), (usize, usize)); 6] = [
    ((4, 3), (3, 2)),
    ((5, 4), (3, 2)),
    ((6, 5), (3, 2)),
    ((5, 4), (4, 3)),
    ((6, 5), (4, 3)),
    ((6, 5), (5, 4)),
];

/// Positions drawn over a region larger than the field, with some players stacked on
/// the same spot (distance 0, equal ranks) as play produces at kick-off.
fn states(len: usize, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    (0..count)
        .map(|i| {
            let mut s: Vec<f64> = (0..len)
                .map(|_| 40.0 * uniform_f64(&mut rng) - 20.0)
                .collect();
            if i % 5 == 0 {
                let (x, y) = (s[2], s[3]);
                s[4] = x;
                s[5] = y;
            }
            s
        })
        .collect()
}

/// The pool's distinct (variable, id) quantities in first-read order.
fn quantities<S: StateMapping>(pool: &[InterTaskMapping<S>]) -> Vec<(usize, u32)> {
    let mut out = Vec::new();
    for m in pool {
        for v in 0..m.state.source_len() {
            let id = m
                .state
                .variable_id(v)
                .expect("keepaway mappings name every variable");
            if !out.contains(&(v, id)) {
                out.push((v, id));
            }
        }
    }
    out
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn keepaway_map_variable_is_map_state_bit_for_bit() {
    for (target, source) in POOLS {
        let pool = mapping_pool(target, source).unwrap();
        let len = 2 * (target.0 + target.1);
        let width = pool[0].state.source_len();
        for s in states(len, 200, 31) {
            let mut whole = vec![0.0; width];
            for m in &pool {
                m.state.map_state(&s, &mut whole).unwrap();
                let each: Vec<f64> = (0..width)
                    .map(|v| m.state.map_variable(&s, v).unwrap())
                    .collect();
                assert_eq!(bits(&each), bits(&whole), "{target:?} from {source:?}");
            }
        }
    }
}

#[test]
fn equal_ids_give_equal_values_and_the_pools_share_most() {
    for (target, source) in POOLS {
        let pool = mapping_pool(target, source).unwrap();
        let len = 2 * (target.0 + target.1);
        let width = pool[0].state.source_len();
        let quantities = quantities(&pool);
        for m in &pool {
            assert_eq!(m.state.variable_id(width), None);
        }
        // The plan is worth having only if the pairs share quantities.
        assert!(quantities.len() * 2 < pool.len() * width || pool.len() < 10);
        for s in states(len, 50, 32) {
            for &(v, id) in &quantities {
                let values: Vec<u64> = pool
                    .iter()
                    .filter(|m| m.state.variable_id(v) == Some(id))
                    .map(|m| m.state.map_variable(&s, v).unwrap().to_bits())
                    .collect();
                assert!(values.windows(2).all(|w| w[0] == w[1]), "{target:?} v{v}");
            }
        }
    }
}

#[test]
fn six_v_five_from_three_v_two_reads_193_quantities() {
    // Measured once and written down: a change to the ids that loses sharing shows here.
    let pool = mapping_pool((6, 5), (3, 2)).unwrap();
    let quantities = quantities(&pool);
    assert_eq!((pool.len(), quantities.len()), (100, 193));
}

#[test]
fn keepaway_map_variable_rejects_bad_input() {
    let pool = mapping_pool((4, 3), (3, 2)).unwrap();
    let m = &pool[0].state;
    let mut s = states(14, 1, 33).remove(0);
    assert!(matches!(
        m.map_variable(&s[..13], 0),
        Err(Error::LengthMismatch { .. })
    ));
    assert!(matches!(
        m.map_variable(&s, m.source_len()),
        Err(Error::InvalidParameter { .. })
    ));
    // A NaN holder fails every variable; a NaN taker only those that read it.
    let good = s.clone();
    s[0] = f64::NAN;
    for v in 0..m.source_len() {
        assert!(matches!(
            m.map_variable(&s, v),
            Err(Error::NonFinite { .. })
        ));
    }
    let mut s = good;
    s[2 * (4 + 2)] = f64::NAN; // the third-closest taker, which mapping 0 drops
    for v in 0..m.source_len() {
        assert!(m.map_variable(&s, v).is_ok(), "v{v}");
    }
    let keeps_it = pool
        .iter()
        .find(|p| p.state.takers().any(|t| t == 2))
        .unwrap();
    let failing = (0..m.source_len())
        .filter(|&v| keeps_it.state.map_variable(&s, v).is_err())
        .count();
    // Its distance to the holder and to the centre, and both minima of each teammate.
    assert_eq!(failing, 2 + 2 * 2);
}

#[test]
fn index_and_clamped_mappings() {
    let m = IndexStateMapping::new(4, &[2, 0]).unwrap();
    let s = [1.5, -0.0, 7.25, 3.0];
    assert_eq!(m.variable_id(0), Some(2));
    assert_eq!(m.variable_id(1), Some(0));
    assert_eq!(m.variable_id(2), None);
    assert_eq!(m.map_variable(&s, 0).unwrap(), 7.25);
    assert_eq!(m.map_variable(&s, 1).unwrap(), 1.5);
    assert!(matches!(
        m.map_variable(&s, 2),
        Err(Error::InvalidParameter { .. })
    ));
    assert!(matches!(
        m.map_variable(&s[..3], 0),
        Err(Error::LengthMismatch { .. })
    ));
    // A clamp changes values, so it names no quantity (and gets no plan); its variables
    // come from the whole clamped state.
    let c = ClampedStateMapping::new(m, &[0.0, 0.0], &[5.0, 5.0]).unwrap();
    assert_eq!(c.variable_id(0), None);
    let mut whole = [0.0; 2];
    c.map_state(&s, &mut whole).unwrap();
    assert_eq!(c.map_variable(&s, 0).unwrap(), whole[0]);
    assert_eq!(c.map_variable(&s, 1).unwrap(), whole[1]);
}
