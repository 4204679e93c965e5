//! `dyndiag run` and `dyndiag demo`: every level of a system, and the report.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use dyndiag_report::html::{report_html, report_md};
use dyndiag_report::run::{Outcome, run_system};

use crate::output::{write_atomic, write_json};

fn udp_runner(
    model: &dyndiag_parallel::synth::ParallelModel,
    specs: &[dyndiag_live::faults::FaultSpec],
    cfg: &dyndiag_live::live::LiveConfig,
) -> Result<dyndiag_live::report::Report, String> {
    let exe = std::env::current_exe().map_err(|e| e.to_string())?;
    dyndiag_live::process::run_udp(model, specs, cfg, &exe, &std::env::temp_dir())
}

fn progress(stage: &str) {
    let _ = writeln!(std::io::stderr(), "dyndiag: {stage} …");
}

/// Write every file of an outcome into `out`; returns the report's path.
fn write_all(o: &Outcome, out: &Path) -> Result<PathBuf> {
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    write_json(
        &out.join("paths.json"),
        &dyndiag_graph::export::PathsDocument::new(&o.graph, &o.cover),
    )?;
    write_json(&out.join("model.json"), &o.doc)?;
    let svg = dyndiag_render::graph_svg(
        &o.graph,
        &o.cover.paths,
        &dyndiag_render::RenderOptions::default(),
    );
    write_atomic(&out.join("figure2.svg"), svg.as_bytes())?;
    if let Some(l) = &o.live {
        write_json(&out.join("live.json"), l)?;
    }
    for (i, u) in o.units.iter().enumerate() {
        let suffix = if o.units.len() == 1 {
            String::new()
        } else {
            format!("-{i}")
        };
        crate::evaluate::write_results(out, &suffix, &u.results)?;
    }
    write_atomic(&out.join("report.md"), report_md(o).as_bytes())?;
    let report = out.join("report.html");
    write_atomic(&report, report_html(o).as_bytes())?;
    Ok(report)
}

fn summary(o: &Outcome, report: &Path) -> Result<()> {
    let mut w = std::io::stdout().lock();
    writeln!(w, "dyndiag: {}", o.spec.name)?;
    writeln!(w)?;
    writeln!(w, "{:<44} {:>8} {:>22}", "", "paper", "dyndiag")?;
    for (what, paper, ours) in dyndiag_report::html::comparison(o) {
        writeln!(w, "{what:<44} {paper:>8} {ours:>22}")?;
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
    let dir = system.parent().map(Path::to_path_buf).unwrap_or_default();
    let resolve = |name: &str| -> Result<(String, String), String> {
        let path = dir.join(name);
        std::fs::read_to_string(&path)
            .map(|t| (path.display().to_string(), t))
            .map_err(|e| format!("cannot read {}: {e}", path.display()))
    };
    let bar = crate::output::RunProgress::new();
    let o = run_system(
        &system.display().to_string(),
        &text,
        &resolve,
        Some(&udp_runner),
        &progress,
        &|done, total| bar.update(done, total),
    )?;
    let report = write_all(&o, out)?;
    summary(&o, &report)
}

/// `dyndiag demo`: `run` on the built-in AUV system.
pub fn demo(out: &Path) -> Result<()> {
    let sys = dyndiag_examples::AUV_SYSTEM;
    let resolve = |name: &str| -> Result<(String, String), String> {
        dyndiag_examples::builtin(name)
            .map(|f| (f.path.to_string(), f.text.to_string()))
            .ok_or_else(|| format!("{name}: not a built-in example file"))
    };
    let bar = crate::output::RunProgress::new();
    let o = run_system(
        sys.path,
        sys.text,
        &resolve,
        Some(&udp_runner),
        &progress,
        &|done, total| bar.update(done, total),
    )?;
    let report = write_all(&o, out)?;
    summary(&o, &report)
}
