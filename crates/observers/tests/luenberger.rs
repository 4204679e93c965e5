//! The Luenberger observer: error dynamics, residuals, reset, bad input.

mod common;

use common::{TestRng, random_stable};
use dyndiag_observers::{Complex, DesignError, LuenbergerObserver, PointObserver, discretise};
use nalgebra::{DVector, RowDVector, dmatrix, dvector};

#[test]
fn error_follows_closed_loop_dynamics() {
    // Noise- and disturbance-free sampled plant: e_{k+1} = (A − L H) e_k exactly.
    let mut rng = TestRng::new(11);
    for n in 1..=5 {
        let f = random_stable(&mut rng, n, 0.2, 3.0);
        let g = rng.vector(n, -1.0, 1.0);
        let model = discretise(&f, &g, &nalgebra::DMatrix::zeros(n, 0), 0.1).unwrap();
        let h = rng.row(n, -1.0, 1.0) + RowDVector::from_fn(n, |_, j| if j == 0 { 0.5 } else { 0.0 });
        let poles: Vec<f64> = (0..n).map(|i| -1.0 - i as f64).collect();
        let mut obs = LuenbergerObserver::new(&model, &h, &poles).unwrap();
        let a_cl = &model.a - obs.gain() * &h;
        let mut x = rng.vector(n, -1.0, 1.0);
        let mut e = x.clone() - obs.estimate();
        for k in 0..200 {
            let u = (0.3 * k as f64).sin();
            let y = (&h * &x)[0];
            let r = obs.step(u, y).unwrap();
            assert!((r - (&h * &e)[0]).abs() <= 1e-9 * (1.0 + e.norm()));
            x = &model.a * &x + &model.b * u;
            e = &a_cl * &e;
            assert!((&x - obs.estimate() - &e).norm() <= 1e-9 * (1.0 + x.norm()));
        }
        // Slowest pole −1: after 200 steps of 0.1 s, e^{−20} of the initial error.
        assert!(e.norm() < 1e-6);
        let placement = obs.placement().unwrap();
        assert!(placement.max_rel_error < 1e-6);
    }
}

#[test]
fn residual_is_zero_from_the_true_state() {
    let model = discretise(
        &dmatrix![0.0, 1.0; -4.0, -0.4],
        &dvector![0.0, 1.0],
        &dmatrix![0.0; 1.0],
        0.05,
    )
    .unwrap();
    let h = RowDVector::from_row_slice(&[1.0, 0.0]);
    let poles = [Complex::new(-3.0, 2.0), Complex::new(-3.0, -2.0)];
    let mut obs = LuenbergerObserver::new(&model, &h, &poles).unwrap();
    let mut x = dvector![0.3, -0.2];
    obs.reset(&x).unwrap();
    for k in 0..100 {
        let u = if k % 20 < 10 { 1.0 } else { -1.0 };
        let r = obs.step(u, x[0]).unwrap();
        assert!(r.abs() < 1e-12, "step {k}: residual {r}");
        x = &model.a * &x + &model.b * u;
    }
}

#[test]
fn bad_input_leaves_state_unchanged() {
    let model = discretise(
        &dmatrix![-1.0, 0.0; 1.0, -2.0],
        &dvector![1.0, 0.0],
        &dmatrix![1.0; 0.0],
        0.1,
    )
    .unwrap();
    let h = RowDVector::from_row_slice(&[0.0, 1.0]);
    let mut obs = LuenbergerObserver::new(&model, &h, &[-3.0, -4.0]).unwrap();
    obs.step(1.0, 2.0).unwrap();
    let before = obs.estimate().clone();
    assert!(obs.step(f64::NAN, 0.0).is_err());
    assert!(obs.step(0.0, f64::NEG_INFINITY).is_err());
    assert!(obs.reset(&dvector![1.0]).is_err());
    assert!(obs.reset(&dvector![1.0, f64::NAN]).is_err());
    assert_eq!(obs.estimate(), &before);
}

#[test]
fn design_errors() {
    let model = discretise(
        &dmatrix![-1.0, 0.0; 0.0, -2.0],
        &dvector![1.0, 1.0],
        &dmatrix![1.0; 0.0],
        0.1,
    )
    .unwrap();
    // Decoupled modes seen through one of them only: not observable.
    let h = RowDVector::from_row_slice(&[1.0, 0.0]);
    assert!(matches!(
        LuenbergerObserver::new(&model, &h, &[-3.0, -4.0]),
        Err(DesignError::Placement(_))
    ));
    assert!(matches!(
        LuenbergerObserver::new(&model, &RowDVector::from_row_slice(&[1.0, 1.0]), &[-3.0]),
        Err(DesignError::PoleCount {
            expected: 2,
            found: 1
        })
    ));
    assert!(matches!(
        LuenbergerObserver::new(&model, &RowDVector::from_row_slice(&[1.0]), &[-3.0, -4.0]),
        Err(DesignError::Shape { what: "H", .. })
    ));
    assert!(matches!(
        LuenbergerObserver::from_gain(
            &model,
            &RowDVector::from_row_slice(&[1.0, 1.0]),
            &DVector::from_element(2, f64::NAN)
        ),
        Err(DesignError::NonFinite { what: "L" })
    ));
}
