//! Polynomials over GF(2).

use std::fmt;
use std::ops::{Add, AddAssign, Mul};

use crate::BitMatrix;
use crate::bitvec::{BitVec, WORD_BITS, words_for};

/// A polynomial over GF(2) with bit-packed coefficients, lowest degree
/// first: the coefficient of `xⁱ` is bit `i % 64` of word `i / 64`.
///
/// The representation is normalised (no trailing zero words), so derived
/// equality and hashing are equality and hashing of polynomials.
///
/// # Example
///
/// ```
/// use dyndiag_gf2::Poly;
///
/// let p = Poly::from_exponents(&[3, 1, 0]);
/// assert_eq!(p.to_string(), "x^3 + x + 1");
/// assert_eq!(p.degree(), Some(3));
/// // (x + 1)² = x² + 1 in characteristic 2.
/// let q = Poly::from_exponents(&[1, 0]);
/// assert_eq!(&q * &q, Poly::from_exponents(&[2, 0]));
/// ```
#[derive(Clone, PartialEq, Eq, Hash, Default)]
pub struct Poly {
    pub(crate) words: Vec<u64>,
}

impl Poly {
    /// The zero polynomial.
    #[must_use]
    pub fn zero() -> Self {
        Poly { words: Vec::new() }
    }

    /// The constant polynomial 1.
    #[must_use]
    pub fn one() -> Self {
        Poly::monomial(0)
    }

    /// The polynomial `x`.
    #[must_use]
    pub fn x() -> Self {
        Poly::monomial(1)
    }

    /// The monomial `xᵏ`.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::Poly;
    /// assert_eq!(Poly::monomial(70).to_string(), "x^70");
    /// ```
    #[must_use]
    pub fn monomial(k: usize) -> Self {
        let mut words = vec![0; k / WORD_BITS + 1];
        words[k / WORD_BITS] = 1 << (k % WORD_BITS);
        Poly { words }
    }

    /// The polynomial whose coefficient of `xᵏ` is 1 exactly for the `k`
    /// listed in `exponents` (repetitions have no further effect).
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::Poly;
    /// assert_eq!(Poly::from_exponents(&[0, 2]).to_string(), "x^2 + 1");
    /// ```
    #[must_use]
    pub fn from_exponents(exponents: &[usize]) -> Self {
        let len = exponents.iter().max().map_or(0, |&m| m / WORD_BITS + 1);
        let mut words = vec![0u64; len];
        for &k in exponents {
            words[k / WORD_BITS] |= 1 << (k % WORD_BITS);
        }
        Poly { words }
    }

    /// The polynomial whose coefficient of `xⁱ` is component `i` of `coeffs`.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::{BitVec, Poly};
    /// let c = BitVec::parse("1101").unwrap(); // 1 + x + x^3
    /// assert_eq!(Poly::from_coeffs(&c).to_string(), "x^3 + x + 1");
    /// ```
    #[must_use]
    pub fn from_coeffs(coeffs: &BitVec) -> Self {
        let mut p = Poly {
            words: coeffs.words().to_vec(),
        };
        p.normalize();
        p
    }

    /// The coefficients, lowest degree first, as a vector of length
    /// `degree + 1` (empty for the zero polynomial).
    #[must_use]
    pub fn coeffs(&self) -> BitVec {
        let len = self.degree().map_or(0, |d| d + 1);
        let mut words = self.words.clone();
        words.truncate(words_for(len));
        BitVec::from_words_unchecked(len, words)
    }

    /// The coefficient of `xⁱ`.
    #[must_use]
    pub fn coeff(&self, i: usize) -> bool {
        self.words
            .get(i / WORD_BITS)
            .is_some_and(|w| (w >> (i % WORD_BITS)) & 1 == 1)
    }

    /// The degree, or `None` for the zero polynomial.
    #[must_use]
    pub fn degree(&self) -> Option<usize> {
        let last = *self.words.last()?;
        Some((self.words.len() - 1) * WORD_BITS + 63 - last.leading_zeros() as usize)
    }

    /// `true` for the zero polynomial.
    #[must_use]
    pub fn is_zero(&self) -> bool {
        self.words.is_empty()
    }

    /// Evaluates the polynomial at a square matrix: `p(A) = Σ cᵢ Aⁱ`, with
    /// `A⁰ = I`.
    ///
    /// Uses Horner's rule, `p(A) = (…(c_d A + c_{d−1} I) A + …) A + c₀ I`.
    ///
    /// # Arguments
    ///
    /// * `a` — an `n × n` matrix.
    ///
    /// # Returns
    ///
    /// The `n × n` matrix `p(A)` (the zero matrix for the zero polynomial).
    ///
    /// # Complexity
    ///
    /// `deg p` matrix products, i.e. O(deg p · n² · ⌈n/64⌉) word operations.
    ///
    /// # Panics
    ///
    /// Panics if `a` is not square.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::{BitMatrix, Poly};
    /// let a = BitMatrix::from_row_strings(&["01", "11"]).unwrap();
    /// // a satisfies x^2 + x + 1 = 0 (Cayley–Hamilton).
    /// assert!(Poly::from_exponents(&[2, 1, 0]).eval(&a).is_zero());
    /// assert_eq!(Poly::x().eval(&a), a);
    /// ```
    ///
    /// # Reference
    ///
    /// D. E. Knuth, *The Art of Computer Programming*, Vol. 2, 3rd ed.,
    /// §4.6.4 “Evaluation of Polynomials”.
    #[must_use]
    #[track_caller]
    pub fn eval(&self, a: &BitMatrix) -> BitMatrix {
        assert!(
            a.is_square(),
            "Poly::eval: matrix must be square, got {}x{}",
            a.rows(),
            a.cols()
        );
        let n = a.rows();
        let Some(d) = self.degree() else {
            return BitMatrix::zeros(n, n);
        };
        let id = BitMatrix::identity(n);
        let mut r = id.clone();
        for i in (0..d).rev() {
            r = r.mul(a);
            if self.coeff(i) {
                r += &id;
            }
        }
        r
    }

    /// Euclidean division: the quotient `q` and remainder `r` with
    /// `self = q · divisor + r` and `deg r < deg divisor` (`r = 0` when
    /// `divisor` is a nonzero constant).
    ///
    /// Long division from the top: while `deg r ≥ deg divisor`, the leading
    /// term of `r` is cancelled by `divisor · x^(deg r − deg divisor)`. Over
    /// GF(2) every nonzero polynomial is monic, so no inversion is needed.
    ///
    /// # Complexity
    ///
    /// At most `deg self − deg divisor + 1` shifted additions of
    /// `divisor`, i.e. O((deg self − deg divisor + 1) · ⌈deg divisor/64⌉)
    /// word operations.
    ///
    /// # Panics
    ///
    /// Panics if `divisor` is zero.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::Poly;
    /// let a = Poly::from_exponents(&[4, 1, 0]); // x^4 + x + 1
    /// let b = Poly::from_exponents(&[2, 0]); // x^2 + 1
    /// let (q, r) = a.div_rem(&b);
    /// assert_eq!(q, Poly::from_exponents(&[2, 0]));
    /// assert_eq!(r, Poly::x());
    /// assert_eq!(&(&q * &b) + &r, a);
    /// ```
    ///
    /// # Reference
    ///
    /// D. E. Knuth, *The Art of Computer Programming*, Vol. 2, 3rd ed.,
    /// §4.6.1 “Division of Polynomials”, Algorithm D.
    #[must_use]
    #[track_caller]
    pub fn div_rem(&self, divisor: &Poly) -> (Poly, Poly) {
        let db = divisor
            .degree()
            .expect("Poly::div_rem: division by the zero polynomial");
        let mut r = self.clone();
        let mut q = Poly::zero();
        while let Some(dr) = r.degree().filter(|&dr| dr >= db) {
            q.flip(dr - db);
            r.add_shifted(divisor, dr - db);
        }
        (q, r)
    }

    /// The remainder of `self` modulo `divisor` (see [`Poly::div_rem`];
    /// the quotient is not built).
    ///
    /// # Complexity
    ///
    /// O((deg self − deg divisor + 1) · ⌈deg divisor/64⌉) word operations.
    ///
    /// # Panics
    ///
    /// Panics if `divisor` is zero.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::Poly;
    /// // x^3 + 1 = (x + 1)(x^2 + x + 1)
    /// let a = Poly::from_exponents(&[3, 0]);
    /// assert!(a.rem(&Poly::from_exponents(&[2, 1, 0])).is_zero());
    /// assert_eq!(a.rem(&Poly::x()), Poly::one());
    /// ```
    #[must_use]
    #[track_caller]
    pub fn rem(&self, divisor: &Poly) -> Poly {
        let db = divisor
            .degree()
            .expect("Poly::rem: division by the zero polynomial");
        let mut r = self.clone();
        while let Some(dr) = r.degree().filter(|&dr| dr >= db) {
            r.add_shifted(divisor, dr - db);
        }
        r
    }

    /// The greatest common divisor of `self` and `other`: the polynomial
    /// of highest degree that divides both. Over GF(2) the only unit is 1,
    /// so the gcd is unique (and monic); `gcd(p, 0) = p`, `gcd(0, 0) = 0`.
    ///
    /// Euclid's algorithm in GF(2)\[x\]: `gcd(a, b) = gcd(b, a mod b)` until
    /// the remainder is zero. Two polynomials are coprime iff the result
    /// is [`Poly::one`]; equivalently (GF(2)\[x\] being a principal ideal
    /// domain) they have no common root in the algebraic closure of GF(2).
    ///
    /// # Complexity
    ///
    /// The degrees of the successive remainders decrease, and each
    /// division step costs O((deg drop + 1) · ⌈deg/64⌉) word operations, so
    /// the whole is O((deg self + deg other + 1) · ⌈min(deg self, deg other)/64⌉)
    /// word operations — O(deg²/64) rather than the O(deg²) bit operations
    /// of a coefficient-at-a-time implementation.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::Poly;
    /// let a = Poly::from_exponents(&[2, 0]); // x^2 + 1 = (x + 1)^2
    /// let b = Poly::from_exponents(&[3, 0]); // x^3 + 1 = (x + 1)(x^2 + x + 1)
    /// assert_eq!(a.gcd(&b), Poly::from_exponents(&[1, 0]));
    /// assert_eq!(Poly::from_exponents(&[2, 1, 0]).gcd(&a), Poly::one());
    /// assert_eq!(a.gcd(&Poly::zero()), a);
    /// ```
    ///
    /// # Reference
    ///
    /// D. E. Knuth, *The Art of Computer Programming*, Vol. 2, 3rd ed.,
    /// §4.6.1, Euclid's algorithm for polynomials over a field;
    /// R. Lidl, H. Niederreiter, *Finite Fields*, 2nd ed., Cambridge, 1997,
    /// §1.4 (GF(q)\[x\] is a Euclidean domain).
    #[must_use]
    pub fn gcd(&self, other: &Poly) -> Poly {
        let (mut a, mut b) = (self.clone(), other.clone());
        while !b.is_zero() {
            let r = a.rem(&b);
            a = std::mem::replace(&mut b, r);
        }
        a
    }

    /// Flips the coefficient of `xᵏ`.
    fn flip(&mut self, k: usize) {
        if self.words.len() <= k / WORD_BITS {
            self.words.resize(k / WORD_BITS + 1, 0);
        }
        self.words[k / WORD_BITS] ^= 1 << (k % WORD_BITS);
        self.normalize();
    }

    /// Drops trailing zero words.
    pub(crate) fn normalize(&mut self) {
        while self.words.last() == Some(&0) {
            self.words.pop();
        }
    }

    /// `self += other · x^shift`.
    pub(crate) fn add_shifted(&mut self, other: &Poly, shift: usize) {
        if other.is_zero() {
            return;
        }
        let (ws, bs) = (shift / WORD_BITS, shift % WORD_BITS);
        let needed = other.words.len() + ws + usize::from(bs != 0);
        if self.words.len() < needed {
            self.words.resize(needed, 0);
        }
        for (k, &w) in other.words.iter().enumerate() {
            self.words[ws + k] ^= w << bs;
            if bs != 0 {
                self.words[ws + k + 1] ^= w >> (WORD_BITS - bs);
            }
        }
        self.normalize();
    }
}

impl fmt::Display for Poly {
    /// Writes the terms from the highest degree down, e.g. `x^3 + x + 1`;
    /// the zero polynomial is written `0`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Some(d) = self.degree() else {
            return f.write_str("0");
        };
        let mut first = true;
        for k in (0..=d).rev().filter(|&k| self.coeff(k)) {
            if !first {
                f.write_str(" + ")?;
            }
            first = false;
            match k {
                0 => f.write_str("1")?,
                1 => f.write_str("x")?,
                _ => write!(f, "x^{k}")?,
            }
        }
        Ok(())
    }
}

impl fmt::Debug for Poly {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Poly({self})")
    }
}

impl AddAssign<&Poly> for Poly {
    /// Coefficient-wise XOR in place.
    fn add_assign(&mut self, rhs: &Poly) {
        self.add_shifted(rhs, 0);
    }
}

impl Add<&Poly> for &Poly {
    type Output = Poly;

    /// Sum (coefficient-wise XOR).
    fn add(self, rhs: &Poly) -> Poly {
        let mut out = self.clone();
        out += rhs;
        out
    }
}

impl Add for Poly {
    type Output = Poly;

    fn add(mut self, rhs: Poly) -> Poly {
        self += &rhs;
        self
    }
}

impl Mul<&Poly> for &Poly {
    type Output = Poly;

    /// Product (carry-less multiplication), in
    /// O(weight(self) · ⌈deg(rhs)/64⌉) word operations.
    fn mul(self, rhs: &Poly) -> Poly {
        let mut out = Poly::zero();
        for (wi, &w) in self.words.iter().enumerate() {
            let mut w = w;
            while w != 0 {
                let k = wi * WORD_BITS + w.trailing_zeros() as usize;
                w &= w - 1;
                out.add_shifted(rhs, k);
            }
        }
        out
    }
}

impl Mul for Poly {
    type Output = Poly;

    fn mul(self, rhs: Poly) -> Poly {
        &self * &rhs
    }
}
