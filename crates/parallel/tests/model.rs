//! The parallel model's semantics, exact detectability, completeness of the tests, export round trip.

use dyndiag_gf2::{BitMatrix, BitVec};
use dyndiag_graph::generate::{Layered, layered};
use dyndiag_parallel::chain::{Chain, Link, Program, WordDims, lift, simulate};
use dyndiag_parallel::export::{from_json, to_doc};
use dyndiag_parallel::fault::{FaultKind, enumerate};
use dyndiag_parallel::localise::{edge_signatures, localise, resolution};
use dyndiag_parallel::synth::{
    SynthOptions, analyse, controllable_and_observable, draw_chain, synthesize, synthesize_tests,
    undetectable,
};
use dyndiag_parallel::verify::verify;
use dyndiag_rng::SplitMix64;
use proptest::prelude::*;

fn random_chain(seed: u64, n: usize, d: usize, q: usize) -> Chain {
    let mut rng = SplitMix64(seed);
    Chain {
        id: 0,
        path: (0..n).collect(),
        links: (0..n)
            .map(|i| Link {
                module: i,
                f: BitMatrix::random(d, d, || rng.next_u64()),
                g: BitMatrix::random(d, q, || rng.next_u64()),
                h: BitMatrix::random(q, d, || rng.next_u64()),
            })
            .collect(),
    }
}

fn random_inputs(seed: u64, len: usize, q: usize) -> Vec<BitVec> {
    let mut rng = SplitMix64(seed);
    (0..len).map(|_| BitVec::random(q, || rng.next_u64())).collect()
}

/// The response of the lifted system `y(p) = C X(p) + D u(p)`, `X(p+1) = A X(p) + B u(p)`.
fn lifted_response(l: &dyndiag_parallel::chain::Lifted, inputs: &[BitVec]) -> Vec<BitVec> {
    let mut x = BitVec::zeros(l.dim());
    inputs
        .iter()
        .map(|u| {
            let y = &l.c.mul_vec(&x) ^ &l.d.mul_vec(u);
            x = &l.a.mul_vec(&x) ^ &l.b.mul_vec(u);
            y
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Lifting is exact: the per-period system reproduces the session-by-session simulation, for the
    /// fault-free chain and for every fault, under every shift.
    #[test]
    fn lifted_system_matches_simulation(seed in any::<u64>(), n in 1usize..5, d in 1usize..4, len in 1usize..10) {
        let chain = random_chain(seed, n, d, 1);
        let inputs = random_inputs(seed ^ 1, len, 1);
        for shift in 0..chain.sessions() {
            let nominal = Program::nominal(n);
            prop_assert_eq!(lifted_response(&lift(&chain.links, &nominal, shift), &inputs),
                            simulate(&chain.links, &nominal, shift, &inputs));
            for fault in enumerate(&chain) {
                let (links, program) = fault.apply(&chain);
                prop_assert_eq!(lifted_response(&lift(&links, &program, shift), &inputs),
                                simulate(&links, &program, shift, &inputs), "{}", fault);
            }
        }
    }

    /// From the zero state, every shift s >= 1 gives the shift-0 response delayed by one period, for the
    /// fault-free chain and every fault (the reference page's consequence of the session table).
    #[test]
    fn other_shifts_delay_by_one_period(seed in any::<u64>(), n in 1usize..5, d in 1usize..4, len in 2usize..10) {
        let chain = random_chain(seed, n, d, 1);
        let inputs = random_inputs(seed ^ 2, len, 1);
        let mut programs = vec![(chain.links.clone(), Program::nominal(n))];
        for fault in enumerate(&chain) {
            let (links, program) = fault.apply(&chain);
            programs.push((links.into_owned(), program));
        }
        for (links, program) in &programs {
            let base = simulate(links, program, 0, &inputs);
            for shift in 1..chain.sessions() {
                let y = simulate(links, program, shift, &inputs);
                prop_assert!(y[0].is_zero());
                prop_assert_eq!(&y[1..], &base[..len - 1]);
            }
        }
    }
}

/// Exact undetectability against exhaustive search: on small chains (state dimension D ≤ 4, one-bit
/// words), a fault is declared undetectable iff no input sequence of length 2D + 1 tells it apart.
#[test]
fn undetectability_matches_exhaustive_search() {
    let mut undetectable_seen = 0;
    let mut detectable_seen = 0;
    for seed in 0..60u64 {
        let n = 1 + (seed % 4) as usize;
        let d = if n <= 2 { 1 + (seed % 2) as usize } else { 1 };
        let chain = random_chain(seed, n, d, 1);
        let dim = n * d;
        let analysis = analyse(&chain);
        let horizon = 2 * dim + 1;
        let nominal = Program::nominal(n);
        for (fault, first) in analysis.faults.iter().zip(&analysis.first_difference) {
            let (links, program) = fault.apply(&chain);
            let mut distinguishable = None;
            for bits in 0u64..(1 << horizon) {
                let inputs: Vec<BitVec> = (0..horizon)
                    .map(|t| BitVec::from_bools(&[bits >> t & 1 == 1]))
                    .collect();
                let a = simulate(&chain.links, &nominal, 0, &inputs);
                let b = simulate(&links, &program, 0, &inputs);
                if let Some(p) = a.iter().zip(&b).position(|(x, y)| x != y) {
                    distinguishable = Some(distinguishable.map_or(p, |q: usize| q.min(p)));
                }
            }
            assert_eq!(distinguishable.is_some(), first.is_some(), "seed {seed}: {fault}");
            if let (Some(p), Some(f)) = (distinguishable, first) {
                assert_eq!(p, *f, "first differing period, seed {seed}: {fault}");
                detectable_seen += 1;
            } else {
                undetectable_seen += 1;
            }
        }
    }
    assert!(
        undetectable_seen > 100 && detectable_seen > 100,
        "{undetectable_seen} {detectable_seen}"
    );
}

/// Drawn chains are controllable and observable for every shift, for several dimensions.
#[test]
fn drawn_chains_are_controllable_and_observable() {
    let mut rng = SplitMix64(5);
    for (d, q) in [(1, 1), (2, 1), (3, 1), (4, 2), (6, 3), (8, 1)] {
        for n in [1, 2, 5, 13] {
            let path: Vec<usize> = (0..n).collect();
            let chain = draw_chain(0, &path, WordDims { state: d, word: q }, &mut rng, 1).unwrap();
            assert_eq!(
                controllable_and_observable(&chain),
                (true, true),
                "d={d} q={q} n={n}"
            );
            assert!(
                chain.links.iter().all(|l| l.f.inverse().is_some()),
                "links with memory"
            );
        }
    }
    assert!(draw_chain(0, &[0], WordDims { state: 3, word: 2 }, &mut rng, 1).is_err());
}

/// Completeness: synthesised tests detect every detectable fault (missed = 0), with references that are
/// the fault-free responses, on generated graphs with cycles and several link dimensions.
#[test]
fn synthesised_tests_are_complete() {
    for (seed, (d, q)) in [(1, (1, 1)), (2, (2, 1)), (3, (2, 2)), (4, (3, 1)), (5, (4, 2))] {
        let g = layered(&Layered {
            modules: 40,
            layers: 5,
            out_degree: 2,
            feedback: 0.2,
            seed,
        });
        let cover = dyndiag_graph::min_path_cover(&g);
        let opts = SynthOptions {
            dims: WordDims { state: d, word: q },
            seed,
            ..SynthOptions::default()
        };
        let model = synthesize(&g, &cover.paths, &opts).unwrap();
        let report = verify(&model);
        let total = report.total();
        assert_eq!(total.missed, 0, "d={d} q={q}");
        assert!(report.reference_mismatches.is_empty());
        assert_eq!(total.faults, total.detected + total.undetectable);
        assert!(total.detected > total.undetectable);
        // Losing any exchange is always detectable in a controllable and observable chain.
        assert_eq!(report.by_kind[&FaultKind::Lost].undetectable, 0);
    }
}

/// The faults that no candidate test detects are exactly those the Markov parameters prove undetectable.
#[test]
fn undetected_by_candidates_means_undetectable() {
    let mut rng = SplitMix64(9);
    for (n, d, q) in [(3, 1, 1), (4, 2, 1), (5, 2, 2), (3, 3, 1), (6, 4, 2)] {
        let path: Vec<usize> = (0..n).collect();
        let chain = draw_chain(0, &path, WordDims { state: d, word: q }, &mut rng, 1).unwrap();
        let (tests, proved) = synthesize_tests(&chain, 8, &mut rng);
        let analysis = analyse(&chain);
        let exact: Vec<_> = analysis
            .faults
            .iter()
            .zip(&analysis.first_difference)
            .filter(|(_, f)| f.is_none())
            .map(|(x, _)| *x)
            .collect();
        assert_eq!(proved, exact, "n={n} d={d} q={q}");
        assert!(proved.iter().all(|f| undetectable(&chain, f)));
        assert!(!tests.is_empty());
    }
}

/// Breaking a test set is noticed: dropping a chain's tests leaves its faults missed.
#[test]
fn verification_notices_missing_tests() {
    let g = dyndiag_examples::auv_software();
    let cover = dyndiag_graph::min_path_cover(&g);
    let mut model = synthesize(&g, &cover.paths, &SynthOptions::default()).unwrap();
    model.tests[0].clear();
    let report = verify(&model);
    assert_eq!(
        report.by_chain[0].missed,
        report.by_chain[0].faults - report.by_chain[0].undetectable
    );
    assert!(report.total().missed > 0);
    // A wrong reference word is reported.
    let mut model = synthesize(&g, &cover.paths, &SynthOptions::default()).unwrap();
    let w = &mut model.tests[1][0].reference[0];
    w.flip(0);
    assert_eq!(verify(&model).reference_mismatches, vec![(1, 0, 0)]);
}

#[test]
fn json_round_trip_and_errors() {
    let g = dyndiag_examples::auv_software();
    let cover = dyndiag_graph::min_path_cover(&g);
    let opts = SynthOptions {
        dims: WordDims { state: 2, word: 1 },
        ..SynthOptions::default()
    };
    let model = synthesize(&g, &cover.paths, &opts).unwrap();
    let report = verify(&model);
    let doc = to_doc(&model, &report, Some(1));
    let text = serde_json::to_string_pretty(&doc).unwrap();
    let (doc2, model2) = from_json("m.json", &text).unwrap();
    assert_eq!(doc, doc2);
    assert_eq!(model.chains, model2.chains);
    assert_eq!(model.tests, model2.tests);
    assert_eq!(
        doc.summary.state_dim,
        2 * cover.paths.iter().map(Vec::len).sum::<usize>()
    );
    assert_eq!(doc.summary.missed, 0);

    let bad = text.replacen("\"module\": \"IMU\"", "\"module\": \"GNSS_RX\"", 1);
    let e = from_json("m.json", &bad).unwrap_err();
    assert_eq!(e.at, "chains[0].links[0].module", "{e}");
    let bad = text.replacen(
        "\"format\": \"dyndiag.parallel-model.v1\"",
        "\"format\": \"x\"",
        1,
    );
    assert_eq!(from_json("m.json", &bad).unwrap_err().at, "format");
    let e = from_json("m.json", "{\"format\": ").unwrap_err();
    assert_eq!(e.position, Some((1, 11)), "{e}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// The model reader never panics, on arbitrary text or on edits of a real document.
    #[test]
    fn model_reader_never_panics(cut in any::<prop::sample::Index>(), len in 0usize..20, insert in "[\\[\\]{}\",:01a-z ]{0,6}", junk in any::<String>()) {
        let _ = from_json("x.json", &junk);
        let g = dyndiag_graph::InformationGraph::new(&["A", "B"], &["D"], &[("A", "C"), ("B", "C"), ("C", "D"), ("D", "C")]).unwrap();
        let cover = dyndiag_graph::min_path_cover(&g);
        let model = synthesize(&g, &cover.paths, &SynthOptions::default()).unwrap();
        let text: Vec<char> = serde_json::to_string(&to_doc(&model, &verify(&model), None)).unwrap().chars().collect();
        let i = cut.index(text.len());
        let mut edited = text.clone();
        edited.splice(i..(i + len).min(text.len()), insert.chars());
        let edited: String = edited.into_iter().collect();
        if let Ok((_, m)) = from_json("x.json", &edited) {
            let _ = verify(&m);
        }
    }
}

#[test]
fn localisation_contains_the_faulty_exchange() {
    let g = dyndiag_examples::auv_software();
    let cover = dyndiag_graph::min_path_cover(&g);
    let model = synthesize(&g, &cover.paths, &SynthOptions::default()).unwrap();
    let sigs = edge_signatures(&model);
    for (e, sig) in sigs.iter().enumerate() {
        assert!(!sig.is_empty(), "every exchange is on some chain");
        let l = localise(&model, sig);
        assert!(l.edges.contains(&e));
        assert!(l.edges.iter().all(|&o| sigs[o] == *sig));
    }
    let r = resolution(&model);
    assert_eq!(r.groups.iter().map(Vec::len).sum::<usize>(), g.edges().len());
    assert_eq!(r.unique, r.groups.iter().filter(|x| x.len() == 1).count());
}
