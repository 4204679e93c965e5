//! The SVG document.

use std::fmt::Write;

use dyndiag_draw::path_colors;
use dyndiag_draw::svg::{Element, Escape, MONO, Root, SANS, title as title_element};
use dyndiag_draw::text::{num, sans_width_uniform as sans_width, xml_escape};
use dyndiag_graph::{InformationGraph, ModuleId};

use crate::RenderOptions;
use crate::geom::{Cubic, Point};
use crate::layout::{Layout, layout};

/// Colours of the module kinds: (fill, border).
const INTERNAL: (&str, &str) = ("#ffffff", "#5f5f5f");
const INPUT: (&str, &str) = ("#e3eefb", "#2a64a8");
const OUTPUT: (&str, &str) = ("#fdecd9", "#b35a10");
const BOTH: (&str, &str) = ("#e8f4e0", "#3f7a22");
/// Ribbon behind the strokes of an edge, line of an edge on no path, arrowheads.
const RIBBON: &str = "#e2e2e2";
const BARE: &str = "#9a9a9a";
const ARROW: &str = "#4d4d4d";

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Internal,
    Input,
    Output,
    Both,
}

fn kind(g: &InformationGraph, m: ModuleId) -> Kind {
    match (g.is_input(m), g.is_output(m)) {
        (true, true) => Kind::Both,
        (true, false) => Kind::Input,
        (false, true) => Kind::Output,
        (false, false) => Kind::Internal,
    }
}

impl Kind {
    fn colours(self) -> (&'static str, &'static str) {
        match self {
            Kind::Internal => INTERNAL,
            Kind::Input => INPUT,
            Kind::Output => OUTPUT,
            Kind::Both => BOTH,
        }
    }
    fn class(self) -> &'static str {
        match self {
            Kind::Internal => "node",
            Kind::Input => "node input",
            Kind::Output => "node output",
            Kind::Both => "node input output",
        }
    }
    fn role(self) -> &'static str {
        match self {
            Kind::Internal => "module",
            Kind::Input => "input",
            Kind::Output => "output",
            Kind::Both => "input and output",
        }
    }
}

/// Draw `g` with `paths` (walks of module ids, as from [`dyndiag_graph::min_path_cover`]) as a
/// self-contained SVG document.
///
/// The drawing is the [`layout`] of the graph: modules as rounded boxes with their names (inputs as
/// blue pill-shaped boxes, outputs as orange double-bordered boxes, both kinds explained in the
/// legend; long names as tooltips), exchanges as arrows, each drawn as a grey ribbon carrying one
/// thin stroke per path that traverses it, in the path's colour ([`crate::path_colors`]); an exchange
/// on no path is a plain grey line. Edges that close a cycle run backwards against the flow. A legend
/// lists the paths (number from 1, colour, length in modules; the modules as a tooltip), and the title
/// is drawn at the top.
///
/// The document is valid XML (all text escaped), has `viewBox`, `width` and `height`, uses only inline
/// attributes and one `<style>` element, and refers to nothing outside itself, so it can be saved as a
/// `.svg` file or inlined in HTML. Element classes: `node` (with `input`/`output`), `edge`, `path`
/// (one group per path, holding its strokes, each of class `stroke`), `legend`. Marker ids start with
/// `dd-arrow-` and depend only on the marker's size, so several drawings can share a page.
/// The [`layout`] coordinates appear shifted down by the title's height, and right by half the
/// amount the title or legend is wider than the graph. Deterministic: the same input gives the same
/// string.
///
/// Complexity: that of [`layout`], plus output linear in its size.
pub fn graph_svg(g: &InformationGraph, paths: &[Vec<ModuleId>], opts: &RenderOptions) -> String {
    let lay = layout(g, paths, opts);
    let fs = lay.font_size;
    let colours = path_colors(paths.len());
    let margin = fs * 1.2;
    let title = match &opts.title {
        Some(t) => Some(t.as_str()),
        None => g.title(),
    }
    .filter(|t| !t.is_empty());
    let title_h = if title.is_some() { fs * 2.8 } else { 0.0 };
    let title_w = title.map_or(0.0, |t| sans_width(t, fs * 1.3) * 1.05 + 2.0 * margin);

    let mut width = lay.width.max(title_w);
    let legend = if opts.legend {
        Some(Legend::new(g, paths, &lay, width, margin))
    } else {
        None
    };
    if let Some(l) = &legend {
        width = width.max(l.min_width);
    }
    let height = title_h + lay.height + legend.as_ref().map_or(0.0, |l| l.height);
    let (shown_w, shown_h) = match opts.width_hint {
        Some(w) if w.is_finite() && w > 0.0 => (w, height * w / width),
        _ => (width, height),
    };

    let mut s = String::with_capacity(4096 + 600 * lay.edges.len());
    Root {
        view: (width, height),
        size: Some((shown_w, shown_h)),
        version: true,
        font_family: SANS,
        aria_label: title,
    }
    .write(&mut s);
    s.push('\n');
    if let Some(t) = title {
        title_element(&mut s, t, Escape::Exact);
        s.push('\n');
    }
    let stroke_w = lay.stroke_spacing * 0.8;
    let _ = writeln!(
        s,
        "<style>.path:hover .stroke{{stroke-width:{}px}}.node:hover rect{{stroke-width:2.4px}}\
         .edge:hover .ribbon{{stroke:#c4c4c4}}</style>",
        num(stroke_w * 1.9)
    );

    // Arrowheads, one marker per bundle size.
    let mut sizes: Vec<usize> = lay.edges.iter().map(|r| r.paths.len()).collect();
    sizes.sort_unstable();
    sizes.dedup();
    s.push_str("<defs>\n");
    let marker_id = |k: usize| format!("dd-arrow-{k}-{}", num(fs).replace('.', "_"));
    for &k in &sizes {
        let r = lay
            .edges
            .iter()
            .find(|r| r.paths.len() == k)
            .expect("a size in use");
        let len = r.arrow_length;
        let half = (fs * 0.32).max(r.width / 2.0 + fs * 0.12);
        let _ = writeln!(
            s,
            "<marker id=\"{}\" markerUnits=\"userSpaceOnUse\" markerWidth=\"{}\" markerHeight=\"{}\" \
             refX=\"0\" refY=\"{}\" orient=\"auto\" overflow=\"visible\">\
             <path d=\"M0,0L{},{}L0,{}z\" fill=\"{ARROW}\"/></marker>",
            marker_id(k),
            num(len),
            num(2.0 * half),
            num(half),
            num(len),
            num(half),
            num(2.0 * half)
        );
    }
    s.push_str("</defs>\n");
    Element::new(&mut s, "rect")
        .num("width", width)
        .num("height", height)
        .attr("fill", "#ffffff")
        .close();
    s.push('\n');
    if let Some(t) = title {
        Element::new(&mut s, "text")
            .attr("class", "title")
            .num("x", margin)
            .num("y", margin + fs * 1.0)
            .num("font-size", fs * 1.3)
            .attr("font-weight", "bold")
            .attr("fill", "#222")
            .text(t);
        s.push('\n');
    }
    let dx = (width - lay.width) / 2.0;
    let _ = writeln!(s, "<g transform=\"translate({} {})\">", num(dx), num(title_h));

    // Edges: a ribbon (or a bare line) with the arrowhead.
    s.push_str("<g class=\"edges\" fill=\"none\">\n");
    for r in &lay.edges {
        let (a, b) = (g.name(r.from), g.name(r.to));
        let on = if r.paths.is_empty() {
            "on no path".to_string()
        } else {
            let list: Vec<String> = r.paths.iter().map(|p| p.to_string()).collect();
            format!(
                "{} {}",
                if r.paths.len() == 1 { "path" } else { "paths" },
                list.join(", ")
            )
        };
        let cycle = if r.reversed { "; closes a cycle" } else { "" };
        let (colour, w) = if r.paths.is_empty() {
            (BARE, fs * 0.12)
        } else {
            (RIBBON, r.width + fs * 0.15)
        };
        let _ = writeln!(
            s,
            "<g class=\"edge\"><title>{} → {} ({on}{cycle})</title><path class=\"ribbon\" d=\"{}\" \
             stroke=\"{colour}\" stroke-width=\"{}\" marker-end=\"url(#{})\"/></g>",
            xml_escape(a),
            xml_escape(b),
            path_d(&r.centre),
            num(w),
            marker_id(r.paths.len())
        );
    }
    s.push_str("</g>\n");

    // Paths: one group per path with one stroke per edge it traverses.
    let mut strokes: Vec<Vec<&Vec<Cubic>>> = vec![Vec::new(); paths.len()];
    for r in &lay.edges {
        for (j, &p) in r.paths.iter().enumerate() {
            strokes[p].push(&r.strokes[j]);
        }
    }
    let _ = writeln!(
        s,
        "<g class=\"paths\" fill=\"none\" stroke-width=\"{}\" stroke-linecap=\"butt\">",
        num(stroke_w)
    );
    for (i, list) in strokes.iter().enumerate() {
        if list.is_empty() {
            continue;
        }
        let _ = write!(
            s,
            "<g class=\"path\" stroke=\"{}\"><title>{}</title>",
            colours[i],
            xml_escape(&describe_path(g, i, &paths[i]))
        );
        for c in list {
            let _ = write!(s, "<path class=\"stroke\" d=\"{}\"/>", path_d(c));
        }
        s.push_str("</g>\n");
    }
    s.push_str("</g>\n");

    // Modules.
    let _ = writeln!(
        s,
        "<g class=\"nodes\" font-family=\"{MONO}\" font-size=\"{}\">",
        num(fs)
    );
    for nb in &lay.nodes {
        let m = nb.module;
        let k = kind(g, m);
        let (fill, stroke) = k.colours();
        let r = nb.rect;
        let tip = match (opts.show_labels, g.label(m)) {
            (true, Some(l)) => format!("{} ({}): {l}", g.name(m), k.role()),
            _ => format!("{} ({})", g.name(m), k.role()),
        };
        Element::new(&mut s, "g").attr("class", k.class()).open();
        title_element(&mut s, &tip, Escape::Exact);
        s.push_str(&node_shape(k, r.x, r.y, r.width, r.height, fill, stroke, fs));
        let c = r.center();
        Element::new(&mut s, "text")
            .num("x", c.x)
            .num("y", c.y + fs * 0.35)
            .attr("text-anchor", "middle")
            .attr("fill", "#1a1a1a")
            .text(g.name(m));
        s.push_str("</g>\n");
    }
    s.push_str("</g>\n</g>\n");

    if let Some(l) = legend {
        l.write(&mut s, title_h + lay.height, width, &colours, stroke_w, fs);
    }
    s.push_str("</svg>\n");
    s
}

/// The outline of a module box of kind `k`.
#[allow(clippy::too_many_arguments)]
fn node_shape(k: Kind, x: f64, y: f64, w: f64, h: f64, fill: &str, stroke: &str, fs: f64) -> String {
    let rx = match k {
        Kind::Input | Kind::Both => (h.min(w) / 2.0).min(fs * 1.1),
        _ => fs * 0.35,
    };
    let mut s = format!(
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" rx=\"{}\" fill=\"{fill}\" stroke=\"{stroke}\" \
         stroke-width=\"{}\"/>",
        num(x),
        num(y),
        num(w),
        num(h),
        num(rx),
        if k == Kind::Internal { "1.2" } else { "1.6" }
    );
    if matches!(k, Kind::Output | Kind::Both) {
        let inset = 3.0;
        let _ = write!(
            s,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" rx=\"{}\" fill=\"none\" stroke=\"{stroke}\" \
             stroke-width=\"1\"/>",
            num(x + inset),
            num(y + inset),
            num((w - 2.0 * inset).max(0.0)),
            num((h - 2.0 * inset).max(0.0)),
            num((rx - inset).max(0.0))
        );
    }
    s
}

/// SVG path data of a chain of cubics.
fn path_d(curve: &[Cubic]) -> String {
    let mut d = String::with_capacity(16 + curve.len() * 48);
    let p = |d: &mut String, q: Point| {
        let _ = write!(d, "{},{}", num(q.x), num(q.y));
    };
    if let Some(first) = curve.first() {
        d.push('M');
        p(&mut d, first[0]);
    }
    for c in curve {
        d.push('C');
        p(&mut d, c[1]);
        d.push(' ');
        p(&mut d, c[2]);
        d.push(' ');
        p(&mut d, c[3]);
    }
    d
}

fn describe_path(g: &InformationGraph, i: usize, path: &[ModuleId]) -> String {
    let names: Vec<&str> = path
        .iter()
        .map(|&m| if m < g.module_count() { g.name(m) } else { "?" })
        .collect();
    format!("path {} ({} modules): {}", i, path.len(), names.join(" → "))
}

/// The legend: module kinds, then a grid of paths.
struct Legend {
    kinds: Vec<(LegendMark, String)>,
    entries: Vec<(String, String)>,
    columns: usize,
    column_w: f64,
    height: f64,
    min_width: f64,
    font: f64,
    margin: f64,
}

#[derive(Clone, Copy)]
enum LegendMark {
    Node(Kind),
    Bare,
    Back,
}

impl Legend {
    fn new(g: &InformationGraph, paths: &[Vec<ModuleId>], lay: &Layout, width: f64, margin: f64) -> Self {
        let font = lay.font_size * 0.92;
        let mut kinds = Vec::new();
        let present = |k: Kind| (0..g.module_count()).any(|m| kind(g, m) == k);
        for (k, text) in [
            (Kind::Input, "input module (receives external data)"),
            (Kind::Internal, "module"),
            (Kind::Output, "output module (results leave the system)"),
            (Kind::Both, "input and output module"),
        ] {
            if k != Kind::Both || present(k) {
                kinds.push((LegendMark::Node(k), text.to_string()));
            }
        }
        if lay.edges.iter().any(|r| r.paths.is_empty()) {
            kinds.push((LegendMark::Bare, "exchange on no path".to_string()));
        }
        if lay.edges.iter().any(|r| r.reversed) {
            kinds.push((
                LegendMark::Back,
                "arrows against the flow close feedback loops".to_string(),
            ));
        }
        let entries: Vec<(String, String)> = paths
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let len = p.len();
                let text = format!("{}: {len} module{}", i, if len == 1 { "" } else { "s" });
                (text, describe_path(g, i, p))
            })
            .collect();
        let column_w = entries
            .iter()
            .map(|(t, _)| sans_width(t, font))
            .fold(0.0, f64::max)
            + font * 4.5;
        let usable = (width - 2.0 * margin).max(column_w);
        let columns = ((usable / column_w).floor() as usize).clamp(1, entries.len().max(1));
        let rows = entries.len().div_ceil(columns);
        let kind_rows = Self::kind_rows(&kinds, usable, font).len();
        let height = font * 1.6 * kind_rows as f64
            + if entries.is_empty() {
                0.0
            } else {
                font * 2.4 + font * 1.6 * rows as f64
            }
            + margin;
        let heading_w = sans_width("Computational paths (0000)", font * 1.05);
        let kinds_w = kinds
            .iter()
            .map(|(_, t)| Self::kind_item_w(t, font))
            .fold(0.0, f64::max);
        Legend {
            kinds,
            entries,
            columns,
            column_w,
            height: height + font * 0.8,
            min_width: column_w.max(heading_w).max(kinds_w) + 2.0 * margin,
            font,
            margin,
        }
    }

    fn kind_item_w(text: &str, font: f64) -> f64 {
        font * 3.2 + sans_width(text, font) + font * 1.6
    }

    /// Items of the first part, wrapped into rows of at most `usable` width.
    fn kind_rows(kinds: &[(LegendMark, String)], usable: f64, font: f64) -> Vec<Vec<usize>> {
        let mut rows: Vec<Vec<usize>> = vec![Vec::new()];
        let mut at = 0.0;
        for (i, (_, text)) in kinds.iter().enumerate() {
            let w = Self::kind_item_w(text, font);
            if at + w > usable && !rows.last().expect("a row").is_empty() {
                rows.push(Vec::new());
                at = 0.0;
            }
            rows.last_mut().expect("a row").push(i);
            at += w;
        }
        rows
    }

    fn write(&self, s: &mut String, top: f64, width: f64, colours: &[String], stroke_w: f64, fs: f64) {
        let f = self.font;
        let _ = writeln!(s, "<g class=\"legend\" font-size=\"{}\" fill=\"#222\">", num(f));
        let usable = (width - 2.0 * self.margin).max(self.column_w);
        let mut y = top + f * 0.4;
        Element::new(s, "line")
            .num("x1", self.margin)
            .num("y1", y)
            .num("x2", width - self.margin)
            .num("y2", y)
            .attr("stroke", "#d8d8d8")
            .close();
        s.push('\n');
        y += f * 0.6;
        for row in Self::kind_rows(&self.kinds, usable, f) {
            let mut x = self.margin;
            for i in row {
                let (mark, text) = &self.kinds[i];
                let (sw, sh) = (f * 2.4, f * 1.15);
                match *mark {
                    LegendMark::Node(k) => {
                        let (fill, stroke) = k.colours();
                        s.push_str(&node_shape(k, x, y, sw, sh, fill, stroke, fs * 0.6));
                    }
                    LegendMark::Bare => {
                        let _ = write!(
                            s,
                            "<line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"{BARE}\" stroke-width=\"{}\"/>",
                            num(x),
                            num(y + sh / 2.0),
                            num(x + sw),
                            num(y + sh / 2.0),
                            num(fs * 0.12)
                        );
                    }
                    LegendMark::Back => {
                        let (x0, x1, yc) = (x + sw, x + f * 0.5, y + sh / 2.0);
                        let _ = write!(
                            s,
                            "<path d=\"M{},{}L{},{}\" stroke=\"{RIBBON}\" stroke-width=\"{}\"/>\
                             <path d=\"M{},{}L{},{}L{},{}z\" fill=\"{ARROW}\"/>",
                            num(x0),
                            num(yc),
                            num(x1),
                            num(yc),
                            num(f * 0.35),
                            num(x + f * 0.5),
                            num(yc - f * 0.35),
                            num(x),
                            num(yc),
                            num(x + f * 0.5),
                            num(yc + f * 0.35)
                        );
                    }
                }
                Element::new(s, "text")
                    .num("x", x + sw + f * 0.6)
                    .num("y", y + sh / 2.0 + f * 0.35)
                    .text(text);
                s.push('\n');
                x += Self::kind_item_w(text, f);
            }
            y += f * 1.6;
        }
        if !self.entries.is_empty() {
            y += f * 0.5;
            let _ = writeln!(
                s,
                "<text x=\"{}\" y=\"{}\" font-weight=\"bold\">Computational paths ({})</text>",
                num(self.margin),
                num(y + f * 0.9),
                self.entries.len()
            );
            y += f * 1.9;
            for (i, (text, tip)) in self.entries.iter().enumerate() {
                let (r, c) = (i / self.columns, i % self.columns);
                let x = self.margin + c as f64 * self.column_w;
                let yc = y + r as f64 * f * 1.6 + f * 0.55;
                let _ = writeln!(
                    s,
                    "<g class=\"legend-path\"><title>{}</title><line x1=\"{}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" \
                     stroke=\"{}\" stroke-width=\"{}\"/><text x=\"{}\" y=\"{}\">{}</text></g>",
                    xml_escape(tip),
                    num(x),
                    num(yc),
                    num(x + f * 2.6),
                    num(yc),
                    colours[i],
                    num((stroke_w * 2.2).max(3.0)),
                    num(x + f * 3.2),
                    num(yc + f * 0.35),
                    xml_escape(text)
                );
            }
        }
        s.push_str("</g>\n");
    }
}
