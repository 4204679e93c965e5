//! Bank kinds as plug-ins: one module per kind behind two traits, registered in [`KINDS`].
//!
//! A kind of bank is what [`Kind`] says of it before anything is designed — its name in the plant
//! file, whether it takes several inputs and outputs, what its design holds in memory, what its
//! `"tune"` setting tries — and how it builds its observers for the hypotheses
//! ([`Kind::design`]). What it builds is a [`BankObservers`]: the observers, one per hypothesis,
//! with the bank's settings, which run over a trajectory and decide ([`BankObservers::run`], and
//! [`BankObservers::run_block`] for many runs at once), say what they are
//! ([`BankObservers::describe`], `dyndiag design`), name and fill their columns of `dyndiag
//! simulate`'s CSV ([`BankObservers::csv_columns`], [`BankObservers::csv_fields`]), and tell the
//! detectability outlook their gains and envelopes. The rest of the crate — design, runs, blocks,
//! campaigns, the outlook — and the command line reach a bank only through these two traits.
//!
//! The kinds: [`luenberger`] (point observers decided on their residuals), [`interval`] (interval
//! observers, and the Tang interval observers, decided on the consistency of the measurement with
//! their output envelopes), [`kalman`] (Kalman filters on the augmented plant, decided on their
//! likelihoods).
//!
//! # Adding a kind
//! A module here with a `Kind` and a `BankObservers` implementation, and its entry in [`KINDS`].
//! Its settings in the plant file are read by the plant crate (a typed struct, a variant of
//! [`dyndiag_plant::Decision`] and its reader, with the file:line errors of every other setting);
//! [`kind_of`] finds the registered kind by the name the file gives.

use std::any::Any;
use std::fmt::Debug;
use std::io;
use std::sync::Arc;

use dyndiag_observers::{DesignError, Discrete, HarmonicForcing};
use dyndiag_plant::{Bank, Plant};
use nalgebra::{DMatrix, DVector};

use crate::bank::{BankDesign, BankError, BankRun, Trace, harmonic_bounds};
use crate::scenario::{Hypothesis, Trajectory};

pub mod interval;
pub mod kalman;
pub mod luenberger;

/// Every kind of bank, in the order the plant file's error messages list them.
pub static KINDS: &[&dyn Kind] = &[
    &luenberger::Luenberger,
    &interval::Interval,
    &interval::TangInterval,
    &kalman::Kalman,
];

/// The registered kind of `bank` (by the name its file gives); `None` for a kind the plant file
/// reads but no module implements (a design of such a bank is [`BankError::Unsupported`]).
pub fn kind_of(bank: &Bank) -> Option<&'static dyn Kind> {
    let name = bank.kind().as_str();
    KINDS.iter().copied().find(|k| k.name() == name)
}

/// One kind of bank: what is known of it from the plant file alone, and how its observers are
/// built.
pub trait Kind: Sync {
    /// The kind as written in the plant file (`kind = "…"`).
    fn name(&self) -> &'static str;

    /// One sentence on what its observers are and how it decides.
    fn summary(&self) -> &'static str;

    /// Whether its observers bound the output (an envelope whose width `design --optimise` can
    /// minimise).
    fn has_envelopes(&self) -> bool {
        false
    }

    /// Whether the detectability outlook assesses banks of this kind (otherwise it lists them
    /// without designing them).
    fn in_outlook(&self) -> bool {
        true
    }

    /// Why `bank` cannot run on `plant`'s inputs and outputs (`None`: it can). Asked only of
    /// plants of several inputs or outputs.
    fn refuse_channels(&self, _plant: &Plant, _bank: &Bank) -> Option<String> {
        None
    }

    /// An upper bound of the memory its design holds per hypothesis beyond the model and observer
    /// matrices every kind has (see [`crate::bank::design_bytes_bound`]), without designing.
    fn extra_design_bytes(&self, _plant: &Plant, _bank: &Bank) -> u64 {
        0
    }

    /// Whether its observers model a frozen sensor (a hypothesis whose output repeats its last
    /// reading, [`Hypothesis::frozen`]); a bank of a kind that does not is refused when the plant
    /// has one.
    fn models_frozen_sensors(&self) -> bool {
        false
    }

    /// The candidates of the bank's setting written `"tune"` and the value used when it has not
    /// been tuned (`None`: nothing to tune).
    fn tuning_grid(&self, _bank: &Bank) -> Option<(&'static [f64], f64)> {
        None
    }

    /// Build the observers of `input.bank`, one per hypothesis, from the hypotheses' sampled
    /// models.
    ///
    /// # Errors
    /// [`BankError`] naming the bank (and the hypothesis whose observer could not be designed).
    fn design(&self, input: &DesignInput<'_>) -> Result<Arc<dyn BankObservers>, BankError>;
}

/// What a kind's design starts from: the plant, the bank's settings, the hypotheses, their exact
/// sampled models and the disturbance level the observers are designed for.
#[derive(Clone, Copy, Debug)]
pub struct DesignInput<'a> {
    /// The plant.
    pub plant: &'a Plant,
    /// The bank's settings.
    pub bank: &'a Bank,
    /// The hypotheses, nominal first.
    pub hyps: &'a [Hypothesis],
    /// The sampled model of each hypothesis.
    pub models: &'a [Discrete],
    /// The disturbance level (1: the file's amplitudes).
    pub disturbance_scale: f64,
}

impl DesignInput<'_> {
    /// The error of hypothesis `hy`'s observer design.
    pub fn design_error(&self, hy: &Hypothesis) -> impl Fn(DesignError) -> BankError + use<> {
        let (bank, hypothesis) = (self.bank.name.clone(), hy.name.clone());
        move |source| BankError::Design {
            bank: bank.clone(),
            hypothesis: hypothesis.clone(),
            source,
        }
    }

    /// The known harmonic forcing of hypothesis `hy`'s model at the design's level (see
    /// [`harmonic_bounds`]).
    ///
    /// # Errors
    /// [`BankError::Design`] when it cannot be computed.
    pub fn forcing(&self, hy: &Hypothesis) -> Result<HarmonicForcing, BankError> {
        let h = self.plant.simulation.sample_time;
        let harmonics = harmonic_bounds(self.plant, self.disturbance_scale);
        match self.plant.dt() {
            Some(_) => HarmonicForcing::new_discrete(&hy.lti.e, h, &harmonics),
            None => HarmonicForcing::new(&hy.lti.f, &hy.lti.e, h, &harmonics),
        }
        .map_err(self.design_error(hy))
    }

    /// The bound of every disturbance channel at the design's level: the sum of its amplitudes
    /// times the level.
    pub fn disturbance_bound(&self) -> DVector<f64> {
        DVector::from_iterator(
            self.plant.m(),
            self.plant
                .disturbances
                .iter()
                .map(|d| d.bound() * self.disturbance_scale),
        )
    }

    /// The noise bound V of every output.
    pub fn noise_bounds(&self) -> DVector<f64> {
        DVector::from_iterator(self.plant.q(), self.plant.noise.iter().map(|n| n.bound()))
    }

    /// What the observer of hypothesis `hy` measures: the rows of H and the noise bounds of every
    /// output but a frozen one (a frozen sensor's reading says nothing of the state). With one
    /// output, frozen, the full H and bound (the kinds then do not step the observer: see
    /// [`Held`]).
    pub fn observed(&self, hy: &Hypothesis) -> (DMatrix<f64>, DVector<f64>) {
        let vs = self.noise_bounds();
        match hy.frozen {
            Some(c) if hy.lti.h.nrows() > 1 => (observed_rows(hy), vs.remove_row(c)),
            _ => (observed_rows(hy), vs),
        }
    }

    /// [`BankError::Unsupported`] for this bank: settings of another kind than the one asked to
    /// design it (a bank changed after reading).
    pub fn unsupported(&self) -> BankError {
        BankError::Unsupported {
            bank: self.bank.name.clone(),
        }
    }
}

/// One field of `dyndiag simulate`'s CSV.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CsvField {
    /// A number, written in Rust's shortest round-trip form.
    Number(f64),
    /// A verdict, written `1` or `0`.
    Flag(bool),
}

/// The designed observers of a bank, one per hypothesis, with the bank's settings: what runs,
/// decides, describes itself and fills its CSV columns.
pub trait BankObservers: Debug + Send + Sync + Any {
    /// The kind that built them.
    fn kind(&self) -> &'static dyn Kind;

    /// Run the bank over a trajectory whose measurements have the feed-through taken out
    /// (`y − D u`: [`crate::bank::run_bank`] does that), and decide at the bank's instants; with
    /// `trace`, keep what [`Trace`] holds per sample for this kind.
    fn run(&self, plant: &Plant, design: &BankDesign, traj: &Trajectory, trace: bool) -> BankRun;

    /// The runs of a block of trajectories (feed-through taken out), bit for bit those of
    /// [`BankObservers::run`] without trace, when this kind can run them together (`None`: one
    /// at a time).
    fn run_block(&self, _plant: &Plant, _design: &BankDesign, _trajs: &[Trajectory]) -> Option<Vec<BankRun>> {
        None
    }

    /// Whether a trace holds a decision at every sample that the decision records alone do not
    /// give (a bank that decides between its instants).
    fn decides_every_sample(&self) -> bool {
        false
    }

    /// What `dyndiag design` prints of the observers of the hypotheses `hyps` (those the bank was
    /// designed for), one by one, after the bank's line.
    ///
    /// # Errors
    /// The writer's.
    fn describe(
        &self,
        plant: &Plant,
        design: &BankDesign,
        hyps: &[Hypothesis],
        out: &mut dyn io::Write,
    ) -> io::Result<()>;

    /// The CSV columns of hypothesis `hyp` of this bank (`prefix` is `BANK.HYP`) for a plant of
    /// `n` states and the given output columns.
    fn csv_columns(&self, prefix: &str, n: usize, outputs: &[&str]) -> Vec<String>;

    /// The fields of hypothesis `i` at sample `k` of a traced run, in the order of
    /// [`BankObservers::csv_columns`] (`q` outputs).
    fn csv_fields(&self, trace: &Trace, k: usize, i: usize, q: usize, out: &mut Vec<CsvField>);

    /// The gain of hypothesis `j`'s point filter by its columns, one per output (`None`: no
    /// constant gain the outlook can assess).
    fn point_gain(&self, _j: usize) -> Option<Vec<DVector<f64>>> {
        None
    }

    /// The steady-state half-width of hypothesis `j`'s output envelope, per output and the widest
    /// (`None`: no envelope).
    fn steady_half_widths(&self, _j: usize) -> Option<(Vec<f64>, f64)> {
        None
    }

    /// The residual window of the decision in samples of `step` seconds, for a bank decided on the
    /// windowed RMS of its residuals (`None` otherwise).
    fn residual_window(&self, _step: f64) -> Option<usize> {
        None
    }
}

impl dyn BankObservers {
    /// The observers as the kind's own type (e.g. [`luenberger::LuenbergerObservers`]).
    pub fn downcast_ref<T: BankObservers>(&self) -> Option<&T> {
        (self as &dyn Any).downcast_ref::<T>()
    }
}

/// The rows of H that hypothesis `hy`'s observer measures: every output but a frozen one (all of
/// them with one output, frozen: see [`DesignInput::observed`]).
pub(crate) fn observed_rows(hy: &Hypothesis) -> DMatrix<f64> {
    match hy.frozen {
        Some(c) if hy.lti.h.nrows() > 1 => hy.lti.h.clone().remove_row(c),
        _ => hy.lti.h.clone(),
    }
}

/// The line `dyndiag design` prints for a frozen sensor's hypothesis `hy` before its observer of the
/// other outputs; `Ok(true)` when the hypothesis has nothing more to describe (one output: no
/// observer; `none` names what it lacks, e.g. "no state estimate").
pub(crate) fn describe_held(
    plant: &Plant,
    hy: &Hypothesis,
    none: &str,
    out: &mut dyn io::Write,
) -> io::Result<bool> {
    let Some(c) = hy.frozen else {
        return Ok(false);
    };
    let name = &plant.output_names[c];
    if plant.q() == 1 {
        writeln!(
            out,
            "  {:<10} output {name} held at its last reading ({none})",
            hy.name
        )?;
        return Ok(true);
    }
    writeln!(
        out,
        "  {:<10} output {name} held at its last reading; the others observed:",
        hy.name
    )?;
    Ok(false)
}

/// The held reading of a frozen-sensor hypothesis: what its observer checks of output `channel`.
///
/// A frozen sensor repeats its last reading exactly (a stuck sensor sends the same word; a log
/// written by `simulate` or read back from CSV keeps every bit), so the hypothesis predicts the
/// reading of each sample to be the previous sample's: its residual is their difference and it
/// is consistent with the data only while that difference is exactly 0. The other outputs, if any,
/// are observed as usual by an observer of the plant without the frozen row of H
/// ([`DesignInput::observed`]); with one output there is nothing else to observe and the
/// hypothesis has no state estimate. A plant whose readings repeat while it is at rest (a coarse
/// quantisation) cannot be told from a frozen one then, which the decisions show.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Held {
    /// The frozen output.
    pub channel: usize,
    /// The plant's number of outputs (1: the hypothesis observes nothing else).
    pub outputs: usize,
    /// The previous sample's reading of it (`None` before the first sample).
    pub last: Option<f64>,
}

impl Held {
    /// A held reading of output `channel` of `outputs`, before the first sample.
    pub fn new(channel: usize, outputs: usize) -> Self {
        Held {
            channel,
            outputs,
            last: None,
        }
    }

    /// Take in sample `y` (every output): the residual `y_c − y_c,previous` (0 at the first sample)
    /// and whether it is exactly 0. `O(1)`.
    pub fn step(&mut self, y: &[f64]) -> (f64, bool) {
        let now = y[self.channel];
        let r = self.last.map_or(0.0, |last| now - last);
        let held = self.last.is_none_or(|last| now == last);
        self.last = Some(now);
        (r, held)
    }

    /// The envelope the next reading is tested against: the previous reading (a point), or the
    /// whole line before the first sample.
    pub fn envelope(&self) -> (f64, f64) {
        self.last.map_or((f64::NEG_INFINITY, f64::INFINITY), |l| (l, l))
    }
}

/// Per hypothesis its [`Held`] reading, for the frozen-sensor hypotheses (`None` for the others).
pub(crate) fn held_of(hyps: &[Hypothesis]) -> Vec<Option<Held>> {
    hyps.iter()
        .map(|h| h.frozen.map(|c| Held::new(c, h.lti.h.nrows())))
        .collect()
}

/// `full` (q values) from the `q − 1` values of an observer without output `c` and the value `at_c`.
pub(crate) fn with_channel<T: Copy>(reduced: &[T], c: usize, at_c: T, full: &mut Vec<T>) {
    full.clear();
    full.extend_from_slice(&reduced[..c]);
    full.push(at_c);
    full.extend_from_slice(&reduced[c..]);
}

/// `y` without output `c`, into `out`.
pub(crate) fn without_channel(y: &[f64], c: usize, out: &mut Vec<f64>) {
    out.clear();
    out.extend(y.iter().enumerate().filter(|&(k, _)| k != c).map(|(_, &v)| v));
}

/// The widest steady-state output envelope of a bank over its hypotheses, full width (`None` for
/// banks without envelopes, or when a width is not finite).
pub fn widest_envelope(d: &BankDesign) -> Option<f64> {
    let widths: Vec<f64> = (0..d.models.len())
        .map(|j| d.observers.steady_half_widths(j).map(|w| 2.0 * w.1))
        .collect::<Option<_>>()?;
    (!widths.is_empty() && widths.iter().all(|w| w.is_finite()))
        .then(|| widths.iter().copied().fold(0.0, f64::max))
}

/// `name` for one output, `name.OUT` for each of several.
pub fn per_output(name: &str, outputs: &[&str]) -> Vec<String> {
    if outputs.len() == 1 {
        vec![name.to_string()]
    } else {
        outputs.iter().map(|o| format!("{name}.{o}")).collect()
    }
}

/// `[a, b, …]` with six significant digits in scientific notation.
pub fn fmt_vec<'a>(v: impl IntoIterator<Item = &'a f64>) -> String {
    let parts: Vec<String> = v.into_iter().map(|x| format!("{x:.6e}")).collect();
    format!("[{}]", parts.join(", "))
}

/// An observer's gain: its n entries for one output (`[l0, l1, …]`), its n rows of q entries for
/// several (`[[…], […]]`, row i the correction of state i by every output).
pub fn fmt_gain(l: &DMatrix<f64>) -> String {
    if l.ncols() == 1 {
        return fmt_vec(l.iter());
    }
    let rows: Vec<String> = l.row_iter().map(|r| fmt_vec(r.iter())).collect();
    format!("[{}]", rows.join(", "))
}

/// The bank's settings of the kind `get` takes, or [`BankError::Unsupported`] for settings of
/// another kind.
pub(crate) fn settings_of<'a, T>(
    input: &DesignInput<'a>,
    get: impl FnOnce(&'a dyndiag_plant::Decision) -> Option<&'a T>,
) -> Result<&'a T, BankError> {
    get(&input.bank.decision).ok_or_else(|| input.unsupported())
}
