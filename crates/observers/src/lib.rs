//! Observers for functional diagnosis of linear plants
//!
//! ```text
//! ẋ = F x + G u + E d(t),    y = H x + v,    d_lo ≤ d(t) ≤ d_hi,  |v| ≤ V,
//! ```
//!
//! sampled with period `h` and a zero-order hold on `u`. The paper's plants have one input and one
//! output; [`discretise`], [`place_observer`], [`LuenbergerObserver`], [`IntervalObserver`] and
//! [`filter_riccati_outputs`] also take r inputs (`G` n × r) and q outputs (`H` q × n, one noise
//! bound per output), through [`PointObserver::step_vec`] and [`BoundingObserver::step_vec`], and
//! [`KalmanPredictor`] is the Kalman predictor of several outputs; the lanes, [`KalmanFilter`] and
//! [`TangObserver`] take one of each. The crate is numerics only: it works on
//! nalgebra matrices (`DMatrix<f64>`, `DVector<f64>`, `RowDVector<f64>`) and knows nothing of
//! file formats or plant descriptions.
//!
//! * [`discretise`] — exact ZOH model `x_{k+1} = A x_k + B u_k + w_k` and a proven box for the
//!   one-step disturbance `w_k` ([`Discrete::disturbance_box`]);
//! * [`is_observable`], [`is_controllable`] and the Kalman matrices and ranks behind them;
//! * [`place_observer`] — eigenvalue assignment `eig(A − L H) = poles` by Ackermann's formula or
//!   the Sylvester route (with several outputs, rows chosen for a well-conditioned eigenvector
//!   matrix), always verified;
//! * [`LuenbergerObserver`] — predictor-form point observer with residual `r_k = y_k − H x̂_k`
//!   ([`PointObserver`]);
//! * [`IntervalObserver`] — discrete-time interval observer in diagonalising coordinates whose box
//!   is guaranteed to contain the state, with a consistency test of every measurement
//!   ([`BoundingObserver`]);
//! * [`KalmanFilter`] — steady-state Kalman predictor for plants driven by white noise, with the
//!   exact sampled noise covariance ([`van_loan`]) and the filter Riccati equation
//!   ([`filter_riccati`], structure-preserving doubling);
//! * [`TangObserver`] — discrete-time interval observer without positivity conditions: a point
//!   observer whose error is bounded by the interval hull of its reachable set (any stable poles,
//!   never wider than [`IntervalObserver`] for the same poles), with the consistency test of
//!   [`BoundingObserver`];
//! * [`nelder_mead`] — a small deterministic derivative-free minimiser, and [`optimise_poles`] —
//!   the search for real, distinct, negative poles minimising an envelope width
//!   ([`tang_output_halfwidth`], [`interval_output_width`]).
//!
//! Fallible numerics return `Result` with a small error enum per family; bad data (shapes,
//! non-finite values, singular or ill-conditioned designs, unsupported poles) never panics.
//!
//! ```
//! use nalgebra::{dmatrix, dvector, RowDVector};
//! use dyndiag_observers::{discretise, BoundingObserver, IntervalObserver, LuenbergerObserver, PointObserver};
//!
//! let f = dmatrix![0.0, 1.0; -2.0, -3.0];
//! let model = discretise(&f, &dvector![0.0, 1.0], &dmatrix![0.0; 1.0], 0.05).unwrap();
//! let h = RowDVector::from_row_slice(&[1.0, 0.0]);
//! let mut point = LuenbergerObserver::new(&model, &h, &[-5.0, -6.0]).unwrap();
//! let mut interval = IntervalObserver::new(&model, &h, &[-5.0, -6.0], &dvector![-0.1], &dvector![0.1], 0.01).unwrap();
//! interval.reset(&dvector![-1.0, -1.0], &dvector![1.0, 1.0]).unwrap();
//! let r = point.step(1.0, 0.0).unwrap();
//! let verdict = interval.step(1.0, 0.0).unwrap();
//! assert_eq!(r, 0.0);
//! assert!(verdict.consistent);
//! ```

mod checks;
mod dd;
mod discretise;
mod error;
mod harmonic;
mod interval;
mod kalman;
mod kalman_outputs;
mod lanes;
mod luenberger;
mod optimise;
mod place;
mod rank;
mod tang;
mod traits;
mod util;

pub use discretise::{Discrete, DiscretiseOptions, MAX_SCALED_NORM, Majorant, discretise, discretise_with};
pub use error::{DesignError, DiscretiseError, InputError, PlacementError, RankError, Route, SearchError};
pub use harmonic::{HarmonicBound, HarmonicForcing, PHASE_ROUNDING, ProjectedForcing};
pub use interval::{IntervalLanes, IntervalObserver, IntervalOptions, SteadyState};
pub use kalman::{
    COLUMN_CHUNK, KalmanError, KalmanFilter, MAX_SCHEDULE_BYTES, filter_riccati, filter_riccati_outputs,
    riccati_residual, riccati_residual_outputs, van_loan,
};
pub use kalman_outputs::KalmanPredictor;
pub use lanes::{BoundingLanes, LANES, Lanes, LanesConsistency};
pub use luenberger::LuenbergerObserver;
pub use nalgebra::Complex;
pub use optimise::{
    Minimum, NelderMeadOptions, OptimisedPoles, PoleSearchOptions, interval_output_width, nelder_mead,
    optimise_poles, tang_output_halfwidth,
};
pub use place::{DEFAULT_PLACEMENT_TOL, Placement, PlacementOptions, place_observer, place_observer_with};
pub use rank::{
    controllability_matrix, controllability_rank, default_rank_tolerance, is_controllable, is_observable,
    observability_matrix, observability_rank,
};
pub use tang::{MAX_HORIZON_BYTES, TANG_TAIL_NORM, TangLanes, TangObserver, TangOptions, TangSteadyState};
pub use traits::{BoundingObserver, Consistency, PointObserver};
