//! The fast path of [`super::HashedTiles`] over joint tilings: the same indices as
//! [`super::for_each_tiling`] followed by [`super::hash_coordinates`], computed without a
//! coordinate buffer, without an integer division per tiling and coordinate, and with the
//! hash state of each tiling's prefix `[t, q_0 … q_{d-1}]` shared by every action.
//!
//! Two facts make it exact:
//! - tiling `t`'s coordinate in dimension `i` is `⌊(q_i + t·(1 + 2i)) / n⌋`; between
//!   consecutive tilings the numerator grows by `k_i = 1 + 2i`, so the quotient and the
//!   Euclidean remainder can be carried forward with one add and one compare
//!   ([`FloorStep`]) instead of a division;
//! - the version-1 hash is a left fold over the coordinates after a seed that depends only
//!   on the vector's length, so the state after the prefix can be finished once per action
//!   int.
//!
//! `tests` checks both against the reference computation on random inputs.

use super::coords::{MAX_COORDINATES, quantize};
use super::hash::{HASH_SEED, fmix64, mix};
use crate::error::{Error, check_len};

/// `⌊(q + t·k) / n⌋` for `t = 0, 1, 2, …`, one step at a time.
#[derive(Debug, Clone, Copy)]
struct FloorStep {
    quot: i64,
    rem: i64,
    step_quot: i64,
    step_rem: i64,
    n: i64,
}

impl FloorStep {
    #[inline]
    fn new(q: i64, k: i64, n: i64) -> Self {
        Self {
            quot: q.div_euclid(n),
            rem: q.rem_euclid(n),
            step_quot: k / n,
            step_rem: k % n,
            n,
        }
    }

    /// The current quotient, then advances to the next tiling.
    #[inline(always)]
    fn next(&mut self) -> i64 {
        let q = self.quot;
        let rem = self.rem + self.step_rem;
        let wrap = i64::from(rem >= self.n);
        self.rem = rem - wrap * self.n;
        self.quot += self.step_quot + wrap;
        q
    }
}

/// `⌈2^32 / n⌉` for `1 ≤ n < 2^16` without an integer division: `2^32 / n` is an integer
/// or at least `1/n ≥ 2^−16` away from one, and the `f64` quotient is within `2^−20` of it,
/// so its ceiling (truncation plus one compare) is exact.
#[inline(always)]
fn ceil_2_32_over(n: u32) -> u64 {
    let e = 4_294_967_296.0 / f64::from(n);
    let t = e as u64;
    if (t as f64) < e { t + 1 } else { t }
}

/// `(q.div_euclid(n), q.rem_euclid(n))` for `|q| ≤ 2^53` and `n ≥ 1` without an integer
/// division (tens of cycles each): an estimate from `q · (1/n)` in floating point, which
/// is within a few units of the quotient (`q` and `n` are exact as `f64`), corrected with
/// exact integer arithmetic.
#[inline(always)]
fn floor_div_rem(q: i64, n: i64, inv: f64) -> (i64, i64) {
    let mut d = (q as f64 * inv) as i64;
    let mut r = q - d * n;
    while r < 0 {
        d -= 1;
        r += n;
    }
    while r >= n {
        d += 1;
        r -= n;
    }
    (d, r)
}

/// Validates the inputs shared by every call and quantises the floats into `q`.
#[inline]
pub(crate) fn prepare(
    num_tilings: u32,
    floats: &[f64],
    extra_ints: usize,
    q: &mut [i64; MAX_COORDINATES],
) -> Result<usize, Error> {
    let len = 1 + floats.len() + extra_ints;
    if len > MAX_COORDINATES {
        return Err(Error::InvalidParameter {
            name: "floats and ints",
            expected: "at most MAX_COORDINATES - 1 values in all",
        });
    }
    quantize(num_tilings, floats, &mut q[..floats.len()])?;
    Ok(len)
}

/// Calls `finish(t, h)` with the hash state `h` after the prefix `[t, q_0 … q_{D-1}]` of
/// every tiling `t` in `0..num_tilings`, for a fixed dimension `D` (so that everything
/// stays in registers).
///
/// With `q_i = Q_i·n + R_i` (`0 ≤ R_i < n`) the coordinate is
/// `Q_i + ⌊(R_i + t·k_i) / n⌋` with `k_i = 1 + 2i`, and the numerator `x` is below
/// `n·(1 + k_i) ≤ 2D·n`. For `m = ⌈2^32 / n⌉`, `⌊x·m / 2^32⌋ = ⌊x / n⌋` whenever
/// `x < 2^32 / n` (write `m·n = 2^32 + e` with `0 ≤ e < n`; then
/// `x·m / 2^32 = ⌊x/n⌋ + (x mod n)/n + x·e/(n·2^32)` and the last two terms add to less
/// than 1), so the division becomes a multiply and a shift when `2D·n² ≤ 2^32`; the caller
/// checks it.
#[inline(always)]
fn for_each_prefix_fixed<const D: usize>(
    num_tilings: u32,
    q: &[i64; MAX_COORDINATES],
    seed: u64,
    mut finish: impl FnMut(usize, u64),
) {
    let n = i64::from(num_tilings);
    let m = ceil_2_32_over(num_tilings);
    let inv = 1.0 / f64::from(num_tilings);
    let mut whole = [0i64; D];
    let mut rem = [0u64; D];
    for i in 0..D {
        let (w, r) = floor_div_rem(q[i], n, inv);
        whole[i] = w;
        rem[i] = r as u64;
    }
    let coord = |i: usize, t: usize| {
        let x = rem[i] + t as u64 * (1 + 2 * i as u64);
        whole[i].wrapping_add(((x * m) >> 32) as i64) as u64
    };
    // Two tilings per iteration: their hash chains are independent, and side by side in
    // one loop body the processor overlaps them (each chain is a sequence of dependent
    // multiplies, so one tiling alone leaves most of the core idle).
    let nt = num_tilings as usize;
    let mut t = 0;
    while t + 1 < nt {
        let mut a = mix(seed, t as u64);
        let mut b = mix(seed, t as u64 + 1);
        for i in 0..D {
            a = mix(a, coord(i, t));
            b = mix(b, coord(i, t + 1));
        }
        finish(t, a);
        finish(t + 1, b);
        t += 2;
    }
    if t < nt {
        let mut h = mix(seed, t as u64);
        for i in 0..D {
            h = mix(h, coord(i, t));
        }
        finish(t, h);
    }
}

/// [`for_each_prefix_fixed`] for any dimension `d ≤ MAX_COORDINATES - 1`.
#[inline(always)]
fn for_each_prefix_dyn(num_tilings: u32, q: &[i64], seed: u64, mut finish: impl FnMut(usize, u64)) {
    let n = i64::from(num_tilings);
    let mut steps = [FloorStep::new(0, 1, 1); MAX_COORDINATES];
    let steps = &mut steps[..q.len()];
    for (i, (s, &qi)) in steps.iter_mut().zip(q).enumerate() {
        *s = FloorStep::new(qi, 1 + 2 * i as i64, n);
    }
    for t in 0..num_tilings as usize {
        let mut h = mix(seed, t as u64);
        for s in steps.iter_mut() {
            h = mix(h, s.next() as u64);
        }
        finish(t, h);
    }
}

/// Dispatches on the dimension `d` to an unrolled loop for the paper's 1-, 2- and 4-D
/// tilings.
#[inline(always)]
pub(crate) fn for_each_prefix(
    num_tilings: u32,
    q: &[i64; MAX_COORDINATES],
    d: usize,
    seed: u64,
    finish: impl FnMut(usize, u64),
) {
    // The multiply-shift division of `for_each_prefix_fixed` is exact for 2D·n² ≤ 2^32.
    // `n < 2^16` first, so that the product cannot overflow for any `num_tilings`.
    let n = u64::from(num_tilings);
    let small = |dims: u64| n < 1 << 16 && 2 * dims * n * n <= 1 << 32;
    match d {
        1 if small(1) => for_each_prefix_fixed::<1>(num_tilings, q, seed, finish),
        2 if small(2) => for_each_prefix_fixed::<2>(num_tilings, q, seed, finish),
        4 if small(4) => for_each_prefix_fixed::<4>(num_tilings, q, seed, finish),
        _ => for_each_prefix_dyn(num_tilings, &q[..d], seed, finish),
    }
}

/// [`super::JointTiling::tiles`] with [`super::HashedTiles`]: one index per tiling of
/// `floats` with `ints` appended.
pub(crate) fn joint_tiles(
    bits: u32,
    num_tilings: u32,
    floats: &[f64],
    ints: &[i64],
    out: &mut [u32],
) -> Result<(), Error> {
    check_len("tile output", num_tilings as usize, out.len())?;
    let mut q = [0i64; MAX_COORDINATES];
    let len = prepare(num_tilings, floats, ints.len(), &mut q)?;
    let seed = HASH_SEED ^ len as u64;
    let shift = 64 - bits;
    if let &[int] = ints {
        // The common cases (the action; the action and the variable of a per-variable
        // tiling), without a loop over the ints.
        for_each_prefix(num_tilings, &q, floats.len(), seed, |t, p| {
            out[t] = (fmix64(mix(p, int as u64)) >> shift) as u32;
        });
    } else if let &[i0, i1] = ints {
        for_each_prefix(num_tilings, &q, floats.len(), seed, |t, p| {
            out[t] = (fmix64(mix(mix(p, i0 as u64), i1 as u64)) >> shift) as u32;
        });
    } else {
        for_each_prefix(num_tilings, &q, floats.len(), seed, |t, p| {
            let h = ints.iter().fold(p, |h, &c| mix(h, c as u64));
            // `t < num_tilings == out.len()`.
            out[t] = (fmix64(h) >> shift) as u32;
        });
    }
    Ok(())
}

/// [`super::JointTiling::action_tiles`] with [`super::HashedTiles`]: the tiles of `floats`
/// with the int `a` for every action `a`, action-major.
pub(crate) fn joint_action_tiles(
    bits: u32,
    num_tilings: u32,
    floats: &[f64],
    num_actions: usize,
    out: &mut [u32],
) -> Result<(), Error> {
    let n = num_tilings as usize;
    super::check_feature_output(num_actions, n, out.len())?;
    let mut q = [0i64; MAX_COORDINATES];
    let len = prepare(num_tilings, floats, 1, &mut q)?;
    if num_actions == 0 {
        // Nothing to write: without this, a huge `num_tilings` with an empty output would
        // still loop over every tiling.
        return Ok(());
    }
    let seed = HASH_SEED ^ len as u64;
    let shift = 64 - bits;
    for_each_prefix(num_tilings, &q, floats.len(), seed, |t, p| {
        // `a · n + t < num_actions · n == out.len()`.
        for a in 0..num_actions {
            out[a * n + t] = (fmix64(mix(p, a as u64)) >> shift) as u32;
        }
    });
    Ok(())
}

/// The most tiles of all actions [`for_each_cell_action_tiles`] keeps per cell.
pub(crate) const CELL_TILES: usize = 256;

/// Calls `visit(tiles)` for every cell (quantised state) of the box
/// `low[i] ≤ q_i < low[i] + extent[i]`, cells in row-major order (the last input
/// fastest), with the cell's tiles for every action, action-major: the indices
/// [`joint_action_tiles`] gives any state of the cell.
///
/// Along the last input, stepping `q` by one moves tiling `t`'s coordinate
/// `⌊(q + t·k) / n⌋` only when its remainder wraps, so only those tilings are hashed
/// again; each row starts from the full computation. Every index is therefore the hash
/// of the same coordinate vector `[t, c_0 … c_{d-1}, a]` as in [`joint_action_tiles`].
///
/// The caller guarantees `1 ≤ low.len() == extent.len()`, `low.len() + 2 ≤`
/// [`MAX_COORDINATES`], `1 ≤ num_tilings`, `num_actions · num_tilings ≤` [`CELL_TILES`],
/// that every `q` of the box is within `2^53` in magnitude and that the cell count fits
/// `usize`.
pub(crate) fn for_each_cell_action_tiles(
    bits: u32,
    num_tilings: u32,
    low: &[i64],
    extent: &[usize],
    num_actions: usize,
    mut visit: impl FnMut(&[u32]),
) {
    let d = low.len();
    let (n, ni) = (num_tilings as usize, i64::from(num_tilings));
    let seed = HASH_SEED ^ (d as u64 + 2);
    let shift = 64 - bits;
    let k_last = 1 + 2 * (d as i64 - 1);
    let row = extent[d - 1];
    let cells: usize = extent.iter().product();
    // Per tiling: the hash state after `[t, c_0 … c_{d-2}]`, the last coordinate and the
    // remainder of its floor division.
    let mut prefix = [0u64; CELL_TILES];
    let mut last = [0i64; CELL_TILES];
    let mut rem = [0i64; CELL_TILES];
    let mut tiles = [0u32; CELL_TILES];
    let tiles = &mut tiles[..n * num_actions];
    let finish = |tiles: &mut [u32], t: usize, prefix: u64, c: i64| {
        let h = mix(prefix, c as u64);
        for a in 0..num_actions {
            tiles[a * n + t] = (fmix64(mix(h, a as u64)) >> shift) as u32;
        }
    };
    let mut q = [0i64; MAX_COORDINATES];
    for cell in 0..cells {
        if cell % row == 0 {
            let mut rest = cell / row;
            for i in (0..d - 1).rev() {
                q[i] = low[i] + (rest % extent[i]) as i64;
                rest /= extent[i];
            }
            for t in 0..n {
                let ti = t as i64;
                let mut h = mix(seed, t as u64);
                for (i, &qi) in q[..d - 1].iter().enumerate() {
                    h = mix(h, (qi + ti * (1 + 2 * i as i64)).div_euclid(ni) as u64);
                }
                let x = low[d - 1] + ti * k_last;
                (prefix[t], last[t], rem[t]) = (h, x.div_euclid(ni), x.rem_euclid(ni));
                finish(tiles, t, prefix[t], last[t]);
            }
        } else {
            for t in 0..n {
                rem[t] += 1;
                if rem[t] == ni {
                    rem[t] = 0;
                    last[t] += 1;
                    finish(tiles, t, prefix[t], last[t]);
                }
            }
        }
        visit(tiles);
    }
}

/// One variable of a [`super::PerVariableTiling`] with [`super::HashedTiles`] for a run of
/// actions: calls `tile(a, t, index)` with the index of tiling `t` of `x` with the ints
/// `[a, var]`, for `a < num_actions`, tilings in increasing order (so
/// that a caller summing weights adds them in the order of the tile list). The prefix
/// `[t, q]` is hashed once per tiling and finished for every action.
pub(crate) fn for_each_variable_action_tile(
    bits: u32,
    num_tilings: u32,
    x: f64,
    var: usize,
    num_actions: usize,
    tile: impl FnMut(usize, usize, u32),
) -> Result<(), Error> {
    let mut q = [0i64; 1];
    super::quantize(num_tilings, &[x], &mut q)?;
    for_each_quantized_variable_action_tile(bits, num_tilings, q[0], var, num_actions, tile);
    Ok(())
}

/// [`for_each_variable_action_tile`] of a value already quantised by
/// [`super::quantize`] (`q = ⌊x · num_tilings⌋`): the tiles of a variable depend on its
/// value only through `q`, which is what lets [`crate::term_table`] tabulate them.
/// `num_tilings` must be valid (checked by the quantisation).
pub(crate) fn for_each_quantized_variable_action_tile(
    bits: u32,
    num_tilings: u32,
    quantized: i64,
    var: usize,
    num_actions: usize,
    mut tile: impl FnMut(usize, usize, u32),
) {
    if num_actions == 0 {
        // As in `joint_action_tiles`: no loop over the tilings when nothing is written.
        return;
    }
    let mut q = [0i64; MAX_COORDINATES];
    q[0] = quantized;
    // The coordinate vector `[t, q, a, var]`.
    let seed = HASH_SEED ^ 4;
    let shift = 64 - bits;
    for_each_prefix(num_tilings, &q, 1, seed, |t, p| {
        for a in 0..num_actions {
            tile(
                a,
                t,
                (fmix64(mix(mix(p, a as u64), var as u64)) >> shift) as u32,
            );
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Xoshiro256PlusPlus;
    use crate::rng::uniform_f64;
    use crate::tiles::{HashedTiles, TileIndexer, for_each_tiling};
    use rand_core::SeedableRng;

    fn reference(bits: u32, n: u32, floats: &[f64], ints: &[i64], out: &mut [u32]) {
        let mut h = HashedTiles::new(bits).unwrap();
        for_each_tiling(n, floats, ints, |t, c| {
            out[t as usize] = h.index(c)?;
            Ok(())
        })
        .unwrap();
    }

    #[test]
    fn floor_step_is_floor_division() {
        for n in 1..20i64 {
            for k in [1i64, 3, 5, 7, 23, 45] {
                for q in -60..60i64 {
                    let mut s = FloorStep::new(q, k, n);
                    for t in 0..3 * n {
                        assert_eq!(s.next(), (q + t * k).div_euclid(n), "q={q} k={k} n={n}");
                    }
                }
            }
        }
    }

    #[test]
    fn float_estimate_gives_the_euclidean_quotient() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(12);
        let limit = 1i64 << 53;
        for i in 0..300_000u64 {
            let n = 1 + (i % 300) as i64;
            let q = match i % 3 {
                0 => crate::rng::uniform_below(&mut rng, 2 * limit as u64 + 1) as i64 - limit,
                1 => crate::rng::uniform_below(&mut rng, 2001) as i64 - 1000,
                _ => [limit, -limit, limit - 1, -limit + 1, 0, -1][(i / 3 % 6) as usize],
            };
            let inv = 1.0 / n as f64;
            assert_eq!(
                floor_div_rem(q, n, inv),
                (q.div_euclid(n), q.rem_euclid(n)),
                "q = {q}, n = {n}"
            );
        }
    }

    #[test]
    fn float_ceiling_is_exact() {
        for n in 1..(1u32 << 16) {
            assert_eq!(
                ceil_2_32_over(n),
                (1u64 << 32).div_ceil(u64::from(n)),
                "n = {n}"
            );
        }
    }

    #[test]
    fn multiply_shift_is_floor_division_within_the_bound() {
        for d in [1u64, 2, 4] {
            let largest = (1..=70_000u64)
                .rev()
                .find(|&n| 2 * d * n * n <= 1 << 32)
                .unwrap();
            for n in (1..300).chain([largest - 1, largest]) {
                let m = (1u64 << 32).div_ceil(n);
                let limit = 2 * d * n;
                let stride = (limit / 5000).max(1);
                for x in (0..limit).step_by(stride as usize).chain(limit - n..limit) {
                    assert_eq!((x * m) >> 32, x / n, "d={d} n={n} x={x}");
                }
            }
        }
    }

    #[test]
    fn fast_path_gives_the_reference_indices() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        let mut want = [0u32; 200];
        let mut got = [0u32; 200];
        let mut all = [0u32; 200 * 3];
        for case in 0..3000 {
            let d = [1, 2, 3, 4, 5, 7][case % 6];
            let n = [1u32, 2, 3, 8, 14, 32, 65, 130, 200][case % 9];
            let bits = [1u32, 12, 20, 32][case % 4];
            let mut floats = [0.0; 8];
            for f in floats[..d].iter_mut() {
                *f = (uniform_f64(&mut rng) - 0.5) * 2e3;
            }
            let ints_all = [case as i64 % 5, -7, 1 << 40];
            let ints = &ints_all[..case % 4];
            let floats = &floats[..d];
            let n_us = n as usize;
            reference(bits, n, floats, ints, &mut want[..n_us]);
            joint_tiles(bits, n, floats, ints, &mut got[..n_us]).unwrap();
            assert_eq!(&got[..n_us], &want[..n_us], "case {case}");
            joint_action_tiles(bits, n, floats, 3, &mut all[..3 * n_us]).unwrap();
            for a in 0..3 {
                reference(bits, n, floats, &[a as i64], &mut want[..n_us]);
                assert_eq!(
                    &all[a * n_us..(a + 1) * n_us],
                    &want[..n_us],
                    "case {case} action {a}"
                );
            }
        }
    }

    #[test]
    fn variable_action_tiles_are_the_per_variable_reference() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(4);
        let mut want = [0u32; 200];
        let mut all = [0u32; 200 * 4];
        for case in 0..2000 {
            let n = [1u32, 2, 3, 8, 32, 65, 200][case % 7];
            let bits = [1u32, 12, 18, 32][case % 4];
            let x = (uniform_f64(&mut rng) - 0.5) * 2e3;
            let var = case % 23;
            let count = [1, 3, 2, 4][case % 4];
            let n_us = n as usize;
            let mut next = [0usize; 4];
            for_each_variable_action_tile(bits, n, x, var, count, |k, t, i| {
                assert_eq!(t, next[k], "tilings in order");
                next[k] += 1;
                all[k * n_us + t] = i;
            })
            .unwrap();
            for k in 0..count {
                assert_eq!(next[k], n_us);
                let ints = [k as i64, var as i64];
                reference(bits, n, &[x], &ints, &mut want[..n_us]);
                assert_eq!(
                    &all[k * n_us..(k + 1) * n_us],
                    &want[..n_us],
                    "case {case} action {k}"
                );
            }
        }
        let never = |_: usize, _: usize, _: u32| panic!("no tiles for a bad input");
        assert!(for_each_variable_action_tile(8, 4, f64::NAN, 0, 1, never).is_err());
        assert!(for_each_variable_action_tile(8, 0, 1.0, 0, 1, never).is_err());
    }

    #[test]
    fn fast_path_reports_the_reference_errors() {
        let mut out = [0u32; 4];
        assert!(joint_tiles(8, 4, &[f64::NAN], &[], &mut out).is_err());
        assert!(joint_tiles(8, 4, &[1.0], &[], &mut out[..3]).is_err());
        assert!(joint_tiles(8, 0, &[1.0], &[], &mut out[..0]).is_err());
        assert!(joint_tiles(8, 4, &[0.0; 24], &[], &mut out).is_err());
        assert!(joint_action_tiles(8, 2, &[1e300], 2, &mut out).is_err());
    }
}
