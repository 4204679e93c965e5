//! Subcommands of the parallel model: synth, verify, localise.

use std::io::{self, Write};
use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use dyndiag_parallel::chain::WordDims;
use dyndiag_parallel::export::{ModelDoc, from_json};
use dyndiag_parallel::fault::FaultKind;
use dyndiag_parallel::localise::{localise, resolution};
use dyndiag_parallel::pipeline::{self, BuildError, BuildOptions, Built, Cover};
use dyndiag_parallel::synth::{ParallelModel, SynthError, SynthOptions};
use dyndiag_parallel::verify::{VerifyReport, verify};

use crate::output::{Progress, files, refuse_same_files, write_atomic, write_json};

/// The parallel model of the graph read from `graph` over its minimum path cover (or, with `max_len`,
/// a cover by paths of at most that many modules), verified and exported; errors name the flags
/// (`--link-dim`, `--word-bits`, `--max-length`) or the file. Each stage is a stage of `progress`.
pub fn build(
    graph: &Path,
    g: &dyndiag_graph::InformationGraph,
    (dims, seed, max_len): (WordDims, u64, Option<usize>),
    progress: &Progress,
) -> Result<Built<Cover>> {
    let opts = BuildOptions {
        synth: SynthOptions {
            dims,
            seed,
            ..SynthOptions::default()
        },
        max_len,
    };
    let stage = |s: pipeline::Stage| progress.stage(stage_name(s));
    let built = pipeline::build_with_options(g, &opts, &stage);
    progress.finish();
    built.map_err(|e| match e {
        BuildError::Cover(e) => crate::commands::cover_error(graph, max_len.unwrap_or(0), &e),
        BuildError::Synth(SynthError::Dims { state, word }) => anyhow!(
            "--link-dim {state} --word-bits {word}: need 1 <= word bits <= link dimension <= 64, the word bits dividing the link dimension"
        ),
        BuildError::Synth(e @ (SynthError::TooLarge { .. } | SynthError::KalmanTooLarge { .. })) => {
            let bound = if max_len.is_none() {
                "; --max-length bounds the chains' links"
            } else {
                ""
            };
            anyhow!("{}: {e} (--link-dim {}{bound})", graph.display(), dims.state)
        }
        BuildError::Synth(other) => anyhow!("{}: {other}", graph.display()),
    })
}

/// A stage of the model's construction, as progress names it.
pub fn stage_name(s: pipeline::Stage) -> &'static str {
    match s {
        pipeline::Stage::Cover => "computing the paths",
        pipeline::Stage::Synthesis => "synthesising the chains' links, tests and references",
        pipeline::Stage::Verification => "fault-simulating the whole fault class",
    }
}

pub fn synth(
    graph: &Path,
    dims: WordDims,
    seed: u64,
    max_len: Option<usize>,
    json: Option<&Path>,
) -> Result<()> {
    refuse_same_files(&[graph], &files(&[json]))?;
    let g = dyndiag_graph::load(graph).map_err(|d| anyhow!("{d}"))?;
    let s = build(graph, &g, (dims, seed, max_len), &Progress::new("synth"))?;
    if json != Some(Path::new("-")) {
        let mut out = io::stdout().lock();
        print_chains(&mut out, &s)?;
        if let Cover::Bounded(c) = &s.cover {
            writeln!(
                out,
                "paths of at most {} modules: {} chains, {} links in all; no cover by such paths has fewer than {} ({})",
                c.max_len,
                c.paths.len(),
                c.total_modules(),
                c.lower_bound,
                if c.proved_minimum {
                    "proved minimum"
                } else {
                    "not proved minimum"
                }
            )?;
        }
        writeln!(out)?;
        print_verification(&mut out, &s.verification)?;
        writeln!(out)?;
        print_resolution(&mut out, &s.model)?;
    }
    if let Some(file) = json {
        write_json(file, &s.doc)?;
    }
    Ok(())
}

pub fn print_chains<C>(out: &mut impl Write, s: &Built<C>) -> io::Result<()> {
    let m = &s.model;
    let d = &s.doc;
    writeln!(
        out,
        "Parallel model: {} chains, link dimensions d = {}, q = p = {}",
        m.chains.len(),
        m.dims.state,
        m.dims.word
    )?;
    writeln!(out)?;
    writeln!(
        out,
        "{:>5}  {:>5}  {:>8}  {:>5}  {:>4}  {:>4}  {:>6}  {:>5}  {:>7}  path",
        "chain", "links", "sessions", "state", "ctrl", "obs", "faults", "tests", "periods"
    )?;
    for ((c, cd), counts) in m.chains.iter().zip(&d.chains).zip(&s.verification.by_chain) {
        let yes = |b: Option<bool>| if b == Some(true) { "yes" } else { "NO" };
        let path: Vec<&str> = c.path.iter().map(|&x| m.modules[x].as_str()).collect();
        writeln!(
            out,
            "{:>5}  {:>5}  {:>8}  {:>5}  {:>4}  {:>4}  {:>6}  {:>5}  {:>7}  {}",
            c.id,
            c.len(),
            c.sessions(),
            c.state_dim(),
            yes(cd.controllable),
            yes(cd.observable),
            counts.faults,
            m.tests[c.id].len(),
            m.tests[c.id].iter().map(|t| t.len()).sum::<usize>(),
            path.join(" -> ")
        )?;
    }
    let sum = &d.summary;
    writeln!(out)?;
    writeln!(
        out,
        "total: {} chains, {} sessions per period, state dimension {}, {} tests ({} periods), {} test and reference sequences",
        sum.chains, sum.sessions, sum.state_dim, sum.tests, sum.test_periods, sum.sequences
    )?;
    writeln!(
        out,
        "counting policy: one test = (chain, shift 0, input words) from the zero state; run under every shift as well: {} tests",
        sum.tests_all_shifts
    )
}

pub fn print_verification(out: &mut impl Write, r: &VerifyReport) -> io::Result<()> {
    writeln!(
        out,
        "{:<26} {:>8} {:>9} {:>13} {:>7}",
        "fault kind", "faults", "detected", "undetectable", "missed"
    )?;
    for kind in FaultKind::ALL {
        if let Some(c) = r.by_kind.get(&kind) {
            writeln!(
                out,
                "{:<26} {:>8} {:>9} {:>13} {:>7}",
                kind.name(),
                c.faults,
                c.detected,
                c.undetectable,
                c.missed
            )?;
        }
    }
    let t = r.total();
    writeln!(
        out,
        "{:<26} {:>8} {:>9} {:>13} {:>7}",
        "total", t.faults, t.detected, t.undetectable, t.missed
    )?;
    let m = &r.misroute_other_chain;
    writeln!(
        out,
        "{:<26} {:>8} {:>9} {:>13} {:>7}   (as lost exchanges of the sending chain)",
        "misroute to other chain", m.faults, m.detected, m.undetectable, m.missed
    )?;
    if !r.reference_mismatches.is_empty() {
        writeln!(
            out,
            "reference mismatches (chain, test, period): {:?}",
            r.reference_mismatches
        )?;
    }
    Ok(())
}

pub fn print_resolution(out: &mut impl Write, m: &ParallelModel) -> io::Result<()> {
    let r = resolution(m);
    writeln!(
        out,
        "localisation: {} of {} exchanges are told apart by their chain signature; largest ambiguity group: {} exchanges",
        r.unique,
        r.edges,
        r.largest()
    )?;
    for g in r.groups.iter().filter(|g| g.len() > 1) {
        let names: Vec<String> = g
            .iter()
            .map(|&e| format!("{}->{}", m.modules[m.edges[e].0], m.modules[m.edges[e].1]))
            .collect();
        writeln!(out, "  ambiguity group: {}", names.join(", "))?;
    }
    Ok(())
}

fn load_model(path: &Path) -> Result<(ModelDoc, ParallelModel)> {
    let text = std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    Ok(from_json(&path.display().to_string(), &text)?)
}

pub fn verify_cmd(path: &Path, json: Option<&Path>) -> Result<()> {
    refuse_same_files(&[path], &files(&[json]))?;
    let (doc, model) = load_model(path)?;
    let progress = Progress::new("verify");
    progress.stage("fault-simulating the whole fault class");
    let report = verify(&model);
    progress.finish();
    drop(progress);
    let summary = dyndiag_parallel::export::summary(&model, &report);
    if json != Some(Path::new("-")) {
        let mut out = io::stdout().lock();
        writeln!(
            out,
            "{}: {} chains, state dimension {}, {} tests ({} periods)",
            path.display(),
            summary.chains,
            summary.state_dim,
            summary.tests,
            summary.test_periods
        )?;
        writeln!(out)?;
        print_verification(&mut out, &report)?;
        if doc.summary.missed != summary.missed || doc.summary.faults != summary.faults {
            writeln!(
                out,
                "note: the file's summary says {} faults, {} missed; verification finds {} and {}",
                doc.summary.faults, doc.summary.missed, summary.faults, summary.missed
            )?;
        }
    }
    if let Some(file) = json {
        write_json(file, &summary)?;
    }
    if !report.reference_mismatches.is_empty() {
        bail!(
            "verification failed: {} references are not the fault-free responses",
            report.reference_mismatches.len()
        );
    }
    if summary.missed > 0 {
        bail!(
            "verification failed: {} detectable faults are detected by no test",
            summary.missed
        );
    }
    Ok(())
}

/// A list of chain ids, as given to `--failed`.
#[derive(Clone, Debug)]
pub struct ChainIds(pub Vec<usize>);

/// Parse `3,7,12` (chain ids).
pub fn parse_failed(s: &str) -> Result<ChainIds, String> {
    s.split(',')
        .map(str::trim)
        .filter(|x| !x.is_empty())
        .map(|x| {
            x.parse::<usize>()
                .map_err(|_| format!("{x:?} is not a chain number"))
        })
        .collect::<Result<_, _>>()
        .map(ChainIds)
}

pub fn localise_cmd(path: &Path, failed: Option<&[usize]>, json: Option<&Path>) -> Result<()> {
    refuse_same_files(&[path], &files(&[json]))?;
    let (_, model) = load_model(path)?;
    let Some(failed) = failed else {
        print_resolution(&mut io::stdout().lock(), &model)?;
        return Ok(());
    };
    if let Some(&bad) = failed.iter().find(|&&c| c >= model.chains.len()) {
        bail!(
            "--failed {bad}: no such chain: {} has {}",
            path.display(),
            match model.chains.len() {
                0 => "no chains".to_string(),
                1 => "one chain, 0".to_string(),
                n => format!("{n} chains, 0 to {}", n - 1),
            }
        );
    }
    let l = localise(&model, failed);
    let edge = |e: usize| {
        [
            model.modules[model.edges[e].0].clone(),
            model.modules[model.edges[e].1].clone(),
        ]
    };
    if json != Some(Path::new("-")) {
        let mut out = io::stdout().lock();
        let fmt = |es: &[usize]| {
            es.iter()
                .map(|&e| edge(e).join("->"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        if l.edges.is_empty() && l.modules.is_empty() {
            writeln!(
                out,
                "no single exchange or module fails exactly chains {failed:?}"
            )?;
        } else {
            writeln!(out, "exchanges consistent with the syndrome: {}", fmt(&l.edges))?;
            let mods: Vec<&str> = l.modules.iter().map(|&m| model.modules[m].as_str()).collect();
            writeln!(out, "modules consistent with the syndrome: {}", mods.join(", "))?;
        }
        if !l.partial.is_empty() {
            writeln!(
                out,
                "exchanges explaining part of the syndrome: {}",
                fmt(&l.partial)
            )?;
        }
    }
    if let Some(file) = json {
        let v = serde_json::json!({
            "format": "dyndiag.localisation.v1",
            "failed": failed,
            "edges": l.edges.iter().map(|&e| edge(e)).collect::<Vec<_>>(),
            "modules": l.modules.iter().map(|&m| &model.modules[m]).collect::<Vec<_>>(),
            "partial": l.partial.iter().map(|&e| edge(e)).collect::<Vec<_>>(),
        });
        write_json(file, &v)?;
    }
    Ok(())
}

/// `dyndiag render`: the graph with its computational paths (from a graph file: the minimum cover;
/// from a model file: its chains), as SVG and/or DOT.
pub fn render_cmd(input: &Path, svg: Option<&Path>, dot: Option<&Path>) -> Result<()> {
    if svg.is_none() && dot.is_none() {
        bail!("nothing to write: give --svg FILE and/or --dot FILE");
    }
    refuse_same_files(&[input], &files(&[svg, dot]))?;
    let is_model = input.extension().and_then(|e| e.to_str()) == Some("json");
    let (g, paths) = if is_model {
        let (_, model) = load_model(input)?;
        let g = dyndiag_graph::InformationGraph::from_indices(
            model.modules.clone(),
            model.inputs.clone(),
            model.outputs.clone(),
            model.edges.clone(),
        )
        .map_err(|d| anyhow!("{}: {d}", input.display()))?;
        let paths = model.chains.iter().map(|c| c.path.clone()).collect();
        (g, paths)
    } else {
        let g = dyndiag_graph::load(input).map_err(|d| anyhow!("{d}"))?;
        let paths = dyndiag_graph::min_path_cover(&g).paths;
        (g, paths)
    };
    if let Some(file) = svg {
        let text = dyndiag_render::graph_svg(&g, &paths, &dyndiag_render::RenderOptions::default());
        write_atomic(file, text.as_bytes())?;
    }
    if let Some(file) = dot {
        write_atomic(file, dyndiag_render::graph_dot(&g, &paths).as_bytes())?;
    }
    Ok(())
}
