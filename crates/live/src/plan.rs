//! From a synthesised parallel model to what each module and the diagnostic tool (DT) need at run time:
//! module images (for `dyndiag-embed`), the exchange tables, the firing order and the per-chain delays.
//!
//! # Execution semantics (the *wave* schedule)
//! Modules fire once per period. Edges are forward or back edges with respect to a fixed firing order
//! (reverse post-order of a depth-first search from the inputs; a back edge goes to a module that fires
//! earlier, i.e. it closes a feedback loop). A module fires period `P` once it holds the period-`P`
//! messages of all its forward in-edges and the period-`P−1` messages of all its back in-edges; it
//! applies them, computes, and sends its period-`P` messages on all out-edges. A word is computed when
//! its message is sent (a snapshot), so a back-edge message sent in period `P` is applied in period
//! `P + 1`.
//!
//! For every chain this realises the model's session table exactly, in *waves*: the test word injected
//! with the input data of period `P` (wave `P`) passes sessions 0, 1, …, n in order, each link is updated
//! once per wave and read once per wave, between its own updates — the only orderings the lifted system
//! depends on. Crossing a back edge costs the wave one period, so the response of wave `P` of chain `j`
//! reaches the DT in period `P + delay_j` (`delay_j` = number of back edges on the chain's path), and the
//! zero-state references of the model (shift 0) are the references of the live system. The unknown phase
//! that the model's cyclic shifts describe is thereby known to the DT: it is `delay_j`.

use dyndiag_embed::{MAGIC, VERSION};
use dyndiag_gf2::BitMatrix;
use dyndiag_parallel::synth::ParallelModel;

/// A peer of an exchange: a module or the diagnostic tool.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize)]
pub enum Peer {
    /// Module `m`.
    Module(usize),
    /// The diagnostic tool.
    Dt,
    /// The supervisor of a multi-process run (it tells the DT when a module's process exits).
    Supervisor,
}

/// One incoming or outgoing exchange of a module, in the module's local numbering.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Port {
    /// The other end.
    pub peer: Peer,
    /// The graph edge (`None` for exchanges with the DT).
    pub edge: Option<usize>,
    /// Whether it is a back edge (applied one period later).
    pub back: bool,
    /// Number of test-word slots.
    pub slots: usize,
}

/// What one module needs at run time.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct NodePlan {
    /// The module's image for [`dyndiag_embed::Image::parse`].
    pub image: Vec<u64>,
    /// In-edges, in image order (the DT last, for an input module).
    pub ins: Vec<Port>,
    /// Out-edges, in image order (the DT last, for an output module).
    pub outs: Vec<Port>,
    /// The chain-links hosted, `(chain, position)`, in local link order.
    pub links: Vec<(usize, usize)>,
    /// The test schedule as each hosted link sees it (same order as `links`).
    pub schedule: Vec<LinkSchedule>,
}

/// When a link must start from the zero state: the waves that begin a test of its chain.
///
/// A link at position `i` of chain `j` processes wave `w` in period `w + delay` (`delay` = back edges on
/// the path up to the link). The chain's tests run back to back in a cycle of `cycle` waves; a test
/// begins at every wave `w` with `w mod cycle` in `starts`. A module zeroes the link before applying that
/// wave's word, whatever arrives — so that a test starts from the zero state even when a fault keeps
/// the reset marker from reaching the link (the model's zero-state semantics, exactly).
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct LinkSchedule {
    /// Periods between a wave's injection and its arrival at this link.
    pub delay: u64,
    /// Length of the chain's test cycle (0: no tests).
    pub cycle: u64,
    /// Offsets in the cycle at which a test begins.
    pub starts: Vec<u64>,
}

impl LinkSchedule {
    /// Whether the link must be zeroed before the update it applies in period `p`, the chain's test
    /// cycle having (re)started at the waves `epochs` (ascending; the cycle starts at wave 0 unless an
    /// epoch says otherwise). O(log epochs + tests).
    pub fn resets_at(&self, p: u64, epochs: &[u64]) -> bool {
        if self.cycle == 0 || p < self.delay {
            return false;
        }
        let w = p - self.delay;
        let e = epoch_of(epochs, w);
        self.starts.contains(&((w - e) % self.cycle))
    }
}

/// The epoch in force at wave `w`: the last of `epochs` (ascending) at or before `w`, else 0.
pub fn epoch_of(epochs: &[u64], w: u64) -> u64 {
    match epochs.partition_point(|&e| e <= w) {
        0 => 0,
        k => epochs[k - 1],
    }
}

/// Where a chain starts and ends at run time.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ChainPlan {
    /// The input module and the slot of its DT in-edge that carries the chain's test word.
    pub input: (usize, usize),
    /// The output module and the slot of its DT out-edge that carries the chain's response.
    pub output: (usize, usize),
    /// Periods between injecting a wave and receiving its response.
    pub delay: usize,
}

/// The run-time plan of a whole model.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Plan {
    /// Module names.
    pub modules: Vec<String>,
    /// Graph edges.
    pub edges: Vec<(usize, usize)>,
    /// Back edges (per graph edge).
    pub back: Vec<bool>,
    /// Firing rank of each module.
    pub rank: Vec<usize>,

    /// Per module.
    pub nodes: Vec<NodePlan>,
    /// Per chain.
    pub chains: Vec<ChainPlan>,
}

/// Firing ranks: reverse post-order of a depth-first search from the inputs (then any module left).
/// O(V + E).
fn firing_ranks(model: &ParallelModel) -> Vec<usize> {
    let n = model.modules.len();
    let mut out: Vec<Vec<usize>> = vec![Vec::new(); n];
    for &(a, b) in &model.edges {
        out[a].push(b);
    }
    let mut seen = vec![false; n];
    let mut post = Vec::with_capacity(n);
    let roots: Vec<usize> = model.inputs.iter().copied().chain(0..n).collect();
    for r in roots {
        if seen[r] {
            continue;
        }
        seen[r] = true;
        let mut stack = vec![(r, 0usize)];
        while let Some(&mut (v, ref mut i)) = stack.last_mut() {
            if let Some(&w) = out[v].get(*i) {
                *i += 1;
                if !seen[w] {
                    seen[w] = true;
                    stack.push((w, 0));
                }
            } else {
                post.push(v);
                stack.pop();
            }
        }
    }
    let mut rank = vec![0; n];
    for (k, &v) in post.iter().rev().enumerate() {
        rank[v] = k;
    }
    rank
}

fn rows(m: &BitMatrix) -> impl Iterator<Item = u64> + '_ {
    (0..m.rows()).map(|r| m.row_words(r).first().copied().unwrap_or(0))
}

impl Plan {
    /// Build the plan of a model. O(V + E + total path length · log).
    pub fn new(model: &ParallelModel) -> Self {
        let n = model.modules.len();
        let rank = firing_ranks(model);
        let back: Vec<bool> = model.edges.iter().map(|&(a, b)| rank[a] >= rank[b]).collect();
        let edge_index: std::collections::HashMap<(usize, usize), usize> =
            model.edges.iter().enumerate().map(|(i, &e)| (e, i)).collect();
        // Local link numbering: (chain, position) in order, per hosting module.
        let mut links: Vec<Vec<(usize, usize)>> = vec![Vec::new(); n];
        for c in &model.chains {
            for (i, &m) in c.path.iter().enumerate() {
                links[m].push((c.id, i));
            }
        }
        let local = |m: usize, key: (usize, usize)| links[m].binary_search(&key).expect("hosted link");
        let mut nodes = Vec::with_capacity(n);
        let mut chain_in = vec![(0, 0); model.chains.len()];
        let mut chain_out = vec![(0, 0); model.chains.len()];
        for m in 0..n {
            // (port, slot links)
            let mut ins: Vec<(Port, Vec<usize>)> = Vec::new();
            let mut outs: Vec<(Port, Vec<usize>)> = Vec::new();
            for (e, &(a, b)) in model.edges.iter().enumerate() {
                if b == m {
                    let slots: Vec<usize> = links[m]
                        .iter()
                        .filter(|&&(j, i)| i > 0 && model.chains[j].path[i - 1] == a)
                        .map(|&key| local(m, key))
                        .collect();
                    ins.push((
                        Port {
                            peer: Peer::Module(a),
                            edge: Some(e),
                            back: back[e],
                            slots: slots.len(),
                        },
                        slots,
                    ));
                }
                if a == m {
                    let slots: Vec<usize> = links[m]
                        .iter()
                        .filter(|&&(j, i)| model.chains[j].path.get(i + 1) == Some(&b))
                        .map(|&key| local(m, key))
                        .collect();
                    outs.push((
                        Port {
                            peer: Peer::Module(b),
                            edge: Some(e),
                            back: back[e],
                            slots: slots.len(),
                        },
                        slots,
                    ));
                }
            }
            if model.inputs.contains(&m) {
                let slots: Vec<usize> = links[m]
                    .iter()
                    .filter(|&&(_, i)| i == 0)
                    .map(|&key| local(m, key))
                    .collect();
                for (k, &l) in slots.iter().enumerate() {
                    chain_in[links[m][l].0] = (m, k);
                }
                ins.push((
                    Port {
                        peer: Peer::Dt,
                        edge: None,
                        back: false,
                        slots: slots.len(),
                    },
                    slots,
                ));
            }
            if model.outputs.contains(&m) {
                let slots: Vec<usize> = links[m]
                    .iter()
                    .filter(|&&(j, i)| i + 1 == model.chains[j].path.len())
                    .map(|&key| local(m, key))
                    .collect();
                for (k, &l) in slots.iter().enumerate() {
                    chain_out[links[m][l].0] = (m, k);
                }
                outs.push((
                    Port {
                        peer: Peer::Dt,
                        edge: None,
                        back: false,
                        slots: slots.len(),
                    },
                    slots,
                ));
            }
            // The image.
            let (d, q) = (model.dims.state, model.dims.word);
            let mut image = vec![
                MAGIC,
                VERSION,
                d as u64,
                q as u64,
                links[m].len() as u64,
                ins.len() as u64,
                outs.len() as u64,
            ];
            let offsets_at = image.len();
            image.resize(offsets_at + ins.len() + outs.len(), 0);
            for &(j, i) in &links[m] {
                let link = &model.chains[j].links[i];
                image.extend(rows(&link.f));
                image.extend(rows(&link.g));
                image.extend(rows(&link.h));
            }
            for (k, (_, slots)) in ins.iter().chain(outs.iter()).enumerate() {
                image[offsets_at + k] = image.len() as u64;
                image.push(slots.len() as u64);
                image.extend(slots.iter().map(|&l| l as u64));
            }
            let schedule = links[m]
                .iter()
                .map(|&(j, i)| {
                    let path = &model.chains[j].path;
                    let delay = path[..=i]
                        .windows(2)
                        .filter(|w| back[edge_index[&(w[0], w[1])]])
                        .count() as u64;
                    let mut starts = Vec::new();
                    let mut at = 0u64;
                    for t in &model.tests[j] {
                        starts.push(at);
                        at += t.len() as u64;
                    }
                    LinkSchedule {
                        delay,
                        cycle: at,
                        starts,
                    }
                })
                .collect();
            nodes.push(NodePlan {
                image,
                ins: ins.into_iter().map(|(p, _)| p).collect(),
                outs: outs.into_iter().map(|(p, _)| p).collect(),
                links: links[m].clone(),
                schedule,
            });
        }
        let chains = model
            .chains
            .iter()
            .map(|c| ChainPlan {
                input: chain_in[c.id],
                output: chain_out[c.id],
                delay: c
                    .path
                    .windows(2)
                    .filter(|w| back[edge_index[&(w[0], w[1])]])
                    .count(),
            })
            .collect();
        Plan {
            modules: model.modules.clone(),
            edges: model.edges.clone(),
            back,
            rank,
            nodes,
            chains,
        }
    }
}
