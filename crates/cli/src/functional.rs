//! `dyndiag simulate` and `dyndiag design`: functional diagnosis of a plant with banks of observers.

use std::io::{self, Write};
use std::path::{Path, PathBuf};

use anyhow::{Result, anyhow, bail};
use dyndiag_functional::bank::{BankDesign, BankRun, design, run_bank};
use dyndiag_functional::kinds::{CsvField, fmt_vec, kind_of};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{
    Hypothesis, RunSettings, Simulator, Trajectory, fault_by_name, hypotheses,
};
use dyndiag_plant::Plant;

use crate::output::{files, refuse_same_files, write_atomic, write_with};

/// Read the plant of a command that simulates it or designs its banks (design, simulate, replay,
/// evaluate), of any number of inputs and outputs: refused, after reading, when its input signals
/// or noise settings do not match its inputs and outputs ([`Plant::require_channels`]; a plant as
/// read always matches), so that every input and output may be indexed.
pub fn load(path: &Path) -> Result<Plant> {
    let plant = Plant::load(path).map_err(|d| anyhow!("{d}"))?;
    plant.require_channels().map_err(|e| anyhow!(e))?;
    Ok(plant)
}

/// Options of `dyndiag simulate`.
pub struct SimulateArgs {
    pub plant: PathBuf,
    pub fault: Option<String>,
    pub fault_size: Option<f64>,
    pub disturbance_scale: f64,
    pub seed: u64,
    pub duration: Option<f64>,
    pub bank: Option<String>,
    pub csv: Option<PathBuf>,
    pub svg: Option<PathBuf>,
}

/// What `dyndiag simulate` holds per value of its CSV, at most: the observers' per-sample output it
/// comes from (their vectors, with allocation overhead), until the files are written (the CSV itself
/// is streamed). Measured: 29 B per value on the gravimeter example (91 columns, 2.6 KB per sample,
/// peak resident size over a run of 120 s minus one of 12 s).
pub const SIMULATE_BYTES_PER_VALUE: u64 = 64;

/// The header of the CSV of `simulate`: `t, u, y, x0…, truth`, then per bank `BANK.HYP.xhat0…,
/// BANK.HYP.residual` (Luenberger), `BANK.HYP.lo0…, BANK.HYP.hi0…, BANK.HYP.ylo, BANK.HYP.yhi,
/// BANK.HYP.consistent` (interval kinds) for each hypothesis, and `BANK.decision`.
///
/// A plant of several inputs or outputs has one column per input and one per output, named by the
/// channels' names ([`dyndiag_functional::replay::input_columns`], [`dyndiag_functional::replay::output_columns`]: `t, voltage, load, current, speed,
/// x0…`), and the columns of a bank that are per output carry the output's name after a dot:
/// `BANK.HYP.residual.OUT` (Luenberger), `BANK.HYP.ylo.OUT…, BANK.HYP.yhi.OUT…` (interval kinds,
/// every output's lower bound, then every output's upper bound); `BANK.HYP.consistent` is that of
/// every output at once. Names that coincide (a name with a dot can make two columns one name, a
/// channel may be named like a column) are an error.
fn csv_header(plant: &Plant, designs: &[BankDesign], hyps: &[Hypothesis]) -> Result<Vec<String>> {
    dyndiag_functional::replay::csv_header(plant, designs, hyps).map_err(|e| anyhow!(e))
}

/// The banks a command runs: `--bank NAME` alone, else every bank of the plant.
pub fn select_banks<'a>(plant: &'a Plant, bank: Option<&str>) -> Result<Vec<&'a dyndiag_plant::Bank>> {
    match bank {
        Some(b) => Ok(vec![
            plant
                .banks
                .iter()
                .find(|x| x.name == b)
                .ok_or_else(|| anyhow!("--bank {b:?}: no such bank"))?,
        ]),
        None => Ok(plant.banks.iter().collect()),
    }
}

/// A bank that could not be designed, named by where it is in the plant file.
pub fn bank_error(plant: &Plant, e: &dyndiag_functional::bank::BankError) -> anyhow::Error {
    anyhow!("{}", plant.bank_named_at(e.bank()).error(e))
}

/// A fault size refused by the plant's deviations, named by the flag that gave it.
pub fn size_error(flag: &str, size: f64, e: &dyndiag_plant::EvalError) -> anyhow::Error {
    match e {
        dyndiag_plant::EvalError::FaultSize(f) => anyhow!("{flag} {size}: {f}"),
        other => anyhow!("{flag} {size}: {other}"),
    }
}

pub fn simulate(a: &SimulateArgs) -> Result<()> {
    if a.csv.is_none() && a.svg.is_none() {
        bail!("nothing to write: give --csv FILE, --svg FILE or both");
    }
    refuse_same_files(&[&a.plant], &files(&[a.csv.as_deref(), a.svg.as_deref()]))?;
    let mut plant = load(&a.plant)?;
    // Where the run's length comes from, for messages.
    let length_from = match a.duration {
        Some(d) => format!("--duration {d}"),
        None => plant.duration_at().to_string(),
    };
    if let Some(d) = a.duration {
        plant.simulation = plant
            .simulation
            .with_duration(d)
            .map_err(|e| anyhow!("--duration {d}: {e}"))?;
        for (signal, name) in plant.inputs.iter().zip(&plant.input_names) {
            signal.covers(&plant.simulation).map_err(|e| {
                if plant.p() == 1 {
                    anyhow!("--duration {d}: the input of {}: {e}", plant.file())
                } else {
                    anyhow!("--duration {d}: input {name:?} of {}: {e}", plant.file())
                }
            })?;
        }
    }
    if !(a.disturbance_scale.is_finite() && a.disturbance_scale >= 0.0) {
        bail!(
            "--disturbance-scale {}: must be finite and >= 0",
            a.disturbance_scale
        );
    }
    if let Some(s) = a.fault_size {
        if !(s.is_finite() && s > 0.0) {
            bail!("--fault-size {s}: must be finite and > 0");
        }
    }
    let fault = match a.fault.as_deref() {
        None if plant.faults.is_empty() => None,
        None => Some(0),
        Some("none") => None,
        Some(name) => Some(fault_by_name(&plant, name).map(|(i, _)| i).ok_or_else(|| {
            let known: Vec<&str> = plant.faults.iter().map(|f| f.name.as_str()).collect();
            anyhow!(
                "--fault {name:?}: no such fault hypothesis (known: none, {})",
                known.join(", ")
            )
        })?),
    };
    let hyps = hypotheses(&plant, a.fault_size).map_err(|e| match a.fault_size {
        Some(s) => size_error("--fault-size", s, &e),
        None => anyhow!("{}: {e}", plant.file()),
    })?;
    let banks = select_banks(&plant, a.bank.as_deref())?;
    let at_size = a
        .fault_size
        .map(|s| format!(" (the faults at --fault-size {s})"))
        .unwrap_or_default();
    let designs: Vec<BankDesign> = banks
        .iter()
        .map(|b| design(&plant, b, &hyps, a.disturbance_scale))
        .collect::<Result<_, _>>()
        .map_err(|e| anyhow!("{}{at_size}", bank_error(&plant, &e)))?;
    let header = csv_header(&plant, &designs, &hyps)?;
    // The whole run is held until the outputs are written: refuse a run that cannot fit.
    let samples = plant.simulation.samples() as u64;
    let columns = header.len() as u64;
    let budget = dyndiag_plant::limits::MEMORY_BUDGET;
    let max_samples = budget / (columns * SIMULATE_BYTES_PER_VALUE);
    if samples > max_samples {
        bail!(
            "{length_from}: {samples} samples × {columns} columns would hold {:.1} GB ({SIMULATE_BYTES_PER_VALUE} B per value until the CSV is written), more than the budget of {} GiB: at most {max_samples} samples ({} s) with {}; choose a shorter --duration or one --bank",
            (samples * columns * SIMULATE_BYTES_PER_VALUE) as f64 / 1e9,
            budget >> 30,
            (max_samples.saturating_sub(1)) as f64 * plant.simulation.sample_time,
            if designs.len() == 1 {
                "this bank".to_string()
            } else {
                format!("these {} banks", designs.len())
            }
        );
    }
    let sim = Simulator::new(&plant, hyps.clone());
    let traj = sim.run(
        &plant,
        &RunSettings {
            fault,
            disturbance_scale: a.disturbance_scale,
            keep_states: true,
        },
        &mut Rng::new(a.seed),
    );
    if let Some(d) = &traj.diverged {
        bail!(
            "{}: the simulated run diverged: {} under hypothesis {:?}: the plant is unstable over the run ({length_from}); nothing was written",
            plant.file(),
            d.describe(),
            hyps.get(d.truth).map_or("?", |h| h.name.as_str())
        );
    }
    let runs: Vec<_> = designs.iter().map(|d| run_bank(&plant, d, &traj, true)).collect();
    let outputs = Outputs {
        plant: &plant,
        hyps: &hyps,
        designs: &designs,
        runs: &runs,
        traj: &traj,
    };
    if let Some(csv) = &a.csv {
        // Written row by row as it is produced (a long run is never held as text).
        write_with(csv, |w| write_csv(w, &outputs, &header))?;
    }
    if let Some(svg) = &a.svg {
        write_atomic(svg, run_svg(&outputs, a, fault).as_bytes())?;
    }
    let mut out = io::stdout().lock();
    writeln!(
        out,
        "{}: {} samples of {} s, fault {}, disturbance scale {}, seed {}",
        plant.name,
        traj.t.len(),
        plant.simulation.sample_time,
        fault.map_or("none".to_string(), |i| plant.faults[i].name.clone()),
        a.disturbance_scale,
        a.seed
    )?;
    for (d, run) in designs.iter().zip(&runs) {
        let (c, w, u) = run.tally();
        writeln!(
            out,
            "bank {:<12} decisions {c}, wrong {w} ({:.1} %), undetermined {u}",
            d.bank.name,
            100.0 * w as f64 / c.max(1) as f64
        )?;
    }
    if traj.noise_outside > 0 {
        writeln!(out, "noise samples outside ±V: {}", traj.noise_outside)?;
    }
    for f in [&a.csv, &a.svg].into_iter().flatten() {
        writeln!(out, "wrote {}", f.display())?;
    }
    Ok(())
}

pub use dyndiag_functional::replay::decision_field;

/// One simulated run and what the banks made of it: what `simulate` writes.
struct Outputs<'a> {
    plant: &'a Plant,
    hyps: &'a [Hypothesis],
    designs: &'a [BankDesign],
    runs: &'a [BankRun],
    traj: &'a Trajectory,
}

/// The SVG plot of the run (see [`dyndiag_draw::run_svg`]).
fn run_svg(o: &Outputs<'_>, a: &SimulateArgs, fault: Option<usize>) -> String {
    let names: Vec<String> = o.hyps.iter().map(|h| h.name.clone()).collect();
    let title = format!(
        "{}: fault {}, disturbance scale {}, seed {}",
        o.plant.name,
        fault.map_or("none", |i| o.plant.faults[i].name.as_str()),
        a.disturbance_scale,
        a.seed
    );
    let bounds: Vec<f64> = o.plant.noise.iter().map(|n| n.bound()).collect();
    dyndiag_draw::run_svg(&dyndiag_draw::RunPlot {
        title,
        t: &o.traj.t,
        y: &o.traj.y,
        outputs: &o.plant.output_names,
        truth: &o.traj.truth,
        hypotheses: &names,
        noise_bounds: &bounds,
        banks: o
            .designs
            .iter()
            .zip(o.runs)
            .map(|(d, run)| {
                let trace = run.trace.as_ref();
                dyndiag_draw::PlotBank {
                    name: &d.bank.name,
                    kind: d.bank.kind().as_str(),
                    first_decision: run.decisions.first().map(|d| d.k),
                    envelopes: trace.map_or(&[], |t| &t.envelopes),
                    residuals: trace.map_or(&[], |t| &t.residuals),
                    decision: trace.map_or(&[], |t| &t.decision),
                }
            })
            .collect(),
    })
}

/// The CSV of `simulate` (see [`csv_header`]), one record per sample, streamed into `w`. Row `k`
/// holds the sample at `t_k`: `u_k`, `y_k` (every input, every output), the true state `x_k`, and each observer's estimate or
/// bounds *of `x_k`* (before it takes in `y_k`), its residual or the envelope `y_k` is tested against
/// and the verdict on `y_k`, and the decision in force at `t_k`. Fields are quoted as CSV requires
/// (a name with a comma, a quote or a line break).
fn write_csv(w: &mut dyn Write, o: &Outputs<'_>, header: &[String]) -> io::Result<()> {
    use std::fmt::Write as _;
    let mut csv = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(w);
    csv.write_record(header)?;
    let mut rec = csv::StringRecord::with_capacity(header.len() * 24, header.len());
    let mut field = String::new();
    let mut num = |rec: &mut csv::StringRecord, v: f64| {
        field.clear();
        let _ = write!(field, "{v}");
        rec.push_field(&field);
    };
    let traj = o.traj;
    let q = traj.outputs;
    let mut fields = Vec::new();
    for k in 0..traj.t.len() {
        rec.clear();
        for v in std::iter::once(traj.t[k])
            .chain(traj.u_at(k).iter().copied())
            .chain(traj.y_at(k).iter().copied())
            .chain(traj.x[k].iter().copied())
        {
            num(&mut rec, v);
        }
        rec.push_field(&o.hyps[traj.truth[k]].name);
        for (d, run) in o.designs.iter().zip(o.runs) {
            let tr = run
                .trace
                .as_ref()
                .ok_or_else(|| io::Error::other("bank run without a trace"))?;
            for i in 0..o.hyps.len() {
                fields.clear();
                d.observers.csv_fields(tr, k, i, q, &mut fields);
                for f in &fields {
                    match *f {
                        CsvField::Number(v) => num(&mut rec, v),
                        CsvField::Flag(b) => rec.push_field(if b { "1" } else { "0" }),
                    }
                }
            }
            rec.push_field(decision_field(run, tr, k, o.hyps));
        }
        csv.write_record(&rec)?;
    }
    csv.flush()
}

/// `design`; `faults`: the outlook's sizes as given (`None`: the default grid, less the sizes the
/// file's deviations refuse, which are named instead of failing the command).
pub fn design_cmd(path: &Path, faults: Option<&[f64]>, levels: &[f64]) -> Result<()> {
    let plant = load(path)?;
    let (faults, refused): (Vec<f64>, Vec<String>) = match faults {
        Some(f) => (f.to_vec(), Vec::new()),
        None => {
            let mut ok = Vec::new();
            let mut refused = Vec::new();
            for s in [0.1, 0.5, 1.0] {
                match hypotheses(&plant, Some(s)) {
                    Ok(_) => ok.push(s),
                    Err(e) => refused.push(format!("size {s}: {e}")),
                }
            }
            (ok, refused)
        }
    };
    if !refused.is_empty() && faults.is_empty() {
        bail!(
            "{}: no fault size of the default outlook grid is allowed: {}; give --fault-sizes",
            plant.file(),
            refused.join("; ")
        );
    }
    check_grid(&faults, levels)?;
    let faults = &faults[..];
    let hyps = hypotheses(&plant, None).map_err(|e| anyhow!("{}: {e}", plant.file()))?;
    // Every bank designed before anything is printed: a bank that cannot be designed (a kind that
    // takes one channel on a plant of several, poles it cannot place) is the one message.
    let designs: Vec<BankDesign> = plant
        .banks
        .iter()
        .map(|bank| design(&plant, bank, &hyps, 1.0).map_err(|e| bank_error(&plant, &e)))
        .collect::<Result<_>>()?;
    let mut out = io::stdout().lock();
    writeln!(
        out,
        "{} (n = {}, sample time {} s, {})",
        plant.name,
        plant.n(),
        plant.simulation.sample_time,
        if plant.dt().is_some() {
            "discrete-time model"
        } else {
            "continuous model, discretised exactly"
        }
    )?;
    let f_name = if plant.dt().is_some() {
        "eig(A) (stable when every |λ| < 1)"
    } else {
        "eig(F)"
    };
    if !plant.is_siso() {
        writeln!(
            out,
            "inputs {}; outputs {} (gains L are n × q: row i corrects state i by every output)",
            plant.input_names.join(", "),
            plant.output_names.join(", ")
        )?;
    }
    for hy in &hyps {
        let obs = dyndiag_observers::is_observable(&hy.lti.f, &hy.lti.h).unwrap_or(false);
        // (F, G) is controllable exactly when (Fᵀ, Gᵀ) is observable: the test of several inputs
        let ctrl = if hy.lti.p() == 1 {
            dyndiag_observers::is_controllable(&hy.lti.f, &hy.lti.g_col()).unwrap_or(false)
        } else {
            dyndiag_observers::is_observable(&hy.lti.f.transpose(), &hy.lti.g.transpose()).unwrap_or(false)
        };
        let eig = hy.lti.f.complex_eigenvalues();
        let eig: Vec<String> = eig.iter().map(|c| format!("{:.4}{:+.4}i", c.re, c.im)).collect();
        writeln!(
            out,
            "hypothesis {:<10} observable {obs}, controllable {ctrl}, {f_name} = [{}]{}",
            hy.name,
            eig.join(", "),
            match hy.fault.and_then(|i| plant.faults[i].additive) {
                Some(dyndiag_plant::Additive::SensorFreeze { channel }) => format!(
                    "; frozen sensor: output {} holds its last reading",
                    plant.output_names[channel]
                ),
                Some(a) if plant.is_siso() => format!(
                    "; additive {} {} (input + {}, measurement + {})",
                    a.kind(),
                    a.value(),
                    hy.offsets.input,
                    hy.offsets.output
                ),
                // several channels: the offsets on the channels they are on
                Some(a) => {
                    let o = &hy.offsets;
                    let mut on = Vec::new();
                    if o.input != 0.0 {
                        on.push(format!(
                            "input {} + {}",
                            plant.input_names[o.input_channel], o.input
                        ));
                    }
                    if o.output != 0.0 {
                        on.push(format!(
                            "measurement {} + {}",
                            plant.output_names[o.output_channel], o.output
                        ));
                    }
                    let on = if on.is_empty() {
                        String::new()
                    } else {
                        format!(" ({})", on.join(", "))
                    };
                    format!("; additive {} {}{on}", a.kind(), a.value())
                }
                None => String::new(),
            }
        )?;
    }
    for (bank, d) in plant.banks.iter().zip(&designs) {
        writeln!(out)?;
        if d.poles.is_empty() {
            // A Kalman bank: its gains come from its noise model.
            writeln!(out, "bank {} ({})", bank.name, bank.kind().as_str())?;
        } else {
            writeln!(
                out,
                "bank {} ({}), poles {}",
                bank.name,
                bank.kind().as_str(),
                fmt_vec(&d.poles)
            )?;
            let mu: Vec<f64> = d
                .poles
                .iter()
                .map(|p| (p * plant.simulation.sample_time).exp())
                .collect();
            writeln!(out, "  discrete poles e^(λh) = {}", fmt_vec(&mu))?;
        }
        d.observers.describe(&plant, d, &hyps, &mut out)?;
    }
    print_outlook(&mut out, &plant, &hyps, faults, levels)?;
    for r in &refused {
        writeln!(out, "  (not in the outlook: {r})")?;
    }
    Ok(())
}

/// The grid of the outlook: non-empty lists of finite, positive fault sizes and non-negative levels.
fn check_grid(faults: &[f64], levels: &[f64]) -> Result<()> {
    if faults.is_empty() || !faults.iter().all(|s| s.is_finite() && *s > 0.0) {
        bail!("--fault-sizes {faults:?}: give finite sizes > 0, e.g. 0.1,0.5,1.0");
    }
    if levels.is_empty() || !levels.iter().all(|s| s.is_finite() && *s >= 0.0) {
        bail!("--disturbance-scales {levels:?}: give finite levels >= 0, e.g. 0.1,0.5,1.0");
    }
    Ok(())
}

/// The outlook section of `design` (see [`dyndiag_functional::outlook`]).
fn print_outlook(
    out: &mut dyn Write,
    plant: &Plant,
    hyps: &[Hypothesis],
    faults: &[f64],
    levels: &[f64],
) -> Result<()> {
    if plant.banks.is_empty() || hyps.len() < 2 {
        return Ok(());
    }
    let banks = dyndiag_functional::outlook::outlook(plant, faults, levels).map_err(|e| match e {
        dyndiag_functional::outlook::OutlookError::Size(s, m) => anyhow!("--fault-sizes {s}: {m}"),
        dyndiag_functional::outlook::OutlookError::Unsupported(m) => anyhow!(m),
    })?;
    writeln!(out)?;
    writeln!(
        out,
        "outlook: can each bank tell the hypotheses apart? (signature against what hides it; docs/functional-diagnosis.md)"
    )?;
    for hy in hyps.iter().filter(|h| h.frozen.is_some()) {
        writeln!(
            out,
            "  (not in the outlook: {}, a frozen sensor: any change of its held output's reading rejects it)",
            hy.name
        )?;
    }
    // distinguishability does not depend on the bank: say it once, per pair, at the first size
    if let Some(cell) = banks
        .iter()
        .flat_map(|b| b.cells.first())
        .find(|c| !c.pairs.is_empty())
    {
        for p in &cell.pairs {
            if p.truth < p.other {
                writeln!(
                    out,
                    "  {} / {}: {}",
                    hyps[p.truth].name,
                    hyps[p.other].name,
                    if p.distinguishable {
                        "distinguishable (their transfer functions u → y or their additive offsets differ)"
                    } else {
                        "NOT distinguishable through the input (equal transfer functions u → y, no additive difference)"
                    }
                )?;
            }
        }
    }
    for b in &banks {
        let Some(first) = b.cells.iter().find(|c| !c.pairs.is_empty()) else {
            if b.kind == "kalman" {
                writeln!(
                    out,
                    "  bank {} ({}): not assessed (Kalman filters follow histories)",
                    b.bank, b.kind
                )?;
            } else if b.cells.iter().any(|c| c.error.is_none()) {
                // designed, but no pair to compare: every fault hypothesis is a frozen sensor
                writeln!(
                    out,
                    "  bank {} ({}): no pair of hypotheses to assess (frozen sensors are left out)",
                    b.bank, b.kind
                )?;
            } else {
                writeln!(
                    out,
                    "  bank {} ({}): cannot be designed at any cell of the grid",
                    b.bank, b.kind
                )?;
            }
            for c in &b.cells {
                if let Some(e) = &c.error {
                    writeln!(out, "    size {} level {}: {e}", c.fault_size, c.disturbance)?;
                }
            }
            continue;
        };
        let what = match (first.pairs[0].separation.is_some(), plant.q() == 1) {
            (true, true) => {
                "share of samples at which the signature alone leaves the other hypothesis' steady-state envelope"
            }
            (true, false) => {
                "share of samples at which the signature alone leaves the other hypothesis' steady-state envelope of some output"
            }
            (false, true) => {
                "median over decisions of the signature's windowed RMS residual over the nuisance's"
            }
            (false, false) => {
                "median over decisions of the signature's windowed RMS residual over the nuisance's, every output in units of its noise bound"
            }
        };
        writeln!(out, "  bank {} ({}): {what}", b.bank, b.kind)?;
        let header: Vec<String> = first
            .pairs
            .iter()
            .map(|p| format!("{} true, vs {}", hyps[p.truth].name, hyps[p.other].name))
            .collect();
        write!(out, "    {:>6} {:>6}", "size", "level")?;
        for h in &header {
            write!(out, "  {h:>26}")?;
        }
        writeln!(out)?;
        for c in &b.cells {
            write!(out, "    {:>6} {:>6}", c.fault_size, c.disturbance)?;
            if let Some(e) = &c.error {
                writeln!(out, "  cannot be designed at this size and level: {e}")?;
                continue;
            }
            for p in &c.pairs {
                let v = match (p.separation, p.snr) {
                    (Some(s), _) => format!("{:.1} % {}", 100.0 * s, p.verdict()),
                    (None, Some(q)) => format!("{q:.2} {}", p.verdict()),
                    _ => p.verdict().to_string(),
                };
                write!(out, "  {v:>26}")?;
            }
            writeln!(out)?;
        }
    }
    Ok(())
}

/// What `dyndiag design --optimise` minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Objective {
    /// The widest predicted steady-state output envelope.
    Width,
    /// Wrong decisions on simulated runs of their own at one cell.
    Decisions,
}

/// Options of `dyndiag design --optimise`.
pub struct OptimiseArgs {
    /// The plant file.
    pub plant: PathBuf,
    /// `[LO, HI]` of the poles searched.
    pub range: Vec<f64>,
    /// What to minimise.
    pub objective: Objective,
    /// The cell of `decisions`: fault size …
    pub fault_size: f64,
    /// … and disturbance scale.
    pub disturbance_scale: f64,
    /// Simulated runs of `decisions`.
    pub runs: usize,
    /// Their seed.
    pub seed: u64,
    /// JSON output (`-`: standard output, and no text).
    pub json: Option<PathBuf>,
}

/// One bank's optimised poles, as written by `dyndiag design --optimise --json`.
#[derive(serde::Serialize)]
struct OptimisedBank {
    bank: String,
    kind: String,
    objective: String,
    start_poles: Vec<f64>,
    start_width: f64,
    /// `null` when the objective cannot be evaluated at the file's poles.
    start_value: Option<f64>,
    /// The range searched (the one asked for, widened to contain the file's poles if needed).
    range: [f64; 2],
    poles: Vec<f64>,
    width: f64,
    value: f64,
    evaluations: usize,
}

/// `dyndiag design --optimise`: the poles of every interval bank that minimise its widest
/// steady-state output envelope, or its wrong decisions at one cell.
pub fn optimise_cmd(a: &OptimiseArgs) -> Result<()> {
    use dyndiag_functional::bank::{PoleObjective, optimise_bank_poles};
    let &[lo, hi] = a.range.as_slice() else {
        bail!(
            "--pole-range: expected LO,HI (two numbers), got {} numbers",
            a.range.len()
        );
    };
    if !(lo < hi && hi < 0.0) {
        bail!("--pole-range {lo},{hi}: must satisfy LO < HI < 0");
    }
    let (objective, what, opts) = match a.objective {
        Objective::Width => (
            PoleObjective::Width,
            "widest steady-state output envelope over the hypotheses (full width)".to_string(),
            dyndiag_observers::PoleSearchOptions::default(),
        ),
        Objective::Decisions => {
            if !(a.fault_size.is_finite() && a.fault_size > 0.0) {
                bail!("--fault-size {}: must be finite and > 0", a.fault_size);
            }
            if !(a.disturbance_scale.is_finite() && a.disturbance_scale >= 0.0) {
                bail!(
                    "--disturbance-scale {}: must be finite and >= 0",
                    a.disturbance_scale
                );
            }
            if a.runs == 0 {
                bail!("--runs 0: at least one run");
            }
            (
                PoleObjective::Decisions {
                    fault_size: a.fault_size,
                    disturbance_scale: a.disturbance_scale,
                    runs: a.runs,
                    seed: a.seed,
                },
                format!(
                    "wrong decisions at fault {} and disturbance {} on {} runs of their own (seed {})",
                    a.fault_size, a.disturbance_scale, a.runs, a.seed
                ),
                // Each evaluation simulates the bank on every run: a smaller budget.
                dyndiag_observers::PoleSearchOptions::default()
                    .with_nelder_mead(dyndiag_observers::NelderMeadOptions::default().with_max_evals(250))
                    .with_perturbations(2)
                    .with_restarts(1),
            )
        }
    };
    let plant = load(&a.plant)?;
    let hyps = hypotheses(&plant, None).map_err(|e| anyhow!("{}: {e}", plant.file()))?;
    if a.objective == Objective::Decisions {
        plant
            .check_fault_size(a.fault_size)
            .map_err(|e| anyhow!("--fault-size {}: {e}", a.fault_size))?;
        let max = dyndiag_functional::bank::max_optimise_runs(&plant);
        if a.runs > max {
            bail!(
                "--runs {}: {}",
                a.runs,
                dyndiag_functional::bank::OptimiseError::TooManyRuns {
                    runs: a.runs,
                    samples: plant.simulation.samples(),
                    max
                }
            );
        }
    }
    // With `--json -` standard output carries the JSON only.
    let json_on_stdout = a.json.as_deref() == Some(Path::new("-"));
    let mut out: Box<dyn Write> = if json_on_stdout {
        Box::new(io::sink())
    } else {
        Box::new(io::stdout().lock())
    };
    let mut done = Vec::new();
    writeln!(out)?;
    writeln!(out, "optimising: {what}")?;
    // The pole search says nothing while it runs: a line as each bank starts and ends, and the
    // progress's ticker (or spinner) in between.
    let progress = crate::output::Progress::new("design");
    for bank in &plant.banks {
        if !kind_of(bank).is_some_and(|k| k.has_envelopes()) {
            continue;
        }
        progress.note(&format!("dyndiag: optimising the poles of bank {} …", bank.name));
        progress.stage(&format!("optimising the poles of bank {}", bank.name));
        let t0 = std::time::Instant::now();
        let r =
            optimise_bank_poles(&plant, bank, &hyps, &objective, (lo, hi), &opts).map_err(|e| match e {
                dyndiag_functional::bank::OptimiseError::Bank(b) => bank_error(&plant, &b),
                other => anyhow!("{}", plant.bank_named_at(&bank.name).error(other)),
            })?;
        progress.finish();
        progress.note(&format!(
            "dyndiag: bank {}: poles optimised in {:.1} s ({} designs)",
            bank.name,
            t0.elapsed().as_secs_f64(),
            r.evaluations
        ));
        writeln!(out)?;
        writeln!(
            out,
            "bank {} ({}), the file's poles {}: widest envelope {:.3e}",
            bank.name,
            bank.kind().as_str(),
            fmt_vec(&r.start),
            r.start_width
        )?;
        if a.objective == Objective::Decisions {
            writeln!(
                out,
                "  wrong decisions {:.1} % at the file's poles, {:.1} % at the optimised ones (widest envelope {:.3e}), after {} designs",
                100.0 * r.start_value.unwrap_or(f64::NAN),
                100.0 * r.value,
                r.width,
                r.evaluations
            )?;
        } else {
            writeln!(
                out,
                "  optimised: {:.3e} ({:.1} % of it) after {} designs",
                r.width,
                100.0 * r.width / r.start_width,
                r.evaluations
            )?;
        }
        let poles: Vec<String> = r.poles.iter().map(|p| format!("{p:.4}")).collect();
        writeln!(out, "  poles = [{}]", poles.join(", "))?;
        done.push(OptimisedBank {
            bank: bank.name.clone(),
            kind: bank.kind().as_str().to_string(),
            objective: what.clone(),
            start_poles: r.start,
            start_width: r.start_width,
            start_value: r.start_value,
            range: [r.range.0, r.range.1],
            poles: r.poles,
            width: r.width,
            value: r.value,
            evaluations: r.evaluations,
        });
    }
    if done.is_empty() {
        writeln!(
            out,
            "\nno interval bank to optimise (only interval and tang-interval banks have envelopes)"
        )?;
    }
    drop(progress);
    drop(out);
    if let Some(j) = &a.json {
        crate::output::write_json(j, &done)?;
    }
    Ok(())
}
