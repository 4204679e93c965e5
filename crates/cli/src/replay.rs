//! `dyndiag replay`: the banks of a plant run offline on a logged run (a CSV of t, u, y and, when
//! known, the true hypothesis; for a plant of several inputs and outputs, a column per input and
//! one per output, named as the plant names them).

use std::io::{self, Write};
use std::path::PathBuf;

use anyhow::{Result, anyhow, bail};
use dyndiag_functional::bank::{BankDesign, BankRun, design, run_bank};
use dyndiag_functional::replay::{LogColumns, input_columns, output_columns, read_log};
use dyndiag_functional::scenario::{Hypothesis, hypotheses};
use dyndiag_plant::Plant;
use serde::Serialize;

use crate::functional::{bank_error, decision_field, load, select_banks, size_error};
use crate::output::{files, refuse_same_files, write_json, write_with};

/// Options of `dyndiag replay`.
pub struct ReplayArgs {
    pub plant: PathBuf,
    pub log: PathBuf,
    pub fault_size: Option<f64>,
    pub disturbance_scale: f64,
    pub bank: Option<String>,
    pub time_column: String,
    /// The input columns, comma-separated, one per input (default: [`input_columns`]).
    pub input_column: Option<String>,
    /// The output columns, comma-separated, one per output (default: [`output_columns`]).
    pub output_column: Option<String>,
    pub truth_column: Option<String>,
    pub csv: Option<PathBuf>,
    pub json: Option<PathBuf>,
}

/// One bank's decisions over the log, as `--json` writes them.
#[derive(Serialize)]
struct BankReplay<'a> {
    name: &'a str,
    kind: &'a str,
    /// Every decision instant: sample, time, decided hypothesis (`null`: undetermined).
    decisions: Vec<DecisionOut<'a>>,
    /// How many decisions chose each hypothesis, in the order of `hypotheses`.
    decided: Vec<usize>,
    undetermined: usize,
    /// With a truth column: decisions counted and wrong (as `simulate` counts them).
    scored: Option<Scored>,
}

#[derive(Serialize)]
struct DecisionOut<'a> {
    k: usize,
    t: f64,
    decided: Option<&'a str>,
}

#[derive(Serialize)]
struct Scored {
    counted: usize,
    wrong: usize,
}

#[derive(Serialize)]
struct ReplayOut<'a> {
    format: &'static str,
    plant: &'a str,
    log: String,
    samples: usize,
    sample_time: f64,
    hypotheses: Vec<&'a str>,
    truth_known: bool,
    banks: Vec<BankReplay<'a>>,
}

/// The `BANK.decision` field of every sample, as `simulate`'s CSV: a Kalman bank's per-sample
/// acceptance from its trace ([`decision_field`], the function `simulate` uses), else the last
/// decision at or before the sample (empty before the first); O(samples + decisions).
fn decision_column<'a>(run: &BankRun, samples: usize, hyps: &'a [Hypothesis]) -> Vec<&'a str> {
    if let Some(tr) = &run.trace {
        return (0..samples).map(|k| decision_field(run, tr, k, hyps)).collect();
    }
    let mut out = Vec::with_capacity(samples);
    let mut next = run.decisions.iter().peekable();
    let mut current = "";
    for k in 0..samples {
        while let Some(d) = next.next_if(|d| d.k <= k) {
            current = d.decided.map_or("undetermined", |i| hyps[i].name.as_str());
        }
        out.push(current);
    }
    out
}

/// The log's columns of one kind of channel: those of `--input-column` / `--output-column` (a
/// comma-separated list, one name per channel, in the plant's order), else the names `simulate`
/// writes.
fn channel_columns<'a>(
    plant: &Plant,
    flag: &str,
    given: Option<&'a str>,
    (what, names): (&str, &[String]),
    default: Vec<&'a str>,
) -> Result<Vec<&'a str>> {
    let Some(given) = given else {
        return Ok(default);
    };
    let columns: Vec<&str> = given.split(',').map(str::trim).collect();
    if columns.iter().any(|c| c.is_empty()) {
        bail!("{flag} {given:?}: an empty column name (give NAME or NAME,NAME,…)");
    }
    if columns.len() != names.len() {
        bail!(
            "{flag} {given}: {} column{} for {} of `{}`: one column per {what}, in order, e.g. {flag} {}",
            columns.len(),
            if columns.len() == 1 { "" } else { "s" },
            if names.len() == 1 {
                format!("the one {what}")
            } else {
                format!("the {} {what}s ({})", names.len(), names.join(", "))
            },
            plant.file(),
            names.join(",")
        );
    }
    Ok(columns)
}

pub fn replay(a: &ReplayArgs) -> Result<()> {
    refuse_same_files(
        &[&a.plant, &a.log],
        &files(&[a.csv.as_deref(), a.json.as_deref()]),
    )?;
    if a.csv.as_deref() == Some(std::path::Path::new("-"))
        && a.json.as_deref() == Some(std::path::Path::new("-"))
    {
        bail!("--csv - and --json -: only one of them can be written to standard output");
    }
    let plant = load(&a.plant)?;
    if !(a.disturbance_scale.is_finite() && a.disturbance_scale >= 0.0) {
        bail!(
            "--disturbance-scale {}: must be finite and >= 0",
            a.disturbance_scale
        );
    }
    if let Some(s) = a.fault_size
        && !(s.is_finite() && s > 0.0)
    {
        bail!("--fault-size {s}: must be finite and > 0");
    }
    let hyps: Vec<Hypothesis> = hypotheses(&plant, a.fault_size).map_err(|e| match a.fault_size {
        Some(s) => size_error("--fault-size", s, &e),
        None => anyhow!("{}: {e}", plant.file()),
    })?;
    let log_name = a.log.display().to_string();
    let bytes = std::fs::read(&a.log).map_err(|e| anyhow!("cannot read {log_name}: {e}"))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        anyhow!(
            "{log_name}: not valid UTF-8 text (first bad byte at offset {})",
            e.utf8_error().valid_up_to()
        )
    })?;
    let columns = LogColumns {
        time: &a.time_column,
        inputs: channel_columns(
            &plant,
            "--input-column",
            a.input_column.as_deref(),
            ("input", &plant.input_names),
            input_columns(&plant),
        )?,
        outputs: channel_columns(
            &plant,
            "--output-column",
            a.output_column.as_deref(),
            ("output", &plant.output_names),
            output_columns(&plant),
        )?,
        truth: a.truth_column.as_deref().unwrap_or("truth"),
        truth_required: a.truth_column.is_some(),
    };
    let log = read_log(&plant, &hyps, &text, columns, a.disturbance_scale).map_err(|e| {
        if e.line == 0 {
            anyhow!("{log_name}: {}", e.message)
        } else {
            anyhow!("{log_name}:{}: {}", e.line, e.message)
        }
    })?;
    let banks = select_banks(&plant, a.bank.as_deref())?;
    if banks.is_empty() {
        bail!("{}: the plant has no banks to run", plant.file());
    }
    let designs: Vec<BankDesign> = banks
        .iter()
        .map(|b| design(&plant, b, &hyps, a.disturbance_scale))
        .collect::<Result<_, _>>()
        .map_err(|e| bank_error(&plant, &e))?;
    // A Kalman bank accepts a hypothesis at every sample (its trace holds only that, one entry per
    // sample); the other kinds hold their decision between decision instants, which the records give
    // without a trace (whose estimates and bounds a long log could not afford).
    let runs: Vec<BankRun> = designs
        .iter()
        .map(|d| {
            let per_sample = a.csv.is_some() && d.observers.decides_every_sample();
            run_bank(&plant, d, &log.traj, per_sample)
        })
        .collect();
    let traj = &log.traj;
    let samples = traj.t.len();
    let names: Vec<&str> = hyps.iter().map(|h| h.name.as_str()).collect();

    if let Some(csv) = &a.csv {
        let columns: Vec<Vec<&str>> = runs.iter().map(|r| decision_column(r, samples, &hyps)).collect();
        write_with(csv, |w| {
            let mut out = csv::WriterBuilder::new()
                .terminator(csv::Terminator::Any(b'\n'))
                .from_writer(w);
            let mut header = vec!["t".to_string()];
            header.extend(designs.iter().map(|d| format!("{}.decision", d.bank.name)));
            out.write_record(&header)?;
            for k in 0..samples {
                let mut rec = vec![format!("{}", traj.t[k])];
                rec.extend(columns.iter().map(|c| c[k].to_string()));
                out.write_record(&rec)?;
            }
            out.flush()
        })?;
    }
    let out_banks: Vec<BankReplay<'_>> = designs
        .iter()
        .zip(&runs)
        .map(|(d, run)| {
            let mut decided = vec![0; hyps.len()];
            let mut undetermined = 0;
            for r in &run.decisions {
                match r.decided {
                    Some(i) => decided[i] += 1,
                    None => undetermined += 1,
                }
            }
            let (counted, wrong, _) = run.tally();
            BankReplay {
                name: &d.bank.name,
                kind: d.bank.kind().as_str(),
                decisions: run
                    .decisions
                    .iter()
                    .map(|r| DecisionOut {
                        k: r.k,
                        t: traj.t[r.k],
                        decided: r.decided.map(|i| names[i]),
                    })
                    .collect(),
                decided,
                undetermined,
                scored: log.truth_known.then_some(Scored { counted, wrong }),
            }
        })
        .collect();
    let report = ReplayOut {
        format: "dyndiag.replay.v1",
        plant: &plant.name,
        log: log_name.clone(),
        samples,
        sample_time: plant.simulation.sample_time,
        hypotheses: names.clone(),
        truth_known: log.truth_known,
        banks: out_banks,
    };
    if let Some(json) = &a.json {
        write_json(json, &report)?;
    }
    if a.json.as_deref() == Some(std::path::Path::new("-")) {
        return Ok(());
    }
    let mut out = io::stdout().lock();
    writeln!(
        out,
        "{}: {log_name}, {samples} samples of {} s, {}",
        plant.name,
        plant.simulation.sample_time,
        if log.truth_known {
            "true hypotheses from the log"
        } else {
            "no true hypotheses in the log (decisions only)"
        }
    )?;
    for b in &report.banks {
        let chosen: Vec<String> = names
            .iter()
            .zip(&b.decided)
            .map(|(n, c)| format!("{n} {c}"))
            .collect();
        write!(
            out,
            "bank {:<12} decisions {}: {}, undetermined {}",
            b.name,
            b.decisions.len(),
            chosen.join(", "),
            b.undetermined
        )?;
        if let Some(s) = &b.scored {
            write!(
                out,
                "; wrong {} of {} ({:.1} %)",
                s.wrong,
                s.counted,
                100.0 * s.wrong as f64 / s.counted.max(1) as f64
            )?;
        }
        writeln!(out)?;
    }
    for f in [&a.csv, &a.json].into_iter().flatten() {
        writeln!(out, "wrote {}", f.display())?;
    }
    Ok(())
}
