//! Plants with several inputs and outputs: the sampled model, pole placement, the filter Riccati
//! equation against python-control/SciPy (`tests/golden/mimo.json`, see `tests/golden/README.md`),
//! and the observers on generated families of plants (containment of the true state by the
//! interval observer with vector outputs under bounded noise, decaying residuals of the Luenberger
//! observer, agreement of the one-output forms with the paper's single-output observers).

mod common;

use common::{TestRng, cond, random_stable};
use dyndiag_observers::{
    BoundingObserver, Complex, IntervalObserver, IntervalOptions, KalmanFilter, KalmanPredictor,
    LuenbergerObserver, PlacementError, PlacementOptions, PointObserver, Route, discretise, filter_riccati,
    filter_riccati_outputs, place_observer, place_observer_with, riccati_residual_outputs,
};
use nalgebra::{DMatrix, DVector, RowDVector};
use serde::Deserialize;

#[derive(Deserialize)]
struct Golden {
    provenance: serde_json::Value,
    c2d: Vec<C2d>,
    dlqe: Vec<Dlqe>,
    place: Vec<Place>,
}

#[derive(Deserialize)]
struct C2d {
    name: String,
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>,
    d: Vec<Vec<f64>>,
    h: f64,
    ad: Vec<Vec<f64>>,
    bd: Vec<Vec<f64>>,
    cd: Vec<Vec<f64>>,
    dd: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct Dlqe {
    name: String,
    a: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>,
    q: Vec<Vec<f64>>,
    r: Vec<Vec<f64>>,
    p: Vec<Vec<f64>>,
    l: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct Place {
    name: String,
    a: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>,
    poles: Vec<[f64; 2]>,
    cond_scipy: f64,
}

fn golden() -> Golden {
    let path = format!("{}/tests/golden/mimo.json", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let g: Golden = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    assert!(g.provenance.get("control").is_some(), "{path}: no provenance");
    assert!(!g.c2d.is_empty() && !g.dlqe.is_empty() && !g.place.is_empty());
    g
}

fn mat(rows: &[Vec<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

fn close(what: &str, a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64) {
    assert_eq!(a.shape(), b.shape(), "{what}: shape");
    let err = (a - b).amax();
    let scale = b.amax().max(1e-300);
    assert!(
        err <= tol * scale,
        "{what}: error {err:e} > {tol:e} · {scale:e}\n{a}\n{b}"
    );
}

#[test]
fn sampled_models_of_several_inputs_match_python_control_c2d() {
    for case in golden().c2d {
        let (a, b, c, d) = (mat(&case.a), mat(&case.b), mat(&case.c), mat(&case.d));
        let n = a.nrows();
        let model = discretise(&a, &b, &DMatrix::zeros(n, 0), case.h).unwrap();
        assert_eq!(model.inputs(), b.ncols(), "{}", case.name);
        close(&format!("{}: A", case.name), &model.a, &mat(&case.ad), 1e-12);
        close(&format!("{}: B", case.name), &model.b, &mat(&case.bd), 1e-12);
        // The zero-order hold keeps the output equation: C and the feed-through D as they are.
        assert_eq!(mat(&case.cd), c, "{}: C", case.name);
        assert_eq!(mat(&case.dd), d, "{}: D", case.name);
        // One input at a time gives the columns of B (the sampled model is linear in the inputs).
        for j in 0..b.ncols() {
            let one = discretise(&a, &b.column(j).into_owned(), &DMatrix::zeros(n, 0), case.h).unwrap();
            close(
                &format!("{}: column {j}", case.name),
                &one.b,
                &model.b.columns(j, 1).into_owned(),
                1e-13,
            );
        }
    }
}

#[test]
fn the_filter_riccati_equation_of_several_outputs_matches_python_control_dlqe() {
    for case in golden().dlqe {
        let (a, c, q, r) = (mat(&case.a), mat(&case.c), mat(&case.q), mat(&case.r));
        let p = filter_riccati_outputs(&a, &c, &q, &r).unwrap();
        close(&format!("{}: P", case.name), &p, &mat(&case.p), 1e-9);
        assert!(
            riccati_residual_outputs(&a, &c, &q, &r, &p) <= 1e-12 * p.amax(),
            "{}",
            case.name
        );
        let s = &c * &p * c.transpose() + &r;
        // python-control's gain is the predictor's, A P Cᵀ S⁻¹ (the gain of [`KalmanFilter`]).
        let l = &a * &p * c.transpose() * s.try_inverse().unwrap();
        close(&format!("{}: L", case.name), &l, &mat(&case.l), 1e-9);
    }
}

#[test]
fn one_output_riccati_is_the_single_output_solver_bit_for_bit() {
    let mut rng = TestRng::new(5);
    for n in 1..=6 {
        let a = (random_stable(&mut rng, n, 0.5, 3.0) * 0.05).exp();
        let c = rng.row(n, -1.0, 1.0);
        let g = rng.matrix(n, n, -1.0, 1.0);
        let q = &g * g.transpose() * 0.01;
        let r = rng.uniform(0.01, 1.0);
        let one = filter_riccati(&a, &c, &q, r).unwrap();
        let many = filter_riccati_outputs(
            &a,
            &DMatrix::from_row_slice(1, n, c.as_slice()),
            &q,
            &DMatrix::from_element(1, 1, r),
        )
        .unwrap();
        assert_eq!(one, many, "n = {n}");
    }
}

#[test]
fn several_output_placement_assigns_the_poles_python_control_assigns_and_stays_well_conditioned() {
    for case in golden().place {
        let (a, c) = (mat(&case.a), mat(&case.c));
        let poles: Vec<Complex<f64>> = case.poles.iter().map(|p| Complex::new(p[0], p[1])).collect();
        let placed = place_observer_with(&a, &c, &poles, &PlacementOptions::default()).unwrap();
        assert_eq!(placed.route, Route::Sylvester, "{}", case.name);
        assert_eq!(placed.gain.shape(), (a.nrows(), c.nrows()));
        assert!(
            placed.max_rel_error <= 1e-6,
            "{}: {}",
            case.name,
            placed.max_rel_error
        );
        // The eigenvalues of A − L C, by an independent route (nalgebra's complex eigenvalues).
        let closed = &a - &placed.gain * &c;
        let mut eig: Vec<Complex<f64>> = closed.complex_eigenvalues().iter().copied().collect();
        for p in &poles {
            let (k, e) = eig
                .iter()
                .enumerate()
                .min_by(|x, y| (x.1 - p).norm().total_cmp(&(y.1 - p).norm()))
                .unwrap();
            assert!(
                (e - p).norm() <= 1e-6 * p.norm().max(1.0),
                "{}: {p} vs {e}",
                case.name
            );
            eig.remove(k);
        }
        // The conditioning of the eigenvector matrix: with real poles, the columns of T⁻¹
        // normalised (numpy's eig convention) against SciPy's Yang–Tits choice.
        if poles.iter().all(|p| p.im == 0.0) {
            let ours = eigenvector_cond(&closed, &poles);
            assert!(
                ours <= 20.0 * case.cond_scipy.max(1.0),
                "{}: cond {ours:.3e} against SciPy's {:.3e}",
                case.name,
                case.cond_scipy
            );
        }
    }
}

/// cond₂ of the unit-column eigenvector matrix of `m` for its real, distinct eigenvalues `poles`.
fn eigenvector_cond(m: &DMatrix<f64>, poles: &[Complex<f64>]) -> f64 {
    let n = m.nrows();
    let mut v = DMatrix::zeros(n, n);
    for (k, p) in poles.iter().enumerate() {
        let mut s = m.clone();
        for i in 0..n {
            s[(i, i)] -= p.re;
        }
        // The null vector: the right singular vector of the smallest singular value.
        let svd = s.svd(false, true);
        let vt = svd.v_t.unwrap();
        let smallest = (0..n)
            .min_by(|&x, &y| svd.singular_values[x].total_cmp(&svd.singular_values[y]))
            .unwrap();
        v.set_column(k, &vt.row(smallest).transpose());
    }
    cond(&v)
}

#[test]
fn ackermann_is_refused_for_several_outputs_and_one_output_placement_is_unchanged() {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -2.0, -3.0]);
    let c = DMatrix::identity(2, 2);
    let forced = PlacementOptions::default().with_route(Route::Ackermann);
    assert!(matches!(
        place_observer_with(&a, &c, &[-5.0, -6.0], &forced),
        Err(PlacementError::SeveralOutputs { outputs: 2, .. })
    ));
    let row = RowDVector::from_row_slice(&[1.0, 0.0]);
    let l = place_observer(&a, &row, &[-5.0, -6.0]).unwrap();
    let l_matrix = place_observer(&a, &DMatrix::from_row_slice(1, 2, &[1.0, 0.0]), &[-5.0, -6.0]).unwrap();
    assert_eq!(l, l_matrix);
}

/// A random plant of n states, r inputs, q outputs, p disturbance channels, sampled at h.
struct Family {
    f: DMatrix<f64>,
    g: DMatrix<f64>,
    c: DMatrix<f64>,
    e: DMatrix<f64>,
    h: f64,
}

fn family(rng: &mut TestRng, n: usize, r: usize, q: usize, p: usize) -> Family {
    Family {
        f: random_stable(rng, n, 0.3, 4.0),
        g: rng.matrix(n, r, -1.0, 1.0),
        c: rng.matrix(q, n, -1.0, 1.0),
        e: rng.matrix(n, p, -1.0, 1.0),
        h: [0.01, 0.02, 0.05][rng.int(0, 2)],
    }
}

/// Distinct real poles, faster than the plant's slowest mode.
fn poles(rng: &mut TestRng, n: usize) -> Vec<f64> {
    let mut p: Vec<f64> = (0..n)
        .map(|i| -(2.0 + 1.5 * i as f64 + rng.uniform(0.0, 1.0)))
        .collect();
    p.reverse();
    p
}

#[test]
fn vector_output_interval_observers_contain_the_state_and_accept_every_measurement_under_bounded_noise() {
    let mut rng = TestRng::new(20261224);
    let mut designed = 0;
    for case in 0..60 {
        let (n, r, q, p) = (rng.int(2, 5), rng.int(1, 3), rng.int(2, 3), rng.int(0, 2));
        let fam = family(&mut rng, n, r, q, p);
        let model = discretise(&fam.f, &fam.g, &fam.e, fam.h).unwrap();
        let d_rad = DVector::from_fn(p, |_, _| rng.uniform(0.01, 0.2));
        let v = DVector::from_fn(q, |_, _| rng.uniform(1e-3, 0.05));
        let Ok(mut obs) = IntervalObserver::with_noise_bounds(
            &model,
            &fam.c,
            &poles(&mut rng, n),
            &(-&d_rad),
            &d_rad,
            &v,
            &IntervalOptions::default(),
        ) else {
            continue;
        };
        designed += 1;
        assert_eq!((obs.inputs(), obs.outputs()), (r, q));
        let x_rad = DVector::from_fn(n, |_, _| rng.uniform(0.1, 1.0));
        let mut x = DVector::from_fn(n, |i, _| rng.uniform(-x_rad[i], x_rad[i]));
        obs.reset(&(-&x_rad), &x_rad).unwrap();
        let (mut lo, mut hi) = (vec![0.0; q], vec![0.0; q]);
        for k in 0..1500 {
            let t = k as f64 * fam.h;
            let u: Vec<f64> = (0..r).map(|j| (0.7 * t * (j + 1) as f64).sin()).collect();
            // The disturbance held over the sample, anywhere in its box (extremes half the time).
            let d = DVector::from_fn(p, |i, _| {
                if rng.unit() < 0.5 {
                    d_rad[i] * if rng.unit() < 0.5 { -1.0 } else { 1.0 }
                } else {
                    rng.uniform(-d_rad[i], d_rad[i])
                }
            });
            let noise = DVector::from_fn(q, |i, _| rng.uniform(-v[i], v[i]));
            let y = &fam.c * &x + noise;
            let (xl, xh) = obs.bounds();
            for i in 0..n {
                assert!(
                    xl[i] <= x[i] && x[i] <= xh[i],
                    "case {case} step {k}: x[{i}] = {} outside [{}, {}]",
                    x[i],
                    xl[i],
                    xh[i]
                );
            }
            let ok = obs.step_vec(&u, y.as_slice(), &mut lo, &mut hi).unwrap();
            for i in 0..q {
                assert!(lo[i] <= y[i] && y[i] <= hi[i], "case {case} step {k}: y[{i}]");
            }
            assert!(ok, "case {case} step {k}: inconsistent");
            x = &model.a * &x + &model.b * DVector::from_vec(u) + &model.e_int * d;
        }
        assert!(obs.consistent());
        // The steady state's output widths are finite and the widest is `y`.
        let ss = obs.steady_state();
        assert_eq!(ss.outputs.len(), q);
        assert_eq!(ss.y, ss.outputs.max());
    }
    assert!(designed >= 40, "only {designed} of 60 generated plants designed");
}

#[test]
fn a_vector_output_interval_observer_rejects_a_plant_that_left_its_model() {
    // A DC motor with current and speed sensors: the speed sensor drifts away; the observer of the
    // healthy plant must find the measurements inconsistent.
    let f = DMatrix::from_row_slice(2, 2, &[-20.0, -1.0, 5.0, -5.0]);
    let g = DMatrix::from_row_slice(2, 2, &[10.0, 0.0, 0.0, -50.0]);
    let c = DMatrix::identity(2, 2);
    let e = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
    let model = discretise(&f, &g, &e, 0.01).unwrap();
    let v = DVector::from_vec(vec![0.01, 0.005]);
    let mut obs = IntervalObserver::with_noise_bounds(
        &model,
        &c,
        &[-30.0, -40.0],
        &DVector::from_element(1, -0.05),
        &DVector::from_element(1, 0.05),
        &v,
        &IntervalOptions::default(),
    )
    .unwrap();
    obs.reset(&DVector::from_element(2, -0.1), &DVector::from_element(2, 0.1))
        .unwrap();
    let mut x = DVector::zeros(2);
    let (mut lo, mut hi) = ([0.0; 2], [0.0; 2]);
    let mut first = None;
    for k in 0..600 {
        let u = [6.0 + (0.5 * k as f64 * 0.01).sin(), 0.01];
        let drift = if k >= 300 { 0.002 * (k - 300) as f64 } else { 0.0 };
        let y = [x[0], x[1] + drift];
        let ok = obs.step_vec(&u, &y, &mut lo, &mut hi).unwrap();
        if k < 300 {
            assert!(ok, "step {k}: the healthy plant is inconsistent");
        } else if !ok && first.is_none() {
            first = Some(k);
        }
        x = &model.a * &x + &model.b * DVector::from_row_slice(&u);
    }
    let first = first.expect("the drift is never detected");
    assert!(first < 400, "detected only at step {first}");
}

#[test]
fn several_output_luenberger_residuals_vanish_on_the_noise_free_plant_and_grow_under_a_fault() {
    let mut rng = TestRng::new(77);
    let mut designed = 0;
    for case in 0..40 {
        let (n, r, q) = (rng.int(2, 6), rng.int(1, 3), rng.int(2, 3));
        let fam = family(&mut rng, n, r, q, 0);
        let model = discretise(&fam.f, &fam.g, &fam.e, fam.h).unwrap();
        let Ok(mut obs) = LuenbergerObserver::new(&model, &fam.c, &poles(&mut rng, n)) else {
            continue;
        };
        designed += 1;
        assert_eq!((obs.inputs(), obs.outputs()), (r, q));
        assert_eq!(obs.gain().shape(), (n, q));
        let mut x = rng.vector(n, -1.0, 1.0);
        let mut res = vec![0.0; q];
        let mut last = 0.0;
        for k in 0..3000 {
            let u: Vec<f64> = (0..r)
                .map(|j| ((j + 1) as f64 * 0.3 * k as f64 * fam.h).cos())
                .collect();
            let y = &fam.c * &x;
            obs.step_vec(&u, y.as_slice(), &mut res).unwrap();
            last = res.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            x = &model.a * &x + &model.b * DVector::from_vec(u);
        }
        assert!(last < 1e-8 * (1.0 + x.amax()), "case {case}: residual {last:e}");
        // The single-output step refuses an observer of several outputs.
        assert!(obs.step(0.0, 0.0).is_err());
        // A sensor bias on output 0 shows in the residual.
        let y = &fam.c * &x;
        let mut u = vec![0.0; r];
        u[0] = 0.0;
        let mut biased = y.clone();
        biased[0] += 1.0;
        obs.step_vec(&u, biased.as_slice(), &mut res).unwrap();
        assert!((res[0] - 1.0).abs() < 1e-6, "case {case}: {res:?}");
    }
    assert!(designed >= 30, "only {designed} of 40 designed");
}

#[test]
fn one_output_observers_built_from_a_matrix_are_the_single_output_observers_bit_for_bit() {
    let mut rng = TestRng::new(3);
    for _ in 0..20 {
        let n = rng.int(1, 5);
        let fam = family(&mut rng, n, 1, 1, 1);
        let model = discretise(&fam.f, &fam.g.column(0).into_owned(), &fam.e, fam.h).unwrap();
        let row = RowDVector::from_row_slice(fam.c.as_slice());
        let ps = poles(&mut rng, n);
        let (lo, hi) = (DVector::from_element(1, -0.1), DVector::from_element(1, 0.1));
        let (Ok(mut a), Ok(mut b)) = (
            IntervalObserver::new(&model, &row, &ps, &lo, &hi, 0.01),
            IntervalObserver::with_noise_bounds(
                &model,
                &fam.c,
                &ps,
                &lo,
                &hi,
                &DVector::from_element(1, 0.01),
                &IntervalOptions::default(),
            ),
        ) else {
            continue;
        };
        let mut la = LuenbergerObserver::new(&model, &row, &ps).unwrap();
        let mut lb = LuenbergerObserver::new(&model, &fam.c, &ps).unwrap();
        let x0 = DVector::from_element(n, 0.5);
        a.reset(&(-&x0), &x0).unwrap();
        b.reset(&(-&x0), &x0).unwrap();
        let (mut ylo, mut yhi, mut res) = ([0.0], [0.0], [0.0]);
        for k in 0..300 {
            let (u, y) = ((k as f64 * 0.1).sin(), (k as f64 * 0.07).cos());
            let ca = a.step(u, y).unwrap();
            let cb = b.step_vec(&[u], &[y], &mut ylo, &mut yhi).unwrap();
            assert_eq!((ca.consistent, ca.y_lo, ca.y_hi), (cb, ylo[0], yhi[0]));
            assert_eq!(a.bounds(), b.bounds());
            let ra = la.step(u, y).unwrap();
            lb.step_vec(&[u], &[y], &mut res).unwrap();
            assert_eq!(ra, res[0]);
        }
    }
}

/// A standard normal number (Box–Muller).
fn gauss(rng: &mut TestRng) -> f64 {
    let (u1, u2) = (1.0 - rng.unit(), rng.unit());
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// A sample of N(0, Σ) through Σ's Cholesky factor.
fn normal(rng: &mut TestRng, l: &DMatrix<f64>) -> DVector<f64> {
    let z = DVector::from_fn(l.nrows(), |_, _| gauss(rng));
    l * z
}

#[test]
fn the_several_output_kalman_predictor_has_python_controls_gain() {
    for case in golden().dlqe {
        let (a, c, q, r) = (mat(&case.a), mat(&case.c), mat(&case.q), mat(&case.r));
        let b = DMatrix::zeros(a.nrows(), 1);
        let f = KalmanPredictor::new(&a, &b, &c, &q, &r).unwrap();
        close(&format!("{}: K", case.name), f.gain(), &mat(&case.l), 1e-9);
        close(&format!("{}: P", case.name), f.covariance(), &mat(&case.p), 1e-9);
    }
}

#[test]
fn with_one_output_the_kalman_predictor_is_the_single_output_filter() {
    let mut rng = TestRng::new(11);
    for n in 1..=5 {
        let a = (random_stable(&mut rng, n, 0.5, 3.0) * 0.05).exp();
        let b = rng.vector(n, -1.0, 1.0);
        let c = rng.row(n, -1.0, 1.0);
        let g = rng.matrix(n, n, -1.0, 1.0);
        let q = &g * g.transpose() * 0.01 + DMatrix::identity(n, n) * 1e-4;
        let r = rng.uniform(0.01, 0.5);
        let p0 = DMatrix::identity(n, n);
        let mut one = KalmanFilter::with_prior(&a, &b, &c, &q, r, &p0, 500).unwrap();
        let bm = DMatrix::from_column_slice(n, 1, b.as_slice());
        let cm = DMatrix::from_row_slice(1, n, c.as_slice());
        let mut many =
            KalmanPredictor::with_prior(&a, &bm, &cm, &q, &DMatrix::from_element(1, 1, r), &p0, 500).unwrap();
        assert_eq!(one.schedule_len(), many.schedule_len(), "n = {n}");
        let mut res = [0.0];
        for k in 0..400 {
            let (u, y) = ((k as f64 * 0.1).sin(), (k as f64 * 0.05).cos());
            let r1 = one.step(u, y).unwrap();
            many.step_vec(&[u], &[y], &mut res).unwrap();
            assert!(
                (r1 - res[0]).abs() <= 1e-10 * (1.0 + r1.abs()),
                "n = {n}, step {k}: {r1} vs {}",
                res[0]
            );
            let (l1, l2) = (one.log_likelihood(r1), many.log_likelihood_vec(&res));
            assert!(
                (l1 - l2).abs() <= 1e-9 * (1.0 + l1.abs()),
                "n = {n}, step {k}: {l1} vs {l2}"
            );
        }
    }
}

#[test]
fn several_output_innovations_have_the_covariance_and_likelihood_the_predictor_states() {
    let mut rng = TestRng::new(2026);
    for case in 0..4 {
        let (n, r_in, q_out) = (rng.int(2, 4), rng.int(1, 2), rng.int(2, 3));
        let fam = family(&mut rng, n, r_in, q_out, 0);
        let model = discretise(&fam.f, &fam.g, &fam.e, fam.h).unwrap();
        let gq = rng.matrix(n, n, -1.0, 1.0);
        let qn = &gq * gq.transpose() * 1e-3 + DMatrix::identity(n, n) * 1e-5;
        let gr = rng.matrix(q_out, q_out, -1.0, 1.0);
        let rn = &gr * gr.transpose() * 1e-2 + DMatrix::identity(q_out, q_out) * 1e-3;
        let mut f = KalmanPredictor::new(&model.a, &model.b, &fam.c, &qn, &rn).unwrap();
        let (lq, lr) = (
            qn.clone().cholesky().unwrap().l(),
            rn.clone().cholesky().unwrap().l(),
        );
        // Start from the steady-state distribution of the error: x₀ − x̂₀ ~ N(0, P).
        let lp = f.covariance().clone().cholesky().unwrap().l();
        let mut x = normal(&mut rng, &lp);
        let steps = 40_000;
        let mut sum = DMatrix::zeros(q_out, q_out);
        let mut ll = 0.0;
        let mut res = vec![0.0; q_out];
        for k in 0..steps {
            let u: Vec<f64> = (0..r_in)
                .map(|j| ((j + 1) as f64 * 0.2 * k as f64 * fam.h).sin())
                .collect();
            let y = &fam.c * &x + normal(&mut rng, &lr);
            f.step_vec(&u, y.as_slice(), &mut res).unwrap();
            let rv = DVector::from_column_slice(&res);
            sum += &rv * rv.transpose();
            ll += f.log_likelihood_vec(&res);
            x = &model.a * &x + &model.b * DVector::from_vec(u) + normal(&mut rng, &lq);
        }
        let s = f.innovation_covariance();
        let emp = sum / steps as f64;
        for i in 0..q_out {
            let rel = (emp[(i, i)] - s[(i, i)]).abs() / s[(i, i)];
            assert!(
                rel < 0.05,
                "case {case}: S[{i}][{i}] {} vs empirical {}",
                s[(i, i)],
                emp[(i, i)]
            );
        }
        // E log N(r; 0, S) = −½ (ln det 2πS + q).
        let expected = -0.5 * ((std::f64::consts::TAU * &s).determinant().ln() + q_out as f64);
        let mean = ll / steps as f64;
        assert!(
            (mean - expected).abs() < 0.05 * (1.0 + expected.abs()),
            "case {case}: {mean} vs {expected}"
        );
    }
}

#[test]
fn an_input_matrix_without_columns_is_refused_by_the_bounding_observers() {
    let a = DMatrix::from_row_slice(2, 2, &[0.9, 0.1, 0.0, 0.8]);
    let model =
        dyndiag_observers::Discrete::from_discrete(&a, &DMatrix::zeros(2, 0), &DMatrix::zeros(2, 1), 0.01);
    let c = DMatrix::identity(2, 2);
    let one = DVector::from_element(1, 0.1);
    let e = IntervalObserver::with_noise_bounds(
        &model,
        &c,
        &[-4.0, -6.0],
        &(-&one),
        &one,
        &DVector::from_element(2, 0.01),
        &IntervalOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(e, dyndiag_observers::DesignError::Shape { what: "B", .. }),
        "{e:?}"
    );
}
