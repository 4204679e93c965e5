//! A graph with problems of several kinds reports every one of them, and a flood of one kind is shown
//! capped and counted.

use dyndiag_graph::diagnostic::{DiagnosticKind, MAX_SHOWN_PER_KIND};
use dyndiag_graph::parse_toml;

fn kinds(text: &str) -> Vec<(DiagnosticKind, usize)> {
    parse_toml("g.toml", text)
        .unwrap_err()
        .iter()
        .map(|d| (d.kind, d.location.as_ref().unwrap().line))
        .collect()
}

#[test]
fn a_self_loop_does_not_hide_a_disconnected_edge() {
    let text = "inputs = [\"A\"]\noutputs = [\"C\"]\nedges = [\n  [\"A\", \"B\"],\n  [\"B\", \"B\"],\n  [\"B\", \"C\"],\n  [\"D\", \"E\"],\n]\n";
    assert_eq!(
        kinds(text),
        vec![
            (DiagnosticKind::SelfLoop, 5),
            // The edge (column 3), then its modules D and E (columns 4 and 9).
            (DiagnosticKind::EdgeOffWalks, 7),
            (DiagnosticKind::ModuleOffWalks, 7),
            (DiagnosticKind::ModuleOffWalks, 7),
        ]
    );
}

#[test]
fn an_unknown_name_does_not_disconnect_its_neighbours() {
    // "Y" is not declared: reported as unknown, and the walk A -> Y -> C still counts for A and C.
    let text = "modules = [\"A\", \"C\", \"Z\"]\ninputs = [\"A\"]\noutputs = [\"C\"]\nedges = [\n  [\"A\", \"Y\"],\n  [\"Y\", \"C\"],\n]\n";
    assert_eq!(
        kinds(text),
        vec![
            (DiagnosticKind::ModuleOffWalks, 1),
            (DiagnosticKind::UnknownModule, 5),
            (DiagnosticKind::UnknownModule, 6),
        ]
    );
    // An unknown input still starts walks.
    let text = "modules = [\"B\", \"C\"]\ninputs = [\"A\"]\noutputs = [\"C\"]\nedges = [[\"A\", \"B\"], [\"B\", \"C\"]]\n";
    assert!(
        kinds(text)
            .iter()
            .all(|(k, _)| *k == DiagnosticKind::UnknownModule)
    );
}

#[test]
fn without_inputs_only_that_is_said() {
    let text = "inputs = []\noutputs = [\"B\"]\nedges = [[\"A\", \"B\"], [\"A\", \"A\"]]\n";
    assert_eq!(
        kinds(text),
        vec![(DiagnosticKind::NoInputs, 1), (DiagnosticKind::SelfLoop, 3)]
    );
}

#[test]
fn a_flood_of_one_kind_is_capped_and_counted_and_the_others_still_shown() {
    let mut text = String::from("inputs = [\"A\"]\noutputs = [\"B\"]\nedges = [\n");
    text.push_str("  [\"A\", \"B\"],\n  [\"B\", \"B\"],\n  [\"X\", \"Y\"],\n");
    let dups = 100_000;
    for _ in 0..dups {
        text.push_str("  [\"A\", \"B\"],\n");
    }
    text.push_str("]\n");
    let d = parse_toml("g.toml", &text).unwrap_err();
    // The list keeps them all ...
    assert_eq!(
        d.iter()
            .filter(|x| x.kind == DiagnosticKind::DuplicateEdge)
            .count(),
        dups
    );
    assert!(d.has(DiagnosticKind::SelfLoop) && d.has(DiagnosticKind::EdgeOffWalks));
    // ... the display shows 20 of them and counts the rest.
    let shown = d.to_string();
    let lines: Vec<&str> = shown.lines().collect();
    assert_eq!(
        lines
            .iter()
            .filter(|l| l.contains("duplicate edge (first"))
            .count(),
        MAX_SHOWN_PER_KIND
    );
    let note = lines.last().unwrap();
    assert!(
        note.starts_with("g.toml: note: … and 99980 more duplicate edges"),
        "{note}"
    );
    assert!(
        note.contains(&format!("line {}", 7 + MAX_SHOWN_PER_KIND)),
        "{note}"
    );
    assert!(shown.contains("self-loop") && shown.contains("lies on no input→output walk"));
    assert!(lines.len() < 40, "{}", lines.len());
}

mod property {
    use super::*;
    use proptest::prelude::*;
    use std::collections::{BTreeSet, HashSet};

    const NAMES: [&str; 6] = ["A", "B", "C", "D", "E", "F"];

    fn reach(n: usize, start: &[usize], edges: &[(usize, usize)], forward: bool) -> Vec<bool> {
        let mut seen = vec![false; n];
        let mut stack = start.to_vec();
        start.iter().for_each(|&s| seen[s] = true);
        while let Some(m) = stack.pop() {
            for &(a, b) in edges {
                let (from, to) = if forward { (a, b) } else { (b, a) };
                if from == m && !seen[to] {
                    seen[to] = true;
                    stack.push(to);
                }
            }
        }
        seen
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(512))]
        /// Whatever else is wrong, the modules and edges on no walk are exactly those of the graph
        /// without its self-loops and repeated edges, and every self-loop and repeat is reported.
        #[test]
        fn every_kind_is_reported_whatever_the_others(
            inputs in prop::collection::btree_set(0usize..6, 1..3),
            outputs in prop::collection::btree_set(0usize..6, 1..3),
            edges in prop::collection::vec((0usize..6, 0usize..6), 0..14),
        ) {
            let q = |i: &usize| format!("\"{}\"", NAMES[*i]);
            let list = |s: &BTreeSet<usize>| s.iter().map(q).collect::<Vec<_>>().join(", ");
            let text = format!(
                "inputs = [{}]\noutputs = [{}]\nedges = [{}]\n",
                list(&inputs),
                list(&outputs),
                edges.iter().map(|(a, b)| format!("[{}, {}]", q(a), q(b))).collect::<Vec<_>>().join(", ")
            );
            let mut clean = Vec::new();
            let (mut loops, mut repeats) = (0, 0);
            let mut seen = HashSet::new();
            for &(a, b) in &edges {
                if a == b {
                    loops += 1;
                } else if !seen.insert((a, b)) {
                    repeats += 1;
                } else {
                    clean.push((a, b));
                }
            }
            let used: BTreeSet<usize> = inputs.iter().chain(&outputs).copied()
                .chain(edges.iter().flat_map(|&(a, b)| [a, b])).collect();
            let ins: Vec<usize> = inputs.iter().copied().collect();
            let outs: Vec<usize> = outputs.iter().copied().collect();
            let fwd = reach(6, &ins, &clean, true);
            let bwd = reach(6, &outs, &clean, false);
            let off_modules: BTreeSet<String> = used.iter().filter(|&&m| !(fwd[m] && bwd[m]))
                .map(|&m| format!("module \"{}\"", NAMES[m])).collect();
            let off_edges: BTreeSet<String> = clean.iter().filter(|&&(a, b)| !(fwd[a] && bwd[b]))
                .map(|&(a, b)| format!("edge [\"{}\", \"{}\"]", NAMES[a], NAMES[b])).collect();
            match parse_toml("g.toml", &text) {
                Ok(g) => {
                    prop_assert!(loops == 0 && repeats == 0 && off_modules.is_empty() && off_edges.is_empty());
                    prop_assert_eq!(g.edges().len(), clean.len());
                }
                Err(d) => {
                    let items = |k: DiagnosticKind| -> BTreeSet<String> {
                        d.iter().filter(|x| x.kind == k).map(|x| x.item.clone()).collect()
                    };
                    prop_assert_eq!(items(DiagnosticKind::ModuleOffWalks), off_modules);
                    prop_assert_eq!(items(DiagnosticKind::EdgeOffWalks), off_edges);
                    prop_assert_eq!(d.iter().filter(|x| x.kind == DiagnosticKind::SelfLoop).count(), loops);
                    prop_assert_eq!(d.iter().filter(|x| x.kind == DiagnosticKind::DuplicateEdge).count(), repeats);
                    prop_assert!(d.iter().all(|x| x.location.is_some()));
                }
            }
        }
    }
}
