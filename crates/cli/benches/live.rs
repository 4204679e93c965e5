//! Exchanges per second of the live system with the parallel model on and off, on both transports, in
//! the same run; the overhead in percent and in nanoseconds per exchange.
//!
//! Run: `cargo bench -p dyndiag --bench live` (from the repository root).

use std::process::Command;

fn run(transport: &str, model: bool, periods: u64) -> (u64, f64) {
    let dir = std::env::temp_dir().join(format!("dyndiag-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let json = dir.join("r.json");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_dyndiag"));
    cmd.args([
        "live",
        "examples/auv/software.toml",
        "--transport",
        transport,
        "--jitter-us",
        "0",
    ])
    .args(["--periods", &periods.to_string(), "--json"])
    .arg(&json)
    .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."));
    if !model {
        cmd.arg("--no-model");
    }
    let out = cmd.output().expect("run dyndiag live");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("report")).expect("json");
    assert_eq!(v["false_alarms"], 0);
    (
        v["exchanges"].as_u64().expect("exchanges"),
        v["seconds"].as_f64().expect("seconds"),
    )
}

/// Repetitions of each configuration (odd: the median is one of them).
const REPS: usize = 7;

fn main() {
    let periods = 5000;
    println!("| transport | model | exchanges | seconds | exchanges/s |");
    println!("|---|---|---:|---:|---:|");
    let mut rows = Vec::new();
    let mut noise = Vec::new();
    for transport in ["inproc", "udp"] {
        // Alternate off/on REPS times and keep the median of each, to spread machine noise.
        let mut off = Vec::new();
        let mut on = Vec::new();
        for _ in 0..REPS {
            off.push(run(transport, false, periods));
            on.push(run(transport, true, periods));
        }
        off.sort_by(|a, b| a.1.total_cmp(&b.1));
        on.sort_by(|a, b| a.1.total_cmp(&b.1));
        // Run-to-run noise: the spread (max − min) of the runs of one configuration, relative to its
        // median.
        let spread = |v: &[(u64, f64)]| 100.0 * (v[REPS - 1].1 - v[0].1) / v[REPS / 2].1;
        noise.push((transport, spread(&off), spread(&on)));
        let (off, on) = (off[REPS / 2], on[REPS / 2]);
        for (label, (ex, s)) in [("off", off), ("on", on)] {
            println!("| {transport} | {label} | {ex} | {s:.3} | {:.0} |", ex as f64 / s);
        }
        rows.push((transport, off, on));
    }
    println!();
    println!(
        "| transport | overhead | ns per exchange | spread of {REPS} runs, off | spread of {REPS} runs, on |"
    );
    println!("|---|---:|---:|---:|---:|");
    for ((transport, off, on), (_, s_off, s_on)) in rows.into_iter().zip(noise) {
        let per_off = off.1 / off.0 as f64;
        let per_on = on.1 / on.0 as f64;
        println!(
            "| {transport} | {:+.1} % | {:+.0} | {s_off:.1} % | {s_on:.1} % |",
            100.0 * (per_on / per_off - 1.0),
            (per_on - per_off) * 1e9
        );
    }
}
