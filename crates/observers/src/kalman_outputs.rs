//! The Kalman predictor of a plant with several inputs and outputs.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

use crate::error::InputError;
use crate::kalman::{KalmanError, MAX_SCHEDULE_BYTES, check_prior, filter_riccati_outputs};
use crate::traits::{PointObserver, check_step_lengths, predictor_step};
use crate::util::all_finite;

/// One step's gain `K_k` (n × q), the factor of its innovation covariance `S_k` (q × q) and
/// `ln det(2π S_k)`.
#[derive(Debug, Clone)]
struct Gain {
    k: DMatrix<f64>,
    s: Cholesky<f64, Dyn>,
    log_det_2pi_s: f64,
}

impl Gain {
    /// From the prediction covariance `P`: `S = C P Cᵀ + R`, `K = A P Cᵀ S⁻¹`.
    fn of(
        a: &DMatrix<f64>,
        c: &DMatrix<f64>,
        r: &DMatrix<f64>,
        p: &DMatrix<f64>,
    ) -> Result<Gain, KalmanError> {
        let pc = p * c.transpose();
        let s = c * &pc + r;
        let s = (&s + s.transpose()) * 0.5;
        let chol = s.cholesky().ok_or(KalmanError::Riccati(
            "the innovation covariance is not positive definite".into(),
        ))?;
        let q = c.nrows();
        let log_det: f64 = (0..q).map(|i| 2.0 * chol.l_dirty()[(i, i)].ln()).sum();
        // K = A P Cᵀ S⁻¹, i.e. S Kᵀ = C P Aᵀ.
        let k = chol.solve(&(a * pc).transpose()).transpose();
        if !all_finite(k.iter()) {
            return Err(KalmanError::Riccati("non-finite gain".into()));
        }
        Ok(Gain {
            k,
            s: chol,
            log_det_2pi_s: q as f64 * std::f64::consts::TAU.ln() + log_det,
        })
    }
}

/// The Kalman predictor of `x_{k+1} = A x_k + B u_k + w_k`, `y_k = C x_k + v_k` with r inputs and q
/// outputs (`E w wᵀ = Q`, `E v vᵀ = R`, q × q positive definite):
///
/// ```text
/// r_k     = y_k − C x̂_k                       (innovation, covariance S_k = C P_k Cᵀ + R)
/// x̂_{k+1} = A x̂_k + B u_k + K_k r_k,          K_k = A P_k Cᵀ S_k⁻¹
/// ```
///
/// steady-state (`P_k = P` from [`filter_riccati_outputs`]) or time-varying from a prior covariance
/// ([`with_prior`](Self::with_prior)). Under the model the innovations are white and Gaussian with
/// covariance `S_k`, so `−½ (ln det 2πS_k + r_kᵀ S_k⁻¹ r_k)` is the exact one-step log-likelihood of
/// `y_k` ([`log_likelihood_vec`](Self::log_likelihood_vec)). With one input and one output it is the
/// recursion of [`KalmanFilter`](crate::KalmanFilter), which keeps the faster paths of that case
/// (compressed rows, several estimates at once).
///
/// # Complexity
/// Design `O(n³ + q³)` per doubling step of the Riccati equation; each step `O(n² + n (r + q) + q²)`
/// without allocation.
///
/// # Example
/// ```
/// use nalgebra::{dmatrix, DMatrix};
/// use dyndiag_observers::{KalmanPredictor, PointObserver};
///
/// let a = dmatrix![0.9, 0.1; 0.0, 0.8];
/// let b = dmatrix![0.0; 1.0];
/// let c = DMatrix::identity(2, 2);
/// let f = KalmanPredictor::new(&a, &b, &c, &(DMatrix::identity(2, 2) * 1e-3), &(DMatrix::identity(2, 2) * 1e-2)).unwrap();
/// let mut f = f;
/// let mut r = [0.0; 2];
/// f.step_vec(&[1.0], &[0.5, -0.5], &mut r).unwrap();
/// assert_eq!(r, [0.5, -0.5]); // the estimate starts at zero
/// assert!(f.log_likelihood_vec(&r) < 0.0);
/// ```
///
/// # Reference
/// B. D. O. Anderson and J. B. Moore, *Optimal Filtering* (1979), ch. 3–4 (the predictor form and
/// the innovations' likelihood).
///
/// A clone shares the model, the gains and the schedule (one allocation per design, whatever the
/// number of copies: the tracks and challengers of a bank's interacting rules), and copies only the
/// estimate and its buffers: `O(n + q)`.
#[derive(Debug, Clone)]
pub struct KalmanPredictor {
    model: std::sync::Arc<Model>,
    schedule: std::sync::Arc<Vec<Gain>>,
    step: usize,
    x: DVector<f64>,
    scratch: DVector<f64>,
    r: DVector<f64>,
}

/// What the copies of a [`KalmanPredictor`] share: the model and the steady-state solution.
#[derive(Debug)]
struct Model {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    c: DMatrix<f64>,
    p: DMatrix<f64>,
    steady: Gain,
}

impl KalmanPredictor {
    /// Design the steady-state predictor (estimate zero).
    ///
    /// # Errors
    /// [`KalmanError::Shape`] for inconsistent shapes, [`KalmanError::Invalid`] for non-finite
    /// entries or an `R` that is not symmetric positive definite, [`KalmanError::Riccati`] when the
    /// Riccati equation has no stabilising solution (see [`filter_riccati_outputs`]).
    pub fn new(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
    ) -> Result<KalmanPredictor, KalmanError> {
        let n = a.nrows();
        if b.nrows() != n || b.ncols() == 0 {
            return Err(KalmanError::Shape {
                what: "B",
                expected: (n, b.ncols().max(1)),
                found: b.shape(),
            });
        }
        if !all_finite(b.iter()) {
            return Err(KalmanError::Invalid {
                what: "B",
                why: "non-finite entry",
            });
        }
        let p = filter_riccati_outputs(a, c, q, r)?;
        let steady = Gain::of(a, c, r, &p)?;
        Ok(KalmanPredictor {
            model: std::sync::Arc::new(Model {
                a: a.clone(),
                b: b.clone(),
                c: c.clone(),
                p,
                steady,
            }),
            schedule: std::sync::Arc::new(Vec::new()),
            step: 0,
            x: DVector::zeros(n),
            scratch: DVector::zeros(n),
            r: DVector::zeros(c.nrows()),
        })
    }

    /// The optimal time-varying predictor from the prior covariance `p0` of the initial state: the
    /// gains of the Riccati recursion `P_{k+1} = A P_k Aᵀ + Q − K_k S_k K_kᵀ` until `P_k` is within
    /// `1e-6` (relative) of the steady state, for at most `max_steps` steps and
    /// [`MAX_SCHEDULE_BYTES`] of gains; the steady-state gain after that.
    /// [`reset`](PointObserver::reset) restarts the schedule.
    ///
    /// # Errors
    /// As [`new`](Self::new), and for a `p0` of the wrong shape or with non-finite entries.
    ///
    /// # Complexity
    /// `O(steps · (n³ + q³))` once, memory `O(steps · n q)`.
    pub fn with_prior(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        c: &DMatrix<f64>,
        q: &DMatrix<f64>,
        r: &DMatrix<f64>,
        p0: &DMatrix<f64>,
        max_steps: usize,
    ) -> Result<KalmanPredictor, KalmanError> {
        let mut f = KalmanPredictor::new(a, b, c, q, r)?;
        let n = a.nrows();
        check_prior(p0, n)?;
        let outputs = c.nrows();
        let per_step = 8 * (n * outputs + outputs * outputs) + 64;
        let steps = max_steps.min(MAX_SCHEDULE_BYTES / per_step);
        let scale = f.model.p.amax().max(f64::MIN_POSITIVE);
        let mut p = (p0 + p0.transpose()) * 0.5;
        let mut schedule = Vec::new();
        for _ in 0..steps {
            if (&p - &f.model.p).amax() <= 1e-6 * scale {
                break;
            }
            let g = Gain::of(a, c, r, &p)?;
            // P' = A P Aᵀ + Q − K S Kᵀ, with K S Kᵀ = (A P Cᵀ) Kᵀ.
            let apc = a * &p * c.transpose();
            let next = a * &p * a.transpose() + q - apc * g.k.transpose();
            p = (&next + next.transpose()) * 0.5;
            schedule.push(g);
        }
        f.schedule = std::sync::Arc::new(schedule);
        Ok(f)
    }

    /// The number of time-varying gains (0 for a steady-state predictor).
    pub fn schedule_len(&self) -> usize {
        self.schedule.len()
    }

    /// The number of steps since the last reset.
    pub fn steps(&self) -> usize {
        self.step
    }

    /// The steady-state gain `K` (n × q).
    pub fn gain(&self) -> &DMatrix<f64> {
        &self.model.steady.k
    }

    /// The steady-state prediction-error covariance `P`.
    pub fn covariance(&self) -> &DMatrix<f64> {
        &self.model.p
    }

    /// The innovation covariance `S` of the step just taken (steady-state after the schedule).
    pub fn innovation_covariance(&self) -> DMatrix<f64> {
        let g = self.gain_at(self.step.saturating_sub(1));
        let l = g.s.l();
        &l * l.transpose()
    }

    /// Copy the estimate and the position in the gain schedule of another predictor of the same
    /// dimension (interaction between the predictors of a bank: a hypothesis restarts from the
    /// estimate of another).
    pub fn copy_estimate_from(&mut self, other: &KalmanPredictor) {
        self.x.copy_from(&other.x);
        self.step = other.step;
    }

    /// The steady-state innovation covariance `S = C P Cᵀ + R` (q × q), the one every step after
    /// the schedule has.
    pub fn innovation_covariance_steady(&self) -> DMatrix<f64> {
        let l = self.model.steady.s.l();
        &l * l.transpose()
    }

    fn gain_at(&self, k: usize) -> &Gain {
        self.schedule.get(k).unwrap_or(&self.model.steady)
    }

    /// `log N(r; 0, S)` for the innovation `r` (q entries) of the step just taken:
    /// `−½ (ln det 2πS + rᵀ S⁻¹ r)`. `O(q²)`; `−∞` for a vector of the wrong length.
    pub fn log_likelihood_vec(&self, r: &[f64]) -> f64 {
        let g = self.gain_at(self.step.saturating_sub(1));
        if r.len() != self.model.c.nrows() {
            return f64::NEG_INFINITY;
        }
        // rᵀ S⁻¹ r = |L⁻¹ r|² with S = L Lᵀ.
        let w =
            g.s.l_dirty()
                .solve_lower_triangular(&DVector::from_column_slice(r))
                .map_or(f64::INFINITY, |w| w.norm_squared());
        -0.5 * (g.log_det_2pi_s + w)
    }
}

impl PointObserver for KalmanPredictor {
    fn n(&self) -> usize {
        self.x.nrows()
    }

    fn inputs(&self) -> usize {
        self.model.b.ncols()
    }

    fn outputs(&self) -> usize {
        self.model.c.nrows()
    }

    fn reset(&mut self, x0: &DVector<f64>) -> Result<(), InputError> {
        crate::util::check_vec("x0", x0, self.n())?;
        self.x.copy_from(x0);
        self.step = 0;
        Ok(())
    }

    fn step(&mut self, u: f64, y: f64) -> Result<f64, InputError> {
        let mut r = [0.0];
        self.step_vec(&[u], &[y], &mut r)?;
        Ok(r[0])
    }

    /// `r = y − C x̂`, then `x̂ ← A x̂ + B u + K_k r`. `O(n² + n (r + q))`, no allocation.
    fn step_vec(&mut self, u: &[f64], y: &[f64], r: &mut [f64]) -> Result<(), InputError> {
        check_step_lengths((self.inputs(), self.outputs()), u, y, &[r])?;
        let k = &self.schedule.get(self.step).unwrap_or(&self.model.steady).k;
        predictor_step(
            (&self.model.a, &self.model.b, &self.model.c, k),
            &self.x,
            (u, y),
            &mut self.r,
            &mut self.scratch,
        )?;
        std::mem::swap(&mut self.x, &mut self.scratch);
        self.step = self.step.saturating_add(1);
        r.copy_from_slice(self.r.as_slice());
        Ok(())
    }

    fn estimate(&self) -> &DVector<f64> {
        &self.x
    }
}
