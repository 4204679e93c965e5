//! The Tang interval observer: guaranteed containment against an independently integrated plant,
//! the comparison with the interval observer, consistency, the tail bound and the design errors.

mod common;

use common::{
    Harmonics, Scenario, TestRng, TruePlant, check_contained, check_tight_scalar, first_inconsistent,
    run_scenario, simulate,
};
use dyndiag_observers::{
    BoundingObserver, Complex, DesignError, Discrete, IntervalObserver, PlacementError, TANG_TAIL_NORM,
    TangObserver, TangOptions, discretise,
};
use nalgebra::{DMatrix, DVector, RowDVector, dmatrix, dvector};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// One random scenario: plant, bounds, observer design, and the data to simulate it (as in
/// `tests/interval.rs`, with a conjugate pair of observer poles in a third of the cases).
fn scenario(seed: u64, n: usize, p: usize) -> Scenario<Complex<f64>> {
    Scenario::random(seed, n, p, |rng, real| {
        let mut poles: Vec<Complex<f64>> = real.iter().map(|&lam| Complex::new(lam, 0.0)).collect();
        if rng.unit() < 1.0 / 3.0 {
            let re = 0.5 * (poles[0].re + poles[1].re);
            let im = rng.uniform(0.2, 1.5);
            poles[0] = Complex::new(re, im);
            poles[1] = Complex::new(re, -im);
        }
        poles
    })
}

/// Runs a scenario for `steps` samples; fails (with the seed in the message) on any violation.
fn run(seed: u64, n: usize, p: usize, steps: usize) -> Result<(), TestCaseError> {
    let sc = scenario(seed, n, p);
    let model = sc.model();
    let mut obs = TangObserver::new(&model, &sc.h_out, &sc.poles, &sc.d_lo, &sc.d_hi, sc.v)
        .unwrap_or_else(|e| panic!("seed {seed}: unexpected design error {e}"));
    obs.reset(&sc.x_lo0, &sc.x_hi0).unwrap();
    let h_abs = sc.h_out.abs();
    run_scenario(&sc, &mut obs, seed, steps, |_, obs, _| {
        // The output radius is never larger than the one obtained from the state box.
        let via_state = h_abs.dot(&obs.radius().transpose());
        prop_assert!(obs.output_radius() <= via_state * (1.0 + 1e-12) + 1e-300);
        Ok(())
    })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 320,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x7a46_0b5e),
        ..ProptestConfig::default()
    })]

    /// For random stable plants, disturbances, noise and initial states within their bounds, the
    /// true state (RK4 with 40 sub-steps per sample) stays in the box at every one of 250 steps,
    /// and every measurement is consistent.
    #[test]
    fn guaranteed_containment(seed in any::<u64>(), n in 2usize..=5, p in 1usize..=2) {
        run(seed, n, p, 250)?;
    }

    /// For the same real poles, the steady-state output interval is never wider than the
    /// interval observer's (`|H M^j| = |H T⁻¹ Λ^j T| ≤ |H T⁻¹| Λ^j |T|`), nor the state box, up
    /// to the tail estimate beyond the horizon (relative `horizon_tol = 10⁻⁶` by default).
    #[test]
    fn never_wider_than_the_interval_observer(seed in any::<u64>(), n in 2usize..=5, p in 1usize..=2) {
        let sc = scenario(seed, n, p);
        let model = sc.model();
        let real: Vec<f64> = sc.poles.iter().map(|p| p.re - 0.05 * p.im.abs()).collect();
        let tang = TangObserver::new(&model, &sc.h_out, &real, &sc.d_lo, &sc.d_hi, sc.v).unwrap();
        let Ok(io) = IntervalObserver::new(&model, &sc.h_out, &real, &sc.d_lo, &sc.d_hi, sc.v) else {
            return Ok(());
        };
        let (t, i) = (tang.steady_state(), io.steady_state());
        prop_assert!(2.0 * t.y <= i.y * (1.0 + 1e-5), "seed {seed}: {} vs {}", 2.0 * t.y, i.y);
        for j in 0..n {
            prop_assert!(2.0 * t.x[j] <= i.x[j] * (1.0 + 1e-5), "seed {seed}: x[{j}]");
        }
    }
}

#[test]
fn all_random_designs_are_accepted() {
    for seed in 0..200 {
        let n = 2 + (seed % 4) as usize;
        let sc = scenario(seed, n, 1 + (seed % 2) as usize);
        let model = sc.model();
        let obs = TangObserver::new(&model, &sc.h_out, &sc.poles, &sc.d_lo, &sc.d_hi, sc.v)
            .unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        assert!(obs.carry_norm() <= TANG_TAIL_NORM * 1.01);
        assert!(
            obs.allowance_gain() < 1e-6,
            "seed {seed}: {}",
            obs.allowance_gain()
        );
    }
}

/// The gravimeter platform of `examples/auv/gravimeter.toml`: J = 0.2, Kmn = 2, Kmp = 0.6,
/// S = 0.3, Ke = 0.8, Tm = 0.05, Te = 0.005, Ky = 0.2 (`ke_factor` scales Ke).
fn gravimeter(ke_factor: f64) -> (DMatrix<f64>, DVector<f64>, DMatrix<f64>, RowDVector<f64>) {
    let (j, kmn, kmp, s, ke, tm, te, ky) = (0.2, 2.0, 0.6, 0.3, 0.8 * ke_factor, 0.05, 0.005, 0.2);
    (
        dmatrix![
            0.0, 1.0, 0.0, 0.0;
            -kmn / j, -(kmp + s) / j, 0.0, ke / j;
            0.0, 0.0, 0.0, 1.0;
            0.0, 0.0, -1.0 / (tm * te), -1.0 / te
        ],
        dvector![0.0, 0.0, 0.0, ky / (tm * te)],
        dmatrix![1.0, 0.0; 0.0, 0.0; 0.0, 1.0; 0.0, 0.0],
        RowDVector::from_row_slice(&[1.0, 0.0, 0.0, 0.0]),
    )
}

const GRAV_STEP: f64 = 0.01;
const GRAV_POLES: [f64; 4] = [-5.0, -20.0, -60.0, -200.0];
const GRAV_V: f64 = 1.5e-4;

fn gravimeter_bounds() -> (DVector<f64>, DVector<f64>) {
    (dvector![-0.011, -0.006], dvector![0.011, 0.006])
}

/// The example's sea-heaving disturbances (amplitudes summing to the bounds).
fn heave() -> Vec<Harmonics> {
    let tau = std::f64::consts::TAU;
    vec![
        Harmonics {
            offset: 0.0,
            terms: vec![
                (0.006, tau / 8.0, 0.3),
                (0.003, tau / 5.0, 1.1),
                (0.002, tau / 14.0, 2.5),
            ],
        },
        Harmonics {
            offset: 0.0,
            terms: vec![(0.004, tau / 6.0, 0.7), (0.002, tau / 11.0, 4.0)],
        },
    ]
}

fn gravimeter_model(
    ke_factor: f64,
) -> (
    Discrete,
    DMatrix<f64>,
    DVector<f64>,
    DMatrix<f64>,
    RowDVector<f64>,
) {
    let (f, g, e, h) = gravimeter(ke_factor);
    (discretise(&f, &g, &e, GRAV_STEP).unwrap(), f, g, e, h)
}

#[test]
fn gravimeter_containment_and_comparison() {
    let (model, f, g, e, h) = gravimeter_model(1.0);
    let (d_lo, d_hi) = gravimeter_bounds();
    let mut obs = TangObserver::new(&model, &h, &GRAV_POLES, &d_lo, &d_hi, GRAV_V).unwrap();
    let io = IntervalObserver::new(&model, &h, &GRAV_POLES, &d_lo, &d_hi, GRAV_V).unwrap();
    let tang_half = obs.steady_state().y;
    let io_half = io.steady_state().y / 2.0;
    println!(
        "gravimeter, poles {GRAV_POLES:?}: steady-state output half-width Tang {tang_half:.6e}, \
         interval observer {io_half:.6e} (ratio {:.4}); horizon K = {}",
        tang_half / io_half,
        obs.horizon()
    );
    assert!(tang_half < io_half);

    let x_lo0 = dvector![-0.005, -0.005, -0.05, -0.05];
    let x_hi0 = -&x_lo0;
    obs.reset(&x_lo0, &x_hi0).unwrap();
    let mut rng = TestRng::new(17);
    let x0 = dvector![0.004, -0.003, 0.03, -0.04];
    let mut plant = TruePlant::new(&f, &g, &e, heave(), &x0);
    let mut max_ratio = 0.0_f64;
    simulate(
        &mut obs,
        &mut plant,
        GRAV_STEP,
        50,
        6000,
        |k, obs, x| {
            check_contained("x", x, obs.bounds(), || format!("step {k}"))?;
            let t = k as f64 * GRAV_STEP;
            let u = 0.5 * (std::f64::consts::TAU * 0.1 * t).sin();
            let y = x[0] + rng.uniform(-GRAV_V, GRAV_V);
            Ok((u, y))
        },
        |k, y, verdict| {
            prop_assert!(verdict.consistent, "step {k}");
            if k > 1000 {
                let centre = 0.5 * (verdict.y_lo + verdict.y_hi);
                max_ratio = max_ratio.max((y - centre).abs() / (0.5 * (verdict.y_hi - verdict.y_lo)));
            }
            Ok(())
        },
    )
    .unwrap();
    assert!(obs.consistent());
    println!("largest |y − centre| / half-width after 10 s: {max_ratio:.3}");
    // After the transient, the bounds are the steady state.
    let ss = obs.steady_state();
    let (lo, hi) = obs.bounds();
    let half = (hi - lo) / 2.0;
    assert!((&half - &ss.x).amax() <= 1e-6 * ss.x.amax(), "{half} vs {}", ss.x);
    let (ylo, yhi) = obs.output_bounds();
    assert!(((yhi - ylo) / 2.0 - ss.y).abs() <= 1e-6 * ss.y);
}

/// Runs the gravimeter observer (nominal model) against a plant with `ke_factor · K_e`, the heave
/// disturbances, noise and a 0.5 V input; returns the first inconsistent step, if any.
fn first_inconsistency(ke_factor: f64) -> Option<usize> {
    let (model, _, _, _, h) = gravimeter_model(1.0);
    let (_, f_plant, g, e, _) = gravimeter_model(ke_factor);
    let (d_lo, d_hi) = gravimeter_bounds();
    let mut obs = TangObserver::new(&model, &h, &GRAV_POLES, &d_lo, &d_hi, GRAV_V).unwrap();
    obs.reset(
        &dvector![-0.005, -0.005, -0.05, -0.05],
        &dvector![0.005, 0.005, 0.05, 0.05],
    )
    .unwrap();
    let mut plant = TruePlant::new(&f_plant, &g, &e, heave(), &dvector![0.0, 0.0, 0.0, 0.0]);
    let mut rng = TestRng::new(3);
    let first = first_inconsistent(&mut obs, &mut plant, GRAV_STEP, 50, 6000, |k, x| {
        let y = x[0] + rng.uniform(-GRAV_V, GRAV_V);
        let u = 0.5 * (std::f64::consts::TAU * 0.1 * k as f64 * GRAV_STEP).sin();
        (u, y)
    });
    assert_eq!(first.is_none(), obs.consistent());
    first
}

/// A wrong model is exposed: observer built on K_e, plant with 1.5 K_e; the same run with the
/// nominal plant stays consistent.
#[test]
fn faulty_plant_becomes_inconsistent() {
    let faulty = first_inconsistency(1.5);
    println!("K_e +50 %: first inconsistent measurement at step {faulty:?}");
    assert!(faulty.is_some(), "a 50 % fault of K_e went unnoticed");
    assert_eq!(first_inconsistency(1.0), None);
}

/// Brute-force sums `Σ_{j<J} (|M^j| r_w + |M^j L| V)` and `Σ_{j<J} (|H M^j| r_w + |H M^j L| V)`.
fn brute_sums(
    model: &Discrete,
    h: &RowDVector<f64>,
    obs: &TangObserver,
    v: f64,
    terms: usize,
) -> (DVector<f64>, f64) {
    let n = model.n();
    let m = &model.a - obs.gain() * h;
    let (_, r_w) = obs.disturbance_box();
    let mut p = DMatrix::<f64>::identity(n, n);
    let mut d = DVector::zeros(n);
    let mut s = 0.0;
    for _ in 0..terms {
        let pl = &p * obs.gain();
        d += p.abs() * r_w + pl.abs() * v;
        s += (h * &p).abs().dot(&r_w.transpose()) + (h * &pl)[0].abs() * v;
        p = &m * &p;
    }
    (d, s)
}

#[test]
fn tail_bound_is_an_upper_bound_and_close() {
    let (model, _, _, _, h) = gravimeter_model(1.0);
    let (d_lo, d_hi) = gravimeter_bounds();
    let mut cases = vec![(
        model.clone(),
        h.clone(),
        GRAV_POLES
            .iter()
            .map(|&p| Complex::new(p, 0.0))
            .collect::<Vec<_>>(),
        d_lo,
        d_hi,
        GRAV_V,
    )];
    for seed in 0..12 {
        let sc = scenario(seed, 2 + (seed % 4) as usize, 1 + (seed % 2) as usize);
        let model = sc.model();
        cases.push((model, sc.h_out, sc.poles, sc.d_lo, sc.d_hi, sc.v));
    }
    for (index, (model, h, poles, d_lo, d_hi, v)) in cases.iter().enumerate() {
        let obs = TangObserver::new(model, h, poles, d_lo, d_hi, *v).unwrap();
        let k = obs.horizon();
        let (d_brute, s_brute) = brute_sums(model, h, &obs, *v, 20 * k);
        let ss = obs.steady_state();
        let sigma_inf = ss.y - v;
        assert!(
            sigma_inf >= s_brute,
            "case {index}: σ_∞ {sigma_inf} < brute force {s_brute}"
        );
        assert!(
            sigma_inf <= s_brute * (1.0 + 1e-5),
            "case {index}: σ_∞ {sigma_inf} vs brute force {s_brute}"
        );
        for i in 0..model.n() {
            assert!(ss.x[i] >= d_brute[i], "case {index}: ρ_∞[{i}]");
            assert!(
                ss.x[i] <= d_brute[i] * (1.0 + 1e-5),
                "case {index}: ρ_∞[{i}] {} vs {}",
                ss.x[i],
                d_brute[i]
            );
        }
        // The stored partial sums are upper bounds too, and S_k ≤ S_∞.
        for kk in [1, k / 3, k - 1] {
            let (_, s_k) = brute_sums(model, h, &obs, *v, kk);
            assert!(
                obs.output_sum(kk) >= s_k && obs.output_sum(kk) <= s_k * (1.0 + 1e-9) + 1e-300,
                "case {index}, k = {kk}"
            );
            assert!(obs.output_sum(kk) <= obs.output_sum(k));
        }
        if index == 0 {
            println!(
                "gravimeter: K = {k}, σ_∞ = {sigma_inf:.9e}, brute force (20 K terms) {s_brute:.9e}, relative excess {:.2e}",
                sigma_inf / s_brute - 1.0
            );
        }
    }
}

/// An adversarial scalar case in which the true state rides exactly on the upper bound: the
/// disturbance at its upper bound, the noise at its lower bound, the state at the top of its box,
/// at the equilibrium `D / a`. Then `e_k` equals the bound for every k, so the test checks that the
/// rounding allowances keep the bound valid while adding almost nothing.
#[test]
fn tight_scalar_case_is_contained_and_exact() {
    // A tiny tail tolerance: from the horizon on, the bound uses S_∞ ≥ S_k.
    let opts = TangOptions::default().with_horizon_tol(1e-14);
    check_tight_scalar(|model, h, lam, d, v| {
        TangObserver::with_options(model, h, &[lam], &dvector![-d], &dvector![d], v, &opts).unwrap()
    });
}

#[test]
fn check_happens_before_update() {
    // Scalar plant x' = −x, observer pole −2: after reset to [−1, 1] the first interval is
    // [−1 − V, 1 + V] regardless of the measurement.
    let model = discretise(&dmatrix![-1.0], &dvector![0.0], &dmatrix![1.0], 0.1).unwrap();
    let h = RowDVector::from_row_slice(&[1.0]);
    let mut obs = TangObserver::new(&model, &h, &[-2.0], &dvector![0.0], &dvector![0.0], 0.1).unwrap();
    obs.reset(&dvector![-1.0], &dvector![1.0]).unwrap();
    let c = obs.step(0.0, 1.05).unwrap();
    assert!(c.consistent);
    assert!((c.y_lo + 1.1).abs() < 1e-12 && (c.y_hi - 1.1).abs() < 1e-12);
    let mut obs2 = obs.clone();
    obs2.reset(&dvector![-1.0], &dvector![1.0]).unwrap();
    let c2 = obs2.step(0.0, 1.2).unwrap();
    assert!(!c2.consistent && !obs2.consistent());
    assert_eq!(obs2.steps(), 1);
    // The update used y = 1.2: x̂_1 = A·0 + L·1.2.
    assert!((obs2.estimate()[0] - obs2.gain()[0] * 1.2).abs() < 1e-15);
}

#[test]
fn errors_on_bad_designs() {
    let model = discretise(
        &dmatrix![0.0, 1.0; -2.0, -3.0],
        &dvector![0.0, 1.0],
        &dmatrix![0.0; 1.0],
        0.1,
    )
    .unwrap();
    let h = RowDVector::from_row_slice(&[1.0, 0.0]);
    let (lo, hi) = (dvector![-0.1], dvector![0.1]);
    // Complex and repeated poles are fine here.
    let complex = [Complex::new(-3.0, 1.0), Complex::new(-3.0, -1.0)];
    assert!(TangObserver::new(&model, &h, &complex, &lo, &hi, 0.01).is_ok());
    assert!(TangObserver::new(&model, &h, &[-3.0, -3.0], &lo, &hi, 0.01).is_ok());
    assert!(matches!(
        TangObserver::new(&model, &h, &[-3.0, 0.0], &lo, &hi, 0.01),
        Err(DesignError::NonNegativePole { index: 1, .. })
    ));
    let unstable = [Complex::new(0.5, 1.0), Complex::new(0.5, -1.0)];
    assert!(matches!(
        TangObserver::new(&model, &h, &unstable, &lo, &hi, 0.01),
        Err(DesignError::NonNegativePole { index: 0, .. })
    ));
    assert!(matches!(
        TangObserver::new(
            &model,
            &h,
            &[Complex::new(-3.0, 1.0), Complex::new(-4.0, 0.0)],
            &lo,
            &hi,
            0.01
        ),
        Err(DesignError::Placement(PlacementError::UnpairedComplexPole { .. }))
    ));
    assert!(matches!(
        TangObserver::new(&model, &h, &[-3.0], &lo, &hi, 0.01),
        Err(DesignError::PoleCount {
            expected: 2,
            found: 1
        })
    ));
    assert!(matches!(
        TangObserver::new(&model, &h, &[-3.0, f64::NAN], &lo, &hi, 0.01),
        Err(DesignError::NonFinite { what: "poles" })
    ));
    assert!(matches!(
        TangObserver::new(&model, &h, &[-3.0, -4.0], &hi, &lo, 0.01),
        Err(DesignError::Discretise(_))
    ));
    assert!(matches!(
        TangObserver::new(&model, &h, &[-3.0, -4.0], &lo, &hi, -1.0),
        Err(DesignError::BadBound { what: "V", .. })
    ));
    assert!(matches!(
        TangObserver::new(
            &model,
            &RowDVector::from_row_slice(&[0.0, 0.0]),
            &[-3.0, -4.0],
            &lo,
            &hi,
            0.1
        ),
        Err(DesignError::Placement(PlacementError::NotObservable {
            rank: 0,
            n: 2
        }))
    ));
    assert!(matches!(
        TangObserver::new(
            &model,
            &RowDVector::from_row_slice(&[1.0]),
            &[-3.0, -4.0],
            &lo,
            &hi,
            0.1
        ),
        Err(DesignError::Shape { what: "H", .. })
    ));
    for bad in [
        TangOptions::default().with_horizon_tol(0.0),
        TangOptions::default().with_horizon_tol(1.0),
        TangOptions::default().with_max_horizon(0),
        TangOptions::default().with_model_rel_error(-1.0),
    ] {
        assert!(matches!(
            TangObserver::with_options(&model, &h, &[-3.0, -4.0], &lo, &hi, 0.01, &bad),
            Err(DesignError::BadBound { .. })
        ));
    }
    let short = TangOptions::default().with_max_horizon(20);
    match TangObserver::with_options(&model, &h, &[-1.5, -2.5], &lo, &hi, 0.01, &short) {
        Err(DesignError::HorizonTooLong { max: 20, norm }) => assert!(norm > TANG_TAIL_NORM),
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
        TangObserver::new(&model, &h, &[-3.0, -4.0], &dvector![-0.1], &dvector![0.1], 0.01).unwrap();
    obs.reset(&dvector![-1.0, -1.0], &dvector![1.0, 1.0]).unwrap();
    obs.step(0.0, 0.1).unwrap();
    let before = (
        obs.bounds().0.clone(),
        obs.bounds().1.clone(),
        obs.output_bounds(),
    );
    assert!(obs.step(f64::NAN, 0.0).is_err());
    assert!(obs.step(0.0, f64::INFINITY).is_err());
    assert!(obs.reset(&dvector![1.0, -1.0], &dvector![0.0, 1.0]).is_err());
    assert!(obs.reset(&dvector![-1.0], &dvector![1.0]).is_err());
    assert!(
        obs.reset(&dvector![-f64::MAX, 0.0], &dvector![f64::MAX, 0.0])
            .is_err()
    );
    assert!(obs.intersect(&dvector![0.0], &dvector![1.0]).is_err());
    assert_eq!(
        (
            obs.bounds().0.clone(),
            obs.bounds().1.clone(),
            obs.output_bounds()
        ),
        before
    );
    assert_eq!(obs.steps(), 1);
    assert!(obs.consistent());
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
        TangObserver::new(&model, &h, &[-3.0, -4.0], &dvector![-0.1], &dvector![0.1], 0.01).unwrap();
    obs.reset(&dvector![-1.0, -1.0], &dvector![1.0, 1.0]).unwrap();
    obs.step(0.0, 0.0).unwrap();
    // A box containing the current one changes nothing.
    let before = (obs.bounds().0.clone(), obs.bounds().1.clone());
    assert!(
        obs.intersect(&dvector![-10.0, -10.0], &dvector![10.0, 10.0])
            .unwrap()
    );
    assert_eq!((obs.bounds().0.clone(), obs.bounds().1.clone()), before);
    let w_before = obs.bounds().1 - obs.bounds().0;
    assert!(obs.intersect(&dvector![-0.1, -0.1], &dvector![0.1, 0.1]).unwrap());
    let w_after = obs.bounds().1 - obs.bounds().0;
    assert!(w_after.iter().zip(w_before.iter()).all(|(a, b)| a <= b));
    assert!(w_after.amax() <= 0.2 * (1.0 + 1e-12));
    assert!(obs.bounds().0[0] >= -0.1 * (1.0 + 1e-12) && obs.bounds().1[1] <= 0.1 * (1.0 + 1e-12));
    assert!(obs.consistent());
    // The recursion restarted from the intersection: the state at 0 stays consistent.
    for _ in 0..50 {
        assert!(obs.step(0.0, 0.0).unwrap().consistent);
    }
    let steps = obs.steps();
    assert!(!obs.intersect(&dvector![5.0, 5.0], &dvector![6.0, 6.0]).unwrap());
    assert!(!obs.consistent());
    assert_eq!(obs.steps(), steps);
}

/// Both observers can sit in one bank.
#[test]
fn tang_observer_is_a_bounding_observer() {
    let model = discretise(
        &dmatrix![0.0, 1.0; -2.0, -3.0],
        &dvector![0.0, 1.0],
        &dmatrix![0.0; 1.0],
        0.1,
    )
    .unwrap();
    let h = RowDVector::from_row_slice(&[1.0, 0.0]);
    let (lo, hi) = (dvector![-0.1], dvector![0.1]);
    let mut bank: Vec<Box<dyn BoundingObserver>> = vec![
        Box::new(IntervalObserver::new(&model, &h, &[-3.0, -4.0], &lo, &hi, 0.01).unwrap()),
        Box::new(TangObserver::new(&model, &h, &[-3.0, -4.0], &lo, &hi, 0.01).unwrap()),
    ];
    for obs in &mut bank {
        obs.reset(&dvector![-1.0, -1.0], &dvector![1.0, 1.0]).unwrap();
        assert!(obs.step(0.0, 0.0).unwrap().consistent);
        let (lo, hi) = obs.output_bounds();
        assert!(lo <= 0.0 && 0.0 <= hi);
        assert_eq!(obs.n(), 2);
    }
}
