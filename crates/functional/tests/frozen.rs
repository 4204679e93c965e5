//! A frozen sensor (`"sensor-freeze"`), simulated and diagnosed, on the DC motor (one output) and on
//! a generated family of plants of several inputs and outputs with a freeze on a random output:
//!
//! - the simulated run is the live run of the same seed but for the frozen output, which repeats
//!   the last live reading before each frozen stretch (an independent reconstruction);
//! - a bank decides the frozen hypothesis only when it is true (its held reading changes at every
//!   live sample, and any change rejects it);
//! - in runs whose only fault is the freeze, an interval bank's frozen hypothesis is consistent at
//!   every sample at which it is true (the held reading repeats, and its observer of the other
//!   outputs, restarted only when it is itself inconsistent, contains the state);
//! - with one output, a Luenberger bank decides the freeze at every instant whose window lies
//!   inside a frozen stretch (its residual is then exactly 0);
//! - Kalman and Tang banks, and a freeze on an output with feed-through, are refused by name.

mod family;

use dyndiag_functional::bank::{BankError, design, run_bank, run_bank_block};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{Hypothesis, RunSettings, Simulator, Trajectory, hypotheses};
use dyndiag_plant::{Decision, Plant};

fn motor() -> Plant {
    Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/dc-motor/motor.toml"
    ))
    .unwrap()
}

/// Six plants of the family, each with a freeze on one of its outputs (drawn) switching
/// periodically.
fn family_with_freeze() -> Vec<(Plant, usize)> {
    let mut g = family::Gen::new(77);
    (0..6)
        .map(|_| {
            let s = family::Shape::draw(&mut g);
            let c = g.int(0, s.q - 1);
            let mut text = family::plant_toml(&mut g, &s);
            text.push_str(&format!(
                "[[faults]]\nname = \"stuck\"\nadditive = {{ kind = \"sensor-freeze\", channel = \"{}\" }}\nswitching = {{ kind = \"periodic\", period = 2.0, duty = 0.5, offset = \"random\" }}\n",
                family::output_names(&s)[c]
            ));
            (Plant::from_toml("family.toml", &text).unwrap(), c)
        })
        .collect()
}

fn frozen_index(hyps: &[Hypothesis]) -> usize {
    hyps.iter().position(|h| h.frozen.is_some()).unwrap()
}

fn settings(fault: usize) -> RunSettings {
    RunSettings {
        fault: Some(fault),
        disturbance_scale: 1.0,
        keep_states: false,
    }
}

#[test]
fn a_frozen_run_is_the_live_run_with_the_last_reading_held() {
    let mut plants: Vec<(Plant, usize)> = vec![(motor(), 0)];
    plants.extend(family_with_freeze());
    let mut frozen_samples = 0;
    for (plant, c) in &plants {
        let hyps = hypotheses(plant, None).unwrap();
        let i = frozen_index(&hyps);
        // the same hypotheses with the freeze taken away (the frozen hypothesis is otherwise nominal)
        let mut live_hyps = hyps.clone();
        live_hyps[i].frozen = None;
        let (frozen, live) = (
            Simulator::new(plant, hyps.clone()),
            Simulator::new(plant, live_hyps),
        );
        let q = plant.q();
        for seed in 0..5 {
            let s = settings(i - 1);
            let a = frozen.run(plant, &s, &mut Rng::for_run(seed, 3, 0));
            let b = live.run(plant, &s, &mut Rng::for_run(seed, 3, 0));
            assert_eq!(a.truth, b.truth);
            assert_eq!(a.u, b.u);
            let mut held = None;
            for k in 0..a.t.len() {
                for o in 0..q {
                    let expect = if o == *c && a.truth[k] == i {
                        let last = if k == 0 { b.y[o] } else { a.y[(k - 1) * q + o] };
                        *held.get_or_insert(last)
                    } else {
                        b.y[k * q + o]
                    };
                    assert_eq!(
                        a.y[k * q + o].to_bits(),
                        expect.to_bits(),
                        "{}: seed {seed}, sample {k}, output {o}",
                        plant.name
                    );
                }
                if a.truth[k] == i {
                    frozen_samples += 1;
                } else {
                    held = None;
                }
            }
        }
    }
    assert!(frozen_samples > 10_000, "{frozen_samples} frozen samples");
}

/// A bank's runs: its name, whether it is an interval bank, the trajectories, its runs of them (with
/// traces) and the index of the frozen hypothesis.
struct BankRuns {
    bank: String,
    interval: bool,
    trajs: Vec<Trajectory>,
    runs: Vec<dyndiag_functional::bank::BankRun>,
    frozen: usize,
}

/// Every bank of the plant, over runs with the freeze and fault-free runs.
fn bank_runs(plant: &Plant) -> Vec<BankRuns> {
    let hyps = hypotheses(plant, None).unwrap();
    let i = frozen_index(&hyps);
    let sim = Simulator::new(plant, hyps.clone());
    let mut trajs: Vec<Trajectory> = (0..6)
        .map(|r| sim.run(plant, &settings(i - 1), &mut Rng::for_run(9, 1, r)))
        .collect();
    trajs.extend((0..3).map(|r| {
        sim.run(
            plant,
            &RunSettings {
                fault: None,
                disturbance_scale: 1.0,
                keep_states: false,
            },
            &mut Rng::for_run(9, 2, r),
        )
    }));
    plant
        .banks
        .iter()
        .map(|b| {
            let d = design(plant, b, &hyps, 1.0).unwrap();
            let runs: Vec<_> = trajs.iter().map(|t| run_bank(plant, &d, t, true)).collect();
            // no observer step fails on a simulated run (a frozen sensor's observer takes the
            // other outputs only)
            for r in &runs {
                let tr = r.trace.as_ref().unwrap();
                assert!(
                    tr.residuals.iter().flatten().all(|x| x.is_finite()),
                    "bank {}: a residual not finite",
                    b.name
                );
            }
            // blocks give the same decisions (in lanes with one output, one at a time with several)
            let block = run_bank_block(plant, &d, &trajs);
            for (x, y) in runs.iter().zip(&block) {
                assert_eq!(x.decisions, y.decisions, "bank {}", b.name);
            }
            BankRuns {
                bank: b.name.clone(),
                interval: matches!(b.decision, Decision::Interval(_)),
                trajs: trajs.clone(),
                runs,
                frozen: i,
            }
        })
        .collect()
}

#[test]
fn a_bank_decides_a_frozen_sensor_only_when_it_is_frozen() {
    let mut plants = vec![motor()];
    plants.extend(family_with_freeze().into_iter().map(|p| p.0));
    let (mut decided_frozen, mut checked_consistent) = (0, 0);
    for plant in &plants {
        for BankRuns {
            bank,
            interval,
            trajs,
            runs,
            frozen: i,
        } in bank_runs(plant)
        {
            for (t, run) in trajs.iter().zip(&runs) {
                for rec in &run.decisions {
                    if rec.decided == Some(i) {
                        decided_frozen += 1;
                        assert_eq!(
                            t.truth[rec.k], i,
                            "{}: bank {bank} decided the freeze at sample {}",
                            plant.name, rec.k
                        );
                    }
                }
                if interval {
                    let tr = run.trace.as_ref().unwrap();
                    for k in 0..t.t.len() {
                        if t.truth[k] == i {
                            checked_consistent += 1;
                            assert!(
                                tr.consistent[k][i],
                                "{}: bank {bank}, sample {k}: the true freeze rejected",
                                plant.name
                            );
                        }
                    }
                }
            }
        }
    }
    assert!(decided_frozen > 100, "{decided_frozen} decisions of a freeze");
    assert!(checked_consistent > 10_000, "{checked_consistent}");
}

#[test]
fn with_one_output_a_residual_bank_decides_every_freeze_that_fills_its_window() {
    let plant = motor();
    let BankRuns {
        bank,
        trajs,
        runs,
        frozen: i,
        ..
    } = bank_runs(&plant).into_iter().find(|b| !b.interval).unwrap();
    let Decision::Luenberger(dec) = &plant.banks.iter().find(|b| b.name == bank).unwrap().decision else {
        panic!("a luenberger bank");
    };
    let w = (dec.window / plant.simulation.sample_time).round() as usize;
    let mut instants = 0;
    for (t, run) in trajs.iter().zip(&runs) {
        for rec in &run.decisions {
            // the window and the sample before it frozen: no change of the reading inside it
            if rec.k > w && (rec.k - w..=rec.k).all(|j| t.truth[j] == i) {
                instants += 1;
                assert_eq!(rec.decided, Some(i), "sample {}", rec.k);
            }
        }
    }
    assert!(instants > 50, "{instants}");
}

#[test]
fn kinds_that_cannot_model_a_freeze_and_a_freeze_with_feed_through_are_refused_by_name() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/dc-motor/motor.toml"
    ))
    .unwrap();
    let with = |bank: &str| Plant::from_toml("motor.toml", &format!("{text}\n{bank}")).unwrap();
    for (kind, bank) in [
        (
            "kalman",
            "[[banks]]\nname = \"k\"\nkind = \"kalman\"\n[banks.decision]\nrule = \"posterior\"\nswitch_probability = 0.001\nguard = 1.0\ndecide_every = 0.1\n",
        ),
        (
            "tang-interval",
            "[[banks]]\nname = \"k\"\nkind = \"tang-interval\"\n[banks.decision]\nrule = \"unique-consistent\"\nundetermined = \"error\"\nreinit = \"on-inconsistency\"\nguard = 1.0\ndecide_every = 0.1\n",
        ),
    ] {
        let plant = with(bank);
        let hyps = hypotheses(&plant, None).unwrap();
        let b = plant.banks.iter().find(|b| b.name == "k").unwrap();
        match design(&plant, b, &hyps, 1.0) {
            Err(e @ BankError::Hypothesis { .. }) => {
                let m = e.to_string();
                assert!(
                    m.contains("\"k\"") && m.contains("tacho-stuck") && m.contains(kind),
                    "{m}"
                );
            }
            other => panic!("{kind}: {other:?}"),
        }
    }
    // a freeze on an output that the input feeds directly
    let fed = text.replace("[model]", "[model]\nD = [[0.5]]");
    let plant = Plant::from_toml("motor.toml", &fed).unwrap();
    let e = hypotheses(&plant, None).unwrap_err().to_string();
    assert!(
        e.contains("motor.toml:") && e.contains("tacho-stuck") && e.contains("feed"),
        "{e}"
    );
}

/// A sample the observers cannot take (not finite) rules every hypothesis out for the window that
/// holds it: the residual bank decides nothing there, and decides again once it has left the window.
#[test]
fn a_sample_the_observers_refuse_rules_every_hypothesis_out_for_its_window() {
    let plant = motor();
    let hyps = hypotheses(&plant, None).unwrap();
    let sim = Simulator::new(&plant, hyps.clone());
    let mut t = sim.run(
        &plant,
        &RunSettings {
            fault: None,
            disturbance_scale: 1.0,
            keep_states: false,
        },
        &mut Rng::new(5),
    );
    let bad = 600;
    t.y[bad] = f64::NAN;
    let bank = plant
        .banks
        .iter()
        .find(|b| matches!(b.decision, Decision::Luenberger(_)))
        .unwrap();
    let Decision::Luenberger(dec) = &bank.decision else {
        unreachable!()
    };
    let w = (dec.window / plant.simulation.sample_time).round() as usize;
    let d = design(&plant, bank, &hyps, 1.0).unwrap();
    let run = run_bank(&plant, &d, &t, false);
    let (mut inside, mut after) = (0, 0);
    for rec in &run.decisions {
        if (bad..bad + w).contains(&rec.k) {
            inside += 1;
            assert_eq!(rec.decided, None, "sample {}", rec.k);
        } else if rec.k >= bad + w {
            after += 1;
            assert!(rec.decided.is_some(), "sample {}", rec.k);
        }
    }
    assert!(inside >= 1 && after > 10, "{inside} {after}");
}

/// A finite reading whose squared residual overflows (1e200 in a log) rules every hypothesis out
/// as a refused sample does, instead of turning the windowed sums into NaN (∞ − ∞ once the sample
/// leaves the window), which read as an RMS of 0 and decided the first hypothesis; the lanes
/// decide the same.
#[test]
fn a_reading_whose_square_overflows_rules_the_hypotheses_out() {
    let plant = motor();
    let hyps = hypotheses(&plant, None).unwrap();
    let sim = Simulator::new(&plant, hyps.clone());
    let clean = RunSettings {
        fault: None,
        disturbance_scale: 1.0,
        keep_states: false,
    };
    let mut trajs: Vec<Trajectory> = (0..4)
        .map(|r| sim.run(&plant, &clean, &mut Rng::for_run(5, 0, r)))
        .collect();
    let bad = 300;
    trajs[1].y[bad] = 1e200;
    for bank in &plant.banks {
        let Decision::Luenberger(_) = &bank.decision else {
            continue;
        };
        let d = design(&plant, bank, &hyps, 1.0).unwrap();
        let runs: Vec<_> = trajs.iter().map(|t| run_bank(&plant, &d, t, false)).collect();
        // the observers take the reading: their residuals stay too large to square for the rest of
        // this short run, so nothing is decided from it on
        let after: Vec<_> = runs[1].decisions.iter().filter(|r| r.k >= bad).collect();
        assert!(after.len() > 10, "{}", after.len());
        assert!(after.iter().all(|r| r.decided.is_none()), "bank {}", bank.name);
        assert!(runs[0].decisions.iter().any(|r| r.decided.is_some()));
        let block = run_bank_block(&plant, &d, &trajs);
        for (x, y) in runs.iter().zip(&block) {
            assert_eq!(x.decisions, y.decisions, "bank {}", bank.name);
        }
    }
}
