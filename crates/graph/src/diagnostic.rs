//! Errors that name the file, line, column and item at fault.
//!
//! Every check of a user's file reports a [`Diagnostic`]; a failed load returns all of them at once in a
//! [`Diagnostics`] (like a compiler), so that a person can fix a file in one pass.
//!
//! [`Location`] and [`LineIndex`] are those of `dyndiag-diagnostic`, shared with the plant reader.

use std::fmt;

pub use dyndiag_diagnostic::{LineIndex, Location};

/// What kind of problem a [`Diagnostic`] reports (stable, for programs that react to errors).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DiagnosticKind {
    /// The file is not valid TOML / DOT, or has the wrong shape (missing key, wrong type).
    Syntax,
    /// A name that is not a module of the graph.
    UnknownModule,
    /// A module declared twice in `modules`, or listed twice in `inputs`/`outputs`.
    DuplicateModule,
    /// The same exchange `a -> b` given twice.
    DuplicateEdge,
    /// An exchange from a module to itself.
    SelfLoop,
    /// `inputs` is empty.
    NoInputs,
    /// `outputs` is empty.
    NoOutputs,
    /// A module that lies on no input→output walk.
    ModuleOffWalks,
    /// An exchange that lies on no input→output walk.
    EdgeOffWalks,
    /// A value outside what the format allows (e.g. an edge that is not a pair).
    InvalidValue,
    /// The file cannot be read.
    Io,
}

/// One problem found in a user's file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// What kind of problem.
    pub kind: DiagnosticKind,
    /// Where it is, when known (graphs built in code have no location).
    pub location: Option<Location>,
    /// The item at fault, as the user wrote it (`module "KF"`, `edge ["A", "B"]`, `key inputs`).
    pub item: String,
    /// What is wrong, in one sentence.
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        dyndiag_diagnostic::write_diagnostic(f, self.location.as_ref(), &self.item, &self.message)
    }
}

/// All problems found in one file (never empty when returned as an error).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl Diagnostics {
    /// The problems, in the order they were found (file order where locations exist).
    pub fn iter(&self) -> impl Iterator<Item = &Diagnostic> {
        self.0.iter()
    }
    /// Whether a problem of this kind is among them.
    pub fn has(&self, kind: DiagnosticKind) -> bool {
        self.0.iter().any(|d| d.kind == kind)
    }
}

impl DiagnosticKind {
    /// What problems of this kind are, in the plural (for the count of those not shown).
    pub fn plural(self) -> &'static str {
        match self {
            DiagnosticKind::Syntax => "syntax errors",
            DiagnosticKind::UnknownModule => "unknown modules",
            DiagnosticKind::DuplicateModule => "modules given twice",
            DiagnosticKind::DuplicateEdge => "duplicate edges",
            DiagnosticKind::SelfLoop => "self-loops",
            DiagnosticKind::NoInputs => "missing inputs",
            DiagnosticKind::NoOutputs => "missing outputs",
            DiagnosticKind::ModuleOffWalks => "modules on no input→output walk",
            DiagnosticKind::EdgeOffWalks => "edges on no input→output walk",
            DiagnosticKind::InvalidValue => "invalid values",
            DiagnosticKind::Io => "read errors",
        }
    }
}

/// The most problems of one kind displayed; the others are counted (`… and 99 980 more duplicate
/// edges`). The list itself keeps them all.
pub const MAX_SHOWN_PER_KIND: usize = 20;

impl Diagnostics {
    /// How many problems.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are none (never true for a returned error).
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

/// Every problem, one a line in file order, at most [`MAX_SHOWN_PER_KIND`] of each kind; then, per kind
/// with more, a line counting those not shown.
impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut shown: Vec<(DiagnosticKind, usize)> = Vec::new();
        let mut first = true;
        let mut hidden: Vec<(DiagnosticKind, usize, Option<&Location>)> = Vec::new();
        for d in &self.0 {
            let count = match shown.iter_mut().find(|(k, _)| *k == d.kind) {
                Some((_, c)) => {
                    *c += 1;
                    *c
                }
                None => {
                    shown.push((d.kind, 1));
                    1
                }
            };
            if count > MAX_SHOWN_PER_KIND {
                match hidden.iter_mut().find(|(k, _, _)| *k == d.kind) {
                    Some((_, n, _)) => *n += 1,
                    None => hidden.push((d.kind, 1, d.location.as_ref())),
                }
                continue;
            }
            if !first {
                writeln!(f)?;
            }
            first = false;
            write!(f, "{d}")?;
        }
        for (kind, n, at) in hidden {
            if !first {
                writeln!(f)?;
            }
            first = false;
            if let Some(at) = at {
                write!(f, "{}: ", at.file)?;
            }
            write!(
                f,
                "note: … and {n} more {} (the first {MAX_SHOWN_PER_KIND} are shown; the next at {})",
                kind.plural(),
                at.map_or("an unknown place".to_string(), |l| format!("line {}", l.line))
            )?;
        }
        Ok(())
    }
}

impl std::error::Error for Diagnostics {}
