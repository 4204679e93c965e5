//! `dyndiag evaluate`: the Monte Carlo campaign of a plant's banks (the paper's Figure 3).

use std::io::Write;
use std::path::Path;

use anyhow::{Result, anyhow};
use dyndiag_campaign::{CampaignError, CampaignOptions, Results, evaluate, to_csv};
use dyndiag_draw::{CompareOptions, FigureOptions, banks_svg, figure3_svg};
use dyndiag_report::figures::{paper_points, points};

use crate::output::{Out, OutDir, Staged, refuse_same_files};

/// A comma-separated list of numbers, as given on the command line.
#[derive(Clone, Debug)]
pub struct List(pub Vec<f64>);

/// Parse `0.1,0.5,1.0`.
pub fn parse_list(s: &str) -> Result<List, String> {
    s.split(',')
        .map(str::trim)
        .filter(|x| !x.is_empty())
        .map(|x| x.parse::<f64>().map_err(|_| format!("{x:?} is not a number")))
        .collect::<Result<_, _>>()
        .map(List)
}

/// A campaign that cannot run, named by the flag, or the place in the plant file, at fault.
pub fn campaign_error(plant: &dyndiag_plant::Plant, e: CampaignError) -> anyhow::Error {
    match e {
        CampaignError::BadOption {
            option,
            value,
            message,
        } => anyhow!("--{} {value}: {message}", flag_of(option)),
        CampaignError::Bank(b) => crate::functional::bank_error(plant, &b),
        CampaignError::TooLarge(m) => anyhow!(
            "{}: {m} (--fault-sizes, --disturbance-scales, --runs; the banks and faults of the file; simulation.duration)",
            plant.file()
        ),
        other => anyhow!("{}: {other}", plant.file()),
    }
}

/// The flag of a field of [`CampaignOptions`].
fn flag_of(option: &str) -> String {
    match option {
        "faults" => "fault-sizes".to_string(),
        "disturbances" => "disturbance-scales".to_string(),
        other => other.replace('_', "-"),
    }
}

pub fn run(plant_path: &Path, opts: &CampaignOptions, out: &Path) -> Result<()> {
    let dir = OutDir::plan(out, &result_names(""))?;
    refuse_same_files(&[plant_path], &[Out::Dir(&dir)])?;
    let plant = crate::functional::load(plant_path)?;
    // Every option checked and the memory planned before any work; what is questionable but not
    // wrong (a deviation that zeroes or reverses a parameter) is said now and kept in results.json.
    let planned = dyndiag_campaign::plan(&plant, opts).map_err(|e| campaign_error(&plant, e))?;
    if !planned.warnings.is_empty() {
        let mut e = std::io::stderr().lock();
        for w in &planned.warnings {
            writeln!(e, "{w}")?;
        }
    }
    let progress = crate::output::Progress::new("evaluate");
    let results = evaluate(&plant, opts, &|done, total| progress.runs(done, total))
        .map_err(|e| campaign_error(&plant, e))?;
    progress.finish();
    // Everything is written at the end, into a staging folder swapped in whole: an interrupted
    // campaign, a failed run or a failed write leaves DIR as it was.
    let mut staged = dir.stage()?;
    write_results(&mut staged, "", &results)?;
    staged.commit()?;
    let mut o = std::io::stdout().lock();
    print_table(&mut o, &results)?;
    let per = match results.protocol.faults.len() {
        0 | 1 => String::new(),
        k => format!(" and fault hypothesis ({k} hypotheses)"),
    };
    writeln!(
        o,
        "{} runs per cell{per}, seed {}, {} threads, {:.1} s ({:.0} runs/s)",
        results.runs,
        results.seed,
        results.timing.threads,
        results.timing.seconds,
        results.timing.runs_per_second
    )?;
    writeln!(
        o,
        "wrote {}/results.json, results.csv, figure3.svg, banks.svg",
        out.display()
    )?;
    Ok(())
}

/// The files of a campaign in an output folder, in the order [`write_results`] writes them.
pub fn result_names(suffix: &str) -> [String; 4] {
    [
        format!("results{suffix}.json"),
        format!("results{suffix}.csv"),
        format!("figure3{suffix}.svg"),
        format!("banks{suffix}.svg"),
    ]
}

/// Write a campaign's files into a staged output folder: `results{suffix}.json`, `.csv`, the
/// paper's Figure 3 (`figure3{suffix}.svg`, the paper's kinds of bank) and the comparison of every
/// bank (`banks{suffix}.svg`).
pub fn write_results(out: &mut Staged<'_>, suffix: &str, results: &Results) -> Result<()> {
    let [json, csv, figure3, banks] = result_names(suffix);
    out.write_json(&json, results)?;
    out.write_bytes(&csv, to_csv(results).as_bytes())?;
    let svg = figure3_svg(&paper_points(results), &FigureOptions::default());
    out.write_bytes(&figure3, svg.as_bytes())?;
    let svg = banks_svg(&points(results), &CompareOptions::default());
    out.write_bytes(&banks, svg.as_bytes())?;
    Ok(())
}

/// The campaign as a terminal table: one row per bank and cell, with the error probability and its
/// interval, the mean decision latency and the false-alarm rate of the fault-free runs.
pub fn print_table(o: &mut impl Write, r: &Results) -> std::io::Result<()> {
    let w = r
        .banks()
        .iter()
        .map(|b| b.chars().count())
        .max()
        .unwrap_or(4)
        .max(4);
    writeln!(
        o,
        "{:<w$} {:>6} {:>12} {:>10} {:>8} {:>8} {:>16} {:>9} {:>9}",
        "bank",
        "fault",
        "disturbance",
        "decisions",
        "wrong",
        "p_error",
        "95 % (Wilson)",
        "latency",
        "false al."
    )?;
    for c in &r.cells {
        let lat = c
            .latency
            .measured_mean()
            .map_or("—".to_string(), |m| format!("{m:.2} s"));
        let fa = c
            .fault_free
            .measured_rate()
            .map_or("—".to_string(), |r| format!("{:.1}%", r * 100.0));
        writeln!(
            o,
            "{:<w$} {:>5.0}% {:>11.0}% {:>10} {:>8} {:>7.1}% {:>6.1}%–{:>6.1}% {:>9} {:>9}",
            c.bank,
            c.fault * 100.0,
            c.disturbance * 100.0,
            c.decisions,
            c.errors,
            c.p_error * 100.0,
            c.ci95[0] * 100.0,
            c.ci95[1] * 100.0,
            lat,
            fa
        )?;
    }
    Ok(())
}
