//! Tile coding: tiles3-compatible coordinates and hashed indices.

use crate::boundary::{Out, guard, input, output};
use crate::status::tdt_status;
use tdt_core::tiles::{
    HashedTiles, JointTiling, MAX_COORDINATES, TileIndexer, quantize, tiling_coordinates,
};

/// The most coordinates one tiling's vector holds (the tiling number, the floats and the
/// ints together).
pub const TDT_MAX_COORDINATES: usize = 24;

/// Writes the coordinate vector of tiling `tiling` of `num_tilings` for `floats` (already
/// scaled so that one unit is one tile width) and `ints` into `out` and its length,
/// `1 + n_floats + n_ints`, into `*out_len`: `[tiling, ⌊(q_0 + tiling)/n⌋,
/// ⌊(q_1 + 3·tiling)/n⌋, …, ints…]` with `q_i = ⌊floats[i] · n⌋` (tiles3's coordinates,
/// floor division).
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_NON_FINITE` (NaN or infinite float),
/// `TDT_STATUS_COORDINATE_OUT_OF_RANGE`, `TDT_STATUS_INVALID_PARAMETER` (`num_tilings` 0,
/// `tiling ≥ num_tilings`, more than `TDT_MAX_COORDINATES` coordinates),
/// `TDT_STATUS_LENGTH_MISMATCH` (`out_cap` too small).
///
/// # Safety
/// Each array must be valid for its length (NULL is allowed for a length of 0); `out_len`
/// must be valid for one write (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_tiling_coordinates(
    num_tilings: u32,
    tiling: u32,
    floats: *const f64,
    n_floats: usize,
    ints: *const i64,
    n_ints: usize,
    out: *mut i64,
    out_cap: usize,
    out_len: *mut usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises valid arrays of these lengths.
        let floats = unsafe { input("floats", floats, n_floats) }?;
        // Safety: as above.
        let ints = unsafe { input("ints", ints, n_ints) }?;
        // Safety: as above.
        let out = unsafe { output("out", out, out_cap) }?;
        let out_len = Out::new("out_len", out_len)?;
        if 1 + floats.len() + ints.len() > MAX_COORDINATES {
            return Err(tdt_core::Error::InvalidParameter {
                name: "floats and ints",
                expected: "at most TDT_MAX_COORDINATES - 1 values in all",
            }
            .into());
        }
        let mut q = [0i64; MAX_COORDINATES];
        let q = &mut q[..floats.len()];
        quantize(num_tilings, floats, q)?;
        let mut coords = [0i64; MAX_COORDINATES];
        let len = tiling_coordinates(num_tilings, tiling, q, ints, &mut coords)?;
        if out.len() < len {
            return Err(tdt_core::Error::LengthMismatch {
                what: "coordinate output",
                expected: len,
                actual: out.len(),
            }
            .into());
        }
        out[..len].copy_from_slice(&coords[..len]);
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out_len.set(len) };
        Ok(())
    })
}

/// Writes one index per tiling, `num_tilings` in all, into `out`: the version-1 tile hash
/// of each coordinate vector of `tdt_tiling_coordinates` into a table of
/// `2^hash_bits` weights (the core's `HashedTiles` with a `JointTiling`).
///
/// Errors: as `tdt_tiling_coordinates`; `TDT_STATUS_INVALID_PARAMETER` for `hash_bits`
/// outside `1..=32`; `TDT_STATUS_LENGTH_MISMATCH` unless `out_len == num_tilings`.
///
/// # Safety
/// Each array must be valid for its length (NULL is allowed for a length of 0).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_tiles_hashed(
    hash_bits: u32,
    num_tilings: u32,
    floats: *const f64,
    n_floats: usize,
    ints: *const i64,
    n_ints: usize,
    out: *mut u32,
    out_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises valid arrays of these lengths.
        let floats = unsafe { input("floats", floats, n_floats) }?;
        // Safety: as above.
        let ints = unsafe { input("ints", ints, n_ints) }?;
        // Safety: as above.
        let out = unsafe { output("out", out, out_len) }?;
        let mut hasher = HashedTiles::new(hash_bits)?;
        let mut tmp = staging(out.len())?;
        JointTiling::new(num_tilings)?.tiles(&mut hasher, floats, ints, &mut tmp)?;
        out.copy_from_slice(&tmp);
        Ok(())
    })
}

/// Writes a learner's features into `out`: for each action `a` in `0..num_actions`, the
/// `tdt_tiles_hashed` indices of `floats` with the single int `a`, at
/// `out[a · num_tilings .. (a + 1) · num_tilings]` (the layout `tdt_agent_step` expects,
/// and that of the Mountain Car experiments).
///
/// Errors: as `tdt_tiles_hashed`; `TDT_STATUS_LENGTH_MISMATCH` unless
/// `out_len == num_actions · num_tilings`.
///
/// # Safety
/// Each array must be valid for its length (NULL is allowed for a length of 0).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_action_tiles_hashed(
    hash_bits: u32,
    num_tilings: u32,
    floats: *const f64,
    n_floats: usize,
    num_actions: u32,
    out: *mut u32,
    out_len: usize,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises valid arrays of these lengths.
        let floats = unsafe { input("floats", floats, n_floats) }?;
        // Safety: as above.
        let out = unsafe { output("out", out, out_len) }?;
        let mut hasher = HashedTiles::new(hash_bits)?;
        let mut tmp = staging(out.len())?;
        JointTiling::new(num_tilings)?.action_tiles(
            &mut hasher,
            floats,
            num_actions as usize,
            &mut tmp,
        )?;
        out.copy_from_slice(&tmp);
        Ok(())
    })
}

/// The version-1 tile hash of one coordinate vector, reduced to a table of `2^hash_bits`
/// entries, in `*out_index` (for callers that compute coordinates themselves).
///
/// Errors: `TDT_STATUS_NULL_POINTER`, `TDT_STATUS_INVALID_PARAMETER` for `hash_bits`
/// outside `1..=32`.
///
/// # Safety
/// `coords` must be valid for `n_coords` reads (NULL for 0); `out_index` must be valid
/// for one write (NULL is `TDT_STATUS_NULL_POINTER`).
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_tile_index(
    hash_bits: u32,
    coords: *const i64,
    n_coords: usize,
    out_index: *mut u32,
) -> tdt_status {
    guard(|| {
        // Safety: the caller promises a valid array of this length.
        let coords = unsafe { input("coords", coords, n_coords) }?;
        let out = Out::new("out_index", out_index)?;
        let index = HashedTiles::new(hash_bits)?.index(coords)?;
        // Safety: checked by `Out::new`; valid by the caller's promise.
        unsafe { out.set(index) };
        Ok(())
    })
}

/// Scratch space so that `out` is written only on success.
fn staging(len: usize) -> Result<Vec<u32>, crate::status::Fail> {
    crate::boundary::try_vec("tile output", 0u32, len)
}
