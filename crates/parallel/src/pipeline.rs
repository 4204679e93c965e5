//! The whole synthesis of a parallel model from an information graph, in one call.
//!
//! The command-line tool and the system report both need the same chain of stages: a minimum cover of
//! the graph by computational paths, the parallel model over those paths with its tests, the fault
//! simulation that verifies it, and its export document. [`build`] runs them in that order;
//! [`build_with_progress`] also says when each stage starts.

use dyndiag_graph::{InformationGraph, PathCover, min_path_cover};

use crate::export::{ModelDoc, to_doc};
use crate::synth::{ParallelModel, SynthError, SynthOptions, synthesize};
use crate::verify::{VerifyReport, verify};

/// A stage of [`build_with_progress`], announced as it starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stage {
    /// The minimum path cover ([`dyndiag_graph::min_path_cover`]).
    Cover,
    /// The parallel model with its tests and references ([`synthesize`]).
    Synthesis,
    /// The fault simulation of the whole fault class ([`verify`]).
    Verification,
}

/// Everything [`build`] computes for a graph.
#[derive(Clone, Debug)]
pub struct Built {
    /// The minimum set of computational paths, with its certificate.
    pub cover: PathCover,
    /// The parallel model over the paths of `cover`, with its tests.
    pub model: ParallelModel,
    /// The verification of `model` against its tests.
    pub verification: VerifyReport,
    /// The export of `model` and `verification`, recording the synthesis seed.
    pub doc: ModelDoc,
}

/// Cover `graph` by a minimum set of computational paths, synthesise the parallel model over them with
/// `opts`, verify it by fault simulation and export it (the document records `opts.seed`).
///
/// Deterministic: the same graph and options give the same result.
///
/// # Errors
/// Those of [`synthesize`]: link dimensions out of range, or a chain whose links cannot be drawn
/// controllable and observable.
///
/// # Complexity
/// The sum of its stages. The cover is [`min_path_cover`]: O(V² E) in the worst case, measured to grow
/// like E^1.5–E^1.8. Synthesis and verification fault-simulate the whole fault class of every chain,
/// synthesis against `q + opts.candidates` candidate tests and verification against the chosen ones:
/// O(T · ⌈F/64⌉ · L · N · d(d + q)) word operations per chain with F faults and T tests of L periods (see
/// [`crate::synth::synthesize_tests`] and [`verify`]); this dominates for all but the largest graphs. The
/// export is linear in the size of the model.
pub fn build(graph: &InformationGraph, opts: &SynthOptions) -> Result<Built, SynthError> {
    build_with_progress(graph, opts, &|_| {})
}

/// [`build`], calling `progress` as each [`Stage`] starts (for a progress display; the export, which is
/// quick, is not announced).
pub fn build_with_progress(
    graph: &InformationGraph,
    opts: &SynthOptions,
    progress: &dyn Fn(Stage),
) -> Result<Built, SynthError> {
    progress(Stage::Cover);
    let cover = min_path_cover(graph);
    build_over_cover(graph, cover, opts, progress)
}

/// [`build_with_progress`] over a cover already computed (`min_path_cover(graph)`, e.g. to check the
/// chains' sizes before anything else is done); `progress` is told of the later stages.
pub fn build_over_cover(
    graph: &InformationGraph,
    cover: PathCover,
    opts: &SynthOptions,
    progress: &dyn Fn(Stage),
) -> Result<Built, SynthError> {
    progress(Stage::Synthesis);
    let model = synthesize(graph, &cover.paths, opts)?;
    progress(Stage::Verification);
    let verification = verify(&model);
    let doc = to_doc(&model, &verification, Some(opts.seed));
    Ok(Built {
        cover,
        model,
        verification,
        doc,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::cell::RefCell;

    #[test]
    fn stages_in_order_and_same_as_by_hand() {
        let g = InformationGraph::new(
            &["GNSS", "LOG"],
            &["DSP"],
            &[("GNSS", "KF"), ("LOG", "KF"), ("KF", "DSP")],
        )
        .unwrap();
        let opts = SynthOptions::default();
        let seen = RefCell::new(Vec::new());
        let b = build_with_progress(&g, &opts, &|s| seen.borrow_mut().push(s)).unwrap();
        assert_eq!(
            seen.into_inner(),
            [Stage::Cover, Stage::Synthesis, Stage::Verification]
        );
        let cover = min_path_cover(&g);
        let model = synthesize(&g, &cover.paths, &opts).unwrap();
        let verification = verify(&model);
        assert_eq!(b.cover.paths, cover.paths);
        assert_eq!(b.verification, verification);
        assert_eq!(b.doc, to_doc(&model, &verification, Some(opts.seed)));
        assert_eq!(build(&g, &opts).unwrap().doc, b.doc);
    }
}
