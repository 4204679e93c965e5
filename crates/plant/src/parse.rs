//! Reading a plant file: every key checked, every problem reported with its key and location.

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
use crate::fault::{Deviation, FaultHypothesis, SWITCHING_KINDS, Switching, Timing};
use crate::limits::{MAX_HARMONICS, MAX_STATES};
use crate::model::{Entry, Model};
use crate::read::{Cx, Tbl, Val, entries_in_order, index, join};
use crate::recorded::{
    DEFAULT_PRBS_ORDER, INTERPOLATIONS, Interpolation, MAX_PRBS_ORDER, MIN_PRBS_ORDER, MSequence, Recording,
};
use crate::signal::{Disturbance, Harmonic, INPUT_KINDS, InitialBox, InputSignal, Noise, Phase, Simulation};

const TOP_KEYS: &[&str] = &[
    "name",
    "description",
    "states",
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
}

/// Byte offsets of every entry of the model, for errors found when evaluating it.
struct ModelSpans {
    f: Vec<usize>,
    g: Vec<usize>,
    h: Vec<usize>,
    e: Vec<usize>,
    d: usize,
}

impl ModelSpans {
    fn at(&self, entry: Entry, n: usize, m: usize) -> usize {
        let got = match entry {
            Entry::F(i, j) => self.f.get(i * n + j),
            Entry::G(i) => self.g.get(i),
            Entry::H(j) => self.h.get(j),
            Entry::E(i, j) => self.e.get(i * m + j),
            Entry::D => Some(&self.d),
        };
        got.copied().unwrap_or(0)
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
    };
    let disturbances = match top.table.get("disturbances") {
        Some(v) => read_disturbances(&mut cx, v, &mut known),
        None => {
            known.m = Some(0);
            Some(Vec::new())
        }
    };
    let input = cx
        .required(top, "input")
        .and_then(|v| read_input(&mut cx, v, &known));
    let noise = cx.required(top, "noise").and_then(|v| read_noise(&mut cx, v));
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
            input: input?,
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

fn nyquist_check(cx: &mut Cx<'_>, at: usize, key: &str, frequency: f64, known: &Known) -> bool {
    if let Some(sim) = &known.simulation {
        let ny = sim.nyquist();
        if frequency >= ny {
            cx.error(
                at,
                key,
                format!(
                    "the frequency {} Hz is not below the Nyquist frequency {} Hz of the sample time {} s",
                    num(frequency),
                    num(ny),
                    num(sim.sample_time)
                ),
            );
            return false;
        }
    }
    true
}

fn read_disturbances(cx: &mut Cx<'_>, v: &Val<'_>, known: &mut Known) -> Option<Vec<Disturbance>> {
    let items = cx.array(v, "disturbances")?;
    known.m = Some(items.len());
    let mut out = Vec::new();
    let mut names = Vec::new();
    let mut ok = true;
    for (i, item) in items.iter().enumerate() {
        let key = index("disturbances", i);
        match read_disturbance(cx, item, &key, known) {
            Some((d, at)) => {
                names.push((d.name.clone(), at, join(&key, "name")));
                out.push(d);
            }
            None => ok = false,
        }
    }
    let before = cx.diags.len();
    check_unique(cx, &names, "disturbance channel");
    // The limit on all channels together: reported at the first harmonic past it.
    let mut seen = 0usize;
    'count: for (i, item) in items.iter().enumerate() {
        let Some(hs) = item
            .get_ref()
            .as_table()
            .and_then(|t| t.get("harmonics"))
            .and_then(|h| h.get_ref().as_array())
        else {
            continue;
        };
        for (j, h) in hs.iter().enumerate() {
            seen += 1;
            if seen > MAX_HARMONICS {
                let total: usize = items
                    .iter()
                    .filter_map(|it| it.get_ref().as_table()?.get("harmonics")?.get_ref().as_array())
                    .map(|a| a.len())
                    .sum();
                cx.error(
                    h.span().start,
                    index(&join(&index("disturbances", i), "harmonics"), j),
                    format!(
                        "the disturbances have {total} harmonics in all, more than the limit of {MAX_HARMONICS} (each is two states of the simulator's and the Kalman banks' dense matrices; docs/plant-format.md)"
                    ),
                );
                ok = false;
                break 'count;
            }
        }
    }
    (ok && before == cx.diags.len()).then_some(out)
}

fn read_disturbance(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, known: &Known) -> Option<(Disturbance, usize)> {
    let t = cx.table(v, key, &["name", "description", "harmonics"])?;
    let name_v = cx.required(t, "name");
    let name = name_v.and_then(|n| non_empty_string(cx, n, &join(key, "name")));
    let description = optional_string(cx, t, "description");
    let hkey = join(key, "harmonics");
    let harmonics = cx.required(t, "harmonics").and_then(|h| {
        let items = cx.array(h, &hkey)?;
        let mut out = Vec::new();
        let mut ok = true;
        for (i, item) in items.iter().enumerate() {
            match read_harmonic(cx, item, &index(&hkey, i), known) {
                Some(h) => out.push(h),
                None => ok = false,
            }
        }
        ok.then_some(out)
    });
    Some((
        Disturbance {
            name: name?,
            description: description?,
            harmonics: harmonics?,
        },
        name_v?.span().start,
    ))
}

fn read_harmonic(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, known: &Known) -> Option<Harmonic> {
    let t = cx.table(v, key, &["amplitude", "period", "frequency", "phase"])?;
    let amplitude = cx.required(t, "amplitude").and_then(|v| {
        let akey = join(key, "amplitude");
        let (lo, hi) = number_or_interval(cx, v, &akey, "[smallest, largest] amplitude")?;
        if !(lo >= 0.0 && lo <= hi) {
            cx.error(
                v.span().start,
                akey,
                format!(
                    "an amplitude must not be negative, and an interval must be [smallest, largest]; it is [{}, {}]",
                    num(lo),
                    num(hi)
                ),
            );
            return None;
        }
        Some((lo, hi))
    });
    let frequency = match (t.table.get("period"), t.table.get("frequency")) {
        (Some(_), Some(f)) => {
            cx.error(
                f.span().start,
                join(key, "frequency"),
                "give either `period` or `frequency`, not both",
            );
            None
        }
        (None, None) => {
            cx.error(
                t.at,
                join(key, "period"),
                format!("missing key `period` (seconds) or `frequency` (Hz) in {key}"),
            );
            None
        }
        (Some(p), None) => {
            let k = join(key, "period");
            checked(cx, p, &k, |x| x > 0.0, "a period must be positive").and_then(|p_s| {
                let f = 1.0 / p_s;
                if let Some(sim) = &known.simulation
                    && p_s <= 2.0 * sim.sample_time
                {
                    cx.error(
                        p.span().start,
                        k.as_str(),
                        format!(
                            "the period {} s is not longer than twice the sample time {} s (the Nyquist limit)",
                            num(p_s),
                            num(sim.sample_time)
                        ),
                    );
                    return None;
                }
                Some(f)
            })
        }
        (None, Some(f)) => {
            let k = join(key, "frequency");
            checked(cx, f, &k, |x| x > 0.0, "a frequency must be positive")
                .and_then(|x| nyquist_check(cx, f.span().start, &k, x, known).then_some(x))
        }
    };
    let phase = match t.table.get("phase") {
        Some(p) => {
            let pkey = join(key, "phase");
            let fixed = matches!(p.get_ref(), DeValue::Integer(_) | DeValue::Float(_));
            let (lo, hi) = number_or_interval(cx, p, &pkey, "[lowest, highest] phase in radians")?;
            if !(lo <= hi && hi - lo <= std::f64::consts::TAU) {
                cx.error(
                    p.span().start,
                    pkey,
                    format!(
                        "a phase interval must be [lowest, highest] radians, at most 2π wide; it is [{}, {}]",
                        num(lo),
                        num(hi)
                    ),
                );
                return None;
            }
            Some(if fixed {
                Phase::Fixed(lo)
            } else {
                Phase::Within(lo, hi)
            })
        }
        None => Some(Phase::Random),
    };
    let (amplitude_min, amplitude) = amplitude?;
    Some(Harmonic {
        amplitude,
        amplitude_min,
        frequency: frequency?,
        phase: phase?,
    })
}

fn read_input(cx: &mut Cx<'_>, v: &Val<'_>, known: &Known) -> Option<InputSignal> {
    read_input_at(cx, v, "input", known, true)
}

/// `[input]`, or one of its `terms` (`key` = `input.terms[i]`, where a sum is not allowed).
fn read_input_at(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, known: &Known, top: bool) -> Option<InputSignal> {
    const ALL: &[&str] = &[
        "kind",
        "value",
        "amplitude",
        "frequency",
        "phase",
        "offset",
        "start",
        "slope",
        "bit_time",
        "order",
        "seed",
        "file",
        "column",
        "time_column",
        "interpolation",
        "terms",
    ];
    let DeValue::Table(table) = v.get_ref() else {
        cx.table(v, key, ALL);
        return None;
    };
    let t = Tbl {
        table,
        at: v.span().start,
        key,
    };
    let kinds: Vec<&str> = INPUT_KINDS
        .iter()
        .copied()
        .filter(|k| top || *k != "sum")
        .collect();
    let kind = cx
        .required(t, "kind")
        .and_then(|k| cx.choice(k, &join(key, "kind"), "input kind", &kinds));
    let Some(kind) = kind.map(|i| kinds[i]) else {
        cx.check_keys(t, ALL, "");
        return None;
    };
    let keys: &[&str] = match kind {
        "constant" => &["kind", "value"],
        "step" => &["kind", "amplitude", "start", "offset"],
        "ramp" => &["kind", "slope", "start", "offset"],
        "prbs" => &[
            "kind",
            "amplitude",
            "bit_time",
            "order",
            "seed",
            "start",
            "offset",
        ],
        "csv" => &["kind", "file", "column", "time_column", "interpolation"],
        "sum" => &["kind", "terms"],
        _ => &["kind", "amplitude", "frequency", "phase", "offset"],
    };
    cx.check_keys(t, keys, &format!("for kind = \"{kind}\""));
    let any = |_: f64| true;
    let start = |cx: &mut Cx<'_>, what: &str| optional_number_where(cx, t, "start", 0.0, |x| x >= 0.0, what);
    match kind {
        "constant" => Some(InputSignal::Constant {
            value: number_where(cx, t, "value", any, "")?,
        }),
        "step" => {
            let amplitude = number_where(cx, t, "amplitude", any, "");
            let start = start(cx, "the step cannot start before 0");
            let offset = optional_number_where(cx, t, "offset", 0.0, any, "");
            Some(InputSignal::Step {
                amplitude: amplitude?,
                start: start?,
                offset: offset?,
            })
        }
        "ramp" => {
            let slope = number_where(cx, t, "slope", any, "");
            let start = start(cx, "the ramp cannot start before 0");
            let offset = optional_number_where(cx, t, "offset", 0.0, any, "");
            Some(InputSignal::Ramp {
                slope: slope?,
                start: start?,
                offset: offset?,
            })
        }
        "prbs" => read_prbs(cx, t, known),
        "csv" => read_recorded(cx, t, known).map(InputSignal::Recorded),
        "sum" => {
            let tkey = join(key, "terms");
            let items = cx.required(t, "terms").and_then(|v| cx.array(v, &tkey))?;
            if items.is_empty() {
                cx.error(t.at, tkey.as_str(), "a sum needs at least one term");
                return None;
            }
            let mut terms = Vec::new();
            let mut ok = true;
            for (i, item) in items.iter().enumerate() {
                match read_input_at(cx, item, &index(&tkey, i), known, false) {
                    Some(s) => terms.push(s),
                    None => ok = false,
                }
            }
            ok.then_some(InputSignal::Sum(terms))
        }
        wave => {
            let amplitude = number_where(
                cx,
                t,
                "amplitude",
                |x| x >= 0.0,
                "an amplitude must not be negative",
            );
            let fkey = join(key, "frequency");
            let frequency = cx.required(t, "frequency").and_then(|f| {
                let x = checked(cx, f, &fkey, |x| x > 0.0, "a frequency must be positive")?;
                nyquist_check(cx, f.span().start, &fkey, x, known).then_some(x)
            });
            let phase = optional_number_where(cx, t, "phase", 0.0, any, "");
            let offset = optional_number_where(cx, t, "offset", 0.0, any, "");
            let (amplitude, frequency, phase, offset) = (amplitude?, frequency?, phase?, offset?);
            Some(if wave == "sine" {
                InputSignal::Sine {
                    amplitude,
                    frequency,
                    phase,
                    offset,
                }
            } else {
                InputSignal::Square {
                    amplitude,
                    frequency,
                    phase,
                    offset,
                }
            })
        }
    }
}

/// A whole number in `lo..=hi` (written as a TOML integer or an integral float).
fn whole_number(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, lo: u64, hi: u64) -> Option<u64> {
    let x = cx.number(v, key)?;
    if x.fract() != 0.0 || x < lo as f64 || x > hi as f64 {
        cx.error(
            v.span().start,
            key,
            format!("must be a whole number from {lo} to {hi}; it is {}", num(x)),
        );
        return None;
    }
    Some(x as u64)
}

fn read_prbs(cx: &mut Cx<'_>, t: Tbl<'_, '_>, known: &Known) -> Option<InputSignal> {
    let amplitude = number_where(
        cx,
        t,
        "amplitude",
        |x| x >= 0.0,
        "an amplitude must not be negative",
    );
    let bkey = join(t.key, "bit_time");
    let bit_time = cx.required(t, "bit_time").and_then(|b| {
        let x = checked(cx, b, &bkey, |x| x > 0.0, "a bit time must be positive")?;
        if let Some(sim) = &known.simulation
            && x < sim.sample_time * (1.0 - 1e-9)
        {
            cx.error(
                b.span().start,
                bkey.as_str(),
                format!(
                    "the bit time {} s is shorter than the sample time {} s: bits would be skipped",
                    num(x),
                    num(sim.sample_time)
                ),
            );
            return None;
        }
        Some(x)
    });
    let order = match t.table.get("order") {
        Some(v) => whole_number(
            cx,
            v,
            &join(t.key, "order"),
            MIN_PRBS_ORDER.into(),
            MAX_PRBS_ORDER.into(),
        ),
        None => Some(DEFAULT_PRBS_ORDER),
    };
    let seed = match t.table.get("seed") {
        Some(v) => whole_number(cx, v, &join(t.key, "seed"), 0, 1 << 53),
        None => Some(1),
    };
    let start = optional_number_where(
        cx,
        t,
        "start",
        0.0,
        |x| x >= 0.0,
        "the sequence cannot start before 0",
    );
    let offset = optional_number_where(cx, t, "offset", 0.0, |_| true, "");
    let (order, seed) = (order?, seed?);
    Some(InputSignal::Prbs {
        amplitude: amplitude?,
        bit_time: bit_time?,
        start: start?,
        offset: offset?,
        // the order was checked to be in range
        sequence: MSequence::new(order as u32, seed)?,
        seed,
    })
}

/// `kind = "csv"`: the file read relative to the plant file's folder, its times checked to cover the
/// simulation (first row at or before 0, last at or after the last sample).
fn read_recorded(cx: &mut Cx<'_>, t: Tbl<'_, '_>, known: &Known) -> Option<Recording> {
    let fkey = join(t.key, "file");
    let file_v = cx.required(t, "file");
    let file = file_v.and_then(|f| non_empty_string(cx, f, &fkey));
    let column = match t.table.get("column") {
        Some(c) => non_empty_string(cx, c, &join(t.key, "column")),
        None => {
            cx.error(
                t.at,
                join(t.key, "column"),
                format!(
                    "missing key `column` in {}: the CSV column of the input's values",
                    t.key
                ),
            );
            None
        }
    };
    let time_column = match t.table.get("time_column") {
        Some(c) => non_empty_string(cx, c, &join(t.key, "time_column")),
        None => Some("t".to_string()),
    };
    let interpolation = match t.table.get("interpolation") {
        Some(i) => cx
            .choice(i, &join(t.key, "interpolation"), "interpolation", INTERPOLATIONS)
            .map(|i| [Interpolation::Hold, Interpolation::Linear][i]),
        None => Some(Interpolation::Hold),
    };
    let (file, file_v, column, time_column, interpolation) =
        (file?, file_v?, column?, time_column?, interpolation?);
    let at = file_v.span().start;
    let path = known.dir.join(&file);
    let text = match std::fs::read(&path) {
        Ok(bytes) => match String::from_utf8(bytes) {
            Ok(text) => text,
            Err(e) => {
                cx.error(
                    at,
                    fkey,
                    format!(
                        "{} is not valid UTF-8 text (first bad byte at offset {})",
                        path.display(),
                        e.utf8_error().valid_up_to()
                    ),
                );
                return None;
            }
        },
        Err(e) => {
            cx.error(at, fkey, format!("cannot read {}: {e}", path.display()));
            return None;
        }
    };
    let recording = match Recording::from_csv(&file, &text, &time_column, &column, interpolation) {
        Ok(r) => r,
        Err(e) => {
            let place = if e.line == 0 {
                path.display().to_string()
            } else {
                format!("{}:{}", path.display(), e.line)
            };
            cx.error(at, fkey, format!("{place}: {}", e.message));
            return None;
        }
    };
    if let Some(sim) = &known.simulation {
        let (first, last) = (recording.times()[0], *recording.times().last()?);
        let end = (sim.samples() - 1) as f64 * sim.sample_time;
        let slack = 1e-9 * sim.sample_time;
        if first > slack || last < end - slack {
            cx.error(
                at,
                fkey,
                format!(
                    "{}: the recording covers {} s to {} s, the simulation 0 s to {} s; the recording must cover the whole run",
                    path.display(),
                    num(first),
                    num(last),
                    num(end)
                ),
            );
            return None;
        }
    }
    Some(recording)
}

fn read_noise(cx: &mut Cx<'_>, v: &Val<'_>) -> Option<Noise> {
    let t = cx.table(v, "noise", &["sigma", "bandwidth", "k", "clip"])?;
    let sigma = number_where(cx, t, "sigma", |x| x >= 0.0, "sigma must not be negative");
    let bandwidth = number_where(cx, t, "bandwidth", |x| x > 0.0, "the bandwidth must be positive");
    let k = number_where(cx, t, "k", |x| x > 0.0, "k must be positive");
    let clip = match t.table.get("clip") {
        Some(c) => cx.boolean(c, "noise.clip"),
        None => Some(false),
    };
    Some(Noise {
        sigma: sigma?,
        bandwidth: bandwidth?,
        k: k?,
        clip: clip?,
    })
}

/// A list of exactly n numbers (n when known).
/// A number `x` (read as the interval `[x, x]`) or an array of two numbers `[lo, hi]`.
fn number_or_interval(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, what: &str) -> Option<(f64, f64)> {
    if matches!(v.get_ref(), DeValue::Array(_)) {
        let xs = vector(cx, v, key, Some(2), what)?;
        Some((xs[0].0, xs[1].0))
    } else {
        let x = cx.number(v, key)?;
        Some((x, x))
    }
}

fn vector(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    key: &str,
    n: Option<usize>,
    what: &str,
) -> Option<Vec<(f64, usize)>> {
    let xs = cx.numbers(v, key)?;
    if let Some(n) = n
        && xs.len() != n
    {
        cx.error(
            v.span().start,
            key,
            format!("has {} entries, expected {n} ({what})", xs.len()),
        );
        return None;
    }
    Some(xs)
}

fn read_initial(cx: &mut Cx<'_>, v: &Val<'_>, known: &Known) -> Option<InitialBox> {
    let t = cx.table(v, "initial", &["lo", "hi"])?;
    let lo = cx
        .required(t, "lo")
        .and_then(|x| vector(cx, x, "initial.lo", known.n, "one per state"));
    let hi = cx
        .required(t, "hi")
        .and_then(|x| vector(cx, x, "initial.hi", known.n, "one per state"));
    let (lo, hi) = (lo?, hi?);
    let mut ok = true;
    for (i, (l, h)) in lo.iter().zip(&hi).enumerate() {
        if l.0 > h.0 {
            cx.error(
                l.1,
                index("initial.lo", i),
                format!("lo[{i}] = {} is greater than hi[{i}] = {}", num(l.0), num(h.0)),
            );
            ok = false;
        }
    }
    ok.then(|| InitialBox {
        lo: lo.iter().map(|x| x.0).collect(),
        hi: hi.iter().map(|x| x.0).collect(),
    })
}

// ---------------------------------------------------------------------------------------------------------
// The model

/// The byte offset in the file of character `column` (1-based) of the string value `v` whose content is
/// `s`; the string's start when the mapping is not exact (escapes, multi-line strings).
fn column_offset(cx: &Cx<'_>, v: &Val<'_>, s: &str, column: usize) -> usize {
    let raw = cx.source_of(v);
    let start = v.span().start;
    let plain = (raw.len() == s.len() + 2)
        && ((raw.starts_with('"') && !raw.contains('\\')) || raw.starts_with('\''))
        && raw.get(1..raw.len() - 1) == Some(s);
    if !plain {
        return start;
    }
    let byte = s
        .char_indices()
        .nth(column.saturating_sub(1))
        .map(|(b, _)| b)
        .unwrap_or(s.len());
    start + 1 + byte
}

fn entry_expr(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, names: &[&str]) -> Option<Expr> {
    match v.get_ref() {
        DeValue::String(s) => match Expr::parse(s, names) {
            Ok(e) => Some(e),
            Err(e) => {
                let at = column_offset(cx, v, s, e.column);
                cx.error(
                    at,
                    key,
                    format!("in the expression \"{s}\" at column {}: {}", e.column, e.message),
                );
                None
            }
        },
        DeValue::Integer(_) | DeValue::Float(_) => {
            let x = cx.number(v, key)?;
            Some(Expr::constant(x))
        }
        other => {
            let found = match other {
                DeValue::Boolean(_) => "a boolean",
                DeValue::Array(_) => "an array",
                DeValue::Table(_) => "a table",
                _ => "a date-time",
            };
            cx.error(
                v.span().start,
                key,
                format!("expected a number or an expression string, found {found}"),
            );
            None
        }
    }
}

/// A list of entries (a row of a matrix, or G, or H): the expressions and their offsets.
fn entry_row(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    key: &str,
    len: Option<usize>,
    what: &str,
    names: &[&str],
) -> Option<Vec<(Expr, usize)>> {
    let items = cx.array(v, key)?;
    let mut out = Vec::new();
    let mut ok = true;
    for (j, item) in items.iter().enumerate() {
        match entry_expr(cx, item, &index(key, j), names) {
            Some(e) => out.push((e, item.span().start)),
            None => ok = false,
        }
    }
    if let Some(len) = len
        && items.len() != len
    {
        cx.error(
            v.span().start,
            key,
            format!("has {} entries, expected {len} ({what})", items.len()),
        );
        return None;
    }
    ok.then_some(out)
}

/// A matrix with `rows` rows of `cols` entries (each when known).
fn entry_matrix(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    key: &str,
    rows: Option<usize>,
    cols: Option<usize>,
    what: (&str, &str),
    names: &[&str],
) -> Option<Vec<(Expr, usize)>> {
    let items = cx.array(v, key)?;
    let mut out = Vec::new();
    let mut ok = true;
    for (i, row) in items.iter().enumerate() {
        match entry_row(cx, row, &index(key, i), cols, what.1, names) {
            Some(r) => out.extend(r),
            None => ok = false,
        }
    }
    if let Some(rows) = rows
        && items.len() != rows
    {
        cx.error(
            v.span().start,
            key,
            format!("has {} rows, expected {rows} ({})", items.len(), what.0),
        );
        return None;
    }
    ok.then_some(out)
}

/// The matrix written `usual` (A, B, C: python-control's names) or `paper` (F, G, H: the paper's): the
/// value and the name used; both given, or neither, is an error.
fn model_key<'a, 'i>(
    cx: &mut Cx<'_>,
    t: Tbl<'a, 'i>,
    (usual, paper): (&'static str, &'static str),
) -> Option<(&'a Val<'i>, &'static str)> {
    match (t.table.get(usual), t.table.get(paper)) {
        (Some(a), Some(_)) => {
            cx.error(
                a.span().start,
                join("model", usual),
                format!("give `{usual}` or `{paper}` (two names of one matrix), not both"),
            );
            None
        }
        (Some(a), None) => Some((a, usual)),
        (None, Some(f)) => Some((f, paper)),
        (None, None) => {
            cx.error(
                t.at,
                join("model", paper),
                format!("missing key `{paper}` (or `{usual}`) in model"),
            );
            None
        }
    }
}

fn read_model(cx: &mut Cx<'_>, v: &Val<'_>, known: &Known) -> Option<(Model, ModelSpans)> {
    let t = cx.table(v, "model", &["F", "G", "H", "E", "A", "B", "C", "D", "dt"])?;
    let dt = match t.table.get("dt") {
        None => Some(None),
        Some(x) => checked(cx, x, "model.dt", |h| h > 0.0, "a sample time must be positive").and_then(|h| {
            if let Some(sim) = &known.simulation
                && (h - sim.sample_time).abs() > 1e-9 * sim.sample_time
            {
                cx.error(
                    x.span().start,
                    "model.dt",
                    format!(
                        "the discrete-time model's dt = {} s differs from simulation.sample_time = {} s: a discrete model is simulated and observed at its own sample time",
                        num(h),
                        num(sim.sample_time)
                    ),
                );
                return None;
            }
            Some(Some(h))
        }),
    };
    let names: Vec<&str> = known.parameters.iter().map(|(n, _)| n.as_str()).collect();
    let (n, m) = (known.n, known.m);
    let fk = model_key(cx, t, ("A", "F"));
    let gk = model_key(cx, t, ("B", "G"));
    let hk = model_key(cx, t, ("C", "H"));
    let f = fk.and_then(|(x, name)| {
        entry_matrix(
            cx,
            x,
            &join("model", name),
            n,
            n,
            ("n × n, one row per state", "one per state"),
            &names,
        )
    });
    let g = gk.and_then(|(x, name)| row_or_column(cx, x, &join("model", name), n, &names));
    let h = hk.and_then(|(x, name)| entry_row(cx, x, &join("model", name), n, "one per state", &names));
    let d = match t.table.get("D") {
        None => Some((Expr::constant(0.0), t.at)),
        Some(x) => scalar_entry(cx, x, "model.D", &names).map(|e| (e, x.span().start)),
    };
    let e = match (t.table.get("E"), m) {
        (Some(x), _) => entry_matrix(
            cx,
            x,
            "model.E",
            n,
            m,
            (
                "n × m, one row per state",
                "one column per disturbance channel, in the order of [[disturbances]]",
            ),
            &names,
        ),
        (None, Some(0)) => Some(Vec::new()),
        (None, Some(m)) => {
            cx.error(
                t.at,
                "model.E",
                format!("missing key `E` in model: with {m} disturbance channels, E is an n × {m} matrix"),
            );
            None
        }
        (None, None) => None,
    };
    let (f, g, h, e, d, n, m, dt) = (f?, g?, h?, e?, d?, n?, m?, dt?);
    // With m = 0 an E given as n empty rows is accepted; E given as [] is n × 0 too.
    let split = |v: Vec<(Expr, usize)>| -> (Vec<Expr>, Vec<usize>) { v.into_iter().unzip() };
    let (f, f_at) = split(f);
    let (g, g_at) = split(g);
    let (h, h_at) = split(h);
    let (e, e_at) = split(e);
    if f.len() != n * n || g.len() != n || h.len() != n || e.len() != n * m {
        return None; // shapes were reported above
    }
    let spelled = [fk?.1, gk?.1, hk?.1];
    Some((
        Model {
            n,
            m,
            f,
            g,
            h,
            e,
            d: d.0,
            names: spelled,
            dt,
        },
        ModelSpans {
            f: f_at,
            g: g_at,
            h: h_at,
            e: e_at,
            d: d.1,
        },
    ))
}

/// The input column: n entries, written as a list (`G = [0, 1]`) or, as python-control and MATLAB
/// write B, as a column of n one-entry rows (`B = [[0], [1]]`).
fn row_or_column(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    key: &str,
    n: Option<usize>,
    names: &[&str],
) -> Option<Vec<(Expr, usize)>> {
    let column = v
        .get_ref()
        .as_array()
        .is_some_and(|a| !a.is_empty() && a.iter().all(|r| r.get_ref().as_array().is_some()));
    if column {
        entry_matrix(
            cx,
            v,
            key,
            n,
            Some(1),
            ("n rows, one per state", "one entry: a single input"),
            names,
        )
    } else {
        entry_row(cx, v, key, n, "one per state", names)
    }
}

/// A scalar entry: a number, an expression, or a 1 × 1 matrix `[[d]]`.
fn scalar_entry(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, names: &[&str]) -> Option<Expr> {
    match v.get_ref() {
        DeValue::Array(rows) => {
            let inner = (rows.len() == 1)
                .then(|| rows.iter().next().and_then(|r| r.get_ref().as_array()))
                .flatten()
                .filter(|r| r.len() == 1)
                .and_then(|r| r.iter().next());
            match inner {
                Some(x) => entry_expr(cx, x, &index(&index(key, 0), 0), names),
                _ => {
                    cx.error(
                        v.span().start,
                        key,
                        "expected a number, an expression or a 1 × 1 matrix [[d]] (one input, one output)",
                    );
                    None
                }
            }
        }
        _ => entry_expr(cx, v, key, names),
    }
}

// ---------------------------------------------------------------------------------------------------------
// Faults

fn read_faults(cx: &mut Cx<'_>, v: &Val<'_>, known: &Known) -> Option<Vec<FaultHypothesis>> {
    let items = cx.array(v, "faults")?;
    let mut out = Vec::new();
    let mut names = Vec::new();
    let mut ok = true;
    for (i, item) in items.iter().enumerate() {
        let key = index("faults", i);
        match read_fault(cx, item, &key, known) {
            Some((f, at)) => {
                names.push((f.name.clone(), at, join(&key, "name")));
                out.push(f);
            }
            None => ok = false,
        }
    }
    let before = cx.diags.len();
    check_unique(cx, &names, "fault hypothesis");
    (ok && before == cx.diags.len()).then_some(out)
}

fn read_fault(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, known: &Known) -> Option<(FaultHypothesis, usize)> {
    let t = cx.table(v, key, &["name", "description", "deviations", "switching"])?;
    let name_v = cx.required(t, "name");
    let nkey = join(key, "name");
    let name = name_v.and_then(|n| {
        let s = non_empty_string(cx, n, &nkey)?;
        if s == "nominal" {
            cx.error(
                n.span().start,
                nkey.as_str(),
                "\"nominal\" names the fault-free plant: choose another name",
            );
            return None;
        }
        Some(s)
    });
    let description = optional_string(cx, t, "description");
    let dkey = join(key, "deviations");
    let deviations = cx
        .required(t, "deviations")
        .and_then(|d| read_deviations(cx, d, &dkey, known));
    let skey = join(key, "switching");
    let switching = cx
        .required(t, "switching")
        .and_then(|s| read_switching(cx, s, &skey, known));
    Some((
        FaultHypothesis {
            name: name?,
            description: description?,
            deviations: deviations?,
            switching: switching?,
        },
        name_v?.span().start,
    ))
}

fn read_deviations(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    key: &str,
    known: &Known,
) -> Option<Vec<(String, Deviation)>> {
    let DeValue::Table(table) = v.get_ref() else {
        cx.error(
            v.span().start,
            key,
            "expected a table of parameter = deviation, e.g. { Ke = \"+10%\" }",
        );
        return None;
    };
    if table.is_empty() {
        cx.error(
            v.span().start,
            key,
            "a fault hypothesis must deviate at least one parameter",
        );
        return None;
    }
    let mut out = Vec::new();
    let mut ok = true;
    for (k, val) in entries_in_order(table) {
        let name = k.get_ref().as_ref();
        let pkey = join(key, name);
        let nominal = known.parameters.iter().find(|(n, _)| n == name).map(|(_, x)| *x);
        let Some(nominal) = nominal else {
            let mut msg = format!("`{name}` is not a parameter; ");
            if known.parameters.is_empty() {
                msg.push_str("there are no parameters (declare them in [parameters])");
            } else {
                let list: Vec<&str> = known.parameters.iter().map(|(n, _)| n.as_str()).collect();
                msg.push_str(&format!("the parameters are {}", list.join(", ")));
                if let Some(s) = suggest(name, list.iter().copied()) {
                    msg.push_str(&format!(" (did you mean `{s}`?)"));
                }
            }
            cx.error(k.span().start, pkey, msg);
            ok = false;
            continue;
        };
        let dev = match val.get_ref() {
            DeValue::String(s) => match s.parse::<Deviation>() {
                Ok(d) => Some(d),
                Err(e) => {
                    cx.error(val.span().start, pkey.clone(), e.0);
                    None
                }
            },
            DeValue::Integer(_) | DeValue::Float(_) => {
                let x = cx.source_of(val).trim_start_matches('+');
                cx.error(
                    val.span().start,
                    pkey.clone(),
                    format!(
                        "write the deviation as a string: \"+{x}\" (a change), \"={x}\" (a value) or \"+{x}%\" (relative)"
                    ),
                );
                None
            }
            _ => {
                cx.string(val, &pkey);
                None
            }
        };
        let Some(dev) = dev else {
            ok = false;
            continue;
        };
        let faulty = dev.apply(nominal, None);
        if nominal.is_nan() {
            // the parameter's value was reported as bad: nothing more to say here
            out.push((name.to_string(), dev));
        } else if !faulty.is_finite() {
            cx.error(
                val.span().start,
                pkey,
                format!("the faulty value of `{name}` is {}", num(faulty)),
            );
            ok = false;
        } else if faulty == nominal {
            cx.error(
                val.span().start,
                pkey,
                format!(
                    "leaves `{name}` at its nominal value {}: the deviation changes nothing",
                    num(nominal)
                ),
            );
            ok = false;
        } else {
            out.push((name.to_string(), dev));
        }
    }
    ok.then_some(out)
}

fn read_switching(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, known: &Known) -> Option<Switching> {
    const ALL: &[&str] = &["kind", "at", "period", "duty", "offset"];
    let DeValue::Table(table) = v.get_ref() else {
        cx.table(v, key, ALL);
        return None;
    };
    let t = Tbl {
        table,
        at: v.span().start,
        key,
    };
    let kind = cx
        .required(t, "kind")
        .and_then(|k| cx.choice(k, &join(key, "kind"), "switching kind", SWITCHING_KINDS));
    let Some(kind) = kind else {
        cx.check_keys(t, ALL, "");
        return None;
    };
    let sim = known.simulation.as_ref();
    match SWITCHING_KINDS[kind] {
        "abrupt" => {
            cx.check_keys(t, &["kind", "at"], "for kind = \"abrupt\"");
            let akey = join(key, "at");
            let at_v = cx.required(t, "at")?;
            let (at, at_pos) = timing(cx, at_v, &akey)?;
            if let (Timing::Fixed(a), Some(sim)) = (at, sim)
                && !(0.0..sim.duration).contains(&a)
            {
                cx.error(
                    at_pos,
                    akey,
                    format!(
                        "the switch-on instant must lie in [0, duration) = [0, {}) s; it is {}",
                        num(sim.duration),
                        num(a)
                    ),
                );
                return None;
            }
            Some(Switching::Abrupt { at })
        }
        _ => {
            cx.check_keys(
                t,
                &["kind", "period", "duty", "offset"],
                "for kind = \"periodic\"",
            );
            let period = number_where(cx, t, "period", |x| x > 0.0, "the period must be positive");
            let duty = number_where(
                cx,
                t,
                "duty",
                |x| x > 0.0 && x < 1.0,
                "the duty must lie strictly between 0 and 1 (for a fault that stays on, use kind = \"abrupt\")",
            );
            let okey = join(key, "offset");
            let offset = cx.required(t, "offset").and_then(|o| timing(cx, o, &okey));
            let (period, duty, (offset, offset_pos)) = (period?, duty?, offset?);
            let mut ok = true;
            if let Timing::Fixed(o) = offset
                && !(0.0..period).contains(&o)
            {
                cx.error(
                    offset_pos,
                    okey.as_str(),
                    format!(
                        "the offset must lie in [0, period) = [0, {}) s; it is {}",
                        num(period),
                        num(o)
                    ),
                );
                ok = false;
            }
            if let Some(sim) = sim {
                let (on, off) = (duty * period, (1.0 - duty) * period);
                let shortest = on.min(off);
                if shortest < sim.sample_time {
                    let which = if on <= off { "on" } else { "off" };
                    cx.error(
                        t.at,
                        join(key, "duty"),
                        format!(
                            "the fault is {which} for {} s per period, less than the sample time {} s",
                            num(shortest),
                            num(sim.sample_time)
                        ),
                    );
                    ok = false;
                }
            }
            ok.then_some(Switching::Periodic { period, duty, offset })
        }
    }
}

// ---------------------------------------------------------------------------------------------------------
// Observers and banks

/// Poles: n finite negative numbers.
fn read_poles(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, known: &Known) -> Option<(Vec<f64>, usize)> {
    let xs = vector(cx, v, key, known.n, "one per state")?;
    let mut ok = true;
    for (i, (x, at)) in xs.iter().enumerate() {
        if *x >= 0.0 {
            cx.error(
                *at,
                index(key, i),
                format!(
                    "an observer pole must be negative (the observer must be stable); it is {}",
                    num(*x)
                ),
            );
            ok = false;
        }
    }
    ok.then(|| (xs.iter().map(|x| x.0).collect(), v.span().start))
}

fn read_observers(cx: &mut Cx<'_>, v: &Val<'_>, known: &Known) -> Option<Option<(Vec<f64>, usize, String)>> {
    let t = cx.table(v, "observers", &["poles"])?;
    let p = cx.required(t, "poles")?;
    let (poles, at) = read_poles(cx, p, "observers.poles", known)?;
    Some(Some((poles, at, "observers.poles".to_string())))
}

fn read_banks(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    known: &Known,
    default_poles: Option<Option<&(Vec<f64>, usize, String)>>,
) -> Option<Vec<Bank>> {
    let items = cx.array(v, "banks")?;
    let mut out = Vec::new();
    let mut names = Vec::new();
    let mut ok = true;
    for (i, item) in items.iter().enumerate() {
        let key = index("banks", i);
        match read_bank(cx, item, &key, known, default_poles) {
            Some((b, at)) => {
                names.push((b.name.clone(), at, join(&key, "name")));
                out.push(b);
            }
            None => ok = false,
        }
    }
    let before = cx.diags.len();
    check_unique(cx, &names, "bank");
    (ok && before == cx.diags.len()).then_some(out)
}

fn read_bank(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    key: &str,
    known: &Known,
    default_poles: Option<Option<&(Vec<f64>, usize, String)>>,
) -> Option<(Bank, usize)> {
    let t = cx.table(v, key, &["name", "description", "kind", "poles", "decision"])?;
    let name_v = cx.required(t, "name");
    let name = name_v.and_then(|n| non_empty_string(cx, n, &join(key, "name")));
    let description = optional_string(cx, t, "description");
    let kind_names: Vec<&str> = BankKind::ALL.iter().map(|k| k.as_str()).collect();
    let kkey = join(key, "kind");
    let kind = cx
        .required(t, "kind")
        .and_then(|k| cx.choice(k, &kkey, "bank kind", &kind_names))
        .map(|i| BankKind::ALL[i]);
    let pkey = join(key, "poles");
    let own = match t.table.get("poles") {
        Some(p) => read_poles(cx, p, &pkey, known).map(|(p, at)| Some((p, at, pkey.clone()))),
        None => Some(None),
    };
    let poles = match own {
        Some(Some(p)) => Some(p),
        Some(None) if kind == Some(BankKind::Kalman) => Some((Vec::new(), t.at, pkey.clone())),
        Some(None) => match default_poles {
            Some(Some(p)) => Some(p.clone()),
            None => None, // [observers] poles are bad: reported there
            Some(None) => {
                cx.error(
                    t.at,
                    pkey.clone(),
                    "no observer poles: give `poles` here or in [observers]",
                );
                None
            }
        },
        None => None,
    };
    let mut poles_ok = true;
    if let (Some(BankKind::Interval), Some((p, at, pk))) = (kind, &poles) {
        let mut sorted = p.clone();
        sorted.sort_by(f64::total_cmp);
        if sorted.windows(2).any(|w| w[0] == w[1]) {
            cx.error(
                *at,
                pk.clone(),
                format!(
                    "bank \"{}\" is an interval bank: its observer poles must be distinct (the diagonalising change of coordinates needs that)",
                    name.as_deref().unwrap_or("?")
                ),
            );
            poles_ok = false;
        }
    }
    let dkey = join(key, "decision");
    let decision = cx
        .required(t, "decision")
        .and_then(|d| read_decision(cx, d, &dkey, kind, known));
    Some((
        Bank {
            name: name?,
            description: description?,
            poles: poles.filter(|_| poles_ok)?.0,
            decision: decision?,
        },
        name_v?.span().start,
    ))
}

fn read_decision(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    key: &str,
    kind: Option<BankKind>,
    known: &Known,
) -> Option<Decision> {
    let DeValue::Table(table) = v.get_ref() else {
        cx.table(v, key, &[]);
        return None;
    };
    let t = Tbl {
        table,
        at: v.span().start,
        key,
    };
    let kind = kind?; // an unknown kind was reported: its settings cannot be checked
    let sim = known.simulation.as_ref();
    let h = sim.map(|s| s.sample_time).unwrap_or(0.0);
    let duration = sim.map(|s| s.duration).unwrap_or(f64::INFINITY);
    let guard = |cx: &mut Cx<'_>| {
        number_where(
            cx,
            t,
            "guard",
            |x| x >= 0.0 && x < duration,
            &format!(
                "the guard time must lie in [0, duration) = [0, {}) s",
                num(duration)
            ),
        )
    };
    let every = |cx: &mut Cx<'_>| {
        number_where(
            cx,
            t,
            "decide_every",
            |x| x >= h && x <= duration,
            &format!(
                "the time between decisions must lie in [sample time, duration] = [{}, {}] s",
                num(h),
                num(duration)
            ),
        )
    };
    let undetermined = |cx: &mut Cx<'_>| {
        cx.required(t, "undetermined").and_then(|u| {
            cx.choice(u, &join(key, "undetermined"), "value", UNDETERMINED)
                .map(|i| match i {
                    0 => Undetermined::Error,
                    _ => Undetermined::Skip,
                })
        })
    };
    let rkey = join(key, "rule");
    match kind {
        BankKind::Luenberger => {
            let all = [
                "rule",
                "window",
                "guard",
                "decide_every",
                "threshold",
                "undetermined",
                "disturbance",
            ];
            let rule = cx
                .required(t, "rule")
                .and_then(|r| cx.choice(r, &rkey, "luenberger rule", LUENBERGER_RULES));
            match rule {
                Some(0) => cx.check_keys(
                    t,
                    &["rule", "window", "guard", "decide_every", "disturbance"],
                    "for a luenberger bank with rule = \"smallest-residual\"",
                ),
                Some(_) => cx.check_keys(t, &all, "for a luenberger bank"),
                None => cx.check_keys(t, &all, "for a luenberger bank"),
            }
            let window = number_where(
                cx,
                t,
                "window",
                |x| x >= h && x <= duration,
                &format!(
                    "the residual window must lie in [sample time, duration] = [{}, {}] s",
                    num(h),
                    num(duration)
                ),
            );
            let guard = guard(cx);
            let decide_every = every(cx);
            let rule = match rule? {
                0 => LuenbergerRule::SmallestResidual,
                _ => {
                    let threshold =
                        number_where(cx, t, "threshold", |x| x > 0.0, "the threshold must be positive");
                    let undetermined = undetermined(cx);
                    LuenbergerRule::Threshold {
                        threshold: threshold?,
                        undetermined: undetermined?,
                    }
                }
            };
            let disturbance = match t.table.get("disturbance") {
                Some(d) => cx
                    .choice(d, &join(key, "disturbance"), "value", LUENBERGER_DISTURBANCES)
                    .map(|i| match i {
                        0 => PointDisturbance::None,
                        _ => PointDisturbance::FeedForward,
                    }),
                None => Some(PointDisturbance::None),
            };
            Some(Decision::Luenberger(LuenbergerDecision {
                rule,
                window: window?,
                guard: guard?,
                decide_every: decide_every?,
                disturbance: disturbance?,
            }))
        }
        BankKind::Interval | BankKind::TangInterval => {
            cx.check_keys(
                t,
                &[
                    "rule",
                    "undetermined",
                    "reinit",
                    "guard",
                    "reinit_guard",
                    "decide_every",
                    "disturbance",
                ],
                "for an interval bank",
            );
            let rule = cx
                .required(t, "rule")
                .and_then(|r| cx.choice(r, &rkey, "interval rule", INTERVAL_RULES));
            let undetermined = undetermined(cx);
            let reinit = cx.required(t, "reinit").and_then(|r| {
                cx.choice(r, &join(key, "reinit"), "value", REINIT)
                    .map(|i| match i {
                        0 => Reinit::OnInconsistency,
                        1 => Reinit::FromConsistent,
                        _ => Reinit::Never,
                    })
            });
            let guard = guard(cx);
            let decide_every = every(cx);
            let reinit_guard = match t.table.get("reinit_guard") {
                Some(v) => checked(
                    cx,
                    v,
                    &join(key, "reinit_guard"),
                    |x| x >= 0.0 && x < duration,
                    &format!(
                        "the guard after a re-initialisation must lie in [0, duration) = [0, {}) s",
                        num(duration)
                    ),
                ),
                None => match (reinit, guard) {
                    (Some(Reinit::FromConsistent), _) => Some(0.0),
                    (_, g) => g,
                },
            };
            let disturbance = match t.table.get("disturbance") {
                Some(d) => cx
                    .choice(d, &join(key, "disturbance"), "value", INTERVAL_DISTURBANCES)
                    .map(|i| match i {
                        0 => IntervalDisturbance::AmplitudeSum,
                        _ => IntervalDisturbance::Harmonics,
                    }),
                None => Some(IntervalDisturbance::AmplitudeSum),
            };
            rule?;
            let d = IntervalDecision {
                rule: IntervalRule::UniqueConsistent,
                undetermined: undetermined?,
                reinit: reinit?,
                guard: guard?,
                decide_every: decide_every?,
                reinit_guard: reinit_guard?,
                disturbance: disturbance?,
            };
            Some(if kind == BankKind::Interval {
                Decision::Interval(d)
            } else {
                Decision::TangInterval(d)
            })
        }
        BankKind::Kalman => {
            let rule = cx
                .required(t, "rule")
                .and_then(|r| cx.choice(r, &rkey, "kalman rule", KALMAN_RULES));
            let dist = match t.table.get("disturbance") {
                Some(d) => cx.choice(
                    d,
                    &join(key, "disturbance"),
                    "disturbance model",
                    KALMAN_DISTURBANCES,
                ),
                None => Some(0),
            };
            let mut keys = vec!["rule", "disturbance", "guard", "decide_every"];
            match rule {
                Some(0) => keys.extend(["penalty", "grid", "tracks", "merge_after"]),
                Some(1) => keys.extend(["threshold", "window", "restart_every"]),
                Some(_) => keys.push("switch_probability"),
                None => {}
            }
            match dist {
                Some(0) => keys.push("drift"),
                Some(_) => keys.extend(["band", "order"]),
                None => {}
            }
            if rule.is_some() && dist.is_some() {
                cx.check_keys(t, &keys, "for this kalman bank (rule and disturbance model)");
            }
            let positive = |x: f64| x.is_finite() && x > 0.0;
            let span_ok = |x: f64| x >= h && x <= duration;
            let span_msg = format!(
                "must lie in [sample time, duration] = [{}, {}] s",
                num(h),
                num(duration)
            );
            let rule = match rule? {
                0 => {
                    let penalty = tunable(cx, t, "penalty", positive, "the switch penalty must be positive");
                    let grid =
                        optional_number_where(cx, t, "grid", 0.1, span_ok, &format!("the grid {span_msg}"));
                    let tracks = optional_number_where(
                        cx,
                        t,
                        "tracks",
                        16.0,
                        |x| (1.0..=4096.0).contains(&x) && x.fract() == 0.0,
                        "the number of tracks must be a whole number in [1, 4096]",
                    );
                    let merge_after = optional_number_where(
                        cx,
                        t,
                        "merge_after",
                        2.0,
                        span_ok,
                        &format!("merge_after {span_msg}"),
                    );
                    KalmanRule::Tracks {
                        penalty: penalty?,
                        grid: grid?,
                        tracks: tracks? as usize,
                        merge_after: merge_after?,
                    }
                }
                1 => {
                    let threshold = tunable(cx, t, "threshold", positive, "the threshold must be positive");
                    let window = optional_number_where(
                        cx,
                        t,
                        "window",
                        1.0,
                        span_ok,
                        &format!("the window {span_msg}"),
                    );
                    let restart_every = optional_number_where(
                        cx,
                        t,
                        "restart_every",
                        0.2,
                        span_ok,
                        &format!("restart_every {span_msg}"),
                    );
                    KalmanRule::Glr {
                        threshold: threshold?,
                        window: window?,
                        restart_every: restart_every?,
                    }
                }
                _ => {
                    let p = tunable(
                        cx,
                        t,
                        "switch_probability",
                        |x| x > 0.0 && x < 1.0,
                        "the switch probability must lie in (0, 1)",
                    );
                    KalmanRule::Posterior {
                        switch_probability: p?,
                    }
                }
            };
            let disturbance = match dist? {
                0 => {
                    let drift = optional_number_where(
                        cx,
                        t,
                        "drift",
                        1e-3,
                        |x| x.is_finite() && x >= 0.0,
                        "the drift intensity must be finite and >= 0",
                    );
                    KalmanDisturbance::Harmonics { drift: drift? }
                }
                _ => {
                    let band = match t.table.get("band") {
                        Some(v) => {
                            let bkey = join(key, "band");
                            let xs = vector(cx, v, &bkey, Some(2), "[shortest period, longest period]")?;
                            let (a, b) = (xs[0].0, xs[1].0);
                            if !(a > 0.0 && b > a && b.is_finite()) {
                                cx.error(
                                    v.span().start,
                                    bkey,
                                    format!(
                                        "the band must be two periods 0 < shortest < longest (s); it is [{}, {}]",
                                        num(a),
                                        num(b)
                                    ),
                                );
                                None
                            } else {
                                Some([a, b])
                            }
                        }
                        None => Some([4.0, 20.0]),
                    };
                    let order = optional_number_where(
                        cx,
                        t,
                        "order",
                        1.0,
                        |x| (1.0..=4.0).contains(&x) && x.fract() == 0.0,
                        "the order must be 1, 2, 3 or 4",
                    );
                    KalmanDisturbance::Band {
                        band: band?,
                        order: order? as usize,
                    }
                }
            };
            let guard = guard(cx);
            let decide_every = every(cx);
            Some(Decision::Kalman(KalmanDecision {
                rule,
                disturbance,
                guard: guard?,
                decide_every: decide_every?,
            }))
        }
    }
}

/// A required number satisfying `ok`, or the string "tune".
fn tunable(
    cx: &mut Cx<'_>,
    t: Tbl<'_, '_>,
    name: &str,
    ok: impl Fn(f64) -> bool,
    what: &str,
) -> Option<Tunable> {
    let key = join(t.key, name);
    let v = cx.required(t, name)?;
    match v.get_ref() {
        DeValue::String(s) if s.as_ref() == "tune" => Some(Tunable::Tune),
        DeValue::String(s) => {
            cx.error(
                v.span().start,
                key,
                format!("expected a number or \"tune\", found \"{s}\""),
            );
            None
        }
        _ => checked(cx, v, &key, ok, what).map(Tunable::Value),
    }
}

// ---------------------------------------------------------------------------------------------------------
// Evaluation at load time

fn check_evaluation(cx: &mut Cx<'_>, plant: &Plant, spans: &ModelSpans, root: &DeTable<'_>) {
    let (n, m) = (plant.model.n, plant.model.m);
    let nominal_values: Vec<f64> = plant.parameters.iter().map(|(_, v)| *v).collect();
    let (nominal, bad) = plant.model.eval(&nominal_values);
    let mut reported: Vec<Entry> = Vec::new();
    let describe = |values: &[(String, f64)]| {
        values
            .iter()
            .map(|(n, v)| format!("{n} = {}", num(*v)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    for (entry, value) in bad {
        reported.push(entry);
        cx.error(
            spans.at(entry, n, m),
            format!("model.{}", entry.name(plant.model.names)),
            format!(
                "`{}` evaluates to {value} at the nominal parameters ({})",
                plant.model.expr(entry).source(),
                describe(&plant.parameters)
            ),
        );
    }
    let fault_items = root.get("faults").and_then(|f| f.get_ref().as_array());
    for (i, fault) in plant.faults.iter().enumerate() {
        let params = plant.parameters_with(Some(fault), None);
        let values: Vec<f64> = params.iter().map(|(_, v)| *v).collect();
        let (lti, bad) = plant.model.eval(&values);
        let mut any_bad = false;
        for (entry, value) in bad {
            any_bad = true;
            if reported.contains(&entry) {
                continue;
            }
            reported.push(entry);
            cx.error(
                spans.at(entry, n, m),
                format!("model.{}", entry.name(plant.model.names)),
                format!(
                    "`{}` evaluates to {value} under the fault hypothesis \"{}\" ({})",
                    plant.model.expr(entry).source(),
                    fault.name,
                    describe(&params)
                ),
            );
        }
        if !any_bad && lti.d != nominal.d && !reported.contains(&Entry::D) {
            reported.push(Entry::D);
            cx.error(
                spans.d,
                "model.D",
                format!(
                    "D = `{}` changes under the fault hypothesis \"{}\" ({} instead of {}): a fault of the feed-through is not supported (the banks take y − D u, one D for every hypothesis)",
                    plant.model.d.source(),
                    fault.name,
                    num(lti.d),
                    num(nominal.d)
                ),
            );
        }
        if !any_bad && lti == nominal {
            let at = fault_items
                .and_then(|a| a.get(i))
                .map(|v| v.span().start)
                .unwrap_or(0);
            cx.error(
                at,
                index("faults", i),
                format!(
                    "the fault hypothesis \"{}\" gives the same matrices as the nominal plant (its parameters enter no entry of {}, {}, {}, E or D): it cannot be diagnosed",
                    fault.name, plant.model.names[0], plant.model.names[1], plant.model.names[2]
                ),
            );
        }
    }
}
