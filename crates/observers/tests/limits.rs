//! The stored schedules are bounded in memory whatever the run's length: a Kalman filter's
//! time-varying gains and a Tang observer's horizon.

use dyndiag_observers::{
    DesignError, KalmanFilter, MAX_HORIZON_BYTES, MAX_SCHEDULE_BYTES, TangObserver, TangOptions, discretise,
};
use nalgebra::{DMatrix, DVector, RowDVector, dmatrix, dvector};

#[test]
fn a_slowly_converging_gain_schedule_stops_at_its_memory_bound() {
    // A random walk seen through a lot of noise: the Riccati recursion takes about a million steps to
    // settle, far beyond the bound, and the schedule stops at the bound.
    let (a, b, c) = (dmatrix![1.0], dvector![0.0], RowDVector::from_row_slice(&[1.0]));
    let (q, r, p0) = (dmatrix![1e-12], 1.0, dmatrix![1.0]);
    let f = KalmanFilter::with_prior(&a, &b, &c, &q, r, &p0, 100_000_000).unwrap();
    let per_step = 8 + 40;
    assert_eq!(f.schedule_len(), MAX_SCHEDULE_BYTES / per_step);
    // A short run keeps its own, shorter, schedule.
    let f = KalmanFilter::with_prior(&a, &b, &c, &q, r, &p0, 1000).unwrap();
    assert_eq!(f.schedule_len(), 1000);
}

#[test]
fn the_tang_horizon_is_bounded_by_memory_whatever_the_option_says() {
    // An error dynamics that decays very slowly (pole −0.001 at h = 0.01: 10⁻⁵ per step) needs a
    // horizon of about 10⁶ steps; asked for up to 10⁹, the observer stops at the memory bound.
    let f = dmatrix![-1.0];
    let model = discretise(&f, &dvector![1.0], &DMatrix::zeros(1, 0), 0.01).unwrap();
    let h = RowDVector::from_row_slice(&[1.0]);
    let opts = TangOptions::default().with_max_horizon(1_000_000_000);
    let (lo, hi) = (DVector::zeros(0), DVector::zeros(0));
    match TangObserver::with_options(&model, &h, &[-0.001], &lo, &hi, 1e-3, &opts) {
        Err(DesignError::HorizonTooLong { max, .. }) => {
            assert_eq!(max, MAX_HORIZON_BYTES / (8 * (1 + 2 + 1)));
        }
        other => panic!("expected HorizonTooLong, got {other:?}"),
    }
}
