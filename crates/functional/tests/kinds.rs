//! Bank kinds behind their traits: the registry is the plant file's list of kinds; every kind, on
//! the examples and on a generated family of plants of several inputs and outputs, keeps the
//! contract the rest of the crate and the command line rely on (as many CSV fields as columns at
//! every sample, a decision in force at every sample of a trace, envelopes exactly when the kind
//! says so, a description naming every hypothesis, blocks equal to single runs); and a kind written
//! outside the crate, one module behind the two traits, designs and runs through the crate's own
//! functions.

mod family;

use std::io;
use std::sync::Arc;

use dyndiag_functional::bank::{
    BankDesign, BankRun, DecisionRecord, Trace, design, design_with, run_bank, run_bank_block,
};
use dyndiag_functional::kinds::{BankObservers, CsvField, DesignInput, KINDS, Kind, kind_of};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{Hypothesis, RunSettings, Simulator, Trajectory, hypotheses};
use dyndiag_plant::{BankKind, Plant, Undetermined};
use nalgebra::DVector;

fn example(path: &str) -> Plant {
    Plant::load(format!("{}/../../examples/{path}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

/// The examples (shortened to 6 s) and six members of the family of several inputs and outputs.
fn plants() -> Vec<Plant> {
    let mut out: Vec<Plant> = [
        "auv/gravimeter.toml",
        "auv/gravimeter-paper.toml",
        "dc-motor/motor.toml",
        "dc-motor/motor2.toml",
        "dc-motor/motor-discrete.toml",
    ]
    .iter()
    .map(|p| example(p))
    .collect();
    let mut g = family::Gen::new(41);
    for _ in 0..6 {
        let s = family::Shape::draw(&mut g);
        out.push(Plant::from_toml("family.toml", &family::plant_toml(&mut g, &s)).unwrap());
    }
    for p in &mut out {
        let h = p.simulation.sample_time;
        p.simulation.duration = p.simulation.duration.min(6.0).max(50.0 * h);
    }
    out
}

fn runs(plant: &Plant, hyps: &[Hypothesis], count: u64) -> Vec<Trajectory> {
    let sim = Simulator::new(plant, hyps.to_vec());
    (0..count)
        .map(|r| {
            sim.run(
                plant,
                &RunSettings {
                    fault: (!plant.faults.is_empty()).then_some((r as usize) % plant.faults.len()),
                    disturbance_scale: 1.0,
                    keep_states: false,
                },
                &mut Rng::for_run(17, 0, r),
            )
        })
        .collect()
}

#[test]
fn the_registry_is_the_plant_files_list_of_kinds() {
    let registered: Vec<&str> = KINDS.iter().map(|k| k.name()).collect();
    let read: Vec<&str> = BankKind::ALL.iter().map(|k| k.as_str()).collect();
    assert_eq!(registered, read);
    for k in KINDS {
        assert!(!k.summary().is_empty(), "{}", k.name());
    }
}

#[test]
fn every_kind_keeps_its_contract_on_examples_and_a_family() {
    let mut seen_kinds = std::collections::BTreeSet::new();
    let mut banks = 0;
    for plant in plants() {
        let hyps = hypotheses(&plant, None).unwrap();
        let trajs = runs(&plant, &hyps, 5);
        let outputs: Vec<&str> = plant.output_names.iter().map(String::as_str).collect();
        for bank in &plant.banks {
            let what = format!("{}: bank {}", plant.name, bank.name);
            let kind = kind_of(bank).unwrap_or_else(|| panic!("{what}: no registered kind"));
            assert_eq!(kind.name(), bank.kind().as_str(), "{what}");
            let d = match design(&plant, bank, &hyps, 1.0) {
                Ok(d) => d,
                // a kind that refuses several channels says why, naming the bank
                Err(e) if !plant.is_siso() => {
                    assert!(kind.refuse_channels(&plant, bank).is_some(), "{what}: {e}");
                    assert!(e.to_string().contains(&bank.name), "{what}: {e}");
                    continue;
                }
                Err(e) => panic!("{what}: {e}"),
            };
            banks += 1;
            seen_kinds.insert(kind.name());
            assert_eq!(d.observers.kind().name(), kind.name(), "{what}");
            // envelopes exactly when the kind says so, for every hypothesis
            for j in 0..hyps.len() {
                assert_eq!(
                    d.observers.steady_half_widths(j).is_some(),
                    kind.has_envelopes(),
                    "{what}, hypothesis {j}"
                );
                if let Some((each, widest)) = d.observers.steady_half_widths(j) {
                    assert_eq!(
                        each.len(),
                        if kind.name() == "tang-interval" {
                            1
                        } else {
                            plant.q()
                        }
                    );
                    assert!(each.iter().all(|&w| w <= widest), "{what}");
                }
                if let Some(g) = d.observers.point_gain(j) {
                    assert!(g.iter().all(|c| c.len() == plant.n()), "{what}");
                }
            }
            // a description naming every hypothesis
            let mut text = Vec::new();
            d.observers.describe(&plant, &d, &hyps, &mut text).unwrap();
            let text = String::from_utf8(text).unwrap();
            for hy in &hyps {
                assert!(
                    text.contains(&hy.name),
                    "{what}: {} not described:\n{text}",
                    hy.name
                );
            }
            // traces: a CSV field per column at every sample, a decision in force at every sample
            let single: Vec<BankRun> = trajs.iter().map(|t| run_bank(&plant, &d, t, true)).collect();
            for (t, run) in trajs.iter().zip(&single) {
                let tr = run.trace.as_ref().unwrap();
                let samples = t.t.len();
                assert_eq!(tr.decision.len(), samples, "{what}");
                let mut fields = Vec::new();
                for (i, hy) in hyps.iter().enumerate() {
                    let columns =
                        d.observers
                            .csv_columns(&format!("{}.{}", bank.name, hy.name), plant.n(), &outputs);
                    for k in (0..samples).step_by(37) {
                        fields.clear();
                        d.observers.csv_fields(tr, k, i, plant.q(), &mut fields);
                        assert_eq!(fields.len(), columns.len(), "{what}, hypothesis {i}, sample {k}");
                    }
                }
                // the decision in force is the last decision record's
                for rec in &run.decisions {
                    assert_eq!(tr.decision[rec.k], rec.decided, "{what}, sample {}", rec.k);
                }
            }
            // a block gives every run's decisions as the runs one at a time
            let block = run_bank_block(&plant, &d, &trajs);
            for (i, (b, s)) in block.iter().zip(&single).enumerate() {
                assert_eq!(b.decisions, s.decisions, "{what}, run {i}");
                assert_eq!(b.tally(), s.tally(), "{what}, run {i}");
            }
        }
    }
    assert!(banks >= 20, "{banks} banks");
    let every: std::collections::BTreeSet<&str> = KINDS.iter().map(|k| k.name()).collect();
    assert_eq!(seen_kinds, every, "every registered kind was exercised");
}

/// A kind of one's own: open-loop models (no correction), decided on the smallest mean squared
/// output error since the start. One module: its `Kind`, its `BankObservers`, nothing else.
mod open_loop {
    use super::*;

    pub struct OpenLoop;

    impl Kind for OpenLoop {
        fn name(&self) -> &'static str {
            "open-loop"
        }
        fn summary(&self) -> &'static str {
            "every hypothesis's model run open loop, decided on the smallest mean squared output error"
        }
        fn design(
            &self,
            input: &DesignInput<'_>,
        ) -> Result<Arc<dyn BankObservers>, dyndiag_functional::bank::BankError> {
            Ok(Arc::new(Models {
                models: input
                    .models
                    .iter()
                    .zip(input.hyps)
                    .map(|(m, h)| (m.a.clone(), m.b.clone(), h.lti.h.clone()))
                    .collect(),
            }))
        }
    }

    #[derive(Debug)]
    pub struct Models {
        pub models: Vec<(
            nalgebra::DMatrix<f64>,
            nalgebra::DMatrix<f64>,
            nalgebra::DMatrix<f64>,
        )>,
    }

    impl BankObservers for Models {
        fn kind(&self) -> &'static dyn Kind {
            &OpenLoop
        }
        fn run(&self, plant: &Plant, design: &BankDesign, traj: &Trajectory, trace: bool) -> BankRun {
            let every = ((design.bank.decision.decide_every() / plant.simulation.sample_time).round()
                as usize)
                .max(1);
            let mut x: Vec<DVector<f64>> = self.models.iter().map(|_| plant.initial.centre()).collect();
            let mut sse = vec![0.0; self.models.len()];
            let mut tr = trace.then(Trace::default);
            let mut decisions = Vec::new();
            let mut current = None;
            for k in 0..traj.t.len() {
                let u = DVector::from_column_slice(traj.u_at(k));
                let y = DVector::from_column_slice(traj.y_at(k));
                let mut res = Vec::new();
                for (i, (a, b, c)) in self.models.iter().enumerate() {
                    let r = &y - c * &x[i];
                    sse[i] += r.norm_squared();
                    res.extend(r.iter().copied());
                    x[i] = a * &x[i] + b * &u;
                }
                if k % every == 0 {
                    current = (0..sse.len()).min_by(|&i, &j| sse[i].total_cmp(&sse[j]));
                    decisions.push(DecisionRecord {
                        k,
                        decided: current,
                        truth: traj.truth[k],
                    });
                }
                if let Some(t) = tr.as_mut() {
                    t.residuals.push(res);
                    t.decision.push(current);
                }
            }
            BankRun {
                decisions,
                undetermined: Undetermined::Error,
                trace: tr,
            }
        }
        fn describe(
            &self,
            _: &Plant,
            _: &BankDesign,
            hyps: &[Hypothesis],
            out: &mut dyn io::Write,
        ) -> io::Result<()> {
            for h in hyps {
                writeln!(out, "  {} open loop", h.name)?;
            }
            Ok(())
        }
        fn csv_columns(&self, prefix: &str, _n: usize, outputs: &[&str]) -> Vec<String> {
            dyndiag_functional::kinds::per_output(&format!("{prefix}.error"), outputs)
        }
        fn csv_fields(&self, trace: &Trace, k: usize, i: usize, q: usize, out: &mut Vec<CsvField>) {
            out.extend(
                trace.residuals[k][i * q..(i + 1) * q]
                    .iter()
                    .map(|&r| CsvField::Number(r)),
            );
        }
    }
}

#[test]
fn a_kind_of_ones_own_designs_and_runs_through_the_crates_functions() {
    // the motor without its frozen tachometer, which this kind does not model
    let text = include_str!("../../../examples/dc-motor/motor.toml");
    let text = &text[..text.find("\n[[faults]]\nname = \"tacho-stuck\"").unwrap()];
    let plant = Plant::from_toml("motor.toml", text).unwrap();
    let hyps = hypotheses(&plant, None).unwrap();
    let bank = &plant.banks[0];
    let d = design_with(&open_loop::OpenLoop, &plant, bank, &hyps, 1.0).unwrap();
    assert_eq!(d.observers.kind().name(), "open-loop");
    assert!(d.observers.downcast_ref::<open_loop::Models>().is_some());
    let trajs = runs(&plant, &hyps, 4);
    // the crate's runs, blocks (one at a time: the kind has no block of its own) and decisions
    let block = run_bank_block(&plant, &d, &trajs);
    for (t, b) in trajs.iter().zip(&block) {
        let s = run_bank(&plant, &d, t, true);
        assert_eq!(s.decisions, b.decisions);
        assert!(!s.decisions.is_empty());
        // without noise or disturbance the true hypothesis's open-loop model would be exact;
        // here the decisions are at least all valid hypotheses
        assert!(
            s.decisions
                .iter()
                .all(|r| r.decided.is_some_and(|i| i < hyps.len()))
        );
        let tr = s.trace.unwrap();
        let mut f = Vec::new();
        d.observers.csv_fields(&tr, 3, 1, plant.q(), &mut f);
        assert_eq!(f.len(), d.observers.csv_columns("b.h", plant.n(), &["y"]).len());
    }
    // the feed-through and additive offsets are the crate's, as for a registered kind
    assert_eq!(d.offsets.len(), hyps.len());
}
