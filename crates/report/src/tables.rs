//! The campaign's numbers as pivot tables: one row per bank, one column per (fault, disturbance)
//! cell, so that banks are compared at a glance. Made tables of the report by [`crate::build()`].

use dyndiag_campaign::{Cell, Results};

/// One entry of a pivot table.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    /// The text shown (`3.0`, `0.26`, `—`).
    pub text: String,
    /// Details shown on hover (interval, counts).
    pub tip: String,
    /// A second, smaller line shown with the text: how many of the cell's decisions were
    /// undetermined (`12 undet.`), in the tables of decisions; empty in the others.
    pub note: String,
    /// Whether this is the best entry of its column, by the table's own measure (the lowest shown
    /// number, except for false alarms: the fewest false alarms and undetermined decisions
    /// together). Never set in tables without a best (latency, undetermined).
    pub best: bool,
}

/// A table with one row per bank and one column per cell of the grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Pivot {
    /// What the table shows, with its unit.
    pub title: String,
    /// The grid's (fault, disturbance) columns, fault-major.
    pub columns: Vec<(f64, f64)>,
    /// (bank, entries) rows; `None` where the bank has no cell.
    pub rows: Vec<(String, Vec<Option<Entry>>)>,
}

impl Pivot {
    /// Consecutive columns of equal fault size: (fault, how many columns).
    pub fn fault_groups(&self) -> Vec<(f64, usize)> {
        let mut g: Vec<(f64, usize)> = Vec::new();
        for &(f, _) in &self.columns {
            match g.last_mut() {
                Some((last, n)) if *last == f => *n += 1,
                _ => g.push((f, 1)),
            }
        }
        g
    }
}

/// A percentage with one decimal.
pub fn pct(x: f64) -> String {
    format!("{:.1}", x * 100.0)
}

/// A percentage of a grid value, without decimals (`10 %`).
pub fn level(x: f64) -> String {
    format!("{:.0} %", x * 100.0)
}

/// How many decisions were undetermined, as a pivot entry's note: `12 undet.`.
pub fn undetermined_note(n: u64) -> String {
    format!("{n} undet.")
}

/// Build a pivot of `value` (text, tip, sort key; `None` for no value) over every bank and cell;
/// `note` gives every entry of a cell its note (also where the value is missing).
/// With `lower_is_better`, the entry with the lowest key in each column is marked best (ties all
/// marked). O(banks · cells²).
fn pivot(
    r: &Results,
    title: &str,
    lower_is_better: bool,
    value: impl Fn(&Cell) -> Option<(String, String, f64)>,
    note: impl Fn(&Cell) -> String,
) -> Pivot {
    let columns = r.grid();
    let banks = r.banks();
    let mut rows: Vec<(String, Vec<Option<Entry>>)> = Vec::new();
    let mut keys: Vec<Vec<Option<f64>>> = Vec::new();
    for b in &banks {
        let mut entries = Vec::new();
        let mut ks = Vec::new();
        for &(f, d) in &columns {
            match r.cell(b, f, d) {
                Some(c) => match value(c) {
                    Some((text, tip, key)) => {
                        entries.push(Some(Entry {
                            text,
                            tip,
                            note: note(c),
                            best: false,
                        }));
                        ks.push(key.is_finite().then_some(key));
                    }
                    None => {
                        entries.push(Some(Entry {
                            text: "—".into(),
                            tip: String::new(),
                            note: note(c),
                            best: false,
                        }));
                        ks.push(None);
                    }
                },
                None => {
                    entries.push(None);
                    ks.push(None);
                }
            }
        }
        rows.push((b.to_string(), entries));
        keys.push(ks);
    }
    if lower_is_better && banks.len() > 1 {
        for j in 0..columns.len() {
            let best = keys.iter().filter_map(|k| k[j]).fold(f64::INFINITY, f64::min);
            if best.is_finite() {
                for (i, k) in keys.iter().enumerate() {
                    if k[j] == Some(best) {
                        if let Some(e) = rows[i].1[j].as_mut() {
                            e.best = true;
                        }
                    }
                }
            }
        }
    }
    Pivot {
        title: title.to_string(),
        columns,
        rows,
    }
}

/// Wrong decisions, %, with the Wilson interval and counts on hover, and the cell's undetermined
/// decisions as its note; the lowest of each column best.
pub fn wrong_decisions(r: &Results) -> Pivot {
    pivot(
        r,
        "Wrong decisions, %",
        true,
        |c| {
            c.p_error.is_finite().then(|| {
                (
                    pct(c.p_error),
                    format!(
                        "95 %: {}–{} % ({} of {} decisions wrong, {} undetermined)",
                        pct(c.ci95[0]),
                        pct(c.ci95[1]),
                        c.errors,
                        c.decisions,
                        c.undetermined
                    ),
                    // Compared at the shown precision, so that equal-looking entries are equally best.
                    (c.p_error * 1000.0).round(),
                )
            })
        },
        |c| undetermined_note(c.undetermined),
    )
}

/// Mean decision latency after a fault switch, s, with the median, 90th percentile and the share of
/// switches detected on hover.
pub fn latency(r: &Results) -> Pivot {
    pivot(
        r,
        "Decision latency after a fault switch (mean), s",
        false,
        |c| {
            let l = &c.latency;
            l.measured_mean().map(|mean| {
                (
                    format!("{mean:.2}"),
                    format!(
                        "median {:.2} s, 90th percentile {:.2} s; {} of {} switches detected",
                        l.median, l.p90, l.detected, l.switches
                    ),
                    mean,
                )
            })
        },
        |_| String::new(),
    )
}

/// False alarms in the fault-free runs, % of decision instants, with the Wilson interval and the
/// counts on hover, and the fault-free undetermined decisions as the note. The best of a column is the bank with the fewest fault-free instants that did not
/// decide "no fault" (false alarms and undetermined together), so that a bank that never decides is
/// not the best.
pub fn false_alarms(r: &Results) -> Pivot {
    pivot(
        r,
        "False alarms in fault-free runs, %",
        true,
        |c| {
            let f = &c.fault_free;
            f.measured_rate().map(|rate| {
                let undetermined = f.undetermined_share().unwrap_or(0.0);
                (
                    pct(rate),
                    format!(
                        "95 %: {}–{} % ({} of {} decisions in {} fault-free runs, {} undetermined)",
                        pct(f.ci95[0]),
                        pct(f.ci95[1]),
                        f.false_alarms,
                        f.decisions,
                        f.runs,
                        f.undetermined
                    ),
                    ((rate + undetermined) * 1000.0).round(),
                )
            })
        },
        |c| undetermined_note(c.fault_free.undetermined),
    )
}

/// Undetermined decisions in the fault-free runs, % of decision instants (`None` when no bank has
/// any: then there is nothing to show).
pub fn fault_free_undetermined(r: &Results) -> Option<Pivot> {
    r.cells.iter().any(|c| c.fault_free.undetermined > 0).then(|| {
        pivot(
            r,
            "Undetermined decisions in fault-free runs, %",
            false,
            |c| {
                let f = &c.fault_free;
                f.undetermined_share().map(|u| {
                    (
                        pct(u),
                        format!("{} of {} decisions", f.undetermined, f.decisions),
                        u,
                    )
                })
            },
            |_| String::new(),
        )
    })
}

/// The hardest cell of the grid (smallest fault, largest disturbance) and the bank with the fewest
/// wrong decisions there: (fault, disturbance, cell).
pub fn best_at_hardest(r: &Results) -> Option<(f64, f64, &Cell)> {
    let grid = r.grid();
    let f = grid.iter().map(|g| g.0).fold(f64::INFINITY, f64::min);
    let d = grid.iter().map(|g| g.1).fold(f64::NEG_INFINITY, f64::max);
    r.cells
        .iter()
        .filter(|c| c.fault == f && c.disturbance == d && c.p_error.is_finite())
        .min_by(|a, b| a.p_error.total_cmp(&b.p_error))
        .map(|c| (f, d, c))
}

/// Every table of a campaign, in the report's order: wrong decisions, latency, false alarms, and the
/// fault-free undetermined decisions when there are any.
pub fn all(r: &Results) -> Vec<Pivot> {
    let mut v = vec![wrong_decisions(r), latency(r), false_alarms(r)];
    v.extend(fault_free_undetermined(r));
    v
}

/// The outlook's verdict for every bank and cell (the worst of the cell's pairs: `hidden` before
/// `marginal` before `separable`), each with the wrong decisions the campaign then found; `None`
/// when no bank was assessed (Kalman banks are not). O(banks · cells · pairs).
pub fn outlook(r: &Results, o: &[dyndiag_functional::outlook::BankOutlook]) -> Option<Pivot> {
    let columns = r.grid();
    let rank = |v: &str| match v {
        "indistinguishable" => 0,
        "hidden" => 1,
        "marginal" => 2,
        "separable" => 3,
        _ => 4,
    };
    let mut rows = Vec::new();
    for b in o {
        if b.cells.iter().all(|c| c.pairs.is_empty()) {
            continue;
        }
        let entries = columns
            .iter()
            .map(|&(f, d)| {
                let cell = b.cells.iter().find(|c| c.fault_size == f && c.disturbance == d)?;
                let worst = cell.pairs.iter().map(|p| p.verdict()).min_by_key(|v| rank(v));
                let text = match (&cell.error, worst) {
                    (Some(_), _) => "no design".to_string(),
                    (None, Some(v)) => v.to_string(),
                    (None, None) => return None,
                };
                let measured = r
                    .cells
                    .iter()
                    .find(|c| c.bank == b.bank && c.fault == f && c.disturbance == d);
                Some(Entry {
                    text,
                    tip: cell.error.clone().unwrap_or_default(),
                    note: measured.map_or(String::new(), |c| format!("{} % wrong", pct(c.p_error))),
                    best: false,
                })
            })
            .collect();
        rows.push((b.bank.clone(), entries));
    }
    (!rows.is_empty()).then(|| Pivot {
        title: "Predicted before the campaign (the outlook of dyndiag design, the worst pair of hypotheses of each cell; docs/functional-diagnosis.md), with the wrong decisions the campaign then found".into(),
        columns,
        rows,
    })
}
