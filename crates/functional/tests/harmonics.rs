//! Banks given the plant's harmonics (`disturbance = "harmonics"` / `"feed-forward"`) on the
//! paper-regime gravimeter, and the re-initialisation settings of interval banks.

use dyndiag_functional::bank::{BankRun, design, run_bank};
use dyndiag_functional::kinds::interval::{IntervalObservers, TangObservers};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, Trajectory, hypotheses};
use dyndiag_observers::BoundingObserver;
use dyndiag_plant::{Decision, IntervalDisturbance, Plant, Reinit};
use nalgebra::DVector;

fn load(name: &str) -> Plant {
    Plant::load(format!(
        "{}/../../examples/auv/{name}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// Steps every observer of an interval-kind design over `traj` from the initial box and checks that
/// the nominal one (hypothesis 0) contains the true state before every measurement and finds every
/// measurement consistent.
fn check_nominal_contains<O: BoundingObserver + Clone>(obs: &[O], p: &Plant, traj: &Trajectory, what: &str) {
    let mut o = obs[0].clone();
    let lo = DVector::from_vec(p.initial.lo.clone());
    let hi = DVector::from_vec(p.initial.hi.clone());
    o.reset(&lo, &hi).unwrap();
    for k in 0..traj.t.len() {
        let (l, h) = o.bounds();
        for r in 0..p.n() {
            let x = traj.x[k][r];
            assert!(
                l[r] <= x && x <= h[r],
                "{what}: sample {k}, state {r}: {} ≤ {x} ≤ {}",
                l[r],
                h[r]
            );
        }
        let c = o.step(traj.u[k], traj.y[k]).unwrap();
        assert!(c.consistent, "{what}: sample {k}: y inconsistent");
    }
}

/// The guarantee holds with time-varying harmonic bounds: fault-free runs of the paper-regime plant,
/// bounded noise, random amplitudes and phases within the file's intervals, at three disturbance
/// levels, for every interval-kind bank that uses the harmonics.
#[test]
fn harmonic_interval_banks_contain_the_true_state() {
    let mut p = load("gravimeter-paper.toml");
    p.noise[0].clip = true;
    p.simulation.duration = 20.0;
    let hyps = hypotheses(&p, Some(0.1)).unwrap();
    let sim = Simulator::new(&p, hyps.clone());
    let banks: Vec<_> = p
        .banks
        .iter()
        .filter(|b| {
            matches!(&b.decision, Decision::Interval(d) | Decision::TangInterval(d)
                if d.disturbance == IntervalDisturbance::Harmonics)
        })
        .cloned()
        .collect();
    assert!(!banks.is_empty());
    // A Tang bank with the harmonics too (the file has none).
    let mut tang = banks[0].clone();
    tang.name = "tang-h".into();
    if let Decision::Interval(d) = &tang.decision {
        tang.decision = Decision::TangInterval(d.clone());
    }
    tang.poles = p
        .banks
        .iter()
        .find(|b| b.name == "luenberger")
        .unwrap()
        .poles
        .clone();
    let banks: Vec<_> = banks.into_iter().chain([tang]).collect();
    for scale in [0.0, 0.5, 1.0] {
        for b in &banks {
            let d = design(&p, b, &hyps, scale).unwrap();
            for seed in 0..6 {
                let traj = sim.run(
                    &p,
                    &RunSettings {
                        fault: None,
                        disturbance_scale: scale,
                        keep_states: true,
                    },
                    &mut Rng::new(seed),
                );
                let what = format!("bank {}, scale {scale}, seed {seed}", b.name);
                if let Some(o) = d.observers.downcast_ref::<IntervalObservers>() {
                    check_nominal_contains(&o.observers, &p, &traj, &what);
                } else if let Some(o) = d.observers.downcast_ref::<TangObservers>() {
                    check_nominal_contains(&o.observers, &p, &traj, &what);
                } else {
                    panic!("{what}: not an interval bank");
                }
            }
        }
    }
}

fn worst_corner_errors(p: &Plant, bank: &str, runs: u64) -> (usize, usize) {
    let hyps = hypotheses(p, Some(0.1)).unwrap();
    let sim = Simulator::new(p, hyps.clone());
    let b = p.banks.iter().find(|b| b.name == bank).unwrap();
    let d = design(p, b, &hyps, 1.0).unwrap();
    let (mut n, mut wrong) = (0, 0);
    for r in 0..runs {
        let traj = sim.run(
            p,
            &RunSettings {
                fault: Some(0),
                disturbance_scale: 1.0,
                keep_states: false,
            },
            &mut Rng::for_run(7, 0, r),
        );
        let (c, w, _) = run_bank(p, &d, &traj, false).tally();
        n += c;
        wrong += w;
    }
    (n, wrong)
}

/// The counter-check the paper-regime example exists for: given the interval bank's knowledge of
/// the harmonics, the Luenberger bank does better than without it, and at least as well as the
/// interval bank, at the worst corner (10 % fault, full heaving).
#[test]
fn feed_forward_uses_the_same_knowledge_at_least_as_well() {
    let p = load("gravimeter-paper.toml");
    let (n, plain) = worst_corner_errors(&p, "luenberger", 4);
    let (_, ff) = worst_corner_errors(&p, "luenberger-ff", 4);
    let (_, interval) = worst_corner_errors(&p, "interval", 4);
    assert!(n > 0);
    assert!(2 * ff < plain, "feed-forward {ff} vs plain {plain} of {n}");
    assert!(ff <= interval, "feed-forward {ff} vs interval {interval} of {n}");
}

fn with_reinit(p: &Plant, reinit: Reinit, reinit_guard: f64) -> BankRun {
    let mut p = p.clone();
    let b = p.banks.iter_mut().find(|b| b.name == "interval").unwrap();
    if let Decision::Interval(d) = &mut b.decision {
        d.reinit = reinit;
        d.reinit_guard = reinit_guard;
    }
    let bank = b.clone();
    let hyps = hypotheses(&p, Some(1.0)).unwrap();
    let sim = Simulator::new(&p, hyps.clone());
    let d = design(&p, &bank, &hyps, 0.1).unwrap();
    let traj = sim.run(
        &p,
        &RunSettings {
            fault: Some(0),
            disturbance_scale: 0.1,
            keep_states: false,
        },
        &mut Rng::for_run(3, 0, 0),
    );
    run_bank(&p, &d, &traj, false)
}

/// `reinit = "never"`: a hypothesis is decided only while it has never been rejected, so once both
/// have been rejected every later decision is undetermined (the periodic fault makes each false in
/// turn); with re-initialisation the bank keeps deciding.
#[test]
fn never_keeps_rejections() {
    let p = load("gravimeter.toml");
    let never = with_reinit(&p, Reinit::Never, 2.0);
    let again = with_reinit(&p, Reinit::OnInconsistency, 2.0);
    let decided_late = |r: &BankRun| {
        r.decisions
            .iter()
            .skip(300)
            .filter(|d| d.decided.is_some())
            .count()
    };
    // Each hypothesis, once not decided after having been decided, is never decided again.
    let mut seen = [false; 2];
    let mut gone = [false; 2];
    for d in &never.decisions {
        for (h, s) in seen.iter_mut().enumerate() {
            if d.decided == Some(h) {
                assert!(
                    !gone[h],
                    "hypothesis {h} decided again at sample {} after a rejection",
                    d.k
                );
                *s = true;
            } else if *s {
                gone[h] = true;
            }
        }
    }
    assert_eq!(decided_late(&never), 0);
    assert!(decided_late(&again) > 200);
}

/// `reinit_guard` is the guard after a re-initialisation, apart from the bank's initial guard: a
/// longer one leaves more instants undetermined.
#[test]
fn the_guard_after_a_reinitialisation_is_its_own_setting() {
    let p = load("gravimeter.toml");
    let und = |g: f64| with_reinit(&p, Reinit::OnInconsistency, g).tally().2;
    let (short, long) = (und(0.5), und(4.0));
    assert!(long > short, "undetermined with 4 s: {long}, with 0.5 s: {short}");
}
