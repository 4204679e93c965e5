//! Verification of a parallel model against its tests: fault simulation of the whole fault class.

use std::collections::BTreeMap;

use dyndiag_gf2::BitVec;

use crate::bitsim::BitChain;
use crate::chain::{Chain, Program, simulate};
use crate::fault::{self, Fault, FaultKind, enumerate};
use crate::propagate::{Propagator, Response};
use crate::synth::{ParallelModel, Test, undetectable};

/// Counts for one kind of fault.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Counts {
    /// Faults of the class.
    pub faults: usize,
    /// Detected by at least one test.
    pub detected: usize,
    /// Proved undetectable (input/output equivalent to the fault-free chain from the zero state).
    pub undetectable: usize,
    /// Detectable but detected by no test.
    pub missed: usize,
}

impl Counts {
    fn add(&mut self, o: &Counts) {
        self.faults += o.faults;
        self.detected += o.detected;
        self.undetectable += o.undetectable;
        self.missed += o.missed;
    }
}

/// The result of [`verify`].
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct VerifyReport {
    /// Per fault kind, over all chains.
    pub by_kind: BTreeMap<FaultKind, Counts>,
    /// Per chain, all kinds.
    pub by_chain: Vec<Counts>,
    /// System-level misaddressing into a link of another chain. The sending chain then behaves exactly as
    /// under the lost exchange of that session, so such a fault is detected whenever that lost exchange
    /// is; these are counted from the lost-exchange results rather than simulated one by one.
    pub misroute_other_chain: Counts,
    /// Tests whose exported reference differs from the fault-free response: `(chain, test, period)`.
    pub reference_mismatches: Vec<(usize, usize, usize)>,
    /// Fault × test × period evaluations performed by the simulator (for throughput figures).
    pub evaluations: u64,
}

impl VerifyReport {
    /// The totals over all kinds of single-chain faults.
    pub fn total(&self) -> Counts {
        let mut t = Counts::default();
        self.by_kind.values().for_each(|c| t.add(c));
        t
    }
}

/// Decide, for every fault of the class of every chain, whether the chain's tests detect it, decide
/// exactly whether each fault no test detects is detectable at all, and check the references.
///
/// # Method
/// Per chain with regular links ([`Propagator::is_regular`]; always for one-bit words and drawn links),
/// each test is simulated once fault-free and every fault's first detection follows by perturbation
/// propagation ([`crate::propagate`]); a test under shift `s ≥ 1` is the shift-0 test of its first
/// `L − 1` words delayed by one period (from the zero state the sessions before the first session 0
/// change nothing), so it is evaluated as such, its reference word 0 required to be zero. A fault no test
/// detects is undetectable by its structure ([`Propagator::structurally_undetectable`]) or else decided by
/// the `q` impulses over `2D + 1` periods (the lifted Markov parameters, Cayley–Hamilton). A test whose
/// reference is not the fault-free response is reported in `reference_mismatches` and credited with no
/// detection (it would raise alarms on the fault-free chain). A chain with a non-regular link is fault
/// simulated by [`BitChain`] and decided by lifted Markov parameters, as [`verify_chain_direct`].
///
/// # Guarantees
/// `missed` counts exactly the detectable faults that no test detects.
///
/// # Complexity
/// Per chain with F = O(n² + n d²) faults and T tests of L periods: T nominal simulations O(n · L · (d + q))
/// plus O(T · F) detections (O(1) each for most faults, see [`crate::propagate`]), plus q impulse
/// simulations over 2D + 1 periods only if some undetected fault is not structurally undetectable.
/// Memory: F bits and (n + 1) · L · q bits.
pub fn verify(model: &ParallelModel) -> VerifyReport {
    let mut report = VerifyReport::default();
    let total_links: usize = model.chains.iter().map(|c| c.len()).sum();
    for (j, chain) in model.chains.iter().enumerate() {
        let prop = Propagator::new(chain);
        let (chain_counts, lost_detected) = if prop.is_regular() {
            verify_chain(&prop, chain, j, &model.tests[j], &mut report)
        } else {
            verify_chain_direct(chain, j, &model.tests[j], &mut report)
        };
        // Misaddressing of sessions 0..n-1 (those that deliver to a link) into any link of another chain.
        let others = total_links - chain.len();
        for &ok in &lost_detected[..chain.len()] {
            report.misroute_other_chain.faults += others;
            if ok {
                report.misroute_other_chain.detected += others;
            } else {
                report.misroute_other_chain.missed += others;
            }
        }
        report.by_chain.push(chain_counts);
    }
    report
}

/// Count one fault's outcome into the per-kind and per-chain counts.
fn tally(report: &mut VerifyReport, chain_counts: &mut Counts, kind: FaultKind, outcome: Outcome) {
    let c = report.by_kind.entry(kind).or_default();
    c.faults += 1;
    chain_counts.faults += 1;
    match outcome {
        Outcome::Detected => {
            c.detected += 1;
            chain_counts.detected += 1;
        }
        Outcome::Undetectable => {
            c.undetectable += 1;
            chain_counts.undetectable += 1;
        }
        Outcome::Missed => {
            c.missed += 1;
            chain_counts.missed += 1;
        }
    }
}

#[derive(Clone, Copy)]
enum Outcome {
    Detected,
    Undetectable,
    Missed,
}

/// One chain by perturbation propagation; returns its counts and, per session, whether its lost
/// exchange is detected.
fn verify_chain(
    prop: &Propagator,
    chain: &Chain,
    j: usize,
    tests: &[Test],
    report: &mut VerifyReport,
) -> (Counts, Vec<bool>) {
    let (n, d, q) = (chain.len(), chain.links[0].f.rows(), chain.links[0].g.cols());
    let total = fault::count(n, d, q);
    let fault_of = |i: usize| fault::fault_at(n, d, q, i);
    let mut detected = BitVec::zeros(total);
    for (t, test) in tests.iter().enumerate() {
        let len = test.input.len();
        report.evaluations += (total * len) as u64;
        let mut ok = true;
        if test.reference.len() != len {
            report
                .reference_mismatches
                .push((j, t, test.reference.len().min(len)));
            ok = false;
        }
        // Shift s ≥ 1: the shift-0 test of the first L − 1 words, one period later.
        let offset = usize::from(test.shift != 0);
        let input = &test.input[..len.saturating_sub(offset)];
        let resp = prop.respond(input);
        let zero_first = offset == 0 || test.reference.first().is_none_or(|w| w.is_zero());
        let mismatch = if !zero_first {
            Some(0)
        } else {
            (0..resp.len())
                .find(|&p| {
                    test.reference
                        .get(p + offset)
                        .is_some_and(|w| !resp.output_is(p, w))
                })
                .map(|p| p + offset)
        };
        if let Some(p) = mismatch {
            report.reference_mismatches.push((j, t, p));
            ok = false;
        }
        if !ok {
            continue;
        }
        for i in 0..total {
            if !detected.get(i) && prop.detect(&resp, &fault_of(i)).is_some() {
                detected.set(i, true);
            }
        }
    }
    // The undetected faults: structurally undetectable, or decided by the impulses over 2D + 1 periods.
    let needs_impulses =
        (0..total).any(|i| !detected.get(i) && !prop.structurally_undetectable(&fault_of(i)));
    let impulses: Vec<Response> = if needs_impulses {
        let full = 2 * chain.state_dim() + 1;
        (0..q)
            .map(|c| {
                let mut seq = vec![BitVec::zeros(q); full];
                seq[0].set(c, true);
                prop.respond(&seq)
            })
            .collect()
    } else {
        Vec::new()
    };
    let mut chain_counts = Counts::default();
    let mut lost_detected = vec![false; chain.sessions()];
    for i in 0..total {
        let fault = fault_of(i);
        let outcome = if detected.get(i) {
            if let Fault::Lost { session } = fault {
                lost_detected[session] = true;
            }
            Outcome::Detected
        } else if prop.structurally_undetectable(&fault)
            || impulses.iter().all(|r| prop.detect(r, &fault).is_none())
        {
            Outcome::Undetectable
        } else {
            Outcome::Missed
        };
        tally(report, &mut chain_counts, fault.kind(), outcome);
    }
    (chain_counts, lost_detected)
}

/// One chain by whole-chain fault simulation ([`BitChain`], every test as given, detection against the
/// exported reference) and the exact decision of each undetected fault by lifted Markov parameters
/// ([`undetectable`]): O(T · ⌈F/64⌉ · L · N · d(d + q)) + O(D³ q / 64) per undetected fault. The method for
/// chains with a non-regular link, and an independent check of [`verify`] on small chains.
pub fn verify_chain_direct(
    chain: &Chain,
    j: usize,
    tests: &[Test],
    report: &mut VerifyReport,
) -> (Counts, Vec<bool>) {
    let program = Program::nominal(chain.len());
    let faults = enumerate(chain);
    let sim = BitChain::new(chain);
    let mut detected = vec![false; faults.len()];
    for (t, test) in tests.iter().enumerate() {
        let nominal = simulate(&chain.links, &program, test.shift, &test.input);
        if let Some(p) = nominal.iter().zip(&test.reference).position(|(a, b)| a != b) {
            report.reference_mismatches.push((j, t, p));
        }
        if test.reference.len() != test.input.len() {
            report
                .reference_mismatches
                .push((j, t, test.reference.len().min(test.input.len())));
        }
        let hits = sim.detect(&faults, test.shift, &test.input, &test.reference);
        report.evaluations += (faults.len() * test.len()) as u64;
        for (d, h) in detected.iter_mut().zip(hits) {
            *d |= h.is_some();
        }
    }
    let mut chain_counts = Counts::default();
    let mut lost_detected = vec![false; chain.sessions()];
    for (i, fault) in faults.iter().enumerate() {
        let outcome = if detected[i] {
            if let Fault::Lost { session } = fault {
                lost_detected[*session] = true;
            }
            Outcome::Detected
        } else if undetectable(chain, fault) {
            Outcome::Undetectable
        } else {
            Outcome::Missed
        };
        tally(report, &mut chain_counts, fault.kind(), outcome);
    }
    (chain_counts, lost_detected)
}
