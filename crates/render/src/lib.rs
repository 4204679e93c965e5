//! Drawings of information graphs with their computational paths, each path in its own colour (the
//! paper's Figure 2: "computational flows/paths ... are highlighted in different colors").
//!
//! - [`graph_svg`]: a self-contained SVG document, laid out here in pure Rust (no external tools):
//!   modules as boxes (inputs and outputs marked), exchanges as arrows, and on every exchange one thin
//!   coloured stroke per path that traverses it, side by side, with a legend of the paths.
//! - [`graph_dot`]: Graphviz DOT text with the same colouring (for users who have Graphviz), which
//!   `dyndiag_graph::parse_dot_graph` reads back as the same graph.
//! - [`layout()`]: the layered layout behind the SVG, with every box and curve, for callers that draw
//!   in some other way (and for checking geometry).
//! - [`path_colors`]: the palette (from `dyndiag-draw`, which holds the SVG primitives every
//!   drawing of dyndiag shares: escaping, numbers, text widths, colours).
//!
//! ```
//! use dyndiag_graph::{InformationGraph, min_path_cover};
//! use dyndiag_render::{RenderOptions, graph_dot, graph_svg};
//!
//! let g = InformationGraph::new(&["GNSS", "LOG"], &["DSP"], &[("GNSS", "KF"), ("LOG", "KF"), ("KF", "DSP")])
//!     .unwrap();
//! let cover = min_path_cover(&g);
//! let svg = graph_svg(&g, &cover.paths, &RenderOptions::default());
//! assert!(svg.starts_with("<svg") && svg.contains(">KF</text>"));
//! let dot = graph_dot(&g, &cover.paths);
//! assert_eq!(dyndiag_graph::parse_dot_graph("g.dot", &dot).unwrap().edges(), g.edges());
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod dot;
pub mod geom;
pub mod layout;
mod svg;

pub use dot::graph_dot;
/// The palette and the escaping of the drawings, from `dyndiag-draw` (kept here for the callers
/// that name them through this crate).
pub use dyndiag_draw::{path_color, path_colors, xml_escape};
pub use geom::{Cubic, Point, Rect};
pub use layout::{EdgeRoute, Layout, NodeBox, layout};
pub use svg::graph_svg;

/// The direction of the flow from inputs to outputs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Direction {
    /// Inputs on the left, outputs on the right (the default; suits data flow and wide screens).
    #[default]
    LeftToRight,
    /// Inputs at the top, outputs at the bottom (suits tall pages).
    TopToBottom,
}

/// Options of [`graph_svg`] and [`layout()`].
///
/// ```
/// let opts = dyndiag_render::RenderOptions { width_hint: Some(800.0), ..Default::default() };
/// assert!(opts.show_labels && opts.legend);
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct RenderOptions {
    /// The title drawn at the top. `None`: the graph's own title, if it has one; `Some("")`: no title.
    pub title: Option<String>,
    /// Show modules' long names (labels) as tooltips (SVG `<title>` of each box). Default `true`.
    pub show_labels: bool,
    /// Displayed width in pixels (the `width` attribute; the height follows the aspect ratio, the
    /// `viewBox` is unchanged). `None`: natural size, one unit per pixel.
    pub width_hint: Option<f64>,
    /// Flow direction. Default [`Direction::LeftToRight`].
    pub direction: Direction,
    /// Font size of module names, in pixels; the rest of the drawing scales with it. Default 13.
    pub font_size: f64,
    /// Draw the legend (kinds of modules, paths with colour and length). Default `true`.
    pub legend: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            title: None,
            show_labels: true,
            width_hint: None,
            direction: Direction::LeftToRight,
            font_size: 13.0,
            legend: true,
        }
    }
}
