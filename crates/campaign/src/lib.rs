//! Monte Carlo evaluation campaigns of observer banks: the probability of a wrong decision, with
//! its Wilson intervals, over fault sizes and disturbance levels (the numbers of the paper's
//! Figure 3; the figure itself, drawn from [`Results::cells`], is `dyndiag_draw::figure3_svg`).
//! A campaign runs on one machine ([`evaluate`]) or in shards on several, merged afterwards
//! ([`evaluate_shard`], [`merge`]: the same results).

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod campaign;
pub mod shard;

pub use campaign::{
    CampaignError, CampaignOptions, Cell, FAULT_SALT, MAX_RUNS, MAX_WORKERS, MemoryEstimate, PerFault, Plan,
    RUN_BLOCK, Results, check_designs, evaluate, evaluate_in_blocks, evaluate_shard, fault_stream, plan,
    to_csv, wilson,
};
pub use shard::{MergeError, PARTIAL_FORMAT, Partial, PlantFile, Shard, merge};
