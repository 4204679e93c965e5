//! Monte Carlo evaluation campaigns of observer banks (the paper's Figure 3).

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod campaign;
pub mod compare;
pub mod figure;
pub mod run_plot;
mod svg;

pub use campaign::{
    CampaignError, CampaignOptions, Cell, MAX_RUNS, MAX_WORKERS, MemoryEstimate, Plan, Results,
    check_designs, evaluate, plan, to_csv, wilson,
};
pub use run_plot::{PlotBank, RunPlot, run_svg};
