//! What a bank can tell, predicted before a campaign: whether each hypothesis can be told from each
//! other one at all, and how its signature compares with what hides it — an interval bank's envelope,
//! a Luenberger bank's residual noise — at each fault size and disturbance level.
//!
//! The prediction rests on linearity. For hypotheses i (true) and j (another), the residual
//! `r = y − H_j x̂` of j's observer (a Kalman-free point filter with j's gain: a Luenberger observer,
//! or the centre of an interval observer, whose dynamics are those of a Luenberger observer with gain
//! `L = T⁻¹ m`) is the sum of
//!
//! - the **signature** of i against j: the residual when the data come from hypothesis i without
//!   disturbance or noise (the file's input, x(0) and x̂(0) at the centre of the initial box), and
//! - the **nuisance**: the residual of the disturbances, the noise and the initial error alone,
//!
//! so a bank separates i from j where the signature stands out of the nuisance. An interval bank
//! rejects j when `y` leaves j's envelope, whose half-width is budgeted for the worst nuisance: the
//! share of samples at which the signature alone exceeds the steady-state half-width says how often j
//! is rejected even when the nuisance happens to be small (0: j is rejected only when the nuisance
//! comes near its bound — decisions mostly undetermined). A Luenberger bank compares windowed RMS
//! residuals: the ratio of the signature's windowed RMS to the nuisance's (from one simulated run of
//! the nominal plant at that level) says whether the wrong observer's residual stands above the right
//! one's.
//!
//! **Distinguishability** is structural: hypotheses i and j are told apart through the input if and
//! only if their transfer functions from u to y differ, i.e. if one of the first n_i + n_j Markov
//! parameters `H A^k B` differs (the difference system has order n_i + n_j; Kalman's realisation
//! theory), or if their additive offsets differ (a measurement offset always shows; an input offset
//! shows when the input reaches the output). Hypotheses that differ only in how the disturbances
//! enter are not distinguishable from the input, and this says so.
//!
//! Kalman banks are not assessed here (their filters follow histories of switches).

use dyndiag_observers::Discrete;
use dyndiag_plant::{BankKind, Plant};
use nalgebra::{DMatrix, DVector, RowDVector};

use crate::bank::{BankDesign, Observers, design};
use crate::rng::Rng;
use crate::scenario::{Hypothesis, RunSettings, Simulator, hypotheses};

/// The most samples of a run the outlook looks at (the first 20 000: 200 s at 100 Hz), so that its
/// cost stays a fraction of a second for the plants of the limits (`O(H² · samples · n²)` per bank
/// and cell).
pub const OUTLOOK_SAMPLES: usize = 20_000;

/// Relative tolerance of two Markov parameters being equal.
pub const MARKOV_TOL: f64 = 1e-9;

/// Whether two discrete single-input single-output models have different transfer functions: one of
/// the Markov parameters `H A^k B`, k = 0 … n₁ + n₂ − 1, differs by more than [`MARKOV_TOL`] relative
/// to the largest of them. O((n₁ + n₂) n²).
pub fn distinguishable(
    a: (&DMatrix<f64>, &DVector<f64>, &RowDVector<f64>),
    b: (&DMatrix<f64>, &DVector<f64>, &RowDVector<f64>),
) -> bool {
    let steps = a.0.nrows() + b.0.nrows();
    let markov = |(m, g, h): (&DMatrix<f64>, &DVector<f64>, &RowDVector<f64>)| {
        let mut v = g.clone();
        (0..steps)
            .map(|_| {
                let p = (h * &v)[0];
                v = m * &v;
                p
            })
            .collect::<Vec<f64>>()
    };
    let (ma, mb) = (markov(a), markov(b));
    let scale = ma
        .iter()
        .chain(&mb)
        .fold(0.0f64, |s, x| s.max(x.abs()))
        .max(f64::MIN_POSITIVE);
    ma.iter()
        .zip(&mb)
        .any(|(x, y)| (x - y).abs() > MARKOV_TOL * scale)
}

/// Whether the input reaches the output at all: some Markov parameter `H A^k B` is not zero.
fn reaches_output(m: (&DMatrix<f64>, &DVector<f64>, &RowDVector<f64>)) -> bool {
    let zero = DVector::zeros(m.1.nrows());
    distinguishable(m, (m.0, &zero, m.2))
}

/// The residuals `r_k = y_k − h x̂_k` of the point filter `x̂' = A x̂ + B u + L r` from `x̂₀`. O(samples n²).
fn residuals(
    (a, b, h, l): (&DMatrix<f64>, &DVector<f64>, &RowDVector<f64>, &DVector<f64>),
    x0: &DVector<f64>,
    u: &[f64],
    y: &[f64],
) -> Vec<f64> {
    let mut x = x0.clone();
    u.iter()
        .zip(y)
        .map(|(&u, &y)| {
            let r = y - (h * &x)[0];
            x = a * &x + b * u + l * r;
            r
        })
        .collect()
}

/// The noise-free, disturbance-free output of `(A, B, h)` from `x₀` under `u`. O(samples n²).
fn response(
    (a, b, h): (&DMatrix<f64>, &DVector<f64>, &RowDVector<f64>),
    x0: &DVector<f64>,
    u: &[f64],
) -> Vec<f64> {
    let mut x = x0.clone();
    u.iter()
        .map(|&u| {
            let y = (h * &x)[0];
            x = a * &x + b * u;
            y
        })
        .collect()
}

/// Windowed RMS of `r` over `w` samples at the decision instants `guard, guard + every, …`.
fn windowed_rms(r: &[f64], w: usize, guard: usize, every: usize) -> Vec<f64> {
    let mut out = Vec::new();
    let mut k = guard;
    while k < r.len() {
        let from = (k + 1).saturating_sub(w);
        let s: f64 = r[from..=k].iter().map(|x| x * x).sum();
        out.push((s / (k + 1 - from) as f64).sqrt());
        k += every;
    }
    out
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// How hypothesis `truth` stands against hypothesis `other` in one bank at one cell.
#[derive(Clone, Debug, PartialEq)]
pub struct PairOutlook {
    /// The true hypothesis (index into the hypotheses).
    pub truth: usize,
    /// The hypothesis to be told from it.
    pub other: usize,
    /// Whether their transfer functions from u to y differ ([`distinguishable`]).
    pub distinguishable: bool,
    /// The largest |signature| after the bank's guard (units of y).
    pub peak: f64,
    /// Interval kinds: `other`'s steady-state output half-width (noise bound included).
    pub half_width: Option<f64>,
    /// Interval kinds: the share of samples after the guard at which |signature| exceeds it.
    pub separation: Option<f64>,
    /// Luenberger: the median over decision instants of the signature's windowed RMS over the
    /// nuisance's.
    pub snr: Option<f64>,
}

impl PairOutlook {
    /// One word: `"separable"`, `"marginal"`, `"hidden"` (the signature is under the nuisance: expect
    /// wrong or undetermined decisions) or `"indistinguishable"` (not through the input at all).
    /// Thresholds: separation ≥ 0.5 / ≥ 0.05, or SNR ≥ 3 / ≥ 1.
    pub fn verdict(&self) -> &'static str {
        if !self.distinguishable {
            return "indistinguishable";
        }
        let (good, some) = match (self.separation, self.snr) {
            (Some(s), _) => (s >= 0.5, s >= 0.05),
            (None, Some(q)) => (q >= 3.0, q >= 1.0),
            (None, None) => return "not assessed",
        };
        if good {
            "separable"
        } else if some {
            "marginal"
        } else {
            "hidden"
        }
    }
}

/// One bank at one fault size and disturbance level.
#[derive(Clone, Debug, PartialEq)]
pub struct CellOutlook {
    /// Fault size (relative).
    pub fault_size: f64,
    /// Disturbance level (scale).
    pub disturbance: f64,
    /// Every ordered pair of hypotheses (empty for Kalman banks and when the bank cannot be
    /// designed at this cell).
    pub pairs: Vec<PairOutlook>,
    /// Why the bank cannot be designed at this cell (e.g. a pole that is an eigenvalue of the
    /// faulty model at this size), if it cannot.
    pub error: Option<String>,
}

/// The outlook of one bank over the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct BankOutlook {
    /// The bank's name.
    pub bank: String,
    /// Its kind (`luenberger`, `interval`, …).
    pub kind: &'static str,
    /// One per cell, fault sizes outer, levels inner.
    pub cells: Vec<CellOutlook>,
}

/// The point filter of hypothesis `j` in a bank: its model and gain (`None` for Kalman banks).
fn filter_of(d: &BankDesign, j: usize) -> Option<(&Discrete, DVector<f64>)> {
    let gain = match &d.observers {
        Observers::Luenberger(o) => o[j].gain().column(0).into_owned(),
        Observers::Interval(o) => o[j].gain().column(0).into_owned(),
        Observers::Tang(o) => o[j].gain().clone(),
        Observers::Kalman(_) => return None,
    };
    Some((&d.models[j], gain))
}

/// The outlook of every bank of `plant` over `faults` × `levels` (the grid of a campaign).
///
/// Per cell: the hypotheses at that fault size, each bank designed at that level (as the campaign
/// does; a bank that cannot be designed there is reported in [`CellOutlook::error`]), the signatures from the file's input over one run, and for Luenberger banks the nuisance
/// from one simulated fault-free run at that level (seed 0 of a stream of its own). Deterministic.
///
/// Complexity: per cell and bank, O(H² · samples · n²) for H hypotheses and at most
/// [`OUTLOOK_SAMPLES`] samples, plus one simulated run per cell; about 2 ms per assessed bank and
/// cell on the gravimeter (6001 samples).
pub fn outlook(plant: &Plant, faults: &[f64], levels: &[f64]) -> Result<Vec<BankOutlook>, OutlookError> {
    plant.require_siso().map_err(OutlookError::Unsupported)?;
    // At most OUTLOOK_SAMPLES samples of the run: a prediction, not a campaign.
    let mut short;
    let plant = if plant.simulation.samples() > OUTLOOK_SAMPLES {
        short = plant.clone();
        let h = plant.simulation.sample_time;
        short.simulation = plant
            .simulation
            .with_duration((OUTLOOK_SAMPLES - 1) as f64 * h)
            .unwrap_or_else(|_| plant.simulation.clone());
        &short
    } else {
        plant
    };
    let samples = plant.simulation.samples();
    let h = plant.simulation.sample_time;
    let u: Vec<f64> = (0..samples)
        .map(|k| plant.inputs[0].value(k as f64 * h))
        .collect();
    let centre = plant.initial.centre();
    let mut out: Vec<BankOutlook> = plant
        .banks
        .iter()
        .map(|b| BankOutlook {
            bank: b.name.clone(),
            kind: b.kind().as_str(),
            cells: Vec::new(),
        })
        .collect();
    for &size in faults {
        let hyps = hypotheses(plant, Some(size)).map_err(|e| OutlookError::Size(size, e.to_string()))?;
        for &level in levels {
            let nuisance_run = nuisance(plant, &hyps, level);
            for (bank, o) in plant.banks.iter().zip(&mut out) {
                if bank.kind() == BankKind::Kalman {
                    // not assessed: no design needed (a Kalman design is O(N³) in the augmented state)
                    o.cells.push(CellOutlook {
                        fault_size: size,
                        disturbance: level,
                        pairs: Vec::new(),
                        error: None,
                    });
                    continue;
                }
                let (pairs, error) = match design(plant, bank, &hyps, level) {
                    Ok(d) => (pairs(&d, &hyps, (&u, &centre), &nuisance_run, samples), None),
                    Err(e) => (Vec::new(), Some(e.to_string())),
                };
                o.cells.push(CellOutlook {
                    fault_size: size,
                    disturbance: level,
                    pairs,
                    error,
                });
            }
        }
    }
    Ok(out)
}

/// The nuisance in the data: one fault-free simulated run at `level` minus the nominal model's
/// noise-free, disturbance-free response from the centre (its disturbances, noise and initial error).
fn nuisance(plant: &Plant, hyps: &[Hypothesis], level: f64) -> Vec<f64> {
    let sim = Simulator::new(plant, hyps.to_vec());
    let settings = RunSettings {
        fault: None,
        disturbance_scale: level,
        keep_states: false,
    };
    // A stream of its own: never one of a campaign's runs (those use Rng::for_run(seed, …)).
    let traj = sim.run(plant, &settings, &mut Rng::new(0x6f75_746c_6f6f_6b00));
    // the observers take y − D u
    let d = hyps.first().map_or(0.0, |h| h.lti.d00());
    traj.y.iter().zip(&traj.u).map(|(y, u)| y - d * u).collect()
}

fn pairs(
    d: &BankDesign,
    hyps: &[Hypothesis],
    (u, centre): (&[f64], &DVector<f64>),
    nuisance_y: &[f64],
    samples: usize,
) -> Vec<PairOutlook> {
    let step = d.models.first().map_or(1.0, |m| m.step);
    let guard = ((d.bank.decision.guard() / step).round() as usize).min(samples);
    let every = ((d.bank.decision.decide_every() / step).round() as usize).max(1);
    let mut out = Vec::new();
    if filter_of(d, 0).is_none() {
        return out;
    }
    // B's column and the output row of every hypothesis (one input, one output)
    let b: Vec<DVector<f64>> = d.models.iter().map(|m| m.b.column(0).into_owned()).collect();
    let rows: Vec<RowDVector<f64>> = hyps.iter().map(|h| h.lti.h_row()).collect();
    let model = |i: usize| (&d.models[i].a, &b[i], &rows[i]);
    // What the observers see of each hypothesis without disturbance or noise: its response to the
    // input its plant receives (u + c_i), plus its measurement offset (b_i + D c_i, as
    // `BankDesign::offsets`).
    let off = |i: usize| d.offsets.get(i).copied().unwrap_or_default();
    let shifted = |by: f64| -> Vec<f64> { u.iter().map(|v| v + by).collect() };
    let outputs: Vec<Vec<f64>> = (0..hyps.len())
        .map(|i| {
            let o = off(i);
            response(model(i), centre, &shifted(o.input))
                .into_iter()
                .map(|y| y + o.output)
                .collect()
        })
        .collect();
    for j in 0..hyps.len() {
        let Some((m, l)) = filter_of(d, j) else {
            continue;
        };
        let f = (&m.a, &b[j], &rows[j], &l);
        let half_width = match &d.observers {
            Observers::Interval(o) => Some(0.5 * o[j].steady_state().y),
            Observers::Tang(o) => Some(o[j].steady_state().y),
            _ => None,
        };
        let nuisance_rms = match &d.observers {
            Observers::Luenberger(o) => {
                let w = match &d.bank.decision {
                    dyndiag_plant::Decision::Luenberger(dec) => ((dec.window / step).round() as usize).max(1),
                    _ => 1,
                };
                // the nuisance in the data (the run minus the nominal clean response) through j's filter
                let clean = &outputs[0];
                let y: Vec<f64> = nuisance_y.iter().zip(clean).map(|(a, b)| a - b).collect();
                let zero = vec![0.0; y.len()];
                let r = residuals(f, &DVector::zeros(o[j].gain().nrows()), &zero, &y);
                Some((w, windowed_rms(&r, w, guard, every)))
            }
            _ => None,
        };
        for (i, y_i) in outputs.iter().enumerate() {
            if i == j {
                continue;
            }
            let (oi, oj) = (off(i), off(j));
            // a different measurement offset always shows; a different input offset shows unless
            // the input does not reach the output at all
            let dist = distinguishable(model(i), model(j))
                || oi.output != oj.output
                || (oi.input != oj.input && reaches_output(model(i)));
            let seen_y: Vec<f64> = y_i.iter().map(|y| y - oj.output).collect();
            let sig = residuals(f, centre, &shifted(oj.input), &seen_y);
            let after = &sig[guard.min(sig.len())..];
            let peak = after.iter().fold(0.0f64, |p, x| p.max(x.abs()));
            let separation = half_width
                .map(|hw| after.iter().filter(|x| x.abs() > hw).count() as f64 / after.len().max(1) as f64);
            let snr = nuisance_rms.as_ref().map(|(w, noise)| {
                let s = windowed_rms(&sig, *w, guard, every);
                median(
                    s.iter()
                        .zip(noise)
                        .map(|(s, n)| s / n.max(f64::MIN_POSITIVE))
                        .collect(),
                )
            });
            out.push(PairOutlook {
                truth: i,
                other: j,
                distinguishable: dist,
                peak,
                half_width,
                separation,
                snr,
            });
        }
    }
    out
}

/// Why an outlook could not be computed.
#[derive(Debug)]
pub enum OutlookError {
    /// A fault size the plant's deviations refuse.
    Size(f64, String),
    /// A plant the outlook cannot assess yet (several inputs or outputs, [`Plant::require_siso`]).
    Unsupported(String),
}

impl std::fmt::Display for OutlookError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            OutlookError::Size(s, e) => write!(f, "fault size {s}: {e}"),
            OutlookError::Unsupported(e) => f.write_str(e),
        }
    }
}

impl std::error::Error for OutlookError {}
