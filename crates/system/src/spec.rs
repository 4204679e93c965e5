//! The whole-system description (`system.toml`): the levels of a system and their models.
//!
//! Read by walking the TOML document with its spans, so that every problem is reported at once with
//! the line, column and key path of the key at fault (`computing.live.transport`, `units[0].runs`).
//! [`crate::run::check_system`] then checks what depends on the files it names, before anything runs.

use std::collections::BTreeMap;
use std::fmt;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// A problem in a system file, with where it is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SystemError {
    /// The file.
    pub file: String,
    /// 1-based line (1 when unknown).
    pub line: usize,
    /// 1-based column, in characters (1 when unknown).
    pub column: usize,
    /// The key at fault (`computing.graph`, `units[0].host`); empty for TOML syntax errors.
    pub key: String,
    /// What is wrong (may continue on further lines: the problems of a file it names).
    pub message: String,
}

impl SystemError {
    /// A problem of `key` at byte `offset` of the file `file` whose text is `text`.
    pub(crate) fn at(file: &str, text: &str, offset: usize, key: &str, message: impl Into<String>) -> Self {
        let (line, column) = position(text, offset);
        SystemError {
            file: file.to_string(),
            line,
            column,
            key: key.to_string(),
            message: message.into(),
        }
    }
}

impl fmt::Display for SystemError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}: error: ", self.file, self.line, self.column)?;
        if !self.key.is_empty() {
            write!(f, "{}: ", self.key)?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for SystemError {}

/// Every problem found in a system file (and the files it names), in file order; never empty when
/// returned as an error.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SystemErrors(pub Vec<SystemError>);

impl SystemErrors {
    /// The problems.
    pub fn iter(&self) -> std::slice::Iter<'_, SystemError> {
        self.0.iter()
    }

    /// The first problem reported for exactly this key, if any.
    pub fn for_key(&self, key: &str) -> Option<&SystemError> {
        self.0.iter().find(|e| e.key == key)
    }
}

impl fmt::Display for SystemErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{e}")?;
        }
        Ok(())
    }
}

impl std::error::Error for SystemErrors {}

impl From<SystemError> for SystemErrors {
    fn from(e: SystemError) -> Self {
        SystemErrors(vec![e])
    }
}

/// The defaults of a system file's keys, where they are the command line's and where not.
///
/// A system file that leaves a key out gets what the command doing that level alone would use,
/// except where a whole-system run needs otherwise: fewer campaign runs (the report comes in
/// seconds) and the in-process transport (no processes, no ports). `docs/system.md` and
/// `dyndiag run --help` say the same.
pub mod defaults {
    /// `units[i].runs`: 100 Monte Carlo runs per cell, half of `dyndiag evaluate --runs` (200,
    /// [`dyndiag_campaign::CampaignOptions`]'s default): a system run does every other level too, and the campaigns are
    /// most of its time, so its report comes in seconds; a unit that needs more says so.
    pub const RUNS: usize = 100;

    /// `computing.live.transport`: `inproc`, one thread per module, where `dyndiag live` runs the
    /// system as deployed (`udp`, one process per module): a system run then needs no processes or
    /// ports, and runs where sockets cannot be opened (a sandbox, CI).
    pub const TRANSPORT: &str = "inproc";

    /// `computing.live.periods`: those of `dyndiag live --periods` (200,
    /// [`dyndiag_live::live::LiveConfig`]'s default).
    pub fn periods() -> u64 {
        dyndiag_live::live::LiveConfig::default().periods
    }

    /// `computing.live.jitter_us`: that of `dyndiag live --jitter-us` (200 µs,
    /// [`dyndiag_live::live::LiveConfig`]'s default).
    pub fn jitter_us() -> u64 {
        dyndiag_live::live::LiveConfig::default().jitter_us
    }
}

/// The live run of the computing level.
#[derive(Clone, Debug, PartialEq)]
pub struct LiveSpec {
    /// `inproc` or `udp` (default [`defaults::TRANSPORT`]).
    pub transport: String,
    /// Periods (default [`defaults::periods`]).
    pub periods: u64,
    /// Largest random delay before a send, µs (default [`defaults::jitter_us`]).
    pub jitter_us: u64,
    /// Faults to inject (`dyndiag live --inject` syntax).
    pub inject: Vec<String>,
}

/// The distributed computing level.
#[derive(Clone, Debug, PartialEq)]
pub struct ComputingSpec {
    /// The information graph file, relative to the system file.
    pub graph: Spanned<String>,
    /// Link state dimension d.
    pub link_dim: usize,
    /// Bits per test word.
    pub word_bits: usize,
    /// Seed of links and tests.
    pub seed: u64,
    /// The live run (optional).
    pub live: Option<LiveSpec>,
}

/// A dynamic unit.
#[derive(Clone, Debug, PartialEq)]
pub struct UnitSpec {
    /// The plant file, relative to the system file.
    pub plant: Spanned<String>,
    /// The module of the graph that hosts the unit.
    pub host: Spanned<String>,
    /// Monte Carlo runs per cell (default [`defaults::RUNS`]).
    pub runs: usize,
    /// Master seed of the campaign.
    pub seed: u64,
}

/// A whole system.
#[derive(Clone, Debug, PartialEq)]
pub struct SystemSpec {
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// The computing level.
    pub computing: ComputingSpec,
    /// The dynamic units.
    pub units: Vec<UnitSpec>,
    /// Where every key given is written: key path → byte offset (of the key's value; of a table's
    /// header for a table).
    pub at: BTreeMap<String, usize>,
}

/// Line of byte `offset` in `text` (1-based).
pub fn line_of(text: &str, offset: usize) -> usize {
    text.get(..offset.min(text.len()))
        .map_or(1, |t| t.matches('\n').count() + 1)
}

/// (line, column) of byte `offset` in `text`, 1-based, the column in characters.
pub fn position(text: &str, offset: usize) -> (usize, usize) {
    let before = text.get(..offset.min(text.len())).unwrap_or(text);
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

type Val<'i> = Spanned<DeValue<'i>>;

/// Reading context: the text and the problems found so far.
pub(crate) struct Cx<'t> {
    file: &'t str,
    text: &'t str,
    pub(crate) errors: Vec<SystemError>,
    at: BTreeMap<String, usize>,
}

impl<'t> Cx<'t> {
    pub(crate) fn new(file: &'t str, text: &'t str) -> Self {
        Cx {
            file,
            text,
            errors: Vec::new(),
            at: BTreeMap::new(),
        }
    }

    /// A problem at byte `offset`.
    pub(crate) fn error_at(&self, offset: usize, key: &str, message: impl Into<String>) -> SystemError {
        SystemError::at(self.file, self.text, offset, key, message)
    }

    fn error(&mut self, offset: usize, key: &str, message: impl Into<String>) {
        let e = self.error_at(offset, key, message);
        self.errors.push(e);
    }

    fn type_error(&mut self, v: &Val<'_>, key: &str, expected: &str) {
        let found = dyndiag_plant::toml_type_name(v.get_ref());
        self.error(v.span().start, key, format!("expected {expected}, found {found}"));
    }

    /// Check the keys of a table; unknown ones are errors naming the keys allowed.
    fn keys(&mut self, t: &DeTable<'_>, path: &str, allowed: &[&str]) {
        let mut unknown: Vec<_> = t
            .keys()
            .filter(|k| !allowed.contains(&k.get_ref().as_ref()))
            .map(|k| (k.span().start, k.get_ref().to_string()))
            .collect();
        unknown.sort();
        for (at, name) in unknown {
            let where_ = if path.is_empty() {
                "at the top of the file".to_string()
            } else {
                format!("in {path}")
            };
            self.error(
                at,
                &join(path, &name),
                format!(
                    "unknown key `{name}` {where_}; the keys here are {}",
                    allowed.join(", ")
                ),
            );
        }
    }

    fn note(&mut self, key: &str, v: &Val<'_>) {
        self.at.insert(key.to_string(), v.span().start);
    }

    fn string(&mut self, t: &DeTable<'_>, path: &str, name: &str) -> Option<Spanned<String>> {
        let key = join(path, name);
        let v = t.get(name)?;
        self.note(&key, v);
        match v.get_ref() {
            DeValue::String(s) => Some(Spanned::new(v.span(), s.to_string())),
            _ => {
                self.type_error(v, &key, "a string");
                None
            }
        }
    }

    /// An integer in `lo..=hi` (`what` says what the limit is when exceeded).
    fn integer(
        &mut self,
        t: &DeTable<'_>,
        path: &str,
        name: &str,
        lo: u64,
        hi: u64,
        what: &str,
    ) -> Option<u64> {
        let key = join(path, name);
        let v = t.get(name)?;
        self.note(&key, v);
        let DeValue::Integer(i) = v.get_ref() else {
            self.type_error(v, &key, "an integer");
            return None;
        };
        let Ok(x) = i128::from_str_radix(i.as_str(), i.radix()) else {
            self.error(v.span().start, &key, "the integer is out of range");
            return None;
        };
        if x < i128::from(lo) {
            self.error(v.span().start, &key, format!("{x}: must be at least {lo}"));
            return None;
        }
        if x > i128::from(hi) {
            self.error(v.span().start, &key, format!("{x}: {what}"));
            return None;
        }
        Some(x as u64)
    }

    fn table<'a, 'i>(&mut self, v: &'a Val<'i>, key: &str) -> Option<&'a DeTable<'i>> {
        self.note(key, v);
        match v.get_ref() {
            DeValue::Table(t) => Some(t),
            _ => {
                self.type_error(v, key, "a table");
                None
            }
        }
    }

    fn missing(&mut self, at: usize, path: &str, name: &str) {
        let where_ = if path.is_empty() {
            "at the top of the file".to_string()
        } else {
            format!("in {path}")
        };
        self.error(at, &join(path, name), format!("missing key `{name}` {where_}"));
    }
}

fn join(path: &str, name: &str) -> String {
    if path.is_empty() {
        name.to_string()
    } else {
        format!("{path}.{name}")
    }
}

/// The largest value of an unsigned TOML integer (TOML integers are 64-bit signed).
const I64_MAX: u64 = i64::MAX as u64;

impl SystemSpec {
    /// Read a system description, checking every key (types, allowed keys, ranges that do not depend
    /// on other files); every problem is reported, in file order, with its line, column and key path.
    /// TOML syntax errors are reported alone. Never panics.
    pub fn parse(file: &str, text: &str) -> Result<Self, SystemErrors> {
        let mut cx = Cx::new(file, text);
        let (root, syntax) = DeTable::parse_recoverable(text);
        if !syntax.is_empty() {
            let mut errors: Vec<SystemError> = syntax
                .iter()
                .map(|e| {
                    cx.error_at(
                        e.span().map_or(0, |s| s.start),
                        "",
                        format!("TOML syntax: {}", e.message().trim().replace('\n', "; ")),
                    )
                })
                .collect();
            errors.sort_by_key(|e| (e.line, e.column));
            return Err(SystemErrors(errors));
        }
        let top = root.get_ref();
        cx.keys(top, "", &["name", "description", "computing", "units"]);
        let name = match cx.string(top, "", "name") {
            Some(n) if n.get_ref().trim().is_empty() => {
                cx.error(n.span().start, "name", "must not be empty");
                None
            }
            Some(n) => Some(n.into_inner()),
            None => {
                if top.get("name").is_none() {
                    cx.missing(0, "", "name");
                }
                None
            }
        };
        let description = if top.contains_key("description") {
            cx.string(top, "", "description").map(Spanned::into_inner)
        } else {
            Some(String::new())
        };
        let computing = match top.get("computing") {
            Some(v) => cx
                .table(v, "computing")
                .and_then(|t| read_computing(&mut cx, t, v.span().start)),
            None => {
                cx.missing(0, "", "computing");
                None
            }
        };
        let units = match top.get("units") {
            None => Some(Vec::new()),
            Some(v) => {
                cx.note("units", v);
                match v.get_ref() {
                    DeValue::Array(items) => {
                        let mut out = Vec::new();
                        let mut ok = true;
                        for (i, item) in items.iter().enumerate() {
                            let key = format!("units[{i}]");
                            match cx
                                .table(item, &key)
                                .and_then(|t| read_unit(&mut cx, t, &key, item.span().start))
                            {
                                Some(u) => out.push(u),
                                None => ok = false,
                            }
                        }
                        ok.then_some(out)
                    }
                    _ => {
                        cx.type_error(v, "units", "an array of tables ([[units]])");
                        None
                    }
                }
            }
        };
        match (name, description, computing, units) {
            (Some(name), Some(description), Some(computing), Some(units)) if cx.errors.is_empty() => {
                Ok(SystemSpec {
                    name,
                    description,
                    computing,
                    units,
                    at: cx.at,
                })
            }
            _ => {
                let mut errors = cx.errors;
                if errors.is_empty() {
                    errors.push(SystemError {
                        file: file.to_string(),
                        line: 1,
                        column: 1,
                        key: String::new(),
                        message: "the file does not describe a system".into(),
                    });
                }
                errors.sort_by_key(|e| (e.line, e.column));
                Err(SystemErrors(errors))
            }
        }
    }

    /// The byte offset of a key (its value), or of the nearest enclosing key given; 0 if none.
    pub fn offset_of(&self, key: &str) -> usize {
        let mut k = key;
        loop {
            if let Some(&at) = self.at.get(k) {
                return at;
            }
            match k.rfind(['.', '[']) {
                Some(i) => k = &k[..i],
                None => return 0,
            }
        }
    }
}

fn read_computing(cx: &mut Cx<'_>, t: &DeTable<'_>, at: usize) -> Option<ComputingSpec> {
    let path = "computing";
    cx.keys(t, path, &["graph", "link_dim", "word_bits", "seed", "live"]);
    let graph = cx.string(t, path, "graph");
    if t.get("graph").is_none() {
        cx.missing(at, path, "graph");
    }
    let dims_limit = "more than the limit of 64 (need 1 <= word_bits <= link_dim <= 64)";
    let link_dim = if t.contains_key("link_dim") {
        cx.integer(t, path, "link_dim", 1, 64, dims_limit)
    } else {
        Some(1)
    };
    let word_bits = if t.contains_key("word_bits") {
        cx.integer(t, path, "word_bits", 1, 64, dims_limit)
    } else {
        Some(1)
    };
    let seed = if t.contains_key("seed") {
        cx.integer(t, path, "seed", 0, I64_MAX, "out of range")
    } else {
        Some(1)
    };
    let live = match t.get("live") {
        None => Some(None),
        Some(v) => cx
            .table(v, "computing.live")
            .and_then(|lt| read_live(cx, lt))
            .map(Some),
    };
    Some(ComputingSpec {
        graph: graph?,
        link_dim: link_dim? as usize,
        word_bits: word_bits? as usize,
        seed: seed?,
        live: live?,
    })
}

fn read_live(cx: &mut Cx<'_>, t: &DeTable<'_>) -> Option<LiveSpec> {
    let path = "computing.live";
    cx.keys(t, path, &["transport", "periods", "jitter_us", "inject"]);
    let transport = match cx.string(t, path, "transport") {
        Some(s) if ["inproc", "udp"].contains(&s.get_ref().as_str()) => Some(s.into_inner()),
        Some(s) => {
            cx.error(
                s.span().start,
                "computing.live.transport",
                format!("{:?}: expected \"inproc\" or \"udp\"", s.get_ref()),
            );
            None
        }
        None if t.contains_key("transport") => None,
        None => Some(defaults::TRANSPORT.to_string()),
    };
    let max = dyndiag_live::live::MAX_PERIODS;
    let periods = if t.contains_key("periods") {
        cx.integer(
            t,
            path,
            "periods",
            1,
            max,
            &format!("more than the limit of {max} periods (docs/runtime.md)"),
        )
    } else {
        Some(defaults::periods())
    };
    let jitter_us = if t.contains_key("jitter_us") {
        let max = dyndiag_live::live::MAX_JITTER_US;
        cx.integer(
            t,
            path,
            "jitter_us",
            0,
            max,
            &format!("more than the limit of {max} µs (docs/runtime.md)"),
        )
    } else {
        Some(defaults::jitter_us())
    };
    let inject = match t.get("inject") {
        None => Some(Vec::new()),
        Some(v) => {
            cx.note("computing.live.inject", v);
            match v.get_ref() {
                DeValue::Array(items) => {
                    let mut out = Vec::new();
                    let mut ok = true;
                    for (i, item) in items.iter().enumerate() {
                        let key = format!("computing.live.inject[{i}]");
                        cx.note(&key, item);
                        match item.get_ref() {
                            DeValue::String(s) => out.push(s.to_string()),
                            _ => {
                                cx.type_error(item, &key, "a string (a fault spec)");
                                ok = false;
                            }
                        }
                    }
                    ok.then_some(out)
                }
                _ => {
                    cx.type_error(v, "computing.live.inject", "an array of fault specs");
                    None
                }
            }
        }
    };
    Some(LiveSpec {
        transport: transport?,
        periods: periods?,
        jitter_us: jitter_us?,
        inject: inject?,
    })
}

fn read_unit(cx: &mut Cx<'_>, t: &DeTable<'_>, path: &str, at: usize) -> Option<UnitSpec> {
    cx.keys(t, path, &["plant", "host", "runs", "seed"]);
    let plant = cx.string(t, path, "plant");
    if t.get("plant").is_none() {
        cx.missing(at, path, "plant");
    }
    let host = cx.string(t, path, "host");
    if t.get("host").is_none() {
        cx.missing(at, path, "host");
    }
    let max = dyndiag_campaign::MAX_RUNS as u64;
    let runs = if t.contains_key("runs") {
        cx.integer(
            t,
            path,
            "runs",
            1,
            max,
            &format!("more than the limit of {max} runs per cell (docs/evaluation.md)"),
        )
    } else {
        Some(defaults::RUNS as u64)
    };
    let seed = if t.contains_key("seed") {
        cx.integer(t, path, "seed", 0, I64_MAX, "out of range")
    } else {
        Some(1)
    };
    Some(UnitSpec {
        plant: plant?,
        host: host?,
        runs: runs? as usize,
        seed: seed?,
    })
}
