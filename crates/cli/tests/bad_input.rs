//! Inputs the readers accept but the machine cannot honour, and inputs that are wrong: every one is
//! refused with exit status 1 (never an abort or a panic), a message naming the file or flag, the line
//! and the key, and no output created or changed. The size cases run under an address-space limit of
//! 2 GB, so that a refusal that came after a large allocation would fail the test.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const GRAVIMETER: &str = include_str!("../../../examples/auv/gravimeter.toml");
const SOFTWARE: &str = include_str!("../../../examples/auv/software.toml");
const SYSTEM: &str = include_str!("../../../examples/auv/system.toml");
const GRAVIMETER_PAPER: &str = include_str!("../../../examples/auv/gravimeter-paper.toml");

/// Address-space limit of the size cases, KiB.
const LIMIT_KB: u64 = 2 * 1024 * 1024;

fn run(dir: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dyndiag"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run dyndiag")
}

/// `dyndiag ARGS` with its address space limited to [`LIMIT_KB`].
fn run_limited(dir: &Path, args: &[&str]) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {LIMIT_KB} && exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_dyndiag"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run dyndiag under ulimit")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Refused cleanly: exit status 1, no panic or abort, and every `needle` in the message.
fn assert_refused(o: &Output, needles: &[&str]) -> String {
    let e = stderr(o);
    assert_eq!(o.status.code(), Some(1), "status {:?}: {e}", o.status);
    assert!(!e.contains("panicked") && !e.contains("memory allocation"), "{e}");
    for n in needles {
        assert!(e.contains(n), "{n:?} not in:\n{e}");
    }
    e
}

/// A work folder with the example files and an output that exists already (`old.csv`, `old.json`,
/// `old/` holding `results.json`), to see that nothing is changed.
struct Work {
    dir: tempfile::TempDir,
}

const OLD: &[u8] = b"the user's file\n";

impl Work {
    fn new() -> Self {
        let dir = tempfile::tempdir().unwrap();
        for (name, text) in [
            ("gravimeter.toml", GRAVIMETER),
            ("gravimeter-paper.toml", GRAVIMETER_PAPER),
            ("software.toml", SOFTWARE),
            ("system.toml", SYSTEM),
        ] {
            std::fs::write(dir.path().join(name), text).unwrap();
        }
        std::fs::write(dir.path().join("old.csv"), OLD).unwrap();
        std::fs::write(dir.path().join("old.json"), OLD).unwrap();
        std::fs::create_dir(dir.path().join("old")).unwrap();
        std::fs::write(dir.path().join("old").join("results.json"), OLD).unwrap();
        Work { dir }
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    fn write(&self, name: &str, text: &str) -> PathBuf {
        let p = self.path().join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    /// The outputs a command was given: `new*` must not exist, `old*` must hold what they held.
    fn assert_untouched(&self) {
        for name in ["new.csv", "new.json", "new", "new.svg"] {
            assert!(!self.path().join(name).exists(), "{name} was created");
        }
        assert_eq!(std::fs::read(self.path().join("old.csv")).unwrap(), OLD);
        assert_eq!(std::fs::read(self.path().join("old.json")).unwrap(), OLD);
        let old: Vec<_> = std::fs::read_dir(self.path().join("old")).unwrap().collect();
        assert_eq!(old.len(), 1, "old/ gained files");
        assert_eq!(std::fs::read(self.path().join("old/results.json")).unwrap(), OLD);
    }
}

/// The gravimeter example with `from` (once) replaced by `to`.
fn plant(from: &str, to: &str) -> String {
    assert_eq!(GRAVIMETER.matches(from).count(), 1, "{from:?}");
    GRAVIMETER.replacen(from, to, 1)
}

fn line_of(text: &str, needle: &str) -> usize {
    text[..text.find(needle).unwrap_or_else(|| panic!("{needle:?}"))]
        .matches('\n')
        .count()
        + 1
}

// ------------------------------------------------------------------------------------------------
// Sizes

#[test]
fn the_old_documented_maximum_of_samples_is_refused_before_allocating() {
    let w = Work::new();
    let text = plant("duration = 60.0 ", "duration = 999999.0 ");
    w.write("long.toml", &text);
    let at = format!("long.toml:{}:", line_of(&text, "duration = 999999.0"));
    for args in [
        vec!["simulate", "long.toml", "--csv", "new.csv"],
        vec!["simulate", "long.toml", "--csv", "old.csv"],
        vec!["evaluate", "long.toml", "--out", "new"],
        vec!["evaluate", "long.toml", "--out", "old"],
        vec!["design", "long.toml"],
    ] {
        let o = run_limited(w.path(), &args);
        assert_refused(
            &o,
            &[
                &at,
                "simulation.duration",
                "99999901 samples",
                "limit of 10000000",
            ],
        );
    }
    w.assert_untouched();
}

#[test]
fn a_duration_flag_cannot_go_around_the_sample_limit() {
    let w = Work::new();
    for (d, needle) in [
        ("1e12", "1.000e14 samples"),
        ("100000", "10000001 samples"),
        ("0.001", "longer than the sample time"),
        ("inf", "finite"),
    ] {
        for csv in ["new.csv", "old.csv"] {
            let o = run_limited(
                w.path(),
                &["simulate", "gravimeter.toml", "--duration", d, "--csv", csv],
            );
            assert_refused(
                &o,
                &[&format!("--duration {}", d.parse::<f64>().unwrap()), needle],
            );
        }
    }
    // Within the sample limit but beyond what simulate can hold for its CSV.
    let o = run_limited(
        w.path(),
        &[
            "simulate",
            "gravimeter.toml",
            "--duration",
            "90000",
            "--csv",
            "new.csv",
        ],
    );
    assert_refused(&o, &["--duration 90000", "columns", "budget of 8 GiB", "at most"]);
    w.assert_untouched();
}

#[test]
fn ten_thousand_harmonics_are_refused_at_the_first_past_the_limit() {
    let w = Work::new();
    let hs: Vec<String> = (0..10_000)
        .map(|i| {
            format!(
                "    {{ amplitude = 0.0001, period = {} }},",
                4.0 + i as f64 * 0.001
            )
        })
        .collect();
    let text = plant(
        "    { amplitude = 0.006, period = 8.0 },\n",
        &format!("{}\n", hs.join("\n")),
    );
    w.write("sea.toml", &text);
    let line = line_of(&text, "period = 4.256 }");
    for args in [
        vec!["design", "sea.toml"],
        vec!["simulate", "sea.toml", "--csv", "new.csv"],
        vec!["evaluate", "sea.toml", "--out", "old"],
    ] {
        let o = run_limited(w.path(), &args);
        assert_refused(
            &o,
            &[
                &format!("sea.toml:{line}:"),
                "disturbances[0].harmonics[256]",
                "10004 harmonics in all, more than the limit of 256",
            ],
        );
    }
    w.assert_untouched();
}

#[test]
fn runs_beyond_the_limit_are_refused_from_the_flag_and_the_system_file() {
    let w = Work::new();
    for (flag, value, needle) in [
        (
            "--runs",
            "1000000000000",
            "--runs 1000000000000: more than the limit of 1000000 runs per cell",
        ),
        ("--runs", "0", "--runs 0: at least one run per cell"),
        (
            "--fault-free-runs",
            "2000000",
            "--fault-free-runs 2000000: more than the limit",
        ),
        (
            "--tuning-runs",
            "2000000",
            "--tuning-runs 2000000: more than the limit",
        ),
    ] {
        for out in ["new", "old"] {
            let o = run_limited(
                w.path(),
                &["evaluate", "gravimeter.toml", flag, value, "--out", out],
            );
            assert_refused(&o, &[needle]);
        }
    }
    let sys = SYSTEM.replacen("runs = 100 ", "runs = 1000000000000 ", 1);
    w.write("sys.toml", &sys);
    let o = run_limited(w.path(), &["run", "sys.toml", "--out", "new"]);
    assert_refused(
        &o,
        &[
            &format!("sys.toml:{}:", line_of(&sys, "runs = 1000000000000")),
            "units[0].runs",
            "more than the limit of 1000000 runs",
        ],
    );
    // design --optimise: its runs are held at once.
    let o = run_limited(
        w.path(),
        &[
            "design",
            "gravimeter.toml",
            "--optimise",
            "--objective",
            "decisions",
            "--runs",
            "1000000",
            "--json",
            "new.json",
        ],
    );
    assert_refused(&o, &["--runs 1000000", "at most 22365 runs"]);
    w.assert_untouched();
}

#[test]
fn periods_beyond_the_limit_are_refused_from_the_flag_and_the_system_file() {
    let w = Work::new();
    for (p, needle) in [
        ("1000000000000", "more than the limit of 100000000 periods"),
        ("0", "at least one period"),
    ] {
        let o = run_limited(
            w.path(),
            &[
                "live",
                "software.toml",
                "--transport",
                "lockstep",
                "--periods",
                p,
                "--json",
                "new.json",
            ],
        );
        assert_refused(&o, &[&format!("--periods {p}: {needle}")]);
    }
    let o = run_limited(
        w.path(),
        &[
            "live",
            "software.toml",
            "--jitter-us",
            "5000000000",
            "--json",
            "old.json",
        ],
    );
    assert_refused(&o, &["--jitter-us 5000000000: more than the limit"]);
    let sys = SYSTEM.replacen("periods = 60", "periods = 1000000000000", 1);
    w.write("sys.toml", &sys);
    let o = run_limited(w.path(), &["run", "sys.toml", "--out", "old"]);
    assert_refused(
        &o,
        &[
            &format!("sys.toml:{}:", line_of(&sys, "periods = 1000000000000")),
            "computing.live.periods",
        ],
    );
    w.assert_untouched();
}

#[test]
fn a_200000_link_chain_is_refused_with_its_cost() {
    let w = Work::new();
    let n = 200_000;
    let mut g = format!("inputs = [\"M0\"]\noutputs = [\"M{}\"]\nedges = [\n", n - 1);
    for i in 0..n - 1 {
        g.push_str(&format!("  [\"M{i}\", \"M{}\"],\n", i + 1));
    }
    g.push_str("]\n");
    w.write("chain.toml", &g);
    let t0 = std::time::Instant::now();
    for args in [
        vec!["synth", "chain.toml", "--json", "new.json"],
        vec!["synth", "chain.toml", "--json", "old.json"],
        vec![
            "live",
            "chain.toml",
            "--transport",
            "lockstep",
            "--json",
            "new.json",
        ],
    ] {
        let o = run_limited(w.path(), &args);
        assert_refused(
            &o,
            &[
                "chain.toml: chain 0: 200000 links",
                "beyond the limits of 1000000000 faults",
            ],
        );
    }
    // 64-bit links and words: a 2000-module chain is beyond the Kalman test of its minimality.
    let mut g = String::from("inputs = [\"M0\"]\noutputs = [\"M1999\"]\nedges = [\n");
    for i in 0..1999 {
        g.push_str(&format!("  [\"M{i}\", \"M{}\"],\n", i + 1));
    }
    g.push_str("]\n");
    w.write("short.toml", &g);
    let o = run_limited(
        w.path(),
        &[
            "synth",
            "short.toml",
            "--link-dim",
            "64",
            "--word-bits",
            "64",
            "--json",
            "new.json",
        ],
    );
    assert_refused(
        &o,
        &[
            "short.toml: chain 0: 2000 links with d = 64",
            "limited to a state dimension of 3393",
            "--link-dim 64",
        ],
    );
    assert!(t0.elapsed().as_secs() < 120, "refused, not attempted");
    w.assert_untouched();
}

// ------------------------------------------------------------------------------------------------
// System files

#[test]
fn system_file_errors_name_their_line_and_key_and_nothing_runs() {
    let w = Work::new();
    let cases: Vec<(String, &str, &str, &str)> = vec![
        (
            SYSTEM.replacen("transport = \"inproc\"", "transport = \"tcp\"", 1),
            "transport = \"tcp\"",
            "computing.live.transport",
            "\"tcp\": expected \"inproc\" or \"udp\"",
        ),
        (
            SYSTEM.replacen(
                "inject = [\"lost:SONAR_NAV->KF@20\"]",
                "inject = [\"lost:NOPE->KF@20\"]",
                1,
            ),
            "inject = [",
            "computing.live.inject[0]",
            "unknown module \"NOPE\"",
        ),
        (
            SYSTEM.replacen("link_dim = 1 ", "link_dim = 0 ", 1),
            "link_dim = 0",
            "computing.link_dim",
            "0: must be at least 1",
        ),
        (
            SYSTEM.replacen("link_dim = 1 ", "link_dim = 4 ", 1).replacen(
                "word_bits = 1 ",
                "word_bits = 3 ",
                1,
            ),
            "word_bits = 3",
            "computing.word_bits",
            "must divide the link dimension",
        ),
        (
            SYSTEM.replacen("link_dim = 1 ", "link_dim = -1 ", 1),
            "link_dim = -1",
            "computing.link_dim",
            "-1: must be at least 1",
        ),
        (
            SYSTEM.replacen("seed = 1 ", "seed = \"one\" ", 1),
            "seed = \"one\"",
            "computing.seed",
            "expected an integer, found a string",
        ),
        (
            SYSTEM.replacen("host = \"GRAV_RX\"", "host = \"NOPE\"", 1),
            "host = \"NOPE\"",
            "units[0].host",
            "\"NOPE\" is not a module of the graph",
        ),
        (
            SYSTEM.replacen("runs = 100 ", "runs = 0 ", 1),
            "runs = 0",
            "units[0].runs",
            "0: must be at least 1",
        ),
    ];
    for (text, needle, key, message) in &cases {
        w.write("sys.toml", text);
        for out in ["new", "old"] {
            let o = run(w.path(), &["run", "sys.toml", "--out", out]);
            let e = assert_refused(
                &o,
                &[
                    &format!("sys.toml:{}:", line_of(text, needle)),
                    &format!("error: {key}: "),
                    message,
                ],
            );
            // Found before Level 1: no stage of it was announced.
            assert!(!e.contains("computational paths"), "{e}");
            assert!(!e.contains("sys.toml:1:"), "{e}");
        }
    }
    // All at once.
    let text =
        cases[0]
            .0
            .replacen("runs = 100 ", "runs = 0 ", 1)
            .replacen("link_dim = 1 ", "link_dim = 0 ", 1);
    w.write("sys.toml", &text);
    let e = assert_refused(&run(w.path(), &["run", "sys.toml", "--out", "new"]), &[]);
    for key in ["computing.link_dim", "computing.live.transport", "units[0].runs"] {
        assert!(e.contains(&format!("error: {key}: ")), "{key}: {e}");
    }
    // A plant that cannot be run at the campaign's grid, and one whose bank cannot be designed.
    w.write("neg.toml", &plant("Ke = \"+10%\"", "Ke = \"-10%\""));
    let unobs = plant("H = [1, 0, 0, 0]", "H = [0, 0, 0, 1]");
    w.write("unobs.toml", &unobs);
    let text = SYSTEM.replacen("plant = \"gravimeter.toml\"", "plant = \"neg.toml\"", 1)
        + "\n[[units]]\nplant = \"unobs.toml\"\nhost = \"GRAV_RX\"\n";
    w.write("sys.toml", &text);
    let e = assert_refused(
        &run(w.path(), &["run", "sys.toml", "--out", "old"]),
        &[
            "units[0].plant",
            "neg.toml:104:",
            "faults[0].deviations.Ke",
            // After the example's own units.
            &format!("units[{}].plant", SYSTEM.matches("[[units]]").count()),
            &format!("unobs.toml:{}:", line_of(&unobs, "name = \"luenberger\"")),
            "banks[0]",
        ],
    );
    assert_eq!(e.matches("is not observable").count(), 1, "{e}");
    w.assert_untouched();
}

// ------------------------------------------------------------------------------------------------
// Observer design, flags of evaluate and simulate, models, unstable plants

#[test]
fn observer_design_errors_name_the_file_and_bank_once() {
    let w = Work::new();
    let text = plant("H = [1, 0, 0, 0]", "H = [0, 0, 0, 1]");
    w.write("unobs.toml", &text);
    let at = format!("unobs.toml:{}:", line_of(&text, "name = \"luenberger\""));
    for args in [
        vec!["design", "unobs.toml"],
        vec!["simulate", "unobs.toml", "--csv", "new.csv"],
        vec!["evaluate", "unobs.toml", "--runs", "2", "--out", "new"],
    ] {
        let e = assert_refused(&run(w.path(), &args), &[&at, "banks[0]", "not observable"]);
        assert_eq!(e.matches("is not observable").count(), 1, "{e}");
    }
    w.assert_untouched();
}

#[test]
fn a_fault_size_that_removes_a_parameter_is_blamed_on_the_flag() {
    let w = Work::new();
    let text = plant("Ke = \"+10%\"", "Ke = \"-10%\"");
    w.write("neg.toml", &text);
    let dev = format!("neg.toml:{}:", line_of(&text, "Ke = \"-10%\""));
    for (args, flag) in [
        (
            vec!["simulate", "neg.toml", "--fault-size", "1", "--csv", "old.csv"],
            "--fault-size 1:",
        ),
        (
            vec!["simulate", "neg.toml", "--fault-size", "1.5", "--csv", "new.csv"],
            "--fault-size 1.5:",
        ),
        (
            vec!["evaluate", "neg.toml", "--fault-sizes", "0.1,1", "--out", "new"],
            "--fault-sizes 1:",
        ),
        // The default grid holds 1.0.
        (vec!["evaluate", "neg.toml", "--out", "old"], "--fault-sizes 1:"),
        (
            vec![
                "design",
                "neg.toml",
                "--optimise",
                "--objective",
                "decisions",
                "--fault-size",
                "1",
            ],
            "--fault-size 1:",
        ),
    ] {
        let e = assert_refused(
            &run(w.path(), &args),
            &[flag, &dev, "faults[0].deviations.Ke", "makes Ke = "],
        );
        assert!(!e.contains("observable"), "{e}");
    }
    let o = run(
        w.path(),
        &[
            "simulate",
            "gravimeter.toml",
            "--fault-size=-1",
            "--csv",
            "new.csv",
        ],
    );
    assert_refused(&o, &["--fault-size -1: must be finite and > 0"]);
    w.assert_untouched();
}

#[test]
fn evaluate_refuses_empty_grids_and_zero_runs() {
    let w = Work::new();
    for (args, needle) in [
        (vec!["--runs", "0"], "--runs 0: at least one run per cell"),
        (
            vec!["--fault-sizes", ""],
            "--fault-sizes (none): the grid needs at least one fault size",
        ),
        (
            vec!["--disturbance-scales", ","],
            "--disturbance-scales (none): the grid needs at least one",
        ),
        (
            vec!["--fault-sizes", "0.5,-1"],
            "--fault-sizes -1: a fault size must be finite and > 0",
        ),
        (vec!["--disturbance-scales", "nan"], "--disturbance-scales NaN"),
    ] {
        for out in ["new", "old"] {
            let mut a = vec!["evaluate", "gravimeter.toml", "--out", out];
            a.extend(&args);
            assert_refused(&run(w.path(), &a), &[needle]);
        }
    }
    w.assert_untouched();
}

#[test]
fn an_unstable_plant_is_an_error_naming_the_first_sample_and_nothing_is_written() {
    let w = Work::new();
    let text = "name = \"unstable\"\nstates = [\"x\"]\n[parameters]\na = 50.0\n[model]\nF = [[\"a\"]]\nG = [1]\nH = [1]\n[input]\nkind = \"constant\"\nvalue = 1.0\n[noise]\nsigma = 1e-3\nbandwidth = 10.0\nk = 3.0\n[initial]\nlo = [0.0]\nhi = [0.1]\n[[faults]]\nname = \"a\"\ndeviations = { a = \"+10%\" }\nswitching = { kind = \"abrupt\", at = 1.0 }\n[simulation]\nsample_time = 0.01\nduration = 60.0\n[[banks]]\nname = \"interval\"\nkind = \"interval\"\npoles = [-5.0]\n[banks.decision]\nrule = \"unique-consistent\"\nundetermined = \"error\"\nreinit = \"on-inconsistency\"\nguard = 2.0\ndecide_every = 0.1\n";
    w.write("unstable.toml", text);
    for csv in ["new.csv", "old.csv"] {
        let e = assert_refused(
            &run(w.path(), &["simulate", "unstable.toml", "--csv", csv]),
            &["unstable.toml", "diverged", "x0 = ", "at sample 6", "(t = 6."],
        );
        assert!(e.contains("nothing was written"), "{e}");
    }
    for out in ["new", "old"] {
        assert_refused(
            &run(
                w.path(),
                &["evaluate", "unstable.toml", "--runs", "3", "--out", out],
            ),
            &["unstable.toml", "evaluated run 0", "diverged", "at sample 6"],
        );
    }
    w.assert_untouched();
}

#[test]
fn models_whose_chains_cover_nothing_are_refused_by_every_reader() {
    let w = Work::new();
    let o = run(w.path(), &["synth", "software.toml", "--json", "model.json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(w.path().join("model.json")).unwrap()).unwrap();
    v["chains"] = serde_json::json!([]);
    let text = serde_json::to_string_pretty(&v).unwrap();
    w.write("empty.json", &text);
    // The first edge's line in the file.
    let line = text[..text.find("\"edges\"").unwrap()].matches('\n').count() + 2;
    for args in [
        vec!["verify", "empty.json", "--json", "new.json"],
        vec!["localise", "empty.json", "--failed", "0", "--json", "old.json"],
        vec!["localise", "empty.json"],
        vec!["render", "empty.json", "--svg", "new.svg"],
        vec![
            "live",
            "empty.json",
            "--transport",
            "lockstep",
            "--json",
            "new.json",
        ],
    ] {
        let e = assert_refused(
            &run(w.path(), &args),
            &[&format!("empty.json:{line}:"), "edges[0]", "lies on no chain"],
        );
        assert!(!e.contains("18446744073709551615"), "{e}");
    }
    // A chain that does not exist in a valid model.
    let o = run(
        w.path(),
        &["localise", "model.json", "--failed", "99", "--json", "new.json"],
    );
    assert_refused(
        &o,
        &["--failed 99: no such chain: model.json has 15 chains, 0 to 14"],
    );
    w.assert_untouched();
}

#[test]
fn graph_problems_of_every_kind_at_once_and_floods_capped() {
    let w = Work::new();
    let text = "inputs = [\"A\"]\noutputs = [\"C\"]\nedges = [\n  [\"A\", \"B\"],\n  [\"B\", \"B\"],\n  [\"B\", \"C\"],\n  [\"D\", \"E\"],\n]\n";
    w.write("g.toml", text);
    for args in [
        vec!["check", "g.toml"],
        vec!["paths", "g.toml", "--json", "new.json"],
        vec!["synth", "g.toml", "--json", "old.json"],
    ] {
        assert_refused(
            &run(w.path(), &args),
            &[
                "g.toml:5:3: error: edge [\"B\", \"B\"]: a module cannot exchange data with itself",
                "g.toml:7:3: error: edge [\"D\", \"E\"]: lies on no input→output walk",
            ],
        );
    }
    let mut g = String::from("inputs = [\"A\"]\noutputs = [\"B\"]\nedges = [\n  [\"A\", \"B\"],\n");
    for _ in 0..100_000 {
        g.push_str("  [\"A\", \"B\"],\n");
    }
    g.push_str("]\n");
    w.write("dups.toml", &g);
    let o = run(w.path(), &["check", "dups.toml"]);
    let e = assert_refused(&o, &["dups.toml: note: … and 99980 more duplicate edges"]);
    assert!(e.lines().count() <= 22, "{} lines", e.lines().count());
    w.assert_untouched();
}
