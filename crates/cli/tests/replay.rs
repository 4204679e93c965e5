//! `dyndiag replay`: a log written by `simulate` gives the simulated run's decisions, for every bank,
//! across seeds, faults, fault sizes and disturbance levels; without the truth column the same
//! decisions, unscored; bad logs are refused with the log's line.

mod common;

use common::{columns, ok, same_decisions, tallies, text};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn dyndiag(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dyndiag"))
        .args(args)
        .current_dir(repo_root())
        .output()
        .expect("run dyndiag")
}

#[test]
fn a_simulated_log_replays_to_the_same_decisions() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[(&str, &[&str])] = &[
        ("examples/auv/gravimeter.toml", &["--seed", "4"]),
        (
            "examples/auv/gravimeter.toml",
            &["--seed", "9", "--fault-size", "0.5", "--disturbance-scale", "0.5"],
        ),
        (
            "examples/auv/gravimeter.toml",
            &["--seed", "2", "--fault", "none"],
        ),
        (
            "examples/auv/gravimeter-paper.toml",
            &["--seed", "3", "--duration", "30", "--fault-size", "1.0"],
        ),
        (
            "examples/auv/gravimeter-variant.toml",
            &["--seed", "5", "--disturbance-scale", "0.1", "--duration", "20"],
        ),
        // a frozen tachometer: the held readings read back bit for bit and are held again
        (
            "examples/dc-motor/motor.toml",
            &["--seed", "6", "--fault", "tacho-stuck", "--duration", "20"],
        ),
    ];
    for (i, (plant, extra)) in cases.iter().enumerate() {
        let what = format!("{plant} {}", extra.join(" "));
        let sim = dir.path().join(format!("sim{i}.csv"));
        let rep = dir.path().join(format!("rep{i}.csv"));
        let json = dir.path().join(format!("rep{i}.json"));
        let mut args = vec!["simulate", plant, "--csv", sim.to_str().unwrap()];
        args.extend_from_slice(extra);
        let simulated = ok(&dyndiag(&args));
        // the design options of the run, not its seed, duration or fault
        let mut design: Vec<&str> = Vec::new();
        for flag in ["--fault-size", "--disturbance-scale"] {
            if let Some(p) = extra.iter().position(|a| *a == flag) {
                design.extend_from_slice(&[flag, extra[p + 1]]);
            }
        }
        let mut args = vec![
            "replay",
            plant,
            sim.to_str().unwrap(),
            "--csv",
            rep.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ];
        args.extend_from_slice(&design);
        let replayed = ok(&dyndiag(&args));
        assert!(replayed.contains("true hypotheses from the log"), "{replayed}");
        same_decisions(&sim, &rep, &what);
        let (a, b) = (tallies(&simulated), tallies(&replayed));
        assert_eq!(a.len(), b.len(), "{what}");
        for ((na, wa), (nb, wb)) in a.iter().zip(&b) {
            assert_eq!(na, nb);
            assert_eq!(wa, wb, "{what}: bank {na}");
        }
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert_eq!(v["format"], "dyndiag.replay.v1");
        assert_eq!(v["truth_known"], true);
        for b in v["banks"].as_array().unwrap() {
            let decided: u64 = b["decided"]
                .as_array()
                .unwrap()
                .iter()
                .map(|c| c.as_u64().unwrap())
                .sum();
            let n = b["decisions"].as_array().unwrap().len() as u64;
            assert_eq!(decided + b["undetermined"].as_u64().unwrap(), n, "{what}");
        }
    }
}

#[test]
fn a_log_without_truth_gives_the_decisions_unscored() {
    let dir = tempfile::tempdir().unwrap();
    let sim = dir.path().join("sim.csv");
    ok(&dyndiag(&[
        "simulate",
        "examples/auv/gravimeter.toml",
        "--bank",
        "luenberger",
        "--csv",
        sim.to_str().unwrap(),
    ]));
    // keep t, u, y only, renamed, in another order
    let (h, rows) = columns(&sim);
    let at = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (t, u, y) = (at("t"), at("u"), at("y"));
    let mut log = String::from("y_meas,time,u_cmd\n");
    for r in &rows {
        log.push_str(&format!("{},{},{}\n", r[y], r[t], r[u]));
    }
    let log_path = dir.path().join("log.csv");
    std::fs::write(&log_path, log).unwrap();
    let rep = dir.path().join("rep.csv");
    let out = ok(&dyndiag(&[
        "replay",
        "examples/auv/gravimeter.toml",
        log_path.to_str().unwrap(),
        "--bank",
        "luenberger",
        "--time-column",
        "time",
        "--input-column",
        "u_cmd",
        "--output-column",
        "y_meas",
        "--csv",
        rep.to_str().unwrap(),
    ]));
    assert!(out.contains("decisions only") && !out.contains("wrong"), "{out}");
    same_decisions(&sim, &rep, "without truth");
    // asking for a truth column that is not there is an error
    let o = dyndiag(&[
        "replay",
        "examples/auv/gravimeter.toml",
        log_path.to_str().unwrap(),
        "--time-column",
        "time",
        "--input-column",
        "u_cmd",
        "--output-column",
        "y_meas",
        "--truth-column",
        "state",
    ]);
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("log.csv:1: no column `state`"),
        "{}",
        text(&o.stderr)
    );
}

#[test]
fn bad_logs_are_refused_with_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "t,u,y\n0,0,0\n0.01,0,0\n0.025,0,0\n",
            "log.csv:4: column `t`: the time 0.025 is not the instant of sample 2",
        ),
        (
            "t,u,y\n0.5,0,0\n0.51,0,0\n",
            "log.csv:2: column `t`: the time 0.5 is not the instant of sample 0",
        ),
        (
            "t,u,y\n0,0,0\n0.01,0,nan\n",
            "log.csv:3: column `y`: `nan` is not a finite number",
        ),
        ("t,u\n0,0\n0.01,0\n", "log.csv:1: no column `y`"),
        (
            "t,u,y,truth\n0,0,0,nominal\n0.01,0,0,Kee\n",
            "log.csv:3: column `truth`: `Kee` is not a hypothesis of the plant; they are `nominal`, `Ke`",
        ),
        ("t,u,y\n0,0,0\n", "1 rows: a log needs at least two samples"),
        ("t,u,y\n0,0,0\n0.01,0\n", "log.csv:3:"),
    ];
    let log = dir.path().join("log.csv");
    for (body, want) in cases {
        std::fs::write(&log, body).unwrap();
        let o = dyndiag(&["replay", "examples/auv/gravimeter.toml", log.to_str().unwrap()]);
        assert!(!o.status.success(), "{body}");
        let e = text(&o.stderr);
        assert!(e.contains(want), "{body}: {e}");
        assert!(!e.contains("panicked"), "{e}");
    }
    let o = dyndiag(&["replay", "examples/auv/gravimeter.toml", "no/such/log.csv"]);
    assert!(text(&o.stderr).contains("cannot read no/such/log.csv"));
}

/// A recorded input covers the file's run; a longer `--duration` that it does not cover is refused,
/// naming the recording, instead of holding its last value.
#[test]
fn a_longer_duration_than_the_recording_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let source = std::fs::read_to_string(repo_root().join("examples/auv/gravimeter.toml"))
        .unwrap()
        .replacen(
            "kind = \"sine\"\namplitude = 0.5     # V\nfrequency = 0.1     # Hz",
            "kind = \"sum\"\n[[input.terms]]\nkind = \"csv\"\nfile = \"u.csv\"\ncolumn = \"u\"",
            1,
        );
    let rows: String = (0..=600).map(|k| format!("{},0.1\n", k as f64 * 0.1)).collect();
    std::fs::write(dir.path().join("u.csv"), format!("t,u\n{rows}")).unwrap();
    let plant = dir.path().join("p.toml");
    std::fs::write(&plant, source).unwrap();
    let csv = dir.path().join("run.csv");
    let p = plant.to_str().unwrap();
    ok(&dyndiag(&[
        "simulate",
        p,
        "--duration",
        "30",
        "--csv",
        csv.to_str().unwrap(),
    ]));
    let o = dyndiag(&["simulate", p, "--duration", "90", "--csv", csv.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = text(&o.stderr);
    assert!(
        e.contains("--duration 90: the input of") && e.contains("u.csv: the recording covers 0 s to 60 s"),
        "{e}"
    );
}
