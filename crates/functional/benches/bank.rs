//! Simulation steps per second of the gravimeter plant with its banks of observers (single thread),
//! against a NumPy/python-control script doing the same per-sample work for the Luenberger bank
//! (`bench/luenberger_bank.py`), measured in the same run.
//!
//! Then the cost of the disturbance knowledge on the paper-regime plant: each bank of
//! `examples/auv/gravimeter-paper.toml` alone, with the harmonics (time-varying bounds, feed-forward)
//! and without (amplitude-sum box, no feed-forward), as nanoseconds per sample beyond the simulation.
//!
//! Then milliseconds per run of the plant + Luenberger bank (2 000 runs of the gravimeter), the
//! plant + interval bank and the plant + Tang bank (1 000 runs each), one run at a time against
//! blocks of runs in lanes (`Simulator::run_block_into`, `run_bank_block`), same runs, one thread,
//! with their decisions checked equal.
//!
//! Run: `cargo bench -p dyndiag-functional --bench bank`.

use std::process::Command;
use std::time::Instant;

use dyndiag_functional::bank::{BankDesign, design, run_bank, run_bank_block};
use dyndiag_functional::batch::LANES;
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, hypotheses};
use dyndiag_plant::{BankKind, Plant};

fn main() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let plant = Plant::load(format!("{root}/examples/auv/gravimeter.toml")).expect("example");
    let hyps = hypotheses(&plant, None).expect("hypotheses");
    let sim = Simulator::new(&plant, hyps.clone());
    let banks: Vec<_> = plant
        .banks
        .iter()
        .map(|b| design(&plant, b, &hyps, 1.0).expect("design"))
        .collect();
    let luenberger = plant
        .banks
        .iter()
        .position(|b| b.kind() == BankKind::Luenberger)
        .expect("a Luenberger bank");
    let settings = RunSettings {
        fault: Some(0),
        disturbance_scale: 1.0,
        keep_states: false,
    };
    let runs = 40;
    let samples = plant.simulation.samples();
    let measure = |which: &[usize]| {
        let t = Instant::now();
        let mut wrong = 0;
        for r in 0..runs {
            let traj = sim.run(&plant, &settings, &mut Rng::for_run(1, 0, r));
            for &b in which {
                wrong += run_bank(&plant, &banks[b], &traj, false).tally().1;
            }
        }
        std::hint::black_box(wrong);
        (runs as usize * samples) as f64 / t.elapsed().as_secs_f64()
    };
    let only_sim = {
        let t = Instant::now();
        for r in 0..runs {
            std::hint::black_box(sim.run(&plant, &settings, &mut Rng::for_run(1, 0, r)));
        }
        (runs as usize * samples) as f64 / t.elapsed().as_secs_f64()
    };
    let lue = measure(&[luenberger]);
    let all: Vec<usize> = (0..banks.len()).collect();
    let both = measure(&all);
    let py = Command::new("python3")
        .args(["bench/luenberger_bank.py", "--runs", "3"])
        .current_dir(root)
        .output()
        .ok()
        .and_then(|o| {
            String::from_utf8_lossy(&o.stdout).lines().find_map(|l| {
                l.strip_prefix("steps_per_second ")
                    .and_then(|x| x.trim().parse::<f64>().ok())
            })
        });
    println!("| work per sample | steps/s (one thread) |");
    println!("|---|---:|");
    println!("| plant only (exact simulation) | {only_sim:.3e} |");
    println!("| plant + Luenberger bank (2 observers, RMS window, decisions) | {lue:.3e} |");
    println!("| plant + Luenberger and interval banks | {both:.3e} |");
    match py {
        Some(p) => {
            println!("| NumPy/python-control script, plant + Luenberger bank | {p:.3e} |");
            println!();
            println!("ratio dyndiag / python (Luenberger bank): ×{:.0}", lue / p);
        }
        None => println!("(python3 with numpy, scipy and control not available: no comparison)"),
    }
    knowledge_cost(root);
    lanes_against_single_runs(&plant, &sim, &banks[luenberger], &settings, (4, 500));
    for kind in [BankKind::Interval, BankKind::TangInterval] {
        let b = plant
            .banks
            .iter()
            .position(|b| b.kind() == kind)
            .expect("a bank of the kind");
        lanes_against_single_runs(&plant, &sim, &banks[b], &settings, (4, 250));
    }
}

/// CPU time of this thread so far (Linux: `/proc/thread-self/schedstat`), `None` elsewhere: on a
/// machine shared with other jobs it is steadier than the wall clock.
fn thread_cpu() -> Option<std::time::Duration> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = s.split_whitespace().next()?.parse().ok()?;
    Some(std::time::Duration::from_nanos(ns))
}

/// Wall and CPU seconds of `f`.
fn timed(f: impl FnOnce()) -> (f64, Option<f64>) {
    let (t, c) = (Instant::now(), thread_cpu());
    f();
    let wall = t.elapsed().as_secs_f64();
    (wall, c.zip(thread_cpu()).map(|(a, b)| (b - a).as_secs_f64()))
}

/// Milliseconds per run of the plant + `bank` (Luenberger, interval, Tang), one run at a time and in
/// blocks of `2 · LANES` runs (as a campaign's workers), in `rounds` alternating rounds of
/// `per_round` runs over the same runs; the wrong decisions are checked equal.
fn lanes_against_single_runs(
    plant: &Plant,
    sim: &Simulator,
    bank: &BankDesign,
    settings: &RunSettings,
    (rounds, per_round): (u64, u64),
) {
    let block = 2 * LANES as u64;
    let mut single = (0.0, 0.0, 0usize);
    let mut lanes = (0.0, 0.0, 0usize);
    let (mut trajs, mut rngs) = (Vec::new(), Vec::new());
    for round in 0..rounds {
        let runs = round * per_round..(round + 1) * per_round;
        let (wall, cpu) = timed(|| {
            for r in runs.clone() {
                let traj = sim.run(plant, settings, &mut Rng::for_run(1, 0, r));
                single.2 += run_bank(plant, bank, &traj, false).tally().1;
            }
        });
        single.0 += wall;
        single.1 += cpu.unwrap_or(wall);
        let (wall, cpu) = timed(|| {
            let mut r0 = runs.start;
            while r0 < runs.end {
                rngs.clear();
                rngs.extend((r0..(r0 + block).min(runs.end)).map(|r| Rng::for_run(1, 0, r)));
                sim.run_block_into(plant, settings, &mut rngs, &mut trajs);
                lanes.2 += run_bank_block(plant, bank, &trajs)
                    .iter()
                    .map(|b| b.tally().1)
                    .sum::<usize>();
                r0 += block;
            }
        });
        lanes.0 += wall;
        lanes.1 += cpu.unwrap_or(wall);
    }
    assert_eq!(single.2, lanes.2, "the same wrong decisions either way");
    let ms = |s: f64| s * 1e3 / (rounds * per_round) as f64;
    println!();
    println!(
        "plant + {} bank ({:?}), gravimeter, {} runs of {} samples, one thread (ms per run):",
        bank.bank.name,
        bank.bank.kind(),
        rounds * per_round,
        plant.simulation.samples()
    );
    println!();
    println!("| path | wall | CPU |");
    println!("|---|---:|---:|");
    println!(
        "| one run at a time (`Simulator::run`, `run_bank`) | {:.3} | {:.3} |",
        ms(single.0),
        ms(single.1)
    );
    println!(
        "| blocks of {block} runs in lanes of {LANES} (`run_block_into`, `run_bank_block`) | {:.3} | {:.3} |",
        ms(lanes.0),
        ms(lanes.1)
    );
    println!();
    println!(
        "lanes / one at a time: x{:.2} (wall), x{:.2} (CPU); wrong decisions: {} either way",
        single.0 / lanes.0,
        single.1 / lanes.1,
        single.2
    );
}

/// Nanoseconds per sample of each bank of the paper-regime plant beyond the simulation, in one run.
fn knowledge_cost(root: &str) {
    let plant = Plant::load(format!("{root}/examples/auv/gravimeter-paper.toml")).expect("example");
    let hyps = hypotheses(&plant, Some(0.1)).expect("hypotheses");
    let sim = Simulator::new(&plant, hyps.clone());
    let settings = RunSettings {
        fault: Some(0),
        disturbance_scale: 1.0,
        keep_states: false,
    };
    let runs = 20;
    let trajs: Vec<_> = (0..runs)
        .map(|r| sim.run(&plant, &settings, &mut Rng::for_run(1, 0, r)))
        .collect();
    let samples = (runs as usize * plant.simulation.samples()) as f64;
    println!();
    println!(
        "paper-regime plant ({} harmonics), ns per sample per bank (2 observers), one thread:",
        {
            plant
                .disturbances
                .iter()
                .map(|d| d.harmonics.len())
                .sum::<usize>()
        }
    );
    println!();
    println!("| bank | knowledge | ns/sample |");
    println!("|---|---|---:|");
    for b in &plant.banks {
        let d = design(&plant, b, &hyps, 1.0).expect("design");
        let t = Instant::now();
        let mut wrong = 0;
        for traj in &trajs {
            wrong += run_bank(&plant, &d, traj, false).tally().1;
        }
        std::hint::black_box(wrong);
        let ns = t.elapsed().as_secs_f64() * 1e9 / samples;
        let knowledge = match &b.decision {
            dyndiag_plant::Decision::Luenberger(l) => format!("{:?}", l.disturbance),
            dyndiag_plant::Decision::Interval(i) | dyndiag_plant::Decision::TangInterval(i) => {
                format!("{:?}", i.disturbance)
            }
            _ => String::new(),
        };
        println!("| {} | {knowledge} | {ns:.0} |", b.name);
    }
}
