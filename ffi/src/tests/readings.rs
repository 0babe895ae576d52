//! Value-Addition's readings through C (issue 15): a source trained through C with its
//! visits and observation box saved as a version-2 snapshot gives the Rust run's numbers
//! under a non-default reading, and bad names, NULLs and sources without the data a
//! recognition needs give typed statuses.

use super::same_numbers::{c_episode, mc3d_target, ok, stepper_episode, va_mean_transfer};
use super::*;
use std::ffi::CString;
use td_transfer_lab::mountain_car::experiment::{Settings, run_agent, source_table, train_source};
use tdt_core::reading::{BestStart, Reading, Recognition, Ties};
use tdt_core::snapshot;
use tdt_core::transfer::{Criterion, TransferMethod};

const WIDTHS: [f64; 2] = [TDT_MC_POSITION_TILE_WIDTH, TDT_MC_VELOCITY_TILE_WIDTH];

fn c(s: &str) -> CString {
    CString::new(s).expect("no NUL")
}

/// The snapshot bytes of `agent` with Mountain Car 2D's tile coder.
fn save(agent: *const tdt_agent) -> Vec<u8> {
    let mut len = 0;
    // Safety: live handle, valid arrays and out-parameter.
    ok(unsafe {
        tdt_agent_snapshot_len(agent, TDT_LAYOUT_JOINT, 14, WIDTHS.as_ptr(), 2, &mut len)
    });
    let mut bytes = vec![0u8; len];
    let mut written = 0;
    // Safety: as above.
    ok(unsafe {
        tdt_agent_save(
            agent,
            TDT_LAYOUT_JOINT,
            14,
            WIDTHS.as_ptr(),
            2,
            bytes.as_mut_ptr(),
            bytes.len(),
            &mut written,
        )
    });
    assert_eq!(written, len);
    bytes
}

fn source(bytes: &[u8]) -> *mut tdt_source {
    let mut source = ptr::null_mut();
    // Safety: valid array and out-parameter.
    ok(unsafe { tdt_source_from_bytes(bytes.as_ptr(), bytes.len(), &mut source) });
    source
}

/// Sets the reading by names and returns the status.
fn set_reading(t: *mut tdt_transfer, start: &str, recognition: &str, ties: &str) -> tdt_status {
    let (s, r, ti) = (c(start), c(recognition), c(ties));
    // Safety: a live handle and NUL-terminated strings.
    unsafe { tdt_transfer_set_reading(t, s.as_ptr(), r.as_ptr(), ti.as_ptr()) }
}

fn can_recognize(source: *const tdt_source, recognition: &str) -> (tdt_status, bool) {
    let name = c(recognition);
    let mut out = false;
    // Safety: a live handle, a NUL-terminated string, a valid out-parameter.
    let s = unsafe { tdt_source_can_recognize(source, name.as_ptr(), &mut out) };
    (s, out)
}

/// An MC2D source agent trained through C, recording its visits, with MC2D's box.
fn trained_source_agent(episodes: usize, seed: u64, run_episode: bool) -> *mut tdt_agent {
    let env = mountain_car(2);
    let agent = agent(3, 20, seed);
    let (mut low, mut high) = ([0.0; 2], [0.0; 2]);
    // Safety: live handle, valid arrays.
    ok(unsafe { tdt_mountain_car_observation_box(env, low.as_mut_ptr(), high.as_mut_ptr(), 2) });
    // Safety: live handle, valid arrays.
    ok(unsafe { tdt_agent_set_observation_box(agent, low.as_ptr(), high.as_ptr(), 2) });
    // Safety: live handle.
    ok(unsafe { tdt_agent_record_visits(agent, true) });
    for _ in 0..episodes {
        // Safety: live handles.
        unsafe {
            if run_episode {
                stepper_episode(env, agent, ptr::null_mut());
            } else {
                c_episode(env, agent, ptr::null_mut());
            }
        }
    }
    // Safety: freed once.
    unsafe { tdt_mountain_car_free(env) };
    agent
}

#[test]
fn a_non_default_reading_through_c_is_the_rust_run_bit_for_bit() {
    let (source_episodes, target_episodes) = (20, 6);
    let (source_seed, target_seed) = (7, 8);
    let reading = Reading {
        start: BestStart::Zero,
        recognition: Recognition::Visited,
        ties: Ties::Random,
    };
    let mut settings = Settings::paper(source_episodes, target_episodes);
    settings.reading = reading;
    let (rust_source, _) = train_source(&settings.source, source_seed).expect("source");
    let rust_table = source_table(&rust_source).expect("source table");
    let method = TransferMethod::ValueAddition(Criterion::MeanQ);
    let (rust_steps, rust_usage) =
        run_agent(method, &rust_table, &settings, target_seed).expect("target");
    let rust_unrecognized = rust_usage.decisions - rust_usage.chosen.iter().sum::<u64>();
    let (_, paper_usage) = run_agent(
        method,
        &rust_table,
        &Settings::paper(source_episodes, target_episodes),
        target_seed,
    )
    .expect("target");
    assert_ne!(
        rust_usage.chosen, paper_usage.chosen,
        "the reading makes a difference here"
    );

    // The source trained through C, step by step and through the episode runner: both
    // record the visits the Rust training recorded and save them with the box.
    let by_steps = trained_source_agent(source_episodes, source_seed, false);
    let by_runner = trained_source_agent(source_episodes, source_seed, true);
    let bytes = save(by_steps);
    assert_eq!(bytes, save(by_runner));
    let info = snapshot::decode_info(&bytes).expect("valid");
    assert_eq!(
        (info.version, info.has_observation_box, info.has_visits),
        (2, true, true)
    );
    let mut visits = vec![0u8; snapshot::visits_len(&info.meta)];
    assert_eq!(snapshot::decode_visits(&bytes, &mut visits), Ok(true));
    assert_eq!(
        Some(&visits[..]),
        rust_source.visits().map(|v| v.as_bytes()),
        "C recorded other visits than the Rust training"
    );
    let mut count = 0;
    // Safety: live handle, valid out-parameter.
    ok(unsafe { tdt_agent_visited_weights(by_steps, &mut count) });
    assert_eq!(Some(count), rust_source.visits().map(|v| v.count()));
    assert_eq!(
        snapshot::decode_observation_box(&bytes),
        Ok(rust_source.observation_box().copied())
    );

    let src = source(&bytes);
    for r in ["none", "in-source-bounds", "visited"] {
        assert_eq!(can_recognize(src, r), (tdt_status::Ok, true), "{r}");
    }
    let (t, stepped_t) = (va_mean_transfer(src), va_mean_transfer(src));
    // Safety: freed once; the transfers hold their own copies.
    unsafe { tdt_source_free(src) };
    for t in [t, stepped_t] {
        ok(set_reading(t, "zero", "visited", "random"));
    }

    let env3 = mountain_car(3);
    let (target, stepped) = (mc3d_target(target_seed), mc3d_target(target_seed));
    // Safety: live handles.
    let steps: Vec<u32> = (0..target_episodes)
        .map(|_| unsafe { c_episode(env3, target, t) })
        .collect();
    assert_eq!(steps, rust_steps);
    // Safety: live handles.
    let steps: Vec<u32> = (0..target_episodes)
        .map(|_| unsafe { stepper_episode(env3, stepped, stepped_t) })
        .collect();
    assert_eq!(steps, rust_steps);
    for t in [t, stepped_t] {
        let (mut decisions, mut unrecognized) = (0, 0);
        // Safety: live handle, valid out-parameters.
        ok(unsafe { tdt_transfer_usage_decisions(t, &mut decisions) });
        // Safety: as above.
        ok(unsafe { tdt_transfer_usage_unrecognized(t, &mut unrecognized) });
        assert_eq!(decisions, rust_usage.decisions);
        assert_eq!(unrecognized, rust_unrecognized);
        for i in 0..7 {
            let mut chosen = 0;
            // Safety: as above.
            ok(unsafe { tdt_transfer_usage_chosen(t, i, &mut chosen) });
            assert_eq!(chosen, rust_usage.chosen[i]);
        }
    }
    // Safety: handles from the constructors, freed once.
    unsafe {
        tdt_transfer_free(t);
        tdt_transfer_free(stepped_t);
        tdt_agent_free(by_steps);
        tdt_agent_free(by_runner);
        tdt_agent_free(target);
        tdt_agent_free(stepped);
        tdt_mountain_car_free(env3);
    }
}

#[test]
fn bad_reading_names_and_nulls_give_statuses_and_change_nothing() {
    // A version-1 source: no box, no visits.
    let plain = agent(3, 12, 1);
    let bytes = save(plain);
    assert_eq!(snapshot::decode_info(&bytes).map(|i| i.version), Ok(1));
    let src = source(&bytes);
    assert_eq!(can_recognize(src, "none"), (tdt_status::Ok, true));
    assert_eq!(
        can_recognize(src, "in-source-bounds"),
        (tdt_status::Ok, false)
    );
    assert_eq!(can_recognize(src, "visited"), (tdt_status::Ok, false));
    let (s, _) = can_recognize(src, "seen");
    assert_eq!(s, tdt_status::InvalidParameter);
    assert!(
        last_error().contains("none, in-source-bounds, visited"),
        "{}",
        last_error()
    );
    let mut out = true;
    // Safety: NULL arguments are checked.
    unsafe {
        let name = c("none");
        assert_eq!(
            tdt_source_can_recognize(ptr::null(), name.as_ptr(), &mut out),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_source_can_recognize(src, ptr::null(), &mut out),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_source_can_recognize(src, name.as_ptr(), ptr::null_mut()),
            tdt_status::NullPointer
        );
    }
    assert!(out, "not written on error");

    let t = va_mean_transfer(src);
    for (start, recognition, ties, listed) in [
        ("0", "none", "first", "zero, negative-infinity"),
        ("zero", "seen", "first", "none, in-source-bounds, visited"),
        ("zero", "none", "last", "first, random"),
        ("", "none", "first", "zero, negative-infinity"),
        ("Zero", "none", "first", "zero, negative-infinity"),
    ] {
        assert_eq!(
            set_reading(t, start, recognition, ties),
            tdt_status::InvalidParameter
        );
        let e = last_error();
        assert!(e.contains(listed), "{e}");
    }
    for recognition in ["visited", "in-source-bounds"] {
        assert_eq!(
            set_reading(t, "zero", recognition, "first"),
            tdt_status::RecognitionUnavailable
        );
        assert!(last_error().contains(recognition), "{}", last_error());
    }
    // Safety: reading the handle the test owns.
    assert_eq!(unsafe { &*t }.transfer_reading(), Reading::PAPER);
    let bad_utf8 = [0xFFu8 as core::ffi::c_char, 0];
    let (zero, none, first) = (c("zero"), c("none"), c("first"));
    // Safety: NULL arguments are checked; the strings are NUL-terminated.
    unsafe {
        assert_eq!(
            tdt_transfer_set_reading(t, bad_utf8.as_ptr(), none.as_ptr(), first.as_ptr()),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_transfer_set_reading(
                ptr::null_mut(),
                first.as_ptr(),
                none.as_ptr(),
                first.as_ptr()
            ),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_transfer_set_reading(t, ptr::null(), none.as_ptr(), first.as_ptr()),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_transfer_set_reading(t, zero.as_ptr(), ptr::null(), first.as_ptr()),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_transfer_set_reading(t, zero.as_ptr(), none.as_ptr(), ptr::null()),
            tdt_status::NullPointer
        );
    }
    // Safety: reading the handle the test owns.
    assert_eq!(unsafe { &*t }.transfer_reading(), Reading::PAPER);
    ok(set_reading(t, "zero", "none", "random"));
    // Safety: reading the handle the test owns.
    let reading = unsafe { &*t }.transfer_reading();
    assert_eq!(
        reading,
        Reading {
            start: BestStart::Zero,
            recognition: Recognition::None,
            ties: Ties::Random
        }
    );
    // Safety: handles from the constructors, freed once.
    unsafe {
        tdt_transfer_free(t);
        tdt_source_free(src);
        tdt_agent_free(plain);
    }
}

#[test]
fn visits_and_observation_box_setters_check_their_input() {
    let a = agent(3, 12, 1);
    let mut n = 7;
    // Safety: live handle, valid out-parameter.
    ok(unsafe { tdt_agent_visited_weights(a, &mut n) });
    assert_eq!(n, 0);
    // Safety: NULLs are checked.
    unsafe {
        assert_eq!(
            tdt_agent_record_visits(ptr::null_mut(), true),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_agent_visited_weights(a, ptr::null_mut()),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_agent_set_observation_box(a, ptr::null(), [1.0].as_ptr(), 1),
            tdt_status::NullPointer
        );
    }
    for (low, high, want) in [
        (vec![], vec![], tdt_status::InvalidParameter),
        (vec![1.0, 0.0], vec![0.0, 1.0], tdt_status::InvalidParameter),
        (vec![f64::NAN, 0.0], vec![0.0, 1.0], tdt_status::NonFinite),
        (vec![0.0; 33], vec![1.0; 33], tdt_status::InvalidParameter),
    ] {
        // Safety: arrays valid for their lengths (dangling for 0).
        let s = unsafe { tdt_agent_set_observation_box(a, low.as_ptr(), high.as_ptr(), low.len()) };
        assert_eq!(s, want, "{low:?}");
    }
    // Nothing was set: the snapshot is version 1.
    assert_eq!(snapshot::decode_info(&save(a)).map(|i| i.version), Ok(1));

    // A box of the wrong length for the tile coder is refused when saving.
    // Safety: valid arrays.
    ok(unsafe { tdt_agent_set_observation_box(a, [0.0].as_ptr(), [1.0].as_ptr(), 1) });
    let mut len = 0;
    // Safety: live handle, valid arrays and out-parameter.
    let s =
        unsafe { tdt_agent_snapshot_len(a, TDT_LAYOUT_JOINT, 14, WIDTHS.as_ptr(), 2, &mut len) };
    assert_eq!(s, tdt_status::InvalidParameter);
    assert!(last_error().contains("observation box"), "{}", last_error());

    // Recording only: a version-2 snapshot with visits and no box; a file round trip
    // keeps them (the file reader knows version 2's length).
    let b = agent(3, 12, 2);
    // Safety: live handle.
    ok(unsafe { tdt_agent_record_visits(b, true) });
    let env = mountain_car(2);
    // Safety: live handles.
    unsafe { stepper_episode(env, b, ptr::null_mut()) };
    // Safety: live handle, valid out-parameter.
    ok(unsafe { tdt_agent_visited_weights(b, &mut n) });
    assert!(n > 0);
    // Recording off: the map is kept but no longer grows.
    // Safety: live handle.
    ok(unsafe { tdt_agent_record_visits(b, false) });
    // Safety: live handles.
    unsafe { stepper_episode(env, b, ptr::null_mut()) };
    let mut after = 0;
    // Safety: live handle, valid out-parameter.
    ok(unsafe { tdt_agent_visited_weights(b, &mut after) });
    assert_eq!(after, n);
    let bytes = save(b);
    let info = snapshot::decode_info(&bytes).expect("valid");
    assert_eq!(
        (info.version, info.has_observation_box, info.has_visits),
        (2, false, true)
    );
    let dir = std::env::temp_dir().join(format!("tdt-ffi-readings-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("visits.tdtq");
    let c_path = c(path.to_str().expect("utf-8"));
    // Safety: live handle, NUL-terminated path.
    ok(unsafe {
        tdt_agent_save_file(b, TDT_LAYOUT_JOINT, 14, WIDTHS.as_ptr(), 2, c_path.as_ptr())
    });
    assert_eq!(std::fs::read(&path).expect("saved"), bytes);
    let mut src = ptr::null_mut();
    // Safety: NUL-terminated path, valid out-parameter.
    ok(unsafe { tdt_source_from_file(c_path.as_ptr(), &mut src) });
    assert_eq!(can_recognize(src, "visited"), (tdt_status::Ok, true));
    assert_eq!(
        can_recognize(src, "in-source-bounds"),
        (tdt_status::Ok, false)
    );
    // A truncated version-2 file is refused by its declared length.
    std::fs::write(&path, &bytes[..bytes.len() - 1]).expect("write");
    let mut other = ptr::null_mut();
    // Safety: as above.
    let s = unsafe { tdt_source_from_file(c_path.as_ptr(), &mut other) };
    assert_eq!(s, tdt_status::SnapshotTruncated);
    assert!(other.is_null());
    // An agent loads a version-2 snapshot's weights.
    let reloaded = agent(3, 12, 3);
    // Safety: live handle, valid array.
    ok(unsafe { tdt_agent_load(reloaded, bytes.as_ptr(), bytes.len()) });
    assert_eq!(
        super::same_numbers::weights(reloaded),
        super::same_numbers::weights(b)
    );
    // The 3D task declares no box.
    let env3 = mountain_car(3);
    let (mut low, mut high) = ([0.0; 4], [0.0; 4]);
    // Safety: live handle, valid arrays.
    let s =
        unsafe { tdt_mountain_car_observation_box(env3, low.as_mut_ptr(), high.as_mut_ptr(), 4) };
    assert_eq!(s, tdt_status::InvalidParameter);
    // Safety: live handle, valid arrays of the wrong length.
    let s =
        unsafe { tdt_mountain_car_observation_box(env, low.as_mut_ptr(), high.as_mut_ptr(), 4) };
    assert_eq!(s, tdt_status::LengthMismatch);
    assert_eq!(low, [0.0; 4], "nothing written on error");
    let _ = std::fs::remove_dir_all(&dir);
    // Safety: handles from the constructors, freed once.
    unsafe {
        tdt_source_free(src);
        tdt_agent_free(a);
        tdt_agent_free(b);
        tdt_agent_free(reloaded);
        tdt_mountain_car_free(env);
        tdt_mountain_car_free(env3);
    }
}
