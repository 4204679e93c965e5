//! Plants: reading, the banks' designs, one simulated run with every observer, campaigns.
//!
//! Each method mirrors a command of the command line (`crates/cli/src/functional.rs`,
//! `crates/cli/src/evaluate.rs`) with the same checks in the same order and the same messages, the
//! flags named as the Python keyword arguments (`fault_size=…` for `--fault-size …`).

use std::path::PathBuf;
use std::sync::Mutex;

use dyndiag_campaign::{CampaignError, CampaignOptions};
use dyndiag_functional::bank::{BankDesign, BankError, BankRun, design, run_bank};
use dyndiag_functional::kinds::{CsvField, kind_of};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{
    Hypothesis, RunSettings, Simulator, Trajectory, fault_by_name, hypotheses,
};
use nalgebra::DMatrix;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::{error, plant_file_error, to_json};

/// A plant read from a plant file, checked (`docs/plant-format.md`).
#[pyclass(frozen, module = "dyndiag._dyndiag")]
pub struct Plant {
    plant: dyndiag_plant::Plant,
}

/// Rows of a matrix.
fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

/// A bank that could not be designed, named by where it is in the plant file (as the command line).
fn bank_error(plant: &dyndiag_plant::Plant, e: &BankError) -> PyErr {
    error(plant.bank_named_at(e.bank()).error(e))
}

/// A fault size refused by the plant's deviations, named by the argument that gave it.
fn size_error(arg: &str, size: f64, e: &dyndiag_plant::EvalError) -> PyErr {
    match e {
        dyndiag_plant::EvalError::FaultSize(f) => error(format!("{arg}={size}: {f}")),
        other => error(format!("{arg}={size}: {other}")),
    }
}

/// The hypotheses of `plant` at `fault_size` (as written when `None`).
fn hypotheses_at(plant: &dyndiag_plant::Plant, fault_size: Option<f64>) -> PyResult<Vec<Hypothesis>> {
    if let Some(s) = fault_size {
        if !(s.is_finite() && s > 0.0) {
            return Err(error(format!("fault_size={s}: must be finite and > 0")));
        }
    }
    hypotheses(plant, fault_size).map_err(|e| match fault_size {
        Some(s) => size_error("fault_size", s, &e),
        None => error(format!("{}: {e}", plant.file())),
    })
}

fn check_scale(scale: f64) -> PyResult<()> {
    if scale.is_finite() && scale >= 0.0 {
        Ok(())
    } else {
        Err(error(format!(
            "disturbance_scale={scale}: must be finite and >= 0"
        )))
    }
}

/// The bytes `simulate` holds per value of its table at most, as the command line counts them
/// (`SIMULATE_BYTES_PER_VALUE` of `dyndiag simulate`): the observers' per-sample output.
const SIMULATE_BYTES_PER_VALUE: u64 = 64;

/// One column of the table of `simulate`.
enum Column {
    Number(Vec<f64>),
    Flag(Vec<bool>),
    Text(Vec<String>),
}

impl Column {
    /// Add a field; false when it is not of the column's type (a kind whose fields change type
    /// from sample to sample).
    fn push(&mut self, f: CsvField) -> bool {
        match (self, f) {
            (Column::Number(v), CsvField::Number(x)) => v.push(x),
            (Column::Flag(v), CsvField::Flag(b)) => v.push(b),
            _ => return false,
        }
        true
    }
}

/// The header of `dyndiag simulate --csv` ([`dyndiag_functional::replay::csv_header`]).
fn csv_header(
    plant: &dyndiag_plant::Plant,
    designs: &[BankDesign],
    hyps: &[Hypothesis],
) -> PyResult<Vec<String>> {
    dyndiag_functional::replay::csv_header(plant, designs, hyps).map_err(error)
}

/// The table of a run: one column per name of [`csv_header`], one value per sample, filled from the
/// trajectory and the banks' traces as `dyndiag simulate` writes its CSV.
fn table(
    plant: &dyndiag_plant::Plant,
    hyps: &[Hypothesis],
    designs: &[BankDesign],
    runs: &[BankRun],
    traj: &Trajectory,
    header: &[String],
) -> PyResult<Vec<Column>> {
    let samples = traj.t.len();
    let (p, q, n) = (traj.inputs, traj.outputs, plant.n());
    let mut cols: Vec<Column> = Vec::with_capacity(header.len());
    cols.push(Column::Number(traj.t.clone()));
    for i in 0..p {
        cols.push(Column::Number((0..samples).map(|k| traj.u_at(k)[i]).collect()));
    }
    for c in 0..q {
        cols.push(Column::Number((0..samples).map(|k| traj.y_at(k)[c]).collect()));
    }
    for i in 0..n {
        cols.push(Column::Number(traj.x.iter().map(|x| x[i]).collect()));
    }
    cols.push(Column::Text(
        traj.truth.iter().map(|&h| hyps[h].name.clone()).collect(),
    ));
    let mut fields = Vec::new();
    for (d, run) in designs.iter().zip(runs) {
        let tr = run
            .trace
            .as_ref()
            .ok_or_else(|| error("bank run without a trace"))?;
        for i in 0..hyps.len() {
            let start = cols.len();
            // The columns' types from the first sample's fields.
            if samples > 0 {
                fields.clear();
                d.observers.csv_fields(tr, 0, i, q, &mut fields);
                cols.extend(fields.iter().map(|f| match f {
                    CsvField::Number(_) => Column::Number(Vec::with_capacity(samples)),
                    CsvField::Flag(_) => Column::Flag(Vec::with_capacity(samples)),
                }));
            }
            for k in 0..samples {
                fields.clear();
                d.observers.csv_fields(tr, k, i, q, &mut fields);
                if fields.len() != cols.len() - start {
                    return Err(error(format!(
                        "bank {:?}: sample {k} has {} fields, sample 0 {}",
                        d.bank.name,
                        fields.len(),
                        cols.len() - start
                    )));
                }
                for (c, (col, f)) in cols[start..].iter_mut().zip(&fields).enumerate() {
                    if !col.push(*f) {
                        let name = header.get(start + c).map_or("?", String::as_str);
                        return Err(error(format!("column {name:?}: sample {k} is of another type")));
                    }
                }
            }
        }
        cols.push(Column::Text(
            (0..samples)
                .map(|k| dyndiag_functional::replay::decision_field(run, tr, k, hyps).to_string())
                .collect(),
        ));
    }
    if samples > 0 && cols.len() != header.len() {
        return Err(error(format!(
            "the run's table has {} columns, its header {}",
            cols.len(),
            header.len()
        )));
    }
    Ok(cols)
}

/// The command line's flag of a field of [`CampaignOptions`], as a keyword argument here.
fn argument_of(option: &str) -> &str {
    match option {
        "faults" => "fault_sizes",
        "disturbances" => "disturbance_scales",
        other => other,
    }
}

/// A campaign that cannot run, named by the argument, or the place in the plant file, at fault.
fn campaign_error(plant: &dyndiag_plant::Plant, e: CampaignError) -> PyErr {
    match e {
        CampaignError::BadOption {
            option,
            value,
            message,
        } => error(format!("{}={value}: {message}", argument_of(option))),
        CampaignError::Bank(b) => bank_error(plant, &b),
        CampaignError::TooLarge(m) => error(format!(
            "{}: {m} (fault_sizes, disturbance_scales, runs; the banks and faults of the file; simulation.duration)",
            plant.file()
        )),
        other => error(format!("{}: {other}", plant.file())),
    }
}

impl Plant {
    /// A plant as every command takes it: one input signal per input and one noise setting per
    /// output (always so as read).
    fn checked(
        py: Python<'_>,
        read: Result<dyndiag_plant::Plant, dyndiag_plant::Diagnostics>,
    ) -> PyResult<Self> {
        let plant = read.map_err(|d| plant_file_error(py, &d))?;
        plant.require_channels().map_err(error)?;
        Ok(Plant { plant })
    }

    /// The banks asked for: `bank` alone, else every bank of the plant.
    fn banks(&self, bank: Option<&str>) -> PyResult<Vec<&dyndiag_plant::Bank>> {
        match bank {
            Some(b) => Ok(vec![
                self.plant
                    .banks
                    .iter()
                    .find(|x| x.name == b)
                    .ok_or_else(|| error(format!("bank={b:?}: no such bank")))?,
            ]),
            None => Ok(self.plant.banks.iter().collect()),
        }
    }
}

#[pymethods]
impl Plant {
    /// Read a plant file (TOML); errors name the file, line, column and key.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        Self::checked(py, dyndiag_plant::Plant::load(&path))
    }

    /// Read a plant from the text of a plant file; `name` is the file name its errors give (and the
    /// folder of a recorded input's CSV file is that of `name`).
    #[staticmethod]
    #[pyo3(signature = (text, name = "plant.toml"))]
    fn from_toml(py: Python<'_>, text: &str, name: &str) -> PyResult<Self> {
        Self::checked(py, dyndiag_plant::Plant::from_toml(name, text))
    }

    /// The plant's name.
    #[getter]
    fn name(&self) -> &str {
        &self.plant.name
    }

    /// The plant's description.
    #[getter]
    fn description(&self) -> &str {
        &self.plant.description
    }

    /// The file the plant was read from (as given).
    #[getter]
    fn file(&self) -> &str {
        self.plant.file()
    }

    /// The states' names.
    #[getter]
    fn states(&self) -> Vec<String> {
        self.plant.states.clone()
    }

    /// The inputs' names.
    #[getter]
    fn inputs(&self) -> Vec<String> {
        self.plant.input_names.clone()
    }

    /// The outputs' names.
    #[getter]
    fn outputs(&self) -> Vec<String> {
        self.plant.output_names.clone()
    }

    /// The fault hypotheses' names, in file order.
    #[getter]
    fn faults(&self) -> Vec<String> {
        self.plant.faults.iter().map(|f| f.name.clone()).collect()
    }

    /// The banks' names and kinds, in file order.
    #[getter]
    fn banks_and_kinds(&self) -> Vec<(String, String)> {
        self.plant
            .banks
            .iter()
            .map(|b| (b.name.clone(), b.kind().as_str().to_string()))
            .collect()
    }

    /// The parameters and their nominal values, in file order.
    #[getter]
    fn parameters(&self) -> Vec<(String, f64)> {
        self.plant.parameters().to_vec()
    }

    /// The sample time, s.
    #[getter]
    fn sample_time(&self) -> f64 {
        self.plant.simulation.sample_time
    }

    /// The duration of a run, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.plant.simulation.duration
    }

    /// The sample time of a discrete-time model (`None`: continuous).
    #[getter]
    fn dt(&self) -> Option<f64> {
        self.plant.dt()
    }

    /// The hypotheses' names: `nominal`, then the faults.
    fn hypotheses(&self) -> PyResult<Vec<String>> {
        Ok(hypotheses_at(&self.plant, None)?
            .into_iter()
            .map(|h| h.name)
            .collect())
    }

    /// The matrices under `fault` (`None`: nominal) at `fault_size` (as written when `None`): a dict
    /// of row lists `A`, `B`, `C`, `D`, `E`.
    #[pyo3(signature = (fault = None, fault_size = None))]
    fn matrices<'py>(
        &self,
        py: Python<'py>,
        fault: Option<&str>,
        fault_size: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let p = &self.plant;
        let hyp = match fault {
            None => None,
            Some(name) => Some(fault_by_name(p, name).map(|(_, f)| f).ok_or_else(|| {
                error(format!(
                    "fault={name:?}: no such fault hypothesis (known: {})",
                    self.faults().join(", ")
                ))
            })?),
        };
        let lti = p
            .matrices(&p.parameters_with(hyp, fault_size))
            .map_err(|e| error(format!("{}: {e}", p.file())))?;
        let d = PyDict::new(py);
        d.set_item("A", rows(&lti.f))?;
        d.set_item("B", rows(&lti.g))?;
        d.set_item("C", rows(&lti.h))?;
        d.set_item("D", rows(&lti.d))?;
        d.set_item("E", rows(&lti.e))?;
        Ok(d)
    }

    /// Every bank designed for the hypotheses at `fault_size` and the disturbances at
    /// `disturbance_scale`: one dict per bank (see the Python package's `Plant.design`).
    #[pyo3(signature = (fault_size = None, disturbance_scale = 1.0))]
    fn design<'py>(
        &self,
        py: Python<'py>,
        fault_size: Option<f64>,
        disturbance_scale: f64,
    ) -> PyResult<Bound<'py, PyList>> {
        let plant = &self.plant;
        check_scale(disturbance_scale)?;
        let hyps = hypotheses_at(plant, fault_size)?;
        let designs: Vec<BankDesign> = py
            .detach(|| {
                plant
                    .banks
                    .iter()
                    .map(|b| design(plant, b, &hyps, disturbance_scale))
                    .collect::<Result<_, _>>()
            })
            .map_err(|e| bank_error(plant, &e))?;
        let h = plant.simulation.sample_time;
        let out = PyList::empty(py);
        for d in &designs {
            let b = PyDict::new(py);
            b.set_item("name", &d.bank.name)?;
            b.set_item("kind", d.bank.kind().as_str())?;
            b.set_item(
                "hypotheses",
                hyps.iter().map(|h| h.name.as_str()).collect::<Vec<_>>(),
            )?;
            b.set_item("poles", &d.poles)?;
            b.set_item(
                "discrete_poles",
                d.poles.iter().map(|p| (p * h).exp()).collect::<Vec<_>>(),
            )?;
            let count = d.models.len();
            let gains: Vec<Option<Vec<Vec<f64>>>> = (0..count)
                .map(|j| {
                    d.observers.point_gain(j).map(|cols| {
                        // n × q: row i corrects state i by every output
                        let n = cols.first().map_or(0, |c| c.len());
                        (0..n).map(|i| cols.iter().map(|c| c[i]).collect()).collect()
                    })
                })
                .collect();
            if gains.iter().any(Option::is_some) {
                b.set_item("gains", gains)?;
            }
            let widths: Vec<Option<(Vec<f64>, f64)>> =
                (0..count).map(|j| d.observers.steady_half_widths(j)).collect();
            if widths.iter().any(Option::is_some) {
                b.set_item(
                    "half_widths",
                    widths
                        .iter()
                        .map(|w| w.as_ref().map(|w| w.0.clone()))
                        .collect::<Vec<_>>(),
                )?;
                b.set_item(
                    "widest_half_width",
                    widths.iter().map(|w| w.as_ref().map(|w| w.1)).collect::<Vec<_>>(),
                )?;
            }
            let models = PyList::empty(py);
            for m in &d.models {
                let md = PyDict::new(py);
                md.set_item("A", rows(&m.a))?;
                md.set_item("B", rows(&m.b))?;
                models.append(md)?;
            }
            b.set_item("models", models)?;
            b.set_item("tuned", d.tuned)?;
            b.set_item(
                "has_envelopes",
                kind_of(&d.bank).is_some_and(|k| k.has_envelopes()),
            )?;
            let mut text = Vec::new();
            d.observers.describe(plant, d, &hyps, &mut text).map_err(error)?;
            b.set_item("description", String::from_utf8_lossy(&text))?;
            out.append(b)?;
        }
        Ok(out)
    }

    /// One simulated run with every observer of the banks (or of `bank` alone), as `dyndiag
    /// simulate`: a dict with `columns` (name → list, the columns of its CSV), the arrays `t`, `u`,
    /// `y`, `x`, `truth` (hypothesis indices), `hypotheses`, `fault`, per bank its decisions and
    /// counts, and `noise_outside`.
    #[pyo3(signature = (seed = 1, fault = None, fault_size = None, disturbance_scale = 1.0, duration = None, bank = None))]
    #[allow(clippy::too_many_arguments)]
    fn simulate<'py>(
        &self,
        py: Python<'py>,
        seed: u64,
        fault: Option<&str>,
        fault_size: Option<f64>,
        disturbance_scale: f64,
        duration: Option<f64>,
        bank: Option<&str>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut plant = self.plant.clone();
        let length_from = match duration {
            Some(d) => format!("duration={d}"),
            None => plant.duration_at().to_string(),
        };
        if let Some(d) = duration {
            plant.simulation = plant
                .simulation
                .with_duration(d)
                .map_err(|e| error(format!("duration={d}: {e}")))?;
            for (signal, name) in plant.inputs.iter().zip(&plant.input_names) {
                signal.covers(&plant.simulation).map_err(|e| {
                    if plant.p() == 1 {
                        error(format!("duration={d}: the input of {}: {e}", plant.file()))
                    } else {
                        error(format!("duration={d}: input {name:?} of {}: {e}", plant.file()))
                    }
                })?;
            }
        }
        check_scale(disturbance_scale)?;
        if let Some(s) = fault_size {
            if !(s.is_finite() && s > 0.0) {
                return Err(error(format!("fault_size={s}: must be finite and > 0")));
            }
        }
        let fault = match fault {
            None if plant.faults.is_empty() => None,
            None => Some(0),
            Some("none") => None,
            Some(name) => Some(fault_by_name(&plant, name).map(|(i, _)| i).ok_or_else(|| {
                error(format!(
                    "fault={name:?}: no such fault hypothesis (known: none, {})",
                    self.faults().join(", ")
                ))
            })?),
        };
        let hyps = hypotheses_at(&plant, fault_size)?;
        let at_size = fault_size
            .map(|s| format!(" (the faults at fault_size={s})"))
            .unwrap_or_default();
        let banks: Vec<dyndiag_plant::Bank> = self.banks(bank)?.into_iter().cloned().collect();
        let designs: Vec<BankDesign> = banks
            .iter()
            .map(|b| design(&plant, b, &hyps, disturbance_scale))
            .collect::<Result<_, _>>()
            .map_err(|e| error(format!("{}{at_size}", plant.bank_named_at(e.bank()).error(&e))))?;
        let header = csv_header(&plant, &designs, &hyps)?;
        let samples = plant.simulation.samples() as u64;
        let columns = header.len() as u64;
        let budget = dyndiag_plant::limits::MEMORY_BUDGET;
        let max_samples = budget / (columns * SIMULATE_BYTES_PER_VALUE);
        if samples > max_samples {
            return Err(error(format!(
                "{length_from}: {samples} samples × {columns} columns would hold {:.1} GB ({SIMULATE_BYTES_PER_VALUE} B per value), more than the budget of {} GiB: at most {max_samples} samples ({} s) with {}; choose a shorter duration or one bank",
                (samples * columns * SIMULATE_BYTES_PER_VALUE) as f64 / 1e9,
                budget >> 30,
                (max_samples.saturating_sub(1)) as f64 * plant.simulation.sample_time,
                if designs.len() == 1 {
                    "this bank".to_string()
                } else {
                    format!("these {} banks", designs.len())
                }
            )));
        }
        let (traj, runs) = py.detach(|| {
            let sim = Simulator::new(&plant, hyps.clone());
            let traj = sim.run(
                &plant,
                &RunSettings {
                    fault,
                    disturbance_scale,
                    keep_states: true,
                },
                &mut Rng::new(seed),
            );
            let runs: Vec<BankRun> = if traj.diverged.is_none() {
                designs.iter().map(|d| run_bank(&plant, d, &traj, true)).collect()
            } else {
                Vec::new()
            };
            (traj, runs)
        });
        if let Some(d) = &traj.diverged {
            return Err(error(format!(
                "{}: the simulated run diverged: {} under hypothesis {:?}: the plant is unstable over the run ({length_from})",
                plant.file(),
                d.describe(),
                hyps.get(d.truth).map_or("?", |h| h.name.as_str())
            )));
        }
        let cols = table(&plant, &hyps, &designs, &runs, &traj, &header)?;
        let out = PyDict::new(py);
        let table = PyDict::new(py);
        for (name, col) in header.iter().zip(cols) {
            match col {
                Column::Number(v) => table.set_item(name, v)?,
                Column::Flag(v) => table.set_item(name, v)?,
                Column::Text(v) => table.set_item(name, v)?,
            }
        }
        out.set_item("columns", table)?;
        out.set_item("t", &traj.t)?;
        let per =
            |v: &[f64], w: usize| -> Vec<Vec<f64>> { v.chunks(w.max(1)).map(<[f64]>::to_vec).collect() };
        out.set_item("u", per(&traj.u, traj.inputs))?;
        out.set_item("y", per(&traj.y, traj.outputs))?;
        out.set_item(
            "x",
            traj.x
                .iter()
                .map(|x| x.iter().copied().collect::<Vec<f64>>())
                .collect::<Vec<_>>(),
        )?;
        out.set_item("truth", &traj.truth)?;
        out.set_item(
            "hypotheses",
            hyps.iter().map(|h| h.name.as_str()).collect::<Vec<_>>(),
        )?;
        out.set_item("fault", fault.map(|i| plant.faults[i].name.as_str()))?;
        out.set_item("seed", seed)?;
        out.set_item("disturbance_scale", disturbance_scale)?;
        out.set_item("sample_time", plant.simulation.sample_time)?;
        out.set_item("noise_outside", traj.noise_outside)?;
        let banks_out = PyList::empty(py);
        for (d, run) in designs.iter().zip(&runs) {
            let (counted, wrong, undetermined) = run.tally();
            let b = PyDict::new(py);
            b.set_item("name", &d.bank.name)?;
            b.set_item("kind", d.bank.kind().as_str())?;
            b.set_item("decisions", counted)?;
            b.set_item("wrong", wrong)?;
            b.set_item("undetermined", undetermined)?;
            b.set_item(
                "instants",
                run.decisions
                    .iter()
                    .map(|r| (r.k, r.decided, r.truth))
                    .collect::<Vec<_>>(),
            )?;
            banks_out.append(b)?;
        }
        out.set_item("banks", banks_out)?;
        Ok(out)
    }

    /// The Monte Carlo campaign of every bank, as `dyndiag evaluate`: `results.json` as text
    /// (`dyndiag.evaluation.v2`). `progress(done, total)` is called as runs finish (from the
    /// campaign's threads; its first exception is raised when the campaign ends).
    #[pyo3(signature = (runs = 200, seed = 1, fault_sizes = vec![0.1, 0.5, 1.0], disturbance_scales = vec![0.1, 0.5, 1.0], threads = None, fault_free_runs = 50, tuning_runs = 20, progress = None))]
    #[allow(clippy::too_many_arguments)]
    fn evaluate(
        &self,
        py: Python<'_>,
        runs: usize,
        seed: u64,
        fault_sizes: Vec<f64>,
        disturbance_scales: Vec<f64>,
        threads: Option<usize>,
        fault_free_runs: usize,
        tuning_runs: usize,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<(String, Vec<String>)> {
        let plant = &self.plant;
        let defaults = CampaignOptions::default();
        // Options this binding does not set yet keep their defaults.
        #[allow(clippy::needless_update)]
        let opts = CampaignOptions {
            runs,
            seed,
            threads: threads.unwrap_or(defaults.threads),
            faults: fault_sizes,
            disturbances: disturbance_scales,
            fault_free_runs,
            tuning_runs,
            ..defaults
        };
        let planned = dyndiag_campaign::plan(plant, &opts).map_err(|e| campaign_error(plant, e))?;
        let failed: Mutex<Option<PyErr>> = Mutex::new(None);
        let results = py.detach(|| {
            let report = |done: usize, total: usize| {
                if let Some(cb) = &progress {
                    Python::attach(|py| {
                        if let Err(e) = cb.call1(py, (done, total)) {
                            let mut slot = failed.lock().unwrap_or_else(|p| p.into_inner());
                            slot.get_or_insert(e);
                        }
                    });
                }
            };
            dyndiag_campaign::evaluate(plant, &opts, &report)
        });
        if let Some(e) = failed.into_inner().unwrap_or_else(|p| p.into_inner()) {
            return Err(e);
        }
        let results = results.map_err(|e| campaign_error(plant, e))?;
        Ok((to_json(&results)?, planned.warnings))
    }

    fn __repr__(&self) -> String {
        format!(
            "Plant({:?}, file={:?}, n={}, inputs={:?}, outputs={:?}, faults={:?}, banks={:?})",
            self.plant.name,
            self.plant.file(),
            self.plant.n(),
            self.plant.input_names,
            self.plant.output_names,
            self.faults(),
            self.plant
                .banks
                .iter()
                .map(|b| b.name.as_str())
                .collect::<Vec<_>>()
        )
    }
}
