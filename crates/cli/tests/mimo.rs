//! The commands that simulate a plant or design its banks refuse a plant of several inputs or
//! outputs with one clear message, exit status 1, and write nothing.

use std::process::Command;

const MOTOR2: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/dc-motor/motor2.toml");

#[test]
fn simulate_design_evaluate_and_replay_refuse_several_inputs_and_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    std::fs::write(&log, "t,u,y\n0,0,0\n").unwrap();
    let out = |name: &str| dir.path().join(name).display().to_string();
    let log = log.display().to_string();
    for args in [
        vec!["simulate", MOTOR2, "--csv", &out("run.csv")],
        vec!["design", MOTOR2],
        vec!["evaluate", MOTOR2, "--out", &out("results")],
        vec!["replay", MOTOR2, &log],
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_dyndiag"))
            .args(&args)
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
        assert!(!e.contains("panicked"), "{e}");
        assert!(
            e.contains("motor2.toml` has 2 inputs and 2 outputs; simulation and banks of several inputs or outputs are not supported yet"),
            "{args:?}: {e}"
        );
    }
    let mut left: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    left.sort();
    assert_eq!(left, ["log.csv"]);
}
