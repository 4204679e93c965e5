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

pub(crate) const SANS: &str = "system-ui,-apple-system,'Segoe UI',Helvetica,Arial,'DejaVu Sans',sans-serif";

/// Caption of the x axis.
const X_TITLE: &str = "fault size (change of the diagnosed parameter)";
/// Caption of the y axis.
const Y_TITLE: &str = "probability of a wrong decision";

/// Colour-blind-safe colours of the disturbance levels, in increasing order of the level.
pub(crate) const PALETTE: [&str; 7] = [
    "#0072b2", // blue
    "#009e73", // bluish green
    "#d55e00", // vermillion
    "#cc79a7", // reddish purple
    "#e69f00", // orange
    "#56b4e9", // sky blue
    "#332288", // indigo
];

const TITLE_FONT: f64 = 15.0;
const AXIS_FONT: f64 = 12.5;
const TICK_FONT: f64 = 11.5;
const LEGEND_FONT: f64 = 11.5;
const LEGEND_ROW: f64 = 19.0;
const LEGEND_PAD: f64 = 10.0;
const LEGEND_SAMPLE: f64 = 34.0;
const LEGEND_LABEL_CHARS: usize = 44;
const MIN_PLOT_W: f64 = 300.0;
const MIN_PLOT_H: f64 = 220.0;
const CAP_HALF: f64 = 3.0;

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
}

/// A finite observation of one series.
struct Obs {
    fault: f64,
    p: f64,
    ci: Option<(f64, f64)>,
}

/// One line: a bank at a disturbance level.
struct Series {
    bank: String,
    kind_name: String,
    kind: Kind,
    disturbance: f64,
    level: usize,
    obs: Vec<Obs>,
}

/// The valid part of the input, grouped into series.
struct Data {
    series: Vec<Series>,
    /// Distinct fault sizes, ascending: (key, value).
    faults: Vec<(i64, f64)>,
    /// Upper end of the y axis.
    ymax: f64,
}

/// A key identifying values equal up to 1e-9 (to merge values that differ by rounding noise).
pub(crate) fn qkey(v: f64) -> i64 {
    (v * 1e9).round() as i64
}

impl Data {
    fn collect(points: &[Point]) -> Data {
        let ok = |p: &Point| p.fault.is_finite() && p.disturbance.is_finite() && p.p_error.is_finite();
        let valid: Vec<&Point> = points.iter().filter(|p| ok(p)).collect();

        let mut level_keys: Vec<i64> = valid.iter().map(|p| qkey(p.disturbance)).collect();
        level_keys.sort_unstable();
        level_keys.dedup();

        let mut faults: Vec<(i64, f64)> = valid.iter().map(|p| (qkey(p.fault), p.fault)).collect();
        faults.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        faults.dedup_by_key(|f| f.0);

        let mut groups: BTreeMap<(Kind, String, String, i64), Series> = BTreeMap::new();
        let mut upper: f64 = 0.0;
        for p in valid {
            let kind = Kind::parse(&p.kind);
            let dkey = qkey(p.disturbance);
            let level = level_keys.binary_search(&dkey).unwrap_or(0);
            let ci = if p.ci95.0.is_finite() && p.ci95.1.is_finite() {
                Some((p.ci95.0.min(p.ci95.1), p.ci95.0.max(p.ci95.1)))
            } else {
                None
            };
            upper = upper.max(p.p_error);
            if let Some((_, hi)) = ci {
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
            });
            s.obs.push(Obs {
                fault: p.fault,
                p: p.p_error,
                ci,
            });
        }
        let mut series: Vec<Series> = groups.into_values().collect();
        for s in &mut series {
            s.obs.sort_by(|a, b| a.fault.total_cmp(&b.fault));
        }

        // 0 .. max · 1.1, rounded up to a tenth, at least 0.5 and at most 1.
        let raw = (upper.clamp(0.0, 1.0) * 1.1 * 10.0 - 1e-9).ceil() / 10.0;
        let ymax = raw.clamp(0.5, 1.0);
        Data { series, faults, ymax }
    }
}

/// Colour of disturbance level `i` of `n`.
fn level_colour(i: usize) -> String {
    if let Some(c) = PALETTE.get(i) {
        return (*c).to_string();
    }
    // Beyond the palette: hues spaced by the golden angle, dark enough for white paper.
    let k = (i - PALETTE.len()) as f64;
    let hue = (k * 137.507_764 + 20.0) % 360.0;
    let light = if (i - PALETTE.len()).is_multiple_of(2) {
        0.38
    } else {
        0.50
    };
    hsl_hex(hue, 0.70, light)
}

pub(crate) fn hsl_hex(h: f64, s: f64, l: f64) -> String {
    let c = (1.0 - (2.0 * l - 1.0).abs()) * s;
    let hp = h / 60.0;
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = l - c / 2.0;
    let byte = |v: f64| ((v + m).clamp(0.0, 1.0) * 255.0).round() as u8;
    format!("#{:02x}{:02x}{:02x}", byte(r), byte(g), byte(b))
}

/// Escape text for XML character data and attribute values: `& < > " '` become entities, characters
/// XML 1.0 forbids become U+FFFD.
pub(crate) fn esc(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(' '),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

/// A number for attributes: at most two decimals, no trailing zeros, never `-0`.
pub(crate) fn num(x: f64) -> String {
    let r = (x * 100.0).round() / 100.0;
    let r = if r == 0.0 || !r.is_finite() { 0.0 } else { r };
    trim_zeros(format!("{r:.2}"))
}

pub(crate) fn trim_zeros(mut s: String) -> String {
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" { "0".to_string() } else { s }
}

/// A fraction as a percentage label, e.g. `0.1` → `"10 %"`, `0.125` → `"12.5 %"`.
pub(crate) fn pct(frac: f64) -> String {
    let v = (frac * 100.0 * 100.0).round() / 100.0;
    let v = if v == 0.0 { 0.0 } else { v };
    format!("{} %", trim_zeros(format!("{v:.2}")))
}

/// Rough width of `s` in a proportional sans-serif font of size `size`.
pub(crate) fn text_width(s: &str, size: f64) -> f64 {
    s.chars()
        .map(|c| match c {
            'i' | 'j' | 'l' | '.' | ',' | ':' | ';' | '\'' | '|' | '!' | 'I' => 0.28,
            ' ' | 'f' | 't' | 'r' | '(' | ')' | '[' | ']' | '-' | '/' => 0.35,
            'm' | 'w' | 'M' | 'W' | '%' | '@' => 0.88,
            'A'..='Z' => 0.68,
            '0'..='9' => 0.57,
            c if c.is_ascii() => 0.55,
            c if is_wide(c) => 1.05,
            _ => 0.62,
        })
        .sum::<f64>()
        * size
        * 1.08
}

fn is_wide(c: char) -> bool {
    matches!(c as u32,
        0x1100..=0x115F | 0x2E80..=0xA4CF | 0xAC00..=0xD7A3 | 0xF900..=0xFAFF | 0xFE30..=0xFE4F
        | 0xFF00..=0xFF60 | 0xFFE0..=0xFFE6 | 0x1F300..=0x1FAFF | 0x20000..=0x3FFFD)
}

/// `s` cut to at most `n` characters, with an ellipsis when cut.
pub(crate) fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(n.saturating_sub(1)).collect();
        t.push('\u{2026}');
        t
    }
}

/// Greedy word wrap of `s` in bold type into lines no wider than `max` pixels (a single long word
/// overflows).
pub(crate) fn wrap_bold(s: &str, size: f64, max: f64) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for word in s.split_whitespace() {
        let cand = if cur.is_empty() {
            word.to_string()
        } else {
            format!("{cur} {word}")
        };
        if !cur.is_empty() && text_width(&cand, size) * 1.12 > max {
            lines.push(std::mem::replace(&mut cur, word.to_string()));
        } else {
            cur = cand;
        }
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    lines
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
    linear: Option<(f64, f64)>,
    ymax: f64,
    ystep: f64,
}

impl Layout {
    fn new(data: &Data, opts: &FigureOptions) -> Layout {
        let ok = |v: f64, d: f64| if v.is_finite() && v > 0.0 { v } else { d };
        let min_w = ok(opts.width, 760.0).clamp(320.0, 20_000.0);
        let min_h = ok(opts.height, 480.0).clamp(240.0, 20_000.0);

        let ymax = data.ymax;
        let ystep = if ymax > 0.5 + 1e-9 { 0.1 } else { 0.05 };
        let tick_w = (0..=((ymax / ystep).round() as usize))
            .map(|i| text_width(&pct(i as f64 * ystep), TICK_FONT))
            .fold(0.0, f64::max);
        let px = 14.0 + AXIS_FONT + 12.0 + tick_w + 8.0;
        let right = 16.0;
        let bottom = 14.0 + TICK_FONT + 14.0 + AXIS_FONT + 12.0;

        let (lw, lh) = if data.series.is_empty() {
            (0.0, 0.0)
        } else {
            let text = data
                .series
                .iter()
                .map(|s| text_width(&truncate(&label(s), LEGEND_LABEL_CHARS), LEGEND_FONT))
                .fold(text_width("95 % confidence interval", LEGEND_FONT), f64::max);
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
        let py = if title.is_empty() {
            20.0
        } else {
            14.0 + TITLE_FONT * 1.3 * title.len() as f64 + 14.0
        };
        let h = min_h.max(py + MIN_PLOT_H.max(lh) + bottom).ceil();
        let ph = h - py - bottom;

        let mut lay = Layout {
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
            linear: None,
            ymax,
            ystep,
        };
        lay.linear = lay.choose_linear(&data.faults);
        lay
    }

    /// A linear fault axis when neighbouring ticks stay far enough apart for their labels.
    fn choose_linear(&self, faults: &[(i64, f64)]) -> Option<(f64, f64)> {
        if faults.len() < 2 {
            return None;
        }
        let lo = faults[0].1;
        let hi = faults[faults.len() - 1].1;
        let pad = (hi - lo) * 0.08;
        let (a, b) = (lo - pad, hi + pad);
        if !(b - a).is_finite() || b - a <= 0.0 {
            return None;
        }
        let widest = faults
            .iter()
            .map(|f| text_width(&pct(f.1), TICK_FONT))
            .fold(0.0, f64::max);
        let need = (widest + 10.0).max(40.0);
        let ok = faults
            .windows(2)
            .all(|p| (p[1].1 - p[0].1) / (b - a) * self.pw >= need);
        ok.then_some((a, b))
    }

    /// Horizontal position of fault value `f` (one of the distinct faults).
    fn x(&self, f: f64, faults: &[(i64, f64)]) -> f64 {
        match self.linear {
            Some((a, b)) => self.px + (f - a) / (b - a) * self.pw,
            None => {
                let n = faults.len().max(1) as f64;
                let i = faults.binary_search_by_key(&qkey(f), |t| t.0).unwrap_or(0) as f64;
                self.px + self.pw * (i + 0.5) / n
            }
        }
    }

    /// Vertical position of probability `p`, clamped to the plot area.
    fn y(&self, p: f64) -> f64 {
        let t = (p / self.ymax).clamp(0.0, 1.0);
        self.py + self.ph * (1.0 - t)
    }

    /// Smallest horizontal distance between neighbouring fault ticks.
    fn min_gap(&self, faults: &[(i64, f64)]) -> f64 {
        let xs: Vec<f64> = faults.iter().map(|f| self.x(f.1, faults)).collect();
        xs.windows(2).map(|p| p[1] - p[0]).fold(self.pw / 2.0, f64::min)
    }
}

/// Marker of a kind centred at (`x`, `y`), with extra attributes `attrs` and an optional tooltip.
fn marker(out: &mut String, kind: Kind, x: f64, y: f64, class: &str, attrs: &str, tip: &str) {
    let tip = if tip.is_empty() {
        String::new()
    } else {
        format!("<title>{}</title>", esc(tip))
    };
    let close = if tip.is_empty() {
        "/>".to_string()
    } else {
        format!(">{tip}")
    };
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
    out.push_str(&close);
    if !tip.is_empty() {
        out.push_str(end);
    }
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
/// use dyndiag_campaign::figure::{figure3_svg, FigureOptions, Point};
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

    let _ = write!(
        o,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" \
         viewBox=\"0 0 {w} {h}\" font-family=\"{SANS}\" role=\"img\">",
        w = num(lay.w),
        h = num(lay.h)
    );
    let heading = if opts.title.trim().is_empty() {
        "Error probability versus fault size".to_string()
    } else {
        opts.title.split_whitespace().collect::<Vec<_>>().join(" ")
    };
    let _ = write!(o, "<title>{}</title>", esc(&heading));
    let _ = write!(
        o,
        "<rect class=\"background\" x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"#ffffff\"/>",
        num(lay.w),
        num(lay.h)
    );

    // Title.
    if !lay.title.is_empty() {
        let _ = write!(
            o,
            "<text class=\"title\" x=\"{}\" text-anchor=\"middle\" font-size=\"{}\" \
             font-weight=\"bold\" fill=\"#1a1a1a\">",
            num(lay.w / 2.0),
            num(TITLE_FONT)
        );
        for (i, line) in lay.title.iter().enumerate() {
            let _ = write!(
                o,
                "<tspan x=\"{}\" y=\"{}\">{}</tspan>",
                num(lay.w / 2.0),
                num(14.0 + TITLE_FONT * (1.0 + 1.3 * i as f64)),
                esc(line)
            );
        }
        o.push_str("</text>");
    }

    let (left, top, right, bottom) = (lay.px, lay.py, lay.px + lay.pw, lay.py + lay.ph);

    // Grid.
    let nticks = (lay.ymax / lay.ystep).round() as usize;
    o.push_str("<g class=\"grid\" stroke=\"#e4e4e4\" stroke-width=\"1\" fill=\"none\">");
    for i in 1..=nticks {
        let y = lay.y(i as f64 * lay.ystep);
        let _ = write!(
            o,
            "<line x1=\"{}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\"/>",
            num(left),
            num(right),
            y = num(y)
        );
    }
    for f in &data.faults {
        let x = lay.x(f.1, &data.faults);
        let _ = write!(
            o,
            "<line x1=\"{x}\" y1=\"{}\" x2=\"{x}\" y2=\"{}\"/>",
            num(top),
            num(bottom),
            x = num(x)
        );
    }
    o.push_str("</g>");

    // Axes, ticks and tick labels.
    let _ = write!(
        o,
        "<g class=\"axes\" stroke=\"#333333\" stroke-width=\"1\" fill=\"none\">\
         <path d=\"M{l} {t}V{b}H{r}\"/>",
        l = num(left),
        t = num(top),
        b = num(bottom),
        r = num(right)
    );
    for i in 0..=nticks {
        let y = num(lay.y(i as f64 * lay.ystep));
        let _ = write!(
            o,
            "<line x1=\"{}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\"/>",
            num(left - 5.0),
            num(left)
        );
    }
    for f in &data.faults {
        let x = num(lay.x(f.1, &data.faults));
        let _ = write!(
            o,
            "<line x1=\"{x}\" y1=\"{}\" x2=\"{x}\" y2=\"{}\"/>",
            num(bottom),
            num(bottom + 5.0)
        );
    }
    o.push_str("</g>");

    let _ = write!(
        o,
        "<g class=\"tick-labels\" font-size=\"{}\" fill=\"#333333\">",
        num(TICK_FONT)
    );
    for i in 0..=nticks {
        let v = i as f64 * lay.ystep;
        let _ = write!(
            o,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>",
            num(left - 8.0),
            num(lay.y(v) + TICK_FONT * 0.35),
            esc(&pct(v))
        );
    }
    // Thin out fault labels that would collide.
    let mut last_end = f64::NEG_INFINITY;
    for f in &data.faults {
        let x = lay.x(f.1, &data.faults);
        let text = pct(f.1);
        let half = text_width(&text, TICK_FONT) / 2.0;
        if x - half < last_end + 6.0 {
            continue;
        }
        last_end = x + half;
        let _ = write!(
            o,
            "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
            num(x),
            num(bottom + 9.0 + TICK_FONT),
            esc(&text)
        );
    }
    o.push_str("</g>");

    // Axis titles.
    let _ = write!(
        o,
        "<g class=\"axis-titles\" font-size=\"{}\" fill=\"#1a1a1a\" text-anchor=\"middle\">\
         <text x=\"{}\" y=\"{}\">{}</text>\
         <text x=\"{x}\" y=\"{y}\" transform=\"rotate(-90 {x} {y})\">{}</text></g>",
        num(AXIS_FONT),
        num(left + lay.pw / 2.0),
        num(bottom + 9.0 + TICK_FONT + 14.0 + AXIS_FONT),
        esc(X_TITLE),
        esc(Y_TITLE),
        x = num(14.0 + AXIS_FONT),
        y = num(top + lay.ph / 2.0),
    );

    if data.series.is_empty() {
        let _ = write!(
            o,
            "<text class=\"no-data\" x=\"{}\" y=\"{}\" text-anchor=\"middle\" font-size=\"{}\" \
             font-style=\"italic\" fill=\"#777777\">no data</text>",
            num(left + lay.pw / 2.0),
            num(top + lay.ph / 2.0),
            num(AXIS_FONT + 1.0)
        );
        o.push_str("</svg>");
        return out;
    }

    // Data: confidence bars under lines under markers, series by series.
    let n = data.series.len();
    let dodge = (0.35 * lay.min_gap(&data.faults) / n as f64).min(5.0);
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

        let _ = write!(
            o,
            "<g class=\"ci-bars\" stroke=\"{colour}\" stroke-width=\"1.1\" fill=\"none\" stroke-opacity=\"0.85\">"
        );
        for (ob, &(x, _)) in s.obs.iter().zip(&pts) {
            if let Some((lo, hi)) = ob.ci {
                let (y1, y2) = (lay.y(hi), lay.y(lo));
                let _ = write!(
                    o,
                    "<path class=\"ci\" d=\"M{a} {y1}H{c}M{x} {y1}V{y2}M{a} {y2}H{c}\"/>",
                    a = num(x - CAP_HALF),
                    c = num(x + CAP_HALF),
                    x = num(x),
                    y1 = num(y1),
                    y2 = num(y2)
                );
            }
        }
        o.push_str("</g>");

        let coords: Vec<String> = pts
            .iter()
            .map(|&(x, y)| format!("{},{}", num(x), num(y)))
            .collect();
        let _ = write!(
            o,
            "<polyline class=\"line {}\" points=\"{}\" fill=\"none\" stroke=\"{colour}\" \
             stroke-width=\"{}\" stroke-linejoin=\"round\"{}><title>{}</title></polyline>",
            s.kind.class(),
            coords.join(" "),
            num(s.kind.width()),
            s.kind.dash(),
            esc(&name)
        );

        let attrs = format!(" fill=\"{colour}\" stroke=\"#ffffff\" stroke-width=\"0.8\"");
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
    let _ = write!(
        o,
        "<g class=\"legend\" font-size=\"{}\" fill=\"#1a1a1a\">\
         <rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" rx=\"3\" fill=\"#ffffff\" \
         stroke=\"#c8c8c8\" stroke-width=\"1\"/>",
        num(LEGEND_FONT),
        num(lay.lx),
        num(lay.ly),
        num(lay.lw),
        num(lay.lh)
    );
    let sx = lay.lx + LEGEND_PAD;
    let tx = sx + LEGEND_SAMPLE + 8.0;
    let row_y = |i: usize| lay.ly + LEGEND_PAD + LEGEND_ROW * (i as f64 + 0.5);
    for (i, s) in data.series.iter().enumerate() {
        let colour = level_colour(s.level);
        let y = row_y(i);
        let full = label(s);
        let shown = truncate(&full, LEGEND_LABEL_CHARS);
        let _ = write!(
            o,
            "<g class=\"legend-entry\"><title>{}</title><line class=\"legend-line\" x1=\"{}\" y1=\"{y}\" \
             x2=\"{}\" y2=\"{y}\" stroke=\"{colour}\" stroke-width=\"{}\"{}/>",
            esc(&full),
            num(sx),
            num(sx + LEGEND_SAMPLE),
            num(s.kind.width()),
            s.kind.dash(),
            y = num(y)
        );
        let attrs = format!(" fill=\"{colour}\" stroke=\"#ffffff\" stroke-width=\"0.8\"");
        marker(
            o,
            s.kind,
            sx + LEGEND_SAMPLE / 2.0,
            y,
            "legend-marker",
            &attrs,
            "",
        );
        let _ = write!(
            o,
            "<text x=\"{}\" y=\"{}\">{}</text></g>",
            num(tx),
            num(y + LEGEND_FONT * 0.35),
            esc(&shown)
        );
    }
    // Explanation of the bars, below a separator.
    let sep = lay.ly + LEGEND_PAD + LEGEND_ROW * n as f64 + 3.0;
    let y = row_y(n) + 6.0;
    let cx = sx + LEGEND_SAMPLE / 2.0;
    let _ = write!(
        o,
        "<g class=\"legend-ci\"><line x1=\"{}\" y1=\"{s}\" x2=\"{}\" y2=\"{s}\" stroke=\"#e0e0e0\" \
         stroke-width=\"1\"/><path d=\"M{a} {y1}H{c}M{x} {y1}V{y2}M{a} {y2}H{c}\" stroke=\"#555555\" \
         stroke-width=\"1.1\" fill=\"none\"/><text x=\"{}\" y=\"{}\">95 % confidence interval</text></g>",
        num(lay.lx + LEGEND_PAD),
        num(lay.lx + lay.lw - LEGEND_PAD),
        num(tx),
        num(y + LEGEND_FONT * 0.35),
        s = num(sep),
        a = num(cx - CAP_HALF),
        c = num(cx + CAP_HALF),
        x = num(cx),
        y1 = num(y - 6.5),
        y2 = num(y + 6.5)
    );
    o.push_str("</g></svg>");
    out
}

/// The figure's points of a campaign's results (one per bank and cell).
pub fn points(r: &crate::campaign::Results) -> Vec<Point> {
    r.cells
        .iter()
        .map(|c| Point {
            bank: c.bank.clone(),
            kind: c.kind.clone(),
            fault: c.fault,
            disturbance: c.disturbance,
            p_error: c.p_error,
            ci95: (c.ci95[0], c.ci95[1]),
        })
        .collect()
}

/// The points of the paper's Figure 3: the cells of the banks of the paper's kinds (`luenberger`
/// and `interval`), or of every bank when there is none of those kinds. With more banks, the
/// comparison of [`crate::compare::banks_svg`] stays readable where this figure would not.
pub fn paper_points(r: &crate::campaign::Results) -> Vec<Point> {
    let all = points(r);
    let paper: Vec<Point> = all
        .iter()
        .filter(|p| Kind::parse(&p.kind) != Kind::Other)
        .cloned()
        .collect();
    if paper.is_empty() { all } else { paper }
}
