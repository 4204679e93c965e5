//! A campaign of a plant of several inputs and outputs (the DC motor with current and speed
//! sensors, `examples/dc-motor/motor2.toml`): every bank, cell and fault hypothesis counted, the
//! same results whatever the block size and thread count, and each sensor's noise bound in the
//! protocol.

use dyndiag_campaign::{CampaignOptions, evaluate_in_blocks};
use dyndiag_plant::Plant;

fn motor2() -> Plant {
    Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/dc-motor/motor2.toml"
    ))
    .unwrap()
}

#[test]
fn a_two_sensor_campaign_counts_every_decision_and_does_not_depend_on_blocks_or_threads() {
    let mut p = motor2();
    p.simulation.duration = 4.0;
    let opts = CampaignOptions {
        runs: 6,
        seed: 3,
        threads: 1,
        faults: vec![0.5, 1.0],
        disturbances: vec![1.0],
        ..CampaignOptions::default()
    };
    let a = evaluate_in_blocks(&p, &opts, 1, &|_, _| {}).unwrap();
    let b = evaluate_in_blocks(
        &p,
        &CampaignOptions {
            threads: 2,
            ..opts.clone()
        },
        4,
        &|_, _| {},
    )
    .unwrap();
    assert_eq!(a.cells.len(), 2 * p.banks.len());
    for (x, y) in a.cells.iter().zip(&b.cells) {
        assert_eq!(
            (x.decisions, x.errors, x.undetermined),
            (y.decisions, y.errors, y.undetermined)
        );
        assert!(x.decisions > 0, "{}: no decisions", x.bank);
    }
    assert_eq!(a.protocol.noise_bounds, vec![0.03, 0.015]);
    // the Luenberger bank on both sensors decides mostly right at the larger size
    let lu = a
        .cells
        .iter()
        .find(|c| c.bank == "two-sensor-residual" && c.fault == 1.0)
        .unwrap();
    assert!(
        (lu.errors as f64) < 0.4 * lu.decisions as f64,
        "{} of {}",
        lu.errors,
        lu.decisions
    );
}
