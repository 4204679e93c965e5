//! The bit-parallel fault simulator agrees with the plain one-fault-at-a-time simulator.

mod common;
use common::random_chain;
use dyndiag_gf2::BitVec;
use dyndiag_parallel::bitsim::{BitChain, detect_plain};
use dyndiag_parallel::chain::{Program, simulate};
use dyndiag_parallel::fault::enumerate;
use dyndiag_rng::SplitMix64;
use proptest::prelude::*;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn bit_parallel_agrees_with_plain(seed in any::<u64>(), n in 1usize..7, d in 1usize..5, q in 1usize..4,
                                      len in 1usize..12, shift_pick in any::<usize>()) {
        let q = q.min(d);
        let chain = random_chain(seed, n, d, q);
        let faults = enumerate(&chain);
        let mut rng = SplitMix64(seed ^ 0xABCD);
        let inputs: Vec<BitVec> = (0..len).map(|_| BitVec::random(q, || rng.next_u64())).collect();
        let shift = shift_pick % chain.sessions();
        let reference = simulate(&chain.links, &Program::nominal(n), shift, &inputs);
        let fast = BitChain::new(&chain).detect(&faults, shift, &inputs, &reference);
        let slow = detect_plain(&chain, &faults, shift, &inputs, &reference);
        for (i, (a, b)) in fast.iter().zip(&slow).enumerate() {
            prop_assert_eq!(a, b, "fault {} ({})", i, faults[i]);
        }
    }
}

/// More than 64 faults per chain exercises several batches and lane masks.
#[test]
fn many_batches() {
    let chain = random_chain(7, 9, 4, 2);
    let faults = enumerate(&chain);
    assert!(faults.len() > 200);
    let mut rng = SplitMix64(1);
    let inputs: Vec<BitVec> = (0..30).map(|_| BitVec::random(2, || rng.next_u64())).collect();
    let reference = simulate(&chain.links, &Program::nominal(9), 0, &inputs);
    let fast = BitChain::new(&chain).detect(&faults, 0, &inputs, &reference);
    let slow = detect_plain(&chain, &faults, 0, &inputs, &reference);
    assert_eq!(fast, slow);
    assert!(fast.iter().filter(|x| x.is_some()).count() > faults.len() / 2);
}
