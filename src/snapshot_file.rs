//! Q-function snapshots on disk: atomic writes and typed errors around the core's
//! [`td_transfer::snapshot`] format.
//!
//! [`save_q`] encodes a Q-function and replaces the file with [`write_atomic`], so a reader
//! sees either the old snapshot or the new one, never a half-written file; [`load_q`]
//! reads a file and validates every byte before it returns weights.

use std::ffi::OsString;
use std::fmt;
use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use td_transfer::qfunction::{MAX_INPUTS, QMeta, TileLayout};
use td_transfer::snapshot::{self, SnapshotError, decode_meta, decode_weights, encoded_len};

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

/// Distinguishes the temporary files of concurrent writers within one process.
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// How often [`write_atomic`] tries another temporary name when one already exists.
const TEMP_ATTEMPTS: u32 = 16;

/// Replaces the file at `path` with `bytes` atomically: the bytes go to a new temporary
/// file `.{file_name}.tmp-{pid}-{counter}` in the same directory, which is flushed to
/// disk (`fsync`) and then renamed over `path`. Other processes see the old contents or
/// the new ones, never a mixture, and a crash leaves `path` as it was.
///
/// On Unix the directory is synced after the rename as well, so the new name itself
/// survives a crash.
///
/// # Leftovers
/// A process that dies mid-save (killed, out of power) leaves its temporary file behind:
/// `.{file_name}.tmp-{pid}-{counter}`, a prefix of the new bytes. It is never mistaken for
/// the snapshot, and the next successful save of the same `path` removes every such file
/// whose process `pid` no longer runs (on Linux, where `/proc` tells; elsewhere they stay
/// until removed by hand). Temporary files of live writers are left alone.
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
    let (tmp_path, file) = create_temp(dir, file_name)?;
    let written = write_and_sync(file, bytes, fault).and_then(|()| {
        match fault {
            Some(SaveFault::RenameError) => return Err(injected("rename")),
            Some(SaveFault::CrashBeforeRename) => std::process::abort(),
            _ => {}
        }
        fs::rename(&tmp_path, path)
    });
    if let Err(e) = written {
        // The original error matters more than a failed clean-up.
        let _ = fs::remove_file(&tmp_path);
        return Err(e);
    }
    remove_stale_temps(dir, file_name);
    sync_dir(dir)
}

/// Creates a fresh temporary file next to the target, never reusing an existing one.
/// `create_new` (`O_EXCL`) also refuses a symbolic link planted under the chosen name.
fn create_temp(dir: &Path, file_name: &std::ffi::OsStr) -> io::Result<(PathBuf, File)> {
    let pid = std::process::id();
    let mut last_err = None;
    for _ in 0..TEMP_ATTEMPTS {
        let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
        let mut name = temp_prefix(file_name);
        name.push(format!("{pid}-{n}"));
        let tmp_path = dir.join(name);
        match OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp_path)
        {
            Ok(file) => return Ok((tmp_path, file)),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last_err = Some(e),
            Err(e) => return Err(e),
        }
    }
    Err(last_err.unwrap_or_else(|| io::Error::from(io::ErrorKind::AlreadyExists)))
}

/// `.{file_name}.tmp-`: what every temporary file of `file_name` starts with.
fn temp_prefix(file_name: &std::ffi::OsStr) -> OsString {
    let mut name = OsString::from(".");
    name.push(file_name);
    name.push(".tmp-");
    name
}

fn write_and_sync(mut file: File, bytes: &[u8], fault: Option<SaveFault>) -> io::Result<()> {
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

/// Removes the temporary files of `file_name` in `dir` left by processes that died
/// mid-save. Best effort: errors are ignored, and nothing is removed where process
/// liveness cannot be told.
fn remove_stale_temps(dir: &Path, file_name: &std::ffi::OsStr) {
    let Some(prefix) = temp_prefix(file_name).into_string().ok() else {
        return;
    };
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    let me = std::process::id();
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix(&prefix)) else {
            continue;
        };
        let Some((pid, counter)) = rest.split_once('-') else {
            continue;
        };
        let (Ok(pid), true) = (
            pid.parse::<u32>(),
            !counter.is_empty() && counter.bytes().all(|b| b.is_ascii_digit()),
        ) else {
            continue;
        };
        if pid != me && process_is_gone(pid) {
            let _ = fs::remove_file(entry.path());
        }
    }
}

/// Whether process `pid` is known not to run: only answered where `/proc` lists
/// processes (Linux); elsewhere `false`, so nothing is removed.
fn process_is_gone(pid: u32) -> bool {
    let proc_root = Path::new("/proc");
    proc_root.join("self").exists() && !proc_root.join(pid.to_string()).exists()
}

#[cfg(unix)]
fn sync_dir(dir: &Path) -> io::Result<()> {
    File::open(dir)?.sync_all()
}

#[cfg(not(unix))]
fn sync_dir(_dir: &Path) -> io::Result<()> {
    Ok(())
}

/// Saves a Q-function of shape `meta` with `weights` (`meta.num_weights()` of them) to
/// `path` in the snapshot format, replacing the file atomically ([`write_atomic`]).
///
/// # Errors
/// [`SnapshotFileError::Snapshot`] with the errors of [`snapshot::encode`] (an invalid
/// `meta`, the wrong number of weights, a NaN or infinite weight), checked before the
/// file is touched; [`SnapshotFileError::Io`] with the errors of [`write_atomic`].
pub fn save_q(path: &Path, meta: &QMeta, weights: &[f64]) -> Result<(), SnapshotFileError> {
    // Validate first: encoded_len of an invalid meta is only a saturated bound.
    snapshot::check_meta(meta)?;
    let mut bytes = vec![0u8; encoded_len(meta)];
    let len = snapshot::encode(meta, weights, &mut bytes)?;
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

/// The shape of a Mountain Car Q-function over joint tilings: `num_actions` actions,
/// `num_tilings` tilings of all `tile_widths.len()` state variables together, `2^hash_bits`
/// hashed weights. Callers pass the widths of
/// [`td_transfer::mountain_car::POSITION_TILE_WIDTH`] and
/// [`td_transfer::mountain_car::VELOCITY_TILE_WIDTH`] in observation order, for example
/// `[POSITION_TILE_WIDTH, VELOCITY_TILE_WIDTH]` for Mountain Car 2D.
///
/// Nothing is checked here ([`QMeta::validate`] and [`save_q`] do that); more than
/// [`MAX_INPUTS`] widths give a meta whose `num_inputs` fails validation.
pub fn mc_meta(num_actions: u32, num_tilings: u32, hash_bits: u32, tile_widths: &[f64]) -> QMeta {
    let mut widths = [0.0; MAX_INPUTS];
    for (dst, src) in widths.iter_mut().zip(tile_widths) {
        *dst = *src;
    }
    QMeta {
        num_actions,
        num_tilings,
        layout: TileLayout::Joint,
        hash_bits,
        num_inputs: u32::try_from(tile_widths.len()).unwrap_or(u32::MAX),
        tile_widths: widths,
    }
}
