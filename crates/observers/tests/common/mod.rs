//! Shared helpers of the integration tests: a named deterministic RNG, random plants, a fine
//! reference integrator, and the closed-loop harness of the bounding observers (random scenarios,
//! containment of the true state, consistency of the measurements).

#![allow(dead_code)]

use dyndiag_observers::{BoundingObserver, Consistency, Discrete, discretise};
use dyndiag_rng::SplitMix64;
use nalgebra::{DMatrix, DVector, RowDVector, dmatrix, dvector};
use proptest::prelude::*;

/// The scenarios' random draws: the workspace's SplitMix64 ([`SplitMix64`]), so that every scenario
/// is reproducible from its seed on any platform, with the ranges, integers and matrices they need.
pub struct TestRng(SplitMix64);

impl TestRng {
    pub fn new(seed: u64) -> Self {
        TestRng(SplitMix64(seed))
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        self.0.uniform()
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform integer in lo..=hi.
    pub fn int(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next_u64() % (hi - lo + 1) as u64) as usize
    }

    pub fn matrix(&mut self, r: usize, c: usize, lo: f64, hi: f64) -> DMatrix<f64> {
        DMatrix::from_fn(r, c, |_, _| self.uniform(lo, hi))
    }

    pub fn vector(&mut self, n: usize, lo: f64, hi: f64) -> DVector<f64> {
        DVector::from_fn(n, |_, _| self.uniform(lo, hi))
    }

    pub fn row(&mut self, n: usize, lo: f64, hi: f64) -> RowDVector<f64> {
        RowDVector::from_fn(n, |_, _| self.uniform(lo, hi))
    }
}

/// `cond₂` by SVD.
pub fn cond(m: &DMatrix<f64>) -> f64 {
    let s = m.clone().svd(false, false).singular_values;
    s.max() / s.min()
}

/// A random stable n × n matrix `S D S⁻¹` with `cond(S) ≤ 30`, eigenvalues with real parts in
/// `[-re_max, -re_min]`, some in complex pairs (imaginary parts in [0.3, 2]).
pub fn random_stable(rng: &mut TestRng, n: usize, re_min: f64, re_max: f64) -> DMatrix<f64> {
    let s = loop {
        let s = rng.matrix(n, n, -1.0, 1.0) + DMatrix::identity(n, n) * 0.5;
        if cond(&s) < 30.0 {
            break s;
        }
    };
    let mut d = DMatrix::zeros(n, n);
    let mut i = 0;
    while i < n {
        if i + 1 < n && rng.unit() < 0.4 {
            let a = -rng.uniform(re_min, re_max);
            let b = rng.uniform(0.3, 2.0);
            d[(i, i)] = a;
            d[(i + 1, i + 1)] = a;
            d[(i, i + 1)] = b;
            d[(i + 1, i)] = -b;
            i += 2;
        } else {
            d[(i, i)] = -rng.uniform(re_min, re_max);
            i += 1;
        }
    }
    &s * d * s.try_inverse().unwrap()
}

/// A sum of harmonics `c + Σ a_q sin(ω_q t + φ_q)` with `Σ a_q = amplitude`, so that
/// `|d(t) − c| ≤ amplitude` and the bound is approached.
#[derive(Clone, Debug)]
pub struct Harmonics {
    pub offset: f64,
    pub terms: Vec<(f64, f64, f64)>,
}

impl Harmonics {
    pub fn random(rng: &mut TestRng, offset: f64, amplitude: f64, w_lo: f64, w_hi: f64) -> Self {
        let k = rng.int(1, 3);
        let weights: Vec<f64> = (0..k).map(|_| rng.uniform(0.2, 1.0)).collect();
        let total: f64 = weights.iter().sum();
        let terms = weights
            .iter()
            .map(|w| {
                (
                    amplitude * w / total,
                    rng.uniform(w_lo, w_hi),
                    rng.uniform(0.0, std::f64::consts::TAU),
                )
            })
            .collect();
        Harmonics { offset, terms }
    }

    pub fn eval(&self, t: f64) -> f64 {
        self.offset
            + self
                .terms
                .iter()
                .map(|&(a, w, p)| a * (w * t + p).sin())
                .sum::<f64>()
    }
}

/// The true plant `ẋ = F x + G u + E d(t)`, integrated by classical RK4 with a fixed sub-step
/// (allocation-free, on plain slices).
pub struct TruePlant {
    pub n: usize,
    pub f: Vec<f64>,
    pub g: Vec<f64>,
    pub e: Vec<f64>,
    pub p: usize,
    pub d: Vec<Harmonics>,
    pub x: Vec<f64>,
    pub t: f64,
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
    dv: Vec<f64>,
}

impl TruePlant {
    pub fn new(
        f: &DMatrix<f64>,
        g: &DVector<f64>,
        e: &DMatrix<f64>,
        d: Vec<Harmonics>,
        x0: &DVector<f64>,
    ) -> Self {
        let n = f.nrows();
        let p = e.ncols();
        TruePlant {
            n,
            f: (0..n * n).map(|k| f[(k / n, k % n)]).collect(),
            g: g.iter().copied().collect(),
            e: (0..n * p).map(|k| e[(k / p, k % p)]).collect(),
            p,
            d,
            x: x0.iter().copied().collect(),
            t: 0.0,
            k: [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            tmp: vec![0.0; n],
            dv: vec![0.0; p],
        }
    }

    fn rhs(&mut self, t: f64, x_is_tmp: bool, u: f64, out: usize) {
        for j in 0..self.p {
            self.dv[j] = self.d[j].eval(t);
        }
        let n = self.n;
        for i in 0..n {
            let mut s = self.g[i] * u;
            for j in 0..n {
                let xj = if x_is_tmp { self.tmp[j] } else { self.x[j] };
                s += self.f[i * n + j] * xj;
            }
            for j in 0..self.p {
                s += self.e[i * self.p + j] * self.dv[j];
            }
            self.k[out][i] = s;
        }
    }

    /// Advance by `h` with `sub` RK4 steps, `u` held constant.
    pub fn advance(&mut self, h: f64, sub: usize, u: f64) {
        let dt = h / sub as f64;
        let n = self.n;
        for _ in 0..sub {
            let t = self.t;
            self.rhs(t, false, u, 0);
            for i in 0..n {
                self.tmp[i] = self.x[i] + 0.5 * dt * self.k[0][i];
            }
            self.rhs(t + 0.5 * dt, true, u, 1);
            for i in 0..n {
                self.tmp[i] = self.x[i] + 0.5 * dt * self.k[1][i];
            }
            self.rhs(t + 0.5 * dt, true, u, 2);
            for i in 0..n {
                self.tmp[i] = self.x[i] + dt * self.k[2][i];
            }
            self.rhs(t + dt, true, u, 3);
            for i in 0..n {
                self.x[i] +=
                    dt / 6.0 * (self.k[0][i] + 2.0 * self.k[1][i] + 2.0 * self.k[2][i] + self.k[3][i]);
            }
            self.t += dt;
        }
    }

    pub fn state(&self) -> DVector<f64> {
        DVector::from_column_slice(&self.x)
    }
}

/// Simpson's rule for `∫₀ʰ |e^{Fs} E| ds` with `m` (even) panels, elementwise.
pub fn abs_integral(f: &DMatrix<f64>, e: &DMatrix<f64>, h: f64, m: usize) -> DMatrix<f64> {
    let step = (f * (h / m as f64)).exp();
    let mut power = DMatrix::identity(f.nrows(), f.nrows());
    let mut acc = DMatrix::zeros(e.nrows(), e.ncols());
    for k in 0..=m {
        let w = if k == 0 || k == m {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        acc += (&power * e).abs() * w;
        power = &power * &step;
    }
    acc * (h / m as f64 / 3.0)
}

/// One random scenario for a bounding observer: plant, bounds, observer design, and the data to
/// simulate it. `P` is the type of the design poles.
pub struct Scenario<P> {
    pub f: DMatrix<f64>,
    pub g: DVector<f64>,
    pub e: DMatrix<f64>,
    pub h_out: RowDVector<f64>,
    pub step: f64,
    pub poles: Vec<P>,
    pub d: Vec<Harmonics>,
    pub d_lo: DVector<f64>,
    pub d_hi: DVector<f64>,
    pub v: f64,
    pub x_lo0: DVector<f64>,
    pub x_hi0: DVector<f64>,
}

impl<P> Scenario<P> {
    /// The scenario of `seed` with n states and p disturbance channels: a random stable plant,
    /// real, distinct, negative observer poles with gaps of at least 0.4, harmonic disturbances
    /// (half of them with bounds not centred at zero), a noise bound and an initial box.
    /// `poles` turns the real poles into the design poles; it runs right after they are drawn
    /// and may draw from the generator itself.
    pub fn random(
        seed: u64,
        n: usize,
        p: usize,
        poles: impl FnOnce(&mut TestRng, Vec<f64>) -> Vec<P>,
    ) -> Self {
        let mut rng = TestRng::new(seed);
        let f = random_stable(&mut rng, n, 0.2, 3.0);
        let g = rng.vector(n, -1.0, 1.0);
        let e = rng.matrix(n, p, -1.0, 1.0);
        let h_out = rng.row(n, -1.0, 1.0) + RowDVector::from_fn(n, |_, j| if j == 0 { 1.0 } else { 0.0 });
        let step = rng.uniform(0.05, 0.2);
        let mut real = Vec::with_capacity(n);
        let mut lam = -rng.uniform(0.6, 1.2);
        for _ in 0..n {
            real.push(lam);
            lam -= rng.uniform(0.4, 1.0);
        }
        let poles = poles(&mut rng, real);
        let mut d = Vec::with_capacity(p);
        let mut d_lo = DVector::zeros(p);
        let mut d_hi = DVector::zeros(p);
        for j in 0..p {
            let amp = rng.uniform(0.05, 1.0);
            let offset = if rng.unit() < 0.5 {
                0.0
            } else {
                rng.uniform(-0.5, 0.5)
            };
            d.push(Harmonics::random(
                &mut rng,
                offset,
                amp,
                0.3,
                2.0 * std::f64::consts::PI / (4.0 * step),
            ));
            d_lo[j] = offset - amp;
            d_hi[j] = offset + amp;
        }
        let v = rng.uniform(0.001, 0.1);
        let centre = rng.vector(n, -1.0, 1.0);
        let radius = rng.vector(n, 0.5, 2.0);
        Scenario {
            f,
            g,
            e,
            h_out,
            step,
            poles,
            d,
            d_lo,
            d_hi,
            v,
            x_lo0: &centre - &radius,
            x_hi0: &centre + &radius,
        }
    }

    /// The sampled plant.
    pub fn model(&self) -> Discrete {
        discretise(&self.f, &self.g, &self.e, self.step).unwrap()
    }
}

/// Fails unless `lo[i] ≤ values[i] ≤ hi[i]` for every i; the message starts with `context()` and
/// names the component as `{name}[i]`.
pub fn check_contained(
    name: &str,
    values: &DVector<f64>,
    (lo, hi): (&DVector<f64>, &DVector<f64>),
    context: impl Fn() -> String,
) -> Result<(), TestCaseError> {
    for i in 0..values.nrows() {
        prop_assert!(
            lo[i] <= values[i] && values[i] <= hi[i],
            "{}: {name}[{i}] = {} outside [{}, {}]",
            context(),
            values[i],
            lo[i],
            hi[i]
        );
    }
    Ok(())
}

/// The closed loop of a bounding observer and the true plant for `steps` samples of period `h`.
/// At sample k, `sample(k, obs, x_k)` (run on the bounds of `x_k`, before the measurement is
/// used) makes its checks and returns the input and the measurement `(u_k, y_k)`; the observer
/// processes them, `verdict(k, y_k, c_k)` checks its verdict, and the plant advances by `h` with
/// `sub` RK4 sub-steps, `u_k` held.
pub fn simulate<O: BoundingObserver>(
    obs: &mut O,
    plant: &mut TruePlant,
    h: f64,
    sub: usize,
    steps: usize,
    mut sample: impl FnMut(usize, &O, &DVector<f64>) -> Result<(f64, f64), TestCaseError>,
    mut verdict: impl FnMut(usize, f64, Consistency) -> Result<(), TestCaseError>,
) -> Result<(), TestCaseError> {
    for k in 0..steps {
        let x = plant.state();
        let (u, y) = sample(k, obs, &x)?;
        let c = obs.step(u, y).unwrap();
        verdict(k, y, c)?;
        plant.advance(h, sub, u);
    }
    Ok(())
}

/// The closed loop of [`simulate`] with no checks: `io(k, x_k)` returns `(u_k, y_k)`. Returns the
/// first sample whose measurement was inconsistent, if any.
pub fn first_inconsistent<O: BoundingObserver>(
    obs: &mut O,
    plant: &mut TruePlant,
    h: f64,
    sub: usize,
    steps: usize,
    mut io: impl FnMut(usize, &DVector<f64>) -> (f64, f64),
) -> Option<usize> {
    let mut first = None;
    simulate(
        obs,
        plant,
        h,
        sub,
        steps,
        |k, _, x| Ok(io(k, x)),
        |k, _, c| {
            if !c.consistent && first.is_none() {
                first = Some(k);
            }
            Ok(())
        },
    )
    .unwrap();
    first
}

/// Runs an observer designed for the scenario of `seed` (and reset to its initial box by the
/// caller) for `steps` samples: the initial state is drawn in the box (generator `seed ^ 0x5eed`),
/// the noise uniformly in `±V` and the input in `±1`, and the plant is integrated by RK4 with 40
/// sub-steps per sample. At every sample the true state must lie in the box, `extra(k, obs, x_k)`
/// must pass and the measurement must be consistent; at the end the observer's record must be
/// consistent. Fails with the seed in the message.
pub fn run_scenario<P, O: BoundingObserver>(
    sc: &Scenario<P>,
    obs: &mut O,
    seed: u64,
    steps: usize,
    mut extra: impl FnMut(usize, &O, &DVector<f64>) -> Result<(), TestCaseError>,
) -> Result<(), TestCaseError> {
    let (n, p) = (sc.f.nrows(), sc.e.ncols());
    let mut rng = TestRng::new(seed ^ 0x5eed);
    let x0 = DVector::from_fn(n, |i, _| rng.uniform(sc.x_lo0[i], sc.x_hi0[i]));
    let mut plant = TruePlant::new(&sc.f, &sc.g, &sc.e, sc.d.clone(), &x0);
    simulate(
        obs,
        &mut plant,
        sc.step,
        40,
        steps,
        |k, obs, x| {
            check_contained("x", x, obs.bounds(), || {
                format!("seed {seed} (n={n}, p={p}) step {k}")
            })?;
            extra(k, obs, x)?;
            let v = rng.uniform(-sc.v, sc.v);
            let y = (&sc.h_out * x)[0] + v;
            let u = rng.uniform(-1.0, 1.0);
            Ok((u, y))
        },
        |k, y, c| {
            prop_assert!(
                c.consistent,
                "seed {seed} step {k}: y = {y} outside [{}, {}]",
                c.y_lo,
                c.y_hi
            );
            Ok(())
        },
    )?;
    prop_assert!(obs.consistent());
    Ok(())
}

/// The adversarial scalar cases of the bounding observers: for each `(a, λ, h, D, V)`, the plant
/// `ẋ = −a x + d` sampled at `h` with `d` at its upper bound `D`, measured as `y = x − V` (the
/// noise at its lower bound), and the state at the top of its box `[−1, D / a]`, at the
/// equilibrium `D / a` (so the truth is the exact, constant solution). `design(model, H, λ, D, V)`
/// builds the observer for pole `λ`, disturbance bounds `±D` and noise bound `V`. For 500 steps
/// the upper bound must contain the state and exceed it by at most `10⁻¹²` relative, and every
/// measurement must be consistent with `y_lo ≤ y`.
pub fn check_tight_scalar<O: BoundingObserver>(
    design: impl Fn(&Discrete, &RowDVector<f64>, f64, f64, f64) -> O,
) {
    for &(a, lam, step, d, v) in &[
        (1.0, -3.0, 0.1, 0.5, 0.01),
        (0.3, -2.0, 0.05, 2.0, 0.1),
        (2.0, -7.0, 0.2, 0.1, 0.0),
    ] {
        let model = discretise(&dmatrix![-a], &dvector![0.0], &dmatrix![1.0], step).unwrap();
        let h = RowDVector::from_row_slice(&[1.0]);
        let mut obs = design(&model, &h, lam, d, v);
        let x_eq = d / a;
        obs.reset(&dvector![-1.0], &dvector![x_eq]).unwrap();
        for k in 0..500 {
            let hi = obs.bounds().1[0];
            assert!(x_eq <= hi, "step {k}: {x_eq} above {hi}");
            assert!(
                hi - x_eq <= 1e-12 * x_eq,
                "step {k}: bound {hi} not tight at {x_eq}"
            );
            let c = obs.step(0.0, x_eq - v).unwrap();
            assert!(c.consistent && c.y_lo <= x_eq - v);
        }
    }
}
