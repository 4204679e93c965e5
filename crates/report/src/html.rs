//! The diagnosis report: one self-contained HTML file (inline SVG and CSS, no network) and the same
//! numbers as Markdown.

use std::fmt::Write as _;

use dyndiag_campaign::compare::{CompareOptions, banks_svg};
use dyndiag_campaign::figure::{FigureOptions, figure3_svg, paper_points, points};
use dyndiag_parallel::fault::FaultKind;
use dyndiag_render::{RenderOptions, graph_svg, xml_escape as esc};

use dyndiag_campaign::Cell;

use crate::run::Outcome;
use crate::tables::{self, Pivot};

/// The report's style sheet (inline: the report is a single file).
const STYLE: &str = "body{font-family:system-ui,-apple-system,'Segoe UI',Helvetica,Arial,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;line-height:1.45}\
         h1{font-size:1.7em;margin-bottom:.2em}h2{margin-top:1.8em;border-bottom:1px solid #ddd;padding-bottom:.2em}\
         table{border-collapse:collapse;margin:.8em 0}td,th{border:1px solid #ccc;padding:.3em .6em;text-align:right}\
         th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}.note{color:#555;font-size:.92em}\
         .fig{overflow-x:auto;border:1px solid #eee;padding:.5em;margin:.8em 0}.fig svg{max-width:100%;height:auto}.ok{color:#1a7f37;font-weight:600}.pivot th{text-align:center}.best{font-weight:700;background:#e6f4ea}details{margin:.8em 0}summary{cursor:pointer;color:#0b5cad}.bad{color:#b22;font-weight:600}";

/// Rows of the paper-versus-dyndiag table: (what, paper, dyndiag).
pub fn comparison(o: &Outcome) -> Vec<(String, String, String)> {
    let s = &o.doc.summary;
    let (lo, hi) = o.cover.length_range().unwrap_or((0, 0));
    let coverage = if s.faults > s.undetectable {
        100.0 * s.detected as f64 / (s.faults - s.undetectable) as f64
    } else {
        100.0
    };
    vec![
        (
            "software modules".into(),
            "25".into(),
            o.graph.module_count().to_string(),
        ),
        ("exchanges".into(), "—".into(), o.graph.edges().len().to_string()),
        (
            "computational paths (chains)".into(),
            "36".into(),
            format!("{} (proved minimum)", o.cover.paths.len()),
        ),
        (
            "shortest / longest path (modules)".into(),
            "2 / 8".into(),
            format!("{lo} / {hi}"),
        ),
        (
            "state dimension of the parallel model".into(),
            "192".into(),
            s.state_dim.to_string(),
        ),
        (
            "test and reference sequences".into(),
            "684".into(),
            format!("{} ({} tests)", s.sequences, s.tests),
        ),
        (
            "tests if run under every shift".into(),
            "—".into(),
            s.tests_all_shifts.to_string(),
        ),
        ("faults of the class".into(), "—".into(), s.faults.to_string()),
        (
            "detected / undetectable / missed".into(),
            "—".into(),
            format!("{} / {} / {}", s.detected, s.undetectable, s.missed),
        ),
        (
            "coverage of detectable faults".into(),
            "100 %".into(),
            format!("{coverage:.0} %"),
        ),
    ]
}

/// A timeline of the live run: periods, the fault's start, the first detection.
fn timeline_svg(l: &dyndiag_live::report::Report, fault_from: Option<u64>) -> String {
    let (w, h, left, right) = (760.0, 90.0, 40.0, 20.0);
    let span = l.periods.max(1) as f64;
    let x = |p: u64| left + (w - left - right) * p as f64 / span;
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">"
    );
    let _ = write!(
        s,
        "<line x1=\"{left}\" y1=\"45\" x2=\"{}\" y2=\"45\" stroke=\"#555\" stroke-width=\"2\"/>",
        w - right
    );
    for p in (0..=l.periods).step_by(((l.periods / 10).max(1)) as usize) {
        let _ = write!(
            s,
            "<line x1=\"{0:.1}\" y1=\"40\" x2=\"{0:.1}\" y2=\"50\" stroke=\"#555\"/><text x=\"{0:.1}\" y=\"66\" text-anchor=\"middle\">{p}</text>",
            x(p)
        );
    }
    if let Some(f) = fault_from {
        let _ = write!(
            s,
            "<rect x=\"{:.1}\" y=\"36\" width=\"{:.1}\" height=\"18\" fill=\"#d62728\" opacity=\"0.25\"/><text x=\"{:.1}\" y=\"28\" fill=\"#b22\">fault injected (period {f})</text>",
            x(f),
            x(l.periods) - x(f),
            x(f)
        );
    }
    if let Some(d) = l.first_detection_period {
        let _ = write!(
            s,
            "<path d=\"M{0:.1} 30 L{0:.1} 56\" stroke=\"#1f77b4\" stroke-width=\"3\"/><text x=\"{0:.1}\" y=\"84\" fill=\"#1f77b4\" text-anchor=\"middle\">detected (period {d})</text>",
            x(d)
        );
    }
    s.push_str("<text x=\"4\" y=\"49\">period</text></svg>");
    s
}

/// The report as a self-contained HTML page.
pub fn report_html(o: &Outcome) -> String {
    let mut h = String::new();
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
    let _ = write!(
        h,
        "<h3>Paper versus dyndiag</h3><table><tr><th></th><th>paper</th><th>dyndiag</th></tr>"
    );
    for (what, paper, ours) in comparison(o) {
        let _ = write!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(&what),
            esc(&paper),
            esc(&ours)
        );
    }
    h.push_str("</table>");
    let svg = graph_svg(&o.graph, &o.cover.paths, &RenderOptions::default());
    let _ = write!(
        h,
        "<h3>Information graph with its computational paths (the paper's Figure 2)</h3><div class=\"fig\">{svg}</div>"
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
        let from = o.spec.computing.live.as_ref().and_then(|ls| {
            ls.inject
                .iter()
                .filter_map(|s| s.rsplit_once('@').and_then(|(_, p)| p.parse::<u64>().ok()))
                .min()
        });
        let _ = write!(
            h,
            "<h3>Live run: the parallel model built into the running system</h3><p><b>Verdict:</b> {}</p><p>{} transport, {} periods, {} exchanges, injected: {}. {} Suspected exchanges: {}. Wrong responses before the fault started (false alarms): {}.</p><div class=\"fig\">{}</div>",
            esc(&l.verdict),
            esc(&l.transport),
            l.periods,
            l.exchanges,
            esc(&if l.faults_injected.is_empty() {
                "none".to_string()
            } else {
                l.faults_injected.join(", ")
            }),
            match (l.detected, l.first_detection_period, l.detection_latency) {
                (true, Some(p), Some(d)) => format!(
                    "Detected in period {p}, {d} periods after the fault started (one full test cycle is {} periods).",
                    l.full_test_cycle
                ),
                (true, _, _) => "Detected.".to_string(),
                _ => "No fault detected.".to_string(),
            },
            esc(&l
                .suspects
                .iter()
                .map(|[a, b]| format!("{a} → {b}"))
                .collect::<Vec<_>>()
                .join(", ")),
            l.false_alarms,
            timeline_svg(l, from)
        );
    }
    // Level 2.
    for u in &o.units {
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
            "<h3>Probability of a wrong decision (the paper's Figure 3)</h3><div class=\"fig\">{fig}</div>"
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
                "<p>At the hardest cell ({} fault, {} disturbance) the bank with the fewest wrong decisions is <b>{}</b>: {} % (95 %: {}–{} %).{}</p>",
                tables::level(f),
                tables::level(d),
                esc(&best.bank),
                tables::pct(best.p_error),
                tables::pct(best.ci95[0]),
                tables::pct(best.ci95[1]),
                if (f - 0.1).abs() < 1e-9 && (d - 1.0).abs() < 1e-9 {
                    " The paper, there: interval bank ≈ 25 %, Luenberger bank ≈ 50 %."
                } else {
                    ""
                }
            );
        }
        for t in tables::all(r) {
            pivot_html(&mut h, &t);
        }
        let _ = write!(
            h,
            "<p class=\"note\">{} runs per cell and {} fault-free runs, seed {}. Hover over a number for its interval and counts. Highlighted: the fewest wrong decisions of a column, and the fewest fault-free decisions other than “no fault” (false alarms and undetermined ones together).</p>",
            r.runs,
            r.cells.first().map_or(0, |c| c.fault_free.runs),
            r.seed
        );
        h.push_str(
            "<details><summary>Every cell</summary><table><tr><th>bank</th><th>fault</th><th>disturbance</th><th>decisions</th><th>wrong</th><th>p_error</th><th>95 % (Wilson)</th><th>latency mean / p90</th><th>detected</th><th>false alarms</th><th>tuned</th></tr>",
        );
        for c in &r.cells {
            let l = &c.latency;
            let _ = write!(
                h,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{} %</td><td>{}–{} %</td><td>{}</td><td>{} / {}</td><td>{}</td><td>{}</td></tr>",
                esc(&c.bank),
                tables::level(c.fault),
                tables::level(c.disturbance),
                c.decisions,
                c.errors,
                tables::pct(c.p_error),
                tables::pct(c.ci95[0]),
                tables::pct(c.ci95[1]),
                latency_text(c),
                l.detected,
                l.switches,
                false_alarm_text(c),
                c.tuned.map(|t| format!("{t}")).unwrap_or_else(|| "—".into())
            );
        }
        h.push_str("</table></details>");
    }
    h.push_str(
        "<h2>Assumptions of this reproduction</h2><ul>\
         <li>The information graph is a reconstruction from the paper's description (its Figure 2 is not available as text); see docs/auv-example.md.</li>\
         <li>The parallel model uses the session semantics of the project's reference (test-based-diagnosis.md); tests are counted as (chain, shift 0, input sequence) from the zero state.</li>\
         <li>The paper gives no parameter values for the gravimeter platform: the values, disturbances, noise and observer poles are assumptions stated with their reasons in the plant file and docs/plant-format.md.</li>\
         <li>The Monte Carlo protocol (run length, decision instants, guard time, periodic fault switching, noise bound, counting of undetermined decisions) is dyndiag's (docs/evaluation.md); the paper's is not given.</li></ul>",
    );
    h.push_str("<p class=\"note\">Produced by dyndiag.</p></body></html>\n");
    h
}

/// The same numbers as Markdown.
pub fn report_md(o: &Outcome) -> String {
    let mut m = format!(
        "# dyndiag report — {}\n\n{}\n\n## Level 1: the distributed computing system\n\n| | paper | dyndiag |\n|---|---:|---:|\n",
        o.spec.name, o.spec.description
    );
    for (what, paper, ours) in comparison(o) {
        let _ = writeln!(m, "| {what} | {paper} | {ours} |");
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
        let _ = writeln!(
            m,
            "Live run ({}): verdict: {}. {} periods, {} exchanges, injected {}, detected {} (period {:?}, latency {:?}), suspects {:?}, false alarms {}.\n",
            l.transport,
            l.verdict,
            l.periods,
            l.exchanges,
            l.faults_injected.join(", "),
            l.detected,
            l.first_detection_period,
            l.detection_latency,
            l.suspects,
            l.false_alarms
        );
    }
    for u in &o.units {
        let r = &u.results;
        let _ = writeln!(m, "## Level 2: {} (hosted by {})\n", u.plant.name, u.host);
        if let Some((f, d, best)) = tables::best_at_hardest(r) {
            let _ = writeln!(
                m,
                "At the hardest cell ({} fault, {} disturbance) the bank with the fewest wrong decisions is **{}**: {} % (95 %: {}–{} %).\n",
                tables::level(f),
                tables::level(d),
                best.bank,
                tables::pct(best.p_error),
                tables::pct(best.ci95[0]),
                tables::pct(best.ci95[1])
            );
        }
        for t in tables::all(r) {
            pivot_md(&mut m, &t);
        }
        let _ = writeln!(
            m,
            "Columns are fault / disturbance. **Bold**: the fewest wrong decisions of a column, and the fewest fault-free decisions other than “no fault” (false alarms and undetermined ones together). {} runs per cell and {} fault-free runs, seed {}.\n",
            r.runs,
            r.cells.first().map_or(0, |c| c.fault_free.runs),
            r.seed
        );
        m.push_str("| bank | fault | disturbance | decisions | wrong | p_error | 95 % | latency mean / p90 | detected | false alarms |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n");
        for c in &r.cells {
            let _ = writeln!(
                m,
                "| {} | {} | {} | {} | {} | {} % | {}–{} % | {} | {} / {} | {} |",
                c.bank,
                tables::level(c.fault),
                tables::level(c.disturbance),
                c.decisions,
                c.errors,
                tables::pct(c.p_error),
                tables::pct(c.ci95[0]),
                tables::pct(c.ci95[1]),
                latency_text(c),
                c.latency.detected,
                c.latency.switches,
                false_alarm_text(c)
            );
        }
        m.push('\n');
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
                    let _ = write!(h, "<td{class}{tip}>{}</td>", esc(&e.text));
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
            match e {
                Some(e) if e.best => {
                    let _ = write!(m, " **{}** |", e.text);
                }
                Some(e) => {
                    let _ = write!(m, " {} |", e.text);
                }
                None => m.push_str(" |"),
            }
        }
        m.push('\n');
    }
    m.push('\n');
}
