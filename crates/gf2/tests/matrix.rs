mod common;

use common::{
    RefMat, SplitMix64, assert_clean, assert_clean_vec, bools, dim, gen_matrix, matrix, square, square_with,
    vec_of_len,
};
use dyndiag_gf2::{BitMatrix, BitVec, ParseError};
use proptest::prelude::*;

/// A pair of matrices with compatible inner dimension.
fn product_pair() -> impl Strategy<Value = (BitMatrix, BitMatrix)> {
    (
        dim(),
        dim(),
        dim(),
        any::<u64>(),
        any::<u64>(),
        any::<u8>(),
        any::<u8>(),
    )
        .prop_map(|(n, m, p, s1, s2, k1, k2)| (gen_matrix(n, m, s1, k1), gen_matrix(m, p, s2, k2)))
}

proptest! {
    #![proptest_config(common::config(128))]

    #[test]
    fn get_set_layout_and_row_access(a in matrix()) {
        assert_clean(&a);
        let r = RefMat::from_bit(&a);
        prop_assert_eq!(r.to_bit(), a.clone());
        for i in 0..a.rows() {
            let row = a.row(i);
            assert_clean_vec(&row);
            prop_assert_eq!(row.words(), a.row_words(i));
            prop_assert_eq!(bools(&row), r.e[i].clone());
            // Documented layout: entry (i, j) = bit j%64 of word j/64 of row i.
            for j in 0..a.cols() {
                prop_assert_eq!((a.row_words(i)[j / 64] >> (j % 64)) & 1 == 1, r.e[i][j]);
            }
        }
        for j in 0..a.cols() {
            let col: Vec<bool> = (0..a.rows()).map(|i| r.e[i][j]).collect();
            prop_assert_eq!(bools(&a.col(j)), col);
        }
        let rows: Vec<BitVec> = (0..a.rows()).map(|i| a.row(i)).collect();
        if a.rows() > 0 {
            prop_assert_eq!(BitMatrix::from_rows(&rows), a.clone());
        }
        prop_assert_eq!(a.is_zero(), r.is_zero());
    }

    #[test]
    fn set_flip_set_row_match_model(a in matrix(), ops in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<usize>(), any::<u64>()), 0..20)) {
        let mut a = a;
        let mut r = RefMat::from_bit(&a);
        for (op, i, j, seed) in ops {
            if a.rows() == 0 || a.cols() == 0 {
                break;
            }
            let (i, j) = (i % a.rows(), j % a.cols());
            match op % 3 {
                0 => {
                    let v = seed & 1 == 1;
                    a.set(i, j, v);
                    r.e[i][j] = v;
                }
                1 => {
                    a.flip(i, j);
                    r.e[i][j] = !r.e[i][j];
                }
                _ => {
                    let v = vec_of_len(a.cols(), seed);
                    a.set_row(i, &v);
                    r.e[i] = bools(&v);
                }
            }
            assert_clean(&a);
        }
        prop_assert_eq!(RefMat::from_bit(&a), r);
    }

    #[test]
    fn product_matches_reference((a, b) in product_pair()) {
        let c = a.mul(&b);
        assert_clean(&c);
        prop_assert_eq!(RefMat::from_bit(&c), RefMat::from_bit(&a).mul(&RefMat::from_bit(&b)));
        prop_assert_eq!(&a * &b, c);
    }

    #[test]
    fn product_is_associative_and_identity_neutral((a, b) in product_pair(), s: u64, k: u8) {
        let c = gen_matrix(b.cols(), 5, s, k);
        prop_assert_eq!(a.mul(&b).mul(&c), a.mul(&b.mul(&c)));
        prop_assert_eq!(BitMatrix::identity(a.rows()).mul(&a), a.clone());
        prop_assert_eq!(a.mul(&BitMatrix::identity(a.cols())), a);
    }

    #[test]
    fn mat_vec_matches_reference(a in matrix(), seed: u64) {
        let x = vec_of_len(a.cols(), seed);
        let y = a.mul_vec(&x);
        assert_clean_vec(&y);
        prop_assert_eq!(bools(&y), RefMat::from_bit(&a).mul_vec(&bools(&x)));
        prop_assert_eq!(&a * &x, y.clone());
        // Consistent with the matrix product against a one-column matrix.
        let xm = BitMatrix::from_rows(&[x]).transpose();
        if a.rows() > 0 {
            prop_assert_eq!(a.mul(&xm).col(0), y);
        }
    }

    #[test]
    fn transpose_matches_reference(a in matrix()) {
        let t = a.transpose();
        assert_clean(&t);
        prop_assert_eq!(RefMat::from_bit(&t), RefMat::from_bit(&a).transpose());
        prop_assert_eq!(t.transpose(), a);
    }

    #[test]
    fn add_matches_reference(a in matrix(), s: u64, k: u8) {
        let b = gen_matrix(a.rows(), a.cols(), s, k);
        let c = a.add(&b);
        assert_clean(&c);
        prop_assert_eq!(RefMat::from_bit(&c), RefMat::from_bit(&a).add(&RefMat::from_bit(&b)));
        prop_assert_eq!(&a + &b, c.clone());
        let mut d = a.clone();
        d += &b;
        prop_assert_eq!(d, c);
        prop_assert!(a.add(&a).is_zero());
    }

    #[test]
    fn hstack_vstack_submatrix_set_block(a in matrix(), s: u64, k: u8, c2 in dim(), r2 in dim(), cut: (usize, usize, usize, usize)) {
        let b = gen_matrix(a.rows(), c2, s, k);
        let h = a.hstack(&b);
        assert_clean(&h);
        let (ra, rb) = (RefMat::from_bit(&a), RefMat::from_bit(&b));
        let mut rh = RefMat::zeros(a.rows(), a.cols() + c2);
        for i in 0..a.rows() {
            rh.e[i] = ra.e[i].iter().chain(&rb.e[i]).copied().collect();
        }
        prop_assert_eq!(RefMat::from_bit(&h), rh);
        prop_assert_eq!(h.submatrix(0, 0, a.rows(), a.cols()), a.clone());
        prop_assert_eq!(h.submatrix(0, a.cols(), a.rows(), c2), b.clone());

        let v2 = gen_matrix(r2, a.cols(), s ^ 1, k);
        let v = a.vstack(&v2);
        assert_clean(&v);
        prop_assert_eq!(v.submatrix(0, 0, a.rows(), a.cols()), a.clone());
        prop_assert_eq!(v.submatrix(a.rows(), 0, r2, a.cols()), v2);

        // Arbitrary block of h: extract, then write it into a zero matrix.
        let (r0, c0) = (cut.0 % (h.rows() + 1), cut.1 % (h.cols() + 1));
        let (nr, nc) = (cut.2 % (h.rows() - r0 + 1), cut.3 % (h.cols() - c0 + 1));
        let blk = h.submatrix(r0, c0, nr, nc);
        assert_clean(&blk);
        let rhh = RefMat::from_bit(&h);
        for i in 0..nr {
            for j in 0..nc {
                prop_assert_eq!(blk.get(i, j), rhh.e[r0 + i][c0 + j]);
            }
        }
        let mut z = h.clone();
        z.set_block(r0, c0, &BitMatrix::zeros(nr, nc));
        z.set_block(r0, c0, &blk);
        prop_assert_eq!(&z, &h);
        let mut w = BitMatrix::zeros(h.rows(), h.cols());
        w.set_block(r0, c0, &blk);
        assert_clean(&w);
        for i in 0..h.rows() {
            for j in 0..h.cols() {
                let inside = (r0..r0 + nr).contains(&i) && (c0..c0 + nc).contains(&j);
                prop_assert_eq!(w.get(i, j), inside && rhh.e[i][j]);
            }
        }
    }

    #[test]
    fn row_strings_round_trip(a in matrix()) {
        let rows = a.to_row_strings();
        prop_assert_eq!(rows.len(), a.rows());
        for (i, s) in rows.iter().enumerate() {
            prop_assert_eq!(s.len(), a.cols());
            for (j, ch) in s.chars().enumerate() {
                prop_assert_eq!(ch == '1', a.get(i, j));
            }
        }
        let back = BitMatrix::from_row_strings(&rows).unwrap();
        if a.rows() > 0 {
            prop_assert_eq!(&back, &a);
        } else {
            prop_assert_eq!(back, BitMatrix::zeros(0, 0));
        }
        if a.rows() > 0 && a.cols() > 0 {
            prop_assert_eq!(BitMatrix::parse(&a.to_string()).unwrap(), a.clone());
            prop_assert_eq!(a.to_string().parse::<BitMatrix>().unwrap(), a);
        }
    }

    #[test]
    fn matrix_parse_never_panics_on_arbitrary_strings(s in any::<String>()) {
        check_matrix_parse(&s);
    }

    #[test]
    fn matrix_parse_never_panics_on_small_alphabet(s in "[01 x\n]{0,80}") {
        check_matrix_parse(&s);
    }

    #[test]
    fn row_strings_never_panic(rows in proptest::collection::vec("[01x]{0,6}", 0..5)) {
        match BitMatrix::from_row_strings(&rows) {
            Ok(m) => {
                prop_assert_eq!(m.rows(), rows.len());
                prop_assert_eq!(m.to_row_strings(), rows);
            }
            Err(ParseError::InvalidChar { row: Some(r), position, found }) => {
                prop_assert_eq!(rows[r].chars().nth(position), Some(found));
                prop_assert!(found == 'x');
            }
            Err(ParseError::RaggedRow { row, expected, found }) => {
                prop_assert_eq!(rows[0].len(), expected);
                prop_assert_eq!(rows[row].len(), found);
            }
            Err(e) => prop_assert!(false, "unexpected error {e:?}"),
        }
    }

    #[test]
    fn pow_matches_repeated_product(a in square_with(0usize..=12), k in 0u64..=20) {
        let p = a.pow(k);
        assert_clean(&p);
        prop_assert_eq!(RefMat::from_bit(&p), RefMat::from_bit(&a).pow(k));
    }

    #[test]
    fn pow_large_exponents_follow_exponent_laws(a in square(), j in 0u64..1000, k in 0u64..1000) {
        prop_assert_eq!(a.pow(j).mul(&a.pow(k)), a.pow(j + k));
        prop_assert_eq!(a.pow(j).pow(3), a.pow(3 * j));
    }
}

fn check_matrix_parse(s: &str) {
    let tokens: Vec<&str> = s.split_whitespace().collect();
    match BitMatrix::parse(s) {
        Ok(m) => {
            assert_clean(&m);
            assert_eq!(m.to_row_strings(), tokens);
        }
        Err(ParseError::InvalidChar {
            row: Some(r),
            position,
            found,
        }) => {
            assert_eq!(tokens[r].chars().nth(position), Some(found));
            assert!(found != '0' && found != '1');
            assert!(
                tokens[..r]
                    .iter()
                    .all(|t| t.chars().all(|c| c == '0' || c == '1'))
            );
        }
        Err(ParseError::RaggedRow { row, expected, found }) => {
            assert_eq!(tokens[0].chars().count(), expected);
            assert_eq!(tokens[row].chars().count(), found);
        }
        Err(e) => panic!("unexpected error {e:?}"),
    }
}

#[test]
fn pow_with_huge_exponent() {
    // The 3-cycle permutation has order 3.
    let p = BitMatrix::from_row_strings(&["010", "001", "100"]).unwrap();
    // 3 divides 2^64 - 1.
    assert!(p.pow(u64::MAX).is_identity());
    assert_eq!(p.pow(u64::MAX - 1), p.pow(2));
    assert_eq!(p.pow(u64::MAX - 2), p);
    // The nilpotent shift.
    let n = BitMatrix::from_row_strings(&["01", "00"]).unwrap();
    assert!(n.pow(u64::MAX).is_zero());
    assert!(BitMatrix::zeros(0, 0).pow(5).is_identity());
}

#[test]
fn edge_cases_zero_and_one_dimensional() {
    let e = BitMatrix::zeros(0, 0);
    assert_eq!(e.mul(&e), e);
    assert_eq!(e.transpose(), e);
    assert!(e.is_identity());
    assert_eq!(e.to_row_strings(), Vec::<String>::new());
    assert_eq!(e.to_string(), "");

    let a = BitMatrix::zeros(3, 0);
    let b = BitMatrix::zeros(0, 4);
    assert_eq!(a.mul(&b), BitMatrix::zeros(3, 4));
    assert_eq!(b.mul(&BitMatrix::zeros(4, 2)), BitMatrix::zeros(0, 2));
    assert_eq!(a.transpose(), BitMatrix::zeros(0, 3));
    assert_eq!(a.mul_vec(&BitVec::zeros(0)), BitVec::zeros(3));
    assert_eq!(a.to_row_strings(), ["", "", ""]);
    assert_eq!(BitMatrix::from_row_strings(&["", "", ""]).unwrap(), a);

    let row = BitMatrix::from_row_strings(&["1".repeat(130)]).unwrap();
    assert_eq!((row.rows(), row.cols()), (1, 130));
    assert_clean(&row);
    let col = row.transpose();
    assert_eq!((col.rows(), col.cols()), (130, 1));
    assert_eq!(row.mul(&col).to_row_strings(), ["0"]); // 130 ones: even
    assert_eq!(col.mul(&row).rows(), 130);
    assert!(col.mul(&row).col(129).count_ones() == 130);
}

#[test]
fn random_is_deterministic_and_consumes_documented_words() {
    let mut calls = 0;
    let m = BitMatrix::random(3, 65, || {
        calls += 1;
        u64::MAX
    });
    assert_eq!(calls, 6);
    assert_clean(&m);
    assert_eq!(m.to_row_strings(), vec!["1".repeat(65); 3]);

    let mut g1 = SplitMix64(7);
    let mut g2 = SplitMix64(7);
    assert_eq!(
        BitMatrix::random(10, 100, || g1.next_u64()),
        BitMatrix::random(10, 100, || g2.next_u64())
    );
    assert_eq!(BitMatrix::random(0, 5, || unreachable!()).rows(), 0);
    assert_eq!(BitMatrix::random(5, 0, || unreachable!()).cols(), 0);
}

#[test]
fn debug_and_display_are_readable() {
    let a = BitMatrix::from_row_strings(&["011", "101"]).unwrap();
    assert_eq!(
        format!("{a:?}"),
        r#"BitMatrix { rows: 2, cols: 3, data: ["011", "101"] }"#
    );
    assert_eq!(a.to_string(), "011\n101");
    assert_eq!(a.row_words(0), &[0b110]);
}

#[test]
fn row_string_errors_name_row_and_position() {
    assert_eq!(
        BitMatrix::from_row_strings(&["01", "011"]).unwrap_err(),
        ParseError::RaggedRow {
            row: 1,
            expected: 2,
            found: 3
        }
    );
    let e = BitMatrix::parse("01\n1x").unwrap_err();
    assert_eq!(
        e,
        ParseError::InvalidChar {
            row: Some(1),
            position: 1,
            found: 'x'
        }
    );
    assert_eq!(
        e.to_string(),
        "row 1: invalid character 'x' at position 1 (expected '0' or '1')"
    );
    assert_eq!(
        BitMatrix::from_row_strings(&["01", "011"])
            .unwrap_err()
            .to_string(),
        "row 1 has 3 columns but row 0 has 2"
    );
    let owned: Vec<String> = vec!["10".into(), "01".into()];
    assert!(BitMatrix::from_row_strings(&owned).unwrap().is_identity());
}

#[test]
#[should_panic(expected = "dimension mismatch (2x3 times 2x3)")]
fn mul_dimension_mismatch_panics() {
    let a = BitMatrix::zeros(2, 3);
    let _ = a.mul(&a);
}

#[test]
#[should_panic(expected = "vector length 2 != 3 columns")]
fn mul_vec_dimension_mismatch_panics() {
    let _ = BitMatrix::zeros(2, 3).mul_vec(&BitVec::zeros(2));
}

#[test]
#[should_panic(expected = "must be square")]
fn pow_non_square_panics() {
    let _ = BitMatrix::zeros(2, 3).pow(2);
}

#[test]
#[should_panic(expected = "out of bounds")]
fn get_out_of_bounds_panics() {
    let _ = BitMatrix::zeros(2, 3).get(2, 0);
}

#[test]
#[should_panic(expected = "exceeds")]
fn submatrix_out_of_bounds_panics() {
    let _ = BitMatrix::zeros(2, 3).submatrix(1, 1, 2, 1);
}

#[test]
#[should_panic(expected = "exceeds")]
fn set_block_out_of_bounds_panics() {
    BitMatrix::zeros(2, 3).set_block(0, 2, &BitMatrix::zeros(1, 2));
}

#[test]
#[should_panic(expected = "row counts differ")]
fn hstack_mismatch_panics() {
    let _ = BitMatrix::zeros(2, 3).hstack(&BitMatrix::zeros(3, 3));
}

#[test]
#[should_panic(expected = "column counts differ")]
fn vstack_mismatch_panics() {
    let _ = BitMatrix::zeros(2, 3).vstack(&BitMatrix::zeros(2, 2));
}

#[test]
#[should_panic(expected = "row 1 has length 2 but row 0 has length 3")]
fn from_rows_ragged_panics() {
    let _ = BitMatrix::from_rows(&[BitVec::zeros(3), BitVec::zeros(2)]);
}

#[test]
#[should_panic(expected = "dimension mismatch")]
fn add_mismatch_panics() {
    let _ = BitMatrix::zeros(2, 3).add(&BitMatrix::zeros(3, 2));
}
