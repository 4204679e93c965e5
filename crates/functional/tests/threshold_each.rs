//! The per-output Luenberger rule `threshold-each`: with one output it decides exactly as
//! `threshold`; with several, its decisions are those recomputed from the traced residuals by brute
//! force (every output's RMS over the window, each against its own noise bound), on the two-sensor
//! motor (with a frozen speed sensor added) and on a generated family of plants.

mod family;

use dyndiag_functional::bank::{design, run_bank};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, hypotheses};
use dyndiag_plant::{Decision, LuenbergerRule, Plant};

const THRESHOLD_EACH: &str = "[[banks]]\nname = \"each\"\nkind = \"luenberger\"\n[banks.decision]\nrule = \"threshold-each\"\nthreshold = 1.5\nundetermined = \"error\"\nwindow = 0.2\nguard = 1.0\ndecide_every = 0.1\n";

fn example(path: &str) -> String {
    std::fs::read_to_string(format!("{}/../../examples/{path}", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

fn runs(plant: &Plant, count: u64) -> Vec<dyndiag_functional::scenario::Trajectory> {
    let hyps = hypotheses(plant, None).unwrap();
    let sim = Simulator::new(plant, hyps);
    (0..count)
        .map(|r| {
            let fault = (r as usize) % (plant.faults.len() + 1);
            sim.run(
                plant,
                &RunSettings {
                    fault: fault.checked_sub(1),
                    disturbance_scale: 1.0,
                    keep_states: false,
                },
                &mut Rng::for_run(31, 0, r),
            )
        })
        .collect()
}

/// Also without noise (V = 0), where `threshold` compares the RMS with threshold·0.
#[test]
fn with_one_output_it_is_the_threshold_rule() {
    // without noise only an RMS of exactly 0 passes: the freeze's, in windows inside a freeze
    for (sigma, least) in [("0.005", 100), ("0.0", 20)] {
        with_one_output_it_is_the_threshold_rule_at(sigma, least);
    }
}

fn with_one_output_it_is_the_threshold_rule_at(sigma: &str, least: usize) {
    let text = example("dc-motor/motor.toml").replace("sigma = 0.005", &format!("sigma = {sigma}"))
        + "\n"
        + THRESHOLD_EACH;
    let plant = Plant::from_toml("motor.toml", &text).unwrap();
    let mut threshold = plant.banks.iter().find(|b| b.name == "each").unwrap().clone();
    let Decision::Luenberger(d) = &mut threshold.decision else {
        panic!()
    };
    d.rule = LuenbergerRule::Threshold {
        threshold: 1.5,
        undetermined: dyndiag_plant::Undetermined::Error,
    };
    let each = plant.banks.iter().find(|b| b.name == "each").unwrap();
    let hyps = hypotheses(&plant, None).unwrap();
    let (a, b) = (
        design(&plant, each, &hyps, 1.0).unwrap(),
        design(&plant, &threshold, &hyps, 1.0).unwrap(),
    );
    let mut decided = 0;
    for t in runs(&plant, 12) {
        let (x, y) = (run_bank(&plant, &a, &t, false), run_bank(&plant, &b, &t, false));
        assert_eq!(x.decisions, y.decisions);
        decided += x.decisions.iter().filter(|r| r.decided.is_some()).count();
    }
    assert!(decided > least, "sigma {sigma}: {decided}");
}

#[test]
fn with_several_outputs_it_decides_as_a_brute_force_recomputation() {
    let mut texts = vec![
        example("dc-motor/motor2.toml")
            + "\n[[faults]]\nname = \"speed-stuck\"\nadditive = { kind = \"sensor-freeze\", channel = \"speed\" }\nswitching = { kind = \"periodic\", period = 3.0, duty = 0.4, offset = \"random\" }\n"
            + THRESHOLD_EACH,
    ];
    let mut g = family::Gen::new(12);
    for _ in 0..5 {
        let s = family::Shape::draw(&mut g);
        texts.push(family::plant_toml(&mut g, &s) + THRESHOLD_EACH);
    }
    let (mut checked, mut decided, mut undetermined) = (0, 0, 0);
    for text in &texts {
        let mut plant = Plant::from_toml("p.toml", text).unwrap();
        // the Kalman bank of motor2 does not model the frozen sensor: only this bank here
        plant.banks.retain(|b| b.name == "each");
        let hyps = hypotheses(&plant, None).unwrap();
        let d = design(&plant, &plant.banks[0], &hyps, 1.0).unwrap();
        let Decision::Luenberger(dec) = &plant.banks[0].decision else {
            panic!()
        };
        let h = plant.simulation.sample_time;
        let w = (dec.window / h).round() as usize;
        let q = plant.q();
        let v: Vec<f64> = plant.noise.iter().map(|n| n.bound()).collect();
        for t in runs(&plant, 8) {
            let run = run_bank(&plant, &d, &t, true);
            let tr = run.trace.as_ref().unwrap();
            for rec in &run.decisions {
                let k = rec.k;
                let from = (k + 1).saturating_sub(w);
                let n = (k + 1 - from) as f64;
                let mut near = false;
                let quiet: Vec<usize> = (0..hyps.len())
                    .filter(|&i| {
                        (0..q).all(|c| {
                            let held = hyps[i].frozen == Some(c);
                            if held {
                                // the held reading must not have changed within the window
                                return (from..=k).all(|j| j == 0 || t.y_at(j)[c] == t.y_at(j - 1)[c]);
                            }
                            let s: f64 = (from..=k).map(|j| tr.residuals[j][i * q + c].powi(2)).sum();
                            let rms = (s / n).sqrt();
                            let bound = 1.5 * v[c];
                            near |= (rms - bound).abs() <= 1e-9 * bound;
                            rms <= bound
                        })
                    })
                    .collect();
                if near {
                    continue;
                }
                checked += 1;
                let want = if quiet.len() == 1 { Some(quiet[0]) } else { None };
                assert_eq!(
                    rec.decided, want,
                    "{}: sample {k}, quiet {quiet:?}, truth {}",
                    plant.name, t.truth[k]
                );
                match want {
                    Some(_) => decided += 1,
                    None => undetermined += 1,
                }
            }
        }
    }
    assert!(
        checked > 1000 && decided > 100 && undetermined > 10,
        "{checked} {decided} {undetermined}"
    );
}
