//! A software module at run time: its regular computation, the embedded parallel-model core, and the
//! causal firing rule of `docs/runtime.md`.
//!
//! A module fires period `P` when the DT has opened `P` and, for every in-exchange, it holds the
//! sender's *frame* of the period the exchange needs (`P`, or `P − 1` on a back edge) — or the DT has
//! announced that the sender is down for that period. A frame is sent every period to every
//! out-neighbour, empty if nothing is sent, so a missing message is known to be missing without a
//! timeout. Nothing here depends on time.

use std::collections::BTreeMap;

use dyndiag_embed::{Core, Image, Layout};

use crate::msg::{Clock, DT_EDGE, Event, Frame, Item, NodeStats, Obs, ObsKind};
use crate::plan::{NodePlan, Peer};

/// Injected misbehaviour of this module's exchanges (see [`crate::faults`]).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct NodeFaults {
    /// Out-edges (graph edge ids) whose messages are not sent, from a period on.
    pub lost: Vec<(usize, u64)>,
    /// Out-edges whose messages go to another module instead, from a period on.
    pub misroute: Vec<(usize, usize, u64)>,
    /// Out-edges whose messages are sent twice, from a period on.
    pub duplicate: Vec<(usize, u64)>,
    /// In-edges whose messages are replaced by the data of another module: `(edge, impostor, from,
    /// lag)`; the impostor sends a copy of its own first out-message labelled as this edge, and this
    /// module ignores the real sender's; with `lag` it reads the impostor's frame of the period before
    /// (the impostor fires later in the firing order).
    pub take_from: Vec<(usize, usize, u64, bool)>,
    /// Edges this module must forge as impostor: `(edge, victim module, from)`.
    pub impersonate: Vec<(usize, usize, u64)>,
    /// Stop working (crash) at this period.
    pub crash: Option<u64>,
    /// Stall before firing this period, until the DT has declared the module down; then resume.
    pub stall: Option<u64>,
}

fn active(list: &[(usize, u64)], edge: usize, period: u64) -> bool {
    list.iter().any(|&(e, p)| e == edge && period >= p)
}

/// A received frame and which of its items some in-exchange used.
struct Held {
    items: Vec<Item>,
    used: Vec<bool>,
}

/// How far beyond the latest period the DT opened a frame may be: the DT opens at most
/// [`crate::live::MAX_WINDOW`] periods ahead of the last closed one, and a module's clock lags the
/// DT's by less than that; a frame further ahead is malformed.
const FUTURE: u64 = 4 * crate::live::MAX_WINDOW;

/// The most frames a module holds at once from one sender (more than the [`FUTURE`] horizon and the
/// look-back allow, so never a needed one); a faulty sender cannot make it hold more (its excess is
/// dropped and counted as late), and cannot crowd out the frames of other senders.
const HELD_PER_SENDER: usize = 2 * FUTURE as usize + 64;

/// Periods this module skipped when re-admitted, remembered so that frames of them arriving later are
/// dropped silently (the most recent ones; older ones can no longer arrive in practice and would only
/// be counted as late).
const SKIPS_KEPT: usize = 16;

/// How many periods back an in-exchange can read: one over a back edge, one more for an impostor
/// that fires after its victim (a wrong-source fault, [`NodeFaults::take_from`]).
const LOOKBACK: u64 = 2;

/// The run-time state of one module.
pub struct Node {
    /// The module's id.
    pub id: usize,
    plan: NodePlan,
    layout: Layout,
    state: Vec<u64>,
    model_on: bool,
    faults: NodeFaults,
    /// Frames received and not done with: (sender, sender's period) → items.
    frames: BTreeMap<(Peer, u64), Held>,
    /// The next period to fire.
    pub next: u64,
    /// Periods opened by the DT (`0..open`).
    open: u64,
    /// Per sender: intervals `[from, until)` of its periods not waited for (announced by the DT).
    down: BTreeMap<usize, Vec<(u64, u64)>>,
    /// Declared down by the DT: fires nothing until an `Up` for itself.
    pub halted: bool,
    stalled: bool,
    /// Whether the injected stall was under way when the module was declared down.
    was_stalling: bool,
    /// Periods `[from, until)` this module skipped when it was re-admitted.
    skipped: Vec<(u64, u64)>,
    /// Per hosted chain: the waves at which its test cycle restarted.
    epochs: BTreeMap<usize, Vec<u64>>,
    /// Observations for the next frame to the DT.
    obs: Vec<Obs>,
    /// Counters.
    pub stats: NodeStats,
}

/// What a module does after taking a clock.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reply {
    /// Nothing to say.
    None,
    /// Tell the DT it is alive (it was declared down while it was not): [`crate::msg::Msg::Hello`].
    Hello(u64),
}

impl Node {
    /// A module from its plan; `model_on = false` runs the regular computation only (for overhead
    /// measurements). Panics only if `plan.image` is not a valid module image ([`crate::plan::Plan`]
    /// builds valid ones).
    pub fn new(id: usize, plan: NodePlan, model_on: bool, faults: NodeFaults) -> Self {
        let image = Image::parse(&plan.image).expect("images built by Plan are valid");
        let layout = image.layout();
        let state = vec![0; image.state_words()];
        let epochs = plan.links.iter().map(|&(j, _)| (j, Vec::new())).collect();
        Node {
            id,
            plan,
            layout,
            state,
            model_on,
            faults,
            frames: BTreeMap::new(),
            next: 0,
            open: 0,
            down: BTreeMap::new(),
            halted: false,
            stalled: false,
            was_stalling: false,
            skipped: Vec::new(),
            epochs,
            obs: Vec::new(),
            stats: NodeStats::default(),
        }
    }

    /// Whether the module has crashed by period `p`.
    pub fn crashed(&self, p: u64) -> bool {
        self.faults.crash.is_some_and(|c| p >= c)
    }

    /// Whether the module is holding back (an injected stall) until it is declared down.
    pub fn stalling(&self) -> bool {
        !self.stalled && self.faults.stall.is_some_and(|s| self.next >= s) && !self.halted
    }

    /// The sender and period of the frame in-exchange `k` needs for period `p` (`None`: nothing needed:
    /// a back edge in period 0).
    fn source(&self, k: usize, p: u64) -> Option<(Peer, u64)> {
        let port = &self.plan.ins[k];
        let fp = if port.back { p.checked_sub(1)? } else { p };
        let Some(e) = port.edge else {
            return Some((Peer::Dt, fp));
        };
        // The impostor's frame of the period it is read from (one earlier with `lag`), once it forges.
        let forged = self.faults.take_from.iter().find_map(|&(fe, imp, from, lag)| {
            let ip = if lag { fp.checked_sub(1)? } else { fp };
            (fe == e && ip >= from).then_some((Peer::Module(imp), ip))
        });
        Some(forged.unwrap_or((port.peer, fp)))
    }

    /// Whether `sender`'s frame of period `fp` is waited for (the DT always is).
    fn waited(&self, sender: Peer, fp: u64) -> bool {
        match sender {
            Peer::Dt | Peer::Supervisor => true,
            Peer::Module(a) => !self
                .down
                .get(&a)
                .is_some_and(|iv| iv.iter().any(|&(f, u)| f <= fp && fp < u)),
        }
    }

    fn needed(&self, sender: Peer, fp: u64) -> bool {
        (fp..=fp.saturating_add(LOOKBACK))
            .filter(|&p| p >= self.next)
            .any(|p| (0..self.plan.ins.len()).any(|k| self.source(k, p) == Some((sender, fp))))
    }

    /// Take in a frame from `sender` (authenticated by the transport). O(log frames + in-exchanges).
    pub fn receive(&mut self, sender: Peer, frame: Frame) {
        self.stats.exchanges += frame.items.len() as u64;
        let fp = frame.period;
        let key = (sender, fp);
        if self.frames.contains_key(&key) {
            // One frame per sender and period: a second one is not the protocol.
            self.stats.malformed += 1;
            return;
        }
        if fp > self.open.saturating_add(FUTURE) {
            // No sender can be that far ahead of the DT's clock: not the protocol.
            self.stats.malformed += 1;
            return;
        }
        if !self.needed(sender, fp) && fp < self.next {
            if self.skipped.iter().any(|&(f, u)| f <= fp && fp < u) {
                // For a period this module skipped when it was re-admitted: nothing to report.
                self.stats.late += 1;
                return;
            }
            let source = (0..self.plan.ins.len()).any(|k| {
                (fp..=fp.saturating_add(LOOKBACK))
                    .any(|q| self.source(k, q).is_some_and(|(s, _)| s == sender))
            });
            if !source {
                // From a module this one does not read: misaddressed traffic.
                let used = vec![false; frame.items.len()];
                self.misaddressed(key, &frame.items, &used);
                return;
            }
            // For a period already fired. Reported as late when the DT had declared its sender down
            // (the protocol's meaning of late); otherwise only counted.
            self.stats.late += 1;
            if let (Peer::Module(a), false) = (sender, self.waited(sender, fp)) {
                let edge = self
                    .plan
                    .ins
                    .iter()
                    .find(|p| p.peer == sender)
                    .and_then(|p| p.edge)
                    .map_or_else(|| frame.items.first().map_or(DT_EDGE, |i| i.edge), |e| e as u32);
                self.obs.push(Obs {
                    kind: ObsKind::Late,
                    edge,
                    from: a as u32,
                    period: fp,
                });
            }
            return;
        }
        let held = self
            .frames
            .range((sender, 0)..=(sender, u64::MAX))
            .take(HELD_PER_SENDER)
            .count();
        if held >= HELD_PER_SENDER {
            // Far more than the pipeline holds: the sender misbehaves. Dropped, counted as late.
            self.stats.late += 1;
            return;
        }
        let used = vec![false; frame.items.len()];
        self.frames.insert(
            key,
            Held {
                items: frame.items,
                used,
            },
        );
    }

    /// Apply a clock of the DT. Events are applied in order; O(events · log).
    pub fn clock(&mut self, c: &Clock) -> Reply {
        self.open = self.open.max(c.open);
        let mut reply = Reply::None;
        let me = self.id as u32;
        for &ev in &c.events {
            match ev {
                Event::Down { module, cause, .. } if module == me => {
                    // An injected stall lasts until the module is declared down for it (silent), not
                    // for being starved.
                    if cause != crate::msg::Cause::Starved {
                        self.was_stalling = self.stalling();
                    }
                    self.halted = true;
                    if cause != crate::msg::Cause::Starved {
                        reply = Reply::Hello(self.next);
                    }
                }
                Event::Down { module, from, .. } => {
                    self.down
                        .entry(module as usize)
                        .or_default()
                        .push((from, u64::MAX));
                }
                Event::Up { module, from } if module == me => {
                    self.halted = false;
                    if std::mem::take(&mut self.was_stalling) {
                        self.stalled = true; // the injected stall is over
                    }
                    if from > self.next {
                        self.skipped.push((self.next, from));
                        if self.skipped.len() > SKIPS_KEPT {
                            self.skipped.remove(0);
                        }
                        self.next = from;
                        // What was held for the skipped periods is dropped without a word: the DT
                        // voided those waves, and nothing in them was misaddressed.
                        let stale: Vec<(Peer, u64)> = self
                            .frames
                            .keys()
                            .filter(|&&(s, fp)| fp < from && !self.needed(s, fp))
                            .copied()
                            .collect();
                        for k in stale {
                            self.frames.remove(&k);
                            self.stats.late += 1;
                        }
                    }
                }
                Event::Up { module, from } => {
                    if let Some(iv) = self.down.get_mut(&(module as usize)) {
                        if let Some(last) = iv.last_mut() {
                            if last.1 == u64::MAX {
                                last.1 = from;
                            }
                        }
                    }
                }
                Event::Epoch { chain, wave } => {
                    if let Some(e) = self.epochs.get_mut(&(chain as usize)) {
                        e.push(wave);
                    }
                }
            }
        }
        // Outages that ended before anything still to be fired can look back to are forgotten.
        let horizon = self.next.saturating_sub(LOOKBACK);
        for iv in self.down.values_mut() {
            iv.retain(|&(_, until)| until > horizon);
        }
        self.down.retain(|_, iv| !iv.is_empty());
        if self.halted {
            // Frames of periods before the DT's open one can never be needed again: a re-admission
            // starts at a period not yet opened.
            let keep = self.open.saturating_sub(LOOKBACK);
            self.frames.retain(|&(_, fp), _| fp >= keep);
        }
        reply
    }

    /// Whether period `self.next` can be fired: opened, not halted, and every in-exchange has the frame
    /// it needs or its sender is not waited for. O(in-exchanges · log).
    pub fn ready(&self) -> bool {
        if self.halted || self.next >= self.open || self.stalling() {
            return false;
        }
        (0..self.plan.ins.len()).all(|k| match self.source(k, self.next) {
            None => true,
            Some((s, fp)) => self.frames.contains_key(&(s, fp)) || !self.waited(s, fp),
        })
    }

    fn links_epochs(&self, l: usize) -> &[u64] {
        self.epochs
            .get(&self.plan.links[l].0)
            .map_or(&[][..], |v| v.as_slice())
    }

    /// Fire period `self.next`: apply what arrived, compute, and return the frames to send — one per
    /// out-neighbour and per other addressee, the DT's (responses and observations) last. O(exchanges
    /// · slots · d).
    pub fn fire(&mut self) -> Vec<(Peer, Frame)> {
        let p = self.next;
        self.next += 1;
        let image = Image::with_layout(&self.plan.image, self.layout).expect("own image");
        let mut state = std::mem::take(&mut self.state);
        let mut core = Core::resume(image, &mut state).expect("own state");
        let mut sum = 0.0;
        let mut count = 0.0;
        let mut updated = vec![false; self.plan.links.len()];
        for k in 0..self.plan.ins.len() {
            let Some((s, fp)) = self.source(k, p) else {
                continue;
            };
            let label = self.plan.ins[k].edge.map_or(DT_EDGE, |e| e as u32);
            let waited = self.waited(s, fp);
            let Some(mut held) = self.frames.remove(&(s, fp)) else {
                continue; // not waited for: the sender is down
            };
            let mut copies = 0;
            for (it, used) in held.items.iter().zip(held.used.iter_mut()) {
                if it.edge != label {
                    continue;
                }
                *used = true;
                sum += it.payload;
                count += 1.0;
                if self.model_on {
                    // Genuine items always fit; another is cut or padded to the exchange's slots.
                    let slots = self.plan.ins[k].slots;
                    let mut words = it.words.clone();
                    let mut resets = it.resets.clone();
                    words.resize(slots, 0);
                    resets.resize(slots, false);
                    if copies > 0 {
                        // A repeated exchange is the same session executed again: the state is not
                        // zeroed a second time (the model's duplicated session).
                        resets.iter_mut().for_each(|r| *r = false);
                    } else if let Ok(ls) = core.image().in_slots(k) {
                        // Zero the links whose test begins with this wave, by the schedule.
                        for (r, &l) in resets.iter_mut().zip(ls) {
                            let l = l as usize;
                            *r |= self.plan.schedule[l].resets_at(p, self.links_epochs(l));
                            updated[l] = true;
                        }
                    }
                    let _ = core.receive(k, &words, &resets);
                }
                copies += 1;
            }
            self.frames.insert((s, fp), held);
            if let (Peer::Module(a), true) = (s, waited) {
                let kind = match copies {
                    0 => Some(ObsKind::Absent),
                    1 => None,
                    _ => Some(ObsKind::Extra),
                };
                if let Some(kind) = kind {
                    self.obs.push(Obs {
                        kind,
                        edge: label,
                        from: a as u32,
                        period: fp,
                    });
                }
            }
        }
        // A link whose test begins now but whose word did not come starts from zero all the same.
        if self.model_on {
            for (l, &done) in updated.iter().enumerate() {
                if !done && self.plan.schedule[l].resets_at(p, self.links_epochs(l)) {
                    let _ = core.zero(l);
                }
            }
        }
        // The regular computation: a weighted mean of the inputs, as a stand-in for the module's algorithm.
        let payload = if count > 0.0 {
            0.5 * sum / count + self.id as f64
        } else {
            self.id as f64
        };
        let mut sent: Vec<(Peer, Item)> = Vec::with_capacity(self.plan.outs.len() + 1);
        for (k, port) in self.plan.outs.iter().enumerate() {
            let mut words = vec![0u64; if self.model_on { port.slots } else { 0 }];
            let mut resets = vec![false; words.len()];
            if self.model_on {
                let _ = core.send(k, &mut words, &mut resets);
            }
            let item = Item {
                edge: port.edge.map_or(DT_EDGE, |e| e as u32),
                payload,
                words,
                resets,
            };
            let Some(e) = port.edge else {
                sent.push((port.peer, item));
                continue;
            };
            if active(&self.faults.lost, e, p) {
                continue;
            }
            if let Some(&(_, c, _)) = self
                .faults
                .misroute
                .iter()
                .find(|&&(fe, _, from)| fe == e && p >= from)
            {
                sent.push((Peer::Module(c), item));
                continue;
            }
            if active(&self.faults.duplicate, e, p) {
                sent.push((port.peer, item.clone()));
            }
            sent.push((port.peer, item));
        }
        self.state = state;
        // Forge items for wrong-source faults: a copy of our first out-item, relabelled.
        for &(e, victim, from) in &self.faults.impersonate {
            if p >= from {
                if let Some((_, first)) = sent.first().cloned() {
                    sent.push((
                        Peer::Module(victim),
                        Item {
                            edge: e as u32,
                            ..first
                        },
                    ));
                }
            }
        }
        self.retire(p);
        // One frame per addressee: every out-neighbour gets one, empty or not; the DT's goes last.
        let mut frames: Vec<(Peer, Frame)> = Vec::new();
        let mut add = |to: Peer, item: Option<Item>| {
            let i = match frames.iter().position(|(t, _)| *t == to) {
                Some(i) => i,
                None => {
                    frames.push((
                        to,
                        Frame {
                            period: p,
                            items: Vec::new(),
                            obs: Vec::new(),
                        },
                    ));
                    frames.len() - 1
                }
            };
            frames[i].1.items.extend(item);
        };
        for port in &self.plan.outs {
            if port.peer != Peer::Dt {
                add(port.peer, None);
            }
        }
        // An impostor addresses its victim every period, forged item or not: the frame is the
        // victim's evidence (a wrong source never makes it wait).
        for &(_, victim, from) in &self.faults.impersonate {
            if p >= from {
                add(Peer::Module(victim), None);
            }
        }
        for (to, item) in sent {
            add(to, Some(item));
        }
        let mut dt_frame = match frames.iter().position(|(t, _)| *t == Peer::Dt) {
            Some(i) => frames.remove(i).1,
            None => Frame {
                period: p,
                items: Vec::new(),
                obs: Vec::new(),
            },
        };
        dt_frame.obs = std::mem::take(&mut self.obs);
        frames.push((Peer::Dt, dt_frame));
        frames
    }

    /// Drop the frames no period after `p` can need (those of periods before `p + 1 − LOOKBACK`),
    /// reporting items no in-exchange used as misaddressed. O(frames held).
    fn retire(&mut self, p: u64) {
        let old: Vec<(Peer, u64)> = self
            .frames
            .keys()
            .filter(|k| k.1.saturating_add(LOOKBACK) <= p)
            .copied()
            .collect();
        for key in old {
            if let (Some(h), Peer::Module(_)) = (self.frames.remove(&key), key.0) {
                self.misaddressed(key, &h.items, &h.used);
            }
        }
    }

    fn misaddressed(&mut self, (s, fp): (Peer, u64), items: &[Item], used: &[bool]) {
        let Peer::Module(a) = s else { return };
        for (it, _) in items.iter().zip(used).filter(|(_, u)| !**u) {
            self.obs.push(Obs {
                kind: ObsKind::Misaddressed,
                edge: it.edge,
                from: a as u32,
                period: fp,
            });
        }
    }
}
