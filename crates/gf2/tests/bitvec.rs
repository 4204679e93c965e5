mod common;

use common::{SplitMix64, assert_clean_vec, bools};
use dyndiag_gf2::{BitVec, ParseError};
use proptest::prelude::*;

fn len_strategy() -> impl Strategy<Value = usize> {
    prop_oneof![0usize..=10, 60usize..=70, 126usize..=200]
}

fn bits() -> impl Strategy<Value = Vec<bool>> {
    len_strategy().prop_flat_map(|n| proptest::collection::vec(any::<bool>(), n))
}

fn to_string_ref(b: &[bool]) -> String {
    b.iter().map(|&x| if x { '1' } else { '0' }).collect()
}

proptest! {
    #![proptest_config(common::config(256))]

    #[test]
    fn from_bools_get_and_words(b in bits()) {
        let v = BitVec::from_bools(&b);
        assert_clean_vec(&v);
        prop_assert_eq!(v.len(), b.len());
        prop_assert_eq!(bools(&v), b.clone());
        // Documented layout: component i = bit i%64 of word i/64.
        for (i, &x) in b.iter().enumerate() {
            prop_assert_eq!((v.words()[i / 64] >> (i % 64)) & 1 == 1, x);
        }
        prop_assert_eq!(BitVec::from_words(b.len(), v.words()), v.clone());
        prop_assert_eq!(v.count_ones(), b.iter().filter(|&&x| x).count());
        prop_assert_eq!(v.is_zero(), b.iter().all(|&x| !x));
        let ones: Vec<usize> = (0..b.len()).filter(|&i| b[i]).collect();
        prop_assert_eq!(v.iter_ones().collect::<Vec<_>>(), ones);
    }

    #[test]
    fn set_flip_push_match_model(b in bits(), ops in proptest::collection::vec((any::<u8>(), any::<usize>(), any::<bool>()), 0..40)) {
        let mut v = BitVec::from_bools(&b);
        let mut m = b.clone();
        for (op, idx, val) in ops {
            match op % 3 {
                0 if !m.is_empty() => {
                    let i = idx % m.len();
                    v.set(i, val);
                    m[i] = val;
                }
                1 if !m.is_empty() => {
                    let i = idx % m.len();
                    v.flip(i);
                    m[i] = !m[i];
                }
                _ => {
                    v.push(val);
                    m.push(val);
                }
            }
            assert_clean_vec(&v);
        }
        prop_assert_eq!(bools(&v), m);
    }

    #[test]
    fn xor_and_dot_match_model(len in len_strategy(), s1: u64, s2: u64) {
        let mut g1 = SplitMix64(s1);
        let mut g2 = SplitMix64(s2);
        let a = BitVec::random(len, || g1.next_u64());
        let b = BitVec::random(len, || g2.next_u64());
        assert_clean_vec(&a);
        let (ra, rb) = (bools(&a), bools(&b));
        let x = &a ^ &b;
        let y = &a & &b;
        assert_clean_vec(&x);
        let rx: Vec<bool> = ra.iter().zip(&rb).map(|(p, q)| p ^ q).collect();
        let ry: Vec<bool> = ra.iter().zip(&rb).map(|(p, q)| p & q).collect();
        prop_assert_eq!(bools(&x), rx);
        prop_assert_eq!(bools(&y), ry.clone());
        prop_assert_eq!(a.and(&b), y);
        let mut c = a.clone();
        c ^= &b;
        prop_assert_eq!(&c, &x);
        let mut d = a.clone();
        d.xor_assign(&b);
        prop_assert_eq!(&d, &x);
        prop_assert_eq!(a.clone() ^ &b, x);
        let mut e = a.clone();
        e &= &b;
        prop_assert_eq!(bools(&e), ry.clone());
        prop_assert_eq!(a.dot(&b), ry.iter().filter(|&&t| t).count() % 2 == 1);
    }

    #[test]
    fn slice_and_extend_match_model(a in bits(), b in bits(), start: usize, len: usize) {
        let va = BitVec::from_bools(&a);
        let vb = BitVec::from_bools(&b);
        let mut cat = va.clone();
        cat.extend(&vb);
        assert_clean_vec(&cat);
        let mut rc = a.clone();
        rc.extend_from_slice(&b);
        prop_assert_eq!(bools(&cat), rc.clone());
        // Slices of the concatenation.
        let start = if rc.is_empty() { 0 } else { start % (rc.len() + 1) };
        let len = len % (rc.len() - start + 1);
        let s = cat.slice(start, len);
        assert_clean_vec(&s);
        prop_assert_eq!(bools(&s), rc[start..start + len].to_vec());
        prop_assert_eq!(cat.slice(0, a.len()), va);
        prop_assert_eq!(cat.slice(a.len(), b.len()), vb);
    }

    #[test]
    fn string_round_trip(b in bits()) {
        let v = BitVec::from_bools(&b);
        let s = v.to_string();
        prop_assert_eq!(&s, &to_string_ref(&b));
        prop_assert_eq!(BitVec::parse(&s).unwrap(), v.clone());
        prop_assert_eq!(s.parse::<BitVec>().unwrap(), v);
    }

    #[test]
    fn parse_never_panics_on_arbitrary_strings(s in any::<String>()) {
        check_parse(&s);
    }

    #[test]
    fn parse_never_panics_on_small_alphabet(s in "[01 x\n]{0,80}") {
        check_parse(&s);
    }
}

/// Parses `s` and checks the result against a direct character scan.
fn check_parse(s: &str) {
    let first_bad = s.chars().enumerate().find(|&(_, c)| c != '0' && c != '1');
    match (BitVec::parse(s), first_bad) {
        (Ok(v), None) => {
            assert_clean_vec(&v);
            assert_eq!(v.to_string(), s);
        }
        (Err(e), Some((position, found))) => {
            assert_eq!(
                e,
                ParseError::InvalidChar {
                    row: None,
                    position,
                    found
                }
            );
            assert!(!e.to_string().is_empty());
        }
        (r, bad) => panic!("parse({s:?}) = {r:?} but first bad char is {bad:?}"),
    }
}

#[test]
fn string_form_puts_component_zero_first() {
    let v = BitVec::parse("1000").unwrap();
    assert!(v.get(0));
    assert_eq!(v.words(), &[1]);
    assert_eq!(BitVec::parse("").unwrap(), BitVec::zeros(0));
}

#[test]
fn parse_error_counts_characters_not_bytes() {
    let e = BitVec::parse("01é1z").unwrap_err();
    assert_eq!(
        e,
        ParseError::InvalidChar {
            row: None,
            position: 2,
            found: 'é'
        }
    );
    let e: Box<dyn std::error::Error> = Box::new(e);
    assert_eq!(
        e.to_string(),
        "invalid character 'é' at position 2 (expected '0' or '1')"
    );
}

#[test]
fn constructors_and_debug() {
    assert_eq!(BitVec::ones(65).count_ones(), 65);
    assert_clean_vec(&BitVec::ones(65));
    assert_clean_vec(&BitVec::ones(128));
    assert_eq!(BitVec::zeros(0).words(), &[] as &[u64]);
    assert_eq!(BitVec::ones(64).words(), &[u64::MAX]);
    assert_eq!(format!("{:?}", BitVec::parse("011").unwrap()), "BitVec(\"011\")");
    assert_eq!(format!("{:>5}", BitVec::parse("01").unwrap()), "   01");
    assert_eq!(BitVec::default(), BitVec::zeros(0));
}

#[test]
fn random_masks_and_consumes_exact_word_count() {
    let mut calls = 0;
    let v = BitVec::random(130, || {
        calls += 1;
        u64::MAX
    });
    assert_eq!(calls, 3);
    assert_eq!(v, BitVec::ones(130));
    assert_clean_vec(&v);
}

#[test]
fn equality_and_hash_follow_contents() {
    use std::collections::HashSet;
    let mut set = HashSet::new();
    let mut a = BitVec::zeros(70);
    a.set(69, true);
    a.set(69, false);
    set.insert(a);
    assert!(set.contains(&BitVec::zeros(70)));
    assert!(!set.contains(&BitVec::zeros(71)));
}

#[test]
#[should_panic(expected = "bits at positions >= 3 must be zero")]
fn from_words_rejects_dirty_high_bits() {
    let _ = BitVec::from_words(3, &[0b1000]);
}

#[test]
#[should_panic(expected = "need 2 words")]
fn from_words_rejects_wrong_word_count() {
    let _ = BitVec::from_words(65, &[0]);
}

#[test]
#[should_panic(expected = "length mismatch")]
fn xor_length_mismatch_panics() {
    let mut a = BitVec::zeros(3);
    a ^= &BitVec::zeros(4);
}

#[test]
#[should_panic(expected = "out of range")]
fn get_out_of_range_panics() {
    let _ = BitVec::zeros(3).get(3);
}

#[test]
#[should_panic(expected = "out of bounds")]
fn slice_out_of_range_panics() {
    let _ = BitVec::zeros(3).slice(2, 2);
}

#[test]
#[should_panic(expected = "out of bounds")]
fn slice_overflow_panics() {
    let _ = BitVec::zeros(3).slice(usize::MAX, 2);
}
