//! Safe saves: a save that fails or is interrupted at any point never leaves a truncated
//! file in place of a good one.
//!
//! Failures are injected with `write_atomic_with_fault`: write errors after every
//! interesting byte count, a failed sync, a failed rename, and real crashes — a child
//! process (this test binary run again) that calls `abort()` in the middle of writing the
//! temporary file or just before the rename. After each, the old snapshot must be
//! byte-identical and still load, and no temporary file may remain, except the one a
//! crash leaves behind (documented: nothing removes it), which later saves neither read
//! nor touch.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use td_transfer::mountain_car::MountainCar2D;
use td_transfer::qfunction::{QMeta, TileLayout};
use td_transfer::tiles::HashedTiles;
use td_transfer_lab::snapshot_file::{
    SaveFault, load_q, save_q, write_atomic, write_atomic_with_fault,
};

/// Set in the child process: `crash:<after>` or `crash-before-rename`, and the target.
const CHILD_FAULT: &str = "TDT_SAFE_SAVE_CHILD_FAULT";
const CHILD_TARGET: &str = "TDT_SAFE_SAVE_CHILD_TARGET";

fn scratch(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("safe_save")
        .join(test);
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    names
}

fn meta() -> QMeta {
    // Mountain Car 2D's 3 actions, 4 tilings, 2^6 weights: a 36 + 16 + 512 byte snapshot.
    MountainCar2D::features(4, HashedTiles::new(6).unwrap())
        .unwrap()
        .meta()
}

/// The fields of a shape a snapshot records (a decoded `QMeta` has zeros beyond the used
/// tile widths, the tile coder's has ones).
fn shape(m: &QMeta) -> (u32, u32, TileLayout, u32, &[f64]) {
    (
        m.num_actions,
        m.num_tilings,
        m.layout,
        m.hash_bits,
        m.used_tile_widths(),
    )
}

/// Distinct weight tables for the old and the new snapshot.
fn weights(seed: f64) -> Vec<f64> {
    (0..64).map(|i| seed + f64::from(i) * 0.125).collect()
}

/// The encoded snapshot of `weights(seed)`.
fn encoded(dir: &Path, seed: f64) -> Vec<u8> {
    let p = dir.join("encode.tmp");
    save_q(&p, &meta(), &weights(seed)).unwrap();
    let bytes = fs::read(&p).unwrap();
    fs::remove_file(&p).unwrap();
    bytes
}

/// A directory with a good old snapshot `q.tdtq`; returns its path and bytes and the
/// bytes of a new snapshot.
fn with_old_snapshot(test: &str) -> (PathBuf, Vec<u8>, Vec<u8>) {
    let dir = scratch(test);
    let new = encoded(&dir, -2.0);
    let path = dir.join("q.tdtq");
    save_q(&path, &meta(), &weights(1.0)).unwrap();
    let old = fs::read(&path).unwrap();
    assert_ne!(old, new);
    assert_eq!(names_in(&dir), ["q.tdtq"]);
    (path, old, new)
}

/// The old snapshot is in place, byte for byte, and loads with its weights.
fn assert_old_intact(path: &Path, old: &[u8]) {
    assert_eq!(fs::read(path).unwrap(), old, "the old snapshot changed");
    let (m, w) = load_q(path).expect("the old snapshot still loads");
    assert_eq!(shape(&m), shape(&meta()));
    assert_eq!(w, weights(1.0));
}

#[test]
fn a_failed_write_at_any_length_keeps_the_old_file_and_no_temporary() {
    let (path, old, new) = with_old_snapshot("write_error");
    let len = new.len();
    for after in [0, 1, 4, 23, 24, 35, len / 2, len - 5, len - 4, len - 1, len] {
        let err = write_atomic_with_fault(&path, &new, Some(SaveFault::WriteError { after }))
            .expect_err("an injected write error is reported");
        assert!(err.to_string().contains("injected"), "{err}");
        assert_old_intact(&path, &old);
        assert_eq!(
            names_in(path.parent().unwrap()),
            ["q.tdtq"],
            "after {after}"
        );
    }
    // The same path saves normally afterwards.
    write_atomic(&path, &new).unwrap();
    assert_eq!(fs::read(&path).unwrap(), new);
}

#[test]
fn a_failed_sync_or_rename_keeps_the_old_file_and_no_temporary() {
    let (path, old, new) = with_old_snapshot("sync_rename_error");
    for fault in [SaveFault::SyncError, SaveFault::RenameError] {
        assert!(write_atomic_with_fault(&path, &new, Some(fault)).is_err());
        assert_old_intact(&path, &old);
        assert_eq!(names_in(path.parent().unwrap()), ["q.tdtq"], "{fault:?}");
    }
}

#[test]
fn a_failed_first_save_creates_no_file() {
    let dir = scratch("first_save");
    let new = encoded(&dir, 0.0);
    let path = dir.join("q.tdtq");
    for fault in [
        SaveFault::WriteError { after: 10 },
        SaveFault::SyncError,
        SaveFault::RenameError,
    ] {
        assert!(write_atomic_with_fault(&path, &new, Some(fault)).is_err());
        assert!(names_in(&dir).is_empty(), "{fault:?}");
    }
}

/// Runs this test binary again as a child that saves `new` over `path` with `fault`
/// (`crash:<n>` or `crash-before-rename`) and dies; returns once it has died.
fn crash_in_child(test: &str, path: &Path, fault: &str) {
    let status = Command::new(std::env::current_exe().unwrap())
        .args([test, "--exact", "--nocapture", "--test-threads=1"])
        .env(CHILD_FAULT, fault)
        .env(CHILD_TARGET, path)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(!status.success(), "the child was meant to crash: {status}");
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        assert_eq!(status.signal(), Some(6), "the child should die of SIGABRT");
    }
}

/// In the child: performs the crashing save (never returns). In the parent: `false`.
fn run_child_if_asked() -> bool {
    let (Ok(fault), Ok(target)) = (std::env::var(CHILD_FAULT), std::env::var(CHILD_TARGET)) else {
        return false;
    };
    let target = PathBuf::from(target);
    let new = encoded(target.parent().unwrap(), -2.0);
    let fault = match fault.strip_prefix("crash:") {
        Some(n) => SaveFault::Crash {
            after: n.parse().unwrap(),
        },
        None => SaveFault::CrashBeforeRename,
    };
    let _ = write_atomic_with_fault(&target, &new, Some(fault));
    unreachable!("the injected crash returned");
}

/// The temporary files in `dir` (every name but `q.tdtq`).
fn leftovers(dir: &Path) -> Vec<PathBuf> {
    names_in(dir)
        .into_iter()
        .filter(|n| n != "q.tdtq")
        .map(|n| dir.join(n))
        .collect()
}

/// Whether `name` is a temporary file of `q.tdtq`: `.q.tdtq.tmp-` and six random letters
/// and digits.
fn is_temporary_name(name: &str) -> bool {
    name.strip_prefix(".q.tdtq.tmp-")
        .is_some_and(|r| r.len() == 6 && r.bytes().all(|b| b.is_ascii_alphanumeric()))
}

#[test]
fn a_crash_mid_write_keeps_the_old_file_and_later_saves_work() {
    const TEST: &str = "a_crash_mid_write_keeps_the_old_file_and_later_saves_work";
    if run_child_if_asked() {
        return;
    }
    let (path, old, new) = with_old_snapshot("crash_mid_write");
    let dir = path.parent().unwrap();
    let mut seen: Vec<PathBuf> = Vec::new();
    for after in [0, 1, 100, new.len() - 1] {
        crash_in_child(TEST, &path, &format!("crash:{after}"));
        assert_old_intact(&path, &old);
        // The documented leftover: one more temporary file, holding a prefix of the new
        // bytes, under a name no earlier crash used.
        let left = leftovers(dir);
        assert_eq!(left.len(), seen.len() + 1, "{left:?}");
        let fresh: Vec<&PathBuf> = left.iter().filter(|p| !seen.contains(p)).collect();
        assert_eq!(fresh.len(), 1, "{left:?}");
        let name = fresh[0].file_name().unwrap().to_str().unwrap();
        assert!(is_temporary_name(name), "{name}");
        assert_eq!(fs::read(fresh[0]).unwrap(), &new[..after]);
        // A half-written temporary file is never a valid snapshot.
        assert!(load_q(fresh[0]).is_err());
        // The next save replaces the file whole and leaves the dead writers' files as
        // they were.
        save_q(&path, &meta(), &weights(1.0)).unwrap();
        assert_old_intact(&path, &old);
        assert_eq!(leftovers(dir), left, "after {after}");
        seen = left;
    }
}

#[test]
fn a_crash_just_before_the_rename_keeps_the_old_file() {
    const TEST: &str = "a_crash_just_before_the_rename_keeps_the_old_file";
    if run_child_if_asked() {
        return;
    }
    let (path, old, new) = with_old_snapshot("crash_before_rename");
    let dir = path.parent().unwrap();
    crash_in_child(TEST, &path, "crash-before-rename");
    assert_old_intact(&path, &old);
    let left = leftovers(dir);
    assert_eq!(left.len(), 1, "{left:?}");
    assert_eq!(
        fs::read(&left[0]).unwrap(),
        new,
        "the complete, synced new bytes"
    );
    assert!(is_temporary_name(
        left[0].file_name().unwrap().to_str().unwrap()
    ));
    write_atomic(&path, &new).unwrap();
    assert_eq!(leftovers(dir), left, "the leftover stays");
    assert_eq!(fs::read(&path).unwrap(), new);
}

#[test]
fn a_save_touches_no_other_file_in_the_directory() {
    let dir = scratch("other_files");
    let path = dir.join("q.tdtq");
    // Leftovers of crashed writers (this scheme's and the former `-{pid}-{counter}` one),
    // another file's temporary, unrelated files.
    let others = [
        ".q.tdtq.tmp-aB3dE9",
        ".q.tdtq.tmp-4294967-3",
        ".r.tdtq.tmp-Zz0000",
        "notes.txt",
        "q.tdtq.bak",
    ];
    for name in others {
        fs::write(dir.join(name), name).unwrap();
    }
    save_q(&path, &meta(), &weights(1.0)).unwrap();
    save_q(&path, &meta(), &weights(2.0)).unwrap();
    let mut expect: Vec<String> = others.iter().map(|n| n.to_string()).collect();
    expect.push("q.tdtq".to_string());
    expect.sort();
    assert_eq!(names_in(&dir), expect);
    for name in others {
        assert_eq!(fs::read(dir.join(name)).unwrap(), name.as_bytes());
    }
}
