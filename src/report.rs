//! Writers for experiment records: CSV tables, a minimal JSON value, and a progress line.
//!
//! - [`csv_escape`] and [`write_csv`] produce RFC 4180 CSV (CRLF line ends, fields quoted
//!   only when needed).
//! - [`Json`] builds a JSON document by hand and prints it with
//!   [`Json::to_string_pretty`] (RFC 8259; non-finite numbers become `null`).
//! - [`Progress`] reports `done/total` with elapsed time and ETA on stderr, safe to call
//!   from parallel trials.
//!
//! # References
//! - Y. Shafranovich (2005), RFC 4180, "Common Format and MIME Type for Comma-Separated
//!   Values (CSV) Files", section 2.
//! - T. Bray, ed. (2017), RFC 8259, "The JavaScript Object Notation (JSON) Data
//!   Interchange Format", sections 6 and 7.

use std::fmt::Write as _;
use std::io::{self, IsTerminal, Write};
use std::path::Path;
use std::sync::Mutex;
use std::time::{Duration, Instant};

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

/// Width of the `[#####.....]` bar in characters.
const BAR_WIDTH: usize = 20;

/// Shortest interval between two redraws of the terminal line (the final state is always
/// drawn).
const REDRAW_INTERVAL: Duration = Duration::from_millis(100);

/// The progress line for `done` of `total` items after `elapsed`:
/// `label [#####...............] 5/20  1.2s  ETA 3.6s`.
///
/// The bar has 20 cells, filled in proportion to `done / total` (full when `total` is 0;
/// `done` beyond `total` counts as `total`). The ETA assumes the remaining items take as
/// long on average as the finished ones; it is `--` before the first item is done.
/// Durations print as `12.3s`, `4m05s` or `2h07m`.
pub fn format_progress(label: &str, done: usize, total: usize, elapsed: Duration) -> String {
    let shown = done.min(total);
    let filled = if total == 0 {
        BAR_WIDTH
    } else {
        // Integer arithmetic: exact, and a cell fills only once its share is complete.
        (shown as u128 * BAR_WIDTH as u128 / total as u128) as usize
    };
    let eta = if total == 0 || shown == total {
        format_duration(Duration::ZERO)
    } else if shown == 0 {
        "--".to_string()
    } else {
        format_duration(elapsed.mul_f64((total - shown) as f64 / shown as f64))
    };
    let mut line = String::new();
    if !label.is_empty() {
        line.push_str(label);
        line.push(' ');
    }
    let _ = write!(
        line,
        "[{}{}] {done}/{total}  {}  ETA {eta}",
        "#".repeat(filled),
        ".".repeat(BAR_WIDTH - filled),
        format_duration(elapsed)
    );
    line
}

/// `12.3s` under a minute, `4m05s` under an hour, else `2h07m`.
fn format_duration(d: Duration) -> String {
    let secs = d.as_secs_f64();
    if secs < 59.95 {
        format!("{secs:.1}s")
    } else if secs < 3599.5 {
        let s = secs.round() as u64;
        format!("{}m{:02}s", s / 60, s % 60)
    } else {
        let m = (secs / 60.0).round() as u64;
        format!("{}h{:02}m", m / 60, m % 60)
    }
}

/// How [`Progress`] prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// One line redrawn in place with `\r` (stderr is a terminal).
    Redraw,
    /// A new line each time another tenth of the work is done (logs, CI).
    Log,
}

/// Mutable state of a [`Progress`], behind its mutex.
struct State {
    done: usize,
    /// Tenths of the total already reported in [`Mode::Log`].
    logged_tenths: usize,
    /// `done` at the last line printed in [`Mode::Log`].
    last_logged: Option<usize>,
    last_draw: Option<Instant>,
    /// Characters in the last line drawn in [`Mode::Redraw`] (to blank leftovers).
    drawn_chars: usize,
    /// `done` at the last line drawn in [`Mode::Redraw`].
    drawn_done: Option<usize>,
    finished: bool,
    out: Box<dyn Write + Send>,
}

/// A thread-safe progress reporter for a known number of items (trials, episodes).
///
/// On a terminal it keeps one line `label [#####.....] done/total  elapsed  ETA …` updated
/// in place with `\r` (at most every 100 ms); otherwise (a log file, CI) it prints a new
/// line each time another 10 % is done, so logs stay short. All methods take `&self`, so
/// parallel workers can share one `Progress` (for instance through the `on_done` callback
/// of [`crate::trials::run_parallel`]). Output errors are ignored: progress is cosmetic.
///
/// The line is completed with a newline by [`Progress::finish`], or when the reporter is
/// dropped.
pub struct Progress {
    label: String,
    total: usize,
    start: Instant,
    mode: Mode,
    state: Mutex<State>,
}

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Progress")
            .field("label", &self.label)
            .field("total", &self.total)
            .field("done", &self.done())
            .field("mode", &self.mode)
            .finish_non_exhaustive()
    }
}

impl Progress {
    /// A reporter for `total` items on stderr, redrawing in place when stderr is a
    /// terminal and logging every 10 % otherwise. The clock starts now.
    pub fn new(label: impl Into<String>, total: usize) -> Self {
        let terminal = io::stderr().is_terminal();
        Self::with_writer(label, total, terminal, io::stderr())
    }

    /// A reporter writing to `out` instead of stderr: redrawing in place with `\r` when
    /// `redraw` is true, one line per 10 % otherwise.
    pub fn with_writer(
        label: impl Into<String>,
        total: usize,
        redraw: bool,
        out: impl Write + Send + 'static,
    ) -> Self {
        Self {
            label: label.into(),
            total,
            start: Instant::now(),
            mode: if redraw { Mode::Redraw } else { Mode::Log },
            state: Mutex::new(State {
                done: 0,
                logged_tenths: 0,
                last_logged: None,
                last_draw: None,
                drawn_chars: 0,
                drawn_done: None,
                finished: false,
                out: Box::new(out),
            }),
        }
    }

    /// Records one more finished item and reports if due.
    pub fn tick(&self) {
        self.advance(|done| done.saturating_add(1));
    }

    /// Raises the number of finished items to `done` (for callers that count themselves,
    /// such as `run_parallel`'s `on_done(finished, count)`) and reports if due. The count
    /// never decreases, so calls from parallel workers that arrive out of order are fine.
    pub fn set(&self, done: usize) {
        self.advance(|current| current.max(done));
    }

    /// The number of items finished so far.
    pub fn done(&self) -> usize {
        self.lock().done
    }

    /// Prints the final state and ends the line. Later calls do nothing.
    pub fn finish(&self) {
        let mut state = self.lock();
        if state.finished {
            return;
        }
        state.finished = true;
        let line = format_progress(&self.label, state.done, self.total, self.start.elapsed());
        match self.mode {
            Mode::Redraw => {
                if state.drawn_done != Some(state.done) {
                    self.redraw(&mut state, &line);
                }
            }
            Mode::Log => {
                if state.last_logged != Some(state.done) {
                    let _ = writeln!(state.out, "{line}");
                }
            }
        }
        if self.mode == Mode::Redraw {
            let _ = writeln!(state.out);
        }
        let _ = state.out.flush();
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, State> {
        // A worker that panicked while holding the lock leaves consistent counters behind.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn advance(&self, update: impl FnOnce(usize) -> usize) {
        let mut state = self.lock();
        if state.finished {
            return;
        }
        state.done = update(state.done);
        let now = Instant::now();
        match self.mode {
            Mode::Redraw => {
                let complete = state.done >= self.total;
                let due = state
                    .last_draw
                    .is_none_or(|t| now.duration_since(t) >= REDRAW_INTERVAL);
                if complete || due {
                    let line =
                        format_progress(&self.label, state.done, self.total, now - self.start);
                    self.redraw(&mut state, &line);
                    state.last_draw = Some(now);
                }
            }
            Mode::Log => {
                let tenths = if self.total == 0 {
                    10
                } else {
                    (state.done.min(self.total) as u128 * 10 / self.total as u128) as usize
                };
                if tenths > state.logged_tenths {
                    state.logged_tenths = tenths;
                    state.last_logged = Some(state.done);
                    let line =
                        format_progress(&self.label, state.done, self.total, now - self.start);
                    let _ = writeln!(state.out, "{line}");
                    let _ = state.out.flush();
                }
            }
        }
    }

    /// Draws `line` over the previous one, blanking any leftover characters.
    fn redraw(&self, state: &mut State, line: &str) {
        let chars = line.chars().count();
        let pad = state.drawn_chars.saturating_sub(chars);
        let _ = write!(state.out, "\r{line}{}", " ".repeat(pad));
        let _ = state.out.flush();
        state.drawn_chars = chars;
        state.drawn_done = Some(state.done);
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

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

    #[test]
    fn progress_line_format() {
        let s = Duration::from_secs_f64;
        assert_eq!(
            format_progress("trials", 5, 10, s(12.34)),
            "trials [##########..........] 5/10  12.3s  ETA 12.3s"
        );
        assert_eq!(
            format_progress("trials", 0, 10, s(0.0)),
            "trials [....................] 0/10  0.0s  ETA --"
        );
        assert_eq!(
            format_progress("", 10, 10, s(125.0)),
            "[####################] 10/10  2m05s  ETA 0.0s"
        );
        assert_eq!(
            format_progress("x", 1, 3, s(3000.0)),
            "x [######..............] 1/3  50m00s  ETA 1h40m"
        );
        assert_eq!(
            format_progress("empty", 0, 0, s(1.0)),
            "empty [####################] 0/0  1.0s  ETA 0.0s"
        );
        assert_eq!(
            format_progress("over", 12, 10, s(1.0)),
            "over [####################] 12/10  1.0s  ETA 0.0s"
        );
        assert_eq!(
            format_progress("big", usize::MAX / 2, usize::MAX, s(1.0)),
            "big [#########...........] 9223372036854775807/18446744073709551615  1.0s  ETA 1.0s"
        );
    }

    /// A writer into a shared buffer, to read back what a `Progress` printed.
    #[derive(Clone, Default)]
    struct Shared(Arc<Mutex<Vec<u8>>>);

    impl Write for Shared {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    impl Shared {
        fn text(&self) -> String {
            String::from_utf8(self.0.lock().unwrap().clone()).unwrap()
        }
    }

    #[test]
    fn progress_logs_about_every_tenth_from_many_threads() {
        let buf = Shared::default();
        let progress = Progress::with_writer("trials", 1000, false, buf.clone());
        std::thread::scope(|scope| {
            for _ in 0..4 {
                scope.spawn(|| {
                    for _ in 0..250 {
                        progress.tick();
                    }
                });
            }
        });
        assert_eq!(progress.done(), 1000);
        progress.finish();
        progress.finish();
        let text = buf.text();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 10, "{text}");
        assert!(lines[0].starts_with("trials [##..................] 100/1000"));
        assert!(lines[9].starts_with("trials [####################] 1000/1000"));
        assert!(!text.contains('\r'));
    }

    #[test]
    fn progress_redraws_one_line_on_a_terminal() {
        let buf = Shared::default();
        {
            let progress = Progress::with_writer("run", 3, true, buf.clone());
            progress.set(1);
            progress.set(2); // within 100 ms of the first draw: skipped
            progress.set(3); // complete: always drawn
        } // dropped: ends the line
        let text = buf.text();
        assert_eq!(text.matches('\n').count(), 1);
        assert!(text.ends_with("\n"));
        let draws: Vec<&str> = text
            .trim_end()
            .split('\r')
            .filter(|s| !s.is_empty())
            .collect();
        assert!(draws[0].starts_with("run [######..............] 1/3"));
        assert!(
            draws
                .last()
                .unwrap()
                .starts_with("run [####################] 3/3")
        );
        assert!(draws.len() <= 3);
        assert_eq!(
            text.matches("3/3").count(),
            1,
            "final state drawn once: {text:?}"
        );
    }

    #[test]
    fn progress_set_never_goes_back() {
        let progress = Progress::with_writer("p", 10, false, io::sink());
        progress.set(4);
        progress.set(2);
        assert_eq!(progress.done(), 4);
        progress.tick();
        assert_eq!(progress.done(), 5);
    }

    #[test]
    fn progress_is_debug_and_finishes_unfinished_work() {
        let buf = Shared::default();
        let progress = Progress::with_writer("p", 50, false, buf.clone());
        progress.tick();
        assert!(format!("{progress:?}").contains("done: 1"));
        drop(progress);
        assert_eq!(buf.text().lines().count(), 1);
        assert!(buf.text().contains("1/50"));
    }
}
