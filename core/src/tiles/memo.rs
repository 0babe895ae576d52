//! What a joint tiling's previous call computed, so that the next call hashes only the
//! tilings whose coordinates moved.
//!
//! A version-1 index is `fmix64(mix(p_t, a)) >> (64 − bits)`, where `p_t` is the hash
//! state after tiling `t`'s prefix `[t, c_0 … c_{d-1}]` ([`super::fast`]): given `bits`,
//! the index depends on the state only through `p_t`. So when `p_t` equals the previous
//! call's, every action's index of tiling `t` equals the previous one too, and it is
//! copied instead of finished again. This is exact whatever `p_t` is (two different
//! prefixes with one hash state give one index by definition), and it pays off because a
//! learner's consecutive states are close: over a 300-episode Mountain Car 3D learning run
//! with the paper's settings, 68 % of the 14 tilings kept their index from one step to the
//! next (`benches/RESULTS.md`, "Mountain Car after the tile memo and the cell scan").

use super::fast::{for_each_prefix, prepare};
use super::hash::{HASH_SEED, fmix64, mix};
use super::{MAX_COORDINATES, check_feature_output};
use crate::error::Error;

/// The most tilings a [`TileMemo`] remembers.
pub const MEMO_TILINGS: usize = 32;
/// The most indices (tilings × actions) a [`TileMemo`] remembers: Mountain Car 3D's
/// 14 tilings × 5 actions fit.
pub const MEMO_TILES: usize = 128;

/// The per-tiling hash states and indices of the last
/// [`super::TileIndexer::joint_action_tiles_memo`] call (792 bytes inline on x86_64).
///
/// A shape with more than [`MEMO_TILINGS`] tilings or [`MEMO_TILES`] indices is computed
/// in full every call. Any call with another shape (table size, tilings or actions)
/// starts the memo afresh, so one memo may serve calls of different shapes; it then
/// saves nothing.
#[derive(Clone)]
pub struct TileMemo {
    /// `(bits, tilings, actions)` of the remembered call, or `None` before the first.
    shape: Option<(u32, u32, usize)>,
    prefix: [u64; MEMO_TILINGS],
    tiles: [u32; MEMO_TILES],
}

impl TileMemo {
    /// A memo that remembers nothing yet.
    pub const fn new() -> Self {
        Self {
            shape: None,
            prefix: [0; MEMO_TILINGS],
            tiles: [0; MEMO_TILES],
        }
    }
}

impl Default for TileMemo {
    fn default() -> Self {
        Self::new()
    }
}

impl core::fmt::Debug for TileMemo {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("TileMemo")
            .field("shape", &self.shape)
            .finish_non_exhaustive()
    }
}

/// [`super::fast::joint_action_tiles`] through `memo`: the same indices, with the
/// per-action finish skipped for every tiling whose hash state is the previous call's.
/// An error leaves `memo` as it was.
pub(crate) fn joint_action_tiles_memo(
    bits: u32,
    num_tilings: u32,
    floats: &[f64],
    num_actions: usize,
    memo: &mut TileMemo,
    out: &mut [u32],
) -> Result<(), Error> {
    let n = num_tilings as usize;
    check_feature_output(num_actions, n, out.len())?;
    if n > MEMO_TILINGS || out.len() > MEMO_TILES {
        return super::fast::joint_action_tiles(bits, num_tilings, floats, num_actions, out);
    }
    let mut q = [0i64; MAX_COORDINATES];
    let len = prepare(num_tilings, floats, 1, &mut q)?;
    if num_actions == 0 {
        return Ok(());
    }
    let shape = Some((bits, num_tilings, num_actions));
    let fresh = memo.shape != shape;
    memo.shape = shape;
    let shift = 64 - bits;
    let TileMemo { prefix, tiles, .. } = memo;
    for_each_prefix(
        num_tilings,
        &q,
        floats.len(),
        HASH_SEED ^ len as u64,
        |t, p| {
            // `t < n ≤ MEMO_TILINGS` and `a · n + t < out.len() ≤ MEMO_TILES`.
            if fresh || prefix[t] != p {
                prefix[t] = p;
                for a in 0..num_actions {
                    tiles[a * n + t] = (fmix64(mix(p, a as u64)) >> shift) as u32;
                }
            }
        },
    );
    out.copy_from_slice(&tiles[..out.len()]);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Xoshiro256PlusPlus;
    use crate::rng::uniform_f64;
    use rand_core::SeedableRng;

    /// Random walks with small steps (most tilings keep their coordinates), jumps, repeated
    /// states and changes of shape: always the indices of the memo-free fast path.
    #[test]
    fn memo_gives_the_fast_path_indices() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(21);
        let mut memo = TileMemo::new();
        let mut want = [0u32; 200];
        let mut got = [0u32; 200];
        let mut x = [0.0f64; 4];
        let mut reused = 0usize;
        // Under Miri a few hundred steps of each shape.
        let steps = if cfg!(miri) { 200 } else { 40_000 };
        for step in 0..steps {
            let (d, n, actions, bits) = match step / (steps / 8) {
                0 | 4 => (4, 14u32, 5, 20u32),
                1 => (2, 14, 3, 20),
                2 => (4, 14, 5, 12),
                3 => (1, 32, 4, 32),
                5 => (3, 40, 2, 20),
                6 => (4, 30, 4, 1),
                _ => (2, 8, 16, 16),
            };
            match step % 97 {
                0 => x
                    .iter_mut()
                    .for_each(|v| *v = (uniform_f64(&mut rng) - 0.5) * 40.0),
                1 => {}
                _ => x
                    .iter_mut()
                    .for_each(|v| *v += (uniform_f64(&mut rng) - 0.5) * 0.3),
            }
            let m = n as usize * actions;
            let before = memo.prefix;
            super::super::fast::joint_action_tiles(bits, n, &x[..d], actions, &mut want[..m])
                .unwrap();
            joint_action_tiles_memo(bits, n, &x[..d], actions, &mut memo, &mut got[..m]).unwrap();
            assert_eq!(&got[..m], &want[..m], "step {step}");
            reused += (0..(n as usize).min(MEMO_TILINGS))
                .filter(|&t| before[t] == memo.prefix[t])
                .count();
        }
        // The walks must exercise the copy, not only the full computation: at least one
        // tiling reused per call on average.
        assert!(reused > steps, "{reused} tilings reused in {steps} calls");
    }

    #[test]
    fn an_error_leaves_the_memo_unchanged() {
        let mut memo = TileMemo::new();
        let mut out = [0u32; 70];
        joint_action_tiles_memo(20, 14, &[0.1, 0.2, 0.3, 0.4], 5, &mut memo, &mut out).unwrap();
        let (shape, prefix, tiles) = (memo.shape, memo.prefix, memo.tiles);
        let mut bad = [7u32; 70];
        for floats in [[f64::NAN, 0.2, 0.3, 0.4], [1e300, 0.2, 0.3, 0.4]] {
            assert!(joint_action_tiles_memo(20, 14, &floats, 5, &mut memo, &mut bad).is_err());
        }
        assert!(joint_action_tiles_memo(20, 14, &[0.1; 4], 5, &mut memo, &mut bad[..69]).is_err());
        assert_eq!(
            (memo.shape, memo.prefix, memo.tiles),
            (shape, prefix, tiles)
        );
        assert_eq!(bad, [7u32; 70]);
    }

    #[test]
    fn shapes_beyond_the_memo_are_computed_in_full() {
        let mut memo = TileMemo::new();
        let mut want = [0u32; 300];
        let mut got = [0u32; 300];
        for (n, actions) in [(33u32, 1usize), (20, 7), (300, 1)] {
            let m = n as usize * actions;
            let x = [0.37, -2.5];
            super::super::fast::joint_action_tiles(20, n, &x, actions, &mut want[..m]).unwrap();
            joint_action_tiles_memo(20, n, &x, actions, &mut memo, &mut got[..m]).unwrap();
            assert_eq!(&got[..m], &want[..m]);
            assert_eq!(memo.shape, None);
        }
    }
}
