//! The parallel model at run time.
//!
//! - [`plan`]: from a synthesised model to module images, exchange tables, firing order and delays;
//! - [`msg`]: frames, clocks and the DT's decisions (the protocol of `docs/runtime.md`);
//! - [`node`]: a software module's run-time behaviour (its payload computation, the embedded core, the
//!   causal firing rule);
//! - [`dt`]: the diagnostic tool: licenses periods, injects test words, checks responses online,
//!   declares modules down and voids what they disturbed, localises;
//! - [`secure`]: the authenticated, replay-protected, reliable UDP endpoint;
//! - [`live`]: a live system of modules and the DT, in lock step, on threads or (with [`process`]) on
//!   OS processes over UDP, with faults injected;
//! - [`report`]: what a live run found, and its one-line verdict.

#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod dt;
pub mod faults;
pub mod live;
pub mod msg;
pub mod node;
pub mod plan;
pub mod process;
pub mod report;
pub mod secure;
