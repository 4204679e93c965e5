//! Discrete-time plants (`[model] dt`): the simulator follows x_{k+1} = A x_k + B u_k + E w(t_k)
//! against a direct recursion, a continuous plant and its exact discretisation written as a discrete
//! file give the same runs and decisions, and blocks of runs give the single runs' bits.

use dyndiag_functional::bank::{design, run_bank, run_bank_block};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, hypotheses};
use dyndiag_observers::discretise;
use dyndiag_plant::Plant;
use nalgebra::DVector;

const DISCRETE: &str = include_str!("../../../examples/dc-motor/motor-discrete.toml");
const CONTINUOUS: &str = include_str!("../../../examples/dc-motor/motor.toml");

fn settings(fault: Option<usize>, keep: bool) -> RunSettings {
    RunSettings {
        fault,
        disturbance_scale: 1.0,
        keep_states: keep,
    }
}

/// The example with known phases, no noise and a single initial state: every sample follows from
/// the recursion, computed here with plain loops and `sin`.
#[test]
fn the_simulator_follows_the_discrete_recursion() {
    let text = DISCRETE
        .replacen(
            "{ amplitude = 0.2, period = 1.5 }",
            "{ amplitude = 0.2, period = 1.5, phase = 0.4 }",
            1,
        )
        .replacen(
            "{ amplitude = 0.1, period = 0.7 }",
            "{ amplitude = 0.1, period = 0.7, phase = -1.1 }",
            1,
        )
        .replacen("sigma = 0.005 ", "sigma = 0.0 ", 1)
        .replacen(
            "lo = [-0.1, -0.1]\nhi = [0.1, 0.1]",
            "lo = [0.05, -0.02]\nhi = [0.05, -0.02]",
            1,
        );
    let p = Plant::from_toml("d.toml", &text).unwrap_or_else(|d| panic!("{d}"));
    assert_eq!(p.dt(), Some(0.01));
    let hyps = hypotheses(&p, None).unwrap();
    let traj = Simulator::new(&p, hyps.clone()).run(&p, &settings(Some(0), true), &mut Rng::new(3));
    let h = 0.01;
    let mut x = DVector::from_vec(vec![0.05, -0.02]);
    let mut worst = 0.0f64;
    for k in 0..traj.t.len() {
        let lti = &hyps[traj.truth[k]].lti;
        let t = k as f64 * h;
        let y = (&lti.h_row() * &x)[0] + lti.d00() * traj.u[k];
        worst = worst.max((traj.y[k] - y).abs()).max((&traj.x[k] - &x).amax());
        let w = 0.2 * (std::f64::consts::TAU / 1.5 * t + 0.4).sin()
            + 0.1 * (std::f64::consts::TAU / 0.7 * t - 1.1).sin();
        x = &lti.f * &x + &lti.g_col() * p.inputs[0].value(t) + lti.e.column(0) * w;
    }
    assert!(traj.truth.contains(&1), "the fault switched on");
    assert!(worst < 1e-10, "largest difference {worst:e}");
}

/// motor.toml without its disturbances, and the same plant written as a discrete file whose A and B
/// are its exact discretisation (the fault as a parameter `s` that moves A and B from the nominal to
/// the faulty discretisation): the same states to rounding, the same decisions.
#[test]
fn a_continuous_plant_and_its_discretisation_agree() {
    let strip = |t: &str| {
        let a = t.find("[[disturbances]]").unwrap();
        let b = t.find("[noise]").unwrap();
        let t = format!("{}{}", &t[..a], &t[b..]);
        let e = t.find("E = [").unwrap();
        let end = e + t[e..].find("\n]\n").unwrap() + 3;
        format!("{}{}", &t[..e], &t[end..])
    };
    let cont = Plant::from_toml("c.toml", &strip(CONTINUOUS)).unwrap_or_else(|d| panic!("{d}"));
    let hyps = hypotheses(&cont, None).unwrap();
    let h = cont.simulation.sample_time;
    let d0 = discretise(&hyps[0].lti.f, &hyps[0].lti.g_col(), &hyps[0].lti.e, h).unwrap();
    let d1 = discretise(&hyps[1].lti.f, &hyps[1].lti.g_col(), &hyps[1].lti.e, h).unwrap();
    // entry = nominal + (s − 1)·10·(faulty − nominal): the nominal at s = 1, the faulty at s = 1.1
    let entry = |a: f64, b: f64| format!("\"{a:?} + (s - 1) * 10 * ({:?})\"", b - a);
    let rows: Vec<String> = (0..2)
        .map(|i| {
            format!(
                "[{}, {}]",
                entry(d0.a[(i, 0)], d1.a[(i, 0)]),
                entry(d0.a[(i, 1)], d1.a[(i, 1)])
            )
        })
        .collect();
    let model = format!(
        "[model]\ndt = {h:?}\nA = [{}]\nB = [[{}], [{}]]\nC = [0, 1]\n",
        rows.join(", "),
        entry(d0.b[0], d1.b[0]),
        entry(d0.b[1], d1.b[1])
    );
    let text = strip(CONTINUOUS);
    let a = text.find("[model]").unwrap();
    let b = text.find("[input]").unwrap();
    let text = format!("{}{model}\n{}", &text[..a], &text[b..])
        .replacen("b = 0.1 ", "b = 0.1\ns = 1.0 ", 1)
        .replacen(
            "deviations = { R = \"+10%\" }",
            "deviations = { s = \"+10%\" }",
            1,
        );
    let disc = Plant::from_toml("d.toml", &text).unwrap_or_else(|d| panic!("{d}\n{text}"));
    let dhyps = hypotheses(&disc, None).unwrap();
    for r in 0..4 {
        let s = settings(Some(0), true);
        let a = Simulator::new(&cont, hyps.clone()).run(&cont, &s, &mut Rng::for_run(1, 0, r));
        let b = Simulator::new(&disc, dhyps.clone()).run(&disc, &s, &mut Rng::for_run(1, 0, r));
        assert_eq!(a.truth, b.truth);
        for k in 0..a.t.len() {
            assert!((&a.x[k] - &b.x[k]).amax() < 1e-9, "run {r} sample {k}");
        }
        for (bank, dbank) in cont.banks.iter().zip(&disc.banks) {
            let ra = run_bank(&cont, &design(&cont, bank, &hyps, 1.0).unwrap(), &a, false);
            let rb = run_bank(&disc, &design(&disc, dbank, &dhyps, 1.0).unwrap(), &b, false);
            let differ = ra
                .decisions
                .iter()
                .zip(&rb.decisions)
                .filter(|(x, y)| x != y)
                .count();
            assert!(
                differ <= 1,
                "run {r}, bank {}: {differ} decisions differ",
                bank.name
            );
        }
    }
}

/// Every bank of the discrete example: blocks give the single runs' decisions.
#[test]
fn discrete_blocks_match_single_runs() {
    let p = Plant::from_toml("d.toml", DISCRETE).unwrap();
    let hyps = hypotheses(&p, Some(0.5)).unwrap();
    let sim = Simulator::new(&p, hyps.clone());
    let s = settings(Some(0), false);
    let mut rngs: Vec<Rng> = (0..9).map(|r| Rng::for_run(2, 0, r)).collect();
    let single: Vec<_> = rngs.iter_mut().map(|r| sim.run(&p, &s, r)).collect();
    let mut rngs: Vec<Rng> = (0..9).map(|r| Rng::for_run(2, 0, r)).collect();
    let blocks = sim.run_block(&p, &s, &mut rngs);
    for (a, b) in single.iter().zip(&blocks) {
        assert!(a.y.iter().zip(&b.y).all(|(x, y)| x.to_bits() == y.to_bits()));
    }
    for bank in &p.banks {
        let d = design(&p, bank, &hyps, 1.0).unwrap();
        let got = run_bank_block(&p, &d, &blocks);
        for (r, t) in single.iter().enumerate() {
            let want = run_bank(&p, &d, t, false);
            assert_eq!(want.decisions, got[r].decisions, "bank {} run {r}", bank.name);
            let (n, w, _) = want.tally();
            assert!(
                n > 0 && (w as f64) < 0.6 * n as f64,
                "bank {}: {w} of {n} wrong",
                bank.name
            );
        }
    }
}

#[test]
fn dt_must_be_the_sample_time() {
    let d = Plant::from_toml("d.toml", &DISCRETE.replacen("dt = 0.01", "dt = 0.02", 1)).unwrap_err();
    assert!(
        d.iter().any(
            |e| e.key == "model.dt" && e.message.contains("differs from simulation.sample_time = 0.01 s")
        ),
        "{d}"
    );
    let d = Plant::from_toml("d.toml", &DISCRETE.replacen("dt = 0.01", "dt = -1", 1)).unwrap_err();
    assert!(
        d.iter()
            .any(|e| e.key == "model.dt" && e.message.contains("positive")),
        "{d}"
    );
}
