//! Running every level of a system.

use dyndiag_campaign::{CampaignOptions, Results, evaluate};
use dyndiag_graph::{InformationGraph, PathCover};
use dyndiag_live::live::{LiveConfig, run_inproc};
use dyndiag_parallel::chain::WordDims;
use dyndiag_parallel::export::ModelDoc;
use dyndiag_parallel::localise::{Resolution, resolution};
use dyndiag_parallel::pipeline::{Built, Stage, build_with_progress};
use dyndiag_parallel::synth::{ParallelModel, SynthOptions};
use dyndiag_parallel::verify::VerifyReport;
use dyndiag_plant::Plant;

use crate::system::{SystemError, SystemSpec, line_of};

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
}

/// Returns the file name and text of a file a system description refers to.
pub type Resolver<'a> = &'a dyn Fn(&str) -> Result<(String, String), String>;

/// Runs the live level over another transport (the caller can start processes; `inproc` is built in).
pub type LiveRunner<'a> = &'a dyn Fn(
    &ParallelModel,
    &[dyndiag_live::faults::FaultSpec],
    &LiveConfig,
) -> Result<dyndiag_live::report::Report, String>;

/// Run every level of the system described by `text` (file name `file`); `resolve(name)` returns the
/// file name and text of a file the description refers to. `udp` runs a live level with transport
/// `udp` (the caller starts the processes). `progress` receives one line per stage, `runs` the
/// campaigns' (done, total) runs as they finish (from the worker threads).
pub fn run_system(
    file: &str,
    text: &str,
    resolve: Resolver<'_>,
    udp: Option<LiveRunner<'_>>,
    progress: &dyn Fn(&str),
    runs: &(dyn Fn(usize, usize) + Sync),
) -> Result<Outcome, SystemError> {
    let spec = SystemSpec::parse(file, text)?;
    let err = |key: &str, at: usize, message: String| SystemError {
        file: file.to_string(),
        line: line_of(text, at),
        key: key.to_string(),
        message,
    };
    let g_at = spec.computing.graph.span().start;
    let (g_file, g_text) =
        resolve(spec.computing.graph.get_ref()).map_err(|e| err("computing.graph", g_at, e))?;
    let is_dot = g_file.ends_with(".dot") || g_file.ends_with(".gv");
    let graph = if is_dot {
        dyndiag_graph::parse_dot_graph(&g_file, &g_text)
    } else {
        dyndiag_graph::parse_toml(&g_file, &g_text)
    }
    .map_err(|d| err("computing.graph", g_at, d.to_string()))?;
    let opts = SynthOptions {
        dims: WordDims {
            state: spec.computing.link_dim,
            word: spec.computing.word_bits,
        },
        seed: spec.computing.seed,
        ..SynthOptions::default()
    };
    let Built {
        cover,
        model,
        verification,
        doc,
    } = build_with_progress(&graph, &opts, &|stage| {
        progress(match stage {
            Stage::Cover => "computational paths",
            Stage::Synthesis => "parallel model: links, tests, references",
            Stage::Verification => "fault simulation of the whole fault class",
        })
    })
    .map_err(|e| err("computing", 0, e.to_string()))?;
    let res = resolution(&model);
    let live = match &spec.computing.live {
        None => None,
        Some(l) => {
            progress("live run with the parallel model built in");
            let specs = l
                .inject
                .iter()
                .map(|s| dyndiag_live::faults::parse(s, &model.modules, &model.edges))
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| err("computing.live.inject", 0, e.to_string()))?;
            let cfg = LiveConfig {
                periods: l.periods,
                seed: spec.computing.seed,
                jitter_us: l.jitter_us,
                ..LiveConfig::default()
            };
            Some(match l.transport.as_str() {
                "inproc" => run_inproc(&model, &specs, &cfg),
                "udp" => match udp {
                    Some(run) => {
                        run(&model, &specs, &cfg).map_err(|e| err("computing.live.transport", 0, e))?
                    }
                    None => {
                        return Err(err(
                            "computing.live.transport",
                            0,
                            "udp is not available here".into(),
                        ));
                    }
                },
                other => {
                    return Err(err(
                        "computing.live.transport",
                        0,
                        format!("{other:?}: expected inproc or udp"),
                    ));
                }
            })
        }
    };
    let mut units = Vec::new();
    for (i, u) in spec.units.iter().enumerate() {
        let key = |k: &str| format!("units[{i}].{k}");
        let host = u.host.get_ref();
        if graph.module_id(host).is_none() {
            return Err(err(
                &key("host"),
                u.host.span().start,
                format!("{host:?} is not a module of the graph"),
            ));
        }
        let (p_file, p_text) =
            resolve(u.plant.get_ref()).map_err(|e| err(&key("plant"), u.plant.span().start, e))?;
        let plant = Plant::from_toml(&p_file, &p_text)
            .map_err(|d| err(&key("plant"), u.plant.span().start, d.to_string()))?;
        progress(&format!("observer banks of {}: Monte Carlo campaign", plant.name));
        let opts = CampaignOptions {
            runs: u.runs.max(1),
            seed: u.seed,
            ..CampaignOptions::default()
        };
        let results = evaluate(&plant, &opts, runs)
            .map_err(|e| err(&key("plant"), u.plant.span().start, e.to_string()))?;
        units.push(UnitOutcome {
            host: host.clone(),
            plant,
            results,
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
