//! Fault hypotheses: deviations of parameters from their nominal values, switching on and off in time.

use std::fmt;
use std::str::FromStr;

/// The known switching kinds, as written in `switching = { kind = ... }`.
pub const SWITCHING_KINDS: &[&str] = &["abrupt", "periodic"];

/// A fault to diagnose: parametric (Θ_i = Θ + ΔΘ_i, the deviations) or additive (a sensor or
/// actuator fault on one channel), and when it is in force.
#[derive(Clone, Debug, PartialEq)]
pub struct FaultHypothesis {
    /// The hypothesis' name (unique; `"nominal"` is reserved for the fault-free plant).
    pub name: String,
    /// Free text (empty when not given).
    pub description: String,
    /// The deviated parameters, in file order, each with its deviation (empty for an additive
    /// fault).
    pub deviations: Vec<(String, Deviation)>,
    /// An additive fault instead of deviations: a sensor or actuator fault on one channel.
    pub additive: Option<Additive>,
    /// When the fault is in force during a run.
    pub switching: Switching,
}

/// The kinds of additive faults, as written in `additive = { kind = ... }`.
pub const ADDITIVE_KINDS: &[&str] = &["sensor-bias", "actuator-bias", "sensor-freeze", "actuator-loss"];

/// An additive fault on one channel: an output (a sensor: `channel` indexes the plant's outputs, the
/// rows of H) or an input (an actuator: `channel` indexes the inputs, the columns of G).
///
/// The biases add a constant while the fault is in force, reached at once or along a ramp (a drift);
/// a campaign's fault size scales the written value (size 1: as written).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Additive {
    /// y_c = H_c x + D_c u + b + v_c: sensor `channel` reads `b` too much.
    SensorBias {
        /// The output, an index into the plant's outputs.
        channel: usize,
        /// b, in the units of that output.
        size: f64,
        /// Seconds from the fault's onset to the full size, linearly (0: at once).
        ramp: f64,
    },
    /// The plant receives u_c + c instead of the commanded u_c on input `channel` (an actuator offset).
    ActuatorBias {
        /// The input, an index into the plant's inputs.
        channel: usize,
        /// c, in the units of that input.
        size: f64,
        /// Seconds from the fault's onset to the full size, linearly (0: at once).
        ramp: f64,
    },
    /// Sensor `channel` holds the value it read at the fault's onset for as long as the fault is in
    /// force (a stuck sensor).
    SensorFreeze {
        /// The output, an index into the plant's outputs.
        channel: usize,
    },
    /// Input `channel` loses a fraction of its effect: the plant receives (1 − size)·u_c instead of
    /// the commanded u_c while the fault is in force.
    ActuatorLoss {
        /// The input, an index into the plant's inputs.
        channel: usize,
        /// The fraction lost, in (0, 1] (1: the actuator has no effect).
        size: f64,
    },
}

impl Additive {
    /// The kind as written (`"sensor-bias"`, `"actuator-bias"`, `"sensor-freeze"`, `"actuator-loss"`).
    pub fn kind(&self) -> &'static str {
        match self {
            Additive::SensorBias { .. } => "sensor-bias",
            Additive::ActuatorBias { .. } => "actuator-bias",
            Additive::SensorFreeze { .. } => "sensor-freeze",
            Additive::ActuatorLoss { .. } => "actuator-loss",
        }
    }

    /// The ramp, seconds (0: the full size at once; always 0 for a freeze or a loss).
    pub fn ramp(&self) -> f64 {
        match *self {
            Additive::SensorBias { ramp, .. } | Additive::ActuatorBias { ramp, .. } => ramp,
            Additive::SensorFreeze { .. } | Additive::ActuatorLoss { .. } => 0.0,
        }
    }

    /// The value as written (`size`; 0 for a freeze, which has none).
    pub fn value(&self) -> f64 {
        match *self {
            Additive::SensorBias { size, .. }
            | Additive::ActuatorBias { size, .. }
            | Additive::ActuatorLoss { size, .. } => size,
            Additive::SensorFreeze { .. } => 0.0,
        }
    }

    /// The channel: an output for a sensor fault, an input for an actuator fault.
    pub fn channel(&self) -> usize {
        match *self {
            Additive::SensorBias { channel, .. }
            | Additive::ActuatorBias { channel, .. }
            | Additive::SensorFreeze { channel }
            | Additive::ActuatorLoss { channel, .. } => channel,
        }
    }

    /// Whether the fault is on a sensor (an output), not on an actuator (an input).
    pub fn is_sensor(&self) -> bool {
        matches!(self, Additive::SensorBias { .. } | Additive::SensorFreeze { .. })
    }
}

/// How one parameter deviates from its nominal value Θ.
///
/// Written as a string: `"+10%"` / `"-50%"` (relative), `"+0.08"` / `"-0.08"` (absolute), `"=1.2"` (set).
/// The sign of a relative or absolute deviation is required, so that `"+0.08"` (a deviation) cannot be
/// mistaken for `"=0.08"` (a value). [`fmt::Display`] writes the same syntax back, and
/// `s.parse::<Deviation>()` of the display of a deviation gives the same deviation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Deviation {
    /// Θ · (1 + percent/100).
    Relative {
        /// The change in percent of the nominal value (signed).
        percent: f64,
    },
    /// Θ + delta.
    Absolute {
        /// The change, in the parameter's units (signed).
        delta: f64,
    },
    /// The parameter takes this value.
    Set {
        /// The faulty value.
        value: f64,
    },
}

impl Deviation {
    /// The faulty value of a parameter whose nominal value is `nominal`.
    ///
    /// `size` (when given) overrides the relative size of a relative deviation: `"+10%"` at size 0.5
    /// gives Θ·(1 + 0.5), `"-10%"` at size 0.5 gives Θ·(1 − 0.5) — the written sign is kept and the
    /// written magnitude replaced. Absolute and set deviations are exact statements and ignore `size`.
    pub fn apply(&self, nominal: f64, size: Option<f64>) -> f64 {
        match *self {
            Deviation::Relative { percent } => {
                let fraction = match size {
                    Some(s) => {
                        if percent.is_sign_negative() {
                            -s
                        } else {
                            s
                        }
                    }
                    None => percent / 100.0,
                };
                nominal * (1.0 + fraction)
            }
            Deviation::Absolute { delta } => nominal + delta,
            Deviation::Set { value } => value,
        }
    }
}

/// Why a deviation string could not be read.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DeviationError(pub String);

impl fmt::Display for DeviationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for DeviationError {}

const DEVIATION_SYNTAX: &str =
    "write \"+10%\" or \"-50%\" (relative), \"+0.08\" or \"-0.08\" (absolute) or \"=1.2\" (set)";

fn plain_number(s: &str) -> Option<f64> {
    let s = s.trim();
    let first = s.chars().next()?;
    if !(first.is_ascii_digit() || first == '.') {
        return None;
    }
    if !s
        .chars()
        .all(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '+' | '-'))
    {
        return None;
    }
    s.parse::<f64>().ok().filter(|x| x.is_finite())
}

impl FromStr for Deviation {
    type Err = DeviationError;

    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let s = text.trim();
        let bad = |why: &str| {
            DeviationError(format!(
                "cannot read the deviation \"{text}\": {why}; {DEVIATION_SYNTAX}"
            ))
        };
        let Some(first) = s.chars().next() else {
            return Err(bad("it is empty"));
        };
        match first {
            '=' => {
                let rest = s[1..].trim();
                let (neg, digits) = match rest.strip_prefix('-') {
                    Some(d) => (true, d),
                    None => (false, rest.strip_prefix('+').unwrap_or(rest)),
                };
                let v = plain_number(digits).ok_or_else(|| bad("no finite number after `=`"))?;
                Ok(Deviation::Set {
                    value: if neg { -v } else { v },
                })
            }
            '+' | '-' => {
                let rest = s[1..].trim();
                let (relative, digits) = match rest.strip_suffix('%') {
                    Some(d) => (true, d),
                    None => (false, rest),
                };
                let v = plain_number(digits).ok_or_else(|| bad("no finite number after the sign"))?;
                let v = if first == '-' { -v } else { v };
                Ok(if relative {
                    Deviation::Relative { percent: v }
                } else {
                    Deviation::Absolute { delta: v }
                })
            }
            _ => Err(bad("it must start with `+`, `-` or `=`")),
        }
    }
}

impl fmt::Display for Deviation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let signed = |f: &mut fmt::Formatter<'_>, x: f64| {
            if x.is_sign_negative() {
                write!(f, "-{}", -x)
            } else {
                write!(f, "+{x}")
            }
        };
        match *self {
            Deviation::Relative { percent } => {
                signed(f, percent)?;
                f.write_str("%")
            }
            Deviation::Absolute { delta } => signed(f, delta),
            Deviation::Set { value } => write!(f, "={value}"),
        }
    }
}

/// An instant that the file fixes, or that every run draws at random.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Timing {
    /// This many seconds.
    Fixed(f64),
    /// Drawn uniformly by every run (over the range documented where it is used).
    Random,
}

/// When a fault is in force.
#[derive(Clone, Debug, PartialEq)]
pub enum Switching {
    /// Off until `at`, on from `at` to the end of the run. `Random`: uniform in [0, duration).
    Abrupt {
        /// The switch-on instant (0 ≤ at < duration when fixed).
        at: Timing,
    },
    /// On during [offset + k·period, offset + k·period + duty·period) for every integer k, off otherwise
    /// (the pattern extends before t = 0, so that the fault may be on at the start). `Random` offset:
    /// uniform in [0, period), which makes every instant equally likely to be faulty (probability duty).
    Periodic {
        /// The period in seconds (> 0).
        period: f64,
        /// The fraction of each period the fault is on (0 < duty < 1).
        duty: f64,
        /// The switch-on instant of the pattern (0 ≤ offset < period when fixed).
        offset: Timing,
    },
}

impl Switching {
    /// One run's switching on [0, duration]. Draws `rng()` once when the instant (`at` or `offset`) is
    /// `Random`, nothing otherwise. O(duration/period) for periodic switching.
    pub fn realise(&self, duration: f64, rng: &mut impl FnMut() -> f64) -> SwitchingRealisation {
        let duration = if duration.is_finite() {
            duration.max(0.0)
        } else {
            0.0
        };
        match *self {
            Switching::Abrupt { at } => {
                let at = match at {
                    Timing::Fixed(a) => a,
                    Timing::Random => duration * rng(),
                };
                if at <= 0.0 {
                    SwitchingRealisation {
                        initially_active: true,
                        instants: Vec::new(),
                    }
                } else {
                    SwitchingRealisation {
                        initially_active: false,
                        instants: if at < duration { vec![at] } else { Vec::new() },
                    }
                }
            }
            Switching::Periodic { period, duty, offset } => {
                let offset = match offset {
                    Timing::Fixed(o) => o,
                    Timing::Random => period * rng(),
                };
                if !(period > 0.0 && period.is_finite() && offset.is_finite()) {
                    return SwitchingRealisation {
                        initially_active: false,
                        instants: Vec::new(),
                    };
                }
                let on = duty * period;
                let phase_at = |t: f64| (t - offset).rem_euclid(period);
                let initially_active = phase_at(0.0) < on;
                // the first pattern start at or before 0
                let mut start = offset - (offset / period).ceil() * period;
                let mut instants = Vec::new();
                while start < duration {
                    for edge in [start, start + on] {
                        if edge > 0.0 && edge < duration {
                            instants.push(edge);
                        }
                    }
                    start += period;
                }
                SwitchingRealisation {
                    initially_active,
                    instants,
                }
            }
        }
    }

    /// The kind as written in the file.
    pub fn kind(&self) -> &'static str {
        match self {
            Switching::Abrupt { .. } => "abrupt",
            Switching::Periodic { .. } => "periodic",
        }
    }
}

/// One run's fault switching: whether the fault is on at t = 0, and the instants in (0, duration) at which
/// it switches (on, off, on, ... or off, on, ...).
#[derive(Clone, Debug, PartialEq)]
pub struct SwitchingRealisation {
    initially_active: bool,
    instants: Vec<f64>,
}

impl SwitchingRealisation {
    /// Whether the fault is in force at time `t`: at a switch instant the new state holds; before 0 the
    /// state at 0, after the run the last state. O(log number of instants).
    pub fn active(&self, t: f64) -> bool {
        let switched = self.instants.partition_point(|&s| s <= t);
        self.initially_active ^ (switched % 2 == 1)
    }

    /// Whether the fault is in force at t = 0.
    pub fn initially_active(&self) -> bool {
        self.initially_active
    }

    /// The switch instants in (0, duration), increasing.
    pub fn instants(&self) -> &[f64] {
        &self.instants
    }
}
