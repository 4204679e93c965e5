//! The discrete-time interval observer in diagonalising coordinates (Mazenc–Bernard type).

use nalgebra::{Complex, DMatrix, DVector, Dim, Dyn, Matrix, RawStorage};
use wide::f64x4;

use crate::checks::{check_non_negative, check_plant, check_pole, check_pole_count};
use crate::discretise::Discrete;
use crate::error::{DesignError, InputError};
use crate::harmonic::{HarmonicForcing, ProjectedForcing};
use crate::lanes::{
    BoundingLanes, Lanes, LanesConsistency, amax, by_dim, dim, gemv, gemv_sub, read_lane, splat_all,
    write_lane,
};
use crate::place::sylvester_form;
use crate::rank::{default_rank_tolerance, observability_matrix};
use crate::traits::{BoundingObserver, Consistency, check_step_lengths};
use crate::util::{
    all_finite, check_box, cond2, max_abs, neg_part, norm_inf, pos_part, rank_from_singular_values,
    singular_values,
};

/// Options of [`IntervalObserver::with_options`]. Construct with [`IntervalOptions::default`] and
/// the `with_*` methods; new fields may be added.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct IntervalOptions {
    /// Largest accepted `cond₂(T)` (default `10¹⁰`). The envelope widths grow roughly in
    /// proportion to `cond(T)`, so a design near this limit is valid but uninformative.
    pub max_cond: f64,
    /// Assumed entrywise accuracy of the sampled model, relative to the largest entry:
    /// `|A_true − A| ≤ δ max|A|`, `|B_true − B| ≤ δ max|B|` (default `δ = 10⁻¹⁴`, about 45 units
    /// of rounding, above the accuracy of the matrix exponential for well-conditioned `F h`).
    /// Covered in every step; set 0 to trust the model exactly.
    pub model_rel_error: f64,
}

impl Default for IntervalOptions {
    fn default() -> Self {
        IntervalOptions {
            max_cond: 1e10,
            model_rel_error: 1e-14,
        }
    }
}

impl IntervalOptions {
    /// Set the condition-number limit.
    #[must_use]
    pub fn with_max_cond(mut self, max_cond: f64) -> Self {
        self.max_cond = max_cond;
        self
    }

    /// Set the assumed model accuracy.
    #[must_use]
    pub fn with_model_rel_error(mut self, model_rel_error: f64) -> Self {
        self.model_rel_error = model_rel_error;
        self
    }
}

/// Predicted steady-state widths of an [`IntervalObserver`]'s envelopes (exact for the width
/// recursion, which does not depend on the data).
#[derive(Debug, Clone, PartialEq)]
pub struct SteadyState {
    /// `δz = (I − Λ)⁻¹ (|T| Δw + 2 |M| V)`: widths of the bounds on `z = T x`.
    pub z: DVector<f64>,
    /// `|T⁻¹| δz`: widths of the bounds on `x`.
    pub x: DVector<f64>,
    /// `|H T⁻¹| δz + 2V`: width of the consistency interval of `y` (the widest output's when
    /// there are several).
    pub y: f64,
    /// The width of every output's consistency interval (q of them).
    pub outputs: DVector<f64>,
}

/// The harmonic part of an interval observer's disturbance, projected on `z = T x`.
#[derive(Debug, Clone)]
struct HarmonicTerm {
    proj: ProjectedForcing,
    /// Model-accuracy allowance of the responses: δ |T| Σ a_hi max(|S|, |C|).
    model: DVector<f64>,
    lo: DVector<f64>,
    hi: DVector<f64>,
}

/// A discrete-time interval observer for the sampled plant
/// `x_{k+1} = A x_k + B u_k + w_k`, `y_k = H x_k + v_k`, with `w_k` in the box given by bounds on
/// the disturbance `d(t)` (see [`Discrete::disturbance_box`]) and `|v_k| ≤ V` componentwise; r
/// inputs and q outputs (`B` n × r, `H` q × n, `M` and `L` n × q, `V` of q bounds; one of each in the
/// paper's case, and every formula below reads the same with vectors).
///
/// # Construction (diagonalising change of coordinates)
/// For real, distinct, negative continuous-time design poles `λ_i`, let `μ_i = e^{λ_i h} ∈ (0, 1)`
/// and `Λ = diag(μ)`. Solve `T A − Λ T = M H` row by row, `t_i = m_i H (A − μ_i I)⁻¹`, with
/// `m_i > 0` normalising every row of `T` to unit length, and put `L = T⁻¹ M`. Then
/// `T (A − L H) T⁻¹ = Λ ≥ 0`, and `z = T x` obeys
///
/// ```text
/// z_{k+1} = Λ z_k + T B u_k + M (y_k − v_k) + T w_k.
/// ```
///
/// Since `Λ` is non-negative (the discrete-time analogue of a cooperative system), bounds
/// propagate monotonically (`A⁺ = max(A, 0)`, `A⁻ = A⁺ − A`):
///
/// ```text
/// z_hi' = Λ z_hi + T B u + M y + T⁺ w_hi − T⁻ w_lo + |M| V
/// z_lo' = Λ z_lo + T B u + M y + T⁺ w_lo − T⁻ w_hi − |M| V
/// x_hi  = (T⁻¹)⁺ z_hi − (T⁻¹)⁻ z_lo,      x_lo = (T⁻¹)⁺ z_lo − (T⁻¹)⁻ z_hi
/// ```
///
/// initialised by `z_hi = T⁺ x_hi0 − T⁻ x_lo0`, `z_lo = T⁺ x_lo0 − T⁻ x_hi0`.
///
/// *Why the bounds hold* (induction on k): for any `x` in a box `[lo, hi]`,
/// `T⁺ lo − T⁻ hi ≤ T x ≤ T⁺ hi − T⁻ lo` (split `T = T⁺ − T⁻`, both non-negative), which gives the
/// initial z box, the `T w_k` terms for `w_k` in its box, and (with `T⁻¹`) the x box; `−M v_k`
/// lies in `[−|M| V, |M| V]`; and `μ_i ≥ 0` preserves `z_lo,i ≤ z_i ≤ z_hi,i` under
/// multiplication. The measurement `y_k` enters both bounds identically, so it needs no bound. The sampled
/// implementation keeps the guarantee because the model is the exact ZOH model and `w_k`'s box is
/// a proven bound (no continuous-time positivity argument is discretised).
///
/// # Order of operations in [`step`](BoundingObserver::step)`(u_k, y_k)`
/// 1. reject non-finite `u_k`, `y_k` (state unchanged);
/// 2. from the current bounds on `z_k`, the consistency interval
///    `[c⁺ z_lo − c⁻ z_hi − V, c⁺ z_hi − c⁻ z_lo + V]` with `c = H T⁻¹` (never wider than the one
///    obtained from the x box), one per output; `y_k` is **tested before it is used**, and is
///    consistent when every output lies in its interval;
/// 3. the bounds are updated with `u_k`, `y_k` to bounds on `z_{k+1}`, then on `x_{k+1}`.
///
/// After `k` steps, [`bounds`](BoundingObserver::bounds) bound `x_k`. An inconsistent
/// measurement falsifies the model hypothesis; the update is still performed (the bounds are then
/// no longer guaranteed, which matters only if the hypothesis is reconsidered: call
/// [`reset`](BoundingObserver::reset)).
///
/// # Guarantee
/// If the plant satisfies the model, `x_lo0 ≤ x_0 ≤ x_hi0`, `d_lo ≤ d(t) ≤ d_hi`, `|v_k| ≤ V` and
/// `u` is held over each step, then `x_lo ≤ x_k ≤ x_hi` and every measurement is consistent, at
/// every step. In floating point the residual of the computed Sylvester equation, the inexactness
/// of the computed `T⁻¹`, the assumed model accuracy ([`IntervalOptions::model_rel_error`]) and
/// the rounding of each update are bounded and added to the bounds every step (cost `O(n²)`), so
/// the guarantee survives rounding for all practical purposes (no directed rounding is used, so it
/// is not a machine-checked enclosure).
///
/// # Complexity
/// Construction `O(n³)`; each step `O(n²)` without allocation.
///
/// # Reference
/// F. Mazenc and O. Bernard, "Interval observers for linear time-invariant systems with
/// disturbances", Automatica 47 (2011) 140–147; D. Efimov and T. Raïssi, "Design of interval
/// observers for uncertain dynamical systems", Autom. Remote Control 77 (2016) 191–225;
/// F. Mazenc, T. N. Dinh, S.-I. Niculescu, "Interval observers for discrete-time systems",
/// Int. J. Robust Nonlinear Control 24 (2014) 2867–2890.
#[derive(Debug, Clone)]
pub struct IntervalObserver {
    n: usize,
    mu: DVector<f64>,
    t: DMatrix<f64>,
    t_inv: DMatrix<f64>,
    t_pos: DMatrix<f64>,
    t_neg: DMatrix<f64>,
    t_inv_pos: DMatrix<f64>,
    t_inv_neg: DMatrix<f64>,
    t_inv_abs: DMatrix<f64>,
    /// n × q.
    m: DMatrix<f64>,
    gain: DMatrix<f64>,
    /// n × r.
    tb: DMatrix<f64>,
    tb_abs: DMatrix<f64>,
    /// q × n.
    c: DMatrix<f64>,
    c_mag: DMatrix<f64>,
    c_pos: DMatrix<f64>,
    c_neg: DMatrix<f64>,
    /// The noise bound of every output.
    v: DVector<f64>,
    w_lo: DVector<f64>,
    w_hi: DVector<f64>,
    /// T⁺ w_hi − T⁻ w_lo + |M| V and T⁺ w_lo − T⁻ w_hi − |M| V.
    k_hi: DVector<f64>,
    k_lo: DVector<f64>,
    /// |T| max(|w_lo|, |w_hi|) + |M| V (for the rounding allowance).
    k_abs: DVector<f64>,
    /// Bound of the Sylvester residual (with its own rounding), applied to |x|.
    r_abs: DMatrix<f64>,
    /// |T| 𝟙 (for the model-accuracy allowance).
    t_rowsum: DVector<f64>,
    model_a: f64,
    model_b: f64,
    /// The assumed relative model accuracy δ.
    model_rel: f64,
    allowance_gain: f64,
    /// Row sums of a bound of |I − T⁻¹ T| and its ∞-norm.
    e_rowsum: DVector<f64>,
    e_norm: f64,
    /// |H| · e_rowsum, per output.
    h_e: DVector<f64>,
    gamma: f64,
    cond: f64,
    // State.
    z_lo: DVector<f64>,
    z_hi: DVector<f64>,
    x_lo: DVector<f64>,
    x_hi: DVector<f64>,
    all_consistent: bool,
    steps: u64,
    /// Time-varying harmonic disturbance bounds (see [`IntervalObserver::with_harmonics`]).
    harmonic: Option<Box<HarmonicTerm>>,
    /// The sample index of the next measurement (advanced by every step, kept by `reset`).
    clock: u64,
    /// `max(|z_lo|, |z_hi|)` of the current z box and the bound on `‖x‖∞` it gives (see
    /// [`StepConsts::z_summary`]): computed with the box, used by the next consistency interval.
    zmag: DVector<f64>,
    z_xinf: f64,
    /// This sample's harmonic ranges (with their model allowance), zero without harmonics.
    h_lo: DVector<f64>,
    h_hi: DVector<f64>,
    /// The step's constants as the step reads them.
    consts: StepConsts<f64>,
    // Scratch.
    s1: DVector<f64>,
    s3: DVector<f64>,
    y_lo: DVector<f64>,
    y_hi: DVector<f64>,
}

/// The constants of an interval observer's step, as the step reads them: one value per run
/// (`T = f64`, the observer's own) or splatted to every lane once (`T = f64x4`, its lanes), so that
/// the step converts nothing. Matrices column-major, but `c⁺`, `c⁻`, `|c|` (q × n) row-major.
#[derive(Debug, Clone, Default)]
struct StepConsts<T> {
    n: usize,
    /// Inputs r and outputs q.
    inputs: usize,
    outputs: usize,
    t_inv_abs: Vec<T>,
    t_inv_pos: Vec<T>,
    /// `−(T⁻¹)⁻` (exact), as [`gemv_sub`] takes it.
    t_inv_neg_neg: Vec<T>,
    r_abs: Vec<T>,
    c_pos: Vec<T>,
    c_neg: Vec<T>,
    c_mag: Vec<T>,
    mu: Vec<T>,
    tb: Vec<T>,
    tb_abs: Vec<T>,
    m: Vec<T>,
    m_abs: Vec<T>,
    k_abs: Vec<T>,
    k_hi: Vec<T>,
    k_lo: Vec<T>,
    t_rowsum: Vec<T>,
    e_rowsum: Vec<T>,
    /// `1 − ‖E‖∞`.
    one_e: T,
    /// Per output.
    v: Vec<T>,
    h_e: Vec<T>,
    gamma: T,
    model_a: T,
    model_b: T,
}

impl IntervalObserver {
    /// Design the interval observer with the default [`IntervalOptions`]. See
    /// [`IntervalObserver::with_options`].
    ///
    /// # Arguments
    /// * `model`: the sampled plant (from [`discretise`](crate::discretise())).
    /// * `h`: the q × n output matrix `H` (a row for one output).
    /// * `poles`: n continuous-time design poles, real, distinct and negative.
    /// * `d_lo`, `d_hi`: bounds of the p disturbance channels, `d_lo ≤ d(t) ≤ d_hi`.
    /// * `v_bound`: the measurement-noise bound `V ≥ 0` (of every output; see
    ///   [`with_noise_bounds`](Self::with_noise_bounds) for one bound per output).
    ///
    /// # Returns
    /// The observer, or a [`DesignError`]. Its bounds are the zero box until
    /// [`reset`](BoundingObserver::reset) sets the initial box.
    ///
    /// # Complexity
    /// `O(n³)`.
    ///
    /// # Example
    /// ```
    /// use nalgebra::{dmatrix, dvector, RowDVector};
    /// use dyndiag_observers::{discretise, BoundingObserver, IntervalObserver};
    ///
    /// let f = dmatrix![0.0, 1.0; -2.0, -3.0];
    /// let model = discretise(&f, &dvector![0.0, 1.0], &dmatrix![0.0; 1.0], 0.05).unwrap();
    /// let h = RowDVector::from_row_slice(&[1.0, 0.0]);
    /// let mut obs = IntervalObserver::new(&model, &h, &[-4.0, -6.0], &dvector![-0.1], &dvector![0.1], 0.01).unwrap();
    /// obs.reset(&dvector![-1.0, -1.0], &dvector![1.0, 1.0]).unwrap();
    /// // The plant at rest at the origin, measured without noise.
    /// for _ in 0..400 {
    ///     assert!(obs.step(0.0, 0.0).unwrap().consistent);
    /// }
    /// let (lo, hi) = obs.bounds();
    /// assert!(lo[0] <= 0.0 && 0.0 <= hi[0] && hi[0] - lo[0] < 0.2);
    /// // The widths reach the predicted steady state.
    /// assert!(((hi - lo) - obs.steady_state().x).amax() < 1e-6);
    /// ```
    ///
    /// # Reference
    /// Mazenc and Bernard (2011), see [`IntervalObserver`].
    pub fn new<P: Copy + Into<Complex<f64>>, R: Dim, S: RawStorage<f64, R, Dyn>>(
        model: &Discrete,
        h: &Matrix<f64, R, Dyn, S>,
        poles: &[P],
        d_lo: &DVector<f64>,
        d_hi: &DVector<f64>,
        v_bound: f64,
    ) -> Result<Self, DesignError> {
        Self::with_options(model, h, poles, d_lo, d_hi, v_bound, &IntervalOptions::default())
    }

    /// Design the interval observer.
    ///
    /// # What it computes
    /// `μ_i = e^{λ_i h}`, the row-normalised Sylvester solution `T`, `M`, the gain `L = T⁻¹ M`,
    /// the box of the one-step disturbance and all constant terms of the bound recursion (see
    /// [`IntervalObserver`]). The bounds rest on the identity `T A = Λ T + M H + R`, whose
    /// computed residual `R` is bounded and compensated in every step; `L` itself is not used by
    /// the bounds (it is the gain of the equivalent observer in original coordinates).
    ///
    /// # Arguments
    /// As [`IntervalObserver::new`], plus `options`.
    ///
    /// # Returns
    /// The observer (bounds zero until [`reset`](BoundingObserver::reset)), or a [`DesignError`]:
    /// shapes, non-finite values, a bad bound (`d_lo > d_hi`, `V < 0`), a wrong pole count,
    /// complex (`ComplexPole`), non-negative (`NonNegativePole`) or repeated (`RepeatedPole`, also
    /// when `e^{λ_i h}` coincide numerically) poles, `(A, H)` not observable, `μ_i` an eigenvalue
    /// of `A` (`PoleIsEigenvalue`), `cond(T)` above `options.max_cond` (`IllConditioned`, with
    /// the value), or a failed eigenvalue check (`Placement(Inaccurate)`).
    ///
    /// # Complexity
    /// `O(n³)`.
    ///
    /// # Example
    /// ```
    /// use nalgebra::{dmatrix, dvector, RowDVector};
    /// use dyndiag_observers::{discretise, DesignError, IntervalObserver, IntervalOptions};
    ///
    /// let model = discretise(&dmatrix![0.0, 1.0; -2.0, -3.0], &dvector![0.0, 1.0], &dmatrix![0.0; 1.0], 0.05).unwrap();
    /// let h = RowDVector::from_row_slice(&[1.0, 0.0]);
    /// let (lo, hi) = (dvector![-0.1], dvector![0.1]);
    /// let strict = IntervalOptions::default().with_max_cond(10.0);
    /// // Close poles make T nearly singular.
    /// let err = IntervalObserver::with_options(&model, &h, &[-4.0, -4.001], &lo, &hi, 0.01, &strict).unwrap_err();
    /// assert!(matches!(err, DesignError::IllConditioned { cond, .. } if cond > 10.0));
    /// ```
    ///
    /// # Reference
    /// Mazenc and Bernard (2011); Bhattacharyya and de Souza (1982) for the Sylvester route.
    pub fn with_options<P: Copy + Into<Complex<f64>>, R: Dim, S: RawStorage<f64, R, Dyn>>(
        model: &Discrete,
        h: &Matrix<f64, R, Dyn, S>,
        poles: &[P],
        d_lo: &DVector<f64>,
        d_hi: &DVector<f64>,
        v_bound: f64,
        options: &IntervalOptions,
    ) -> Result<Self, DesignError> {
        let v = DVector::from_element(h.nrows(), v_bound);
        Self::with_noise_bounds(model, h, poles, d_lo, d_hi, &v, options)
    }

    /// Design the interval observer of a plant with several outputs, each with its own noise bound
    /// `|v_k,i| ≤ V_i`: as [`with_options`](Self::with_options) (which gives every output the same
    /// bound), with `v_bound` of q entries. The rows of `M` are chosen as in
    /// [`place_observer_with`](crate::place_observer_with) (far from the span of the rows before
    /// them) and then normalised; a measurement is consistent when every output lies in its own
    /// interval.
    ///
    /// # Errors
    /// As [`with_options`](Self::with_options), and [`DesignError::Shape`] if `v_bound` does not
    /// have one entry per row of `h`.
    ///
    /// # Complexity
    /// `O(n³ q)`.
    ///
    /// # Example
    /// ```
    /// use nalgebra::{dmatrix, dvector};
    /// use dyndiag_observers::{discretise, BoundingObserver, IntervalObserver, IntervalOptions};
    ///
    /// let f = dmatrix![0.0, 1.0; -2.0, -3.0];
    /// let model = discretise(&f, &dmatrix![0.0, 0.0; 1.0, 1.0], &dmatrix![0.0; 1.0], 0.05).unwrap();
    /// let h = dmatrix![1.0, 0.0; 0.0, 1.0];
    /// let mut obs = IntervalObserver::with_noise_bounds(
    ///     &model, &h, &[-4.0, -6.0], &dvector![-0.1], &dvector![0.1], &dvector![0.01, 0.02],
    ///     &IntervalOptions::default(),
    /// ).unwrap();
    /// obs.reset(&dvector![-1.0, -1.0], &dvector![1.0, 1.0]).unwrap();
    /// let (mut lo, mut hi) = ([0.0; 2], [0.0; 2]);
    /// // The plant at rest at the origin, measured without noise, both inputs zero.
    /// for _ in 0..400 {
    ///     assert!(obs.step_vec(&[0.0, 0.0], &[0.0, 0.0], &mut lo, &mut hi).unwrap());
    /// }
    /// assert!(lo[1] <= 0.0 && 0.0 <= hi[1] && hi[1] - lo[1] < 0.5);
    /// ```
    pub fn with_noise_bounds<P: Copy + Into<Complex<f64>>, R: Dim, S: RawStorage<f64, R, Dyn>>(
        model: &Discrete,
        h: &Matrix<f64, R, Dyn, S>,
        poles: &[P],
        d_lo: &DVector<f64>,
        d_hi: &DVector<f64>,
        v_bound: &DVector<f64>,
        options: &IntervalOptions,
    ) -> Result<Self, DesignError> {
        let (n, h) = check_plant(model, h)?;
        let h = &h;
        let q = h.nrows();
        let a = &model.a;
        if v_bound.nrows() != q {
            return Err(DesignError::Shape {
                what: "V",
                expected: (q, 1),
                found: v_bound.shape(),
            });
        }
        for &v in v_bound.iter() {
            check_non_negative("V", v)?;
        }
        if !(options.max_cond.is_finite() && options.max_cond >= 1.0) {
            return Err(DesignError::BadBound {
                what: "max_cond",
                detail: format!("must be finite and ≥ 1, got {}", options.max_cond),
            });
        }
        let delta = options.model_rel_error;
        check_non_negative("model_rel_error", delta)?;
        check_pole_count(poles, n)?;
        let (w_lo, w_hi) = model.disturbance_box(d_lo, d_hi)?;

        // Poles.
        let mut mu = DVector::zeros(n);
        for (index, &p) in poles.iter().enumerate() {
            let p = check_pole(index, p, true)?;
            mu[index] = (p.re * model.step).exp();
        }
        for i in 0..n {
            for j in i + 1..n {
                if (mu[i] - mu[j]).abs() <= 1e-12 * mu[i].abs().max(mu[j].abs()).max(f64::MIN_POSITIVE) {
                    return Err(DesignError::RepeatedPole {
                        first: i,
                        second: j,
                        mu: mu[i],
                    });
                }
            }
        }

        // Observability.
        let o = observability_matrix(a, h).map_err(|_| DesignError::NonFinite {
            what: "observability matrix",
        })?;
        let so = singular_values(&o).ok_or(DesignError::NoConvergence)?;
        let rank = rank_from_singular_values(&so, default_rank_tolerance(n));
        if rank < n {
            return Err(DesignError::NotObservable { rank, n });
        }
        // μ_i must not be an eigenvalue of A.
        for index in 0..n {
            let mut s = a.clone();
            for i in 0..n {
                s[(i, i)] -= mu[index];
            }
            let sv = singular_values(&s).ok_or(DesignError::NoConvergence)?;
            if rank_from_singular_values(&sv, 64.0 * n as f64 * f64::EPSILON) < n {
                return Err(DesignError::PoleIsEigenvalue { index, mu: mu[index] });
            }
        }

        // T, M, L.
        let mu_list: Vec<f64> = mu.iter().copied().collect();
        let form = sylvester_form(a, h, &mu_list, &[]).ok_or(DesignError::IllConditioned {
            cond: f64::INFINITY,
            max: options.max_cond,
        })?;
        let (t, m) = (form.t, form.m);
        let cond = cond2(&t).ok_or(DesignError::NoConvergence)?;
        if !(cond.is_finite() && cond <= options.max_cond) {
            return Err(DesignError::IllConditioned {
                cond,
                max: options.max_cond,
            });
        }
        let t_inv = t.clone().try_inverse().filter(|ti| all_finite(ti.iter())).ok_or(
            DesignError::IllConditioned {
                cond,
                max: options.max_cond,
            },
        )?;
        // The bounds never use L: they rest on T A = Λ T + M H + R with the residual R of the
        // computed T bounded and compensated below, so no eigenvalue check of A − L H (which is
        // very sensitive when T is ill-conditioned) is needed for the guarantee.
        let gain = &t_inv * &m;

        // Constant terms.
        // the z update sums n + 4 terms with one input and one output, r + q + 3 more with several
        let gamma = 4.0 * (n + 4).max(model.b.ncols() + q + 3) as f64 * f64::EPSILON;
        let t_pos = pos_part(&t);
        let t_neg = neg_part(&t);
        let t_abs = t.abs();
        let t_inv_pos = pos_part(&t_inv);
        let t_inv_neg = neg_part(&t_inv);
        let t_inv_abs = t_inv.abs();
        let m_abs = m.abs();
        // Model accuracy of the disturbance's mean effect e_int·mid (a constant allowance).
        let mid_sum: f64 = d_lo
            .iter()
            .zip(d_hi.iter())
            .map(|(l, u)| (0.5 * l + 0.5 * u).abs())
            .sum();
        let model_w = delta * max_abs(model.e_int.as_slice()) * mid_sum;
        let t_rowsum = t_abs.column_sum();
        // |M| V: with one output the product of a column and a number, as it always was.
        let m_v = if q == 1 {
            m_abs.column(0) * v_bound[0]
        } else {
            &m_abs * v_bound
        };
        let k_hi = &t_pos * &w_hi - &t_neg * &w_lo + &m_v + &t_rowsum * model_w;
        let k_lo = &t_pos * &w_lo - &t_neg * &w_hi - &m_v - &t_rowsum * model_w;
        let w_mag = w_lo.zip_map(&w_hi, |l, u| l.abs().max(u.abs()));
        let k_abs = &t_abs * &w_mag + &m_v + &t_rowsum * model_w;
        let lambda = DMatrix::from_diagonal(&mu);
        let residual = &t * a - &lambda * &t - &m * h;
        let r_abs =
            residual.abs() + (&t_abs * a.abs() + lambda.abs() * &t_abs + &m_abs * h.abs()) * (2.0 * gamma);
        let e = DMatrix::<f64>::identity(n, n) - &t_inv * &t;
        let e_abs = e.abs() + &t_inv_abs * &t_abs * (2.0 * gamma);
        let e_rowsum = e_abs.column_sum();
        let e_norm = norm_inf(&e_abs);
        if e_norm.is_nan() || e_norm >= 0.5 {
            return Err(DesignError::IllConditioned {
                cond,
                max: options.max_cond,
            });
        }
        let h_e = DVector::from_fn(q, |k, _| h.row(k).abs().dot(&e_rowsum.transpose()));
        let c = h * &t_inv;
        // |H| |T⁻¹|: the magnitude behind c = H T⁻¹ (for the rounding allowance of c z).
        let c_mag = h.abs() * &t_inv_abs;
        let c_pos = c.map(|x| x.max(0.0));
        let c_neg = c.map(|x| (-x).max(0.0));
        let tb = &t * &model.b;
        let tb_abs = &t_abs * model.b.abs();
        // The allowances of a step are proportional to |x|, which is bounded through T⁻¹ by the z
        // box they widen: their steady-state amplification must stay well below 1.
        let model_a = delta * max_abs(a.as_slice());
        let mut k_mat = r_abs.clone();
        for i in 0..n {
            for j in 0..n {
                k_mat[(i, j)] += model_a * t_rowsum[i];
            }
            let s = 1.0 / (1.0 - mu[i]);
            for j in 0..n {
                k_mat[(i, j)] *= s;
            }
        }
        let allowance_gain = norm_inf(&(k_mat * &t_inv_abs)) / (1.0 - e_norm);
        if allowance_gain.is_nan() || allowance_gain >= 0.5 {
            return Err(DesignError::RoundingAmplified { gain: allowance_gain });
        }
        let everything_finite = [&k_hi, &k_lo, &k_abs, &t_rowsum]
            .iter()
            .all(|v| all_finite(v.iter()))
            && all_finite(tb.iter())
            && all_finite(gain.iter())
            && all_finite(r_abs.iter())
            && all_finite(c.iter());
        if !everything_finite {
            return Err(DesignError::NonFinite {
                what: "observer constants",
            });
        }

        Ok(IntervalObserver {
            n,
            mu,
            t,
            t_inv,
            t_pos,
            t_neg,
            t_inv_pos,
            t_inv_neg,
            t_inv_abs,
            m,
            gain,
            tb,
            tb_abs,
            c,
            c_mag,
            c_pos,
            c_neg,
            v: v_bound.clone(),
            w_lo,
            w_hi,
            k_hi,
            k_lo,
            k_abs,
            r_abs,
            t_rowsum,
            model_a,
            allowance_gain,
            model_b: delta * max_abs(model.b.as_slice()),
            model_rel: delta,
            e_rowsum,
            e_norm,
            h_e,
            gamma,
            cond,
            z_lo: DVector::zeros(n),
            z_hi: DVector::zeros(n),
            x_lo: DVector::zeros(n),
            x_hi: DVector::zeros(n),
            all_consistent: true,
            steps: 0,
            harmonic: None,
            clock: 0,
            zmag: DVector::zeros(n),
            z_xinf: 0.0,
            h_lo: DVector::zeros(n),
            h_hi: DVector::zeros(n),
            consts: StepConsts::default(),
            s1: DVector::zeros(n),
            s3: DVector::zeros(n),
            y_lo: DVector::zeros(q),
            y_hi: DVector::zeros(q),
        }
        .with_consts())
    }

    /// The observer with its step's constants taken from its design.
    fn with_consts(mut self) -> Self {
        self.consts = StepConsts::of(&self);
        self
    }

    /// Add time-varying bounds of a harmonic disturbance (known periods; amplitude intervals;
    /// known, partly known or unknown phases) to the observer's constant disturbance box.
    ///
    /// # What it computes
    /// The one-step effect of the harmonics on `z = T x` is `T w_k`, whose exact range at sample
    /// `k` over the amplitude and phase sets is [`ProjectedForcing::range`] of the forcing
    /// projected through `T`; the bound recursion becomes
    ///
    /// ```text
    /// z_hi' = Λ z_hi + T B u + M y + max(T w_k) + (T⁺ w_hi − T⁻ w_lo) + |M| V
    /// z_lo' = Λ z_lo + T B u + M y + min(T w_k) + (T⁺ w_lo − T⁻ w_hi) − |M| V
    /// ```
    ///
    /// with `k` the observer's clock ([`clock`](Self::clock): the number of steps since
    /// construction or [`set_clock`](Self::set_clock); [`reset`](BoundingObserver::reset) keeps it,
    /// since it is the plant's time). The constant box (from `d_lo`, `d_hi` at design) stays for
    /// whatever the harmonics do not describe; give it zero when they describe everything.
    ///
    /// # Guarantee
    /// As for [`IntervalObserver`], when every harmonic of the plant's disturbance has its amplitude
    /// and phase in the given sets and the clock counts the plant's samples from the time origin of
    /// the phases. The responses' accuracy is covered by [`IntervalOptions::model_rel_error`], the
    /// trigonometric rounding by the forcing's allowance.
    ///
    /// # Errors
    /// [`DesignError::Shape`] if the forcing's state dimension differs.
    ///
    /// # Complexity
    /// `O(H n²)` once; each step then costs `O(H n)` more for `H` components.
    pub fn with_harmonics(mut self, forcing: &HarmonicForcing) -> Result<Self, DesignError> {
        let n = self.n;
        if forcing.n() != n {
            return Err(DesignError::Shape {
                what: "harmonic forcing",
                expected: (n, 1),
                found: (forcing.n(), 1),
            });
        }
        let proj = forcing.project(&self.t);
        let model = (self.t.abs() * forcing.magnitude()) * (self.model_rel * (1.0 + self.gamma));
        self.k_abs += proj.magnitude();
        self.harmonic = Some(Box::new(HarmonicTerm {
            proj,
            model,
            lo: DVector::zeros(n),
            hi: DVector::zeros(n),
        }));
        Ok(self.with_consts())
    }

    /// The sample index of the next measurement (see [`with_harmonics`](Self::with_harmonics)).
    pub fn clock(&self) -> u64 {
        self.clock
    }

    /// Set the sample index of the next measurement (for a run that does not start at `t = 0`).
    pub fn set_clock(&mut self, k: u64) {
        self.clock = k;
    }

    /// `cond₂(T)`, the 2-norm condition number of the (row-normalised) change of coordinates.
    pub fn cond_t(&self) -> f64 {
        self.cond
    }

    /// The change of coordinates `T` (`z = T x`), rows of unit length.
    pub fn t(&self) -> &DMatrix<f64> {
        &self.t
    }

    /// The computed inverse `T⁻¹`.
    pub fn t_inv(&self) -> &DMatrix<f64> {
        &self.t_inv
    }

    /// `M = T L` (n × q).
    pub fn m(&self) -> &DMatrix<f64> {
        &self.m
    }

    /// The observer gain `L = T⁻¹ M` (in original coordinates; n × q).
    pub fn gain(&self) -> &DMatrix<f64> {
        &self.gain
    }

    /// The discrete-time poles `μ_i = e^{λ_i h}` (the diagonal of `Λ`).
    pub fn mu(&self) -> &DVector<f64> {
        &self.mu
    }

    /// The box `[w_lo, w_hi]` of the one-step disturbance.
    pub fn disturbance_box(&self) -> (&DVector<f64>, &DVector<f64>) {
        (&self.w_lo, &self.w_hi)
    }

    /// The current bounds `(z_lo, z_hi)` of `z = T x`.
    pub fn z_bounds(&self) -> (&DVector<f64>, &DVector<f64>) {
        (&self.z_lo, &self.z_hi)
    }

    /// The steady-state amplification of the per-step rounding and model-accuracy allowances (see
    /// [`IntervalOptions::model_rel_error`]): the envelopes exceed the exact-arithmetic ones by a
    /// relative amount of about `g / (1 − g)`. Designs with `g ≥ 1/2` are rejected
    /// ([`DesignError::RoundingAmplified`]).
    pub fn allowance_gain(&self) -> f64 {
        self.allowance_gain
    }

    /// Number of steps since the last reset.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The predicted steady-state widths (see [`SteadyState`]): with `Δw = w_hi − w_lo`, the width
    /// of the z bounds obeys exactly `δz_{k+1} = Λ δz_k + |T| Δw + 2|M| V` (up to the allowances,
    /// a relative `g / (1 − g)` with `g` the [`allowance_gain`](Self::allowance_gain)), whose fixed point is `δz = (I − Λ)⁻¹ (|T| Δw + 2|M| V)`;
    /// `δz_k = δz + Λ^k (δz_0 − δz)` converges to it monotonically in every component.
    ///
    /// # Complexity
    /// `O(n²)`.
    pub fn steady_state(&self) -> SteadyState {
        let dw = &self.w_hi - &self.w_lo;
        let mut drive = self.t.abs() * dw + self.m.abs() * (&self.v * 2.0);
        if let Some(hm) = &self.harmonic {
            drive += hm.proj.max_width() + &hm.model * 2.0;
        }
        let z = drive.zip_map(&self.mu, |d, m| d / (1.0 - m));
        let x = &self.t_inv_abs * &z;
        let outputs = DVector::from_fn(self.c.nrows(), |k, _| {
            self.c.row(k).abs().dot(&z.transpose()) + 2.0 * self.v[k]
        });
        let y = outputs.max();
        SteadyState { z, x, y, outputs }
    }

    /// The consistency interval of output `k`'s next measurement from the current z bounds (no
    /// scratch).
    fn y_interval(&self, k: usize) -> (f64, f64) {
        let (z, m) = ((&self.z_lo, &self.z_hi), &self.zmag);
        by_dim!(self.n, N => self.consts.y_interval::<N>(z.0.as_slice(), z.1.as_slice(), m.as_slice(), self.z_xinf, k))
    }

    /// Number of inputs r.
    pub fn inputs(&self) -> usize {
        self.tb.ncols()
    }

    /// Number of outputs q.
    pub fn outputs(&self) -> usize {
        self.c.nrows()
    }

    /// Sets this sample's harmonic ranges (if any) into `h_lo`, `h_hi`, one value per run or
    /// splatted to every lane, for [`StepConsts::advance`]; without harmonics they stay zero.
    fn harmonic_ranges<T: Lanes>(
        harmonic: &mut Option<Box<HarmonicTerm>>,
        clock: u64,
        h_lo: &mut [T],
        h_hi: &mut [T],
    ) {
        if let Some(hm) = harmonic.as_mut() {
            let HarmonicTerm { proj, lo, hi, model } = &mut **hm;
            proj.range(clock, lo, hi);
            for i in 0..h_lo.len() {
                h_lo[i] = T::splat(lo[i] - model[i]);
                h_hi[i] = T::splat(hi[i] + model[i]);
            }
        }
    }

    /// The z box of the x box `[x_lo, x_hi]` (checked by the caller):
    /// `z_hi = T⁺ x_hi − T⁻ x_lo`, `z_lo = T⁺ x_lo − T⁻ x_hi`, widened by `γ |T| |x|`. `O(n²)`.
    fn box_to_z(
        &self,
        x_lo: &DVector<f64>,
        x_hi: &DVector<f64>,
        z_lo: &mut DVector<f64>,
        z_hi: &mut DVector<f64>,
    ) {
        z_hi.gemv(1.0, &self.t_pos, x_hi, 0.0);
        z_hi.gemv(-1.0, &self.t_neg, x_lo, 1.0);
        z_lo.gemv(1.0, &self.t_pos, x_lo, 0.0);
        z_lo.gemv(-1.0, &self.t_neg, x_hi, 1.0);
        let mag = x_lo.zip_map(x_hi, |l, u| l.abs().max(u.abs()));
        let slack = (self.t.abs() * mag) * self.gamma;
        *z_hi += &slack;
        *z_lo -= &slack;
    }

    /// Runs `f` on the observer's constants and its own bounds (moved out meanwhile, no copy).
    fn with_state<R>(&mut self, f: impl FnOnce(&Self, &mut IntervalState<'_, f64>) -> R) -> R {
        use std::mem::take;
        // the consistency intervals of several outputs (none needed for one: the step returns it)
        let several = self.c.nrows() > 1 || self.tb.ncols() > 1;
        let ys = |v: &mut DVector<f64>| if several { take(v) } else { DVector::zeros(0) };
        let mut v = [
            take(&mut self.z_lo),
            take(&mut self.z_hi),
            take(&mut self.x_lo),
            take(&mut self.x_hi),
            take(&mut self.zmag),
            take(&mut self.s1),
            take(&mut self.s3),
            ys(&mut self.y_lo),
            ys(&mut self.y_hi),
        ];
        let mut z_xinf = self.z_xinf;
        let r = {
            let [z_lo, z_hi, x_lo, x_hi, zmag, s1, s3, y_lo, y_hi] = &mut v;
            let mut st = IntervalState {
                z_lo: z_lo.as_mut_slice(),
                z_hi: z_hi.as_mut_slice(),
                x_lo: x_lo.as_mut_slice(),
                x_hi: x_hi.as_mut_slice(),
                zmag: zmag.as_mut_slice(),
                z_xinf: &mut z_xinf,
                s1: s1.as_mut_slice(),
                s3: s3.as_mut_slice(),
                y_lo: y_lo.as_mut_slice(),
                y_hi: y_hi.as_mut_slice(),
            };
            f(self, &mut st)
        };
        let [z_lo, z_hi, x_lo, x_hi, zmag, s1, s3, y_lo, y_hi] = v;
        (self.z_lo, self.z_hi, self.x_lo, self.x_hi) = (z_lo, z_hi, x_lo, x_hi);
        (self.zmag, self.z_xinf, self.s1, self.s3) = (zmag, z_xinf, s1, s3);
        if several {
            (self.y_lo, self.y_hi) = (y_lo, y_hi);
        }
        r
    }

    /// One step on arguments of the right lengths: rejects non-finite ones (state unchanged),
    /// then tests and updates. Returns whether every output was consistent and the interval of
    /// the first; with several inputs or outputs every interval is left in `y_lo`, `y_hi`. One
    /// input and one output take [`StepConsts::advance_one`], the lanes' step.
    fn advance_checked(&mut self, u: &[f64], y: &[f64]) -> Result<(bool, f64, f64), InputError> {
        if !u.iter().all(|v| v.is_finite()) {
            return Err(InputError::NonFinite { what: "u" });
        }
        if !y.iter().all(|v| v.is_finite()) {
            return Err(InputError::NonFinite { what: "y" });
        }
        Self::harmonic_ranges(
            &mut self.harmonic,
            self.clock,
            self.h_lo.as_mut_slice(),
            self.h_hi.as_mut_slice(),
        );
        let single = u.len() == 1 && y.len() == 1;
        let (consistent, y_lo, y_hi) = self.with_state(|o, st| {
            let h = (o.h_lo.as_slice(), o.h_hi.as_slice());
            if single {
                by_dim!(o.n, N => o.consts.advance_one::<N>(st, h, u[0], y[0]))
            } else {
                let c = by_dim!(o.n, N => o.consts.advance::<N>(st, h, u, y));
                (c, st.y_lo[0], st.y_hi[0])
            }
        });
        let consistent = consistent != 0;
        self.all_consistent &= consistent;
        self.steps += 1;
        self.clock += 1;
        Ok((consistent, y_lo, y_hi))
    }

    /// Recompute the x box from the z box.
    fn x_from_z(&mut self) {
        self.with_state(|o, st| by_dim!(o.n, N => o.consts.x_from_z::<N>(st)));
    }

    /// Recompute the summary of the z box (after the box was set directly).
    fn summarise_z(&mut self) {
        self.with_state(|o, st| {
            *st.z_xinf = by_dim!(o.n, N => o.consts.z_summary::<N>(st.z_lo, st.z_hi, st.zmag, st.s1));
        });
    }
}

impl<T: Lanes> StepConsts<T> {
    /// The constants of `o`'s step, one value per run or splatted to every lane.
    fn of(o: &IntervalObserver) -> Self {
        // c⁺, c⁻, |c| row-major: each output's row contiguous.
        let rows = |c: &DMatrix<f64>| splat_all::<T>(c.transpose().as_slice());
        StepConsts {
            n: o.n,
            inputs: o.tb.ncols(),
            outputs: o.c.nrows(),
            t_inv_abs: splat_all(o.t_inv_abs.as_slice()),
            t_inv_pos: splat_all(o.t_inv_pos.as_slice()),
            t_inv_neg_neg: splat_all((-&o.t_inv_neg).as_slice()),
            r_abs: splat_all(o.r_abs.as_slice()),
            c_pos: rows(&o.c_pos),
            c_neg: rows(&o.c_neg),
            c_mag: rows(&o.c_mag),
            mu: splat_all(o.mu.as_slice()),
            tb: splat_all(o.tb.as_slice()),
            tb_abs: splat_all(o.tb_abs.as_slice()),
            m: splat_all(o.m.as_slice()),
            m_abs: splat_all(o.m.abs().as_slice()),
            k_abs: splat_all(o.k_abs.as_slice()),
            k_hi: splat_all(o.k_hi.as_slice()),
            k_lo: splat_all(o.k_lo.as_slice()),
            t_rowsum: splat_all(o.t_rowsum.as_slice()),
            e_rowsum: splat_all(o.e_rowsum.as_slice()),
            one_e: T::splat(1.0 - o.e_norm),
            v: splat_all(o.v.as_slice()),
            h_e: splat_all(o.h_e.as_slice()),
            gamma: T::splat(o.gamma),
            model_a: T::splat(o.model_a),
            model_b: T::splat(o.model_b),
        }
    }

    /// The consistency interval of output `k`'s next measurement from the bounds `z_lo`, `z_hi`
    /// of one run or of lanes and their summary ([`z_summary`](Self::z_summary)):
    /// `[c⁺ z_lo − c⁻ z_hi − V − s, c⁺ z_hi − c⁻ z_lo + V + s]` with `c` the k-th row of `H T⁻¹`,
    /// `V` its noise bound and the rounding allowance `s = |H| e ‖x‖∞ + γ (|H| |T⁻¹| |z| + V)`.
    /// `O(n)`.
    #[inline(always)]
    fn y_interval<const N: usize>(&self, z_lo: &[T], z_hi: &[T], zmag: &[T], z_xinf: T, k: usize) -> (T, T) {
        let n = dim::<N>(self.n);
        let (z_lo, z_hi, zmag) = (&z_lo[..n], &z_hi[..n], &zmag[..n]);
        let at = k * n;
        let (c_pos, c_neg, c_mag) = (
            &self.c_pos[at..][..n],
            &self.c_neg[at..][..n],
            &self.c_mag[at..][..n],
        );
        let zero = T::splat(0.0);
        let (mut cz_lo, mut cz_hi, mut cz_mag) = (zero, zero, zero);
        for j in 0..n {
            cz_hi = cz_hi + (c_pos[j] * z_hi[j] - c_neg[j] * z_lo[j]);
            cz_lo = cz_lo + (c_pos[j] * z_lo[j] - c_neg[j] * z_hi[j]);
            cz_mag = cz_mag + c_mag[j] * zmag[j];
        }
        let v = self.v[k];
        let slack = self.h_e[k] * z_xinf + self.gamma * (cz_mag + v);
        (cz_lo - v - slack, cz_hi + v + slack)
    }

    /// The summary of a z box: `zmag = max(|z_lo|, |z_hi|)`, `s1 = |T⁻¹| zmag` and, returned, the
    /// bound `max(0, s1_i) / (1 − ‖E‖∞)` on `‖x‖∞` of the consistency interval (its rows are the
    /// sums from −0 the interval once formed itself: the same bits). `O(n²)`.
    #[inline(always)]
    fn z_summary<const N: usize>(&self, z_lo: &[T], z_hi: &[T], zmag: &mut [T], s1: &mut [T]) -> T {
        let n = dim::<N>(self.n);
        let (z_lo, z_hi, zmag, s1) = (&z_lo[..n], &z_hi[..n], &mut zmag[..n], &mut s1[..n]);
        for i in 0..n {
            zmag[i] = z_lo[i].abs().max(z_hi[i].abs());
        }
        gemv(&self.t_inv_abs, zmag, s1);
        let mut x_inf = T::splat(0.0);
        for &s in s1.iter() {
            x_inf = x_inf.max(s);
        }
        x_inf / self.one_e
    }

    /// Recompute the x box from the z box: `x_hi = (T⁻¹)⁺ z_hi − (T⁻¹)⁻ z_lo`,
    /// `x_lo = (T⁻¹)⁺ z_lo − (T⁻¹)⁻ z_hi`, widened by `e_i ‖x‖∞ + γ s1_i` with `s1 = |T⁻¹| |z|` and
    /// `‖x‖_∞ ≤ ‖s1‖_∞ / (1 − ‖E‖_∞)`, `E = I − T⁻¹ T` (its computed bound); and the z box's
    /// summary. `O(n²)`.
    #[inline(always)]
    fn x_from_z<const N: usize>(&self, st: &mut IntervalState<'_, T>) {
        let n = dim::<N>(self.n);
        *st.z_xinf = self.z_summary::<N>(st.z_lo, st.z_hi, st.zmag, st.s1);
        let (z_lo, z_hi, s1) = (&st.z_lo[..n], &st.z_hi[..n], &st.s1[..n]);
        let (x_lo, x_hi) = (&mut st.x_lo[..n], &mut st.x_hi[..n]);
        let x_inf = amax(s1) / self.one_e;
        let (pos, neg) = (&self.t_inv_pos, &self.t_inv_neg_neg);
        gemv(pos, z_hi, x_hi);
        gemv_sub(neg, z_lo, x_hi);
        gemv(pos, z_lo, x_lo);
        gemv_sub(neg, z_hi, x_lo);
        let e_rowsum = &self.e_rowsum[..n];
        for i in 0..n {
            let slack = e_rowsum[i] * x_inf + self.gamma * s1[i];
            x_hi[i] = x_hi[i] + slack;
            x_lo[i] = x_lo[i] - slack;
        }
    }

    /// [`advance`](Self::advance) for one input and one output (the paper's case and every
    /// lane): the same operations without the loops over channels. Returns the lanes in which `y`
    /// is consistent and its interval. `O(n²)`, no allocation.
    #[inline(always)]
    fn advance_one<const N: usize>(
        &self,
        st: &mut IntervalState<'_, T>,
        (h_lo, h_hi): (&[T], &[T]),
        u: T,
        y: T,
    ) -> (u32, T, T) {
        let n = dim::<N>(self.n);
        // 1. Consistency of y_k with the bounds on z_k.
        let (y_lo, y_hi) = self.y_interval::<N>(st.z_lo, st.z_hi, st.zmag, *st.z_xinf, 0);
        let consistent = y.within(y_lo, y_hi);

        // 2. Allowances: Sylvester residual and model accuracy, applied to |x_k|.
        let (x_lo, x_hi, s3, s1) = (&st.x_lo[..n], &st.x_hi[..n], &mut st.s3[..n], &mut st.s1[..n]);
        for i in 0..n {
            s3[i] = x_lo[i].abs().max(x_hi[i].abs());
        }
        gemv(&self.r_abs, s3, s1);
        // As `nalgebra`'s `sum`, from +0.
        let mut s3_sum = T::splat(0.0);
        for &s in s3.iter() {
            s3_sum = s3_sum + s;
        }
        let model = self.model_a * s3_sum + self.model_b * u.abs();

        // 3. z_{k+1} bounds (with the harmonic disturbance's range at this sample, if any); the
        //    magnitude of z_k is its summary's (`max(|z_hi|, |z_lo|)`: the same either way round).
        let (z_lo, z_hi, zmag) = (&mut st.z_lo[..n], &mut st.z_hi[..n], &st.zmag[..n]);
        let (h_lo, h_hi, s1) = (&h_lo[..n], &h_hi[..n], &s1[..n]);
        let (mu, tb, tb_abs, m, m_abs) = (
            &self.mu[..n],
            &self.tb[..n],
            &self.tb_abs[..n],
            &self.m[..n],
            &self.m_abs[..n],
        );
        let (k_abs, k_hi, k_lo, t_rowsum) = (
            &self.k_abs[..n],
            &self.k_hi[..n],
            &self.k_lo[..n],
            &self.t_rowsum[..n],
        );
        let (u_abs, y_abs) = (u.abs(), y.abs());
        for i in 0..n {
            let common = tb[i] * u + m[i] * y;
            let round = self.gamma * (mu[i] * zmag[i] + tb_abs[i] * u_abs + m_abs[i] * y_abs + k_abs[i]);
            let slack = s1[i] + t_rowsum[i] * model + round;
            z_hi[i] = mu[i] * z_hi[i] + common + k_hi[i] + h_hi[i] + slack;
            z_lo[i] = mu[i] * z_lo[i] + common + k_lo[i] + h_lo[i] - slack;
        }

        // 4. x_{k+1} bounds.
        self.x_from_z::<N>(st);
        (consistent, y_lo, y_hi)
    }

    /// One step of the bounds of one run or of lanes, in the order documented at
    /// [`IntervalObserver`]: the consistency interval of `y` from the current bounds, then the
    /// bounds of the next state (with this sample's harmonic ranges `h_lo`, `h_hi`), for the r
    /// inputs `u` and q outputs `y`. Returns the lanes in which every output is consistent (bit
    /// `l`); the intervals are left in `st.y_lo`, `st.y_hi`. `O(n² + n (r + q))`, no allocation;
    /// for `N > 0` the loops over the state have constant bounds. One input and one output take
    /// [`advance_one`](Self::advance_one) (the public steps and the lanes choose it): this path is
    /// for several.
    #[inline(always)]
    fn advance<const N: usize>(
        &self,
        st: &mut IntervalState<'_, T>,
        h: (&[T], &[T]),
        u: &[T],
        y: &[T],
    ) -> u32 {
        let (r, q) = (self.inputs, self.outputs);
        let (h_lo, h_hi) = h;
        let n = dim::<N>(self.n);
        let (u, y) = (&u[..r], &y[..q]);
        // 1. Consistency of y_k with the bounds on z_k, output by output.
        let mut consistent = u32::MAX;
        for (k, yk) in y.iter().enumerate() {
            let (lo, hi) = self.y_interval::<N>(st.z_lo, st.z_hi, st.zmag, *st.z_xinf, k);
            consistent &= yk.within(lo, hi);
            st.y_lo[k] = lo;
            st.y_hi[k] = hi;
        }

        // 2. Allowances: Sylvester residual and model accuracy, applied to |x_k|.
        let (x_lo, x_hi, s3, s1) = (&st.x_lo[..n], &st.x_hi[..n], &mut st.s3[..n], &mut st.s1[..n]);
        for i in 0..n {
            s3[i] = x_lo[i].abs().max(x_hi[i].abs());
        }
        gemv(&self.r_abs, s3, s1);
        // As `nalgebra`'s `sum`, from +0.
        let mut s3_sum = T::splat(0.0);
        for &s in s3.iter() {
            s3_sum = s3_sum + s;
        }
        let mut u_sum = T::splat(0.0);
        for &uj in u {
            u_sum = u_sum + uj.abs();
        }
        let model = self.model_a * s3_sum + self.model_b * u_sum;

        // 3. z_{k+1} bounds: column j of T B (of M) starts at j n.
        let (z_lo, z_hi, zmag) = (&mut st.z_lo[..n], &mut st.z_hi[..n], &st.zmag[..n]);
        let (h_lo, h_hi, s1) = (&h_lo[..n], &h_hi[..n], &s1[..n]);
        let (mu, tb, tb_abs, m, m_abs) = (
            &self.mu[..n],
            &self.tb[..n * r],
            &self.tb_abs[..n * r],
            &self.m[..n * q],
            &self.m_abs[..n * q],
        );
        let (k_abs, k_hi, k_lo, t_rowsum) = (
            &self.k_abs[..n],
            &self.k_hi[..n],
            &self.k_lo[..n],
            &self.t_rowsum[..n],
        );
        for i in 0..n {
            let mut common = T::splat(0.0);
            let mut mag = mu[i] * zmag[i];
            for j in 0..r {
                common = common + tb[j * n + i] * u[j];
                mag = mag + tb_abs[j * n + i] * u[j].abs();
            }
            for k in 0..q {
                common = common + m[k * n + i] * y[k];
                mag = mag + m_abs[k * n + i] * y[k].abs();
            }
            let round = self.gamma * (mag + k_abs[i]);
            let slack = s1[i] + t_rowsum[i] * model + round;
            z_hi[i] = mu[i] * z_hi[i] + common + k_hi[i] + h_hi[i] + slack;
            z_lo[i] = mu[i] * z_lo[i] + common + k_lo[i] + h_lo[i] - slack;
        }

        // 4. x_{k+1} bounds.
        self.x_from_z::<N>(st);
        consistent
    }
}

/// The bounds of an interval observer, borrowed: of one run (`T = f64`) or of [`LANES`](crate::LANES) runs
/// (`T = f64x4`), with the summary of the z box and the scratch of a step.
struct IntervalState<'a, T> {
    z_lo: &'a mut [T],
    z_hi: &'a mut [T],
    x_lo: &'a mut [T],
    x_hi: &'a mut [T],
    zmag: &'a mut [T],
    z_xinf: &'a mut T,
    s1: &'a mut [T],
    s3: &'a mut [T],
    /// The consistency interval of every output (q).
    y_lo: &'a mut [T],
    y_hi: &'a mut [T],
}

impl BoundingObserver for IntervalObserver {
    fn n(&self) -> usize {
        self.n
    }

    fn reset(&mut self, x_lo: &DVector<f64>, x_hi: &DVector<f64>) -> Result<(), InputError> {
        check_box(x_lo, x_hi, self.n)?;
        let (mut z_lo, mut z_hi) = (std::mem::take(&mut self.z_lo), std::mem::take(&mut self.z_hi));
        self.box_to_z(x_lo, x_hi, &mut z_lo, &mut z_hi);
        (self.z_lo, self.z_hi) = (z_lo, z_hi);
        self.summarise_z();
        self.x_lo.copy_from(x_lo);
        self.x_hi.copy_from(x_hi);
        self.all_consistent = true;
        self.steps = 0;
        Ok(())
    }

    /// See [`IntervalObserver`] for the exact order: test `y` against the current bounds, then
    /// update. `O(n²)`, no allocation.
    fn step(&mut self, u: f64, y: f64) -> Result<Consistency, InputError> {
        check_step_lengths((self.inputs(), self.outputs()), &[u], &[y], &[])?;
        let (consistent, y_lo, y_hi) = self.advance_checked(&[u], &[y])?;
        Ok(Consistency {
            consistent,
            y_lo,
            y_hi,
        })
    }

    fn inputs(&self) -> usize {
        self.tb.ncols()
    }

    fn outputs(&self) -> usize {
        self.c.nrows()
    }

    /// See [`IntervalObserver`]: every output tested against its interval, then the update.
    /// `O(n² + n (r + q))`, no allocation.
    fn step_vec(
        &mut self,
        u: &[f64],
        y: &[f64],
        y_lo: &mut [f64],
        y_hi: &mut [f64],
    ) -> Result<bool, InputError> {
        check_step_lengths((self.inputs(), self.outputs()), u, y, &[y_lo, y_hi])?;
        let (consistent, lo, hi) = self.advance_checked(u, y)?;
        if u.len() == 1 && y.len() == 1 {
            (y_lo[0], y_hi[0]) = (lo, hi);
        } else {
            y_lo.copy_from_slice(self.y_lo.as_slice());
            y_hi.copy_from_slice(self.y_hi.as_slice());
        }
        Ok(consistent)
    }

    fn output_bounds_vec(&self, y_lo: &mut [f64], y_hi: &mut [f64]) {
        for k in 0..self.outputs().min(y_lo.len()).min(y_hi.len()) {
            (y_lo[k], y_hi[k]) = self.y_interval(k);
        }
    }

    fn bounds(&self) -> (&DVector<f64>, &DVector<f64>) {
        (&self.x_lo, &self.x_hi)
    }

    fn output_bounds(&self) -> (f64, f64) {
        self.y_interval(0)
    }

    fn consistent(&self) -> bool {
        self.all_consistent
    }

    /// Intersects the z bounds with the image `[T⁺ x_lo − T⁻ x_hi, T⁺ x_hi − T⁻ x_lo]` of the
    /// given box, and the x bounds with the box itself. `O(n²)`.
    fn intersect(&mut self, x_lo: &DVector<f64>, x_hi: &DVector<f64>) -> Result<bool, InputError> {
        check_box(x_lo, x_hi, self.n)?;
        let mag = x_lo.zip_map(x_hi, |l, u| l.abs().max(u.abs()));
        let slack = (self.t.abs() * mag) * self.gamma;
        let zh = &self.t_pos * x_hi - &self.t_neg * x_lo + &slack;
        let zl = &self.t_pos * x_lo - &self.t_neg * x_hi - &slack;
        let mut nonempty = true;
        for i in 0..self.n {
            self.z_hi[i] = self.z_hi[i].min(zh[i]);
            self.z_lo[i] = self.z_lo[i].max(zl[i]);
            nonempty &= self.z_lo[i] <= self.z_hi[i];
        }
        self.x_from_z();
        for i in 0..self.n {
            self.x_hi[i] = self.x_hi[i].min(x_hi[i]);
            self.x_lo[i] = self.x_lo[i].max(x_lo[i]);
            nonempty &= self.x_lo[i] <= self.x_hi[i];
        }
        self.all_consistent &= nonempty;
        Ok(nonempty)
    }
}

/// [`LANES`](crate::LANES) runs of one [`IntervalObserver`] advanced together ([`BoundingLanes`]): the bounds of
/// every run as one [`f64x4`] per component, the constants, harmonic ranges and clock shared (the
/// clock is the plant's sample index, the same in every run).
///
/// # Guarantee
/// Every lane performs the operations of [`IntervalObserver`]'s `reset`, `step` and `bounds` for
/// its run, in the same order (the step's arithmetic is one implementation, generic over
/// [`Lanes`]), so its bounds and verdicts are those of a scalar observer fed the same data, bit for
/// bit. The lanes keep no consistency record or step count (see
/// [`consistent`](BoundingObserver::consistent), [`steps`](IntervalObserver::steps)).
///
/// # Complexity
/// Each [`step`](BoundingLanes::step) `O(n²)` vector operations (plus `O(H n)` scalar ones for `H`
/// harmonic components, shared by the lanes), no allocation; memory `O(n²)` (a copy of the
/// observer).
#[derive(Debug, Clone)]
pub struct IntervalLanes {
    obs: IntervalObserver,
    /// The observer's step constants, splatted to every lane.
    consts: StepConsts<f64x4>,
    z_lo: Vec<f64x4>,
    z_hi: Vec<f64x4>,
    x_lo: Vec<f64x4>,
    x_hi: Vec<f64x4>,
    zmag: Vec<f64x4>,
    z_xinf: f64x4,
    h_lo: Vec<f64x4>,
    h_hi: Vec<f64x4>,
    s1: Vec<f64x4>,
    s3: Vec<f64x4>,
    /// The consistency interval (one output).
    y_lo: [f64x4; 1],
    y_hi: [f64x4; 1],
    /// Scratch of a lane's reset.
    zl: DVector<f64>,
    zh: DVector<f64>,
    zm: DVector<f64>,
    zs: DVector<f64>,
}

impl IntervalLanes {
    /// Every lane in the state of `obs` (its bounds and clock), or `None` when `obs` has several
    /// inputs or outputs (lanes take one of each). `O(n²)`.
    pub fn new(obs: &IntervalObserver) -> Option<Self> {
        if obs.inputs() != 1 || obs.outputs() != 1 {
            return None;
        }
        let splat = |v: &DVector<f64>| splat_all::<f64x4>(v.as_slice());
        let n = obs.n;
        Some(IntervalLanes {
            consts: StepConsts::of(obs),
            z_lo: splat(&obs.z_lo),
            z_hi: splat(&obs.z_hi),
            x_lo: splat(&obs.x_lo),
            x_hi: splat(&obs.x_hi),
            zmag: splat(&obs.zmag),
            z_xinf: f64x4::splat(obs.z_xinf),
            h_lo: vec![f64x4::ZERO; n],
            h_hi: vec![f64x4::ZERO; n],
            s1: vec![f64x4::ZERO; n],
            s3: vec![f64x4::ZERO; n],
            y_lo: [f64x4::ZERO],
            y_hi: [f64x4::ZERO],
            zl: DVector::zeros(n),
            zh: DVector::zeros(n),
            zm: DVector::zeros(n),
            zs: DVector::zeros(n),
            obs: obs.clone(),
        })
    }

    /// The sample index of the next measurement (every lane's).
    pub fn clock(&self) -> u64 {
        self.obs.clock
    }
}

impl BoundingLanes for IntervalLanes {
    fn n(&self) -> usize {
        self.obs.n
    }

    fn reset_lane(
        &mut self,
        lane: usize,
        x_lo: &DVector<f64>,
        x_hi: &DVector<f64>,
    ) -> Result<(), InputError> {
        check_box(x_lo, x_hi, self.obs.n)?;
        let o = &self.obs;
        o.box_to_z(x_lo, x_hi, &mut self.zl, &mut self.zh);
        let (zl, zh, zm, zs) = (
            self.zl.as_slice(),
            self.zh.as_slice(),
            self.zm.as_mut_slice(),
            self.zs.as_mut_slice(),
        );
        let z_xinf = by_dim!(o.n, N => o.consts.z_summary::<N>(zl, zh, zm, zs));
        write_lane(&mut self.z_lo, lane, zl);
        write_lane(&mut self.z_hi, lane, zh);
        write_lane(&mut self.zmag, lane, zm);
        self.z_xinf.set_lane(lane, z_xinf);
        write_lane(&mut self.x_lo, lane, x_lo.as_slice());
        write_lane(&mut self.x_hi, lane, x_hi.as_slice());
        Ok(())
    }

    fn step(&mut self, u: f64x4, y: f64x4) -> LanesConsistency {
        let clock = self.obs.clock;
        IntervalObserver::harmonic_ranges(&mut self.obs.harmonic, clock, &mut self.h_lo, &mut self.h_hi);
        let mut st = IntervalState {
            z_lo: &mut self.z_lo,
            z_hi: &mut self.z_hi,
            x_lo: &mut self.x_lo,
            x_hi: &mut self.x_hi,
            zmag: &mut self.zmag,
            z_xinf: &mut self.z_xinf,
            s1: &mut self.s1,
            s3: &mut self.s3,
            y_lo: &mut self.y_lo,
            y_hi: &mut self.y_hi,
        };
        let h = (self.h_lo.as_slice(), self.h_hi.as_slice());
        let (consistent, y_lo, y_hi) =
            by_dim!(self.obs.n, N => self.consts.advance_one::<N>(&mut st, h, u, y));
        self.obs.clock += 1;
        LanesConsistency {
            consistent,
            y_lo,
            y_hi,
        }
    }

    fn lane_bounds(&self, lane: usize, x_lo: &mut [f64], x_hi: &mut [f64]) {
        read_lane(&self.x_lo, lane, x_lo);
        read_lane(&self.x_hi, lane, x_hi);
    }
}
