//! Plants of several inputs and outputs: named channels, B, C and D as matrices, one input signal and
//! one noise per channel, additive faults on a named channel; and every misuse named by key and line.

mod common;

use common::{assert_error, errors, line_of, plant};
use dyndiag_plant::{Additive, InputSignal, Plant};

/// Two states, two inputs, two outputs, a feed-through, and a fault of each additive kind.
const MIMO: &str = r#"name = "two by two"
states = ["x1", "x2"]
inputs = ["voltage", "load"]
outputs = ["current", "speed"]

[parameters]
a = 2.0
k = 0.5

[model]
A = [["-a", 1], [0, "-3"]]
B = [["k", 0], [0, "-1/k"]]
C = [[1, 0], [0, "2*k"]]
D = [[0, 0.25], [0, 0]]

[input.voltage]
kind = "sine"
amplitude = 1.0
frequency = 0.5

[input.load]
kind = "step"
amplitude = 0.2
start = 1.0

[noise.current]
sigma = 0.01
bandwidth = 10.0
k = 3.0

[noise.speed]
sigma = 0.02
bandwidth = 5.0
k = 2.0
clip = true

[initial]
lo = [0.0, 0.0]
hi = [0.0, 0.0]

[[faults]]
name = "a-up"
deviations = { a = "+10%" }
switching = { kind = "abrupt", at = 2.0 }

[[faults]]
name = "speed-bias"
additive = { kind = "sensor-bias", channel = "speed", size = 0.05 }
switching = { kind = "abrupt", at = 2.0 }

[[faults]]
name = "voltage-bias"
additive = { kind = "actuator-bias", channel = "voltage", size = -0.1, ramp = 1.0 }
switching = { kind = "abrupt", at = 2.0 }

[[faults]]
name = "speed-stuck"
additive = { kind = "sensor-freeze", channel = "speed" }
switching = { kind = "abrupt", at = 2.0 }

[[faults]]
name = "load-loss"
additive = { kind = "actuator-loss", channel = "load", size = 0.4 }
switching = { kind = "abrupt", at = 2.0 }

[simulation]
sample_time = 0.01
duration = 10.0
"#;

/// `MIMO` with `from` (which must occur exactly once) replaced by `to`.
fn mimo(from: &str, to: &str) -> String {
    mimos(&[(from, to)])
}

fn mimos(pairs: &[(&str, &str)]) -> String {
    let mut text = MIMO.to_string();
    for (from, to) in pairs {
        assert_eq!(text.matches(from).count(), 1, "{from:?} must occur exactly once");
        text = text.replacen(from, to, 1);
    }
    text
}

const B: &str = "B = [[\"k\", 0], [0, \"-1/k\"]]";
const C: &str = "C = [[1, 0], [0, \"2*k\"]]";
const D: &str = "D = [[0, 0.25], [0, 0]]";
const NAMES: &str = "inputs = [\"voltage\", \"load\"]\noutputs = [\"current\", \"speed\"]\n";

#[test]
fn a_plant_of_two_inputs_and_two_outputs_is_read() {
    let p = plant(MIMO);
    assert_eq!((p.n(), p.p(), p.q()), (2, 2, 2));
    assert!(!p.is_siso());
    assert_eq!(p.input_names, ["voltage", "load"]);
    assert_eq!(p.output_names, ["current", "speed"]);
    assert_eq!(p.inputs.len(), 2);
    assert!(matches!(p.inputs[0], InputSignal::Sine { amplitude, .. } if amplitude == 1.0));
    assert!(
        matches!(p.inputs[1], InputSignal::Step { amplitude, start, .. } if amplitude == 0.2 && start == 1.0)
    );
    assert_eq!(p.noise.len(), 2);
    assert_eq!((p.noise[0].sigma, p.noise[0].clip), (0.01, false));
    assert_eq!(
        (p.noise[1].sigma, p.noise[1].k, p.noise[1].clip),
        (0.02, 2.0, true)
    );

    let lti = p.matrices(p.parameters()).unwrap();
    assert_eq!((lti.p(), lti.q()), (2, 2));
    assert_eq!(lti.f.as_slice(), &[-2.0, 0.0, 1.0, -3.0]); // column-major
    assert_eq!(lti.g.shape(), (2, 2));
    assert_eq!(
        (lti.g[(0, 0)], lti.g[(0, 1)], lti.g[(1, 0)], lti.g[(1, 1)]),
        (0.5, 0.0, 0.0, -2.0)
    );
    assert_eq!(lti.h.shape(), (2, 2));
    assert_eq!(
        (lti.h[(0, 0)], lti.h[(0, 1)], lti.h[(1, 0)], lti.h[(1, 1)]),
        (1.0, 0.0, 0.0, 1.0)
    );
    assert_eq!(lti.d.shape(), (2, 2));
    assert_eq!((lti.d[(0, 1)], lti.d00()), (0.25, 0.0));
    // the one-channel accessors: column 0, row 0
    assert_eq!(lti.g_col().as_slice(), &[0.5, 0.0]);
    assert_eq!(lti.h_row().as_slice(), &[1.0, 0.0]);
    assert_eq!(lti.e.shape(), (2, 0));

    // entries by matrix, row and column
    assert_eq!(p.entry('G', 1, 1).unwrap().source(), "-1/k");
    assert_eq!(p.entry('H', 1, 1).unwrap().source(), "2*k");
    assert_eq!(p.entry('D', 0, 1).unwrap().constant_value(), Some(0.25));
    assert!(p.entry('G', 0, 2).is_none() && p.entry('H', 2, 0).is_none() && p.entry('D', 2, 0).is_none());

    // the additive faults, each on its channel
    let additive: Vec<Option<Additive>> = p.faults.iter().map(|f| f.additive).collect();
    assert_eq!(
        additive,
        [
            None,
            Some(Additive::SensorBias {
                channel: 1,
                size: 0.05,
                ramp: 0.0
            }),
            Some(Additive::ActuatorBias {
                channel: 0,
                size: -0.1,
                ramp: 1.0
            }),
            Some(Additive::SensorFreeze { channel: 1 }),
            Some(Additive::ActuatorLoss {
                channel: 1,
                size: 0.4
            }),
        ]
    );
    let kinds: Vec<&str> = p.faults[1..].iter().map(|f| f.additive.unwrap().kind()).collect();
    assert_eq!(
        kinds,
        ["sensor-bias", "actuator-bias", "sensor-freeze", "actuator-loss"]
    );
    let a = p.faults[4].additive.unwrap();
    assert_eq!(
        (a.channel(), a.value(), a.ramp(), a.is_sensor()),
        (1, 0.4, 0.0, false)
    );
    assert!(p.faults[3].additive.unwrap().is_sensor());
}

#[test]
fn several_inputs_or_outputs_are_refused_by_the_tools_that_handle_one() {
    let p = plant(MIMO);
    assert_eq!(
        p.require_siso().unwrap_err(),
        "plant `test.toml` has 2 inputs and 2 outputs; simulation and banks of several inputs or outputs are not supported yet"
    );
    // one input, two outputs
    let one_in = mimos(&[
        ("inputs = [\"voltage\", \"load\"]", "inputs = [\"voltage\"]"),
        (B, "B = [[\"k\"], [0]]"),
        (D, "D = [[0], [0.25]]"),
        (
            "[input.load]\nkind = \"step\"\namplitude = 0.2\nstart = 1.0\n",
            "",
        ),
        ("channel = \"load\", ", "channel = \"voltage\", "),
    ]);
    let p = plant(&one_in);
    assert_eq!((p.p(), p.q()), (1, 2));
    assert!(
        p.require_siso()
            .unwrap_err()
            .contains("has 1 input and 2 outputs;")
    );
    assert!(plant(common::EXAMPLE).require_siso().is_ok());
    // a plant changed after reading so that index 0 would not exist
    let mut changed = plant(common::EXAMPLE);
    changed.noise.clear();
    assert_eq!(
        changed.require_siso().unwrap_err(),
        "plant `test.toml` has one input and one output but 1 input signals and 0 noise settings"
    );
}

/// A plant of one input and one output written the old way has the default names and one signal
/// and one noise; the per-channel and matrix forms mean the same for it.
#[test]
fn one_input_and_one_output_in_every_form() {
    let p = plant(common::EXAMPLE);
    assert_eq!((p.p(), p.q()), (1, 1));
    assert!(p.is_siso());
    assert_eq!(
        (p.input_names.clone(), p.output_names.clone()),
        (vec!["u".to_string()], vec!["y".to_string()])
    );
    let reference = p.matrices(p.parameters()).unwrap();
    assert_eq!(reference.g.shape(), (4, 1));
    assert_eq!(reference.h.shape(), (1, 4));
    assert_eq!(reference.d.shape(), (1, 1));

    let forms = common::edits(&[
        (
            "states = [",
            "inputs = [\"voltage\"]\noutputs = [\"angle\"]\nstates = [",
        ),
        (
            "G = [\"0\", \"0\", \"0\", \"Ky/(Tm*Te)\"]",
            "B = [[\"0\"], [\"0\"], [\"0\"], [\"Ky/(Tm*Te)\"]]",
        ),
        ("H = [1, 0, 0, 0]", "C = [[1, 0, 0, 0]]\nD = [[0]]"),
        ("[input]", "[input.voltage]"),
        ("[noise]", "[noise.angle]"),
    ]);
    let q = plant(&forms);
    assert_eq!(q.input_names, ["voltage"]);
    assert_eq!(q.output_names, ["angle"]);
    assert_eq!(q.inputs, p.inputs);
    assert_eq!(q.noise, p.noise);
    assert_eq!(q.matrices(q.parameters()).unwrap(), reference);

    // `[input.u]` and `[noise.y]` with the default names
    let q = plant(&common::edits(&[
        ("[input]", "[input.u]"),
        ("[noise]", "[noise.y]"),
    ]));
    assert_eq!(
        (q.inputs.clone(), q.noise.clone()),
        (p.inputs.clone(), p.noise.clone())
    );

    // a sensor fault of the only output may name it, or not
    let named = common::edit(
        "deviations = { Ke = \"+10%\" }",
        "additive = { kind = \"sensor-bias\", channel = \"y\", size = 0.002 }",
    );
    assert_eq!(plant(&named).faults[0].additive.unwrap().channel(), 0);
    let frozen = common::edit(
        "deviations = { Ke = \"+10%\" }",
        "additive = { kind = \"sensor-freeze\" }",
    );
    assert_eq!(
        plant(&frozen).faults[0].additive,
        Some(Additive::SensorFreeze { channel: 0 })
    );
    let lost = common::edit(
        "deviations = { Ke = \"+10%\" }",
        "additive = { kind = \"actuator-loss\", size = 1 }",
    );
    assert_eq!(
        plant(&lost).faults[0].additive,
        Some(Additive::ActuatorLoss {
            channel: 0,
            size: 1.0
        })
    );
}

#[test]
fn feedthrough_absent_is_zero_and_entries_are_named_by_form() {
    let p = plant(&mimo(&format!("{D}\n"), ""));
    let lti = p.matrices(p.parameters()).unwrap();
    assert_eq!(lti.d, nalgebra::DMatrix::zeros(2, 2));
    // an entry that cannot be evaluated is named B[i][j], C[i][j], D[i][j]
    assert_error(
        &mimo(B, "B = [[\"k\", 0], [0, \"-1/(k - 0.5)\"]]"),
        "model.B[1][1]",
        "B = [[",
        "evaluates to -inf at the nominal parameters",
    );
    assert_error(
        &mimo(C, "C = [[1, 0], [0, \"sqrt(-k)\"]]"),
        "model.C[1][1]",
        "C = [[",
        "evaluates to NaN",
    );
    assert_error(
        &mimo(D, "D = [[0, 0.25], [\"1/(a - 2)\", 0]]"),
        "model.D[1][0]",
        "D = [[",
        "evaluates to inf",
    );
    // a fault of one entry of D, named
    let d = assert_error(
        &mimo(D, "D = [[0, 0.25], [\"a\", 0]]"),
        "model.D",
        "D = [[",
        "D[1][0] = `a` changes under the fault hypothesis \"a-up\" (2.2 instead of 2)",
    );
    assert_eq!(
        d.location.unwrap().column,
        line_col(&mimo(D, "D = [[0, 0.25], [\"a\", 0]]"), "\"a\", 0]]").1
    );
}

/// The (line, column) of `needle` in `text`.
fn line_col(text: &str, needle: &str) -> (usize, usize) {
    (line_of(text, needle), common::column_of(text, needle))
}

#[test]
fn names_of_inputs_and_outputs_are_checked() {
    for (names, key, needle, message) in [
        (
            "inputs = \"voltage\"",
            "inputs",
            "inputs = \"voltage\"",
            "expected an array, found a string",
        ),
        (
            "inputs = []",
            "inputs",
            "inputs = []",
            "there must be at least one input",
        ),
        (
            "inputs = [\"voltage\", 3]",
            "inputs[1]",
            "inputs = [",
            "expected a string, found an integer",
        ),
        (
            "inputs = [\"voltage\", \" \"]",
            "inputs[1]",
            "inputs = [",
            "must not be empty",
        ),
        (
            "inputs = [\"voltage\", \"voltage\"]",
            "inputs[1]",
            "inputs = [",
            "duplicate input \"voltage\" (first given at line 3)",
        ),
        (
            "inputs = [\"volt,age\", \"load\"]",
            "inputs[0]",
            "inputs = [",
            "contains ','",
        ),
        (
            "inputs = [\"volt\\\"age\", \"load\"]",
            "inputs[0]",
            "inputs = [",
            "contains '\"'",
        ),
        (
            "inputs = [\"volt\\nage\", \"load\"]",
            "inputs[0]",
            "inputs = [",
            "contains '\\n'",
        ),
        (
            "outputs = [\"current\", \"current\"]",
            "outputs[1]",
            "outputs = [",
            "duplicate output",
        ),
        (
            "outputs = [\"current\", \"load\"]",
            "outputs[1]",
            "outputs = [",
            "`load` names an input too: inputs and outputs need different names",
        ),
    ] {
        let which = if names.starts_with("inputs") { 0 } else { 1 };
        let lines: Vec<&str> = NAMES.lines().collect();
        let text = mimo(lines[which], names);
        assert_error(&text, key, needle, message);
    }
    // too many
    let many: Vec<String> = (0..65).map(|i| format!("\"u{i}\"")).collect();
    let text = mimo(
        "inputs = [\"voltage\", \"load\"]",
        &format!("inputs = [{}]", many.join(", ")),
    );
    assert_error(
        &text,
        "inputs",
        "inputs = [",
        "65 inputs, more than the limit of 64",
    );
    // an input named like the default output, when the outputs are not named
    let text = common::edit("states = [", "inputs = [\"y\"]\nstates = [");
    assert_error(
        &text,
        "inputs[0]",
        "inputs = [",
        "`y` names the output (named by default) too",
    );
}

#[test]
fn shapes_must_match_the_names() {
    // B: columns (one per input)
    assert_error(
        &mimo(B, "B = [[1, 0, 0], [0, 1, 0]]"),
        "model.B",
        "B = [[",
        "has 3 columns, expected 2 (one per input: `inputs` at line 3 names 2)",
    );
    assert_error(
        &mimo(B, "B = [[1, 0], [0]]"),
        "model.B[1]",
        "B = [[",
        "has 1 entries, expected 2",
    );
    assert_error(
        &mimo(B, "B = [\"k\", 0]"),
        "model.B",
        "B = [",
        "is a list of entries (one input), expected n rows of 2 entries",
    );
    assert_error(
        &mimo(B, "B = [[1, 0]]"),
        "model.B",
        "B = [[",
        "has 1 rows, expected 2",
    );
    // C: rows (one per output)
    assert_error(
        &mimo(C, "C = [[1, 0]]"),
        "model.C",
        "C = [[",
        "has 1 rows, expected 2 (one per output: `outputs` at line 4 names 2)",
    );
    assert_error(
        &mimo(C, "C = [[1, 0], [0, 1, 2]]"),
        "model.C[1]",
        "C = [[",
        "has 3 entries, expected 2 (one per state)",
    );
    assert_error(
        &mimo(C, "C = [1, 0]"),
        "model.C",
        "C = [1",
        "is a list of entries (one output), expected 2 rows of n entries",
    );
    // D: q × p
    assert_error(
        &mimo(D, "D = 0.5"),
        "model.D",
        "D = 0.5",
        "expected 2 rows of 2 entries (D is q × p",
    );
    assert_error(
        &mimo(D, "D = [0, 0.5]"),
        "model.D",
        "D = [0",
        "expected 2 rows of 2 entries",
    );
    assert_error(
        &mimo(D, "D = [[0, 0.25, 1], [0, 0, 1]]"),
        "model.D",
        "D = [[",
        "has 3 columns, expected 2",
    );
    assert_error(
        &mimo(D, "D = [[0, 0.25]]"),
        "model.D",
        "D = [[",
        "has 1 rows, expected 2",
    );
    // several columns without names
    let text = common::edit(
        "G = [\"0\", \"0\", \"0\", \"Ky/(Tm*Te)\"]",
        "B = [[0, 1], [0, 0], [0, 0], [\"Ky/(Tm*Te)\", 0]]",
    );
    assert_error(
        &text,
        "model.B",
        "B = [[",
        "has 2 columns, expected 1 (one input; with several, name them with `inputs = [...]` at the top of the file)",
    );
    let text = common::edit("H = [1, 0, 0, 0]", "C = [[1, 0, 0, 0], [0, 1, 0, 0]]");
    assert_error(
        &text,
        "model.C",
        "C = [[",
        "has 2 rows, expected 1 (one output; with several, name them",
    );
}

#[test]
fn one_table_per_channel() {
    // the direct form is for one input
    let text = mimos(&[
        ("[input.voltage]\n", "[input]\n"),
        (
            "[input.load]\nkind = \"step\"\namplitude = 0.2\nstart = 1.0\n",
            "",
        ),
    ]);
    assert_error(
        &text,
        "input",
        "[input]",
        "the plant has 2 inputs (voltage, load): give one table per input, [input.voltage], [input.load]",
    );
    let text = mimos(&[
        ("[noise.current]\n", "[noise]\n"),
        (
            "[noise.speed]\nsigma = 0.02\nbandwidth = 5.0\nk = 2.0\nclip = true\n",
            "",
        ),
    ]);
    assert_error(
        &text,
        "noise",
        "[noise]",
        "the plant has 2 outputs (current, speed)",
    );
    // missing and extra tables
    let text = mimo("[input.load]", "[input.torque]");
    let d = assert_error(
        &text,
        "input.torque",
        "[input.torque]",
        "`torque` is not an input; the inputs are voltage, load",
    );
    assert!(!d.message.contains("did you mean"), "{}", d.message);
    assert_error(
        &mimo("[input.load]", "[input.laod]"),
        "input.laod",
        "[input.laod]",
        "(did you mean `load`?)",
    );
    assert_error(
        &text,
        "input.load",
        "[input.voltage]",
        "missing table [input.load]: every input needs one",
    );
    let text = mimo("[noise.speed]", "[noise.spede]");
    assert_error(
        &text,
        "noise.spede",
        "[noise.spede]",
        "`spede` is not an output; the outputs are current, speed (did you mean `speed`?)",
    );
    assert_error(
        &text,
        "noise.speed",
        "[noise.current]",
        "missing table [noise.speed]",
    );
    // a missing section as before
    let text = mimo(
        "[input.load]\nkind = \"step\"\namplitude = 0.2\nstart = 1.0\n",
        "",
    )
    .replace(
        "[input.voltage]\nkind = \"sine\"\namplitude = 1.0\nfrequency = 0.5\n",
        "",
    );
    assert_error(
        &text,
        "input",
        "name = ",
        "missing key `input` at the top of the file",
    );
    // each channel's table is checked as [input] and [noise] are, at its own key
    assert_error(
        &mimo("frequency = 0.5", "frequency = 60.0"),
        "input.voltage.frequency",
        "frequency = 60.0",
        "is not below the Nyquist frequency 50 Hz",
    );
    assert_error(
        &mimo("start = 1.0", "start = 1.0\nslope = 2"),
        "input.load.slope",
        "slope = 2",
        "unknown key `slope` for kind = \"step\"",
    );
    assert_error(
        &mimo("sigma = 0.02", "sigma = -0.02"),
        "noise.speed.sigma",
        "sigma = -0.02",
        "sigma must not be negative",
    );
    assert_error(
        &mimo("clip = true", "clip = 1"),
        "noise.speed.clip",
        "clip = 1",
        "expected a boolean",
    );
    assert_error(
        &mimo("k = 2.0\n", "k = 2.0\nkk = 1\n"),
        "noise.speed.kk",
        "kk = 1",
        "unknown key `kk`",
    );
    // sums per channel
    let text = mimo(
        "[input.load]\nkind = \"step\"\namplitude = 0.2\nstart = 1.0\n",
        "[input.load]\nkind = \"sum\"\n[[input.load.terms]]\nkind = \"constant\"\nvalue = 1\n[[input.load.terms]]\nkind = \"sine\"\namplitude = -1\nfrequency = 1\n",
    );
    assert_error(
        &text,
        "input.load.terms[1].amplitude",
        "amplitude = -1",
        "an amplitude must not be negative",
    );
    let ok = text.replace("amplitude = -1", "amplitude = 1");
    assert!(matches!(&plant(&ok).inputs[1], InputSignal::Sum(t) if t.len() == 2));
}

#[test]
fn additive_faults_name_their_channel() {
    let bias = "additive = { kind = \"sensor-bias\", channel = \"speed\", size = 0.05 }";
    let d = assert_error(
        &mimo(
            bias,
            "additive = { kind = \"sensor-bias\", channel = \"sped\", size = 0.05 }",
        ),
        "faults[1].additive.channel",
        "channel = \"sped\"",
        "`sped` is not an output; the outputs are current, speed (did you mean `speed`?)",
    );
    assert_eq!(
        d.location.unwrap().column,
        common::column_of(
            &mimo(
                bias,
                "additive = { kind = \"sensor-bias\", channel = \"sped\", size = 0.05 }"
            ),
            "\"sped\""
        )
    );
    // a sensor fault names an output, an actuator fault an input
    assert_error(
        &mimo(
            bias,
            "additive = { kind = \"sensor-bias\", channel = \"voltage\", size = 0.05 }",
        ),
        "faults[1].additive.channel",
        "channel = \"voltage\"",
        "`voltage` is not an output",
    );
    assert_error(
        &mimo(
            "channel = \"voltage\", size = -0.1",
            "channel = \"speed\", size = -0.1",
        ),
        "faults[2].additive.channel",
        "channel = \"speed\", size = -0.1",
        "`speed` is not an input; the inputs are voltage, load",
    );
    assert_error(
        &mimo(bias, "additive = { kind = \"sensor-bias\", size = 0.05 }"),
        "faults[1].additive.channel",
        "kind = \"sensor-bias\", size",
        "missing key `channel` in faults[1].additive: the plant has 2 outputs (current, speed); name the output at fault",
    );
    assert_error(
        &mimo(
            "additive = { kind = \"actuator-loss\", channel = \"load\", size = 0.4 }",
            "additive = { kind = \"actuator-loss\", size = 0.4 }",
        ),
        "faults[4].additive.channel",
        "kind = \"actuator-loss\", size",
        "the plant has 2 inputs (voltage, load); name the input at fault",
    );
    assert_error(
        &mimo(
            bias,
            "additive = { kind = \"sensor-bias\", channel = 1, size = 0.05 }",
        ),
        "faults[1].additive.channel",
        "channel = 1",
        "expected a string, found an integer",
    );
    // the keys of each kind
    assert_error(
        &mimo(
            "additive = { kind = \"sensor-freeze\", channel = \"speed\" }",
            "additive = { kind = \"sensor-freeze\", channel = \"speed\", size = 1 }",
        ),
        "faults[3].additive.size",
        "kind = \"sensor-freeze\"",
        "unknown key `size` for kind = \"sensor-freeze\"; the keys here are kind, channel",
    );
    assert_error(
        &mimo(
            "channel = \"load\", size = 0.4",
            "channel = \"load\", size = 0.4, ramp = 1",
        ),
        "faults[4].additive.ramp",
        "kind = \"actuator-loss\"",
        "unknown key `ramp` for kind = \"actuator-loss\"",
    );
    for bad in ["0", "-0.5", "1.5"] {
        assert_error(
            &mimo(
                "channel = \"load\", size = 0.4",
                &format!("channel = \"load\", size = {bad}"),
            ),
            "faults[4].additive.size",
            "kind = \"actuator-loss\"",
            "the fraction of the input lost must lie in (0, 1]",
        );
    }
    assert_error(
        &mimo("channel = \"load\", size = 0.4 }", "channel = \"load\" }"),
        "faults[4].additive.size",
        "kind = \"actuator-loss\"",
        "missing key `size`",
    );
    // an unknown kind lists all four
    assert_error(
        &mimo(
            bias,
            "additive = { kind = \"sensor-stuck\", channel = \"speed\" }",
        ),
        "faults[1].additive.kind",
        "sensor-stuck",
        "the known additive fault kinds are \"sensor-bias\", \"actuator-bias\", \"sensor-freeze\", \"actuator-loss\"",
    );
}

#[test]
fn recorded_inputs_per_channel() {
    let dir = std::env::temp_dir().join(format!("dyndiag-mimo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rows: String = (0..=100)
        .map(|k| format!("{},{},{}\n", k as f64 * 0.1, k % 3, -(k as f64)))
        .collect();
    std::fs::write(dir.join("log.csv"), format!("t,v,tau\n{rows}")).unwrap();
    let text = mimos(&[
        (
            "kind = \"sine\"\namplitude = 1.0\nfrequency = 0.5",
            "kind = \"csv\"\nfile = \"log.csv\"\ncolumn = \"v\"",
        ),
        (
            "kind = \"step\"\namplitude = 0.2\nstart = 1.0",
            "kind = \"csv\"\nfile = \"log.csv\"\ncolumn = \"tau\"\ninterpolation = \"linear\"",
        ),
    ]);
    let path = dir.join("p.toml");
    std::fs::write(&path, &text).unwrap();
    let p = Plant::load(&path).unwrap_or_else(|d| panic!("{d}"));
    assert_eq!(p.inputs[0].value(0.25), 2.0);
    assert!((p.inputs[1].value(0.25) + 2.5).abs() < 1e-12);
    // a bad column is named at its channel's key
    std::fs::write(&path, text.replace("column = \"tau\"", "column = \"torque\"")).unwrap();
    let d = Plant::load(&path).unwrap_err();
    let e = d.for_key("input.load.file").unwrap_or_else(|| panic!("{d}"));
    assert!(e.message.contains("torque"), "{}", e.message);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_two_input_two_output_motor_is_read() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/dc-motor/motor2.toml");
    let p = Plant::load(path).unwrap_or_else(|d| panic!("{d}"));
    assert_eq!((p.n(), p.p(), p.q(), p.m()), (2, 2, 2, 1));
    assert_eq!(p.input_names, ["voltage", "load"]);
    assert_eq!(p.output_names, ["current", "speed"]);
    let lti = p.matrices(p.parameters()).unwrap();
    let close =
        |a: &[f64], b: &[f64]| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
    assert!(close(lti.f.as_slice(), &[-20.0, 5.0, -1.0, -5.0]), "{}", lti.f);
    assert!(close(lti.g.as_slice(), &[10.0, 0.0, 0.0, -50.0]), "{}", lti.g);
    assert_eq!(lti.h, nalgebra::DMatrix::identity(2, 2));
    assert_eq!(lti.d, nalgebra::DMatrix::zeros(2, 2));
    // eig F = -5.35 and -19.65 (real: trace² > 4 det)
    let (tr, det) = (lti.f.trace(), lti.f.determinant());
    let disc = (tr * tr - 4.0 * det).sqrt();
    assert!((0.5 * (tr + disc) + 5.35).abs() < 0.01 && (0.5 * (tr - disc) + 19.65).abs() < 0.01);
    // at 6 V (no load) the motor turns at 60/21 = 2.86 rad/s and draws 2.86 A
    let x = -lti.f.clone().lu().solve(&(lti.g.column(0) * 6.0)).unwrap();
    assert!(
        (x[0] - 60.0 / 21.0).abs() < 1e-9 && (x[1] - 60.0 / 21.0).abs() < 1e-9,
        "{x}"
    );
    assert!(
        matches!(p.inputs[0], InputSignal::Sine { .. }) && matches!(p.inputs[1], InputSignal::Prbs { .. })
    );
    assert!((p.noise[0].bound() - 0.03).abs() < 1e-15 && (p.noise[1].bound() - 0.015).abs() < 1e-15);
    let names: Vec<&str> = p.faults.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["R", "tacho-bias", "driver-offset"]);
    assert_eq!(
        p.faults[1].additive,
        Some(Additive::SensorBias {
            channel: 1,
            size: 0.2,
            ramp: 0.0
        })
    );
    assert_eq!(
        p.faults[2].additive,
        Some(Additive::ActuatorBias {
            channel: 0,
            size: 1.0,
            ramp: 2.0
        })
    );
    assert!(
        p.require_siso()
            .unwrap_err()
            .contains("has 2 inputs and 2 outputs")
    );
}

#[test]
fn errors_name_the_file_and_line() {
    let text = mimo("[input.load]", "[input.torque]");
    let d = errors(&text);
    let line = line_of(&text, "[input.torque]");
    assert!(
        d.to_string()
            .lines()
            .any(|l| l.starts_with(&format!("test.toml:{line}:")) && l.contains("input.torque")),
        "{d}"
    );
}

mod generated {
    use std::fmt::Write;

    use dyndiag_plant::Plant;
    use proptest::prelude::*;

    /// A random plant file of n states, p inputs and q outputs, and the numbers its matrices must
    /// have (row-major).
    #[derive(Clone, Debug)]
    struct Generated {
        text: String,
        n: usize,
        p: usize,
        q: usize,
        f: Vec<f64>,
        g: Vec<f64>,
        h: Vec<f64>,
        d: Vec<f64>,
        inputs: Vec<String>,
        outputs: Vec<String>,
    }

    /// A matrix entry: a number, or an expression that evaluates exactly to it (k = 1, two = 2).
    fn entry(x: f64, style: u8) -> String {
        match style % 3 {
            0 => format!("{x:?}"),
            1 => format!("\"{x:?}*k\""),
            _ => format!("\"two*{:?}/two\"", x),
        }
    }

    fn rows(values: &[f64], rows: usize, cols: usize, styles: &[u8]) -> String {
        let mut s = String::from("[");
        for i in 0..rows {
            if i > 0 {
                s.push_str(", ");
            }
            s.push('[');
            for j in 0..cols {
                if j > 0 {
                    s.push_str(", ");
                }
                s.push_str(&entry(
                    values[i * cols + j],
                    styles[(i * cols + j) % styles.len()],
                ));
            }
            s.push(']');
        }
        s.push(']');
        s
    }

    fn flat(values: &[f64], styles: &[u8]) -> String {
        let items: Vec<String> = values
            .iter()
            .enumerate()
            .map(|(i, x)| entry(*x, styles[i % styles.len()]))
            .collect();
        format!("[{}]", items.join(", "))
    }

    fn name_list(names: &[String]) -> String {
        let quoted: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
        format!("[{}]", quoted.join(", "))
    }

    fn generated() -> impl Strategy<Value = Generated> {
        (1..=6usize, 1..=3usize, 1..=3usize)
            .prop_flat_map(|(n, p, q)| {
                let number = prop_oneof![
                    Just(0.0f64),
                    Just(1.0),
                    Just(-2.5),
                    Just(0.125),
                    (-100i32..100).prop_map(f64::from)
                ];
                let numbers = |k: usize| {
                    proptest::collection::vec(-1000i32..1000, k)
                        .prop_map(|v| v.into_iter().map(|x| x as f64 / 8.0).collect::<Vec<f64>>())
                };
                (
                    Just((n, p, q)),
                    numbers(n * n),
                    numbers(n * p),
                    numbers(q * n),
                    proptest::collection::vec(number, q * p),
                    proptest::collection::vec(any::<u8>(), 1..8),
                    // flat G / H when allowed, D absent / scalar / matrix, named channels, per-channel tables
                    (
                        any::<bool>(),
                        any::<bool>(),
                        0..3u8,
                        any::<bool>(),
                        any::<bool>(),
                        any::<bool>(),
                    ),
                    "[a-z][a-z0-9_ ]{0,6}",
                )
            })
            .prop_map(
                |((n, p, q), f, g, h, d, styles, (g_flat, h_flat, d_form, names, per_in, per_out), stem)| {
                    let stem = stem.trim().to_string();
                    let given = names || p > 1 || q > 1;
                    let inputs: Vec<String> = if given {
                        (0..p).map(|j| format!("in {stem}{j}")).collect()
                    } else {
                        vec!["u".into()]
                    };
                    let outputs: Vec<String> = if given {
                        (0..q).map(|i| format!("out-{stem}{i}")).collect()
                    } else {
                        vec!["y".into()]
                    };
                    let mut t = String::new();
                    writeln!(t, "name = \"generated\"").unwrap();
                    let states: Vec<String> = (0..n).map(|i| format!("x{i}")).collect();
                    writeln!(t, "states = {}", name_list(&states)).unwrap();
                    if given {
                        writeln!(
                            t,
                            "inputs = {}\noutputs = {}",
                            name_list(&inputs),
                            name_list(&outputs)
                        )
                        .unwrap();
                    }
                    writeln!(t, "[parameters]\nk = 1.0\ntwo = 2.0\n[model]").unwrap();
                    writeln!(t, "A = {}", rows(&f, n, n, &styles)).unwrap();
                    if p == 1 && g_flat {
                        writeln!(t, "G = {}", flat(&g, &styles)).unwrap();
                    } else {
                        writeln!(t, "B = {}", rows(&g, n, p, &styles)).unwrap();
                    }
                    if q == 1 && h_flat {
                        writeln!(t, "H = {}", flat(&h, &styles)).unwrap();
                    } else {
                        writeln!(t, "C = {}", rows(&h, q, n, &styles)).unwrap();
                    }
                    let d = match d_form {
                        0 => vec![0.0; q * p],
                        1 if p == 1 && q == 1 => {
                            writeln!(t, "D = {}", super::generated_entry(d[0], &styles)).unwrap();
                            d
                        }
                        _ => {
                            writeln!(t, "D = {}", rows(&d, q, p, &styles)).unwrap();
                            d
                        }
                    };
                    for (j, name) in inputs.iter().enumerate() {
                        if p == 1 && !per_in {
                            writeln!(t, "[input]").unwrap();
                        } else {
                            writeln!(t, "[input.{name:?}]").unwrap();
                        }
                        writeln!(t, "kind = \"constant\"\nvalue = {j}").unwrap();
                    }
                    for (i, name) in outputs.iter().enumerate() {
                        if q == 1 && !per_out {
                            writeln!(t, "[noise]").unwrap();
                        } else {
                            writeln!(t, "[noise.{name:?}]").unwrap();
                        }
                        writeln!(t, "sigma = {}\nbandwidth = 5.0\nk = 3.0", 0.01 * (i + 1) as f64).unwrap();
                    }
                    let zeros = vec!["0.0"; n].join(", ");
                    writeln!(t, "[initial]\nlo = [{zeros}]\nhi = [{zeros}]").unwrap();
                    writeln!(t, "[simulation]\nsample_time = 0.01\nduration = 1.0").unwrap();
                    Generated {
                        text: t,
                        n,
                        p,
                        q,
                        f,
                        g,
                        h,
                        d,
                        inputs,
                        outputs,
                    }
                },
            )
    }

    /// Random plant files of 1–6 states, 1–3 inputs and 1–3 outputs, written in every form.
    fn read_back(g: &Generated) -> Result<(), TestCaseError> {
        let p = match Plant::from_toml("g.toml", &g.text) {
            Ok(p) => p,
            Err(d) => return Err(TestCaseError::fail(format!("{d}\n{}", g.text))),
        };
        prop_assert_eq!((p.n(), p.p(), p.q()), (g.n, g.p, g.q));
        prop_assert_eq!(&p.input_names, &g.inputs);
        prop_assert_eq!(&p.output_names, &g.outputs);
        prop_assert_eq!(p.inputs.len(), g.p);
        prop_assert_eq!(p.noise.len(), g.q);
        for (j, u) in p.inputs.iter().enumerate() {
            prop_assert_eq!(u.value(0.3), j as f64);
        }
        for (i, v) in p.noise.iter().enumerate() {
            prop_assert_eq!(v.sigma, 0.01 * (i + 1) as f64);
        }
        let lti = p.matrices(p.parameters()).unwrap();
        let row_major = |m: &nalgebra::DMatrix<f64>| -> Vec<f64> { m.transpose().as_slice().to_vec() };
        prop_assert_eq!(lti.f.shape(), (g.n, g.n));
        prop_assert_eq!(lti.g.shape(), (g.n, g.p));
        prop_assert_eq!(lti.h.shape(), (g.q, g.n));
        prop_assert_eq!(lti.d.shape(), (g.q, g.p));
        prop_assert_eq!(row_major(&lti.f), g.f.clone());
        prop_assert_eq!(row_major(&lti.g), g.g.clone());
        prop_assert_eq!(row_major(&lti.h), g.h.clone());
        prop_assert_eq!(row_major(&lti.d), g.d.clone());
        prop_assert_eq!(lti.g_col(), lti.g.column(0).into_owned());
        prop_assert_eq!(lti.h_row(), lti.h.row(0).into_owned());
        prop_assert_eq!(lti.d00(), g.d[0]);
        prop_assert_eq!(p.is_siso(), g.p == 1 && g.q == 1);
        Ok(())
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

        #[test]
        fn generated_plants_read_back_with_their_shapes_and_numbers(g in generated()) {
            read_back(&g)?;
        }

        /// A shape that disagrees with the names is always a located error, never a panic.
        #[test]
        fn a_wrong_count_of_names_is_a_located_error(g in generated(), extra in any::<bool>()) {
            prop_assume!(g.p > 1 || g.q > 1);
            let (from, to) = if extra || g.q == 1 {
                let names = super::quoted(&g.inputs);
                let mut more = g.inputs.clone();
                more.push("spare".into());
                (format!("inputs = {names}"), format!("inputs = {}", super::quoted(&more)))
            } else {
                let names = super::quoted(&g.outputs);
                (format!("outputs = {names}"), format!("outputs = {}", super::quoted(&g.outputs[..1])))
            };
            prop_assert!(g.text.contains(&from), "{}", g.text);
            let text = g.text.replacen(&from, &to, 1);
            let d = Plant::from_toml("g.toml", &text).unwrap_err();
            prop_assert!(d.iter().all(|e| e.location.is_some()), "{}", d);
            prop_assert!(d.iter().any(|e| e.key.starts_with("model.") || e.key.starts_with("input") || e.key.starts_with("noise")), "{}", d);
        }
    }
}

mod mutated {
    use dyndiag_plant::Plant;
    use proptest::prelude::*;

    use crate::common::mutate::{Edit, apply, edit_with};

    fn fragment() -> impl Strategy<Value = String> {
        prop_oneof![
            "[ -~]{0,8}",
            Just("\n".to_string()),
            Just("[".to_string()),
            Just("]".to_string()),
            Just("\"".to_string()),
            Just(",".to_string()),
            Just("[[".to_string()),
            Just("[0, 1]".to_string()),
            Just("\"speed\"".to_string()),
            Just("\"voltage\"".to_string()),
            Just("[input.voltage]\n".to_string()),
            Just("[noise.spare]\nsigma = 1\n".to_string()),
            Just("[input]\n".to_string()),
            Just("[noise]\n".to_string()),
            Just("inputs = [\"u\"]\n".to_string()),
            Just("outputs = []\n".to_string()),
            Just("channel = \"x\", ".to_string()),
            Just("kind = \"sensor-freeze\"".to_string()),
            Just("kind = \"actuator-loss\"".to_string()),
            Just("D = 1\n".to_string()),
            Just("nan".to_string()),
            Just("1e308".to_string()),
            Just("/0".to_string()),
            Just("é".to_string()),
        ]
    }

    fn edit() -> impl Strategy<Value = Edit> {
        edit_with(fragment)
    }

    /// Read `text`: a plant whose matrices evaluate and whose shapes agree with its names, or errors
    /// that each point at a line of the file.
    fn read(text: &str) -> Result<(), TestCaseError> {
        match Plant::from_toml("fuzz.toml", text) {
            Ok(p) => {
                let lti = p.matrices(p.parameters());
                prop_assert!(lti.is_ok());
                let lti = lti.unwrap();
                prop_assert_eq!((lti.p(), lti.q()), (p.p(), p.q()));
                prop_assert_eq!(
                    (p.inputs.len(), p.noise.len()),
                    (p.input_names.len(), p.output_names.len())
                );
                prop_assert_eq!((p.p(), p.q()), (p.input_names.len(), p.output_names.len()));
                for f in &p.faults {
                    if let Some(a) = f.additive {
                        let channels = if a.is_sensor() { p.q() } else { p.p() };
                        prop_assert!(a.channel() < channels);
                    }
                    prop_assert!(p.matrices(&p.parameters_with(Some(f), None)).is_ok());
                }
                let _ = p.require_siso();
                Ok(())
            }
            Err(d) => {
                let lines = text.split('\n').count();
                for e in &d {
                    let Some(l) = &e.location else {
                        return Err(TestCaseError::fail(format!("no location: {e}")));
                    };
                    prop_assert!(l.line >= 1 && l.line <= lines, "{}", e);
                    prop_assert!(!e.to_string().contains('\n'), "one line per diagnostic: {}", e);
                }
                Ok(())
            }
        }
    }

    const MOTOR2: &str = include_str!("../../../examples/dc-motor/motor2.toml");

    proptest! {
        #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

        #[test]
        fn random_edits_of_a_mimo_file_never_panic(edits in proptest::collection::vec(edit(), 1..6), motor in any::<bool>()) {
            let mut text = if motor { MOTOR2.to_string() } else { super::MIMO.to_string() };
            for e in &edits {
                text = apply(&text, e);
            }
            read(&text)?;
        }
    }

    #[test]
    fn the_edit_machinery_changes_the_text() {
        assert_eq!(
            apply(
                "ab",
                &Edit::Insert {
                    at: 0,
                    text: "x".into()
                }
            ),
            "xab"
        );
        assert_eq!(apply("aéb", &Edit::Delete { at: 1, len: 2 }), "ab");
        assert_eq!(apply("a\nb", &Edit::SwapLines { a: 0, b: 1 }), "b\na");
        assert_eq!(apply("a\nb", &Edit::DeleteLine { line: 0 }), "b");
        read(super::MIMO).unwrap();
        read(MOTOR2).unwrap();
    }
}

/// A matrix entry of the generated files, written as `generated::entry` writes it (for D's
/// single-entry form).
fn generated_entry(x: f64, styles: &[u8]) -> String {
    match styles[0] % 3 {
        0 => format!("{x:?}"),
        1 => format!("\"{x:?}*k\""),
        _ => format!("\"two*{x:?}/two\""),
    }
}

/// A TOML array of strings.
fn quoted(names: &[String]) -> String {
    let q: Vec<String> = names.iter().map(|n| format!("{n:?}")).collect();
    format!("[{}]", q.join(", "))
}
