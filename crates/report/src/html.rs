//! The diagnosis report: one self-contained HTML file (inline SVG and CSS, no network) and the same
//! numbers as Markdown.

use std::fmt::Write as _;

use dyndiag_draw::{CompareOptions, FigureOptions, banks_svg, figure3_svg};
use dyndiag_parallel::fault::FaultKind;
use dyndiag_render::{Direction, RenderOptions, graph_svg, xml_escape as esc};

use dyndiag_campaign::Cell;

use crate::figures::{paper_points, points};
use crate::tables::{self, Pivot};
use dyndiag_system::{Outcome, UnitOutcome};

/// The report's style sheet (inline: the report is a single file). Figures are shown at their own
/// size, never scaled down (their text stays legible at 100 % zoom); a figure wider than the page
/// scrolls horizontally in its frame.
const STYLE: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\
         h1{font-size:1.7em;margin-bottom:.2em}h2{margin-top:1.8em;border-bottom:1px solid #ddd;padding-bottom:.2em}\
         table{border-collapse:collapse;margin:.8em 0}td,th{border:1px solid #ccc;padding:.3em .6em;text-align:right}\
         th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}.note{color:#555;font-size:.92em}\
         .fig{overflow-x:auto;border:1px solid #eee;padding:.5em;margin:.8em 0}.fig svg{max-width:none;height:auto}.ok{color:#1a7f37;font-weight:600}.pivot th{text-align:center}.best{font-weight:700;background:#e6f4ea}.und{display:block;color:#666;font-size:.8em;font-weight:400}details{margin:.8em 0}summary{cursor:pointer;color:#0b5cad}.bad{color:#b22;font-weight:600}";

/// The width a figure has in the report's page without scrolling, px: the page's 1100 px less the
/// figure frame's padding and border.
pub const FIGURE_WIDTH: f64 = 1080.0;

/// The numbers computed for the system's computing level: (what, value).
pub fn system_numbers(o: &Outcome) -> Vec<(String, String)> {
    let s = &o.doc.summary;
    let (lo, hi) = o.cover.length_range().unwrap_or((0, 0));
    vec![
        ("software modules".into(), o.graph.module_count().to_string()),
        ("exchanges".into(), o.graph.edges().len().to_string()),
        (
            "computational paths (chains)".into(),
            format!("{} (proved minimum)", o.cover.paths.len()),
        ),
        ("shortest / longest path (modules)".into(), format!("{lo} / {hi}")),
        (
            "state dimension of the parallel model".into(),
            s.state_dim.to_string(),
        ),
        (
            "test and reference sequences".into(),
            format!("{} ({} tests)", s.sequences, s.tests),
        ),
        (
            "tests if run under every shift".into(),
            s.tests_all_shifts.to_string(),
        ),
        ("faults of the class".into(), s.faults.to_string()),
        (
            "detected / undetectable / missed".into(),
            format!("{} / {} / {}", s.detected, s.undetectable, s.missed),
        ),
        (
            "coverage of detectable faults".into(),
            format!("{:.0} %", coverage(o)),
        ),
    ]
}

/// The share of the detectable faults that were detected, %.
fn coverage(o: &Outcome) -> f64 {
    let s = &o.doc.summary;
    if s.faults > s.undetectable {
        100.0 * s.detected as f64 / (s.faults - s.undetectable) as f64
    } else {
        100.0
    }
}

/// Rows of the paper-versus-dyndiag table, (what, paper, dyndiag): only when the system's
/// information graph is the built-in AUV navigation software ([`crate::paper::is_auv_software`]), the
/// reconstruction of the paper's Figure 2; `None` for any other system, whose numbers the paper does
/// not give.
pub fn paper_comparison(o: &Outcome) -> Option<Vec<(String, String, String)>> {
    if !crate::paper::is_auv_software(&o.graph) {
        return None;
    }
    let paper = [
        crate::paper::PAPER_MODULES.to_string(),
        "—".into(),
        crate::paper::PAPER_PATHS.to_string(),
        "2 / 8".into(),
        "192".into(),
        "684".into(),
        "—".into(),
        "—".into(),
        "—".into(),
        "100 %".into(),
    ];
    Some(
        system_numbers(o)
            .into_iter()
            .zip(paper)
            .map(|((what, ours), paper)| (what, paper, ours))
            .collect(),
    )
}

/// The `width` attribute of an SVG document's root element, px.
fn svg_width(svg: &str) -> Option<f64> {
    let head = &svg[..svg.find('>')?];
    let at = head.find(" width=\"")? + 8;
    head[at..].split('"').next()?.parse().ok()
}

/// The information graph with its paths for the report: drawn left to right when that fits the page,
/// else top to bottom when that fits, else in the narrower direction (then it scrolls). Never scaled
/// down, so its text keeps the renderer's sizes (13 px names, 12 px legend).
pub fn figure2_svg(o: &Outcome) -> String {
    let draw = |direction| {
        let opts = RenderOptions {
            direction,
            ..RenderOptions::default()
        };
        graph_svg(&o.graph, &o.cover.paths, &opts)
    };
    let wide = draw(Direction::LeftToRight);
    let w = svg_width(&wide).unwrap_or(f64::INFINITY);
    if w <= FIGURE_WIDTH {
        return wide;
    }
    let tall = draw(Direction::TopToBottom);
    match svg_width(&tall) {
        Some(t) if t < w => tall,
        _ => wide,
    }
}

/// The first period of a fault the live run injects (the `@P` of its specs), if any.
fn fault_start(o: &Outcome) -> Option<u64> {
    o.spec.computing.live.as_ref().and_then(|ls| {
        ls.inject
            .iter()
            .filter_map(|s| s.rsplit_once('@').and_then(|(_, p)| p.parse::<u64>().ok()))
            .min()
    })
}

/// The periods in which the live run's diagnostic tool found a wrong or missing response (the
/// alarms), ascending and distinct, from the failures the report keeps.
fn alarm_periods(l: &dyndiag_live::report::Report) -> Vec<u64> {
    let mut v: Vec<u64> = l.failures.iter().map(|f| f.period).collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// What the alarms of a live run were, in words: `failed responses in periods 10, 12 (8 in all)`.
fn alarms_text(l: &dyndiag_live::report::Report) -> String {
    let periods = alarm_periods(l);
    if l.addressing_failures == 0 {
        return "no failed response".into();
    }
    let list = periods.iter().map(u64::to_string).collect::<Vec<_>>().join(", ");
    let kept = if l.failures.len() < l.addressing_failures {
        format!(", the first {} kept", l.failures.len())
    } else {
        String::new()
    };
    format!(
        "failed responses in period{} {list} ({} in all{kept})",
        if periods.len() == 1 { "" } else { "s" },
        l.addressing_failures
    )
}

/// A timeline of the live run: its periods, the fault's start, every alarm (a period in which a
/// response failed its reference), module outages, exchange anomalies and the first detection, with a
/// legend.
fn timeline_svg(l: &dyndiag_live::report::Report, fault_from: Option<u64>) -> String {
    const ALARM: &str = "#b2182b";
    const FAULT: &str = "#f4a582";
    const OUTAGE: &str = "#e69f00";
    const ANOMALY: &str = "#762a83";
    const DETECT: &str = "#1f77b4";
    let (w, left, right, axis) = (760.0, 56.0, 20.0, 64.0);
    let span = l.periods.max(1) as f64;
    let x = |p: u64| left + (w - left - right) * (p.min(l.periods) as f64) / span;
    let mut body = String::new();
    // The fault's band, under everything.
    if let Some(f) = fault_from.filter(|&f| f <= l.periods) {
        let _ = write!(
            body,
            "<rect class=\"fault\" x=\"{:.1}\" y=\"{}\" width=\"{:.1}\" height=\"20\" fill=\"{FAULT}\" opacity=\"0.55\"><title>fault active from period {f}</title></rect>",
            x(f),
            axis - 10.0,
            (x(l.periods) - x(f)).max(1.0)
        );
    }
    for o in &l.outages {
        let until = o.until.unwrap_or(l.periods);
        let _ = write!(
            body,
            "<rect class=\"outage\" x=\"{:.1}\" y=\"{}\" width=\"{:.1}\" height=\"6\" fill=\"{OUTAGE}\"><title>{} not waited for ({}), periods {}–{until}</title></rect>",
            x(o.from),
            axis + 14.0,
            (x(until) - x(o.from)).max(2.0),
            esc(&o.module),
            esc(&o.cause),
            o.from
        );
    }
    for ob in &l.observations {
        let [a, b] = ob.periods;
        let _ = write!(
            body,
            "<rect class=\"anomaly\" x=\"{:.1}\" y=\"{}\" width=\"{:.1}\" height=\"4\" fill=\"{ANOMALY}\"><title>{} {} → {} from {}: {} periods ({a}–{b})</title></rect>",
            x(a),
            axis + 22.0,
            (x(b) - x(a)).max(2.0),
            esc(&ob.kind),
            esc(&ob.exchange[0]),
            esc(&ob.exchange[1]),
            esc(&ob.sender),
            ob.count
        );
    }
    // The axis and its ticks.
    let _ = write!(
        body,
        "<line x1=\"{left}\" y1=\"{axis}\" x2=\"{}\" y2=\"{axis}\" stroke=\"#555\" stroke-width=\"2\"/>",
        w - right
    );
    for p in (0..=l.periods).step_by(((l.periods / 10).max(1)) as usize) {
        let _ = write!(
            body,
            "<line x1=\"{0:.1}\" y1=\"{1}\" x2=\"{0:.1}\" y2=\"{2}\" stroke=\"#555\"/><text x=\"{0:.1}\" y=\"{3}\" text-anchor=\"middle\">{p}</text>",
            x(p),
            axis - 4.0,
            axis + 4.0,
            axis + 42.0
        );
    }
    let _ = write!(body, "<text x=\"4\" y=\"{}\">period</text>", axis + 42.0);
    // The alarms: one mark per period with a failed response.
    for p in alarm_periods(l) {
        let n = l.failures.iter().filter(|f| f.period == p).count();
        let chains: Vec<String> = l
            .failures
            .iter()
            .filter(|f| f.period == p)
            .map(|f| format!("chain {} ({}, wave {})", f.chain, f.what, f.wave))
            .collect();
        let cx = x(p);
        let _ = write!(
            body,
            "<path class=\"alarm\" d=\"M{:.1} {} L{:.1} {} L{:.1} {} Z\" fill=\"{ALARM}\"><title>alarm in period {p}: {n} failed response{}: {}</title></path>",
            cx - 5.0,
            axis - 26.0,
            cx + 5.0,
            axis - 26.0,
            cx,
            axis - 15.0,
            if n == 1 { "" } else { "s" },
            esc(&chains.join(", "))
        );
    }
    if let Some(d) = l.first_detection_period {
        let _ = write!(
            body,
            "<path class=\"detection\" d=\"M{0:.1} {1} L{0:.1} {2}\" stroke=\"{DETECT}\" stroke-width=\"3\"><title>first detection: period {d}</title></path>",
            x(d),
            axis - 30.0,
            axis + 28.0
        );
    }
    // The legend, one entry per row.
    let mut legend: Vec<(String, String)> = Vec::new();
    let swatch = |fill: &str, h: f64| {
        format!(
            "<rect x=\"0\" y=\"{}\" width=\"18\" height=\"{h}\" fill=\"{fill}\"/>",
            -h / 2.0 - 4.0
        )
    };
    if let Some(f) = fault_from {
        legend.push((
            swatch(FAULT, 12.0),
            format!("fault injected: active from period {f}"),
        ));
    }
    legend.push((
        format!("<path d=\"M4 -10 L14 -10 L9 0 Z\" fill=\"{ALARM}\"/>"),
        format!("alarm: {}", alarms_text(l)),
    ));
    if !l.observations.is_empty() {
        legend.push((
            swatch(ANOMALY, 4.0),
            "exchange anomaly (absent, extra, late or misaddressed messages)".into(),
        ));
    }
    if !l.outages.is_empty() {
        legend.push((swatch(OUTAGE, 6.0), "module outage (not waited for)".into()));
    }
    legend.push((
        format!("<path d=\"M9 -14 L9 2\" stroke=\"{DETECT}\" stroke-width=\"3\"/>"),
        match l.first_detection_period {
            Some(d) => format!("first detection: period {d}"),
            None => "no detection".into(),
        },
    ));
    let top = axis + 66.0;
    let h = top + 18.0 * legend.len() as f64;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\"><title>Live run: periods, fault, alarms, detection</title>"
    );
    s.push_str(&body);
    let _ = write!(s, "<g class=\"legend\">");
    for (i, (mark, text)) in legend.iter().enumerate() {
        let y = top + 18.0 * i as f64;
        let _ = write!(
            s,
            "<g transform=\"translate({left} {y})\">{mark}<text x=\"26\" y=\"0\">{}</text></g>",
            esc(text)
        );
    }
    s.push_str("</g></svg>");
    s
}

/// The live run in words (HTML-escaped by the caller where needed): transport, periods, exchanges,
/// faults, detection, alarms, suspects and false alarms.
fn live_text(l: &dyndiag_live::report::Report) -> String {
    let injected = if l.faults_injected.is_empty() {
        "none".to_string()
    } else {
        l.faults_injected.join(", ")
    };
    let detection = match (l.detected, l.first_detection_period, l.detection_latency) {
        (true, Some(p), Some(d)) => format!(
            "Detected in period {p}, {d} periods after the fault started (one full test cycle is {} periods).",
            l.full_test_cycle
        ),
        (true, Some(p), None) => format!("Detected in period {p}."),
        (true, None, _) => "Detected.".to_string(),
        _ => "No fault detected.".to_string(),
    };
    let suspects = if l.suspects.is_empty() {
        "none".to_string()
    } else {
        l.suspects
            .iter()
            .map(|[a, b]| format!("{a} → {b}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    format!(
        "{} transport, {} periods, {} exchanges, injected: {injected}. {detection} Alarms: {}. Suspected exchanges: {suspects}. Wrong responses before the fault started (false alarms): {}.",
        l.transport,
        l.periods,
        l.exchanges,
        alarms_text(l),
        l.false_alarms
    )
}

/// The cells of a unit's campaign at the paper's worst corner, by bank kind: ([(bank, p_error)] of
/// the interval banks, of the Luenberger banks).
type CornerBanks<'a> = (Vec<(&'a str, f64)>, Vec<(&'a str, f64)>);

fn corner_banks(r: &dyndiag_campaign::Results) -> Option<CornerBanks<'_>> {
    let (f, d) = crate::paper::PAPER_CORNER;
    let near = |a: f64, b: f64| (a - b).abs() < 1e-9;
    let at: Vec<&Cell> = r
        .cells
        .iter()
        .filter(|c| near(c.fault, f) && near(c.disturbance, d) && c.p_error.is_finite())
        .collect();
    if at.is_empty() {
        return None;
    }
    let of = |kind: &str| -> Vec<(&str, f64)> {
        at.iter()
            .filter(|c| c.kind == kind)
            .map(|c| (c.bank.as_str(), c.p_error))
            .collect()
    };
    Some((of("interval"), of("luenberger")))
}

/// The paper's Figure 3 remark for a unit whose plant is the paper's gravimeter platform
/// ([`crate::paper::is_gravimeter`]): the paper's shares of wrong decisions at its worst corner beside
/// those computed here for every bank of the paper's kinds, and whether the paper's ranking (interval
/// below Luenberger) holds here. `None` for any other plant.
pub fn figure3_remark(u: &UnitOutcome) -> Option<String> {
    if !crate::paper::is_gravimeter(&u.plant) {
        return None;
    }
    let paper = format!(
        "The paper's Figure 3 at its worst corner (10 % fault, 100 % disturbance): interval bank ≈ {:.0} %, Luenberger bank ≈ {:.0} % wrong decisions.",
        crate::paper::PAPER_INTERVAL_AT_CORNER * 100.0,
        crate::paper::PAPER_LUENBERGER_AT_CORNER * 100.0
    );
    let Some((interval, luenberger)) = corner_banks(&u.results) else {
        return Some(format!("{paper} This campaign's grid has no cell there."));
    };
    let list = |v: &[(&str, f64)]| {
        v.iter()
            .map(|(b, p)| format!("“{b}” {} %", tables::pct(*p)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let best = |v: &[(&str, f64)]| v.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
    let here = match (interval.is_empty(), luenberger.is_empty()) {
        (false, false) => {
            let (i, l) = (best(&interval), best(&luenberger));
            format!(
                "Computed here: interval {}; Luenberger {}. The paper's ranking (the interval bank makes fewer wrong decisions than the Luenberger bank) {} here.",
                list(&interval),
                list(&luenberger),
                if i < l {
                    "holds"
                } else if i == l {
                    "is a tie"
                } else {
                    "does not hold"
                }
            )
        }
        (false, true) => format!(
            "Computed here: interval {}; the plant file has no Luenberger bank, so the paper's ranking cannot be checked.",
            list(&interval)
        ),
        (true, false) => format!(
            "Computed here: Luenberger {}; the plant file has no interval bank, so the paper's ranking cannot be checked.",
            list(&luenberger)
        ),
        (true, true) => "The plant file has no bank of the paper's kinds (interval, Luenberger).".to_string(),
    };
    Some(format!("{paper} {here}"))
}

/// The notes and assumptions of the run, generated from the system's own files: where the graph and
/// every plant were read from and that their values are those files', how tests are counted, the
/// Monte Carlo protocol; the sentences about the paper's examples only for those examples.
pub fn notes(o: &Outcome) -> Vec<String> {
    let mut v = Vec::new();
    let auv = crate::paper::is_auv_software(&o.graph);
    let title = o.graph.title().map(|t| format!(" (“{t}”)")).unwrap_or_default();
    v.push(format!(
        "The information graph{title} is read from {} (relative to the system file): {} modules, {} exchanges; its {} computational paths are the minimum cover computed here.",
        o.spec.computing.graph.get_ref(),
        o.graph.module_count(),
        o.graph.edges().len(),
        o.cover.paths.len()
    ));
    if auv {
        v.push(
            "This graph is the AUV navigation software, a reconstruction from the paper's description (its Figure 2 is not available as text); docs/auv-example.md sets its numbers beside the paper's."
                .into(),
        );
    }
    v.push(format!(
        "The parallel model has links of state dimension {} and {}-bit test words (the system file's link_dim and word_bits, seed {}); tests are counted as (chain, shift 0, input sequence) from the zero state (docs/parallel-model.md).",
        o.spec.computing.link_dim, o.spec.computing.word_bits, o.spec.computing.seed
    ));
    if let Some(l) = &o.spec.computing.live {
        v.push(format!(
            "The live run ({} transport, {} periods, send jitter up to {} µs) injects {}, as the system file asks.",
            l.transport,
            l.periods,
            l.jitter_us,
            if l.inject.is_empty() {
                "no fault".to_string()
            } else {
                l.inject.join(", ")
            }
        ));
    }
    for (u, spec) in o.units.iter().zip(&o.spec.units) {
        let p = &u.plant;
        let values = p
            .parameters()
            .iter()
            .map(|(n, x)| format!("{n} = {x}"))
            .collect::<Vec<_>>()
            .join(", ");
        let banks = p
            .banks
            .iter()
            .map(|b| format!("{} ({})", b.name, b.kind().as_str()))
            .collect::<Vec<_>>()
            .join(", ");
        v.push(format!(
            "The dynamic unit “{}” (hosted by {}) is read from the plant file {}: its parameter values ({values}), {}, disturbances, noise, initial box, fault hypotheses and observer banks ({banks}) are that file's; its model is {}.",
            p.name,
            u.host,
            p.file(),
            inputs_described(p),
            match p.dt() {
                Some(h) => format!("discrete-time (x[k+1] = A x[k] + B u[k] + E w[k], dt = {h} s)"),
                None => "continuous, discretised exactly at the sample time".to_string(),
            }
        ));
        if crate::paper::is_gravimeter(p) {
            v.push(
                "This plant has the model of the paper's gravimeter platform (equations (4)–(5)); the paper gives no parameter values, so the values, disturbances, noise and observer poles are the plant file's assumptions (those of the built-in examples/auv/gravimeter.toml are explained with their reasons in docs/plant-format.md)."
                    .into(),
            );
        }
        v.push(format!(
            "The Monte Carlo campaign of “{}”: {} runs per cell and {} fault-free runs, seed {}, runs of {} s sampled every {} s; the protocol (decision instants, guard time, fault switching, noise bound, counting of undetermined decisions) is dyndiag's (docs/evaluation.md){}.",
            p.name,
            spec.runs,
            u.results.cells.first().map_or(0, |c| c.fault_free.runs),
            spec.seed,
            p.simulation.duration,
            p.simulation.sample_time,
            if crate::paper::is_gravimeter(p) {
                "; the paper's is not given"
            } else {
                ""
            }
        ));
    }
    v
}

/// The report as a self-contained HTML page.
pub fn report_html(o: &Outcome) -> String {
    let mut h = String::new();
    let auv = crate::paper::is_auv_software(&o.graph);
    let title = format!("dyndiag report — {}", o.spec.name);
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{}</style></head><body>",
        esc(&title),
        STYLE
    );
    let _ = write!(h, "<h1>{}</h1><p>{}</p>", esc(&title), esc(&o.spec.description));
    // Level 1.
    let _ = write!(
        h,
        "<h2>Level 1: the distributed computing system (test-based diagnosis)</h2>"
    );
    match paper_comparison(o) {
        Some(rows) => {
            h.push_str(
                "<h3>Paper versus dyndiag</h3><table><tr><th></th><th>paper</th><th>dyndiag</th></tr>",
            );
            for (what, paper, ours) in rows {
                let _ = write!(
                    h,
                    "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
                    esc(&what),
                    esc(&paper),
                    esc(&ours)
                );
            }
        }
        None => {
            h.push_str("<h3>Computed for this system</h3><table>");
            for (what, ours) in system_numbers(o) {
                let _ = write!(h, "<tr><td>{}</td><td>{}</td></tr>", esc(&what), esc(&ours));
            }
        }
    }
    h.push_str("</table>");
    let _ = write!(
        h,
        "<h3>Information graph with its computational paths{}</h3><div class=\"fig graph\">{}</div>",
        if auv { " (the paper's Figure 2)" } else { "" },
        figure2_svg(o)
    );
    let _ = write!(
        h,
        "<h3>Fault simulation of the parallel model</h3><table><tr><th>fault kind</th><th>faults</th><th>detected</th><th>undetectable</th><th>missed</th></tr>"
    );
    for kind in FaultKind::ALL {
        if let Some(c) = o.verification.by_kind.get(&kind) {
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
                kind.name(),
                c.faults,
                c.detected,
                c.undetectable,
                c.missed
            );
        }
    }
    let t = o.verification.total();
    let m = &o.verification.misroute_other_chain;
    let _ = write!(
        h,
        "<tr><th>total</th><th>{}</th><th>{}</th><th>{}</th><th class=\"{}\">{}</th></tr><tr><td>misaddressing into other chains</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr></table>",
        t.faults,
        t.detected,
        t.undetectable,
        if t.missed == 0 { "ok" } else { "bad" },
        t.missed,
        m.faults,
        m.detected,
        m.undetectable,
        m.missed
    );
    let r = &o.resolution;
    let _ = write!(
        h,
        "<h3>Localisation resolution</h3><p>{} of {} exchanges are told apart by the set of chains that fail; the largest ambiguity group has {} exchanges.</p><ul>",
        r.unique,
        r.edges,
        r.largest()
    );
    for g in r.groups.iter().filter(|g| g.len() > 1) {
        let names: Vec<String> = g
            .iter()
            .map(|&e| {
                format!(
                    "{} → {}",
                    o.model.modules[o.model.edges[e].0], o.model.modules[o.model.edges[e].1]
                )
            })
            .collect();
        let _ = write!(h, "<li>{}</li>", esc(&names.join(", ")));
    }
    h.push_str("</ul>");
    if let Some(l) = &o.live {
        let _ = write!(
            h,
            "<h3>Live run: the parallel model built into the running system</h3><p><b>Verdict:</b> {}</p><p>{}</p><div class=\"fig\">{}</div>",
            esc(&l.verdict),
            esc(&live_text(l)),
            timeline_svg(l, fault_start(o))
        );
    }
    // Level 2.
    for u in &o.units {
        let gravimeter = crate::paper::is_gravimeter(&u.plant);
        let _ = write!(
            h,
            "<h2>Level 2: dynamic unit — {} (hosted by {})</h2><p>{}</p>",
            esc(&u.plant.name),
            esc(&u.host),
            esc(&u.plant.description)
        );
        let fig = figure3_svg(&paper_points(&u.results), &FigureOptions::default());
        let _ = write!(
            h,
            "<h3>Probability of a wrong decision{}</h3><div class=\"fig\">{fig}</div>",
            if gravimeter {
                " (the paper's Figure 3)"
            } else {
                " versus fault size (interval banks solid, Luenberger banks dashed)"
            }
        );
        if u.results.banks().len() > 2 {
            let fig = banks_svg(&points(&u.results), &CompareOptions::default());
            let _ = write!(
                h,
                "<h3>Every bank side by side (log scale)</h3><div class=\"fig\">{fig}</div>"
            );
        }
        let r = &u.results;
        if let Some((f, d, best)) = tables::best_at_hardest(r) {
            let _ = write!(
                h,
                "<p>At the hardest cell ({} fault, {} disturbance) the bank with the fewest wrong decisions is <b>{}</b>: {} % (95 %: {}–{} %; {} of {} decisions undetermined).</p>",
                tables::level(f),
                tables::level(d),
                esc(&best.bank),
                tables::pct(best.p_error),
                tables::pct(best.ci95[0]),
                tables::pct(best.ci95[1]),
                best.undetermined,
                best.decisions
            );
        }
        if let Some(remark) = figure3_remark(u) {
            let _ = write!(h, "<p class=\"paper\">{}</p>", esc(&remark));
        }
        for t in tables::all(r) {
            pivot_html(&mut h, &t);
        }
        let _ = write!(
            h,
            "<p class=\"note\">{} runs per cell and {} fault-free runs, seed {}. Under each number: how many of the cell's decisions were undetermined (“undet.”: no hypothesis or several left). Hover over a number for its interval and counts. Highlighted: the fewest wrong decisions of a column, and the fewest fault-free decisions other than “no fault” (false alarms and undetermined ones together).</p>",
            r.runs,
            r.cells.first().map_or(0, |c| c.fault_free.runs),
            r.seed
        );
        if let Some(t) = tables::outlook(r, &u.outlook) {
            pivot_html(&mut h, &t);
        }
        h.push_str(
            "<details><summary>Every cell</summary><table><tr><th>bank</th><th>fault</th><th>disturbance</th><th>decisions</th><th>wrong</th><th>undetermined</th><th>p_error</th><th>95 % (Wilson)</th><th>latency mean / p90</th><th>detected</th><th>false alarms</th><th>fault-free undetermined</th><th>tuned</th></tr>",
        );
        for c in &r.cells {
            let l = &c.latency;
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} %</td><td>{}–{} %</td><td>{}</td><td>{} / {}</td><td>{}</td><td>{} of {}</td><td>{}</td></tr>",
                esc(&c.bank),
                tables::level(c.fault),
                tables::level(c.disturbance),
                c.decisions,
                c.errors,
                c.undetermined,
                tables::pct(c.p_error),
                tables::pct(c.ci95[0]),
                tables::pct(c.ci95[1]),
                latency_text(c),
                l.detected,
                l.switches,
                false_alarm_text(c),
                c.fault_free.undetermined,
                c.fault_free.decisions,
                c.tuned.map(|t| format!("{t}")).unwrap_or_else(|| "—".into())
            );
        }
        h.push_str("</table></details>");
    }
    h.push_str(if auv {
        "<h2>Notes and assumptions of this reproduction</h2><ul>"
    } else {
        "<h2>Notes and assumptions</h2><ul>"
    });
    for n in notes(o) {
        let _ = write!(h, "<li>{}</li>", esc(&n));
    }
    h.push_str("</ul><p class=\"note\">Produced by dyndiag.</p></body></html>\n");
    h
}

/// The same numbers as Markdown.
pub fn report_md(o: &Outcome) -> String {
    let mut m = format!(
        "# dyndiag report — {}\n\n{}\n\n## Level 1: the distributed computing system\n\n",
        o.spec.name, o.spec.description
    );
    match paper_comparison(o) {
        Some(rows) => {
            m.push_str("| | paper | dyndiag |\n|---|---:|---:|\n");
            for (what, paper, ours) in rows {
                let _ = writeln!(m, "| {what} | {paper} | {ours} |");
            }
        }
        None => {
            m.push_str("| computed for this system | |\n|---|---:|\n");
            for (what, ours) in system_numbers(o) {
                let _ = writeln!(m, "| {what} | {ours} |");
            }
        }
    }
    let r = &o.resolution;
    let _ = writeln!(
        m,
        "\nLocalisation: {} of {} exchanges told apart; largest ambiguity group {}.\n",
        r.unique,
        r.edges,
        r.largest()
    );
    if let Some(l) = &o.live {
        let _ = writeln!(m, "Live run: verdict: {}. {}\n", l.verdict, live_text(l));
    }
    for u in &o.units {
        let r = &u.results;
        let _ = writeln!(m, "## Level 2: {} (hosted by {})\n", u.plant.name, u.host);
        if let Some((f, d, best)) = tables::best_at_hardest(r) {
            let _ = writeln!(
                m,
                "At the hardest cell ({} fault, {} disturbance) the bank with the fewest wrong decisions is **{}**: {} % (95 %: {}–{} %; {} of {} decisions undetermined).\n",
                tables::level(f),
                tables::level(d),
                best.bank,
                tables::pct(best.p_error),
                tables::pct(best.ci95[0]),
                tables::pct(best.ci95[1]),
                best.undetermined,
                best.decisions
            );
        }
        if let Some(remark) = figure3_remark(u) {
            let _ = writeln!(m, "{remark}\n");
        }
        for t in tables::all(r) {
            pivot_md(&mut m, &t);
        }
        let _ = writeln!(
            m,
            "Columns are fault / disturbance. In parentheses: how many of the cell's decisions were undetermined (“undet.”: no hypothesis or several left). **Bold**: the fewest wrong decisions of a column, and the fewest fault-free decisions other than “no fault” (false alarms and undetermined ones together). {} runs per cell and {} fault-free runs, seed {}.\n",
            r.runs,
            r.cells.first().map_or(0, |c| c.fault_free.runs),
            r.seed
        );
        if let Some(t) = tables::outlook(r, &u.outlook) {
            pivot_md(&mut m, &t);
        }
        m.push_str("| bank | fault | disturbance | decisions | wrong | undetermined | p_error | 95 % | latency mean / p90 | detected | false alarms | fault-free undetermined |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
        for c in &r.cells {
            let _ = writeln!(
                m,
                "| {} | {} | {} | {} | {} | {} | {} % | {}–{} % | {} | {} / {} | {} | {} of {} |",
                c.bank,
                tables::level(c.fault),
                tables::level(c.disturbance),
                c.decisions,
                c.errors,
                c.undetermined,
                tables::pct(c.p_error),
                tables::pct(c.ci95[0]),
                tables::pct(c.ci95[1]),
                latency_text(c),
                c.latency.detected,
                c.latency.switches,
                false_alarm_text(c),
                c.fault_free.undetermined,
                c.fault_free.decisions
            );
        }
        m.push('\n');
    }
    m.push_str("## Notes and assumptions\n\n");
    for n in notes(o) {
        let _ = writeln!(m, "- {n}");
    }
    m
}

/// `0.26 / 0.45 s`, or `—` when no switch was detected.
fn latency_text(c: &Cell) -> String {
    c.latency
        .measured_mean()
        .map_or("—".into(), |m| format!("{m:.2} / {:.2} s", c.latency.p90))
}

/// `4.7 %`, or `—` when there were no fault-free decisions.
fn false_alarm_text(c: &Cell) -> String {
    c.fault_free
        .measured_rate()
        .map_or("—".into(), |r| format!("{} %", tables::pct(r)))
}

/// A pivot table as HTML: a two-row header (fault groups, then disturbance levels), one row per bank.
fn pivot_html(h: &mut String, t: &Pivot) {
    let _ = write!(
        h,
        "<h3>{}</h3><table class=\"pivot\"><tr><th>fault</th>",
        esc(&t.title)
    );
    for (f, n) in t.fault_groups() {
        let _ = write!(h, "<th colspan=\"{n}\">{}</th>", tables::level(f));
    }
    h.push_str("</tr><tr><th>disturbance</th>");
    for &(_, d) in &t.columns {
        let _ = write!(h, "<th>{}</th>", tables::level(d));
    }
    h.push_str("</tr>");
    for (bank, entries) in &t.rows {
        let _ = write!(h, "<tr><td>{}</td>", esc(bank));
        for e in entries {
            match e {
                Some(e) => {
                    let class = if e.best { " class=\"best\"" } else { "" };
                    let tip = if e.tip.is_empty() {
                        String::new()
                    } else {
                        format!(" title=\"{}\"", esc(&e.tip))
                    };
                    let note = if e.note.is_empty() {
                        String::new()
                    } else {
                        format!("<span class=\"und\">{}</span>", esc(&e.note))
                    };
                    let _ = write!(h, "<td{class}{tip}>{}{note}</td>", esc(&e.text));
                }
                None => h.push_str("<td></td>"),
            }
        }
        h.push_str("</tr>");
    }
    h.push_str("</table>");
}

/// A pivot table as Markdown (columns `fault / disturbance`, the best of a column in bold).
fn pivot_md(m: &mut String, t: &Pivot) {
    let _ = write!(m, "**{}**\n\n| bank |", t.title);
    for &(f, d) in &t.columns {
        let _ = write!(m, " {} / {} |", tables::level(f), tables::level(d));
    }
    m.push_str("\n|---|");
    for _ in &t.columns {
        m.push_str("---:|");
    }
    m.push('\n');
    for (bank, entries) in &t.rows {
        let _ = write!(m, "| {bank} |");
        for e in entries {
            let note = |e: &tables::Entry| {
                if e.note.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", e.note)
                }
            };
            match e {
                Some(e) if e.best => {
                    let _ = write!(m, " **{}**{} |", e.text, note(e));
                }
                Some(e) => {
                    let _ = write!(m, " {}{} |", e.text, note(e));
                }
                None => m.push_str(" |"),
            }
        }
        m.push('\n');
    }
    m.push('\n');
}

/// "input (sine)" for one input; "inputs voltage (sine), load (prbs)" for several; with the outputs
/// when there are several.
fn inputs_described(p: &dyndiag_plant::Plant) -> String {
    if p.inputs.len() == 1 && p.q() == 1 {
        return format!("input ({})", p.inputs[0].kind());
    }
    let inputs = p
        .input_names
        .iter()
        .zip(&p.inputs)
        .map(|(n, i)| format!("{n} ({})", i.kind()))
        .collect::<Vec<_>>()
        .join(", ");
    format!("inputs {inputs} and outputs {}", p.output_names.join(", "))
}
