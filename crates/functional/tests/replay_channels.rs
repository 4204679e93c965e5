//! Logs of several inputs and outputs: a simulated run written with a column per channel reads back
//! to the same trajectory, bit for bit, and the banks decide on it as on the run; columns in another
//! order are read by name; a log of the wrong number of channels is refused as a whole.

mod family;

use dyndiag_functional::bank::{design, run_bank};
use dyndiag_functional::replay::{LogColumns, input_columns, output_columns, read_log};
use dyndiag_functional::rng::Rng;
use dyndiag_functional::scenario::{RunSettings, Simulator, Trajectory, hypotheses};
use dyndiag_plant::Plant;

/// `t`, the channels in the order of `order` (an index per input, then per output, into the
/// channel columns) and `truth`, as CSV.
fn csv(traj: &Trajectory, names: &[String], order: &[usize], hyps: &[String]) -> String {
    let (p, q) = (traj.inputs, traj.outputs);
    let mut out = String::from("t");
    for &c in order {
        out.push(',');
        out.push_str(&names[c]);
    }
    out.push_str(",truth\n");
    for k in 0..traj.t.len() {
        let values: Vec<f64> = traj.u_at(k).iter().chain(traj.y_at(k)).copied().collect();
        out.push_str(&format!("{}", traj.t[k]));
        for &c in order {
            out.push_str(&format!(",{}", values[c]));
        }
        out.push_str(&format!(",{}\n", hyps[traj.truth[k]]));
    }
    assert_eq!(names.len(), p + q);
    out
}

#[test]
fn a_run_of_several_channels_reads_back_bit_for_bit_and_decides_the_same() {
    let mut g = family::Gen::new(3);
    let motor2 = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/dc-motor/motor2.toml"
    ))
    .unwrap();
    let mut plants = vec![Plant::from_toml("motor2.toml", &motor2).unwrap()];
    for _ in 0..4 {
        let s = family::Shape::draw(&mut g);
        plants.push(Plant::from_toml("family.toml", &family::plant_toml(&mut g, &s)).unwrap());
    }
    for (trial, plant) in plants.iter().enumerate() {
        let hyps = hypotheses(plant, None).unwrap();
        let hyp_names: Vec<String> = hyps.iter().map(|h| h.name.clone()).collect();
        let traj = Simulator::new(plant, hyps.clone()).run(
            plant,
            &RunSettings {
                fault: Some(trial % plant.faults.len()),
                disturbance_scale: 0.5,
                keep_states: false,
            },
            &mut Rng::new(trial as u64),
        );
        let names: Vec<String> = input_columns(plant)
            .into_iter()
            .chain(output_columns(plant))
            .map(str::to_string)
            .collect();
        assert_eq!(names[..plant.p()], plant.input_names[..]);
        let (p, q) = (plant.p(), plant.q());
        // the channels in the plant's order, then reversed: read by name either way
        let forward: Vec<usize> = (0..p + q).collect();
        let backward: Vec<usize> = (0..p + q).rev().collect();
        for order in [forward, backward] {
            let text = csv(&traj, &names, &order, &hyp_names);
            let log = read_log(plant, &hyps, &text, LogColumns::of(plant), 0.5).unwrap();
            assert!(log.truth_known);
            assert_eq!((log.traj.inputs, log.traj.outputs), (p, q));
            assert_eq!(log.traj.u, traj.u, "trial {trial}");
            assert_eq!(log.traj.y, traj.y, "trial {trial}");
            assert_eq!(log.traj.truth, traj.truth);
            for bank in &plant.banks {
                let d = design(plant, bank, &hyps, 0.5).unwrap();
                let (a, b) = (
                    run_bank(plant, &d, &traj, false),
                    run_bank(plant, &d, &log.traj, false),
                );
                assert_eq!(a.decisions, b.decisions, "trial {trial}, bank {}", bank.name);
            }
        }
        // one input column too few, and an output missing from the header
        let text = csv(&traj, &names, &(0..p + q).collect::<Vec<_>>(), &hyp_names);
        let mut short = LogColumns::of(plant);
        short.inputs.pop();
        let e = read_log(plant, &hyps, &text, short, 1.0).unwrap_err();
        assert_eq!(e.line, 0);
        assert!(
            e.message
                .contains(&format!("input column{} (", if p == 2 { "" } else { "s" }))
                && e.message.contains(&format!("for a plant of {p} input")),
            "{}",
            e.message
        );
        let mut other = LogColumns::of(plant);
        other.outputs[q - 1] = "missing";
        let e = read_log(plant, &hyps, &text, other, 1.0).unwrap_err();
        assert_eq!(e.line, 1);
        assert!(e.message.contains("no column `missing`"), "{}", e.message);
    }
    // one input and one output: `u`, `y` whatever the channels are named
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/dc-motor/motor.toml"
    ))
    .unwrap()
    .replacen(
        "\n[parameters]",
        "\ninputs = [\"voltage\"]\noutputs = [\"speed\"]\n[parameters]",
        1,
    );
    let motor = Plant::from_toml("motor.toml", &text).unwrap();
    assert_eq!(motor.input_names, ["voltage"]);
    assert_eq!(
        (input_columns(&motor), output_columns(&motor)),
        (vec!["u"], vec!["y"])
    );
    let d = LogColumns::default();
    assert_eq!((d.inputs, d.outputs), (vec!["u"], vec!["y"]));
}
