//! Synthesis of the parallel model: links with memory, chosen so that every chain is controllable and
//! observable for every shift; complete test sets and reference responses.

use dyndiag_gf2::{BitMatrix, BitVec};
use dyndiag_graph::InformationGraph;
use dyndiag_graph::generate::SplitMix64;

use crate::bitsim::BitChain;
use crate::chain::{Chain, Link, Program, WordDims, lift, simulate};
use crate::fault::{Fault, enumerate};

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
    /// A chain whose state dimension (links × d) exceeds [`MAX_CHAIN_STATE_DIM`].
    #[error(
        "chain {chain}: {links} links of state dimension {d} give the chain a state dimension of {state_dim}, more than the limit of {MAX_CHAIN_STATE_DIM} (synthesis holds O(state dimension²) fault detections; docs/parallel-model.md)"
    )]
    TooLarge {
        /// Chain number (the computational path's).
        chain: usize,
        /// Links of the chain (modules of its path).
        links: usize,
        /// State dimension of every link.
        d: usize,
        /// links × d.
        state_dim: usize,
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

/// The largest state dimension of one chain (its links × the link dimension d): 1024.
///
/// Derivation: synthesis fault-simulates every fault of a chain against every candidate test and keeps
/// the first detecting period of each pair — `(q + candidates) · F` entries of 16 bytes, with
/// F ≈ 2 N² + N (d² + 2 d q) ≤ 3 D² faults for N links and state dimension D = N d — and lifts the chain
/// into D × D bit matrices (D²/8 bytes each). At D = 1024 and d = 1 (the worst case, the most links) that
/// is about 1.7 GB, measured 1.3 GB (200 MB at D = 400, growing as D²), within the 8 GiB budget of the
/// machine the limits were chosen for (24 GiB, 2 cores); the time grows as D³ (130 s at D = 400, about
/// half an hour at 1024). A 200 000-link chain would need a 5 GB matrix per lift and years.
pub const MAX_CHAIN_STATE_DIM: usize = 1024;

/// Check the link dimensions and that every path gives a chain within [`MAX_CHAIN_STATE_DIM`], before
/// anything is allocated.
pub fn check_dims(paths: &[Vec<usize>], dims: WordDims) -> Result<(), SynthError> {
    let (d, q) = (dims.state, dims.word);
    if q == 0 || q > d || d > 64 || d % q != 0 {
        return Err(SynthError::Dims { state: d, word: q });
    }
    for (chain, path) in paths.iter().enumerate() {
        let state_dim = path.len().saturating_mul(d);
        if state_dim > MAX_CHAIN_STATE_DIM {
            return Err(SynthError::TooLarge {
                chain,
                links: path.len(),
                d,
                state_dim,
            });
        }
    }
    Ok(())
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
/// ([`crate::minimal::try_controllable_and_observable`]; never within [`MAX_CHAIN_STATE_DIM`]).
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
/// The result is verified with the Kalman rank tests for every shift anyway.
///
/// # Errors
/// [`SynthError::Dims`] unless `1 ≤ q ≤ d ≤ 64` and `q` divides `d`; [`SynthError::NoLinks`] if the
/// check fails (it cannot, by the argument above; the error exists so that a failure is reported, not
/// hidden).
///
/// # Complexity
/// O(n · d³/64) to draw, plus the check: N lifts and Kalman ranks, O(N · D³/64) word operations.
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
pub fn synthesize_tests(chain: &Chain, candidates: usize, rng: &mut SplitMix64) -> (Vec<Test>, Vec<Fault>) {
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
    let mut left = covered.iter().filter(|&&c| !c).count();
    // Greedy set cover.
    let mut picked: Vec<(usize, usize)> = Vec::new(); // (candidate, length)
    while left > 0 {
        let best = (0..inputs.len())
            .max_by_key(|&t| {
                let gain = detections[t]
                    .iter()
                    .zip(&covered)
                    .filter(|(d, c)| d.is_some() && !**c)
                    .count();
                (gain, t >= q, std::cmp::Reverse(t))
            })
            .expect("candidates exist");
        let mut len = 0;
        for (i, det) in detections[best].iter().enumerate() {
            if let (Some(p), false) = (det, covered[i]) {
                covered[i] = true;
                left -= 1;
                len = len.max(p + 1);
            }
        }
        picked.push((best, len));
    }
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
    check_dims(paths, opts.dims)?;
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
