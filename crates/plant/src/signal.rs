//! The signals of a plant: the input u(t), the disturbance channels w(t), the measurement-noise settings,
//! the box of initial states, and the simulation's time grid.
//!
//! Everything random is drawn from a caller's closure `FnMut() -> f64` returning numbers uniform on
//! [0, 1), in an order documented on each function, so that a simulation seeded the same way is the same
//! run, whatever the random-number generator behind the closure.

use std::f64::consts::TAU;

use nalgebra::DVector;

use crate::limits::MAX_SAMPLES;
use crate::recorded::{MSequence, Recording};

/// The known input signals, as written in `[input] kind = ...`.
pub const INPUT_KINDS: &[&str] = &["constant", "sine", "square", "step", "ramp", "prbs", "csv", "sum"];

/// The input u(t) (the control voltage of the gravimeter example).
///
/// The simulator and the observers take u at each sample instant t_k = k·h and hold it over the sample
/// (zero-order hold), whatever the kind.
#[derive(Clone, Debug, PartialEq)]
pub enum InputSignal {
    /// u(t) = value.
    Constant {
        /// The constant value.
        value: f64,
    },
    /// u(t) = offset + amplitude · sin(2π · frequency · t + phase).
    Sine {
        /// Amplitude (≥ 0).
        amplitude: f64,
        /// Frequency in Hz (> 0, below the Nyquist frequency of the simulation).
        frequency: f64,
        /// Phase in radians.
        phase: f64,
        /// Constant added to the wave.
        offset: f64,
    },
    /// u(t) = offset ± amplitude: +amplitude while sin(2π · frequency · t + phase) ≥ 0 (the first half of
    /// each period when phase = 0), −amplitude otherwise.
    Square {
        /// Amplitude (≥ 0).
        amplitude: f64,
        /// Frequency in Hz (> 0, below the Nyquist frequency of the simulation).
        frequency: f64,
        /// Phase in radians.
        phase: f64,
        /// Constant added to the wave.
        offset: f64,
    },
    /// u(t) = offset for t < start, offset + amplitude for t ≥ start.
    Step {
        /// Height of the step (may be negative).
        amplitude: f64,
        /// The instant of the step, in seconds (≥ 0).
        start: f64,
        /// The value before the step.
        offset: f64,
    },
    /// u(t) = offset for t < start, offset + slope · (t − start) for t ≥ start.
    Ramp {
        /// Rate of change per second (may be negative).
        slope: f64,
        /// The instant the ramp starts, in seconds (≥ 0).
        start: f64,
        /// The value before the ramp.
        offset: f64,
    },
    /// A pseudo-random binary sequence: u(t) = offset for t < start, then offset ± amplitude, one bit of
    /// a maximal-length sequence (period 2^order − 1 bits) every `bit_time` seconds: bit i holds for
    /// start + i·bit_time ≤ t < start + (i + 1)·bit_time, +amplitude for a one, −amplitude for a zero.
    /// The same sequence in every run.
    Prbs {
        /// Amplitude (≥ 0).
        amplitude: f64,
        /// Duration of one bit, seconds (≥ the sample time).
        bit_time: f64,
        /// The instant the sequence starts, seconds (≥ 0).
        start: f64,
        /// Constant added to the sequence.
        offset: f64,
        /// The bits (the register's order and seed are in it).
        sequence: MSequence,
        /// The seed as written (the start state of the register is 1 + seed mod (2^order − 1)).
        seed: u64,
    },
    /// A signal recorded in a CSV file ([`Recording::value`]).
    Recorded(Recording),
    /// The sum of several signals (none of them a sum).
    Sum(Vec<InputSignal>),
}

impl InputSignal {
    /// The input at time `t` (seconds). Never panics; O(1).
    pub fn value(&self, t: f64) -> f64 {
        match *self {
            InputSignal::Constant { value } => value,
            InputSignal::Sine {
                amplitude,
                frequency,
                phase,
                offset,
            } => offset + amplitude * (TAU * frequency * t + phase).sin(),
            InputSignal::Square {
                amplitude,
                frequency,
                phase,
                offset,
            } => {
                let theta = (TAU * frequency * t + phase).rem_euclid(TAU);
                if theta < std::f64::consts::PI {
                    offset + amplitude
                } else {
                    offset - amplitude
                }
            }
            InputSignal::Step {
                amplitude,
                start,
                offset,
            } => {
                if t >= start {
                    offset + amplitude
                } else {
                    offset
                }
            }
            InputSignal::Ramp { slope, start, offset } => {
                if t >= start {
                    offset + slope * (t - start)
                } else {
                    offset
                }
            }
            InputSignal::Prbs {
                amplitude,
                bit_time,
                start,
                offset,
                ref sequence,
                ..
            } => {
                if t < start {
                    return offset;
                }
                // the same rounding as the sample count: an instant within 1e-12 below a bit's
                // boundary (k·h for bit times that are multiples of h) belongs to the next bit
                let i = ((t - start) / bit_time * (1.0 + 1e-12)).floor();
                let one = sequence.bit(if i < u64::MAX as f64 { i as u64 } else { 0 });
                if one {
                    offset + amplitude
                } else {
                    offset - amplitude
                }
            }
            InputSignal::Recorded(ref r) => r.value(t),
            InputSignal::Sum(ref terms) => terms.iter().map(|s| s.value(t)).sum(),
        }
    }

    /// Whether every recording in the input (itself, or a term of a sum) covers a run on the grid
    /// `sim` ([`Recording::covers`]); the error names the recording's file.
    pub fn covers(&self, sim: &Simulation) -> Result<(), String> {
        match self {
            InputSignal::Recorded(r) => r.covers(sim).map_err(|e| format!("{}: {e}", r.file)),
            InputSignal::Sum(terms) => terms.iter().try_for_each(|t| t.covers(sim)),
            _ => Ok(()),
        }
    }

    /// The kind as written in the file (`"sine"`, ...).
    pub fn kind(&self) -> &'static str {
        match self {
            InputSignal::Constant { .. } => "constant",
            InputSignal::Sine { .. } => "sine",
            InputSignal::Square { .. } => "square",
            InputSignal::Step { .. } => "step",
            InputSignal::Ramp { .. } => "ramp",
            InputSignal::Prbs { .. } => "prbs",
            InputSignal::Recorded(_) => "csv",
            InputSignal::Sum(_) => "sum",
        }
    }
}

/// What is known of a harmonic's phase φ.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Phase {
    /// Unknown: every run draws it uniformly in [0, 2π) (`phase` absent from the file).
    Random,
    /// Known: `phase = 0.3` (radians).
    Fixed(f64),
    /// Known to lie in `[lo, hi]` (`phase = [0.2, 0.6]`, radians, `lo ≤ hi ≤ lo + 2π`): every run
    /// draws it uniformly there.
    Within(f64, f64),
}

impl Phase {
    /// The phase interval an observer may assume: `None` when unknown.
    pub fn interval(&self) -> Option<(f64, f64)> {
        match *self {
            Phase::Random => None,
            Phase::Fixed(p) => Some((p, p)),
            Phase::Within(lo, hi) => Some((lo, hi)),
        }
    }
}

/// One harmonic a · sin(2π f t + φ) of a disturbance channel.
#[derive(Clone, Debug, PartialEq)]
pub struct Harmonic {
    /// The largest amplitude a (≥ 0), in the units of the state derivative the channel enters:
    /// `amplitude = 0.006`, or the upper end of `amplitude = [0.0054, 0.0066]`.
    pub amplitude: f64,
    /// The smallest amplitude (`amplitude_min ≤ amplitude`; equal to it when the file gives one
    /// number). With an interval, every run draws the amplitude uniformly in it.
    pub amplitude_min: f64,
    /// Frequency f in Hz (> 0). The file may give it as `period` (s) instead: f = 1/period.
    pub frequency: f64,
    /// What is known of the phase.
    pub phase: Phase,
}

impl Harmonic {
    /// The period 1/f in seconds.
    pub fn period(&self) -> f64 {
        1.0 / self.frequency
    }
}

/// A disturbance channel w_j(t): a sum of harmonics, entering the state equation through column j of E.
///
/// |w_j(t)| never exceeds [`Disturbance::bound`], the sum of the amplitudes, whatever the phases: the
/// interval observers take w_j ∈ [−bound, +bound] (times the campaign's disturbance scale).
#[derive(Clone, Debug, PartialEq)]
pub struct Disturbance {
    /// The channel's name (unique among the channels).
    pub name: String,
    /// Free text (empty when not given).
    pub description: String,
    /// The harmonics (possibly none: a zero channel).
    pub harmonics: Vec<Harmonic>,
}

impl Disturbance {
    /// The bound on |w_j(t)|: the sum of the amplitudes.
    pub fn bound(&self) -> f64 {
        self.harmonics.iter().map(|h| h.amplitude).sum()
    }

    /// One run's realisation, every amplitude multiplied by `scale` (the campaign's disturbance level:
    /// 0.1, 0.5, 1.0). Draws, harmonic by harmonic in file order: the amplitude as
    /// `min + (max − min) · rng()` when the file gives an interval (nothing when it gives one number),
    /// then the phase as 2π · `rng()` when it is unknown or `lo + (hi − lo) · rng()` when it is given
    /// as an interval (nothing when it is fixed). |value(t)| ≤ bound · |scale|.
    pub fn realise(&self, scale: f64, rng: &mut impl FnMut() -> f64) -> DisturbanceRealisation {
        let terms = self
            .harmonics
            .iter()
            .map(|h| {
                let amplitude = if h.amplitude_min < h.amplitude {
                    h.amplitude_min + (h.amplitude - h.amplitude_min) * rng()
                } else {
                    h.amplitude
                };
                let phase = match h.phase {
                    Phase::Fixed(p) => p,
                    Phase::Random => TAU * rng(),
                    Phase::Within(lo, hi) => lo + (hi - lo) * rng(),
                };
                (amplitude * scale, TAU * h.frequency, phase)
            })
            .collect();
        DisturbanceRealisation { terms }
    }
}

/// A disturbance channel with its phases fixed for one run: w(t) = Σ a_i sin(ω_i t + φ_i).
#[derive(Clone, Debug, PartialEq)]
pub struct DisturbanceRealisation {
    /// (amplitude, angular frequency in rad/s, phase in rad) per harmonic.
    terms: Vec<(f64, f64, f64)>,
}

impl DisturbanceRealisation {
    /// The disturbance at time `t` (seconds). O(number of harmonics).
    pub fn value(&self, t: f64) -> f64 {
        self.terms.iter().map(|&(a, w, p)| a * (w * t + p).sin()).sum()
    }

    /// The harmonics of this run: (amplitude, angular frequency in rad/s, phase in rad).
    pub fn terms(&self) -> &[(f64, f64, f64)] {
        &self.terms
    }
}

/// The measurement noise v(t) of y = H x + v: settings only (the simulator generates it).
///
/// v is a stationary zero-mean Gaussian process with standard deviation `sigma` and a first-order
/// low-pass spectrum of cut-off `bandwidth` Hz (white noise through 1/(1 + s/(2π·bandwidth)), rescaled so
/// that its standard deviation is `sigma`). Sampled every h seconds it is the first-order autoregression
///
/// ```text
/// v_{k+1} = a v_k + σ √(1 − a²) ξ_k,   a = exp(−2π · bandwidth · h),   ξ_k independent N(0, 1),
/// v_0 ~ N(0, σ²)
/// ```
///
/// (a is [`Noise::correlation`]). Gaussian noise is unbounded: the observers assume |v| ≤ V = k·σ
/// ([`Noise::bound`]); with `clip` the samples are clipped to ±V, so that every bound holds; without it
/// the samples outside ±V are counted (and reported by the evaluation).
#[derive(Clone, Debug, PartialEq)]
pub struct Noise {
    /// Standard deviation σ of v (≥ 0; 0 means no noise), in the units of y.
    pub sigma: f64,
    /// Cut-off frequency of the noise spectrum, Hz (> 0).
    pub bandwidth: f64,
    /// The bound factor k (> 0): V = k·σ.
    pub k: f64,
    /// Clip samples to ±V (true) or count the samples outside (false).
    pub clip: bool,
}

impl Noise {
    /// The bound V = k·σ the observers assume on |v|.
    pub fn bound(&self) -> f64 {
        self.k * self.sigma
    }

    /// The correlation a = exp(−2π·bandwidth·h) of two noise samples h seconds apart.
    pub fn correlation(&self, h: f64) -> f64 {
        (-TAU * self.bandwidth * h).exp()
    }
}

/// The box lo ≤ x(0) ≤ hi of initial states (lo ≤ hi entrywise, n entries each).
#[derive(Clone, Debug, PartialEq)]
pub struct InitialBox {
    /// Lower corner.
    pub lo: Vec<f64>,
    /// Upper corner.
    pub hi: Vec<f64>,
}

impl InitialBox {
    /// One run's initial state, uniform in the box: x_i = lo_i + (hi_i − lo_i) · `rng()`, one draw per
    /// state in order.
    pub fn realise(&self, rng: &mut impl FnMut() -> f64) -> DVector<f64> {
        DVector::from_iterator(
            self.lo.len(),
            self.lo
                .iter()
                .zip(&self.hi)
                .map(|(lo, hi)| lo + (hi - lo) * rng()),
        )
    }

    /// The centre of the box.
    pub fn centre(&self) -> DVector<f64> {
        DVector::from_iterator(
            self.lo.len(),
            self.lo.iter().zip(&self.hi).map(|(lo, hi)| 0.5 * (lo + hi)),
        )
    }
}

/// The simulation's time grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Simulation {
    /// Sample time h in seconds (> 0): the measurement y is taken and the observers step every h.
    pub sample_time: f64,
    /// Length of one run in seconds (> sample_time).
    pub duration: f64,
}

impl Simulation {
    /// The number of samples of a run, t = 0, h, 2h, ... up to the duration: ⌊duration / h⌋ + 1 (a
    /// quotient within 1e-12 below an integer counts as that integer: 60 s / 0.01 s gives 6001).
    pub fn samples(&self) -> usize {
        Self::samples_of(self.duration, self.sample_time) as usize
    }

    /// The number of samples of a run of `duration` seconds at sample time `h`, as a float (so that
    /// any duration can be checked against [`MAX_SAMPLES`] without overflow).
    pub fn samples_of(duration: f64, h: f64) -> f64 {
        (duration / h * (1.0 + 1e-12)).floor() + 1.0
    }

    /// Whether a run of `duration` seconds at sample time `h` (both finite, `duration > h > 0`) has at
    /// most [`MAX_SAMPLES`] samples; the error says how many it would have and the longest duration
    /// allowed at this sample time.
    pub fn check_samples(duration: f64, h: f64) -> Result<(), String> {
        let samples = Self::samples_of(duration, h);
        if samples.is_finite() && samples <= MAX_SAMPLES as f64 {
            return Ok(());
        }
        Err(format!(
            "a run of {} s at the sample time {} s would have {} samples, more than the limit of {MAX_SAMPLES} (at most {} s at this sample time; docs/plant-format.md)",
            crate::diagnostic::num(duration),
            crate::diagnostic::num(h),
            if samples < 1e12 {
                format!("{samples}")
            } else {
                format!("{samples:.3e}")
            },
            crate::diagnostic::num((MAX_SAMPLES - 1) as f64 * h)
        ))
    }

    /// This time grid with another duration, checked as the reader checks `simulation.duration`
    /// (longer than the sample time, at most [`MAX_SAMPLES`] samples).
    pub fn with_duration(&self, duration: f64) -> Result<Simulation, String> {
        if !duration.is_finite() {
            return Err(format!("the duration must be finite, not {duration}"));
        }
        if duration <= self.sample_time {
            return Err(format!(
                "the duration ({} s) must be longer than the sample time ({} s)",
                crate::diagnostic::num(duration),
                crate::diagnostic::num(self.sample_time)
            ));
        }
        Self::check_samples(duration, self.sample_time)?;
        Ok(Simulation {
            sample_time: self.sample_time,
            duration,
        })
    }

    /// The Nyquist frequency 1/(2h), Hz.
    pub fn nyquist(&self) -> f64 {
        0.5 / self.sample_time
    }
}
