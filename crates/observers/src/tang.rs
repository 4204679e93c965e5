//! The discrete-time interval observer of Tang et al.: a point observer whose error is bounded by
//! the interval hull of the reachable set of the error dynamics (no positivity condition).

use nalgebra::{Complex, DMatrix, DVector, RowDVector};
use wide::f64x4;

use crate::checks::{check_non_negative, check_plant, check_pole, check_pole_count};
use crate::dd::{DdMatrix, UNIT_ROUNDOFF};
use crate::discretise::Discrete;
use crate::error::{DesignError, InputError};
use crate::harmonic::{HarmonicForcing, PHASE_ROUNDING};
use crate::lanes::{
    BoundingLanes, LANES, Lanes, LanesConsistency, amax, by_dim, dim, gemv, read_lane, splat_all, write_lane,
};
use crate::place::{Placement, PlacementOptions, place_observer_with};
use crate::traits::{BoundingObserver, Consistency};
use crate::util::{all_finite, check_box, exp_complex, max_abs, norm_inf};

/// The horizon `K` is accepted only once `‖|M^K|‖_∞` is at most this value (see
/// [`TangObserver`]): the tail bound then converges fast, and the part of the initial box that is
/// carried over every `K` steps shrinks by at least this factor.
pub const TANG_TAIL_NORM: f64 = 1e-3;

/// Options of [`TangObserver::with_options`]. Construct with [`TangOptions::default`] and the
/// `with_*` methods; new fields may be added.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct TangOptions {
    /// Assumed entrywise accuracy of the sampled model, relative to the largest entry, as
    /// [`IntervalOptions::model_rel_error`](crate::IntervalOptions::model_rel_error)
    /// (default `10⁻¹⁴`). Covered in every step; set 0 to trust the model exactly.
    pub model_rel_error: f64,
    /// Relative size `τ` of the tail beyond the horizon at which the horizon is accepted
    /// (default `10⁻⁶`): `K` is the smallest horizon with `‖|M^K|‖_∞ ≤` [`TANG_TAIL_NORM`] whose
    /// first tail terms are at most `τ` times the partial sums, in every state component and in
    /// the output. The tail is always added rigorously; `τ` only trades memory and design time
    /// against how much of the bound comes from the (slightly pessimistic) tail estimate.
    pub horizon_tol: f64,
    /// Largest accepted horizon (default 20 000). The observer stores `K (n² + 2n + 1)` numbers,
    /// and never more than [`MAX_HORIZON_BYTES`] of them: the horizon is also at most
    /// `MAX_HORIZON_BYTES / (8 (n² + 2n + 1))` (20 000 up to n = 6, 248 at n = 64).
    pub max_horizon: usize,
    /// Options of the pole placement (default: the better-conditioned route, eigenvalue check with
    /// relative tolerance `10⁻⁴`). The bounds do not rest on the eigenvalues being placed exactly:
    /// they use the error dynamics `A − L H` of the computed gain, and a gain whose error dynamics
    /// do not decay is rejected through the horizon; the check only guards the design's intent.
    pub placement: PlacementOptions,
}

/// The most memory the stored sums of one Tang observer may take: 8 MiB.
///
/// Derivation: the observer keeps `K (n² + 2n + 1)` numbers for its horizon `K`, and a campaign holds
/// one observer per hypothesis, bank and cell at once; at the default horizon limit of 20 000 steps
/// a plant of 64 states would need 676 MB per observer. 8 MiB leaves the default limit unchanged up
/// to n = 6 and keeps a campaign of 9 cells with two Tang banks of 8 hypotheses under 1.2 GB.
pub const MAX_HORIZON_BYTES: usize = 8 << 20;

impl Default for TangOptions {
    fn default() -> Self {
        TangOptions {
            model_rel_error: 1e-14,
            horizon_tol: 1e-6,
            max_horizon: 20_000,
            placement: PlacementOptions::default().with_tol(1e-4),
        }
    }
}

impl TangOptions {
    /// Set the assumed model accuracy.
    #[must_use]
    pub fn with_model_rel_error(mut self, model_rel_error: f64) -> Self {
        self.model_rel_error = model_rel_error;
        self
    }

    /// Set the relative tail tolerance of the horizon.
    #[must_use]
    pub fn with_horizon_tol(mut self, horizon_tol: f64) -> Self {
        self.horizon_tol = horizon_tol;
        self
    }

    /// Set the largest accepted horizon.
    #[must_use]
    pub fn with_max_horizon(mut self, max_horizon: usize) -> Self {
        self.max_horizon = max_horizon;
        self
    }

    /// Set the pole-placement options.
    #[must_use]
    pub fn with_placement(mut self, placement: PlacementOptions) -> Self {
        self.placement = placement;
        self
    }
}

/// Steady-state **half-widths** of a [`TangObserver`]'s bounds (data independent). Note that
/// [`SteadyState`](crate::SteadyState) of the [`IntervalObserver`](crate::IntervalObserver) holds
/// full widths: compare `2 · y` here with its `y`.
#[derive(Debug, Clone, PartialEq)]
pub struct TangSteadyState {
    /// `ρ_∞ ≥ Σ_{j≥0} (|M^j| r_w + |M^j L| V)`: half-widths of the state box `x̂ ± ρ`.
    pub x: DVector<f64>,
    /// `σ_∞ + V` with `σ_∞ ≥ Σ_{j≥0} (|H M^j| r_w + |H M^j L| V)`: half-width of the consistency
    /// interval `H x̂ ± (σ + V)` of `y`.
    pub y: f64,
}

/// A discrete-time interval observer for the sampled plant
/// `x_{k+1} = A x_k + B u_k + w_k`, `y_k = H x_k + v_k`, with `w_k` in the box
/// `[c_w − r_w, c_w + r_w]` given by bounds on `d(t)` (see [`Discrete::disturbance_box`]) and
/// `|v_k| ≤ V`, after Tang, Wang, Wang, Raïssi and Shen (2019): a point observer plus the interval
/// hull of the reachable set of its error. Unlike the [`IntervalObserver`](crate::IntervalObserver)
/// it needs no cooperative (non-negative) form, so any stable poles are allowed (complex ones in
/// conjugate pairs, repeated ones), and for the same real poles its bounds are never wider than
/// that observer's (in exact arithmetic, up to the relative tail tolerance
/// [`TangOptions::horizon_tol`]; see [`TangObserver::steady_state`]).
///
/// # Construction
/// The gain `L` places `eig(A − L H)` at `μ_i = e^{λ_i h}` ([`place_observer_with`], verified).
/// The point estimate is a predictor-form Luenberger observer with the disturbance's centre:
///
/// ```text
/// x̂_{k+1} = A x̂_k + B u_k + L (y_k − H x̂_k) + c_w,
/// e_{k+1} = M e_k + (w_k − c_w) − L v_k,          e = x − x̂,   M = A − L H.
/// ```
///
/// After [`reset`](BoundingObserver::reset) to a box, `x̂_0` is its centre and `|e_0| ≤ r_0` its
/// radius. Unrolling, `e_k = M^k e_0 + Σ_{j<k} M^j (w_{k−1−j} − c_w − L v_{k−1−j})`, and since the
/// interval hull of `M^j` times a centred box of radius `r` is the centred box of radius `|M^j| r`
/// (`|·|` elementwise), the hull of the reachable set of `e_k` is the box of radius
///
/// ```text
/// ρ_k = |M^k| r_0 + D_k,   D_k = Σ_{j<k} (|M^j| r_w + |M^j L| V),
/// ```
///
/// and that of the output error `H e_k` is the interval of radius
///
/// ```text
/// σ_k = |H M^k| r_0 + S_k,   S_k = Σ_{j<k} (|H M^j| r_w + |H M^j L| V),
/// ```
///
/// which is never larger than `|H| ρ_k` (and equal to it when `H` is a unit row). So
/// `x_k ∈ x̂_k ± ρ_k` and `y_k ∈ H x̂_k ± (σ_k + V)`.
///
/// The sums do not depend on the data. They are stored for `k < K`, a horizon chosen at design
/// time (see [`TangOptions::horizon_tol`]); for `k ≥ K` the infinite sums are used, bounded
/// rigorously with `P = |M^K|`: since `|M^{qK+i}| ≤ P^q |M^i|` and `|M^{qK+i} L| ≤ P^q |M^i L|`,
/// `D_∞ ≤ Σ_{q≥0} P^q D_K = (I − P)⁻¹ D_K` (evaluated as a few terms of the Neumann series plus a
/// norm bound of the rest, `‖P‖_∞ ≤` [`TANG_TAIL_NORM`]), and since
/// `|H M^{K+i}| ≤ |H M^K| |M^i|`, `S_∞ ≤ S_K + |H M^K| D_∞` (the whole state sum, not only its
/// tail, multiplies `|H M^K|`). The initial-box term needs `|M^i|` for `i < K`; every `K` steps the
/// initial radius is carried over as `r_0 ← P r_0` (valid as `|M^{K+i}| ≤ |M^i| |M^K|`).
///
/// *Why the bounds hold*: the error recursion above is exact for the true plant, and every
/// quantity used is an upper bound of the corresponding hull radius.
///
/// # Order of operations in [`step`](BoundingObserver::step)`(u_k, y_k)`
/// 1. reject non-finite `u_k`, `y_k` (state unchanged);
/// 2. the consistency interval `H x̂_k ± (σ_k + V)` of `y_k`: `y_k` is **tested before it is
///    used**;
/// 3. `x̂_{k+1}` from `u_k`, `y_k`, and the radii `ρ_{k+1}`, `σ_{k+1}`.
///
/// An inconsistent measurement falsifies the model hypothesis; the update is still performed.
/// [`intersect`](BoundingObserver::intersect) with a box that makes the current one smaller
/// restarts the recursion from the intersection at that instant (centre as `x̂`, radius as `r_0`,
/// `k = 0`): the error set after an intersection is no longer a centred box, and restarting is the
/// simplest valid choice. It can be wider than continuing would have been in the components the
/// intersection did not narrow, until the transient `|M^k| r_0` has decayed; an intersection that
/// narrows nothing changes nothing.
///
/// # Guarantee
/// If the plant satisfies the model, `x_lo0 ≤ x_0 ≤ x_hi0`, `d_lo ≤ d(t) ≤ d_hi`, `|v_k| ≤ V` and
/// `u` is held over each step, then `x_k ∈ x̂_k ± ρ_k` and every measurement is consistent, at every
/// step. In floating point: the powers `P̃_j ≈ M^j` are formed in double-word arithmetic (about
/// 32 significant digits, so that a strongly non-normal `M` does not spoil them) and corrected by
/// a bound of their accumulated rounding error (`|M^j − P̃_j| ≤ Ē` for all `j ≤ K`, from
/// `|P̃_{j+1} − M P̃_j| ≤ N |P̃_j|`, `N = O(n u²) |M|`, and `Σ_{j<K} |M^j| ≤ G (I − N G)⁻¹` with
/// `G = Σ_{j<K} |P̃_j|`); the products with `H` and `L` and all sums are inflated by their rounding
/// error; and the per-step effects of the assumed model accuracy
/// ([`TangOptions::model_rel_error`]) and of the rounding of the estimate's update (both
/// proportional to `|x|` and `|u|`) are accumulated in a scalar bound `β_{k+1} = θ β_k + C α_k` with
/// `‖|M^m|‖_∞ ≤ C θ^m` for all m, added to every radius. So the guarantee survives rounding for all
/// practical purposes (no directed rounding is used, so it is not a machine-checked enclosure).
///
/// # Complexity
/// Construction `O(K n³)` time (K double-word matrix products) and `O(K n²)` memory, `K` the
/// horizon: about `ln(1/τ) / (h min |Re λ_i|)` plus the transient of `M` (`τ` =
/// [`TangOptions::horizon_tol`]; 292 steps for the gravimeter example at poles −5, −20, −60, −200
/// and h = 0.01). Each step `O(n²)` (two matrix–vector products, for the estimate and for the
/// initial-box term) without allocation.
///
/// # Reference
/// W. Tang, Z. Wang, Y. Wang, T. Raïssi, Y. Shen, "Interval estimation methods for discrete-time
/// linear time-invariant systems", IEEE Trans. Automatic Control 64 (2019); N. J. Higham,
/// *Accuracy and Stability of Numerical Algorithms*, 2nd ed., SIAM 2002, ch. 3 (the `γ_n` bounds);
/// M. Joldes, J.-M. Muller, V. Popescu, "Tight and rigorous error bounds for basic building blocks
/// of double-word arithmetic", ACM Trans. Math. Software 44 (2017).
#[derive(Debug, Clone)]
pub struct TangObserver {
    n: usize,
    horizon: usize,
    a: DMatrix<f64>,
    b: DVector<f64>,
    h: RowDVector<f64>,
    h_abs: RowDVector<f64>,
    gain: DVector<f64>,
    placement: Placement,
    c_w: DVector<f64>,
    r_w: DVector<f64>,
    v: f64,
    /// `|P̃_i| + Ē ≥ |M^i|` for `i < K`, column-major, `n²` each.
    pow: Vec<f64>,
    /// `|H P̃_i| + γ |H| |P̃_i| + |H| Ē ≥ |H M^i|` for `i < K`, `n` each.
    out_pow: Vec<f64>,
    /// `D_k` bounds for `k < K`, `n` each, then `D_∞` (at `k = K`).
    d_pre: Vec<f64>,
    /// `S_k` bounds for `k < K`, then `S_∞` (at `k = K`).
    s_pre: Vec<f64>,
    d_inf: DVector<f64>,
    s_inf: f64,
    /// `|P̃_K| + Ē ≥ |M^K|`.
    carry: DMatrix<f64>,
    carry_norm: f64,
    power_error: f64,
    theta: f64,
    c_beta: f64,
    allowance_gain: f64,
    model_a: f64,
    model_b: f64,
    a_norm: f64,
    b_norm: f64,
    l_norm: f64,
    h_norm: f64,
    cw_norm: f64,
    /// The harmonic disturbance whose known part is fed forward (see [`TangObserver::with_harmonics`]).
    forcing: Option<Box<HarmonicForcing>>,
    /// The sample index of the next measurement (advanced by every step, kept by `reset`).
    clock: u64,
    gamma_update: f64,
    gamma_sum: f64,
    // State.
    x_hat: DVector<f64>,
    r0: DVector<f64>,
    since_carry: usize,
    since_reset: usize,
    beta: f64,
    rho: DVector<f64>,
    sigma: f64,
    x_lo: DVector<f64>,
    x_hi: DVector<f64>,
    y_lo: f64,
    y_hi: f64,
    all_consistent: bool,
    steps: u64,
    /// The step's constants as the step reads them.
    consts: TangConsts<f64>,
    // Scratch.
    s1: DVector<f64>,
}

/// The constants of a Tang observer's step, as the step reads them: one value per run (`T = f64`,
/// the observer's own) or splatted to every lane once (`T = f64x4`, its lanes), so that the step
/// converts nothing; the tables indexed by the runs' own counts stay with the observer. Matrices
/// column-major.
#[derive(Debug, Clone, Default)]
struct TangConsts<T> {
    a: Vec<T>,
    carry: Vec<T>,
    b: Vec<T>,
    h: Vec<T>,
    h_abs: Vec<T>,
    gain: Vec<T>,
    c_w: Vec<T>,
    v: T,
    gamma_sum: T,
    /// `1 + γ` of the sums.
    one_g: T,
    gamma_update: T,
    model_a: T,
    model_b: T,
    a_norm: T,
    b_norm: T,
    l_norm: T,
    h_norm: T,
    cw_norm: T,
    theta: T,
    c_beta: T,
}

impl<T: Lanes> TangConsts<T> {
    /// The constants of `o`'s step, one value per run or splatted to every lane.
    fn of(o: &TangObserver) -> Self {
        TangConsts {
            a: splat_all(o.a.as_slice()),
            carry: splat_all(o.carry.as_slice()),
            b: splat_all(o.b.as_slice()),
            h: splat_all(o.h.as_slice()),
            h_abs: splat_all(o.h_abs.as_slice()),
            gain: splat_all(o.gain.as_slice()),
            c_w: splat_all(o.c_w.as_slice()),
            v: T::splat(o.v),
            gamma_sum: T::splat(o.gamma_sum),
            one_g: T::splat(1.0 + o.gamma_sum),
            gamma_update: T::splat(o.gamma_update),
            model_a: T::splat(o.model_a),
            model_b: T::splat(o.model_b),
            a_norm: T::splat(o.a_norm),
            b_norm: T::splat(o.b_norm),
            l_norm: T::splat(o.l_norm),
            h_norm: T::splat(o.h_norm),
            cw_norm: T::splat(o.cw_norm),
            theta: T::splat(o.theta),
            c_beta: T::splat(o.c_beta),
        }
    }
}

/// A bound `γ_k ≥ k u / (1 − k u)` (u = ε/2) of the relative rounding error of a length-k sum
/// of products.
fn gamma(k: usize) -> f64 {
    (k as f64 + 1.0) * f64::EPSILON
}

impl TangObserver {
    /// Design the observer with the default [`TangOptions`]. See [`TangObserver::with_options`].
    ///
    /// # Arguments
    /// * `model`: the sampled plant (from [`discretise`](crate::discretise())).
    /// * `h`: the 1 × n output row `H`.
    /// * `poles`: n continuous-time design poles with negative real parts, real or complex in
    ///   conjugate pairs (`f64` or [`Complex<f64>`]).
    /// * `d_lo`, `d_hi`: bounds of the p disturbance channels, `d_lo ≤ d(t) ≤ d_hi`.
    /// * `v_bound`: the measurement-noise bound `V ≥ 0`.
    ///
    /// # Returns
    /// The observer, or a [`DesignError`]. Its box is the point `0` until
    /// [`reset`](BoundingObserver::reset) sets the initial box.
    ///
    /// # Complexity
    /// `O(K n³)`, see [`TangObserver`].
    ///
    /// # Example
    /// ```
    /// use nalgebra::{dmatrix, dvector, RowDVector};
    /// use dyndiag_observers::{discretise, BoundingObserver, IntervalObserver, TangObserver};
    ///
    /// let f = dmatrix![0.0, 1.0; -2.0, -3.0];
    /// let model = discretise(&f, &dvector![0.0, 1.0], &dmatrix![0.0; 1.0], 0.05).unwrap();
    /// let h = RowDVector::from_row_slice(&[1.0, 0.0]);
    /// let (lo, hi) = (dvector![-0.1], dvector![0.1]);
    /// let mut obs = TangObserver::new(&model, &h, &[-4.0, -6.0], &lo, &hi, 0.01).unwrap();
    /// obs.reset(&dvector![-1.0, -1.0], &dvector![1.0, 1.0]).unwrap();
    /// // The plant at rest at the origin, measured without noise.
    /// for _ in 0..400 {
    ///     assert!(obs.step(0.0, 0.0).unwrap().consistent);
    /// }
    /// let (xl, xh) = obs.bounds();
    /// assert!(xl[0] <= 0.0 && 0.0 <= xh[0]);
    /// // Never wider than the interval observer with the same poles (which reports full widths).
    /// let io = IntervalObserver::new(&model, &h, &[-4.0, -6.0], &lo, &hi, 0.01).unwrap();
    /// assert!(2.0 * obs.steady_state().y <= io.steady_state().y);
    /// ```
    ///
    /// # Reference
    /// Tang et al. (2019), see [`TangObserver`].
    pub fn new<P: Copy + Into<Complex<f64>>>(
        model: &Discrete,
        h: &RowDVector<f64>,
        poles: &[P],
        d_lo: &DVector<f64>,
        d_hi: &DVector<f64>,
        v_bound: f64,
    ) -> Result<Self, DesignError> {
        Self::with_options(model, h, poles, d_lo, d_hi, v_bound, &TangOptions::default())
    }

    /// Design the observer.
    ///
    /// # What it computes
    /// The verified gain `L`, the disturbance box's centre `c_w` and radius `r_w` (plus the model
    /// accuracy of its centre), the powers `M^i` for `i ≤ K` with their rounding-error bound, the
    /// partial sums `D_k`, `S_k` for `k < K`, their rigorous limits `D_∞`, `S_∞`, and the constants
    /// of the per-step allowances (see [`TangObserver`]).
    ///
    /// # Arguments
    /// As [`TangObserver::new`], plus `options`.
    ///
    /// # Returns
    /// The observer (box the point 0 until [`reset`](BoundingObserver::reset)), or a
    /// [`DesignError`]: shapes, non-finite values, a bad bound or option, a wrong pole count, a pole
    /// with non-negative real part (`NonNegativePole`), a placement failure (`Placement`), an error
    /// dynamics that does not decay within `options.max_horizon` steps (`HorizonTooLong`), or
    /// rounding bounds that would be amplified too much (`RoundingAmplified`).
    ///
    /// # Complexity
    /// `O(K n³)`.
    ///
    /// # Example
    /// ```
    /// use nalgebra::{dmatrix, dvector, RowDVector};
    /// use dyndiag_observers::{discretise, Complex, DesignError, TangObserver, TangOptions};
    ///
    /// let model = discretise(&dmatrix![0.0, 1.0; -2.0, -3.0], &dvector![0.0, 1.0], &dmatrix![0.0; 1.0], 0.05).unwrap();
    /// let h = RowDVector::from_row_slice(&[1.0, 0.0]);
    /// let (lo, hi) = (dvector![-0.1], dvector![0.1]);
    /// // Complex poles are fine.
    /// let pair = [Complex::new(-5.0, 2.0), Complex::new(-5.0, -2.0)];
    /// let obs = TangObserver::new(&model, &h, &pair, &lo, &hi, 0.01).unwrap();
    /// assert!(obs.horizon() > 10);
    /// // Slow poles need a long horizon.
    /// let short = TangOptions::default().with_max_horizon(50);
    /// let err = TangObserver::with_options(&model, &h, &[-0.5, -0.6], &lo, &hi, 0.01, &short).unwrap_err();
    /// assert!(matches!(err, DesignError::HorizonTooLong { max: 50, .. }));
    /// ```
    ///
    /// # Reference
    /// Tang et al. (2019); Higham (2002) and Joldes et al. (2017) for the rounding bounds.
    pub fn with_options<P: Copy + Into<Complex<f64>>>(
        model: &Discrete,
        h: &RowDVector<f64>,
        poles: &[P],
        d_lo: &DVector<f64>,
        d_hi: &DVector<f64>,
        v_bound: f64,
        options: &TangOptions,
    ) -> Result<Self, DesignError> {
        Self::build(model, h, poles, (d_lo, d_hi), None, v_bound, options)
    }

    /// Design the observer for a disturbance that is, besides the constant box `[d_lo, d_hi]`, a
    /// sum of harmonics with known periods (amplitude intervals; known, partly known or unknown
    /// phases).
    ///
    /// # What it computes
    /// As [`TangObserver::with_options`], with the known part `f_k` of the harmonics' one-step
    /// effect ([`HarmonicForcing::add_known`]) fed forward into the point estimate,
    /// `x̂_{k+1} = A x̂_k + B u_k + L (y_k − H x̂_k) + c_w + f_k`, and the constant componentwise
    /// bound of the remainder `|w_k − f_k|` ([`HarmonicForcing::remainder_radius`]) added to the
    /// radius `r_w` of the error's drive. `k` is the observer's clock ([`clock`](Self::clock),
    /// kept by [`reset`](BoundingObserver::reset)).
    ///
    /// # Guarantee
    /// As [`TangObserver`]'s, when every harmonic's amplitude and phase lie in the given sets and
    /// the clock counts the plant's samples from the phases' time origin.
    ///
    /// # Errors
    /// As [`TangObserver::with_options`]; [`DesignError::Shape`] if the forcing's state
    /// dimension differs.
    ///
    /// # Complexity
    /// As [`TangObserver::with_options`]; each step costs `O(H n)` more for `H` components.
    #[allow(clippy::too_many_arguments)]
    pub fn with_harmonics<P: Copy + Into<Complex<f64>>>(
        model: &Discrete,
        h: &RowDVector<f64>,
        poles: &[P],
        d_lo: &DVector<f64>,
        d_hi: &DVector<f64>,
        forcing: &HarmonicForcing,
        v_bound: f64,
        options: &TangOptions,
    ) -> Result<Self, DesignError> {
        Self::build(model, h, poles, (d_lo, d_hi), Some(forcing), v_bound, options)
    }

    /// The sample index of the next measurement (see [`TangObserver::with_harmonics`]).
    pub fn clock(&self) -> u64 {
        self.clock
    }

    /// Set the sample index of the next measurement (for a run that does not start at `t = 0`).
    pub fn set_clock(&mut self, k: u64) {
        self.clock = k;
    }

    fn build<P: Copy + Into<Complex<f64>>>(
        model: &Discrete,
        h: &RowDVector<f64>,
        poles: &[P],
        (d_lo, d_hi): (&DVector<f64>, &DVector<f64>),
        forcing: Option<&HarmonicForcing>,
        v_bound: f64,
        options: &TangOptions,
    ) -> Result<Self, DesignError> {
        let (n, _) = check_plant(model, h)?;
        if model.b.ncols() != 1 {
            return Err(DesignError::Shape {
                what: "B",
                expected: (n, 1),
                found: model.b.shape(),
            });
        }
        if let Some(f) = forcing
            && f.n() != n
        {
            return Err(DesignError::Shape {
                what: "harmonic forcing",
                expected: (n, 1),
                found: (f.n(), 1),
            });
        }
        let a = &model.a;
        check_non_negative("V", v_bound)?;
        let delta = options.model_rel_error;
        check_non_negative("model_rel_error", delta)?;
        let tol = options.horizon_tol;
        if !(tol.is_finite() && tol > 0.0 && tol < 1.0) {
            return Err(DesignError::BadBound {
                what: "horizon_tol",
                detail: format!("must be in (0, 1), got {tol}"),
            });
        }
        if options.max_horizon == 0 {
            return Err(DesignError::BadBound {
                what: "max_horizon",
                detail: "must be at least 1".to_string(),
            });
        }
        check_pole_count(poles, n)?;
        // Poles: any with negative real parts (complex ones are paired by the placement).
        let mut mu = Vec::with_capacity(n);
        for (index, &p) in poles.iter().enumerate() {
            let p = check_pole(index, p, false)?;
            mu.push(exp_complex(p, model.step));
        }
        let (w_lo, w_hi) = model.disturbance_box(d_lo, d_hi)?;
        let placement = place_observer_with(a, h, &mu, &options.placement)?;
        let l = placement.gain.column(0).into_owned();

        // The disturbance box as centre ± radius, with the model accuracy of its centre e_int·mid.
        let mid_sum: f64 = d_lo
            .iter()
            .zip(d_hi.iter())
            .map(|(lo, hi)| (0.5 * lo + 0.5 * hi).abs())
            .sum();
        let model_w = delta * max_abs(model.e_int.as_slice()) * mid_sum * (1.0 + gamma(n));
        let c_w = w_lo.zip_map(&w_hi, |lo, hi| 0.5 * lo + 0.5 * hi);
        let mut r_w = DVector::zeros(n);
        for i in 0..n {
            r_w[i] = (w_hi[i] - c_w[i]).max(c_w[i] - w_lo[i]) * (1.0 + 2.0 * f64::EPSILON) + model_w;
        }
        // The harmonics' unknown part, and the accuracy of their responses and known part.
        let mut forcing_norm = 0.0;
        if let Some(f) = forcing {
            let rem = f.remainder_radius();
            let mag = f.magnitude();
            for i in 0..n {
                // The known part's phases are computed within PHASE_ROUNDING (each of sin and cos).
                r_w[i] = (r_w[i] + rem[i] + (2.0 * delta + 2.0 * PHASE_ROUNDING) * mag[i])
                    * (1.0 + 2.0 * f64::EPSILON);
            }
            forcing_norm = mag.amax();
        }

        let l_abs = l.abs();
        let h_abs = h.abs();
        let u = UNIT_ROUNDOFF;
        // Products with the powers formed in f64 (from P̃_j's high part, |lo| ≤ u |hi|).
        let gn = gamma(n) + f64::EPSILON;

        // Powers P̃_j ≈ M^j in double-word arithmetic, partial sums, until the horizon is
        // accepted. Only the high parts are stored and used below: |P̃_j| ≤ |hi| (1 + u), covered
        // by the inflation `infl` applied to everything derived from them.
        let m_dd = DdMatrix::a_minus_lh(a, &l, h);
        let mut p_dd = DdMatrix::identity(n);
        let mut p_next = DdMatrix::identity(n);
        let mut g_sum = DMatrix::<f64>::zeros(n, n);
        let mut d = DVector::<f64>::zeros(n);
        let mut s = 0.0_f64;
        let mut pow: Vec<f64> = Vec::new();
        let mut out_pow: Vec<f64> = Vec::new();
        let mut d_pre: Vec<f64> = Vec::new();
        let mut s_pre: Vec<f64> = Vec::new();
        let mut pl = DVector::<f64>::zeros(n);
        let mut tmp = DVector::<f64>::zeros(n);
        let mut horizon = None;
        let max_horizon = options
            .max_horizon
            .min(MAX_HORIZON_BYTES / (8 * (n * n + 2 * n + 1)))
            .max(1);
        for j in 0..=max_horizon {
            let p = &p_dd.hi;
            let p_abs = p.abs();
            let hp = h * p;
            if !(all_finite(p.iter()) && all_finite(d.iter()) && s.is_finite()) {
                return Err(DesignError::NonFinite {
                    what: "powers of A − L H",
                });
            }
            if j >= 1 && norm_inf(&p_abs) <= TANG_TAIL_NORM {
                // First tail terms against the partial sums.
                tmp.gemv(1.0, &p_abs, &d, 0.0);
                let d_max = d.amax();
                let state_ok = (0..n).all(|i| tmp[i] <= tol * d[i] + tol * 1e-9 * d_max);
                let out_tail = hp.abs().dot(&d.transpose());
                let out_ok = out_tail <= tol * s + tol * 1e-9 * h_abs.dot(&d.transpose());
                if state_ok && out_ok {
                    horizon = Some(j);
                    break;
                }
            }
            if j == max_horizon {
                break;
            }
            pow.extend_from_slice(p_abs.as_slice());
            out_pow.extend(hp.iter().map(|v| v.abs()));
            d_pre.extend_from_slice(d.as_slice());
            s_pre.push(s);
            pl.gemv(1.0, p, &l, 0.0);
            let hpl = h.dot(&pl.transpose());
            d.gemv(1.0, &p_abs, &r_w, 1.0);
            for i in 0..n {
                d[i] += pl[i].abs() * v_bound;
            }
            s += hp.abs().dot(&r_w.transpose()) + hpl.abs() * v_bound;
            g_sum += &p_abs;
            m_dd.mul_into(&p_dd, &mut p_next);
            std::mem::swap(&mut p_dd, &mut p_next);
        }
        let p = p_dd.hi;
        let Some(horizon) = horizon else {
            return Err(DesignError::HorizonTooLong {
                max: max_horizon,
                norm: norm_inf(&p.abs()),
            });
        };
        let k_h = horizon;

        // Rounding of the powers: |P̃_{j+1} − M P̃_j| ≤ N |P̃_j| with M the exact A − L H of the
        // stored A and L (double-word product error and the error of the double-word M); then
        // |M^j − P̃_j| ≤ Σ_{i<j} |M^{j−1−i}| N |P̃_i| ≤ G_M N G with G = Σ_{i<K} |P̃_i| and
        // G_M = Σ_{i<K} |M^i| ≤ G (I − X)⁻¹, X = N G, so |M^j − P̃_j| ≤ G X (I − X)⁻¹ =: Ē
        // for every j ≤ K.
        // One relative inflation covers every sum of non-negative terms below (at most K + n
        // terms) and the nine products of the Neumann tail.
        let infl = 1.0 + 2.0 * gamma(k_h + 10 * n + 16);
        let g_b = &g_sum * infl;
        let n_err = (m_dd.hi.abs() * (8.0 * (n + 2) as f64) + (a.abs() + &l_abs * &h_abs) * 3.0) * (u * u);
        let x_mat = (&n_err * &g_b) * infl;
        let x_norm = norm_inf(&x_mat) * infl;
        if x_norm.is_nan() || x_norm > 0.5 {
            return Err(DesignError::RoundingAmplified { gain: x_norm });
        }
        let gx = (&g_b * &x_mat) * infl;
        let mut e_bar = gx.clone();
        for i in 0..n {
            let row: f64 = gx.row(i).sum() * x_norm / (1.0 - x_norm);
            for c in 0..n {
                e_bar[(i, c)] = (e_bar[(i, c)] + row) * infl;
            }
        }
        let power_error = norm_inf(&e_bar);
        let carry = (p.abs() + &e_bar) * infl;
        let carry_norm = norm_inf(&carry) * infl;
        if carry_norm.is_nan() || carry_norm >= 1.0 {
            return Err(DesignError::HorizonTooLong {
                max: max_horizon,
                norm: carry_norm,
            });
        }

        // Corrections of the partial sums for the power errors and the products with L and H.
        let drive = &r_w + &l_abs * v_bound;
        let e_d = (&e_bar * &drive + (&g_b * &l_abs) * (gn * v_bound)) * infl;
        let h_e = &h_abs * &e_bar;
        let e_s = (h_e.dot(&drive.transpose())
            + gn * (&h_abs * &g_b).dot(&(&r_w + &l_abs * ((2.0 + gn) * v_bound)).transpose()))
            * infl;
        for k in 1..k_h {
            for i in 0..n {
                let v = &mut d_pre[k * n + i];
                *v = *v * infl + e_d[i];
            }
            s_pre[k] = s_pre[k] * infl + e_s;
        }
        let d_k = &d * infl + &e_d;
        let s_k = s * infl + e_s;
        // D_∞ ≤ Σ_q P^q D_K: eight Neumann terms, then ‖P‖^q ‖·‖_∞ for the rest.
        let mut t = &carry * &d_k;
        let mut acc = t.clone();
        for _ in 0..8 {
            if t.amax() == 0.0 {
                break;
            }
            t = &carry * &t;
            acc += &t;
        }
        let rest = carry_norm / (1.0 - carry_norm) * t.amax();
        let d_inf = (&d_k + &acc).add_scalar(rest) * (infl * infl);
        let eta = (h * &p).abs() + &h_e + (&h_abs * p.abs()) * gn;
        let s_inf = (s_k + eta.dot(&d_inf.transpose())) * (infl * infl);

        // The initial-box terms: |P̃_i| + Ē ≥ |M^i| and the output rows.
        let mut norms = Vec::with_capacity(k_h);
        for i in 0..k_h {
            let block = &mut pow[i * n * n..(i + 1) * n * n];
            let mut row_sums = vec![0.0_f64; n];
            for c in 0..n {
                for r in 0..n {
                    let v = &mut block[c * n + r];
                    // Output row: |H P̃_i| + γ |H| |P̃_i| + |H| Ē.
                    out_pow[i * n + c] += gn * h_abs[r] * *v;
                    *v = (*v + e_bar[(r, c)]) * infl;
                    row_sums[r] += *v;
                }
                out_pow[i * n + c] = (out_pow[i * n + c] + h_e[c]) * infl;
            }
            norms.push(row_sums.iter().fold(0.0_f64, |m, &v| m.max(v)) * infl);
        }

        // Per-step allowances: ‖|M^m|‖_∞ ≤ C θ^m with θ = ‖P‖^{1/K}.
        let theta = (carry_norm.max(1e-12).powf(1.0 / k_h as f64) * (1.0 + 4.0 * f64::EPSILON)).min(1.0);
        let c_beta = norms
            .iter()
            .enumerate()
            .fold(0.0_f64, |c, (i, &nm)| c.max(nm / theta.powi(i as i32)))
            * (1.0 + gamma(k_h));
        let model_a = delta * max_abs(a.as_slice());
        let model_b = delta * max_abs(model.b.as_slice());
        let allowance_gain = if theta < 1.0 {
            c_beta * n as f64 * model_a / (1.0 - theta)
        } else {
            f64::INFINITY
        };
        if allowance_gain.is_nan() || allowance_gain >= 0.5 {
            return Err(DesignError::RoundingAmplified { gain: allowance_gain });
        }
        let everything_finite = all_finite(pow.iter())
            && all_finite(out_pow.iter())
            && all_finite(d_pre.iter())
            && all_finite(s_pre.iter())
            && all_finite(d_inf.iter())
            && s_inf.is_finite()
            && c_beta.is_finite()
            && all_finite(c_w.iter())
            && all_finite(r_w.iter());
        if !everything_finite {
            return Err(DesignError::NonFinite {
                what: "observer constants",
            });
        }

        let mut obs = TangObserver {
            n,
            horizon: k_h,
            a: a.clone(),
            b: model.b.column(0).into_owned(),
            h: h.clone(),
            h_abs,
            l_norm: max_abs(l.as_slice()),
            gain: l,
            placement,
            cw_norm: c_w.amax() + forcing_norm,
            forcing: forcing.map(|f| Box::new(f.clone())),
            clock: 0,
            c_w,
            r_w,
            v: v_bound,
            pow,
            out_pow,
            // D_∞ and S_∞ after the partial sums: the tables indexed by min(k, K).
            d_pre: d_pre.iter().chain(d_inf.iter()).copied().collect(),
            s_pre: s_pre.iter().copied().chain([s_inf]).collect(),
            d_inf,
            s_inf,
            carry,
            carry_norm,
            power_error,
            theta,
            c_beta,
            allowance_gain,
            model_a,
            model_b,
            a_norm: norm_inf(a),
            b_norm: model.b.amax(),
            h_norm: h.iter().map(|v| v.abs()).sum(),
            gamma_update: gamma(n + 4) * 1.01,
            gamma_sum: gamma(n + 4),
            x_hat: DVector::zeros(n),
            r0: DVector::zeros(n),
            since_carry: 0,
            since_reset: 0,
            beta: 0.0,
            rho: DVector::zeros(n),
            sigma: 0.0,
            x_lo: DVector::zeros(n),
            x_hi: DVector::zeros(n),
            y_lo: 0.0,
            y_hi: 0.0,
            all_consistent: true,
            steps: 0,
            consts: TangConsts::default(),
            s1: DVector::zeros(n),
        };
        obs.consts = TangConsts::of(&obs);
        obs.with_state(|o, st, _| o.refresh(&o.consts, st));
        Ok(obs)
    }

    /// The observer gain `L` (`eig(A − L H) = e^{λ_i h}`).
    pub fn gain(&self) -> &DVector<f64> {
        &self.gain
    }

    /// The verified placement of the gain (route, condition number, eigenvalues).
    pub fn placement(&self) -> &Placement {
        &self.placement
    }

    /// The horizon `K`: sums are stored for `k < K`, their limits used from `K` on.
    pub fn horizon(&self) -> usize {
        self.horizon
    }

    /// The point estimate `x̂_k` (the centre of the box).
    pub fn estimate(&self) -> &DVector<f64> {
        &self.x_hat
    }

    /// The current state radius `ρ_k` (half-widths of the box, allowances included).
    pub fn radius(&self) -> &DVector<f64> {
        &self.rho
    }

    /// The current output radius `σ_k` (the consistency interval is `H x̂_k ± (σ_k + V)`, up to
    /// the rounding of `H x̂_k`).
    pub fn output_radius(&self) -> f64 {
        self.sigma
    }

    /// Centre `c_w` and radius `r_w` of the one-step disturbance box (the radius includes the
    /// model accuracy of the centre).
    pub fn disturbance_box(&self) -> (&DVector<f64>, &DVector<f64>) {
        (&self.c_w, &self.r_w)
    }

    /// The data-independent part `S_k` of the output radius after `k` steps from a reset (`S_∞`
    /// bound for `k ≥ K`), with its rounding corrections. Non-decreasing in `k`.
    pub fn output_sum(&self, k: usize) -> f64 {
        if k < self.horizon {
            self.s_pre[k]
        } else {
            self.s_inf
        }
    }

    /// `‖P‖_∞` with `P ≥ |M^K|` (at most [`TANG_TAIL_NORM`] plus the power error): the factor by
    /// which the carried-over initial radius shrinks every `K` steps.
    pub fn carry_norm(&self) -> f64 {
        self.carry_norm
    }

    /// `‖Ē‖_∞`: the bound of the rounding error of the computed powers `M^j`, `j ≤ K`.
    pub fn power_error(&self) -> f64 {
        self.power_error
    }

    /// The steady-state amplification `g = C n δ ‖A‖_max / (1 − θ)` of the per-step model-accuracy
    /// allowance (see [`TangOptions::model_rel_error`]); designs with `g ≥ 1/2` are rejected
    /// ([`DesignError::RoundingAmplified`]).
    pub fn allowance_gain(&self) -> f64 {
        self.allowance_gain
    }

    /// Number of steps since the last reset.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The steady-state half-widths `ρ_∞` and `σ_∞ + V` (see [`TangSteadyState`]): after a reset
    /// the radii converge to them (from above or below, depending on the initial box) as the
    /// transient `|M^k| r_0` decays, up to the per-step allowances (a relative `g / (1 − g)` with `g`
    /// the [`allowance_gain`](Self::allowance_gain)). Compared with
    /// [`IntervalObserver::steady_state`](crate::IntervalObserver::steady_state), which reports
    /// full widths including `2V`: `2 y` here is never larger than its `y` for the same poles (in
    /// exact arithmetic, since `|H M^j| = |H T⁻¹ Λ^j T| ≤ |H T⁻¹| Λ^j |T|`).
    ///
    /// # Complexity
    /// `O(n)`.
    pub fn steady_state(&self) -> TangSteadyState {
        TangSteadyState {
            x: &self.d_inf * (1.0 + self.gamma_sum),
            y: (self.s_inf + self.v) * (1.0 + self.gamma_sum),
        }
    }

    /// [`refresh_of`](Self::refresh_of) for the observer's dimension.
    fn refresh<T: Lanes>(&self, c: &TangConsts<T>, st: &mut TangState<'_, T>) {
        by_dim!(self.n, N => self.refresh_of::<T, N>(c, st));
    }

    /// Recompute `ρ_k`, `σ_k`, the box and the consistency interval from `x̂_k`, `r_0`, `β_k`, for
    /// one run or for lanes (each lane with its own `k` and carry-over index). `O(n²)`, no
    /// allocation; for `N > 0` every loop has constant bounds.
    #[inline(always)]
    fn refresh_of<T: Lanes, const N: usize>(&self, c: &TangConsts<T>, st: &mut TangState<'_, T>) {
        let n = dim::<N>(self.n);
        let one_g = c.one_g;
        let i = *st.since_carry;
        let (r0, rho, x_hat) = (&st.r0[..n], &mut st.rho[..n], &st.x_hat[..n]);
        let (x_lo, x_hi) = (&mut st.x_lo[..n], &mut st.x_hi[..n]);
        // Every run's stored sums at its own counts.
        let (pow, out_pow) = (T::tables(&self.pow, i, n * n), T::tables(&self.out_pow, i, n));
        let k = *st.since_reset;
        let (d_pre, s_pre) = (T::tables(&self.d_pre, k, n), T::tables(&self.s_pre, k, 1));
        // ρ = |M^i| r_0 as `block_gemv`: from +0, column by column.
        for r in rho.iter_mut() {
            *r = T::splat(0.0);
        }
        for (col, &xc) in r0.iter().enumerate() {
            for (row, yr) in rho.iter_mut().enumerate() {
                *yr = *yr + T::pick(pow, col * n + row) * xc;
            }
        }
        // As `Iterator::sum` of `f64`, which starts from −0.
        let mut sigma = T::splat(-0.0);
        for (j, &r) in r0.iter().enumerate() {
            sigma = sigma + T::pick(out_pow, j) * r;
        }
        sigma = sigma + (T::pick(s_pre, 0) + c.h_norm * *st.beta);
        *st.sigma = sigma * one_g;
        let mut hx = T::splat(0.0);
        let mut hx_mag = T::splat(0.0);
        let two_eps = T::splat(2.0 * f64::EPSILON);
        let (h, h_abs) = (&c.h[..n], &c.h_abs[..n]);
        for j in 0..n {
            let dj = T::pick(d_pre, j);
            let r = (rho[j] + dj + *st.beta) * one_g;
            rho[j] = r;
            let xh = x_hat[j];
            let out = r + two_eps * (xh.abs() + r);
            x_lo[j] = xh - out;
            x_hi[j] = xh + out;
            hx = hx + h[j] * xh;
            hx_mag = hx_mag + h_abs[j] * xh.abs();
        }
        let half = *st.sigma + c.v;
        let slack = c.gamma_sum * (hx_mag + half);
        *st.y_lo = hx - half - slack;
        *st.y_hi = hx + half + slack;
    }

    /// Restart the recursion of one run from the box `[x_lo, x_hi]` (checked by the caller):
    /// centre, radius rounded outwards, `k = 0`, no allowance. Returns `false` (state unchanged but
    /// the scratch) if the radius overflows.
    fn restart_of(&self, st: &mut TangState<'_, f64>, x_lo: &DVector<f64>, x_hi: &DVector<f64>) -> bool {
        let n = self.n;
        for i in 0..n {
            let c = 0.5 * x_lo[i] + 0.5 * x_hi[i];
            let r = (x_hi[i] - c).max(c - x_lo[i]) * (1.0 + 2.0 * f64::EPSILON);
            if !r.is_finite() {
                return false;
            }
            st.s1[i] = r;
        }
        for i in 0..n {
            st.x_hat[i] = 0.5 * x_lo[i] + 0.5 * x_hi[i];
        }
        st.r0.copy_from_slice(st.s1);
        *st.since_carry = [0];
        *st.since_reset = [0];
        *st.beta = 0.0;
        self.refresh(&self.consts, st);
        true
    }

    /// Restart the recursion from the box `[x_lo, x_hi]` (checked by the caller). Returns `false`
    /// (state unchanged) if the radius overflows.
    fn restart(&mut self, x_lo: &DVector<f64>, x_hi: &DVector<f64>) -> bool {
        self.with_state(|o, st, _| o.restart_of(st, x_lo, x_hi))
    }

    /// One step of one run or of lanes, in the order documented at [`TangObserver`]: the
    /// consistency of `y` with the current interval, then the estimate's update (with the known
    /// harmonic part of sample `clock` from `forcing`), the allowance, the indices, the carry-over
    /// of the initial radius and the refreshed bounds. Returns the lanes in which `y` is consistent
    /// (bit `l`) and the interval. `O(n²)`, no allocation; for `N > 0` every loop has constant
    /// bounds.
    #[inline(always)]
    fn advance<T: Lanes, const N: usize>(
        &self,
        c: &TangConsts<T>,
        st: &mut TangState<'_, T>,
        (u, y): (T, T),
        forcing: Option<&mut HarmonicForcing>,
        clock: u64,
    ) -> (u32, T, T) {
        let n = dim::<N>(self.n);
        // 1. Consistency of y_k.
        let (y_lo, y_hi) = (*st.y_lo, *st.y_hi);
        let consistent = y.within(y_lo, y_hi);

        // 2. The per-step allowance: model accuracy on |x_k| ≤ |x̂_k| + ρ_k and |u_k|, and the
        //    rounding of the update below (in the ∞-norm). H x̂ as `nalgebra`'s `dot` of rows: from
        //    0, then acc + h_j x̂_j (its +0 partial sums change nothing after the first term).
        let (x_hat, rho, s1) = (&mut st.x_hat[..n], &st.rho[..n], &mut st.s1[..n]);
        let (h, b, gain, c_w) = (&c.h[..n], &c.b[..n], &c.gain[..n], &c.c_w[..n]);
        let mut hx = T::splat(0.0) + h[0] * x_hat[0];
        for j in 1..n {
            hx = hx + h[j] * x_hat[j];
        }
        let r = y - hx;
        let x_inf = amax(x_hat);
        let mut x_1 = T::splat(-0.0);
        for (&x, &p) in x_hat.iter().zip(rho.iter()) {
            x_1 = x_1 + (x.abs() + p);
        }
        let alpha = c.model_a * x_1
            + c.model_b * u.abs()
            + c.gamma_update
                * (c.a_norm * x_inf
                    + c.b_norm * u.abs()
                    + c.l_norm * (r.abs() + y.abs() + c.h_norm * x_inf)
                    + c.cw_norm);

        // 3. x̂_{k+1} = A x̂_k + B u_k + L r_k + c_w (+ f_k), as `gemv`, `axpy`, `+=`, `axpy`.
        gemv(&c.a, x_hat, s1);
        for i in 0..n {
            s1[i] = u * b[i] + s1[i];
        }
        for i in 0..n {
            s1[i] = r * gain[i] + s1[i];
        }
        for i in 0..n {
            s1[i] = s1[i] + c_w[i];
        }
        if let Some(f) = forcing {
            f.known_terms(clock, |a, v| {
                for (s, &vi) in s1.iter_mut().zip(v.iter()) {
                    *s = T::splat(a * vi) + *s;
                }
            });
        }
        x_hat.copy_from_slice(s1);
        *st.beta = (c.theta * *st.beta + c.c_beta * alpha) * T::splat(1.0 + 4.0 * f64::EPSILON);

        // 4. Indices, carry-over of the initial radius (in the lanes whose count reaches K), radii
        //    and bounds.
        let mut carried = 0u32;
        for (l, (k, cc)) in st
            .since_reset
            .as_mut()
            .iter_mut()
            .zip(st.since_carry.as_mut().iter_mut())
            .enumerate()
        {
            *k = (*k + 1).min(self.horizon);
            *cc += 1;
            if *cc == self.horizon {
                *cc = 0;
                carried |= 1 << l;
            }
        }
        if carried != 0 {
            let (r0, s1) = (&mut st.r0[..n], &mut st.s1[..n]);
            gemv(&c.carry, r0, s1);
            for (r, &s) in r0.iter_mut().zip(s1.iter()) {
                let s = s * c.one_g;
                for l in (0..T::WIDTH).filter(|l| carried & (1 << l) != 0) {
                    r.set_lane(l, s.lane(l));
                }
            }
        }
        self.refresh_of::<T, N>(c, st);
        (consistent, y_lo, y_hi)
    }

    /// Runs `f` on the observer's constants, its own state and its forcing (moved out meanwhile,
    /// no copy).
    fn with_state<R>(
        &mut self,
        f: impl FnOnce(&Self, &mut TangState<'_, f64>, Option<&mut HarmonicForcing>) -> R,
    ) -> R {
        use std::mem::take;
        let mut v = [
            take(&mut self.x_hat),
            take(&mut self.r0),
            take(&mut self.rho),
            take(&mut self.x_lo),
            take(&mut self.x_hi),
            take(&mut self.s1),
        ];
        let mut forcing = self.forcing.take();
        let (mut since_carry, mut since_reset) = ([self.since_carry], [self.since_reset]);
        let (mut beta, mut sigma, mut y_lo, mut y_hi) = (self.beta, self.sigma, self.y_lo, self.y_hi);
        let r = {
            let [x_hat, r0, rho, x_lo, x_hi, s1] = &mut v;
            let mut st = TangState {
                x_hat: x_hat.as_mut_slice(),
                r0: r0.as_mut_slice(),
                rho: rho.as_mut_slice(),
                x_lo: x_lo.as_mut_slice(),
                x_hi: x_hi.as_mut_slice(),
                s1: s1.as_mut_slice(),
                beta: &mut beta,
                sigma: &mut sigma,
                y_lo: &mut y_lo,
                y_hi: &mut y_hi,
                since_carry: &mut since_carry,
                since_reset: &mut since_reset,
            };
            f(self, &mut st, forcing.as_deref_mut())
        };
        let [x_hat, r0, rho, x_lo, x_hi, s1] = v;
        (self.x_hat, self.r0, self.rho, self.x_lo, self.x_hi, self.s1) = (x_hat, r0, rho, x_lo, x_hi, s1);
        self.forcing = forcing;
        [self.since_carry] = since_carry;
        [self.since_reset] = since_reset;
        (self.beta, self.sigma, self.y_lo, self.y_hi) = (beta, sigma, y_lo, y_hi);
        r
    }
}

/// The state of a Tang observer, borrowed: of one run (`T = f64`) or of [`LANES`](crate::LANES)
/// runs (`T = f64x4`), with the scratch of a step.
struct TangState<'a, T: Lanes> {
    x_hat: &'a mut [T],
    r0: &'a mut [T],
    rho: &'a mut [T],
    x_lo: &'a mut [T],
    x_hi: &'a mut [T],
    s1: &'a mut [T],
    beta: &'a mut T,
    sigma: &'a mut T,
    y_lo: &'a mut T,
    y_hi: &'a mut T,
    since_carry: &'a mut T::Counts,
    since_reset: &'a mut T::Counts,
}

impl BoundingObserver for TangObserver {
    fn n(&self) -> usize {
        self.n
    }

    fn reset(&mut self, x_lo: &DVector<f64>, x_hi: &DVector<f64>) -> Result<(), InputError> {
        check_box(x_lo, x_hi, self.n)?;
        if !self.restart(x_lo, x_hi) {
            return Err(InputError::NonFinite {
                what: "x_hi − x_lo"
            });
        }
        self.all_consistent = true;
        self.steps = 0;
        Ok(())
    }

    /// See [`TangObserver`] for the exact order: test `y` against `H x̂ ± (σ + V)`, then update.
    /// `O(n²)`, no allocation.
    fn step(&mut self, u: f64, y: f64) -> Result<Consistency, InputError> {
        if !u.is_finite() {
            return Err(InputError::NonFinite { what: "u" });
        }
        if !y.is_finite() {
            return Err(InputError::NonFinite { what: "y" });
        }
        let clock = self.clock;
        let (consistent, y_lo, y_hi) = self
            .with_state(|o, st, f| by_dim!(o.n, N => o.advance::<f64, N>(&o.consts, st, (u, y), f, clock)));
        let consistent = consistent != 0;
        self.clock += 1;
        self.all_consistent &= consistent;
        self.steps += 1;
        Ok(Consistency {
            consistent,
            y_lo,
            y_hi,
        })
    }

    fn bounds(&self) -> (&DVector<f64>, &DVector<f64>) {
        (&self.x_lo, &self.x_hi)
    }

    fn output_bounds(&self) -> (f64, f64) {
        (self.y_lo, self.y_hi)
    }

    fn consistent(&self) -> bool {
        self.all_consistent
    }

    /// Intersects the current box with the given one. If the intersection is empty, records an
    /// inconsistency and returns `Ok(false)` with the state unchanged; if it narrows some
    /// component, restarts the recursion from it (see [`TangObserver`]); otherwise changes
    /// nothing. `O(n²)`.
    fn intersect(&mut self, x_lo: &DVector<f64>, x_hi: &DVector<f64>) -> Result<bool, InputError> {
        check_box(x_lo, x_hi, self.n)?;
        let lo = self.x_lo.zip_map(x_lo, f64::max);
        let hi = self.x_hi.zip_map(x_hi, f64::min);
        if (0..self.n).any(|i| lo[i] > hi[i]) {
            self.all_consistent = false;
            return Ok(false);
        }
        let narrower = (0..self.n).any(|i| lo[i] > self.x_lo[i] || hi[i] < self.x_hi[i]);
        if narrower && !self.restart(&lo, &hi) {
            return Err(InputError::NonFinite {
                what: "x_hi − x_lo"
            });
        }
        Ok(true)
    }
}

/// [`LANES`](crate::LANES) runs of one [`TangObserver`] advanced together ([`BoundingLanes`]):
/// the estimate, radii and bounds of every run as one [`f64x4`] per component, each run with its
/// own indices into the stored sums (they differ once runs restart at different samples); the
/// constants, the known harmonic part and the clock shared (the clock is the plant's sample index,
/// the same in every run).
///
/// # Guarantee
/// Every lane performs the operations of [`TangObserver`]'s `reset`, `step` and `bounds` for its
/// run, in the same order (the step's arithmetic is one implementation, generic over [`Lanes`]),
/// so its bounds and verdicts are those of a scalar observer fed the same data, bit for bit. The
/// lanes keep no consistency record or step count.
///
/// # Complexity
/// Each [`step`](BoundingLanes::step) `O(n²)` vector operations (the stored sums gathered per lane;
/// plus `O(H n)` for `H` known harmonic components, shared), no allocation; memory: a copy of the
/// observer, `O(K n²)` for its horizon `K`.
#[derive(Debug, Clone)]
pub struct TangLanes {
    obs: TangObserver,
    /// The observer's step constants, splatted to every lane.
    consts: TangConsts<f64x4>,
    forcing: Option<Box<HarmonicForcing>>,
    clock: u64,
    x_hat: Vec<f64x4>,
    r0: Vec<f64x4>,
    rho: Vec<f64x4>,
    x_lo: Vec<f64x4>,
    x_hi: Vec<f64x4>,
    s1: Vec<f64x4>,
    beta: f64x4,
    sigma: f64x4,
    y_lo: f64x4,
    y_hi: f64x4,
    since_carry: [usize; LANES],
    since_reset: [usize; LANES],
    /// A lane's state during its restart: x̂, r_0, ρ, x_lo, x_hi, scratch.
    one: [DVector<f64>; 6],
}

impl TangLanes {
    /// Every lane in the state of `obs` (its estimate, radii, indices and clock). `O(n²)`.
    pub fn new(obs: &TangObserver) -> Self {
        let splat = |v: &DVector<f64>| v.iter().map(|&x| f64x4::splat(x)).collect::<Vec<_>>();
        let n = obs.n;
        let mut own = obs.clone();
        let forcing = own.forcing.take();
        TangLanes {
            consts: TangConsts::of(obs),
            forcing,
            clock: obs.clock,
            x_hat: splat(&obs.x_hat),
            r0: splat(&obs.r0),
            rho: splat(&obs.rho),
            x_lo: splat(&obs.x_lo),
            x_hi: splat(&obs.x_hi),
            s1: vec![f64x4::ZERO; n],
            beta: f64x4::splat(obs.beta),
            sigma: f64x4::splat(obs.sigma),
            y_lo: f64x4::splat(obs.y_lo),
            y_hi: f64x4::splat(obs.y_hi),
            since_carry: [obs.since_carry; LANES],
            since_reset: [obs.since_reset; LANES],
            one: std::array::from_fn(|_| DVector::zeros(n)),
            obs: own,
        }
    }

    /// The sample index of the next measurement (every lane's).
    pub fn clock(&self) -> u64 {
        self.clock
    }
}

impl BoundingLanes for TangLanes {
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
        let (mut since_carry, mut since_reset) = ([0], [0]);
        let (mut beta, mut sigma, mut y_lo, mut y_hi) = (0.0, 0.0, 0.0, 0.0);
        let [x_hat, r0, rho, lo, hi, s1] = &mut self.one;
        let mut st = TangState {
            x_hat: x_hat.as_mut_slice(),
            r0: r0.as_mut_slice(),
            rho: rho.as_mut_slice(),
            x_lo: lo.as_mut_slice(),
            x_hi: hi.as_mut_slice(),
            s1: s1.as_mut_slice(),
            beta: &mut beta,
            sigma: &mut sigma,
            y_lo: &mut y_lo,
            y_hi: &mut y_hi,
            since_carry: &mut since_carry,
            since_reset: &mut since_reset,
        };
        if !self.obs.restart_of(&mut st, x_lo, x_hi) {
            return Err(InputError::NonFinite {
                what: "x_hi − x_lo"
            });
        }
        write_lane(&mut self.x_hat, lane, x_hat.as_slice());
        write_lane(&mut self.r0, lane, r0.as_slice());
        write_lane(&mut self.rho, lane, rho.as_slice());
        write_lane(&mut self.x_lo, lane, lo.as_slice());
        write_lane(&mut self.x_hi, lane, hi.as_slice());
        self.beta.set_lane(lane, beta);
        self.sigma.set_lane(lane, sigma);
        self.y_lo.set_lane(lane, y_lo);
        self.y_hi.set_lane(lane, y_hi);
        self.since_carry[lane] = since_carry[0];
        self.since_reset[lane] = since_reset[0];
        Ok(())
    }

    fn step(&mut self, u: f64x4, y: f64x4) -> LanesConsistency {
        let mut st = TangState {
            x_hat: &mut self.x_hat,
            r0: &mut self.r0,
            rho: &mut self.rho,
            x_lo: &mut self.x_lo,
            x_hi: &mut self.x_hi,
            s1: &mut self.s1,
            beta: &mut self.beta,
            sigma: &mut self.sigma,
            y_lo: &mut self.y_lo,
            y_hi: &mut self.y_hi,
            since_carry: &mut self.since_carry,
            since_reset: &mut self.since_reset,
        };
        let (c, f) = (&self.consts, self.forcing.as_deref_mut());
        let (consistent, y_lo, y_hi) =
            by_dim!(self.obs.n, N => self.obs.advance::<f64x4, N>(c, &mut st, (u, y), f, self.clock));
        self.clock += 1;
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
