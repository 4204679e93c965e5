//! The campaign: every cell of the grid (fault size × disturbance level) for every bank, many runs each,
//! in parallel, reproducibly.

use std::ops::Range;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

use dyndiag_functional::bank::{BankDesign, BankError, BankRun, design, run_bank_block, tuning_grid};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, Trajectory, hypotheses};
use dyndiag_plant::Plant;
use serde::{Deserialize, Serialize};

use crate::shard::{
    BankSums, Items, PARTIAL_FORMAT, Partial, PartialCell, PlantFile, RunCount, Shard, Tally,
};

/// The format tag of [`Results`].
pub const RESULTS_FORMAT: &str = "dyndiag.evaluation.v2";

/// Settings of a campaign.
#[derive(Clone, Debug)]
pub struct CampaignOptions {
    /// Evaluated runs per cell and fault hypothesis: every fault of the plant switches in `runs` runs
    /// of every cell of its own.
    pub runs: usize,
    /// Master seed: run `r` of fault hypothesis `i` in cell `c` draws from
    /// `Rng::for_run(fault_stream(seed, i), c, r)` ([`fault_stream`]).
    pub seed: u64,
    /// Worker threads (results do not depend on it).
    pub threads: usize,
    /// Fault sizes (relative deviations, 0.1 = 10 %).
    pub faults: Vec<f64>,
    /// Disturbance levels (scale of every harmonic amplitude).
    pub disturbances: Vec<f64>,
    /// Fault-free runs per cell (the fault never switches on), for the false-alarm rate.
    pub fault_free_runs: usize,
    /// Runs per cell and fault hypothesis on which a bank's setting written `"tune"` is chosen (a
    /// random stream of their own, never evaluated); 0: no tuning, the grid's default value is used.
    pub tuning_runs: usize,
}

/// Salt of the fault-free runs' random stream: run `r` of cell `c` draws from
/// `Rng::for_run(seed ^ FAULT_FREE_SALT, c, r)`.
pub const FAULT_FREE_SALT: u64 = 0x0FA1_7F8E_E000_0001;
/// Salt of the tuning runs' random stream: tuning run `r` of fault hypothesis `i` in cell `c` draws
/// from `Rng::for_run(fault_stream(seed ^ TUNING_SALT, i), c, r)`.
pub const TUNING_SALT: u64 = 0x7E57_7E57_0000_0002;
/// Salt of the runs of the second and later fault hypotheses ([`fault_stream`]).
pub const FAULT_SALT: u64 = 0xFA17_5A17_9E37_79B1;

/// The master seed of the runs of fault hypothesis `fault` (index into the plant's faults):
/// `seed ^ fault · FAULT_SALT` (wrapping), so `seed` itself for the first fault — a plant with one
/// fault hypothesis draws exactly the runs it drew before campaigns evaluated every hypothesis.
pub fn fault_stream(seed: u64, fault: usize) -> u64 {
    seed ^ (fault as u64).wrapping_mul(FAULT_SALT)
}

impl Default for CampaignOptions {
    fn default() -> Self {
        CampaignOptions {
            runs: 200,
            seed: 1,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            faults: vec![0.1, 0.5, 1.0],
            disturbances: vec![0.1, 0.5, 1.0],
            fault_free_runs: 50,
            tuning_runs: 20,
        }
    }
}

/// One cell of the grid for one bank.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Cell {
    /// Bank name.
    pub bank: String,
    /// Bank kind (`luenberger`, `interval`, …).
    pub kind: String,
    /// Fault size.
    pub fault: f64,
    /// Disturbance level.
    pub disturbance: f64,
    /// Evaluated runs: `runs` per fault hypothesis.
    pub runs: usize,
    /// Decisions counted (undetermined ones included unless the bank skips them), over the runs of
    /// every fault hypothesis.
    pub decisions: u64,
    /// Wrong decisions (undetermined ones included when they count as errors).
    pub errors: u64,
    /// Undetermined decisions.
    pub undetermined: u64,
    /// `errors / decisions`.
    pub p_error: f64,
    /// Wilson 95 % interval of `p_error` over the decisions.
    pub ci95: [f64; 2],
    /// Extra: 95 % interval over the runs (normal approximation of the mean of the per-run error
    /// rates) — wider, because the decisions of one run are correlated.
    pub ci95_runs: [f64; 2],
    /// Time from a fault switch to the first decision of the new state.
    pub latency: Latency,
    /// Decisions in fault-free runs.
    pub fault_free: FaultFree,
    /// The value chosen for the bank's `"tune"` setting in this cell, if it has one.
    pub tuned: Option<f64>,
    /// The same counts over the runs of each fault hypothesis, in the plant file's order (they sum
    /// to the cell's). Absent from results written before campaigns evaluated every hypothesis.
    #[serde(default)]
    pub per_fault: Vec<PerFault>,
}

/// The counts of one bank in one cell over the runs in which one fault hypothesis switches.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct PerFault {
    /// The fault hypothesis' name.
    pub name: String,
    /// Decisions counted.
    pub decisions: u64,
    /// Wrong decisions.
    pub errors: u64,
    /// Undetermined decisions.
    pub undetermined: u64,
    /// `errors / decisions` (`NaN` when nothing was counted).
    pub p_error: f64,
    /// Switches of the truth (to and from this fault) after the guard.
    pub switches: u64,
    /// Switches detected before the next one (see [`Latency`]).
    pub detected: u64,
}

/// Decision latency over the switches of a cell's runs. A switch (at or after the guard) is
/// *detected* when a decision instant before the next switch decides the new state; its latency is
/// the time from the switch to the first such instant.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct Latency {
    /// Switches after the guard.
    pub switches: u64,
    /// Switches detected before the next one.
    pub detected: u64,
    /// Mean latency of the detected switches, s (`NaN` when none).
    pub mean: f64,
    /// Median, s.
    pub median: f64,
    /// 90th percentile, s.
    pub p90: f64,
}

impl Latency {
    /// The mean latency, if any switch was detected.
    pub fn measured_mean(&self) -> Option<f64> {
        (self.detected > 0 && self.mean.is_finite()).then_some(self.mean)
    }
}

/// Decisions of a bank in the fault-free runs of a cell.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct FaultFree {
    /// Fault-free runs.
    pub runs: usize,
    /// Decision instants.
    pub decisions: u64,
    /// Instants at which a fault was decided.
    pub false_alarms: u64,
    /// Undetermined instants.
    pub undetermined: u64,
    /// `false_alarms / decisions`: the false-alarm rate.
    pub rate: f64,
    /// Wilson 95 % interval of `rate`.
    pub ci95: [f64; 2],
}

impl FaultFree {
    /// The false-alarm rate, if there were fault-free decisions.
    pub fn measured_rate(&self) -> Option<f64> {
        (self.decisions > 0 && self.rate.is_finite()).then_some(self.rate)
    }

    /// The share of undetermined fault-free decisions, if there were any decisions.
    pub fn undetermined_share(&self) -> Option<f64> {
        (self.decisions > 0).then(|| self.undetermined as f64 / self.decisions as f64)
    }
}

/// The campaign's protocol, written with the results so that they can be re-derived.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Protocol {
    /// Plant name.
    pub plant: String,
    /// Run length, s.
    pub duration: f64,
    /// Sample time, s.
    pub sample_time: f64,
    /// The plant's first fault hypothesis (kept for readers of earlier results; every hypothesis
    /// evaluated is in `faults`).
    pub fault: String,
    /// Every fault hypothesis evaluated, in the plant file's order.
    #[serde(default)]
    pub faults: Vec<String>,
    /// Noise bound V = kσ (of the first output when there are several).
    pub noise_bound: f64,
    /// The noise bound of every output, when there are several (absent for one output).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub noise_bounds: Vec<f64>,
    /// The random source.
    pub rng: String,
}

/// Everything a campaign produces.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Results {
    /// Always [`RESULTS_FORMAT`].
    pub format: String,
    /// Master seed.
    pub seed: u64,
    /// Evaluated runs per cell and fault hypothesis.
    pub runs: usize,
    /// Every (bank, fault, disturbance) cell.
    pub cells: Vec<Cell>,
    /// What the plan found questionable but not wrong ([`Plan::warnings`]).
    #[serde(default)]
    pub warnings: Vec<String>,
    /// The protocol.
    pub protocol: Protocol,
    /// Timing (the only fields that depend on the machine and the thread count).
    pub timing: Timing,
}

impl Results {
    /// The banks' names in the order of their first cell (the plant file's order).
    ///
    /// O(cells · banks).
    pub fn banks(&self) -> Vec<&str> {
        let mut v: Vec<&str> = Vec::new();
        for c in &self.cells {
            if !v.contains(&c.bank.as_str()) {
                v.push(&c.bank);
            }
        }
        v
    }

    /// The grid's (fault, disturbance) pairs in the order of the first bank's cells (fault-major, as
    /// the campaign writes them).
    ///
    /// O(cells²) in the worst case; the grids here have tens of cells.
    pub fn grid(&self) -> Vec<(f64, f64)> {
        let mut v: Vec<(f64, f64)> = Vec::new();
        for c in &self.cells {
            if !v.contains(&(c.fault, c.disturbance)) {
                v.push((c.fault, c.disturbance));
            }
        }
        v
    }

    /// The cell of `bank` at (`fault`, `disturbance`), if evaluated.
    pub fn cell(&self, bank: &str, fault: f64, disturbance: f64) -> Option<&Cell> {
        self.cells
            .iter()
            .find(|c| c.bank == bank && c.fault == fault && c.disturbance == disturbance)
    }
}

/// Timing of a campaign.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Timing {
    /// Worker threads (merged from shards, the most a shard had).
    pub threads: usize,
    /// Wall-clock seconds (for results merged from shards, the sum of the shards' seconds:
    /// [`merge`](crate::merge)).
    pub seconds: f64,
    /// Simulated runs per second (each run evaluated by every bank; tuning runs included).
    pub runs_per_second: f64,
    /// Runs spent on tuning (each evaluated by every candidate of every tuned setting; merged from
    /// shards, the sum of the shards', each of which ran all of them).
    pub tuning_runs: usize,
}

/// Why a campaign could not run.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// The plant has no fault hypothesis to evaluate.
    #[error("the plant has no fault hypothesis")]
    NoFault,
    /// The plant has no bank.
    #[error("the plant has no bank of observers")]
    NoBank,
    /// A fault size or disturbance level out of range.
    #[error("{0}")]
    Grid(String),
    /// An option out of range: `option` is the field of [`CampaignOptions`] (`runs`, `faults`, …), so
    /// that a command line or a system file can name its own flag or key.
    #[error("{option} {value}: {message}")]
    BadOption {
        /// The field of [`CampaignOptions`].
        option: &'static str,
        /// The value given, as written back.
        value: String,
        /// What is wrong.
        message: String,
    },
    /// The campaign would hold more memory than its budget.
    #[error("{0}")]
    TooLarge(MemoryEstimate),
    /// A simulated run left the finite range: the plant is unstable over the run.
    #[error(
        "{kind} run {run}{} in the cell at fault size {fault} and disturbance level {disturbance} diverged: {detail}; the plant is unstable over the run's duration",
        hypothesis.as_ref().map_or(String::new(), |h| format!(" of fault hypothesis {h:?}"))
    )]
    Diverged {
        /// `evaluated`, `fault-free` or `tuning`.
        kind: &'static str,
        /// The run within its cell (and fault hypothesis).
        run: usize,
        /// The fault hypothesis that switches in the run (`None` for a fault-free run).
        hypothesis: Option<String>,
        /// The cell's fault size.
        fault: f64,
        /// The cell's disturbance level.
        disturbance: f64,
        /// Where (`x1 = 1e151 at sample 700 (t = 7 s)`).
        detail: String,
    },
    /// Evaluating the model failed.
    #[error("{0}")]
    Model(#[from] dyndiag_plant::EvalError),
    /// A bank could not be designed.
    #[error("{0}")]
    Bank(#[from] BankError),
}

/// The most runs of each kind per cell (evaluated, fault-free, tuning): 10⁶. Evaluated and tuning runs
/// are counted over every fault hypothesis: with k hypotheses, `runs` and `tuning_runs` are at most
/// 10⁶ / k.
///
/// Derivation: a campaign keeps, per evaluated run and bank, the run's counts of wrong and counted
/// decisions (8 bytes, for the run-level interval `ci95_runs`); everything else is summed as the
/// runs finish. 10⁶ runs × 9 cells × 7 banks (the example's grid and banks) are 504 MB; larger
/// products are refused by the memory estimate ([`plan`]). 10⁶ runs of the example's 7 banks take
/// about 3 hours per cell on one core.
pub const MAX_RUNS: usize = 1_000_000;

/// The most worker threads a campaign starts, whatever `threads` asks for: 256. Each worker holds one
/// run; workers beyond the machine's cores only add contention, and thousands of threads can fail to
/// start.
pub const MAX_WORKERS: usize = 256;

/// The most runs a worker simulates and runs through the banks together: 8, two blocks of
/// [`dyndiag_functional::batch::LANES`] lanes (the runs of one cell and fault hypothesis, evaluated side
/// by side: [`dyndiag_functional::scenario::Simulator::run_block`],
/// [`dyndiag_functional::bank::run_bank_block`]). Fewer when the memory budget cannot hold that many
/// runs per worker ([`Plan::block`]). The results do not depend on it.
pub const RUN_BLOCK: usize = 8;

/// Bytes kept per evaluated run and bank (see [`MAX_RUNS`]).
const BYTES_PER_RUN_AND_BANK: u64 = 8;

/// What a campaign will hold, by part, in bytes (upper bounds, see [`plan`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MemoryEstimate {
    /// Cells of the grid.
    pub cells: usize,
    /// The designs of every bank of every cell and the cells' simulators.
    pub designs: u64,
    /// The per-run counts of the evaluated runs and the per-cell sums.
    pub tallies: u64,
    /// One worker: one block of [`Plan::block`] runs (samples ×
    /// [`dyndiag_plant::limits::RUN_BYTES_PER_SAMPLE`] each) and one copy of a bank's design.
    pub per_worker: u64,
    /// Samples per run.
    pub samples: usize,
    /// The workers that fit (at least 1 when the campaign fits).
    pub workers: usize,
    /// The budget, [`dyndiag_plant::limits::MEMORY_BUDGET`].
    pub budget: u64,
}

impl MemoryEstimate {
    /// Designs, tallies and the workers together.
    pub fn total(&self) -> u64 {
        self.designs + self.tallies + self.workers.max(1) as u64 * self.per_worker
    }
}

fn gb(bytes: u64) -> String {
    format!("{:.2} GB", bytes as f64 / 1e9)
}

impl std::fmt::Display for MemoryEstimate {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the campaign would hold about {} (the designs of {} cells: {}; the per-run counts: {}; one worker with a run of {} samples: {}), more than the budget of {} GiB; use fewer cells, runs, banks or hypotheses, or shorter runs",
            gb(self.designs + self.tallies + self.per_worker),
            self.cells,
            gb(self.designs),
            gb(self.tallies),
            self.samples,
            gb(self.per_worker),
            self.budget >> 30
        )
    }
}

/// A campaign's options checked and its memory planned: what [`evaluate`] will hold, and how many
/// workers it will run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Plan {
    /// The estimate.
    pub memory: MemoryEstimate,
    /// Worker threads: `threads`, at most one per run, at most [`MAX_WORKERS`], and no more than fit
    /// in the budget.
    pub workers: usize,
    /// Runs a worker evaluates together: [`RUN_BLOCK`], or fewer (at least 1) when that many runs per
    /// worker would not fit in the budget beside the workers.
    pub block: usize,
    /// Deviations that make a parameter 0 or reverse its sign at some fault size of the grid without
    /// being refused (absolute and set deviations, which ignore the size): one line each, naming the
    /// plant file, the fault hypothesis, the parameter, the sizes and the value.
    pub warnings: Vec<String>,
}

fn option_error(
    option: &'static str,
    value: impl std::fmt::Display,
    message: impl Into<String>,
) -> CampaignError {
    CampaignError::BadOption {
        option,
        value: value.to_string(),
        message: message.into(),
    }
}

/// Check a campaign's options against the plant and plan its memory, before anything is designed or
/// simulated: at least one fault hypothesis and one bank; fault sizes finite, positive and allowed by
/// the deviations ([`Plant::check_fault_size`]); disturbance levels finite and non-negative; both lists
/// non-empty; at least one evaluated run and at most [`MAX_RUNS`] of each kind per cell (evaluated and
/// tuning runs over every fault hypothesis); deviations that make a parameter 0 or reverse its sign at
/// a size of the grid are warned about ([`Plan::warnings`]); and an estimate of the
/// memory — every cell's designs ([`dyndiag_functional::bank::design_bytes_bound`]), the per-run counts,
/// and per worker one run and one design — within [`dyndiag_plant::limits::MEMORY_BUDGET`]. The workers
/// are as many as asked for, and no more than fit.
pub fn plan(plant: &Plant, opts: &CampaignOptions) -> Result<Plan, CampaignError> {
    // as many input signals and noise settings as the plant has inputs and outputs
    plant
        .require_channels()
        .map_err(|e| CampaignError::Model(dyndiag_plant::EvalError::Unsupported(e)))?;
    if plant.faults.is_empty() {
        return Err(CampaignError::NoFault);
    }
    if plant.banks.is_empty() {
        return Err(CampaignError::NoBank);
    }
    if opts.faults.is_empty() {
        return Err(option_error(
            "faults",
            "(none)",
            "the grid needs at least one fault size",
        ));
    }
    if opts.disturbances.is_empty() {
        return Err(option_error(
            "disturbances",
            "(none)",
            "the grid needs at least one disturbance level",
        ));
    }
    for &f in &opts.faults {
        if !(f.is_finite() && f > 0.0) {
            return Err(option_error("faults", f, "a fault size must be finite and > 0"));
        }
        plant
            .check_fault_size(f)
            .map_err(|e| option_error("faults", f, e.to_string()))?;
    }
    for &d in &opts.disturbances {
        if !(d.is_finite() && d >= 0.0) {
            return Err(option_error(
                "disturbances",
                d,
                "a disturbance level must be finite and >= 0",
            ));
        }
    }
    if opts.runs == 0 {
        return Err(option_error("runs", 0, "at least one run per cell"));
    }
    // Evaluated and tuning runs are per fault hypothesis: the limit is on their total per cell.
    let k = plant.faults.len();
    for (option, value, per_fault) in [
        ("runs", opts.runs, true),
        ("fault_free_runs", opts.fault_free_runs, false),
        ("tuning_runs", opts.tuning_runs, true),
    ] {
        let total = if per_fault { value.saturating_mul(k) } else { value };
        if total > MAX_RUNS {
            let message = if per_fault && k > 1 {
                format!(
                    "{k} fault hypotheses × {value} = {total} runs per cell, more than the limit of {MAX_RUNS} runs per cell"
                )
            } else {
                format!("more than the limit of {MAX_RUNS} runs per cell")
            };
            return Err(option_error(option, value, message));
        }
    }
    let warnings = sign_warnings(plant, &opts.faults);
    let cells = opts.faults.len() * opts.disturbances.len();
    let hyps = k + 1;
    let nb = plant.banks.len();
    let (n, harmonics) = (
        plant.n() as u64,
        plant
            .disturbances
            .iter()
            .map(|d| d.harmonics.len())
            .sum::<usize>() as u64,
    );
    let per_cell: u64 = plant
        .banks
        .iter()
        .map(|b| dyndiag_functional::bank::design_bytes_bound(plant, b, hyps))
        .sum::<u64>()
        + hyps as u64 * 8 * (n * n + n + 2 * n * harmonics + 64);
    let designs = per_cell.saturating_mul(cells as u64);
    let tallies = (cells as u64)
        .saturating_mul((k * opts.runs) as u64)
        .saturating_mul(nb as u64 * BYTES_PER_RUN_AND_BANK)
        .saturating_add(cells as u64 * nb as u64 * 4096);
    let samples = plant.simulation.samples();
    // every input and output beyond the first of each: a number a sample, twice (the copy without
    // the feed-through the banks take)
    let extra_channels = (plant.p() + plant.q()).saturating_sub(2) as u64;
    let run_bytes = samples as u64 * (dyndiag_plant::limits::RUN_BYTES_PER_SAMPLE + 16 * extra_channels);
    let design_bytes = plant
        .banks
        .iter()
        .map(|b| dyndiag_functional::bank::design_bytes_bound(plant, b, hyps))
        .max()
        .unwrap_or(0);
    let budget = dyndiag_plant::limits::MEMORY_BUDGET;
    let room = budget.saturating_sub(designs.saturating_add(tallies));
    // The workers that fit with one run each; then as many runs per worker as still fit.
    let fit = (room / (run_bytes + design_bytes).max(1)) as usize;
    let runs_total = cells * (k * opts.runs + opts.fault_free_runs + k * opts.tuning_runs);
    let workers = opts.threads.clamp(1, MAX_WORKERS).min(runs_total.max(1)).min(fit);
    let per_block = (room / workers.max(1) as u64).saturating_sub(design_bytes) / run_bytes.max(1);
    let block = (per_block as usize).clamp(1, RUN_BLOCK);
    let per_worker = block as u64 * run_bytes + design_bytes;
    let memory = MemoryEstimate {
        cells,
        designs,
        tallies,
        per_worker,
        samples,
        workers,
        budget,
    };
    if fit == 0 {
        return Err(CampaignError::TooLarge(memory));
    }
    Ok(Plan {
        memory,
        workers,
        block,
        warnings,
    })
}

/// `x` to 13 significant digits, as short as Rust writes it (`0.06 - 0.08` is `-0.02`).
fn short(x: f64) -> String {
    format!("{x:.12e}").parse::<f64>().unwrap_or(x).to_string()
}

/// The deviations that make a parameter 0 or reverse its sign (relative to its nominal value, when
/// that is not 0) at some fault size of `sizes`: one warning per fault hypothesis, parameter and value,
/// listing the sizes. Negative relative deviations at sizes ≥ 1 are refused before this
/// ([`Plant::check_fault_size`]); relative deviations at other sizes keep the sign, so the warnings
/// are about absolute and set deviations. O(faults × deviations × sizes).
fn sign_warnings(plant: &Plant, sizes: &[f64]) -> Vec<String> {
    let nominal = plant.parameters();
    let mut out = Vec::new();
    for (i, f) in plant.faults.iter().enumerate() {
        for (j, (name, dev)) in f.deviations.iter().enumerate() {
            let Some(&(_, theta)) = nominal.iter().find(|(n, _)| n == name) else {
                continue;
            };
            if theta == 0.0 || !theta.is_finite() {
                continue;
            }
            // (value, sizes at which the deviation gives it), in grid order.
            let mut found: Vec<(f64, Vec<f64>)> = Vec::new();
            for &size in sizes {
                let v = dev.apply(theta, Some(size));
                if !(v == 0.0 || (v.is_finite() && v.signum() != theta.signum())) {
                    continue;
                }
                match found.iter_mut().find(|(x, _)| x.to_bits() == v.to_bits()) {
                    Some((_, at)) => at.push(size),
                    None => found.push((v, vec![size])),
                }
            }
            for (v, at) in found {
                let what = if v == 0.0 {
                    format!("makes {name} = 0 (nominal {})", short(theta))
                } else {
                    format!(
                        "makes {name} = {}, the opposite sign of its nominal value {}",
                        short(v),
                        short(theta)
                    )
                };
                let sizes: Vec<String> = at.iter().map(|s| short(*s)).collect();
                out.push(format!(
                    "{}: warning: at fault size{} {} the deviation \"{dev}\" of fault hypothesis \"{}\" {what}",
                    plant.deviation_at(i, j),
                    if at.len() > 1 { "s" } else { "" },
                    sizes.join(", "),
                    f.name,
                ));
            }
        }
    }
    out
}

/// Design every bank at every cell of the grid, one design at a time (each dropped at once): what
/// [`evaluate`] designs before its first run, so that a bank that cannot be designed is found before
/// anything else runs (a system's levels, a long campaign). Call after [`plan`].
pub fn check_designs(plant: &Plant, opts: &CampaignOptions) -> Result<(), CampaignError> {
    for &f in &opts.faults {
        let hyps = hypotheses(plant, Some(f))?;
        for &d in &opts.disturbances {
            for b in &plant.banks {
                design(plant, b, &hyps, d)?;
            }
        }
    }
    Ok(())
}

/// Run `work(state, item)` for every item in `0..total` on `threads` threads, each with a state of
/// its own (`S::default()`, kept from item to item: a worker's buffers).
fn parallel<S: Default>(total: usize, threads: usize, work: &(dyn Fn(&mut S, usize) + Sync)) {
    let next = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..threads.min(total.max(1)) {
            s.spawn(|| {
                let mut state = S::default();
                loop {
                    let item = next.fetch_add(1, Ordering::Relaxed);
                    if item >= total {
                        break;
                    }
                    work(&mut state, item);
                }
            });
        }
    });
}

/// Groups of `per` runs cut into blocks of at most `block` consecutive runs: the number of blocks
/// and, for block `j`, its group, first run in the group and number of runs.
#[derive(Clone, Copy)]
struct Blocks {
    per: usize,
    block: usize,
    per_group: usize,
}

impl Blocks {
    fn new(per: usize, block: usize) -> Self {
        let block = block.max(1);
        Blocks {
            per,
            block,
            per_group: per.div_ceil(block),
        }
    }

    fn count(&self, groups: usize) -> usize {
        groups * self.per_group
    }

    /// (group, first run, runs) of block `j`.
    fn get(&self, j: usize) -> (usize, usize, usize) {
        let (g, b) = (j / self.per_group, j % self.per_group);
        let first = b * self.block;
        (g, first, self.block.min(self.per - first))
    }

    /// The blocks that hold items `lo..hi` (item `g · per + r`: run `r` of group `g`), a range of
    /// block numbers: the blocks are in item order, each a run of consecutive items.
    fn jobs_in(&self, lo: usize, hi: usize) -> Range<usize> {
        if lo >= hi {
            return 0..0;
        }
        let job = |item: usize| (item / self.per) * self.per_group + (item % self.per) / self.block;
        job(lo)..job(hi - 1) + 1
    }

    /// (group, first run, runs) of the part of block `j` within items `lo..hi` (a block of
    /// [`Blocks::jobs_in`]: never empty). The blocks inside the range are the whole campaign's.
    fn get_in(&self, j: usize, lo: usize, hi: usize) -> (usize, usize, usize) {
        let (g, first, count) = self.get(j);
        let start = (g * self.per + first).max(lo);
        let end = (g * self.per + first + count).min(hi);
        (g, start - g * self.per, end.saturating_sub(start))
    }
}

/// The counts of every evaluated run of a slice of a campaign, per run and bank, as the runs finish:
/// `errors << 32 | decisions` of the fault items `first..end` (fault-free runs are summed only).
struct PerRun {
    first: usize,
    end: usize,
    banks: usize,
    counts: Vec<AtomicU64>,
}

impl PerRun {
    fn new(items: Range<usize>, banks: usize) -> Self {
        PerRun {
            first: items.start,
            end: items.end,
            banks,
            counts: (0..items.len() * banks).map(|_| AtomicU64::new(0)).collect(),
        }
    }

    /// Keep bank `b`'s counts of run `item`; counts per run fit in 32 bits: a run has at most
    /// `MAX_SAMPLES` decisions.
    fn store(&self, item: usize, b: usize, wrong: usize, counted: usize) {
        self.counts[(item - self.first) * self.banks + b].store(
            ((wrong as u64) << 32) | (counted as u64 & 0xFFFF_FFFF),
            Ordering::Relaxed,
        );
    }

    /// Bank `b`'s counts of the runs of cell `c` (`per_cell` runs each) in the slice, in run order.
    fn cell(&self, c: usize, per_cell: usize, b: usize) -> impl Iterator<Item = RunCount> + '_ {
        let lo = (c * per_cell).max(self.first);
        let hi = ((c + 1) * per_cell).min(self.end).max(lo);
        (lo..hi).map(move |item| {
            let x = self.counts[(item - self.first) * self.banks + b].load(Ordering::Relaxed);
            RunCount {
                run: (item - c * per_cell) as u32,
                errors: (x >> 32) as u32,
                decisions: (x & 0xFFFF_FFFF) as u32,
            }
        })
    }
}

/// Simulate runs `first..first + count` of cell `c` (drawn from `Rng::for_run(seed, c, run)`) into
/// the worker's buffers; the diverged ones are recorded under their items (`item + lane`), and then
/// the block is not to be evaluated (`false`).
fn simulate(
    plant: &Plant,
    sim: &Simulator,
    w: &mut Worker,
    first_div: &FirstDivergence,
    (c, settings, seed): (usize, &RunSettings, u64),
    (item, first, count): (usize, usize, usize),
) -> bool {
    w.rngs.clear();
    w.rngs
        .extend((first..first + count).map(|r| Rng::for_run(seed, c as u64, r as u64)));
    sim.run_block_into(plant, settings, &mut w.rngs, &mut w.trajs);
    let mut ok = true;
    for (lane, traj) in w.trajs.iter().enumerate() {
        ok &= !first_div.record(item + lane, traj, sim.hypotheses());
    }
    ok
}

/// A worker's buffers: the sources and trajectories of its current block, reused from block to block.
#[derive(Default)]
struct Worker {
    rngs: Vec<Rng>,
    trajs: Vec<Trajectory>,
}

/// The Wilson score interval at 95 % for `k` successes in `n` trials.
///
/// Reference: E. B. Wilson, "Probable inference, the law of succession, and statistical inference",
/// JASA 22 (1927).
pub fn wilson(k: u64, n: u64) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let z = 1.959_963_984_540_054_f64;
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// `k / n`, `NaN` when `n` is 0.
fn ratio(k: u64, n: u64) -> f64 {
    if n > 0 { k as f64 / n as f64 } else { f64::NAN }
}

/// Per tuned setting, per candidate: (wrong, counted) decisions of a cell's tuning runs, summed.
type TuneSums = Vec<Vec<(u64, u64)>>;

/// The latencies (in samples) of the switches of one run that were detected, and the number of
/// switches.
fn latencies(run: &BankRun, traj: &Trajectory) -> (u64, Vec<usize>) {
    let Some(first) = run.decisions.first().map(|d| d.k) else {
        return (0, Vec::new());
    };
    let mut switches = 0;
    let mut out = Vec::new();
    let mut di = 0;
    for k in first.max(1)..traj.truth.len() {
        if traj.truth[k] == traj.truth[k - 1] {
            continue;
        }
        switches += 1;
        let new = traj.truth[k];
        while di < run.decisions.len() && run.decisions[di].k < k {
            di += 1;
        }
        for d in &run.decisions[di..] {
            if d.truth != new {
                break; // the next switch came first
            }
            if d.decided == Some(new) {
                out.push(d.k - k);
                break;
            }
        }
    }
    (switches, out)
}

/// The value of rank `round((count − 1) q)` of a histogram (value → count), in seconds.
fn quantile(hist: &std::collections::BTreeMap<usize, u64>, count: u64, q: f64, h: f64) -> f64 {
    if count == 0 {
        return f64::NAN;
    }
    let rank = ((count - 1) as f64 * q).round() as u64;
    let mut seen = 0;
    for (&k, &c) in hist {
        seen += c;
        if seen > rank {
            return k as f64 * h;
        }
    }
    f64::NAN
}

/// The first diverged run (lowest work item) seen by the workers; items past it are skipped, so that
/// the run reported does not depend on the threads.
struct FirstDivergence {
    item: AtomicUsize,
    detail: Mutex<Option<(usize, String)>>,
}

impl FirstDivergence {
    fn new() -> Self {
        FirstDivergence {
            item: AtomicUsize::new(usize::MAX),
            detail: Mutex::new(None),
        }
    }

    fn skip(&self, item: usize) -> bool {
        item > self.item.load(Ordering::Relaxed)
    }

    fn record(
        &self,
        item: usize,
        traj: &Trajectory,
        hyps: &[dyndiag_functional::scenario::Hypothesis],
    ) -> bool {
        let Some(d) = &traj.diverged else {
            return false;
        };
        self.item.fetch_min(item, Ordering::Relaxed);
        if let Ok(mut slot) = self.detail.lock() {
            if slot.as_ref().is_none_or(|(i, _)| item < *i) {
                let truth = hyps.get(d.truth).map_or("?", |h| h.name.as_str());
                *slot = Some((item, format!("{} under hypothesis {truth:?}", d.describe())));
            }
        }
        true
    }

    fn take(self) -> Option<(usize, String)> {
        self.detail.into_inner().ok().flatten()
    }
}

/// Run a campaign. `progress(done, total)` is called as runs complete (from worker threads).
///
/// Three kinds of runs per cell, each from a random stream of its own: `tuning_runs` runs per fault
/// hypothesis on which the value of every setting written `"tune"` is chosen (the candidate with the
/// fewest wrong decisions over all of them; only when some bank has such a setting), the `runs`
/// evaluated runs per fault hypothesis with that fault switching as its `switching` says, and
/// `fault_free_runs` runs without any fault (false-alarm rate). Latencies are measured on the evaluated
/// runs, over the switches of every fault. A cell's counts are summed over every hypothesis' runs,
/// and given per hypothesis in [`Cell::per_fault`].
///
/// Run `r` of fault hypothesis `i` in cell `(f, d)` (index `c` in fault-major order) draws from
/// `Rng::for_run(fault_stream(seed, i), c, r)` ([`fault_stream`]: the first hypothesis' runs are those
/// of `Rng::for_run(seed, c, r)`) and is evaluated by every bank (common random numbers: the banks are
/// compared on the same runs). The results are sums of integers in a fixed order, so they are
/// identical for any number of threads. Workers take blocks of up to [`RUN_BLOCK`] runs of one cell
/// and hypothesis, simulated side by side and run through the banks together (Luenberger banks in
/// lanes, bit for bit what one run at a time gives: [`evaluate_in_blocks`]). The same campaign cut
/// into shards run apart ([`evaluate_shard`]) and merged ([`merge`](crate::merge)) gives the same
/// results.
///
/// The options are checked and the memory planned first ([`plan`]; its warnings are kept in
/// [`Results::warnings`]); a run that diverges (its state leaves the finite range) ends the campaign
/// with [`CampaignError::Diverged`].
///
/// Complexity: cells × hypotheses × runs × (samples · (n² + banks · hypotheses · n²)).
pub fn evaluate(
    plant: &Plant,
    opts: &CampaignOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Results, CampaignError> {
    evaluate_in_blocks(plant, opts, RUN_BLOCK, progress)
}

/// [`evaluate`] with at most `block` runs (at least 1, at most what the plan allows: [`Plan::block`])
/// simulated and evaluated together by a worker: the same results whatever `block` (and the
/// number of threads), which is what this entry point is for (tests, measurements); `progress` is
/// called once per block.
///
/// The runs of a block belong to one cell and one fault hypothesis (or to the fault-free runs of
/// one cell); they are simulated side by side ([`Simulator::run_block_into`]) and every bank runs
/// over the block ([`run_bank_block`]: Luenberger banks in lanes, other kinds one run at a time);
/// their counts are added to the cell's integer sums.
pub fn evaluate_in_blocks(
    plant: &Plant,
    opts: &CampaignOptions,
    block: usize,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Results, CampaignError> {
    let (partial, per_run) = run_slice(plant, opts, block, Shard::WHOLE, progress)?;
    let per_cell = plant.faults.len() * opts.runs;
    Ok(results_of(&partial, &|c, b| {
        per_run.cell(c, per_cell, b).collect()
    }))
}

/// Run shard `shard` of a campaign: every tuning run (the same tuned values as [`evaluate`]
/// chooses), then the evaluated and fault-free runs of the shard's slice ([`Shard`] gives the rule:
/// consecutive work items, as many in every shard to one), each drawing from the random stream it
/// draws in [`evaluate`]. `file` is recorded as the plant's identity ([`PlantFile::of`] the file's
/// bytes), for [`merge`](crate::merge) to check; `progress(done, total)` counts the tuning runs and
/// the shard's runs.
///
/// Guarantee: [`merge`](crate::merge) of the partials of shards `0/N … (N−1)/N` of one plant and
/// options gives the [`Results`] of [`evaluate`], bit for bit, the timing apart, for every N ≥ 1
/// (shards with no run when N exceeds the runs). The options are checked as [`evaluate`] checks
/// them, and a shard that is not `I/N` with `I < N` is refused as [`CampaignError::BadOption`]
/// `shard`; a diverging run ends the shard with [`CampaignError::Diverged`] (the first of the
/// shard's).
///
/// Complexity: every cell's designs and tuning runs, then the shard's share of [`evaluate`]'s
/// runs; memory: [`evaluate`]'s, and 12 bytes more per evaluated run of the slice and bank.
pub fn evaluate_shard(
    plant: &Plant,
    file: &PlantFile,
    opts: &CampaignOptions,
    shard: Shard,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Partial, CampaignError> {
    let (mut partial, per_run) = run_slice(plant, opts, RUN_BLOCK, shard, progress)?;
    partial.plant_file = file.clone();
    let per_cell = plant.faults.len() * opts.runs;
    for (c, cell) in partial.cells.iter_mut().enumerate() {
        for (b, s) in cell.banks.iter_mut().enumerate() {
            s.runs = per_run.cell(c, per_cell, b).collect();
        }
    }
    Ok(partial)
}

/// The campaign's protocol, for [`Results::protocol`].
fn protocol(plant: &Plant) -> Protocol {
    Protocol {
        plant: plant.name.clone(),
        duration: plant.simulation.duration,
        sample_time: plant.simulation.sample_time,
        fault: plant.faults[0].name.clone(),
        faults: plant.faults.iter().map(|f| f.name.clone()).collect(),
        noise_bound: plant.noise[0].bound(),
        noise_bounds: if plant.q() > 1 {
            plant.noise.iter().map(|n| n.bound()).collect()
        } else {
            Vec::new()
        },
        rng: "SplitMix64, Rng::for_run(fault_stream(seed, hypothesis), cell, run); normals by Box-Muller"
            .into(),
    }
}

/// The work of a slice of a campaign: the plan, every cell's designs, every tuning run, then the
/// evaluated and fault-free runs of `shard`'s items, in blocks of at most `block` runs. The partial's
/// runs are left empty: the per-run counts are returned beside it.
fn run_slice(
    plant: &Plant,
    opts: &CampaignOptions,
    block: usize,
    shard: Shard,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(Partial, PerRun), CampaignError> {
    let plan = plan(plant, opts)?;
    if !shard.is_valid() {
        return Err(option_error(
            "shard",
            shard,
            "give I/N with 0 <= I < N (shards 0/N to N-1/N)",
        ));
    }
    let block = block.clamp(1, plan.block);
    let t0 = Instant::now();
    // Per cell: the simulator (hypotheses at the cell's fault size) and every bank's design.
    let mut cells: Vec<(f64, f64, Simulator, Vec<BankDesign>)> = Vec::new();
    for &f in &opts.faults {
        let hyps = hypotheses(plant, Some(f))?;
        let sim = Simulator::new(plant, hyps.clone());
        for &d in &opts.disturbances {
            let designs = plant
                .banks
                .iter()
                .map(|b| design(plant, b, &hyps, d))
                .collect::<Result<Vec<_>, _>>()?;
            cells.push((f, d, sim.clone(), designs));
        }
    }
    let nb = plant.banks.len();
    // Fault hypotheses: the evaluated and tuning runs of a cell are `k` blocks of runs, one per
    // hypothesis switching in the truth (item = (c · k + i) · runs + r).
    let k = plant.faults.len();
    let fault_settings = |i: usize, d: f64| RunSettings {
        fault: Some(i),
        disturbance_scale: d,
        keep_states: false,
    };
    let grid: Vec<(f64, f64)> = cells.iter().map(|c| (c.0, c.1)).collect();
    let diverged = |kind: &'static str, c: usize, fault: Option<usize>, run: usize, detail: String| {
        CampaignError::Diverged {
            kind,
            run,
            hypothesis: fault.map(|i| plant.faults[i].name.clone()),
            fault: grid[c].0,
            disturbance: grid[c].1,
            detail,
        }
    };
    // Work item → (cell, fault hypothesis, run) for blocks of `per` runs per hypothesis and cell.
    let split = |item: usize, per: usize| (item / (k * per), item / per % k, item % per);
    // Tuning: every candidate of every "tune" setting on runs of their own stream.
    let tunable: Vec<(usize, &'static [f64])> = plant
        .banks
        .iter()
        .enumerate()
        .filter_map(|(b, bank)| tuning_grid(bank).map(|g| (b, g.0)))
        .collect();
    let tune_runs = if tunable.is_empty() { 0 } else { opts.tuning_runs };
    let tune_total = cells.len() * k * tune_runs;
    let fault_total = cells.len() * k * opts.runs;
    let free_total = cells.len() * opts.fault_free_runs;
    // The shard's work items: fault items first, then fault-free items.
    let items = shard.items(fault_total + free_total);
    let total = tune_total + items.len();
    let done = AtomicUsize::new(0);
    let threads = plan.workers;
    // (cell, tunable index, candidate) → (errors, decisions), summed as the runs finish.
    let tune_sums: Vec<Mutex<TuneSums>> = (0..cells.len())
        .map(|_| {
            Mutex::new(
                tunable
                    .iter()
                    .map(|&(_, grid)| vec![(0, 0); grid.len()])
                    .collect(),
            )
        })
        .collect();
    let first = FirstDivergence::new();
    let tune_blocks = Blocks::new(tune_runs, block);
    parallel(
        tune_blocks.count(cells.len() * k),
        threads,
        &|w: &mut Worker, j| {
            let (g, r0, count) = tune_blocks.get(j);
            let item = g * tune_runs + r0;
            if first.skip(item) {
                return;
            }
            let (c, i) = (g / k, g % k);
            let settings = fault_settings(i, cells[c].1);
            let seed = fault_stream(opts.seed ^ TUNING_SALT, i);
            if !simulate(
                plant,
                &cells[c].2,
                w,
                &first,
                (c, &settings, seed),
                (item, r0, count),
            ) {
                return;
            }
            let designs = &cells[c].3;
            let out: Vec<Vec<(u64, u64)>> = tunable
                .iter()
                .map(|&(b, grid)| {
                    grid.iter()
                        .map(|&v| {
                            let des = designs[b].clone().with_tuned(v);
                            run_bank_block(plant, &des, &w.trajs)
                                .iter()
                                .map(|run| run.tally())
                                .fold((0, 0), |(e, n), (counted, wrong, _)| {
                                    (e + wrong as u64, n + counted as u64)
                                })
                        })
                        .collect()
                })
                .collect();
            if let Ok(mut sums) = tune_sums[c].lock() {
                for (acc, row) in sums.iter_mut().zip(&out) {
                    for (a, x) in acc.iter_mut().zip(row) {
                        a.0 += x.0;
                        a.1 += x.1;
                    }
                }
            }
            progress(done.fetch_add(count, Ordering::Relaxed) + count, total);
        },
    );
    if let Some((item, detail)) = first.take() {
        let (c, i, r) = split(item, tune_runs);
        return Err(diverged("tuning", c, Some(i), r, detail));
    }
    for (c, cell) in cells.iter_mut().enumerate().filter(|_| tune_runs > 0) {
        let sums = std::mem::take(&mut *tune_sums[c].lock().unwrap_or_else(|p| p.into_inner()));
        for (ti, &(b, grid)) in tunable.iter().enumerate() {
            let mut best = (f64::INFINITY, grid[0]);
            for (gi, &v) in grid.iter().enumerate() {
                let (e, n) = sums.get(ti).and_then(|g| g.get(gi)).copied().unwrap_or((0, 0));
                let p = if n > 0 { e as f64 / n as f64 } else { f64::INFINITY };
                if p < best.0 {
                    best = (p, v);
                }
            }
            cell.3[b] = cell.3[b].clone().with_tuned(best.1);
        }
    }
    // The evaluated runs of the slice: fault runs, then fault-free runs. Per evaluated run and bank
    // the counts (for the run-level interval); everything else summed per cell.
    let (fault_lo, fault_hi) = (items.start.min(fault_total), items.end.min(fault_total));
    let (free_lo, free_hi) = (
        items.start.max(fault_total) - fault_total,
        items.end.max(fault_total) - fault_total,
    );
    let per_run = PerRun::new(fault_lo..fault_hi, nb);
    let sums: Vec<Mutex<Vec<BankSums>>> = cells
        .iter()
        .map(|(_, _, _, designs)| {
            Mutex::new(
                plant
                    .banks
                    .iter()
                    .zip(designs)
                    .map(|(bank, des)| {
                        BankSums::new(bank.name.clone(), bank.kind().as_str().to_string(), des.tuned, k)
                    })
                    .collect(),
            )
        })
        .collect();
    let first = FirstDivergence::new();
    let fault_blocks = Blocks::new(opts.runs, block);
    let free_blocks = Blocks::new(opts.fault_free_runs, block);
    let fault_jobs = fault_blocks.jobs_in(fault_lo, fault_hi);
    let free_jobs = free_blocks.jobs_in(free_lo, free_hi);
    parallel(
        fault_jobs.len() + free_jobs.len(),
        threads,
        &|w: &mut Worker, j| {
            // (cell, fault hypothesis, first item, first run, runs, seed)
            let (c, fault, item, r0, count, seed) = if j >= fault_jobs.len() {
                let (c, r0, count) =
                    free_blocks.get_in(free_jobs.start + j - fault_jobs.len(), free_lo, free_hi);
                let item = fault_total + c * opts.fault_free_runs + r0;
                (c, None, item, r0, count, opts.seed ^ FAULT_FREE_SALT)
            } else {
                let (g, r0, count) = fault_blocks.get_in(fault_jobs.start + j, fault_lo, fault_hi);
                let i = g % k;
                (
                    g / k,
                    Some(i),
                    g * opts.runs + r0,
                    r0,
                    count,
                    fault_stream(opts.seed, i),
                )
            };
            if first.skip(item) {
                return;
            }
            let settings = RunSettings {
                fault,
                disturbance_scale: cells[c].1,
                keep_states: false,
            };
            if !simulate(
                plant,
                &cells[c].2,
                w,
                &first,
                (c, &settings, seed),
                (item, r0, count),
            ) {
                return;
            }
            let designs = &cells[c].3;
            let mut out = vec![Tally::default(); nb];
            let mut lat: Vec<Vec<usize>> = vec![Vec::new(); nb];
            for (b, des) in designs.iter().enumerate() {
                let runs = run_bank_block(plant, des, &w.trajs);
                for (lane, (run, traj)) in runs.iter().zip(&w.trajs).enumerate() {
                    let t = if fault.is_none() {
                        // Errors here are decisions of a fault (undetermined ones are counted apart).
                        let wrong = run
                            .decisions
                            .iter()
                            .filter(|x| x.decided.is_some_and(|i| i != x.truth))
                            .count();
                        let und = run.decisions.iter().filter(|x| x.decided.is_none()).count();
                        Tally {
                            decisions: run.decisions.len() as u64,
                            errors: wrong as u64,
                            undetermined: und as u64,
                            switches: 0,
                            detected: 0,
                        }
                    } else {
                        let (counted, wrong, und) = run.tally();
                        let (switches, l) = latencies(run, traj);
                        per_run.store(item + lane, b, wrong, counted);
                        let detected = l.len() as u64;
                        lat[b].extend(l);
                        Tally {
                            decisions: counted as u64,
                            errors: wrong as u64,
                            undetermined: und as u64,
                            switches,
                            detected,
                        }
                    };
                    out[b].add(&t);
                }
            }
            if let Ok(mut cell) = sums[c].lock() {
                for (b, t) in out.iter().enumerate() {
                    let s = &mut cell[b];
                    match fault {
                        None => s.fault_free.add(t),
                        Some(i) => {
                            s.fault.add(t);
                            if let Some(p) = s.per_fault.get_mut(i) {
                                p.add(t);
                            }
                        }
                    }
                    for &n in &lat[b] {
                        *s.latencies.entry(n).or_default() += 1;
                    }
                }
            }
            progress(done.fetch_add(count, Ordering::Relaxed) + count, total);
        },
    );
    if let Some((item, detail)) = first.take() {
        return Err(if item >= fault_total {
            let j = item - fault_total;
            diverged(
                "fault-free",
                j / opts.fault_free_runs,
                None,
                j % opts.fault_free_runs,
                detail,
            )
        } else {
            let (c, i, r) = split(item, opts.runs);
            diverged("evaluated", c, Some(i), r, detail)
        });
    }
    let out_cells: Vec<PartialCell> = cells
        .iter()
        .zip(sums)
        .map(|((f, d, _, _), m)| PartialCell {
            fault: *f,
            disturbance: *d,
            banks: m.into_inner().unwrap_or_else(|p| p.into_inner()),
        })
        .collect();
    let seconds = t0.elapsed().as_secs_f64();
    let partial = Partial {
        format: PARTIAL_FORMAT.to_string(),
        version: env!("CARGO_PKG_VERSION").to_string(),
        shard,
        plant_file: PlantFile {
            path: plant.file().to_string(),
            sha256: String::new(),
        },
        seed: opts.seed,
        options: opts.into(),
        items: Items {
            first: items.start,
            end: items.end,
            total: fault_total + free_total,
        },
        warnings: plan.warnings,
        protocol: protocol(plant),
        cells: out_cells,
        timing: Timing {
            threads,
            seconds,
            runs_per_second: total as f64 / seconds.max(1e-9),
            tuning_runs: tune_total,
        },
    };
    Ok((partial, per_run))
}

/// A campaign's [`Results`] from the sums of its runs: the one computation that finishes a campaign,
/// whether run on one machine ([`evaluate`]) or merged from shards ([`merge`](crate::merge)), so that
/// the two give the same bits. `partial` holds every run of the campaign (its sums and header: the
/// options, protocol, warnings and timing are copied as they are); `runs(c, b)` gives bank `b`'s
/// counts of every evaluated run of cell `c`, in run order (the partial's own runs are not read).
///
/// O(cells · banks · (hypotheses + latency bins + runs)).
pub(crate) fn results_of(partial: &Partial, runs: &dyn Fn(usize, usize) -> Vec<RunCount>) -> Results {
    let o = &partial.options;
    let k = partial.protocol.faults.len();
    let h = partial.protocol.sample_time;
    let nb = partial.cells.first().map_or(0, |c| c.banks.len());
    let mut out = Vec::new();
    for b in 0..nb {
        for (c, cell) in partial.cells.iter().enumerate() {
            let s = &cell.banks[b];
            // Every evaluated run of the cell, hypothesis by hypothesis.
            let per_cell = k * o.runs;
            let rates: Vec<f64> = runs(c, b)
                .iter()
                .map(|r| (r.errors as f64, r.decisions as f64))
                .filter(|&(_, n)| n > 0.0)
                .map(|(e, n)| e / n)
                .collect();
            let mean = rates.iter().sum::<f64>() / rates.len().max(1) as f64;
            let var =
                rates.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (rates.len().max(2) - 1) as f64;
            let half = 1.96 * (var / rates.len().max(1) as f64).sqrt();
            let detected: u64 = s.latencies.values().sum();
            let lat_sum: u64 = s.latencies.iter().map(|(&k, &c)| k as u64 * c).sum();
            let latency = Latency {
                switches: s.fault.switches,
                detected,
                mean: if detected == 0 {
                    f64::NAN
                } else {
                    lat_sum as f64 * h / detected as f64
                },
                median: quantile(&s.latencies, detected, 0.5, h),
                p90: quantile(&s.latencies, detected, 0.9, h),
            };
            let (fd, fa) = (s.fault_free.decisions, s.fault_free.errors);
            let fault_free = FaultFree {
                runs: o.fault_free_runs,
                decisions: fd,
                false_alarms: fa,
                undetermined: s.fault_free.undetermined,
                rate: if fd > 0 { fa as f64 / fd as f64 } else { f64::NAN },
                ci95: wilson(fa, fd),
            };
            let (decisions, errors) = (s.fault.decisions, s.fault.errors);
            let per_fault = partial
                .protocol
                .faults
                .iter()
                .zip(&s.per_fault)
                .map(|(name, t)| PerFault {
                    name: name.clone(),
                    decisions: t.decisions,
                    errors: t.errors,
                    undetermined: t.undetermined,
                    p_error: ratio(t.errors, t.decisions),
                    switches: t.switches,
                    detected: t.detected,
                })
                .collect();
            out.push(Cell {
                bank: s.bank.clone(),
                kind: s.kind.clone(),
                fault: cell.fault,
                disturbance: cell.disturbance,
                runs: per_cell,
                decisions,
                errors,
                undetermined: s.fault.undetermined,
                p_error: ratio(errors, decisions),
                ci95: wilson(errors, decisions),
                ci95_runs: [(mean - half).max(0.0), (mean + half).min(1.0)],
                latency,
                fault_free,
                tuned: s.tuned,
                per_fault,
            });
        }
    }
    Results {
        format: RESULTS_FORMAT.to_string(),
        seed: partial.seed,
        runs: o.runs,
        cells: out,
        warnings: partial.warnings.clone(),
        protocol: partial.protocol.clone(),
        timing: partial.timing.clone(),
    }
}

/// The cells as CSV (same rows as the JSON): the error counts with both intervals, the decision
/// latency (`latency_*` in seconds, empty when no switch was detected), the false-alarm rate of the
/// fault-free runs with its interval, and the tuned value (empty when the bank has no `"tune"`
/// setting). Fields are quoted as CSV requires (RFC 4180: a bank name with a comma, a quote or a
/// line break is enclosed in quotes, its quotes doubled); records end with `\n`.
pub fn to_csv(r: &Results) -> String {
    const HEADER: [&str; 25] = [
        "bank",
        "kind",
        "fault",
        "disturbance",
        "runs",
        "decisions",
        "errors",
        "undetermined",
        "p_error",
        "ci95_lo",
        "ci95_hi",
        "ci95_runs_lo",
        "ci95_runs_hi",
        "switches",
        "detected",
        "latency_mean",
        "latency_median",
        "latency_p90",
        "fault_free_runs",
        "fault_free_decisions",
        "false_alarms",
        "false_alarm_rate",
        "false_alarm_lo",
        "false_alarm_hi",
        "tuned",
    ];
    let opt = |x: f64| {
        if x.is_finite() {
            format!("{x:.6}")
        } else {
            String::new()
        }
    };
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    // Writing into memory cannot fail.
    let _ = w.write_record(HEADER);
    for c in &r.cells {
        let l = &c.latency;
        let f = &c.fault_free;
        let _ = w.write_record([
            c.bank.clone(),
            c.kind.clone(),
            c.fault.to_string(),
            c.disturbance.to_string(),
            c.runs.to_string(),
            c.decisions.to_string(),
            c.errors.to_string(),
            c.undetermined.to_string(),
            format!("{:.6}", c.p_error),
            format!("{:.6}", c.ci95[0]),
            format!("{:.6}", c.ci95[1]),
            format!("{:.6}", c.ci95_runs[0]),
            format!("{:.6}", c.ci95_runs[1]),
            l.switches.to_string(),
            l.detected.to_string(),
            opt(l.mean),
            opt(l.median),
            opt(l.p90),
            f.runs.to_string(),
            f.decisions.to_string(),
            f.false_alarms.to_string(),
            opt(f.rate),
            opt(f.ci95[0]),
            opt(f.ci95[1]),
            c.tuned.map(|t| format!("{t}")).unwrap_or_default(),
        ]);
    }
    let bytes = w.into_inner().unwrap_or_default();
    // Every field is a Rust string, so the bytes are UTF-8.
    String::from_utf8(bytes).unwrap_or_default()
}
