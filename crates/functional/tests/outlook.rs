//! The outlook: structural distinguishability against an independent oracle (similar realisations
//! have equal transfer functions, perturbed ones do not, over generated systems), and its verdicts
//! against the decisions of simulated runs on the example.

use dyndiag_functional::bank::{design, run_bank};
use dyndiag_functional::outlook::{distinguishable, outlook};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, hypotheses};
use dyndiag_plant::Plant;
use nalgebra::{DMatrix, DVector, RowDVector};

/// A random stable (A, B, H) of order n: A with spectral radius < 1.
fn system(rng: &mut Rng, n: usize) -> (DMatrix<f64>, DVector<f64>, RowDVector<f64>) {
    let mut a = DMatrix::from_fn(n, n, |_, _| rng.uniform() - 0.5);
    let norm = a.norm().max(1e-3);
    a *= 0.9 / norm;
    let b = DVector::from_fn(n, |_, _| rng.uniform() + 0.1);
    let h = RowDVector::from_fn(n, |_, _| rng.uniform() + 0.1);
    (a, b, h)
}

#[test]
fn similar_realisations_are_indistinguishable_and_perturbed_ones_are_not() {
    let mut rng = Rng::new(7);
    let mut checked = 0;
    for trial in 0..200 {
        let n = 1 + trial % 6;
        let (a, b, h) = system(&mut rng, n);
        // a random well-conditioned change of coordinates
        let t = DMatrix::from_fn(n, n, |i, j| if i == j { 2.0 } else { 0.0 } + rng.uniform() - 0.5);
        let Some(ti) = t.clone().try_inverse() else {
            continue;
        };
        if t.norm() * ti.norm() > 1e3 {
            continue;
        }
        let (a2, b2, h2) = (&t * &a * &ti, &t * &b, &h * &ti);
        assert!(
            !distinguishable((&a, &b, &h), (&a2, &b2, &h2)),
            "trial {trial}: a similar realisation was called distinguishable"
        );
        // a perturbation of one entry of A by 1 % of its norm changes some Markov parameter,
        // unless the entry is invisible from (B, H); perturbing B's first entry changes H B or
        // a later parameter whenever H A^k e1 ≠ 0 for some k
        let mut b3 = b.clone();
        b3[0] += 0.05;
        let visible = (0..n)
            .any(|k| (&h * a.pow(k as u32) * DVector::from_fn(n, |i, _| f64::from(i == 0)))[0].abs() > 1e-6);
        assert_eq!(
            distinguishable((&a, &b, &h), (&a, &b3, &h)),
            visible,
            "trial {trial}: B perturbed"
        );
        // a system of another order with the same transfer function: (A, B, H) with an
        // unobservable state appended
        let mut a4 = DMatrix::zeros(n + 1, n + 1);
        a4.view_mut((0, 0), (n, n)).copy_from(&a);
        a4[(n, n)] = 0.3;
        a4[(n, 0)] = 0.2;
        let b4 = DVector::from_fn(n + 1, |i, _| if i < n { b[i] } else { 1.0 });
        let h4 = RowDVector::from_fn(n + 1, |_, j| if j < n { h[j] } else { 0.0 });
        assert!(
            !distinguishable((&a, &b, &h), (&a4, &b4, &h4)),
            "trial {trial}: an unobservable extension"
        );
        checked += 1;
    }
    assert!(checked > 150, "{checked}");
}

/// On the example, every cell the outlook calls `hidden` has many wrong decisions in simulated runs
/// and every `separable` cell few, for the Luenberger and interval banks (the runs here are a
/// stream of their own, not the outlook's).
#[test]
fn verdicts_agree_with_simulated_decisions() {
    let plant = Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/auv/gravimeter.toml"
    ))
    .unwrap();
    let (faults, levels) = ([0.1, 0.5, 1.0], [0.1, 0.5, 1.0]);
    let banks = outlook(&plant, &faults, &levels).unwrap();
    let mut seen = (0, 0);
    for b in banks
        .iter()
        .filter(|b| b.kind == "luenberger" || b.kind == "interval")
    {
        let bank = plant.banks.iter().find(|x| x.name == b.bank).unwrap();
        for c in &b.cells {
            let verdicts: Vec<&str> = c.pairs.iter().map(|p| p.verdict()).collect();
            let worst = if verdicts.contains(&"hidden") {
                "hidden"
            } else if verdicts.iter().all(|v| *v == "separable") {
                "separable"
            } else {
                continue;
            };
            let hyps = hypotheses(&plant, Some(c.fault_size)).unwrap();
            let d = design(&plant, bank, &hyps, c.disturbance).unwrap();
            let sim = Simulator::new(&plant, hyps.clone());
            let s = RunSettings {
                fault: Some(0),
                disturbance_scale: c.disturbance,
                keep_states: false,
            };
            let (mut counted, mut wrong) = (0, 0);
            for r in 0..8 {
                let traj = sim.run(&plant, &s, &mut Rng::for_run(99, 0, r));
                let (n, w, _) = run_bank(&plant, &d, &traj, false).tally();
                counted += n;
                wrong += w;
            }
            let share = wrong as f64 / counted as f64;
            match worst {
                "hidden" => {
                    seen.0 += 1;
                    assert!(
                        share > 0.3,
                        "{} at {}/{}: hidden but {share:.3} wrong",
                        b.bank,
                        c.fault_size,
                        c.disturbance
                    );
                }
                _ => {
                    seen.1 += 1;
                    assert!(
                        share < 0.3,
                        "{} at {}/{}: separable but {share:.3} wrong",
                        b.bank,
                        c.fault_size,
                        c.disturbance
                    );
                }
            }
        }
    }
    assert!(seen.0 >= 3 && seen.1 >= 3, "{seen:?}");
}

/// The deterministic parts are deterministic, and an empty grid gives nothing.
#[test]
fn outlook_is_reproducible() {
    let plant = Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/auv/gravimeter.toml"
    ))
    .unwrap();
    let a = outlook(&plant, &[0.5], &[0.5]).unwrap();
    let b = outlook(&plant, &[0.5], &[0.5]).unwrap();
    assert_eq!(a, b);
    assert!(
        outlook(&plant, &[], &[0.5])
            .unwrap()
            .iter()
            .all(|b| b.cells.is_empty())
    );
}
