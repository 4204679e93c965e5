//! Exact zero-order-hold discretisation with a guaranteed bound on the one-step disturbance.

use nalgebra::{DMatrix, DVector, Dim, Dyn, Matrix, RawStorage};

use crate::error::DiscretiseError;
use crate::util::{all_finite, norm_1};

/// Largest accepted `h · ‖|[F G E]|‖₁`: `e^{700} ≈ 10³⁰⁴` is still a finite `f64`, so no exponential
/// computed here can overflow.
pub const MAX_SCALED_NORM: f64 = 700.0;

/// A sampled plant: the exact zero-order-hold model of `ẋ = F x + G u + E d(t)` with period `step`,
///
/// ```text
/// x_{k+1} = A x_k + B u_k + w_k,        w_k = ∫₀ʰ e^{F(h−s)} E d(t_k + s) ds,
/// ```
///
/// where `u` is held constant over each period, and the data needed to bound `w_k` from bounds on
/// `d` (see [`Discrete::disturbance_box`]). Produced by [`discretise`].
#[derive(Debug, Clone, PartialEq)]
pub struct Discrete {
    /// `A = e^{F h}` (n × n).
    pub a: DMatrix<f64>,
    /// `B = ∫₀ʰ e^{F s} ds · G` (n × r for r inputs; one column for one input).
    pub b: DMatrix<f64>,
    /// `∫₀ʰ e^{F s} ds · E` (n × p): maps a constant disturbance to its one-step effect.
    pub e_int: DMatrix<f64>,
    /// An elementwise upper bound of `∫₀ʰ |e^{F s} E| ds` (n × p), guaranteed (see [`discretise`]).
    pub e_abs: DMatrix<f64>,
    /// The sampling period `h`.
    pub step: f64,
}

/// The elementwise majorant `M ≥ 0`-off-diagonal used to bound `|e^{F s}| ≤ e^{M s}` in [`discretise`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Majorant {
    /// `M = |F|`: the bound `∫₀ʰ e^{|F| s} ds · |E|`.
    Absolute,
    /// `M = diag(F) + |F − diag(F)|` (the smallest Metzler majorant); never larger than
    /// [`Majorant::Absolute`] and much tighter for stiff, strongly damped `F`.
    Metzler,
}

/// Options of [`discretise_with`]. Construct with [`DiscretiseOptions::default`] and the `with_*`
/// methods; new fields may be added.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct DiscretiseOptions {
    /// Which majorant of `|e^{F s}|` bounds the disturbance integral (default [`Majorant::Metzler`]).
    pub majorant: Majorant,
    /// Number `N ≥ 1` of equal subintervals of `[0, h]` over which the bound is assembled
    /// (default 16). `N = 1` with [`Majorant::Absolute`] is the plain bound
    /// `∫₀ʰ e^{|F| s} ds · |E|`; larger `N` converges to `∫₀ʰ |e^{F s}| ds · |E|`.
    pub subintervals: usize,
}

impl Default for DiscretiseOptions {
    fn default() -> Self {
        DiscretiseOptions {
            majorant: Majorant::Metzler,
            subintervals: 16,
        }
    }
}

impl DiscretiseOptions {
    /// Set the majorant.
    #[must_use]
    pub fn with_majorant(mut self, majorant: Majorant) -> Self {
        self.majorant = majorant;
        self
    }

    /// Set the number of subintervals.
    #[must_use]
    pub fn with_subintervals(mut self, subintervals: usize) -> Self {
        self.subintervals = subintervals;
        self
    }
}

/// Exact zero-order-hold discretisation of `ẋ = F x + G u + E d(t)` with period `h`, and a
/// guaranteed elementwise bound of the disturbance's one-step effect, with the default
/// [`DiscretiseOptions`] (Metzler majorant, 16 subintervals).
///
/// See [`discretise_with`] for the mathematics, the guarantee and its proof.
///
/// # Arguments
/// * `f`: the dynamics matrix `F`, n × n.
/// * `g`: the input matrix `G`, n × r (r ≥ 1 inputs; a vector of length n for one input).
/// * `e`: the disturbance matrix `E`, n × p (p ≥ 0 disturbance channels).
/// * `h`: the sampling period, finite and positive.
///
/// # Returns
/// The [`Discrete`] model `(A, B, e_int, e_abs, h)`, or a [`DiscretiseError`] for an empty or
/// ill-shaped argument, a non-finite entry, a bad step, or a step so large that the exponential
/// could overflow.
///
/// # Complexity
/// `O((n + r + p)³)` for the matrix exponentials plus `O(N n² p)` for the bound.
///
/// # Example
/// ```
/// use nalgebra::{dmatrix, dvector};
/// use dyndiag_observers::discretise;
///
/// // A double integrator sampled at h = 0.1.
/// let f = dmatrix![0.0, 1.0; 0.0, 0.0];
/// let g = dvector![0.0, 1.0];
/// let e = dmatrix![0.0; 1.0];
/// let d = discretise(&f, &g, &e, 0.1).unwrap();
/// assert!((d.a[(0, 1)] - 0.1).abs() < 1e-15);
/// assert!((d.b[0] - 0.005).abs() < 1e-15 && (d.b[1] - 0.1).abs() < 1e-15);
/// // Here e^{F s} E ≥ 0, so the bound is (almost) exact.
/// assert!((d.e_abs[(0, 0)] - 0.005).abs() < 1e-12);
/// ```
///
/// # Reference
/// C. Van Loan, "Computing integrals involving the matrix exponential", IEEE TAC 23 (1978)
/// 395–404 (the augmented-matrix construction); N. Higham, "The scaling and squaring method for
/// the matrix exponential revisited", SIAM J. Matrix Anal. Appl. 26 (2005) 1179–1193 (the
/// algorithm behind nalgebra's `exp`).
pub fn discretise<C: Dim, S: RawStorage<f64, Dyn, C>>(
    f: &DMatrix<f64>,
    g: &Matrix<f64, Dyn, C, S>,
    e: &DMatrix<f64>,
    h: f64,
) -> Result<Discrete, DiscretiseError> {
    discretise_with(f, g, e, h, &DiscretiseOptions::default())
}

/// Exact zero-order-hold discretisation with a guaranteed one-step disturbance bound, with
/// explicit [`DiscretiseOptions`].
///
/// # What it computes
/// With `u` constant on `[t_k, t_k + h)`, the solution of `ẋ = F x + G u + E d(t)` satisfies
/// exactly `x_{k+1} = A x_k + B u_k + w_k` with
///
/// ```text
/// A = e^{F h},   B = ∫₀ʰ e^{F s} ds G,   w_k = ∫₀ʰ e^{F(h−s)} E d(t_k + s) ds.
/// ```
///
/// `A`, `B` and `e_int = ∫₀ʰ e^{F s} ds E` are the blocks of one exponential of the augmented
/// matrix: `exp([[F, G, E], [0, 0, 0]] · h) = [[A, B, e_int], [0, I, 0], [0, 0, I]]`.
///
/// `e_abs` is an elementwise upper bound of `∫₀ʰ |e^{F s} E| ds`. With `τ = h / N`, a majorant
/// `M` of `F` (see below) and `Φ = ∫₀^τ e^{M σ} dσ · |E|` (the top-right block of
/// `exp([[M, |E|], [0, 0]] · τ)`):
///
/// ```text
/// e_abs = Σ_{k=0}^{N−1} |e^{F kτ}| · Φ      (then inflated by a few units of rounding).
/// ```
///
/// # Guarantee (and proof)
/// Let the disturbance be bounded, `lo_j ≤ d_j(t) ≤ hi_j`, with midpoint `mid = (lo + hi)/2` and
/// radius `rad = (hi − lo)/2`. Then `w_k` lies in the box
/// `[e_int·mid − e_abs·rad, e_int·mid + e_abs·rad]` (computed by
/// [`Discrete::disturbance_box`]).
///
/// *Proof.* Write `d(t_k + s) = mid + δ(s)` with `|δ(s)| ≤ rad` elementwise. Substituting
/// `σ = h − s`, `w_k = ∫₀ʰ e^{Fσ} dσ E mid + ∫₀ʰ e^{Fσ} E δ(h − σ) dσ = e_int·mid + r`, and
/// elementwise `|r| ≤ ∫₀ʰ |e^{Fσ} E| |δ| dσ ≤ ∫₀ʰ |e^{Fσ} E| dσ · rad`. It remains to show
/// `∫₀ʰ |e^{Fσ} E| dσ ≤ e_abs`:
///
/// 1. `|e^{F σ}| ≤ e^{|F| σ}` for `σ ≥ 0`: by the triangle inequality on the series,
///    `|Σ (Fσ)^k / k!| ≤ Σ |F|^k σ^k / k!`, since `|F^k| ≤ |F|^k` elementwise.
/// 2. `|e^{F σ}| ≤ e^{M σ}` for the Metzler majorant `M = diag(F) + |F − diag(F)|`: pick
///    `c ≥ max_i(−F_ii)`, so that `F + cI` has a non-negative diagonal and `|F + cI| = M + cI`;
///    by 1., `|e^{Fσ}| = e^{−cσ} |e^{(F + cI)σ}| ≤ e^{−cσ} e^{(M + cI)σ} = e^{Mσ}`. As
///    `M ≤ |F|` and both are Metzler, `e^{Mσ} ≤ e^{|F|σ}`: this bound is never worse.
/// 3. Splitting `[0, h]` into `N` pieces and using `e^{F(kτ + σ)} = e^{Fkτ} e^{Fσ}`:
///    `∫₀ʰ |e^{Fσ} E| dσ ≤ Σ_k |e^{Fkτ}| ∫₀^τ |e^{Fσ}| dσ |E| ≤ Σ_k |e^{Fkτ}| ∫₀^τ e^{Mσ} dσ |E|`
///    (products of non-negative matrices are monotone). ∎
///
/// The bound is exact in real arithmetic; the floating-point result is inflated by
/// `γ = 64 (n + p + N) ε` relatively and `γ · max(e_abs)` absolutely to cover rounding in the
/// exponentials and sums, and never below `|e_int|`.
///
/// # Arguments
/// * `f`, `g`, `e`, `h`: as in [`discretise`].
/// * `options`: the majorant and the number of subintervals `N ≥ 1`.
///
/// # Returns
/// The [`Discrete`] model, or a [`DiscretiseError`].
///
/// # Complexity
/// `O((n + r + p)³)` for the exponentials plus `O(N (n³ + n² p))` for the bound.
///
/// # Example
/// ```
/// use nalgebra::{dmatrix, dvector};
/// use dyndiag_observers::{discretise_with, DiscretiseOptions, Majorant};
///
/// let f = dmatrix![-50.0, 40.0; 0.0, -1.0];
/// let g = dvector![0.0, 1.0];
/// let e = dmatrix![1.0; 0.0];
/// let plain = DiscretiseOptions::default().with_majorant(Majorant::Absolute).with_subintervals(1);
/// let loose = discretise_with(&f, &g, &e, 0.1, &plain).unwrap();
/// let tight = discretise_with(&f, &g, &e, 0.1, &DiscretiseOptions::default()).unwrap();
/// // The true value is ∫₀^0.1 e^{−50 s} ds ≈ 0.0199; |F| grows like e^{50 s} instead.
/// assert!(tight.e_abs[(0, 0)] < 0.0200);
/// assert!(loose.e_abs[(0, 0)] > 100.0 * tight.e_abs[(0, 0)]);
/// ```
///
/// # Reference
/// As [`discretise`]; the interval use of the bound follows F. Mazenc and O. Bernard, "Interval
/// observers for linear time-invariant systems with disturbances", Automatica 47 (2011) 140–147.
pub fn discretise_with<C: Dim, S: RawStorage<f64, Dyn, C>>(
    f: &DMatrix<f64>,
    g: &Matrix<f64, Dyn, C, S>,
    e: &DMatrix<f64>,
    h: f64,
    options: &DiscretiseOptions,
) -> Result<Discrete, DiscretiseError> {
    let n = f.nrows();
    if n == 0 {
        return Err(DiscretiseError::Empty);
    }
    if f.ncols() != n {
        return Err(DiscretiseError::Shape {
            what: "F",
            expected: (n, n),
            found: f.shape(),
        });
    }
    let r = g.ncols();
    if g.nrows() != n || r == 0 {
        return Err(DiscretiseError::Shape {
            what: "G",
            expected: (n, r.max(1)),
            found: g.shape(),
        });
    }
    let p = e.ncols();
    if e.nrows() != n {
        return Err(DiscretiseError::Shape {
            what: "E",
            expected: (n, p),
            found: e.shape(),
        });
    }
    for (what, ok) in [
        ("F", all_finite(f.iter())),
        ("G", all_finite(g.iter())),
        ("E", all_finite(e.iter())),
    ] {
        if !ok {
            return Err(DiscretiseError::NonFinite { what });
        }
    }
    if !(h.is_finite() && h > 0.0) {
        return Err(DiscretiseError::BadStep(h));
    }
    let nsub = options.subintervals;
    if nsub == 0 {
        return Err(DiscretiseError::NoSubintervals);
    }

    // Augmented matrix [[F, G, E], [0, 0, 0]].
    let m = n + r + p;
    let mut aug = DMatrix::<f64>::zeros(m, m);
    aug.view_mut((0, 0), (n, n)).copy_from(f);
    for i in 0..n {
        for j in 0..r {
            aug[(i, n + j)] = g[(i, j)];
        }
    }
    aug.view_mut((0, n + r), (n, p)).copy_from(e);
    let norm = h * norm_1(&aug.abs());
    if !norm.is_finite() || norm > MAX_SCALED_NORM {
        return Err(DiscretiseError::StepTooLarge {
            norm,
            limit: MAX_SCALED_NORM,
        });
    }
    let big = (aug * h).exp();
    if !all_finite(big.iter()) {
        return Err(DiscretiseError::Overflow);
    }
    let a = big.view((0, 0), (n, n)).into_owned();
    let b = big.view((0, n), (n, r)).into_owned();
    let e_int = big.view((0, n + r), (n, p)).into_owned();

    // Majorant of |e^{Fs}|.
    let mut maj = f.abs();
    if options.majorant == Majorant::Metzler {
        for i in 0..n {
            maj[(i, i)] = f[(i, i)];
        }
    }
    let tau = h / nsub as f64;
    // Φ = ∫₀^τ e^{Mσ} dσ |E| from exp([[M, |E|], [0, 0]] τ).
    let q = n + p;
    let mut aug2 = DMatrix::<f64>::zeros(q, q);
    aug2.view_mut((0, 0), (n, n)).copy_from(&maj);
    aug2.view_mut((0, n), (n, p)).copy_from(&e.abs());
    let phi = (aug2 * tau).exp().view((0, n), (n, p)).into_owned();

    let mut e_abs = phi.clone();
    if nsub > 1 {
        let step_exp = (f * tau).exp();
        let mut power = step_exp.clone(); // e^{F kτ}, k = 1
        for k in 1..nsub {
            e_abs += power.abs() * &phi;
            if k + 1 < nsub {
                power = &power * &step_exp;
            }
        }
    }
    let gamma = 64.0 * (n + p + nsub) as f64 * f64::EPSILON;
    let top = e_abs.iter().fold(0.0_f64, |acc, v| acc.max(*v));
    for (ea, ei) in e_abs.iter_mut().zip(e_int.iter()) {
        *ea = (*ea * (1.0 + gamma) + gamma * top).max(ei.abs());
    }
    if !all_finite(e_abs.iter()) {
        return Err(DiscretiseError::Overflow);
    }
    Ok(Discrete {
        a,
        b,
        e_int,
        e_abs,
        step: h,
    })
}

impl Discrete {
    /// A model that is discrete-time already, `x_{k+1} = A x_k + B u_k + E d_k` with the
    /// disturbance taken at the sample instant: `e_int = E` (a constant disturbance's one-step
    /// effect) and `e_abs = |E|` (exact). The shapes are the caller's to get right (the plant reader
    /// checks them). O(n p).
    pub fn from_discrete<C: Dim, S: RawStorage<f64, Dyn, C>>(
        a: &DMatrix<f64>,
        b: &Matrix<f64, Dyn, C, S>,
        e: &DMatrix<f64>,
        h: f64,
    ) -> Discrete {
        Discrete {
            a: a.clone(),
            b: DMatrix::from_fn(b.nrows(), b.ncols(), |i, j| b[(i, j)]),
            e_int: e.clone(),
            e_abs: e.abs(),
            step: h,
        }
    }

    /// State dimension `n`.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs `r` (the columns of `B`).
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }

    /// Number of disturbance channels `p`.
    pub fn channels(&self) -> usize {
        self.e_int.ncols()
    }

    /// The box `[w_lo, w_hi]` that contains the one-step disturbance
    /// `w_k = ∫₀ʰ e^{F(h−s)} E d(t_k + s) ds` whenever `d_lo ≤ d(t) ≤ d_hi` on the step.
    ///
    /// # Arguments
    /// * `d_lo`, `d_hi`: elementwise bounds of the `p` disturbance channels, `d_lo ≤ d_hi`.
    ///
    /// # Returns
    /// `(w_lo, w_hi) = (e_int·mid − e_abs·rad, e_int·mid + e_abs·rad)` with
    /// `mid = (d_lo + d_hi)/2`, `rad = (d_hi − d_lo)/2`, widened by a few units of rounding.
    ///
    /// # Guarantee
    /// Proved in [`discretise_with`].
    ///
    /// # Complexity
    /// `O(n p)`.
    ///
    /// # Example
    /// ```
    /// use nalgebra::{dmatrix, dvector};
    /// use dyndiag_observers::discretise;
    ///
    /// let d = discretise(&dmatrix![-1.0], &dvector![1.0], &dmatrix![1.0], 0.5).unwrap();
    /// let (lo, hi) = d.disturbance_box(&dvector![-2.0], &dvector![2.0]).unwrap();
    /// let exact = 2.0 * (1.0 - (-0.5f64).exp());
    /// assert!(hi[0] >= exact && hi[0] - exact < 1e-12 && lo[0] == -hi[0]);
    /// ```
    ///
    /// # Reference
    /// Mazenc and Bernard (2011), as in [`discretise_with`].
    pub fn disturbance_box(
        &self,
        d_lo: &DVector<f64>,
        d_hi: &DVector<f64>,
    ) -> Result<(DVector<f64>, DVector<f64>), DiscretiseError> {
        let p = self.channels();
        for (what, v) in [("d_lo", d_lo), ("d_hi", d_hi)] {
            if v.nrows() != p {
                return Err(DiscretiseError::Shape {
                    what,
                    expected: (p, 1),
                    found: v.shape(),
                });
            }
            if !all_finite(v.iter()) {
                return Err(DiscretiseError::NonFinite { what });
            }
        }
        let mut mid = DVector::zeros(p);
        let mut rad = DVector::zeros(p);
        for j in 0..p {
            let (lo, hi) = (d_lo[j], d_hi[j]);
            if lo > hi {
                return Err(DiscretiseError::EmptyBound { index: j, lo, hi });
            }
            let m = 0.5 * lo + 0.5 * hi;
            mid[j] = m;
            rad[j] = (hi - m).max(m - lo) * (1.0 + 2.0 * f64::EPSILON);
        }
        let centre = &self.e_int * &mid;
        let spread = &self.e_abs * &rad;
        let gamma = 4.0 * (p + 2) as f64 * f64::EPSILON;
        let slack = self.e_int.abs() * mid.abs() * gamma;
        let w_lo = &centre - &spread - &slack;
        let w_hi = &centre + &spread + &slack;
        Ok((w_lo, w_hi))
    }
}
