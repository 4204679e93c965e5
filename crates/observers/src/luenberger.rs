//! The discrete-time Luenberger observer on the zero-order-hold model.

use nalgebra::{Complex, DMatrix, DVector, Dim, Dyn, Matrix, RawStorage};

use crate::discretise::Discrete;
use crate::error::{DesignError, InputError};
use crate::harmonic::HarmonicForcing;
use crate::place::{Placement, PlacementOptions, place_observer_with};
use crate::traits::{PointObserver, check_step_lengths, predictor_step};
use crate::util::{all_finite, check_vec, exp_complex};

/// A Luenberger observer in *predictor* form on the sampled plant `x_{k+1} = A x_k + B u_k + w_k`,
/// `y_k = H x_k + v_k`, with r inputs and q outputs (`B` n × r, `H` q × n, `L` n × q; one of each
/// in the paper's case):
///
/// ```text
/// r_k     = y_k − H x̂_k                       (residual, from the prediction of x_k)
/// x̂_{k+1} = A x̂_k + B u_k + L r_k
/// ```
///
/// so the error `e_k = x_k − x̂_k` obeys `e_{k+1} = (A − L H) e_k + w_k − L v_k`. The predictor
/// form is chosen because its residual at step k uses only information up to step k − 1, which
/// makes the residual a one-step prediction error (the quantity a bank of observers compares),
/// and because it is the form the interval observer of this crate bounds.
///
/// The gain places `eig(A − L H)` at `μ_i = e^{λ_i h}` for continuous-time design poles `λ_i`
/// (see [`LuenbergerObserver::new`]).
#[derive(Debug, Clone)]
pub struct LuenbergerObserver {
    a: DMatrix<f64>,
    b: DMatrix<f64>,
    h: DMatrix<f64>,
    l: DMatrix<f64>,
    x: DVector<f64>,
    scratch: DVector<f64>,
    /// The residual of a step with several outputs.
    r: DVector<f64>,
    placement: Option<Placement>,
    /// The known part of a harmonic disturbance, fed forward (see [`LuenbergerObserver::with_forcing`]).
    forcing: Option<Box<HarmonicForcing>>,
    /// The sample index of the next measurement (advanced by every step, kept by `reset`).
    clock: u64,
}

impl LuenbergerObserver {
    /// Design the observer for continuous-time poles.
    ///
    /// # What it computes
    /// The gain `L` with `eig(A − L H) = {e^{λ_i h}}` by [`place_observer_with`] (default options:
    /// better-conditioned route, verified eigenvalues), with the estimate set to zero.
    ///
    /// # Arguments
    /// * `model`: the sampled plant (from [`discretise`](crate::discretise())).
    /// * `h`: the q × n output matrix `H` (a row for one output).
    /// * `poles`: n continuous-time design poles `λ_i` (real, or complex in conjugate pairs);
    ///   stable poles (`Re λ < 0`) give `|μ_i| < 1`. With several outputs they must be distinct
    ///   (the Sylvester route of [`place_observer_with`]).
    ///
    /// # Returns
    /// The observer, or a [`DesignError`] (bad shape, non-finite `H`, placement failure).
    ///
    /// # Complexity
    /// `O(n³)`.
    ///
    /// # Example
    /// ```
    /// use nalgebra::{dmatrix, dvector, RowDVector};
    /// use dyndiag_observers::{discretise, LuenbergerObserver, PointObserver};
    ///
    /// let model = discretise(&dmatrix![0.0, 1.0; -2.0, -3.0], &dvector![0.0, 1.0], &dmatrix![0.0; 1.0], 0.05).unwrap();
    /// let h = RowDVector::from_row_slice(&[1.0, 0.0]);
    /// let mut obs = LuenbergerObserver::new(&model, &h, &[-8.0, -9.0]).unwrap();
    /// // Noise-free plant from x0 = (1, 0): the residual decays to zero.
    /// let mut x = dvector![1.0, 0.0];
    /// let mut r = 0.0;
    /// for _ in 0..200 {
    ///     r = obs.step(0.0, (&h * &x)[0]).unwrap();
    ///     x = &model.a * &x;
    /// }
    /// assert!(r.abs() < 1e-9);
    /// ```
    ///
    /// # Reference
    /// D. G. Luenberger, "Observing the state of a linear system", IEEE Trans. Military
    /// Electronics 8 (1964) 74–80; G. Franklin, J. Powell, M. Workman, *Digital Control of
    /// Dynamic Systems*, 3rd ed., ch. 8 (prediction estimators).
    pub fn new<P: Copy + Into<Complex<f64>>, R: Dim, S: RawStorage<f64, R, Dyn>>(
        model: &Discrete,
        h: &Matrix<f64, R, Dyn, S>,
        poles: &[P],
    ) -> Result<Self, DesignError> {
        let n = model.n();
        let h = check_output(h, n)?;
        if poles.len() != n {
            return Err(DesignError::PoleCount {
                expected: n,
                found: poles.len(),
            });
        }
        let mu: Vec<Complex<f64>> = poles.iter().map(|&p| exp_complex(p.into(), model.step)).collect();
        let placement = place_observer_with(&model.a, &h, &mu, &PlacementOptions::default())?;
        let mut obs = Self::from_gain(model, &h, &placement.gain)?;
        obs.placement = Some(placement);
        Ok(obs)
    }

    /// Build the observer from a given gain `L` (no placement, no check of stability).
    ///
    /// # Arguments
    /// * `model`: the sampled plant; `h`: the output matrix (q × n, a row for one output); `l`:
    ///   the gain (n × q, a vector for one output).
    ///
    /// # Returns
    /// The observer with a zero estimate, or a [`DesignError`] for bad shapes or values.
    ///
    /// # Complexity
    /// `O(n²)`.
    ///
    /// # Example
    /// ```
    /// use nalgebra::{dmatrix, dvector, RowDVector};
    /// use dyndiag_observers::{discretise, LuenbergerObserver, PointObserver};
    ///
    /// let model = discretise(&dmatrix![-1.0], &dvector![1.0], &dmatrix![1.0], 0.1).unwrap();
    /// let mut obs = LuenbergerObserver::from_gain(&model, &RowDVector::from_row_slice(&[1.0]), &dvector![0.5]).unwrap();
    /// assert_eq!(obs.step(0.0, 2.0).unwrap(), 2.0);
    /// assert!((obs.estimate()[0] - 1.0).abs() < 1e-15);
    /// ```
    ///
    /// # Reference
    /// Luenberger (1964).
    pub fn from_gain<R: Dim, S: RawStorage<f64, R, Dyn>, C: Dim, T: RawStorage<f64, Dyn, C>>(
        model: &Discrete,
        h: &Matrix<f64, R, Dyn, S>,
        l: &Matrix<f64, Dyn, C, T>,
    ) -> Result<Self, DesignError> {
        let n = model.n();
        let h = check_output(h, n)?;
        let q = h.nrows();
        if l.shape() != (n, q) {
            return Err(DesignError::Shape {
                what: "L",
                expected: (n, q),
                found: l.shape(),
            });
        }
        if !all_finite(l.iter()) {
            return Err(DesignError::NonFinite { what: "L" });
        }
        if !(all_finite(model.a.iter()) && all_finite(model.b.iter())) {
            return Err(DesignError::NonFinite { what: "model" });
        }
        Ok(LuenbergerObserver {
            a: model.a.clone(),
            b: model.b.clone(),
            h,
            l: DMatrix::from_fn(n, q, |i, j| l[(i, j)]),
            x: DVector::zeros(n),
            scratch: DVector::zeros(n),
            r: DVector::zeros(q),
            placement: None,
            forcing: None,
            clock: 0,
        })
    }

    /// The gain `L` (n × q).
    pub fn gain(&self) -> &DMatrix<f64> {
        &self.l
    }

    /// The sampled model the observer runs on: `(A, B, H)` (n × n, n × r, q × n).
    pub fn model(&self) -> (&DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>) {
        (&self.a, &self.b, &self.h)
    }

    /// The harmonic forcing fed forward, if any ([`with_forcing`](Self::with_forcing)), in its
    /// current state (its phases as the steps so far left them).
    pub fn forcing(&self) -> Option<&HarmonicForcing> {
        self.forcing.as_deref()
    }

    /// Feed the known part `f_k` of a harmonic disturbance forward:
    /// `x̂_{k+1} = A x̂_k + B u_k + f_k + L r_k`, with `k` the observer's clock (the number of steps
    /// since construction or [`set_clock`](Self::set_clock); [`reset`](PointObserver::reset)
    /// keeps it, since it is the plant's time, not the estimate's). The error then obeys
    /// `e_{k+1} = (A − L H) e_k + (w_k − f_k) − L v_k`: only the unknown part of the disturbance
    /// drives it. This is the Luenberger bank given the same disturbance knowledge as an interval
    /// bank with [`IntervalObserver::with_harmonics`](crate::IntervalObserver::with_harmonics).
    ///
    /// # Errors
    /// [`DesignError::Shape`] if the forcing's state dimension differs.
    ///
    /// # Complexity
    /// Each step then costs `O(n² + H n)` more for `H` components.
    pub fn with_forcing(mut self, forcing: &HarmonicForcing) -> Result<Self, DesignError> {
        let n = self.x.nrows();
        if forcing.n() != n {
            return Err(DesignError::Shape {
                what: "harmonic forcing",
                expected: (n, 1),
                found: (forcing.n(), 1),
            });
        }
        self.forcing = Some(Box::new(forcing.clone()));
        Ok(self)
    }

    /// The sample index of the next measurement.
    pub fn clock(&self) -> u64 {
        self.clock
    }

    /// Set the sample index of the next measurement (for a run that does not start at `t = 0`).
    pub fn set_clock(&mut self, k: u64) {
        self.clock = k;
    }

    /// The verified placement (route, condition number, eigenvalues) when built by
    /// [`LuenbergerObserver::new`].
    pub fn placement(&self) -> Option<&Placement> {
        self.placement.as_ref()
    }
}

/// `H` (q × n, q ≥ 1, finite) as a matrix.
pub(crate) fn check_output<R: Dim, S: RawStorage<f64, R, Dyn>>(
    h: &Matrix<f64, R, Dyn, S>,
    n: usize,
) -> Result<DMatrix<f64>, DesignError> {
    let q = h.nrows();
    if h.ncols() != n || q == 0 {
        return Err(DesignError::Shape {
            what: "H",
            expected: (q.max(1), n),
            found: h.shape(),
        });
    }
    if !all_finite(h.iter()) {
        return Err(DesignError::NonFinite { what: "H" });
    }
    Ok(DMatrix::from_fn(q, n, |i, j| h[(i, j)]))
}

impl PointObserver for LuenbergerObserver {
    fn n(&self) -> usize {
        self.x.nrows()
    }

    fn inputs(&self) -> usize {
        self.b.ncols()
    }

    fn outputs(&self) -> usize {
        self.h.nrows()
    }

    /// `r = y − H x̂`, then `x̂ ← A x̂ + B u + L r`. `O(n² + n (r + q))`, no allocation.
    fn step_vec(&mut self, u: &[f64], y: &[f64], r: &mut [f64]) -> Result<(), InputError> {
        check_step_lengths((self.inputs(), self.outputs()), u, y, &[r])?;
        if u.len() == 1 && y.len() == 1 {
            r[0] = self.step(u[0], y[0])?;
            return Ok(());
        }
        predictor_step(
            (&self.a, &self.b, &self.h, &self.l),
            &self.x,
            (u, y),
            &mut self.r,
            &mut self.scratch,
        )?;
        if let Some(f) = self.forcing.as_mut() {
            f.add_known(self.clock, &mut self.scratch);
        }
        std::mem::swap(&mut self.x, &mut self.scratch);
        self.clock += 1;
        r.copy_from_slice(self.r.as_slice());
        Ok(())
    }

    fn reset(&mut self, x0: &DVector<f64>) -> Result<(), InputError> {
        check_vec("x0", x0, self.n())?;
        self.x.copy_from(x0);
        Ok(())
    }

    /// `r = y − H x̂`, then `x̂ ← A x̂ + B u + L r`; returns `r`. `O(n²)`, no allocation.
    fn step(&mut self, u: f64, y: f64) -> Result<f64, InputError> {
        check_step_lengths((self.inputs(), self.outputs()), &[u], &[y], &[])?;
        if !u.is_finite() {
            return Err(InputError::NonFinite { what: "u" });
        }
        if !y.is_finite() {
            return Err(InputError::NonFinite { what: "y" });
        }
        let r = y - self.h.row(0).dot(&self.x.transpose());
        self.scratch.gemv(1.0, &self.a, &self.x, 0.0);
        self.scratch.axpy(u, &self.b.column(0), 1.0);
        self.scratch.axpy(r, &self.l.column(0), 1.0);
        if let Some(f) = self.forcing.as_mut() {
            f.add_known(self.clock, &mut self.scratch);
        }
        std::mem::swap(&mut self.x, &mut self.scratch);
        self.clock += 1;
        Ok(r)
    }

    fn estimate(&self) -> &DVector<f64> {
        &self.x
    }
}
