//! Frozen Q-functions as bytes: a documented, versioned, little-endian format.
//!
//! A snapshot holds everything needed to evaluate a trained linear Q-function again: the
//! shape of its tile coder ([`QMeta`]) and its weights; from version 2 on it may also
//! carry what recognition needs ([`crate::recognition`]): the source task's
//! [`ObservationBox`] and the [`VisitMap`](crate::recognition::VisitMap) of its training.
//! [`encode`] writes a version-1 snapshot into a caller's buffer of [`encoded_len`] bytes,
//! [`encode_with`] one with [`Extras`] ([`encoded_len_with`] bytes; version 2 when an extra
//! is given); [`decode_meta`], [`decode_info`] and [`decode_weights`] read either version
//! back after validating every byte of it, [`decode_observation_box`] and
//! [`decode_visits`] its extras. Nothing here allocates, and no input, however corrupt,
//! makes these functions panic.
//!
//! # Format, versions 1 and 2
//!
//! Every integer is unsigned little-endian and every float an IEEE-754 binary64 stored as
//! the little-endian bytes of its bit pattern (`f64::to_le_bytes`), so a snapshot means the
//! same thing on every target. With `n = num_inputs`, `w = weight_count = 2^hash_bits`,
//! `b` = 1 when the observation box is present (version 2, flags bit 0) and 0 otherwise,
//! `v` = 1 when the visit bitmap is present (version 2, flags bit 1) and 0 otherwise,
//! `B = 16 b n` and `V = v ⌈w / 8⌉`:
//!
//! | offset               | size  | field           | meaning |
//! |----------------------|-------|-----------------|---------|
//! | 0                    | 4     | magic           | the bytes `b"TDTQ"` |
//! | 4                    | 2     | version         | u16, [`FORMAT_VERSION`] = 1 (no extras) or [`FORMAT_VERSION_EXTRAS`] = 2 |
//! | 6                    | 2     | flags           | u16; version 1: must be 0; version 2: bit 0 ([`FLAG_OBSERVATION_BOX`]) observation box present, bit 1 ([`FLAG_VISITS`]) visit bitmap present, at least one of the two set, every other bit 0 |
//! | 8                    | 4     | num_actions     | u32, `1..=`[`MAX_ACTIONS`](crate::sarsa::MAX_ACTIONS) |
//! | 12                   | 4     | num_tilings     | u32, at least 1 |
//! | 16                   | 1     | layout          | u8, a [`TileLayout`]: 0 joint, 1 per variable |
//! | 17                   | 1     | hash_bits       | u8, `1..=32`, and `2^hash_bits` must fit `usize` |
//! | 18                   | 2     | reserved        | must be zero |
//! | 20                   | 4     | num_inputs      | u32, `1..=`[`MAX_INPUTS`] |
//! | 24                   | 8 n   | tile_widths     | `n` × f64, each finite and > 0 |
//! | 24 + 8n              | B     | observation_box | only with flags bit 0: `n` pairs (low, high) of f64 in the variables' own units, each finite, low ≤ high |
//! | 24 + 8n + B          | 8     | weight_count    | u64, must equal `2^hash_bits` |
//! | 32 + 8n + B          | 8 w   | weights         | `w` × f64, each finite, in table order |
//! | 32 + 8n + B + 8w     | V     | visits          | only with flags bit 1: bit `i % 8` of byte `i / 8` set when weight `i` was visited; the bits past weight `w − 1` must be 0 |
//! | 32 + 8n + B + 8w + V | 4     | crc32           | u32, CRC-32 of bytes `0 .. 32 + 8n + B + 8w + V` |
//!
//! The total length is exactly `36 + 8n + B + 8w + V` bytes ([`encoded_len_with`];
//! [`encoded_len`] for version 1, where `B = V = 0` and the layout is version 1's
//! unchanged); a longer buffer is an error ([`SnapshotError::TrailingBytes`]), not a
//! snapshot followed by something else. The checksum is the CRC-32 of IEEE 802.3 and zlib
//! ([`crc32`]: reflected polynomial `0xEDB88320`, initial value and final XOR
//! `0xFFFFFFFF`). A Q-function without extras is always written as version 1, so every
//! valid snapshot has exactly one encoding.
//!
//! # Validation order
//!
//! A decoder reads the fields that locate the checksum first, then the checksum, then
//! the meaning of everything else, so that a damaged byte is reported as damage
//! ([`SnapshotError::BadChecksum`]) wherever that is possible:
//!
//! 1. magic ([`SnapshotError::BadMagic`]), version ([`SnapshotError::UnsupportedVersion`]
//!    unless 1 or 2), in version 2 flags bits 0 and 1 (which say whether the observation
//!    box and the visits are present; no error of their own), `num_inputs` range and
//!    `weight_count` size ([`SnapshotError::InvalidShape`]); a buffer too short for the
//!    field being read, or for the whole snapshot once its length is known, is
//!    [`SnapshotError::Truncated`];
//! 2. the exact length ([`SnapshotError::Truncated`], [`SnapshotError::TrailingBytes`]);
//! 3. the checksum ([`SnapshotError::BadChecksum`]);
//! 4. flags (version 1: any bit set; version 2: neither bit 0 nor bit 1 set, or any other
//!    bit set), layout, reserved bytes and the ranges of the other shape fields
//!    ([`SnapshotError::InvalidShape`]), the tile widths
//!    ([`SnapshotError::InvalidTileWidth`]), the observation box
//!    ([`SnapshotError::InvalidObservationBox`]), `weight_count == 2^hash_bits`
//!    ([`SnapshotError::WeightCountMismatch`]), every weight
//!    ([`SnapshotError::NonFiniteWeight`]) and the visit bits past the last weight
//!    ([`SnapshotError::InvalidShape`] `"visits"`).
//!
//! A future version may change anything after the version field; this decoder rejects
//! it rather than guess.

use core::fmt;

use crate::error::Error;
use crate::qfunction::{MAX_INPUTS, QMeta, TileLayout};
use crate::recognition::ObservationBox;

/// [`QMeta::validate`] in the snapshot's own error terms: the field out of range as
/// [`SnapshotError::InvalidShape`], a bad tile width as [`SnapshotError::InvalidTileWidth`].
///
/// # Errors
/// As described; any other core error (none is documented) as `InvalidShape` of its name.
pub fn check_meta(meta: &QMeta) -> Result<(), SnapshotError> {
    match meta.validate() {
        Ok(()) => Ok(()),
        Err(Error::InvalidParameter {
            name: "tile_widths",
            ..
        }) => Err(SnapshotError::InvalidTileWidth {
            index: meta.first_invalid_width().unwrap_or(0),
        }),
        Err(Error::InvalidParameter { name, .. }) => {
            Err(SnapshotError::InvalidShape { field: name })
        }
        Err(_) => Err(SnapshotError::InvalidShape { field: "meta" }),
    }
}

/// The first bytes of every snapshot.
pub const MAGIC: [u8; 4] = *b"TDTQ";

/// The format version of a snapshot without extras, which [`encode`] writes.
pub const FORMAT_VERSION: u16 = 1;

/// The format version of a snapshot with [`Extras`], which [`encode_with`] writes when it
/// is given one. This module reads both versions.
pub const FORMAT_VERSION_EXTRAS: u16 = 2;

/// Version-2 `flags` bit: the observation box follows the tile widths.
pub const FLAG_OBSERVATION_BOX: u16 = 1;

/// Version-2 `flags` bit: the visit bitmap follows the weights.
pub const FLAG_VISITS: u16 = 2;

/// Bytes from the magic to the end of `num_inputs`.
const FIXED_HEADER_LEN: usize = 24;
/// Bytes of the `weight_count` field.
const COUNT_LEN: usize = 8;
/// Bytes of the trailing checksum.
const CRC_LEN: usize = 4;
/// Bytes of one f64.
const F64_LEN: usize = 8;
/// Bytes of one variable's (low, high) pair in the observation box.
const BOUNDS_LEN: usize = 2 * F64_LEN;

/// Why a snapshot could not be written or read.
///
/// Every variant is `Copy` and carries only numbers and static names, so the type needs
/// no allocation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum SnapshotError {
    /// The buffer ends before the snapshot does.
    Truncated {
        /// Bytes needed: the end of the field that could not be read or, once the header
        /// is read, the snapshot's whole length.
        needed: usize,
        /// Bytes given.
        actual: usize,
    },
    /// The buffer continues past the end of the snapshot its header describes.
    TrailingBytes,
    /// The buffer does not start with [`MAGIC`]: it is not a snapshot.
    BadMagic,
    /// The snapshot has a format version other than [`FORMAT_VERSION`].
    UnsupportedVersion(u16),
    /// A header field is outside its documented range (see the [module docs](self)).
    InvalidShape {
        /// The field's name as in the format table, for example `"hash_bits"`.
        field: &'static str,
    },
    /// A weight slice or output buffer does not hold exactly the snapshot's weight count,
    /// or a visit-bitmap buffer not exactly its `⌈2^hash_bits / 8⌉` bytes.
    ShapeMismatch {
        /// Weights the snapshot has (`2^hash_bits`), or bytes of its visit bitmap.
        expected: usize,
        /// Length of the slice given.
        actual: usize,
    },
    /// The stored `weight_count` is not `2^hash_bits`.
    WeightCountMismatch {
        /// `2^hash_bits`.
        expected: u64,
        /// The stored count.
        actual: u64,
    },
    /// The stored CRC-32 differs from the one of the bytes before it: the snapshot was
    /// damaged.
    BadChecksum {
        /// The checksum in the snapshot.
        stored: u32,
        /// The checksum of the bytes read.
        computed: u32,
    },
    /// A weight is NaN or infinite.
    NonFiniteWeight {
        /// Its index in the weight table.
        index: usize,
    },
    /// A tile width is NaN, infinite, zero or negative.
    InvalidTileWidth {
        /// The state variable it belongs to.
        index: usize,
    },
    /// An observation-box bound is NaN or infinite, or a low bound is above its high one.
    InvalidObservationBox {
        /// The state variable it belongs to.
        index: usize,
    },
    /// The output buffer is too short for the encoded snapshot.
    BufferTooSmall {
        /// Bytes needed ([`encoded_len`]).
        needed: usize,
        /// Bytes given.
        actual: usize,
    },
}

impl fmt::Display for SnapshotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            SnapshotError::Truncated { needed, actual } => write!(
                f,
                "snapshot is truncated: {actual} bytes given, at least {needed} needed"
            ),
            SnapshotError::TrailingBytes => f.write_str("bytes follow the end of the snapshot"),
            SnapshotError::BadMagic => f.write_str("not a Q-function snapshot (bad magic)"),
            SnapshotError::UnsupportedVersion(v) => write!(
                f,
                "unsupported snapshot version {v} (this build reads versions {FORMAT_VERSION} and {FORMAT_VERSION_EXTRAS})"
            ),
            SnapshotError::InvalidShape { field } => {
                write!(f, "snapshot field `{field}` is out of range")
            }
            SnapshotError::ShapeMismatch { expected, actual } => write!(
                f,
                "weight buffer has length {actual}, the snapshot has {expected} weights"
            ),
            SnapshotError::WeightCountMismatch { expected, actual } => write!(
                f,
                "snapshot stores {actual} weights, its hash_bits require {expected}"
            ),
            SnapshotError::BadChecksum { stored, computed } => write!(
                f,
                "snapshot checksum mismatch: stored {stored:#010x}, computed {computed:#010x}"
            ),
            SnapshotError::NonFiniteWeight { index } => {
                write!(f, "weight {index} is NaN or infinite")
            }
            SnapshotError::InvalidTileWidth { index } => write!(
                f,
                "tile width {index} is not a finite value greater than zero"
            ),
            SnapshotError::InvalidObservationBox { index } => write!(
                f,
                "observation box of variable {index} is not a finite range with low <= high"
            ),
            SnapshotError::BufferTooSmall { needed, actual } => write!(
                f,
                "output buffer has {actual} bytes, the snapshot needs {needed}"
            ),
        }
    }
}

impl core::error::Error for SnapshotError {}

/// The CRC-32 lookup table, built at compile time.
const CRC_TABLE: [u32; 256] = crc_table();

/// The reflected polynomial of IEEE 802.3's CRC-32.
const CRC_POLY: u32 = 0xEDB8_8320;

/// The remainder of every byte value, eight shifts each.
const fn crc_table() -> [u32; 256] {
    let mut table = [0u32; 256];
    let mut byte = 0;
    while byte < 256 {
        let mut crc = byte as u32;
        let mut bit = 0;
        while bit < 8 {
            crc = if crc & 1 == 1 {
                (crc >> 1) ^ CRC_POLY
            } else {
                crc >> 1
            };
            bit += 1;
        }
        table[byte] = crc;
        byte += 1;
    }
    table
}

/// Feeds `bytes` into a running (pre-inverted) CRC-32 state.
fn crc32_update(mut state: u32, bytes: &[u8]) -> u32 {
    for &b in bytes {
        // A u8 index into a 256-entry table is always in bounds.
        state = (state >> 8) ^ CRC_TABLE[usize::from(state as u8 ^ b)];
    }
    state
}

/// The CRC-32 of `bytes` as zlib's `crc32` and IEEE 802.3 compute it: reflected polynomial
/// `0xEDB88320`, initial value `0xFFFFFFFF`, final XOR `0xFFFFFFFF`
/// (`crc32(b"123456789") == 0xCBF43926`).
pub fn crc32(bytes: &[u8]) -> u32 {
    !crc32_update(!0, bytes)
}

/// What a version-2 snapshot carries besides the Q-function; see the
/// [format table](self#format-versions-1-and-2).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Extras<'a> {
    /// The source task's observation box, one range per state variable.
    pub observation_box: Option<&'a ObservationBox>,
    /// The visit bitmap of the source's training: the bytes of a
    /// [`VisitMap`](crate::recognition::VisitMap) of the table's `2^hash_bits` weights
    /// ([`VisitMap::as_bytes`](crate::recognition::VisitMap::as_bytes), [`visits_len`]
    /// bytes).
    pub visits: Option<&'a [u8]>,
}

impl Extras<'_> {
    /// No extras: [`encode_with`] writes version 1, as [`encode`] does.
    pub const NONE: Extras<'static> = Extras {
        observation_box: None,
        visits: None,
    };

    /// The version-2 `flags` of these extras (0 for none).
    pub fn flags(&self) -> u16 {
        let mut flags = 0;
        if self.observation_box.is_some() {
            flags |= FLAG_OBSERVATION_BOX;
        }
        if self.visits.is_some() {
            flags |= FLAG_VISITS;
        }
        flags
    }
}

/// A validated snapshot's shape and which extras it carries ([`decode_info`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SnapshotInfo {
    /// The Q-function's shape.
    pub meta: QMeta,
    /// The format version: [`FORMAT_VERSION`] or [`FORMAT_VERSION_EXTRAS`].
    pub version: u16,
    /// Whether an observation box is stored ([`decode_observation_box`]).
    pub has_observation_box: bool,
    /// Whether a visit bitmap is stored ([`decode_visits`]).
    pub has_visits: bool,
}

/// Bytes of the visit bitmap of a Q-function with shape `meta`: `⌈2^hash_bits / 8⌉`
/// (saturating at `usize::MAX` for a `meta` that fails [`QMeta::validate`]).
pub fn visits_len(meta: &QMeta) -> usize {
    meta.checked_num_weights()
        .map_or(usize::MAX, |w| w.div_ceil(8))
}

/// The exact length in bytes of the version-1 snapshot of a Q-function with shape
/// `meta`: `36 + 8 · num_inputs + 8 · 2^hash_bits` ([`encoded_len_with`] without extras).
///
/// For a `meta` that fails [`QMeta::validate`] the result is only an upper bound and
/// saturates at `usize::MAX`; it never panics.
pub fn encoded_len(meta: &QMeta) -> usize {
    encoded_len_with(meta, Extras::NONE)
}

/// The exact length in bytes of the snapshot of a Q-function with shape `meta` and
/// `extras`: `36 + 8n + 8w`, plus `16n` with an observation box and `⌈w / 8⌉` with visits
/// (`n = num_inputs`, `w = 2^hash_bits`). Only which extras are present matters, not
/// their contents.
///
/// For a `meta` that fails [`QMeta::validate`] the result is only an upper bound and
/// saturates at `usize::MAX`; it never panics.
pub fn encoded_len_with(meta: &QMeta, extras: Extras<'_>) -> usize {
    let n = usize::try_from(meta.num_inputs).unwrap_or(usize::MAX);
    let widths = n.saturating_mul(F64_LEN);
    let bounds = if extras.observation_box.is_some() {
        n.saturating_mul(BOUNDS_LEN)
    } else {
        0
    };
    let weights = meta
        .checked_num_weights()
        .map_or(usize::MAX, |w| w.saturating_mul(F64_LEN));
    let visits = if extras.visits.is_some() {
        visits_len(meta)
    } else {
        0
    };
    (FIXED_HEADER_LEN + COUNT_LEN + CRC_LEN)
        .saturating_add(widths)
        .saturating_add(bounds)
        .saturating_add(weights)
        .saturating_add(visits)
}

/// Writes the version-1 snapshot of `weights` with shape `meta` into the start of `out`
/// and returns the number of bytes written, [`encoded_len`]`(meta)`: [`encode_with`]
/// without extras. Bytes of `out` past that are left alone.
///
/// Everything is checked before the first byte is written, so on error `out` is
/// unchanged.
///
/// # Errors
/// - the errors of [`QMeta::validate`];
/// - [`SnapshotError::ShapeMismatch`] if `weights.len()` is not `meta.num_weights()`;
/// - [`SnapshotError::NonFiniteWeight`] for the first NaN or infinite weight;
/// - [`SnapshotError::BufferTooSmall`] if `out` is shorter than [`encoded_len`]`(meta)`.
pub fn encode(meta: &QMeta, weights: &[f64], out: &mut [u8]) -> Result<usize, SnapshotError> {
    encode_with(meta, weights, Extras::NONE, out)
}

/// Writes the snapshot of `weights` with shape `meta` and `extras` into the start of
/// `out` and returns the number of bytes written, [`encoded_len_with`]`(meta, extras)`:
/// version 2 when an extra is given, version 1 (byte for byte [`encode`]'s) otherwise.
/// Bytes of `out` past that are left alone.
///
/// Everything is checked before the first byte is written, so on error `out` is
/// unchanged.
///
/// # Errors
/// - the errors of [`QMeta::validate`];
/// - [`SnapshotError::ShapeMismatch`] if `weights.len()` is not `meta.num_weights()`;
/// - [`SnapshotError::NonFiniteWeight`] for the first NaN or infinite weight;
/// - [`SnapshotError::InvalidShape`] `"observation_box"` for a box without one range per
///   state variable; `"visits"` for a bitmap that is not [`visits_len`]`(meta)` bytes
///   long or has bits set past the last weight;
/// - [`SnapshotError::BufferTooSmall`] if `out` is shorter than
///   [`encoded_len_with`]`(meta, extras)`.
pub fn encode_with(
    meta: &QMeta,
    weights: &[f64],
    extras: Extras<'_>,
    out: &mut [u8],
) -> Result<usize, SnapshotError> {
    check_meta(meta)?;
    let expected = meta.num_weights();
    if weights.len() != expected {
        return Err(SnapshotError::ShapeMismatch {
            expected,
            actual: weights.len(),
        });
    }
    if let Some(index) = weights.iter().position(|w| !w.is_finite()) {
        return Err(SnapshotError::NonFiniteWeight { index });
    }
    if let Some(b) = extras.observation_box
        && b.len() != meta.num_inputs as usize
    {
        return Err(SnapshotError::InvalidShape {
            field: "observation_box",
        });
    }
    if let Some(v) = extras.visits
        && (v.len() != visits_len(meta) || !spare_bits_clear(v, expected))
    {
        return Err(SnapshotError::InvalidShape { field: "visits" });
    }
    let len = encoded_len_with(meta, extras);
    let actual = out.len();
    let Some(out) = out.get_mut(..len) else {
        return Err(SnapshotError::BufferTooSmall {
            needed: len,
            actual,
        });
    };

    let flags = extras.flags();
    let version = if flags == 0 {
        FORMAT_VERSION
    } else {
        FORMAT_VERSION_EXTRAS
    };
    let mut w = Writer::new(out);
    w.put(MAGIC);
    w.put(version.to_le_bytes());
    w.put(flags.to_le_bytes());
    w.put(meta.num_actions.to_le_bytes());
    w.put(meta.num_tilings.to_le_bytes());
    w.put([meta.layout as u8]);
    // validate() bounded hash_bits to 1..=32.
    w.put([meta.hash_bits as u8]);
    w.put([0u8; 2]);
    w.put(meta.num_inputs.to_le_bytes());
    for width in meta.used_tile_widths() {
        w.put(width.to_le_bytes());
    }
    if let Some(b) = extras.observation_box {
        for (low, high) in b.low().iter().zip(b.high()) {
            w.put(low.to_le_bytes());
            w.put(high.to_le_bytes());
        }
    }
    w.put((expected as u64).to_le_bytes());
    for weight in weights {
        w.put(weight.to_le_bytes());
    }
    for &byte in extras.visits.unwrap_or_default() {
        w.put([byte]);
    }
    let crc = !w.crc;
    w.put(crc.to_le_bytes());
    if w.overrun || !w.rest.is_empty() {
        // Unreachable: `out` is exactly `encoded_len_with(meta, extras)` bytes long.
        return Err(SnapshotError::BufferTooSmall {
            needed: len,
            actual,
        });
    }
    Ok(len)
}

/// Whether no bit past weight `weights - 1` is set in the bitmap `bits`.
fn spare_bits_clear(bits: &[u8], weights: usize) -> bool {
    let spare = weights % 8;
    spare == 0 || bits.get(weights / 8).is_none_or(|b| b >> spare == 0)
}

/// Reads and validates the whole snapshot in `bytes` (either version) and returns its
/// shape.
///
/// Every byte is checked, the weights and extras included, so a snapshot that passes also
/// passes [`decode_weights`] with an output buffer of `meta.num_weights()` weights.
///
/// # Errors
/// In the order of the [module docs](self#validation-order):
/// [`SnapshotError::Truncated`], [`SnapshotError::BadMagic`],
/// [`SnapshotError::UnsupportedVersion`], [`SnapshotError::InvalidShape`] (`num_inputs`,
/// an impossible `weight_count`), [`SnapshotError::TrailingBytes`],
/// [`SnapshotError::BadChecksum`], then [`SnapshotError::InvalidShape`] (`flags`,
/// `layout`, `reserved`, and the fields of [`QMeta::validate`]),
/// [`SnapshotError::InvalidTileWidth`], [`SnapshotError::InvalidObservationBox`],
/// [`SnapshotError::WeightCountMismatch`], [`SnapshotError::NonFiniteWeight`] and
/// [`SnapshotError::InvalidShape`] (`visits`).
pub fn decode_meta(bytes: &[u8]) -> Result<QMeta, SnapshotError> {
    decode_info(bytes).map(|info| info.meta)
}

/// Validates the whole snapshot in `bytes` as [`decode_meta`] does and returns its shape,
/// version and which extras it carries.
///
/// # Errors
/// Those of [`decode_meta`].
pub fn decode_info(bytes: &[u8]) -> Result<SnapshotInfo, SnapshotError> {
    parse(bytes)?.validate()
}

/// Validates the whole snapshot in `bytes` as [`decode_meta`] does, then copies its
/// weights into `out` and returns its shape.
///
/// `out` is written only on success.
///
/// # Errors
/// The errors of [`decode_meta`], then [`SnapshotError::ShapeMismatch`] if `out.len()`
/// differs from the snapshot's weight count.
pub fn decode_weights(bytes: &[u8], out: &mut [f64]) -> Result<QMeta, SnapshotError> {
    let raw = parse(bytes)?;
    let info = raw.validate()?;
    let (weights, _) = raw.weights.as_chunks::<F64_LEN>();
    if out.len() != weights.len() {
        return Err(SnapshotError::ShapeMismatch {
            expected: weights.len(),
            actual: out.len(),
        });
    }
    for (dst, src) in out.iter_mut().zip(weights) {
        *dst = f64::from_le_bytes(*src);
    }
    Ok(info.meta)
}

/// Validates the whole snapshot in `bytes` as [`decode_meta`] does and returns its
/// observation box, `None` when it stores none (every version-1 snapshot).
///
/// # Errors
/// Those of [`decode_meta`].
pub fn decode_observation_box(bytes: &[u8]) -> Result<Option<ObservationBox>, SnapshotError> {
    let raw = parse(bytes)?;
    let info = raw.validate()?;
    if !info.has_observation_box {
        return Ok(None);
    }
    let mut low = [0.0; MAX_INPUTS];
    let mut high = [0.0; MAX_INPUTS];
    let n = raw.bounds.len() / BOUNDS_LEN;
    for ((l, h), pair) in low
        .iter_mut()
        .zip(high.iter_mut())
        .zip(raw.bounds.as_chunks::<BOUNDS_LEN>().0)
    {
        let (lo, hi) = pair.split_at(F64_LEN);
        *l = f64::from_le_bytes(lo.try_into().unwrap_or_default());
        *h = f64::from_le_bytes(hi.try_into().unwrap_or_default());
    }
    // Validated above: 1..=MAX_INPUTS finite ranges with low <= high.
    ObservationBox::new(&low[..n], &high[..n])
        .map(Some)
        .map_err(|_| SnapshotError::InvalidObservationBox { index: 0 })
}

/// Validates the whole snapshot in `bytes` as [`decode_meta`] does and copies its visit
/// bitmap (the bytes of a [`VisitMap`](crate::recognition::VisitMap) of its
/// `2^hash_bits` weights) into `out`. Returns `false`, and leaves `out` alone, when the
/// snapshot stores none (every version-1 snapshot).
///
/// `out` is written only on success.
///
/// # Errors
/// The errors of [`decode_meta`], then [`SnapshotError::ShapeMismatch`] (in bytes) if a
/// bitmap is stored and `out.len()` is not [`visits_len`] of the snapshot's shape.
pub fn decode_visits(bytes: &[u8], out: &mut [u8]) -> Result<bool, SnapshotError> {
    let raw = parse(bytes)?;
    let info = raw.validate()?;
    if !info.has_visits {
        return Ok(false);
    }
    if out.len() != raw.visits.len() {
        return Err(SnapshotError::ShapeMismatch {
            expected: raw.visits.len(),
            actual: out.len(),
        });
    }
    out.copy_from_slice(raw.visits);
    Ok(true)
}

/// A snapshot's fields as stored, before their meaning is checked.
struct Raw<'a> {
    version: u16,
    flags: u16,
    num_actions: u32,
    num_tilings: u32,
    layout: u8,
    hash_bits: u8,
    reserved: [u8; 2],
    num_inputs: u32,
    widths: &'a [u8],
    /// Empty without an observation box.
    bounds: &'a [u8],
    weight_count: u64,
    weights: &'a [u8],
    /// Empty without a visit bitmap.
    visits: &'a [u8],
}

/// Steps 1 to 3 of the validation order: the structure, the length and the checksum.
fn parse(bytes: &[u8]) -> Result<Raw<'_>, SnapshotError> {
    let mut r = Reader::new(bytes);
    if r.array::<4>()? != MAGIC {
        return Err(SnapshotError::BadMagic);
    }
    let version = u16::from_le_bytes(r.array()?);
    if version != FORMAT_VERSION && version != FORMAT_VERSION_EXTRAS {
        return Err(SnapshotError::UnsupportedVersion(version));
    }
    let flags = u16::from_le_bytes(r.array()?);
    // Only version 2's two defined bits place fields; the rest are checked in step 4.
    let placing = if version == FORMAT_VERSION_EXTRAS {
        flags
    } else {
        0
    };
    let num_actions = u32::from_le_bytes(r.array()?);
    let num_tilings = u32::from_le_bytes(r.array()?);
    let [layout] = r.array()?;
    let [hash_bits] = r.array()?;
    let reserved = r.array()?;
    let num_inputs = u32::from_le_bytes(r.array()?);
    let n = usize::try_from(num_inputs)
        .ok()
        .filter(|n| (1..=MAX_INPUTS).contains(n))
        .ok_or(SnapshotError::InvalidShape {
            field: "num_inputs",
        })?;
    let widths = r.take(n * F64_LEN)?;
    let bounds = if placing & FLAG_OBSERVATION_BOX != 0 {
        r.take(n * BOUNDS_LEN)?
    } else {
        &[]
    };
    let weight_count = u64::from_le_bytes(r.array()?);
    let sizes = usize::try_from(weight_count).ok().and_then(|c| {
        let weights = c.checked_mul(F64_LEN)?;
        let visits = if placing & FLAG_VISITS != 0 {
            c.div_ceil(8)
        } else {
            0
        };
        let total = r
            .pos
            .checked_add(weights)?
            .checked_add(visits)?
            .checked_add(CRC_LEN)?;
        Some((weights, visits, total))
    });
    let Some((weights_len, visits_len, total)) = sizes else {
        return Err(SnapshotError::InvalidShape {
            field: "weight_count",
        });
    };
    if bytes.len() < total {
        return Err(SnapshotError::Truncated {
            needed: total,
            actual: bytes.len(),
        });
    }
    if bytes.len() > total {
        return Err(SnapshotError::TrailingBytes);
    }
    let weights = r.take(weights_len)?;
    let visits = r.take(visits_len)?;
    let body_len = r.pos;
    let stored = u32::from_le_bytes(r.array()?);
    let computed = crc32(bytes.get(..body_len).unwrap_or_default());
    if stored != computed {
        return Err(SnapshotError::BadChecksum { stored, computed });
    }
    Ok(Raw {
        version,
        flags,
        num_actions,
        num_tilings,
        layout,
        hash_bits,
        reserved,
        num_inputs,
        widths,
        bounds,
        weight_count,
        weights,
        visits,
    })
}

impl Raw<'_> {
    /// Step 4 of the validation order: what the checksummed fields mean.
    fn validate(&self) -> Result<SnapshotInfo, SnapshotError> {
        let flags_valid = if self.version == FORMAT_VERSION {
            self.flags == 0
        } else {
            self.flags != 0 && self.flags & !(FLAG_OBSERVATION_BOX | FLAG_VISITS) == 0
        };
        if !flags_valid {
            return Err(SnapshotError::InvalidShape { field: "flags" });
        }
        let layout = match self.layout {
            0 => TileLayout::Joint,
            1 => TileLayout::PerVariable,
            _ => return Err(SnapshotError::InvalidShape { field: "layout" }),
        };
        if self.reserved != [0; 2] {
            return Err(SnapshotError::InvalidShape { field: "reserved" });
        }
        let mut tile_widths = [0.0; MAX_INPUTS];
        for (dst, src) in tile_widths
            .iter_mut()
            .zip(self.widths.as_chunks::<F64_LEN>().0)
        {
            *dst = f64::from_le_bytes(*src);
        }
        let meta = QMeta {
            num_actions: self.num_actions,
            num_tilings: self.num_tilings,
            layout,
            hash_bits: u32::from(self.hash_bits),
            num_inputs: self.num_inputs,
            tile_widths,
        };
        check_meta(&meta)?;
        let (bounds, _) = self.bounds.as_chunks::<F64_LEN>();
        for (index, pair) in bounds.chunks_exact(2).enumerate() {
            let low = f64::from_le_bytes(pair[0]);
            let high = f64::from_le_bytes(pair[1]);
            if !(low.is_finite() && high.is_finite() && low <= high) {
                return Err(SnapshotError::InvalidObservationBox { index });
            }
        }
        let expected = meta.num_weights() as u64;
        if self.weight_count != expected {
            return Err(SnapshotError::WeightCountMismatch {
                expected,
                actual: self.weight_count,
            });
        }
        let (weights, _) = self.weights.as_chunks::<F64_LEN>();
        if let Some(index) = weights
            .iter()
            .position(|w| !f64::from_le_bytes(*w).is_finite())
        {
            return Err(SnapshotError::NonFiniteWeight { index });
        }
        if !spare_bits_clear(self.visits, meta.num_weights()) {
            return Err(SnapshotError::InvalidShape { field: "visits" });
        }
        Ok(SnapshotInfo {
            meta,
            version: self.version,
            has_observation_box: self.flags & FLAG_OBSERVATION_BOX != 0,
            has_visits: self.flags & FLAG_VISITS != 0,
        })
    }
}

/// Reads fields front to back, reporting a short buffer as [`SnapshotError::Truncated`].
struct Reader<'a> {
    rest: &'a [u8],
    pos: usize,
    len: usize,
}

impl<'a> Reader<'a> {
    fn new(bytes: &'a [u8]) -> Self {
        Self {
            rest: bytes,
            pos: 0,
            len: bytes.len(),
        }
    }

    fn truncated(&self, n: usize) -> SnapshotError {
        SnapshotError::Truncated {
            needed: self.pos.saturating_add(n),
            actual: self.len,
        }
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], SnapshotError> {
        let (head, tail) = self.rest.split_at_checked(n).ok_or(self.truncated(n))?;
        self.rest = tail;
        self.pos += n;
        Ok(head)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], SnapshotError> {
        let (head, tail) = self
            .rest
            .split_first_chunk::<N>()
            .ok_or(self.truncated(N))?;
        self.rest = tail;
        self.pos += N;
        Ok(*head)
    }
}

/// Writes fields front to back into an exactly sized buffer, keeping a running CRC-32.
struct Writer<'a> {
    rest: &'a mut [u8],
    crc: u32,
    overrun: bool,
}

impl<'a> Writer<'a> {
    fn new(out: &'a mut [u8]) -> Self {
        Self {
            rest: out,
            crc: !0,
            overrun: false,
        }
    }

    fn put<const N: usize>(&mut self, bytes: [u8; N]) {
        let rest = core::mem::take(&mut self.rest);
        match rest.split_first_chunk_mut::<N>() {
            Some((head, tail)) => {
                *head = bytes;
                self.crc = crc32_update(self.crc, &bytes);
                self.rest = tail;
            }
            // Never happens for a buffer of `encoded_len` bytes; `rest` stays empty.
            None => self.overrun = true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sarsa::MAX_ACTIONS;

    /// 3 actions, 14 joint tilings, 2 inputs, 4 weights: 84 bytes.
    fn meta_2d() -> QMeta {
        let mut tile_widths = [0.0; MAX_INPUTS];
        tile_widths[0] = 1.7 / 8.0;
        tile_widths[1] = 0.14 / 8.0;
        QMeta {
            num_actions: 3,
            num_tilings: 14,
            layout: TileLayout::Joint,
            hash_bits: 2,
            num_inputs: 2,
            tile_widths,
        }
    }

    /// Weights whose bit patterns a sloppy codec would change: −0, a subnormal, extremes.
    const WEIGHTS_2D: [f64; 4] = [1.5, -0.0, 5e-324, -1e300];

    const LEN_2D: usize = 84;
    const COUNT_AT: usize = 24 + 16;
    const WEIGHTS_AT: usize = COUNT_AT + 8;

    fn encoded_2d() -> [u8; LEN_2D] {
        let mut buf = [0u8; LEN_2D];
        assert_eq!(encode(&meta_2d(), &WEIGHTS_2D, &mut buf), Ok(LEN_2D));
        buf
    }

    /// Recomputes the checksum so a test reaches the check it is aimed at.
    fn reseal(buf: &mut [u8]) {
        let body = buf.len() - CRC_LEN;
        let crc = crc32(&buf[..body]);
        buf[body..].copy_from_slice(&crc.to_le_bytes());
    }

    fn decode_both(buf: &[u8]) -> Result<QMeta, SnapshotError> {
        let mut out = [7.0; 4];
        let by_weights = decode_weights(buf, &mut out);
        if by_weights.is_err() {
            assert_eq!(out, [7.0; 4], "out was written on error");
        }
        let by_meta = decode_meta(buf);
        assert_eq!(by_meta, by_weights);
        by_meta
    }

    #[test]
    fn crc32_matches_the_standard_check_value() {
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
        assert_eq!(
            crc32(b"The quick brown fox jumps over the lazy dog"),
            0x414F_A339
        );
    }

    #[test]
    fn crc32_table_matches_published_entries() {
        assert_eq!(CRC_TABLE[0], 0);
        assert_eq!(CRC_TABLE[1], 0x7707_3096);
        assert_eq!(CRC_TABLE[128], 0xEDB8_8320);
        assert_eq!(CRC_TABLE[255], 0x2D02_EF8D);
    }

    #[test]
    fn crc32_is_incremental() {
        let whole = crc32(b"123456789");
        let split = !crc32_update(crc32_update(!0, b"1234"), b"56789");
        assert_eq!(whole, split);
    }

    #[test]
    fn encoded_len_follows_the_table() {
        assert_eq!(encoded_len(&meta_2d()), LEN_2D);
        let mut meta = meta_2d();
        meta.num_inputs = 4;
        meta.hash_bits = 10;
        assert_eq!(encoded_len(&meta), 36 + 32 + 8 * 1024);
    }

    #[test]
    fn encoded_len_never_panics_on_nonsense() {
        let mut meta = meta_2d();
        meta.hash_bits = 200;
        assert_eq!(encoded_len(&meta), usize::MAX);
        meta.hash_bits = 63;
        meta.num_inputs = u32::MAX;
        assert_eq!(encoded_len(&meta), usize::MAX);
    }

    #[test]
    fn header_bytes_follow_the_table() {
        let buf = encoded_2d();
        assert_eq!(&buf[0..4], b"TDTQ");
        assert_eq!(buf[4..6], [1, 0]);
        assert_eq!(buf[6..8], [0, 0]);
        assert_eq!(buf[8..12], 3u32.to_le_bytes());
        assert_eq!(buf[12..16], 14u32.to_le_bytes());
        assert_eq!(buf[16], 0);
        assert_eq!(buf[17], 2);
        assert_eq!(buf[18..20], [0, 0]);
        assert_eq!(buf[20..24], 2u32.to_le_bytes());
        assert_eq!(buf[24..32], (1.7f64 / 8.0).to_le_bytes());
        assert_eq!(buf[32..40], (0.14f64 / 8.0).to_le_bytes());
        assert_eq!(buf[COUNT_AT..WEIGHTS_AT], 4u64.to_le_bytes());
        for (i, w) in WEIGHTS_2D.iter().enumerate() {
            let at = WEIGHTS_AT + 8 * i;
            assert_eq!(buf[at..at + 8], w.to_bits().to_le_bytes());
        }
        // zlib.crc32 of the same 80 bytes, computed independently with Python.
        assert_eq!(buf[80..84], 0xCF9D_A0F6u32.to_le_bytes());
    }

    #[test]
    fn golden_per_variable_snapshot() {
        let mut tile_widths = [0.0; MAX_INPUTS];
        tile_widths[..4].copy_from_slice(&[0.25, 0.5, 1.0, 2.0]);
        let meta = QMeta {
            num_actions: 5,
            num_tilings: 32,
            layout: TileLayout::PerVariable,
            hash_bits: 1,
            num_inputs: 4,
            tile_widths,
        };
        let mut buf = [0u8; 84];
        assert_eq!(encode(&meta, &[-7.25, 3.0], &mut buf), Ok(84));
        assert_eq!(buf[16], 1);
        assert_eq!(buf[80..84], 0xACF3_EBA7u32.to_le_bytes());
        let mut out = [0.0; 2];
        assert_eq!(decode_weights(&buf, &mut out), Ok(meta));
        assert_eq!(out, [-7.25, 3.0]);
    }

    #[test]
    fn round_trip_is_bit_identical() {
        let buf = encoded_2d();
        assert_eq!(decode_meta(&buf), Ok(meta_2d()));
        let mut out = [0.0; 4];
        assert_eq!(decode_weights(&buf, &mut out), Ok(meta_2d()));
        for (a, b) in out.iter().zip(&WEIGHTS_2D) {
            assert_eq!(a.to_bits(), b.to_bits());
        }
    }

    #[test]
    fn round_trip_of_every_input_count_and_a_larger_table() {
        let mut weights = [0.0; 256];
        for (i, w) in weights.iter_mut().enumerate() {
            *w = (i as f64 - 100.0) * 0.37;
        }
        for n in 1..=MAX_INPUTS as u32 {
            let mut meta = meta_2d();
            meta.layout = TileLayout::PerVariable;
            meta.num_inputs = n;
            meta.hash_bits = 8;
            meta.tile_widths = [0.0; MAX_INPUTS];
            for (i, w) in meta.tile_widths[..n as usize].iter_mut().enumerate() {
                *w = 0.125 * (i + 1) as f64;
            }
            let mut buf = [0u8; 36 + 8 * MAX_INPUTS + 8 * 256];
            let len = encode(&meta, &weights, &mut buf).unwrap();
            assert_eq!(len, encoded_len(&meta));
            let mut out = [0.0; 256];
            assert_eq!(decode_weights(&buf[..len], &mut out), Ok(meta));
            assert_eq!(out, weights);
        }
    }

    #[test]
    fn unused_tile_widths_are_ignored_and_decode_as_zero() {
        let mut meta = meta_2d();
        meta.tile_widths[5] = f64::NAN;
        let mut buf = [0u8; LEN_2D];
        assert_eq!(encode(&meta, &WEIGHTS_2D, &mut buf), Ok(LEN_2D));
        assert_eq!(buf, encoded_2d());
        assert_eq!(decode_meta(&buf).unwrap().tile_widths[5], 0.0);
    }

    #[test]
    fn encode_into_a_longer_buffer_leaves_the_rest() {
        let mut buf = [0xAA; LEN_2D + 10];
        assert_eq!(encode(&meta_2d(), &WEIGHTS_2D, &mut buf), Ok(LEN_2D));
        assert_eq!(buf[..LEN_2D], encoded_2d());
        assert!(buf[LEN_2D..].iter().all(|&b| b == 0xAA));
    }

    #[test]
    fn every_prefix_is_truncated() {
        let buf = encoded_2d();
        for len in 0..LEN_2D {
            match decode_both(&buf[..len]) {
                Err(SnapshotError::Truncated { needed, actual }) => {
                    assert_eq!(actual, len);
                    assert!(
                        needed > len && needed <= LEN_2D,
                        "len {len}: needed {needed}"
                    );
                }
                other => panic!("prefix of {len} bytes gave {other:?}"),
            }
        }
        // Once the header is read the whole length is reported.
        assert_eq!(
            decode_meta(&buf[..WEIGHTS_AT]),
            Err(SnapshotError::Truncated {
                needed: LEN_2D,
                actual: WEIGHTS_AT
            })
        );
    }

    #[test]
    fn trailing_bytes_are_rejected() {
        let mut buf = [0u8; LEN_2D + 8];
        buf[..LEN_2D].copy_from_slice(&encoded_2d());
        for extra in 1..=8 {
            assert_eq!(
                decode_both(&buf[..LEN_2D + extra]),
                Err(SnapshotError::TrailingBytes)
            );
        }
    }

    #[test]
    fn wrong_magic_is_rejected() {
        for i in 0..4 {
            let mut buf = encoded_2d();
            buf[i] = b'x';
            reseal(&mut buf);
            assert_eq!(decode_both(&buf), Err(SnapshotError::BadMagic));
        }
        assert_eq!(decode_meta(b"TDTX"), Err(SnapshotError::BadMagic));
        assert_eq!(
            decode_meta(b"not a snapshot at all"),
            Err(SnapshotError::BadMagic)
        );
    }

    #[test]
    fn wrong_version_is_rejected() {
        for v in [0u16, 3, 0x0100, u16::MAX] {
            let mut buf = encoded_2d();
            buf[4..6].copy_from_slice(&v.to_le_bytes());
            reseal(&mut buf);
            assert_eq!(decode_both(&buf), Err(SnapshotError::UnsupportedVersion(v)));
        }
    }

    /// Sets `bytes` at `at`, reseals, and expects `field` to be reported.
    fn expect_invalid(at: usize, bytes: &[u8], field: &'static str) {
        let mut buf = encoded_2d();
        buf[at..at + bytes.len()].copy_from_slice(bytes);
        reseal(&mut buf);
        assert_eq!(
            decode_both(&buf),
            Err(SnapshotError::InvalidShape { field }),
            "{field} = {bytes:?}"
        );
    }

    #[test]
    fn each_shape_field_out_of_range_is_rejected() {
        for v in [1u16, 0x8000, u16::MAX] {
            expect_invalid(6, &v.to_le_bytes(), "flags");
        }
        for v in [0u32, MAX_ACTIONS as u32 + 1, u32::MAX] {
            expect_invalid(8, &v.to_le_bytes(), "num_actions");
        }
        expect_invalid(12, &0u32.to_le_bytes(), "num_tilings");
        for v in [2u8, 255] {
            expect_invalid(16, &[v], "layout");
        }
        for v in [0u8, 33, 64, 255] {
            expect_invalid(17, &[v], "hash_bits");
        }
        expect_invalid(18, &[1, 0], "reserved");
        expect_invalid(18, &[0, 0x80], "reserved");
        for v in [0u32, MAX_INPUTS as u32 + 1, u32::MAX] {
            expect_invalid(20, &v.to_le_bytes(), "num_inputs");
        }
    }

    #[test]
    fn shape_fields_at_their_limits_are_accepted() {
        let mut buf = encoded_2d();
        buf[8..12].copy_from_slice(&(MAX_ACTIONS as u32).to_le_bytes());
        buf[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
        buf[16] = 1;
        reseal(&mut buf);
        let meta = decode_both(&buf).unwrap();
        assert_eq!(meta.num_actions, MAX_ACTIONS as u32);
        assert_eq!(meta.num_tilings, u32::MAX);
        assert_eq!(meta.layout, TileLayout::PerVariable);
    }

    #[test]
    fn bad_tile_widths_are_rejected() {
        for (index, at) in [(0usize, 24usize), (1, 32)] {
            for w in [0.0, -0.0, -0.5, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut buf = encoded_2d();
                buf[at..at + 8].copy_from_slice(&w.to_le_bytes());
                reseal(&mut buf);
                assert_eq!(
                    decode_both(&buf),
                    Err(SnapshotError::InvalidTileWidth { index })
                );
            }
        }
    }

    #[test]
    fn weight_count_must_match_hash_bits() {
        for (bits, expected) in [(1u8, 2u64), (3, 8), (32, 1 << 32)] {
            let mut buf = encoded_2d();
            buf[17] = bits;
            reseal(&mut buf);
            assert_eq!(
                decode_both(&buf),
                Err(SnapshotError::WeightCountMismatch {
                    expected,
                    actual: 4
                })
            );
        }
    }

    #[test]
    fn weight_count_field_alone_changes_the_length() {
        let set = |count: u64| {
            let mut buf = encoded_2d();
            buf[COUNT_AT..WEIGHTS_AT].copy_from_slice(&count.to_le_bytes());
            reseal(&mut buf);
            decode_both(&buf)
        };
        assert_eq!(set(3), Err(SnapshotError::TrailingBytes));
        assert_eq!(set(0), Err(SnapshotError::TrailingBytes));
        assert_eq!(
            set(5),
            Err(SnapshotError::Truncated {
                needed: LEN_2D + 8,
                actual: LEN_2D
            })
        );
        assert_eq!(
            set(u64::MAX),
            Err(SnapshotError::InvalidShape {
                field: "weight_count"
            })
        );
        assert_eq!(
            set(u64::MAX / 8),
            Err(SnapshotError::InvalidShape {
                field: "weight_count"
            })
        );
    }

    #[test]
    fn every_flipped_bit_is_detected() {
        let clean = encoded_2d();
        for byte in 0..LEN_2D {
            for bit in 0..8 {
                let mut buf = clean;
                buf[byte] ^= 1 << bit;
                let got = decode_both(&buf);
                let ok = match byte {
                    0..4 => got == Err(SnapshotError::BadMagic),
                    4..6 => matches!(got, Err(SnapshotError::UnsupportedVersion(_))),
                    // The fields that say where the checksum is.
                    20..24 | COUNT_AT..WEIGHTS_AT => matches!(
                        got,
                        Err(SnapshotError::Truncated { .. }
                            | SnapshotError::TrailingBytes
                            | SnapshotError::InvalidShape { .. })
                    ),
                    _ => matches!(got, Err(SnapshotError::BadChecksum { .. })),
                };
                assert!(ok, "byte {byte} bit {bit}: {got:?}");
            }
        }
    }

    #[test]
    fn checksum_error_reports_both_values() {
        let mut buf = encoded_2d();
        buf[LEN_2D - 1] ^= 0xFF;
        let stored = u32::from_le_bytes(buf[80..84].try_into().unwrap());
        assert_eq!(
            decode_both(&buf),
            Err(SnapshotError::BadChecksum {
                stored,
                computed: 0xCF9D_A0F6
            })
        );
    }

    #[test]
    fn non_finite_weight_with_valid_checksum_is_rejected() {
        for index in 0..4 {
            for w in [f64::NAN, -f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let mut buf = encoded_2d();
                let at = WEIGHTS_AT + 8 * index;
                buf[at..at + 8].copy_from_slice(&w.to_le_bytes());
                reseal(&mut buf);
                assert_eq!(
                    decode_both(&buf),
                    Err(SnapshotError::NonFiniteWeight { index })
                );
            }
        }
    }

    #[test]
    fn out_buffer_of_wrong_length_is_rejected_untouched() {
        let buf = encoded_2d();
        for len in [0usize, 1, 3, 5, 8] {
            let mut out = [9.0; 8];
            assert_eq!(
                decode_weights(&buf, &mut out[..len]),
                Err(SnapshotError::ShapeMismatch {
                    expected: 4,
                    actual: len
                })
            );
            assert_eq!(out, [9.0; 8]);
        }
    }

    #[test]
    fn encode_rejects_bad_weights_before_writing() {
        let meta = meta_2d();
        let mut buf = [0x55; LEN_2D];
        assert_eq!(
            encode(&meta, &WEIGHTS_2D[..3], &mut buf),
            Err(SnapshotError::ShapeMismatch {
                expected: 4,
                actual: 3
            })
        );
        assert_eq!(
            encode(&meta, &[0.0; 5], &mut buf),
            Err(SnapshotError::ShapeMismatch {
                expected: 4,
                actual: 5
            })
        );
        assert_eq!(
            encode(&meta, &[0.0, 1.0, f64::NAN, 0.0], &mut buf),
            Err(SnapshotError::NonFiniteWeight { index: 2 })
        );
        assert_eq!(
            encode(&meta, &[f64::NEG_INFINITY, 0.0, 0.0, 0.0], &mut buf),
            Err(SnapshotError::NonFiniteWeight { index: 0 })
        );
        assert!(buf.iter().all(|&b| b == 0x55));
    }

    #[test]
    fn encode_rejects_a_short_buffer_before_writing() {
        let mut buf = [0x55; LEN_2D];
        for len in [0, 1, 36, LEN_2D - 1] {
            assert_eq!(
                encode(&meta_2d(), &WEIGHTS_2D, &mut buf[..len]),
                Err(SnapshotError::BufferTooSmall {
                    needed: LEN_2D,
                    actual: len
                })
            );
        }
        assert!(buf.iter().all(|&b| b == 0x55));
    }

    #[test]
    fn encode_rejects_an_invalid_meta() {
        let mut buf = [0u8; 4096];
        let check = |change: fn(&mut QMeta), want: SnapshotError| {
            let mut meta = meta_2d();
            change(&mut meta);
            assert_eq!(check_meta(&meta), Err(want));
            let mut buf = [0u8; 128];
            assert_eq!(encode(&meta, &WEIGHTS_2D, &mut buf), Err(want));
        };
        let shape = |field| SnapshotError::InvalidShape { field };
        check(|m| m.num_actions = 0, shape("num_actions"));
        check(|m| m.num_actions = 17, shape("num_actions"));
        check(|m| m.num_tilings = 0, shape("num_tilings"));
        check(|m| m.hash_bits = 0, shape("hash_bits"));
        check(|m| m.hash_bits = 33, shape("hash_bits"));
        check(|m| m.hash_bits = 64, shape("hash_bits"));
        check(|m| m.hash_bits = u32::MAX, shape("hash_bits"));
        check(|m| m.num_inputs = 0, shape("num_inputs"));
        check(
            |m| m.num_inputs = MAX_INPUTS as u32 + 1,
            shape("num_inputs"),
        );
        check(|m| m.num_inputs = u32::MAX, shape("num_inputs"));
        check(
            |m| m.tile_widths[1] = 0.0,
            SnapshotError::InvalidTileWidth { index: 1 },
        );
        check(
            |m| m.tile_widths[0] = f64::NAN,
            SnapshotError::InvalidTileWidth { index: 0 },
        );
        // A valid meta with the wrong number of weights.
        let mut meta = meta_2d();
        meta.hash_bits = 3;
        assert_eq!(
            encode(&meta, &WEIGHTS_2D, &mut buf),
            Err(SnapshotError::ShapeMismatch {
                expected: 8,
                actual: 4
            })
        );
    }

    #[cfg(target_pointer_width = "64")]
    #[test]
    fn thirty_two_hash_bits_are_valid_on_64_bit_targets() {
        let mut meta = meta_2d();
        meta.hash_bits = 32;
        assert_eq!(check_meta(&meta), Ok(()));
        assert_eq!(meta.checked_num_weights(), Some(1 << 32));
        assert_eq!(encoded_len(&meta), 36 + 16 + (8 << 32));
    }

    /// Deterministic pseudo-random bytes (xorshift64 from `state`).
    fn byte_soup(mut state: u64) -> impl FnMut() -> u8 {
        move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state as u8
        }
    }

    #[test]
    fn arbitrary_bytes_never_panic() {
        // A cheap deterministic byte soup, plus every valid header with random tails.
        let mut next = byte_soup(0x9E37_79B9_7F4A_7C15);
        let clean = encoded_2d();
        for _ in 0..2000 {
            let mut buf = clean;
            let len = usize::from(next()) % (LEN_2D + 1);
            let flips = usize::from(next() % 4);
            for _ in 0..flips {
                let at = usize::from(next()) % LEN_2D;
                buf[at] = next();
            }
            let _ = decode_both(&buf[..len]);
        }
    }

    // Version 2: the observation box and the visit bitmap.

    /// Mountain Car 2D's box and the visits of weights 1 and 3.
    fn box_2d() -> ObservationBox {
        ObservationBox::new(&[-1.2, -0.07], &[0.6, 0.07]).unwrap()
    }
    const VISITS_2D: [u8; 1] = [0b1010];
    /// Box and visits: 84 + 32 + 1 bytes.
    const LEN_BOTH: usize = LEN_2D + 32 + 1;
    const BOX_AT: usize = 40;
    const COUNT_AT_BOTH: usize = BOX_AT + 32;
    const WEIGHTS_AT_BOTH: usize = COUNT_AT_BOTH + 8;
    const VISITS_AT_BOTH: usize = WEIGHTS_AT_BOTH + 32;

    type Buf = heapless::Vec<u8, 128>;

    fn extras(b: &ObservationBox, with_box: bool, with_visits: bool) -> Extras<'_> {
        Extras {
            observation_box: with_box.then_some(b),
            visits: with_visits.then_some(&VISITS_2D[..]),
        }
    }

    fn encoded_with(with_box: bool, with_visits: bool) -> Buf {
        let b = box_2d();
        let e = extras(&b, with_box, with_visits);
        let len = encoded_len_with(&meta_2d(), e);
        let mut buf = Buf::new();
        buf.resize(len, 0).unwrap();
        assert_eq!(encode_with(&meta_2d(), &WEIGHTS_2D, e, &mut buf), Ok(len));
        buf
    }

    /// Every decoder on `buf`: they agree, and none writes its output on error.
    fn decode_all(buf: &[u8]) -> Result<SnapshotInfo, SnapshotError> {
        let info = decode_info(buf);
        assert_eq!(decode_both(buf), info.map(|i| i.meta));
        let boxed = decode_observation_box(buf);
        let mut visits = [0x5A; 1];
        let got = decode_visits(buf, &mut visits);
        match info {
            Ok(i) => {
                assert_eq!(boxed.unwrap().is_some(), i.has_observation_box);
                assert_eq!(got, Ok(i.has_visits));
            }
            Err(e) => {
                assert_eq!(boxed, Err(e));
                assert_eq!(got, Err(e));
                assert_eq!(visits, [0x5A], "visits written on error");
            }
        }
        info
    }

    #[test]
    fn encode_with_no_extras_is_version_one_byte_for_byte() {
        assert_eq!(encoded_with(false, false), encoded_2d());
        assert_eq!(encoded_len_with(&meta_2d(), Extras::NONE), LEN_2D);
        assert_eq!(Extras::NONE.flags(), 0);
        let info = decode_info(&encoded_2d()).unwrap();
        assert_eq!(
            info,
            SnapshotInfo {
                meta: meta_2d(),
                version: 1,
                has_observation_box: false,
                has_visits: false
            }
        );
        assert_eq!(decode_observation_box(&encoded_2d()), Ok(None));
        let mut out = [7u8; 1];
        assert_eq!(decode_visits(&encoded_2d(), &mut out), Ok(false));
        assert_eq!(out, [7], "left alone without visits");
    }

    #[test]
    fn golden_version_two_snapshot_follows_the_table() {
        let buf = encoded_with(true, true);
        assert_eq!(buf.len(), LEN_BOTH);
        assert_eq!(
            encoded_len_with(&meta_2d(), extras(&box_2d(), true, true)),
            LEN_BOTH
        );
        assert_eq!(buf[4..6], [2, 0]);
        assert_eq!(buf[6..8], [3, 0]);
        assert_eq!(buf[8..BOX_AT], encoded_2d()[8..40]);
        for (i, x) in [-1.2f64, 0.6, -0.07, 0.07].iter().enumerate() {
            assert_eq!(buf[BOX_AT + 8 * i..BOX_AT + 8 * i + 8], x.to_le_bytes());
        }
        assert_eq!(buf[COUNT_AT_BOTH..WEIGHTS_AT_BOTH], 4u64.to_le_bytes());
        assert_eq!(buf[WEIGHTS_AT_BOTH..VISITS_AT_BOTH], encoded_2d()[48..80]);
        assert_eq!(buf[VISITS_AT_BOTH], 0b1010);
        // zlib.crc32 of the same 113 bytes, computed independently with Python.
        assert_eq!(buf[113..117], 0xBEB2_629Eu32.to_le_bytes());
    }

    #[test]
    fn version_two_round_trips_with_box_visits_or_both() {
        for (with_box, with_visits, len) in [
            (true, false, LEN_2D + 32),
            (false, true, LEN_2D + 1),
            (true, true, LEN_BOTH),
        ] {
            let buf = encoded_with(with_box, with_visits);
            assert_eq!(buf.len(), len);
            let info = decode_all(&buf).unwrap();
            assert_eq!(info.meta, meta_2d());
            assert_eq!(info.version, 2);
            assert_eq!(
                (info.has_observation_box, info.has_visits),
                (with_box, with_visits)
            );
            let mut w = [0.0; 4];
            assert_eq!(decode_weights(&buf, &mut w), Ok(meta_2d()));
            for (a, b) in w.iter().zip(&WEIGHTS_2D) {
                assert_eq!(a.to_bits(), b.to_bits());
            }
            let b = decode_observation_box(&buf).unwrap();
            assert_eq!(b, with_box.then(box_2d));
            let mut v = [0u8; 1];
            assert_eq!(decode_visits(&buf, &mut v), Ok(with_visits));
            assert_eq!(v, if with_visits { VISITS_2D } else { [0] });
            if with_visits {
                let map = crate::recognition::VisitMap::new(v, 4).unwrap();
                assert!(map.contains(1) && map.contains(3) && !map.contains(0));
            }
        }
    }

    #[test]
    fn version_two_every_prefix_is_truncated_and_trailing_bytes_rejected() {
        for (with_box, with_visits) in [(true, false), (false, true), (true, true)] {
            let buf = encoded_with(with_box, with_visits);
            for len in 0..buf.len() {
                match decode_all(&buf[..len]) {
                    Err(SnapshotError::Truncated { needed, actual }) => {
                        assert_eq!(actual, len);
                        assert!(needed > len && needed <= buf.len(), "{len}: {needed}");
                    }
                    other => panic!("prefix of {len} bytes gave {other:?}"),
                }
            }
            let mut long = buf.clone();
            long.push(0).unwrap();
            assert_eq!(decode_all(&long), Err(SnapshotError::TrailingBytes));
        }
    }

    #[test]
    fn version_two_every_flipped_bit_is_detected() {
        let clean = encoded_with(true, true);
        for byte in 0..clean.len() {
            for bit in 0..8 {
                let mut buf = clean.clone();
                buf[byte] ^= 1 << bit;
                let got = decode_all(&buf);
                let ok = match (byte, bit) {
                    (0..4, _) => got == Err(SnapshotError::BadMagic),
                    // Version 1 reads the same bytes at other places, or no version at all.
                    (4..6, _) => matches!(
                        got,
                        Err(SnapshotError::UnsupportedVersion(_)
                            | SnapshotError::Truncated { .. }
                            | SnapshotError::TrailingBytes)
                    ),
                    // The fields that say where the checksum is. A changed one may also
                    // land on a length that fits by chance (num_inputs 3 reads the
                    // weight 5e-324, bits 1, as the weight count): then the checksum
                    // catches it.
                    (6, 0 | 1) | (20..24, _) | (COUNT_AT_BOTH..WEIGHTS_AT_BOTH, _) => matches!(
                        got,
                        Err(SnapshotError::Truncated { .. }
                            | SnapshotError::TrailingBytes
                            | SnapshotError::InvalidShape { .. }
                            | SnapshotError::BadChecksum { .. })
                    ),
                    _ => matches!(got, Err(SnapshotError::BadChecksum { .. })),
                };
                assert!(ok, "byte {byte} bit {bit}: {got:?}");
            }
        }
    }

    #[test]
    fn version_two_flags_must_name_extras_and_nothing_else() {
        for flags in [0u16, 4, 0x8000, 7, u16::MAX] {
            let mut buf = encoded_with(true, true);
            // Keep bits 0 and 1 as they are so the layout still fits; flags 0 and the
            // version-1 layout need the version-1 bytes.
            if flags & 3 == 0 {
                buf = Buf::from_slice(&encoded_2d()).unwrap();
                buf[4] = 2;
            }
            let flags = if flags & 3 == 0 { flags } else { flags | 3 };
            buf[6..8].copy_from_slice(&flags.to_le_bytes());
            reseal(&mut buf);
            assert_eq!(
                decode_all(&buf),
                Err(SnapshotError::InvalidShape { field: "flags" }),
                "flags {flags:#x}"
            );
        }
        // In version 1 the extras' bits mean nothing and are an error.
        for flags in [FLAG_OBSERVATION_BOX, FLAG_VISITS] {
            let mut buf = encoded_2d();
            buf[6..8].copy_from_slice(&flags.to_le_bytes());
            reseal(&mut buf);
            assert_eq!(
                decode_all(&buf),
                Err(SnapshotError::InvalidShape { field: "flags" })
            );
        }
    }

    #[test]
    fn bad_observation_box_bounds_are_rejected() {
        for (index, at, x) in [
            (0usize, BOX_AT, f64::NAN),
            (0, BOX_AT + 8, f64::INFINITY),
            (1, BOX_AT + 16, f64::NEG_INFINITY),
            (1, BOX_AT + 16, 0.08), // low above high
            (0, BOX_AT + 8, -1.3),  // high below low
        ] {
            let mut buf = encoded_with(true, true);
            buf[at..at + 8].copy_from_slice(&x.to_le_bytes());
            reseal(&mut buf);
            assert_eq!(
                decode_all(&buf),
                Err(SnapshotError::InvalidObservationBox { index }),
                "{at} = {x}"
            );
        }
        // An empty range is a range.
        let mut buf = encoded_with(true, false);
        buf[BOX_AT + 8..BOX_AT + 16].copy_from_slice(&(-1.2f64).to_le_bytes());
        reseal(&mut buf);
        assert!(decode_all(&buf).is_ok());
    }

    #[test]
    fn visit_bits_past_the_last_weight_are_rejected() {
        for byte in [0b1_0000u8, 0x80, 0xFF] {
            let mut buf = encoded_with(true, true);
            buf[VISITS_AT_BOTH] = byte;
            reseal(&mut buf);
            assert_eq!(
                decode_all(&buf),
                Err(SnapshotError::InvalidShape { field: "visits" })
            );
        }
        // The checks before it come first.
        let mut buf = encoded_with(true, true);
        buf[VISITS_AT_BOTH] = 0xFF;
        buf[WEIGHTS_AT_BOTH..WEIGHTS_AT_BOTH + 8].copy_from_slice(&f64::NAN.to_le_bytes());
        reseal(&mut buf);
        assert_eq!(
            decode_all(&buf),
            Err(SnapshotError::NonFiniteWeight { index: 0 })
        );
    }

    #[test]
    fn decode_visits_checks_the_output_length_and_leaves_it_on_error() {
        let buf = encoded_with(false, true);
        for len in [0usize, 2] {
            let mut out = [9u8; 2];
            assert_eq!(
                decode_visits(&buf, &mut out[..len]),
                Err(SnapshotError::ShapeMismatch {
                    expected: 1,
                    actual: len
                })
            );
            assert_eq!(out, [9, 9]);
        }
    }

    #[test]
    fn encode_with_rejects_bad_extras_before_writing() {
        let meta = meta_2d();
        let mut buf = [0x55u8; LEN_BOTH];
        let one = ObservationBox::new(&[0.0], &[1.0]).unwrap();
        let bad_box = Extras {
            observation_box: Some(&one),
            visits: None,
        };
        assert_eq!(
            encode_with(&meta, &WEIGHTS_2D, bad_box, &mut buf),
            Err(SnapshotError::InvalidShape {
                field: "observation_box"
            })
        );
        for visits in [&[][..], &[0, 0][..], &[0b1_0000][..]] {
            let e = Extras {
                observation_box: None,
                visits: Some(visits),
            };
            assert_eq!(
                encode_with(&meta, &WEIGHTS_2D, e, &mut buf),
                Err(SnapshotError::InvalidShape { field: "visits" })
            );
        }
        assert_eq!(
            encode_with(
                &meta,
                &WEIGHTS_2D,
                extras(&box_2d(), true, true),
                &mut buf[..LEN_BOTH - 1]
            ),
            Err(SnapshotError::BufferTooSmall {
                needed: LEN_BOTH,
                actual: LEN_BOTH - 1
            })
        );
        assert!(buf.iter().all(|&b| b == 0x55));
    }

    #[test]
    fn version_two_arbitrary_bytes_never_panic() {
        let mut next = byte_soup(0x2545_F491_4F6C_DD1D);
        let clean = encoded_with(true, true);
        for _ in 0..2000 {
            let mut buf = clean.clone();
            let len = usize::from(next()) % (LEN_BOTH + 1);
            for _ in 0..usize::from(next() % 4) {
                let at = usize::from(next()) % LEN_BOTH;
                buf[at] = next();
            }
            let _ = decode_all(&buf[..len]);
        }
    }
}
