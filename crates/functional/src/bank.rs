//! Banks of observers, one per hypothesis, and their explicit decision rules.

use std::sync::Arc;

use dyndiag_observers::{DesignError, Discrete, HarmonicBound, discretise};
use dyndiag_plant::{Bank, Decision, Plant, Tunable, Undetermined};
use nalgebra::{DMatrix, DVector};

use crate::kinds::{BankObservers, DesignInput, Kind, kind_of, widest_envelope};
use crate::scenario::{Hypothesis, Offsets, Trajectory};

/// Why a bank could not be built.
#[derive(Debug, thiserror::Error)]
pub enum BankError {
    /// The discretisation failed.
    #[error("bank {bank:?}, hypothesis {hypothesis:?}: discretisation: {source}")]
    Discretise {
        /// Bank.
        bank: String,
        /// Hypothesis.
        hypothesis: String,
        /// Cause.
        source: dyndiag_observers::DiscretiseError,
    },
    /// A kind of bank this version does not know how to build.
    #[error("bank {bank:?}: this kind of bank is not supported")]
    Unsupported {
        /// Bank.
        bank: String,
    },
    /// A kind of bank, or a fault, that this version runs only on plants of one input and one
    /// output.
    #[error("bank {bank:?}: {why}")]
    SeveralChannels {
        /// Bank.
        bank: String,
        /// What is not supported.
        why: String,
    },
    /// A Kalman filter could not be designed.
    #[error("bank {bank:?}, hypothesis {hypothesis:?}: Kalman filter: {source}")]
    Kalman {
        /// Bank.
        bank: String,
        /// Hypothesis.
        hypothesis: String,
        /// Cause.
        source: dyndiag_observers::KalmanError,
    },
    /// A hypothesis the bank's kind cannot model (a frozen sensor).
    #[error("bank {bank:?}, hypothesis {hypothesis:?}: {why}")]
    Hypothesis {
        /// Bank.
        bank: String,
        /// Hypothesis.
        hypothesis: String,
        /// What is not supported.
        why: String,
    },
    /// The observer design failed (poles it cannot handle, ill-conditioned transform, …).
    #[error("bank {bank:?}, hypothesis {hypothesis:?}: observer design: {source}")]
    Design {
        /// Bank.
        bank: String,
        /// Hypothesis.
        hypothesis: String,
        /// Cause.
        source: DesignError,
    },
}

impl BankError {
    /// The bank that could not be built.
    pub fn bank(&self) -> &str {
        match self {
            BankError::Discretise { bank, .. }
            | BankError::Unsupported { bank }
            | BankError::SeveralChannels { bank, .. }
            | BankError::Kalman { bank, .. }
            | BankError::Hypothesis { bank, .. }
            | BankError::Design { bank, .. } => bank,
        }
    }
}

/// A bank built for a plant: its settings, its hypotheses' discrete models and observers.
#[derive(Clone, Debug)]
pub struct BankDesign {
    /// The bank's settings from the plant file.
    pub bank: Bank,
    /// The continuous-time design poles.
    pub poles: Vec<f64>,
    /// The exact discretisation under each hypothesis.
    pub models: Vec<Discrete>,
    /// The observers, one per hypothesis, with the bank's settings: what the bank's kind built
    /// ([`crate::kinds`]).
    pub observers: Arc<dyn BankObservers>,
    /// The value chosen for the bank's setting written `"tune"` (see [`tuning_grid`]); `None`
    /// until [`BankDesign::with_tuned`] sets it (the grid's default is used meanwhile).
    pub tuned: Option<f64>,
    /// The plant's feed-through D (q × p, one for every hypothesis): the observers take y − D u.
    pub feedthrough: DMatrix<f64>,
    /// Per hypothesis, what its observer adds to the input and takes from the measurement (its
    /// additive fault: `input` = c, `output` = b + D c); all zero without additive faults.
    pub offsets: Vec<Offsets>,
}

/// The candidates of a bank's setting written `"tune"` and the value used when it has not been
/// tuned: the switch penalty of `tracks` (nats), the threshold of `glr` (nats), the switch
/// probability of `posterior`. `None` when the bank has nothing to tune.
pub fn tuning_grid(bank: &Bank) -> Option<(&'static [f64], f64)> {
    kind_of(bank)?.tuning_grid(bank)
}

impl BankDesign {
    /// The design with the tuned value of its `"tune"` setting.
    #[must_use]
    pub fn with_tuned(mut self, value: f64) -> Self {
        self.tuned = Some(value);
        self
    }

    /// The value of a setting that may be written `"tune"`.
    pub(crate) fn tunable(&self, t: Tunable) -> f64 {
        match t {
            Tunable::Value(v) => v,
            Tunable::Tune => self
                .tuned
                .or_else(|| tuning_grid(&self.bank).map(|g| g.1))
                .unwrap_or(f64::NAN),
        }
    }
}

/// The result of [`optimise_bank_poles`].
#[derive(Clone, Debug, PartialEq)]
pub struct BankPoles {
    /// The bank's poles as given in the plant file.
    pub start: Vec<f64>,
    /// The widest steady-state output envelope over the hypotheses at the start poles (full width:
    /// lower to upper bound of the predicted output, noise included).
    pub start_width: f64,
    /// The objective at the start poles (`None` if it cannot be evaluated there: for
    /// [`PoleObjective::Decisions`], a design that fails at the cell's disturbance level or runs
    /// without decision instants).
    pub start_value: Option<f64>,
    /// The best poles found, slowest first.
    pub poles: Vec<f64>,
    /// The widest steady-state output envelope at `poles` (NaN if the bank cannot be designed at
    /// full disturbance there — possible for [`PoleObjective::Decisions`] at a lower level).
    pub width: f64,
    /// The objective at `poles`.
    pub value: f64,
    /// The range searched: the one asked for, widened to contain the start if needed.
    pub range: (f64, f64),
    /// Designs evaluated.
    pub evaluations: usize,
}

/// Why the poles of a bank could not be optimised.
#[derive(Debug, thiserror::Error)]
pub enum OptimiseError {
    /// Only banks with envelopes (interval and Tang interval observers) have a width to minimise.
    #[error("bank {bank:?}: only interval banks have an envelope width to minimise")]
    NotInterval {
        /// Bank.
        bank: String,
    },
    /// The cell of a decisions objective is not valid (e.g. a fault size the model refuses).
    #[error("bank {bank:?}: {detail}")]
    Cell {
        /// Bank.
        bank: String,
        /// What is wrong.
        detail: String,
    },
    /// The bank cannot be designed at its own poles.
    #[error("{0}")]
    Bank(#[from] BankError),
    /// The decisions objective would hold more runs than fit in memory ([`max_optimise_runs`]).
    #[error(
        "{runs} runs of {samples} samples would hold {} GB ({OPTIMISE_BYTES_PER_RUN_SAMPLE} B per run and sample), more than the budget of {} GiB: at most {max} runs for this plant",
        gb(*runs as u64 * *samples as u64 * OPTIMISE_BYTES_PER_RUN_SAMPLE),
        dyndiag_plant::limits::MEMORY_BUDGET >> 30
    )]
    TooManyRuns {
        /// Runs asked for.
        runs: usize,
        /// Samples per run.
        samples: usize,
        /// The most runs allowed.
        max: usize,
    },
    /// A simulated run of the decisions objective diverged (the plant is unstable over the run).
    #[error("bank {bank:?}: run {run} diverged: {detail}")]
    Diverged {
        /// Bank.
        bank: String,
        /// The run.
        run: usize,
        /// Where (`x1 = inf at sample 512 (t = 5.12 s)`).
        detail: String,
    },
    /// The search failed (bad range, no feasible poles).
    #[error("bank {bank:?}: {source}")]
    Search {
        /// Bank.
        bank: String,
        /// Cause.
        source: dyndiag_observers::SearchError,
    },
}

/// What [`optimise_bank_poles`] with the decisions objective holds per run and sample: the run's
/// trajectory (32 B: time, input, output, true hypothesis) kept for every evaluation, and during an
/// evaluation the bank's decision records (at most 32 B per sample).
pub const OPTIMISE_BYTES_PER_RUN_SAMPLE: u64 = 64;

/// The most runs the decisions objective of [`optimise_bank_poles`] may simulate for `plant`: those
/// that fit in [`dyndiag_plant::limits::MEMORY_BUDGET`] at [`OPTIMISE_BYTES_PER_RUN_SAMPLE`] (1.3 · 10⁸
/// run-samples: 22 000 runs of the gravimeter's 6001 samples).
/// A plant of several inputs and outputs holds 8 B more per sample for every channel beyond the
/// first input and the first output.
pub fn max_optimise_runs(plant: &Plant) -> usize {
    let samples = plant.simulation.samples().max(1) as u64;
    let extra = 8 * (plant.p() + plant.q()).saturating_sub(2) as u64;
    (dyndiag_plant::limits::MEMORY_BUDGET / ((OPTIMISE_BYTES_PER_RUN_SAMPLE + extra) * samples)) as usize
}

/// `bytes` in GB, one decimal.
pub(crate) fn gb(bytes: u64) -> String {
    format!("{:.1}", bytes as f64 / 1e9)
}

/// The share of the runs' decision instants that are not the true state, undetermined ones counted
/// as wrong whatever the bank's `undetermined` setting (so that poles which make a bank never decide
/// cannot look good); `None` without any instant.
fn wrong_share(runs: &[BankRun]) -> Option<f64> {
    let total: usize = runs.iter().map(|r| r.decisions.len()).sum();
    let wrong: usize = runs
        .iter()
        .flat_map(|r| &r.decisions)
        .filter(|d| d.decided != Some(d.truth))
        .count();
    (total > 0).then(|| wrong as f64 / total as f64)
}

/// What [`optimise_bank_poles`] minimises.
#[derive(Clone, Debug, PartialEq)]
pub enum PoleObjective {
    /// The widest predicted steady-state output envelope over the hypotheses (full width), the
    /// bank designed at full disturbance: the tightest envelope of the construction.
    Width,
    /// The share of wrong decisions of the bank on `runs` simulated runs of the plant at one cell
    /// of the campaign's grid (the fault switching as in the plant file, hypotheses at
    /// `fault_size`, disturbances at `disturbance_scale`), from a random stream of its own
    /// ([`POLE_SALT`]) — never the runs a campaign evaluates. Undetermined decisions count as
    /// wrong here whatever the bank's setting. It measures how well the envelopes *separate* the
    /// hypotheses, which a width alone does not.
    Decisions {
        /// Fault size of the hypotheses (fraction of the nominal parameter).
        fault_size: f64,
        /// Disturbance level.
        disturbance_scale: f64,
        /// Simulated runs.
        runs: usize,
        /// Master seed of the runs.
        seed: u64,
    },
}

/// Salt of the random stream of [`PoleObjective::Decisions`]'s runs
/// (`Rng::for_run(seed ^ POLE_SALT, 0, run)`).
pub const POLE_SALT: u64 = 0x9013_5EA2_C400_0003;

/// Choose the poles of an interval bank (kind `interval` or `tang-interval`) by optimisation
/// instead of by hand: those that minimise `objective` — the widest steady-state output envelope
/// or the share of wrong decisions on runs of their own.
///
/// # What it computes
/// For candidate poles, the bank designed by [`design`] (at full disturbance for
/// [`PoleObjective::Width`], at the cell's level for [`PoleObjective::Decisions`]) and either the
/// largest over its hypotheses of the predicted steady-state width of the output envelope
/// ([`dyndiag_observers::IntervalObserver::steady_state`], twice [`dyndiag_observers::TangObserver::steady_state`]'s half-width) or its
/// wrong decisions over the runs (simulated once, before the search: every candidate sees the
/// same runs). The objective is minimised by [`dyndiag_observers::optimise_poles`] over real,
/// distinct, negative poles in `range` (`LO < HI < 0`; widened only if the bank's own poles, the
/// start, lie outside it: to 1.5 times the fastest and half the slowest; the range used is
/// returned); a failed design counts as infeasible. `width` and `start_width` are always the
/// envelope widths; `value` and `start_value` the objective's.
///
/// # Errors
/// [`OptimiseError::NotInterval`] for a bank without envelopes, [`OptimiseError::Bank`] when the
/// bank cannot be designed at its own poles, [`OptimiseError::Cell`] for a fault size the model
/// refuses, [`OptimiseError::Search`] for a bad range or when no candidate is feasible.
///
/// # Guarantees
/// The returned value is never above the start's when the start is feasible (it is evaluated
/// first); the poles are admissible for the bank's kind (the design at them succeeded).
///
/// # Complexity
/// At most `(1 + perturbations)(1 + restarts) · max_evals + 1` evaluations, each a bank design
/// `O(hypotheses · n³)` (plus the Tang observer's horizon) and, for decisions, `runs` runs of the
/// bank, `O(runs · samples · hypotheses · n²)`.
pub fn optimise_bank_poles(
    plant: &Plant,
    bank: &Bank,
    hyps: &[Hypothesis],
    objective: &PoleObjective,
    range: (f64, f64),
    opts: &dyndiag_observers::PoleSearchOptions,
) -> Result<BankPoles, OptimiseError> {
    if !kind_of(bank).is_some_and(|k| k.has_envelopes()) {
        return Err(OptimiseError::NotInterval {
            bank: bank.name.clone(),
        });
    }
    let search_error = |source| OptimiseError::Search {
        bank: bank.name.clone(),
        source,
    };
    let (lo, hi) = range;
    if !(lo.is_finite() && hi.is_finite() && lo < hi && hi < 0.0) {
        return Err(search_error(dyndiag_observers::SearchError::BadRange {
            lo,
            hi,
            detail: "expected finite LO < HI < 0".to_string(),
        }));
    }
    let start = design(plant, bank, hyps, 1.0)?;
    let start_width = widest_envelope(&start).ok_or_else(|| OptimiseError::NotInterval {
        bank: bank.name.clone(),
    })?;
    // The start must lie in the range: widened, only when it does not, to 1.5 times the fastest
    // pole and half the slowest.
    let slow = bank.poles.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let fast = bank.poles.iter().copied().fold(f64::INFINITY, f64::min);
    let range = (
        if fast < lo { fast * 1.5 } else { lo },
        if slow > hi { slow * 0.5 } else { hi },
    );
    let cell = match objective {
        PoleObjective::Width => None,
        &PoleObjective::Decisions {
            fault_size,
            disturbance_scale,
            runs,
            seed,
        } => {
            let max = max_optimise_runs(plant);
            if runs > max {
                return Err(OptimiseError::TooManyRuns {
                    runs,
                    samples: plant.simulation.samples(),
                    max,
                });
            }
            let hyps =
                crate::scenario::hypotheses(plant, Some(fault_size)).map_err(|e| OptimiseError::Cell {
                    bank: bank.name.clone(),
                    detail: e.to_string(),
                })?;
            let sim = crate::scenario::Simulator::new(plant, hyps.clone());
            let trajectories: Vec<Trajectory> = (0..runs.max(1) as u64)
                .map(|r| {
                    sim.run(
                        plant,
                        &crate::scenario::RunSettings {
                            fault: (!plant.faults.is_empty()).then_some(0),
                            disturbance_scale,
                            keep_states: false,
                        },
                        &mut crate::rng::Rng::for_run(seed ^ POLE_SALT, 0, r),
                    )
                })
                .collect();
            if let Some((run, d)) = trajectories
                .iter()
                .enumerate()
                .find_map(|(r, t)| t.diverged.as_ref().map(|d| (r, d)))
            {
                return Err(OptimiseError::Diverged {
                    bank: bank.name.clone(),
                    run,
                    detail: d.describe(),
                });
            }
            Some((hyps, disturbance_scale, trajectories))
        }
    };
    let mut trial = bank.clone();
    let mut value_at = |poles: &[f64]| -> Option<f64> {
        trial.poles = poles.to_vec();
        match &cell {
            None => design(plant, &trial, hyps, 1.0)
                .ok()
                .and_then(|d| widest_envelope(&d)),
            Some((hyps, scale, trajectories)) => {
                let d = design(plant, &trial, hyps, *scale).ok()?;
                let runs: Vec<BankRun> = trajectories
                    .iter()
                    .map(|t| run_bank(plant, &d, t, false))
                    .collect();
                wrong_share(&runs)
            }
        }
        .filter(|v| v.is_finite())
    };
    let best =
        dyndiag_observers::optimise_poles(&mut value_at, &bank.poles, range, opts).map_err(search_error)?;
    let start_value = best.start_value;
    // Keep the start when nothing beat it.
    let (poles, value) = match start_value {
        Some(s) if best.value >= s => {
            let mut p = bank.poles.clone();
            p.sort_by(|a, b| b.total_cmp(a));
            (p, s)
        }
        _ => (best.poles, best.value),
    };
    trial.poles = poles.clone();
    let width = design(plant, &trial, hyps, 1.0)
        .ok()
        .and_then(|d| widest_envelope(&d))
        .unwrap_or(f64::NAN);
    Ok(BankPoles {
        start: bank.poles.clone(),
        start_width,
        start_value,
        poles,
        width,
        value,
        range,
        evaluations: best.evaluations,
    })
}

/// An upper bound of the memory, in bytes, that [`design`] of `bank` over `hypotheses` hypotheses
/// holds, computed without designing: per hypothesis the discretised model and the observer's
/// matrices (a few dozen n × n), plus a Tang observer's stored sums (at most
/// [`dyndiag_observers::MAX_HORIZON_BYTES`]) or a Kalman filter's dense matrices of the augmented
/// dimension N ([`crate::stochastic::augmented_dim`], ten N × N) and its gain schedule (at most
/// [`dyndiag_observers::MAX_SCHEDULE_BYTES`], and at most a gain per sample).
pub fn design_bytes_bound(plant: &Plant, bank: &Bank, hypotheses: usize) -> u64 {
    let n = plant.n() as u64;
    let m = plant.m() as u64;
    let base = 8 * (32 * n * n + 8 * n * m + 64 * n) + 4096;
    let extra = kind_of(bank).map_or(0, |k| k.extra_design_bytes(plant, bank));
    hypotheses as u64 * (base + extra)
}

/// What an observer may know of the plant's harmonics at the disturbance level `scale`: every harmonic
/// of every channel with its angular frequency, its amplitude interval times `scale` and its phase
/// interval (`None` when the file leaves the phase open).
pub fn harmonic_bounds(plant: &Plant, scale: f64) -> Vec<HarmonicBound> {
    plant
        .disturbances
        .iter()
        .enumerate()
        .flat_map(|(j, d)| {
            d.harmonics.iter().map(move |hm| HarmonicBound {
                channel: j,
                omega: std::f64::consts::TAU * hm.frequency,
                amplitude: (hm.amplitude_min * scale, hm.amplitude * scale),
                phase: hm.phase.interval(),
            })
        })
        .collect()
}

/// Build bank `bank` for the hypotheses: discretise each hypothesis exactly (a discrete-time model is
/// its own sampled model) and let the bank's kind ([`crate::kinds::kind_of`]) design its observers
/// at the bank's poles and the disturbance level `disturbance_scale` ([`crate::kinds::Kind::design`]:
/// interval observers get the noise bound V = kσ of every output and either the constant box of the
/// amplitude sums at that level or the harmonics' time-varying bounds ([`harmonic_bounds`]);
/// Luenberger observers may feed the harmonics' known part forward; Kalman filters work on the
/// augmented plant).
///
/// # Errors
/// [`BankError`]: a kind no module implements, a kind or an additive fault this version runs only
/// on one input and one output, a frozen sensor's hypothesis on a kind that does not model it
/// ([`crate::kinds::Kind::models_frozen_sensors`]), a discretisation or an observer design that
/// fails (with a freeze, that of the observer of the other outputs too).
///
/// Complexity: `O(hypotheses · n³)` for the discretisation, plus the kind's design.
pub fn design(
    plant: &Plant,
    bank: &Bank,
    hyps: &[Hypothesis],
    disturbance_scale: f64,
) -> Result<BankDesign, BankError> {
    let Some(kind) = kind_of(bank) else {
        return Err(BankError::Unsupported {
            bank: bank.name.clone(),
        });
    };
    design_with(kind, plant, bank, hyps, disturbance_scale)
}

/// [`design`] by a given kind rather than the registered kind of the bank's settings: the same
/// checks, discretisation and offsets, the observers `kind` builds. For a kind of one's own
/// ([`crate::kinds`]) before it is registered, or one that reads another kind's settings.
///
/// # Errors
/// As [`design`].
///
/// Complexity: as [`design`].
pub fn design_with(
    kind: &dyn Kind,
    plant: &Plant,
    bank: &Bank,
    hyps: &[Hypothesis],
    disturbance_scale: f64,
) -> Result<BankDesign, BankError> {
    let h = plant.simulation.sample_time;
    let several = |why: &str| BankError::SeveralChannels {
        bank: bank.name.clone(),
        why: format!(
            "{why} (the plant has {} inputs and {} outputs)",
            plant.p(),
            plant.q()
        ),
    };
    if !plant.is_siso() {
        if let Some(why) = kind.refuse_channels(plant, bank) {
            return Err(several(&why));
        }
        if let Some(hy) = hyps.iter().find(|h| {
            h.offsets.input != 0.0 && h.lti.d.column(h.offsets.input_channel).iter().any(|&v| v != 0.0)
        }) {
            return Err(several(&format!(
                "hypothesis {:?} biases an input that feeds the outputs directly (a non-zero column of D)",
                hy.name
            )));
        }
    }
    if let Some(hy) = hyps.iter().find(|h| h.frozen.is_some())
        && !kind.models_frozen_sensors()
    {
        return Err(BankError::Hypothesis {
            bank: bank.name.clone(),
            hypothesis: hy.name.clone(),
            why: format!(
                "a frozen sensor, which a {} bank cannot model; use a luenberger or interval bank",
                kind.name()
            ),
        });
    }
    let mut models = Vec::new();
    for hy in hyps {
        let d = match plant.dt() {
            Some(_) => Discrete::from_discrete(&hy.lti.f, &hy.lti.g, &hy.lti.e, h),
            None => {
                discretise(&hy.lti.f, &hy.lti.g, &hy.lti.e, h).map_err(|source| BankError::Discretise {
                    bank: bank.name.clone(),
                    hypothesis: hy.name.clone(),
                    source,
                })?
            }
        };
        models.push(d);
    }
    let observers = kind.design(&DesignInput {
        plant,
        bank,
        hyps,
        models: &models,
        disturbance_scale,
    })?;
    let poles = bank.poles.clone();
    Ok(BankDesign {
        bank: bank.clone(),
        poles,
        models,
        observers,
        tuned: None,
        feedthrough: hyps
            .first()
            .map_or_else(|| DMatrix::zeros(plant.q(), plant.p()), |h| h.lti.d.clone()),
        offsets: hyps
            .iter()
            .map(|h| Offsets {
                input: h.offsets.input,
                // the feed-through of the input offset, D[:, j] c: on the one output with one of
                // each; zero with several (the design refuses an offset on an input with a
                // non-zero column of D there)
                output: h.offsets.output
                    + if plant.is_siso() {
                        h.lti.d00() * h.offsets.input
                    } else {
                        0.0
                    },
                // the observers assume the full values
                ramp: 0.0,
                ..h.offsets
            })
            .collect(),
    })
}

/// One decision of a bank.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DecisionRecord {
    /// Sample index of the decision instant.
    pub k: usize,
    /// The decided hypothesis (`None`: undetermined).
    pub decided: Option<usize>,
    /// The true hypothesis.
    pub truth: usize,
}

impl DecisionRecord {
    /// Whether this decision counts as wrong under `undetermined` (`None` = not counted).
    pub fn wrong(&self, undetermined: Undetermined) -> Option<bool> {
        match (self.decided, undetermined) {
            (Some(d), _) => Some(d != self.truth),
            (None, Undetermined::Error) => Some(true),
            (None, Undetermined::Skip) => None,
        }
    }
}

/// Per-sample observer outputs of a run, for CSV export (one entry per sample, each with one entry
/// per hypothesis). Entry `k` describes sample `k` (time `t_k`): the estimates and bounds are those
/// *of `x_k`*, recorded before the observer takes in `(u_k, y_k)` — so they are comparable with the
/// true state `x_k` of the same sample — and the residual, envelope and consistency are those of
/// `y_k` against them.
#[derive(Clone, Debug, Default)]
pub struct Trace {
    /// Luenberger estimates `x̂_k` (per sample, per hypothesis).
    pub estimates: Vec<Vec<DVector<f64>>>,
    /// Luenberger residuals `r_k = y_k − H x̂_k`.
    pub residuals: Vec<Vec<f64>>,
    /// Interval bounds `(lo, hi)` of `x_k`.
    pub bounds: Vec<Vec<(DVector<f64>, DVector<f64>)>>,
    /// Interval output envelopes `(y_lo, y_hi)` that `y_k` is tested against (noise bound included),
    /// in the measurement's terms (a sensor-bias hypothesis's envelope includes its bias, the
    /// feed-through D u is added back); with several outputs, hypothesis after hypothesis, output
    /// after output (`[i · q + c]`).
    pub envelopes: Vec<Vec<(f64, f64)>>,
    /// Interval consistency of `y_k` with each envelope.
    pub consistent: Vec<Vec<bool>>,
    /// The bank's decision in force at each sample (`None` before the first, or undetermined).
    pub decision: Vec<Option<usize>>,
}

/// The outcome of running a bank over a trajectory.
#[derive(Clone, Debug)]
pub struct BankRun {
    /// Every decision.
    pub decisions: Vec<DecisionRecord>,
    /// How undetermined decisions count.
    pub undetermined: Undetermined,
    /// Per-sample outputs (only when asked for).
    pub trace: Option<Trace>,
}

impl BankRun {
    /// (decisions counted, wrong, undetermined).
    pub fn tally(&self) -> (usize, usize, usize) {
        let mut counted = 0;
        let mut wrong = 0;
        let mut und = 0;
        for d in &self.decisions {
            if d.decided.is_none() {
                und += 1;
            }
            if let Some(w) = d.wrong(self.undetermined) {
                counted += 1;
                wrong += usize::from(w);
            }
        }
        (counted, wrong, und)
    }
}

/// The first decision instant (the guard, in samples, at most `samples`) and the samples between two.
pub(crate) fn decision_instants(decision: &Decision, h: f64, samples: usize) -> (usize, usize) {
    let guard = (decision.guard() / h).round() as usize;
    let every = ((decision.decide_every() / h).round() as usize).max(1);
    (guard.min(samples), every)
}

/// Run a bank over a trajectory. `trace` keeps the per-sample outputs (for CSV).
///
/// The measurements with the feed-through taken out (`y − D u`) go to the kind's run
/// ([`BankObservers::run`]: [`crate::kinds::luenberger`], [`crate::kinds::interval`],
/// [`crate::kinds::kalman`] document their rules); the trace's output envelopes are given back in
/// y's terms.
///
/// Complexity: the kind's run, `O(samples · hypotheses · n²)` for every kind but Kalman
/// (`O(samples · hypotheses · N²)` in the augmented dimension N), plus `O(samples · p q)`.
pub fn run_bank(plant: &Plant, design: &BankDesign, traj: &Trajectory, trace: bool) -> BankRun {
    let d = &design.feedthrough;
    if d.iter().any(|&v| v != 0.0) {
        // The observers take y − D u; the trace's output envelopes are given back in y's terms.
        let mut run = run_bank_d0(plant, design, &without_feedthrough(traj, d), trace);
        if let Some(tr) = run.trace.as_mut() {
            let q = traj.outputs;
            for (k, env) in tr.envelopes.iter_mut().enumerate() {
                let u = traj.u_at(k);
                // hypothesis after hypothesis, output after output
                for (slot, (lo, hi)) in env.iter_mut().enumerate() {
                    let c = slot % q;
                    for (j, &uj) in u.iter().enumerate() {
                        *lo += d[(c, j)] * uj;
                        *hi += d[(c, j)] * uj;
                    }
                }
            }
        }
        return run;
    }
    run_bank_d0(plant, design, traj, trace)
}

/// What observer `i` of a bank takes at a sample: `(u + c_i, y − b_i)` with its hypothesis's
/// additive offsets (`(u, y)` itself when they are zero, so that banks without additive faults do
/// exactly the arithmetic they always did).
#[inline]
pub(crate) fn seen(offsets: &[Offsets], i: usize, u: f64, y: f64) -> (f64, f64) {
    match offsets.get(i) {
        Some(o) if !o.is_zero() => (u + o.input, y - o.output),
        _ => (u, y),
    }
}

/// The trajectory the observers see: `y − D u` in place of `y`.
fn without_feedthrough(traj: &Trajectory, d: &DMatrix<f64>) -> Trajectory {
    let mut t = traj.clone();
    let (p, q) = (traj.inputs, traj.outputs);
    for (y, u) in t.y.chunks_mut(q).zip(traj.u.chunks(p)) {
        for (c, yc) in y.iter_mut().enumerate() {
            for (j, &uj) in u.iter().enumerate() {
                *yc -= d[(c, j)] * uj;
            }
        }
    }
    t
}

/// What observer `i` of a bank takes at a sample of several inputs or outputs: `u + c_i` and
/// `y − b_i` on the channels of its hypothesis's additive offsets, written to `ub`, `yb`.
pub(crate) fn seen_channels(
    offsets: &[Offsets],
    i: usize,
    (u, y): (&[f64], &[f64]),
    ub: &mut [f64],
    yb: &mut [f64],
) {
    ub.copy_from_slice(u);
    yb.copy_from_slice(y);
    if let Some(o) = offsets.get(i).filter(|o| !o.is_zero()) {
        ub[o.input_channel] += o.input;
        yb[o.output_channel] -= o.output;
    }
}

/// [`run_bank`] of a plant without feed-through (or of data with `D u` taken out): the kind's own
/// run ([`BankObservers::run`]).
pub(crate) fn run_bank_d0(plant: &Plant, design: &BankDesign, traj: &Trajectory, trace: bool) -> BankRun {
    design.observers.run(plant, design, traj, trace)
}

/// Run a bank over a block of trajectories: for every `trajs[i]` exactly what
/// [`run_bank`]`(plant, design, &trajs[i], false)` gives (decisions, tallies), bit for bit.
///
/// Each kind decides how ([`BankObservers::run_block`]): on plants of one input and one output,
/// Luenberger, interval and Tang interval banks run [`crate::batch::LANES`] trajectories at a time
/// in lanes ([`crate::batch`]: the per-run arithmetic vectorised across runs; for the interval
/// kinds every reinit policy, guard and harmonic setting) when the block's trajectories have one
/// length and finite inputs and outputs (as every complete simulated run has). Kalman banks with
/// the `posterior` rule advance the block's runs together, one column per run
/// ([`crate::stochastic::run_posterior_runs`]), on the same condition; with one input and one
/// output the `tracks` rule advances the histories of one run together within
/// [`crate::stochastic::run_tracks`] (with several, [`crate::stochastic::run_tracks_channels`] steps
/// them one at a time). Other blocks and the `glr` rule run one trajectory at a time.
///
/// Complexity: O(trajectories · samples · hypotheses · n²), as many calls of [`run_bank`].
pub fn run_bank_block(plant: &Plant, design: &BankDesign, trajs: &[Trajectory]) -> Vec<BankRun> {
    let d = &design.feedthrough;
    if d.iter().any(|&v| v != 0.0) {
        let seen: Vec<Trajectory> = trajs.iter().map(|t| without_feedthrough(t, d)).collect();
        return run_bank_block_d0(plant, design, &seen);
    }
    run_bank_block_d0(plant, design, trajs)
}

/// [`run_bank_block`] of a plant without feed-through: the kind's block
/// ([`BankObservers::run_block`]), else one trajectory at a time.
fn run_bank_block_d0(plant: &Plant, design: &BankDesign, trajs: &[Trajectory]) -> Vec<BankRun> {
    design
        .observers
        .run_block(plant, design, trajs)
        .unwrap_or_else(|| {
            trajs
                .iter()
                .map(|t| run_bank_d0(plant, design, t, false))
                .collect()
        })
}
