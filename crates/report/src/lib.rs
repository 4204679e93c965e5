//! The diagnosis report of a whole-system run ([`dyndiag_system::Outcome`]): one self-contained HTML
//! file and the same report as Markdown. Reading and running a system file is `dyndiag-system`'s.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod figures;
pub mod html;
pub mod paper;
pub mod tables;
