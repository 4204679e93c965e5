//! Functional diagnosis of dynamic units under model uncertainty (Section 3 of the paper): simulated runs
//! of a plant (true system, disturbances, noise, fault switching), banks of observers — one per
//! hypothesis — and their explicit decision rules.
//!
//! - [`scenario`]: the hypotheses of a plant and an exact simulator of runs;
//! - [`bank`]: bank design (discretisation + observers per hypothesis) and decisions;
//! - [`batch`]: blocks of runs simulated and run through a bank together, vectorised across runs
//!   (bit-identical to the one-at-a-time path);
//! - [`outlook`]: what each bank can tell, predicted before a campaign (distinguishability, signature
//!   against envelope or residual noise);
//! - [`replay`]: banks run offline on a logged run (a CSV of t, u, y and, when known, the truth);
//! - [`rng`]: the named random source (SplitMix64) of every run.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod bank;
pub mod batch;
mod batch_interval;
pub mod kinds;
pub mod outlook;
pub mod replay;
pub mod rng;
pub mod scenario;
pub mod stochastic;
