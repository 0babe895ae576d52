//! `TabulatedTiles` gives `HashedTiles`' indices (issue 14: the speed-up of the keepaway
//! learners' tile coding may change no number): the tabulated shape for values inside
//! the table, on its edges, beyond it and negative, every other shape, the joint paths,
//! and the errors.

use rand_core::SeedableRng;
use td_transfer::Xoshiro256PlusPlus;
use td_transfer::rng::{uniform_below, uniform_f64};
use td_transfer::tiles::{HashedTiles, TabulatedTiles, TileIndexer};
use td_transfer::{Error, keepaway::learn::KeepawayTiles};
use td_transfer_lab::keepaway::run::keeper_indexer;

fn value(rng: &mut Xoshiro256PlusPlus, limit: f64) -> f64 {
    match uniform_below(rng, 8) {
        0 => -limit * uniform_f64(rng),
        1 => limit + 2.0 * limit * uniform_f64(rng),
        2 => [
            0.0,
            -0.0,
            limit,
            limit - 1.0,
            limit - 1e-9,
            1.0 / 32.0,
            1e300,
            f64::NAN,
        ][uniform_below(rng, 8) as usize],
        _ => limit * uniform_f64(rng),
    }
}

#[test]
fn per_variable_tiles_are_the_hashed_ones() {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(21);
    for (k, t) in [(3, 2), (4, 3), (6, 5)] {
        let mut table = keeper_indexer(k, t).unwrap();
        let mut hashed = HashedTiles::new(18).unwrap();
        let vars = KeepawayTiles::new(k, t).unwrap().tiles_per_action() / 32;
        let (mut a, mut b) = (vec![0u32; k * 32 * vars], vec![0u32; k * 32 * vars]);
        for _ in 0..3000 {
            let x: Vec<f64> = (0..vars).map(|_| value(&mut rng, 19.0)).collect();
            let ra = hashed.per_variable_action_tiles(32, &x, k, &mut a);
            let rb = table.per_variable_action_tiles(32, &x, k, &mut b);
            if ra.is_ok() {
                assert_eq!(a, b, "{k}v{t} at {x:?}");
            }
            assert_eq!(ra, rb, "{k}v{t} at {x:?}");
        }
        // Other shapes take the hashed path.
        let x = [1.5, 2.5];
        let (mut a, mut b) = (vec![0u32; 2 * 8 * 2], vec![0u32; 2 * 8 * 2]);
        hashed.per_variable_action_tiles(8, &x, 2, &mut a).unwrap();
        table.per_variable_action_tiles(8, &x, 2, &mut b).unwrap();
        assert_eq!(a, b);
        let (mut a, mut b) = (vec![0u32; 3 * 14], vec![0u32; 3 * 14]);
        hashed.joint_action_tiles(14, &x, 3, &mut a).unwrap();
        table.joint_action_tiles(14, &x, 3, &mut b).unwrap();
        assert_eq!(a, b);
        assert_eq!(hashed.index(&[1, 2, 3]), table.index(&[1, 2, 3]));
        assert_eq!(table.table_size(), 1 << 18);
        let short = vec![0u32; 3];
        assert_eq!(
            hashed.per_variable_action_tiles(32, &vec![1.0; vars], k, &mut short.clone()),
            table.per_variable_action_tiles(32, &vec![1.0; vars], k, &mut short.clone()),
        );
    }
}

#[test]
fn bad_tables_are_refused() {
    let h = HashedTiles::new(10).unwrap();
    assert!(matches!(
        TabulatedTiles::new(h, 4, 2, 3, 5, vec![0u32; 4 * 2 * 3 * 5 - 1]),
        Err(Error::LengthMismatch { .. })
    ));
    for (n, v, a, c) in [(0, 2, 3, 5), (4, 0, 3, 5), (4, 2, 0, 5), (4, 2, 3, 1)] {
        assert!(matches!(
            TabulatedTiles::new(h, n, v, a, c, Vec::new()),
            Err(Error::InvalidParameter { .. })
        ));
    }
    assert!(TabulatedTiles::new(h, 4, 2, 3, 5, vec![0u32; 120]).is_ok());
}
