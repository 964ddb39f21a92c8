//! Progress of a long command on stderr: a bar (indicatif) redrawn in place on a terminal;
//! off a terminal (a batch log, a pipe) a plain line each time another tenth of the work is
//! done or [`PLAIN_INTERVAL`] has passed since the last line, and one at the end, so a log of
//! 10,000 trials holds about ten lines.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{IsTerminal, Write};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The longest time between two plain progress lines.
pub const PLAIN_INTERVAL: Duration = Duration::from_secs(30);

/// When a plain progress line is due.
#[derive(Debug, Clone)]
pub struct PlainPacing {
    interval: Duration,
    last_tenth: u64,
    last_line: Duration,
}

impl PlainPacing {
    /// A line at most every `interval`, and at each tenth.
    pub fn new(interval: Duration) -> Self {
        Self {
            interval,
            last_tenth: 0,
            last_line: Duration::ZERO,
        }
    }

    /// Whether a line is due with `done` of `total` finished at `elapsed` since the start
    /// (`total` 0: unknown, lines by time alone); a due line counts as written.
    pub fn due(&mut self, done: u64, total: u64, elapsed: Duration) -> bool {
        let tenth = (10 * done).checked_div(total).unwrap_or(0);
        let due = tenth > self.last_tenth
            || (total > 0 && done >= total)
            || elapsed.saturating_sub(self.last_line) >= self.interval;
        if due {
            self.last_tenth = tenth;
            self.last_line = elapsed;
        }
        due
    }
}

/// Progress on stderr, for work that is counted (trials, frames).
pub struct Progress {
    bar: Option<ProgressBar>,
    plain: Option<Mutex<PlainPacing>>,
    start: Instant,
}

impl Progress {
    /// Progress over items called `unit`, `counted` when their total is known (then given
    /// with each update); nothing at all when `quiet`.
    pub fn new(unit: &str, counted: bool, quiet: bool) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let bar = (terminal && !quiet).then(|| {
            let template = if counted {
                format!(
                    "{{bar:30}} {{pos}}/{{len}} {unit}  {{msg}}  elapsed {{elapsed}}  ETA {{eta}}"
                )
            } else {
                format!("{{spinner}} {{pos}} {unit}  {{msg}}  elapsed {{elapsed}}")
            };
            let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
            if let Ok(style) = ProgressStyle::with_template(&template) {
                bar.set_style(style);
            }
            bar
        });
        Self {
            bar,
            plain: (!terminal && !quiet).then(|| Mutex::new(PlainPacing::new(PLAIN_INTERVAL))),
            start: Instant::now(),
        }
    }

    /// `done` items finished; `message` says how they went, and `line` is the whole plain line
    /// (written off a terminal when one is due).
    pub fn set(&self, done: u64, total: u64, message: &str, line: impl FnOnce() -> String) {
        if let Some(bar) = &self.bar {
            if total > 0 {
                bar.set_length(total);
            }
            bar.set_position(done);
            bar.set_message(message.to_string());
        }
        if let Some(plain) = &self.plain {
            let mut pacing = plain
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            if pacing.due(done, total, self.start.elapsed()) {
                let _ = writeln!(std::io::stderr().lock(), "{}", line());
            }
        }
    }

    /// Wall time since the progress started.
    pub fn elapsed(&self) -> Duration {
        self.start.elapsed()
    }

    /// Leaves the bar's last state on the terminal.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.abandon();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn secs(s: u64) -> Duration {
        Duration::from_secs(s)
    }

    #[test]
    fn ten_thousand_quick_items_give_a_line_per_tenth() {
        let mut p = PlainPacing::new(PLAIN_INTERVAL);
        let lines = (1..=10_000u64)
            .filter(|&done| p.due(done, 10_000, Duration::from_millis(done)))
            .count();
        assert_eq!(lines, 10);
    }

    #[test]
    fn slow_items_give_a_line_every_interval_between_tenths() {
        let mut p = PlainPacing::new(PLAIN_INTERVAL);
        // 100 items, one every 10 s: a tenth is 100 s, so the 30 s lines come between.
        let due: Vec<u64> = (1..=100u64)
            .filter(|&d| p.due(d, 100, secs(10 * d)))
            .collect();
        assert_eq!(&due[..4], &[3, 6, 9, 10]);
        assert_eq!(*due.last().unwrap(), 100);
        let gaps_ok = due.windows(2).all(|w| (w[1] - w[0]) * 10 <= 30);
        assert!(gaps_ok, "{due:?}");
    }

    #[test]
    fn an_unknown_total_gives_lines_by_time_alone() {
        let mut p = PlainPacing::new(PLAIN_INTERVAL);
        let due: Vec<u64> = (1..=10u64).filter(|&d| p.due(d, 0, secs(20 * d))).collect();
        assert_eq!(due, [2, 4, 6, 8, 10]);
    }
}
