//! A progress line for long runs.
//!
//! [`Progress`] reports `done/total` with elapsed time and ETA on stderr, safe to call
//! from parallel trials. (Records, JSON and CSV files are written by
//! [`crate::formats`].)

use std::fmt::Write as _;
use std::io::{self, IsTerminal, Write};
use std::sync::Mutex;
use std::time::{Duration, Instant};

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
