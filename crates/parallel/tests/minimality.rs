//! The fast minimality decision (`minimal::try_controllable_and_observable`: shift 0 only, the cascade
//! criterion for one-bit words) against the reference that lifts every shift and runs the Kalman rank
//! tests, on generated chains built to hit every branch: singular `f`, uncontrollable and unobservable
//! links, repeated characteristic polynomials, and numerators that share factors with characteristic
//! polynomials of earlier and of later links.

use dyndiag_gf2::{BitMatrix, Poly};
use dyndiag_parallel::chain::{Chain, Link, Program, WordDims, lift};
use dyndiag_parallel::minimal::{
    TooLargeForKalman, controllable_and_observable_kalman, lift_shift0, link_polynomials,
    max_kalman_state_dim, try_controllable_and_observable,
};
use dyndiag_parallel::synth::{MAX_CHAIN_STATE_DIM, controllable_and_observable, draw_chain};
use dyndiag_rng::SplitMix64;

/// Coefficients `c_0 … c_{len−1}` of a polynomial, lowest degree first.
fn coeffs(p: &Poly, len: usize) -> Vec<bool> {
    (0..len).map(|i| p.coeff(i)).collect()
}

fn poly(c: &[bool]) -> Poly {
    let exps: Vec<usize> = (0..c.len()).filter(|&i| c[i]).collect();
    Poly::from_exponents(&exps)
}

/// A random polynomial of degree exactly `deg`.
fn random_monic(deg: usize, rng: &mut SplitMix64) -> Poly {
    let mut c: Vec<bool> = (0..deg).map(|_| rng.next_u64() & 1 == 1).collect();
    c.push(true);
    poly(&c)
}

/// A random nonzero polynomial of degree below `len`.
fn random_nonzero(len: usize, rng: &mut SplitMix64) -> Poly {
    loop {
        let c: Vec<bool> = (0..len).map(|_| rng.next_u64() & 1 == 1).collect();
        if c.iter().any(|&b| b) {
            return poly(&c);
        }
    }
}

/// Companion matrix of the monic `p` of degree `m`: ones on the superdiagonal, last row the low
/// coefficients of `p`.
fn companion(p: &Poly) -> BitMatrix {
    let m = p.degree().unwrap();
    let mut f = BitMatrix::zeros(m, m);
    for r in 0..m.saturating_sub(1) {
        f.set(r, r + 1, true);
    }
    for (k, c) in coeffs(p, m).into_iter().enumerate() {
        f.set(m - 1, k, c);
    }
    f
}

fn invertible(d: usize, rng: &mut SplitMix64) -> (BitMatrix, BitMatrix) {
    loop {
        let t = BitMatrix::random(d, d, || rng.next_u64());
        if let Some(inv) = t.inverse() {
            return (t, inv);
        }
    }
}

/// A one-bit link with characteristic polynomial `p` (monic, degree d) and transfer numerator `num`
/// (degree < d) — `h (zI − f)⁻¹ g = num/p` — in controllable or observable canonical form (the other
/// property holding iff `gcd(num, p) = 1`), then in random coordinates.
fn canonical_link(p: &Poly, num: &Poly, rng: &mut SplitMix64) -> Link {
    let d = p.degree().unwrap();
    let f = companion(p);
    let mut g = BitMatrix::zeros(d, 1);
    let mut h = BitMatrix::zeros(1, d);
    g.set(d - 1, 0, true);
    for (i, c) in coeffs(num, d).into_iter().enumerate() {
        h.set(0, i, c);
    }
    let (f, g, h) = if rng.next_u64() & 1 == 1 {
        (f, g, h)
    } else {
        (f.transpose(), h.transpose(), g.transpose())
    };
    let (t, t_inv) = invertible(d, rng);
    Link {
        module: 0,
        f: t.mul(&f).mul(&t_inv),
        g: t.mul(&g),
        h: h.mul(&t_inv),
    }
}

/// Factors planted into characteristic polynomials and numerators so that they share roots.
fn palette() -> Vec<Poly> {
    vec![
        Poly::x(),
        Poly::from_exponents(&[1, 0]),
        Poly::from_exponents(&[2, 1, 0]),
        Poly::from_exponents(&[2, 0]),
        Poly::from_exponents(&[3, 1, 0]),
        Poly::from_exponents(&[3, 2, 0]),
        Poly::from_exponents(&[4, 1, 0]),
        Poly::from_exponents(&[4, 3, 2, 1, 0]),
        Poly::from_exponents(&[4, 2, 0]),
    ]
}

/// A random monic polynomial of degree `deg` with nonzero constant term (an invertible `f`).
fn random_unit_monic(deg: usize, rng: &mut SplitMix64) -> Poly {
    let mut p = random_monic(deg, rng);
    if !p.coeff(0) {
        p += &Poly::one();
    }
    p
}

/// One random one-bit link of state dimension `d`. With probability `wild` a link likely to be
/// non-minimal itself (random matrices, singular `f`, a numerator sharing a factor with its own
/// characteristic polynomial); otherwise a link with invertible `f` whose characteristic polynomial or
/// numerator may carry one of the chain's `planted` factors, or a repeat of one of the `earlier` links.
fn one_bit_link(d: usize, wild: f64, planted: &[Poly], earlier: &[Link], rng: &mut SplitMix64) -> Link {
    let fits: Vec<&Poly> = planted.iter().filter(|f| f.degree().unwrap() <= d).collect();
    if rng.chance(wild) {
        return match rng.below(4) {
            // Anything at all: singular f, uncontrollable, unobservable, h g = 0, …
            0 | 1 => Link {
                module: 0,
                f: BitMatrix::random(d, d, || rng.next_u64()),
                g: BitMatrix::random(d, 1, || rng.next_u64()),
                h: BitMatrix::random(1, d, || rng.next_u64()),
            },
            // Singular f in canonical form (controllable or observable, the other property iff the
            // numerator is coprime to p).
            2 => {
                let mut p = random_monic(d, rng);
                if p.coeff(0) {
                    p += &Poly::one();
                }
                canonical_link(&p, &random_nonzero(d, rng), rng)
            }
            // A planted factor in both polynomials of the link.
            _ => match fits.iter().find(|f| f.degree().unwrap() < d) {
                Some(&phi) => {
                    let k = phi.degree().unwrap();
                    let p = phi * &random_monic(d - k, rng);
                    canonical_link(&p, &(phi * &random_nonzero(d - k, rng)), rng)
                }
                None => canonical_link(&random_monic(d, rng), &random_nonzero(d, rng), rng),
            },
        };
    }
    match rng.below(100) {
        // As the synthesis draws them: numerator 1.
        0..35 => canonical_link(&random_unit_monic(d, rng), &Poly::one(), rng),
        // A random numerator.
        35..55 => canonical_link(&random_unit_monic(d, rng), &random_nonzero(d, rng), rng),
        // A planted factor in the characteristic polynomial or in the numerator (not both).
        55..90 if !fits.is_empty() => {
            let phi = fits[rng.below(fits.len())];
            let k = phi.degree().unwrap();
            if phi.coeff(0) && rng.chance(0.5) {
                let p = phi * &random_unit_monic(d - k, rng);
                canonical_link(&p, &Poly::one(), rng)
            } else if k < d {
                let num = phi * &random_nonzero(d - k, rng);
                canonical_link(&random_unit_monic(d, rng), &num, rng)
            } else {
                canonical_link(&random_unit_monic(d, rng), &Poly::one(), rng)
            }
        }
        // Repeat an earlier link of the same dimension: a copy, its f in new coordinates with a new
        // numerator, or its f with new g and h.
        _ => {
            let same: Vec<&Link> = earlier.iter().filter(|l| l.f.rows() == d).collect();
            if same.is_empty() {
                return canonical_link(&random_unit_monic(d, rng), &Poly::one(), rng);
            }
            let base = same[rng.below(same.len())];
            match rng.below(3) {
                0 => base.clone(),
                1 => {
                    let p = base.f.charpoly();
                    canonical_link(&p, &random_nonzero(d, rng), rng)
                }
                _ => Link {
                    module: 0,
                    f: base.f.clone(),
                    g: BitMatrix::random(d, 1, || rng.next_u64()),
                    h: BitMatrix::random(1, d, || rng.next_u64()),
                },
            }
        }
    }
}

/// The chain's chance of a wild link: none, few, some, many.
fn wildness(rng: &mut SplitMix64) -> f64 {
    [0.0, 0.05, 0.15, 0.5][rng.below(4)]
}

/// A one-bit chain of `n` links of state dimensions in `dims` (all equal, or mixed in one chain in a
/// fifth of the chains).
fn one_bit_chain(n: usize, dims: std::ops::RangeInclusive<usize>, seed: u64) -> Chain {
    let mut rng = SplitMix64(seed);
    let (lo, span) = (*dims.start(), dims.end() - dims.start() + 1);
    let d0 = lo + rng.below(span);
    let mixed = rng.chance(0.2);
    let wild = wildness(&mut rng);
    let all = palette();
    let planted: Vec<Poly> = (0..1 + rng.below(2))
        .map(|_| all[rng.below(all.len())].clone())
        .collect();
    let mut links: Vec<Link> = Vec::with_capacity(n);
    for i in 0..n {
        let d = if mixed { lo + rng.below(span) } else { d0 };
        let mut l = one_bit_link(d, wild, &planted, &links, &mut rng);
        l.module = i;
        links.push(l);
    }
    Chain {
        id: 0,
        path: (0..n).collect(),
        links,
    }
}

/// A two-bit link of state dimension `d`: with probability `wild` random matrices (singular `f`
/// likely); otherwise two canonical channels with invertible `f` (d even, the outputs sometimes
/// mixed), a repeat of an earlier link, or an invertible `f` with random `g` and `h`.
fn two_bit_link(d: usize, wild: f64, earlier: &[Link], rng: &mut SplitMix64) -> Link {
    let random = |rng: &mut SplitMix64| Link {
        module: 0,
        f: BitMatrix::random(d, d, || rng.next_u64()),
        g: BitMatrix::random(d, 2, || rng.next_u64()),
        h: BitMatrix::random(2, d, || rng.next_u64()),
    };
    if rng.chance(wild) {
        return random(rng);
    }
    match rng.below(100) {
        0..70 if d.is_multiple_of(2) => {
            let m = d / 2;
            let mut f = BitMatrix::zeros(d, d);
            let mut g = BitMatrix::zeros(d, 2);
            let mut h = BitMatrix::zeros(2, d);
            for ch in 0..2 {
                let p = random_unit_monic(m, rng);
                let num = if rng.chance(0.6) {
                    Poly::one()
                } else {
                    random_nonzero(m, rng)
                };
                let c = canonical_link(&p, &num, rng);
                f.set_block(ch * m, ch * m, &c.f);
                g.set_block(ch * m, ch, &c.g);
                h.set_block(ch, ch * m, &c.h);
            }
            if rng.chance(0.3) {
                // Couple the channels at the output.
                h = BitMatrix::random(2, 2, || rng.next_u64()).mul(&h);
            }
            let (t, t_inv) = invertible(d, rng);
            Link {
                module: 0,
                f: t.mul(&f).mul(&t_inv),
                g: t.mul(&g),
                h: h.mul(&t_inv),
            }
        }
        70..85 => {
            let same: Vec<&Link> = earlier.iter().filter(|l| l.f.rows() == d).collect();
            if same.is_empty() {
                random(rng)
            } else {
                same[rng.below(same.len())].clone()
            }
        }
        _ => {
            // Invertible f, random g and h.
            let (f, _) = invertible(d, rng);
            Link { f, ..random(rng) }
        }
    }
}

fn two_bit_chain(n: usize, seed: u64) -> Chain {
    let mut rng = SplitMix64(seed);
    let d0 = 1 + rng.below(4);
    let mixed = rng.chance(0.2);
    let wild = wildness(&mut rng);
    let mut links: Vec<Link> = Vec::with_capacity(n);
    for i in 0..n {
        let d = if mixed { 1 + rng.below(4) } else { d0 };
        let mut l = two_bit_link(d, wild, &links, &mut rng);
        l.module = i;
        links.push(l);
    }
    Chain {
        id: 0,
        path: (0..n).collect(),
        links,
    }
}

/// Chains per number of links: `default`, or `MINIMALITY_CASES` from the environment (for longer runs).
fn cases(default: u64) -> u64 {
    std::env::var("MINIMALITY_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Longest chain of the families: 10, or `MINIMALITY_MAX_LINKS` from the environment.
fn max_links() -> usize {
    std::env::var("MINIMALITY_MAX_LINKS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10)
}

/// Tally of outcomes, to show that the family exercises every combination.
#[derive(Default, Debug)]
struct Tally {
    cases: usize,
    both: usize,
    ctrl_only: usize,
    obs_only: usize,
    neither: usize,
    /// Every link minimal on its own, the chain not: decided by the cross-link gcd conditions.
    cross_link: usize,
    singular: usize,
}

impl Tally {
    fn add(&mut self, chain: &Chain, got: (bool, bool)) {
        self.cases += 1;
        match got {
            (true, true) => self.both += 1,
            (true, false) => self.ctrl_only += 1,
            (false, true) => self.obs_only += 1,
            (false, false) => self.neither += 1,
        }
        if chain.links.iter().any(|l| l.f.inverse().is_none()) {
            self.singular += 1;
        }
        if got != (true, true)
            && chain.links.iter().all(|l| {
                let single = Chain {
                    id: 0,
                    path: vec![0],
                    links: vec![l.clone()],
                };
                controllable_and_observable_kalman(&single) == (true, true)
            })
        {
            self.cross_link += 1;
        }
    }

    /// Each (controllable, observable) outcome in at least `combo` % of the cases, cross-link verdicts
    /// in `cross` %, singular f in `singular` % — for the default family (longer chains are mostly
    /// neither, so with `MINIMALITY_MAX_LINKS` set only the tally is printed).
    fn assert_coverage(&self, combo: usize, cross: usize, singular: usize) {
        eprintln!("{self:?}");
        if std::env::var_os("MINIMALITY_MAX_LINKS").is_some() {
            return;
        }
        let share = |k: usize| k * 100 / self.cases;
        assert!(
            [self.both, self.ctrl_only, self.obs_only, self.neither]
                .iter()
                .all(|&k| share(k) >= combo),
            "{self:?}"
        );
        assert!(
            share(self.cross_link) >= cross && share(self.singular) >= singular,
            "{self:?}"
        );
    }
}

/// 3000 one-bit chains of 1–10 links, d = 1–4 (some of mixed d): the cascade criterion equals the
/// all-shift Kalman reference in both properties, and the directly built shift-0 lift equals the
/// simulated one. `MINIMALITY_CASES` (chains per length, default 300) and `MINIMALITY_MAX_LINKS`
/// enlarge the family.
#[test]
fn cascade_criterion_equals_all_shift_kalman() {
    let mut tally = Tally::default();
    for n in 1..=max_links() {
        for s in 0..cases(300) {
            let seed = 1_000_003 * n as u64 + s;
            let chain = one_bit_chain(n, 1..=4, seed);
            let fast = try_controllable_and_observable(&chain).unwrap();
            let reference = controllable_and_observable_kalman(&chain);
            assert_eq!(
                fast, reference,
                "seed {seed}, n {n}: (controllable, observable) fast {fast:?} vs Kalman {reference:?}\n{chain:#?}"
            );
            assert_eq!(
                lift_shift0(&chain.links),
                lift(&chain.links, &Program::nominal(n), 0),
                "seed {seed}"
            );
            tally.add(&chain, fast);
        }
    }
    tally.assert_coverage(3, 5, 10);
}

/// 600 one-bit chains of 1–6 links with d = 5–8, where characteristic polynomials and numerators
/// have irreducible factors of degree up to 8 (Berlekamp splits of several factors).
#[test]
fn cascade_criterion_equals_all_shift_kalman_for_larger_links() {
    let mut tally = Tally::default();
    for n in 1..=max_links().min(6) {
        for s in 0..cases(300) / 3 {
            let seed = 5_000_011 * n as u64 + s;
            let chain = one_bit_chain(n, 5..=8, seed);
            let fast = try_controllable_and_observable(&chain).unwrap();
            let reference = controllable_and_observable_kalman(&chain);
            assert_eq!(
                fast, reference,
                "seed {seed}, n {n}: fast {fast:?} vs Kalman {reference:?}\n{chain:#?}"
            );
            tally.add(&chain, fast);
        }
    }
    tally.assert_coverage(3, 3, 5);
}

/// 1000 two-bit chains of 1–10 links (Kalman on shift 0 only, singular f included) against the
/// all-shift reference; a third of `MINIMALITY_CASES` per length.
#[test]
fn shift_zero_kalman_equals_all_shift_kalman_for_two_bit_words() {
    let mut tally = Tally::default();
    for n in 1..=max_links() {
        for s in 0..cases(300) / 3 {
            let seed = 7_000_001 * n as u64 + s;
            let chain = two_bit_chain(n, seed);
            let fast = try_controllable_and_observable(&chain).unwrap();
            let reference = controllable_and_observable_kalman(&chain);
            assert_eq!(
                fast, reference,
                "seed {seed}, n {n}: fast {fast:?} vs Kalman {reference:?}\n{chain:#?}"
            );
            assert_eq!(
                lift_shift0(&chain.links),
                lift(&chain.links, &Program::nominal(n), 0),
                "seed {seed}"
            );
            tally.add(&chain, fast);
        }
    }
    tally.assert_coverage(3, 1, 10);
}

/// A singular f: shift 0 cannot observe the chain while shift 1 can, so the verdict "observable under
/// every shift" must be (and is) no — and it is shift 0 that decides it.
#[test]
fn a_singular_link_is_unobservable_under_shift_zero_only() {
    let link = Link {
        module: 0,
        f: BitMatrix::zeros(1, 1),
        g: BitMatrix::identity(1),
        h: BitMatrix::identity(1),
    };
    let chain = Chain {
        id: 0,
        path: vec![0],
        links: vec![link],
    };
    let program = Program::nominal(1);
    let (l0, l1) = (lift(&chain.links, &program, 0), lift(&chain.links, &program, 1));
    assert!(!dyndiag_gf2::is_observable(&l0.a, &l0.c));
    assert!(dyndiag_gf2::is_observable(&l1.a, &l1.c));
    assert_eq!(try_controllable_and_observable(&chain), Ok((true, false)));
    assert_eq!(controllable_and_observable_kalman(&chain), (true, false));
}

/// The numerator is computed from the Markov parameters: on canonical links it is the planted one.
#[test]
fn link_polynomials_recover_the_transfer_function() {
    let mut rng = SplitMix64(3);
    for _ in 0..500 {
        let d = 1 + rng.below(6);
        let p = random_monic(d, &mut rng);
        let num = if rng.chance(0.1) {
            Poly::zero()
        } else {
            random_nonzero(d, &mut rng)
        };
        let link = canonical_link(&p, &num, &mut rng);
        assert_eq!(link_polynomials(&link), (p, num));
    }
}

/// A long chain with one cancelling pair far apart: the direction decides which property is lost.
/// `χ = (z+1)²` at position `a`, numerator `z+1` at position `b`: `a < b` loses observability only,
/// `b < a` controllability only. The same pattern on a short chain agrees with the Kalman reference.
#[test]
fn a_cancelling_pair_far_apart_is_found_in_a_long_chain() {
    let good = Poly::from_exponents(&[2, 1, 0]);
    let square = Poly::from_exponents(&[2, 0]);
    let root = Poly::from_exponents(&[1, 0]);
    let build = |n: usize, chi_at: usize, num_at: usize, rng: &mut SplitMix64| Chain {
        id: 0,
        path: (0..n).collect(),
        links: (0..n)
            .map(|i| {
                let p = if i == chi_at { &square } else { &good };
                let num = if i == num_at { &root } else { &Poly::one() };
                canonical_link(p, num, rng)
            })
            .collect(),
    };
    let mut rng = SplitMix64(11);
    for (n, a, b) in [(20, 5, 15), (10_000, 2_000, 8_000)] {
        let forward = build(n, a, b, &mut rng);
        let backward = build(n, b, a, &mut rng);
        assert_eq!(try_controllable_and_observable(&forward), Ok((true, false)));
        assert_eq!(try_controllable_and_observable(&backward), Ok((false, true)));
        if n <= 20 {
            assert_eq!(controllable_and_observable_kalman(&forward), (true, false));
            assert_eq!(controllable_and_observable_kalman(&backward), (false, true));
        }
    }
}

/// A 10 000-link chain drawn by the synthesis (d = 2, one-bit words) is decided controllable and
/// observable (by construction it is); the time is printed (no assertion on it).
#[test]
fn a_ten_thousand_link_chain_is_decided() {
    let path: Vec<usize> = (0..10_000).collect();
    let mut rng = SplitMix64(2024);
    let t0 = std::time::Instant::now();
    let chain = draw_chain(0, &path, WordDims { state: 2, word: 1 }, &mut rng, 1).unwrap();
    let drawn = t0.elapsed();
    let t1 = std::time::Instant::now();
    assert_eq!(controllable_and_observable(&chain), (true, true));
    eprintln!(
        "10 000 links, d = 2, q = 1: drawn and checked in {drawn:?}, checked again in {:?}",
        t1.elapsed()
    );
}

/// Longer words beyond the Kalman limit are refused at once, with the numbers in the message; the
/// limit admits every chain that synthesis accepts.
#[test]
fn longer_words_beyond_the_kalman_limit_are_refused() {
    for q in 1..=64 {
        assert!(max_kalman_state_dim(q) > MAX_CHAIN_STATE_DIM, "q = {q}");
    }
    let limit = max_kalman_state_dim(2);
    let n = limit / 2 + 1;
    let link = Link {
        module: 0,
        f: BitMatrix::identity(2),
        g: BitMatrix::identity(2),
        h: BitMatrix::identity(2),
    };
    let chain = Chain {
        id: 0,
        path: (0..n).collect(),
        links: vec![link; n],
    };
    let t0 = std::time::Instant::now();
    let e = try_controllable_and_observable(&chain).unwrap_err();
    assert!(t0.elapsed().as_secs() < 2);
    assert_eq!(
        e,
        TooLargeForKalman {
            state_dim: 2 * n,
            word: 2,
            limit
        }
    );
    let text = e.to_string();
    assert!(
        text.contains(&(2 * n).to_string()) && text.contains(&limit.to_string()),
        "{text}"
    );
}
