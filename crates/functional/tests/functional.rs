//! Runs of the gravimeter example: guaranteed bounds, decisions on planted cases, reproducibility.

use dyndiag_functional::bank::{design, run_bank};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, hypotheses};
use dyndiag_plant::{BankKind, Plant};

fn gravimeter() -> Plant {
    Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/auv/gravimeter.toml"
    ))
    .unwrap()
}

fn bank(p: &Plant, kind: BankKind) -> dyndiag_plant::Bank {
    p.banks.iter().find(|b| b.kind() == kind).unwrap().clone()
}

#[test]
fn the_nominal_interval_observers_contain_the_true_state_at_every_step() {
    let mut p = gravimeter();
    p.noise[0].clip = true; // bounded noise: the guarantee's assumption
    p.simulation.duration = 20.0;
    let hyps = hypotheses(&p, None).unwrap();
    let sim = Simulator::new(&p, hyps.clone());
    for kind in [BankKind::Interval, BankKind::TangInterval] {
        for scale in [0.1, 1.0] {
            let d = design(&p, &bank(&p, kind), &hyps, scale).unwrap();
            for seed in 0..30 {
                let traj = sim.run(
                    &p,
                    &RunSettings {
                        fault: None,
                        disturbance_scale: scale,
                        keep_states: true,
                    },
                    &mut Rng::new(seed),
                );
                let run = run_bank(&p, &d, &traj, true);
                let trace = run.trace.unwrap();
                assert_eq!(trace.bounds.len(), traj.t.len());
                for k in 0..traj.t.len() {
                    assert!(
                        trace.consistent[k][0],
                        "{kind:?}, seed {seed}, sample {k}: nominal observer inconsistent"
                    );
                    // Entry k bounds x_k, the state of the same sample, and its envelope holds y_k.
                    let (lo, hi) = &trace.bounds[k][0];
                    for r in 0..p.n() {
                        let x = traj.x[k][r];
                        assert!(
                            lo[r] <= x && x <= hi[r],
                            "{kind:?}, seed {seed}, k {k}, state {r}: {} <= {x} <= {}",
                            lo[r],
                            hi[r]
                        );
                    }
                    let (y_lo, y_hi) = trace.envelopes[k][0];
                    assert!(
                        y_lo <= traj.y[k] && traj.y[k] <= y_hi,
                        "{kind:?}, seed {seed}, k {k}"
                    );
                }
            }
        }
    }
}

#[test]
fn luenberger_estimates_of_a_sample_are_those_its_residual_is_computed_from() {
    let p = gravimeter();
    let hyps = hypotheses(&p, None).unwrap();
    let sim = Simulator::new(&p, hyps.clone());
    let d = design(&p, &bank(&p, BankKind::Luenberger), &hyps, 1.0).unwrap();
    let traj = sim.run(
        &p,
        &RunSettings {
            fault: None,
            disturbance_scale: 1.0,
            keep_states: true,
        },
        &mut Rng::new(5),
    );
    let trace = run_bank(&p, &d, &traj, true).trace.unwrap();
    // Entry 0 is the starting estimate (the centre of the initial box) and every residual is
    // y_k − H x̂_k with the estimate of the same entry.
    assert_eq!(trace.estimates[0][0].as_slice(), p.initial.centre().as_slice());
    for k in 0..traj.t.len() {
        for (i, hy) in hyps.iter().enumerate() {
            let hx = hy.lti.h_row().dot(&trace.estimates[k][i].transpose());
            let r = traj.y[k] - hx;
            assert!(
                (r - trace.residuals[k][i]).abs() <= 1e-12 * (1.0 + traj.y[k].abs()),
                "k {k}, hypothesis {i}"
            );
        }
    }
}

#[test]
fn large_permanent_fault_and_no_fault_are_told_apart() {
    let mut p = gravimeter();
    p.simulation.duration = 20.0;
    let hyps = hypotheses(&p, Some(1.0)).unwrap();
    let sim = Simulator::new(&p, hyps.clone());
    for kind in [BankKind::Luenberger, BankKind::Interval] {
        let d = design(&p, &bank(&p, kind), &hyps, 0.1).unwrap();
        let mut wrong = 0;
        let mut total = 0;
        for seed in 0..10 {
            let traj = sim.run(
                &p,
                &RunSettings {
                    fault: None,
                    disturbance_scale: 0.1,
                    keep_states: true,
                },
                &mut Rng::new(seed),
            );
            let (c, w, _) = run_bank(&p, &d, &traj, false).tally();
            total += c;
            wrong += w;
        }
        assert!(total > 1000);
        assert!(
            (wrong as f64) < 0.1 * total as f64,
            "{kind:?}: {wrong} wrong of {total} without fault"
        );
    }
}

#[test]
fn runs_are_reproducible() {
    let p = gravimeter();
    let hyps = hypotheses(&p, None).unwrap();
    let sim = Simulator::new(&p, hyps);
    let s = RunSettings {
        fault: Some(0),
        disturbance_scale: 1.0,
        keep_states: true,
    };
    let a = sim.run(&p, &s, &mut Rng::for_run(1, 2, 3));
    let b = sim.run(&p, &s, &mut Rng::for_run(1, 2, 3));
    assert_eq!(a.y, b.y);
    assert_eq!(a.truth, b.truth);
    let c = sim.run(&p, &s, &mut Rng::for_run(1, 2, 4));
    assert_ne!(a.y, c.y);
    assert!(a.truth.contains(&1) && a.truth.contains(&0), "the fault switches");
}

#[test]
fn a_large_permanent_fault_is_decided_as_the_fault() {
    let mut p = gravimeter();
    p.simulation.duration = 20.0;
    p.faults[0].switching = dyndiag_plant::Switching::Abrupt {
        at: dyndiag_plant::Timing::Fixed(0.0),
    };
    let hyps = hypotheses(&p, Some(1.0)).unwrap();
    let sim = Simulator::new(&p, hyps.clone());
    for kind in [BankKind::Luenberger, BankKind::Interval] {
        let d = design(&p, &bank(&p, kind), &hyps, 0.1).unwrap();
        let (mut total, mut fault_decided) = (0, 0);
        for seed in 0..10 {
            let s = RunSettings {
                fault: Some(0),
                disturbance_scale: 0.1,
                keep_states: true,
            };
            let traj = sim.run(&p, &s, &mut Rng::new(seed));
            assert!(
                traj.truth.iter().all(|&t| t == 1),
                "the fault is on from the start"
            );
            let run = run_bank(&p, &d, &traj, false);
            total += run.decisions.len();
            fault_decided += run.decisions.iter().filter(|r| r.decided == Some(1)).count();
        }
        assert!(
            fault_decided as f64 > 0.8 * total as f64,
            "{kind:?}: {fault_decided} of {total} decide the fault"
        );
    }
}

#[test]
fn undetermined_decisions_count_as_configured() {
    use dyndiag_functional::bank::DecisionRecord;
    use dyndiag_plant::Undetermined;
    let und = DecisionRecord {
        k: 0,
        decided: None,
        truth: 1,
    };
    assert_eq!(und.wrong(Undetermined::Error), Some(true));
    assert_eq!(und.wrong(Undetermined::Skip), None);
    let right = DecisionRecord {
        k: 0,
        decided: Some(1),
        truth: 1,
    };
    assert_eq!(right.wrong(Undetermined::Error), Some(false));
    let wrong = DecisionRecord {
        k: 0,
        decided: Some(0),
        truth: 1,
    };
    assert_eq!(wrong.wrong(Undetermined::Skip), Some(true));
}

#[test]
fn decision_instants_follow_guard_and_period() {
    let mut p = gravimeter();
    p.simulation.duration = 10.0;
    let hyps = hypotheses(&p, None).unwrap();
    let sim = Simulator::new(&p, hyps.clone());
    let b = bank(&p, BankKind::Luenberger);
    let d = design(&p, &b, &hyps, 1.0).unwrap();
    let traj = sim.run(
        &p,
        &RunSettings {
            fault: Some(0),
            disturbance_scale: 1.0,
            keep_states: true,
        },
        &mut Rng::new(1),
    );
    let run = run_bank(&p, &d, &traj, false);
    let h = p.simulation.sample_time;
    let first = run.decisions[0].k as f64 * h;
    assert!((first - b.decision.guard()).abs() < 1e-9);
    let gaps: Vec<usize> = run.decisions.windows(2).map(|w| w[1].k - w[0].k).collect();
    assert!(
        gaps.iter()
            .all(|&g| (g as f64 * h - b.decision.decide_every()).abs() < 1e-9)
    );
    // The truth of each decision is the hypothesis in force at its instant.
    assert!(run.decisions.iter().all(|r| r.truth == traj.truth[r.k]));
}

#[test]
fn the_threshold_rule_decides_only_a_unique_quiet_hypothesis() {
    use dyndiag_plant::{Decision, LuenbergerRule, Undetermined};
    let mut p = gravimeter();
    p.simulation.duration = 10.0;
    let hyps = hypotheses(&p, Some(1.0)).unwrap();
    let sim = Simulator::new(&p, hyps.clone());
    let traj = sim.run(
        &p,
        &RunSettings {
            fault: None,
            disturbance_scale: 0.1,
            keep_states: true,
        },
        &mut Rng::new(2),
    );
    let with_threshold = |threshold: f64| {
        let mut b = bank(&p, BankKind::Luenberger);
        if let Decision::Luenberger(d) = &mut b.decision {
            d.rule = LuenbergerRule::Threshold {
                threshold,
                undetermined: Undetermined::Skip,
            };
        }
        let d = design(&p, &b, &hyps, 0.1).unwrap();
        run_bank(&p, &d, &traj, false)
    };
    // Nothing is quiet under a vanishing threshold, everything under a huge one: always undetermined.
    for t in [1e-9, 1e9] {
        let run = with_threshold(t);
        assert!(run.decisions.iter().all(|r| r.decided.is_none()), "threshold {t}");
        assert_eq!(run.tally().0, 0, "undetermined decisions are skipped");
    }
    // A threshold between the two residual levels singles out the nominal hypothesis.
    let run = with_threshold(3.0);
    let nominal = run.decisions.iter().filter(|r| r.decided == Some(0)).count();
    let fault = run.decisions.iter().filter(|r| r.decided == Some(1)).count();
    assert!(
        nominal as f64 > 0.5 * run.decisions.len() as f64,
        "{nominal} of {}",
        run.decisions.len()
    );
    assert!(nominal > 5 * fault, "nominal {nominal}, fault {fault}");
}

#[test]
fn kalman_banks_decide_a_large_fault_and_stay_quiet_without_one() {
    let mut p = gravimeter();
    p.simulation.duration = 30.0;
    let hyps = hypotheses(&p, Some(1.0)).unwrap();
    let sim = Simulator::new(&p, hyps.clone());
    for name in ["kalman-tracks", "kalman-band"] {
        let b = p.banks.iter().find(|b| b.name == name).unwrap().clone();
        let d = design(&p, &b, &hyps, 0.1).unwrap();
        let (mut wrong, mut total, mut false_alarms, mut quiet_total) = (0, 0, 0, 0);
        for seed in 0..4 {
            let traj = sim.run(
                &p,
                &RunSettings {
                    fault: Some(0),
                    disturbance_scale: 0.1,
                    keep_states: false,
                },
                &mut Rng::for_run(11, 0, seed),
            );
            let (n, w, und) = run_bank(&p, &d, &traj, false).tally();
            assert_eq!(und, 0, "a Kalman bank always decides");
            total += n;
            wrong += w;
            let free = sim.run(
                &p,
                &RunSettings {
                    fault: None,
                    disturbance_scale: 0.1,
                    keep_states: false,
                },
                &mut Rng::for_run(12, 0, seed),
            );
            let run = run_bank(&p, &d, &free, false);
            quiet_total += run.decisions.len();
            false_alarms += run.decisions.iter().filter(|x| x.decided != Some(0)).count();
        }
        assert!((wrong as f64) < 0.1 * total as f64, "{name}: {wrong}/{total}");
        assert!(
            (false_alarms as f64) < 0.05 * quiet_total as f64,
            "{name}: {false_alarms}/{quiet_total}"
        );
    }
}

/// The Kalman banks are built from the plant file's heave spectrum. Here the sea is another one (the
/// variant file's periods and amplitudes: 9.5, 4.3, 17 s and 7.2, 12.5 s instead of 8, 5, 14 s and 6,
/// 11 s), the plant otherwise as designed, at the hardest cell (10 % fault, full disturbance).
/// `kalman-band` models only the 4–20 s band, so it must not depend on the periods: it stays close
/// to its matched rate and clearly better than the Luenberger bank. (`kalman-tracks`, which carries
/// the file's periods as states, is measured and printed: it loses its advantage when they are
/// wrong — docs/better-banks.md.) `DYNDIAG_MISSPEC_RUNS` sets the runs per case (default 3; the
/// documented figures use 30).
#[test]
fn a_band_model_keeps_its_advantage_under_a_mis_specified_spectrum() {
    let runs: u64 = std::env::var("DYNDIAG_MISSPEC_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3);
    let nominal = gravimeter();
    let variant = Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/auv/gravimeter-variant.toml"
    ))
    .unwrap();
    let mut sea = nominal.clone();
    sea.disturbances = variant.disturbances.clone();
    let hyps = hypotheses(&nominal, Some(0.1)).unwrap();
    let matched = Simulator::new(&nominal, hyps.clone());
    let mismatched = Simulator::new(&sea, hypotheses(&sea, Some(0.1)).unwrap());
    let rate = |sim: &Simulator, plant: &Plant, name: &str| {
        let b = nominal.banks.iter().find(|b| b.name == name).unwrap().clone();
        // Designed on the nominal file, whatever the sea.
        let d = design(&nominal, &b, &hyps, 1.0).unwrap();
        let (mut wrong, mut total) = (0, 0);
        for seed in 0..runs {
            let traj = sim.run(
                plant,
                &RunSettings {
                    fault: Some(0),
                    disturbance_scale: 1.0,
                    keep_states: false,
                },
                &mut Rng::for_run(21, 0, seed),
            );
            let (n, w, _) = run_bank(plant, &d, &traj, false).tally();
            total += n;
            wrong += w;
        }
        wrong as f64 / total as f64
    };
    let mut measured = Vec::new();
    for name in ["kalman-tracks", "kalman-band", "luenberger"] {
        let m = rate(&matched, &nominal, name);
        let x = rate(&mismatched, &sea, name);
        eprintln!("{name}: {runs} runs, wrong decisions: matched spectrum {m:.4}, mis-specified {x:.4}");
        measured.push((m, x));
    }
    let (band, lue) = (measured[1], measured[2]);
    assert!(band.1 < 0.8 * lue.1, "band {band:?}, luenberger {lue:?}");
    assert!(
        band.1 < 2.0 * band.0,
        "the band model does not depend on the periods: {band:?}"
    );
    assert!(measured[0].0 < 0.1, "kalman-tracks, matched: {:?}", measured[0]);
}

/// Pole optimisation by decisions: the reported values are those of the documented runs (an
/// independent re-computation from `POLE_SALT`'s stream), the search never ends worse than the
/// file's poles, and the poles it returns design a working bank.
#[test]
fn poles_optimised_for_decisions_are_measured_on_their_own_runs() {
    use dyndiag_functional::bank::{POLE_SALT, PoleObjective, optimise_bank_poles};
    use dyndiag_observers::{NelderMeadOptions, PoleSearchOptions};
    let mut p = gravimeter();
    p.simulation.duration = 20.0;
    let b = p.banks.iter().find(|b| b.name == "tang").unwrap().clone();
    let (fault_size, scale, runs, seed) = (0.5, 1.0, 2, 7);
    let objective = PoleObjective::Decisions {
        fault_size,
        disturbance_scale: scale,
        runs,
        seed,
    };
    let opts = PoleSearchOptions::default()
        .with_nelder_mead(NelderMeadOptions::default().with_max_evals(40))
        .with_perturbations(0)
        .with_restarts(0);
    let hyps = hypotheses(&p, None).unwrap();
    let r = optimise_bank_poles(&p, &b, &hyps, &objective, (-400.0, -0.1), &opts).unwrap();
    // Independent re-computation of the objective at given poles.
    let cell = hypotheses(&p, Some(fault_size)).unwrap();
    let sim = Simulator::new(&p, cell.clone());
    let measure = |poles: &[f64]| {
        let mut bank = b.clone();
        bank.poles = poles.to_vec();
        let d = design(&p, &bank, &cell, scale).unwrap();
        let (mut wrong, mut counted) = (0, 0);
        for run in 0..runs as u64 {
            let traj = sim.run(
                &p,
                &RunSettings {
                    fault: Some(0),
                    disturbance_scale: scale,
                    keep_states: false,
                },
                &mut Rng::for_run(seed ^ POLE_SALT, 0, run),
            );
            let (c, w, _) = run_bank(&p, &d, &traj, false).tally();
            counted += c;
            wrong += w;
        }
        wrong as f64 / counted as f64
    };
    assert_eq!(r.start_value, Some(measure(&b.poles)));
    assert_eq!(r.value, measure(&r.poles));
    assert!(r.value <= r.start_value.unwrap(), "{r:?}");
    assert!(r.evaluations > 1 && r.evaluations <= 41, "{r:?}");
    assert!(r.poles.iter().all(|x| *x < 0.0), "{r:?}");
    assert!(r.poles.windows(2).all(|w| w[0] > w[1]), "slowest first: {r:?}");
    // The width objective on the same bank: the reported width is the design's, and not wider
    // than the file's poles give.
    let w = optimise_bank_poles(&p, &b, &hyps, &PoleObjective::Width, (-400.0, -0.1), &opts).unwrap();
    assert!(w.width <= w.start_width && w.value == w.width, "{w:?}");
    // Banks without envelopes have nothing to optimise.
    let lue = p.banks.iter().find(|b| b.name == "luenberger").unwrap();
    assert!(matches!(
        optimise_bank_poles(&p, lue, &hyps, &PoleObjective::Width, (-400.0, -0.1), &opts),
        Err(dyndiag_functional::bank::OptimiseError::NotInterval { .. })
    ));
    // Bad ranges are errors, not silently repaired.
    for range in [(-0.1, -400.0), (f64::NAN, -1.0), (-10.0, 1.0)] {
        assert!(matches!(
            optimise_bank_poles(&p, &b, &hyps, &PoleObjective::Width, range, &opts),
            Err(dyndiag_functional::bank::OptimiseError::Search { .. })
        ));
    }
    // A range that holds the bank's poles is used as given; one that does not is widened.
    assert_eq!(w.range, (-400.0, -0.1));
    let narrow = optimise_bank_poles(&p, &b, &hyps, &PoleObjective::Width, (-100.0, -1.0), &opts).unwrap();
    assert_eq!(narrow.range, (-300.0, -1.0));
}
