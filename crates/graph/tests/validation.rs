//! Errors name the file, line and item; no input makes the readers panic.

use dyndiag_graph::{DiagnosticKind, Diagnostics, parse_toml};
use proptest::prelude::*;

fn errors(text: &str) -> Diagnostics {
    parse_toml("g.toml", text).expect_err("the file is invalid")
}

/// The (kind, line, item) of every problem.
fn summary(d: &Diagnostics) -> Vec<(DiagnosticKind, usize, String)> {
    d.iter()
        .map(|x| (x.kind, x.location.as_ref().map_or(0, |l| l.line), x.item.clone()))
        .collect()
}

#[test]
fn valid_file_with_optional_keys() {
    let g = parse_toml(
        "g.toml",
        r#"
inputs  = ["GNSS", "LOG"]
outputs = ["DSP"]
modules = ["GNSS", "LOG", "KF", "DSP"]
edges   = [["GNSS", "KF"], ["LOG", "KF"], ["KF", "DSP"]]
title = "t"
[labels]
KF = "filter"
"#,
    )
    .unwrap();
    assert_eq!(g.modules(), ["GNSS", "LOG", "KF", "DSP"]);
    assert_eq!(g.label(2), Some("filter"));
    assert_eq!(g.title(), Some("t"));
}

#[test]
fn modules_default_to_the_names_used() {
    let g = parse_toml(
        "g.toml",
        "inputs=[\"A\"]\noutputs=[\"C\"]\nedges=[[\"A\",\"B\"],[\"B\",\"C\"]]\n",
    )
    .unwrap();
    assert_eq!(g.modules(), ["A", "B", "C"]);
}

#[test]
fn syntax_error_has_a_line() {
    let d = errors("inputs = [\"A\"]\noutputs = [\"B\"\nedges = []\n");
    assert_eq!(d.0.len(), 1);
    assert_eq!(d.0[0].kind, DiagnosticKind::Syntax);
    assert!(d.0[0].location.as_ref().unwrap().line >= 2, "{d}");
    assert!(d.to_string().starts_with("g.toml:"), "{d}");
}

#[test]
fn unknown_key_is_an_error() {
    let d = errors("inputs=[\"A\"]\noutput=[\"B\"]\nedges=[[\"A\",\"B\"]]\n");
    assert_eq!(d.0[0].kind, DiagnosticKind::Syntax);
    assert!(d.to_string().contains("output"), "{d}");
}

#[test]
fn missing_key_is_an_error() {
    let d = errors("inputs=[\"A\"]\nedges=[[\"A\",\"B\"]]\n");
    assert!(d.to_string().contains("outputs"), "{d}");
}

#[test]
fn every_semantic_error_is_reported_with_line_and_item() {
    let text = r#"inputs  = ["A", "A"]
outputs = ["D"]
modules = ["A", "B", "C", "D", "B"]
edges   = [
  ["A", "B"],
  ["B", "X"],
  ["B", "B"],
  ["A", "B"],
  ["B", "D"],
  ["A", "B", "C"],
]
"#;
    // The edge with three names is a shape error and is reported first, alone.
    let d = errors(text);
    assert_eq!(
        summary(&d),
        vec![(
            DiagnosticKind::InvalidValue,
            10,
            "edge [\"A\", \"B\", \"C\"]".into()
        )]
    );
    let text = text.replace("  [\"A\", \"B\", \"C\"],\n", "");
    let d = errors(&text);
    assert_eq!(
        summary(&d),
        vec![
            (DiagnosticKind::DuplicateModule, 1, "module \"A\"".into()),
            // Every kind at once: C, declared and unused, is on no walk.
            (DiagnosticKind::ModuleOffWalks, 3, "module \"C\"".into()),
            (DiagnosticKind::DuplicateModule, 3, "module \"B\"".into()),
            (DiagnosticKind::UnknownModule, 6, "module \"X\"".into()),
            (DiagnosticKind::SelfLoop, 7, "edge [\"B\", \"B\"]".into()),
            (DiagnosticKind::DuplicateEdge, 8, "edge [\"A\", \"B\"]".into()),
        ],
        "{d}"
    );
    assert!(d.to_string().contains("first given at line 5"), "{d}");
}

#[test]
fn empty_roles_are_errors() {
    let d = errors("inputs=[]\noutputs=[]\nedges=[[\"A\",\"B\"]]\n");
    let kinds: Vec<_> = d.iter().map(|x| x.kind).collect();
    assert_eq!(kinds, [DiagnosticKind::NoInputs, DiagnosticKind::NoOutputs]);
    assert_eq!(d.0[0].location.as_ref().unwrap().line, 1);
    assert_eq!(d.0[1].location.as_ref().unwrap().line, 2);
}

#[test]
fn modules_and_edges_off_every_walk() {
    let text = r#"inputs = ["A"]
outputs = ["C"]
modules = ["A", "B", "C", "D", "E"]
edges = [
  ["A", "B"],
  ["B", "C"],
  ["B", "D"],
  ["E", "C"],
]
"#;
    let d = errors(text);
    assert_eq!(
        summary(&d),
        vec![
            (DiagnosticKind::ModuleOffWalks, 3, "module \"D\"".into()),
            (DiagnosticKind::ModuleOffWalks, 3, "module \"E\"".into()),
            (DiagnosticKind::EdgeOffWalks, 7, "edge [\"B\", \"D\"]".into()),
            (DiagnosticKind::EdgeOffWalks, 8, "edge [\"E\", \"C\"]".into()),
        ],
        "{d}"
    );
    assert!(d.to_string().contains("reaches no output"));
    assert!(d.to_string().contains("not reachable from any input"));
}

#[test]
fn labels_of_unknown_modules() {
    let d = errors("inputs=[\"A\"]\noutputs=[\"B\"]\nedges=[[\"A\",\"B\"]]\n[labels]\nZ = \"zz\"\n");
    assert_eq!(
        summary(&d),
        vec![(DiagnosticKind::UnknownModule, 5, "module \"Z\"".into())]
    );
}

#[test]
fn the_built_in_example_is_valid() {
    let text = include_str!("../../../examples/auv/software.toml");
    parse_toml("software.toml", text).unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Arbitrary text never panics.
    #[test]
    fn arbitrary_text_never_panics(text in any::<String>()) {
        let _ = parse_toml("f.toml", &text);
    }

    /// Text over the format's own alphabet (more likely to get deep into the checks) never panics.
    #[test]
    fn toml_like_text_never_panics(text in "[\\[\\]\" =,\\nABio\\-utpsedgmlb#é]{0,120}") {
        let _ = parse_toml("f.toml", &text);
    }

    /// Edits of a valid file (delete or insert at random places) never panic, and every error has a
    /// location inside the file.
    #[test]
    fn edited_example_never_panics(cuts in proptest::collection::vec((any::<prop::sample::Index>(), 0usize..12, "[\\[\\]\",=\\nA-Z]{0,3}"), 1..4)) {
        let mut text: Vec<char> = include_str!("../../../examples/auv/software.toml").chars().collect();
        for (at, len, insert) in cuts {
            let i = at.index(text.len());
            let end = (i + len).min(text.len());
            text.splice(i..end, insert.chars());
        }
        let text: String = text.into_iter().collect();
        if let Err(d) = parse_toml("f.toml", &text) {
            let lines = text.lines().count().max(1) + 1;
            for x in d.iter() {
                if let Some(l) = &x.location {
                    prop_assert!(l.line >= 1 && l.line <= lines, "{x}");
                }
            }
        }
    }
}
