//! Helpers shared by the tests: the example file, edits of it, and assertions on diagnostics.
#![allow(dead_code)]

use dyndiag_plant::{Diagnostic, Diagnostics, Plant};

pub mod mutate;

/// The gravimeter example, as shipped.
pub const EXAMPLE: &str = include_str!("../../../../examples/auv/gravimeter.toml");

/// The example with `from` (which must occur exactly once) replaced by `to`.
pub fn edit(from: &str, to: &str) -> String {
    edits(&[(from, to)])
}

/// The example with several replacements, each of a text that occurs exactly once.
pub fn edits(pairs: &[(&str, &str)]) -> String {
    let mut text = EXAMPLE.to_string();
    for (from, to) in pairs {
        assert_eq!(text.matches(from).count(), 1, "{from:?} must occur exactly once");
        text = text.replacen(from, to, 1);
    }
    text
}

/// The 1-based line of the first occurrence of `needle` in `text`.
pub fn line_of(text: &str, needle: &str) -> usize {
    let at = text
        .find(needle)
        .unwrap_or_else(|| panic!("{needle:?} not in the text"));
    text[..at].matches('\n').count() + 1
}

/// The 1-based column (in characters) of the first occurrence of `needle` in its line.
pub fn column_of(text: &str, needle: &str) -> usize {
    let at = text.find(needle).unwrap();
    let line_start = text[..at].rfind('\n').map(|i| i + 1).unwrap_or(0);
    text[line_start..at].chars().count() + 1
}

/// Parse `text`, expecting errors.
pub fn errors(text: &str) -> Diagnostics {
    match Plant::from_toml("test.toml", text) {
        Ok(_) => panic!("expected errors, the file was accepted"),
        Err(d) => d,
    }
}

/// Parse `text`, expecting success.
pub fn plant(text: &str) -> Plant {
    Plant::from_toml("test.toml", text).unwrap_or_else(|d| panic!("unexpected errors:\n{d}"))
}

/// Assert that `text` is rejected with an error for `key` on the line of `line_needle` whose message
/// contains `message`. Returns the diagnostic.
pub fn assert_error(text: &str, key: &str, line_needle: &str, message: &str) -> Diagnostic {
    let diags = errors(text);
    let line = line_of(text, line_needle);
    let found = diags.iter().find(|d| {
        d.key == key && d.location.as_ref().map(|l| l.line) == Some(line) && d.message.contains(message)
    });
    match found {
        Some(d) => {
            assert_eq!(d.location.as_ref().unwrap().file, "test.toml");
            d.clone()
        }
        None => panic!("no error for key {key:?} at line {line} containing {message:?}; got:\n{diags}"),
    }
}
