//! The live run's timeline, an SVG drawing: its periods, the fault's start, every alarm, module
//! outages, exchange anomalies and the first detection, with a legend.

use std::fmt::Write as _;

use dyndiag_render::xml_escape as esc;

/// What the timeline shows, in words (its SVG title).
pub const TITLE: &str = "Live run: periods, fault, alarms, detection";

/// The periods in which the live run's diagnostic tool found a wrong or missing response (the
/// alarms), ascending and distinct, from the failures the report keeps.
pub(crate) fn alarm_periods(l: &dyndiag_live::report::Report) -> Vec<u64> {
    let mut v: Vec<u64> = l.failures.iter().map(|f| f.period).collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// What the alarms of a live run were, in words: `failed responses in periods 10, 12 (8 in all)`.
pub(crate) fn alarms_text(l: &dyndiag_live::report::Report) -> String {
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
pub fn timeline_svg(l: &dyndiag_live::report::Report, fault_from: Option<u64>) -> String {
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
        "<svg xmlns=\"http://www.w3.org/2000/svg\" viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\"><title>{TITLE}</title>"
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
