//! The `kalman` kind: one Kalman filter per hypothesis on the plant augmented with a disturbance
//! and noise model, decided on the likelihoods of their innovations (`posterior`, `glr` or
//! `tracks`).

use std::io;
use std::sync::Arc;

use dyndiag_plant::{
    Bank, Decision, KalmanDecision, KalmanDisturbance, KalmanRule, Plant, Tunable, Undetermined,
};

use super::{BankObservers, CsvField, DesignInput, Kind, settings_of};
use crate::bank::{BankDesign, BankError, BankRun, DecisionRecord, Trace, decision_instants};
use crate::scenario::{Hypothesis, Trajectory};
use crate::stochastic::{
    DisturbanceModel, GlrSettings, KalmanBank, TrackSettings, run_glr, run_glr_channels, run_posterior,
    run_posterior_channels, run_posterior_runs, run_tracks, run_tracks_channels,
};

/// The `kalman` kind.
#[derive(Clone, Copy, Debug)]
pub struct Kalman;

/// The settings of a Kalman bank.
fn kalman_settings(bank: &Bank) -> Option<&KalmanDecision> {
    match &bank.decision {
        Decision::Kalman(d) => Some(d),
        _ => None,
    }
}

/// The disturbance model of a Kalman bank's settings.
pub(crate) fn kalman_model(k: &KalmanDecision) -> DisturbanceModel {
    match k.disturbance {
        KalmanDisturbance::Harmonics { drift } => DisturbanceModel::Harmonics { drift },
        KalmanDisturbance::Band { band, order } => DisturbanceModel::Band { band, order },
    }
}

impl Kind for Kalman {
    fn name(&self) -> &'static str {
        "kalman"
    }

    fn summary(&self) -> &'static str {
        "Kalman filters on the plant augmented with its disturbance and noise model, decided on their likelihoods"
    }

    /// Not assessed: a Kalman design is `O(N³)` in the augmented state, and its gains change with
    /// time.
    fn in_outlook(&self) -> bool {
        false
    }

    /// Ten dense matrices of the augmented dimension N ([`crate::stochastic::augmented_dim`])
    /// and the gain schedule (at most [`dyndiag_observers::MAX_SCHEDULE_BYTES`], and at most a
    /// gain per sample).
    fn extra_design_bytes(&self, plant: &Plant, bank: &Bank) -> u64 {
        let Some(k) = kalman_settings(bank) else {
            return 0;
        };
        let big = crate::stochastic::augmented_dim(plant, &kalman_model(k)) as u64 + 1;
        let q = plant.q() as u64;
        let samples = plant.simulation.samples() as u64;
        // a gain a step: n + 5 numbers with one output, N q + q² + 8 with several
        let per_step = if q == 1 {
            8 * big + 40
        } else {
            8 * (big * q + q * q) + 64
        };
        let schedule = (dyndiag_observers::MAX_SCHEDULE_BYTES as u64).min(samples * per_step);
        10 * 8 * big * big + schedule
    }

    /// The switch penalty of `tracks` (nats), the threshold of `glr` (nats), the switch
    /// probability of `posterior`.
    fn tuning_grid(&self, bank: &Bank) -> Option<(&'static [f64], f64)> {
        match kalman_settings(bank)?.rule {
            KalmanRule::Tracks {
                penalty: Tunable::Tune,
                ..
            } => Some((&[2.0, 4.0, 7.0, 10.0, 14.0], 4.0)),
            KalmanRule::Glr {
                threshold: Tunable::Tune,
                ..
            } => Some((&[4.0, 6.0, 8.0, 12.0, 16.0], 8.0)),
            KalmanRule::Posterior {
                switch_probability: Tunable::Tune,
            } => Some((&[1e-4, 1e-3, 1e-2], 1e-3)),
            _ => None,
        }
    }

    /// [`KalmanBank::design`]: the augmented model of every hypothesis at the design's level and
    /// its filter (one output) or predictor (several), time-varying from the prior for the run's
    /// samples. `O(hypotheses · N³)` plus the schedule.
    fn design(&self, input: &DesignInput<'_>) -> Result<Arc<dyn BankObservers>, BankError> {
        let dec = settings_of(input, |d| match d {
            Decision::Kalman(d) => Some(d),
            _ => None,
        })?;
        let plant = input.plant;
        let kalman = KalmanBank::design(
            plant,
            input.hyps,
            &kalman_model(dec),
            input.disturbance_scale,
            plant.simulation.samples(),
        )
        .map_err(|(i, source)| BankError::Kalman {
            bank: input.bank.name.clone(),
            hypothesis: input.hyps[i].name.clone(),
            source,
        })?;
        Ok(Arc::new(KalmanObservers {
            kalman,
            decision: dec.clone(),
        }))
    }
}

/// The filters of a Kalman bank and its decision settings.
#[derive(Clone, Debug)]
pub struct KalmanObservers {
    /// The filters (one input and one output) or predictors (several) of every hypothesis.
    pub kalman: KalmanBank,
    /// The bank's decision rule.
    pub decision: KalmanDecision,
}

impl BankObservers for KalmanObservers {
    fn kind(&self) -> &'static dyn Kind {
        &Kalman
    }

    /// The rule's decisions ([`run_posterior`], [`run_glr`], [`run_tracks`]; several inputs or
    /// outputs: [`run_posterior_channels`], [`run_glr_channels`], [`run_tracks_channels`]); a trace
    /// holds the decision at every sample only.
    fn run(&self, plant: &Plant, design: &BankDesign, traj: &Trajectory, trace: bool) -> BankRun {
        let kb = &self.kalman;
        let h = plant.simulation.sample_time;
        let samples = traj.t.len();
        let (guard, every) = decision_instants(&design.bank.decision, h, samples);
        let (p, q) = (traj.inputs, traj.outputs);
        let steps = |secs: f64| ((secs / h).round() as usize).max(1);
        let (list, per_sample) = match self.decision.rule {
            // several inputs or outputs: the predictors
            KalmanRule::Posterior { switch_probability } if !kb.predictors.is_empty() => {
                run_posterior_channels(
                    kb,
                    (&traj.u, &traj.y),
                    (p, q),
                    design.tunable(switch_probability),
                    (guard, every),
                )
            }
            KalmanRule::Tracks {
                penalty,
                grid,
                tracks,
                merge_after,
            } => {
                let settings = TrackSettings {
                    penalty: design.tunable(penalty),
                    grid: steps(grid),
                    tracks,
                    merge_after: steps(merge_after),
                    guard,
                    every,
                };
                if kb.predictors.is_empty() {
                    run_tracks(kb, &traj.u, &traj.y, &settings)
                } else {
                    run_tracks_channels(kb, (&traj.u, &traj.y), (p, q), &settings)
                }
            }
            KalmanRule::Glr {
                threshold,
                window,
                restart_every,
            } => {
                let settings = GlrSettings {
                    threshold: design.tunable(threshold),
                    window: steps(window),
                    restart_every: steps(restart_every),
                    guard,
                    every,
                };
                if kb.predictors.is_empty() {
                    run_glr(kb, &traj.u, &traj.y, &settings)
                } else {
                    run_glr_channels(kb, (&traj.u, &traj.y), (p, q), &settings)
                }
            }
            KalmanRule::Posterior { switch_probability } => run_posterior(
                kb,
                &traj.u,
                &traj.y,
                design.tunable(switch_probability),
                guard,
                every,
            ),
            _ => (Vec::new(), vec![None; samples]),
        };
        let decisions = records(list, traj);
        let trace = trace.then(|| Trace {
            decision: per_sample,
            ..Trace::default()
        });
        BankRun {
            decisions,
            undetermined: Undetermined::Error,
            trace,
        }
    }

    /// The `posterior` rule of one input and one output advances the block's runs together, one
    /// column per run ([`run_posterior_runs`]), when the runs have one length and finite samples.
    fn run_block(&self, plant: &Plant, design: &BankDesign, trajs: &[Trajectory]) -> Option<Vec<BankRun>> {
        let KalmanRule::Posterior { switch_probability } = self.decision.rule else {
            return None;
        };
        let first = trajs.first()?;
        if !plant.is_siso() || !trajs.iter().all(|t| t.truth.len() == t.y.len()) {
            return None;
        }
        let h = plant.simulation.sample_time;
        let (guard, every) = decision_instants(&design.bank.decision, h, first.t.len());
        let runs: Vec<(&[f64], &[f64])> = trajs.iter().map(|t| (&t.u[..], &t.y[..])).collect();
        let all = run_posterior_runs(
            &self.kalman,
            &runs,
            design.tunable(switch_probability),
            guard,
            every,
        )?;
        Some(
            all.into_iter()
                .zip(trajs)
                .map(|(list, traj)| BankRun {
                    decisions: records(list, traj),
                    undetermined: Undetermined::Error,
                    trace: None,
                })
                .collect(),
        )
    }

    /// It accepts a hypothesis at every sample (its trace holds only that).
    fn decides_every_sample(&self) -> bool {
        true
    }

    /// Per hypothesis the dimension of its augmented state and the steady-state standard deviation
    /// of its innovation (of every output's, by name, with several).
    fn describe(
        &self,
        plant: &Plant,
        _design: &BankDesign,
        hyps: &[Hypothesis],
        out: &mut dyn io::Write,
    ) -> io::Result<()> {
        let kb = &self.kalman;
        for (hy, f) in hyps.iter().zip(&kb.filters) {
            writeln!(
                out,
                "  {:<10} augmented state {} (plant {}), steady-state innovation std {:.3e}",
                hy.name,
                f.covariance().nrows(),
                plant.n(),
                f.innovation_variance_steady().sqrt()
            )?;
        }
        for (hy, f) in hyps.iter().zip(&kb.predictors) {
            let s = f.innovation_covariance_steady();
            let each: Vec<String> = plant
                .output_names
                .iter()
                .enumerate()
                .map(|(c, n)| format!("{n} {:.3e}", s[(c, c)].max(0.0).sqrt()))
                .collect();
            writeln!(
                out,
                "  {:<10} augmented state {} (plant {}), steady-state innovation std: {}",
                hy.name,
                f.covariance().nrows(),
                plant.n(),
                each.join(", ")
            )?;
        }
        Ok(())
    }

    /// None: its filters follow histories, not hypotheses (only the bank's decision is written).
    fn csv_columns(&self, _prefix: &str, _n: usize, _outputs: &[&str]) -> Vec<String> {
        Vec::new()
    }

    fn csv_fields(&self, _trace: &Trace, _k: usize, _i: usize, _q: usize, _out: &mut Vec<CsvField>) {}
}

/// The decision records of `(sample, hypothesis)` pairs of a run.
fn records(list: Vec<(usize, usize)>, traj: &Trajectory) -> Vec<DecisionRecord> {
    list.into_iter()
        .map(|(k, a)| DecisionRecord {
            k,
            decided: Some(a),
            truth: traj.truth[k],
        })
        .collect()
}
