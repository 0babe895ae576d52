//! Helpers shared by the fuzz targets: a reader that turns the fuzzer's bytes into the
//! values the targets need, biased towards the inputs that break numeric code (NaN,
//! infinities, signed zeros, subnormals, values at and just past the 2^53 limit of tile
//! coding, lengths one off from the right one).

/// Floats that are worth trying more often than raw bit patterns find them.
pub const SPECIAL_FLOATS: [f64; 24] = [
    f64::NAN,
    -f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    f64::MAX,
    f64::MIN,
    f64::MIN_POSITIVE,
    5e-324,
    -5e-324,
    9_007_199_254_740_992.0,
    -9_007_199_254_740_992.0,
    9_007_199_254_740_991.0,
    1e300,
    -1e300,
    1.0,
    -1.0,
    0.5,
    -0.5,
    1e-300,
    4_294_967_296.0,
    1e16,
    -2.5,
];

/// Reads values from the fuzzer's bytes in order; once the bytes run out every read gives
/// zero (so a target's loop ends by checking [`Input::is_empty`]).
#[derive(Debug, Clone)]
pub struct Input<'a> {
    data: &'a [u8],
}

impl<'a> Input<'a> {
    /// A reader over `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Self { data }
    }

    /// Whether every byte has been read.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The bytes not read yet.
    pub fn rest(&self) -> &'a [u8] {
        self.data
    }

    /// The next `n` bytes (fewer if fewer are left).
    pub fn bytes(&mut self, n: usize) -> &'a [u8] {
        let (head, tail) = self.data.split_at(n.min(self.data.len()));
        self.data = tail;
        head
    }

    /// The next byte, 0 when none is left.
    pub fn u8(&mut self) -> u8 {
        self.bytes(1).first().copied().unwrap_or(0)
    }

    /// A bool from one byte.
    pub fn bool(&mut self) -> bool {
        self.u8() & 1 == 1
    }

    /// A little-endian `u16` (missing bytes read as zero).
    pub fn u16(&mut self) -> u16 {
        let mut b = [0u8; 2];
        let src = self.bytes(2);
        b[..src.len()].copy_from_slice(src);
        u16::from_le_bytes(b)
    }

    /// A little-endian `u32` (missing bytes read as zero).
    pub fn u32(&mut self) -> u32 {
        let mut b = [0u8; 4];
        let src = self.bytes(4);
        b[..src.len()].copy_from_slice(src);
        u32::from_le_bytes(b)
    }

    /// A little-endian `u64` (missing bytes read as zero).
    pub fn u64(&mut self) -> u64 {
        let mut b = [0u8; 8];
        let src = self.bytes(8);
        b[..src.len()].copy_from_slice(src);
        u64::from_le_bytes(b)
    }

    /// A value below `n` (0 for `n == 0`), from one byte when `n ≤ 256`.
    pub fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else if n <= 256 {
            usize::from(self.u8()) % n
        } else {
            (self.u64() % n as u64) as usize
        }
    }

    /// A count: mostly small (`0..=small_max`), sometimes an edge of `usize`.
    pub fn count(&mut self, small_max: usize) -> usize {
        match self.u8() {
            0..=239 => self.below(small_max.saturating_add(1)),
            240..=243 => usize::MAX,
            244..=247 => usize::MAX / 2 + 1,
            248..=251 => u32::MAX as usize,
            _ => self.u64() as usize,
        }
    }

    /// A `u32` parameter: mostly small (`0..=small_max`), sometimes an edge value.
    pub fn param_u32(&mut self, small_max: u32) -> u32 {
        match self.u8() {
            0..=239 => self.below(small_max as usize + 1) as u32,
            240..=243 => u32::MAX,
            244..=247 => 1 << 31,
            248..=251 => 1 << 16,
            _ => self.u32(),
        }
    }

    /// A float: one of [`SPECIAL_FLOATS`], a small "normal" value or raw bits.
    pub fn f64(&mut self) -> f64 {
        let tag = self.u8();
        match tag {
            0..=95 => SPECIAL_FLOATS[usize::from(tag) % SPECIAL_FLOATS.len()],
            96..=191 => f64::from(self.u16() as i16) / 64.0,
            _ => f64::from_bits(self.u64()),
        }
    }

    /// A finite float (non-finite draws become 0).
    pub fn finite_f64(&mut self) -> f64 {
        let x = self.f64();
        if x.is_finite() { x } else { 0.0 }
    }

    /// `n` floats into `out[..n]` (n at most `out.len()`), returned as a slice.
    pub fn floats<'b>(&mut self, out: &'b mut [f64], n: usize) -> &'b mut [f64] {
        let n = n.min(out.len());
        for x in &mut out[..n] {
            *x = self.f64();
        }
        &mut out[..n]
    }

    /// A length near `right`: usually exactly it, sometimes one off, sometimes anything
    /// up to `max`.
    pub fn length_near(&mut self, right: usize, max: usize) -> usize {
        match self.u8() {
            0..=199 => right,
            200..=215 => right.saturating_add(1),
            216..=231 => right.saturating_sub(1),
            232..=239 => 0,
            _ => self.below(max.saturating_add(1)),
        }
    }
}
