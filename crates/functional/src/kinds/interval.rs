//! The `interval` and `tang-interval` kinds: one interval observer per hypothesis (with positivity
//! conditions after a diagonalising change of coordinates, or Tang et al.'s without them), decided
//! on the consistency of the measurement with each observer's output envelope.

use std::io;
use std::sync::Arc;

use dyndiag_observers::{BoundingObserver, IntervalObserver, IntervalOptions, TangObserver, TangOptions};
use dyndiag_plant::{Bank, Decision, IntervalDecision, IntervalDisturbance, IntervalRule, Plant, Reinit};
use nalgebra::DVector;

use super::{
    BankObservers, CsvField, DesignInput, Held, Kind, describe_held, fmt_gain, fmt_vec, held_of, per_output,
    settings_of, with_channel, without_channel,
};
use crate::bank::{
    BankDesign, BankError, BankRun, DecisionRecord, Trace, decision_instants, seen, seen_channels,
};
use crate::scenario::{Hypothesis, Offsets, Trajectory};

/// The settings of an interval bank, of either kind.
fn interval_settings<'a>(input: &DesignInput<'a>) -> Result<&'a IntervalDecision, BankError> {
    settings_of(input, |d| match d {
        Decision::Interval(d) | Decision::TangInterval(d) => Some(d),
        _ => None,
    })
}

/// The `interval` kind.
#[derive(Clone, Copy, Debug)]
pub struct Interval;

impl Kind for Interval {
    fn name(&self) -> &'static str {
        "interval"
    }

    fn summary(&self) -> &'static str {
        "interval observers, decided on the consistency of the measurement with their output envelopes"
    }

    fn has_envelopes(&self) -> bool {
        true
    }

    /// Each hypothesis's observer at the bank's (distinct) poles with the noise bound of every
    /// output and either the constant box of the disturbances' amplitude sums at the design's
    /// level (`disturbance = "amplitude-sum"`) or their harmonics' time-varying bounds
    /// (`"harmonics"`: [`IntervalObserver::with_harmonics`]). `O(hypotheses · n³)`.
    fn design(&self, input: &DesignInput<'_>) -> Result<Arc<dyn BankObservers>, BankError> {
        if !matches!(input.bank.decision, Decision::Interval(_)) {
            return Err(input.unsupported());
        }
        let dec = interval_settings(input)?;
        let bound = input.disturbance_bound();
        let zero = DVector::zeros(input.plant.m());
        let poles = &input.bank.poles;
        let observers = input
            .hyps
            .iter()
            .zip(input.models)
            .map(|(hy, m)| {
                // a frozen sensor's observer measures the other outputs only
                let (h, vs) = input.observed(hy);
                match dec.disturbance {
                    IntervalDisturbance::AmplitudeSum => IntervalObserver::with_noise_bounds(
                        m,
                        &h,
                        poles,
                        &(-&bound),
                        &bound,
                        &vs,
                        &IntervalOptions::default(),
                    )
                    .map_err(input.design_error(hy)),
                    IntervalDisturbance::Harmonics => {
                        let f = input.forcing(hy)?;
                        IntervalObserver::with_noise_bounds(
                            m,
                            &h,
                            poles,
                            &zero,
                            &zero,
                            &vs,
                            &IntervalOptions::default(),
                        )
                        .and_then(|o| o.with_harmonics(&f))
                        .map_err(input.design_error(hy))
                    }
                }
            })
            .collect::<Result<_, _>>()?;
        Ok(Arc::new(IntervalObservers {
            observers,
            decision: dec.clone(),
            held: held_of(input.hyps),
        }))
    }

    fn models_frozen_sensors(&self) -> bool {
        true
    }
}

/// The `tang-interval` kind (one input and one output).
#[derive(Clone, Copy, Debug)]
pub struct TangInterval;

impl Kind for TangInterval {
    fn name(&self) -> &'static str {
        "tang-interval"
    }

    fn summary(&self) -> &'static str {
        "interval observers without positivity conditions (Tang et al. 2019), decided like an interval bank"
    }

    fn has_envelopes(&self) -> bool {
        true
    }

    fn refuse_channels(&self, _plant: &Plant, _bank: &Bank) -> Option<String> {
        Some(
            "a tang-interval bank takes one input and one output; for several, use a luenberger, interval or kalman bank"
                .to_string(),
        )
    }

    /// The stored sums of its error's reachable set, at most
    /// [`dyndiag_observers::MAX_HORIZON_BYTES`].
    fn extra_design_bytes(&self, _plant: &Plant, _bank: &Bank) -> u64 {
        dyndiag_observers::MAX_HORIZON_BYTES as u64
    }

    /// Each hypothesis's observer at the bank's poles ([`TangObserver::new`], or
    /// [`TangObserver::with_harmonics`] with `disturbance = "harmonics"`). `O(hypotheses · (n³ +
    /// horizon · n²))`.
    fn design(&self, input: &DesignInput<'_>) -> Result<Arc<dyn BankObservers>, BankError> {
        if !matches!(input.bank.decision, Decision::TangInterval(_)) {
            return Err(input.unsupported());
        }
        let dec = interval_settings(input)?;
        let bound = input.disturbance_bound();
        let zero = DVector::zeros(input.plant.m());
        let v = input.noise_bounds()[0];
        let poles = &input.bank.poles;
        let observers = input
            .hyps
            .iter()
            .zip(input.models)
            .map(|(hy, m)| match dec.disturbance {
                IntervalDisturbance::AmplitudeSum => {
                    TangObserver::new(m, &hy.lti.h_row(), poles, &(-&bound), &bound, v)
                        .map_err(input.design_error(hy))
                }
                IntervalDisturbance::Harmonics => TangObserver::with_harmonics(
                    m,
                    &hy.lti.h_row(),
                    poles,
                    &zero,
                    &zero,
                    &input.forcing(hy)?,
                    v,
                    &TangOptions::default(),
                )
                .map_err(input.design_error(hy)),
            })
            .collect::<Result<_, _>>()?;
        Ok(Arc::new(TangObservers {
            observers,
            decision: dec.clone(),
        }))
    }
}

/// The observers of an `interval` bank and its decision settings.
#[derive(Clone, Debug)]
pub struct IntervalObservers {
    /// One observer per hypothesis (of the other outputs for a frozen sensor's hypothesis).
    pub observers: Vec<IntervalObserver>,
    /// The bank's decision rule.
    pub decision: IntervalDecision,
    /// Per hypothesis, the held reading of a frozen sensor (`None` for every other hypothesis).
    pub held: Vec<Option<Held>>,
}

/// The observers of a `tang-interval` bank and its decision settings.
#[derive(Clone, Debug)]
pub struct TangObservers {
    /// One observer per hypothesis.
    pub observers: Vec<TangObserver>,
    /// The bank's decision rule.
    pub decision: IntervalDecision,
}

/// The CSV columns of an interval bank's hypothesis: `lo0…`, `hi0…` (the state's bounds),
/// `ylo`, `yhi` (`.OUT` for each of several outputs: every lower bound, then every upper bound),
/// `consistent` (of every output at once).
fn interval_columns(prefix: &str, n: usize, outputs: &[&str]) -> Vec<String> {
    let mut c: Vec<String> = (0..n).map(|i| format!("{prefix}.lo{i}")).collect();
    c.extend((0..n).map(|i| format!("{prefix}.hi{i}")));
    c.extend(per_output(&format!("{prefix}.ylo"), outputs));
    c.extend(per_output(&format!("{prefix}.yhi"), outputs));
    c.push(format!("{prefix}.consistent"));
    c
}

/// The fields of [`interval_columns`] at sample `k` for hypothesis `i`.
fn interval_fields(tr: &Trace, k: usize, i: usize, q: usize, out: &mut Vec<CsvField>) {
    let (lo, hi) = &tr.bounds[k][i];
    out.extend(lo.iter().chain(hi.iter()).map(|&v| CsvField::Number(v)));
    let envelope = &tr.envelopes[k][i * q..(i + 1) * q];
    out.extend(envelope.iter().map(|&(ylo, _)| CsvField::Number(ylo)));
    out.extend(envelope.iter().map(|&(_, yhi)| CsvField::Number(yhi)));
    out.push(CsvField::Flag(tr.consistent[k][i]));
}

impl BankObservers for IntervalObservers {
    fn kind(&self) -> &'static dyn Kind {
        &Interval
    }

    /// See [`run_interval`].
    fn run(&self, plant: &Plant, design: &BankDesign, traj: &Trajectory, trace: bool) -> BankRun {
        run_interval(
            plant,
            design,
            (&self.observers, &self.held),
            &self.decision,
            traj,
            trace,
        )
    }

    /// In lanes ([`dyndiag_observers::IntervalLanes`]) for one input and one output (a frozen
    /// sensor's hypothesis included) and trajectories of one length with finite samples.
    fn run_block(&self, plant: &Plant, design: &BankDesign, trajs: &[Trajectory]) -> Option<Vec<BankRun>> {
        let held: Vec<bool> = self.held.iter().map(Option::is_some).collect();
        crate::batch_interval::interval_block(plant, design, (&self.observers, &self.decision, &held), trajs)
    }

    /// Per hypothesis its gain, the condition number of its change of coordinates T and T's rows,
    /// and the predicted steady-state width of every output's envelope and of the state's box.
    fn describe(
        &self,
        plant: &Plant,
        _design: &BankDesign,
        hyps: &[Hypothesis],
        out: &mut dyn io::Write,
    ) -> io::Result<()> {
        for (hy, o) in hyps.iter().zip(&self.observers) {
            if describe_held(plant, hy, "no state bounds", out)? {
                continue;
            }
            let mut names: Vec<&String> = plant.output_names.iter().collect();
            if let Some(c) = hy.frozen {
                names.remove(c);
            }
            let ss = o.steady_state();
            writeln!(out, "  {:<10} L = {}", hy.name, fmt_gain(o.gain()))?;
            writeln!(out, "  {:<10} cond(T) = {:.3e}", "", o.cond_t())?;
            for r in 0..o.t().nrows() {
                writeln!(out, "  {:<10} T[{r}] = {}", "", fmt_vec(o.t().row(r).iter()))?;
            }
            // every output's width, each by its name (one output: `y`)
            let widths = if plant.q() == 1 {
                format!("y {:.3e}", ss.y)
            } else {
                let each: Vec<String> = names
                    .iter()
                    .zip(ss.outputs.iter())
                    .map(|(n, w)| format!("{n} {w:.3e}"))
                    .collect();
                each.join(", ")
            };
            writeln!(
                out,
                "  {:<10} predicted steady-state width: {widths}, x {}",
                "",
                fmt_vec(ss.x.iter())
            )?;
        }
        Ok(())
    }

    fn csv_columns(&self, prefix: &str, n: usize, outputs: &[&str]) -> Vec<String> {
        interval_columns(prefix, n, outputs)
    }

    fn csv_fields(&self, trace: &Trace, k: usize, i: usize, q: usize, out: &mut Vec<CsvField>) {
        interval_fields(trace, k, i, q, out);
    }

    /// None for a frozen sensor's hypothesis (its observer has one output fewer).
    fn point_gain(&self, j: usize) -> Option<Vec<DVector<f64>>> {
        if self.held.get(j)?.is_some() {
            return None;
        }
        let g = self.observers.get(j)?.gain();
        Some(g.column_iter().map(|c| c.into_owned()).collect())
    }

    /// A frozen sensor's held output has an envelope of width 0 (the previous reading).
    fn steady_half_widths(&self, j: usize) -> Option<(Vec<f64>, f64)> {
        let ss = self.observers.get(j)?.steady_state();
        let each: Vec<f64> = ss.outputs.iter().map(|w| 0.5 * w).collect();
        match self.held.get(j)? {
            // one output, held: nothing else is observed
            Some(hd) if hd.outputs == 1 => Some((vec![0.0], 0.0)),
            Some(hd) => {
                let mut full = Vec::new();
                with_channel(&each, hd.channel, 0.0, &mut full);
                let widest = full.iter().copied().fold(0.0, f64::max);
                Some((full, widest))
            }
            None => Some((each, 0.5 * ss.y)),
        }
    }
}

impl BankObservers for TangObservers {
    fn kind(&self) -> &'static dyn Kind {
        &TangInterval
    }

    /// See [`run_interval`].
    fn run(&self, plant: &Plant, design: &BankDesign, traj: &Trajectory, trace: bool) -> BankRun {
        run_interval(plant, design, (&self.observers, &[]), &self.decision, traj, trace)
    }

    /// In lanes ([`dyndiag_observers::TangLanes`]) for trajectories of one length with finite
    /// samples.
    fn run_block(&self, plant: &Plant, design: &BankDesign, trajs: &[Trajectory]) -> Option<Vec<BankRun>> {
        crate::batch_interval::tang_block(plant, design, (&self.observers, &self.decision), trajs)
    }

    /// Per hypothesis its gain and the predicted steady-state half-widths of the output's envelope
    /// and of the state's box.
    fn describe(
        &self,
        _plant: &Plant,
        _design: &BankDesign,
        hyps: &[Hypothesis],
        out: &mut dyn io::Write,
    ) -> io::Result<()> {
        for (hy, o) in hyps.iter().zip(&self.observers) {
            let ss = o.steady_state();
            writeln!(out, "  {:<10} L = {}", hy.name, fmt_vec(o.gain().iter()))?;
            writeln!(
                out,
                "  {:<10} predicted steady-state half-width: y ±{:.3e}, x ±{}",
                "",
                ss.y,
                fmt_vec(ss.x.iter())
            )?;
        }
        Ok(())
    }

    fn csv_columns(&self, prefix: &str, n: usize, outputs: &[&str]) -> Vec<String> {
        interval_columns(prefix, n, outputs)
    }

    fn csv_fields(&self, trace: &Trace, k: usize, i: usize, q: usize, out: &mut Vec<CsvField>) {
        interval_fields(trace, k, i, q, out);
    }

    fn point_gain(&self, j: usize) -> Option<Vec<DVector<f64>>> {
        Some(vec![self.observers.get(j)?.gain().clone()])
    }

    /// The Tang observer reports its half-width itself.
    fn steady_half_widths(&self, j: usize) -> Option<(Vec<f64>, f64)> {
        let y = self.observers.get(j)?.steady_state().y;
        Some((vec![y], y))
    }
}

/// The box a rejected observer of an interval bank restarts from (`reinit` other than `never`,
/// unless `from-consistent` applies): the hull of every observer's current bounds (components
/// with a non-finite end left out; the initial box where none is finite), widened on each side by
/// half the initial box `(x_lo, x_hi)`. A heuristic: the guarantee holds between
/// re-initialisations. `O(observers · n)`.
pub fn restart_box<'a>(
    (x_lo, x_hi): (&DVector<f64>, &DVector<f64>),
    bounds: impl Iterator<Item = (&'a [f64], &'a [f64])>,
) -> (DVector<f64>, DVector<f64>) {
    let n = x_lo.len();
    let mut lo = DVector::from_element(n, f64::INFINITY);
    let mut hi = DVector::from_element(n, f64::NEG_INFINITY);
    for (l, u) in bounds {
        for r in 0..n {
            if l[r].is_finite() && u[r].is_finite() {
                lo[r] = lo[r].min(l[r]);
                hi[r] = hi[r].max(u[r]);
            }
        }
    }
    for r in 0..n {
        let half = 0.5 * (x_hi[r] - x_lo[r]);
        if !lo[r].is_finite() {
            lo[r] = x_lo[r];
            hi[r] = x_hi[r];
        }
        lo[r] -= half;
        hi[r] += half;
    }
    (lo, hi)
}

/// An interval bank's decision from its candidates (hypotheses neither rejected since the previous
/// instant nor in their guard, in order): `unique-consistent` decides the only one; none or several
/// is undetermined. `O(1)`.
pub fn interval_decision(rule: &IntervalRule, mut candidates: impl Iterator<Item = usize>) -> Option<usize> {
    match rule {
        IntervalRule::UniqueConsistent => match (candidates.next(), candidates.next()) {
            (Some(i), None) => Some(i),
            _ => None,
        },
        _ => None,
    }
}

/// An interval bank's run, for any bounding observer.
///
/// Every observer starts from the initial box. A hypothesis is *rejected* when the measurement
/// leaves its output envelope (widened by ±V; with several outputs, when any output leaves its
/// own). With `reinit = on-inconsistency` a rejected observer restarts at once from
/// [`restart_box`] and takes no part in decisions for `reinit_guard` seconds. With `reinit =
/// from-consistent` (interacting observers), when exactly one hypothesis stays consistent the
/// rejected ones restart from its box instead; otherwise as `on-inconsistency`. At each decision
/// instant after the guard the decided state is the unique hypothesis neither rejected since the
/// previous instant nor in its guard; none or several is undetermined.
///
/// A frozen sensor's hypothesis (`held`, empty when there is none) is consistent while its held
/// output repeats the previous reading exactly ([`Held`]: the envelope is that reading) and its
/// observer of the other outputs, if any, is consistent with them; that observer restarts only when
/// it is itself inconsistent (its box holds whether the sensor is frozen or not); with one output
/// the hypothesis has no box (NaN in the trace; it takes no part in the hull of the restart boxes
/// and gives none).
///
/// `O(samples · hypotheses · n²)`.
pub fn run_interval<O: BoundingObserver + Clone>(
    plant: &Plant,
    design: &BankDesign,
    (obs, held): (&[O], &[Option<Held>]),
    dec: &IntervalDecision,
    traj: &Trajectory,
    trace: bool,
) -> BankRun {
    let offsets: &[Offsets] = &design.offsets;
    let h = plant.simulation.sample_time;
    let samples = traj.t.len();
    let (guard, every) = decision_instants(&design.bank.decision, h, samples);
    let x_lo = &DVector::from_vec(plant.initial.lo.clone());
    let x_hi = &DVector::from_vec(plant.initial.hi.clone());
    let mut tr = trace.then(Trace::default);
    let mut decisions = Vec::new();
    let mut obs = obs.to_vec();
    for o in &mut obs {
        let _ = o.reset(x_lo, x_hi);
    }
    let mut held: Vec<Option<Held>> = (0..obs.len()).map(|i| held.get(i).copied().flatten()).collect();
    let guard_len = (dec.reinit_guard / h).round() as usize;
    let (p, q) = (traj.inputs, traj.outputs);
    let siso = p == 1 && q == 1;
    // an observer with a box of the state: all but a frozen sensor's hypothesis of one output
    let boxed: Vec<bool> = held.iter().map(|hd| hd.is_none() || q > 1).collect();
    let (mut ub, mut yb) = (vec![0.0; p], vec![0.0; q]);
    let (mut ylo, mut yhi) = (vec![0.0; q], vec![0.0; q]);
    let (mut yr, mut rlo, mut rhi) = (
        Vec::new(),
        vec![0.0; q.saturating_sub(1)],
        vec![0.0; q.saturating_sub(1)],
    );
    let mut full = Vec::new();
    let nan = DVector::from_element(plant.n(), f64::NAN);
    let mut rejected = vec![false; obs.len()];
    let mut guarded_until = vec![0usize; obs.len()];
    let mut current = None;
    for k in 0..samples {
        if let Some(t) = tr.as_mut() {
            // The bounds of x_k and the envelope y_k is tested against: before the step.
            t.bounds.push(
                obs.iter()
                    .zip(&boxed)
                    .map(|(o, &b)| match b {
                        true => (o.bounds().0.clone(), o.bounds().1.clone()),
                        false => (nan.clone(), nan.clone()),
                    })
                    .collect(),
            );
            let mut env = Vec::with_capacity(obs.len() * q);
            for (o, hd) in obs.iter().zip(&held) {
                match hd {
                    Some(hd) if q == 1 => env.push(hd.envelope()),
                    Some(hd) => {
                        o.output_bounds_vec(&mut rlo, &mut rhi);
                        let pairs: Vec<(f64, f64)> = rlo.iter().copied().zip(rhi.iter().copied()).collect();
                        with_channel(&pairs, hd.channel, hd.envelope(), &mut full);
                        env.extend_from_slice(&full);
                    }
                    None if siso => env.push(o.output_bounds()),
                    // hypothesis after hypothesis, output after output
                    None => {
                        o.output_bounds_vec(&mut ylo, &mut yhi);
                        env.extend(ylo.iter().copied().zip(yhi.iter().copied()));
                    }
                }
            }
            // In the measurement's terms: an observer of a sensor bias b tests y − b.
            for (i, o) in offsets.iter().enumerate().filter(|(_, o)| o.output != 0.0) {
                if let Some((lo, hi)) = env.get_mut(i * q + o.output_channel) {
                    *lo += o.output;
                    *hi += o.output;
                }
            }
            t.envelopes.push(env);
        }
        let mut cons = Vec::with_capacity(obs.len());
        // whose observer restarts: an inconsistent one, but for a frozen sensor's hypothesis only
        // when its observer of the other outputs is (a changed reading of the held output says
        // nothing against that observer's box, which holds whether the sensor is frozen or not)
        let mut restart = Vec::with_capacity(obs.len());
        for (i, o) in obs.iter_mut().enumerate() {
            let (ok, own) = if let Some(hd) = held[i].as_mut() {
                let (_, same) = hd.step(traj.y_at(k));
                let others = q == 1 || {
                    seen_channels(offsets, i, (traj.u_at(k), traj.y_at(k)), &mut ub, &mut yb);
                    without_channel(&yb, hd.channel, &mut yr);
                    o.step_vec(&ub, &yr, &mut rlo, &mut rhi).unwrap_or(false)
                };
                (same && others, others)
            } else if siso {
                let (u_i, y_i) = seen(offsets, i, traj.u[k], traj.y[k]);
                let ok = o.step(u_i, y_i).map(|c| c.consistent).unwrap_or(false);
                (ok, ok)
            } else {
                seen_channels(offsets, i, (traj.u_at(k), traj.y_at(k)), &mut ub, &mut yb);
                let ok = o.step_vec(&ub, &yb, &mut ylo, &mut yhi).unwrap_or(false);
                (ok, ok)
            };
            cons.push(ok);
            restart.push(!own);
            if !ok {
                rejected[i] = true;
            }
        }
        let consistent: Vec<usize> = (0..obs.len()).filter(|&i| cons[i]).collect();
        if dec.reinit == Reinit::FromConsistent
            && consistent.len() == 1
            && consistent.len() < obs.len()
            && boxed[consistent[0]]
        {
            // Interaction: the rejected hypotheses restart from the one consistent hypothesis's box,
            // which contains the state if that hypothesis is true; no guard (the box is as tight).
            let (l, u) = obs[consistent[0]].bounds();
            let (l, u) = (l.clone(), u.clone());
            for (i, o) in obs.iter_mut().enumerate() {
                if restart[i] {
                    let _ = o.reset(&l, &u);
                    guarded_until[i] = k + guard_len;
                }
            }
        } else if dec.reinit != Reinit::Never && restart.iter().any(|&r| r) {
            let (lo, hi) = restart_box(
                (x_lo, x_hi),
                obs.iter()
                    .zip(&boxed)
                    .filter(|(_, b)| **b)
                    .map(|(o, _)| (o.bounds().0.as_slice(), o.bounds().1.as_slice())),
            );
            for (i, o) in obs.iter_mut().enumerate() {
                if restart[i] {
                    let _ = o.reset(&lo, &hi);
                    guarded_until[i] = k + guard_len;
                }
            }
        }
        if k >= guard && (k - guard) % every == 0 {
            let decided = interval_decision(
                &dec.rule,
                (0..obs.len()).filter(|&i| !rejected[i] && k >= guarded_until[i]),
            );
            current = decided;
            decisions.push(DecisionRecord {
                k,
                decided,
                truth: traj.truth[k],
            });
            // A rejection lasts until the next instant, unless nothing re-initialises the observer:
            // then its bounds are no longer guaranteed and the hypothesis stays rejected.
            if dec.reinit != Reinit::Never {
                rejected.iter_mut().for_each(|r| *r = false);
            }
        }
        if let Some(t) = tr.as_mut() {
            t.consistent.push(cons);
            t.decision.push(current);
        }
    }
    BankRun {
        decisions,
        undetermined: dec.undetermined,
        trace: tr,
    }
}
