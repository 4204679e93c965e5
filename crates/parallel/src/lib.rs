//! The parallel model of test-based diagnosis.
//!
//! Stage 2 of the synthesis in Section 2 of Lukoyanov, Kolesov, Gruzlikov, Tolmacheva, "Models of Dynamic
//! Systems in Diagnostic Tasks", Symmetry 14 (2022) 1433, with the normative semantics of
//! `docs/parallel-model.md`: every computational path becomes a chain of linear dynamic links over
//! GF(2); the chains form the periodically non-stationary parallel model, from which complete tests and
//! reference responses are synthesised.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod bitsim;
pub mod chain;
pub mod export;
pub mod fault;
pub mod localise;
pub mod locate;
pub mod minimal;
pub mod pipeline;
pub mod propagate;
pub mod synth;
pub mod verify;
