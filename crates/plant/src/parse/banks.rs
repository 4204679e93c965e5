//! Reading `[observers]` and `[[banks]]`: poles and decision rules.

use super::*;

// ---------------------------------------------------------------------------------------------------------
// Observers and banks

/// Poles: n finite negative numbers.
pub(super) fn read_poles(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    key: &str,
    known: &Known,
) -> Option<(Vec<f64>, usize)> {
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

pub(super) fn read_observers(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    known: &Known,
) -> Option<Option<(Vec<f64>, usize, String)>> {
    let t = cx.table(v, "observers", &["poles"])?;
    let p = cx.required(t, "poles")?;
    let (poles, at) = read_poles(cx, p, "observers.poles", known)?;
    Some(Some((poles, at, "observers.poles".to_string())))
}

pub(super) fn read_banks(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    known: &Known,
    default_poles: Option<Option<&(Vec<f64>, usize, String)>>,
) -> Option<Vec<Bank>> {
    let items = cx.array(v, "banks")?;
    read_named(
        cx,
        items,
        "banks",
        "bank",
        |cx, item, key| read_bank(cx, item, key, known, default_poles),
        |b| &b.name,
    )
}

pub(super) fn read_bank(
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

pub(super) fn read_decision(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    key: &str,
    kind: Option<BankKind>,
    known: &Known,
) -> Option<Decision> {
    let t = cx.any_table(v, key)?;
    let kind = kind?; // an unknown kind was reported: its settings cannot be checked
    let sim = known.simulation.as_ref();
    let r = Rules {
        t,
        key,
        h: sim.map(|s| s.sample_time).unwrap_or(0.0),
        duration: sim.map(|s| s.duration).unwrap_or(f64::INFINITY),
    };
    match kind {
        BankKind::Luenberger => read_luenberger(cx, &r),
        BankKind::Interval | BankKind::TangInterval => read_interval(cx, &r, kind),
        BankKind::Kalman => read_kalman(cx, &r),
    }
}

/// A `[banks.decision]` table and what its checks need: the keys every rule shares (guard,
/// decide_every, undetermined) are read here.
struct Rules<'a, 'i> {
    t: Tbl<'a, 'i>,
    key: &'a str,
    /// The sample time (0 when the simulation section was bad).
    h: f64,
    /// The run's duration (∞ when the simulation section was bad).
    duration: f64,
}

impl Rules<'_, '_> {
    fn guard(&self, cx: &mut Cx<'_>) -> Option<f64> {
        let duration = self.duration;
        number_where(
            cx,
            self.t,
            "guard",
            |x| x >= 0.0 && x < duration,
            &format!(
                "the guard time must lie in [0, duration) = [0, {}) s",
                num(duration)
            ),
        )
    }

    fn every(&self, cx: &mut Cx<'_>) -> Option<f64> {
        let (h, duration) = (self.h, self.duration);
        number_where(
            cx,
            self.t,
            "decide_every",
            |x| x >= h && x <= duration,
            &format!(
                "the time between decisions must lie in [sample time, duration] = [{}, {}] s",
                num(h),
                num(duration)
            ),
        )
    }

    fn undetermined(&self, cx: &mut Cx<'_>) -> Option<Undetermined> {
        cx.required(self.t, "undetermined").and_then(|u| {
            cx.choice(u, &join(self.key, "undetermined"), "value", UNDETERMINED)
                .map(|i| match i {
                    0 => Undetermined::Error,
                    _ => Undetermined::Skip,
                })
        })
    }
}

/// A Luenberger bank's decision rule.
fn read_luenberger(cx: &mut Cx<'_>, r: &Rules<'_, '_>) -> Option<Decision> {
    let (t, key, h, duration) = (r.t, r.key, r.h, r.duration);
    let rkey = join(key, "rule");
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
    let guard = r.guard(cx);
    let decide_every = r.every(cx);
    let rule = match rule? {
        0 => LuenbergerRule::SmallestResidual,
        i => {
            let threshold = number_where(cx, t, "threshold", |x| x > 0.0, "the threshold must be positive");
            let undetermined = r.undetermined(cx);
            let (threshold, undetermined) = (threshold?, undetermined?);
            if i == 1 {
                LuenbergerRule::Threshold {
                    threshold,
                    undetermined,
                }
            } else {
                LuenbergerRule::ThresholdEach {
                    threshold,
                    undetermined,
                }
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

/// An interval or Tang interval bank's decision rule.
fn read_interval(cx: &mut Cx<'_>, r: &Rules<'_, '_>, kind: BankKind) -> Option<Decision> {
    let (t, key, duration) = (r.t, r.key, r.duration);
    let rkey = join(key, "rule");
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
    let undetermined = r.undetermined(cx);
    let reinit = cx.required(t, "reinit").and_then(|r| {
        cx.choice(r, &join(key, "reinit"), "value", REINIT)
            .map(|i| match i {
                0 => Reinit::OnInconsistency,
                1 => Reinit::FromConsistent,
                _ => Reinit::Never,
            })
    });
    let guard = r.guard(cx);
    let decide_every = r.every(cx);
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

/// A Kalman bank's decision rule and disturbance model.
fn read_kalman(cx: &mut Cx<'_>, r: &Rules<'_, '_>) -> Option<Decision> {
    let (t, key, h, duration) = (r.t, r.key, r.h, r.duration);
    let rkey = join(key, "rule");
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
            let grid = optional_number_where(cx, t, "grid", 0.1, span_ok, &format!("the grid {span_msg}"));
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
            let window =
                optional_number_where(cx, t, "window", 1.0, span_ok, &format!("the window {span_msg}"));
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
    let guard = r.guard(cx);
    let decide_every = r.every(cx);
    Some(Decision::Kalman(KalmanDecision {
        rule,
        disturbance,
        guard: guard?,
        decide_every: decide_every?,
    }))
}

/// A required number satisfying `ok`, or the string "tune".
pub(super) fn tunable(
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
