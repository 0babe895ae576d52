//! Files: bounded snapshot reads and atomic writes.

use crate::status::{Fail, tdt_status};
use std::ffi::OsString;
use std::fs;
use std::io::{Read as _, Write as _};
use std::path::Path;
use tdt_core::snapshot::{self, SnapshotError};

fn io_fail(action: &str, path: &Path, e: &std::io::Error) -> Fail {
    Fail::new(
        tdt_status::IoError,
        format_args!("cannot {action} {}: {e}", path.display()),
    )
}

/// Bytes of a snapshot's fixed header: magic to `num_inputs` (the format table of
/// [`tdt_core::snapshot`]).
const HEADER_LEN: usize = 24;

/// Opens `path` for reading without blocking: `O_NONBLOCK` on Unix, so that a FIFO put in
/// place of a checked regular file between the check and the open cannot hang the call.
/// Miri does not emulate open flags, so under Miri the file is opened plainly (the FIFO
/// test, which also spawns `mkfifo`, is skipped there: `.ci/miri.sh`).
fn open_nonblocking(path: &Path) -> std::io::Result<fs::File> {
    let mut options = fs::OpenOptions::new();
    options.read(true);
    #[cfg(all(unix, not(miri)))]
    std::os::unix::fs::OpenOptionsExt::custom_flags(&mut options, libc::O_NONBLOCK);
    options.open(path)
}

/// Refuses anything but a regular file (a FIFO, a device such as `/dev/zero`, a
/// directory, a socket) with `TDT_STATUS_IO_ERROR`.
fn regular(path: &Path, meta: &fs::Metadata) -> Result<(), Fail> {
    if meta.is_file() {
        Ok(())
    } else {
        Err(Fail::new(
            tdt_status::IoError,
            format_args!("cannot read {}: not a regular file", path.display()),
        ))
    }
}

/// The exact length a snapshot declares in its fixed header `head`
/// (`36 + 8 · num_inputs + 8 · 2^hash_bits`, plus in format version 2 `16 · num_inputs`
/// with an observation box and `2^hash_bits / 8` with a visit bitmap), after the checks
/// the core makes on those bytes first: magic, version, `num_inputs`; then `hash_bits` in
/// `1..=32`.
fn declared_len(head: &[u8]) -> Result<u64, Fail> {
    // The core reads the header in the documented order and reports the first fault
    // (bad magic, unsupported version, `num_inputs` out of range, or a header too short
    // to hold them). Given only the header it always ends with `Truncated` when the header
    // itself is sound and complete.
    match snapshot::decode_meta(head) {
        Err(SnapshotError::Truncated { .. }) if head.len() == HEADER_LEN => {}
        Err(e) => return Err(e.into()),
        // A complete snapshot is longer than its header; unreachable.
        Ok(_) => return Err(SnapshotError::TrailingBytes.into()),
    }
    let hash_bits = head[17];
    if !(1..=32).contains(&hash_bits) {
        return Err(SnapshotError::InvalidShape { field: "hash_bits" }.into());
    }
    let num_inputs = u64::from(u32::from_le_bytes([head[20], head[21], head[22], head[23]]));
    let version = u16::from_le_bytes([head[4], head[5]]);
    let flags = u16::from_le_bytes([head[6], head[7]]);
    let extras = |flag: u16, len: u64| {
        if version == snapshot::FORMAT_VERSION_EXTRAS && flags & flag != 0 {
            len
        } else {
            0
        }
    };
    Ok(36
        + 8 * num_inputs
        + (8u64 << hash_bits)
        + extras(snapshot::FLAG_OBSERVATION_BOX, 16 * num_inputs)
        + extras(snapshot::FLAG_VISITS, (1u64 << hash_bits).div_ceil(8)))
}

/// Reads the snapshot file `path`, never more than its header declares.
///
/// Only a regular file is opened, and without blocking (a FIFO or a device is refused
/// with `TDT_STATUS_IO_ERROR`). The fixed header is read and checked first (the snapshot
/// statuses of a bad magic, version or shape); a file whose size is not the exact length
/// the header declares is refused before anything more is read (`TDT_STATUS_SNAPSHOT_
/// TRUNCATED`, or `TDT_STATUS_SNAPSHOT_CORRUPT` for bytes after the end); the read is
/// bounded by that length, so a file that grows meanwhile is refused rather than read.
pub(crate) fn read_snapshot(path: &Path) -> Result<Vec<u8>, Fail> {
    let before = fs::metadata(path).map_err(|e| io_fail("read", path, &e))?;
    regular(path, &before)?;
    let file = open_nonblocking(path).map_err(|e| io_fail("open", path, &e))?;
    // The file opened may not be the one checked: check it again, through the handle.
    let meta = file.metadata().map_err(|e| io_fail("read", path, &e))?;
    regular(path, &meta)?;
    let size = meta.len();
    let mut head = Vec::with_capacity(HEADER_LEN);
    (&file)
        .take(HEADER_LEN as u64)
        .read_to_end(&mut head)
        .map_err(|e| io_fail("read", path, &e))?;
    let total = declared_len(&head)?;
    if size < total {
        return Err(SnapshotError::Truncated {
            needed: usize::try_from(total).unwrap_or(usize::MAX),
            actual: usize::try_from(size).unwrap_or(usize::MAX),
        }
        .into());
    }
    if size > total {
        return Err(SnapshotError::TrailingBytes.into());
    }
    let total = usize::try_from(total).map_err(|_| {
        Fail::new(
            tdt_status::OutOfMemory,
            format_args!("{} is larger than the address space", path.display()),
        )
    })?;
    let mut bytes = Vec::new();
    bytes.try_reserve_exact(total).map_err(|_| {
        Fail::new(
            tdt_status::OutOfMemory,
            format_args!("cannot allocate {total} bytes for {}", path.display()),
        )
    })?;
    bytes.extend_from_slice(&head);
    // One byte more than declared: a file that grew since its size was read shows as
    // trailing bytes instead of being cut silently.
    (&file)
        .take((total - HEADER_LEN) as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| io_fail("read", path, &e))?;
    Ok(bytes)
}

/// Writes `bytes` to `path` atomically: into a temporary file `.{name}.tmp-XXXXXX` (six
/// random letters and digits) in the same directory, flushed to disk, then renamed over
/// `path`, so a reader sees the old file or the whole new one, never a part. The
/// temporary file is removed on failure; a process that dies mid-save leaves it behind,
/// never a truncated `path`, and nothing removes it later.
///
/// The same sequence as the lab's `snapshot_file::write_atomic`, through
/// [`tempfile::Builder`]: the temporary file is created with `O_EXCL`, so a file or a
/// symbolic link that already has its name is never opened or followed, and on Unix with
/// mode `0o666` less the umask (the permissions of any file the process creates).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Fail> {
    let name = path.file_name().ok_or_else(|| {
        Fail::new(
            tdt_status::InvalidParameter,
            format_args!("{} does not name a file", path.display()),
        )
    })?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut prefix = OsString::from(".");
    prefix.push(name);
    prefix.push(".tmp-");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix);
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    // Every early return drops `tmp`, which removes the temporary file.
    let mut tmp = builder
        .tempfile_in(dir)
        .map_err(|e| io_fail("create a temporary file in", dir, &e))?;
    tmp.as_file_mut()
        .write_all(bytes)
        .and_then(|()| tmp.as_file().sync_all())
        .map_err(|e| io_fail("write", tmp.path(), &e))?;
    tmp.persist(path)
        .map_err(|e| io_fail("rename onto", path, &e.error))?;
    // Make the rename itself durable; a directory that cannot be synced is not an error
    // (`path` already holds the new bytes).
    #[cfg(unix)]
    if let Ok(d) = fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}
