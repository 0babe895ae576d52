//! # td-transfer-ffi
//!
//! The C ABI of td-transfer (Value-Addition transfer for Sarsa(λ) over tile coding,
//! Fachantidis, Partalas, Taylor & Vlahavas, SETN 2014). The header
//! `include/td_transfer.h` is generated from this crate by cbindgen; `ffi/README.md`
//! shows how to compile and link against `libtd_transfer`.
//!
//! Conventions of every function:
//! - opaque handles (`tdt_agent`, `tdt_source`, `tdt_transfer`, `tdt_mountain_car`,
//!   `tdt_keepaway`, `tdt_keepaway_transfer`) are made by a `_new` (or `_from_*`)
//!   function and released by `_free`, and `_free(NULL)` does nothing;
//! - every fallible function returns a [`status::tdt_status`]; a required pointer that is
//!   NULL gives `TDT_STATUS_NULL_POINTER`, an array may be NULL only when its length is 0;
//! - a panic never crosses into C: it becomes `TDT_STATUS_PANIC`;
//! - out-parameters (and output arrays) are written only on success, and a failed call
//!   leaves every handle as it was;
//! - the text of the last error on the calling thread is copied into a caller's buffer by
//!   `tdt_last_error_message`; no allocation crosses the boundary;
//! - values C may get wrong (actions, methods, layouts, status codes) are plain integers.

// C names (`tdt_agent`, `tdt_status`) so that the header reads as C.
#![allow(non_camel_case_types)]

pub mod agent;
mod boundary;
mod io;
pub mod keepaway;
pub mod mountain_car;
pub mod status;
pub mod tiles;
pub mod transfer;

#[cfg(test)]
mod tests;

/// Major version of the library (matches `Cargo.toml`; a test checks the header).
pub const TDT_VERSION_MAJOR: u32 = 0;
/// Minor version of the library.
pub const TDT_VERSION_MINOR: u32 = 1;
/// Patch version of the library.
pub const TDT_VERSION_PATCH: u32 = 0;

/// The library's version as a static NUL-terminated string, for example `"0.1.0"`. The
/// caller must not free it.
#[unsafe(no_mangle)]
pub extern "C" fn tdt_version() -> *const core::ffi::c_char {
    concat!(env!("CARGO_PKG_VERSION"), "\0").as_ptr().cast()
}
