//! A stochastic bank: one steady-state Kalman filter per hypothesis on the plant augmented with a
//! generic model of the disturbances (a band-pass random process per channel) and of the coloured
//! measurement noise, decided by likelihoods.
//!
//! # The model every filter assumes
//! Plant `ẋ = F_i x + G u + E d`, `y = H x + v` under hypothesis `i`, with
//! - every disturbance channel `d_c` the output of a resonator driven by white noise,
//!   `d̈_c + 2ζω₀ ḋ_c + ω₀² d_c = ξ_c`, whose half-power band `[ω₀·(…), …]` is the band of periods
//!   `[T_short, T_long]` given by the bank (`ω_lo = 2π/T_long`, `ω_hi = 2π/T_short`,
//!   `ω₀ = √(ω_lo ω_hi)`, `2ζω₀ = ω_hi − ω_lo`). Its intensity makes the variance of `d_c` equal to
//!   the power of the channel's harmonics, `Σ a²/2`, at the run's disturbance level. The filter
//!   therefore knows the disturbances' power and a band, **not** their frequencies or phases;
//! - `v` the plant file's first-order Gauss–Markov noise (`v_{k+1} = a v_k + σ√(1−a²) e_k`,
//!   `a = e^{−2π·bandwidth·h}`), as a state, plus a small white measurement error
//!   `(σ/10)²` that keeps the filter regular.
//!
//! The continuous part is sampled exactly (ZOH input, Van Loan noise covariance).

use dyndiag_observers::{KalmanError, KalmanFilter, KalmanPredictor, PointObserver, van_loan};
use dyndiag_plant::Plant;
use nalgebra::{DMatrix, DVector};

use crate::scenario::{Hypothesis, Offsets};

/// The sampled augmented model of one hypothesis.
#[derive(Clone, Debug)]
pub struct AugmentedModel {
    /// `x_{k+1} = A x_k + B u_k + w_k`.
    pub a: DMatrix<f64>,
    /// Input matrix, one column per input.
    pub b: DMatrix<f64>,
    /// Output matrix, one row per output (`y = H x + v`, each output's coloured noise a state).
    pub c: DMatrix<f64>,
    /// Covariance of `w_k`.
    pub q: DMatrix<f64>,
    /// Covariance of the white measurement error (diagonal, one entry per output).
    pub r: DMatrix<f64>,
    /// Prior covariance of the initial augmented state.
    pub p0: DMatrix<f64>,
    /// Prior mean of the initial augmented state.
    pub x0: DVector<f64>,
    /// Dimension of the plant's own state (the first entries of the augmented state).
    pub n_plant: usize,
}

/// What the filters assume about the disturbances.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DisturbanceModel {
    /// Every channel a band-pass random process: `order` resonators in cascade whose half-power band
    /// is the band of periods `[T_short, T_long]`, with the power of the channel's harmonics. Knows
    /// the power and a band, not the frequencies.
    Band {
        /// `[T_short, T_long]`, seconds.
        band: [f64; 2],
        /// Resonators per channel (≥ 1).
        order: usize,
    },
    /// Every harmonic of the plant file a sinusoid of known frequency and unknown phase, its
    /// amplitude a priori of the file's size (prior variance `a²/2` per component), allowed to drift
    /// (white noise of relative intensity `drift`, per second) so that small errors of frequency and
    /// amplitude are tolerated.
    Harmonics {
        /// Relative drift intensity.
        drift: f64,
    },
}

/// The resonator `(ω₀, ζ)` whose half-power band is the band of periods `[t_short, t_long]`.
pub fn band_resonator(t_short: f64, t_long: f64) -> (f64, f64) {
    let tau = std::f64::consts::TAU;
    let (w_lo, w_hi) = (tau / t_long, tau / t_short);
    let w0 = (w_lo * w_hi).sqrt();
    (w0, (w_hi - w_lo) / (2.0 * w0))
}

/// The solution `P` of `G P + P Gᵀ + Q = 0` (G Hurwitz) by the Kronecker form. `O(n⁶)`: for the
/// small generators only.
fn lyapunov(g: &DMatrix<f64>, q: &DMatrix<f64>) -> DMatrix<f64> {
    let n = g.nrows();
    let id = DMatrix::<f64>::identity(n, n);
    let k = g.kronecker(&id) + id.kronecker(g);
    let rhs = DVector::from_iterator(n * n, q.iter().map(|x| -x));
    let sol = k.lu().solve(&rhs).unwrap_or_else(|| DVector::zeros(n * n));
    DMatrix::from_column_slice(n, n, sol.as_slice())
}

/// One disturbance channel's generator: dynamics, the states whose sum is `d`, white-noise intensity
/// and stationary (prior) covariance.
struct Generator {
    g: DMatrix<f64>,
    outs: Vec<usize>,
    qc: DMatrix<f64>,
    p0: DMatrix<f64>,
}

fn generator(model: &DisturbanceModel, d: &dyndiag_plant::Disturbance, scale: f64) -> Generator {
    let tau = std::f64::consts::TAU;
    match *model {
        DisturbanceModel::Band { band, order } => {
            let order = order.max(1);
            let per = 2 * order;
            let (w0, zeta) = band_resonator(band[0], band[1]);
            let mut g = DMatrix::zeros(per, per);
            for st in 0..order {
                let s = 2 * st;
                g[(s, s + 1)] = 1.0;
                g[(s + 1, s)] = -w0 * w0;
                g[(s + 1, s + 1)] = -2.0 * zeta * w0;
                if st > 0 {
                    g[(s + 1, s - 2)] = w0 * w0;
                }
            }
            let mut unit = DMatrix::zeros(per, per);
            unit[(1, 1)] = 1.0;
            let p_unit = lyapunov(&g, &unit);
            let power: f64 = d
                .harmonics
                .iter()
                .map(|h| 0.5 * h.amplitude * h.amplitude)
                .sum::<f64>()
                * scale
                * scale;
            let var = p_unit[(per - 2, per - 2)];
            let gain = if var > 0.0 { power / var } else { 0.0 };
            Generator {
                g,
                outs: vec![per - 2],
                qc: unit * gain,
                p0: p_unit * gain,
            }
        }
        DisturbanceModel::Harmonics { drift } => {
            let nh = d.harmonics.len();
            let dim = (2 * nh).max(1);
            let mut g = DMatrix::zeros(dim, dim);
            let mut qc = DMatrix::zeros(dim, dim);
            let mut p0 = DMatrix::zeros(dim, dim);
            for (k, hm) in d.harmonics.iter().enumerate() {
                let (s, w) = (2 * k, tau * hm.frequency);
                g[(s, s + 1)] = w;
                g[(s + 1, s)] = -w;
                let var = 0.5 * (hm.amplitude * scale).powi(2);
                p0[(s, s)] = var;
                p0[(s + 1, s + 1)] = var;
                qc[(s, s)] = drift * var;
                qc[(s + 1, s + 1)] = drift * var;
            }
            Generator {
                g,
                outs: (0..nh).map(|k| 2 * k).collect(),
                qc,
                p0,
            }
        }
    }
}

/// The dimension of the augmented models of [`augmented_model`]: the plant's states, every channel's
/// generator (two states per harmonic for [`DisturbanceModel::Harmonics`], at least one; two per
/// resonator for [`DisturbanceModel::Band`]) and the coloured noise. Computed without building them
/// (for memory estimates).
pub fn augmented_dim(plant: &Plant, model: &DisturbanceModel) -> usize {
    let generators: usize = plant
        .disturbances
        .iter()
        .map(|d| match *model {
            DisturbanceModel::Band { order, .. } => 2 * order.max(1),
            DisturbanceModel::Harmonics { .. } => (2 * d.harmonics.len()).max(1),
        })
        .sum();
    plant.n() + generators + plant.q()
}

/// Build hypothesis `hy`'s augmented model (module doc) for disturbance level `scale`.
/// Complexity `O(N³)` for the augmented dimension `N`.
pub fn augmented_model(
    plant: &Plant,
    hy: &Hypothesis,
    model: &DisturbanceModel,
    scale: f64,
) -> Result<AugmentedModel, KalmanError> {
    let h = plant.simulation.sample_time;
    let n = hy.lti.f.nrows();
    let (p, outputs) = (hy.lti.g.ncols(), hy.lti.h.nrows());
    let gens: Vec<Generator> = plant
        .disturbances
        .iter()
        .map(|d| generator(model, d, scale))
        .collect();
    let nc = n + gens.iter().map(|g| g.g.nrows()).sum::<usize>();
    let mut f = DMatrix::zeros(nc, nc);
    f.view_mut((0, 0), (n, n)).copy_from(&hy.lti.f);
    let mut qc = DMatrix::zeros(nc, nc);
    let mut p0c = DMatrix::zeros(nc, nc);
    let mut s = n;
    for (c, gen_c) in gens.iter().enumerate() {
        let dim = gen_c.g.nrows();
        let outs: Vec<usize> = gen_c.outs.iter().map(|o| s + o).collect();
        for r in 0..n {
            for &o in &outs {
                f[(r, o)] = hy.lti.e[(r, c)];
            }
        }
        f.view_mut((s, s), (dim, dim)).copy_from(&gen_c.g);
        qc.view_mut((s, s), (dim, dim)).copy_from(&gen_c.qc);
        p0c.view_mut((s, s), (dim, dim)).copy_from(&gen_c.p0);
        s += dim;
    }
    // Initial plant state: uniform in the box.
    for i in 0..n {
        let w = plant.initial.hi[i] - plant.initial.lo[i];
        p0c[(i, i)] = w * w / 12.0;
    }
    let (phi, qd, b_in) = if plant.dt().is_some() {
        // A discrete-time plant: x_{k+1} = A x_k + B u_k + E w_k with w_k the generators' outputs
        // at t_k; only the generators (continuous processes) are discretised.
        let ng = nc - n;
        let (phig, qdg) = van_loan(
            &f.view((n, n), (ng, ng)).into_owned(),
            &qc.view((n, n), (ng, ng)).into_owned(),
            h,
        )?;
        let mut phi = f.clone();
        phi.view_mut((n, n), (ng, ng)).copy_from(&phig);
        let mut qd = DMatrix::zeros(nc, nc);
        qd.view_mut((n, n), (ng, ng)).copy_from(&qdg);
        let mut b_in = DMatrix::zeros(nc, p);
        b_in.view_mut((0, 0), (n, p)).copy_from(&hy.lti.g);
        (phi, qd, b_in)
    } else {
        let (phi, qd) = van_loan(&f, &qc, h)?;
        // ZOH input columns: the top-right block of exp([[F, G], [0, 0]] h).
        let mut fg = DMatrix::zeros(nc + p, nc + p);
        fg.view_mut((0, 0), (nc, nc)).copy_from(&f);
        for r in 0..n {
            for j in 0..p {
                fg[(r, nc + j)] = hy.lti.g[(r, j)];
            }
        }
        let eg = (fg * h).exp();
        (phi, qd, eg.view((0, nc), (nc, p)).into_owned())
    };
    // one coloured-noise state per output
    let big = nc + outputs;
    let mut a = DMatrix::zeros(big, big);
    a.view_mut((0, 0), (nc, nc)).copy_from(&phi);
    let mut q = DMatrix::zeros(big, big);
    q.view_mut((0, 0), (nc, nc)).copy_from(&qd);
    let mut p0 = DMatrix::zeros(big, big);
    p0.view_mut((0, 0), (nc, nc)).copy_from(&p0c);
    let mut b = DMatrix::zeros(big, p);
    b.view_mut((0, 0), (nc, p)).copy_from(&b_in);
    let mut c = DMatrix::zeros(outputs, big);
    let mut r = DMatrix::zeros(outputs, outputs);
    for (o, noise) in plant.noise.iter().enumerate().take(outputs) {
        let s = nc + o;
        let an = noise.correlation(h);
        a[(s, s)] = an;
        q[(s, s)] = noise.sigma * noise.sigma * (1.0 - an * an);
        p0[(s, s)] = noise.sigma * noise.sigma;
        for col in 0..n {
            c[(o, col)] = hy.lti.h[(o, col)];
        }
        c[(o, s)] = 1.0;
        let floor = 0.1 * noise.sigma.max(f64::MIN_POSITIVE.sqrt());
        r[(o, o)] = floor * floor;
    }
    let mut x0 = DVector::zeros(big);
    x0.rows_mut(0, n).copy_from(&plant.initial.centre());
    Ok(AugmentedModel {
        a,
        b,
        c,
        q,
        r,
        p0,
        x0,
        n_plant: n,
    })
}

/// The filters of a stochastic bank, one per hypothesis.
#[derive(Clone, Debug)]
pub struct KalmanBank {
    /// The augmented models.
    pub models: Vec<AugmentedModel>,
    /// The filters of a plant of one input and one output, time-varying from the prior, estimates
    /// at the prior mean (empty for a plant of several).
    pub filters: Vec<KalmanFilter>,
    /// The predictors of a plant of several inputs or outputs, likewise (empty for one of each).
    pub predictors: Vec<KalmanPredictor>,
    /// Per hypothesis, its additive offsets (which the predictors' callers take out: see
    /// [`run_posterior_channels`]).
    pub offsets: Vec<Offsets>,
}

impl KalmanBank {
    /// Design one filter per hypothesis (time-varying gains for at most `samples` steps).
    pub fn design(
        plant: &Plant,
        hyps: &[Hypothesis],
        model: &DisturbanceModel,
        scale: f64,
        samples: usize,
    ) -> Result<KalmanBank, (usize, KalmanError)> {
        let mut models = Vec::new();
        let mut filters = Vec::new();
        let mut predictors = Vec::new();
        for (i, hy) in hyps.iter().enumerate() {
            let m = augmented_model(plant, hy, model, scale).map_err(|e| (i, e))?;
            if !plant.is_siso() {
                let mut f = KalmanPredictor::with_prior(&m.a, &m.b, &m.c, &m.q, &m.r, &m.p0, samples)
                    .map_err(|e| (i, e))?;
                let _ = f.reset(&m.x0);
                predictors.push(f);
                models.push(m);
                continue;
            }
            let (b, c) = (m.b.column(0).into_owned(), m.c.row(0).into_owned());
            let mut f = KalmanFilter::with_prior(&m.a, &b, &c, &m.q, m.r[(0, 0)], &m.p0, samples)
                .map_err(|e| (i, e))?;
            let _ = f.reset(&m.x0);
            // an additive fault: the filter of its hypothesis takes it out (the measurement offset
            // with the feed-through of the input offset, as `BankDesign::offsets`)
            let off = hy.offsets;
            let f = if off.is_zero() {
                f
            } else {
                f.with_offsets(off.input, off.output + hy.lti.d00() * off.input)
            };
            models.push(m);
            filters.push(f);
        }
        Ok(KalmanBank {
            models,
            filters,
            predictors,
            offsets: hyps.iter().map(|h| h.offsets).collect(),
        })
    }
}

/// Settings of the windowed GLR decision ([`run_glr`]), in samples.
#[derive(Clone, Copy, Debug)]
pub struct GlrSettings {
    /// Log-likelihood-ratio threshold (nats) of a switch.
    pub threshold: f64,
    /// Samples of the window of change times.
    pub window: usize,
    /// Samples between two candidate change times.
    pub restart_every: usize,
    /// Samples before the first decision.
    pub guard: usize,
    /// Samples between decisions.
    pub every: usize,
}

/// The windowed generalised-likelihood-ratio decision with interaction (Willsky–Jones).
///
/// Until the guard ends every hypothesis's filter runs alone and the first accepted hypothesis is the
/// one with the largest log-likelihood over the second half of the guard. From then on only the
/// accepted hypothesis `a` has a running filter, and for every other hypothesis `j` there are
/// `window / restart_every` *challengers*: filters of model `j` restarted from the accepted filter's
/// estimate every `window` samples, staggered by `restart_every` — one per candidate change time on
/// a grid over the last `window` samples. A challenger's score is `Σ log p_j(r_j) − log p_a(r_a)`
/// since its restart: the log-likelihood ratio of "the state changed to `j` at the challenger's
/// start" against "still `a`". When a score exceeds `threshold`, `j` becomes the accepted
/// hypothesis, its filter continues from that challenger's estimate, and every challenger restarts
/// from it. The decided state at each instant is the accepted hypothesis (never undetermined).
///
/// The interaction is the restart: a hypothesis is tested as a *change* from the accepted state's
/// estimate, so the filter of a wrong hypothesis cannot slowly absorb the fault into its disturbance
/// estimate and become as likely as the true one — the weakness of independent filters.
///
/// Returns the decisions `(k, accepted)` and the accepted hypothesis per sample (`None` before the
/// guard).
///
/// Complexity: `O(samples · (1 + (hypotheses − 1) · window / restart_every) · N²)`.
///
/// Reference: A. S. Willsky and H. L. Jones, "A generalized likelihood ratio approach to the detection
/// and estimation of jumps in linear systems", IEEE TAC 21 (1976) 108–112.
pub fn run_glr(
    bank: &KalmanBank,
    u: &[f64],
    y: &[f64],
    s: &GlrSettings,
) -> (Vec<(usize, usize)>, Vec<Option<usize>>) {
    glr_core(
        bank.filters.clone(),
        y.len(),
        s,
        filter_score(u, y),
        KalmanFilter::copy_estimate_from,
    )
}

/// [`run_glr`] of a bank of a plant of several inputs or outputs (its [`KalmanBank::predictors`])
/// over a multi-channel trajectory (`u`, `y` sample after sample, `p` and `q` values a sample,
/// `D u` taken out): each hypothesis's predictor takes the sample with its additive offsets (as in
/// [`run_posterior_channels`]) and scores its innovation by the exact likelihood; the rule as in
/// [`run_glr`]. Complexity: as [`run_glr`], `N² + q³` a filter step.
pub fn run_glr_channels(
    bank: &KalmanBank,
    (u, y): (&[f64], &[f64]),
    (p, q): (usize, usize),
    s: &GlrSettings,
) -> (Vec<(usize, usize)>, Vec<Option<usize>>) {
    let samples = y.len().checked_div(q).unwrap_or(0);
    glr_core(
        bank.predictors.clone(),
        samples,
        s,
        channel_score(bank, (u, y), (p, q)),
        KalmanPredictor::copy_estimate_from,
    )
}

/// The score of one step of a one-output filter at sample `k`: the log-likelihood of its
/// innovation (that of an infinite one if it refuses the sample).
fn filter_score<'a>(u: &'a [f64], y: &'a [f64]) -> impl Fn(&mut KalmanFilter, usize, usize) -> f64 + 'a {
    move |f, _, k| {
        let r = f.step(u[k], y[k]).unwrap_or(f64::INFINITY);
        f.log_likelihood(r)
    }
}

/// The score of one step of a predictor of hypothesis `i` at sample `k` of a multi-channel run:
/// the log-likelihood of its innovation, `−∞` if it refuses the sample.
fn channel_score<'a>(
    bank: &'a KalmanBank,
    (u, y): (&'a [f64], &'a [f64]),
    (p, q): (usize, usize),
) -> impl FnMut(&mut KalmanPredictor, usize, usize) -> f64 + 'a {
    let (mut ub, mut yb, mut r) = (vec![0.0; p], vec![0.0; q], vec![0.0; q]);
    move |f, i, k| {
        let sample = (&u[k * p..(k + 1) * p], &y[k * q..(k + 1) * q]);
        crate::bank::seen_channels(&bank.offsets, i, sample, &mut ub, &mut yb);
        match f.step_vec(&ub, &yb, &mut r) {
            Ok(()) => f.log_likelihood_vec(&r),
            Err(_) => f64::NEG_INFINITY,
        }
    }
}

/// The GLR rule of [`run_glr`] over any filters: `score(f, i, k)` steps filter `f` of hypothesis
/// `i` with sample `k` and returns its innovation's log-likelihood; `copy(f, g)` restarts `f` from
/// `g`'s estimate.
fn glr_core<F: Clone>(
    mut main: Vec<F>,
    samples: usize,
    s: &GlrSettings,
    mut score: impl FnMut(&mut F, usize, usize) -> f64,
    copy: impl Fn(&mut F, &F),
) -> (Vec<(usize, usize)>, Vec<Option<usize>>) {
    let nh = main.len();
    let mut ll = vec![0.0f64; nh];
    let guard = s.guard.min(samples);
    let restart = s.restart_every.max(1);
    let copies = (s.window / restart).max(1);
    let period = copies * restart;
    let mut decisions = Vec::new();
    let mut per_sample = vec![None; samples];
    for k in 0..guard {
        for (i, f) in main.iter_mut().enumerate() {
            let l = score(f, i, k);
            if 2 * k >= guard {
                ll[i] += l;
            }
        }
    }
    if guard >= samples {
        return (decisions, per_sample);
    }
    let mut a = (0..nh).max_by(|&i, &j| ll[i].total_cmp(&ll[j])).unwrap_or(0);
    // Challengers: (hypothesis, phase, filter, score).
    let spawn = |a: usize, main: &[F]| {
        let mut v = Vec::new();
        for j in (0..nh).filter(|&j| j != a) {
            for c in 0..copies {
                let mut f = main[j].clone();
                copy(&mut f, &main[a]);
                v.push((j, c * restart, f, 0.0));
            }
        }
        v
    };
    let mut ch: Vec<(usize, usize, F, f64)> = spawn(a, &main);
    for (k, in_force) in per_sample.iter_mut().enumerate().skip(guard) {
        let since = k - guard;
        for c in ch.iter_mut() {
            if since % period == c.1 {
                copy(&mut c.2, &main[a]);
                c.3 = 0.0;
            }
        }
        let la = score(&mut main[a], a, k);
        for c in ch.iter_mut() {
            c.3 += score(&mut c.2, c.0, k) - la;
        }
        let best = (0..ch.len())
            .filter(|&i| ch[i].3 > s.threshold)
            .max_by(|&i, &j| ch[i].3.total_cmp(&ch[j].3));
        if let Some(b) = best {
            let j = ch[b].0;
            let est = ch[b].2.clone();
            copy(&mut main[j], &est);
            a = j;
            ch = spawn(a, &main);
            for c in ch.iter_mut() {
                // All restart now; from here on each keeps its phase.
                c.1 = (since + 1 + c.1) % period;
            }
        }
        if since.is_multiple_of(s.every.max(1)) {
            decisions.push((k, a));
        }
        *in_force = Some(a);
    }
    (decisions, per_sample)
}

/// Multiple-model adaptive estimation without interaction: every hypothesis's filter runs alone for
/// the whole run; the posterior probability of each hypothesis is updated by Bayes' rule with the
/// filters' innovation likelihoods and a Markov prior that lets the state switch with probability
/// `switch_prob` per sample (split evenly among the other hypotheses), which keeps a posterior from
/// locking at 0 or 1. The decided state is the most probable hypothesis (after the guard).
///
/// Complexity: `O(samples · hypotheses · N²)`.
///
/// Reference: D. T. Magill, "Optimal adaptive estimation of sampled stochastic processes", IEEE TAC 10
/// (1965) 434–439; P. S. Maybeck, *Stochastic Models, Estimation and Control*, vol. 2 (1982), §10.8.
pub fn run_posterior(
    bank: &KalmanBank,
    u: &[f64],
    y: &[f64],
    switch_prob: f64,
    guard: usize,
    every: usize,
) -> (Vec<(usize, usize)>, Vec<Option<usize>>) {
    let nh = bank.filters.len();
    let samples = y.len();
    let mut f = bank.filters.clone();
    let mut p = vec![1.0 / nh as f64; nh];
    let mut decisions = Vec::new();
    let mut per_sample = vec![None; samples];
    let spread = if nh > 1 {
        switch_prob / (nh - 1) as f64
    } else {
        0.0
    };
    let mut lls = vec![0.0; nh];
    for k in 0..samples {
        for (i, fi) in f.iter_mut().enumerate() {
            let r = fi.step(u[k], y[k]).unwrap_or(f64::INFINITY);
            lls[i] = fi.log_likelihood(r);
        }
        posterior_update(&mut p, &lls, switch_prob, spread);
        record_most_probable(&p, (k, guard, every), &mut decisions, &mut per_sample);
    }
    (decisions, per_sample)
}

/// After the guard, the most probable hypothesis of sample `k` in force, and a decision at every
/// `every`-th sample. O(hypotheses).
fn record_most_probable(
    p: &[f64],
    (k, guard, every): (usize, usize, usize),
    decisions: &mut Vec<(usize, usize)>,
    per_sample: &mut [Option<usize>],
) {
    if k >= guard {
        let a = most_probable(p);
        if (k - guard).is_multiple_of(every.max(1)) {
            decisions.push((k, a));
        }
        per_sample[k] = Some(a);
    }
}

/// [`run_posterior`] of a bank of a plant of several inputs or outputs (its
/// [`KalmanBank::predictors`]) over a multi-channel trajectory (`u`, `y` sample after sample, `p`
/// and `q` values a sample, `D u` taken out): each hypothesis's predictor takes the inputs with its
/// actuator offset added and the outputs with its sensor offset taken off (the banks refuse an
/// actuator offset on an input with a non-zero column of D here), and scores the innovation by its exact
/// likelihood `−½ (ln det 2πS + rᵀ S⁻¹ r)`; the posterior and the decisions as in
/// [`run_posterior`]. O(samples · hypotheses · (N² + q³)).
pub fn run_posterior_channels(
    bank: &KalmanBank,
    (u, y): (&[f64], &[f64]),
    (p, q): (usize, usize),
    switch_prob: f64,
    (guard, every): (usize, usize),
) -> (Vec<(usize, usize)>, Vec<Option<usize>>) {
    let nh = bank.predictors.len();
    let samples = y.len().checked_div(q).unwrap_or(0);
    let mut f = bank.predictors.clone();
    let mut prob = vec![1.0 / nh.max(1) as f64; nh];
    let mut decisions = Vec::new();
    let mut per_sample = vec![None; samples];
    let spread = if nh > 1 {
        switch_prob / (nh - 1) as f64
    } else {
        0.0
    };
    let mut lls = vec![0.0; nh];
    let mut score = channel_score(bank, (u, y), (p, q));
    for k in 0..samples {
        for (i, fi) in f.iter_mut().enumerate() {
            lls[i] = score(fi, i, k);
        }
        posterior_update(&mut prob, &lls, switch_prob, spread);
        record_most_probable(&prob, (k, guard, every), &mut decisions, &mut per_sample);
    }
    (decisions, per_sample)
}

/// One sample of [`run_posterior`]'s Bayes update: the Markov prior (`spread` to each other
/// hypothesis), times the likelihoods `exp(lls − max)`, normalised (uniform if the total is not a
/// positive finite number). O(hypotheses).
fn posterior_update(p: &mut [f64], lls: &[f64], switch_prob: f64, spread: f64) {
    let nh = p.len();
    let top = lls.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut total = 0.0;
    for i in 0..nh {
        let prior = (1.0 - switch_prob) * p[i] + spread * (1.0 - p[i]);
        p[i] = prior * (lls[i] - top).exp();
        total += p[i];
    }
    if total > 0.0 && total.is_finite() {
        p.iter_mut().for_each(|x| *x /= total);
    } else {
        p.iter_mut().for_each(|x| *x = 1.0 / nh as f64);
    }
}

/// The most probable hypothesis (the last of equals, as `max_by`).
fn most_probable(p: &[f64]) -> usize {
    (0..p.len()).max_by(|&i, &j| p[i].total_cmp(&p[j])).unwrap_or(0)
}

/// [`run_posterior`] for several runs at once: `runs[t] = (u, y)` of run `t`, all of one length and
/// finite. Each hypothesis's filter advances the estimates of every run together
/// ([`KalmanFilter::step_columns`], one column per run), then each run's posterior is updated as in
/// [`run_posterior`]; the decisions of every run are those of [`run_posterior`] on it, bit for bit
/// (`tests/tracks.rs`). `None` (nothing computed) if the runs are not all of one length and finite,
/// or the bank's filters are not all at one position of their gain schedules.
///
/// Complexity: as [`run_posterior`] for every run, `O(runs · samples · hypotheses · (nnz(A) + N))`,
/// with the filters' loops over runs vectorised; memory `O(runs · hypotheses · N)`.
pub fn run_posterior_runs(
    bank: &KalmanBank,
    runs: &[(&[f64], &[f64])],
    switch_prob: f64,
    guard: usize,
    every: usize,
) -> Option<Vec<Vec<(usize, usize)>>> {
    let filters = &bank.filters;
    let nh = filters.len();
    let first = filters.first()?;
    let (n, mut steps) = (first.n(), first.steps());
    let samples = runs.first()?.1.len();
    let usable = filters.iter().all(|f| f.n() == n && f.steps() == steps)
        && runs.iter().all(|(u, y)| {
            u.len() == samples && y.len() == samples && u.iter().chain(y.iter()).all(|v| v.is_finite())
        });
    if !usable {
        return None;
    }
    let m = runs.len();
    let mut blocks: Vec<Columns> = filters
        .iter()
        .map(|f| {
            let mut b = Columns::default();
            b.lay_out(n, m);
            for (i, &v) in f.estimate().iter().enumerate() {
                b.x[i * b.stride..i * b.stride + m].fill(v);
            }
            b
        })
        .collect();
    let stride = blocks[0].stride;
    let spread = if nh > 1 {
        switch_prob / (nh - 1) as f64
    } else {
        0.0
    };
    let mut p = vec![vec![1.0 / nh as f64; nh]; m];
    let mut lls = vec![0.0; nh];
    let mut decisions: Vec<Vec<(usize, usize)>> = vec![Vec::new(); m];
    // The runs' inputs and measurements of this sample, one per column (zeros in unused columns).
    let (mut ucol, mut ycol) = (vec![0.0; stride], vec![0.0; stride]);
    for k in 0..samples {
        for (t, (u, y)) in runs.iter().enumerate() {
            ucol[t] = u[k];
            ycol[t] = y[k];
        }
        for (f, b) in filters.iter().zip(blocks.iter_mut()) {
            f.step_columns(steps, (&ucol, &ycol), &b.x, &mut b.next, &mut b.r, stride);
            std::mem::swap(&mut b.x, &mut b.next);
        }
        steps = steps.saturating_add(1);
        let decide = k >= guard && (k - guard).is_multiple_of(every.max(1));
        for (t, pt) in p.iter_mut().enumerate() {
            for (i, l) in lls.iter_mut().enumerate() {
                *l = filters[i].log_likelihood_after(steps, blocks[i].r[t]);
            }
            posterior_update(pt, &lls, switch_prob, spread);
            if decide {
                decisions[t].push((k, most_probable(pt)));
            }
        }
    }
    Some(decisions)
}

/// Settings of the multiple-hypothesis decision ([`run_tracks`]), in samples.
#[derive(Clone, Copy, Debug)]
pub struct TrackSettings {
    /// Log-prior cost (nats) of a switch of state at one candidate instant.
    pub penalty: f64,
    /// Samples between candidate switching instants.
    pub grid: usize,
    /// Tracks kept.
    pub tracks: usize,
    /// Two tracks in the same state whose last switches are both at least this many samples old are
    /// merged (the more likely survives).
    pub merge_after: usize,
    /// Samples before the first decision.
    pub guard: usize,
    /// Samples between decisions.
    pub every: usize,
}

/// After sample `k` (from the guard on): the state of the best-scoring track (`(score, state)`
/// pairs) is accepted for this sample, and recorded as a decision at the decision instants.
fn record_best(
    k: usize,
    s: &TrackSettings,
    tracks: impl Iterator<Item = (f64, usize)>,
    (decisions, per_sample): (&mut Vec<(usize, usize)>, &mut [Option<usize>]),
) {
    if k < s.guard {
        return;
    }
    let best = tracks.max_by(|a, b| a.0.total_cmp(&b.0)).map_or(0, |t| t.1);
    if (k - s.guard).is_multiple_of(s.every.max(1)) {
        decisions.push((k, best));
    }
    per_sample[k] = Some(best);
}

/// Multiple-hypothesis tracking of the technical state's history (a pruned Bayesian search over
/// switching sequences). Each *track* is one history of states with its own filter (the filter of
/// its current state) and its log-likelihood `Σ log p(r_k)` minus `penalty` per switch. At every
/// `grid`-th sample every track spawns, for each other state, a child that switches to it now (the
/// child's filter continues from the parent's estimate — the interaction: a new hypothesis starts
/// from the estimate of the history that led to it). Tracks in the same state whose last switches
/// are older than `merge_after` are merged (the more likely survives), then the `tracks` most likely
/// are kept. The decided state is the current state of the most likely track.
///
/// Unlike a change detector that commits to its decisions, the search keeps alternative histories
/// alive: an early wrong decision does not corrupt the disturbance estimate of the history that
/// later wins.
///
/// # Implementation
/// Every track has its own estimate, but all tracks are at the same position of their filters' gain
/// schedules (every history starts from the bank's filters and steps at every sample; a child
/// continues its parent's position), so the tracks in one state share one filter design at every
/// sample. Their estimates are kept by component, one block per state, and advanced together by
/// [`KalmanFilter::step_columns`] (the inner loops over tracks are vector instructions); the blocks
/// are rebuilt only at the grid instants, where tracks spawn and are pruned. The result is that of
/// [`run_tracks_one_by_one`] (one filter per track, the reference) bit for bit — the same
/// operations per track in the same order, the same order of tracks for sorting and ties
/// (`tests/tracks.rs`); if the bank's filters are not all at one position of their schedules or
/// not of one dimension, [`run_tracks_one_by_one`] runs instead.
///
/// Complexity: `O(samples · tracks · (nnz(A) + N))` for the filters plus, every `grid` samples,
/// `O(tracks · hypotheses · (N + log(tracks · hypotheses)))` to spawn, sort, prune and re-lay the
/// estimates; memory `O(tracks · hypotheses · N)`.
///
/// Reference: D. B. Reid, "An algorithm for tracking multiple targets", IEEE TAC 24 (1979) 843–854;
/// the switching-model view is that of Y. Bar-Shalom, X. R. Li, T. Kirubarajan, *Estimation with
/// Applications to Tracking and Navigation* (2001), ch. 11.
pub fn run_tracks(
    bank: &KalmanBank,
    u: &[f64],
    y: &[f64],
    s: &TrackSettings,
) -> (Vec<(usize, usize)>, Vec<Option<usize>>) {
    let filters = &bank.filters;
    let nh = filters.len();
    let Some(first) = filters.first() else {
        return run_tracks_one_by_one(bank, u, y, s);
    };
    let (n, mut steps) = (first.n(), first.steps());
    if filters.iter().any(|f| f.n() != n || f.steps() != steps) {
        return run_tracks_one_by_one(bank, u, y, s);
    }
    let samples = y.len();
    let grid = s.grid.max(1);
    let keep = s.tracks.max(1);
    // The tracks in the order of the reference's list; `col` is the track's column in the block of
    // its state.
    let mut tracks: Vec<TrackMeta> = (0..nh)
        .map(|i| TrackMeta {
            mode: i,
            col: 0,
            score: 0.0,
            last_switch: 0,
        })
        .collect();
    let mut blocks: Vec<Columns> = filters
        .iter()
        .map(|f| {
            let mut b = Columns::default();
            b.lay_out(n, 1);
            for (i, &v) in f.estimate().iter().enumerate() {
                b.x[i * b.stride] = v;
            }
            b
        })
        .collect();
    let mut spare: Vec<Columns> = (0..nh).map(|_| Columns::default()).collect();
    let mut candidates: Vec<(TrackMeta, (usize, usize))> = Vec::new();
    // The kept tracks' sources and the tracks per state, at a grid instant.
    let (mut from, mut count): (Vec<(usize, usize)>, Vec<usize>) = (Vec::with_capacity(keep), Vec::new());
    // This sample's input and measurement, once per column.
    let (mut ucol, mut ycol) = (Vec::new(), Vec::new());
    let mut decisions = Vec::new();
    let mut per_sample = vec![None; samples];
    for k in 0..samples {
        if k > 0 && k.is_multiple_of(grid) {
            // Every track, then its children in the order the reference appends them; each with
            // the block and column its estimate comes from.
            candidates.clear();
            candidates.extend(tracks.iter().map(|t| (*t, (t.mode, t.col))));
            for t in &tracks {
                for j in (0..nh).filter(|&j| j != t.mode) {
                    candidates.push((
                        TrackMeta {
                            mode: j,
                            col: 0,
                            score: t.score - s.penalty,
                            last_switch: k,
                        },
                        (t.mode, t.col),
                    ));
                }
            }
            candidates.sort_by(|a, b| b.0.score.total_cmp(&a.0.score));
            tracks.clear();
            from.clear();
            for (t, src) in candidates.drain(..) {
                if tracks.len() >= keep {
                    break;
                }
                let old = k - t.last_switch >= s.merge_after;
                let dup = old
                    && tracks
                        .iter()
                        .any(|q| q.mode == t.mode && k - q.last_switch >= s.merge_after);
                if !dup {
                    tracks.push(t);
                    from.push(src);
                }
            }
            // The kept estimates into fresh blocks, in the order of the tracks.
            count.clear();
            count.resize(nh, 0);
            for t in tracks.iter_mut() {
                t.col = count[t.mode];
                count[t.mode] += 1;
            }
            for (b, &m) in spare.iter_mut().zip(&count) {
                b.lay_out(n, m);
            }
            for (t, &(bm, bc)) in tracks.iter().zip(&from) {
                let (src, dst) = (&blocks[bm], &mut spare[t.mode]);
                for i in 0..n {
                    dst.x[i * dst.stride + t.col] = src.x[i * src.stride + bc];
                }
            }
            std::mem::swap(&mut blocks, &mut spare);
        }
        let mut advanced = true;
        let widest = blocks.iter().map(|b| b.stride).max().unwrap_or(0);
        ucol.clear();
        ucol.resize(widest, u[k]);
        ycol.clear();
        ycol.resize(widest, y[k]);
        for (f, b) in filters.iter().zip(blocks.iter_mut()) {
            if b.m > 0 {
                advanced &= f.step_columns(steps, (&ucol, &ycol), &b.x, &mut b.next, &mut b.r, b.stride);
                std::mem::swap(&mut b.x, &mut b.next);
            }
        }
        if advanced {
            steps = steps.saturating_add(1);
        }
        // Each track's log-likelihood, `log_likelihood_after`'s operations with its state's `S`.
        for (f, b) in filters.iter().zip(blocks.iter_mut()) {
            if b.m > 0 {
                let (var, log_2pi_s) = f.innovation_after(steps);
                for r in &mut b.r[..b.m] {
                    *r = -0.5 * (log_2pi_s + *r * *r / var);
                }
            }
        }
        for t in tracks.iter_mut() {
            t.score += blocks[t.mode].r[t.col];
        }
        record_best(
            k,
            s,
            tracks.iter().map(|t| (t.score, t.mode)),
            (&mut decisions, &mut per_sample),
        );
    }
    (decisions, per_sample)
}

/// A track of [`run_tracks`]: its state, the column of its estimate in that state's block, its
/// score and the sample of its last switch.
#[derive(Clone, Copy, Debug)]
struct TrackMeta {
    mode: usize,
    col: usize,
    score: f64,
    last_switch: usize,
}

/// The estimates of the tracks in one state, by component (`x[i · stride + col]`), with room for
/// the next ones and the innovations ([`KalmanFilter::step_columns`]'s layout).
#[derive(Default)]
struct Columns {
    m: usize,
    stride: usize,
    x: Vec<f64>,
    next: Vec<f64>,
    /// The innovations of the last step (in [`run_tracks`], then their log-likelihoods).
    r: Vec<f64>,
}

impl Columns {
    /// Room for `m` estimates of dimension `n`, zeroed (the buffers are reused).
    fn lay_out(&mut self, n: usize, m: usize) {
        let w = dyndiag_observers::COLUMN_CHUNK;
        self.m = m;
        self.stride = m.div_ceil(w) * w;
        for v in [&mut self.x, &mut self.next] {
            v.clear();
            v.resize(n * self.stride, 0.0);
        }
        self.r.clear();
        self.r.resize(self.stride, 0.0);
    }
}

/// [`run_tracks`] with one [`KalmanFilter`] per track, stepped one at a time: the reference
/// implementation, which [`run_tracks`] reproduces bit for bit (kept for tests and as the
/// benchmark's baseline).
///
/// Complexity: `O(samples · tracks · (nnz(A) + N))`, plus the spawning and pruning.
pub fn run_tracks_one_by_one(
    bank: &KalmanBank,
    u: &[f64],
    y: &[f64],
    s: &TrackSettings,
) -> (Vec<(usize, usize)>, Vec<Option<usize>>) {
    tracks_core(
        &bank.filters,
        y.len(),
        s,
        filter_score(u, y),
        KalmanFilter::copy_estimate_from,
    )
}

/// [`run_tracks`] of a bank of a plant of several inputs or outputs (its
/// [`KalmanBank::predictors`], one per track, stepped one at a time) over a multi-channel
/// trajectory (`u`, `y` sample after sample, `p` and `q` values a sample, `D u` taken out), each
/// predictor taking the sample with its hypothesis's additive offsets (as in
/// [`run_posterior_channels`]). Complexity: as [`run_tracks_one_by_one`], `N² + q³` a filter step.
pub fn run_tracks_channels(
    bank: &KalmanBank,
    (u, y): (&[f64], &[f64]),
    (p, q): (usize, usize),
    s: &TrackSettings,
) -> (Vec<(usize, usize)>, Vec<Option<usize>>) {
    let samples = y.len().checked_div(q).unwrap_or(0);
    tracks_core(
        &bank.predictors,
        samples,
        s,
        channel_score(bank, (u, y), (p, q)),
        KalmanPredictor::copy_estimate_from,
    )
}

/// One track of [`tracks_core`]: its filter, state, score and last switch.
struct Track<F> {
    filter: F,
    mode: usize,
    score: f64,
    last_switch: usize,
}

/// The tracking rule of [`run_tracks`] with one filter per track, over any filters (`score` and
/// `copy` as in [`glr_core`]).
fn tracks_core<F: Clone>(
    filters: &[F],
    samples: usize,
    s: &TrackSettings,
    mut score: impl FnMut(&mut F, usize, usize) -> f64,
    copy: impl Fn(&mut F, &F),
) -> (Vec<(usize, usize)>, Vec<Option<usize>>) {
    let nh = filters.len();
    let grid = s.grid.max(1);
    let mut tracks: Vec<Track<F>> = (0..nh)
        .map(|i| Track {
            filter: filters[i].clone(),
            mode: i,
            score: 0.0,
            last_switch: 0,
        })
        .collect();
    let mut decisions = Vec::new();
    let mut per_sample = vec![None; samples];
    for k in 0..samples {
        if k > 0 && k.is_multiple_of(grid) {
            let mut children = Vec::new();
            for t in &tracks {
                for j in (0..nh).filter(|&j| j != t.mode) {
                    let mut f = filters[j].clone();
                    copy(&mut f, &t.filter);
                    children.push(Track {
                        filter: f,
                        mode: j,
                        score: t.score - s.penalty,
                        last_switch: k,
                    });
                }
            }
            tracks.extend(children);
            tracks.sort_by(|a, b| b.score.total_cmp(&a.score));
            let mut kept: Vec<Track<F>> = Vec::with_capacity(s.tracks);
            for t in tracks.drain(..) {
                if kept.len() >= s.tracks.max(1) {
                    break;
                }
                let old = k - t.last_switch >= s.merge_after;
                let dup = old
                    && kept
                        .iter()
                        .any(|q| q.mode == t.mode && k - q.last_switch >= s.merge_after);
                if !dup {
                    kept.push(t);
                }
            }
            tracks = kept;
        }
        for t in tracks.iter_mut() {
            t.score += score(&mut t.filter, t.mode, k);
        }
        record_best(
            k,
            s,
            tracks.iter().map(|t| (t.score, t.mode)),
            (&mut decisions, &mut per_sample),
        );
    }
    (decisions, per_sample)
}
