//! Argument checks shared by the designs of the bounding observers
//! ([`IntervalObserver`](crate::IntervalObserver) and [`TangObserver`](crate::TangObserver)).
//!
//! Each check returns exactly the [`DesignError`] the constructors return for that argument. They
//! are separate functions, not one, because each constructor has checks of its own between them
//! (options, the disturbance box, complex poles) and the first failing check decides the error:
//! the constructors call these in their documented order.

use nalgebra::{Complex, DMatrix, Dim, Dyn, Matrix, RawStorage};

use crate::discretise::Discrete;
use crate::error::DesignError;
use crate::luenberger::check_output;
use crate::util::all_finite;

/// The output matrix `H` is `q × n` (q ≥ 1) and finite, `B` has n rows and at least one column,
/// and the model's `A`, `B` and `e_int` are finite (`NonFinite { what: "model" }`). Returns the state dimension `n` and `H` as a matrix.
pub(crate) fn check_plant<R: Dim, S: RawStorage<f64, R, Dyn>>(
    model: &Discrete,
    h: &Matrix<f64, R, Dyn, S>,
) -> Result<(usize, DMatrix<f64>), DesignError> {
    let n = model.n();
    let h = check_output(h, n)?;
    if model.b.nrows() != n || model.b.ncols() == 0 {
        return Err(DesignError::Shape {
            what: "B",
            expected: (n, model.b.ncols().max(1)),
            found: model.b.shape(),
        });
    }
    if !(all_finite(model.a.iter()) && all_finite(model.b.iter()) && all_finite(model.e_int.iter())) {
        return Err(DesignError::NonFinite { what: "model" });
    }
    Ok((n, h))
}

/// A bound or accuracy argument (the noise bound `V`, the model accuracy `model_rel_error`) is
/// finite and `≥ 0` (`BadBound { what }`).
pub(crate) fn check_non_negative(what: &'static str, value: f64) -> Result<(), DesignError> {
    if !(value.is_finite() && value >= 0.0) {
        return Err(DesignError::BadBound {
            what,
            detail: format!("must be finite and ≥ 0, got {value}"),
        });
    }
    Ok(())
}

/// There is one design pole per state (`PoleCount`).
pub(crate) fn check_pole_count<P>(poles: &[P], n: usize) -> Result<(), DesignError> {
    if poles.len() != n {
        return Err(DesignError::PoleCount {
            expected: n,
            found: poles.len(),
        });
    }
    Ok(())
}

/// The design pole at `index` is finite (`NonFinite { what: "poles" }`), real if `real_only`
/// (`ComplexPole`), and has a negative real part (`NonNegativePole`), checked in this order.
/// Returns the pole as a complex number.
pub(crate) fn check_pole<P: Into<Complex<f64>>>(
    index: usize,
    pole: P,
    real_only: bool,
) -> Result<Complex<f64>, DesignError> {
    let p: Complex<f64> = pole.into();
    if !(p.re.is_finite() && p.im.is_finite()) {
        return Err(DesignError::NonFinite { what: "poles" });
    }
    if real_only && p.im != 0.0 {
        return Err(DesignError::ComplexPole { index, pole: p });
    }
    if p.re >= 0.0 {
        return Err(DesignError::NonNegativePole { index, value: p.re });
    }
    Ok(p)
}
