//! Walking a parsed TOML document with spans, collecting every problem with its key path and location.

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::diagnostic::{Diagnostic, LineIndex};
use crate::expr::suggest;

pub(crate) type Val<'i> = Spanned<DeValue<'i>>;

/// The reading context: the source text's line index and the problems found so far.
pub(crate) struct Cx<'t> {
    pub(crate) idx: LineIndex<'t>,
    pub(crate) diags: Vec<Diagnostic>,
}

/// A table of the document with its key path and the byte offset it starts at.
#[derive(Clone, Copy)]
pub(crate) struct Tbl<'a, 'i> {
    pub(crate) table: &'a DeTable<'i>,
    pub(crate) at: usize,
    pub(crate) key: &'a str,
}

/// A key path: `parent.name` (`name` quoted when it is not a bare TOML key), or `name` at the top.
pub(crate) fn join(parent: &str, name: &str) -> String {
    let bare = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    let name = if bare {
        name.to_string()
    } else {
        format!("{name:?}")
    };
    if parent.is_empty() {
        name
    } else {
        format!("{parent}.{name}")
    }
}

/// A key path with an index: `parent[i]`.
pub(crate) fn index(parent: &str, i: usize) -> String {
    format!("{parent}[{i}]")
}

/// How a TOML value's type is named in error messages ("a string", "an integer", …).
pub fn type_name(v: &DeValue<'_>) -> &'static str {
    match v {
        DeValue::String(_) => "a string",
        DeValue::Integer(_) => "an integer",
        DeValue::Float(_) => "a float",
        DeValue::Boolean(_) => "a boolean",
        DeValue::Datetime(_) => "a date-time",
        DeValue::Array(_) => "an array",
        DeValue::Table(_) => "a table",
    }
}

impl<'t> Cx<'t> {
    pub(crate) fn new(idx: LineIndex<'t>) -> Self {
        Cx {
            idx,
            diags: Vec::new(),
        }
    }

    /// Report a problem at byte offset `at`.
    pub(crate) fn error(&mut self, at: usize, key: impl Into<String>, message: impl Into<String>) {
        self.diags.push(Diagnostic {
            location: Some(self.idx.location(at)),
            key: key.into(),
            message: message.into(),
        });
    }

    /// The source text of a value (empty when the span does not fall on character boundaries).
    pub(crate) fn source_of(&self, v: &Val<'_>) -> &'t str {
        self.idx.text().get(v.span()).unwrap_or("")
    }

    fn wrong_type(&mut self, v: &Val<'_>, key: &str, expected: &str) {
        let found = type_name(v.get_ref());
        self.error(v.span().start, key, format!("expected {expected}, found {found}"));
    }

    /// `v` as a table whose keys are among `allowed`; every other key is reported (with a suggestion).
    pub(crate) fn table<'a, 'i>(
        &mut self,
        v: &'a Val<'i>,
        key: &'a str,
        allowed: &[&str],
    ) -> Option<Tbl<'a, 'i>> {
        let tbl = self.any_table(v, key)?;
        self.check_keys(tbl, allowed, "");
        Some(tbl)
    }

    /// `v` as a table, its keys not checked yet (a table whose allowed keys depend on its `kind`:
    /// the caller checks them once the kind is known).
    pub(crate) fn any_table<'a, 'i>(&mut self, v: &'a Val<'i>, key: &'a str) -> Option<Tbl<'a, 'i>> {
        match v.get_ref() {
            DeValue::Table(t) => Some(Tbl {
                table: t,
                at: v.span().start,
                key,
            }),
            _ => {
                self.wrong_type(v, key, "a table");
                None
            }
        }
    }

    /// Report every key of `t` not in `allowed`; `context` explains (e.g. `for kind = "sine"`).
    pub(crate) fn check_keys(&mut self, t: Tbl<'_, '_>, allowed: &[&str], context: &str) {
        let mut unknown: Vec<(usize, String)> = t
            .table
            .keys()
            .filter(|k| !allowed.contains(&k.get_ref().as_ref()))
            .map(|k| (k.span().start, k.get_ref().to_string()))
            .collect();
        unknown.sort();
        for (at, name) in unknown {
            let mut msg = format!("unknown key `{name}`");
            if !context.is_empty() {
                msg.push(' ');
                msg.push_str(context);
            }
            if allowed.is_empty() {
                msg.push_str("; this table takes no keys");
            } else {
                msg.push_str(&format!("; the keys here are {}", allowed.join(", ")));
            }
            if let Some(s) = suggest(&name, allowed.iter().copied()) {
                msg.push_str(&format!(" (did you mean `{s}`?)"));
            }
            self.error(at, join(t.key, &name), msg);
        }
    }

    /// A key's value, or a "missing key" error at the table.
    pub(crate) fn required<'a, 'i>(&mut self, t: Tbl<'a, 'i>, name: &str) -> Option<&'a Val<'i>> {
        let v = t.table.get(name);
        if v.is_none() {
            let what = if t.key.is_empty() {
                "at the top of the file".to_string()
            } else {
                format!("in {}", t.key)
            };
            self.error(t.at, join(t.key, name), format!("missing key `{name}` {what}"));
        }
        v
    }

    /// A number (TOML integer or float), finite.
    pub(crate) fn number(&mut self, v: &Val<'_>, key: &str) -> Option<f64> {
        let x = match v.get_ref() {
            DeValue::Integer(i) => match i64::from_str_radix(i.as_str(), i.radix()) {
                Ok(x) => x as f64,
                Err(_) => {
                    self.error(v.span().start, key, "the integer is out of range");
                    return None;
                }
            },
            DeValue::Float(f) => match f.as_str().parse::<f64>() {
                Ok(x) => x,
                Err(_) => {
                    self.error(v.span().start, key, "malformed number");
                    return None;
                }
            },
            _ => {
                self.wrong_type(v, key, "a number");
                return None;
            }
        };
        if !x.is_finite() {
            self.error(v.span().start, key, format!("the number must be finite, not {x}"));
            return None;
        }
        Some(x)
    }

    /// A string.
    pub(crate) fn string<'a>(&mut self, v: &'a Val<'_>, key: &str) -> Option<&'a str> {
        match v.get_ref() {
            DeValue::String(s) => Some(s.as_ref()),
            _ => {
                self.wrong_type(v, key, "a string");
                None
            }
        }
    }

    /// A boolean.
    pub(crate) fn boolean(&mut self, v: &Val<'_>, key: &str) -> Option<bool> {
        match v.get_ref() {
            DeValue::Boolean(b) => Some(*b),
            _ => {
                self.wrong_type(v, key, "a boolean (true or false)");
                None
            }
        }
    }

    /// An array.
    pub(crate) fn array<'a, 'i>(&mut self, v: &'a Val<'i>, key: &str) -> Option<&'a [Val<'i>]> {
        match v.get_ref() {
            DeValue::Array(a) => Some(a),
            _ => {
                self.wrong_type(v, key, "an array");
                None
            }
        }
    }

    /// An array of numbers, each with its byte offset.
    pub(crate) fn numbers(&mut self, v: &Val<'_>, key: &str) -> Option<Vec<(f64, usize)>> {
        let items = self.array(v, key)?;
        let mut out = Vec::with_capacity(items.len());
        let mut ok = true;
        for (i, item) in items.iter().enumerate() {
            match self.number(item, &index(key, i)) {
                Some(x) => out.push((x, item.span().start)),
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    /// A string that is one of `choices` (the error, about an unknown `what`, lists them).
    pub(crate) fn choice(&mut self, v: &Val<'_>, key: &str, what: &str, choices: &[&str]) -> Option<usize> {
        let s = self.string(v, key)?;
        match choices.iter().position(|c| *c == s) {
            Some(i) => Some(i),
            None => {
                let list = choices
                    .iter()
                    .map(|c| format!("\"{c}\""))
                    .collect::<Vec<_>>()
                    .join(", ");
                let mut msg = format!("unknown {what} \"{s}\"; the known {what}s are {list}");
                if let Some(sug) = suggest(s, choices.iter().copied()) {
                    msg.push_str(&format!(" (did you mean \"{sug}\"?)"));
                }
                self.error(v.span().start, key, msg);
                None
            }
        }
    }
}

/// The entries of a table in file order.
pub(crate) fn entries_in_order<'a, 'i>(
    t: &'a DeTable<'i>,
) -> Vec<(&'a Spanned<std::borrow::Cow<'i, str>>, &'a Val<'i>)> {
    let mut e: Vec<_> = t.iter().collect();
    e.sort_by_key(|(k, _)| k.span().start);
    e
}
