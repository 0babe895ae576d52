//! Fixed-width hashes of tile coordinates.
//!
//! [`hash_coordinates`] is the project's own tile hash ("td-transfer tile hash, version 1").
//! It is defined on `u64` arithmetic only, so it gives the same index on every target,
//! whatever the pointer width or the platform's `rand()`. The golden vectors in
//! `tests/data/tile_hash.txt` pin it, and `tests/data/gen_tile_hash.py` is a reference
//! implementation of the same specification.
//!
//! [`python_tuple_hash`] reproduces CPython's (3.8 and later, 64-bit) `hash()` of a tuple
//! of ints, which tiles3 uses when it is given an integer table size and when its index
//! hash table overflows. It exists only so that results can be compared with tiles3
//! exactly.

/// The seed of the index hash of version 1 (the first 64 fractional bits of π).
pub const HASH_SEED: u64 = 0x243F_6A88_85A3_08D3;
/// The seed of the independent check hash that collision tables keep per entry (the next
/// 64 fractional bits of π).
pub const CHECK_SEED: u64 = 0x1319_8A2E_0370_7344;

const MIX: u64 = 0x9E37_79B9_7F4A_7C15;

/// Hashes a coordinate vector with a given seed.
///
/// Specification, all arithmetic on `u64`, wrapping:
/// ```text
/// h = seed XOR n                        (n = number of coordinates)
/// for each coordinate c (i64 reinterpreted as u64):
///     h = (h XOR c) * 0x9E3779B97F4A7C15
///     h = h XOR (h >> 32)
/// h = fmix64(h)                         (MurmurHash3's finaliser)
/// ```
/// where `fmix64(h)`: `h ^= h >> 33; h *= 0xFF51AFD7ED558CCD; h ^= h >> 33;
/// h *= 0xC4CEB9FE1A85EC53; h ^= h >> 33`.
#[inline]
pub fn hash_coordinates_seeded(seed: u64, coords: &[i64]) -> u64 {
    let h = coords
        .iter()
        .fold(seed ^ coords.len() as u64, |h, &c| mix(h, c as u64));
    fmix64(h)
}

/// One coordinate step of the version-1 hash.
#[inline(always)]
pub(crate) fn mix(h: u64, c: u64) -> u64 {
    let h = (h ^ c).wrapping_mul(MIX);
    h ^ (h >> 32)
}

/// The version-1 tile hash of a coordinate vector: [`hash_coordinates_seeded`] with
/// [`HASH_SEED`].
#[inline]
pub fn hash_coordinates(coords: &[i64]) -> u64 {
    hash_coordinates_seeded(HASH_SEED, coords)
}

/// The index of a 64-bit hash in a table of `2^bits` entries: its top `bits` bits.
///
/// `bits` must be in `1..=32`; [`crate::tiles::HashedTiles::new`] checks it.
#[inline]
pub fn table_index(hash: u64, bits: u32) -> u32 {
    debug_assert!((1..=32).contains(&bits));
    (hash >> (64 - bits)) as u32
}

#[inline(always)]
pub(crate) fn fmix64(mut h: u64) -> u64 {
    h ^= h >> 33;
    h = h.wrapping_mul(0xFF51_AFD7_ED55_8CCD);
    h ^= h >> 33;
    h = h.wrapping_mul(0xC4CE_B9FE_1A85_EC53);
    h ^ (h >> 33)
}

/// CPython's `hash()` of an int on a 64-bit build: the value modulo 2^61 − 1, with the
/// sign kept, and −1 replaced by −2.
pub fn python_int_hash(value: i64) -> i64 {
    const MODULUS: u64 = (1 << 61) - 1;
    let magnitude = (value.unsigned_abs() % MODULUS) as i64;
    let h = if value < 0 { -magnitude } else { magnitude };
    if h == -1 { -2 } else { h }
}

/// CPython's `hash()` of a tuple of ints on a 64-bit build (the xxHash-based tuple hash of
/// CPython 3.8 and later).
pub fn python_tuple_hash(items: &[i64]) -> i64 {
    const P1: u64 = 11_400_714_785_074_694_791;
    const P2: u64 = 14_029_467_366_897_019_727;
    const P5: u64 = 2_870_177_450_012_600_261;
    let mut acc = P5;
    for &item in items {
        let lane = python_int_hash(item) as u64;
        acc = acc.wrapping_add(lane.wrapping_mul(P2));
        acc = acc.rotate_left(31);
        acc = acc.wrapping_mul(P1);
    }
    acc = acc.wrapping_add(items.len() as u64 ^ (P5 ^ 3_527_539));
    if acc == u64::MAX {
        1_546_275_796
    } else {
        acc as i64
    }
}

/// tiles3's index for an integer table size `m`: `hash(tuple(coords)) % m` with Python's
/// floor modulo, so the result is in `0..m`.
pub fn python_mod_index(coords: &[i64], m: u32) -> u32 {
    python_tuple_hash(coords).rem_euclid(i64::from(m.max(1))) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn python_int_hash_edge_cases() {
        assert_eq!(python_int_hash(0), 0);
        assert_eq!(python_int_hash(-1), -2);
        assert_eq!(python_int_hash(-2), -2);
        assert_eq!(python_int_hash((1 << 61) - 1), 0);
        assert_eq!(python_int_hash(1 << 61), 1);
        assert_eq!(python_int_hash(i64::MIN), -4);
    }

    #[test]
    fn python_tuple_hash_known_values() {
        // hash(()) and hash((1, 2)) on CPython 3.11, 64-bit.
        assert_eq!(python_tuple_hash(&[]), 5740354900026072187);
        assert_eq!(python_tuple_hash(&[1, 2]), -3550055125485641917);
    }

    #[test]
    fn index_uses_top_bits() {
        assert_eq!(table_index(u64::MAX, 1), 1);
        assert_eq!(table_index(1 << 63, 4), 8);
        assert_eq!(table_index(u64::MAX, 32), u32::MAX);
    }
}
