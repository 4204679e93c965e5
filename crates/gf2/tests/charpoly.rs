mod common;

use common::{RefMat, clmul, gen_matrix, square, square_with};
use dyndiag_gf2::{BitMatrix, BitVec, Poly};
use proptest::prelude::*;

/// A polynomial from a small bit mask (bit i = coefficient of x^i).
fn poly_from_mask(m: u64) -> Poly {
    let exps: Vec<usize> = (0..64).filter(|&i| (m >> i) & 1 == 1).collect();
    Poly::from_exponents(&exps)
}

fn mask_from_poly(p: &Poly) -> u64 {
    assert!(p.degree().is_none_or(|d| d < 64));
    (0..64).filter(|&i| p.coeff(i)).map(|i| 1u64 << i).sum()
}

/// Reference evaluation `Σ cᵢ Aⁱ` with explicit powers.
fn eval_ref(p: &Poly, a: &RefMat) -> RefMat {
    let n = a.rows;
    let mut acc = RefMat::zeros(n, n);
    let mut power = RefMat::identity(n);
    for i in 0..=p.degree().unwrap_or(0) {
        if p.coeff(i) {
            acc = acc.add(&power);
        }
        power = power.mul(a);
    }
    acc
}

/// Companion matrix of a monic polynomial `x^n + c_{n-1} x^{n-1} + … + c_0`.
fn companion(p: &Poly) -> BitMatrix {
    let n = p.degree().unwrap();
    let mut c = BitMatrix::zeros(n, n);
    for i in 1..n {
        c.set(i, i - 1, true);
    }
    for i in 0..n {
        c.set(i, n - 1, p.coeff(i));
    }
    c
}

proptest! {
    #![proptest_config(common::config(128))]

    #[test]
    fn charpoly_equals_laplace_determinant(a in square_with(0usize..=6)) {
        let p = a.charpoly();
        prop_assert_eq!(mask_from_poly(&p), RefMat::from_bit(&a).charpoly_laplace());
    }

    #[test]
    fn charpoly_is_monic_of_degree_n_and_annihilates(a in square()) {
        let n = a.rows();
        let p = a.charpoly();
        prop_assert_eq!(p.degree(), Some(n));
        prop_assert!(p.coeff(n));
        // Cayley–Hamilton.
        prop_assert!(p.eval(&a).is_zero());
        // Trace and determinant appear as coefficients.
        let trace = (0..n).filter(|&i| a.get(i, i)).count() % 2 == 1;
        if n > 0 {
            prop_assert_eq!(p.coeff(n - 1), trace);
        }
        let invertible = a.rank() == n;
        prop_assert_eq!(p.coeff(0), invertible);
    }

    #[test]
    fn charpoly_is_a_similarity_invariant(a in square_with(0usize..=70), seed: u64) {
        let n = a.rows();
        // A random invertible S: retry a few seeds.
        let s = (0..64)
            .map(|k| gen_matrix(n, n, seed.wrapping_add(k), 0))
            .find(|s| s.inverse().is_some())
            .unwrap_or_else(|| BitMatrix::identity(n));
        let sinv = s.inverse().unwrap();
        let b = s.mul(&a).mul(&sinv);
        prop_assert_eq!(b.charpoly(), a.charpoly());
        prop_assert_eq!(a.transpose().charpoly(), a.charpoly());
    }

    #[test]
    fn companion_matrix_recovers_its_polynomial(n in 1usize..=140, seed: u64) {
        let mut g = common::SplitMix64(seed);
        let mut p = Poly::from_coeffs(&BitVec::random(n, || g.next_u64()));
        p += &Poly::monomial(n);
        prop_assert_eq!(companion(&p).charpoly(), p);
    }

    #[test]
    fn block_diagonal_charpoly_is_the_product(a in square_with(0usize..=40), b in square_with(0usize..=40)) {
        let (n, m) = (a.rows(), b.rows());
        let mut d = BitMatrix::zeros(n + m, n + m);
        d.set_block(0, 0, &a);
        d.set_block(n, n, &b);
        // Arbitrary upper-right coupling does not change the determinant.
        d.set_block(0, n, &gen_matrix(n, m, 3, 0));
        prop_assert_eq!(d.charpoly(), &a.charpoly() * &b.charpoly());
    }

    #[test]
    fn poly_arithmetic_matches_clmul(x in 0u64..=u64::from(u32::MAX), y in 0u64..=u64::from(u32::MAX)) {
        let (p, q) = (poly_from_mask(x), poly_from_mask(y));
        prop_assert_eq!(mask_from_poly(&(&p + &q)), x ^ y);
        prop_assert_eq!(mask_from_poly(&(&p * &q)), clmul(x, y));
        prop_assert_eq!(p.clone() + q.clone(), &p + &q);
        prop_assert_eq!(p.clone() * q.clone(), &p * &q);
        prop_assert_eq!(p.is_zero(), x == 0);
        prop_assert_eq!(p.degree(), (x != 0).then(|| 63 - x.leading_zeros() as usize));
    }

    #[test]
    fn poly_multiplication_across_words(sa: u64, sb: u64, sc: u64, da in 0usize..200, db in 0usize..200) {
        let mut g = common::SplitMix64(sa ^ sb);
        let p = Poly::from_coeffs(&BitVec::random(da, || g.next_u64()));
        let q = Poly::from_coeffs(&BitVec::random(db, || g.next_u64()));
        let r = Poly::from_coeffs(&BitVec::random(db, || g.next_u64() ^ sc));
        // Ring laws.
        prop_assert_eq!(&p * &q, &q * &p);
        prop_assert_eq!(&(&p * &q) * &r, &p * &(&q * &r));
        prop_assert_eq!(&p * &(&q + &r), &(&p * &q) + &(&p * &r));
        prop_assert_eq!(&p * &Poly::one(), p.clone());
        prop_assert!((&p * &Poly::zero()).is_zero());
        // Degrees add.
        if let (Some(dp), Some(dq)) = (p.degree(), q.degree()) {
            prop_assert_eq!((&p * &q).degree(), Some(dp + dq));
        }
        // Coefficient vectors round trip.
        prop_assert_eq!(Poly::from_coeffs(&p.coeffs()), p.clone());
        prop_assert_eq!(p.coeffs().len(), p.degree().map_or(0, |d| d + 1));
    }

    #[test]
    fn eval_matches_sum_of_powers(a in square_with(0usize..=10), mask: u16) {
        let p = poly_from_mask(u64::from(mask));
        prop_assert_eq!(RefMat::from_bit(&p.eval(&a)), eval_ref(&p, &RefMat::from_bit(&a)));
    }

    #[test]
    fn eval_is_a_ring_homomorphism(a in square_with(0usize..=66), x: u16, y: u16) {
        let (p, q) = (poly_from_mask(u64::from(x)), poly_from_mask(u64::from(y)));
        prop_assert_eq!((&p * &q).eval(&a), p.eval(&a).mul(&q.eval(&a)));
        prop_assert_eq!((&p + &q).eval(&a), p.eval(&a).add(&q.eval(&a)));
    }
}

#[test]
fn known_characteristic_polynomials() {
    assert_eq!(BitMatrix::zeros(0, 0).charpoly(), Poly::one());
    assert_eq!(BitMatrix::zeros(1, 1).charpoly(), Poly::x());
    assert_eq!(BitMatrix::identity(1).charpoly(), Poly::from_exponents(&[1, 0]));
    // (x + 1)^3 = x^3 + x^2 + x + 1.
    assert_eq!(BitMatrix::identity(3).charpoly().to_string(), "x^3 + x^2 + x + 1");
    assert_eq!(BitMatrix::zeros(130, 130).charpoly(), Poly::monomial(130));
    // (x + 1)^256 = x^256 + 1 in characteristic 2.
    assert_eq!(
        BitMatrix::identity(256).charpoly(),
        Poly::from_exponents(&[256, 0])
    );
    // Cyclic permutation of n elements: x^n + 1.
    for n in [1usize, 2, 63, 64, 65, 130] {
        let mut p = BitMatrix::zeros(n, n);
        for i in 0..n {
            p.set(i, (i + 1) % n, true);
        }
        assert_eq!(p.charpoly(), Poly::from_exponents(&[n, 0]), "n = {n}");
    }
}

#[test]
fn poly_display_and_constructors() {
    assert_eq!(Poly::zero().to_string(), "0");
    assert_eq!(Poly::one().to_string(), "1");
    assert_eq!(Poly::x().to_string(), "x");
    assert_eq!(Poly::from_exponents(&[3, 1, 0]).to_string(), "x^3 + x + 1");
    assert_eq!(Poly::from_exponents(&[64, 2]).to_string(), "x^64 + x^2");
    assert_eq!(format!("{:?}", Poly::from_exponents(&[1, 0])), "Poly(x + 1)");
    assert_eq!(Poly::zero().degree(), None);
    assert_eq!(Poly::monomial(64).degree(), Some(64));
    assert_eq!(Poly::from_exponents(&[]), Poly::zero());
    assert_eq!(Poly::from_exponents(&[2, 2]), Poly::monomial(2));
    assert_eq!(Poly::default(), Poly::zero());
    // Cancellation normalises, so equality is structural.
    let mut p = Poly::monomial(100);
    p += &Poly::monomial(100);
    assert_eq!(p, Poly::zero());
    assert_eq!(Poly::from_coeffs(&BitVec::zeros(200)), Poly::zero());
    assert!(Poly::zero().eval(&BitMatrix::identity(3)).is_zero());
    assert!(Poly::one().eval(&BitMatrix::zeros(3, 3)).is_identity());
    assert!(!Poly::zero().coeff(1000));
}

#[test]
#[should_panic(expected = "must be square")]
fn charpoly_non_square_panics() {
    let _ = BitMatrix::zeros(2, 3).charpoly();
}

#[test]
#[should_panic(expected = "must be square")]
fn eval_non_square_panics() {
    let _ = Poly::x().eval(&BitMatrix::zeros(2, 3));
}
