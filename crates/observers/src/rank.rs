//! Kalman rank tests of observability and controllability.
//!
//! The rank is numerical: the number of singular values of the Kalman matrix above
//! `rtol · σ_max`. The default `rtol = n · ε` (with `n` the state dimension and `ε` the machine
//! epsilon) is NumPy's `matrix_rank` default for an n × n matrix, so results agree with
//! `numpy.linalg.matrix_rank(control.obsv(A, C))`. The Kalman matrix is badly scaled for stiff or
//! high-order systems (its rows grow like `‖F‖^k`); the test is meant for the small SISO plants of
//! this crate (n up to about 10), not for large systems, where a staircase (PBH-type) test is
//! preferable.

use nalgebra::{DMatrix, DVector, Dim, Dyn, Matrix, RawStorage};

use crate::error::RankError;
use crate::util::{all_finite, rank_from_singular_values, singular_values};

/// The default relative rank tolerance `n · ε` for state dimension `n`.
pub fn default_rank_tolerance(n: usize) -> f64 {
    n.max(1) as f64 * f64::EPSILON
}

fn check_square(f: &DMatrix<f64>) -> Result<usize, RankError> {
    let n = f.nrows();
    if n == 0 {
        return Err(RankError::Empty);
    }
    if f.ncols() != n {
        return Err(RankError::Shape {
            what: "F",
            expected: (n, n),
            found: f.shape(),
        });
    }
    if !all_finite(f.iter()) {
        return Err(RankError::NonFinite { what: "F" });
    }
    Ok(n)
}

/// The observability (Kalman) matrix `O = [H; H F; …; H F^{n−1}]` of an output pair.
///
/// # Arguments
/// * `f`: n × n dynamics matrix (continuous or discrete time).
/// * `h`: q × n output matrix (a row for one output).
///
/// # Returns
/// The q n × n matrix `O` (blocks of q rows), or a [`RankError`] for an empty, ill-shaped or non-finite argument, or
/// if the powers overflow.
///
/// # Complexity
/// `O(q n³)`.
///
/// # Example
/// ```
/// use nalgebra::{dmatrix, RowDVector};
/// use dyndiag_observers::observability_matrix;
///
/// let o = observability_matrix(&dmatrix![0.0, 1.0; -2.0, -3.0], &RowDVector::from_row_slice(&[1.0, 0.0]))
///     .unwrap();
/// assert_eq!(o, dmatrix![1.0, 0.0; 0.0, 1.0]);
/// ```
///
/// # Reference
/// R. E. Kalman, "Mathematical description of linear dynamical systems", SIAM J. Control 1
/// (1963) 152–192.
pub fn observability_matrix<R: Dim, S: RawStorage<f64, R, Dyn>>(
    f: &DMatrix<f64>,
    h: &Matrix<f64, R, Dyn, S>,
) -> Result<DMatrix<f64>, RankError> {
    let n = check_square(f)?;
    let q = h.nrows();
    if h.ncols() != n || q == 0 {
        return Err(RankError::Shape {
            what: "H",
            expected: (q.max(1), n),
            found: h.shape(),
        });
    }
    if !all_finite(h.iter()) {
        return Err(RankError::NonFinite { what: "H" });
    }
    let mut o = DMatrix::zeros(q * n, n);
    let mut block = DMatrix::from_fn(q, n, |i, j| h[(i, j)]);
    for i in 0..n {
        o.view_mut((i * q, 0), (q, n)).copy_from(&block);
        if i + 1 < n {
            block = &block * f;
        }
    }
    if !all_finite(o.iter()) {
        return Err(RankError::NonFinite {
            what: "observability matrix",
        });
    }
    Ok(o)
}

/// The controllability (Kalman) matrix `C = [G, F G, …, F^{n−1} G]` of a single-input pair.
///
/// # Arguments
/// * `f`: n × n dynamics matrix.
/// * `g`: input vector of length n.
///
/// # Returns
/// The n × n matrix `C`, or a [`RankError`].
///
/// # Complexity
/// `O(n³)`.
///
/// # Example
/// ```
/// use nalgebra::{dmatrix, dvector};
/// use dyndiag_observers::controllability_matrix;
///
/// let c = controllability_matrix(&dmatrix![0.0, 1.0; -2.0, -3.0], &dvector![0.0, 1.0]).unwrap();
/// assert_eq!(c, dmatrix![0.0, 1.0; 1.0, -3.0]);
/// ```
///
/// # Reference
/// Kalman (1963), as in [`observability_matrix`].
pub fn controllability_matrix(f: &DMatrix<f64>, g: &DVector<f64>) -> Result<DMatrix<f64>, RankError> {
    let n = check_square(f)?;
    if g.nrows() != n {
        return Err(RankError::Shape {
            what: "G",
            expected: (n, 1),
            found: g.shape(),
        });
    }
    if !all_finite(g.iter()) {
        return Err(RankError::NonFinite { what: "G" });
    }
    let mut c = DMatrix::zeros(n, n);
    let mut col = g.clone();
    for j in 0..n {
        c.set_column(j, &col);
        if j + 1 < n {
            col = f * &col;
        }
    }
    if !all_finite(c.iter()) {
        return Err(RankError::NonFinite {
            what: "controllability matrix",
        });
    }
    Ok(c)
}

fn rank_of(m: &DMatrix<f64>, rtol: f64) -> Result<usize, RankError> {
    if !(rtol.is_finite() && rtol >= 0.0) {
        return Err(RankError::BadTolerance(rtol));
    }
    let s = singular_values(m).ok_or(RankError::NoConvergence)?;
    Ok(rank_from_singular_values(&s, rtol))
}

/// Numerical rank of the observability matrix: the number of its singular values above
/// `rtol · σ_max`.
///
/// # Arguments
/// * `f`, `h`: as in [`observability_matrix`].
/// * `rtol`: relative tolerance, finite and non-negative (see [`default_rank_tolerance`]).
///
/// # Returns
/// The rank in `0..=n`, or a [`RankError`].
///
/// # Complexity
/// `O(n³)` (Kalman matrix and SVD).
///
/// # Example
/// ```
/// use nalgebra::{dmatrix, RowDVector};
/// use dyndiag_observers::observability_rank;
///
/// // Two decoupled identical modes seen through their sum: only one is observable.
/// let f = dmatrix![-1.0, 0.0; 0.0, -1.0];
/// let h = RowDVector::from_row_slice(&[1.0, 1.0]);
/// assert_eq!(observability_rank(&f, &h, 1e-12).unwrap(), 1);
/// ```
///
/// # Reference
/// G. Golub and C. Van Loan, *Matrix Computations*, 4th ed., §5.4.1 (numerical rank by SVD).
pub fn observability_rank<R: Dim, S: RawStorage<f64, R, Dyn>>(
    f: &DMatrix<f64>,
    h: &Matrix<f64, R, Dyn, S>,
    rtol: f64,
) -> Result<usize, RankError> {
    rank_of(&observability_matrix(f, h)?, rtol)
}

/// Numerical rank of the controllability matrix (see [`observability_rank`]).
///
/// # Arguments
/// * `f`, `g`: as in [`controllability_matrix`].
/// * `rtol`: relative tolerance, finite and non-negative.
///
/// # Returns
/// The rank in `0..=n`, or a [`RankError`].
///
/// # Complexity
/// `O(n³)`.
///
/// # Example
/// ```
/// use nalgebra::{dmatrix, dvector};
/// use dyndiag_observers::controllability_rank;
///
/// let f = dmatrix![-1.0, 0.0; 0.0, -2.0];
/// assert_eq!(controllability_rank(&f, &dvector![1.0, 0.0], 1e-12).unwrap(), 1);
/// ```
///
/// # Reference
/// As [`observability_rank`].
pub fn controllability_rank(f: &DMatrix<f64>, g: &DVector<f64>, rtol: f64) -> Result<usize, RankError> {
    rank_of(&controllability_matrix(f, g)?, rtol)
}

/// Whether `(F, H)` is observable: the Kalman observability matrix has full numerical rank with
/// the default tolerance `n · ε` (relative to the largest singular value).
///
/// # Arguments
/// * `f`: n × n dynamics matrix (continuous or discrete time).
/// * `h`: 1 × n output row.
///
/// # Returns
/// `true` if the numerical rank is `n`, or a [`RankError`].
///
/// # Complexity
/// `O(n³)`.
///
/// # Example
/// ```
/// use nalgebra::{dmatrix, RowDVector};
/// use dyndiag_observers::is_observable;
///
/// // The gravimeter-platform structure: the motor states are seen only through K_e = f[(1, 3)].
/// let mut f = dmatrix![0.0, 1.0, 0.0, 0.0; -4.0, -2.0, 0.0, 1.6; 0.0, 0.0, 0.0, 1.0; 0.0, 0.0, -4000.0, -200.0];
/// let h = RowDVector::from_row_slice(&[1.0, 0.0, 0.0, 0.0]);
/// assert!(is_observable(&f, &h).unwrap());
/// f[(1, 3)] = 0.0;
/// assert!(!is_observable(&f, &h).unwrap());
/// ```
///
/// # Reference
/// Kalman (1963); numerical rank as in [`observability_rank`].
pub fn is_observable<R: Dim, S: RawStorage<f64, R, Dyn>>(
    f: &DMatrix<f64>,
    h: &Matrix<f64, R, Dyn, S>,
) -> Result<bool, RankError> {
    let n = f.nrows();
    Ok(observability_rank(f, h, default_rank_tolerance(n))? == n)
}

/// Whether `(F, G)` is controllable: the Kalman controllability matrix has full numerical rank with
/// the default tolerance `n · ε`.
///
/// # Arguments
/// * `f`: n × n dynamics matrix.
/// * `g`: input vector of length n.
///
/// # Returns
/// `true` if the numerical rank is `n`, or a [`RankError`].
///
/// # Complexity
/// `O(n³)`.
///
/// # Example
/// ```
/// use nalgebra::{dmatrix, dvector};
/// use dyndiag_observers::is_controllable;
///
/// let f = dmatrix![0.0, 1.0; -2.0, -3.0];
/// assert!(is_controllable(&f, &dvector![0.0, 1.0]).unwrap());
/// ```
///
/// # Reference
/// Kalman (1963); numerical rank as in [`observability_rank`].
pub fn is_controllable(f: &DMatrix<f64>, g: &DVector<f64>) -> Result<bool, RankError> {
    let n = f.nrows();
    Ok(controllability_rank(f, g, default_rank_tolerance(n))? == n)
}
