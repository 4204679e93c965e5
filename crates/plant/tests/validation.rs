//! Every validation rule: a bad file is rejected with an error naming the key and the line.

mod common;

use common::{EXAMPLE, assert_error, column_of, edit, edits, errors, line_of, plant};
use dyndiag_plant::Plant;

// ---------------------------------------------------------------------------------------------------------
// Syntax, keys, types

#[test]
fn toml_syntax_error_names_the_line() {
    let text = edit("Kmn = 2.0", "Kmn = = 2.0");
    let d = errors(&text);
    assert!(
        d.iter()
            .all(|e| e.key.is_empty() && e.message.starts_with("TOML syntax")),
        "{d}"
    );
    assert_eq!(
        d.0[0].location.as_ref().unwrap().line,
        line_of(&text, "Kmn = = 2.0")
    );
    assert!(d.0[0].message.starts_with("TOML syntax"));
    assert!(
        d.to_string()
            .starts_with(&format!("test.toml:{}:", line_of(&text, "Kmn = = 2.0")))
    );
}

#[test]
fn duplicate_parameter_is_a_syntax_error_on_its_line() {
    let text = edit("Ke = 0.8\n", "Ke = 0.8\nKe = 0.9\n");
    let d = errors(&text);
    assert_eq!(d.0[0].location.as_ref().unwrap().line, line_of(&text, "Ke = 0.9"));
}

#[test]
fn unknown_top_level_key() {
    let text = edit("[noise]", "[nosie]");
    let d = assert_error(&text, "nosie", "[nosie]", "unknown key `nosie`");
    assert!(d.message.contains("did you mean `noise`?"), "{}", d.message);
    // and the real [noise] is then missing
    assert_error(&text, "noise", "# Gearless", "missing key `noise`");
}

#[test]
fn unknown_keys_everywhere() {
    assert_error(
        &edit("sigma = 5e-5", "sigmaa = 5e-5"),
        "noise.sigmaa",
        "sigmaa",
        "did you mean `sigma`?",
    );
    assert_error(
        &edit(
            "{ amplitude = 0.006, period = 8.0 }",
            "{ amplitude = 0.006, period = 8.0, phse = 1 }",
        ),
        "disturbances[0].harmonics[0].phse",
        "phse",
        "unknown key `phse`",
    );
    assert_error(
        &edit("sample_time = 0.01", "sample_time = 0.01\nsteps = 100"),
        "simulation.steps",
        "steps = 100",
        "unknown key",
    );
    assert_error(
        &edit(
            "[[faults]]\nname = \"Ke\"",
            "[[faults]]\nname = \"Ke\"\nsize = 0.1",
        ),
        "faults[0].size",
        "size = 0.1",
        "unknown key",
    );
    assert_error(
        &edit("lo = [", "low = 1\nlo = ["),
        "initial.low",
        "low = 1",
        "unknown key",
    );
    assert_error(
        &edit("[model]\n", "[model]\nK = 1\n"),
        "model.K",
        "K = 1",
        "the keys here are F, G, H, E",
    );
    assert_error(
        &edit(
            "poles = [-5.0, -20.0, -60.0, -200.0]",
            "poles = [-5.0, -20.0, -60.0, -200.0]\nkind = 1",
        ),
        "observers.kind",
        "kind = 1",
        "unknown key",
    );
    assert_error(
        &edit("name = \"luenberger\"\n", "name = \"luenberger\"\npole = 1\n"),
        "banks[0].pole",
        "pole = 1",
        "did you mean `poles`?",
    );
}

#[test]
fn keys_that_do_not_apply_to_the_kind() {
    assert_error(
        &edit("frequency = 0.1     # Hz", "frequency = 0.1\nstart = 1.0"),
        "input.start",
        "start = 1.0",
        "for kind = \"sine\"",
    );
    assert_error(
        &edit(
            "duty = 0.5, offset = \"random\" }",
            "duty = 0.5, offset = \"random\", at = 3.0 }",
        ),
        "faults[0].switching.at",
        "at = 3.0",
        "for kind = \"periodic\"",
    );
    assert_error(
        &edit(
            "window = 1.0                #",
            "threshold = 3.0\nwindow = 1.0                #",
        ),
        "banks[0].decision.threshold",
        "threshold = 3.0",
        "rule = \"smallest-residual\"",
    );
    assert_error(
        &edit(
            "reinit = \"on-inconsistency\"",
            "reinit = \"on-inconsistency\"\nwindow = 1.0",
        ),
        "banks[1].decision.window",
        "window = 1.0 # a rejected",
        "for an interval bank",
    );
}

#[test]
fn missing_keys() {
    assert_error(
        &edit("k = 3.0             #", "#"),
        "noise.k",
        "[noise]",
        "missing key `k` in noise",
    );
    assert_error(
        &edit("name = \"gravimeter platform tracking system\"\n", ""),
        "name",
        "# Gearless",
        "missing key `name`",
    );
    assert_error(
        &edit("G = [\"0\", \"0\", \"0\", \"Ky/(Tm*Te)\"]\n", ""),
        "model.G",
        "[model]",
        "missing key `G`",
    );
}

#[test]
fn wrong_types() {
    assert_error(
        &edit(
            "states = [\"alpha2\", \"alpha2_dot\", \"beta\", \"beta_dot\"]",
            "states = \"alpha2\"",
        ),
        "states",
        "states = \"alpha2\"",
        "expected an array, found a string",
    );
    assert_error(
        &edit("clip = false", "clip = 0"),
        "noise.clip",
        "clip = 0",
        "expected a boolean",
    );
    assert_error(
        &edit("sigma = 5e-5", "sigma = \"5e-5\""),
        "noise.sigma",
        "sigma = \"5e-5\"",
        "expected a number, found a string",
    );
    assert_error(
        &edit("H = [1, 0, 0, 0]", "H = [1, 0, true, 0]"),
        "model.H[2]",
        "H = [1, 0, true",
        "expected a number or an expression string, found a boolean",
    );
    assert_error(
        &edit("J = 0.2", "J = \"0.2\""),
        "parameters.J",
        "J = \"0.2\"",
        "expected a number",
    );
}

#[test]
fn non_finite_numbers() {
    assert_error(
        &edit("J = 0.2", "J = nan"),
        "parameters.J",
        "J = nan",
        "must be finite",
    );
    assert_error(
        &edit("sigma = 5e-5", "sigma = inf"),
        "noise.sigma",
        "sigma = inf",
        "must be finite",
    );
    assert_error(
        &edit("lo = [-0.005,", "lo = [-inf,"),
        "initial.lo[0]",
        "lo = [-inf",
        "must be finite",
    );
    assert_error(
        &edit("H = [1, 0, 0, 0]", "H = [nan, 0, 0, 0]"),
        "model.H[0]",
        "H = [nan",
        "must be finite",
    );
}

// ---------------------------------------------------------------------------------------------------------
// States and parameters

#[test]
fn states() {
    assert_error(
        &edit(
            "states = [\"alpha2\", \"alpha2_dot\", \"beta\", \"beta_dot\"]",
            "states = []",
        ),
        "states",
        "states = []",
        "at least one state",
    );
    assert_error(
        &edit("\"beta\", \"beta_dot\"]", "\"beta\", \"beta\"]"),
        "states[3]",
        "states = [",
        "duplicate state \"beta\"",
    );
}

#[test]
fn parameter_names() {
    assert_error(
        &edit("Ky = 0.2", "pi = 0.2"),
        "parameters.pi",
        "pi = 0.2",
        "a constant",
    );
    assert_error(
        &edit("Ky = 0.2", "sqrt = 0.2"),
        "parameters.sqrt",
        "sqrt = 0.2",
        "a function",
    );
    assert_error(
        &edit("Ky = 0.2", "\"2x\" = 0.2"),
        "parameters.2x",
        "\"2x\" = 0.2",
        "not a valid name",
    );
}

// ---------------------------------------------------------------------------------------------------------
// The model

#[test]
fn shapes() {
    // F with a missing row
    let text = edit("    [\"0\",      \"0\",          \"0\",          \"1\"],\n", "");
    assert_error(&text, "model.F", "F = [", "has 3 rows, expected 4");
    // a row of F too long
    let text = edit("\"-1/Te\"],", "\"-1/Te\", \"0\"],");
    assert_error(
        &text,
        "model.F[3]",
        "\"-1/Te\", \"0\"]",
        "has 5 entries, expected 4",
    );
    // G and H
    assert_error(
        &edit("G = [\"0\", \"0\", \"0\", ", "G = [\"0\", \"0\", "),
        "model.G",
        "G = [",
        "has 3 entries, expected 4",
    );
    assert_error(
        &edit("H = [1, 0, 0, 0]", "H = [1, 0, 0, 0, 0]"),
        "model.H",
        "H = [",
        "has 5 entries",
    );
    // E: one column per disturbance channel
    let text = edit("    [0, 1],\n", "    [0],\n");
    assert_error(&text, "model.E[2]", "    [0],", "has 1 entries, expected 2");
    let text = edit("    [0, 0],\n]\n\n[input]", "]\n\n[input]");
    assert_error(&text, "model.E", "E = [", "has 3 rows, expected 4");
}

#[test]
fn e_is_required_with_disturbances_and_optional_without() {
    let e = "E = [\n    [1, 0],\n    [0, 0],\n    [0, 1],\n    [0, 0],\n]\n";
    let text = edit(e, "");
    assert_error(&text, "model.E", "[model]", "2 disturbance channels");
    // no disturbances, no E: accepted (m = 0)
    let start = EXAMPLE.find("[[disturbances]]").unwrap();
    let end = EXAMPLE.find("[noise]").unwrap();
    let mut text = EXAMPLE.replace(e, "");
    text = text.replace(&EXAMPLE[start..end], "");
    let p = plant(&text);
    assert_eq!(p.m(), 0);
    let lti = p.matrices(p.parameters()).unwrap();
    assert_eq!(lti.e.shape(), (4, 0));
    // no disturbances but E with columns: rejected
    let text = EXAMPLE.replace(&EXAMPLE[start..end], "");
    assert_error(&text, "model.E[0]", "    [1, 0],", "has 2 entries, expected 0");
}

#[test]
fn expression_errors_point_into_the_string() {
    let text = edit("\"Ke/J\"", "\"Ke/\"");
    let d = assert_error(&text, "model.F[1][3]", "\"Ke/\"", "at column 4");
    // the column in the file is the column inside the string, after the opening quote
    let col = column_of(&text, "\"Ke/\"") + 1 + 3;
    assert_eq!(d.location.unwrap().column, col);

    let text = edit("\"-(Kmp+S)/J\"", "\"-(Kmp+S)/Jj\"");
    let d = assert_error(&text, "model.F[1][1]", "Jj", "unknown name `Jj`");
    assert!(
        d.message
            .contains("the parameters are J, Kmn, Kmp, S, Ke, Tm, Te, Ky"),
        "{}",
        d.message
    );
    assert_eq!(d.location.unwrap().column, column_of(&text, "Jj"));

    let text = edit("\"-1/(Tm*Te)\"", "\"-1/sqrt(Tm, Te)\"");
    let d = assert_error(
        &text,
        "model.F[3][2]",
        "sqrt(Tm",
        "`sqrt` takes 1 argument, 2 given",
    );
    assert_eq!(d.location.unwrap().column, column_of(&text, "sqrt(Tm"));

    assert_error(
        &edit("\"-1/Te\"", "\"-1/Te)\""),
        "model.F[3][3]",
        "\"-1/Te)\"",
        "column 6",
    );
}

#[test]
fn non_finite_entries_at_the_nominal_parameters() {
    let text = edit("J = 0.2", "J = 0.0");
    let d = errors(&text);
    let row = line_of(&text, "[\"-Kmn/J\"");
    for key in ["model.F[1][0]", "model.F[1][1]", "model.F[1][3]"] {
        let e = d
            .for_key(key)
            .unwrap_or_else(|| panic!("no error for {key}:\n{d}"));
        assert_eq!(e.location.as_ref().unwrap().line, row);
        assert!(e.message.contains("at the nominal parameters"), "{}", e.message);
        assert!(e.message.contains("J = 0"), "{}", e.message);
    }
    let e = d.for_key("model.F[1][0]").unwrap();
    assert!(e.message.contains("evaluates to -inf"), "{}", e.message);
    assert_eq!(
        e.location.as_ref().unwrap().column,
        column_of(&text, "\"-Kmn/J\"")
    );
    // sqrt of a negative number
    assert_error(
        &edit("\"Ke/J\"", "\"sqrt(-Ke)/J\""),
        "model.F[1][3]",
        "sqrt(-Ke)",
        "evaluates to NaN",
    );
}

#[test]
fn non_finite_entries_under_a_fault_hypothesis() {
    let text = edit(
        "deviations = { Ke = \"+10%\" }",
        "deviations = { Ke = \"+10%\", Te = \"=0\" }",
    );
    let d = errors(&text);
    let e = d.for_key("model.F[3][3]").unwrap_or_else(|| panic!("{d}"));
    assert_eq!(e.location.as_ref().unwrap().line, line_of(&text, "\"-1/Te\""));
    assert!(
        e.message.contains("under the fault hypothesis \"Ke\""),
        "{}",
        e.message
    );
    assert!(d.for_key("model.G[3]").is_some(), "{d}");
}

// ---------------------------------------------------------------------------------------------------------
// Signals

#[test]
fn input() {
    assert_error(
        &edit("kind = \"sine\"", "kind = \"sinus\""),
        "input.kind",
        "kind = \"sinus\"",
        "the known input kinds are \"constant\", \"sine\", \"square\", \"step\"",
    );
    assert_error(
        &edit("amplitude = 0.5     # V", "amplitude = -0.5"),
        "input.amplitude",
        "amplitude = -0.5",
        "must not be negative",
    );
    assert_error(
        &edit("frequency = 0.1     # Hz", "frequency = 50.0"),
        "input.frequency",
        "frequency = 50.0",
        "Nyquist",
    );
    assert_error(
        &edit("frequency = 0.1     # Hz", "frequency = 0"),
        "input.frequency",
        "frequency = 0",
        "must be positive",
    );
    // the other kinds
    let text = edit(
        "kind = \"sine\"\namplitude = 0.5     # V\nfrequency = 0.1     # Hz",
        "kind = \"step\"\namplitude = -0.5\nstart = 3.0",
    );
    assert_eq!(
        plant(&text).inputs[0],
        dyndiag_plant::InputSignal::Step {
            amplitude: -0.5,
            start: 3.0,
            offset: 0.0
        }
    );
    let text = edit(
        "kind = \"sine\"\namplitude = 0.5     # V\nfrequency = 0.1     # Hz",
        "kind = \"constant\"\nvalue = 0.2",
    );
    assert_eq!(
        plant(&text).inputs[0],
        dyndiag_plant::InputSignal::Constant { value: 0.2 }
    );
    let text = edit(
        "kind = \"sine\"\namplitude = 0.5     # V\nfrequency = 0.1     # Hz",
        "kind = \"constant\"\namplitude = 0.2",
    );
    assert_error(
        &text,
        "input.amplitude",
        "amplitude = 0.2",
        "for kind = \"constant\"",
    );
    assert_error(&text, "input.value", "[input]", "missing key `value`");
}

#[test]
fn harmonics() {
    assert_error(
        &edit(
            "{ amplitude = 0.006, period = 8.0 }",
            "{ amplitude = -0.006, period = 8.0 }",
        ),
        "disturbances[0].harmonics[0].amplitude",
        "amplitude = -0.006",
        "must not be negative",
    );
    assert_error(
        &edit(
            "{ amplitude = 0.003, period = 5.0 }",
            "{ amplitude = 0.003, period = 0.0 }",
        ),
        "disturbances[0].harmonics[1].period",
        "period = 0.0",
        "must be positive",
    );
    assert_error(
        &edit(
            "{ amplitude = 0.003, period = 5.0 }",
            "{ amplitude = 0.003, period = -5.0 }",
        ),
        "disturbances[0].harmonics[1].period",
        "period = -5.0",
        "must be positive",
    );
    assert_error(
        &edit(
            "{ amplitude = 0.003, period = 5.0 }",
            "{ amplitude = 0.003, period = 0.02 }",
        ),
        "disturbances[0].harmonics[1].period",
        "period = 0.02",
        "Nyquist",
    );
    assert_error(
        &edit(
            "{ amplitude = 0.002, period = 11.0 }",
            "{ amplitude = 0.002, period = 11.0, frequency = 0.1 }",
        ),
        "disturbances[1].harmonics[1].frequency",
        "frequency = 0.1 }",
        "not both",
    );
    assert_error(
        &edit("{ amplitude = 0.002, period = 11.0 }", "{ amplitude = 0.002 }"),
        "disturbances[1].harmonics[1].period",
        "{ amplitude = 0.002 }",
        "or `frequency`",
    );
    // frequency and a fixed phase are accepted
    let p = plant(&edit(
        "{ amplitude = 0.002, period = 11.0 }",
        "{ amplitude = 0.002, frequency = 0.25, phase = 0.3 }",
    ));
    let h = &p.disturbances[1].harmonics[1];
    assert_eq!((h.frequency, h.phase), (0.25, dyndiag_plant::Phase::Fixed(0.3)));
    // an empty channel is a zero channel
    let p = plant(&edit(
        "harmonics = [\n    { amplitude = 0.004, period = 6.0 },\n    { amplitude = 0.002, period = 11.0 },\n]",
        "harmonics = []",
    ));
    assert_eq!(p.disturbances[1].bound(), 0.0);
}

#[test]
fn duplicate_disturbance_names() {
    let text = edit("name = \"d2\"", "name = \"d1\"");
    let d = assert_error(
        &text,
        "disturbances[1].name",
        "name = \"d1\"\ndescription = \"heave-induced angular rate of the motor",
        "duplicate disturbance channel \"d1\"",
    );
    assert!(d.message.contains(&format!(
        "first given at line {}",
        line_of(&text, "name = \"d1\"")
    )));
}

#[test]
fn noise() {
    assert_error(
        &edit("sigma = 5e-5", "sigma = -5e-5"),
        "noise.sigma",
        "sigma = -5e-5",
        "must not be negative",
    );
    assert_error(
        &edit("bandwidth = 10.0", "bandwidth = -10.0"),
        "noise.bandwidth",
        "bandwidth = -10.0",
        "must be positive",
    );
    assert_error(
        &edit("k = 3.0 ", "k = -3.0 "),
        "noise.k",
        "k = -3.0",
        "must be positive",
    );
    assert_error(
        &edit("k = 3.0 ", "k = 0 "),
        "noise.k",
        "k = 0",
        "must be positive",
    );
    // sigma = 0 (no noise) is allowed
    assert_eq!(plant(&edit("sigma = 5e-5", "sigma = 0")).noise[0].sigma, 0.0);
}

#[test]
fn initial_box() {
    let text = edit(
        "lo = [-0.005, -0.005, -0.05, -0.05]",
        "lo = [-0.005, 0.006, -0.05, -0.05]",
    );
    assert_error(
        &text,
        "initial.lo[1]",
        "lo = [",
        "lo[1] = 0.006 is greater than hi[1] = 0.005",
    );
    assert_error(
        &edit("hi = [0.005, 0.005, 0.05, 0.05]", "hi = [0.005, 0.005, 0.05]"),
        "initial.hi",
        "hi = [",
        "has 3 entries, expected 4",
    );
    // a degenerate box (lo = hi) is a known initial state: allowed
    plant(&edit(
        "lo = [-0.005, -0.005, -0.05, -0.05]",
        "lo = [0.005, 0.005, 0.05, 0.05]",
    ));
}

#[test]
fn simulation() {
    assert_error(
        &edit("sample_time = 0.01", "sample_time = 0"),
        "simulation.sample_time",
        "sample_time = 0",
        "must be positive",
    );
    assert_error(
        &edit("sample_time = 0.01", "sample_time = -0.01"),
        "simulation.sample_time",
        "sample_time = -0.01",
        "must be positive",
    );
    assert_error(
        &edit("duration = 60.0 ", "duration = 0.01 "),
        "simulation.duration",
        "duration = 0.01",
        "longer than the sample time",
    );
    assert_error(
        &edit("duration = 60.0 ", "duration = 1e9 "),
        "simulation.duration",
        "duration = 1e9",
        "samples",
    );
}

// ---------------------------------------------------------------------------------------------------------
// Faults

#[test]
fn deviations() {
    let d = assert_error(
        &edit(
            "deviations = { Ke = \"+10%\" }",
            "deviations = { Kee = \"+10%\" }",
        ),
        "faults[0].deviations.Kee",
        "Kee",
        "`Kee` is not a parameter",
    );
    assert!(d.message.contains("did you mean `Ke`?"));
    assert_error(
        &edit("deviations = { Ke = \"+10%\" }", "deviations = { Ke = \"10%\" }"),
        "faults[0].deviations.Ke",
        "\"10%\"",
        "must start with `+`, `-` or `=`",
    );
    assert_error(
        &edit(
            "deviations = { Ke = \"+10%\" }",
            "deviations = { Ke = \"+ten%\" }",
        ),
        "faults[0].deviations.Ke",
        "+ten%",
        "cannot read the deviation",
    );
    assert_error(
        &edit("deviations = { Ke = \"+10%\" }", "deviations = { Ke = 0.08 }"),
        "faults[0].deviations.Ke",
        "Ke = 0.08",
        "\"+0.08\" (a change), \"=0.08\" (a value)",
    );
    assert_error(
        &edit("deviations = { Ke = \"+10%\" }", "deviations = { Ke = \"+0%\" }"),
        "faults[0].deviations.Ke",
        "+0%",
        "changes nothing",
    );
    assert_error(
        &edit("deviations = { Ke = \"+10%\" }", "deviations = { Ke = \"=0.8\" }"),
        "faults[0].deviations.Ke",
        "=0.8",
        "changes nothing",
    );
    assert_error(
        &edit("deviations = { Ke = \"+10%\" }", "deviations = {}"),
        "faults[0].deviations",
        "deviations = {}",
        "at least one parameter",
    );
}

#[test]
fn a_fault_that_changes_no_matrix_entry() {
    let text = edits(&[
        ("Ky = 0.2\n", "Ky = 0.2\nUnused = 1.0\n"),
        (
            "deviations = { Ke = \"+10%\" }",
            "deviations = { Unused = \"+10%\" }",
        ),
    ]);
    assert_error(
        &text,
        "faults[0]",
        "[[faults]]",
        "same matrices as the nominal plant",
    );
}

#[test]
fn fault_names() {
    let second = "\n[[faults]]\nname = \"Ke\"\ndeviations = { Ke = \"-10%\" }\nswitching = { kind = \"abrupt\", at = 10.0 }\n";
    let text = edit("\n[simulation]", &format!("{second}\n[simulation]"));
    let d = assert_error(
        &text,
        "faults[1].name",
        "name = \"Ke\"\ndeviations = { Ke = \"-10%\"",
        "duplicate fault hypothesis \"Ke\"",
    );
    assert!(d.message.contains(&format!(
        "first given at line {}",
        line_of(&text, "name = \"Ke\"")
    )));
    assert_error(
        &edit("name = \"Ke\"", "name = \"nominal\""),
        "faults[0].name",
        "name = \"nominal\"",
        "fault-free plant",
    );
}

#[test]
fn switching() {
    let sw = "switching = { kind = \"periodic\", period = 20.0, duty = 0.5, offset = \"random\" }";
    assert_error(
        &edit(sw, "switching = { kind = \"sometimes\" }"),
        "faults[0].switching.kind",
        "sometimes",
        "the known switching kinds are \"abrupt\", \"periodic\"",
    );
    assert_error(
        &edit(
            sw,
            "switching = { kind = \"periodic\", period = 20.0, duty = 1.0, offset = 0 }",
        ),
        "faults[0].switching.duty",
        "duty = 1.0",
        "strictly between 0 and 1",
    );
    assert_error(
        &edit(
            sw,
            "switching = { kind = \"periodic\", period = 0, duty = 0.5, offset = 0 }",
        ),
        "faults[0].switching.period",
        "period = 0,",
        "must be positive",
    );
    assert_error(
        &edit(
            sw,
            "switching = { kind = \"periodic\", period = 20.0, duty = 0.5, offset = 20.0 }",
        ),
        "faults[0].switching.offset",
        "offset = 20.0",
        "[0, period)",
    );
    assert_error(
        &edit(
            sw,
            "switching = { kind = \"periodic\", period = 20.0, duty = 0.5, offset = \"sometime\" }",
        ),
        "faults[0].switching.offset",
        "\"sometime\"",
        "\"random\"",
    );
    assert_error(
        &edit(
            sw,
            "switching = { kind = \"periodic\", period = 0.015, duty = 0.5, offset = 0 }",
        ),
        "faults[0].switching.duty",
        "switching = {",
        "less than the sample time",
    );
    assert_error(
        &edit(sw, "switching = { kind = \"abrupt\", at = 60.0 }"),
        "faults[0].switching.at",
        "at = 60.0",
        "[0, duration)",
    );
    assert_error(
        &edit(sw, "switching = { kind = \"abrupt\" }"),
        "faults[0].switching.at",
        "switching = {",
        "missing key `at`",
    );
    // valid forms
    for ok in [
        "switching = { kind = \"abrupt\", at = 10.0 }",
        "switching = { kind = \"abrupt\", at = \"random\" }",
        "switching = { kind = \"abrupt\", at = 0 }",
        "switching = { kind = \"periodic\", period = 20.0, duty = 0.25, offset = 5.0 }",
    ] {
        plant(&edit(sw, ok));
    }
}

// ---------------------------------------------------------------------------------------------------------
// Observers and banks

#[test]
fn poles() {
    let poles = "poles = [-5.0, -20.0, -60.0, -200.0]";
    assert_error(
        &edit(poles, "poles = [-5.0, -20.0, -60.0]"),
        "observers.poles",
        "poles = [-5.0, -20.0, -60.0]",
        "has 3 entries, expected 4",
    );
    assert_error(
        &edit(poles, "poles = [-5.0, 20.0, -60.0, -200.0]"),
        "observers.poles[1]",
        "poles = [-5.0, 20.0",
        "must be negative",
    );
    assert_error(
        &edit(poles, "poles = [-5.0, 0, -60.0, -200.0]"),
        "observers.poles[1]",
        "poles = [-5.0, 0",
        "must be negative",
    );
    assert_error(
        &edit(poles, "poles = [-5.0, nan, -60.0, -200.0]"),
        "observers.poles[1]",
        "poles = [-5.0, nan",
        "must be finite",
    );
    // repeated poles: fine for a Luenberger bank, not for an interval bank
    let text = edit(poles, "poles = [-5.0, -20.0, -20.0, -200.0]");
    let d = assert_error(
        &text,
        "observers.poles",
        "poles = [-5.0, -20.0, -20.0",
        "must be distinct",
    );
    assert!(d.message.contains("\"interval\""));
    assert_eq!(errors(&text).len(), 1);
    // a bank's own poles override [observers]
    let text = edit(
        "name = \"interval\"\nkind = \"interval\"\n",
        "name = \"interval\"\nkind = \"interval\"\npoles = [-3.0, -30.0, -90.0, -150.0]\n",
    );
    let p = plant(&text);
    assert_eq!(p.banks[1].poles, [-3.0, -30.0, -90.0, -150.0]);
    assert_eq!(p.banks[0].poles, [-5.0, -20.0, -60.0, -200.0]);
    let text = edit(
        "name = \"interval\"\nkind = \"interval\"\n",
        "name = \"interval\"\nkind = \"interval\"\npoles = [-3.0, -3.0, -90.0, -150.0]\n",
    );
    assert_error(&text, "banks[1].poles", "poles = [-3.0, -3.0", "must be distinct");
    // no poles anywhere
    let start = EXAMPLE.find("[observers]").unwrap();
    let end = EXAMPLE.find("[[banks]]").unwrap();
    let text = EXAMPLE.replace(&EXAMPLE[start..end], "");
    let d = assert_error(
        &text,
        "banks[0].poles",
        "[[banks]]\nname = \"luenberger\"",
        "no observer poles",
    );
    assert!(d.message.contains("[observers]"));
}

#[test]
fn bank_kinds_and_names() {
    let d = assert_error(
        &edit("kind = \"interval\"", "kind = \"particle\""),
        "banks[1].kind",
        "kind = \"particle\"",
        "unknown bank kind \"particle\"; the known bank kinds are \"luenberger\", \"interval\", \"tang-interval\", \"kalman\"",
    );
    assert!(!d.message.contains("did you mean"));
    assert_error(
        &edit("name = \"interval\"", "name = \"luenberger\""),
        "banks[1].name",
        "name = \"luenberger\"\nkind = \"interval\"",
        "duplicate bank \"luenberger\"",
    );
}

#[test]
fn decisions() {
    assert_error(
        &edit("rule = \"smallest-residual\"", "rule = \"largest-residual\""),
        "banks[0].decision.rule",
        "largest-residual",
        "the known luenberger rules are \"smallest-residual\", \"threshold\"",
    );
    assert_error(
        &edit("rule = \"unique-consistent\"", "rule = \"majority\""),
        "banks[1].decision.rule",
        "majority",
        "the known interval rules are \"unique-consistent\"",
    );
    assert_error(
        &edit("undetermined = \"error\"", "undetermined = \"wrong\""),
        "banks[1].decision.undetermined",
        "\"wrong\"",
        "\"error\", \"skip\"",
    );
    assert_error(
        &edit("reinit = \"on-inconsistency\"", "reinit = \"always\""),
        "banks[1].decision.reinit",
        "\"always\"",
        "\"on-inconsistency\", \"from-consistent\", \"never\"",
    );
    assert_error(
        &edit("reinit = \"on-inconsistency\" #", "#"),
        "banks[1].decision.reinit",
        "[banks.decision]\nrule = \"unique-consistent\"",
        "missing key `reinit`",
    );
    // the threshold rule needs its threshold and its undetermined setting
    let text = edit("rule = \"smallest-residual\"", "rule = \"threshold\"");
    assert_error(
        &text,
        "banks[0].decision.threshold",
        "[banks.decision]\nrule = \"threshold\"",
        "missing key `threshold`",
    );
    assert_error(
        &text,
        "banks[0].decision.undetermined",
        "[banks.decision]\nrule = \"threshold\"",
        "missing key",
    );
    let text = edit(
        "rule = \"smallest-residual\"",
        "rule = \"threshold\"\nthreshold = 3.0\nundetermined = \"skip\"",
    );
    match &plant(&text).banks[0].decision {
        dyndiag_plant::Decision::Luenberger(d) => assert_eq!(
            d.rule,
            dyndiag_plant::LuenbergerRule::Threshold {
                threshold: 3.0,
                undetermined: dyndiag_plant::Undetermined::Skip
            }
        ),
        other => panic!("{other:?}"),
    }
    let text = edit(
        "rule = \"smallest-residual\"",
        "rule = \"threshold\"\nthreshold = -3.0\nundetermined = \"skip\"",
    );
    assert_error(
        &text,
        "banks[0].decision.threshold",
        "threshold = -3.0",
        "must be positive",
    );
    // times
    assert_error(
        &edit("window = 1.0 ", "window = 0.001 "),
        "banks[0].decision.window",
        "window = 0.001",
        "[sample time, duration]",
    );
    assert_error(
        &edit("guard = 2.0                 # s: no", "guard = 60.0 # s: no"),
        "banks[0].decision.guard",
        "guard = 60.0",
        "[0, duration)",
    );
    assert_error(
        &edit("guard = 2.0                 # s: as", "guard = -1 # s: as"),
        "banks[1].decision.guard",
        "guard = -1",
        "[0, duration)",
    );
    assert_error(
        &edit("decide_every = 0.1          # s\n", "decide_every = 0.001\n"),
        "banks[1].decision.decide_every",
        "decide_every = 0.001",
        "[sample time, duration]",
    );
}

// ---------------------------------------------------------------------------------------------------------
// All at once, in file order; files

#[test]
fn every_problem_is_reported_at_once_in_file_order() {
    let text = edits(&[
        ("J = 0.2", "J = nan"),
        ("\"Ke/J\"", "\"Ke/\""),
        ("sigma = 5e-5", "sigma = -5e-5"),
        ("deviations = { Ke = \"+10%\" }", "deviations = { Kx = \"+10%\" }"),
        ("kind = \"interval\"", "kind = \"particle\""),
        ("[noise]", "[noise]\nsigmaa = 1"),
    ]);
    let d = errors(&text);
    for key in [
        "parameters.J",
        "model.F[1][3]",
        "noise.sigma",
        "noise.sigmaa",
        "faults[0].deviations.Kx",
        "banks[1].kind",
    ] {
        assert!(d.for_key(key).is_some(), "no error for {key}:\n{d}");
    }
    let lines: Vec<usize> = d.iter().map(|e| e.location.as_ref().unwrap().line).collect();
    assert!(
        lines.windows(2).all(|w| w[0] <= w[1]),
        "not in file order: {lines:?}"
    );
    // the display is one line per problem, compiler style
    for (line, e) in d.to_string().lines().zip(d.iter()) {
        let l = e.location.as_ref().unwrap();
        assert_eq!(
            line,
            format!(
                "test.toml:{}:{}: error: {}: {}",
                l.line, l.column, e.key, e.message
            )
        );
    }
}

#[test]
fn load_names_the_file() {
    let dir = std::env::temp_dir().join(format!("dyndiag-plant-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let missing = dir.join("missing.toml");
    let d = Plant::load(&missing).unwrap_err();
    assert!(d.0[0].location.is_none());
    assert!(d.to_string().contains("missing.toml"), "{d}");

    let bad = dir.join("latin1.toml");
    let mut bytes = b"name = \"x\"\n# caf".to_vec();
    bytes.push(0xE9);
    std::fs::write(&bad, &bytes).unwrap();
    let d = Plant::load(&bad).unwrap_err();
    let loc = d.0[0].location.as_ref().unwrap();
    assert_eq!((loc.line, loc.column), (2, 6));
    assert!(loc.file.ends_with("latin1.toml"));
    assert!(d.0[0].message.contains("UTF-8"));

    let good = dir.join("gravimeter.toml");
    std::fs::write(&good, EXAMPLE).unwrap();
    let text = edit("sigma = 5e-5", "sigma = -1");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, &text).unwrap();
    assert!(Plant::load(&good).is_ok());
    let d = Plant::load(&bad).unwrap_err();
    assert!(
        d.to_string()
            .starts_with(&format!("{}:{}:", bad.display(), line_of(&text, "sigma = -1")))
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn equivalent_toml_forms_are_accepted() {
    // harmonics as [[disturbances.harmonics]] tables, switching as a [faults.switching] table, a deviation
    // as a dotted key
    let text = edits(&[
        (
            "harmonics = [\n    { amplitude = 0.004, period = 6.0 },\n    { amplitude = 0.002, period = 11.0 },\n]\n",
            "[[disturbances.harmonics]]\namplitude = 0.004\nperiod = 6.0\n[[disturbances.harmonics]]\namplitude = 0.002\nperiod = 11.0\n",
        ),
        ("deviations = { Ke = \"+10%\" }", "deviations.Ke = \"+10%\""),
        (
            "switching = { kind = \"periodic\", period = 20.0, duty = 0.5, offset = \"random\" }\n",
            "[faults.switching]\nkind = \"periodic\"\nperiod = 20.0\nduty = 0.5\noffset = \"random\"\n",
        ),
    ]);
    assert_eq!(plant(&text), plant(EXAMPLE));
}

#[test]
fn one_mistake_gives_one_error() {
    // a bad parameter value does not make the expressions that use it "unknown names"
    let d = errors(&edit("J = 0.2", "J = \"0.2\""));
    assert_eq!(d.len(), 1, "{d}");
    let d = errors(&edit("Ke = 0.8", "Ke = nan"));
    assert_eq!(d.len(), 1, "{d}");
    // bad state names do not hide the shape checks
    let text = edits(&[
        ("\"beta\", \"beta_dot\"]", "\"beta\", \"beta\"]"),
        ("H = [1, 0, 0, 0]", "H = [1, 0, 0]"),
    ]);
    let d = errors(&text);
    assert!(
        d.for_key("states[3]").is_some() && d.for_key("model.H").is_some(),
        "{d}"
    );
    // an expression error is reported once, not again at evaluation
    let d = errors(&edit("\"Ke/J\"", "\"Ke/\""));
    assert_eq!(d.len(), 1, "{d}");
}

#[test]
fn bad_default_poles_are_reported_once() {
    let d = errors(&edit(
        "poles = [-5.0, -20.0, -60.0, -200.0]",
        "poles = [-5.0, -20.0, -60.0]",
    ));
    assert_eq!(d.len(), 1, "{d}");
}

#[test]
fn kalman_banks() {
    // The example's Kalman banks read as written.
    let p = plant(EXAMPLE);
    let k: Vec<_> = p
        .banks
        .iter()
        .filter(|b| b.kind() == dyndiag_plant::BankKind::Kalman)
        .collect();
    assert_eq!(k.len(), 3);
    assert!(
        p.banks
            .iter()
            .any(|b| b.kind() == dyndiag_plant::BankKind::TangInterval)
    );
    assert!(k.iter().all(|b| b.poles.is_empty()));
    match &k[0].decision {
        dyndiag_plant::Decision::Kalman(d) => {
            assert_eq!(
                d.disturbance,
                dyndiag_plant::KalmanDisturbance::Harmonics { drift: 1e-3 }
            );
            assert!(matches!(
                d.rule,
                dyndiag_plant::KalmanRule::Tracks {
                    penalty: dyndiag_plant::Tunable::Tune,
                    tracks: 16,
                    ..
                }
            ));
        }
        other => panic!("{other:?}"),
    }
    // Keys of another rule or model, bad values, bad "tune" spellings: errors on their line.
    assert_error(
        &edit(
            "penalty = \"tune\"            #",
            "threshold = 3.0\npenalty = \"tune\" #",
        ),
        "banks[2].decision.threshold",
        "threshold = 3.0",
        "for this kalman bank",
    );
    assert_error(
        &edit("penalty = \"tune\"            #", "penalty = \"tuned\" #"),
        "banks[2].decision.penalty",
        "penalty = \"tuned\"",
        "expected a number or \"tune\"",
    );
    assert_error(
        &edit("penalty = \"tune\"            #", "penalty = -1 #"),
        "banks[2].decision.penalty",
        "penalty = -1",
        "must be positive",
    );
    assert_error(
        &edit("band = [4.0, 20.0]          #", "band = [20.0, 4.0] #"),
        "banks[3].decision.band",
        "band = [20.0, 4.0]",
        "shortest < longest",
    );
    assert_error(
        &edit("rule = \"posterior\"", "rule = \"bayes\""),
        "banks[4].decision.rule",
        "rule = \"bayes\"",
        "tracks",
    );
    assert_error(
        &edit("tracks = 16                 #", "tracks = 2.5 #"),
        "banks[2].decision.tracks",
        "tracks = 2.5",
        "whole number",
    );
}
