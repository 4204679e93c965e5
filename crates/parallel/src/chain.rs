//! Links and chains over GF(2), and their periodically non-stationary behaviour.
//!
//! Normative semantics (`docs/parallel-model.md`, "Chains and sessions"). A chain of `n` links, link `i` (0-based here):
//!
//! ```text
//! x_i(k+1) = f_i x_i(k) + g_i u_i(k),   y_i(k) = h_i x_i(k)      over GF(2)
//! ```
//!
//! performs `N = n + 1` exchange sessions per period, one per time step:
//!
//! | session σ | exchange | effect |
//! |---|---|---|
//! | 0 | DT → link 0 | `x_0 ← f_0 x_0 + g_0 u` (u: the test word of this period) |
//! | i, 1 ≤ i ≤ n−1 | link i−1 → link i | `x_i ← f_i x_i + g_i h_{i−1} x_{i−1}` |
//! | n | link n−1 → DT | `y = h_{n−1} x_{n−1}`, the response word of this period |
//!
//! Under cyclic shift `s`, step `k` of a period executes session `(k + s) mod N`.

use dyndiag_gf2::{BitMatrix, BitVec};

/// Word dimensions of every link: state `d`, input `q` and output `p`, with `q = p` (words are passed on).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct WordDims {
    /// State dimension `d` of a link.
    pub state: usize,
    /// Input and output word length `q = p`.
    pub word: usize,
}

/// One dynamic link `(f, g, h)`, hosted by a module.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Link {
    /// The module that hosts the link (index into the graph's modules).
    pub module: usize,
    /// Dynamics, `d × d`.
    pub f: BitMatrix,
    /// Input map, `d × q`.
    pub g: BitMatrix,
    /// Output map, `p × d`.
    pub h: BitMatrix,
}

/// One of the three matrices of a link.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LinkMatrix {
    /// `f`
    F,
    /// `g`
    G,
    /// `h`
    H,
}

impl Link {
    /// The matrix `which`.
    pub fn matrix(&self, which: LinkMatrix) -> &BitMatrix {
        match which {
            LinkMatrix::F => &self.f,
            LinkMatrix::G => &self.g,
            LinkMatrix::H => &self.h,
        }
    }
    /// The matrix `which`, mutably.
    pub fn matrix_mut(&mut self, which: LinkMatrix) -> &mut BitMatrix {
        match which {
            LinkMatrix::F => &mut self.f,
            LinkMatrix::G => &mut self.g,
            LinkMatrix::H => &mut self.h,
        }
    }
}

/// A chain: the links of one computational path, one per module visit.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Chain {
    /// Chain number (its index in the model).
    pub id: usize,
    /// The computational path (module ids), one module per link.
    pub path: Vec<usize>,
    /// The links, in path order.
    pub links: Vec<Link>,
}

impl Chain {
    /// Number of links `n`.
    pub fn len(&self) -> usize {
        self.links.len()
    }
    /// Whether the chain has no links (never true for a synthesised chain).
    pub fn is_empty(&self) -> bool {
        self.links.is_empty()
    }
    /// Number of sessions per period, `N = n + 1`.
    pub fn sessions(&self) -> usize {
        self.links.len() + 1
    }
    /// State dimension `D = n · d`.
    pub fn state_dim(&self) -> usize {
        self.links.iter().map(|l| l.f.rows()).sum()
    }
}

/// Where the word of an update comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Source {
    /// The DT's test word of this period.
    Input,
    /// `h_r x_r` of link `r`.
    Link(usize),
}

/// One elementary operation of a session.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Op {
    /// `x_target ← f_target x_target + g_target w`, `w` from `src`.
    Update {
        /// Receiving link.
        target: usize,
        /// Where the word comes from.
        src: Source,
    },
    /// The response word `y = h_src x_src` goes to the DT.
    Output {
        /// Sending link.
        src: usize,
    },
}

/// What a chain does in each session of a period (in shift-0 order): `sessions[σ]` is the list of
/// operations executed in the time step of session σ (empty: the exchange is lost; two: duplicated).
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Program {
    /// Operations per session.
    pub sessions: Vec<Vec<Op>>,
}

impl Program {
    /// The fault-free program of a chain of `n` links (the session table).
    pub fn nominal(n: usize) -> Self {
        let mut sessions = Vec::with_capacity(n + 1);
        sessions.push(vec![Op::Update {
            target: 0,
            src: Source::Input,
        }]);
        for i in 1..n {
            sessions.push(vec![Op::Update {
                target: i,
                src: Source::Link(i - 1),
            }]);
        }
        sessions.push(vec![Op::Output { src: n - 1 }]);
        Program { sessions }
    }
}

/// The state of a chain: one vector per link.
pub type ChainState = Vec<BitVec>;

/// The zero state of links `links`.
pub fn zero_state(links: &[Link]) -> ChainState {
    links.iter().map(|l| BitVec::zeros(l.f.rows())).collect()
}

/// Execute one operation on `state`; returns the response word if the operation is an output.
pub fn execute(links: &[Link], op: Op, state: &mut ChainState, u: &BitVec) -> Option<BitVec> {
    match op {
        Op::Update { target, src } => {
            let w = match src {
                Source::Input => u.clone(),
                Source::Link(r) => links[r].h.mul_vec(&state[r]),
            };
            let l = &links[target];
            let mut x = l.f.mul_vec(&state[target]);
            x ^= &l.g.mul_vec(&w);
            state[target] = x;
            None
        }
        Op::Output { src } => Some(links[src].h.mul_vec(&state[src])),
    }
}

/// One period under shift `s`: executes sessions `s, s+1, …, N−1, 0, …, s−1` and returns the response
/// word (the word of the session-n step; all-zero if that exchange is lost).
///
/// Complexity: O(N · d · max(d, q) / 64) word operations for d, q ≤ 64.
pub fn period(links: &[Link], program: &Program, shift: usize, state: &mut ChainState, u: &BitVec) -> BitVec {
    let n_sessions = program.sessions.len();
    let word = links.last().map_or(0, |l| l.h.rows());
    let mut y = BitVec::zeros(word);
    for k in 0..n_sessions {
        let sigma = (k + shift) % n_sessions;
        for &op in &program.sessions[sigma] {
            if let Some(out) = execute(links, op, state, u) {
                if sigma == n_sessions - 1 {
                    y = out;
                }
            }
        }
    }
    y
}

/// Simulate a chain (possibly faulty: any links and program) from the zero state under shift `s`,
/// one input word per period; returns one response word per period. This is the plain, one machine at a
/// time simulator — the reference semantics that the bit-parallel simulator is checked against.
///
/// Complexity: O(L · N · d²/64) word operations for `L` periods.
pub fn simulate(links: &[Link], program: &Program, shift: usize, inputs: &[BitVec]) -> Vec<BitVec> {
    let mut state = zero_state(links);
    inputs
        .iter()
        .map(|u| period(links, program, shift, &mut state, u))
        .collect()
}

/// The lifted per-period system of a chain: `X(p+1) = A X(p) + B u(p)`, `y(p) = C X(p) + D u(p)`, with `X`
/// the chain state at period boundaries (links stacked in order).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Lifted {
    /// `D × D`
    pub a: BitMatrix,
    /// `D × q`
    pub b: BitMatrix,
    /// `p × D`
    pub c: BitMatrix,
    /// `p × q` (the direct term: non-zero only under shift 0)
    pub d: BitMatrix,
}

fn stack(state: &ChainState) -> BitVec {
    let mut v = BitVec::zeros(0);
    for x in state {
        v.extend(x);
    }
    v
}

fn unstack(links: &[Link], v: &BitVec) -> ChainState {
    let mut at = 0;
    links
        .iter()
        .map(|l| {
            let d = l.f.rows();
            let x = v.slice(at, d);
            at += d;
            x
        })
        .collect()
}

/// Lift a chain (any links and program) to its per-period system under shift `s`, by running one period
/// from each unit state and each unit input (the period map is linear).
///
/// Complexity: O((D + q) · N · d²/64) word operations.
pub fn lift(links: &[Link], program: &Program, shift: usize) -> Lifted {
    let dim: usize = links.iter().map(|l| l.f.rows()).sum();
    let q = links.first().map_or(0, |l| l.g.cols());
    let p = links.last().map_or(0, |l| l.h.rows());
    let mut a = BitMatrix::zeros(dim, dim);
    let mut c = BitMatrix::zeros(p, dim);
    let zero_u = BitVec::zeros(q);
    for k in 0..dim {
        let mut e = BitVec::zeros(dim);
        e.set(k, true);
        let mut state = unstack(links, &e);
        let y = period(links, program, shift, &mut state, &zero_u);
        let next = stack(&state);
        for r in next.iter_ones() {
            a.set(r, k, true);
        }
        for r in y.iter_ones() {
            c.set(r, k, true);
        }
    }
    let mut b = BitMatrix::zeros(dim, q);
    let mut d = BitMatrix::zeros(p, q);
    for j in 0..q {
        let mut u = BitVec::zeros(q);
        u.set(j, true);
        let mut state = zero_state(links);
        let y = period(links, program, shift, &mut state, &u);
        for r in stack(&state).iter_ones() {
            b.set(r, j, true);
        }
        for r in y.iter_ones() {
            d.set(r, j, true);
        }
    }
    Lifted { a, b, c, d }
}

impl Lifted {
    /// State dimension.
    pub fn dim(&self) -> usize {
        self.a.rows()
    }

    /// The first period at which the zero-state responses of `self` and `other` can differ, or `None` if
    /// they are input/output equivalent (equal for every input sequence).
    ///
    /// Period 0 differs iff the direct terms differ; period `t ≥ 1` iff the Markov parameters
    /// `C A^{t−1} B` differ. Both systems are linear of dimensions `D₁`, `D₂`, so their difference system
    /// has dimension `D₁ + D₂`, and by Cayley–Hamilton (valid over any field) it is zero iff its first
    /// `D₁ + D₂` Markov parameters are: comparing periods `0 ..= D₁ + D₂` decides equivalence exactly.
    ///
    /// Complexity: O((D₁ + D₂) · D² · q / 64) word operations.
    pub fn first_difference(&self, other: &Lifted) -> Option<usize> {
        if self.d != other.d {
            return Some(0);
        }
        let mut x1 = self.b.clone();
        let mut x2 = other.b.clone();
        let horizon = self.dim() + other.dim();
        for t in 1..=horizon {
            if self.c.mul(&x1) != other.c.mul(&x2) {
                return Some(t);
            }
            x1 = self.a.mul(&x1);
            x2 = other.a.mul(&x2);
        }
        None
    }
}
