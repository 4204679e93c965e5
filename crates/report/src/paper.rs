//! Whether a system is the paper's: the report compares with the paper's figures only where the
//! system it ran on is the paper's example — the AUV navigation software (its information graph is the
//! built-in reconstruction of Figure 2) and the gravimeter platform (its plant has the model of the
//! paper's equations (4)–(5)). Both checks are structural: names, edges and model expressions, not the
//! file a system was read from, so that a copy of an example still counts and an edited one does not.

use std::collections::BTreeSet;
use std::sync::OnceLock;

use dyndiag_graph::InformationGraph;
use dyndiag_plant::Plant;

/// The paper's level-1 figures (Section 2.2): 25 software modules, 36 computational paths of 2 to 8
/// modules, a parallel model of state dimension 192, 684 test and reference sequences.
pub const PAPER_MODULES: usize = 25;
/// The paper's number of computational paths.
pub const PAPER_PATHS: usize = 36;

/// The paper's Figure 3 at its worst corner (10 % fault, 100 % disturbance): the share of wrong
/// decisions of its interval bank, about 25 %.
pub const PAPER_INTERVAL_AT_CORNER: f64 = 0.25;
/// The same for its Luenberger bank, about 50 %.
pub const PAPER_LUENBERGER_AT_CORNER: f64 = 0.50;
/// The paper's worst corner: (fault size, disturbance level).
pub const PAPER_CORNER: (f64, f64) = (0.1, 1.0);

/// The modules and the exchanges (by module names) of a graph.
fn shape(g: &InformationGraph) -> (BTreeSet<&str>, BTreeSet<(&str, &str)>) {
    let modules = g.modules().iter().map(String::as_str).collect();
    let edges = g.edges().iter().map(|&(a, b)| (g.name(a), g.name(b))).collect();
    (modules, edges)
}

/// Whether `g` is the built-in AUV navigation software (the reconstruction of the paper's Figure 2):
/// the same modules and the same exchanges, in any order.
pub fn is_auv_software(g: &InformationGraph) -> bool {
    static AUV: OnceLock<Option<InformationGraph>> = OnceLock::new();
    let auv = AUV.get_or_init(|| {
        let f = dyndiag_examples::AUV_SOFTWARE;
        dyndiag_graph::parse_toml(f.path, f.text).ok()
    });
    auv.as_ref().is_some_and(|auv| shape(auv) == shape(g))
}

/// The built-in gravimeter plant (`None` only if the built-in file did not read, which its tests
/// rule out).
fn gravimeter() -> Option<&'static Plant> {
    static GRAVIMETER: OnceLock<Option<Plant>> = OnceLock::new();
    GRAVIMETER
        .get_or_init(|| {
            let f = dyndiag_examples::GRAVIMETER;
            Plant::from_toml(f.path, f.text).ok()
        })
        .as_ref()
}

/// An expression's text without blanks.
fn compact(s: &str) -> String {
    s.chars().filter(|c| !c.is_whitespace()).collect()
}

/// Whether two plants have the same model: the same states (in order), the same parameter names (in
/// any order) and the same expression in every entry of F, G, H and E (the same number, or the same
/// text up to blanks). Values, signals, noise, faults and banks may differ.
pub fn same_model(a: &Plant, b: &Plant) -> bool {
    let names = |p: &Plant| -> BTreeSet<String> { p.parameters().iter().map(|(n, _)| n.clone()).collect() };
    if a.states != b.states || a.n() != b.n() || a.m() != b.m() || names(a) != names(b) {
        return false;
    }
    let (n, m) = (a.n(), a.m());
    let mut entries: Vec<(char, usize, usize)> = Vec::new();
    for i in 0..n {
        entries.extend((0..n).map(|j| ('F', i, j)));
        entries.extend((0..m).map(|j| ('E', i, j)));
        entries.push(('G', i, 0));
        entries.push(('H', 0, i));
    }
    entries
        .into_iter()
        .all(|(mat, i, j)| match (a.entry(mat, i, j), b.entry(mat, i, j)) {
            (Some(x), Some(y)) => match (x.constant_value(), y.constant_value()) {
                (Some(u), Some(v)) => u == v,
                _ => compact(x.source()) == compact(y.source()),
            },
            (None, None) => true,
            _ => false,
        })
}

/// Whether `p` is the paper's gravimeter platform: the model of the built-in gravimeter plant
/// ([`same_model`]; the paper gives no values, so any values count).
pub fn is_gravimeter(p: &Plant) -> bool {
    gravimeter().is_some_and(|g| same_model(g, p))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_examples_are_recognised_and_edits_are_not() {
        assert!(is_auv_software(&dyndiag_examples::auv_software()));
        let f = dyndiag_examples::AUV_SOFTWARE;
        let edited = f.text.replacen("[\"IMU\", \"DSP_REC\"],", "", 1);
        assert_ne!(edited, f.text);
        let g = dyndiag_graph::parse_toml(f.path, &edited).unwrap();
        assert!(!is_auv_software(&g));

        let p = dyndiag_examples::GRAVIMETER;
        assert!(is_gravimeter(&Plant::from_toml(p.path, p.text).unwrap()));
        // Other values, the same model: still the paper's plant.
        let values = p
            .text
            .replace("J = 0.2", "J = 0.3")
            .replace("Ke = 0.8", "Ke = 1.1");
        assert_ne!(values, p.text);
        assert!(is_gravimeter(&Plant::from_toml(p.path, &values).unwrap()));
        // Blanks in an expression do not matter; another expression does.
        let blanks = p.text.replace("\"-(Kmp+S)/J\"", "\"-( Kmp + S ) / J\"");
        assert_ne!(blanks, p.text);
        assert!(is_gravimeter(&Plant::from_toml(p.path, &blanks).unwrap()));
        let other = p.text.replace("\"-(Kmp+S)/J\"", "\"-(Kmp+2*S)/J\"");
        assert!(!is_gravimeter(&Plant::from_toml(p.path, &other).unwrap()));
    }
}
