//! Banks run offline on logged data: a CSV log of the inputs and the measured outputs (and, when it
//! is known, the true hypothesis) read into a [`Trajectory`] that every bank runs on as on a
//! simulated run ([`crate::bank::run_bank`]).
//!
//! This is how a bank is used on a real vehicle's log. The log has no true state: the banks' decisions
//! are the result; when the log also says which hypothesis was true at each sample (a simulated run
//! written by `dyndiag simulate --csv`, a test bench that knows when it injected a fault), the wrong
//! decisions are counted as in a campaign. A log written by `simulate` replays to the same decisions
//! bit for bit: the CSV holds the shortest decimal form of every number, which reads back to the
//! same bits. A plant of several inputs and outputs reads one column per input and one per output
//! ([`input_columns`], [`output_columns`]: the names `simulate` writes).

use dyndiag_plant::Plant;
use dyndiag_plant::limits::MAX_SAMPLES;
use dyndiag_plant::recorded::{Column, ColumnSpec, CsvError, read_csv};

use crate::scenario::{Hypothesis, RunSettings, Trajectory, d_bounds};

/// The columns of a log.
#[derive(Clone, Debug)]
pub struct LogColumns<'a> {
    /// The sample instants, seconds from the start of the run: row k must be at k·h, h the plant's
    /// sample time.
    pub time: &'a str,
    /// The inputs u_k, one column per input of the plant, in the plant's order.
    pub inputs: Vec<&'a str>,
    /// The measured outputs y_k, one column per output of the plant, in the plant's order.
    pub outputs: Vec<&'a str>,
    /// The true hypothesis of each row, by name; `required` says whether a log without it is an
    /// error (else the decisions are not scored).
    pub truth: &'a str,
    /// Whether the truth column must be present.
    pub truth_required: bool,
}

impl Default for LogColumns<'_> {
    /// `t`, `u`, `y` and, when present, `truth`: the columns of `dyndiag simulate --csv` for a plant
    /// of one input and one output.
    fn default() -> Self {
        LogColumns {
            time: "t",
            inputs: vec!["u"],
            outputs: vec!["y"],
            truth: "truth",
            truth_required: false,
        }
    }
}

impl<'a> LogColumns<'a> {
    /// The columns `dyndiag simulate --csv` writes for `plant`: `t`, [`input_columns`],
    /// [`output_columns`] and, when present, `truth`.
    pub fn of(plant: &'a Plant) -> Self {
        LogColumns {
            inputs: input_columns(plant),
            outputs: output_columns(plant),
            ..LogColumns::default()
        }
    }
}

/// The names of the input columns of `simulate`'s CSV and of a log: `u` for a plant of one input
/// and one output, else the inputs' names.
pub fn input_columns(plant: &Plant) -> Vec<&str> {
    if plant.is_siso() {
        vec!["u"]
    } else {
        plant.input_names.iter().map(String::as_str).collect()
    }
}

/// The names of the output columns of `simulate`'s CSV and of a log: `y` for a plant of one input
/// and one output, else the outputs' names.
pub fn output_columns(plant: &Plant) -> Vec<&str> {
    if plant.is_siso() {
        vec!["y"]
    } else {
        plant.output_names.iter().map(String::as_str).collect()
    }
}

/// A log read for the banks.
#[derive(Clone, Debug)]
pub struct Log {
    /// The samples: `t`, `u` (p values a sample), `y` (q values a sample); `truth` the log's true
    /// hypotheses (all 0 when the log has none); no true state; the disturbance bounds of the plant
    /// at the scale asked.
    pub traj: Trajectory,
    /// Whether the log said which hypothesis was true (the decisions can be scored).
    pub truth_known: bool,
}

/// The most a sample instant of a log may differ from k·h: a millionth of the sample time (plus the
/// rounding of k·h itself).
pub const GRID_TOLERANCE: f64 = 1e-6;

/// Read a log from CSV `text` for `plant` with hypotheses `hyps` (the names a truth column may use);
/// `disturbance_scale` scales the disturbance bounds the interval banks assume, as in a simulated
/// run. Row k must be at t = k·h (within [`GRID_TOLERANCE`]·h): the observers were designed at the
/// plant's sample time h, and the rows are their samples, from the start of the run. One column per
/// input and one per output of the plant (`columns.inputs`, `columns.outputs`, in the plant's
/// order), every one present. At least two rows, at most [`MAX_SAMPLES`]. Errors name the CSV line
/// and column (line 0 for an error of the whole log, such as fewer input columns than the plant
/// has inputs). Never panics.
///
/// Complexity: linear in the text.
pub fn read_log(
    plant: &Plant,
    hyps: &[Hypothesis],
    text: &str,
    columns: LogColumns<'_>,
    disturbance_scale: f64,
) -> Result<Log, CsvError> {
    let (p, q) = (plant.p(), plant.q());
    for (what, given, names) in [
        ("input", &columns.inputs, &plant.input_names),
        ("output", &columns.outputs, &plant.output_names),
    ] {
        if given.len() != names.len() {
            return Err(CsvError {
                line: 0,
                message: format!(
                    "{} {what} column{} ({}) for a plant of {} {what}{} ({}): one column per {what}",
                    given.len(),
                    if given.len() == 1 { "" } else { "s" },
                    given
                        .iter()
                        .map(|c| format!("`{c}`"))
                        .collect::<Vec<_>>()
                        .join(", "),
                    names.len(),
                    if names.len() == 1 { "" } else { "s" },
                    names.join(", ")
                ),
            });
        }
    }
    let number = |name| ColumnSpec {
        name,
        required: true,
        labels: false,
    };
    let mut specs = vec![number(columns.time)];
    specs.extend(columns.inputs.iter().map(|&c| number(c)));
    specs.extend(columns.outputs.iter().map(|&c| number(c)));
    specs.push(ColumnSpec {
        name: columns.truth,
        required: columns.truth_required,
        labels: true,
    });
    let read = read_csv(text, &specs)?;
    let lines = read.lines;
    let mut it = read.columns.into_iter();
    let mut number = || match it.next() {
        Some(Column::Numbers(v)) => Some(v),
        _ => None,
    };
    let t = number();
    let u: Option<Vec<Vec<f64>>> = (0..p).map(|_| number()).collect();
    let y: Option<Vec<Vec<f64>>> = (0..q).map(|_| number()).collect();
    let (Some(t), Some(u), Some(y), Some(truth)) = (t, u, y, it.next()) else {
        return Err(CsvError {
            line: 0,
            message: "the columns could not be read".into(),
        });
    };
    if t.len() < 2 {
        return Err(CsvError {
            line: 0,
            message: format!("{} rows: a log needs at least two samples", t.len()),
        });
    }
    if t.len() > MAX_SAMPLES {
        return Err(CsvError {
            line: lines[MAX_SAMPLES],
            message: format!("more than {MAX_SAMPLES} samples, the limit of one run"),
        });
    }
    let h = plant.simulation.sample_time;
    for (k, &tk) in t.iter().enumerate() {
        let want = k as f64 * h;
        if (tk - want).abs() > GRID_TOLERANCE * h + 1e-15 * want.abs() {
            return Err(CsvError {
                line: lines[k],
                message: format!(
                    "column `{}`: the time {tk} is not the instant of sample {k}, {want} s (row k at k·h, the plant's sample time h = {h} s, from 0)",
                    columns.time
                ),
            });
        }
    }
    let (truth, truth_known) = match truth {
        Column::Labels { names, ids } => {
            let mut map = Vec::with_capacity(names.len());
            for (i, name) in names.iter().enumerate() {
                let Some(j) = hyps.iter().position(|h| &h.name == name) else {
                    let first = ids.iter().position(|&id| id as usize == i).unwrap_or(0);
                    return Err(CsvError {
                        line: lines[first],
                        message: format!(
                            "column `{}`: `{name}` is not a hypothesis of the plant; they are {}",
                            columns.truth,
                            hyps.iter()
                                .map(|h| format!("`{}`", h.name))
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    });
                };
                map.push(j);
            }
            (ids.iter().map(|&id| map[id as usize]).collect(), true)
        }
        _ => (vec![0; t.len()], false),
    };
    let d_bound = d_bounds(
        plant,
        &RunSettings {
            fault: None,
            disturbance_scale,
            keep_states: false,
        },
    );
    // sample after sample, channel after channel
    let interleave = |cols: &[Vec<f64>]| -> Vec<f64> {
        (0..t.len())
            .flat_map(|k| cols.iter().map(move |c| c[k]))
            .collect()
    };
    let (u, y) = (interleave(&u), interleave(&y));
    Ok(Log {
        traj: Trajectory {
            t,
            u,
            y,
            x: Vec::new(),
            truth,
            inputs: p,
            outputs: q,
            noise_outside: 0,
            d_bound,
            diverged: None,
        },
        truth_known,
    })
}

/// The header of `dyndiag simulate --csv` (and of the Python package's table of a run): `t`, the
/// inputs and outputs ([`input_columns`], [`output_columns`]), `x0…`, `truth`, then per bank each
/// hypothesis's columns ([`crate::kinds::BankObservers::csv_columns`], prefix `BANK.HYP`) and
/// `BANK.decision`.
///
/// # Errors
/// The message naming the plant file when two columns would have one name (a name with a dot can
/// make two columns one; a channel may be named like a column). `O(columns)`.
pub fn csv_header(
    plant: &Plant,
    designs: &[crate::bank::BankDesign],
    hyps: &[Hypothesis],
) -> Result<Vec<String>, String> {
    let n = plant.n();
    let mut header = vec!["t".to_string()];
    header.extend(input_columns(plant).into_iter().map(str::to_string));
    let outputs = output_columns(plant);
    header.extend(outputs.iter().map(|o| o.to_string()));
    header.extend((0..n).map(|i| format!("x{i}")));
    header.push("truth".into());
    for d in designs {
        let b = &d.bank.name;
        for hy in hyps {
            header.extend(d.observers.csv_columns(&format!("{b}.{}", hy.name), n, &outputs));
        }
        header.push(format!("{b}.decision"));
    }
    let mut seen = std::collections::HashSet::new();
    if let Some(dup) = header.iter().find(|c| !seen.insert(c.as_str())) {
        let (joined, rename) = if plant.is_siso() {
            (
                "bank and hypothesis names joined by dots",
                "a bank or a fault hypothesis",
            )
        } else {
            (
                "input, output, bank and hypothesis names, joined by dots",
                "an input, an output, a bank or a fault hypothesis",
            )
        };
        return Err(format!(
            "{}: two CSV columns would both be named {dup:?} ({joined}); rename {rename}",
            plant.file()
        ));
    }
    Ok(header)
}

/// The `BANK.decision` field of sample `k` of a traced run, as `simulate` and `replay` write it: the
/// decision in force at t_k (a hypothesis name or `undetermined`), empty before the bank's first
/// decision. `O(1)`.
pub fn decision_field<'a>(
    run: &crate::bank::BankRun,
    tr: &crate::bank::Trace,
    k: usize,
    hyps: &'a [Hypothesis],
) -> &'a str {
    let first = run.decisions.first().map_or(usize::MAX, |d| d.k);
    if tr.decision[k].is_none() && k < first {
        ""
    } else {
        tr.decision[k].map_or("undetermined", |i| hyps[i].name.as_str())
    }
}
