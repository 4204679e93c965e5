//! Progress of long commands, on standard error only (standard output stays the command's own).
//!
//! On a terminal an `indicatif` bar (counted work: Monte Carlo runs) or spinner (a stage whose
//! length is unknown: a pole search, a fault simulation, a live run). Anywhere else (a pipe, a file,
//! CI) plain lines, at most one per `--progress-every` interval (10 s; also at least one per
//! interval while the work goes on, from a ticker thread) and a final line when counted work is
//! done (docs/outputs.md):
//!
//! ```text
//! dyndiag: evaluate: 1200/6000 runs (20 %), 35 s elapsed, about 140 s left
//! dyndiag: evaluate: 6000/6000 runs (100 %), 174 s elapsed
//! dyndiag: design: optimising the poles of bank tang: still going, 20 s elapsed
//! ```
//!
//! `--quiet` shows none of it (warnings are still written). Reports may come from the campaign's
//! worker threads in any order: the count is the largest reported, and the clock of a stage starts
//! when the stage starts, never at a report.

use std::io::{self, IsTerminal, Write};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, OnceLock};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// The interval between progress lines when standard error is not a terminal.
pub const DEFAULT_EVERY: Duration = Duration::from_secs(10);

/// The ticker's interval when lines are asked for at every report (`--progress-every 0`): a stage
/// without reports still says it is alive, without flooding.
const TICK_FLOOR: Duration = Duration::from_secs(1);

/// How progress is shown, from the command line (`--quiet`, `--progress-every`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// No progress at all.
    pub quiet: bool,
    /// Interval between lines off a terminal; zero: a line at every report.
    pub every: Duration,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            quiet: false,
            every: DEFAULT_EVERY,
        }
    }
}

static SETTINGS: OnceLock<Settings> = OnceLock::new();

/// Set how progress is shown, once, before any command runs.
pub fn configure(settings: Settings) {
    let _ = SETTINGS.set(settings);
}

fn settings() -> Settings {
    SETTINGS.get().copied().unwrap_or_default()
}

/// Counted work of one stage: the largest count reported, its total, and the clock of the stage.
#[derive(Clone, Debug, PartialEq)]
pub struct Tally {
    start: Instant,
    done: usize,
    total: usize,
}

/// What a report changed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Change {
    /// Nothing: a report of fewer runs than already reported (a worker that finished earlier but
    /// reported later), or a zero total.
    None,
    /// The first report of new work (a total not seen before in this stage).
    Started,
    /// More runs done, not all.
    Advanced,
    /// Every run done.
    Completed,
}

impl Tally {
    /// No work yet; the clock started at `start`.
    pub fn new(start: Instant) -> Self {
        Tally {
            start,
            done: 0,
            total: 0,
        }
    }

    /// Take in `done` of `total` runs. A smaller `done` than already seen changes nothing (and
    /// never restarts the clock); a new `total` is new work: the count starts again from this
    /// report, the clock from `now` (the clock of the stage's first work is the stage's own).
    pub fn report(&mut self, done: usize, total: usize, now: Instant) -> Change {
        if total == 0 {
            return Change::None;
        }
        let done = done.min(total);
        if total != self.total {
            if self.total != 0 {
                self.start = now;
            }
            self.total = total;
            self.done = done;
            return if done == total {
                Change::Completed
            } else {
                Change::Started
            };
        }
        if done <= self.done {
            return Change::None;
        }
        self.done = done;
        if done == total {
            Change::Completed
        } else {
            Change::Advanced
        }
    }

    /// Runs done and the total (0 before any report).
    pub fn counts(&self) -> (usize, usize) {
        (self.done, self.total)
    }

    /// Whether every run is done.
    pub fn complete(&self) -> bool {
        self.total > 0 && self.done == self.total
    }

    /// Time since the clock started.
    pub fn elapsed(&self, now: Instant) -> Duration {
        now.saturating_duration_since(self.start)
    }

    /// Runs per second so far; `None` before the first run or the first instant.
    pub fn rate(&self, now: Instant) -> Option<f64> {
        let s = self.elapsed(now).as_secs_f64();
        (self.done > 0 && s > 0.0).then(|| self.done as f64 / s)
    }

    /// Time left at the rate so far; `None` before the first run and when every run is done.
    pub fn left(&self, now: Instant) -> Option<Duration> {
        if self.done >= self.total {
            return None;
        }
        let rate = self.rate(now)?;
        Some(Duration::from_secs_f64((self.total - self.done) as f64 / rate))
    }

    /// Whole per cent done, 100 only when every run is.
    pub fn percent(&self) -> usize {
        self.done
            .saturating_mul(100)
            .checked_div(self.total)
            .map_or(0, |p| p.min(100))
    }

    /// `dyndiag: LABEL: 1200/6000 runs (20 %), 35 s elapsed, about 140 s left`.
    pub fn line(&self, label: &str, now: Instant) -> String {
        let mut s = format!(
            "dyndiag: {label}: {}/{} runs ({} %), {} s elapsed",
            self.done,
            self.total,
            self.percent(),
            seconds(self.elapsed(now))
        );
        if let Some(left) = self.left(now) {
            s.push_str(&format!(", about {} s left", seconds(left)));
        }
        s
    }
}

/// Seconds as a line says them: a tenth below 10 s, whole seconds from there.
pub fn seconds(d: Duration) -> String {
    let s = d.as_secs_f64();
    if s < 9.95 {
        format!("{s:.1}")
    } else {
        format!("{s:.0}")
    }
}

/// How this process shows progress.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Mode {
    Quiet,
    Terminal,
    Lines,
}

/// A stage: what is being done (`None`: the command's work as a whole), its clock and counts, and
/// its bar on a terminal.
struct Stage {
    what: Option<String>,
    tally: Tally,
    bar: Option<ProgressBar>,
}

struct State {
    stage: Option<Stage>,
    /// When a line was last written (or the current stage started): the next is due an interval
    /// later.
    last_line: Instant,
    stop: bool,
}

struct Shared {
    label: String,
    mode: Mode,
    every: Duration,
    state: Mutex<State>,
    wake: Condvar,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, State> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The line of the stage in force for the ticker: `None` when nothing is going on.
    fn tick_line(&self, stage: &Stage, now: Instant) -> Option<String> {
        if stage.tally.complete() {
            return None;
        }
        let secs = seconds(stage.tally.elapsed(now));
        Some(match (&stage.what, stage.tally.counts().1) {
            (_, total) if total > 0 => stage.tally.line(&self.label, now),
            (Some(what), _) => format!("dyndiag: {}: {what}: still going, {secs} s elapsed", self.label),
            (None, _) => format!("dyndiag: {}: no run finished yet, {secs} s elapsed", self.label),
        })
    }
}

fn write_line(line: &str) {
    let _ = writeln!(io::stderr().lock(), "{line}");
}

fn style(template: &str) -> ProgressStyle {
    ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar())
}

fn spinner_style() -> ProgressStyle {
    style("{prefix}: {spinner} {msg}, {elapsed}")
}

fn bar_style() -> ProgressStyle {
    style("{prefix}: [{wide_bar}] {pos}/{len} runs ({percent} %), {elapsed} elapsed, about {eta} left")
        .progress_chars("#>-")
}

fn done_style() -> ProgressStyle {
    style("{prefix}: [{wide_bar}] {pos}/{len} runs (100 %), {elapsed} elapsed").progress_chars("#>-")
}

/// The progress of one command (`label`: its name, as lines say it). Safe to report to from any
/// thread; stops its ticker when dropped.
pub struct Progress {
    shared: Arc<Shared>,
    ticker: Option<JoinHandle<()>>,
}

impl Progress {
    /// The progress of command `label`, as the command line asks for it; its first stage (the
    /// command's work, unnamed) starts now.
    pub fn new(label: &str) -> Self {
        let s = settings();
        let mode = if s.quiet {
            Mode::Quiet
        } else if io::stderr().is_terminal() {
            Mode::Terminal
        } else {
            Mode::Lines
        };
        Self::with_mode(label, mode, s.every)
    }

    fn with_mode(label: &str, mode: Mode, every: Duration) -> Self {
        let now = Instant::now();
        let shared = Arc::new(Shared {
            label: label.to_string(),
            mode,
            every,
            state: Mutex::new(State {
                stage: None,
                last_line: now,
                stop: false,
            }),
            wake: Condvar::new(),
        });
        let p = Progress {
            ticker: (mode == Mode::Lines).then(|| {
                let shared = Arc::clone(&shared);
                std::thread::spawn(move || tick(&shared))
            }),
            shared,
        };
        p.begin(None);
        p
    }

    fn begin(&self, what: Option<&str>) {
        let sh = &self.shared;
        let mut st = sh.lock();
        end(&mut st);
        let now = Instant::now();
        let bar = (sh.mode == Mode::Terminal).then(|| {
            let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
            bar.set_style(spinner_style());
            bar.set_prefix(format!("dyndiag: {}", sh.label));
            bar.set_message(what.unwrap_or("working").to_string());
            bar.enable_steady_tick(Duration::from_millis(120));
            bar
        });
        st.stage = Some(Stage {
            what: what.map(str::to_string),
            tally: Tally::new(now),
            bar,
        });
        st.last_line = now;
        sh.wake.notify_all();
    }

    /// A new stage, `what` (`optimising the poles of bank B`): the stage before ends, and off a
    /// terminal the ticker says `WHAT: still going` while it lasts.
    pub fn stage(&self, what: &str) {
        self.begin(Some(what));
    }

    /// `done` of `total` runs of the stage are finished (from any thread, in any order).
    pub fn runs(&self, done: usize, total: usize) {
        let sh = &self.shared;
        if sh.mode == Mode::Quiet {
            return;
        }
        let mut st = sh.lock();
        let now = Instant::now();
        let last_line = st.last_line;
        let Some(stage) = st.stage.as_mut() else {
            return;
        };
        let change = stage.tally.report(done, total, now);
        if change == Change::None {
            return;
        }
        let (done, total) = stage.tally.counts();
        match sh.mode {
            Mode::Terminal => {
                if let Some(bar) = &stage.bar {
                    if change == Change::Started || bar.length() != Some(total as u64) {
                        // The stage's name was said on the line above (`run`'s stages).
                        bar.set_style(bar_style());
                        bar.set_length(total as u64);
                    }
                    bar.set_position(done as u64);
                    if change == Change::Completed {
                        bar.set_style(done_style());
                        bar.finish();
                    }
                }
            }
            Mode::Lines => {
                if change == Change::Completed || now.saturating_duration_since(last_line) >= sh.every {
                    write_line(&stage.tally.line(&sh.label, now));
                    st.last_line = now;
                }
            }
            Mode::Quiet => {}
        }
    }

    /// A line for the record (`dyndiag: optimising the poles of bank B …`), above the bar on a
    /// terminal; none with `--quiet`.
    pub fn note(&self, line: &str) {
        if self.shared.mode == Mode::Quiet {
            return;
        }
        self.say(line);
    }

    /// A warning: written even with `--quiet`.
    pub fn warn(&self, line: &str) {
        self.say(line);
    }

    fn say(&self, line: &str) {
        let st = self.shared.lock();
        match st.stage.as_ref().and_then(|s| s.bar.as_ref()) {
            Some(bar) if !bar.is_finished() => bar.suspend(|| write_line(line)),
            _ => write_line(line),
        }
    }

    /// The stage in force ends (its bar, if done, stays on the terminal; a spinner goes).
    pub fn finish(&self) {
        let mut st = self.shared.lock();
        end(&mut st);
        st.last_line = Instant::now();
    }
}

/// End the stage in force: a finished bar stays, an unfinished one (an error ends the command) is
/// left as it is, a spinner is cleared.
fn end(st: &mut State) {
    if let Some(stage) = st.stage.take() {
        match stage.bar {
            Some(bar) if bar.is_finished() => {}
            Some(bar) if stage.tally.counts().1 > 0 => bar.abandon(),
            Some(bar) => bar.finish_and_clear(),
            None => {}
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        {
            let mut st = self.shared.lock();
            end(&mut st);
            st.stop = true;
            self.shared.wake.notify_all();
        }
        if let Some(t) = self.ticker.take() {
            let _ = t.join();
        }
    }
}

/// Off a terminal: a line at least once per interval while a stage lasts.
fn tick(sh: &Shared) {
    let period = sh.every.max(TICK_FLOOR);
    let mut st = sh.lock();
    while !st.stop {
        let now = Instant::now();
        let due = st.last_line + period;
        if now < due {
            st = sh
                .wake
                .wait_timeout(st, due - now)
                .map_or_else(|p| p.into_inner().0, |r| r.0);
            continue;
        }
        if let Some(line) = st.stage.as_ref().and_then(|s| sh.tick_line(s, now)) {
            write_line(&line);
        }
        st.last_line = now;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(t0: Instant, secs: u64) -> Instant {
        t0 + Duration::from_secs(secs)
    }

    #[test]
    fn rate_and_time_left_follow_the_stage_clock() {
        let t0 = Instant::now();
        let mut t = Tally::new(t0);
        assert_eq!(t.report(1200, 6000, at(t0, 35)), Change::Started);
        let now = at(t0, 35);
        assert!((t.rate(now).unwrap() - 1200.0 / 35.0).abs() < 1e-9);
        // 4800 runs left at 1200 per 35 s: 140 s.
        assert!((t.left(now).unwrap().as_secs_f64() - 140.0).abs() < 1e-6);
        assert_eq!(t.percent(), 20);
        assert_eq!(
            t.line("evaluate", now),
            "dyndiag: evaluate: 1200/6000 runs (20 %), 35 s elapsed, about 140 s left"
        );
        assert_eq!(t.report(6000, 6000, at(t0, 174)), Change::Completed);
        assert_eq!(t.left(at(t0, 174)), None);
        assert_eq!(
            t.line("evaluate", at(t0, 174)),
            "dyndiag: evaluate: 6000/6000 runs (100 %), 174 s elapsed"
        );
    }

    #[test]
    fn nothing_is_estimated_before_the_first_run_or_the_first_instant() {
        let t0 = Instant::now();
        let mut t = Tally::new(t0);
        assert_eq!(t.left(at(t0, 5)), None);
        t.report(0, 100, at(t0, 5));
        assert_eq!(t.rate(at(t0, 5)), None);
        assert_eq!(t.left(at(t0, 5)), None);
        assert_eq!(
            t.line("run", at(t0, 5)),
            "dyndiag: run: 0/100 runs (0 %), 5.0 s elapsed"
        );
        t.report(10, 100, t0);
        assert_eq!(t.rate(t0), None, "no time has passed");
        // 99 of 100 is not 100 %; short times in tenths.
        t.report(99, 100, at(t0, 99));
        assert_eq!(t.percent(), 99);
        assert!(
            t.line("run", at(t0, 99))
                .ends_with("(99 %), 99 s elapsed, about 1.0 s left")
        );
        assert_eq!(seconds(Duration::from_millis(9940)), "9.9");
        assert_eq!(seconds(Duration::from_millis(9960)), "10");
        assert_eq!(seconds(Duration::from_millis(10_400)), "10");
    }

    #[test]
    fn a_late_report_neither_lowers_the_count_nor_restarts_the_clock() {
        let t0 = Instant::now();
        let mut t = Tally::new(t0);
        t.report(40, 100, at(t0, 4));
        // A worker that finished its block at 30 reports after the one at 40.
        assert_eq!(t.report(30, 100, at(t0, 5)), Change::None);
        assert_eq!(t.counts(), (40, 100));
        assert_eq!(t.elapsed(at(t0, 8)), Duration::from_secs(8));
        // The same count again, and a late report after the last: nothing either.
        assert_eq!(t.report(40, 100, at(t0, 6)), Change::None);
        assert_eq!(t.report(100, 100, at(t0, 10)), Change::Completed);
        assert_eq!(t.report(90, 100, at(t0, 11)), Change::None);
        assert!(t.complete());
        assert_eq!(t.elapsed(at(t0, 12)), Duration::from_secs(12));
        // Rate from the stage's start: 100 runs in 10 s … measured at 10 s.
        assert!((t.rate(at(t0, 10)).unwrap() - 10.0).abs() < 1e-9);
    }

    #[test]
    fn the_first_report_keeps_the_stage_clock_and_new_work_starts_its_own() {
        let t0 = Instant::now();
        let mut t = Tally::new(t0);
        t.report(5, 50, at(t0, 20));
        assert_eq!(t.elapsed(at(t0, 20)), Duration::from_secs(20));
        t.report(50, 50, at(t0, 30));
        // Another campaign (another total) in the same stage: its own clock.
        assert_eq!(t.report(3, 70, at(t0, 31)), Change::Started);
        assert_eq!(t.elapsed(at(t0, 41)), Duration::from_secs(10));
        assert_eq!(t.report(0, 0, at(t0, 42)), Change::None);
    }

    #[test]
    fn reports_from_many_threads_end_at_the_total() {
        let lines = Progress::with_mode("test", Mode::Lines, Duration::from_secs(3600));
        let done = std::sync::atomic::AtomicUsize::new(0);
        std::thread::scope(|s| {
            for _ in 0..4 {
                s.spawn(|| {
                    for _ in 0..250 {
                        let d = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
                        lines.runs(d, 1000);
                    }
                });
            }
        });
        let st = lines.shared.lock();
        assert_eq!(st.stage.as_ref().unwrap().tally.counts(), (1000, 1000));
    }
}
