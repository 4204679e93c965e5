//! `dyndiag evaluate`: the Monte Carlo campaign of a plant's banks (the paper's Figure 3), whole or
//! one shard of it; `dyndiag merge`: the shards put together.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use dyndiag_campaign::{
    CampaignError, CampaignOptions, PARTIAL_FORMAT, Partial, PlantFile, Results, Shard, evaluate,
    evaluate_shard, merge, to_csv,
};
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

/// The file `evaluate --shard` writes into its folder and `merge` reads from each folder.
pub const SHARD_FILE: &str = "shard.json";

/// Check the options and plan the memory before any work; say what is questionable but not wrong
/// (a deviation that zeroes or reverses a parameter) now (it is also kept in the results).
fn plan_and_warn(plant: &dyndiag_plant::Plant, opts: &CampaignOptions) -> Result<()> {
    let planned = dyndiag_campaign::plan(plant, opts).map_err(|e| campaign_error(plant, e))?;
    if !planned.warnings.is_empty() {
        let mut e = std::io::stderr().lock();
        for w in &planned.warnings {
            writeln!(e, "{w}")?;
        }
    }
    Ok(())
}

/// `dyndiag evaluate`: the whole campaign into DIR, or with `shard` one shard of it into
/// DIR/shard.json.
pub fn run(plant_path: &Path, opts: &CampaignOptions, out: &Path, shard: Option<Shard>) -> Result<()> {
    if let Some(shard) = shard {
        return run_shard(plant_path, opts, out, shard);
    }
    let dir = OutDir::plan(out, &result_names(""))?;
    refuse_same_files(&[plant_path], &[Out::Dir(&dir)])?;
    let plant = crate::functional::load(plant_path)?;
    plan_and_warn(&plant, opts)?;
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
    writeln!(
        o,
        "{}, {} threads, {:.1} s ({:.0} runs/s)",
        runs_line(&results),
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

/// `N runs per cell [and fault hypothesis (k hypotheses)], seed S`.
fn runs_line(results: &Results) -> String {
    let per = match results.protocol.faults.len() {
        0 | 1 => String::new(),
        k => format!(" and fault hypothesis ({k} hypotheses)"),
    };
    format!("{} runs per cell{per}, seed {}", results.runs, results.seed)
}

/// The plant file read once: the plant and the identity of the bytes it was read from (so that the
/// hash a shard records is that of the text it evaluated).
fn load_identified(path: &Path) -> Result<(dyndiag_plant::Plant, PlantFile)> {
    let shown = path.display().to_string();
    let bytes = std::fs::read(path).ok();
    let Some(text) = bytes.as_deref().and_then(|b| std::str::from_utf8(b).ok()) else {
        // Unreadable or not text: the loader says why.
        crate::functional::load(path)?;
        bail!("{shown}: the file changed while it was read");
    };
    let plant = dyndiag_plant::Plant::from_toml(&shown, text).map_err(|d| anyhow!("{d}"))?;
    plant.require_channels().map_err(|e| anyhow!(e))?;
    Ok((plant, PlantFile::of(shown, text.as_bytes())))
}

/// `dyndiag evaluate --shard I/N`: every tuning run and the shard's slice of the evaluated and
/// fault-free runs, into DIR/shard.json (for `dyndiag merge`).
fn run_shard(plant_path: &Path, opts: &CampaignOptions, out: &Path, shard: Shard) -> Result<()> {
    let dir = OutDir::plan(out, &[SHARD_FILE.to_string()])?;
    refuse_same_files(&[plant_path], &[Out::Dir(&dir)])?;
    let (plant, file) = load_identified(plant_path)?;
    plan_and_warn(&plant, opts)?;
    let progress = crate::output::Progress::new("evaluate");
    let partial = evaluate_shard(&plant, &file, opts, shard, &|done, total| {
        progress.runs(done, total)
    })
    .map_err(|e| campaign_error(&plant, e))?;
    progress.finish();
    let mut staged = dir.stage()?;
    staged.write_json(SHARD_FILE, &partial)?;
    staged.commit()?;
    let mut o = std::io::stdout().lock();
    let items = &partial.items;
    let tuning = match partial.timing.tuning_runs {
        0 => "no tuning run".to_string(),
        n => format!("all {n} tuning runs"),
    };
    writeln!(
        o,
        "shard {shard}: runs {}..{} of the campaign's {} evaluated and fault-free runs, and {tuning}; seed {}, {} threads, {:.1} s",
        items.first, items.end, items.total, partial.seed, partial.timing.threads, partial.timing.seconds
    )?;
    writeln!(
        o,
        "wrote {}/{SHARD_FILE} (dyndiag merge puts the {} shards together)",
        out.display(),
        shard.count
    )?;
    Ok(())
}

/// Read a shard's partial, naming the file in every error.
fn read_partial(path: &Path) -> Result<Partial> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    #[derive(serde::Deserialize)]
    struct Tag {
        format: Option<String>,
    }
    let not_shard = |why: String| {
        anyhow!(
            "{}: not a campaign shard ({why}; `dyndiag evaluate --shard I/N` writes them)",
            path.display()
        )
    };
    let tag: Tag = serde_json::from_str(&text).map_err(|e| not_shard(e.to_string()))?;
    match tag.format.as_deref() {
        Some(PARTIAL_FORMAT) => {}
        Some(other) => {
            return Err(not_shard(format!(
                "format {other:?}, expected {PARTIAL_FORMAT:?}"
            )));
        }
        None => return Err(not_shard("no format".into())),
    }
    serde_json::from_str(&text).map_err(|e| not_shard(e.to_string()))
}

/// `dyndiag merge DIR... --out OUT`: the shards of a campaign (each DIR's shard.json, or a file
/// given itself) added up into OUT's results.json, results.csv, figure3.svg and banks.svg, as
/// `dyndiag evaluate` writes them.
pub fn merge_cmd(inputs: &[PathBuf], out: &Path) -> Result<()> {
    let files: Vec<PathBuf> = inputs
        .iter()
        .map(|p| if p.is_dir() { p.join(SHARD_FILE) } else { p.clone() })
        .collect();
    let dir = OutDir::plan(out, &result_names(""))?;
    let refs: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    refuse_same_files(&refs, &[Out::Dir(&dir)])?;
    let parts = files
        .iter()
        .map(|f| read_partial(f))
        .collect::<Result<Vec<_>>>()?;
    let results =
        merge(&parts).map_err(|e| anyhow!("{}", e.describe(&|i| files[i].display().to_string())))?;
    let mut staged = dir.stage()?;
    write_results(&mut staged, "", &results)?;
    staged.commit()?;
    let mut o = std::io::stdout().lock();
    print_table(&mut o, &results)?;
    let longest = parts.iter().map(|p| p.timing.seconds).fold(0.0, f64::max);
    writeln!(
        o,
        "{}, {} shards: {:.1} s in all, the longest {:.1} s ({:.0} runs/s)",
        runs_line(&results),
        parts.len(),
        results.timing.seconds,
        longest,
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
