//! Running every level of a system.

use dyndiag_campaign::{CampaignError, CampaignOptions, Results, evaluate};
use dyndiag_graph::{InformationGraph, PathCover};
use dyndiag_live::live::{LiveConfig, run_inproc};
use dyndiag_parallel::chain::WordDims;
use dyndiag_parallel::export::ModelDoc;
use dyndiag_parallel::localise::{Resolution, resolution};
use dyndiag_parallel::pipeline::{Built, Stage, build_over_cover};
use dyndiag_parallel::synth::{ParallelModel, SynthError, SynthOptions};
use dyndiag_parallel::verify::VerifyReport;
use dyndiag_plant::Plant;

use crate::spec::{SystemError, SystemErrors, SystemSpec};

/// What every level produced.
pub struct Outcome {
    /// The system description.
    pub spec: SystemSpec,
    /// The information graph.
    pub graph: InformationGraph,
    /// Its minimum path cover.
    pub cover: PathCover,
    /// The parallel model.
    pub model: ParallelModel,
    /// Its verification.
    pub verification: VerifyReport,
    /// Its export.
    pub doc: ModelDoc,
    /// The diagnostic resolution.
    pub resolution: Resolution,
    /// The live run, if the system asks for one.
    pub live: Option<dyndiag_live::report::Report>,
    /// Each dynamic unit: its host, plant and campaign.
    pub units: Vec<UnitOutcome>,
}

/// One dynamic unit's outcome.
pub struct UnitOutcome {
    /// The hosting module.
    pub host: String,
    /// The plant.
    pub plant: Plant,
    /// The campaign's results.
    pub results: Results,
    /// What the outlook predicted for the campaign's grid before it ran
    /// ([`dyndiag_functional::outlook`]); empty where it could not be computed.
    pub outlook: Vec<dyndiag_functional::outlook::BankOutlook>,
}

/// Returns the file name and text of a file a system description refers to.
pub type Resolver<'a> = &'a dyn Fn(&str) -> Result<(String, String), String>;

/// Runs the live level over another transport (the caller can start processes; `inproc` is built in).
pub type LiveRunner<'a> = &'a dyn Fn(
    &ParallelModel,
    &[dyndiag_live::faults::FaultSpec],
    &LiveConfig,
) -> Result<dyndiag_live::report::Report, String>;

/// A system file and every file it names, read and checked ([`check_system`]).
pub struct Checked {
    /// The system description.
    pub spec: SystemSpec,
    /// Its information graph.
    pub graph: InformationGraph,
    /// The graph's minimum path cover (its chains are within the parallel model's size limit).
    pub cover: PathCover,
    /// The faults the live run injects.
    pub faults: Vec<dyndiag_live::faults::FaultSpec>,
    /// Each unit's plant.
    pub plants: Vec<Plant>,
}

/// Where a system file's problems are: the file, its text and its keys' offsets.
struct Locator<'a> {
    file: &'a str,
    text: &'a str,
}

impl Locator<'_> {
    fn at(&self, spec: &SystemSpec, key: &str, message: impl Into<String>) -> SystemError {
        SystemError::at(self.file, self.text, spec.offset_of(key), key, message)
    }
}

/// A file named by the system file has problems: a line for the key, then the file's own.
fn named_file_problems(what: &str, file: &str, problems: impl std::fmt::Display) -> String {
    format!("{what} {file} has problems:\n{problems}")
}

/// The campaign options of a unit: its runs and seed, the rest as the campaign's defaults.
pub fn unit_options(u: &crate::spec::UnitSpec) -> CampaignOptions {
    CampaignOptions {
        runs: u.runs,
        seed: u.seed,
        ..CampaignOptions::default()
    }
}

/// A unit's campaign error, as a problem of the system file (the key at fault).
fn unit_error(
    loc: &Locator<'_>,
    spec: &SystemSpec,
    i: usize,
    plant: &Plant,
    opts: &CampaignOptions,
    e: CampaignError,
) -> SystemError {
    let key = |k: &str| format!("units[{i}].{k}");
    let list = |v: &[f64]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>().join(", ");
    match e {
        CampaignError::BadOption {
            option: "runs",
            message,
            ..
        } => loc.at(spec, &key("runs"), message),
        CampaignError::BadOption { message, .. } => loc.at(
            spec,
            &key("plant"),
            format!(
                "the campaign's grid (fault sizes {}, disturbance levels {}): {message}",
                list(&opts.faults),
                list(&opts.disturbances)
            ),
        ),
        CampaignError::TooLarge(m) => loc.at(spec, &key("runs"), format!("{}: {m}", plant.file())),
        CampaignError::Bank(b) => loc.at(spec, &key("plant"), plant.bank_named_at(b.bank()).error(b)),
        other => loc.at(spec, &key("plant"), format!("{}: {other}", plant.file())),
    }
}

/// Check a system file and every file it names, before anything runs: every key (types, ranges,
/// limits), the graph (read and validated; its chains within the parallel model's size limit at the
/// file's link dimensions), the live run (transport — `udp` only when `udp_available` — periods,
/// jitter, the fault specs against the graph), and every unit (its host a module of the graph, its
/// plant read and validated, its campaign's options and memory planned and every bank designed at
/// every cell). Every problem found is returned, with the line, column and key path of the key at
/// fault; a problem in a named file adds that file's own diagnostics.
pub fn check_system(
    file: &str,
    text: &str,
    resolve: Resolver<'_>,
    udp_available: bool,
) -> Result<Checked, SystemErrors> {
    let spec = SystemSpec::parse(file, text)?;
    let loc = Locator { file, text };
    let mut errors = Vec::new();
    let c = &spec.computing;
    let graph = match resolve(c.graph.get_ref()) {
        Err(e) => {
            errors.push(loc.at(&spec, "computing.graph", e));
            None
        }
        Ok((g_file, g_text)) => {
            let is_dot = g_file.ends_with(".dot") || g_file.ends_with(".gv");
            let read = if is_dot {
                dyndiag_graph::parse_dot_graph(&g_file, &g_text)
            } else {
                dyndiag_graph::parse_toml(&g_file, &g_text)
            };
            match read {
                Ok(g) => Some((g_file, g)),
                Err(d) => {
                    errors.push(loc.at(
                        &spec,
                        "computing.graph",
                        named_file_problems("the graph", &g_file, d),
                    ));
                    None
                }
            }
        }
    };
    let dims = WordDims {
        state: c.link_dim,
        word: c.word_bits,
    };
    let dims_key = if spec.at.contains_key("computing.word_bits") {
        "computing.word_bits"
    } else {
        "computing.link_dim"
    };
    let mut cover = None;
    if let Some((g_file, g)) = &graph {
        let cv = dyndiag_graph::min_path_cover(g);
        match dyndiag_parallel::synth::check_dims(&cv.paths, dims) {
            Ok(()) => cover = Some(cv),
            Err(SynthError::Dims { state, word }) => errors.push(loc.at(
                &spec,
                dims_key,
                format!(
                    "link_dim = {state}, word_bits = {word}: the word bits must divide the link dimension (1 <= word_bits <= link_dim <= 64)"
                ),
            )),
            Err(e) => errors.push(loc.at(
                &spec,
                if spec.at.contains_key("computing.link_dim") {
                    "computing.link_dim"
                } else {
                    "computing.graph"
                },
                format!("{g_file}: {e}"),
            )),
        }
    }
    let mut faults = Vec::new();
    if let Some(l) = &c.live {
        if l.transport == "udp" && !udp_available {
            errors.push(loc.at(
                &spec,
                "computing.live.transport",
                "\"udp\" is not available here (use \"inproc\")",
            ));
        }
        if let Some((_, g)) = &graph {
            for (i, s) in l.inject.iter().enumerate() {
                match dyndiag_live::faults::parse(s, g.modules(), g.edges()) {
                    Ok(f) => faults.push(f),
                    Err(e) => {
                        errors.push(loc.at(&spec, &format!("computing.live.inject[{i}]"), e.to_string()))
                    }
                }
            }
        }
    }
    let mut plants = Vec::new();
    for (i, u) in spec.units.iter().enumerate() {
        let key = |k: &str| format!("units[{i}].{k}");
        if let Some((_, g)) = &graph {
            let host = u.host.get_ref();
            if g.module_id(host).is_none() {
                errors.push(loc.at(
                    &spec,
                    &key("host"),
                    format!("{host:?} is not a module of the graph"),
                ));
            }
        }
        let plant = match resolve(u.plant.get_ref()) {
            Err(e) => {
                errors.push(loc.at(&spec, &key("plant"), e));
                continue;
            }
            Ok((p_file, p_text)) => match Plant::from_toml(&p_file, &p_text) {
                Ok(p) => p,
                Err(d) => {
                    errors.push(loc.at(
                        &spec,
                        &key("plant"),
                        named_file_problems("the plant file", &p_file, d),
                    ));
                    continue;
                }
            },
        };
        let opts = unit_options(u);
        match dyndiag_campaign::plan(&plant, &opts)
            .and_then(|_| dyndiag_campaign::check_designs(&plant, &opts))
        {
            Ok(()) => plants.push(plant),
            Err(e) => errors.push(unit_error(&loc, &spec, i, &plant, &opts, e)),
        }
    }
    match (graph, cover) {
        (Some((_, graph)), Some(cover)) if errors.is_empty() => Ok(Checked {
            spec,
            graph,
            cover,
            faults,
            plants,
        }),
        _ => {
            errors.sort_by_key(|e| (e.line, e.column));
            Err(SystemErrors(errors))
        }
    }
}

/// Run every level of the system described by `text` (file name `file`); `resolve(name)` returns the
/// file name and text of a file the description refers to. `udp` runs a live level with transport
/// `udp` (the caller starts the processes). `progress` receives one line per stage, `runs` the
/// campaigns' (done, total) runs as they finish (from the worker threads).
///
/// The whole description and every file it names are checked first ([`check_system`]): a problem
/// anywhere is reported, with the others, before any level runs.
pub fn run_system(
    file: &str,
    text: &str,
    resolve: Resolver<'_>,
    udp: Option<LiveRunner<'_>>,
    progress: &dyn Fn(&str),
    runs: &(dyn Fn(usize, usize) + Sync),
) -> Result<Outcome, SystemErrors> {
    progress("checking the system file and the files it names");
    let Checked {
        spec,
        graph,
        cover,
        faults,
        plants,
    } = check_system(file, text, resolve, udp.is_some())?;
    let loc = Locator { file, text };
    let opts = SynthOptions {
        dims: WordDims {
            state: spec.computing.link_dim,
            word: spec.computing.word_bits,
        },
        seed: spec.computing.seed,
        ..SynthOptions::default()
    };
    progress("computational paths");
    let Built {
        cover,
        model,
        verification,
        doc,
    } = build_over_cover(&graph, cover, &opts, &|stage| {
        progress(match stage {
            Stage::Cover => "computational paths",
            Stage::Synthesis => "parallel model: links, tests, references",
            Stage::Verification => "fault simulation of the whole fault class",
        })
    })
    .map_err(|e| loc.at(&spec, "computing", e.to_string()))?;
    let res = resolution(&model);
    let live = match &spec.computing.live {
        None => None,
        Some(l) => {
            progress("live run with the parallel model built in");
            let cfg = LiveConfig {
                periods: l.periods,
                seed: spec.computing.seed,
                jitter_us: l.jitter_us,
                ..LiveConfig::default()
            };
            Some(match (l.transport.as_str(), udp) {
                ("udp", Some(run)) => {
                    run(&model, &faults, &cfg).map_err(|e| loc.at(&spec, "computing.live.transport", e))?
                }
                _ => run_inproc(&model, &faults, &cfg),
            })
        }
    };
    let mut units = Vec::new();
    for (i, (u, plant)) in spec.units.iter().zip(plants).enumerate() {
        progress(&format!("observer banks of {}: Monte Carlo campaign", plant.name));
        let opts = unit_options(u);
        // The plan was checked with the system file; what it found questionable is said here.
        if let Ok(planned) = dyndiag_campaign::plan(&plant, &opts) {
            for w in &planned.warnings {
                progress(&format!("warning: {w}"));
            }
        }
        let results =
            evaluate(&plant, &opts, runs).map_err(|e| unit_error(&loc, &spec, i, &plant, &opts, e))?;
        let mut faults: Vec<f64> = Vec::new();
        let mut levels: Vec<f64> = Vec::new();
        for (f, d) in results.grid() {
            if !faults.contains(&f) {
                faults.push(f);
            }
            if !levels.contains(&d) {
                levels.push(d);
            }
        }
        let outlook = dyndiag_functional::outlook::outlook(&plant, &faults, &levels).unwrap_or_default();
        units.push(UnitOutcome {
            host: u.host.get_ref().clone(),
            plant,
            results,
            outlook,
        });
    }
    Ok(Outcome {
        spec,
        graph,
        cover,
        model,
        verification,
        doc,
        resolution: res,
        live,
        units,
    })
}
