//! Additive faults in the plant file: read, and every misuse named by key and line.

mod common;

use common::{assert_error, edit, plant};
use dyndiag_plant::Additive;

const DEV: &str = "deviations = { Ke = \"+10%\" }";

#[test]
fn additive_faults_are_read() {
    for (text, want) in [
        (
            "additive = { kind = \"sensor-bias\", size = 0.002 }",
            Additive::SensorBias {
                channel: 0,
                size: 0.002,
                ramp: 0.0,
            },
        ),
        (
            "additive = { kind = \"actuator-bias\", size = -0.1, ramp = 2.5 }",
            Additive::ActuatorBias {
                channel: 0,
                size: -0.1,
                ramp: 2.5,
            },
        ),
    ] {
        let p = plant(&edit(DEV, text));
        assert_eq!(p.faults[0].additive, Some(want));
        assert!(p.faults[0].deviations.is_empty());
    }
    assert_eq!(plant(common::EXAMPLE).faults[0].additive, None);
}

#[test]
fn additive_misuse_is_named() {
    assert_error(
        &edit(
            DEV,
            &format!("{DEV}\nadditive = {{ kind = \"sensor-bias\", size = 0.002 }}"),
        ),
        "faults[0].additive",
        "additive = {",
        "give `deviations` (a parametric fault) or `additive` (a bias), not both",
    );
    assert_error(
        &edit(DEV, ""),
        "faults[0].deviations",
        "[[faults]]",
        "missing key `deviations` (or `additive`)",
    );
    assert_error(
        &edit(DEV, "additive = { kind = \"sensor-drift\", size = 0.002 }"),
        "faults[0].additive.kind",
        "additive = {",
        "the known additive fault kinds are \"sensor-bias\", \"actuator-bias\"",
    );
    assert_error(
        &edit(DEV, "additive = { kind = \"sensor-bias\", size = 0 }"),
        "faults[0].additive.size",
        "additive = {",
        "must not be 0",
    );
    assert_error(
        &edit(DEV, "additive = { kind = \"sensor-bias\" }"),
        "faults[0].additive.size",
        "additive = {",
        "missing key `size`",
    );
    assert_error(
        &edit(
            DEV,
            "additive = { kind = \"sensor-bias\", size = 0.1, drift = 2 }",
        ),
        "faults[0].additive.drift",
        "additive = {",
        "unknown key `drift`",
    );
    assert_error(
        &edit(
            DEV,
            "additive = { kind = \"sensor-bias\", size = 0.1, ramp = 60 }",
        ),
        "faults[0].additive.ramp",
        "additive = {",
        "the ramp must lie in [0, duration) = [0, 60) s",
    );
}
