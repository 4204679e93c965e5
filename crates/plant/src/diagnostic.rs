//! Errors that name the file, line, column and key at fault.
//!
//! Reading a plant file checks the whole file and returns every problem found at once (like a compiler)
//! as [`Diagnostics`], each a [`Diagnostic`] that names the key at fault in the file's own terms
//! (`model.F[1][3]`, `faults[0].deviations.Ke`, `banks[1].decision.rule`; array indices are 0-based).
//!
//! [`Location`] is that of `dyndiag-diagnostic`, shared with the graph readers.

use std::fmt;

pub(crate) use dyndiag_diagnostic::LineIndex;
pub use dyndiag_diagnostic::Location;

/// One problem found in a plant file.
///
/// Displayed as `file:line:col: error: key: message` (the location is left out when there is none — only
/// for a file that cannot be read — and the key when the problem is not tied to one, as for TOML syntax
/// errors).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostic {
    /// Where the problem is, when known.
    pub location: Option<Location>,
    /// The key at fault as a path into the file: `noise.sigma`, `model.F[1][3]`,
    /// `faults[0].deviations.Ke` (0-based indices). Empty for syntax errors.
    pub key: String,
    /// What is wrong, in one sentence.
    pub message: String,
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        dyndiag_diagnostic::write_diagnostic(f, self.location.as_ref(), &self.key, &self.message)
    }
}

/// Every problem found in one file, in file order (never empty when returned as an error).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Diagnostics(pub Vec<Diagnostic>);

impl Diagnostics {
    /// The problems, in file order.
    pub fn iter(&self) -> std::slice::Iter<'_, Diagnostic> {
        self.0.iter()
    }

    /// How many problems.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are none (never true for a returned error).
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The first problem reported for exactly this key, if any.
    pub fn for_key(&self, key: &str) -> Option<&Diagnostic> {
        self.0.iter().find(|d| d.key == key)
    }
}

impl<'a> IntoIterator for &'a Diagnostics {
    type Item = &'a Diagnostic;
    type IntoIter = std::slice::Iter<'a, Diagnostic>;
    fn into_iter(self) -> Self::IntoIter {
        self.0.iter()
    }
}

impl fmt::Display for Diagnostics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        dyndiag_diagnostic::write_lines(f, &self.0)
    }
}

impl std::error::Error for Diagnostics {}

/// A number for a message: plain decimals for ordinary magnitudes, scientific notation for very small or
/// very large ones (so that 1e-300 is not printed with 300 zeros).
pub(crate) fn num(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(num(0.5), "0.5");
        assert_eq!(num(-2.0), "-2");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(5e-5), "5e-5");
        assert_eq!(num(1e300), "1e300");
        assert_eq!(num(f64::NAN), "NaN");
    }

    #[test]
    fn display() {
        let d = Diagnostic {
            location: Some(Location {
                file: "p.toml".into(),
                line: 3,
                column: 7,
            }),
            key: "noise.sigma".into(),
            message: "must not be negative".into(),
        };
        assert_eq!(
            d.to_string(),
            "p.toml:3:7: error: noise.sigma: must not be negative"
        );
    }
}
