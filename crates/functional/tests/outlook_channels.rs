//! The outlook of plants of several inputs and outputs: the Markov test on matrices against an
//! independent oracle (similar realisations, perturbed ones, the one-channel test), its structural
//! verdicts and its signatures on a generated family of plants of 2–3 outputs (the signature is the
//! banks' own residual on a run without noise or disturbance), and its verdicts against the
//! decisions of simulated runs of the two-sensor motor.

mod family;

use dyndiag_functional::bank::{design, run_bank};
use dyndiag_functional::kinds::interval::IntervalObservers;
use dyndiag_functional::kinds::luenberger::LuenbergerObservers;
use dyndiag_functional::outlook::{PairOutlook, distinguishable, distinguishable_channels, outlook};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, hypotheses};
use dyndiag_plant::Plant;
use nalgebra::{DMatrix, DVector, RowDVector};

fn motor2() -> Plant {
    Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/dc-motor/motor2.toml"
    ))
    .unwrap()
}

/// A random stable (A, B, H) of order n with p inputs and q outputs.
fn system(rng: &mut Rng, n: usize, p: usize, q: usize) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>) {
    let mut a = DMatrix::from_fn(n, n, |_, _| rng.uniform() - 0.5);
    let norm = a.norm().max(1e-3);
    a *= 0.9 / norm;
    let b = DMatrix::from_fn(n, p, |_, _| rng.uniform() + 0.1);
    let h = DMatrix::from_fn(q, n, |_, _| rng.uniform() + 0.1);
    (a, b, h)
}

#[test]
fn the_markov_test_on_matrices_agrees_with_similarity_perturbation_and_the_one_channel_test() {
    let mut rng = Rng::new(11);
    let mut checked = 0;
    for trial in 0..300 {
        let n = 1 + trial % 5;
        let (p, q) = (1 + trial % 3, 1 + (trial / 3) % 3);
        let (a, b, h) = system(&mut rng, n, p, q);
        let t = DMatrix::from_fn(n, n, |i, j| if i == j { 2.0 } else { 0.0 } + rng.uniform() - 0.5);
        let Some(ti) = t.clone().try_inverse() else {
            continue;
        };
        if t.norm() * ti.norm() > 1e3 {
            continue;
        }
        // a change of coordinates keeps every Markov parameter
        let (a2, b2, h2) = (&t * &a * &ti, &t * &b, &h * &ti);
        assert!(
            !distinguishable_channels((&a, &b, &h), (&a2, &b2, &h2)),
            "trial {trial}: a similar realisation"
        );
        // an unobservable state appended keeps them too
        let mut a4 = DMatrix::zeros(n + 1, n + 1);
        a4.view_mut((0, 0), (n, n)).copy_from(&a);
        a4[(n, n)] = 0.3;
        a4[(n, 0)] = 0.2;
        let b4 = DMatrix::from_fn(n + 1, p, |i, j| if i < n { b[(i, j)] } else { 1.0 });
        let h4 = DMatrix::from_fn(q, n + 1, |c, j| if j < n { h[(c, j)] } else { 0.0 });
        assert!(
            !distinguishable_channels((&a, &b, &h), (&a4, &b4, &h4)),
            "trial {trial}: an unobservable extension"
        );
        // one entry of B changed: visible exactly when some output sees its state through A
        let (r, j) = (trial % n, trial % p);
        let mut b3 = b.clone();
        b3[(r, j)] += 0.05;
        let e = DVector::from_fn(n, |i, _| f64::from(i == r));
        let visible = (0..n).any(|k| (&h * a.pow(k as u32) * &e).iter().any(|v| v.abs() > 1e-6));
        assert_eq!(
            distinguishable_channels((&a, &b, &h), (&a, &b3, &h)),
            visible,
            "trial {trial}: B[{r}][{j}] changed"
        );
        // an output's row changed shows in that output (all entries positive: H A^k B ≠ 0)
        let mut h5 = h.clone();
        h5[(q - 1, 0)] += 0.05;
        assert!(
            distinguishable_channels((&a, &b, &h), (&a, &b, &h5)),
            "trial {trial}: H changed"
        );
        // one input and one output: the one-channel test
        let (b1, h1) = (b.column(0).into_owned(), h.row(0).into_owned());
        let mut b6 = b1.clone();
        b6[0] += 0.05;
        let (m1, m6) = (
            DMatrix::from_column_slice(n, 1, b1.as_slice()),
            DMatrix::from_column_slice(n, 1, b6.as_slice()),
        );
        let hm = DMatrix::from_row_slice(1, n, h1.iter().copied().collect::<Vec<_>>().as_slice());
        let h1: RowDVector<f64> = h1;
        assert_eq!(
            distinguishable_channels((&a, &m1, &hm), (&a, &m6, &hm)),
            distinguishable((&a, &b1, &h1), (&a, &b6, &h1)),
            "trial {trial}: one channel"
        );
        checked += 1;
    }
    assert!(checked > 200, "{checked}");
}

fn pair(cell: &[PairOutlook], truth: usize, other: usize) -> &PairOutlook {
    cell.iter()
        .find(|p| p.truth == truth && p.other == other)
        .unwrap()
}

#[test]
fn the_two_sensor_motor_is_assessed_and_its_verdicts_agree_with_its_runs() {
    let plant = motor2();
    let v: Vec<f64> = plant.noise.iter().map(|n| n.bound()).collect();
    let banks = outlook(&plant, &[0.1, 0.5, 1.0], &[0.1, 1.0]).unwrap();
    // the Kalman bank is listed, not assessed
    assert_eq!(banks.len(), 3);
    let banks: Vec<_> = banks.into_iter().filter(|b| b.kind != "kalman").collect();
    assert_eq!(banks.len(), 2);
    // what the decisions measure for (nominal true, j): Luenberger, the share of decision
    // instants at which j's windowed residual stands above nominal's; interval, the share of
    // samples at which j's envelope rejects the measurement
    let (mut separable, mut hidden) = (Vec::new(), Vec::new());
    for b in &banks {
        let bank = plant.banks.iter().find(|x| x.name == b.bank).unwrap();
        assert_eq!(b.cells.len(), 6);
        for c in &b.cells {
            assert!(c.error.is_none(), "{:?}", c.error);
            // every ordered pair of the four hypotheses, each distinguishable (R through the
            // input, the biases through their channels)
            assert_eq!(c.pairs.len(), 12);
            assert!(c.pairs.iter().all(|p| p.distinguishable));
            let luenberger = b.kind == "luenberger";
            assert!(
                c.pairs
                    .iter()
                    .all(|p| p.snr.is_some() == luenberger && p.separation.is_some() != luenberger)
            );
            let hyps = hypotheses(&plant, Some(c.fault_size)).unwrap();
            let d = design(&plant, bank, &hyps, c.disturbance).unwrap();
            let sim = Simulator::new(&plant, hyps.clone());
            let s = RunSettings {
                fault: None,
                disturbance_scale: c.disturbance,
                keep_states: false,
            };
            let (guard, w) = (100, 20);
            let mut share = vec![0.0; hyps.len()];
            for r in 0..4 {
                let traj = sim.run(&plant, &s, &mut Rng::for_run(99, 1, r));
                let tr = run_bank(&plant, &d, &traj, true).trace.unwrap();
                let n = traj.t.len();
                let sq = |k: usize, i: usize| {
                    (0..2)
                        .map(|c| (tr.residuals[k][i * 2 + c] / v[c]).powi(2))
                        .sum::<f64>()
                };
                for (j, s) in share.iter_mut().enumerate().skip(1) {
                    *s += if luenberger {
                        let at: Vec<usize> = (guard..n).step_by(10).collect();
                        let above = at
                            .iter()
                            .filter(|&&k| {
                                let window = k + 1 - w..=k;
                                window.clone().map(|m| sq(m, j)).sum::<f64>()
                                    > window.map(|m| sq(m, 0)).sum::<f64>()
                            })
                            .count();
                        above as f64 / at.len() as f64
                    } else {
                        (guard..n).filter(|&k| !tr.consistent[k][j]).count() as f64 / (n - guard) as f64
                    } / 4.0;
                }
            }
            for (j, &s) in share.iter().enumerate().skip(1) {
                match pair(&c.pairs, 0, j).verdict() {
                    "separable" => separable.push((b.kind, s)),
                    "hidden" => hidden.push((b.kind, s)),
                    _ => {}
                }
            }
        }
    }
    for kind in ["luenberger", "interval"] {
        let low = separable
            .iter()
            .filter(|x| x.0 == kind)
            .map(|x| x.1)
            .fold(f64::INFINITY, f64::min);
        let high = hidden
            .iter()
            .filter(|x| x.0 == kind)
            .map(|x| x.1)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            low.is_finite() && high.is_finite(),
            "{kind}: {separable:?} {hidden:?}"
        );
        // every separable pair stands out more often than any hidden one
        assert!(low > high, "{kind}: separable from {low}, hidden up to {high}");
    }
    // hidden interval pairs: the signature never leaves the envelope, and the runs rarely do (under
    // a tenth of the samples: the transients and the noise's extremes do now and then)
    assert!(
        hidden.iter().filter(|x| x.0 == "interval").all(|x| x.1 < 0.1),
        "{hidden:?}"
    );
}

#[test]
fn on_a_generated_family_the_verdicts_follow_the_structure() {
    let mut g = family::Gen::new(5);
    for trial in 0..24 {
        let mut s = family::Shape::draw(&mut g);
        s.dead = trial % 3 == 0;
        if s.dead {
            s.p = 2;
        }
        let text = family::plant_toml(&mut g, &s);
        let plant = Plant::from_toml("family.toml", &text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        let hyps = hypotheses(&plant, None).unwrap();
        let names: Vec<&str> = hyps.iter().map(|h| h.name.as_str()).collect();
        assert_eq!(names, ["nominal", "a-up", "e-up", "bias", "offset"]);
        let banks = outlook(&plant, &[1.0], &[0.5]).unwrap();
        for b in &banks {
            let c = &b.cells[0];
            assert!(c.error.is_none(), "trial {trial} {s:?}: {:?}", c.error);
            let d = |i, j| pair(&c.pairs, i, j).distinguishable;
            for (i, j) in [(0, 1), (1, 0)] {
                assert!(d(i, j), "trial {trial} {s:?}: a changed in A");
            }
            for (i, j) in [(0, 2), (2, 0)] {
                assert!(!d(i, j), "trial {trial} {s:?}: e only in E");
            }
            assert!(d(0, 3) && d(3, 0), "trial {trial} {s:?}: a sensor bias");
            assert_eq!(d(0, 4), !s.dead, "trial {trial} {s:?}: an actuator bias");
            // a sensor bias and an actuator bias are told apart whenever the latter shows
            assert!(d(3, 4), "trial {trial} {s:?}");
            if b.kind == "interval" {
                let bank = plant.banks.iter().find(|x| x.name == b.bank).unwrap();
                let hyps = hypotheses(&plant, Some(1.0)).unwrap();
                let design = design(&plant, bank, &hyps, 0.5).unwrap();
                let Some(IntervalObservers { observers: obs, .. }) =
                    design.observers.downcast_ref::<IntervalObservers>()
                else {
                    panic!("an interval bank");
                };
                for p in &c.pairs {
                    let ss = obs[p.other].steady_state();
                    assert_eq!(ss.outputs.len(), s.q);
                    assert_eq!(p.half_width, Some(0.5 * ss.y));
                    let s = p.separation.unwrap();
                    assert!((0.0..=1.0).contains(&s));
                }
            }
        }
    }
}

#[test]
fn on_clean_runs_of_the_family_the_signature_is_the_banks_residual() {
    let mut g = family::Gen::new(9);
    for trial in 0..12 {
        let mut s = family::Shape::draw(&mut g);
        s.clean = true;
        let text = family::plant_toml(&mut g, &s);
        let plant = Plant::from_toml("family.toml", &text).unwrap_or_else(|e| panic!("{e}\n{text}"));
        let banks = outlook(&plant, &[1.0], &[0.0]).unwrap();
        let hyps = hypotheses(&plant, Some(1.0)).unwrap();
        let sim = Simulator::new(&plant, hyps.clone());
        let q = s.q;
        let guard = 100;
        for b in &banks {
            let bank = plant.banks.iter().find(|x| x.name == b.bank).unwrap();
            let d = design(&plant, bank, &hyps, 0.0).unwrap();
            for f in 0..plant.faults.len() {
                // the fault in force from the first sample: the data are hypothesis f + 1's alone
                let traj = sim.run(
                    &plant,
                    &RunSettings {
                        fault: Some(f),
                        disturbance_scale: 0.0,
                        keep_states: false,
                    },
                    &mut Rng::new(trial),
                );
                assert!(traj.truth.iter().all(|&t| t == f + 1));
                let tr = run_bank(&plant, &d, &traj, true).trace.unwrap();
                let n = traj.t.len();
                for j in (0..hyps.len()).filter(|&j| j != f + 1) {
                    // the residual of every output of j's point filter: y − H x̂ (Luenberger), y
                    // minus the envelope's middle (interval: its centre is a point filter; the
                    // trace's envelope is in the measurement's terms, j's sensor offset included)
                    let luenberger = d.observers.downcast_ref::<LuenbergerObservers>().is_some();
                    let r = |k: usize, c: usize| match luenberger {
                        true => tr.residuals[k][j * q + c],
                        false => {
                            let (lo, hi) = tr.envelopes[k][j * q + c];
                            traj.y_at(k)[c] - 0.5 * (lo + hi)
                        }
                    };
                    let peak = (guard..n)
                        .flat_map(|k| (0..q).map(move |c| (k, c)))
                        .map(|(k, c)| r(k, c).abs())
                        .fold(0.0, f64::max);
                    let p = pair(&b.cells[0].pairs, f + 1, j);
                    assert!(
                        (p.peak - peak).abs() <= 1e-6 * peak.max(1e-3),
                        "trial {trial} {s:?}, bank {}, {} true vs {}: outlook {} bank {peak}",
                        b.bank,
                        hyps[f + 1].name,
                        hyps[j].name,
                        p.peak
                    );
                    if let Some(IntervalObservers { observers: obs, .. }) =
                        d.observers.downcast_ref::<IntervalObservers>()
                    {
                        let hw: Vec<f64> = obs[j].steady_state().outputs.iter().map(|w| 0.5 * w).collect();
                        let outside = (guard..n)
                            .filter(|&k| (0..q).any(|c| r(k, c).abs() > hw[c] + 1e-9))
                            .count() as f64
                            / (n - guard) as f64;
                        let sep = p.separation.unwrap();
                        // equal but for samples within rounding of the envelope's edge
                        assert!(
                            (sep - outside).abs() <= 0.01,
                            "trial {trial}: {} true vs {}: {sep} vs {outside}",
                            hyps[f + 1].name,
                            hyps[j].name
                        );
                    }
                }
            }
        }
    }
}
