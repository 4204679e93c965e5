//! Perturbation propagation agrees with direct simulation, fault by fault and test by test.

mod common;
use common::random_chain;
use dyndiag_gf2::BitVec;
use dyndiag_parallel::bitsim::detect_plain;
use dyndiag_parallel::chain::{Chain, Program, WordDims, simulate};
use dyndiag_parallel::fault::enumerate;
use dyndiag_parallel::propagate::Propagator;
use dyndiag_parallel::synth::draw_chain;
use dyndiag_rng::SplitMix64;
use proptest::prelude::*;

/// Inputs of several shapes: random, an impulse on one channel, sparse, all zero.
fn input(seed: u64, kind: u8, len: usize, q: usize) -> Vec<BitVec> {
    let mut rng = SplitMix64(seed ^ 0x5EED);
    (0..len)
        .map(|p| match kind % 4 {
            0 => BitVec::random(q, || rng.next_u64()),
            1 => {
                let mut w = BitVec::zeros(q);
                if p == 0 {
                    w.set((seed as usize) % q, true);
                }
                w
            }
            2 => {
                if rng.next_u64().is_multiple_of(5) {
                    BitVec::random(q, || rng.next_u64())
                } else {
                    BitVec::zeros(q)
                }
            }
            _ => BitVec::zeros(q),
        })
        .collect()
}

fn compare(chain: &Chain, inputs: &[BitVec]) -> Result<(), TestCaseError> {
    let prop = Propagator::new(chain);
    prop_assume!(prop.is_regular());
    let faults = enumerate(chain);
    let reference = simulate(&chain.links, &Program::nominal(chain.len()), 0, inputs);
    let resp = prop.respond(inputs);
    prop_assert_eq!(resp.output(), reference.clone());
    let slow = detect_plain(chain, &faults, 0, inputs, &reference);
    for (fault, want) in faults.iter().zip(&slow) {
        let got = prop.detect(&resp, fault);
        prop_assert_eq!(got, *want, "fault {}", fault);
        if prop.structurally_undetectable(fault) {
            prop_assert_eq!(got, None, "structurally undetectable {} detected", fault);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]
    /// Arbitrary links (singular f, zero links, unobservable states) with one-bit words: always regular.
    #[test]
    fn agrees_with_direct_simulation_one_bit(seed in any::<u64>(), n in 1usize..8, d in 1usize..5,
                                             len in 0usize..24, kind in any::<u8>()) {
        let chain = random_chain(seed, n, d, 1);
        compare(&chain, &input(seed, kind, len, 1))?;
    }

    /// Wider words: the regular random chains.
    #[test]
    fn agrees_with_direct_simulation_wide(seed in any::<u64>(), n in 1usize..7, d in 1usize..6,
                                          q in 1usize..4, len in 0usize..20, kind in any::<u8>()) {
        let q = q.min(d);
        let chain = random_chain(seed, n, d, q);
        compare(&chain, &input(seed, kind, len, q))?;
    }

    /// Drawn links (the synthesis' own), several dimensions, longer chains and tests.
    #[test]
    fn agrees_on_drawn_chains(seed in any::<u64>(), n in 1usize..14, dq in 0usize..6,
                              len in 1usize..60, kind in any::<u8>()) {
        let (d, q) = [(1, 1), (2, 1), (3, 1), (4, 2), (6, 3), (8, 8)][dq];
        let mut rng = SplitMix64(seed);
        let path: Vec<usize> = (0..n).collect();
        let chain = draw_chain(0, &path, WordDims { state: d, word: q }, &mut rng, 10).unwrap();
        prop_assert!(Propagator::new(&chain).is_regular());
        compare(&chain, &input(seed, kind, len, q))?;
    }
}

/// Faults computed from their index are the enumerated ones, in the same order.
#[test]
fn fault_at_is_enumerate() {
    use dyndiag_parallel::fault::{count, fault_at};
    for (n, d, q) in [
        (1, 1, 1),
        (1, 3, 1),
        (2, 2, 1),
        (5, 2, 2),
        (7, 4, 2),
        (3, 6, 3),
        (4, 8, 8),
    ] {
        let chain = random_chain(n as u64, n, d, q);
        let all = enumerate(&chain);
        assert_eq!(all.len(), count(n, d, q));
        for (i, f) in all.iter().enumerate() {
            assert_eq!(fault_at(n, d, q, i), *f, "n {n} d {d} q {q} index {i}");
        }
    }
}

fn one_chain_model(
    chain: Chain,
    tests: Vec<dyndiag_parallel::synth::Test>,
) -> dyndiag_parallel::synth::ParallelModel {
    let n = chain.len();
    let d = chain.links[0].f.rows();
    let q = chain.links[0].g.cols();
    dyndiag_parallel::synth::ParallelModel {
        dims: WordDims { state: d, word: q },
        modules: (0..n).map(|i| format!("M{i}")).collect(),
        inputs: vec![0],
        outputs: vec![n - 1],
        edges: (1..n).map(|i| (i - 1, i)).collect(),
        chains: vec![chain],
        tests: vec![tests],
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(150))]
    /// `verify` (perturbation propagation, shifts reduced to shift 0, impulses for the undetected faults)
    /// counts exactly what whole-chain fault simulation and lifted Markov parameters count, on tests of
    /// any shift and length, and report the same wrong references (a test with a wrong reference is credited with no
    /// detection, so only correct models' counts are compared).
    #[test]
    fn verify_agrees_with_direct(seed in any::<u64>(), n in 1usize..7, d in 1usize..4, q in 1usize..3,
                                 tests in 0usize..4, corrupt in any::<bool>()) {
        use dyndiag_parallel::synth::Test;
        use dyndiag_parallel::verify::{VerifyReport, verify, verify_chain_direct};
        let q = q.min(d);
        let chain = random_chain(seed, n, d, q);
        prop_assume!(Propagator::new(&chain).is_regular());
        let mut rng = SplitMix64(seed ^ 0x7E57);
        let mut list = Vec::new();
        for t in 0..tests {
            let shift = (rng.next_u64() as usize) % (n + 1);
            let len = (rng.next_u64() as usize) % 20;
            let inp = input(seed.wrapping_add(t as u64), rng.next_u64() as u8, len, q);
            let mut reference = simulate(&chain.links, &Program::nominal(n), shift, &inp);
            if corrupt && !reference.is_empty() {
                let p = (rng.next_u64() as usize) % reference.len();
                reference[p].flip(0);
            }
            list.push(Test { shift, input: inp, reference });
        }
        let model = one_chain_model(chain.clone(), list.clone());
        let fast = verify(&model);
        let mut direct = VerifyReport::default();
        let (counts, _) = verify_chain_direct(&chain, 0, &list, &mut direct);
        prop_assert_eq!(&fast.reference_mismatches, &direct.reference_mismatches);
        if fast.reference_mismatches.is_empty() {
            prop_assert_eq!(fast.by_chain[0], counts);
            prop_assert_eq!(&fast.by_kind, &direct.by_kind);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(120))]
    /// Synthesis by perturbation propagation against synthesis by whole-chain fault simulation of every
    /// candidate over 2D + 1 periods: with one-bit words the very same tests (the detections of the random
    /// candidates follow from the impulse's), with wider words the same undetectable faults; both complete.
    #[test]
    fn synthesis_agrees_with_direct(seed in any::<u64>(), n in 1usize..9, dq in 0usize..6, candidates in 0usize..6) {
        use dyndiag_parallel::synth::{synthesize_tests, synthesize_tests_direct};
        use dyndiag_parallel::verify::{VerifyReport, verify_chain_direct};
        let (d, q) = [(1, 1), (2, 1), (3, 1), (2, 2), (4, 2), (6, 3)][dq];
        let mut rng = SplitMix64(seed);
        let path: Vec<usize> = (0..n).collect();
        let chain = if seed.is_multiple_of(3) {
            random_chain(seed, n, d, q) // arbitrary links: singular, zero, unobservable
        } else {
            draw_chain(0, &path, WordDims { state: d, word: q }, &mut rng, 10).unwrap()
        };
        prop_assume!(Propagator::new(&chain).is_regular());
        let (mut r1, mut r2) = (SplitMix64(seed ^ 1), SplitMix64(seed ^ 1));
        let (fast, fast_proved) = synthesize_tests(&chain, candidates, &mut r1);
        let (direct, direct_proved) = synthesize_tests_direct(&chain, candidates, &mut r2);
        let set = |v: &[dyndiag_parallel::fault::Fault]| v.iter().copied().collect::<std::collections::HashSet<_>>();
        prop_assert_eq!(set(&fast_proved), set(&direct_proved));
        prop_assert_eq!(r1.next_u64(), r2.next_u64(), "same random stream consumed");
        if q == 1 {
            prop_assert_eq!(&fast, &direct);
        }
        let mut report = VerifyReport::default();
        let (counts, _) = verify_chain_direct(&chain, 0, &fast, &mut report);
        prop_assert_eq!(counts.missed, 0);
        prop_assert_eq!(counts.undetectable, fast_proved.len());
        prop_assert!(report.reference_mismatches.is_empty());
    }
}
