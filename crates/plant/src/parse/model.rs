//! Reading `[model]`: the matrices as expressions, checked for shape, and evaluated at load time at
//! the nominal parameters and under every fault.

use super::*;

/// Byte offsets of every entry of the model, for errors found when evaluating it.
pub(super) struct ModelSpans {
    f: Vec<usize>,
    g: Vec<usize>,
    h: Vec<usize>,
    e: Vec<usize>,
    d: Vec<usize>,
}

impl ModelSpans {
    fn at(&self, entry: Entry, model: &Model) -> usize {
        let (n, m, p) = (model.n, model.m, model.p);
        let got = match entry {
            Entry::F(i, j) => self.f.get(i * n + j),
            Entry::G(i, j) => self.g.get(i * p + j),
            Entry::H(i, j) => self.h.get(i * n + j),
            Entry::E(i, j) => self.e.get(i * m + j),
            Entry::D(i, j) => self.d.get(i * p + j),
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
    let (n, m, p, q) = (known.n, known.m, known.p(), known.q());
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
    let inputs_why = channels_why(known.inputs_at.map(|at| (cx.idx.location(at).line, p)), "input");
    let outputs_why = channels_why(known.outputs_at.map(|at| (cx.idx.location(at).line, q)), "output");
    let g = gk.and_then(|(x, name)| input_matrix(cx, x, &join("model", name), n, p, &inputs_why, &names));
    let h = hk.and_then(|(x, name)| output_matrix(cx, x, &join("model", name), n, q, &outputs_why, &names));
    let d = match t.table.get("D") {
        None => p
            .zip(q)
            .map(|(p, q)| (vec![(Expr::constant(0.0), t.at); p * q], p == 1 && q == 1)),
        Some(x) => feedthrough(cx, x, p, q, (&inputs_why, &outputs_why), &names),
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
    let (f, (g, g_flat), (h, h_flat), e, (d, d_scalar), n, m, p, q, dt) =
        (f?, g?, h?, e?, d?, n?, m?, p?, q?, dt?);
    // With m = 0 an E given as n empty rows is accepted; E given as [] is n × 0 too.
    let split = |v: Vec<(Expr, usize)>| -> (Vec<Expr>, Vec<usize>) { v.into_iter().unzip() };
    let (f, f_at) = split(f);
    let (g, g_at) = split(g);
    let (h, h_at) = split(h);
    let (e, e_at) = split(e);
    let (d, d_at) = split(d);
    if f.len() != n * n || g.len() != n * p || h.len() != q * n || e.len() != n * m || d.len() != q * p {
        return None; // shapes were reported above
    }
    let spelled = [fk?.1, gk?.1, hk?.1];
    Some((
        Model {
            n,
            m,
            p,
            q,
            f,
            g,
            h,
            e,
            d,
            names: spelled,
            forms: Forms {
                g_flat,
                h_flat,
                d_scalar,
            },
            dt,
        },
        ModelSpans {
            f: f_at,
            g: g_at,
            h: h_at,
            e: e_at,
            d: d_at,
        },
    ))
}

/// Why a matrix has as many columns (inputs) or rows (outputs) as it must, for shape errors:
/// "one per input: `inputs` at line 5 names 2", or, when the file names none, how to name several.
fn channels_why(named: Option<(usize, Option<usize>)>, what: &str) -> String {
    match named {
        Some((line, Some(k))) => format!("one per {what}: `{what}s` at line {line} names {k}"),
        Some((line, None)) => format!("one per {what}, as named by `{what}s` at line {line}"),
        None => format!("one {what}; with several, name them with `{what}s = [...]` at the top of the file"),
    }
}

/// Whether `v` is an array of arrays (a matrix written as rows), not a flat list of entries.
fn is_matrix(v: &Val<'_>) -> bool {
    v.get_ref()
        .as_array()
        .is_some_and(|a| !a.is_empty() && a.iter().all(|r| r.get_ref().as_array().is_some()))
}

/// The input matrix G, n × p: a flat list of n entries (one input, `G = [0, 1]`) or n rows of p
/// entries (`B = [[0, 0], [1, 0.5]]`; a column `B = [[0], [1]]` for one input). The entries row-major
/// and whether the flat form was used.
pub(super) fn input_matrix(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    key: &str,
    n: Option<usize>,
    p: Option<usize>,
    why: &str,
    names: &[&str],
) -> Option<(Vec<(Expr, usize)>, bool)> {
    if is_matrix(v) {
        return entry_matrix_of(cx, v, key, n, p, ("n rows, one per state", why), names).map(|g| (g, false));
    }
    let g = entry_row(cx, v, key, n, "one per state", names)?;
    if let Some(p) = p
        && p != 1
    {
        cx.error(
            v.span().start,
            key,
            format!("is a list of entries (one input), expected n rows of {p} entries ({why})"),
        );
        return None;
    }
    Some((g, true))
}

/// The output matrix H, q × n: a flat list of n entries (one output, `H = [0, 1]`) or q rows of n
/// entries (`C = [[1, 0], [0, 1]]`). The entries row-major and whether the flat form was used.
pub(super) fn output_matrix(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    key: &str,
    n: Option<usize>,
    q: Option<usize>,
    why: &str,
    names: &[&str],
) -> Option<(Vec<(Expr, usize)>, bool)> {
    if is_matrix(v) {
        return entry_matrix(cx, v, key, q, n, (why, "one per state"), names).map(|h| (h, false));
    }
    let h = entry_row(cx, v, key, n, "one per state", names)?;
    if let Some(q) = q
        && q != 1
    {
        cx.error(
            v.span().start,
            key,
            format!("is a list of entries (one output), expected {q} rows of n entries ({why})"),
        );
        return None;
    }
    Some((h, true))
}

/// A matrix with `rows` rows of `cols` entries whose column count is a property of the plant (its
/// inputs): rows that all have the same wrong length are one error at the matrix ("has 2 columns,
/// expected 1"), rows of other lengths than the rest an error each.
fn entry_matrix_of(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    key: &str,
    rows: Option<usize>,
    cols: Option<usize>,
    what: (&str, &str),
    names: &[&str],
) -> Option<Vec<(Expr, usize)>> {
    let items = cx.array(v, key)?;
    let lengths: Vec<Option<usize>> = items
        .iter()
        .map(|r| r.get_ref().as_array().map(|a| a.len()))
        .collect();
    let uniform = lengths
        .first()
        .copied()
        .flatten()
        .filter(|l| lengths.iter().all(|x| *x == Some(*l)));
    if let (Some(l), Some(c)) = (uniform, cols)
        && l != c
    {
        // the entries are still read, for their own problems
        entry_matrix(cx, v, key, rows, None, what, names);
        cx.error(
            v.span().start,
            key,
            format!("has {l} columns, expected {c} ({})", what.1),
        );
        return None;
    }
    entry_matrix(cx, v, key, rows, cols, what, names)
}

/// The feed-through D, q × p: absent (zero), a single entry when p = q = 1 (a number, an expression,
/// `[d]` or `[[d]]`), or q rows of p entries. The entries row-major and whether D is named `D` in
/// messages (one input and one output).
pub(super) fn feedthrough(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    p: Option<usize>,
    q: Option<usize>,
    (inputs_why, outputs_why): (&str, &str),
    names: &[&str],
) -> Option<(Vec<(Expr, usize)>, bool)> {
    let key = "model.D";
    let single = p == Some(1) && q == Some(1);
    if single {
        return scalar_entry(cx, v, key, names).map(|e| (vec![(e, v.span().start)], true));
    }
    if is_matrix(v) {
        return entry_matrix_of(cx, v, key, q, p, (outputs_why, inputs_why), names).map(|d| (d, false));
    }
    if let (Some(p), Some(q)) = (p, q) {
        cx.error(
            v.span().start,
            key,
            format!(
                "expected {q} rows of {p} entries (D is q × p: {q} output{}, {p} input{}); a single entry is for one input and one output",
                if q == 1 { "" } else { "s" },
                if p == 1 { "" } else { "s" }
            ),
        );
    }
    None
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
    let model = &plant.model;
    let name = |entry: Entry| entry.name(model.names, model.forms);
    let nominal_values: Vec<f64> = plant.parameters.iter().map(|(_, v)| *v).collect();
    let (nominal, bad) = model.eval(&nominal_values);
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
            spans.at(entry, model),
            format!("model.{}", name(entry)),
            format!(
                "`{}` evaluates to {value} at the nominal parameters ({})",
                model.expr(entry).source(),
                describe(&plant.parameters)
            ),
        );
    }
    let fault_items = root.get("faults").and_then(|f| f.get_ref().as_array());
    for (i, fault) in plant.faults.iter().enumerate() {
        let params = plant.parameters_with(Some(fault), None);
        let values: Vec<f64> = params.iter().map(|(_, v)| *v).collect();
        let (lti, bad) = model.eval(&values);
        let mut any_bad = false;
        for (entry, value) in bad {
            any_bad = true;
            if reported.contains(&entry) {
                continue;
            }
            reported.push(entry);
            cx.error(
                spans.at(entry, model),
                format!("model.{}", name(entry)),
                format!(
                    "`{}` evaluates to {value} under the fault hypothesis \"{}\" ({})",
                    model.expr(entry).source(),
                    fault.name,
                    describe(&params)
                ),
            );
        }
        let changed = (0..model.q)
            .flat_map(|i| (0..model.p).map(move |j| (i, j)))
            .find(|&(i, j)| lti.d[(i, j)] != nominal.d[(i, j)]);
        if let (false, Some((i, j))) = (any_bad, changed)
            && !reported.contains(&Entry::D(i, j))
        {
            let entry = Entry::D(i, j);
            reported.push(entry);
            cx.error(
                spans.at(entry, model),
                "model.D",
                format!(
                    "{} = `{}` changes under the fault hypothesis \"{}\" ({} instead of {}): a fault of the feed-through is not supported (the banks take y − D u, one D for every hypothesis)",
                    name(entry),
                    model.expr(entry).source(),
                    fault.name,
                    num(lti.d[(i, j)]),
                    num(nominal.d[(i, j)])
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
                    fault.name, model.names[0], model.names[1], model.names[2]
                ),
            );
        }
    }
}
