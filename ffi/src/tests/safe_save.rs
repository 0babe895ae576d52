//! `tdt_agent_save_file` never leaves a truncated or half-replaced file: a save that
//! fails keeps the old snapshot byte for byte and leaves no temporary file.

use super::*;
use std::ffi::CString;
use std::fs;
use std::path::Path;

fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = fs::read_dir(dir)
        .expect("dir")
        .map(|e| e.expect("entry").file_name().into_string().expect("utf-8"))
        .collect();
    names.sort();
    names
}

fn c_path(p: &Path) -> CString {
    CString::new(p.to_str().expect("utf-8")).expect("no NUL")
}

#[test]
fn a_failed_file_save_keeps_the_old_snapshot_and_no_temporary() {
    let dir = std::env::temp_dir().join(format!("tdt-ffi-safe-save-{}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("q.tdtq");
    let cpath = c_path(&path);
    let a = agent(3, 10, 3);
    let widths = [0.5, 0.25];
    // Safety: a live handle, valid arrays, NUL-terminated paths.
    unsafe {
        assert_eq!(
            tdt_agent_save_file(a, TDT_LAYOUT_JOINT, 14, widths.as_ptr(), 2, cpath.as_ptr()),
            tdt_status::Ok
        );
        let old = fs::read(&path).expect("saved");
        // Rejected before the file is touched: a NaN tile width, a wrong tiling count.
        let nan = [f64::NAN, 0.25];
        assert_eq!(
            tdt_agent_save_file(a, TDT_LAYOUT_JOINT, 14, nan.as_ptr(), 2, cpath.as_ptr()),
            tdt_status::InvalidParameter
        );
        assert_eq!(
            tdt_agent_save_file(a, TDT_LAYOUT_JOINT, 13, widths.as_ptr(), 2, cpath.as_ptr()),
            tdt_status::InvalidParameter
        );
        assert_eq!(fs::read(&path).expect("still there"), old);
        assert_eq!(names_in(&dir), ["q.tdtq"]);

        // A rename that fails after the temporary file was written and synced: the
        // target is a non-empty directory. The directory stays, the temporary goes.
        let blocker = dir.join("blocked");
        fs::create_dir_all(blocker.join("inside")).expect("dir");
        assert_eq!(
            tdt_agent_save_file(
                a,
                TDT_LAYOUT_JOINT,
                14,
                widths.as_ptr(),
                2,
                c_path(&blocker).as_ptr()
            ),
            tdt_status::IoError
        );
        assert!(last_error().contains("rename"), "{}", last_error());
        assert_eq!(names_in(&dir), ["blocked", "q.tdtq"]);
        assert_eq!(names_in(&blocker), ["inside"]);

        // A save over the good file replaces it whole and leaves nothing else.
        assert_eq!(
            tdt_agent_save_file(a, TDT_LAYOUT_JOINT, 14, widths.as_ptr(), 2, cpath.as_ptr()),
            tdt_status::Ok
        );
        assert_eq!(fs::read(&path).expect("saved"), old);
        assert_eq!(names_in(&dir), ["blocked", "q.tdtq"]);
        tdt_agent_free(a);
    }
    let _ = fs::remove_dir_all(&dir);
}
