//! Files: whole-file reads and atomic writes.

use crate::status::{Fail, tdt_status};
use std::ffi::OsString;
use std::fs;
use std::io::Write as _;
use std::path::Path;

fn io_fail(action: &str, path: &Path, e: &std::io::Error) -> Fail {
    Fail::new(
        tdt_status::IoError,
        format_args!("cannot {action} {}: {e}", path.display()),
    )
}

/// Reads the whole of `path`.
pub(crate) fn read(path: &Path) -> Result<Vec<u8>, Fail> {
    fs::read(path).map_err(|e| io_fail("read", path, &e))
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
