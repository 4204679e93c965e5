//! `dyndiag live`: the parallel model at run time in a live system, with faults injected.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow, bail};
use dyndiag_live::faults::parse;
use dyndiag_live::live::{LiveConfig, run_inproc, run_lockstep};
use dyndiag_live::report::Report;
use dyndiag_parallel::chain::WordDims;

use crate::output::{Progress, files, refuse_same_files, write_atomic, write_json};

/// Options of `dyndiag live`.
pub struct LiveArgs {
    pub input: PathBuf,
    pub transport: String,
    pub periods: u64,
    pub seed: u64,
    pub inject: Vec<String>,
    pub json: Option<PathBuf>,
    pub dims: WordDims,
    pub jitter_us: u64,
    pub stall_timeout_ms: u64,
    pub key_file: Option<PathBuf>,
    pub ports_file: Option<PathBuf>,
    pub no_model: bool,
    pub max_len: Option<usize>,
}

/// Load a graph (and synthesise its model) or a model file.
fn model_of(
    input: &Path,
    dims: WordDims,
    seed: u64,
    max_len: Option<usize>,
    progress: &Progress,
) -> Result<dyndiag_parallel::synth::ParallelModel> {
    if input.extension().and_then(|e| e.to_str()) == Some("json") {
        if let Some(n) = max_len {
            bail!(
                "--max-length {n}: {} is a model file, whose chains are fixed; give the graph to synthesise its model with paths of at most {n} modules",
                input.display()
            );
        }
        let text =
            std::fs::read_to_string(input).map_err(|e| anyhow!("cannot read {}: {e}", input.display()))?;
        return Ok(dyndiag_parallel::export::from_json(&input.display().to_string(), &text)?.1);
    }
    Ok(crate::model::build(
        input,
        &dyndiag_graph::load(input).map_err(|d| anyhow!("{d}"))?,
        (dims, seed, max_len),
        progress,
    )?
    .model)
}

pub fn live(a: &LiveArgs) -> Result<()> {
    let inputs: Vec<&Path> = [Some(a.input.as_path()), a.key_file.as_deref()]
        .into_iter()
        .flatten()
        .collect();
    refuse_same_files(&inputs, &files(&[a.json.as_deref(), a.ports_file.as_deref()]))?;
    // The flags first: nothing is synthesised for a run that cannot start.
    if !matches!(a.transport.as_str(), "udp" | "inproc" | "lockstep") {
        bail!("--transport {:?}: expected udp, inproc or lockstep", a.transport);
    }
    dyndiag_live::live::check_periods(a.periods).map_err(|e| anyhow!("--periods {}: {e}", a.periods))?;
    let max_jitter = dyndiag_live::live::MAX_JITTER_US;
    if a.jitter_us > max_jitter {
        bail!(
            "--jitter-us {}: more than the limit of {max_jitter} µs (docs/runtime.md)",
            a.jitter_us
        );
    }
    let progress = Progress::new("live");
    let model = model_of(&a.input, a.dims, a.seed, a.max_len, &progress)?;
    let specs = a
        .inject
        .iter()
        .map(|s| parse(s, &model.modules, &model.edges))
        .collect::<Result<Vec<_>, _>>()?;
    let key = match &a.key_file {
        Some(f) => Some(dyndiag_live::secure::Key::from_file(f).map_err(|e| anyhow!(e))?),
        None => None,
    };
    if key.is_some() && a.transport != "udp" {
        bail!("--key-file: only the udp transport authenticates datagrams");
    }
    let cfg = LiveConfig {
        periods: a.periods,
        seed: a.seed,
        jitter_us: a.jitter_us,
        stall_timeout_ms: a.stall_timeout_ms,
        model: !a.no_model,
        ..LiveConfig::default()
    };
    progress.stage(&format!("running {} periods over {}", a.periods, a.transport));
    let report = match a.transport.as_str() {
        "inproc" => run_inproc(&model, &specs, &cfg),
        "lockstep" => run_lockstep(&model, &specs, &cfg),
        "udp" => {
            let exe = std::env::current_exe()?;
            let work = std::env::temp_dir();
            let opts = dyndiag_live::process::UdpOptions {
                key: key.clone(),
                ports_file: a.ports_file.clone(),
                write_file: Some(|path, bytes| write_atomic(path, bytes).map_err(|e| format!("{e:#}"))),
            };
            dyndiag_live::process::run_udp_with(&model, &specs, &cfg, &exe, &work, &opts)
                .map_err(|e| anyhow!(e))?
        }
        other => bail!("--transport {other:?}: expected udp, inproc or lockstep"),
    };
    progress.finish();
    drop(progress);
    if a.json.as_deref() != Some(Path::new("-")) {
        print_report(&mut io::stdout().lock(), &report)?;
    }
    if let Some(file) = &a.json {
        write_json(file, &report)?;
    }
    Ok(())
}

pub fn print_report(out: &mut impl Write, r: &Report) -> io::Result<()> {
    writeln!(out, "verdict: {}", r.verdict)?;
    writeln!(
        out,
        "live run ({}): {} periods, {} exchanges in {:.2} s ({:.0} exchanges/s), parallel model {}, full test cycle {} periods",
        r.transport,
        r.periods,
        r.exchanges,
        r.seconds,
        r.exchanges as f64 / r.seconds.max(1e-9),
        if r.model { "on" } else { "off" },
        r.full_test_cycle
    )?;
    writeln!(
        out,
        "responses: {} checked, {} wrong, {} not checked (voided by an outage)",
        r.responses_checked, r.addressing_failures, r.responses_voided
    )?;
    if !r.faults_injected.is_empty() {
        writeln!(out, "injected: {}", r.faults_injected.join(", "))?;
        match (r.first_detection_period, r.detection_latency) {
            (Some(p), Some(d)) => writeln!(
                out,
                "first evidence in period {p}, {d} periods after the fault started"
            )?,
            _ => writeln!(out, "no evidence of the injected fault")?,
        }
        if r.false_alarms > 0 {
            writeln!(
                out,
                "wrong responses before the fault started (false alarms): {}",
                r.false_alarms
            )?;
        }
    }
    if !r.suspects.is_empty() {
        let s: Vec<String> = r.suspects.iter().map(|[a, b]| format!("{a}->{b}")).collect();
        writeln!(out, "suspected exchanges: {}", s.join(", "))?;
    }
    if !r.suspect_modules.is_empty() {
        writeln!(out, "suspected modules: {}", r.suspect_modules.join(", "))?;
    }
    for o in &r.outages {
        let until = o.until.map_or("never re-admitted".to_string(), |u| {
            format!("re-admitted at period {u}")
        });
        writeln!(
            out,
            "outage: {} ({}) from period {}, {until}",
            o.module, o.cause, o.from
        )?;
    }
    for o in &r.observations {
        writeln!(
            out,
            "observed: {} {}->{} from {} in {} periods ({}..{})",
            o.kind, o.exchange[0], o.exchange[1], o.sender, o.count, o.periods[0], o.periods[1]
        )?;
    }
    let j = r.rejected;
    if j.forged + j.replayed + j.malformed > 0 {
        writeln!(
            out,
            "rejected datagrams: {} forged, {} replayed, {} malformed",
            j.forged, j.replayed, j.malformed
        )?;
    }
    Ok(())
}
