//! Campaigns evaluate their runs in blocks (simulated side by side, Luenberger banks in lanes): the
//! results are those of one run at a time, whatever the block size and the number of threads.

use dyndiag_campaign::{CampaignOptions, RUN_BLOCK, Results, evaluate, evaluate_in_blocks, fault_stream};
use dyndiag_functional::bank::{design, run_bank};
use dyndiag_functional::batch::LANES;
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, hypotheses};
use dyndiag_plant::Plant;

/// The gravimeter with a Luenberger bank of each rule (one feeding the harmonics forward), the
/// interval bank and a tuned Kalman bank (so that tuning runs are evaluated too).
fn gravimeter() -> Plant {
    let mut p = Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/auv/gravimeter.toml"
    ))
    .unwrap();
    p.simulation.duration = 6.0;
    p.banks
        .retain(|b| ["luenberger", "interval", "mmae"].contains(&b.name.as_str()));
    let mut threshold = p.banks[0].clone();
    threshold.name = "luenberger-threshold".into();
    if let dyndiag_plant::Decision::Luenberger(d) = &mut threshold.decision {
        d.rule = dyndiag_plant::LuenbergerRule::Threshold {
            threshold: 2.0,
            undetermined: dyndiag_plant::Undetermined::Skip,
        };
        d.disturbance = dyndiag_plant::PointDisturbance::FeedForward;
    }
    p.banks.push(threshold);
    p
}

fn options(threads: usize) -> CampaignOptions {
    CampaignOptions {
        // Not a multiple of the lanes nor of the block.
        runs: 2 * LANES + 3,
        seed: 9,
        threads,
        faults: vec![0.1, 1.0],
        disturbances: vec![0.5],
        fault_free_runs: LANES + 1,
        tuning_runs: 3,
    }
}

/// The results as `results.json` holds them, without the timing (the one part that depends on the
/// machine and the threads).
fn json(mut r: Results) -> String {
    r.timing.seconds = 0.0;
    r.timing.runs_per_second = 0.0;
    r.timing.threads = 0;
    serde_json::to_string_pretty(&r).unwrap()
}

#[test]
fn results_do_not_depend_on_the_block_size_or_the_threads() {
    let p = gravimeter();
    let reference = json(evaluate_in_blocks(&p, &options(1), 1, &|_, _| {}).unwrap());
    for (block, threads) in [(3, 1), (LANES, 2), (RUN_BLOCK, 1), (RUN_BLOCK, 2), (1000, 2)] {
        let r = evaluate_in_blocks(&p, &options(threads), block, &|_, _| {}).unwrap();
        assert_eq!(json(r), reference, "block {block}, {threads} threads");
    }
    // The default entry point: 1 and 2 threads.
    assert_eq!(json(evaluate(&p, &options(2), &|_, _| {}).unwrap()), reference);
}

#[test]
fn a_cell_counts_what_runs_one_at_a_time_count() {
    // The Luenberger banks' counts in the first cell, from runs simulated and evaluated one at a
    // time (the scalar path), are the campaign's.
    let p = gravimeter();
    let opts = options(2);
    let r = evaluate(&p, &opts, &|_, _| {}).unwrap();
    let hyps = hypotheses(&p, Some(opts.faults[0])).unwrap();
    let sim = Simulator::new(&p, hyps.clone());
    let settings = RunSettings {
        fault: Some(0),
        disturbance_scale: opts.disturbances[0],
        keep_states: false,
    };
    for bank in p.banks.iter().filter(|b| b.name.starts_with("luenberger")) {
        let d = design(&p, bank, &hyps, opts.disturbances[0]).unwrap();
        let (mut instants, mut counts) = (0, (0, 0, 0));
        for run in 0..opts.runs as u64 {
            let traj = sim.run(
                &p,
                &settings,
                &mut Rng::for_run(fault_stream(opts.seed, 0), 0, run),
            );
            let run = run_bank(&p, &d, &traj, false);
            let (counted, wrong, undetermined) = run.tally();
            instants += run.decisions.len();
            counts.0 += counted as u64;
            counts.1 += wrong as u64;
            counts.2 += undetermined as u64;
        }
        let cell = r.cell(&bank.name, opts.faults[0], opts.disturbances[0]).unwrap();
        assert!(instants > 0);
        assert_eq!(
            (cell.decisions, cell.errors, cell.undetermined),
            counts,
            "{}",
            bank.name
        );
    }
}
