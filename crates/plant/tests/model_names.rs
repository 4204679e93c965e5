//! The model in python-control's names (A, B, C, D) as well as the paper's (F, G, H), B as a column,
//! and the feed-through D: the same plant either way, and every misuse named by key and line.

mod common;

use common::{EXAMPLE, assert_error, edit, edits, errors, plant};
use dyndiag_plant::Plant;

const F: &str = "F = [";
const G: &str = "G = [\"0\", \"0\", \"0\", \"Ky/(Tm*Te)\"]";
const H: &str = "H = [1, 0, 0, 0]";

fn usual() -> String {
    edits(&[
        (F, "A = ["),
        (G, "B = [[\"0\"], [\"0\"], [\"0\"], [\"Ky/(Tm*Te)\"]]"),
        (H, "C = [1, 0, 0, 0]\nD = 0"),
    ])
}

fn matrices(p: &Plant) -> Vec<dyndiag_plant::Lti> {
    std::iter::once(None)
        .chain(p.faults.iter().map(Some))
        .map(|f| p.matrices(&p.parameters_with(f, None)).unwrap())
        .collect()
}

#[test]
fn both_spellings_give_the_same_plant() {
    let paper = plant(EXAMPLE);
    let control = plant(&usual());
    assert_eq!(matrices(&paper), matrices(&control));
    assert_eq!(matrices(&paper)[0].d00(), 0.0);
    // mixed spellings, and B as a flat list, are accepted too
    let mixed = plant(&edits(&[(F, "A = ["), (H, "C = [1, 0, 0, 0]")]));
    assert_eq!(matrices(&paper), matrices(&mixed));
}

#[test]
fn feedthrough_forms() {
    for (text, want) in [
        ("D = 0.25", 0.25),
        ("D = [[0.25]]", 0.25),
        ("D = \"Ky/0.8\"", 0.25),
        ("D = [[\"Ky - 0.2\"]]", 0.0),
    ] {
        let p = plant(&edit(H, &format!("{H}\n{text}")));
        assert_eq!(matrices(&p)[0].d00(), want, "{text}");
    }
    for bad in [
        "D = [1, 2]",
        "D = [[1, 2]]",
        "D = [[1], [2]]",
        "D = true",
        "D = []",
    ] {
        let text = edit(H, &format!("{H}\n{bad}"));
        let d = errors(&text);
        assert!(d.iter().any(|e| e.key.starts_with("model.D")), "{bad}: {d}");
    }
    assert_error(
        &edit(H, &format!("{H}\nD = \"1/(Ky - 0.2)\"")),
        "model.D",
        "D = ",
        "evaluates to inf",
    );
    // a fault of D is refused, naming the fault
    assert_error(
        &edit(H, &format!("{H}\nD = \"Ke\"")),
        "model.D",
        "D = \"Ke\"",
        "changes under the fault hypothesis \"Ke\"",
    );
}

#[test]
fn misuse_is_named() {
    assert_error(
        &edit(H, &format!("{H}\nC = [1, 0, 0, 0]")),
        "model.C",
        "C = [1, 0, 0, 0]",
        "give `C` or `H` (two names of one matrix), not both",
    );
    assert_error(
        &edit(H, ""),
        "model.H",
        "[model]",
        "missing key `H` (or `C`) in model",
    );
    // entries are named as written
    let text = edits(&[
        (F, "A = ["),
        ("[\"0\",      \"1\",", "[\"0\",      \"1/(Ky-0.2)\","),
    ]);
    assert_error(&text, "model.A[0][1]", "1/(Ky-0.2)", "");
    assert_error(
        &edit(G, "B = [[\"0\"], [\"0\"], [\"0\", 1], [\"Ky/(Tm*Te)\"]]"),
        "model.B[2]",
        "B = [[",
        "expected 1",
    );
    assert_error(
        &edit(G, "B = [[\"0\"], [\"0\"], [\"0\"]]"),
        "model.B",
        "B = [[",
        "expected 4",
    );
}

mod generated {
    use proptest::prelude::*;

    /// One of the ways a `[model]` key can be written, well or badly.
    fn model_line() -> impl Strategy<Value = String> {
        prop_oneof![
            Just("D = 0.1".to_string()),
            Just("D = [0.1]".to_string()),
            Just("D = [[0.1]]".to_string()),
            Just("D = [[0.1, 2]]".to_string()),
            Just("D = \"Ke\"".to_string()),
            Just("D = \"1/0\"".to_string()),
            Just("dt = 0.01".to_string()),
            Just("dt = 0.02".to_string()),
            Just("dt = -1".to_string()),
            Just("dt = \"x\"".to_string()),
            Just("C = [1, 0, 0, 0]".to_string()),
            Just("C = [[1, 0, 0, 0]]".to_string()),
            Just("B = [[0], [0], [0], [1]]".to_string()),
            Just("B = [[0, 1], [0], [0], [1]]".to_string()),
            Just("A = [[1, 0], [0, 1]]".to_string()),
            Just("A = []".to_string()),
            (-5.0f64..5.0).prop_map(|x| format!("D = {x}")),
        ]
    }

    /// An additive fault written well or badly, in place of the example's deviations.
    fn fault_line() -> impl Strategy<Value = String> {
        prop_oneof![
            Just("deviations = { Ke = \"+10%\" }".to_string()),
            Just("additive = { kind = \"sensor-bias\", size = 0.01 }".to_string()),
            Just("additive = { kind = \"actuator-bias\", size = -0.2, ramp = 3 }".to_string()),
            Just("additive = { kind = \"sensor-bias\", size = 0 }".to_string()),
            Just("additive = { kind = \"freeze\", size = 1 }".to_string()),
            Just("additive = { size = 1 }".to_string()),
            Just("additive = 3".to_string()),
            Just("additive = { kind = \"sensor-bias\", size = 1, ramp = -1 }".to_string()),
            Just(
                "deviations = { Ke = \"+10%\" }\nadditive = { kind = \"sensor-bias\", size = 1 }".to_string()
            ),
            Just(String::new()),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]
        /// Any combination of these model keys and fault forms is read or refused with a located
        /// error; never a panic, and a plant that is read has a feed-through and a sample time the
        /// reader checked.
        #[test]
        fn model_and_fault_forms_never_panic(lines in proptest::collection::vec(model_line(), 0..4),
                                             fault in fault_line(), usual in any::<bool>()) {
            let mut text = super::EXAMPLE.to_string();
            if usual {
                text = text.replacen("F = [", "A = [", 1);
            }
            // one line of each key at most (TOML refuses duplicates anyway, also without a panic)
            let mut seen = std::collections::HashSet::new();
            let extra: Vec<&String> = lines.iter().filter(|l| seen.insert(l.split('=').next().unwrap_or("").trim().to_string())).collect();
            let extra: String = extra.iter().map(|l| format!("{l}\n")).collect();
            text = text.replacen("H = [1, 0, 0, 0]\n", &format!("H = [1, 0, 0, 0]\n{extra}"), 1);
            text = text.replacen("deviations = { Ke = \"+10%\" }", &fault, 1);
            match dyndiag_plant::Plant::from_toml("g.toml", &text) {
                Ok(p) => {
                    prop_assert!(p.dt().is_none_or(|h| (h - p.simulation.sample_time).abs() < 1e-12));
                    prop_assert_eq!(p.faults.len(), 1);
                }
                Err(d) => prop_assert!(d.iter().all(|e| e.location.is_some()), "{}", d),
            }
        }
    }
}
