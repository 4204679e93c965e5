//! The model ẋ = F(Θ) x + G(Θ) u + E(Θ) w, y = H x + D u + v (p inputs u, q outputs y), compiled
//! once, evaluated at any parameters.

use nalgebra::{DMatrix, DVector, RowDVector};

use crate::expr::Expr;

/// The matrices of the model at one set of parameter values.
#[derive(Clone, Debug, PartialEq)]
pub struct Lti {
    /// Dynamics, n × n.
    pub f: DMatrix<f64>,
    /// Input matrix, n × p: input j enters through column j.
    pub g: DMatrix<f64>,
    /// Output matrix, q × n: output i is row i times the state.
    pub h: DMatrix<f64>,
    /// Disturbance input, n × m: channel j enters through column j.
    pub e: DMatrix<f64>,
    /// Direct feed-through of the inputs to the outputs, q × p: y = H x + D u + v (zero when the file
    /// gives none).
    pub d: DMatrix<f64>,
}

impl Lti {
    /// The number p of inputs (columns of G).
    pub fn p(&self) -> usize {
        self.g.ncols()
    }

    /// The number q of outputs (rows of H).
    pub fn q(&self) -> usize {
        self.h.nrows()
    }

    /// Column 0 of G: the input column of a plant with one input (zeros when G has no column).
    pub fn g_col(&self) -> DVector<f64> {
        if self.g.ncols() == 0 {
            return DVector::zeros(self.g.nrows());
        }
        self.g.column(0).into_owned()
    }

    /// Row 0 of H: the output row of a plant with one output (zeros when H has no row).
    pub fn h_row(&self) -> RowDVector<f64> {
        if self.h.nrows() == 0 {
            return RowDVector::zeros(self.h.ncols());
        }
        self.h.row(0).into_owned()
    }

    /// Entry (0, 0) of D: the feed-through of a plant with one input and one output (0 when D is
    /// empty).
    pub fn d00(&self) -> f64 {
        self.d.get((0, 0)).copied().unwrap_or(0.0)
    }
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
    /// A plant the caller cannot handle yet (several inputs or outputs, an additive fault kind it
    /// cannot simulate); the message says what, naming the plant file.
    #[error("{0}")]
    Unsupported(String),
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
    /// Inputs (columns of G).
    pub(crate) p: usize,
    /// Outputs (rows of H).
    pub(crate) q: usize,
    pub(crate) f: Vec<Expr>,
    /// n × p.
    pub(crate) g: Vec<Expr>,
    /// q × n.
    pub(crate) h: Vec<Expr>,
    pub(crate) e: Vec<Expr>,
    /// The feed-through D, q × p (constants 0 when the file gives none).
    pub(crate) d: Vec<Expr>,
    /// The names the file gives the matrices: `["F", "G", "H"]` or `["A", "B", "C"]` (either
    /// spelling per matrix), for messages.
    pub(crate) names: [&'static str; 3],
    /// How the file wrote G, H and D, for the names of their entries in messages.
    pub(crate) forms: Forms,
    /// The sample time of a discrete-time model (`None`: continuous).
    pub(crate) dt: Option<f64>,
}

/// How the file wrote G, H and D: as a flat list (G, H) or a scalar (D), which name their entries
/// `G[i]`, `H[j]`, `D`, or as matrices (`B[i][j]`, `C[i][j]`, `D[i][j]`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(crate) struct Forms {
    pub(crate) g_flat: bool,
    pub(crate) h_flat: bool,
    pub(crate) d_scalar: bool,
}

/// Which matrix an entry belongs to, and where: (matrix, row, column).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Entry {
    F(usize, usize),
    G(usize, usize),
    H(usize, usize),
    E(usize, usize),
    D(usize, usize),
}

impl Entry {
    /// `F[1][3]`, `G[3]`, `B[3][1]`, ... as the file names the matrices (`names`: the spelling of F,
    /// G, H, see [`Model::names`]) and writes them (`forms`: a flat G or H names its entries with
    /// one index, a scalar D is `D`).
    pub(crate) fn name(self, names: [&str; 3], forms: Forms) -> String {
        match self {
            Entry::F(i, j) => format!("{}[{i}][{j}]", names[0]),
            Entry::G(i, _) if forms.g_flat => format!("{}[{i}]", names[1]),
            Entry::G(i, j) => format!("{}[{i}][{j}]", names[1]),
            Entry::H(_, j) if forms.h_flat => format!("{}[{j}]", names[2]),
            Entry::H(i, j) => format!("{}[{i}][{j}]", names[2]),
            Entry::E(i, j) => format!("E[{i}][{j}]"),
            Entry::D(..) if forms.d_scalar => "D".to_string(),
            Entry::D(i, j) => format!("D[{i}][{j}]"),
        }
    }
}

impl Model {
    /// Evaluate every entry at `values` (indexed like the plant's parameters). Returns the matrices and
    /// the entries that are not finite (their value in the matrices is what they evaluated to).
    pub(crate) fn eval(&self, values: &[f64]) -> (Lti, Vec<(Entry, f64)>) {
        let (n, m, p, q) = (self.n, self.m, self.p, self.q);
        let mut bad = Vec::new();
        let mut ev = |entry: Entry, x: &Expr| {
            let v = x.eval(values);
            if !v.is_finite() {
                bad.push((entry, v));
            }
            v
        };
        let f = DMatrix::from_fn(n, n, |i, j| ev(Entry::F(i, j), &self.f[i * n + j]));
        let g = DMatrix::from_fn(n, p, |i, j| ev(Entry::G(i, j), &self.g[i * p + j]));
        let h = DMatrix::from_fn(q, n, |i, j| ev(Entry::H(i, j), &self.h[i * n + j]));
        let e = DMatrix::from_fn(n, m, |i, j| ev(Entry::E(i, j), &self.e[i * m + j]));
        let d = DMatrix::from_fn(q, p, |i, j| ev(Entry::D(i, j), &self.d[i * p + j]));
        bad.sort_by_key(|(entry, _)| self.order(*entry));
        (Lti { f, g, h, e, d }, bad)
    }

    /// The expression of an entry.
    pub(crate) fn expr(&self, entry: Entry) -> &Expr {
        match entry {
            Entry::F(i, j) => &self.f[i * self.n + j],
            Entry::G(i, j) => &self.g[i * self.p + j],
            Entry::H(i, j) => &self.h[i * self.n + j],
            Entry::E(i, j) => &self.e[i * self.m + j],
            Entry::D(i, j) => &self.d[i * self.p + j],
        }
    }

    /// The position of an entry in the order F, G, H, E, D (each row-major): the order in which
    /// problems with entries are reported.
    fn order(&self, entry: Entry) -> usize {
        let (n, m, p, q) = (self.n, self.m, self.p, self.q);
        match entry {
            Entry::F(i, j) => i * n + j,
            Entry::G(i, j) => n * n + i * p + j,
            Entry::H(i, j) => n * n + n * p + i * n + j,
            Entry::E(i, j) => n * n + n * p + q * n + i * m + j,
            Entry::D(i, j) => n * n + n * p + q * n + n * m + i * p + j,
        }
    }
}
