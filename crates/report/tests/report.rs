//! The whole-system run and its report, on the built-in AUV system (shortened).

use dyndiag_system::run_system;

fn resolve(name: &str) -> Result<(String, String), String> {
    dyndiag_examples::builtin(name)
        .map(|f| (f.path.to_string(), f.text.to_string()))
        .ok_or_else(|| format!("no {name}"))
}

fn short_system() -> String {
    dyndiag_examples::AUV_SYSTEM
        .text
        .replace("runs = 100", "runs = 4")
        .replace("runs = 200", "runs = 4")
        .replace("periods = 60", "periods = 40")
}

#[test]
fn the_report_has_every_section_and_valid_inline_svg() {
    // (most runs done, total) of each campaign in turn.
    let seen = std::sync::Mutex::new(Vec::<(usize, usize)>::new());
    let runs = |done: usize, total: usize| {
        let mut s = seen.lock().unwrap();
        match s.last_mut() {
            Some(last) if last.1 == total && !(last.0 == last.1 && done < last.0) => {
                last.0 = last.0.max(done)
            }
            _ => s.push((done, total)),
        }
    };
    let o = run_system("system.toml", &short_system(), &resolve, None, &|_| {}, &runs).unwrap();
    // Both campaigns reported their runs to the end; the gravimeter's: 4 evaluated, 50 fault-free
    // and 20 tuning runs per cell of the 3 × 3 grid.
    let seen = seen.lock().unwrap().clone();
    assert_eq!(seen.len(), 2, "{seen:?}");
    assert_eq!(seen[0], (9 * (4 + 50 + 20), 9 * (4 + 50 + 20)));
    assert!(seen[1].0 == seen[1].1 && seen[1].1 >= 9 * 4, "{seen:?}");
    assert_eq!(o.doc.summary.missed, 0);
    let live = o.live.as_ref().unwrap();
    assert!(live.detected && live.false_alarms == 0);
    let report = dyndiag_report::build(&o, &|_| None);
    let html = dyndiag_report::html::render(&report);
    for part in [
        "<!DOCTYPE html>",
        "Paper versus dyndiag",
        "the paper's Figure 2",
        "Fault simulation of the parallel model",
        "Localisation resolution",
        "Live run",
        "the paper's Figure 3",
        "Every bank side by side",
        "Notes and assumptions of this reproduction",
        "docs/auv-example.md",
        "gravimeter platform (equations (4)–(5))",
    ] {
        assert!(html.contains(part), "{part}");
    }
    // Text is written as the page's escaping writes it: an apostrophe needs none (every attribute
    // is double-quoted).
    assert!(html.contains("the paper's gravimeter platform"));
    // The AUV software is the paper's example: the comparison with the paper's figures is shown,
    // and beside the gravimeter the paper's Figure 3 remark with the numbers computed here.
    let rows = dyndiag_report::build::paper_comparison(&o).expect("the AUV example");
    assert!(
        rows.iter()
            .any(|(w, p, _)| w == "state dimension of the parallel model" && p == "192")
    );
    assert!(
        rows.iter()
            .any(|(w, p, _)| w == "test and reference sequences" && p == "684")
    );
    let remark = dyndiag_report::build::figure3_remark(&o.units[0]).expect("the gravimeter");
    assert!(
        remark.contains("interval bank ≈ 25 %, Luenberger bank ≈ 50 %"),
        "{remark}"
    );
    let corner = |bank: &str| o.units[0].results.cell(bank, 0.1, 1.0).unwrap().p_error;
    let (i, l) = (corner("interval"), corner("luenberger"));
    let computed = format!(
        "Computed here: interval “interval” {} %; Luenberger “luenberger” {} %.",
        dyndiag_report::tables::pct(i),
        dyndiag_report::tables::pct(l)
    );
    assert!(remark.contains(&computed), "{remark}");
    let holds = if i < l { "holds" } else { "does not hold" };
    assert!(
        remark.contains(&format!("Luenberger bank) {holds} here")),
        "{remark}"
    );
    let escaped = dyndiag_report::html::escape(&remark);
    assert!(html.contains(&escaped));
    // Every file the report cites exists.
    for p in [
        "docs/auv-example.md",
        "docs/parallel-model.md",
        "docs/plant-format.md",
        "docs/evaluation.md",
        "examples/auv/gravimeter.toml",
    ] {
        assert!(html.contains(p), "{p}");
        assert!(
            std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../..")
                .join(p)
                .exists(),
            "{p}"
        );
    }
    assert!(!html.contains("test-based-diagnosis.md"));
    // Self-contained: no scripts, no external resources.
    assert!(!html.contains("<script") && !html.contains("src=\"http") && !html.contains("href=\"http"));
    // Every inline SVG is well-formed XML.
    let mut n = 0;
    let mut rest = html.as_str();
    while let Some(i) = rest.find("<svg") {
        let j = rest[i..].find("</svg>").unwrap() + i + 6;
        roxmltree::Document::parse(&rest[i..j]).unwrap_or_else(|e| panic!("svg {n}: {e}"));
        n += 1;
        rest = &rest[j..];
    }
    assert_eq!(o.units.len(), 2, "the gravimeter and the paper's regime");
    assert_eq!(
        n,
        2 + 2 * o.units.len(),
        "figure 2, the live timeline, per unit figure 3 and every bank"
    );
    // The paper-regime unit is the paper's gravimeter too: its remark is there, computed.
    let remark2 = dyndiag_report::build::figure3_remark(&o.units[1]).expect("the paper's regime");
    assert!(html.contains(&dyndiag_report::html::escape(&remark2)));
    let md = dyndiag_report::markdown::render(&report);
    assert!(
        md.contains("| computational paths (chains) | 36 | 15 (proved minimum) |"),
        "{md}"
    );
    assert!(md.contains(&remark), "{md}");
    assert!(!md.contains("Some(") && !md.contains("None"), "{md}");
    // Figure 2 of the AUV software is too wide for the page left to right: it is drawn top to
    // bottom, unscaled.
    let fig = &html[html.find("<div class=\"fig graph\">").unwrap()..];
    let width: f64 = fig[fig.find(" width=\"").unwrap() + 8..]
        .split('"')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(width <= dyndiag_report::build::FIGURE_WIDTH, "{width}");
    assert!(html.contains(".fig svg{max-width:none"));
    for part in [
        "Wrong decisions, %",
        "Decision latency after a fault switch (mean), s",
        "False alarms in fault-free runs, %",
        "At the hardest cell (10 % fault, 100 % disturbance)",
    ] {
        assert!(html.contains(part) && md.contains(part), "{part}");
    }
    check_pivots(&o.units[0].results);
}

/// The pivot tables hold every bank and cell, show the cell's own numbers, and mark as best exactly
/// the lowest entries of a column.
fn check_pivots(r: &dyndiag_campaign::Results) {
    use dyndiag_report::tables::{false_alarms, fault_free_undetermined, latency, pct, wrong_decisions};
    let banks = r.banks();
    let grid = r.grid();
    assert_eq!(banks.len(), 7);
    assert_eq!(grid.len(), 9);
    let wrong = wrong_decisions(r);
    let lat = latency(r);
    let fa = false_alarms(r);
    // The guaranteed banks hesitate without a fault too: the table of undetermined decisions is shown.
    let und = fault_free_undetermined(r).expect("interval banks have undetermined decisions");
    for t in [&wrong, &lat, &fa, &und] {
        assert_eq!(t.columns, grid);
        assert_eq!(t.rows.len(), banks.len());
        assert_eq!(t.fault_groups(), vec![(0.1, 3), (0.5, 3), (1.0, 3)]);
    }
    for (i, (bank, entries)) in wrong.rows.iter().enumerate() {
        assert_eq!(bank, banks[i]);
        for (j, e) in entries.iter().enumerate() {
            let c = r.cell(bank, grid[j].0, grid[j].1).unwrap();
            let e = e.as_ref().unwrap();
            assert_eq!(e.text, pct(c.p_error));
            let lowest = banks
                .iter()
                .map(|b| (r.cell(b, grid[j].0, grid[j].1).unwrap().p_error * 1000.0).round())
                .fold(f64::INFINITY, f64::min);
            assert_eq!(e.best, (c.p_error * 1000.0).round() == lowest, "{bank} {j}");
            let l = lat.rows[i].1[j].as_ref().unwrap();
            assert_eq!(l.text == "—", c.latency.detected == 0, "{bank} {j} {l:?}");
            let f = fa.rows[i].1[j].as_ref().unwrap();
            assert_eq!(f.text, pct(c.fault_free.rate), "{f:?}");
            // Best false-alarm entry: the fewest fault-free decisions other than "no fault".
            let not_quiet = |c: &dyndiag_campaign::Cell| {
                let ff = &c.fault_free;
                ((ff.false_alarms + ff.undetermined) as f64 / ff.decisions as f64 * 1000.0).round()
            };
            let quietest = banks
                .iter()
                .map(|b| not_quiet(r.cell(b, grid[j].0, grid[j].1).unwrap()))
                .fold(f64::INFINITY, f64::min);
            assert_eq!(f.best, not_quiet(c) == quietest, "{bank} {j} {f:?}");
            assert!(!l.best, "latency has no best");
            let u = und.rows[i].1[j].as_ref().unwrap();
            let share = c.fault_free.undetermined as f64 / c.fault_free.decisions as f64;
            assert_eq!(u.text, pct(share), "{u:?}");
        }
    }
}
