//! Minimum sets of computational paths that cover every exchange of an information graph.

use std::collections::VecDeque;

use crate::flow::{INF, NetworkBuilder};
use crate::graph::{EdgeId, InformationGraph, ModuleId};
use crate::scc::strongly_connected_components;

/// A set of input→output walks that together traverse every edge, with a certificate of minimality.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PathCover {
    /// The computational paths, each a walk of module ids from an input to an output.
    pub paths: Vec<Vec<ModuleId>>,
    /// Edges no two of which lie on one input→output walk, as many as there are paths: no cover can
    /// have fewer paths than this set has edges, so the cover is minimum.
    pub certificate: Vec<EdgeId>,
}

impl PathCover {
    /// The lower bound the certificate proves (its size); equal to `paths.len()`.
    pub fn lower_bound(&self) -> usize {
        self.certificate.len()
    }

    /// Length (in modules) of the shortest and the longest path; `None` for an empty cover.
    pub fn length_range(&self) -> Option<(usize, usize)> {
        let min = self.paths.iter().map(Vec::len).min()?;
        let max = self.paths.iter().map(Vec::len).max()?;
        Some((min, max))
    }

    /// Check that every path is a walk from an input to an output and that every edge is traversed.
    /// Returns a description of the first violation. O(total path length · max out-degree + E).
    pub fn check(&self, g: &InformationGraph) -> Result<(), String> {
        check_walks(g, &self.paths)
    }
}

/// Check that every path is a walk from an input to an output and that every edge is traversed.
/// O(total path length · max out-degree + E).
pub(crate) fn check_walks(g: &InformationGraph, paths: &[Vec<ModuleId>]) -> Result<(), String> {
    let mut covered = vec![false; g.edges().len()];
    for (i, p) in paths.iter().enumerate() {
        if !g.is_walk(p) {
            return Err(format!("path {i} is not an input→output walk"));
        }
        for w in p.windows(2) {
            if let Some(e) = g.edge_id(w[0], w[1]) {
                covered[e] = true;
            }
        }
    }
    match covered.iter().position(|c| !c) {
        Some(e) => {
            let (a, b) = g.edges()[e];
            Err(format!("edge {} -> {} is not covered", g.name(a), g.name(b)))
        }
        None => Ok(()),
    }
}

#[derive(Clone, Copy, Debug)]
enum Arc {
    /// Super-source into component `c`.
    Source(usize),
    /// Component `c` into the super-sink.
    Sink,
    /// Through component `c` (`lb = 1` when it has internal edges).
    Through(usize),
    /// An edge between two components.
    Edge(EdgeId),
}

/// A minimum set of computational paths covering every edge of `g`, with a certificate of minimality.
///
/// A computational path is a walk `m_1 … m_n`: `m_1` an input, `m_n` an output, consecutive modules joined
/// by an edge; a walk may visit a module more than once when the graph has cycles.
///
/// # Method
/// Strongly connected components are contracted (one walk that enters a component can traverse all its
/// internal edges before it leaves). In the condensation every component with internal edges becomes an
/// `entry → exit` arc with lower bound 1, every edge between components an arc with lower bound 1; a
/// super-source feeds the components holding inputs and the components holding outputs feed a
/// super-sink; upper bounds are infinite. The minimum flow with these lower bounds is the minimum number
/// of walks. A feasible flow is built greedily in topological order, then reduced exactly by a maximum
/// flow from sink to source in the residual network (Dinic). The sink side of the final residual cut
/// gives the certificate: the lower-bounded arcs entering it carry exactly their lower bound and no walk
/// crosses the cut twice (no arc leaves the sink side), so no two of them lie on one walk — max-flow /
/// min-cut duality, a Dilworth-type theorem for edges. The flow is decomposed into paths and each
/// expanded into a module walk. The internal edges of a component are shared among the walks through it
/// (each edge to the walk whose estimated length grows least), so that feedback loops do not make one
/// walk very long; each walk traverses its share greedily, nearest edge first.
///
/// # Returns
/// The paths (as many as the certificate has edges) and the certificate. A graph without edges gives an
/// empty cover.
///
/// # Guarantees
/// The number of paths is the minimum over all edge-covering sets of input→output walks (exact, also
/// with cycles). The *lengths* of walks through non-trivial components are kept short by a heuristic,
/// not minimised.
///
/// # Complexity
/// SCCs and network O(V + E); greedy start O(V + E + shortfalls · depth). The reduction is Dinic's
/// algorithm, O(V² E) in the worst case; measured on layered graphs (`BENCHMARKS.md`) it grows like
/// E^1.5–E^1.8 (1.9 s for 10⁵ modules). The decomposition is O(V + E + total path length). Expanding a
/// component with `v_c` modules, `e_c` internal edges and `k_c` walks through it costs
/// O(v_c · (v_c + e_c) + e_c · k_c) to share its edges (components up to 512 modules; larger ones give all
/// edges to their first walk) and O((e_c + k_c) · (v_c + e_c)) to expand. Memory O(V + E + total path
/// length).
///
/// # Example
/// ```
/// use dyndiag_graph::{InformationGraph, min_path_cover};
/// let g = InformationGraph::new(&["GNSS", "LOG"], &["DSP"],
///     &[("GNSS", "KF"), ("LOG", "KF"), ("KF", "DSP")]).unwrap();
/// let cover = min_path_cover(&g);
/// assert_eq!(cover.paths.len(), 2);
/// assert_eq!(cover.lower_bound(), 2);
/// assert!(cover.check(&g).is_ok());
/// ```
///
/// # Reference
/// L. R. Ford, D. R. Fulkerson, *Flows in Networks*, 1962 (minimum flow with lower bounds, Dilworth's
/// theorem); E. A. Dinic, "Algorithm for solution of a problem of maximum flow", Soviet Math. Doklady 11,
/// 1970; the two-stage synthesis of the parallel model in Gruzlikov & Kolesov, NTV ITMO 21(5), 2021.
pub fn min_path_cover(g: &InformationGraph) -> PathCover {
    if g.edges().is_empty() {
        return PathCover {
            paths: Vec::new(),
            certificate: Vec::new(),
        };
    }
    let comps = strongly_connected_components(g);
    let comp = &comps.component;
    let nc = comps.count;
    let mut internal: Vec<Vec<EdgeId>> = vec![Vec::new(); nc];
    for (e, &(a, b)) in g.edges().iter().enumerate() {
        if comp[a] == comp[b] {
            internal[comp[a]].push(e);
        }
    }
    let mut first_input: Vec<Option<ModuleId>> = vec![None; nc];
    for &i in g.inputs() {
        first_input[comp[i]].get_or_insert(i);
    }
    let mut first_output: Vec<Option<ModuleId>> = vec![None; nc];
    for &o in g.outputs() {
        first_output[comp[o]].get_or_insert(o);
    }

    // Network nodes: 0 = S, 1 = T; a component with internal edges has an entry node and an exit node
    // joined by a `Through` arc of lower bound 1; any other component is a single node.
    const S: usize = 0;
    const T: usize = 1;
    let mut cin = vec![0usize; nc];
    let mut cout = vec![0usize; nc];
    let mut nodes = 2;
    for c in 0..nc {
        cin[c] = nodes;
        nodes += usize::from(!internal[c].is_empty());
        cout[c] = nodes;
        nodes += 1;
    }
    let mut arcs: Vec<(usize, usize, i64, Arc)> = Vec::with_capacity(g.edges().len() + 3 * nc);
    for c in 0..nc {
        if first_input[c].is_some() {
            arcs.push((S, cin[c], 0, Arc::Source(c)));
        }
        if !internal[c].is_empty() {
            arcs.push((cin[c], cout[c], 1, Arc::Through(c)));
        }
        if first_output[c].is_some() {
            arcs.push((cout[c], T, 0, Arc::Sink));
        }
    }
    for (e, &(a, b)) in g.edges().iter().enumerate() {
        if comp[a] != comp[b] {
            arcs.push((cout[comp[a]], cin[comp[b]], 1, Arc::Edge(e)));
        }
    }

    // Topological order of the network: Tarjan numbers components in reverse topological order.
    let mut order = Vec::with_capacity(nodes);
    order.push(S);
    for c in (0..nc).rev() {
        order.push(cin[c]);
        if cout[c] != cin[c] {
            order.push(cout[c]);
        }
    }
    let flow0 = greedy_flow(nodes, S, T, &arcs, &order);
    let mut net = NetworkBuilder::new(nodes);
    for (i, &(u, v, lb, _)) in arcs.iter().enumerate() {
        // Arc 2i: v -> u, the room to reduce the flow; its partner u -> v can always increase it.
        net.add_pair(v, u, flow0[i] - lb, INF);
    }
    let mut net = net.finish();
    net.max_flow(T, S);
    let flow: Vec<i64> = arcs
        .iter()
        .enumerate()
        .map(|(i, &(_, _, lb, _))| lb + net.capacity(2 * i))
        .collect();

    // Certificate: demand arcs from the source side into the sink side of the final residual cut.
    let sink_side = net.reachable(T);
    let certificate: Vec<EdgeId> = arcs
        .iter()
        .filter(|&&(u, v, lb, _)| lb > 0 && !sink_side[u] && sink_side[v])
        .map(|&(_, _, _, kind)| match kind {
            Arc::Edge(e) => e,
            Arc::Through(c) => internal[c][0],
            Arc::Source(_) | Arc::Sink => unreachable!("source and sink arcs have no lower bound"),
        })
        .collect();

    // Decompose the flow into S -> T arc sequences.
    let mut out_arcs: Vec<Vec<usize>> = vec![Vec::new(); nodes];
    for (i, &(u, ..)) in arcs.iter().enumerate() {
        out_arcs[u].push(i);
    }
    let mut left = flow;
    let mut ptr = vec![0usize; nodes];
    let mut seqs: Vec<Vec<usize>> = Vec::new();
    loop {
        let mut seq = Vec::new();
        let mut u = S;
        while u != T {
            while ptr[u] < out_arcs[u].len() && left[out_arcs[u][ptr[u]]] == 0 {
                ptr[u] += 1;
            }
            let Some(&a) = out_arcs[u].get(ptr[u]) else { break };
            left[a] -= 1;
            seq.push(a);
            u = arcs[a].1;
        }
        if seq.is_empty() {
            break;
        }
        debug_assert_eq!(u, T, "flow conservation");
        seqs.push(seq);
    }

    // Where each walk enters and leaves each non-trivial component it passes through.
    let mut visits: Vec<Vec<Visit>> = vec![Vec::new(); nc];
    for (w, seq) in seqs.iter().enumerate() {
        let mut cur = None;
        for (k, &a) in seq.iter().enumerate() {
            match arcs[a].3 {
                Arc::Source(c) => cur = first_input[c],
                Arc::Edge(e) => cur = Some(g.edges()[e].1),
                Arc::Through(c) => {
                    let exit = match seq.get(k + 1).map(|&n| arcs[n].3) {
                        Some(Arc::Edge(e)) => g.edges()[e].0,
                        Some(Arc::Sink) => first_output[c].expect("sink arcs leave components with outputs"),
                        _ => unreachable!("a component is left by an edge or towards the sink"),
                    };
                    let entry = cur.expect("a walk enters a component from the source or an edge");
                    visits[c].push(Visit {
                        walk: w,
                        step: k,
                        entry,
                        exit,
                        edges: Vec::new(),
                    });
                    cur = Some(exit);
                }
                Arc::Sink => {}
            }
        }
    }
    let mut ctx = Expand::new(g, comp);
    for c in 0..nc {
        if !internal[c].is_empty() {
            ctx.share_internal_edges(c, &internal[c], &mut visits[c]);
        }
    }
    let mut visit_of: std::collections::HashMap<(usize, usize), (usize, usize)> = Default::default();
    for (c, vs) in visits.iter().enumerate() {
        for (i, v) in vs.iter().enumerate() {
            visit_of.insert((v.walk, v.step), (c, i));
        }
    }

    // Expand each arc sequence into a module walk.
    let mut paths = Vec::with_capacity(seqs.len());
    for (w, seq) in seqs.iter().enumerate() {
        let mut walk: Vec<ModuleId> = Vec::new();
        for (k, &a) in seq.iter().enumerate() {
            match arcs[a].3 {
                Arc::Source(c) => walk.extend(first_input[c]),
                Arc::Edge(e) => walk.push(g.edges()[e].1),
                Arc::Through(_) => {
                    let (c, i) = visit_of[&(w, k)];
                    let v = &visits[c][i];
                    walk.extend(ctx.covering_walk(c, &v.edges, v.entry, v.exit));
                }
                Arc::Sink => {}
            }
        }
        paths.push(walk);
    }
    debug_assert_eq!(paths.len(), certificate.len(), "min-flow / min-cut duality");
    PathCover { paths, certificate }
}

/// A feasible flow built greedily in topological order, close to the minimum so that the exact
/// reduction that follows has little left to do.
///
/// Each node, once all its in-arcs are settled, gives every out-arc its lower bound; walks left over go
/// to the sink if the node may end walks, otherwise to the out-arc whose head is furthest from having its
/// own demands met; a shortfall is drawn from the source along a breadth-first tree (which only adds
/// flow to arcs of nodes already settled, keeping them balanced). O(V + E + shortfalls · depth).
fn greedy_flow(
    nodes: usize,
    s: usize,
    t: usize,
    arcs: &[(usize, usize, i64, Arc)],
    order: &[usize],
) -> Vec<i64> {
    let mut out: Vec<Vec<usize>> = vec![Vec::new(); nodes];
    for (i, &(u, ..)) in arcs.iter().enumerate() {
        out[u].push(i);
    }
    // Breadth-first tree from the source.
    let mut via: Vec<Option<usize>> = vec![None; nodes];
    let mut seen = vec![false; nodes];
    seen[s] = true;
    let mut q = VecDeque::from([s]);
    while let Some(x) = q.pop_front() {
        for &i in &out[x] {
            let y = arcs[i].1;
            if !seen[y] {
                seen[y] = true;
                via[y] = Some(i);
                q.push_back(y);
            }
        }
    }
    let demand: Vec<i64> = out.iter().map(|o| o.iter().map(|&i| arcs[i].2).sum()).collect();
    let mut inflow = vec![0i64; nodes];
    let mut flow = vec![0i64; arcs.len()];
    for &u in order {
        if u == s {
            continue;
        }
        let need = demand[u];
        if inflow[u] < need {
            let d = need - inflow[u];
            let mut x = u;
            while x != s {
                let i = via[x].expect("every node is reachable from the source in a validated graph");
                flow[i] += d;
                x = arcs[i].0;
            }
            inflow[u] = need;
        }
        let mut spare = inflow[u] - need;
        for &i in &out[u] {
            flow[i] += arcs[i].2;
            inflow[arcs[i].1] += arcs[i].2;
        }
        if spare > 0 {
            if let Some(&i) = out[u].iter().find(|&&i| arcs[i].1 == t) {
                flow[i] += spare;
                spare = 0;
            }
        }
        while spare > 0 {
            // The out-arc whose head still lacks the most.
            let i = *out[u]
                .iter()
                .max_by_key(|&&i| demand[arcs[i].1] - inflow[arcs[i].1])
                .expect("a node that is not the sink has an out-arc");
            let lack = (demand[arcs[i].1] - inflow[arcs[i].1]).max(1).min(spare);
            flow[i] += lack;
            inflow[arcs[i].1] += lack;
            spare -= lack;
        }
    }
    flow
}

/// One passage of a walk through a non-trivial component.
#[derive(Clone, Debug)]
struct Visit {
    walk: usize,
    step: usize,
    entry: ModuleId,
    exit: ModuleId,
    /// Internal edges this passage must traverse.
    edges: Vec<EdgeId>,
}

/// Components up to this many modules share their internal edges among all walks through them (using
/// all-pairs distances, O(v_c · (v_c + e_c))); larger ones let the first walk traverse them all.
const SHARE_LIMIT: usize = 512;

/// Scratch space for expanding walks inside strongly connected components.
struct Expand<'g> {
    g: &'g InformationGraph,
    comp: &'g [usize],
    prev: Vec<Option<EdgeId>>,
    stamp: Vec<u32>,
    epoch: u32,
    /// Internal edges traversed by some walk so far.
    covered: Vec<bool>,
    /// Internal edges the passage being expanded still has to traverse.
    wanted: Vec<bool>,
    /// Per module: how many wanted edges leave it.
    pending: Vec<u32>,
}

impl<'g> Expand<'g> {
    fn new(g: &'g InformationGraph, comp: &'g [usize]) -> Self {
        Expand {
            g,
            comp,
            prev: vec![None; g.module_count()],
            stamp: vec![0; g.module_count()],
            epoch: 0,
            covered: vec![false; g.edges().len()],
            wanted: vec![false; g.edges().len()],
            pending: vec![0; g.module_count()],
        }
    }

    /// Breadth-first search inside component `c` from `from` to the nearest module satisfying `goal`;
    /// returns the edges of the way there (empty if `from` satisfies it). O(v_c + e_c).
    fn bfs(&mut self, c: usize, from: ModuleId, goal: impl Fn(ModuleId) -> bool) -> Vec<EdgeId> {
        if goal(from) {
            return Vec::new();
        }
        self.epoch += 1;
        let epoch = self.epoch;
        self.stamp[from] = epoch;
        let mut q = VecDeque::from([from]);
        while let Some(x) = q.pop_front() {
            for &e in self.g.out_edges(x) {
                let y = self.g.edges()[e].1;
                if self.comp[y] != c || self.stamp[y] == epoch {
                    continue;
                }
                self.stamp[y] = epoch;
                self.prev[y] = Some(e);
                if goal(y) {
                    let mut way = Vec::new();
                    let mut z = y;
                    while z != from {
                        let e = self.prev[z].expect("BFS tree");
                        way.push(e);
                        z = self.g.edges()[e].0;
                    }
                    way.reverse();
                    return way;
                }
                q.push_back(y);
            }
        }
        unreachable!("a strongly connected component connects any two of its modules")
    }

    /// Distances inside component `c` from `from` to every module (`u32::MAX` outside). O(v_c + e_c).
    fn distances(&mut self, c: usize, from: ModuleId) -> std::collections::HashMap<ModuleId, u32> {
        let mut dist = std::collections::HashMap::from([(from, 0u32)]);
        let mut q = VecDeque::from([from]);
        while let Some(x) = q.pop_front() {
            let dx = dist[&x];
            for &e in self.g.out_edges(x) {
                let y = self.g.edges()[e].1;
                if self.comp[y] == c && !dist.contains_key(&y) {
                    dist.insert(y, dx + 1);
                    q.push_back(y);
                }
            }
        }
        dist
    }

    /// Distribute the internal edges of component `c` among the walks passing through it, so that no
    /// single walk carries the whole detour: each edge (hardest first) goes to the passage whose
    /// estimated length grows least, `len + d(entry, a) + 1 + d(b, exit) − d(entry, exit)`.
    /// Components larger than [`SHARE_LIMIT`] give all edges to the first passage.
    fn share_internal_edges(&mut self, c: usize, internal: &[EdgeId], visits: &mut [Visit]) {
        let members: Vec<ModuleId> = (0..self.g.module_count())
            .filter(|&m| self.comp[m] == c)
            .collect();
        if members.len() > SHARE_LIMIT || visits.len() <= 1 {
            if let Some(first) = visits.first_mut() {
                first.edges = internal.to_vec();
            }
            return;
        }
        let dist: std::collections::HashMap<ModuleId, std::collections::HashMap<ModuleId, u32>> =
            members.iter().map(|&m| (m, self.distances(c, m))).collect();
        let d = |a: ModuleId, b: ModuleId| i64::from(dist[&a][&b]);
        let mut len: Vec<i64> = visits.iter().map(|v| d(v.entry, v.exit)).collect();
        let detour = |v: &Visit, e: EdgeId| {
            let (a, b) = self.g.edges()[e];
            d(v.entry, a) + 1 + d(b, v.exit) - d(v.entry, v.exit)
        };
        let mut order: Vec<(i64, EdgeId)> = internal
            .iter()
            .map(|&e| (visits.iter().map(|v| detour(v, e)).min().unwrap_or(0), e))
            .collect();
        order.sort_by_key(|&(cost, e)| (std::cmp::Reverse(cost), e));
        for (_, e) in order {
            let best = (0..visits.len())
                .min_by_key(|&i| (len[i] + detour(&visits[i], e), i))
                .expect("at least one passage");
            len[best] += detour(&visits[best], e);
            visits[best].edges.push(e);
        }
    }

    /// Modules after `entry` on a walk inside component `c` that traverses every edge of `assigned` not yet
    /// traversed by an earlier walk (nearest first, by breadth-first searches) and ends at `exit`.
    /// O(|assigned| · (v_c + e_c)).
    fn covering_walk(
        &mut self,
        c: usize,
        assigned: &[EdgeId],
        entry: ModuleId,
        exit: ModuleId,
    ) -> Vec<ModuleId> {
        let g = self.g;
        let mut remaining = 0usize;
        for &e in assigned {
            if !self.covered[e] && !self.wanted[e] {
                self.wanted[e] = true;
                self.pending[g.edges()[e].0] += 1;
                remaining += 1;
            }
        }
        let mut walk = Vec::new();
        let mut cur = entry;
        while remaining > 0 {
            let way = match g.out_edges(cur).iter().find(|&&e| self.wanted[e]) {
                Some(&e) => vec![e],
                None => {
                    let pending = std::mem::take(&mut self.pending);
                    let way = self.bfs(c, cur, |m| pending[m] > 0);
                    self.pending = pending;
                    way
                }
            };
            for e in way {
                if self.wanted[e] {
                    self.wanted[e] = false;
                    self.pending[g.edges()[e].0] -= 1;
                    remaining -= 1;
                }
                self.covered[e] = true;
                cur = g.edges()[e].1;
                walk.push(cur);
            }
        }
        let way = self.bfs(c, cur, |m| m == exit);
        for e in way {
            self.covered[e] = true;
            walk.push(g.edges()[e].1);
        }
        walk
    }
}
