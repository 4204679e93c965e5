//! The parallel model at run time.
//!
//! - [`plan`]: from a synthesised model to module images, exchange tables, firing order and delays;
//! - [`node`]: a software module's run-time behaviour (its payload computation plus the embedded core);
//! - [`dt`]: the diagnostic tool: schedules tests, injects test words, checks responses online,
//!   localises;
//! - [`live`]: a live system of modules and the DT, on threads or on OS processes over UDP, with faults
//!   injected.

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
