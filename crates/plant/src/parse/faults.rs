//! Reading `[[faults]]`: deviations and switching.

use super::*;

// ---------------------------------------------------------------------------------------------------------
// Faults

pub(super) fn read_faults(cx: &mut Cx<'_>, v: &Val<'_>, known: &Known) -> Option<Vec<FaultHypothesis>> {
    let items = cx.array(v, "faults")?;
    read_named(
        cx,
        items,
        "faults",
        "fault hypothesis",
        |cx, item, key| read_fault(cx, item, key, known),
        |f| &f.name,
    )
}

pub(super) fn read_fault(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    key: &str,
    known: &Known,
) -> Option<(FaultHypothesis, usize)> {
    let t = cx.table(
        v,
        key,
        &["name", "description", "deviations", "additive", "switching"],
    )?;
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
    let akey = join(key, "additive");
    let (deviations, additive) = match (t.table.get("deviations"), t.table.get("additive")) {
        (Some(_), Some(a)) => {
            cx.error(
                a.span().start,
                akey,
                "give `deviations` (a parametric fault) or `additive` (a bias), not both",
            );
            (None, None)
        }
        (Some(d), None) => (read_deviations(cx, d, &dkey, known), Some(None)),
        (None, Some(a)) => (Some(Vec::new()), read_additive(cx, a, &akey, known).map(Some)),
        (None, None) => {
            cx.error(
                t.at,
                dkey,
                format!("missing key `deviations` (or `additive`) in {key}"),
            );
            (None, None)
        }
    };
    let skey = join(key, "switching");
    let switching = cx
        .required(t, "switching")
        .and_then(|s| read_switching(cx, s, &skey, known));
    Some((
        FaultHypothesis {
            name: name?,
            description: description?,
            deviations: deviations?,
            additive: additive?,
            switching: switching?,
        },
        name_v?.span().start,
    ))
}

pub(super) fn read_deviations(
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

pub(super) fn read_switching(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, known: &Known) -> Option<Switching> {
    const ALL: &[&str] = &["kind", "at", "period", "duty", "offset"];
    let t = cx.any_table(v, key)?;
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

/// `additive = { kind = ..., channel = NAME, ... }`: a bias (`size` = b finite and not 0, `ramp` =
/// T ≥ 0 seconds, default 0, shorter than the run), a frozen sensor (no size) or a loss of an
/// actuator's effect (`size` in (0, 1]). `channel` names an output (sensor kinds) or an input
/// (actuator kinds); it may be left out when there is only one.
pub(super) fn read_additive(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, known: &Known) -> Option<Additive> {
    const ALL: &[&str] = &["kind", "channel", "size", "ramp"];
    let t = cx.any_table(v, key)?;
    let kind = cx
        .required(t, "kind")
        .and_then(|k| cx.choice(k, &join(key, "kind"), "additive fault kind", ADDITIVE_KINDS));
    let Some(kind) = kind.map(|i| ADDITIVE_KINDS[i]) else {
        cx.check_keys(t, ALL, "");
        return None;
    };
    let keys: &[&str] = match kind {
        "sensor-freeze" => &["kind", "channel"],
        "actuator-loss" => &["kind", "channel", "size"],
        _ => ALL,
    };
    cx.check_keys(t, keys, &format!("for kind = \"{kind}\""));
    let sensor = kind.starts_with("sensor");
    let channel = read_fault_channel(cx, t, known, sensor);
    match kind {
        "sensor-freeze" => Some(Additive::SensorFreeze { channel: channel? }),
        "actuator-loss" => {
            let size = number_where(
                cx,
                t,
                "size",
                |x| x > 0.0 && x <= 1.0,
                "the fraction of the input lost must lie in (0, 1] (1: the actuator has no effect)",
            );
            Some(Additive::ActuatorLoss {
                channel: channel?,
                size: size?,
            })
        }
        _ => {
            let size = number_where(
                cx,
                t,
                "size",
                |x| x != 0.0,
                "an additive fault must not be 0 (in the units of y, or of u for an actuator bias)",
            );
            let duration = known.simulation.as_ref().map_or(f64::INFINITY, |s| s.duration);
            let ramp = optional_number_where(
                cx,
                t,
                "ramp",
                0.0,
                |x| x >= 0.0 && x < duration,
                &format!("the ramp must lie in [0, duration) = [0, {}) s", num(duration)),
            );
            let (channel, size, ramp) = (channel?, size?, ramp?);
            Some(if sensor {
                Additive::SensorBias { channel, size, ramp }
            } else {
                Additive::ActuatorBias { channel, size, ramp }
            })
        }
    }
}

/// The `channel` of an additive fault: the index of the output (`sensor`) or input it names; required
/// when the plant has several, 0 when it has one and the key is absent.
fn read_fault_channel(cx: &mut Cx<'_>, t: Tbl<'_, '_>, known: &Known, sensor: bool) -> Option<usize> {
    let (names, what, list) = if sensor {
        (known.outputs.as_deref(), "output", "outputs")
    } else {
        (known.inputs.as_deref(), "input", "inputs")
    };
    let ckey = join(t.key, "channel");
    let Some(v) = t.table.get("channel") else {
        let names = names?;
        if names.len() == 1 {
            return Some(0);
        }
        cx.error(
            t.at,
            ckey,
            format!(
                "missing key `channel` in {}: the plant has {} {list} ({}); name the {what} at fault",
                t.key,
                names.len(),
                names.join(", ")
            ),
        );
        return None;
    };
    let name = cx.string(v, &ckey)?;
    let names = names?;
    match names.iter().position(|n| n == name) {
        Some(i) => Some(i),
        None => {
            let mut msg = format!("`{name}` is not an {what}; the {list} are {}", names.join(", "));
            if let Some(s) = suggest(name, names.iter().map(String::as_str)) {
                msg.push_str(&format!(" (did you mean `{s}`?)"));
            }
            cx.error(v.span().start, ckey, msg);
            None
        }
    }
}
