//! Inputs that are sequences rather than formulas: a pseudo-random binary sequence (PRBS) and a signal
//! recorded in a CSV file.
//!
//! Both are evaluated at any time t in O(1) (PRBS) or O(log N) (a recording of N rows), and both are the
//! same in every run of a campaign: a PRBS is a designed test input, a recording is what a vehicle's
//! controller did.

use std::sync::Arc;

/// The longest PRBS register: 20 bits (a period of 2²⁰ − 1 = 1 048 575 bits, 128 KiB stored).
pub const MAX_PRBS_ORDER: u32 = 20;

/// The shortest PRBS register: 2 bits (period 3).
pub const MIN_PRBS_ORDER: u32 = 2;

/// The register length when the file gives none: 11 bits (period 2047).
pub const DEFAULT_PRBS_ORDER: u64 = 11;

/// The most rows a recorded input may have: 10⁷ (as many as the samples of the longest run,
/// [`crate::limits::MAX_SAMPLES`]; 160 MB of times and values).
pub const MAX_RECORDED_ROWS: usize = 10_000_000;

/// The taps of a primitive polynomial of each degree 2..=20 (the exponents other than 0): the
/// feedback of a maximal-length linear feedback shift register (Xilinx XAPP 052, table 3). Tested: each
/// register runs through all 2ⁿ − 1 non-zero states.
const TAPS: [&[u32]; 19] = [
    &[2, 1],
    &[3, 2],
    &[4, 3],
    &[5, 3],
    &[6, 5],
    &[7, 6],
    &[8, 6, 5, 4],
    &[9, 5],
    &[10, 7],
    &[11, 9],
    &[12, 6, 4, 1],
    &[13, 4, 3, 1],
    &[14, 5, 3, 1],
    &[15, 14],
    &[16, 15, 13, 4],
    &[17, 14],
    &[18, 11],
    &[19, 6, 2, 1],
    &[20, 17],
];

/// One period of a maximal-length sequence (an m-sequence) of a register of `order` bits.
///
/// The register is a Fibonacci LFSR over GF(2) with a primitive feedback polynomial (Xilinx XAPP 052, table 3): each
/// step outputs its lowest bit, shifts right and enters the parity of the tapped bits at the top, so
/// that the output obeys a_{k+n} = Σ_taps a_{k+n−t} (mod 2). Its
/// period is 2^order − 1 bits, of which 2^(order−1) are ones (the m-sequence's balance). The start
/// state is `1 + seed mod (2^order − 1)` (never zero), so that the seed only rotates the sequence.
///
/// Complexity: O(2^order) time, 2^order bits of memory.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MSequence {
    order: u32,
    bits: Arc<[u64]>,
}

impl MSequence {
    /// The sequence of a register of `order` bits ([`MIN_PRBS_ORDER`]..=[`MAX_PRBS_ORDER`]) started
    /// from the state given by `seed`; `None` for an order outside that range.
    pub fn new(order: u32, seed: u64) -> Option<MSequence> {
        if !(MIN_PRBS_ORDER..=MAX_PRBS_ORDER).contains(&order) {
            return None;
        }
        let period = (1u64 << order) - 1;
        let mask = TAPS[(order - MIN_PRBS_ORDER) as usize]
            .iter()
            .fold(0u64, |m, &t| m | 1 << (order - t));
        let mut state = 1 + seed % period;
        let mut bits = vec![0u64; period.div_ceil(64) as usize];
        for i in 0..period as usize {
            if state & 1 == 1 {
                bits[i / 64] |= 1 << (i % 64);
            }
            let feedback = (state & mask).count_ones() as u64 & 1;
            state = (state >> 1) | feedback << (order - 1);
        }
        Some(MSequence {
            order,
            bits: bits.into(),
        })
    }

    /// The register's length in bits.
    pub fn order(&self) -> u32 {
        self.order
    }

    /// The period 2^order − 1, in bits.
    pub fn period(&self) -> u64 {
        (1u64 << self.order) - 1
    }

    /// Bit `i` of the periodic sequence (any `i`: taken modulo the period). O(1).
    pub fn bit(&self, i: u64) -> bool {
        let i = (i % self.period()) as usize;
        self.bits[i / 64] >> (i % 64) & 1 == 1
    }
}

/// How a recorded input is evaluated between its rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// The value of the last row at or before t (a zero-order hold, as a logged controller output).
    Hold,
    /// The straight line between the rows around t.
    Linear,
}

/// The names of [`Interpolation`] as written in `[input] interpolation = ...`.
pub const INTERPOLATIONS: &[&str] = &["hold", "linear"];

/// A signal recorded as rows (t, value) with strictly increasing times, read from a CSV file.
#[derive(Clone, Debug, PartialEq)]
pub struct Recording {
    /// The file as written in the plant file (for messages and reports).
    pub file: String,
    /// The column of the values.
    pub column: String,
    /// Between the rows.
    pub interpolation: Interpolation,
    times: Arc<[f64]>,
    values: Arc<[f64]>,
}

/// What is wrong with a CSV recording: the line (1-based, the header is line 1; 0 for the file as a
/// whole) and the message.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CsvError {
    /// The line of the CSV file at fault (0: the whole file).
    pub line: u64,
    /// What is wrong, naming the column and the value.
    pub message: String,
}

/// A column asked of [`read_csv`]: its name, whether it must be present, and whether its fields are
/// numbers or labels.
#[derive(Clone, Copy, Debug)]
pub struct ColumnSpec<'a> {
    /// The name in the header row.
    pub name: &'a str,
    /// A missing column is an error (else [`Column::Missing`]).
    pub required: bool,
    /// Fields are labels (any text), not numbers.
    pub labels: bool,
}

/// One column read by [`read_csv`].
#[derive(Clone, Debug, PartialEq)]
pub enum Column {
    /// Not in the header (and not required).
    Missing,
    /// Finite numbers, one per row.
    Numbers(Vec<f64>),
    /// Labels, one per row, as indices into the distinct labels in order of first appearance.
    Labels {
        /// The distinct labels.
        names: Vec<String>,
        /// Each row's label.
        ids: Vec<u32>,
    },
}

/// The columns asked of a CSV text and the line of each row (for later messages).
#[derive(Clone, Debug, PartialEq)]
pub struct CsvColumns {
    /// In the order asked.
    pub columns: Vec<Column>,
    /// The CSV line of each row (the header is line 1).
    pub lines: Vec<u64>,
}

/// Read the columns `specs` from CSV `text`: a header row naming the columns, then the rows; other
/// columns are ignored. Fields may be quoted (a quote opens the field) and are trimmed; empty lines
/// and lines of spaces are skipped; every row has as many fields as the header; a number must be
/// finite. Lines are counted from the text (`\n`, `\r\n` or `\r` endings alike). At most
/// [`MAX_RECORDED_ROWS`] rows. Never panics; the error names the line and the column.
///
/// Complexity: linear in the text; memory 8 bytes per row and column (4 for labels).
pub fn read_csv(text: &str, specs: &[ColumnSpec<'_>]) -> Result<CsvColumns, CsvError> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(text.as_bytes());
    // Lines from byte offsets (the csv crate's own line count is off for CRLF files and blank
    // lines): a line starts after `\n`, or after a `\r` not followed by `\n`.
    let bytes = text.as_bytes();
    let starts: Vec<usize> = std::iter::once(0)
        .chain((0..bytes.len()).filter_map(|i| match bytes[i] {
            b'\n' => Some(i + 1),
            b'\r' if bytes.get(i + 1) != Some(&b'\n') => Some(i + 1),
            _ => None,
        }))
        .collect();
    // (a record's reported start may sit on the line break before it: skip breaks first)
    let line_at = |byte: u64| {
        let mut b = byte as usize;
        while b < bytes.len() && (bytes[b] == b'\n' || bytes[b] == b'\r') {
            b += 1;
        }
        starts.partition_point(|&s| s <= b) as u64
    };
    let at = |e: &csv::Error| e.position().map_or(0, |p| line_at(p.byte()));
    let headers = reader.headers().map_err(|e| CsvError {
        line: at(&e).max(1),
        message: format!("cannot read the header row: {e}"),
    })?;
    let header_line = headers.position().map_or(1, |p| line_at(p.byte()));
    let names: Vec<String> = headers.iter().map(str::to_string).collect();
    if names.iter().all(String::is_empty) {
        return Err(CsvError {
            line: header_line,
            message: "the first line must be a header naming the columns".into(),
        });
    }
    let mut index = Vec::with_capacity(specs.len());
    for spec in specs {
        match names.iter().position(|h| h == spec.name) {
            Some(i) => index.push(Some(i)),
            None if !spec.required => index.push(None),
            None => {
                return Err(CsvError {
                    line: header_line,
                    message: format!(
                        "no column `{}` in the header; the columns are {}",
                        spec.name,
                        names
                            .iter()
                            .map(|n| format!("`{n}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                });
            }
        }
    }
    let mut columns: Vec<Column> = specs
        .iter()
        .zip(&index)
        .map(|(spec, i)| match (i, spec.labels) {
            (None, _) => Column::Missing,
            (Some(_), false) => Column::Numbers(Vec::new()),
            (Some(_), true) => Column::Labels {
                names: Vec::new(),
                ids: Vec::new(),
            },
        })
        .collect();
    let mut lines = Vec::new();
    for record in reader.records() {
        let record = record.map_err(|e| CsvError {
            line: at(&e),
            message: format!("{e}"),
        })?;
        let line = record.position().map_or(0, |p| line_at(p.byte()));
        if record.len() == 1 && record.get(0) == Some("") {
            continue; // a line of spaces
        }
        if record.len() != names.len() {
            return Err(CsvError {
                line,
                message: format!(
                    "{} fields, but the header has {} columns",
                    record.len(),
                    names.len()
                ),
            });
        }
        if lines.len() == MAX_RECORDED_ROWS {
            return Err(CsvError {
                line,
                message: format!("more than {MAX_RECORDED_ROWS} rows"),
            });
        }
        lines.push(line);
        for ((column, spec), i) in columns.iter_mut().zip(specs).zip(&index) {
            let Some(i) = *i else { continue };
            let field = record.get(i).unwrap_or("");
            match column {
                Column::Missing => {}
                Column::Numbers(v) => match field.parse::<f64>() {
                    Ok(x) if x.is_finite() => v.push(x),
                    _ => {
                        return Err(CsvError {
                            line,
                            message: format!("column `{}`: `{field}` is not a finite number", spec.name),
                        });
                    }
                },
                Column::Labels { names, ids } => {
                    let id = match names.iter().position(|n| n == field) {
                        Some(id) => id,
                        None => {
                            names.push(field.to_string());
                            names.len() - 1
                        }
                    };
                    ids.push(id as u32);
                }
            }
        }
    }
    Ok(CsvColumns { columns, lines })
}

impl Recording {
    /// Read a recording from CSV `text` (`file` names it in [`Recording::file`]) with [`read_csv`]:
    /// `time_column` and `column` name the columns of the times (seconds from the start of the run)
    /// and of the values. The times must be strictly increasing; at least one row. Never panics.
    ///
    /// Complexity: linear in the text.
    pub fn from_csv(
        file: &str,
        text: &str,
        time_column: &str,
        column: &str,
        interpolation: Interpolation,
    ) -> Result<Recording, CsvError> {
        let spec = |name| ColumnSpec {
            name,
            required: true,
            labels: false,
        };
        let read = read_csv(text, &[spec(time_column), spec(column)])?;
        let mut it = read.columns.into_iter();
        let (Some(Column::Numbers(times)), Some(Column::Numbers(values))) = (it.next(), it.next()) else {
            return Err(CsvError {
                line: 0,
                message: "the columns could not be read".into(),
            });
        };
        if let Some(k) = (1..times.len()).find(|&k| times[k] <= times[k - 1]) {
            return Err(CsvError {
                line: read.lines[k],
                message: format!(
                    "column `{time_column}`: the time {} is not after {} (line {}); the times must increase",
                    times[k],
                    times[k - 1],
                    read.lines[k - 1]
                ),
            });
        }
        if times.is_empty() {
            return Err(CsvError {
                line: 0,
                message: "no rows after the header".into(),
            });
        }
        Ok(Recording {
            file: file.to_string(),
            column: column.to_string(),
            interpolation,
            times: times.into(),
            values: values.into(),
        })
    }

    /// The instants of the rows.
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The values of the rows.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Whether the rows cover every sample of a run on the grid `sim`: the first at or before 0, the
    /// last at or after the last sample's instant (within 10⁻⁹ of the sample time); the error says
    /// what the recording and the run span.
    pub fn covers(&self, sim: &crate::Simulation) -> Result<(), String> {
        let (first, last) = (self.times[0], self.times[self.times.len() - 1]);
        let end = (sim.samples() - 1) as f64 * sim.sample_time;
        let slack = 1e-9 * sim.sample_time;
        if first > slack || last < end - slack {
            return Err(format!(
                "the recording covers {} s to {} s, the simulation 0 s to {} s; the recording must cover the whole run",
                crate::diagnostic::num(first),
                crate::diagnostic::num(last),
                crate::diagnostic::num(end)
            ));
        }
        Ok(())
    }

    /// The value at time `t`: before the first row the first value, after the last row the last
    /// value, between rows as [`Recording::interpolation`] says (an instant within 10⁻¹², relative,
    /// below a row's time counts as at it). O(log rows).
    pub fn value(&self, t: f64) -> f64 {
        let (ts, vs) = (&self.times, &self.values);
        // the rows at or before t, an instant within 10⁻¹² (relative) below a row's time counting
        // as at it: t = k·h rounds just below the decimal times a file holds (11 · 0.03 =
        // 0.32999999999999996 for a row at 0.33)
        let tt = t + 1e-12 * t.abs();
        let k = ts.partition_point(|&s| s <= tt);
        if k == 0 {
            return vs[0];
        }
        if k == ts.len() || self.interpolation == Interpolation::Hold {
            return vs[k - 1];
        }
        let (t0, t1, v0, v1) = (ts[k - 1], ts[k], vs[k - 1], vs[k]);
        v0 + (v1 - v0) * ((t - t0).max(0.0) / (t1 - t0))
    }
}
