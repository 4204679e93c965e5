//! A comparison of every observer bank as small multiples: one panel per disturbance level, side by
//! side, each with one line per bank through its probability of a wrong decision versus the fault
//! size, on a shared logarithmic probability axis.
//!
//! Figure 3 ([`crate::figure`]) tells banks apart by the line style of their kind only, which leaves
//! several banks of the same style indistinguishable; here every bank has its own colour and marker
//! shape, and every disturbance level its own panel, so no two lines look alike and the error
//! probabilities of good banks (around 1 %) are as readable as those of poor ones. The line style
//! keeps Figure 3's convention: solid for interval observers (kinds `interval` and `tang-interval`),
//! dashed for Luenberger observers, dotted for every other kind (Kalman banks), as the legend says.
//!
//! The document follows the conventions of [`crate::figure`]: plain SVG 1.1 with presentation
//! attributes only (no `<style>` sheet, no element ids, no external resources, system fonts), all
//! text XML-escaped, numbers with fixed precision, and output that is a pure function of the input.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use crate::chart::{
    AXIS_FONT, CAP_HALF, FaultAxis, LEGEND_FONT, LineStyle, Obs, TICK_FONT, TITLE_FONT, axis_titles,
    begin_axes, begin_ci_bars, begin_legend, begin_legend_entry, begin_tick_labels, below_title,
    close_marker, distinct, drawable, fault_labels, head, hline, legend_ci_sample, legend_label,
    marker_attrs, no_data_note, polyline, positive_or, qkey, text, vlines, widest_tick_label,
};
use crate::figure::Point;
use crate::palette::{CATEGORICAL, generated_colour};
use crate::text::{num, pct, sans_width, trim_zeros, truncate, wrap_bold, xml_escape_line as esc};

/// Appearance of the comparison.
#[derive(Clone, Debug, PartialEq)]
pub struct CompareOptions {
    /// Title drawn at the top (wrapped onto several lines if too long; empty for none).
    pub title: String,
    /// Width of the plot area of one panel in pixels (clamped to 140 ..= 4000; the default when not
    /// a positive finite number).
    pub panel_width: f64,
    /// Height of the plot area of one panel in pixels (clamped to 140 ..= 4000; the default when not
    /// a positive finite number).
    pub panel_height: f64,
}

impl Default for CompareOptions {
    /// Title "Wrong decisions of every bank", panels of 250 × 300 pixels.
    fn default() -> Self {
        CompareOptions {
            title: "Wrong decisions of every bank".to_string(),
            panel_width: 250.0,
            panel_height: 300.0,
        }
    }
}

/// Caption of the shared y axis.
const Y_TITLE: &str = "probability of a wrong decision (log scale)";
/// Accessible title of a comparison without a title.
const UNTITLED: &str = "Error probability of every bank versus fault size";

const PANEL_FONT: f64 = 12.5;
const LEGEND_ROW: f64 = 20.0;
const LEGEND_PAD: f64 = 10.0;
const LEGEND_SAMPLE: f64 = 42.0;
const LEGEND_COL_GAP: f64 = 22.0;
const LEGEND_LABEL_CHARS: usize = 40;
const MARGIN: f64 = 16.0;
const PANEL_GAP: f64 = 18.0;
const LINE_WIDTH: f64 = 1.8;

/// Ticks of the probability axis (a 1-2-5 sequence from 0.1 % to 100 %); the lowest drawn tick is
/// the lower end of the axis.
const TICKS: [f64; 10] = [0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1.0];
/// Highest possible lower end of the axis: the axis spans at least a decade.
const YMIN_CAP: f64 = 0.1;

/// Marker shapes of the banks, in order of first appearance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Shape {
    Circle,
    Square,
    Triangle,
    Diamond,
    TriangleDown,
    Cross,
    Star,
}

const SHAPES: [Shape; 7] = [
    Shape::Circle,
    Shape::Square,
    Shape::Triangle,
    Shape::Diamond,
    Shape::TriangleDown,
    Shape::Cross,
    Shape::Star,
];

/// The line style of a kind of bank, Figure 3's convention: interval observers solid, Luenberger
/// observers dashed, every other kind dotted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum KindStyle {
    Interval,
    Luenberger,
    Other,
}

impl KindStyle {
    /// The style of kind `kind` (compared case-insensitively, surrounding blanks ignored).
    fn of(kind: &str) -> KindStyle {
        let k = kind.trim();
        if k.eq_ignore_ascii_case("interval") || k.eq_ignore_ascii_case("tang-interval") {
            KindStyle::Interval
        } else if k.eq_ignore_ascii_case("luenberger") {
            KindStyle::Luenberger
        } else {
            KindStyle::Other
        }
    }

    /// The stroke attributes of the line (empty for a solid line).
    fn dash(self) -> &'static str {
        match self {
            KindStyle::Interval => "",
            KindStyle::Luenberger => " stroke-dasharray=\"7 4\"",
            KindStyle::Other => " stroke-dasharray=\"0.5 4\" stroke-linecap=\"round\"",
        }
    }

    /// The stroke width of the line (dots need a little more to be seen).
    fn width(self) -> f64 {
        match self {
            KindStyle::Other => 2.4,
            _ => LINE_WIDTH,
        }
    }

    /// The legend's words for the style.
    fn describe(self) -> &'static str {
        match self {
            KindStyle::Interval => "solid: interval observers",
            KindStyle::Luenberger => "dashed: Luenberger observers",
            KindStyle::Other => "dotted: other kinds (Kalman)",
        }
    }

    const ALL: [KindStyle; 3] = [KindStyle::Interval, KindStyle::Luenberger, KindStyle::Other];
}

impl Shape {
    fn name(self) -> &'static str {
        match self {
            Shape::Circle => "circle",
            Shape::Square => "square",
            Shape::Triangle => "triangle",
            Shape::Diamond => "diamond",
            Shape::TriangleDown => "triangle-down",
            Shape::Cross => "cross",
            Shape::Star => "star",
        }
    }

    /// Outline of the shape centred at the origin (not used for circles).
    fn outline(self) -> Vec<(f64, f64)> {
        match self {
            Shape::Circle => Vec::new(),
            Shape::Square => {
                let a = 3.6;
                vec![(-a, -a), (a, -a), (a, a), (-a, a)]
            }
            Shape::Triangle => vec![(0.0, -5.2), (4.7, 3.0), (-4.7, 3.0)],
            Shape::Diamond => vec![(0.0, -5.0), (4.6, 0.0), (0.0, 5.0), (-4.6, 0.0)],
            Shape::TriangleDown => vec![(0.0, 5.2), (4.7, -3.0), (-4.7, -3.0)],
            Shape::Cross => {
                // A plus of arm half-width w and reach a, turned by 45 degrees.
                let (w, a) = (1.7, 5.0);
                let plus = [
                    (-w, -a),
                    (w, -a),
                    (w, -w),
                    (a, -w),
                    (a, w),
                    (w, w),
                    (w, a),
                    (-w, a),
                    (-w, w),
                    (-a, w),
                    (-a, -w),
                    (-w, -w),
                ];
                let r = std::f64::consts::FRAC_1_SQRT_2;
                plus.iter().map(|&(x, y)| ((x - y) * r, (x + y) * r)).collect()
            }
            Shape::Star => (0..10)
                .map(|k| {
                    let r = if k % 2 == 0 { 5.6 } else { 2.4 };
                    let t = std::f64::consts::PI * k as f64 / 5.0;
                    (r * t.sin(), -r * t.cos())
                })
                .collect(),
        }
    }
}

/// Colour, marker and line style of a bank.
struct Style {
    colour: String,
    shape: Shape,
    /// The line style of the bank's kind.
    kind: KindStyle,
}

impl Style {
    /// Stroke of the bank's lines.
    fn line(&self) -> LineStyle<'_> {
        LineStyle {
            colour: &self.colour,
            width: self.kind.width(),
            dash: self.kind.dash(),
        }
    }
}

/// The style of the bank at position `i` in order of first appearance, of kind `kind`: the line
/// style is the kind's; colours and shapes go through their lists, the shapes one step further on
/// each round through the colours, so that no two of the first 49 banks share both (from then on
/// the colours are generated hues, one per bank).
fn style(i: usize, kind: KindStyle) -> Style {
    let n = SHAPES.len();
    let (pos, round) = (i % n, i / n);
    let colour = if round < n {
        CATEGORICAL[pos % CATEGORICAL.len()].to_string()
    } else {
        generated_colour(i)
    };
    Style {
        colour,
        shape: SHAPES[(pos + round) % n],
        kind,
    }
}

/// A probability as a percentage with fixed precision for tooltips: one decimal from 1 % up, two
/// below, e.g. `0.03` → `"3.0 %"`, `0.0042` → `"0.42 %"`.
fn pct_fixed(p: f64) -> String {
    let v = p * 100.0;
    let s = if v.abs() >= 0.995 || v == 0.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    };
    let s = match s.as_str() {
        "-0.0" | "-0.00" => s[1..].to_string(),
        _ => s,
    };
    format!("{s} %")
}

/// One line: a bank at a disturbance level.
struct Series {
    level: usize,
    bank: usize,
    obs: Vec<Obs>,
}

/// The valid part of the input, grouped into lines.
struct Data {
    /// Bank names (trimmed), in order of first appearance.
    banks: Vec<String>,
    /// The line style of each bank's kind (the kind of its first point).
    kinds: Vec<KindStyle>,
    /// Distinct disturbance levels, ascending: (key, value).
    levels: Vec<(i64, f64)>,
    /// Distinct fault sizes, ascending: (key, value).
    faults: Vec<(i64, f64)>,
    /// Lines ordered by level, then bank.
    series: Vec<Series>,
    /// Lower end of the probability axis.
    ymin: f64,
    /// Whether some point has p = 0 (drawn with an open marker).
    any_zero: bool,
}

impl Data {
    fn collect(points: &[Point]) -> Data {
        let valid = drawable(points);

        let mut banks: Vec<String> = Vec::new();
        let mut kinds: Vec<KindStyle> = Vec::new();
        let mut bank_index: BTreeMap<&str, usize> = BTreeMap::new();
        for p in &valid {
            let name = p.bank.trim();
            if !bank_index.contains_key(name) {
                bank_index.insert(name, banks.len());
                banks.push(name.to_string());
                kinds.push(KindStyle::of(&p.kind));
            }
        }

        let levels = distinct(valid.iter().map(|p| p.disturbance));
        let faults = distinct(valid.iter().map(|p| p.fault));

        let mut groups: BTreeMap<(usize, usize), Vec<Obs>> = BTreeMap::new();
        let mut low = f64::INFINITY;
        let mut any_zero = false;
        for p in &valid {
            let level = levels
                .binary_search_by_key(&qkey(p.disturbance), |l| l.0)
                .unwrap_or(0);
            let bank = bank_index[p.bank.trim()];
            let ob = Obs::of(p);
            if p.p_error > 0.0 {
                low = low.min(p.p_error);
            } else {
                any_zero = true;
            }
            // A bar reaching zero is seen where its upper bound is above the lower end.
            match ob.ci {
                Some((lo, _)) if lo > 0.0 => low = low.min(lo),
                Some((_, hi)) if hi > 0.0 => low = low.min(hi),
                _ => {}
            }
            groups.entry((level, bank)).or_default().push(ob);
        }
        let series: Vec<Series> = groups
            .into_iter()
            .map(|((level, bank), mut obs)| {
                obs.sort_by(|a, b| a.fault.total_cmp(&b.fault));
                Series { level, bank, obs }
            })
            .collect();

        // The smallest positive probability or lower confidence bound (the upper bound where the
        // lower one is zero; 1 % when there is none), rounded down to a tick, within 0.1 % ..= 10 %.
        let m = if low.is_finite() { low } else { 0.01 };
        let ymin = TICKS
            .iter()
            .copied()
            .rfind(|&t| t <= m * (1.0 + 1e-9))
            .unwrap_or(TICKS[0])
            .min(YMIN_CAP);
        Data {
            banks,
            kinds,
            levels,
            faults,
            series,
            ymin,
            any_zero,
        }
    }
}

/// Placement of the shared legend.
struct Legend {
    x: f64,
    y: f64,
    w: f64,
    h: f64,
    /// Left ends of the bank columns, relative to the inner left edge of the legend.
    col_x: Vec<f64>,
    /// Rows of bank entries.
    rows: usize,
    /// Notes (confidence bars, open markers): width of each, and whether they share one row.
    notes: Vec<f64>,
    notes_one_row: bool,
}

/// Geometry of the canvas.
struct Layout {
    w: f64,
    h: f64,
    title: Vec<String>,
    /// Left end of the first panel's plot area, top of the plot areas, size of one plot area.
    px: f64,
    py: f64,
    pw: f64,
    ph: f64,
    panels: usize,
    /// Horizontal positions of the fault values: linear in the value or evenly spaced categories.
    axis: FaultAxis,
    /// Lower end of the probability axis.
    ymin: f64,
    /// Ticks drawn, and whether each is labelled.
    ticks: Vec<(f64, bool)>,
    legend: Legend,
}

/// A note of the legend, drawn with its sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Note {
    /// The line style of a kind of bank present.
    Kind(KindStyle),
    /// The confidence bar.
    Ci,
    /// The open marker of a zero probability.
    Zero,
}

impl Note {
    fn text(self) -> &'static str {
        match self {
            Note::Kind(k) => k.describe(),
            Note::Ci => "95 % confidence interval",
            Note::Zero => "no wrong decision observed (drawn at the bottom edge)",
        }
    }
}

/// The notes of the legend: the line style of every kind of bank present (Figure 3's convention),
/// the confidence bar and, when some probability is zero, the open marker.
fn notes(data: &Data) -> Vec<Note> {
    let mut v: Vec<Note> = KindStyle::ALL
        .into_iter()
        .filter(|k| data.kinds.contains(k))
        .map(Note::Kind)
        .collect();
    v.push(Note::Ci);
    if data.any_zero {
        v.push(Note::Zero);
    }
    v
}

impl Layout {
    fn new(data: &Data, opts: &CompareOptions) -> Layout {
        let pw = positive_or(opts.panel_width, 250.0).clamp(140.0, 4000.0);
        let ph = positive_or(opts.panel_height, 300.0).clamp(140.0, 4000.0);
        let panels = data.levels.len().max(1);

        // Ticks from the lower end up; only decades are labelled when 1-2-5 labels would crowd.
        let ymin = data.ymin;
        let decades = -ymin.log10();
        let crowded = ph * 2f64.log10() / decades < TICK_FONT * 1.4;
        let ticks: Vec<(f64, bool)> = TICKS
            .iter()
            .copied()
            .filter(|&t| t >= ymin * (1.0 - 1e-9))
            .map(|t| {
                let decade = (t.log10() - t.log10().round()).abs() < 1e-6;
                (t, !crowded || decade || t == ymin)
            })
            .collect();
        let tick_w = widest_tick_label(ticks.iter().map(|t| t.0));
        let px = MARGIN + AXIS_FONT + 12.0 + tick_w + 8.0;
        let block_w = panels as f64 * pw + (panels - 1) as f64 * PANEL_GAP;
        let mut w = (px + block_w + MARGIN).max(320.0);

        // Legend: bank entries row by row in aligned columns (as few rows as fit in the width of
        // the canvas, with the rows as evenly filled as possible), then the notes.
        let entry_w: Vec<f64> = data
            .banks
            .iter()
            .map(|b| LEGEND_SAMPLE + 8.0 + sans_width(&truncate(b, LEGEND_LABEL_CHARS), LEGEND_FONT))
            .collect();
        let note_w: Vec<f64> = notes(data)
            .iter()
            .map(|s| LEGEND_SAMPLE + 8.0 + sans_width(s.text(), LEGEND_FONT))
            .collect();
        let widest_note = note_w.iter().copied().fold(0.0, f64::max);
        let avail = w - 2.0 * MARGIN - 2.0 * LEGEND_PAD;
        let nb = entry_w.len().max(1);
        let columns = |cols: usize| -> Vec<f64> {
            (0..cols)
                .map(|c| entry_w.iter().skip(c).step_by(cols).copied().fold(0.0, f64::max))
                .collect()
        };
        let span = |widths: &[f64]| widths.iter().sum::<f64>() + LEGEND_COL_GAP * (widths.len() - 1) as f64;
        let col_widths = (1..=nb)
            .rev()
            .filter(|&cols| nb.div_ceil(nb.div_ceil(cols)) == cols)
            .map(columns)
            .find(|widths| widths.len() == 1 || span(widths) <= avail)
            .unwrap_or_else(|| columns(1));
        let rows = nb.div_ceil(col_widths.len());
        let banks_w = span(&col_widths);
        let mut col_x = Vec::with_capacity(col_widths.len());
        let mut cx = 0.0;
        for cw in &col_widths {
            col_x.push(cx);
            cx += cw + LEGEND_COL_GAP;
        }
        let row_notes_w = note_w.iter().sum::<f64>() + LEGEND_COL_GAP * (note_w.len() - 1) as f64;
        let notes_one_row = row_notes_w <= banks_w.max(avail);
        let inner = banks_w.max(if notes_one_row { row_notes_w } else { widest_note });
        let lw = inner + 2.0 * LEGEND_PAD;
        w = w.max(lw + 2.0 * MARGIN).ceil();
        let note_rows = if notes_one_row { 1 } else { note_w.len() };
        let lh = 2.0 * LEGEND_PAD + LEGEND_ROW * (rows + note_rows) as f64 + 6.0;

        let title = wrap_bold(&opts.title, TITLE_FONT, w - 2.0 * MARGIN);
        let top = below_title(title.len(), MARGIN, 12.0);
        let py = top + PANEL_FONT + 10.0;
        let below = 9.0 + TICK_FONT + 14.0 + AXIS_FONT + 16.0;
        let ly = py + ph + below;
        let h = (ly + lh + MARGIN).ceil();

        // Centre the legend under the panels, within the canvas.
        let centre = px + block_w / 2.0;
        let lx = (centre - lw / 2.0).min(w - MARGIN - lw).max(MARGIN);

        Layout {
            w,
            h,
            title,
            px,
            py,
            pw,
            ph,
            panels,
            axis: FaultAxis::new(&data.faults, pw, 0.1),
            ymin,
            ticks,
            legend: Legend {
                x: lx,
                y: ly,
                w: lw,
                h: lh,
                col_x,
                rows,
                notes: note_w,
                notes_one_row,
            },
        }
    }

    /// Left end of the plot area of panel `i`.
    fn panel_x(&self, i: usize) -> f64 {
        self.px + i as f64 * (self.pw + PANEL_GAP)
    }

    /// Horizontal offset of fault value `f` (one of the distinct faults) within a panel.
    fn x(&self, f: f64, faults: &[(i64, f64)]) -> f64 {
        self.axis.x(f, faults)
    }

    /// Bottom edge of the plot areas.
    fn bottom(&self) -> f64 {
        self.py + self.ph
    }

    /// Vertical position of probability `p` on the log scale, clamped to the plot area (so p = 0 is
    /// at the bottom edge).
    fn y(&self, p: f64) -> f64 {
        if p.is_nan() || p <= self.ymin {
            return self.bottom();
        }
        let lmin = self.ymin.log10();
        let t = ((p.min(1.0).log10() - lmin) / -lmin).clamp(0.0, 1.0);
        self.py + self.ph * (1.0 - t)
    }
}

/// Marker `shape` centred at (`x`, `y`) with extra attributes `attrs` and an optional tooltip.
fn marker(out: &mut String, shape: Shape, x: f64, y: f64, class: &str, attrs: &str, tip: &str) {
    let class = format!("{class} {}", shape.name());
    let _ = match shape {
        Shape::Circle => write!(
            out,
            "<circle class=\"{class}\" cx=\"{}\" cy=\"{}\" r=\"4.2\"{attrs}",
            num(x),
            num(y)
        ),
        _ => {
            let mut d = String::new();
            for (i, (dx, dy)) in shape.outline().into_iter().enumerate() {
                let _ = write!(
                    d,
                    "{}{} {}",
                    if i == 0 { 'M' } else { 'L' },
                    num(x + dx),
                    num(y + dy)
                );
            }
            write!(
                out,
                "<path class=\"{class}\" d=\"{d}Z\" stroke-linejoin=\"round\"{attrs}"
            )
        }
    };
    let end = if shape == Shape::Circle {
        "</circle>"
    } else {
        "</path>"
    };
    close_marker(out, end, tip);
}

/// A small document saying "no data".
fn no_data(opts: &CompareOptions) -> String {
    let w = 360.0;
    let title = wrap_bold(&opts.title, TITLE_FONT, w - 2.0 * MARGIN);
    let top = below_title(title.len(), MARGIN, 12.0);
    let h = (top + 60.0).ceil();
    let mut out = String::with_capacity(1024);
    head(&mut out, w, h, &title, &opts.title, UNTITLED);
    no_data_note(&mut out, w / 2.0, top + 30.0);
    out.push_str("</svg>");
    out
}

/// Draw every observer bank's probability of a wrong decision versus the fault size as small
/// multiples: one panel per disturbance level, as a self-contained SVG document.
///
/// The panels stand side by side in increasing order of the disturbance level, each titled
/// "disturbance 10 %" (for a level of `0.1`), and share one y axis: the error probability on a
/// logarithmic scale from 100 % down to a lower end chosen from the data (the smallest positive
/// probability or lower confidence bound, or upper bound of an interval reaching zero, rounded down
/// to a tick of the 1-2-5 sequence 0.1 %, 0.2 %, 0.5 %, 1 %, …, at least 0.1 % and at most 10 %),
/// labelled on the left of the first panel (decades only when the panels are too low for every
/// label). The x axis of every panel is the fault size in percent, with a tick at each distinct
/// fault value (linearly spaced when the labels fit, otherwise as evenly spaced categories).
///
/// Every bank is one line per panel through its points in order of fault size, drawn with its own
/// colour (the colour-blind-safe palette [`crate::palette::CATEGORICAL`], as in [`crate::figure`])
/// and marker shape (circle, square,
/// triangle, diamond, inverted triangle, cross, star; beyond seven banks the shapes shift against
/// the colours, beyond 49 the colours are generated), so no two banks look alike. The line style is
/// the bank's kind's, as in Figure 3: solid for interval observers (kinds `interval` and
/// `tang-interval`), dashed for Luenberger observers, dotted for every other kind (Kalman banks);
/// the kind of a bank is that of its first point. Every point carries a
/// vertical 95 % confidence bar with caps (a bar reaching below the axis runs to the bottom edge
/// without a cap) and a tooltip such as "bank, fault 10 %, disturbance 100 %: 3.0 % (95 %:
/// 2.9–3.1 %)". A probability of zero, which a log scale cannot show, is drawn at the bottom edge
/// with an open marker, as its tooltip says; a positive one below the lower end (under 0.1 %) is
/// drawn at the bottom edge with a filled marker, as its tooltip says too. The banks of one fault
/// are shifted a few pixels apart so their bars do not overlap. One legend below the panels lists
/// the banks in order of first appearance in the input (names compared with surrounding blanks
/// removed) in as few rows as fit, and explains the line styles of the kinds present, the bars and
/// the open markers.
///
/// Points whose fault, disturbance or probability is not finite are skipped; a confidence interval
/// with a non-finite bound is not drawn. With no drawable point the result is a small document
/// saying "no data". The result is always well-formed XML (all text escaped, characters XML
/// forbids replaced), and the same input always gives the same string; panel sizes that are not
/// positive finite numbers fall back to the defaults.
///
/// Document structure (for styling and inspection): panels are `<g class="panel">` with a
/// `data-disturbance` attribute, holding per bank a `<g class="series">` (with `data-bank`) of
/// confidence bars (`<path class="ci">`, the bar first: `M x top V bottom`) and a
/// `<polyline class="line">`, then per bank a `<g class="series-markers">` of markers with class
/// `marker`, the shape name and, for open ones, `zero`. Legend rows are `<g class="legend-entry">`.
///
/// Complexity: O(n log n + b²) time and O(n) space for n points of b banks (the b² is the choice
/// of the legend's columns).
///
/// ```
/// use dyndiag_draw::compare::{banks_svg, CompareOptions};
/// use dyndiag_draw::figure::Point;
/// let p = Point {
///     bank: "kalman".into(),
///     kind: "kalman".into(),
///     fault: 0.1,
///     disturbance: 0.5,
///     p_error: 0.03,
///     ci95: (0.029, 0.031),
/// };
/// let svg = banks_svg(&[p], &CompareOptions::default());
/// assert!(svg.starts_with("<svg"));
/// assert!(svg.contains("disturbance 50 %"));
/// assert!(svg.contains("kalman, fault 10 %, disturbance 50 %: 3.0 % (95 %: 2.9–3.1 %)"));
/// ```
pub fn banks_svg(points: &[Point], opts: &CompareOptions) -> String {
    let data = Data::collect(points);
    if data.series.is_empty() {
        return no_data(opts);
    }
    let lay = Layout::new(&data, opts);
    let mut out = String::with_capacity(8192 + 1200 * points.len());
    let o = &mut out;
    head(o, lay.w, lay.h, &lay.title, &opts.title, UNTITLED);

    let (top, bottom) = (lay.py, lay.bottom());
    let styles: Vec<Style> = data.kinds.iter().enumerate().map(|(i, &k)| style(i, k)).collect();
    let nb = data.banks.len();
    let dodge = (0.4 * lay.axis.min_gap(&data.faults, 0.0) / nb as f64).min(4.0);

    // Shared y axis: tick labels left of the first panel, caption at the far left.
    begin_tick_labels(o, "tick-labels y", " text-anchor=\"end\"");
    for &(t, labelled) in &lay.ticks {
        if labelled {
            text(o, lay.px - 8.0, lay.y(t) + TICK_FONT * 0.35, "", &pct(t));
        }
    }
    o.push_str("</g>");
    let block_w = lay.panels as f64 * lay.pw + (lay.panels - 1) as f64 * PANEL_GAP;
    axis_titles(
        o,
        lay.px + block_w / 2.0,
        bottom,
        MARGIN + AXIS_FONT - 2.0,
        top + lay.ph / 2.0,
        Y_TITLE,
    );

    let mut next = 0; // first series of the current panel
    for (pi, &(_, level)) in data.levels.iter().enumerate() {
        let left = lay.panel_x(pi);
        let right = left + lay.pw;
        let level_attr = esc(&trim_zeros(format!("{level:.6}")));
        let _ = write!(o, "<g class=\"panel\" data-disturbance=\"{level_attr}\">");
        let _ = write!(
            o,
            "<text class=\"panel-title\" x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"{}\" \
             font-weight=\"bold\" fill=\"#1a1a1a\">{}</text>",
            num(left + lay.pw / 2.0),
            num(top - 9.0),
            num(PANEL_FONT),
            esc(&format!("disturbance {}", pct(level)))
        );
        let fault_xs = || data.faults.iter().map(|f| left + lay.x(f.1, &data.faults));

        // Grid, frame and ticks.
        o.push_str("<g class=\"grid\" stroke=\"#e4e4e4\" stroke-width=\"1\" fill=\"none\">");
        for &(t, labelled) in &lay.ticks {
            if t < 1.0 && t > lay.ymin {
                let dash = if labelled { "" } else { " stroke-dasharray=\"2 3\"" };
                hline(o, left, right, lay.y(t), dash);
            }
        }
        vlines(o, fault_xs(), top, bottom);
        o.push_str("</g>");
        let frame = format!(
            "<rect class=\"frame\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" stroke=\"#9a9a9a\"/>",
            num(left),
            num(top),
            num(lay.pw),
            num(lay.ph)
        );
        begin_axes(o, (left, top), (right, bottom), &frame);
        for &(t, _) in &lay.ticks {
            hline(o, left - 4.0, left, lay.y(t), "");
        }
        vlines(o, fault_xs(), bottom, bottom + 5.0);
        o.push_str("</g>");
        begin_tick_labels(o, "tick-labels x", " text-anchor=\"middle\"");
        fault_labels(o, &data.faults, |f| left + lay.x(f, &data.faults), bottom, "");
        o.push_str("</g>");

        // The lines of this panel.
        let end = next + data.series[next..].iter().take_while(|s| s.level == pi).count();
        let here = &data.series[next..end];
        next = end;
        let coords = |s: &Series| -> Vec<(f64, f64)> {
            let shift = (s.bank as f64 - (nb as f64 - 1.0) / 2.0) * dodge;
            s.obs
                .iter()
                .map(|ob| (left + lay.x(ob.fault, &data.faults) + shift, lay.y(ob.p)))
                .collect()
        };

        // Bars and lines of all banks under the markers of all banks.
        for s in here {
            let st = &styles[s.bank];
            let name = &data.banks[s.bank];
            let pts = coords(s);
            let _ = write!(
                o,
                "<g class=\"series\" data-bank=\"{}\" data-disturbance=\"{level_attr}\">",
                esc(name)
            );
            begin_ci_bars(o, &st.colour);
            for (ob, &(x, _)) in s.obs.iter().zip(&pts) {
                if let Some((lo, hi)) = ob.ci {
                    let (y1, y2) = (lay.y(hi), lay.y(lo));
                    let mut d = format!("M{} {}V{}", num(x), num(y1), num(y2));
                    let cap = |d: &mut String, y: f64| {
                        let _ = write!(d, "M{} {}H{}", num(x - CAP_HALF), num(y), num(x + CAP_HALF));
                    };
                    cap(&mut d, y1);
                    if lo > lay.ymin {
                        cap(&mut d, y2);
                    }
                    let _ = write!(o, "<path class=\"ci\" d=\"{d}\"/>");
                }
            }
            o.push_str("</g>");
            let tip = format!("{name}, disturbance {}", pct(level));
            polyline(o, "line", &pts, &st.line(), &tip);
            o.push_str("</g>");
        }
        for s in here {
            let st = &styles[s.bank];
            let name = &data.banks[s.bank];
            let _ = write!(
                o,
                "<g class=\"series-markers\" data-bank=\"{}\" data-disturbance=\"{level_attr}\">",
                esc(name)
            );
            for (ob, (x, y)) in s.obs.iter().zip(coords(s)) {
                let ci = match ob.ci {
                    Some((lo, hi)) => {
                        format!(
                            " (95 %: {}–{})",
                            pct_fixed(lo).trim_end_matches(" %"),
                            pct_fixed(hi)
                        )
                    }
                    None => String::new(),
                };
                let note = if ob.p <= 0.0 {
                    "; no wrong decision observed, drawn at the bottom edge"
                } else if ob.p < lay.ymin {
                    "; below the axis, drawn at the bottom edge"
                } else {
                    ""
                };
                let tip = format!(
                    "{name}, fault {}, disturbance {}: {}{ci}{note}",
                    pct(ob.fault),
                    pct(level),
                    pct_fixed(ob.p)
                );
                let open = ob.p <= 0.0;
                let class = if open { "marker zero" } else { "marker" };
                marker(o, st.shape, x, y, class, &marker_attrs(&st.colour, open), &tip);
            }
            o.push_str("</g>");
        }
        o.push_str("</g>");
    }

    legend(o, &lay, &data, &styles);
    o.push_str("</svg>");
    out
}

/// The shared legend: one entry per bank in columns, then the notes.
fn legend(o: &mut String, lay: &Layout, data: &Data, styles: &[Style]) {
    let lg = &lay.legend;
    begin_legend(o, lg.x, lg.y, lg.w, lg.h);
    let row_y = |r: usize| lg.y + LEGEND_PAD + LEGEND_ROW * (r as f64 + 0.5);
    for (i, (name, st)) in data.banks.iter().zip(styles).enumerate() {
        let cols = lg.col_x.len();
        let sx = lg.x + LEGEND_PAD + lg.col_x[i % cols];
        let r = i / cols;
        let y = row_y(r);
        begin_legend_entry(o, name, sx, sx + LEGEND_SAMPLE, y, &st.line());
        marker(
            o,
            st.shape,
            sx + LEGEND_SAMPLE / 2.0,
            y,
            "legend-marker",
            &marker_attrs(&st.colour, false),
            "",
        );
        legend_label(
            o,
            sx + LEGEND_SAMPLE + 8.0,
            y,
            &truncate(name, LEGEND_LABEL_CHARS),
        );
    }

    // Notes below a separator.
    let sep = lg.y + LEGEND_PAD + LEGEND_ROW * lg.rows as f64 + 3.0;
    hline(
        o,
        lg.x + LEGEND_PAD,
        lg.x + lg.w - LEGEND_PAD,
        sep,
        " stroke=\"#e0e0e0\" stroke-width=\"1\"",
    );
    let mut sx = lg.x + LEGEND_PAD;
    let mut r = lg.rows;
    for (k, (note, w)) in notes(data).iter().zip(&lg.notes).enumerate() {
        if k > 0 && !lg.notes_one_row {
            sx = lg.x + LEGEND_PAD;
            r += 1;
        }
        let y = row_y(r) + 6.0;
        let cx = sx + LEGEND_SAMPLE / 2.0;
        o.push_str("<g class=\"legend-note\">");
        match note {
            Note::Kind(kind) => {
                let attrs = format!(
                    " class=\"legend-line\" stroke=\"#555555\" stroke-width=\"{}\"{}",
                    num(kind.width()),
                    kind.dash()
                );
                hline(o, sx, sx + LEGEND_SAMPLE, y, &attrs);
            }
            Note::Ci => legend_ci_sample(o, cx, y),
            Note::Zero => marker(
                o,
                Shape::Circle,
                cx,
                y,
                "legend-marker",
                &marker_attrs("#555555", true),
                "",
            ),
        }
        legend_label(o, sx + LEGEND_SAMPLE + 8.0, y, note.text());
        sx += w + LEGEND_COL_GAP;
    }
    o.push_str("</g>");
}
