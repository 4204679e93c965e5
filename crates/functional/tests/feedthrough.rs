//! What the feed-through D and a fault of the output row C do in simulated runs and banks: y carries
//! C_truth x + D u, the observers take y − D u (so that an interval bank still bounds the true state
//! and its envelopes contain y), and a sensor-gain fault moves y while it is active.

use dyndiag_functional::bank::{design, run_bank};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, hypotheses};
use dyndiag_plant::Plant;

const EXAMPLE: &str = include_str!("../../../examples/auv/gravimeter.toml");

/// The example with a feed-through `d`, bounded (clipped) noise and an output-row parameter Ks with
/// a fault of its own.
fn plant(d: f64) -> Plant {
    let text = EXAMPLE
        .replacen("H = [1, 0, 0, 0]", &format!("H = [\"Ks\", 0, 0, 0]\nD = {d:?}"), 1)
        .replacen("Ky = 0.2\n", "Ky = 0.2\nKs = 1.0\n", 1)
        .replacen("clip = false", "clip = true", 1)
        .replacen(
            "offset = \"random\" }\n",
            "offset = \"random\" }\n\n[[faults]]\nname = \"Ks\"\ndeviations = { Ks = \"+20%\" }\nswitching = { kind = \"periodic\", period = 20.0, duty = 0.5, offset = \"random\" }\n",
            1,
        );
    let mut p = Plant::from_toml("d.toml", &text).unwrap_or_else(|e| panic!("{e}"));
    p.simulation.duration = 20.0;
    p
}

#[test]
fn y_carries_the_feedthrough_and_the_true_output_row() {
    let (p0, pd) = (plant(0.0), plant(0.05));
    for fault in [None, Some(0), Some(1)] {
        let s = RunSettings {
            fault,
            disturbance_scale: 1.0,
            keep_states: true,
        };
        let a = Simulator::new(&p0, hypotheses(&p0, None).unwrap()).run(&p0, &s, &mut Rng::new(5));
        let b = Simulator::new(&pd, hypotheses(&pd, None).unwrap()).run(&pd, &s, &mut Rng::new(5));
        assert_eq!(a.x, b.x, "D does not enter the state");
        for k in 0..a.y.len() {
            let want = a.y[k] + 0.05 * a.u[k];
            assert!((b.y[k] - want).abs() <= 1e-15 * (1.0 + want.abs()), "sample {k}");
            // the output row of the true hypothesis: Ks +20 % while the Ks fault is active
            let ks = if a.truth[k] == 2 { 1.2 } else { 1.0 };
            let clean = ks * a.x[k][0];
            assert!(
                (a.y[k] - clean).abs() <= p0.noise[0].bound() * (1.0 + 1e-12) + 1e-15,
                "sample {k}: y − C x is the noise"
            );
        }
        if fault == Some(1) {
            assert!(a.truth.contains(&2), "the sensor fault switched on");
        }
    }
}

/// With bounded noise and no fault, every interval-kind bank of a plant with feed-through bounds
/// the true state at every sample, never rejects the nominal hypothesis, and its envelopes (given in
/// y's terms) contain y; ignoring D (the observers taking y itself) would put y outside them.
#[test]
fn interval_banks_take_y_minus_d_u() {
    let p = plant(0.05);
    let hyps = hypotheses(&p, None).unwrap();
    let sim = Simulator::new(&p, hyps.clone());
    let s = RunSettings {
        fault: None,
        disturbance_scale: 1.0,
        keep_states: true,
    };
    let traj = sim.run(&p, &s, &mut Rng::new(11));
    let mut checked = 0;
    for bank in p
        .banks
        .iter()
        .filter(|b| matches!(b.kind().as_str(), "interval" | "tang-interval"))
    {
        let d = design(&p, bank, &hyps, 1.0).unwrap();
        assert_eq!(d.feedthrough[(0, 0)], 0.05);
        let run = run_bank(&p, &d, &traj, true);
        let tr = run.trace.as_ref().unwrap();
        for k in 0..traj.y.len() {
            let (lo, hi) = &tr.bounds[k][0];
            for i in 0..p.n() {
                assert!(
                    lo[i] <= traj.x[k][i] && traj.x[k][i] <= hi[i],
                    "{}: x{i} at {k}",
                    bank.name
                );
            }
            let (ylo, yhi) = tr.envelopes[k][0];
            assert!(ylo <= traj.y[k] && traj.y[k] <= yhi, "{}: y at {k}", bank.name);
            assert!(tr.consistent[k][0], "{}: nominal rejected at {k}", bank.name);
        }
        // the same bank fed y itself (D u not taken out) leaves the envelope
        let mut blind = d.clone();
        blind.feedthrough.fill(0.0);
        let run = run_bank(&p, &blind, &traj, true);
        let tr = run.trace.as_ref().unwrap();
        assert!(
            (0..traj.y.len()).any(|k| !tr.consistent[k][0]),
            "{}: ignoring D went unnoticed",
            bank.name
        );
        checked += 1;
    }
    assert_eq!(checked, 3);
}
