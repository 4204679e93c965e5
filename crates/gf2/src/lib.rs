//! Bit-packed linear algebra over GF(2), the field with two elements.
//!
//! Arithmetic is modulo 2: addition is XOR and multiplication is AND. The
//! crate provides
//!
//! * [`BitVec`] — vectors, with XOR/AND, inner product, slicing and
//!   concatenation;
//! * [`BitMatrix`] — dense matrices, with products, powers, transposition,
//!   block operations, rank, reduced row echelon form, inverse, linear
//!   solve, kernel and characteristic polynomial;
//! * [`Poly`] — polynomials over GF(2), with Euclidean division, gcd and
//!   distinct irreducible factors, evaluable at a matrix;
//! * [`controllability_matrix`], [`observability_matrix`],
//!   [`is_controllable`], [`is_observable`] — Kalman criteria for linear
//!   systems `x(t+1) = A·x(t) + B·u(t)`, `y(t) = C·x(t)` over GF(2).
//!
//! Dimension mismatches are programming errors and panic (see each item's
//! `# Panics` section). Mathematically fallible operations — the inverse
//! of a singular matrix, an inconsistent linear system — return `Option`.
//! Parsing text returns `Result` and never panics.
//!
//! # Bit layout
//!
//! Storage is in `u64` words, least significant bit first:
//!
//! * In a [`BitVec`] of length `len`, component `i` is bit `i % 64` of word
//!   `i / 64`, and there are `len.div_ceil(64)` words.
//! * A [`BitMatrix`] is row-major; each row is packed like a `BitVec` of
//!   length `cols` into `cols.div_ceil(64)` words, so entry `(i, j)` is bit
//!   `j % 64` of word `j / 64` of row `i`.
//! * In a [`Poly`], the coefficient of `xⁱ` is bit `i % 64` of word
//!   `i / 64` (lowest degree first).
//!
//! **Invariant:** the unused high bits of the last word (of a vector, or of
//! each matrix row) are always zero. Every operation preserves it, so
//! `==` and `Hash` work word by word, and [`BitVec::words`] /
//! [`BitMatrix::row_words`] expose clean data.
//!
//! # String format
//!
//! A vector is written as a string of `'0'` and `'1'` characters whose
//! **first character is component 0** (so `"0110"` has ones at indices 1
//! and 2; this is the reverse of the usual way of writing a binary number).
//! A matrix is an array of such row strings, row-major, each row's first
//! character being column 0 — this is the normative export format, produced
//! by [`BitMatrix::to_row_strings`] and read by
//! [`BitMatrix::from_row_strings`]. The [`Display`](std::fmt::Display) form
//! of a matrix joins the rows with `'\n'`, and [`BitMatrix::parse`] reads
//! any whitespace-separated rows.
//!
//! ```
//! use dyndiag_gf2::{BitMatrix, BitVec};
//!
//! let v = BitVec::parse("0110").unwrap();
//! assert_eq!(v.words(), &[0b0110]);
//! assert_eq!(v.iter_ones().collect::<Vec<_>>(), vec![1, 2]);
//!
//! let a = BitMatrix::from_row_strings(&["011", "101"]).unwrap();
//! assert!(a.get(0, 1) && a.get(0, 2) && !a.get(0, 0));
//! assert_eq!(a.row_words(1), &[0b101]);
//! assert_eq!(a.to_row_strings(), ["011", "101"]);
//! assert_eq!(a.to_string(), "011\n101");
//! ```
//!
//! # Example: a linear system over GF(2)
//!
//! ```
//! use dyndiag_gf2::{BitMatrix, is_controllable, is_observable};
//!
//! // A 3-stage shift register fed at the top, observed at the bottom.
//! let a = BitMatrix::from_row_strings(&["000", "100", "010"]).unwrap();
//! let b = BitMatrix::from_row_strings(&["1", "0", "0"]).unwrap();
//! let c = BitMatrix::from_row_strings(&["001"]).unwrap();
//! assert!(is_controllable(&a, &b));
//! assert!(is_observable(&a, &c));
//! assert_eq!(a.charpoly().to_string(), "x^3");
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]

mod bitvec;
mod charpoly;
mod control;
mod error;
mod factor;
mod linalg;
mod matrix;
mod poly;

pub use bitvec::BitVec;
pub use control::{controllability_matrix, is_controllable, is_observable, observability_matrix};
pub use error::ParseError;
pub use matrix::BitMatrix;
pub use poly::Poly;
