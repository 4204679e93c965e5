//! Text in drawings: XML escaping, numbers for attributes and labels, width estimates, and labels
//! cut or wrapped to fit.

use std::fmt::Write as _;

/// Escape text for XML character data and attribute values: `& < > " '` become entities, and characters
/// that XML 1.0 does not allow (most C0 controls, non-characters U+FFFE/U+FFFF) become U+FFFD. Tabs
/// and line breaks are kept (a tooltip of several lines stays so); see [`xml_escape_line`] for text
/// of one line.
///
/// ```
/// use dyndiag_draw::xml_escape;
/// assert_eq!(xml_escape("A&B <x> \"q\" 'a'"), "A&amp;B &lt;x&gt; &quot;q&quot; &apos;a&apos;");
/// assert_eq!(xml_escape("a\nb\u{1}"), "a\nb\u{FFFD}");
/// ```
pub fn xml_escape(s: &str) -> String {
    escape(s, false)
}

/// Escape text of one line (a label, a legend entry) as [`xml_escape`] does, with every tab and
/// line break written as a space.
///
/// ```
/// assert_eq!(dyndiag_draw::xml_escape_line("a\tb\r\nc & d"), "a b  c &amp; d");
/// ```
pub fn xml_escape_line(s: &str) -> String {
    escape(s, true)
}

fn escape(s: &str, one_line: bool) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' | '\r' => out.push(if one_line { ' ' } else { c }),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

/// A number for SVG attributes: at most two decimals, no trailing zeros, never `-0`; `0` for a
/// value that is not finite.
///
/// ```
/// use dyndiag_draw::num;
/// assert_eq!(num(1.0), "1");
/// assert_eq!(num(1.256), "1.26");
/// assert_eq!(num(-0.001), "0");
/// ```
pub fn num(x: f64) -> String {
    let r = (x * 100.0).round() / 100.0;
    let r = if r == 0.0 || !r.is_finite() { 0.0 } else { r };
    let mut s = String::new();
    let _ = write!(s, "{r:.2}");
    trim_zeros(s)
}

/// `s` (a formatted number) without the trailing zeros of its fraction, nor a bare decimal point;
/// `-0` becomes `0`.
///
/// ```
/// assert_eq!(dyndiag_draw::text::trim_zeros("12.500".into()), "12.5");
/// assert_eq!(dyndiag_draw::text::trim_zeros("-0.000".into()), "0");
/// assert_eq!(dyndiag_draw::text::trim_zeros("100".into()), "100");
/// ```
pub fn trim_zeros(mut s: String) -> String {
    if s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s == "-0" { "0".to_string() } else { s }
}

/// A fraction as a percentage label with at most two decimals, e.g. `0.1` → `"10 %"`, `0.125` →
/// `"12.5 %"`.
///
/// ```
/// assert_eq!(dyndiag_draw::text::pct(0.125), "12.5 %");
/// ```
pub fn pct(frac: f64) -> String {
    let v = (frac * 100.0 * 100.0).round() / 100.0;
    let v = if v == 0.0 { 0.0 } else { v };
    format!("{} %", trim_zeros(format!("{v:.2}")))
}

/// Width of `s` in a monospace font of size `size`: 0.6 em per character, 1.2 em for East Asian
/// wide characters. O(length).
pub fn mono_width(s: &str, size: f64) -> f64 {
    s.chars().map(|c| if is_wide(c) { 1.2 } else { 0.6 }).sum::<f64>() * size
}

/// Rough width of `s` in a proportional sans-serif font of size `size`, from classes of glyphs
/// (narrow, wide, capitals, digits, East Asian wide characters). O(length).
pub fn sans_width(s: &str, size: f64) -> f64 {
    s.chars()
        .map(|c| match c {
            'i' | 'j' | 'l' | '.' | ',' | ':' | ';' | '\'' | '|' | '!' | 'I' => 0.28,
            ' ' | 'f' | 't' | 'r' | '(' | ')' | '[' | ']' | '-' | '/' => 0.35,
            'm' | 'w' | 'M' | 'W' | '%' | '@' => 0.88,
            'A'..='Z' => 0.68,
            '0'..='9' => 0.57,
            c if c.is_ascii() => 0.55,
            c if is_wide(c) => 1.05,
            _ => 0.62,
        })
        .sum::<f64>()
        * size
        * 1.08
}

/// A coarser width of `s` in a proportional sans-serif font of size `size`: 0.56 em per character,
/// 1.1 em if wide. The drawings of information graphs are laid out with it (a finer estimate would
/// move their boxes). O(length).
pub fn sans_width_uniform(s: &str, size: f64) -> f64 {
    s.chars()
        .map(|c| if is_wide(c) { 1.1 } else { 0.56 })
        .sum::<f64>()
        * size
}

/// Whether `c` is an East Asian wide character (or an emoji), drawn about twice as wide.
fn is_wide(c: char) -> bool {
    matches!(c as u32,
        0x1100..=0x115F | 0x2E80..=0xA4CF | 0xAC00..=0xD7A3 | 0xF900..=0xFAFF | 0xFE30..=0xFE4F
        | 0xFF00..=0xFF60 | 0xFFE0..=0xFFE6 | 0x1F300..=0x1FAFF | 0x20000..=0x3FFFD)
}

/// `s` cut to at most `n` characters, with an ellipsis when cut.
///
/// ```
/// assert_eq!(dyndiag_draw::text::truncate("interval", 5), "inte\u{2026}");
/// ```
pub fn truncate(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(n.saturating_sub(1)).collect();
        t.push('\u{2026}');
        t
    }
}

/// Greedy word wrap of `s` in bold type of size `size` into lines no wider than `max` pixels (by
/// [`sans_width`]; a single long word overflows).
pub fn wrap_bold(s: &str, size: f64, max: f64) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut cur = String::new();
    for word in s.split_whitespace() {
        let cand = if cur.is_empty() {
            word.to_string()
        } else {
            format!("{cur} {word}")
        };
        if !cur.is_empty() && sans_width(&cand, size) * 1.12 > max {
            lines.push(std::mem::replace(&mut cur, word.to_string()));
        } else {
            cur = cand;
        }
    }
    if !cur.is_empty() {
        lines.push(cur);
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(1.256), "1.26");
        assert_eq!(num(-0.001), "0");
        assert_eq!(num(-0.006), "-0.01");
        assert_eq!(num(12.5), "12.5");
        assert_eq!(num(100.0), "100");
        assert_eq!(num(f64::NAN), "0");
        assert_eq!(num(f64::INFINITY), "0");
        assert_eq!(pct(0.1), "10 %");
        assert_eq!(pct(-0.00001), "0 %");
    }

    #[test]
    fn escapes() {
        assert_eq!(
            xml_escape("A&B <x> \"q\" 'a'"),
            "A&amp;B &lt;x&gt; &quot;q&quot; &apos;a&apos;"
        );
        assert_eq!(xml_escape("a\u{1}b"), "a\u{FFFD}b");
        assert_eq!(xml_escape("a\tb\nc\rd"), "a\tb\nc\rd");
        assert_eq!(xml_escape_line("a\tb\nc\rd"), "a b c d");
        assert_eq!(xml_escape_line("\u{FFFE}<"), "\u{FFFD}&lt;");
    }

    #[test]
    fn widths() {
        assert_eq!(mono_width("ab", 10.0), 12.0);
        assert_eq!(mono_width("漢", 10.0), 12.0);
        assert!((sans_width_uniform("ab", 10.0) - 11.2).abs() < 1e-12);
        assert!(sans_width("MW", 10.0) > sans_width("il", 10.0));
    }

    #[test]
    fn wrapping_and_cutting() {
        assert_eq!(truncate("abc", 3), "abc");
        assert_eq!(truncate("abcd", 3), "ab\u{2026}");
        let lines = wrap_bold("one two three four five six", 15.0, 120.0);
        assert!(lines.len() > 1);
        assert_eq!(lines.join(" "), "one two three four five six");
    }
}
