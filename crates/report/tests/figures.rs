//! The cells of a campaign as the points of its drawings.

use dyndiag_campaign::{CampaignOptions, evaluate};
use dyndiag_plant::Plant;
use dyndiag_report::figures::{paper_points, points};

#[test]
fn every_cell_is_a_point_and_figure_3_holds_the_papers_kinds() {
    let mut p = Plant::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/auv/gravimeter.toml"
    ))
    .unwrap();
    p.simulation.duration = 6.0;
    let opts = CampaignOptions {
        runs: 2,
        seed: 5,
        threads: 2,
        faults: vec![0.5, 1.0],
        disturbances: vec![0.1, 1.0],
        fault_free_runs: 1,
        tuning_runs: 0,
    };
    let r = evaluate(&p, &opts, &|_, _| {}).unwrap();
    let all = points(&r);
    assert_eq!(all.len(), r.cells.len());
    for (pt, c) in all.iter().zip(&r.cells) {
        assert_eq!((&pt.bank, &pt.kind), (&c.bank, &c.kind));
        assert_eq!(
            (pt.fault, pt.disturbance, pt.p_error),
            (c.fault, c.disturbance, c.p_error)
        );
        assert_eq!(pt.ci95, (c.ci95[0], c.ci95[1]));
    }
    // The paper's figure holds the paper's kinds of bank; without any of them, every bank.
    let paper = paper_points(&r);
    assert_eq!(paper.len(), 2 * r.grid().len());
    assert!(
        paper
            .iter()
            .all(|p| p.kind == "luenberger" || p.kind == "interval")
    );
    let mut only = r.clone();
    only.cells.retain(|c| c.kind == "kalman");
    assert!(!only.cells.is_empty());
    assert_eq!(paper_points(&only).len(), only.cells.len());
}
