//! Kalman filtering: the sampled noise covariance and the filter Riccati solution against SciPy
//! (`tests/golden/make_kalman_golden.py`), the time-varying gain schedule against the Riccati
//! recursion, and the filter's innovations against their predicted variance.

use dyndiag_observers::{
    KalmanError, KalmanFilter, PointObserver, filter_riccati, riccati_residual, van_loan,
};
use dyndiag_rng::SplitMix64;
use nalgebra::{DMatrix, DVector, RowDVector};
use serde::Deserialize;

#[derive(Deserialize)]
struct Case {
    name: String,
    f: Vec<Vec<f64>>,
    q_c: Vec<Vec<f64>>,
    h: f64,
    c: Vec<f64>,
    r: f64,
    phi: Vec<Vec<f64>>,
    q_d: Vec<Vec<f64>>,
    p: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct File {
    provenance: serde_json::Value,
    cases: Vec<Case>,
}

fn mat(rows: &[Vec<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

fn rel(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    (a - b).amax() / b.amax().max(f64::MIN_POSITIVE)
}

fn cases() -> Vec<Case> {
    let path = format!("{}/tests/golden/kalman.json", env!("CARGO_MANIFEST_DIR"));
    let f: File = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert!(f.provenance.get("scipy").is_some());
    assert!(f.cases.len() >= 5);
    f.cases
}

#[test]
fn van_loan_matches_quadrature() {
    for c in cases() {
        let (phi, qd) = van_loan(&mat(&c.f), &mat(&c.q_c), c.h).unwrap();
        assert!(rel(&phi, &mat(&c.phi)) < 1e-10, "{}: Φ", c.name);
        assert!(
            rel(&qd, &mat(&c.q_d)) < 1e-8,
            "{}: Q_d {}",
            c.name,
            rel(&qd, &mat(&c.q_d))
        );
    }
}

#[test]
fn riccati_matches_scipy_and_has_a_small_residual() {
    for c in cases() {
        let a = mat(&c.phi);
        let q = mat(&c.q_d);
        let row = RowDVector::from_row_slice(&c.c);
        let p = filter_riccati(&a, &row, &q, c.r).unwrap();
        let want = mat(&c.p);
        assert!(
            rel(&p, &want) < 1e-7,
            "{}: P differs by {:.2e}",
            c.name,
            rel(&p, &want)
        );
        assert!(riccati_residual(&a, &row, &q, c.r, &p) <= 1e-9 * p.amax().max(q.amax()));
        // Symmetric positive semidefinite.
        assert!((&p - p.transpose()).amax() <= 1e-12 * p.amax());
        assert!(
            p.clone()
                .symmetric_eigenvalues()
                .iter()
                .all(|&e| e >= -1e-9 * p.amax())
        );
    }
}

#[test]
fn the_gain_schedule_is_the_riccati_recursion_and_reaches_the_steady_state() {
    let c = &cases()[1];
    let a = mat(&c.phi);
    let q = mat(&c.q_d);
    let n = a.nrows();
    let row = RowDVector::from_row_slice(&c.c);
    let b = DVector::from_element(n, 0.5);
    let p0 = DMatrix::<f64>::identity(n, n) * 3.0;
    let mut f = KalmanFilter::with_prior(&a, &b, &row, &q, c.r, &p0, 10_000).unwrap();
    // Second, plain implementation of the recursion: the predicted innovation variances agree.
    let mut p = p0.clone();
    for k in 0..50 {
        let s = (&row * &p * row.transpose())[(0, 0)] + c.r;
        // Exact while scheduled; within the schedule's stopping tolerance once steady.
        assert!(
            (f.innovation_variance() - s).abs() <= 1e-5 * s,
            "step {k}: {} vs {s}",
            f.innovation_variance()
        );
        let kk = &a * &p * row.transpose() / s;
        p = &a * &p * a.transpose() + &q - &kk * kk.transpose() * s;
        f.step(0.0, 0.0).unwrap();
    }
    for _ in 0..20_000 {
        f.step(0.0, 0.0).unwrap();
    }
    assert!(
        (f.innovation_variance() - f.innovation_variance_steady()).abs() <= 1e-6 * f.innovation_variance()
    );
}

/// A simple normal generator for the test (the workspace's SplitMix64 + Box–Muller).
struct Normal(SplitMix64);
impl Normal {
    fn next(&mut self) -> f64 {
        let (u1, u2) = (self.0.uniform().max(1e-300), self.0.uniform());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

#[test]
fn innovations_are_white_with_the_predicted_variance() {
    // Simulate the model the filter assumes; the normalised innovations have mean square ≈ 1 and
    // negligible lag-1 correlation.
    for c in cases() {
        let a = mat(&c.phi);
        let q = mat(&c.q_d);
        let n = a.nrows();
        let row = RowDVector::from_row_slice(&c.c);
        let b = DVector::zeros(n);
        let mut f = KalmanFilter::new(&a, &b, &row, &q, c.r).unwrap();
        let chol = nalgebra::Cholesky::new(&q + DMatrix::identity(n, n) * (1e-18 * q.amax())).unwrap();
        let l = chol.l();
        let mut g = Normal(SplitMix64(7));
        let mut x = DVector::zeros(n);
        let (mut ms, mut lag, mut prev, mut count) = (0.0, 0.0, 0.0, 0);
        for k in 0..40_000 {
            let y = (&row * &x)[(0, 0)] + c.r.sqrt() * g.next();
            let r = f.step(0.0, y).unwrap() / f.innovation_variance_steady().sqrt();
            if k > 1000 {
                ms += r * r;
                lag += r * prev;
                count += 1;
            }
            prev = r;
            let w = &l * DVector::from_fn(n, |_, _| g.next());
            x = &a * &x + w;
        }
        let ms = ms / count as f64;
        let lag = lag / count as f64;
        assert!((ms - 1.0).abs() < 0.05, "{}: mean square {ms}", c.name);
        assert!(lag.abs() < 0.05, "{}: lag-1 {lag}", c.name);
    }
}

#[test]
fn bad_arguments_are_errors_not_panics() {
    let a = DMatrix::<f64>::identity(2, 2) * 0.5;
    let q = DMatrix::<f64>::identity(2, 2);
    let c = RowDVector::from_row_slice(&[1.0, 0.0]);
    assert!(matches!(
        filter_riccati(&a, &c, &q, 0.0),
        Err(KalmanError::Invalid { .. })
    ));
    assert!(matches!(
        filter_riccati(&a, &RowDVector::from_row_slice(&[1.0]), &q, 1.0),
        Err(KalmanError::Shape { .. })
    ));
    let mut bad = q.clone();
    bad[(0, 1)] = 1.0;
    assert!(matches!(
        filter_riccati(&a, &c, &bad, 1.0),
        Err(KalmanError::Invalid { .. })
    ));
    // An unstable mode that is not observed: no stabilising solution.
    let un = DMatrix::from_row_slice(2, 2, &[0.5, 0.0, 0.0, 1.5]);
    assert!(filter_riccati(&un, &c, &q, 1.0).is_err());
    assert!(van_loan(&a, &q, -1.0).is_err());
    let mut f = KalmanFilter::new(&a, &DVector::zeros(2), &c, &q, 1.0).unwrap();
    assert!(f.step(f64::NAN, 0.0).is_err());
    assert!(f.reset(&DVector::zeros(3)).is_err());
}

/// A mostly-zero `A` (block diagonal: a damped oscillator and two rotations, 6 states) is stepped
/// through compressed rows: the estimates must equal the explicit recursion
/// `x⁺ = A x + B u + K (y − C x)`, written out densely here, and copies must not share estimates.
#[test]
fn a_sparse_a_steps_as_the_explicit_recursion_and_copies_are_independent() {
    let n = 6;
    let mut a = DMatrix::<f64>::zeros(n, n);
    a[(0, 0)] = 0.95;
    a[(0, 1)] = 0.05;
    a[(1, 0)] = -0.05;
    a[(1, 1)] = 0.9;
    for (i, w) in [(2usize, 0.1f64), (4, 0.3)] {
        a[(i, i)] = w.cos();
        a[(i, i + 1)] = w.sin();
        a[(i + 1, i)] = -w.sin();
        a[(i + 1, i + 1)] = w.cos();
    }
    a[(0, 2)] = 0.02;
    a[(0, 4)] = 0.03;
    assert!(
        a.iter().filter(|v| **v == 0.0).count() * 2 > n * n,
        "mostly zeros"
    );
    let b = DVector::from_vec(vec![0.1, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let c = RowDVector::from_vec(vec![1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    let q = DMatrix::<f64>::identity(n, n) * 1e-4;
    let mut f = KalmanFilter::new(&a, &b, &c, &q, 1e-3).unwrap();
    let k = f.gain().clone();
    let mut x = DVector::<f64>::zeros(n);
    let mut copy = None;
    for step in 0..200 {
        let (u, y) = ((0.1 * step as f64).sin(), (0.07 * step as f64).cos());
        let r = f.step(u, y).unwrap();
        let r_ref = y - (&c * &x)[(0, 0)];
        x = &a * &x + &b * u + &k * r_ref;
        assert!((r - r_ref).abs() <= 1e-12 * (1.0 + r_ref.abs()), "step {step}");
        for (e, w) in f.estimate().iter().zip(x.iter()) {
            assert!(
                (e - w).abs() <= 1e-12 * (1.0 + w.abs()),
                "step {step}: {e} vs {w}"
            );
        }
        if step == 100 {
            copy = Some(f.clone());
        }
    }
    // The copy stopped at step 100; stepping the original on did not move it.
    let mut copy = copy.unwrap();
    assert_eq!(copy.steps(), 101);
    assert!((copy.estimate() - f.estimate()).amax() > 1e-6);
    // Stepped on with the same data, it catches up exactly.
    for step in 101..200 {
        let (u, y) = ((0.1 * step as f64).sin(), (0.07 * step as f64).cos());
        copy.step(u, y).unwrap();
    }
    assert_eq!(copy.estimate(), f.estimate());
}

/// A small deterministic source for the generated cases below.
struct Lcg(u64);

impl Lcg {
    fn unit(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// A random filter of dimension `n`: `A` with a share `zeros` of zero entries off the diagonal
/// (a share above one half is stepped by compressed rows, below by the dense product), spectral
/// radius below 1, a time-varying gain schedule from a prior (`with_prior`).
fn random_filter(g: &mut Lcg, n: usize, zeros: f64) -> KalmanFilter {
    let mut a = DMatrix::<f64>::zeros(n, n);
    for i in 0..n {
        for j in 0..n {
            if i == j || (g.unit() + 1.0) / 2.0 >= zeros {
                a[(i, j)] = g.unit() * 0.9 / n as f64 + if i == j { 0.5 } else { 0.0 };
            }
        }
    }
    let b = DVector::from_fn(n, |_, _| g.unit());
    let c = RowDVector::from_fn(n, |_, _| g.unit() + if g.unit() > 0.0 { 0.5 } else { -0.5 });
    let q = DMatrix::<f64>::identity(n, n) * 1e-3;
    let p0 = DMatrix::<f64>::identity(n, n);
    KalmanFilter::with_prior(&a, &b, &c, &q, 1e-2, &p0, 300).unwrap()
}

/// `step_columns` against `step` of one filter per column (with and without additive offsets): the
/// same innovations, estimates and likelihoods bit for bit, at every position of the gain schedule and past it, for dense and
/// compressed-row `A`, any number of columns (strides of one and several chunks, unused columns),
/// every column with its own input and measurement, and a refused step (non-finite input or measurement) that leaves every estimate and the position
/// unchanged.
#[test]
fn columns_step_as_one_filter_per_column_bit_for_bit() {
    let mut g = Lcg(17);
    for case in 0..24 {
        let n = 1 + case % 9;
        let zeros = if case % 2 == 0 { 0.8 } else { 0.1 };
        let f = random_filter(&mut g, n, zeros);
        // every third case a filter with additive offsets (its columns take them too)
        let f = if case % 3 == 0 {
            f.with_offsets(0.3, -0.2)
        } else {
            f
        };
        assert!(f.schedule_len() > 0, "case {case}: a schedule to walk through");
        let m = 1 + (case * 5) % 19;
        let stride = m.div_ceil(dyndiag_observers::COLUMN_CHUNK) * dyndiag_observers::COLUMN_CHUNK;
        let mut scalar: Vec<KalmanFilter> = (0..m)
            .map(|_| {
                let mut s = f.clone();
                s.reset(&DVector::from_fn(n, |_, _| g.unit())).unwrap();
                s
            })
            .collect();
        let mut x = vec![0.0; n * stride];
        for (t, s) in scalar.iter().enumerate() {
            for i in 0..n {
                x[i * stride + t] = s.estimate()[i];
            }
        }
        let (mut next, mut r) = (vec![0.0; n * stride], vec![0.0; stride]);
        let mut steps = 0;
        let last = f.schedule_len() + 20;
        for k in 0..last {
            // Every column its own input and measurement; refused samples in every column.
            let mut us: Vec<f64> = (0..stride).map(|_| g.unit()).collect();
            let mut ys: Vec<f64> = (0..stride).map(|_| g.unit()).collect();
            if k == 7 {
                ys.fill(f64::NAN);
            }
            if k == 11 {
                us.fill(f64::INFINITY);
            }
            let advanced = f.step_columns(steps, (&us, &ys), &x, &mut next, &mut r, stride);
            assert_eq!(advanced, k != 7 && k != 11, "case {case}, step {k}");
            if advanced {
                steps += 1;
            }
            std::mem::swap(&mut x, &mut next);
            for (t, s) in scalar.iter_mut().enumerate() {
                let rs = s.step(us[t], ys[t]).unwrap_or(f64::INFINITY);
                assert_eq!(s.steps(), steps, "case {case}, step {k}");
                assert_eq!(
                    r[t].to_bits(),
                    rs.to_bits(),
                    "case {case}, step {k}, column {t}: innovation"
                );
                assert_eq!(
                    f.log_likelihood_after(steps, r[t]).to_bits(),
                    s.log_likelihood(rs).to_bits(),
                    "case {case}, step {k}, column {t}: likelihood"
                );
                for i in 0..n {
                    assert_eq!(
                        x[i * stride + t].to_bits(),
                        s.estimate()[i].to_bits(),
                        "case {case} (n = {n}, zeros {zeros}), step {k}, column {t}, component {i}"
                    );
                }
            }
        }
    }
}

/// The gain schedule (computed through `A`'s compressed rows when it is mostly zeros) against the
/// Riccati recursion written densely with nalgebra: the same innovation variances and gains to
/// rounding, step by step, for sparse and dense `A`.
#[test]
fn the_schedule_through_compressed_rows_is_the_dense_recursion() {
    let mut g = Lcg(5);
    for case in 0..12 {
        let n = 2 + case % 8;
        let zeros = if case % 2 == 0 { 0.8 } else { 0.0 };
        let mut a = DMatrix::<f64>::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                if i == j || (g.unit() + 1.0) / 2.0 >= zeros {
                    a[(i, j)] = g.unit() * 0.9 / n as f64 + if i == j { 0.5 } else { 0.0 };
                }
            }
        }
        let b = DVector::from_element(n, 1.0);
        let c = RowDVector::from_fn(n, |_, j| if j == 0 { 1.0 } else { 0.2 * g.unit() });
        let q = DMatrix::<f64>::identity(n, n) * 1e-3;
        let p0 = DMatrix::<f64>::identity(n, n) * 2.0;
        let mut f = KalmanFilter::with_prior(&a, &b, &c, &q, 1e-2, &p0, 200).unwrap();
        let mut p = p0.clone();
        for k in 0..f.schedule_len() {
            let s = (&c * &p * c.transpose())[(0, 0)] + 1e-2;
            let got = f.innovation_variance();
            assert!(
                (got - s).abs() <= 1e-11 * s,
                "case {case}, step {k}: {got} vs {s}"
            );
            let kk = &a * &p * c.transpose() / s;
            let next = &a * &p * a.transpose() + &q - &kk * kk.transpose() * s;
            p = (&next + next.transpose()) * 0.5;
            f.step(0.0, 0.0).unwrap();
        }
    }
}

/// A filter with offsets (c, b) stepping (u, y) is the plain filter stepping (u + c, y − b), bit for
/// bit; zero offsets change nothing.
#[test]
fn offsets_shift_the_input_and_the_measurement() {
    let mut g = Lcg(23);
    for case in 0..8 {
        let n = 1 + case % 5;
        let f = random_filter(&mut g, n, 0.5);
        let (c, b) = (0.25 * (case as f64 - 3.0), 0.1 + 0.05 * case as f64);
        let mut shifted = f.clone().with_offsets(c, b);
        let mut plain = f.clone();
        let mut zero = f.clone().with_offsets(0.0, 0.0);
        let mut same = f.clone();
        for k in 0..50 {
            let (u, y) = (g.unit(), g.unit());
            let r1 = shifted.step(u, y).unwrap();
            let r2 = plain.step(u + c, y - b).unwrap();
            assert_eq!(r1.to_bits(), r2.to_bits(), "case {case}, step {k}");
            assert_eq!(
                zero.step(u, y).unwrap().to_bits(),
                same.step(u, y).unwrap().to_bits()
            );
        }
        assert_eq!(shifted.estimate(), plain.estimate());
    }
}
