//! Error types. Each fallible family of operations has its own small enum, so a caller can match on
//! exactly what can go wrong there.

use nalgebra::Complex;
use thiserror::Error;

/// Which pole-placement route produced (or failed to produce) a gain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Route {
    /// Ackermann's formula on the dual pair `(Aᵀ, Hᵀ)`.
    Ackermann,
    /// The Sylvester-equation route `T A − Λ T = M H`, `L = T⁻¹ M`.
    Sylvester,
}

impl std::fmt::Display for Route {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Route::Ackermann => "Ackermann",
            Route::Sylvester => "Sylvester",
        })
    }
}

/// Errors of [`discretise`](crate::discretise()) and [`Discrete::disturbance_box`](crate::Discrete::disturbance_box).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DiscretiseError {
    /// The state dimension is zero.
    #[error("the state dimension is zero")]
    Empty,
    /// An argument has the wrong shape.
    #[error("{what} is {}×{}, expected {}×{}", found.0, found.1, expected.0, expected.1)]
    Shape {
        /// Which argument.
        what: &'static str,
        /// Expected (rows, columns).
        expected: (usize, usize),
        /// Actual (rows, columns).
        found: (usize, usize),
    },
    /// An argument contains NaN or an infinity.
    #[error("{what} contains a non-finite entry")]
    NonFinite {
        /// Which argument.
        what: &'static str,
    },
    /// The sampling period is not finite and positive.
    #[error("the sampling period must be finite and positive, got {0}")]
    BadStep(f64),
    /// The step is so large relative to the dynamics that the exponential could overflow.
    #[error("h·‖|[F G E]|‖₁ = {norm:.3e} exceeds {limit}: the matrix exponential could overflow")]
    StepTooLarge {
        /// `h` times the 1-norm of the augmented matrix's absolute value.
        norm: f64,
        /// The largest accepted value.
        limit: f64,
    },
    /// `subintervals` was zero.
    #[error("the number of subintervals must be at least 1")]
    NoSubintervals,
    /// A disturbance bound has `lo > hi`.
    #[error("disturbance channel {index}: lower bound {lo} exceeds upper bound {hi}")]
    EmptyBound {
        /// Channel index.
        index: usize,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
    /// The computed matrices are not finite.
    #[error("the matrix exponential produced non-finite entries")]
    Overflow,
}

/// Errors of the rank tests ([`is_observable`](crate::is_observable),
/// [`is_controllable`](crate::is_controllable) and their relatives).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RankError {
    /// The state dimension is zero.
    #[error("the state dimension is zero")]
    Empty,
    /// An argument has the wrong shape.
    #[error("{what} is {}×{}, expected {}×{}", found.0, found.1, expected.0, expected.1)]
    Shape {
        /// Which argument.
        what: &'static str,
        /// Expected (rows, columns).
        expected: (usize, usize),
        /// Actual (rows, columns).
        found: (usize, usize),
    },
    /// An argument contains NaN or an infinity, or the Kalman matrix overflowed.
    #[error("{what} contains a non-finite entry")]
    NonFinite {
        /// Which argument.
        what: &'static str,
    },
    /// The tolerance is not finite and non-negative.
    #[error("the rank tolerance must be finite and non-negative, got {0}")]
    BadTolerance(f64),
    /// The singular value decomposition did not converge.
    #[error("the singular value decomposition did not converge")]
    NoConvergence,
}

/// Errors of [`place_observer`](crate::place_observer) and
/// [`place_observer_with`](crate::place_observer_with).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum PlacementError {
    /// The state dimension is zero.
    #[error("the state dimension is zero")]
    Empty,
    /// A route that needs a single output was asked for with several.
    #[error("the {route} route places the poles of a single-output pair; H has {outputs} rows")]
    SeveralOutputs {
        /// The route asked for.
        route: Route,
        /// The number of rows of `H`.
        outputs: usize,
    },
    /// An argument has the wrong shape.
    #[error("{what} is {}×{}, expected {}×{}", found.0, found.1, expected.0, expected.1)]
    Shape {
        /// Which argument.
        what: &'static str,
        /// Expected (rows, columns).
        expected: (usize, usize),
        /// Actual (rows, columns).
        found: (usize, usize),
    },
    /// A matrix argument contains NaN or an infinity.
    #[error("{what} contains a non-finite entry")]
    NonFinite {
        /// Which argument.
        what: &'static str,
    },
    /// The number of poles differs from the state dimension.
    #[error("{found} poles given for a state of dimension {expected}")]
    PoleCount {
        /// The state dimension.
        expected: usize,
        /// The number of poles given.
        found: usize,
    },
    /// A pole is NaN or infinite.
    #[error("pole {index} is not finite")]
    NonFinitePole {
        /// Index in the pole list.
        index: usize,
    },
    /// A complex pole has no conjugate partner: a real gain cannot place it.
    #[error("pole {index} = {pole} has no complex-conjugate partner in the list")]
    UnpairedComplexPole {
        /// Index in the pole list.
        index: usize,
        /// The pole.
        pole: Complex<f64>,
    },
    /// `(A, H)` is not observable (numerical rank of the Kalman matrix below `n`).
    #[error("(A, H) is not observable: the observability matrix has numerical rank {rank} < {n}")]
    NotObservable {
        /// Numerical rank found.
        rank: usize,
        /// State dimension.
        n: usize,
    },
    /// The requested route needs distinct poles (the Sylvester route).
    #[error("the {route} route needs distinct poles; poles {first} and {second} coincide")]
    RepeatedPole {
        /// The route.
        route: Route,
        /// First index.
        first: usize,
        /// Second index.
        second: usize,
    },
    /// A requested pole is (numerically) an eigenvalue of `A`: `A − λI` is singular, so the
    /// Sylvester route does not apply.
    #[error("pole {index} = {pole} is an eigenvalue of A (A − λI is singular)")]
    PoleIsEigenvalue {
        /// Index in the pole list.
        index: usize,
        /// The pole.
        pole: Complex<f64>,
    },
    /// The matrix that the route inverts is numerically singular.
    #[error("the {route} route is numerically singular (condition number {cond:.3e})")]
    Singular {
        /// The route.
        route: Route,
        /// Its condition number.
        cond: f64,
    },
    /// The closed-loop eigenvalues of `A − L H` missed the requested poles.
    #[error(
        "closed-loop eigenvalues off by a relative {max_rel_error:.3e} (tolerance {tol:.1e}) with the {route} route"
    )]
    Inaccurate {
        /// The route whose gain was verified last.
        route: Route,
        /// Largest relative eigenvalue error found.
        max_rel_error: f64,
        /// The tolerance.
        tol: f64,
    },
    /// The tolerance is not finite and positive.
    #[error("the verification tolerance must be finite and positive, got {0}")]
    BadTolerance(f64),
    /// An eigenvalue or singular value iteration did not converge.
    #[error("an eigenvalue or singular value iteration did not converge")]
    NoConvergence,
}

/// Errors of observer construction ([`LuenbergerObserver::new`](crate::LuenbergerObserver::new),
/// [`IntervalObserver::new`](crate::IntervalObserver::new) and their relatives).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DesignError {
    /// The gain could not be placed.
    #[error(transparent)]
    Placement(#[from] PlacementError),
    /// The disturbance box could not be formed.
    #[error(transparent)]
    Discretise(#[from] DiscretiseError),
    /// An argument has the wrong shape.
    #[error("{what} is {}×{}, expected {}×{}", found.0, found.1, expected.0, expected.1)]
    Shape {
        /// Which argument.
        what: &'static str,
        /// Expected (rows, columns).
        expected: (usize, usize),
        /// Actual (rows, columns).
        found: (usize, usize),
    },
    /// An argument contains NaN or an infinity.
    #[error("{what} contains a non-finite entry")]
    NonFinite {
        /// Which argument.
        what: &'static str,
    },
    /// The number of poles differs from the state dimension.
    #[error("{found} poles given for a state of dimension {expected}")]
    PoleCount {
        /// The state dimension.
        expected: usize,
        /// The number of poles given.
        found: usize,
    },
    /// The interval observer needs real poles.
    #[error("pole {index} = {pole} is complex; the interval observer needs real poles")]
    ComplexPole {
        /// Index in the pole list.
        index: usize,
        /// The pole.
        pole: Complex<f64>,
    },
    /// The interval observer needs distinct poles (a diagonal `Λ`).
    #[error("poles {first} and {second} give the same discrete-time pole {mu}")]
    RepeatedPole {
        /// First index.
        first: usize,
        /// Second index.
        second: usize,
        /// The common value `e^{λh}`.
        mu: f64,
    },
    /// The interval observer needs negative (stable) continuous-time poles.
    #[error("pole {index} = {value} is not negative")]
    NonNegativePole {
        /// Index in the pole list.
        index: usize,
        /// The pole.
        value: f64,
    },
    /// `μ = e^{λh}` is an eigenvalue of `A`: `A − μI` is singular.
    #[error("pole {index}: μ = {mu} is an eigenvalue of A (A − μI is singular)")]
    PoleIsEigenvalue {
        /// Index in the pole list.
        index: usize,
        /// The discrete-time pole.
        mu: f64,
    },
    /// `(A, H)` is not observable.
    #[error("(A, H) is not observable: the observability matrix has numerical rank {rank} < {n}")]
    NotObservable {
        /// Numerical rank found.
        rank: usize,
        /// State dimension.
        n: usize,
    },
    /// The change of coordinates `T` is singular or too ill-conditioned.
    #[error("the change of coordinates T has condition number {cond:.3e} (limit {max:.1e})")]
    IllConditioned {
        /// `cond₂(T)` (`∞` if singular).
        cond: f64,
        /// The configured limit.
        max: f64,
    },
    /// The per-step rounding and model-accuracy allowances would be amplified too much: through
    /// `T⁻¹` (see [`IntervalObserver::allowance_gain`](crate::IntervalObserver::allowance_gain)),
    /// or by the error dynamics of the [`TangObserver`](crate::TangObserver) (see
    /// [`TangObserver::allowance_gain`](crate::TangObserver::allowance_gain); also when the
    /// rounding bound of its computed powers of `A − L H` exceeds the limit).
    #[error(
        "the rounding allowances are amplified by {gain:.3e} (limit 0.5): choose poles giving better-conditioned error dynamics, or a smaller model_rel_error"
    )]
    RoundingAmplified {
        /// The steady-state amplification.
        gain: f64,
    },
    /// The error dynamics `A − L H` of the [`TangObserver`](crate::TangObserver) do not decay
    /// enough within the largest accepted horizon (see
    /// [`TangOptions::max_horizon`](crate::TangOptions::max_horizon)).
    #[error(
        "the powers of A − L H do not decay within {max} steps (‖|(A − L H)^k|‖∞ = {norm:.3e}): choose faster poles or a longer horizon"
    )]
    HorizonTooLong {
        /// The largest accepted horizon.
        max: usize,
        /// `‖|(A − L H)^k|‖_∞` (or its bound) at the last horizon tried.
        norm: f64,
    },
    /// A bound is empty or negative.
    #[error("{what}: {detail}")]
    BadBound {
        /// Which argument.
        what: &'static str,
        /// What is wrong with it.
        detail: String,
    },
    /// A numerical iteration did not converge.
    #[error("an eigenvalue or singular value iteration did not converge")]
    NoConvergence,
}

/// Errors of observer operation: bad measurements, inputs or initial boxes. The observer's state
/// is left unchanged when one is returned.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum InputError {
    /// An argument contains NaN or an infinity.
    #[error("{what} is not finite")]
    NonFinite {
        /// Which argument.
        what: &'static str,
    },
    /// A vector has the wrong length.
    #[error("{what} has length {found}, expected {expected}")]
    Length {
        /// Which argument.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        found: usize,
    },
    /// A box has `lo > hi` in some component.
    #[error("component {index} of the box is empty: {lo} > {hi}")]
    EmptyBox {
        /// Component index.
        index: usize,
        /// Lower bound.
        lo: f64,
        /// Upper bound.
        hi: f64,
    },
}

/// Errors of the minimiser [`nelder_mead`](crate::nelder_mead) and of the pole search
/// [`optimise_poles`](crate::optimise_poles).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SearchError {
    /// There is nothing to optimise (no variables, no poles).
    #[error("there are no variables to optimise")]
    Empty,
    /// Two arguments have different lengths.
    #[error("{what} has length {found}, expected {expected}")]
    Length {
        /// Which argument.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        found: usize,
    },
    /// An argument contains NaN or an infinity.
    #[error("{what} contains a non-finite entry")]
    NonFinite {
        /// Which argument.
        what: &'static str,
    },
    /// An initial step is zero (the simplex would be degenerate).
    #[error("initial step {index} is zero")]
    ZeroStep {
        /// Index of the coordinate.
        index: usize,
    },
    /// An option is out of its domain.
    #[error("{what}: {detail}")]
    BadOption {
        /// Which option.
        what: &'static str,
        /// What is wrong with it.
        detail: String,
    },
    /// The pole range is not `lo < hi < 0`, or too narrow for the poles and their gaps.
    #[error("pole range [{lo}, {hi}]: {detail}")]
    BadRange {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
        /// What is wrong with it.
        detail: String,
    },
    /// A start pole lies outside the range.
    #[error("start pole {index} = {value} is outside the range")]
    StartOutOfRange {
        /// Index in the start list.
        index: usize,
        /// The pole.
        value: f64,
    },
    /// The objective was infeasible (`None` or not finite) at every point evaluated.
    #[error("the objective was infeasible at all {evaluations} points evaluated")]
    Infeasible {
        /// Number of evaluations.
        evaluations: usize,
    },
}
