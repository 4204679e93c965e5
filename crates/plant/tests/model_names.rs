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
    assert_eq!(matrices(&paper)[0].d, 0.0);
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
        assert_eq!(matrices(&p)[0].d, want, "{text}");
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
