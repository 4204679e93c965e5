//! The plot of one simulated run (`dyndiag simulate --svg`): panels sharing the time axis — the
//! measured output with each interval bank's output envelopes, each Luenberger bank's residuals (a
//! panel per output and bank when there are several outputs), and the true hypothesis with every
//! bank's decision over time.

use std::fmt::Write as _;

use crate::chart::{
    AXIS_FONT, LineStyle, TICK_FONT, begin_axes, begin_legend, begin_legend_entry, begin_tick_labels,
    below_title, head, hline, legend_label, no_data_note, polyline, text, vlines,
};
use crate::palette::categorical as colour;
use crate::text::{num, sans_width, trim_zeros, truncate, xml_escape_line as esc};

/// One bank of the plot: its name, kind and what its run over the plotted trajectory recorded, per
/// sample (as `dyndiag_functional::bank::Trace` holds it). A bank without envelopes gets no envelope
/// panel, one without residuals no residual panel, and one without the decisions of every sample
/// an empty decision lane.
#[derive(Clone, Copy, Debug)]
pub struct PlotBank<'a> {
    /// The bank's name.
    pub name: &'a str,
    /// Its kind (`interval`, `luenberger`, …), shown in the panel titles.
    pub kind: &'a str,
    /// The sample of its first decision (the end of its guard); `None` when it never decides.
    pub first_decision: Option<usize>,
    /// The output envelopes `(y_lo, y_hi)` of every hypothesis at each sample, hypothesis after
    /// hypothesis, output after output (`[i · q + c]`); empty when the bank has none.
    pub envelopes: &'a [Vec<(f64, f64)>],
    /// The residual `y − H x̂` of every hypothesis at each sample, in the same order; empty when the
    /// bank has none.
    pub residuals: &'a [Vec<f64>],
    /// The bank's decision in force at each sample (`None` before the first, or undetermined);
    /// empty when not recorded.
    pub decision: &'a [Option<usize>],
}

/// What [`run_svg`] draws.
#[derive(Clone, Debug)]
pub struct RunPlot<'a> {
    /// The title (drawn at the top and the document's accessible title).
    pub title: String,
    /// Sample times.
    pub t: &'a [f64],
    /// The measured outputs at each sample: one value a sample for one output, else as many as
    /// `outputs` names, sample after sample.
    pub y: &'a [f64],
    /// The names of the outputs, one per output (one output: its panels say `y`, whatever its
    /// name).
    pub outputs: &'a [String],
    /// The true hypothesis at each sample (index into `hypotheses`).
    pub truth: &'a [usize],
    /// The hypotheses' names: nominal first.
    pub hypotheses: &'a [String],
    /// The noise bound `V` of each output (drawn as ±V around a Luenberger residual's zero).
    pub noise_bounds: &'a [f64],
    /// The banks, in the plant file's order.
    pub banks: Vec<PlotBank<'a>>,
}

const WIDTH: f64 = 1000.0;
const RIGHT: f64 = 230.0;
const PLOT_H: f64 = 160.0;
const PANEL_GAP: f64 = 44.0;
const LANE_H: f64 = 20.0;
const LANE_GAP: f64 = 6.0;
const LEGEND_ROW: f64 = 18.0;
const LEGEND_PAD: f64 = 8.0;
const LEGEND_SAMPLE: f64 = 26.0;
const LABEL_CHARS: usize = 26;
const OUTPUT_COLOUR: &str = "#1a1a1a";
const UNDETERMINED: &str = "#9a9a9a";
const WRONG: &str = "#b2182b";

/// A step of 1, 2 or 5 times a power of ten giving about `target` intervals over `span`.
fn nice_step(span: f64, target: f64) -> f64 {
    let raw = span / target;
    let mag = 10f64.powf(raw.log10().floor());
    let norm = raw / mag;
    let k = if norm < 1.5 {
        1.0
    } else if norm < 3.5 {
        2.0
    } else if norm < 7.5 {
        5.0
    } else {
        10.0
    };
    k * mag
}

/// Ticks of step `nice_step(hi − lo, target)` within `[lo, hi]`, and that step.
fn ticks(lo: f64, hi: f64, target: f64) -> (Vec<f64>, f64) {
    let step = nice_step(hi - lo, target);
    if !(step.is_finite() && step > 0.0) {
        return (vec![lo], 1.0);
    }
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    let v = (first..=last.min(first + 50))
        .map(|i| i as f64 * step)
        .map(|v| if v.abs() < step * 1e-9 { 0.0 } else { v })
        .collect();
    (v, step)
}

/// A tick label of `v` on an axis of step `step`: as many decimals as the step needs.
fn tick_label(v: f64, step: f64) -> String {
    let decimals = (-step.log10().floor()).clamp(0.0, 12.0) as usize;
    trim_zeros(format!("{v:.decimals$}"))
}

/// The power of ten (a multiple of 3) that brings `max_abs` into `[1, 1000)`: `0` for values in
/// `[0.1, 10⁴)`, which read well as they are.
fn engineering_exponent(max_abs: f64) -> i32 {
    if !(max_abs.is_finite() && max_abs > 0.0) || (0.1..1e4).contains(&max_abs) {
        return 0;
    }
    (max_abs.log10() / 3.0).floor() as i32 * 3
}

/// `×10^e` in superscript digits (empty for `e = 0`).
fn times_ten(e: i32) -> String {
    if e == 0 {
        return String::new();
    }
    let sup: String = e
        .to_string()
        .chars()
        .map(|c| match c {
            '-' => '⁻',
            '0' => '⁰',
            '1' => '¹',
            '2' => '²',
            '3' => '³',
            '4' => '⁴',
            '5' => '⁵',
            '6' => '⁶',
            '7' => '⁷',
            '8' => '⁸',
            _ => '⁹',
        })
        .collect();
    format!(" (×10{sup})")
}

/// A vertical axis: its value range and the plot area's vertical extent.
#[derive(Clone, Copy)]
struct VAxis {
    lo: f64,
    hi: f64,
    top: f64,
    bottom: f64,
}

impl VAxis {
    /// The vertical position of `v`, kept within a margin of the plot area (the data are clipped to
    /// it; the margin keeps far-off values from writing huge coordinates).
    fn y(&self, v: f64) -> f64 {
        let y = self.bottom - (v - self.lo) / (self.hi - self.lo) * (self.bottom - self.top);
        y.clamp(self.top - 40.0, self.bottom + 40.0)
    }
}

/// The horizontal layout shared by every panel.
struct Frame {
    left: f64,
    right: f64,
    t0: f64,
    t1: f64,
    time_ticks: Vec<f64>,
    time_step: f64,
}

impl Frame {
    fn x(&self, t: f64) -> f64 {
        self.left + (t - self.t0) / (self.t1 - self.t0) * (self.right - self.left)
    }

    /// The pixel column of sample time `t` (for thinning the samples to what can be seen).
    fn column(&self, t: f64) -> i64 {
        self.x(t).floor() as i64
    }
}

/// A range `[lo, hi]` of finite values, padded by `pad` of its span on either side (a span of zero
/// widened to something drawable); `None` without finite values.
fn padded(vals: impl IntoIterator<Item = f64>, pad: f64) -> Option<(f64, f64)> {
    let (lo, hi) = vals
        .into_iter()
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if lo > hi {
        return None;
    }
    let span = hi - lo;
    let span = if span > 0.0 {
        span
    } else if lo != 0.0 {
        lo.abs() * 0.1
    } else {
        1.0
    };
    Some((lo - pad * span, hi + pad * span))
}

/// The points of one series thinned to at most four per pixel column (first, lowest, highest and
/// last, in time order: the drawn line is the same as with every sample); a non-finite value breaks
/// the line. Each returned run is one unbroken line, in (time, value).
fn thinned(frame: &Frame, t: &[f64], v: impl Fn(usize) -> f64) -> Vec<Vec<(f64, f64)>> {
    let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let mut k = 0;
    while k < t.len() {
        let col = frame.column(t[k]);
        let mut end = k;
        while end < t.len() && frame.column(t[end]) == col {
            end += 1;
        }
        // Samples k..end share a column; split it where values are not finite.
        let mut i = k;
        while i < end {
            if !v(i).is_finite() {
                if !cur.is_empty() {
                    runs.push(std::mem::take(&mut cur));
                }
                i += 1;
                continue;
            }
            let mut j = i;
            while j < end && v(j).is_finite() {
                j += 1;
            }
            let (mut lo, mut hi) = (i, i);
            for s in i..j {
                if v(s) < v(lo) {
                    lo = s;
                }
                if v(s) > v(hi) {
                    hi = s;
                }
            }
            let mut picks = vec![i, lo, hi, j - 1];
            picks.sort_unstable();
            picks.dedup();
            cur.extend(picks.into_iter().map(|s| (t[s], v(s))));
            i = j;
        }
        k = end;
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// The band between `lo(k)` and `hi(k)`, thinned to one step per pixel column (the lowest `lo` and
/// highest `hi` of the column: the drawn band covers every sample's); broken where a bound is not
/// finite. Each run is `(time, lo, hi)`.
fn thinned_band(
    frame: &Frame,
    t: &[f64],
    lo: impl Fn(usize) -> f64,
    hi: impl Fn(usize) -> f64,
) -> Vec<Vec<(f64, f64, f64)>> {
    let mut runs = Vec::new();
    let mut cur: Vec<(f64, f64, f64)> = Vec::new();
    let mut last_col = None;
    for (k, &tk) in t.iter().enumerate() {
        let (l, h) = (lo(k), hi(k));
        if !(l.is_finite() && h.is_finite()) {
            if !cur.is_empty() {
                runs.push(std::mem::take(&mut cur));
            }
            last_col = None;
            continue;
        }
        let col = frame.column(tk);
        match cur.last_mut() {
            Some(p) if last_col == Some(col) => {
                p.1 = p.1.min(l);
                p.2 = p.2.max(h);
            }
            _ => cur.push((tk, l, h)),
        }
        last_col = Some(col);
    }
    if !cur.is_empty() {
        runs.push(cur);
    }
    runs
}

/// The samples from the bank's first decision on (its guard over), or every sample if it never
/// decides: what sets a panel's value range, the observers' start-up transients left to be clipped.
fn after_guard(first_decision: Option<usize>, samples: usize) -> std::ops::Range<usize> {
    match first_decision {
        Some(k) if k < samples => k..samples,
        _ => 0..samples,
    }
}

/// The legend beside a panel: entries of (label, line sample) from the panel's top.
enum Sample {
    Line {
        colour: String,
        width: f64,
        dash: &'static str,
    },
    Band {
        colour: String,
    },
    Swatch {
        fill: String,
        pattern: bool,
    },
}

fn legend(o: &mut String, x: f64, top: f64, entries: &[(String, Sample)]) {
    if entries.is_empty() {
        return;
    }
    let w = RIGHT - 24.0;
    let h = 2.0 * LEGEND_PAD + LEGEND_ROW * entries.len() as f64;
    begin_legend(o, x, top, w, h);
    let sx = x + LEGEND_PAD;
    let tx = sx + LEGEND_SAMPLE + 7.0;
    for (i, (label, sample)) in entries.iter().enumerate() {
        let y = top + LEGEND_PAD + LEGEND_ROW * (i as f64 + 0.5);
        let shown = truncate(label, LABEL_CHARS);
        match sample {
            Sample::Line { colour, width, dash } => {
                let line = LineStyle {
                    colour,
                    width: *width,
                    dash,
                };
                begin_legend_entry(o, label, sx, sx + LEGEND_SAMPLE, y, &line);
            }
            Sample::Band { colour } => {
                let line = LineStyle {
                    colour,
                    width: 1.0,
                    dash: "",
                };
                begin_legend_entry(o, label, sx, sx + LEGEND_SAMPLE, y - 5.0, &line);
                let _ = write!(
                    o,
                    "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"10\" fill=\"{colour}\" \
                     fill-opacity=\"0.18\" stroke=\"{colour}\" stroke-width=\"1\"/>",
                    num(sx),
                    num(y - 5.0),
                    num(LEGEND_SAMPLE)
                );
            }
            Sample::Swatch { fill, pattern } => {
                let _ = write!(o, "<g class=\"legend-entry\"><title>{}</title>", esc(label));
                swatch(o, sx, y - 6.0, LEGEND_SAMPLE, 12.0, fill, *pattern);
            }
        }
        legend_label(o, tx, y, &shown);
    }
    o.push_str("</g>");
}

/// A filled rectangle, hatched when `pattern` (the undetermined decisions).
fn swatch(o: &mut String, x: f64, y: f64, w: f64, h: f64, fill: &str, pattern: bool) {
    let fill = if pattern {
        "url(#undetermined)".to_string()
    } else {
        fill.to_string()
    };
    let _ = write!(
        o,
        "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{fill}\"/>",
        num(x),
        num(y),
        num(w),
        num(h)
    );
}

/// A panel's frame: title above, grid, axes, value ticks and labels, the time ticks (labelled only
/// under the last panel), and the opening of its clipped data group (closed by the caller).
fn panel(o: &mut String, frame: &Frame, ax: &VAxis, id: usize, title: &str, y_title: &str, last: bool) {
    let (left, right, top, bottom) = (frame.left, frame.right, ax.top, ax.bottom);
    text(
        o,
        left,
        top - 9.0,
        &format!(
            " class=\"panel-title\" font-size=\"{}\" font-weight=\"bold\" fill=\"#1a1a1a\"",
            num(AXIS_FONT)
        ),
        title,
    );
    let (vt, vstep) = ticks(ax.lo, ax.hi, 4.0);
    let e = engineering_exponent(ax.lo.abs().max(ax.hi.abs()));
    let scale = 10f64.powi(e);
    o.push_str("<g class=\"grid\" stroke=\"#e4e4e4\" stroke-width=\"1\" fill=\"none\">");
    for &v in &vt {
        hline(o, left, right, ax.y(v), "");
    }
    vlines(o, frame.time_ticks.iter().map(|&t| frame.x(t)), top, bottom);
    o.push_str("</g>");
    begin_axes(o, (left, top), (right, bottom), "");
    for &v in &vt {
        hline(o, left - 5.0, left, ax.y(v), "");
    }
    vlines(
        o,
        frame.time_ticks.iter().map(|&t| frame.x(t)),
        bottom,
        bottom + 4.0,
    );
    o.push_str("</g>");
    begin_tick_labels(o, "tick-labels", "");
    for &v in &vt {
        text(
            o,
            left - 8.0,
            ax.y(v) + TICK_FONT * 0.35,
            " text-anchor=\"end\"",
            &tick_label(v / scale, vstep / scale),
        );
    }
    if last {
        for &t in &frame.time_ticks {
            text(
                o,
                frame.x(t),
                bottom + 8.0 + TICK_FONT,
                " text-anchor=\"middle\"",
                &tick_label(t, frame.time_step),
            );
        }
    }
    o.push_str("</g>");
    let (yx, ymid) = (16.0, (top + bottom) / 2.0);
    let _ = write!(
        o,
        "<text class=\"axis-title\" x=\"{x}\" y=\"{y}\" font-size=\"{}\" fill=\"#1a1a1a\" \
         text-anchor=\"middle\" transform=\"rotate(-90 {x} {y})\">{}</text>",
        num(AXIS_FONT),
        esc(&format!("{y_title}{}", times_ten(e))),
        x = num(yx),
        y = num(ymid)
    );
    let _ = write!(
        o,
        "<clipPath id=\"plot-{id}\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath>\
         <g class=\"data\" clip-path=\"url(#plot-{id})\">",
        num(left),
        num(top),
        num(right - left),
        num(bottom - top)
    );
}

/// The SVG document of one simulated run.
///
/// Panels from top to bottom, sharing the time axis (labelled under the last): for each interval
/// bank, the measured output `y` and each hypothesis' output envelope `[y_lo, y_hi]` (the interval
/// `y_k` must lie in to be consistent with it, noise bound included; [`PlotBank::envelopes`]);
/// for each Luenberger bank, each hypothesis' residual `y − H x̂` with the noise bound ±V — with
/// several outputs, one such panel per bank and output, named by the output; then one
/// lane for the true hypothesis and one per bank with the decision in force (coloured by the
/// decided hypothesis, hatched grey when undetermined, empty before the bank's first decision, a
/// red stripe under a decision that is not the true hypothesis). Value ranges follow the data after
/// each bank's guard (earlier transients are clipped); long runs are thinned to what a pixel column
/// can show (the first, lowest, highest and last sample of each column; envelopes to the hull of
/// the column), so the file stays small whatever the run's length.
pub fn run_svg(p: &RunPlot<'_>) -> String {
    // one output unless several are named
    let q = p.outputs.len().max(1);
    let samples = p.t.len().min(p.y.len() / q).min(p.truth.len());
    let name = |c: usize| -> &str {
        if q == 1 {
            "y"
        } else {
            p.outputs.get(c).map_or("?", String::as_str)
        }
    };
    let t = &p.t[..samples];
    let title_lines: Vec<String> = if p.title.trim().is_empty() {
        Vec::new()
    } else {
        vec![p.title.split_whitespace().collect::<Vec<_>>().join(" ")]
    };
    let lane_names: Vec<String> = std::iter::once("true hypothesis".to_string())
        .chain(p.banks.iter().map(|b| b.name.to_string()))
        .collect();
    let left = lane_names
        .iter()
        .map(|n| sans_width(&truncate(n, LABEL_CHARS), TICK_FONT) + 18.0)
        .fold(86.0, f64::max);
    let envelope_banks: Vec<&PlotBank<'_>> = p
        .banks
        .iter()
        .filter(|b| b.envelopes.len() >= samples && samples > 0)
        .collect();
    let residual_banks: Vec<&PlotBank<'_>> = p
        .banks
        .iter()
        .filter(|b| b.residuals.len() >= samples && samples > 0)
        .collect();
    let panels = (envelope_banks.len() + residual_banks.len()) * q;
    let lanes_h = lane_names.len() as f64 * (LANE_H + LANE_GAP) - LANE_GAP;
    let top0 = below_title(title_lines.len(), 12.0, 8.0) + 24.0;
    let height = top0 + panels as f64 * (PLOT_H + PANEL_GAP) + lanes_h + 8.0 + TICK_FONT + 40.0;
    let mut out = String::with_capacity(64 * 1024);
    let o = &mut out;
    head(o, WIDTH, height, &title_lines, &p.title, "Simulated run");
    let _ = write!(
        o,
        "<desc>{}</desc>",
        esc(&format!(
            "{samples} samples; panels sharing the time axis: {} output-envelope panel(s), {} residual panel(s), and the true hypothesis with the decisions of {} bank(s).",
            envelope_banks.len() * q,
            residual_banks.len() * q,
            p.banks.len()
        ))
    );
    o.push_str(
        "<defs><pattern id=\"undetermined\" width=\"6\" height=\"6\" patternUnits=\"userSpaceOnUse\" \
         patternTransform=\"rotate(45)\"><rect width=\"6\" height=\"6\" fill=\"#e6e6e6\"/>\
         <line x1=\"0\" y1=\"0\" x2=\"0\" y2=\"6\" stroke=\"#8a8a8a\" stroke-width=\"2.4\"/></pattern></defs>",
    );
    let t_range = padded(t.iter().copied(), 0.0);
    let Some((t0, t1)) = t_range else {
        no_data_note(o, WIDTH / 2.0, height / 2.0);
        o.push_str("</svg>");
        return out;
    };
    let (t0, t1) = if t1 > t0 { (t0, t1) } else { (t0 - 0.5, t0 + 0.5) };
    let plot_right = WIDTH - RIGHT;
    let (time_ticks, time_step) = ticks(t0, t1, ((plot_right - left) / 90.0).max(2.0));
    let frame = Frame {
        left,
        right: plot_right,
        t0,
        t1,
        time_ticks,
        time_step,
    };
    let legend_x = plot_right + 16.0;
    let mut top = top0;
    let mut id = 0;
    let hyp = |i: usize| p.hypotheses.get(i).map_or("?", String::as_str);

    // Envelope panels: one per bank and output.
    for (b, ch) in envelope_banks.iter().flat_map(|b| (0..q).map(move |ch| (b, ch))) {
        let guard = after_guard(b.first_decision, samples);
        let y = |k: usize| p.y[k * q + ch];
        let y_range = padded((0..samples).map(y), 0.0).unwrap_or((-1.0, 1.0));
        let span = (y_range.1 - y_range.0).max(y_range.0.abs().max(y_range.1.abs()) * 0.1);
        let env = padded(
            b.envelopes[guard]
                .iter()
                .flat_map(|e| e.iter().skip(ch).step_by(q))
                .flat_map(|&(l, h)| [l, h])
                .map(|v| v.clamp(y_range.0 - span, y_range.1 + span)),
            0.0,
        )
        .unwrap_or(y_range);
        let (lo, hi) = padded([y_range.0, y_range.1, env.0, env.1], 0.05).unwrap_or((-1.0, 1.0));
        let ax = VAxis {
            lo,
            hi,
            top,
            bottom: top + PLOT_H,
        };
        id += 1;
        let title = if q == 1 {
            format!(
                "bank {} ({}): measured output y and each hypothesis' envelope [y_lo, y_hi]",
                b.name, b.kind
            )
        } else {
            format!(
                "bank {} ({}): measured output {} and each hypothesis' envelope [lo, hi] of it",
                b.name,
                b.kind,
                name(ch)
            )
        };
        panel(o, &frame, &ax, id, &title, name(ch), false);
        let mut entries = Vec::new();
        for i in 0..p.hypotheses.len() {
            let c = colour(i);
            let tip = if q == 1 {
                format!("bank {}: envelope of hypothesis {}", b.name, hyp(i))
            } else {
                format!(
                    "bank {}: envelope of hypothesis {} on {}",
                    b.name,
                    hyp(i),
                    name(ch)
                )
            };
            let _ = write!(
                o,
                "<g class=\"envelope\" data-hypothesis=\"{}\"><title>{}</title>",
                esc(hyp(i)),
                esc(&tip)
            );
            let slot = i * q + ch;
            let band = thinned_band(
                &frame,
                t,
                |k| b.envelopes[k].get(slot).map_or(f64::NAN, |e| e.0),
                |k| b.envelopes[k].get(slot).map_or(f64::NAN, |e| e.1),
            );
            for run in band {
                let mut d = String::new();
                for (j, &(tt, l, _)) in run.iter().enumerate() {
                    let _ = write!(
                        d,
                        "{}{} {}",
                        if j == 0 { "M" } else { "L" },
                        num(frame.x(tt)),
                        num(ax.y(l))
                    );
                }
                for &(tt, _, h) in run.iter().rev() {
                    let _ = write!(d, "L{} {}", num(frame.x(tt)), num(ax.y(h)));
                }
                d.push('Z');
                let _ = write!(
                    o,
                    "<path d=\"{d}\" fill=\"{c}\" fill-opacity=\"0.18\" stroke=\"{c}\" \
                     stroke-width=\"1\" stroke-linejoin=\"round\"/>"
                );
            }
            o.push_str("</g>");
            entries.push((format!("envelope of {}", hyp(i)), Sample::Band { colour: c }));
        }
        let line = LineStyle {
            colour: OUTPUT_COLOUR,
            width: 1.2,
            dash: "",
        };
        let measured = format!("measured output {}", name(ch));
        for run in thinned(&frame, t, y) {
            let pts: Vec<(f64, f64)> = run.iter().map(|&(tt, v)| (frame.x(tt), ax.y(v))).collect();
            polyline(o, "output", &pts, &line, &measured);
        }
        o.push_str("</g>");
        entries.insert(
            0,
            (
                measured,
                Sample::Line {
                    colour: OUTPUT_COLOUR.to_string(),
                    width: 1.2,
                    dash: "",
                },
            ),
        );
        legend(o, legend_x, top, &entries);
        top += PLOT_H + PANEL_GAP;
    }

    // Residual panels: one per bank and output.
    for (b, ch) in residual_banks.iter().flat_map(|b| (0..q).map(move |ch| (b, ch))) {
        let guard = after_guard(b.first_decision, samples);
        let v = p.noise_bounds.get(ch).copied().unwrap_or(f64::NAN);
        let m = b.residuals[guard]
            .iter()
            .flat_map(|r| r.iter().skip(ch).step_by(q))
            .map(|r| r.abs())
            .filter(|r| r.is_finite())
            .fold(if v.is_finite() { 1.5 * v } else { 0.0 }, f64::max);
        let m = if m > 0.0 { m * 1.05 } else { 1.0 };
        let ax = VAxis {
            lo: -m,
            hi: m,
            top,
            bottom: top + PLOT_H,
        };
        id += 1;
        let (title, axis) = if q == 1 {
            (
                format!("bank {} ({}): each hypothesis' residual y − H x̂", b.name, b.kind),
                "residual".to_string(),
            )
        } else {
            (
                format!(
                    "bank {} ({}): each hypothesis' residual of {}, its row of y − H x̂",
                    b.name,
                    b.kind,
                    name(ch)
                ),
                format!("{} residual", name(ch)),
            )
        };
        panel(o, &frame, &ax, id, &title, &axis, false);
        let mut entries = Vec::new();
        if v.is_finite() && v > 0.0 {
            let attrs =
                " class=\"noise-bound\" stroke=\"#555555\" stroke-width=\"1\" stroke-dasharray=\"5 4\"";
            hline(o, frame.left, frame.right, ax.y(v), attrs);
            hline(o, frame.left, frame.right, ax.y(-v), attrs);
            entries.push((
                "noise bound ±V".to_string(),
                Sample::Line {
                    colour: "#555555".to_string(),
                    width: 1.0,
                    dash: " stroke-dasharray=\"5 4\"",
                },
            ));
        }
        for i in 0..p.hypotheses.len() {
            let c = colour(i);
            let line = LineStyle {
                colour: &c,
                width: 1.2,
                dash: "",
            };
            let tip = if q == 1 {
                format!("bank {}: residual of hypothesis {}", b.name, hyp(i))
            } else {
                format!(
                    "bank {}: residual of hypothesis {} on {}",
                    b.name,
                    hyp(i),
                    name(ch)
                )
            };
            let slot = i * q + ch;
            for run in thinned(&frame, t, |k| {
                b.residuals[k].get(slot).copied().unwrap_or(f64::NAN)
            }) {
                let pts: Vec<(f64, f64)> = run.iter().map(|&(tt, r)| (frame.x(tt), ax.y(r))).collect();
                polyline(o, "residual", &pts, &line, &tip);
            }
            entries.push((
                format!("residual of {}", hyp(i)),
                Sample::Line {
                    colour: c.clone(),
                    width: 1.2,
                    dash: "",
                },
            ));
        }
        o.push_str("</g>");
        legend(o, legend_x, top, &entries);
        top += PLOT_H + PANEL_GAP;
    }

    // The true hypothesis and the decisions.
    o.push_str("<g class=\"lanes\">");
    text(
        o,
        left,
        top - 9.0,
        &format!(
            " class=\"panel-title\" font-size=\"{}\" font-weight=\"bold\" fill=\"#1a1a1a\"",
            num(AXIS_FONT)
        ),
        "true hypothesis and each bank's decision in force",
    );
    let lanes_top = top;
    let bottom = top + lanes_h;
    o.push_str("<g class=\"grid\" stroke=\"#e4e4e4\" stroke-width=\"1\" fill=\"none\">");
    vlines(
        o,
        frame.time_ticks.iter().map(|&tt| frame.x(tt)),
        lanes_top,
        bottom,
    );
    o.push_str("</g>");
    // Each lane: segments of one value, as [start, end) sample ranges.
    let segments = |value: &dyn Fn(usize) -> Option<Option<usize>>| {
        let mut segs: Vec<(usize, usize, Option<usize>)> = Vec::new();
        for k in 0..samples {
            match (value(k), segs.last_mut()) {
                (None, _) => {}
                (Some(v), Some(s)) if s.1 == k && s.2 == v => s.1 = k + 1,
                (Some(v), _) => segs.push((k, k + 1, v)),
            }
        }
        segs
    };
    // The end of sample k's interval: the next sample's time (the last lasts one sample time).
    let step = if samples > 1 {
        t[samples - 1] - t[samples - 2]
    } else {
        1.0
    };
    let end_t = |k: usize| if k < samples { t[k] } else { t[samples - 1] + step };
    for (li, name) in lane_names.iter().enumerate() {
        let y0 = lanes_top + li as f64 * (LANE_H + LANE_GAP);
        let _ = write!(o, "<g class=\"lane\" data-lane=\"{}\">", esc(name));
        text(
            o,
            left - 8.0,
            y0 + LANE_H / 2.0 + TICK_FONT * 0.35,
            &format!(
                " text-anchor=\"end\" font-size=\"{}\" fill=\"#333333\"",
                num(TICK_FONT)
            ),
            &truncate(name, LABEL_CHARS),
        );
        let _ = write!(
            o,
            "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#f7f7f7\"/>",
            num(left),
            num(y0),
            num(frame.right - left),
            num(LANE_H)
        );
        let segs = if li == 0 {
            segments(&|k| Some(Some(p.truth[k])))
        } else {
            let b = &p.banks[li - 1];
            let first = b.first_decision.unwrap_or(usize::MAX);
            if b.decision.len() >= samples {
                segments(&|k| (k >= first || b.decision[k].is_some()).then_some(b.decision[k]))
            } else {
                Vec::new()
            }
        };
        for &(a, z, v) in &segs {
            let (x1, x2) = (frame.x(t[a]), frame.x(end_t(z)));
            let (fill, pattern, what) = match v {
                Some(i) => (colour(i), false, hyp(i).to_string()),
                None => (UNDETERMINED.to_string(), true, "undetermined".to_string()),
            };
            let _ = write!(
                o,
                "<g><title>{}</title>",
                esc(&format!(
                    "{name}: {what} from t = {} to {} s",
                    trim_zeros(format!("{:.3}", t[a])),
                    trim_zeros(format!("{:.3}", end_t(z)))
                ))
            );
            swatch(o, x1, y0, (x2 - x1).max(0.5), LANE_H, &fill, pattern);
            o.push_str("</g>");
        }
        if li > 0 {
            // Wrong decisions: a stripe under the lane where the decided hypothesis is not the truth.
            let wrong = segments(&|k| {
                segs.iter()
                    .find(|s| s.0 <= k && k < s.1)
                    .and_then(|s| s.2)
                    .map(|d| (d != p.truth[k]).then_some(0))
            });
            for &(a, z, v) in &wrong {
                if v.is_some() {
                    let (x1, x2) = (frame.x(t[a]), frame.x(end_t(z)));
                    let _ = write!(
                        o,
                        "<rect class=\"wrong\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"3\" fill=\"{WRONG}\"/>",
                        num(x1),
                        num(y0 + LANE_H - 3.0),
                        num((x2 - x1).max(0.5))
                    );
                }
            }
        }
        o.push_str("</g>");
    }
    begin_axes(o, (left, lanes_top), (frame.right, bottom), "");
    vlines(
        o,
        frame.time_ticks.iter().map(|&tt| frame.x(tt)),
        bottom,
        bottom + 4.0,
    );
    o.push_str("</g>");
    begin_tick_labels(o, "tick-labels", "");
    for &tt in &frame.time_ticks {
        text(
            o,
            frame.x(tt),
            bottom + 8.0 + TICK_FONT,
            " text-anchor=\"middle\"",
            &tick_label(tt, frame.time_step),
        );
    }
    o.push_str("</g>");
    let _ = write!(
        o,
        "<text class=\"axis-title\" x=\"{}\" y=\"{}\" font-size=\"{}\" fill=\"#1a1a1a\" \
         text-anchor=\"middle\">time t (s)</text></g>",
        num((left + frame.right) / 2.0),
        num(bottom + 8.0 + TICK_FONT + 8.0 + AXIS_FONT),
        num(AXIS_FONT)
    );
    let mut entries: Vec<(String, Sample)> = (0..p.hypotheses.len())
        .map(|i| {
            (
                hyp(i).to_string(),
                Sample::Swatch {
                    fill: colour(i),
                    pattern: false,
                },
            )
        })
        .collect();
    entries.push((
        "undetermined".to_string(),
        Sample::Swatch {
            fill: UNDETERMINED.to_string(),
            pattern: true,
        },
    ));
    entries.push((
        "wrong decision".to_string(),
        Sample::Swatch {
            fill: WRONG.to_string(),
            pattern: false,
        },
    ));
    legend(o, legend_x, lanes_top, &entries);
    o.push_str("</svg>");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside() {
        let (v, step) = ticks(0.0, 60.0, 8.0);
        assert_eq!(step, 10.0);
        assert_eq!(v, vec![0.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0]);
        let (v, step) = ticks(-0.0031, 0.0042, 4.0);
        assert_eq!(step, 0.002);
        assert!(v.iter().all(|&x| (-0.0031..=0.0042).contains(&x)));
        assert_eq!(tick_label(0.004, 0.002), "0.004");
        assert_eq!(engineering_exponent(0.0042), -3);
        assert_eq!(engineering_exponent(3.0), 0);
        assert_eq!(times_ten(-3), " (×10⁻³)");
    }

    #[test]
    fn thinning_keeps_the_extremes_of_each_column_and_breaks_at_gaps() {
        let frame = Frame {
            left: 0.0,
            right: 10.0,
            t0: 0.0,
            t1: 1.0,
            time_ticks: vec![],
            time_step: 1.0,
        };
        let t: Vec<f64> = (0..1000).map(|k| k as f64 / 1000.0).collect();
        let v = |k: usize| {
            if k == 500 {
                f64::NAN
            } else {
                (k as f64 * 0.7).sin()
            }
        };
        let runs = thinned(&frame, &t, v);
        assert_eq!(runs.len(), 2);
        let n: usize = runs.iter().map(Vec::len).sum();
        assert!(n <= 4 * 11 + 4, "{n}");
        let max = runs
            .iter()
            .flatten()
            .map(|p| p.1)
            .fold(f64::NEG_INFINITY, f64::max);
        let all = (0..1000)
            .map(v)
            .filter(|x| x.is_finite())
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(max, all);
    }

    #[test]
    fn the_document_is_well_formed_and_names_every_panel_and_lane() {
        let samples = 500;
        let t: Vec<f64> = (0..samples).map(|k| k as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|t| 0.02 * t.sin()).collect();
        let truth: Vec<usize> = (0..samples).map(|k| usize::from(k > 250)).collect();
        let hyps = vec!["nominal".to_string(), "K<e>&\"".to_string()];
        let decided = |k: usize| match k {
            0..100 => None,
            100..300 => Some(0),
            _ => Some(1),
        };
        let envelopes: Vec<Vec<(f64, f64)>> = y
            .iter()
            .enumerate()
            .map(|(k, &v)| {
                let w = if k == 7 { f64::INFINITY } else { 1e-3 };
                vec![(v - w, v + w), (v - 2e-3, v + 1e-3)]
            })
            .collect();
        let residuals: Vec<Vec<f64>> = (0..samples)
            .map(|k| vec![1e-4 * (k as f64).cos(), 3e-4])
            .collect();
        let decision: Vec<Option<usize>> = (0..samples).map(decided).collect();
        let svg = run_svg(&RunPlot {
            title: "plant <x> & \"y\"".to_string(),
            t: &t,
            y: &y,
            truth: &truth,
            hypotheses: &hyps,
            outputs: &["y".to_string()],
            noise_bounds: &[1.5e-4],
            banks: vec![
                PlotBank {
                    name: "int, \"erval\"",
                    kind: "interval",
                    first_decision: Some(100),
                    envelopes: &envelopes,
                    residuals: &[],
                    decision: &decision,
                },
                PlotBank {
                    name: "luenberger",
                    kind: "luenberger",
                    first_decision: Some(100),
                    envelopes: &[],
                    residuals: &residuals,
                    decision: &decision,
                },
            ],
        });
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let root = doc.root_element();
        let title = root.children().find(|n| n.has_tag_name("title")).unwrap();
        assert_eq!(title.text(), Some("plant <x> & \"y\""));
        let texts: Vec<&str> = doc.descendants().filter_map(|n| n.text()).collect();
        assert!(
            texts.iter().any(|t| t.contains("bank int, \"erval\" (interval)")),
            "{texts:?}"
        );
        assert!(texts.iter().any(|t| t.contains("bank luenberger (luenberger)")));
        assert!(texts.contains(&"time t (s)"));
        assert!(texts.contains(&"envelope of K<e>&\""));
        assert!(texts.contains(&"undetermined"));
        let lanes: Vec<&str> = doc
            .descendants()
            .filter_map(|n| n.attribute("data-lane"))
            .collect();
        assert_eq!(lanes, ["true hypothesis", "int, \"erval\"", "luenberger"]);
        assert!(doc.descendants().any(|n| n.attribute("class") == Some("wrong")));
        // No coordinate is out of all proportion (an infinite envelope is left out, not drawn).
        assert!(!svg.contains("inf") && !svg.contains("NaN"));
    }

    #[test]
    fn several_outputs_get_a_panel_each_in_every_bank() {
        let samples = 300;
        let t: Vec<f64> = (0..samples).map(|k| k as f64 * 0.01).collect();
        // two outputs of very different sizes, sample after sample
        let y: Vec<f64> = t.iter().flat_map(|t| [5.0 + t.sin(), 1e-3 * t.cos()]).collect();
        let truth = vec![0; samples];
        let hyps = vec!["nominal".to_string(), "f".to_string()];
        let outputs = vec!["current".to_string(), "speed".to_string()];
        let decision: Vec<Option<usize>> = (0..samples).map(|k| (k >= 50).then_some(0)).collect();
        // hypothesis after hypothesis, output after output
        let envelopes: Vec<Vec<(f64, f64)>> = (0..samples)
            .map(|k| {
                let (a, b) = (y[2 * k], y[2 * k + 1]);
                vec![
                    (a - 0.1, a + 0.1),
                    (b - 1e-4, b + 1e-4),
                    (a - 0.3, a),
                    (b, b + 3e-4),
                ]
            })
            .collect();
        let residuals: Vec<Vec<f64>> = (0..samples).map(|_| vec![0.01, 1e-5, 0.2, 4e-4]).collect();
        let svg = run_svg(&RunPlot {
            title: "two sensors".to_string(),
            t: &t,
            y: &y,
            outputs: &outputs,
            truth: &truth,
            hypotheses: &hyps,
            noise_bounds: &[0.03, 1.5e-4],
            banks: vec![
                PlotBank {
                    name: "env",
                    kind: "interval",
                    first_decision: Some(50),
                    envelopes: &envelopes,
                    residuals: &[],
                    decision: &decision,
                },
                PlotBank {
                    name: "res",
                    kind: "luenberger",
                    first_decision: Some(50),
                    envelopes: &[],
                    residuals: &residuals,
                    decision: &decision,
                },
            ],
        });
        let doc = roxmltree::Document::parse(&svg).unwrap();
        let titles: Vec<&str> = doc
            .descendants()
            .filter(|n| n.attribute("class") == Some("panel-title"))
            .filter_map(|n| n.text())
            .collect();
        assert_eq!(
            titles,
            [
                "bank env (interval): measured output current and each hypothesis' envelope [lo, hi] of it",
                "bank env (interval): measured output speed and each hypothesis' envelope [lo, hi] of it",
                "bank res (luenberger): each hypothesis' residual of current, its row of y − H x̂",
                "bank res (luenberger): each hypothesis' residual of speed, its row of y − H x̂",
                "true hypothesis and each bank's decision in force",
            ]
        );
        let axes: Vec<&str> = doc
            .descendants()
            .filter(|n| n.attribute("class") == Some("axis-title"))
            .filter_map(|n| n.text())
            .collect();
        // the speed's values are read in thousandths
        assert!(
            axes.contains(&"current") && axes.contains(&"speed (×10⁻³)"),
            "{axes:?}"
        );
        assert!(axes.contains(&"current residual"), "{axes:?}");
        // ±V of each output in its own panel: four dashed lines, two heights per panel
        let bounds = doc
            .descendants()
            .filter(|n| n.attribute("class") == Some("noise-bound"))
            .count();
        assert_eq!(bounds, 4);
        let texts: Vec<&str> = doc.descendants().filter_map(|n| n.text()).collect();
        assert!(texts.contains(&"measured output speed"), "{texts:?}");
        assert!(
            texts
                .iter()
                .any(|t| t.contains("envelope of hypothesis f on speed"))
        );
        assert!(!svg.contains("inf") && !svg.contains("NaN"));
    }
}
