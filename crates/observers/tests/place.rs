//! Pole placement and the rank tests: random problems, both routes, every error.

mod common;

use common::{TestRng, random_stable};
use dyndiag_observers::{
    Complex, PlacementError, PlacementOptions, RankError, Route, controllability_rank, is_controllable,
    is_observable, observability_matrix, observability_rank, place_observer, place_observer_with,
};
use nalgebra::{DMatrix, RowDVector, dmatrix, dvector};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// Random poles: real ones spread over [-8, -0.5], or with one complex pair.
fn random_poles(rng: &mut TestRng, n: usize, complex: bool, discrete: bool) -> Vec<Complex<f64>> {
    let mut poles: Vec<Complex<f64>> = Vec::new();
    let mut lam = -rng.uniform(0.5, 1.0);
    for _ in 0..n {
        poles.push(Complex::new(lam, 0.0));
        lam -= rng.uniform(0.5, 1.5);
    }
    if complex && n >= 2 {
        let (a, b) = (-rng.uniform(0.5, 3.0), rng.uniform(0.3, 2.0));
        poles[0] = Complex::new(a, b);
        poles[1] = Complex::new(a, -b);
    }
    if discrete {
        let h = 0.1;
        for p in &mut poles {
            let r = (p.re * h).exp();
            *p = Complex::new(r * (p.im * h).cos(), r * (p.im * h).sin());
        }
    }
    poles
}

/// Independent check: `det(A_cl − λ I)` relative to `Π σ_i(A_cl − λ I)`-free scaling, via the
/// smallest singular value of `A_cl − λ I` (complex, in real 2n × 2n form).
fn sigma_min_shifted(a_cl: &DMatrix<f64>, lambda: Complex<f64>) -> f64 {
    let n = a_cl.nrows();
    let mut m = DMatrix::zeros(2 * n, 2 * n);
    for i in 0..n {
        for j in 0..n {
            m[(i, j)] = a_cl[(i, j)];
            m[(n + i, n + j)] = a_cl[(i, j)];
        }
        m[(i, i)] -= lambda.re;
        m[(n + i, n + i)] -= lambda.re;
        m[(i, n + i)] = lambda.im;
        m[(n + i, i)] = -lambda.im;
    }
    m.svd(false, false).singular_values.min()
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 300,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x91ace),
        ..ProptestConfig::default()
    })]

    /// For random observable pairs and poles, the gain places the poles: each pole makes
    /// `A − L H − λ I` numerically singular, and both routes (when applicable) give the same gain.
    #[test]
    fn places_random_poles(seed in any::<u64>(), n in 1usize..=5, complex in any::<bool>(), discrete in any::<bool>()) {
        let mut rng = TestRng::new(seed);
        let a = random_stable(&mut rng, n, 0.2, 4.0);
        let a = if discrete { (a * 0.1).exp() } else { a };
        let h = rng.row(n, -1.0, 1.0) + RowDVector::from_fn(n, |_, j| if j == 0 { 0.5 } else { 0.0 });
        let poles = random_poles(&mut rng, n, complex, discrete);
        let p = place_observer_with(&a, &h, &poles, &PlacementOptions::default()).unwrap();
        prop_assert!(p.max_rel_error <= 1e-6);
        prop_assert_eq!(p.eigenvalues.len(), n);
        let a_cl = &a - &p.gain * &h;
        let scale = a_cl.norm();
        for &lam in &poles {
            let s = sigma_min_shifted(&a_cl, lam);
            prop_assert!(s <= 1e-7 * scale.max(lam.norm()), "σ_min(A_cl − {lam} I) = {s:e}");
        }
        let ack = place_observer_with(&a, &h, &poles, &PlacementOptions::default().with_route(Route::Ackermann)).unwrap();
        let syl = place_observer_with(&a, &h, &poles, &PlacementOptions::default().with_route(Route::Sylvester)).unwrap();
        let gnorm = p.gain.norm().max(1e-12);
        prop_assert!((&ack.gain - &p.gain).norm() <= 1e-6 * gnorm);
        prop_assert!((&syl.gain - &p.gain).norm() <= 1e-6 * gnorm);
        prop_assert_eq!(ack.route, Route::Ackermann);
        prop_assert_eq!(syl.route, Route::Sylvester);
    }
}

#[test]
fn textbook_gain_and_route_choice() {
    let a = dmatrix![0.0, 1.0; -2.0, -3.0];
    let h = RowDVector::from_row_slice(&[1.0, 0.0]);
    let p = place_observer_with(&a, &h, &[-5.0, -6.0], &PlacementOptions::default()).unwrap();
    assert!((p.gain[0] - 8.0).abs() < 1e-12 && (p.gain[1] - 4.0).abs() < 1e-12);
    // Here O = I, cond 1: Ackermann is the better-conditioned route.
    assert_eq!(p.route, Route::Ackermann);
    assert!((p.cond - 1.0).abs() < 1e-12);
}

#[test]
fn gravimeter_prefers_sylvester() {
    let a = dmatrix![0.0, 1.0, 0.0, 0.0; -4.0, -2.0, 0.0, 1.6; 0.0, 0.0, 0.0, 1.0; 0.0, 0.0, -4000.0, -200.0];
    let h = RowDVector::from_row_slice(&[1.0, 0.0, 0.0, 0.0]);
    let poles = [-5.0, -8.0, -12.0, -300.0];
    let p = place_observer_with(&a, &h, &poles, &PlacementOptions::default()).unwrap();
    let ack = place_observer_with(
        &a,
        &h,
        &poles,
        &PlacementOptions::default().with_route(Route::Ackermann),
    )
    .unwrap();
    assert!(p.cond <= ack.cond);
    assert!(p.max_rel_error < 1e-9);
    assert!((&p.gain - &ack.gain).norm() <= 1e-8 * p.gain.norm());
}

#[test]
fn repeated_poles_use_ackermann() {
    let a = dmatrix![0.0, 1.0; -2.0, -3.0];
    let h = RowDVector::from_row_slice(&[1.0, 0.0]);
    let p = place_observer_with(&a, &h, &[-4.0, -4.0], &PlacementOptions::default()).unwrap();
    assert_eq!(p.route, Route::Ackermann);
    assert!((p.gain[0] - 5.0).abs() < 1e-12 && (p.gain[1] + 1.0).abs() < 1e-12);
    assert!(matches!(
        place_observer_with(
            &a,
            &h,
            &[-4.0, -4.0],
            &PlacementOptions::default().with_route(Route::Sylvester)
        ),
        Err(PlacementError::RepeatedPole {
            route: Route::Sylvester,
            first: 0,
            second: 1
        })
    ));
    // A triple pole (Jordan block of size 3) passes with the multiplicity-adjusted tolerance.
    let a3 = dmatrix![0.0, 1.0, 0.0; 0.0, 0.0, 1.0; -1.0, -2.0, -3.0];
    let h3 = RowDVector::from_row_slice(&[1.0, 0.0, 0.0]);
    assert!(place_observer(&a3, &h3, &[-2.0, -2.0, -2.0]).is_ok());
}

#[test]
fn pole_at_an_eigenvalue() {
    let a = dmatrix![-1.0, 0.0; 1.0, -2.0];
    let h = RowDVector::from_row_slice(&[0.0, 1.0]);
    // −2 is an eigenvalue of A: Sylvester does not apply, Ackermann does.
    assert!(matches!(
        place_observer_with(
            &a,
            &h,
            &[-2.0, -5.0],
            &PlacementOptions::default().with_route(Route::Sylvester)
        ),
        Err(PlacementError::PoleIsEigenvalue { index: 0, .. })
    ));
    let p = place_observer_with(&a, &h, &[-2.0, -5.0], &PlacementOptions::default()).unwrap();
    assert_eq!(p.route, Route::Ackermann);
}

#[test]
fn placement_errors() {
    let a = dmatrix![0.0, 1.0; -2.0, -3.0];
    let h = RowDVector::from_row_slice(&[1.0, 0.0]);
    assert_eq!(
        place_observer(&a, &h, &[-1.0]),
        Err(PlacementError::PoleCount {
            expected: 2,
            found: 1
        })
    );
    assert!(matches!(
        place_observer(&a, &h, &[Complex::new(-1.0, 1.0), Complex::new(-2.0, 0.0)]),
        Err(PlacementError::UnpairedComplexPole { index: 0, .. })
    ));
    assert_eq!(
        place_observer(&a, &h, &[-1.0, f64::NAN]),
        Err(PlacementError::NonFinitePole { index: 1 })
    );
    assert!(matches!(
        place_observer(&a, &RowDVector::from_row_slice(&[0.0, 0.0]), &[-1.0, -2.0]),
        Err(PlacementError::NotObservable { rank: 0, n: 2 })
    ));
    let unobservable = dmatrix![-1.0, 0.0; 0.0, -2.0];
    assert!(matches!(
        place_observer(&unobservable, &h, &[-3.0, -4.0]),
        Err(PlacementError::NotObservable { rank: 1, n: 2 })
    ));
    assert!(matches!(
        place_observer(&a, &RowDVector::from_row_slice(&[1.0]), &[-1.0, -2.0]),
        Err(PlacementError::Shape { what: "H", .. })
    ));
    assert!(matches!(
        place_observer(&DMatrix::zeros(2, 3), &h, &[-1.0, -2.0]),
        Err(PlacementError::Shape { what: "A", .. })
    ));
    assert_eq!(
        place_observer(&DMatrix::zeros(0, 0), &RowDVector::zeros(0), &[] as &[f64]),
        Err(PlacementError::Empty)
    );
    let mut bad = a.clone();
    bad[(1, 1)] = f64::INFINITY;
    assert_eq!(
        place_observer(&bad, &h, &[-1.0, -2.0]),
        Err(PlacementError::NonFinite { what: "A" })
    );
    assert_eq!(
        place_observer_with(&a, &h, &[-1.0, -2.0], &PlacementOptions::default().with_tol(0.0)),
        Err(PlacementError::BadTolerance(0.0))
    );
}

#[test]
fn inaccurate_is_reported_for_a_hopeless_problem() {
    // A 5-state chain with poles far from A's scale and a huge spread: Ackermann and Sylvester
    // both lose many digits; a tolerance of 1e-15 cannot be met.
    let a = dmatrix![
        0.0, 1.0, 0.0, 0.0, 0.0;
        0.0, 0.0, 1.0, 0.0, 0.0;
        0.0, 0.0, 0.0, 1.0, 0.0;
        0.0, 0.0, 0.0, 0.0, 1.0;
        -1.0, -5.0, -10.0, -10.0, -5.0
    ];
    let h = RowDVector::from_row_slice(&[1.0, 0.0, 0.0, 0.0, 0.0]);
    let poles = [-1e-3, -1.0, -1e2, -1e4, -1e6];
    let err = place_observer_with(&a, &h, &poles, &PlacementOptions::default().with_tol(1e-15)).unwrap_err();
    assert!(
        matches!(err, PlacementError::Inaccurate { tol, .. } if tol == 1e-15),
        "{err:?}"
    );
}

#[test]
fn rank_tests() {
    let f = dmatrix![0.0, 1.0, 0.0, 0.0; -4.0, -2.0, 0.0, 1.6; 0.0, 0.0, 0.0, 1.0; 0.0, 0.0, -4000.0, -200.0];
    let h = RowDVector::from_row_slice(&[1.0, 0.0, 0.0, 0.0]);
    let g = dvector![0.0, 0.0, 0.0, 4000.0];
    assert!(is_observable(&f, &h).unwrap());
    assert!(is_controllable(&f, &g).unwrap());
    let mut f0 = f.clone();
    f0[(1, 3)] = 0.0;
    assert_eq!(observability_rank(&f0, &h, 1e-12).unwrap(), 2);
    assert_eq!(controllability_rank(&f0, &g, 1e-12).unwrap(), 2);
    assert!(matches!(
        observability_rank(&f, &h, -1.0),
        Err(RankError::BadTolerance(_))
    ));
    assert!(matches!(
        observability_rank(&f, &h, f64::NAN),
        Err(RankError::BadTolerance(_))
    ));
    assert_eq!(
        is_observable(&DMatrix::zeros(0, 0), &RowDVector::zeros(0)),
        Err(RankError::Empty)
    );
    assert!(matches!(
        is_observable(&f, &RowDVector::zeros(3)),
        Err(RankError::Shape { what: "H", .. })
    ));
    assert!(matches!(
        is_controllable(&f, &dvector![1.0]),
        Err(RankError::Shape { what: "G", .. })
    ));
    let mut bad = f.clone();
    bad[(0, 0)] = f64::NAN;
    assert_eq!(is_observable(&bad, &h), Err(RankError::NonFinite { what: "F" }));
    // Powers that overflow are reported, not propagated.
    let huge = DMatrix::from_diagonal_element(3, 3, 1e200);
    assert!(matches!(
        observability_matrix(&huge, &RowDVector::from_row_slice(&[1.0, 1.0, 1.0])),
        Err(RankError::NonFinite { .. })
    ));
}
