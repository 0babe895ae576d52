//! Tests of the C functions, called as C calls them: raw pointers, NULLs, lengths.

mod bad_input;
mod files;
mod framework;
mod header_docs;
mod keepaway;
mod perception;
mod readings;
mod safe_save;
mod same_numbers;
mod weight_overflow;

use crate::agent::*;
use crate::mountain_car::*;
use crate::status::*;
use crate::tiles::*;
use crate::transfer::*;
use crate::{TDT_VERSION_MAJOR, TDT_VERSION_MINOR, TDT_VERSION_PATCH};
use core::ptr;

#[test]
fn constants_match_the_core() {
    assert_eq!(TDT_MAX_ACTIONS, tdt_core::sarsa::MAX_ACTIONS);
    assert_eq!(TDT_MAX_INPUTS, tdt_core::qfunction::MAX_INPUTS);
    assert_eq!(TDT_MAX_COORDINATES, tdt_core::tiles::MAX_COORDINATES);
    assert_eq!(TDT_MAX_MAPPINGS, tdt_core::transfer::MAX_MAPPINGS);
    assert_eq!(
        TDT_MC_PAPER_MAX_STEPS,
        tdt_core::mountain_car::PAPER_MAX_STEPS
    );
    assert_eq!(
        TDT_MC_POSITION_TILE_WIDTH,
        tdt_core::mountain_car::POSITION_TILE_WIDTH
    );
    assert_eq!(
        TDT_MC_VELOCITY_TILE_WIDTH,
        tdt_core::mountain_car::VELOCITY_TILE_WIDTH
    );
    assert_eq!(
        TDT_TRACE_CAPACITY,
        td_transfer_lab::mountain_car::run::TRACE_CAP
    );
}

#[test]
fn header_version_macros_match_cargo_toml() {
    let header = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../include/td_transfer.h"
    ))
    .expect("include/td_transfer.h is committed");
    let mac = |name: &str| -> String {
        let prefix = format!("#define {name} ");
        let line = header
            .lines()
            .find(|l| l.starts_with(&prefix))
            .unwrap_or_else(|| panic!("{name} is not defined in the header"));
        line[prefix.len()..].trim().to_string()
    };
    let from_header = format!(
        "{}.{}.{}",
        mac("TDT_VERSION_MAJOR"),
        mac("TDT_VERSION_MINOR"),
        mac("TDT_VERSION_PATCH")
    );
    assert_eq!(from_header, env!("CARGO_PKG_VERSION"));
    let rust = format!("{TDT_VERSION_MAJOR}.{TDT_VERSION_MINOR}.{TDT_VERSION_PATCH}");
    assert_eq!(rust, env!("CARGO_PKG_VERSION"));
    // Safety: tdt_version returns a static NUL-terminated string.
    let v = unsafe { core::ffi::CStr::from_ptr(crate::tdt_version()) };
    assert_eq!(v.to_str(), Ok(env!("CARGO_PKG_VERSION")));
}

/// The last error's text on this thread.
fn last_error() -> String {
    let mut buf = [0 as core::ffi::c_char; TDT_MESSAGE_MAX];
    let mut len = 0usize;
    // Safety: a valid buffer of its length and a valid out-parameter.
    let s = unsafe { tdt_last_error_message(buf.as_mut_ptr(), buf.len(), &mut len) };
    assert_eq!(s, tdt_status::Ok);
    let bytes: Vec<u8> = buf[..len].iter().map(|&c| c as u8).collect();
    String::from_utf8(bytes).expect("UTF-8")
}

/// A paper-style agent (Mountain Car settings) with `actions` actions and a small table.
fn agent(actions: u32, bits: u32, seed: u64) -> *mut tdt_agent {
    let mut config = core::mem::MaybeUninit::<tdt_sarsa_config>::uninit();
    // Safety: a valid out-parameter.
    let s = unsafe { tdt_sarsa_config_init(actions, 14, config.as_mut_ptr()) };
    assert_eq!(s, tdt_status::Ok);
    // Safety: written by the successful call.
    let mut config = unsafe { config.assume_init() };
    config.table_bits = bits;
    config.seed = seed;
    let mut out = ptr::null_mut();
    // Safety: valid pointers.
    let s = unsafe { tdt_agent_new(&config, &mut out) };
    assert_eq!(s, tdt_status::Ok, "{}", last_error());
    out
}

fn mountain_car(dims: u32) -> *mut tdt_mountain_car {
    let mut out = ptr::null_mut();
    // Safety: a valid out-parameter.
    let s = unsafe { tdt_mountain_car_new(dims, TDT_MC_PAPER_MAX_STEPS, &mut out) };
    assert_eq!(s, tdt_status::Ok);
    out
}

/// The seven-mapping pool of the paper as a C host describes it (`examples/c` has the
/// same table).
struct CPool {
    from: [[u32; 2]; 7],
    to: [[i32; 5]; 7],
}

impl CPool {
    fn paper() -> Self {
        const U: i32 = TDT_UNMAPPED;
        // MC3D state [x, y, vx, vy]; actions Neutral, West, East, South, North.
        // MC2D state [x, vx]; actions Left 0, Neutral 1, Right 2.
        Self {
            from: [[0, 2], [1, 3], [0, 3], [1, 2], [2, 0], [0, 2], [3, 0]],
            to: [
                [1, 0, 2, U, U],
                [1, U, U, 0, 2],
                [1, 0, 2, U, U],
                [1, U, U, 0, 2],
                [1, 0, 2, U, U],
                [0, 2, 1, U, U],
                [2, 1, U, U, 0],
            ],
        }
    }

    fn mappings(&self) -> Vec<tdt_index_mapping> {
        self.from
            .iter()
            .zip(&self.to)
            .map(|(f, t)| tdt_index_mapping {
                state_from: f.as_ptr(),
                state_from_len: f.len(),
                action_to: t.as_ptr(),
                action_to_len: t.len(),
            })
            .collect()
    }
}

#[test]
fn the_c_pool_is_the_cores_mapping_pool() {
    let pool = CPool::paper();
    let core_pool = tdt_core::mountain_car::mapping_pool();
    for (m, expected) in pool.mappings().iter().zip(&core_pool) {
        // Safety: the arrays live in `pool`.
        let got = unsafe { crate::transfer::mapping(m, 4, 3) }.expect("valid mapping");
        assert_eq!(&got, expected);
    }
}

#[test]
fn tile_coordinates_and_indices_match_the_core() {
    let floats = [
        -0.6 / TDT_MC_POSITION_TILE_WIDTH,
        0.01 / TDT_MC_VELOCITY_TILE_WIDTH,
    ];
    let ints = [2i64];
    let mut expected = Vec::new();
    tdt_core::tiles::for_each_tiling(14, &floats, &ints, |_, c| {
        expected.push(c.to_vec());
        Ok(())
    })
    .expect("valid input");
    for (t, want) in expected.iter().enumerate() {
        let mut out = [0i64; TDT_MAX_COORDINATES];
        let mut len = 0;
        // Safety: valid arrays and out-parameter.
        let s = unsafe {
            tdt_tiling_coordinates(
                14,
                t as u32,
                floats.as_ptr(),
                2,
                ints.as_ptr(),
                1,
                out.as_mut_ptr(),
                out.len(),
                &mut len,
            )
        };
        assert_eq!(s, tdt_status::Ok);
        assert_eq!(&out[..len], &want[..]);
    }
    let mut hashed = [0u32; 14];
    // Safety: valid arrays.
    let s = unsafe {
        tdt_tiles_hashed(
            20,
            14,
            floats.as_ptr(),
            2,
            ints.as_ptr(),
            1,
            hashed.as_mut_ptr(),
            14,
        )
    };
    assert_eq!(s, tdt_status::Ok);
    let mut want = [0u32; 14];
    tdt_core::tiles::JointTiling::new(14)
        .and_then(|j| {
            j.tiles(
                &mut tdt_core::tiles::HashedTiles::new(20)?,
                &floats,
                &ints,
                &mut want,
            )
        })
        .expect("valid input");
    assert_eq!(hashed, want);
    let mut index = 0;
    // Safety: valid arrays and out-parameter.
    let s = unsafe { tdt_tile_index(20, expected[3].as_ptr(), expected[3].len(), &mut index) };
    assert_eq!(s, tdt_status::Ok);
    assert_eq!(index, want[3]);
}

#[test]
fn status_messages_are_copied_and_unknown_codes_rejected() {
    let mut buf = [0 as core::ffi::c_char; 64];
    let mut len = 0;
    // Safety: a valid buffer and out-parameter.
    let s = unsafe { tdt_status_message(1, buf.as_mut_ptr(), buf.len(), &mut len) };
    assert_eq!(s, tdt_status::Ok);
    assert_eq!(len, "a required pointer argument was NULL".len());
    assert_eq!(buf[len], 0);
    // Safety: as above.
    let s = unsafe { tdt_status_message(7777, buf.as_mut_ptr(), buf.len(), ptr::null_mut()) };
    assert_eq!(s, tdt_status::InvalidParameter);
    let mut small = [1 as core::ffi::c_char; 4];
    // Safety: as above.
    let s = unsafe { tdt_status_message(0, small.as_mut_ptr(), small.len(), &mut len) };
    assert_eq!(s, tdt_status::BufferTooSmall);
    assert_eq!(small, [1; 4], "nothing written");
    for code in 0..200 {
        if let Some(status) = tdt_status::from_code(code) {
            assert_eq!(status as u32, code);
        }
    }
}
