//! The real binary, run as a user runs it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn dyndiag(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dyndiag"))
        .args(args)
        .current_dir(repo_root())
        .output()
        .expect("run dyndiag")
}

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}
fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn help_on_every_subcommand() {
    // every command the top-level help lists, so that a new one is covered when it is added
    let top = stdout(&dyndiag(&["--help"]));
    let subs: Vec<&str> = top
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .filter_map(|l| l.split_whitespace().next())
        .filter(|s| *s != "help")
        .collect();
    for must in [
        "check", "paths", "synth", "verify", "localise", "render", "simulate", "replay",
    ] {
        assert!(subs.contains(&must), "{must} not in {subs:?}");
    }
    for must in ["design", "evaluate", "merge", "live", "run", "demo"] {
        assert!(subs.contains(&must), "{must} not in {subs:?}");
    }
    for sub in subs {
        let o = dyndiag(&[sub, "--help"]);
        assert!(o.status.success(), "{sub} --help");
        assert!(stdout(&o).contains("Usage: dyndiag"), "{sub}");
    }
}

#[test]
fn check_accepts_the_example_and_rejects_bad_files_with_location() {
    let o = dyndiag(&["check", "examples/auv/software.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("valid information graph"));

    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "inputs = [\"A\"]\noutputs = [\"B\"]\nedges = [[\"A\", \"B\"], [\"A\", \"A\"]]\n",
    )
    .unwrap();
    let o = dyndiag(&["check", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.contains("bad.toml:3:"), "{err}");
    assert!(err.contains("self-loop"), "{err}");
    assert!(!err.contains("panicked"), "{err}");

    let o = dyndiag(&["check", "no/such/file.toml"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no/such/file.toml"));

    let binary = dir.path().join("binary.toml");
    std::fs::write(&binary, [b'i', b'n', 0xff, 0xfe, b'\n']).unwrap();
    let o = dyndiag(&["check", binary.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("not valid UTF-8"), "{}", stderr(&o));
}

#[test]
fn paths_json_follows_the_schema_and_covers_every_edge() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("paths.json");
    let o = dyndiag(&[
        "paths",
        "examples/auv/software.toml",
        "--json",
        file.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("path  length  modules"));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    assert_eq!(v["format"], "dyndiag.paths.v1");
    let edges: Vec<(String, String)> = v["edges"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| (e[0].as_str().unwrap().into(), e[1].as_str().unwrap().into()))
        .collect();
    let inputs: Vec<&str> = v["inputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    let outputs: Vec<&str> = v["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_str().unwrap())
        .collect();
    let paths = v["paths"].as_array().unwrap();
    assert_eq!(v["lower_bound"].as_u64().unwrap() as usize, paths.len());
    // Independent re-check from the JSON alone: walks from inputs to outputs that traverse every edge.
    let mut covered = vec![false; edges.len()];
    for p in paths {
        let names: Vec<&str> = p
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_str().unwrap())
            .collect();
        assert!(inputs.contains(&names[0]) && outputs.contains(names.last().unwrap()));
        for w in names.windows(2) {
            let i = edges
                .iter()
                .position(|(a, b)| a == w[0] && b == w[1])
                .expect("an edge");
            covered[i] = true;
        }
    }
    assert!(covered.iter().all(|&c| c));
}

#[test]
fn paths_json_to_stdout() {
    let o = dyndiag(&["paths", "examples/auv/software.toml", "--json", "-"]);
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["format"], "dyndiag.paths.v1");
}

/// The paths of a `dyndiag.paths.v1` document, checked to be input→output walks of the graph it
/// lists that together traverse every edge.
fn checked_paths(v: &serde_json::Value) -> Vec<Vec<String>> {
    let names = |x: &serde_json::Value| -> Vec<String> {
        x.as_array()
            .unwrap()
            .iter()
            .map(|n| n.as_str().unwrap().to_string())
            .collect()
    };
    let edges: Vec<Vec<String>> = v["edges"].as_array().unwrap().iter().map(names).collect();
    let (inputs, outputs) = (names(&v["inputs"]), names(&v["outputs"]));
    let paths: Vec<Vec<String>> = v["paths"].as_array().unwrap().iter().map(names).collect();
    let mut covered = vec![false; edges.len()];
    for p in &paths {
        assert!(
            inputs.contains(&p[0]) && outputs.contains(p.last().unwrap()),
            "{p:?}"
        );
        for w in p.windows(2) {
            let i = edges.iter().position(|e| e[..] == w[..]).expect("an edge");
            covered[i] = true;
        }
    }
    assert!(covered.iter().all(|&c| c), "every edge covered");
    paths
}

#[test]
fn paths_max_length_adds_the_bound_and_its_lower_bound_to_the_json() {
    let o = dyndiag(&["paths", "examples/auv/software.toml", "--json", "-"]);
    let plain: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for field in ["max_length", "proved_minimum", "slot_bound", "traversal_bound"] {
        assert!(plain.get(field).is_none(), "{field} only under a bound");
    }
    let unbounded = checked_paths(&plain);
    let longest = unbounded.iter().map(Vec::len).max().unwrap();

    // A bound below the longest path: more, shorter paths, with the bounds that prove how few.
    let bound = (longest - 3).to_string();
    let o = dyndiag(&[
        "paths",
        "examples/auv/software.toml",
        "--max-length",
        &bound,
        "--json",
        "-",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["format"], "dyndiag.paths.v1");
    let paths = checked_paths(&v);
    assert_eq!(v["max_length"].as_u64().unwrap() as usize, longest - 3);
    assert!(paths.iter().all(|p| p.len() <= longest - 3));
    let lower = v["lower_bound"].as_u64().unwrap() as usize;
    assert!(lower >= unbounded.len() && lower <= paths.len());
    assert_eq!(v["proved_minimum"].as_bool().unwrap(), lower == paths.len());
    assert_eq!(v["certificate"], plain["certificate"]);
    for field in ["slot_bound", "traversal_bound"] {
        assert!(v[field].as_u64().unwrap() as usize <= lower, "{field}");
    }
    // The table says the bound and the lower bound.
    let o = dyndiag(&["paths", "examples/auv/software.toml", "--max-length", &bound]);
    let table = stdout(&o);
    assert!(table.contains("path  length  modules"), "{table}");
    assert!(table.contains(&format!("of at most {bound} modules")), "{table}");
    assert!(table.contains(&format!("fewer than {lower} paths")), "{table}");
    assert!(
        table.contains("slot bound") && table.contains("traversal bound"),
        "{table}"
    );

    // A bound the minimum cover meets: that cover, proved minimum.
    let o = dyndiag(&[
        "paths",
        "examples/auv/software.toml",
        "--max-length",
        &longest.to_string(),
        "--json",
        "-",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["paths"], plain["paths"]);
    assert_eq!(v["proved_minimum"], true);
    assert_eq!(v["lower_bound"], plain["lower_bound"]);
    assert!(v.get("slot_bound").is_none());
}

#[test]
fn a_max_length_no_exchange_fits_is_an_error_naming_the_file_and_the_exchange() {
    let o = dyndiag(&["paths", "examples/auv/software.toml", "--max-length", "4"]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(
        err.contains("examples/auv/software.toml: --max-length 4: exchange "),
        "{err}"
    );
    assert!(
        err.contains("lies on no input→output walk of at most 4 modules"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(stdout(&o).is_empty());
    // The smallest length that fits, which the message gives, is accepted.
    let fits = err
        .split("use --max-length ")
        .nth(1)
        .and_then(|t| t.split(' ').next())
        .expect("the message gives a length that fits");
    let o = dyndiag(&["paths", "examples/auv/software.toml", "--max-length", fits]);
    assert!(o.status.success(), "{}", stderr(&o));
    let below = (fits.parse::<usize>().unwrap() - 1).to_string();
    assert_eq!(
        dyndiag(&["paths", "examples/auv/software.toml", "--max-length", &below])
            .status
            .code(),
        Some(1)
    );

    let o = dyndiag(&["paths", "examples/auv/software.toml", "--max-length", "1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("too short"), "{}", stderr(&o));
    let o = dyndiag(&["paths", "examples/auv/software.toml", "--max-length", "-3"]);
    assert_eq!(o.status.code(), Some(2), "a usage error");

    // The same for the commands that build a model; nothing is written.
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m.json");
    let o = dyndiag(&[
        "synth",
        "examples/auv/software.toml",
        "--max-length",
        "4",
        "--json",
        m.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("software.toml: --max-length 4: exchange "),
        "{}",
        stderr(&o)
    );
    assert!(!m.exists());
    let o = dyndiag(&[
        "live",
        "examples/auv/software.toml",
        "--transport",
        "lockstep",
        "--max-length",
        "4",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("--max-length 4: exchange "), "{}", stderr(&o));
}

#[test]
fn synth_and_live_build_chains_over_bounded_paths() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m.json");
    let ms = m.to_str().unwrap();
    let o = dyndiag(&[
        "paths",
        "examples/auv/software.toml",
        "--max-length",
        "10",
        "--json",
        "-",
    ]);
    let p: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let o = dyndiag(&[
        "synth",
        "examples/auv/software.toml",
        "--max-length",
        "10",
        "--json",
        ms,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&m).unwrap()).unwrap();
    assert_eq!(v["summary"]["missed"], 0);
    let chains: Vec<&serde_json::Value> = v["chains"].as_array().unwrap().iter().collect();
    assert_eq!(chains.len(), p["paths"].as_array().unwrap().len());
    for (c, path) in chains.iter().zip(p["paths"].as_array().unwrap()) {
        assert_eq!(&c["path"], path, "the chains follow the bounded paths");
        assert!(c["path"].as_array().unwrap().len() <= 10);
    }
    let o = dyndiag(&["synth", "examples/auv/software.toml", "--max-length", "10"]);
    assert!(
        stdout(&o).contains("paths of at most 10 modules"),
        "{}",
        stdout(&o)
    );
    assert!(dyndiag(&["verify", ms]).status.success());

    let o = dyndiag(&[
        "live",
        "examples/auv/software.toml",
        "--transport",
        "lockstep",
        "--periods",
        "30",
        "--max-length",
        "10",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).starts_with("verdict: no fault"), "{}", stdout(&o));
    // A model file has its chains already.
    let o = dyndiag(&["live", ms, "--transport", "lockstep", "--max-length", "10"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("is a model file"), "{}", stderr(&o));
}

#[test]
fn max_length_is_in_the_help() {
    for sub in ["paths", "synth", "live"] {
        let o = dyndiag(&[sub, "--help"]);
        assert!(stdout(&o).contains("--max-length <N>"), "{sub}");
    }
}

#[test]
fn failed_write_keeps_the_old_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("paths.json");
    std::fs::write(&file, "old").unwrap();
    // A graph error: nothing is written, the old file is intact.
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "inputs = []\noutputs = [\"B\"]\nedges = []\n").unwrap();
    let o = dyndiag(&["paths", bad.to_str().unwrap(), "--json", file.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "old");
    // A folder that does not exist: an error naming it.
    let o = dyndiag(&[
        "paths",
        "examples/auv/software.toml",
        "--json",
        "/no/such/dir/p.json",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("/no/such/dir/p.json"), "{}", stderr(&o));
}

#[test]
fn demo_runs_without_arguments() {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_dyndiag"))
        .arg("demo")
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    // Two dynamic units (the gravimeter and the paper's regime): their files are numbered.
    for f in [
        "paths.json",
        "model.json",
        "live.json",
        "results-0.json",
        "results-1.json",
        "results-1.csv",
        "figure2.svg",
        "figure3-0.svg",
        "figure3-1.svg",
        "banks-1.svg",
        "report.md",
        "report.html",
    ] {
        assert!(dir.path().join("dyndiag-demo").join(f).exists(), "{f}");
    }
    assert!(!dir.path().join("dyndiag-demo").join("results.json").exists());
    assert!(stdout(&o).contains("computational paths"));
    assert!(stdout(&o).contains("report: "));
}

#[test]
fn synth_verify_localise_render_on_the_example() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m.json");
    let ms = m.to_str().unwrap();
    let o = dyndiag(&["synth", "examples/auv/software.toml", "--json", ms]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("missed"), "{}", stdout(&o));
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&m).unwrap()).unwrap();
    assert_eq!(v["format"], "dyndiag.parallel-model.v1");
    assert_eq!(v["summary"]["missed"], 0);
    let o = dyndiag(&["verify", ms]);
    assert!(o.status.success(), "{}", stderr(&o));
    let table = stdout(&o);
    for kind in [
        "lost",
        "wrong-receiver",
        "wrong-source",
        "duplicated",
        "bit-flip",
        "total",
    ] {
        assert!(table.contains(kind), "{table}");
    }
    // An independent re-implementation of the reference page re-checks references and detection counts.
    let py = Command::new("python3")
        .arg("tools/check_model.py")
        .arg(ms)
        .current_dir(repo_root())
        .output();
    let py = py.expect("python3 runs");
    assert!(py.status.success(), "{}{}", stdout(&py), stderr(&py));
    assert!(stdout(&py).contains("\"ok\": true"));
    // Localisation: the chains of the first path's first exchange.
    let o = dyndiag(&["localise", ms, "--failed", "0,1,2,4,5", "--json", "-"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let l: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(l["format"], "dyndiag.localisation.v1");
    let o = dyndiag(&["localise", ms]);
    assert!(stdout(&o).contains("largest ambiguity group"));
    let o = dyndiag(&["localise", ms, "--failed", "99"]);
    assert_eq!(o.status.code(), Some(1));
    let o = dyndiag(&["localise", ms, "--failed", "x"]);
    assert_eq!(o.status.code(), Some(2), "a usage error");
    // Render from the model and from the graph.
    let svg = dir.path().join("f.svg");
    let dot = dir.path().join("f.dot");
    let o = dyndiag(&[
        "render",
        ms,
        "--svg",
        svg.to_str().unwrap(),
        "--dot",
        dot.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    let o = dyndiag(&["check", dot.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = dyndiag(&[
        "render",
        "examples/auv/software.toml",
        "--svg",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let o = dyndiag(&["render", "examples/auv/software.toml"]);
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn verify_rejects_broken_models_and_reports_missed_faults() {
    let dir = tempfile::tempdir().unwrap();
    let m = dir.path().join("m.json");
    let ms = m.to_str().unwrap();
    assert!(
        dyndiag(&[
            "synth",
            "examples/auv/software.toml",
            "--link-dim",
            "2",
            "--json",
            ms
        ])
        .status
        .success()
    );
    let text = std::fs::read_to_string(&m).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    // Drop the tests of chain 3: its faults are missed and verify exits 1.
    v["chains"][3]["tests"] = serde_json::json!([]);
    let broken = dir.path().join("broken.json");
    std::fs::write(&broken, serde_json::to_string(&v).unwrap()).unwrap();
    let o = dyndiag(&["verify", broken.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("detected by no test"), "{}", stderr(&o));
    // A malformed matrix: an error that says where.
    let bad = text.replacen("\"f\": [", "\"f\": [\"2\",", 1);
    std::fs::write(&broken, bad).unwrap();
    let o = dyndiag(&["verify", broken.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("chains[0].links[0].f"), "{}", stderr(&o));
    // Bad link dimensions are a clear error.
    let o = dyndiag(&[
        "synth",
        "examples/auv/software.toml",
        "--link-dim",
        "3",
        "--word-bits",
        "2",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("--link-dim 3 --word-bits 2: need 1 <= word bits"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn simulate_writes_the_documented_columns_and_design_prints_the_observers() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    let o = dyndiag(&[
        "simulate",
        "examples/auv/gravimeter.toml",
        "--duration",
        "5",
        "--seed",
        "3",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for col in [
        "t",
        "u",
        "y",
        "x0",
        "x3",
        "truth",
        "luenberger.nominal.xhat0",
        "luenberger.Ke.xhat3",
        "interval.nominal.lo0",
        "interval.Ke.hi3",
        "interval.Ke.consistent",
        "luenberger.decision",
        "interval.decision",
    ] {
        assert!(header.contains(&col), "{col} in {header:?}");
    }
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 501);
    assert!(rows.iter().all(|r| r.split(',').count() == header.len()));
    // Reproducible: the same seed gives the same file.
    let csv2 = dir.path().join("run2.csv");
    let o = dyndiag(&[
        "simulate",
        "examples/auv/gravimeter.toml",
        "--duration",
        "5",
        "--seed",
        "3",
        "--csv",
        csv2.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    assert_eq!(text, std::fs::read_to_string(&csv2).unwrap());
    // One bank only: its columns alone, still named by the bank.
    let o = dyndiag(&[
        "simulate",
        "examples/auv/gravimeter.toml",
        "--duration",
        "3",
        "--bank",
        "interval",
        "--fault",
        "none",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read_to_string(&csv)
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .ends_with(",interval.Ke.consistent,interval.decision")
    );
    let o = dyndiag(&[
        "simulate",
        "examples/auv/gravimeter.toml",
        "--fault",
        "nope",
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("no such fault"), "{}", stderr(&o));

    let o = dyndiag(&["design", "examples/auv/gravimeter.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("cond(T)") && out.contains("eig(A − L H)") && out.contains("steady-state width"),
        "{out}"
    );
    // the outlook: one row per cell for each non-Kalman bank, Kalman banks named as not assessed
    assert!(
        out.contains("nominal / Ke: distinguishable (their transfer functions"),
        "{out}"
    );
    let outlook = &out[out.find("outlook:").unwrap()..];
    assert!(
        outlook.contains("bank interval (interval): share of samples"),
        "{outlook}"
    );
    assert!(
        outlook.contains("bank kalman-tracks (kalman): not assessed"),
        "{outlook}"
    );
    let o = dyndiag(&[
        "design",
        "examples/auv/gravimeter.toml",
        "--fault-sizes",
        "0.2",
        "--disturbance-scales",
        "0,1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    // The spellings of earlier releases, hidden, give the same outlook.
    let old = dyndiag(&[
        "design",
        "examples/auv/gravimeter.toml",
        "--faults",
        "0.2",
        "--disturbances",
        "0,1",
    ]);
    assert_eq!(stdout(&old), out, "{}", stderr(&old));
    let rows = out.lines().filter(|l| l.trim_start().starts_with("0.2 ")).count();
    assert_eq!(
        rows,
        2 * 4,
        "two cells for each of the four interval and Luenberger banks:\n{out}"
    );
    for (bad, flag) in [
        ("--fault-sizes=0,1", "--fault-sizes"),
        ("--disturbance-scales=-1", "--disturbance-scales"),
        ("--fault-sizes=x", "--fault-sizes"),
    ] {
        let o = dyndiag(&["design", "examples/auv/gravimeter.toml", bad]);
        assert!(!o.status.success(), "{bad}");
        assert!(
            stderr(&o).contains(flag) && !stderr(&o).contains("panicked"),
            "{}",
            stderr(&o)
        );
    }

    let bad = dir.path().join("bad.toml");
    std::fs::write(
        &bad,
        "name = \"x\"\nstates = [\"a\"]\n[parameters]\nk = 1.0\n[model]\nF = [[\"-k/q\"]]\n",
    )
    .unwrap();
    let o = dyndiag(&["design", bad.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("bad.toml:"), "{}", stderr(&o));
}

#[test]
fn evaluate_writes_results_csv_and_figure_identically_on_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let run = |threads: &str, out: &std::path::Path| {
        let o = dyndiag(&[
            "evaluate",
            "examples/auv/gravimeter.toml",
            "--runs",
            "4",
            "--seed",
            "7",
            "--threads",
            threads,
            "--fault-sizes",
            "0.1,1.0",
            "--disturbance-scales",
            "0.5",
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
        v
    };
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    let va = run("1", &a);
    let vb = run("2", &b);
    assert_eq!(va["format"], "dyndiag.evaluation.v2");
    assert_eq!(va["cells"], vb["cells"], "identical apart from timing");
    let cells = va["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 2 * 7, "two cells for each of the seven banks");
    for c in cells {
        for key in [
            "latency",
            "fault_free",
            "bank",
            "fault",
            "disturbance",
            "decisions",
            "errors",
            "undetermined",
            "p_error",
            "ci95",
        ] {
            assert!(c.get(key).is_some(), "{key}");
        }
        let (lo, hi) = (c["ci95"][0].as_f64().unwrap(), c["ci95"][1].as_f64().unwrap());
        let p = c["p_error"].as_f64().unwrap();
        assert!(lo <= p && p <= hi);
    }
    let csv = std::fs::read_to_string(a.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + cells.len());
    assert!(
        std::fs::read_to_string(a.join("figure3.svg"))
            .unwrap()
            .starts_with("<svg")
    );
    // Bad arguments: a clear error, nothing written.
    let c = dir.path().join("c");
    let o = dyndiag(&[
        "evaluate",
        "examples/auv/gravimeter.toml",
        "--fault-sizes",
        "0",
        "--out",
        c.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!c.join("results.json").exists());
}

#[test]
fn evaluate_runs_every_fault_hypothesis_and_warns_of_a_parameter_reversed() {
    // The gravimeter with the paper's two banks, short runs, and a second fault whose absolute
    // deviation takes Kmp (0.6) to -0.2.
    let text = std::fs::read_to_string(repo_root().join("examples/auv/gravimeter.toml")).unwrap();
    let paper = &text[..text.find("# ---- Banks beyond the paper").unwrap()];
    let first = "switching = { kind = \"periodic\", period = 20.0, duty = 0.5, offset = \"random\" }\n";
    let plant = paper.replace("duration = 60.0", "duration = 24.0").replacen(
        first,
        &format!(
            "{first}\n[[faults]]\nname = \"slip\"\ndeviations = {{ Kmp = \"-0.8\" }}\n\
             switching = {{ kind = \"periodic\", period = 12.0, duty = 0.5, offset = \"random\" }}\n"
        ),
        1,
    );
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("two.toml");
    std::fs::write(&file, &plant).unwrap();
    let out = dir.path().join("out");
    let o = dyndiag(&[
        "evaluate",
        file.to_str().unwrap(),
        "--runs",
        "2",
        "--fault-free-runs",
        "1",
        "--fault-sizes",
        "0.5",
        "--disturbance-scales",
        "0.5",
        "--out",
        out.to_str().unwrap(),
    ]);
    let e = stderr(&o);
    assert!(o.status.success(), "{e}");
    let line = plant.lines().position(|l| l.contains("Kmp = \"-0.8\"")).unwrap() + 1;
    assert!(
        e.contains(&format!("two.toml:{line}:"))
            && e.contains("warning")
            && e.contains("\"slip\"")
            && e.contains("Kmp = -0.2")
            && e.contains("size 0.5"),
        "{e}"
    );
    assert!(
        stdout(&o).contains("2 runs per cell and fault hypothesis (2 hypotheses)"),
        "{}",
        stdout(&o)
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(v["warnings"].as_array().unwrap().len(), 1, "{}", v["warnings"]);
    assert_eq!(v["runs"], 2);
    for c in v["cells"].as_array().unwrap() {
        assert_eq!(c["runs"], 4, "two runs for each of two hypotheses");
        let names: Vec<&str> = c["per_fault"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| f["name"].as_str().unwrap())
            .collect();
        assert_eq!(names, ["Ke", "slip"]);
        for f in c["per_fault"].as_array().unwrap() {
            assert!(
                f["decisions"].as_u64().unwrap() > 0 && f["switches"].as_u64().unwrap() > 0,
                "{c}"
            );
        }
    }
}

#[test]
fn run_a_system_file_and_report_errors_in_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let o = dyndiag(&["run", "examples/auv/system.toml", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("Level 2: dynamic unit"));
    // A system file with a host that is not a module: an error with file, line and key.
    let sys = dir.path().join("sys.toml");
    let text = std::fs::read_to_string(repo_root().join("examples/auv/system.toml"))
        .unwrap()
        .replace("GRAV_RX", "NOPE");
    std::fs::write(&sys, text).unwrap();
    for f in ["software.toml", "gravimeter.toml", "gravimeter-paper.toml"] {
        std::fs::copy(repo_root().join("examples/auv").join(f), dir.path().join(f)).unwrap();
    }
    let o = dyndiag(&["run", sys.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("units[0].host"), "{}", stderr(&o));
}

#[test]
fn design_optimise_narrows_the_envelopes_and_its_poles_reproduce_the_width() {
    let dir = tempfile::tempdir().unwrap();
    // `--json -`: standard output carries the JSON only.
    let o = dyndiag(&[
        "design",
        "examples/auv/gravimeter.toml",
        "--optimise",
        "--json",
        "-",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let banks = v.as_array().unwrap();
    let names: Vec<&str> = banks.iter().map(|b| b["bank"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        ["interval", "tang", "tang-separating"],
        "the example's interval banks, in file order"
    );
    let plant = std::fs::read_to_string(repo_root().join("examples/auv/gravimeter.toml")).unwrap();
    for b in banks {
        let (start, width) = (b["start_width"].as_f64().unwrap(), b["width"].as_f64().unwrap());
        assert!(width < 0.9 * start, "{b}");
        let poles: Vec<f64> = b["poles"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p.as_f64().unwrap())
            .collect();
        assert_eq!(poles.len(), 4);
        assert!(poles.iter().all(|p| *p < 0.0 && *p >= -400.0 - 1e-9), "{poles:?}");
        assert!(
            poles.windows(2).all(|w| w[0] > w[1]),
            "slowest first, distinct: {poles:?}"
        );
        // Independent check: the plant file with these poles, designed by `dyndiag design`, predicts
        // the reported width (for the banks that take the file's common poles).
        if b["bank"] == "tang-separating" {
            continue;
        }
        let kind = b["kind"].as_str().unwrap();
        let needle = format!("name = \"{}\"\nkind = \"{kind}\"\n", b["bank"].as_str().unwrap());
        assert_eq!(plant.matches(&needle).count(), 1, "{needle}");
        let list: Vec<String> = poles.iter().map(|p| format!("{p:?}")).collect();
        let edited = plant.replace(&needle, &format!("{needle}poles = [{}]\n", list.join(", ")));
        let file = dir.path().join(format!("{kind}.toml"));
        std::fs::write(&file, edited).unwrap();
        let o = dyndiag(&["design", file.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        let out = stdout(&o);
        let section = out
            .split("\nbank ")
            .find(|s| s.starts_with(&format!("{} (", b["bank"].as_str().unwrap())))
            .unwrap();
        let key = if kind == "interval" {
            "width: y "
        } else {
            "half-width: y ±"
        };
        let widest = section
            .lines()
            .filter_map(|l| l.split(key).nth(1))
            .map(|r| r.split(',').next().unwrap().trim().parse::<f64>().unwrap())
            .fold(0.0, f64::max);
        let full = if kind == "interval" { widest } else { 2.0 * widest };
        assert!((full - width).abs() <= 2e-3 * width, "{full} vs {width}");
    }
    // Bad ranges are errors.
    let o = dyndiag(&[
        "design",
        "examples/auv/gravimeter.toml",
        "--optimise",
        "--pole-range",
        "1,2",
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("LO < HI < 0"), "{}", stderr(&o));
    let o = dyndiag(&["design", "examples/auv/gravimeter.toml", "--pole-range=-5,-1"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("--optimise"),
        "--pole-range needs --optimise: {}",
        stderr(&o)
    );
    // Negative bounds are values, not flags.
    let o = dyndiag(&[
        "design",
        "examples/auv/gravimeter.toml",
        "--optimise",
        "--pole-range",
        "-400,-0.1",
        "--objective",
        "decisions",
        "--runs",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("--runs 0"), "{}", stderr(&o));
    // The decisions objective end to end, on short runs.
    let short = dir.path().join("short.toml");
    assert_eq!(plant.matches("duration = 60.0 ").count(), 1);
    std::fs::write(&short, plant.replace("duration = 60.0 ", "duration = 8.0 ")).unwrap();
    let json = dir.path().join("decisions.json");
    let o = dyndiag(&[
        "design",
        short.to_str().unwrap(),
        "--optimise",
        "--objective",
        "decisions",
        "--runs",
        "1",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("wrong decisions") && out.contains("poles = ["),
        "{out}"
    );
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for b in v.as_array().unwrap() {
        let (start, value) = (b["start_value"].as_f64().unwrap(), b["value"].as_f64().unwrap());
        assert!((0.0..=1.0).contains(&value) && value <= start, "{b}");
        assert_eq!(b["range"], serde_json::json!([-400.0, -0.1]), "{b}");
    }
}

/// A plant whose only fault hypothesis is a frozen sensor: its banks are designed, and the outlook,
/// which leaves the freeze out, has no pair to assess — which it says, instead of calling the banks
/// impossible to design.
#[test]
fn design_of_a_plant_whose_only_fault_is_a_freeze_says_there_is_no_pair_to_assess() {
    let text = std::fs::read_to_string(repo_root().join("examples/dc-motor/motor.toml")).unwrap();
    // the motor without its resistance and bias faults: each [[faults]] table but the freeze dropped
    let mut kept = String::new();
    let mut drop = false;
    for block in text.split_inclusive('\n') {
        if block.starts_with('[') {
            drop = block.starts_with("[[faults]]");
        }
        if drop && block.starts_with("name = \"tacho-stuck\"") {
            drop = false;
            kept.push_str("[[faults]]\n");
        }
        if !drop {
            kept.push_str(block);
        }
    }
    assert_eq!(kept.matches("[[faults]]").count(), 1, "{kept}");
    let dir = tempfile::tempdir().unwrap();
    let plant = dir.path().join("stuck.toml");
    std::fs::write(&plant, &kept).unwrap();
    let o = dyndiag(&["design", plant.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("(not in the outlook: tacho-stuck"), "{out}");
    assert!(!out.contains("cannot be designed"), "{out}");
    assert_eq!(out.matches("no pair of hypotheses to assess").count(), 2, "{out}");
}
