//! The report as Markdown (GitHub-flavoured: tables, `<br>` line breaks), rendered from the same
//! [`Report`] model as the HTML page.
//!
//! # Escaping
//!
//! Every text of the model goes through the escaper, so that it reads back as written
//! ([`unescape`]) and never becomes markup, in a paragraph, a heading, a list item or a table cell:
//!
//! - `\` `` ` `` `*` `[` `]` `<` `|` `&` `~` `#` `$` are escaped with a backslash wherever they are (a
//!   `|` would end a table cell; the others start emphasis, code, links, HTML, entities,
//!   strike-through, a heading's closing sequence or, on GitHub, mathematics); `_` too, but between
//!   two letters or digits (`p_error`), where it never starts emphasis;
//! - at the start of a line, `>`, `=`, a `-` or `+` that would start a list, a thematic break or a
//!   heading's underline, and the `.` or `)` after a number that would start a numbered list are
//!   escaped; blanks at the start or the end of a text are written `&#32;` and `&#9;` (they would be
//!   trimmed, or start a code block);
//! - a line feed becomes `<br>` in a table cell or a heading, which hold one line (a line break
//!   where the reader sees it: a name of two lines shows as two lines); in a paragraph or a list
//!   item it stays a line feed (the text flows on, as in the HTML page), but where the next line
//!   would be empty or there is none, where it is written `&#10;`. A carriage return is written
//!   `&#13;`; other control characters become U+FFFD (the only change that does not read back).
//!
//! Since `<` and `&` are always escaped, every `<br>` and `&#…;` in the output is the escaper's, so
//! that [`unescape`] reads every text back.
//!
//! # What differs from the HTML page
//!
//! A table has one header row: the headers of a column are joined by ` / ` (`fault / disturbance`,
//! `10 % / 50 %`). A cell's note follows its value in parentheses, the best value of a column is in
//! bold, and its tip is not shown (a Markdown table has nowhere to put it; the table of every cell
//! has the intervals and counts). A figure is a link to the file beside the report that holds it
//! ([`crate::model::Figure::file`]), or a line saying that it is drawn in the HTML report.

use std::fmt::Write as _;

use crate::model::{Block, Cell, Figure, MarksKey, Report, Row, Section, Span, Table, Text};

/// The characters escaped with a backslash wherever they are.
const SPECIAL: &[char] = &['\\', '`', '*', '[', ']', '<', '|', '&', '~', '#', '$'];

/// Where a text stands.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Context {
    /// In a table cell or a heading: one line.
    Line,
    /// In a paragraph or a list item: lines flow on.
    Flow,
}

/// `s` as Markdown text of one line (a table cell, a heading) that reads back as `s` (see the
/// module's documentation).
pub fn escape(s: &str) -> String {
    escape_in(s, Context::Line, true, true)
}

/// Whether `chars[i..]` starts, at the start of a line, with what Markdown would take for a block's
/// marker there: the index of the character to escape.
fn marker(chars: &[char], i: usize) -> Option<usize> {
    // (a line feed may end the line in the output: a paragraph's lines flow on)
    let blank_or_end = |j: usize| chars.get(j).is_none_or(|c| matches!(c, ' ' | '\t' | '\n'));
    match chars.get(i)? {
        '>' | '=' => Some(i),
        '-' if blank_or_end(i + 1) || chars.get(i + 1) == Some(&'-') => Some(i),
        '+' if blank_or_end(i + 1) => Some(i),
        c if c.is_ascii_digit() => {
            let digits = chars[i..].iter().take_while(|c| c.is_ascii_digit()).count();
            let at = i + digits;
            (matches!(chars.get(at), Some('.' | ')')) && blank_or_end(at + 1)).then_some(at)
        }
        _ => None,
    }
}

/// `s` escaped in context `ctx`; `at_start` and `at_end` say whether it starts and ends its text (a
/// span inside a paragraph does neither).
fn escape_in(s: &str, ctx: Context, at_start: bool, at_end: bool) -> String {
    let chars: Vec<char> = s.chars().collect();
    let n = chars.len();
    let is_blank = |c: &&char| matches!(c, ' ' | '\t');
    let lead = if at_start {
        chars.iter().take_while(is_blank).count()
    } else {
        0
    };
    let trail = if at_end && lead < n {
        chars.iter().rev().take_while(is_blank).count()
    } else {
        0
    };
    let word = |j: Option<usize>| j.and_then(|j| chars.get(j)).is_some_and(|c| c.is_alphanumeric());
    let mut out = String::with_capacity(s.len() + 8);
    // The character escaped as a block's marker on the line being written.
    let mut mark = if at_start { marker(&chars, lead) } else { None };
    for (i, &c) in chars.iter().enumerate() {
        let blank = i < lead || i >= n - trail;
        match c {
            ' ' if blank => out.push_str("&#32;"),
            '\t' if blank => out.push_str("&#9;"),
            '\n' => {
                let next = chars.get(i + 1);
                if ctx == Context::Line {
                    out.push_str("<br>");
                } else if next.is_some_and(|&c| c != '\n' && c != '\r') {
                    out.push('\n');
                    let first = i + 1 + chars[i + 1..].iter().take_while(is_blank).count();
                    mark = marker(&chars, first);
                } else {
                    // An empty line would end the paragraph.
                    out.push_str("&#10;");
                }
            }
            '\r' => out.push_str("&#13;"),
            '_' if !(word(i.checked_sub(1)) && word(Some(i + 1))) => out.push_str("\\_"),
            c if SPECIAL.contains(&c) || mark == Some(i) => {
                out.push('\\');
                out.push(c);
            }
            c if (c as u32) < 0x20 && c != '\t' => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

/// The text that the escaper wrote as `md`: backslash escapes, `<br>` and the references it writes
/// (`&#10;`, `&#13;`, `&#32;`, `&#9;`) read back.
pub fn unescape(md: &str) -> String {
    let mut out = String::with_capacity(md.len());
    let mut rest = md;
    while let Some(c) = rest.chars().next() {
        if c == '\\' {
            if let Some(n) = rest[1..].chars().next().filter(char::is_ascii_punctuation) {
                out.push(n);
                rest = &rest[1 + n.len_utf8()..];
                continue;
            }
        }
        if let Some((from, to)) = [
            ("<br>", '\n'),
            ("&#10;", '\n'),
            ("&#13;", '\r'),
            ("&#32;", ' '),
            ("&#9;", '\t'),
        ]
        .iter()
        .find(|(from, _)| rest.starts_with(from))
        {
            out.push(*to);
            rest = &rest[from.len()..];
            continue;
        }
        out.push(c);
        rest = &rest[c.len_utf8()..];
    }
    out
}

/// Text of a paragraph or a list item: its spans escaped, the strong ones in `**`.
fn text(t: &Text) -> String {
    let last = t.0.len().saturating_sub(1);
    t.0.iter()
        .enumerate()
        .map(|(i, s)| match s {
            Span::Plain(p) => escape_in(p, Context::Flow, i == 0, i == last),
            Span::Strong(p) if p.is_empty() => String::new(),
            Span::Strong(p) => format!("**{}**", escape_in(p, Context::Flow, i == 0, i == last)),
        })
        .collect()
}

/// A cell's content: its text (strong when it is the best of its column, or in a total row) and its
/// note in parentheses.
fn cell(c: &Cell, total: bool) -> String {
    let mut s = if c.text.is_empty() {
        String::new()
    } else if c.best || total {
        format!("**{}**", escape(&c.text))
    } else {
        escape(&c.text)
    };
    if !c.note.is_empty() {
        let _ = write!(s, " ({})", escape(&c.note));
    }
    s
}

fn table_row(m: &mut String, cells: impl IntoIterator<Item = String>) {
    m.push('|');
    for c in cells {
        let _ = write!(m, " {c} |");
    }
    m.push('\n');
}

/// The delimiter row: the first column left aligned, the others right aligned (as the HTML's).
fn delimiter(m: &mut String, columns: usize) {
    m.push_str("|---|");
    for _ in 1..columns {
        m.push_str("---:|");
    }
    m.push('\n');
}

/// A table: its header rows made one (a Markdown table has one), each column's headers joined by ` / `
/// (`fault / disturbance`, `10 % / 50 %`), then its rows; every row as wide as the widest.
fn table(m: &mut String, t: &Table) {
    let width = t
        .header
        .iter()
        .map(|h| h.iter().map(|c| c.span.max(1)).sum::<usize>())
        .chain(t.rows.iter().map(|r| r.cells.len()))
        .max()
        .unwrap_or(0);
    if width == 0 {
        return;
    }
    let mut heads: Vec<Vec<String>> = vec![Vec::new(); width];
    for h in &t.header {
        let mut j = 0;
        for c in h {
            for _ in 0..c.span.max(1) {
                if j < width && !c.text.is_empty() {
                    heads[j].push(escape(&c.text));
                }
                j += 1;
            }
        }
    }
    table_row(m, heads.into_iter().map(|h| h.join(" / ")));
    delimiter(m, width);
    for Row { total, cells } in &t.rows {
        let mut v: Vec<String> = cells.iter().map(|c| cell(c, *total)).collect();
        v.resize(width, String::new());
        table_row(m, v);
    }
    m.push('\n');
}

fn figure(m: &mut String, f: &Figure) {
    match &f.file {
        Some(file) => {
            let plain = file
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-' | '/'));
            let target = if plain {
                file.clone()
            } else {
                let mut t = String::from("<");
                for c in file.chars() {
                    if matches!(c, '\\' | '<' | '>') {
                        t.push('\\');
                    }
                    t.push(c);
                }
                t.push('>');
                t
            };
            let _ = write!(m, "![{}]({target})\n\n", escape(&f.title));
        }
        None => {
            let _ = write!(m, "*{}: drawn in the HTML report.*\n\n", escape(&f.title));
        }
    }
}

/// The key of the tables' marks: the note in parentheses after each number, the best in bold.
fn marks_key(m: &mut String, k: &MarksKey) {
    let _ = write!(
        m,
        "{} In parentheses after a number: {}. **Bold**: {}.\n\n",
        escape_in(&k.lead, Context::Flow, true, false),
        escape_in(&k.note, Context::Flow, false, false),
        escape_in(&k.best, Context::Flow, false, false)
    );
}

fn section(m: &mut String, s: &Section, level: usize) {
    let _ = write!(m, "{} {}\n\n", "#".repeat(level.clamp(1, 6)), escape(&s.heading));
    for b in &s.blocks {
        block(m, b, level + 1);
    }
}

fn block(m: &mut String, b: &Block, level: usize) {
    match b {
        Block::Paragraph(p) => {
            let t = text(&p.text);
            if !t.is_empty() {
                let _ = write!(m, "{t}\n\n");
            }
        }
        Block::Section(s) => section(m, s, level),
        Block::Table(t) => table(m, t),
        Block::KeyValues(kv) => {
            table_row(m, [String::new(), String::new()]);
            delimiter(m, 2);
            for (k, v) in kv {
                table_row(m, [escape(k), escape(v)]);
            }
            m.push('\n');
        }
        Block::List(items) => {
            for i in items {
                let _ = writeln!(m, "- {}", text(i));
            }
            if !items.is_empty() {
                m.push('\n');
            }
        }
        Block::Figure(f) => figure(m, f),
        Block::MarksKey(k) => marks_key(m, k),
        Block::Collapsed { summary, blocks } => {
            let _ = write!(m, "**{}**\n\n", escape(summary));
            for b in blocks {
                block(m, b, level);
            }
        }
    }
}

/// The report as Markdown.
pub fn render(r: &Report) -> String {
    let mut m = format!("# {}\n\n", escape(&r.title));
    for b in &r.intro {
        block(&mut m, b, 2);
    }
    for s in &r.sections {
        section(&mut m, s, 2);
    }
    while m.ends_with("\n\n") {
        m.pop();
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The characters of `md` outside the escaper's own `<br>` and references, and not escaped
    /// with a backslash.
    fn bare(md: &str) -> Vec<char> {
        let mut rest = md.to_string();
        for r in ["<br>", "&#10;", "&#32;", "&#9;", "&#13;"] {
            rest = rest.replace(r, " ");
        }
        let mut out = Vec::new();
        let mut chars = rest.chars();
        while let Some(c) = chars.next() {
            if c == '\\' {
                chars.next();
            } else {
                out.push(c);
            }
        }
        out
    }

    const HOSTILE: [&str; 18] = [
        "a|b",
        "x\\y",
        "*bold* _it_ `code`",
        "<b>&amp;</b>",
        "two\nlines\r\nand a CR\r",
        "- item",
        "+ item",
        "12. item",
        "3) item",
        "  blanks\t",
        "# heading #",
        "~~strike~~ [link](x) ![img](y) $x$",
        "> quote",
        "a\n\nb\n- c\n  2. d\n===",
        "4.\n=\tx\r\n-\n+\ny",
        "\n",
        "",
        " ",
    ];

    /// `s` escaped in `ctx` reads back, holds no special character unescaped, no line break where
    /// it must hold one line, and no line of it starts a block.
    fn check(s: &str, ctx: Context) {
        let e = escape_in(s, ctx, true, true);
        assert_eq!(unescape(&e), s, "{s:?} → {e:?}");
        assert!(!e.contains('\r'), "{e:?}");
        assert!(ctx == Context::Flow || !e.contains('\n'), "{e:?}");
        for c in bare(&e) {
            assert!(!SPECIAL.contains(&c), "{s:?} → {e:?}: bare {c:?}");
        }
        for line in e.split('\n') {
            let t = line.trim_start_matches([' ', '\t']);
            let chars: Vec<char> = t.chars().collect();
            assert_eq!(marker(&chars, 0), None, "{s:?} → {e:?}: line {line:?}");
        }
        // The first line starts with no blank (later ones continue a paragraph, where blanks do not
        // start a code block).
        assert!(!e.starts_with([' ', '\t']), "{e:?}");
    }

    #[test]
    fn special_characters_are_escaped_and_read_back() {
        for s in HOSTILE {
            check(s, Context::Line);
            check(s, Context::Flow);
        }
        assert_eq!(escape("a|b"), "a\\|b");
        assert_eq!(escape("line\nbreak"), "line<br>break");
        assert_eq!(escape_in("line\nbreak", Context::Flow, true, true), "line\nbreak");
        assert_eq!(escape("- x"), "\\- x");
        assert_eq!(escape("p_error _x_"), "p_error \\_x\\_");
        assert_eq!(escape("24.1 and 10 % – 2.5"), "24.1 and 10 % – 2.5");
        assert_eq!(escape("1. x"), "1\\. x");
    }

    proptest::proptest! {
        #[test]
        fn any_text_reads_back(s in "[ -~\t\n\r\u{a0}-\u{ff}→—“”]{0,40}") {
            check(&s, Context::Line);
            check(&s, Context::Flow);
        }
    }
}
