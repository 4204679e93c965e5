//! Fault detection by propagating a single fault's perturbation through the downstream links.
//!
//! # The idea
//! Seen period by period (shift 0, from the zero state), a chain is a series connection of linear
//! time-invariant systems over GF(2): link `i` receives the word sequence `v_i` (the test input for link 0,
//! the output `w_{i−1}` of the previous link otherwise) and produces `w_i(p) = h_i x_i(p+1)` with
//! `x_i(p+1) = f_i x_i(p) + g_i v_i(p)`, i.e. the impulse response `K_i(t) = h_i f_i^t g_i`. A single fault of
//! the class changes one session or one link, and in every case (see [`Propagator::detect`]) the faulty
//! response is either the all-zero word sequence, or a nominal signal of the chain, or the nominal
//! downstream links `j+1 … n−1` driven by a signal that differs from the nominal `w_j` by a *local
//! perturbation* `e` computable from the nominal signals and at most one link. Linearity over GF(2) gives
//! `Δy = S_j(e)`, where `S_j` is the series connection of the downstream links. No chain is re-simulated
//! per fault and no state matrix of the whole chain is formed.
//!
//! # Regular links
//! Let `ρ_i` be the first `t` with `K_i(t) ≠ 0` (`ρ_i ≤ d − 1` by Cayley–Hamilton, or `K_i ≡ 0`). A link
//! is *regular* if `K_i ≡ 0` or its leading coefficient `K_i(ρ_i)` is an invertible `q × q` matrix; every
//! link with one-bit words is, and so is every link [`crate::synth::draw_chain`] draws (its transfer
//! matrix is `diag(z^{1−m}/(1 + …))`, leading coefficient the identity). Then `S_j` is `z^{−R_j}` times a
//! causal operator with invertible leading coefficient, `R_j = Σ_{i>j} ρ_i`, so **the first period at
//! which `Δy ≠ 0` is exactly `R_j + (first period at which e ≠ 0)`** (or never if some downstream link is
//! zero). A chain with a non-regular link is simulated directly by the callers instead
//! ([`Propagator::is_regular`]).
//!
//! # Cost
//! One nominal simulation per test: O(n · L · (d + q)) word operations for `n` links and `L` periods,
//! memory `(n + 1) · L · q` bits. Then, per fault: O(1) table look-ups for lost exchanges, bit flips
//! (whose perturbation is a one-bit nominal signal times a fixed response, so its first non-zero period
//! is a sum of two precomputed numbers) and the wrong sources that silence the chain; for the other wrong
//! sources, a comparison of two stored signals from the first period at which either is non-zero
//! (O(1) when they first become non-zero at different periods, else a scan of packed words up to the
//! first difference); for a wrong receiver or a duplicated exchange, a simulation of one modified link
//! from the first period its input is non-zero until its output first differs from the nominal one
//! (usually a few periods, at most `L`). The faults number O(n² + n d²), so a whole test costs about
//! O(n L (d + q) + n² + n d²), against the O(n² · L · n d(d + q) / 64) of whole-chain bit-parallel fault
//! simulation.
//!
//! Reference: the perturbation is the classical "fault effect" of concurrent fault simulation
//! (E. G. Ulrich, T. Baker, Computer 7(4), 1974), here propagated in closed form through linear links;
//! the first-period rule is the valuation of a product of power series with invertible leading
//! coefficient (e.g. T. Kailath, *Linear Systems*, 1980, §6 on the Smith–McMillan form at infinity).

use dyndiag_gf2::{BitMatrix, BitVec};

use crate::chain::{Chain, LinkMatrix};
use crate::fault::Fault;

/// "Never" (no non-zero period), kept far from overflow when periods are added to it.
pub const NEVER: usize = usize::MAX / 4;

#[inline]
fn add(a: usize, b: usize) -> usize {
    if a >= NEVER || b >= NEVER { NEVER } else { a + b }
}

/// Row masks of a matrix with at most 64 columns.
fn rows_of(m: &BitMatrix) -> Vec<u64> {
    (0..m.rows())
        .map(|r| m.row_words(r).first().copied().unwrap_or(0))
        .collect()
}

/// `A x` for `A` given by row masks and `x` packed in one word.
#[inline]
fn mv(rows: &[u64], x: u64) -> u64 {
    let mut out = 0u64;
    for (r, &row) in rows.iter().enumerate() {
        out |= u64::from((row & x).count_ones() & 1) << r;
    }
    out
}

/// A link's matrices as row masks, with the two variants the addressing faults need.
#[derive(Clone, Debug)]
struct LinkRows {
    f: Vec<u64>,
    g: Vec<u64>,
    h: Vec<u64>,
    /// `f²`: the state map of a link updated twice per period.
    f2: Vec<u64>,
    /// `f g`: input map of a link that receives a word early and updates again with a zero word.
    fg: Vec<u64>,
    /// `(f + I) g`: input map of a link that executes its session twice with the same word.
    f1g: Vec<u64>,
}

/// A word sequence, `q` bits per period, packed (period `p` at bit offset `p · q`).
#[derive(Clone, Debug, Default)]
struct Packed {
    words: Vec<u64>,
}

impl Packed {
    fn zeros(periods: usize, q: usize) -> Self {
        Packed {
            words: vec![0; (periods * q).div_ceil(64) + 1],
        }
    }
    #[inline]
    fn get(&self, p: usize, q: usize) -> u64 {
        let bit = p * q;
        let (w, o) = (bit / 64, bit % 64);
        let mask = if q == 64 { !0 } else { (1u64 << q) - 1 };
        let lo = self.words[w] >> o;
        let v = if o + q > 64 {
            lo | (self.words[w + 1] << (64 - o))
        } else {
            lo
        };
        v & mask
    }
    #[inline]
    fn set(&mut self, p: usize, q: usize, v: u64) {
        let bit = p * q;
        let (w, o) = (bit / 64, bit % 64);
        self.words[w] |= v << o;
        if o + q > 64 {
            self.words[w + 1] |= v >> (64 - o);
        }
    }
}

/// The nominal response of a chain to one test: every link's input and output word sequences and the
/// first period at which each signal and each state component is non-zero.
#[derive(Clone, Debug)]
pub struct Response {
    len: usize,
    q: usize,
    /// `sig[0]` = the test input, `sig[i + 1]` = `w_i`, the output of link `i` (so `sig[i]` is the input
    /// of link `i` and `sig[n]` the chain's response).
    sig: Vec<Packed>,
    /// First non-zero period of each `sig[k]` ([`NEVER`] if none).
    first: Vec<usize>,
    /// `first_x[i · d + c]`: first `s` with `x_{i,c}(s) = 1` (states at period boundaries, `s ≤ L`).
    first_x: Vec<usize>,
    /// `first_v[i · q + c]`: first period with component `c` of link `i`'s input non-zero.
    first_v: Vec<usize>,
}

impl Response {
    /// Test length in periods.
    pub fn len(&self) -> usize {
        self.len
    }
    /// Whether the test has no periods.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// The chain's fault-free response words, one per period.
    pub fn output(&self) -> Vec<BitVec> {
        let y = &self.sig[self.sig.len() - 1];
        (0..self.len)
            .map(|p| BitVec::from_words(self.q, &[y.get(p, self.q)]))
            .collect()
    }
    /// Whether the response word of period `p` equals `word`.
    pub fn output_is(&self, p: usize, word: &BitVec) -> bool {
        let y = &self.sig[self.sig.len() - 1];
        word.len() == self.q && word.words().first().copied().unwrap_or(0) == y.get(p, self.q)
    }

    /// First period `p < limit` at which `sig[a]` and `sig[b]` differ ([`NEVER`] if none): O(1) if they
    /// first become non-zero at different periods, else a scan of the packed words from there.
    fn first_diff(&self, a: usize, b: usize, limit: usize) -> usize {
        let (fa, fb) = (self.first[a], self.first[b]);
        if fa != fb {
            let p = fa.min(fb);
            return if p < limit { p } else { NEVER };
        }
        if fa >= limit {
            return NEVER;
        }
        // Both first non-zero at `fa`: scan the packed words from there.
        let q = self.q;
        let (sa, sb) = (&self.sig[a].words, &self.sig[b].words);
        let start_bit = fa * q;
        let end_bit = limit.min(self.len) * q;
        let mut w = start_bit / 64;
        let mut mask = !0u64 << (start_bit % 64);
        while w * 64 < end_bit {
            let diff = (sa[w] ^ sb[w]) & mask;
            if diff != 0 {
                let bit = w * 64 + diff.trailing_zeros() as usize;
                return if bit < end_bit { bit / q } else { NEVER };
            }
            mask = !0;
            w += 1;
        }
        NEVER
    }
}

/// A chain prepared for fault detection by perturbation propagation.
#[derive(Clone, Debug)]
pub struct Propagator {
    n: usize,
    d: usize,
    q: usize,
    links: Vec<LinkRows>,
    /// `suffix[j]` = `R_j` = Σ_{i>j} ρ_i, the delay of the downstream links `j+1 … n−1` (`suffix[n−1] = 0`);
    /// [`NEVER`] if one of them has a zero transfer function. `suffix[n]` is the whole chain's delay
    /// (kept for the horizon heuristics).
    suffix: Vec<usize>,
    /// `kappa_f[i][r · d + c]`: first `t < d` with `h_i (f_i + E_rc)^t e_r ≠ 0`, else [`NEVER`].
    kappa_f: Vec<Vec<usize>>,
    /// `kappa_g[i][r]`: first `t < d` with `h_i f_i^t e_r ≠ 0`, else [`NEVER`].
    kappa_g: Vec<Vec<usize>>,
    /// The first link whose leading Markov parameter is singular, if any.
    irregular: Option<usize>,
}

impl Propagator {
    /// Prepare `chain`: the links' row masks, delays `ρ_i` and leading coefficients, and the per-entry
    /// constants of the bit flips. O(n · d² · (d + q)) word operations.
    ///
    /// # Panics
    /// If a link's state or word dimension exceeds 64 (synthesis and the model reader refuse those).
    pub fn new(chain: &Chain) -> Self {
        let n = chain.len();
        let d = chain.links[0].f.rows();
        let q = chain.links[0].g.cols();
        assert!(d <= 64 && q <= 64, "perturbation propagation needs d, q <= 64");
        let mut links = Vec::with_capacity(n);
        let mut rho = Vec::with_capacity(n);
        let mut irregular = None;
        let mut kappa_f = Vec::with_capacity(n);
        let mut kappa_g = Vec::with_capacity(n);
        for (li, l) in chain.links.iter().enumerate() {
            let f2 = l.f.mul(&l.f);
            let fg = l.f.mul(&l.g);
            let f1g = fg.add(&l.g);
            let rows = LinkRows {
                f: rows_of(&l.f),
                g: rows_of(&l.g),
                h: rows_of(&l.h),
                f2: rows_of(&f2),
                fg: rows_of(&fg),
                f1g: rows_of(&f1g),
            };
            // ρ and the leading coefficient h f^ρ g.
            let mut m = l.g.clone();
            let mut r = NEVER;
            for t in 0..d {
                let k = l.h.mul(&m);
                if !k.is_zero() {
                    r = t;
                    if k.rank() < q && irregular.is_none() {
                        irregular = Some(li);
                    }
                    break;
                }
                m = l.f.mul(&m);
            }
            rho.push(r);
            // κ_g: h f^t e_r, per r.
            let kg: Vec<usize> = (0..d)
                .map(|row| {
                    let mut v = 1u64 << row;
                    for t in 0..d {
                        if mv(&rows.h, v) != 0 {
                            return t;
                        }
                        v = mv(&rows.f, v);
                    }
                    NEVER
                })
                .collect();
            // κ_f: h (f + E_rc)^t e_r, per (r, c).
            let mut kf = vec![NEVER; d * d];
            for row in 0..d {
                for col in 0..d {
                    let mut v = 1u64 << row;
                    for t in 0..d {
                        if mv(&rows.h, v) != 0 {
                            kf[row * d + col] = t;
                            break;
                        }
                        v = mv(&rows.f, v) ^ (((v >> col) & 1) << row);
                    }
                }
            }
            kappa_f.push(kf);
            kappa_g.push(kg);
            links.push(rows);
        }
        let mut suffix = vec![0usize; n + 1];
        for j in (0..n.saturating_sub(1)).rev() {
            suffix[j] = add(suffix[j + 1], rho[j + 1]);
        }
        suffix[n] = add(suffix[0], rho.first().copied().unwrap_or(0));
        Propagator {
            n,
            d,
            q,
            links,
            suffix,
            kappa_f,
            kappa_g,
            irregular,
        }
    }

    /// Whether every link is regular (zero, or with an invertible leading Markov parameter), so that
    /// [`Propagator::detect`] is exact. Always true for one-bit words and for drawn links.
    pub fn is_regular(&self) -> bool {
        self.irregular.is_none()
    }

    /// The first link (0-based) that is not regular, if any.
    pub fn irregular_link(&self) -> Option<usize> {
        self.irregular
    }

    /// The delay of the whole chain (first period at which an input can reach the output), or [`NEVER`].
    pub fn delay(&self) -> usize {
        self.suffix[self.n]
    }

    /// Simulate the fault-free chain on `input` (shift 0, zero state) and keep every link's signals.
    /// O(n · L · (d + q)) word operations (links whose state and input are both zero are skipped),
    /// memory (n + 1) · L · q bits.
    pub fn respond(&self, input: &[BitVec]) -> Response {
        let (n, d, q) = (self.n, self.d, self.q);
        let len = input.len();
        let mut sig: Vec<Packed> = (0..=n).map(|_| Packed::zeros(len, q)).collect();
        let mut first = vec![NEVER; n + 1];
        let mut first_x = vec![NEVER; n * d];
        let mut first_v = vec![NEVER; n * q];
        let mut seen_x = vec![0u64; n];
        let mut seen_v = vec![0u64; n];
        let mut x = vec![0u64; n];
        for (p, word) in input.iter().enumerate() {
            let mut a = word.words().first().copied().unwrap_or(0);
            if a != 0 {
                sig[0].set(p, q, a);
                if first[0] == NEVER {
                    first[0] = p;
                }
            }
            for i in 0..n {
                if a == 0 && x[i] == 0 {
                    continue; // stays zero, and so does everything it feeds this period
                }
                let l = &self.links[i];
                let fresh = a & !seen_v[i];
                if fresh != 0 {
                    seen_v[i] |= fresh;
                    let mut b = fresh;
                    while b != 0 {
                        first_v[i * q + b.trailing_zeros() as usize] = p;
                        b &= b - 1;
                    }
                }
                let nx = mv(&l.f, x[i]) ^ mv(&l.g, a);
                x[i] = nx;
                let fresh = nx & !seen_x[i];
                if fresh != 0 {
                    seen_x[i] |= fresh;
                    let mut b = fresh;
                    while b != 0 {
                        first_x[i * d + b.trailing_zeros() as usize] = p + 1;
                        b &= b - 1;
                    }
                }
                a = mv(&l.h, nx);
                if a != 0 {
                    sig[i + 1].set(p, q, a);
                    if first[i + 1] == NEVER {
                        first[i + 1] = p;
                    }
                }
            }
        }
        Response {
            len,
            q,
            sig,
            first,
            first_x,
            first_v,
        }
    }

    /// Simulate the one-link system `(a_rows, b_rows, h)` on `sig[input]` from the zero state, from the
    /// first period the input is non-zero, and return the first period `< limit` at which its output differs
    /// from `sig[nominal]`.
    fn local(
        &self,
        r: &Response,
        sys: (&[u64], &[u64], &[u64]),
        input: usize,
        nominal: usize,
        limit: usize,
    ) -> usize {
        let (ta, tw) = (r.first[input], r.first[nominal]);
        if tw < ta {
            return if tw < limit { tw } else { NEVER };
        }
        let (a_rows, b_rows, h_rows) = sys;
        let q = self.q;
        let mut z = 0u64;
        for p in ta..limit.min(r.len) {
            z = mv(a_rows, z) ^ mv(b_rows, r.sig[input].get(p, q));
            if mv(h_rows, z) != r.sig[nominal].get(p, q) {
                return p;
            }
        }
        NEVER
    }

    /// The first period at which the response of the chain with `fault` differs from the fault-free
    /// response `r` (the test of `r`, shift 0, zero state), or `None` if it does not within the test.
    /// Exact when [`Propagator::is_regular`].
    ///
    /// The cases (session σ, `n` links, `w_i` the nominal output of link `i`, `v_σ` the word session σ
    /// carries: the test word for σ = 0, `w_{σ−1}` otherwise):
    /// - lost σ; wrong receiver σ → r < σ; wrong source σ < n from r ≥ σ: link σ (or the output) never
    ///   receives anything, the response is zero, `Δy = y`;
    /// - wrong receiver σ → r > σ: links σ … r−1 stay zero and link r, updated with `v_σ` and then again
    ///   with a zero word, is the link `(f_r², f_r g_r, h_r)` driven by `v_σ`; `e` = its output − `w_r`,
    ///   `Δy = S_r(e)`;
    /// - wrong source σ < n from r < σ − 1: link σ takes `w_r`, `Δy = S_{σ−1}(w_r − w_{σ−1})`; at σ = n,
    ///   `Δy = w_r − y`;
    /// - duplicated σ < n: link σ is `(f_σ², (f_σ + I) g_σ, h_σ)`, `Δy = S_σ(e)`; at σ = n nothing changes;
    /// - bit flip of entry (r, c) of link i: the state difference obeys `Δ(p+1) = f'Δ(p) + e_r s(p)` with
    ///   the one-bit nominal signal `s = x_{i,c}` (f) or `v_{i,c}` (g), so `e` first differs at the first
    ///   one of `s` plus the first `t` with `h f'^t e_r ≠ 0`; for h, `e(p) = e_r x_{i,c}(p+1)`.
    pub fn detect(&self, r: &Response, fault: &Fault) -> Option<usize> {
        let n = self.n;
        let len = r.len;
        let y_first = r.first[n];
        let within = |p: usize| (p < len).then_some(p);
        let ord = match *fault {
            Fault::Lost { .. } => y_first,
            Fault::WrongReceiver { session, to } => {
                if to < session {
                    y_first
                } else {
                    let delay = self.suffix[to];
                    if delay >= len {
                        return None;
                    }
                    let l = &self.links[to];
                    add(
                        delay,
                        self.local(r, (&l.f2, &l.fg, &l.h), session, to + 1, len - delay),
                    )
                }
            }
            Fault::WrongSource { session, from } => {
                if session == n {
                    r.first_diff(from + 1, n, len)
                } else if from + 1 < session {
                    let delay = self.suffix[session - 1];
                    if delay >= len {
                        return None;
                    }
                    add(delay, r.first_diff(from + 1, session, len - delay))
                } else {
                    y_first
                }
            }
            Fault::Duplicated { session } => {
                if session == n {
                    return None;
                }
                let delay = self.suffix[session];
                if delay >= len {
                    return None;
                }
                let l = &self.links[session];
                add(
                    delay,
                    self.local(r, (&l.f2, &l.f1g, &l.h), session, session + 1, len - delay),
                )
            }
            Fault::BitFlip {
                link,
                matrix,
                row,
                col,
            } => {
                let (d, q) = (self.d, self.q);
                let local = match matrix {
                    LinkMatrix::F => add(r.first_x[link * d + col], self.kappa_f[link][row * d + col]),
                    LinkMatrix::G => add(r.first_v[link * q + col], self.kappa_g[link][row]),
                    LinkMatrix::H => {
                        let s = r.first_x[link * d + col];
                        if s >= NEVER { NEVER } else { s - 1 }
                    }
                };
                add(self.suffix[link], local)
            }
        };
        within(ord)
    }

    /// Whether `fault` is undetectable by its structure alone, whatever the test: the duplicated final
    /// exchange (the same word is read twice), a fault whose perturbation passes through a link with a
    /// zero transfer function, a bit flip whose perturbation response `h f'^t e_r` is zero for `t < d`
    /// (hence for every `t`, by Cayley–Hamilton), and the faults that silence the response when the
    /// fault-free response is itself always zero. A `false` proves nothing: such faults are decided by
    /// the impulses over `2D + 1` periods (see [`crate::synth::synthesize_tests`]).
    pub fn structurally_undetectable(&self, fault: &Fault) -> bool {
        let n = self.n;
        let silent = self.suffix[n] >= NEVER; // the chain's transfer function is zero
        match *fault {
            Fault::Lost { .. } => silent,
            Fault::WrongReceiver { session, to } => {
                if to < session {
                    silent
                } else {
                    self.suffix[to] >= NEVER
                }
            }
            Fault::WrongSource { session, from } => {
                if session == n {
                    false
                } else if from + 1 < session {
                    self.suffix[session - 1] >= NEVER
                } else {
                    silent
                }
            }
            Fault::Duplicated { session } => session == n || self.suffix[session] >= NEVER,
            Fault::BitFlip {
                link,
                matrix,
                row,
                col,
            } => {
                self.suffix[link] >= NEVER
                    || match matrix {
                        LinkMatrix::F => self.kappa_f[link][row * self.d + col] >= NEVER,
                        LinkMatrix::G => self.kappa_g[link][row] >= NEVER,
                        LinkMatrix::H => false,
                    }
            }
        }
    }
}
