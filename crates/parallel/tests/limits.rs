//! Chains beyond the size limits are refused before anything is allocated, by the synthesis
//! and by the model reader; a model whose chains leave an exchange untested is refused; errors about
//! a model file name the line of the value at fault.

use dyndiag_graph::InformationGraph;
use dyndiag_parallel::chain::WordDims;
use dyndiag_parallel::export::{from_json, to_doc};
use dyndiag_parallel::locate::{line_column, value_offset};
use dyndiag_parallel::synth::{
    MAX_CHAIN_FAULTS, MAX_EVALUATIONS, MEMORY_BUDGET, SynthError, SynthOptions, chain_cost, check_dims,
    synthesize,
};
use dyndiag_parallel::verify::verify;
use proptest::prelude::*;

/// A single path of `n` modules.
fn chain_graph(n: usize) -> InformationGraph {
    let names: Vec<String> = (0..n).map(|i| format!("M{i}")).collect();
    let edges = (0..n - 1).map(|i| (i, i + 1)).collect();
    InformationGraph::from_indices(names, vec![0], vec![n - 1], edges).unwrap()
}

#[test]
fn a_chain_beyond_the_limits_is_refused_with_its_cost() {
    // 200 000 links (8·10¹⁰ faults), 22 400 links at d = 1 (just past 10⁹ faults), and a wide chain
    // whose signals and detection table exceed the memory budget: refused at once, before anything is
    // allocated.
    for (links, d, q) in [(200_000, 1, 1), (22_400, 1, 1), (20_000, 64, 1)] {
        let g = chain_graph(links);
        let path: Vec<usize> = (0..links).collect();
        let opts = SynthOptions {
            dims: WordDims { state: d, word: q },
            ..SynthOptions::default()
        };
        let cost = chain_cost(links, opts.dims, opts.candidates);
        assert!(
            cost.faults > MAX_CHAIN_FAULTS
                || cost.evaluations > MAX_EVALUATIONS
                || cost.bytes > MEMORY_BUDGET,
            "{links} links: {cost:?}"
        );
        let t0 = std::time::Instant::now();
        let e = synthesize(&g, std::slice::from_ref(&path), &opts).unwrap_err();
        assert!(t0.elapsed().as_secs() < 2);
        assert_eq!(
            e,
            SynthError::TooLarge {
                chain: 0,
                links,
                d,
                q,
                faults: cost.faults,
                evaluations: cost.evaluations,
                bytes: cost.bytes,
            }
        );
        let text = e.to_string();
        assert!(
            text.contains(&cost.faults.to_string())
                && text.contains("beyond the limits of 1000000000 faults"),
            "{text}"
        );
    }
    // Within the limits: a 22 000-link one-bit chain, the AUV's longest chain at d = q = 64, and 16 links
    // of d = 64 with 8-bit words are accepted (the first is synthesised by the benchmarks, not here).
    for (links, d, q) in [(22_000, 1, 1), (13, 64, 64), (16, 64, 8)] {
        let path: Vec<usize> = (0..links).collect();
        assert!(
            check_dims(&[path], WordDims { state: d, word: q }).is_ok(),
            "{links} {d} {q}"
        );
    }
    assert!(matches!(
        check_dims(&[], WordDims { state: 3, word: 2 }),
        Err(SynthError::Dims { .. })
    ));
    // Two-bit words: 6 000 links of d = 2 are beyond the Kalman test's state dimension.
    let path: Vec<usize> = (0..6_000).collect();
    let e = check_dims(&[path], WordDims { state: 2, word: 2 }).unwrap_err();
    assert!(
        matches!(
            e,
            SynthError::KalmanTooLarge {
                state_dim: 12_000,
                q: 2,
                limit: 10_772,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(
        e.to_string().contains("limited to a state dimension of 10772"),
        "{e}"
    );
}

fn auv_doc() -> String {
    let g = dyndiag_examples::auv_software();
    let cover = dyndiag_graph::min_path_cover(&g);
    let opts = SynthOptions {
        dims: WordDims { state: 1, word: 1 },
        ..SynthOptions::default()
    };
    let model = synthesize(&g, &cover.paths, &opts).unwrap();
    serde_json::to_string_pretty(&to_doc(&model, &verify(&model), Some(1))).unwrap()
}

#[test]
fn a_model_whose_chains_miss_an_exchange_is_refused_at_that_exchange_s_line() {
    let text = auv_doc();
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    let chains = doc["chains"].as_array_mut().unwrap();
    chains.truncate(3);
    let cut = serde_json::to_string_pretty(&doc).unwrap();
    let e = from_json("m.json", &cut).unwrap_err();
    assert!(e.at.starts_with("edges["), "{e}");
    assert!(e.message.contains("lies on no chain"), "{e}");
    let (line, column) = e.position.unwrap();
    let offset = value_offset(&cut, &e.at).unwrap();
    assert_eq!((line, column), line_column(&cut, offset));
    assert!(
        e.to_string()
            .starts_with(&format!("m.json:{line}:{column}: error: edges[")),
        "{e}"
    );
    // No chain at all: the same.
    doc["chains"] = serde_json::json!([]);
    let e = from_json("m.json", &serde_json::to_string(&doc).unwrap()).unwrap_err();
    assert!(e.message.contains("lies on no chain"), "{e}");
}

/// A model document of one chain over `n` modules with the given links and no tests.
fn chain_doc(n: usize, d: usize, q: usize, links: serde_json::Value) -> String {
    let modules: Vec<String> = (0..n).map(|i| format!("M{i}")).collect();
    let edges: Vec<[String; 2]> = (0..n - 1)
        .map(|i| [modules[i].clone(), modules[i + 1].clone()])
        .collect();
    let doc = serde_json::json!({
        "format": "dyndiag.parallel-model.v1",
        "word": {"state": d, "input": q, "output": q},
        "modules": modules,
        "inputs": ["M0"],
        "outputs": [format!("M{}", n - 1)],
        "edges": edges,
        "chains": [{"id": 0, "path": modules, "links": links, "tests": []}],
        "summary": serde_json::from_str::<serde_json::Value>(&auv_doc()).unwrap()["summary"].clone(),
        "seed": 1
    });
    serde_json::to_string_pretty(&doc).unwrap()
}

#[test]
fn a_model_file_with_a_chain_beyond_the_limit_is_refused() {
    // 25 000 one-bit links: 1.25·10⁹ faults.
    let text = chain_doc(25_000, 1, 1, serde_json::json!([]));
    let e = from_json("big.json", &text).unwrap_err();
    assert_eq!(e.at, "chains[0].path", "{e}");
    assert!(
        e.message.contains("beyond the limits of 1000000000 faults"),
        "{e}"
    );
    assert!(e.position.is_some());
}

#[test]
fn a_long_chain_with_a_singular_leading_coefficient_is_refused_at_that_link() {
    // d = q = 2, f = I, g = diag(1, 0), h = I: h g is non-zero and singular, so the chain cannot be
    // verified by perturbation propagation; beyond state dimension 1024 it is refused at the link.
    let regular = serde_json::json!({"f": ["10", "01"], "g": ["10", "01"], "h": ["10", "01"]});
    let singular = serde_json::json!({"f": ["10", "01"], "g": ["10", "00"], "h": ["10", "01"]});
    for (n, at) in [(600, Some(7)), (9, None)] {
        let links: Vec<serde_json::Value> = (0..n)
            .map(|i| {
                let mut l = if i == 7 { singular.clone() } else { regular.clone() };
                l["module"] = serde_json::json!(format!("M{i}"));
                l
            })
            .collect();
        let text = chain_doc(n, 2, 2, serde_json::Value::Array(links));
        match (from_json("s.json", &text), at) {
            (Err(e), Some(k)) => {
                assert_eq!(e.at, format!("chains[0].links[{k}]"), "{e}");
                assert!(
                    e.message.contains("singular") && e.message.contains("1024"),
                    "{e}"
                );
            }
            (Ok((_, model)), None) => {
                // Within the limit it is read, and verified by whole-chain simulation.
                let report = verify(&model);
                assert_eq!(report.by_chain.len(), 1);
            }
            (other, _) => panic!("{n} links: unexpected {:?}", other.map(|_| ())),
        }
    }
}

#[test]
fn edits_of_a_model_name_their_line() {
    let text = auv_doc();
    let bad = text.replacen("\"module\": \"IMU\"", "\"module\": \"GNSS_RX\"", 1);
    let e = from_json("m.json", &bad).unwrap_err();
    let line = bad[..bad.find("\"module\": \"GNSS_RX\"").unwrap()]
        .matches('\n')
        .count()
        + 1;
    assert_eq!(e.position.map(|p| p.0), Some(line), "{e}");
    // Syntax errors keep serde's position.
    let e = from_json("m.json", "{\n\"format\": ").unwrap_err();
    assert_eq!(e.position, Some((2, 10)), "{e}");
    assert!(e.to_string().starts_with("m.json:2:10: error: EOF"), "{e}");
}

/// Every path of a JSON value, with the value there.
fn paths(v: &serde_json::Value, prefix: String, out: &mut Vec<(String, serde_json::Value)>) {
    out.push((prefix.clone(), v.clone()));
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let p = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                paths(x, p, out);
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                paths(x, format!("{prefix}[{i}]"), out);
            }
        }
        _ => {}
    }
}

fn json() -> impl Strategy<Value = serde_json::Value> {
    let leaf = prop_oneof![
        Just(serde_json::Value::Null),
        any::<bool>().prop_map(serde_json::Value::Bool),
        any::<i32>().prop_map(|i| serde_json::json!(i)),
        // Dyadic fractions: printed and read back exactly.
        any::<i16>().prop_map(|i| serde_json::json!(f64::from(i) / 8.0)),
        "[a-z \\\\\"é]{0,6}".prop_map(serde_json::Value::String),
    ];
    leaf.prop_recursive(4, 32, 5, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..5).prop_map(serde_json::Value::Array),
            prop::collection::btree_map("[a-z_]{1,4}", inner, 0..5)
                .prop_map(|m| serde_json::Value::Object(m.into_iter().collect())),
        ]
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// The value found at every path of a document, compact or pretty, is that path's value.
    #[test]
    fn every_path_is_found_where_its_value_is(v in json(), pretty in any::<bool>()) {
        let text = if pretty { serde_json::to_string_pretty(&v).unwrap() } else { serde_json::to_string(&v).unwrap() };
        let mut all = Vec::new();
        paths(&v, String::new(), &mut all);
        for (path, value) in all {
            let at = value_offset(&text, &path);
            prop_assert!(at.is_some(), "{path} in {text}");
            let mut de = serde_json::Deserializer::from_str(&text[at.unwrap()..]);
            let found = <serde_json::Value as serde::Deserialize>::deserialize(&mut de).unwrap();
            prop_assert_eq!(found, value, "{}", path);
        }
        prop_assert!(value_offset(&text, "no_such_key[7]").is_none() || text.contains("no_such_key"));
    }

    /// Arbitrary text and paths: never a panic.
    #[test]
    fn the_locator_never_panics(text in any::<String>(), path in "[a-z\\[\\]0-9.]{0,12}") {
        let _ = value_offset(&text, &path);
        let _ = line_column(&text, text.len() / 2);
    }
}
