//! The commands on plants of several inputs and outputs: `simulate` names every channel in its CSV
//! and draws a panel per output, a log it writes replays to the same decisions, `replay` reads the
//! channels by name, `design` prints n × q gains and the outlook, `design --optimise` searches the
//! poles of an interval bank of several outputs — on the two-sensor motor
//! (`examples/dc-motor/motor2.toml`) and on a generated family of plants of 2–3 outputs. Banks that
//! take one channel are refused with one clear message and no output.

mod common;
#[path = "../../functional/tests/family/mod.rs"]
mod family;

use common::{columns, ok, same_decisions, tallies, text};

use std::path::Path;
use std::process::{Command, Output};

const MOTOR2: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/dc-motor/motor2.toml");

fn dyndiag(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dyndiag"))
        .args(args)
        .output()
        .expect("run dyndiag")
}

/// A refusal: exit status 1, nothing on standard output, one message.
fn failed(o: &Output) -> String {
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stdout));
    assert!(o.stdout.is_empty(), "{}", text(&o.stdout));
    let e = text(&o.stderr);
    assert!(!e.contains("panicked"), "{e}");
    e
}

/// The panel titles of a `simulate --svg` plot.
fn panel_titles(svg: &str) -> Vec<String> {
    let doc = roxmltree::Document::parse(svg).unwrap();
    doc.descendants()
        .filter(|n| n.attribute("class") == Some("panel-title"))
        .filter_map(|n| n.text().map(str::to_string))
        .collect()
}

/// simulate, then replay its log with the same design options: the same decisions and tallies.
fn round_trip(dir: &Path, plant: &str, extra: &[&str], what: &str) {
    let sim = dir.join("sim.csv");
    let rep = dir.join("rep.csv");
    let json = dir.join("rep.json");
    let mut args = vec!["simulate", plant, "--csv", sim.to_str().unwrap()];
    args.extend_from_slice(extra);
    let simulated = ok(&dyndiag(&args));
    let mut args = vec![
        "replay",
        plant,
        sim.to_str().unwrap(),
        "--csv",
        rep.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ];
    for flag in ["--fault-size", "--disturbance-scale"] {
        if let Some(p) = extra.iter().position(|a| *a == flag) {
            args.extend_from_slice(&[flag, extra[p + 1]]);
        }
    }
    let replayed = ok(&dyndiag(&args));
    assert!(
        replayed.contains("true hypotheses from the log"),
        "{what}: {replayed}"
    );
    same_decisions(&sim, &rep, what);
    let (a, b) = (tallies(&simulated), tallies(&replayed));
    assert_eq!(a.len(), b.len(), "{what}");
    assert!(!a.is_empty());
    assert_eq!(a, b, "{what}");
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["truth_known"], true);
    for b in v["banks"].as_array().unwrap() {
        assert!(!b["decisions"].as_array().unwrap().is_empty(), "{what}");
    }
}

#[test]
fn simulate_names_every_channel_of_the_two_sensor_motor_and_plots_each_output() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, svg) = (dir.path().join("run.csv"), dir.path().join("run.svg"));
    let out = ok(&dyndiag(&[
        "simulate",
        MOTOR2,
        "--seed",
        "3",
        "--csv",
        csv.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
    ]));
    assert!(
        out.contains("bank two-sensor-residual") && out.contains("bank two-sensor-envelope"),
        "{out}"
    );
    let (header, rows) = columns(&csv);
    let mut want: Vec<String> = ["t", "voltage", "load", "current", "speed", "x0", "x1", "truth"]
        .map(String::from)
        .to_vec();
    let hyps = ["nominal", "R", "tacho-bias", "driver-offset"];
    for h in hyps {
        let b = "two-sensor-residual";
        want.extend([
            format!("{b}.{h}.xhat0"),
            format!("{b}.{h}.xhat1"),
            format!("{b}.{h}.residual.current"),
            format!("{b}.{h}.residual.speed"),
        ]);
    }
    want.push("two-sensor-residual.decision".into());
    for h in hyps {
        let b = "two-sensor-envelope";
        want.extend(
            [
                "lo0",
                "lo1",
                "hi0",
                "hi1",
                "ylo.current",
                "ylo.speed",
                "yhi.current",
                "yhi.speed",
                "consistent",
            ]
            .map(|c| format!("{b}.{h}.{c}")),
        );
    }
    want.push("two-sensor-envelope.decision".into());
    want.push("two-sensor-kalman.decision".into());
    assert_eq!(header, want);
    assert_eq!(rows.len(), 1201);
    let at = |n: &str| header.iter().position(|h| h == n).unwrap();
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len());
        let num = |n: &str| r[at(n)].parse::<f64>().unwrap();
        // the inputs as the file gives them: a sine around 6 V, a load of 0.05 ± 0.03 N m
        assert!((num("voltage") - 6.0).abs() <= 4.0 + 1e-12, "row {k}");
        assert!((num("load") - 0.05).abs() <= 0.03 + 1e-12, "row {k}");
        // C = I: each sensor reads its state, plus noise (and the tachometer its bias)
        assert!((num("current") - num("x0")).abs() < 0.1, "row {k}");
        assert!((num("speed") - num("x1")).abs() < 0.2, "row {k}");
        // the envelope's bounds, output by output
        for h in hyps {
            let b = "two-sensor-envelope";
            for o in ["current", "speed"] {
                assert!(
                    num(&format!("{b}.{h}.ylo.{o}")) <= num(&format!("{b}.{h}.yhi.{o}")),
                    "row {k}"
                );
            }
        }
    }
    let svg = std::fs::read_to_string(&svg).unwrap();
    let titles = panel_titles(&svg);
    let per_output = |o: &str| titles.iter().filter(|t| t.contains(&format!(" {o}"))).count();
    // a panel per output and bank, and the lanes
    assert_eq!(titles.len(), 5, "{titles:?}");
    assert_eq!(per_output("current"), 2, "{titles:?}");
    assert_eq!(per_output("speed"), 2, "{titles:?}");
    assert!(
        titles
            .iter()
            .any(|t| t.contains("two-sensor-envelope (interval): measured output speed"))
    );
    assert!(
        titles
            .iter()
            .any(|t| t.contains("two-sensor-residual (luenberger): each hypothesis' residual of current"))
    );
}

#[test]
fn a_simulated_log_of_the_two_sensor_motor_replays_to_the_same_decisions() {
    let dir = tempfile::tempdir().unwrap();
    let cases: &[&[&str]] = &[
        &["--seed", "1"],
        &["--seed", "2", "--fault", "tacho-bias", "--fault-size", "0.5"],
        &[
            "--seed",
            "5",
            "--fault",
            "driver-offset",
            "--disturbance-scale",
            "0.5",
        ],
        &[
            "--seed",
            "7",
            "--fault",
            "R",
            "--fault-size",
            "1.0",
            "--disturbance-scale",
            "0.1",
        ],
        &["--seed", "8", "--fault", "none", "--fault-size", "0.1"],
    ];
    for extra in cases {
        round_trip(dir.path(), MOTOR2, extra, &extra.join(" "));
    }
}

#[test]
fn replay_reads_the_channels_by_name_and_names_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let sim = dir.path().join("sim.csv");
    ok(&dyndiag(&[
        "simulate",
        MOTOR2,
        "--seed",
        "4",
        "--csv",
        sim.to_str().unwrap(),
    ]));
    // the channels renamed and in another order, no truth
    let (h, rows) = columns(&sim);
    let at = |n: &str| h.iter().position(|c| c == n).unwrap();
    let mut log = String::from("speed_meas,time,u_load,current_meas,u_volt\n");
    for r in &rows {
        log.push_str(&format!(
            "{},{},{},{},{}\n",
            r[at("speed")],
            r[at("t")],
            r[at("load")],
            r[at("current")],
            r[at("voltage")]
        ));
    }
    let log_path = dir.path().join("log.csv");
    std::fs::write(&log_path, &log).unwrap();
    let rep = dir.path().join("rep.csv");
    let l = log_path.to_str().unwrap();
    let named = [
        "--time-column",
        "time",
        "--input-column",
        "u_volt,u_load",
        "--output-column",
        "current_meas, speed_meas",
    ];
    let mut args = vec!["replay", MOTOR2, l, "--csv", rep.to_str().unwrap()];
    args.extend_from_slice(&named);
    let out = ok(&dyndiag(&args));
    assert!(out.contains("decisions only") && !out.contains("wrong"), "{out}");
    same_decisions(&sim, &rep, "renamed channels");
    // the channels in the wrong order are other data: other decisions, but no error
    let mut args = vec!["replay", MOTOR2, l];
    args.extend_from_slice(&["--time-column", "time", "--input-column", "u_load,u_volt"]);
    args.extend_from_slice(&["--output-column", "current_meas,speed_meas"]);
    ok(&dyndiag(&args));
    // one name for two inputs; an empty name; the plant's names, absent from this log
    let e = failed(&dyndiag(&[
        "replay",
        MOTOR2,
        l,
        "--time-column",
        "time",
        "--input-column",
        "u_volt",
    ]));
    assert!(
        e.contains("--input-column u_volt: 1 column for the 2 inputs (voltage, load) of `")
            && e.contains("motor2.toml`: one column per input, in order, e.g. --input-column voltage,load"),
        "{e}"
    );
    let e = failed(&dyndiag(&["replay", MOTOR2, l, "--output-column", "a,,b"]));
    assert!(
        e.contains("--output-column \"a,,b\": an empty column name"),
        "{e}"
    );
    let e = failed(&dyndiag(&["replay", MOTOR2, l, "--time-column", "time"]));
    assert!(e.contains("log.csv:1: no column `voltage` in the header"), "{e}");
    // a bad number names its line and column
    let mut lines: Vec<String> = log.lines().map(str::to_string).collect();
    let mut fields: Vec<String> = lines[3].split(',').map(str::to_string).collect();
    fields[2] = "heavy".into();
    lines[3] = fields.join(",");
    std::fs::write(&log_path, lines.join("\n") + "\n").unwrap();
    let mut args = vec!["replay", MOTOR2, l];
    args.extend_from_slice(&named);
    let e = failed(&dyndiag(&args));
    assert!(
        e.contains("log.csv:4: column `u_load`: `heavy` is not a finite number"),
        "{e}"
    );
}

#[test]
fn design_prints_gains_of_every_output_and_the_outlook_and_optimises_the_envelope() {
    let out = ok(&dyndiag(&[
        "design",
        MOTOR2,
        "--fault-sizes",
        "0.5,1",
        "--disturbance-scales",
        "1",
    ]));
    assert!(
        out.contains("inputs voltage, load; outputs current, speed"),
        "{out}"
    );
    // a 2 × 2 gain per hypothesis of both banks: rows of two entries
    let gains: Vec<&str> = out.lines().filter(|l| l.contains(" L = [[")).collect();
    assert_eq!(gains.len(), 8, "{out}");
    for g in &gains {
        let inner = g.split("L = ").nth(1).unwrap();
        assert_eq!(inner.matches('[').count(), 3, "{g}");
        assert_eq!(inner.matches(',').count(), 3, "{g}");
    }
    assert_eq!(out.matches("(checked against the poles)").count(), 4, "{out}");
    assert!(out.contains("predicted steady-state width: current "), "{out}");
    assert!(
        out.contains("additive sensor-bias 0.2 (measurement speed + 0.2)"),
        "{out}"
    );
    assert!(
        out.contains("additive actuator-bias 1 (input voltage + 1)"),
        "{out}"
    );
    let outlook = &out[out.find("outlook:").unwrap()..];
    assert!(
        outlook.contains("nominal / tacho-bias: distinguishable"),
        "{outlook}"
    );
    assert!(
        outlook.contains("bank two-sensor-residual (luenberger): median"),
        "{outlook}"
    );
    assert!(
        outlook.contains("every output in units of its noise bound"),
        "{outlook}"
    );
    assert!(
        outlook.contains("bank two-sensor-envelope (interval): share of samples"),
        "{outlook}"
    );
    // a row per cell and bank
    assert_eq!(
        outlook
            .lines()
            .filter(|l| l.trim_start().starts_with("0.5 "))
            .count(),
        2,
        "{outlook}"
    );
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("poles.json");
    let out = ok(&dyndiag(&[
        "design",
        MOTOR2,
        "--optimise",
        "--json",
        json.to_str().unwrap(),
    ]));
    assert!(
        out.contains("bank two-sensor-envelope (interval), the file's poles"),
        "{out}"
    );
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let b = &v.as_array().unwrap()[0];
    assert_eq!(b["bank"], "two-sensor-envelope");
    assert!(b["width"].as_f64().unwrap() <= b["start_width"].as_f64().unwrap());
}

#[test]
fn banks_that_take_one_channel_are_refused_with_one_message_and_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(MOTOR2)
        .unwrap()
        .replace("kind = \"interval\"", "kind = \"tang-interval\"");
    let plant = dir.path().join("tang2.toml");
    std::fs::write(&plant, text).unwrap();
    let log = dir.path().join("log.csv");
    std::fs::write(&log, "t,voltage,load,current,speed\n0,0,0,0,0\n0.01,0,0,0,0\n").unwrap();
    let out = |name: &str| dir.path().join(name).display().to_string();
    let p = plant.to_str().unwrap();
    let l = log.display().to_string();
    for args in [
        vec!["simulate", p, "--csv", &out("run.csv")],
        vec!["design", p],
        vec!["replay", p, &l, "--csv", &out("rep.csv")],
    ] {
        let e = failed(&dyndiag(&args));
        assert!(
            e.contains("tang2.toml:")
                && e.contains(
                    "bank \"two-sensor-envelope\": a tang-interval bank takes one input and one output"
                )
                && e.contains("the plant has 2 inputs and 2 outputs"),
            "{args:?}: {e}"
        );
    }
    let mut left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["log.csv", "tang2.toml"]);
}

#[test]
fn a_generated_family_of_plants_simulates_designs_and_replays() {
    let dir = tempfile::tempdir().unwrap();
    let mut g = family::Gen::new(21);
    for trial in 0..6 {
        let s = family::Shape::draw(&mut g);
        let plant = dir.path().join(format!("family{trial}.toml"));
        std::fs::write(&plant, family::plant_toml(&mut g, &s)).unwrap();
        let p = plant.to_str().unwrap();
        let what = format!("trial {trial} {s:?}");
        let (inputs, outputs) = (family::input_names(&s), family::output_names(&s));
        // the CSV names every channel and every output of every residual and envelope
        let (csv, svg) = (dir.path().join("run.csv"), dir.path().join("run.svg"));
        ok(&dyndiag(&[
            "simulate",
            p,
            "--seed",
            &trial.to_string(),
            "--csv",
            csv.to_str().unwrap(),
            "--svg",
            svg.to_str().unwrap(),
        ]));
        let (header, _) = columns(&csv);
        let channels: Vec<String> = std::iter::once("t".to_string())
            .chain(inputs.iter().cloned())
            .chain(outputs.iter().cloned())
            .collect();
        assert_eq!(header[..channels.len()], channels[..], "{what}");
        for o in &outputs {
            assert!(
                header.contains(&format!("residual.nominal.residual.{o}")),
                "{what}: {header:?}"
            );
            assert!(
                header.contains(&format!("envelope.bias.yhi.{o}")),
                "{what}: {header:?}"
            );
        }
        let titles = panel_titles(&std::fs::read_to_string(&svg).unwrap());
        assert_eq!(titles.len(), 2 * s.q + 1, "{what}: {titles:?}");
        // n rows of q entries in every gain
        let out = ok(&dyndiag(&[
            "design",
            p,
            "--fault-sizes",
            "1",
            "--disturbance-scales",
            "0.5",
        ]));
        let gains: Vec<&str> = out.lines().filter(|l| l.contains(" L = [[")).collect();
        assert_eq!(gains.len(), 2 * 5, "{what}: {out}");
        for gl in gains {
            let inner = gl.split("L = ").nth(1).unwrap();
            assert_eq!(inner.matches('[').count(), s.n + 1, "{what}: {gl}");
            assert_eq!(inner.matches(',').count(), s.n * s.q - 1, "{what}: {gl}");
        }
        assert!(
            out.contains("nominal / e-up: NOT distinguishable"),
            "{what}: {out}"
        );
        round_trip(dir.path(), p, &["--seed", &(10 + trial).to_string()], &what);
        round_trip(
            dir.path(),
            p,
            &[
                "--seed",
                "3",
                "--fault",
                "offset",
                "--fault-size",
                "0.5",
                "--disturbance-scale",
                "0.5",
            ],
            &what,
        );
    }
}
