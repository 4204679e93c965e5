//! Drawing pieces shared by the charts — Figure 3 ([`crate::figure`]), the comparison of every
//! bank ([`crate::compare`]) and the plot of a simulated run ([`crate::run_plot`]): the valid part
//! of the input, the fault axis, the document's opening, axis decorations, lines, confidence bars,
//! markers and legend entries. The charts follow the same conventions; what differs between them
//! (paddings, positions, extra attributes) is passed in. Their text is of one line: it is escaped
//! by [`crate::xml_escape_line`].

use std::fmt::Write as _;

use crate::figure::Point;
use crate::svg::{Element, Escape, Root, SANS, title};
use crate::text::{num, pct, sans_width, xml_escape_line as esc};

pub(crate) const TITLE_FONT: f64 = 15.0;
pub(crate) const AXIS_FONT: f64 = 12.5;
pub(crate) const TICK_FONT: f64 = 11.5;
pub(crate) const LEGEND_FONT: f64 = 11.5;
pub(crate) const CAP_HALF: f64 = 3.0;

/// Caption of the x axis.
pub(crate) const X_TITLE: &str = "fault size (change of the diagnosed parameter)";

/// A finite observation of one line.
pub(crate) struct Obs {
    pub(crate) fault: f64,
    pub(crate) p: f64,
    pub(crate) ci: Option<(f64, f64)>,
}

impl Obs {
    /// The observation of a drawable point; its confidence interval with the bounds in order, or
    /// none when a bound is not finite.
    pub(crate) fn of(p: &Point) -> Obs {
        let ci = if p.ci95.0.is_finite() && p.ci95.1.is_finite() {
            Some((p.ci95.0.min(p.ci95.1), p.ci95.0.max(p.ci95.1)))
        } else {
            None
        };
        Obs {
            fault: p.fault,
            p: p.p_error,
            ci,
        }
    }
}

/// The points that can be drawn: those whose fault, disturbance and probability are finite.
pub(crate) fn drawable(points: &[Point]) -> Vec<&Point> {
    let ok = |p: &Point| p.fault.is_finite() && p.disturbance.is_finite() && p.p_error.is_finite();
    points.iter().filter(|p| ok(p)).collect()
}

/// A key identifying values equal up to 1e-9 (to merge values that differ by rounding noise).
pub(crate) fn qkey(v: f64) -> i64 {
    (v * 1e9).round() as i64
}

/// Distinct values, ascending: (key, value), values of one [`qkey`] merged into the smallest.
pub(crate) fn distinct(vals: impl IntoIterator<Item = f64>) -> Vec<(i64, f64)> {
    let mut v: Vec<(i64, f64)> = vals.into_iter().map(|x| (qkey(x), x)).collect();
    v.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
    v.dedup_by_key(|f| f.0);
    v
}

/// A size from the options: `v` when it is a positive finite number, otherwise `default`.
pub(crate) fn positive_or(v: f64, default: f64) -> f64 {
    if v.is_finite() && v > 0.0 { v } else { default }
}

/// Top of what follows a title of `lines` lines: `none` when there is no title, otherwise `gap`
/// below the title's last line.
pub(crate) fn below_title(lines: usize, none: f64, gap: f64) -> f64 {
    if lines == 0 {
        none
    } else {
        14.0 + TITLE_FONT * 1.3 * lines as f64 + gap
    }
}

/// Width of the widest tick label of the percentages `vals`.
pub(crate) fn widest_tick_label(vals: impl IntoIterator<Item = f64>) -> f64 {
    vals.into_iter()
        .map(|v| sans_width(&pct(v), TICK_FONT))
        .fold(0.0, f64::max)
}

/// A linear fault axis when neighbouring ticks stay far enough apart for their labels: its ends, the
/// range of the faults widened by `pad` times itself at either end, for a plot area of width `width`.
fn linear_range(faults: &[(i64, f64)], width: f64, pad: f64) -> Option<(f64, f64)> {
    if faults.len() < 2 {
        return None;
    }
    let lo = faults[0].1;
    let hi = faults[faults.len() - 1].1;
    let pad = (hi - lo) * pad;
    let (a, b) = (lo - pad, hi + pad);
    if !(b - a).is_finite() || b - a <= 0.0 {
        return None;
    }
    let need = (widest_tick_label(faults.iter().map(|f| f.1)) + 10.0).max(40.0);
    faults
        .windows(2)
        .all(|p| (p[1].1 - p[0].1) / (b - a) * width >= need)
        .then_some((a, b))
}

/// Horizontal positions of the fault values: linear in the value or evenly spaced categories,
/// within a plot area of width `width`.
pub(crate) struct FaultAxis {
    linear: Option<(f64, f64)>,
    width: f64,
}

impl FaultAxis {
    /// A linear fault axis when neighbouring ticks stay far enough apart for their labels (the range
    /// of the faults widened by `pad` times itself at either end), otherwise evenly spaced
    /// categories.
    pub(crate) fn new(faults: &[(i64, f64)], width: f64, pad: f64) -> FaultAxis {
        FaultAxis {
            linear: linear_range(faults, width, pad),
            width,
        }
    }

    /// Horizontal offset of fault value `f` (one of the distinct faults) from the left end of the
    /// plot area.
    pub(crate) fn x(&self, f: f64, faults: &[(i64, f64)]) -> f64 {
        match self.linear {
            Some((a, b)) => (f - a) / (b - a) * self.width,
            None => {
                let n = faults.len().max(1) as f64;
                let i = faults.binary_search_by_key(&qkey(f), |t| t.0).unwrap_or(0) as f64;
                self.width * (i + 0.5) / n
            }
        }
    }

    /// Smallest horizontal distance between neighbouring fault ticks, of a plot area whose left end
    /// is at `left`.
    pub(crate) fn min_gap(&self, faults: &[(i64, f64)], left: f64) -> f64 {
        let xs: Vec<f64> = faults.iter().map(|f| left + self.x(f.1, faults)).collect();
        xs.windows(2)
            .map(|p| p[1] - p[0])
            .fold(self.width / 2.0, f64::min)
    }
}

/// The document's opening: root element of `w` × `h` pixels, accessible title (`heading` with its
/// blanks folded, or `untitled` when it is blank), white background and the title lines.
pub(crate) fn head(o: &mut String, w: f64, h: f64, lines: &[String], heading: &str, untitled: &str) {
    Root::new(w, h, SANS).write(o);
    let heading = if heading.trim().is_empty() {
        untitled.to_string()
    } else {
        heading.split_whitespace().collect::<Vec<_>>().join(" ")
    };
    title(o, &heading, Escape::OneLine);
    Element::new(o, "rect")
        .attr("class", "background")
        .num("x", 0.0)
        .num("y", 0.0)
        .num("width", w)
        .num("height", h)
        .attr("fill", "#ffffff")
        .close();
    if !lines.is_empty() {
        let _ = write!(
            o,
            "<text class=\"title\" x=\"{}\" text-anchor=\"middle\" font-size=\"{}\" \
             font-weight=\"bold\" fill=\"#1a1a1a\">",
            num(w / 2.0),
            num(TITLE_FONT)
        );
        for (i, line) in lines.iter().enumerate() {
            let _ = write!(
                o,
                "<tspan x=\"{}\" y=\"{}\">{}</tspan>",
                num(w / 2.0),
                num(14.0 + TITLE_FONT * (1.0 + 1.3 * i as f64)),
                esc(line)
            );
        }
        o.push_str("</text>");
    }
}

/// A line from (`x1`, `y1`) to (`x2`, `y2`) with extra attributes `attrs`.
fn line(o: &mut String, (x1, y1): (f64, f64), (x2, y2): (f64, f64), attrs: &str) {
    Element::new(o, "line")
        .num("x1", x1)
        .num("y1", y1)
        .num("x2", x2)
        .num("y2", y2)
        .raw(attrs)
        .close();
}

/// A horizontal line from `x1` to `x2` at height `y`, with extra attributes `attrs`.
pub(crate) fn hline(o: &mut String, x1: f64, x2: f64, y: f64, attrs: &str) {
    line(o, (x1, y), (x2, y), attrs);
}

/// Vertical lines from `y1` to `y2`, one at each of `xs`.
pub(crate) fn vlines(o: &mut String, xs: impl IntoIterator<Item = f64>, y1: f64, y2: f64) {
    for x in xs {
        line(o, (x, y1), (x, y2), "");
    }
}

/// The opening of the group of the axes of a plot area, with its `frame` (markup, or empty) and the
/// left and bottom axis lines.
pub(crate) fn begin_axes(o: &mut String, (left, top): (f64, f64), (right, bottom): (f64, f64), frame: &str) {
    let _ = write!(
        o,
        "<g class=\"axes\" stroke=\"#333333\" stroke-width=\"1\" fill=\"none\">{frame}\
         <path d=\"M{l} {t}V{b}H{r}\"/>",
        l = num(left),
        t = num(top),
        b = num(bottom),
        r = num(right)
    );
}

/// The opening of a group of tick labels of class `class`, with extra attributes `attrs`.
pub(crate) fn begin_tick_labels(o: &mut String, class: &str, attrs: &str) {
    let _ = write!(
        o,
        "<g class=\"{class}\" font-size=\"{}\" fill=\"#333333\"{attrs}>",
        num(TICK_FONT)
    );
}

/// Text `s` at (`x`, `y`) with extra attributes `attrs`.
pub(crate) fn text(o: &mut String, x: f64, y: f64, attrs: &str, s: &str) {
    Element::new(o, "text")
        .one_line()
        .num("x", x)
        .num("y", y)
        .raw(attrs)
        .text(s);
}

/// The labels of the fault ticks below a plot area whose bottom edge is at `bottom`, `x` giving the
/// position of a fault, with extra attributes `attrs`. Labels that would collide are thinned out.
pub(crate) fn fault_labels(
    o: &mut String,
    faults: &[(i64, f64)],
    x: impl Fn(f64) -> f64,
    bottom: f64,
    attrs: &str,
) {
    let mut last_end = f64::NEG_INFINITY;
    for f in faults {
        let x = x(f.1);
        let label = pct(f.1);
        let half = sans_width(&label, TICK_FONT) / 2.0;
        if x - half < last_end + 6.0 {
            continue;
        }
        last_end = x + half;
        text(o, x, bottom + 9.0 + TICK_FONT, attrs, &label);
    }
}

/// The captions of the axes: the x axis's centred at `x_mid` below a plot area whose bottom edge is
/// at `bottom`, `y_title` turned upright at (`y_x`, `y_mid`).
pub(crate) fn axis_titles(o: &mut String, x_mid: f64, bottom: f64, y_x: f64, y_mid: f64, y_title: &str) {
    let _ = write!(
        o,
        "<g class=\"axis-titles\" font-size=\"{}\" fill=\"#1a1a1a\" text-anchor=\"middle\">\
         <text x=\"{}\" y=\"{}\">{}</text>\
         <text x=\"{x}\" y=\"{y}\" transform=\"rotate(-90 {x} {y})\">{}</text></g>",
        num(AXIS_FONT),
        num(x_mid),
        num(bottom + 9.0 + TICK_FONT + 14.0 + AXIS_FONT),
        esc(X_TITLE),
        esc(y_title),
        x = num(y_x),
        y = num(y_mid),
    );
}

/// The "no data" note centred at (`x`, `y`).
pub(crate) fn no_data_note(o: &mut String, x: f64, y: f64) {
    let _ = write!(
        o,
        "<text class=\"no-data\" x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"{}\" \
         font-style=\"italic\" fill=\"#777777\">no data</text>",
        num(x),
        num(y),
        num(AXIS_FONT + 1.0)
    );
}

/// The opening of the group of a line's confidence bars, in `colour`.
pub(crate) fn begin_ci_bars(o: &mut String, colour: &str) {
    let _ = write!(
        o,
        "<g class=\"ci-bars\" stroke=\"{colour}\" stroke-width=\"1.1\" fill=\"none\" \
         stroke-opacity=\"0.85\">"
    );
}

/// Path data of a vertical bar at `x` from `y1` to `y2` with caps at both ends (caps first).
pub(crate) fn capped_bar(x: f64, y1: f64, y2: f64) -> String {
    format!(
        "M{a} {y1}H{c}M{x} {y1}V{y2}M{a} {y2}H{c}",
        a = num(x - CAP_HALF),
        c = num(x + CAP_HALF),
        x = num(x),
        y1 = num(y1),
        y2 = num(y2)
    )
}

/// Stroke of a data line: colour, width and extra attributes (dash pattern).
pub(crate) struct LineStyle<'a> {
    pub(crate) colour: &'a str,
    pub(crate) width: f64,
    pub(crate) dash: &'a str,
}

/// A data line of class `class` through `pts` with a tooltip.
pub(crate) fn polyline(o: &mut String, class: &str, pts: &[(f64, f64)], line: &LineStyle<'_>, tip: &str) {
    let coords: Vec<String> = pts
        .iter()
        .map(|&(x, y)| format!("{},{}", num(x), num(y)))
        .collect();
    let _ = write!(
        o,
        "<polyline class=\"{class}\" points=\"{}\" fill=\"none\" stroke=\"{}\" \
         stroke-width=\"{}\" stroke-linejoin=\"round\"{}><title>{}</title></polyline>",
        coords.join(" "),
        line.colour,
        num(line.width),
        line.dash,
        esc(tip)
    );
}

/// Attributes of a filled marker, or of an open one (for p = 0).
pub(crate) fn marker_attrs(colour: &str, open: bool) -> String {
    if open {
        format!(" fill=\"#ffffff\" stroke=\"{colour}\" stroke-width=\"1.5\"")
    } else {
        format!(" fill=\"{colour}\" stroke=\"#ffffff\" stroke-width=\"0.8\"")
    }
}

/// The end of a marker element whose attributes are written: empty, or holding the tooltip `tip`
/// and closed by `end`.
pub(crate) fn close_marker(o: &mut String, end: &str, tip: &str) {
    if tip.is_empty() {
        o.push_str("/>");
    } else {
        let _ = write!(o, "><title>{}</title>{end}", esc(tip));
    }
}

/// The legend's opening: its group and its box.
pub(crate) fn begin_legend(o: &mut String, x: f64, y: f64, w: f64, h: f64) {
    let _ = write!(
        o,
        "<g class=\"legend\" font-size=\"{}\" fill=\"#1a1a1a\">\
         <rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" rx=\"3\" fill=\"#ffffff\" \
         stroke=\"#c8c8c8\" stroke-width=\"1\"/>",
        num(LEGEND_FONT),
        num(x),
        num(y),
        num(w),
        num(h)
    );
}

/// The opening of a legend entry with the tooltip `tip`: its group and its line sample from `x1`
/// to `x2` at height `y` (the marker and [`legend_label`] follow).
pub(crate) fn begin_legend_entry(o: &mut String, tip: &str, x1: f64, x2: f64, y: f64, line: &LineStyle<'_>) {
    let _ = write!(
        o,
        "<g class=\"legend-entry\"><title>{}</title><line class=\"legend-line\" x1=\"{}\" \
         y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"{}\" stroke-width=\"{}\"{}/>",
        esc(tip),
        num(x1),
        num(x2),
        line.colour,
        num(line.width),
        line.dash,
        y = num(y)
    );
}

/// The sample of a confidence bar in the legend, centred at (`x`, `y`).
pub(crate) fn legend_ci_sample(o: &mut String, x: f64, y: f64) {
    let _ = write!(
        o,
        "<path d=\"{}\" stroke=\"#555555\" stroke-width=\"1.1\" fill=\"none\"/>",
        capped_bar(x, y - 6.5, y + 6.5)
    );
}

/// The text `s` of a legend row centred at height `y`, starting at `x`, and the end of the row's
/// group.
pub(crate) fn legend_label(o: &mut String, x: f64, y: f64, s: &str) {
    text(o, x, y + LEGEND_FONT * 0.35, "", s);
    o.push_str("</g>");
}
