//! Shared test support: a plain reference implementation of GF(2) linear
//! algebra on `Vec<Vec<bool>>`, written with obvious loops, and proptest
//! strategies producing packed matrices.

// The reference code deliberately uses plain index loops.
#![allow(dead_code, clippy::needless_range_loop)]

use dyndiag_gf2::{BitMatrix, BitVec};
use proptest::prelude::*;

// ---------------------------------------------------------------------------
// Deterministic word source
// ---------------------------------------------------------------------------

/// The workspace's SplitMix64.
pub use dyndiag_rng::SplitMix64;

// ---------------------------------------------------------------------------
// Reference matrices
// ---------------------------------------------------------------------------

/// A dense reference matrix: `e[i][j]` is entry `(i, j)`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct RefMat {
    pub rows: usize,
    pub cols: usize,
    pub e: Vec<Vec<bool>>,
}

impl RefMat {
    pub fn zeros(rows: usize, cols: usize) -> Self {
        RefMat {
            rows,
            cols,
            e: vec![vec![false; cols]; rows],
        }
    }

    pub fn identity(n: usize) -> Self {
        let mut m = RefMat::zeros(n, n);
        for i in 0..n {
            m.e[i][i] = true;
        }
        m
    }

    pub fn from_bit(a: &BitMatrix) -> Self {
        let mut m = RefMat::zeros(a.rows(), a.cols());
        for i in 0..a.rows() {
            for j in 0..a.cols() {
                m.e[i][j] = a.get(i, j);
            }
        }
        m
    }

    pub fn to_bit(&self) -> BitMatrix {
        let mut a = BitMatrix::zeros(self.rows, self.cols);
        for i in 0..self.rows {
            for j in 0..self.cols {
                a.set(i, j, self.e[i][j]);
            }
        }
        a
    }

    pub fn mul(&self, b: &RefMat) -> RefMat {
        assert_eq!(self.cols, b.rows);
        let mut c = RefMat::zeros(self.rows, b.cols);
        for i in 0..self.rows {
            for j in 0..b.cols {
                let mut s = false;
                for k in 0..self.cols {
                    s ^= self.e[i][k] & b.e[k][j];
                }
                c.e[i][j] = s;
            }
        }
        c
    }

    pub fn mul_vec(&self, x: &[bool]) -> Vec<bool> {
        assert_eq!(self.cols, x.len());
        (0..self.rows)
            .map(|i| {
                let mut s = false;
                for k in 0..self.cols {
                    s ^= self.e[i][k] & x[k];
                }
                s
            })
            .collect()
    }

    pub fn add(&self, b: &RefMat) -> RefMat {
        let mut c = self.clone();
        for i in 0..self.rows {
            for j in 0..self.cols {
                c.e[i][j] ^= b.e[i][j];
            }
        }
        c
    }

    pub fn transpose(&self) -> RefMat {
        let mut t = RefMat::zeros(self.cols, self.rows);
        for i in 0..self.rows {
            for j in 0..self.cols {
                t.e[j][i] = self.e[i][j];
            }
        }
        t
    }

    /// `A^k` by `k` repeated multiplications.
    pub fn pow(&self, k: u64) -> RefMat {
        let mut r = RefMat::identity(self.rows);
        for _ in 0..k {
            r = r.mul(self);
        }
        r
    }

    /// Reduced row echelon form by textbook Gauss–Jordan elimination.
    pub fn rref(&self) -> (RefMat, Vec<usize>) {
        let mut m = self.clone();
        let mut pivots = Vec::new();
        let mut r = 0;
        for c in 0..m.cols {
            let Some(p) = (r..m.rows).find(|&i| m.e[i][c]) else {
                continue;
            };
            m.e.swap(p, r);
            for i in 0..m.rows {
                if i != r && m.e[i][c] {
                    for j in 0..m.cols {
                        let v = m.e[r][j];
                        m.e[i][j] ^= v;
                    }
                }
            }
            pivots.push(c);
            r += 1;
        }
        (m, pivots)
    }

    pub fn rank(&self) -> usize {
        self.rref().1.len()
    }

    pub fn is_zero(&self) -> bool {
        self.e.iter().all(|r| r.iter().all(|&b| !b))
    }

    /// `det(xI - A)` by Laplace expansion along the first row, with
    /// polynomials over GF(2) encoded as `u64` bit masks (bit i = coeff of
    /// x^i); valid for n <= 63.
    pub fn charpoly_laplace(&self) -> u64 {
        assert_eq!(self.rows, self.cols);
        let n = self.rows;
        let m: Vec<Vec<u64>> = (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| u64::from(self.e[i][j]) | if i == j { 2 } else { 0 })
                    .collect()
            })
            .collect();
        det_poly(&m)
    }
}

/// Carry-less product of two small polynomials.
pub fn clmul(a: u64, b: u64) -> u64 {
    let mut r = 0;
    for i in 0..64 {
        if (a >> i) & 1 == 1 {
            r ^= b << i;
        }
    }
    r
}

/// Determinant of a matrix over GF(2)[x] by cofactor expansion.
fn det_poly(m: &[Vec<u64>]) -> u64 {
    let n = m.len();
    if n == 0 {
        return 1;
    }
    let mut total = 0;
    for j in 0..n {
        if m[0][j] == 0 {
            continue;
        }
        let minor: Vec<Vec<u64>> = m[1..]
            .iter()
            .map(|row| {
                row.iter()
                    .enumerate()
                    .filter(|&(c, _)| c != j)
                    .map(|(_, &v)| v)
                    .collect()
            })
            .collect();
        total ^= clmul(m[0][j], det_poly(&minor));
    }
    total
}

pub fn bools(v: &BitVec) -> Vec<bool> {
    (0..v.len()).map(|i| v.get(i)).collect()
}

/// Checks the packing invariant: unused high bits of every row are zero.
pub fn assert_clean(a: &BitMatrix) {
    let r = a.cols() % 64;
    for i in 0..a.rows() {
        let w = a.row_words(i);
        assert_eq!(w.len(), a.cols().div_ceil(64));
        if r != 0 {
            assert_eq!(w[w.len() - 1] >> r, 0, "dirty high bits in row {i}");
        }
    }
}

pub fn assert_clean_vec(v: &BitVec) {
    assert_eq!(v.words().len(), v.len().div_ceil(64));
    let r = v.len() % 64;
    if r != 0 {
        assert_eq!(v.words()[v.words().len() - 1] >> r, 0, "dirty high bits");
    }
}

// ---------------------------------------------------------------------------
// Strategies
// ---------------------------------------------------------------------------

/// Proptest configuration with `cases` cases. Failure persistence is off:
/// integration tests have no `lib.rs` beside them to anchor the files, and
/// failing inputs are printed in full anyway.
pub fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

/// Dimensions biased towards small sizes and the 64-bit word boundary.
pub fn dim() -> impl Strategy<Value = usize> {
    prop_oneof![
        6 => 0usize..=9,
        1 => Just(63usize),
        1 => Just(64usize),
        1 => Just(65usize),
        1 => 60usize..=70,
        1 => 126usize..=130,
    ]
}

/// Small dimensions only (for the O(n!)/O(n³)-heavy references).
pub fn small_dim() -> impl Strategy<Value = usize> {
    0usize..=12
}

/// Generates an `r × c` matrix of one of several structures from a seed:
/// dense, sparse, low rank (a thin product) or with repeated rows.
pub fn gen_matrix(r: usize, c: usize, seed: u64, kind: u8) -> BitMatrix {
    let mut g = SplitMix64(seed);
    match kind % 4 {
        0 => BitMatrix::random(r, c, || g.next_u64()),
        1 => BitMatrix::random(r, c, || g.next_u64() & g.next_u64() & g.next_u64()),
        2 => {
            let k = (g.next_u64() % 6) as usize;
            let left = BitMatrix::random(r, k, || g.next_u64());
            let right = BitMatrix::random(k, c, || g.next_u64());
            RefMat::from_bit(&left).mul(&RefMat::from_bit(&right)).to_bit()
        }
        _ => {
            let mut a = BitMatrix::random(r, c, || g.next_u64());
            for i in 1..r {
                if g.next_u64().is_multiple_of(3) {
                    let src = (g.next_u64() as usize) % i;
                    let row = a.row(src);
                    a.set_row(i, &row);
                }
            }
            a
        }
    }
}

pub fn matrix_with(
    rows: impl Strategy<Value = usize>,
    cols: impl Strategy<Value = usize>,
) -> impl Strategy<Value = BitMatrix> {
    (rows, cols, any::<u64>(), any::<u8>()).prop_map(|(r, c, s, k)| gen_matrix(r, c, s, k))
}

pub fn matrix() -> impl Strategy<Value = BitMatrix> {
    matrix_with(dim(), dim())
}

pub fn square_with(n: impl Strategy<Value = usize>) -> impl Strategy<Value = BitMatrix> {
    (n, any::<u64>(), any::<u8>()).prop_map(|(n, s, k)| gen_matrix(n, n, s, k))
}

pub fn square() -> impl Strategy<Value = BitMatrix> {
    square_with(dim())
}

pub fn vec_of_len(len: usize, seed: u64) -> BitVec {
    let mut g = SplitMix64(seed);
    BitVec::random(len, || g.next_u64())
}
