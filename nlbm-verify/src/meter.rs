//! The terminal side of `nlbm run` and `nlbm case`: the runner's reports
//! ([`nlbm_cases::runner::Progress`]) as a progress bar on a terminal, as
//! a line every [`LINE_INTERVAL`] otherwise, or not at all, and the
//! interrupt flag of Ctrl-C and SIGTERM as the runner's stop.

use indicatif::{ProgressBar, ProgressStyle};
use nlbm_cases::runner::{Progress, Report};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Seconds between plain progress lines when stderr is not a terminal.
pub const LINE_INTERVAL: Duration = Duration::from_secs(5);

/// Progress on stderr, and the run's interrupt flag.
pub struct Meter {
    quiet: bool,
    bar: Option<ProgressBar>,
    lines: bool,
    last: Instant,
    interrupt: Arc<AtomicBool>,
}

impl Meter {
    /// A meter that says nothing when `quiet`, and stops the run once
    /// `interrupt` is set (by a signal handler).
    pub fn new(quiet: bool, interrupt: Arc<AtomicBool>) -> Self {
        Self {
            quiet,
            bar: None,
            lines: false,
            last: Instant::now(),
            interrupt,
        }
    }

    /// The bar (`len` increments, or a spinner) or the lines, once the
    /// run's size is known.
    fn begin(&mut self, len: Option<u64>) {
        if self.quiet {
            return;
        }
        if !std::io::stderr().is_terminal() {
            self.lines = true;
            return;
        }
        let (bar, tpl) = match len {
            Some(n) => (
                ProgressBar::new(n),
                "{bar:30} {pos}/{len} increments [{elapsed_precise}, {per_sec}, ETA {eta}] {msg}",
            ),
            None => (
                ProgressBar::new_spinner(),
                "{spinner} [{elapsed_precise}] {msg}",
            ),
        };
        bar.set_style(
            ProgressStyle::with_template(tpl).unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        bar.enable_steady_tick(Duration::from_millis(200));
        self.bar = Some(bar);
    }

    fn say(&mut self, pos: Option<u64>, msg: String) {
        if let Some(b) = &self.bar {
            if let Some(p) = pos {
                b.set_position(p);
            }
            b.set_message(msg);
        } else if self.lines && self.last.elapsed() >= LINE_INTERVAL {
            self.last = Instant::now();
            eprintln!("{msg}");
        }
    }

    fn line(&self, msg: &str) {
        match &self.bar {
            Some(b) => b.println(msg),
            None if self.lines => eprintln!("{msg}"),
            None => {}
        }
    }

    fn interrupted(&self) -> bool {
        self.interrupt.load(Ordering::SeqCst)
    }
}

impl Progress for Meter {
    fn report(&mut self, report: &Report<'_>) -> bool {
        match report {
            Report::Start(s) => {
                self.begin(s.increments.map(|n| n as u64));
                for w in s.warnings {
                    self.line(&format!("warning: {w}"));
                }
                self.line(&s.to_string());
            }
            Report::Stage(msg) => self.say(None, msg.to_string()),
            Report::Increment(i) => self.say(Some(i.increment as u64), i.to_string()),
            Report::Solved => {
                if let Some(b) = &self.bar {
                    b.finish_and_clear();
                }
            }
        }
        !self.interrupted()
    }

    fn stop_requested(&mut self) -> bool {
        self.interrupted()
    }
}
