//! `TermTable` gives its frozen source's values bit for bit (issue 14: the speed-up of
//! Value-Addition over keepaway sources may change no number): every term, every value
//! vector, every error, and every Value-Addition and Q-value-reuse decision over the
//! pools of 4v3 and 6v5 from 3v2.

use rand_core::SeedableRng;
use td_transfer::Error;
use td_transfer::Xoshiro256PlusPlus;
use td_transfer::keepaway::learn::KeepawayTiles;
use td_transfer::keepaway::mapping::mapping_pool;
use td_transfer::mapping::InterTaskMapping;
use td_transfer::qfunction::{QMeta, TileLayout};
use td_transfer::rng::{uniform_below, uniform_f64};
use td_transfer::term_table::TermTable;
use td_transfer::transfer::{Criterion, FrozenQ, SourceQ, Transfer, TransferMethod};
use td_transfer_lab::keepaway::run::{TERM_TABLE_WIDTHS, term_tables};

/// A 3v2 keeper's Q-function with every weight drawn from [−1, 1), so that no two terms
/// agree by accident (a trained source leaves most tiles at 0).
fn random_source(bits: u32, seed: u64) -> FrozenQ<Vec<f64>, Vec<u8>> {
    let meta = KeepawayTiles::new(3, 2).unwrap().q_meta(bits).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let weights = (0..meta.num_weights())
        .map(|_| 2.0 * uniform_f64(&mut rng) - 1.0)
        .collect();
    FrozenQ::new(meta, weights)
        .unwrap()
        .with_optional_visits(None)
        .unwrap()
}

/// Values inside the table, on its edges, beyond it, negative, and too large to tile.
fn value(rng: &mut Xoshiro256PlusPlus, width: f64) -> f64 {
    let limit = f64::from(TERM_TABLE_WIDTHS) * width;
    match uniform_below(rng, 8) {
        0 => -limit * uniform_f64(rng),
        1 => limit + 3.0 * limit * uniform_f64(rng),
        2 => [0.0, -0.0, limit, limit - 1e-12, width / 32.0, 1e300][uniform_below(rng, 6) as usize],
        _ => limit * uniform_f64(rng),
    }
}

fn same<T: PartialEq + std::fmt::Debug>(a: Result<T, Error>, b: Result<T, Error>, what: &str) {
    assert_eq!(a, b, "{what}");
}

#[test]
fn terms_and_values_equal_the_frozen_source_bit_for_bit() {
    let frozen = random_source(14, 3);
    let tables = term_tables(std::slice::from_ref(&frozen)).unwrap();
    let table = &tables[0];
    assert!(table.is_separable());
    let widths = frozen.meta().tile_widths;
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
    let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
    for _ in 0..20_000 {
        let v = uniform_below(&mut rng, 13) as usize;
        let x = value(&mut rng, widths[v]);
        let ra = frozen.variable_term(v, x, &mut a);
        let rb = table.variable_term(v, x, &mut b);
        if ra.is_ok() {
            assert_eq!(
                a.map(f64::to_bits),
                b.map(f64::to_bits),
                "term of {v} at {x}"
            );
        }
        same(ra, rb, "term result");
        let state: Vec<f64> = (0..13).map(|i| value(&mut rng, widths[i])).collect();
        let (ra, rb) = (frozen.values(&state, &mut a), table.values(&state, &mut b));
        if ra.is_ok() {
            assert_eq!(
                a.map(f64::to_bits),
                b.map(f64::to_bits),
                "values at {state:?}"
            );
        }
        same(ra, rb, "values result");
    }
    // The errors are the source's.
    for (v, x) in [(13, 1.0), (0, f64::NAN), (0, f64::INFINITY), (2, 1e300)] {
        same(
            frozen.variable_term(v, x, &mut a),
            table.variable_term(v, x, &mut b),
            "bad term",
        );
    }
    same(
        frozen.variable_term(0, 1.0, &mut a[..2]),
        table.variable_term(0, 1.0, &mut b[..2]),
        "short term output",
    );
    let mut nan = [1.0; 13];
    nan[4] = f64::NAN;
    same(
        frozen.values(&nan, &mut a),
        table.values(&nan, &mut b),
        "NaN",
    );
    same(
        frozen.values(&nan[..12], &mut a),
        table.values(&nan[..12], &mut b),
        "short state",
    );
}

#[test]
fn decisions_equal_those_over_the_frozen_source() {
    let frozen = random_source(16, 8);
    let tables = term_tables(std::slice::from_ref(&frozen)).unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(9);
    for target in [(4, 3), (6, 5)] {
        let pool: Vec<InterTaskMapping<_>> = mapping_pool(target, (3, 2))
            .unwrap()
            .iter()
            .copied()
            .collect();
        let methods = [
            TransferMethod::ValueAddition(Criterion::MeanQ),
            TransferMethod::ValueAddition(Criterion::MaxQ),
            TransferMethod::QValueReuse { mapping: 0 },
        ];
        for method in methods {
            let mut plain = Transfer::new(method, &frozen, &pool[..]).unwrap();
            let mut tabled = Transfer::new(method, &tables[0], &pool[..]).unwrap();
            let len = 2 * (target.0 + target.1);
            let (mut a, mut b) = (vec![0.0; target.0], vec![0.0; target.0]);
            for _ in 0..400 {
                // Positions over a region larger than the 25 m field.
                let s: Vec<f64> = (0..len)
                    .map(|_| 60.0 * uniform_f64(&mut rng) - 30.0)
                    .collect();
                let ua = plain.offsets(&s, &mut rng.clone(), &mut a).unwrap();
                let ub = tabled.offsets(&s, &mut rng, &mut b).unwrap();
                assert_eq!(ua, ub, "{method:?} {target:?}: mapping");
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&a), bits(&b), "{method:?} {target:?}: offsets");
            }
        }
    }
}

#[test]
fn bad_tables_are_refused() {
    let frozen = random_source(10, 1);
    let len = TermTable::<Vec<f64>, Vec<f64>>::storage_len(frozen.meta(), 2).unwrap();
    assert_eq!(len, 13 * 2 * 32 * 3);
    assert!(matches!(
        TermTable::new(&frozen, 2, vec![0.0; len - 1]),
        Err(Error::LengthMismatch { .. })
    ));
    assert!(matches!(
        TermTable::new(&frozen, 0, Vec::new()),
        Err(Error::InvalidParameter { .. })
    ));
    // A joint (Mountain Car) layout is not separable.
    let mut widths = [1.0; td_transfer::qfunction::MAX_INPUTS];
    widths[..2].copy_from_slice(&[0.2, 0.1]);
    let joint = QMeta {
        num_actions: 3,
        num_tilings: 14,
        layout: TileLayout::Joint,
        hash_bits: 8,
        num_inputs: 2,
        tile_widths: widths,
    };
    let joint = FrozenQ::new(joint, vec![0.0; 256]).unwrap();
    assert!(matches!(
        TermTable::new(&joint, 1, vec![0.0; 3 * 14 * 2]),
        Err(Error::InvalidParameter { .. })
    ));
}
