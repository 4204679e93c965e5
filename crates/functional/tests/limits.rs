//! Runs that diverge stop at the first sample out of range and say where; memory bounds of the
//! designs computed without designing; the pole search refuses more runs than fit in memory.

use dyndiag_functional::bank::{
    OptimiseError, PoleObjective, design_bytes_bound, max_optimise_runs, optimise_bank_poles,
};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{MAX_STATE_MAGNITUDE, RunSettings, Simulator, hypotheses};
use dyndiag_functional::stochastic::{DisturbanceModel, augmented_dim, augmented_model};
use dyndiag_plant::Plant;

/// A one-state plant growing like e^{a t}, with a bank of each interval kind.
pub fn unstable(a: f64) -> Plant {
    let text = format!(
        r#"
name = "unstable"
states = ["x"]
[parameters]
a = {a}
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
deviations = {{ a = "+10%" }}
switching = {{ kind = "abrupt", at = 1.0 }}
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
"#
    );
    Plant::from_toml("unstable.toml", &text).unwrap_or_else(|d| panic!("{d}"))
}

fn gravimeter() -> Plant {
    Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/auv/gravimeter.toml"
    ))
    .unwrap()
}

#[test]
fn a_diverging_run_stops_at_the_first_sample_out_of_range() {
    let p = unstable(50.0);
    let sim = Simulator::new(&p, hypotheses(&p, None).unwrap());
    let s = RunSettings {
        fault: None,
        disturbance_scale: 1.0,
        keep_states: true,
    };
    let traj = sim.run(&p, &s, &mut Rng::new(1));
    let d = traj
        .diverged
        .clone()
        .expect("e^{50 t} leaves the range within 60 s");
    // x(t) ≈ (x0 + 1/50) e^{50 t}: past 10¹⁵⁰ near t = ln(10¹⁵⁰ · 50) / 50 ≈ 7 s.
    assert!((6.5..7.5).contains(&d.time), "{d:?}");
    assert_eq!(d.what, "x0");
    assert!(d.value.abs() > MAX_STATE_MAGNITUDE || !d.value.is_finite());
    assert_eq!(traj.t.len(), d.sample);
    assert_eq!(traj.x.len(), d.sample);
    assert!(traj.y.iter().all(|y| y.abs() <= MAX_STATE_MAGNITUDE));
    assert!(
        d.describe().contains(&format!("at sample {}", d.sample)),
        "{}",
        d.describe()
    );
    // A plant that grows but stays in range runs to the end.
    let p = unstable(0.5);
    let sim = Simulator::new(&p, hypotheses(&p, None).unwrap());
    let traj = sim.run(&p, &s, &mut Rng::new(1));
    assert!(traj.diverged.is_none());
    assert_eq!(traj.t.len(), p.simulation.samples());
}

#[test]
fn stable_runs_never_report_divergence() {
    let p = gravimeter();
    let sim = Simulator::new(&p, hypotheses(&p, Some(1.0)).unwrap());
    for seed in 0..5 {
        let s = RunSettings {
            fault: Some(0),
            disturbance_scale: 1.0,
            keep_states: false,
        };
        assert!(sim.run(&p, &s, &mut Rng::new(seed)).diverged.is_none());
    }
}

#[test]
fn the_augmented_dimension_is_the_one_built() {
    let p = gravimeter();
    let hyps = hypotheses(&p, None).unwrap();
    for model in [
        DisturbanceModel::Harmonics { drift: 1e-3 },
        DisturbanceModel::Band {
            band: [4.0, 20.0],
            order: 2,
        },
    ] {
        let built = augmented_model(&p, &hyps[0], &model, 1.0).unwrap();
        assert_eq!(augmented_dim(&p, &model), built.a.nrows(), "{model:?}");
    }
}

#[test]
fn design_bounds_grow_with_the_hypotheses_and_cover_the_kalman_schedule() {
    let p = gravimeter();
    for b in &p.banks {
        let one = design_bytes_bound(&p, b, 1);
        assert!(one > 0);
        assert_eq!(design_bytes_bound(&p, b, 3), 3 * one);
    }
    // A Kalman bank's bound includes its gains: one per sample here (6001 steps of 15 + 1 states).
    let k = p.banks.iter().find(|b| b.name == "kalman-tracks").unwrap();
    assert!(design_bytes_bound(&p, k, 1) >= 6001 * (8 * 16 + 40));
    // ... and never more than the schedule's bound for long runs.
    let mut long = p.clone();
    long.simulation.duration = 99_000.0;
    assert!(design_bytes_bound(&long, k, 1) < (dyndiag_observers::MAX_SCHEDULE_BYTES as u64) + (1 << 20));
}

#[test]
fn the_pole_search_refuses_more_runs_than_fit_and_diverging_runs() {
    let p = gravimeter();
    let max = max_optimise_runs(&p);
    assert_eq!(max, ((8u64 << 30) / (64 * 6001)) as usize);
    let hyps = hypotheses(&p, None).unwrap();
    let bank = p.banks.iter().find(|b| b.name == "interval").unwrap();
    let objective = PoleObjective::Decisions {
        fault_size: 0.5,
        disturbance_scale: 1.0,
        runs: max + 1,
        seed: 1,
    };
    let opts = dyndiag_observers::PoleSearchOptions::default();
    match optimise_bank_poles(&p, bank, &hyps, &objective, (-400.0, -0.1), &opts) {
        Err(OptimiseError::TooManyRuns { runs, max: m, .. }) => assert_eq!((runs, m), (max + 1, max)),
        other => panic!("expected TooManyRuns, got {:?}", other.map(|r| r.poles)),
    }
    let p = unstable(50.0);
    let hyps = hypotheses(&p, None).unwrap();
    let objective = PoleObjective::Decisions {
        fault_size: 0.5,
        disturbance_scale: 1.0,
        runs: 2,
        seed: 1,
    };
    match optimise_bank_poles(&p, &p.banks[0], &hyps, &objective, (-400.0, -0.1), &opts) {
        Err(OptimiseError::Diverged { run: 0, detail, .. }) => assert!(detail.contains("x0"), "{detail}"),
        other => panic!("expected Diverged, got {:?}", other.map(|r| r.poles)),
    }
}
