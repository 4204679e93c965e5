//! Reading a plant file: every key checked, every problem reported with its key and location.
//!
//! The reader is split by the file's sections: [`signals`] (input, disturbances, noise, initial box),
//! [`model`] (the matrices and their evaluation at load time), [`faults`] and [`banks`]; this module
//! holds the top level and the small readers they share.

mod banks;
mod faults;
mod model;
mod signals;

use banks::*;
use faults::*;
use model::*;
use signals::*;

use toml::de::{DeTable, DeValue};

use crate::Plant;
use crate::bank::{
    Bank, BankKind, Decision, INTERVAL_DISTURBANCES, INTERVAL_RULES, IntervalDecision, IntervalDisturbance,
    IntervalRule, KALMAN_DISTURBANCES, KALMAN_RULES, KalmanDecision, KalmanDisturbance, KalmanRule,
    LUENBERGER_DISTURBANCES, LUENBERGER_RULES, LuenbergerDecision, LuenbergerRule, PointDisturbance, REINIT,
    Reinit, Tunable, UNDETERMINED, Undetermined,
};
use crate::diagnostic::{Diagnostic, Diagnostics, LineIndex, num};
use crate::expr::{CONSTANTS, Expr, FUNCTIONS, is_parameter_name, suggest};
use crate::fault::{
    ADDITIVE_KINDS, Additive, Deviation, FaultHypothesis, SWITCHING_KINDS, Switching, Timing,
};
use crate::limits::{MAX_CHANNELS, MAX_HARMONICS, MAX_STATES};
use crate::model::{Entry, Forms, Model};
use crate::read::{Cx, Tbl, Val, entries_in_order, index, join};
use crate::recorded::{
    DEFAULT_PRBS_ORDER, INTERPOLATIONS, Interpolation, MAX_PRBS_ORDER, MIN_PRBS_ORDER, MSequence, Recording,
};
use crate::signal::{Disturbance, Harmonic, INPUT_KINDS, InitialBox, InputSignal, Noise, Phase, Simulation};

const TOP_KEYS: &[&str] = &[
    "name",
    "description",
    "states",
    "inputs",
    "outputs",
    "parameters",
    "model",
    "input",
    "disturbances",
    "noise",
    "initial",
    "faults",
    "simulation",
    "observers",
    "banks",
];

/// What the later sections need from the earlier ones (None where an earlier section was bad).
struct Known {
    /// The folder of the plant file: files it names (a recorded input) are read relative to it.
    dir: std::path::PathBuf,
    n: Option<usize>,
    m: Option<usize>,
    parameters: Vec<(String, f64)>,
    simulation: Option<Simulation>,
    /// The names of the inputs and of the outputs (`["u"]`, `["y"]` when the file names none; `None`
    /// when the file's list is bad).
    inputs: Option<Vec<String>>,
    outputs: Option<Vec<String>>,
    /// Where `inputs` and `outputs` are written (`None`: not given, the default names).
    inputs_at: Option<usize>,
    outputs_at: Option<usize>,
}

impl Known {
    /// The number p of inputs, when the names were read.
    fn p(&self) -> Option<usize> {
        self.inputs.as_ref().map(Vec::len)
    }

    /// The number q of outputs, when the names were read.
    fn q(&self) -> Option<usize> {
        self.outputs.as_ref().map(Vec::len)
    }
}

pub(crate) fn parse(file: &str, text: &str) -> Result<Plant, Diagnostics> {
    let idx = LineIndex::new(file, text);
    let (root, errors) = DeTable::parse_recoverable(text);
    if !errors.is_empty() {
        let mut diags: Vec<Diagnostic> = errors
            .iter()
            .map(|e| Diagnostic {
                location: Some(idx.location(e.span().map(|s| s.start).unwrap_or(0))),
                key: String::new(),
                message: format!("TOML syntax: {}", e.message().trim().replace('\n', "; ")),
            })
            .collect();
        sort(&mut diags);
        return Err(Diagnostics(diags));
    }
    let mut cx = Cx::new(idx);
    let top = Tbl {
        table: root.get_ref(),
        at: 0,
        key: "",
    };
    cx.check_keys(top, TOP_KEYS, "at the top of the file");

    let name = cx
        .required(top, "name")
        .and_then(|v| non_empty_string(&mut cx, v, "name"));
    let description = optional_string(&mut cx, top, "description");
    // n is known from the length of `states` even when some names are bad, so that the shapes are still
    // checked; a parameter with a bad value keeps its name, so that expressions using it still compile
    let n = top
        .table
        .get("states")
        .and_then(|v| v.get_ref().as_array())
        .map(|a| a.len())
        .filter(|n| (1..=MAX_STATES).contains(n));
    let states = cx.required(top, "states").and_then(|v| read_states(&mut cx, v));
    let (inputs, outputs, inputs_at, outputs_at) = read_channel_names(&mut cx, top);
    let parameters = match top.table.get("parameters") {
        Some(v) => read_parameters(&mut cx, v),
        None => Vec::new(),
    };
    let simulation = cx
        .required(top, "simulation")
        .and_then(|v| read_simulation(&mut cx, v));
    let mut known = Known {
        dir: std::path::Path::new(file)
            .parent()
            .map(std::path::Path::to_path_buf)
            .unwrap_or_default(),
        n,
        m: None,
        parameters,
        simulation,
        inputs,
        outputs,
        inputs_at,
        outputs_at,
    };
    let disturbances = match top.table.get("disturbances") {
        Some(v) => read_disturbances(&mut cx, v, &mut known),
        None => {
            known.m = Some(0);
            Some(Vec::new())
        }
    };
    let inputs = cx
        .required(top, "input")
        .and_then(|v| read_inputs(&mut cx, v, &known));
    let noise = cx
        .required(top, "noise")
        .and_then(|v| read_noises(&mut cx, v, &known));
    let initial = cx
        .required(top, "initial")
        .and_then(|v| read_initial(&mut cx, v, &known));
    let model = cx
        .required(top, "model")
        .and_then(|v| read_model(&mut cx, v, &known));
    let faults = match top.table.get("faults") {
        Some(v) => read_faults(&mut cx, v, &known),
        None => Some(Vec::new()),
    };
    let default_poles = match top.table.get("observers") {
        Some(v) => read_observers(&mut cx, v, &known),
        None => Some(None),
    };
    let banks = match top.table.get("banks") {
        Some(v) => read_banks(&mut cx, v, &known, default_poles.as_ref().map(|p| p.as_ref())),
        None => Some(Vec::new()),
    };

    let assembled = (|| {
        Some(Plant {
            name: name?,
            description: description?,
            states: states?,
            parameters: known.parameters.clone(),
            model: model.as_ref()?.0.clone(),
            input_names: known.inputs.clone()?,
            output_names: known.outputs.clone()?,
            inputs: inputs?,
            disturbances: disturbances?,
            noise: noise?,
            initial: initial?,
            faults: faults?,
            simulation: known.simulation.clone()?,
            default_poles: default_poles?.map(|p| p.0),
            banks: banks?,
            source: source_map(&cx, root.get_ref()),
        })
    })();
    if let (Some(plant), true) = (&assembled, cx.diags.is_empty()) {
        if let Some((_, spans)) = &model {
            check_evaluation(&mut cx, plant, spans, root.get_ref());
        }
    }
    match assembled {
        Some(plant) if cx.diags.is_empty() => Ok(plant),
        _ => {
            let mut diags = cx.diags;
            if diags.is_empty() {
                // cannot happen: every missing piece reported a problem; keep the promise of an error
                diags.push(Diagnostic {
                    location: Some(cx.idx.location(0)),
                    key: String::new(),
                    message: "the file does not describe a complete plant".into(),
                });
            }
            sort(&mut diags);
            Err(Diagnostics(diags))
        }
    }
}

/// Where the faults, their deviations, the banks and the duration are written.
fn source_map(cx: &Cx<'_>, root: &DeTable<'_>) -> crate::SourceMap {
    let at = |v: Option<&Val<'_>>| v.map(|v| cx.idx.location(v.span().start));
    let tables = |key: &str| -> Vec<&DeTable<'_>> {
        root.get(key)
            .and_then(|v| v.get_ref().as_array())
            .map(|a| a.iter().filter_map(|t| t.get_ref().as_table()).collect())
            .unwrap_or_default()
    };
    let faults = tables("faults");
    crate::SourceMap::new(
        cx.idx.file().to_string(),
        tables("banks").iter().map(|t| at(t.get("name"))).collect(),
        faults.iter().map(|t| at(t.get("name"))).collect(),
        faults
            .iter()
            .map(|t| {
                let Some(d) = t.get("deviations").and_then(|d| d.get_ref().as_table()) else {
                    return Vec::new();
                };
                entries_in_order(d)
                    .into_iter()
                    .map(|(k, _)| Some(cx.idx.location(k.span().start)))
                    .collect()
            })
            .collect(),
        at(root
            .get("simulation")
            .and_then(|s| s.get_ref().as_table())
            .and_then(|s| s.get("duration"))),
    )
}

fn sort(diags: &mut [Diagnostic]) {
    diags.sort_by_key(|d| d.location.as_ref().map(|l| (l.line, l.column)));
}

// ---------------------------------------------------------------------------------------------------------
// Small readers

fn non_empty_string(cx: &mut Cx<'_>, v: &Val<'_>, key: &str) -> Option<String> {
    let s = cx.string(v, key)?;
    if s.trim().is_empty() {
        cx.error(v.span().start, key, "must not be empty");
        return None;
    }
    Some(s.to_string())
}

/// An optional free-text key: `Some("")` when absent, `None` when present but not a string.
fn optional_string(cx: &mut Cx<'_>, t: Tbl<'_, '_>, name: &str) -> Option<String> {
    match t.table.get(name) {
        Some(v) => cx.string(v, &join(t.key, name)).map(str::to_string),
        None => Some(String::new()),
    }
}

/// A required number satisfying `ok`, else the error `what` ("must be positive").
fn number_where(
    cx: &mut Cx<'_>,
    t: Tbl<'_, '_>,
    name: &str,
    ok: impl Fn(f64) -> bool,
    what: &str,
) -> Option<f64> {
    let key = join(t.key, name);
    let v = cx.required(t, name)?;
    checked(cx, v, &key, ok, what)
}

fn checked(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, ok: impl Fn(f64) -> bool, what: &str) -> Option<f64> {
    let x = cx.number(v, key)?;
    if !ok(x) {
        cx.error(v.span().start, key, format!("{what}; it is {}", num(x)));
        return None;
    }
    Some(x)
}

/// An optional number (default when absent) satisfying `ok`.
fn optional_number_where(
    cx: &mut Cx<'_>,
    t: Tbl<'_, '_>,
    name: &str,
    default: f64,
    ok: impl Fn(f64) -> bool,
    what: &str,
) -> Option<f64> {
    match t.table.get(name) {
        Some(v) => checked(cx, v, &join(t.key, name), ok, what),
        None => Some(default),
    }
}

/// A number or the string "random".
fn timing(cx: &mut Cx<'_>, v: &Val<'_>, key: &str) -> Option<(Timing, usize)> {
    let at = v.span().start;
    match v.get_ref() {
        DeValue::String(s) if s.as_ref() == "random" => Some((Timing::Random, at)),
        DeValue::String(s) => {
            cx.error(
                at,
                key,
                format!("expected a number of seconds or \"random\", found \"{s}\""),
            );
            None
        }
        _ => cx.number(v, key).map(|x| (Timing::Fixed(x), at)),
    }
}

/// An array of tables `section` each read by `read` (the item and where its name is written), whose
/// names (`name`) must be unique among them (`what` names them in the error): the items when every one
/// was read and no name repeats.
fn read_named<T>(
    cx: &mut Cx<'_>,
    items: &[Val<'_>],
    section: &str,
    what: &str,
    mut read: impl FnMut(&mut Cx<'_>, &Val<'_>, &str) -> Option<(T, usize)>,
    name: impl Fn(&T) -> &str,
) -> Option<Vec<T>> {
    let mut out = Vec::new();
    let mut names = Vec::new();
    let mut ok = true;
    for (i, item) in items.iter().enumerate() {
        let key = index(section, i);
        match read(cx, item, &key) {
            Some((x, at)) => {
                names.push((name(&x).to_string(), at, join(&key, "name")));
                out.push(x);
            }
            None => ok = false,
        }
    }
    let before = cx.diags.len();
    check_unique(cx, &names, what);
    (ok && before == cx.diags.len()).then_some(out)
}

/// Names must be unique: report each repeat, naming the line of the first.
fn check_unique(cx: &mut Cx<'_>, names: &[(String, usize, String)], what: &str) {
    for (i, (name, at, key)) in names.iter().enumerate() {
        if let Some((_, first, _)) = names[..i].iter().find(|(n, _, _)| n == name) {
            let line = cx.idx.location(*first).line;
            cx.error(
                *at,
                key.clone(),
                format!("duplicate {what} \"{name}\" (first given at line {line})"),
            );
        }
    }
}

// ---------------------------------------------------------------------------------------------------------
// Sections

fn read_states(cx: &mut Cx<'_>, v: &Val<'_>) -> Option<Vec<String>> {
    let items = cx.array(v, "states")?;
    if items.is_empty() {
        cx.error(v.span().start, "states", "there must be at least one state");
        return None;
    }
    if items.len() > MAX_STATES {
        cx.error(
            v.span().start,
            "states",
            format!(
                "{} states, more than the limit of {MAX_STATES} (the observers' and the simulator's dense matrices; docs/plant-format.md)",
                items.len()
            ),
        );
        return None;
    }
    let mut names = Vec::new();
    let mut ok = true;
    for (i, item) in items.iter().enumerate() {
        let key = index("states", i);
        match non_empty_string(cx, item, &key) {
            Some(s) => names.push((s, item.span().start, key)),
            None => ok = false,
        }
    }
    let before = cx.diags.len();
    check_unique(cx, &names, "state");
    (ok && cx.diags.len() == before).then(|| names.into_iter().map(|(s, _, _)| s).collect())
}

/// `inputs = [...]` and `outputs = [...]`: the names of the inputs and the outputs (the defaults
/// `["u"]` and `["y"]` when absent), each list non-empty, at most [`MAX_CHANNELS`] long, its names
/// non-empty, unique and usable as CSV column names; an input and an output may not share a name.
/// Returns the names (`None` when a list is bad) and where each list is written.
#[allow(clippy::type_complexity)]
fn read_channel_names(
    cx: &mut Cx<'_>,
    top: Tbl<'_, '_>,
) -> (
    Option<Vec<String>>,
    Option<Vec<String>>,
    Option<usize>,
    Option<usize>,
) {
    let read = |cx: &mut Cx<'_>,
                key: &str,
                default: &str,
                what: &str|
     -> (Option<Vec<(String, usize)>>, Option<usize>) {
        let Some(v) = top.table.get(key) else {
            return (Some(vec![(default.to_string(), 0)]), None);
        };
        let at = v.span().start;
        let Some(items) = cx.array(v, key) else {
            return (None, Some(at));
        };
        if items.is_empty() {
            cx.error(
                at,
                key,
                format!(
                    "there must be at least one {what} (leave `{key}` out for one {what} named `{default}`)"
                ),
            );
            return (None, Some(at));
        }
        if items.len() > MAX_CHANNELS {
            cx.error(
                at,
                key,
                format!(
                    "{} {what}s, more than the limit of {MAX_CHANNELS} (docs/plant-format.md)",
                    items.len()
                ),
            );
            return (None, Some(at));
        }
        let mut names = Vec::new();
        let mut ok = true;
        for (i, item) in items.iter().enumerate() {
            let ikey = index(key, i);
            let Some(s) = non_empty_string(cx, item, &ikey) else {
                ok = false;
                continue;
            };
            if let Some(c) = s.chars().find(|c| matches!(c, ',' | '"' | '\n' | '\r')) {
                cx.error(
                    item.span().start,
                    ikey,
                    format!(
                        "the {what} name {s:?} contains {c:?}: names of inputs and outputs are CSV column names (no comma, quote or line break)"
                    ),
                );
                ok = false;
                continue;
            }
            names.push((s, item.span().start, ikey));
        }
        let before = cx.diags.len();
        check_unique(cx, &names, what);
        let names =
            (ok && cx.diags.len() == before).then(|| names.into_iter().map(|(s, at, _)| (s, at)).collect());
        (names, Some(at))
    };
    let (inputs, inputs_at) = read(cx, "inputs", "u", "input");
    let (outputs, outputs_at) = read(cx, "outputs", "y", "output");
    let (mut inputs_ok, mut outputs_ok) = (inputs.is_some(), outputs.is_some());
    if let (Some(ins), Some(outs)) = (&inputs, &outputs) {
        for (j, (name, at)) in outs.iter().enumerate() {
            if ins.iter().any(|(n, _)| n == name) {
                // reported at the list the file wrote (the outputs, unless only the inputs are given)
                let (at, key, other) = match (outputs_at, inputs_at) {
                    (Some(_), _) => (*at, index("outputs", j), "an input"),
                    (None, _) => {
                        let i = ins.iter().position(|(n, _)| n == name).unwrap_or(0);
                        (ins[i].1, index("inputs", i), "the output (named by default)")
                    }
                };
                cx.error(
                    at,
                    key,
                    format!("`{name}` names {other} too: inputs and outputs need different names (they are columns of one CSV file)"),
                );
                if outputs_at.is_some() {
                    outputs_ok = false;
                } else {
                    inputs_ok = false;
                }
            }
        }
    }
    let strip = |v: Option<Vec<(String, usize)>>, ok: bool| {
        v.filter(|_| ok).map(|v| v.into_iter().map(|(s, _)| s).collect())
    };
    (
        strip(inputs, inputs_ok),
        strip(outputs, outputs_ok),
        inputs_at,
        outputs_at,
    )
}

fn read_parameters(cx: &mut Cx<'_>, v: &Val<'_>) -> Vec<(String, f64)> {
    let Some(t) = (match v.get_ref() {
        DeValue::Table(t) => Some(t),
        _ => {
            cx.error(
                v.span().start,
                "parameters",
                "expected a table of name = nominal value",
            );
            None
        }
    }) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for (k, val) in entries_in_order(t) {
        let name = k.get_ref().as_ref();
        let key = join("parameters", name);
        if !is_parameter_name(name) {
            let why = if FUNCTIONS.contains(&name) {
                "is a function of the expression language".to_string()
            } else if CONSTANTS.contains(&name) {
                "is a constant of the expression language".to_string()
            } else {
                "is not a valid name: use letters, digits and `_`, starting with a letter or `_`".to_string()
            };
            cx.error(k.span().start, key.clone(), format!("`{name}` {why}"));
            continue;
        }
        let x = cx.number(val, &key).unwrap_or(f64::NAN);
        out.push((name.to_string(), x));
    }
    out
}

fn read_simulation(cx: &mut Cx<'_>, v: &Val<'_>) -> Option<Simulation> {
    let t = cx.table(v, "simulation", &["sample_time", "duration"])?;
    let h = number_where(
        cx,
        t,
        "sample_time",
        |x| x > 0.0,
        "the sample time must be positive",
    );
    let duration = cx.required(t, "duration").and_then(|d| {
        let x = cx.number(d, "simulation.duration")?;
        let h = h?;
        if x <= h {
            cx.error(
                d.span().start,
                "simulation.duration",
                format!(
                    "the duration ({} s) must be longer than the sample time ({} s)",
                    num(x),
                    num(h)
                ),
            );
            return None;
        }
        if let Err(message) = Simulation::check_samples(x, h) {
            cx.error(d.span().start, "simulation.duration", message);
            return None;
        }
        Some(x)
    });
    Some(Simulation {
        sample_time: h?,
        duration: duration?,
    })
}
