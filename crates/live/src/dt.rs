//! The diagnostic tool (DT) at run time: licenses periods, injects every chain's test words with the
//! input data, checks every response against its reference as it arrives, decides which modules are
//! down (the one decision that depends on time, and whose consequences are never an alarm), and turns
//! failures into a syndrome and a localisation.
//!
//! The semantics and the argument that a fault-free run cannot raise an addressing alarm are in
//! `docs/runtime.md`. In brief: a module fires a period only on causal evidence (the frames of its
//! senders, or the DT's announcement that a sender is down), so in a run where no module is declared
//! down every module applies exactly the words of the lock-step schedule, whose responses are the
//! model's references; when a module *is* declared down, every wave it may have disturbed is voided
//! (not compared), and the chains through it restart their tests from the zero state when it comes
//! back (an [`Event::Epoch`]).

use std::collections::{BTreeMap, BTreeSet};

use dyndiag_parallel::localise::{edge_signatures, localise, module_signatures};
use dyndiag_parallel::synth::ParallelModel;

use crate::msg::{Cause, Clock, DT_EDGE, Event, Frame, Item, Msg, Obs, ObsKind};
use crate::plan::{Peer, Plan, epoch_of};

/// A failed response.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Failure {
    /// Chain.
    pub chain: usize,
    /// The wave (injection period) whose response was wrong or missing.
    pub wave: u64,
    /// The period in which the DT noticed.
    pub period: u64,
    /// `"mismatch"` (a wrong word) or `"missing"` (a frame without the response).
    pub what: String,
}

/// A period during which a module was not waited for.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Outage {
    /// The module.
    pub module: usize,
    /// Its first period not waited for.
    pub from: u64,
    /// Its first period waited for again (`None`: never re-admitted).
    pub until: Option<u64>,
    /// `"silent"`, `"exited"` or `"starved"`.
    pub cause: String,
    /// The DT's last opened period when it decided.
    pub decided_in: u64,
}

/// Observations of one kind on one exchange: how many, the first and last sender periods.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct ObsSummary {
    /// How many periods.
    pub count: u64,
    /// The first.
    pub first: u64,
    /// The last.
    pub last: u64,
}

/// The most distinct (kind, exchange, sender) observation keys kept; further ones are counted only.
const OBS_KEYS: usize = 4096;

/// The most failures kept in detail; further ones are counted per period only.
pub const FAILURES_KEPT: usize = 1024;

/// Add the run `[f, u)` to disjoint runs in order, merging it with every run it overlaps or touches.
/// O(runs).
fn merge_run(runs: &mut Vec<(u64, u64)>, (mut f, mut u): (u64, u64)) {
    let mut out = Vec::with_capacity(runs.len() + 1);
    let mut placed = false;
    for &(a, b) in runs.iter() {
        if b < f {
            out.push((a, b));
        } else if u < a {
            if !placed {
                out.push((f, u));
                placed = true;
            }
            out.push((a, b));
        } else {
            f = f.min(a);
            u = u.max(b);
        }
    }
    if !placed {
        out.push((f, u));
    }
    *runs = out;
}

/// The DT's state.
pub struct Dt {
    plan: Plan,
    /// Per chain, per position of its test cycle: (input word, reference word, begins a test).
    cycle: Vec<Vec<(u64, u64, bool)>>,
    /// Per chain: the waves at which its test cycle restarted (ascending).
    epochs: Vec<Vec<u64>>,
    /// Per module: the next period whose frame the DT expects from it.
    pub heard: Vec<u64>,
    down: Vec<Option<(u64, Cause)>>,
    /// Every outage, in the order decided.
    pub outages: Vec<Outage>,
    /// Per chain: the start of the current run of voided waves (a module on it is down).
    void_from: Vec<Option<u64>>,
    /// Per chain: closed runs of voided waves `[from, until)`.
    pub voided: Vec<Vec<(u64, u64)>>,
    /// Per module: chains through it.
    chains_of: Vec<Vec<usize>>,
    /// The first failures seen (addressing evidence: compared responses that were wrong or absent),
    /// at most [`FAILURES_KEPT`].
    pub failures: Vec<Failure>,
    /// Failures per period in which the DT noticed them (all of them, also beyond those kept).
    pub failures_per_period: BTreeMap<u64, u64>,
    /// Chains that failed at least once.
    pub failed: BTreeSet<usize>,
    /// What modules observed about their exchanges, and what the DT observed about responses.
    pub observations: BTreeMap<(ObsKind, u32, u32), ObsSummary>,
    /// Observations beyond the 4096 distinct keys kept (counted, not kept).
    pub observations_dropped: u64,
    /// Responses compared with their references.
    pub checked: u64,
    /// Responses not compared (their wave was voided).
    pub skipped: u64,
    /// Frames from modules while they were down (discarded).
    pub late_frames: u64,
    /// Messages from modules the DT could not use (a second frame of a period, a frame out of order).
    pub malformed: u64,
    /// Periods opened (`0..open`).
    pub open: u64,
    /// Periods closed: every module that is not down has sent its frame of each.
    pub closed: u64,
    events: Vec<Event>,
    readmit: BTreeSet<usize>,
    outputs: Vec<usize>,
    inputs: Vec<usize>,
    /// Whether responses are checked (off when the system runs without the parallel model).
    pub checking: bool,
}

impl Dt {
    /// A DT for the model's tests (tests of each chain run back to back, cyclically).
    pub fn new(model: &ParallelModel, plan: &Plan) -> Self {
        let cycle: Vec<Vec<(u64, u64, bool)>> = model
            .tests
            .iter()
            .map(|tests| {
                tests
                    .iter()
                    .flat_map(|t| {
                        t.input.iter().zip(&t.reference).enumerate().map(|(k, (u, y))| {
                            (
                                u.words().first().copied().unwrap_or(0),
                                y.words().first().copied().unwrap_or(0),
                                k == 0,
                            )
                        })
                    })
                    .collect()
            })
            .collect();
        let n = plan.modules.len();
        let mut chains_of = vec![Vec::new(); n];
        for c in &model.chains {
            for &m in &c.path {
                if chains_of[m].last() != Some(&c.id) {
                    chains_of[m].push(c.id);
                }
            }
        }
        for v in &mut chains_of {
            v.sort_unstable();
            v.dedup();
        }
        let chains = cycle.len();
        Dt {
            plan: plan.clone(),
            cycle,
            epochs: vec![Vec::new(); chains],
            heard: vec![0; n],
            down: vec![None; n],
            outages: Vec::new(),
            void_from: vec![None; chains],
            voided: vec![Vec::new(); chains],
            chains_of,
            failures: Vec::new(),
            failures_per_period: BTreeMap::new(),
            failed: BTreeSet::new(),
            observations: BTreeMap::new(),
            observations_dropped: 0,
            checked: 0,
            skipped: 0,
            late_frames: 0,
            malformed: 0,
            open: 0,
            closed: 0,
            events: Vec::new(),
            readmit: BTreeSet::new(),
            outputs: model.outputs.clone(),
            inputs: model.inputs.clone(),
            checking: true,
        }
    }

    /// The output modules.
    pub fn outputs(&self) -> &[usize] {
        &self.outputs
    }

    /// Whether module `m` is currently not waited for.
    pub fn is_down(&self, m: usize) -> bool {
        self.down[m].is_some()
    }

    /// The length of one full test cycle in periods: the longest chain cycle plus its delay.
    pub fn full_cycle(&self) -> u64 {
        self.cycle
            .iter()
            .zip(&self.plan.chains)
            .map(|(c, p)| c.len() as u64 + p.delay as u64)
            .max()
            .unwrap_or(0)
    }

    fn word(&self, chain: usize, wave: u64) -> Option<(u64, u64, bool)> {
        let c = &self.cycle[chain];
        if c.is_empty() {
            return None;
        }
        let e = epoch_of(&self.epochs[chain], wave);
        Some(c[((wave - e) % c.len() as u64) as usize])
    }

    /// Open the next period: the clock every module must have before firing it (with the decisions
    /// taken since the last clock, re-admissions included) and the input frames. O(modules + chains).
    pub fn open_next(&mut self) -> (Clock, Vec<(Peer, Frame)>) {
        let p = self.open;
        if !self.readmit.is_empty() {
            let back: Vec<usize> = std::mem::take(&mut self.readmit).into_iter().collect();
            self.bring_up(&back, p);
        }
        self.open += 1;
        let clock = Clock {
            open: self.open,
            events: std::mem::take(&mut self.events),
        };
        let inputs = self
            .inputs
            .iter()
            .map(|&m| {
                let port = self.plan.nodes[m]
                    .ins
                    .last()
                    .expect("an input module has a DT in-edge");
                let mut words = vec![0u64; port.slots];
                let mut resets = vec![false; port.slots];
                for (j, c) in self.plan.chains.iter().enumerate() {
                    if c.input.0 == m {
                        if let Some((u, _, r)) = self.word(j, p) {
                            words[c.input.1] = u;
                            resets[c.input.1] = r;
                        }
                    }
                }
                let item = Item {
                    edge: DT_EDGE,
                    payload: (p as f64 * 0.1).sin(),
                    words,
                    resets,
                };
                (
                    Peer::Module(m),
                    Frame {
                        period: p,
                        items: vec![item],
                        obs: Vec::new(),
                    },
                )
            })
            .collect();
        (clock, inputs)
    }

    /// Decisions taken since the last clock that do not wait for the next period (a module declared
    /// down), as a clock of the periods already open; `None` if there are none.
    pub fn pending_clock(&mut self) -> Option<Clock> {
        (!self.events.is_empty()).then(|| Clock {
            open: self.open,
            events: std::mem::take(&mut self.events),
        })
    }

    fn observe(&mut self, o: Obs) {
        let key = (o.kind, o.edge, o.from);
        if !self.observations.contains_key(&key) && self.observations.len() >= OBS_KEYS {
            self.observations_dropped += 1;
            return;
        }
        let s = self.observations.entry(key).or_insert(ObsSummary {
            count: 0,
            first: o.period,
            last: o.period,
        });
        s.count += 1;
        s.first = s.first.min(o.period);
        s.last = s.last.max(o.period);
    }

    /// O(log outages): the closed runs of a chain are disjoint and in order (merged when pushed).
    fn is_void(&self, chain: usize, wave: u64) -> bool {
        let runs = &self.voided[chain];
        let k = runs.partition_point(|&(f, _)| f <= wave);
        self.void_from[chain].is_some_and(|f| wave >= f) || (k > 0 && wave < runs[k - 1].1)
    }

    /// Take in a message from `from` (authenticated by the transport). O(chains of the sender).
    pub fn receive(&mut self, from: Peer, msg: Msg) {
        if let (Peer::Supervisor, Msg::Exited { module }) = (from, &msg) {
            self.exited(*module as usize);
            return;
        }
        let Peer::Module(m) = from else { return };
        if m >= self.heard.len() {
            return;
        }
        match msg {
            Msg::Frame(f) => self.frame(m, f),
            Msg::Hello { .. } if self.down[m].is_some_and(|(_, c)| c != Cause::Starved) => {
                self.readmit.insert(m);
            }
            _ => {}
        }
    }

    /// The supervisor's (or thread runner's) news that module `m` has exited.
    pub fn exited(&mut self, m: usize) {
        if m < self.down.len() && self.down[m].is_none() {
            self.declare_down(m, Cause::Exited);
        }
        self.readmit.remove(&m);
    }

    fn frame(&mut self, m: usize, f: Frame) {
        if self.down[m].is_some() {
            self.late_frames += 1;
            return;
        }
        if f.period != self.heard[m] {
            // Frames to the DT travel in order, one per period, from a re-admission's period on.
            self.malformed += 1;
            return;
        }
        self.heard[m] = f.period + 1;
        for o in &f.obs {
            self.observe(*o);
        }
        if !self.checking || !self.outputs.contains(&m) {
            return;
        }
        let responses: Vec<&Item> = f.items.iter().filter(|i| i.edge == DT_EDGE).collect();
        if responses.len() > 1 {
            self.observe(Obs {
                kind: ObsKind::Extra,
                edge: DT_EDGE,
                from: m as u32,
                period: f.period,
            });
        }
        for j in 0..self.plan.chains.len() {
            let c = &self.plan.chains[j];
            if c.output.0 != m || f.period < c.delay as u64 {
                continue;
            }
            let (slot, wave) = (c.output.1, f.period - c.delay as u64);
            let Some((_, expected, _)) = self.word(j, wave) else {
                continue;
            };
            if self.is_void(j, wave) {
                self.skipped += 1;
                continue;
            }
            self.checked += 1;
            if responses.is_empty() {
                self.fail(j, wave, f.period, "missing");
            } else if responses
                .iter()
                .any(|r| r.words.get(slot).copied() != Some(expected))
            {
                self.fail(j, wave, f.period, "mismatch");
            }
        }
    }

    fn fail(&mut self, chain: usize, wave: u64, period: u64, what: &'static str) {
        self.failed.insert(chain);
        *self.failures_per_period.entry(period).or_default() += 1;
        if self.failures.len() < FAILURES_KEPT {
            self.failures.push(Failure {
                chain,
                wave,
                period,
                what: what.to_string(),
            });
        }
    }

    /// Modules that hold up the oldest open period although every input they need has been sent to
    /// them: not down, its frame of the period not received, and every module feeding it is down or has
    /// sent its frame of the period the exchange needs; in firing order. A live module waiting only for
    /// its inputs is never among them, and the first one waits for nobody (`docs/runtime.md`, step 4),
    /// so runners declare only the first down and look again. O(modules + edges).
    pub fn holding_up(&self) -> Vec<usize> {
        let p = self.closed;
        if p >= self.open {
            return Vec::new();
        }
        let mut order: Vec<usize> = (0..self.heard.len()).collect();
        order.sort_by_key(|&m| self.plan.rank[m]);
        order
            .into_iter()
            .filter(|&m| self.down[m].is_none() && self.heard[m] <= p)
            .filter(|&m| {
                self.plan.nodes[m].ins.iter().all(|port| match port.peer {
                    Peer::Dt | Peer::Supervisor => true,
                    Peer::Module(a) => {
                        let fp = if port.back { p.checked_sub(1) } else { Some(p) };
                        fp.is_none_or(|fp| self.down[a].is_some() || self.heard[a] > fp)
                    }
                })
            })
            .collect()
    }

    /// Stop waiting for module `m` (from its next period), for `cause`. Every chain through it, and
    /// through the modules this starves, is voided from the first wave it could have disturbed.
    pub fn declare_down(&mut self, m: usize, cause: Cause) {
        if self.down[m].is_some() {
            return;
        }
        let mut todo = vec![(m, cause)];
        while let Some((x, cause)) = todo.pop() {
            if self.down[x].is_some() {
                continue;
            }
            let from = self.heard[x];
            self.down[x] = Some((from, cause));
            self.outages.push(Outage {
                module: x,
                from,
                until: None,
                cause: match cause {
                    Cause::Silent => "silent",
                    Cause::Exited => "exited",
                    Cause::Starved => "starved",
                }
                .into(),
                decided_in: self.open.saturating_sub(1),
            });
            self.events.push(Event::Down {
                module: x as u32,
                from,
                cause,
            });
            for &j in &self.chains_of[x] {
                let start = from.saturating_sub(self.plan.chains[j].delay as u64);
                self.void_from[j] = Some(self.void_from[j].map_or(start, |v| v.min(start)));
            }
            // Modules whose every forward input is now down cannot fire: starved.
            for y in 0..self.heard.len() {
                if self.down[y].is_none() && self.starved(y) {
                    todo.push((y, Cause::Starved));
                }
            }
        }
    }

    fn starved(&self, y: usize) -> bool {
        let fwd: Vec<Peer> = self.plan.nodes[y]
            .ins
            .iter()
            .filter(|p| !p.back)
            .map(|p| p.peer)
            .collect();
        !fwd.is_empty()
            && fwd
                .iter()
                .all(|p| matches!(p, Peer::Module(a) if self.down[*a].is_some()))
    }

    /// Re-admit modules at period `r` (not yet opened): they and the modules no longer starved are
    /// waited for again from `r`, and every chain through them that has no module down any more
    /// restarts its tests at wave `r`.
    fn bring_up(&mut self, ms: &[usize], r: u64) {
        let mut up: Vec<usize> = ms.iter().copied().filter(|&m| self.down[m].is_some()).collect();
        let mut k = 0;
        while k < up.len() {
            let x = up[k];
            k += 1;
            self.down[x] = None;
            self.heard[x] = r;
            if let Some(o) = self
                .outages
                .iter_mut()
                .rev()
                .find(|o| o.module == x && o.until.is_none())
            {
                o.until = Some(r);
            }
            self.events.push(Event::Up {
                module: x as u32,
                from: r,
            });
            for y in 0..self.heard.len() {
                if self.down[y].is_some_and(|(_, c)| c == Cause::Starved)
                    && !self.starved(y)
                    && !up.contains(&y)
                {
                    up.push(y);
                }
            }
        }
        let chains: BTreeSet<usize> = up
            .iter()
            .flat_map(|&x| self.chains_of[x].iter().copied())
            .collect();
        for j in chains {
            let clear = self.plan_chain_modules(j).all(|x| self.down[x].is_none());
            if let (true, Some(f)) = (clear, self.void_from[j]) {
                self.void_from[j] = None;
                merge_run(&mut self.voided[j], (f, r));
                self.epochs[j].push(r);
                self.events.push(Event::Epoch {
                    chain: j as u32,
                    wave: r,
                });
            }
        }
    }

    fn plan_chain_modules(&self, j: usize) -> impl Iterator<Item = usize> + '_ {
        (0..self.chains_of.len()).filter(move |&m| self.chains_of[m].binary_search(&j).is_ok())
    }

    /// Close every period whose frames have all arrived from the modules that are not down; returns
    /// whether any closed. O(modules) per period closed.
    pub fn close_ready(&mut self) -> bool {
        let before = self.closed;
        while self.closed < self.open
            && (0..self.heard.len()).all(|m| self.down[m].is_some() || self.heard[m] > self.closed)
        {
            self.closed += 1;
        }
        self.closed > before
    }

    /// The first period in which a failure was noticed.
    pub fn first_detection(&self) -> Option<u64> {
        self.failures_per_period.keys().next().copied()
    }

    /// All failures noticed.
    pub fn failure_count(&self) -> usize {
        self.failures_per_period.values().sum::<u64>() as usize
    }

    /// Failures noticed before period `p` (false alarms if no fault was active before `p`).
    pub fn failures_before(&self, p: u64) -> usize {
        self.failures_per_period.range(..p).map(|(_, &c)| c).sum::<u64>() as usize
    }

    /// Modules declared down at some time (and never for being starved).
    pub fn silent(&self) -> BTreeMap<usize, u64> {
        let mut out = BTreeMap::new();
        for o in self.outages.iter().filter(|o| o.cause != "starved") {
            out.entry(o.module).or_insert(o.decided_in);
        }
        out
    }

    /// Suspects for the syndrome (the failed chains): the exchanges that fail exactly these chains; if
    /// none, the exchanges whose chains all failed, with the largest signature (the best single
    /// explanation); and the modules that fail exactly these chains, or were declared down.
    pub fn suspects(&self, model: &ParallelModel) -> (Vec<(usize, usize)>, Vec<usize>) {
        let failed: Vec<usize> = self.failed.iter().copied().collect();
        let silent = self.silent();
        if failed.is_empty() {
            return (Vec::new(), silent.keys().copied().collect());
        }
        let l = localise(model, &failed);
        let mut edges = l.edges.clone();
        if edges.is_empty() {
            let sigs = edge_signatures(model);
            let best = l.partial.iter().map(|&e| sigs[e].len()).max().unwrap_or(0);
            edges = l
                .partial
                .iter()
                .copied()
                .filter(|&e| sigs[e].len() == best)
                .collect();
        }
        let mut modules = l.modules.clone();
        if modules.is_empty() {
            let sigs = module_signatures(model);
            let set: BTreeSet<usize> = failed.iter().copied().collect();
            modules = (0..model.modules.len())
                .filter(|&m| !sigs[m].is_empty() && sigs[m].iter().all(|c| set.contains(c)))
                .filter(|&m| sigs[m].len() == set.len())
                .collect();
        }
        for &m in silent.keys() {
            if !modules.contains(&m) {
                modules.push(m);
            }
        }
        (edges.into_iter().map(|e| model.edges[e]).collect(), modules)
    }
}

#[cfg(test)]
mod tests {
    use super::merge_run;

    #[test]
    fn runs_merge_into_disjoint_ordered_runs() {
        let mut runs = Vec::new();
        for r in [(24, 26), (10, 12), (21, 27), (30, 31), (12, 13), (0, 1), (26, 30)] {
            merge_run(&mut runs, r);
            assert!(runs.windows(2).all(|w| w[0].1 < w[1].0), "{runs:?}");
        }
        assert_eq!(runs, vec![(0, 1), (10, 13), (21, 31)]);
    }
}
