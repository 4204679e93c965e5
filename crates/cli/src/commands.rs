//! The subcommands: each resolves its inputs, calls the libraries and prints.

use std::io::{self, Write};
use std::path::Path;

use anyhow::{Result, anyhow};
use dyndiag_graph::export::PathsDocument;
use dyndiag_graph::scc::strongly_connected_components;
use dyndiag_graph::{InformationGraph, PathCover, min_path_cover};

use crate::output::{files, refuse_same_files, write_json};

fn load_graph(path: &Path) -> Result<InformationGraph> {
    dyndiag_graph::load(path).map_err(|d| anyhow!("{d}"))
}

/// Modules in cycles: the number of strongly connected components with more than one module.
fn feedback_loops(g: &InformationGraph) -> usize {
    let comps = strongly_connected_components(g);
    let mut size = vec![0usize; comps.count];
    comps.component.iter().for_each(|&c| size[c] += 1);
    size.iter().filter(|&&s| s > 1).count()
}

pub fn check(path: &Path) -> Result<()> {
    let g = load_graph(path)?;
    let mut out = io::stdout().lock();
    writeln!(
        out,
        "{}: valid information graph: {} modules, {} exchanges, {} inputs, {} outputs, {} feedback loop(s)",
        path.display(),
        g.module_count(),
        g.edges().len(),
        g.inputs().len(),
        g.outputs().len(),
        feedback_loops(&g)
    )?;
    Ok(())
}

fn print_cover(out: &mut impl Write, g: &InformationGraph, cover: &PathCover) -> io::Result<()> {
    let width = cover.paths.len().to_string().len().max(4);
    writeln!(out, "{:>width$}  {:>6}  modules", "path", "length")?;
    for (i, p) in cover.paths.iter().enumerate() {
        let names: Vec<&str> = p.iter().map(|&m| g.name(m)).collect();
        writeln!(out, "{:>width$}  {:>6}  {}", i, p.len(), names.join(" -> "))?;
    }
    let (lo, hi) = cover.length_range().unwrap_or((0, 0));
    writeln!(out)?;
    writeln!(
        out,
        "{} paths cover all {} exchanges of {} modules (shortest {} modules, longest {}).",
        cover.paths.len(),
        g.edges().len(),
        g.module_count(),
        lo,
        hi
    )?;
    let cert: Vec<String> = cover
        .certificate
        .iter()
        .map(|&e| {
            let (a, b) = g.edges()[e];
            format!("{}->{}", g.name(a), g.name(b))
        })
        .collect();
    writeln!(
        out,
        "Minimum: no two of these {} exchanges lie on one path, so no cover has fewer paths:\n  {}",
        cert.len(),
        cert.join(", ")
    )
}

pub fn paths(path: &Path, json: Option<&Path>) -> Result<()> {
    refuse_same_files(&[path], &files(&[json]))?;
    let g = load_graph(path)?;
    let cover = min_path_cover(&g);
    if json != Some(Path::new("-")) {
        print_cover(&mut io::stdout().lock(), &g, &cover)?;
    }
    if let Some(file) = json {
        write_json(file, &PathsDocument::new(&g, &cover))?;
    }
    Ok(())
}
