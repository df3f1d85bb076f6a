//! Progress on standard error: one bar style and one spinner style for every command.
//!
//! A command that can run for more than about a second shows a [`Progress`]: a bar when it
//! knows how much work there is ([`Progress::bar`]), a spinner around one long library call
//! otherwise ([`Progress::spinner`], [`spin`]). Progress is drawn only when it helps a person
//! watching: standard error is a terminal and the command's output is not JSON
//! ([`shown`]). Otherwise a `Progress` is a no-op, so call sites never test for it.
//!
//! The library knows nothing of this: its long loops take a plain callback (`FnMut(usize)`,
//! `Fn()`), which the command turns into [`Progress::set_position`] or [`Progress::inc`].

use std::io::IsTerminal;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};

/// How often a spinner redraws itself.
const TICK: Duration = Duration::from_millis(120);

/// Whether progress is drawn: never in JSON mode (`quiet`), never when standard error is not a
/// terminal (a pipe, a file, a test harness).
pub fn shown(quiet: bool, stderr_is_terminal: bool) -> bool {
    !quiet && stderr_is_terminal
}

/// A progress bar or spinner on standard error, or nothing (see [`shown`]).
///
/// Dropping it clears it, so an error return never leaves a half-drawn bar behind.
#[derive(Debug)]
pub struct Progress(Option<ProgressBar>);

impl Progress {
    /// A bar counting `total` units of work (`{bar} done/total message`); `quiet` is JSON mode.
    pub fn bar(total: u64, message: impl Into<String>, quiet: bool) -> Self {
        Self::new(quiet, || {
            let b = ProgressBar::new(total);
            b.set_style(
                ProgressStyle::with_template("{bar:30} {pos}/{len} {msg} [{elapsed}]")
                    .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            b.set_message(message.into());
            b
        })
    }

    /// A spinner with a message, for one long call whose length is not known; `quiet` is JSON
    /// mode.
    pub fn spinner(message: impl Into<String>, quiet: bool) -> Self {
        Self::new(quiet, || {
            let b = ProgressBar::new_spinner();
            b.set_style(
                ProgressStyle::with_template("{spinner} {msg} [{elapsed}]")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner()),
            );
            b.set_message(message.into());
            b.enable_steady_tick(TICK);
            b
        })
    }

    /// Nothing drawn (for a step that is known to be quick).
    pub fn hidden() -> Self {
        Self(None)
    }

    fn new(quiet: bool, make: impl FnOnce() -> ProgressBar) -> Self {
        Self(shown(quiet, std::io::stderr().is_terminal()).then(make))
    }

    /// Whether anything is drawn.
    pub fn is_shown(&self) -> bool {
        self.0.is_some()
    }

    /// Sets the units done.
    pub fn set_position(&self, done: u64) {
        if let Some(b) = &self.0 {
            b.set_position(done);
        }
    }

    /// Adds `n` units done.
    pub fn inc(&self, n: u64) {
        if let Some(b) = &self.0 {
            b.inc(n);
        }
    }

    /// Replaces the message.
    pub fn set_message(&self, message: impl Into<String>) {
        if let Some(b) = &self.0 {
            b.set_message(message.into());
        }
    }

    /// Runs `f` (which prints) with the bar hidden, so its lines do not mix with the bar.
    pub fn suspend<T>(&self, f: impl FnOnce() -> T) -> T {
        match &self.0 {
            Some(b) => b.suspend(f),
            None => f(),
        }
    }

    /// Clears it from the terminal.
    pub fn finish(self) {
        drop(self);
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(b) = self.0.take() {
            b.finish_and_clear();
        }
    }
}

/// Runs `work` under a spinner showing `message` (none when `quiet` or not on a terminal) and
/// clears it when `work` returns.
pub fn spin<T>(message: impl Into<String>, quiet: bool, work: impl FnOnce() -> T) -> T {
    let spinner = Progress::spinner(message, quiet);
    let result = work();
    spinner.finish();
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn progress_is_drawn_only_on_a_terminal_and_never_for_json() {
        assert!(shown(false, true));
        assert!(!shown(true, true), "JSON mode is quiet");
        assert!(!shown(false, false), "a pipe or file is quiet");
        assert!(!shown(true, false));
    }

    #[test]
    fn quiet_progress_is_a_no_op() {
        // In JSON mode nothing is created, whatever standard error is.
        let bar = Progress::bar(10, "steps", true);
        assert!(!bar.is_shown());
        bar.inc(3);
        bar.set_position(7);
        bar.set_message("more");
        bar.finish();
        assert!(!Progress::spinner("working", true).is_shown());
        assert!(!Progress::hidden().is_shown());
        assert_eq!(spin("working", true, || 6 * 7), 42);
    }
}
