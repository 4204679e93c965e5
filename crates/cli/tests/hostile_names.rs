//! Names as hostile as the plant format allows — a comma, a double quote, a line break (LF and CR
//! LF), a tab and XML's special characters in the names of the plant, its banks and its fault —
//! through every file `simulate`, `replay` and `evaluate` write: each CSV reads back with the csv
//! crate with every row as wide as its header and every name as written; each SVG is well-formed
//! XML naming them.

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use common::{columns, ok, same_decisions};

const PLANT: &str = "grav \"plant\",\nodd\tname";
const INTERVAL: &str = "int, \"erv\"\nal\t<&>'";
const LUENBERGER: &str = "lu,en\r\nberger";
const FAULT: &str = "K,\"e\"\n<f>\t&";

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn dyndiag(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dyndiag"))
        .args(args)
        .current_dir(repo_root())
        .output()
        .expect("run dyndiag")
}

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

/// The gravimeter example, its plant, interval bank, Luenberger bank and fault renamed, and its
/// runs shortened to 4 s.
fn hostile_plant(dir: &Path) -> PathBuf {
    let mut text = std::fs::read_to_string(repo_root().join("examples/auv/gravimeter.toml")).unwrap();
    for (from, to) in [
        ("gravimeter platform tracking system", PLANT),
        ("interval", INTERVAL),
        ("luenberger", LUENBERGER),
        ("Ke", FAULT),
    ] {
        let from = format!("name = \"{from}\"");
        assert_eq!(text.matches(&from).count(), 1, "{from}");
        text = text.replace(&from, &format!("name = {}", toml_string(to)));
    }
    let from = "duration = 60.0";
    assert!(text.contains(from));
    text = text.replace(from, "duration = 4.0");
    let path = dir.join("hostile.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// The rows of a CSV file read with the csv crate, each checked to be as wide as the header.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let (header, rows) = columns(path);
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), header.len(), "{}: row {k}: {row:?}", path.display());
    }
    (header, rows)
}

/// An XML attribute value or text as a reader sees it when the writer folded line breaks and tabs
/// into spaces.
fn one_line(s: &str) -> String {
    s.replace(['\n', '\r', '\t'], " ")
}

fn svg_values<'a>(doc: &'a roxmltree::Document<'a>, attribute: &str) -> BTreeSet<&'a str> {
    doc.descendants().filter_map(|n| n.attribute(attribute)).collect()
}

#[test]
fn hostile_names_round_trip_through_every_csv_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    let plant = hostile_plant(dir.path());
    let plant = plant.to_str().unwrap();
    let sim = dir.path().join("run.csv");
    let svg = dir.path().join("run.svg");
    ok(&dyndiag(&[
        "simulate",
        plant,
        "--csv",
        sim.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
        "--fault",
        FAULT,
    ]));

    // simulate's CSV: the names in the header, the fault's in the truth column.
    let (header, rows) = read_csv(&sim);
    assert_eq!(rows.len(), 401);
    for c in [
        format!("{INTERVAL}.nominal.lo0"),
        format!("{INTERVAL}.{FAULT}.consistent"),
        format!("{INTERVAL}.decision"),
        format!("{LUENBERGER}.{FAULT}.residual"),
        format!("{LUENBERGER}.decision"),
    ] {
        assert!(header.contains(&c), "{c:?} in {header:?}");
    }
    let truth = header.iter().position(|h| h == "truth").unwrap();
    let truths: BTreeSet<&str> = rows.iter().map(|r| r[truth].as_str()).collect();
    assert!(truths.contains(FAULT), "{truths:?}");
    assert!(
        truths.is_subset(&BTreeSet::from(["nominal", FAULT])),
        "{truths:?}"
    );
    let decided: BTreeSet<&str> = rows
        .iter()
        .map(|r| {
            r[header
                .iter()
                .position(|h| *h == format!("{LUENBERGER}.decision"))
                .unwrap()]
            .as_str()
        })
        .collect();
    assert!(
        decided.is_subset(&BTreeSet::from(["", "nominal", FAULT])),
        "{decided:?}"
    );

    // The plot: well-formed, a lane per bank under its name.
    let text = std::fs::read_to_string(&svg).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let lanes = svg_values(&doc, "data-lane");
    for bank in [INTERVAL, LUENBERGER] {
        assert!(lanes.contains(one_line(bank).as_str()), "{bank:?} in {lanes:?}");
    }
    assert!(svg_values(&doc, "data-hypothesis").contains(one_line(FAULT).as_str()));

    // replay reads simulate's CSV back, the names and all, and decides as the run did.
    let rep = dir.path().join("replay.csv");
    let out = ok(&dyndiag(&[
        "replay",
        plant,
        sim.to_str().unwrap(),
        "--csv",
        rep.to_str().unwrap(),
    ]));
    assert!(out.contains("true hypotheses from the log"), "{out}");
    read_csv(&rep);
    same_decisions(&sim, &rep, "hostile names");

    // evaluate: results.csv has every bank under its own name, every row as wide as the header.
    let eval = dir.path().join("eval");
    ok(&dyndiag(&[
        "evaluate",
        plant,
        "--runs",
        "1",
        "--fault-free-runs",
        "1",
        "--tuning-runs",
        "0",
        "--faults",
        "0.5,1.0",
        "--disturbances",
        "0.1",
        "--threads",
        "2",
        "--out",
        eval.to_str().unwrap(),
    ]));
    let (header, rows) = read_csv(&eval.join("results.csv"));
    assert_eq!(header.len(), 25, "{header:?}");
    assert_eq!(&header[..4], ["bank", "kind", "fault", "disturbance"]);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(eval.join("results.json")).unwrap()).unwrap();
    let cells = json["cells"].as_array().unwrap();
    assert_eq!(rows.len(), cells.len());
    for (row, cell) in rows.iter().zip(cells) {
        assert_eq!(row[0], cell["bank"].as_str().unwrap());
        assert_eq!(row[1], cell["kind"].as_str().unwrap());
        for (i, name) in header.iter().enumerate().skip(2) {
            let field = &row[i];
            let optional =
                name.starts_with("latency_") || name.starts_with("false_alarm_") || name == "tuned";
            assert!(
                field.parse::<f64>().is_ok() || (optional && field.is_empty()),
                "{name} = {field:?}"
            );
        }
    }
    let banks: BTreeSet<&str> = rows.iter().map(|r| r[0].as_str()).collect();
    assert!(
        banks.contains(INTERVAL) && banks.contains(LUENBERGER),
        "{banks:?}"
    );
    assert_eq!(rows.iter().filter(|r| r[0] == INTERVAL).count(), 2);

    // The figures: well-formed, naming the banks.
    for (file, attribute) in [("figure3.svg", "data-bank"), ("banks.svg", "data-bank")] {
        let text = std::fs::read_to_string(eval.join(file)).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{file}: {e}"));
        let named = svg_values(&doc, attribute);
        for bank in [INTERVAL, LUENBERGER] {
            assert!(
                named.contains(one_line(bank).as_str()),
                "{file}: {bank:?} in {named:?}"
            );
        }
    }
}
