//! `ValueTable` gives its frozen joint source's values bit for bit (issue 14: the speed-up
//! of the Mountain Car experiment may change no number): every value vector inside the
//! box, on its edges and beyond, every error, and every Value-Addition and Q-value-reuse
//! decision of the paper's pool over Mountain Car 3D states.

use rand_core::SeedableRng;
use td_transfer::Error;
use td_transfer::Xoshiro256PlusPlus;
use td_transfer::mapping::{IndexStateMapping, InterTaskMapping};
use td_transfer::mountain_car::{
    MAX_POSITION, MAX_SPEED, MIN_POSITION, MountainCar2D, mapping_pool,
};
use td_transfer::qfunction::QMeta;
use td_transfer::reading::{BestStart, Reading, Recognition};
use td_transfer::recognition::ObservationBox;
use td_transfer::rng::{uniform_below, uniform_f64};
use td_transfer::tiles::HashedTiles;
use td_transfer::transfer::{Criterion, FrozenQ, SourceQ, Transfer, TransferMethod};
use td_transfer::value_table::ValueTable;
use td_transfer_lab::mountain_car::experiment::{pool_reach, source_table, train_source};
use td_transfer_lab::mountain_car::run::LearningRun;

fn meta(num_tilings: u32, bits: u32) -> QMeta {
    MountainCar2D::features(num_tilings, HashedTiles::new(bits).unwrap())
        .unwrap()
        .meta()
}

/// A Mountain Car 2D Q-function with every weight drawn from [−1, 1), so that no two
/// cells agree by accident.
fn random_source(num_tilings: u32, bits: u32, seed: u64) -> FrozenQ<Vec<f64>> {
    let meta = meta(num_tilings, bits);
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let weights = (0..meta.num_weights())
        .map(|_| 2.0 * uniform_f64(&mut rng) - 1.0)
        .collect();
    FrozenQ::new(meta, weights).unwrap()
}

fn table<'a>(source: &'a FrozenQ<Vec<f64>>) -> ValueTable<'a, Vec<f64>, Vec<f64>> {
    let bounds = MountainCar2D::observation_box();
    let len = ValueTable::<Vec<f64>, Vec<f64>>::storage_len(source.meta(), &bounds).unwrap();
    ValueTable::new(source, &bounds, vec![0.0; len]).unwrap()
}

/// A coordinate in `[low, high]`, on an edge, just beyond, far beyond, or a cell boundary.
fn coordinate(rng: &mut Xoshiro256PlusPlus, low: f64, high: f64, width: f64, n: f64) -> f64 {
    let span = high - low;
    match uniform_below(rng, 10) {
        0 => [low, high, -0.0, 0.0][uniform_below(rng, 4) as usize],
        1 => low - span * uniform_f64(rng),
        2 => high + span * uniform_f64(rng),
        3 => [low - 1e-12, high + 1e-12, 1e9, -1e9][uniform_below(rng, 4) as usize],
        // A multiple of the quantum width / n: where a cell starts.
        4 => (low / width * n + uniform_below(rng, 130) as f64).floor() * width / n,
        _ => low + span * uniform_f64(rng),
    }
}

#[test]
fn values_equal_the_frozen_source_bit_for_bit() {
    for (num_tilings, bits, seed) in [(14, 20, 1), (10, 12, 2), (1, 8, 3)] {
        let source = random_source(num_tilings, bits, seed);
        let table = table(&source);
        if num_tilings == 14 {
            // The size `td_transfer::value_table`'s documentation gives.
            let bounds = MountainCar2D::observation_box();
            let len = ValueTable::<Vec<f64>, Vec<f64>>::storage_len(source.meta(), &bounds);
            assert_eq!(len, Ok(120 * 113 * 3));
        }
        let w = MountainCar2D::TILE_WIDTHS;
        let n = f64::from(num_tilings);
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed + 10);
        let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
        let mut inside = 0;
        for _ in 0..50_000 {
            let state = [
                coordinate(&mut rng, MIN_POSITION, MAX_POSITION, w[0], n),
                coordinate(&mut rng, -MAX_SPEED, MAX_SPEED, w[1], n),
            ];
            let want = source.values(&state, &mut a);
            assert_eq!(table.values(&state, &mut b), want, "{state:?}");
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "{state:?}");
            // The cell Value-Addition compares mappings by names the same values.
            assert_eq!(source.cell(&state), Ok(None));
            if let Some(cell) = table.cell(&state).unwrap() {
                let row = table.cell_values(cell).unwrap();
                assert_eq!(row.len(), 3);
                assert!(row.iter().zip(&a).all(|(r, v)| r.to_bits() == v.to_bits()));
                inside += 1;
            }
        }
        // Both sides of the box's edges are drawn.
        assert!((10_000..45_000).contains(&inside), "{inside} inside");
    }
}

/// One, three and four inputs, 1 to 5 actions, 3 to 200 tilings (the 3-D source takes
/// the tile coder's general path): the incremental tabulation of every dimension gives
/// the source's values.
#[test]
fn other_shapes_equal_the_frozen_source_bit_for_bit() {
    use td_transfer::qfunction::JointFeatures;
    for (widths, tilings, actions, seed) in [
        (&[0.3][..], 7, 2, 21),
        (&[0.25, 0.5, 1.0][..], 5, 4, 22),
        (&[0.5, 0.5, 0.5, 0.5][..], 3, 5, 23),
        (&[1.0][..], 200, 1, 24),
    ] {
        let meta = JointFeatures::new(tilings, actions, widths, HashedTiles::new(9).unwrap())
            .unwrap()
            .meta();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let weights: Vec<f64> = (0..meta.num_weights())
            .map(|_| 2.0 * uniform_f64(&mut rng) - 1.0)
            .collect();
        let source = FrozenQ::new(meta, weights).unwrap();
        let d = widths.len();
        let bounds = ObservationBox::new(&vec![-1.0; d], &vec![1.3; d]).unwrap();
        let len = ValueTable::<Vec<f64>, Vec<f64>>::storage_len(source.meta(), &bounds).unwrap();
        let table = ValueTable::new(&source, &bounds, vec![0.0; len]).unwrap();
        let (mut a, mut b) = ([0.0; 5], [0.0; 5]);
        for _ in 0..5_000 {
            let state: Vec<f64> = (0..d)
                .map(|i| coordinate(&mut rng, -1.0, 1.3, widths[i], f64::from(tilings)))
                .collect();
            let want = source.values(&state, &mut a[..actions]);
            assert_eq!(table.values(&state, &mut b[..actions]), want, "{state:?}");
            assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits), "{state:?}");
        }
    }
}

#[test]
fn errors_are_the_sources_and_the_tables_own() {
    let source = random_source(14, 10, 4);
    let table = table(&source);
    let mut out = [0.0; 3];
    for state in [
        &[f64::NAN, 0.0][..],
        &[0.0, f64::INFINITY],
        &[0.0],
        &[0.0, 0.0, 0.0],
    ] {
        assert_eq!(
            table.values(state, &mut out),
            source.values(state, &mut out.clone())
        );
        assert!(table.values(state, &mut out).is_err());
        assert_eq!(table.cell(state).err(), table.values(state, &mut out).err());
        assert_eq!(
            source.cell(state).err(),
            table.values(state, &mut out).err()
        );
    }
    assert_eq!(
        table.cell(&[1e300, 0.0]).err(),
        Some(Error::CoordinateOutOfRange)
    );
    // Only the cells `cell` names have values.
    assert_eq!(source.cell_values(0), None);
    assert!(table.cell_values(0).is_some());
    assert_eq!(table.cell_values(120 * 113), None);
    assert_eq!(table.cell_values(usize::MAX), None);
    assert!(matches!(
        table.values(&[0.0, 0.0], &mut [0.0; 2]),
        Err(Error::LengthMismatch { .. })
    ));
    // A state too large to tile is the source's error too.
    assert_eq!(
        table.values(&[1e300, 0.0], &mut out),
        Err(Error::CoordinateOutOfRange)
    );

    let bounds = MountainCar2D::observation_box();
    let len = ValueTable::<Vec<f64>, Vec<f64>>::storage_len(source.meta(), &bounds).unwrap();
    assert!(matches!(
        ValueTable::new(&source, &bounds, vec![0.0; len - 1]),
        Err(Error::LengthMismatch { .. })
    ));
    let wrong_box = ObservationBox::new(&[0.0], &[1.0]).unwrap();
    assert!(matches!(
        ValueTable::new(&source, &wrong_box, vec![0.0; len]),
        Err(Error::LengthMismatch { .. })
    ));
    let huge = ObservationBox::new(&[-1e300, 0.0], &[1e300, 0.0]).unwrap();
    assert_eq!(
        ValueTable::<Vec<f64>, Vec<f64>>::storage_len(source.meta(), &huge),
        Err(Error::CoordinateOutOfRange)
    );
    let wide = ObservationBox::new(&[-1e11, -1e11], &[1e11, 1e11]).unwrap();
    assert!(matches!(
        ValueTable::<Vec<f64>, Vec<f64>>::storage_len(source.meta(), &wide),
        Err(Error::InvalidParameter { .. })
    ));
}

#[test]
fn a_per_variable_source_is_refused() {
    let meta = td_transfer::keepaway::learn::KeepawayTiles::new(3, 2)
        .unwrap()
        .q_meta(10)
        .unwrap();
    let source = FrozenQ::new(meta, vec![0.0; meta.num_weights()]).unwrap();
    let bounds = ObservationBox::new(&[0.0; 13], &[1.0; 13]).unwrap();
    assert!(matches!(
        ValueTable::new(&source, &bounds, Vec::<f64>::new()),
        Err(Error::InvalidParameter {
            name: "value table source",
            ..
        })
    ));
}

/// Every decision of Value-Addition (both criteria, the paper's and the visited reading)
/// of Q-value reuse and of a random mapping over random Mountain Car 3D states equals the untabulated one:
/// the same offsets bit for bit and the same usage.
#[test]
fn decisions_equal_the_untabulated_ones() {
    let (source, _) = train_source(&LearningRun::paper_mc2d(30), 7).unwrap();
    // The box the experiment tabulates: mappings 4 and 6 feed a position into MC2D's
    // velocity, so the table reaches beyond MC2D's own box.
    let bounds = pool_reach().unwrap();
    let len =
        ValueTable::<Vec<f64>, Vec<f64>, Vec<u8>>::storage_len(source.meta(), &bounds).unwrap();
    assert_eq!(len, 120 * 1441 * 3);
    let reach = source_table(&source).unwrap();
    // MC2D's own box: mappings that feed a position into the velocity leave it, so that
    // one decision mixes cells read from the table with values computed by the source.
    let own = MountainCar2D::observation_box();
    let own_len =
        ValueTable::<Vec<f64>, Vec<f64>, Vec<u8>>::storage_len(source.meta(), &own).unwrap();
    let own = ValueTable::new(&source, &own, vec![0.0; own_len]).unwrap();
    let pool = mapping_pool();
    let visited = Reading {
        start: BestStart::Zero,
        recognition: Recognition::Visited,
        ..Reading::PAPER
    };
    for (method, reading) in [
        (
            TransferMethod::ValueAddition(Criterion::MeanQ),
            Reading::PAPER,
        ),
        (
            TransferMethod::ValueAddition(Criterion::MaxQ),
            Reading::PAPER,
        ),
        (TransferMethod::ValueAddition(Criterion::MeanQ), visited),
        (TransferMethod::QValueReuse { mapping: 0 }, Reading::PAPER),
        (TransferMethod::RandomMapping, Reading::PAPER),
    ] {
        for table in [&reach, &own] {
            decide_alike(method, reading, &source, table, &pool);
        }
    }
}

/// 5,000 decisions of `method` over random MC3D states (a quarter of them scaled beyond
/// the task's bounds, so that mapped states leave the table) from `source` and from
/// `table`: the same offsets bit for bit and the same usage.
fn decide_alike(
    method: TransferMethod,
    reading: Reading,
    source: &FrozenQ<Vec<f64>, Vec<u8>>,
    table: &ValueTable<'_, Vec<f64>, Vec<f64>, Vec<u8>>,
    pool: &[InterTaskMapping<IndexStateMapping>],
) {
    let mut plain = Transfer::new(method, source, pool)
        .unwrap()
        .with_reading(reading)
        .unwrap();
    let mut tabled = Transfer::new(method, table, pool)
        .unwrap()
        .with_reading(reading)
        .unwrap();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(8);
    let (mut ra, mut rb) = (
        Xoshiro256PlusPlus::seed_from_u64(9),
        Xoshiro256PlusPlus::seed_from_u64(9),
    );
    let (mut a, mut b) = ([0.0; 5], [0.0; 5]);
    for _ in 0..5_000 {
        let p = |rng: &mut Xoshiro256PlusPlus| {
            MIN_POSITION + (MAX_POSITION - MIN_POSITION) * uniform_f64(rng)
        };
        let v = |rng: &mut Xoshiro256PlusPlus| MAX_SPEED * (2.0 * uniform_f64(rng) - 1.0);
        let mut state = [p(&mut rng), p(&mut rng), v(&mut rng), v(&mut rng)];
        if uniform_below(&mut rng, 4) == 0 {
            state = state.map(|x| 3.0 * x);
        }
        let chosen = plain.offsets(&state, &mut ra, &mut a).unwrap();
        assert_eq!(tabled.offsets(&state, &mut rb, &mut b).unwrap(), chosen);
        assert_eq!(
            a.map(f64::to_bits),
            b.map(f64::to_bits),
            "{method:?} {state:?}"
        );
    }
    assert_eq!(plain.usage(), tabled.usage(), "{method:?}");
}
