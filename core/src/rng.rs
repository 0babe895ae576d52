//! The project's one specified pseudo-random number generator.
//!
//! [`Xoshiro256PlusPlus`] (Blackman & Vigna, 2018) seeded from a `u64` through
//! SplitMix64 (Steele, Lea & Flood, 2014). Both algorithms are fully specified here, so a
//! seed means the same stream on every target, through the C ABI and in wasm.
//!
//! The two derived draws the learners use, [`uniform_f64`] and [`uniform_below`], are
//! specified too: they consume a documented number of `next_u64` outputs.

use core::convert::Infallible;
use rand_core::{Rng, SeedableRng, TryRng};

/// xoshiro256++ 1.0: 256 bits of state, period 2^256 − 1, 64-bit outputs.
///
/// # References
/// D. Blackman and S. Vigna, "Scrambled linear pseudorandom number generators",
/// ACM Trans. Math. Softw. 47(4), 2021.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Xoshiro256PlusPlus {
    s: [u64; 4],
}

impl Xoshiro256PlusPlus {
    /// Builds the generator from a full 256-bit state.
    ///
    /// An all-zero state would only ever yield zeros, so it is replaced by the state that
    /// [`Xoshiro256PlusPlus::seed_from_u64`]`(0)` gives.
    pub fn from_state(s: [u64; 4]) -> Self {
        if s == [0; 4] {
            Self::seed_from_u64(0)
        } else {
            Self { s }
        }
    }

    /// The current 256-bit state (for snapshots).
    pub fn state(&self) -> [u64; 4] {
        self.s
    }

    #[inline]
    fn next(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }
}

/// One step of SplitMix64: advances `state` by the golden-ratio increment and returns its
/// mixed value.
#[inline]
pub fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of stream `stream` of a trial seeded `trial_seed`:
/// `splitmix64(trial_seed XOR splitmix64(stream))`, each [`splitmix64`] applied to a copy of
/// its argument as state. Every experiment derives its runs' seeds this way (in Mountain
/// Car stream 0 is the source and stream `k + 1` the `k`-th agent; in Keepaway stream 1 is
/// every target run and `100 + 10·K + T` the `K v T` source), so that a trial's runs never
/// share a stream and a seed means the same runs natively, through C and in wasm.
pub fn derive_seed(trial_seed: u64, stream: u64) -> u64 {
    let mut s = stream;
    let mut t = trial_seed ^ splitmix64(&mut s);
    splitmix64(&mut t)
}

impl SeedableRng for Xoshiro256PlusPlus {
    type Seed = [u8; 32];

    /// The seed is the state as four little-endian `u64` words.
    fn from_seed(seed: [u8; 32]) -> Self {
        let mut s = [0u64; 4];
        for (word, chunk) in s.iter_mut().zip(seed.chunks_exact(8)) {
            let mut bytes = [0u8; 8];
            bytes.copy_from_slice(chunk);
            *word = u64::from_le_bytes(bytes);
        }
        Self::from_state(s)
    }

    /// The state is four successive SplitMix64 outputs started from `seed` (the seeding
    /// the xoshiro authors recommend), not `rand_core`'s default PCG expansion.
    fn seed_from_u64(seed: u64) -> Self {
        let mut sm = seed;
        let s = [
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
        ];
        // SplitMix64 is a bijection of its counter, so four successive outputs are never all zero.
        Self { s }
    }
}

impl TryRng for Xoshiro256PlusPlus {
    type Error = Infallible;

    /// The upper 32 bits of the next 64-bit output.
    #[inline]
    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        Ok((self.next() >> 32) as u32)
    }

    #[inline]
    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        Ok(self.next())
    }

    /// Little-endian bytes of successive 64-bit outputs; a partial last word uses its low bytes.
    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        rand_core::utils::fill_bytes_via_next_word(dst, || self.try_next_u64())
    }
}

/// A uniform draw from `[0, 1)`: the top 53 bits of one `next_u64`, times 2^-53.
#[inline]
pub fn uniform_f64<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A uniform draw from `0..n`, exactly unbiased (Lemire's multiply-and-reject on 64-bit
/// outputs). Consumes one `next_u64`, and more only on the rare rejection
/// (probability below n / 2^64).
///
/// Returns 0 when `n` is 0 or 1 without consuming anything.
#[inline]
pub fn uniform_below<R: Rng + ?Sized>(rng: &mut R, n: u64) -> u64 {
    if n <= 1 {
        return 0;
    }
    let threshold = n.wrapping_neg() % n;
    loop {
        let m = u128::from(rng.next_u64()) * u128::from(n);
        if (m as u64) >= threshold {
            return (m >> 64) as u64;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_seeds_differ_by_stream_and_trial() {
        let mut s: [u64; 6] = core::array::from_fn(|k| derive_seed(1, k as u64));
        s.sort_unstable();
        assert!(s.windows(2).all(|w| w[0] != w[1]));
        assert_ne!(derive_seed(1, 0), derive_seed(2, 0));
        // The value the wasm tests pin.
        assert_eq!(derive_seed(1, 0), 0x08b4_fda8_c892_b50e);
    }

    #[test]
    fn matches_reference_outputs() {
        // Reference outputs of the authors' xoshiro256plusplus.c for the state {1, 2, 3, 4}.
        let mut rng = Xoshiro256PlusPlus::from_state([1, 2, 3, 4]);
        let expected: [u64; 10] = [
            41943041,
            58720359,
            3588806011781223,
            3591011842654386,
            9228616714210784205,
            9973669472204895162,
            14011001112246962877,
            12406186145184390807,
            15849039046786891736,
            10450023813501588000,
        ];
        for e in expected {
            assert_eq!(rng.next_u64(), e);
        }
    }

    #[test]
    fn splitmix_reference_outputs() {
        // Reference outputs of splitmix64.c started from 1234567.
        let mut s = 1234567u64;
        let expected: [u64; 5] = [
            6457827717110365317,
            3203168211198807973,
            9817491932198370423,
            4593380528125082431,
            16408922859458223821,
        ];
        for e in expected {
            assert_eq!(splitmix64(&mut s), e);
        }
    }

    #[test]
    fn seed_from_u64_is_splitmix_expansion() {
        // Outputs of the same C reference after seeding its state with four SplitMix64
        // outputs started from 42.
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(42);
        assert_eq!(rng.next_u64(), 15021278609987233951);
        assert_eq!(rng.next_u64(), 5881210131331364753);
        assert_eq!(rng.next_u64(), 18149643915985481100);
    }

    #[test]
    fn uniform_below_stays_in_range_and_hits_every_value() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let mut seen = [0u32; 5];
        for _ in 0..5000 {
            let k = uniform_below(&mut rng, 5) as usize;
            seen[k] += 1;
        }
        assert!(seen.iter().all(|&c| c > 850 && c < 1150), "{seen:?}");
    }

    #[test]
    fn uniform_f64_is_in_unit_interval() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(1);
        for _ in 0..1000 {
            let u = uniform_f64(&mut rng);
            assert!((0.0..1.0).contains(&u));
        }
    }
}
