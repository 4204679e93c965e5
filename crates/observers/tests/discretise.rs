//! Zero-order-hold discretisation: algebraic identities, the guaranteed disturbance bound, errors.

mod common;

use common::{Harmonics, TestRng, abs_integral, random_stable};
use dyndiag_observers::{DiscretiseError, DiscretiseOptions, Majorant, discretise, discretise_with};
use nalgebra::{DMatrix, DVector, dmatrix, dvector};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn rel_close(a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64) -> bool {
    (a - b).amax() <= tol * a.amax().max(b.amax()).max(1e-300)
}

fn random_system(seed: u64, n: usize, p: usize) -> (DMatrix<f64>, DVector<f64>, DMatrix<f64>, f64) {
    let mut rng = TestRng::new(seed);
    let f = random_stable(&mut rng, n, 0.1, 5.0);
    let g = rng.vector(n, -1.0, 1.0);
    let e = rng.matrix(n, p, -1.0, 1.0);
    let h = rng.uniform(0.01, 0.5);
    (f, g, e, h)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 200,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0xd15c),
        ..ProptestConfig::default()
    })]

    /// The ZOH model composes: two steps of h are one step of 2h.
    #[test]
    fn two_steps_are_one_double_step(seed in any::<u64>(), n in 1usize..=5, p in 0usize..=2) {
        let (f, g, e, h) = random_system(seed, n, p);
        let one = discretise(&f, &g, &e, h).unwrap();
        let two = discretise(&f, &g, &e, 2.0 * h).unwrap();
        prop_assert!(rel_close(&two.a, &(&one.a * &one.a), 1e-12));
        let b2 = &one.a * &one.b + &one.b;
        prop_assert!((&two.b - &b2).amax() <= 1e-12 * b2.amax().max(1e-300));
        let e2 = &one.a * &one.e_int + &one.e_int;
        if p > 0 {
            prop_assert!(rel_close(&two.e_int, &e2, 1e-12));
        }
    }

    /// The bound dominates the integral it bounds, and the tighter options are never looser.
    #[test]
    fn bound_dominates_integral_and_options_are_ordered(seed in any::<u64>(), n in 1usize..=5, p in 1usize..=2) {
        let (f, g, e, h) = random_system(seed, n, p);
        let exact = abs_integral(&f, &e, h, 400);
        let plain = discretise_with(&f, &g, &e, h,
            &DiscretiseOptions::default().with_majorant(Majorant::Absolute).with_subintervals(1)).unwrap();
        let metzler1 = discretise_with(&f, &g, &e, h,
            &DiscretiseOptions::default().with_subintervals(1)).unwrap();
        let default = discretise(&f, &g, &e, h).unwrap();
        let slack = 1e-9 * exact.amax();
        for k in 0..n * p {
            prop_assert!(default.e_abs[k] >= exact[k] - slack, "default {} < integral {}", default.e_abs[k], exact[k]);
            prop_assert!(default.e_abs[k] >= default.e_int[k].abs());
            // Up to the rounding inflation (64 (n + p + N) ε relative, plus as much of the largest entry).
            let infl = 1e-11;
            prop_assert!(default.e_abs[k] <= metzler1.e_abs[k] * (1.0 + infl) + infl * metzler1.e_abs.amax());
            prop_assert!(metzler1.e_abs[k] <= plain.e_abs[k] * (1.0 + infl) + infl * plain.e_abs.amax());
        }
    }

    /// The box contains the one-step disturbance for bounded harmonic disturbances, including
    /// bounds not centred at zero.
    #[test]
    fn box_contains_one_step_disturbance(seed in any::<u64>(), n in 1usize..=4, p in 1usize..=2) {
        let (f, g, e, h) = random_system(seed, n, p);
        let model = discretise(&f, &g, &e, h).unwrap();
        let mut rng = TestRng::new(seed.wrapping_add(1));
        let mut d_lo = DVector::zeros(p);
        let mut d_hi = DVector::zeros(p);
        let mut sig = Vec::new();
        for j in 0..p {
            let c = rng.uniform(-1.0, 1.0);
            let a = rng.uniform(0.1, 2.0);
            d_lo[j] = c - a;
            d_hi[j] = c + a;
            sig.push(Harmonics::random(&mut rng, c, a, 0.1, 40.0));
        }
        let (w_lo, w_hi) = model.disturbance_box(&d_lo, &d_hi).unwrap();
        // w = ∫₀ʰ e^{F(h−s)} E d(t0 + s) ds by Simpson's rule with 2000 panels.
        let t0 = rng.uniform(0.0, 10.0);
        let m = 2000;
        let ds = h / m as f64;
        let step = (&f * ds).exp();
        let mut w = DVector::zeros(n);
        let mut power = DMatrix::identity(n, n); // e^{F σ}, σ = h − s, walking s from h down to 0
        for k in 0..=m {
            let s = h - k as f64 * ds;
            let d = DVector::from_fn(p, |j, _| sig[j].eval(t0 + s));
            let wt = if k == 0 || k == m { 1.0 } else if k % 2 == 1 { 4.0 } else { 2.0 };
            w += (&power * &e * d) * (wt * ds / 3.0);
            power = &power * &step;
        }
        for i in 0..n {
            let tol = 1e-9 * (w_hi[i].abs() + w_lo[i].abs());
            prop_assert!(w_lo[i] - tol <= w[i] && w[i] <= w_hi[i] + tol, "w[{i}] = {} not in [{}, {}]", w[i], w_lo[i], w_hi[i]);
        }
    }
}

#[test]
fn bound_converges_with_subintervals_for_unit_columns() {
    // With E made of unit columns, ∫|e^{Fs}||E| = ∫|e^{Fs} E|, and the subdivided bound converges.
    let mut rng = TestRng::new(3);
    for n in 2..=5 {
        let f = random_stable(&mut rng, n, 0.5, 5.0);
        let e = DMatrix::from_fn(n, 1, |i, _| if i == 0 { 1.0 } else { 0.0 });
        let g = DVector::zeros(n);
        let exact = abs_integral(&f, &e, 0.3, 2000);
        let fine = discretise_with(
            &f,
            &g,
            &e,
            0.3,
            &DiscretiseOptions::default().with_subintervals(512),
        )
        .unwrap();
        for i in 0..n {
            assert!(fine.e_abs[i] >= exact[i] * (1.0 - 1e-9));
            assert!(
                fine.e_abs[i] <= exact[i] * 1.02 + 1e-3 * exact.amax(),
                "{} vs {}",
                fine.e_abs[i],
                exact[i]
            );
        }
    }
}

#[test]
fn stiff_gravimeter_bound_is_informative() {
    let f = dmatrix![0.0, 1.0, 0.0, 0.0; -4.0, -2.0, 0.0, 1.6; 0.0, 0.0, 0.0, 1.0; 0.0, 0.0, -4000.0, -200.0];
    let e = dmatrix![1.0, 0.0; 0.0, 0.0; 0.0, 1.0; 0.0, 0.0];
    let g = dvector![0.0, 0.0, 0.0, 4000.0];
    let h = 0.01;
    let exact = abs_integral(&f, &e, h, 2000);
    let default = discretise(&f, &g, &e, h).unwrap();
    let plain = discretise_with(
        &f,
        &g,
        &e,
        h,
        &DiscretiseOptions::default()
            .with_majorant(Majorant::Absolute)
            .with_subintervals(1),
    )
    .unwrap();
    for k in 0..8 {
        assert!(default.e_abs[k] >= exact[k] - 1e-12);
        assert!(
            default.e_abs[k] <= 1.01 * exact[k] + 1e-12,
            "entry {k}: {} vs {}",
            default.e_abs[k],
            exact[k]
        );
    }
    // The plain |F| bound grows like e^{218 s} instead of decaying: 4 times too large for β̇.
    assert!(plain.e_abs[(3, 1)] > 3.0 * default.e_abs[(3, 1)]);
}

#[test]
fn no_disturbance_channels() {
    let f = dmatrix![0.0, 1.0; -1.0, -1.0];
    let d = discretise(&f, &dvector![0.0, 1.0], &DMatrix::zeros(2, 0), 0.1).unwrap();
    assert_eq!(d.channels(), 0);
    assert_eq!(d.e_abs.shape(), (2, 0));
    let (lo, hi) = d.disturbance_box(&DVector::zeros(0), &DVector::zeros(0)).unwrap();
    assert_eq!(lo, DVector::zeros(2));
    assert_eq!(hi, DVector::zeros(2));
}

#[test]
fn errors() {
    let f = dmatrix![0.0, 1.0; -1.0, -1.0];
    let g = dvector![0.0, 1.0];
    let e = dmatrix![1.0; 0.0];
    assert_eq!(
        discretise(
            &DMatrix::zeros(0, 0),
            &DVector::zeros(0),
            &DMatrix::zeros(0, 0),
            0.1
        ),
        Err(DiscretiseError::Empty)
    );
    assert!(matches!(
        discretise(&DMatrix::zeros(2, 3), &g, &e, 0.1),
        Err(DiscretiseError::Shape { what: "F", .. })
    ));
    assert!(matches!(
        discretise(&f, &dvector![1.0], &e, 0.1),
        Err(DiscretiseError::Shape { what: "G", .. })
    ));
    assert!(matches!(
        discretise(&f, &g, &dmatrix![1.0], 0.1),
        Err(DiscretiseError::Shape { what: "E", .. })
    ));
    let mut bad = f.clone();
    bad[(0, 1)] = f64::NAN;
    assert_eq!(
        discretise(&bad, &g, &e, 0.1),
        Err(DiscretiseError::NonFinite { what: "F" })
    );
    assert_eq!(
        discretise(&f, &dvector![f64::INFINITY, 0.0], &e, 0.1),
        Err(DiscretiseError::NonFinite { what: "G" })
    );
    assert_eq!(
        discretise(&f, &g, &dmatrix![f64::NAN; 0.0], 0.1),
        Err(DiscretiseError::NonFinite { what: "E" })
    );
    for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            discretise(&f, &g, &e, h),
            Err(DiscretiseError::BadStep(_))
        ));
    }
    assert!(matches!(
        discretise(&f, &g, &e, 1e6),
        Err(DiscretiseError::StepTooLarge { .. })
    ));
    assert!(matches!(
        discretise(&(f.clone() * 1e300), &g, &e, 1.0),
        Err(DiscretiseError::StepTooLarge { .. })
    ));
    assert_eq!(
        discretise_with(
            &f,
            &g,
            &e,
            0.1,
            &DiscretiseOptions::default().with_subintervals(0)
        ),
        Err(DiscretiseError::NoSubintervals)
    );
    let d = discretise(&f, &g, &e, 0.1).unwrap();
    assert!(matches!(
        d.disturbance_box(&dvector![1.0], &dvector![0.0]),
        Err(DiscretiseError::EmptyBound { index: 0, .. })
    ));
    assert!(matches!(
        d.disturbance_box(&dvector![0.0, 0.0], &dvector![1.0]),
        Err(DiscretiseError::Shape { what: "d_lo", .. })
    ));
    assert!(matches!(
        d.disturbance_box(&dvector![f64::NAN], &dvector![1.0]),
        Err(DiscretiseError::NonFinite { what: "d_lo" })
    ));
}
