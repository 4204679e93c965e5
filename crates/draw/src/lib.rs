//! The drawing layer of dyndiag: self-contained SVG, written in pure Rust with no external tools.
//!
//! The primitives every drawing shares, kept once so that the drawings cannot drift apart:
//!
//! - [`text`]: XML escaping ([`xml_escape`], [`xml_escape_line`]), numbers for attributes
//!   ([`num`]) and labels, text-width estimates, labels cut or wrapped to fit;
//! - [`svg`]: font stacks, the document's root element and an element writer;
//! - [`palette`]: the colours of computational paths ([`path_colors`]) and of charts.
//!
//! The charts, built on them (plain SVG 1.1, presentation attributes, system fonts; a pure function
//! of their input):
//!
//! - [`figure`]: the paper's Figure 3, the probability of a wrong decision versus the fault size,
//!   one line per bank and disturbance level ([`figure3_svg`]);
//! - [`compare`]: every bank side by side, one panel per disturbance level on a log scale
//!   ([`banks_svg`]);
//! - [`run_plot`]: one simulated run, the measured outputs with the banks' envelopes and residuals
//!   and every bank's decisions over time ([`run_svg`], `dyndiag simulate --svg`).
//!
//! Their inputs are plain data (this crate depends on no other part of dyndiag): the cells of a
//! campaign become [`figure::Point`]s, a bank's traced run a [`run_plot::PlotBank`]. The drawing
//! of information graphs with their computational paths (the paper's Figure 2) is
//! `dyndiag-render`, built on the same primitives.
//!
//! ```
//! use dyndiag_draw::svg::{Element, Root, SANS};
//! let mut s = String::new();
//! Root::new(120.0, 40.0, SANS).write(&mut s);
//! Element::new(&mut s, "text").num("x", 10.0).num("y", 25.0).text("A & B");
//! s.push_str("</svg>");
//! assert!(s.contains(">A &amp; B</text>"));
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod chart;
pub mod compare;
pub mod figure;
pub mod palette;
pub mod run_plot;
pub mod svg;
pub mod text;

pub use compare::{CompareOptions, banks_svg};
pub use figure::{FigureOptions, Point, figure3_svg, paper_points};
pub use palette::{path_color, path_colors};
pub use run_plot::{PlotBank, RunPlot, run_svg};
pub use text::{num, xml_escape, xml_escape_line};
