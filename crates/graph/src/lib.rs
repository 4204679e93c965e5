//! Information graphs of distributed software and minimum sets of computational paths covering them.
//!
//! The first stage of test-based diagnosis (Section 2 of Lukoyanov, Kolesov, Gruzlikov, Tolmacheva,
//! "Models of Dynamic Systems in Diagnostic Tasks", Symmetry 14 (2022) 1433): the software of a distributed
//! computing system is a directed graph of modules and their data exchanges; the structure of the
//! parallel model is a set of computational paths (input→output walks) that covers every exchange.
//!
//! - [`InformationGraph`]: a validated graph (every module and edge on some input→output walk).
//! - [`parse_toml`], [`parse_dot_graph`], [`load`]: the native TOML format and a DOT subset, with errors
//!   that name the file, line and item ([`Diagnostics`]).
//! - [`min_path_cover`]: a minimum edge-covering set of walks with a certificate of minimality.
//! - [`min_path_cover_bounded`]: an edge-covering set of walks of at most a given number of modules,
//!   with a proven lower bound on their number.
//! - [`generate`]: reproducible synthetic graphs for tests and benchmarks.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod bounded;
pub mod cover;
pub mod diagnostic;
pub mod dot;
pub mod export;
mod flow;
pub mod format_dot;
pub mod format_toml;
pub mod generate;
pub mod graph;
mod mincost;
pub mod scc;

pub use bounded::{BoundedCover, CoverError, WalkDistances, min_path_cover_bounded};
pub use cover::{PathCover, min_path_cover};
pub use diagnostic::{Diagnostic, DiagnosticKind, Diagnostics, Location};
pub use format_dot::parse_dot_graph;
pub use format_toml::parse_toml;
pub use graph::{EdgeId, GraphSpec, InformationGraph, ModuleId};

use std::path::Path;

/// Read an information graph from a file: DOT if the name ends in `.dot` or `.gv`, TOML otherwise.
///
/// Errors (unreadable file, not UTF-8, syntax, validation) name the file and, where there is one, the
/// line, column and item.
pub fn load(path: &Path) -> Result<InformationGraph, Diagnostics> {
    let file = path.display().to_string();
    let text = read_text(path)?;
    let is_dot = matches!(
        path.extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .as_deref(),
        Some("dot" | "gv")
    );
    if is_dot {
        parse_dot_graph(&file, &text)
    } else {
        parse_toml(&file, &text)
    }
}

/// Read a file as UTF-8 text, with errors that name the file (and the position of a bad byte).
pub fn read_text(path: &Path) -> Result<String, Diagnostics> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| {
        Diagnostics(vec![Diagnostic {
            kind: DiagnosticKind::Io,
            location: None,
            item: format!("file {file}"),
            message: format!("cannot read: {e}"),
        }])
    })?;
    String::from_utf8(bytes).map_err(|e| {
        let good = e.utf8_error().valid_up_to();
        let text = String::from_utf8_lossy(&e.as_bytes()[..good]).into_owned();
        let loc = diagnostic::LineIndex::new(&file, &text).location(good);
        Diagnostics(vec![Diagnostic {
            kind: DiagnosticKind::Syntax,
            location: Some(loc),
            item: String::new(),
            message: "the file is not valid UTF-8 text".into(),
        }])
    })
}
