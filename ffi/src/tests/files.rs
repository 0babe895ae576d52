//! Snapshot files (issue 17, D7): the header is checked before anything more is read, the
//! read is bounded by the length the header declares, and only regular files are opened.

use super::*;
use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::{Duration, Instant};
use tdt_core::qfunction::{MAX_INPUTS, QMeta, TileLayout};
use tdt_core::snapshot;

/// A valid snapshot: 3 actions, 2 inputs, 2^10 weights.
fn good_snapshot() -> Vec<u8> {
    let mut tile_widths = [1.0; MAX_INPUTS];
    tile_widths[..2].copy_from_slice(&[0.5, 0.25]);
    let meta = QMeta {
        num_actions: 3,
        num_tilings: 14,
        layout: TileLayout::Joint,
        hash_bits: 10,
        num_inputs: 2,
        tile_widths,
    };
    let weights: Vec<f64> = (0..1024).map(|i| f64::from(i) / 7.0).collect();
    let mut buf = vec![0u8; snapshot::encoded_len(&meta)];
    let n = snapshot::encode(&meta, &weights, &mut buf).expect("encodes");
    assert_eq!(n, buf.len());
    buf
}

struct TempDir(PathBuf);

impl TempDir {
    fn new(tag: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("tdt-ffi-files-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("temp dir");
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn c_path(p: &Path) -> CString {
    CString::new(p.to_str().expect("utf-8")).expect("no NUL")
}

/// `tdt_source_from_file(path)` run on another thread, with a deadline: a call that
/// blocks fails the test instead of hanging it. Returns the status and the elapsed time.
fn source_from_file_within(path: &Path, limit: Duration) -> (tdt_status, Duration) {
    let path = c_path(path);
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let start = Instant::now();
        let mut src = ptr::null_mut();
        // Safety: a NUL-terminated path and a valid out-parameter.
        let s = unsafe { tdt_source_from_file(path.as_ptr(), &mut src) };
        let ok = s == tdt_status::Ok;
        assert_eq!(
            src.is_null(),
            !ok,
            "the out-parameter is written only on success"
        );
        // Safety: a handle from the constructor (or NULL), freed once.
        unsafe { tdt_source_free(src) };
        let _ = tx.send((s, start.elapsed(), last_error()));
    });
    let (s, t, msg) = rx
        .recv_timeout(limit)
        .expect("tdt_source_from_file returned within the deadline");
    eprintln!("{s:?} after {t:?}: {msg}");
    (s, t)
}

#[test]
fn the_good_file_still_loads() {
    let dir = TempDir::new("good");
    let path = dir.0.join("q.tdtq");
    std::fs::write(&path, good_snapshot()).expect("write");
    let (s, _) = source_from_file_within(&path, Duration::from_secs(30));
    assert_eq!(s, tdt_status::Ok);
}

#[test]
fn a_fifo_is_refused_without_blocking() {
    let dir = TempDir::new("fifo");
    let fifo = dir.0.join("fifo.tdtq");
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    let Ok(made) = made else {
        eprintln!("mkfifo is not available: skipped");
        return;
    };
    assert!(made.success(), "mkfifo failed");
    {
        use std::os::unix::fs::FileTypeExt as _;
        let t = std::fs::metadata(&fifo).expect("fifo").file_type();
        assert!(t.is_fifo());
    }
    let (s, _) = source_from_file_within(&fifo, Duration::from_secs(10));
    assert_eq!(s, tdt_status::IoError);
    let p = c_path(&fifo);
    assert!(
        last_error_on_this_thread_after(move || {
            let a = agent(3, 10, 1);
            // Safety: a live agent and a NUL-terminated path.
            let s = unsafe { tdt_agent_load_file(a, p.as_ptr()) };
            // Safety: a handle from the constructor, freed once.
            unsafe { tdt_agent_free(a) };
            s
        })
        .contains("not a regular file")
    );
}

/// Runs `f` on another thread with a deadline, asserts it returned
/// `TDT_STATUS_IO_ERROR` and gives the last-error text of that thread.
fn last_error_on_this_thread_after(f: impl FnOnce() -> tdt_status + Send + 'static) -> String {
    let (tx, rx) = mpsc::channel();
    std::thread::spawn(move || {
        let s = f();
        let _ = tx.send((s, last_error()));
    });
    let (s, msg) = rx
        .recv_timeout(Duration::from_secs(10))
        .expect("tdt_agent_load_file returned within the deadline");
    assert_eq!(s, tdt_status::IoError, "{msg}");
    msg
}

#[test]
fn devices_and_directories_are_refused() {
    for dev in ["/dev/zero", "/dev/null", "/dev/urandom"] {
        if Path::new(dev).exists() {
            let (s, _) = source_from_file_within(Path::new(dev), Duration::from_secs(10));
            assert_eq!(s, tdt_status::IoError, "{dev}");
        }
    }
    let dir = TempDir::new("dir");
    let (s, _) = source_from_file_within(&dir.0, Duration::from_secs(10));
    assert_eq!(s, tdt_status::IoError);
    let msg = last_error_on_this_thread_after(|| {
        let a = agent(3, 10, 1);
        // Safety: a live agent and a NUL-terminated path.
        let s = unsafe { tdt_agent_load_file(a, c"/dev/zero".as_ptr()) };
        // Safety: a handle from the constructor, freed once.
        unsafe { tdt_agent_free(a) };
        s
    });
    assert!(msg.contains("not a regular file"), "{msg}");
}

#[test]
fn a_file_of_another_length_than_its_header_declares_is_refused() {
    let dir = TempDir::new("len");
    let path = dir.0.join("q.tdtq");
    let good = good_snapshot();
    // One byte short, one byte long, and a lone header.
    let mut long = good.clone();
    long.push(0);
    for (bytes, want) in [
        (&good[..good.len() - 1], tdt_status::SnapshotTruncated),
        (&long[..], tdt_status::SnapshotCorrupt),
        (&good[..24], tdt_status::SnapshotTruncated),
        (&good[..10], tdt_status::SnapshotTruncated),
        (&[][..], tdt_status::SnapshotTruncated),
    ] {
        std::fs::write(&path, bytes).expect("write");
        let (s, _) = source_from_file_within(&path, Duration::from_secs(30));
        assert_eq!(s, want, "{} bytes", bytes.len());
    }
    // Bad magic, bad version, bad num_inputs and bad hash_bits are reported from the
    // header alone, whatever follows.
    for (at, byte, want) in [
        (0, b'X', tdt_status::SnapshotCorrupt),
        (4, 9, tdt_status::SnapshotUnsupportedVersion),
        (20, 0, tdt_status::SnapshotInvalid),
        (17, 0, tdt_status::SnapshotInvalid),
        (17, 40, tdt_status::SnapshotInvalid),
    ] {
        let mut bad = good.clone();
        bad[at] = byte;
        std::fs::write(&path, &bad).expect("write");
        let (s, _) = source_from_file_within(&path, Duration::from_secs(30));
        assert_eq!(s, want, "byte {at} = {byte}");
    }
}

#[test]
fn a_2_gib_file_is_refused_without_being_read() {
    let dir = TempDir::new("big");
    let limit = Duration::from_secs(2);
    // A sparse 2 GiB file of zeros (bad magic), and one that starts with the good
    // snapshot's header (declares about 8 KiB): neither is read past its header.
    let zeros = dir.0.join("zeros.tdtq");
    std::fs::File::create(&zeros)
        .and_then(|f| f.set_len(2 << 30))
        .expect("sparse file");
    let (s, t) = source_from_file_within(&zeros, Duration::from_secs(60));
    assert_eq!(s, tdt_status::SnapshotCorrupt);
    assert!(t < limit, "took {t:?}");

    let headed = dir.0.join("headed.tdtq");
    {
        use std::io::Write as _;
        let mut f = std::fs::File::create(&headed).expect("create");
        f.write_all(&good_snapshot()).expect("write");
        f.set_len(2 << 30).expect("sparse");
    }
    let (s, t) = source_from_file_within(&headed, Duration::from_secs(60));
    assert_eq!(
        s,
        tdt_status::SnapshotCorrupt,
        "bytes after the declared end"
    );
    assert!(t < limit, "took {t:?}");

    // A header that declares 2^32 weights (32 GiB) in a file of 100 bytes: truncated,
    // found from the sizes, nothing allocated.
    let mut head = good_snapshot();
    head[17] = 32;
    head.truncate(100);
    let short = dir.0.join("short.tdtq");
    std::fs::write(&short, &head).expect("write");
    let (s, t) = source_from_file_within(&short, Duration::from_secs(60));
    assert_eq!(s, tdt_status::SnapshotTruncated);
    assert!(t < limit, "took {t:?}");
}
