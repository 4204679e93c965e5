//! Synthesis of the parallel model: links with memory, chosen so that every chain is controllable and
//! observable for every shift; complete test sets and reference responses.

use dyndiag_gf2::{BitMatrix, BitVec};
use dyndiag_graph::InformationGraph;
use dyndiag_rng::SplitMix64;

use crate::bitsim::BitChain;
use crate::chain::{Chain, Link, Program, WordDims, lift, simulate};
use crate::fault::{self, Fault, enumerate};
use crate::propagate::{NEVER, Propagator};

/// Settings of the synthesis.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SynthOptions {
    /// Link dimensions.
    pub dims: WordDims,
    /// Seed of the SplitMix64 source that draws link matrices and candidate tests.
    pub seed: u64,
    /// Random candidate tests per chain offered to the set cover (besides the unit impulses).
    pub candidates: usize,
    /// Attempts to draw a chain's links before giving up on controllability/observability.
    pub attempts: usize,
}

impl Default for SynthOptions {
    /// `d = 2`, one-bit words, seed 1, 32 random candidates, 1000 attempts.
    fn default() -> Self {
        SynthOptions {
            dims: WordDims { state: 2, word: 1 },
            seed: 1,
            candidates: 32,
            attempts: 1000,
        }
    }
}

/// Why synthesis failed.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum SynthError {
    /// Word dimensions out of range.
    #[error(
        "invalid link dimensions: state {state}, word {word} (need 1 <= word <= state <= 64, word dividing state)"
    )]
    Dims {
        /// d
        state: usize,
        /// q = p
        word: usize,
    },
    /// A chain too large for the limits ([`chain_cost`], [`MAX_CHAIN_FAULTS`], [`MAX_EVALUATIONS`],
    /// [`MEMORY_BUDGET`]).
    #[error(
        "chain {chain}: {links} links with d = {d}, q = {q} have {faults} faults and need about {evaluations} fault evaluations and {mib} MiB, beyond the limits of {max_faults} faults, {max_evaluations} evaluations and {budget_mib} MiB (docs/parallel-model.md, \"Limits\")",
        max_faults = MAX_CHAIN_FAULTS,
        max_evaluations = MAX_EVALUATIONS,
        mib = bytes >> 20,
        budget_mib = MEMORY_BUDGET >> 20
    )]
    TooLarge {
        /// Chain number (the computational path's).
        chain: usize,
        /// Links of the chain (modules of its path).
        links: usize,
        /// State dimension of every link.
        d: usize,
        /// Word bits.
        q: usize,
        /// Faults of the chain's class.
        faults: usize,
        /// Fault × candidate-test evaluations of synthesis and verification.
        evaluations: usize,
        /// Peak memory estimate in bytes.
        bytes: usize,
    },
    /// A chain with words of more than one bit whose controllability and observability would need a
    /// Kalman rank test beyond [`crate::minimal::max_kalman_state_dim`].
    #[error(
        "chain {chain}: {links} links with d = {d} give a state dimension of {state_dim}; with words of q = {q} bits controllability and observability are decided by Kalman rank tests, limited to a state dimension of {limit} (one-bit words have no such limit; docs/parallel-model.md, \"Limits\")"
    )]
    KalmanTooLarge {
        /// Chain number.
        chain: usize,
        /// Links of the chain.
        links: usize,
        /// State dimension of every link.
        d: usize,
        /// Word bits.
        q: usize,
        /// links × d.
        state_dim: usize,
        /// [`crate::minimal::max_kalman_state_dim`]`(q)`.
        limit: usize,
    },
    /// No links found that make the chain controllable and observable for every shift.
    #[error("chain {chain}: no controllable and observable links found in {attempts} attempts")]
    NoLinks {
        /// Chain number.
        chain: usize,
        /// Attempts made.
        attempts: usize,
    },
}

/// The largest state dimension of a chain that has a link with a singular leading Markov parameter
/// (only a model file can hold one: drawn links are regular, see [`crate::propagate`]); such a chain is
/// verified by whole-chain fault simulation and lifted Markov parameters, whose cost grows as D³ (about
/// 1.3 GB and half an hour at D = 1024).
pub const MAX_CHAIN_STATE_DIM: usize = 1024;

/// The most faults one chain may have: 10⁹, about 22 000 links at d = 2 (a 20 000-link chain, 8·10⁸
/// faults, is synthesised and verified in about 40 s on 2 cores; BENCHMARKS.md).
pub const MAX_CHAIN_FAULTS: usize = 1_000_000_000;

/// The most fault × test evaluations for one chain's synthesis and verification: 4·10⁹, a few
/// minutes at the measured 30–40 ns per evaluation.
pub const MAX_EVALUATIONS: usize = 4_000_000_000;

/// The memory one chain's synthesis may need: 8 GiB (the machine the limits were chosen for has 24 GiB).
pub const MEMORY_BUDGET: usize = 8 << 30;

/// What synthesising and verifying one chain costs, estimated from its size before anything is
/// allocated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChainCost {
    /// Faults of the class ([`fault::count`]).
    pub faults: usize,
    /// Fault × test evaluations: every fault against every candidate (the impulse for one-bit words;
    /// `q` impulses and the random candidates otherwise) and against the chosen test.
    pub evaluations: usize,
    /// Peak memory, bytes: one test's signals over the longest horizon `2D + 1` ((n + 1)(2D + 1) q
    /// bits), the detection table of the set cover (`4 F (q + candidates)` bytes for `q > 1`; for one
    /// bit the undecided faults, at most `4 F`) and the verification's bit per fault.
    pub bytes: usize,
}

/// The cost of a chain of `links` links with dimensions `dims` and `candidates` random candidates. O(1).
pub fn chain_cost(links: usize, dims: WordDims, candidates: usize) -> ChainCost {
    let (d, q) = (dims.state, dims.word);
    let faults = fault::count(links, d, q);
    let per = if q > 1 { q + candidates } else { 1 };
    let horizon = links.saturating_mul(d).saturating_mul(2).saturating_add(1);
    let signals = (links + 1).saturating_mul(horizon).saturating_mul(q) / 8;
    let table = faults.saturating_mul(4).saturating_mul(per);
    ChainCost {
        faults,
        evaluations: faults.saturating_mul(per + 1),
        bytes: signals.saturating_add(table).saturating_add(faults / 8),
    }
}

/// Check the link dimensions and that every path gives a chain within the limits ([`chain_cost`]),
/// before anything is allocated.
pub fn check_size(paths: &[Vec<usize>], opts: &SynthOptions) -> Result<(), SynthError> {
    let (d, q) = (opts.dims.state, opts.dims.word);
    if q == 0 || q > d || d > 64 || d % q != 0 {
        return Err(SynthError::Dims { state: d, word: q });
    }
    for (chain, path) in paths.iter().enumerate() {
        let state_dim = path.len().saturating_mul(d);
        let limit = crate::minimal::max_kalman_state_dim(q);
        if q > 1 && state_dim > limit {
            return Err(SynthError::KalmanTooLarge {
                chain,
                links: path.len(),
                d,
                q,
                state_dim,
                limit,
            });
        }
        let cost = chain_cost(path.len(), opts.dims, opts.candidates);
        if cost.faults > MAX_CHAIN_FAULTS || cost.evaluations > MAX_EVALUATIONS || cost.bytes > MEMORY_BUDGET
        {
            return Err(SynthError::TooLarge {
                chain,
                links: path.len(),
                d,
                q,
                faults: cost.faults,
                evaluations: cost.evaluations,
                bytes: cost.bytes,
            });
        }
    }
    Ok(())
}

/// [`check_size`] with the default number of random candidates.
pub fn check_dims(paths: &[Vec<usize>], dims: WordDims) -> Result<(), SynthError> {
    check_size(
        paths,
        &SynthOptions {
            dims,
            ..SynthOptions::default()
        },
    )
}

/// A test: shift, input words (one per period) and the fault-free reference response from the zero state.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Test {
    /// The cyclic shift under which the test runs.
    pub shift: usize,
    /// Input words `u(0…L−1)`.
    pub input: Vec<BitVec>,
    /// Reference response words `y(0…L−1)`.
    pub reference: Vec<BitVec>,
}

impl Test {
    /// Length in periods.
    pub fn len(&self) -> usize {
        self.input.len()
    }
    /// Whether the test has no periods.
    pub fn is_empty(&self) -> bool {
        self.input.is_empty()
    }
}

/// Whether the chain's lifted per-period system is controllable and observable under every shift.
///
/// Exact; the method is in [`crate::minimal`]: one shift decides every shift, and one-bit words use a
/// cascade criterion near-linear in the links; longer words the Kalman tests of shift 0, O(q · D³/64).
///
/// # Panics
/// If the words are longer than one bit and the chain too large for the Kalman test
/// ([`crate::minimal::try_controllable_and_observable`]); never for a chain [`check_size`] or the model
/// reader ([`crate::export::from_json`]) accepts.
pub fn controllable_and_observable(chain: &Chain) -> (bool, bool) {
    crate::minimal::try_controllable_and_observable(chain).unwrap_or_else(|e| panic!("{e}"))
}

/// The companion matrix of the monic polynomial `x^m + c_{m−1} x^{m−1} + … + c_0` (coefficients
/// `coeffs[k] = c_k`), in controllable canonical form: ones on the superdiagonal, last row `c`.
fn companion(coeffs: &[bool]) -> BitMatrix {
    let m = coeffs.len();
    let mut f = BitMatrix::zeros(m, m);
    for r in 0..m.saturating_sub(1) {
        f.set(r, r + 1, true);
    }
    for (k, &c) in coeffs.iter().enumerate() {
        f.set(m - 1, k, c);
    }
    f
}

/// A random invertible `d × d` matrix and its inverse.
fn invertible(d: usize, rng: &mut SplitMix64) -> (BitMatrix, BitMatrix) {
    loop {
        let t = BitMatrix::random(d, d, || rng.next_u64());
        if let Some(inv) = t.inverse() {
            return (t, inv);
        }
    }
}

/// Draw one link: `q` channels, each a controllable canonical form of size `d/q` whose characteristic
/// polynomial `p` is random with `p(0) = 1` (so `f` is invertible: a link with memory), fed at its last
/// state and read at its first — transfer function `1/p(z)`, no zeros — then a random change of
/// coordinates `T` (`f ← T f T⁻¹`, `g ← T g`, `h ← h T⁻¹`), which keeps the transfer function.
fn draw_link(module: usize, dims: WordDims, rng: &mut SplitMix64) -> Link {
    let (d, q) = (dims.state, dims.word);
    let m = d / q;
    let mut f = BitMatrix::zeros(d, d);
    let mut g = BitMatrix::zeros(d, q);
    let mut h = BitMatrix::zeros(q, d);
    for ch in 0..q {
        let mut coeffs: Vec<bool> = (0..m).map(|_| rng.next_u64() & 1 == 1).collect();
        coeffs[0] = true;
        f.set_block(ch * m, ch * m, &companion(&coeffs));
        g.set(ch * m + m - 1, ch, true);
        h.set(ch, ch * m, true);
    }
    let (t, t_inv) = invertible(d, rng);
    Link {
        module,
        f: t.mul(&f).mul(&t_inv),
        g: t.mul(&g),
        h: h.mul(&t_inv),
    }
}

/// Draw the links of a chain over `path` so that the chain is controllable and observable on its
/// lifted per-period system for every shift, and check it.
///
/// # Why the construction works
/// Each channel of a link has transfer function `1/p(z)` with `p(0) = 1`; within a period (shift 0) a
/// word passes through every link once, so the lifted transfer function of a channel of the chain is
/// `z^n / Π p_i(z)`. Numerator and denominator are coprime (`p_i(0) ≠ 0`), so its McMillan degree equals
/// the state dimension `n·d/q` of the channel: the lifted realisation is minimal, i.e. controllable and
/// observable. The channels are independent (block-diagonal), so the whole chain is. Under a shift
/// `s ≥ 1` the transfer function is delayed by one period (`z^{n−1} / Π p_i`), still of full degree.
/// The result is checked anyway ([`controllable_and_observable`], exact, for every shift).
///
/// # Errors
/// [`SynthError::Dims`] unless `1 ≤ q ≤ d ≤ 64` and `q` divides `d`; [`SynthError::NoLinks`] if the
/// check fails (it cannot, by the argument above; the error exists so that a failure is reported, not
/// hidden).
///
/// # Complexity
/// O(n · d³/64) to draw, plus the check: near-linear in the links for one-bit words, O(q · D³/64) for
/// wider ones ([`crate::minimal`]).
pub fn draw_chain(
    id: usize,
    path: &[usize],
    dims: WordDims,
    rng: &mut SplitMix64,
    attempts: usize,
) -> Result<Chain, SynthError> {
    let (d, q) = (dims.state, dims.word);
    if q == 0 || q > d || d > 64 || d % q != 0 {
        return Err(SynthError::Dims { state: d, word: q });
    }
    for _ in 0..attempts.max(1) {
        let chain = Chain {
            id,
            path: path.to_vec(),
            links: path.iter().map(|&module| draw_link(module, dims, rng)).collect(),
        };
        if controllable_and_observable(&chain) == (true, true) {
            return Ok(chain);
        }
    }
    Err(SynthError::NoLinks { chain: id, attempts })
}

/// The analysis of one chain's fault class.
#[derive(Clone, Debug)]
pub struct FaultAnalysis {
    /// Every fault of the class.
    pub faults: Vec<Fault>,
    /// Per fault: `None` if proved undetectable (input/output equivalent from the zero state), else the
    /// first period at which an impulse can reveal it.
    pub first_difference: Vec<Option<usize>>,
}

/// Enumerate a chain's faults and decide each one's detectability exactly by comparing lifted Markov
/// parameters (shift 0; from the zero state every other shift only delays the response by one period).
///
/// Complexity: F lifts and comparisons, O(F · D³ q / 64) word operations.
pub fn analyse(chain: &Chain) -> FaultAnalysis {
    let nominal = lift(&chain.links, &Program::nominal(chain.len()), 0);
    let faults = enumerate(chain);
    let first_difference = faults
        .iter()
        .map(|f| {
            let (links, program) = f.apply(chain);
            nominal.first_difference(&lift(&links, &program, 0))
        })
        .collect();
    FaultAnalysis {
        faults,
        first_difference,
    }
}

/// Whether a fault is undetectable, decided exactly by the lifted Markov parameters (shift 0).
/// O(D³ q / 64) word operations.
pub fn undetectable(chain: &Chain, fault: &Fault) -> bool {
    let nominal = lift(&chain.links, &Program::nominal(chain.len()), 0);
    let (links, program) = fault.apply(chain);
    nominal.first_difference(&lift(&links, &program, 0)).is_none()
}

/// Synthesise a complete, small test set for a chain; also returns the faults proved undetectable.
///
/// # Method
/// Candidates: the `q` unit impulses (`u(0) = e_c`, then zeros) and, for `q > 1`, `candidates` random
/// input sequences. The impulses alone are complete: if a fault's first differing lifted Markov
/// parameter is `M_t` (`t ≤ 2D`, see [`crate::chain::Lifted::first_difference`]) and column `c` of the
/// difference is non-zero, the impulse `e_c` makes the responses differ at period `t` (all earlier
/// parameters agree). So a fault that no impulse detects within `2D + 1` periods is undetectable. With
/// one-bit words every non-zero input detects every detectable fault, `ord(U)` periods after the impulse
/// does (the response difference is the product of the fault's transfer-function difference and the
/// input's, both scalar power series), so the candidates' detections follow from the impulse's without
/// simulation: one test per chain. For `q > 1` the random candidates are simulated over 64 periods more
/// than the longest impulse test needs. Detection is computed by perturbation propagation
/// ([`Propagator`], exact); the impulses are simulated over a horizon that starts at the chain's delay
/// plus a margin and grows (×4) to at most `2D + 1` while faults remain undecided (neither detected nor
/// undetectable by their structure, [`Propagator::structurally_undetectable`]). A greedy set cover
/// picks tests until every detectable fault is covered; each picked test is cut after the last period at
/// which one of the faults it was picked for is first detected. Shift 0 only (the counting policy of
/// the reference page: from the zero state the other shifts delay the response by one period and detect
/// the same faults). A chain with a non-regular link is handled by [`synthesize_tests_direct`].
///
/// # Guarantees
/// Every detectable fault of the class is detected by some returned test (`missed = 0`); the returned
/// undetectable faults are proved so (by their structure, or by the impulses over `2D + 1` periods).
///
/// # Complexity
/// Per impulse and horizon `H`, one nominal simulation, O(n · H · (d + q)), and one detection per fault,
/// O(1) for most faults (see [`crate::propagate`]); with `F = O(n² + n d²)` faults and `H ≈` the chain's
/// delay `≤ n·d`, about O(n² d) for one-bit words instead of the O(n⁴ d³) of whole-chain fault
/// simulation. For `q > 1`, the same per random candidate, and memory `4 F (q + candidates)` bytes for
/// the set cover, O(tests · F).
///
/// # Reference
/// V. Chvátal, "A greedy heuristic for the set-covering problem", Math. Oper. Res. 4(3), 1979.
pub fn synthesize_tests(chain: &Chain, candidates: usize, rng: &mut SplitMix64) -> (Vec<Test>, Vec<Fault>) {
    let prop = Propagator::new(chain);
    if !prop.is_regular() {
        return synthesize_tests_direct(chain, candidates, rng);
    }
    let (n, d, q) = (chain.len(), chain.links[0].f.rows(), chain.links[0].g.cols());
    let total = fault::count(n, d, q);
    let fault_of = |i: usize| fault::fault_at(n, d, q, i);
    let full = 2 * chain.state_dim() + 1;
    let impulse = |c: usize, len: usize| -> Vec<BitVec> {
        let mut seq = vec![BitVec::zeros(q); len];
        if len > 0 {
            seq[0].set(c, true);
        }
        seq
    };
    // First detection of every fault by every impulse (u32::MAX: none), over a growing horizon. With one
    // bit there is one impulse, and only the longest detection and the undecided faults are kept.
    const NONE: u32 = u32::MAX;
    let keep_all = q > 1;
    let mut det: Vec<Vec<u32>> = if keep_all {
        vec![vec![NONE; total]; q]
    } else {
        Vec::new()
    };
    let mut longest = 0usize; // max over detected faults of (first detection + 1), over all impulses
    let mut undecided: Vec<u32> = Vec::new();
    let mut horizon = if prop.delay() < NEVER {
        (prop.delay() + 4 * d + 64).min(full)
    } else {
        64.min(full)
    };
    let mut first_pass = true;
    loop {
        // One impulse's signals at a time: memory (n + 1) · horizon · q bits.
        let visiting: Vec<u32> = if first_pass {
            Vec::new()
        } else {
            std::mem::take(&mut undecided)
        };
        let mut hit = if keep_all {
            BitVec::zeros(0)
        } else {
            BitVec::zeros(total)
        };
        for c in 0..q {
            let r = prop.respond(&impulse(c, horizon));
            let mut row = det.get_mut(c); // the impulse's detections (only kept for q > 1)
            let mut visit = |i: usize| {
                if let Some(p) = prop.detect(&r, &fault_of(i)) {
                    longest = longest.max(p + 1);
                    match row.as_deref_mut() {
                        Some(v) => v[i] = p as u32,
                        None => hit.set(i, true),
                    }
                }
            };
            if first_pass {
                (0..total).for_each(&mut visit);
            } else {
                visiting.iter().for_each(|&i| visit(i as usize));
            }
        }
        let detected = |i: usize| {
            if keep_all {
                det.iter().any(|v| v[i] != NONE)
            } else {
                hit.get(i)
            }
        };
        let still = |i: usize| !detected(i) && !prop.structurally_undetectable(&fault_of(i));
        undecided = if first_pass {
            (0..total).filter(|&i| still(i)).map(|i| i as u32).collect()
        } else {
            visiting.iter().copied().filter(|&i| still(i as usize)).collect()
        };
        first_pass = false;
        if undecided.is_empty() || horizon >= full {
            break;
        }
        horizon = (horizon * 4).min(full);
    }
    // What no impulse detects within 2D + 1 periods (or by its structure) is undetectable.
    let proved_set: std::collections::HashSet<u32> = undecided.iter().copied().collect();
    let mut proved: Vec<Fault> = Vec::new();
    let mut detectable: Vec<bool> = Vec::new();
    let mut left = 0usize;
    if keep_all {
        detectable = (0..total).map(|i| det.iter().any(|v| v[i] != NONE)).collect();
    }
    for i in 0..total {
        // Structurally undetectable faults are never detected; the other undetected ones are the
        // undecided ones left after the full horizon.
        let undetected = match detectable.get(i) {
            Some(&d) => !d,
            None => proved_set.contains(&(i as u32)) || prop.structurally_undetectable(&fault_of(i)),
        };
        if undetected {
            proved.push(fault_of(i));
        } else {
            left += 1;
        }
    }
    debug_assert!(
        chain.state_dim() > 96 || proved.iter().all(|f| undetectable(chain, f)),
        "impulses detect every detectable fault"
    );
    // The random candidates are 2D + 1 words each, drawn from the stream whatever part of them is used
    // (so that the stream, and with it every later chain's tests, does not depend on the horizons). Only
    // where each starts is kept; a word of q ≤ 64 bits takes one draw.
    let starts: Vec<SplitMix64> = (0..candidates)
        .map(|_| {
            let start = rng.clone();
            (0..full).for_each(|_| {
                rng.next_u64();
            });
            start
        })
        .collect();
    let draw = |start: &SplitMix64, len: usize| -> Vec<BitVec> {
        let mut r = start.clone();
        (0..len).map(|_| BitVec::random(q, || r.next_u64())).collect()
    };
    if left == 0 {
        return (Vec::new(), proved);
    }
    if !keep_all {
        // One-bit words: every non-zero input U detects every detectable fault φ, at period
        // det_impulse(φ) + ord(U) (ord: the first non-zero period), since the response difference is the
        // product of two scalar power series. So a random candidate of 2D + 1 words covers everything iff
        // ord(U) + longest − 1 < 2D + 1, and the greedy set cover picks the first such candidate (random
        // candidates are preferred to the impulse, so that chains of one shape get different test words),
        // cut after its last first detection; the impulse if none.
        let slack = full - longest; // ord(U) may be 0 ..= slack
        let pick = starts.iter().find_map(|start| {
            let mut r = start.clone();
            (0..=slack).find(|_| r.next_u64() & 1 == 1).map(|o| (start, o))
        });
        let input = match pick {
            Some((start, o)) => draw(start, longest + o),
            None => impulse(0, longest),
        };
        let reference = prop.respond(&input).output();
        return (
            vec![Test {
                shift: 0,
                input,
                reference,
            }],
            proved,
        );
    }
    // q > 1: random candidates, simulated over 64 periods more than the longest impulse test (a random
    // word sequence starts later than an impulse on a given channel with probability 2^-k after k
    // periods, and a test is cut after its last needed period anyway), on the detectable faults only.
    let len = (longest + 64).min(full.max(longest));
    let mut inputs: Vec<Vec<BitVec>> = (0..q).map(|c| impulse(c, len)).collect();
    for start in &starts {
        let input = draw(start, len.min(full));
        let resp = prop.respond(&input);
        let hits: Vec<u32> = (0..total)
            .map(|i| {
                if detectable[i] {
                    prop.detect(&resp, &fault_of(i)).map_or(NONE, |p| p as u32)
                } else {
                    NONE
                }
            })
            .collect();
        det.push(hits);
        inputs.push(input);
    }
    let mut covered: Vec<bool> = detectable.iter().map(|&x| !x).collect();
    let picked = greedy_cover(inputs.len(), q, &mut covered, |t, i| {
        (det[t][i] != NONE).then_some(det[t][i] as usize)
    });
    let tests = picked
        .into_iter()
        .map(|(t, cut)| {
            let input: Vec<BitVec> = inputs[t][..cut].to_vec();
            let reference = prop.respond(&input).output();
            Test {
                shift: 0,
                input,
                reference,
            }
        })
        .collect();
    (tests, proved)
}

/// The test synthesis by whole-chain fault simulation: the method of [`synthesize_tests`] with every
/// fault simulated by [`BitChain`] over `2D + 1` periods for every candidate. It is what
/// [`synthesize_tests`] falls back to for a chain with a non-regular link
/// ([`Propagator::is_regular`]), and an independent check of it on small chains.
///
///
/// # Method
/// Candidates: the `q` unit impulses (`u(0) = e_c`, then zeros) and `candidates` random input sequences,
/// all of `2D + 1` periods. The impulses alone are complete: if a fault's first differing lifted Markov
/// parameter is `M_t` (`t ≤ 2D`, see [`crate::chain::Lifted::first_difference`]) and column `c` of the
/// difference is non-zero, the impulse `e_c` makes the responses differ at period `t` (all earlier
/// parameters agree). Every candidate is fault-simulated bit-parallel against every fault; a fault that
/// no candidate detects is therefore undetectable, and this is confirmed by the exact Markov decision.
/// A greedy set cover picks tests until every detected fault is covered; each picked test is cut after
/// the last period at which one of the faults it was picked for is first detected. Shift 0 only (the
/// counting policy of the reference page: from the zero state the other shifts delay the response by one
/// period and detect the same faults).
///
/// # Guarantees
/// Every detectable fault of the class is detected by some returned test (`missed = 0`); the returned
/// undetectable faults are proved so.
///
/// # Complexity
/// (q + candidates) bit-parallel fault simulations of the chain, O((q + c) · ⌈F/64⌉ · D · N · d(d + q))
/// word operations with F = O(n² + n d²) faults; O(D³ q / 64) per undetectable fault; the set cover
/// O(tests · F).
///
/// # Reference
/// V. Chvátal, "A greedy heuristic for the set-covering problem", Math. Oper. Res. 4(3), 1979.
pub fn synthesize_tests_direct(
    chain: &Chain,
    candidates: usize,
    rng: &mut SplitMix64,
) -> (Vec<Test>, Vec<Fault>) {
    let q = chain.links[0].g.cols();
    let program = Program::nominal(chain.len());
    let faults = enumerate(chain);
    let horizon = 2 * chain.state_dim() + 1;
    let mut inputs: Vec<Vec<BitVec>> = (0..q)
        .map(|c| {
            let mut seq = vec![BitVec::zeros(q); horizon];
            seq[0].set(c, true);
            seq
        })
        .collect();
    for _ in 0..candidates {
        inputs.push(
            (0..horizon)
                .map(|_| BitVec::random(q, || rng.next_u64()))
                .collect(),
        );
    }
    let sim = BitChain::new(chain);
    let run = |input: &[BitVec], faults: &[Fault]| {
        let reference = simulate(&chain.links, &program, 0, input);
        sim.detect(faults, 0, input, &reference)
    };
    // The impulses first, on every fault: what they miss is undetectable. The random candidates then
    // only need the detectable faults (so that batches stop as soon as all their lanes are detected).
    let mut detections: Vec<Vec<Option<usize>>> =
        inputs[..q].iter().map(|input| run(input, &faults)).collect();
    let detectable: Vec<usize> = (0..faults.len())
        .filter(|&i| detections.iter().any(|d| d[i].is_some()))
        .collect();
    let subset: Vec<Fault> = detectable.iter().map(|&i| faults[i]).collect();
    for input in &inputs[q..] {
        let hits = run(input, &subset);
        let mut full = vec![None; faults.len()];
        for (&i, h) in detectable.iter().zip(hits) {
            full[i] = h;
        }
        detections.push(full);
    }
    let mut covered: Vec<bool> = (0..faults.len())
        .map(|i| detections.iter().all(|d| d[i].is_none()))
        .collect();
    let proved: Vec<Fault> = (0..faults.len())
        .filter(|&i| covered[i])
        .map(|i| faults[i])
        .collect();
    debug_assert!(
        proved.iter().all(|f| undetectable(chain, f)),
        "impulses detect every detectable fault"
    );
    let picked = greedy_cover(inputs.len(), q, &mut covered, |t, i| detections[t][i]);
    let tests = picked
        .into_iter()
        .map(|(t, len)| {
            let input: Vec<BitVec> = inputs[t][..len].to_vec();
            let reference = simulate(&chain.links, &program, 0, &input);
            Test {
                shift: 0,
                input,
                reference,
            }
        })
        .collect();
    (tests, proved)
}

/// Greedy set cover of the faults not yet `covered` by `candidates` candidate tests, `first(t, i)` being
/// the first period at which candidate `t` detects fault `i`: repeatedly the candidate detecting most
/// uncovered faults (on a tie a random candidate, index ≥ `q`, before an impulse, then the lowest
/// index), until every fault some candidate detects is covered. Returns `(candidate, length)` per pick,
/// the length ending after the last period at which a fault the candidate was picked for is first
/// detected. O(picks · candidates · faults).
///
/// Reference: V. Chvátal, "A greedy heuristic for the set-covering problem", Math. Oper. Res. 4(3), 1979.
fn greedy_cover(
    candidates: usize,
    q: usize,
    covered: &mut [bool],
    first: impl Fn(usize, usize) -> Option<usize>,
) -> Vec<(usize, usize)> {
    let mut picked = Vec::new();
    loop {
        let gain = |t: usize, covered: &[bool]| {
            covered
                .iter()
                .enumerate()
                .filter(|&(i, c)| !*c && first(t, i).is_some())
                .count()
        };
        let Some(best) = (0..candidates).max_by_key(|&t| (gain(t, covered), t >= q, std::cmp::Reverse(t)))
        else {
            return picked;
        };
        let mut len = 0;
        let mut any = false;
        for (i, c) in covered.iter_mut().enumerate() {
            if let (Some(p), false) = (first(best, i), *c) {
                *c = true;
                any = true;
                len = len.max(p + 1);
            }
        }
        if !any {
            return picked;
        }
        picked.push((best, len));
    }
}

/// The parallel model: chains over the computational paths of a graph, with their tests.
#[derive(Clone, Debug)]
pub struct ParallelModel {
    /// Link dimensions.
    pub dims: WordDims,
    /// Module names.
    pub modules: Vec<String>,
    /// Input modules.
    pub inputs: Vec<usize>,
    /// Output modules.
    pub outputs: Vec<usize>,
    /// Exchanges.
    pub edges: Vec<(usize, usize)>,
    /// The chains, one per computational path.
    pub chains: Vec<Chain>,
    /// The tests of each chain.
    pub tests: Vec<Vec<Test>>,
}

impl ParallelModel {
    /// State dimension of the whole model, `Σ_j n_j · d`.
    pub fn state_dim(&self) -> usize {
        self.chains.iter().map(Chain::state_dim).sum()
    }
    /// Number of tests.
    pub fn test_count(&self) -> usize {
        self.tests.iter().map(Vec::len).sum()
    }
    /// Total test length in periods.
    pub fn test_periods(&self) -> usize {
        self.tests.iter().flatten().map(Test::len).sum()
    }
}

/// Build the parallel model of `g` over the computational paths `paths` and synthesise its tests.
///
/// Deterministic: the same graph, paths and options give the same model.
pub fn synthesize(
    g: &InformationGraph,
    paths: &[Vec<usize>],
    opts: &SynthOptions,
) -> Result<ParallelModel, SynthError> {
    check_size(paths, opts)?;
    let mut rng = SplitMix64(opts.seed);
    let mut chains = Vec::with_capacity(paths.len());
    for (id, path) in paths.iter().enumerate() {
        chains.push(draw_chain(id, path, opts.dims, &mut rng, opts.attempts)?);
    }
    let tests = chains
        .iter()
        .map(|chain| synthesize_tests(chain, opts.candidates, &mut rng).0)
        .collect();
    Ok(ParallelModel {
        dims: opts.dims,
        modules: g.modules().to_vec(),
        inputs: g.inputs().to_vec(),
        outputs: g.outputs().to_vec(),
        edges: g.edges().to_vec(),
        chains,
        tests,
    })
}
