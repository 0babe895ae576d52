//! The weight/snapshot loader: `snapshot::decode_meta` / `decode_info` /
//! `decode_weights` / `decode_observation_box` / `decode_visits` on arbitrary bytes (format
//! versions 1 and 2), the lab's `load_q` and `load_q_with` on the same bytes written to a
//! file, and an encode → decode round trip of a Q-function (with or without an
//! observation box and a visit bitmap) built from the bytes.
//!
//! Invariants:
//! - nothing panics; every failure is a `SnapshotError` (or an I/O error from the file);
//! - the decoders agree, and `load_q` / `load_q_with` agree with them;
//! - a snapshot that decodes is canonical: encoding its meta, weights and extras again
//!   gives the input byte for byte, and its length is `encoded_len_with(meta, extras)`;
//! - a valid Q-function encodes, decodes to the same meta, the same weight bits and the
//!   same extras, and any one changed byte of its encoding is rejected.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;
use td_transfer::qfunction::{MAX_INPUTS, QMeta, TileLayout};
use td_transfer::recognition::ObservationBox;
use td_transfer::snapshot::{
    Extras, SnapshotError, check_meta, decode_info, decode_meta, decode_observation_box,
    decode_visits, decode_weights, encode_with, encoded_len_with, visits_len,
};
use td_transfer_fuzz::Input;
use td_transfer_lab::snapshot_file::{SnapshotFileError, load_q, load_q_with};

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

    // The extras' decoders: the same verdict, and what decode_info says is there.
    let info = decode_info(bytes);
    assert_eq!(
        info.map(|i| i.meta),
        meta,
        "decode_info and decode_meta disagree"
    );
    let observation_box = decode_observation_box(bytes);
    let mut visits = vec![0x5Au8; meta.as_ref().map_or(0, visits_len)];
    let has_visits = decode_visits(bytes, &mut visits);
    match &info {
        Ok(i) => {
            assert_eq!(
                observation_box.as_ref().map(Option::is_some),
                Ok(i.has_observation_box)
            );
            assert_eq!(has_visits, Ok(i.has_visits));
        }
        Err(e) => {
            assert_eq!(observation_box.as_ref().err(), Some(e));
            assert_eq!(has_visits.as_ref().err(), Some(e));
            assert!(
                visits.iter().all(|&b| b == 0x5A),
                "visits written on failure"
            );
        }
    }

    if let (Ok(meta), Ok(info), Ok(observation_box)) = (meta, info, observation_box) {
        assert_eq!(meta.validate(), Ok(()));
        let extras = Extras {
            observation_box: observation_box.as_ref(),
            visits: info.has_visits.then_some(&visits[..]),
        };
        assert_eq!(encoded_len_with(&meta, extras), bytes.len());
        assert!(weights.iter().all(|w| w.is_finite()));
        let mut again = vec![0u8; bytes.len()];
        assert_eq!(
            encode_with(&meta, &weights, extras, &mut again),
            Ok(bytes.len())
        );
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
    match (load_q_with(path), decode_info(bytes)) {
        (Ok(loaded), Ok(info)) => {
            assert_eq!(loaded.meta, info.meta);
            assert_eq!(loaded.observation_box.is_some(), info.has_observation_box);
            assert_eq!(loaded.visits.is_some(), info.has_visits);
            if let Some(v) = &loaded.visits {
                assert_eq!(v, &visits);
            }
        }
        (Err(SnapshotFileError::Snapshot(e)), Err(m)) => assert_eq!(e, m),
        (r, m) => panic!("load_q_with gave {r:?}, decode_info gave {m:?}"),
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
    // Optional extras: a box of (usually) one range per input, a bitmap of (usually) the
    // right length; both may be invalid.
    let observation_box = if input.bool() {
        let k = if input.u8() < 240 {
            num_inputs
        } else {
            1 + input.below(MAX_INPUTS)
        };
        let low: Vec<f64> = (0..k).map(|_| input.f64()).collect();
        let high: Vec<f64> = low.iter().map(|l| l + input.f64().abs().min(1e6)).collect();
        ObservationBox::new(&low, &high).ok()
    } else {
        None
    };
    let visits: Option<Vec<u8>> = input.bool().then(|| {
        let want = meta.checked_num_weights().map_or(0, |w| w.div_ceil(8));
        let k = if want <= 1 << 9 {
            input.length_near(want, want + 1)
        } else {
            input.below(8)
        };
        let mut v: Vec<u8> = input.bytes(k).to_vec();
        v.resize(k, 0);
        // Mostly keep the bits past the last weight clear, as a real map does.
        if input.u8() < 200
            && let Some(w) = meta.checked_num_weights()
            && w % 8 != 0
            && let Some(last) = v.get_mut(w / 8)
        {
            *last &= (1u8 << (w % 8)) - 1;
        }
        v
    });
    let extras = Extras {
        observation_box: observation_box.as_ref(),
        visits: visits.as_deref(),
    };
    let len = encoded_len_with(&meta, extras);
    let buf_len = if len <= (1 << 16) {
        input.length_near(len, len + 16)
    } else {
        input.below(64)
    };
    let mut buf = vec![0xA5u8; buf_len];
    let result = encode_with(&meta, &weights, extras, &mut buf);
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
            assert_eq!(decode_observation_box(bytes), Ok(observation_box));
            let mut v = vec![0u8; visits.as_ref().map_or(0, Vec::len)];
            assert_eq!(decode_visits(bytes, &mut v), Ok(visits.is_some()));
            if let Some(visits) = &visits {
                assert_eq!(&v, visits);
            }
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
            // Otherwise the weights, the extras or the buffer were at fault.
        }
    }
}

fuzz_target!(|data: &[u8]| {
    check_raw(data);
    check_round_trip(&mut Input::new(data));
});
