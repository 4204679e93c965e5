//! The input kinds in simulated runs: a sine recorded in a CSV file at the sample instants replays
//! the sine run bit for bit (trajectory and decisions, one run at a time and in lanes), and a PRBS, a
//! ramp and a sum drive the plant as their values say.

use dyndiag_functional::bank::{design, run_bank, run_bank_block};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, hypotheses};
use dyndiag_plant::Plant;

const EXAMPLE: &str = include_str!("../../../examples/auv/gravimeter.toml");
const SINE: &str = "kind = \"sine\"\namplitude = 0.5     # V\nfrequency = 0.1     # Hz";

fn settings() -> RunSettings {
    RunSettings {
        fault: Some(0),
        disturbance_scale: 1.0,
        keep_states: false,
    }
}

/// Runs 0..runs of seed 3 of `plant`: one at a time, then in one block.
fn runs(plant: &Plant, runs: u64) -> (Vec<dyndiag_functional::scenario::Trajectory>, Simulator) {
    let sim = Simulator::new(plant, hypotheses(plant, None).unwrap());
    let single = (0..runs)
        .map(|r| sim.run(plant, &settings(), &mut Rng::for_run(3, 0, r)))
        .collect();
    (single, sim)
}

#[test]
fn a_recorded_sine_replays_the_sine_run() {
    let sine = Plant::from_toml("sine.toml", EXAMPLE).unwrap();
    let h = sine.simulation.sample_time;
    let dir = std::env::temp_dir().join(format!("dyndiag-replay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rows: String = (0..sine.simulation.samples())
        .map(|k| {
            let t = k as f64 * h;
            format!("{t:?},{:?}\n", sine.inputs[0].value(t))
        })
        .collect();
    std::fs::write(dir.join("u.csv"), format!("t,u\n{rows}")).unwrap();
    let text = EXAMPLE.replacen(SINE, "kind = \"csv\"\nfile = \"u.csv\"\ncolumn = \"u\"", 1);
    assert_ne!(text, EXAMPLE);
    std::fs::write(dir.join("p.toml"), &text).unwrap();
    let recorded = Plant::load(dir.join("p.toml")).unwrap_or_else(|d| panic!("{d}"));
    let _ = std::fs::remove_dir_all(&dir);

    let (a, _) = runs(&sine, 3);
    let (b, sim) = runs(&recorded, 3);
    for (r, (a, b)) in a.iter().zip(&b).enumerate() {
        assert_eq!(a.u, b.u, "run {r}: input");
        assert!(
            a.y.iter().zip(&b.y).all(|(p, q)| p.to_bits() == q.to_bits()),
            "run {r}: output"
        );
        assert_eq!(a.truth, b.truth, "run {r}: truth");
    }
    // in lanes too, and the banks decide the same
    let mut rngs: Vec<Rng> = (0..3).map(|r| Rng::for_run(3, 0, r)).collect();
    let mut lanes = Vec::new();
    sim.run_block_into(&recorded, &settings(), &mut rngs, &mut lanes);
    let hyps = hypotheses(&sine, None).unwrap();
    // the paper's two banks (Luenberger, interval)
    for bank in sine.banks.iter().take(2) {
        let ds = design(&sine, bank, &hyps, 1.0).unwrap();
        let dr = design(&recorded, bank, &hyps, 1.0).unwrap();
        let block = run_bank_block(&recorded, &dr, &lanes);
        for r in 0..3 {
            assert!(
                lanes[r]
                    .y
                    .iter()
                    .zip(&a[r].y)
                    .all(|(p, q)| p.to_bits() == q.to_bits())
            );
            let want = run_bank(&sine, &ds, &a[r], false);
            let got = run_bank(&recorded, &dr, &b[r], false);
            assert_eq!(want.decisions, got.decisions, "bank {}, run {r}", bank.name);
            assert_eq!(
                want.decisions, block[r].decisions,
                "bank {} in lanes, run {r}",
                bank.name
            );
        }
    }
}

#[test]
fn prbs_ramp_and_sum_drive_the_plant() {
    let bodies = [
        "kind = \"prbs\"\namplitude = 0.5\nbit_time = 0.5\norder = 6",
        "kind = \"ramp\"\nslope = 0.01\nstart = 5",
        "kind = \"sum\"\n\n[[input.terms]]\nkind = \"sine\"\namplitude = 0.3\nfrequency = 0.1\n\n\
         [[input.terms]]\nkind = \"prbs\"\namplitude = 0.2\nbit_time = 1.0",
    ];
    for body in bodies {
        let p = Plant::from_toml("p.toml", &EXAMPLE.replacen(SINE, body, 1)).unwrap();
        let (t, sim) = runs(&p, 2);
        for (r, traj) in t.iter().enumerate() {
            for (k, (&t, &u)) in traj.t.iter().zip(&traj.u).enumerate() {
                assert_eq!(
                    u.to_bits(),
                    p.inputs[0].value(t).to_bits(),
                    "{body}: run {r} sample {k}"
                );
            }
        }
        // the input moves the output: the same runs with a constant input differ
        let c = Plant::from_toml(
            "c.toml",
            &EXAMPLE.replacen(SINE, "kind = \"constant\"\nvalue = 0", 1),
        )
        .unwrap();
        let (tc, _) = runs(&c, 1);
        assert!(
            tc[0].y.iter().zip(&t[0].y).any(|(a, b)| (a - b).abs() > 1e-4),
            "{body}"
        );
        let mut rngs: Vec<Rng> = (0..2).map(|r| Rng::for_run(3, 0, r)).collect();
        let mut lanes = Vec::new();
        sim.run_block_into(&p, &settings(), &mut rngs, &mut lanes);
        for r in 0..2 {
            assert_eq!(lanes[r].u, t[r].u, "{body}: lanes input");
            assert!(
                lanes[r]
                    .y
                    .iter()
                    .zip(&t[r].y)
                    .all(|(a, b)| a.to_bits() == b.to_bits())
            );
        }
    }
}

/// A run written as a log (shortest decimal form, as `simulate --csv`) and read back gives the same
/// samples and, for every bank of the file, the same decisions — over plants, seeds, fault sizes and
/// disturbance levels.
#[test]
fn a_logged_run_replays_to_the_same_decisions() {
    use dyndiag_functional::replay::{LogColumns, read_log};
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/auv/");
    for (file, duration) in [("gravimeter.toml", 60.0), ("gravimeter-paper.toml", 20.0)] {
        let mut plant = Plant::load(format!("{root}{file}")).unwrap();
        plant.simulation.duration = duration;
        for (seed, size, scale) in [(1u64, None, 1.0), (2, Some(0.5), 0.5), (3, Some(1.0), 0.1)] {
            let hyps = hypotheses(&plant, size).unwrap();
            let sim = Simulator::new(&plant, hyps.clone());
            let s = RunSettings {
                fault: Some(0),
                disturbance_scale: scale,
                keep_states: false,
            };
            let traj = sim.run(&plant, &s, &mut Rng::for_run(seed, 0, 0));
            let mut text = String::from("t,u,y,truth\n");
            for k in 0..traj.t.len() {
                text.push_str(&format!(
                    "{},{},{},{}\n",
                    traj.t[k], traj.u[k], traj.y[k], hyps[traj.truth[k]].name
                ));
            }
            let log = read_log(&plant, &hyps, &text, LogColumns::default(), scale).unwrap();
            assert!(log.truth_known);
            assert_eq!(log.traj.y, traj.y, "{file} seed {seed}");
            assert_eq!(log.traj.truth, traj.truth);
            assert_eq!(log.traj.d_bound, traj.d_bound);
            for bank in &plant.banks {
                let d = design(&plant, bank, &hyps, scale).unwrap();
                let want = run_bank(&plant, &d, &traj, false);
                let got = run_bank(&plant, &d, &log.traj, false);
                assert_eq!(
                    want.decisions, got.decisions,
                    "{file} seed {seed}: bank {}",
                    bank.name
                );
            }
        }
    }
}

mod log_text {
    use dyndiag_functional::replay::{LogColumns, read_log};
    use dyndiag_functional::scenario::hypotheses;
    use dyndiag_plant::Plant;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]
        /// Arbitrary text, and text over a log's alphabet, is read or refused; never a panic, and
        /// what is read lies on the sample grid.
        #[test]
        fn log_reader_never_panics(body in "[0-9tuy.,e\"\n -]{0,120}|\\PC{0,80}") {
            let plant = Plant::from_toml("p.toml", super::EXAMPLE).unwrap();
            let hyps = hypotheses(&plant, None).unwrap();
            for text in [format!("t,u,y\n{body}"), body.clone()] {
                if let Ok(log) = read_log(&plant, &hyps, &text, LogColumns::default(), 1.0) {
                    prop_assert!(log.traj.t.len() >= 2);
                    for (k, t) in log.traj.t.iter().enumerate() {
                        prop_assert!((t - k as f64 * 0.01).abs() <= 1e-8);
                    }
                }
            }
        }
    }
}
