//! Plants of several inputs and outputs through the simulator and the banks (the DC motor with a
//! current and a speed sensor, `examples/dc-motor/motor2.toml`), and the additive kinds: a loss of
//! an actuator's effect is a change of `B`; a frozen sensor is refused with a clear error.

use dyndiag_functional::bank::{design, run_bank};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, hypotheses};
use dyndiag_plant::{EvalError, Plant};

const MOTOR: &str = include_str!("../../../examples/dc-motor/motor.toml");

fn motor2() -> Plant {
    Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/dc-motor/motor2.toml"
    ))
    .unwrap()
}

#[test]
fn the_two_sensor_motor_simulates_every_channel_and_its_banks_decide_mostly_right() {
    let p = motor2();
    // R at +100 % (the size scales the relative deviation; the biases keep their written sizes)
    let hyps = hypotheses(&p, Some(1.0)).unwrap();
    assert_eq!(hyps.len(), 4);
    let sim = Simulator::new(&p, hyps.clone());
    for fault in 0..p.faults.len() {
        let s = RunSettings {
            fault: Some(fault),
            disturbance_scale: 1.0,
            keep_states: true,
        };
        let traj = sim.run(&p, &s, &mut Rng::new(7 + fault as u64));
        assert!(traj.diverged.is_none());
        assert_eq!((traj.inputs, traj.outputs), (2, 2));
        let samples = traj.t.len();
        assert_eq!(traj.u.len(), 2 * samples);
        assert_eq!(traj.y.len(), 2 * samples);
        // The outputs are the states plus noise within the bounds (C = I, D = 0) and the fault's
        // bias on the speed sensor.
        for k in 0..samples {
            let (x, y) = (&traj.x[k], traj.y_at(k));
            let truth = traj.truth[k];
            let bias = if hyps[truth].name == "tacho-bias" {
                0.2
            } else {
                0.0
            };
            assert!(
                (y[0] - x[0]).abs() <= 3.0 * 0.01 * 2.0,
                "k {k}: current {} vs {}",
                y[0],
                x[0]
            );
            assert!(
                (y[1] - x[1] - bias).abs() <= 3.0 * 0.005 * 2.0,
                "k {k}: speed {} vs {}",
                y[1],
                x[1]
            );
            assert_eq!(traj.u_at(k)[0], p.inputs[0].value(traj.t[k]));
            assert_eq!(traj.u_at(k)[1], p.inputs[1].value(traj.t[k]));
        }
        for bank in &p.banks {
            let d = design(&p, bank, &hyps, 1.0).unwrap();
            let run = run_bank(&p, &d, &traj, true);
            let (counted, wrong, _) = run.tally();
            assert!(counted > 50, "{}: {counted} decisions", bank.name);
            let tr = run.trace.unwrap();
            if bank.name.contains("envelope") {
                // every hypothesis's envelope of both outputs
                assert_eq!(tr.envelopes[0].len(), 2 * hyps.len());
            } else if bank.name.contains("kalman") {
                // the posterior over the two sensors' exact likelihoods
                assert!(
                    (wrong as f64) < 0.2 * counted as f64,
                    "{} on fault {fault}: {wrong} of {counted} wrong",
                    bank.name
                );
            } else {
                assert_eq!(tr.residuals[0].len(), 2 * hyps.len());
                // the Luenberger bank on both sensors tells these four hypotheses apart
                assert!(
                    (wrong as f64) < 0.35 * counted as f64,
                    "{} on fault {fault}: {wrong} of {counted} wrong",
                    bank.name
                );
            }
        }
    }
    // The guarantee of the interval bank with vector outputs: on a fault-free run the nominal
    // observer accepts both sensors at every sample.
    let s = RunSettings {
        fault: None,
        disturbance_scale: 1.0,
        keep_states: false,
    };
    let bank = p.banks.iter().find(|b| b.name == "two-sensor-envelope").unwrap();
    let d = design(&p, bank, &hyps, 1.0).unwrap();
    for seed in 0..5 {
        let traj = sim.run(&p, &s, &mut Rng::new(100 + seed));
        let tr = run_bank(&p, &d, &traj, true).trace.unwrap();
        for (k, cons) in tr.consistent.iter().enumerate() {
            assert!(cons[0], "seed {seed}: the nominal envelope rejects sample {k}");
            let (lo, hi) = (tr.envelopes[k][0], tr.envelopes[k][1]);
            let y = traj.y_at(k);
            assert!(
                lo.0 <= y[0] && y[0] <= lo.1 && hi.0 <= y[1] && y[1] <= hi.1,
                "seed {seed}, sample {k}"
            );
        }
    }
}

#[test]
fn banks_that_take_one_channel_are_refused_on_the_two_sensor_motor() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/dc-motor/motor2.toml"
    ))
    .unwrap();
    let changed = text.replacen("kind = \"interval\"", "kind = \"tang-interval\"", 1);
    let p = Plant::from_toml("motor2.toml", &changed).unwrap();
    let hyps = hypotheses(&p, None).unwrap();
    let bank = p.banks.iter().find(|b| b.name == "two-sensor-envelope").unwrap();
    let e = design(&p, bank, &hyps, 1.0).unwrap_err().to_string();
    assert!(
        e.contains("takes one input and one output") && e.contains("2 inputs and 2 outputs"),
        "{e}"
    );
}

#[test]
fn a_lost_actuator_is_the_plant_with_that_column_of_b_scaled_and_a_frozen_sensor_holds_its_output() {
    let text = MOTOR.replacen(
        "additive = { kind = \"sensor-bias\", size = 0.05 }",
        "additive = { kind = \"actuator-loss\", size = 0.5 }",
        1,
    );
    let p = Plant::from_toml("motor.toml", &text).unwrap();
    let nominal = p.matrices(p.parameters()).unwrap();
    for (size, keep) in [(None, 0.5), (Some(0.4), 0.8)] {
        let hyps = hypotheses(&p, size).unwrap();
        let lost = hyps.iter().find(|h| h.name == "tacho-bias").unwrap();
        assert_eq!(lost.lti.g, &nominal.g * keep);
        assert!(lost.offsets.is_zero());
    }
    // more than all of the effect
    match hypotheses(&p, Some(2.5)) {
        Err(EvalError::Unsupported(m)) => assert!(m.contains("more than all of it"), "{m}"),
        other => panic!("{other:?}"),
    }
    let text = MOTOR.replacen(
        "additive = { kind = \"sensor-bias\", size = 0.05 }",
        "additive = { kind = \"sensor-freeze\" }",
        1,
    );
    let p = Plant::from_toml("motor.toml", &text).unwrap();
    // a frozen sensor: the nominal model, no offsets, its output held (tests/frozen.rs)
    let hyps = hypotheses(&p, None).unwrap();
    let frozen = hyps.iter().find(|h| h.name == "tacho-bias").unwrap();
    assert_eq!((frozen.frozen, frozen.offsets.is_zero()), (Some(0), true));
    assert_eq!(frozen.lti.g, nominal.g);
}

#[test]
fn an_input_offset_is_taken_out_on_its_own_channel_only() {
    // A feed-through of the voltage into the current sensor, and a bias of the load input (whose
    // column of D is zero): no output offset follows from the load bias.
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/dc-motor/motor2.toml"
    ))
    .unwrap()
    .replace("C = [", "D = [[0.5, 0], [0, 0]]\nC = [")
    .replace(
        "additive = { kind = \"actuator-bias\", channel = \"voltage\", size = 1.0, ramp = 2.0 }",
        "additive = { kind = \"actuator-bias\", channel = \"load\", size = 0.5 }",
    );
    let p = Plant::from_toml("motor2.toml", &text).unwrap();
    let hyps = hypotheses(&p, None).unwrap();
    let i = hyps.iter().position(|h| h.name == "driver-offset").unwrap();
    assert_eq!((hyps[i].offsets.input, hyps[i].offsets.input_channel), (0.5, 1));
    for bank in &p.banks {
        let d = design(&p, bank, &hyps, 1.0).unwrap();
        assert_eq!(d.offsets[i].output, 0.0, "{}", bank.name);
        assert_eq!(d.offsets[i].input, 0.5, "{}", bank.name);
    }
    // A bias of the voltage, whose column of D is not zero, is refused by the banks.
    let text = text.replace(
        "additive = { kind = \"actuator-bias\", channel = \"load\", size = 0.5 }",
        "additive = { kind = \"actuator-bias\", channel = \"voltage\", size = 0.5 }",
    );
    let p = Plant::from_toml("motor2.toml", &text).unwrap();
    let hyps = hypotheses(&p, None).unwrap();
    let e = design(&p, &p.banks[0], &hyps, 1.0).unwrap_err().to_string();
    assert!(e.contains("non-zero column of D"), "{e}");
}

#[test]
fn trajectories_reused_from_a_plant_of_several_channels_hold_one_channel_each_after_a_run_of_one() {
    let two = motor2();
    let one = Plant::from_toml("motor.toml", MOTOR).unwrap();
    let s = RunSettings {
        fault: Some(0),
        disturbance_scale: 1.0,
        keep_states: false,
    };
    let mut out = Vec::new();
    let sim2 = Simulator::new(&two, hypotheses(&two, None).unwrap());
    sim2.run_block_into(&two, &s, &mut [Rng::new(1), Rng::new(2)], &mut out);
    assert!(out.iter().all(|t| (t.inputs, t.outputs) == (2, 2)));
    // the motor without its additive fault runs in lanes
    let mut one_lanes = one.clone();
    one_lanes.faults.retain(|f| f.additive.is_none());
    let sim1 = Simulator::new(&one_lanes, hypotheses(&one_lanes, None).unwrap());
    sim1.run_block_into(&one_lanes, &s, &mut [Rng::new(1), Rng::new(2)], &mut out);
    for t in &out {
        assert_eq!((t.inputs, t.outputs), (1, 1));
        assert_eq!(t.u.len(), t.t.len());
        assert_eq!(t.y.len(), t.t.len());
    }
}

#[test]
fn the_envelopes_of_a_sensor_bias_hypothesis_are_in_the_measurements_terms() {
    // the tachometer bias in force from the start: its observer's envelope holds every measurement
    let text = MOTOR.replace(
        "switching = { kind = \"periodic\", period = 4.0, duty = 0.5, offset = \"random\" }",
        "switching = { kind = \"abrupt\", at = 0.0 }",
    );
    assert_ne!(text, MOTOR);
    let p = Plant::from_toml("motor.toml", &text).unwrap();
    let hyps = hypotheses(&p, None).unwrap();
    let i = hyps.iter().position(|h| h.name == "tacho-bias").unwrap();
    let sim = Simulator::new(&p, hyps.clone());
    let bank = p.banks.iter().find(|b| b.name == "speed-envelope").unwrap();
    let d = design(&p, bank, &hyps, 1.0).unwrap();
    for seed in 0..4 {
        let s = RunSettings {
            fault: Some(i - 1),
            disturbance_scale: 1.0,
            keep_states: false,
        };
        let traj = sim.run(&p, &s, &mut Rng::new(seed));
        assert!(traj.truth.iter().all(|&t| t == i));
        let tr = run_bank(&p, &d, &traj, true).trace.unwrap();
        for k in 0..traj.t.len() {
            let (lo, hi) = tr.envelopes[k][i];
            assert!(tr.consistent[k][i], "seed {seed}, sample {k}");
            assert!(
                lo <= traj.y[k] && traj.y[k] <= hi,
                "seed {seed}, sample {k}: {} not in [{lo}, {hi}]",
                traj.y[k]
            );
        }
    }
}

/// The interacting Kalman rules of several outputs: on the two-sensor motor, `glr` and `tracks`
/// decide each hypothesis in runs where it is true about as well as the `posterior` rule on the
/// same runs, and a `glr` that can never switch keeps its first decision.
#[test]
fn glr_and_tracks_decide_on_the_two_sensor_motor() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/dc-motor/motor2.toml"
    ))
    .unwrap();
    let variants = [
        ("posterior", text.clone()),
        (
            "glr",
            text.replacen("rule = \"posterior\"", "rule = \"glr\"", 1)
                .replacen(
                    "switch_probability = 1e-3",
                    "threshold = 8.0\nwindow = 1.0\nrestart_every = 0.5",
                    1,
                ),
        ),
        (
            "tracks",
            text.replacen("rule = \"posterior\"", "rule = \"tracks\"", 1)
                .replacen(
                    "switch_probability = 1e-3",
                    "penalty = 7.0\ngrid = 0.1\ntracks = 8\nmerge_after = 2.0",
                    1,
                ),
        ),
        (
            "glr-never",
            text.replacen("rule = \"posterior\"", "rule = \"glr\"", 1)
                .replacen(
                    "switch_probability = 1e-3",
                    "threshold = 1e300\nwindow = 1.0\nrestart_every = 0.5",
                    1,
                ),
        ),
    ];
    let mut wrong = Vec::new();
    for (name, text) in &variants {
        let mut p = Plant::from_toml("motor2.toml", text).unwrap_or_else(|d| panic!("{name}: {d}"));
        p.simulation.duration = 8.0;
        p.banks.retain(|b| b.name == "two-sensor-kalman");
        let hyps = hypotheses(&p, None).unwrap();
        let d = design(&p, &p.banks[0], &hyps, 1.0).unwrap();
        let sim = Simulator::new(&p, hyps.clone());
        let (mut bad, mut all) = (0usize, 0usize);
        for fault in 0..p.faults.len() {
            for r in 0..3 {
                let s = RunSettings {
                    fault: Some(fault),
                    disturbance_scale: 1.0,
                    keep_states: false,
                };
                let traj = sim.run(&p, &s, &mut Rng::for_run(8, fault as u64, r));
                let run = run_bank(&p, &d, &traj, false);
                assert!(!run.decisions.is_empty());
                if *name == "glr-never" {
                    let first = run.decisions[0].decided;
                    assert!(run.decisions.iter().all(|x| x.decided == first), "{name}");
                }
                let (n, w, _) = run.tally();
                bad += w;
                all += n;
            }
        }
        wrong.push((name.to_string(), bad as f64 / all as f64));
    }
    let posterior = wrong[0].1;
    for (name, w) in &wrong[1..3] {
        assert!(
            *w <= (2.0 * posterior).max(0.2),
            "{name}: {w} wrong against the posterior's {posterior}"
        );
    }
    // a rule that never switches is wrong whenever the fault is in force
    assert!(wrong[3].1 > 2.0 * wrong[1].1, "{wrong:?}");
}
