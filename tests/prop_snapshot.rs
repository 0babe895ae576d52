//! Property tests of the snapshot format: encode → decode is the identity on random shapes
//! and weights (bit for bit, −0.0 and subnormals included), re-encoding gives the same
//! bytes, and any single flipped bit is an error.

use proptest::prelude::*;
use td_transfer::qfunction::{MAX_INPUTS, QMeta, TileLayout};
use td_transfer::snapshot::{decode_meta, decode_weights, encode, encoded_len};

/// Finite floats of every kind: signed zeros, subnormals, normals of every exponent.
fn finite() -> impl Strategy<Value = f64> {
    proptest::num::f64::NORMAL | proptest::num::f64::SUBNORMAL | proptest::num::f64::ZERO
}

/// Valid tile widths: finite and > 0.
fn width() -> impl Strategy<Value = f64> {
    prop_oneof![
        0.001f64..100.0,
        proptest::num::f64::POSITIVE | proptest::num::f64::NORMAL,
        proptest::num::f64::POSITIVE | proptest::num::f64::SUBNORMAL,
    ]
    .prop_filter("finite and > 0", |w| w.is_finite() && *w > 0.0)
}

#[derive(Debug, Clone)]
struct Snapshot {
    meta: QMeta,
    weights: Vec<f64>,
}

fn snapshot() -> impl Strategy<Value = Snapshot> {
    (
        1u32..=16,
        prop_oneof![1u32..=64, any::<u32>().prop_map(|t| t.max(1))],
        prop_oneof![Just(TileLayout::Joint), Just(TileLayout::PerVariable)],
        1u32..=10,
        1usize..=MAX_INPUTS,
        // Entries past num_inputs are not part of the format: anything, even NaN.
        proptest::collection::vec(width(), MAX_INPUTS),
        proptest::collection::vec(any::<f64>(), MAX_INPUTS),
    )
        .prop_flat_map(|(actions, tilings, layout, bits, inputs, used, unused)| {
            let mut tile_widths = [0.0; MAX_INPUTS];
            tile_widths[..inputs].copy_from_slice(&used[..inputs]);
            tile_widths[inputs..].copy_from_slice(&unused[inputs..]);
            let meta = QMeta {
                num_actions: actions,
                num_tilings: tilings,
                layout,
                hash_bits: bits,
                num_inputs: inputs as u32,
                tile_widths,
            };
            proptest::collection::vec(finite(), 1usize << bits)
                .prop_map(move |weights| Snapshot { meta, weights })
        })
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn encode_then_decode_is_the_identity(s in snapshot()) {
        let len = encoded_len(&s.meta);
        let inputs = s.meta.num_inputs as usize;
        prop_assert_eq!(len, 36 + 8 * inputs + 8 * s.weights.len());
        let mut buf = vec![0u8; len];
        prop_assert_eq!(encode(&s.meta, &s.weights, &mut buf), Ok(len));
        // The decoded shape: unused tile widths are not stored and come back as 0.
        let mut want = s.meta;
        want.tile_widths[inputs..].fill(0.0);
        let meta = decode_meta(&buf).unwrap();
        prop_assert_eq!(bits(&meta.tile_widths), bits(&want.tile_widths));
        prop_assert_eq!(meta, want);
        let mut out = vec![f64::NAN; s.weights.len()];
        prop_assert_eq!(decode_weights(&buf, &mut out), Ok(want));
        prop_assert_eq!(bits(&out), bits(&s.weights));
        // And back to the same bytes.
        let mut again = vec![0u8; len];
        prop_assert_eq!(encode(&meta, &out, &mut again), Ok(len));
        prop_assert_eq!(again, buf);
    }

    /// CRC-32 detects every single-bit error; a flip in a length field is caught before
    /// the checksum, as a wrong length or shape. Either way: an error, never a snapshot.
    #[test]
    fn any_flipped_bit_is_an_error(s in snapshot(), at in any::<proptest::sample::Index>(), bit in 0u8..8) {
        let mut buf = vec![0u8; encoded_len(&s.meta)];
        encode(&s.meta, &s.weights, &mut buf).unwrap();
        let i = at.index(buf.len());
        buf[i] ^= 1 << bit;
        prop_assert!(decode_meta(&buf).is_err(), "flip at byte {i} bit {bit} accepted");
        let mut out = vec![0.0; s.weights.len()];
        prop_assert!(decode_weights(&buf, &mut out).is_err());
        prop_assert!(out.iter().all(|&w| w == 0.0), "out written on error");
    }
}
