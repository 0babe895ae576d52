//! Issue 17, D6: finite rewards of ±1.7e308 made `tdt_agent_step` return OK while leaving
//! weights infinite or NaN (then `step`, `q_values` and `start_episode` said NON_FINITE and
//! `save` said SNAPSHOT_INVALID). Now such an update is refused with
//! `TDT_STATUS_WEIGHT_OVERFLOW` and the weights stay bit for bit as they were.

use super::*;

fn weights(a: *const tdt_agent) -> Vec<u64> {
    let mut w = vec![0.0; 64];
    // Safety: a live handle and a buffer of its 64 weights.
    let s = unsafe { tdt_agent_weights(a, w.as_mut_ptr(), w.len()) };
    assert_eq!(s, tdt_status::Ok);
    assert!(w.iter().all(|x| x.is_finite()), "{w:?}");
    w.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn rewards_near_dbl_max_are_refused_and_change_nothing() {
    // 2 actions × 14 tiles over 64 weights.
    let a = agent(2, 6, 0);
    let states: Vec<Vec<u32>> = (0..3u32)
        .map(|k| (0..28).map(|i| (i * (k + 1) * 7 + k) % 64).collect())
        .collect();
    // Safety: a live handle, arrays valid for their lengths; `a` is freed once.
    unsafe {
        let mut action = 0;
        let start = |f: &[u32], action: &mut u32| {
            tdt_agent_start_episode(a, f.as_ptr(), f.len(), ptr::null(), 0, action)
        };
        assert_eq!(start(&states[0], &mut action), tdt_status::Ok);
        let (mut refused, mut applied) = (0, 0);
        for i in 0..40 {
            let reward = if i % 3 == 2 { -1.7e308 } else { 1.7e308 };
            let before = weights(a);
            let next = &states[(i + 1) % 3];
            let ends = i % 9 == 8;
            let s = if ends {
                tdt_agent_end_episode(a, reward)
            } else {
                let f = &states[i % 3];
                tdt_agent_step(a, reward, 1, f.as_ptr(), 28, ptr::null(), 0, &mut action)
            };
            match s {
                tdt_status::Ok => applied += 1,
                tdt_status::WeightOverflow => {
                    assert!(last_error().contains("nothing changed"), "{}", last_error());
                    assert_eq!(weights(a), before);
                    refused += 1;
                }
                other => panic!("call {i}: {other:?}: {}", last_error()),
            }
            let mut q = [0.0; 2];
            assert_eq!(
                tdt_agent_q_values(a, next.as_ptr(), 28, ptr::null(), 0, q.as_mut_ptr(), 2),
                tdt_status::Ok
            );
            if ends && s == tdt_status::Ok {
                assert_eq!(start(next, &mut action), tdt_status::Ok);
            }
        }
        assert!(
            refused > 0 && applied > 0,
            "{refused} refused, {applied} applied"
        );
        // The weights can be saved (SNAPSHOT_INVALID before the fix).
        assert_eq!(tdt_agent_abort_episode(a), tdt_status::Ok);
        let widths = [1.0];
        let mut len = 0;
        assert_eq!(
            tdt_agent_snapshot_len(a, TDT_LAYOUT_JOINT, 14, widths.as_ptr(), 1, &mut len),
            tdt_status::Ok
        );
        let mut buf = vec![0u8; len];
        assert_eq!(
            tdt_agent_save(
                a,
                TDT_LAYOUT_JOINT,
                14,
                widths.as_ptr(),
                1,
                buf.as_mut_ptr(),
                len,
                &mut len
            ),
            tdt_status::Ok
        );
        tdt_agent_free(a);
    }
}
