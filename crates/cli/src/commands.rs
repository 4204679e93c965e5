//! The subcommands: each resolves its inputs, calls the libraries and prints.

use std::io::{self, Write};
use std::path::Path;

use anyhow::{Result, anyhow};
use dyndiag_graph::export::PathsDocument;
use dyndiag_graph::scc::strongly_connected_components;
use dyndiag_graph::{BoundedCover, InformationGraph, PathCover, min_path_cover, min_path_cover_bounded};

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

/// The table of paths and the line that sums them up.
fn print_paths(
    out: &mut impl Write,
    g: &InformationGraph,
    paths: &[Vec<usize>],
    bound: Option<usize>,
) -> io::Result<()> {
    let width = paths.len().to_string().len().max(4);
    writeln!(out, "{:>width$}  {:>6}  modules", "path", "length")?;
    for (i, p) in paths.iter().enumerate() {
        let names: Vec<&str> = p.iter().map(|&m| g.name(m)).collect();
        writeln!(out, "{:>width$}  {:>6}  {}", i, p.len(), names.join(" -> "))?;
    }
    let lo = paths.iter().map(Vec::len).min().unwrap_or(0);
    let hi = paths.iter().map(Vec::len).max().unwrap_or(0);
    writeln!(out)?;
    let within = bound
        .map(|n| format!(" of at most {n} modules"))
        .unwrap_or_default();
    let total = match bound {
        Some(_) => format!(", {} in all", paths.iter().map(Vec::len).sum::<usize>()),
        None => String::new(),
    };
    writeln!(
        out,
        "{} paths{within} cover all {} exchanges of {} modules (shortest {} modules, longest {}{total}).",
        paths.len(),
        g.edges().len(),
        g.module_count(),
        lo,
        hi
    )
}

fn edge_names(g: &InformationGraph, edges: &[usize]) -> String {
    edges
        .iter()
        .map(|&e| {
            let (a, b) = g.edges()[e];
            format!("{}->{}", g.name(a), g.name(b))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

fn print_cover(out: &mut impl Write, g: &InformationGraph, cover: &PathCover) -> io::Result<()> {
    print_paths(out, g, &cover.paths, None)?;
    writeln!(
        out,
        "Minimum: no two of these {} exchanges lie on one path, so no cover has fewer paths:\n  {}",
        cover.certificate.len(),
        edge_names(g, &cover.certificate)
    )
}

fn print_bounded(out: &mut impl Write, g: &InformationGraph, cover: &BoundedCover) -> io::Result<()> {
    print_paths(out, g, &cover.paths, Some(cover.max_len))?;
    let cert = cover.certificate.len();
    let (Some(slots), Some(traversals)) = (cover.slot_bound, cover.traversal_bound) else {
        return writeln!(
            out,
            "Minimum: the minimum cover fits the bound; no two of these {cert} exchanges lie on one path, so no cover has fewer paths:\n  {}",
            edge_names(g, &cover.certificate)
        );
    };
    writeln!(
        out,
        "Lower bound: no cover by paths of at most {} modules has fewer than {} paths, the largest of",
        cover.max_len, cover.lower_bound
    )?;
    writeln!(
        out,
        "  {cert:>6}  unbounded minimum: no two of these exchanges lie on one path: {}",
        edge_names(g, &cover.certificate)
    )?;
    writeln!(
        out,
        "  {slots:>6}  slot bound: paths whose {} exchange positions hold every exchange where its distances from the inputs and outputs allow",
        cover.max_len - 1
    )?;
    writeln!(
        out,
        "  {traversals:>6}  traversal bound: paths whose {} exchanges each pay for the fewest traversals that many paths need",
        cover.max_len - 1
    )?;
    if cover.proved_minimum {
        writeln!(
            out,
            "Minimum: the {} paths meet the lower bound.",
            cover.paths.len()
        )
    } else {
        writeln!(
            out,
            "Not proved minimum: the {} paths are at most {} more than the minimum.",
            cover.paths.len(),
            cover.paths.len() - cover.lower_bound
        )
    }
}

/// `dyndiag paths`: the minimum cover, or with `max_len` a cover by paths of at most that many
/// modules with its lower bound.
pub fn paths(path: &Path, max_len: Option<usize>, json: Option<&Path>) -> Result<()> {
    refuse_same_files(&[path], &files(&[json]))?;
    let g = load_graph(path)?;
    let quiet = json == Some(Path::new("-"));
    let doc = match max_len {
        None => {
            let cover = min_path_cover(&g);
            if !quiet {
                print_cover(&mut io::stdout().lock(), &g, &cover)?;
            }
            PathsDocument::new(&g, &cover)
        }
        Some(n) => {
            let cover = bounded_cover(path, &g, n)?;
            if !quiet {
                print_bounded(&mut io::stdout().lock(), &g, &cover)?;
            }
            PathsDocument::bounded(&g, &cover)
        }
    };
    if let Some(file) = json {
        write_json(file, &doc)?;
    }
    Ok(())
}

/// The cover of `g` (read from `path`) by paths of at most `max_len` modules; the error names the file
/// and the flag.
pub fn bounded_cover(path: &Path, g: &InformationGraph, max_len: usize) -> Result<BoundedCover> {
    min_path_cover_bounded(g, max_len).map_err(|e| cover_error(path, max_len, &e))
}

/// `FILE: --max-length N: …`, with the bound to use when an edge does not fit.
pub fn cover_error(path: &Path, max_len: usize, e: &dyndiag_graph::CoverError) -> anyhow::Error {
    let hint = match e {
        dyndiag_graph::CoverError::EdgeTooFar { shortest, .. } => {
            format!(" (use --max-length {shortest} or more)")
        }
        dyndiag_graph::CoverError::TooShort { .. } => String::new(),
    };
    anyhow!("{}: --max-length {max_len}: {e}{hint}", path.display())
}
