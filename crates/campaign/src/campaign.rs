//! The campaign: every cell of the grid (fault size × disturbance level) for every bank, many runs each,
//! in parallel, reproducibly.

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use dyndiag_functional::bank::{BankDesign, BankError, BankRun, design, run_bank, tuning_grid};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, Trajectory, hypotheses};
use dyndiag_plant::Plant;
use serde::{Deserialize, Serialize};

/// The format tag of [`Results`].
pub const RESULTS_FORMAT: &str = "dyndiag.evaluation.v2";

/// Settings of a campaign.
#[derive(Clone, Debug)]
pub struct CampaignOptions {
    /// Runs per cell.
    pub runs: usize,
    /// Master seed: run `r` of cell `c` draws from `Rng::for_run(seed, c, r)`.
    pub seed: u64,
    /// Worker threads (results do not depend on it).
    pub threads: usize,
    /// Fault sizes (relative deviations, 0.1 = 10 %).
    pub faults: Vec<f64>,
    /// Disturbance levels (scale of every harmonic amplitude).
    pub disturbances: Vec<f64>,
    /// Fault-free runs per cell (the fault never switches on), for the false-alarm rate.
    pub fault_free_runs: usize,
    /// Runs per cell on which a bank's setting written `"tune"` is chosen (a random stream of their
    /// own, never evaluated); 0: no tuning, the grid's default value is used.
    pub tuning_runs: usize,
}

/// Salt of the fault-free runs' random stream: run `r` of cell `c` draws from
/// `Rng::for_run(seed ^ FAULT_FREE_SALT, c, r)`.
pub const FAULT_FREE_SALT: u64 = 0x0FA1_7F8E_E000_0001;
/// Salt of the tuning runs' random stream (`Rng::for_run(seed ^ TUNING_SALT, c, r)`).
pub const TUNING_SALT: u64 = 0x7E57_7E57_0000_0002;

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
    /// Runs.
    pub runs: usize,
    /// Decisions counted (undetermined ones included unless the bank skips them).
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
    /// The fault hypothesis evaluated (the plant's first).
    pub fault: String,
    /// Noise bound V = kσ.
    pub noise_bound: f64,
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
    /// Runs per cell.
    pub runs: usize,
    /// Every (bank, fault, disturbance) cell.
    pub cells: Vec<Cell>,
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
    /// Worker threads.
    pub threads: usize,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Simulated runs per second (each run evaluated by every bank; tuning runs included).
    pub runs_per_second: f64,
    /// Runs spent on tuning (each evaluated by every candidate of every tuned setting).
    pub tuning_runs: usize,
}

/// Run `work(item)` for every item in `0..total` on `threads` threads.
fn parallel(total: usize, threads: usize, work: &(dyn Fn(usize) + Sync)) {
    let next = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..threads.min(total.max(1)) {
            s.spawn(|| {
                loop {
                    let item = next.fetch_add(1, Ordering::Relaxed);
                    if item >= total {
                        break;
                    }
                    work(item);
                }
            });
        }
    });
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
    /// Evaluating the model failed.
    #[error("{0}")]
    Model(#[from] dyndiag_plant::EvalError),
    /// A bank could not be designed.
    #[error("{0}")]
    Bank(#[from] BankError),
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

/// Per-run tallies of one bank in one cell.
#[derive(Clone, Copy, Debug, Default)]
struct Tally {
    decisions: u64,
    errors: u64,
    undetermined: u64,
    switches: u64,
}

/// Per tuning run: per tuned setting, per candidate, (wrong, counted) decisions.
type TuneTally = Vec<Vec<(u64, u64)>>;
/// Per evaluated run: per bank, the tally and the latencies.
type RunTally = (Vec<Tally>, Vec<Vec<f64>>);

/// The latencies (s) of the switches of one run that were detected, and the number of switches.
fn latencies(run: &BankRun, traj: &Trajectory, h: f64) -> (u64, Vec<f64>) {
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
                out.push((d.k - k) as f64 * h);
                break;
            }
        }
    }
    (switches, out)
}

fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * q).round() as usize;
    sorted[i]
}

/// Run a campaign. `progress(done, total)` is called as runs complete (from worker threads).
///
/// Three kinds of runs per cell, each from a random stream of its own: `tuning_runs` runs on which the
/// value of every setting written `"tune"` is chosen (the candidate with the fewest wrong decisions;
/// only when some bank has such a setting), the `runs` evaluated runs with the fault switching, and
/// `fault_free_runs` runs without the fault (false-alarm rate). Latencies are measured on the
/// evaluated runs.
///
/// Every run of cell `(f, d)` (index `c` in fault-major order) draws from `Rng::for_run(seed, c, r)` and
/// is evaluated by every bank (common random numbers: the banks are compared on the same runs). The
/// results are sums of integers in a fixed order, so they are identical for any number of threads.
///
/// Complexity: cells × runs × (samples · (n² + banks · hypotheses · n²)).
pub fn evaluate(
    plant: &Plant,
    opts: &CampaignOptions,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Results, CampaignError> {
    if plant.faults.is_empty() {
        return Err(CampaignError::NoFault);
    }
    if plant.banks.is_empty() {
        return Err(CampaignError::NoBank);
    }
    for &f in &opts.faults {
        if !(f.is_finite() && f > 0.0) {
            return Err(CampaignError::Grid(format!(
                "fault size {f}: must be finite and > 0"
            )));
        }
    }
    for &d in &opts.disturbances {
        if !(d.is_finite() && d >= 0.0) {
            return Err(CampaignError::Grid(format!(
                "disturbance level {d}: must be finite and >= 0"
            )));
        }
    }
    let t0 = Instant::now();
    let h = plant.simulation.sample_time;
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
    let fault_settings = |d: f64| RunSettings {
        fault: Some(0),
        disturbance_scale: d,
        keep_states: false,
    };
    // Tuning: every candidate of every "tune" setting on runs of their own stream.
    let tunable: Vec<(usize, &'static [f64])> = plant
        .banks
        .iter()
        .enumerate()
        .filter_map(|(b, bank)| tuning_grid(bank).map(|g| (b, g.0)))
        .collect();
    let tune_runs = if tunable.is_empty() { 0 } else { opts.tuning_runs };
    let tune_total = cells.len() * tune_runs;
    let fault_total = cells.len() * opts.runs;
    let free_total = cells.len() * opts.fault_free_runs;
    let total = tune_total + fault_total + free_total;
    let done = AtomicUsize::new(0);
    let threads = opts.threads.max(1).min(total.max(1));
    // (cell, tunable index, candidate) → (errors, decisions), summed per run in a fixed order.
    let tune_tallies: Vec<Mutex<TuneTally>> = (0..tune_total).map(|_| Mutex::new(Vec::new())).collect();
    parallel(tune_total, threads, &|item| {
        let (c, r) = (item / tune_runs, item % tune_runs);
        let (_, d, sim, designs) = &cells[c];
        let mut rng = Rng::for_run(opts.seed ^ TUNING_SALT, c as u64, r as u64);
        let traj = sim.run(plant, &fault_settings(*d), &mut rng);
        let out: Vec<Vec<(u64, u64)>> = tunable
            .iter()
            .map(|&(b, grid)| {
                grid.iter()
                    .map(|&v| {
                        let des = designs[b].clone().with_tuned(v);
                        let (counted, wrong, _) = run_bank(plant, &des, &traj, false).tally();
                        (wrong as u64, counted as u64)
                    })
                    .collect()
            })
            .collect();
        if let Ok(mut slot) = tune_tallies[item].lock() {
            *slot = out;
        }
        progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
    });
    let tune_tallies: Vec<TuneTally> = tune_tallies
        .into_iter()
        .map(|m| m.into_inner().unwrap_or_default())
        .collect();
    for (c, cell) in cells.iter_mut().enumerate().filter(|_| tune_runs > 0) {
        for (ti, &(b, grid)) in tunable.iter().enumerate() {
            let mut best = (f64::INFINITY, grid[0]);
            for (gi, &v) in grid.iter().enumerate() {
                let (mut e, mut n) = (0u64, 0u64);
                for r in 0..tune_runs {
                    if let Some(x) = tune_tallies[c * tune_runs + r].get(ti).and_then(|g| g.get(gi)) {
                        e += x.0;
                        n += x.1;
                    }
                }
                let p = if n > 0 { e as f64 / n as f64 } else { f64::INFINITY };
                if p < best.0 {
                    best = (p, v);
                }
            }
            cell.3[b] = cell.3[b].clone().with_tuned(best.1);
        }
    }
    // The evaluated runs: fault runs, then fault-free runs.
    let tallies: Vec<Mutex<RunTally>> = (0..fault_total + free_total)
        .map(|_| Mutex::new((vec![Tally::default(); nb], vec![Vec::new(); nb])))
        .collect();
    parallel(fault_total + free_total, threads, &|item| {
        let free = item >= fault_total;
        let (c, r, seed) = if free {
            let i = item - fault_total;
            (
                i / opts.fault_free_runs,
                i % opts.fault_free_runs,
                opts.seed ^ FAULT_FREE_SALT,
            )
        } else {
            (item / opts.runs, item % opts.runs, opts.seed)
        };
        let (_, d, sim, designs) = &cells[c];
        let mut rng = Rng::for_run(seed, c as u64, r as u64);
        let settings = RunSettings {
            fault: (!free).then_some(0),
            ..fault_settings(*d)
        };
        let traj = sim.run(plant, &settings, &mut rng);
        let mut out = vec![Tally::default(); nb];
        let mut lat = vec![Vec::new(); nb];
        for (b, des) in designs.iter().enumerate() {
            let run = run_bank(plant, des, &traj, false);
            if free {
                // Errors here are decisions of a fault (undetermined ones are counted apart).
                let wrong = run
                    .decisions
                    .iter()
                    .filter(|x| x.decided.is_some_and(|i| i != x.truth))
                    .count();
                let und = run.decisions.iter().filter(|x| x.decided.is_none()).count();
                out[b] = Tally {
                    decisions: run.decisions.len() as u64,
                    errors: wrong as u64,
                    undetermined: und as u64,
                    switches: 0,
                };
            } else {
                let (counted, wrong, und) = run.tally();
                let (switches, l) = latencies(&run, &traj, h);
                out[b] = Tally {
                    decisions: counted as u64,
                    errors: wrong as u64,
                    undetermined: und as u64,
                    switches,
                };
                lat[b] = l;
            }
        }
        if let Ok(mut slot) = tallies[item].lock() {
            *slot = (out, lat);
        }
        progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
    });
    let tallies: Vec<RunTally> = tallies
        .into_iter()
        .map(|m| m.into_inner().unwrap_or_default())
        .collect();
    let mut out = Vec::new();
    for (b, bank) in plant.banks.iter().enumerate() {
        for (c, (f, d, _, designs)) in cells.iter().enumerate() {
            let runs: Vec<Tally> = (0..opts.runs).map(|r| tallies[c * opts.runs + r].0[b]).collect();
            let decisions: u64 = runs.iter().map(|t| t.decisions).sum();
            let errors: u64 = runs.iter().map(|t| t.errors).sum();
            let undetermined: u64 = runs.iter().map(|t| t.undetermined).sum();
            let rates: Vec<f64> = runs
                .iter()
                .filter(|t| t.decisions > 0)
                .map(|t| t.errors as f64 / t.decisions as f64)
                .collect();
            let mean = rates.iter().sum::<f64>() / rates.len().max(1) as f64;
            let var =
                rates.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (rates.len().max(2) - 1) as f64;
            let half = 1.96 * (var / rates.len().max(1) as f64).sqrt();
            let mut lat: Vec<f64> = (0..opts.runs)
                .flat_map(|r| tallies[c * opts.runs + r].1[b].iter().copied())
                .collect();
            lat.sort_by(f64::total_cmp);
            let latency = Latency {
                switches: runs.iter().map(|t| t.switches).sum(),
                detected: lat.len() as u64,
                mean: if lat.is_empty() {
                    f64::NAN
                } else {
                    lat.iter().sum::<f64>() / lat.len() as f64
                },
                median: quantile(&lat, 0.5),
                p90: quantile(&lat, 0.9),
            };
            let free: Vec<Tally> = (0..opts.fault_free_runs)
                .map(|r| tallies[fault_total + c * opts.fault_free_runs + r].0[b])
                .collect();
            let fd: u64 = free.iter().map(|t| t.decisions).sum();
            let fa: u64 = free.iter().map(|t| t.errors).sum();
            let fault_free = FaultFree {
                runs: opts.fault_free_runs,
                decisions: fd,
                false_alarms: fa,
                undetermined: free.iter().map(|t| t.undetermined).sum(),
                rate: if fd > 0 { fa as f64 / fd as f64 } else { f64::NAN },
                ci95: wilson(fa, fd),
            };
            out.push(Cell {
                bank: bank.name.clone(),
                kind: bank.kind().as_str().to_string(),
                fault: *f,
                disturbance: *d,
                runs: opts.runs,
                decisions,
                errors,
                undetermined,
                p_error: if decisions > 0 {
                    errors as f64 / decisions as f64
                } else {
                    f64::NAN
                },
                ci95: wilson(errors, decisions),
                ci95_runs: [(mean - half).max(0.0), (mean + half).min(1.0)],
                latency,
                fault_free,
                tuned: designs[b].tuned,
            });
        }
    }
    let seconds = t0.elapsed().as_secs_f64();
    Ok(Results {
        format: RESULTS_FORMAT.to_string(),
        seed: opts.seed,
        runs: opts.runs,
        cells: out,
        protocol: Protocol {
            plant: plant.name.clone(),
            duration: plant.simulation.duration,
            sample_time: plant.simulation.sample_time,
            fault: plant.faults[0].name.clone(),
            noise_bound: plant.noise.bound(),
            rng: "SplitMix64, Rng::for_run(seed, cell, run); normals by Box-Muller".into(),
        },
        timing: Timing {
            threads,
            seconds,
            runs_per_second: total as f64 / seconds.max(1e-9),
            tuning_runs: tune_total,
        },
    })
}

/// The cells as CSV (same rows as the JSON): the error counts with both intervals, the decision
/// latency (`latency_*` in seconds, empty when no switch was detected), the false-alarm rate of the
/// fault-free runs with its interval, and the tuned value (empty when the bank has no `"tune"`
/// setting).
pub fn to_csv(r: &Results) -> String {
    let mut s = String::from(
        "bank,kind,fault,disturbance,runs,decisions,errors,undetermined,p_error,ci95_lo,ci95_hi,ci95_runs_lo,ci95_runs_hi,\
         switches,detected,latency_mean,latency_median,latency_p90,\
         fault_free_runs,fault_free_decisions,false_alarms,false_alarm_rate,false_alarm_lo,false_alarm_hi,tuned\n",
    );
    let opt = |x: f64| {
        if x.is_finite() {
            format!("{x:.6}")
        } else {
            String::new()
        }
    };
    for c in &r.cells {
        let l = &c.latency;
        let f = &c.fault_free;
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.6},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            c.bank,
            c.kind,
            c.fault,
            c.disturbance,
            c.runs,
            c.decisions,
            c.errors,
            c.undetermined,
            c.p_error,
            c.ci95[0],
            c.ci95[1],
            c.ci95_runs[0],
            c.ci95_runs[1],
            l.switches,
            l.detected,
            opt(l.mean),
            opt(l.median),
            opt(l.p90),
            f.runs,
            f.decisions,
            f.false_alarms,
            opt(f.rate),
            opt(f.ci95[0]),
            opt(f.ci95[1]),
            c.tuned.map(|t| format!("{t}")).unwrap_or_default()
        ));
    }
    s
}
