//! Banks of observers and their decision rules, as the plant file configures them.
//!
//! A bank holds one observer per technical state: the nominal plant and every fault hypothesis. Its
//! decision rule turns the observers' outputs into a decided state at regular decision instants. Each
//! setting that changes the probability of a wrong decision is explicit in the file.

use std::fmt;
use std::str::FromStr;

/// The kind of a bank. New kinds will be added: match with a wildcard arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum BankKind {
    /// Luenberger observers x̂' = F x̂ + G u + L (y − H x̂), decided on their residuals.
    Luenberger,
    /// Interval observers, decided on the consistency of y with their output envelopes.
    Interval,
    /// Interval observers without positivity conditions (a point observer and the hull of its error's
    /// reachable set, Tang et al. 2019), decided like an interval bank.
    TangInterval,
    /// Kalman filters on the plant augmented with a disturbance and noise model, decided on the
    /// likelihoods of their innovations.
    Kalman,
}

impl BankKind {
    /// Every known kind, in the order the error messages list them.
    pub const ALL: &'static [BankKind] = &[
        BankKind::Luenberger,
        BankKind::Interval,
        BankKind::TangInterval,
        BankKind::Kalman,
    ];

    /// The kind as written in the file.
    pub fn as_str(self) -> &'static str {
        match self {
            BankKind::Luenberger => "luenberger",
            BankKind::Interval => "interval",
            BankKind::TangInterval => "tang-interval",
            BankKind::Kalman => "kalman",
        }
    }
}

impl fmt::Display for BankKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The error of an unknown bank kind: it lists the known ones.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UnknownBankKind(pub String);

impl fmt::Display for UnknownBankKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let known: Vec<String> = BankKind::ALL.iter().map(|k| format!("\"{k}\"")).collect();
        write!(
            f,
            "unknown bank kind \"{}\"; the known kinds are {}",
            self.0,
            known.join(", ")
        )
    }
}

impl std::error::Error for UnknownBankKind {}

impl FromStr for BankKind {
    type Err = UnknownBankKind;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        BankKind::ALL
            .iter()
            .copied()
            .find(|k| k.as_str() == s)
            .ok_or_else(|| UnknownBankKind(s.to_string()))
    }
}

/// A bank of observers.
#[derive(Clone, Debug, PartialEq)]
pub struct Bank {
    /// The bank's name (unique among the banks).
    pub name: String,
    /// Free text (empty when not given).
    pub description: String,
    /// The continuous-time poles of every observer of the bank: n real negative numbers (distinct for
    /// interval banks), the bank's own `poles` or else `[observers] poles`. Empty for a Kalman bank
    /// (its gains come from the noise model).
    pub poles: Vec<f64>,
    /// The decision rule and its settings; its variant gives the bank's kind.
    pub decision: Decision,
}

impl Bank {
    /// The bank's kind.
    pub fn kind(&self) -> BankKind {
        match self.decision {
            Decision::Luenberger(_) => BankKind::Luenberger,
            Decision::Interval(_) => BankKind::Interval,
            Decision::TangInterval(_) => BankKind::TangInterval,
            Decision::Kalman(_) => BankKind::Kalman,
        }
    }
}

/// The decision settings of a bank, one typed struct per kind. New kinds will be added.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Decision {
    /// For a Luenberger bank.
    Luenberger(LuenbergerDecision),
    /// For an interval bank.
    Interval(IntervalDecision),
    /// For a Tang interval bank (the same settings as an interval bank).
    TangInterval(IntervalDecision),
    /// For a Kalman bank.
    Kalman(KalmanDecision),
}

impl Decision {
    /// Seconds after a (re)initialisation of the bank during which no decision is made.
    pub fn guard(&self) -> f64 {
        match self {
            Decision::Luenberger(d) => d.guard,
            Decision::Interval(d) | Decision::TangInterval(d) => d.guard,
            Decision::Kalman(d) => d.guard,
        }
    }

    /// Seconds between two decision instants.
    pub fn decide_every(&self) -> f64 {
        match self {
            Decision::Luenberger(d) => d.decide_every,
            Decision::Interval(d) | Decision::TangInterval(d) => d.decide_every,
            Decision::Kalman(d) => d.decide_every,
        }
    }
}

/// How a Luenberger bank decides: on the RMS of each observer's residual r = y − H x̂ over a sliding
/// window.
#[derive(Clone, Debug, PartialEq)]
pub struct LuenbergerDecision {
    /// The rule.
    pub rule: LuenbergerRule,
    /// Length of the sliding window of the residual RMS, seconds (≥ sample time).
    pub window: f64,
    /// Seconds after the start during which no decision is made (≥ 0, < duration).
    pub guard: f64,
    /// Seconds between decision instants (≥ sample time, ≤ duration).
    pub decide_every: f64,
    /// What the observers know of the disturbances (`disturbance`, default `"none"`).
    pub disturbance: PointDisturbance,
}

/// The known Luenberger rules, as written in the file.
pub const LUENBERGER_RULES: &[&str] = &["smallest-residual", "threshold", "threshold-each"];

/// A Luenberger bank's rule.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum LuenbergerRule {
    /// `"smallest-residual"`: the hypothesis whose windowed residual RMS is smallest.
    SmallestResidual,
    /// `"threshold"`: the unique hypothesis whose windowed residual RMS is at most `threshold`·V
    /// (V = k·σ, the noise bound); none or several → undetermined, counted as `undetermined` says.
    Threshold {
        /// The threshold in units of V (> 0).
        threshold: f64,
        /// How an undetermined decision counts.
        undetermined: Undetermined,
    },
    /// `"threshold-each"`: the unique hypothesis whose windowed residual RMS of *every* output c
    /// is at most `threshold`·V_c (each output against its own noise bound: the per-output rule of
    /// structured residuals); none or several → undetermined. With one output, `"threshold"`.
    ThresholdEach {
        /// The threshold in units of each output's V (> 0).
        threshold: f64,
        /// How an undetermined decision counts.
        undetermined: Undetermined,
    },
}

/// How an interval bank decides.
#[derive(Clone, Debug, PartialEq)]
pub struct IntervalDecision {
    /// The rule.
    pub rule: IntervalRule,
    /// How an undetermined decision (no consistent hypothesis, or several) counts.
    pub undetermined: Undetermined,
    /// Whether an observer found inconsistent is re-initialised from the initial box.
    pub reinit: Reinit,
    /// Seconds after a (re)initialisation during which the re-initialised observer takes no part in
    /// decisions (its envelope is still as wide as the initial box) (≥ 0, < duration).
    pub guard: f64,
    /// Seconds between decision instants (≥ sample time, ≤ duration).
    pub decide_every: f64,
    /// Seconds after a re-initialisation during which the re-initialised observer takes no part in
    /// decisions (`reinit_guard`; ≥ 0, < duration). Default: `guard` with `reinit =
    /// "on-inconsistency"`, 0 with `"from-consistent"` (whose restart box is as tight as the
    /// consistent observer's).
    pub reinit_guard: f64,
    /// What the observers know of the disturbances (`disturbance`, default `"amplitude-sum"`).
    pub disturbance: IntervalDisturbance,
}

/// The known values of an interval bank's `disturbance`.
pub const INTERVAL_DISTURBANCES: &[&str] = &["amplitude-sum", "harmonics"];

/// What an interval (or Tang interval) bank's observers know of the disturbance channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum IntervalDisturbance {
    /// `"amplitude-sum"`: the constant box `|d_j(t)| ≤ Σ a` of every channel (whatever the phases).
    #[default]
    AmplitudeSum,
    /// `"harmonics"`: the file's harmonics with their periods, amplitude intervals and what is known
    /// of their phases — time-varying bounds, exact over every sample.
    Harmonics,
}

/// The known values of a Luenberger bank's `disturbance`.
pub const LUENBERGER_DISTURBANCES: &[&str] = &["none", "feed-forward"];

/// What a Luenberger bank's observers know of the disturbance channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum PointDisturbance {
    /// `"none"`: the disturbances are ignored (they drive the estimation error).
    #[default]
    None,
    /// `"feed-forward"`: the known part of the file's harmonics (phase known to within less than
    /// ±π/2, amplitude the middle of its interval) is fed forward into the estimate — the same
    /// knowledge as an interval bank with `disturbance = "harmonics"`.
    FeedForward,
}

/// The known interval rules, as written in the file.
pub const INTERVAL_RULES: &[&str] = &["unique-consistent"];

/// An interval bank's rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum IntervalRule {
    /// `"unique-consistent"`: a hypothesis is rejected when y leaves its envelope widened by ±V; the
    /// decided state is the unique hypothesis not rejected since the previous decision instant.
    UniqueConsistent,
}

/// The known values of `undetermined`.
pub const UNDETERMINED: &[&str] = &["error", "skip"];

/// How an undetermined decision counts in the error probability.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Undetermined {
    /// `"error"`: as a wrong decision.
    Error,
    /// `"skip"`: not at all (neither right nor wrong; the evaluation reports how many were skipped).
    Skip,
}

/// The known values of `reinit`.
pub const REINIT: &[&str] = &["on-inconsistency", "from-consistent", "never"];

/// Whether an inconsistent interval observer is re-initialised.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reinit {
    /// `"on-inconsistency"`: restart it from the initial box when y leaves its envelope (needed for
    /// periodic faults, where a hypothesis rejected once may become true again).
    OnInconsistency,
    /// `"from-consistent"`: interacting observers — when exactly one hypothesis stays consistent, a
    /// rejected one restarts from the consistent one's box (guaranteed to contain the state if that
    /// hypothesis is true); otherwise as `on-inconsistency`.
    FromConsistent,
    /// `"never"`: a rejected hypothesis stays rejected for the rest of the run.
    Never,
}

/// A setting given as a number, or `"tune"`: chosen by the evaluation on runs of its own (a separate
/// random stream), from a fixed grid of candidates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Tunable {
    /// The value as written.
    Value(f64),
    /// `"tune"`.
    Tune,
}

/// How a Kalman bank decides. Every filter assumes the disturbance model `disturbance`; the rule
/// turns the innovations' likelihoods into a decided state.
#[derive(Clone, Debug, PartialEq)]
pub struct KalmanDecision {
    /// The rule.
    pub rule: KalmanRule,
    /// What the filters assume about the disturbances.
    pub disturbance: KalmanDisturbance,
    /// Seconds after the start during which no decision is made (≥ 0, < duration).
    pub guard: f64,
    /// Seconds between decision instants (≥ sample time, ≤ duration).
    pub decide_every: f64,
}

/// The known Kalman rules, as written in the file.
pub const KALMAN_RULES: &[&str] = &["tracks", "glr", "posterior"];

/// A Kalman bank's rule.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum KalmanRule {
    /// `"tracks"`: multiple-hypothesis tracking of the state's history; decided state = current state
    /// of the most likely history.
    Tracks {
        /// Log-prior cost of a switch, nats (> 0).
        penalty: Tunable,
        /// Seconds between candidate switching instants.
        grid: f64,
        /// Histories kept (≥ 1).
        tracks: usize,
        /// Seconds after which two histories in the same state are merged.
        merge_after: f64,
    },
    /// `"glr"`: windowed generalised likelihood ratio of a change from the accepted state.
    Glr {
        /// Threshold, nats (> 0).
        threshold: Tunable,
        /// Window of candidate change times, seconds.
        window: f64,
        /// Seconds between candidate change times.
        restart_every: f64,
    },
    /// `"posterior"`: independent filters (no interaction), Bayesian posterior with a Markov prior;
    /// decided state = the most probable.
    Posterior {
        /// Probability of a switch per sample, in (0, 1).
        switch_probability: Tunable,
    },
}

/// The known disturbance models of a Kalman bank, as written in the file.
pub const KALMAN_DISTURBANCES: &[&str] = &["harmonics", "band"];

/// What a Kalman bank's filters assume about the disturbances.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KalmanDisturbance {
    /// `"harmonics"`: the file's harmonics, known frequencies, unknown phases, amplitudes of the
    /// file's size a priori, drifting with relative intensity `drift` (per second).
    Harmonics {
        /// Relative drift intensity (≥ 0).
        drift: f64,
    },
    /// `"band"`: a band-pass random process per channel with the harmonics' power, half-power band of
    /// periods `band = [T_short, T_long]` s, `order` resonators in cascade; knows no frequency.
    Band {
        /// `[T_short, T_long]`, seconds.
        band: [f64; 2],
        /// Resonators per channel.
        order: usize,
    },
}
