//! What a C caller can get wrong: each mistake gives its status, writes no out-parameter
//! and changes no handle.

use super::*;
use crate::boundary::guard;

const SENTINEL: u32 = 0xDEAD_BEEF;

fn features(agent_actions: usize) -> Vec<u32> {
    (0..agent_actions as u32 * 14).collect()
}

#[test]
fn free_of_null_does_nothing() {
    // Safety: NULL is documented as allowed.
    unsafe {
        tdt_agent_free(ptr::null_mut());
        tdt_source_free(ptr::null_mut());
        tdt_transfer_free(ptr::null_mut());
        tdt_mountain_car_free(ptr::null_mut());
    }
}

#[test]
fn null_handles_and_out_parameters_give_null_pointer() {
    let f = features(3);
    let mut action = SENTINEL;
    let mut x = 0.0;
    let mut n = 7usize;
    let mut u = 9u64;
    // Safety: (every call below) NULL where a pointer is required is the mistake under
    // test; every other pointer is valid.
    unsafe {
        assert_eq!(
            tdt_agent_start_episode(
                ptr::null_mut(),
                f.as_ptr(),
                f.len(),
                ptr::null(),
                0,
                &mut action
            ),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_agent_step(
                ptr::null_mut(),
                -1.0,
                1,
                f.as_ptr(),
                f.len(),
                ptr::null(),
                0,
                &mut action
            ),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_agent_end_episode(ptr::null_mut(), 0.0),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_agent_abort_episode(ptr::null_mut()),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_agent_epsilon(ptr::null(), &mut x),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_agent_episodes(ptr::null(), &mut u),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_agent_num_weights(ptr::null(), &mut n),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_agent_new(ptr::null(), &mut ptr::null_mut()),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_sarsa_config_init(3, 14, ptr::null_mut()),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_agent_load(ptr::null_mut(), [0u8].as_ptr(), 1),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_agent_load_file(ptr::null_mut(), c"x".as_ptr()),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_source_from_bytes(ptr::null(), 10, &mut ptr::null_mut()),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_source_from_file(ptr::null(), &mut ptr::null_mut()),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_transfer_new(
                2,
                0,
                ptr::null(),
                4,
                ptr::null(),
                0,
                0,
                &mut ptr::null_mut()
            ),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_transfer_usage_decisions(ptr::null(), &mut u),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_mountain_car_new(2, 10, ptr::null_mut()),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_mountain_car_steps(ptr::null(), &mut action),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_tile_index(20, [1i64].as_ptr(), 1, ptr::null_mut()),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_tiles_hashed(
                20,
                14,
                ptr::null(),
                2,
                ptr::null(),
                0,
                [0u32; 14].as_mut_ptr(),
                14
            ),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_last_error_message(ptr::null_mut(), 10, ptr::null_mut()),
            tdt_status::NullPointer
        );
    }
    assert_eq!(
        (action, x, n, u),
        (SENTINEL, 0.0, 7, 9),
        "out-parameters untouched"
    );

    let a = agent(3, 10, 1);
    // Safety: a live agent; the NULL out-parameters are the mistake under test.
    unsafe {
        assert_eq!(
            tdt_agent_start_episode(a, f.as_ptr(), f.len(), ptr::null(), 0, ptr::null_mut()),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_agent_start_episode(a, ptr::null(), f.len(), ptr::null(), 0, &mut action),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_agent_epsilon(a, ptr::null_mut()),
            tdt_status::NullPointer
        );
        tdt_agent_free(a);
    }
    assert!(last_error().contains("NULL"), "{}", last_error());
}

#[test]
fn a_failed_create_writes_nothing_and_the_null_handle_is_rejected_later() {
    let mut config = core::mem::MaybeUninit::uninit();
    assert_eq!(
        // Safety: a valid out-parameter.
        unsafe { tdt_sarsa_config_init(3, 14, config.as_mut_ptr()) },
        tdt_status::Ok
    );
    // Safety: written by the successful call.
    let good = unsafe { config.assume_init() };
    let bad_configs = [
        tdt_sarsa_config {
            num_actions: 0,
            ..good
        },
        tdt_sarsa_config {
            num_actions: 17,
            ..good
        },
        tdt_sarsa_config {
            tiles_per_action: 0,
            ..good
        },
        tdt_sarsa_config {
            alpha: f64::NAN,
            ..good
        },
        tdt_sarsa_config {
            lambda: 1.5,
            ..good
        },
        tdt_sarsa_config {
            epsilon: -0.1,
            ..good
        },
        tdt_sarsa_config {
            min_trace: 0.0,
            ..good
        },
        tdt_sarsa_config {
            table_bits: 0,
            ..good
        },
        tdt_sarsa_config {
            table_bits: 33,
            ..good
        },
    ];
    for c in bad_configs {
        let mut out: *mut tdt_agent = ptr::null_mut();
        assert_eq!(
            // Safety: valid pointers.
            unsafe { tdt_agent_new(&c, &mut out) },
            tdt_status::InvalidParameter
        );
        assert!(out.is_null(), "no handle on failure");
        let mut action = SENTINEL;
        let f = features(3);
        // Safety: the NULL handle left by the failed create.
        let s = unsafe {
            tdt_agent_start_episode(out, f.as_ptr(), f.len(), ptr::null(), 0, &mut action)
        };
        assert_eq!(s, tdt_status::NullPointer);
    }
    let mut env = ptr::null_mut();
    assert_eq!(
        // Safety: a valid out-parameter.
        unsafe { tdt_mountain_car_new(4, 10, &mut env) },
        tdt_status::InvalidParameter
    );
    assert_eq!(
        // Safety: as above.
        unsafe { tdt_mountain_car_new(2, 0, &mut env) },
        tdt_status::InvalidParameter
    );
    assert!(env.is_null());
}

#[test]
fn wrong_lengths_nan_and_unknown_actions_are_typed_and_change_nothing() {
    let a = agent(3, 10, 5);
    let f = features(3);
    let mut action = SENTINEL;
    // Safety: (every call below) a live agent and valid arrays of the stated lengths.
    unsafe {
        assert_eq!(
            tdt_agent_start_episode(a, f.as_ptr(), f.len() - 1, ptr::null(), 0, &mut action),
            tdt_status::LengthMismatch
        );
        let too_big: Vec<u32> = vec![1 << 10; f.len()];
        assert_eq!(
            tdt_agent_start_episode(
                a,
                too_big.as_ptr(),
                too_big.len(),
                ptr::null(),
                0,
                &mut action
            ),
            tdt_status::InvalidParameter
        );
        let nan_offsets = [0.0, f64::NAN, 0.0];
        assert_eq!(
            tdt_agent_start_episode(a, f.as_ptr(), f.len(), nan_offsets.as_ptr(), 3, &mut action),
            tdt_status::NonFinite
        );
        assert_eq!(
            tdt_agent_start_episode(a, f.as_ptr(), f.len(), nan_offsets.as_ptr(), 2, &mut action),
            tdt_status::LengthMismatch
        );
        assert_eq!(action, SENTINEL);
        assert_eq!(
            tdt_agent_step(a, -1.0, 1, f.as_ptr(), f.len(), ptr::null(), 0, &mut action),
            tdt_status::EpisodeState
        );
        assert_eq!(tdt_agent_end_episode(a, -1.0), tdt_status::EpisodeState);
        assert_eq!(
            tdt_agent_start_episode(a, f.as_ptr(), f.len(), ptr::null(), 0, &mut action),
            tdt_status::Ok
        );
        assert!(action < 3);
        let before = action;
        assert_eq!(
            tdt_agent_step(
                a,
                f64::NAN,
                1,
                f.as_ptr(),
                f.len(),
                ptr::null(),
                0,
                &mut action
            ),
            tdt_status::NonFinite
        );
        assert_eq!(
            tdt_agent_step(a, -1.0, 0, f.as_ptr(), f.len(), ptr::null(), 0, &mut action),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_agent_end_episode(a, f64::INFINITY),
            tdt_status::NonFinite
        );
        assert_eq!(action, before);
        let mut q = [9.0; 3];
        assert_eq!(
            tdt_agent_q_values(a, f.as_ptr(), f.len(), ptr::null(), 0, q.as_mut_ptr(), 2),
            tdt_status::LengthMismatch
        );
        assert_eq!(tdt_agent_end_episode(a, -1.0), tdt_status::Ok);
        tdt_agent_free(a);
    }

    let env = mountain_car(2);
    let mut state = [7.0; 2];
    let mut t = tdt_mc_transition {
        reward: 3.0,
        terminated: true,
        truncated: true,
    };
    // Safety: (every call below) a live environment and valid arrays.
    unsafe {
        assert_eq!(
            tdt_mountain_car_step(env, 3, state.as_mut_ptr(), 2, &mut t),
            tdt_status::UnknownAction
        );
        assert_eq!(
            tdt_mountain_car_step(env, u32::MAX, state.as_mut_ptr(), 2, &mut t),
            tdt_status::UnknownAction
        );
        // A wrong length with a buffer that really has it: passing `state` (2 values)
        // with length 4 would break the documented contract (`out_state` valid for
        // `state_len` writes), and Miri reports the slice formed from it as undefined
        // behaviour.
        let mut long = [7.0; 4];
        assert_eq!(
            tdt_mountain_car_step(env, 1, long.as_mut_ptr(), 4, &mut t),
            tdt_status::LengthMismatch
        );
        assert_eq!((long, t.reward), ([7.0; 4], 3.0), "outputs untouched");
        assert_eq!(state, [7.0; 2]);
        let nan = [f64::NAN, 0.0];
        assert_eq!(
            tdt_mountain_car_reset_to(env, nan.as_ptr(), 2),
            tdt_status::NonFinite
        );
        let far = [5.0, 0.0];
        assert_eq!(
            tdt_mountain_car_reset_to(env, far.as_ptr(), 2),
            tdt_status::InvalidParameter
        );
        let mut scaled = [0.0; 2];
        assert_eq!(
            tdt_mountain_car_tile_inputs(env, nan.as_ptr(), 2, scaled.as_mut_ptr(), 2),
            tdt_status::NonFinite
        );
        assert_eq!(
            tdt_mountain_car_state(env, state.as_mut_ptr(), 2),
            tdt_status::Ok
        );
        assert_eq!(state, [-0.5, 0.0], "the failed calls changed nothing");
        tdt_mountain_car_free(env);
    }

    let mut out = [SENTINEL; 14];
    let inf = [f64::INFINITY, 0.0];
    let huge = [1e300, 0.0];
    // Safety: valid arrays.
    unsafe {
        assert_eq!(
            tdt_tiles_hashed(
                20,
                14,
                inf.as_ptr(),
                2,
                ptr::null(),
                0,
                out.as_mut_ptr(),
                14
            ),
            tdt_status::NonFinite
        );
        assert_eq!(
            tdt_tiles_hashed(
                20,
                14,
                huge.as_ptr(),
                2,
                ptr::null(),
                0,
                out.as_mut_ptr(),
                14
            ),
            tdt_status::CoordinateOutOfRange
        );
        assert_eq!(
            tdt_tiles_hashed(
                0,
                14,
                huge.as_ptr(),
                2,
                ptr::null(),
                0,
                out.as_mut_ptr(),
                14
            ),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_tiles_hashed(
                20,
                14,
                [0.0, 0.0].as_ptr(),
                2,
                ptr::null(),
                0,
                out.as_mut_ptr(),
                13
            ),
            tdt_status::LengthMismatch
        );
    }
    assert_eq!(out, [SENTINEL; 14]);
}

/// A saved snapshot of a small agent.
fn snapshot_of(a: *const tdt_agent) -> Vec<u8> {
    let widths = [0.5, 0.25];
    let mut len = 0;
    // Safety: a live agent, valid arrays and out-parameters.
    unsafe {
        assert_eq!(
            tdt_agent_snapshot_len(a, TDT_LAYOUT_JOINT, 14, widths.as_ptr(), 2, &mut len),
            tdt_status::Ok
        );
        let mut buf = vec![0u8; len];
        let mut written = 0;
        assert_eq!(
            tdt_agent_save(
                a,
                TDT_LAYOUT_JOINT,
                14,
                widths.as_ptr(),
                2,
                buf.as_mut_ptr(),
                len - 1,
                &mut written
            ),
            tdt_status::BufferTooSmall
        );
        assert_eq!(written, 0);
        assert_eq!(
            tdt_agent_save(
                a,
                7,
                14,
                widths.as_ptr(),
                2,
                buf.as_mut_ptr(),
                len,
                &mut written
            ),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_agent_save(
                a,
                TDT_LAYOUT_JOINT,
                13,
                widths.as_ptr(),
                2,
                buf.as_mut_ptr(),
                len,
                &mut written
            ),
            tdt_status::InvalidParameter,
            "13 tilings are not the agent's 14 tiles per action"
        );
        assert_eq!(
            tdt_agent_save(
                a,
                TDT_LAYOUT_JOINT,
                14,
                widths.as_ptr(),
                2,
                buf.as_mut_ptr(),
                len,
                &mut written
            ),
            tdt_status::Ok
        );
        assert_eq!(written, len);
        buf
    }
}

/// Trains `a` for one short episode so its weights are not all zero.
fn touch(a: *mut tdt_agent) {
    let f = features(3);
    let mut action = 0;
    // Safety: a live agent, valid arrays.
    unsafe {
        assert_eq!(
            tdt_agent_start_episode(a, f.as_ptr(), f.len(), ptr::null(), 0, &mut action),
            tdt_status::Ok
        );
        assert_eq!(tdt_agent_end_episode(a, -5.0), tdt_status::Ok);
    }
}

fn weight_bits(a: *const tdt_agent) -> Vec<u64> {
    let mut n = 0;
    // Safety: a live agent, valid arrays.
    unsafe {
        assert_eq!(tdt_agent_num_weights(a, &mut n), tdt_status::Ok);
        let mut w = vec![0.0; n];
        assert_eq!(tdt_agent_weights(a, w.as_mut_ptr(), n), tdt_status::Ok);
        w.iter().map(|x| x.to_bits()).collect()
    }
}

#[test]
fn truncated_and_corrupt_snapshots_are_typed_and_a_failed_load_changes_nothing() {
    let a = agent(3, 10, 3);
    touch(a);
    let good = snapshot_of(a);
    let b = agent(3, 10, 4);
    touch(b);
    let before = weight_bits(b);
    let mut damaged = good.clone();
    let at = damaged.len() - 20;
    damaged[at] ^= 0x10;
    let mut magic = good.clone();
    magic[0] = b'X';
    let mut longer = good.clone();
    longer.push(0);
    let cases: [(&[u8], tdt_status); 6] = [
        (&good[..good.len() - 1], tdt_status::SnapshotTruncated),
        (&good[..10], tdt_status::SnapshotTruncated),
        (&[], tdt_status::SnapshotTruncated),
        (&damaged, tdt_status::SnapshotCorrupt),
        (&magic, tdt_status::SnapshotCorrupt),
        (&longer, tdt_status::SnapshotCorrupt),
    ];
    for (bytes, want) in cases {
        assert_eq!(
            // Safety: a live agent and a valid array.
            unsafe { tdt_agent_load(b, bytes.as_ptr(), bytes.len()) },
            want
        );
        let mut src = ptr::null_mut();
        assert_eq!(
            // Safety: valid array and out-parameter.
            unsafe { tdt_source_from_bytes(bytes.as_ptr(), bytes.len(), &mut src) },
            want
        );
        assert!(src.is_null());
        assert_eq!(weight_bits(b), before, "a failed load changes nothing");
    }
    // A snapshot of another shape: 5 actions.
    let c = agent(5, 10, 1);
    let widths = [0.5, 0.25];
    let mut len = 0;
    // Safety: live handles, valid arrays and out-parameters.
    unsafe {
        assert_eq!(
            tdt_agent_snapshot_len(c, TDT_LAYOUT_JOINT, 14, widths.as_ptr(), 2, &mut len),
            tdt_status::Ok
        );
        let mut other = vec![0u8; len];
        let mut w = 0;
        assert_eq!(
            tdt_agent_save(
                c,
                TDT_LAYOUT_JOINT,
                14,
                widths.as_ptr(),
                2,
                other.as_mut_ptr(),
                len,
                &mut w
            ),
            tdt_status::Ok
        );
        assert_eq!(
            tdt_agent_load(b, other.as_ptr(), other.len()),
            tdt_status::SnapshotMismatch
        );
        assert_eq!(weight_bits(b), before);
        // Loading during an episode is refused.
        let f = features(3);
        let mut action = 0;
        assert_eq!(
            tdt_agent_start_episode(b, f.as_ptr(), f.len(), ptr::null(), 0, &mut action),
            tdt_status::Ok
        );
        assert_eq!(
            tdt_agent_load(b, good.as_ptr(), good.len()),
            tdt_status::EpisodeState
        );
        assert_eq!(tdt_agent_abort_episode(b), tdt_status::Ok);
        // The good snapshot loads, and gives `a`'s weights.
        assert_eq!(tdt_agent_load(b, good.as_ptr(), good.len()), tdt_status::Ok);
        assert_eq!(weight_bits(b), weight_bits(a));
        tdt_agent_free(c);
    }

    // Files: a round trip, a missing file, a truncated file.
    let dir = std::env::temp_dir().join(format!("tdt-ffi-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("q.tdtq");
    let cpath = std::ffi::CString::new(path.to_str().expect("utf-8")).expect("no NUL");
    let missing =
        std::ffi::CString::new(dir.join("missing").to_str().expect("utf-8")).expect("no NUL");
    // Safety: live handles, NUL-terminated paths.
    unsafe {
        assert_eq!(
            tdt_agent_save_file(a, TDT_LAYOUT_JOINT, 14, widths.as_ptr(), 2, cpath.as_ptr()),
            tdt_status::Ok
        );
        assert_eq!(std::fs::read(&path).expect("written"), good);
        assert_eq!(
            tdt_agent_load_file(b, missing.as_ptr()),
            tdt_status::IoError
        );
        assert!(last_error().contains("missing"), "{}", last_error());
        std::fs::write(&path, &good[..100]).expect("write");
        assert_eq!(
            tdt_agent_load_file(b, cpath.as_ptr()),
            tdt_status::SnapshotTruncated
        );
        let mut src = ptr::null_mut();
        assert_eq!(
            tdt_source_from_file(cpath.as_ptr(), &mut src),
            tdt_status::SnapshotTruncated
        );
        assert!(src.is_null());
        assert_eq!(
            tdt_source_from_file(c"".as_ptr(), &mut src),
            tdt_status::InvalidParameter
        );
        let no_dir = c"/nonexistent-dir-tdt/q.tdtq";
        assert_eq!(
            tdt_agent_save_file(a, TDT_LAYOUT_JOINT, 14, widths.as_ptr(), 2, no_dir.as_ptr()),
            tdt_status::IoError
        );
    }
    let leftovers = std::fs::read_dir(&dir).expect("dir").count();
    assert_eq!(leftovers, 1, "no temporary files are left behind");
    let _ = std::fs::remove_dir_all(&dir);
    // Safety: handles from the constructors, freed once.
    unsafe {
        tdt_agent_free(a);
        tdt_agent_free(b);
    }
}

#[test]
fn bad_transfer_descriptions_are_rejected() {
    let a = agent(3, 10, 3);
    let bytes = snapshot_of(a);
    let mut src = ptr::null_mut();
    assert_eq!(
        // Safety: valid array and out-parameter.
        unsafe { tdt_source_from_bytes(bytes.as_ptr(), bytes.len(), &mut src) },
        tdt_status::Ok
    );
    let pool = CPool::paper();
    let maps = pool.mappings();
    let mut t = ptr::null_mut();
    let bad_index = [0u32, 4];
    let bad_action = [1i32, 0, 3, -1, -1];
    let negative = [1i32, 0, -2, -1, -1];
    let mk = |from: &[u32], to: &[i32]| tdt_index_mapping {
        state_from: from.as_ptr(),
        state_from_len: from.len(),
        action_to: to.as_ptr(),
        action_to_len: to.len(),
    };
    let null_arrays = tdt_index_mapping {
        state_from: ptr::null(),
        state_from_len: 2,
        action_to: ptr::null(),
        action_to_len: 5,
    };
    // Safety: (every call below) a live source and valid arrays, except the NULL arrays
    // under test.
    unsafe {
        assert_eq!(
            tdt_transfer_new(9, 0, src, 4, maps.as_ptr(), 7, 0, &mut t),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_transfer_new(1, 7, src, 4, maps.as_ptr(), 7, 0, &mut t),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_transfer_new(2, 0, src, 4, maps.as_ptr(), 0, 0, &mut t),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_transfer_new(2, 0, src, 3, maps.as_ptr(), 7, 0, &mut t),
            tdt_status::InvalidParameter
        );
        for m in [
            mk(&bad_index, &pool.to[0]),
            mk(&pool.from[0], &bad_action),
            mk(&pool.from[0], &negative),
        ] {
            let s = tdt_transfer_new(2, 0, src, 4, &m, 1, 0, &mut t);
            assert!(
                matches!(s, tdt_status::InvalidParameter | tdt_status::UnknownAction),
                "{s:?}"
            );
        }
        assert_eq!(
            tdt_transfer_new(2, 0, src, 4, &null_arrays, 1, 0, &mut t),
            tdt_status::NullPointer
        );
        assert!(t.is_null());
        assert_eq!(
            tdt_transfer_new(4, 0, src, 4, maps.as_ptr(), 7, 0, &mut t),
            tdt_status::Ok
        );
        let mut off = [5.0; 5];
        let mut used = 99;
        let nan = [f64::NAN, 0.0, 0.0, 0.0];
        assert_eq!(
            tdt_transfer_offsets(
                t,
                ptr::null_mut(),
                nan.as_ptr(),
                4,
                off.as_mut_ptr(),
                5,
                &mut used
            ),
            tdt_status::NonFinite
        );
        let ok_state = [-0.5, -0.5, 0.0, 0.0];
        assert_eq!(
            tdt_transfer_offsets(
                t,
                ptr::null_mut(),
                ok_state.as_ptr(),
                3,
                off.as_mut_ptr(),
                5,
                &mut used
            ),
            tdt_status::LengthMismatch
        );
        assert_eq!(
            tdt_transfer_offsets(
                t,
                ptr::null_mut(),
                ok_state.as_ptr(),
                4,
                off.as_mut_ptr(),
                4,
                &mut used
            ),
            tdt_status::LengthMismatch
        );
        assert_eq!((off, used), ([5.0; 5], 99), "outputs untouched");
        let mut decisions = 1;
        assert_eq!(
            tdt_transfer_usage_decisions(t, &mut decisions),
            tdt_status::Ok
        );
        assert_eq!(decisions, 0, "failed calls record nothing");
        assert_eq!(
            tdt_transfer_offsets(
                t,
                ptr::null_mut(),
                ok_state.as_ptr(),
                4,
                off.as_mut_ptr(),
                5,
                &mut used
            ),
            tdt_status::Ok
        );
        assert!((0..7).contains(&used));
        let mut chosen = 0;
        assert_eq!(
            tdt_transfer_usage_chosen(t, 7, &mut chosen),
            tdt_status::InvalidParameter
        );
        let mut mean = [0.0; 4];
        let mut was = false;
        assert_eq!(
            tdt_transfer_usage_mean_state(t, used as usize, mean.as_mut_ptr(), 4, &mut was),
            tdt_status::Ok
        );
        assert!(was);
        assert_eq!(mean, ok_state);
        tdt_transfer_free(t);
        tdt_source_free(src);
        tdt_agent_free(a);
    }
}

#[test]
fn panics_do_not_cross_the_boundary() {
    let s = guard(|| panic!("boom"));
    assert_eq!(s, tdt_status::Panic);
    assert!(last_error().contains("panic"));
}

#[test]
fn misaligned_pointers_are_rejected() {
    let a = agent(3, 10, 1);
    let mut raw = [0u8; 16];
    // A pointer one byte into an array is misaligned for f64 whatever the array's address.
    let p = raw
        .as_mut_ptr()
        .wrapping_add(if (raw.as_ptr() as usize).is_multiple_of(8) {
            1
        } else {
            0
        });
    // Safety: `p` is valid for the bytes it names; the misalignment is the mistake under
    // test and is detected before any access.
    let s = unsafe { tdt_agent_epsilon(a, p.cast::<f64>()) };
    assert_eq!(s, tdt_status::MisalignedPointer);
    // Safety: freed once.
    unsafe { tdt_agent_free(a) };
}

#[test]
fn every_required_pointer_set_to_null_gives_null_pointer() {
    let a = agent(5, 10, 1);
    let env = mountain_car(3);
    let snap = snapshot_of_5(a);
    let mut src = ptr::null_mut();
    // Safety: a valid array and out-parameter.
    let s = unsafe { tdt_source_from_bytes(snap.as_ptr(), snap.len(), &mut src) };
    assert_eq!(s, tdt_status::Ok);
    let pool = CPool::paper();
    let maps = pool.mappings();
    let mut t = ptr::null_mut();
    // Safety: live source, valid arrays and out-parameter.
    let s = unsafe { tdt_transfer_new(2, 0, src, 4, maps.as_ptr(), 7, 0, &mut t) };
    // The pool's action maps name source actions below 3, which a 5-action source has too.
    assert_eq!(s, tdt_status::Ok);
    let live_t = t;
    let f = features(5);
    let fl = [0.1, 0.2];
    let ints = [1i64];
    let state = [-0.5, -0.5, 0.0, 0.0];
    let widths = [0.5, 0.25];
    let n: *mut usize = ptr::null_mut();
    let mut u32_out = SENTINEL;
    let mut usize_out = 3usize;
    let mut f64_out = 2.0;
    let mut buf = [0u8; 8];
    let mut dbl = [0.0f64; 5];
    let mut tr = tdt_mc_transition {
        reward: 1.0,
        terminated: false,
        truncated: false,
    };
    let mut coords = [0i64; TDT_MAX_COORDINATES];
    let mut idx = [0u32; 14];
    let mut q = [0.0; 5];
    // Safety: in each call exactly one required pointer is NULL (the mistake under test);
    // every other pointer is valid for its length.
    let calls: Vec<(&str, tdt_status)> = unsafe {
        vec![
            (
                "tiling_coordinates floats",
                tdt_tiling_coordinates(
                    14,
                    0,
                    ptr::null(),
                    2,
                    ints.as_ptr(),
                    1,
                    coords.as_mut_ptr(),
                    coords.len(),
                    &mut usize_out,
                ),
            ),
            (
                "tiling_coordinates ints",
                tdt_tiling_coordinates(
                    14,
                    0,
                    fl.as_ptr(),
                    2,
                    ptr::null(),
                    1,
                    coords.as_mut_ptr(),
                    coords.len(),
                    &mut usize_out,
                ),
            ),
            (
                "tiling_coordinates out",
                tdt_tiling_coordinates(
                    14,
                    0,
                    fl.as_ptr(),
                    2,
                    ints.as_ptr(),
                    1,
                    ptr::null_mut(),
                    24,
                    &mut usize_out,
                ),
            ),
            (
                "tiling_coordinates out_len",
                tdt_tiling_coordinates(
                    14,
                    0,
                    fl.as_ptr(),
                    2,
                    ints.as_ptr(),
                    1,
                    coords.as_mut_ptr(),
                    coords.len(),
                    n,
                ),
            ),
            (
                "tiles_hashed out",
                tdt_tiles_hashed(
                    20,
                    14,
                    fl.as_ptr(),
                    2,
                    ints.as_ptr(),
                    1,
                    ptr::null_mut(),
                    14,
                ),
            ),
            (
                "tiles_hashed ints",
                tdt_tiles_hashed(20, 14, fl.as_ptr(), 2, ptr::null(), 1, idx.as_mut_ptr(), 14),
            ),
            (
                "action_tiles floats",
                tdt_action_tiles_hashed(20, 14, ptr::null(), 2, 1, idx.as_mut_ptr(), 14),
            ),
            (
                "action_tiles out",
                tdt_action_tiles_hashed(20, 14, fl.as_ptr(), 2, 1, ptr::null_mut(), 14),
            ),
            (
                "tile_index coords",
                tdt_tile_index(20, ptr::null(), 2, &mut u32_out),
            ),
            (
                "agent_step out_action",
                tdt_agent_step(
                    a,
                    -1.0,
                    1,
                    f.as_ptr(),
                    f.len(),
                    ptr::null(),
                    0,
                    ptr::null_mut(),
                ),
            ),
            (
                "agent_step features",
                tdt_agent_step(
                    a,
                    -1.0,
                    1,
                    ptr::null(),
                    f.len(),
                    ptr::null(),
                    0,
                    &mut u32_out,
                ),
            ),
            (
                "truncate agent",
                tdt_agent_truncate_episode(
                    ptr::null_mut(),
                    -1.0,
                    1,
                    f.as_ptr(),
                    f.len(),
                    ptr::null(),
                    0,
                ),
            ),
            (
                "truncate features",
                tdt_agent_truncate_episode(a, -1.0, 1, ptr::null(), f.len(), ptr::null(), 0),
            ),
            (
                "q_values agent",
                tdt_agent_q_values(
                    ptr::null(),
                    f.as_ptr(),
                    f.len(),
                    ptr::null(),
                    0,
                    q.as_mut_ptr(),
                    5,
                ),
            ),
            (
                "q_values features",
                tdt_agent_q_values(a, ptr::null(), f.len(), ptr::null(), 0, q.as_mut_ptr(), 5),
            ),
            (
                "q_values out",
                tdt_agent_q_values(a, f.as_ptr(), f.len(), ptr::null(), 0, ptr::null_mut(), 5),
            ),
            ("evictions out", tdt_agent_evictions(a, ptr::null_mut())),
            ("episodes out", tdt_agent_episodes(a, ptr::null_mut())),
            ("num_weights out", tdt_agent_num_weights(a, ptr::null_mut())),
            (
                "weights agent",
                tdt_agent_weights(ptr::null(), dbl.as_mut_ptr(), 5),
            ),
            ("weights out", tdt_agent_weights(a, ptr::null_mut(), 1024)),
            (
                "snapshot_len agent",
                tdt_agent_snapshot_len(ptr::null(), 0, 14, widths.as_ptr(), 2, &mut usize_out),
            ),
            (
                "snapshot_len widths",
                tdt_agent_snapshot_len(a, 0, 14, ptr::null(), 2, &mut usize_out),
            ),
            (
                "snapshot_len out",
                tdt_agent_snapshot_len(a, 0, 14, widths.as_ptr(), 2, ptr::null_mut()),
            ),
            (
                "save agent",
                tdt_agent_save(
                    ptr::null(),
                    0,
                    14,
                    widths.as_ptr(),
                    2,
                    buf.as_mut_ptr(),
                    8,
                    &mut usize_out,
                ),
            ),
            (
                "save widths",
                tdt_agent_save(
                    a,
                    0,
                    14,
                    ptr::null(),
                    2,
                    buf.as_mut_ptr(),
                    8,
                    &mut usize_out,
                ),
            ),
            (
                "save buf",
                tdt_agent_save(
                    a,
                    0,
                    14,
                    widths.as_ptr(),
                    2,
                    ptr::null_mut(),
                    8,
                    &mut usize_out,
                ),
            ),
            (
                "save out_len",
                tdt_agent_save(
                    a,
                    0,
                    14,
                    widths.as_ptr(),
                    2,
                    buf.as_mut_ptr(),
                    8,
                    ptr::null_mut(),
                ),
            ),
            (
                "save_file agent",
                tdt_agent_save_file(ptr::null(), 0, 14, widths.as_ptr(), 2, c"/tmp/x".as_ptr()),
            ),
            (
                "save_file path",
                tdt_agent_save_file(a, 0, 14, widths.as_ptr(), 2, ptr::null()),
            ),
            ("load buf", tdt_agent_load(a, ptr::null(), 8)),
            ("load_file path", tdt_agent_load_file(a, ptr::null())),
            (
                "source_from_bytes out",
                tdt_source_from_bytes(snap.as_ptr(), snap.len(), ptr::null_mut()),
            ),
            (
                "source_from_file out",
                tdt_source_from_file(c"/tmp/x".as_ptr(), ptr::null_mut()),
            ),
            (
                "source_shape source",
                tdt_source_shape(ptr::null(), &mut u32_out, &mut u32_out),
            ),
            (
                "source_shape actions",
                tdt_source_shape(src, ptr::null_mut(), &mut u32_out),
            ),
            (
                "source_shape inputs",
                tdt_source_shape(src, &mut u32_out, ptr::null_mut()),
            ),
            (
                "source_values source",
                tdt_source_values(ptr::null(), fl.as_ptr(), 2, dbl.as_mut_ptr(), 5),
            ),
            (
                "source_values state",
                tdt_source_values(src, ptr::null(), 2, dbl.as_mut_ptr(), 5),
            ),
            (
                "source_values out",
                tdt_source_values(src, fl.as_ptr(), 2, ptr::null_mut(), 5),
            ),
            (
                "transfer_new mappings",
                tdt_transfer_new(2, 0, src, 4, ptr::null(), 7, 0, &mut t),
            ),
            (
                "transfer_new out",
                tdt_transfer_new(2, 0, src, 4, maps.as_ptr(), 7, 0, ptr::null_mut()),
            ),
            (
                "transfer_offsets transfer",
                tdt_transfer_offsets(
                    ptr::null_mut(),
                    a,
                    state.as_ptr(),
                    4,
                    dbl.as_mut_ptr(),
                    5,
                    ptr::null_mut(),
                ),
            ),
            (
                "transfer_offsets state",
                tdt_transfer_offsets(t, a, ptr::null(), 4, dbl.as_mut_ptr(), 5, ptr::null_mut()),
            ),
            (
                "transfer_offsets out",
                tdt_transfer_offsets(t, a, state.as_ptr(), 4, ptr::null_mut(), 5, ptr::null_mut()),
            ),
            (
                "usage_decisions out",
                tdt_transfer_usage_decisions(t, ptr::null_mut()),
            ),
            (
                "usage_chosen out",
                tdt_transfer_usage_chosen(t, 0, ptr::null_mut()),
            ),
            (
                "usage_share out",
                tdt_transfer_usage_share(t, 0, ptr::null_mut()),
            ),
            (
                "usage_mean_state chosen",
                tdt_transfer_usage_mean_state(t, 0, dbl.as_mut_ptr(), 4, ptr::null_mut()),
            ),
            (
                "num_mappings out",
                tdt_transfer_num_mappings(t, ptr::null_mut()),
            ),
            (
                "num_mappings transfer",
                tdt_transfer_num_mappings(ptr::null(), &mut usize_out),
            ),
            (
                "usage_chosen transfer",
                tdt_transfer_usage_chosen(ptr::null(), 0, &mut 0),
            ),
            (
                "usage_share transfer",
                tdt_transfer_usage_share(ptr::null(), 0, &mut f64_out),
            ),
            (
                "usage_mean_state transfer",
                tdt_transfer_usage_mean_state(ptr::null(), 0, dbl.as_mut_ptr(), 4, &mut false),
            ),
            (
                "mc_shape env",
                tdt_mountain_car_shape(ptr::null(), &mut usize_out, &mut u32_out),
            ),
            (
                "mc_shape len",
                tdt_mountain_car_shape(env, ptr::null_mut(), &mut u32_out),
            ),
            (
                "mc_shape actions",
                tdt_mountain_car_shape(env, &mut usize_out, ptr::null_mut()),
            ),
            (
                "mc_reset env",
                tdt_mountain_car_reset(ptr::null_mut(), dbl.as_mut_ptr(), 4),
            ),
            (
                "mc_reset state",
                tdt_mountain_car_reset(env, ptr::null_mut(), 4),
            ),
            (
                "mc_reset_to env",
                tdt_mountain_car_reset_to(ptr::null_mut(), state.as_ptr(), 4),
            ),
            (
                "mc_reset_to state",
                tdt_mountain_car_reset_to(env, ptr::null(), 4),
            ),
            (
                "mc_step env",
                tdt_mountain_car_step(ptr::null_mut(), 0, dbl.as_mut_ptr(), 4, &mut tr),
            ),
            (
                "mc_step state",
                tdt_mountain_car_step(env, 0, ptr::null_mut(), 4, &mut tr),
            ),
            (
                "mc_step transition",
                tdt_mountain_car_step(env, 0, dbl.as_mut_ptr(), 4, ptr::null_mut()),
            ),
            (
                "mc_state env",
                tdt_mountain_car_state(ptr::null(), dbl.as_mut_ptr(), 4),
            ),
            (
                "mc_state out",
                tdt_mountain_car_state(env, ptr::null_mut(), 4),
            ),
            ("mc_steps out", tdt_mountain_car_steps(env, ptr::null_mut())),
            (
                "mc_tile_inputs env",
                tdt_mountain_car_tile_inputs(ptr::null(), state.as_ptr(), 4, dbl.as_mut_ptr(), 4),
            ),
            (
                "mc_tile_inputs state",
                tdt_mountain_car_tile_inputs(env, ptr::null(), 4, dbl.as_mut_ptr(), 4),
            ),
            (
                "mc_tile_inputs out",
                tdt_mountain_car_tile_inputs(env, state.as_ptr(), 4, ptr::null_mut(), 4),
            ),
            (
                "status_message buf",
                tdt_status_message(0, ptr::null_mut(), 64, ptr::null_mut()),
            ),
        ]
    };
    for (what, status) in calls {
        assert_eq!(status, tdt_status::NullPointer, "{what}");
    }
    assert_eq!(
        (u32_out, usize_out, f64_out),
        (SENTINEL, 3, 2.0),
        "out-parameters untouched"
    );
    assert_eq!(tr.reward, 1.0);
    assert_eq!(t, live_t, "failed creates do not overwrite the handle");
    let mut steps = 1;
    // Safety: a live environment and a valid out-parameter.
    let s = unsafe { tdt_mountain_car_steps(env, &mut steps) };
    assert_eq!(s, tdt_status::Ok);
    assert_eq!(steps, 0, "no step was taken");
    // Safety: handles from the constructors, freed once.
    unsafe {
        tdt_transfer_free(t);
        tdt_source_free(src);
        tdt_agent_free(a);
        tdt_mountain_car_free(env);
    }
}

/// A snapshot of a 5-action agent with a 2-input joint coder.
fn snapshot_of_5(a: *const tdt_agent) -> Vec<u8> {
    let widths = [0.5, 0.25];
    let mut len = 0;
    // Safety: a live agent, valid arrays and out-parameters.
    unsafe {
        assert_eq!(
            tdt_agent_snapshot_len(a, TDT_LAYOUT_JOINT, 14, widths.as_ptr(), 2, &mut len),
            tdt_status::Ok
        );
        let mut buf = vec![0u8; len];
        let mut w = 0;
        assert_eq!(
            tdt_agent_save(
                a,
                TDT_LAYOUT_JOINT,
                14,
                widths.as_ptr(),
                2,
                buf.as_mut_ptr(),
                len,
                &mut w
            ),
            tdt_status::Ok
        );
        buf
    }
}
