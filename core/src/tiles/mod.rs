//! Tile coding (CMAC): tiles3-compatible coordinates, fixed-width hashing, tiles3's
//! index hash table, Sutton-style collision tables, and the two tiling layouts the
//! paper's domains use.
//!
//! The pieces compose: [`for_each_tiling`] computes coordinate vectors, a
//! [`TileIndexer`] turns each into a table index, and a layout ([`JointTiling`] or
//! [`PerVariableTiling`]) decides which floats are tiled together.
//!
//! # References
//! - R. S. Sutton, Tile Coding Software v3.0beta (`tiles3.py`) and v2 (`tiles2.cc`).
//! - J. S. Albus, "A new approach to manipulator control: the cerebellar model
//!   articulation controller (CMAC)", 1975.

mod collision;
pub(crate) mod coords;
pub(crate) mod fast;
mod hash;
mod iht;
mod memo;
mod table;

pub use collision::{CollisionPolicy, CollisionTable};
pub use coords::{MAX_COORDINATES, for_each_tiling, quantize, tiling_coordinates};
pub use hash::{
    CHECK_SEED, HASH_SEED, hash_coordinates, hash_coordinates_seeded, python_int_hash,
    python_mod_index, python_tuple_hash, table_index,
};
pub use iht::IndexHashTable;
pub use memo::{MEMO_TILES, MEMO_TILINGS, TileMemo};
pub use table::TabulatedTiles;

use crate::error::Error;

/// Turns one tiling's coordinate vector into an index of a weight table.
pub trait TileIndexer {
    /// The number of weights an index may address: every returned index is below it.
    fn table_size(&self) -> usize;

    /// The index of `coords`.
    ///
    /// # Errors
    /// Implementation-specific; see each implementor.
    fn index(&mut self, coords: &[i64]) -> Result<u32, Error>;

    /// The indices of every tiling of a joint tiling: `out[t]` is the index of tiling
    /// `t`'s coordinates ([`for_each_tiling`]) of `floats` with `ints` appended, for
    /// `out.len() == num_tilings`.
    ///
    /// The provided method calls [`TileIndexer::index`] once per tiling; an indexer may
    /// override it with a faster computation of the same indices ([`HashedTiles`] does).
    /// [`JointTiling::tiles`] and [`PerVariableTiling::tiles`] call it.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] when `out.len() != num_tilings`, the errors of
    /// [`for_each_tiling`] and of [`TileIndexer::index`].
    fn joint_tiles(
        &mut self,
        num_tilings: u32,
        floats: &[f64],
        ints: &[i64],
        out: &mut [u32],
    ) -> Result<(), Error> {
        crate::error::check_len("tile output", num_tilings as usize, out.len())?;
        for_each_tiling(num_tilings, floats, ints, |t, coords| {
            out[t as usize] = self.index(coords)?;
            Ok(())
        })
    }

    /// [`TileIndexer::joint_tiles`] of `floats` with the single int `a` for every action
    /// `a` in `0..num_actions`, written action-major to
    /// `out[a · num_tilings .. (a + 1) · num_tilings]`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `out.len() == num_actions · num_tilings`,
    /// [`Error::InvalidParameter`] if that product overflows a `usize`, and the errors of
    /// [`TileIndexer::joint_tiles`].
    fn joint_action_tiles(
        &mut self,
        num_tilings: u32,
        floats: &[f64],
        num_actions: usize,
        out: &mut [u32],
    ) -> Result<(), Error> {
        each_action(num_actions, num_tilings as usize, out, |ints, chunk| {
            self.joint_tiles(num_tilings, floats, ints, chunk)
        })
    }

    /// [`TileIndexer::joint_action_tiles`], free to reuse what the previous call through
    /// the same `memo` computed: the same indices whatever `memo` holds.
    ///
    /// The provided method ignores `memo`; [`HashedTiles`] finishes only the tilings
    /// whose hash state changed since the previous call ([`TileMemo`]), which is most of
    /// the work saved when consecutive states are close.
    ///
    /// # Errors
    /// As [`TileIndexer::joint_action_tiles`]; an error leaves `memo` as it was.
    fn joint_action_tiles_memo(
        &mut self,
        num_tilings: u32,
        floats: &[f64],
        num_actions: usize,
        memo: &mut TileMemo,
        out: &mut [u32],
    ) -> Result<(), Error> {
        let _ = memo;
        self.joint_action_tiles(num_tilings, floats, num_actions, out)
    }

    /// The tiles of a [`PerVariableTiling`] of `floats` with the single int `a` for every
    /// action `a` in `0..num_actions`, written action-major: action `a`'s
    /// `num_tilings · floats.len()` tiles (variable-major) start at
    /// `a · num_tilings · floats.len()`.
    ///
    /// The provided method calls [`PerVariableTiling::tiles`] once per action;
    /// [`HashedTiles`] overrides it with the same indices, hashing each tiling's prefix
    /// once for all actions.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `out.len() == num_actions · num_tilings ·
    /// floats.len()`, and the errors of [`PerVariableTiling::tiles`].
    fn per_variable_action_tiles(
        &mut self,
        num_tilings: u32,
        floats: &[f64],
        num_actions: usize,
        out: &mut [u32],
    ) -> Result<(), Error> {
        let tiling = PerVariableTiling::new(num_tilings)?;
        each_action(
            num_actions,
            tiling.active_tiles(floats.len()),
            out,
            |ints, chunk| tiling.tiles(self, floats, ints, chunk),
        )
    }
}

/// A borrowed indexer indexes as the indexer itself, fast paths included (so a coder that
/// owns its indexer can also borrow one).
impl<T: TileIndexer + ?Sized> TileIndexer for &mut T {
    fn table_size(&self) -> usize {
        (**self).table_size()
    }
    fn index(&mut self, coords: &[i64]) -> Result<u32, Error> {
        (**self).index(coords)
    }
    fn joint_tiles(
        &mut self,
        num_tilings: u32,
        floats: &[f64],
        ints: &[i64],
        out: &mut [u32],
    ) -> Result<(), Error> {
        (**self).joint_tiles(num_tilings, floats, ints, out)
    }
    fn joint_action_tiles(
        &mut self,
        num_tilings: u32,
        floats: &[f64],
        num_actions: usize,
        out: &mut [u32],
    ) -> Result<(), Error> {
        (**self).joint_action_tiles(num_tilings, floats, num_actions, out)
    }
    fn joint_action_tiles_memo(
        &mut self,
        num_tilings: u32,
        floats: &[f64],
        num_actions: usize,
        memo: &mut TileMemo,
        out: &mut [u32],
    ) -> Result<(), Error> {
        (**self).joint_action_tiles_memo(num_tilings, floats, num_actions, memo, out)
    }
    fn per_variable_action_tiles(
        &mut self,
        num_tilings: u32,
        floats: &[f64],
        num_actions: usize,
        out: &mut [u32],
    ) -> Result<(), Error> {
        (**self).per_variable_action_tiles(num_tilings, floats, num_actions, out)
    }
}

/// Checks that `out` holds `num_actions · per_action` features, then calls
/// `tiles(&[a], chunk)` for each action `a` with its `per_action` features (once with no
/// int and all of `out` when `per_action` is 0, so that the tiler still checks its inputs).
fn each_action(
    num_actions: usize,
    per_action: usize,
    out: &mut [u32],
    mut tiles: impl FnMut(&[i64], &mut [u32]) -> Result<(), Error>,
) -> Result<(), Error> {
    check_feature_output(num_actions, per_action, out.len())?;
    if per_action == 0 {
        return tiles(&[], out);
    }
    for (a, chunk) in out.chunks_exact_mut(per_action).enumerate() {
        tiles(&[a as i64], chunk)?;
    }
    Ok(())
}

/// # Errors
/// [`too_many_features`] when `num_actions · per_action` overflows a `usize`, and
/// [`Error::LengthMismatch`] unless `out_len` equals it.
fn check_feature_output(
    num_actions: usize,
    per_action: usize,
    out_len: usize,
) -> Result<(), Error> {
    let Some(total) = num_actions.checked_mul(per_action) else {
        return Err(too_many_features());
    };
    crate::error::check_len("feature output", total, out_len)
}

/// The error for `num_actions · num_tilings` features that do not fit a `usize`.
fn too_many_features() -> Error {
    Error::InvalidParameter {
        name: "num_actions",
        expected: "num_actions * num_tilings to fit a usize",
    }
}

/// Hashing into `2^bits` entries with the version-1 tile hash and no memory: the fast
/// default. Collisions are silent, as with tiles2's `GetTiles(…, int memory, …)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct HashedTiles {
    bits: u32,
}

impl HashedTiles {
    /// A table of `2^bits` entries.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `bits` is not in `1..=32`.
    pub fn new(bits: u32) -> Result<Self, Error> {
        if (1..=32).contains(&bits) {
            Ok(Self { bits })
        } else {
            Err(Error::InvalidParameter {
                name: "bits",
                expected: "1..=32",
            })
        }
    }

    /// log2 of the table size.
    pub fn bits(&self) -> u32 {
        self.bits
    }
}

impl TileIndexer for HashedTiles {
    fn table_size(&self) -> usize {
        1usize << self.bits
    }

    /// Never fails.
    #[inline]
    fn index(&mut self, coords: &[i64]) -> Result<u32, Error> {
        Ok(table_index(hash_coordinates(coords), self.bits))
    }

    /// The same indices as the provided method, without a per-tiling coordinate vector
    /// or division.
    fn joint_tiles(
        &mut self,
        num_tilings: u32,
        floats: &[f64],
        ints: &[i64],
        out: &mut [u32],
    ) -> Result<(), Error> {
        fast::joint_tiles(self.bits, num_tilings, floats, ints, out)
    }

    /// The same indices as the provided method; each tiling's hash prefix is computed
    /// once and finished for every action.
    fn joint_action_tiles(
        &mut self,
        num_tilings: u32,
        floats: &[f64],
        num_actions: usize,
        out: &mut [u32],
    ) -> Result<(), Error> {
        fast::joint_action_tiles(self.bits, num_tilings, floats, num_actions, out)
    }

    /// The same indices; only the tilings whose hash state differs from `memo`'s are
    /// finished for every action.
    fn joint_action_tiles_memo(
        &mut self,
        num_tilings: u32,
        floats: &[f64],
        num_actions: usize,
        memo: &mut TileMemo,
        out: &mut [u32],
    ) -> Result<(), Error> {
        memo::joint_action_tiles_memo(self.bits, num_tilings, floats, num_actions, memo, out)
    }

    fn per_variable_action_tiles(
        &mut self,
        num_tilings: u32,
        floats: &[f64],
        num_actions: usize,
        out: &mut [u32],
    ) -> Result<(), Error> {
        let n = PerVariableTiling::new(num_tilings)?.num_tilings() as usize;
        let per_action = n * floats.len();
        check_feature_output(num_actions, per_action, out.len())?;
        for (v, &x) in floats.iter().enumerate() {
            fast::for_each_variable_action_tile(
                self.bits,
                num_tilings,
                x,
                v,
                num_actions,
                // `a · per_action + v · n + t < num_actions · per_action == out.len()`.
                |a, t, i| out[a * per_action + v * n + t] = i,
            )?;
        }
        Ok(())
    }
}

/// tiles3 with an integer table size: CPython's tuple hash modulo `m`. Only for exact
/// comparisons with tiles3; it is slower than [`HashedTiles`] and any `m` is allowed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PythonModTiles {
    /// The table size `m`, at least 1.
    pub m: u32,
}

impl TileIndexer for PythonModTiles {
    fn table_size(&self) -> usize {
        self.m.max(1) as usize
    }

    fn index(&mut self, coords: &[i64]) -> Result<u32, Error> {
        Ok(python_mod_index(coords, self.m))
    }
}

impl<K, S> TileIndexer for IndexHashTable<K, S>
where
    K: AsRef<[i64]> + AsMut<[i64]>,
    S: AsRef<[u32]> + AsMut<[u32]>,
{
    fn table_size(&self) -> usize {
        self.capacity() as usize
    }

    /// # Errors
    /// [`Error::LengthMismatch`] for a vector longer than the table's `max_len`.
    fn index(&mut self, coords: &[i64]) -> Result<u32, Error> {
        IndexHashTable::index(self, coords)
    }
}

impl<S: AsRef<[u64]> + AsMut<[u64]>> TileIndexer for CollisionTable<S> {
    fn table_size(&self) -> usize {
        self.size()
    }

    /// # Errors
    /// [`Error::TableFull`] under [`CollisionPolicy::Resolve`] when the table is full.
    fn index(&mut self, coords: &[i64]) -> Result<u32, Error> {
        CollisionTable::index(self, coords)
    }
}

/// All floats tiled together by `num_tilings` tilings (Mountain Car: 14 tilings of the
/// 2-D or 4-D state, with the action as an int). One index per tiling.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct JointTiling {
    num_tilings: u32,
}

impl JointTiling {
    /// `num_tilings` overlapping tilings.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `num_tilings` is 0.
    pub fn new(num_tilings: u32) -> Result<Self, Error> {
        if num_tilings == 0 {
            return Err(Error::InvalidParameter {
                name: "num_tilings",
                expected: "at least 1",
            });
        }
        Ok(Self { num_tilings })
    }

    /// The number of tilings, which is the number of active tiles.
    pub fn num_tilings(&self) -> u32 {
        self.num_tilings
    }

    /// Writes one index per tiling into `out` (tiles3's `tiles(table, n, floats, ints)`).
    ///
    /// `floats` are already scaled so that one unit is one tile width.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] when `out.len() != num_tilings`, and the errors of
    /// [`for_each_tiling`] and of the indexer.
    pub fn tiles<I: TileIndexer + ?Sized>(
        &self,
        indexer: &mut I,
        floats: &[f64],
        ints: &[i64],
        out: &mut [u32],
    ) -> Result<(), Error> {
        indexer.joint_tiles(self.num_tilings, floats, ints, out)
    }

    /// The features of every action for a learner: for action `a` in `0..num_actions`,
    /// the tiles of `floats` with the int `a`, written to
    /// `out[a · num_tilings .. (a + 1) · num_tilings]` (the layout of
    /// [`crate::sarsa::Observation::features`] and of Sutton's Mountain Car code).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] unless `out.len() == num_actions · num_tilings`,
    /// [`Error::InvalidParameter`] if that product overflows a `usize`, and the errors of
    /// [`JointTiling::tiles`].
    pub fn action_tiles<I: TileIndexer + ?Sized>(
        &self,
        indexer: &mut I,
        floats: &[f64],
        num_actions: usize,
        out: &mut [u32],
    ) -> Result<(), Error> {
        indexer.joint_action_tiles(self.num_tilings, floats, num_actions, out)
    }
}

/// Each float tiled alone by `num_tilings` one-dimensional tilings, with the variable's
/// index appended to the ints (Keepaway: 32 tilings per state variable, ints
/// `[action, variable]` as in the keepaway framework's learner). `num_tilings` indices per
/// variable, variable-major.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PerVariableTiling {
    num_tilings: u32,
}

/// The most ints a [`PerVariableTiling`] call may carry besides the variable index.
pub const MAX_PER_VARIABLE_INTS: usize = 8;

impl PerVariableTiling {
    /// `num_tilings` one-dimensional tilings per variable.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `num_tilings` is 0.
    pub fn new(num_tilings: u32) -> Result<Self, Error> {
        JointTiling::new(num_tilings).map(|j| Self {
            num_tilings: j.num_tilings,
        })
    }

    /// The number of tilings per variable.
    pub fn num_tilings(&self) -> u32 {
        self.num_tilings
    }

    /// The number of active tiles per call: `num_tilings · num_floats`.
    pub fn active_tiles(&self, num_floats: usize) -> usize {
        self.num_tilings as usize * num_floats
    }

    /// Writes `num_tilings` indices for each float in turn into `out`; float `i` is tiled
    /// with the coordinates `[t, q, ints…, i]`.
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] when `out.len() != num_tilings · floats.len()`,
    /// [`Error::InvalidParameter`] for more than [`MAX_PER_VARIABLE_INTS`] ints, and the
    /// errors of [`for_each_tiling`] and of the indexer.
    pub fn tiles<I: TileIndexer + ?Sized>(
        &self,
        indexer: &mut I,
        floats: &[f64],
        ints: &[i64],
        out: &mut [u32],
    ) -> Result<(), Error> {
        let n = self.num_tilings as usize;
        crate::error::check_len("tile output", n * floats.len(), out.len())?;
        if ints.len() > MAX_PER_VARIABLE_INTS {
            return Err(Error::InvalidParameter {
                name: "ints",
                expected: "at most MAX_PER_VARIABLE_INTS values",
            });
        }
        let mut all_ints = [0i64; MAX_PER_VARIABLE_INTS + 1];
        all_ints[..ints.len()].copy_from_slice(ints);
        let all_ints = &mut all_ints[..=ints.len()];
        for (v, (&x, chunk)) in floats.iter().zip(out.chunks_exact_mut(n)).enumerate() {
            all_ints[ints.len()] = v as i64;
            indexer.joint_tiles(self.num_tilings, &[x], all_ints, chunk)?;
        }
        Ok(())
    }

    /// The features of every action for a learner: for action `a` in `0..num_actions`,
    /// the tiles of `floats` with the int `a` ([`PerVariableTiling::tiles`]), written to
    /// the `a`-th block of `num_tilings · floats.len()` values of `out` (the layout of
    /// [`crate::sarsa::Observation::features`]).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] for a wrong `out`, [`Error::InvalidParameter`] if
    /// `num_actions · num_tilings · floats.len()` overflows a `usize`, and the errors of
    /// [`PerVariableTiling::tiles`].
    pub fn action_tiles<I: TileIndexer + ?Sized>(
        &self,
        indexer: &mut I,
        floats: &[f64],
        num_actions: usize,
        out: &mut [u32],
    ) -> Result<(), Error> {
        indexer.per_variable_action_tiles(self.num_tilings, floats, num_actions, out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_variable_tiling_is_one_joint_tiling_per_variable() {
        let per = PerVariableTiling::new(4).unwrap();
        let joint = JointTiling::new(4).unwrap();
        let mut h = HashedTiles::new(16).unwrap();
        let floats = [-1.7, 0.25, 3.0];
        let mut out = [0u32; 12];
        per.tiles(&mut h, &floats, &[2], &mut out).unwrap();
        for (v, &x) in floats.iter().enumerate() {
            let mut one = [0u32; 4];
            joint.tiles(&mut h, &[x], &[2, v as i64], &mut one).unwrap();
            assert_eq!(&out[4 * v..4 * v + 4], &one);
        }
        assert!(per.tiles(&mut h, &floats, &[2], &mut out[..11]).is_err());
        assert_eq!(per.active_tiles(3), 12);
    }

    #[test]
    fn per_variable_action_tiles_are_one_call_per_action() {
        let per = PerVariableTiling::new(5).unwrap();
        let floats = [-1.7, 0.25, 3.0, 1e4];
        let mut fast = [0u32; 60];
        let mut want = [0u32; 20];
        for indexer in [HashedTiles::new(18).unwrap(), HashedTiles::new(3).unwrap()] {
            let mut h = indexer;
            per.action_tiles(&mut h, &floats, 3, &mut fast).unwrap();
            // The provided (reference) method through an indexer that does not override it.
            let mut plain = Plain(h);
            let mut reference = [0u32; 60];
            per.action_tiles(&mut plain, &floats, 3, &mut reference)
                .unwrap();
            assert_eq!(fast, reference);
            for a in 0..3 {
                per.tiles(&mut h, &floats, &[a as i64], &mut want).unwrap();
                assert_eq!(&fast[20 * a..20 * (a + 1)], &want);
            }
            assert!(
                per.action_tiles(&mut h, &floats, 3, &mut fast[..59])
                    .is_err()
            );
        }

        struct Plain(HashedTiles);
        impl TileIndexer for Plain {
            fn table_size(&self) -> usize {
                self.0.table_size()
            }
            fn index(&mut self, coords: &[i64]) -> Result<u32, Error> {
                self.0.index(coords)
            }
        }
    }

    #[test]
    fn collision_table_counts_and_resolves() {
        // A 2-entry table: three distinct vectors must collide somewhere.
        let vectors: [&[i64]; 3] = [&[1], &[2], &[3]];
        let mut count = CollisionTable::new(1, CollisionPolicy::CountOnly, [0u64; 2]).unwrap();
        for v in vectors {
            count.index(v).unwrap();
        }
        assert_eq!(count.calls(), 3);
        assert_eq!(count.clear_hits() + count.collisions(), 3);
        assert!(count.collisions() >= 1);
        // Count-only gives the plain hash index.
        let mut plain = HashedTiles::new(1).unwrap();
        assert_eq!(count.index(&[3]).unwrap(), plain.index(&[3]).unwrap());

        let mut safe = CollisionTable::new(1, CollisionPolicy::Resolve, [0u64; 2]).unwrap();
        let a = safe.index(&[1]).unwrap();
        let b = safe.index(&[2]).unwrap();
        assert_ne!(a, b, "resolved vectors get distinct entries");
        assert_eq!(safe.index(&[1]).unwrap(), a, "lookups are stable");
        assert_eq!(safe.usage(), 2);
        assert_eq!(safe.index(&[3]), Err(Error::TableFull));
        assert!(CollisionTable::new(0, CollisionPolicy::Resolve, [0u64; 1]).is_err());
        assert!(CollisionTable::new(2, CollisionPolicy::Resolve, [0u64; 3]).is_err());
    }

    /// Regression (fuzz target `tiles`, input `[7, 0, 0, 63, 6, 254]`): the tiles of no
    /// actions with `u32::MAX` tilings and an empty output looped over all 2^32 tilings
    /// (a hang with no floats) and, with 2 floats, overflowed `2 · dims · n²` in the fast
    /// path's dispatch (a panic). Now they return at once.
    #[test]
    fn action_tiles_of_no_actions_with_huge_tilings_return_at_once() {
        let joint = JointTiling::new(u32::MAX).unwrap();
        let mut h = HashedTiles::new(20).unwrap();
        for floats in [
            &[][..],
            &[0.5][..],
            &[0.5, -0.5][..],
            &[1.0, 2.0, 3.0, 4.0][..],
        ] {
            assert_eq!(joint.action_tiles(&mut h, floats, 0, &mut []), Ok(()));
        }
        // Validation still comes first.
        assert_eq!(
            joint.action_tiles(&mut h, &[f64::NAN], 0, &mut []),
            Err(Error::NonFinite {
                what: "tile-coding input"
            })
        );
        let mut m = PythonModTiles { m: 7 };
        assert_eq!(joint.action_tiles(&mut m, &[0.5, -0.5], 0, &mut []), Ok(()));
    }

    /// The same two faults in the per-variable action tiles (added after the fuzz runs,
    /// with the same pattern): no actions with `u32::MAX` tilings looped over every
    /// tiling, and `num_actions · per_action` overflowed (a panic).
    #[test]
    fn per_variable_action_tiles_of_no_or_too_many_actions() {
        let per = PerVariableTiling::new(u32::MAX).unwrap();
        let mut h = HashedTiles::new(20).unwrap();
        assert_eq!(per.action_tiles(&mut h, &[0.5, -0.5], 0, &mut []), Ok(()));
        assert_eq!(
            per.action_tiles(&mut h, &[f64::NAN], 0, &mut []),
            Err(Error::NonFinite {
                what: "tile-coding input"
            })
        );
        let per = PerVariableTiling::new(2).unwrap();
        let mut out = [0u32; 4];
        let want = Err(too_many_features());
        assert_eq!(per.action_tiles(&mut h, &[0.5], usize::MAX, &mut out), want);
        let mut m = PythonModTiles { m: 7 };
        assert_eq!(per.action_tiles(&mut m, &[0.5], usize::MAX, &mut out), want);
        assert_eq!(out, [0; 4]);
    }

    /// Regression: `num_actions · num_tilings` overflowed (a panic) for a huge action
    /// count; it is now an error, in the fast path and the provided method alike.
    #[test]
    fn action_tiles_with_an_overflowing_feature_count_are_an_error() {
        let joint = JointTiling::new(2).unwrap();
        let mut out = [0u32; 4];
        let want = Err(too_many_features());
        let mut h = HashedTiles::new(8).unwrap();
        assert_eq!(
            joint.action_tiles(&mut h, &[0.5], usize::MAX, &mut out),
            want
        );
        let mut m = PythonModTiles { m: 7 };
        assert_eq!(
            joint.action_tiles(&mut m, &[0.5], usize::MAX, &mut out),
            want
        );
        assert_eq!(out, [0; 4]);
    }

    #[test]
    fn joint_action_tiles_are_the_tiles_of_each_action() {
        let joint = JointTiling::new(3).unwrap();
        let mut h = HashedTiles::new(12).unwrap();
        let mut all = [0u32; 6];
        joint
            .action_tiles(&mut h, &[0.5, -0.5], 2, &mut all)
            .unwrap();
        let mut one = [0u32; 3];
        joint.tiles(&mut h, &[0.5, -0.5], &[1], &mut one).unwrap();
        assert_eq!(&all[3..], &one);
        assert!(HashedTiles::new(33).is_err());
    }
}
