//! Timing of one observer step (and of the designs) with a plain `Instant` harness.
//!
//! Run with `cargo bench -p dyndiag-observers --bench observers`. Prints ns per call (the median
//! and the minimum over several batches) for the 4th-order gravimeter-like plant sampled at
//! h = 0.01. Without `--bench` (e.g. under `cargo test --benches`) every case runs once as a smoke
//! test.

use std::hint::black_box;
use std::time::Duration;

use dyndiag_observers::{
    BoundingObserver, IntervalObserver, IntervalOptions, KalmanFilter, KalmanPredictor, LuenbergerObserver,
    PointObserver, TangObserver, discretise, place_observer,
};
use nalgebra::{DMatrix, DVector, RowDVector, dmatrix, dvector};

const BATCHES: usize = 9;
const BATCH_TIME: Duration = Duration::from_millis(80);

/// (median, min) nanoseconds per call of `f`.
fn measure(f: impl FnMut()) -> (f64, f64) {
    dyndiag_benchutil::ns_per_call(f, BATCHES, BATCH_TIME)
}

type Case<'a> = Box<dyn FnMut() + 'a>;

fn main() {
    let bench_mode = std::env::args().any(|a| a == "--bench");
    let f = dmatrix![0.0, 1.0, 0.0, 0.0; -4.0, -2.0, 0.0, 1.6; 0.0, 0.0, 0.0, 1.0; 0.0, 0.0, -4000.0, -200.0];
    let g = dvector![0.0, 0.0, 0.0, 4000.0];
    let e = dmatrix![1.0, 0.0; 0.0, 0.0; 0.0, 1.0; 0.0, 0.0];
    let h = RowDVector::from_row_slice(&[1.0, 0.0, 0.0, 0.0]);
    let step = 0.01;
    let poles = [-2.0, -4.0, -25.0, -150.0];
    let (d_lo, d_hi) = (dvector![-0.01, -0.01], dvector![0.01, 0.01]);
    let v = 1e-4;
    let model = discretise(&f, &g, &e, step).expect("discretise");
    let mut luen = LuenbergerObserver::new(&model, &h, &poles).expect("Luenberger design");
    let mut int = IntervalObserver::new(&model, &h, &poles, &d_lo, &d_hi, v).expect("interval design");
    int.reset(
        &dvector![-0.01, -0.05, -0.01, -0.05],
        &dvector![0.01, 0.05, 0.01, 0.05],
    )
    .expect("reset");
    let mut tang = TangObserver::new(&model, &h, &poles, &d_lo, &d_hi, v).expect("Tang design");
    tang.reset(
        &dvector![-0.01, -0.05, -0.01, -0.05],
        &dvector![0.01, 0.05, 0.01, 0.05],
    )
    .expect("reset");
    // A measurement sequence that keeps both observers in a realistic regime.
    let ys: Vec<f64> = (0..1024).map(|k| 1e-3 * (0.05 * k as f64).sin()).collect();
    let mut k = 0usize;
    let mut k2 = 0usize;
    let mut k3 = 0usize;
    let mu: Vec<f64> = poles.iter().map(|p| (p * step).exp()).collect();
    let (lo0, hi0) = (DVector::from_element(4, -1.0), DVector::from_element(4, 1.0));

    // The structure of a Kalman bank's augmented model: the plant (4 states) driven by 5 harmonic
    // oscillators and a drift state (11 states, block diagonal); A is 74 % zeros (the example's
    // own: 72.9 %). The same A with its zeros replaced by 1e-30 is full, so the filter takes the
    // dense product: the baseline of the compressed-row product, in the same run.
    let na = 15;
    let mut aa = DMatrix::<f64>::zeros(na, na);
    aa.view_mut((0, 0), (4, 4)).copy_from(&model.a);
    for j in 4..na {
        aa[(1, j)] = 0.01 * ((j as f64) * 0.7).sin();
        aa[(3, j)] = 0.02 * ((j as f64) * 1.3).cos();
    }
    for (b, period) in [8.0, 5.0, 14.0, 6.0, 11.0].iter().enumerate() {
        let w = std::f64::consts::TAU / period * step;
        let i = 4 + 2 * b;
        aa[(i, i)] = w.cos();
        aa[(i, i + 1)] = w.sin();
        aa[(i + 1, i)] = -w.sin();
        aa[(i + 1, i + 1)] = w.cos();
    }
    aa[(na - 1, na - 1)] = 1.0;
    let ba = DVector::from_fn(na, |i, _| if i < 4 { model.b[i] } else { 0.0 });
    let ca = RowDVector::from_fn(na, |_, j| if j == 0 { 1.0 } else { 0.0 });
    let qa = DMatrix::<f64>::identity(na, na) * 1e-6;
    let dense_a = aa.map(|v| if v == 0.0 { 1e-30 } else { v });
    let mut kal_sparse = KalmanFilter::new(&aa, &ba, &ca, &qa, 1e-8).expect("Kalman design");
    let mut kal_dense = KalmanFilter::new(&dense_a, &ba, &ca, &qa, 1e-8).expect("Kalman design");
    let (mut k4, mut k5, mut k6, mut k7) = (0usize, 0usize, 0usize, 0usize);
    // Eight estimates of the sparse filter advanced together (`step_columns`), as the tracks of
    // one state: the time of one step of all eight, against eight calls of `step` (per estimate,
    // divide by 8).
    const COLS: usize = 8;
    let kal_cols = kal_sparse.clone();
    let (mut cx, mut cnext, mut cr) = (vec![0.0; na * COLS], vec![0.0; na * COLS], vec![0.0; COLS]);
    let (mut cu, mut cy) = (vec![0.0; COLS], vec![0.0; COLS]);
    let mut eight: Vec<KalmanFilter> = (0..COLS).map(|_| kal_sparse.clone()).collect();

    // Two outputs (the platform angle and the motor angle) for the several-output observers, and
    // the same one-output observers built from a 1 × n matrix: the cost of the general step.
    let h2 = dmatrix![1.0, 0.0, 0.0, 0.0; 0.0, 0.0, 1.0, 0.0];
    let mut luen2 = LuenbergerObserver::new(&model, &h2, &poles).expect("Luenberger design, 2 outputs");
    let mut int2 = IntervalObserver::with_noise_bounds(
        &model,
        &h2,
        &poles,
        &d_lo,
        &d_hi,
        &dvector![v, v],
        &IntervalOptions::default(),
    )
    .expect("interval design, 2 outputs");
    int2.reset(&lo0, &hi0).expect("reset");
    let ca2 = DMatrix::from_fn(2, na, |i, j| {
        if (i, j) == (0, 0) || (i, j) == (1, 2) {
            1.0
        } else {
            0.0
        }
    });
    let ba_m = DMatrix::from_column_slice(na, 1, ba.as_slice());
    let ca_m = DMatrix::from_row_slice(1, na, ca.as_slice());
    let mut pred1 = KalmanPredictor::new(&aa, &ba_m, &ca_m, &qa, &DMatrix::from_element(1, 1, 1e-8))
        .expect("predictor design");
    let mut pred2 = KalmanPredictor::new(&aa, &ba_m, &ca2, &qa, &(DMatrix::identity(2, 2) * 1e-8))
        .expect("predictor design, 2 outputs");
    let (mut k8, mut k9, mut k10, mut k11) = (0usize, 0usize, 0usize, 0usize);
    let (mut r2, mut r3, mut lo2, mut hi2, mut r1) = ([0.0; 2], [0.0; 2], [0.0; 2], [0.0; 2], [0.0; 1]);

    println!("n = 4 (gravimeter-like plant, h = {step}, poles {poles:?})");
    println!("{:<34} {:>14} {:>14}", "operation", "median ns", "min ns");
    let mut cases: Vec<(&str, Case<'_>)> = vec![
        (
            "Luenberger step",
            Box::new(|| {
                k = (k + 1) & 1023;
                black_box(luen.step(black_box(0.0), black_box(ys[k])).unwrap());
            }),
        ),
        (
            "interval step",
            Box::new(|| {
                k2 = (k2 + 1) & 1023;
                if int.steps() > 1_000_000 {
                    int.reset(&lo0, &hi0).unwrap();
                }
                black_box(int.step(black_box(0.0), black_box(ys[k2])).unwrap());
            }),
        ),
        (
            "Tang step",
            Box::new(|| {
                k3 = (k3 + 1) & 1023;
                if tang.steps() > 1_000_000 {
                    tang.reset(&lo0, &hi0).unwrap();
                }
                black_box(tang.step(black_box(0.0), black_box(ys[k3])).unwrap());
            }),
        ),
        (
            "Kalman step, n = 15, sparse A",
            Box::new(|| {
                k4 = (k4 + 1) & 1023;
                black_box(kal_sparse.step(black_box(0.0), black_box(ys[k4])).unwrap());
            }),
        ),
        (
            "8 Kalman steps, n = 15, sparse A",
            Box::new(|| {
                k6 = (k6 + 1) & 1023;
                for f in eight.iter_mut() {
                    black_box(f.step(black_box(0.0), black_box(ys[k6])).unwrap());
                }
            }),
        ),
        (
            "8 estimates in columns, n = 15",
            Box::new(|| {
                k7 = (k7 + 1) & 1023;
                cu.fill(0.0);
                cy.fill(ys[k7]);
                black_box(kal_cols.step_columns(
                    kal_cols.steps(),
                    (black_box(&cu), black_box(&cy)),
                    &cx,
                    &mut cnext,
                    &mut cr,
                    COLS,
                ));
                std::mem::swap(&mut cx, &mut cnext);
            }),
        ),
        (
            "Kalman step, n = 15, dense A",
            Box::new(|| {
                k5 = (k5 + 1) & 1023;
                black_box(kal_dense.step(black_box(0.0), black_box(ys[k5])).unwrap());
            }),
        ),
        (
            "Luenberger step, 2 outputs",
            Box::new(|| {
                k8 = (k8 + 1) & 1023;
                let y = [ys[k8], -ys[k8]];
                luen2.step_vec(black_box(&[0.0]), black_box(&y), &mut r2).unwrap();
                black_box(r2);
            }),
        ),
        (
            "interval step, 2 outputs",
            Box::new(|| {
                k9 = (k9 + 1) & 1023;
                if int2.steps() > 1_000_000 {
                    int2.reset(&lo0, &hi0).unwrap();
                }
                let y = [ys[k9], -ys[k9]];
                black_box(
                    int2.step_vec(black_box(&[0.0]), black_box(&y), &mut lo2, &mut hi2)
                        .unwrap(),
                );
            }),
        ),
        (
            "KalmanPredictor step, n = 15, 1 output",
            Box::new(|| {
                k10 = (k10 + 1) & 1023;
                pred1
                    .step_vec(black_box(&[0.0]), black_box(&[ys[k10]]), &mut r1)
                    .unwrap();
                black_box(pred1.log_likelihood_vec(&r1));
            }),
        ),
        (
            "KalmanPredictor step, n = 15, 2 outputs",
            Box::new(|| {
                k11 = (k11 + 1) & 1023;
                let y = [ys[k11], -ys[k11]];
                pred2.step_vec(black_box(&[0.0]), black_box(&y), &mut r3).unwrap();
                black_box(pred2.log_likelihood_vec(&r3));
            }),
        ),
        (
            "discretise (default options)",
            Box::new(|| {
                black_box(discretise(black_box(&f), &g, &e, step).unwrap());
            }),
        ),
        (
            "place_observer (discrete poles)",
            Box::new(|| {
                black_box(place_observer(black_box(&model.a), &h, &mu).unwrap());
            }),
        ),
        (
            "LuenbergerObserver::new",
            Box::new(|| {
                black_box(LuenbergerObserver::new(black_box(&model), &h, &poles).unwrap());
            }),
        ),
        (
            "IntervalObserver::new",
            Box::new(|| {
                black_box(IntervalObserver::new(black_box(&model), &h, &poles, &d_lo, &d_hi, v).unwrap());
            }),
        ),
        (
            "TangObserver::new",
            Box::new(|| {
                black_box(TangObserver::new(black_box(&model), &h, &poles, &d_lo, &d_hi, v).unwrap());
            }),
        ),
    ];
    for (name, case) in cases.iter_mut() {
        if bench_mode {
            let (median, min) = measure(case);
            println!("{name:<34} {median:>14.1} {min:>14.1}");
        } else {
            case();
            println!("{name:<34} {:>14} {:>14}", "(smoke)", "-");
        }
    }
}
