//! Q-function snapshots on disk: atomic writes and typed errors around the core's
//! [`td_transfer::snapshot`] format.
//!
//! [`save_q`] encodes a Q-function and replaces the file with [`write_atomic`], so a reader
//! sees either the old snapshot or the new one, never a half-written file; [`load_q`]
//! reads a file and validates every byte before it returns weights. [`save_q_with`] and
//! [`load_q_with`] do the same with a source's [`Extras`] (its observation box and visit
//! bitmap, format version 2).

use std::ffi::OsString;
use std::fmt;
use std::fs::{self, File};
use std::io::{self, Write};
use std::path::Path;

use td_transfer::qfunction::QMeta;
use td_transfer::recognition::ObservationBox;
use td_transfer::snapshot::{
    self, Extras, SnapshotError, decode_info, decode_meta, decode_observation_box, decode_visits,
    decode_weights, encoded_len_with,
};

/// Why a snapshot file could not be saved or loaded.
#[derive(Debug)]
#[non_exhaustive]
pub enum SnapshotFileError {
    /// Reading, writing, syncing or renaming the file failed.
    Io(io::Error),
    /// The Q-function could not be encoded, or the file's bytes are not a valid snapshot.
    Snapshot(SnapshotError),
}

impl fmt::Display for SnapshotFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SnapshotFileError::Io(_) => f.write_str("snapshot file I/O failed"),
            SnapshotFileError::Snapshot(_) => f.write_str("invalid Q-function snapshot"),
        }
    }
}

impl std::error::Error for SnapshotFileError {
    /// The wrapped [`io::Error`] or [`SnapshotError`], which says what went wrong.
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            SnapshotFileError::Io(e) => Some(e),
            SnapshotFileError::Snapshot(e) => Some(e),
        }
    }
}

impl From<io::Error> for SnapshotFileError {
    fn from(e: io::Error) -> Self {
        SnapshotFileError::Io(e)
    }
}

impl From<SnapshotError> for SnapshotFileError {
    fn from(e: SnapshotError) -> Self {
        SnapshotFileError::Snapshot(e)
    }
}

/// Replaces the file at `path` with `bytes` atomically: the bytes go to a new temporary
/// file `.{file_name}.tmp-XXXXXX` (six random letters and digits) in the same directory,
/// which is flushed to disk (`fsync`) and then renamed over `path`. Other processes see
/// the old contents or the new ones, never a mixture, and a crash leaves `path` as it
/// was. The temporary file comes from [`tempfile::Builder`]: created with `O_EXCL`, so an
/// existing file or a planted symbolic link under its name is never opened, and on Unix
/// with mode `0o666` less the umask, so the saved file has the permissions of any other
/// file the process creates (tempfile's own default is `0o600`).
///
/// On Unix the directory is synced after the rename as well, so the new name itself
/// survives a crash.
///
/// # Leftovers
/// A process that dies mid-save (killed, out of power) leaves its temporary file behind:
/// `.{file_name}.tmp-XXXXXX`, a prefix of the new bytes. It is never mistaken for the
/// snapshot and never collides with a later save's temporary file (a fresh random name
/// each time), but nothing removes it: a save cannot tell a dead writer's temporary file
/// from a live one's. Remove `.{file_name}.tmp-*` by hand when no save of `path` runs.
///
/// # Errors
/// The [`io::Error`] of whichever step failed; [`io::ErrorKind::InvalidInput`] if `path`
/// has no file name. If the failure comes before the rename, the temporary file is
/// removed and `path` is unchanged; if syncing the directory fails, `path` already holds
/// the new bytes.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    write_atomic_with_fault(path, bytes, None)
}

/// A failure injected into [`write_atomic_with_fault`], for tests of what a failed or
/// interrupted save leaves behind. Not part of the stable API.
#[doc(hidden)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SaveFault {
    /// The write fails (as on a full disk) once `after` bytes are in the temporary file.
    WriteError {
        /// Bytes written before the failure.
        after: usize,
    },
    /// Syncing the complete temporary file fails.
    SyncError,
    /// The rename fails after the temporary file was written and synced.
    RenameError,
    /// The process dies (`std::process::abort`) once `after` bytes are in the temporary
    /// file and flushed to it: no clean-up code runs, as after `kill -9`.
    Crash {
        /// Bytes written before the crash.
        after: usize,
    },
    /// The process dies just before the rename, the temporary file complete and synced.
    CrashBeforeRename,
}

fn injected(what: &str) -> io::Error {
    io::Error::other(format!("injected failure: {what}"))
}

/// [`write_atomic`] with an optional injected failure (see [`SaveFault`]); `None` is
/// exactly [`write_atomic`]. Not part of the stable API.
///
/// # Errors
/// Those of [`write_atomic`], and the injected one.
#[doc(hidden)]
pub fn write_atomic_with_fault(
    path: &Path,
    bytes: &[u8],
    fault: Option<SaveFault>,
) -> io::Result<()> {
    let file_name = path.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{} has no file name", path.display()),
        )
    })?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut prefix = OsString::from(".");
    prefix.push(file_name);
    prefix.push(".tmp-");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix);
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    // Every early return drops `tmp`, which removes the temporary file.
    let mut tmp = builder.tempfile_in(dir)?;
    write_and_sync(tmp.as_file_mut(), bytes, fault)?;
    match fault {
        Some(SaveFault::RenameError) => return Err(injected("rename")),
        Some(SaveFault::CrashBeforeRename) => std::process::abort(),
        _ => {}
    }
    tmp.persist(path).map_err(|e| e.error)?;
    #[cfg(unix)]
    File::open(dir)?.sync_all()?;
    Ok(())
}

fn write_and_sync(file: &mut File, bytes: &[u8], fault: Option<SaveFault>) -> io::Result<()> {
    match fault {
        Some(SaveFault::WriteError { after }) => {
            file.write_all(&bytes[..after.min(bytes.len())])?;
            return Err(injected("write"));
        }
        Some(SaveFault::Crash { after }) => {
            file.write_all(&bytes[..after.min(bytes.len())])?;
            file.sync_all()?;
            std::process::abort();
        }
        _ => {}
    }
    file.write_all(bytes)?;
    if fault == Some(SaveFault::SyncError) {
        return Err(injected("sync"));
    }
    file.sync_all()
}

/// Saves a Q-function of shape `meta` with `weights` (`meta.num_weights()` of them) to
/// `path` in the snapshot format, replacing the file atomically ([`write_atomic`]).
///
/// # Errors
/// [`SnapshotFileError::Snapshot`] with the errors of [`snapshot::encode`] (an invalid
/// `meta`, the wrong number of weights, a NaN or infinite weight), checked before the
/// file is touched; [`SnapshotFileError::Io`] with the errors of [`write_atomic`].
pub fn save_q(path: &Path, meta: &QMeta, weights: &[f64]) -> Result<(), SnapshotFileError> {
    save_q_with(path, meta, weights, Extras::NONE)
}

/// [`save_q`] with `extras`: a version-2 snapshot when an observation box or a visit
/// bitmap is given ([`snapshot::encode_with`]), version 1 otherwise.
///
/// # Errors
/// Those of [`save_q`], and of [`snapshot::encode_with`] for extras that do not fit
/// `meta`, checked before the file is touched.
pub fn save_q_with(
    path: &Path,
    meta: &QMeta,
    weights: &[f64],
    extras: Extras<'_>,
) -> Result<(), SnapshotFileError> {
    // Validate first: encoded_len_with of an invalid meta is only a saturated bound.
    snapshot::check_meta(meta)?;
    let mut bytes = vec![0u8; encoded_len_with(meta, extras)];
    let len = snapshot::encode_with(meta, weights, extras, &mut bytes)?;
    bytes.truncate(len);
    write_atomic(path, &bytes)?;
    Ok(())
}

/// Loads the snapshot at `path`: its shape and its `meta.num_weights()` weights, bit for
/// bit as saved.
///
/// # Errors
/// [`SnapshotFileError::Io`] if the file cannot be read (for a missing file its kind is
/// [`io::ErrorKind::NotFound`]); [`SnapshotFileError::Snapshot`] with the errors of
/// [`decode_meta`] if its bytes are not a valid snapshot.
pub fn load_q(path: &Path) -> Result<(QMeta, Vec<f64>), SnapshotFileError> {
    let bytes = fs::read(path)?;
    let meta = decode_meta(&bytes)?;
    let mut weights = vec![0.0; meta.num_weights()];
    let meta = decode_weights(&bytes, &mut weights)?;
    Ok((meta, weights))
}

/// A snapshot file's contents with its extras ([`load_q_with`]).
#[derive(Debug, Clone, PartialEq)]
pub struct LoadedQ {
    /// The Q-function's shape.
    pub meta: QMeta,
    /// Its `meta.num_weights()` weights, bit for bit as saved.
    pub weights: Vec<f64>,
    /// The source task's observation box, if the file stores one.
    pub observation_box: Option<ObservationBox>,
    /// The visit bitmap (`ceil(meta.num_weights() / 8)` bytes, the bytes of a
    /// [`td_transfer::recognition::VisitMap`]), if the file stores one.
    pub visits: Option<Vec<u8>>,
}

/// Loads the snapshot at `path`, of either format version, with its extras.
///
/// # Errors
/// Those of [`load_q`].
pub fn load_q_with(path: &Path) -> Result<LoadedQ, SnapshotFileError> {
    let bytes = fs::read(path)?;
    let info = decode_info(&bytes)?;
    let mut weights = vec![0.0; info.meta.num_weights()];
    let meta = decode_weights(&bytes, &mut weights)?;
    let observation_box = decode_observation_box(&bytes)?;
    let visits = if info.has_visits {
        let mut v = vec![0u8; snapshot::visits_len(&meta)];
        decode_visits(&bytes, &mut v)?;
        Some(v)
    } else {
        None
    };
    Ok(LoadedQ {
        meta,
        weights,
        observation_box,
        visits,
    })
}
