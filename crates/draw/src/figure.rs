//! The paper's Figure 3 as a self-contained SVG document: the probability of an incorrect
//! determination of the technical state versus the fault size, one line per observer bank and
//! disturbance level, with 95 % confidence intervals.
//!
//! The document is plain SVG 1.1 with presentation attributes only (no `<style>` sheet, no element
//! ids, no external resources, system fonts), so it can be written to a file or inlined into an HTML
//! report any number of times without side effects. The output is a pure function of the input:
//! numbers are written with fixed precision and nothing depends on hash order.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::chart::{
    AXIS_FONT, FaultAxis, LEGEND_FONT, LineStyle, Obs, TICK_FONT, TITLE_FONT, axis_titles, begin_axes,
    begin_ci_bars, begin_legend, begin_legend_entry, begin_tick_labels, below_title, capped_bar,
    close_marker, distinct, drawable, fault_labels, head, hline, legend_ci_sample, legend_label,
    marker_attrs, no_data_note, polyline, positive_or, qkey, text, vlines, widest_tick_label,
};
use crate::palette::categorical as level_colour;
use crate::text::{num, pct, sans_width, trim_zeros, truncate, wrap_bold, xml_escape_line as esc};

/// One evaluated cell of a campaign: the error probability of one observer bank at one fault size and
/// one disturbance level.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// Name of the observer bank (drawn in the legend and tooltips).
    pub bank: String,
    /// Kind of the bank: `"interval"` (solid line, circles), `"luenberger"` (dashed line, squares) or
    /// anything else (dotted line, triangles). Compared case-insensitively, surrounding blanks ignored.
    pub kind: String,
    /// Fault size as a fraction of the nominal parameter value, e.g. `0.1` for a 10 % change.
    pub fault: f64,
    /// Disturbance magnitude as a fraction of the nominal harmonic amplitudes, e.g. `1.0` for 100 %.
    pub disturbance: f64,
    /// Estimated probability of a wrong decision, in `[0, 1]`.
    pub p_error: f64,
    /// 95 % confidence interval `(lower, upper)` of `p_error`.
    pub ci95: (f64, f64),
}

/// Appearance of the figure.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureOptions {
    /// Title drawn at the top (wrapped onto several lines if too long; empty for none).
    pub title: String,
    /// Minimum width of the canvas in pixels; it is widened when the legend needs the room.
    pub width: f64,
    /// Minimum height of the canvas in pixels; it is heightened when the legend needs the room.
    pub height: f64,
}

impl Default for FigureOptions {
    /// Title "Probability of incorrect determination of the technical state", 760 × 480 pixels.
    fn default() -> Self {
        FigureOptions {
            title: "Probability of incorrect determination of the technical state".to_string(),
            width: 760.0,
            height: 480.0,
        }
    }
}

/// Caption of the y axis.
const Y_TITLE: &str = "probability of a wrong decision";

const LEGEND_ROW: f64 = 19.0;
const LEGEND_PAD: f64 = 10.0;
const LEGEND_SAMPLE: f64 = 34.0;
const LEGEND_LABEL_CHARS: usize = 44;
const MIN_PLOT_W: f64 = 300.0;
const MIN_PLOT_H: f64 = 220.0;

/// Line style and marker of a bank kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Kind {
    Interval,
    Luenberger,
    Other,
}

impl Kind {
    fn parse(s: &str) -> Kind {
        let s = s.trim();
        if s.eq_ignore_ascii_case("interval") {
            Kind::Interval
        } else if s.eq_ignore_ascii_case("luenberger") {
            Kind::Luenberger
        } else {
            Kind::Other
        }
    }

    fn class(self) -> &'static str {
        match self {
            Kind::Interval => "interval",
            Kind::Luenberger => "luenberger",
            Kind::Other => "other",
        }
    }

    /// Extra stroke attributes of the line.
    fn dash(self) -> &'static str {
        match self {
            Kind::Interval => "",
            Kind::Luenberger => " stroke-dasharray=\"7 4\"",
            Kind::Other => " stroke-dasharray=\"0.5 4\" stroke-linecap=\"round\"",
        }
    }

    /// Stroke width of the line.
    fn width(self) -> f64 {
        match self {
            Kind::Other => 2.2,
            _ => 1.8,
        }
    }

    /// Stroke of the line in `colour`.
    fn line(self, colour: &str) -> LineStyle<'_> {
        LineStyle {
            colour,
            width: self.width(),
            dash: self.dash(),
        }
    }
}

/// One line: a bank at a disturbance level.
struct Series {
    bank: String,
    kind_name: String,
    kind: Kind,
    disturbance: f64,
    level: usize,
    obs: Vec<Obs>,
    /// Open markers: the bank is not the first of its kind (the line style tells kinds apart, the
    /// marker fill banks of the same kind).
    open: bool,
}

/// The valid part of the input, grouped into series.
struct Data {
    series: Vec<Series>,
    /// Distinct fault sizes, ascending: (key, value).
    faults: Vec<(i64, f64)>,
    /// Upper end of the y axis.
    ymax: f64,
}

impl Data {
    fn collect(points: &[Point]) -> Data {
        let valid = drawable(points);
        let levels = distinct(valid.iter().map(|p| p.disturbance));
        let faults = distinct(valid.iter().map(|p| p.fault));

        let mut groups: BTreeMap<(Kind, String, String, i64), Series> = BTreeMap::new();
        let mut upper: f64 = 0.0;
        for p in valid {
            let kind = Kind::parse(&p.kind);
            let dkey = qkey(p.disturbance);
            let level = levels.binary_search_by_key(&dkey, |l| l.0).unwrap_or(0);
            let ob = Obs::of(p);
            upper = upper.max(ob.p);
            if let Some((_, hi)) = ob.ci {
                upper = upper.max(hi);
            }
            let key = (kind, p.bank.clone(), p.kind.trim().to_string(), dkey);
            let s = groups.entry(key).or_insert_with(|| Series {
                bank: p.bank.clone(),
                kind_name: p.kind.trim().to_string(),
                kind,
                disturbance: p.disturbance,
                level,
                obs: Vec::new(),
                open: false,
            });
            s.obs.push(ob);
        }
        let mut series: Vec<Series> = groups.into_values().collect();
        // The first bank of each kind (in the series' order) has filled markers, the others open.
        let mut first_of_kind: Vec<(Kind, String)> = Vec::new();
        for s in &mut series {
            s.obs.sort_by(|a, b| a.fault.total_cmp(&b.fault));
            match first_of_kind.iter().find(|(k, _)| *k == s.kind) {
                Some((_, bank)) => s.open = *bank != s.bank,
                None => first_of_kind.push((s.kind, s.bank.clone())),
            }
        }

        // 0 .. max · 1.1, rounded up to a tenth, at least 0.5 and at most 1.
        let raw = (upper.clamp(0.0, 1.0) * 1.1 * 10.0 - 1e-9).ceil() / 10.0;
        let ymax = raw.clamp(0.5, 1.0);
        Data { series, faults, ymax }
    }
}

/// Legend label of a series.
fn label(s: &Series) -> String {
    format!("{}, disturbance {}", s.bank.trim(), pct(s.disturbance))
}

/// Geometry of the canvas.
struct Layout {
    w: f64,
    h: f64,
    /// Plot area: left, top, width, height.
    px: f64,
    py: f64,
    pw: f64,
    ph: f64,
    title: Vec<String>,
    /// Legend box: left, top, width, height (zero width when there is no legend).
    lx: f64,
    ly: f64,
    lw: f64,
    lh: f64,
    /// Horizontal positions of the fault values: linear in the value or evenly spaced categories.
    axis: FaultAxis,
    ymax: f64,
    ystep: f64,
}

impl Layout {
    fn new(data: &Data, opts: &FigureOptions) -> Layout {
        let min_w = positive_or(opts.width, 760.0).clamp(320.0, 20_000.0);
        let min_h = positive_or(opts.height, 480.0).clamp(240.0, 20_000.0);

        let ymax = data.ymax;
        let ystep = if ymax > 0.5 + 1e-9 { 0.1 } else { 0.05 };
        let tick_w = widest_tick_label((0..=((ymax / ystep).round() as usize)).map(|i| i as f64 * ystep));
        let px = 14.0 + AXIS_FONT + 12.0 + tick_w + 8.0;
        let right = 16.0;
        let bottom = 14.0 + TICK_FONT + 14.0 + AXIS_FONT + 12.0;

        let (lw, lh) = if data.series.is_empty() {
            (0.0, 0.0)
        } else {
            let text = data
                .series
                .iter()
                .map(|s| sans_width(&truncate(&label(s), LEGEND_LABEL_CHARS), LEGEND_FONT))
                .fold(sans_width("95 % confidence interval", LEGEND_FONT), f64::max);
            let rows = data.series.len() as f64 + 1.0;
            (
                LEGEND_PAD * 2.0 + LEGEND_SAMPLE + 8.0 + text,
                LEGEND_PAD * 2.0 + LEGEND_ROW * rows + 6.0,
            )
        };
        let gap = if lw > 0.0 { 22.0 } else { 0.0 };
        let w = min_w.max(px + MIN_PLOT_W + gap + lw + right).ceil();
        let pw = w - px - gap - lw - right;

        let title = wrap_bold(&opts.title, TITLE_FONT, w - 32.0);
        let py = below_title(title.len(), 20.0, 14.0);
        let h = min_h.max(py + MIN_PLOT_H.max(lh) + bottom).ceil();
        let ph = h - py - bottom;

        Layout {
            w,
            h,
            px,
            py,
            pw,
            ph,
            title,
            lx: px + pw + gap,
            ly: py,
            lw,
            lh,
            axis: FaultAxis::new(&data.faults, pw, 0.08),
            ymax,
            ystep,
        }
    }

    /// Horizontal position of fault value `f` (one of the distinct faults).
    fn x(&self, f: f64, faults: &[(i64, f64)]) -> f64 {
        self.px + self.axis.x(f, faults)
    }

    /// Vertical position of probability `p`, clamped to the plot area.
    fn y(&self, p: f64) -> f64 {
        let t = (p / self.ymax).clamp(0.0, 1.0);
        self.py + self.ph * (1.0 - t)
    }
}

/// Marker of a kind centred at (`x`, `y`), with extra attributes `attrs` and an optional tooltip.
fn marker(out: &mut String, kind: Kind, x: f64, y: f64, class: &str, attrs: &str, tip: &str) {
    let (shape, end) = match kind {
        Kind::Interval => (
            format!(
                "<circle class=\"{class}\" cx=\"{}\" cy=\"{}\" r=\"3.8\"",
                num(x),
                num(y)
            ),
            "</circle>",
        ),
        Kind::Luenberger => {
            let a = 3.4;
            (
                format!(
                    "<rect class=\"{class}\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"",
                    num(x - a),
                    num(y - a),
                    num(2.0 * a),
                    num(2.0 * a)
                ),
                "</rect>",
            )
        }
        Kind::Other => (
            format!(
                "<path class=\"{class}\" d=\"M{} {}L{} {}L{} {}Z\"",
                num(x),
                num(y - 4.8),
                num(x + 4.4),
                num(y + 2.9),
                num(x - 4.4),
                num(y + 2.9)
            ),
            "</path>",
        ),
    };
    out.push_str(&shape);
    out.push_str(attrs);
    close_marker(out, end, tip);
}

/// Draw the paper's Figure 3 from campaign cells as a self-contained SVG document.
///
/// The x axis is the fault size in percent, with a tick at each distinct fault value (linearly
/// spaced when the labels fit, otherwise as evenly spaced categories); the y axis is the error
/// probability in percent, from 0 to 1, or to 1.1 × the largest upper confidence bound rounded up
/// to a tenth when that is smaller (at least 0.5), with a light grid. Each (bank, disturbance level)
/// pair becomes one polyline through its points in order of fault size: solid with circles for
/// kind `"interval"`, dashed with squares for `"luenberger"`, dotted with triangles for any other
/// kind; its colour is that of the disturbance level (a colour-blind-safe palette of seven, then
/// generated hues). Every point carries a vertical 95 % confidence bar with caps, clamped to the plot
/// area, and a tooltip with its values; lines of the same fault are shifted a few pixels apart so
/// their bars do not overlap. The legend, to the right of the plot (the canvas is widened or
/// heightened for it), lists every line as "bank, disturbance level" with its style, and explains
/// the bars.
///
/// Cells whose fault, disturbance or probability is not finite are skipped; a confidence interval
/// with a non-finite bound is not drawn. With no drawable cell the axes are drawn with a "no data"
/// note. All text is XML-escaped, and the same input always gives the same string.
///
/// Document structure (for styling and inspection): data lines are `<polyline class="line …">` in
/// `<g class="series">` groups (with `data-bank`, `data-kind`, `data-disturbance` attributes),
/// markers have class `marker`, confidence bars are `<path class="ci">`, legend rows are
/// `<g class="legend-entry">`.
///
/// Complexity: O(n log n) in the number of points.
///
/// ```
/// use dyndiag_draw::figure::{figure3_svg, FigureOptions, Point};
/// let p = Point {
///     bank: "interval".into(),
///     kind: "interval".into(),
///     fault: 0.1,
///     disturbance: 0.5,
///     p_error: 0.2,
///     ci95: (0.15, 0.25),
/// };
/// let svg = figure3_svg(&[p], &FigureOptions::default());
/// assert!(svg.starts_with("<svg"));
/// assert!(svg.contains("10 %"));
/// ```
pub fn figure3_svg(points: &[Point], opts: &FigureOptions) -> String {
    let data = Data::collect(points);
    let lay = Layout::new(&data, opts);
    let mut out = String::with_capacity(8192 + 1500 * points.len());
    let o = &mut out;

    // Opening and title.
    head(
        o,
        lay.w,
        lay.h,
        &lay.title,
        &opts.title,
        "Error probability versus fault size",
    );

    let (left, top, right, bottom) = (lay.px, lay.py, lay.px + lay.pw, lay.py + lay.ph);
    let fault_xs = || data.faults.iter().map(|f| lay.x(f.1, &data.faults));

    // Grid.
    let nticks = (lay.ymax / lay.ystep).round() as usize;
    o.push_str("<g class=\"grid\" stroke=\"#e4e4e4\" stroke-width=\"1\" fill=\"none\">");
    for i in 1..=nticks {
        hline(o, left, right, lay.y(i as f64 * lay.ystep), "");
    }
    vlines(o, fault_xs(), top, bottom);
    o.push_str("</g>");

    // Axes, ticks and tick labels.
    begin_axes(o, (left, top), (right, bottom), "");
    for i in 0..=nticks {
        hline(o, left - 5.0, left, lay.y(i as f64 * lay.ystep), "");
    }
    vlines(o, fault_xs(), bottom, bottom + 5.0);
    o.push_str("</g>");

    begin_tick_labels(o, "tick-labels", "");
    for i in 0..=nticks {
        let v = i as f64 * lay.ystep;
        text(
            o,
            left - 8.0,
            lay.y(v) + TICK_FONT * 0.35,
            " text-anchor=\"end\"",
            &pct(v),
        );
    }
    fault_labels(
        o,
        &data.faults,
        |f| lay.x(f, &data.faults),
        bottom,
        " text-anchor=\"middle\"",
    );
    o.push_str("</g>");

    // Axis titles.
    axis_titles(
        o,
        left + lay.pw / 2.0,
        bottom,
        14.0 + AXIS_FONT,
        top + lay.ph / 2.0,
        Y_TITLE,
    );

    if data.series.is_empty() {
        no_data_note(o, left + lay.pw / 2.0, top + lay.ph / 2.0);
        o.push_str("</svg>");
        return out;
    }

    // Data: confidence bars under lines under markers, series by series.
    let n = data.series.len();
    let dodge = (0.35 * lay.axis.min_gap(&data.faults, lay.px) / n as f64).min(5.0);
    o.push_str("<g class=\"data\">");
    for (si, s) in data.series.iter().enumerate() {
        let colour = level_colour(s.level);
        let shift = (si as f64 - (n as f64 - 1.0) / 2.0) * dodge;
        let name = label(s);
        let _ = write!(
            o,
            "<g class=\"series\" data-bank=\"{}\" data-kind=\"{}\" data-disturbance=\"{}\">",
            esc(&s.bank),
            esc(&s.kind_name),
            esc(&trim_zeros(format!("{:.6}", s.disturbance)))
        );
        let pts: Vec<(f64, f64)> = s
            .obs
            .iter()
            .map(|ob| (lay.x(ob.fault, &data.faults) + shift, lay.y(ob.p)))
            .collect();

        begin_ci_bars(o, &colour);
        for (ob, &(x, _)) in s.obs.iter().zip(&pts) {
            if let Some((lo, hi)) = ob.ci {
                let _ = write!(
                    o,
                    "<path class=\"ci\" d=\"{}\"/>",
                    capped_bar(x, lay.y(hi), lay.y(lo))
                );
            }
        }
        o.push_str("</g>");

        let line = s.kind.line(&colour);
        polyline(o, &format!("line {}", s.kind.class()), &pts, &line, &name);

        let attrs = marker_attrs(&colour, s.open);
        for (ob, &(x, y)) in s.obs.iter().zip(&pts) {
            let ci = match ob.ci {
                Some((lo, hi)) => format!(" (95 % CI {} to {})", pct(lo), pct(hi)),
                None => String::new(),
            };
            let tip = format!("{name}, fault {}: p = {}{ci}", pct(ob.fault), pct(ob.p));
            marker(o, s.kind, x, y, "marker", &attrs, &tip);
        }
        o.push_str("</g>");
    }
    o.push_str("</g>");

    // Legend.
    begin_legend(o, lay.lx, lay.ly, lay.lw, lay.lh);
    let sx = lay.lx + LEGEND_PAD;
    let tx = sx + LEGEND_SAMPLE + 8.0;
    let row_y = |i: usize| lay.ly + LEGEND_PAD + LEGEND_ROW * (i as f64 + 0.5);
    for (i, s) in data.series.iter().enumerate() {
        let colour = level_colour(s.level);
        let y = row_y(i);
        let full = label(s);
        let shown = truncate(&full, LEGEND_LABEL_CHARS);
        begin_legend_entry(o, &full, sx, sx + LEGEND_SAMPLE, y, &s.kind.line(&colour));
        marker(
            o,
            s.kind,
            sx + LEGEND_SAMPLE / 2.0,
            y,
            "legend-marker",
            &marker_attrs(&colour, s.open),
            "",
        );
        legend_label(o, tx, y, &shown);
    }
    // Explanation of the bars, below a separator.
    let sep = lay.ly + LEGEND_PAD + LEGEND_ROW * n as f64 + 3.0;
    let y = row_y(n) + 6.0;
    o.push_str("<g class=\"legend-ci\">");
    hline(
        o,
        lay.lx + LEGEND_PAD,
        lay.lx + lay.lw - LEGEND_PAD,
        sep,
        " stroke=\"#e0e0e0\" stroke-width=\"1\"",
    );
    legend_ci_sample(o, sx + LEGEND_SAMPLE / 2.0, y);
    legend_label(o, tx, y, "95 % confidence interval");
    o.push_str("</g></svg>");
    out
}

/// The points of the paper's Figure 3 among `points`: those of the banks of the paper's kinds
/// (`luenberger` and `interval`), or every point when there is none of those kinds. With more
/// banks, the comparison of [`crate::compare::banks_svg`] stays readable where this figure would
/// not.
///
/// ```
/// use dyndiag_draw::figure::{Point, paper_points};
/// let p = |bank: &str, kind: &str| Point {
///     bank: bank.into(),
///     kind: kind.into(),
///     fault: 0.1,
///     disturbance: 0.5,
///     p_error: 0.2,
///     ci95: (0.15, 0.25),
/// };
/// let all = [p("interval", "interval"), p("kalman", "kalman-tracks"), p("luenberger", "Luenberger")];
/// let banks: Vec<String> = paper_points(&all).into_iter().map(|p| p.bank).collect();
/// assert_eq!(banks, ["interval", "luenberger"]);
/// assert_eq!(paper_points(&all[1..2]), [all[1].clone()]);
/// ```
pub fn paper_points(points: &[Point]) -> Vec<Point> {
    let paper: Vec<Point> = points
        .iter()
        .filter(|p| Kind::parse(&p.kind) != Kind::Other)
        .cloned()
        .collect();
    if paper.is_empty() { points.to_vec() } else { paper }
}
