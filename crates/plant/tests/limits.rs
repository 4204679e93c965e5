//! The size limits of a plant file (samples, states, harmonics), refused when the file is read with the
//! key and line at fault; durations given elsewhere checked the same way; fault sizes the deviations do
//! not allow; where banks and deviations are written, for errors found after reading.

mod common;

use common::{EXAMPLE, assert_error, column_of, edit, line_of, plant};
use dyndiag_plant::Simulation;
use dyndiag_plant::limits::{MAX_HARMONICS, MAX_SAMPLES, MAX_STATES};
use proptest::prelude::*;

#[test]
fn the_sample_limit_is_checked_with_the_duration_s_key_and_line() {
    // 0.01 s: MAX_SAMPLES samples is a duration of (MAX_SAMPLES − 1) · 0.01 s.
    let at_limit = format!("duration = {} ", (MAX_SAMPLES - 1) as f64 * 0.01);
    let p = plant(&edit("duration = 60.0 ", &at_limit));
    assert_eq!(p.simulation.samples(), MAX_SAMPLES);
    let over = format!("duration = {} ", MAX_SAMPLES as f64 * 0.01);
    let d = assert_error(
        &edit("duration = 60.0 ", &over),
        "simulation.duration",
        over.trim(),
        "more than the limit of 10000000",
    );
    assert!(d.message.contains("at most 99999.99 s"), "{}", d.message);
    // The documented maximum of old (10⁸ samples) is refused, not attempted.
    assert_error(
        &edit("duration = 60.0 ", "duration = 999999.0 "),
        "simulation.duration",
        "duration = 999999.0",
        "99999901 samples",
    );
}

#[test]
fn durations_from_elsewhere_are_checked_like_the_file_s() {
    let sim = plant(EXAMPLE).simulation;
    assert_eq!(sim.with_duration(120.0).unwrap().samples(), 12001);
    for bad in [1e12, 1e300, f64::INFINITY, f64::NAN, 0.0, 0.01, -5.0] {
        let e = sim.with_duration(bad).unwrap_err();
        assert!(!e.is_empty(), "{bad}");
    }
    assert!(sim.with_duration(1e12).unwrap_err().contains("1.000e14 samples"));
    assert!(Simulation::check_samples(99_999.99, 0.01).is_ok());
    assert!(Simulation::check_samples(100_000.0, 0.01).is_err());
}

#[test]
fn more_states_than_the_limit_are_refused_at_states() {
    let names: Vec<String> = (0..=MAX_STATES).map(|i| format!("\"s{i}\"")).collect();
    let text = edit(
        "states = [\"alpha2\", \"alpha2_dot\", \"beta\", \"beta_dot\"]",
        &format!("states = [{}]", names.join(", ")),
    );
    assert_error(
        &text,
        "states",
        "states = [\"s0\"",
        "65 states, more than the limit of 64",
    );
}

/// The example with channel d1 holding `k` harmonics.
fn with_harmonics(k: usize) -> String {
    let hs: Vec<String> = (0..k)
        .map(|i| {
            format!(
                "    {{ amplitude = 0.0001, period = {} }},",
                4.0 + i as f64 * 0.01
            )
        })
        .collect();
    edit(
        "    { amplitude = 0.006, period = 8.0 },\n    { amplitude = 0.003, period = 5.0 },\n    { amplitude = 0.002, period = 14.0 },\n",
        &format!("{}\n", hs.join("\n")),
    )
}

#[test]
fn the_harmonics_limit_counts_every_channel() {
    // d2 has 2 harmonics: MAX_HARMONICS − 2 in d1 reach the limit exactly.
    let p = plant(&with_harmonics(MAX_HARMONICS - 2));
    assert_eq!(
        p.disturbances.iter().map(|d| d.harmonics.len()).sum::<usize>(),
        MAX_HARMONICS
    );
    let text = with_harmonics(MAX_HARMONICS - 1);
    // The first harmonic past the limit is d2's second.
    let d = assert_error(
        &text,
        "disturbances[1].harmonics[1]",
        "{ amplitude = 0.002, period = 11.0 }",
        "257 harmonics in all, more than the limit of 256",
    );
    assert_eq!(
        d.location.unwrap().column,
        column_of(&text, "{ amplitude = 0.002, period = 11.0 }")
    );
    // 10⁴ harmonics: one error, at the first one past the limit.
    let text = with_harmonics(10_000);
    let diags = common::errors(&text);
    assert_eq!(diags.len(), 1, "{diags}");
    assert_eq!(
        diags.0[0].key,
        format!("disturbances[0].harmonics[{MAX_HARMONICS}]")
    );
}

#[test]
fn fault_sizes_that_remove_a_parameter_are_refused_naming_the_deviation() {
    let text = edit("deviations = { Ke = \"+10%\" }", "deviations = { Ke = \"-10%\" }");
    let p = plant(&text);
    assert!(p.check_fault_size(0.5).is_ok());
    assert!(p.check_fault_size(0.999).is_ok());
    for size in [1.0, 1.5, 10.0] {
        let e = p.check_fault_size(size).unwrap_err();
        assert_eq!(e.at.key, "faults[0].deviations.Ke");
        let at = e.at.location.as_ref().unwrap();
        assert_eq!(at.line, line_of(&text, "deviations = { Ke = \"-10%\" }"));
        assert_eq!(at.column, column_of(&text, "Ke = \"-10%\""));
        let msg = e.to_string();
        assert!(
            msg.contains("\"-10%\" of Ke") && msg.contains("test.toml:"),
            "{msg}"
        );
    }
    assert!(
        p.check_fault_size(1.0)
            .unwrap_err()
            .to_string()
            .contains("Ke = 0")
    );
    // Positive and absolute deviations allow any size.
    let p = plant(EXAMPLE);
    assert!(p.check_fault_size(10.0).is_ok());
    let p = plant(&edit(
        "deviations = { Ke = \"+10%\" }",
        "deviations = { Ke = \"-0.1\" }",
    ));
    assert!(p.check_fault_size(10.0).is_ok());
}

#[test]
fn banks_and_the_duration_know_where_they_are_written() {
    let p = plant(EXAMPLE);
    assert_eq!(p.file(), "test.toml");
    let at = p.bank_named_at("interval");
    assert_eq!(at.key, "banks[1]");
    assert_eq!(
        at.location.as_ref().unwrap().line,
        line_of(EXAMPLE, "name = \"interval\"")
    );
    assert!(
        at.error("x")
            .starts_with(&format!("test.toml:{}:", line_of(EXAMPLE, "name = \"interval\"")))
    );
    assert_eq!(p.bank_named_at("none").key, "banks");
    assert_eq!(
        p.duration_at().location.unwrap().line,
        line_of(EXAMPLE, "duration = 60.0")
    );
    assert_eq!(p.fault_at(0).key, "faults[0]");
    // Locations take no part in comparisons.
    let moved = format!("\n\n{EXAMPLE}");
    assert_eq!(plant(&moved), p);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// The reader accepts a duration exactly when it is longer than the sample time and gives at
    /// most MAX_SAMPLES samples, and then agrees with `with_duration`; neither ever panics.
    #[test]
    fn the_reader_and_with_duration_agree(exp_d in -3.0f64..14.0, exp_h in -4.0f64..0.0) {
        let (duration, h) = (10f64.powf(exp_d), 10f64.powf(exp_h));
        let text = edit("sample_time = 0.01", &format!("sample_time = {h:e}"))
            .replacen("duration = 60.0 ", &format!("duration = {duration:e} "), 1);
        let read = dyndiag_plant::Plant::from_toml("p.toml", &text);
        let expected = duration > h && Simulation::samples_of(duration, h) <= MAX_SAMPLES as f64;
        let duration_errors = match &read {
            Ok(_) => false,
            Err(d) => d.iter().any(|e| e.key == "simulation.duration"),
        };
        prop_assert_eq!(!duration_errors, expected, "{:?}", read.as_ref().err().map(|d| d.to_string()));
        let grid = Simulation { sample_time: h, duration: 2.0 * h };
        prop_assert_eq!(grid.with_duration(duration).is_ok(), expected);
        if let Ok(p) = read {
            prop_assert!(p.simulation.samples() <= MAX_SAMPLES);
        }
    }
}
