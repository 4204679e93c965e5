//! Runs in lanes against the one-at-a-time path: the same trajectories bit for bit, the same
//! decisions and tallies, for blocks of any size, on the gravimeter and on generated plants of other
//! state dimensions (fixed-size kernels and the runtime-dimension fallback alike).

use dyndiag_functional::bank::{BankDesign, BankRun, design, run_bank, run_bank_block};
use dyndiag_functional::batch::{LANES, MAX_FIXED_DIM};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, Trajectory, hypotheses};
use dyndiag_plant::{Bank, Decision, IntervalDisturbance, Plant, Reinit};

fn gravimeter(duration: f64) -> Plant {
    let mut p = Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/auv/gravimeter.toml"
    ))
    .unwrap();
    p.simulation.duration = duration;
    p
}

/// A stable chain of `n` states (`ẋ_i = −a_i x_i + x_{i+1}`, input into the last, output the first:
/// observable), two disturbance channels (one harmonic with a known phase, one with a random phase
/// and an amplitude interval), a periodic fault on `a0`, and Luenberger banks with each rule and
/// with the harmonics fed forward.
fn chain(n: usize, clip: bool) -> Plant {
    Plant::from_toml(&format!("chain{n}.toml"), &chain_text(n, clip)).unwrap()
}

/// The text of [`chain`]'s plant.
fn chain_text(n: usize, clip: bool) -> String {
    let names: Vec<String> = (0..n).map(|i| format!("\"s{i}\"")).collect();
    let params: String = (0..n)
        .map(|i| format!("a{i} = {}\n", 1.0 + 0.7 * i as f64))
        .collect();
    let f: Vec<String> = (0..n)
        .map(|i| {
            let row: Vec<String> = (0..n)
                .map(|j| {
                    if j == i {
                        format!("\"-a{i}\"")
                    } else if j == i + 1 {
                        "\"1\"".into()
                    } else {
                        "\"0\"".into()
                    }
                })
                .collect();
            format!("[{}]", row.join(", "))
        })
        .collect();
    let g: Vec<String> = (0..n)
        .map(|i| if i + 1 == n { "2".into() } else { "0".into() })
        .collect();
    let h: Vec<String> = (0..n)
        .map(|i| if i == 0 { "1".into() } else { "0".into() })
        .collect();
    let e: Vec<String> = (0..n)
        .map(|i| format!("[{}, {}]", u8::from(i == 0), u8::from(i + 1 == n)))
        .collect();
    let lo: Vec<String> = (0..n).map(|_| "-0.01".into()).collect();
    let hi: Vec<String> = (0..n).map(|_| "0.02".into()).collect();
    let poles: Vec<String> = (0..n).map(|i| format!("{}", -4.0 - 3.0 * i as f64)).collect();
    format!(
        r#"
name = "chain {n}"
states = [{names}]
[parameters]
{params}
[model]
F = [{f}]
G = [{g}]
H = [{h}]
E = [{e}]
[input]
kind = "square"
amplitude = 0.3
frequency = 0.2
[[disturbances]]
name = "d1"
harmonics = [ {{ amplitude = 0.01, period = 3.0, phase = 0.4 }}, {{ amplitude = 0.004, period = 1.3 }} ]
[[disturbances]]
name = "d2"
harmonics = [ {{ amplitude = [0.002, 0.006], period = 5.0 }} ]
[noise]
sigma = 2e-4
bandwidth = 8.0
k = 3.0
clip = {clip}
[initial]
lo = [{lo}]
hi = [{hi}]
[[faults]]
name = "a0"
deviations = {{ a0 = "+40%" }}
switching = {{ kind = "periodic", period = 3.0, duty = 0.5, offset = "random" }}
[simulation]
sample_time = 0.01
duration = 12.5
[observers]
poles = [{poles}]
[[banks]]
name = "smallest"
kind = "luenberger"
decision = {{ rule = "smallest-residual", window = 0.5, guard = 1.0, decide_every = 0.1 }}
[[banks]]
name = "threshold"
kind = "luenberger"
decision = {{ rule = "threshold", threshold = 1.5, undetermined = "skip", window = 0.3, guard = 0.5, decide_every = 0.05 }}
[[banks]]
name = "feed-forward"
kind = "luenberger"
decision = {{ rule = "smallest-residual", window = 0.5, guard = 1.0, decide_every = 0.1, disturbance = "feed-forward" }}
"#,
        names = names.join(", "),
        f = f.join(", "),
        g = g.join(", "),
        h = h.join(", "),
        e = e.join(", "),
        lo = lo.join(", "),
        hi = hi.join(", "),
        poles = poles.join(", "),
    )
}

/// The same length and bits, or the first sample that differs.
fn assert_same_bits(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    if let Some(k) = (0..a.len()).find(|&k| a[k].to_bits() != b[k].to_bits()) {
        panic!("{what}: first difference at sample {k}: {:e} vs {:e}", a[k], b[k]);
    }
}

/// Bit for bit, field by field.
fn assert_same_trajectory(a: &Trajectory, b: &Trajectory, what: &str) {
    assert_same_bits(&a.t, &b.t, &format!("{what}: t"));
    assert_same_bits(&a.u, &b.u, &format!("{what}: u"));
    assert_same_bits(&a.y, &b.y, &format!("{what}: y"));
    assert!(a.truth == b.truth, "{what}: truth");
    assert_eq!(a.noise_outside, b.noise_outside, "{what}: noise outside");
    assert_same_bits(&a.d_bound, &b.d_bound, &format!("{what}: d_bound"));
    assert_eq!(a.diverged, b.diverged, "{what}: divergence");
    assert!(a.x.is_empty() && b.x.is_empty());
}

fn assert_same_run(a: &BankRun, b: &BankRun, what: &str) {
    assert_eq!(a.decisions.len(), b.decisions.len(), "{what}: decisions");
    if let Some(i) = (0..a.decisions.len()).find(|&i| a.decisions[i] != b.decisions[i]) {
        panic!(
            "{what}: decision {i}: {:?} vs {:?}",
            a.decisions[i], b.decisions[i]
        );
    }
    assert_eq!(a.undetermined, b.undetermined, "{what}: undetermined");
    assert_eq!(a.tally(), b.tally(), "{what}: tally");
}

/// The state of a source, as the draws it gives next.
fn next_draws(r: &Rng) -> (f64, u64) {
    let mut r = r.clone();
    (r.normal(), r.next_u64())
}

/// `runs` runs of `plant` simulated and run through every bank one at a time, then in blocks of
/// each size of `blocks`: the same trajectories, decisions, tallies and sources' states.
fn check(plant: &Plant, size: f64, settings: &RunSettings, runs: u64, blocks: &[usize]) {
    let hyps = hypotheses(plant, Some(size)).unwrap();
    let sim = Simulator::new(plant, hyps.clone());
    let designs: Vec<BankDesign> = plant
        .banks
        .iter()
        .map(|b| design(plant, b, &hyps, settings.disturbance_scale).unwrap())
        .collect();
    let mut scalar_rngs: Vec<Rng> = (0..runs).map(|r| Rng::for_run(7, 3, r)).collect();
    let scalar: Vec<Trajectory> = scalar_rngs
        .iter_mut()
        .map(|r| sim.run(plant, settings, r))
        .collect();
    let scalar_runs: Vec<Vec<BankRun>> = designs
        .iter()
        .map(|d| scalar.iter().map(|t| run_bank(plant, d, t, false)).collect())
        .collect();
    for &block in blocks {
        let mut rngs: Vec<Rng> = (0..runs).map(|r| Rng::for_run(7, 3, r)).collect();
        let mut trajs = Vec::new();
        for chunk in rngs.chunks_mut(block) {
            trajs.extend(sim.run_block(plant, settings, chunk));
        }
        assert_eq!(trajs.len(), scalar.len());
        for (r, (a, b)) in trajs.iter().zip(&scalar).enumerate() {
            let what = format!("{}, block {block}, run {r}", plant.name);
            assert_same_trajectory(a, b, &what);
            assert_eq!(
                next_draws(&rngs[r]),
                next_draws(&scalar_rngs[r]),
                "{what}: source"
            );
        }
        for (d, expected) in designs.iter().zip(&scalar_runs) {
            let mut got = Vec::new();
            for chunk in trajs.chunks(block) {
                got.extend(run_bank_block(plant, d, chunk));
            }
            assert_eq!(got.len(), expected.len());
            for (r, (a, b)) in got.iter().zip(expected).enumerate() {
                assert_same_run(
                    a,
                    b,
                    &format!("{}, bank {}, block {block}, run {r}", plant.name, d.bank.name),
                );
            }
        }
    }
}

#[test]
fn gravimeter_blocks_are_bit_identical_to_single_runs() {
    // 11 runs: not a multiple of the lanes; blocks of 1, 3, a full block and all at once. Every bank
    // of the example (the Kalman banks go one trajectory at a time).
    let p = gravimeter(6.0);
    let fault = RunSettings {
        fault: Some(0),
        disturbance_scale: 1.0,
        keep_states: false,
    };
    check(&p, 0.5, &fault, 11, &[1, 3, LANES, 11]);
    // The Luenberger bank alone on more runs and full-length runs, fault-free too.
    let mut p = gravimeter(60.0);
    p.banks.retain(|b| b.name == "luenberger");
    check(
        &p,
        0.1,
        &fault,
        2 * LANES as u64 + 3,
        &[1, 3, LANES, 2 * LANES + 3],
    );
    let free = RunSettings {
        fault: None,
        disturbance_scale: 0.1,
        ..fault
    };
    check(&p, 1.0, &free, 5, &[2, LANES]);
}

#[test]
fn other_state_dimensions_are_bit_identical_to_single_runs() {
    let settings = RunSettings {
        fault: Some(0),
        disturbance_scale: 0.5,
        keep_states: false,
    };
    // Fixed-size kernels (n ≤ MAX_FIXED_DIM) and the runtime dimension beyond.
    for n in [1, 2, 3, 5, MAX_FIXED_DIM + 1] {
        check(&chain(n, n % 2 == 0), 0.4, &settings, 13, &[1, 3, LANES, 13]);
    }
}

/// A one-state plant growing like e^{50 t} (e^{55 t} once the fault switches on at a random instant)
/// from a random start: it leaves the finite range at a different sample in every run.
fn unstable() -> Plant {
    let text = r#"
name = "unstable"
states = ["x"]
[parameters]
a = 50.0
[model]
F = [["a"]]
G = [1]
H = [1]
[input]
kind = "constant"
value = 1.0
[noise]
sigma = 1e-3
bandwidth = 10.0
k = 3.0
[initial]
lo = [0.0]
hi = [1.0]
[[faults]]
name = "a"
deviations = { a = "+10%" }
switching = { kind = "abrupt", at = "random" }
[simulation]
sample_time = 0.01
duration = 10.0
[observers]
poles = [-60.0]
[[banks]]
name = "luenberger"
kind = "luenberger"
decision = { rule = "smallest-residual", window = 0.5, guard = 1.0, decide_every = 0.1 }
"#;
    Plant::from_toml("unstable.toml", text).unwrap()
}

#[test]
fn diverging_runs_stop_where_single_runs_stop() {
    let p = unstable();
    let settings = RunSettings {
        fault: Some(0),
        disturbance_scale: 1.0,
        keep_states: false,
    };
    let hyps = hypotheses(&p, Some(0.1)).unwrap();
    let sim = Simulator::new(&p, hyps);
    let mut rngs: Vec<Rng> = (0..LANES as u64 + 2).map(|r| Rng::for_run(1, 0, r)).collect();
    let singles: Vec<(Trajectory, Rng)> = rngs
        .iter()
        .map(|r| {
            let mut r = r.clone();
            (sim.run(&p, &settings, &mut r), r)
        })
        .collect();
    // The runs diverge, at different samples.
    let at: Vec<usize> = singles
        .iter()
        .map(|(t, _)| t.diverged.as_ref().expect("diverges").sample)
        .collect();
    assert!(at.iter().any(|&k| k != at[0]), "{at:?}");
    let block = sim.run_block(&p, &settings, &mut rngs);
    for (r, (b, (s, sr))) in block.iter().zip(&singles).enumerate() {
        assert_same_trajectory(b, s, &format!("run {r}"));
        assert_eq!(next_draws(&rngs[r]), next_draws(sr), "run {r}: source");
    }
    // Banks over trajectories of different lengths go one at a time: the same results.
    let d = design(&p, &p.banks[0], sim.hypotheses(), 1.0).unwrap();
    for (a, (t, _)) in run_bank_block(&p, &d, &block).iter().zip(&singles) {
        assert_same_run(a, &run_bank(&p, &d, t, false), "diverged");
    }
}

#[test]
fn no_runs_states_kept_and_reused_buffers() {
    let p = gravimeter(3.0);
    let hyps = hypotheses(&p, Some(0.5)).unwrap();
    let sim = Simulator::new(&p, hyps);
    let mut settings = RunSettings {
        fault: Some(0),
        disturbance_scale: 1.0,
        keep_states: false,
    };
    assert!(sim.run_block(&p, &settings, &mut []).is_empty());
    // Buffers of a longer block, reused for a shorter one: overwritten, then truncated.
    let mut out = Vec::new();
    let mut rngs: Vec<Rng> = (0..6).map(|r| Rng::for_run(2, 0, r)).collect();
    sim.run_block_into(&p, &settings, &mut rngs, &mut out);
    let mut rngs: Vec<Rng> = (10..13).map(|r| Rng::for_run(2, 0, r)).collect();
    sim.run_block_into(&p, &settings, &mut rngs, &mut out);
    assert_eq!(out.len(), 3);
    for (i, t) in out.iter().enumerate() {
        let single = sim.run(&p, &settings, &mut Rng::for_run(2, 0, 10 + i as u64));
        assert_same_trajectory(t, &single, &format!("reused {i}"));
    }
    // Runs that keep their states are simulated one at a time: the states are there.
    settings.keep_states = true;
    let mut rngs = vec![Rng::for_run(2, 0, 0)];
    let kept = sim.run_block(&p, &settings, &mut rngs);
    let single = sim.run(&p, &settings, &mut Rng::for_run(2, 0, 0));
    assert_eq!(kept[0].x.len(), kept[0].t.len());
    assert_eq!(kept[0].x, single.x);
    assert_eq!(kept[0].y, single.y);
}

/// Variations of the interval and Tang interval banks of `plant`: each reinit policy, with a guard of
/// its own or none, with the harmonics' time-varying bounds (and known part) or the amplitude-sum box.
fn interval_variants(plant: &Plant) -> Vec<Bank> {
    let mut out = Vec::new();
    for b in plant
        .banks
        .iter()
        .filter(|b| matches!(b.decision, Decision::Interval(_) | Decision::TangInterval(_)))
    {
        for (v, (reinit, guard, disturbance)) in [
            (Reinit::OnInconsistency, None, IntervalDisturbance::AmplitudeSum),
            (Reinit::OnInconsistency, Some(0.3), IntervalDisturbance::Harmonics),
            (
                Reinit::FromConsistent,
                Some(0.0),
                IntervalDisturbance::AmplitudeSum,
            ),
            (Reinit::FromConsistent, Some(0.2), IntervalDisturbance::Harmonics),
            (Reinit::Never, None, IntervalDisturbance::Harmonics),
        ]
        .into_iter()
        .enumerate()
        {
            let mut b = b.clone();
            b.name = format!("{}-{v}", b.name);
            let (Decision::Interval(d) | Decision::TangInterval(d)) = &mut b.decision else {
                unreachable!()
            };
            d.reinit = reinit;
            if let Some(g) = guard {
                d.reinit_guard = g;
            }
            d.disturbance = disturbance;
            out.push(b);
        }
    }
    out
}

/// `interval` and `tang` banks for the chain plant's text, and a second fault (three hypotheses).
const CHAIN_INTERVAL_BANKS: &str = r#"
[[faults]]
name = "a1"
deviations = { a1 = "-30%" }
switching = { kind = "periodic", period = 2.0, duty = 0.5, offset = "random" }
[[banks]]
name = "interval"
kind = "interval"
decision = { rule = "unique-consistent", undetermined = "skip", reinit = "on-inconsistency", guard = 0.5, decide_every = 0.05 }
[[banks]]
name = "tang"
kind = "tang-interval"
decision = { rule = "unique-consistent", undetermined = "error", reinit = "on-inconsistency", guard = 0.5, decide_every = 0.1 }
"#;

#[test]
fn interval_banks_are_bit_identical_to_single_runs() {
    // The gravimeter's interval, Tang and separating Tang banks, varied; fault on and off.
    let mut p = gravimeter(8.0);
    p.banks = interval_variants(&p);
    let fault = RunSettings {
        fault: Some(0),
        disturbance_scale: 1.0,
        keep_states: false,
    };
    check(&p, 0.5, &fault, 7, &[1, 2, 3, LANES, 5, 6, 7]);
    let free = RunSettings {
        fault: None,
        disturbance_scale: 0.3,
        ..fault
    };
    check(&p, 0.1, &free, 5, &[LANES, 5]);
    // Other state dimensions (fixed-size kernels and the runtime dimension), three hypotheses.
    for n in [2, 3, MAX_FIXED_DIM + 1] {
        let mut p = chain(n, false);
        let extra = Plant::from_toml(
            "extra.toml",
            &format!("{}{CHAIN_INTERVAL_BANKS}", chain_text(n, false)),
        )
        .unwrap();
        p.faults = extra.faults.clone();
        p.banks = interval_variants(&extra);
        p.simulation.duration = 6.0;
        let settings = RunSettings {
            fault: Some(1),
            disturbance_scale: 0.5,
            keep_states: false,
        };
        check(&p, 0.4, &settings, 6, &[3, LANES, 6]);
    }
}

/// The runs above are not trivial (the test can fail): the gravimeter's interval and Tang banks
/// reject hypotheses, re-initialise and decide both ways.
#[test]
fn interval_bank_runs_are_not_trivial() {
    let mut p = gravimeter(8.0);
    p.banks = interval_variants(&p);
    let hyps = hypotheses(&p, Some(0.5)).unwrap();
    let sim = Simulator::new(&p, hyps.clone());
    let settings = RunSettings {
        fault: Some(0),
        disturbance_scale: 1.0,
        keep_states: false,
    };
    let trajs: Vec<Trajectory> = (0..7)
        .map(|r| sim.run(&p, &settings, &mut Rng::for_run(7, 3, r)))
        .collect();
    let (mut rejections, mut decided, mut undetermined) = (0, 0, 0);
    for b in &p.banks {
        let d = design(&p, b, &hyps, 1.0).unwrap();
        for t in &trajs {
            let run = run_bank(&p, &d, t, true);
            decided += run.decisions.iter().filter(|x| x.decided.is_some()).count();
            undetermined += run.decisions.iter().filter(|x| x.decided.is_none()).count();
            rejections += run
                .trace
                .unwrap()
                .consistent
                .iter()
                .flatten()
                .filter(|c| !**c)
                .count();
        }
    }
    eprintln!("rejections {rejections}, decided {decided}, undetermined {undetermined}");
    assert!(rejections > 0 && decided > 0 && undetermined > 0);
}

/// The gravimeter written with python-control's names, a sensor-gain fault (the fault's parameter
/// enters only the output row, so each lane's y must use its own hypothesis's C) and a direct
/// feed-through D: blocks still give the single runs' bits, every bank.
#[test]
fn sensor_faults_and_feedthrough_are_bit_identical_to_single_runs() {
    let text = include_str!("../../../examples/auv/gravimeter.toml")
        .replacen("F = [", "A = [", 1)
        .replacen("G = [\"0\", \"0\", \"0\", \"Ky/(Tm*Te)\"]", "B = [[\"0\"], [\"0\"], [\"0\"], [\"Ky/(Tm*Te)\"]]", 1)
        .replacen("H = [1, 0, 0, 0]", "C = [\"Ks\", 0, 0, 0]\nD = [[\"0.02*Ks\"]]", 1)
        .replacen("Ky = 0.2\n", "Ky = 0.2\nKs = 1.0\n", 1)
        .replacen("offset = \"random\" }\n", "offset = \"random\" }\n\n[[faults]]\nname = \"Ks\"\ndeviations = { Ks = \"+5%\" }\nswitching = { kind = \"periodic\", period = 8.0, duty = 0.5, offset = \"random\" }\n", 1);
    let p = Plant::from_toml("sensor.toml", &text);
    // a fault of D is refused: here Ks enters D, so the file must be corrected first
    let d = p.unwrap_err();
    assert!(
        d.iter()
            .any(|e| e.key == "model.D" && e.message.contains("changes under the fault hypothesis \"Ks\"")),
        "{d}"
    );
    let text = text.replacen("D = [[\"0.02*Ks\"]]", "D = [[0.02]]", 1);
    let mut p = Plant::from_toml("sensor.toml", &text).unwrap_or_else(|d| panic!("{d}"));
    p.simulation.duration = 6.0;
    for fault in [Some(0), Some(1)] {
        let s = RunSettings {
            fault,
            disturbance_scale: 0.5,
            keep_states: false,
        };
        check(&p, 1.0, &s, 9, &[1, LANES, 9]);
    }
}

/// [`chain_text`] turned into a discrete-time plant (forward Euler at its sample time, written in
/// A, B, C, D), with a feed-through, an output-row parameter and a sensor fault on it, plus the
/// interval banks and a Kalman bank.
fn discrete_chain_text(n: usize) -> String {
    let text = chain_text(n, false);
    let model_at = text.find("[model]").unwrap();
    let input_at = text.find("[input]").unwrap();
    let a: Vec<String> = (0..n)
        .map(|i| {
            let row: Vec<String> = (0..n)
                .map(|j| {
                    if j == i {
                        format!("\"1 - 0.01*a{i}\"")
                    } else if j == i + 1 {
                        "\"0.01\"".into()
                    } else {
                        "0".into()
                    }
                })
                .collect();
            format!("[{}]", row.join(", "))
        })
        .collect();
    let b: Vec<String> = (0..n)
        .map(|i| if i + 1 == n { "[0.02]".into() } else { "[0]".into() })
        .collect();
    let c: Vec<String> = (0..n)
        .map(|i| if i == 0 { "\"c0\"".into() } else { "0".into() })
        .collect();
    let e: Vec<String> = (0..n)
        .map(|i| {
            format!(
                "[{}, {}]",
                if i == 0 { "0.01" } else { "0" },
                if i + 1 == n { "0.01" } else { "0" }
            )
        })
        .collect();
    let model = format!(
        "[model]\ndt = 0.01\nA = [{}]\nB = [{}]\nC = [{}]\nD = 0.05\nE = [{}]\n",
        a.join(", "),
        b.join(", "),
        c.join(", "),
        e.join(", ")
    );
    format!("{}{model}{}", &text[..model_at], &text[input_at..]).replacen(
        "[parameters]\n",
        "[parameters]\nc0 = 1.0\n",
        1,
    ) + CHAIN_INTERVAL_BANKS
        + r#"
[[faults]]
name = "sensor"
deviations = { c0 = "+15%" }
switching = { kind = "periodic", period = 2.5, duty = 0.5, offset = "random" }
[[banks]]
name = "kalman"
kind = "kalman"
decision = { rule = "posterior", switch_probability = 0.02, guard = 0.5, decide_every = 0.1 }
"#
}

/// Discrete chains of every kernel size, with feed-through and a sensor fault: blocks give the
/// single runs' bits for every bank kind, under each fault.
#[test]
fn discrete_plants_are_bit_identical_to_single_runs() {
    // (two states at least: the chain's second fault is on a1)
    for n in [2, 3, 4, MAX_FIXED_DIM + 1] {
        let mut p = Plant::from_toml(&format!("dchain{n}.toml"), &discrete_chain_text(n))
            .unwrap_or_else(|d| panic!("{d}"));
        assert_eq!(p.dt(), Some(0.01));
        p.simulation.duration = 5.0;
        let variants = interval_variants(&p);
        p.banks.extend(variants);
        for fault in [Some(0), Some(2)] {
            let s = RunSettings {
                fault,
                disturbance_scale: 0.5,
                keep_states: false,
            };
            check(&p, 0.5, &s, 6, &[1, LANES, 6]);
        }
    }
}

/// Generated plants (continuous and discrete chains of several sizes, with feed-through, a sensor
/// fault and every bank kind): a run written as a log in shortest decimals and read back by
/// `replay::read_log` gives the same decisions for every bank.
#[test]
fn logged_runs_of_generated_plants_replay_to_the_same_decisions() {
    use dyndiag_functional::replay::{LogColumns, read_log};
    let mut plants: Vec<Plant> = [1, 3, MAX_FIXED_DIM + 1]
        .iter()
        .map(|&n| chain(n, n == 3))
        .collect();
    for n in [2, 5] {
        plants.push(Plant::from_toml("d.toml", &discrete_chain_text(n)).unwrap());
    }
    for mut p in plants {
        p.simulation.duration = 4.0;
        let hyps = hypotheses(&p, Some(0.6)).unwrap();
        let sim = Simulator::new(&p, hyps.clone());
        for fault in 0..p.faults.len() {
            let s = RunSettings {
                fault: Some(fault),
                disturbance_scale: 0.7,
                keep_states: false,
            };
            let traj = sim.run(&p, &s, &mut Rng::for_run(8, fault as u64, 0));
            let mut text = String::from("t,u,y,truth\n");
            for k in 0..traj.t.len() {
                text.push_str(&format!(
                    "{},{},{},{}\n",
                    traj.t[k], traj.u[k], traj.y[k], hyps[traj.truth[k]].name
                ));
            }
            let log = read_log(&p, &hyps, &text, LogColumns::default(), 0.7).unwrap();
            for bank in &p.banks {
                let d = design(&p, bank, &hyps, 0.7).unwrap();
                assert_eq!(
                    run_bank(&p, &d, &traj, false).decisions,
                    run_bank(&p, &d, &log.traj, false).decisions,
                    "{}, fault {fault}, bank {}",
                    p.name,
                    bank.name
                );
            }
        }
    }
}

/// Additive faults: the DC motor's tachometer bias and a driver offset (an actuator bias with a
/// feed-through), every bank in lanes with each observer's offsets, against the single runs' bits,
/// with every hypothesis true in turn.
#[test]
fn banks_of_additive_faults_in_lanes_are_bit_identical_to_single_runs() {
    // the example without its frozen tachometer (a freeze runs one run at a time: tests/frozen.rs)
    let motor = include_str!("../../../examples/dc-motor/motor.toml");
    let motor = &motor[..motor
        .find("\n[[faults]]\nname = \"tacho-stuck\"")
        .unwrap_or(motor.len())];
    let with_actuator = format!(
        "{}\n[[faults]]\nname = \"driver\"\nadditive = {{ kind = \"actuator-bias\", size = 0.4 }}\nswitching = {{ kind = \"abrupt\", at = \"random\" }}\n",
        motor.replacen("H = [0, 1]", "H = [0, 1]\nD = 0.01", 1)
    );
    for text in [motor.to_string(), with_actuator] {
        let mut p = Plant::from_toml("motor.toml", &text).unwrap_or_else(|d| panic!("{d}"));
        p.simulation.duration = 4.0;
        for fault in 0..p.faults.len() {
            let s = RunSettings {
                fault: Some(fault),
                disturbance_scale: 1.0,
                keep_states: false,
            };
            check(&p, 1.0, &s, 9, &[1, LANES, 9]);
        }
    }
}
