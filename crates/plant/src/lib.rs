//! The plant file format: a continuous LTI dynamic unit with model uncertainty and the fault hypotheses
//! to diagnose (Section 3 of Lukoyanov, Kolesov, Gruzlikov, Tolmacheva, "Models of Dynamic Systems in
//! Diagnostic Tasks", Symmetry 14 (2022) 1433).
//!
//! The model, x ∈ Rⁿ, p inputs u ∈ Rᵖ, q outputs y ∈ R^q, w ∈ Rᵐ:
//!
//! ```text
//! ẋ = F(Θ) x + G(Θ) u(t) + E(Θ) w(t),      y = H(Θ) x + D u(t) + v(t),      lo ≤ x(0) ≤ hi
//! ```
//!
//! (one input and one output, p = q = 1, unless the file names its `inputs` and `outputs`), with Θ
//! the named parameters (F, G, H may also be written A, B, C), w the disturbance channels
//! (sums of harmonics, |w_j| ≤ sum of the amplitudes), v band-limited Gaussian noise assumed bounded
//! by V = k·σ, and fault hypotheses Θ_i = Θ + ΔΘ_i that switch on and off in time. A person writes
//! it as a TOML file (`docs/plant-format.md`); [`Plant::from_toml`] and [`Plant::load`] check the whole file and report
//! every problem with its file, line, column and key ([`Diagnostics`]), never panicking.
//!
//! - [`Plant`]: the typed file; [`Plant::parameters_with`] the parameters under a fault (at any size),
//!   [`Plant::matrices`] the matrices ([`Lti`]) at any parameters.
//! - [`expr`]: the expression language of the matrix entries, parsed once, evaluated fast.
//! - [`InputSignal`], [`Disturbance`], [`Switching`], [`InitialBox`]: the signals of a run, realised
//!   reproducibly from a caller's uniform random numbers (this crate has no random-number generator);
//!   [`recorded`]: the inputs that are sequences — a PRBS ([`MSequence`]) and a signal recorded in a
//!   CSV file ([`Recording`]).
//! - [`Noise`]: the noise settings (the simulator generates the noise).
//! - [`Bank`], [`Decision`]: the banks of observers to build and their decision rules.
//!
//! ```
//! use dyndiag_plant::Plant;
//!
//! // the smallest plant file: one state, no disturbances, no faults, no banks
//! let text = r#"
//!     name = "first-order lag"
//!     states = ["x"]
//!     [parameters]
//!     T = 0.5
//!     [model]
//!     F = [["-1/T"]]
//!     G = ["1/T"]
//!     H = [1]
//!     [input]
//!     kind = "step"
//!     amplitude = 1.0
//!     [noise]
//!     sigma = 0.01
//!     bandwidth = 5.0
//!     k = 3.0
//!     [initial]
//!     lo = [0.0]
//!     hi = [0.0]
//!     [simulation]
//!     sample_time = 0.01
//!     duration = 5.0
//! "#;
//! let plant = Plant::from_toml("lag.toml", text)?;
//! let lti = plant.matrices(plant.parameters())?;
//! assert_eq!(lti.f[(0, 0)], -2.0);
//!
//! // a mistake is reported with its file, line, column and key
//! let bad = text.replace("\"-1/T\"", "\"-1/Tt\"");
//! let errors = Plant::from_toml("lag.toml", &bad).unwrap_err();
//! assert!(errors.to_string().starts_with("lag.toml:7:15: error: model.F[0][0]: "));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod bank;
pub mod diagnostic;
pub mod expr;
pub mod fault;
pub mod limits;
pub mod model;
mod parse;
mod read;
pub mod recorded;
pub use read::type_name as toml_type_name;
pub mod signal;

use std::path::Path;

pub use bank::{
    Bank, BankKind, Decision, INTERVAL_DISTURBANCES, IntervalDecision, IntervalDisturbance, IntervalRule,
    KalmanDecision, KalmanDisturbance, KalmanRule, LUENBERGER_DISTURBANCES, LuenbergerDecision,
    LuenbergerRule, PointDisturbance, Reinit, Tunable, Undetermined,
};
pub use diagnostic::{Diagnostic, Diagnostics, Location};
pub use expr::{Expr, ExprError};
pub use fault::{Additive, Deviation, FaultHypothesis, Switching, SwitchingRealisation, Timing};
pub use model::{EvalError, Lti};
pub use recorded::{Interpolation, MSequence, Recording};
pub use signal::{
    Disturbance, DisturbanceRealisation, Harmonic, InitialBox, InputSignal, Noise, Phase, Simulation,
};

use diagnostic::LineIndex;

/// A plant file, read and checked.
///
/// Built only by [`Plant::from_toml`] / [`Plant::load`], which guarantee: n ≥ 1 states; p ≥ 1 inputs
/// and q ≥ 1 outputs, named (`input_names`, `output_names`), each input with its signal (`inputs`)
/// and each output with its noise (`noise`); F n × n, G n × p, H q × n, D q × p, E n × m with
/// m = `disturbances.len()`; every additive fault's channel an input or output; every matrix entry finite at the nominal
/// parameters and under every fault hypothesis (at its written size); every fault changes the matrices;
/// every bank has n negative poles (distinct for interval banks). The public fields may be changed (a
/// campaign may shorten `simulation.duration`); the methods never panic whatever they hold.
#[derive(Clone, Debug, PartialEq)]
pub struct Plant {
    /// The plant's name.
    pub name: String,
    /// Free text (empty when not given).
    pub description: String,
    /// The names of the states, n of them, in the order of the rows of F.
    pub states: Vec<String>,
    parameters: Vec<(String, f64)>,
    model: model::Model,
    /// The names of the inputs, p of them, in the order of the columns of G (`["u"]` when the file
    /// names none).
    pub input_names: Vec<String>,
    /// The names of the outputs, q of them, in the order of the rows of H (`["y"]` when the file
    /// names none).
    pub output_names: Vec<String>,
    /// The input signals u_j(t), one per input, in the order of `input_names`.
    pub inputs: Vec<InputSignal>,
    /// The disturbance channels, in the order of the columns of E (possibly none).
    pub disturbances: Vec<Disturbance>,
    /// The measurement-noise settings, one per output, in the order of `output_names`.
    pub noise: Vec<Noise>,
    /// The box of initial states.
    pub initial: InitialBox,
    /// The fault hypotheses, in file order.
    pub faults: Vec<FaultHypothesis>,
    /// The simulation's time grid.
    pub simulation: Simulation,
    /// `[observers] poles`, when given: the default poles of the banks.
    pub default_poles: Option<Vec<f64>>,
    /// The banks of observers, in file order.
    pub banks: Vec<Bank>,
    /// Where the parts of the plant were written, for errors found after reading.
    source: SourceMap,
}

/// Where the parts of a plant were written (for errors found after the file was read: a bank that
/// cannot be designed, a fault size that the deviations do not allow). Two readings of the same plant
/// compare equal wherever their parts are written: locations take no part in comparisons.
#[derive(Clone, Debug, Default)]
pub struct SourceMap {
    file: String,
    banks: Vec<Option<Location>>,
    faults: Vec<Option<Location>>,
    deviations: Vec<Vec<Option<Location>>>,
    duration: Option<Location>,
}

impl SourceMap {
    pub(crate) fn new(
        file: String,
        banks: Vec<Option<Location>>,
        faults: Vec<Option<Location>>,
        deviations: Vec<Vec<Option<Location>>>,
        duration: Option<Location>,
    ) -> Self {
        SourceMap {
            file,
            banks,
            faults,
            deviations,
            duration,
        }
    }
}

impl PartialEq for SourceMap {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// A key of a plant file and where it is: displayed `file:line:column: key` (or `file: key` when the
/// location is not known), the start of a diagnostic about it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct KeyAt {
    /// The file's name.
    pub file: String,
    /// Where the key is, when known.
    pub location: Option<Location>,
    /// The key path, `banks[1]`, `faults[0].deviations.Ke`.
    pub key: String,
}

impl KeyAt {
    /// A diagnostic about this key: `file:line:column: error: key: message`.
    pub fn error(&self, message: impl std::fmt::Display) -> String {
        match &self.location {
            Some(l) => format!("{l}: error: {}: {message}", self.key),
            None => format!("{}: error: {}: {message}", self.file, self.key),
        }
    }
}

impl std::fmt::Display for KeyAt {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.location {
            Some(l) => write!(f, "{l}: {}", self.key),
            None => write!(f, "{}: {}", self.file, self.key),
        }
    }
}

/// A fault size that a hypothesis's deviations do not allow: a negative relative deviation at size
/// s ≥ 1 would make its parameter zero (s = 1) or reverse its sign (s > 1).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "at fault size {size} the deviation \"{deviation}\" of {parameter} ({at}) of fault hypothesis \"{fault}\" becomes {percent} %, which makes {parameter} = {value}; a negative relative deviation needs a size below 1"
)]
pub struct FaultSizeError {
    /// The size asked for.
    pub size: f64,
    /// The fault hypothesis.
    pub fault: String,
    /// The parameter.
    pub parameter: String,
    /// The deviation as written.
    pub deviation: String,
    /// The relative change at this size, in percent (−100 or less).
    pub percent: String,
    /// The parameter's value at this size.
    pub value: String,
    /// Where the deviation is written.
    pub at: KeyAt,
}

impl Plant {
    /// Read a plant from TOML `text`; `file_name` names the source in errors.
    ///
    /// Checks everything (see `docs/plant-format.md`), evaluates the matrices at the nominal parameters
    /// and under every fault hypothesis, and returns every problem found, in file order (TOML syntax
    /// errors alone when there are any). Never panics. Complexity: linear in the text plus one evaluation
    /// of the model per fault hypothesis.
    pub fn from_toml(file_name: &str, text: &str) -> Result<Plant, Diagnostics> {
        parse::parse(file_name, text)
    }

    /// Read a plant file. Errors name the file (an unreadable file, text that is not UTF-8 with the
    /// position of the first bad byte, and everything [`Plant::from_toml`] reports).
    pub fn load(path: impl AsRef<Path>) -> Result<Plant, Diagnostics> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| {
            Diagnostics(vec![Diagnostic {
                location: None,
                key: String::new(),
                message: format!("cannot read {file}: {e}"),
            }])
        })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            let good = e.utf8_error().valid_up_to();
            let text = String::from_utf8_lossy(&e.as_bytes()[..good]).into_owned();
            Diagnostics(vec![Diagnostic {
                location: Some(LineIndex::new(&file, &text).location(good)),
                key: String::new(),
                message: "the file is not valid UTF-8 text".into(),
            }])
        })?;
        Plant::from_toml(&file, &text)
    }

    /// The name of the file the plant was read from (as given to [`Plant::from_toml`]).
    pub fn file(&self) -> &str {
        &self.source.file
    }

    fn key_at(&self, location: Option<&Option<Location>>, key: String) -> KeyAt {
        KeyAt {
            file: self.source.file.clone(),
            location: location.cloned().flatten(),
            key,
        }
    }

    /// Where bank `i` is written (its `name`), as `file:line:column: banks[i]`.
    pub fn bank_at(&self, i: usize) -> KeyAt {
        self.key_at(self.source.banks.get(i), format!("banks[{i}]"))
    }

    /// Where the bank named `name` is written; the file alone when there is no such bank.
    pub fn bank_named_at(&self, name: &str) -> KeyAt {
        match self.banks.iter().position(|b| b.name == name) {
            Some(i) => self.bank_at(i),
            None => self.key_at(None, "banks".into()),
        }
    }

    /// Where fault hypothesis `i` is written (its `name`), as `file:line:column: faults[i]`.
    pub fn fault_at(&self, i: usize) -> KeyAt {
        self.key_at(self.source.faults.get(i), format!("faults[{i}]"))
    }

    /// Where `simulation.duration` is written.
    pub fn duration_at(&self) -> KeyAt {
        self.key_at(Some(&self.source.duration), "simulation.duration".into())
    }

    /// Where deviation `j` of fault hypothesis `i` is written, as
    /// `file:line:column: faults[i].deviations.NAME` (the file alone when not known).
    pub fn deviation_at(&self, i: usize, j: usize) -> KeyAt {
        let name = self
            .faults
            .get(i)
            .and_then(|f| f.deviations.get(j))
            .map_or("?", |(n, _)| n.as_str());
        self.key_at(
            self.source.deviations.get(i).and_then(|d| d.get(j)),
            format!("faults[{i}].deviations.{name}"),
        )
    }

    /// Whether every fault hypothesis can be run at relative size `size` (see [`Plant::parameters_with`]):
    /// a negative relative deviation at size ≥ 1 would make its parameter zero or reverse its sign,
    /// which is not the fault the file describes (and usually makes the plant unobservable). Sizes
    /// that are not finite and positive are the caller's to refuse.
    pub fn check_fault_size(&self, size: f64) -> Result<(), Box<FaultSizeError>> {
        for (i, f) in self.faults.iter().enumerate() {
            for (j, (name, dev)) in f.deviations.iter().enumerate() {
                let Deviation::Relative { percent } = *dev else {
                    continue;
                };
                if percent.is_sign_negative() && size >= 1.0 {
                    let nominal = self
                        .parameters
                        .iter()
                        .find(|(n, _)| n == name)
                        .map_or(f64::NAN, |(_, v)| *v);
                    let at = self.deviation_at(i, j);
                    return Err(Box::new(FaultSizeError {
                        size,
                        fault: f.name.clone(),
                        parameter: name.clone(),
                        deviation: dev.to_string(),
                        percent: diagnostic::num(-100.0 * size),
                        value: diagnostic::num(dev.apply(nominal, Some(size))),
                        at,
                    }));
                }
            }
        }
        Ok(())
    }

    /// The state dimension n.
    pub fn n(&self) -> usize {
        self.model.n
    }

    /// `Some(h)` when the model is discrete-time (`[model] dt = h`, equal to the simulation's sample
    /// time): F, G, E are then the matrices of x_{k+1} = F x_k + G u_k + E w_k, the disturbances
    /// sampled at t_k. `None` for a continuous model (the default), which is discretised exactly.
    pub fn dt(&self) -> Option<f64> {
        self.model.dt
    }

    /// The number m of disturbance channels (columns of E).
    pub fn m(&self) -> usize {
        self.model.m
    }

    /// The number p of inputs (columns of G and D).
    pub fn p(&self) -> usize {
        self.model.p
    }

    /// The number q of outputs (rows of H and D).
    pub fn q(&self) -> usize {
        self.model.q
    }

    /// Whether the plant has one input and one output.
    pub fn is_siso(&self) -> bool {
        self.model.p == 1 && self.model.q == 1
    }

    /// `Ok` when the plant holds one input signal per input and one noise setting per output (a
    /// plant as read always does; one changed after reading may not), so that callers may index
    /// `inputs` by input and `noise` by output.
    pub fn require_channels(&self) -> Result<(), String> {
        if self.inputs.len() != self.model.p || self.noise.len() != self.model.q {
            return Err(format!(
                "plant `{}` has {} inputs and {} outputs but {} input signals and {} noise settings",
                self.source.file,
                self.model.p,
                self.model.q,
                self.inputs.len(),
                self.noise.len()
            ));
        }
        Ok(())
    }

    /// `Ok` for a plant of one input and one output; otherwise the error of tools that handle only
    /// those yet: "plant `motor2.toml` has 2 inputs and 2 outputs; … several inputs or outputs are
    /// not supported yet". The public `inputs` and `noise` must then hold one entry each (a plant
    /// changed after reading may not), so that callers may index them at 0.
    pub fn require_siso(&self) -> Result<(), String> {
        if self.is_siso() {
            if self.inputs.len() != 1 || self.noise.len() != 1 {
                return Err(format!(
                    "plant `{}` has one input and one output but {} input signals and {} noise settings",
                    self.source.file,
                    self.inputs.len(),
                    self.noise.len()
                ));
            }
            return Ok(());
        }
        let count = |k: usize, one: &str, many: &str| {
            if k == 1 {
                format!("1 {one}")
            } else {
                format!("{k} {many}")
            }
        };
        Err(format!(
            "plant `{}` has {} and {}; simulation and banks of several inputs or outputs are not supported yet",
            self.source.file,
            count(self.model.p, "input", "inputs"),
            count(self.model.q, "output", "outputs")
        ))
    }

    /// The parameters and their nominal values, in file order.
    pub fn parameters(&self) -> &[(String, f64)] {
        &self.parameters
    }

    /// The parameters under fault hypothesis `fault` (the nominal ones for `None`), in file order.
    ///
    /// `size` overrides the relative size of every relative deviation of the fault, keeping its written
    /// sign: the campaign runs `"+10%"` at sizes 0.1, 0.5, 1.0 (Θ·1.1, Θ·1.5, Θ·2). Absolute (`"+0.08"`)
    /// and set (`"=1.2"`) deviations are exact statements and ignore `size`; a hypothesis to be run at
    /// several sizes is written with relative deviations. Deviations of names that are not parameters
    /// (possible only in a hand-built `FaultHypothesis`) are ignored. O(parameters × deviations).
    pub fn parameters_with(&self, fault: Option<&FaultHypothesis>, size: Option<f64>) -> Vec<(String, f64)> {
        let mut params = self.parameters.clone();
        if let Some(fault) = fault {
            for (name, dev) in &fault.deviations {
                if let Some((_, v)) = params.iter_mut().find(|(n, _)| n == name) {
                    *v = dev.apply(*v, size);
                }
            }
        }
        params
    }

    /// The matrices at parameter values `params`, which must give every parameter exactly once (any
    /// order; in the order of [`Plant::parameters`], as [`Plant::parameters_with`] returns them, no name
    /// is looked up).
    ///
    /// An entry that is not finite is an [`EvalError::NonFinite`] naming it and the values; never a panic.
    /// Complexity: O(total size of the entries' expressions), no string work on the in-order path.
    pub fn matrices(&self, params: &[(String, f64)]) -> Result<Lti, EvalError> {
        let in_order = params.len() == self.parameters.len()
            && params.iter().zip(&self.parameters).all(|((a, _), (b, _))| a == b);
        let values: Vec<f64> = if in_order {
            params.iter().map(|(_, v)| *v).collect()
        } else {
            let mut values: Vec<Option<f64>> = vec![None; self.parameters.len()];
            for (name, v) in params {
                let i = self
                    .parameters
                    .iter()
                    .position(|(n, _)| n == name)
                    .ok_or_else(|| EvalError::UnknownParameter(name.clone()))?;
                if values[i].replace(*v).is_some() {
                    return Err(EvalError::DuplicateParameter(name.clone()));
                }
            }
            values
                .iter()
                .zip(&self.parameters)
                .map(|(v, (n, _))| v.ok_or_else(|| EvalError::MissingParameter(n.clone())))
                .collect::<Result<_, _>>()?
        };
        let (lti, bad) = self.model.eval(&values);
        if let Some((entry, value)) = bad.first() {
            return Err(EvalError::NonFinite {
                entry: entry.name(self.model.names, self.model.forms),
                expression: self.model.expr(*entry).source().to_string(),
                value: *value,
                parameters: self
                    .parameters
                    .iter()
                    .zip(&values)
                    .map(|((n, _), v)| (n.clone(), *v))
                    .collect(),
            });
        }
        Ok(lti)
    }

    /// The expression of entry (i, j) of a matrix: `matrix` is `'F'` (n × n), `'G'` (n × p: row i,
    /// input j), `'H'` (q × n: output i, column j), `'E'` (n × m) or `'D'` (q × p); `None` outside the
    /// matrix. With one input, `'G'` at (i, 0) is entry i of the input column; with one output, `'H'`
    /// at (0, j) is entry j of the output row.
    pub fn entry(&self, matrix: char, i: usize, j: usize) -> Option<&Expr> {
        let (n, m, p, q) = (self.model.n, self.model.m, self.model.p, self.model.q);
        match matrix {
            'F' if i < n && j < n => self.model.f.get(i * n + j),
            'G' if i < n && j < p => self.model.g.get(i * p + j),
            'H' if i < q && j < n => self.model.h.get(i * n + j),
            'E' if i < n && j < m => self.model.e.get(i * m + j),
            'D' if i < q && j < p => self.model.d.get(i * p + j),
            _ => None,
        }
    }
}
