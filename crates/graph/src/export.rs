//! Machine-readable output of path covers (`dyndiag.paths.v1`).

use serde::Serialize;

use crate::bounded::BoundedCover;
use crate::cover::PathCover;
use crate::graph::{EdgeId, InformationGraph, ModuleId};

/// The `dyndiag.paths.v1` document: the graph and its minimum edge-covering paths.
///
/// `lower_bound` is the size of the certificate (edges no two of which lie on one walk), equal to the
/// number of paths; `certificate` lists those edges (an extra field).
///
/// Under a length bound ([`PathsDocument::bounded`]) the document also has `max_length`,
/// `proved_minimum`, and, when the unbounded minimum cover does not fit the bound, `slot_bound` and
/// `traversal_bound`; `lower_bound` is then the bound proved for covers within `max_length` (at most
/// the number of paths) and `certificate` still that of the unbounded minimum. Without a bound these
/// fields are absent and the document is as before.
#[derive(Clone, Debug, Serialize, serde::Deserialize, PartialEq, Eq)]
pub struct PathsDocument {
    /// Always `"dyndiag.paths.v1"`.
    pub format: String,
    /// Module names.
    pub modules: Vec<String>,
    /// Input modules.
    pub inputs: Vec<String>,
    /// Output modules.
    pub outputs: Vec<String>,
    /// Exchanges `[from, to]`.
    pub edges: Vec<[String; 2]>,
    /// Computational paths, as module names.
    pub paths: Vec<Vec<String>>,
    /// Proven lower bound on the number of paths of any cover.
    pub lower_bound: usize,
    /// The edges that prove the lower bound (under a length bound: the unbounded minimum, which is
    /// one of the bounds `lower_bound` is the largest of).
    pub certificate: Vec<[String; 2]>,
    /// The walk-length bound: most modules a path may have (absent: no bound).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_length: Option<usize>,
    /// Under a length bound: whether the number of paths equals `lower_bound` (so is minimum).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub proved_minimum: Option<bool>,
    /// Under a length bound the unbounded cover does not meet: the slot bound (edge positions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub slot_bound: Option<usize>,
    /// Under a length bound the unbounded cover does not meet: the traversal bound (minimum-cost flow).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub traversal_bound: Option<usize>,
}

/// The format tag of [`PathsDocument`].
pub const PATHS_FORMAT: &str = "dyndiag.paths.v1";

impl PathsDocument {
    /// Describe `cover` of graph `g`. O(V + E + total path length).
    pub fn new(g: &InformationGraph, cover: &PathCover) -> Self {
        Self::describe(g, &cover.paths, &cover.certificate, cover.lower_bound())
    }

    /// Describe `cover`, a cover of `g` by paths of at most `cover.max_len` modules.
    /// O(V + E + total path length).
    pub fn bounded(g: &InformationGraph, cover: &BoundedCover) -> Self {
        PathsDocument {
            max_length: Some(cover.max_len),
            proved_minimum: Some(cover.proved_minimum),
            slot_bound: cover.slot_bound,
            traversal_bound: cover.traversal_bound,
            ..Self::describe(g, &cover.paths, &cover.certificate, cover.lower_bound)
        }
    }

    fn describe(
        g: &InformationGraph,
        paths: &[Vec<ModuleId>],
        certificate: &[EdgeId],
        lower_bound: usize,
    ) -> Self {
        let name = |m: usize| g.name(m).to_string();
        let edge = |e: usize| {
            let (a, b) = g.edges()[e];
            [name(a), name(b)]
        };
        PathsDocument {
            format: PATHS_FORMAT.to_string(),
            modules: g.modules().to_vec(),
            inputs: g.inputs().iter().map(|&m| name(m)).collect(),
            outputs: g.outputs().iter().map(|&m| name(m)).collect(),
            edges: (0..g.edges().len()).map(edge).collect(),
            paths: paths
                .iter()
                .map(|p| p.iter().map(|&m| name(m)).collect())
                .collect(),
            lower_bound,
            certificate: certificate.iter().map(|&e| edge(e)).collect(),
            max_length: None,
            proved_minimum: None,
            slot_bound: None,
            traversal_bound: None,
        }
    }
}
