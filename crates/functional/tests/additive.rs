//! Additive faults (sensor and actuator biases): what the simulator adds, that each bank's observer
//! of the biased hypothesis takes the bias out (an interval observer of the true hypothesis stays
//! consistent and bounds the state; a Kalman bank's filter of it decides for it), and that blocks
//! give the single runs' decisions.

use dyndiag_functional::bank::{design, run_bank, run_bank_block};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, hypotheses};
use dyndiag_plant::Plant;

const MOTOR: &str = include_str!("../../../examples/dc-motor/motor.toml");
const DISCRETE: &str = include_str!("../../../examples/dc-motor/motor-discrete.toml");

fn settings(fault: Option<usize>) -> RunSettings {
    RunSettings {
        fault,
        disturbance_scale: 1.0,
        keep_states: true,
    }
}

/// The motor with its tacho-bias fault at `b` and an actuator bias `c` (the third hypothesis).
fn motor(b: f64, c: f64, switching: &str) -> Plant {
    // the example without its frozen tachometer (tests/frozen.rs), the drive offset fault 2
    let cut = MOTOR
        .find("\n[[faults]]\nname = \"tacho-stuck\"")
        .unwrap_or(MOTOR.len());
    let text = MOTOR[..cut]
        .replacen("size = 0.05 }", &format!("size = {b:?} }}"), 1)
        .replacen(
            "switching = { kind = \"periodic\", period = 4.0, duty = 0.5, offset = \"random\" }",
            switching,
            1,
        )
        + &format!(
            "\n[[faults]]\nname = \"drive-offset\"\nadditive = {{ kind = \"actuator-bias\", size = {c:?} }}\n{switching}\n"
        );
    Plant::from_toml("m.toml", &text).unwrap_or_else(|d| panic!("{d}"))
}

const PERIODIC: &str = "switching = { kind = \"periodic\", period = 4.0, duty = 0.5, offset = \"random\" }";

#[test]
fn a_sensor_bias_adds_to_y_while_it_is_in_force() {
    let (a, b) = (motor(0.05, 0.3, PERIODIC), motor(0.07, 0.3, PERIODIC));
    let run = |p: &Plant| {
        Simulator::new(p, hypotheses(p, None).unwrap()).run(p, &settings(Some(1)), &mut Rng::new(9))
    };
    let (ra, rb) = (run(&a), run(&b));
    assert_eq!(ra.x, rb.x, "a sensor bias does not touch the state");
    assert!(ra.truth.contains(&2) && ra.truth.contains(&0));
    for k in 0..ra.y.len() {
        let want = if ra.truth[k] == 2 { 0.02 } else { 0.0 };
        assert!((rb.y[k] - ra.y[k] - want).abs() < 1e-12, "sample {k}");
    }
}

/// The discrete motor (no Kalman bank) with an actuator bias in force from t = 0, no noise, known
/// phases and one initial state: the state follows x' = A x + B (u + c) + E w.
#[test]
fn an_actuator_bias_enters_the_plant_s_input() {
    let c = 0.4;
    let cut = DISCRETE.find("[[banks]]\nname = \"speed-kalman\"").unwrap();
    let text = DISCRETE[..cut]
        .replacen("{ amplitude = 0.2, period = 1.5 }", "{ amplitude = 0.2, period = 1.5, phase = 0.4 }", 1)
        .replacen("{ amplitude = 0.1, period = 0.7 }", "{ amplitude = 0.1, period = 0.7, phase = -1.1 }", 1)
        .replacen("sigma = 0.005 ", "sigma = 0.0 ", 1)
        .replacen("lo = [-0.1, -0.1]\nhi = [0.1, 0.1]", "lo = [0.05, -0.02]\nhi = [0.05, -0.02]", 1)
        .replacen(
            "deviations = { R = \"+10%\" }\nswitching = { kind = \"periodic\", period = 6.0, duty = 0.5, offset = \"random\" }",
            &format!("additive = {{ kind = \"actuator-bias\", size = {c:?} }}\nswitching = {{ kind = \"abrupt\", at = 0.0 }}"),
            1,
        );
    let p = Plant::from_toml("d.toml", &text).unwrap_or_else(|d| panic!("{d}"));
    let hyps = hypotheses(&p, None).unwrap();
    let traj = Simulator::new(&p, hyps.clone()).run(&p, &settings(Some(0)), &mut Rng::new(3));
    let lti = &hyps[1].lti;
    let mut x = nalgebra::DVector::from_vec(vec![0.05, -0.02]);
    let h = 0.01;
    for k in 0..traj.t.len() {
        assert_eq!(traj.truth[k], 1);
        assert!((&traj.x[k] - &x).amax() < 1e-10, "sample {k}");
        let y = (&lti.h_row() * &x)[0] + lti.d00() * (traj.u[k] + c);
        assert!((traj.y[k] - y).abs() < 1e-10, "sample {k}");
        let t = k as f64 * h;
        let w = 0.2 * (std::f64::consts::TAU / 1.5 * t + 0.4).sin()
            + 0.1 * (std::f64::consts::TAU / 0.7 * t - 1.1).sin();
        x = &lti.f * &x + &lti.g_col() * (p.inputs[0].value(t) + c) + lti.e.column(0) * w;
    }
}

/// With bounded noise and each bias in force for the whole run, the interval bank's observer of
/// that hypothesis is consistent at every sample and bounds the true state; the nominal observer is
/// rejected (the bias is ten noise bounds); the Luenberger bank decides for it almost always.
#[test]
fn the_biased_hypothesis_s_observers_take_the_bias_out() {
    let p = motor(0.15, 0.6, "switching = { kind = \"abrupt\", at = 0.0 }");
    let text_clip = |p: &Plant| {
        let mut p = p.clone();
        p.noise[0].clip = true;
        p
    };
    let p = text_clip(&p);
    let hyps = hypotheses(&p, None).unwrap();
    let sim = Simulator::new(&p, hyps.clone());
    for fault in [1usize, 2] {
        let traj = sim.run(&p, &settings(Some(fault)), &mut Rng::new(21));
        let truth = fault + 1;
        assert!(traj.truth.iter().all(|&t| t == truth));
        for bank in &p.banks {
            let d = design(&p, bank, &hyps, 1.0).unwrap();
            let run = run_bank(&p, &d, &traj, true);
            let tr = run.trace.as_ref().unwrap();
            if bank.kind().as_str() == "interval" {
                for k in 0..traj.y.len() {
                    assert!(
                        tr.consistent[k][truth],
                        "{}: hypothesis {truth} rejected at {k}",
                        bank.name
                    );
                    let (lo, hi) = &tr.bounds[k][truth];
                    for i in 0..p.n() {
                        assert!(
                            lo[i] <= traj.x[k][i] && traj.x[k][i] <= hi[i],
                            "{}: x{i} at {k}",
                            bank.name
                        );
                    }
                }
                assert!(
                    (0..traj.y.len()).any(|k| !tr.consistent[k][0]),
                    "nominal never rejected"
                );
            } else {
                let right = run.decisions.iter().filter(|r| r.decided == Some(truth)).count();
                assert!(
                    right * 10 >= run.decisions.len() * 9,
                    "{}: {right} of {} right",
                    bank.name,
                    run.decisions.len()
                );
            }
        }
    }
}

#[test]
fn blocks_match_single_runs_and_kalman_banks_take_the_bias_out() {
    let p = motor(0.05, 0.3, PERIODIC);
    let hyps = hypotheses(&p, Some(0.5)).unwrap();
    let sim = Simulator::new(&p, hyps.clone());
    let s = RunSettings {
        keep_states: false,
        ..settings(Some(1))
    };
    let mut rngs: Vec<Rng> = (0..5).map(|r| Rng::for_run(4, 1, r)).collect();
    let blocks = sim.run_block(&p, &s, &mut rngs);
    for (r, t) in blocks.iter().enumerate() {
        let single = sim.run(&p, &s, &mut Rng::for_run(4, 1, r as u64));
        assert_eq!(single.y, t.y);
    }
    for bank in &p.banks {
        let d = design(&p, bank, &hyps, 1.0).unwrap();
        let got = run_bank_block(&p, &d, &blocks);
        for (r, t) in blocks.iter().enumerate() {
            assert_eq!(run_bank(&p, &d, t, false).decisions, got[r].decisions);
        }
    }
    // the discrete motor's Kalman bank with a sensor bias in force from the start decides for it,
    // and blocks give its single runs' decisions
    let text = DISCRETE
        .replacen(
            "deviations = { R = \"+10%\" }\nswitching = { kind = \"periodic\", period = 6.0, duty = 0.5, offset = \"random\" }",
            "additive = { kind = \"sensor-bias\", size = 0.1 }\nswitching = { kind = \"abrupt\", at = 0.0 }",
            1,
        );
    let p = Plant::from_toml("d.toml", &text).unwrap_or_else(|d| panic!("{d}"));
    let hyps = hypotheses(&p, None).unwrap();
    let sim = Simulator::new(&p, hyps.clone());
    let kalman = p.banks.iter().find(|b| b.kind().as_str() == "kalman").unwrap();
    let d = design(&p, kalman, &hyps, 1.0).unwrap();
    let s = RunSettings {
        keep_states: false,
        ..settings(Some(0))
    };
    let mut rngs: Vec<Rng> = (0..4).map(|r| Rng::for_run(5, 0, r)).collect();
    let blocks = sim.run_block(&p, &s, &mut rngs);
    let got = run_bank_block(&p, &d, &blocks);
    for (r, t) in blocks.iter().enumerate() {
        let want = run_bank(&p, &d, t, false);
        assert_eq!(want.decisions, got[r].decisions);
        let right = want.decisions.iter().filter(|x| x.decided == Some(1)).count();
        assert!(
            right * 10 >= want.decisions.len() * 9,
            "run {r}: {right} of {}",
            want.decisions.len()
        );
    }
    // and fault-free runs for nominal (without the offsets the two filters would be the same filter,
    // and one of the two would fail)
    let free = RunSettings { fault: None, ..s };
    for r in 0..3 {
        let t = sim.run(&p, &free, &mut Rng::for_run(6, 0, r));
        let run = run_bank(&p, &d, &t, false);
        let right = run.decisions.iter().filter(|x| x.decided == Some(0)).count();
        assert!(
            right * 10 >= run.decisions.len() * 9,
            "fault-free run {r}: {right} of {}",
            run.decisions.len()
        );
    }
}

/// A drift: the bias grows linearly from each onset (the first sample the fault is in force) to its
/// full size over `ramp` seconds, and starts again from 0 at the next onset.
#[test]
fn a_ramped_bias_is_a_drift_from_each_onset() {
    let ramped = |b: f64| {
        let text = MOTOR.replacen("size = 0.05 }", &format!("size = {b:?}, ramp = 1.5 }}"), 1);
        Plant::from_toml("m.toml", &text).unwrap_or_else(|d| panic!("{d}"))
    };
    let (a, b) = (ramped(0.05), ramped(0.09));
    let run = |p: &Plant| {
        Simulator::new(p, hypotheses(p, None).unwrap()).run(p, &settings(Some(1)), &mut Rng::new(13))
    };
    let (ra, rb) = (run(&a), run(&b));
    assert_eq!(ra.x, rb.x);
    let mut onset = None;
    let mut full = 0;
    for k in 0..ra.y.len() {
        let t = ra.t[k];
        let want = if ra.truth[k] == 2 {
            let on = *onset.get_or_insert(t);
            let f = ((t - on) / 1.5f64).min(1.0);
            full += usize::from(f == 1.0);
            0.04 * f
        } else {
            onset = None;
            0.0
        };
        assert!(
            (rb.y[k] - ra.y[k] - want).abs() < 1e-12,
            "sample {k}: {} vs {want}",
            rb.y[k] - ra.y[k]
        );
    }
    assert!(full > 0, "the ramp reached its full size");
}
