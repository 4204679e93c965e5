//! A campaign of a plant of several inputs or outputs is refused before any work.

use dyndiag_campaign::{CampaignOptions, plan};
use dyndiag_plant::Plant;

#[test]
fn several_inputs_and_outputs_are_refused_by_the_plan() {
    let mut p = Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/dc-motor/motor2.toml"
    ))
    .unwrap();
    // give it a bank, so that only the inputs and outputs stand in the way
    let motor = Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/dc-motor/motor.toml"
    ))
    .unwrap();
    p.banks = motor.banks.clone();
    let e = plan(&p, &CampaignOptions::default()).unwrap_err();
    assert!(
        e.to_string()
            .contains("has 2 inputs and 2 outputs; simulation and banks of several inputs or outputs are not supported yet"),
        "{e}"
    );
}
