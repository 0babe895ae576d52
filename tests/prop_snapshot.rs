//! Property tests of the snapshot format: encode → decode is the identity on random shapes
//! and weights (bit for bit, −0.0 and subnormals included), with or without an observation
//! box and a visit bitmap (format version 2), re-encoding gives the same bytes, and any
//! single flipped bit is an error.

use proptest::prelude::*;
use td_transfer::qfunction::{MAX_INPUTS, QMeta, TileLayout};
use td_transfer::recognition::ObservationBox;
use td_transfer::snapshot::{
    Extras, decode_info, decode_meta, decode_observation_box, decode_visits, decode_weights,
    encode, encode_with, encoded_len, encoded_len_with, visits_len,
};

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

    /// Version 2: a box and a bitmap of random contents survive the round trip, the
    /// snapshot re-encodes to the same bytes, and any flipped bit is an error.
    #[test]
    fn extras_round_trip_and_flips_are_errors(
        s in snapshot(),
        with_box in any::<bool>(),
        with_visits in any::<bool>(),
        lows in proptest::collection::vec(-1e6f64..1e6, MAX_INPUTS),
        spans in proptest::collection::vec(0f64..1e6, MAX_INPUTS),
        seed in any::<u64>(),
        at in any::<proptest::sample::Index>(),
        bit in 0u8..8,
    ) {
        let n = s.meta.num_inputs as usize;
        let highs: Vec<f64> = lows.iter().zip(&spans).map(|(l, d)| l + d).collect();
        let b = ObservationBox::new(&lows[..n], &highs[..n]).unwrap();
        let w = s.weights.len();
        let mut v: Vec<u8> = (0..visits_len(&s.meta))
            .map(|i| (seed.rotate_left(i as u32 % 64) ^ i as u64) as u8)
            .collect();
        if w % 8 != 0 {
            v[w / 8] &= (1u8 << (w % 8)) - 1;
        }
        let extras = Extras {
            observation_box: with_box.then_some(&b),
            visits: with_visits.then_some(&v[..]),
        };
        let len = encoded_len_with(&s.meta, extras);
        let mut buf = vec![0u8; len];
        prop_assert_eq!(encode_with(&s.meta, &s.weights, extras, &mut buf), Ok(len));
        let info = decode_info(&buf).unwrap();
        prop_assert_eq!(info.version, if with_box || with_visits { 2 } else { 1 });
        prop_assert_eq!((info.has_observation_box, info.has_visits), (with_box, with_visits));
        let mut out = vec![0.0; w];
        let meta = decode_weights(&buf, &mut out).unwrap();
        prop_assert_eq!(bits(&out), bits(&s.weights));
        let back_box = decode_observation_box(&buf).unwrap();
        prop_assert_eq!(back_box, with_box.then_some(b));
        let mut back_v = vec![0u8; v.len()];
        prop_assert_eq!(decode_visits(&buf, &mut back_v), Ok(with_visits));
        if with_visits {
            prop_assert_eq!(&back_v, &v);
        }
        let again_extras = Extras {
            observation_box: back_box.as_ref(),
            visits: with_visits.then_some(&back_v[..]),
        };
        let mut again = vec![0u8; len];
        prop_assert_eq!(encode_with(&meta, &out, again_extras, &mut again), Ok(len));
        prop_assert_eq!(&again, &buf);

        let i = at.index(len);
        buf[i] ^= 1 << bit;
        prop_assert!(decode_info(&buf).is_err(), "flip at byte {i} bit {bit} accepted");
    }
}
