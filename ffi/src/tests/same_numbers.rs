//! A run through the C functions gives the Rust run's numbers, bit for bit.

use super::*;
use td_transfer_lab::mountain_car::experiment::{Settings, run_agent, source_table, train_source};
use td_transfer_lab::mountain_car::run::{LearningRun, learn_with};
use tdt_core::episode::NoTransfer;
use tdt_core::mountain_car::{MountainCar2D, MountainCar3D};
use tdt_core::transfer::{Criterion, TransferMethod};

pub(super) fn ok(s: tdt_status) {
    assert_eq!(s, tdt_status::Ok, "{}", last_error());
}

/// One episode driven only through the C functions, in the order the core's episode
/// stepper specifies (`td_transfer::episode`), as a C host without
/// `tdt_mountain_car_run_episode` would write it.
///
/// # Safety
/// Live handles; `transfer` may be NULL.
pub(super) unsafe fn c_episode(
    env: *mut tdt_mountain_car,
    agent: *mut tdt_agent,
    transfer: *mut tdt_transfer,
) -> u32 {
    let (mut len, mut actions) = (0usize, 0u32);
    // Safety: live handle, valid out-parameters.
    ok(unsafe { tdt_mountain_car_shape(env, &mut len, &mut actions) });
    let mut state = vec![0.0; len];
    let mut scaled = vec![0.0; len];
    let mut features = vec![0u32; 14 * actions as usize];
    let mut offsets = vec![0.0; actions as usize];
    let observe = |state: &[f64], scaled: &mut [f64], features: &mut [u32], offsets: &mut [f64]| {
        if !transfer.is_null() {
            // Safety: live handles, valid arrays.
            ok(unsafe {
                tdt_transfer_offsets(
                    transfer,
                    agent,
                    state.as_ptr(),
                    state.len(),
                    offsets.as_mut_ptr(),
                    offsets.len(),
                    ptr::null_mut(),
                )
            });
        }
        // Safety: live handle, valid arrays.
        ok(unsafe {
            tdt_mountain_car_tile_inputs(
                env,
                state.as_ptr(),
                state.len(),
                scaled.as_mut_ptr(),
                scaled.len(),
            )
        });
        // Safety: valid arrays.
        ok(unsafe {
            tdt_action_tiles_hashed(
                20,
                14,
                scaled.as_ptr(),
                scaled.len(),
                actions,
                features.as_mut_ptr(),
                features.len(),
            )
        });
    };
    let off = |o: &[f64]| {
        if transfer.is_null() {
            ptr::null()
        } else {
            o.as_ptr()
        }
    };
    // Safety: live handle, valid array.
    ok(unsafe { tdt_mountain_car_reset(env, state.as_mut_ptr(), len) });
    observe(&state, &mut scaled, &mut features, &mut offsets);
    let mut action = 0u32;
    // Safety: live handle, valid arrays.
    ok(unsafe {
        tdt_agent_start_episode(
            agent,
            features.as_ptr(),
            features.len(),
            off(&offsets),
            offsets.len(),
            &mut action,
        )
    });
    let mut steps = 0;
    loop {
        let mut t = tdt_mc_transition {
            reward: 0.0,
            terminated: false,
            truncated: false,
        };
        // Safety: live handle, valid array and out-parameter.
        ok(unsafe { tdt_mountain_car_step(env, action, state.as_mut_ptr(), len, &mut t) });
        steps += 1;
        if t.terminated {
            // Safety: live handle.
            ok(unsafe { tdt_agent_end_episode(agent, t.reward) });
            return steps;
        }
        observe(&state, &mut scaled, &mut features, &mut offsets);
        if t.truncated {
            // Safety: live handle, valid arrays.
            ok(unsafe {
                tdt_agent_truncate_episode(
                    agent,
                    t.reward,
                    1,
                    features.as_ptr(),
                    features.len(),
                    off(&offsets),
                    offsets.len(),
                )
            });
            return steps;
        }
        // Safety: live handle, valid arrays and out-parameter.
        ok(unsafe {
            tdt_agent_step(
                agent,
                t.reward,
                1,
                features.as_ptr(),
                features.len(),
                off(&offsets),
                offsets.len(),
                &mut action,
            )
        });
    }
}

/// One episode through `tdt_mountain_car_run_episode` (the core's stepper).
///
/// # Safety
/// Live handles; `transfer` may be NULL.
pub(super) unsafe fn stepper_episode(
    env: *mut tdt_mountain_car,
    agent: *mut tdt_agent,
    transfer: *mut tdt_transfer,
) -> u32 {
    let mut steps = 0;
    // Safety: the caller's handles, a valid out-parameter.
    ok(unsafe { tdt_mountain_car_run_episode(env, agent, transfer, &mut steps) });
    steps
}

/// Value-Addition (mean) from `source` over the paper's pool of MC3D → MC2D mappings.
pub(super) fn va_mean_transfer(source: *const tdt_source) -> *mut tdt_transfer {
    let pool = CPool::paper();
    let maps = pool.mappings();
    let mut transfer = ptr::null_mut();
    // Safety: live handle, valid arrays and out-parameter.
    ok(unsafe {
        tdt_transfer_new(
            TDT_METHOD_VALUE_ADDITION_MEAN,
            0,
            source,
            4,
            maps.as_ptr(),
            maps.len(),
            0,
            &mut transfer,
        )
    });
    transfer
}

/// A Mountain Car 3D agent with the paper's target settings (α = 0.2) and `seed`.
pub(super) fn mc3d_target(seed: u64) -> *mut tdt_agent {
    let mut config = core::mem::MaybeUninit::uninit();
    // Safety: valid out-parameter.
    ok(unsafe { tdt_sarsa_config_init(5, 14, config.as_mut_ptr()) });
    // Safety: written by the successful call.
    let mut config = unsafe { config.assume_init() };
    config.alpha = 0.2;
    config.seed = seed;
    let mut agent = ptr::null_mut();
    // Safety: valid pointers.
    ok(unsafe { tdt_agent_new(&config, &mut agent) });
    agent
}

pub(super) fn weights(agent: *const tdt_agent) -> Vec<u64> {
    let mut n = 0;
    // Safety: live handle, valid out-parameter.
    ok(unsafe { tdt_agent_num_weights(agent, &mut n) });
    let mut w = vec![0.0; n];
    // Safety: live handle, valid array.
    ok(unsafe { tdt_agent_weights(agent, w.as_mut_ptr(), n) });
    w.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn mc2d_through_c_is_the_rust_run_bit_for_bit() {
    let (episodes, seed) = (25, 42);
    let (rust_agent, rust) =
        learn_with::<MountainCar2D, _>(&LearningRun::paper_mc2d(episodes), seed, &mut NoTransfer)
            .expect("the Rust run");
    let env = mountain_car(2);
    let agent = agent(3, 20, seed);
    // Safety: live handles from the constructors above.
    let steps: Vec<u32> = (0..episodes)
        .map(|_| unsafe { c_episode(env, agent, ptr::null_mut()) })
        .collect();
    assert_eq!(steps, rust.steps);
    let rust_weights: Vec<u64> = rust_agent
        .q_function()
        .weights()
        .iter()
        .map(|x| x.to_bits())
        .collect();
    assert!(weights(agent) == rust_weights, "weights differ");
    let stepped = self::agent(3, 20, seed);
    // Safety: live handles from the constructors above.
    let steps: Vec<u32> = (0..episodes)
        .map(|_| unsafe { stepper_episode(env, stepped, ptr::null_mut()) })
        .collect();
    assert_eq!(steps, rust.steps);
    assert!(weights(stepped) == rust_weights, "weights differ");
    // Safety: handles from the constructors, freed once.
    unsafe {
        tdt_agent_free(agent);
        tdt_agent_free(stepped);
        tdt_mountain_car_free(env);
    }
}

#[test]
fn value_addition_on_mc3d_through_c_is_the_rust_run_bit_for_bit() {
    let (source_episodes, target_episodes) = (20, 6);
    let (source_seed, target_seed) = (7, 8);
    let settings = Settings::paper(source_episodes, target_episodes);
    let (rust_source, _) = train_source(&settings.source, source_seed).expect("source");
    let rust_table = source_table(&rust_source).expect("source table");
    let method = TransferMethod::ValueAddition(Criterion::MeanQ);
    let (rust_steps, rust_usage) =
        run_agent(method, &rust_table, &settings, target_seed).expect("target");

    // The source: trained, saved to a buffer and loaded as a frozen Q through C.
    let env2 = mountain_car(2);
    let src_agent = agent(3, 20, source_seed);
    for _ in 0..source_episodes {
        // Safety: live handles.
        unsafe { c_episode(env2, src_agent, ptr::null_mut()) };
    }
    let widths = [TDT_MC_POSITION_TILE_WIDTH, TDT_MC_VELOCITY_TILE_WIDTH];
    let mut len = 0;
    // Safety: live handle, valid arrays and out-parameter.
    ok(unsafe {
        tdt_agent_snapshot_len(
            src_agent,
            TDT_LAYOUT_JOINT,
            14,
            widths.as_ptr(),
            2,
            &mut len,
        )
    });
    let mut bytes = vec![0u8; len];
    let mut written = 0;
    // Safety: as above.
    ok(unsafe {
        tdt_agent_save(
            src_agent,
            TDT_LAYOUT_JOINT,
            14,
            widths.as_ptr(),
            2,
            bytes.as_mut_ptr(),
            bytes.len(),
            &mut written,
        )
    });
    assert_eq!(written, len);
    let mut source = ptr::null_mut();
    // Safety: valid array and out-parameter.
    ok(unsafe { tdt_source_from_bytes(bytes.as_ptr(), bytes.len(), &mut source) });
    let (transfer, stepped_transfer) = (va_mean_transfer(source), va_mean_transfer(source));
    // Safety: freed once; the transfers hold their own copies.
    unsafe { tdt_source_free(source) };

    let env3 = mountain_car(3);
    let (target, stepped) = (mc3d_target(target_seed), mc3d_target(target_seed));
    // Safety: live handles.
    let steps: Vec<u32> = (0..target_episodes)
        .map(|_| unsafe { c_episode(env3, target, transfer) })
        .collect();
    assert_eq!(steps, rust_steps);
    // Safety: live handles.
    let steps: Vec<u32> = (0..target_episodes)
        .map(|_| unsafe { stepper_episode(env3, stepped, stepped_transfer) })
        .collect();
    assert_eq!(steps, rust_steps);
    let mut decisions = 0;
    // Safety: live handle, valid out-parameter.
    ok(unsafe { tdt_transfer_usage_decisions(transfer, &mut decisions) });
    assert_eq!(decisions, rust_usage.decisions);
    for i in 0..7 {
        let mut chosen = 0;
        // Safety: as above.
        ok(unsafe { tdt_transfer_usage_chosen(transfer, i, &mut chosen) });
        assert_eq!(chosen, rust_usage.chosen[i]);
    }
    let _ = MountainCar3D::ACTIONS;
    // Safety: handles from the constructors, freed once.
    unsafe {
        tdt_transfer_free(transfer);
        tdt_transfer_free(stepped_transfer);
        tdt_agent_free(src_agent);
        tdt_agent_free(target);
        tdt_agent_free(stepped);
        tdt_mountain_car_free(env2);
        tdt_mountain_car_free(env3);
    }
}

#[test]
fn run_episode_rejects_bad_input_and_changes_nothing() {
    let env = mountain_car(3);
    let wrong = agent(3, 12, 1);
    let mut steps = 77;
    // Safety: every pointer is NULL or a live handle / valid out-parameter.
    unsafe {
        for (e, a, out) in [
            (ptr::null_mut(), wrong, &mut steps as *mut u32),
            (env, ptr::null_mut(), &mut steps),
            (env, wrong, ptr::null_mut()),
        ] {
            assert_eq!(
                tdt_mountain_car_run_episode(e, a, ptr::null_mut(), out),
                tdt_status::NullPointer
            );
        }
        // A 3-action agent on the 5-action task.
        assert_eq!(
            tdt_mountain_car_run_episode(env, wrong, ptr::null_mut(), &mut steps),
            tdt_status::LengthMismatch
        );
    }
    // An agent inside an episode of its own is refused and keeps its episode.
    let busy = agent(5, 12, 1);
    let features = vec![0u32; 5 * 14];
    let mut action = 0;
    // Safety: live handle, valid arrays and out-parameter.
    ok(unsafe {
        tdt_agent_start_episode(
            busy,
            features.as_ptr(),
            features.len(),
            ptr::null(),
            0,
            &mut action,
        )
    });
    // Safety: live handles and a valid out-parameter.
    let s = unsafe { tdt_mountain_car_run_episode(env, busy, ptr::null_mut(), &mut steps) };
    assert_eq!(s, tdt_status::EpisodeState);
    assert_eq!(steps, 77, "out-parameter written on error");
    // Safety: live handle; the episode is still running, so it can end.
    ok(unsafe { tdt_agent_end_episode(busy, -1.0) });
    // Safety: handles from the constructors, freed once.
    unsafe {
        tdt_agent_free(wrong);
        tdt_agent_free(busy);
        tdt_mountain_car_free(env);
    }
}
