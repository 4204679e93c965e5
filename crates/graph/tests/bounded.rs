//! Covers by walks of bounded length: validity on generated families for every bound from 2 to beyond
//! the longest unbounded walk, the lower bound against an exhaustive search on small graphs, the
//! errors, and the slot bound's closed form on complete digraphs.

use std::collections::HashSet;

use dyndiag_graph::generate::{Layered, Tangled, complete, layered, tangled};
use dyndiag_graph::{
    BoundedCover, CoverError, InformationGraph, WalkDistances, min_path_cover, min_path_cover_bounded,
};
use dyndiag_rng::SplitMix64;
use proptest::prelude::*;

/// A random graph on `n` modules with up to `m` edges (cycles allowed), or `None` if it is not a valid
/// information graph.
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

/// The modules of the longest shortest walk through an edge: the smallest bound that fits every edge.
fn smallest_bound(g: &InformationGraph) -> usize {
    let d = WalkDistances::new(g);
    (0..g.edges().len())
        .map(|e| d.shortest_walk_through(g, e))
        .max()
        .unwrap_or(2)
}

/// Everything a bounded cover promises, checked independently of how it was built.
fn check_bounded(g: &InformationGraph, max_len: usize) -> Option<BoundedCover> {
    let unbounded = min_path_cover(g);
    let longest = unbounded.length_range().map_or(0, |r| r.1);
    let need = smallest_bound(g);
    let result = min_path_cover_bounded(g, max_len);
    if max_len < 2 {
        assert!(matches!(result, Err(CoverError::TooShort { .. })), "{max_len}");
        return None;
    }
    if need > max_len {
        match result {
            Err(CoverError::EdgeTooFar {
                edge,
                shortest,
                too_far,
                ..
            }) => {
                assert_eq!(shortest, need, "the error gives the smallest bound that fits");
                assert_eq!(WalkDistances::new(g).shortest_walk_through(g, edge), shortest);
                let d = WalkDistances::new(g);
                let expected = (0..g.edges().len())
                    .filter(|&e| d.shortest_walk_through(g, e) > max_len)
                    .count();
                assert_eq!(too_far, expected);
            }
            other => panic!("bound {max_len} < {need} accepted: {other:?}"),
        }
        return None;
    }
    let c = result.unwrap_or_else(|e| panic!("bound {max_len} >= {need} refused: {e}"));
    c.check(g).unwrap_or_else(|e| panic!("bound {max_len}: {e}"));
    assert_eq!(c.max_len, max_len);
    for p in &c.paths {
        assert!(g.is_walk(p), "a computational path");
        assert!(p.len() <= max_len, "{} modules > {max_len}", p.len());
    }
    assert!(c.paths.len() >= c.lower_bound, "walks >= lower bound");
    assert!(
        c.lower_bound >= unbounded.paths.len(),
        "lower bound >= unbounded minimum"
    );
    assert_eq!(c.certificate, unbounded.certificate);
    assert_eq!(c.proved_minimum, c.paths.len() == c.lower_bound);
    for b in [c.slot_bound, c.traversal_bound].into_iter().flatten() {
        assert!(b <= c.lower_bound);
    }
    if max_len >= longest {
        assert_eq!(
            c.paths, unbounded.paths,
            "a bound the unbounded cover meets keeps it"
        );
        assert!(c.proved_minimum);
        assert_eq!(c.lower_bound, unbounded.lower_bound());
    }
    assert_eq!(min_path_cover_bounded(g, max_len).unwrap(), c, "deterministic");
    Some(c)
}

/// Every bound from 2 to beyond the longest walk of the unbounded cover (dense near the smallest that
/// fits, sparse above).
fn bounds(g: &InformationGraph) -> Vec<usize> {
    let longest = min_path_cover(g).length_range().map_or(2, |r| r.1);
    let need = smallest_bound(g);
    let mut b: Vec<usize> = (0..=need + 3).collect();
    b.extend([
        2 * need,
        3 * need,
        longest / 2,
        longest - 1,
        longest,
        longest + 1,
        2 * longest,
    ]);
    b.retain(|&x| x <= 2 * longest + 1);
    b.sort_unstable();
    b.dedup();
    b
}

#[test]
fn complete_digraphs_every_bound() {
    for n in 2..=12 {
        let g = complete(n);
        assert_eq!(g.edges().len(), n * (n - 1));
        for l in bounds(&g) {
            check_bounded(&g, l);
        }
    }
}

#[test]
fn layered_graphs_with_and_without_feedback() {
    for (modules, layers, feedback, seed) in [
        (30, 4, 0.0, 1),
        (60, 6, 0.2, 2),
        (120, 8, 0.3, 3),
        (200, 10, 0.1, 4),
        (300, 12, 0.5, 5),
    ] {
        let g = layered(&Layered {
            modules,
            layers,
            out_degree: 2,
            feedback,
            seed,
        });
        for l in bounds(&g) {
            check_bounded(&g, l);
        }
    }
}

#[test]
fn tangled_graphs() {
    for seed in 0..12 {
        let g = tangled(&Tangled {
            modules: 8 + 5 * seed as usize,
            inputs: 1 + seed as usize % 3,
            outputs: 1 + seed as usize % 4,
            extra_edges: 4 * seed as usize,
            seed,
        });
        for l in bounds(&g) {
            check_bounded(&g, l);
        }
    }
}

#[test]
fn random_graphs_with_cycles() {
    let mut cyclic = 0;
    let mut tested = 0;
    for seed in 0..400u64 {
        let n = 3 + (seed % 10) as usize;
        let Some(g) = random_graph(seed, n, 3 * n) else {
            continue;
        };
        if dyndiag_graph::scc::strongly_connected_components(&g).count < n {
            cyclic += 1;
        }
        for l in bounds(&g) {
            check_bounded(&g, l);
        }
        tested += 1;
    }
    assert!(
        tested > 100 && cyclic > 50,
        "{tested} graphs, {cyclic} with cycles"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]
    #[test]
    fn bounded_cover_property(seed in any::<u64>(), n in 2usize..14, m in 1usize..40, l in 0usize..40) {
        if let Some(g) = random_graph(seed, n, m) {
            check_bounded(&g, l);
        }
    }
}

/// Every maximal set of edges one input→output walk of at most `max_len` modules traverses, by
/// exhaustive search over (module, edges so far, modules so far).
fn bounded_walk_sets(g: &InformationGraph, max_len: usize) -> Vec<u32> {
    let mut seen: HashSet<(usize, u32, usize)> = HashSet::new();
    let mut stack: Vec<(usize, u32, usize)> = g.inputs().iter().map(|&i| (i, 0, 1)).collect();
    let mut sets = HashSet::new();
    while let Some(state) = stack.pop() {
        if !seen.insert(state) {
            continue;
        }
        let (m, mask, len) = state;
        if g.is_output(m) && mask != 0 {
            sets.insert(mask);
        }
        if len < max_len {
            for &e in g.out_edges(m) {
                stack.push((g.edges()[e].1, mask | (1 << e), len + 1));
            }
        }
    }
    let all: Vec<u32> = sets.into_iter().collect();
    let mut maximal: Vec<u32> = all
        .iter()
        .copied()
        .filter(|&s| !all.iter().any(|&t| t != s && t & s == s))
        .collect();
    maximal.sort_unstable();
    maximal
}

/// The fewest walks of at most `max_len` modules covering every edge (breadth-first over unions).
fn exact_minimum(g: &InformationGraph, max_len: usize) -> usize {
    let full: u32 = (1u32 << g.edges().len()) - 1;
    let sets = bounded_walk_sets(g, max_len);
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
        assert!(!next.is_empty(), "every edge fits the bound");
        frontier = next;
    }
    k
}

/// On graphs of at most 6 modules and 11 edges, every bound up to 5: lower bound ≤ true minimum ≤ walks.
///
/// Measured (seeds 0..6000, 1384 feasible (graph, bound) cases): the walks equal the true minimum in
/// 1337 cases (96.6 %), the lower bound in 1347 (97.3 %); summed over all cases 2348 walks, 2301 the
/// true minimum, 2264 the lower bound. The assertions below keep these rates from dropping.
#[test]
fn lower_bound_and_walks_against_exhaustive_search() {
    let (mut cases, mut walks_exact, mut bound_exact) = (0, 0, 0);
    for seed in 0..6000u64 {
        let n = 2 + (seed % 5) as usize;
        let m = 1 + (seed % 11) as usize;
        let Some(g) = random_graph(seed, n, m) else {
            continue;
        };
        for l in 2..=5 {
            let Some(c) = check_bounded(&g, l) else {
                continue;
            };
            let t = exact_minimum(&g, l);
            assert!(
                c.lower_bound <= t && t <= c.paths.len(),
                "seed {seed}, bound {l}: lower bound {}, minimum {t}, walks {}",
                c.lower_bound,
                c.paths.len()
            );
            cases += 1;
            walks_exact += usize::from(c.paths.len() == t);
            bound_exact += usize::from(c.lower_bound == t);
        }
    }
    assert!(cases > 1000, "{cases} cases");
    assert!(
        walks_exact * 100 >= cases * 95,
        "walks minimum in {walks_exact} of {cases}"
    );
    assert!(
        bound_exact * 100 >= cases * 95,
        "bound exact in {bound_exact} of {cases}"
    );
}

/// On a complete digraph (input `M0`, output `M(n−1)`) the edge windows take four forms, and the slot
/// bound is the largest of the four Hall ratios.
#[test]
fn slot_bound_on_complete_digraphs_has_its_closed_form() {
    for n in 3..=12 {
        let g = complete(n);
        let longest = min_path_cover(&g).length_range().unwrap().1;
        for l in 4..longest.min(20) {
            let c = min_path_cover_bounded(&g, l).unwrap();
            let inner = (n - 1) * (n - 2) + 1;
            let expected = [
                inner.div_ceil(l - 3),
                (inner + n - 2).div_ceil(l - 2),
                (n * (n - 1)).div_ceil(l - 1),
            ]
            .into_iter()
            .max()
            .unwrap();
            assert_eq!(c.slot_bound, Some(expected), "n {n}, bound {l}");
        }
    }
}

#[test]
fn complete_digraph_on_30_modules() {
    let g = complete(30);
    let unbounded = min_path_cover(&g);
    assert_eq!(unbounded.paths.len(), 1);
    for (l, bound) in [(8, 163), (16, 63), (32, 29)] {
        let c = check_bounded(&g, l).unwrap();
        assert_eq!(c.lower_bound, bound, "bound {l}");
        // Measured: 175, 69 and 31 walks.
        assert!(
            c.paths.len() * 100 <= bound * 110,
            "{} walks for {l}",
            c.paths.len()
        );
    }
}

#[test]
fn errors_name_the_edge_and_the_smallest_bound() {
    let g = complete(3);
    assert!(matches!(
        min_path_cover_bounded(&g, 1),
        Err(CoverError::TooShort { max_len: 1 })
    ));
    assert!(matches!(
        min_path_cover_bounded(&g, 0),
        Err(CoverError::TooShort { max_len: 0 })
    ));
    let e = min_path_cover_bounded(&g, 3).unwrap_err();
    // M1 -> M0, M2 -> M0, M2 -> M1 need M0 M1 M0 M2 and the like: 4 modules.
    let CoverError::EdgeTooFar {
        from,
        to,
        shortest,
        max_len,
        too_far,
        ..
    } = &e
    else {
        panic!("{e:?}")
    };
    assert_eq!((shortest, max_len, too_far), (&4, &3, &3));
    let text = e.to_string();
    assert!(text.contains(&format!("{from} -> {to}")), "{text}");
    assert!(text.contains("4 modules"), "{text}");
    assert!(
        text.contains("the most of the 3 exchanges that do not fit"),
        "{text}"
    );

    // A chain: the edge furthest from both ends is named.
    let g = InformationGraph::new(
        &["A"],
        &["E"],
        &[("A", "B"), ("B", "C"), ("C", "D"), ("D", "E"), ("D", "B")],
    )
    .unwrap();
    let e = min_path_cover_bounded(&g, 5).unwrap_err();
    assert!(
        matches!(&e, CoverError::EdgeTooFar { from, to, shortest: 8, too_far: 1, .. } if from == "D" && to == "B"),
        "{e:?}"
    );
    assert!(e.to_string().contains("exchange D -> B"), "{e}");
    assert!(min_path_cover_bounded(&g, 8).is_ok());
}

#[test]
fn a_graph_without_edges_has_an_empty_cover() {
    let g = InformationGraph::new(&["A"], &["A"], &[]).unwrap();
    let c = min_path_cover_bounded(&g, 2).unwrap();
    assert!(c.paths.is_empty());
    assert_eq!((c.lower_bound, c.proved_minimum), (0, true));
}
