//! Matrices wider than the specialised kernels (more than 4 words per row
//! for products and the Hessenberg reduction, more than 8 for elimination),
//! so the general-stride code paths are exercised too.

mod common;

use common::{RefMat, SplitMix64, assert_clean, gen_matrix};
use dyndiag_gf2::{BitMatrix, BitVec, Poly};
use proptest::prelude::*;

proptest! {
    #![proptest_config(common::config(6))]

    #[test]
    fn wide_product((n, m, p) in (1usize..20, 1usize..40, 257usize..=700), s1: u64, s2: u64, k: u8) {
        let a = gen_matrix(n, m, s1, k);
        let b = gen_matrix(m, p, s2, k.wrapping_add(1));
        let c = a.mul(&b);
        assert_clean(&c);
        prop_assert_eq!(RefMat::from_bit(&c), RefMat::from_bit(&a).mul(&RefMat::from_bit(&b)));
    }

    #[test]
    fn wide_rank_rref_kernel((r, c) in (1usize..40, 513usize..=700), s: u64, k: u8) {
        let a = gen_matrix(r, c, s, k);
        let (rr, piv) = a.rref();
        let (er, epiv) = RefMat::from_bit(&a).rref();
        prop_assert_eq!(RefMat::from_bit(&rr), er);
        prop_assert_eq!(&piv, &epiv);
        prop_assert_eq!(a.rank(), piv.len());
        let ker = a.kernel();
        prop_assert_eq!(ker.rows(), c - piv.len());
        prop_assert!(a.mul(&ker.transpose()).is_zero());
    }

    #[test]
    fn wide_inverse_and_solve(n in 257usize..=300, s: u64, k: u8) {
        let a = gen_matrix(n, n, s, k);
        let singular = RefMat::from_bit(&a).rank() < n;
        match a.inverse() {
            Some(inv) => {
                prop_assert!(!singular);
                prop_assert!(a.mul(&inv).is_identity());
            }
            None => prop_assert!(singular),
        }
        let mut g = SplitMix64(s ^ 0xabc);
        let x0 = BitVec::random(n, || g.next_u64());
        let b = a.mul_vec(&x0);
        let x = a.solve(&b).expect("consistent by construction");
        prop_assert_eq!(a.mul_vec(&x), b);
    }

    #[test]
    fn wide_charpoly(n in 257usize..=300, s: u64) {
        let a = gen_matrix(n, n, s, 0);
        let p = a.charpoly();
        prop_assert_eq!(p.degree(), Some(n));
        prop_assert!(p.eval(&a).is_zero());
        // Companion matrix of a random monic polynomial of degree n.
        let mut g = SplitMix64(s);
        let mut q = Poly::from_coeffs(&BitVec::random(n, || g.next_u64()));
        q += &Poly::monomial(n);
        let mut comp = BitMatrix::zeros(n, n);
        for i in 1..n {
            comp.set(i, i - 1, true);
        }
        for i in 0..n {
            comp.set(i, n - 1, q.coeff(i));
        }
        prop_assert_eq!(comp.charpoly(), q);
    }
}
