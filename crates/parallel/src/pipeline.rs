//! The whole synthesis of a parallel model from an information graph, in one call.
//!
//! The command-line tool and the system report both need the same chain of stages: a minimum cover of
//! the graph by computational paths, the parallel model over those paths with its tests, the fault
//! simulation that verifies it, and its export document. [`build`] runs them in that order;
//! [`build_with_progress`] also says when each stage starts; [`build_with_options`] can bound the
//! length of the paths ([`BuildOptions::max_len`]), trading more chains for shorter ones.

use dyndiag_graph::{
    BoundedCover, CoverError, InformationGraph, ModuleId, PathCover, min_path_cover, min_path_cover_bounded,
};

use crate::export::{ModelDoc, to_doc};
use crate::synth::{ParallelModel, SynthError, SynthOptions, synthesize};
use crate::verify::{VerifyReport, verify};

/// A stage of [`build_with_progress`], announced as it starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Stage {
    /// The path cover ([`dyndiag_graph::min_path_cover`], or [`dyndiag_graph::min_path_cover_bounded`]
    /// under a length bound).
    Cover,
    /// The parallel model with its tests and references ([`synthesize`]).
    Synthesis,
    /// The fault simulation of the whole fault class ([`verify`]).
    Verification,
}

/// Everything [`build`] computes for a graph. `C` is the cover the model was built over: a
/// [`PathCover`] for [`build`], a [`Cover`] for [`build_with_options`].
#[derive(Clone, Debug)]
pub struct Built<C = PathCover> {
    /// The set of computational paths, with what proves its size.
    pub cover: C,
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
    over(graph, cover, |c| &c.paths, opts, progress)
}

/// The cover a model of [`build_with_options`] is built over.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Cover {
    /// The minimum cover ([`min_path_cover`]): no length bound asked for.
    Minimum(PathCover),
    /// A cover by paths of at most [`BoundedCover::max_len`] modules ([`min_path_cover_bounded`]).
    Bounded(BoundedCover),
}

impl Cover {
    /// The computational paths, one per chain.
    pub fn paths(&self) -> &[Vec<ModuleId>] {
        match self {
            Cover::Minimum(c) => &c.paths,
            Cover::Bounded(c) => &c.paths,
        }
    }
}

/// Settings of [`build_with_options`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct BuildOptions {
    /// Settings of the synthesis.
    pub synth: SynthOptions,
    /// Most modules a computational path (so links a chain) may have; `None`: the minimum number of
    /// paths whatever their length. A bound gives more, shorter chains: shorter tests and a synthesis
    /// that grows with the square of a chain's links, for more chains in all
    /// (`docs/path-cover.md`, "Bounding the walk length").
    pub max_len: Option<usize>,
}

/// Why [`build_with_options`] failed.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum BuildError {
    /// No cover within the length bound (a bound below 2, or an edge on no path that short).
    #[error(transparent)]
    Cover(#[from] CoverError),
    /// The synthesis failed.
    #[error(transparent)]
    Synth(#[from] SynthError),
}

/// [`build_with_progress`] with [`BuildOptions`]: without `max_len` exactly the same model over the
/// minimum cover ([`Cover::Minimum`]); with it, over [`min_path_cover_bounded`]'s cover
/// ([`Cover::Bounded`], which says its lower bound and whether it is proved minimum).
///
/// # Errors
/// [`BuildError::Cover`] if no cover fits `max_len` (it names the edge and the smallest bound that
/// fits), [`BuildError::Synth`] as [`build`].
///
/// # Complexity
/// As [`build`], with the cover of [`min_path_cover_bounded`] under a bound.
pub fn build_with_options(
    graph: &InformationGraph,
    opts: &BuildOptions,
    progress: &dyn Fn(Stage),
) -> Result<Built<Cover>, BuildError> {
    progress(Stage::Cover);
    let cover = match opts.max_len {
        None => Cover::Minimum(min_path_cover(graph)),
        Some(n) => Cover::Bounded(min_path_cover_bounded(graph, n)?),
    };
    Ok(over(graph, cover, Cover::paths, &opts.synth, progress)?)
}

/// The stages after the cover, over any cover type.
fn over<C>(
    graph: &InformationGraph,
    cover: C,
    paths: impl Fn(&C) -> &[Vec<ModuleId>],
    opts: &SynthOptions,
    progress: &dyn Fn(Stage),
) -> Result<Built<C>, SynthError> {
    progress(Stage::Synthesis);
    let model = synthesize(graph, paths(&cover), opts)?;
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

    #[test]
    fn options_without_a_bound_build_the_same_model() {
        let g = InformationGraph::new(
            &["GNSS", "LOG"],
            &["DSP"],
            &[("GNSS", "KF"), ("LOG", "KF"), ("KF", "DSP"), ("DSP", "KF")],
        )
        .unwrap();
        let opts = BuildOptions::default();
        let b = build_with_options(&g, &opts, &|_| {}).unwrap();
        let plain = build(&g, &opts.synth).unwrap();
        assert_eq!(b.cover, Cover::Minimum(plain.cover));
        assert_eq!(b.doc, plain.doc);
    }

    #[test]
    fn a_bound_gives_more_shorter_chains() {
        let g = dyndiag_graph::generate::complete(5);
        let seen = RefCell::new(Vec::new());
        let opts = BuildOptions {
            max_len: Some(6),
            ..BuildOptions::default()
        };
        let b = build_with_options(&g, &opts, &|s| seen.borrow_mut().push(s)).unwrap();
        assert_eq!(
            seen.into_inner(),
            [Stage::Cover, Stage::Synthesis, Stage::Verification]
        );
        let Cover::Bounded(c) = &b.cover else {
            panic!("a bounded cover")
        };
        assert!(c.paths.len() > 1 && c.paths.iter().all(|p| p.len() <= 6));
        assert_eq!(b.model.chains.len(), c.paths.len());
        for (chain, path) in b.model.chains.iter().zip(&c.paths) {
            assert_eq!(&chain.path, path);
        }
        assert_eq!(b.verification.total().missed, 0);
        let too_short = BuildOptions {
            max_len: Some(3),
            ..BuildOptions::default()
        };
        assert!(matches!(
            build_with_options(&g, &too_short, &|_| {}),
            Err(BuildError::Cover(CoverError::EdgeTooFar { shortest: 4, .. }))
        ));
    }
}
