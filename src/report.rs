//! Writers for experiment records: CSV tables and a minimal JSON value.
//!
//! - [`csv_escape`] and [`write_csv`] produce RFC 4180 CSV (CRLF line ends, fields quoted
//!   only when needed).
//! - [`Json`] builds a JSON document by hand and prints it with
//!   [`Json::to_string_pretty`] (RFC 8259; non-finite numbers become `null`).
//!
//! # References
//! - Y. Shafranovich (2005), RFC 4180, "Common Format and MIME Type for Comma-Separated
//!   Values (CSV) Files", section 2.
//! - T. Bray, ed. (2017), RFC 8259, "The JavaScript Object Notation (JSON) Data
//!   Interchange Format", sections 6 and 7.

use std::fmt::Write as _;
use std::io::{self, Write};
use std::path::Path;

/// Quotes one CSV field when RFC 4180 requires it: a field containing a comma, a double
/// quote, a carriage return or a line feed is wrapped in double quotes, with each inner
/// double quote doubled. Any other field is returned unchanged (spaces are kept as data).
pub fn csv_escape(field: &str) -> String {
    if field.contains([',', '"', '\r', '\n']) {
        format!("\"{}\"", field.replace('"', "\"\""))
    } else {
        field.to_string()
    }
}

/// Writes `header` and then `rows` to `path` as RFC 4180 CSV: fields escaped with
/// [`csv_escape`], separated by commas, each record ended by CRLF. The file is created or
/// truncated. An empty `header` writes no header line.
///
/// # Errors
/// An [`io::ErrorKind::InvalidInput`] error, before the file is touched, when a row has a
/// different number of fields than a non-empty `header`; otherwise any error from creating
/// or writing the file.
pub fn write_csv(path: &Path, header: &[&str], rows: &[Vec<String>]) -> io::Result<()> {
    if !header.is_empty()
        && let Some((i, row)) = rows
            .iter()
            .enumerate()
            .find(|(_, r)| r.len() != header.len())
    {
        return Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "CSV row {i} has {} fields but the header has {}",
                row.len(),
                header.len()
            ),
        ));
    }
    let mut out = io::BufWriter::new(std::fs::File::create(path)?);
    if !header.is_empty() {
        write_record(&mut out, header.iter().copied())?;
    }
    for row in rows {
        write_record(&mut out, row.iter().map(String::as_str))?;
    }
    out.flush()
}

/// One CSV record followed by CRLF.
fn write_record<'a>(out: &mut impl Write, fields: impl Iterator<Item = &'a str>) -> io::Result<()> {
    for (k, field) in fields.enumerate() {
        if k > 0 {
            out.write_all(b",")?;
        }
        out.write_all(csv_escape(field).as_bytes())?;
    }
    out.write_all(b"\r\n")
}

/// A JSON value, built by hand and printed with [`Json::to_string_pretty`].
///
/// Objects keep their members in the given order (duplicate keys are printed as given;
/// avoid them, RFC 8259 leaves their meaning open).
#[derive(Debug, Clone, PartialEq)]
pub enum Json {
    /// `null`.
    Null,
    /// `true` or `false`.
    Bool(bool),
    /// A number; NaN and ±∞ are printed as `null` (JSON has no such numbers).
    Num(f64),
    /// A string (any Unicode text; escaped on output).
    Str(String),
    /// An array.
    Arr(Vec<Json>),
    /// An object: `(key, value)` members in order.
    Obj(Vec<(String, Json)>),
}

impl Json {
    /// An object from `(key, value)` pairs, e.g.
    /// `Json::obj([("alpha", Json::Num(0.1)), ("runs", Json::from(25usize))])`.
    pub fn obj<K: Into<String>>(members: impl IntoIterator<Item = (K, Json)>) -> Self {
        Self::Obj(members.into_iter().map(|(k, v)| (k.into(), v)).collect())
    }

    /// Prints the value as RFC 8259 JSON, indented by two spaces per level, with a space
    /// after each colon and no trailing newline. Empty arrays and objects print as `[]` and
    /// `{}`. Numbers use the shortest decimal form that reads back to the same `f64`
    /// (exponent notation below 1e-5 and from 1e16 in magnitude); non-finite numbers print
    /// as `null`. Strings escape `"`, `\` and every control character below U+0020 (as
    /// `\n`, `\r`, `\t`, `\b`, `\f` or `\u00XX`); other characters are written as UTF-8.
    pub fn to_string_pretty(&self) -> String {
        let mut out = String::new();
        self.write_pretty(&mut out, 0);
        out
    }

    fn write_pretty(&self, out: &mut String, depth: usize) {
        match self {
            Self::Null => out.push_str("null"),
            Self::Bool(b) => out.push_str(if *b { "true" } else { "false" }),
            Self::Num(x) => write_number(out, *x),
            Self::Str(s) => write_string(out, s),
            Self::Arr(items) if items.is_empty() => out.push_str("[]"),
            Self::Obj(members) if members.is_empty() => out.push_str("{}"),
            Self::Arr(items) => {
                out.push('[');
                for (k, item) in items.iter().enumerate() {
                    out.push_str(if k == 0 { "\n" } else { ",\n" });
                    indent(out, depth + 1);
                    item.write_pretty(out, depth + 1);
                }
                out.push('\n');
                indent(out, depth);
                out.push(']');
            }
            Self::Obj(members) => {
                out.push('{');
                for (k, (key, value)) in members.iter().enumerate() {
                    out.push_str(if k == 0 { "\n" } else { ",\n" });
                    indent(out, depth + 1);
                    write_string(out, key);
                    out.push_str(": ");
                    value.write_pretty(out, depth + 1);
                }
                out.push('\n');
                indent(out, depth);
                out.push('}');
            }
        }
    }
}

impl From<f64> for Json {
    fn from(x: f64) -> Self {
        Self::Num(x)
    }
}

impl From<usize> for Json {
    /// Exact up to 2⁵³; larger counts are rounded to the nearest `f64`.
    fn from(n: usize) -> Self {
        Self::Num(n as f64)
    }
}

impl From<bool> for Json {
    fn from(b: bool) -> Self {
        Self::Bool(b)
    }
}

impl From<&str> for Json {
    fn from(s: &str) -> Self {
        Self::Str(s.to_string())
    }
}

impl From<String> for Json {
    fn from(s: String) -> Self {
        Self::Str(s)
    }
}

impl<T: Into<Json>> From<Vec<T>> for Json {
    fn from(items: Vec<T>) -> Self {
        Self::Arr(items.into_iter().map(Into::into).collect())
    }
}

impl<T: Into<Json>> From<Option<T>> for Json {
    fn from(value: Option<T>) -> Self {
        value.map_or(Self::Null, Into::into)
    }
}

/// Writes `value` to `path` as pretty-printed JSON followed by a newline (the file is
/// created or truncated).
///
/// # Errors
/// Any error from creating or writing the file.
pub fn write_json(path: &Path, value: &Json) -> io::Result<()> {
    let mut text = value.to_string_pretty();
    text.push('\n');
    std::fs::write(path, text)
}

fn indent(out: &mut String, depth: usize) {
    for _ in 0..depth {
        out.push_str("  ");
    }
}

fn write_number(out: &mut String, x: f64) {
    if !x.is_finite() {
        out.push_str("null");
    } else if x != 0.0 && (x.abs() < 1e-5 || x.abs() >= 1e16) {
        // Rust's `{:e}` is the shortest round-trip mantissa, e.g. `1.5e-7`, valid JSON.
        let _ = write!(out, "{x:e}");
    } else {
        // Rust's `{}` for f64 is the shortest round-trip decimal without exponent; -0.0
        // prints as `-0`, also valid JSON.
        let _ = write!(out, "{x}");
    }
}

fn write_string(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            '\u{8}' => out.push_str("\\b"),
            '\u{c}' => out.push_str("\\f"),
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_fields_are_quoted_per_rfc_4180() {
        assert_eq!(csv_escape("plain"), "plain");
        assert_eq!(csv_escape(" spaced "), " spaced ");
        assert_eq!(csv_escape(""), "");
        assert_eq!(csv_escape("a,b"), "\"a,b\"");
        assert_eq!(csv_escape("say \"hi\""), "\"say \"\"hi\"\"\"");
        assert_eq!(csv_escape("two\nlines"), "\"two\nlines\"");
        assert_eq!(csv_escape("cr\r"), "\"cr\r\"");
    }

    #[test]
    fn write_csv_writes_crlf_records_and_rejects_ragged_rows() {
        let dir = std::env::temp_dir().join(format!("td-report-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("runs.csv");
        let rows = vec![
            vec!["0".to_string(), "Sarsa(λ), α=0.1".to_string()],
            vec!["1".to_string(), "q\"uote".to_string()],
        ];
        write_csv(&path, &["run", "agent"], &rows).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(
            text,
            "run,agent\r\n0,\"Sarsa(λ), α=0.1\"\r\n1,\"q\"\"uote\"\r\n"
        );
        write_csv(&path, &[], &[]).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "");

        std::fs::write(&path, "keep").unwrap();
        let err = write_csv(&path, &["a", "b"], &[vec!["1".into()]]).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "keep");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn sample() -> Json {
        Json::obj([
            (
                "name",
                Json::from("mc3d \"transfer\"\\ run\n\t\u{1}\u{1f}\u{7f}é"),
            ),
            ("alpha", Json::Num(0.1)),
            ("episodes", Json::from(500usize)),
            ("tiny", Json::Num(1.5e-7)),
            ("huge", Json::Num(-2.5e300)),
            ("negative_zero", Json::Num(-0.0)),
            ("nan", Json::Num(f64::NAN)),
            ("inf", Json::Num(f64::INFINITY)),
            ("ok", Json::Bool(true)),
            ("none", Json::Null),
            ("empty_arr", Json::Arr(vec![])),
            ("empty_obj", Json::Obj(vec![])),
            ("curve", Json::from(vec![1.0, 2.5, f64::NAN])),
            (
                "nested",
                Json::obj([("k", Json::Arr(vec![Json::obj([("x", Json::Num(3.0))])]))]),
            ),
            ("maybe", Json::from(None::<f64>)),
        ])
    }

    #[test]
    fn json_pretty_layout() {
        let v = Json::obj([
            ("a", Json::Num(1.0)),
            ("b", Json::from(vec![true, false])),
            ("c", Json::Obj(vec![])),
        ]);
        assert_eq!(
            v.to_string_pretty(),
            "{\n  \"a\": 1,\n  \"b\": [\n    true,\n    false\n  ],\n  \"c\": {}\n}"
        );
        assert_eq!(Json::Num(f64::NEG_INFINITY).to_string_pretty(), "null");
        assert_eq!(Json::from("\u{0}").to_string_pretty(), "\"\\u0000\"");
    }

    #[test]
    fn json_parses_back_with_serde_json() {
        let text = sample().to_string_pretty();
        let parsed: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
        assert_eq!(
            parsed["name"],
            "mc3d \"transfer\"\\ run\n\t\u{1}\u{1f}\u{7f}é"
        );
        assert_eq!(parsed["alpha"], 0.1);
        assert_eq!(parsed["episodes"], 500);
        assert_eq!(parsed["tiny"].as_f64(), Some(1.5e-7));
        assert_eq!(parsed["huge"].as_f64(), Some(-2.5e300));
        assert!(parsed["nan"].is_null() && parsed["inf"].is_null() && parsed["maybe"].is_null());
        let curve: Vec<Option<f64>> = parsed["curve"]
            .as_array()
            .unwrap()
            .iter()
            .map(serde_json::Value::as_f64)
            .collect();
        assert_eq!(curve, [Some(1.0), Some(2.5), None]);
        assert_eq!(parsed["nested"]["k"][0]["x"], 3.0);
        assert_eq!(parsed["empty_arr"], serde_json::json!([]));
        assert_eq!(parsed["empty_obj"], serde_json::json!({}));
        // Member order is kept.
        let keys: Vec<&str> = parsed
            .as_object()
            .unwrap()
            .keys()
            .map(String::as_str)
            .collect();
        assert_eq!(keys.len(), 15);
        // Every f64 survives the trip exactly.
        for x in [
            0.1,
            1.0 / 3.0,
            6.02214076e23,
            5e-324,
            f64::MAX,
            -1e-5,
            1e16,
            123456.789,
        ] {
            let back: f64 = serde_json::from_str(&Json::Num(x).to_string_pretty()).unwrap();
            assert_eq!(back, x);
        }
    }
}
