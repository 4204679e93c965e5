//! `dyndiag simulate`: what its CSV's rows mean, its column names, quoting, and its SVG plot; and the
//! quoting of `evaluate`'s results.csv.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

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

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", stderr(o));
}

/// The example plant's text with `edit` applied to it, written to `dir/name`.
fn plant_copy(dir: &Path, name: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let text = std::fs::read_to_string(repo_root().join("examples/auv/gravimeter.toml")).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, edit(text)).unwrap();
    path
}

/// Replace `from` (which must occur) by `to`.
fn replace(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from:?} not in the plant");
    text.replace(from, to)
}

/// The header and rows of a CSV file, every row checked to have the header's column count.
fn read_csv(path: &Path) -> (Vec<String>, Vec<csv::StringRecord>) {
    let mut rd = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = rd.headers().unwrap().iter().map(str::to_string).collect();
    let rows: Vec<csv::StringRecord> = rd.records().map(Result::unwrap).collect();
    for (k, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), header.len(), "{}: row {k}", path.display());
    }
    (header, rows)
}

/// With bounded noise and no fault, every interval-kind bank's nominal bounds in row k contain the
/// true state x_k of the same row, for every sample and state, at disturbance scales 0, 0.1 and 1.
/// (Before the trace was recorded ahead of each step, row k held the bounds of x_{k+1}: the tang
/// bank's missed x_k at every scale.)
#[test]
fn every_interval_bank_bounds_the_true_state_of_its_own_row() {
    let dir = tempfile::tempdir().unwrap();
    let plant = plant_copy(dir.path(), "bounded.toml", |t| {
        replace(&t, "clip = false", "clip = true")
    });
    let csv = dir.path().join("run.csv");
    for scale in ["0", "0.1", "1"] {
        ok(&dyndiag(&[
            "simulate",
            plant.to_str().unwrap(),
            "--fault",
            "none",
            "--disturbance-scale",
            scale,
            "--seed",
            "1",
            "--csv",
            csv.to_str().unwrap(),
        ]));
        let (header, rows) = read_csv(&csv);
        assert_eq!(
            header.iter().collect::<BTreeSet<_>>().len(),
            header.len(),
            "column names are unique"
        );
        let col = |name: &str| header.iter().position(|h| h == name);
        let n = (0..).take_while(|i| col(&format!("x{i}")).is_some()).count();
        assert_eq!(n, 4);
        // The interval-kind banks: those with bounds columns.
        let banks: Vec<&str> = header
            .iter()
            .filter_map(|h| h.strip_suffix(".nominal.lo0"))
            .collect();
        assert_eq!(banks, ["interval", "tang", "tang-separating"]);
        let truth = col("truth").unwrap();
        let mut worst = Vec::new();
        for bank in &banks {
            let mut misses = 0;
            let mut first = None;
            for (k, row) in rows.iter().enumerate() {
                assert_eq!(&row[truth], "nominal", "fault-free");
                for r in 0..n {
                    let get = |name: String| -> f64 { row[col(&name).unwrap()].parse().unwrap() };
                    let x = get(format!("x{r}"));
                    let lo = get(format!("{bank}.nominal.lo{r}"));
                    let hi = get(format!("{bank}.nominal.hi{r}"));
                    if !(lo <= x && x <= hi) {
                        misses += 1;
                        first.get_or_insert(format!("row {k}, state {r}: {lo} <= {x} <= {hi}"));
                    }
                }
            }
            if misses > 0 {
                worst.push(format!("{bank}: {misses} misses, first {}", first.unwrap()));
            }
        }
        assert!(worst.is_empty(), "disturbance scale {scale}: {worst:#?}");
    }
}

#[test]
fn columns_are_namespaced_by_bank_and_rows_keep_their_column_count() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("run.csv");
    ok(&dyndiag(&[
        "simulate",
        "examples/auv/gravimeter.toml",
        "--duration",
        "3",
        "--csv",
        csv.to_str().unwrap(),
    ]));
    let (header, rows) = read_csv(&csv);
    assert_eq!(rows.len(), 301);
    assert_eq!(header.iter().collect::<BTreeSet<_>>().len(), header.len());
    for c in [
        "t",
        "y",
        "x3",
        "truth",
        "luenberger.nominal.xhat0",
        "luenberger.Ke.residual",
        "luenberger.decision",
        "interval.nominal.lo0",
        "interval.Ke.hi3",
        "interval.Ke.ylo",
        "interval.Ke.yhi",
        "interval.nominal.consistent",
        "tang.nominal.lo0",
        "tang-separating.nominal.lo0",
        "kalman-tracks.decision",
        "tang.decision",
    ] {
        assert!(header.iter().any(|h| h == c), "{c} in {header:?}");
    }
    // The envelope of row k holds y_k exactly when that row says it is consistent.
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for row in &rows {
        let f = |name: &str| row[col(name)].parse::<f64>().unwrap();
        let y = f("y");
        for b in ["interval", "tang", "tang-separating"] {
            for h in ["nominal", "Ke"] {
                let inside = f(&format!("{b}.{h}.ylo")) <= y && y <= f(&format!("{b}.{h}.yhi"));
                assert_eq!(&row[col(&format!("{b}.{h}.consistent"))] == "1", inside);
            }
        }
    }
}

#[test]
fn odd_bank_and_hypothesis_names_round_trip_through_both_csvs() {
    let dir = tempfile::tempdir().unwrap();
    let bank = "odd, \"bank\"";
    let fault = "K,\"e\"";
    let plant = plant_copy(dir.path(), "odd.toml", |t| {
        let t = replace(&t, "name = \"interval\"", "name = \"odd, \\\"bank\\\"\"");
        let t = replace(&t, "name = \"Ke\"", "name = \"K,\\\"e\\\"\"");
        replace(&t, "duration = 60.0", "duration = 3.0")
    });
    let csv = dir.path().join("run.csv");
    ok(&dyndiag(&[
        "simulate",
        plant.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]));
    let (header, rows) = read_csv(&csv);
    assert_eq!(rows.len(), 301);
    for c in [
        format!("{bank}.nominal.lo0"),
        format!("{bank}.{fault}.consistent"),
        format!("{bank}.decision"),
        format!("luenberger.{fault}.residual"),
    ] {
        assert!(header.contains(&c), "{c} in {header:?}");
    }
    let truth = header.iter().position(|h| h == "truth").unwrap();
    assert!(
        rows.iter().any(|r| &r[truth] == fault),
        "the fault switches on within 3 s"
    );

    let out = dir.path().join("out");
    ok(&dyndiag(&[
        "evaluate",
        plant.to_str().unwrap(),
        "--runs",
        "1",
        "--fault-free-runs",
        "1",
        "--tuning-runs",
        "0",
        "--fault-sizes",
        "1.0",
        "--disturbance-scales",
        "0.1",
        "--threads",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]));
    let (header, rows) = read_csv(&out.join("results.csv"));
    assert_eq!(header[0], "bank");
    assert!(rows.iter().any(|r| &r[0] == bank), "{rows:?}");
}

#[test]
fn svg_plots_the_run_with_or_without_the_csv() {
    let dir = tempfile::tempdir().unwrap();
    let svg = dir.path().join("run.svg");
    let csv = dir.path().join("run.csv");
    let o = dyndiag(&[
        "simulate",
        "examples/auv/gravimeter.toml",
        "--duration",
        "5",
        "--svg",
        svg.to_str().unwrap(),
    ]);
    ok(&o);
    assert!(!csv.exists());
    let text = std::fs::read_to_string(&svg).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let title = doc
        .root_element()
        .children()
        .find(|n| n.has_tag_name("title"))
        .and_then(|n| n.text())
        .unwrap();
    assert!(
        title.starts_with("gravimeter platform tracking system"),
        "{title}"
    );
    let lanes: Vec<&str> = doc
        .descendants()
        .filter_map(|n| n.attribute("data-lane"))
        .collect();
    assert_eq!(
        lanes,
        [
            "true hypothesis",
            "luenberger",
            "interval",
            "kalman-tracks",
            "kalman-band",
            "mmae",
            "tang",
            "tang-separating"
        ]
    );
    let envelopes = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("envelope"))
        .count();
    assert_eq!(envelopes, 3 * 2, "three interval banks, two hypotheses");
    assert!(
        doc.descendants()
            .any(|n| n.attribute("class") == Some("residual"))
    );
    assert!(String::from_utf8_lossy(&o.stdout).contains(&format!("wrote {}", svg.display())));

    // Both at once: the same plot, and the CSV.
    let svg2 = dir.path().join("run2.svg");
    ok(&dyndiag(&[
        "simulate",
        "examples/auv/gravimeter.toml",
        "--duration",
        "5",
        "--svg",
        svg2.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]));
    assert_eq!(std::fs::read_to_string(&svg2).unwrap(), text);
    assert!(csv.exists());

    // Neither: a usage error, nothing simulated.
    let o = dyndiag(&["simulate", "examples/auv/gravimeter.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--csv"), "{}", stderr(&o));
    // The SVG may not be the plant, nor the CSV.
    let o = dyndiag(&[
        "simulate",
        "examples/auv/gravimeter.toml",
        "--svg",
        csv.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("same file"), "{}", stderr(&o));
}
