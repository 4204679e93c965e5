//! Edge-covering sets of computational paths whose walks have a bounded number of modules.
//!
//! Inside a strongly connected component one walk may traverse every internal edge, so the minimum
//! cover of [`crate::min_path_cover`] can have walks of hundreds of modules; each walk becomes a chain
//! of the parallel model, whose test length grows with its links. [`min_path_cover_bounded`] trades
//! more walks for walks of at most a given number of modules.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};
use std::fmt;

use crate::cover::{check_walks, min_path_cover};
use crate::graph::{EdgeId, InformationGraph, ModuleId};
use crate::mincost::{CostNetworkBuilder, INF};

/// Distances, in edges, from the inputs to every module and from every module to the outputs.
///
/// In a validated graph every module lies on an input→output walk, so every distance is finite.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct WalkDistances {
    /// `from_inputs[m]`: edges of a shortest walk from some input to `m` (0 for an input).
    pub from_inputs: Vec<usize>,
    /// `to_outputs[m]`: edges of a shortest walk from `m` to some output (0 for an output).
    pub to_outputs: Vec<usize>,
}

impl WalkDistances {
    /// Breadth-first search from the inputs and, backwards, from the outputs. O(V + E).
    pub fn new(g: &InformationGraph) -> Self {
        let bfs = |start: &[ModuleId], next: &dyn Fn(ModuleId) -> Vec<ModuleId>| {
            let mut dist = vec![usize::MAX; g.module_count()];
            let mut q = VecDeque::new();
            for &s in start {
                dist[s] = 0;
                q.push_back(s);
            }
            while let Some(x) = q.pop_front() {
                for y in next(x) {
                    if dist[y] == usize::MAX {
                        dist[y] = dist[x] + 1;
                        q.push_back(y);
                    }
                }
            }
            dist
        };
        let from_inputs = bfs(g.inputs(), &|x| {
            g.out_edges(x).iter().map(|&e| g.edges()[e].1).collect()
        });
        let to_outputs = bfs(g.outputs(), &|x| {
            g.in_edges(x).iter().map(|&e| g.edges()[e].0).collect()
        });
        WalkDistances {
            from_inputs,
            to_outputs,
        }
    }

    /// Modules of a shortest input→output walk through edge `e = (a, b)`:
    /// `from_inputs[a] + 1 + to_outputs[b]` edges, one module more. O(1).
    pub fn shortest_walk_through(&self, g: &InformationGraph, e: EdgeId) -> usize {
        let (a, b) = g.edges()[e];
        self.from_inputs[a]
            .saturating_add(self.to_outputs[b])
            .saturating_add(2)
    }
}

/// Why no cover within the length bound exists.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum CoverError {
    /// A bound below 2 modules: every computational path that traverses an edge has at least two.
    TooShort {
        /// The bound asked for.
        max_len: usize,
    },
    /// Some edges lie on no input→output walk of at most `max_len` modules. `edge` is the one whose
    /// shortest walk is the longest, so `shortest` is the smallest bound that fits every edge.
    EdgeTooFar {
        /// The edge.
        edge: EdgeId,
        /// Its sending module's name.
        from: String,
        /// Its receiving module's name.
        to: String,
        /// Modules of the shortest input→output walk through it.
        shortest: usize,
        /// The bound asked for.
        max_len: usize,
        /// How many edges do not fit (this one included).
        too_far: usize,
    },
}

impl fmt::Display for CoverError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CoverError::TooShort { max_len } => write!(
                f,
                "a path length of {max_len} is too short: a computational path that traverses an exchange has at least 2 modules"
            ),
            CoverError::EdgeTooFar {
                from,
                to,
                shortest,
                max_len,
                too_far,
                ..
            } => {
                write!(
                    f,
                    "exchange {from} -> {to} lies on no input→output walk of at most {max_len} modules: the shortest walk through it has {shortest} modules"
                )?;
                if *too_far > 1 {
                    write!(f, ", the most of the {too_far} exchanges that do not fit")?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for CoverError {}

/// A set of input→output walks of at most `max_len` modules each that together traverse every edge,
/// with a proven lower bound on the number of walks of any such set.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BoundedCover {
    /// The computational paths, each a walk of module ids from an input to an output.
    pub paths: Vec<Vec<ModuleId>>,
    /// The bound: no path has more modules.
    pub max_len: usize,
    /// No set of walks of at most `max_len` modules covering every edge has fewer walks:
    /// the largest of `certificate.len()`, `slot_bound` and `traversal_bound`.
    pub lower_bound: usize,
    /// `paths.len() == lower_bound`: the cover is proved minimum under the bound.
    pub proved_minimum: bool,
    /// The certificate of the unbounded minimum cover: edges no two of which lie on one input→output
    /// walk (of any length), so every cover has at least this many walks.
    pub certificate: Vec<EdgeId>,
    /// The slot bound (see [`min_path_cover_bounded`]): the fewest walks whose `max_len − 1` edge
    /// positions can hold every edge at a position its distances from the inputs and outputs allow.
    /// `None` when the unbounded minimum cover fits the bound (its certificate proves it minimum).
    pub slot_bound: Option<usize>,
    /// The traversal bound (see [`min_path_cover_bounded`]): the fewest walks `W` whose
    /// `W · (max_len − 1)` edge traversals can pay for the fewest traversals any `W` walks covering
    /// every edge need. `None` when the unbounded minimum cover fits the bound.
    pub traversal_bound: Option<usize>,
}

impl BoundedCover {
    /// Length (in modules) of the shortest and the longest path; `None` for an empty cover.
    pub fn length_range(&self) -> Option<(usize, usize)> {
        let min = self.paths.iter().map(Vec::len).min()?;
        let max = self.paths.iter().map(Vec::len).max()?;
        Some((min, max))
    }

    /// Modules over all paths (the sum of their lengths).
    pub fn total_modules(&self) -> usize {
        self.paths.iter().map(Vec::len).sum()
    }

    /// Check that every path is an input→output walk of at most `max_len` modules and that every edge
    /// is traversed. Returns a description of the first violation.
    pub fn check(&self, g: &InformationGraph) -> Result<(), String> {
        if let Some((i, p)) = self
            .paths
            .iter()
            .enumerate()
            .find(|(_, p)| p.len() > self.max_len)
        {
            return Err(format!(
                "path {i} has {} modules, more than the bound of {}",
                p.len(),
                self.max_len
            ));
        }
        check_walks(g, &self.paths)
    }
}

/// A set of input→output walks of at most `max_len` modules each covering every edge of `g`, with a
/// proven lower bound on the number of walks.
///
/// Length counts modules, as the paper does ("shortest 2 SMs"): a walk of `k` modules traverses
/// `k − 1` edges.
///
/// # Method
/// Let `din(m)` be the edges of a shortest walk from an input to `m` and `dout(m)` from `m` to an
/// output (breadth-first searches). The shortest input→output walk through an edge `(a, b)` has
/// `din(a) + 1 + dout(b)` edges; an edge whose shortest walk has more than `max_len` modules makes
/// the bound infeasible (the error names the edge with the longest such walk). Otherwise:
///
/// 1. The unbounded minimum cover ([`min_path_cover`]) is computed. If none of its walks is longer
///    than `max_len`, it is returned as it is (proved minimum by its certificate).
/// 2. Its walks of at most `max_len` modules are kept; the edges of the others are covered by
///    *pieces*. A piece starts with a shortest walk from an input to the tail `a` of an uncovered
///    edge (at each step back preferring an edge not covered yet), then
///    - *along*: follows the long walk from that edge as far as an output stays within the bound
///      (`edges so far + 1 + dout(head) ≤ max_len − 1`, a condition that, once false, stays false,
///      since `dout` drops by at most 1 per edge), cut back to the last edge it newly covered;
///    - *hardest first*: or takes just that edge, the uncovered edges being taken in decreasing
///      order of `din(a) + dout(b)` (the hardest to fit first);
///
///    then stitches: a breadth-first search finds the nearest uncovered edge `(x, y)` with
///    `d(v, x) + 1 + dout(y)` within the room left, the piece goes there and takes it, again and
///    again; when none is left (or the search has inspected [`SEARCH_LIMIT`] arcs) it ends at an
///    output by a shortest way. Every piece covers at least one new edge.
///
///    Both ways are run, and the one with fewer walks (then fewer modules in all) is returned: along
///    the walks is better inside big strongly connected components (the unbounded walk traverses them
///    like an Euler trail), hardest first on graphs with many inputs and outputs.
///
/// # Lower bound and its proof
/// `lower_bound = max(certificate.len(), slot_bound, traversal_bound)`; each is a number of walks
/// that every cover by walks of at most `max_len` modules has.
///
/// *Certificate.* A bounded cover is a cover, so it has at least as many walks as the unbounded
/// minimum, whose certificate (edges pairwise on no common walk) is kept.
///
/// *Slot bound.* Number the edges of a walk `m_1 … m_k` (`k ≤ max_len`) by position `p = 1 … k − 1`
/// (edge `(m_p, m_{p+1})`). An edge `(a, b)` at position `p` has `m_1 … m_p` before it, a walk from an
/// input to `a` of `p − 1` edges, and `m_{p+1} … m_k` after it, a walk from `b` to an output of
/// `k − 1 − p` edges; so `p` lies in the window `[din(a) + 1, max_len − 1 − dout(b)]`. In a cover with
/// `W` walks, give each edge the first (walk, position) where it is traversed: distinct edges get
/// distinct pairs, each at a position in its window. Hence for every interval `P` of positions, the
/// edges whose windows lie in `P` number at most `W · |P|`, Hall's condition for assigning edges to
/// `W` slots per position. `slot_bound` is the smallest `W` for which such an assignment exists, found
/// by binary search over `W` with an earliest-deadline-first check (exact for unit jobs with release
/// times and deadlines on `W` machines). It is at least `⌈E / (max_len − 1)⌉`; on a complete digraph
/// with one input and one output, whose inner edges all need positions `2 … max_len − 2`, it is
/// `⌈inner edges / (max_len − 3)⌉`.
///
/// *Traversal bound.* Count how often a cover with `W` walks traverses each edge: at least once, the
/// counts balanced at every module except for walks starting at inputs and ending at outputs, so they
/// form an integer flow of `W` units from the inputs to the outputs with every edge at least 1. Its
/// total is the cover's total number of edges, at most `W · (max_len − 1)`. So `T(W) ≤ W · (max_len −
/// 1)`, where `T(W)` is the fewest traversals of such a flow — a minimum-cost flow (one unit of cost
/// per traversal), `T` convex in `W` and finite from the unbounded minimum on. `traversal_bound` is the
/// smallest `W` with `T(W) ≤ W · (max_len − 1)`. It is at least the unbounded minimum and counts what
/// the slot bound misses: the extra traversals that modules with more out- than in-edges (or the
/// reverse) force.
///
/// The walk count is not proved minimum in general (minimum covers under a length bound generalise
/// NP-hard covering problems); `proved_minimum` says whether the lower bound is met.
///
/// # Errors
/// [`CoverError::TooShort`] for `max_len < 2`; [`CoverError::EdgeTooFar`] if some edge lies on no
/// input→output walk of at most `max_len` modules.
///
/// # Complexity
/// The unbounded cover (see [`min_path_cover`]), then:
/// - distances and sorted adjacency O(V + E log E);
/// - pieces: O(E · SEARCH_LIMIT + T + total output length) for each way, with `T` the total length of
///   the unbounded walks: at most one search per newly covered edge and one per piece, each bounded by
///   [`SEARCH_LIMIT`] arcs, the steps back amortised over per-module pointers. The output has at
///   most E walks of at most `max_len` modules: O(E · max_len);
/// - slot bound O(E log² E);
/// - traversal bound: a minimum-cost flow by the primal-dual method (Dijkstra with potentials, then a
///   maximum flow on the arcs of reduced cost zero, per phase), then the walks added along successive
///   shortest input→output paths, a phase per path cost, the units each phase needs computed rather
///   than pushed one by one. At most O(V + max_len) phases of O(E log V + a maximum flow) each.
///
/// Deterministic.
///
/// # Example
/// ```
/// use dyndiag_graph::min_path_cover_bounded;
/// use dyndiag_graph::generate::complete;
/// // Every ordered pair of 3 modules an edge, M0 the input, M2 the output: one unbounded walk of 7.
/// let g = complete(3);
/// assert_eq!(dyndiag_graph::min_path_cover(&g).paths.len(), 1);
/// let c = min_path_cover_bounded(&g, 4).unwrap();
/// assert!(c.check(&g).is_ok());
/// // M1->M0, M2->M0 and M2->M1 can only be the second of a walk's three edges: three walks.
/// assert_eq!((c.paths.len(), c.lower_bound, c.proved_minimum), (3, 3, true));
/// // M1 -> M0 lies on no walk of fewer than 4 modules (M0 M1 M0 M2).
/// assert!(min_path_cover_bounded(&g, 3).is_err());
/// ```
pub fn min_path_cover_bounded(g: &InformationGraph, max_len: usize) -> Result<BoundedCover, CoverError> {
    if max_len < 2 {
        return Err(CoverError::TooShort { max_len });
    }
    let dist = WalkDistances::new(g);
    let mut worst: Option<(usize, EdgeId)> = None;
    let mut too_far = 0;
    for e in 0..g.edges().len() {
        let s = dist.shortest_walk_through(g, e);
        if s > max_len {
            too_far += 1;
            if worst.is_none_or(|(w, _)| s > w) {
                worst = Some((s, e));
            }
        }
    }
    if let Some((shortest, edge)) = worst {
        let (a, b) = g.edges()[edge];
        return Err(CoverError::EdgeTooFar {
            edge,
            from: g.name(a).to_string(),
            to: g.name(b).to_string(),
            shortest,
            max_len,
            too_far,
        });
    }
    let unbounded = min_path_cover(g);
    let certificate = unbounded.certificate;
    if unbounded.paths.iter().all(|p| p.len() <= max_len) {
        return Ok(BoundedCover {
            paths: unbounded.paths,
            max_len,
            lower_bound: certificate.len(),
            proved_minimum: true,
            certificate,
            slot_bound: None,
            traversal_bound: None,
        });
    }
    let packer = Packer::new(g, &dist, max_len);
    let along = packer.run(Strategy::Along, &unbounded.paths);
    let hardest = packer.run(Strategy::HardestFirst, &unbounded.paths);
    let size = |p: &[Vec<ModuleId>]| (p.len(), p.iter().map(Vec::len).sum::<usize>());
    let paths = if size(&hardest) < size(&along) {
        hardest
    } else {
        along
    };
    let slots = slot_bound(g, &dist, max_len);
    let traversals = traversal_bound(g, max_len, certificate.len(), paths.len());
    let lower_bound = certificate.len().max(slots).max(traversals);
    debug_assert!(paths.len() >= lower_bound, "a lower bound");
    Ok(BoundedCover {
        proved_minimum: paths.len() == lower_bound,
        paths,
        max_len,
        lower_bound,
        certificate,
        slot_bound: Some(slots),
        traversal_bound: Some(traversals),
    })
}

/// The traversal bound of [`min_path_cover_bounded`]: the smallest `W ≥ fewest` such that some
/// integer flow of `W` units from the inputs to the outputs traversing every edge at least once has at
/// most `W · (max_len − 1)` edge traversals; `known` is a `W` known to qualify (a cover's size), the
/// answer if the search finds none below it.
///
/// `T(W)`, the fewest traversals of such a flow, is `E` plus a minimum-cost flow: every edge gets
/// one traversal, and extra traversals, at one unit of cost each, carry the surplus of the modules
/// with more in- than out-edges to the modules with more out- than in-edges, and `W` units from the
/// inputs to the outputs. It is solved for `W = fewest` (the unbounded minimum, below which no flow exists) by the
/// primal-dual method, then `W` grows along successive shortest input→output augmenting paths, whose
/// costs `δ` do not decrease (`T` is convex): a phase of cost `δ < max_len − 1` gains
/// `max_len − 1 − δ` per unit, so the units it needs are computed, not pushed one by one.
/// O((V + max_len) · (E log V + a maximum flow)) at worst: every phase raises the cost of a shortest
/// path, which lies between −V and V.
fn traversal_bound(g: &InformationGraph, max_len: usize, fewest: usize, known: usize) -> usize {
    let n = g.module_count();
    let e = g.edges().len();
    if fewest >= known {
        return known;
    }
    let (s, t, ss, tt) = (n, n + 1, n + 2, n + 3);
    let mut b = CostNetworkBuilder::new(n + 4);
    for &(a, c) in g.edges() {
        b.add(a, c, INF, 1);
    }
    for &i in g.inputs() {
        b.add(s, i, INF, 0);
    }
    for &o in g.outputs() {
        b.add(o, t, INF, 0);
    }
    let mut supply = fewest as i64;
    for m in 0..n {
        let d = g.out_edges(m).len() as i64 - g.in_edges(m).len() as i64;
        if d > 0 {
            b.add(m, tt, d, 0);
        } else if d < 0 {
            b.add(ss, m, -d, 0);
            supply -= d;
        }
    }
    b.add(ss, s, fewest as i64, 0);
    b.add(t, tt, fewest as i64, 0);
    let mut net = b.finish();
    let mut extra: i128 = 0;
    let mut pushed = 0;
    while let Some(cost) = net.shortest(ss, tt) {
        let f = net.push(ss, tt, INF);
        if f == 0 {
            break;
        }
        pushed += f;
        extra += i128::from(cost) * i128::from(f);
    }
    if pushed != supply {
        debug_assert!(false, "the unbounded minimum is a feasible flow");
        return fewest;
    }
    let slots = (max_len - 1) as i128;
    let mut w = fewest as i128;
    let mut total = e as i128 + extra;
    loop {
        if total <= w * slots {
            return w as usize;
        }
        let Some(delta) = net.shortest(s, t) else {
            return known;
        };
        let gain = slots - i128::from(delta);
        if gain <= 0 {
            return known;
        }
        let need = ((total - w * slots + gain - 1) / gain).min(known as i128 - w);
        if need <= 0 {
            return known;
        }
        let f = i128::from(net.push(s, t, need as i64));
        if f == 0 {
            return known;
        }
        w += f;
        total += f * i128::from(delta);
    }
}

/// The slot bound of [`min_path_cover_bounded`]: the smallest number of walks whose positions
/// `1 … max_len − 1` can hold every edge within its window `[din(a) + 1, max_len − 1 − dout(b)]`.
/// Every window must be non-empty (every edge fits the bound). O(E log² E).
fn slot_bound(g: &InformationGraph, dist: &WalkDistances, max_len: usize) -> usize {
    let slots = max_len.saturating_sub(1);
    let mut windows: Vec<(usize, usize)> = g
        .edges()
        .iter()
        .map(|&(a, b)| (dist.from_inputs[a] + 1, slots.saturating_sub(dist.to_outputs[b])))
        .collect();
    if windows.is_empty() {
        return 0;
    }
    debug_assert!(windows.iter().all(|&(lo, hi)| lo <= hi), "every edge fits");
    windows.sort_unstable();
    // Earliest deadline first with `w` slots per position: feasible iff no edge misses its window.
    let feasible = |w: usize| {
        let mut heap: BinaryHeap<Reverse<usize>> = BinaryHeap::new();
        let mut next = 0;
        let mut p = 0;
        while next < windows.len() || !heap.is_empty() {
            if heap.is_empty() {
                p = p.max(windows[next].0);
            }
            while next < windows.len() && windows[next].0 <= p {
                heap.push(Reverse(windows[next].1));
                next += 1;
            }
            for _ in 0..w {
                match heap.pop() {
                    Some(Reverse(hi)) if hi < p => return false,
                    Some(_) => {}
                    None => break,
                }
            }
            p += 1;
        }
        true
    };
    let (mut lo, mut hi) = (windows.len().div_ceil(slots.max(1)).max(1), windows.len());
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if feasible(mid) {
            hi = mid;
        } else {
            lo = mid + 1;
        }
    }
    lo
}

/// A compressed adjacency: `items[start[m]..start[m + 1]]` for module `m`.
struct Lists {
    start: Vec<usize>,
    items: Vec<EdgeId>,
}

impl Lists {
    fn of(&self, m: ModuleId) -> &[EdgeId] {
        &self.items[self.start[m]..self.start[m + 1]]
    }
}

/// Arcs a search for the nearest uncovered edge may inspect before it gives up (the piece then heads
/// for an output): bounds the cost of a search whatever the size of the graph.
pub const SEARCH_LIMIT: usize = 1 << 12;

/// Where the pieces of [`Packer::run`] start.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Strategy {
    /// At the next uncovered edge of each long walk, following the walk as far as the bound allows
    /// (a walk of the unbounded cover traverses a strongly connected component like an Euler trail).
    Along,
    /// At the uncovered edge whose shortest walk is the longest (the hardest to fit).
    HardestFirst,
}

/// Builds pieces of at most `max_len` modules (see [`min_path_cover_bounded`]).
struct Packer<'g> {
    g: &'g InformationGraph,
    din: &'g [usize],
    dout: &'g [usize],
    /// Edges a piece may have: `max_len − 1`.
    slots: usize,
    /// Per module: its out-edges by increasing `dout` of their head (the first is a shortest step
    /// towards an output).
    out: Lists,
    /// Per module `m`: its in-edges `(u, m)` with `din(u) + 1 = din(m)` (shortest steps back towards
    /// an input).
    back: Lists,
}

/// The mutable state of one [`Packer::run`].
struct State {
    covered: Vec<bool>,
    /// Per module: the position in its `back` list before which every edge is covered.
    back_ptr: Vec<usize>,
    /// Breadth-first search scratch: visit stamps, distances, tree edges.
    stamp: Vec<u32>,
    epoch: u32,
    dist: Vec<usize>,
    via: Vec<EdgeId>,
    queue: VecDeque<ModuleId>,
}

impl<'g> Packer<'g> {
    fn new(g: &'g InformationGraph, dist: &'g WalkDistances, max_len: usize) -> Self {
        let (din, dout) = (&dist.from_inputs[..], &dist.to_outputs[..]);
        let n = g.module_count();
        let mut out = Lists {
            start: Vec::with_capacity(n + 1),
            items: Vec::with_capacity(g.edges().len()),
        };
        let mut back = Lists {
            start: Vec::with_capacity(n + 1),
            items: Vec::new(),
        };
        for m in 0..n {
            out.start.push(out.items.len());
            let from = out.items.len();
            out.items.extend_from_slice(g.out_edges(m));
            out.items[from..].sort_by_key(|&e| (dout[g.edges()[e].1], e));
            back.start.push(back.items.len());
            back.items.extend(
                g.in_edges(m)
                    .iter()
                    .copied()
                    .filter(|&e| din[g.edges()[e].0] + 1 == din[m]),
            );
        }
        out.start.push(out.items.len());
        back.start.push(back.items.len());
        Packer {
            g,
            din,
            dout,
            slots: max_len - 1,
            out,
            back,
        }
    }

    /// Keep the walks of `walks` that fit, cover the edges of the others by pieces. The short walks come
    /// first, then the pieces in the order they were made.
    fn run(&self, strategy: Strategy, walks: &[Vec<ModuleId>]) -> Vec<Vec<ModuleId>> {
        let g = self.g;
        let n = g.module_count();
        let mut st = State {
            covered: vec![false; g.edges().len()],
            back_ptr: self.back.start[..n].to_vec(),
            stamp: vec![0; n],
            epoch: 0,
            dist: vec![0; n],
            via: vec![0; n],
            queue: VecDeque::new(),
        };
        let edge_seq = |w: &[ModuleId]| -> Vec<EdgeId> {
            w.windows(2)
                .map(|p| g.edge_id(p[0], p[1]).expect("a walk of the graph"))
                .collect()
        };
        let mut paths = Vec::new();
        let mut long = Vec::new();
        for w in walks {
            if w.len() <= self.slots + 1 {
                for e in edge_seq(w) {
                    st.covered[e] = true;
                }
                paths.push(w.clone());
            } else {
                long.push(edge_seq(w));
            }
        }
        match strategy {
            Strategy::Along => {
                for seq in &long {
                    let mut i = 0;
                    loop {
                        while i < seq.len() && st.covered[seq[i]] {
                            i += 1;
                        }
                        if i == seq.len() {
                            break;
                        }
                        let mut walk = self.way_in(&mut st, g.edges()[seq[i]].0);
                        i = self.along(&mut st, &mut walk, seq, i);
                        self.stitch(&mut st, &mut walk);
                        paths.push(walk);
                    }
                }
            }
            Strategy::HardestFirst => {
                let mut seeds: Vec<EdgeId> = long.concat();
                seeds.sort_unstable_by_key(|&e| {
                    let (a, b) = g.edges()[e];
                    (Reverse(self.din[a] + self.dout[b]), e)
                });
                seeds.dedup();
                for e in seeds {
                    if st.covered[e] {
                        continue;
                    }
                    let (a, b) = g.edges()[e];
                    let mut walk = self.way_in(&mut st, a);
                    st.covered[e] = true;
                    walk.push(b);
                    self.stitch(&mut st, &mut walk);
                    paths.push(walk);
                }
            }
        }
        debug_assert!(st.covered.iter().all(|&c| c), "every edge covered");
        paths
    }

    /// A shortest walk from an input to `m`, preferring at each step back an edge not covered yet
    /// (marked covered). Amortised O(its length) plus the pointers' progress.
    fn way_in(&self, st: &mut State, m: ModuleId) -> Vec<ModuleId> {
        let g = self.g;
        let mut walk = vec![m];
        let mut cur = m;
        while self.din[cur] > 0 {
            let end = self.back.start[cur + 1];
            while st.back_ptr[cur] < end && st.covered[self.back.items[st.back_ptr[cur]]] {
                st.back_ptr[cur] += 1;
            }
            let e = self
                .back
                .items
                .get(st.back_ptr[cur])
                .filter(|_| st.back_ptr[cur] < end)
                .copied()
                .unwrap_or_else(|| self.back.of(cur)[0]);
            st.covered[e] = true;
            cur = g.edges()[e].0;
            walk.push(cur);
        }
        walk.reverse();
        walk
    }

    /// Follow `seq` from `seq[i]` (uncovered; it starts where `walk` ends) as long as an output stays
    /// within the bound — `edges so far + 1 + dout(head)` is non-decreasing along a walk, since `dout`
    /// drops by at most 1 per edge — then cut back to the last edge it newly covered. Returns where
    /// the long walk resumes.
    fn along(&self, st: &mut State, walk: &mut Vec<ModuleId>, seq: &[EdgeId], i: usize) -> usize {
        let g = self.g;
        let mut used = walk.len() - 1;
        let mut keep = (walk.len(), i);
        let mut j = i;
        while j < seq.len() && used + 1 + self.dout[g.edges()[seq[j]].1] <= self.slots {
            let e = seq[j];
            used += 1;
            walk.push(g.edges()[e].1);
            if !st.covered[e] {
                st.covered[e] = true;
                keep = (walk.len(), j + 1);
            }
            j += 1;
        }
        walk.truncate(keep.0);
        keep.1
    }

    /// Extend `walk` by shortest ways to the nearest uncovered edges that still leave an output within
    /// the bound, then end it at an output by a shortest way.
    fn stitch(&self, st: &mut State, walk: &mut Vec<ModuleId>) {
        let g = self.g;
        let mut cur = *walk.last().expect("a piece has modules");
        while let Some(way) = self.nearest(st, cur, self.slots + 1 - walk.len()) {
            for e in way {
                st.covered[e] = true;
                cur = g.edges()[e].1;
                walk.push(cur);
            }
        }
        while self.dout[cur] > 0 {
            let e = self.out.of(cur)[0];
            st.covered[e] = true;
            cur = g.edges()[e].1;
            walk.push(cur);
        }
    }

    /// Breadth-first search from `from` for the nearest uncovered edge `(x, y)` with
    /// `d(from, x) + 1 + dout(y) ≤ room` (of those leaving `x`, the one whose head is furthest from the
    /// outputs); returns the edges of the way there and the edge itself. Only modules from which an
    /// output stays within `room` are entered; gives up after [`SEARCH_LIMIT`] arcs.
    fn nearest(&self, st: &mut State, from: ModuleId, room: usize) -> Option<Vec<EdgeId>> {
        let g = self.g;
        st.epoch = st.epoch.wrapping_add(1);
        if st.epoch == 0 {
            st.stamp.fill(0);
            st.epoch = 1;
        }
        let epoch = st.epoch;
        st.stamp[from] = epoch;
        st.dist[from] = 0;
        st.queue.clear();
        st.queue.push_back(from);
        let mut budget = SEARCH_LIMIT;
        while let Some(x) = st.queue.pop_front() {
            let d = st.dist[x];
            for &e in self.out.of(x).iter().rev() {
                let y = g.edges()[e].1;
                if d + 1 + self.dout[y] > room {
                    continue;
                }
                if !st.covered[e] {
                    let mut way = vec![e];
                    let mut z = x;
                    while z != from {
                        let t = st.via[z];
                        way.push(t);
                        z = g.edges()[t].0;
                    }
                    way.reverse();
                    return Some(way);
                }
                if st.stamp[y] != epoch {
                    st.stamp[y] = epoch;
                    st.dist[y] = d + 1;
                    st.via[y] = e;
                    st.queue.push_back(y);
                }
            }
            budget = budget.saturating_sub(self.out.of(x).len());
            if budget == 0 {
                return None;
            }
        }
        None
    }
}
