//! Names as hostile as the formats allow — `|`, `<`, `&`, `*`, `_`, backticks, backslashes, quotes,
//! `#`, list markers, line breaks (LF and CR LF) — in the system's name and description, the graph's
//! title and modules, the plant's name, banks and faults, through a whole-system run and both
//! renderings of its report: the HTML page parses as XML with no element that a name brought in,
//! and every name is a text of it; every Markdown table has as many cells in every row as in its
//! header, and every name reads back from the Markdown where it stands.

use std::collections::BTreeSet;
use std::path::Path;

use dyndiag_report::markdown::unescape;
use dyndiag_report::model::Drawing;

const SYSTEM: &str = "sys | <b>name</b> & *all*";
const DESCRIPTION: &str = "1. a description\nof two lines, `code` and [a](link) & <i>";
const GRAPH_TITLE: &str = "graph # <title> | _x_";
const IN: &str = "in|put <a> & \"q\"";
const MID: &str = "mid*dle*\n`tick` _x_ \\back";
const OUT: &str = "out # [x](y) 'apos'";
const LOG: &str = "- log ~~s~~ $m$";
const PLANT: &str = "motor | <b>\"drive\"</b> & *co*\r\nline2 `x` _y_ \\z #";
const RESIDUAL: &str = "speed|residual <i>&amp;";
const ENVELOPE: &str = "*env*\n_elope_ `c` \\d";
const FAULT: &str = "R | <f> & \"*\"";

/// `s` as a TOML basic string.
fn toml_string(s: &str) -> String {
    let mut out = String::from("\"");
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

fn graph() -> String {
    let q = toml_string;
    format!(
        "title = {}\ninputs = [{}]\noutputs = [{}, {}]\nmodules = [{}, {}, {}, {}]\nedges = [[{}, {}], [{}, {}], [{}, {}], [{}, {}]]\n",
        q(GRAPH_TITLE),
        q(IN),
        q(OUT),
        q(LOG),
        q(IN),
        q(MID),
        q(OUT),
        q(LOG),
        q(IN),
        q(MID),
        q(MID),
        q(OUT),
        q(IN),
        q(LOG),
        q(MID),
        q(LOG),
    )
}

/// The DC motor example with its plant, banks and winding fault renamed.
fn plant() -> String {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut text = std::fs::read_to_string(root.join("examples/dc-motor/motor.toml")).unwrap();
    for (from, to) in [
        ("DC motor speed drive", PLANT),
        ("speed-residual", RESIDUAL),
        ("speed-envelope", ENVELOPE),
        ("R", FAULT),
    ] {
        let from = format!("name = \"{from}\"");
        assert_eq!(text.matches(&from).count(), 1, "{from}");
        text = text.replace(&from, &format!("name = {}", toml_string(to)));
    }
    text
}

fn system() -> String {
    let q = toml_string;
    format!(
        "name = {}\ndescription = {}\n[computing]\ngraph = \"g.toml\"\n[computing.live]\nperiods = 30\njitter_us = 0\ninject = [{}]\n[[units]]\nplant = \"p.toml\"\nhost = {}\nruns = 2\n",
        q(SYSTEM),
        q(DESCRIPTION),
        q(&format!("lost:{IN}->{MID}@5")),
        q(MID),
    )
}

/// The cells of a Markdown table row (`| a | b |`), split at the pipes no backslash escapes.
fn cells(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut chars = line.chars();
    while let Some(c) = chars.next() {
        match c {
            '\\' => {
                out.last_mut().unwrap().push(c);
                if let Some(n) = chars.next() {
                    out.last_mut().unwrap().push(n);
                }
            }
            '|' => out.push(String::new()),
            c => out.last_mut().unwrap().push(c),
        }
    }
    // Outside the first and last pipe: nothing.
    assert!(
        out.first().unwrap().is_empty() && out.last().unwrap().trim().is_empty(),
        "{line:?}"
    );
    out[1..out.len() - 1]
        .iter()
        .map(|c| c.trim_matches(' ').to_string())
        .collect()
}

/// Every table of a Markdown text: its rows of cells, the delimiter row included.
fn tables(md: &str) -> Vec<Vec<Vec<String>>> {
    let mut out: Vec<Vec<Vec<String>>> = Vec::new();
    let mut in_table = false;
    for line in md.lines() {
        if line.starts_with('|') {
            if !in_table {
                out.push(Vec::new());
            }
            out.last_mut().unwrap().push(cells(line));
            in_table = true;
        } else {
            in_table = false;
        }
    }
    out
}

/// A line break as an HTML parser reads it (CR LF and CR are LF).
fn lf(s: &str) -> String {
    s.replace("\r\n", "\n").replace('\r', "\n")
}

#[test]
fn hostile_names_round_trip_through_both_renderings() {
    let (g, p) = (graph(), plant());
    let resolve = |name: &str| -> Result<(String, String), String> {
        match name {
            "g.toml" => Ok((name.into(), g.clone())),
            "p.toml" => Ok((name.into(), p.clone())),
            _ => Err(format!("no {name}")),
        }
    };
    let o = dyndiag_system::run_system("s.toml", &system(), &resolve, None, &|_| {}, &|_, _| {})
        .unwrap_or_else(|e| panic!("{e}"));
    let live = o.live.as_ref().expect("a live run");
    assert!(live.detected, "{}", live.verdict);
    let files = |d: Drawing| match d {
        Drawing::ErrorProbability(_) => Some("figure 3 (a).svg".to_string()),
        Drawing::Graph => Some("figure2.svg".to_string()),
        _ => None,
    };
    let report = dyndiag_report::build(&o, &files);
    let html = dyndiag_report::html::render(&report);
    let md = dyndiag_report::markdown::render(&report);
    let banks = [RESIDUAL, ENVELOPE];

    // The HTML page is well-formed XML once its one void element is closed (HTML needs no closing
    // slash; XML does), and holds no element but the report's own.
    let xml = html.replacen("<meta charset=\"utf-8\">", "<meta charset=\"utf-8\"/>", 1);
    let opts = roxmltree::ParsingOptions {
        allow_dtd: true,
        ..roxmltree::ParsingOptions::default()
    };
    let doc = roxmltree::Document::parse_with_options(&xml, opts).unwrap_or_else(|e| panic!("{e}"));
    let svg_ns = "http://www.w3.org/2000/svg";
    let tags: BTreeSet<&str> = doc
        .descendants()
        .filter(|n| n.is_element() && n.tag_name().namespace() != Some(svg_ns))
        .map(|n| n.tag_name().name())
        .collect();
    let allowed = [
        "html", "head", "meta", "title", "style", "body", "h1", "h2", "h3", "p", "b", "table", "tr", "th",
        "td", "span", "ul", "li", "div", "details", "summary",
    ];
    assert!(tags.iter().all(|t| allowed.contains(t)), "{tags:?}");
    // Every name is a text of the page, as written (line breaks as a parser reads them).
    let text_of = |tag: &str| -> Vec<String> {
        doc.descendants()
            .filter(|n| n.has_tag_name(tag) && n.tag_name().namespace() != Some(svg_ns))
            .map(|n| {
                n.descendants()
                    .filter(|t| t.is_text())
                    .filter_map(|t| t.text())
                    .collect::<String>()
            })
            .collect()
    };
    let title = format!("dyndiag report — {SYSTEM}");
    assert_eq!(text_of("title"), std::slice::from_ref(&title));
    assert_eq!(text_of("h1"), std::slice::from_ref(&title));
    assert!(text_of("p").contains(&DESCRIPTION.to_string()));
    let unit = format!("Level 2: dynamic unit — {} (hosted by {MID})", lf(PLANT));
    assert!(text_of("h2").contains(&unit), "{:?}", text_of("h2"));
    let tds: BTreeSet<String> = text_of("td").into_iter().collect();
    for bank in banks {
        assert!(tds.contains(bank), "{bank:?}");
    }
    let best = text_of("b");
    assert!(best.iter().any(|b| banks.contains(&b.as_str())), "{best:?}");
    let notes = text_of("li").join("\n");
    for name in [GRAPH_TITLE, &lf(PLANT), MID, RESIDUAL, ENVELOPE] {
        assert!(notes.contains(name), "{name:?} in the notes");
    }
    let live_text = text_of("p").join("\n");
    assert!(live_text.contains(&format!("lost:{IN}->{MID}@5")), "{live_text}");

    // Markdown: every row of a table as wide as its header; the names read back from the cells.
    let tables = tables(&md);
    assert!(tables.len() >= 8, "{md}");
    let mut names = BTreeSet::new();
    for t in &tables {
        let width = t[0].len();
        for (i, row) in t.iter().enumerate() {
            assert_eq!(row.len(), width, "row {i} of {t:?}");
        }
        assert!(t[1].iter().all(|c| c == "---" || c == "---:"), "{t:?}");
        names.extend(t.iter().skip(2).map(|r| unescape(&r[0])));
    }
    for bank in banks {
        assert!(names.contains(bank), "{bank:?} in {names:?}");
    }
    // The headings hold one line each, and read back.
    let headings: Vec<String> = md
        .lines()
        .filter(|l| l.starts_with('#'))
        .map(|l| unescape(l.trim_start_matches('#').trim_start()))
        .collect();
    assert_eq!(headings[0], title);
    assert!(headings.contains(&format!("Level 2: dynamic unit — {PLANT} (hosted by {MID})")));
    // Paragraphs and list items read back as a whole.
    let all = unescape(&md);
    for text in [
        DESCRIPTION.to_string(),
        format!("(“{GRAPH_TITLE}”)"),
        format!("The dynamic unit “{PLANT}” (hosted by {MID})"),
        format!("lost:{IN}->{MID}@5"),
    ] {
        assert!(all.contains(&text), "{text:?}");
    }
    // No line of the Markdown starts a list, a quote or a heading that the report did not write.
    for line in md.lines() {
        let t = line.trim_start();
        if t.starts_with("- ") {
            assert!(line.starts_with("- "), "{line:?}");
        }
        assert!(!t.starts_with('>') && !t.starts_with("1. "), "{line:?}");
        if t.starts_with('#') {
            assert!(headings.contains(&unescape(t.trim_start_matches('#').trim_start())));
        }
    }
    // The figures are links to the files named, the one with blanks in angle brackets.
    assert!(md.contains("](<figure 3 (a).svg>)"), "{md}");
    assert!(md.contains("](figure2.svg)"));
}
