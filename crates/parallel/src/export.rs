//! The `dyndiag.parallel-model.v1` JSON document (normative schema in `docs/parallel-model.md`, "Export"):
//! writing a model with its tests and references, and reading one back with errors that say where.
//!
//! Bit matrices are arrays of row strings of `'0'`/`'1'` (row-major, first character = column 0); words
//! are strings of `'0'`/`'1'` (first character = component 0).

use std::collections::{BTreeMap, HashMap};

use dyndiag_gf2::{BitMatrix, BitVec};
use serde::{Deserialize, Serialize};

use crate::chain::{Chain, Link, WordDims};
use crate::synth::{ParallelModel, Test};
use crate::verify::{Counts, VerifyReport};

/// The format tag.
pub const MODEL_FORMAT: &str = "dyndiag.parallel-model.v1";

/// Word dimensions as exported.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Eq)]
pub struct WordDoc {
    /// `d`
    pub state: usize,
    /// `q`
    pub input: usize,
    /// `p`
    pub output: usize,
}

/// One link as exported.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Eq)]
pub struct LinkDoc {
    /// Hosting module.
    pub module: String,
    /// `f`, `d` row strings of length `d`.
    pub f: Vec<String>,
    /// `g`, `d` row strings of length `q`.
    pub g: Vec<String>,
    /// `h`, `p` row strings of length `d`.
    pub h: Vec<String>,
}

/// One test as exported.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Eq)]
pub struct TestDoc {
    /// Cyclic shift.
    pub shift: usize,
    /// Input words, one per period.
    pub input: Vec<String>,
    /// Reference response words, one per period.
    pub reference: Vec<String>,
}

/// One chain as exported.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Eq)]
pub struct ChainDoc {
    /// Chain number.
    pub id: usize,
    /// The computational path.
    pub path: Vec<String>,
    /// The links, one per module visit.
    pub links: Vec<LinkDoc>,
    /// The tests.
    pub tests: Vec<TestDoc>,
    /// Extra: sessions per period `N = n + 1`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sessions: Option<usize>,
    /// Extra: state dimension `n·d`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub state_dim: Option<usize>,
    /// Extra: controllable on the lifted system for every shift.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controllable: Option<bool>,
    /// Extra: observable on the lifted system for every shift.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observable: Option<bool>,
}

/// The summary block.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Eq, Default)]
pub struct SummaryDoc {
    /// Modules.
    pub modules: usize,
    /// Exchanges.
    pub edges: usize,
    /// Chains.
    pub chains: usize,
    /// `Σ_j n_j · d`.
    pub state_dim: usize,
    /// Tests (shift 0, from the zero state).
    pub tests: usize,
    /// Total test length in periods.
    pub test_periods: usize,
    /// Faults of the class (single-chain faults).
    pub faults: usize,
    /// Detected.
    pub detected: usize,
    /// Proved undetectable.
    pub undetectable: usize,
    /// Detectable, not detected.
    pub missed: usize,
    /// Extra: exchange sessions per period, summed over chains (`Σ N_j`).
    #[serde(default)]
    pub sessions: usize,
    /// Extra: test and reference sequences under the shift-0 policy (`2 · tests`).
    #[serde(default)]
    pub sequences: usize,
    /// Extra: tests if every test is also run under every shift of its chain (`Σ_j N_j · tests_j`).
    #[serde(default)]
    pub tests_all_shifts: usize,
    /// Extra: per fault kind.
    #[serde(default)]
    pub by_kind: BTreeMap<String, Counts>,
    /// Extra: misaddressing into a link of another chain (see `VerifyReport::misroute_other_chain`).
    #[serde(default)]
    pub misroute_other_chain: Counts,
}

/// The whole document.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Eq)]
pub struct ModelDoc {
    /// Always [`MODEL_FORMAT`].
    pub format: String,
    /// Word dimensions.
    pub word: WordDoc,
    /// Module names.
    pub modules: Vec<String>,
    /// Inputs.
    pub inputs: Vec<String>,
    /// Outputs.
    pub outputs: Vec<String>,
    /// Exchanges.
    pub edges: Vec<[String; 2]>,
    /// Chains.
    pub chains: Vec<ChainDoc>,
    /// Summary.
    pub summary: SummaryDoc,
    /// Extra: the seed the links and tests were drawn with.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
}

/// The summary of a model and its verification.
pub fn summary(model: &ParallelModel, report: &VerifyReport) -> SummaryDoc {
    let total = report.total();
    SummaryDoc {
        modules: model.modules.len(),
        edges: model.edges.len(),
        chains: model.chains.len(),
        state_dim: model.state_dim(),
        tests: model.test_count(),
        test_periods: model.test_periods(),
        faults: total.faults,
        detected: total.detected,
        undetectable: total.undetectable,
        missed: total.missed,
        sessions: model.chains.iter().map(Chain::sessions).sum(),
        sequences: 2 * model.test_count(),
        tests_all_shifts: model
            .chains
            .iter()
            .zip(&model.tests)
            .map(|(c, t)| c.sessions() * t.len())
            .sum(),
        by_kind: report
            .by_kind
            .iter()
            .map(|(k, c)| (k.name().to_string(), *c))
            .collect(),
        misroute_other_chain: report.misroute_other_chain,
    }
}

/// Describe a model (with the summary of its verification) as a document.
pub fn to_doc(model: &ParallelModel, report: &VerifyReport, seed: Option<u64>) -> ModelDoc {
    let name = |m: usize| model.modules[m].clone();
    let words = |v: &[BitVec]| v.iter().map(|w| w.to_string()).collect::<Vec<_>>();
    ModelDoc {
        format: MODEL_FORMAT.to_string(),
        word: WordDoc {
            state: model.dims.state,
            input: model.dims.word,
            output: model.dims.word,
        },
        modules: model.modules.clone(),
        inputs: model.inputs.iter().map(|&m| name(m)).collect(),
        outputs: model.outputs.iter().map(|&m| name(m)).collect(),
        edges: model.edges.iter().map(|&(a, b)| [name(a), name(b)]).collect(),
        chains: model
            .chains
            .iter()
            .zip(&model.tests)
            .map(|(c, tests)| {
                let (ctrl, obs) = crate::synth::controllable_and_observable(c);
                ChainDoc {
                    id: c.id,
                    path: c.path.iter().map(|&m| name(m)).collect(),
                    links: c
                        .links
                        .iter()
                        .map(|l| LinkDoc {
                            module: name(l.module),
                            f: l.f.to_row_strings(),
                            g: l.g.to_row_strings(),
                            h: l.h.to_row_strings(),
                        })
                        .collect(),
                    tests: tests
                        .iter()
                        .map(|t| TestDoc {
                            shift: t.shift,
                            input: words(&t.input),
                            reference: words(&t.reference),
                        })
                        .collect(),
                    sessions: Some(c.sessions()),
                    state_dim: Some(c.state_dim()),
                    controllable: Some(ctrl),
                    observable: Some(obs),
                }
            })
            .collect(),
        summary: summary(model, report),
        seed,
    }
}

/// A problem in a model document, with where it is (a JSON path such as `chains[3].links[1].f[0]`,
/// and the line and column of that value in the file). Displayed
/// `file:line:column: error: path: message`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct DocError {
    /// The file.
    pub file: String,
    /// Where in the document: a JSON path (empty for syntax errors, whose position is in `position`).
    pub at: String,
    /// What is wrong.
    pub message: String,
    /// The 1-based line and column of the value at fault, when it can be found.
    pub position: Option<(usize, usize)>,
}

impl std::fmt::Display for DocError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.position {
            Some((l, c)) => write!(f, "{}:{l}:{c}: error: ", self.file)?,
            None => write!(f, "{}: error: ", self.file)?,
        }
        if !self.at.is_empty() {
            write!(f, "{}: ", self.at)?;
        }
        write!(f, "{}", self.message)
    }
}

/// Read a model document from JSON text, checking it completely: format tag, dimensions, that every
/// matrix and word has the declared shape, that paths are walks of the declared edges from an input to
/// an output, that each link's module is its path's module, that no chain exceeds
/// the size limits ([`crate::synth::chain_cost`]; [`crate::synth::MAX_CHAIN_STATE_DIM`] for a chain with a
/// link whose leading Markov parameter is singular) and that the chains cover every edge. Never panics.
///
/// Complexity: O(size of the document).
pub fn from_json(file: &str, text: &str) -> Result<(ModelDoc, ParallelModel), DocError> {
    read_json(file, text).map_err(|mut e| {
        if e.position.is_none() {
            e.position =
                crate::locate::value_offset(text, &e.at).map(|o| crate::locate::line_column(text, o));
        }
        e
    })
}

fn read_json(file: &str, text: &str) -> Result<(ModelDoc, ParallelModel), DocError> {
    let err = |at: String, message: String| DocError {
        file: file.to_string(),
        at,
        message,
        position: None,
    };
    let doc: ModelDoc = serde_json::from_str(text).map_err(|e| DocError {
        position: Some((e.line(), e.column())),
        ..err(String::new(), e.to_string())
    })?;
    if doc.format != MODEL_FORMAT {
        return Err(err(
            "format".into(),
            format!("expected {MODEL_FORMAT:?}, found {:?}", doc.format),
        ));
    }
    let (d, q, p) = (doc.word.state, doc.word.input, doc.word.output);
    if q != p || q == 0 || d == 0 || d > 64 || q > 64 {
        return Err(err(
            "word".into(),
            format!(
                "need 1 <= input = output <= 64 and 1 <= state <= 64, found state {d}, input {q}, output {p}"
            ),
        ));
    }
    let index: HashMap<&str, usize> = doc
        .modules
        .iter()
        .enumerate()
        .map(|(i, m)| (m.as_str(), i))
        .collect();
    if index.len() != doc.modules.len() {
        return Err(err("modules".into(), "a module name is repeated".into()));
    }
    let module = |name: &str, at: String| {
        index
            .get(name)
            .copied()
            .ok_or_else(|| err(at, format!("unknown module {name:?}")))
    };
    let inputs = doc
        .inputs
        .iter()
        .enumerate()
        .map(|(i, m)| module(m, format!("inputs[{i}]")))
        .collect::<Result<Vec<_>, _>>()?;
    let outputs = doc
        .outputs
        .iter()
        .enumerate()
        .map(|(i, m)| module(m, format!("outputs[{i}]")))
        .collect::<Result<Vec<_>, _>>()?;
    let edges = doc
        .edges
        .iter()
        .enumerate()
        .map(|(i, [a, b])| {
            Ok((
                module(a, format!("edges[{i}][0]"))?,
                module(b, format!("edges[{i}][1]"))?,
            ))
        })
        .collect::<Result<Vec<_>, DocError>>()?;
    let edge_set: std::collections::HashSet<(usize, usize)> = edges.iter().copied().collect();
    let matrix = |rows: &[String], r: usize, c: usize, at: String| -> Result<BitMatrix, DocError> {
        let m = BitMatrix::from_row_strings(rows).map_err(|e| err(at.clone(), e.to_string()))?;
        if m.rows() != r || (r > 0 && m.cols() != c) {
            return Err(err(
                at,
                format!("expected {r}x{c}, found {}x{}", m.rows(), m.cols()),
            ));
        }
        Ok(m)
    };
    let words = |ws: &[String], len: usize, at: String| -> Result<Vec<BitVec>, DocError> {
        ws.iter()
            .enumerate()
            .map(|(i, w)| {
                let v = BitVec::parse(w).map_err(|e| err(format!("{at}[{i}]"), e.to_string()))?;
                if v.len() != len {
                    return Err(err(
                        format!("{at}[{i}]"),
                        format!("expected a word of {len} bits, found {}", v.len()),
                    ));
                }
                Ok(v)
            })
            .collect()
    };
    let mut chains = Vec::with_capacity(doc.chains.len());
    let mut tests = Vec::with_capacity(doc.chains.len());
    for (j, c) in doc.chains.iter().enumerate() {
        let at = format!("chains[{j}]");
        if c.id != j {
            return Err(err(
                format!("{at}.id"),
                format!("expected {j} (chains are numbered in order)"),
            ));
        }
        let path = c
            .path
            .iter()
            .enumerate()
            .map(|(i, m)| module(m, format!("{at}.path[{i}]")))
            .collect::<Result<Vec<_>, _>>()?;
        if path.is_empty() {
            return Err(err(format!("{at}.path"), "a path has at least one module".into()));
        }
        if !inputs.contains(&path[0]) || !outputs.contains(&path[path.len() - 1]) {
            return Err(err(
                format!("{at}.path"),
                "a path runs from an input to an output".into(),
            ));
        }
        if let Some(i) = path.windows(2).position(|w| !edge_set.contains(&(w[0], w[1]))) {
            return Err(err(
                format!("{at}.path[{}]", i + 1),
                format!("{} -> {} is not an edge", c.path[i], c.path[i + 1]),
            ));
        }
        let limit = crate::minimal::max_kalman_state_dim(q);
        if q > 1 && path.len().saturating_mul(d) > limit {
            return Err(err(
                format!("{at}.path"),
                format!(
                    "{} links with d = {d} give a state dimension of {}; with words of q = {q} bits controllability and observability are decided by Kalman rank tests, limited to a state dimension of {limit}",
                    path.len(),
                    path.len().saturating_mul(d)
                ),
            ));
        }
        let cost = crate::synth::chain_cost(path.len(), WordDims { state: d, word: q }, 0);
        if cost.faults > crate::synth::MAX_CHAIN_FAULTS || cost.bytes > crate::synth::MEMORY_BUDGET {
            return Err(err(
                format!("{at}.path"),
                format!(
                    "{} links with d = {d}, q = {q} have {} faults and need about {} MiB to verify, beyond the limits of {} faults and {} MiB",
                    path.len(),
                    cost.faults,
                    cost.bytes >> 20,
                    crate::synth::MAX_CHAIN_FAULTS,
                    crate::synth::MEMORY_BUDGET >> 20
                ),
            ));
        }
        if c.links.len() != path.len() {
            return Err(err(
                format!("{at}.links"),
                format!("expected {} links, one per path module", path.len()),
            ));
        }
        let mut links = Vec::with_capacity(path.len());
        for (i, l) in c.links.iter().enumerate() {
            let la = format!("{at}.links[{i}]");
            if module(&l.module, format!("{la}.module"))? != path[i] {
                return Err(err(
                    format!("{la}.module"),
                    format!("expected {:?}, the path's module", c.path[i]),
                ));
            }
            links.push(Link {
                module: path[i],
                f: matrix(&l.f, d, d, format!("{la}.f"))?,
                g: matrix(&l.g, d, q, format!("{la}.g"))?,
                h: matrix(&l.h, p, d, format!("{la}.h"))?,
            });
        }
        let chain = Chain { id: j, path, links };
        if let Some(k) = crate::propagate::Propagator::new(&chain).irregular_link() {
            let dim = chain.state_dim();
            if dim > crate::synth::MAX_CHAIN_STATE_DIM {
                return Err(err(
                    format!("{at}.links[{k}]"),
                    format!(
                        "the leading Markov parameter h f^t g of this link is a singular matrix, so the chain is verified by whole-chain fault simulation, which is limited to a state dimension of {} (this chain: {dim})",
                        crate::synth::MAX_CHAIN_STATE_DIM
                    ),
                ));
            }
        }
        let mut chain_tests = Vec::with_capacity(c.tests.len());
        for (t, test) in c.tests.iter().enumerate() {
            let ta = format!("{at}.tests[{t}]");
            if test.shift > chain.len() {
                return Err(err(
                    format!("{ta}.shift"),
                    format!("a shift is at most n = {}", chain.len()),
                ));
            }
            let input = words(&test.input, q, format!("{ta}.input"))?;
            let reference = words(&test.reference, p, format!("{ta}.reference"))?;
            if input.len() != reference.len() {
                return Err(err(ta, "input and reference have different lengths".into()));
            }
            chain_tests.push(Test {
                shift: test.shift,
                input,
                reference,
            });
        }
        chains.push(chain);
        tests.push(chain_tests);
    }
    // The chains are a cover: every exchange lies on some chain (else its faults are never tested).
    let mut covered = vec![false; edges.len()];
    let edge_index: HashMap<(usize, usize), usize> = edges.iter().enumerate().map(|(i, &e)| (e, i)).collect();
    for c in &chains {
        for w in c.path.windows(2) {
            if let Some(&i) = edge_index.get(&(w[0], w[1])) {
                covered[i] = true;
            }
        }
    }
    if let Some(i) = covered.iter().position(|&c| !c) {
        let missing = covered.iter().filter(|&&c| !c).count();
        return Err(err(
            format!("edges[{i}]"),
            format!(
                "{} -> {} lies on no chain ({missing} of the {} exchanges are on none): the chains must cover every exchange",
                doc.edges[i][0],
                doc.edges[i][1],
                edges.len()
            ),
        ));
    }
    if chains.is_empty() {
        return Err(err("chains".into(), "a model has at least one chain".into()));
    }
    let model = ParallelModel {
        dims: WordDims { state: d, word: q },
        modules: doc.modules.clone(),
        inputs,
        outputs,
        edges,
        chains,
        tests,
    };
    Ok((doc, model))
}
