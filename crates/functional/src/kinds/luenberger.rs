//! The `luenberger` kind: one Luenberger observer x̂' = F x̂ + G u + L (y − H x̂) per hypothesis,
//! decided on the windowed RMS of the residuals.

use std::io;
use std::sync::Arc;

use dyndiag_observers::{LuenbergerObserver, PointObserver};
use dyndiag_plant::{Decision, LuenbergerDecision, LuenbergerRule, Plant, PointDisturbance, Undetermined};
use nalgebra::DVector;

use super::{
    BankObservers, CsvField, DesignInput, Held, Kind, fmt_gain, held_of, per_output, settings_of,
    with_channel, without_channel,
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
                let o = LuenbergerObserver::new(m, &hy.lti.h, &input.bank.poles)
                    .map_err(input.design_error(hy))?;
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
    /// several: undetermined). `O(samples · hypotheses · n (n + p + q))`.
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
        // A frozen-sensor hypothesis whose reading changed within the window is out (an infinite
        // RMS): its changes are counted apart, so that the sums stay exact.
        let mut changed = vec![vec![false; w]; obs.len()];
        let mut changes = vec![0usize; obs.len()];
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
                let (squared, change) = if let Some(hd) = held[i].as_mut() {
                    // a frozen sensor: the held reading's residual, the other outputs observed
                    let (r_c, same) = hd.step(traj.y_at(k));
                    let c = hd.channel;
                    if q == 1 {
                        res.push(r_c);
                        (0.0, !same)
                    } else {
                        seen_channels(&design.offsets, i, (traj.u_at(k), traj.y_at(k)), &mut ub, &mut yb);
                        without_channel(&yb, c, &mut yr);
                        if o.step_vec(&ub, &yr, &mut rr).is_err() {
                            rr.fill(f64::INFINITY);
                        }
                        with_channel(&rr, c, 0.0, &mut full);
                        let squared = normalised_square(&full, &vs);
                        full[c] = r_c;
                        res.extend_from_slice(&full);
                        (squared, !same)
                    }
                } else if siso {
                    let (u, y) = seen(&design.offsets, i, traj.u[k], traj.y[k]);
                    let r = o.step(u, y).unwrap_or(f64::INFINITY);
                    res.push(r);
                    (r * r, false)
                } else {
                    seen_channels(&design.offsets, i, (traj.u_at(k), traj.y_at(k)), &mut ub, &mut yb);
                    if o.step_vec(&ub, &yb, &mut rb).is_err() {
                        rb.fill(f64::INFINITY);
                    }
                    res.extend_from_slice(&rb);
                    (normalised_square(&rb, &vs), false)
                };
                sum[i] += squared - ring[i][slot];
                ring[i][slot] = squared;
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
                let decided = luenberger_decision(&dec.rule, sums, n, v);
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

    /// In lanes ([`crate::batch`]) for one input and one output, the `smallest-residual` and
    /// `threshold` rules, and trajectories of one length with finite samples.
    fn run_block(&self, plant: &Plant, design: &BankDesign, trajs: &[Trajectory]) -> Option<Vec<BankRun>> {
        if self.held.iter().any(Option::is_some) {
            // a frozen sensor's hypothesis: one run at a time
            return None;
        }
        crate::batch::luenberger_block(plant, design, (&self.observers, &self.decision), trajs)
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
            if let Some(c) = hy.frozen {
                let name = &plant.output_names[c];
                if plant.q() == 1 {
                    writeln!(
                        out,
                        "  {:<10} output {name} held at its last reading (no state estimate)",
                        hy.name
                    )?;
                    continue;
                }
                writeln!(
                    out,
                    "  {:<10} output {name} held at its last reading; the others observed:",
                    hy.name
                )?;
            }
            let h = match hy.frozen {
                Some(c) => hy.lti.h.clone().remove_row(c),
                None => hy.lti.h.clone(),
            };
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

/// How a Luenberger bank's undetermined decisions count.
pub(crate) fn luenberger_undetermined(dec: &LuenbergerDecision) -> Undetermined {
    match &dec.rule {
        LuenbergerRule::Threshold { undetermined, .. } => *undetermined,
        _ => Undetermined::Error,
    }
}

/// A Luenberger bank's decision from the windowed sums of squared residuals of its hypotheses
/// (`n` samples in the window, noise bound `v`): the RMS of each is `√(max(sum, 0) / n)`;
/// `smallest-residual` decides the first hypothesis with the smallest RMS (by `total_cmp`),
/// `threshold` the unique one with RMS ≤ threshold·V. O(hypotheses), no allocation.
pub(crate) fn luenberger_decision(
    rule: &LuenbergerRule,
    sums: impl Iterator<Item = f64>,
    n: f64,
    v: f64,
) -> Option<usize> {
    let rms = sums.map(|s| (s.max(0.0) / n).sqrt());
    match rule {
        LuenbergerRule::SmallestResidual => {
            rms.enumerate().min_by(|a, b| a.1.total_cmp(&b.1)).map(|(i, _)| i)
        }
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
