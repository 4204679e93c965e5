//! Whatever the text, reading a plant file never panics, and every error points inside the file.

mod common;

use common::EXAMPLE;
use common::mutate::{Edit, apply, edit_with};
use dyndiag_plant::{Diagnostics, Plant};
use proptest::prelude::*;

/// Every diagnostic has a location whose line and column lie inside `text` (a column may be one past the
/// end of its line, as for an error at the end of the file).
fn check_locations(text: &str, diags: &Diagnostics) -> Result<(), TestCaseError> {
    prop_assert!(!diags.is_empty());
    let lines: Vec<&str> = text.split('\n').collect();
    for d in diags {
        let Some(loc) = &d.location else {
            return Err(TestCaseError::fail(format!("no location: {d}")));
        };
        prop_assert_eq!(&loc.file, "fuzz.toml");
        prop_assert!(
            loc.line >= 1 && loc.line <= lines.len(),
            "line {} of {}: {}",
            loc.line,
            lines.len(),
            d
        );
        let width = lines[loc.line - 1].chars().count();
        prop_assert!(
            loc.column >= 1 && loc.column <= width + 1,
            "column {} of {}: {}",
            loc.column,
            width,
            d
        );
        prop_assert!(!d.message.is_empty());
        prop_assert!(!d.to_string().contains('\n'), "one line per diagnostic: {}", d);
    }
    Ok(())
}

fn read(text: &str) -> Result<(), TestCaseError> {
    match Plant::from_toml("fuzz.toml", text) {
        Ok(p) => {
            // a file that is accepted evaluates at every hypothesis and size
            prop_assert!(p.matrices(p.parameters()).is_ok());
            for f in &p.faults {
                prop_assert!(p.matrices(&p.parameters_with(Some(f), None)).is_ok());
                let _ = p.matrices(&p.parameters_with(Some(f), Some(1.0)));
            }
            Ok(())
        }
        Err(d) => check_locations(text, &d),
    }
}

fn fragment() -> impl Strategy<Value = String> {
    prop_oneof![
        "[ -~]{0,8}",
        Just("\n".to_string()),
        Just("[".to_string()),
        Just("]".to_string()),
        Just("\"".to_string()),
        Just("=".to_string()),
        Just("[[faults]]\n".to_string()),
        Just("[[banks]]\n".to_string()),
        Just("[banks.decision]\n".to_string()),
        Just("nan".to_string()),
        Just("-inf".to_string()),
        Just("0".to_string()),
        Just("-1".to_string()),
        Just("1e308".to_string()),
        Just("\"random\"".to_string()),
        Just("/0".to_string()),
        Just("é".to_string()),
        Just("{ x = 1 }".to_string()),
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    edit_with(fragment)
}

#[test]
fn the_edit_machinery_changes_the_text() {
    let e = Edit::Insert {
        at: 0,
        text: "x".into(),
    };
    assert_eq!(apply("ab", &e), "xab");
    assert_eq!(apply("aéb", &Edit::Delete { at: 0, len: 1 }), "éb");
    assert_eq!(apply("aéb", &Edit::Delete { at: 1, len: 2 }), "ab");
    assert_eq!(apply("a\nb", &Edit::SwapLines { a: 0, b: 1 }), "b\na");
}

#[test]
fn degenerate_texts() {
    for text in [
        "",
        "\n",
        "=",
        "[",
        "[[",
        "name = 1",
        "\u{feff}name = \"x\"",
        "\0",
        "a.b.c.d = 1",
        "[model]\nF = [[[[1]]]]",
    ] {
        read(text).unwrap();
    }
    // deep nesting of TOML arrays and inline tables
    read(&format!("states = {}{}", "[".repeat(5000), "]".repeat(5000))).unwrap();
    read(&format!("x = {}", "{ a = ".repeat(2000))).unwrap();
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_text_never_panics(text in any::<String>()) {
        read(&text)?;
    }

    #[test]
    fn text_over_the_toml_alphabet_never_panics(text in "[a-zA-Z0-9_ =\\[\\]{}\",.#\n+-]{0,200}") {
        read(&text)?;
    }

    #[test]
    fn random_edits_of_the_example_never_panic(edits in proptest::collection::vec(edit(), 1..6)) {
        let mut text = EXAMPLE.to_string();
        for e in &edits {
            text = apply(&text, e);
        }
        read(&text)?;
    }

    #[test]
    fn changed_numbers_never_panic(at in any::<usize>(), value in prop_oneof![
        Just("0".to_string()), Just("-0.0".to_string()), Just("1e-320".to_string()), Just("1e300".to_string()),
        Just("-1e300".to_string()), Just("nan".to_string()), Just("inf".to_string()), Just("2".to_string()),
        Just("-2".to_string()), Just("\"x\"".to_string()), Just("\"1/0\"".to_string()),
    ]) {
        // replace one number of the example by another value
        let numbers: Vec<(usize, usize)> = {
            let bytes = EXAMPLE.as_bytes();
            let mut out = Vec::new();
            let mut i = 0;
            while i < bytes.len() {
                if bytes[i].is_ascii_digit() && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric()) {
                    let start = i;
                    while i < bytes.len() && (bytes[i].is_ascii_digit() || matches!(bytes[i], b'.' | b'e' | b'-')) {
                        i += 1;
                    }
                    out.push((start, i));
                } else {
                    i += 1;
                }
            }
            out
        };
        let (a, b) = numbers[at % numbers.len()];
        let mut text = EXAMPLE.to_string();
        text.replace_range(a..b, &value);
        read(&text)?;
    }
}
