//! The canonical example systems, kept once and reused by tests, benchmarks, documentation and the demo.
//!
//! The files live under `examples/` at the root of the repository (so that users can read and copy
//! them); this crate embeds their text and parses it.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use dyndiag_graph::InformationGraph;

/// A built-in example file: its path relative to the repository root and its text.
#[derive(Clone, Copy, Debug)]
pub struct ExampleFile {
    /// Path relative to the repository root, used as the file name in messages.
    pub path: &'static str,
    /// The file's text.
    pub text: &'static str,
}

/// The AUV navigation system's software graph (a reconstruction of the paper's Figure 2).
pub const AUV_SOFTWARE: ExampleFile = ExampleFile {
    path: "examples/auv/software.toml",
    text: include_str!("../../../examples/auv/software.toml"),
};

/// The AUV navigation system as levels of diagnosis (refers to `software.toml` and `gravimeter.toml`).
pub const AUV_SYSTEM: ExampleFile = ExampleFile {
    path: "examples/auv/system.toml",
    text: include_str!("../../../examples/auv/system.toml"),
};

/// The built-in example files by the name a system file uses for them.
pub fn builtin(name: &str) -> Option<ExampleFile> {
    [AUV_SOFTWARE, GRAVIMETER, GRAVIMETER_PAPER, AUV_SYSTEM]
        .into_iter()
        .find(|f| f.path.rsplit('/').next() == Some(name) || f.path == name)
}

/// The gravimeter platform tracking system (the paper's dynamic unit, Section 3.2), a plant file.
pub const GRAVIMETER: ExampleFile = ExampleFile {
    path: "examples/auv/gravimeter.toml",
    text: include_str!("../../../examples/auv/gravimeter.toml"),
};

/// The gravimeter platform in the regime of the paper's Figure 3: rougher sea, a larger test signal,
/// heave harmonics known to the observers as amplitude and phase intervals, and a Luenberger bank given
/// the same knowledge as the counter-check (a plant file; `docs/evaluation.md`).
pub const GRAVIMETER_PAPER: ExampleFile = ExampleFile {
    path: "examples/auv/gravimeter-paper.toml",
    text: include_str!("../../../examples/auv/gravimeter-paper.toml"),
};

/// The AUV navigation software's information graph, parsed.
///
/// ```
/// let g = dyndiag_examples::auv_software();
/// assert!(g.module_count() > 20);
/// ```
pub fn auv_software() -> InformationGraph {
    dyndiag_graph::parse_toml(AUV_SOFTWARE.path, AUV_SOFTWARE.text)
        .expect("the built-in AUV software graph is valid (checked by the crate's tests)")
}

#[cfg(test)]
mod tests {
    #[test]
    fn auv_software_parses() {
        let g = super::auv_software();
        assert_eq!(g.inputs().len(), 6);
        assert_eq!(g.outputs().len(), 2);
    }
}
