//! The C ABI driven by arbitrary bytes, the way a careless C caller would drive it:
//! agents created from arbitrary configurations, episodes started, stepped, truncated,
//! ended and aborted in any order with feature arrays of any length and content
//! (indices past the table, NULL with a non-zero length, misaligned pointers), NaN and
//! infinite rewards and offsets, snapshots saved into buffers of every length and loaded
//! back from damaged bytes, frozen sources from arbitrary bytes, the tile-coding
//! functions, and the error-text functions with small buffers.
//!
//! Every pointer passed is NULL or valid for the length passed with it (a pointer that
//! lies about its length is undefined behaviour no library can detect; see SECURITY.md).
//!
//! Invariants:
//! - no call panics (a panic would abort the fuzzer even though the boundary catches it)
//!   and none returns `TDT_STATUS_PANIC` or `TDT_STATUS_INTERNAL`;
//! - a NULL required pointer gives `TDT_STATUS_NULL_POINTER`, a misaligned one
//!   `TDT_STATUS_MISALIGNED_POINTER`;
//! - out-parameters and output arrays are written only on success;
//! - an action handed out is below the agent's action count;
//! - no step, truncation or end leaves a weight NaN or infinite, whatever the reward (a
//!   refused update gives `TDT_STATUS_WEIGHT_OVERFLOW` and changes nothing);
//! - a snapshot saved by an agent loads back into it and into a frozen source, and a
//!   damaged copy is rejected with a snapshot status.
#![no_main]

use core::ffi::c_char;
use core::ptr::{null, null_mut};
use libfuzzer_sys::fuzz_target;
use td_transfer_fuzz::Input;
use tdt_ffi::agent::*;
use tdt_ffi::status::{TDT_MESSAGE_MAX, tdt_last_error_message, tdt_status, tdt_status_message};
use tdt_ffi::tiles::{tdt_action_tiles_hashed, tdt_tile_index, tdt_tiles_hashed};
use tdt_ffi::transfer::{
    tdt_source, tdt_source_free, tdt_source_from_bytes, tdt_source_shape, tdt_source_values,
};

const MAX_AGENTS: usize = 2;

/// Fails the run on a status no input may produce.
#[track_caller]
fn ok_status(s: tdt_status) -> tdt_status {
    assert!(
        s != tdt_status::Panic && s != tdt_status::Internal,
        "status {s:?}: {}",
        last_error()
    );
    s
}

fn last_error() -> String {
    let mut buf = [0 as c_char; TDT_MESSAGE_MAX];
    let mut len = 0usize;
    // Safety: `buf` holds TDT_MESSAGE_MAX bytes and `len` is one usize.
    let s = unsafe { tdt_last_error_message(buf.as_mut_ptr(), buf.len(), &mut len) };
    assert_eq!(
        s,
        tdt_status::Ok,
        "a TDT_MESSAGE_MAX buffer always suffices"
    );
    assert!(len < TDT_MESSAGE_MAX);
    let bytes: Vec<u8> = buf[..len].iter().map(|&c| c as u8).collect();
    assert_eq!(buf[len], 0, "not NUL-terminated");
    String::from_utf8(bytes).expect("last error is UTF-8")
}

/// An array argument: NULL, a pointer to `len` real elements, or (for `T` wider than a
/// byte) a misaligned pointer into real memory.
struct Array<T> {
    data: Vec<T>,
    /// Backing bytes of a misaligned pointer.
    bytes: Vec<u8>,
    kind: u8,
    len: usize,
}

impl<T: Copy> Array<T> {
    fn new(input: &mut Input<'_>, data: Vec<T>, len: usize) -> Self {
        let kind = match input.u8() {
            0..=7 => 1,  // NULL
            8..=11 => 2, // misaligned
            _ => 0,
        };
        let bytes = if kind == 2 {
            vec![0u8; (len.min(1 << 16) + 1) * size_of::<T>() + 1]
        } else {
            Vec::new()
        };
        Self {
            data,
            bytes,
            kind,
            len,
        }
    }

    fn ptr(&self) -> *const T {
        match self.kind {
            1 => null(),
            2 if size_of::<T>() > 1 => {
                let p = self.bytes.as_ptr();
                // One byte past an aligned address: misaligned for T.
                let aligned = p.align_offset(align_of::<T>());
                p.wrapping_add(aligned + 1).cast()
            }
            _ => self.data.as_ptr(),
        }
    }

    fn mut_ptr(&mut self) -> *mut T {
        self.ptr().cast_mut()
    }

    /// The length passed: the real length unless the pointer is NULL or misaligned
    /// (where the library must reject before reading).
    fn len(&self) -> usize {
        self.len
    }

    fn status_for_bad_ptr(&self) -> Option<tdt_status> {
        if self.len == 0 {
            return None;
        }
        match self.kind {
            1 => Some(tdt_status::NullPointer),
            2 if size_of::<T>() > 1 => Some(tdt_status::MisalignedPointer),
            _ => None,
        }
    }
}

/// A real array of `len` values from `make`, with a length passed that is usually the
/// real one. A pointer is valid for the length passed whenever it is not NULL.
fn array<T: Copy + Default>(
    input: &mut Input<'_>,
    len: usize,
    mut make: impl FnMut(&mut Input<'_>) -> T,
) -> Array<T> {
    let data: Vec<T> = (0..len).map(|_| make(input)).collect();
    let a = Array::new(input, data, len);
    if a.kind == 0 {
        a
    } else {
        // NULL and misaligned pointers come with any length (the library must check the
        // pointer before it reads), except that a misaligned pointer's memory is real.
        let len = if a.kind == 2 {
            len
        } else {
            input.count(len + 1)
        };
        Array { len, ..a }
    }
}

fn feature(input: &mut Input<'_>, table: usize) -> u32 {
    match input.u8() {
        0..=229 => input.below(table.max(1)) as u32,
        230..=240 => table as u32,
        _ => input.u32(),
    }
}

#[derive(Default)]
struct Agent {
    ptr: *mut tdt_agent,
    config: Option<tdt_sarsa_config>,
    snapshot: Vec<u8>,
}

fn features_for(input: &mut Input<'_>, config: &tdt_sarsa_config) -> Array<u32> {
    let right = (config.num_actions as usize) * (config.tiles_per_action as usize);
    let len = if right <= 1 << 12 {
        input.length_near(right, right + 4)
    } else {
        input.below(64)
    };
    let table = 1usize << config.table_bits.min(20);
    array(input, len, |i| feature(i, table))
}

fn offsets_for(input: &mut Input<'_>, config: &tdt_sarsa_config) -> Array<f64> {
    let n = config.num_actions as usize;
    if input.u8() < 128 {
        return Array {
            data: Vec::new(),
            bytes: Vec::new(),
            kind: 1,
            len: 0,
        };
    }
    let len = input.length_near(n, n + 2);
    array(input, len, |i| i.f64())
}

fn new_config(input: &mut Input<'_>) -> tdt_sarsa_config {
    let mut c = tdt_sarsa_config {
        num_actions: 0,
        tiles_per_action: 0,
        alpha: 0.0,
        lambda: 0.0,
        gamma: 0.0,
        epsilon: 0.0,
        epsilon_decay: 0.0,
        min_trace: 0.0,
        table_bits: 0,
        seed: 0,
    };
    let actions = input.param_u32(17);
    let tiles = input.param_u32(20);
    // Safety: `c` is a valid tdt_sarsa_config.
    let s = unsafe { tdt_sarsa_config_init(actions, tiles, &mut c) };
    assert_eq!(s, tdt_status::Ok);
    assert_eq!((c.num_actions, c.tiles_per_action), (actions, tiles));
    // Safety: NULL is allowed and rejected.
    assert_eq!(
        unsafe { tdt_sarsa_config_init(actions, tiles, null_mut()) },
        tdt_status::NullPointer
    );
    // Tables of at most 2^12 weights, or invalid sizes, so that a run stays fast.
    c.table_bits = match input.u8() {
        0..=199 => 1 + input.below(12) as u32,
        200..=210 => 0,
        211..=220 => 33,
        221..=230 => u32::MAX,
        _ => c.table_bits.min(12),
    };
    let field = |input: &mut Input<'_>, v: &mut f64| {
        if input.u8() < 40 {
            *v = input.f64();
        }
    };
    field(input, &mut c.alpha);
    field(input, &mut c.lambda);
    field(input, &mut c.gamma);
    field(input, &mut c.epsilon);
    field(input, &mut c.epsilon_decay);
    field(input, &mut c.min_trace);
    c.seed = u64::from(input.u8());
    c
}

/// The agent's weights, all of them finite (issue 17, D6: finite rewards near `f64::MAX`
/// once left infinite weights behind an OK status).
fn finite_weights(agent: &Agent) -> Vec<f64> {
    let mut w = vec![0.0; 1 << agent.config.expect("live").table_bits];
    // Safety: `w` has as many weights as the agent.
    let s = unsafe { tdt_agent_weights(agent.ptr, w.as_mut_ptr(), w.len()) };
    assert_eq!(s, tdt_status::Ok);
    assert!(w.iter().all(|x| x.is_finite()), "a non-finite weight");
    w
}

/// A refused update left the weights bit for bit as they were.
fn unchanged_on_overflow(agent: &Agent, s: tdt_status, before: &[f64]) {
    let after = finite_weights(agent);
    if s == tdt_status::WeightOverflow {
        assert!(
            before
                .iter()
                .zip(&after)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "a refused update changed the weights"
        );
    }
}

fn check_action(agent: &Agent, s: tdt_status, action: u32) {
    let config = agent.config.expect("live agent has a config");
    if s == tdt_status::Ok {
        assert!(action < config.num_actions, "action {action} out of range");
    } else {
        assert_eq!(action, 0xDEAD_BEEF, "out_action written on failure ({s:?})");
    }
}

/// Tile widths for a save call: the agent's shape most of the time.
fn widths(input: &mut Input<'_>) -> Array<f64> {
    let n = input.length_near(2, 34);
    array(input, n, |i| if i.u8() < 200 { 0.25 } else { i.f64() })
}

fn save(input: &mut Input<'_>, agent: &mut Agent) {
    let config = agent.config.expect("live agent");
    let layout = match input.u8() {
        0..=199 => TDT_LAYOUT_JOINT,
        200..=230 => TDT_LAYOUT_PER_VARIABLE,
        _ => input.u32(),
    };
    let num_tilings = input.length_near(config.tiles_per_action as usize, 64) as u32;
    let w = widths(input);
    let mut needed = usize::MAX;
    // Safety: every pointer is NULL or valid for its length.
    let s = ok_status(unsafe {
        tdt_agent_snapshot_len(
            agent.ptr,
            layout,
            num_tilings,
            w.ptr(),
            w.len(),
            &mut needed,
        )
    });
    if s != tdt_status::Ok {
        assert_eq!(needed, usize::MAX, "out_len written on failure");
        if let Some(bad) = w.status_for_bad_ptr() {
            assert_eq!(s, bad);
        }
        return;
    }
    let len = if needed <= 1 << 16 {
        input.length_near(needed, needed + 8)
    } else {
        input.below(64)
    };
    let mut buf = array(input, len, |_| 0xA5u8);
    let mut written = usize::MAX;
    // Safety: as above.
    let s = ok_status(unsafe {
        tdt_agent_save(
            agent.ptr,
            layout,
            num_tilings,
            w.ptr(),
            w.len(),
            buf.mut_ptr(),
            buf.len(),
            &mut written,
        )
    });
    if s == tdt_status::Ok {
        assert_eq!(written, needed);
        assert!(buf.data[needed..].iter().all(|&b| b == 0xA5));
        agent.snapshot = buf.data[..needed].to_vec();
    } else {
        assert_eq!(written, usize::MAX);
        assert!(
            buf.data.iter().all(|&b| b == 0xA5),
            "buffer written on failure"
        );
        if buf.kind == 0 && w.kind == 0 && buf.len() < needed {
            assert_eq!(s, tdt_status::BufferTooSmall);
        }
    }
}

fn load(input: &mut Input<'_>, agent: &mut Agent) {
    // The last snapshot, a damaged copy of it, or arbitrary bytes.
    let mode = input.u8() % 4;
    let mut bytes = match mode {
        0 | 1 if !agent.snapshot.is_empty() => agent.snapshot.clone(),
        _ => {
            let n = input.below(200);
            input.bytes(n).to_vec()
        }
    };
    let damaged = mode == 1 && !bytes.is_empty();
    if damaged {
        let at = input.below(bytes.len());
        bytes[at] ^= input.u8() | 1;
    }
    let len = bytes.len();
    let buf = array(input, len, |_| 0u8);
    let buf = Array { data: bytes, ..buf };
    let mut before = vec![0.0; 1 << agent.config.expect("live").table_bits];
    // Safety: `before` has as many weights as the agent.
    let got = unsafe { tdt_agent_weights(agent.ptr, before.as_mut_ptr(), before.len()) };
    assert_eq!(got, tdt_status::Ok);
    // Safety: NULL or valid for its length.
    let s = ok_status(unsafe { tdt_agent_load(agent.ptr, buf.ptr(), buf.len()) });
    if s != tdt_status::Ok {
        let mut after = vec![0.0; before.len()];
        // Safety: as above.
        unsafe { tdt_agent_weights(agent.ptr, after.as_mut_ptr(), after.len()) };
        assert!(
            before
                .iter()
                .zip(&after)
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "a failed load changed the weights"
        );
    }
    if mode == 0 && !agent.snapshot.is_empty() && buf.kind == 0 {
        assert!(
            matches!(s, tdt_status::Ok | tdt_status::EpisodeState),
            "an agent's own snapshot gave {s:?}"
        );
    }
    if damaged && buf.kind == 0 {
        assert!(
            matches!(
                s,
                tdt_status::SnapshotCorrupt
                    | tdt_status::SnapshotTruncated
                    | tdt_status::SnapshotInvalid
                    | tdt_status::SnapshotUnsupportedVersion
                    | tdt_status::EpisodeState
            ),
            "a damaged snapshot gave {s:?}"
        );
    }
    // The same bytes as a frozen source.
    let mut source: *mut tdt_source = 0x10 as *mut tdt_source;
    // Safety: as above.
    let s = ok_status(unsafe { tdt_source_from_bytes(buf.ptr(), buf.len(), &mut source) });
    if s != tdt_status::Ok {
        assert_eq!(source as usize, 0x10, "out_source written on failure");
        return;
    }
    let (mut actions, mut inputs) = (0u32, 0u32);
    // Safety: live handle, valid out-parameters.
    assert_eq!(
        unsafe { tdt_source_shape(source, &mut actions, &mut inputs) },
        tdt_status::Ok
    );
    let sl = input.length_near(inputs as usize, 40);
    let state = array(input, sl, |i| i.f64());
    let ol = input.length_near(actions as usize, 20);
    let mut out = array(input, ol, |_| -3.0f64);
    // Safety: as above.
    let s = ok_status(unsafe {
        tdt_source_values(source, state.ptr(), state.len(), out.mut_ptr(), out.len())
    });
    if s != tdt_status::Ok {
        assert!(
            out.data.iter().all(|&v| v == -3.0),
            "values written on failure"
        );
    }
    // Safety: a live handle, freed once.
    unsafe { tdt_source_free(source) };
}

fn tiles(input: &mut Input<'_>) {
    let bits = match input.u8() {
        0..=9 => u32::from(input.u8()),
        b => u32::from(b % 32) + 1,
    };
    let n = match input.u8() {
        0..=3 => 0,
        4..=7 => u32::MAX,
        8..=11 => 1 << 31,
        b => u32::from(b % 48) + 1,
    };
    let nf = input.below(26);
    let floats = array(input, nf, |i| i.f64());
    match input.u8() % 3 {
        0 => {
            let ni = input.below(26);
            let ints = array(input, ni, |i| i.u64() as i64);
            let len = input.length_near(n as usize, 64).min(1 << 12);
            let mut out = array(input, len, |_| u32::MAX);
            // Safety: NULL or valid for the lengths passed.
            let s = ok_status(unsafe {
                tdt_tiles_hashed(
                    bits,
                    n,
                    floats.ptr(),
                    floats.len(),
                    ints.ptr(),
                    ints.len(),
                    out.mut_ptr(),
                    out.len(),
                )
            });
            if s == tdt_status::Ok && out.kind == 0 {
                assert!(out.data.iter().all(|&i| u64::from(i) < 1u64 << bits));
            } else if s != tdt_status::Ok {
                assert!(out.data.iter().all(|&i| i == u32::MAX));
            }
        }
        1 => {
            let actions = input.param_u32(17);
            let right = (actions as usize).saturating_mul(n as usize);
            let len = if right <= 1 << 12 {
                input.length_near(right, right + 2)
            } else {
                input.below(64)
            };
            let mut out = array(input, len, |_| u32::MAX);
            // Safety: NULL or valid for the lengths passed.
            let s = ok_status(unsafe {
                tdt_action_tiles_hashed(
                    bits,
                    n,
                    floats.ptr(),
                    floats.len(),
                    actions,
                    out.mut_ptr(),
                    out.len(),
                )
            });
            if s == tdt_status::Ok && out.kind == 0 {
                assert!(out.data.iter().all(|&i| u64::from(i) < 1u64 << bits));
            } else if s != tdt_status::Ok {
                assert!(out.data.iter().all(|&i| i == u32::MAX));
            }
        }
        _ => {
            let nc = input.below(30);
            let coords = array(input, nc, |i| i.u64() as i64);
            let mut index = u32::MAX;
            // Safety: NULL or valid for the length passed.
            let s =
                ok_status(unsafe { tdt_tile_index(bits, coords.ptr(), coords.len(), &mut index) });
            if s == tdt_status::Ok {
                assert!(u64::from(index) < 1u64 << bits);
            } else {
                assert_eq!(index, u32::MAX);
            }
        }
    }
}

fn messages(input: &mut Input<'_>) {
    let code = input.param_u32(100);
    let len = input.below(80);
    let mut buf = vec![0x7F as c_char; len + 1];
    let mut out_len = usize::MAX;
    let null_buf = input.u8() < 20;
    let p = if null_buf {
        null_mut()
    } else {
        buf.as_mut_ptr()
    };
    // Safety: NULL or valid for `len` bytes.
    let s = unsafe { tdt_status_message(code, p, len, &mut out_len) };
    match s {
        tdt_status::Ok => {
            assert!(out_len < len && buf[out_len] == 0);
        }
        tdt_status::NullPointer => assert!(null_buf),
        tdt_status::BufferTooSmall | tdt_status::InvalidParameter => {
            assert_eq!(out_len, usize::MAX);
            assert!(buf.iter().all(|&c| c == 0x7F));
        }
        other => panic!("tdt_status_message gave {other:?}"),
    }
    // Safety: as above.
    let s = unsafe { tdt_last_error_message(p, len, null_mut()) };
    assert!(matches!(
        s,
        tdt_status::Ok | tdt_status::NullPointer | tdt_status::BufferTooSmall
    ));
}

fuzz_target!(|data: &[u8]| {
    let mut input = Input::new(data);
    let mut agents: [Agent; MAX_AGENTS] = Default::default();
    let mut ops = 0;
    while !input.is_empty() && ops < 64 {
        ops += 1;
        let op = input.u8();
        let slot = usize::from(op >> 7);
        let agent = &mut agents[slot];
        match op & 0x0F {
            0 => {
                // tdt_agent_new, with NULL arguments sometimes.
                let config = new_config(&mut input);
                let sentinel = core::ptr::dangling_mut::<tdt_agent>();
                let mut out = sentinel;
                let (cp, op_): (*const tdt_sarsa_config, *mut *mut tdt_agent) = match input.u8() {
                    0..=9 => (null(), &mut out),
                    10..=19 => (&config, null_mut()),
                    _ => (&config, &mut out),
                };
                // Safety: NULL or valid.
                let s = ok_status(unsafe { tdt_agent_new(cp, op_) });
                if s == tdt_status::Ok {
                    assert!(!out.is_null());
                    // Safety: a live handle (or NULL), freed once.
                    unsafe { tdt_agent_free(agent.ptr) };
                    *agent = Agent {
                        ptr: out,
                        config: Some(config),
                        snapshot: Vec::new(),
                    };
                } else {
                    assert_eq!(out, sentinel, "out_agent written on failure");
                    if cp.is_null() || op_.is_null() {
                        assert_eq!(s, tdt_status::NullPointer);
                    }
                }
            }
            1..=3 if agent.config.is_some() => {
                let config = agent.config.expect("live");
                let features = features_for(&mut input, &config);
                let offsets = offsets_for(&mut input, &config);
                let mut action = 0xDEAD_BEEF;
                let reward = input.f64();
                let duration = input.param_u32(4);
                let out_null = input.u8() < 8;
                let out: *mut u32 = if out_null { null_mut() } else { &mut action };
                let before = finite_weights(agent);
                // Safety: every pointer is NULL or valid for its length.
                let s = ok_status(unsafe {
                    match op & 0x0F {
                        1 => tdt_agent_start_episode(
                            agent.ptr,
                            features.ptr(),
                            features.len(),
                            offsets.ptr(),
                            offsets.len(),
                            out,
                        ),
                        2 => tdt_agent_step(
                            agent.ptr,
                            reward,
                            duration,
                            features.ptr(),
                            features.len(),
                            offsets.ptr(),
                            offsets.len(),
                            out,
                        ),
                        _ => tdt_agent_truncate_episode(
                            agent.ptr,
                            reward,
                            duration,
                            features.ptr(),
                            features.len(),
                            offsets.ptr(),
                            offsets.len(),
                        ),
                    }
                });
                if op & 0x0F == 3 {
                    assert_eq!(action, 0xDEAD_BEEF);
                } else if out_null {
                    assert_ne!(s, tdt_status::Ok);
                } else {
                    check_action(agent, s, action);
                }
                if let Some(bad) = features.status_for_bad_ptr() {
                    assert_ne!(s, tdt_status::Ok, "{bad:?} pointer accepted");
                }
                unchanged_on_overflow(agent, s, &before);
            }
            4 if agent.config.is_some() => {
                let before = finite_weights(agent);
                // Safety: a live handle.
                let s = ok_status(unsafe { tdt_agent_end_episode(agent.ptr, input.f64()) });
                unchanged_on_overflow(agent, s, &before);
            }
            5 if agent.config.is_some() => {
                // Safety: a live handle.
                assert_eq!(
                    unsafe { tdt_agent_abort_episode(agent.ptr) },
                    tdt_status::Ok
                );
            }
            6 if agent.config.is_some() => {
                let config = agent.config.expect("live");
                let features = features_for(&mut input, &config);
                let offsets = offsets_for(&mut input, &config);
                let ol = input.length_near(config.num_actions as usize, 20);
                let mut out = array(&mut input, ol, |_| -1.25f64);
                // Safety: NULL or valid for its length.
                let s = ok_status(unsafe {
                    tdt_agent_q_values(
                        agent.ptr,
                        features.ptr(),
                        features.len(),
                        offsets.ptr(),
                        offsets.len(),
                        out.mut_ptr(),
                        out.len(),
                    )
                });
                if s != tdt_status::Ok {
                    assert!(
                        out.data.iter().all(|&v| v == -1.25),
                        "q_values written on failure"
                    );
                }
            }
            7 => {
                // Getters, with NULL handles and NULL out-parameters.
                let h = if input.bool() { agent.ptr } else { null_mut() };
                let mut e = -9.0f64;
                let mut n = 77u64;
                let mut w = 77usize;
                // Safety: NULL or live handles; NULL or valid out-parameters.
                unsafe {
                    let s = ok_status(tdt_agent_epsilon(h, &mut e));
                    assert_eq!(s == tdt_status::Ok, !h.is_null());
                    if s != tdt_status::Ok {
                        assert_eq!(e, -9.0);
                    }
                    ok_status(tdt_agent_episodes(h, &mut n));
                    ok_status(tdt_agent_evictions(h, null_mut()));
                    ok_status(tdt_agent_num_weights(h, &mut w));
                    if h.is_null() {
                        assert_eq!((n, w), (77, 77));
                    }
                }
            }
            8 if agent.config.is_some() => save(&mut input, agent),
            9 if agent.config.is_some() => load(&mut input, agent),
            10 => {
                // Free and forget (free(NULL) too).
                // Safety: a live handle or NULL, freed once.
                unsafe { tdt_agent_free(agent.ptr) };
                *agent = Agent::default();
            }
            11 => tiles(&mut input),
            12 => messages(&mut input),
            13 if agent.config.is_none() => {
                // Calls on a NULL handle.
                let f = [0u32; 4];
                let mut a = 5u32;
                // Safety: NULL handles are rejected before anything is read.
                unsafe {
                    assert_eq!(
                        tdt_agent_start_episode(null_mut(), f.as_ptr(), 4, null(), 0, &mut a),
                        tdt_status::NullPointer
                    );
                    assert_eq!(
                        tdt_agent_load(null_mut(), null(), 0),
                        tdt_status::NullPointer
                    );
                    assert_eq!(
                        tdt_agent_end_episode(null_mut(), 0.0),
                        tdt_status::NullPointer
                    );
                }
                assert_eq!(a, 5);
            }
            14 => {
                // A frozen source from arbitrary bytes.
                let n = input.below(300);
                let bytes = input.bytes(n).to_vec();
                let mut out: *mut tdt_source = 0x18 as *mut tdt_source;
                // Safety: valid for its length.
                let s = ok_status(unsafe {
                    tdt_source_from_bytes(bytes.as_ptr(), bytes.len(), &mut out)
                });
                if s == tdt_status::Ok {
                    // Safety: a live handle, freed once.
                    unsafe { tdt_source_free(out) };
                } else {
                    assert_eq!(out as usize, 0x18);
                }
            }
            _ => {}
        }
    }
    for a in &agents {
        // Safety: live handles or NULL, each freed once.
        unsafe { tdt_agent_free(a.ptr) };
    }
});
