//! Runs in lanes: blocks of simulated runs advanced together, sample by sample.
//!
//! The state of a block of [`LANES`] runs is kept as a structure of arrays — for every state
//! component one 4-wide vector (`wide::f64x4`) with a lane per run — so that the arithmetic of all
//! lanes is one vector instruction. The common small state dimensions (n ≤ [`MAX_FIXED_DIM`]) get
//! kernels whose loops have constant bounds (no bounds checks, fully unrolled over the state, the
//! rows' sums in registers); other dimensions use the same operations with a runtime dimension.
//! The noise deviates are drawn 64 samples ahead, their transforms evaluated for the four lanes
//! at once (`crate::rng`).
//!
//! # Bit-identity
//! Every lane performs exactly the floating-point operations of the one-at-a-time code for its run,
//! in the same order: [`crate::scenario::Simulator::run`] for the plant (each row of `A x`
//! accumulated column by column as `nalgebra`'s `gemv` does, then `u b`, then the harmonics'
//! responses; the generators advanced by the same rotation and re-anchored at the same samples)
//! and [`crate::bank::run_bank`] for the banks (the observer's residual, update and windowed RMS,
//! the same decision rule). The vector operations are the IEEE operations lane by lane, and Rust
//! does not contract `a * b + c` into a fused multiply-add, so the same operations in the same
//! order give the same bits (with or without AVX enabled in the build). Each run draws from its
//! own [`Rng`], in the order that `Simulator::run` documents. A block therefore gives, run by run,
//! the trajectories and decisions of the scalar path bit for bit, whatever the block size, the
//! position of a run in its block or the other runs in it (`tests/batch.rs`).
//!
//! # Runs that end early
//! A run that diverges ([`Trajectory::diverged`]) stops recording at the sample where the scalar
//! path stops (its lane is masked: zeroed, no longer drawing from its source, whose state is left
//! where the scalar run would leave it); the other lanes go on. A bank is run in lanes only over
//! trajectories of one length with finite inputs and outputs; any other block is run one
//! trajectory at a time by [`crate::bank::run_bank`] (the same results, at the scalar cost).
//!
//! # Cost
//! Gravimeter (n = 4, 5 harmonics, 6001 samples), one thread, plant + Luenberger bank:
//! about 0.27 ms per run against 1.34 ms one run at a time; plant + interval bank 1.15 ms against
//! 4.0 ms; plant + Tang bank 0.95 ms against 3.4 ms (`benches/bank.rs`, release). The same
//! `O(samples · n (n + harmonics))` per run as the scalar path; the block's trajectories are held
//! (`O(runs · samples)`).
//!
//! # Extending to other banks
//! A kind of bank runs in lanes by implementing [`BankLanes`] (advance every lane by one sample,
//! decide for one lane); [`run_lanes`] drives it over a block of trajectories and records the
//! decisions exactly as [`crate::bank::run_bank`] does, and the kind's
//! [`crate::kinds::BankObservers::run_block`] calls it. Luenberger banks (here), interval and Tang interval banks
//! (`crate::batch_interval`: each observer's step is the observer's own, generic over one run or
//! four — `dyndiag_observers::IntervalLanes`, `TangLanes` — with every reinit policy, guard and
//! harmonic setting) run in lanes; Kalman banks run one trajectory at a time.

use dyndiag_observers::{HarmonicForcing, LuenbergerObserver, PointObserver};
use dyndiag_plant::{LuenbergerDecision, LuenbergerRule, Plant, Undetermined};
use wide::{CmpGe, CmpGt, CmpLe, CmpLt, CmpNe, f64x4};

use crate::bank::{BankDesign, BankRun, DecisionRecord, run_bank_d0};
use crate::kinds::luenberger::{luenberger_decision, luenberger_undetermined};
use crate::rng::{Rng, normals_ahead};
use crate::scenario::{
    Divergence, MAX_STATE_MAGNITUDE, NoiseSteps, Offsets, RunSettings, RunStart, Simulator, Trajectory,
    d_bounds, out_of_range, truth_of,
};

/// Runs per block of lanes: 4, one 4-wide vector of `f64` per state component (two SSE2
/// registers on x86-64, one AVX register where the build enables AVX).
pub const LANES: usize = 4;

/// The largest state dimension with a kernel of its own (constant loop bounds); larger plants use
/// the same kernel with a runtime dimension.
pub const MAX_FIXED_DIM: usize = 6;

/// One value per lane. Its `+`, `−`, `×` are the IEEE operations lane by lane (never fused).
type V = f64x4;

/// Calls `$f::<N>($args)` with `N = $n` for `1 ≤ $n ≤ MAX_FIXED_DIM`, else `N = 0` (the runtime
/// dimension).
macro_rules! by_dim {
    ($n:expr, $f:ident($($arg:expr),* $(,)?)) => {
        match $n {
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            _ => $f::<0>($($arg),*),
        }
    };
}

/// The state dimension a kernel works with: `N`, or the runtime `n` when `N` is 0 (a constant
/// after monomorphisation, so that loops over it have constant bounds).
#[inline(always)]
fn dim<const N: usize>(n: usize) -> usize {
    if N == 0 {
        n
    } else {
        debug_assert_eq!(n, N);
        N
    }
}

/// Lane `l` of `v`.
#[inline(always)]
fn lane(v: &V, l: usize) -> f64 {
    v.as_array_ref()[l]
}

/// Set lane `l` of `v`.
#[inline(always)]
fn set_lane(v: &mut V, l: usize, x: f64) {
    v.as_array_mut()[l] = x;
}

/// Simulate one run per source in `rngs`, [`LANES`] at a time, into `out` (one trajectory per
/// source; the trajectories already in `out` are overwritten and their buffers reused): for every
/// `rngs[i]` the trajectory that [`Simulator::run`] gives with it, bit for bit, and `rngs[i]` left in
/// the same state. Runs whose states are kept ([`RunSettings::keep_states`]) are simulated one at a
/// time.
///
/// Complexity: `O(runs · samples · n (n + harmonics))`, as the scalar path, with the per-lane
/// arithmetic vectorised; memory `O(runs · samples)` for the trajectories.
pub(crate) fn simulate_block(
    sim: &Simulator,
    plant: &Plant,
    s: &RunSettings,
    rngs: &mut [Rng],
    out: &mut Vec<Trajectory>,
) {
    out.truncate(rngs.len());
    out.resize_with(rngs.len(), Trajectory::empty);
    if rngs.is_empty() {
        return;
    }
    // States kept, additive faults (the lanes do not add offsets yet), or several inputs or outputs
    // (the lanes take one of each): one run at a time.
    if s.keep_states
        || sim
            .hypotheses()
            .iter()
            .any(|h| !h.offsets.is_zero() || h.frozen.is_some())
        || !plant.is_siso()
    {
        for (o, r) in out.iter_mut().zip(rngs) {
            *o = sim.run(plant, s, r);
        }
        return;
    }
    // The time and input of every sample: the same in every run.
    let samples = plant.simulation.samples();
    let h = sim.sample_time();
    let t: Vec<f64> = (0..samples).map(|k| k as f64 * h).collect();
    let u: Vec<f64> = t.iter().map(|&t| plant.inputs[0].value(t)).collect();
    let common = Common { t: &t, u: &u };
    let mut spare: Vec<Trajectory> = Vec::new();
    for (chunk, outs) in rngs.chunks_mut(LANES).zip(out.chunks_mut(LANES)) {
        // A short block is filled with copies of its first run, whose results are dropped.
        let real = chunk.len();
        let mut lanes: [Rng; LANES] = std::array::from_fn(|l| chunk[if l < real { l } else { 0 }].clone());
        spare.resize_with(LANES - real, Trajectory::empty);
        let mut it = outs.iter_mut().chain(spare.iter_mut());
        let mut targets: [&mut Trajectory; LANES] =
            std::array::from_fn(|_| it.next().expect("LANES targets"));
        by_dim!(
            sim.n(),
            simulate_lanes(sim, plant, s, &common, &mut lanes, &mut targets)
        );
        for (slot, rng) in chunk.iter_mut().zip(lanes) {
            *slot = rng;
        }
    }
}

/// What every run of a block shares: the sample times and the input.
struct Common<'a> {
    t: &'a [f64],
    u: &'a [f64],
}

/// The coefficients of the exact one-step map of one hypothesis, column-major (the order in which
/// [`plant_step`] reads them).
struct StepColumns {
    a: Vec<f64>,
    b: Vec<f64>,
    xi: Vec<f64>,
    /// The output row H of the hypothesis.
    h: Vec<f64>,
}

/// The plant of [`LANES`] runs advanced by one sample: `next = A x + u b + Ξ ξ` per lane, with every
/// lane's own coefficients (its run's hypothesis at this sample; `ca[j·n + i]` is `A[i, j]`,
/// `cxi[c·n + i]` is `Ξ[i, c]`). For every row the operations of `Stepper`'s `gemv`/`axpy` calls in
/// [`Simulator::run`], in their order: `A[i,0] x_0`, then `A[i,j] x_j + acc` for j = 1…n−1,
/// `u b_i + acc`, `Ξ[i,c] ξ_c + acc` for every generator state c. (Column by column, as `gemv`:
/// each `x_j` and `ξ_c` is loaded once, and for `N > 0` the rows' sums stay in registers.)
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn plant_step<const N: usize>(
    n: usize,
    m2: usize,
    ca: &[V],
    cb: &[V],
    cxi: &[V],
    x: &[V],
    xi: &[V],
    u: f64,
    next: &mut [V],
) {
    let u = V::splat(u);
    if N == 0 {
        let (ca, cb, x, next) = (&ca[..n * n], &cb[..n], &x[..n], &mut next[..n]);
        for i in 0..n {
            next[i] = ca[i] * x[0];
        }
        for j in 1..n {
            let col = &ca[j * n..j * n + n];
            for i in 0..n {
                next[i] = col[i] * x[j] + next[i];
            }
        }
        for i in 0..n {
            next[i] = u * cb[i] + next[i];
        }
        for (c, &g) in xi[..m2].iter().enumerate() {
            let col = &cxi[c * n..c * n + n];
            for i in 0..n {
                next[i] = col[i] * g + next[i];
            }
        }
        return;
    }
    let x: [V; N] = std::array::from_fn(|j| x[j]);
    let ca = &ca[..N * N];
    let mut acc: [V; N] = std::array::from_fn(|i| ca[i] * x[0]);
    for j in 1..N {
        for i in 0..N {
            acc[i] = ca[j * N + i] * x[j] + acc[i];
        }
    }
    for i in 0..N {
        acc[i] = u * cb[i] + acc[i];
    }
    for (c, &g) in xi[..m2].iter().enumerate() {
        let col: &[V; N] = cxi[c * N..c * N + N].try_into().expect("N coefficients");
        for i in 0..N {
            acc[i] = col[i] * g + acc[i];
        }
    }
    next[..N].copy_from_slice(&acc);
}

/// [`simulate_block`] for one full block of [`LANES`] runs and state dimension `N` (0: runtime),
/// into `outs`.
fn simulate_lanes<const N: usize>(
    sim: &Simulator,
    plant: &Plant,
    s: &RunSettings,
    common: &Common<'_>,
    rngs: &mut [Rng; LANES],
    outs: &mut [&mut Trajectory; LANES],
) {
    const B: usize = LANES;
    let n = dim::<N>(sim.n());
    let starts: Vec<RunStart> = rngs.iter_mut().map(|r| sim.start(plant, s, r)).collect();
    let m2 = 2 * starts[0].terms.len();
    let samples = common.t.len();
    let NoiseSteps {
        a_noise,
        drive,
        bound,
    } = sim.noise_steps(plant, 0);
    let clip = plant.noise[0].clip;
    // One D for every hypothesis (the plant reader refuses a fault of D).
    let d = sim.hypotheses()[0].lti.d00();
    // The rotations depend on the harmonics' frequencies only: the same in every run.
    let rotation: Vec<(V, V)> = sim
        .rotations(&starts[0].terms)
        .into_iter()
        .map(|(c, s)| (V::splat(c), V::splat(s)))
        .collect();
    let steppers: Vec<StepColumns> = (0..sim.hypotheses().len())
        .map(|i| {
            let (a, b, xi) = sim.stepper_rows(i);
            let m = xi.len() / n.max(1);
            StepColumns {
                a: (0..n * n).map(|k| a[(k % n) * n + k / n]).collect(),
                b,
                xi: (0..n * m).map(|k| xi[(k % n) * m + k / n]).collect(),
                h: sim.hypotheses()[i].lti.h_row().iter().copied().collect(),
            }
        })
        .collect();
    let mut x: Vec<V> = (0..n)
        .map(|i| V::new(std::array::from_fn(|l| starts[l].x[i])))
        .collect();
    let mut next = vec![V::ZERO; n];
    let mut xi = vec![V::ZERO; m2];
    // Each lane's coefficients: its run's hypothesis, reloaded when that changes.
    let mut ca = vec![V::ZERO; n * n];
    let mut cb = vec![V::ZERO; n];
    let mut cxi = vec![V::ZERO; n * m2];
    let mut ch = vec![V::ZERO; n];
    let mut v = V::new(std::array::from_fn(|l| starts[l].v[0]));
    let (a_noise, drive, max) = (V::splat(a_noise), V::splat(drive), V::splat(MAX_STATE_MAGNITUDE));
    // Per lane: switch instants passed so far (t only grows: `SwitchingRealisation::active`'s
    // count, found incrementally).
    let mut passed = [0usize; B];
    let mut ahead = Ahead::default();
    let mut alive = [true; B];
    let mut live = B;
    for o in outs.iter_mut() {
        // one input and one output (a reused trajectory may have held several)
        (o.inputs, o.outputs) = (1, 1);
        o.y.clear();
        o.y.reserve(samples);
        o.truth.clear();
        o.truth.reserve(samples);
        o.noise_outside = 0;
        o.diverged = None;
    }
    // Per lane: the next switch instant (∞ when none is left).
    let mut next_switch = V::splat(f64::NEG_INFINITY);
    let mut truth = [0usize; B];
    // Noise samples outside ±V, per lane (exact counts in doubles: below 2⁵³).
    let mut outside = V::ZERO;
    let alive_mask = |alive: &[bool; B]| V::new(std::array::from_fn(|l| if alive[l] { 1.0 } else { 0.0 }));
    let mut counting = alive_mask(&alive);
    // The lanes' y and truth, sample by sample (copied into the trajectories at the end).
    let mut y_all: Vec<V> = Vec::with_capacity(samples);
    let mut truth_all: Vec<[usize; B]> = Vec::with_capacity(samples);
    let mut len = [samples; B];
    for (k, (&t, &u)) in common.t.iter().zip(common.u).enumerate() {
        // A lane's truth changes only at its switch instants.
        if V::splat(t).cmp_ge(next_switch).move_mask() != 0 {
            switch_lanes(
                t,
                s.fault,
                &starts,
                (&mut passed, &mut next_switch, &mut truth),
                &steppers,
                (&mut ca, &mut cb, &mut cxi, &mut ch),
            );
        }
        if clip {
            for vl in v.as_array_mut() {
                *vl = vl.clamp(-bound, bound);
            }
        } else {
            outside += v.abs().cmp_gt(V::splat(bound)) & counting;
        }
        // y = H x + D u + v, each lane with its true hypothesis's H (H x as `gemv`: h_0 x_0, then
        // h_j x_j + acc).
        let mut y = ch[0] * x[0];
        for (&hj, &xj) in ch[..n].iter().zip(&x).skip(1) {
            y = hj * xj + y;
        }
        if d != 0.0 {
            y += V::splat(d) * V::splat(u);
        }
        y += v;
        // `!(|z| ≤ MAX)` is `out_of_range(z)`: true for infinities and NaN too.
        let mut ok = y.abs().cmp_le(max);
        for xj in &x {
            ok &= xj.abs().cmp_le(max);
        }
        let ok = ok.move_mask();
        if (0..B).any(|l| alive[l] && ok & (1 << l) == 0) {
            for l in 0..B {
                if !alive[l] || ok & (1 << l) != 0 {
                    continue;
                }
                let (what, value) = (0..n)
                    .find(|&i| out_of_range(lane(&x[i], l)))
                    .map(|i| (format!("x{i}"), lane(&x[i], l)))
                    .unwrap_or_else(|| ("y".to_string(), lane(&y, l)));
                outs[l].diverged = Some(Divergence {
                    sample: k,
                    time: t,
                    what,
                    value,
                    truth: truth[l],
                });
                alive[l] = false;
                live -= 1;
                len[l] = k;
                ahead.rewind(rngs, l, k);
                for c in x.iter_mut().chain(xi.iter_mut()) {
                    set_lane(c, l, 0.0);
                }
                set_lane(&mut v, l, 0.0);
            }
            counting = alive_mask(&alive);
            if live == 0 {
                break;
            }
        }
        y_all.push(y);
        truth_all.push(truth);
        // The generators re-anchored on their exact values every 1000 samples, as the scalar run.
        if k % 1000 == 0 {
            for l in (0..B).filter(|&l| alive[l]) {
                for (k2, &(a, w, phi)) in starts[l].terms.iter().enumerate() {
                    let (sn, cs) = (w * t + phi).sin_cos();
                    set_lane(&mut xi[2 * k2], l, a * sn);
                    set_lane(&mut xi[2 * k2 + 1], l, a * cs);
                }
            }
        }
        plant_step::<N>(n, m2, &ca, &cb, &cxi, &x, &xi, u, &mut next);
        std::mem::swap(&mut x, &mut next);
        for (pair, &(cr, sr)) in xi.chunks_exact_mut(2).zip(&rotation) {
            let (sn, cs) = (pair[0], pair[1]);
            pair[0] = sn * cr + cs * sr;
            pair[1] = cs * cr - sn * sr;
        }
        // Each live lane's next deviate, `rngs[l].normal()`'s: drawn `AHEAD` samples at a time.
        if ahead.next == ahead.z.len() {
            ahead.refill(rngs, &alive, k, samples);
        }
        let z = ahead.z[ahead.next];
        ahead.next += 1;
        v = a_noise * v + drive * V::new(z);
    }
    let d_bound = d_bounds(plant, s);
    let outside = outside.to_array();
    for (l, o) in outs.iter_mut().enumerate() {
        let len = len[l];
        o.y.extend(y_all[..len].iter().map(|y| lane(y, l)));
        o.truth.extend(truth_all[..len].iter().map(|t| t[l]));
        o.noise_outside = outside[l] as usize;
        o.t.clear();
        o.t.extend_from_slice(&common.t[..len]);
        o.u.clear();
        o.u.extend_from_slice(&common.u[..len]);
        o.x.clear();
        o.d_bound.clone_from(&d_bound);
    }
}

/// The lanes at or past their next switch instant at time `t` (every lane at the first sample):
/// their truth (as `SwitchingRealisation::active` gives it: the instants passed so far, counted
/// incrementally since `t` only grows), their next instant (∞ when none is left) and their
/// coefficients (the exact map of their hypothesis).
#[allow(clippy::type_complexity)]
fn switch_lanes(
    t: f64,
    fault: Option<usize>,
    starts: &[RunStart],
    (passed, next_switch, truth): (&mut [usize; LANES], &mut V, &mut [usize; LANES]),
    steppers: &[StepColumns],
    (ca, cb, cxi, ch): (&mut [V], &mut [V], &mut [V], &mut [V]),
) {
    for l in 0..LANES {
        if t < lane(next_switch, l) {
            continue;
        }
        let sw = starts[l].switching.as_ref();
        let active = sw.is_some_and(|sw| {
            let at = sw.instants();
            while passed[l] < at.len() && at[passed[l]] <= t {
                passed[l] += 1;
            }
            sw.initially_active() ^ (passed[l] % 2 == 1)
        });
        set_lane(
            next_switch,
            l,
            sw.and_then(|sw| sw.instants().get(passed[l]).copied())
                .unwrap_or(f64::INFINITY),
        );
        truth[l] = truth_of(active, fault);
        // (Re)load the lane's coefficients: at the first sample and at every switch.
        let st = &steppers[truth[l]];
        for (c, &a) in ca.iter_mut().zip(&st.a) {
            set_lane(c, l, a);
        }
        for (c, &b) in cb.iter_mut().zip(&st.b) {
            set_lane(c, l, b);
        }
        for (c, &g) in cxi.iter_mut().zip(&st.xi) {
            set_lane(c, l, g);
        }
        for (c, &h) in ch.iter_mut().zip(&st.h) {
            set_lane(c, l, h);
        }
    }
}

/// The noise deviates of a block drawn ahead, `AHEAD` samples at a time
/// ([`normals_ahead`]), and what it takes to leave a run's source where the scalar run leaves it
/// when the run stops inside a batch of drawn samples.
#[derive(Default)]
struct Ahead {
    /// The deviates of samples `k0, k0 + 1, …`; the next to use.
    z: Vec<[f64; LANES]>,
    next: usize,
    /// `k0` and the sources before the batch was drawn (`None` before the first batch).
    start: Option<(usize, [Rng; LANES])>,
}

/// Samples of noise deviates drawn at a time.
const AHEAD: usize = 64;

impl Ahead {
    /// Draw the deviates of samples `k, k + 1, …` (at most `AHEAD`, not past `samples`).
    fn refill(&mut self, rngs: &mut [Rng; LANES], alive: &[bool; LANES], k: usize, samples: usize) {
        self.start = Some((k, rngs.clone()));
        self.z.clear();
        self.next = 0;
        normals_ahead(rngs, alive, AHEAD.min(samples - k), &mut self.z);
    }

    /// Lane `l` stops at sample `k` (before drawing that sample's deviate): its source as after
    /// the draws of the samples before `k` only.
    fn rewind(&mut self, rngs: &mut [Rng; LANES], l: usize, k: usize) {
        if let Some((k0, start)) = &self.start {
            rngs[l] = start[l].clone();
            for _ in *k0..k {
                rngs[l].normal();
            }
        }
    }
}

/// A kind of bank whose observers advance [`LANES`] runs (lanes) at once.
///
/// An implementation must perform for every lane exactly the floating-point operations that
/// [`run_bank`](crate::bank::run_bank) performs for that lane's run, in the same order, so that [`run_lanes`] gives the
/// scalar path's decisions bit for bit.
pub trait BankLanes {
    /// Take in sample `k` (0, 1, 2, … in order) of every lane: input `u[l]` (held over the step)
    /// and measurement `y[l]`, all finite.
    fn step(&mut self, k: usize, u: &[f64; LANES], y: &[f64; LANES]);

    /// The decision of lane `lane` at the decision instant `k`, after [`step`](Self::step) took in
    /// sample `k` (`None`: undetermined).
    fn decide(&mut self, k: usize, lane: usize) -> Option<usize>;
}

/// Drive `bank` over [`LANES`] trajectories of one length, recording the decisions at the instants
/// `k ≥ guard` with `(k − guard) % every == 0` (`every ≥ 1`), as [`run_bank`](crate::bank::run_bank) does (without trace).
/// `None` if an input or a measurement is not finite (the scalar path's handling of those — an
/// observer that refuses the sample — is not reproduced in lanes: run those trajectories one at a
/// time).
///
/// Complexity: `samples` calls of [`BankLanes::step`], and one of [`BankLanes::decide`] per lane and
/// decision instant.
pub fn run_lanes<K: BankLanes>(
    bank: &mut K,
    trajs: &[&Trajectory; LANES],
    (guard, every): (usize, usize),
    undetermined: Undetermined,
) -> Option<Vec<BankRun>> {
    let samples = trajs[0].t.len();
    assert!(every >= 1, "decision instants at least one sample apart");
    assert!(
        trajs.iter().all(|t| t.t.len() == samples
            && t.u.len() == samples
            && t.y.len() == samples
            && t.truth.len() == samples),
        "the trajectories of a block of lanes have one length"
    );
    // Sliced to their length once, so that indexing them by sample needs no further checks.
    let us: [&[f64]; LANES] = std::array::from_fn(|l| &trajs[l].u[..samples]);
    let ys: [&[f64]; LANES] = std::array::from_fn(|l| &trajs[l].y[..samples]);
    let truths: [&[usize]; LANES] = std::array::from_fn(|l| &trajs[l].truth[..samples]);
    let mut decisions: Vec<Vec<DecisionRecord>> = (0..LANES)
        .map(|_| Vec::with_capacity(samples.saturating_sub(guard).div_ceil(every)))
        .collect();
    // Samples to the next decision instant (`k ≥ guard`, `(k − guard) % every == 0`), counted down
    // instead of divided.
    let mut to_next = guard;
    let inf = V::splat(f64::INFINITY);
    for k in 0..samples {
        let u: [f64; LANES] = std::array::from_fn(|l| us[l][k]);
        let y: [f64; LANES] = std::array::from_fn(|l| ys[l][k]);
        // Finite: |z| < ∞ (false for NaN).
        if (V::new(u).abs().cmp_lt(inf) & V::new(y).abs().cmp_lt(inf)).move_mask() != (1 << LANES) - 1 {
            return None;
        }
        bank.step(k, &u, &y);
        if to_next > 0 {
            to_next -= 1;
        } else {
            to_next = every - 1;
            for (l, d) in decisions.iter_mut().enumerate() {
                d.push(DecisionRecord {
                    k,
                    decided: bank.decide(k, l),
                    truth: truths[l][k],
                });
            }
        }
    }
    Some(
        decisions
            .into_iter()
            .map(|decisions| BankRun {
                decisions,
                undetermined,
                trace: None,
            })
            .collect(),
    )
}

/// Whether a block of trajectories can run in lanes: a plant of one input and one output, at least
/// one trajectory, all of one length, each with an input, a measurement and a true state per
/// sample.
pub(crate) fn lanes_fit(plant: &Plant, trajs: &[Trajectory]) -> bool {
    let one_length = trajs.windows(2).all(|w| w[0].t.len() == w[1].t.len());
    let consistent = trajs.iter().all(|t| {
        let k = t.t.len();
        t.u.len() == k && t.y.len() == k && t.truth.len() == k
    });
    plant.is_siso() && !trajs.is_empty() && one_length && consistent
}

/// A Luenberger bank over a block of trajectories in lanes: for every `trajs[i]` the result of
/// `run_bank(plant, design, &trajs[i], false)`, bit for bit, when [`lanes_fit`] and the rule is
/// `smallest-residual` or `threshold` (`None` otherwise); a chunk of [`LANES`] that the lanes
/// refuse (a non-finite sample) runs one trajectory at a time.
///
/// Complexity: as [`crate::bank::run_bank`] for each trajectory, with the per-lane arithmetic
/// vectorised.
pub(crate) fn luenberger_block(
    plant: &Plant,
    design: &BankDesign,
    (obs, dec, held): (&[LuenbergerObserver], &LuenbergerDecision, &[bool]),
    trajs: &[Trajectory],
) -> Option<Vec<BankRun>> {
    if !lanes_fit(plant, trajs)
        || !matches!(
            dec.rule,
            LuenbergerRule::SmallestResidual | LuenbergerRule::Threshold { .. }
        )
    {
        return None;
    }
    let h = plant.simulation.sample_time;
    let instants = crate::bank::decision_instants(&design.bank.decision, h, trajs[0].t.len());
    let undetermined = luenberger_undetermined(dec);
    let mut out = Vec::with_capacity(trajs.len());
    for chunk in trajs.chunks(LANES) {
        // A short block is filled with its first trajectory, whose results are dropped.
        let lanes: [&Trajectory; LANES] =
            std::array::from_fn(|l| &chunk[if l < chunk.len() { l } else { 0 }]);
        match by_dim!(
            plant.n(),
            luenberger_lanes(
                plant,
                (obs, &design.offsets, held),
                dec,
                &lanes,
                instants,
                undetermined
            )
        ) {
            Some(runs) => out.extend(runs.into_iter().take(chunk.len())),
            None => out.extend(chunk.iter().map(|t| run_bank_d0(plant, design, t, false))),
        }
    }
    Some(out)
}

/// The Luenberger bank in lanes for state dimension `N` (0: runtime).
fn luenberger_lanes<const N: usize>(
    plant: &Plant,
    (obs, offsets, held): (&[LuenbergerObserver], &[Offsets], &[bool]),
    dec: &LuenbergerDecision,
    trajs: &[&Trajectory; LANES],
    instants: (usize, usize),
    undetermined: Undetermined,
) -> Option<Vec<BankRun>> {
    let mut bank = LuenbergerLanes::<N>::new(plant, obs, dec, offsets, held);
    run_lanes(&mut bank, trajs, instants, undetermined)
}

/// The known harmonic forcing of one observer, advanced once per sample for all lanes (it does
/// not depend on the run).
struct ForcingLanes {
    forcing: HarmonicForcing,
    /// The observer's clock: the sample index of the next step.
    clock: u64,
    /// The responses `v_j` of [`HarmonicForcing::known_terms`], row-major (n × terms).
    responses: Vec<f64>,
    terms: usize,
    /// This sample's coefficients `a_j`.
    coefs: Vec<f64>,
}

/// One Luenberger observer of a bank, over [`LANES`] lanes; its coefficients splatted to every lane.
struct ObserverLanes {
    /// `A` column-major (`a[j·n + i]` is `A[i, j]`), `B`, `H`, `L`.
    a: Vec<V>,
    b: Vec<V>,
    h: Vec<V>,
    l: Vec<V>,
    /// The estimate of every lane, and room for the next one.
    x: Vec<V>,
    next: Vec<V>,
    forcing: Option<ForcingLanes>,
}

impl ObserverLanes {
    fn new(o: &LuenbergerObserver, x0: &[f64]) -> Self {
        let (a, b, h) = o.model();
        let n = a.nrows();
        let forcing = o.forcing().map(|f| {
            let mut dry = f.clone();
            let mut resp: Vec<Vec<f64>> = Vec::new();
            dry.known_terms(o.clock(), |_, v| resp.push(v.iter().copied().collect()));
            let terms = resp.len();
            ForcingLanes {
                forcing: f.clone(),
                clock: o.clock(),
                responses: (0..n).flat_map(|i| resp.iter().map(move |r| r[i])).collect(),
                terms,
                coefs: Vec::with_capacity(terms),
            }
        });
        let splat = |v: &mut dyn Iterator<Item = f64>| v.map(V::splat).collect::<Vec<V>>();
        ObserverLanes {
            a: splat(&mut (0..n * n).map(|k| a[(k % n, k / n)])),
            b: splat(&mut b.iter().copied()),
            h: splat(&mut h.iter().copied()),
            l: splat(&mut o.gain().iter().copied()),
            x: x0.iter().map(|&v| V::splat(v)).collect(),
            next: vec![V::ZERO; n],
            forcing,
        }
    }

    /// `r = y − H x̂`, then `x̂ ← A x̂ + B u + L r (+ f_k)` in every lane; returns `r`. The operations
    /// of [`LuenbergerObserver`]'s step, in its order: `H x̂` as `nalgebra`'s `dot` of a row
    /// (`0 + h_0 x_0`, then `acc + h_j x_j`), `A x̂` as `gemv` (`A[i,0] x_0`, then `A[i,j] x_j + acc`),
    /// then `u B_i + acc`, `r L_i + acc` and each known term `(a_j v_j,i) + acc` as `axpy`.
    #[inline(always)]
    fn step<const N: usize>(&mut self, n: usize, u: V, y: V) -> V {
        if let Some(f) = self.forcing.as_mut() {
            f.coefs.clear();
            let coefs = &mut f.coefs;
            f.forcing.known_terms(f.clock, |c, _| coefs.push(c));
            f.clock += 1;
        }
        let r = if N == 0 {
            self.update_dyn(n, u, y)
        } else {
            self.update::<N>(u, y)
        };
        std::mem::swap(&mut self.x, &mut self.next);
        r
    }

    /// [`ObserverLanes::step`]'s arithmetic for state dimension `N > 0`, the sums in registers.
    #[inline(always)]
    fn update<const N: usize>(&mut self, u: V, y: V) -> V {
        let (a, b, h, g) = (&self.a[..N * N], &self.b[..N], &self.h[..N], &self.l[..N]);
        let x: [V; N] = std::array::from_fn(|j| self.x[j]);
        // `dot` starts from 0 and adds +0 pairs of its unrolled accumulators before each term:
        // after the first term the sum is never −0, so those additions change nothing.
        let mut hx = V::ZERO + h[0] * x[0];
        for j in 1..N {
            hx += h[j] * x[j];
        }
        let r = y - hx;
        let mut acc: [V; N] = std::array::from_fn(|i| a[i] * x[0]);
        for j in 1..N {
            for i in 0..N {
                acc[i] = a[j * N + i] * x[j] + acc[i];
            }
        }
        for i in 0..N {
            acc[i] = u * b[i] + acc[i];
        }
        for i in 0..N {
            acc[i] = r * g[i] + acc[i];
        }
        if let Some(f) = &self.forcing {
            for (i, acc) in acc.iter_mut().enumerate() {
                let resp = &f.responses[i * f.terms..(i + 1) * f.terms];
                for (c, v) in f.coefs.iter().zip(resp) {
                    *acc = V::splat(c * v) + *acc;
                }
            }
        }
        self.next[..N].copy_from_slice(&acc);
        r
    }

    /// [`ObserverLanes::step`]'s arithmetic for a runtime dimension `n`: the same operations.
    fn update_dyn(&mut self, n: usize, u: V, y: V) -> V {
        let (a, b, h, g) = (&self.a[..n * n], &self.b[..n], &self.h[..n], &self.l[..n]);
        let x = &self.x[..n];
        let next = &mut self.next[..n];
        let mut hx = V::ZERO + h[0] * x[0];
        for j in 1..n {
            hx += h[j] * x[j];
        }
        let r = y - hx;
        for i in 0..n {
            next[i] = a[i] * x[0];
        }
        for j in 1..n {
            let col = &a[j * n..j * n + n];
            for i in 0..n {
                next[i] = col[i] * x[j] + next[i];
            }
        }
        for i in 0..n {
            next[i] = u * b[i] + next[i];
        }
        for i in 0..n {
            next[i] = r * g[i] + next[i];
        }
        if let Some(f) = &self.forcing {
            for (i, acc) in next.iter_mut().enumerate() {
                let resp = &f.responses[i * f.terms..(i + 1) * f.terms];
                for (c, v) in f.coefs.iter().zip(resp) {
                    *acc = V::splat(c * v) + *acc;
                }
            }
        }
        r
    }
}

/// A Luenberger bank over [`LANES`] lanes, state dimension `N` (0: runtime): per observer the
/// estimate of every lane, per observer and lane the window of squared residuals and its sum.
struct LuenbergerLanes<const N: usize> {
    n: usize,
    obs: Vec<ObserverLanes>,
    /// Window length in samples.
    w: usize,
    /// Squared residuals, `[observer · w + slot]`.
    ring: Vec<V>,
    /// The slot of the next sample, `k % w`.
    slot: usize,
    /// Their sums, per observer.
    sum: Vec<V>,
    rule: LuenbergerRule,
    v: f64,
    /// Per observer, what it adds to the input and takes from the measurement (its hypothesis's
    /// additive fault), `None` when nothing.
    offsets: Vec<Option<(V, V)>>,
    /// Per observer: a frozen sensor's hypothesis (its observer not stepped; the held reading's
    /// changes counted instead, as [`crate::kinds::Held`] in the scalar path).
    held: Vec<bool>,
    /// The previous sample's measurement of every lane (`None` before the first).
    last: Option<V>,
    /// Per observer and slot, 1 where the sample rules the hypothesis out (a frozen sensor's held
    /// reading changed, a squared residual not finite), and their sums (exact small integers).
    changed: Vec<V>,
    changes: Vec<V>,
}

/// Per observer, its additive offsets splatted to every lane (`None` where they are zero, so that
/// those observers do exactly the arithmetic they do without offsets), as [`crate::bank`]'s `seen`.
pub(crate) fn lane_offsets(offsets: &[Offsets], observers: usize) -> Vec<Option<(V, V)>> {
    (0..observers)
        .map(|i| {
            offsets
                .get(i)
                .filter(|o| !o.is_zero())
                .map(|o| (V::splat(o.input), V::splat(o.output)))
        })
        .collect()
}

impl<const N: usize> LuenbergerLanes<N> {
    /// Every observer of the bank starts from the centre of the initial box, as in [`run_bank`].
    fn new(
        plant: &Plant,
        obs: &[LuenbergerObserver],
        dec: &LuenbergerDecision,
        offsets: &[Offsets],
        held: &[bool],
    ) -> Self {
        let h = plant.simulation.sample_time;
        let centre: Vec<f64> = plant.initial.centre().iter().copied().collect();
        let w = ((dec.window / h).round() as usize).max(1);
        let n = dim::<N>(obs.first().map_or(plant.n(), |o| o.n()));
        LuenbergerLanes {
            n,
            obs: obs.iter().map(|o| ObserverLanes::new(o, &centre)).collect(),
            w,
            ring: vec![V::ZERO; obs.len() * w],
            slot: 0,
            sum: vec![V::ZERO; obs.len()],
            rule: dec.rule.clone(),
            v: plant.noise[0].bound(),
            offsets: lane_offsets(offsets, obs.len()),
            held: (0..obs.len())
                .map(|i| held.get(i).copied().unwrap_or(false))
                .collect(),
            last: None,
            changed: vec![V::ZERO; obs.len() * w],
            changes: vec![V::ZERO; obs.len()],
        }
    }
}

impl<const N: usize> BankLanes for LuenbergerLanes<N> {
    fn step(&mut self, k: usize, u: &[f64; LANES], y: &[f64; LANES]) {
        let n = dim::<N>(self.n);
        debug_assert_eq!(self.slot, k % self.w);
        let slot = self.slot;
        self.slot = if slot + 1 == self.w { 0 } else { slot + 1 };
        let (u, y) = (V::new(*u), V::new(*y));
        // 1 in the lanes whose reading differs from the previous sample's (none at the first)
        let change = self.last.map_or(V::ZERO, |last| V::ONE & y.cmp_ne(last));
        let inf = V::splat(f64::INFINITY);
        for (i, o) in self.obs.iter_mut().enumerate() {
            if self.held[i] {
                // a frozen sensor's hypothesis of one output: no observer step, a squared residual
                // of 0, the change counted
                let ring = &mut self.ring[i * self.w + slot];
                self.sum[i] += V::ZERO - *ring;
                *ring = V::ZERO;
                let cell = &mut self.changed[i * self.w + slot];
                self.changes[i] = self.changes[i] + change - *cell;
                *cell = change;
                continue;
            }
            let (u, y) = match self.offsets[i] {
                Some((c, b)) => (u + c, y - b),
                None => (u, y),
            };
            let r = o.step::<N>(n, u, y);
            let rr = r * r;
            // a square that is not finite (a huge reading) rules the hypothesis out for the window
            // instead of entering the sum, as in the scalar path: 0 there, the lane counted
            let finite = rr.cmp_lt(inf);
            let rr = rr & finite;
            let out = V::ONE - (V::ONE & finite);
            let ring = &mut self.ring[i * self.w + slot];
            self.sum[i] += rr - *ring;
            *ring = rr;
            let cell = &mut self.changed[i * self.w + slot];
            self.changes[i] = self.changes[i] + out - *cell;
            *cell = out;
        }
        self.last = Some(y);
    }

    fn decide(&mut self, k: usize, lane_: usize) -> Option<usize> {
        let count = (k + 1).min(self.w) as f64;
        let sums = self.sum.iter().zip(&self.changes).map(|(s, c)| {
            if lane(c, lane_) > 0.0 {
                f64::INFINITY
            } else {
                lane(s, lane_)
            }
        });
        luenberger_decision(&self.rule, sums, count, self.v)
    }
}
