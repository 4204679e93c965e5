//! `dyndiag evaluate`: the Monte Carlo campaign of a plant's banks (the paper's Figure 3).

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result, anyhow};
use dyndiag_campaign::compare::{CompareOptions, banks_svg};
use dyndiag_campaign::figure::{FigureOptions, figure3_svg, paper_points, points};
use dyndiag_campaign::{CampaignError, CampaignOptions, Results, evaluate, to_csv};

use crate::output::{write_atomic, write_json};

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
        } => anyhow!("--{} {value}: {message}", option.replace('_', "-")),
        CampaignError::Bank(b) => crate::functional::bank_error(plant, &b),
        CampaignError::TooLarge(m) => anyhow!(
            "{}: {m} (--faults, --disturbances, --runs; the banks and faults of the file; simulation.duration)",
            plant.file()
        ),
        other => anyhow!("{}: {other}", plant.file()),
    }
}

pub fn run(plant_path: &Path, opts: &CampaignOptions, out: &Path) -> Result<()> {
    let plant = dyndiag_plant::Plant::load(plant_path).map_err(|d| anyhow!("{d}"))?;
    // Every option checked and the memory planned before anything is written.
    dyndiag_campaign::plan(&plant, opts).map_err(|e| campaign_error(&plant, e))?;
    let created = !out.exists();
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let bar = crate::output::RunProgress::new();
    let progress = |done: usize, total: usize| bar.update(done, total);
    let results = evaluate(&plant, opts, &progress).map_err(|e| {
        // A campaign that fails (a diverging run) leaves no new, empty DIR behind.
        if created {
            let _ = std::fs::remove_dir(out);
        }
        campaign_error(&plant, e)
    })?;
    // Everything is written atomically at the end: an interrupted campaign leaves DIR as it was.
    write_results(out, "", &results)?;
    let mut o = std::io::stdout().lock();
    print_table(&mut o, &results)?;
    writeln!(
        o,
        "{} runs per cell, seed {}, {} threads, {:.1} s ({:.0} runs/s)",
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

/// Write a campaign's files into `out`, each atomically: `results{suffix}.json`, `.csv`, the paper's
/// Figure 3 (`figure3{suffix}.svg`, the paper's kinds of bank) and the comparison of every bank
/// (`banks{suffix}.svg`).
pub fn write_results(out: &Path, suffix: &str, results: &Results) -> Result<()> {
    write_json(&out.join(format!("results{suffix}.json")), results)?;
    write_atomic(
        &out.join(format!("results{suffix}.csv")),
        to_csv(results).as_bytes(),
    )?;
    let svg = figure3_svg(&paper_points(results), &FigureOptions::default());
    write_atomic(&out.join(format!("figure3{suffix}.svg")), svg.as_bytes())?;
    let svg = banks_svg(&points(results), &CompareOptions::default());
    write_atomic(&out.join(format!("banks{suffix}.svg")), svg.as_bytes())?;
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
