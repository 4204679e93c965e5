//! Minimum-cost flow by the primal-dual method: shortest paths on reduced costs (Dijkstra with
//! potentials), then a maximum flow on the arcs of reduced cost zero (Dinic), phase after phase.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, VecDeque};

/// Capacity treated as infinite.
pub(crate) const INF: i64 = i64::MAX / 4;

/// A network being built: arc `2i` is `u -> v` with a capacity and cost, arc `2i + 1` its residual
/// partner `v -> u` (capacity 0, the opposite cost).
#[derive(Clone, Debug, Default)]
pub(crate) struct CostNetworkBuilder {
    nodes: usize,
    from: Vec<u32>,
    to: Vec<u32>,
    cap: Vec<i64>,
    cost: Vec<i64>,
}

impl CostNetworkBuilder {
    pub(crate) fn new(nodes: usize) -> Self {
        CostNetworkBuilder {
            nodes,
            ..Self::default()
        }
    }

    /// Add the arc `u -> v`. Costs must be non-negative (the potentials start at zero).
    pub(crate) fn add(&mut self, u: usize, v: usize, cap: i64, cost: i64) {
        debug_assert!(cost >= 0);
        self.from.extend([u as u32, v as u32]);
        self.to.extend([v as u32, u as u32]);
        self.cap.extend([cap, 0]);
        self.cost.extend([cost, -cost]);
    }

    /// Freeze the arcs into compressed adjacency lists. O(V + E).
    pub(crate) fn finish(self) -> CostNetwork {
        let n = self.nodes;
        let mut start = vec![0u32; n + 1];
        for &u in &self.from {
            start[u as usize + 1] += 1;
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill: Vec<u32> = start[..n].to_vec();
        let mut adj = vec![0u32; self.from.len()];
        for (a, &u) in self.from.iter().enumerate() {
            adj[fill[u as usize] as usize] = a as u32;
            fill[u as usize] += 1;
        }
        CostNetwork {
            to: self.to,
            cap: self.cap,
            cost: self.cost,
            start,
            adj,
            potential: vec![0; n],
        }
    }
}

/// A frozen network with its residual capacities and node potentials (reduced costs
/// `cost + π(u) − π(v)` stay non-negative on arcs with residual capacity).
#[derive(Clone, Debug)]
pub(crate) struct CostNetwork {
    to: Vec<u32>,
    cap: Vec<i64>,
    cost: Vec<i64>,
    start: Vec<u32>,
    adj: Vec<u32>,
    potential: Vec<i64>,
}

impl CostNetwork {
    fn arcs(&self, u: usize) -> &[u32] {
        &self.adj[self.start[u] as usize..self.start[u + 1] as usize]
    }

    fn reduced(&self, a: usize, u: usize) -> i64 {
        self.cost[a] + self.potential[u] - self.potential[self.to[a] as usize]
    }

    /// Shortest augmenting paths from `s`: update the potentials by the distances (Dijkstra on
    /// reduced costs) and return the cost of a shortest augmenting path to `t`, which every arc of
    /// reduced cost zero now leads along; `None` if `t` cannot be reached. O(E log V).
    pub(crate) fn shortest(&mut self, s: usize, t: usize) -> Option<i64> {
        let n = self.potential.len();
        let mut dist = vec![INF; n];
        dist[s] = 0;
        let mut heap = BinaryHeap::from([Reverse((0i64, s))]);
        while let Some(Reverse((d, u))) = heap.pop() {
            if d > dist[u] {
                continue;
            }
            for &a in self.arcs(u) {
                let a = a as usize;
                if self.cap[a] == 0 {
                    continue;
                }
                let v = self.to[a] as usize;
                let nd = d + self.reduced(a, u);
                if nd < dist[v] {
                    dist[v] = nd;
                    heap.push(Reverse((nd, v)));
                }
            }
        }
        if dist[t] == INF {
            return None;
        }
        // Unreached nodes rise by the largest distance: reduced costs stay non-negative.
        let far = dist.iter().copied().filter(|&d| d < INF).max().unwrap_or(0);
        for (p, &d) in self.potential.iter_mut().zip(&dist) {
            *p += if d < INF { d } else { far };
        }
        Some(self.potential[t] - self.potential[s])
    }

    /// Push up to `limit` units from `s` to `t` along arcs of reduced cost zero (after
    /// [`CostNetwork::shortest`]: each unit costs what it returned); returns the units pushed.
    pub(crate) fn push(&mut self, s: usize, t: usize, limit: i64) -> i64 {
        self.admissible_max_flow(s, t, limit)
    }

    /// Dinic's maximum flow from `s` to `t`, up to `limit`, on the arcs of reduced cost zero.
    fn admissible_max_flow(&mut self, s: usize, t: usize, limit: i64) -> i64 {
        let n = self.potential.len();
        let mut total = 0;
        let mut level = vec![u32::MAX; n];
        let mut ptr = vec![0usize; n];
        let mut path: Vec<usize> = Vec::new();
        while total < limit {
            level.fill(u32::MAX);
            level[s] = 0;
            let mut q = VecDeque::from([s]);
            while let Some(u) = q.pop_front() {
                for &a in self.arcs(u) {
                    let a = a as usize;
                    let v = self.to[a] as usize;
                    if self.cap[a] > 0 && level[v] == u32::MAX && self.reduced(a, u) == 0 {
                        level[v] = level[u] + 1;
                        q.push_back(v);
                    }
                }
            }
            if level[t] == u32::MAX {
                break;
            }
            for (u, p) in ptr.iter_mut().enumerate() {
                *p = self.start[u] as usize;
            }
            // Depth-first augmentations with current-arc pointers (iterative).
            'augment: while total < limit {
                path.clear();
                let mut u = s;
                while u != t {
                    let end = self.start[u + 1] as usize;
                    let mut advanced = false;
                    while ptr[u] < end {
                        let a = self.adj[ptr[u]] as usize;
                        let v = self.to[a] as usize;
                        if self.cap[a] > 0 && level[v] == level[u] + 1 && self.reduced(a, u) == 0 {
                            path.push(a);
                            u = v;
                            advanced = true;
                            break;
                        }
                        ptr[u] += 1;
                    }
                    if !advanced {
                        if u == s {
                            break 'augment;
                        }
                        // Dead end: retreat and skip the arc that led here.
                        level[u] = u32::MAX;
                        let a = path.pop().expect("not at the source");
                        u = self.to[a ^ 1] as usize;
                        ptr[u] += 1;
                    }
                }
                let f = path
                    .iter()
                    .map(|&a| self.cap[a])
                    .min()
                    .unwrap_or(INF)
                    .min(limit - total);
                for &a in &path {
                    self.cap[a] -= f;
                    self.cap[a ^ 1] += f;
                }
                total += f;
            }
        }
        total
    }
}
