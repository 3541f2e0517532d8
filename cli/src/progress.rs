//! The progress bar that long commands draw on stderr when it is a terminal.

use std::io::{self, IsTerminal, Write};
use std::time::{Duration, Instant};

/// A bar appears once the work is expected to take longer than this.
const SHOW_AFTER: Duration = Duration::from_secs(1);
/// The bar is redrawn at most this often.
const REDRAW_AFTER: Duration = Duration::from_millis(100);
/// Characters between the brackets.
const WIDTH: usize = 30;

/// What the bar shows beside itself.
#[derive(Debug, Clone, Copy)]
pub enum Count {
    /// The share done, as a percentage.
    Percent,
    /// Units done of the total, `done/total`.
    OfTotal,
}

/// A progress bar over `total` units of work: drawn only when stderr is a
/// terminal and the work is expected to last longer than [`SHOW_AFTER`].
pub struct ProgressBar<'a> {
    terminal: Option<&'a mut dyn Write>,
    total: usize,
    count: Count,
    started: Instant,
    last_draw: Option<Instant>,
}

impl<'a> ProgressBar<'a> {
    /// A bar for `total` units of work begun at `started`, drawn on `err`.
    pub fn new(total: usize, count: Count, started: Instant, err: &'a mut dyn Write) -> Self {
        let terminal = if io::stderr().is_terminal() { Some(err) } else { None };
        ProgressBar { terminal, total, count, started, last_draw: None }
    }

    /// Whether the bar can appear at all (stderr is a terminal).
    pub fn can_show(&self) -> bool {
        self.terminal.is_some()
    }

    /// Shows that `done` units are finished, if the work is expected to last
    /// long enough and the bar was not drawn a moment ago.
    pub fn update(&mut self, done: usize) {
        let Some(w) = self.terminal.as_mut() else { return };
        if done == 0 {
            return;
        }
        let now = Instant::now();
        let elapsed = now - self.started;
        let expected = elapsed.mul_f64(self.total as f64 / done as f64);
        if expected < SHOW_AFTER || self.last_draw.is_some_and(|t| now - t < REDRAW_AFTER) {
            return;
        }
        self.last_draw = Some(now);
        let fraction = done as f64 / self.total.max(1) as f64;
        let filled = ((fraction * WIDTH as f64) as usize).min(WIDTH);
        let count = match self.count {
            Count::Percent => format!("{:3.0}%", 100.0 * fraction),
            Count::OfTotal => format!("{done}/{}", self.total),
        };
        let line =
            format!("\r[{}{}] {count}  {:.1} s", "#".repeat(filled), " ".repeat(WIDTH - filled), elapsed.as_secs_f64());
        let _ = w.write_all(line.as_bytes());
        let _ = w.flush();
    }

    /// Clears the bar, if one was drawn.
    pub fn finish(&mut self) {
        if self.last_draw.is_some() {
            if let Some(w) = self.terminal.as_mut() {
                let _ = w.write_all(b"\r\x1b[K");
                let _ = w.flush();
            }
        }
    }
}
