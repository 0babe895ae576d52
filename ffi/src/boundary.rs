//! The checks every exported function makes: the panic boundary, NULL and alignment
//! checks, and the conversion of raw pointers into references and slices.

use crate::status::{Fail, set_last_error, tdt_status};
use core::ffi::{CStr, c_char};
use core::ptr::NonNull;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;

/// Runs `body` behind a panic boundary and turns its outcome into a status.
pub(crate) fn guard(body: impl FnOnce() -> Result<(), Fail>) -> tdt_status {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => tdt_status::Ok,
        Ok(Err(Fail(status))) => status,
        Err(_) => {
            set_last_error(format_args!("a panic was caught at the C boundary"));
            tdt_status::Panic
        }
    }
}

/// Drops a boxed handle behind a panic boundary; NULL does nothing.
///
/// # Safety
/// `ptr` must be NULL or a pointer returned by this library's `_new` for `T` that was not
/// freed yet.
pub(crate) unsafe fn free_handle<T>(ptr: *mut T) {
    if ptr.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // Safety: `ptr` came from `Box::into_raw` in a `_new` function and is freed once
        // (the caller's promise).
        drop(unsafe { Box::from_raw(ptr) });
    }));
}

/// Hands a new handle to C.
pub(crate) fn into_handle<T>(value: T) -> *mut T {
    Box::into_raw(Box::new(value))
}

fn null(what: &str) -> Fail {
    Fail::new(tdt_status::NullPointer, format_args!("`{what}` is NULL"))
}

fn check_ptr<T>(what: &str, ptr: *const T) -> Result<(), Fail> {
    if ptr.is_null() {
        Err(null(what))
    } else if !ptr.is_aligned() {
        Err(Fail::new(
            tdt_status::MisalignedPointer,
            format_args!("`{what}` is not aligned for its type"),
        ))
    } else {
        Ok(())
    }
}

fn check_len<T>(what: &str, len: usize) -> Result<(), Fail> {
    if len.saturating_mul(size_of::<T>().max(1)) > isize::MAX as usize {
        Err(Fail::new(
            tdt_status::InvalidParameter,
            format_args!("`{what}` has an impossible length {len}"),
        ))
    } else {
        Ok(())
    }
}

/// A handle as a shared reference.
///
/// # Safety
/// `ptr` must be NULL or a live handle of type `T` not mutated during `'a`.
pub(crate) unsafe fn handle<'a, T>(what: &str, ptr: *const T) -> Result<&'a T, Fail> {
    check_ptr(what, ptr)?;
    // Safety: non-NULL and aligned (checked), live and unaliased by a writer (the caller's
    // promise).
    Ok(unsafe { &*ptr })
}

/// A handle as a unique reference.
///
/// # Safety
/// `ptr` must be NULL or a live handle of type `T` not otherwise accessed during `'a`.
pub(crate) unsafe fn handle_mut<'a, T>(what: &str, ptr: *mut T) -> Result<&'a mut T, Fail> {
    check_ptr(what, ptr)?;
    // Safety: non-NULL and aligned (checked), live and not otherwise accessed (the
    // caller's promise).
    Ok(unsafe { &mut *ptr })
}

/// An optional handle: NULL gives `None`.
///
/// # Safety
/// As [`handle_mut`].
pub(crate) unsafe fn optional_handle_mut<'a, T>(
    what: &str,
    ptr: *mut T,
) -> Result<Option<&'a mut T>, Fail> {
    if ptr.is_null() {
        Ok(None)
    } else {
        // Safety: the caller's promise is passed on.
        unsafe { handle_mut(what, ptr) }.map(Some)
    }
}

/// `len` elements at `ptr` as a slice; NULL is allowed only for `len == 0`.
///
/// # Safety
/// For `len > 0`, `ptr` must be valid for `len` reads of `T` during `'a`, not written
/// meanwhile.
pub(crate) unsafe fn input<'a, T>(what: &str, ptr: *const T, len: usize) -> Result<&'a [T], Fail> {
    if len == 0 {
        return Ok(&[]);
    }
    check_ptr(what, ptr)?;
    check_len::<T>(what, len)?;
    // Safety: non-NULL, aligned, a length that fits `isize` (checked) and valid for `len`
    // reads (the caller's promise).
    Ok(unsafe { core::slice::from_raw_parts(ptr, len) })
}

/// An optional input array: NULL gives `None` (and `len` is ignored).
///
/// # Safety
/// As [`input`].
pub(crate) unsafe fn optional_input<'a, T>(
    what: &str,
    ptr: *const T,
    len: usize,
) -> Result<Option<&'a [T]>, Fail> {
    if ptr.is_null() {
        Ok(None)
    } else {
        // Safety: the caller's promise is passed on.
        unsafe { input(what, ptr, len) }.map(Some)
    }
}

/// `len` elements at `ptr` as a mutable slice; NULL is allowed only for `len == 0`.
///
/// # Safety
/// For `len > 0`, `ptr` must be valid for `len` reads and writes of `T` during `'a` and not
/// overlap any other argument.
pub(crate) unsafe fn output<'a, T>(
    what: &str,
    ptr: *mut T,
    len: usize,
) -> Result<&'a mut [T], Fail> {
    if len == 0 {
        return Ok(&mut []);
    }
    check_ptr(what, ptr)?;
    check_len::<T>(what, len)?;
    // Safety: non-NULL, aligned, a length that fits `isize` (checked) and valid for `len`
    // writes without overlap (the caller's promise).
    Ok(unsafe { core::slice::from_raw_parts_mut(ptr, len) })
}

/// An out-parameter, checked now and written (with [`Out::set`]) only on success.
#[derive(Debug)]
pub(crate) struct Out<T>(NonNull<T>);

impl<T> Out<T> {
    /// Checks `ptr`.
    pub(crate) fn new(what: &str, ptr: *mut T) -> Result<Self, Fail> {
        check_ptr(what, ptr)?;
        NonNull::new(ptr).map(Out).ok_or_else(|| null(what))
    }

    /// Writes the value.
    ///
    /// # Safety
    /// The pointer given to [`Out::new`] must be valid for one write of `T`.
    pub(crate) unsafe fn set(self, value: T) {
        // Safety: non-NULL and aligned (checked in `new`), valid (the caller's promise);
        // `write` does not drop the old value, which C may not have initialised.
        unsafe { self.0.as_ptr().write(value) };
    }
}

/// A NUL-terminated C string as UTF-8 text.
///
/// # Safety
/// `text` must be NULL or a NUL-terminated string that lives for `'a`.
pub(crate) unsafe fn text<'a>(what: &str, text: *const c_char) -> Result<&'a str, Fail> {
    if text.is_null() {
        return Err(null(what));
    }
    // Safety: non-NULL and NUL-terminated (the caller's promise).
    let bytes = unsafe { CStr::from_ptr(text) }.to_bytes();
    core::str::from_utf8(bytes).map_err(|_| {
        Fail::new(
            tdt_status::InvalidParameter,
            format_args!("`{what}` is not UTF-8"),
        )
    })
}

/// A NUL-terminated path.
///
/// # Safety
/// `path` must be NULL or point to a NUL-terminated string.
pub(crate) unsafe fn path(what: &str, path: *const c_char) -> Result<PathBuf, Fail> {
    if path.is_null() {
        return Err(null(what));
    }
    // Safety: non-NULL and NUL-terminated (the caller's promise).
    let bytes = unsafe { CStr::from_ptr(path) }.to_bytes();
    if bytes.is_empty() {
        return Err(Fail::new(
            tdt_status::InvalidParameter,
            format_args!("`{what}` is empty"),
        ));
    }
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        Ok(PathBuf::from(std::ffi::OsStr::from_bytes(bytes)))
    }
    #[cfg(not(unix))]
    {
        match core::str::from_utf8(bytes) {
            Ok(s) => Ok(PathBuf::from(s)),
            Err(_) => Err(Fail::new(
                tdt_status::InvalidParameter,
                format_args!("`{what}` is not UTF-8"),
            )),
        }
    }
}

/// A `u32` index as `usize` (lossless on every supported target).
pub(crate) fn index(value: u32) -> usize {
    value as usize
}

/// A vector of `len` copies of `value`, or `TDT_STATUS_OUT_OF_MEMORY`.
pub(crate) fn try_vec<T: Clone>(what: &str, value: T, len: usize) -> Result<Vec<T>, Fail> {
    let mut v = Vec::new();
    if v.try_reserve_exact(len).is_err() {
        return Err(Fail::new(
            tdt_status::OutOfMemory,
            format_args!("cannot allocate {len} entries for {what}"),
        ));
    }
    v.resize(len, value);
    Ok(v)
}
