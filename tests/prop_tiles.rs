//! Property tests of the tile coders: nearby points share tiles in proportion to their
//! distance, indices are always inside the table, and bad floats are errors, never panics.

use proptest::prelude::*;
use proptest::test_runner::TestCaseError;
use td_transfer::Error;
use td_transfer::keepaway::learn::KeepawayTiles;
use td_transfer::keepaway::state::state_len;
use td_transfer::tiles::{
    CollisionPolicy, CollisionTable, HashedTiles, IndexHashTable, JointTiling, MAX_COORDINATES,
    PerVariableTiling, PythonModTiles, TileIndexer, for_each_tiling,
};

/// `2^53`: a scaled input `|x · n|` at or above it is [`Error::CoordinateOutOfRange`].
const QUANT_LIMIT: f64 = 9_007_199_254_740_992.0;

fn gcd(a: u64, b: u64) -> u64 {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// A case of the sharing property: `n` tilings of `dims` floats of tile width
/// `2^width_exp`; the point `x` (on a grid of `2^-10` tile widths) and the point `x + d`
/// with `d = steps · 2^-10` tile widths along `axis`, `0 ≤ d < 1` tile width.
#[derive(Debug, Clone)]
struct Near {
    n: u32,
    width_exp: i32,
    x: Vec<i64>,
    axis: usize,
    steps: i64,
    action: i64,
}

fn near() -> impl Strategy<Value = Near> {
    (1u32..=64, -3i32..=3, 1usize..=4, 0i64..1024, 0i64..8).prop_flat_map(
        |(n, width_exp, dims, steps, action)| {
            (
                proptest::collection::vec(-(1i64 << 20)..(1i64 << 20), dims),
                0..dims,
            )
                .prop_map(move |(x, axis)| Near {
                    n,
                    width_exp,
                    x,
                    axis,
                    steps,
                    action,
                })
        },
    )
}

impl Near {
    /// The two points in the variables' own unit (tile width `2^width_exp`). Every value
    /// is a multiple of `2^(width_exp − 10)` below `2^(31 + width_exp)` in magnitude, so
    /// the points, their distance, the division by the width and the product with `n`
    /// are all exact in `f64`.
    fn points(&self) -> (Vec<f64>, Vec<f64>) {
        let w = 2f64.powi(self.width_exp);
        let unit = w / 1024.0;
        let a: Vec<f64> = self.x.iter().map(|&v| v as f64 * unit).collect();
        let mut b = a.clone();
        b[self.axis] += self.steps as f64 * unit;
        (a, b)
    }

    /// The same points scaled so that one unit is one tile width, as the tile coders take
    /// them.
    fn scaled(&self) -> (Vec<f64>, Vec<f64>) {
        let w = 2f64.powi(self.width_exp);
        let (a, b) = self.points();
        (
            a.iter().map(|v| v / w).collect(),
            b.iter().map(|v| v / w).collect(),
        )
    }

    /// The bounds `(low, high_before_collisions)` on the number of tilings in which the
    /// two points get the same index.
    ///
    /// Derivation. Only the coordinate along `axis` (dimension `i`) can differ. With
    /// `q = ⌊x_i·n⌋` and `q' = ⌊x'_i·n⌋` (exact here), `Δ = q' − q` lies in
    /// `[⌊d·n⌋, ⌈d·n⌉]` (`d` in tile widths) and `Δ ≤ n`. Tiling `t`'s coordinate is
    /// `⌊(q + t·k)/n⌋` with `k = 1 + 2i`, and it differs from `⌊(q' + t·k)/n⌋` exactly
    /// when the residue `r_t = (q + t·k) mod n` is in `[n − Δ, n)`. For `g = gcd(k, n)`
    /// the residues run through the `n/g` values `≡ q (mod g)`, each `g` times, and a window
    /// of `Δ` consecutive integers holds between `⌊Δ/g⌋` and `⌈Δ/g⌉` of them; so the
    /// number `D` of tilings whose coordinate vectors differ is in
    /// `[Δ − (g − 1), Δ + (g − 1)]`. Equal vectors get equal indices whatever the table,
    /// so at least `n − D ≥ n − ⌈d·n⌉ − (g − 1) ≥ n·(1 − d) − g` tilings share, with no
    /// slack for collisions. Different vectors share an index only through a collision,
    /// so at most `n − ⌊d·n⌋ + (g − 1) + C` share, `C` the collisions among the `D`
    /// differing tilings.
    fn bounds(&self) -> (i64, i64) {
        let n = i64::from(self.n);
        let k = 1 + 2 * self.axis as u64;
        let g = gcd(k, u64::from(self.n)) as i64;
        // d·n = steps·n / 1024 tile widths · tilings.
        let dn_floor = (self.steps * n).div_euclid(1024);
        let dn_ceil = (self.steps * n + 1023).div_euclid(1024);
        (n - dn_ceil - (g - 1), n - dn_floor + (g - 1))
    }
}

fn shared(a: &[u32], b: &[u32]) -> i64 {
    a.iter().zip(b).filter(|(x, y)| x == y).count() as i64
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// The fast hashed path with 2^32 entries. A differing tiling shares an index only if
    /// its two hashes agree in their top 32 bits, probability 2^-32 for the hash's
    /// well-mixed output; one collision is allowed for in the upper bound, since the
    /// chance of two among at most 64 differing tilings is below C(64, 2)·2^-64 < 2^-52
    /// per case.
    #[test]
    fn nearby_points_share_tiles_in_proportion_hashed(c in near()) {
        let (a, b) = c.scaled();
        let tiling = JointTiling::new(c.n).unwrap();
        let mut h = HashedTiles::new(32).unwrap();
        let n = c.n as usize;
        let (mut ta, mut tb) = (vec![0u32; n], vec![0u32; n]);
        tiling.tiles(&mut h, &a, &[c.action], &mut ta).unwrap();
        tiling.tiles(&mut h, &b, &[c.action], &mut tb).unwrap();
        let s = shared(&ta, &tb);
        let (low, high) = c.bounds();
        prop_assert!(s >= low, "{s} shared, at least {low} expected");
        prop_assert!(s <= high + 1, "{s} shared, at most {} expected", high + 1);
        if c.steps == 0 {
            prop_assert_eq!(s, c.n as i64);
        }
    }

    /// The generic (per-tiling) path through a count-only collision table of 2^16 entries:
    /// here collisions are common (up to 128 vectors in 65 536 entries), and the table
    /// counts them, so the upper bound takes the counted collisions `C` exactly.
    #[test]
    fn nearby_points_share_tiles_in_proportion_counted(c in near()) {
        let (a, b) = c.scaled();
        let mut table = CollisionTable::new(16, CollisionPolicy::CountOnly, vec![0u64; 1 << 16])
            .unwrap();
        let n = c.n as usize;
        let (mut ta, mut tb) = (vec![0u32; n], vec![0u32; n]);
        // `TileIndexer::index` per tiling: the provided method, not the fast path.
        let mut fill = |floats: &[f64], out: &mut [u32]| {
            for_each_tiling(c.n, floats, &[c.action], |t, coords| {
                out[t as usize] = table.index(coords)?;
                Ok(())
            })
        };
        fill(&a, &mut ta).unwrap();
        fill(&b, &mut tb).unwrap();
        let s = shared(&ta, &tb);
        let collisions = table.collisions() as i64;
        let (low, high) = c.bounds();
        prop_assert!(s >= low, "{s} shared, at least {low} expected");
        prop_assert!(
            s <= high + collisions,
            "{s} shared, at most {} expected ({collisions} collisions)",
            high + collisions
        );
    }
}

/// Finite floats of every magnitude: most in the range a task scales to, some huge (out
/// of the quantiser's range), subnormal or zero.
fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1.0e4..1.0e4f64,
        1 => proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO,
        1 => -1.0e15..1.0e15f64,
    ]
}

fn non_finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(f64::NEG_INFINITY),
        Just(-f64::NAN)
    ]
}

/// What a tile coder must return for `floats` and `n` tilings: `Ok` when every scaled
/// float is in range, else the error of the first bad float in order.
fn expected(floats: &[f64], n: u32) -> Result<(), Error> {
    for &x in floats {
        if !x.is_finite() {
            return Err(Error::NonFinite {
                what: "tile-coding input",
            });
        }
        if (x * f64::from(n)).abs() >= QUANT_LIMIT {
            return Err(Error::CoordinateOutOfRange);
        }
    }
    Ok(())
}

/// Checks one result against [`expected`] and, on success, every index against the
/// table size.
fn check(
    what: &str,
    got: Result<(), Error>,
    want: Result<(), Error>,
    out: &[u32],
    size: usize,
) -> Result<(), TestCaseError> {
    match (got, want) {
        (Ok(()), Ok(())) => {
            for &i in out {
                prop_assert!(
                    (i as usize) < size,
                    "{what}: index {i} of a table of {size}"
                );
            }
            Ok(())
        }
        (Err(e), Err(w)) => {
            // The error's kind; NonFinite's `what` text is the tile coder's own.
            prop_assert_eq!(
                core::mem::discriminant(&e),
                core::mem::discriminant(&w),
                "{}",
                what
            );
            Ok(())
        }
        (got, want) => Err(TestCaseError::fail(format!(
            "{what}: {got:?}, expected {want:?}"
        ))),
    }
}

/// Runs every tiler on `floats` and checks results and indices.
fn every_tiler(floats: &[f64], n: u32, bits: u32, action: i64) -> Result<(), TestCaseError> {
    let want = expected(floats, n);
    let nu = n as usize;
    let joint = JointTiling::new(n).unwrap();
    let per = PerVariableTiling::new(n).unwrap();
    let mut out = vec![u32::MAX; nu];
    let mut per_out = vec![u32::MAX; nu * floats.len()];
    let ints = [action];

    let mut hashed = HashedTiles::new(bits).unwrap();
    let size = hashed.table_size();
    check(
        "hashed joint",
        joint.tiles(&mut hashed, floats, &ints, &mut out),
        want,
        &out,
        size,
    )?;
    let mut all = vec![u32::MAX; 3 * nu];
    check(
        "hashed joint, 3 actions",
        joint.action_tiles(&mut hashed, floats, 3, &mut all),
        want,
        &all,
        size,
    )?;
    check(
        "hashed per-variable",
        per.tiles(&mut hashed, floats, &ints, &mut per_out),
        want,
        &per_out,
        size,
    )?;

    let m = 1 + (bits * 7919) % 5000;
    let mut modulo = PythonModTiles { m };
    check(
        "python modulo",
        joint.tiles(&mut modulo, floats, &ints, &mut out),
        want,
        &out,
        m as usize,
    )?;

    // A small index hash table, so that it fills and falls back to the modulo.
    let capacity = 1 + bits % 40;
    // Joint vectors hold `1 + floats + 1` coordinates, per-variable ones 4.
    let max_len = (2 + floats.len()).max(4);
    let (k, s) = IndexHashTable::<Vec<i64>, Vec<u32>>::storage_lengths(capacity, max_len);
    let mut iht = IndexHashTable::new(capacity, max_len, vec![0; k], vec![0; s]).unwrap();
    check(
        "IHT joint",
        joint.tiles(&mut iht, floats, &ints, &mut out),
        want,
        &out,
        capacity as usize,
    )?;
    check(
        "IHT per-variable",
        per.tiles(&mut iht, floats, &ints, &mut per_out),
        want,
        &per_out,
        capacity as usize,
    )?;

    let cbits = 1 + bits % 12;
    let mut count =
        CollisionTable::new(cbits, CollisionPolicy::CountOnly, vec![0u64; 1 << cbits]).unwrap();
    check(
        "count-only table",
        joint.tiles(&mut count, floats, &ints, &mut out),
        want,
        &out,
        1 << cbits,
    )?;
    let mut safe =
        CollisionTable::new(cbits, CollisionPolicy::Resolve, vec![0u64; 1 << cbits]).unwrap();
    let got = per.tiles(&mut safe, floats, &ints, &mut per_out);
    // A resolving table may fill up: TableFull is its documented error.
    if got != Err(Error::TableFull) {
        check("resolving table", got, want, &per_out, 1 << cbits)?;
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Finite inputs: `Ok` with every index inside the table, or
    /// `CoordinateOutOfRange` exactly when a scaled input is at least 2^53.
    #[test]
    fn indices_are_in_range_for_finite_inputs(
        floats in proptest::collection::vec(finite(), 1..=(MAX_COORDINATES - 2)),
        n in prop_oneof![1u32..=64, 65u32..=300],
        bits in 1u32..=32,
        action in any::<i64>(),
    ) {
        every_tiler(&floats, n, bits, action)?;
    }

    /// A NaN or an infinity anywhere among in-range floats is `NonFinite` from every tiler.
    #[test]
    fn non_finite_inputs_are_errors(
        mut floats in proptest::collection::vec(-1.0e4..1.0e4f64, 1..=8),
        bad in non_finite(),
        at in any::<proptest::sample::Index>(),
        n in 1u32..=64,
        bits in 1u32..=32,
    ) {
        let i = at.index(floats.len());
        floats[i] = bad;
        let refused = matches!(expected(&floats, n), Err(Error::NonFinite { .. }));
        prop_assert!(refused);
        every_tiler(&floats, n, bits, 1)?;
    }

    /// Keepaway's per-variable coder over its state variables with any widths: indices in
    /// range, non-finite states refused.
    #[test]
    fn keepaway_features_are_in_range(
        (k, t) in (2usize..=6).prop_flat_map(|k| (Just(k), 1..k)),
        state in proptest::collection::vec(prop_oneof![9 => -1.0e3..1.0e3f64, 1 => non_finite()], 31),
        bits in 1u32..=24,
    ) {
        let len = state_len(k, t);
        let state = &state[..len];
        let tiles = KeepawayTiles::new(k, t).unwrap();
        let mut h = HashedTiles::new(bits).unwrap();
        let mut out = vec![u32::MAX; k * tiles.tiles_per_action()];
        let got = tiles.features(&mut h, state, &mut out);
        if state.iter().all(|x| x.is_finite()) {
            prop_assert!(got.is_ok(), "{got:?}");
            prop_assert!(out.iter().all(|&i| (i as usize) < h.table_size()));
        } else {
            let refused = matches!(got, Err(Error::NonFinite { .. }));
            prop_assert!(refused, "{:?}", got);
        }
    }
}
