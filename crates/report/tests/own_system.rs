//! The report states what it computed for the system it ran on: on a system unlike the paper's
//! example (the DC motor drive of `examples/dc-motor`), none of the paper's figures or the gravimeter
//! example's assumptions, and the system's own names and numbers.

use std::path::{Path, PathBuf};

use dyndiag_report::build::paper_comparison;
use dyndiag_system::{Outcome, run_system};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Run the system file `examples/dc-motor/system.toml` from the repository, its files named by
/// their paths relative to the repository root.
fn run_dc_motor() -> Outcome {
    let dir = "examples/dc-motor";
    let read = |name: &str| -> Result<(String, String), String> {
        let rel = format!("{dir}/{name}");
        std::fs::read_to_string(root().join(&rel))
            .map(|t| (rel.clone(), t))
            .map_err(|e| format!("cannot read {rel}: {e}"))
    };
    let (file, text) = read("system.toml").unwrap();
    run_system(&file, &text, &read, None, &|_| {}, &|_, _| {}).unwrap_or_else(|e| panic!("{e}"))
}

/// The HTML without its inline SVG documents (whose coordinates are numbers of every kind).
fn without_svg(html: &str) -> String {
    let mut out = String::new();
    let mut rest = html;
    while let Some(i) = rest.find("<svg") {
        out.push_str(&rest[..i]);
        match rest[i..].find("</svg>") {
            Some(j) => rest = &rest[i + j + 6..],
            None => {
                rest = "";
                break;
            }
        }
    }
    out.push_str(rest);
    out
}

/// Whether `needle` occurs in `hay` not as part of a longer word or number.
fn has_word(hay: &str, needle: &str) -> bool {
    let word = |c: char| c.is_alphanumeric() || c == '.' || c == '_';
    hay.match_indices(needle).any(|(i, _)| {
        let before = hay[..i].chars().next_back();
        let after = hay[i + needle.len()..].chars().next();
        !before.is_some_and(word) && !after.is_some_and(word)
    })
}

/// The repository paths a text cites (`docs/…`, `examples/…`, `crates/…`).
fn cited_paths(text: &str) -> Vec<String> {
    let path_char = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '.' | '/' | '-');
    let mut v = Vec::new();
    for prefix in ["docs/", "examples/", "crates/"] {
        for (i, _) in text.match_indices(prefix) {
            if text[..i].chars().next_back().is_some_and(path_char) {
                continue;
            }
            let p: String = text[i..].chars().take_while(|&c| path_char(c)).collect();
            v.push(p.trim_end_matches(['.', ',', ')']).to_string());
        }
    }
    v
}

/// The inline SVG of the report's Figure 2 (in the frame of class `fig graph`).
fn figure2(html: &str) -> &str {
    let at = html
        .find("<div class=\"fig graph\">")
        .expect("the figure 2 frame");
    let start = at + html[at..].find("<svg").unwrap();
    let end = start + html[start..].find("</svg>").unwrap() + 6;
    &html[start..end]
}

/// Figure 2 is shown at its own size (never scaled down) with text of at least 11 px.
pub fn assert_figure2_legible(html: &str) {
    assert!(
        html.contains(".fig svg{max-width:none"),
        "figures are not scaled down"
    );
    let svg = figure2(html);
    let doc = roxmltree::Document::parse(svg).unwrap();
    let root = doc.root_element();
    let width: f64 = root.attribute("width").unwrap().parse().unwrap();
    let view: Vec<f64> = root
        .attribute("viewBox")
        .unwrap()
        .split_whitespace()
        .map(|x| x.parse().unwrap())
        .collect();
    let scale = width / view[2];
    let smallest = doc
        .descendants()
        .filter_map(|n| n.attribute("font-size"))
        .map(|f| f.parse::<f64>().unwrap())
        .fold(f64::INFINITY, f64::min);
    assert!(smallest.is_finite());
    assert!(
        smallest * scale >= 11.0,
        "smallest font {smallest} px at scale {scale}"
    );
}

#[test]
fn a_system_unlike_the_paper_gets_only_its_own_numbers() {
    let o = run_dc_motor();
    assert!(paper_comparison(&o).is_none());
    let report = dyndiag_report::build(&o, &|_| None);
    let html = dyndiag_report::html::render(&report);
    let md = dyndiag_report::markdown::render(&report);
    let text = without_svg(&html);
    for (name, doc) in [("report.html", text.as_str()), ("report.md", md.as_str())] {
        // None of the paper's figures (in the parts that would state them: level 1 and the notes;
        // the campaign's counts elsewhere may be any number), none of the AUV or gravimeter
        // example's assumptions.
        let level1 = &doc[..doc.find("Level 2").unwrap()];
        let notes = &doc[doc.find("Notes and assumptions").unwrap()..];
        for figure in ["684", "192", "2 / 8"] {
            assert!(!has_word(level1, figure), "{name} has {figure}");
            assert!(!has_word(notes, figure), "{name} has {figure}");
        }
        for phrase in ["36 paths", "25 modules", "≈ 25 %", "≈ 50 %", "Ke", "AUV"] {
            assert!(!doc.contains(phrase), "{name} has {phrase}");
        }
        let lower = doc.to_lowercase();
        for word in ["gravimeter", "heav", "paper", "reproduction"] {
            assert!(!lower.contains(word), "{name} has {word}");
        }
        // No Debug output.
        assert!(!doc.contains("Some(") && !has_word(doc, "None"), "{name}");
        // The system's own: its name, its plant, its banks, the files it was read from.
        for own in [
            "DC motor drive",
            "DC motor speed drive",
            "speed-residual",
            "speed-envelope",
            "TACHO_RX",
            "examples/dc-motor/motor.toml",
            "R = 2, L = 0.1, Kb = 0.1",
        ] {
            assert!(doc.contains(own), "{name} lacks {own}");
        }
        // Every file it cites exists.
        for p in cited_paths(doc) {
            assert!(root().join(&p).exists(), "{name} cites {p}");
        }
    }
    // Its module and path counts, computed.
    assert_eq!((o.graph.module_count(), o.cover.paths.len()), (6, 4));
    assert!(html.contains("<td>software modules</td><td>6</td>"), "{text}");
    assert!(html.contains("<td>computational paths (chains)</td><td>4 (proved minimum)</td>"));
    assert!(md.contains("| software modules | 6 |"), "{md}");
    assert!(
        md.contains("| computational paths (chains) | 4 (proved minimum) |"),
        "{md}"
    );
    // The SVG figures too say nothing of the gravimeter.
    assert!(!html.to_lowercase().contains("gravimeter"));
    assert_figure2_legible(&html);
    check_undetermined(&o, &html, &md);
    check_timeline(&o, &html);
}

/// Every cell of the tables of decisions says how many decisions were undetermined, in both formats.
fn check_undetermined(o: &Outcome, html: &str, md: &str) {
    use dyndiag_report::tables::{false_alarms, wrong_decisions};
    let r = &o.units[0].results;
    // The interval bank leaves decisions undetermined here: the counts are not all zero.
    assert!(r.cells.iter().any(|c| c.undetermined > 0));
    let grid = r.grid();
    for t in [wrong_decisions(r), false_alarms(r)] {
        for (bank, entries) in &t.rows {
            for (j, e) in entries.iter().enumerate() {
                let c = r.cell(bank, grid[j].0, grid[j].1).unwrap();
                let n = if t.title.starts_with("Wrong") {
                    c.undetermined
                } else {
                    c.fault_free.undetermined
                };
                let e = e.as_ref().unwrap();
                assert_eq!(e.note, format!("{n} undet."), "{} {bank} {j}", t.title);
                let cell_html = format!("{}<span class=\"und\">{n} undet.</span></td>", e.text);
                assert!(html.contains(&cell_html), "{cell_html}");
                let shown = if e.best {
                    format!("**{}**", e.text)
                } else {
                    e.text.clone()
                };
                let cell_md = format!(" {shown} ({n} undet.) |");
                assert!(md.contains(&cell_md), "{cell_md}");
            }
        }
    }
    // The table of every cell has the count of each cell.
    for c in &r.cells {
        let row = format!(
            "| {} | {} | {} | {} | {} | {} |",
            c.bank,
            dyndiag_report::tables::level(c.fault),
            dyndiag_report::tables::level(c.disturbance),
            c.decisions,
            c.errors,
            c.undetermined
        );
        assert!(md.contains(&row), "{row}");
    }
}

/// The live timeline marks every period with a failed response, the fault and the detection, with a
/// legend.
fn check_timeline(o: &Outcome, html: &str) {
    let l = o.live.as_ref().unwrap();
    assert!(l.detected && l.addressing_failures > 0);
    let at = html
        .find("<title>Live run: periods, fault, alarms, detection</title>")
        .unwrap();
    let start = html[..at].rfind("<svg").unwrap();
    let end = at + html[at..].find("</svg>").unwrap() + 6;
    let doc = roxmltree::Document::parse(&html[start..end]).unwrap();
    let class = |c: &str| {
        doc.descendants()
            .filter(|n| n.attribute("class") == Some(c))
            .count()
    };
    let mut periods: Vec<u64> = l.failures.iter().map(|f| f.period).collect();
    periods.sort_unstable();
    periods.dedup();
    assert!(!periods.is_empty());
    assert_eq!(class("alarm"), periods.len());
    assert_eq!(class("fault"), 1);
    assert_eq!(class("detection"), 1);
    let legend: String = doc
        .descendants()
        .filter(|n| n.is_text())
        .filter_map(|n| n.text())
        .collect();
    assert!(legend.contains("alarm: failed responses in period"), "{legend}");
    assert!(
        legend.contains("fault injected: active from period 10"),
        "{legend}"
    );
    assert!(legend.contains(&format!(
        "first detection: period {}",
        l.first_detection_period.unwrap()
    )));
}

/// Each unit's outlook is in the report beside what the campaign found: a row per assessed bank, a
/// verdict and the measured wrong decisions in every cell; Kalman banks have no row.
#[test]
fn the_outlook_stands_beside_the_campaign() {
    let o = run_dc_motor();
    let report = dyndiag_report::build(&o, &|_| None);
    let md = dyndiag_report::markdown::render(&report);
    let html = dyndiag_report::html::render(&report);
    for text in [&md, &html] {
        assert_eq!(
            text.matches("Predicted before the campaign").count(),
            o.units.len(),
            "one per unit"
        );
    }
    for u in &o.units {
        let t = dyndiag_report::tables::outlook(&u.results, &u.outlook).expect("an outlook table");
        let banks: Vec<&str> = t.rows.iter().map(|(b, _)| b.as_str()).collect();
        // every bank but the Kalman ones (the outlook does not assess them)
        for b in &u.plant.banks {
            let kalman = b.kind().as_str() == "kalman";
            assert_eq!(banks.contains(&b.name.as_str()), !kalman, "{}: {banks:?}", b.name);
        }
        for (_, entries) in &t.rows {
            assert_eq!(entries.len(), t.columns.len());
            for e in entries.iter().flatten() {
                assert!(
                    [
                        "separable",
                        "marginal",
                        "hidden",
                        "indistinguishable",
                        "no design"
                    ]
                    .contains(&e.text.as_str()),
                    "{}",
                    e.text
                );
                assert!(e.note.ends_with("% wrong"), "{}", e.note);
            }
        }
    }
}
