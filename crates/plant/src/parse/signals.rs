//! Reading the signals of a plant: `[input]`, `[[disturbances]]`, `[noise]`, `[initial]`.

use super::*;

pub(super) fn nyquist_check(cx: &mut Cx<'_>, at: usize, key: &str, frequency: f64, known: &Known) -> bool {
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

pub(super) fn read_disturbances(cx: &mut Cx<'_>, v: &Val<'_>, known: &mut Known) -> Option<Vec<Disturbance>> {
    let items = cx.array(v, "disturbances")?;
    known.m = Some(items.len());
    let read = read_named(
        cx,
        items,
        "disturbances",
        "disturbance channel",
        |cx, item, key| read_disturbance(cx, item, key, known),
        |d| &d.name,
    );
    let mut ok = true;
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
    read.filter(|_| ok)
}

pub(super) fn read_disturbance(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    key: &str,
    known: &Known,
) -> Option<(Disturbance, usize)> {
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

pub(super) fn read_harmonic(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, known: &Known) -> Option<Harmonic> {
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

/// `[input]` (one input) or one `[input.NAME]` per input: the signals in the order of the inputs.
pub(super) fn read_inputs(cx: &mut Cx<'_>, v: &Val<'_>, known: &Known) -> Option<Vec<InputSignal>> {
    per_channel(cx, v, "input", known.inputs.as_deref(), "input", |cx, v, key| {
        read_input_at(cx, v, key, known, true)
    })
}

/// `[noise]` (one output) or one `[noise.NAME]` per output: the settings in the order of the outputs.
pub(super) fn read_noises(cx: &mut Cx<'_>, v: &Val<'_>, known: &Known) -> Option<Vec<Noise>> {
    per_channel(cx, v, "noise", known.outputs.as_deref(), "output", read_noise)
}

/// A section written once per channel (`[input.voltage]`, `[input.load]`) or, for a single channel,
/// directly (`[input]`): the table is per channel when it is not empty and every value in it is a
/// table. Every channel of `names` needs its table and every table a channel; `read` reads one
/// channel's table at its key (`input.voltage`, or `input` for the direct form). `names` is `None`
/// when the names are bad (reported where they are written): a direct table is still read, for its
/// own problems, and nothing is returned.
fn per_channel<T>(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    section: &str,
    names: Option<&[String]>,
    what: &str,
    mut read: impl FnMut(&mut Cx<'_>, &Val<'_>, &str) -> Option<T>,
) -> Option<Vec<T>> {
    let t = cx.any_table(v, section)?;
    let by_channel =
        !t.table.is_empty() && t.table.values().all(|x| matches!(x.get_ref(), DeValue::Table(_)));
    let Some(names) = names else {
        if !by_channel {
            read(cx, v, section);
        }
        return None;
    };
    if !by_channel {
        if names.len() == 1 {
            return read(cx, v, section).map(|x| vec![x]);
        }
        let tables: Vec<String> = names.iter().map(|n| format!("[{}]", join(section, n))).collect();
        cx.error(
            t.at,
            section,
            format!(
                "the plant has {} {what}s ({}): give one table per {what}, {}, each with the keys of [{section}] for one {what}",
                names.len(),
                names.join(", "),
                tables.join(", ")
            ),
        );
        return None;
    }
    let mut ok = true;
    for (k, _) in entries_in_order(t.table) {
        let name = k.get_ref().as_ref();
        if names.iter().any(|n| n == name) {
            continue;
        }
        let mut msg = format!("`{name}` is not an {what}; the {what}s are {}", names.join(", "));
        if let Some(s) = suggest(name, names.iter().map(String::as_str)) {
            msg.push_str(&format!(" (did you mean `{s}`?)"));
        }
        cx.error(k.span().start, join(section, name), msg);
        ok = false;
    }
    let mut out = Vec::new();
    for name in names {
        let key = join(section, name);
        match t.table.get(name.as_str()) {
            Some(x) => match read(cx, x, &key) {
                Some(x) => out.push(x),
                None => ok = false,
            },
            None => {
                cx.error(
                    t.at,
                    key.as_str(),
                    format!(
                        "missing table [{key}]: every {what} needs one ({what}s: {})",
                        names.join(", ")
                    ),
                );
                ok = false;
            }
        }
    }
    ok.then_some(out)
}

/// `[input]`, or one of its `terms` (`key` = `input.terms[i]`, where a sum is not allowed).
pub(super) fn read_input_at(
    cx: &mut Cx<'_>,
    v: &Val<'_>,
    key: &str,
    known: &Known,
    top: bool,
) -> Option<InputSignal> {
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
    let t = cx.any_table(v, key)?;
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
pub(super) fn whole_number(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, lo: u64, hi: u64) -> Option<u64> {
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

pub(super) fn read_prbs(cx: &mut Cx<'_>, t: Tbl<'_, '_>, known: &Known) -> Option<InputSignal> {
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
pub(super) fn read_recorded(cx: &mut Cx<'_>, t: Tbl<'_, '_>, known: &Known) -> Option<Recording> {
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
    if let Some(sim) = &known.simulation
        && let Err(message) = recording.covers(sim)
    {
        cx.error(at, fkey, format!("{}: {message}", path.display()));
        return None;
    }
    Some(recording)
}

/// One output's noise settings, `[noise]` or `[noise.NAME]` (`key`).
pub(super) fn read_noise(cx: &mut Cx<'_>, v: &Val<'_>, key: &str) -> Option<Noise> {
    let t = cx.table(v, key, &["sigma", "bandwidth", "k", "clip"])?;
    let sigma = number_where(cx, t, "sigma", |x| x >= 0.0, "sigma must not be negative");
    let bandwidth = number_where(cx, t, "bandwidth", |x| x > 0.0, "the bandwidth must be positive");
    let k = number_where(cx, t, "k", |x| x > 0.0, "k must be positive");
    let clip = match t.table.get("clip") {
        Some(c) => cx.boolean(c, &join(key, "clip")),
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
pub(super) fn number_or_interval(cx: &mut Cx<'_>, v: &Val<'_>, key: &str, what: &str) -> Option<(f64, f64)> {
    if matches!(v.get_ref(), DeValue::Array(_)) {
        let xs = vector(cx, v, key, Some(2), what)?;
        Some((xs[0].0, xs[1].0))
    } else {
        let x = cx.number(v, key)?;
        Some((x, x))
    }
}

pub(super) fn vector(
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

pub(super) fn read_initial(cx: &mut Cx<'_>, v: &Val<'_>, known: &Known) -> Option<InitialBox> {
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
