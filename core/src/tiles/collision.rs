//! Sutton-style collision accounting for hashed tiles.

use super::hash::{CHECK_SEED, hash_coordinates, hash_coordinates_seeded, table_index};
use crate::error::Error;

/// What a [`CollisionTable`] does when two coordinate vectors hash to one entry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CollisionPolicy {
    /// Count the collision and share the entry (tiles2's `safe = 0`): the index is the
    /// plain hash, as [`super::HashedTiles`] gives.
    CountOnly,
    /// Resolve the collision by double hashing (tiles2's `safe = 1`); a full table is
    /// [`Error::TableFull`] instead of tiles2's `exit(0)`.
    Resolve,
}

/// A hashed table of `2^bits` entries that remembers a 64-bit check hash per entry, so
/// that it can count (and optionally resolve) collisions, like the `collision_table` of
/// Sutton's tiles2.
///
/// The check hash is [`hash_coordinates_seeded`] with [`CHECK_SEED`]; 0 marks an empty
/// entry, so a check value of 0 is stored as 1.
///
/// # Storage
/// Caller-provided: exactly `2^bits` `u64` values, overwritten on construction.
#[derive(Debug)]
pub struct CollisionTable<S> {
    data: S,
    bits: u32,
    policy: CollisionPolicy,
    calls: u64,
    clear_hits: u64,
    collisions: u64,
}

impl<S: AsRef<[u64]> + AsMut<[u64]>> CollisionTable<S> {
    /// Builds an empty table of `2^bits` entries over `data`.
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] if `bits` is not in `1..=32`; [`Error::LengthMismatch`]
    /// if `data` does not hold exactly `2^bits` values.
    pub fn new(bits: u32, policy: CollisionPolicy, mut data: S) -> Result<Self, Error> {
        if !(1..=32).contains(&bits) {
            return Err(Error::InvalidParameter {
                name: "bits",
                expected: "1..=32",
            });
        }
        crate::error::check_len(
            "collision table storage",
            1usize << bits,
            data.as_ref().len(),
        )?;
        data.as_mut().fill(0);
        Ok(Self {
            data,
            bits,
            policy,
            calls: 0,
            clear_hits: 0,
            collisions: 0,
        })
    }

    /// The entry for `coords`, counting the call and any collision.
    ///
    /// # Errors
    /// [`Error::TableFull`] under [`CollisionPolicy::Resolve`] when every entry holds
    /// another vector; the counters then include the failed probes.
    pub fn index(&mut self, coords: &[i64]) -> Result<u32, Error> {
        self.calls += 1;
        let mut j = table_index(hash_coordinates(coords), self.bits);
        let check = hash_coordinates_seeded(CHECK_SEED, coords).max(1);
        let data = self.data.as_mut();
        let stored = data[j as usize];
        if stored == check {
            self.clear_hits += 1;
            return Ok(j);
        }
        if stored == 0 {
            self.clear_hits += 1;
            data[j as usize] = check;
            return Ok(j);
        }
        self.collisions += 1;
        if self.policy == CollisionPolicy::CountOnly {
            return Ok(j);
        }
        // An odd step visits every entry of a power-of-two table before repeating.
        let mask = (data.len() - 1) as u32;
        let step = ((check >> 32) as u32 | 1) & mask.max(1);
        for _ in 0..data.len() {
            j = j.wrapping_add(step) & mask;
            let stored = data[j as usize];
            if stored == check {
                return Ok(j);
            }
            if stored == 0 {
                data[j as usize] = check;
                return Ok(j);
            }
            self.collisions += 1;
        }
        Err(Error::TableFull)
    }

    /// Lookups so far (tiles2's `calls`).
    pub fn calls(&self) -> u64 {
        self.calls
    }

    /// Lookups that found their own entry or an empty one (tiles2's `clearhits`).
    pub fn clear_hits(&self) -> u64 {
        self.clear_hits
    }

    /// Entries found holding another vector, counting every probe (tiles2's `collisions`).
    pub fn collisions(&self) -> u64 {
        self.collisions
    }

    /// Entries in use (tiles2's `usage()`); O(table size).
    pub fn usage(&self) -> usize {
        self.data.as_ref().iter().filter(|&&c| c != 0).count()
    }

    /// The number of entries, `2^bits`.
    pub fn size(&self) -> usize {
        self.data.as_ref().len()
    }
}
