//! The gravimeter example: it loads, its matrices are the hand-computed ones, and the claims its comments
//! make (stability, observability, response sizes, envelope widths) hold.

mod common;

use common::{EXAMPLE, plant};
use dyndiag_plant::{
    BankKind, Decision, Deviation, InputSignal, IntervalRule, LuenbergerRule, Plant, Reinit, Switching,
    Timing, Undetermined,
};
use nalgebra::{Complex, DMatrix, DVector, RowDVector};

fn example() -> Plant {
    Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/auv/gravimeter.toml"
    ))
    .unwrap()
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * (1.0 + b.abs())
}

fn assert_matrix(got: &DMatrix<f64>, want: &[&[f64]]) {
    assert_eq!(got.nrows(), want.len());
    for (i, row) in want.iter().enumerate() {
        assert_eq!(got.ncols(), row.len());
        for (j, w) in row.iter().enumerate() {
            assert!(
                close(got[(i, j)], *w),
                "entry ({i}, {j}) = {} != {w}",
                got[(i, j)]
            );
        }
    }
}

#[test]
fn loads_from_file_and_text_alike() {
    let p = example();
    assert_eq!(p, plant(EXAMPLE));
    assert_eq!(p.name, "gravimeter platform tracking system");
    assert_eq!(p.states, ["alpha2", "alpha2_dot", "beta", "beta_dot"]);
    assert_eq!((p.n(), p.m()), (4, 2));
}

#[test]
fn parameters_in_file_order() {
    let p = example();
    let names: Vec<&str> = p.parameters().iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["J", "Kmn", "Kmp", "S", "Ke", "Tm", "Te", "Ky"]);
    let values: Vec<f64> = p.parameters().iter().map(|(_, v)| *v).collect();
    assert_eq!(values, [0.2, 2.0, 0.6, 0.3, 0.8, 0.05, 0.005, 0.2]);
}

#[test]
fn nominal_matrices_are_the_hand_computed_ones() {
    let p = example();
    let lti = p.matrices(p.parameters()).unwrap();
    // J = 0.2, Kmn = 2, Kmp + S = 0.9, Ke = 0.8, Tm Te = 2.5e-4, Te = 0.005, Ky = 0.2
    assert_matrix(
        &lti.f,
        &[
            &[0.0, 1.0, 0.0, 0.0],
            &[-10.0, -4.5, 0.0, 4.0],
            &[0.0, 0.0, 0.0, 1.0],
            &[0.0, 0.0, -4000.0, -200.0],
        ],
    );
    for (got, want) in lti.g_col().iter().zip([0.0, 0.0, 0.0, 800.0]) {
        assert!(close(*got, want));
    }
    assert_eq!(lti.h_row(), RowDVector::from_row_slice(&[1.0, 0.0, 0.0, 0.0]));
    assert_matrix(&lti.e, &[&[1.0, 0.0], &[0.0, 0.0], &[0.0, 1.0], &[0.0, 0.0]]);
}

#[test]
fn the_fault_changes_ke_at_every_campaign_size() {
    let p = example();
    let fault = &p.faults[0];
    assert_eq!(fault.name, "Ke");
    assert_eq!(
        fault.deviations,
        vec![("Ke".to_string(), Deviation::Relative { percent: 10.0 })]
    );
    for (size, ke) in [
        (None, 0.88),
        (Some(0.1), 0.88),
        (Some(0.5), 1.2),
        (Some(1.0), 1.6),
    ] {
        let params = p.parameters_with(Some(fault), size);
        let got = params.iter().find(|(n, _)| n == "Ke").unwrap().1;
        assert!(close(got, ke), "size {size:?}: Ke = {got}");
        // every other parameter is nominal
        for ((n, v), (_, v0)) in params.iter().zip(p.parameters()) {
            if n != "Ke" {
                assert_eq!(v, v0);
            }
        }
        let lti = p.matrices(&params).unwrap();
        assert!(close(lti.f[(1, 3)], ke / 0.2));
    }
    assert_eq!(p.parameters_with(None, Some(0.5)), p.parameters());
}

#[test]
fn the_other_settings() {
    let p = example();
    assert_eq!(
        p.inputs[0],
        InputSignal::Sine {
            amplitude: 0.5,
            frequency: 0.1,
            phase: 0.0,
            offset: 0.0
        }
    );
    assert_eq!(p.disturbances.len(), 2);
    assert_eq!(p.disturbances[0].name, "d1");
    assert!(close(p.disturbances[0].bound(), 0.011));
    assert!(close(p.disturbances[1].bound(), 0.006));
    assert!(
        p.disturbances
            .iter()
            .flat_map(|d| &d.harmonics)
            .all(|h| h.phase == dyndiag_plant::Phase::Random)
    );
    for h in p.disturbances.iter().flat_map(|d| &d.harmonics) {
        assert!(
            (4.0..=20.0).contains(&h.period()),
            "sea-heaving periods are 4-20 s"
        );
    }
    assert!(close(p.noise[0].bound(), 1.5e-4));
    assert!(!p.noise[0].clip);
    assert_eq!(p.initial.lo, [-0.005, -0.005, -0.05, -0.05]);
    assert_eq!(p.initial.hi, [0.005, 0.005, 0.05, 0.05]);
    assert_eq!(
        p.faults[0].switching,
        Switching::Periodic {
            period: 20.0,
            duty: 0.5,
            offset: Timing::Random
        }
    );
    assert_eq!((p.simulation.sample_time, p.simulation.duration), (0.01, 60.0));
    assert_eq!(p.simulation.samples(), 6001);
    assert_eq!(
        p.default_poles.as_deref(),
        Some(&[-5.0, -20.0, -60.0, -200.0][..])
    );

    // The paper's two banks, then the better banks of docs/better-banks.md.
    assert_eq!(p.banks.len(), 7);
    let (lb, ib) = (&p.banks[0], &p.banks[1]);
    assert_eq!(
        (lb.name.as_str(), lb.kind()),
        ("luenberger", BankKind::Luenberger)
    );
    assert_eq!((ib.name.as_str(), ib.kind()), ("interval", BankKind::Interval));
    for b in &p.banks {
        if b.kind() == BankKind::Kalman {
            assert!(b.poles.is_empty(), "a Kalman bank has no poles");
        } else if b.name == "tang-separating" {
            // Its own poles (from `dyndiag design --optimise --objective decisions`).
            assert_eq!(b.poles, [-5.7597, -8.1772, -8.9461, -195.0291]);
            assert_eq!(b.kind(), BankKind::TangInterval);
        } else {
            assert_eq!(b.poles, [-5.0, -20.0, -60.0, -200.0]);
        }
        assert_eq!((b.decision.guard(), b.decision.decide_every()), (2.0, 0.1));
    }
    match &lb.decision {
        Decision::Luenberger(d) => {
            assert_eq!(d.rule, LuenbergerRule::SmallestResidual);
            assert_eq!(d.window, 1.0);
        }
        other => panic!("{other:?}"),
    }
    match &ib.decision {
        Decision::Interval(d) => {
            assert_eq!(d.rule, IntervalRule::UniqueConsistent);
            assert_eq!(d.undetermined, Undetermined::Error);
            assert_eq!(d.reinit, Reinit::OnInconsistency);
        }
        other => panic!("{other:?}"),
    }
}

fn eigenvalues(f: &DMatrix<f64>) -> Vec<Complex<f64>> {
    f.clone().complex_eigenvalues().iter().copied().collect()
}

fn observability_rank(f: &DMatrix<f64>, h: &RowDVector<f64>) -> usize {
    let n = f.nrows();
    let mut o = DMatrix::zeros(n, n);
    let mut row = h.clone();
    for i in 0..n {
        o.set_row(i, &row);
        row = &row * f;
    }
    // scale the rows: the powers of F differ by orders of magnitude
    for i in 0..n {
        let norm = o.row(i).norm();
        o.row_mut(i).scale_mut(1.0 / norm);
    }
    o.svd(false, false).rank(1e-9)
}

#[test]
fn f_is_hurwitz_and_observable_nominal_and_faulty() {
    let p = example();
    let mut sets = vec![p.parameters().to_vec()];
    for size in [0.1, 0.5, 1.0] {
        sets.push(p.parameters_with(Some(&p.faults[0]), Some(size)));
    }
    for params in sets {
        let lti = p.matrices(&params).unwrap();
        for ev in eigenvalues(&lti.f) {
            assert!(ev.re < 0.0, "eigenvalue {ev} at {params:?}");
        }
        assert_eq!(observability_rank(&lti.f, &lti.h_row()), 4);
    }
    // the comments' values: -2.25 ± 2.22j, -22.54, -177.46
    let mut ev = eigenvalues(&p.matrices(p.parameters()).unwrap().f);
    ev.sort_by(|a, b| b.re.total_cmp(&a.re));
    assert!((ev[0].re + 2.25).abs() < 1e-9 && (ev[0].im.abs() - 2.2220).abs() < 1e-3);
    assert!((ev[2].re + 22.540).abs() < 1e-3 && (ev[3].re + 177.460).abs() < 1e-3);
    // Ke = 0 makes (F, H) unobservable: the motor is not seen at the output
    let mut zero = p.parameters().to_vec();
    zero.iter_mut().find(|(n, _)| n == "Ke").unwrap().1 = 0.0;
    let lti = p.matrices(&zero).unwrap();
    assert!(observability_rank(&lti.f, &lti.h_row()) < 4);
}

/// |H (jω I − F)⁻¹ b|.
fn gain(f: &DMatrix<f64>, b: &DVector<f64>, h: &RowDVector<f64>, omega: f64) -> f64 {
    let n = f.nrows();
    let a = DMatrix::from_fn(n, n, |i, j| {
        Complex::new(-f[(i, j)], if i == j { omega } else { 0.0 })
    });
    let bc = b.map(|x| Complex::new(x, 0.0));
    let x = a.lu().solve(&bc).unwrap();
    h.iter()
        .zip(x.iter())
        .map(|(hi, xi)| xi * *hi)
        .sum::<Complex<f64>>()
        .norm()
}

#[test]
fn response_sizes_stated_in_the_comments() {
    let p = example();
    let nominal = p.matrices(p.parameters()).unwrap();
    let faulty = p.matrices(&p.parameters_with(Some(&p.faults[0]), None)).unwrap();
    let w_u = std::f64::consts::TAU * 0.1;
    let y_u = 0.5 * gain(&nominal.f, &nominal.g_col(), &nominal.h_row(), w_u);
    assert!((0.022..0.028).contains(&y_u), "the input moves y by {y_u}");
    // the change of the response under the 10 % fault: |H((jω−F1)⁻¹ − (jω−F)⁻¹)G|·0.5, by difference of
    // the complex responses
    let response = |lti: &dyndiag_plant::Lti| {
        let n = 4;
        let a = DMatrix::from_fn(n, n, |i, j| {
            Complex::new(-lti.f[(i, j)], if i == j { w_u } else { 0.0 })
        });
        let x = a.lu().solve(&lti.g_col().map(|x| Complex::new(x, 0.0))).unwrap();
        x[0] * 0.5
    };
    let dy = (response(&faulty) - response(&nominal)).norm();
    assert!((0.0022..0.0028).contains(&dy), "a 10 % fault changes y by {dy}");
    // the worst-case effect of the full-scale disturbances on y
    let mut worst = 0.0;
    for (j, d) in p.disturbances.iter().enumerate() {
        let col = nominal.e.column(j).into_owned();
        for h in &d.harmonics {
            worst += h.amplitude
                * gain(
                    &nominal.f,
                    &col,
                    &nominal.h_row(),
                    std::f64::consts::TAU * h.frequency,
                );
        }
    }
    assert!(
        (0.006..0.008).contains(&worst),
        "the disturbances move y by up to {worst}"
    );
    assert!(worst > dy && worst < 5.0 * dy, "between a 10 % and a 50 % fault");
}

/// The steady-state output-envelope width of the interval observer with diagonal Λ = poles, from the
/// reference's formulas: T F − Λ T = 1·H, L = T⁻¹ 1, δz = −Λ⁻¹(|T E| Δw + 2 |T L| V),
/// width_y = |H T⁻¹| δz + 2V. Returns (disturbance part, noise part).
fn envelope_width(p: &Plant, poles: &[f64]) -> (f64, f64) {
    let lti = p.matrices(p.parameters()).unwrap();
    let n = 4;
    let mut t = DMatrix::zeros(n, n);
    for (i, l) in poles.iter().enumerate() {
        let a = &lti.f - DMatrix::identity(n, n) * *l;
        let inv = a.try_inverse().unwrap();
        t.set_row(i, &(&lti.h_row() * inv));
    }
    let ti = t.clone().try_inverse().unwrap();
    let l = &ti * DVector::from_element(n, 1.0);
    let dw = DVector::from_iterator(2, p.disturbances.iter().map(|d| 2.0 * d.bound()));
    let v = p.noise[0].bound();
    let te = (&t * &lti.e).abs();
    let tl = (&t * &l).abs();
    let hti = (&lti.h_row() * &ti).abs();
    let lam_inv = DMatrix::from_diagonal(&DVector::from_iterator(n, poles.iter().map(|l| -1.0 / l)));
    let wd = (&hti * &lam_inv * (te * dw))[0];
    let wv = (&hti * &lam_inv * (tl * (2.0 * v)))[0] + 2.0 * v;
    (wd, wv)
}

#[test]
fn pole_choice_reasoning_holds() {
    let p = example();
    let poles = p.default_poles.clone().unwrap();
    let (wd, wv) = envelope_width(&p, &poles);
    // "at -200 the noise and the full-scale disturbances contribute about equally, about 0.7e-3 rad each"
    assert!((0.5e-3..1.0e-3).contains(&wd), "disturbance part {wd}");
    assert!((0.5e-3..1.0e-3).contains(&wv), "noise part {wv}");
    // "poles that drag those modes down to a few 1/s widen the envelope ten-thousandfold"
    let (sd, sv) = envelope_width(&p, &[-4.0, -5.0, -6.0, -7.0]);
    assert!(sd + sv > 1e4 * (wd + wv), "slow poles: {}", sd + sv);
    // "faster poles let the noise dominate the envelope"
    let (fd, fv) = envelope_width(&p, &[-5.0, -20.0, -60.0, -400.0]);
    assert!(
        fv > fd,
        "at -400 the noise part {fv} exceeds the disturbance part {fd}"
    );
}

#[test]
fn a_run_switches_six_times() {
    let p = example();
    let mut state = 1u64;
    let mut rng = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..100 {
        let r = p.faults[0].switching.realise(p.simulation.duration, &mut rng);
        assert_eq!(r.instants().len(), 6);
    }
}
