//! Time-varying harmonic disturbance bounds: guaranteed containment of the true state (integrated
//! independently by RK4) for interval and Tang observers given amplitude and phase intervals, the
//! Luenberger feed-forward of the known part, and the envelopes' narrowing with the knowledge.

mod common;

use common::{Scenario, TestRng, run_scenario};
use dyndiag_observers::{
    BoundingObserver, DesignError, HarmonicBound, HarmonicForcing, IntervalObserver, IntervalOptions,
    LuenbergerObserver, PointObserver, TangObserver, TangOptions,
};
use nalgebra::DVector;
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// What an observer is told about the scenario's harmonics: each amplitude within a random
/// relative interval around the truth, each phase known, known to within a random interval, or
/// unknown (`knowledge` 0, 1, 2 or random per component when 3).
fn bounds_for(sc: &Scenario<f64>, rng: &mut TestRng, knowledge: usize) -> Vec<HarmonicBound> {
    let mut out = Vec::new();
    for (j, d) in sc.d.iter().enumerate() {
        for &(a, w, phi) in &d.terms {
            let lo = a * (1.0 - rng.uniform(0.0, 0.3));
            let hi = a * (1.0 + rng.uniform(0.0, 0.3));
            let kind = if knowledge == 3 { rng.int(0, 2) } else { knowledge };
            let phase = match kind {
                0 => Some((phi, phi)),
                1 => {
                    let below = rng.uniform(0.0, 1.0);
                    let above = rng.uniform(0.0, 1.0);
                    Some((phi - below, phi + above))
                }
                _ => None,
            };
            out.push(HarmonicBound {
                channel: j,
                omega: w,
                amplitude: (lo, hi),
                phase,
            });
        }
    }
    out
}

/// The constant part of the disturbance (the scenario's offsets) as a degenerate box.
fn offsets(sc: &Scenario<f64>) -> DVector<f64> {
    DVector::from_iterator(sc.d.len(), sc.d.iter().map(|d| d.offset))
}

fn run(seed: u64, n: usize, p: usize, knowledge: usize, tang: bool) -> Result<bool, TestCaseError> {
    let sc = Scenario::random(seed, n, p, |_, real| real);
    let model = sc.model();
    let mut rng = TestRng::new(seed ^ 0x4a2d);
    let hb = bounds_for(&sc, &mut rng, knowledge);
    let forcing = HarmonicForcing::new(&sc.f, &sc.e, sc.step, &hb).unwrap();
    let c = offsets(&sc);
    if tang {
        let mut obs = match TangObserver::with_harmonics(
            &model,
            &sc.h_out,
            &sc.poles,
            &c,
            &c,
            &forcing,
            sc.v,
            &TangOptions::default(),
        ) {
            Ok(o) => o,
            Err(DesignError::Placement(_) | DesignError::HorizonTooLong { .. }) => return Ok(false),
            Err(e) => panic!("seed {seed}: unexpected design error {e}"),
        };
        obs.reset(&sc.x_lo0, &sc.x_hi0).unwrap();
        run_scenario(&sc, &mut obs, seed, 250, |_, _, _| Ok(()))?;
    } else {
        let obs = match IntervalObserver::with_options(
            &model,
            &sc.h_out,
            &sc.poles,
            &c,
            &c,
            sc.v,
            &IntervalOptions::default(),
        ) {
            Ok(o) => o,
            Err(DesignError::IllConditioned { .. }) => return Ok(false),
            Err(e) => panic!("seed {seed}: unexpected design error {e}"),
        };
        let mut obs = obs.with_harmonics(&forcing).unwrap();
        obs.reset(&sc.x_lo0, &sc.x_hi0).unwrap();
        run_scenario(&sc, &mut obs, seed, 250, |k, obs, x| {
            let z = obs.t() * x;
            common::check_contained("z", &z, obs.z_bounds(), || format!("seed {seed} step {k}"))
        })?;
    }
    Ok(true)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 160,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x4a2d_0001),
        ..ProptestConfig::default()
    })]

    /// For random stable plants with harmonic disturbances (a constant offset plus 1–3 harmonics
    /// per channel), observers told amplitude intervals and known, partly known or unknown phases
    /// that contain the truth keep the true state (RK4, 40 sub-steps) in their box at every one of
    /// 250 steps, and every measurement is consistent.
    #[test]
    fn interval_observer_contains_the_state(seed in any::<u64>(), n in 2usize..=5, p in 1usize..=2, knowledge in 0usize..=3) {
        let accepted = run(seed, n, p, knowledge, false)?;
        prop_assume!(accepted);
    }

    /// The same for the Tang observer (known part fed forward, constant remainder bound).
    #[test]
    fn tang_observer_contains_the_state(seed in any::<u64>(), n in 2usize..=4, p in 1usize..=2, knowledge in 0usize..=3) {
        let accepted = run(seed, n, p, knowledge, true)?;
        prop_assume!(accepted);
    }
}

/// Widths over the last 100 of `steps` samples of an observer's output consistency interval.
fn mean_output_width<O: BoundingObserver>(obs: &mut O, sc: &Scenario<f64>, seed: u64, steps: usize) -> f64 {
    let mut acc = 0.0;
    let mut count = 0;
    run_scenario(sc, obs, seed, steps, |k, obs, _| {
        if k + 100 >= steps {
            let (lo, hi) = obs.output_bounds();
            acc += hi - lo;
            count += 1;
        }
        Ok(())
    })
    .unwrap();
    acc / count as f64
}

/// Knowing the phases narrows the envelopes: with exact phases and ±2 % amplitudes the output
/// interval is several times narrower than with unknown phases, which is no wider than the
/// constant box of the amplitude sums (up to rounding) — for the interval and the Tang observer.
#[test]
fn knowledge_narrows_the_envelope() {
    let mut checked = 0;
    for seed in 0..40u64 {
        let mut sc = Scenario::random(seed, 3, 1, |_, real| real);
        sc.v = 1e-4;
        for d in &mut sc.d {
            d.offset = 0.0;
        }
        let model = sc.model();
        let mut known = Vec::new();
        let mut unknown = Vec::new();
        for (j, d) in sc.d.iter().enumerate() {
            for &(a, w, phi) in &d.terms {
                known.push(HarmonicBound {
                    channel: j,
                    omega: w,
                    amplitude: (0.98 * a, 1.02 * a),
                    phase: Some((phi, phi)),
                });
                unknown.push(HarmonicBound {
                    phase: None,
                    ..known.last().unwrap().clone()
                });
            }
        }
        let zero = DVector::zeros(1);
        let sum: f64 = sc.d[0].terms.iter().map(|t| 1.02 * t.0).sum();
        let boxed = DVector::from_element(1, sum);
        let Ok(base) = IntervalObserver::new(&model, &sc.h_out, &sc.poles, &zero, &zero, sc.v) else {
            continue;
        };
        let fk = HarmonicForcing::new(&sc.f, &sc.e, sc.step, &known).unwrap();
        let fu = HarmonicForcing::new(&sc.f, &sc.e, sc.step, &unknown).unwrap();
        let mut ik = base.clone().with_harmonics(&fk).unwrap();
        let mut iu = base.with_harmonics(&fu).unwrap();
        let mut ib = IntervalObserver::new(&model, &sc.h_out, &sc.poles, &(-&boxed), &boxed, sc.v).unwrap();
        for o in [&mut ik, &mut iu, &mut ib] {
            o.reset(&sc.x_lo0, &sc.x_hi0).unwrap();
        }
        let wk = mean_output_width(&mut ik, &sc, seed, 400);
        let wu = mean_output_width(&mut iu, &sc, seed, 400);
        let wb = mean_output_width(&mut ib, &sc, seed, 400);
        assert!(wk < 0.5 * wu, "seed {seed}: known {wk} vs unknown {wu}");
        assert!(wu <= wb * (1.0 + 1e-9), "seed {seed}: unknown {wu} vs box {wb}");
        let Ok(mut tk) = TangObserver::with_harmonics(
            &model,
            &sc.h_out,
            &sc.poles,
            &zero,
            &zero,
            &fk,
            sc.v,
            &TangOptions::default(),
        ) else {
            continue;
        };
        let mut tb = TangObserver::new(&model, &sc.h_out, &sc.poles, &(-&boxed), &boxed, sc.v).unwrap();
        tk.reset(&sc.x_lo0, &sc.x_hi0).unwrap();
        tb.reset(&sc.x_lo0, &sc.x_hi0).unwrap();
        let wtk = mean_output_width(&mut tk, &sc, seed, 400);
        let wtb = mean_output_width(&mut tb, &sc, seed, 400);
        assert!(wtk < 0.5 * wtb, "seed {seed}: tang known {wtk} vs box {wtb}");
        checked += 1;
    }
    assert!(checked >= 20, "only {checked} scenarios designed");
}

/// With the disturbance known exactly and no noise, the Luenberger observer with the feed-forward
/// converges to the true state (its error is driven by nothing), and without it does not.
#[test]
fn luenberger_feed_forward_removes_a_known_disturbance() {
    for seed in 0..20u64 {
        let sc = Scenario::random(seed, 3, 2, |_, real| real);
        let model = sc.model();
        let mut hb = Vec::new();
        for (j, d) in sc.d.iter().enumerate() {
            for &(a, w, phi) in &d.terms {
                hb.push(HarmonicBound {
                    channel: j,
                    omega: w,
                    amplitude: (a, a),
                    phase: Some((phi, phi)),
                });
            }
        }
        let forcing = HarmonicForcing::new(&sc.f, &sc.e, sc.step, &hb).unwrap();
        let Ok(plain) = LuenbergerObserver::new(&model, &sc.h_out, &sc.poles) else {
            continue;
        };
        let mut ff = plain.clone().with_forcing(&forcing).unwrap();
        let mut plain = plain;
        let mut sc2 = sc;
        for d in &mut sc2.d {
            d.offset = 0.0;
        }
        let x0 = DVector::from_fn(3, |i, _| 0.5 * (sc2.x_lo0[i] + sc2.x_hi0[i]));
        let mut plant = common::TruePlant::new(&sc2.f, &sc2.g, &sc2.e, sc2.d.clone(), &x0);
        let (mut last_ff, mut last_plain) = (0.0_f64, 0.0_f64);
        for k in 0..600 {
            let x = plant.state();
            let y = (&sc2.h_out * &x)[0];
            let u = (0.3 * k as f64).sin();
            let r1 = ff.step(u, y).unwrap();
            let r2 = plain.step(u, y).unwrap();
            if k >= 500 {
                last_ff = last_ff.max(r1.abs());
                last_plain = last_plain.max(r2.abs());
            }
            plant.advance(sc2.step, 40, u);
        }
        let scale: f64 = sc2.d.iter().flat_map(|d| d.terms.iter().map(|t| t.0)).sum();
        assert!(
            last_ff < 1e-6 * scale.max(1e-3),
            "seed {seed}: residual {last_ff} with feed-forward"
        );
        assert!(
            last_plain > 10.0 * last_ff,
            "seed {seed}: {last_plain} without vs {last_ff} with"
        );
    }
}

/// `reset` keeps the clock (the plant's time), `set_clock` moves it.
#[test]
fn reset_keeps_the_clock() {
    let sc = Scenario::random(7, 2, 1, |_, real| real);
    let model = sc.model();
    let hb: Vec<HarmonicBound> = sc.d[0]
        .terms
        .iter()
        .map(|&(a, w, phi)| HarmonicBound {
            channel: 0,
            omega: w,
            amplitude: (a, a),
            phase: Some((phi, phi)),
        })
        .collect();
    let forcing = HarmonicForcing::new(&sc.f, &sc.e, sc.step, &hb).unwrap();
    let zero = DVector::zeros(1);
    let mut obs = IntervalObserver::new(&model, &sc.h_out, &sc.poles, &zero, &zero, sc.v)
        .unwrap()
        .with_harmonics(&forcing)
        .unwrap();
    obs.reset(&sc.x_lo0, &sc.x_hi0).unwrap();
    for _ in 0..5 {
        obs.step(0.0, 0.0).unwrap();
    }
    obs.reset(&sc.x_lo0, &sc.x_hi0).unwrap();
    assert_eq!(obs.clock(), 5);
    obs.set_clock(2);
    assert_eq!(obs.clock(), 2);
}
