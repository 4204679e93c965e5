//! Tests of the small-multiples comparison of every bank.

use dyndiag_draw::compare::{CompareOptions, banks_svg};
use dyndiag_draw::figure::Point;

/// The kind of the example's banks (a bank of another name is of a kind of its own name).
fn kind_of(bank: &str) -> &str {
    match bank {
        "tang" => "tang-interval",
        "kalman-tracks" | "kalman-band" | "mmae" => "kalman",
        b => b,
    }
}

fn point(bank: &str, fault: f64, disturbance: f64, p: f64, half: f64) -> Point {
    Point {
        bank: bank.to_string(),
        kind: kind_of(bank).to_string(),
        fault,
        disturbance,
        p_error: p,
        ci95: ((p - half).max(0.0), (p + half).min(1.0)),
    }
}

const FAULTS: [f64; 3] = [0.1, 0.5, 1.0];
const LEVELS: [f64; 3] = [0.1, 0.5, 1.0];

/// The example's six banks: error probabilities in percent, by fault (outer) and disturbance
/// (inner), with confidence half-widths of 0.3 percentage points.
fn six_banks() -> Vec<Point> {
    let table: [(&str, [[f64; 3]; 3]); 6] = [
        (
            "luenberger",
            [[7.7, 29.6, 39.1], [7.2, 7.7, 13.7], [7.0, 7.1, 8.0]],
        ),
        (
            "interval",
            [[100.0, 100.0, 100.0], [22.5, 59.5, 97.1], [15.5, 21.0, 44.5]],
        ),
        (
            "kalman-tracks",
            [[2.2, 2.7, 3.0], [2.4, 2.3, 1.6], [3.9, 3.6, 3.3]],
        ),
        (
            "kalman-band",
            [[2.5, 13.7, 18.5], [1.4, 1.3, 1.9], [1.7, 1.3, 1.2]],
        ),
        (
            "mmae",
            [[42.1, 46.2, 47.0], [41.7, 49.0, 49.4], [42.7, 49.4, 49.8]],
        ),
        (
            "tang",
            [[100.0, 100.0, 100.0], [19.3, 36.3, 74.0], [15.7, 16.3, 25.5]],
        ),
    ];
    let mut v = Vec::new();
    for (bank, rows) in table {
        for (fi, row) in rows.iter().enumerate() {
            for (di, p) in row.iter().enumerate() {
                v.push(point(bank, FAULTS[fi], LEVELS[di], p / 100.0, 0.003));
            }
        }
    }
    v
}

fn parse(svg: &str) -> roxmltree::Document<'_> {
    roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("invalid XML: {e}\n{svg}"))
}

fn has_class(n: &roxmltree::Node<'_, '_>, class: &str) -> bool {
    n.attribute("class")
        .is_some_and(|c| c.split_whitespace().any(|t| t == class))
}

fn with_class<'a, 'i>(
    doc: &'a roxmltree::Document<'i>,
    class: &'a str,
) -> impl Iterator<Item = roxmltree::Node<'a, 'i>> + 'a {
    doc.descendants()
        .filter(move |n| n.is_element() && has_class(n, class))
}

fn text_of(n: &roxmltree::Node<'_, '_>) -> String {
    n.descendants()
        .filter(|t| t.is_text())
        .filter_map(|t| t.text())
        .collect()
}

fn texts(doc: &roxmltree::Document<'_>) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| text_of(&n))
        .collect()
}

/// The tooltip of an element.
fn tip(n: &roxmltree::Node<'_, '_>) -> String {
    n.children()
        .find(|c| c.has_tag_name("title"))
        .map(|t| text_of(&t))
        .unwrap_or_default()
}

fn coords(polyline: &roxmltree::Node<'_, '_>) -> Vec<(f64, f64)> {
    polyline
        .attribute("points")
        .unwrap()
        .split(' ')
        .map(|xy| {
            let (x, y) = xy.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect()
}

/// The polylines of one bank, in panel order.
fn lines_of<'a, 'i>(doc: &'a roxmltree::Document<'i>, bank: &str) -> Vec<roxmltree::Node<'a, 'i>> {
    with_class(doc, "series")
        .filter(|g| g.attribute("data-bank") == Some(bank))
        .map(|g| g.children().find(|c| c.has_tag_name("polyline")).unwrap())
        .collect()
}

/// The plot area of the first panel: (left, top, right, bottom) of its frame.
fn frame(doc: &roxmltree::Document<'_>) -> (f64, f64, f64, f64) {
    let r = with_class(doc, "frame").next().unwrap();
    let f = |a: &str| -> f64 { r.attribute(a).unwrap().parse().unwrap() };
    (f("x"), f("y"), f("x") + f("width"), f("y") + f("height"))
}

/// The bar of a confidence interval path: (x, top, bottom) of "M x top V bottom …".
fn bar(ci: &roxmltree::Node<'_, '_>) -> (f64, f64, f64) {
    let d = ci.attribute("d").unwrap();
    let first = d[1..].split('M').next().unwrap();
    let (xy, bottom) = first.split_once('V').unwrap();
    let (x, top) = xy.split_once(' ').unwrap();
    (x.parse().unwrap(), top.parse().unwrap(), bottom.parse().unwrap())
}

#[test]
fn valid_svg_with_one_panel_per_level() {
    let svg = banks_svg(&six_banks(), &CompareOptions::default());
    let doc = parse(&svg);
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(root.tag_name().namespace(), Some("http://www.w3.org/2000/svg"));
    assert!(root.attribute("viewBox").is_some());
    assert!(!svg.contains("<style") && !svg.contains("href") && !svg.contains(" id="));

    let panels: Vec<_> = with_class(&doc, "panel").collect();
    assert_eq!(panels.len(), 3);
    let titles: Vec<String> = with_class(&doc, "panel-title").map(|n| text_of(&n)).collect();
    assert_eq!(
        titles,
        ["disturbance 10 %", "disturbance 50 %", "disturbance 100 %"]
    );
    // Panels side by side, left to right in increasing order of the level.
    let xs: Vec<f64> = with_class(&doc, "frame")
        .map(|r| r.attribute("x").unwrap().parse().unwrap())
        .collect();
    assert_eq!(xs.len(), 3);
    assert!(xs.windows(2).all(|w| w[0] < w[1]), "{xs:?}");
    let ys: Vec<&str> = with_class(&doc, "frame")
        .map(|r| r.attribute("y").unwrap())
        .collect();
    assert!(ys.iter().all(|y| *y == ys[0]));

    let t = texts(&doc);
    assert!(t.iter().any(|s| s == "Wrong decisions of every bank"));
    assert!(
        t.iter()
            .any(|s| s == "probability of a wrong decision (log scale)")
    );
    assert!(
        t.iter()
            .any(|s| s == "fault size (change of the diagnosed parameter)")
    );
    // Shared y axis: one set of tick labels.
    assert_eq!(with_class(&doc, "y").count(), 1);
    for l in ["0.5 %", "1 %", "2 %", "5 %", "20 %"] {
        assert_eq!(t.iter().filter(|s| *s == l).count(), 1, "{l}");
    }
    // Fault ticks of the three panels, and the y axis.
    for l in ["10 %", "50 %", "100 %"] {
        assert_eq!(t.iter().filter(|s| *s == l).count(), 3 + 1, "{l}");
    }
    assert!(!svg.contains("no data"));
}

#[test]
fn one_line_per_bank_and_level() {
    let pts = six_banks();
    let svg = banks_svg(&pts, &CompareOptions::default());
    let doc = parse(&svg);
    let lines: Vec<_> = doc.descendants().filter(|n| n.has_tag_name("polyline")).collect();
    assert_eq!(lines.len(), 6 * 3);
    for l in &lines {
        assert_eq!(coords(l).len(), 3);
        let xs: Vec<f64> = coords(l).iter().map(|c| c.0).collect();
        assert!(xs.windows(2).all(|w| w[0] < w[1]), "sorted by fault: {xs:?}");
    }
    for panel in with_class(&doc, "panel") {
        let banks: Vec<&str> = panel
            .children()
            .filter(|c| has_class(c, "series"))
            .map(|c| c.attribute("data-bank").unwrap())
            .collect();
        assert_eq!(
            banks,
            [
                "luenberger",
                "interval",
                "kalman-tracks",
                "kalman-band",
                "mmae",
                "tang"
            ]
        );
    }
    assert_eq!(with_class(&doc, "marker").count(), pts.len());
    assert_eq!(with_class(&doc, "ci").count(), pts.len());

    // A bank missing at one level has no line there.
    let partial: Vec<Point> = pts
        .into_iter()
        .filter(|p| {
            let mmae_mid = p.bank == "mmae" && p.disturbance == 0.5;
            let tang_mid = p.bank == "tang" && p.fault == 0.5;
            !mmae_mid && !tang_mid
        })
        .collect();
    let doc_svg = banks_svg(&partial, &CompareOptions::default());
    let doc = parse(&doc_svg);
    assert_eq!(lines_of(&doc, "mmae").len(), 2);
    for l in lines_of(&doc, "tang") {
        assert_eq!(coords(&l).len(), 2);
    }
}

#[test]
fn every_bank_has_its_own_style() {
    let svg = banks_svg(&six_banks(), &CompareOptions::default());
    let doc = parse(&svg);
    let mut styles = Vec::new();
    for g in with_class(&doc, "series-markers") {
        let bank = g.attribute("data-bank").unwrap();
        let line = lines_of(&doc, bank)[0];
        let m = g.first_element_child().unwrap();
        let shape = m
            .attribute("class")
            .unwrap()
            .split_whitespace()
            .find(|c| *c != "marker" && *c != "zero")
            .unwrap()
            .to_string();
        let style = (
            bank.to_string(),
            line.attribute("stroke").unwrap().to_string(),
            shape,
            line.attribute("stroke-dasharray").unwrap_or("").to_string(),
        );
        // The same bank looks the same in every panel.
        for l in lines_of(&doc, bank) {
            assert_eq!(l.attribute("stroke"), Some(style.1.as_str()));
            assert_eq!(l.attribute("stroke-dasharray").unwrap_or(""), style.3);
        }
        assert_eq!(m.attribute("fill"), Some(style.1.as_str()));
        if !styles.contains(&style) {
            styles.push(style);
        }
    }
    assert_eq!(styles.len(), 6);
    for (i, a) in styles.iter().enumerate() {
        for b in &styles[i + 1..] {
            assert_ne!(a.1, b.1, "colours of {} and {}", a.0, b.0);
            assert_ne!(a.2, b.2, "markers of {} and {}", a.0, b.0);
        }
        // Figure 3's convention: interval kinds solid, Luenberger dashed, other kinds dotted.
        let dash = match kind_of(&a.0) {
            "interval" | "tang-interval" => "",
            "luenberger" => "7 4",
            _ => "0.5 4",
        };
        assert_eq!(a.3, dash, "line of {}", a.0);
    }
    // The legend says which line style is which kind.
    let notes: Vec<String> = with_class(&doc, "legend-note").map(|n| text_of(&n)).collect();
    for (note, dash) in [
        ("solid: interval observers", None),
        ("dashed: Luenberger observers", Some("7 4")),
        ("dotted: other kinds (Kalman)", Some("0.5 4")),
    ] {
        let n = with_class(&doc, "legend-note")
            .find(|n| text_of(n) == note)
            .unwrap_or_else(|| panic!("{note} in {notes:?}"));
        let sample = n.children().find(|c| c.has_tag_name("line")).unwrap();
        assert_eq!(sample.attribute("stroke-dasharray"), dash, "{note}");
    }
    // Legend: one entry per bank, in input order, with the bank's line style.
    let entries: Vec<_> = with_class(&doc, "legend-entry").collect();
    let names: Vec<String> = entries.iter().map(text_of_entry).collect();
    let order: Vec<String> = styles.iter().map(|s| s.0.clone()).collect();
    assert_eq!(names, order);
    for (e, s) in entries.iter().zip(&styles) {
        let line = e.children().find(|c| c.has_tag_name("line")).unwrap();
        assert_eq!(line.attribute("stroke"), Some(s.1.as_str()));
        assert_eq!(line.attribute("stroke-dasharray").unwrap_or(""), s.3);
        let m = e.descendants().find(|c| has_class(c, "legend-marker")).unwrap();
        assert!(has_class(&m, &s.2));
    }
}

fn text_of_entry(n: &roxmltree::Node<'_, '_>) -> String {
    n.children()
        .filter(|c| c.has_tag_name("text"))
        .map(|c| text_of(&c))
        .collect()
}

#[test]
fn many_banks_stay_distinct() {
    let pts: Vec<Point> = (0..30)
        .map(|i| point(&format!("bank {i}"), 0.5, 0.5, 0.01 + 0.02 * i as f64, 0.003))
        .collect();
    let svg = banks_svg(&pts, &CompareOptions::default());
    let doc = parse(&svg);
    let mut seen = Vec::new();
    for g in with_class(&doc, "series-markers") {
        let bank = g.attribute("data-bank").unwrap();
        let line = lines_of(&doc, bank)[0];
        let m = g.first_element_child().unwrap();
        let style = (
            line.attribute("stroke").unwrap().to_string(),
            m.attribute("class").unwrap().to_string(),
        );
        // One kind: one line style for all, told apart by colour and marker.
        assert_eq!(line.attribute("stroke-dasharray"), Some("0.5 4"));
        assert!(!seen.contains(&style), "{bank} repeats {style:?}");
        seen.push(style);
    }
    assert_eq!(seen.len(), 30);
    // The legend fits in the canvas.
    let root = doc.root_element();
    let w: f64 = root.attribute("width").unwrap().parse().unwrap();
    let h: f64 = root.attribute("height").unwrap().parse().unwrap();
    let rect = with_class(&doc, "legend")
        .next()
        .unwrap()
        .first_element_child()
        .unwrap();
    let f = |a: &str| -> f64 { rect.attribute(a).unwrap().parse().unwrap() };
    assert!(f("x") >= 0.0 && f("x") + f("width") <= w);
    assert!(f("y") + f("height") <= h);
}

#[test]
fn log_scale_has_equal_decades() {
    let pts = vec![
        point("a", 0.1, 0.5, 0.01, 0.0),
        point("a", 0.5, 0.5, 0.1, 0.0),
        point("a", 1.0, 0.5, 1.0, 0.0),
        point("b", 0.1, 0.5, 0.002, 0.001),
    ];
    let svg = banks_svg(&pts, &CompareOptions::default());
    let doc = parse(&svg);
    let c = coords(&lines_of(&doc, "a")[0]);
    let (y1, y10, y100) = (c[0].1, c[1].1, c[2].1);
    assert!(((y1 - y10) - (y10 - y100)).abs() <= 0.5, "{y1} {y10} {y100}");
    assert!(y1 - y10 > 20.0);
    // 100 % is the top edge.
    let (_, top, _, bottom) = frame(&doc);
    assert!((y100 - top).abs() < 0.01);
    assert!(y1 < bottom);
}

#[test]
fn higher_probability_is_higher_on_the_canvas() {
    let svg = banks_svg(&six_banks(), &CompareOptions::default());
    let doc = parse(&svg);
    // luenberger at disturbance 10 %: 7.7, 7.2, 7.0 %; interval: 100, 22.5, 15.5 %.
    let lu = coords(&lines_of(&doc, "luenberger")[0]);
    let iv = coords(&lines_of(&doc, "interval")[0]);
    assert!(lu[0].1 < lu[1].1 && lu[1].1 < lu[2].1, "{lu:?}");
    for (a, b) in lu.iter().zip(&iv) {
        assert!(b.1 < a.1, "interval above luenberger: {a:?} {b:?}");
    }
    // kalman-tracks (around 2 %) lies below mmae (around 45 %) in every panel.
    for (k, m) in lines_of(&doc, "kalman-tracks").iter().zip(lines_of(&doc, "mmae")) {
        for (a, b) in coords(k).iter().zip(coords(&m)) {
            assert!(a.1 > b.1);
        }
    }
}

#[test]
fn lower_end_is_chosen_from_the_data() {
    let labels = |pts: &[Point]| texts(&parse(&banks_svg(pts, &CompareOptions::default())));
    // Smallest lower bound 1.2 % - 0.3 % = 0.9 % → the axis starts at 0.5 %.
    let t = labels(&six_banks());
    assert!(t.iter().any(|s| s == "0.5 %"));
    assert!(!t.iter().any(|s| s == "0.2 %"));
    // 1.3 % rounds down to 1 %.
    let t = labels(&[point("a", 0.5, 0.5, 0.013, 0.0), point("a", 1.0, 0.5, 0.3, 0.0)]);
    assert!(t.iter().any(|s| s == "1 %"));
    assert!(!t.iter().any(|s| s == "0.5 %"));
    // 0.7 % rounds down to 0.5 %.
    let t = labels(&[point("a", 0.5, 0.5, 0.007, 0.0), point("a", 1.0, 0.5, 0.3, 0.0)]);
    assert!(t.iter().any(|s| s == "0.5 %"));
    assert!(!t.iter().any(|s| s == "0.2 %"));
    // Never below 0.1 %.
    let t = labels(&[point("a", 0.5, 0.5, 1e-6, 0.0), point("a", 1.0, 0.5, 0.3, 0.0)]);
    assert!(t.iter().any(|s| s == "0.1 %"));
    assert!(!t.iter().any(|s| s.starts_with("0.0")));
    // Only large probabilities: the axis still spans a decade.
    let t = labels(&[point("a", 0.5, 0.5, 0.9, 0.0), point("a", 1.0, 0.5, 1.0, 0.0)]);
    assert!(t.iter().any(|s| s == "10 %"));
}

#[test]
fn zero_probability_at_the_bottom_with_an_open_marker() {
    let pts = vec![
        point("a", 0.1, 0.5, 0.0, 0.0),
        point("a", 0.5, 0.5, 0.05, 0.01),
        point("a", 1.0, 0.5, 0.2, 0.02),
    ];
    let mut pts = pts;
    pts[0].ci95 = (0.0, 0.009);
    let svg = banks_svg(&pts, &CompareOptions::default());
    let doc = parse(&svg);
    let (_, _, _, bottom) = frame(&doc);
    let c = coords(&lines_of(&doc, "a")[0]);
    assert!((c[0].1 - bottom).abs() < 0.01, "{c:?} {bottom}");
    assert!(c[1].1 < bottom);
    let zeros: Vec<_> = with_class(&doc, "zero").collect();
    assert_eq!(zeros.len(), 1);
    let z = zeros[0];
    assert_eq!(z.attribute("fill"), Some("#ffffff"));
    let cy: f64 = z.attribute("cy").unwrap().parse().unwrap();
    assert!((cy - bottom).abs() < 0.01);
    let t = tip(&z);
    assert!(
        t.starts_with("a, fault 10 %, disturbance 50 %: 0.0 % (95 %: 0.0–0.90 %)"),
        "{t}"
    );
    assert!(t.contains("no wrong decision observed"), "{t}");
    // Filled markers elsewhere, and the legend explains the open one.
    assert_eq!(with_class(&doc, "marker").count(), 3);
    assert!(
        texts(&doc)
            .iter()
            .any(|s| s.starts_with("no wrong decision observed"))
    );
    // The CI bar of the zero point runs from the bottom edge up.
    let ci = with_class(&doc, "ci").next().unwrap();
    let (_, top, low) = bar(&ci);
    assert!((low - bottom).abs() < 0.01 && top < bottom);

    // Only zeros: still a drawing.
    let only = [point("a", 0.5, 0.5, 0.0, 0.0)];
    let svg = banks_svg(&only, &CompareOptions::default());
    let doc = parse(&svg);
    assert_eq!(with_class(&doc, "zero").count(), 1);
    assert!(!svg.contains("NaN") && !svg.contains("inf"));
}

#[test]
fn confidence_bars_contain_their_markers() {
    let svg = banks_svg(&six_banks(), &CompareOptions::default());
    let doc = parse(&svg);
    let (_, top, _, bottom) = frame(&doc);
    let mut checked = 0;
    for g in with_class(&doc, "series") {
        let line = g.children().find(|c| c.has_tag_name("polyline")).unwrap();
        let bars: Vec<_> = g.descendants().filter(|c| has_class(c, "ci")).collect();
        let pts = coords(&line);
        assert_eq!(bars.len(), pts.len());
        for (b, (x, y)) in bars.iter().zip(&pts) {
            let (bx, b_top, b_bottom) = bar(b);
            assert!((bx - x).abs() < 0.01, "{bx} {x}");
            assert!(
                b_top <= y + 0.01 && *y <= b_bottom + 0.01,
                "{b_top} {y} {b_bottom}"
            );
            assert!(b_top >= top - 0.01 && b_bottom <= bottom + 0.01);
            checked += 1;
        }
        // The markers sit on the line's vertices.
        let bank = g.attribute("data-bank").unwrap();
        let panel = g.parent_element().unwrap();
        let markers = panel
            .children()
            .find(|c| has_class(c, "series-markers") && c.attribute("data-bank") == Some(bank))
            .unwrap();
        for (m, (x, y)) in markers.children().filter(|c| c.is_element()).zip(&pts) {
            if m.has_tag_name("circle") {
                let cx: f64 = m.attribute("cx").unwrap().parse().unwrap();
                let cy: f64 = m.attribute("cy").unwrap().parse().unwrap();
                assert!((cx - x).abs() < 0.01 && (cy - y).abs() < 0.01);
            }
        }
    }
    assert_eq!(checked, 54);
}

#[test]
fn non_finite_points_are_skipped() {
    let mut pts = six_banks();
    pts.push(point("luenberger", f64::NAN, 0.5, 0.2, 0.01));
    pts.push(point("luenberger", 0.5, f64::INFINITY, 0.2, 0.01));
    pts.push(point("luenberger", 0.5, 0.5, f64::NAN, 0.01));
    pts.push(point("ghost", 0.5, 0.5, f64::NEG_INFINITY, 0.01));
    let mut bad_ci = point("odd", 0.5, 0.5, 0.3, 0.0);
    bad_ci.ci95 = (f64::NAN, 0.4);
    pts.push(bad_ci);
    let svg = banks_svg(&pts, &CompareOptions::default());
    assert!(!svg.contains("NaN") && !svg.contains("inf") && !svg.contains("ghost"));
    let doc = parse(&svg);
    assert_eq!(with_class(&doc, "panel").count(), 3);
    assert_eq!(
        doc.descendants().filter(|n| n.has_tag_name("polyline")).count(),
        19
    );
    assert_eq!(with_class(&doc, "marker").count(), 55);
    assert_eq!(with_class(&doc, "ci").count(), 54);
    assert_eq!(with_class(&doc, "legend-entry").count(), 7);
    for l in lines_of(&doc, "luenberger") {
        assert_eq!(coords(&l).len(), 3);
    }
}

#[test]
fn empty_input_is_a_small_valid_document() {
    for pts in [Vec::new(), vec![point("a", f64::NAN, f64::NAN, f64::NAN, 0.0)]] {
        let svg = banks_svg(&pts, &CompareOptions::default());
        let doc = parse(&svg);
        let root = doc.root_element();
        assert_eq!(root.tag_name().namespace(), Some("http://www.w3.org/2000/svg"));
        assert!(texts(&doc).iter().any(|t| t == "no data"));
        assert_eq!(with_class(&doc, "panel").count(), 0);
        assert_eq!(with_class(&doc, "legend-entry").count(), 0);
        let h: f64 = root.attribute("height").unwrap().parse().unwrap();
        assert!(h < 200.0);
    }
    let untitled = CompareOptions {
        title: String::new(),
        ..CompareOptions::default()
    };
    parse(&banks_svg(&[], &untitled));
}

#[test]
fn deterministic() {
    let a = banks_svg(&six_banks(), &CompareOptions::default());
    let b = banks_svg(&six_banks(), &CompareOptions::default());
    assert_eq!(a, b);
    // Points of a line may come in any order.
    let mut pts = six_banks();
    pts.sort_by(|x, y| y.fault.total_cmp(&x.fault).then(x.bank.cmp(&y.bank).reverse()));
    let mut firsts = Vec::new();
    // Keep the banks' first appearance: reorder only within each bank's block.
    for bank in [
        "luenberger",
        "interval",
        "kalman-tracks",
        "kalman-band",
        "mmae",
        "tang",
    ] {
        firsts.extend(pts.iter().filter(|p| p.bank == bank).cloned());
    }
    assert_eq!(a, banks_svg(&firsts, &CompareOptions::default()));
}

#[test]
fn tooltips_are_present_and_escaped() {
    let mut pts = six_banks();
    for p in &mut pts {
        if p.bank == "mmae" {
            p.bank = "m<&>\"x\"".to_string();
        }
    }
    let opts = CompareOptions {
        title: "P < 5 % & more".to_string(),
        ..CompareOptions::default()
    };
    let svg = banks_svg(&pts, &opts);
    assert!(svg.contains("m&lt;&amp;&gt;&quot;x&quot;"));
    assert!(!svg.contains("m<&>"));
    let doc = parse(&svg);
    let markers: Vec<_> = with_class(&doc, "marker").collect();
    assert!(markers.iter().all(|m| !tip(m).is_empty()));
    let tips: Vec<String> = markers.iter().map(tip).collect();
    assert!(
        tips.iter()
            .any(|t| t == "luenberger, fault 10 %, disturbance 100 %: 39.1 % (95 %: 38.8–39.4 %)"),
        "{tips:?}"
    );
    assert!(
        tips.iter()
            .any(|t| t == "m<&>\"x\", fault 50 %, disturbance 50 %: 49.0 % (95 %: 48.7–49.3 %)"),
        "{tips:?}"
    );
    assert!(texts(&doc).iter().any(|t| t == "m<&>\"x\""));
    assert!(texts(&doc).iter().any(|t| t == "P < 5 % & more"));
    let g = with_class(&doc, "series")
        .find(|g| g.attribute("data-bank") == Some("m<&>\"x\""))
        .unwrap();
    assert_eq!(
        tip(&g.children().find(|c| c.has_tag_name("polyline")).unwrap()),
        "m<&>\"x\", disturbance 10 %"
    );
}

#[test]
fn odd_options_and_single_points() {
    let opts = CompareOptions {
        title: "A very long title that certainly does not fit on one line of a narrow single panel at all"
            .into(),
        panel_width: f64::NAN,
        panel_height: -1.0,
    };
    let svg = banks_svg(&[point("x".repeat(200).as_str(), 0.5, 0.5, 0.2, 0.01)], &opts);
    let doc = parse(&svg);
    assert!(doc.descendants().filter(|n| n.has_tag_name("tspan")).count() >= 2);
    assert_eq!(with_class(&doc, "panel").count(), 1);
    assert_eq!(with_class(&doc, "marker").count(), 1);
    let tiny = CompareOptions {
        title: String::new(),
        panel_width: 1.0,
        panel_height: 1.0,
    };
    let mut pts = six_banks();
    pts.push(point("kalman-band", 0.5, 0.5, 0.001, 0.0));
    let doc_svg = banks_svg(&pts, &tiny);
    let doc = parse(&doc_svg);
    // Low panels label only the decades.
    let t = texts(&doc);
    assert!(!t.iter().any(|s| s == "2 %"));
    assert!(t.iter().any(|s| s == "10 %"));
}

/// The six-bank comparison of the example is a valid document with one line per bank and level;
/// written to the file `BANKS_SVG` names, if set (to look at it).
#[test]
fn example_output() {
    let svg = banks_svg(&six_banks(), &CompareOptions::default());
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let lines = doc.descendants().filter(|n| n.has_tag_name("polyline")).count();
    assert_eq!(lines, 6 * 3);
    if let Some(path) = std::env::var_os("BANKS_SVG") {
        std::fs::write(path, svg).unwrap();
    }
}
