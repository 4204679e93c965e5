//! `Poly::distinct_irreducible_factors` against exhaustive trial division (small degrees) and against
//! Rabin's irreducibility test with a divisibility check (degrees up to 200), and
//! `Poly::derivative` against the coefficient-wise definition.

mod common;

use dyndiag_gf2::Poly;
use proptest::prelude::*;

fn poly(c: &[bool]) -> Poly {
    let exps: Vec<usize> = (0..c.len()).filter(|&i| c[i]).collect();
    Poly::from_exponents(&exps)
}

/// Every irreducible polynomial of degree 1..=max, by a sieve on trial division.
fn irreducibles(max: usize) -> Vec<Poly> {
    let mut found: Vec<Poly> = Vec::new();
    for deg in 1..=max {
        for mask in 0u32..(1 << deg) {
            let mut c: Vec<bool> = (0..deg).map(|i| (mask >> i) & 1 == 1).collect();
            c.push(true);
            let p = poly(&c);
            if found
                .iter()
                .take_while(|q| 2 * q.degree().unwrap() <= deg)
                .all(|q| !p.rem(q).is_zero())
            {
                found.push(p);
            }
        }
    }
    found
}

fn mulmod(a: &Poly, b: &Poly, f: &Poly) -> Poly {
    (a * b).rem(f)
}

/// `x^(2^k) mod f`.
fn frobenius(k: usize, f: &Poly) -> Poly {
    let mut p = Poly::x().rem(f);
    for _ in 0..k {
        p = mulmod(&p, &p, f);
    }
    p
}

/// Rabin's test: `f` of degree `n` is irreducible iff `x^(2^n) ≡ x (mod f)` and
/// `gcd(x^(2^(n/r)) − x, f) = 1` for every prime `r` dividing `n`.
fn rabin_irreducible(f: &Poly) -> bool {
    let n = f.degree().unwrap();
    if n == 0 {
        return false;
    }
    let x = Poly::x().rem(f);
    if frobenius(n, f) != x {
        return false;
    }
    (2..=n)
        .filter(|&r| n.is_multiple_of(r) && (2..r).all(|s| !r.is_multiple_of(s)))
        .all(|r| (&frobenius(n / r, f) + &x).gcd(f) == Poly::one())
}

fn poly_up_to(max_len: usize) -> impl Strategy<Value = Vec<bool>> {
    prop::collection::vec(any::<bool>(), 0..=max_len)
}

/// A product of random powers of random polynomials: repeated factors, squares (f' = 0) and
/// high multiplicities are common.
fn structured(max_parts: usize, max_len: usize) -> impl Strategy<Value = Poly> {
    prop::collection::vec((poly_up_to(max_len), 1u32..=4), 1..=max_parts).prop_map(|parts| {
        parts.iter().fold(Poly::one(), |acc, (c, e)| {
            let p = poly(c);
            if p.is_zero() {
                return acc;
            }
            (0..*e).fold(acc, |a, _| &a * &p)
        })
    })
}

proptest! {
    #![proptest_config(common::config(256))]

    #[test]
    fn factors_agree_with_trial_division(
        f in structured(4, 5).prop_filter("degree <= 14", |f| f.degree().is_some_and(|d| d <= 14))
    ) {
        static ALL: std::sync::OnceLock<Vec<Poly>> = std::sync::OnceLock::new();
        let all = ALL.get_or_init(|| irreducibles(14));
        let expected: Vec<Poly> = all.iter().filter(|q| f.rem(q).is_zero()).cloned().collect();
        prop_assert_eq!(f.distinct_irreducible_factors(), expected);
    }

    /// Irreducible, distinct, sorted, dividing f, and exhausting f.
    #[test]
    fn factors_of_long_polynomials(f in structured(5, 50)) {
        let factors = f.distinct_irreducible_factors();
        for w in factors.windows(2) {
            prop_assert!(w[0].degree() <= w[1].degree() && w[0] != w[1]);
        }
        let mut rest = f.clone();
        for p in &factors {
            prop_assert!(rabin_irreducible(p), "{:?} is not irreducible", p);
            prop_assert!(f.rem(p).is_zero());
            while !rest.is_zero() && rest.rem(p).is_zero() {
                rest = rest.div_rem(p).0;
            }
        }
        prop_assert!(rest.is_zero() || rest.degree() == Some(0), "{:?} left of {:?}", rest, f);
    }

    #[test]
    fn derivative_is_coefficientwise(c in poly_up_to(200)) {
        let d: Vec<bool> = (1..c.len()).map(|i| c[i] && i % 2 == 1).collect();
        prop_assert_eq!(poly(&c).derivative(), poly(&d));
    }
}

#[test]
fn factors_of_special_polynomials() {
    assert!(Poly::zero().distinct_irreducible_factors().is_empty());
    assert!(Poly::one().distinct_irreducible_factors().is_empty());
    // x^64 + 1 = (x + 1)^64; x^63 + 1 is the product of all irreducibles of degrees 1, 2, 3 and 6
    // except x (1 + 1 + 2 + 9 = 13 of them).
    let x1 = Poly::from_exponents(&[1, 0]);
    assert_eq!(
        Poly::from_exponents(&[64, 0]).distinct_irreducible_factors(),
        vec![x1]
    );
    let f = Poly::from_exponents(&[63, 0]).distinct_irreducible_factors();
    let degrees: Vec<usize> = f.iter().map(|p| p.degree().unwrap()).collect();
    assert_eq!(degrees, [1, 2, 3, 3, 6, 6, 6, 6, 6, 6, 6, 6, 6]);
    assert_eq!(
        f.iter().fold(Poly::one(), |a, p| &a * p),
        Poly::from_exponents(&[63, 0])
    );
    // An irreducible of degree 64 (x^64 + x^4 + x^3 + x + 1) is its own factor.
    let p = Poly::from_exponents(&[64, 4, 3, 1, 0]);
    assert!(rabin_irreducible(&p));
    assert_eq!(p.distinct_irreducible_factors(), vec![p.clone()]);
}
