//! Files: whole-file reads and atomic writes.

use crate::status::{Fail, tdt_status};
use std::fs::{self, File, OpenOptions};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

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

/// Writes `bytes` to `path` atomically: into a temporary file in the same directory,
/// flushed to disk, then renamed over `path`, so a reader sees the old file or the whole
/// new one, never a part. The temporary file is removed on failure; a process that dies
/// mid-save leaves it behind (`.{name}.tmp-{pid}-{n}`), never a truncated `path`.
///
/// The same mechanism as the lab's `snapshot_file::write_atomic`. The temporary file is
/// created with `create_new` (`O_CREAT | O_EXCL`), so a file or a symbolic link that
/// already has its name is never opened or followed.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), Fail> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .ok_or_else(|| {
            Fail::new(
                tdt_status::InvalidParameter,
                format_args!("{} does not name a file", path.display()),
            )
        })?
        .to_string_lossy()
        .into_owned();
    let tmp: PathBuf = path.with_file_name(format!(
        ".{name}.tmp-{}-{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed)
    ));
    let result = (|| {
        let mut file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(|e| io_fail("create", &tmp, &e))?;
        file.write_all(bytes)
            .and_then(|()| file.sync_all())
            .map_err(|e| io_fail("write", &tmp, &e))?;
        drop(file);
        fs::rename(&tmp, path).map_err(|e| io_fail("rename onto", path, &e))
    })();
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
        return result;
    }
    // Make the rename itself durable; a directory that cannot be opened is not an error.
    if let Some(dir) = path.parent() {
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
    Ok(())
}
