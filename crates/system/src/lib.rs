//! One command, whole system: a hierarchical system description (the levels of the paper: the
//! distributed computing system and its dynamic units), read and checked with every problem at its
//! file, line and key ([`spec`]), and every level run ([`run`]). What the run produced, an
//! [`Outcome`], is rendered by `dyndiag-report`; this crate draws and writes nothing.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod run;
pub mod spec;

pub use run::{Checked, Outcome, UnitOutcome, check_system, run_system};
pub use spec::{SystemError, SystemErrors, SystemSpec};
