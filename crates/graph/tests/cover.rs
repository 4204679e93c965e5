//! The path cover against an exhaustive search on small random graphs (with cycles), and on generated
//! layered graphs.

use std::collections::HashSet;

use dyndiag_graph::generate::{Layered, layered};
use dyndiag_graph::{InformationGraph, min_path_cover};
use dyndiag_rng::SplitMix64;
use proptest::prelude::*;

/// Every set of edges that a single input→output walk can traverse, by exhaustive search over
/// (module, edges traversed so far). Exact with cycles: the state space is finite.
fn walk_edge_sets(g: &InformationGraph) -> HashSet<u32> {
    let mut seen: HashSet<(usize, u32)> = HashSet::new();
    let mut stack: Vec<(usize, u32)> = g.inputs().iter().map(|&i| (i, 0)).collect();
    let mut sets = HashSet::new();
    while let Some(state) = stack.pop() {
        if !seen.insert(state) {
            continue;
        }
        let (m, mask) = state;
        if g.is_output(m) {
            sets.insert(mask);
        }
        for &e in g.out_edges(m) {
            stack.push((g.edges()[e].1, mask | (1 << e)));
        }
    }
    sets
}

/// The minimum number of walks whose edge sets cover all edges (breadth-first over unions).
fn brute_force_minimum(g: &InformationGraph) -> usize {
    let full: u32 = (1u32 << g.edges().len()) - 1;
    let sets: Vec<u32> = walk_edge_sets(g).into_iter().collect();
    let mut frontier: HashSet<u32> = HashSet::from([0]);
    let mut seen = frontier.clone();
    let mut k = 0;
    while !frontier.contains(&full) {
        k += 1;
        let mut next = HashSet::new();
        for &u in &frontier {
            for &s in &sets {
                let v = u | s;
                if seen.insert(v) {
                    next.insert(v);
                }
            }
        }
        assert!(!next.is_empty(), "a validated graph is coverable");
        frontier = next;
    }
    k
}

/// A random graph on `n` modules with up to `m` edges, or `None` if it is not a valid information graph.
fn random_graph(seed: u64, n: usize, m: usize) -> Option<InformationGraph> {
    let mut rng = SplitMix64(seed);
    let mut edges = Vec::new();
    for _ in 0..m {
        let (a, b) = (rng.below(n), rng.below(n));
        if a != b && !edges.contains(&(a, b)) {
            edges.push((a, b));
        }
    }
    let inputs: Vec<usize> = (0..n).filter(|_| rng.chance(0.3)).collect();
    let outputs: Vec<usize> = (0..n).filter(|_| rng.chance(0.3)).collect();
    let names = (0..n).map(|i| format!("m{i}")).collect();
    InformationGraph::from_indices(names, inputs, outputs, edges).ok()
}

fn check_against_brute_force(g: &InformationGraph) {
    let cover = min_path_cover(g);
    cover.check(g).expect("a cover");
    assert_eq!(
        cover.paths.len(),
        brute_force_minimum(g),
        "minimum number of walks"
    );
    assert_eq!(
        cover.certificate.len(),
        cover.paths.len(),
        "certificate as large as the cover"
    );
    let sets = walk_edge_sets(g);
    let cert: HashSet<usize> = cover.certificate.iter().copied().collect();
    assert_eq!(
        cert.len(),
        cover.certificate.len(),
        "certificate edges are distinct"
    );
    for (i, &a) in cover.certificate.iter().enumerate() {
        for &b in &cover.certificate[i + 1..] {
            let both = (1u32 << a) | (1u32 << b);
            assert!(
                !sets.iter().any(|&s| s & both == both),
                "certificate edges {a} and {b} lie on one walk"
            );
        }
    }
}

#[test]
fn brute_force_on_many_small_random_graphs() {
    let mut tested = 0;
    let mut cyclic = 0;
    for seed in 0..20_000u64 {
        let n = 2 + (seed % 6) as usize;
        let m = 1 + (seed % 11) as usize;
        let Some(g) = random_graph(seed, n, m) else {
            continue;
        };
        let comps = dyndiag_graph::scc::strongly_connected_components(&g);
        if comps.count < g.module_count() {
            cyclic += 1;
        }
        check_against_brute_force(&g);
        tested += 1;
    }
    assert!(tested > 1000, "enough valid graphs ({tested})");
    assert!(cyclic > 200, "enough graphs with cycles ({cyclic})");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    #[test]
    fn brute_force_property(seed in any::<u64>(), n in 2usize..8, m in 1usize..12) {
        if let Some(g) = random_graph(seed, n, m) {
            check_against_brute_force(&g);
        }
    }
}

#[test]
fn layered_graphs_with_feedback_are_covered() {
    for seed in 0..20 {
        let g = layered(&Layered {
            modules: 300,
            layers: 12,
            out_degree: 2,
            feedback: 0.1,
            seed,
        });
        let cover = min_path_cover(&g);
        cover.check(&g).unwrap();
        assert_eq!(cover.paths.len(), cover.lower_bound());
    }
}

#[test]
fn small_known_cases() {
    // A chain needs one walk.
    let g = InformationGraph::new(&["A"], &["C"], &[("A", "B"), ("B", "C")]).unwrap();
    assert_eq!(min_path_cover(&g).paths, vec![vec![0, 1, 2]]);
    // A diamond needs two.
    let g = InformationGraph::new(&["A"], &["D"], &[("A", "B"), ("A", "C"), ("B", "D"), ("C", "D")]).unwrap();
    assert_eq!(min_path_cover(&g).paths.len(), 2);
    // A feedback loop is traversed by one walk: A -> B -> C -> B -> D.
    let g = InformationGraph::new(&["A"], &["D"], &[("A", "B"), ("B", "C"), ("C", "B"), ("B", "D")]).unwrap();
    let cover = min_path_cover(&g);
    assert_eq!(cover.paths.len(), 1);
    let names: Vec<&str> = cover.paths[0].iter().map(|&m| g.name(m)).collect();
    assert_eq!(names, ["A", "B", "C", "B", "D"]);
    // A graph without edges: inputs that are outputs, nothing to cover.
    let g = InformationGraph::new(&["A"], &["A"], &[]).unwrap();
    assert!(min_path_cover(&g).paths.is_empty());
}
