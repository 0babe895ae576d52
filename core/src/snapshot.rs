//! Frozen Q-functions as bytes: a documented, versioned, little-endian format.
//!
//! A snapshot holds everything needed to evaluate a trained linear Q-function again: the
//! shape of its tile coder ([`QMeta`]) and its weights. [`encode`] writes one into a
//! caller's buffer of [`encoded_len`] bytes; [`decode_meta`] and [`decode_weights`] read
//! one back after validating every byte of it. Nothing here allocates, and no input, however
//! corrupt, makes these functions panic.
//!
//! # Format, version 1
//!
//! Every integer is unsigned little-endian and every float an IEEE-754 binary64 stored as
//! the little-endian bytes of its bit pattern (`f64::to_le_bytes`), so a snapshot means the
//! same thing on every target. With `n = num_inputs` and `w = weight_count = 2^hash_bits`:
//!
//! | offset        | size  | field          | meaning |
//! |---------------|-------|----------------|---------|
//! | 0             | 4     | magic          | the bytes `b"TDTQ"` |
//! | 4             | 2     | version        | u16, [`FORMAT_VERSION`] = 1 |
//! | 6             | 2     | flags          | u16, must be 0 in version 1 (reserved for options) |
//! | 8             | 4     | num_actions    | u32, `1..=`[`MAX_ACTIONS`](crate::sarsa::MAX_ACTIONS) |
//! | 12            | 4     | num_tilings    | u32, at least 1 |
//! | 16            | 1     | layout         | u8, a [`TileLayout`]: 0 joint, 1 per variable |
//! | 17            | 1     | hash_bits      | u8, `1..=32`, and `2^hash_bits` must fit `usize` |
//! | 18            | 2     | reserved       | must be zero |
//! | 20            | 4     | num_inputs     | u32, `1..=`[`MAX_INPUTS`] |
//! | 24            | 8 n   | tile_widths    | `n` × f64, each finite and > 0 |
//! | 24 + 8n       | 8     | weight_count   | u64, must equal `2^hash_bits` |
//! | 32 + 8n       | 8 w   | weights        | `w` × f64, each finite, in table order |
//! | 32 + 8n + 8w  | 4     | crc32          | u32, CRC-32 of bytes `0 .. 32 + 8n + 8w` |
//!
//! The total length is exactly `36 + 8n + 8w` bytes ([`encoded_len`]); a longer buffer is
//! an error ([`SnapshotError::TrailingBytes`]), not a snapshot followed by something else.
//! The checksum is the CRC-32 of IEEE 802.3 and zlib ([`crc32`]: reflected polynomial
//! `0xEDB88320`, initial value and final XOR `0xFFFFFFFF`).
//!
//! # Validation order
//!
//! A decoder reads the fields that locate the checksum first, then the checksum, then
//! the meaning of everything else, so that a damaged byte is reported as damage
//! ([`SnapshotError::BadChecksum`]) wherever that is possible:
//!
//! 1. magic ([`SnapshotError::BadMagic`]), version ([`SnapshotError::UnsupportedVersion`]),
//!    `num_inputs` range and `weight_count` size ([`SnapshotError::InvalidShape`]);
//!    a buffer too short for the field being read, or for the whole snapshot once its
//!    length is known, is [`SnapshotError::Truncated`];
//! 2. the exact length ([`SnapshotError::Truncated`], [`SnapshotError::TrailingBytes`]);
//! 3. the checksum ([`SnapshotError::BadChecksum`]);
//! 4. flags, layout, reserved bytes and the ranges of the other shape fields
//!    ([`SnapshotError::InvalidShape`]), the tile widths
//!    ([`SnapshotError::InvalidTileWidth`]), `weight_count == 2^hash_bits`
//!    ([`SnapshotError::WeightCountMismatch`]) and every weight
//!    ([`SnapshotError::NonFiniteWeight`]).
//!
//! A future version may change anything after the version field; a version-1 decoder
//! rejects it rather than guess.

use core::fmt;

use crate::error::Error;
use crate::qfunction::{MAX_INPUTS, QMeta, TileLayout};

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

/// The format version this module writes and the only one it reads.
pub const FORMAT_VERSION: u16 = 1;

/// Bytes from the magic to the end of `num_inputs`.
const FIXED_HEADER_LEN: usize = 24;
/// Bytes of the `weight_count` field.
const COUNT_LEN: usize = 8;
/// Bytes of the trailing checksum.
const CRC_LEN: usize = 4;
/// Bytes of one f64.
const F64_LEN: usize = 8;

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
    /// A weight slice or output buffer does not hold exactly the snapshot's weight count.
    ShapeMismatch {
        /// Weights the snapshot has (`2^hash_bits`).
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
                "unsupported snapshot version {v} (this build reads version {FORMAT_VERSION})"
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

/// The exact length in bytes of the snapshot of a Q-function with shape `meta`:
/// `36 + 8 · num_inputs + 8 · 2^hash_bits`.
///
/// For a `meta` that fails [`QMeta::validate`] the result is only an upper bound and
/// saturates at `usize::MAX`; it never panics.
pub fn encoded_len(meta: &QMeta) -> usize {
    let widths = usize::try_from(meta.num_inputs)
        .unwrap_or(usize::MAX)
        .saturating_mul(F64_LEN);
    let weights = meta
        .checked_num_weights()
        .map_or(usize::MAX, |w| w.saturating_mul(F64_LEN));
    (FIXED_HEADER_LEN + COUNT_LEN + CRC_LEN)
        .saturating_add(widths)
        .saturating_add(weights)
}

/// Writes the snapshot of `weights` with shape `meta` into the start of `out` and returns
/// the number of bytes written, [`encoded_len`]`(meta)`. Bytes of `out` past that are left
/// alone.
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
    let len = encoded_len(meta);
    let actual = out.len();
    let Some(out) = out.get_mut(..len) else {
        return Err(SnapshotError::BufferTooSmall {
            needed: len,
            actual,
        });
    };

    let mut w = Writer::new(out);
    w.put(MAGIC);
    w.put(FORMAT_VERSION.to_le_bytes());
    w.put(0u16.to_le_bytes());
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
    w.put((expected as u64).to_le_bytes());
    for weight in weights {
        w.put(weight.to_le_bytes());
    }
    let crc = !w.crc;
    w.put(crc.to_le_bytes());
    if w.overrun || !w.rest.is_empty() {
        // Unreachable: `out` is exactly `encoded_len(meta)` bytes long.
        return Err(SnapshotError::BufferTooSmall {
            needed: len,
            actual,
        });
    }
    Ok(len)
}

/// Reads and validates the whole snapshot in `bytes` and returns its shape.
///
/// Every byte is checked, the weights included, so a snapshot that passes also passes
/// [`decode_weights`] with an output buffer of `meta.num_weights()` weights.
///
/// # Errors
/// In the order of the [module docs](self#validation-order):
/// [`SnapshotError::Truncated`], [`SnapshotError::BadMagic`],
/// [`SnapshotError::UnsupportedVersion`], [`SnapshotError::InvalidShape`] (`num_inputs`,
/// an impossible `weight_count`), [`SnapshotError::TrailingBytes`],
/// [`SnapshotError::BadChecksum`], then [`SnapshotError::InvalidShape`] (`flags`,
/// `layout`, `reserved`, and the fields of [`QMeta::validate`]),
/// [`SnapshotError::InvalidTileWidth`], [`SnapshotError::WeightCountMismatch`] and
/// [`SnapshotError::NonFiniteWeight`].
pub fn decode_meta(bytes: &[u8]) -> Result<QMeta, SnapshotError> {
    let raw = parse(bytes)?;
    raw.validate()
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
    let meta = raw.validate()?;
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
    Ok(meta)
}

/// A snapshot's fields as stored, before their meaning is checked.
struct Raw<'a> {
    flags: u16,
    num_actions: u32,
    num_tilings: u32,
    layout: u8,
    hash_bits: u8,
    reserved: [u8; 2],
    num_inputs: u32,
    widths: &'a [u8],
    weight_count: u64,
    weights: &'a [u8],
}

/// Steps 1 to 3 of the validation order: the structure, the length and the checksum.
fn parse(bytes: &[u8]) -> Result<Raw<'_>, SnapshotError> {
    let mut r = Reader::new(bytes);
    if r.array::<4>()? != MAGIC {
        return Err(SnapshotError::BadMagic);
    }
    let version = u16::from_le_bytes(r.array()?);
    if version != FORMAT_VERSION {
        return Err(SnapshotError::UnsupportedVersion(version));
    }
    let flags = u16::from_le_bytes(r.array()?);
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
    let weight_count = u64::from_le_bytes(r.array()?);
    let weights_len = usize::try_from(weight_count)
        .ok()
        .and_then(|c| c.checked_mul(F64_LEN));
    let Some((weights_len, total)) = weights_len.and_then(|w| {
        r.pos
            .checked_add(w)
            .and_then(|t| t.checked_add(CRC_LEN))
            .map(|t| (w, t))
    }) else {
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
    let body_len = r.pos;
    let stored = u32::from_le_bytes(r.array()?);
    let computed = crc32(bytes.get(..body_len).unwrap_or_default());
    if stored != computed {
        return Err(SnapshotError::BadChecksum { stored, computed });
    }
    Ok(Raw {
        flags,
        num_actions,
        num_tilings,
        layout,
        hash_bits,
        reserved,
        num_inputs,
        widths,
        weight_count,
        weights,
    })
}

impl Raw<'_> {
    /// Step 4 of the validation order: what the checksummed fields mean.
    fn validate(&self) -> Result<QMeta, SnapshotError> {
        if self.flags != 0 {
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
        let expected = meta.num_weights() as u64;
        if self.weight_count != expected {
            return Err(SnapshotError::WeightCountMismatch {
                expected,
                actual: self.weight_count,
            });
        }
        let (weights, _) = self.weights.as_chunks::<F64_LEN>();
        match weights
            .iter()
            .position(|w| !f64::from_le_bytes(*w).is_finite())
        {
            Some(index) => Err(SnapshotError::NonFiniteWeight { index }),
            None => Ok(meta),
        }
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
        for v in [0u16, 2, 0x0100, u16::MAX] {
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

    #[test]
    fn arbitrary_bytes_never_panic() {
        // A cheap deterministic byte soup, plus every valid header with random tails.
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state as u8
        };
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
}
