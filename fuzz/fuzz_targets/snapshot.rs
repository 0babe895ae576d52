//! The weight/snapshot loader: `snapshot::decode_meta` / `decode_weights` on arbitrary
//! bytes, the lab's `load_q` on the same bytes written to a file, and an
//! encode → decode round trip of a Q-function built from the bytes.
//!
//! Invariants:
//! - nothing panics; every failure is a `SnapshotError` (or an I/O error from the file);
//! - `decode_meta` and `decode_weights` agree, and `load_q` agrees with both;
//! - a snapshot that decodes is canonical: encoding its meta and weights again gives the
//!   input byte for byte, and its length is `encoded_len(meta)`;
//! - a valid Q-function encodes, decodes to the same meta and the same weight bits, and
//!   any one changed byte of its encoding is rejected.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;
use td_transfer::qfunction::{MAX_INPUTS, QMeta, TileLayout};
use td_transfer::snapshot::{
    SnapshotError, check_meta, decode_meta, decode_weights, encode, encoded_len,
};
use td_transfer_fuzz::Input;
use td_transfer_lab::snapshot_file::{SnapshotFileError, load_q};

/// One file per fuzzing process, rewritten for every input (tmpfs when there is one).
fn scratch_file() -> &'static PathBuf {
    static PATH: OnceLock<PathBuf> = OnceLock::new();
    PATH.get_or_init(|| {
        let dir = if std::path::Path::new("/dev/shm").is_dir() {
            PathBuf::from("/dev/shm")
        } else {
            std::env::temp_dir()
        };
        dir.join(format!("tdt-fuzz-snapshot-{}.tdtq", std::process::id()))
    })
}

fn check_raw(bytes: &[u8]) {
    let meta = decode_meta(bytes);
    // Display must not panic either.
    if let Err(e) = &meta {
        let _ = e.to_string();
    }
    // decode_weights with a buffer of the right length agrees with decode_meta; a buffer
    // of the wrong length is a ShapeMismatch and is left untouched.
    let right = meta.as_ref().map_or(0, QMeta::num_weights);
    let mut weights = vec![f64::from_bits(0x7FF8_DEAD_BEEF_0001); right];
    let decoded = decode_weights(bytes, &mut weights);
    assert_eq!(decoded, meta, "decode_weights and decode_meta disagree");

    let mut wrong = vec![1.5; right + 1];
    match (decode_weights(bytes, &mut wrong), &meta) {
        (Err(SnapshotError::ShapeMismatch { expected, actual }), Ok(_)) => {
            assert_eq!((expected, actual), (right, right + 1));
            assert!(wrong.iter().all(|w| *w == 1.5), "written on failure");
        }
        (Err(e), Err(m)) => assert_eq!(e, *m),
        (r, m) => panic!("wrong-length decode gave {r:?} for {m:?}"),
    }

    if let Ok(meta) = meta {
        assert_eq!(meta.validate(), Ok(()));
        assert_eq!(encoded_len(&meta), bytes.len());
        assert!(weights.iter().all(|w| w.is_finite()));
        let mut again = vec![0u8; bytes.len()];
        assert_eq!(encode(&meta, &weights, &mut again), Ok(bytes.len()));
        assert_eq!(again, bytes, "a decoded snapshot re-encodes differently");
    }

    // The lab's file loader: the same answer as the in-memory decoder.
    let path = scratch_file();
    std::fs::write(path, bytes).expect("scratch file");
    match (load_q(path), decode_weights(bytes, &mut weights)) {
        (Ok((m, w)), Ok(meta)) => {
            assert_eq!(m, meta);
            assert_eq!(w.len(), weights.len());
            assert!(
                w.iter()
                    .zip(&weights)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
        }
        (Err(SnapshotFileError::Snapshot(e)), Err(m)) => assert_eq!(e, m),
        (r, m) => panic!("load_q gave {r:?}, decode gave {m:?}"),
    }
}

fn check_round_trip(input: &mut Input<'_>) {
    let mut tile_widths = [0.0; MAX_INPUTS];
    let num_inputs = 1 + input.below(MAX_INPUTS);
    for w in &mut tile_widths[..num_inputs] {
        *w = input.f64();
    }
    let layout = if input.bool() {
        TileLayout::PerVariable
    } else {
        TileLayout::Joint
    };
    let meta = QMeta {
        num_actions: input.param_u32(17),
        num_tilings: input.param_u32(64),
        layout,
        hash_bits: input.param_u32(12),
        num_inputs: if input.u8() < 240 {
            num_inputs as u32
        } else {
            input.u32()
        },
        tile_widths,
    };
    // At most 2^12 weights are built; larger valid shapes are only validated.
    let n = match meta.checked_num_weights() {
        Some(n) if n <= 1 << 12 => input.length_near(n, n + 2),
        _ => input.below(8),
    };
    let weights: Vec<f64> = (0..n).map(|_| input.f64()).collect();
    let len = encoded_len(&meta);
    let buf_len = if len <= (1 << 16) {
        input.length_near(len, len + 16)
    } else {
        input.below(64)
    };
    let mut buf = vec![0xA5u8; buf_len];
    let result = encode(&meta, &weights, &mut buf);
    let valid = check_meta(&meta);
    match result {
        Ok(written) => {
            assert_eq!(valid, Ok(()));
            assert_eq!(written, len);
            assert!(buf[len..].iter().all(|&b| b == 0xA5), "wrote past the end");
            let bytes = &buf[..len];
            let mut back = vec![0.0; weights.len()];
            let decoded = decode_weights(bytes, &mut back).expect("own encoding decodes");
            assert_eq!(decoded.num_actions, meta.num_actions);
            assert_eq!(decoded.num_tilings, meta.num_tilings);
            assert_eq!(decoded.layout, meta.layout);
            assert_eq!(decoded.hash_bits, meta.hash_bits);
            assert_eq!(decoded.num_inputs, meta.num_inputs);
            assert_eq!(decoded.used_tile_widths().len(), num_inputs);
            for (a, b) in decoded
                .used_tile_widths()
                .iter()
                .zip(meta.used_tile_widths())
            {
                assert_eq!(a.to_bits(), b.to_bits());
            }
            assert!(
                back.iter()
                    .zip(&weights)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
            // One changed byte anywhere is always detected (CRC-32 catches every error
            // burst up to 32 bits; a changed length field changes the expected length).
            let at = input.below(len);
            let flip = input.u8() | 1;
            let mut damaged = bytes.to_vec();
            damaged[at] ^= flip;
            assert!(
                decode_meta(&damaged).is_err(),
                "a damaged byte at {at} went undetected"
            );
            // Any strict prefix is truncated, never accepted.
            let cut = input.below(len);
            assert!(decode_meta(&bytes[..cut]).is_err());
        }
        Err(e) => {
            assert!(buf.iter().all(|&b| b == 0xA5), "written on failure: {e:?}");
            if let Err(v) = valid {
                assert_eq!(e, v, "encode and validate disagree");
            }
        }
    }
}

fuzz_target!(|data: &[u8]| {
    check_raw(data);
    check_round_trip(&mut Input::new(data));
});
