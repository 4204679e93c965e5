//! The observer interfaces: a point observer produces a state estimate and a residual, a bounding
//! observer produces a guaranteed box and a consistency verdict. Banks of observers can be built on
//! either trait without knowing the construction behind it.

use nalgebra::{DMatrix, DVector};

use crate::error::InputError;

/// Checks the lengths of a step's arguments against the observer's inputs and outputs (and of the
/// output slices it fills).
pub(crate) fn check_step_lengths(
    (inputs, outputs): (usize, usize),
    u: &[f64],
    y: &[f64],
    out: &[&[f64]],
) -> Result<(), InputError> {
    if u.len() != inputs {
        return Err(InputError::Length {
            what: "u",
            expected: inputs,
            found: u.len(),
        });
    }
    if y.len() != outputs {
        return Err(InputError::Length {
            what: "y",
            expected: outputs,
            found: y.len(),
        });
    }
    for o in out {
        if o.len() != outputs {
            return Err(InputError::Length {
                what: "output buffer",
                expected: outputs,
                found: o.len(),
            });
        }
    }
    Ok(())
}

/// The verdict of a bounding observer on one measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Consistency {
    /// Whether `y_lo ≤ y ≤ y_hi`.
    pub consistent: bool,
    /// Smallest output value compatible with the model, the bounds and the noise bound.
    pub y_lo: f64,
    /// Largest output value compatible with the model, the bounds and the noise bound.
    pub y_hi: f64,
}

/// The step of a predictor-form observer of r inputs and q outputs on arguments of the right lengths
/// (checked by the caller with [`check_step_lengths`]): refuses non-finite ones, then writes the
/// residual `r = y − C x̂` to `r` and `A x̂ + B u + K r` to `next` (the caller adds what it feeds
/// forward and swaps `next` in). `O(n² + n (r + q))`, no allocation.
pub(crate) fn predictor_step(
    (a, b, c, k): (&DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>),
    x: &DVector<f64>,
    (u, y): (&[f64], &[f64]),
    r: &mut DVector<f64>,
    next: &mut DVector<f64>,
) -> Result<(), InputError> {
    if !u.iter().all(|v| v.is_finite()) {
        return Err(InputError::NonFinite { what: "u" });
    }
    if !y.iter().all(|v| v.is_finite()) {
        return Err(InputError::NonFinite { what: "y" });
    }
    r.copy_from_slice(y);
    r.gemv(-1.0, c, x, 1.0);
    next.gemv(1.0, a, x, 0.0);
    for (j, &uj) in u.iter().enumerate() {
        next.axpy(uj, &b.column(j), 1.0);
    }
    next.gemv(1.0, k, r, 1.0);
    Ok(())
}

/// A discrete-time observer that tracks one state estimate `x̂_k` of a sampled plant and reports
/// the residual `r_k = y_k − H x̂_k`. [`step`](Self::step) is the single-input single-output form;
/// [`step_vec`](Self::step_vec) takes r inputs and q outputs.
pub trait PointObserver {
    /// State dimension.
    fn n(&self) -> usize;

    /// Number of inputs r (1 unless the observer was built for several).
    fn inputs(&self) -> usize {
        1
    }

    /// Number of outputs q (1 unless the observer was built for several).
    fn outputs(&self) -> usize {
        1
    }

    /// Process the inputs `u_k` (r) and the measurements `y_k` (q); writes the residual
    /// `r_k = y_k − H x̂_k` (q) into `r`. Wrong lengths or non-finite arguments return an error and
    /// leave the state unchanged. The default serves observers of one input and one output.
    fn step_vec(&mut self, u: &[f64], y: &[f64], r: &mut [f64]) -> Result<(), InputError> {
        check_step_lengths((self.inputs(), self.outputs()), u, y, &[r])?;
        r[0] = self.step(u[0], y[0])?;
        Ok(())
    }

    /// Restart from the estimate `x0` (length n, finite).
    fn reset(&mut self, x0: &DVector<f64>) -> Result<(), InputError>;

    /// Process the input `u_k` (held over the step) and the measurement `y_k`; returns the residual
    /// `r_k` computed from the estimate *before* the update. Non-finite arguments return an error
    /// and leave the state unchanged; so does an observer of several inputs or outputs
    /// ([`InputError::Length`]: use [`step_vec`](Self::step_vec)).
    fn step(&mut self, u: f64, y: f64) -> Result<f64, InputError>;

    /// The current estimate (of `x_{k+1}` after `k + 1` steps).
    fn estimate(&self) -> &DVector<f64>;
}

/// A discrete-time observer that keeps a box guaranteed to contain the state of a plant that
/// satisfies its model and its uncertainty bounds, and tests measurements against it.
pub trait BoundingObserver {
    /// State dimension.
    fn n(&self) -> usize;

    /// Number of inputs r (1 unless the observer was built for several).
    fn inputs(&self) -> usize {
        1
    }

    /// Number of outputs q (1 unless the observer was built for several).
    fn outputs(&self) -> usize {
        1
    }

    /// Test the measurements `y_k` (q) against the current bounds, every output against its own
    /// consistency interval (written to `y_lo`, `y_hi`), then update the bounds with `u_k` (r) and
    /// `y_k`. Returns whether every output was consistent. Wrong lengths or non-finite arguments
    /// return an error and leave the state unchanged. The default serves observers of one input
    /// and one output.
    fn step_vec(
        &mut self,
        u: &[f64],
        y: &[f64],
        y_lo: &mut [f64],
        y_hi: &mut [f64],
    ) -> Result<bool, InputError> {
        check_step_lengths((self.inputs(), self.outputs()), u, y, &[y_lo, y_hi])?;
        let c = self.step(u[0], y[0])?;
        (y_lo[0], y_hi[0]) = (c.y_lo, c.y_hi);
        Ok(c.consistent)
    }

    /// Restart from the box `x_lo ≤ x_0 ≤ x_hi`; clears the consistency record.
    fn reset(&mut self, x_lo: &DVector<f64>, x_hi: &DVector<f64>) -> Result<(), InputError>;

    /// Test the measurement `y_k` against the current bounds, then update them with `u_k` and `y_k`
    /// to bounds of `x_{k+1}`. Non-finite arguments return an error and leave the state unchanged;
    /// so does an observer of several inputs or outputs ([`InputError::Length`]: use
    /// [`step_vec`](Self::step_vec)).
    fn step(&mut self, u: f64, y: f64) -> Result<Consistency, InputError>;

    /// The current box `(x_lo, x_hi)`.
    fn bounds(&self) -> (&DVector<f64>, &DVector<f64>);

    /// The interval `[y_lo, y_hi]` that the next measurement must lie in to be consistent (of the
    /// first output when there are several: see [`output_bounds_vec`](Self::output_bounds_vec)).
    fn output_bounds(&self) -> (f64, f64);

    /// The consistency interval of every output (q of them) for the next measurement.
    fn output_bounds_vec(&self, y_lo: &mut [f64], y_hi: &mut [f64]) {
        if let (Some(lo), Some(hi)) = (y_lo.first_mut(), y_hi.first_mut()) {
            (*lo, *hi) = self.output_bounds();
        }
    }

    /// Whether every measurement since the last reset was consistent.
    fn consistent(&self) -> bool;

    /// Refinement hook: intersect the current bounds with a box known to contain the current state
    /// from elsewhere. Returns `Ok(false)` (and records an inconsistency) if the intersection is
    /// empty.
    fn intersect(&mut self, x_lo: &DVector<f64>, x_hi: &DVector<f64>) -> Result<bool, InputError>;
}
