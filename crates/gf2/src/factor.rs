//! Distinct irreducible factors of polynomials over GF(2) (Berlekamp's algorithm).

use crate::{BitMatrix, Poly};

/// The even-position bits of a word (odd-position coefficients shifted down by one).
const EVEN: u64 = 0x5555_5555_5555_5555;

impl Poly {
    /// The formal derivative `Σ i·cᵢ xⁱ⁻¹`; in characteristic 2 only the odd
    /// powers survive, `(x^(2k+1))' = x^(2k)`.
    ///
    /// # Complexity
    ///
    /// O(⌈deg/64⌉) word operations.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::Poly;
    /// // (x^3 + x^2 + x + 1)' = 3x^2 + 2x + 1 = x^2 + 1
    /// let p = Poly::from_exponents(&[3, 2, 1, 0]);
    /// assert_eq!(p.derivative(), Poly::from_exponents(&[2, 0]));
    /// assert!(Poly::from_exponents(&[4, 2]).derivative().is_zero());
    /// ```
    #[must_use]
    pub fn derivative(&self) -> Poly {
        // Bit 2k+1 moves to bit 2k; word boundaries fall between an odd and an even position.
        let mut p = Poly {
            words: self.words.iter().map(|&w| (w >> 1) & EVEN).collect(),
        };
        p.normalize();
        p
    }

    /// The polynomial `h` with `h² = self`, for a polynomial whose odd
    /// coefficients are all zero (in characteristic 2, `(Σ hᵢxⁱ)² = Σ hᵢx²ⁱ`).
    fn square_root(&self) -> Poly {
        let exps: Vec<usize> = (0..=self.degree().unwrap_or(0) / 2)
            .filter(|&i| self.coeff(2 * i))
            .collect();
        Poly::from_exponents(&exps)
    }

    /// The distinct irreducible factors of `self` (each once, whatever its
    /// multiplicity), sorted by degree and then by coefficients; empty for
    /// constants and for the zero polynomial. Their product is the radical
    /// of `self`, and two polynomials are coprime iff their factor lists
    /// are disjoint.
    ///
    /// # Method
    ///
    /// Square-free splitting, then Berlekamp on each square-free part:
    ///
    /// * If `f' = 0`, `f = h²` with `h` read off the even coefficients, and
    ///   `f` has the factors of `h`.
    /// * Otherwise `c = gcd(f, f')` holds every factor of multiplicity ≥ 2
    ///   and `w = f / c` is the (square-free) product of the factors of odd
    ///   multiplicity; the factors of `f` are those of `w` and of `c`
    ///   (`deg c < deg f`, so the recursion ends).
    /// * For square-free `w` of degree `m`, the Berlekamp algebra
    ///   `{v : v² ≡ v mod w}` is the left kernel of `Q − I`, row `i` of `Q`
    ///   being `x²ⁱ mod w`; its dimension is the number `r` of irreducible
    ///   factors (so `r = 1` proves `w` irreducible). For each basis vector
    ///   `v`, every factor `g` found so far splits as `gcd(g, v) · gcd(g, v + 1)`
    ///   (as `v(v + 1) ≡ 0`); over GF(2) the basis separates every pair of
    ///   factors, so after at most `r` basis vectors all `r` are found.
    ///
    /// Deterministic and exact.
    ///
    /// # Complexity
    ///
    /// For degree `m`: O(m³/64) word operations for the kernels, plus
    /// O(r²) gcds of O(m²/64) each — a few tens of microseconds at
    /// `m = 64`.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::Poly;
    /// let x = Poly::x();
    /// let x1 = Poly::from_exponents(&[1, 0]);
    /// let x2 = Poly::from_exponents(&[2, 1, 0]);
    /// let p = &(&(&x * &x) * &(&x1 * &x1)) * &(&x1 * &x2); // x^2 (x+1)^3 (x^2+x+1)
    /// assert_eq!(p.distinct_irreducible_factors(), vec![x, x1, x2]);
    /// assert!(Poly::one().distinct_irreducible_factors().is_empty());
    /// ```
    ///
    /// # References
    ///
    /// E. R. Berlekamp, “Factoring polynomials over finite fields”, *Bell
    /// System Technical Journal* 46, 1967, pp. 1853–1859; D. E. Knuth,
    /// *The Art of Computer Programming*, Vol. 2, 3rd ed., §4.6.2
    /// (square-free factorisation and Berlekamp's algorithm).
    #[must_use]
    pub fn distinct_irreducible_factors(&self) -> Vec<Poly> {
        let mut out = Vec::new();
        let mut pending = vec![self.clone()];
        while let Some(f) = pending.pop() {
            if f.degree().is_none_or(|d| d == 0) {
                continue;
            }
            let df = f.derivative();
            if df.is_zero() {
                pending.push(f.square_root());
                continue;
            }
            let c = f.gcd(&df);
            let (w, _) = f.div_rem(&c);
            out.extend(berlekamp(&w));
            pending.push(c);
        }
        out.sort_by(|a, b| {
            a.degree()
                .cmp(&b.degree())
                .then_with(|| a.words.iter().rev().cmp(b.words.iter().rev()))
        });
        out.dedup();
        out
    }
}

/// The irreducible factors of a square-free `w` of positive degree.
fn berlekamp(w: &Poly) -> Vec<Poly> {
    let m = w.degree().expect("berlekamp: positive degree");
    if m == 1 {
        return vec![w.clone()];
    }
    // Q − I, transposed: column i is the coefficient vector of x^{2i} mod w, minus e_i.
    let mut qt = BitMatrix::zeros(m, m);
    let mut power = Poly::one();
    let x2 = Poly::monomial(2);
    for i in 0..m {
        for j in 0..m {
            if power.coeff(j) != (i == j) {
                qt.set(j, i, true);
            }
        }
        power = (&power * &x2).rem(w);
    }
    let basis = qt.kernel();
    let r = basis.rows();
    let mut factors = vec![w.clone()];
    for k in 0..r {
        if factors.len() == r {
            break;
        }
        let v = Poly::from_coeffs(&basis.row(k));
        if v.degree().is_none_or(|d| d == 0) {
            continue;
        }
        let mut next = Vec::with_capacity(r);
        for g in factors {
            if g.degree() == Some(1) {
                next.push(g);
                continue;
            }
            let a = g.gcd(&v);
            let (da, dg) = (a.degree().unwrap_or(0), g.degree().unwrap_or(0));
            if 0 < da && da < dg {
                next.push(g.div_rem(&a).0);
                next.push(a);
            } else {
                next.push(g);
            }
        }
        factors = next;
    }
    debug_assert_eq!(factors.len(), r, "Berlekamp: the basis separates the factors");
    factors
}
