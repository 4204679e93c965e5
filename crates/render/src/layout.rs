//! Layered (Sugiyama-style) layout of an information graph with bundles of path strokes on its edges.
//!
//! The method, in the order of [`layout`]:
//!
//! 1. **Cycle breaking.** Edges into an input from other modules, and the edges that close a cycle in
//!    a depth-first search from the inputs (in their order, then any module not yet reached) over the
//!    other edges, are reversed for layering and drawn against the flow, as back arcs.
//! 2. **Layering.** Longest path from the sources of the resulting acyclic graph: inputs land in
//!    layer 0, and outputs with nothing after them are moved to the last layer.
//! 3. **Virtual nodes.** An edge spanning several layers gets one virtual node per crossed layer, so it
//!    has its own slot in every layer it passes and never runs through a module box.
//! 4. **Crossing reduction.** Depth-first initial order, then alternating down and up sweeps that sort
//!    each layer by the barycentre of its neighbours in the previous layer, each followed by adjacent
//!    transpositions; the order with the fewest crossings seen is kept.
//! 5. **Coordinates.** Across layers, each module box is centred in its layer's column. Along a layer,
//!    positions are repeatedly set to the weighted least-squares fit of where their neighbours would
//!    make their edges straight, subject to the order and minimum gaps (solved exactly by the
//!    pool-adjacent-violators algorithm on shifted positions); edges between virtual nodes weigh most,
//!    so long edges run straight (the priority idea of Gansner et al. and Sugiyama et al.).
//! 6. **Ports and routes.** The edges on each side of a box get slots ordered like their other ends, as
//!    wide as their bundle of strokes; boxes grow to fit them. Each edge is a chain of cubic Béziers
//!    with tangents along the flow at every layer boundary (smooth S-bends between layers, straight
//!    runs through virtual nodes); every path over the edge gets a stroke parallel to it, offset across
//!    the bundle.
//!
//! References: K. Sugiyama, S. Tagawa, M. Toda, "Methods for visual understanding of hierarchical
//! system structures", IEEE Trans. SMC 11 (1981); E. R. Gansner, E. Koutsofios, S. C. North,
//! K.-P. Vo, "A technique for drawing directed graphs", IEEE Trans. Software Eng. 19 (1993).

use dyndiag_draw::text::mono_width;
use dyndiag_graph::{EdgeId, InformationGraph, ModuleId};

use crate::geom::{Cubic, Point, Rect, line, offset_curve, reverse};
use crate::{Direction, RenderOptions};

/// Where a module is drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeBox {
    /// The module.
    pub module: ModuleId,
    /// Its box, in layout coordinates.
    pub rect: Rect,
    /// Its layer (0 holds the inputs).
    pub layer: usize,
    /// Its position within the layer, counting the virtual nodes of long edges.
    pub rank: usize,
}

/// How an exchange is drawn.
#[derive(Clone, Debug, PartialEq)]
pub struct EdgeRoute {
    /// The exchange.
    pub edge: EdgeId,
    /// Sending module.
    pub from: ModuleId,
    /// Receiving module.
    pub to: ModuleId,
    /// Whether the edge closes a cycle and runs against the layering (a back arc).
    pub reversed: bool,
    /// The paths (indices into the `paths` given to [`layout`]) that traverse the edge, ascending,
    /// each once however often it traverses the edge.
    pub paths: Vec<usize>,
    /// The centre line, from the sender's border to the base of the arrowhead.
    pub centre: Vec<Cubic>,
    /// The arrow's tip, on the receiver's border.
    pub tip: Point,
    /// One stroke per entry of `paths`, parallel to the centre line, in the same order.
    pub strokes: Vec<Vec<Cubic>>,
    /// Width of the bundle of strokes (the slot the edge takes at each end).
    pub width: f64,
    /// Length of the arrowhead along the edge.
    pub arrow_length: f64,
}

/// A complete drawing of an information graph: module boxes and edge routes, in coordinates with the
/// origin at the top left, x to the right and y downwards, all inside `0..width` × `0..height`.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    /// The flow direction.
    pub direction: Direction,
    /// Width of the drawing (margins included).
    pub width: f64,
    /// Height of the drawing (margins included).
    pub height: f64,
    /// Number of layers.
    pub layer_count: usize,
    /// Module boxes, indexed by [`ModuleId`].
    pub nodes: Vec<NodeBox>,
    /// Edge routes, indexed by [`EdgeId`].
    pub edges: Vec<EdgeRoute>,
    /// Edge crossings between consecutive layers in the chosen order (crossings of the routed lines,
    /// counted on the graph with virtual nodes; parallel strokes of one edge are not counted).
    pub crossings: usize,
    /// Font size of module names.
    pub font_size: f64,
    /// Distance between neighbouring strokes of a bundle.
    pub stroke_spacing: f64,
}

/// Sizes derived from the font size.
struct Metrics {
    font: f64,
    spacing: f64,
    pad_x: f64,
    text_h: f64,
    port_gap: f64,
    port_margin: f64,
    node_sep: f64,
    virt_sep: f64,
    margin: f64,
}

impl Metrics {
    fn new(font: f64) -> Self {
        Metrics {
            font,
            spacing: (font * 0.2).max(1.5),
            pad_x: font * 0.9,
            text_h: font * 2.2,
            port_gap: font * 0.25,
            port_margin: font * 0.35,
            node_sep: font * 1.2,
            virt_sep: font * 0.45,
            margin: font * 1.2,
        }
    }
    fn bundle(&self, k: usize) -> f64 {
        k.max(1) as f64 * self.spacing
    }
    fn arrow(&self, width: f64) -> f64 {
        self.font * 0.6 + (width * 0.25).min(self.font * 0.5)
    }
}

/// The layered graph: modules, then virtual nodes; short edges between consecutive layers.
struct Layered {
    layer: Vec<usize>,
    /// For a virtual node, the edge it belongs to.
    virt_of: Vec<Option<EdgeId>>,
    /// Short edges `(from, to, edge)`, from layer `l` to `l + 1`.
    short: Vec<(usize, usize, EdgeId)>,
    succ: Vec<Vec<usize>>,
    pred: Vec<Vec<usize>>,
    /// Per edge, its short edges in flow order.
    chains: Vec<Vec<usize>>,
    layers: Vec<Vec<usize>>,
    pos: Vec<usize>,
}

/// Lay out `g` with `paths` (walks of module ids, as from [`dyndiag_graph::min_path_cover`]).
///
/// Consecutive modules of a path that are not an edge of `g` (or ids out of range) are ignored. The
/// result is deterministic: the same input gives the same layout.
///
/// Complexity: with V modules, E edges, V' nodes and E' edges after subdividing long edges
/// (E' ≤ E · layers) and P the total length of the paths: O(P · max out-degree) to assign paths to
/// edges, O(V + E) for cycle breaking and layering, O(S · (E' log E' + Σ deg²)) for at most S = 24
/// ordering sweeps with their transpositions, and O(V' + E') for each of a fixed number (48) of
/// placement sweeps and for routing; so O(E' log E') overall for bounded degree.
pub fn layout(g: &InformationGraph, paths: &[Vec<ModuleId>], opts: &RenderOptions) -> Layout {
    let m = Metrics::new(if opts.font_size > 0.0 {
        opts.font_size
    } else {
        13.0
    });
    let n = g.module_count();
    let edges = g.edges();
    let edge_paths = edge_paths(g, paths);
    let reversed = back_edges(g);
    let dag: Vec<(usize, usize)> = edges
        .iter()
        .enumerate()
        .map(|(e, &(a, b))| if reversed[e] { (b, a) } else { (a, b) })
        .collect();
    let layer = layering(g, &dag);
    let mut lg = subdivide(n, &layer, &dag);
    order(&mut lg, g);
    let crossings = total_crossings(&lg);

    // Extents of every node along the layer axis (u) and across it (v).
    let horizontal = opts.direction == Direction::LeftToRight;
    let bundle: Vec<f64> = edge_paths.iter().map(|p| m.bundle(p.len())).collect();
    let count = lg.layer.len();
    let mut ext_u = vec![0.0; count];
    let mut ext_v = vec![0.0; count];
    for x in 0..count {
        match lg.virt_of[x] {
            Some(e) => ext_v[x] = bundle[e],
            None => {
                let text_w = mono_width(g.name(x), m.font) + 2.0 * m.pad_x;
                (ext_u[x], ext_v[x]) = if horizontal {
                    (text_w, m.text_h)
                } else {
                    (m.text_h, text_w)
                };
            }
        }
    }
    // Ports: offsets of each short edge's slot from the centre of its two ends.
    let mut port_out = vec![0.0; lg.short.len()];
    let mut port_in = vec![0.0; lg.short.len()];
    for (x, ext) in ext_v.iter_mut().enumerate().take(n) {
        for (list, ports, other) in [
            (&lg.succ[x], &mut port_out, 1usize),
            (&lg.pred[x], &mut port_in, 0),
        ] {
            let mut side = list.clone();
            side.sort_by_key(|&s| {
                let (a, b, e) = lg.short[s];
                (lg.pos[if other == 1 { b } else { a }], e)
            });
            let total: f64 = side.iter().map(|&s| bundle[lg.short[s].2]).sum::<f64>()
                + m.port_gap * side.len().saturating_sub(1) as f64;
            let mut at = -total / 2.0;
            for &s in &side {
                let w = bundle[lg.short[s].2];
                ports[s] = at + w / 2.0;
                at += w + m.port_gap;
            }
            *ext = f64::max(*ext, total + 2.0 * m.port_margin);
        }
    }

    let cv = place_across(&lg, &ext_v, &port_out, &port_in, &m);

    // Layer columns along the flow.
    let layers = lg.layers.len();
    let mut thick = vec![m.font; layers];
    for x in 0..n {
        thick[lg.layer[x]] = f64::max(thick[lg.layer[x]], ext_u[x]);
    }
    let mut max_dv = vec![0.0f64; layers];
    for (s, &(a, b, _)) in lg.short.iter().enumerate() {
        let dv = (cv[b] + port_in[s] - cv[a] - port_out[s]).abs();
        max_dv[lg.layer[a]] = max_dv[lg.layer[a]].max(dv);
    }
    let mut u0 = vec![m.margin; layers];
    for l in 1..layers {
        let gap = (m.font * 4.0).max((max_dv[l - 1] * 0.4).min(m.font * 10.0));
        u0[l] = u0[l - 1] + thick[l - 1] + gap;
    }
    let map = |p: Point| if horizontal { p } else { Point::new(p.y, p.x) };

    let nodes: Vec<NodeBox> = (0..n)
        .map(|x| {
            let l = lg.layer[x];
            let u = u0[l] + (thick[l] - ext_u[x]) / 2.0;
            let v = cv[x] - ext_v[x] / 2.0;
            let rect = if horizontal {
                Rect {
                    x: u,
                    y: v,
                    width: ext_u[x],
                    height: ext_v[x],
                }
            } else {
                Rect {
                    x: v,
                    y: u,
                    width: ext_v[x],
                    height: ext_u[x],
                }
            };
            NodeBox {
                module: x,
                rect,
                layer: l,
                rank: lg.pos[x],
            }
        })
        .collect();
    let u_left = |x: usize| u0[lg.layer[x]] + (thick[lg.layer[x]] - ext_u[x]) / 2.0;

    let mut routes = Vec::with_capacity(edges.len());
    for (e, &(a, b)) in edges.iter().enumerate() {
        let chain = &lg.chains[e];
        let first = chain[0];
        let last = *chain.last().expect("every edge has a short edge");
        let (x0, _, _) = lg.short[first];
        let (_, xk, _) = lg.short[last];
        let mut start = Point::new(u_left(x0) + ext_u[x0], cv[x0] + port_out[first]);
        let mut end = Point::new(u_left(xk), cv[xk] + port_in[last]);
        let arrow = m.arrow(bundle[e]);
        let tip = if reversed[e] { start } else { end };
        if reversed[e] {
            start.x += arrow;
        } else {
            end.x -= arrow;
        }
        let mut centre = Vec::new();
        let mut cur = start;
        for &s in &chain[1..] {
            let (x, _, _) = lg.short[s];
            let l = lg.layer[x];
            let entry = Point::new(u0[l], cv[x]);
            let exit = Point::new(u0[l] + thick[l], cv[x]);
            centre.push(s_bend(cur, entry));
            centre.push(line(entry, exit));
            cur = exit;
        }
        centre.push(s_bend(cur, end));
        let k = edge_paths[e].len();
        let strokes: Vec<Vec<Cubic>> = (0..k)
            .map(|j| {
                let off = (j as f64 - (k as f64 - 1.0) / 2.0) * m.spacing;
                finish(offset_curve(&centre, off), reversed[e], &map)
            })
            .collect();
        routes.push(EdgeRoute {
            edge: e,
            from: a,
            to: b,
            reversed: reversed[e],
            paths: edge_paths[e].clone(),
            centre: finish(centre, reversed[e], &map),
            tip: map(tip),
            strokes,
            width: bundle[e],
            arrow_length: arrow,
        });
    }

    let mut width = 0.0f64;
    let mut height = 0.0f64;
    for nb in &nodes {
        width = width.max(nb.rect.right());
        height = height.max(nb.rect.bottom());
    }
    for r in &routes {
        for c in r.strokes.iter().flatten().chain(&r.centre) {
            for p in c {
                width = width.max(p.x);
                height = height.max(p.y);
            }
        }
    }
    Layout {
        direction: opts.direction,
        width: width + m.margin,
        height: height + m.margin,
        layer_count: layers,
        nodes,
        edges: routes,
        crossings,
        font_size: m.font,
        stroke_spacing: m.spacing,
    }
}

/// A smooth bend from `p` to `q` with tangents along the flow at both ends.
fn s_bend(p: Point, q: Point) -> Cubic {
    let h = (q.x - p.x) / 2.0;
    [p, Point::new(p.x + h, p.y), Point::new(q.x - h, q.y), q]
}

/// Map a route from layout axes to drawing axes and orient it from sender to receiver.
fn finish(mut curve: Vec<Cubic>, reversed: bool, map: &impl Fn(Point) -> Point) -> Vec<Cubic> {
    for c in &mut curve {
        for p in c.iter_mut() {
            *p = map(*p);
        }
    }
    if reversed {
        curve.reverse();
        curve.iter().map(reverse).collect()
    } else {
        curve
    }
}

/// For each edge, the paths that traverse it (ascending, distinct). O(P · max out-degree).
fn edge_paths(g: &InformationGraph, paths: &[Vec<ModuleId>]) -> Vec<Vec<usize>> {
    let n = g.module_count();
    let mut out: Vec<Vec<usize>> = vec![Vec::new(); g.edges().len()];
    for (i, p) in paths.iter().enumerate() {
        for w in p.windows(2) {
            if w[0] >= n || w[1] >= n {
                continue;
            }
            if let Some(e) = g.edge_id(w[0], w[1]) {
                if out[e].last() != Some(&i) {
                    out[e].push(i);
                }
            }
        }
    }
    out
}

/// The edges to reverse so that the graph becomes acyclic with the inputs first: every edge from a
/// module that is not an input into an input (so inputs stay in the first layer), and the edges that
/// close a cycle in a depth-first search from the inputs over the other edges. O(V + E).
///
/// Acyclic: the search makes the remaining edges acyclic; a cycle would have to use a reversed edge
/// out of an input, but an input's only remaining in-edges come from other inputs, so following the
/// cycle backwards from it never leaves the inputs, while the reversed edge leads to a non-input.
fn back_edges(g: &InformationGraph) -> Vec<bool> {
    let n = g.module_count();
    let mut state = vec![0u8; n]; // 0 new, 1 on the stack, 2 done
    let mut back: Vec<bool> = g
        .edges()
        .iter()
        .map(|&(a, b)| g.is_input(b) && !g.is_input(a))
        .collect();
    let roots = g.inputs().iter().copied().chain(0..n);
    for r in roots {
        if state[r] != 0 {
            continue;
        }
        state[r] = 1;
        let mut stack = vec![(r, 0usize)];
        while let Some(&mut (v, ref mut i)) = stack.last_mut() {
            let out = g.out_edges(v);
            if *i < out.len() {
                let e = out[*i];
                *i += 1;
                if back[e] {
                    continue;
                }
                let w = g.edges()[e].1;
                match state[w] {
                    0 => {
                        state[w] = 1;
                        stack.push((w, 0));
                    }
                    1 => back[e] = true,
                    _ => {}
                }
            } else {
                state[v] = 2;
                stack.pop();
            }
        }
    }
    back
}

/// Longest-path layers of the acyclic graph `dag`; outputs without successors go to the last layer.
/// O(V + E).
fn layering(g: &InformationGraph, dag: &[(usize, usize)]) -> Vec<usize> {
    let n = g.module_count();
    let mut indeg = vec![0usize; n];
    let mut succ: Vec<Vec<usize>> = vec![Vec::new(); n];
    for &(a, b) in dag {
        indeg[b] += 1;
        succ[a].push(b);
    }
    let mut layer = vec![0usize; n];
    let mut ready: Vec<usize> = (0..n).rev().filter(|&v| indeg[v] == 0).collect();
    while let Some(v) = ready.pop() {
        for &w in &succ[v] {
            layer[w] = layer[w].max(layer[v] + 1);
            indeg[w] -= 1;
            if indeg[w] == 0 {
                ready.push(w);
            }
        }
    }
    let top = layer.iter().copied().max().unwrap_or(0);
    for &o in g.outputs() {
        if succ[o].is_empty() {
            layer[o] = top;
        }
    }
    layer
}

/// Split every edge into short edges between consecutive layers, through virtual nodes.
fn subdivide(n: usize, layer: &[usize], dag: &[(usize, usize)]) -> Layered {
    let mut lg = Layered {
        layer: layer.to_vec(),
        virt_of: vec![None; n],
        short: Vec::new(),
        succ: vec![Vec::new(); n],
        pred: vec![Vec::new(); n],
        chains: Vec::with_capacity(dag.len()),
        layers: Vec::new(),
        pos: Vec::new(),
    };
    for (e, &(a, b)) in dag.iter().enumerate() {
        let mut chain = Vec::new();
        let mut prev = a;
        for l in layer[a] + 1..layer[b] {
            let v = lg.layer.len();
            lg.layer.push(l);
            lg.virt_of.push(Some(e));
            lg.succ.push(Vec::new());
            lg.pred.push(Vec::new());
            chain.push(lg.add_short(prev, v, e));
            prev = v;
        }
        chain.push(lg.add_short(prev, b, e));
        lg.chains.push(chain);
    }
    let layers = lg.layer.iter().copied().max().map_or(0, |t| t + 1);
    lg.layers = vec![Vec::new(); layers];
    lg.pos = vec![0; lg.layer.len()];
    lg
}

impl Layered {
    fn add_short(&mut self, a: usize, b: usize, e: EdgeId) -> usize {
        let s = self.short.len();
        self.short.push((a, b, e));
        self.succ[a].push(s);
        self.pred[b].push(s);
        s
    }

    fn set_positions(&mut self) {
        for layer in &self.layers {
            for (i, &x) in layer.iter().enumerate() {
                self.pos[x] = i;
            }
        }
    }

    /// Crossings between layers `l` and `l + 1`, by counting inversions with a Fenwick tree.
    /// O(E_l log E_l).
    fn crossings_after(&self, l: usize) -> usize {
        let mut pairs: Vec<(usize, usize)> = self.layers[l]
            .iter()
            .flat_map(|&x| self.succ[x].iter().map(move |&s| (x, s)))
            .map(|(x, s)| (self.pos[x], self.pos[self.short[s].1]))
            .collect();
        pairs.sort_unstable();
        let size = self.layers.get(l + 1).map_or(0, Vec::len);
        let mut tree = vec![0usize; size + 1];
        let mut crossings = 0;
        for (seen, &(_, b)) in pairs.iter().enumerate() {
            // number of earlier pairs with second end ≤ b
            let mut i = b + 1;
            let mut le = 0;
            while i > 0 {
                le += tree[i];
                i &= i - 1;
            }
            crossings += seen - le;
            let mut i = b + 1;
            while i <= size {
                tree[i] += 1;
                i += i & i.wrapping_neg();
            }
        }
        crossings
    }

    /// Crossings caused by `x` standing left of `y` in their layer (their edges to both neighbour
    /// layers). O(deg(x) · deg(y)).
    fn pair_crossings(&self, x: usize, y: usize) -> usize {
        let mut c = 0;
        for (lists, end) in [(&self.succ, 1usize), (&self.pred, 0)] {
            for &s in &lists[x] {
                let px = self.pos[if end == 1 {
                    self.short[s].1
                } else {
                    self.short[s].0
                }];
                for &t in &lists[y] {
                    let py = self.pos[if end == 1 {
                        self.short[t].1
                    } else {
                        self.short[t].0
                    }];
                    if px > py {
                        c += 1;
                    }
                }
            }
        }
        c
    }
}

fn total_crossings(lg: &Layered) -> usize {
    (0..lg.layers.len().saturating_sub(1))
        .map(|l| lg.crossings_after(l))
        .sum()
}

/// Order every layer: depth-first initial order, then barycentre sweeps with transpositions.
fn order(lg: &mut Layered, g: &InformationGraph) {
    // Initial order: depth-first from layer 0 (inputs first, in file order).
    let count = lg.layer.len();
    let mut seen = vec![false; count];
    let mut roots: Vec<usize> = g.inputs().iter().copied().filter(|&v| lg.layer[v] == 0).collect();
    roots.extend((0..g.module_count()).filter(|&v| lg.layer[v] == 0 && !g.is_input(v)));
    roots.extend(0..count);
    for r in roots {
        if seen[r] {
            continue;
        }
        seen[r] = true;
        let mut stack = vec![r];
        while let Some(x) = stack.pop() {
            lg.layers[lg.layer[x]].push(x);
            for &s in lg.succ[x].iter().rev() {
                let y = lg.short[s].1;
                if !seen[y] {
                    seen[y] = true;
                    stack.push(y);
                }
            }
        }
    }
    lg.set_positions();
    let mut best = lg.layers.clone();
    let mut best_c = total_crossings(lg);
    let layers = lg.layers.len();
    for it in 0..24 {
        if best_c == 0 {
            break;
        }
        if it % 2 == 0 {
            for l in 1..layers {
                sort_layer(lg, l, true);
            }
        } else {
            for l in (0..layers.saturating_sub(1)).rev() {
                sort_layer(lg, l, false);
            }
        }
        transpose(lg);
        let c = total_crossings(lg);
        if c < best_c {
            best_c = c;
            best = lg.layers.clone();
        }
    }
    lg.layers = best;
    lg.set_positions();
}

/// Sort layer `l` by the barycentre of neighbours in the layer before (`down`) or after.
fn sort_layer(lg: &mut Layered, l: usize, down: bool) {
    let other = if down { l.wrapping_sub(1) } else { l + 1 };
    let other_len = lg.layers.get(other).map_or(1, Vec::len).max(1) as f64;
    let own_len = lg.layers[l].len().max(1) as f64;
    let mut keyed: Vec<(f64, usize, usize)> = lg.layers[l]
        .iter()
        .map(|&x| {
            let list = if down { &lg.pred[x] } else { &lg.succ[x] };
            let key = if list.is_empty() {
                (lg.pos[x] as f64 + 0.5) / own_len
            } else {
                let sum: f64 = list
                    .iter()
                    .map(|&s| {
                        let y = if down { lg.short[s].0 } else { lg.short[s].1 };
                        (lg.pos[y] as f64 + 0.5) / other_len
                    })
                    .sum();
                sum / list.len() as f64
            };
            (key, lg.pos[x], x)
        })
        .collect();
    keyed.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    lg.layers[l] = keyed.into_iter().map(|(_, _, x)| x).collect();
    for (i, &x) in lg.layers[l].iter().enumerate() {
        lg.pos[x] = i;
    }
}

/// Swap neighbours in a layer while that removes crossings (at most a few passes).
fn transpose(lg: &mut Layered) {
    for _ in 0..6 {
        let mut improved = false;
        for l in 0..lg.layers.len() {
            for i in 0..lg.layers[l].len().saturating_sub(1) {
                let (x, y) = (lg.layers[l][i], lg.layers[l][i + 1]);
                if lg.pair_crossings(y, x) < lg.pair_crossings(x, y) {
                    lg.layers[l].swap(i, i + 1);
                    lg.pos[x] = i + 1;
                    lg.pos[y] = i;
                    improved = true;
                }
            }
        }
        if !improved {
            break;
        }
    }
}

/// Positions across the layers (centres), by repeated constrained least-squares straightening.
fn place_across(lg: &Layered, ext: &[f64], port_out: &[f64], port_in: &[f64], m: &Metrics) -> Vec<f64> {
    let count = lg.layer.len();
    let real = |x: usize| lg.virt_of[x].is_none();
    let gap = |a: usize, b: usize| match (real(a), real(b)) {
        (true, true) => m.node_sep,
        (false, false) => m.virt_sep * 0.7,
        _ => m.virt_sep,
    };
    let sep = |a: usize, b: usize| (ext[a] + ext[b]) / 2.0 + gap(a, b);
    let weight = |s: usize| {
        let (a, b, _) = lg.short[s];
        match (real(a), real(b)) {
            (true, true) => 1.0,
            (false, false) => 8.0,
            _ => 2.0,
        }
    };
    let mut c = vec![0.0; count];
    for layer in &lg.layers {
        let mut at = 0.0;
        for (i, &x) in layer.iter().enumerate() {
            if i > 0 {
                at += sep(layer[i - 1], x);
            }
            c[x] = at;
        }
        for &x in layer {
            c[x] -= at / 2.0;
        }
    }
    let place = |c: &mut Vec<f64>, l: usize, use_pred: bool, use_succ: bool| {
        let layer = &lg.layers[l];
        let mut target = Vec::with_capacity(layer.len());
        let mut w = Vec::with_capacity(layer.len());
        let mut shift = 0.0;
        for (i, &x) in layer.iter().enumerate() {
            if i > 0 {
                shift += sep(layer[i - 1], x);
            }
            let (mut sw, mut swt) = (0.0, 0.0);
            if use_pred {
                for &s in &lg.pred[x] {
                    let y = lg.short[s].0;
                    let t = c[y] + port_out[s] - port_in[s];
                    sw += weight(s);
                    swt += weight(s) * t;
                }
            }
            if use_succ {
                for &s in &lg.succ[x] {
                    let y = lg.short[s].1;
                    let t = c[y] + port_in[s] - port_out[s];
                    sw += weight(s);
                    swt += weight(s) * t;
                }
            }
            if sw == 0.0 {
                target.push(c[x] - shift);
                w.push(1e-3);
            } else {
                target.push(swt / sw - shift);
                w.push(sw);
            }
        }
        let z = isotonic(&target, &w);
        let mut shift = 0.0;
        for (i, &x) in layer.iter().enumerate() {
            if i > 0 {
                shift += sep(layer[i - 1], x);
            }
            c[x] = z[i] + shift;
        }
    };
    let layers = lg.layers.len();
    for _ in 0..16 {
        for l in 1..layers {
            place(&mut c, l, true, false);
        }
        for l in (0..layers.saturating_sub(1)).rev() {
            place(&mut c, l, false, true);
        }
    }
    for _ in 0..8 {
        for l in 0..layers {
            place(&mut c, l, true, true);
        }
        for l in (0..layers).rev() {
            place(&mut c, l, true, true);
        }
    }
    for _ in 0..2 {
        straighten(lg, &mut c, &sep, port_out, port_in);
    }
    let top = (0..count)
        .map(|x| c[x] - ext[x] / 2.0)
        .fold(f64::INFINITY, f64::min);
    let top = if top.is_finite() { top } else { 0.0 };
    for v in &mut c {
        *v += m.margin - top;
    }
    c
}

/// Make the virtual nodes of each long edge share one position wherever their neighbours in the layers
/// allow: the chain is cut into maximal runs whose feasible intervals intersect, and each run is put at
/// the sender's port (if the run starts there and it is feasible), else the receiver's port, else the
/// run's mean clamped to the intersection. Every position stays between its neighbours' limits, so the
/// order and gaps are kept. O(E').
fn straighten(
    lg: &Layered,
    c: &mut [f64],
    sep: &impl Fn(usize, usize) -> f64,
    port_out: &[f64],
    port_in: &[f64],
) {
    let bounds = |c: &[f64], x: usize| {
        let layer = &lg.layers[lg.layer[x]];
        let i = lg.pos[x];
        let lo = if i > 0 {
            c[layer[i - 1]] + sep(layer[i - 1], x)
        } else {
            f64::NEG_INFINITY
        };
        let hi = if i + 1 < layer.len() {
            c[layer[i + 1]] - sep(x, layer[i + 1])
        } else {
            f64::INFINITY
        };
        (lo, hi)
    };
    for chain in &lg.chains {
        if chain.len() < 2 {
            continue;
        }
        let virt: Vec<usize> = chain[1..].iter().map(|&s| lg.short[s].0).collect();
        let first = chain[0];
        let last = chain[chain.len() - 1];
        let start_v = c[lg.short[first].0] + port_out[first];
        let end_v = c[lg.short[last].1] + port_in[last];
        let mut i = 0;
        while i < virt.len() {
            let (mut lo, mut hi) = bounds(c, virt[i]);
            let mut j = i + 1;
            while j < virt.len() {
                let (l2, h2) = bounds(c, virt[j]);
                if lo.max(l2) > hi.min(h2) {
                    break;
                }
                (lo, hi) = (lo.max(l2), hi.min(h2));
                j += 1;
            }
            let inside = |v: f64| v >= lo && v <= hi;
            let target = if i == 0 && inside(start_v) {
                start_v
            } else if j == virt.len() && inside(end_v) {
                end_v
            } else {
                let mean = virt[i..j].iter().map(|&x| c[x]).sum::<f64>() / (j - i) as f64;
                mean.max(lo).min(hi)
            };
            for &x in &virt[i..j] {
                c[x] = target;
            }
            i = j;
        }
    }
}

/// Weighted isotonic (non-decreasing) least-squares fit, by pool-adjacent-violators. O(n).
fn isotonic(target: &[f64], weight: &[f64]) -> Vec<f64> {
    // blocks: (total weight, weighted sum, length)
    let mut blocks: Vec<(f64, f64, usize)> = Vec::with_capacity(target.len());
    for (&t, &w) in target.iter().zip(weight) {
        blocks.push((w, w * t, 1));
        while blocks.len() >= 2 {
            let (w2, s2, n2) = blocks[blocks.len() - 1];
            let (w1, s1, n1) = blocks[blocks.len() - 2];
            if s1 / w1 <= s2 / w2 {
                break;
            }
            blocks.pop();
            *blocks.last_mut().expect("two blocks") = (w1 + w2, s1 + s2, n1 + n2);
        }
    }
    blocks
        .into_iter()
        .flat_map(|(w, s, n)| std::iter::repeat_n(s / w, n))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn isotonic_pools_violators() {
        let z = isotonic(&[1.0, 3.0, 2.0, 4.0], &[1.0; 4]);
        assert_eq!(z, vec![1.0, 2.5, 2.5, 4.0]);
        let z = isotonic(&[5.0, 1.0], &[3.0, 1.0]);
        assert_eq!(z, vec![4.0, 4.0]);
    }
}
