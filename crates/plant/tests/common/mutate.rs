//! Random edits of a text (a plant file), for the parsers' robustness tests.

use proptest::prelude::*;

/// A random edit of a text: what to do, where, and with what.
#[derive(Clone, Debug)]
pub enum Edit {
    Delete { at: usize, len: usize },
    Insert { at: usize, text: String },
    Replace { at: usize, text: String },
    DuplicateLine { line: usize },
    DeleteLine { line: usize },
    SwapLines { a: usize, b: usize },
}

/// Deletions, insertions and replacements of `fragment`s at random places, and duplicated, deleted
/// and swapped lines.
pub fn edit_with<S: Strategy<Value = String>>(fragment: impl Fn() -> S) -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), 1..20usize).prop_map(|(at, len)| Edit::Delete { at, len }),
        (any::<usize>(), fragment()).prop_map(|(at, text)| Edit::Insert { at, text }),
        (any::<usize>(), fragment()).prop_map(|(at, text)| Edit::Replace { at, text }),
        any::<usize>().prop_map(|line| Edit::DuplicateLine { line }),
        any::<usize>().prop_map(|line| Edit::DeleteLine { line }),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Edit::SwapLines { a, b }),
    ]
}

/// The char boundary at or before `at % (len + 1)`.
fn boundary(s: &str, at: usize) -> usize {
    let mut i = at % (s.len() + 1);
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// `text` with the edit `e` made.
pub fn apply(text: &str, e: &Edit) -> String {
    let mut s = text.to_string();
    match e {
        Edit::Delete { at, len } => {
            let a = boundary(&s, *at);
            let b = boundary(&s, (a + len).min(s.len())).max(a);
            s.replace_range(a..b, "");
        }
        Edit::Insert { at, text } => {
            let a = boundary(&s, *at);
            s.insert_str(a, text);
        }
        Edit::Replace { at, text } => {
            let a = boundary(&s, *at);
            let b = boundary(&s, (a + text.len().max(1)).min(s.len())).max(a);
            s.replace_range(a..b, text);
        }
        Edit::DuplicateLine { line } => {
            let mut lines: Vec<&str> = s.split('\n').collect();
            let i = line % lines.len();
            lines.insert(i, lines[i]);
            s = lines.join("\n");
        }
        Edit::DeleteLine { line } => {
            let mut lines: Vec<&str> = s.split('\n').collect();
            let i = line % lines.len();
            lines.remove(i);
            s = lines.join("\n");
        }
        Edit::SwapLines { a, b } => {
            let mut lines: Vec<&str> = s.split('\n').collect();
            let n = lines.len();
            lines.swap(a % n, b % n);
            s = lines.join("\n");
        }
    }
    s
}
