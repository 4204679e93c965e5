//! The diagnosis report of a whole-system run ([`dyndiag_system::Outcome`]): one self-contained HTML
//! file and the same report as Markdown. Reading and running a system file is `dyndiag-system`'s.
//!
//! The report is built once as a document ([`build()`] gives a [`Report`]: sections, paragraphs,
//! tables, key-value lists, figures, notes) and rendered by two renderers, [`html::render`] and
//! [`markdown::render`], each escaping every text for its format.
//!
//! ```no_run
//! # fn f(outcome: &dyndiag_system::Outcome) {
//! let report = dyndiag_report::build(outcome, &|_| None);
//! let page = dyndiag_report::html::render(&report);
//! let text = dyndiag_report::markdown::render(&report);
//! # }
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod build;
pub mod figures;
pub mod html;
pub mod markdown;
pub mod model;
pub mod paper;
pub mod tables;
pub mod timeline;

pub use build::build;
pub use model::Report;
