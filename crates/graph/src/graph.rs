//! The information graph: software modules and their data exchanges, with input and output roles.

use std::collections::HashMap;

use crate::diagnostic::{Diagnostic, DiagnosticKind, Diagnostics, Location};

/// Index of a module in [`InformationGraph::modules`].
pub type ModuleId = usize;
/// Index of an exchange in [`InformationGraph::edges`].
pub type EdgeId = usize;

/// A name as written in a file, with where it was written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Named {
    /// The name.
    pub name: String,
    /// Where it was written, if it came from a file.
    pub location: Option<Location>,
}

impl Named {
    /// A name with no location (graphs built in code).
    pub fn new(name: impl Into<String>) -> Self {
        Named {
            name: name.into(),
            location: None,
        }
    }
}

/// An exchange `from -> to` as written in a file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct EdgeSpec {
    /// Sending module.
    pub from: Named,
    /// Receiving module.
    pub to: Named,
    /// Where the edge as a whole was written.
    pub location: Option<Location>,
}

/// An information graph as read from a file, before validation: names, roles, exchanges and locations.
///
/// [`InformationGraph::from_spec`] turns it into a validated graph or a list of every problem.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct GraphSpec {
    /// The declared modules, if the file declares them (otherwise: the names used, in order of use).
    pub modules: Option<Vec<Named>>,
    /// Modules that receive external data (the diagnostic tool injects test words there).
    pub inputs: Vec<Named>,
    /// Modules whose results leave the system (responses are read there).
    pub outputs: Vec<Named>,
    /// The exchanges.
    pub edges: Vec<EdgeSpec>,
    /// Where the `inputs` list is (for "empty inputs" errors); `None` if absent.
    pub inputs_location: Option<Location>,
    /// Where the `outputs` list is.
    pub outputs_location: Option<Location>,
    /// A location for errors about the whole file (its start).
    pub file_location: Option<Location>,
    /// An optional title of the system.
    pub title: Option<String>,
    /// An optional description.
    pub description: Option<String>,
    /// Optional long names of modules (for reports), `(module, label)`.
    pub labels: Vec<(Named, String)>,
}

/// A validated information graph.
///
/// Invariants (checked by [`InformationGraph::from_spec`]): module names are unique; every edge joins two
/// distinct declared modules; no edge is repeated; `inputs` and `outputs` are non-empty and duplicate-free;
/// every module and every edge lies on at least one walk from an input to an output. Cycles are allowed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct InformationGraph {
    modules: Vec<String>,
    inputs: Vec<ModuleId>,
    outputs: Vec<ModuleId>,
    edges: Vec<(ModuleId, ModuleId)>,
    is_input: Vec<bool>,
    is_output: Vec<bool>,
    out_start: Vec<usize>,
    out_edges: Vec<EdgeId>,
    in_start: Vec<usize>,
    in_edges: Vec<EdgeId>,
    index: HashMap<String, ModuleId>,
    title: Option<String>,
    description: Option<String>,
    labels: Vec<Option<String>>,
}

fn quote(name: &str) -> String {
    format!("{name:?}")
}

/// `module "KF"`.
pub(crate) fn module_item(name: &str) -> String {
    format!("module {}", quote(name))
}

/// `edge ["A", "B"]`.
pub(crate) fn edge_item(a: &str, b: &str) -> String {
    format!("edge [{}, {}]", quote(a), quote(b))
}

impl InformationGraph {
    /// Validate a [`GraphSpec`] and build the graph, or return every problem found.
    ///
    /// Checks, each reported with the file location and the item: unknown module names, modules declared
    /// twice, duplicate inputs/outputs, self-loops, duplicate edges, empty `inputs` or `outputs`, modules and
    /// edges on no input→output walk. Every kind is checked whatever the others find: the walks are
    /// followed over the valid edges, with the names that are not declared taken as the modules they
    /// were meant to be (so that one unknown name does not make its neighbours look disconnected);
    /// without inputs or without outputs no walk exists and only that is reported.
    ///
    /// Complexity: O(V + E) expected time (hashing of names).
    pub fn from_spec(spec: &GraphSpec) -> Result<Self, Diagnostics> {
        let mut diags = Vec::new();
        let mut table = NameTable {
            declared: spec.modules.is_some(),
            ..NameTable::default()
        };
        if let Some(mods) = &spec.modules {
            for m in mods {
                if table.index.contains_key(&m.name) {
                    diags.push(Diagnostic {
                        kind: DiagnosticKind::DuplicateModule,
                        location: m.location.clone(),
                        item: module_item(&m.name),
                        message: "declared twice in `modules`".into(),
                    });
                } else {
                    table.insert(&m.name);
                }
            }
        }
        // Names used but not declared, in order of use: modules of the walk analysis only.
        let mut phantoms = NameTable::default();
        let mut phantom = |table: &NameTable, n: &Named| -> Option<ModuleId> {
            if n.name.is_empty() {
                return None;
            }
            Some(match table.index.get(&n.name) {
                Some(&id) => id,
                None => match phantoms.index.get(&n.name) {
                    Some(&id) => table.names.len() + id,
                    None => table.names.len() + phantoms.insert(&n.name),
                },
            })
        };
        let inputs = table.role_list(&spec.inputs, "inputs", &mut diags);
        let mut edges: Vec<(ModuleId, ModuleId)> = Vec::with_capacity(spec.edges.len());
        let mut edge_locs: Vec<Option<Location>> = Vec::with_capacity(spec.edges.len());
        // Edges with an undeclared name, kept (by name) for the walk analysis.
        let mut unresolved: Vec<(&Named, &Named)> = Vec::new();
        let mut seen: HashMap<(ModuleId, ModuleId), Option<Location>> = HashMap::new();
        for e in &spec.edges {
            let a = table.resolve(&e.from, &mut diags, "an edge");
            let b = table.resolve(&e.to, &mut diags, "an edge");
            let (Some(a), Some(b)) = (a, b) else {
                unresolved.push((&e.from, &e.to));
                continue;
            };
            let item = edge_item(&e.from.name, &e.to.name);
            if a == b {
                diags.push(Diagnostic {
                    kind: DiagnosticKind::SelfLoop,
                    location: e.location.clone(),
                    item,
                    message: "a module cannot exchange data with itself (self-loop)".into(),
                });
                continue;
            }
            if let Some(first) = seen.get(&(a, b)) {
                let at = first
                    .as_ref()
                    .map(|l| format!(" (first given at line {})", l.line))
                    .unwrap_or_default();
                diags.push(Diagnostic {
                    kind: DiagnosticKind::DuplicateEdge,
                    location: e.location.clone(),
                    item,
                    message: format!("duplicate edge{at}"),
                });
                continue;
            }
            seen.insert((a, b), e.location.clone());
            edges.push((a, b));
            edge_locs.push(e.location.clone());
        }
        let outputs = table.role_list(&spec.outputs, "outputs", &mut diags);
        // The role names that are not declared, for the walk analysis.
        let role_phantoms =
            |list: &[Named],
             ids: &[ModuleId],
             table: &NameTable,
             phantom: &mut dyn FnMut(&NameTable, &Named) -> Option<ModuleId>| {
                let mut all = ids.to_vec();
                for n in list.iter().filter(|n| !table.index.contains_key(&n.name)) {
                    if let Some(id) = phantom(table, n) {
                        if !all.contains(&id) {
                            all.push(id);
                        }
                    }
                }
                all
            };
        let walk_inputs = role_phantoms(&spec.inputs, &inputs, &table, &mut phantom);
        let walk_outputs = role_phantoms(&spec.outputs, &outputs, &table, &mut phantom);
        let walk_extra: Vec<(ModuleId, ModuleId)> = unresolved
            .iter()
            .filter_map(|(a, b)| Some((phantom(&table, a)?, phantom(&table, b)?)))
            .filter(|(a, b)| a != b)
            .collect();
        let NameTable { names, index, .. } = table;
        let mut labels = Vec::new();
        for (m, text) in &spec.labels {
            match index.get(&m.name) {
                Some(&id) => labels.push((id, text.clone())),
                None => diags.push(Diagnostic {
                    kind: DiagnosticKind::UnknownModule,
                    location: m.location.clone(),
                    item: module_item(&m.name),
                    message: "`labels` names a module that is not in the graph".into(),
                }),
            }
        }
        let whole = |l: &Option<Location>| l.clone().or_else(|| spec.file_location.clone());
        if spec.inputs.is_empty() {
            diags.push(Diagnostic {
                kind: DiagnosticKind::NoInputs,
                location: whole(&spec.inputs_location),
                item: "key `inputs`".into(),
                message:
                    "no input modules: the diagnostic tool needs at least one module to inject tests into"
                        .into(),
            });
        }
        if spec.outputs.is_empty() {
            diags.push(Diagnostic {
                kind: DiagnosticKind::NoOutputs,
                location: whole(&spec.outputs_location),
                item: "key `outputs`".into(),
                message:
                    "no output modules: the diagnostic tool needs at least one module to read responses from"
                        .into(),
            });
        }
        let module_locs: Vec<Option<Location>> = {
            let mut locs = vec![None; names.len()];
            if let Some(mods) = &spec.modules {
                for m in mods {
                    if let Some(&id) = index.get(&m.name) {
                        if locs[id].is_none() {
                            locs[id] = m.location.clone();
                        }
                    }
                }
            }
            let used = spec
                .edges
                .iter()
                .flat_map(|e| [&e.from, &e.to])
                .chain(spec.inputs.iter())
                .chain(spec.outputs.iter());
            for n in used {
                if let Some(&id) = index.get(&n.name) {
                    if locs[id].is_none() {
                        locs[id] = n.location.clone();
                    }
                }
            }
            locs
        };
        if !walk_inputs.is_empty() && !walk_outputs.is_empty() {
            // The walks: over the valid edges (and those with undeclared names, as meant).
            let mut all_names = names.clone();
            all_names.extend(phantoms.names.iter().cloned());
            let mut all_edges = edges.clone();
            all_edges.extend(walk_extra.iter().copied());
            let walks = Self::assemble(all_names, walk_inputs, walk_outputs, all_edges, HashMap::new());
            diags.extend(walk_problems(
                &walks,
                names.len(),
                edges.len(),
                &module_locs,
                &edge_locs,
            ));
        }
        if !diags.is_empty() {
            return Err(sorted(diags));
        }
        let mut g = Self::assemble(names, inputs, outputs, edges, index);
        g.title = spec.title.clone();
        g.description = spec.description.clone();
        for (id, text) in labels {
            g.labels[id] = Some(text);
        }
        Ok(g)
    }

    /// Build and validate a graph from names (no file locations).
    ///
    /// ```
    /// use dyndiag_graph::InformationGraph;
    /// let g = InformationGraph::new(&["GNSS", "LOG"], &["DSP"], &[("GNSS", "KF"), ("LOG", "KF"), ("KF", "DSP")]).unwrap();
    /// assert_eq!(g.modules(), ["GNSS", "LOG", "KF", "DSP"]);
    /// ```
    pub fn new(inputs: &[&str], outputs: &[&str], edges: &[(&str, &str)]) -> Result<Self, Diagnostics> {
        let spec = GraphSpec {
            inputs: inputs.iter().map(|&n| Named::new(n)).collect(),
            outputs: outputs.iter().map(|&n| Named::new(n)).collect(),
            edges: edges
                .iter()
                .map(|&(a, b)| EdgeSpec {
                    from: Named::new(a),
                    to: Named::new(b),
                    location: None,
                })
                .collect(),
            ..GraphSpec::default()
        };
        Self::from_spec(&spec)
    }

    /// Build and validate a graph from module indices `0..names.len()` (for generated graphs).
    ///
    /// Complexity: O(V + E).
    pub fn from_indices(
        names: Vec<String>,
        inputs: Vec<ModuleId>,
        outputs: Vec<ModuleId>,
        edges: Vec<(ModuleId, ModuleId)>,
    ) -> Result<Self, Diagnostics> {
        // An index out of range becomes the name `#i`, which the general path reports as unknown.
        let named = |i: usize| Named::new(names.get(i).cloned().unwrap_or_else(|| format!("#{i}")));
        let spec = GraphSpec {
            modules: Some(names.iter().map(|s| Named::new(s.clone())).collect()),
            inputs: inputs.iter().map(|&i| named(i)).collect(),
            outputs: outputs.iter().map(|&i| named(i)).collect(),
            edges: edges
                .iter()
                .map(|&(a, b)| EdgeSpec {
                    from: named(a),
                    to: named(b),
                    location: None,
                })
                .collect(),
            ..GraphSpec::default()
        };
        Self::from_spec(&spec)
    }

    fn assemble(
        modules: Vec<String>,
        inputs: Vec<ModuleId>,
        outputs: Vec<ModuleId>,
        edges: Vec<(ModuleId, ModuleId)>,
        index: HashMap<String, ModuleId>,
    ) -> Self {
        let n = modules.len();
        let mut is_input = vec![false; n];
        let mut is_output = vec![false; n];
        inputs.iter().for_each(|&i| is_input[i] = true);
        outputs.iter().for_each(|&i| is_output[i] = true);
        let (out_start, out_edges) = csr(n, edges.iter().map(|&(a, _)| a));
        let (in_start, in_edges) = csr(n, edges.iter().map(|&(_, b)| b));
        InformationGraph {
            modules,
            inputs,
            outputs,
            edges,
            is_input,
            is_output,
            out_start,
            out_edges,
            in_start,
            in_edges,
            index,
            title: None,
            description: None,
            labels: vec![None; n],
        }
    }

    /// Module names, indexed by [`ModuleId`].
    pub fn modules(&self) -> &[String] {
        &self.modules
    }
    /// Number of modules.
    pub fn module_count(&self) -> usize {
        self.modules.len()
    }
    /// Input modules, in file order.
    pub fn inputs(&self) -> &[ModuleId] {
        &self.inputs
    }
    /// Output modules, in file order.
    pub fn outputs(&self) -> &[ModuleId] {
        &self.outputs
    }
    /// Exchanges `(from, to)`, indexed by [`EdgeId`], in file order.
    pub fn edges(&self) -> &[(ModuleId, ModuleId)] {
        &self.edges
    }
    /// Whether module `m` is an input.
    pub fn is_input(&self, m: ModuleId) -> bool {
        self.is_input[m]
    }
    /// Whether module `m` is an output.
    pub fn is_output(&self, m: ModuleId) -> bool {
        self.is_output[m]
    }
    /// The id of a module by name.
    pub fn module_id(&self, name: &str) -> Option<ModuleId> {
        self.index.get(name).copied()
    }
    /// The system's title, if the file gives one.
    pub fn title(&self) -> Option<&str> {
        self.title.as_deref()
    }
    /// The system's description, if the file gives one.
    pub fn description(&self) -> Option<&str> {
        self.description.as_deref()
    }
    /// The long name of module `m`, if the file gives one.
    pub fn label(&self, m: ModuleId) -> Option<&str> {
        self.labels[m].as_deref()
    }
    /// The name of module `m`.
    pub fn name(&self, m: ModuleId) -> &str {
        &self.modules[m]
    }
    /// The id of exchange `a -> b`, if it exists. O(out-degree of a).
    pub fn edge_id(&self, a: ModuleId, b: ModuleId) -> Option<EdgeId> {
        self.out_edges(a).iter().copied().find(|&e| self.edges[e].1 == b)
    }
    /// Exchanges leaving module `m` (edge ids).
    pub fn out_edges(&self, m: ModuleId) -> &[EdgeId] {
        &self.out_edges[self.out_start[m]..self.out_start[m + 1]]
    }
    /// Exchanges entering module `m` (edge ids).
    pub fn in_edges(&self, m: ModuleId) -> &[EdgeId] {
        &self.in_edges[self.in_start[m]..self.in_start[m + 1]]
    }

    /// Modules reachable from some input (inputs included). O(V + E).
    pub fn reachable_from_inputs(&self) -> Vec<bool> {
        self.search(&self.inputs, |g, m| g.out_edges(m), |g, e| g.edges[e].1)
    }
    /// Modules from which some output is reachable (outputs included). O(V + E).
    pub fn coreachable_to_outputs(&self) -> Vec<bool> {
        self.search(&self.outputs, |g, m| g.in_edges(m), |g, e| g.edges[e].0)
    }

    fn search(
        &self,
        start: &[ModuleId],
        next: impl Fn(&Self, ModuleId) -> &[EdgeId],
        other: impl Fn(&Self, EdgeId) -> ModuleId,
    ) -> Vec<bool> {
        let mut seen = vec![false; self.modules.len()];
        let mut stack: Vec<ModuleId> = start.to_vec();
        start.iter().for_each(|&s| seen[s] = true);
        while let Some(m) = stack.pop() {
            for &e in next(self, m) {
                let o = other(self, e);
                if !seen[o] {
                    seen[o] = true;
                    stack.push(o);
                }
            }
        }
        seen
    }

    /// Whether `walk` is a computational path of this graph: starts at an input, ends at an output, and
    /// every consecutive pair is an exchange. O(length · max out-degree).
    pub fn is_walk(&self, walk: &[ModuleId]) -> bool {
        match (walk.first(), walk.last()) {
            (Some(&a), Some(&b)) if self.is_input(a) && self.is_output(b) => {
                walk.windows(2).all(|w| self.edge_id(w[0], w[1]).is_some())
            }
            _ => false,
        }
    }
}

/// Problems in file order (stable: problems without a location keep their order, first).
/// The modules `0..modules` and edges `0..edges` of `g` that lie on no input→output walk.
fn walk_problems(
    g: &InformationGraph,
    modules: usize,
    edges: usize,
    module_locs: &[Option<Location>],
    edge_locs: &[Option<Location>],
) -> Vec<Diagnostic> {
    let fwd = g.reachable_from_inputs();
    let bwd = g.coreachable_to_outputs();
    let mut diags = Vec::new();
    for (m, name) in g.modules.iter().enumerate().take(modules) {
        let why = match (fwd[m], bwd[m]) {
            (true, true) => continue,
            (false, true) => "is not reachable from any input",
            (true, false) => "reaches no output",
            (false, false) => "is not reachable from any input and reaches no output",
        };
        diags.push(Diagnostic {
            kind: DiagnosticKind::ModuleOffWalks,
            location: module_locs.get(m).cloned().flatten(),
            item: module_item(name),
            message: format!("lies on no input→output walk: it {why}"),
        });
    }
    for (e, &(a, b)) in g.edges.iter().enumerate().take(edges) {
        if fwd[a] && bwd[b] {
            continue;
        }
        let why = if !fwd[a] {
            format!("{} is not reachable from any input", quote(&g.modules[a]))
        } else {
            format!("{} reaches no output", quote(&g.modules[b]))
        };
        diags.push(Diagnostic {
            kind: DiagnosticKind::EdgeOffWalks,
            location: edge_locs.get(e).cloned().flatten(),
            item: edge_item(&g.modules[a], &g.modules[b]),
            message: format!("lies on no input→output walk: {why}"),
        });
    }
    diags
}

fn sorted(mut diags: Vec<Diagnostic>) -> Diagnostics {
    diags.sort_by_key(|d| d.location.as_ref().map(|l| (l.line, l.column)));
    Diagnostics(diags)
}

/// Module names met so far while reading a [`GraphSpec`].
#[derive(Default)]
struct NameTable {
    names: Vec<String>,
    index: HashMap<String, ModuleId>,
    /// Whether the file declares `modules` (then other names are unknown, not new).
    declared: bool,
}

impl NameTable {
    fn insert(&mut self, name: &str) -> ModuleId {
        let id = self.names.len();
        self.index.insert(name.to_string(), id);
        self.names.push(name.to_string());
        id
    }

    /// The id of a name used in `what`, adding it if modules are not declared; reports unknown names.
    fn resolve(&mut self, n: &Named, diags: &mut Vec<Diagnostic>, what: &str) -> Option<ModuleId> {
        if let Some(&id) = self.index.get(&n.name) {
            return Some(id);
        }
        let message = if self.declared {
            format!("{what} names a module that is not in `modules`")
        } else if n.name.is_empty() {
            "module names cannot be empty".to_string()
        } else {
            return Some(self.insert(&n.name));
        };
        diags.push(Diagnostic {
            kind: if self.declared {
                DiagnosticKind::UnknownModule
            } else {
                DiagnosticKind::InvalidValue
            },
            location: n.location.clone(),
            item: module_item(&n.name),
            message,
        });
        None
    }

    /// Resolve a role list (`inputs` / `outputs`), reporting names listed twice. O(list) expected.
    fn role_list(&mut self, list: &[Named], role: &str, diags: &mut Vec<Diagnostic>) -> Vec<ModuleId> {
        let mut ids = Vec::new();
        let mut seen = std::collections::HashSet::with_capacity(list.len());
        let context = format!("`{role}`");
        for n in list {
            if let Some(id) = self.resolve(n, diags, &context) {
                if !seen.insert(id) {
                    diags.push(Diagnostic {
                        kind: DiagnosticKind::DuplicateModule,
                        location: n.location.clone(),
                        item: module_item(&n.name),
                        message: format!("listed twice in `{role}`"),
                    });
                } else {
                    ids.push(id);
                }
            }
        }
        ids
    }
}

/// Compressed adjacency: `start[v]..start[v+1]` indexes the edge ids keyed by `v`. O(V + E).
fn csr(n: usize, keys: impl Iterator<Item = usize> + Clone) -> (Vec<usize>, Vec<EdgeId>) {
    let mut start = vec![0usize; n + 1];
    for k in keys.clone() {
        start[k + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut list = vec![0; start[n]];
    for (e, k) in keys.enumerate() {
        list[fill[k]] = e;
        fill[k] += 1;
    }
    (start, list)
}
