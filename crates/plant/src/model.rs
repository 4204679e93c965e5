//! The model ẋ = F(Θ) x + G(Θ) u + E(Θ) w, y = H x + D u + v, compiled once, evaluated at any
//! parameters.

use nalgebra::{DMatrix, DVector, RowDVector};

use crate::expr::Expr;

/// The matrices of the model at one set of parameter values.
#[derive(Clone, Debug, PartialEq)]
pub struct Lti {
    /// Dynamics, n × n.
    pub f: DMatrix<f64>,
    /// Input column, n.
    pub g: DVector<f64>,
    /// Output row, n.
    pub h: RowDVector<f64>,
    /// Disturbance input, n × m: channel j enters through column j.
    pub e: DMatrix<f64>,
    /// Direct feed-through of the input to the output: y = H x + D u + v (0 when the file gives none).
    pub d: f64,
}

/// Why the matrices could not be evaluated. Never a panic.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum EvalError {
    /// An entry evaluates to ±inf or NaN (a division by zero, a function outside its domain, an overflow).
    #[error("{entry} = {expression} evaluates to {value} at {}", list(parameters))]
    NonFinite {
        /// The entry, `F[1][3]` (0-based).
        entry: String,
        /// The entry's expression as written.
        expression: String,
        /// What it evaluated to.
        value: f64,
        /// The parameter values it was evaluated at.
        parameters: Vec<(String, f64)>,
    },
    /// A name that is not a parameter of the plant.
    #[error("`{0}` is not a parameter of the plant")]
    UnknownParameter(String),
    /// A parameter of the plant without a value.
    #[error("no value for the parameter `{0}`")]
    MissingParameter(String),
    /// A parameter given twice.
    #[error("the parameter `{0}` is given twice")]
    DuplicateParameter(String),
    /// A fault size the deviations do not allow ([`crate::Plant::check_fault_size`]).
    #[error("{0}")]
    FaultSize(Box<crate::FaultSizeError>),
}

fn list(parameters: &[(String, f64)]) -> String {
    if parameters.is_empty() {
        return "no parameters".into();
    }
    parameters
        .iter()
        .map(|(n, v)| format!("{n} = {}", crate::diagnostic::num(*v)))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The compiled model: every entry an expression over the parameters, row-major.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Model {
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) f: Vec<Expr>,
    pub(crate) g: Vec<Expr>,
    pub(crate) h: Vec<Expr>,
    pub(crate) e: Vec<Expr>,
    /// The feed-through D (the constant 0 when the file gives none).
    pub(crate) d: Expr,
    /// The names the file gives the matrices: `["F", "G", "H"]` or `["A", "B", "C"]` (either
    /// spelling per matrix), for messages.
    pub(crate) names: [&'static str; 3],
    /// The sample time of a discrete-time model (`None`: continuous).
    pub(crate) dt: Option<f64>,
}

/// Which matrix an entry belongs to, and where: (matrix, row, column).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Entry {
    F(usize, usize),
    G(usize),
    H(usize),
    E(usize, usize),
    D,
}

impl Entry {
    /// `F[1][3]`, `G[3]`, ... as the file names the matrices (`names`: the spelling of F, G, H, see
    /// [`Model::names`]).
    pub(crate) fn name(self, names: [&str; 3]) -> String {
        match self {
            Entry::F(i, j) => format!("{}[{i}][{j}]", names[0]),
            Entry::G(i) => format!("{}[{i}]", names[1]),
            Entry::H(j) => format!("{}[{j}]", names[2]),
            Entry::E(i, j) => format!("E[{i}][{j}]"),
            Entry::D => "D".to_string(),
        }
    }
}

impl Model {
    /// Evaluate every entry at `values` (indexed like the plant's parameters). Returns the matrices and
    /// the entries that are not finite (their value in the matrices is what they evaluated to).
    pub(crate) fn eval(&self, values: &[f64]) -> (Lti, Vec<(Entry, f64)>) {
        let (n, m) = (self.n, self.m);
        let mut bad = Vec::new();
        let mut ev = |entry: Entry, x: &Expr| {
            let v = x.eval(values);
            if !v.is_finite() {
                bad.push((entry, v));
            }
            v
        };
        let f = DMatrix::from_fn(n, n, |i, j| ev(Entry::F(i, j), &self.f[i * n + j]));
        let g = DVector::from_fn(n, |i, _| ev(Entry::G(i), &self.g[i]));
        let h = RowDVector::from_fn(n, |_, j| ev(Entry::H(j), &self.h[j]));
        let e = DMatrix::from_fn(n, m, |i, j| ev(Entry::E(i, j), &self.e[i * m + j]));
        let d = ev(Entry::D, &self.d);
        bad.sort_by_key(|(entry, _)| order(*entry, n, m));
        (Lti { f, g, h, e, d }, bad)
    }

    /// The expression of an entry.
    pub(crate) fn expr(&self, entry: Entry) -> &Expr {
        match entry {
            Entry::F(i, j) => &self.f[i * self.n + j],
            Entry::G(i) => &self.g[i],
            Entry::H(j) => &self.h[j],
            Entry::E(i, j) => &self.e[i * self.m + j],
            Entry::D => &self.d,
        }
    }
}

fn order(entry: Entry, n: usize, m: usize) -> usize {
    match entry {
        Entry::F(i, j) => i * n + j,
        Entry::G(i) => n * n + i,
        Entry::H(j) => n * n + n + j,
        Entry::E(i, j) => n * n + 2 * n + i * m + j,
        Entry::D => n * n + 2 * n + n * m,
    }
}
