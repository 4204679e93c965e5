//! The largest plant files the tools can honour, checked when a file is read (and wherever a command
//! line overrides a value), before anything is allocated.
//!
//! The limits were chosen for a machine of 24 GiB and 2 cores, with margin: no computation of dyndiag
//! plans to hold more than [`MEMORY_BUDGET`], a third of the machine. Each limit below states the
//! memory it bounds; the Monte Carlo campaign adds the sizes that depend on its options (cells, runs,
//! workers) and refuses a campaign whose estimate exceeds the budget (`dyndiag_campaign::plan`).

/// The memory one computation may plan to hold: 8 GiB, a third of the 24 GiB of the machine the
/// limits were chosen for (room for the other users of the machine and for the error of the estimates).
pub const MEMORY_BUDGET: u64 = 8 << 30;

/// The most samples one run may have (`⌊duration / sample_time⌋ + 1`, [`crate::Simulation::samples`]):
/// 10⁷, 27.8 hours at 100 Hz.
///
/// Derivation: a Monte Carlo worker holds one run at a time, at most [`RUN_BYTES_PER_SAMPLE`] = 96 bytes
/// per sample (the trajectory: time, input, output and true hypothesis, 32 B; the decision records of the
/// bank being run, 32 B when it decides at every sample; a Kalman bank's per-sample decisions and
/// decision pairs, 32 B): 0.96 GB at 10⁷ samples, so that even 8 workers fit in [`MEMORY_BUDGET`] (the
/// campaign runs no more workers than fit). `dyndiag simulate` also keeps every observer's per-sample
/// output and checks its own, smaller, limit.
pub const MAX_SAMPLES: usize = 10_000_000;

/// What one run of a Monte Carlo worker holds per sample, at most (see [`MAX_SAMPLES`]).
pub const RUN_BYTES_PER_SAMPLE: u64 = 96;

/// The most states a plant may have: 64.
///
/// Derivation: every observer and the simulator work with dense matrices of dimension n (observers:
/// pole placement, the interval observers' change of coordinates, O(n³) each) and the Kalman banks with
/// dense matrices of the augmented dimension N ≤ n + 2·[`MAX_HARMONICS`] + 2 ≤ 578, 2.7 MB each; a
/// design holds about a dozen of them per hypothesis. Pole placement of larger systems is numerically
/// meaningless anyway (the gains' condition grows exponentially with n).
pub const MAX_STATES: usize = 64;

/// The most harmonics all disturbance channels together may have: 256.
///
/// Derivation: the exact simulator exponentiates one dense matrix of dimension n + 2H + 1 per hypothesis
/// (every harmonic is a two-state generator), and a Kalman bank with the `"harmonics"` disturbance model
/// filters on N = n + 2H + 1 states with dense N × N matrices, O(N³) to design and O(N²) per sample and
/// filter; at H = 256 and n ≤ [`MAX_STATES`], N ≤ 578 and each matrix is at most 2.7 MB. At 10⁴
/// harmonics one such matrix alone would be 3.2 GB and its exponential hours of computation.
pub const MAX_HARMONICS: usize = 256;

/// The most inputs, and the most outputs, a plant may have: 64 of each.
///
/// Derivation: G (n × p), H (q × n) and D (q × p) are dense; at p = q = [`MAX_STATES`] they are as
/// large as F, and every tool that works with several inputs or outputs handles matrices of these
/// dimensions as it handles F.
pub const MAX_CHANNELS: usize = 64;
