//! One command, whole system: a hierarchical system description (the levels of the paper: the
//! distributed computing system and its dynamic units), running every level, and the diagnosis report.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod figures;
pub mod html;
pub mod paper;
pub mod run;
pub mod system;
pub mod tables;
