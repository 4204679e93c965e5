//! Plants the simulator and the banks cannot run yet are refused at their entry points with a clear
//! error, never a panic: several inputs or outputs, and the additive kinds without a simulation.

use dyndiag_functional::outlook::outlook;
use dyndiag_functional::scenario::hypotheses;
use dyndiag_plant::{EvalError, Plant};

const MOTOR: &str = include_str!("../../../examples/dc-motor/motor.toml");

fn motor2() -> Plant {
    Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/dc-motor/motor2.toml"
    ))
    .unwrap()
}

#[test]
fn several_inputs_and_outputs_are_refused() {
    let p = motor2();
    let want =
        "has 2 inputs and 2 outputs; simulation and banks of several inputs or outputs are not supported yet";
    for size in [None, Some(0.5)] {
        match hypotheses(&p, size) {
            Err(EvalError::Unsupported(m)) => assert!(m.contains(want) && m.contains("motor2.toml"), "{m}"),
            other => panic!("{other:?}"),
        }
    }
    let e = outlook(&p, &[0.1], &[1.0]).unwrap_err();
    assert!(e.to_string().contains(want), "{e}");
    let e = outlook(&p, &[], &[]).unwrap_err();
    assert!(e.to_string().contains(want), "{e}");
}

#[test]
fn frozen_sensors_and_lost_actuators_are_refused_naming_the_fault() {
    for (additive, kind) in [
        ("additive = { kind = \"sensor-freeze\" }", "sensor-freeze"),
        (
            "additive = { kind = \"actuator-loss\", size = 0.5 }",
            "actuator-loss",
        ),
    ] {
        let text = MOTOR.replacen("additive = { kind = \"sensor-bias\", size = 0.05 }", additive, 1);
        assert_ne!(text, MOTOR);
        let p = Plant::from_toml("motor.toml", &text).unwrap();
        match hypotheses(&p, None) {
            Err(EvalError::Unsupported(m)) => {
                assert!(m.starts_with("motor.toml:"), "{m}");
                assert!(
                    m.contains(&format!(
                        "the additive fault kind \"{kind}\" of fault hypothesis \"tacho-bias\""
                    )),
                    "{m}"
                );
            }
            other => panic!("{other:?}"),
        }
    }
    // the biases still run
    let p = Plant::from_toml("motor.toml", MOTOR).unwrap();
    assert_eq!(hypotheses(&p, None).unwrap().len(), 3);
}
