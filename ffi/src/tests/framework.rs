//! The C ABI additions the UT keepaway framework's drop-in agent needs (issue 17): the
//! framework's tile widths, features with caller widths, ε and learning switches, a greedy
//! action without an update, and saves that take the tile coder from the agent.

use super::*;
use crate::keepaway::*;

fn ok(s: tdt_status) {
    assert_eq!(s, tdt_status::Ok, "{}", last_error());
}

fn weights(a: *const tdt_agent) -> Vec<u64> {
    let mut n = 0;
    // Safety: a live handle and buffers of the sizes given.
    unsafe {
        ok(tdt_agent_num_weights(a, &mut n));
        let mut w = vec![0.0; n];
        ok(tdt_agent_weights(a, w.as_mut_ptr(), n));
        w.iter().map(|x| x.to_bits()).collect()
    }
}

#[test]
fn framework_widths_are_the_frameworks_and_bad_input_is_typed() {
    let mut w = [-1.0; 13];
    // Safety: arrays of the lengths given, or NULL on purpose.
    unsafe {
        ok(tdt_keepaway_framework_tile_widths(3, 2, w.as_mut_ptr(), 13));
        assert_eq!(
            w,
            [
                2.0, 2.0, 3.0, 2.0, 3.0, 2.0, 3.0, 3.0, 3.0, 4.0, 4.0, 10.0, 10.0
            ]
        );
        let mut w4 = [-1.0; 19];
        ok(tdt_keepaway_framework_tile_widths(
            4,
            3,
            w4.as_mut_ptr(),
            19,
        ));
        assert!(w4.iter().all(|&x| x > 0.0 && x.is_finite()));
        let out = [-1.0; 13];
        for (k, t, len, status) in [
            (3, 2, 12, tdt_status::LengthMismatch),
            (3, 2, 14, tdt_status::LengthMismatch),
            (0, 1, 13, tdt_status::InvalidParameter),
            (7, 2, 13, tdt_status::InvalidParameter),
            (3, 6, 13, tdt_status::InvalidParameter),
        ] {
            let n = len.min(13);
            let mut buf = vec![-1.0; len];
            assert_eq!(
                tdt_keepaway_framework_tile_widths(k, t, buf.as_mut_ptr(), len),
                status
            );
            assert!(buf[..n].iter().all(|&x| x == -1.0), "written on error");
        }
        assert_eq!(
            tdt_keepaway_framework_tile_widths(3, 2, ptr::null_mut(), 13),
            tdt_status::NullPointer
        );
        assert_eq!(out, [-1.0; 13]);
    }
}

#[test]
fn features_with_widths_match_the_default_widths_and_refuse_bad_widths() {
    let state: Vec<f64> = (0..13).map(|i| 1.5 + f64::from(i) * 2.25).collect();
    let mut paper = [0.0; 13];
    let mut fw = [0.0; 13];
    let mut want = vec![0u32; 3 * 416];
    let mut got = vec![0u32; 3 * 416];
    let n = got.len();
    // Safety: arrays of the lengths given, or NULL on purpose.
    unsafe {
        ok(tdt_keepaway_tile_widths(3, 2, paper.as_mut_ptr(), 13));
        ok(tdt_keepaway_features(
            3,
            2,
            18,
            state.as_ptr(),
            13,
            want.as_mut_ptr(),
            n,
        ));
        let with = |w: &[f64], len: usize, out: &mut [u32]| {
            tdt_keepaway_features_with_widths(
                3,
                2,
                18,
                w.as_ptr(),
                len,
                state.as_ptr(),
                13,
                out.as_mut_ptr(),
                out.len(),
            )
        };
        ok(with(&paper, 13, &mut got));
        assert_eq!(got, want, "3 m / 10° widths give tdt_keepaway_features");
        ok(tdt_keepaway_framework_tile_widths(
            3,
            2,
            fw.as_mut_ptr(),
            13,
        ));
        ok(with(&fw, 13, &mut got));
        assert_ne!(got, want, "the framework's widths tile differently");
        let before = got.clone();
        for bad in [0.0, -3.0, f64::NAN, f64::INFINITY] {
            let mut w = fw;
            w[4] = bad;
            assert_eq!(with(&w, 13, &mut got), tdt_status::InvalidParameter);
        }
        assert_eq!(with(&fw, 12, &mut got), tdt_status::LengthMismatch);
        assert_eq!(
            tdt_keepaway_features_with_widths(
                3,
                2,
                18,
                ptr::null(),
                13,
                state.as_ptr(),
                13,
                got.as_mut_ptr(),
                n
            ),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_keepaway_features_with_widths(
                3,
                2,
                0,
                fw.as_ptr(),
                13,
                state.as_ptr(),
                13,
                got.as_mut_ptr(),
                n
            ),
            tdt_status::InvalidParameter
        );
        assert_eq!(got, before, "written on error");
    }
}

#[test]
fn epsilon_learning_and_greedy_switches() {
    let a = agent(3, 8, 5);
    let f: Vec<u32> = (0..42).map(|i| (i * 5) % 256).collect();
    let mut action = 99;
    // Safety: a live handle, arrays valid for their lengths, NULLs on purpose.
    unsafe {
        for bad in [-0.1, 1.5, f64::NAN] {
            assert_eq!(tdt_agent_set_epsilon(a, bad), tdt_status::InvalidParameter);
        }
        let mut e = 0.0;
        ok(tdt_agent_epsilon(a, &mut e));
        assert_eq!(e, 0.1, "a refused ε changes nothing");
        ok(tdt_agent_set_epsilon(a, 0.0));
        ok(tdt_agent_epsilon(a, &mut e));
        assert_eq!(e, 0.0);
        assert_eq!(
            tdt_agent_set_epsilon(ptr::null_mut(), 0.5),
            tdt_status::NullPointer
        );

        // Learn a little so that action values differ.
        ok(tdt_agent_start_episode(
            a,
            f.as_ptr(),
            42,
            ptr::null(),
            0,
            &mut action,
        ));
        ok(tdt_agent_step(
            a,
            -1.0,
            1,
            f.as_ptr(),
            42,
            ptr::null(),
            0,
            &mut action,
        ));
        ok(tdt_agent_end_episode(a, 5.0));
        let mut q = [0.0; 3];
        ok(tdt_agent_q_values(
            a,
            f.as_ptr(),
            42,
            ptr::null(),
            0,
            q.as_mut_ptr(),
            3,
        ));
        let best = (0..3).max_by(|&i, &j| q[i].total_cmp(&q[j])).unwrap() as u32;
        let w0 = weights(a);
        // Greedy: the argmax, nothing learned, in or out of an episode.
        ok(tdt_agent_greedy_action(
            a,
            f.as_ptr(),
            42,
            ptr::null(),
            0,
            &mut action,
        ));
        assert_eq!(action, best);
        // Offsets count: a large offset on action 0 makes it greedy.
        let off = [1e6, 0.0, 0.0];
        ok(tdt_agent_greedy_action(
            a,
            f.as_ptr(),
            42,
            off.as_ptr(),
            3,
            &mut action,
        ));
        assert_eq!(action, 0);
        assert_eq!(weights(a), w0);
        action = 77;
        assert_eq!(
            tdt_agent_greedy_action(a, f.as_ptr(), 41, ptr::null(), 0, &mut action),
            tdt_status::LengthMismatch
        );
        assert_eq!(
            tdt_agent_greedy_action(a, f.as_ptr(), 42, ptr::null(), 0, ptr::null_mut()),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_agent_greedy_action(ptr::null_mut(), f.as_ptr(), 42, ptr::null(), 0, &mut action),
            tdt_status::NullPointer
        );
        assert_eq!(action, 77, "written on error");

        // Learning off: steps and ends without a start, nothing learned, ε-greedy actions.
        let mut on = false;
        ok(tdt_agent_learning(a, &mut on));
        assert!(on);
        ok(tdt_agent_start_episode(
            a,
            f.as_ptr(),
            42,
            ptr::null(),
            0,
            &mut action,
        ));
        ok(tdt_agent_set_learning(a, false));
        ok(tdt_agent_learning(a, &mut on));
        assert!(!on);
        let w1 = weights(a);
        for _ in 0..5 {
            ok(tdt_agent_step(
                a,
                100.0,
                3,
                f.as_ptr(),
                42,
                ptr::null(),
                0,
                &mut action,
            ));
            assert_eq!(action, best);
        }
        ok(tdt_agent_end_episode(a, 100.0));
        ok(tdt_agent_end_episode(a, 100.0));
        ok(tdt_agent_truncate_episode(
            a,
            1.0,
            1,
            f.as_ptr(),
            42,
            ptr::null(),
            0,
        ));
        assert_eq!(
            tdt_agent_truncate_episode(a, 1.0, 1, f.as_ptr(), 40, ptr::null(), 0),
            tdt_status::LengthMismatch
        );
        assert_eq!(weights(a), w1);
        let mut episodes = 0;
        ok(tdt_agent_episodes(a, &mut episodes));
        assert_eq!(episodes, 1, "the abandoned episode did not count");
        // The episode runner learns, so it refuses the agent.
        let mc = mountain_car(2);
        let mut steps = 12345u32;
        let s = tdt_mountain_car_run_episode(mc, a, ptr::null_mut(), &mut steps);
        assert_eq!(s, tdt_status::InvalidParameter);
        assert!(last_error().contains("learning is off"), "{}", last_error());
        assert_eq!(steps, 12345);
        tdt_mountain_car_free(mc);
        // Back on: episodes again need a start.
        ok(tdt_agent_set_learning(a, true));
        assert_eq!(
            tdt_agent_step(a, 1.0, 1, f.as_ptr(), 42, ptr::null(), 0, &mut action),
            tdt_status::EpisodeState
        );
        assert_eq!(
            tdt_agent_set_learning(ptr::null_mut(), true),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_agent_learning(a, ptr::null_mut()),
            tdt_status::NullPointer
        );
        tdt_agent_free(a);
    }
}

#[test]
fn saves_take_the_tile_coder_from_the_agent() {
    let a = agent(3, 8, 1);
    let widths = [0.25, 0.5];
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("w.tdt");
    let path = std::ffi::CString::new(file.to_str().unwrap()).unwrap();
    // Safety: live handles, arrays valid for their lengths, NULLs on purpose.
    unsafe {
        let mut len = 0usize;
        assert_eq!(
            tdt_agent_save_described(a, ptr::null_mut(), 0, &mut len),
            tdt_status::EpisodeState,
            "no tile coder yet"
        );
        assert_eq!(
            tdt_agent_save_file_described(a, path.as_ptr()),
            tdt_status::EpisodeState
        );
        // 14 tiles per action: 14 joint tilings fit, 7 do not.
        assert_eq!(
            tdt_agent_set_tile_coder(a, TDT_LAYOUT_JOINT, 7, widths.as_ptr(), 2),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_agent_set_tile_coder(a, 9, 14, widths.as_ptr(), 2),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_agent_set_tile_coder(a, TDT_LAYOUT_JOINT, 14, ptr::null(), 2),
            tdt_status::NullPointer
        );
        ok(tdt_agent_set_tile_coder(
            a,
            TDT_LAYOUT_JOINT,
            14,
            widths.as_ptr(),
            2,
        ));
        let mut want = 0usize;
        ok(tdt_agent_snapshot_len(
            a,
            TDT_LAYOUT_JOINT,
            14,
            widths.as_ptr(),
            2,
            &mut want,
        ));
        assert_eq!(
            tdt_agent_save_described(a, ptr::null_mut(), 0, &mut len),
            tdt_status::BufferTooSmall
        );
        assert_eq!(len, want, "the length needed");
        let mut buf = vec![0u8; len];
        ok(tdt_agent_save_described(a, buf.as_mut_ptr(), len, &mut len));
        let mut old = vec![0u8; want];
        let mut old_len = 0;
        ok(tdt_agent_save(
            a,
            TDT_LAYOUT_JOINT,
            14,
            widths.as_ptr(),
            2,
            old.as_mut_ptr(),
            want,
            &mut old_len,
        ));
        assert_eq!(buf, old, "the same bytes as the described save");
        ok(tdt_agent_save_file_described(a, path.as_ptr()));
        assert_eq!(std::fs::read(&file).unwrap(), buf);
        assert_eq!(
            tdt_agent_save_described(a, buf.as_mut_ptr(), len, ptr::null_mut()),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_agent_save_file_described(a, ptr::null()),
            tdt_status::NullPointer
        );
        assert_eq!(
            tdt_agent_save_file_described(ptr::null(), path.as_ptr()),
            tdt_status::NullPointer
        );
        // Loads must match the described coder.
        ok(tdt_agent_load_file(a, path.as_ptr()));
        let b = agent(3, 8, 1);
        ok(tdt_agent_set_tile_coder(
            b,
            TDT_LAYOUT_JOINT,
            14,
            [0.25, 0.75].as_ptr(),
            2,
        ));
        assert_eq!(
            tdt_agent_load_file(b, path.as_ptr()),
            tdt_status::SnapshotMismatch
        );
        // ε survives a load.
        ok(tdt_agent_set_epsilon(a, 0.0));
        ok(tdt_agent_load(a, buf.as_ptr(), buf.len()));
        let mut e = 1.0;
        ok(tdt_agent_epsilon(a, &mut e));
        assert_eq!(e, 0.0);
        tdt_agent_free(a);
        tdt_agent_free(b);
    }
}
