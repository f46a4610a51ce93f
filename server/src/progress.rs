//! The progress bar of `agrivib run` on stderr (indicatif): drawn only when stderr is a
//! terminal, `--quiet` is not given and the run has lasted a second, so a short run, a pipe, a
//! log file and the tests (no terminal) see nothing but the results and the warnings.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// A run shorter than this shows no bar.
const SHOW_AFTER: Duration = Duration::from_secs(1);
/// Steps of the bar (the run reports fractions 0 … 1).
const STEPS: u64 = 1000;

/// A bar that appears after [`SHOW_AFTER`] on a terminal, or never.
pub struct Progress {
    bar: Option<ProgressBar>,
    started: Instant,
    shown: bool,
}

impl Progress {
    /// `quiet`: never draw.
    pub fn new(quiet: bool) -> Progress {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let bar = ProgressBar::with_draw_target(Some(STEPS), ProgressDrawTarget::hidden());
            bar.set_style(
                ProgressStyle::with_template(
                    "{msg} [{bar:40}] {percent:>3} % {elapsed} (ETA {eta})",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
            );
            bar
        });
        Progress {
            bar,
            started: Instant::now(),
            shown: false,
        }
    }

    /// The run is at `fraction` (0 … 1) of its work; `what` names it (`job 3/8`).
    pub fn set(&mut self, fraction: f64, what: &str) {
        let Some(bar) = &self.bar else {
            return;
        };
        if !self.shown && self.started.elapsed() >= SHOW_AFTER {
            bar.set_draw_target(ProgressDrawTarget::stderr());
            self.shown = true;
        }
        if bar.message() != what {
            bar.set_message(what.to_string());
        }
        bar.set_position((fraction.clamp(0.0, 1.0) * STEPS as f64) as u64);
    }

    /// Clears the bar (before the warnings and the results are printed).
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
