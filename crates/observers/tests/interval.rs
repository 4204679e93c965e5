//! The interval observer: guaranteed containment against an independently integrated plant, width
//! predictions, consistency, and the design errors.

mod common;

use common::{
    Harmonics, Scenario, TestRng, TruePlant, check_contained, check_tight_scalar, first_inconsistent,
    run_scenario, simulate,
};
use dyndiag_observers::{
    BoundingObserver, Complex, DesignError, IntervalObserver, IntervalOptions, discretise,
};
use nalgebra::{DMatrix, DVector, RowDVector, dmatrix, dvector};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// One random scenario: plant, bounds, real observer poles, and the data to simulate it.
fn scenario(seed: u64, n: usize, p: usize) -> Scenario<f64> {
    Scenario::random(seed, n, p, |_, real| real)
}

/// Runs a scenario for `steps` samples; fails (with the seed in the message) on any violation.
/// Returns `false` if the design was rejected as too ill-conditioned.
fn run(seed: u64, n: usize, p: usize, steps: usize) -> Result<bool, TestCaseError> {
    let sc = scenario(seed, n, p);
    let model = sc.model();
    let mut obs = match IntervalObserver::new(&model, &sc.h_out, &sc.poles, &sc.d_lo, &sc.d_hi, sc.v) {
        Ok(o) => o,
        Err(DesignError::IllConditioned { .. }) => return Ok(false),
        Err(e) => panic!("seed {seed}: unexpected design error {e}"),
    };
    obs.reset(&sc.x_lo0, &sc.x_hi0).unwrap();

    let (z_lo0, z_hi0) = obs.z_bounds();
    let dz0 = z_hi0 - z_lo0;
    let ss = obs.steady_state();
    let mu = obs.mu().clone();
    let width0 = &sc.x_hi0 - &sc.x_lo0;

    run_scenario(&sc, &mut obs, seed, steps, |k, obs, x| {
        // Also in the diagonal coordinates, where the bounds are much tighter.
        let z = obs.t() * x;
        check_contained("z", &z, obs.z_bounds(), || format!("seed {seed} step {k}"))
    })?;

    // Widths: z widths follow δz_k = δz + Λ^k (δz_0 − δz) exactly, up to the rounding allowances.
    // The allowances only widen, by a relative g / (1 − g) at most (g = allowance gain).
    let (z_lo, z_hi) = obs.z_bounds();
    let dz = z_hi - z_lo;
    let g = obs.allowance_gain();
    let rel = 1e-9 + 2.0 * g / (1.0 - g);
    for i in 0..n {
        let lam_k = mu[i].powi(steps as i32);
        let predicted = ss.z[i] + lam_k * (dz0[i] - ss.z[i]);
        let scale = ss.z[i].max(dz0[i]);
        prop_assert!(
            dz[i] >= predicted - 1e-9 * scale && dz[i] <= predicted + rel * scale,
            "seed {seed}: z width {i} = {} vs predicted {predicted} (allowance gain {g:.2e})",
            dz[i]
        );
    }
    // x widths: finite, and between the steady state and the initial distance from it.
    let (lo, hi) = obs.bounds();
    let wx = hi - lo;
    let rate = mu.max().powi(steps as i32);
    for i in 0..n {
        prop_assert!(wx[i].is_finite() && wx[i] >= 0.0);
        prop_assert!(
            wx[i] <= (ss.x[i] + rate * (&obs.t_inv().abs() * &dz0)[i]) * (1.0 + rel + 1e-6) + 1e-12,
            "seed {seed}: x width {i} = {} vs steady state {} (initial {})",
            wx[i],
            ss.x[i],
            width0[i]
        );
    }
    Ok(true)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 320,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x0b5e_7e25),
        ..ProptestConfig::default()
    })]

    /// The most important property: for random stable plants, disturbances, noise and initial
    /// states within their bounds, the true state (RK4 with 40 sub-steps per sample) stays in the
    /// box at every one of 250 steps, and every measurement is consistent.
    #[test]
    fn guaranteed_containment(seed in any::<u64>(), n in 2usize..=5, p in 1usize..=2) {
        let accepted = run(seed, n, p, 250)?;
        prop_assume!(accepted);
    }
}

#[test]
fn nearly_all_random_designs_are_accepted() {
    let mut accepted = 0;
    let total = 200;
    for seed in 0..total {
        let n = 2 + (seed % 4) as usize;
        let sc = scenario(seed, n, 1 + (seed % 2) as usize);
        let model = sc.model();
        if IntervalObserver::new(&model, &sc.h_out, &sc.poles, &sc.d_lo, &sc.d_hi, sc.v).is_ok() {
            accepted += 1;
        }
    }
    assert!(accepted >= total * 9 / 10, "{accepted} of {total} accepted");
}

fn gravimeter() -> (DMatrix<f64>, DVector<f64>, DMatrix<f64>, RowDVector<f64>) {
    (
        dmatrix![0.0, 1.0, 0.0, 0.0; -4.0, -2.0, 0.0, 1.6; 0.0, 0.0, 0.0, 1.0; 0.0, 0.0, -4000.0, -200.0],
        dvector![0.0, 0.0, 0.0, 4000.0],
        dmatrix![1.0, 0.0; 0.0, 0.0; 0.0, 1.0; 0.0, 0.0],
        RowDVector::from_row_slice(&[1.0, 0.0, 0.0, 0.0]),
    )
}

/// The paper's plant structure: stiff motor dynamics, sampled at 100 Hz.
#[test]
fn gravimeter_containment_and_widths() {
    let (f, g, e, h) = gravimeter();
    let step = 0.01;
    let model = discretise(&f, &g, &e, step).unwrap();
    // Poles near the plant's fast modes give a well-conditioned T and narrow envelopes (slow poles
    // such as −3, −5, −8, −12 give cond(T) ≈ 7·10⁶ and a useless α₂ envelope of ≈ 3 rad).
    let poles = [-20.0, -40.0, -80.0, -160.0];
    let (d_lo, d_hi) = (dvector![-0.02, -0.02], dvector![0.02, 0.02]);
    let v = 1e-4;
    let mut obs = IntervalObserver::new(&model, &h, &poles, &d_lo, &d_hi, v).unwrap();
    assert!(obs.cond_t() > 1.0 && obs.cond_t() < 1e4, "cond {}", obs.cond_t());
    assert!(
        obs.allowance_gain() < 1e-6,
        "allowance gain {}",
        obs.allowance_gain()
    );
    let x_lo0 = dvector![-0.01, -0.05, -0.01, -0.05];
    let x_hi0 = -&x_lo0;
    obs.reset(&x_lo0, &x_hi0).unwrap();
    let mut rng = TestRng::new(7);
    let d = vec![
        Harmonics {
            offset: 0.0,
            terms: vec![
                (0.012, 2.0 * std::f64::consts::PI / 8.0, 0.3),
                (0.008, 2.0 * std::f64::consts::PI / 5.0, 1.1),
            ],
        },
        Harmonics {
            offset: 0.0,
            terms: vec![(0.02, 2.0 * std::f64::consts::PI / 12.0, 2.0)],
        },
    ];
    let x0 = dvector![0.004, -0.01, 0.002, 0.03];
    let mut plant = TruePlant::new(&f, &g, &e, d, &x0);
    simulate(
        &mut obs,
        &mut plant,
        step,
        50,
        3000,
        |k, obs, x| {
            check_contained("x", x, obs.bounds(), || format!("step {k}"))?;
            let u = 1e-4 * (0.7 * k as f64 * step).sin();
            let y = x[0] + rng.uniform(-v, v);
            Ok((u, y))
        },
        |k, _, c| {
            prop_assert!(c.consistent, "step {k}");
            Ok(())
        },
    )
    .unwrap();
    let ss = obs.steady_state();
    let (lo, hi) = obs.bounds();
    // The α₂ envelope is narrow: ≈ 5 mrad for ±0.02 disturbances.
    assert!(ss.y < 6e-3, "y width {}", ss.y);
    assert!(((hi - lo) - &ss.x).amax() <= 1e-6 * ss.x.amax());
    let (ylo, yhi) = obs.output_bounds();
    assert!((yhi - ylo - ss.y).abs() <= 1e-6 * ss.y);
}

/// A wrong model is exposed: observer built on K_e, plant with 2 K_e.
#[test]
fn faulty_plant_becomes_inconsistent() {
    let (f, g, e, h) = gravimeter();
    let step = 0.01;
    let model = discretise(&f, &g, &e, step).unwrap();
    let (d_lo, d_hi) = (dvector![-0.001, -0.001], dvector![0.001, 0.001]);
    let v = 1e-5;
    // Moderate poles: fast observers track the faulty output too well to expose the fault.
    let mut obs = IntervalObserver::new(&model, &h, &[-2.0, -4.0, -25.0, -150.0], &d_lo, &d_hi, v).unwrap();
    obs.reset(
        &dvector![-0.01, -0.05, -0.01, -0.05],
        &dvector![0.01, 0.05, 0.01, 0.05],
    )
    .unwrap();
    let mut faulty = f.clone();
    faulty[(1, 3)] *= 2.0;
    let d = vec![
        Harmonics {
            offset: 0.0,
            terms: vec![],
        },
        Harmonics {
            offset: 0.0,
            terms: vec![],
        },
    ];
    let mut plant = TruePlant::new(&faulty, &g, &e, d, &dvector![0.0, 0.0, 0.0, 0.0]);
    let first = first_inconsistent(&mut obs, &mut plant, step, 50, 3000, |k, x| {
        (0.01 * (2.0 * k as f64 * step).sin(), x[0])
    });
    assert!(first.is_some(), "a 100 % fault of K_e went unnoticed");
    assert!(!obs.consistent());
}

#[test]
fn check_happens_before_update() {
    // Scalar plant x' = −x, observer pole −2: after reset to [−1, 1] the first interval is
    // [−1 − V, 1 + V] regardless of the measurement.
    let model = discretise(&dmatrix![-1.0], &dvector![0.0], &dmatrix![1.0], 0.1).unwrap();
    let h = RowDVector::from_row_slice(&[1.0]);
    let mut obs = IntervalObserver::new(&model, &h, &[-2.0], &dvector![0.0], &dvector![0.0], 0.1).unwrap();
    obs.reset(&dvector![-1.0], &dvector![1.0]).unwrap();
    let c = obs.step(0.0, 1.05).unwrap();
    assert!(c.consistent);
    assert!((c.y_lo + 1.1).abs() < 1e-12 && (c.y_hi - 1.1).abs() < 1e-12);
    let mut obs2 = obs.clone();
    obs2.reset(&dvector![-1.0], &dvector![1.0]).unwrap();
    let c2 = obs2.step(0.0, 1.2).unwrap();
    assert!(!c2.consistent && !obs2.consistent());
    assert_eq!(obs2.steps(), 1);
}

#[test]
fn errors_on_unsupported_poles_and_bounds() {
    let model = discretise(
        &dmatrix![0.0, 1.0; -2.0, -3.0],
        &dvector![0.0, 1.0],
        &dmatrix![0.0; 1.0],
        0.1,
    )
    .unwrap();
    let h = RowDVector::from_row_slice(&[1.0, 0.0]);
    let (lo, hi) = (dvector![-0.1], dvector![0.1]);
    let complex = [Complex::new(-1.0, 1.0), Complex::new(-1.0, -1.0)];
    assert!(matches!(
        IntervalObserver::new(&model, &h, &complex, &lo, &hi, 0.01),
        Err(DesignError::ComplexPole { index: 0, .. })
    ));
    assert!(matches!(
        IntervalObserver::new(&model, &h, &[-3.0, -3.0], &lo, &hi, 0.01),
        Err(DesignError::RepeatedPole {
            first: 0,
            second: 1,
            ..
        })
    ));
    assert!(matches!(
        IntervalObserver::new(&model, &h, &[-3.0, 0.0], &lo, &hi, 0.01),
        Err(DesignError::NonNegativePole { index: 1, .. })
    ));
    assert!(matches!(
        IntervalObserver::new(&model, &h, &[-3.0, 1.0], &lo, &hi, 0.01),
        Err(DesignError::NonNegativePole { index: 1, .. })
    ));
    // Eigenvalues of F are −1 and −2: μ = e^{−h} is an eigenvalue of A.
    assert!(matches!(
        IntervalObserver::new(&model, &h, &[-1.0, -5.0], &lo, &hi, 0.01),
        Err(DesignError::PoleIsEigenvalue { index: 0, .. })
    ));
    assert!(matches!(
        IntervalObserver::new(&model, &h, &[-3.0], &lo, &hi, 0.01),
        Err(DesignError::PoleCount {
            expected: 2,
            found: 1
        })
    ));
    assert!(matches!(
        IntervalObserver::new(&model, &h, &[-3.0, f64::NAN], &lo, &hi, 0.01),
        Err(DesignError::NonFinite { what: "poles" })
    ));
    assert!(matches!(
        IntervalObserver::new(&model, &h, &[-3.0, -4.0], &hi, &lo, 0.01),
        Err(DesignError::Discretise(_))
    ));
    assert!(matches!(
        IntervalObserver::new(&model, &h, &[-3.0, -4.0], &lo, &hi, -1.0),
        Err(DesignError::BadBound { what: "V", .. })
    ));
    // A model whose disturbance integral is not finite is refused like one with a non-finite A.
    let mut bad = model.clone();
    bad.e_int[(0, 0)] = f64::NAN;
    assert!(matches!(
        IntervalObserver::new(&bad, &h, &[-3.0, -4.0], &lo, &hi, 0.01),
        Err(DesignError::NonFinite { what: "model" })
    ));
    assert!(matches!(
        IntervalObserver::new(
            &model,
            &RowDVector::from_row_slice(&[0.0, 0.0]),
            &[-3.0, -4.0],
            &lo,
            &hi,
            0.1
        ),
        Err(DesignError::NotObservable { rank: 0, n: 2 })
    ));
    assert!(matches!(
        IntervalObserver::new(
            &model,
            &RowDVector::from_row_slice(&[1.0]),
            &[-3.0, -4.0],
            &lo,
            &hi,
            0.1
        ),
        Err(DesignError::Shape { what: "H", .. })
    ));
    let strict = IntervalOptions::default().with_max_cond(5.0);
    match IntervalObserver::with_options(&model, &h, &[-3.0, -3.01], &lo, &hi, 0.01, &strict) {
        Err(DesignError::IllConditioned { cond, max }) => assert!(cond > 5.0 && max == 5.0),
        other => panic!("{other:?}"),
    }
}

#[test]
fn operation_errors_leave_state_unchanged() {
    let model = discretise(
        &dmatrix![0.0, 1.0; -2.0, -3.0],
        &dvector![0.0, 1.0],
        &dmatrix![0.0; 1.0],
        0.1,
    )
    .unwrap();
    let h = RowDVector::from_row_slice(&[1.0, 0.0]);
    let mut obs =
        IntervalObserver::new(&model, &h, &[-3.0, -4.0], &dvector![-0.1], &dvector![0.1], 0.01).unwrap();
    obs.reset(&dvector![-1.0, -1.0], &dvector![1.0, 1.0]).unwrap();
    obs.step(0.0, 0.1).unwrap();
    let before = obs.bounds().0.clone();
    assert!(obs.step(f64::NAN, 0.0).is_err());
    assert!(obs.step(0.0, f64::INFINITY).is_err());
    assert!(obs.reset(&dvector![1.0, -1.0], &dvector![0.0, 1.0]).is_err());
    assert!(obs.reset(&dvector![-1.0], &dvector![1.0]).is_err());
    assert_eq!(obs.bounds().0, &before);
    assert_eq!(obs.steps(), 1);
}

#[test]
fn intersection_refines_and_detects_emptiness() {
    let model = discretise(
        &dmatrix![0.0, 1.0; -2.0, -3.0],
        &dvector![0.0, 1.0],
        &dmatrix![0.0; 1.0],
        0.1,
    )
    .unwrap();
    let h = RowDVector::from_row_slice(&[1.0, 0.0]);
    let mut obs =
        IntervalObserver::new(&model, &h, &[-3.0, -4.0], &dvector![-0.1], &dvector![0.1], 0.01).unwrap();
    obs.reset(&dvector![-1.0, -1.0], &dvector![1.0, 1.0]).unwrap();
    obs.step(0.0, 0.0).unwrap();
    let w_before = obs.bounds().1 - obs.bounds().0;
    assert!(obs.intersect(&dvector![-0.1, -0.1], &dvector![0.1, 0.1]).unwrap());
    let w_after = obs.bounds().1 - obs.bounds().0;
    assert!(w_after.iter().zip(w_before.iter()).all(|(a, b)| a <= b));
    assert!(w_after.amax() <= 0.2 + 1e-12);
    assert!(obs.consistent());
    assert!(!obs.intersect(&dvector![5.0, 5.0], &dvector![6.0, 6.0]).unwrap());
    assert!(!obs.consistent());
}

/// An adversarial scalar case in which the true state rides exactly on the upper bound: the
/// disturbance sits at its upper bound, the noise at its lower bound, and the state starts at the
/// top of its box, at the equilibrium `D / a`. The truth is the exact solution (constant), so the
/// test checks that the rounding allowances keep the bound valid while adding almost nothing.
#[test]
fn tight_scalar_case_is_contained_and_exact() {
    check_tight_scalar(|model, h, lam, d, v| {
        IntervalObserver::new(model, h, &[lam], &dvector![-d], &dvector![d], v).unwrap()
    });
}

/// Both traits are object-safe, so a bank can hold observers of any kind.
#[test]
fn traits_are_object_safe() {
    use dyndiag_observers::{LuenbergerObserver, PointObserver};
    let model = discretise(
        &dmatrix![0.0, 1.0; -2.0, -3.0],
        &dvector![0.0, 1.0],
        &dmatrix![0.0; 1.0],
        0.1,
    )
    .unwrap();
    let h = RowDVector::from_row_slice(&[1.0, 0.0]);
    let mut bank: Vec<Box<dyn BoundingObserver>> = vec![
        Box::new(
            IntervalObserver::new(&model, &h, &[-3.0, -4.0], &dvector![-0.1], &dvector![0.1], 0.01).unwrap(),
        ),
        Box::new(
            IntervalObserver::new(&model, &h, &[-5.0, -7.0], &dvector![-0.1], &dvector![0.1], 0.01).unwrap(),
        ),
    ];
    for obs in &mut bank {
        obs.reset(&dvector![-1.0, -1.0], &dvector![1.0, 1.0]).unwrap();
        assert!(obs.step(0.0, 0.0).unwrap().consistent);
        let (lo, hi) = obs.output_bounds();
        assert!(lo <= 0.0 && 0.0 <= hi);
    }
    let mut points: Vec<Box<dyn PointObserver>> = vec![Box::new(
        LuenbergerObserver::new(&model, &h, &[-3.0, -4.0]).unwrap(),
    )];
    assert_eq!(points[0].step(0.0, 0.0).unwrap(), 0.0);
    assert_eq!(points[0].n(), 2);
}
