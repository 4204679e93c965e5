//! Information graphs and parallel models: the paths, the synthesis, verification and localisation,
//! as `dyndiag paths`, `synth`, `verify` and `localise` (`crates/cli/src/commands.rs`,
//! `crates/cli/src/model.rs`), with the same documents and messages.

use std::path::PathBuf;

use dyndiag_graph::export::PathsDocument;
use dyndiag_graph::{InformationGraph, min_path_cover, min_path_cover_bounded};
use dyndiag_parallel::chain::WordDims;
use dyndiag_parallel::export::{ModelDoc, from_json, summary};
use dyndiag_parallel::localise::{localise, resolution};
use dyndiag_parallel::pipeline::{BuildError, BuildOptions, build_with_options};
use dyndiag_parallel::synth::{ParallelModel, SynthError, SynthOptions};
use dyndiag_parallel::verify::verify;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::{error, graph_file_error, to_json};

/// An information graph: the modules of the software and their exchanges (`docs/information-graph.md`).
#[pyclass(frozen, module = "dyndiag._dyndiag")]
pub struct Graph {
    graph: InformationGraph,
    file: String,
}

/// `FILE: max_length=N: …`, with the bound to use when an exchange does not fit (as `cover_error` of
/// the command line).
fn cover_error(file: &str, max_len: usize, e: &dyndiag_graph::CoverError) -> PyErr {
    let hint = match e {
        dyndiag_graph::CoverError::EdgeTooFar { shortest, .. } => {
            format!(" (use max_length={shortest} or more)")
        }
        dyndiag_graph::CoverError::TooShort { .. } => String::new(),
    };
    error(format!("{file}: max_length={max_len}: {e}{hint}"))
}

#[pymethods]
impl Graph {
    /// Read a graph file: DOT if the name ends in `.dot` or `.gv`, TOML otherwise.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let graph = dyndiag_graph::load(&path).map_err(|d| graph_file_error(py, &d))?;
        Ok(Graph {
            graph,
            file: path.display().to_string(),
        })
    }

    /// Read a graph from TOML text; `name` is the file name its errors give.
    #[staticmethod]
    #[pyo3(signature = (text, name = "graph.toml"))]
    fn from_toml(py: Python<'_>, text: &str, name: &str) -> PyResult<Self> {
        let graph = dyndiag_graph::parse_toml(name, text).map_err(|d| graph_file_error(py, &d))?;
        Ok(Graph {
            graph,
            file: name.to_string(),
        })
    }

    /// Read a graph from Graphviz DOT text (`role=input` / `role=output` node attributes).
    #[staticmethod]
    #[pyo3(signature = (text, name = "graph.dot"))]
    fn from_dot(py: Python<'_>, text: &str, name: &str) -> PyResult<Self> {
        let graph = dyndiag_graph::parse_dot_graph(name, text).map_err(|d| graph_file_error(py, &d))?;
        Ok(Graph {
            graph,
            file: name.to_string(),
        })
    }

    /// A graph from its input and output modules and its exchanges `(from, to)`.
    #[staticmethod]
    fn from_edges(
        py: Python<'_>,
        inputs: Vec<String>,
        outputs: Vec<String>,
        edges: Vec<(String, String)>,
    ) -> PyResult<Self> {
        let ins: Vec<&str> = inputs.iter().map(String::as_str).collect();
        let outs: Vec<&str> = outputs.iter().map(String::as_str).collect();
        let es: Vec<(&str, &str)> = edges.iter().map(|(a, b)| (a.as_str(), b.as_str())).collect();
        let graph = InformationGraph::new(&ins, &outs, &es).map_err(|d| graph_file_error(py, &d))?;
        Ok(Graph {
            graph,
            file: "<edges>".to_string(),
        })
    }

    /// The file the graph was read from (as given).
    #[getter]
    fn file(&self) -> &str {
        &self.file
    }

    /// The modules' names.
    #[getter]
    fn modules(&self) -> Vec<String> {
        self.graph.modules().to_vec()
    }

    /// The input modules.
    #[getter]
    fn inputs(&self) -> Vec<String> {
        let g = &self.graph;
        g.inputs().iter().map(|&m| g.name(m).to_string()).collect()
    }

    /// The output modules.
    #[getter]
    fn outputs(&self) -> Vec<String> {
        let g = &self.graph;
        g.outputs().iter().map(|&m| g.name(m).to_string()).collect()
    }

    /// The exchanges, `(from, to)`.
    #[getter]
    fn edges(&self) -> Vec<(String, String)> {
        let g = &self.graph;
        g.edges()
            .iter()
            .map(|&(a, b)| (g.name(a).to_string(), g.name(b).to_string()))
            .collect()
    }

    /// The minimum path cover (or, with `max_length`, a cover by paths of at most that many
    /// modules) as the `dyndiag.paths.v1` document of `dyndiag paths --json`, as text.
    #[pyo3(signature = (max_length = None))]
    fn paths(&self, py: Python<'_>, max_length: Option<usize>) -> PyResult<String> {
        let g = &self.graph;
        let doc = py.detach(|| match max_length {
            None => Ok(PathsDocument::new(g, &min_path_cover(g))),
            Some(n) => min_path_cover_bounded(g, n)
                .map(|c| PathsDocument::bounded(g, &c))
                .map_err(|e| (n, e)),
        });
        let doc = doc.map_err(|(n, e)| cover_error(&self.file, n, &e))?;
        to_json(&doc)
    }

    /// The parallel model over the graph's paths, with its tests and references, verified by fault
    /// simulation (as `dyndiag synth`).
    #[pyo3(signature = (link_dim = 1, word_bits = 1, seed = 1, max_length = None))]
    fn synthesize(
        &self,
        py: Python<'_>,
        link_dim: usize,
        word_bits: usize,
        seed: u64,
        max_length: Option<usize>,
    ) -> PyResult<Model> {
        let dims = WordDims {
            state: link_dim,
            word: word_bits,
        };
        let opts = BuildOptions {
            synth: SynthOptions {
                dims,
                seed,
                ..SynthOptions::default()
            },
            max_len: max_length,
        };
        let built = py.detach(|| build_with_options(&self.graph, &opts, &|_| {}));
        let file = &self.file;
        let built = built.map_err(|e| match e {
            BuildError::Cover(e) => cover_error(file, max_length.unwrap_or(0), &e),
            BuildError::Synth(SynthError::Dims { state, word }) => error(format!(
                "link_dim={state} word_bits={word}: need 1 <= word bits <= link dimension <= 64, the word bits dividing the link dimension"
            )),
            BuildError::Synth(e @ (SynthError::TooLarge { .. } | SynthError::KalmanTooLarge { .. })) => {
                let bound = if max_length.is_none() {
                    "; max_length bounds the chains' links"
                } else {
                    ""
                };
                error(format!("{file}: {e} (link_dim={}{bound})", dims.state))
            }
            BuildError::Synth(other) => error(format!("{file}: {other}")),
        })?;
        Ok(Model {
            doc: built.doc,
            model: built.model,
            file: self.file.clone(),
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "Graph(file={:?}, modules={}, exchanges={}, inputs={:?}, outputs={:?})",
            self.file,
            self.graph.module_count(),
            self.graph.edges().len(),
            self.inputs(),
            self.outputs()
        )
    }
}

/// A test whose reference is not the fault-free response: `(chain, test, period)`.
type Mismatch = (usize, usize, usize);

/// A parallel model: one chain of GF(2) links per computational path, with its tests and reference
/// responses (`docs/parallel-model.md`).
#[pyclass(frozen, module = "dyndiag._dyndiag")]
pub struct Model {
    doc: ModelDoc,
    model: ParallelModel,
    file: String,
}

impl Model {
    fn read(file: &str, text: &str) -> PyResult<Self> {
        let (doc, model) = from_json(file, text).map_err(error)?;
        Ok(Model {
            doc,
            model,
            file: file.to_string(),
        })
    }

    /// `from->to` of exchange `e`.
    fn edge(&self, e: usize) -> [String; 2] {
        let m = &self.model;
        [m.modules[m.edges[e].0].clone(), m.modules[m.edges[e].1].clone()]
    }
}

#[pymethods]
impl Model {
    /// Read a model file (`dyndiag.parallel-model.v1` JSON, as `dyndiag synth --json` writes it).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(&path).map_err(|e| error(format!("cannot read {file}: {e}")))?;
        Self::read(&file, &text)
    }

    /// Read a model from its JSON text; `name` is the file name its errors give.
    #[staticmethod]
    #[pyo3(signature = (text, name = "model.json"))]
    fn from_json(text: &str, name: &str) -> PyResult<Self> {
        Self::read(name, text)
    }

    /// The file the model was read from, or the graph's it was synthesised from.
    #[getter]
    fn file(&self) -> &str {
        &self.file
    }

    /// The number of chains.
    #[getter]
    fn chains(&self) -> usize {
        self.model.chains.len()
    }

    /// The model as the `dyndiag.parallel-model.v1` document of `dyndiag synth --json`, as text.
    fn to_json(&self) -> PyResult<String> {
        to_json(&self.doc)
    }

    /// Fault-simulate the model against its tests (as `dyndiag verify`): the summary of `dyndiag
    /// verify --json` as text, and the tests whose reference is not the fault-free response
    /// `(chain, test, period)`.
    fn verify(&self, py: Python<'_>) -> PyResult<(String, Vec<Mismatch>)> {
        let report = py.detach(|| verify(&self.model));
        let s = summary(&self.model, &report);
        Ok((to_json(&s)?, report.reference_mismatches))
    }

    /// The exchanges and modules consistent with the chains that failed their tests (as `dyndiag
    /// localise --failed`): the `dyndiag.localisation.v1` document, as text.
    fn localise(&self, failed_chains: Vec<usize>) -> PyResult<String> {
        let chains = self.model.chains.len();
        if let Some(&bad) = failed_chains.iter().find(|&&c| c >= chains) {
            return Err(error(format!(
                "failed_chains {bad}: no such chain: {} has {}",
                self.file,
                match chains {
                    0 => "no chains".to_string(),
                    1 => "one chain, 0".to_string(),
                    n => format!("{n} chains, 0 to {}", n - 1),
                }
            )));
        }
        let l = localise(&self.model, &failed_chains);
        let v = serde_json::json!({
            "format": "dyndiag.localisation.v1",
            "failed": failed_chains,
            "edges": l.edges.iter().map(|&e| self.edge(e)).collect::<Vec<_>>(),
            "modules": l.modules.iter().map(|&m| &self.model.modules[m]).collect::<Vec<_>>(),
            "partial": l.partial.iter().map(|&e| self.edge(e)).collect::<Vec<_>>(),
        });
        to_json(&v)
    }

    /// The diagnostic resolution: how many exchanges their chain signature tells apart, and the
    /// groups of exchanges it does not (largest first), as `dyndiag localise` without `--failed`.
    fn resolution<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let r = resolution(&self.model);
        let d = PyDict::new(py);
        d.set_item("edges", r.edges)?;
        d.set_item("unique", r.unique)?;
        d.set_item("largest", r.largest())?;
        d.set_item(
            "groups",
            r.groups
                .iter()
                .map(|g| g.iter().map(|&e| self.edge(e)).collect::<Vec<_>>())
                .collect::<Vec<_>>(),
        )?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Model(file={:?}, chains={}, link_dim={}, word_bits={})",
            self.file,
            self.model.chains.len(),
            self.model.dims.state,
            self.model.dims.word
        )
    }
}
