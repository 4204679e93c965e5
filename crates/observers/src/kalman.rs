//! Steady-state Kalman filtering for sampled linear plants driven by white noise: the exact sampled
//! noise model (Van Loan), the filter Riccati equation (structure-preserving doubling) and the
//! predictor-form filter.

use nalgebra::{DMatrix, DVector, Dim, Dyn, Matrix, RawStorage, RowDVector};

use crate::error::InputError;
use crate::traits::PointObserver;
use crate::util::all_finite;

/// Why a Kalman filter could not be designed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KalmanError {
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
    /// An argument contains NaN or an infinity, or a covariance is not symmetric positive
    /// semidefinite.
    #[error("{what}: {why}")]
    Invalid {
        /// Which argument.
        what: &'static str,
        /// What is wrong with it.
        why: &'static str,
    },
    /// The doubling iteration did not converge (the pair is not detectable, or it is too badly
    /// conditioned), or its result fails the residual check.
    #[error("the filter Riccati equation could not be solved: {0}")]
    Riccati(String),
}

/// The exact sampled model of `ẋ = F x + ξ(t)` with white noise `ξ` of intensity `Q_c`
/// (`E ξ(t) ξ(s)ᵀ = Q_c δ(t − s)`) over a sample `h`:
/// `x_{k+1} = Φ x_k + w_k`, `Φ = e^{F h}`, `E w_k w_kᵀ = Q_d = ∫₀ʰ e^{F s} Q_c e^{Fᵀ s} ds`.
///
/// # Method
/// Van Loan's block exponential: `exp([[−F, Q_c], [0, Fᵀ]] h) = [[·, C₁₂], [0, C₂₂]]` gives
/// `Φ = C₂₂ᵀ` and `Q_d = C₂₂ᵀ C₁₂` (symmetrised).
///
/// # Complexity
/// One exponential of a `2n × 2n` matrix: `O(n³)`.
///
/// # Reference
/// C. F. Van Loan, "Computing integrals involving the matrix exponential", IEEE Trans. Automatic
/// Control 23 (1978) 395–404.
pub fn van_loan(
    f: &DMatrix<f64>,
    q_c: &DMatrix<f64>,
    h: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), KalmanError> {
    let n = f.nrows();
    if f.ncols() != n {
        return Err(KalmanError::Shape {
            what: "F",
            expected: (n, n),
            found: f.shape(),
        });
    }
    if q_c.shape() != (n, n) {
        return Err(KalmanError::Shape {
            what: "Q_c",
            expected: (n, n),
            found: q_c.shape(),
        });
    }
    if !(h.is_finite() && h > 0.0) {
        return Err(KalmanError::Invalid {
            what: "h",
            why: "the sample time must be finite and positive",
        });
    }
    if !all_finite(f.iter()) || !all_finite(q_c.iter()) {
        return Err(KalmanError::Invalid {
            what: "F, Q_c",
            why: "non-finite entry",
        });
    }
    let mut m = DMatrix::zeros(2 * n, 2 * n);
    m.view_mut((0, 0), (n, n)).copy_from(&(-f * h));
    m.view_mut((0, n), (n, n)).copy_from(&(q_c * h));
    m.view_mut((n, n), (n, n)).copy_from(&(f.transpose() * h));
    let c = m.exp();
    let c22t = c.view((n, n), (n, n)).transpose();
    let c12 = c.view((0, n), (n, n)).into_owned();
    let q_d = &c22t * c12;
    let q_d = (&q_d + q_d.transpose()) * 0.5;
    Ok((c22t, q_d))
}

/// The steady-state solution `P` of the filter Riccati equation of `x_{k+1} = A x_k + w_k`,
/// `y_k = C x_k + v_k` (`E w wᵀ = Q`, `E v² = R > 0`):
///
/// ```text
/// P = A P Aᵀ + Q − A P Cᵀ (C P Cᵀ + R)⁻¹ C P Aᵀ
/// ```
///
/// the covariance of the one-step prediction error of the optimal (Kalman) predictor.
///
/// # Method
/// The structure-preserving doubling algorithm on the dual control equation (`A → Aᵀ`,
/// `G = Cᵀ R⁻¹ C`, `H₀ = Q`): `W = I + G_k H_k`, `A_{k+1} = A_k W⁻¹ A_k`,
/// `G_{k+1} = G_k + A_k W⁻¹ G_k A_kᵀ`, `H_{k+1} = H_k + A_kᵀ H_k W⁻¹ A_k`, `H_k → P`
/// quadratically when `(A, C)` is detectable and `(A, Q^{1/2})` has no unreachable mode on the unit
/// circle. Each iterate `H_k` is the covariance after `2^k` Riccati steps, so slow modes cost
/// `log₂` of their time constant, not the time constant. The result is checked: the relative
/// residual of the equation must be below `1e-8`.
///
/// # Complexity
/// `O(n³)` per doubling step, typically 10–40 steps.
///
/// # Reference
/// E. K.-W. Chu, H.-Y. Fan, W.-W. Lin, C.-S. Wang, "Structure-preserving algorithms for periodic
/// discrete-time algebraic Riccati equations", Int. J. Control 77 (2004) 767–788; B. D. O. Anderson
/// and J. B. Moore, *Optimal Filtering* (1979), ch. 4.
pub fn filter_riccati(
    a: &DMatrix<f64>,
    c: &RowDVector<f64>,
    q: &DMatrix<f64>,
    r: f64,
) -> Result<DMatrix<f64>, KalmanError> {
    filter_riccati_outputs(a, c, q, &DMatrix::from_element(1, 1, r))
}

/// [`filter_riccati`] for q outputs: `C` q × n, `R` q × q symmetric positive definite (`E v vᵀ`).
/// The same method, with `G = Cᵀ R⁻¹ C` (formed from the Cholesky factor of `R`) and the same
/// residual check; with one output it is [`filter_riccati`], bit for bit.
///
/// # Errors
/// As [`filter_riccati`], and [`KalmanError::Invalid`] for an `R` that is not symmetric or not
/// positive definite.
///
/// # Complexity
/// `O(n³ + n² q + q³)` per doubling step.
///
/// # Example
/// ```
/// use nalgebra::dmatrix;
/// use dyndiag_observers::{filter_riccati_outputs, riccati_residual_outputs};
///
/// let a = dmatrix![0.9, 0.1; 0.0, 0.8];
/// let c = dmatrix![1.0, 0.0; 0.0, 1.0];
/// let (q, r) = (dmatrix![0.01, 0.0; 0.0, 0.02], dmatrix![0.1, 0.0; 0.0, 0.2]);
/// let p = filter_riccati_outputs(&a, &c, &q, &r).unwrap();
/// assert!(riccati_residual_outputs(&a, &c, &q, &r, &p) < 1e-14);
/// ```
pub fn filter_riccati_outputs<R: Dim, S: RawStorage<f64, R, Dyn>>(
    a: &DMatrix<f64>,
    c: &Matrix<f64, R, Dyn, S>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> Result<DMatrix<f64>, KalmanError> {
    let c = DMatrix::from_fn(c.nrows(), c.ncols(), |i, j| c[(i, j)]);
    let outputs = c.nrows();
    let n = a.nrows();
    if a.ncols() != n {
        return Err(KalmanError::Shape {
            what: "A",
            expected: (n, n),
            found: a.shape(),
        });
    }
    if c.ncols() != n || outputs == 0 {
        return Err(KalmanError::Shape {
            what: "C",
            expected: (outputs.max(1), n),
            found: c.shape(),
        });
    }
    if r.shape() != (outputs, outputs) {
        return Err(KalmanError::Shape {
            what: "R",
            expected: (outputs, outputs),
            found: r.shape(),
        });
    }
    if q.shape() != (n, n) {
        return Err(KalmanError::Shape {
            what: "Q",
            expected: (n, n),
            found: q.shape(),
        });
    }
    if !all_finite(a.iter()) || !all_finite(c.iter()) || !all_finite(q.iter()) {
        return Err(KalmanError::Invalid {
            what: "A, C, Q",
            why: "non-finite entry",
        });
    }
    if !all_finite(r.iter()) || (0..outputs).any(|i| r[(i, i)] <= 0.0) {
        return Err(KalmanError::Invalid {
            what: "R",
            why: "the measurement noise variance must be finite and positive",
        });
    }
    if (r - r.transpose()).amax() > 1e-12 * r.amax() {
        return Err(KalmanError::Invalid {
            what: "R",
            why: "not symmetric",
        });
    }
    let qmax = q.amax();
    if (q - q.transpose()).amax() > 1e-12 * qmax.max(f64::MIN_POSITIVE) {
        return Err(KalmanError::Invalid {
            what: "Q",
            why: "not symmetric",
        });
    }
    let id = DMatrix::<f64>::identity(n, n);
    let mut ak = a.transpose();
    let mut gk = if outputs == 1 {
        c.transpose() * &c / r[(0, 0)]
    } else {
        // Cᵀ R⁻¹ C = (L⁻¹ C)ᵀ (L⁻¹ C) with R = L Lᵀ: symmetric by construction.
        let chol = r.clone().cholesky().ok_or(KalmanError::Invalid {
            what: "R",
            why: "not positive definite",
        })?;
        let w = chol.l().solve_lower_triangular(&c).ok_or(KalmanError::Invalid {
            what: "R",
            why: "not positive definite",
        })?;
        w.transpose() * w
    };
    let mut hk = q.clone();
    let mut converged = false;
    for _ in 0..100 {
        let w = &id + &gk * &hk;
        let Some(wi) = w.try_inverse() else {
            return Err(KalmanError::Riccati("singular step matrix".into()));
        };
        let wia = &wi * &ak;
        let a_next = &ak * &wia;
        let g_next = &gk + &ak * &wi * &gk * ak.transpose();
        let h_next = &hk + ak.transpose() * &hk * &wia;
        let change = (&h_next - &hk).amax();
        let scale = h_next.amax().max(f64::MIN_POSITIVE);
        ak = a_next;
        gk = (&g_next + g_next.transpose()) * 0.5;
        hk = (&h_next + h_next.transpose()) * 0.5;
        if !all_finite(hk.iter()) {
            return Err(KalmanError::Riccati("the iteration diverged".into()));
        }
        if change <= 1e-14 * scale {
            converged = true;
            break;
        }
    }
    if !converged {
        return Err(KalmanError::Riccati(
            "no convergence in 100 doubling steps".into(),
        ));
    }
    let res = riccati_residual_outputs(a, &c, q, r, &hk);
    let scale = hk.amax().max(q.amax()).max(f64::MIN_POSITIVE);
    if res.is_nan() || res > 1e-8 * scale {
        return Err(KalmanError::Riccati(format!(
            "relative residual {:.1e} after convergence",
            res / scale
        )));
    }
    Ok(hk)
}

/// `max |A P Aᵀ + Q − A P Cᵀ (C P Cᵀ + R)⁻¹ C P Aᵀ − P|`.
pub fn riccati_residual(
    a: &DMatrix<f64>,
    c: &RowDVector<f64>,
    q: &DMatrix<f64>,
    r: f64,
    p: &DMatrix<f64>,
) -> f64 {
    riccati_residual_outputs(a, c, q, &DMatrix::from_element(1, 1, r), p)
}

/// [`riccati_residual`] for q outputs (`C` q × n, `R` q × q); NaN when `C P Cᵀ + R` is singular.
/// `O(n³ + q³)`.
pub fn riccati_residual_outputs<R: Dim, S: RawStorage<f64, R, Dyn>>(
    a: &DMatrix<f64>,
    c: &Matrix<f64, R, Dyn, S>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let c = DMatrix::from_fn(c.nrows(), c.ncols(), |i, j| c[(i, j)]);
    let apc = a * p * c.transpose();
    let rhs = if c.nrows() == 1 {
        let s = (&c * p * c.transpose())[(0, 0)] + r[(0, 0)];
        a * p * a.transpose() + q - &apc * apc.transpose() / s
    } else {
        let s = &c * p * c.transpose() + r;
        let Some(si) = s.try_inverse() else {
            return f64::NAN;
        };
        a * p * a.transpose() + q - &apc * si * apc.transpose()
    };
    (rhs - p).amax()
}

/// A steady-state Kalman predictor for `x_{k+1} = A x_k + B u_k + w_k`, `y_k = C x_k + v_k`:
///
/// ```text
/// r_k     = y_k − C x̂_k                 (innovation, variance S = C P Cᵀ + R)
/// x̂_{k+1} = A x̂_k + B u_k + K r_k,      K = A P Cᵀ / S
/// ```
///
/// with `P` from [`filter_riccati`]. For Gaussian noise the innovations are white with variance
/// `S` under the model, so `−½ (log 2πS + r²/S)` is the exact one-step log-likelihood of `y_k`;
/// banks of these filters compare hypotheses by it.
///
/// # Complexity
/// Design `O(n³)` (the Riccati equation); each step `O(n²)` without allocation — `O(nnz(A) + n)` when
/// `A` is at most half full (it is then kept in compressed rows; augmented models are mostly zeros). Copies share the
/// design (reference-counted), so cloning a filter costs `O(n)`: banks that branch histories clone
/// freely.
#[derive(Debug, Clone)]
pub struct KalmanFilter {
    /// The design, shared by every copy of the filter (copies differ only in their estimate).
    d: std::sync::Arc<Design>,
    step: usize,
    x: DVector<f64>,
    scratch: DVector<f64>,
    /// Added to every input and taken from every measurement ([`KalmanFilter::with_offsets`]).
    offsets: (f64, f64),
}

/// What does not change once a [`KalmanFilter`] is designed.
#[derive(Debug)]
struct Design {
    a: DMatrix<f64>,
    b: DVector<f64>,
    c: RowDVector<f64>,
    k: DVector<f64>,
    p: DMatrix<f64>,
    s: f64,
    /// `ln(2π S)` of the steady state.
    log_2pi_s: f64,
    /// Time-varying gains and innovation variances from the initial covariance, before the
    /// steady state (empty for a steady-state filter), with `ln(2π S_k)`.
    schedule: Vec<(DVector<f64>, f64, f64)>,
    /// `A` by rows as (column, value) of its non-zero entries, when it is sparse enough for that to
    /// be faster than the dense product (augmented models are mostly zeros).
    sparse_a: Option<SparseRows>,
}

/// A matrix by rows in compressed form: row `i`'s entries are `entries[starts[i]..starts[i + 1]]`.
#[derive(Debug)]
struct SparseRows {
    starts: Vec<usize>,
    entries: Vec<(usize, f64)>,
}

impl SparseRows {
    /// The compressed rows of `a` if at most half of its entries are non-zero.
    fn of(a: &DMatrix<f64>) -> Option<SparseRows> {
        let nnz = a.iter().filter(|v| **v != 0.0).count();
        if 2 * nnz > a.len() {
            return None;
        }
        let mut starts = Vec::with_capacity(a.nrows() + 1);
        let mut entries = Vec::with_capacity(nnz);
        for i in 0..a.nrows() {
            starts.push(entries.len());
            for j in 0..a.ncols() {
                let v = a[(i, j)];
                if v != 0.0 {
                    entries.push((j, v));
                }
            }
        }
        starts.push(entries.len());
        Some(SparseRows { starts, entries })
    }

    /// `out = self · x`.
    fn mul_to(&self, x: &DVector<f64>, out: &mut DVector<f64>) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.entries[self.starts[i]..self.starts[i + 1]]
                .iter()
                .map(|&(j, v)| v * x[j])
                .sum();
        }
    }
}

impl Design {
    /// The steady-state design (no schedule).
    fn steady(
        a: &DMatrix<f64>,
        b: &DVector<f64>,
        c: &RowDVector<f64>,
        q: &DMatrix<f64>,
        r: f64,
    ) -> Result<Design, KalmanError> {
        let n = a.nrows();
        if b.nrows() != n {
            return Err(KalmanError::Shape {
                what: "B",
                expected: (n, 1),
                found: b.shape(),
            });
        }
        if !all_finite(b.iter()) {
            return Err(KalmanError::Invalid {
                what: "B",
                why: "non-finite entry",
            });
        }
        let p = filter_riccati(a, c, q, r)?;
        let s = (c * &p * c.transpose())[(0, 0)] + r;
        let k = a * &p * c.transpose() / s;
        Ok(Design {
            a: a.clone(),
            b: b.clone(),
            c: c.clone(),
            k,
            p,
            s,
            log_2pi_s: (std::f64::consts::TAU * s).ln(),
            schedule: Vec::new(),
            sparse_a: SparseRows::of(a),
        })
    }
}

/// A prior covariance of the initial state is n × n and finite.
pub(crate) fn check_prior(p0: &DMatrix<f64>, n: usize) -> Result<(), KalmanError> {
    if p0.shape() != (n, n) {
        return Err(KalmanError::Shape {
            what: "P0",
            expected: (n, n),
            found: p0.shape(),
        });
    }
    if !all_finite(p0.iter()) {
        return Err(KalmanError::Invalid {
            what: "P0",
            why: "non-finite entry",
        });
    }
    Ok(())
}

/// The most memory the time-varying gains of one filter ([`KalmanFilter::with_prior`]) may take: 8 MiB.
///
/// Derivation: the gains do not depend on the data, so they are computed once per filter and kept (one
/// `n`-vector and two numbers per step, `8 n + 40` bytes). Without a bound that is a gain per sample of
/// the longest run (10⁷ samples in a plant file: 1.7 GB for n = 15), for every hypothesis of every bank
/// of every cell a campaign holds at once. At 8 MiB per filter, even a campaign of 9 cells with 3 Kalman
/// banks of 8 hypotheses each holds under 2 GB of gains; past the bound the filter uses the steady-state
/// gain, which the time-varying one approaches geometrically.
pub const MAX_SCHEDULE_BYTES: usize = 8 << 20;

impl KalmanFilter {
    /// A filter of design `d`, its estimate at zero.
    fn of(d: Design) -> KalmanFilter {
        let n = d.a.nrows();
        KalmanFilter {
            d: std::sync::Arc::new(d),
            step: 0,
            x: DVector::zeros(n),
            scratch: DVector::zeros(n),
            offsets: (0.0, 0.0),
        }
    }

    /// Design the steady-state filter; the estimate starts at zero.
    pub fn new(
        a: &DMatrix<f64>,
        b: &DVector<f64>,
        c: &RowDVector<f64>,
        q: &DMatrix<f64>,
        r: f64,
    ) -> Result<KalmanFilter, KalmanError> {
        Design::steady(a, b, c, q, r).map(KalmanFilter::of)
    }

    /// The optimal *time-varying* filter from a prior covariance `p0` of the initial state: the
    /// gains `K_k = A P_k Cᵀ / S_k` of the Riccati recursion
    /// `P_{k+1} = A P_k Aᵀ + Q − K_k S_k K_kᵀ` are precomputed (they do not depend on the data) until
    /// `P_k` is within `1e-6` (relative) of the steady state or for at most `max_steps` steps; from
    /// then on the steady-state gain is used. [`reset`](PointObserver::reset) restarts the schedule.
    /// The schedule also stops after [`MAX_SCHEDULE_BYTES`] of gains (`8 n + 40` bytes a step), so that
    /// a long run does not hold a gain per sample: for n = 15 that is 52 428 steps.
    ///
    /// The recursion runs in plain loops with fixed operations (`riccati_schedule`: the same bits on
    /// every machine) and through `A`'s compressed rows when it is mostly zeros.
    ///
    /// Complexity: design `O(40 n³ + steps · n · (nnz(A) + n))`, memory `O(steps · n)`; each step
    /// `O(nnz(A) + n)`.
    pub fn with_prior(
        a: &DMatrix<f64>,
        b: &DVector<f64>,
        c: &RowDVector<f64>,
        q: &DMatrix<f64>,
        r: f64,
        p0: &DMatrix<f64>,
        max_steps: usize,
    ) -> Result<KalmanFilter, KalmanError> {
        let mut d = Design::steady(a, b, c, q, r)?;
        let n = a.nrows();
        check_prior(p0, n)?;
        let per_step = 8 * n + 40;
        let steps = max_steps.min(MAX_SCHEDULE_BYTES / per_step);
        d.schedule = riccati_schedule(&d, q, r, p0, steps);
        Ok(KalmanFilter::of(d))
    }

    /// The number of time-varying gains precomputed by [`KalmanFilter::with_prior`] (0 for a
    /// steady-state filter).
    pub fn schedule_len(&self) -> usize {
        self.d.schedule.len()
    }

    /// The number of steps since the last reset (the position in the gain schedule).
    pub fn steps(&self) -> usize {
        self.step
    }

    fn current(&self) -> (&DVector<f64>, f64) {
        match self.d.schedule.get(self.step) {
            Some((k, s, _)) => (k, *s),
            None => (&self.d.k, self.d.s),
        }
    }

    /// The innovation variance `S = C P Cᵀ + R` of the next step (steady-state, or from the
    /// schedule of [`KalmanFilter::with_prior`]).
    pub fn innovation_variance(&self) -> f64 {
        self.current().1
    }

    /// The steady-state innovation variance.
    pub fn innovation_variance_steady(&self) -> f64 {
        self.d.s
    }

    /// The steady-state predictor gain `K`.
    pub fn gain(&self) -> &DVector<f64> {
        &self.d.k
    }

    /// The steady-state prediction-error covariance `P`.
    pub fn covariance(&self) -> &DMatrix<f64> {
        &self.d.p
    }

    /// Copy the estimate of another filter of the same dimension (interaction between the filters
    /// of a bank: a hypothesis restarts from the estimate of another).
    pub fn copy_estimate_from(&mut self, other: &KalmanFilter) {
        self.x.copy_from(&other.x);
        self.step = other.step;
    }

    /// `log N(r; 0, S)` for the innovation `r` of the step just taken.
    pub fn log_likelihood(&self, r: f64) -> f64 {
        self.log_likelihood_after(self.step, r)
    }

    /// `log N(r; 0, S)` for the innovation `r` of the step that brought a filter of this design to
    /// position `steps` of its gain schedule ([`steps`](Self::steps) after that step):
    /// [`log_likelihood`](Self::log_likelihood) of such a filter, for estimates advanced by
    /// [`step_columns`](Self::step_columns). O(1).
    pub fn log_likelihood_after(&self, steps: usize, r: f64) -> f64 {
        let (s, log_2pi_s) = self.innovation_after(steps);
        -0.5 * (log_2pi_s + r * r / s)
    }

    /// The innovation variance `S` and `ln(2π S)` of the step that brought a filter of this design
    /// to position `steps` of its gain schedule: [`log_likelihood_after`](Self::log_likelihood_after)
    /// is `−½ (ln(2π S) + r² / S)` with them, for callers that score many innovations of one step.
    /// O(1).
    pub fn innovation_after(&self, steps: usize) -> (f64, f64) {
        match steps.checked_sub(1).and_then(|k| self.d.schedule.get(k)) {
            Some((_, s, l)) => (*s, *l),
            None => (self.d.s, self.d.log_2pi_s),
        }
    }

    /// The filter of a hypothesis with an additive fault: it takes `u + input` as the plant's input
    /// and `y − output` as the measurement (an actuator and a sensor bias the model does not hold).
    /// Zero offsets leave every step's arithmetic as it was. O(1).
    pub fn with_offsets(mut self, input: f64, output: f64) -> Self {
        self.offsets = (input, output);
        self
    }

    /// Advance several estimates of this filter's design by one sample, estimate `t` with input
    /// `u[t]` and measurement `y[t]`, all at position `steps` of the gain schedule (as
    /// [`steps`](Self::steps) reports for a filter holding that estimate): several histories of one
    /// run (the same `u`, `y` in every column) or several runs.
    ///
    /// The estimates are stored by component: component `i` of estimate `t` is `x[i · stride + t]`,
    /// for `t < stride`; `stride` is a multiple of [`COLUMN_CHUNK`] (columns beyond those in use are
    /// advanced too and should hold finite values, e.g. zeros). The next estimates are written to
    /// `next` in the same layout and the innovations to `r[t]`.
    ///
    /// # Guarantee
    /// For every column, exactly the floating-point operations of [`PointObserver::step`] on a
    /// filter holding that estimate, in the same order, so the results are the same bits: the
    /// innovation `y − Σ c_j x_j` (summed from −0 in the order of `j`), then `A x` (compressed rows
    /// summed from −0 in the order of the row's entries, or the dense product column by column),
    /// `u b_i + ·`, `r k_i + ·`. If an input or a measurement of a column (`t < stride`, unused
    /// columns included) is not finite the step is refused, for every column (as `step` refuses it
    /// when the columns hold one run's histories): every innovation is `+∞`, `next` is a copy of
    /// `x`, and the caller must not advance its position in the schedule.
    ///
    /// # Complexity
    /// `O(stride · (nnz(A) + 3n))` with no allocation; the inner loops run over [`COLUMN_CHUNK`]
    /// consecutive columns with one coefficient, which compile to vector instructions. Returns
    /// `false` for a refused step.
    ///
    /// # Panics
    /// If `stride` is not a multiple of [`COLUMN_CHUNK`] or a slice is shorter than `n · stride`
    /// (`r`, `u`, `y`: `stride`).
    pub fn step_columns(
        &self,
        steps: usize,
        (u, y): (&[f64], &[f64]),
        x: &[f64],
        next: &mut [f64],
        r: &mut [f64],
        stride: usize,
    ) -> bool {
        const W: usize = COLUMN_CHUNK;
        let d = &*self.d;
        let n = d.a.nrows();
        assert!(
            stride.is_multiple_of(W),
            "stride {stride} is not a multiple of {W}"
        );
        let (x, next, r) = (&x[..n * stride], &mut next[..n * stride], &mut r[..stride]);
        let (u, y) = (&u[..stride], &y[..stride]);
        // a hypothesis with an additive fault: its offsets applied to every column's input
        let shifted;
        let (u, y) = if self.offsets == (0.0, 0.0) {
            (u, y)
        } else {
            let (uo, yo) = self.offsets;
            shifted = (
                u.iter().map(|v| v + uo).collect::<Vec<f64>>(),
                y.iter().map(|v| v - yo).collect::<Vec<f64>>(),
            );
            (&shifted.0[..], &shifted.1[..])
        };
        if !u.iter().chain(y).all(|v| v.is_finite()) {
            r.fill(f64::INFINITY);
            next.copy_from_slice(x);
            return false;
        }
        let gain = match d.schedule.get(steps) {
            Some((k, _, _)) => k,
            None => &d.k,
        };
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: `columns_avx` only requires AVX, which the processor has (checked above).
            unsafe { columns_avx(d, gain, (u, y), x, next, r, stride) };
            return true;
        }
        columns(d, gain, (u, y), x, next, r, stride);
        true
    }
}

/// [`columns`] compiled for processors with AVX (four columns per instruction instead of two).
/// AVX changes the width of the instructions, not the operations: no fused multiply-add is
/// enabled (Rust does not contract `a * b + c` in any case), so the results are the same bits.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn columns_avx(
    d: &Design,
    gain: &DVector<f64>,
    inputs: (&[f64], &[f64]),
    x: &[f64],
    next: &mut [f64],
    r: &mut [f64],
    stride: usize,
) {
    columns(d, gain, inputs, x, next, r, stride);
}

/// [`KalmanFilter::step_columns`]'s arithmetic over every column: eight columns at a time where
/// there are eight, then the last four, so that the sums of a chunk stay in registers.
#[inline(always)]
fn columns(
    d: &Design,
    gain: &DVector<f64>,
    inputs: (&[f64], &[f64]),
    x: &[f64],
    next: &mut [f64],
    r: &mut [f64],
    stride: usize,
) {
    const W: usize = COLUMN_CHUNK;
    let mut c = 0;
    while c + 2 * W <= stride {
        columns_chunk::<{ 2 * W }>(d, gain, inputs, x, next, r, (stride, c));
        c += 2 * W;
    }
    if c < stride {
        columns_chunk::<W>(d, gain, inputs, x, next, r, (stride, c));
    }
}

/// The gains, innovation variances and `ln(2π S_k)` of the Riccati recursion from `p0`
/// ([`KalmanFilter::with_prior`]): `S_k = c P_k cᵀ + r`, `K_k = A P_k cᵀ / S_k`,
/// `P_{k+1} = sym(A P_k Aᵀ + Q − K_k S_k K_kᵀ)` (`sym(M) = (M + Mᵀ)/2`), until `P_k` is within
/// `1e-6` (relative, largest entry) of the steady state or for `steps` steps.
///
/// Plain loops over row-major buffers allocated once, with `A` by compressed rows when the design
/// keeps them: `A P` and `(A P) Aᵀ` cost `2 n · nnz(A)` multiply-adds a step instead of `2 n³`.
/// The operations and their order are fixed here (no fused multiply-add, no library kernel chosen
/// by the processor), so the schedule is the same bits on every machine.
///
/// Complexity: `O(steps · n · (nnz(A) + n))` time, `O(n²)` scratch plus the schedule.
fn riccati_schedule(
    d: &Design,
    q: &DMatrix<f64>,
    r: f64,
    p0: &DMatrix<f64>,
    steps: usize,
) -> Vec<(DVector<f64>, f64, f64)> {
    let n = d.a.nrows();
    // A by rows as (column, value): the compressed rows, or every entry of a dense A.
    let rows: Vec<Vec<(usize, f64)>> = (0..n)
        .map(|i| match &d.sparse_a {
            Some(sa) => sa.entries[sa.starts[i]..sa.starts[i + 1]].to_vec(),
            None => (0..n).map(|j| (j, d.a[(i, j)])).collect(),
        })
        .collect();
    let scale = d.p.amax().max(f64::MIN_POSITIVE);
    let pss: Vec<f64> = (0..n * n).map(|k| d.p[(k / n, k % n)]).collect();
    let qr: Vec<f64> = (0..n * n).map(|k| q[(k / n, k % n)]).collect();
    let c: Vec<f64> = d.c.iter().copied().collect();
    let mut p: Vec<f64> = (0..n * n)
        .map(|k| {
            let (i, j) = (k / n, k % n);
            (p0[(i, j)] + p0[(j, i)]) * 0.5
        })
        .collect();
    let (mut ap, mut next, mut pc) = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n]);
    let mut schedule = Vec::new();
    for _ in 0..steps {
        let off = p.iter().zip(&pss).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        if off <= 1e-6 * scale {
            break;
        }
        for (i, v) in pc.iter_mut().enumerate() {
            *v = p[i * n..(i + 1) * n].iter().zip(&c).map(|(a, b)| a * b).sum();
        }
        let s = c.iter().zip(&pc).map(|(a, b)| a * b).sum::<f64>() + r;
        let k = DVector::from_iterator(
            n,
            rows.iter()
                .map(|row| row.iter().map(|&(j, v)| v * pc[j]).sum::<f64>() / s),
        );
        // A P, row by row: row i is Σ v · (row j of P) over the entries (j, v) of A's row i.
        for (i, row) in rows.iter().enumerate() {
            let out = &mut ap[i * n..(i + 1) * n];
            out.fill(0.0);
            for &(j, v) in row {
                for (o, &pj) in out.iter_mut().zip(&p[j * n..(j + 1) * n]) {
                    *o += v * pj;
                }
            }
        }
        // (A P) Aᵀ + Q − K S Kᵀ: entry (i, l) is Σ (A P)[i, j] v over the entries (j, v) of row l.
        for i in 0..n {
            for (l, row) in rows.iter().enumerate() {
                let apat: f64 = row.iter().map(|&(j, v)| ap[i * n + j] * v).sum();
                next[i * n + l] = apat + qr[i * n + l] - k[i] * k[l] * s;
            }
        }
        for i in 0..n {
            for l in 0..n {
                p[i * n + l] = (next[i * n + l] + next[l * n + i]) * 0.5;
            }
        }
        schedule.push((k, s, (std::f64::consts::TAU * s).ln()));
    }
    schedule
}

/// [`KalmanFilter::step_columns`] for the `C` columns from `c0`.
#[inline(always)]
fn columns_chunk<const C: usize>(
    d: &Design,
    gain: &DVector<f64>,
    (u, y): (&[f64], &[f64]),
    x: &[f64],
    next: &mut [f64],
    r: &mut [f64],
    (stride, c0): (usize, usize),
) {
    let n = d.a.nrows();
    let col = |j: usize| -> &[f64; C] { x[j * stride + c0..][..C].try_into().expect("C columns") };
    // The innovations.
    let mut cx = [-0.0f64; C];
    for (j, &cj) in d.c.iter().enumerate() {
        let xj = col(j);
        for l in 0..C {
            cx[l] += cj * xj[l];
        }
    }
    let (u, y): (&[f64; C], &[f64; C]) = (
        u[c0..c0 + C].try_into().expect("C inputs"),
        y[c0..c0 + C].try_into().expect("C measurements"),
    );
    let rc: [f64; C] = std::array::from_fn(|l| y[l] - cx[l]);
    r[c0..c0 + C].copy_from_slice(&rc);
    // The next estimate, row by row.
    for i in 0..n {
        let mut acc = [-0.0f64; C];
        match &d.sparse_a {
            Some(sa) => {
                for &(j, v) in &sa.entries[sa.starts[i]..sa.starts[i + 1]] {
                    let xj = col(j);
                    for l in 0..C {
                        acc[l] += v * xj[l];
                    }
                }
            }
            None => {
                // `gemv(1, A, x, 0)`: A[i,0] x_0, then A[i,j] x_j + acc.
                let (ai0, x0) = (d.a[(i, 0)], col(0));
                for l in 0..C {
                    acc[l] = ai0 * x0[l];
                }
                for j in 1..n {
                    let (aij, xj) = (d.a[(i, j)], col(j));
                    for l in 0..C {
                        acc[l] += aij * xj[l];
                    }
                }
            }
        }
        let (bi, gi) = (d.b[i], gain[i]);
        let out: &mut [f64; C] = (&mut next[i * stride + c0..][..C]).try_into().expect("C columns");
        for l in 0..C {
            out[l] = rc[l] * gi + (u[l] * bi + acc[l]);
        }
    }
}

/// The columns [`KalmanFilter::step_columns`] advances at a time: its `stride` is a multiple of it.
pub const COLUMN_CHUNK: usize = 4;

impl PointObserver for KalmanFilter {
    fn n(&self) -> usize {
        self.x.nrows()
    }

    fn reset(&mut self, x0: &DVector<f64>) -> Result<(), InputError> {
        if x0.nrows() != self.x.nrows() {
            return Err(InputError::Length {
                what: "x0",
                expected: self.x.nrows(),
                found: x0.nrows(),
            });
        }
        if !all_finite(x0.iter()) {
            return Err(InputError::NonFinite { what: "x0" });
        }
        self.x.copy_from(x0);
        self.step = 0;
        Ok(())
    }

    fn step(&mut self, u: f64, y: f64) -> Result<f64, InputError> {
        if !u.is_finite() {
            return Err(InputError::NonFinite { what: "u" });
        }
        if !y.is_finite() {
            return Err(InputError::NonFinite { what: "y" });
        }
        let (u, y) = if self.offsets == (0.0, 0.0) {
            (u, y)
        } else {
            (u + self.offsets.0, y - self.offsets.1)
        };
        let d = &*self.d;
        let cx: f64 = d.c.iter().zip(self.x.iter()).map(|(c, x)| c * x).sum();
        let r = y - cx;
        match &d.sparse_a {
            Some(sa) => sa.mul_to(&self.x, &mut self.scratch),
            None => self.scratch.gemv(1.0, &d.a, &self.x, 0.0),
        }
        self.scratch.axpy(u, &d.b, 1.0);
        let gain = match d.schedule.get(self.step) {
            Some((k, _, _)) => k,
            None => &d.k,
        };
        self.scratch.axpy(r, gain, 1.0);
        std::mem::swap(&mut self.x, &mut self.scratch);
        self.step = self.step.saturating_add(1);
        Ok(r)
    }

    fn estimate(&self) -> &DVector<f64> {
        &self.x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The AVX build of the column step gives the bits of the baseline build (the path taken on
    /// processors without AVX), on a sparse and a dense design, every chunk size.
    #[test]
    #[cfg(target_arch = "x86_64")]
    fn the_avx_columns_are_the_baseline_columns() {
        if !std::arch::is_x86_feature_detected!("avx") {
            return;
        }
        let mut seed = 3u64;
        let mut unit = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64) / ((1u64 << 53) as f64) - 0.5
        };
        for (n, sparse) in [(9usize, true), (5, false)] {
            let a = DMatrix::from_fn(n, n, |i, j| {
                if sparse && (i + 2 * j) % 3 != 0 && i != j {
                    0.0
                } else {
                    0.3 * unit()
                }
            });
            let b = DVector::from_fn(n, |_, _| unit());
            let c = RowDVector::from_fn(n, |_, _| unit());
            let q = DMatrix::<f64>::identity(n, n) * 1e-3;
            let f = KalmanFilter::new(&a, &b, &c, &q, 1e-2).unwrap();
            assert_eq!(f.d.sparse_a.is_some(), sparse);
            for stride in [4usize, 8, 12, 20] {
                let x: Vec<f64> = (0..n * stride).map(|_| unit()).collect();
                let (u, y): (Vec<f64>, Vec<f64>) = (0..stride).map(|_| (unit(), unit())).unzip();
                let (mut n1, mut r1) = (vec![0.0; n * stride], vec![0.0; stride]);
                let (mut n2, mut r2) = (vec![0.0; n * stride], vec![0.0; stride]);
                columns(&f.d, &f.d.k, (&u, &y), &x, &mut n1, &mut r1, stride);
                // SAFETY: AVX is present (checked above).
                unsafe { columns_avx(&f.d, &f.d.k, (&u, &y), &x, &mut n2, &mut r2, stride) };
                let bits = |v: &[f64]| v.iter().map(|z| z.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&n1), bits(&n2), "n = {n}, stride {stride}: estimates");
                assert_eq!(bits(&r1), bits(&r2), "n = {n}, stride {stride}: innovations");
            }
        }
    }
}
