//! The one random source of dyndiag: SplitMix64 (Steele, Lea, Flood, "Fast splittable pseudorandom
//! number generators", OOPSLA 2014; the constants of Vigna's `splitmix64.c`), with uniform doubles
//! from the top 53 bits, integers below a bound and coin flips.
//!
//! Named and fixed, so that a seed gives the same numbers on every platform and version: every
//! seeded draw of dyndiag comes from here (only the live system's keys and session numbers come
//! from the operating system) — the parallel model's links and candidate tests
//! (`dyndiag_parallel::synth`), the live system's delivery order, jitter and injected faults
//! (`dyndiag_live`), the generated graphs of the tests and benchmarks (`dyndiag_graph::generate`),
//! and the simulated runs of a plant (`dyndiag_functional::rng::Rng`, which adds the normal deviates
//! and the streams of a campaign's runs). Changing anything here changes those outputs.
//!
//! No dependencies and `no_std`, so that every crate of the workspace, the module-side core
//! included, can use it without changing its place in the layering.

#![no_std]

/// The SplitMix64 generator; the `u64` is its whole state (the seed, before the first draw).
///
/// ```
/// use dyndiag_rng::SplitMix64;
/// let mut r = SplitMix64(7);
/// let (a, b) = (r.next_u64(), r.uniform());
/// assert!((0.0..1.0).contains(&b));
/// let mut again = SplitMix64(7);
/// assert_eq!((again.next_u64(), again.uniform()), (a, b));
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits: the state advanced by the golden-ratio increment, then mixed by
    /// Stafford's variant 13 of MurmurHash3's finaliser.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform on [0, 1): the top 53 bits of one draw, times 2⁻⁵³ (exact: every multiple of 2⁻⁵³
    /// in [0, 1) equally likely).
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform integer in `0..n` (`n > 0`) from one draw, by Lemire's multiply-shift (bias
    /// below 2⁻³²·n).
    #[inline]
    pub fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next_u64()) * n as u128) >> 64) as usize
    }

    /// `true` with probability `p` (never for `p ≤ 0`); one draw whatever `p`.
    #[inline]
    pub fn chance(&mut self, p: f64) -> bool {
        self.uniform() <= p && p > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::SplitMix64;

    /// The reference outputs of `splitmix64.c` (Vigna), seeded with 1234567, and the first output
    /// from seed 0.
    #[test]
    fn the_reference_sequence() {
        let mut r = SplitMix64(1_234_567);
        let want = [
            6_457_827_717_110_365_317,
            3_203_168_211_198_807_973,
            9_817_491_932_198_370_423,
            4_593_380_528_125_082_431,
            16_408_922_859_458_223_821,
        ];
        for w in want {
            assert_eq!(r.next_u64(), w);
        }
        assert_eq!(
            r.0,
            1_234_567u64.wrapping_add(5u64.wrapping_mul(0x9E37_79B9_7F4A_7C15))
        );
        assert_eq!(SplitMix64(0).next_u64(), 0xE220_A839_7B1D_CDAF);
    }

    /// The derived draws are the arithmetic their documentation gives, on the same bits (they fix
    /// outputs: a generated graph, a synthesised model, a simulated run).
    #[test]
    fn derived_draws_are_their_definitions() {
        let (mut r, mut bits) = (SplitMix64(99), SplitMix64(99));
        for i in 0..10_000u64 {
            let n = (i as usize % 97) + 1;
            let p = (i % 11) as f64 / 10.0 - 0.05;
            match i % 3 {
                0 => {
                    let u = r.uniform();
                    let x = bits.next_u64() >> 11;
                    assert_eq!(u.to_bits(), (x as f64 / 9_007_199_254_740_992.0).to_bits());
                    assert!((0.0..1.0).contains(&u));
                }
                1 => {
                    let k = r.below(n);
                    assert_eq!(k as u128, (u128::from(bits.next_u64()) * n as u128) >> 64);
                    assert!(k < n);
                }
                _ => {
                    let c = r.chance(p);
                    let u = (bits.next_u64() >> 11) as f64 / 9_007_199_254_740_992.0;
                    assert_eq!(c, u <= p && p > 0.0);
                }
            }
        }
        assert_eq!(r, bits);
        assert!(!SplitMix64(5).chance(0.0));
        assert!(SplitMix64(5).chance(1.0));
    }
}
