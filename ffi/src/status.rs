//! The one status enum, the conversion of core errors into it, and the per-thread text of
//! the last error.

use core::cell::RefCell;
use core::ffi::c_char;
use core::fmt::{self, Write as _};
use core::ptr;
use tdt_core::Error;
use tdt_core::snapshot::SnapshotError;

/// The result of every fallible function. The codes are stable: a code keeps its number
/// in every later version, and new codes get new numbers.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum tdt_status {
    /// Success.
    Ok = 0,
    /// A required pointer argument was NULL.
    NullPointer = 1,
    /// An argument was outside its documented range.
    InvalidParameter = 2,
    /// An array had the wrong length.
    LengthMismatch = 3,
    /// A floating-point input (state, reward, offset, weight) was NaN or infinite.
    NonFinite = 4,
    /// An action index was outside the task's actions.
    UnknownAction = 5,
    /// A call in the wrong phase of an episode (for example a step before
    /// `tdt_agent_start_episode`, or a domain step after the episode ended).
    EpisodeState = 6,
    /// A scaled tile-coding input was too large (|x · tilings| must be below 2^53).
    CoordinateOutOfRange = 7,
    /// A fixed-capacity table was full.
    TableFull = 8,
    /// An output buffer was too small; nothing was written.
    BufferTooSmall = 9,
    /// A snapshot (weight buffer or file) ends before its header says it does.
    SnapshotTruncated = 10,
    /// A snapshot is damaged: wrong magic, bytes after its end, or a checksum mismatch.
    SnapshotCorrupt = 11,
    /// A snapshot has a format version this build does not read.
    SnapshotUnsupportedVersion = 12,
    /// A snapshot's checksum is right but a field is out of range (shape, tile width,
    /// observation box, weight count, a non-finite weight, visit bits past the table).
    SnapshotInvalid = 13,
    /// A valid snapshot describes a Q-function of another shape than the agent's.
    SnapshotMismatch = 14,
    /// A file could not be read or written.
    IoError = 15,
    /// Memory for a table could not be allocated.
    OutOfMemory = 16,
    /// A pointer was not aligned for its type.
    MisalignedPointer = 17,
    /// A learning update would take a weight out of the finite range (a reward or value
    /// near `DBL_MAX`); it was refused and the agent is as it was before the call.
    WeightOverflow = 18,
    /// A recognition was asked of a source that holds nothing to decide it: the
    /// observation box of `in-source-bounds` or the visit map of `visited`
    /// (`tdt_transfer_set_reading`, `tdt_source_can_recognize`).
    RecognitionUnavailable = 19,
    /// An error the library did not expect (a new core error kind); see the last error.
    Internal = 98,
    /// A panic was caught at the boundary. The handles the call used may be in an
    /// inconsistent state: free them.
    Panic = 99,
}

/// Bytes of the per-thread last-error text, including its terminating NUL: a buffer of
/// this size always holds the text of `tdt_last_error_message`.
pub const TDT_MESSAGE_MAX: usize = 512;

impl tdt_status {
    /// The fixed description of a status.
    pub(crate) fn text(self) -> &'static str {
        match self {
            tdt_status::Ok => "success",
            tdt_status::NullPointer => "a required pointer argument was NULL",
            tdt_status::InvalidParameter => "an argument was outside its documented range",
            tdt_status::LengthMismatch => "an array had the wrong length",
            tdt_status::NonFinite => "a floating-point input was NaN or infinite",
            tdt_status::UnknownAction => "an action index was out of range",
            tdt_status::EpisodeState => "the call does not fit the episode's phase",
            tdt_status::CoordinateOutOfRange => "a scaled tile-coding input was too large",
            tdt_status::TableFull => "a fixed-capacity table was full",
            tdt_status::BufferTooSmall => "an output buffer was too small",
            tdt_status::SnapshotTruncated => "the snapshot is truncated",
            tdt_status::SnapshotCorrupt => "the snapshot is damaged",
            tdt_status::SnapshotUnsupportedVersion => {
                "the snapshot's format version is unsupported"
            }
            tdt_status::SnapshotInvalid => "a snapshot field is out of range",
            tdt_status::SnapshotMismatch => "the snapshot does not fit the agent's shape",
            tdt_status::IoError => "a file could not be read or written",
            tdt_status::OutOfMemory => "memory could not be allocated",
            tdt_status::MisalignedPointer => "a pointer was not aligned for its type",
            tdt_status::WeightOverflow => "the update would make a weight non-finite; refused",
            tdt_status::RecognitionUnavailable => {
                "the source holds no data for the recognition asked for"
            }
            tdt_status::Internal => "an unexpected internal error",
            tdt_status::Panic => "a panic was caught at the C boundary",
        }
    }

    /// The status with code `code`, if there is one.
    pub(crate) fn from_code(code: u32) -> Option<Self> {
        use tdt_status::*;
        const ALL: [tdt_status; 22] = [
            Ok,
            NullPointer,
            InvalidParameter,
            LengthMismatch,
            NonFinite,
            UnknownAction,
            EpisodeState,
            CoordinateOutOfRange,
            TableFull,
            BufferTooSmall,
            SnapshotTruncated,
            SnapshotCorrupt,
            SnapshotUnsupportedVersion,
            SnapshotInvalid,
            SnapshotMismatch,
            IoError,
            OutOfMemory,
            MisalignedPointer,
            WeightOverflow,
            RecognitionUnavailable,
            Internal,
            Panic,
        ];
        ALL.into_iter().find(|s| *s as u32 == code)
    }
}

/// A failed call: its status. The text has already gone to the last-error buffer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Fail(pub(crate) tdt_status);

impl Fail {
    /// A failure with `status` whose last-error text is `args`.
    pub(crate) fn new(status: tdt_status, args: fmt::Arguments<'_>) -> Self {
        set_last_error(args);
        Fail(status)
    }
}

impl From<Error> for Fail {
    fn from(e: Error) -> Self {
        let status = match e {
            Error::NonFinite { .. } => tdt_status::NonFinite,
            Error::CoordinateOutOfRange => tdt_status::CoordinateOutOfRange,
            Error::LengthMismatch { .. } => tdt_status::LengthMismatch,
            Error::UnknownAction { .. } => tdt_status::UnknownAction,
            Error::InvalidParameter { .. } => tdt_status::InvalidParameter,
            Error::TableFull => tdt_status::TableFull,
            Error::EpisodeState { .. } => tdt_status::EpisodeState,
            Error::WeightOverflow => tdt_status::WeightOverflow,
            _ => tdt_status::Internal,
        };
        Fail::new(status, format_args!("{e}"))
    }
}

impl From<SnapshotError> for Fail {
    fn from(e: SnapshotError) -> Self {
        let status = match e {
            SnapshotError::Truncated { .. } => tdt_status::SnapshotTruncated,
            SnapshotError::TrailingBytes
            | SnapshotError::BadMagic
            | SnapshotError::BadChecksum { .. } => tdt_status::SnapshotCorrupt,
            SnapshotError::UnsupportedVersion(_) => tdt_status::SnapshotUnsupportedVersion,
            SnapshotError::InvalidShape { .. }
            | SnapshotError::WeightCountMismatch { .. }
            | SnapshotError::NonFiniteWeight { .. }
            | SnapshotError::InvalidTileWidth { .. }
            | SnapshotError::InvalidObservationBox { .. } => tdt_status::SnapshotInvalid,
            SnapshotError::ShapeMismatch { .. } => tdt_status::SnapshotMismatch,
            SnapshotError::BufferTooSmall { .. } => tdt_status::BufferTooSmall,
            _ => tdt_status::Internal,
        };
        Fail::new(status, format_args!("{e}"))
    }
}

/// The last error's text on this thread: fixed storage, so it never allocates and needs
/// no destructor.
struct LastError {
    bytes: [u8; TDT_MESSAGE_MAX - 1],
    len: usize,
}

impl fmt::Write for LastError {
    /// Appends what fits and silently drops the rest (at a character boundary).
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let room = self.bytes.len() - self.len;
        let mut take = s.len().min(room);
        while !s.is_char_boundary(take) {
            take -= 1;
        }
        self.bytes[self.len..self.len + take].copy_from_slice(&s.as_bytes()[..take]);
        self.len += take;
        Ok(())
    }
}

thread_local! {
    static LAST_ERROR: RefCell<LastError> = const {
        RefCell::new(LastError { bytes: [0; TDT_MESSAGE_MAX - 1], len: 0 })
    };
}

/// Replaces this thread's last-error text.
pub(crate) fn set_last_error(args: fmt::Arguments<'_>) {
    LAST_ERROR.with(|cell| {
        if let Ok(mut last) = cell.try_borrow_mut() {
            last.len = 0;
            let _ = last.write_fmt(args);
        }
    });
}

/// Copies `text` and a NUL into `buf` (capacity `len`), writing `*out_len` (if not NULL)
/// with the text's length in bytes. Nothing is written unless it all fits.
///
/// # Safety
/// `buf` must be valid for `len` bytes of writes (NULL is `TDT_STATUS_NULL_POINTER`);
/// `out_len` NULL (not wanted) or valid for one write.
unsafe fn copy_text(text: &[u8], buf: *mut c_char, len: usize, out_len: *mut usize) -> tdt_status {
    if buf.is_null() {
        return tdt_status::NullPointer;
    }
    if !out_len.is_null() && !out_len.is_aligned() {
        return tdt_status::MisalignedPointer;
    }
    if text.len() >= len {
        return tdt_status::BufferTooSmall;
    }
    // Safety: `buf` is valid for `len > text.len()` bytes (the caller's promise), and `text`
    // is our own storage, so the regions do not overlap.
    unsafe {
        ptr::copy_nonoverlapping(text.as_ptr(), buf.cast::<u8>(), text.len());
        buf.add(text.len()).write(0);
    }
    if !out_len.is_null() {
        // Safety: checked non-NULL and aligned above; the caller promises it is valid.
        unsafe { out_len.write(text.len()) };
    }
    tdt_status::Ok
}

/// Copies the fixed description of status code `status` into `buf` as a NUL-terminated
/// string and stores its length (without the NUL) in `*out_len` when `out_len` is not
/// NULL.
///
/// Returns `TDT_STATUS_OK`; `TDT_STATUS_NULL_POINTER` for a NULL `buf`;
/// `TDT_STATUS_BUFFER_TOO_SMALL` (nothing written) when `len` is not more than the text;
/// `TDT_STATUS_INVALID_PARAMETER` for a code that is no status. Does not change the last
/// error.
///
/// # Safety
/// `buf` must be valid for `len` bytes of writes (NULL is `TDT_STATUS_NULL_POINTER`), and
/// `out_len` NULL (not wanted) or valid for one write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_status_message(
    status: u32,
    buf: *mut c_char,
    len: usize,
    out_len: *mut usize,
) -> tdt_status {
    std::panic::catch_unwind(|| match tdt_status::from_code(status) {
        // Safety: the caller's promises are passed on unchanged.
        Some(s) => unsafe { copy_text(s.text().as_bytes(), buf, len, out_len) },
        None => tdt_status::InvalidParameter,
    })
    .unwrap_or(tdt_status::Panic)
}

/// Copies the text of the last error on the calling thread (empty if none) into `buf`
/// as a NUL-terminated UTF-8 string, and stores its length (without the NUL) in
/// `*out_len` when `out_len` is not NULL. Every failing call replaces the text; a
/// successful call leaves it alone (like `errno`). A buffer of `TDT_MESSAGE_MAX` bytes
/// always suffices.
///
/// Returns `TDT_STATUS_OK`; `TDT_STATUS_NULL_POINTER` for a NULL `buf`;
/// `TDT_STATUS_BUFFER_TOO_SMALL` (nothing written) when the text does not fit. Does not
/// change the last error.
///
/// # Safety
/// `buf` must be valid for `len` bytes of writes (NULL is `TDT_STATUS_NULL_POINTER`), and
/// `out_len` NULL (not wanted) or valid for one write.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn tdt_last_error_message(
    buf: *mut c_char,
    len: usize,
    out_len: *mut usize,
) -> tdt_status {
    std::panic::catch_unwind(|| {
        LAST_ERROR.with(|cell| match cell.try_borrow() {
            // Safety: the caller's promises are passed on unchanged.
            Ok(last) => unsafe { copy_text(&last.bytes[..last.len], buf, len, out_len) },
            Err(_) => tdt_status::Internal,
        })
    })
    .unwrap_or(tdt_status::Panic)
}
