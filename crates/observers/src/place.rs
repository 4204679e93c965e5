//! Eigenvalue assignment for observers: find `L` with `eig(A − L H) = poles` (one or several
//! outputs).

use nalgebra::{Complex, DMatrix, DVector, Dim, Dyn, Matrix, RawStorage};

use crate::error::{PlacementError, RankError, Route};
use crate::rank::{default_rank_tolerance, observability_matrix};
use crate::util::{all_finite, cond2, eigenvalues, norm_inf, rank_from_singular_values, singular_values};

/// Default relative tolerance of the closed-loop eigenvalue check (for simple poles).
pub const DEFAULT_PLACEMENT_TOL: f64 = 1e-6;

/// Options of [`place_observer_with`]. Construct with [`PlacementOptions::default`] and the
/// `with_*` methods; new fields may be added.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct PlacementOptions {
    /// Force one route (`Some`), or (`None`, the default) try the applicable routes from the
    /// better-conditioned one and keep the first that passes the eigenvalue check.
    pub route: Option<Route>,
    /// Relative tolerance `tol` of the eigenvalue check (default [`DEFAULT_PLACEMENT_TOL`]).
    pub tol: f64,
}

impl Default for PlacementOptions {
    fn default() -> Self {
        PlacementOptions {
            route: None,
            tol: DEFAULT_PLACEMENT_TOL,
        }
    }
}

impl PlacementOptions {
    /// Force a route.
    #[must_use]
    pub fn with_route(mut self, route: Route) -> Self {
        self.route = Some(route);
        self
    }

    /// Set the verification tolerance.
    #[must_use]
    pub fn with_tol(mut self, tol: f64) -> Self {
        self.tol = tol;
        self
    }
}

/// A verified observer gain with its diagnostics.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// The gain `L` (n × q: one column per output; one column for one output).
    pub gain: DMatrix<f64>,
    /// The route that produced it.
    pub route: Route,
    /// 2-norm condition number of the matrix that route inverts (the observability matrix for
    /// Ackermann, the row-normalised `T` for Sylvester).
    pub cond: f64,
    /// Largest relative error between the requested poles and the computed eigenvalues of
    /// `A − L H` (matched one to one).
    pub max_rel_error: f64,
    /// The computed eigenvalues of `A − L H`, in the order of the requested poles they matched.
    pub eigenvalues: Vec<Complex<f64>>,
}

/// Poles split into real ones and conjugate pairs (one representative with positive imaginary
/// part each), after validation.
struct Poles {
    real: Vec<f64>,
    pairs: Vec<Complex<f64>>,
}

fn classify(poles: &[Complex<f64>]) -> Result<Poles, PlacementError> {
    for (index, p) in poles.iter().enumerate() {
        if !(p.re.is_finite() && p.im.is_finite()) {
            return Err(PlacementError::NonFinitePole { index });
        }
    }
    let mut used = vec![false; poles.len()];
    let mut real = Vec::new();
    let mut pairs = Vec::new();
    for i in 0..poles.len() {
        if used[i] {
            continue;
        }
        used[i] = true;
        let p = poles[i];
        if p.im == 0.0 {
            real.push(p.re);
            continue;
        }
        let tol = 1e-12 * p.norm();
        let partner = (0..poles.len()).find(|&j| !used[j] && (poles[j] - p.conj()).norm() <= tol);
        match partner {
            Some(j) => {
                used[j] = true;
                pairs.push(if p.im > 0.0 { p } else { p.conj() });
            }
            None => return Err(PlacementError::UnpairedComplexPole { index: i, pole: p }),
        }
    }
    Ok(Poles { real, pairs })
}

/// Coefficients `c[0..=n]` (lowest degree first, `c[n] = 1`) of `Π (s − λ_i)`, multiplied out in
/// real arithmetic (real factors and real quadratics for conjugate pairs).
fn char_poly(poles: &Poles) -> Vec<f64> {
    let mut c = vec![1.0];
    let mul = |c: &Vec<f64>, f: &[f64]| {
        // f lowest degree first
        let mut out = vec![0.0; c.len() + f.len() - 1];
        for (i, &ci) in c.iter().enumerate() {
            for (j, &fj) in f.iter().enumerate() {
                out[i + j] += ci * fj;
            }
        }
        out
    };
    for &r in &poles.real {
        c = mul(&c, &[-r, 1.0]);
    }
    for &p in &poles.pairs {
        c = mul(&c, &[p.norm_sqr(), -2.0 * p.re, 1.0]);
    }
    c
}

fn ackermann(a: &DMatrix<f64>, o: &DMatrix<f64>, poles: &Poles) -> Option<DVector<f64>> {
    let n = a.nrows();
    let c = char_poly(poles);
    // Horner: p(A) = (((A + c_{n−1}) A + c_{n−2}) A + …) + c_0.
    let mut p = DMatrix::<f64>::identity(n, n);
    for k in (0..n).rev() {
        p = &p * a;
        for i in 0..n {
            p[(i, i)] += c[k];
        }
    }
    let mut en = DVector::zeros(n);
    en[n - 1] = 1.0;
    let q = o.clone().lu().solve(&en)?;
    let l = p * q;
    all_finite(l.iter()).then_some(l)
}

/// Rows of the row-normalised Sylvester solution `T` and the matching `M` and block-diagonal `Λ`:
/// `T A − Λ T = M H`. Real poles give 1 × 1 blocks `λ`, pairs `a ± ib` give `[[a, −b], [b, a]]`.
pub(crate) struct SylvesterForm {
    pub t: DMatrix<f64>,
    /// n × q: one row per row of `T`.
    pub m: DMatrix<f64>,
}

/// Whether `A − λI` is numerically singular (relative smallest singular value below `64 n ε`).
fn near_eigenvalue(a: &DMatrix<f64>, lambda: Complex<f64>) -> Result<bool, PlacementError> {
    let n = a.nrows();
    // Real form of A − λI: [[A − aI, bI], [−bI, A − aI]] (its singular values are those of
    // A − λI, each twice); for real λ just A − λI.
    let m = if lambda.im == 0.0 {
        let mut m = a.clone();
        for i in 0..n {
            m[(i, i)] -= lambda.re;
        }
        m
    } else {
        let mut m = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = a[(i, j)];
                m[(n + i, n + j)] = a[(i, j)];
            }
            m[(i, i)] -= lambda.re;
            m[(n + i, n + i)] -= lambda.re;
            m[(i, n + i)] = lambda.im;
            m[(n + i, i)] = -lambda.im;
        }
        m
    };
    let s = singular_values(&m).ok_or(PlacementError::NoConvergence)?;
    Ok(rank_from_singular_values(&s, 64.0 * m.nrows() as f64 * f64::EPSILON) < m.nrows())
}

pub(crate) fn sylvester_form(
    a: &DMatrix<f64>,
    h: &DMatrix<f64>,
    reals: &[f64],
    pairs: &[Complex<f64>],
) -> Option<SylvesterForm> {
    let n = a.nrows();
    let q = h.nrows();
    let mut t = DMatrix::zeros(n, n);
    let mut m = DMatrix::zeros(n, q);
    // With one output every row is determined up to its scale (`m_i` is a number); with several,
    // `m_i` is chosen (see `FreeRows`) to keep `T` far from singular.
    let mut free = FreeRows::new(n);
    let mut row = 0;
    for &r in reals {
        let mut s = a.transpose();
        for i in 0..n {
            s[(i, i)] -= r;
        }
        let x = s.lu().solve(&h.transpose())?;
        let (x, mi) = if q == 1 {
            (x.column(0).into_owned(), DVector::from_element(1, 1.0))
        } else {
            free.choose(&x, None)?
        };
        let norm = x.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        let tr = x / norm;
        free.add(&tr);
        t.set_row(row, &tr.transpose());
        m.set_row(row, &(mi.transpose() / norm));
        row += 1;
    }
    for &p in pairs {
        let s = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
            Complex::new(a[(j, i)], 0.0) - if i == j { p } else { Complex::new(0.0, 0.0) }
        });
        let rhs = DMatrix::<Complex<f64>>::from_fn(n, q, |i, k| Complex::new(h[(k, i)], 0.0));
        let xc = s.lu().solve(&rhs)?;
        let (x, mi) = if q == 1 {
            (xc.column(0).into_owned(), DVector::from_element(1, 1.0))
        } else {
            let re = xc.map(|z| z.re);
            let im = xc.map(|z| z.im);
            let (_, mi) = free.choose(&re, Some(&im))?;
            (&xc * mi.map(|v| Complex::new(v, 0.0)), mi)
        };
        let norm = x.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        if !(norm.is_finite() && norm > 0.0) {
            return None;
        }
        let (re, im) = (x.map(|z| z.re / norm), x.map(|z| z.im / norm));
        free.add(&re);
        free.add(&im);
        for j in 0..n {
            t[(row, j)] = re[j];
            t[(row + 1, j)] = im[j];
        }
        m.set_row(row, &(mi.transpose() / norm));
        row += 2;
    }
    Some(SylvesterForm { t, m })
}

/// The greedy choice of the free rows `m_i` of `M` when there are several outputs: each row of
/// `T` is `(X m_i)ᵀ` for the solution `X = (Aᵀ − μ_i I)⁻¹ Hᵀ` (n × q), and `m_i` is chosen so that
/// the new row, normalised, is as far as possible from the span of the rows chosen before (the
/// largest singular value of the projection of `X`'s orthonormal range basis onto their
/// orthogonal complement). It keeps `cond(T)` small in the spirit of the orthogonality objective
/// of Kautsky, Nichols and Van Dooren (1985), one row at a time. `O(n² q)` per row.
struct FreeRows {
    basis: Vec<DVector<f64>>,
}

impl FreeRows {
    fn new(n: usize) -> Self {
        FreeRows {
            basis: Vec::with_capacity(n),
        }
    }

    /// The direction `m` (q) and `X m` for the real solution `re` (and, for a complex pole, the
    /// imaginary part `im`: then both parts are taken into account).
    fn choose(&self, re: &DMatrix<f64>, im: Option<&DMatrix<f64>>) -> Option<(DVector<f64>, DVector<f64>)> {
        let (n, q) = re.shape();
        let stacked = match im {
            None => re.clone(),
            Some(im) => {
                let mut s = DMatrix::zeros(2 * n, q);
                s.view_mut((0, 0), (n, q)).copy_from(re);
                s.view_mut((n, 0), (n, q)).copy_from(im);
                s
            }
        };
        let svd = stacked.clone().svd(true, true);
        let (u, vt) = (svd.u?, svd.v_t?);
        let sv = &svd.singular_values;
        let top = sv.iter().fold(0.0_f64, |m, s| m.max(*s));
        if !(top.is_finite() && top > 0.0) {
            return None;
        }
        let keep: Vec<usize> = (0..sv.len()).filter(|&k| sv[k] > 1e-10 * top).collect();
        // The kept range basis, projected onto the complement of the chosen rows (both halves).
        let mut pu = DMatrix::zeros(stacked.nrows(), keep.len());
        for (c, &k) in keep.iter().enumerate() {
            let mut col = u.column(k).into_owned();
            for half in 0..stacked.nrows() / n {
                let mut part = col.rows(half * n, n).into_owned();
                for b in &self.basis {
                    let d = b.dot(&part);
                    part.axpy(-d, b, 1.0);
                }
                col.rows_mut(half * n, n).copy_from(&part);
            }
            pu.set_column(c, &col);
        }
        let inner = pu.svd(false, true);
        let vt2 = inner.v_t?;
        let best = (0..inner.singular_values.len())
            .max_by(|&x, &y| inner.singular_values[x].total_cmp(&inner.singular_values[y]))?;
        let y = vt2.row(best).transpose();
        // m = V S⁻¹ y on the kept singular directions.
        let mut mdir = DVector::zeros(q);
        for (c, &k) in keep.iter().enumerate() {
            mdir.axpy(y[c] / sv[k], &vt.row(k).transpose(), 1.0);
        }
        let x = re * &mdir;
        all_finite(mdir.iter()).then_some((x, mdir))
    }

    /// Record a chosen (unit) row.
    fn add(&mut self, row: &DVector<f64>) {
        let mut v = row.clone();
        for b in &self.basis {
            let d = b.dot(&v);
            v.axpy(-d, b, 1.0);
        }
        let norm = v.norm();
        if norm > 1e-12 {
            self.basis.push(v / norm);
        }
    }
}

/// Match computed eigenvalues to requested poles (greedy on the globally closest pair) and return
/// (the matched eigenvalues in pole order, the largest relative error over the allowed
/// tolerance ratio, the largest relative error).
pub(crate) fn verify(
    a_cl: &DMatrix<f64>,
    poles: &[Complex<f64>],
    tol: f64,
) -> Result<(Vec<Complex<f64>>, f64, f64), PlacementError> {
    let eig = eigenvalues(a_cl).ok_or(PlacementError::NoConvergence)?;
    let n = poles.len();
    let rho = poles.iter().fold(0.0_f64, |m, p| m.max(p.norm()));
    let floor = (1e-3 * rho).max(f64::MIN_POSITIVE);
    let mut pairs: Vec<(f64, usize, usize)> = Vec::with_capacity(n * n);
    for (i, p) in poles.iter().enumerate() {
        for (j, e) in eig.iter().enumerate() {
            pairs.push(((p - e).norm(), i, j));
        }
    }
    pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut pole_done = vec![false; n];
    let mut eig_done = vec![false; n];
    let mut matched = vec![Complex::new(f64::NAN, f64::NAN); n];
    let mut worst_ratio = 0.0_f64;
    let mut worst = 0.0_f64;
    for (d, i, j) in pairs {
        if pole_done[i] || eig_done[j] {
            continue;
        }
        pole_done[i] = true;
        eig_done[j] = true;
        matched[i] = eig[j];
        let scale = poles[i].norm().max(floor);
        let rel = d / scale;
        // A pole of multiplicity k moves like ε^{1/k}: loosen its tolerance accordingly.
        let k = poles
            .iter()
            .filter(|q| (*q - poles[i]).norm() <= 1e-8 * scale)
            .count()
            .max(1);
        let allowed = tol.powf(1.0 / k as f64);
        worst = worst.max(rel);
        worst_ratio = worst_ratio.max(rel / allowed);
    }
    if !worst.is_finite() {
        worst = f64::INFINITY;
        worst_ratio = f64::INFINITY;
    }
    Ok((matched, worst_ratio, worst))
}

/// Place the eigenvalues of `A − L H` at `poles` for an output pair `(A, H)`, with the default
/// [`PlacementOptions`]; returns only the gain. See [`place_observer_with`].
///
/// # Arguments
/// * `a`: n × n matrix (continuous- or discrete-time: this is plain eigenvalue assignment).
/// * `h`: q × n output matrix (a row for one output).
/// * `poles`: n poles, real (`f64`) or complex (`nalgebra::Complex<f64>`); complex poles must come
///   in conjugate pairs.
///
/// # Returns
/// The gain `L` (n × q), or a [`PlacementError`].
///
/// # Guarantees
/// Every returned gain has passed the eigenvalue check of [`place_observer_with`].
///
/// # Complexity
/// `O(n³)`.
///
/// # Example
/// ```
/// use nalgebra::{dmatrix, RowDVector};
/// use dyndiag_observers::place_observer;
///
/// let a = dmatrix![0.0, 1.0; -2.0, -3.0];
/// let h = RowDVector::from_row_slice(&[1.0, 0.0]);
/// let l = place_observer(&a, &h, &[-5.0, -6.0]).unwrap();
/// // char. polynomial of A − L H: s² + (3 + l0) s + (2 + 3 l0 + l1) = s² + 11 s + 30.
/// assert!((l[0] - 8.0).abs() < 1e-12 && (l[1] - 4.0).abs() < 1e-12);
/// ```
///
/// # Reference
/// J. Ackermann, "Der Entwurf linearer Regelungssysteme im Zustandsraum",
/// Regelungstechnik 20 (1972) 297–300; S. P. Bhattacharyya and E. de Souza, "Pole assignment via
/// Sylvester's equation", Systems & Control Letters 1 (1982) 261–263.
pub fn place_observer<P: Copy + Into<Complex<f64>>, R: Dim, S: RawStorage<f64, R, Dyn>>(
    a: &DMatrix<f64>,
    h: &Matrix<f64, R, Dyn, S>,
    poles: &[P],
) -> Result<DMatrix<f64>, PlacementError> {
    place_observer_with(a, h, poles, &PlacementOptions::default()).map(|p| p.gain)
}

/// Place the eigenvalues of `A − L H` at `poles`, by Ackermann's formula (one output) or by the
/// Sylvester route (any number of outputs), and verify the result.
///
/// # What it computes
/// With one output, the unique `L ∈ ℝⁿ` with `eig(A − L H) = poles` (unique because `H` has one
/// row and `(A, H)` is observable); with q outputs, one of the many `L ∈ ℝ^{n×q}` that place them,
/// chosen for a well-conditioned eigenvector matrix. Two routes:
///
/// * **Ackermann** on the dual pair `(Aᵀ, Hᵀ)`: `L = p(A) O⁻¹ e_n`, with `p` the desired
///   characteristic polynomial (multiplied out in real arithmetic) and
///   `O = [H; H A; …; H A^{n−1}]`. Works for any poles, including repeated ones; its accuracy
///   degrades with `cond(O)`, which grows quickly with n and with the spread of `A`'s scale.
/// * **Sylvester**: for distinct poles that are not eigenvalues of `A`, solve
///   `T A − Λ T = M H` row by row, `t_i = m_i H (A − λ_i I)⁻¹`, with `m_i` chosen to give every row
///   unit 2-norm (row equilibration: the best cheap choice for `cond(T)`), then `L = T⁻¹ M`, so
///   `T (A − L H) T⁻¹ = Λ`. A conjugate pair `a ± ib` contributes the real and imaginary parts of
///   the complex row, with the real block `[[a, −b], [b, a]]` in `Λ` and `(m_i, 0)` in `M`.
///   With q > 1 outputs `m_i` is a row of q numbers, chosen greedily so that each new row of `T`
///   is as far as possible from the span of the rows before it (the largest singular value of
///   the projection of the range of `(Aᵀ − λ_i I)⁻¹ Hᵀ` onto their complement); the only route
///   for several outputs.
///
/// With `options.route = None` (the default) the applicable routes are tried in increasing order
/// of the condition number of the matrix they invert (`O`, resp. `T`), and the first gain that
/// passes the check is returned.
///
/// **Eigenvalue check** (always done): the eigenvalues of `A − L H` (real Schur form, bounded
/// iteration count) are matched one to one to the poles, greedily by distance; the relative error
/// of pole `λ_i` is `|λ̂ − λ_i| / max(|λ_i|, 10⁻³ max_j |λ_j|)`, and must not exceed `tol^{1/k}`,
/// where `k` is the multiplicity of `λ_i` in the list (a k-fold eigenvalue is perturbed like
/// `ε^{1/k}`).
///
/// # Arguments
/// * `a`: n × n matrix (continuous or discrete time).
/// * `h`: q × n output matrix (a row for one output).
/// * `poles`: n poles, real or complex in conjugate pairs.
/// * `options`: route and tolerance.
///
/// # Returns
/// A [`Placement`] (gain, route, condition number, eigenvalue error, eigenvalues), or a
/// [`PlacementError`]: bad shapes or values, unpaired complex poles, `(A, H)` not observable
/// (numerical rank of `O` with tolerance `n ε`), a forced route that does not apply
/// (`RepeatedPole`, `PoleIsEigenvalue`, `Singular`), or `Inaccurate` when no route passes the
/// eigenvalue check.
///
/// # Guarantees
/// A returned gain places every eigenvalue within the stated relative tolerance; nothing unverified
/// is ever returned.
///
/// # Complexity
/// `O(n³)` per route (a few SVDs and LUs of n × n or 2n × 2n matrices, one Schur form), plus
/// `O(n³ q)` for the choice of the rows with q > 1 outputs.
///
/// # Example
/// ```
/// use nalgebra::{dmatrix, Complex, RowDVector};
/// use dyndiag_observers::{place_observer_with, PlacementOptions, Route};
///
/// let a = dmatrix![0.0, 1.0, 0.0, 0.0; -4.0, -2.0, 0.0, 1.6; 0.0, 0.0, 0.0, 1.0; 0.0, 0.0, -4000.0, -200.0];
/// let h = RowDVector::from_row_slice(&[1.0, 0.0, 0.0, 0.0]);
/// let poles = [Complex::new(-10.0, 5.0), Complex::new(-10.0, -5.0), Complex::new(-30.0, 0.0), Complex::new(-250.0, 0.0)];
/// let p = place_observer_with(&a, &h, &poles, &PlacementOptions::default()).unwrap();
/// assert!(p.max_rel_error < 1e-6);
/// // The Sylvester route is forced here and also succeeds.
/// let s = place_observer_with(&a, &h, &poles, &PlacementOptions::default().with_route(Route::Sylvester)).unwrap();
/// assert!((&s.gain - &p.gain).norm() <= 1e-6 * p.gain.norm());
/// ```
///
/// # Reference
/// Ackermann (1972); Bhattacharyya and de Souza (1982), as in [`place_observer`].
pub fn place_observer_with<P: Copy + Into<Complex<f64>>, R: Dim, S: RawStorage<f64, R, Dyn>>(
    a: &DMatrix<f64>,
    h: &Matrix<f64, R, Dyn, S>,
    poles: &[P],
    options: &PlacementOptions,
) -> Result<Placement, PlacementError> {
    let n = a.nrows();
    if n == 0 {
        return Err(PlacementError::Empty);
    }
    if a.ncols() != n {
        return Err(PlacementError::Shape {
            what: "A",
            expected: (n, n),
            found: a.shape(),
        });
    }
    let q = h.nrows();
    if h.ncols() != n || q == 0 {
        return Err(PlacementError::Shape {
            what: "H",
            expected: (q.max(1), n),
            found: h.shape(),
        });
    }
    let h = DMatrix::from_fn(q, n, |i, j| h[(i, j)]);
    let h = &h;
    if !all_finite(a.iter()) {
        return Err(PlacementError::NonFinite { what: "A" });
    }
    if !all_finite(h.iter()) {
        return Err(PlacementError::NonFinite { what: "H" });
    }
    if !(options.tol.is_finite() && options.tol > 0.0) {
        return Err(PlacementError::BadTolerance(options.tol));
    }
    let poles: Vec<Complex<f64>> = poles.iter().map(|&p| p.into()).collect();
    if poles.len() != n {
        return Err(PlacementError::PoleCount {
            expected: n,
            found: poles.len(),
        });
    }
    let classified = classify(&poles)?;

    let o = observability_matrix(a, h).map_err(|e| match e {
        RankError::NonFinite { what } => PlacementError::NonFinite { what },
        _ => PlacementError::NoConvergence,
    })?;
    let so = singular_values(&o).ok_or(PlacementError::NoConvergence)?;
    let rank = rank_from_singular_values(&so, default_rank_tolerance(n));
    if rank < n {
        return Err(PlacementError::NotObservable { rank, n });
    }
    let cond_o = so[0] / so[n - 1];

    // Sylvester applicability.
    let sylvester = || -> Result<(DMatrix<f64>, f64), PlacementError> {
        let scale = poles
            .iter()
            .fold(norm_inf(a), |m, p| m.max(p.norm()))
            .max(f64::MIN_POSITIVE);
        for i in 0..n {
            for j in i + 1..n {
                if (poles[i] - poles[j]).norm() <= 1e-10 * scale {
                    return Err(PlacementError::RepeatedPole {
                        route: Route::Sylvester,
                        first: i,
                        second: j,
                    });
                }
            }
        }
        for (index, &p) in poles.iter().enumerate() {
            if near_eigenvalue(a, p)? {
                return Err(PlacementError::PoleIsEigenvalue { index, pole: p });
            }
        }
        let form =
            sylvester_form(a, h, &classified.real, &classified.pairs).ok_or(PlacementError::Singular {
                route: Route::Sylvester,
                cond: f64::INFINITY,
            })?;
        let cond = cond2(&form.t).ok_or(PlacementError::NoConvergence)?;
        if !(cond.is_finite() && cond < 1.0 / (n as f64 * f64::EPSILON)) {
            return Err(PlacementError::Singular {
                route: Route::Sylvester,
                cond,
            });
        }
        let l = form
            .t
            .lu()
            .solve(&form.m)
            .filter(|l| all_finite(l.iter()))
            .ok_or(PlacementError::Singular {
                route: Route::Sylvester,
                cond,
            })?;
        Ok((l, cond))
    };
    let ackermann_gain = || -> Result<(DMatrix<f64>, f64), PlacementError> {
        if q > 1 {
            return Err(PlacementError::SeveralOutputs {
                route: Route::Ackermann,
                outputs: q,
            });
        }
        ackermann(a, &o, &classified)
            .map(|l| (DMatrix::from_column_slice(n, 1, l.as_slice()), cond_o))
            .ok_or(PlacementError::Singular {
                route: Route::Ackermann,
                cond: cond_o,
            })
    };

    let mut candidates: Vec<(Route, DMatrix<f64>, f64)> = Vec::new();
    match options.route {
        Some(Route::Ackermann) => {
            let (l, c) = ackermann_gain()?;
            candidates.push((Route::Ackermann, l, c));
        }
        Some(Route::Sylvester) => {
            let (l, c) = sylvester()?;
            candidates.push((Route::Sylvester, l, c));
        }
        None => {
            let mut first_err = None;
            match sylvester() {
                Ok((l, c)) => candidates.push((Route::Sylvester, l, c)),
                Err(e) => first_err = Some(e),
            }
            match ackermann_gain() {
                Ok((l, c)) => candidates.push((Route::Ackermann, l, c)),
                Err(e) => first_err = first_err.or(Some(e)),
            }
            if candidates.is_empty() {
                return Err(first_err.unwrap_or(PlacementError::NoConvergence));
            }
            candidates.sort_by(|x, y| x.2.total_cmp(&y.2));
        }
    }

    // The first failure of a route that produced a gain, or the smallest eigenvalue error.
    let mut failure: Option<(f64, PlacementError)> = None;
    for (route, l, cond) in candidates {
        let a_cl = a - &l * h;
        let (eigenvalues, ratio, worst) = if all_finite(a_cl.iter()) {
            verify(&a_cl, &poles, options.tol)?
        } else {
            (Vec::new(), f64::INFINITY, f64::INFINITY)
        };
        if ratio <= 1.0 {
            return Ok(Placement {
                gain: l,
                route,
                cond,
                max_rel_error: worst,
                eigenvalues,
            });
        }
        if failure.as_ref().is_none_or(|(w, _)| worst < *w) {
            failure = Some((
                worst,
                PlacementError::Inaccurate {
                    route,
                    max_rel_error: worst,
                    tol: options.tol,
                },
            ));
        }
    }
    Err(failure.map_or(PlacementError::NoConvergence, |(_, e)| e))
}
