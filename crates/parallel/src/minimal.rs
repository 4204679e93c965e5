//! Controllability and observability of a chain's lifted per-period system under every cyclic shift,
//! decided exactly without lifting every shift: one shift always suffices, and for one-bit words a
//! cascade criterion on the links' characteristic polynomials and transfer numerators replaces the
//! rank tests altogether.
//!
//! # What is decided
//! A chain is *controllable* (*observable*) if its lifted per-period system
//! `X(p+1) = A_s X(p) + B_s u(p)`, `y(p) = C_s X(p) + D_s u(p)` ([`crate::chain::lift`]) has a
//! controllable pair `(A_s, B_s)` (an observable pair `(A_s, C_s)`) for **every** shift
//! `s ∈ 0..N`. [`controllable_and_observable_kalman`] decides this literally — `N` lifts and Kalman
//! rank tests, O(N · D³/64) word operations — and is the reference implementation;
//! [`try_controllable_and_observable`] decides the same thing fast.
//!
//! # 1. Shift 0 decides every shift
//! Write `M_σ` for the state map of session `σ` (`1 ≤ σ ≤ n−1`: `x_σ ← f_σ x_σ + g_σ h_{σ−1} x_{σ−1}`,
//! the identity elsewhere: block lower-unitriangular except for the diagonal block `f_σ`); session 0
//! is `x ↦ M_0 x + E_0 g_0 u` (`E_0` embeds link 0's state) and session `n` only reads `y = H x`,
//! `H x = h_{n−1} x_{n−1}`. For a shift `s ≥ 1` put `Φ = M_{s−1}⋯M_0` (period start to the state
//! before session `s`), `Φ_u = M_{s−1}⋯M_1 E_0 g_0` (where the input lands) and `Φ' = M_{n−1}⋯M_s`
//! (the rest of the period). The lifted state of shift `s` is the state before session `s`, so
//!
//! ```text
//! shift 0:  A_0 = Φ'Φ,  B_0 = Φ'Φ_u,  C_0 = HΦ'Φ          shift s:  A_s = ΦΦ',  B_s = Φ_u,  C_s = HΦ'
//! ```
//!
//! Hence `A_0^k B_0 = Φ' A_s^k B_s` and `C_0 A_0^k = C_s A_s^k Φ` for every `k`: the Kalman matrices
//! satisfy `K_0 = Φ' K_s` and `O_0 = O_s Φ`. If `rank K_0 = D` then `rank K_s = D`; if
//! `rank O_0 = D` then `rank O_s = D`. In words: the states reachable at a shift-0 period boundary are
//! the images under `Φ'` of those reachable before session `s`, so if the former are all states so are
//! the latter; and a state that shift `s` cannot observe, pulled back through `Φ` (which must be
//! invertible, as `O_0 = O_s Φ` has full column rank), is one that shift 0 cannot observe. So the
//! chain is controllable (observable) under every shift iff it is under shift 0 — **whether or not
//! the `f_i` are invertible**. (With every `f_i` invertible, `Φ` and `Φ'` are invertible and any
//! single shift would do; without, shift 0 is the one to test: e.g. a singular `f_i` makes shift 0
//! unobservable, while a later shift may not be.) The test family `tests/minimality.rs` checks this
//! against the all-shift reference, singular `f` included.
//!
//! # 2. One-bit words: the cascade criterion
//! Under shift 0, with `w_{−1} = u` and `w_i(p) = h_i x_i(p+1)` the word link `i` passes on in period
//! `p`, link `i` is the time-invariant system
//!
//! ```text
//! x_i(p+1) = f_i x_i(p) + g_i w_{i−1}(p),   w_i(p) = h_i f_i x_i(p) + h_i g_i w_{i−1}(p)
//! ```
//!
//! `Σ_i = (f_i, g_i, h_i f_i, h_i g_i)`, with transfer function
//! `h_i f_i (zI − f_i)⁻¹ g_i + h_i g_i = z·h_i (zI − f_i)⁻¹ g_i = z·n_i(z)/χ_i(z)`, where
//! `χ_i = det(zI − f_i)` and `n_i = h_i adj(zI − f_i) g_i` (not reduced: they may share factors). The
//! shift-0 lifted system is the series (tandem) connection `Σ_0 → Σ_1 → … → Σ_{n−1}`, whose state is
//! the links' states stacked — exactly the lifted state.
//!
//! **Series connection, PBH.** Let `Σ_pre = (A_1, B_1, C_1, D_1)` feed `Σ_k = (A_2, B_2, C_2, D_2)`, all
//! single-input single-output: `A = [A_1 0; B_2 C_1 A_2]`, `B = [B_1; B_2 D_1]`. By the
//! Popov–Belevitch–Hautus test, `(A, B)` is uncontrollable iff some `λ` in the algebraic closure of
//! GF(2) and `w = (w_1, w_2) ≠ 0` satisfy `wᵀ[A − λI, B] = 0`, i.e.
//! `w_1ᵀ(A_1 − λ) + w_2ᵀB_2C_1 = 0`, `w_2ᵀ(A_2 − λ) = 0`, `w_1ᵀB_1 + w_2ᵀB_2D_1 = 0`.
//! * If `w_2 = 0`, `w_1` is an uncontrollable mode of `Σ_pre`.
//! * Otherwise `w_2` is a left eigenvector of `A_2` at `λ` and `β = w_2ᵀB_2`. If `β = 0`, `(A_2, B_2)`
//!   is uncontrollable. If `β ≠ 0`, the equations say that `[w_1ᵀ, β]` annihilates the Rosenbrock
//!   system matrix `P_pre(λ) = [A_1 − λI, B_1; C_1, D_1]` from the left, so
//!   `det P_pre(λ) = det(λI − A_1)·G_pre(λ) = 0` (Schur complement; no signs in characteristic 2) —
//!   the *unreduced* numerator of `Σ_pre` vanishes at an eigenvalue of `A_2`.
//!
//! Conversely, if `Σ_pre` and `(A_2, B_2)` are controllable and `det P_pre(λ) = 0` at an eigenvalue `λ`
//! of `A_2`, take a left eigenvector `w_2` (so `β ≠ 0`) and a nonzero `[w_1ᵀ, γ]` with
//! `[w_1ᵀ, γ] P_pre(λ) = 0`: `γ ≠ 0`, since `γ = 0` would make `w_1` an uncontrollable mode of `Σ_pre`;
//! scaled to `γ = β` it gives `w = (w_1, w_2)` satisfying the three equations. So the series
//! connection is controllable iff `Σ_pre` is, `(A_2, B_2)` is, and `gcd(det P_pre, det(zI − A_2)) = 1`
//! (no common root in the closure ⇔ coprime in GF(2)\[z\]). Dually, with the right PBH test
//! `[A − λI; C] v = 0`, `Σ_k → Σ_post` is observable iff `(A_1, C_1)` is, `Σ_post` is, and
//! `det(zI − A_1)` is coprime to `det P_post(z)`.
//!
//! For a chain of links, `det P` of a series of links is `Π χ_j · Π (z n_j/χ_j) = Π z·n_j`
//! (characteristic polynomials and transfer functions multiply). By induction over the links:
//!
//! ```text
//! controllable ⇔ ∀k: (f_k, g_k) controllable  ∧ (k ≥ 1 ⇒ χ_k(0) ≠ 0)    ∧ ∀j < k: gcd(n_j, χ_k) = 1
//! observable   ⇔ ∀k: (f_k, h_k f_k) observable ∧ (k ≤ n−2 ⇒ χ_k(0) ≠ 0) ∧ ∀j > k: gcd(χ_k, n_j) = 1
//! ```
//!
//! (`χ_k(0) ≠ 0` is coprimality with the factors `z`; `n_j = 0` — a link that passes nothing — is
//! coprime to no `χ` of positive degree.) `n_i` comes from `χ_i` and the Markov parameters
//! `m_t = h_i f_i^t g_i`: `n_i` is the polynomial part of `χ_i(z) · Σ_t m_t z^{−t−1}`, coefficient
//! `[z^m] n_i = Σ_{l = m+1}^{d} [z^l]χ_i · m_{l−m−1}`.
//!
//! **Near-linear pair tests.** The `n²` pairwise conditions depend only on *which* polynomials occur
//! where, and `gcd(ν, χ) ≠ 1` iff some irreducible `π` divides both. So each distinct characteristic
//! polynomial and each distinct numerator is factored once into its distinct irreducible factors
//! (Berlekamp, [`Poly::distinct_irreducible_factors`]), and for every irreducible `π` the first and
//! last link whose `χ` it divides and whose `n` it divides are recorded: the controllability conditions
//! fail iff some `π` divides a numerator at an index below the last one at which it divides a
//! characteristic polynomial, the observability conditions iff it divides a characteristic polynomial
//! at an index below the last one at which it divides a numerator. Comparing every distinct pair with
//! a gcd instead would cost `|U| · |V|` gcds — harmless for `d = 2` (at most 4 of each), but 10⁸ for
//! 10 000 links of `d = 64` with distinct polynomials (400 s, measured).
//!
//! # 3. Longer words
//! For `q > 1`, the shift-0 lifted system is built directly from the series connection (block row `i`
//! of `[A | B]` is `f_i` on the diagonal plus `g_i` times the word entering link `i`, O(D²q/64)) and
//! tested with the Kalman rank criteria, the rows of `[C; CA; …]` reduced one at a time with early exits
//! (full rank; a block that adds nothing) — controllability as observability of `(Aᵀ, Bᵀ)`, whose
//! blocks cost O(qD²/64) each rather than the O(D²) of `A · (A^k B)`. The worst case grows as `q·D³`,
//! so above [`max_kalman_state_dim`] the test is refused ([`TooLargeForKalman`]) rather than left to
//! run for minutes.
//!
//! # References
//! * M. L. J. Hautus, "Controllability and observability conditions of linear autonomous systems",
//!   Indagationes Mathematicae 31, 1969 (the PBH eigenvector test).
//! * H. H. Rosenbrock, *State-space and Multivariable Theory*, Nelson, 1970 (the system matrix, its
//!   determinant as the unreduced numerator, decoupling zeros).
//! * C.-T. Chen, *Linear System Theory and Design*, 3rd ed., Oxford University Press, 1999 (the tandem
//!   connection of single-input single-output systems is controllable iff no pole of the second part
//!   is cancelled by a zero of the first, and observable iff no pole of the first is cancelled by a
//!   zero of the second).
//! * R. E. Kalman, "Mathematical description of linear dynamical systems", J. SIAM Control Ser. A 1(2),
//!   1963 (the rank tests of the reference implementation).

use std::collections::HashMap;

use dyndiag_gf2::{BitMatrix, Poly, is_controllable, is_observable};

use crate::chain::{Chain, Lifted, Link, Program, lift};

/// The Kalman test of a chain with words longer than one bit would be too slow: its state dimension
/// exceeds [`max_kalman_state_dim`] for its word length.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "chain state dimension {state_dim} with {word}-bit words exceeds {limit}, the largest for which the Kalman rank test of its lifted system takes at most about 10 s (it grows as word length × dimension³)"
)]
pub struct TooLargeForKalman {
    /// State dimension `D` of the chain.
    pub state_dim: usize,
    /// Word length `q`.
    pub word: usize,
    /// [`max_kalman_state_dim`]`(q)`.
    pub limit: usize,
}

/// The work budget of the Kalman path (words longer than one bit), in units of `q · D³` (word length
/// times the cube of the state dimension): `2.5 · 10¹²`, about 10 s.
///
/// Derivation: the test's worst case is a chain whose blocks `C A^k` add one dimension each (e.g. the
/// same bit sent `q` times), O(q · D³/64) word operations. In a release build on the machine the limits
/// were chosen for (2 cores, shared), such chains measured 6.4 s at `q = 2, D = 11 446`, 11.2 s at
/// `q = 8, D = 7208` and 5.4 s at `q = 64, D = 3584` — at most 3.7·10⁻¹² s per unit — so the budget
/// keeps the worst case near 10 s. Chains drawn by the synthesis are far from the worst case
/// (0.9 s at `q = 2, D = 11 446`; 0.01 s at `q = 64, D = 2048`).
pub const KALMAN_WORK_BUDGET: u128 = 2_500_000_000_000;

/// The largest state dimension whose Kalman test is attempted for `q`-bit words (one-bit words use the
/// cascade criterion, which has no limit): the largest `D` with `q · D³ ≤` [`KALMAN_WORK_BUDGET`] —
/// 10 772 for `q = 2`, 5386 for `q = 16`, 3393 for `q = 64`.
///
/// Always above [`crate::synth::MAX_CHAIN_STATE_DIM`] (1024) for `q ≤ 64`, so chains that synthesis
/// accepts are never refused.
pub fn max_kalman_state_dim(q: usize) -> usize {
    let q = q.max(1) as u128;
    let fits = |d: u128| q * d * d * d <= KALMAN_WORK_BUDGET;
    // The floating-point cube root is within one of the answer; settle it in integers.
    let mut d = ((KALMAN_WORK_BUDGET / q) as f64).cbrt() as u128;
    while d > 0 && !fits(d) {
        d -= 1;
    }
    while fits(d + 1) {
        d += 1;
    }
    d as usize
}

/// The reference implementation: lift the chain under each of the `N` shifts and run the Kalman rank
/// tests on each. Returns (controllable under every shift, observable under every shift); an empty
/// chain (a zero-dimensional system) is both.
///
/// Exact, and slow: O(N · D³/64) word operations (N lifts of O((D + q)·N·d²/64) and Kalman ranks). Kept
/// as the specification that [`try_controllable_and_observable`] is tested against.
pub fn controllable_and_observable_kalman(chain: &Chain) -> (bool, bool) {
    if chain.is_empty() {
        return (true, true);
    }
    let program = Program::nominal(chain.len());
    let (mut ctrl, mut obs) = (true, true);
    for shift in 0..chain.sessions() {
        let l = lift(&chain.links, &program, shift);
        ctrl &= is_controllable(&l.a, &l.b);
        obs &= is_observable(&l.a, &l.c);
    }
    (ctrl, obs)
}

/// Whether the chain's lifted per-period system is controllable and observable under every shift —
/// the same answer as [`controllable_and_observable_kalman`], exactly (module documentation, §1–3).
///
/// * One-bit words (`q = p = 1`): the cascade criterion, O(n · d³/64) word operations for the links'
///   characteristic polynomials, numerators and `d × d` Kalman tests, plus one factorisation,
///   O(d³/64 + r² · d²/64) for `r` factors, per distinct polynomial (at most `min(n, 2^d)` of each
///   kind), and hash-map work linear in the number of factors: near-linear in the number of links.
///   No size limit.
/// * Longer words: the Kalman tests on the shift-0 lifted system only, O(q · D³/64) in the worst case,
///   O(D³/64) typically.
///
/// An empty chain is (true, true).
///
/// # Errors
/// [`TooLargeForKalman`] if `q > 1` and `D >` [`max_kalman_state_dim`]`(q)`.
///
/// # Panics
/// If the links' word lengths disagree (see [`lift_shift0`]).
pub fn try_controllable_and_observable(chain: &Chain) -> Result<(bool, bool), TooLargeForKalman> {
    if chain.is_empty() {
        return Ok((true, true));
    }
    if chain.links.iter().all(|l| l.g.cols() == 1 && l.h.rows() == 1) {
        return Ok(cascade(&chain.links));
    }
    let q = chain.links[0].g.cols();
    let (state_dim, limit) = (chain.state_dim(), max_kalman_state_dim(q));
    if state_dim > limit {
        return Err(TooLargeForKalman {
            state_dim,
            word: q,
            limit,
        });
    }
    let l = lift_shift0(&chain.links);
    Ok((
        observable_incremental(&l.a.transpose(), &l.b.transpose()),
        observable_incremental(&l.a, &l.c),
    ))
}

/// The Kalman observability test `rank [C; CA; CA²; …] = n`, with the rows reduced one at a time into
/// an echelon basis and two early exits: full rank, or a block `CA^k` that adds nothing (then no later
/// block does: `CA^{k+1}` lies in the span of `CA … CA^k`, itself in that of the earlier blocks).
///
/// Each basis vector is kept with its lowest set bit as pivot, the pivots distinct; a row is reduced
/// by cancelling its lowest bit with the basis vector of that pivot while there is one — if there is
/// none, the row is independent (every nonzero combination of the basis has a pivot as lowest bit)
/// and joins the basis as it is.
///
/// Complexity: O(n²/64) word operations per row reduced and O(p·n²/64) per block; O(n³/64) when the
/// blocks add rank steadily (about n/p blocks), O(p · n³/64) in the worst case (one new dimension per
/// block). Memory O(n²/64) words for the basis, against O(p·n²/64) for the whole Kalman matrix.
fn observable_incremental(a: &BitMatrix, c: &BitMatrix) -> bool {
    let n = a.rows();
    if n == 0 {
        return true;
    }
    let stride = n.div_ceil(64);
    let mut basis: Vec<u64> = Vec::with_capacity(n * stride);
    let mut pivot_of = vec![usize::MAX; n];
    let mut rank = 0;
    let mut block = c.clone();
    let mut x = vec![0u64; stride];
    loop {
        let mut added = false;
        for r in 0..block.rows() {
            x.copy_from_slice(block.row_words(r));
            let mut w = 0;
            let independent = loop {
                while w < stride && x[w] == 0 {
                    w += 1;
                }
                if w == stride {
                    break None;
                }
                let low = w * 64 + x[w].trailing_zeros() as usize;
                match pivot_of[low] {
                    usize::MAX => break Some(low),
                    i => {
                        let v = &basis[i * stride..(i + 1) * stride];
                        for (xk, vk) in x[w..].iter_mut().zip(&v[w..]) {
                            *xk ^= vk;
                        }
                    }
                }
            };
            if let Some(low) = independent {
                pivot_of[low] = rank;
                basis.extend_from_slice(&x);
                rank += 1;
                added = true;
                if rank == n {
                    return true;
                }
            }
        }
        if !added {
            return false;
        }
        block = block.mul(a);
    }
}

/// The shift-0 lifted system built directly from the series connection of the links (the same matrices
/// as [`crate::chain::lift`] with the nominal program and shift 0, without simulating periods).
///
/// The word entering link `i` is a linear function `W_{i−1} [X; u]` of the period-start state and the
/// input (`W_{−1} = [0 | I_q]`); link `i`'s block row of `[A | B]` is `g_i W_{i−1}` plus `f_i` on its
/// diagonal block, `W_i = h_i` times that block row, and `[C | D] = W_{n−1}`.
///
/// Complexity: O(n · d · q · (D + q)/64) word operations, plus O(D · (D + q)/64) to assemble.
///
/// # Panics
/// If the chain is empty or the links' dimensions do not match (`g_i` with `q` columns, `h_i` with
/// `q` rows, for one `q`).
pub fn lift_shift0(links: &[Link]) -> Lifted {
    let dim: usize = links.iter().map(|l| l.f.rows()).sum();
    let q = links[0].g.cols();
    let mut ab = BitMatrix::zeros(dim, dim + q);
    let mut w = BitMatrix::zeros(q, dim + q);
    w.set_block(0, dim, &BitMatrix::identity(q));
    let mut at = 0;
    for l in links {
        let mut rows = l.g.mul(&w);
        rows.set_block(0, at, &l.f);
        w = l.h.mul(&rows);
        ab.set_block(at, 0, &rows);
        at += l.f.rows();
    }
    Lifted {
        a: ab.submatrix(0, 0, dim, dim),
        b: ab.submatrix(0, dim, dim, q),
        c: w.submatrix(0, 0, q, dim),
        d: w.submatrix(0, dim, q, q),
    }
}

/// `(χ, n)` of a single-input single-output link: `χ = det(zI − f)` and the numerator
/// `n = h adj(zI − f) g` of `h (zI − f)⁻¹ g = n/χ`, from the Markov parameters `h fᵗ g`, `t < d`.
///
/// Complexity: O(d³/64) word operations (the characteristic polynomial) plus O(d²).
pub fn link_polynomials(link: &Link) -> (Poly, Poly) {
    let d = link.f.rows();
    let chi = link.f.charpoly();
    let h = link.h.row(0);
    let mut v = link.g.col(0);
    let mut markov = Vec::with_capacity(d);
    for _ in 0..d {
        markov.push(h.dot(&v));
        v = link.f.mul_vec(&v);
    }
    // [z^m] n = Σ_{l=m+1..d} [z^l]χ · m_{l−m−1}
    let exps: Vec<usize> = (0..d)
        .filter(|&m| ((m + 1)..=d).fold(false, |acc, l| acc ^ (chi.coeff(l) && markov[l - m - 1])))
        .collect();
    (chi, Poly::from_exponents(&exps))
}

/// First and last index at which a polynomial (or one of its factors) occurs.
#[derive(Clone, Copy)]
struct Span {
    first: usize,
    last: usize,
}

impl Span {
    fn at(k: usize) -> Span {
        Span { first: k, last: k }
    }
}

/// Widen the span of `key` in `map` by `span`.
fn merge(map: &mut HashMap<Poly, Span>, key: Poly, span: Span) {
    map.entry(key)
        .and_modify(|s| {
            s.first = s.first.min(span.first);
            s.last = s.last.max(span.last);
        })
        .or_insert(span);
}

/// The cascade criterion (module documentation, §2) for links with one-bit words.
///
/// The pairwise coprimality conditions are decided through the distinct irreducible factors of the
/// distinct polynomials: `gcd(ν, χ) ≠ 1` iff some irreducible `π` divides both, so the
/// controllability conditions fail iff some `π` divides a numerator at an index below one at which it
/// divides a characteristic polynomial, and the observability conditions iff the other way round. A
/// zero numerator (divisible by everything) blocks every link of positive dimension after it
/// (controllability) and before it (observability).
fn cascade(links: &[Link]) -> (bool, bool) {
    let n = links.len();
    let (mut ctrl, mut obs) = (true, true);
    let mut chis: HashMap<Poly, Span> = HashMap::new();
    let mut nums: HashMap<Poly, Span> = HashMap::new();
    for (k, l) in links.iter().enumerate() {
        ctrl = ctrl && is_controllable(&l.f, &l.g);
        obs = obs && is_observable(&l.f, &l.h.mul(&l.f));
        if !(ctrl || obs) {
            return (false, false);
        }
        let (chi, num) = link_polynomials(l);
        let invertible = chi.coeff(0);
        ctrl = ctrl && (k == 0 || invertible);
        obs = obs && (k + 2 > n || invertible);
        merge(&mut chis, chi, Span::at(k));
        merge(&mut nums, num, Span::at(k));
    }
    if !(ctrl || obs) {
        return (false, false);
    }
    // Each irreducible factor of a characteristic polynomial, with the span of the links it divides.
    let mut chi_factors: HashMap<Poly, Span> = HashMap::new();
    for (chi, &span) in &chis {
        for p in chi.distinct_irreducible_factors() {
            merge(&mut chi_factors, p, span);
        }
    }
    for (num, &m) in &nums {
        if num.is_zero() {
            // gcd(χ, 0) = χ: coprime only for the constant χ = 1 of a zero-dimensional link.
            let positive = || (0..n).filter(|&k| links[k].f.rows() > 0);
            ctrl &= positive().next_back().is_none_or(|k| k <= m.first);
            obs &= positive().next().is_none_or(|k| k >= m.last);
            continue;
        }
        for p in num.distinct_irreducible_factors() {
            if let Some(c) = chi_factors.get(&p) {
                ctrl &= m.first >= c.last;
                obs &= c.first >= m.last;
            }
        }
        if !(ctrl || obs) {
            return (false, false);
        }
    }
    (ctrl, obs)
}

#[cfg(test)]
mod tests {
    use dyndiag_rng::SplitMix64;

    use super::*;

    /// The incremental rank test agrees with the full Kalman matrix, on random, sparse, low-rank and
    /// duplicated-row pairs, across the word boundary.
    #[test]
    fn incremental_observability_equals_the_kalman_rank() {
        let mut rng = SplitMix64(17);
        let (mut yes, mut no) = (0, 0);
        for case in 0..3000 {
            let n = [0, 1, 2, 3, 5, 8, 13, 63, 64, 65, 70][case % 11];
            let p = 1 + (rng.next_u64() % 4) as usize;
            let mut a = BitMatrix::random(n, n, || rng.next_u64());
            let mut c = BitMatrix::random(p, n, || rng.next_u64());
            match rng.next_u64() % 4 {
                // Sparse: a shift register with a few taps, read at a few places.
                0 => {
                    a = BitMatrix::zeros(n, n);
                    for r in 1..n {
                        a.set(r, r - 1, true);
                    }
                    for _ in 0..2 {
                        if n > 0 {
                            let k = (rng.next_u64() % n as u64) as usize;
                            a.set(0, k, true);
                        }
                    }
                    c = BitMatrix::zeros(p, n);
                    if n > 0 {
                        let k = (rng.next_u64() % n as u64) as usize;
                        c.set(0, k, true);
                    }
                }
                // Low rank A.
                1 if n > 1 => {
                    let k = 1 + (rng.next_u64() % (n as u64 / 2)) as usize;
                    a = BitMatrix::random(n, k, || rng.next_u64())
                        .mul(&BitMatrix::random(k, n, || rng.next_u64()));
                }
                // Duplicated output rows.
                2 => {
                    let row = c.row(0);
                    for r in 0..p {
                        c.set_row(r, &row);
                    }
                }
                _ => {}
            }
            let expected = is_observable(&a, &c);
            assert_eq!(observable_incremental(&a, &c), expected, "case {case}");
            if expected {
                yes += 1;
            } else {
                no += 1;
            }
        }
        assert!(yes > 500 && no > 500, "{yes} {no}");
    }

    #[test]
    fn the_kalman_limits_are_as_documented() {
        assert_eq!(max_kalman_state_dim(2), 10_772);
        assert_eq!(max_kalman_state_dim(16), 5386);
        assert_eq!(max_kalman_state_dim(64), 3393);
        for q in 1..=64 {
            let d = max_kalman_state_dim(q) as u128;
            let q = q as u128;
            assert!(q * d * d * d <= KALMAN_WORK_BUDGET && q * (d + 1).pow(3) > KALMAN_WORK_BUDGET);
        }
    }
}
