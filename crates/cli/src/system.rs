//! `dyndiag run` and `dyndiag demo`: every level of a system, and the report.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use dyndiag_report::model::Drawing;
use dyndiag_system::{Outcome, SystemSpec, run_system};

use crate::output::{Out, OutDir, Progress, refuse_same_files};

fn udp_runner(
    model: &dyndiag_parallel::synth::ParallelModel,
    specs: &[dyndiag_live::faults::FaultSpec],
    cfg: &dyndiag_live::live::LiveConfig,
) -> Result<dyndiag_live::report::Report, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    dyndiag_live::process::run_udp(model, specs, cfg, &exe, &std::env::temp_dir())
}

/// A stage of `run_system` (`observer banks of P: Monte Carlo campaign`, or a warning): a line for
/// the record, then a stage of the progress.
fn stage(progress: &Progress, line: &str) {
    if line.starts_with("warning: ") {
        progress.warn(&format!("dyndiag: {line}"));
    } else {
        progress.note(&format!("dyndiag: {line} …"));
        progress.stage(line);
    }
}

/// A unit's suffix in the names of its files: none for a single unit, `-I` for unit I of several.
fn unit_suffix(i: usize, units: usize) -> String {
    if units == 1 {
        String::new()
    } else {
        format!("-{i}")
    }
}

/// The files `run` writes into its folder for a system described by `spec`, in order.
fn planned_names(spec: &SystemSpec) -> Vec<String> {
    let mut names: Vec<String> = ["paths.json", "model.json", "figure2.svg"]
        .map(String::from)
        .into();
    if spec.computing.live.is_some() {
        names.push("live.json".into());
    }
    for i in 0..spec.units.len() {
        names.extend(crate::evaluate::result_names(&unit_suffix(i, spec.units.len())));
    }
    names.extend(["report.md", "report.html"].map(String::from));
    names
}

/// Check the output folder of a system (and that it is none of the system's files) before any
/// work. `spec` is `None` when the system file does not parse (the run then stops at that error,
/// before writing anything).
fn plan_output(system: Option<&Path>, spec: Option<&SystemSpec>, out: &Path) -> Result<OutDir> {
    let dir = OutDir::plan(out, &spec.map(planned_names).unwrap_or_default())?;
    let mut inputs: Vec<PathBuf> = Vec::new();
    if let Some(system) = system {
        let folder = system.parent().map(Path::to_path_buf).unwrap_or_default();
        inputs.push(system.to_path_buf());
        if let Some(spec) = spec {
            inputs.push(folder.join(spec.computing.graph.get_ref()));
            inputs.extend(spec.units.iter().map(|u| folder.join(u.plant.get_ref())));
        }
    }
    let inputs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    refuse_same_files(&inputs, &[Out::Dir(&dir)])?;
    Ok(dir)
}

/// Write every file of an outcome into the folder, swapped in whole; returns the report's path.
fn write_all(o: &Outcome, dir: &OutDir) -> Result<PathBuf> {
    let mut out = dir.stage()?;
    out.write_json(
        "paths.json",
        &dyndiag_graph::export::PathsDocument::new(&o.graph, &o.cover),
    )?;
    out.write_json("model.json", &o.doc)?;
    let svg = dyndiag_render::graph_svg(
        &o.graph,
        &o.cover.paths,
        &dyndiag_render::RenderOptions::default(),
    );
    out.write_bytes("figure2.svg", svg.as_bytes())?;
    if let Some(l) = &o.live {
        out.write_json("live.json", l)?;
    }
    for (i, u) in o.units.iter().enumerate() {
        crate::evaluate::write_results(&mut out, &unit_suffix(i, o.units.len()), &u.results)?;
    }
    // The report, built once and rendered twice; the Markdown links to the drawings written above.
    let files = |d: Drawing| -> Option<String> {
        let unit = |i: usize| crate::evaluate::result_names(&unit_suffix(i, o.units.len()));
        match d {
            Drawing::Graph => Some("figure2.svg".into()),
            Drawing::Timeline => None,
            Drawing::ErrorProbability(i) => Some(unit(i)[2].clone()),
            Drawing::Banks(i) => Some(unit(i)[3].clone()),
        }
    };
    let report = dyndiag_report::build(o, &files);
    out.write_bytes("report.md", dyndiag_report::markdown::render(&report).as_bytes())?;
    out.write_bytes("report.html", dyndiag_report::html::render(&report).as_bytes())?;
    out.commit()?;
    Ok(dir.path().join("report.html"))
}

fn summary(o: &Outcome, report: &Path) -> Result<()> {
    let mut w = std::io::stdout().lock();
    writeln!(w, "dyndiag: {}", o.spec.name)?;
    writeln!(w)?;
    // The paper's numbers only beside the paper's own example (the AUV software).
    match dyndiag_report::build::paper_comparison(o) {
        Some(rows) => {
            writeln!(w, "{:<44} {:>8} {:>22}", "", "paper", "dyndiag")?;
            for (what, paper, ours) in rows {
                writeln!(w, "{what:<44} {paper:>8} {ours:>22}")?;
            }
        }
        None => {
            for (what, ours) in dyndiag_report::build::system_numbers(o) {
                writeln!(w, "{what:<44} {ours:>22}")?;
            }
        }
    }
    let r = &o.resolution;
    writeln!(w)?;
    writeln!(
        w,
        "{} computational paths; localisation: {} of {} exchanges told apart, largest ambiguity group {}",
        o.cover.paths.len(),
        r.unique,
        r.edges,
        r.largest()
    )?;
    if let Some(l) = &o.live {
        writeln!(w)?;
        crate::live::print_report(&mut w, l)?;
    }
    for u in &o.units {
        writeln!(w)?;
        writeln!(w, "{} (hosted by {}):", u.plant.name, u.host)?;
        crate::evaluate::print_table(&mut w, &u.results)?;
    }
    writeln!(w)?;
    writeln!(w, "report: {}", report.display())?;
    Ok(())
}

/// `dyndiag run SYSTEM --out DIR`.
pub fn run(system: &Path, out: &Path) -> Result<()> {
    let text =
        std::fs::read_to_string(system).with_context(|| format!("cannot read {}", system.display()))?;
    let spec = SystemSpec::parse(&system.display().to_string(), &text).ok();
    let out = plan_output(Some(system), spec.as_ref(), out)?;
    let dir = system.parent().map(Path::to_path_buf).unwrap_or_default();
    let resolve = |name: &str| -> Result<(String, String), String> {
        let path = dir.join(name);
        std::fs::read_to_string(&path)
            .map(|t| (path.display().to_string(), t))
            .map_err(|e| format!("cannot read {}: {e}", path.display()))
    };
    let progress = Progress::new("run");
    let o = run_system(
        &system.display().to_string(),
        &text,
        &resolve,
        Some(&udp_runner),
        &|line| stage(&progress, line),
        &|done, total| progress.runs(done, total),
    )?;
    progress.finish();
    drop(progress);
    let report = write_all(&o, &out)?;
    summary(&o, &report)
}

/// `dyndiag demo`: `run` on the built-in AUV system.
pub fn demo(out: &Path) -> Result<()> {
    let sys = dyndiag_examples::AUV_SYSTEM;
    let spec = SystemSpec::parse(sys.path, sys.text).ok();
    let out = plan_output(None, spec.as_ref(), out)?;
    let resolve = |name: &str| -> Result<(String, String), String> {
        dyndiag_examples::builtin(name)
            .map(|f| (f.path.to_string(), f.text.to_string()))
            .ok_or_else(|| format!("{name}: not a built-in example file"))
    };
    let progress = Progress::new("demo");
    let o = run_system(
        sys.path,
        sys.text,
        &resolve,
        Some(&udp_runner),
        &|line| stage(&progress, line),
        &|done, total| progress.runs(done, total),
    )?;
    progress.finish();
    drop(progress);
    let report = write_all(&o, &out)?;
    summary(&o, &report)
}
