//! The drawing layer of dyndiag: self-contained SVG, written in pure Rust with no external tools.
//!
//! The primitives every drawing shares, kept once so that the drawings cannot drift apart:
//!
//! - [`text`]: XML escaping ([`xml_escape`], [`xml_escape_line`]), numbers for attributes
//!   ([`num`]) and labels, text-width estimates, labels cut or wrapped to fit;
//! - [`svg`]: font stacks, the document's root element and an element writer;
//! - [`palette`]: the colours of computational paths ([`path_colors`]) and of charts.
//!
//! The drawing of information graphs with their computational paths (the paper's Figure 2) is
//! `dyndiag-render`, built on these.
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

pub mod palette;
pub mod svg;
pub mod text;

pub use palette::{path_color, path_colors};
pub use text::{num, xml_escape, xml_escape_line};
