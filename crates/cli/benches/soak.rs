//! Fault-free soaks of the live system: at least 10⁶ exchanges per run, on the AUV example, the
//! smallest graph with an output that also feeds a module, and generated graphs whose outputs feed other
//! modules inside feedback loops; on threads and on UDP processes; at the default random delay and at
//! none; with the machine's other core kept busy by a spinning thread. Every run must end with the
//! verdict `no fault` (0 false alarms, no observation, no outage).
//!
//! Run: `cargo bench -p dyndiag --bench soak [-- EXCHANGES]` (from the repository root; default 10⁶).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use dyndiag_graph::generate::{Tangled, tangled};

fn toml_of(g: &dyndiag_graph::InformationGraph) -> String {
    let q = |v: &[usize]| {
        v.iter()
            .map(|&m| format!("\"{}\"", g.name(m)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let all: Vec<usize> = (0..g.module_count()).collect();
    let edges: Vec<String> = g
        .edges()
        .iter()
        .map(|&(a, b)| format!("[\"{}\", \"{}\"]", g.name(a), g.name(b)))
        .collect();
    format!(
        "inputs = [{}]\noutputs = [{}]\nmodules = [{}]\nedges = [{}]\n",
        q(g.inputs()),
        q(g.outputs()),
        q(&all),
        edges.join(", ")
    )
}

fn run(graph: &Path, transport: &str, jitter: u64, periods: u64, json: &Path) -> serde_json::Value {
    let out = Command::new(env!("CARGO_BIN_EXE_dyndiag"))
        .arg("live")
        .arg(graph)
        .args(["--transport", transport, "--jitter-us", &jitter.to_string()])
        .args(["--periods", &periods.to_string(), "--link-dim", "2", "--json"])
        .arg(json)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
        .output()
        .expect("run dyndiag live");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_str(&std::fs::read_to_string(json).expect("report")).expect("json")
}

fn main() {
    let target: u64 = std::env::args()
        .skip(1)
        .find(|a| !a.starts_with('-'))
        .and_then(|a| a.parse().ok())
        .unwrap_or(1_000_000);
    let dir = std::env::temp_dir().join(format!("dyndiag-soak-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let mut graphs: Vec<(String, PathBuf)> = vec![(
        "AUV example".into(),
        Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../examples/auv/software.toml"
        ))
        .into(),
    )];
    let small = dir.join("smallest.toml");
    std::fs::write(
        &small,
        "inputs = [\"A\"]\noutputs = [\"A\", \"B\"]\nmodules = [\"A\", \"B\"]\nedges = [[\"A\", \"B\"]]\n",
    )
    .expect("write");
    graphs.push(("A→B, A input and output".into(), small));
    for seed in [2u64, 5, 11] {
        let g = tangled(&Tangled {
            modules: 6 + seed as usize % 5,
            inputs: 2,
            outputs: 3,
            extra_edges: 6,
            seed,
        });
        let f = dir.join(format!("tangled-{seed}.toml"));
        std::fs::write(&f, toml_of(&g)).expect("write");
        let loops = g.edges().len();
        graphs.push((
            format!(
                "tangled seed {seed} ({} modules, {loops} edges)",
                g.module_count()
            ),
            f,
        ));
    }
    // Keep the other core busy.
    let stop = Arc::new(AtomicBool::new(false));
    let spinner = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            let mut x = 0u64;
            while !stop.load(Ordering::Relaxed) {
                x = x.wrapping_mul(6364136223846793005).wrapping_add(1);
                std::hint::black_box(x);
            }
        })
    };
    println!(
        "| graph | transport | jitter µs | periods | exchanges | false alarms | wrong responses | observations | outages | seconds | verdict |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|");
    let json = dir.join("r.json");
    let mut all_clean = true;
    for (name, file) in &graphs {
        let probe = run(file, "lockstep", 0, 50, &json);
        let per_period = probe["exchanges"].as_u64().expect("exchanges") / 50;
        let periods = target.div_ceil(per_period.max(1));
        for transport in ["inproc", "udp"] {
            for jitter in [200u64, 0] {
                let r = run(file, transport, jitter, periods, &json);
                let verdict = r["verdict"].as_str().unwrap_or("").to_string();
                let clean = verdict.starts_with("no fault");
                all_clean &= clean;
                println!(
                    "| {name} | {transport} | {jitter} | {periods} | {} | {} | {} | {} | {} | {:.1} | {} |",
                    r["exchanges"],
                    r["false_alarms"],
                    r["addressing_failures"],
                    r["observations"].as_array().map_or(0, |v| v.len()),
                    r["outages"].as_array().map_or(0, |v| v.len()),
                    r["seconds"].as_f64().unwrap_or(0.0),
                    if clean { "no fault" } else { &verdict }
                );
            }
        }
    }
    stop.store(true, Ordering::Relaxed);
    let _ = spinner.join();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(all_clean, "a soak ended with a fault verdict");
}
