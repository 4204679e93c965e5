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

impl Recording {
    /// Read a recording from CSV `text` (`file` names it in [`Recording::file`]): a header row naming
    /// the columns, then one row per instant; `time_column` and `column` name the columns of the times
    /// (seconds from the start of the run) and of the values. Fields may be quoted and are trimmed;
    /// blank lines are skipped. Every time and value must be a finite number and the times strictly
    /// increasing; at least one row, at most [`MAX_RECORDED_ROWS`]. Never panics.
    ///
    /// Complexity: linear in the text.
    pub fn from_csv(
        file: &str,
        text: &str,
        time_column: &str,
        column: &str,
        interpolation: Interpolation,
    ) -> Result<Recording, CsvError> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .flexible(false)
            .from_reader(text.as_bytes());
        let whole = |message: String| CsvError { line: 0, message };
        let at = |e: &csv::Error| e.position().map_or(0, |p| p.line());
        let headers = reader.headers().map_err(|e| CsvError {
            line: at(&e).max(1),
            message: format!("cannot read the header row: {e}"),
        })?;
        let names: Vec<String> = headers.iter().map(str::to_string).collect();
        if names.iter().all(String::is_empty) {
            return Err(CsvError {
                line: 1,
                message: "the first line must be a header naming the columns".into(),
            });
        }
        let find = |name: &str| {
            names.iter().position(|h| h == name).ok_or_else(|| CsvError {
                line: 1,
                message: format!(
                    "no column `{name}` in the header; the columns are {}",
                    names
                        .iter()
                        .map(|n| format!("`{n}`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })
        };
        let (ti, vi) = (find(time_column)?, find(column)?);
        let (mut times, mut values) = (Vec::new(), Vec::new());
        let mut previous: Option<(f64, u64)> = None;
        for record in reader.records() {
            let record = record.map_err(|e| CsvError {
                line: at(&e),
                message: format!("{e}"),
            })?;
            let line = record.position().map_or(0, |p| p.line());
            if times.len() == MAX_RECORDED_ROWS {
                return Err(CsvError {
                    line,
                    message: format!("more than {MAX_RECORDED_ROWS} rows"),
                });
            }
            let number = |i: usize, name: &str| -> Result<f64, CsvError> {
                let field = record.get(i).unwrap_or("");
                match field.parse::<f64>() {
                    Ok(x) if x.is_finite() => Ok(x),
                    _ => Err(CsvError {
                        line,
                        message: format!("column `{name}`: `{field}` is not a finite number"),
                    }),
                }
            };
            let t = number(ti, time_column)?;
            let v = number(vi, column)?;
            if let Some((before, before_line)) = previous
                && t <= before
            {
                return Err(CsvError {
                    line,
                    message: format!(
                        "column `{time_column}`: the time {t} is not after {before} (line {before_line}); the times must increase"
                    ),
                });
            }
            previous = Some((t, line));
            times.push(t);
            values.push(v);
        }
        if times.is_empty() {
            return Err(whole("no rows after the header".into()));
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

    /// The value at time `t`: before the first row the first value, after the last row the last
    /// value, between rows as [`Recording::interpolation`] says. O(log rows).
    pub fn value(&self, t: f64) -> f64 {
        let (ts, vs) = (&self.times, &self.values);
        // the rows at or before t
        let k = ts.partition_point(|&s| s <= t);
        if k == 0 {
            return vs[0];
        }
        if k == ts.len() || self.interpolation == Interpolation::Hold {
            return vs[k - 1];
        }
        let (t0, t1, v0, v1) = (ts[k - 1], ts[k], vs[k - 1], vs[k]);
        v0 + (v1 - v0) * ((t - t0) / (t1 - t0))
    }
}
