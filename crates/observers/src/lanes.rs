//! One run or four runs at once: the numeric type of the bounding observers' per-step arithmetic.
//!
//! The step of the [`IntervalObserver`](crate::IntervalObserver) and of the
//! [`TangObserver`](crate::TangObserver) is written once, generic over [`Lanes`]: with `f64` it is
//! the observer's own [`step`](crate::BoundingObserver::step), with [`f64x4`] it advances
//! [`LANES`] runs of the same observer at once ([`IntervalLanes`](crate::IntervalLanes),
//! [`TangLanes`](crate::TangLanes)). The operations of `f64x4` are the IEEE operations lane by
//! lane and Rust never contracts `a * b + c` into a fused multiply-add, so every lane computes
//! bit for bit what the scalar observer computes for its run.

use std::ops::{Add, Div, Mul, Sub};

use nalgebra::DVector;
use wide::{CmpGe, CmpLe, f64x4};

use crate::error::InputError;

/// Runs advanced together by the lanes types: 4, one [`f64x4`] per state component.
pub const LANES: usize = 4;

/// A value per run: `f64` (one run) or [`f64x4`] (four runs, a lane each).
///
/// Guarantee: `+`, `−`, `×`, `÷`, [`abs`](Lanes::abs) and [`max`](Lanes::max) give in every lane
/// exactly what the `f64` operations give on that lane's operands (`max` as `f64::max`: a NaN
/// operand yields the other one).
pub trait Lanes:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    /// Runs held: 1 or [`LANES`].
    const WIDTH: usize;
    /// One counter per run (`[usize; WIDTH]`).
    type Counts: Copy + AsRef<[usize]> + AsMut<[usize]>;
    /// Every run's counter set to `c`.
    fn counts(c: usize) -> Self::Counts;
    /// `x` in every run.
    fn splat(x: f64) -> Self;
    /// `|self|` per run.
    fn abs(self) -> Self;
    /// `f64::max` per run.
    fn max(self, other: Self) -> Self;
    /// Bit `l` set where `lo ≤ self ≤ hi` in run `l` (false with a NaN).
    fn within(self, lo: Self, hi: Self) -> u32;
    /// The value of run `l`.
    fn lane(self, l: usize) -> f64;
    /// Set the value of run `l`.
    fn set_lane(&mut self, l: usize, x: f64);
    /// Per run `l` the table `data[at[l] · len ..][..len]` (panics out of bounds), for
    /// [`pick`](Lanes::pick).
    type Tables<'a>: Copy;
    /// The tables of the runs' counts `at` in `data`, `len` values each.
    fn tables(data: &[f64], at: Self::Counts, len: usize) -> Self::Tables<'_>;
    /// Per run, entry `k` of its table (panics if `k ≥ len`).
    fn pick(t: Self::Tables<'_>, k: usize) -> Self;
}

impl Lanes for f64 {
    const WIDTH: usize = 1;
    type Counts = [usize; 1];
    #[inline(always)]
    fn counts(c: usize) -> [usize; 1] {
        [c]
    }
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn max(self, other: f64) -> f64 {
        f64::max(self, other)
    }
    #[inline(always)]
    fn within(self, lo: f64, hi: f64) -> u32 {
        u32::from(lo <= self && self <= hi)
    }
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn set_lane(&mut self, _: usize, x: f64) {
        *self = x;
    }
    type Tables<'a> = &'a [f64];
    #[inline(always)]
    fn tables(data: &[f64], at: [usize; 1], len: usize) -> &[f64] {
        &data[at[0] * len..][..len]
    }
    #[inline(always)]
    fn pick(t: &[f64], k: usize) -> f64 {
        t[k]
    }
}

impl Lanes for f64x4 {
    const WIDTH: usize = LANES;
    type Counts = [usize; LANES];
    #[inline(always)]
    fn counts(c: usize) -> [usize; LANES] {
        [c; LANES]
    }
    #[inline(always)]
    fn splat(x: f64) -> f64x4 {
        f64x4::splat(x)
    }
    #[inline(always)]
    fn abs(self) -> f64x4 {
        f64x4::abs(self)
    }
    /// `wide`'s `max` picks the other operand when one is NaN, as `f64::max`.
    #[inline(always)]
    fn max(self, other: f64x4) -> f64x4 {
        f64x4::max(self, other)
    }
    #[inline(always)]
    fn within(self, lo: f64x4, hi: f64x4) -> u32 {
        (self.cmp_ge(lo) & self.cmp_le(hi)).move_mask() as u32
    }
    #[inline(always)]
    fn lane(self, l: usize) -> f64 {
        self.as_array_ref()[l]
    }
    #[inline(always)]
    fn set_lane(&mut self, l: usize, x: f64) {
        self.as_array_mut()[l] = x;
    }
    type Tables<'a> = [&'a [f64]; LANES];
    #[inline(always)]
    fn tables(data: &[f64], at: [usize; LANES], len: usize) -> [&[f64]; LANES] {
        std::array::from_fn(|l| &data[at[l] * len..][..len])
    }
    #[inline(always)]
    fn pick(t: [&[f64]; LANES], k: usize) -> f64x4 {
        f64x4::new([t[0][k], t[1][k], t[2][k], t[3][k]])
    }
}

/// The verdicts of [`LANES`] runs on one measurement each (see [`Consistency`](crate::Consistency)).
#[derive(Debug, Clone, Copy)]
pub struct LanesConsistency {
    /// Bit `l` set when run `l`'s measurement is consistent.
    pub consistent: u32,
    /// Per run, the smallest consistent output value.
    pub y_lo: f64x4,
    /// Per run, the largest consistent output value.
    pub y_hi: f64x4,
}

/// [`LANES`] runs of one bounding observer advanced together: every lane holds the state of one run
/// and computes, bit for bit, what the scalar observer computes for that run
/// ([`BoundingObserver`](crate::BoundingObserver)'s `reset`, `step` and `bounds`).
pub trait BoundingLanes {
    /// State dimension.
    fn n(&self) -> usize;

    /// Restart lane `lane` from the box `[x_lo, x_hi]`, as
    /// [`BoundingObserver::reset`](crate::BoundingObserver::reset) does for one run (the same
    /// errors; on an error the lane is unchanged). `O(n²)`.
    fn reset_lane(&mut self, lane: usize, x_lo: &DVector<f64>, x_hi: &DVector<f64>)
    -> Result<(), InputError>;

    /// Test every lane's measurement `y` against its bounds, then update them with `u` and `y`, as
    /// [`BoundingObserver::step`](crate::BoundingObserver::step) does for one run with finite `u`
    /// and `y` (non-finite values are not checked: run such runs one at a time). `O(n²)` vector
    /// operations, no allocation.
    fn step(&mut self, u: f64x4, y: f64x4) -> LanesConsistency;

    /// Lane `lane`'s box, into `x_lo`, `x_hi` (length n), as
    /// [`BoundingObserver::bounds`](crate::BoundingObserver::bounds). `O(n)`.
    fn lane_bounds(&self, lane: usize, x_lo: &mut [f64], x_hi: &mut [f64]);
}

/// Evaluates `$body` with the constant `$N` equal to `$n` for `1 ≤ $n ≤ 6`, else 0 (the runtime
/// dimension): the step kernels are monomorphised per small state dimension (constant loop bounds,
/// no bounds checks); larger observers run the same kernels with a runtime dimension.
macro_rules! by_dim {
    ($n:expr, $N:ident => $body:expr) => {
        match $n {
            1 => {
                const $N: usize = 1;
                $body
            }
            2 => {
                const $N: usize = 2;
                $body
            }
            3 => {
                const $N: usize = 3;
                $body
            }
            4 => {
                const $N: usize = 4;
                $body
            }
            5 => {
                const $N: usize = 5;
                $body
            }
            6 => {
                const $N: usize = 6;
                $body
            }
            _ => {
                const $N: usize = 0;
                $body
            }
        }
    };
}
pub(crate) use by_dim;

/// The state dimension a kernel works with: `N`, or the runtime `n` when `N` is 0 (a constant
/// after monomorphisation, so that loops over it have constant bounds).
#[inline(always)]
pub(crate) fn dim<const N: usize>(n: usize) -> usize {
    if N == 0 {
        n
    } else {
        debug_assert_eq!(n, N);
        N
    }
}

/// The entries of `a` as they are or splatted to every lane: the step's coefficients, converted
/// once at construction.
pub(crate) fn splat_all<T: Lanes>(a: &[f64]) -> Vec<T> {
    a.iter().map(|&x| T::splat(x)).collect()
}

/// `y ← A x` as `nalgebra`'s `gemv(1.0, A, x, 0.0)` for a column-major `n × n` `a` (already one
/// value per lane): per row `A[i,0] x_0`, then `A[i,j] x_j + acc` for j = 1…n−1. `O(n²)`.
#[inline(always)]
pub(crate) fn gemv<T: Lanes>(a: &[T], x: &[T], y: &mut [T]) {
    let n = y.len();
    let (a, x) = (&a[..n * n], &x[..n]);
    for i in 0..n {
        y[i] = a[i] * x[0];
    }
    for j in 1..n {
        let col = &a[j * n..(j + 1) * n];
        for i in 0..n {
            y[i] = col[i] * x[j] + y[i];
        }
    }
}

/// `y ← y − A x` as `nalgebra`'s `gemv(-1.0, A, x, 1.0)`, given `neg_a = −A` (exact): per row
/// `(−A[i,j]) x_j + acc`, column by column (`acc + (−p)` is `acc − p`). `O(n²)`.
#[inline(always)]
pub(crate) fn gemv_sub<T: Lanes>(neg_a: &[T], x: &[T], y: &mut [T]) {
    let n = y.len();
    let (a, x) = (&neg_a[..n * n], &x[..n]);
    for j in 0..n {
        let col = &a[j * n..(j + 1) * n];
        for i in 0..n {
            y[i] = col[i] * x[j] + y[i];
        }
    }
}

/// `nalgebra`'s `amax`: `|v_0|`, then `acc.max(|v_j|)`.
#[inline(always)]
pub(crate) fn amax<T: Lanes>(v: &[T]) -> T {
    let mut acc = v[0].abs();
    for &x in &v[1..] {
        acc = acc.max(x.abs());
    }
    acc
}

/// Lane `l` of `v` into `out`.
pub(crate) fn read_lane<T: Lanes>(v: &[T], l: usize, out: &mut [f64]) {
    for (o, x) in out.iter_mut().zip(v) {
        *o = x.lane(l);
    }
}

/// `src` into lane `l` of `v`.
pub(crate) fn write_lane<T: Lanes>(v: &mut [T], l: usize, src: &[f64]) {
    for (x, &s) in v.iter_mut().zip(src) {
        x.set_lane(l, s);
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, DVector};

    use super::*;

    /// The generic `gemv`, `gemv_sub` and `amax` give `nalgebra`'s bits, in every lane.
    #[test]
    fn kernels_match_nalgebra() {
        let mut seed = 0x1234_5678_u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 10f64.powi((seed % 7) as i32 - 3)
        };
        for n in 1..7 {
            let a = DMatrix::from_fn(n, n, |_, _| next());
            let xs: Vec<DVector<f64>> = (0..LANES).map(|_| DVector::from_fn(n, |_, _| next())).collect();
            let y0: Vec<DVector<f64>> = (0..LANES).map(|_| DVector::from_fn(n, |_, _| next())).collect();
            let xv: Vec<f64x4> = (0..n)
                .map(|i| f64x4::new(std::array::from_fn(|l| xs[l][i])))
                .collect();
            let mut yv = vec![f64x4::ZERO; n];
            gemv(&splat_all::<f64x4>(a.as_slice()), &xv, &mut yv);
            let mut yv2: Vec<f64x4> = (0..n)
                .map(|i| f64x4::new(std::array::from_fn(|l| y0[l][i])))
                .collect();
            gemv_sub(&splat_all::<f64x4>((-&a).as_slice()), &xv, &mut yv2);
            let m = amax(&xv);
            for l in 0..LANES {
                let mut y = DVector::zeros(n);
                y.gemv(1.0, &a, &xs[l], 0.0);
                let mut y2 = y0[l].clone();
                y2.gemv(-1.0, &a, &xs[l], 1.0);
                for i in 0..n {
                    assert_eq!(yv[i].lane(l).to_bits(), y[i].to_bits());
                    assert_eq!(yv2[i].lane(l).to_bits(), y2[i].to_bits());
                }
                assert_eq!(m.lane(l).to_bits(), xs[l].amax().to_bits());
            }
        }
    }
}
