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
//! **Several inputs and outputs.** The Markov parameters are then q × p matrices, and two
//! hypotheses differ when one entry of one of them does; an additive offset counts on its channel
//! (a measurement offset on its output, an input offset where `H A^k B` carries its input to some
//! output). The signature is the residual of every output. A Luenberger bank compares the windowed
//! RMS of `Σ_c (r_c / V_c)² / q` (each output in units of its noise bound, as the bank decides), and
//! so does its outlook, the nuisance the same way; an interval bank rejects a hypothesis when any
//! output leaves its envelope, and its outlook counts the samples at which the signature of some
//! output exceeds that output's steady-state half-width ([`SteadyState::outputs`]). With one input and
//! one output every number is the one of the single-channel computation.
//!
//! Kalman banks are not assessed here (their filters follow histories of switches).
//!
//! [`SteadyState::outputs`]: dyndiag_observers::SteadyState::outputs

use dyndiag_plant::Plant;
use nalgebra::{DMatrix, DVector, RowDVector};

use crate::bank::{BankDesign, design};
use crate::kinds::kind_of;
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
    let channels = |(m, g, h): (&DMatrix<f64>, &DVector<f64>, &RowDVector<f64>)| Channels {
        a: m.clone(),
        b: vec![g.clone()],
        h: vec![h.clone()],
    };
    channels_distinguishable(&channels(a), &channels(b))
}

/// Whether two discrete models of several inputs and outputs (`A` n × n, `B` n × p, `H` q × n, the
/// same p and q) have different transfer matrices: one entry of one of the Markov parameters
/// `H A^k B`, k = 0 … n₁ + n₂ − 1, differs by more than [`MARKOV_TOL`] relative to the largest
/// entry of them all. For one input and one output this is [`distinguishable`].
/// O((n₁ + n₂) n² p + (n₁ + n₂) n p q).
///
/// # Panics
/// When `B` or `H` of the two models have different numbers of columns or rows.
pub fn distinguishable_channels(
    a: (&DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>),
    b: (&DMatrix<f64>, &DMatrix<f64>, &DMatrix<f64>),
) -> bool {
    assert!(
        a.1.ncols() == b.1.ncols() && a.2.nrows() == b.2.nrows(),
        "two models of different inputs or outputs"
    );
    channels_distinguishable(&Channels::new(a.0, a.1, a.2), &Channels::new(b.0, b.1, b.2))
}

/// A discrete model `(A, B, H)` kept as the columns of `B` (one per input) and the rows of `H` (one
/// per output): every product below is then the single-channel one, term for term.
#[derive(Clone, Debug)]
struct Channels {
    a: DMatrix<f64>,
    b: Vec<DVector<f64>>,
    h: Vec<RowDVector<f64>>,
}

impl Channels {
    fn new(a: &DMatrix<f64>, b: &DMatrix<f64>, h: &DMatrix<f64>) -> Self {
        Channels {
            a: a.clone(),
            b: b.column_iter().map(|c| c.into_owned()).collect(),
            h: h.row_iter().map(|r| r.into_owned()).collect(),
        }
    }

    /// The same `(A, H)` driven through the single column `b`.
    fn through(&self, b: DVector<f64>) -> Self {
        Channels {
            a: self.a.clone(),
            b: vec![b],
            h: self.h.clone(),
        }
    }

    /// `A x + Σ_j b_j u_j` (one input: `A x + b u`).
    fn advance(&self, x: &DVector<f64>, u: &[f64]) -> DVector<f64> {
        let mut next = &self.a * x + &self.b[0] * u[0];
        for (b, &uj) in self.b.iter().zip(u).skip(1) {
            next += b * uj;
        }
        next
    }
}

/// The Markov parameters of both models, entry by entry (input after input, step after step,
/// output after output), and whether one pair differs by more than [`MARKOV_TOL`] of the largest.
fn channels_distinguishable(a: &Channels, b: &Channels) -> bool {
    let steps = a.a.nrows() + b.a.nrows();
    let markov = |m: &Channels| {
        let mut out = Vec::with_capacity(steps * m.b.len() * m.h.len());
        for g in &m.b {
            let mut v = g.clone();
            for _ in 0..steps {
                out.extend(m.h.iter().map(|h| (h * &v)[0]));
                v = &m.a * &v;
            }
        }
        out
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

/// Whether the input combination `delta` (one value per input) reaches an output at all: some
/// Markov parameter `H A^k B δ` is not zero. A change of one input is tested through its column of
/// `B` alone.
fn reaches_output(m: &Channels, delta: &[f64]) -> bool {
    let changed: Vec<usize> = (0..delta.len()).filter(|&j| delta[j] != 0.0).collect();
    let through = match changed.as_slice() {
        [] => return false,
        &[j] => m.through(m.b[j].clone()),
        _ => m.through(
            m.b.iter()
                .zip(delta)
                .fold(DVector::zeros(m.a.nrows()), |acc, (b, &d)| acc + b * d),
        ),
    };
    let zero = through.through(DVector::zeros(m.a.nrows()));
    channels_distinguishable(&through, &zero)
}

/// The residuals `r_k = y_k − H x̂_k` of the point filter `x̂' = A x̂ + B u + L r` from `x̂₀`, `L`
/// given by its columns (one per output): q values a sample, sample after sample, for `u` of p and
/// `y` of q values a sample. O(samples n (n + p + q)).
fn residuals(m: &Channels, l: &[DVector<f64>], x0: &DVector<f64>, u: &[f64], y: &[f64]) -> Vec<f64> {
    let (p, q) = (m.b.len(), m.h.len());
    let mut x = x0.clone();
    let mut out = Vec::with_capacity(y.len());
    for (u, y) in u.chunks(p).zip(y.chunks(q)) {
        let at = out.len();
        out.extend(m.h.iter().zip(y).map(|(h, &yc)| yc - (h * &x)[0]));
        let mut next = m.advance(&x, u);
        for (lc, &rc) in l.iter().zip(&out[at..]) {
            next += lc * rc;
        }
        x = next;
    }
    out
}

/// The noise-free, disturbance-free outputs of `(A, B, H)` from `x₀` under `u` (p values a
/// sample): q values a sample. O(samples n (n + p + q)).
fn response(m: &Channels, x0: &DVector<f64>, u: &[f64]) -> Vec<f64> {
    let (p, q) = (m.b.len(), m.h.len());
    let mut x = x0.clone();
    let mut out = Vec::with_capacity(u.len() / p.max(1) * q);
    for u in u.chunks(p) {
        out.extend(m.h.iter().map(|h| (h * &x)[0]));
        x = m.advance(&x, u);
    }
    out
}

/// The per-sample square a Luenberger bank averages over its window, from the q residuals of a
/// sample: `r²` for one output, `Σ_c (r_c / V_c)² / q` for several (a zero bound counts as 1;
/// `normalised_square` of [`crate::bank`]).
fn squares(r: &[f64], v: &[f64]) -> Vec<f64> {
    let q = v.len().max(1);
    if q == 1 {
        return r.iter().map(|x| x * x).collect();
    }
    r.chunks(q)
        .map(|rs| {
            let sum: f64 = rs
                .iter()
                .zip(v)
                .map(|(&rc, &vc)| {
                    let x = if vc > 0.0 { rc / vc } else { rc };
                    x * x
                })
                .sum();
            sum / rs.len().max(1) as f64
        })
        .collect()
}

/// Windowed RMS of the per-sample squares `s` over `w` samples at the decision instants
/// `guard, guard + every, …`.
fn windowed_rms(s: &[f64], w: usize, guard: usize, every: usize) -> Vec<f64> {
    let mut out = Vec::new();
    let mut k = guard;
    while k < s.len() {
        let from = (k + 1).saturating_sub(w);
        let sum: f64 = s[from..=k].iter().sum();
        out.push((sum / (k + 1 - from) as f64).sqrt());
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
    /// Whether their transfer functions from u to y differ, or their additive offsets show
    /// ([`distinguishable`], [`distinguishable_channels`]).
    pub distinguishable: bool,
    /// The largest |signature| after the bank's guard (units of y; with several outputs, the
    /// largest over them, each in its own units).
    pub peak: f64,
    /// Interval kinds: `other`'s steady-state output half-width (noise bound included; with several
    /// outputs, the widest output's).
    pub half_width: Option<f64>,
    /// Interval kinds: the share of samples after the guard at which |signature| exceeds it (with
    /// several outputs: at which some output's exceeds that output's half-width).
    pub separation: Option<f64>,
    /// Luenberger: the median over decision instants of the signature's windowed RMS over the
    /// nuisance's (with several outputs, of `Σ_c (r_c / V_c)² / q`, as the bank decides).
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

/// The gain of hypothesis `j`'s point filter in a bank, by its columns (one per output; `None` for
/// kinds without a constant gain: Kalman banks).
fn gain_of(d: &BankDesign, j: usize) -> Option<Vec<DVector<f64>>> {
    d.observers.point_gain(j)
}

/// The outlook of every bank of `plant` over `faults` × `levels` (the grid of a campaign), for any
/// number of inputs and outputs.
///
/// Per cell: the hypotheses at that fault size, each bank designed at that level (as the campaign
/// does; a bank that cannot be designed there is reported in [`CellOutlook::error`]), the signatures
/// from the file's inputs over one run, and for Luenberger banks the nuisance from one simulated
/// fault-free run at that level (seed 0 of a stream of its own). Deterministic. A frozen sensor's
/// hypothesis is in no pair: it has no model response to compare, its signature being the plant's
/// motion itself (any change of the held output's reading rejects it).
///
/// # Errors
/// [`OutlookError::Unsupported`] for a plant whose input signals or noise settings do not match its
/// inputs and outputs ([`Plant::require_channels`]), [`OutlookError::Size`] for a fault size the
/// hypotheses refuse.
///
/// Complexity: per cell and bank, O(H² · samples · n (n + p + q)) for H hypotheses and at most
/// [`OUTLOOK_SAMPLES`] samples, plus one simulated run per cell; about 2 ms per assessed bank and
/// cell on the gravimeter (6001 samples).
pub fn outlook(plant: &Plant, faults: &[f64], levels: &[f64]) -> Result<Vec<BankOutlook>, OutlookError> {
    plant.require_channels().map_err(OutlookError::Unsupported)?;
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
    // every input at every sample, sample after sample
    let u: Vec<f64> = (0..samples)
        .flat_map(|k| plant.inputs.iter().map(move |s| s.value(k as f64 * h)))
        .collect();
    let bounds: Vec<f64> = plant.noise.iter().map(|n| n.bound()).collect();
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
                if !kind_of(bank).is_some_and(|k| k.in_outlook()) {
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
                    Ok(d) => (
                        pairs(&d, &hyps, (&u, &centre), (&nuisance_run, &bounds), samples),
                        None,
                    ),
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
/// noise-free, disturbance-free response from the centre (its disturbances, noise and initial error):
/// here the run's `y − D u`, q values a sample.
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
    let (p, q) = (traj.inputs, traj.outputs);
    let Some(d) = hyps.first().map(|h| &h.lti.d) else {
        return traj.y;
    };
    traj.y
        .chunks(q)
        .zip(traj.u.chunks(p))
        .flat_map(|(y, u)| {
            (0..q).map(move |c| {
                let mut v = y[c];
                for (j, &uj) in u.iter().enumerate() {
                    v -= d[(c, j)] * uj;
                }
                v
            })
        })
        .collect()
}

/// `values` (`width` a sample) with `by` added on `channel` of every sample.
fn shifted(values: &[f64], width: usize, channel: usize, by: f64) -> Vec<f64> {
    let mut out = values.to_vec();
    for v in out.iter_mut().skip(channel).step_by(width.max(1)) {
        *v += by;
    }
    out
}

/// One value per channel: `by` on `channel`, 0 elsewhere.
fn on_channel(width: usize, channel: usize, by: f64) -> Vec<f64> {
    let mut v = vec![0.0; width];
    if let Some(x) = v.get_mut(channel) {
        *x += by;
    }
    v
}

fn pairs(
    d: &BankDesign,
    hyps: &[Hypothesis],
    (u, centre): (&[f64], &DVector<f64>),
    (nuisance_y, bounds): (&[f64], &[f64]),
    samples: usize,
) -> Vec<PairOutlook> {
    let step = d.models.first().map_or(1.0, |m| m.step);
    let guard = ((d.bank.decision.guard() / step).round() as usize).min(samples);
    let every = ((d.bank.decision.decide_every() / step).round() as usize).max(1);
    let mut out = Vec::new();
    if gain_of(d, 0).is_none() {
        return out;
    }
    // A, the columns of B and the rows of H of every hypothesis
    let models: Vec<Channels> = d
        .models
        .iter()
        .zip(hyps)
        .map(|(m, h)| Channels::new(&m.a, &m.b, &h.lti.h))
        .collect();
    let (p, q) = (d.feedthrough.ncols().max(1), d.feedthrough.nrows().max(1));
    // What the observers see of each hypothesis without disturbance or noise: its response to the
    // input its plant receives (u + c_i on its input), plus its measurement offset (b_i + D c_i on
    // its output, as `BankDesign::offsets`).
    let off = |i: usize| d.offsets.get(i).copied().unwrap_or_default();
    let outputs: Vec<Vec<f64>> = (0..hyps.len())
        .map(|i| {
            let o = off(i);
            let y = response(&models[i], centre, &shifted(u, p, o.input_channel, o.input));
            shifted(&y, q, o.output_channel, o.output)
        })
        .collect();
    for j in 0..hyps.len() {
        let Some(l) = gain_of(d, j) else {
            continue;
        };
        let f = &models[j];
        // the half-width of every output's envelope, and the one reported
        let (half_widths, half_width) = match d.observers.steady_half_widths(j) {
            Some((each, widest)) => (Some(each), Some(widest)),
            None => (None, None),
        };
        let nuisance_rms = d.observers.residual_window(step).map(|w| {
            // the nuisance in the data (the run minus the nominal clean response) through j's filter
            let clean = &outputs[0];
            let y: Vec<f64> = nuisance_y.iter().zip(clean).map(|(a, b)| a - b).collect();
            let zero = vec![0.0; y.len() / q * p];
            let r = residuals(f, &l, &DVector::zeros(f.a.nrows()), &zero, &y);
            (w, windowed_rms(&squares(&r, bounds), w, guard, every))
        });
        for (i, y_i) in outputs.iter().enumerate() {
            // a frozen sensor's hypothesis has no model response to compare (its signature is
            // the plant's motion itself): not in the outlook, as truth or as observer
            if i == j || hyps[i].frozen.is_some() {
                continue;
            }
            let (oi, oj) = (off(i), off(j));
            // a different measurement offset always shows; a different input offset shows unless
            // the input does not reach the outputs at all
            let input_change: Vec<f64> = on_channel(p, oi.input_channel, oi.input)
                .iter()
                .zip(on_channel(p, oj.input_channel, oj.input))
                .map(|(a, b)| a - b)
                .collect();
            let dist = channels_distinguishable(&models[i], f)
                || on_channel(q, oi.output_channel, oi.output) != on_channel(q, oj.output_channel, oj.output)
                || reaches_output(&models[i], &input_change);
            let seen_y = shifted(y_i, q, oj.output_channel, -oj.output);
            let sig = residuals(f, &l, centre, &shifted(u, p, oj.input_channel, oj.input), &seen_y);
            let after = &sig[(guard * q).min(sig.len())..];
            let peak = after.iter().fold(0.0f64, |p, x| p.max(x.abs()));
            let separation = half_widths.as_ref().map(|hw| {
                let outside = after
                    .chunks(q)
                    .filter(|r| r.iter().zip(hw).any(|(x, w)| x.abs() > *w))
                    .count();
                outside as f64 / (after.len() / q).max(1) as f64
            });
            let snr = nuisance_rms.as_ref().map(|(w, noise)| {
                let s = windowed_rms(&squares(&sig, bounds), *w, guard, every);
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
    /// A plant whose input signals or noise settings do not match its inputs and outputs
    /// ([`Plant::require_channels`]; a plant changed after reading).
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
