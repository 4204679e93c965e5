//! `Poly::div_rem`, `Poly::rem` and `Poly::gcd` against naive coefficient-list implementations, on
//! polynomials of small degree and across the 64-bit word boundary.

mod common;

use dyndiag_gf2::Poly;
use proptest::prelude::*;

/// Coefficients, lowest degree first, without trailing zeros.
fn coeffs(p: &Poly) -> Vec<bool> {
    p.degree()
        .map_or(Vec::new(), |d| (0..=d).map(|i| p.coeff(i)).collect())
}

fn from_coeffs(c: &[bool]) -> Poly {
    let exps: Vec<usize> = (0..c.len()).filter(|&i| c[i]).collect();
    Poly::from_exponents(&exps)
}

fn trim(mut c: Vec<bool>) -> Vec<bool> {
    while c.last() == Some(&false) {
        c.pop();
    }
    c
}

/// Schoolbook division one coefficient at a time.
fn naive_div_rem(a: &[bool], b: &[bool]) -> (Vec<bool>, Vec<bool>) {
    let b = trim(b.to_vec());
    let db = b.len() - 1;
    let mut r = trim(a.to_vec());
    let mut q = vec![false; r.len().max(1)];
    while r.len() > db {
        let shift = r.len() - 1 - db;
        q[shift] = true;
        for (i, &bi) in b.iter().enumerate() {
            r[shift + i] ^= bi;
        }
        r = trim(r);
    }
    (trim(q), r)
}

/// The gcd by exhaustion: the divisor of highest degree common to both, among all polynomials of
/// degree at most min(deg a, deg b) (so only for small degrees).
fn naive_gcd(a: &[bool], b: &[bool]) -> Vec<bool> {
    let (a, b) = (trim(a.to_vec()), trim(b.to_vec()));
    if b.is_empty() {
        return a;
    }
    if a.is_empty() {
        return b;
    }
    let max_deg = (a.len() - 1).min(b.len() - 1);
    let mut best = vec![true];
    for deg in 1..=max_deg {
        // Monic of degree `deg`: the top coefficient is 1, the lower ones run through all masks.
        for mask in 0u32..(1 << deg) {
            let mut c: Vec<bool> = (0..deg).map(|i| (mask >> i) & 1 == 1).collect();
            c.push(true);
            if naive_div_rem(&a, &c).1.is_empty() && naive_div_rem(&b, &c).1.is_empty() {
                best = c;
            }
        }
    }
    best
}

fn poly_up_to(max_len: usize) -> impl Strategy<Value = Vec<bool>> {
    prop::collection::vec(any::<bool>(), 0..=max_len)
}

proptest! {
    #![proptest_config(common::config(512))]

    /// `a = q·b + r` with `deg r < deg b`, and both parts agree with schoolbook division; crossing words.
    #[test]
    fn div_rem_agrees_with_schoolbook(a in poly_up_to(200), b in poly_up_to(140)) {
        prop_assume!(b.iter().any(|&x| x));
        let (pa, pb) = (from_coeffs(&a), from_coeffs(&b));
        let (q, r) = pa.div_rem(&pb);
        let (nq, nr) = naive_div_rem(&a, &b);
        prop_assert_eq!(coeffs(&q), nq);
        prop_assert_eq!(coeffs(&r), nr);
        prop_assert_eq!(&(&q * &pb) + &r, pa.clone());
        prop_assert!(r.degree().is_none_or(|dr| dr < pb.degree().unwrap()));
        prop_assert_eq!(pa.rem(&pb), r);
    }

    /// Euclid agrees with the exhaustive search for the greatest common divisor.
    #[test]
    fn gcd_agrees_with_exhaustive_search(a in poly_up_to(11), b in poly_up_to(11)) {
        let g = from_coeffs(&a).gcd(&from_coeffs(&b));
        prop_assert_eq!(coeffs(&g), naive_gcd(&a, &b));
    }

    /// On long polynomials with a planted common factor: the gcd divides both, is divisible by the
    /// planted factor, is symmetric, and the cofactors are coprime.
    #[test]
    fn gcd_of_long_polynomials(a in poly_up_to(150), b in poly_up_to(150), c in poly_up_to(90)) {
        prop_assume!(c.iter().any(|&x| x));
        let (pa, pb, pc) = (from_coeffs(&a), from_coeffs(&b), from_coeffs(&c));
        let (x, y) = (&pa * &pc, &pb * &pc);
        let g = x.gcd(&y);
        prop_assert_eq!(&g, &y.gcd(&x));
        if x.is_zero() && y.is_zero() {
            prop_assert!(g.is_zero());
        } else {
            prop_assert!(x.rem(&g).is_zero() && y.rem(&g).is_zero());
            prop_assert!(g.rem(&pc).is_zero());
            let (cx, cy) = (x.div_rem(&g).0, y.div_rem(&g).0);
            let cofactor_gcd = cx.gcd(&cy);
            prop_assert!(
                cofactor_gcd == Poly::one() || (cx.is_zero() || cy.is_zero()),
                "cofactors {:?} {:?} share {:?}", cx, cy, cofactor_gcd
            );
        }
    }
}

#[test]
fn gcd_edge_cases() {
    let zero = Poly::zero();
    let one = Poly::one();
    let p = Poly::from_exponents(&[70, 3, 0]);
    assert_eq!(zero.gcd(&zero), zero);
    assert_eq!(zero.gcd(&p), p);
    assert_eq!(p.gcd(&zero), p);
    assert_eq!(p.gcd(&one), one);
    assert_eq!(p.gcd(&p), p);
    // x^2 + x + 1 is irreducible and does not divide x^3 + x + 1 (another irreducible).
    let a = Poly::from_exponents(&[2, 1, 0]);
    let b = Poly::from_exponents(&[3, 1, 0]);
    assert_eq!(a.gcd(&b), one);
    assert_eq!((&a * &b).gcd(&(&a * &a)), a);
    // Constant divisor: zero remainder, quotient the dividend.
    assert_eq!(p.div_rem(&one), (p.clone(), zero.clone()));
    assert_eq!(one.div_rem(&p), (zero, one));
}

#[test]
#[should_panic(expected = "division by the zero polynomial")]
fn div_rem_by_zero_panics() {
    let _ = Poly::one().div_rem(&Poly::zero());
}
