//! The progress bar of Monte Carlo runs (standard error, terminals only).

use std::io::{self, Write};

/// A progress bar of Monte Carlo runs on standard error, drawn only when it is a terminal (so logs
/// and pipes stay clean): `[#####     ] 120/540 runs, 48 runs/s, 9 s left`, redrawn at most every
/// 1 % of the work. The clock starts at the first report of a campaign (earlier stages do not
/// count towards the rate), and a new total (the next unit's campaign) starts a new bar. Safe to
/// call from the campaign's worker threads.
pub struct RunProgress {
    tty: bool,
    /// (start of the current bar, its total, runs done when last drawn).
    state: std::sync::Mutex<Option<(std::time::Instant, usize, usize)>>,
}

impl Default for RunProgress {
    fn default() -> Self {
        Self::new()
    }
}

impl RunProgress {
    /// A bar, drawn from the first update.
    pub fn new() -> Self {
        use std::io::IsTerminal;
        RunProgress {
            tty: io::stderr().is_terminal(),
            state: std::sync::Mutex::new(None),
        }
    }

    /// `done` of `total` runs finished.
    pub fn update(&self, done: usize, total: usize) {
        if !self.tty || total == 0 {
            return;
        }
        let Ok(mut state) = self.state.lock() else {
            return;
        };
        let (t0, _, last) = match *state {
            Some((t0, t, last)) if t == total && done >= last => (t0, t, last),
            // A new campaign: a new bar.
            _ => (std::time::Instant::now(), total, 0),
        };
        let step = (total / 100).max(1);
        if done == total || done >= last + step || done < step {
            let frac = done as f64 / total as f64;
            let width = 40;
            let filled = ((frac * width as f64) as usize).min(width);
            let rate = done as f64 / t0.elapsed().as_secs_f64().max(1e-9);
            let eta = total.saturating_sub(done) as f64 / rate.max(1e-9);
            let mut e = io::stderr().lock();
            let _ = write!(
                e,
                "\r[{}{}] {done}/{total} runs, {rate:.0} runs/s, {eta:.0} s left ",
                "#".repeat(filled),
                " ".repeat(width - filled)
            );
            if done == total {
                let _ = writeln!(e);
            }
            *state = Some((t0, total, done));
        } else {
            *state = Some((t0, total, last));
        }
    }
}
