//! Monte Carlo evaluation campaigns of observer banks (the paper's Figure 3).

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod campaign;
pub mod compare;
pub mod figure;
pub mod run_plot;
mod svg;

pub use campaign::{
    CampaignError, CampaignOptions, Cell, FAULT_SALT, MAX_RUNS, MAX_WORKERS, MemoryEstimate, PerFault, Plan,
    RUN_BLOCK, Results, check_designs, evaluate, evaluate_in_blocks, fault_stream, plan, to_csv, wilson,
};
pub use run_plot::{PlotBank, RunPlot, run_svg};
