//! Bit-packed vectors over GF(2).

use std::fmt;
use std::ops::{BitAnd, BitAndAssign, BitXor, BitXorAssign};
use std::str::FromStr;

use crate::ParseError;

/// Number of bits in one storage word.
pub(crate) const WORD_BITS: usize = 64;

/// Number of words needed to hold `len` bits.
#[inline]
pub(crate) fn words_for(len: usize) -> usize {
    len.div_ceil(WORD_BITS)
}

/// Mask with the low `n` bits set, for `n <= 64`.
#[inline]
pub(crate) fn low_mask(n: usize) -> u64 {
    debug_assert!(n <= WORD_BITS);
    if n >= WORD_BITS { u64::MAX } else { (1u64 << n) - 1 }
}

/// Mask of the valid bits in the last word of a `len`-bit vector
/// (all ones when `len` is a multiple of 64).
#[inline]
pub(crate) fn tail_mask(len: usize) -> u64 {
    low_mask(len - (words_for(len).saturating_sub(1)) * WORD_BITS)
}

/// Reads `len <= 64` bits starting at bit `start`; bits past the end of
/// `words` read as zero.
#[inline]
pub(crate) fn read_bits(words: &[u64], start: usize, len: usize) -> u64 {
    if len == 0 {
        return 0;
    }
    let w = start / WORD_BITS;
    let sh = start % WORD_BITS;
    let mut v = words[w] >> sh;
    if sh != 0 && w + 1 < words.len() {
        v |= words[w + 1] << (WORD_BITS - sh);
    }
    v & low_mask(len)
}

/// Overwrites `len <= 64` bits starting at bit `start` with the low `len`
/// bits of `value`.
#[inline]
pub(crate) fn write_bits(words: &mut [u64], start: usize, len: usize, value: u64) {
    if len == 0 {
        return;
    }
    let m = low_mask(len);
    let value = value & m;
    let w = start / WORD_BITS;
    let sh = start % WORD_BITS;
    words[w] = (words[w] & !(m << sh)) | (value << sh);
    if sh + len > WORD_BITS {
        let hi = sh + len - WORD_BITS;
        let m2 = low_mask(hi);
        words[w + 1] = (words[w + 1] & !m2) | (value >> (WORD_BITS - sh));
    }
}

/// Copies `len` bits from `src` (starting at bit `src_start`) into `dst`
/// (starting at bit `dst_start`), 64 bits at a time.
pub(crate) fn copy_bits(dst: &mut [u64], dst_start: usize, src: &[u64], src_start: usize, len: usize) {
    let mut done = 0;
    while done < len {
        let n = (len - done).min(WORD_BITS);
        let v = read_bits(src, src_start + done, n);
        write_bits(dst, dst_start + done, n, v);
        done += n;
    }
}

/// `dst ^= src`, word by word.
#[inline]
pub(crate) fn xor_words(dst: &mut [u64], src: &[u64]) {
    for (d, s) in dst.iter_mut().zip(src) {
        *d ^= *s;
    }
}

/// Parity of the popcount of `a & b`.
#[inline]
pub(crate) fn and_parity(a: &[u64], b: &[u64]) -> bool {
    let mut acc = 0u64;
    for (x, y) in a.iter().zip(b) {
        acc ^= x & y;
    }
    acc.count_ones() % 2 == 1
}

/// Parses a string of `'0'`/`'1'` characters into words, reporting the
/// first offending character.
pub(crate) fn parse_bits(s: &str, row: Option<usize>) -> Result<BitVec, ParseError> {
    let mut v = BitVec::zeros(0);
    for (position, c) in s.chars().enumerate() {
        match c {
            '0' => v.push(false),
            '1' => v.push(true),
            found => {
                return Err(ParseError::InvalidChar { row, position, found });
            }
        }
    }
    Ok(v)
}

/// A fixed-length vector over GF(2), packed 64 components per `u64` word.
///
/// Component `i` is bit `i % 64` of word `i / 64`. Bits of the last word
/// at positions `>= len` are always zero; every operation preserves this,
/// so equality and hashing can compare words directly.
///
/// The string form (see [`BitVec::parse`] and the [`Display`](fmt::Display)
/// impl) lists the components in index order: the **first** character is
/// component 0.
///
/// # Example
///
/// ```
/// use dyndiag_gf2::BitVec;
///
/// let mut v = BitVec::parse("0110").unwrap();
/// assert!(v.get(1) && !v.get(0));
/// v.flip(0);
/// assert_eq!(v.to_string(), "1110");
/// assert_eq!(v.words(), &[0b0111]);
/// ```
#[derive(Clone, PartialEq, Eq, Hash, Default)]
pub struct BitVec {
    len: usize,
    words: Vec<u64>,
}

impl BitVec {
    /// Creates the all-zero vector of length `len`.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitVec;
    /// assert_eq!(BitVec::zeros(3).to_string(), "000");
    /// ```
    #[must_use]
    pub fn zeros(len: usize) -> Self {
        BitVec {
            len,
            words: vec![0; words_for(len)],
        }
    }

    /// Creates the all-one vector of length `len`.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitVec;
    /// assert_eq!(BitVec::ones(3).to_string(), "111");
    /// ```
    #[must_use]
    pub fn ones(len: usize) -> Self {
        let mut words = vec![u64::MAX; words_for(len)];
        if let Some(last) = words.last_mut() {
            *last = tail_mask(len);
        }
        BitVec { len, words }
    }

    /// Creates a vector whose component `i` is `bits[i]`.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitVec;
    /// let v = BitVec::from_bools(&[false, true, true]);
    /// assert_eq!(v.to_string(), "011");
    /// ```
    #[must_use]
    pub fn from_bools(bits: &[bool]) -> Self {
        let mut v = BitVec::zeros(bits.len());
        for (i, &b) in bits.iter().enumerate() {
            if b {
                v.words[i / WORD_BITS] |= 1 << (i % WORD_BITS);
            }
        }
        v
    }

    /// Creates a vector of length `len` from its packed words (component
    /// `i` is bit `i % 64` of `words[i / 64]`).
    ///
    /// # Panics
    ///
    /// Panics if `words.len() != len.div_ceil(64)` or if any bit at a
    /// position `>= len` is set.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitVec;
    /// let v = BitVec::from_words(4, &[0b0110]);
    /// assert_eq!(v.to_string(), "0110");
    /// ```
    #[must_use]
    pub fn from_words(len: usize, words: &[u64]) -> Self {
        assert_eq!(
            words.len(),
            words_for(len),
            "BitVec::from_words: {len} bits need {} words, got {}",
            words_for(len),
            words.len()
        );
        if let Some(&last) = words.last() {
            assert!(
                last & !tail_mask(len) == 0,
                "BitVec::from_words: bits at positions >= {len} must be zero"
            );
        }
        BitVec {
            len,
            words: words.to_vec(),
        }
    }

    /// Crate-internal constructor that trusts the caller on the invariant.
    pub(crate) fn from_words_unchecked(len: usize, words: Vec<u64>) -> Self {
        debug_assert_eq!(words.len(), words_for(len));
        debug_assert!(words.last().is_none_or(|&w| w & !tail_mask(len) == 0));
        BitVec { len, words }
    }

    /// Creates a random vector of length `len` from a source of random words.
    ///
    /// `next` is called exactly `len.div_ceil(64)` times; the words fill the
    /// vector in order and the unused high bits of the last word are
    /// discarded. The crate has no random-number dependency: pass any
    /// generator, e.g. `|| rng.next_u64()` with dyndiag's `dyndiag_rng::SplitMix64`.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitVec;
    /// let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    /// let mut next = || {
    ///     state ^= state << 13;
    ///     state ^= state >> 7;
    ///     state ^= state << 17;
    ///     state
    /// };
    /// let v = BitVec::random(100, &mut next);
    /// assert_eq!(v.len(), 100);
    /// ```
    #[must_use]
    pub fn random(len: usize, mut next: impl FnMut() -> u64) -> Self {
        let mut words: Vec<u64> = (0..words_for(len)).map(|_| next()).collect();
        if let Some(last) = words.last_mut() {
            *last &= tail_mask(len);
        }
        BitVec { len, words }
    }

    /// Number of components.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// `true` if the vector has no components.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The packed words, `len().div_ceil(64)` of them; unused high bits of
    /// the last word are zero.
    #[must_use]
    pub fn words(&self) -> &[u64] {
        &self.words
    }

    #[inline]
    #[track_caller]
    fn check_index(&self, i: usize) {
        assert!(
            i < self.len,
            "BitVec index {i} out of range for length {}",
            self.len
        );
    }

    #[inline]
    #[track_caller]
    fn check_same_len(&self, other: &BitVec, op: &str) {
        assert_eq!(
            self.len, other.len,
            "BitVec::{op}: length mismatch ({} vs {})",
            self.len, other.len
        );
    }

    /// Component `i`.
    ///
    /// # Panics
    ///
    /// Panics if `i >= len()`.
    #[must_use]
    #[track_caller]
    pub fn get(&self, i: usize) -> bool {
        self.check_index(i);
        (self.words[i / WORD_BITS] >> (i % WORD_BITS)) & 1 == 1
    }

    /// Sets component `i` to `value`.
    ///
    /// # Panics
    ///
    /// Panics if `i >= len()`.
    #[track_caller]
    pub fn set(&mut self, i: usize, value: bool) {
        self.check_index(i);
        let m = 1u64 << (i % WORD_BITS);
        if value {
            self.words[i / WORD_BITS] |= m;
        } else {
            self.words[i / WORD_BITS] &= !m;
        }
    }

    /// Flips component `i` (adds 1 to it in GF(2)).
    ///
    /// # Panics
    ///
    /// Panics if `i >= len()`.
    #[track_caller]
    pub fn flip(&mut self, i: usize) {
        self.check_index(i);
        self.words[i / WORD_BITS] ^= 1u64 << (i % WORD_BITS);
    }

    /// Appends one component.
    pub fn push(&mut self, value: bool) {
        if self.len.is_multiple_of(WORD_BITS) {
            self.words.push(0);
        }
        self.len += 1;
        if value {
            let i = self.len - 1;
            self.words[i / WORD_BITS] |= 1 << (i % WORD_BITS);
        }
    }

    /// Appends all components of `other` (concatenation `self ‖ other`).
    ///
    /// # Complexity
    ///
    /// O(`other.len()` / 64) word operations.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitVec;
    /// let mut v = BitVec::parse("01").unwrap();
    /// v.extend(&BitVec::parse("110").unwrap());
    /// assert_eq!(v.to_string(), "01110");
    /// ```
    pub fn extend(&mut self, other: &BitVec) {
        let sh = self.len % WORD_BITS;
        let new_len = self.len + other.len;
        if sh == 0 {
            self.words.extend_from_slice(&other.words);
        } else {
            for &o in &other.words {
                if let Some(last) = self.words.last_mut() {
                    *last |= o << sh;
                }
                self.words.push(o >> (WORD_BITS - sh));
            }
            self.words.truncate(words_for(new_len));
        }
        self.len = new_len;
    }

    /// Returns the components `start .. start + len` as a new vector.
    ///
    /// # Complexity
    ///
    /// O(`len` / 64) word operations.
    ///
    /// # Panics
    ///
    /// Panics if `start + len > self.len()`.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitVec;
    /// let v = BitVec::parse("0011010").unwrap();
    /// assert_eq!(v.slice(2, 3).to_string(), "110");
    /// ```
    #[must_use]
    #[track_caller]
    pub fn slice(&self, start: usize, len: usize) -> BitVec {
        assert!(
            start.checked_add(len).is_some_and(|end| end <= self.len),
            "BitVec::slice: range {start}..{start}+{len} out of bounds for length {}",
            self.len
        );
        let mut out = BitVec::zeros(len);
        copy_bits(&mut out.words, 0, &self.words, start, len);
        out
    }

    /// Number of components equal to 1 (the Hamming weight).
    #[must_use]
    pub fn count_ones(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// `true` if every component is 0.
    #[must_use]
    pub fn is_zero(&self) -> bool {
        self.words.iter().all(|&w| w == 0)
    }

    /// Inner product over GF(2): the parity of the number of positions where
    /// both vectors are 1.
    ///
    /// # Panics
    ///
    /// Panics if the lengths differ.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitVec;
    /// let a = BitVec::parse("1101").unwrap();
    /// let b = BitVec::parse("1011").unwrap();
    /// assert!(!a.dot(&b)); // two common ones
    /// ```
    #[must_use]
    #[track_caller]
    pub fn dot(&self, other: &BitVec) -> bool {
        self.check_same_len(other, "dot");
        and_parity(&self.words, &other.words)
    }

    /// `self += other` in GF(2), i.e. component-wise XOR in place.
    ///
    /// # Panics
    ///
    /// Panics if the lengths differ.
    #[track_caller]
    pub fn xor_assign(&mut self, other: &BitVec) {
        self.check_same_len(other, "xor_assign");
        xor_words(&mut self.words, &other.words);
    }

    /// Component-wise AND (the Hadamard product).
    ///
    /// # Panics
    ///
    /// Panics if the lengths differ.
    #[must_use]
    #[track_caller]
    pub fn and(&self, other: &BitVec) -> BitVec {
        self.check_same_len(other, "and");
        let words = self.words.iter().zip(&other.words).map(|(a, b)| a & b).collect();
        BitVec::from_words_unchecked(self.len, words)
    }

    /// Iterates over the indices of the components equal to 1, in increasing
    /// order.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitVec;
    /// let v = BitVec::parse("0110001").unwrap();
    /// assert_eq!(v.iter_ones().collect::<Vec<_>>(), vec![1, 2, 6]);
    /// ```
    pub fn iter_ones(&self) -> impl Iterator<Item = usize> + '_ {
        self.words.iter().enumerate().flat_map(|(wi, &w)| {
            let mut w = w;
            std::iter::from_fn(move || {
                if w == 0 {
                    None
                } else {
                    let b = w.trailing_zeros() as usize;
                    w &= w - 1;
                    Some(wi * WORD_BITS + b)
                }
            })
        })
    }

    /// Parses a string of `'0'` and `'1'` characters; the first character is
    /// component 0. The empty string gives the empty vector. No other
    /// characters (not even whitespace) are accepted.
    ///
    /// # Errors
    ///
    /// [`ParseError::InvalidChar`] naming the first offending character and
    /// its character position. Never panics.
    ///
    /// # Example
    ///
    /// ```
    /// use dyndiag_gf2::BitVec;
    /// let v = BitVec::parse("0110").unwrap();
    /// assert_eq!(v.len(), 4);
    /// assert!(BitVec::parse("01 1").is_err());
    /// ```
    pub fn parse(s: &str) -> Result<BitVec, ParseError> {
        parse_bits(s, None)
    }
}

impl FromStr for BitVec {
    type Err = ParseError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        BitVec::parse(s)
    }
}

impl fmt::Display for BitVec {
    /// Writes the components as `'0'`/`'1'` characters, component 0 first.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s: String = (0..self.len)
            .map(|i| if self.get(i) { '1' } else { '0' })
            .collect();
        f.pad(&s)
    }
}

impl fmt::Debug for BitVec {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_tuple("BitVec").field(&self.to_string()).finish()
    }
}

impl BitXorAssign<&BitVec> for BitVec {
    /// Component-wise XOR in place; panics if the lengths differ.
    fn bitxor_assign(&mut self, rhs: &BitVec) {
        self.xor_assign(rhs);
    }
}

impl BitXor<&BitVec> for &BitVec {
    type Output = BitVec;

    /// Component-wise XOR (vector addition in GF(2)); panics if the lengths
    /// differ.
    fn bitxor(self, rhs: &BitVec) -> BitVec {
        let mut out = self.clone();
        out.xor_assign(rhs);
        out
    }
}

impl BitXor<&BitVec> for BitVec {
    type Output = BitVec;

    fn bitxor(mut self, rhs: &BitVec) -> BitVec {
        self.xor_assign(rhs);
        self
    }
}

impl BitAndAssign<&BitVec> for BitVec {
    /// Component-wise AND in place; panics if the lengths differ.
    fn bitand_assign(&mut self, rhs: &BitVec) {
        self.check_same_len(rhs, "and");
        for (a, b) in self.words.iter_mut().zip(&rhs.words) {
            *a &= b;
        }
    }
}

impl BitAnd<&BitVec> for &BitVec {
    type Output = BitVec;

    /// Component-wise AND; panics if the lengths differ.
    fn bitand(self, rhs: &BitVec) -> BitVec {
        self.and(rhs)
    }
}
