//! Tests of the Figure 3 SVG drawing.

use dyndiag_draw::figure::{FigureOptions, Point, figure3_svg};

fn point(bank: &str, kind: &str, fault: f64, disturbance: f64, p: f64) -> Point {
    let half = 1.96 * (p * (1.0 - p) / 400.0).sqrt();
    Point {
        bank: bank.to_string(),
        kind: kind.to_string(),
        fault,
        disturbance,
        p_error: p,
        ci95: ((p - half).max(0.0), (p + half).min(1.0)),
    }
}

/// Two banks × three faults × three disturbance levels, shaped like the paper's Figure 3.
fn typical() -> Vec<Point> {
    let mut v = Vec::new();
    for (bank, kind, base) in [("interval", "interval", 0.6), ("Luenberger", "luenberger", 1.0)] {
        for d in [0.1, 0.5, 1.0] {
            for f in [0.1, 0.5, 1.0] {
                let p: f64 = base * (0.05 + 0.55 * d) * (1.15 - f);
                v.push(point(bank, kind, f, d, p.clamp(0.0, 1.0)));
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

fn count_class(doc: &roxmltree::Document<'_>, class: &str) -> usize {
    doc.descendants()
        .filter(|n| n.is_element() && has_class(n, class))
        .count()
}

fn texts(doc: &roxmltree::Document<'_>) -> Vec<String> {
    doc.descendants()
        .filter(|n| n.has_tag_name("text"))
        .map(|n| {
            n.descendants()
                .filter(|t| t.is_text())
                .filter_map(|t| t.text())
                .collect::<String>()
        })
        .collect()
}

#[test]
fn typical_figure_structure() {
    let svg = figure3_svg(&typical(), &FigureOptions::default());
    let doc = parse(&svg);
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "svg");
    assert_eq!(root.tag_name().namespace(), Some("http://www.w3.org/2000/svg"));
    assert!(root.attribute("viewBox").is_some());
    let w: f64 = root.attribute("width").unwrap().parse().unwrap();
    let h: f64 = root.attribute("height").unwrap().parse().unwrap();
    assert!(w >= 760.0 && h >= 480.0);

    let polylines: Vec<_> = doc.descendants().filter(|n| n.has_tag_name("polyline")).collect();
    assert_eq!(polylines.len(), 6);
    for p in &polylines {
        assert_eq!(p.attribute("points").unwrap().split(' ').count(), 3);
        let dashed = p.attribute("stroke-dasharray").is_some();
        assert_eq!(dashed, has_class(p, "luenberger"), "{:?}", p.attribute("class"));
    }
    assert_eq!(
        polylines
            .iter()
            .filter(|p| p.attribute("stroke-dasharray").is_some())
            .count(),
        3
    );
    // Lines are also identified by their series group.
    for p in &polylines {
        let g = p.parent_element().unwrap();
        assert!(has_class(&g, "series"));
        let dashed = p.attribute("stroke-dasharray").is_some();
        assert_eq!(dashed, g.attribute("data-kind") == Some("luenberger"));
    }

    assert_eq!(count_class(&doc, "marker"), 18);
    assert_eq!(
        doc.descendants()
            .filter(|n| has_class(n, "marker") && n.has_tag_name("circle"))
            .count(),
        9
    );
    assert_eq!(
        doc.descendants()
            .filter(|n| has_class(n, "marker") && n.has_tag_name("rect"))
            .count(),
        9
    );
    assert_eq!(count_class(&doc, "ci"), 18);

    // Three colours, one per disturbance level.
    let mut colours: Vec<&str> = polylines.iter().map(|p| p.attribute("stroke").unwrap()).collect();
    colours.sort_unstable();
    colours.dedup();
    assert_eq!(colours.len(), 3);

    // Legend: one entry per line.
    assert_eq!(count_class(&doc, "legend-entry"), 6);
    let t = texts(&doc);
    for bank in ["interval", "Luenberger"] {
        for d in ["10 %", "50 %", "100 %"] {
            let want = format!("{bank}, disturbance {d}");
            assert!(t.contains(&want), "missing legend entry {want:?} in {t:?}");
        }
    }
    // Legend samples are dashed exactly for the Luenberger entries.
    for e in doc.descendants().filter(|n| has_class(n, "legend-entry")) {
        let line = e.children().find(|c| c.has_tag_name("line")).unwrap();
        let label = texts_of(&e);
        assert_eq!(
            line.attribute("stroke-dasharray").is_some(),
            label.starts_with("Luenberger"),
            "{label}"
        );
    }

    // Axes: fault ticks, percent labels, titles.
    for l in ["10 %", "50 %", "100 %", "0 %"] {
        assert!(t.iter().any(|s| s == l), "missing tick label {l}");
    }
    assert!(
        t.iter()
            .any(|s| s == "fault size (change of the diagnosed parameter)")
    );
    assert!(t.iter().any(|s| s == "probability of a wrong decision"));
    assert!(
        t.iter()
            .any(|s| s == "Probability of incorrect determination of the technical state")
    );
    assert!(!svg.contains("no data"));
    assert!(!svg.contains("href"));
}

fn texts_of(n: &roxmltree::Node<'_, '_>) -> String {
    n.descendants()
        .filter(|d| d.has_tag_name("text"))
        .flat_map(|d| d.descendants().filter(|t| t.is_text()).filter_map(|t| t.text()))
        .collect()
}

#[test]
fn points_sorted_by_fault_within_a_line() {
    let mut pts = typical();
    pts.reverse();
    let svg = figure3_svg(&pts, &FigureOptions::default());
    let doc = parse(&svg);
    for p in doc.descendants().filter(|n| n.has_tag_name("polyline")) {
        let xs: Vec<f64> = p
            .attribute("points")
            .unwrap()
            .split(' ')
            .map(|xy| xy.split(',').next().unwrap().parse().unwrap())
            .collect();
        assert!(xs.windows(2).all(|w| w[0] < w[1]), "{xs:?}");
    }
    // Input order does not change the drawing.
    assert_eq!(svg, figure3_svg(&typical(), &FigureOptions::default()));
}

#[test]
fn deterministic() {
    let a = figure3_svg(&typical(), &FigureOptions::default());
    let b = figure3_svg(&typical(), &FigureOptions::default());
    assert_eq!(a, b);
}

#[test]
fn empty_input_has_axes_and_note() {
    let svg = figure3_svg(&[], &FigureOptions::default());
    let doc = parse(&svg);
    assert!(texts(&doc).iter().any(|t| t == "no data"));
    assert_eq!(count_class(&doc, "axes"), 1);
    assert!(texts(&doc).iter().any(|t| t == "probability of a wrong decision"));
    assert_eq!(count_class(&doc, "marker"), 0);
    assert_eq!(count_class(&doc, "legend-entry"), 0);
}

#[test]
fn single_point() {
    let svg = figure3_svg(
        &[point("interval", "interval", 0.5, 0.5, 0.2)],
        &FigureOptions::default(),
    );
    let doc = parse(&svg);
    assert_eq!(count_class(&doc, "line"), 1);
    assert_eq!(count_class(&doc, "marker"), 1);
    assert_eq!(count_class(&doc, "ci"), 1);
    assert_eq!(count_class(&doc, "legend-entry"), 1);
    assert!(texts(&doc).iter().any(|t| t == "50 %"));
}

#[test]
fn non_finite_values_are_skipped() {
    let mut pts = typical();
    pts.push(point("interval", "interval", f64::NAN, 0.5, 0.2));
    pts.push(point("interval", "interval", 0.5, f64::INFINITY, 0.2));
    pts.push(point("interval", "interval", 0.5, 0.5, f64::NAN));
    pts.push(point("interval", "interval", 0.5, 0.5, f64::NEG_INFINITY));
    let mut bad_ci = point("odd", "interval", 0.5, 0.5, 0.3);
    bad_ci.ci95 = (f64::NAN, f64::INFINITY);
    pts.push(bad_ci);
    let svg = figure3_svg(&pts, &FigureOptions::default());
    let doc = parse(&svg);
    assert!(!svg.contains("NaN") && !svg.contains("inf"));
    assert_eq!(count_class(&doc, "line"), 7);
    assert_eq!(count_class(&doc, "marker"), 19);
    assert_eq!(count_class(&doc, "ci"), 18);

    let only_bad = [point("x", "interval", f64::NAN, f64::NAN, f64::NAN)];
    let svg = figure3_svg(&only_bad, &FigureOptions::default());
    assert!(texts(&parse(&svg)).iter().any(|t| t == "no data"));
}

#[test]
fn extreme_probabilities_stay_in_plot() {
    let mut pts = Vec::new();
    for (f, p) in [(0.1, 1.0), (0.5, 0.0), (1.0, 1.0)] {
        pts.push(point("interval", "interval", f, 1.0, p));
    }
    let mut wild = point("interval", "interval", 0.5, 0.1, 0.5);
    wild.ci95 = (-0.5, 1.7);
    pts.push(wild);
    let mut above = point("interval", "interval", 1.0, 0.1, 1.3);
    above.ci95 = (0.9, 1.0);
    pts.push(above);
    let svg = figure3_svg(&pts, &FigureOptions::default());
    let doc = parse(&svg);
    assert!(texts(&doc).iter().any(|t| t == "100 %"));
    let axes = doc
        .descendants()
        .find(|n| has_class(n, "axes"))
        .unwrap()
        .first_child()
        .unwrap();
    // "M{left} {top}V{bottom}H{right}"
    let d = axes.attribute("d").unwrap();
    let nums: Vec<f64> = d
        .split(|c: char| c.is_ascii_alphabetic() || c == ' ')
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().unwrap())
        .collect();
    let (top, bottom) = (nums[1], nums[2]);
    for m in doc.descendants().filter(|n| has_class(n, "marker")) {
        let cy: f64 = m.attribute("cy").unwrap().parse().unwrap();
        assert!(cy >= top - 1e-9 && cy <= bottom + 1e-9);
    }
    for c in doc.descendants().filter(|n| has_class(n, "ci")) {
        let d = c.attribute("d").unwrap();
        for part in d
            .split(|c: char| c.is_ascii_alphabetic())
            .filter(|s| !s.is_empty())
        {
            let v: Vec<f64> = part.split(' ').map(|s| s.parse().unwrap()).collect();
            if v.len() == 2 {
                assert!(v[1] >= top - 1e-9 && v[1] <= bottom + 1e-9, "{d}");
            }
        }
    }
}

#[test]
fn y_axis_shrinks_for_small_probabilities() {
    let pts: Vec<Point> = [0.1, 0.5, 1.0]
        .iter()
        .map(|&f| point("interval", "interval", f, 0.1, 0.02))
        .collect();
    let doc_svg = figure3_svg(&pts, &FigureOptions::default());
    let t = texts(&parse(&doc_svg));
    assert!(t.iter().any(|s| s == "50 %"));
    assert!(t.iter().any(|s| s == "45 %"));
    assert!(!t.iter().any(|s| s == "60 %"));
}

#[test]
fn unknown_kinds_and_many_levels() {
    let mut pts = typical();
    for d in [0.1, 0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0] {
        for f in [0.1, 0.5, 1.0] {
            pts.push(point("sliding mode", "Sliding-Mode", f, d, 0.3 * d / 5.0 + 0.05));
        }
    }
    let svg = figure3_svg(&pts, &FigureOptions::default());
    let doc = parse(&svg);
    let lines: Vec<_> = doc.descendants().filter(|n| has_class(n, "line")).collect();
    assert_eq!(lines.len(), 6 + 10);
    let other: Vec<_> = lines.iter().filter(|n| has_class(n, "other")).collect();
    assert_eq!(other.len(), 10);
    let mut colours: Vec<&str> = other.iter().map(|p| p.attribute("stroke").unwrap()).collect();
    colours.sort_unstable();
    colours.dedup();
    assert_eq!(colours.len(), 10, "each disturbance level has its own colour");
    assert_eq!(
        doc.descendants()
            .filter(|n| has_class(n, "marker") && n.has_tag_name("path"))
            .count(),
        30
    );
    assert_eq!(count_class(&doc, "legend-entry"), 16);
    // The canvas grows to hold the legend.
    let h: f64 = doc.root_element().attribute("height").unwrap().parse().unwrap();
    let legend = doc
        .descendants()
        .find(|n| has_class(n, "legend"))
        .unwrap()
        .first_child()
        .unwrap();
    let ly: f64 = legend.attribute("y").unwrap().parse().unwrap();
    let lh: f64 = legend.attribute("height").unwrap().parse().unwrap();
    assert!(ly + lh <= h);
}

#[test]
fn names_are_escaped() {
    let mut pts = typical();
    for p in &mut pts {
        if p.kind == "interval" {
            p.bank = "a&b<c>".to_string();
        } else {
            p.bank = "it's \"quoted\"\u{1}".to_string();
        }
    }
    let opts = FigureOptions {
        title: "P(error) < 5 % & \"more\"".to_string(),
        ..FigureOptions::default()
    };
    let svg = figure3_svg(&pts, &opts);
    assert!(svg.contains("a&amp;b&lt;c&gt;"));
    assert!(!svg.contains("a&b<c>"));
    let doc = parse(&svg);
    let t = texts(&doc);
    assert!(t.iter().any(|s| s == "a&b<c>, disturbance 10 %"), "{t:?}");
    assert!(t.iter().any(|s| s == "P(error) < 5 % & \"more\""));
    let g = doc.descendants().find(|n| has_class(n, "series")).unwrap();
    assert_eq!(g.attribute("data-bank"), Some("a&b<c>"));
}

#[test]
fn odd_options_and_long_names() {
    let opts = FigureOptions {
        title: "A very long title that certainly does not fit on one line of a narrow figure canvas at all"
            .into(),
        width: f64::NAN,
        height: -3.0,
    };
    let mut pts = typical();
    pts[0].bank = "x".repeat(200);
    let svg = figure3_svg(&pts, &opts);
    let doc = parse(&svg);
    assert!(doc.descendants().filter(|n| n.has_tag_name("tspan")).count() >= 1);
    let empty_title = FigureOptions {
        title: String::new(),
        width: 100.0,
        height: 100.0,
    };
    parse(&figure3_svg(&typical(), &empty_title));
    parse(&figure3_svg(&[], &empty_title));
}

#[test]
fn many_close_faults_do_not_panic() {
    let pts: Vec<Point> = (1..=40)
        .map(|i| point("interval", "interval", i as f64 * 0.001, 0.5, 0.3))
        .chain([point("interval", "interval", 1.0, 0.5, 0.1)])
        .collect();
    let doc_svg = figure3_svg(&pts, &FigureOptions::default());
    let doc = parse(&doc_svg);
    assert_eq!(count_class(&doc, "marker"), 41);
}

/// Writes an example figure when `FIGURE3_SVG` names an output path.
#[test]
fn example_output() {
    if let Some(path) = std::env::var_os("FIGURE3_SVG") {
        std::fs::write(path, figure3_svg(&typical(), &FigureOptions::default())).unwrap();
    }
}

/// Two banks of one kind (the paper-regime example's interval and interval-sum): the line style is
/// the kind's, the first bank's markers are filled and the second's open, in the plot and the legend.
#[test]
fn banks_of_the_same_kind_differ_by_marker_fill() {
    let mut pts = Vec::new();
    for (bank, kind) in [
        ("interval", "interval"),
        ("interval-sum", "interval"),
        ("luenberger", "luenberger"),
    ] {
        for f in [0.1, 0.5] {
            pts.push(point(bank, kind, f, 1.0, 0.2));
        }
    }
    let svg = figure3_svg(&pts, &FigureOptions::default());
    let doc = parse(&svg);
    let fills = |bank: &str| -> Vec<String> {
        doc.descendants()
            .filter(|n| n.attribute("data-bank") == Some(bank))
            .flat_map(|g| g.descendants().filter(|n| has_class(n, "marker")))
            .map(|m| m.attribute("fill").unwrap_or("").to_string())
            .collect()
    };
    let (first, second) = (fills("interval"), fills("interval-sum"));
    assert_eq!((first.len(), second.len()), (2, 2));
    assert!(first.iter().all(|f| f != "#ffffff"), "{first:?}");
    assert!(second.iter().all(|f| f == "#ffffff"), "{second:?}");
    assert!(fills("luenberger").iter().all(|f| f != "#ffffff"));
    let legend_open = doc
        .descendants()
        .filter(|n| has_class(n, "legend-marker") && n.attribute("fill") == Some("#ffffff"))
        .count();
    assert_eq!(legend_open, 1);
}
