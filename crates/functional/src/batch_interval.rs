//! Interval and Tang interval banks in lanes: [`LANES`] runs of a bank advanced together, each
//! observer of the bank as one [`BoundingLanes`] ([`IntervalLanes`], [`TangLanes`]: the observer's
//! own step, generic over one run or four), the bank's rejections, re-initialisations, guards and
//! decisions kept per lane exactly as [`crate::bank::run_bank`] keeps them for one run.
//!
//! # Bit-identity
//! The observers' lanes compute their runs' bounds and verdicts bit for bit (see
//! [`BoundingLanes`]); a lane's restart box is the scalar path's ([`crate::bank::restart_box`] on
//! the lane's bounds, or the one consistent observer's box with `reinit = "from-consistent"`), set
//! by the scalar observer's own reset code on that lane; the decision rule is the scalar path's
//! ([`crate::bank::interval_decision`]). So a block gives, run by run, the decisions of `run_bank`.
//!
//! # What falls back
//! Blocks with trajectories of different lengths or a non-finite input or measurement (whose
//! samples the scalar observers refuse) run one trajectory at a time, as for the Luenberger bank.
//! Every reinit policy, guard, rule, harmonic setting and state dimension runs in lanes.

use dyndiag_observers::{
    BoundingLanes, BoundingObserver, IntervalLanes, IntervalObserver, TangLanes, TangObserver,
};
use dyndiag_plant::{IntervalDecision, Plant, Reinit};
use nalgebra::DVector;
use wide::{CmpEq, f64x4};

use crate::bank::{BankDesign, BankRun, decision_instants, run_bank_d0};
use crate::batch::{BankLanes, LANES, run_lanes};
use crate::batch::{lane_offsets, lanes_fit};
use crate::kinds::interval::{interval_decision, restart_box};
use crate::scenario::{Offsets, Trajectory};

/// An interval bank (one bounding observer per hypothesis) over [`LANES`] lanes.
struct IntervalBankLanes<L> {
    obs: Vec<L>,
    reinit: Reinit,
    rule: dyndiag_plant::IntervalRule,
    /// `reinit_guard` in samples.
    guard_len: usize,
    /// The initial box.
    x_lo: DVector<f64>,
    x_hi: DVector<f64>,
    /// Per observer and lane: rejected since the previous decision instant; in its guard until.
    rejected: Vec<[bool; LANES]>,
    guarded_until: Vec<[usize; LANES]>,
    /// Per observer: the lanes in which this sample's measurement is consistent.
    cons: Vec<u32>,
    /// Per observer, its additive offsets in every lane (`None`: none), as [`crate::bank`]'s `seen`.
    offsets: Vec<Option<(f64x4, f64x4)>>,
    /// Per observer: one lane's bounds.
    lo: Vec<Vec<f64>>,
    hi: Vec<Vec<f64>>,
    /// Per observer: a frozen sensor's hypothesis of one output (not stepped, no box: consistent
    /// in the lanes whose reading repeats the previous one, as [`crate::kinds::Held`]).
    held: Vec<bool>,
    /// The previous sample's measurement of every lane (`None` before the first).
    last: Option<f64x4>,
}

impl<L: BoundingLanes> IntervalBankLanes<L> {
    /// Every observer reset to the initial box (as in [`run_bank`]), then put in lanes by `lanes`;
    /// `None` when some observer cannot be (several inputs or outputs).
    fn new<O: BoundingObserver + Clone>(
        plant: &Plant,
        (obs, offsets, held): (&[O], &[Offsets], &[bool]),
        dec: &IntervalDecision,
        lanes: impl Fn(&O) -> Option<L>,
    ) -> Option<Self> {
        let x_lo = DVector::from_vec(plant.initial.lo.clone());
        let x_hi = DVector::from_vec(plant.initial.hi.clone());
        let n = x_lo.len();
        let obs: Vec<L> = obs
            .iter()
            .map(|o| {
                let mut o = o.clone();
                let _ = o.reset(&x_lo, &x_hi);
                lanes(&o)
            })
            .collect::<Option<_>>()?;
        let m = obs.len();
        Some(IntervalBankLanes {
            obs,
            reinit: dec.reinit,
            rule: dec.rule,
            guard_len: (dec.reinit_guard / plant.simulation.sample_time).round() as usize,
            x_lo,
            x_hi,
            rejected: vec![[false; LANES]; m],
            guarded_until: vec![[0; LANES]; m],
            cons: vec![0; m],
            offsets: lane_offsets(offsets, m),
            lo: vec![vec![0.0; n]; m],
            hi: vec![vec![0.0; n]; m],
            held: (0..m).map(|i| held.get(i).copied().unwrap_or(false)).collect(),
            last: None,
        })
    }

    /// The re-initialisations of lane `l` after sample `k`, as in [`run_bank`].
    fn reinit_lane(&mut self, k: usize, l: usize) {
        let bit = 1 << l;
        let m = self.obs.len();
        let mut consistent = (0..m).filter(|&i| self.cons[i] & bit != 0);
        let (first, second) = (consistent.next(), consistent.next());
        let all = (0..m).all(|i| self.cons[i] & bit != 0);
        // the observers to restart: the inconsistent ones but a frozen sensor's (which has no box)
        let restart = (0..m).any(|i| !self.held[i] && self.cons[i] & bit == 0);
        if self.reinit == Reinit::FromConsistent
            && let (Some(c), None) = (first, second)
            && !all
            && !self.held[c]
        {
            self.obs[c].lane_bounds(l, &mut self.lo[c], &mut self.hi[c]);
            let lo = DVector::from_column_slice(&self.lo[c]);
            let hi = DVector::from_column_slice(&self.hi[c]);
            self.reset_rejected(k, l, &lo, &hi);
        } else if self.reinit != Reinit::Never && restart {
            for (i, o) in self.obs.iter().enumerate() {
                o.lane_bounds(l, &mut self.lo[i], &mut self.hi[i]);
            }
            let (lo, hi) = restart_box(
                (&self.x_lo, &self.x_hi),
                self.lo
                    .iter()
                    .zip(&self.hi)
                    .zip(&self.held)
                    .filter(|(_, held)| !**held)
                    .map(|((l, h), _)| (l.as_slice(), h.as_slice())),
            );
            self.reset_rejected(k, l, &lo, &hi);
        }
    }

    /// Restart lane `l` of every observer inconsistent at sample `k` (but a frozen sensor's) from
    /// `[lo, hi]`, guarded.
    fn reset_rejected(&mut self, k: usize, l: usize, lo: &DVector<f64>, hi: &DVector<f64>) {
        for (i, o) in self.obs.iter_mut().enumerate() {
            if self.cons[i] & (1 << l) == 0 && !self.held[i] {
                let _ = o.reset_lane(l, lo, hi);
                self.guarded_until[i][l] = k + self.guard_len;
            }
        }
    }
}

impl<L: BoundingLanes> BankLanes for IntervalBankLanes<L> {
    fn step(&mut self, k: usize, u: &[f64; LANES], y: &[f64; LANES]) {
        let (u, y) = (f64x4::new(*u), f64x4::new(*y));
        let every = (1u32 << LANES) - 1;
        let mut any_inconsistent = 0;
        // the lanes whose reading repeats the previous one (every lane at the first sample)
        let repeats = self.last.map_or(every, |last| y.cmp_eq(last).move_mask() as u32);
        for (i, o) in self.obs.iter_mut().enumerate() {
            let c = if self.held[i] {
                repeats
            } else {
                let (u, y) = match self.offsets[i] {
                    Some((c, b)) => (u + c, y - b),
                    None => (u, y),
                };
                o.step(u, y).consistent
            };
            self.cons[i] = c;
            for (l, r) in self.rejected[i].iter_mut().enumerate() {
                *r |= c & (1 << l) == 0;
            }
            any_inconsistent |= every & !c;
        }
        for l in (0..LANES).filter(|l| any_inconsistent & (1 << l) != 0) {
            self.reinit_lane(k, l);
        }
        self.last = Some(y);
    }

    fn decide(&mut self, k: usize, lane: usize) -> Option<usize> {
        let decided = interval_decision(
            &self.rule,
            (0..self.obs.len()).filter(|&i| !self.rejected[i][lane] && k >= self.guarded_until[i][lane]),
        );
        // A rejection lasts until the next instant, unless nothing re-initialises the observer.
        if self.reinit != Reinit::Never {
            for r in &mut self.rejected {
                r[lane] = false;
            }
        }
        decided
    }
}

/// An interval bank over a block of trajectories, [`LANES`] at a time: for every `trajs[i]` the
/// result of `run_bank(plant, design, &trajs[i], false)`, bit for bit, when
/// [`crate::batch::lanes_fit`] (`None` otherwise). A chunk of lanes with a non-finite input or
/// measurement runs one trajectory at a time.
///
/// Complexity: `O(trajectories · samples · hypotheses · n²)` as the scalar path, with the
/// per-lane arithmetic vectorised (the Tang observer's stored sums gathered per lane); the
/// re-initialisations are scalar, `O(hypotheses · n²)` per lane that has one.
pub(crate) fn interval_block(
    plant: &Plant,
    design: &BankDesign,
    (obs, dec, held): (&[IntervalObserver], &IntervalDecision, &[bool]),
    trajs: &[Trajectory],
) -> Option<Vec<BankRun>> {
    block(plant, design, trajs, |lanes, instants| {
        IntervalBankLanes::new(plant, (obs, &design.offsets, held), dec, IntervalLanes::new)
            .and_then(|mut bank| run_lanes(&mut bank, lanes, instants, dec.undetermined))
    })
}

/// [`interval_block`] of a Tang interval bank ([`TangLanes`]).
pub(crate) fn tang_block(
    plant: &Plant,
    design: &BankDesign,
    (obs, dec): (&[TangObserver], &IntervalDecision),
    trajs: &[Trajectory],
) -> Option<Vec<BankRun>> {
    block(plant, design, trajs, |lanes, instants| {
        IntervalBankLanes::new(plant, (obs, &design.offsets, &[]), dec, |o| {
            Some(TangLanes::new(o))
        })
        .and_then(|mut bank| run_lanes(&mut bank, lanes, instants, dec.undetermined))
    })
}

/// The block's chunks of [`LANES`] through `lanes` (a chunk it refuses one trajectory at a time).
fn block(
    plant: &Plant,
    design: &BankDesign,
    trajs: &[Trajectory],
    mut lanes: impl FnMut(&[&Trajectory; LANES], (usize, usize)) -> Option<Vec<BankRun>>,
) -> Option<Vec<BankRun>> {
    if !lanes_fit(plant, trajs) {
        return None;
    }
    let h = plant.simulation.sample_time;
    let instants = decision_instants(&design.bank.decision, h, trajs[0].t.len());
    let mut out = Vec::with_capacity(trajs.len());
    for chunk in trajs.chunks(LANES) {
        // A short block is filled with its first trajectory, whose results are dropped.
        let chunk_lanes: [&Trajectory; LANES] =
            std::array::from_fn(|l| &chunk[if l < chunk.len() { l } else { 0 }]);
        match lanes(&chunk_lanes, instants) {
            Some(runs) => out.extend(runs.into_iter().take(chunk.len())),
            None => out.extend(chunk.iter().map(|t| run_bank_d0(plant, design, t, false))),
        }
    }
    Some(out)
}
