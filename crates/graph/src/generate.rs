//! Reproducible synthetic information graphs, for tests and benchmarks.
//!
//! The random source is [`SplitMix64`] (`dyndiag_rng`), seeded with the parameters' `seed`: named
//! and fixed, so a seed gives the same graph on every platform and version.

use dyndiag_rng::SplitMix64;

use crate::graph::{InformationGraph, ModuleId};

/// Parameters of [`layered`].
#[derive(Clone, Debug)]
pub struct Layered {
    /// Number of modules (at least 2).
    pub modules: usize,
    /// Number of layers (at least 2); modules are spread evenly, the first layer are inputs, the last outputs.
    pub layers: usize,
    /// Out-edges of each module outside the last layer, to distinct modules of the next layer.
    pub out_degree: usize,
    /// Probability that a module also gets a feedback edge to a random module of the previous layer
    /// (creates cycles, like a filter correcting an inertial system).
    pub feedback: f64,
    /// Seed of the SplitMix64 source.
    pub seed: u64,
}

impl Layered {
    /// `modules` modules in ⌈√modules⌉ layers, out-degree 2, no feedback.
    pub fn square(modules: usize, seed: u64) -> Self {
        Layered {
            modules,
            layers: (modules as f64).sqrt().ceil().max(2.0) as usize,
            out_degree: 2,
            feedback: 0.0,
            seed,
        }
    }
}

/// A layered information graph: every module of layer `l` sends to `out_degree` distinct modules of layer
/// `l + 1`; a module of layer `l + 1` that nobody sends to receives from one random module of layer `l`.
/// The average out-degree is therefore slightly above `out_degree` (about 2.1 for 2).
///
/// # Complexity
/// O(V · out_degree) time and memory.
pub fn layered(p: &Layered) -> InformationGraph {
    let n = p.modules.max(2);
    let layers = p.layers.clamp(2, n);
    let mut rng = SplitMix64(p.seed);
    let bounds: Vec<usize> = (0..=layers).map(|l| l * n / layers).collect();
    let mut edges: Vec<(ModuleId, ModuleId)> = Vec::new();
    for l in 0..layers - 1 {
        let (lo, hi) = (bounds[l], bounds[l + 1]);
        let (nlo, nhi) = (bounds[l + 1], bounds[l + 2]);
        let width = nhi - nlo;
        let mut has_in = vec![false; width];
        for m in lo..hi {
            let k = p.out_degree.min(width);
            let mut chosen: Vec<usize> = Vec::with_capacity(k);
            while chosen.len() < k {
                let t = rng.below(width);
                if !chosen.contains(&t) {
                    chosen.push(t);
                }
            }
            for t in chosen {
                has_in[t] = true;
                edges.push((m, nlo + t));
            }
            if l > 0 && rng.chance(p.feedback) {
                let (plo, phi) = (bounds[l - 1], bounds[l]);
                edges.push((m, plo + rng.below(phi - plo)));
            }
        }
        for (t, &h) in has_in.iter().enumerate() {
            if !h {
                edges.push((lo + rng.below(hi - lo), nlo + t));
            }
        }
    }
    edges.sort_unstable();
    edges.dedup();
    let names = (0..n).map(|i| format!("M{i}")).collect();
    let inputs = (bounds[0]..bounds[1]).collect();
    let outputs = (bounds[layers - 1]..bounds[layers]).collect();
    InformationGraph::from_indices(names, inputs, outputs, edges)
        .expect("layered graphs put every module on an input→output walk")
}

/// Parameters of [`tangled`].
#[derive(Clone, Debug)]
pub struct Tangled {
    /// Number of modules (at least 2).
    pub modules: usize,
    /// Number of input modules (at least 1).
    pub inputs: usize,
    /// Number of output modules (at least 1); they are chosen among all modules, inputs included.
    pub outputs: usize,
    /// Random edges added between any two distinct modules (feedback loops, outputs feeding others).
    pub extra_edges: usize,
    /// Seed of the SplitMix64 source.
    pub seed: u64,
}

/// An information graph with the shapes real control software has and layered graphs lack: outputs
/// that also send to other modules, outputs inside feedback loops, modules that are both input and
/// output, and random back edges. Every module is reached from an input (each module after the inputs
/// receives from an earlier one) and reaches an output (a module that does not gets an edge to one),
/// so every edge lies on an input→output walk; every output sends to at least one other module.
///
/// # Complexity
/// O(V · (V + E)) time (the co-reachability repair), O(V + E) memory; meant for test families of
/// small graphs.
pub fn tangled(p: &Tangled) -> InformationGraph {
    let n = p.modules.max(2);
    let k_in = p.inputs.clamp(1, n - 1);
    let k_out = p.outputs.clamp(1, n);
    let mut rng = SplitMix64(p.seed);
    let mut edges: Vec<(ModuleId, ModuleId)> = Vec::new();
    for m in k_in..n {
        edges.push((rng.below(m), m));
    }
    let mut outputs: Vec<ModuleId> = Vec::with_capacity(k_out);
    while outputs.len() < k_out {
        let m = rng.below(n);
        if !outputs.contains(&m) {
            outputs.push(m);
        }
    }
    outputs.sort_unstable();
    for &o in &outputs {
        let mut t = rng.below(n - 1);
        if t >= o {
            t += 1;
        }
        edges.push((o, t));
    }
    for _ in 0..p.extra_edges {
        let a = rng.below(n);
        let mut b = rng.below(n - 1);
        if b >= a {
            b += 1;
        }
        edges.push((a, b));
    }
    // Every module must reach an output: repair those that do not with an edge to a random output.
    loop {
        let mut reach = vec![false; n];
        for &o in &outputs {
            reach[o] = true;
        }
        let mut changed = true;
        while changed {
            changed = false;
            for &(a, b) in &edges {
                if reach[b] && !reach[a] {
                    reach[a] = true;
                    changed = true;
                }
            }
        }
        let Some(m) = (0..n).find(|&m| !reach[m]) else {
            break;
        };
        let o = outputs[rng.below(outputs.len())];
        let o = if o == m {
            outputs.iter().copied().find(|&x| x != m).unwrap_or((m + 1) % n)
        } else {
            o
        };
        edges.push((m, o));
    }
    edges.sort_unstable();
    edges.dedup();
    let names = (0..n).map(|i| format!("M{i}")).collect();
    InformationGraph::from_indices(names, (0..k_in).collect(), outputs, edges)
        .expect("tangled graphs put every module on an input→output walk")
}

/// The complete digraph on `n` modules (at least 2): every ordered pair of distinct modules an edge,
/// `n (n − 1)` edges; module 0 (`M0`) is the only input and module `n − 1` the only output. One strongly
/// connected component: the unbounded minimum cover is a single walk through every edge, the case that
/// bounding the walk length is for.
///
/// # Complexity
/// O(n²) time and memory.
pub fn complete(n: usize) -> InformationGraph {
    let n = n.max(2);
    let edges = (0..n)
        .flat_map(|a| (0..n).filter(move |&b| b != a).map(move |b| (a, b)))
        .collect();
    let names = (0..n).map(|i| format!("M{i}")).collect();
    InformationGraph::from_indices(names, vec![0], vec![n - 1], edges)
        .expect("a complete digraph puts every module on an input→output walk")
}
