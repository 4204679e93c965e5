//! The `luenberger` kind: one Luenberger observer x̂' = F x̂ + G u + L (y − H x̂) per hypothesis,
//! decided on the windowed RMS of the residuals.

use std::io;
use std::sync::Arc;

use dyndiag_observers::{LuenbergerObserver, PointObserver};
use dyndiag_plant::{Decision, LuenbergerDecision, LuenbergerRule, Plant, PointDisturbance, Undetermined};
use nalgebra::DVector;

use super::{
    BankObservers, CsvField, DesignInput, Held, Kind, describe_held, fmt_gain, held_of, observed_rows,
    per_output, settings_of, with_channel, without_channel,
};
use crate::bank::{
    BankDesign, BankError, BankRun, DecisionRecord, Trace, decision_instants, seen, seen_channels,
};
use crate::scenario::{Hypothesis, Trajectory};

/// The `luenberger` kind.
#[derive(Clone, Copy, Debug)]
pub struct Luenberger;

impl Kind for Luenberger {
    fn name(&self) -> &'static str {
        "luenberger"
    }

    fn summary(&self) -> &'static str {
        "Luenberger observers, decided on the windowed RMS of their residuals"
    }

    /// Each hypothesis's observer placed at the bank's poles ([`LuenbergerObserver::new`], q
    /// outputs through the Sylvester route); with `disturbance = "feed-forward"` the harmonics'
    /// known part fed forward ([`LuenbergerObserver::with_forcing`]). `O(hypotheses · n³)`.
    fn design(&self, input: &DesignInput<'_>) -> Result<Arc<dyn BankObservers>, BankError> {
        let dec = settings_of(input, |d| match d {
            Decision::Luenberger(d) => Some(d),
            _ => None,
        })?;
        let observers = input
            .hyps
            .iter()
            .zip(input.models)
            .map(|(hy, m)| {
                // a frozen sensor's observer measures the other outputs only
                let h = observed_rows(hy);
                let o = LuenbergerObserver::new(m, &h, &input.bank.poles).map_err(input.design_error(hy))?;
                match dec.disturbance {
                    PointDisturbance::None => Ok(o),
                    PointDisturbance::FeedForward => o
                        .with_forcing(&input.forcing(hy)?)
                        .map_err(input.design_error(hy)),
                }
            })
            .collect::<Result<_, _>>()?;
        Ok(Arc::new(LuenbergerObservers {
            observers,
            decision: dec.clone(),
            held: held_of(input.hyps),
        }))
    }

    fn models_frozen_sensors(&self) -> bool {
        true
    }
}

/// The observers of a Luenberger bank and its decision settings.
#[derive(Clone, Debug)]
pub struct LuenbergerObservers {
    /// One observer per hypothesis.
    pub observers: Vec<LuenbergerObserver>,
    /// The bank's decision rule.
    pub decision: LuenbergerDecision,
    /// Per hypothesis, the held reading of a frozen sensor (`None` for every other hypothesis).
    pub held: Vec<Option<Held>>,
}

impl BankObservers for LuenbergerObservers {
    fn kind(&self) -> &'static dyn Kind {
        &Luenberger
    }

    /// Every observer starts from the centre of the initial box; the residual of each is evaluated
    /// as its RMS over the last `window` seconds (with several outputs, of `Σ_c (r_c/V_c)² / q`:
    /// each output in units of its noise bound). At each decision instant after the guard:
    /// `smallest-residual` decides the hypothesis with the smallest RMS; `threshold` the unique
    /// hypothesis whose RMS is at most threshold·V (threshold itself with several outputs; none or
    /// several: undetermined); `threshold-each` the unique hypothesis whose every output's windowed
    /// RMS, apart, is at most threshold·V_c. `O(samples · hypotheses · n (n + p + q))`.
    fn run(&self, plant: &Plant, design: &BankDesign, traj: &Trajectory, trace: bool) -> BankRun {
        let dec = &self.decision;
        let h = plant.simulation.sample_time;
        let samples = traj.t.len();
        let (guard, every) = decision_instants(&design.bank.decision, h, samples);
        let v = plant.noise[0].bound();
        let (p, q) = (traj.inputs, traj.outputs);
        let siso = p == 1 && q == 1;
        let vs: Vec<f64> = plant.noise.iter().map(|n| n.bound()).collect();
        let (mut ub, mut yb, mut rb) = (vec![0.0; p], vec![0.0; q], vec![0.0; q]);
        let mut decisions = Vec::new();
        let mut tr = trace.then(Trace::default);
        let mut obs = self.observers.clone();
        let mut held = self.held.clone();
        let centre = plant.initial.centre();
        for o in &mut obs {
            let _ = o.reset(&centre);
        }
        let w = ((dec.window / h).round() as usize).max(1);
        let mut ring = vec![vec![0.0f64; w]; obs.len()];
        let mut sum = vec![0.0f64; obs.len()];
        // A hypothesis with a sample in the window that rules it out — a frozen sensor's reading
        // that changed, an observer step that failed (a non-finite sample), a squared residual that
        // is not finite (a huge reading) — has an infinite RMS:
        // such samples are counted apart, so that the windowed sums stay finite and exact.
        let mut changed = vec![vec![false; w]; obs.len()];
        let mut changes = vec![0usize; obs.len()];
        // `threshold-each`: the windowed sum of every output's squared residual, apart
        let each = matches!(dec.rule, LuenbergerRule::ThresholdEach { .. });
        let (mut ring_each, mut sum_each) = if each {
            (
                vec![vec![0.0f64; w * q]; obs.len()],
                vec![vec![0.0f64; q]; obs.len()],
            )
        } else {
            (Vec::new(), Vec::new())
        };
        let (mut yr, mut rr, mut full) = (Vec::new(), vec![0.0; q.saturating_sub(1)], Vec::new());
        let nan = DVector::from_element(plant.n(), f64::NAN);
        let mut current = None;
        for k in 0..samples {
            if let Some(t) = tr.as_mut() {
                // x̂_k: the estimate before the step that takes in y_k (none for a frozen sensor's
                // hypothesis of one output).
                t.estimates.push(
                    obs.iter()
                        .zip(&held)
                        .map(|(o, hd)| match hd {
                            Some(_) if q == 1 => nan.clone(),
                            _ => o.estimate().clone(),
                        })
                        .collect(),
                );
            }
            let mut res = Vec::with_capacity(obs.len() * q);
            for (i, o) in obs.iter_mut().enumerate() {
                let slot = k % w;
                let (squared, mut change) = if let Some(hd) = held[i].as_mut() {
                    // a frozen sensor: the held reading's residual, the other outputs observed
                    let (r_c, same) = hd.step(traj.y_at(k));
                    let c = hd.channel;
                    if q == 1 {
                        res.push(r_c);
                        (0.0, !same)
                    } else {
                        seen_channels(&design.offsets, i, (traj.u_at(k), traj.y_at(k)), &mut ub, &mut yb);
                        without_channel(&yb, c, &mut yr);
                        let ok = o.step_vec(&ub, &yr, &mut rr).is_ok();
                        if !ok {
                            rr.fill(f64::INFINITY);
                        }
                        with_channel(&rr, c, 0.0, &mut full);
                        let (squared, out) = ruled_out(ok.then(|| normalised_square(&full, &vs)));
                        full[c] = r_c;
                        res.extend_from_slice(&full);
                        (squared, !same || out)
                    }
                } else if siso {
                    let (u, y) = seen(&design.offsets, i, traj.u[k], traj.y[k]);
                    match o.step(u, y) {
                        Ok(r) => {
                            res.push(r);
                            ruled_out(Some(r * r))
                        }
                        Err(_) => {
                            res.push(f64::INFINITY);
                            (0.0, true)
                        }
                    }
                } else {
                    seen_channels(&design.offsets, i, (traj.u_at(k), traj.y_at(k)), &mut ub, &mut yb);
                    let ok = o.step_vec(&ub, &yb, &mut rb).is_ok();
                    if !ok {
                        rb.fill(f64::INFINITY);
                    }
                    res.extend_from_slice(&rb);
                    ruled_out(ok.then(|| normalised_square(&rb, &vs)))
                };
                sum[i] += squared - ring[i][slot];
                ring[i][slot] = squared;
                if each {
                    // this hypothesis's q residuals, just pushed (a held output's change and a failed
                    // step count through `changes`, not here)
                    let r = &res[res.len() - q..];
                    for c in 0..q {
                        let x = if change || held[i].is_some_and(|hd| hd.channel == c) {
                            0.0
                        } else {
                            let (x, out) = ruled_out(Some(r[c] * r[c]));
                            change |= out;
                            x
                        };
                        let cell = &mut ring_each[i][slot * q + c];
                        sum_each[i][c] += x - *cell;
                        *cell = x;
                    }
                }
                changes[i] = changes[i] + usize::from(change) - usize::from(changed[i][slot]);
                changed[i][slot] = change;
            }
            if k >= guard && (k - guard) % every == 0 {
                let n = (k + 1).min(w) as f64;
                // one output: in its own units against V; several: in units of their bounds
                let v = if siso { v } else { 1.0 };
                let sums = sum
                    .iter()
                    .zip(&changes)
                    .map(|(&s, &c)| if c > 0 { f64::INFINITY } else { s });
                let decided = match &dec.rule {
                    LuenbergerRule::ThresholdEach { threshold, .. } => {
                        each_decision(*threshold, &sum_each, &changes, n, &vs)
                    }
                    rule => luenberger_decision(rule, sums, n, v),
                };
                current = decided;
                decisions.push(DecisionRecord {
                    k,
                    decided,
                    truth: traj.truth[k],
                });
            }
            if let Some(t) = tr.as_mut() {
                t.residuals.push(res);
                t.decision.push(current);
            }
        }
        BankRun {
            decisions,
            undetermined: luenberger_undetermined(dec),
            trace: tr,
        }
    }

    /// In lanes ([`crate::batch`]) for one input and one output (a frozen sensor's hypothesis
    /// included), the `smallest-residual` and `threshold` rules, and trajectories of one length
    /// with finite samples.
    fn run_block(&self, plant: &Plant, design: &BankDesign, trajs: &[Trajectory]) -> Option<Vec<BankRun>> {
        let held: Vec<bool> = self.held.iter().map(Option::is_some).collect();
        crate::batch::luenberger_block(plant, design, (&self.observers, &self.decision, &held), trajs)
    }

    /// Per hypothesis its gain L and the eigenvalues of A − L H (which are the discrete poles).
    fn describe(
        &self,
        plant: &Plant,
        design: &BankDesign,
        hyps: &[Hypothesis],
        out: &mut dyn io::Write,
    ) -> io::Result<()> {
        for (hy, (o, m)) in hyps.iter().zip(self.observers.iter().zip(&design.models)) {
            if describe_held(plant, hy, "no state estimate", out)? {
                continue;
            }
            let h = observed_rows(hy);
            let closed = &m.a - o.gain() * &h;
            let eig: Vec<String> = closed
                .complex_eigenvalues()
                .iter()
                .map(|c| format!("{:.6}{:+.6}i", c.re, c.im))
                .collect();
            writeln!(out, "  {:<10} L = {}", hy.name, fmt_gain(o.gain()))?;
            writeln!(
                out,
                "  {:<10} eig(A − L H) = [{}] (checked against the poles)",
                "",
                eig.join(", ")
            )?;
        }
        Ok(())
    }

    /// `BANK.HYP.xhat0…` (the estimate of every state), `BANK.HYP.residual` (`.OUT` for each of
    /// several outputs).
    fn csv_columns(&self, prefix: &str, n: usize, outputs: &[&str]) -> Vec<String> {
        let mut c: Vec<String> = (0..n).map(|i| format!("{prefix}.xhat{i}")).collect();
        c.extend(per_output(&format!("{prefix}.residual"), outputs));
        c
    }

    fn csv_fields(&self, trace: &Trace, k: usize, i: usize, q: usize, out: &mut Vec<CsvField>) {
        out.extend(trace.estimates[k][i].iter().map(|&v| CsvField::Number(v)));
        out.extend(
            trace.residuals[k][i * q..(i + 1) * q]
                .iter()
                .map(|&r| CsvField::Number(r)),
        );
    }

    /// None for a frozen sensor's hypothesis (its observer has one output fewer).
    fn point_gain(&self, j: usize) -> Option<Vec<DVector<f64>>> {
        if self.held.get(j)?.is_some() {
            return None;
        }
        let g = self.observers.get(j)?.gain();
        Some(g.column_iter().map(|c| c.into_owned()).collect())
    }

    fn residual_window(&self, step: f64) -> Option<usize> {
        Some(((self.decision.window / step).round() as usize).max(1))
    }
}

/// A sample's squared residual for the windowed sum, and whether it rules its hypothesis out
/// for the window instead: a failed step (`None`) or a square that is not finite (a reading so
/// large that its square overflows, or an estimate gone non-finite), whose infinite RMS must not
/// enter the sum (∞ − ∞ there is NaN, which reads as an RMS of 0). O(1).
#[inline]
fn ruled_out(squared: Option<f64>) -> (f64, bool) {
    match squared {
        Some(s) if s.is_finite() => (s, false),
        _ => (0.0, true),
    }
}

/// The squared residual of several outputs in units of their noise bounds, averaged over the
/// outputs: `Σ_c (r_c / V_c)² / q` (a zero bound counts as 1). Its windowed RMS is then compared
/// with `threshold` itself (V = 1 in [`luenberger_decision`]). O(q).
fn normalised_square(r: &[f64], v: &[f64]) -> f64 {
    let sum: f64 = r
        .iter()
        .zip(v)
        .map(|(&rc, &vc)| {
            let x = if vc > 0.0 { rc / vc } else { rc };
            x * x
        })
        .sum();
    sum / r.len().max(1) as f64
}

/// The `threshold-each` decision: the unique hypothesis neither with a changed held reading in the
/// window nor with any output's windowed RMS `√(max(sum_c, 0) / n)` above `threshold`·V_c (with
/// several outputs a zero bound counts as 1, as in [`normalised_square`]; with one, V itself, as
/// `threshold` compares it). `O(hypotheses · q)`.
fn each_decision(threshold: f64, sums: &[Vec<f64>], changes: &[usize], n: f64, v: &[f64]) -> Option<usize> {
    let one = v.len() == 1;
    let quiet = |i: usize| {
        changes[i] == 0
            && sums[i].iter().zip(v).all(|(&s, &vc)| {
                let bound = if vc > 0.0 || one { vc } else { 1.0 };
                (s.max(0.0) / n).sqrt() <= threshold * bound
            })
    };
    let mut quiet = (0..sums.len()).filter(|&i| quiet(i));
    match (quiet.next(), quiet.next()) {
        (Some(i), None) => Some(i),
        _ => None,
    }
}

/// How a Luenberger bank's undetermined decisions count.
pub(crate) fn luenberger_undetermined(dec: &LuenbergerDecision) -> Undetermined {
    match &dec.rule {
        LuenbergerRule::Threshold { undetermined, .. }
        | LuenbergerRule::ThresholdEach { undetermined, .. } => *undetermined,
        _ => Undetermined::Error,
    }
}

/// A Luenberger bank's decision from the windowed sums of squared residuals of its hypotheses
/// (`n` samples in the window, noise bound `v`): the RMS of each is `√(max(sum, 0) / n)`;
/// `smallest-residual` decides the first hypothesis with the smallest RMS (by `total_cmp`; none when
/// no RMS is finite), `threshold` the unique one with RMS ≤ threshold·V. O(hypotheses), no
/// allocation.
pub(crate) fn luenberger_decision(
    rule: &LuenbergerRule,
    sums: impl Iterator<Item = f64>,
    n: f64,
    v: f64,
) -> Option<usize> {
    let rms = sums.map(|s| (s.max(0.0) / n).sqrt());
    match rule {
        // none finite (every hypothesis ruled out in the window): undetermined
        LuenbergerRule::SmallestResidual => rms
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .filter(|(_, r)| r.is_finite())
            .map(|(i, _)| i),
        LuenbergerRule::Threshold { threshold, .. } => {
            let mut quiet = rms.enumerate().filter(|&(_, r)| r <= threshold * v);
            match (quiet.next(), quiet.next()) {
                (Some((i, _)), None) => Some(i),
                _ => None,
            }
        }
        _ => None,
    }
}
