//! The header says which out-parameters are optional (issue 17, D11): a required one
//! "must be valid for one write (NULL is `TDT_STATUS_NULL_POINTER`)", an optional one
//! "NULL (not wanted) or valid for one write", and nothing says the ambiguous "NULL or
//! valid for one write" any more.

use super::*;
use std::collections::BTreeSet;

/// Each function of the committed header with the text of its doc comment (the ` * `
/// prefixes removed, lines joined with spaces).
fn documented_functions() -> Vec<(String, String, String)> {
    let header = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../include/td_transfer.h"
    ))
    .expect("include/td_transfer.h is committed");
    let mut out = Vec::new();
    let mut rest = header.as_str();
    while let Some(start) = rest.find("/**") {
        let Some(end) = rest[start..].find("*/") else {
            break;
        };
        let doc: Vec<&str> = rest[start + 3..start + end]
            .lines()
            .map(|l| l.trim().trim_start_matches('*').trim())
            .collect();
        let doc = doc.join(" ");
        rest = &rest[start + end + 2..];
        // The declaration that follows, up to its `;` or `{`.
        let decl_end = rest.find([';', '{']).unwrap_or(rest.len());
        let decl = &rest[..decl_end];
        if let Some(open) = decl.find('(') {
            let name = decl[..open]
                .split_whitespace()
                .last()
                .unwrap_or_default()
                .trim_start_matches('*');
            if name.starts_with("tdt_") {
                out.push((name.to_string(), doc, decl[open..].to_string()));
            }
        }
    }
    out
}

#[test]
fn the_header_says_which_out_parameters_are_optional() {
    let functions = documented_functions();
    assert!(functions.len() > 50, "{} functions parsed", functions.len());
    let mut optional = BTreeSet::new();
    for (name, doc, params) in &functions {
        assert!(
            !doc.contains("NULL or valid for one write") && !doc.contains("NULL or valid."),
            "{name}: ambiguous \"NULL or valid\": {doc}"
        );
        // Every "for one write" is "valid for one write", qualified one way or the other.
        for (at, _) in doc.match_indices("for one write") {
            let Some(before) = doc[..at].strip_suffix("valid ") else {
                panic!("{name}: an output without \"must be valid\": {doc}");
            };
            let at = at - "valid ".len();
            let required = before.ends_with("must be ")
                && doc[at..].starts_with("valid for one write (NULL is `TDT_STATUS_NULL_POINTER`)");
            let opt = before.ends_with("NULL (not wanted) or ");
            assert!(required || opt, "{name}: unqualified output: {doc}");
        }
        let mut rest = doc.as_str();
        while let Some(at) = rest.find("` NULL (not wanted) or valid for one write") {
            let param = rest[..at].rsplit('`').next().unwrap_or_default();
            assert!(params.contains(param), "{name} has no parameter {param}");
            optional.insert(format!("{name}.{param}"));
            rest = &rest[at + 1..];
        }
    }
    // The optional out-parameters, each of which the library skips when it is NULL.
    let want: BTreeSet<String> = [
        "tdt_keepaway_transfer_offsets.out_mapping",
        "tdt_last_error_message.out_len",
        "tdt_status_message.out_len",
        "tdt_transfer_offsets.out_mapping",
    ]
    .into_iter()
    .map(String::from)
    .collect();
    assert_eq!(optional, want);
}

#[test]
fn optional_out_parameters_accept_null_and_required_ones_refuse_it() {
    let mut buf = [0 as core::ffi::c_char; TDT_MESSAGE_MAX];
    // Safety: a valid buffer of its length; NULL for the optional length.
    unsafe {
        assert_eq!(
            tdt_status_message(0, buf.as_mut_ptr(), buf.len(), ptr::null_mut()),
            tdt_status::Ok
        );
        assert_eq!(
            tdt_last_error_message(buf.as_mut_ptr(), buf.len(), ptr::null_mut()),
            tdt_status::Ok
        );
    }
    // The case of the report: `tdt_mountain_car_step` with a NULL transition.
    let env = mountain_car(2);
    let mut state = [0.0; 2];
    // Safety: a live handle and valid outputs; then a NULL required output.
    unsafe {
        assert_eq!(
            tdt_mountain_car_reset(env, state.as_mut_ptr(), state.len()),
            tdt_status::Ok,
            "{}",
            last_error()
        );
        assert_eq!(
            tdt_mountain_car_step(env, 1, state.as_mut_ptr(), state.len(), ptr::null_mut()),
            tdt_status::NullPointer
        );
        tdt_mountain_car_free(env);
    }
}
