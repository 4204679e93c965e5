//! Dense bit-packed matrices over GF(2): construction, access, string form,
//! products, powers, transposition and block operations.

use std::fmt;
use std::ops::{Add, AddAssign, Mul};
use std::str::FromStr;

use crate::ParseError;
use crate::bitvec::{BitVec, WORD_BITS, and_parity, copy_bits, parse_bits, tail_mask, words_for, xor_words};

/// A dense `rows × cols` matrix over GF(2), stored row-major with each row
/// packed into `cols.div_ceil(64)` `u64` words.
///
/// Entry `(i, j)` is bit `j % 64` of word `j / 64` of row `i`. The bits of
/// each row's last word at column positions `>= cols` are always zero;
/// every operation preserves this, so equality and hashing compare words.
///
/// The normative text form is an array of row strings of `'0'`/`'1'`,
/// row-major, whose **first** character is column 0
/// ([`from_row_strings`](Self::from_row_strings),
/// [`to_row_strings`](Self::to_row_strings)).
///
/// # Example
///
/// ```
/// use dyndiag_gf2::BitMatrix;
///
/// let a = BitMatrix::from_row_strings(&["011", "101"]).unwrap();
/// assert_eq!((a.rows(), a.cols()), (2, 3));
/// assert!(a.get(0, 1) && !a.get(0, 0));
/// assert_eq!(a.transpose().to_row_strings(), ["01", "10", "11"]);
/// ```
#[derive(Clone, PartialEq, Eq, Hash, Default)]
pub struct BitMatrix {
    rows: usize,
    cols: usize,
    /// `rows * stride` words, row `i` at `i * stride .. (i + 1) * stride`.
    pub(crate) words: Vec<u64>,
}

// ----------------------------------------------------------------------------
// Construction and access
// ----------------------------------------------------------------------------

impl BitMatrix {
    /// Creates the `rows × cols` zero matrix.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitMatrix;
    /// let z = BitMatrix::zeros(2, 3);
    /// assert!(z.is_zero());
    /// assert_eq!(z.to_row_strings(), ["000", "000"]);
    /// ```
    #[must_use]
    pub fn zeros(rows: usize, cols: usize) -> Self {
        BitMatrix {
            rows,
            cols,
            words: vec![0; rows * words_for(cols)],
        }
    }

    /// Creates the `n × n` identity matrix.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitMatrix;
    /// assert_eq!(BitMatrix::identity(2).to_row_strings(), ["10", "01"]);
    /// ```
    #[must_use]
    pub fn identity(n: usize) -> Self {
        let mut m = BitMatrix::zeros(n, n);
        let s = m.stride();
        for i in 0..n {
            m.words[i * s + i / WORD_BITS] |= 1 << (i % WORD_BITS);
        }
        m
    }

    /// Creates a matrix whose row `i` is `rows[i]`.
    ///
    /// An empty slice gives the `0 × 0` matrix; use [`zeros`](Self::zeros)
    /// for `0 × n`.
    ///
    /// # Panics
    ///
    /// Panics if the rows do not all have the same length.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::{BitMatrix, BitVec};
    /// let r0 = BitVec::parse("10").unwrap();
    /// let r1 = BitVec::parse("11").unwrap();
    /// let m = BitMatrix::from_rows(&[r0, r1]);
    /// assert_eq!(m.to_row_strings(), ["10", "11"]);
    /// ```
    #[must_use]
    #[track_caller]
    pub fn from_rows(rows: &[BitVec]) -> Self {
        let cols = rows.first().map_or(0, BitVec::len);
        let mut m = BitMatrix::zeros(rows.len(), cols);
        let s = m.stride();
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(
                r.len(),
                cols,
                "BitMatrix::from_rows: row {i} has length {} but row 0 has length {cols}",
                r.len()
            );
            m.words[i * s..(i + 1) * s].copy_from_slice(r.words());
        }
        m
    }

    /// Parses a matrix from its row strings: row `i` is `rows[i]`, whose
    /// first character is column 0. An empty slice gives the `0 × 0`
    /// matrix; `n` empty strings give `n × 0`.
    ///
    /// # Errors
    ///
    /// [`ParseError::InvalidChar`] for a character other than `'0'`/`'1'`
    /// (naming the row and the position within it), or
    /// [`ParseError::RaggedRow`] if the rows differ in length. Never panics.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::{BitMatrix, ParseError};
    /// let a = BitMatrix::from_row_strings(&["011", "101"]).unwrap();
    /// assert_eq!(a.to_row_strings(), ["011", "101"]);
    ///
    /// let err = BitMatrix::from_row_strings(&["01", "0a"]).unwrap_err();
    /// assert_eq!(err, ParseError::InvalidChar { row: Some(1), position: 1, found: 'a' });
    /// ```
    pub fn from_row_strings<S: AsRef<str>>(rows: &[S]) -> Result<Self, ParseError> {
        let mut parsed = Vec::with_capacity(rows.len());
        for (i, r) in rows.iter().enumerate() {
            let v = parse_bits(r.as_ref(), Some(i))?;
            if let Some(first) = parsed.first().map(BitVec::len)
                && v.len() != first
            {
                return Err(ParseError::RaggedRow {
                    row: i,
                    expected: first,
                    found: v.len(),
                });
            }
            parsed.push(v);
        }
        Ok(BitMatrix::from_rows(&parsed))
    }

    /// Parses a matrix from whitespace-separated row strings, e.g.
    /// `"011\n101"` or `"011 101"`. Text with no rows gives `0 × 0`.
    /// This is the inverse of the [`Display`](fmt::Display) form for
    /// matrices with at least one column.
    ///
    /// # Errors
    ///
    /// As for [`from_row_strings`](Self::from_row_strings), with rows
    /// numbered in order of appearance. Never panics.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitMatrix;
    /// let a = BitMatrix::parse("011\n101").unwrap();
    /// assert_eq!(a, BitMatrix::from_row_strings(&["011", "101"]).unwrap());
    /// assert_eq!(BitMatrix::parse(&a.to_string()).unwrap(), a);
    /// ```
    pub fn parse(s: &str) -> Result<Self, ParseError> {
        let rows: Vec<&str> = s.split_whitespace().collect();
        BitMatrix::from_row_strings(&rows)
    }

    /// The row strings of the matrix (the inverse of
    /// [`from_row_strings`](Self::from_row_strings)).
    #[must_use]
    pub fn to_row_strings(&self) -> Vec<String> {
        (0..self.rows).map(|i| self.row(i).to_string()).collect()
    }

    /// Creates a random `rows × cols` matrix from a source of random words.
    ///
    /// `next` is called exactly `rows * cols.div_ceil(64)` times; the words
    /// fill the rows in row-major order and the unused high bits of each
    /// row's last word are discarded, so the result is a deterministic
    /// function of the word sequence.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitMatrix;
    /// // The workspace's generator (any source of words will do).
    /// let mut rng = dyndiag_rng::SplitMix64(1);
    /// let a = BitMatrix::random(5, 70, || rng.next_u64());
    /// assert_eq!((a.rows(), a.cols()), (5, 70));
    /// ```
    #[must_use]
    pub fn random(rows: usize, cols: usize, mut next: impl FnMut() -> u64) -> Self {
        let mut m = BitMatrix::zeros(rows, cols);
        let s = m.stride();
        let mask = tail_mask(cols);
        for row in m.words.chunks_exact_mut(s.max(1)).take(rows) {
            for w in row.iter_mut() {
                *w = next();
            }
            if let Some(last) = row.last_mut() {
                *last &= mask;
            }
        }
        m
    }

    /// Number of rows.
    #[must_use]
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Number of columns.
    #[must_use]
    pub fn cols(&self) -> usize {
        self.cols
    }

    /// `true` if `rows() == cols()` (including `0 × 0`).
    #[must_use]
    pub fn is_square(&self) -> bool {
        self.rows == self.cols
    }

    /// Words per row: `cols().div_ceil(64)`.
    #[inline]
    pub(crate) fn stride(&self) -> usize {
        words_for(self.cols)
    }

    #[inline]
    #[track_caller]
    fn check_entry(&self, r: usize, c: usize) {
        assert!(
            r < self.rows && c < self.cols,
            "BitMatrix index ({r}, {c}) out of bounds for a {}x{} matrix",
            self.rows,
            self.cols
        );
    }

    #[inline]
    #[track_caller]
    fn check_row(&self, r: usize) {
        assert!(
            r < self.rows,
            "BitMatrix row {r} out of bounds for a {}x{} matrix",
            self.rows,
            self.cols
        );
    }

    /// Entry `(r, c)`.
    ///
    /// # Panics
    ///
    /// Panics if `r >= rows()` or `c >= cols()`.
    #[must_use]
    #[track_caller]
    pub fn get(&self, r: usize, c: usize) -> bool {
        self.check_entry(r, c);
        (self.words[r * self.stride() + c / WORD_BITS] >> (c % WORD_BITS)) & 1 == 1
    }

    /// Sets entry `(r, c)` to `value`.
    ///
    /// # Panics
    ///
    /// Panics if `r >= rows()` or `c >= cols()`.
    #[track_caller]
    pub fn set(&mut self, r: usize, c: usize, value: bool) {
        self.check_entry(r, c);
        let idx = r * self.stride() + c / WORD_BITS;
        let m = 1u64 << (c % WORD_BITS);
        if value {
            self.words[idx] |= m;
        } else {
            self.words[idx] &= !m;
        }
    }

    /// Flips entry `(r, c)`.
    ///
    /// # Panics
    ///
    /// Panics if `r >= rows()` or `c >= cols()`.
    #[track_caller]
    pub fn flip(&mut self, r: usize, c: usize) {
        self.check_entry(r, c);
        let idx = r * self.stride() + c / WORD_BITS;
        self.words[idx] ^= 1u64 << (c % WORD_BITS);
    }

    /// The packed words of row `r` (`cols().div_ceil(64)` of them).
    ///
    /// # Panics
    ///
    /// Panics if `r >= rows()`.
    #[must_use]
    #[track_caller]
    pub fn row_words(&self, r: usize) -> &[u64] {
        self.check_row(r);
        let s = self.stride();
        &self.words[r * s..(r + 1) * s]
    }

    /// Row `r` as a vector of length `cols()`.
    ///
    /// # Panics
    ///
    /// Panics if `r >= rows()`.
    #[must_use]
    #[track_caller]
    pub fn row(&self, r: usize) -> BitVec {
        BitVec::from_words_unchecked(self.cols, self.row_words(r).to_vec())
    }

    /// Replaces row `r` by `v`.
    ///
    /// # Panics
    ///
    /// Panics if `r >= rows()` or `v.len() != cols()`.
    #[track_caller]
    pub fn set_row(&mut self, r: usize, v: &BitVec) {
        self.check_row(r);
        assert_eq!(
            v.len(),
            self.cols,
            "BitMatrix::set_row: vector length {} != {} columns",
            v.len(),
            self.cols
        );
        let s = self.stride();
        self.words[r * s..(r + 1) * s].copy_from_slice(v.words());
    }

    /// Column `c` as a vector of length `rows()`.
    ///
    /// # Panics
    ///
    /// Panics if `c >= cols()`.
    #[must_use]
    #[track_caller]
    pub fn col(&self, c: usize) -> BitVec {
        assert!(
            c < self.cols,
            "BitMatrix column {c} out of bounds for a {}x{} matrix",
            self.rows,
            self.cols
        );
        let s = self.stride();
        let (w, b) = (c / WORD_BITS, c % WORD_BITS);
        let mut v = BitVec::zeros(self.rows);
        for r in 0..self.rows {
            if (self.words[r * s + w] >> b) & 1 == 1 {
                v.set(r, true);
            }
        }
        v
    }

    /// `true` if every entry is 0.
    #[must_use]
    pub fn is_zero(&self) -> bool {
        self.words.iter().all(|&w| w == 0)
    }

    /// `true` if the matrix is square and equal to the identity.
    #[must_use]
    pub fn is_identity(&self) -> bool {
        self.is_square() && *self == BitMatrix::identity(self.rows)
    }
}

// ----------------------------------------------------------------------------
// Arithmetic
// ----------------------------------------------------------------------------

impl BitMatrix {
    /// Matrix product `self · rhs` over GF(2).
    ///
    /// Row `i` of the product is the XOR of the rows `k` of `rhs` for which
    /// `self[i][k] = 1`; each such row is added with whole-word XORs.
    ///
    /// # Arguments
    ///
    /// * `rhs` — an `m × p` matrix, where `self` is `n × m`.
    ///
    /// # Returns
    ///
    /// The `n × p` product.
    ///
    /// # Complexity
    ///
    /// O(n · m · ⌈p/64⌉) word operations in the worst case (proportional to
    /// the number of ones of `self` times `⌈p/64⌉`).
    ///
    /// # Panics
    ///
    /// Panics if `self.cols() != rhs.rows()`.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitMatrix;
    /// let a = BitMatrix::from_row_strings(&["11", "01"]).unwrap();
    /// let b = BitMatrix::from_row_strings(&["10", "11"]).unwrap();
    /// assert_eq!(a.mul(&b).to_row_strings(), ["01", "11"]);
    /// assert_eq!(&a * &b, a.mul(&b));
    /// ```
    ///
    /// # Reference
    ///
    /// M. Albrecht, G. Bard, W. Hart, “Algorithm 898: Efficient
    /// multiplication of dense matrices over GF(2)”, *ACM Trans. Math.
    /// Softw.* 37(1), 2010 (the row-oriented product is the baseline there).
    #[must_use]
    #[track_caller]
    pub fn mul(&self, rhs: &BitMatrix) -> BitMatrix {
        assert_eq!(
            self.cols, rhs.rows,
            "BitMatrix::mul: dimension mismatch ({}x{} times {}x{})",
            self.rows, self.cols, rhs.rows, rhs.cols
        );
        let mut out = BitMatrix::zeros(self.rows, rhs.cols);
        let ls = self.stride();
        if ls == 0 {
            return out;
        }
        match out.stride() {
            0 => {}
            1 => mul_kernel::<1>(&self.words, ls, &rhs.words, &mut out.words),
            2 => mul_kernel::<2>(&self.words, ls, &rhs.words, &mut out.words),
            3 => mul_kernel::<3>(&self.words, ls, &rhs.words, &mut out.words),
            4 => mul_kernel::<4>(&self.words, ls, &rhs.words, &mut out.words),
            os => mul_generic(&self.words, ls, &rhs.words, os, &mut out.words),
        }
        out
    }

    /// Matrix–vector product `self · x` over GF(2).
    ///
    /// Component `i` of the result is the parity of `row_i AND x`.
    ///
    /// # Arguments
    ///
    /// * `x` — a vector of length `cols()`.
    ///
    /// # Returns
    ///
    /// The vector `A·x` of length `rows()`.
    ///
    /// # Complexity
    ///
    /// O(rows · ⌈cols/64⌉) word operations.
    ///
    /// # Panics
    ///
    /// Panics if `x.len() != cols()`.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::{BitMatrix, BitVec};
    /// let a = BitMatrix::from_row_strings(&["110", "011"]).unwrap();
    /// let x = BitVec::parse("111").unwrap();
    /// assert_eq!(a.mul_vec(&x).to_string(), "00");
    /// assert_eq!(&a * &x, a.mul_vec(&x));
    /// ```
    #[must_use]
    #[track_caller]
    pub fn mul_vec(&self, x: &BitVec) -> BitVec {
        assert_eq!(
            x.len(),
            self.cols,
            "BitMatrix::mul_vec: vector length {} != {} columns",
            x.len(),
            self.cols
        );
        let s = self.stride();
        let mut y = vec![0u64; words_for(self.rows)];
        if s > 0 {
            for (i, row) in self.words.chunks_exact(s).enumerate() {
                y[i / WORD_BITS] |= u64::from(and_parity(row, x.words())) << (i % WORD_BITS);
            }
        }
        BitVec::from_words_unchecked(self.rows, y)
    }

    /// Sum `self + rhs` over GF(2) (entry-wise XOR).
    ///
    /// # Complexity
    ///
    /// O(rows · ⌈cols/64⌉) word operations.
    ///
    /// # Panics
    ///
    /// Panics if the dimensions differ.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitMatrix;
    /// let a = BitMatrix::identity(2);
    /// assert!(a.add(&a).is_zero());
    /// assert_eq!(&a + &a, BitMatrix::zeros(2, 2));
    /// ```
    #[must_use]
    #[track_caller]
    pub fn add(&self, rhs: &BitMatrix) -> BitMatrix {
        let mut out = self.clone();
        out += rhs;
        out
    }

    /// Transpose.
    ///
    /// Works on 64 × 64 tiles, each transposed in registers by six rounds of
    /// masked word swaps.
    ///
    /// # Returns
    ///
    /// The `cols × rows` matrix `Aᵀ`.
    ///
    /// # Complexity
    ///
    /// ⌈rows/64⌉ · ⌈cols/64⌉ tiles of O(64 · log₂ 64) word operations each,
    /// i.e. O(rows · cols / 10) rather than one operation per entry.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitMatrix;
    /// let a = BitMatrix::from_row_strings(&["110", "001"]).unwrap();
    /// assert_eq!(a.transpose().to_row_strings(), ["10", "10", "01"]);
    /// ```
    ///
    /// # Reference
    ///
    /// H. S. Warren, *Hacker's Delight*, 2nd ed., Addison-Wesley, 2012,
    /// §7-3 “Transposing a Bit Matrix”.
    #[must_use]
    pub fn transpose(&self) -> BitMatrix {
        let mut out = BitMatrix::zeros(self.cols, self.rows);
        let (ss, os) = (self.stride(), out.stride());
        let mut tile = [0u64; 64];
        for bi in 0..words_for(self.rows) {
            for bj in 0..ss {
                // Gather rows 64·bi .. 64·bi+63, word bj.
                for (t, slot) in tile.iter_mut().enumerate() {
                    let r = bi * WORD_BITS + t;
                    *slot = if r < self.rows { self.words[r * ss + bj] } else { 0 };
                }
                transpose64(&mut tile);
                for (t, &word) in tile.iter().enumerate() {
                    let r = bj * WORD_BITS + t;
                    if r >= self.cols {
                        break;
                    }
                    out.words[r * os + bi] = word;
                }
            }
        }
        out
    }

    /// `self^k` by binary (square-and-multiply) exponentiation; `A⁰ = I`.
    ///
    /// # Arguments
    ///
    /// * `k` — the exponent.
    ///
    /// # Returns
    ///
    /// The `n × n` matrix `Aᵏ`.
    ///
    /// # Complexity
    ///
    /// At most 2·⌊log₂ k⌋ + 1 products, each O(n² · ⌈n/64⌉) word operations.
    ///
    /// # Panics
    ///
    /// Panics if the matrix is not square.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitMatrix;
    /// // The nilpotent shift on 3 components.
    /// let n = BitMatrix::from_row_strings(&["010", "001", "000"]).unwrap();
    /// assert_eq!(n.pow(2).to_row_strings(), ["001", "000", "000"]);
    /// assert!(n.pow(3).is_zero());
    /// assert!(n.pow(0).is_identity());
    /// ```
    ///
    /// # Reference
    ///
    /// D. E. Knuth, *The Art of Computer Programming*, Vol. 2, 3rd ed.,
    /// §4.6.3 “Evaluation of Powers”.
    #[must_use]
    #[track_caller]
    pub fn pow(&self, k: u64) -> BitMatrix {
        assert!(
            self.is_square(),
            "BitMatrix::pow: matrix must be square, got {}x{}",
            self.rows,
            self.cols
        );
        let mut result: Option<BitMatrix> = None;
        let mut base = self.clone();
        let mut e = k;
        while e > 0 {
            if e & 1 == 1 {
                result = Some(match result {
                    None => base.clone(),
                    Some(r) => r.mul(&base),
                });
            }
            e >>= 1;
            if e > 0 {
                base = base.mul(&base);
            }
        }
        result.unwrap_or_else(|| BitMatrix::identity(self.rows))
    }
}

/// Product kernel for results with `N` words per row: each result row is
/// accumulated in registers as the XOR of the selected rows of `rhs`.
fn mul_kernel<const N: usize>(lhs: &[u64], ls: usize, rhs: &[u64], out: &mut [u64]) {
    let rhs_rows: Vec<[u64; N]> = rhs
        .chunks_exact(N)
        .map(|c| {
            let mut r = [0u64; N];
            r.copy_from_slice(c);
            r
        })
        .collect();
    for (lrow, orow) in lhs.chunks_exact(ls).zip(out.chunks_exact_mut(N)) {
        let mut acc = [0u64; N];
        for (wi, &w) in lrow.iter().enumerate() {
            let block = &rhs_rows[wi * WORD_BITS..];
            let mut w = w;
            while w != 0 {
                let r = &block[w.trailing_zeros() as usize];
                w &= w - 1;
                for q in 0..N {
                    acc[q] ^= r[q];
                }
            }
        }
        orow.copy_from_slice(&acc);
    }
}

/// Product kernel for any result width `os`.
fn mul_generic(lhs: &[u64], ls: usize, rhs: &[u64], os: usize, out: &mut [u64]) {
    for (lrow, orow) in lhs.chunks_exact(ls).zip(out.chunks_exact_mut(os)) {
        for (wi, &w) in lrow.iter().enumerate() {
            let mut w = w;
            while w != 0 {
                let k = wi * WORD_BITS + w.trailing_zeros() as usize;
                w &= w - 1;
                xor_words(orow, &rhs[k * os..(k + 1) * os]);
            }
        }
    }
}

/// Transposes a 64 × 64 bit tile in place, where bit `j` of `a[i]` is entry
/// `(i, j)`.
fn transpose64(a: &mut [u64; 64]) {
    let mut j = 32;
    let mut m: u64 = 0x0000_0000_FFFF_FFFF;
    while j != 0 {
        let mut k = 0;
        while k < 64 {
            // Pair row k (bit j of k clear) with row k + j.
            let t = ((a[k] >> j) ^ a[k + j]) & m;
            a[k] ^= t << j;
            a[k + j] ^= t;
            k = (k + j + 1) & !j;
        }
        j >>= 1;
        m ^= m << j;
    }
}

// ----------------------------------------------------------------------------
// Blocks
// ----------------------------------------------------------------------------

impl BitMatrix {
    /// Horizontal concatenation `[self | rhs]`.
    ///
    /// # Complexity
    ///
    /// O(rows · ⌈(cols₁ + cols₂)/64⌉) word operations.
    ///
    /// # Panics
    ///
    /// Panics if the row counts differ.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitMatrix;
    /// let a = BitMatrix::from_row_strings(&["1", "0"]).unwrap();
    /// let b = BitMatrix::identity(2);
    /// assert_eq!(a.hstack(&b).to_row_strings(), ["110", "001"]);
    /// ```
    #[must_use]
    #[track_caller]
    pub fn hstack(&self, rhs: &BitMatrix) -> BitMatrix {
        assert_eq!(
            self.rows, rhs.rows,
            "BitMatrix::hstack: row counts differ ({} vs {})",
            self.rows, rhs.rows
        );
        let mut out = BitMatrix::zeros(self.rows, self.cols + rhs.cols);
        out.set_block(0, 0, self);
        out.set_block(0, self.cols, rhs);
        out
    }

    /// Vertical concatenation `[self; rhs]` (`self` on top).
    ///
    /// # Complexity
    ///
    /// O((rows₁ + rows₂) · ⌈cols/64⌉) word operations.
    ///
    /// # Panics
    ///
    /// Panics if the column counts differ.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitMatrix;
    /// let a = BitMatrix::from_row_strings(&["10"]).unwrap();
    /// let b = BitMatrix::from_row_strings(&["01"]).unwrap();
    /// assert!(a.vstack(&b).is_identity());
    /// ```
    #[must_use]
    #[track_caller]
    pub fn vstack(&self, rhs: &BitMatrix) -> BitMatrix {
        assert_eq!(
            self.cols, rhs.cols,
            "BitMatrix::vstack: column counts differ ({} vs {})",
            self.cols, rhs.cols
        );
        let mut words = Vec::with_capacity(self.words.len() + rhs.words.len());
        words.extend_from_slice(&self.words);
        words.extend_from_slice(&rhs.words);
        BitMatrix {
            rows: self.rows + rhs.rows,
            cols: self.cols,
            words,
        }
    }

    /// The `rows × cols` block whose top-left entry is `(r0, c0)`.
    ///
    /// # Complexity
    ///
    /// O(rows · ⌈cols/64⌉) word operations.
    ///
    /// # Panics
    ///
    /// Panics if the block does not lie inside the matrix.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitMatrix;
    /// let a = BitMatrix::from_row_strings(&["1100", "0110", "0011"]).unwrap();
    /// assert_eq!(a.submatrix(1, 1, 2, 3).to_row_strings(), ["110", "011"]);
    /// ```
    #[must_use]
    #[track_caller]
    pub fn submatrix(&self, r0: usize, c0: usize, rows: usize, cols: usize) -> BitMatrix {
        assert!(
            r0.checked_add(rows).is_some_and(|e| e <= self.rows)
                && c0.checked_add(cols).is_some_and(|e| e <= self.cols),
            "BitMatrix::submatrix: block {rows}x{cols} at ({r0}, {c0}) exceeds a {}x{} matrix",
            self.rows,
            self.cols
        );
        let mut out = BitMatrix::zeros(rows, cols);
        let (ss, os) = (self.stride(), out.stride());
        for i in 0..rows {
            let src = &self.words[(r0 + i) * ss..(r0 + i + 1) * ss];
            let dst = &mut out.words[i * os..(i + 1) * os];
            copy_bits(dst, 0, src, c0, cols);
        }
        out
    }

    /// Overwrites the block whose top-left entry is `(r0, c0)` with `block`.
    ///
    /// # Complexity
    ///
    /// O(block.rows · ⌈block.cols/64⌉) word operations.
    ///
    /// # Panics
    ///
    /// Panics if the block does not fit inside the matrix.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitMatrix;
    /// let mut a = BitMatrix::zeros(3, 3);
    /// a.set_block(1, 1, &BitMatrix::identity(2));
    /// assert_eq!(a.to_row_strings(), ["000", "010", "001"]);
    /// ```
    #[track_caller]
    pub fn set_block(&mut self, r0: usize, c0: usize, block: &BitMatrix) {
        assert!(
            r0.checked_add(block.rows).is_some_and(|e| e <= self.rows)
                && c0.checked_add(block.cols).is_some_and(|e| e <= self.cols),
            "BitMatrix::set_block: block {}x{} at ({r0}, {c0}) exceeds a {}x{} matrix",
            block.rows,
            block.cols,
            self.rows,
            self.cols
        );
        let (ss, bs) = (self.stride(), block.stride());
        for i in 0..block.rows {
            let src = &block.words[i * bs..(i + 1) * bs];
            let dst = &mut self.words[(r0 + i) * ss..(r0 + i + 1) * ss];
            if c0 == 0 && block.cols == self.cols {
                dst.copy_from_slice(src);
            } else {
                copy_bits(dst, c0, src, 0, block.cols);
            }
        }
    }
}

// ----------------------------------------------------------------------------
// Traits
// ----------------------------------------------------------------------------

impl fmt::Display for BitMatrix {
    /// Writes the row strings separated by `'\n'` (no trailing newline).
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for i in 0..self.rows {
            if i > 0 {
                f.write_str("\n")?;
            }
            write!(f, "{}", self.row(i))?;
        }
        Ok(())
    }
}

impl fmt::Debug for BitMatrix {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("BitMatrix")
            .field("rows", &self.rows)
            .field("cols", &self.cols)
            .field("data", &self.to_row_strings())
            .finish()
    }
}

impl FromStr for BitMatrix {
    type Err = ParseError;

    /// Same as [`BitMatrix::parse`].
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        BitMatrix::parse(s)
    }
}

impl Mul<&BitMatrix> for &BitMatrix {
    type Output = BitMatrix;

    /// Matrix product; see [`BitMatrix::mul`].
    fn mul(self, rhs: &BitMatrix) -> BitMatrix {
        BitMatrix::mul(self, rhs)
    }
}

impl Mul<&BitVec> for &BitMatrix {
    type Output = BitVec;

    /// Matrix–vector product; see [`BitMatrix::mul_vec`].
    fn mul(self, rhs: &BitVec) -> BitVec {
        self.mul_vec(rhs)
    }
}

impl Add<&BitMatrix> for &BitMatrix {
    type Output = BitMatrix;

    /// Entry-wise XOR; see [`BitMatrix::add`].
    fn add(self, rhs: &BitMatrix) -> BitMatrix {
        BitMatrix::add(self, rhs)
    }
}

impl AddAssign<&BitMatrix> for BitMatrix {
    /// Entry-wise XOR in place; panics if the dimensions differ.
    fn add_assign(&mut self, rhs: &BitMatrix) {
        assert!(
            self.rows == rhs.rows && self.cols == rhs.cols,
            "BitMatrix::add: dimension mismatch ({}x{} vs {}x{})",
            self.rows,
            self.cols,
            rhs.rows,
            rhs.cols
        );
        xor_words(&mut self.words, &rhs.words);
    }
}
