//! Milliseconds per run of dyndiag's lanes path against its NumPy peer (`bench/numpy_campaign.py`,
//! and its numba variant when numba is installed), measured in the same run on one thread.
//!
//! The work is the same on both sides: R simulated runs of `examples/auv/gravimeter.toml` (6001
//! samples each: the exact plant with its harmonics, the fault switched periodically, AR(1) noise)
//! and one bank's decisions, for the Luenberger bank and for the interval bank, at R = 1000 and
//! R = 5000. dyndiag runs blocks of 8 runs as a campaign's worker does (`Simulator::run_block_into`,
//! `run_bank_block`); its set-up (reading the file, the simulator's steppers, the design) is outside
//! the timing, as the peer's (reading, discretisation, design, numba's compilation) is.
//!
//! Repetitions are interleaved (dyndiag, NumPy, numba, dyndiag, NumPy, numba, …) so that a change of
//! load on a shared machine falls on every contestant; the table gives the smallest of the
//! repetitions and their range, wall and CPU (this thread's for dyndiag, the Python process's as the
//! script measures it). The wrong-decision shares of the two sides are printed and checked to agree
//! within statistical tolerance (different random streams: SplitMix64 here, PCG64 there).
//!
//! Run: `cargo bench -p dyndiag-functional --bench peer`. The interpreter is `$DYNDIAG_PYTHON`, else
//! `.venv/bin/python` at the repository's root (see `bench/README.md` for the set-up); without NumPy
//! only dyndiag is timed. Without `--bench` (e.g. under `cargo test --benches`) it runs a few runs
//! once, without Python, as a smoke test.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use dyndiag_functional::bank::{BankDesign, design, run_bank_block};
use dyndiag_functional::batch::LANES;
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, hypotheses};
use dyndiag_plant::{BankKind, Plant};

/// Runs simulated and evaluated together, as a campaign's worker (`dyndiag_campaign::RUN_BLOCK`).
const BLOCK: usize = 2 * LANES;

/// Interleaved repetitions of every measurement.
const REPS: usize = 3;

/// One measurement: wall and CPU seconds, wrong decisions and decisions.
#[derive(Clone, Copy, Debug)]
struct Sample {
    wall: f64,
    cpu: f64,
    wrong: usize,
    total: usize,
}

/// The contestants, in the order of the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Who {
    Dyndiag,
    NumPy,
    Numba,
}

fn main() {
    let bench_mode = std::env::args().any(|a| a == "--bench");
    let root = PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    let root = root.canonicalize().unwrap_or(root);
    let plant = Plant::load(root.join("examples/auv/gravimeter.toml")).expect("example");
    let hyps = hypotheses(&plant, None).expect("hypotheses");
    let sim = Simulator::new(&plant, hyps.clone());
    let settings = RunSettings {
        fault: Some(0),
        disturbance_scale: 1.0,
        keep_states: false,
    };
    let banks: Vec<(&str, BankDesign)> = [
        (BankKind::Luenberger, "luenberger"),
        (BankKind::Interval, "interval"),
    ]
    .into_iter()
    .map(|(kind, name)| {
        let b = plant
            .banks
            .iter()
            .find(|b| b.kind() == kind)
            .expect("a bank of the kind");
        (name, design(&plant, b, &hyps, 1.0).expect("design"))
    })
    .collect();

    let (run_counts, reps, python) = if bench_mode {
        (vec![1000, 5000], REPS, find_python(&root))
    } else {
        (vec![BLOCK + 3], 1, Python::Skipped)
    };
    let (numpy, numba) = match &python {
        Python::Found { numba, .. } => (true, *numba),
        _ => (false, false),
    };
    match &python {
        Python::Found { exe, versions, .. } => println!("peer: {} ({versions})", exe.display()),
        Python::Missing(why) => println!("NumPy peer unavailable ({why}): timing dyndiag only"),
        Python::Skipped => println!("smoke test (no --bench): {} runs, once, no Python", BLOCK + 3),
    }
    if numpy && !numba {
        println!("numba unavailable: NumPy only");
    }

    let samples = plant.simulation.samples();
    // Every contestant's repetitions of one cell, interleaved, and dyndiag's per-run shares of
    // wrong decisions; `check` = (fault size, disturbance scale) for the peer when not as written.
    let measure = |sim: &Simulator,
                   bank: &BankDesign,
                   settings: &RunSettings,
                   (name, runs, reps): (&str, usize, usize),
                   check: Option<(f64, f64)>| {
        let mut got: Vec<(Who, Vec<Sample>)> = vec![(Who::Dyndiag, Vec::new())];
        if numpy {
            got.push((Who::NumPy, Vec::new()));
        }
        if numba {
            got.push((Who::Numba, Vec::new()));
        }
        let mut per_run_shares = Vec::new();
        for _ in 0..reps {
            for (who, taken) in &mut got {
                let s = match (*who, &python) {
                    (Who::Dyndiag, _) => {
                        let (s, shares) = time_dyndiag(&plant, sim, bank, settings, runs);
                        per_run_shares = shares;
                        s
                    }
                    (_, Python::Found { exe, .. }) => {
                        let peer = Peer {
                            bank: name,
                            runs,
                            samples,
                            numba: *who == Who::Numba,
                            check,
                        };
                        time_peer(exe, &root, &peer)
                            .unwrap_or_else(|e| panic!("{name}, {runs} runs, {who:?}: {e}"))
                    }
                    _ => unreachable!("a Python contestant without Python"),
                };
                taken.push(s);
            }
        }
        (got, per_run_shares)
    };
    let mut rows = Vec::new();
    for (name, bank) in &banks {
        for &runs in &run_counts {
            let (got, shares) = measure(&sim, bank, &settings, (name, runs, reps), None);
            rows.push((name.to_string(), runs, got, shares));
        }
    }
    // At the file's fault (Ke +10 %) and full disturbances the interval bank is wrong or
    // undetermined at every decision on both sides, which checks little: its decisions are also
    // compared, untimed, at a fault of 50 % under half the disturbances (about 60 % wrong).
    let mut checks: Vec<_> = rows.iter().map(|(n, r, g, s)| (n.clone(), *r, g, s)).collect();
    let extra = numpy.then(|| {
        let (size, scale) = (0.5, 0.5);
        let hyps = hypotheses(&plant, Some(size)).expect("hypotheses");
        let sim = Simulator::new(&plant, hyps.clone());
        let b = plant
            .banks
            .iter()
            .find(|b| b.kind() == BankKind::Interval)
            .expect("an interval bank");
        let bank = design(&plant, b, &hyps, scale).expect("design");
        let settings = RunSettings {
            disturbance_scale: scale,
            ..settings.clone()
        };
        let runs = 200;
        let (got, shares) = measure(&sim, &bank, &settings, ("interval", runs, 1), Some((size, scale)));
        (
            format!("interval, fault size {size}, disturbances ×{scale} (not timed)"),
            runs,
            got,
            shares,
        )
    });
    if let Some((n, r, g, s)) = &extra {
        checks.push((n.clone(), *r, g, s));
    }

    println!();
    println!(
        "plant + one bank (2 observers, decisions), gravimeter, {} samples per run, one thread; \
         ms per run, smallest of {reps} interleaved repetitions (range):",
        plant.simulation.samples()
    );
    println!();
    println!(
        "| bank | R | dyndiag lanes, wall | dyndiag lanes, CPU | NumPy, wall | NumPy, CPU | numba, wall \
         | numba, CPU | NumPy / dyndiag (wall, CPU) | numba / dyndiag (wall, CPU) |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for (name, runs, got, _) in &rows {
        let find = |w: Who| got.iter().find(|(x, _)| *x == w).map(|(_, s)| s.as_slice());
        let d = find(Who::Dyndiag).expect("dyndiag");
        let cell = |s: Option<&[Sample]>, f: fn(&Sample) -> f64| {
            s.map_or("–".to_string(), |s| {
                let (lo, hi) = range(s, f);
                format!(
                    "{:.3} ({:.3}–{:.3})",
                    lo * 1e3 / *runs as f64,
                    lo * 1e3 / *runs as f64,
                    hi * 1e3 / *runs as f64
                )
            })
        };
        let ratio = |s: Option<&[Sample]>| {
            s.map_or("–".to_string(), |s| {
                format!(
                    "{:.2}, {:.2}",
                    range(s, |x| x.wall).0 / range(d, |x| x.wall).0,
                    range(s, |x| x.cpu).0 / range(d, |x| x.cpu).0
                )
            })
        };
        let (np, nb) = (find(Who::NumPy), find(Who::Numba));
        println!(
            "| {name} | {runs} | {} | {} | {} | {} | {} | {} | {} | {} |",
            cell(Some(d), |x| x.wall),
            cell(Some(d), |x| x.cpu),
            cell(np, |x| x.wall),
            cell(np, |x| x.cpu),
            cell(nb, |x| x.wall),
            cell(nb, |x| x.cpu),
            ratio(np),
            ratio(nb),
        );
    }

    // The sanity check: both sides make the same decisions up to sampling error. The runs are
    // independent, the decisions within a run are not, so the standard error is that of the mean of
    // the per-run shares (dyndiag's, taken for the peer's too: same distribution); the tolerance is
    // 4 standard errors of the difference, plus 0.2 percentage points for what the two do
    // differently by design (rounding, the switching evaluated per sample; see bench/README.md).
    println!();
    println!(
        "wrong decisions (undetermined counted as wrong), % of the decisions; tolerance: 4 standard \
         errors of the difference (from dyndiag's per-run shares) + 0.2 points:"
    );
    println!();
    println!("| bank | R | dyndiag | NumPy | numba | tolerance | agree |");
    println!("|---|---:|---:|---:|---:|---:|---|");
    let mut disagree = false;
    for (name, runs, got, shares) in checks {
        let share = |w: Who| {
            got.iter().find(|(x, _)| *x == w).map(|(_, s)| {
                let s = s[0];
                100.0 * s.wrong as f64 / s.total.max(1) as f64
            })
        };
        let d = share(Who::Dyndiag).expect("dyndiag");
        let tol = 4.0 * std::f64::consts::SQRT_2 * 100.0 * std_error(shares) + 0.2;
        let peers = [share(Who::NumPy), share(Who::Numba)];
        let ok = peers.iter().flatten().all(|p| (p - d).abs() <= tol);
        disagree |= !ok;
        let pct = |p: Option<f64>| p.map_or("–".to_string(), |p| format!("{p:.2}"));
        println!(
            "| {name} | {runs} | {d:.2} | {} | {} | ±{tol:.2} | {} |",
            pct(peers[0]),
            pct(peers[1]),
            if peers.iter().all(Option::is_none) {
                "–"
            } else if ok {
                "yes"
            } else {
                "**NO**"
            }
        );
    }
    assert!(
        !disagree,
        "dyndiag's wrong decisions and the peer's differ beyond the statistical tolerance"
    );
}

/// Smallest and largest of `f` over the repetitions.
fn range(s: &[Sample], f: fn(&Sample) -> f64) -> (f64, f64) {
    s.iter()
        .map(f)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(x), hi.max(x))
        })
}

/// Standard error of the mean of `xs` (0 for fewer than two).
fn std_error(xs: &[f64]) -> f64 {
    let n = xs.len() as f64;
    if xs.len() < 2 {
        return 0.0;
    }
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (var / n).sqrt()
}

/// CPU time of this thread so far (Linux: `/proc/thread-self/schedstat`), `None` elsewhere.
fn thread_cpu() -> Option<Duration> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = s.split_whitespace().next()?.parse().ok()?;
    Some(Duration::from_nanos(ns))
}

/// dyndiag's runs `0..runs` (seed 1, cell 0) of the plant + `bank` in blocks of [`BLOCK`] runs in
/// lanes, timed; with every run's share of wrong decisions.
fn time_dyndiag(
    plant: &Plant,
    sim: &Simulator,
    bank: &BankDesign,
    settings: &RunSettings,
    runs: usize,
) -> (Sample, Vec<f64>) {
    let (mut trajs, mut rngs) = (Vec::new(), Vec::with_capacity(BLOCK));
    let mut per_run = Vec::with_capacity(runs);
    let (t, c) = (Instant::now(), thread_cpu());
    let (mut wrong, mut total) = (0, 0);
    for r0 in (0..runs).step_by(BLOCK) {
        rngs.clear();
        rngs.extend((r0..(r0 + BLOCK).min(runs)).map(|r| Rng::for_run(1, 0, r as u64)));
        sim.run_block_into(plant, settings, &mut rngs, &mut trajs);
        for run in run_bank_block(plant, bank, &trajs) {
            let w = run
                .decisions
                .iter()
                .filter(|d| d.decided != Some(d.truth))
                .count();
            wrong += w;
            total += run.decisions.len();
            per_run.push(w as f64 / run.decisions.len().max(1) as f64);
        }
    }
    let wall = t.elapsed().as_secs_f64();
    let cpu = c.zip(thread_cpu()).map_or(wall, |(a, b)| (b - a).as_secs_f64());
    let s = Sample {
        wall,
        cpu,
        wrong,
        total,
    };
    (s, per_run)
}

/// The interpreter that runs the peer.
enum Python {
    Found {
        exe: PathBuf,
        numba: bool,
        versions: String,
    },
    Missing(String),
    Skipped,
}

/// `$DYNDIAG_PYTHON`, else `.venv/bin/python` under `root`, if it imports what the peer needs.
fn find_python(root: &Path) -> Python {
    let exe = std::env::var_os("DYNDIAG_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join(".venv/bin/python"));
    let probe = |code: &str| {
        Command::new(&exe)
            .args(["-c", code])
            .output()
            .ok()
            .filter(|o| o.status.success())
            .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
    };
    let Some(mut versions) = probe(
        "import numpy, scipy, control; \
         print(f'numpy {numpy.__version__}, scipy {scipy.__version__}, control {control.__version__}')",
    ) else {
        return Python::Missing(format!(
            "{} with numpy, scipy and control not found; set DYNDIAG_PYTHON or see bench/README.md",
            exe.display()
        ));
    };
    let numba = probe("import numba; print(numba.__version__)");
    if let Some(v) = &numba {
        versions += &format!(", numba {v}");
    }
    Python::Found {
        exe,
        numba: numba.is_some(),
        versions,
    }
}

/// What the peer is asked for.
struct Peer<'a> {
    bank: &'a str,
    runs: usize,
    /// dyndiag's samples per run, which the peer's must equal.
    samples: usize,
    numba: bool,
    /// (`--fault-size`, `--disturbance-scale`), `None` for the file as written.
    check: Option<(f64, f64)>,
}

/// One invocation of `bench/numpy_campaign.py` (seed 1): its timed part, as it reports it.
fn time_peer(exe: &Path, root: &Path, p: &Peer) -> Result<Sample, String> {
    let (runs, samples) = (p.runs, p.samples);
    let mut cmd = Command::new(exe);
    cmd.arg(root.join("bench/numpy_campaign.py"))
        .args(["--bank", p.bank, "--runs", &runs.to_string(), "--seed", "1"])
        .current_dir(root);
    if p.numba {
        cmd.arg("--numba");
    }
    if let Some((size, scale)) = p.check {
        cmd.args([
            "--fault-size",
            &size.to_string(),
            "--disturbance-scale",
            &scale.to_string(),
        ]);
    }
    let out = cmd.output().map_err(|e| format!("{}: {e}", exe.display()))?;
    let stdout = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        return Err(format!(
            "exit {}: {}{}",
            out.status,
            stdout,
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let field = |key: &str| {
        stdout
            .lines()
            .find_map(|l| l.strip_prefix(key).map(|x| x.trim().to_string()))
            .ok_or_else(|| format!("no `{key}` in the output: {stdout}"))
    };
    let num = |key: &str| -> Result<f64, String> {
        field(key)?.parse::<f64>().map_err(|e| format!("`{key}`: {e}"))
    };
    let theirs = num("samples ")?;
    if theirs != samples as f64 {
        return Err(format!(
            "the peer simulated {theirs} samples per run, dyndiag {samples}"
        ));
    }
    // "wrong_decisions W of T (P %)"
    let wd = field("wrong_decisions ")?;
    let mut it = wd.split_whitespace();
    let wrong = it.next().and_then(|x| x.parse().ok());
    let total = it.nth(1).and_then(|x| x.parse().ok());
    let (Some(wrong), Some(total)) = (wrong, total) else {
        return Err(format!("unreadable wrong_decisions: {wd}"));
    };
    Ok(Sample {
        wall: num("ms_per_run ")? * runs as f64 / 1e3,
        cpu: num("cpu_ms_per_run ")? * runs as f64 / 1e3,
        wrong,
        total,
    })
}
