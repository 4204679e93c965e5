//! Reading `[model]`: the matrices as expressions, checked for shape, and evaluated at load time at
//! the nominal parameters and under every fault.

use super::*;

/// Byte offsets of every entry of the model, for errors found when evaluating it.
pub(super) struct ModelSpans {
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

// ---------------------------------------------------------------------------------------------------------
// The model

/// The byte offset in the file of character `column` (1-based) of the string value `v` whose content is
/// `s`; the string's start when the mapping is not exact (escapes, multi-line strings).
pub(super) fn column_offset(cx: &Cx<'_>, v: &Val<'_>, s: &str, column: usize) -> usize {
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

pub(super) fn entry_expr(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, names: &[&str]) -> Option<Expr> {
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
pub(super) fn entry_row(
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
pub(super) fn entry_matrix(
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
pub(super) fn model_key<'a, 'i>(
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

pub(super) fn read_model(cx: &mut Cx<'_>, v: &Val<'_>, known: &Known) -> Option<(Model, ModelSpans)> {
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
pub(super) fn row_or_column(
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

/// A scalar entry: a number, an expression, a list of one `[d]` or a 1 × 1 matrix `[[d]]`.
pub(super) fn scalar_entry(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, names: &[&str]) -> Option<Expr> {
    match v.get_ref() {
        DeValue::Array(rows) => {
            // `[[d]]` (a 1 × 1 matrix) or `[d]` (a list of one)
            let only = (rows.len() == 1).then(|| rows.iter().next()).flatten();
            let inner = match only.map(|r| r.get_ref()) {
                Some(DeValue::Array(r)) if r.len() == 1 => r.iter().next(),
                Some(DeValue::Array(_)) => None,
                Some(_) => only,
                None => None,
            };
            match inner {
                Some(x) => entry_expr(cx, x, &index(&index(key, 0), 0), names),
                _ => {
                    cx.error(
                        v.span().start,
                        key,
                        "expected a number, an expression, [d] or a 1 × 1 matrix [[d]] (one input, one output)",
                    );
                    None
                }
            }
        }
        _ => entry_expr(cx, v, key, names),
    }
}

// ---------------------------------------------------------------------------------------------------------
// Evaluation at load time

pub(super) fn check_evaluation(cx: &mut Cx<'_>, plant: &Plant, spans: &ModelSpans, root: &DeTable<'_>) {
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
        if !any_bad && lti == nominal && fault.additive.is_none() {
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
