//! A campaign's cells as the points of its drawings: the paper's Figure 3
//! ([`dyndiag_draw::figure3_svg`]) and the comparison of every bank ([`dyndiag_draw::banks_svg`]).
//! The statistics know nothing of drawing, and the drawings nothing of campaigns; this is where the
//! two meet, for the report and for `dyndiag evaluate`.

use dyndiag_campaign::Results;
use dyndiag_draw::figure::Point;

/// The points of a campaign's results, one per bank and cell, in the order of the cells.
pub fn points(r: &Results) -> Vec<Point> {
    r.cells
        .iter()
        .map(|c| Point {
            bank: c.bank.clone(),
            kind: c.kind.clone(),
            fault: c.fault,
            disturbance: c.disturbance,
            p_error: c.p_error,
            ci95: (c.ci95[0], c.ci95[1]),
        })
        .collect()
}

/// The points of the paper's Figure 3: those of the banks of the paper's kinds, or of every bank
/// when there is none of those kinds ([`dyndiag_draw::paper_points`]).
pub fn paper_points(r: &Results) -> Vec<Point> {
    dyndiag_draw::paper_points(&points(r))
}
