//! A bias of an input that does not feed the outputs directly, on a plant whose feed-through D is not
//! zero elsewhere: the bank's observer of that hypothesis takes the bias on its input and nothing on
//! any measurement, so that on data of that hypothesis alone (no noise, no disturbance, a known
//! initial state) its residual vanishes.

use dyndiag_functional::bank::{design, run_bank};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, hypotheses};
use dyndiag_plant::Plant;

#[test]
fn a_bias_of_an_input_without_feed_through_adds_nothing_to_the_measurements() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/dc-motor/motor2.toml"
    ))
    .unwrap()
    // the voltage feeds the current sensor directly; the load feeds no output directly
    .replace(
        "# D left out: no feed-through (a 2 x 2 zero matrix).",
        "D = [[0.5, 0], [0, 0]]",
    )
    .replace(
        "channel = \"voltage\", size = 1.0, ramp = 2.0",
        "channel = \"load\", size = 0.01",
    )
    .replace(
        "switching = { kind = \"abrupt\", at = \"random\" }",
        "switching = { kind = \"abrupt\", at = 0.0 }",
    )
    .replace("sigma = 0.01 ", "sigma = 0.0 ")
    .replace("sigma = 0.005 ", "sigma = 0.0 ")
    .replace("lo = [-0.1, -0.1]", "lo = [0, 0]")
    .replace("hi = [0.1, 0.1]", "hi = [0, 0]");
    let plant = Plant::from_toml("motor2-d.toml", &text).unwrap();
    let hyps = hypotheses(&plant, None).unwrap();
    let i = hyps.iter().position(|h| h.name == "driver-offset").unwrap();
    let traj = Simulator::new(&plant, hyps.clone()).run(
        &plant,
        &RunSettings {
            fault: Some(i - 1),
            disturbance_scale: 0.0,
            keep_states: false,
        },
        &mut Rng::new(1),
    );
    assert!(traj.truth.iter().all(|&t| t == i));
    // the observer banks (a Kalman bank needs noise, which this noise-free run has none of)
    for bank in plant.banks.iter().filter(|b| b.kind().as_str() != "kalman") {
        let d = design(&plant, bank, &hyps, 0.0).unwrap();
        let o = d.offsets[i];
        assert_eq!(
            (o.input, o.input_channel, o.output),
            (0.01, 1, 0.0),
            "{}",
            bank.name
        );
    }
    let bank = plant
        .banks
        .iter()
        .find(|b| b.name == "two-sensor-residual")
        .unwrap();
    let d = design(&plant, bank, &hyps, 0.0).unwrap();
    let tr = run_bank(&plant, &d, &traj, true).trace.unwrap();
    let q = plant.q();
    let worst = tr
        .residuals
        .iter()
        .flat_map(|r| &r[i * q..(i + 1) * q])
        .fold(0.0f64, |m, r| m.max(r.abs()));
    assert!(worst < 1e-9, "the true hypothesis's residual reaches {worst}");
}
