//! A campaign's options are checked and its memory planned before anything is designed or simulated;
//! a diverging run ends the campaign with the cell, run and sample.

use dyndiag_campaign::{CampaignError, CampaignOptions, MAX_RUNS, evaluate, plan};
use dyndiag_plant::Plant;

fn gravimeter() -> Plant {
    Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/auv/gravimeter.toml"
    ))
    .unwrap()
}

fn opts(runs: usize) -> CampaignOptions {
    CampaignOptions {
        runs,
        threads: 2,
        fault_free_runs: 0,
        tuning_runs: 0,
        faults: vec![0.5],
        disturbances: vec![1.0],
        ..CampaignOptions::default()
    }
}

fn bad_option(e: CampaignError) -> (&'static str, String) {
    match e {
        CampaignError::BadOption { option, message, .. } => (option, message),
        other => panic!("expected a bad option, got {other}"),
    }
}

#[test]
fn runs_are_at_least_one_and_at_most_the_limit() {
    let p = gravimeter();
    let (o, m) = bad_option(plan(&p, &opts(0)).unwrap_err());
    assert_eq!((o, m.as_str()), ("runs", "at least one run per cell"));
    let (o, m) = bad_option(plan(&p, &opts(MAX_RUNS + 1)).unwrap_err());
    assert_eq!(o, "runs");
    assert!(m.contains("1000000"), "{m}");
    // 10¹² runs: refused at once, nothing allocated.
    let (o, _) = bad_option(plan(&p, &opts(1_000_000_000_000)).unwrap_err());
    assert_eq!(o, "runs");
    for field in ["fault_free_runs", "tuning_runs"] {
        let mut o = opts(1);
        match field {
            "fault_free_runs" => o.fault_free_runs = MAX_RUNS + 1,
            _ => o.tuning_runs = MAX_RUNS + 1,
        }
        assert_eq!(bad_option(plan(&p, &o).unwrap_err()).0, field);
    }
    // The limit itself is planned, not refused.
    let planned = plan(&p, &opts(MAX_RUNS)).unwrap();
    assert!(planned.memory.total() <= planned.memory.budget);
    // The same checks run first in evaluate.
    assert_eq!(
        bad_option(evaluate(&p, &opts(0), &|_, _| {}).unwrap_err()).0,
        "runs"
    );
}

#[test]
fn the_grid_is_non_empty_and_its_sizes_are_allowed_by_the_deviations() {
    let p = gravimeter();
    let mut o = opts(1);
    o.faults.clear();
    assert_eq!(bad_option(plan(&p, &o).unwrap_err()).0, "faults");
    let mut o = opts(1);
    o.disturbances.clear();
    assert_eq!(bad_option(plan(&p, &o).unwrap_err()).0, "disturbances");
    let mut o = opts(1);
    o.faults = vec![0.5, f64::NAN];
    assert_eq!(bad_option(plan(&p, &o).unwrap_err()).0, "faults");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/auv/gravimeter.toml"
    ))
    .unwrap()
    .replace("Ke = \"+10%\"", "Ke = \"-10%\"");
    let neg = Plant::from_toml("neg.toml", &text).unwrap();
    let mut o = opts(1);
    o.faults = vec![0.1, 1.0];
    let (opt, m) = bad_option(plan(&neg, &o).unwrap_err());
    assert_eq!(opt, "faults");
    assert!(
        m.contains("neg.toml:") && m.contains("faults[0].deviations.Ke"),
        "{m}"
    );
}

#[test]
fn a_grid_too_large_for_memory_is_refused_before_designing() {
    let p = gravimeter();
    let mut o = opts(1);
    // 250 000 cells of 7 banks: tens of GB of designs.
    o.faults = (1..=500).map(|i| i as f64 / 100.0).collect();
    o.disturbances = (0..500).map(|i| i as f64 / 100.0).collect();
    let t0 = std::time::Instant::now();
    match plan(&p, &o) {
        Err(CampaignError::TooLarge(m)) => {
            assert_eq!(m.cells, 250_000);
            let text = m.to_string();
            assert!(text.contains("250000 cells") && text.contains("8 GiB"), "{text}");
        }
        other => panic!("expected TooLarge, got {other:?}"),
    }
    assert!(t0.elapsed().as_secs() < 5, "planning designs nothing");
}

#[test]
fn workers_are_no_more_than_fit() {
    let mut p = gravimeter();
    // 10⁷ samples: a worker holds about 1 GB.
    p.simulation.duration = 99_999.99;
    assert_eq!(p.simulation.samples(), dyndiag_plant::limits::MAX_SAMPLES);
    let mut o = opts(100);
    o.threads = 64;
    let planned = plan(&p, &o).unwrap();
    assert!(planned.workers < 64 && planned.workers >= 1, "{planned:?}");
    assert!(planned.memory.total() <= planned.memory.budget, "{planned:?}");
    // Short runs: as many workers as asked for (and runs to give them), never thousands.
    let planned = plan(&gravimeter(), &o).unwrap();
    assert_eq!(planned.workers, 64);
    o.threads = 1_000_000;
    o.runs = 1000;
    assert_eq!(
        plan(&gravimeter(), &o).unwrap().workers,
        dyndiag_campaign::MAX_WORKERS
    );
}

/// A one-state plant growing like e^{50 t}: out of range after about 7 s.
fn unstable() -> Plant {
    let text = r#"
name = "unstable"
states = ["x"]
[parameters]
a = 50.0
[model]
F = [["a"]]
G = [1]
H = [1]
[input]
kind = "constant"
value = 1.0
[noise]
sigma = 1e-3
bandwidth = 10.0
k = 3.0
[initial]
lo = [0.0]
hi = [0.1]
[[faults]]
name = "a"
deviations = { a = "+10%" }
switching = { kind = "abrupt", at = 1.0 }
[simulation]
sample_time = 0.01
duration = 60.0
[[banks]]
name = "interval"
kind = "interval"
poles = [-5.0]
[banks.decision]
rule = "unique-consistent"
undetermined = "error"
reinit = "on-inconsistency"
guard = 2.0
decide_every = 0.1
"#;
    Plant::from_toml("unstable.toml", text).unwrap()
}

#[test]
fn a_diverging_run_ends_the_campaign_naming_the_first_one_whatever_the_threads() {
    let p = unstable();
    let mut seen = Vec::new();
    for threads in [1, 2, 4] {
        let mut o = opts(6);
        o.threads = threads;
        o.faults = vec![0.1, 0.5];
        match evaluate(&p, &o, &|_, _| {}) {
            Err(CampaignError::Diverged {
                kind,
                run,
                fault,
                detail,
                ..
            }) => {
                assert!(detail.contains("x0") && detail.contains("at sample"), "{detail}");
                seen.push((kind, run, fault, detail));
            }
            other => panic!("expected Diverged, got {:?}", other.map(|r| r.cells.len())),
        }
    }
    assert_eq!(seen[0].0, "evaluated");
    assert_eq!((seen[0].1, seen[0].2), (0, 0.1));
    assert!(seen.iter().all(|s| *s == seen[0]), "{seen:?}");
}
