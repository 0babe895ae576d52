//! Progress bars on stderr for long runs (trials, source and target runs), drawn by
//! [indicatif](https://docs.rs/indicatif).
//!
//! [`bar`] shows `label [########............] 8/20  12s  ETA 18s`: the label, a 20-cell
//! bar, finished/total items, the elapsed time and indicatif's estimate of the time left,
//! redrawn in place (at most 20 times a second).
//!
//! When stderr is not a terminal (a pipe, a log file, CI) or `TERM=dumb`, the bar is
//! hidden and prints nothing at all, so logs hold only the examples' own lines. (The hand
//! progress line it replaces printed one line per 10 % there instead.)
//!
//! A [`ProgressBar`] is `Sync`, so parallel trials can share one, e.g. through the
//! `on_done` callback of [`crate::trials::run_parallel`]: `|| bar.inc(1)`. Call
//! [`ProgressBar::finish`] at the end to draw the final state and end the line.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// The layout of every bar: label, 20 cells, done/total, elapsed, ETA.
const TEMPLATE: &str = "{prefix} [{bar:20}] {pos}/{len}  {elapsed}  ETA {eta}";

/// A progress bar for `total` items labelled `label`, on stderr (hidden when stderr is not
/// a terminal). The clock starts now.
pub fn bar(label: &str, total: usize) -> ProgressBar {
    let style = ProgressStyle::with_template(TEMPLATE)
        .expect("the template is valid")
        .progress_chars("#.");
    ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr())
        .with_style(style)
        .with_prefix(label.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::IsTerminal;

    /// Under CI (no terminal) the bar must print nothing.
    #[test]
    fn counts_from_parallel_trials_and_hides_without_a_terminal() {
        let progress = bar("trials", 40);
        crate::trials::run_parallel(40, 4, |_| (), || progress.inc(1));
        progress.finish();
        assert_eq!(progress.position(), 40);
        assert_eq!(progress.length(), Some(40));
        assert_eq!(progress.prefix(), "trials");
        if !std::io::stderr().is_terminal() {
            assert!(progress.is_hidden());
        }
    }
}
