//! An exact, allocation-free equivalent of tiles3's index hash table (`IHT`).

use super::hash::{hash_coordinates, python_mod_index};
use crate::error::Error;

/// Marks an empty slot of the lookup table.
const EMPTY: u32 = 0;

/// tiles3's `IHT`: gives each new coordinate vector the next free index `0, 1, 2, …`, and
/// once `capacity` vectors are stored, falls back to CPython's `hash(tuple) % capacity`
/// for new vectors and counts each such lookup as overfull. Read-only lookups never
/// store anything.
///
/// For the same sequence of calls it returns the same indices as `tiles3.py` running
/// under 64-bit CPython 3.8 or later (pinned by `tests/data/tiles3_iht.txt`); unlike
/// tiles3 it prints nothing when it fills.
///
/// # Storage
/// Caller-provided, so a table can live in a `static`, on the heap, or in a `Vec`
/// without this crate allocating:
/// - `keys`: `capacity · (1 + max_len)` `i64` values, where `max_len` is the longest
///   coordinate vector that will be stored;
/// - `slots`: a power-of-two number of `u32`, at least `2 · capacity` (the open-addressing
///   lookup table, kept at most half full).
///
/// [`IndexHashTable::storage_lengths`] computes both. Contents are overwritten.
#[derive(Debug)]
pub struct IndexHashTable<K, S> {
    keys: K,
    slots: S,
    capacity: u32,
    stride: usize,
    count: u32,
    overfull: u64,
}

impl<K, S> IndexHashTable<K, S>
where
    K: AsRef<[i64]> + AsMut<[i64]>,
    S: AsRef<[u32]> + AsMut<[u32]>,
{
    /// The lengths `(keys, slots)` the storage needs for `capacity` vectors of at most
    /// `max_len` coordinates.
    pub fn storage_lengths(capacity: u32, max_len: usize) -> (usize, usize) {
        let slots = (2 * capacity as usize).max(2).next_power_of_two();
        (capacity as usize * (1 + max_len), slots)
    }

    /// Builds an empty table of `capacity` indices over the given storage.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `capacity` is 0, if `max_len` is 0 or above
    /// [`super::MAX_COORDINATES`], or if the storage lengths differ from
    /// [`IndexHashTable::storage_lengths`].
    pub fn new(capacity: u32, max_len: usize, mut keys: K, mut slots: S) -> Result<Self, Error> {
        if capacity == 0 || capacity == u32::MAX {
            return Err(Error::InvalidParameter {
                name: "capacity",
                expected: "1..u32::MAX",
            });
        }
        if max_len == 0 || max_len > super::MAX_COORDINATES {
            return Err(Error::InvalidParameter {
                name: "max_len",
                expected: "1..=MAX_COORDINATES",
            });
        }
        let (k, s) = Self::storage_lengths(capacity, max_len);
        crate::error::check_len("IHT key storage", k, keys.as_ref().len())?;
        crate::error::check_len("IHT slot storage", s, slots.as_ref().len())?;
        keys.as_mut().fill(0);
        slots.as_mut().fill(EMPTY);
        Ok(Self {
            keys,
            slots,
            capacity,
            stride: 1 + max_len,
            count: 0,
            overfull: 0,
        })
    }

    /// The index of `coords`, storing it as the next index if it is new and the table has
    /// room (tiles3's `getindex(coords, readonly=False)`).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] if `coords` is longer than the table's `max_len`.
    pub fn index(&mut self, coords: &[i64]) -> Result<u32, Error> {
        self.check_key(coords)?;
        let slot = match self.find(coords) {
            Ok(index) => return Ok(index),
            Err(slot) => slot,
        };
        if self.count >= self.capacity {
            self.overfull += 1;
            return Ok(python_mod_index(coords, self.capacity));
        }
        let index = self.count;
        let start = index as usize * self.stride;
        let key = &mut self.keys.as_mut()[start..start + self.stride];
        key[0] = coords.len() as i64;
        key[1..=coords.len()].copy_from_slice(coords);
        self.slots.as_mut()[slot] = index + 1;
        self.count += 1;
        Ok(index)
    }

    /// The index of `coords` if it is stored, without storing anything (tiles3's
    /// `getindex(coords, readonly=True)`, which returns `None` for an unseen vector).
    ///
    /// # Errors
    /// [`Error::LengthMismatch`] if `coords` is longer than the table's `max_len`.
    pub fn index_read_only(&self, coords: &[i64]) -> Result<Option<u32>, Error> {
        self.check_key(coords)?;
        Ok(self.find(coords).ok())
    }

    /// How many vectors are stored (tiles3's `count()`).
    pub fn count(&self) -> u32 {
        self.count
    }

    /// The number of indices the table hands out (tiles3's `size`).
    pub fn capacity(&self) -> u32 {
        self.capacity
    }

    /// How many lookups of new vectors found the table full (tiles3's `overfullCount`).
    pub fn overfull_count(&self) -> u64 {
        self.overfull
    }

    /// Whether every index has been handed out (tiles3's `fullp()`).
    pub fn is_full(&self) -> bool {
        self.count >= self.capacity
    }

    fn check_key(&self, coords: &[i64]) -> Result<(), Error> {
        if coords.len() >= self.stride {
            return Err(Error::LengthMismatch {
                what: "coordinate vector",
                expected: self.stride - 1,
                actual: coords.len(),
            });
        }
        Ok(())
    }

    /// `Ok(index)` when `coords` is stored, else `Err(slot)` with the empty slot where it
    /// would go (linear probing).
    fn find(&self, coords: &[i64]) -> Result<u32, usize> {
        let slots = self.slots.as_ref();
        let mask = slots.len() - 1;
        let mut slot = hash_coordinates(coords) as usize & mask;
        loop {
            let entry = slots[slot];
            if entry == EMPTY {
                return Err(slot);
            }
            let index = entry - 1;
            let start = index as usize * self.stride;
            let key = &self.keys.as_ref()[start..start + self.stride];
            if key[0] as usize == coords.len() && &key[1..=coords.len()] == coords {
                return Ok(index);
            }
            slot = (slot + 1) & mask;
        }
    }
}
