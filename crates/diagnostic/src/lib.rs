//! Source locations and the compiler-style error format shared by the dyndiag file readers.
//!
//! The readers of information graphs (`dyndiag-graph`) and of plant files (`dyndiag-plant`) check a
//! whole file and report every problem at once, each as `file:line:col: error: subject: message`. Each
//! reader keeps its own diagnostic type (the graph's carries a kind, the plant's the key at fault); what
//! they share lives here:
//!
//! * [`Location`] — a 1-based line and column in a named file;
//! * [`LineIndex`] — maps byte offsets of a text (as parsers report them) to [`Location`]s;
//! * [`write_diagnostic`] — writes one problem in the common format;
//! * [`write_lines`] — writes a list of problems, one a line.
//!
//! Nothing here panics: offsets past the end of a text are clamped.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

use std::fmt;

/// A position in a source file: 1-based line and column (column counted in characters).
///
/// Displayed as `file:line:column`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Location {
    /// The file's name as the caller gave it (the graph readers use `<input>` for text without a file).
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
}

impl fmt::Display for Location {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.column)
    }
}

/// Maps byte offsets of a text to 1-based (line, column) positions.
///
/// Complexity: construction O(len), each lookup O(log lines) on a line of ASCII text (the column is
/// the byte distance from the line's start) and O(log lines + line length) on a line with other
/// characters — so a generated file with one very long ASCII line (10⁵ names in one array) is
/// located in O(items · log lines), not O(items · line length).
#[derive(Clone, Debug)]
pub struct LineIndex<'a> {
    file: &'a str,
    text: &'a str,
    line_starts: Vec<usize>,
    /// Whether each line is ASCII only.
    ascii: Vec<bool>,
}

impl<'a> LineIndex<'a> {
    /// Index `text`, whose file name is `file`.
    pub fn new(file: &'a str, text: &'a str) -> Self {
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        let ascii = line_starts
            .iter()
            .enumerate()
            .map(|(i, &start)| {
                let end = line_starts.get(i + 1).copied().unwrap_or(text.len());
                text.as_bytes()[start..end].is_ascii()
            })
            .collect();
        LineIndex {
            file,
            text,
            line_starts,
            ascii,
        }
    }

    /// The location of byte `offset` (clamped to the text; never panics). An offset inside a multi-byte
    /// character is placed just after that character.
    pub fn location(&self, offset: usize) -> Location {
        let offset = offset.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= offset).max(1);
        let start = self.line_starts[line - 1];
        if self.ascii[line - 1] {
            return Location {
                file: self.file.to_string(),
                line,
                column: offset - start + 1,
            };
        }
        let column = self
            .text
            .get(start..)
            .map(|rest| {
                rest.char_indices()
                    .take_while(|(i, _)| start + i < offset)
                    .count()
            })
            .unwrap_or(0)
            + 1;
        Location {
            file: self.file.to_string(),
            line,
            column,
        }
    }

    /// The file name.
    pub fn file(&self) -> &'a str {
        self.file
    }

    /// The indexed text.
    pub fn text(&self) -> &'a str {
        self.text
    }
}

/// Writes one problem as `file:line:col: error: subject: message`.
///
/// The location is left out when there is none (a file that cannot be read, a graph built in code), and
/// the subject (the item or key at fault) when it is empty (as for syntax errors).
pub fn write_diagnostic(
    f: &mut fmt::Formatter<'_>,
    location: Option<&Location>,
    subject: &str,
    message: &str,
) -> fmt::Result {
    if let Some(loc) = location {
        write!(f, "{loc}: ")?;
    }
    write!(f, "error: ")?;
    if !subject.is_empty() {
        write!(f, "{subject}: ")?;
    }
    write!(f, "{message}")
}

/// Writes `items` one a line, with no newline after the last (how a list of problems is displayed).
pub fn write_lines<T: fmt::Display>(
    f: &mut fmt::Formatter<'_>,
    items: impl IntoIterator<Item = T>,
) -> fmt::Result {
    for (i, item) in items.into_iter().enumerate() {
        if i > 0 {
            writeln!(f)?;
        }
        write!(f, "{item}")?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positions() {
        let text = "ab\ncdé\n\nx";
        let idx = LineIndex::new("f.toml", text);
        let lc = |o| {
            let l = idx.location(o);
            (l.line, l.column)
        };
        assert_eq!(lc(0), (1, 1));
        assert_eq!(lc(1), (1, 2));
        assert_eq!(lc(3), (2, 1));
        assert_eq!(lc(7), (2, 4)); // after the two-byte é: columns count characters
        assert_eq!(lc(9), (4, 1));
        assert_eq!(lc(1000).0, 4);
        assert_eq!(idx.location(3).file, "f.toml");
        assert_eq!((idx.file(), idx.text()), ("f.toml", text));
    }

    /// Every offset of texts mixing ASCII and other lines, long and short, is located as a plain
    /// count from the start of the text would locate it (the ASCII fast path included).
    #[test]
    fn locations_agree_with_a_plain_count() {
        let long = "x".repeat(5000);
        let texts = [
            format!("a = [\"{long}\"]\nb = \"é\"\r\n\nü{long}\n"),
            "ab\ncdé\n\nx".to_string(),
            "\n\n".to_string(),
            "ü".to_string(),
            String::new(),
        ];
        for text in &texts {
            let idx = LineIndex::new("t", text);
            for offset in (0..=text.len() + 2)
                .step_by(7)
                .chain(text.len().saturating_sub(3)..=text.len())
            {
                let o = offset.min(text.len());
                let before = &text.as_bytes()[..o];
                let line = 1 + before.iter().filter(|&&b| b == b'\n').count();
                let start = before.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
                let column = 1 + text[start..]
                    .char_indices()
                    .take_while(|(i, _)| start + i < o)
                    .count();
                let l = idx.location(offset);
                assert_eq!(
                    (l.line, l.column),
                    (line, column),
                    "offset {offset} of {:?}",
                    &text[..text.len().min(20)]
                );
            }
        }
    }

    #[test]
    fn empty_text() {
        let idx = LineIndex::new("e.toml", "");
        let l = idx.location(5);
        assert_eq!((l.line, l.column), (1, 1));
    }

    /// Displays a problem through [`write_diagnostic`].
    struct Problem(Option<Location>, &'static str, &'static str);

    impl fmt::Display for Problem {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            write_diagnostic(f, self.0.as_ref(), self.1, self.2)
        }
    }

    /// Displays a list through [`write_lines`].
    struct List(Vec<Problem>);

    impl fmt::Display for List {
        fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
            write_lines(f, &self.0)
        }
    }

    #[test]
    fn format() {
        let at = Location {
            file: "p.toml".into(),
            line: 3,
            column: 7,
        };
        assert_eq!(at.to_string(), "p.toml:3:7");
        let full = Problem(Some(at), "noise.sigma", "must not be negative");
        assert_eq!(
            full.to_string(),
            "p.toml:3:7: error: noise.sigma: must not be negative"
        );
        let bare = Problem(None, "", "cannot read x.toml");
        assert_eq!(bare.to_string(), "error: cannot read x.toml");
        assert_eq!(
            List(vec![full, bare]).to_string(),
            "p.toml:3:7: error: noise.sigma: must not be negative\nerror: cannot read x.toml"
        );
        assert_eq!(List(vec![]).to_string(), "");
    }
}
