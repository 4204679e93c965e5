//! Simulated runs of a plant: the true system under one hypothesis at a time (switching as the fault
//! says), harmonic disturbances with random phases, band-limited Gaussian noise, a random initial state.
//!
//! # Exactness
//! The input is held between samples (a digital control voltage: zero-order hold) and each disturbance
//! channel is a sum of harmonics `a sin(ω t + φ)`. Both are outputs of linear generators
//! (`u̇ = 0`; `ξ̇ = [[0, ω], [−ω, 0]] ξ` for `ξ = a (sin, cos)`), so the plant augmented with the generators
//! is linear and time-invariant between fault switches, and one matrix exponential per hypothesis,
//! `Φ = exp(M h)`, advances it exactly from sample to sample: `x_{k+1} = Φ_xx x_k + Φ_xξ ξ(t_k) + Φ_xu u_k`.
//! No integration error; the observers' discretisation is a different computation (its disturbance bounds
//! are conservative, the truth here is exact). Fault switches take effect at the first sample at or after
//! the switching instant.

use dyndiag_plant::{Additive, FaultHypothesis, Lti, Plant, SwitchingRealisation};
use nalgebra::{DMatrix, DVector, RowDVector};

use crate::rng::Rng;

/// One hypothesis about the plant's technical state: nominal, or a fault at a given size.
#[derive(Clone, Debug)]
pub struct Hypothesis {
    /// `"nominal"` or the fault's name.
    pub name: String,
    /// Index into the plant's faults (`None` for nominal).
    pub fault: Option<usize>,
    /// The matrices under this hypothesis.
    pub lti: Lti,
    /// The additive effects of this hypothesis (0 for nominal and parametric faults).
    pub offsets: Offsets,
    /// The output that holds its last reading under this hypothesis (a frozen sensor,
    /// `"sensor-freeze"`); `None` for every other hypothesis.
    pub frozen: Option<usize>,
}

/// The additive effects of a hypothesis: what it adds to the plant's input and to the measurement.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Offsets {
    /// Added to the commanded input before it reaches the plant (an actuator bias).
    pub input: f64,
    /// Added to the measurement (a sensor bias).
    pub output: f64,
    /// The input `input` is added to (0 with one input).
    pub input_channel: usize,
    /// The output `output` is added to (0 with one output).
    pub output_channel: usize,
    /// Seconds the simulated fault takes to reach these values from its onset, linearly (a drift;
    /// 0: at once). The observers assume the full values.
    pub ramp: f64,
}

impl Offsets {
    /// Whether the hypothesis adds nothing (whatever its ramp).
    pub fn is_zero(&self) -> bool {
        self.input == 0.0 && self.output == 0.0
    }
}

/// The hypotheses of a plant: nominal first, then every fault (relative deviations at `size`, or as
/// written when `size` is `None`).
///
/// A size at which a negative relative deviation would make its parameter zero or reverse its sign is
/// refused ([`Plant::check_fault_size`], [`dyndiag_plant::EvalError::FaultSize`]). So are, as
/// [`dyndiag_plant::EvalError::Unsupported`], a plant whose input signals or noise settings do not
/// match its inputs and outputs ([`Plant::require_channels`]), a frozen sensor on an output that
/// the inputs feed directly (a non-zero row of D: its held reading would mix the held feed-through
/// with the live one), and a loss of an actuator's effect that the size makes more than total or
/// whose input feeds the output directly. A loss of effect `s` on input `c` is the hypothesis
/// whose `B` has column `c` times `1 − s` (a parametric fault of `B`); a frozen sensor on output
/// `c` the hypothesis whose output `c` repeats its last reading ([`Hypothesis::frozen`]; its size
/// does not apply). Every simulation and bank starts here.
pub fn hypotheses(plant: &Plant, size: Option<f64>) -> Result<Vec<Hypothesis>, dyndiag_plant::EvalError> {
    plant
        .require_channels()
        .map_err(dyndiag_plant::EvalError::Unsupported)?;
    let scale = size.unwrap_or(1.0);
    for (i, f) in plant.faults.iter().enumerate() {
        let refuse = |why: String| {
            Err(dyndiag_plant::EvalError::Unsupported(
                plant
                    .fault_at(i)
                    .error(format!("fault hypothesis \"{}\": {why}", f.name)),
            ))
        };
        match f.additive {
            Some(Additive::ActuatorLoss { size: loss, .. })
                if loss * scale > 1.0 || (loss * scale).is_nan() =>
            {
                return refuse(format!(
                    "a loss of {} of the actuator's effect at fault size {scale} is more than all of it",
                    loss * scale
                ));
            }
            _ => {}
        }
    }
    if let Some(s) = size {
        plant
            .check_fault_size(s)
            .map_err(dyndiag_plant::EvalError::FaultSize)?;
    }
    let mut out = vec![Hypothesis {
        name: "nominal".into(),
        fault: None,
        lti: plant.matrices(plant.parameters())?,
        offsets: Offsets::default(),
        frozen: None,
    }];
    for (i, f) in plant.faults.iter().enumerate() {
        // an additive fault's size scales its written value (size 1: as written)
        let offsets = match f.additive {
            Some(Additive::SensorBias { size, ramp, channel }) => Offsets {
                output: size * scale,
                output_channel: channel,
                ramp,
                ..Offsets::default()
            },
            Some(Additive::ActuatorBias { size, ramp, channel }) => Offsets {
                input: size * scale,
                input_channel: channel,
                ramp,
                ..Offsets::default()
            },
            // a loss of effect is a change of B (below), a freeze a held output (`frozen`)
            Some(Additive::SensorFreeze { .. } | Additive::ActuatorLoss { .. }) | None => Offsets::default(),
        };
        let mut lti = plant.matrices(&plant.parameters_with(Some(f), size))?;
        if let Some(Additive::SensorFreeze { channel }) = f.additive
            && lti.d.row(channel).iter().any(|&v| v != 0.0)
        {
            return Err(dyndiag_plant::EvalError::Unsupported(plant.fault_at(i).error(format!(
                "fault hypothesis \"{}\": a frozen sensor on output \"{}\", which the inputs feed directly (a non-zero row of D), cannot be diagnosed yet",
                f.name, plant.output_names[channel]
            ))));
        }
        if let Some(Additive::ActuatorLoss { size: loss, channel }) = f.additive {
            if lti.d.column(channel).iter().any(|&v| v != 0.0) {
                return Err(dyndiag_plant::EvalError::Unsupported(plant.fault_at(i).error(format!(
                    "fault hypothesis \"{}\": a loss of effect of input \"{}\", which feeds the output directly (a non-zero column of D), cannot be diagnosed yet",
                    f.name, plant.input_names[channel]
                ))));
            }
            let keep = 1.0 - loss * scale;
            lti.g.column_mut(channel).scale_mut(keep);
        }
        out.push(Hypothesis {
            name: f.name.clone(),
            fault: Some(i),
            lti,
            offsets,
            frozen: match f.additive {
                Some(Additive::SensorFreeze { channel }) => Some(channel),
                _ => None,
            },
        });
    }
    Ok(out)
}

/// The exact sample-to-sample map of the plant under one hypothesis.
#[derive(Clone, Debug)]
struct Stepper {
    a: DMatrix<f64>,
    /// n × p.
    b: DMatrix<f64>,
    /// Columns: for each harmonic k, the responses to ξ_k = (sin, cos) (2 columns per harmonic).
    xi: DMatrix<f64>,
}

/// (channel, angular frequency) of every harmonic, in channel order.
fn harmonics(plant: &Plant) -> Vec<(usize, f64)> {
    plant
        .disturbances
        .iter()
        .enumerate()
        .flat_map(|(j, d)| {
            d.harmonics
                .iter()
                .map(move |h| (j, std::f64::consts::TAU * h.frequency))
        })
        .collect()
}

impl Stepper {
    /// The exact one-sample step of hypothesis `lti`: for a continuous model the exponential of the
    /// plant augmented with the harmonics' generators and the held input; for a discrete-time model
    /// (`discrete`) its own matrices, the disturbance taken at the sample instant (the sine state of
    /// each generator through its channel's column of E).
    fn new(lti: &Lti, harm: &[(usize, f64)], h: f64, discrete: bool) -> Self {
        let n = lti.f.nrows();
        let nh = harm.len();
        if discrete {
            let mut xi = DMatrix::zeros(n, 2 * nh);
            for (k, &(j, _)) in harm.iter().enumerate() {
                xi.column_mut(2 * k).copy_from(&lti.e.column(j));
            }
            return Stepper {
                a: lti.f.clone(),
                b: lti.g.clone(),
                xi,
            };
        }
        let p = lti.g.ncols();
        let dim = n + 2 * nh + p;
        let mut m = DMatrix::zeros(dim, dim);
        m.view_mut((0, 0), (n, n)).copy_from(&lti.f);
        for (k, &(j, w)) in harm.iter().enumerate() {
            let s = n + 2 * k;
            // d_j += ξ_k,sin : the channel's column of E times the sine component.
            for r in 0..n {
                m[(r, s)] = lti.e[(r, j)];
            }
            m[(s, s + 1)] = w;
            m[(s + 1, s)] = -w;
        }
        for r in 0..n {
            for j in 0..p {
                m[(r, n + 2 * nh + j)] = lti.g[(r, j)];
            }
        }
        let phi = (m * h).exp();
        Stepper {
            a: phi.view((0, 0), (n, n)).into_owned(),
            b: phi.view((0, n + 2 * nh), (n, p)).into_owned(),
            xi: phi.view((0, n), (n, 2 * nh)).into_owned(),
        }
    }
}

/// One simulated run: samples `t_k = k h`.
#[derive(Clone, Debug)]
pub struct Trajectory {
    /// Sample times.
    pub t: Vec<f64>,
    /// Input at each sample (held until the next): `inputs` values a sample, sample after sample
    /// (one value a sample for one input).
    pub u: Vec<f64>,
    /// Measured output `y_k = H x_k + D u_k + v_k` (H of the hypothesis true at sample k):
    /// `outputs` values a sample, sample after sample.
    pub y: Vec<f64>,
    /// True state at each sample (empty unless [`RunSettings::keep_states`]).
    pub x: Vec<DVector<f64>>,
    /// The true hypothesis at each sample (index into the hypotheses).
    pub truth: Vec<usize>,
    /// The number of inputs p (values of `u` per sample).
    pub inputs: usize,
    /// The number of outputs q (values of `y` per sample).
    pub outputs: usize,
    /// Noise samples outside ±V (when the noise is not clipped).
    pub noise_outside: usize,
    /// The disturbance bound of each channel in this run (amplitude sums times the scale).
    pub d_bound: Vec<f64>,
    /// Where the run diverged, if it did: the simulation stops at the first sample whose state or
    /// output is not finite or exceeds [`MAX_STATE_MAGNITUDE`] (the vectors end just before it).
    pub diverged: Option<Divergence>,
}

impl Trajectory {
    /// The inputs of sample `k` (`inputs` values).
    pub fn u_at(&self, k: usize) -> &[f64] {
        &self.u[k * self.inputs..(k + 1) * self.inputs]
    }

    /// The measurements of sample `k` (`outputs` values).
    pub fn y_at(&self, k: usize) -> &[f64] {
        &self.y[k * self.outputs..(k + 1) * self.outputs]
    }

    /// A trajectory without samples (to be filled by [`Simulator::run_block_into`]).
    pub fn empty() -> Self {
        Trajectory {
            t: Vec::new(),
            u: Vec::new(),
            y: Vec::new(),
            x: Vec::new(),
            truth: Vec::new(),
            inputs: 1,
            outputs: 1,
            noise_outside: 0,
            d_bound: Vec::new(),
            diverged: None,
        }
    }
}

/// The largest magnitude a simulated state or output may reach: 10¹⁵⁰.
///
/// Beyond it the observers' arithmetic is no longer meaningful: the squares of residuals, the products
/// of covariances and states overflow `f64` (≈ 1.8·10³⁰⁸), and a value of 10³⁰⁰ in a result is noise.
/// A run that gets there has diverged: the model is unstable over the run's duration.
pub const MAX_STATE_MAGNITUDE: f64 = 1e150;

/// The first sample of a run at which the state or output left the finite range ([`MAX_STATE_MAGNITUDE`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Divergence {
    /// The sample's index.
    pub sample: usize,
    /// Its time, s.
    pub time: f64,
    /// The state (`x0`, `x1`, … as in the CSV) or `y`.
    pub what: String,
    /// Its value there.
    pub value: f64,
    /// The true hypothesis at that sample (index into the hypotheses).
    pub truth: usize,
}

impl Divergence {
    /// `x2 = inf at sample 512 (t = 5.12 s)`.
    pub fn describe(&self) -> String {
        format!(
            "{} = {:e} at sample {} (t = {} s)",
            self.what, self.value, self.sample, self.time
        )
    }
}

pub(crate) fn out_of_range(v: f64) -> bool {
    !v.is_finite() || v.abs() > MAX_STATE_MAGNITUDE
}

/// The settings of a run that a campaign varies.
#[derive(Clone, Debug)]
pub struct RunSettings {
    /// Which fault can be active (index into the plant's faults), `None` for a fault-free run.
    pub fault: Option<usize>,
    /// Scale of every disturbance amplitude (1 = as in the file).
    pub disturbance_scale: f64,
    /// Keep the true state of every sample in [`Trajectory::x`] (campaigns need only `y` and the truth).
    pub keep_states: bool,
}

/// A simulator for one plant, its hypotheses and a sample time. Construction costs one matrix
/// exponential of dimension n + 2·harmonics + 1 per hypothesis; a run of K samples costs O(K n (n + H)).
#[derive(Clone, Debug)]
pub struct Simulator {
    hyps: Vec<Hypothesis>,
    steppers: Vec<Stepper>,
    harm: Vec<(usize, f64)>,
    h: f64,
}

impl Simulator {
    /// Prepare the exact steppers of every hypothesis.
    pub fn new(plant: &Plant, hyps: Vec<Hypothesis>) -> Self {
        let harm = harmonics(plant);
        let h = plant.simulation.sample_time;
        let steppers = hyps
            .iter()
            .map(|hy| Stepper::new(&hy.lti, &harm, h, plant.dt().is_some()))
            .collect();
        Simulator {
            hyps,
            steppers,
            harm,
            h,
        }
    }

    /// The hypotheses.
    pub fn hypotheses(&self) -> &[Hypothesis] {
        &self.hyps
    }

    /// Simulate one run per source of `rngs` (run `i` from `rngs[i]`), in blocks of
    /// [`crate::batch::LANES`] runs advanced together with the arithmetic vectorised across runs.
    ///
    /// # Guarantees
    /// Trajectory `i` is bit for bit the one [`Simulator::run`] gives with `rngs[i]` (same
    /// operations in the same order, same draws), diverged runs included (they stop where the scalar
    /// run stops), and `rngs[i]` is left in the same state; the result does not depend on the number
    /// of runs or their order. Runs that keep their states are simulated one at a time.
    ///
    /// # Complexity
    /// `O(runs · samples · n (n + H))` for H harmonics, as many scalar runs, in time about that of
    /// the normal deviates plus the vectorised arithmetic; memory: the trajectories.
    pub fn run_block(&self, plant: &Plant, s: &RunSettings, rngs: &mut [Rng]) -> Vec<Trajectory> {
        let mut out = Vec::new();
        self.run_block_into(plant, s, rngs, &mut out);
        out
    }

    /// [`Simulator::run_block`] into `out`, which is resized to one trajectory per source; the
    /// trajectories already there are overwritten and their buffers reused (a caller that simulates
    /// block after block keeps its memory instead of allocating — and the system zeroing — fresh
    /// pages for every block). The same guarantees and complexity.
    pub fn run_block_into(
        &self,
        plant: &Plant,
        s: &RunSettings,
        rngs: &mut [Rng],
        out: &mut Vec<Trajectory>,
    ) {
        crate::batch::simulate_block(self, plant, s, rngs, out);
    }

    /// The state dimension n.
    pub(crate) fn n(&self) -> usize {
        self.hyps[0].lti.f.nrows()
    }

    /// The sample time h.
    pub(crate) fn sample_time(&self) -> f64 {
        self.h
    }

    /// The exact one-step maps of hypothesis `i`, row-major: `A` (n × n), `b` (n), the harmonics'
    /// responses (n × 2·harmonics).
    pub(crate) fn stepper_rows(&self, i: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let st = &self.steppers[i];
        let row_major = |m: &DMatrix<f64>| {
            (0..m.nrows())
                .flat_map(|r| (0..m.ncols()).map(move |c| m[(r, c)]))
                .collect::<Vec<f64>>()
        };
        (
            row_major(&st.a),
            st.b.iter().copied().collect(),
            row_major(&st.xi),
        )
    }

    /// What a run draws before its first sample, in the order [`Simulator::run`] documents: the
    /// harmonic phases (and amplitudes drawn from intervals), the fault's switching, the initial
    /// state, then the first noise sample of every output (in output order).
    pub(crate) fn start(&self, plant: &Plant, s: &RunSettings, rng: &mut Rng) -> RunStart {
        let mut uni = || rng.uniform();
        let realised: Vec<_> = plant
            .disturbances
            .iter()
            .map(|d| d.realise(s.disturbance_scale, &mut uni))
            .collect();
        let terms: Vec<(f64, f64, f64)> = realised.iter().flat_map(|r| r.terms().iter().copied()).collect();
        let switching = s.fault.map(|i| {
            plant.faults[i]
                .switching
                .realise(plant.simulation.duration, &mut uni)
        });
        let x = plant.initial.realise(&mut uni);
        let v = plant.noise.iter().map(|n| n.sigma * rng.normal()).collect();
        RunStart {
            terms,
            switching,
            x,
            v,
        }
    }

    /// The noise's autoregression over one sample and its bound, of output `c`.
    pub(crate) fn noise_steps(&self, plant: &Plant, c: usize) -> NoiseSteps {
        let noise = &plant.noise[c];
        let a_noise = (-std::f64::consts::TAU * noise.bandwidth * self.h).exp();
        NoiseSteps {
            a_noise,
            drive: noise.sigma * (1.0 - a_noise * a_noise).sqrt(),
            bound: noise.bound(),
        }
    }

    /// The rotation `(cos ω h, sin ω h)` that advances each harmonic's generator by one sample.
    pub(crate) fn rotations(&self, terms: &[(f64, f64, f64)]) -> Vec<(f64, f64)> {
        terms
            .iter()
            .map(|&(_, w, _)| ((w * self.h).cos(), (w * self.h).sin()))
            .collect()
    }

    /// Simulate one run. What is drawn, in order: the harmonic phases not given in the file (channel by
    /// channel), the fault's switching, the initial state, then per sample one normal deviate of noise
    /// per output (in output order). A run whose state or output leaves the finite range
    /// ([`MAX_STATE_MAGNITUDE`]) stops there and says so in [`Trajectory::diverged`]; callers must not
    /// use such a run as a complete one.
    ///
    /// With p inputs and q outputs the trajectory holds `u` and `y` sample by sample (p and q values
    /// a sample); every output has its own noise process (its `[noise]` settings).
    pub fn run(&self, plant: &Plant, s: &RunSettings, rng: &mut Rng) -> Trajectory {
        let RunStart {
            terms,
            switching,
            mut x,
            mut v,
        } = self.start(plant, s, rng);
        let samples = plant.simulation.samples();
        let (p, q) = (plant.p(), plant.q());
        let steps: Vec<NoiseSteps> = (0..q).map(|c| self.noise_steps(plant, c)).collect();
        // One D for every hypothesis (the plant reader refuses a fault of D).
        let d = &self.hyps[0].lti.d;
        let feedthrough = d.iter().any(|&v| v != 0.0);
        // the output rows of every hypothesis
        let rows: Vec<Vec<RowDVector<f64>>> = self
            .hyps
            .iter()
            .map(|h| (0..q).map(|c| h.lti.h.row(c).into_owned()).collect())
            .collect();
        let mut out = Trajectory {
            t: Vec::with_capacity(samples),
            u: Vec::with_capacity(samples * p),
            y: Vec::with_capacity(samples * q),
            x: Vec::with_capacity(samples),
            truth: Vec::with_capacity(samples),
            inputs: p,
            outputs: q,
            noise_outside: 0,
            d_bound: d_bounds(plant, s),
            diverged: None,
        };
        let mut xi = DVector::zeros(2 * self.harm.len());
        let mut next = DVector::zeros(x.len());
        let rotation = self.rotations(&terms);
        let (mut u, mut u_plant, mut y) = (vec![0.0; p], vec![0.0; p], vec![0.0; q]);
        // the hypothesis of the previous sample and the instant the current one took effect
        let (mut previous, mut onset) = (usize::MAX, 0.0f64);
        // a frozen sensor: the reading it holds (its last one before the fault came on)
        let mut held: Option<f64> = None;
        for k in 0..samples {
            let t = k as f64 * self.h;
            let active = switching.as_ref().is_some_and(|sw| sw.active(t));
            let truth = truth_of(active, s.fault);
            for (j, uj) in u.iter_mut().enumerate() {
                *uj = plant.inputs[j].value(t);
            }
            for (c, vc) in v.iter_mut().enumerate() {
                let bound = steps[c].bound;
                if plant.noise[c].clip {
                    *vc = vc.clamp(-bound, bound);
                } else if vc.abs() > bound && self.hyps[truth].frozen != Some(c) {
                    // (a frozen sensor's reading holds no new noise sample)
                    out.noise_outside += 1;
                }
            }
            // y = H x + D u + v with the true hypothesis's H (a sensor fault changes H); an additive
            // fault adds to the plant's input and to the measurement, on its channel
            let mut off = self.hyps[truth].offsets;
            // a ramp from the first sample the fault is in force
            if truth != previous {
                onset = t;
                previous = truth;
            }
            if off.ramp > 0.0 {
                let f = ((t - onset) / off.ramp).min(1.0);
                off.input *= f;
                off.output *= f;
            }
            for (j, (up, &uj)) in u_plant.iter_mut().zip(&u).enumerate() {
                *up = if off.input != 0.0 && j == off.input_channel {
                    uj + off.input
                } else {
                    uj
                };
            }
            for (c, yc) in y.iter_mut().enumerate() {
                let mut value = (&rows[truth][c] * &x)[0];
                if feedthrough {
                    for (j, &up) in u_plant.iter().enumerate() {
                        if d[(c, j)] != 0.0 {
                            value += d[(c, j)] * up;
                        }
                    }
                }
                if off.output != 0.0 && c == off.output_channel {
                    value += off.output;
                }
                *yc = value + v[c];
            }
            // A frozen sensor repeats the last reading before the fault came on (the live one at
            // the first sample of a run that starts frozen) for as long as the fault is in force.
            match self.hyps[truth].frozen {
                Some(c) => {
                    let last = out.y.len().checked_sub(q).map_or(y[c], |k| out.y[k + c]);
                    y[c] = *held.get_or_insert(last);
                }
                None => held = None,
            }
            let output_name = |c: usize| {
                if q == 1 {
                    "y".to_string()
                } else {
                    plant.output_names[c].clone()
                }
            };
            let bad = x
                .iter()
                .position(|&xi| out_of_range(xi))
                .map(|i| (format!("x{i}"), x[i]))
                .or_else(|| {
                    y.iter()
                        .position(|&yc| out_of_range(yc))
                        .map(|c| (output_name(c), y[c]))
                });
            if let Some((what, value)) = bad {
                out.diverged = Some(Divergence {
                    sample: k,
                    time: t,
                    what,
                    value,
                    truth,
                });
                break;
            }
            out.t.push(t);
            out.u.extend_from_slice(&u);
            out.y.extend_from_slice(&y);
            if s.keep_states {
                out.x.push(x.clone());
            }
            out.truth.push(truth);
            // Advance the truth exactly to t + h. The generators' states a·(sin, cos)(ω t + φ) advance by a
            // rotation of ω h per sample (re-anchored on the exact values every 1000 samples, so that
            // rounding cannot accumulate).
            if k % 1000 == 0 {
                for (k2, &(a, w, phi)) in terms.iter().enumerate() {
                    let (sn, cs) = (w * t + phi).sin_cos();
                    xi[2 * k2] = a * sn;
                    xi[2 * k2 + 1] = a * cs;
                }
            }
            let st = &self.steppers[truth];
            next.gemv(1.0, &st.a, &x, 0.0);
            for (j, &up) in u_plant.iter().enumerate() {
                next.axpy(up, &st.b.column(j), 1.0);
            }
            next.gemv(1.0, &st.xi, &xi, 1.0);
            std::mem::swap(&mut x, &mut next);
            for (k2, &(cr, sr)) in rotation.iter().enumerate() {
                let (sn, cs) = (xi[2 * k2], xi[2 * k2 + 1]);
                xi[2 * k2] = sn * cr + cs * sr;
                xi[2 * k2 + 1] = cs * cr - sn * sr;
            }
            for (vc, st) in v.iter_mut().zip(&steps) {
                *vc = st.a_noise * *vc + st.drive * rng.normal();
            }
        }
        out
    }
}

/// What a run draws before its first sample ([`Simulator::start`]).
pub(crate) struct RunStart {
    /// (amplitude, angular frequency, phase) of every harmonic, in channel order.
    pub(crate) terms: Vec<(f64, f64, f64)>,
    /// The fault's switching (`None` for a fault-free run).
    pub(crate) switching: Option<SwitchingRealisation>,
    /// The initial state.
    pub(crate) x: DVector<f64>,
    /// The first noise sample of every output.
    pub(crate) v: Vec<f64>,
}

/// The noise's autoregression `v ← a v + drive ξ` and its bound V.
pub(crate) struct NoiseSteps {
    pub(crate) a_noise: f64,
    pub(crate) drive: f64,
    pub(crate) bound: f64,
}

/// The disturbance bound of each channel of a run (amplitude sums times the scale).
pub(crate) fn d_bounds(plant: &Plant, s: &RunSettings) -> Vec<f64> {
    plant
        .disturbances
        .iter()
        .map(|d| d.bound() * s.disturbance_scale)
        .collect()
}

/// The true hypothesis of a sample: the fault's (1 + its index) while it is active, else nominal.
pub(crate) fn truth_of(active: bool, fault: Option<usize>) -> usize {
    match (active, fault) {
        (true, Some(i)) => 1 + i,
        _ => 0,
    }
}

/// The fault hypothesis of a plant by name.
pub fn fault_by_name<'a>(plant: &'a Plant, name: &str) -> Option<(usize, &'a FaultHypothesis)> {
    plant.faults.iter().enumerate().find(|(_, f)| f.name == name)
}
