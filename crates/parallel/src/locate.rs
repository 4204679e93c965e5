//! Where a value of a JSON document is: the byte offset of the value at a path such as
//! `chains[3].links[1].f[0]`, so that errors about a model file can name its line.
//!
//! A small scanner of its own (serde_json keeps no positions of values). It is run only on text that
//! serde_json has already parsed, but it never panics and never loops on any text: malformed input
//! gives `None`. Nesting is limited to [`MAX_DEPTH`] levels (serde_json's own limit is 128).

/// The deepest nesting followed.
pub const MAX_DEPTH: usize = 256;

/// One step of a path: an object's key or an array's index.
#[derive(Clone, Debug, PartialEq, Eq)]
enum Seg {
    Key(String),
    Index(usize),
}

/// `a.b[2][0].c` → `[Key a, Key b, Index 2, Index 0, Key c]`; `None` if it is not such a path.
fn parse_path(path: &str) -> Option<Vec<Seg>> {
    let mut out = Vec::new();
    let b = path.as_bytes();
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'[' => {
                let end = i + path[i..].find(']')?;
                out.push(Seg::Index(path[i + 1..end].parse().ok()?));
                i = end + 1;
            }
            b'.' if !out.is_empty() => i += 1,
            _ => {
                let end = path[i..].find(['.', '[']).map_or(path.len(), |e| i + e);
                if end == i {
                    return None;
                }
                out.push(Seg::Key(path[i..end].to_string()));
                i = end;
            }
        }
    }
    Some(out)
}

struct Scanner<'a> {
    b: &'a [u8],
    i: usize,
    path: Vec<Seg>,
    target: &'a [Seg],
}

impl Scanner<'_> {
    fn ws(&mut self) {
        while self.i < self.b.len() && matches!(self.b[self.i], b' ' | b'\t' | b'\n' | b'\r') {
            self.i += 1;
        }
    }

    fn peek(&self) -> Option<u8> {
        self.b.get(self.i).copied()
    }

    /// A string starting at `"`: its raw contents (escapes kept as written).
    fn string(&mut self) -> Option<String> {
        if self.peek()? != b'"' {
            return None;
        }
        self.i += 1;
        let start = self.i;
        loop {
            match self.peek()? {
                b'"' => break,
                b'\\' => self.i += 2,
                _ => self.i += 1,
            }
        }
        let s = std::str::from_utf8(self.b.get(start..self.i)?).ok()?.to_string();
        self.i += 1;
        Some(s)
    }

    /// Scan one value; `Ok(Some(offset))` as soon as the target's value starts.
    fn value(&mut self) -> Result<Option<usize>, ()> {
        self.ws();
        if self.path.as_slice() == self.target {
            return Ok(Some(self.i));
        }
        if self.path.len() > MAX_DEPTH {
            return Err(());
        }
        // Nothing below a path that is not a prefix of the target can match: still scanned, to
        // find where the value ends.
        match self.peek().ok_or(())? {
            b'{' => {
                self.i += 1;
                self.ws();
                if self.peek() == Some(b'}') {
                    self.i += 1;
                    return Ok(None);
                }
                loop {
                    self.ws();
                    let key = self.string().ok_or(())?;
                    self.ws();
                    if self.peek() != Some(b':') {
                        return Err(());
                    }
                    self.i += 1;
                    self.path.push(Seg::Key(key));
                    let found = self.value()?;
                    self.path.pop();
                    if found.is_some() {
                        return Ok(found);
                    }
                    self.ws();
                    match self.peek().ok_or(())? {
                        b',' => self.i += 1,
                        b'}' => {
                            self.i += 1;
                            return Ok(None);
                        }
                        _ => return Err(()),
                    }
                }
            }
            b'[' => {
                self.i += 1;
                self.ws();
                if self.peek() == Some(b']') {
                    self.i += 1;
                    return Ok(None);
                }
                let mut index = 0;
                loop {
                    self.path.push(Seg::Index(index));
                    let found = self.value()?;
                    self.path.pop();
                    if found.is_some() {
                        return Ok(found);
                    }
                    index += 1;
                    self.ws();
                    match self.peek().ok_or(())? {
                        b',' => self.i += 1,
                        b']' => {
                            self.i += 1;
                            return Ok(None);
                        }
                        _ => return Err(()),
                    }
                }
            }
            b'"' => self.string().map(|_| None).ok_or(()),
            _ => {
                let start = self.i;
                while self.i < self.b.len()
                    && !matches!(self.b[self.i], b',' | b'}' | b']' | b' ' | b'\t' | b'\n' | b'\r')
                {
                    self.i += 1;
                }
                if self.i == start { Err(()) } else { Ok(None) }
            }
        }
    }
}

/// The byte offset in `text` where the value at `path` starts (`chains[0].links[1].f`), or `None` if
/// there is no such value or the path or text cannot be read.
pub fn value_offset(text: &str, path: &str) -> Option<usize> {
    let target = parse_path(path)?;
    let mut s = Scanner {
        b: text.as_bytes(),
        i: 0,
        path: Vec::new(),
        target: &target,
    };
    s.value().ok().flatten()
}

/// The 1-based (line, column) of byte `offset` in `text` (column in characters).
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = text.get(..offset.min(text.len())).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths() {
        assert_eq!(
            parse_path("chains[3].links[1].f[0]"),
            Some(vec![
                Seg::Key("chains".into()),
                Seg::Index(3),
                Seg::Key("links".into()),
                Seg::Index(1),
                Seg::Key("f".into()),
                Seg::Index(0)
            ])
        );
        assert_eq!(parse_path("format"), Some(vec![Seg::Key("format".into())]));
        assert_eq!(parse_path(""), Some(vec![]));
        assert_eq!(parse_path("a[x]"), None);
        assert_eq!(parse_path("a[1"), None);
    }

    #[test]
    fn offsets() {
        let text = "{\n  \"a\": [1, {\"b\": \"x\"}],\n  \"c\": {}\n}";
        let at = |p: &str| value_offset(text, p).map(|o| &text[o..o + 1]);
        assert_eq!(at("a"), Some("["));
        assert_eq!(at("a[0]"), Some("1"));
        assert_eq!(at("a[1].b"), Some("\""));
        assert_eq!(at("c"), Some("{"));
        assert_eq!(at("a[2]"), None);
        assert_eq!(at("d"), None);
        assert_eq!(line_column(text, value_offset(text, "c").unwrap()), (3, 8));
        assert_eq!(value_offset("{\"a\": [1, 2", "a[5]"), None);
        assert_eq!(value_offset("", "a"), None);
    }
}
