//! Progress off a terminal: plain lines on standard error, in the documented format
//! (docs/outputs.md), never on standard output. No timing is asserted: the interval is set with
//! the hidden `--progress-every` (0: a line at every report).

use std::fs::File;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Run dyndiag with standard error sent to a file (not a terminal); the output and that file's text.
fn run_to_file(args: &[&str], dir: &Path) -> (Output, String) {
    let err = dir.join("stderr.txt");
    let o = Command::new(env!("CARGO_BIN_EXE_dyndiag"))
        .args(args)
        .current_dir(repo_root())
        .stderr(Stdio::from(File::create(&err).unwrap()))
        .output()
        .expect("run dyndiag");
    (o, std::fs::read_to_string(&err).unwrap())
}

/// A counted progress line, `dyndiag: LABEL: DONE/TOTAL runs (P %), S s elapsed[, about L s left]`:
/// (done, total, per cent, whether it estimates the time left).
fn counted(line: &str, label: &str) -> Option<(usize, usize, usize, bool)> {
    let rest = line.strip_prefix(&format!("dyndiag: {label}: "))?;
    let (counts, rest) = rest.split_once(" runs (")?;
    let (done, total) = counts.split_once('/')?;
    let (pct, rest) = rest.split_once(" %), ")?;
    let (elapsed, left) = rest.split_once(" s elapsed")?;
    let number = |s: &str| s.parse::<f64>().ok().filter(|x| x.is_finite() && *x >= 0.0);
    number(elapsed)?;
    let estimates = match left {
        "" => false,
        l => {
            number(l.strip_prefix(", about ")?.strip_suffix(" s left")?)?;
            true
        }
    };
    Some((
        done.parse().ok()?,
        total.parse().ok()?,
        pct.parse().ok()?,
        estimates,
    ))
}

/// The ticker's line before the first run is done (a slow machine may print it).
fn waiting(line: &str) -> bool {
    line.strip_prefix("dyndiag: evaluate: no run finished yet, ")
        .and_then(|l| l.strip_suffix(" s elapsed"))
        .is_some_and(|s| s.parse::<f64>().is_ok())
}

fn evaluate_args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "evaluate",
        "examples/auv/gravimeter.toml",
        "--runs",
        "12",
        "--fault-free-runs",
        "4",
        "--tuning-runs",
        "4",
        "--fault-sizes",
        "0.1,1.0",
        "--disturbance-scales",
        "0.5",
        "--threads",
        "2",
        "--out",
        out,
    ];
    a.extend(extra);
    a
}

#[test]
fn evaluate_off_a_terminal_ends_with_a_plain_100_per_cent_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ev");
    let (o, err) = run_to_file(&evaluate_args(out.to_str().unwrap(), &[]), dir.path());
    assert!(o.status.success(), "{err}");
    // Every line is a progress line in the documented format (the default interval is 10 s, so
    // a short campaign may have only the last), and the last one says every run is done.
    let lines: Vec<_> = err.lines().filter(|l| !waiting(l)).collect();
    assert!(!lines.is_empty(), "no progress at all");
    for l in &lines {
        let (done, total, pct, _) = counted(l, "evaluate").unwrap_or_else(|| panic!("{l:?}"));
        assert!(done <= total && pct == done * 100 / total, "{l}");
    }
    let (done, total, pct, estimates) = counted(lines.last().unwrap(), "evaluate").unwrap();
    assert_eq!((done, pct, estimates), (total, 100, false), "{err}");
    // Nothing of it on standard output, nor a carriage return anywhere.
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(!stdout.contains("dyndiag: evaluate:"), "{stdout}");
    assert!(!err.contains('\r'), "{err:?}");
}

#[test]
fn at_every_report_the_counts_rise_to_the_total() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ev");
    let (o, err) = run_to_file(
        &evaluate_args(out.to_str().unwrap(), &["--progress-every", "0"]),
        dir.path(),
    );
    assert!(o.status.success(), "{err}");
    let counts: Vec<(usize, usize, usize, bool)> = err
        .lines()
        .filter(|l| !waiting(l))
        .map(|l| counted(l, "evaluate").unwrap_or_else(|| panic!("{l:?} in\n{err}")))
        .collect();
    // Blocks of runs finish one by one: many lines, counts that never go back, one total.
    assert!(counts.len() >= 3, "{err}");
    let total = counts[0].1;
    assert!(counts.iter().all(|c| c.1 == total), "{err}");
    assert!(counts.windows(2).all(|w| w[0].0 <= w[1].0), "{err}");
    let distinct = counts.windows(2).filter(|w| w[0].0 < w[1].0).count();
    assert!(distinct >= 2, "{err}");
    assert_eq!(counts.last().unwrap().0, total, "{err}");
    // Every line before the last estimates the time left once a run is done.
    assert!(
        counts[..counts.len() - 1].iter().all(|c| c.3 || c.0 == 0),
        "{err}"
    );
    assert_eq!(
        counts.iter().filter(|c| c.0 == total).count(),
        1,
        "one final line: {err}"
    );
}

#[test]
fn quiet_shows_no_progress() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("ev");
    let (o, err) = run_to_file(
        &evaluate_args(out.to_str().unwrap(), &["--quiet", "--progress-every", "0"]),
        dir.path(),
    );
    assert!(o.status.success(), "{err}");
    assert_eq!(err, "");
    assert!(out.join("results.json").exists());
}

#[test]
fn design_optimise_says_when_each_bank_starts_and_ends_and_keeps_json_on_stdout_pure() {
    let dir = tempfile::tempdir().unwrap();
    let (o, err) = run_to_file(
        &[
            "design",
            "examples/dc-motor/motor.toml",
            "--optimise",
            "--json",
            "-",
            "--progress-every",
            "0",
        ],
        dir.path(),
    );
    assert!(o.status.success(), "{err}");
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).expect("stdout is JSON only");
    let banks: Vec<&str> = json
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["bank"].as_str().unwrap())
        .collect();
    assert!(!banks.is_empty());
    for b in banks {
        let start = format!("dyndiag: optimising the poles of bank {b} …");
        let end = format!("dyndiag: bank {b}: poles optimised in ");
        let i = err
            .lines()
            .position(|l| l == start)
            .unwrap_or_else(|| panic!("{start}: {err}"));
        let j = err
            .lines()
            .position(|l| l.starts_with(&end))
            .unwrap_or_else(|| panic!("{end}: {err}"));
        assert!(i < j, "{err}");
    }
    // Between them, only the ticker's lines.
    for l in err.lines() {
        assert!(
            l.starts_with("dyndiag: optimising the poles of bank ")
                || l.starts_with("dyndiag: bank ")
                || (l.starts_with("dyndiag: design: optimising the poles of bank ")
                    && l.contains(": still going, ")),
            "{l:?}"
        );
    }
}
