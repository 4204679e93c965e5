//! The report's content, built once from a run's outcome: what it says about every level, as a
//! [`Report`] for the renderers. Everything the report states is decided here; nothing here knows
//! HTML or Markdown.

use dyndiag_campaign::Cell as CampaignCell;
use dyndiag_parallel::fault::FaultKind;
use dyndiag_render::{Direction, RenderOptions, graph_svg};
use dyndiag_system::{Outcome, UnitOutcome};

use crate::figures::{paper_points, points};
use crate::model::{
    Block, Cell, Drawing, Figure, MarksKey, Report, Row, Section, Status, Table, TableKind, Text,
};
use crate::tables::{self, Pivot};
use crate::timeline::{alarms_text, timeline_svg};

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

/// The live run in words: transport, periods, exchanges,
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
    let at: Vec<&CampaignCell> = r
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

/// `0.26 / 0.45 s`, or `—` when no switch was detected.
fn latency_text(c: &CampaignCell) -> String {
    c.latency
        .measured_mean()
        .map_or("—".into(), |m| format!("{m:.2} / {:.2} s", c.latency.p90))
}

/// `4.7 %`, or `—` when there were no fault-free decisions.
fn false_alarm_text(c: &CampaignCell) -> String {
    c.fault_free
        .measured_rate()
        .map_or("—".into(), |r| format!("{} %", tables::pct(r)))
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

/// A row of header cells.
fn header(cells: &[&str]) -> Vec<Cell> {
    cells.iter().map(|&c| Cell::new(c)).collect()
}

/// A pivot table under its title: a two-row header (the fault groups, then the disturbance levels),
/// one row per bank.
fn pivot_section(t: &Pivot) -> Block {
    let mut faults = vec![Cell::new("fault")];
    faults.extend(
        t.fault_groups()
            .into_iter()
            .map(|(f, n)| Cell::spanning(tables::level(f), n)),
    );
    let mut levels = vec![Cell::new("disturbance")];
    levels.extend(t.columns.iter().map(|&(_, d)| Cell::new(tables::level(d))));
    let rows = t
        .rows
        .iter()
        .map(|(bank, entries)| {
            let mut cells = vec![Cell::new(bank.as_str())];
            cells.extend(entries.iter().map(|e| match e {
                Some(e) => Cell {
                    tip: e.tip.clone(),
                    note: e.note.clone(),
                    best: e.best,
                    ..Cell::new(e.text.as_str())
                },
                None => Cell::new(""),
            }));
            Row { total: false, cells }
        })
        .collect();
    Block::Section(Section::new(
        t.title.as_str(),
        vec![Block::Table(Table {
            kind: TableKind::Pivot,
            header: vec![faults, levels],
            rows,
        })],
    ))
}

/// The computing level: its numbers (beside the paper's for the paper's example), the graph with its
/// paths, the fault simulation, the localisation and the live run.
fn level1(o: &Outcome, file_of: &dyn Fn(Drawing) -> Option<String>) -> Section {
    let auv = crate::paper::is_auv_software(&o.graph);
    let mut blocks = Vec::new();
    blocks.push(Block::Section(match paper_comparison(o) {
        Some(rows) => Section::new(
            "Paper versus dyndiag",
            vec![Block::Table(Table {
                kind: TableKind::Plain,
                header: vec![header(&["", "paper", "dyndiag"])],
                rows: rows
                    .into_iter()
                    .map(|(what, paper, ours)| Row::of([what, paper, ours]))
                    .collect(),
            })],
        ),
        None => Section::new(
            "Computed for this system",
            vec![Block::KeyValues(system_numbers(o))],
        ),
    }));
    let title = format!(
        "Information graph with its computational paths{}",
        if auv { " (the paper's Figure 2)" } else { "" }
    );
    blocks.push(Block::Section(Section::new(
        title.as_str(),
        vec![Block::Figure(Figure {
            drawing: Drawing::Graph,
            title: title.clone(),
            svg: figure2_svg(o),
            file: file_of(Drawing::Graph),
        })],
    )));
    let mut rows: Vec<Row> = FaultKind::ALL
        .iter()
        .filter_map(|kind| {
            let c = o.verification.by_kind.get(kind)?;
            Some(Row::of([
                kind.name().to_string(),
                c.faults.to_string(),
                c.detected.to_string(),
                c.undetectable.to_string(),
                c.missed.to_string(),
            ]))
        })
        .collect();
    let t = o.verification.total();
    let mut total = Row::of([
        "total".to_string(),
        t.faults.to_string(),
        t.detected.to_string(),
        t.undetectable.to_string(),
        t.missed.to_string(),
    ]);
    total.total = true;
    total.cells[4].status = Some(if t.missed == 0 { Status::Ok } else { Status::Bad });
    rows.push(total);
    let m = &o.verification.misroute_other_chain;
    rows.push(Row::of([
        "misaddressing into other chains".to_string(),
        m.faults.to_string(),
        m.detected.to_string(),
        m.undetectable.to_string(),
        m.missed.to_string(),
    ]));
    blocks.push(Block::Section(Section::new(
        "Fault simulation of the parallel model",
        vec![Block::Table(Table {
            kind: TableKind::Plain,
            header: vec![header(&[
                "fault kind",
                "faults",
                "detected",
                "undetectable",
                "missed",
            ])],
            rows,
        })],
    )));
    let r = &o.resolution;
    let groups = r
        .groups
        .iter()
        .filter(|g| g.len() > 1)
        .map(|g| {
            let names: Vec<String> = g
                .iter()
                .map(|&e| {
                    format!(
                        "{} → {}",
                        o.model.modules[o.model.edges[e].0], o.model.modules[o.model.edges[e].1]
                    )
                })
                .collect();
            Text::plain(names.join(", "))
        })
        .collect();
    blocks.push(Block::Section(Section::new(
        "Localisation resolution",
        vec![
            Block::paragraph(format!(
                "{} of {} exchanges are told apart by the set of chains that fail; the largest ambiguity group has {} exchanges.",
                r.unique,
                r.edges,
                r.largest()
            )),
            Block::List(groups),
        ],
    )));
    if let Some(l) = &o.live {
        blocks.push(Block::Section(Section::new(
            "Live run: the parallel model built into the running system",
            vec![
                Block::paragraph(Text::default().strong("Verdict:").then(format!(" {}", l.verdict))),
                Block::paragraph(live_text(l)),
                Block::Figure(Figure {
                    drawing: Drawing::Timeline,
                    title: crate::timeline::TITLE.to_string(),
                    svg: timeline_svg(l, fault_start(o)),
                    file: file_of(Drawing::Timeline),
                }),
            ],
        )));
    }
    Section::new(
        "Level 1: the distributed computing system (test-based diagnosis)",
        blocks,
    )
}

/// A dynamic unit (unit `i`): its figures, the best bank at the hardest cell, the paper's remark
/// for the paper's plant, the pivot tables with their key, the outlook and every cell.
fn level2(i: usize, u: &UnitOutcome, file_of: &dyn Fn(Drawing) -> Option<String>) -> Section {
    let gravimeter = crate::paper::is_gravimeter(&u.plant);
    let r = &u.results;
    let mut blocks = vec![Block::paragraph(u.plant.description.as_str())];
    let title = format!(
        "Probability of a wrong decision{}",
        if gravimeter {
            " (the paper's Figure 3)"
        } else {
            " versus fault size (interval banks solid, Luenberger banks dashed)"
        }
    );
    let drawing = Drawing::ErrorProbability(i);
    blocks.push(Block::Section(Section::new(
        title.as_str(),
        vec![Block::Figure(Figure {
            drawing,
            svg: dyndiag_draw::figure3_svg(&paper_points(r), &dyndiag_draw::FigureOptions::default()),
            title: title.clone(),
            file: file_of(drawing),
        })],
    )));
    if r.banks().len() > 2 {
        let title = "Every bank side by side (log scale)";
        let drawing = Drawing::Banks(i);
        blocks.push(Block::Section(Section::new(
            title,
            vec![Block::Figure(Figure {
                drawing,
                title: title.to_string(),
                svg: dyndiag_draw::banks_svg(&points(r), &dyndiag_draw::CompareOptions::default()),
                file: file_of(drawing),
            })],
        )));
    }
    if let Some((f, d, best)) = tables::best_at_hardest(r) {
        blocks.push(Block::paragraph(
            Text::plain(format!(
                "At the hardest cell ({} fault, {} disturbance) the bank with the fewest wrong decisions is ",
                tables::level(f),
                tables::level(d),
            ))
            .strong(best.bank.as_str())
            .then(format!(
                ": {} % (95 %: {}–{} %; {} of {} decisions undetermined).",
                tables::pct(best.p_error),
                tables::pct(best.ci95[0]),
                tables::pct(best.ci95[1]),
                best.undetermined,
                best.decisions
            )),
        ));
    }
    if let Some(remark) = figure3_remark(u) {
        blocks.push(Block::paper(remark));
    }
    blocks.extend(tables::all(r).iter().map(pivot_section));
    blocks.push(Block::MarksKey(MarksKey {
        lead: format!(
            "{} runs per cell and {} fault-free runs, seed {}.",
            r.runs,
            r.cells.first().map_or(0, |c| c.fault_free.runs),
            r.seed
        ),
        note: "how many of the cell's decisions were undetermined (“undet.”: no hypothesis or several left)".into(),
        tip: "its interval and counts".into(),
        best: "the fewest wrong decisions of a column, and the fewest fault-free decisions other than “no fault” (false alarms and undetermined ones together)".into(),
    }));
    if let Some(t) = tables::outlook(r, &u.outlook) {
        blocks.push(pivot_section(&t));
    }
    let rows = r
        .cells
        .iter()
        .map(|c| {
            let l = &c.latency;
            Row::of([
                c.bank.clone(),
                tables::level(c.fault),
                tables::level(c.disturbance),
                c.decisions.to_string(),
                c.errors.to_string(),
                c.undetermined.to_string(),
                format!("{} %", tables::pct(c.p_error)),
                format!("{}–{} %", tables::pct(c.ci95[0]), tables::pct(c.ci95[1])),
                latency_text(c),
                format!("{} / {}", l.detected, l.switches),
                false_alarm_text(c),
                format!("{} of {}", c.fault_free.undetermined, c.fault_free.decisions),
                c.tuned.map(|t| format!("{t}")).unwrap_or_else(|| "—".into()),
            ])
        })
        .collect();
    blocks.push(Block::Collapsed {
        summary: "Every cell".into(),
        blocks: vec![Block::Table(Table {
            kind: TableKind::Plain,
            header: vec![header(&[
                "bank",
                "fault",
                "disturbance",
                "decisions",
                "wrong",
                "undetermined",
                "p_error",
                "95 % (Wilson)",
                "latency mean / p90",
                "detected",
                "false alarms",
                "fault-free undetermined",
                "tuned",
            ])],
            rows,
        })],
    });
    Section::new(
        format!("Level 2: dynamic unit — {} (hosted by {})", u.plant.name, u.host),
        blocks,
    )
}

/// The report of a run: its title and description, the computing level, every dynamic unit, and the
/// notes and assumptions. `file_of` names the file beside the report that holds a drawing, where the
/// caller writes one (the Markdown refers to it; the HTML has every drawing inline).
pub fn build(o: &Outcome, file_of: &dyn Fn(Drawing) -> Option<String>) -> Report {
    let auv = crate::paper::is_auv_software(&o.graph);
    let mut sections = vec![level1(o, file_of)];
    sections.extend(o.units.iter().enumerate().map(|(i, u)| level2(i, u, file_of)));
    sections.push(Section::new(
        if auv {
            "Notes and assumptions of this reproduction"
        } else {
            "Notes and assumptions"
        },
        vec![
            Block::List(notes(o).into_iter().map(Text::plain).collect()),
            Block::note("Produced by dyndiag."),
        ],
    ));
    Report {
        title: format!("dyndiag report — {}", o.spec.name),
        intro: vec![Block::paragraph(o.spec.description.as_str())],
        sections,
    }
}
