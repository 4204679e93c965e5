//! Generators shared by the parallel-model tests.

use dyndiag_gf2::BitMatrix;
use dyndiag_parallel::chain::{Chain, Link};
use dyndiag_rng::SplitMix64;

/// A chain of `n` links with uniformly random `f`, `g`, `h` (singular, zero, uncontrollable and
/// unobservable links included).
pub fn random_chain(seed: u64, n: usize, d: usize, q: usize) -> Chain {
    let mut rng = SplitMix64(seed);
    let links = (0..n)
        .map(|i| Link {
            module: i,
            f: BitMatrix::random(d, d, || rng.next_u64()),
            g: BitMatrix::random(d, q, || rng.next_u64()),
            h: BitMatrix::random(q, d, || rng.next_u64()),
        })
        .collect();
    Chain {
        id: 0,
        path: (0..n).collect(),
        links,
    }
}
