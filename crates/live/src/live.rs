//! Running the system: a deterministic lock-step simulation (the reference), threads over channels
//! (`inproc`), or OS processes over authenticated UDP (`udp`, [`crate::process`]); the DT is its own
//! thread or process. The protocol is the same on every transport (`docs/runtime.md`).

use std::collections::{BTreeMap, VecDeque};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use dyndiag_parallel::synth::ParallelModel;
use dyndiag_rng::SplitMix64;

use crate::dt::Dt;
use crate::faults::FaultSpec;
use crate::msg::{Cause, Msg, NodeStats};
use crate::node::{Node, Reply};
use crate::plan::{Peer, Plan};
use crate::report::{Report, Traffic};

/// The largest pipelining window: periods the DT may open beyond the last closed one.
pub const MAX_WINDOW: u64 = 256;

/// Settings of a live run.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct LiveConfig {
    /// Periods to run.
    pub periods: u64,
    /// Seed of the random delays and orderings.
    pub seed: u64,
    /// Largest random delay before each send, in microseconds (0: none).
    pub jitter_us: u64,
    /// Periods the DT may open ahead of the last closed one (pipelining; taken in `1..=MAX_WINDOW`).
    pub window: u64,
    /// A module that holds up a period although every input it needs has been sent to it is declared
    /// down after this long (ms). The only timeout of the protocol: its consequence is an outage and
    /// voided tests, never an alarm (`docs/runtime.md`).
    pub stall_timeout_ms: u64,
    /// Whether the parallel model runs (off: regular traffic only, for overhead measurements).
    pub model: bool,
}

/// The most periods a live run may last: 10⁸.
///
/// Derivation: the DT counts the addressing failures of every period in which some are noticed, to
/// date the first detection and to tell false alarms (before the first injected fault) from detections;
/// under a persistent fault that is one entry per period, measured 31 bytes (lock step, the AUV graph,
/// a lost exchange: 8.4 MB at 10⁵ periods, 17.5 MB at 4·10⁵), at most 48 with the ordered map's nodes:
/// under 5 GB at 10⁸ periods, within the 8 GiB budget of the machine the limits were chosen for (24 GiB,
/// 2 cores). 10⁸ periods of the AUV graph take about 2 hours in lock step (13 600 periods/s).
pub const MAX_PERIODS: u64 = 100_000_000;

/// The largest random delay before each send: one second, 10⁶ µs. Every send of every period waits up
/// to this long: beyond it a period outlasts the default stall timeout and a run of the default length
/// takes hours doing nothing.
pub const MAX_JITTER_US: u64 = 1_000_000;

/// Whether a live run of `periods` periods can run: at least one, at most [`MAX_PERIODS`].
pub fn check_periods(periods: u64) -> Result<(), String> {
    if periods == 0 {
        return Err("at least one period".into());
    }
    if periods > MAX_PERIODS {
        return Err(format!(
            "more than the limit of {MAX_PERIODS} periods (the DT keeps a count per period with failures; docs/runtime.md)"
        ));
    }
    Ok(())
}

impl Default for LiveConfig {
    fn default() -> Self {
        LiveConfig {
            periods: 200,
            seed: 1,
            jitter_us: 200,
            window: 4,
            stall_timeout_ms: 1000,
            model: true,
        }
    }
}

/// How messages travel: authenticated sender, reliable and in order per (sender, receiver) pair.
pub trait Transport {
    /// Send `msg` to `to` (best effort: a peer that is gone is not an error).
    fn send(&mut self, to: Peer, msg: &Msg);
    /// The next message and its (authenticated) sender, waiting at most `timeout`.
    fn recv(&mut self, timeout: Duration) -> Option<(Peer, Msg)>;
    /// Counters of datagrams the transport rejected (forged, replayed, malformed).
    fn rejected(&self) -> (u64, u64, u64) {
        (0, 0, 0)
    }
}

/// Channels between threads (reliable, in order, the sender known by construction).
pub struct Channels {
    me: Peer,
    peers: Vec<mpsc::Sender<(Peer, Msg)>>,
    dt: mpsc::Sender<(Peer, Msg)>,
    inbox: mpsc::Receiver<(Peer, Msg)>,
}

impl Transport for Channels {
    fn send(&mut self, to: Peer, msg: &Msg) {
        let tx = match to {
            Peer::Module(m) => self.peers.get(m),
            Peer::Dt => Some(&self.dt),
            Peer::Supervisor => None,
        };
        if let Some(tx) = tx {
            let _ = tx.send((self.me, msg.clone()));
        }
    }
    fn recv(&mut self, timeout: Duration) -> Option<(Peer, Msg)> {
        self.inbox.recv_timeout(timeout).ok()
    }
}

/// How a module's loop ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// Told to stop by the DT.
    Stopped,
    /// The injected crash.
    Crashed,
}

/// A module's event loop: take frames and clocks, fire whenever the causal rule allows, send the
/// period's frames in random order with random delays (the DT's last). Returns when told to stop by
/// the DT, or on the injected crash.
pub fn node_loop<T: Transport>(mut node: Node, net: &mut T, cfg: &LiveConfig) -> (NodeStats, End) {
    let mut rng = SplitMix64(cfg.seed ^ (node.id as u64).wrapping_mul(0x9E37_79B9));
    loop {
        let Some((from, msg)) = net.recv(Duration::from_millis(20)) else {
            continue;
        };
        match (from, msg) {
            (Peer::Dt, Msg::Stop) => break,
            (Peer::Dt, Msg::Clock(c)) => {
                if let Reply::Hello(next) = node.clock(&c) {
                    net.send(Peer::Dt, &Msg::Hello { next });
                }
            }
            (from, Msg::Frame(f)) => node.receive(from, f),
            _ => node.stats.malformed += 1,
        }
        while node.ready() {
            if node.crashed(node.next) {
                return (node.stats, End::Crashed);
            }
            let mut out = node.fire();
            // Random interleaving of the frames to modules, each after a random delay; the DT's last.
            let modules = out.len() - 1;
            for i in (1..modules).rev() {
                out.swap(i, rng.below(i + 1));
            }
            for (to, frame) in out {
                if cfg.jitter_us > 0 {
                    std::thread::sleep(Duration::from_micros(rng.below(cfg.jitter_us as usize + 1) as u64));
                }
                net.send(to, &Msg::Frame(frame));
            }
        }
    }
    let (forged, replayed, malformed) = net.rejected();
    let mut s = node.stats;
    s.forged += forged;
    s.replayed += replayed;
    s.malformed += malformed;
    (s, End::Stopped)
}

/// The DT's loop: open periods (at most `window` ahead of the last closed one), check frames as they
/// arrive, close periods, declare down the modules that hold the system up for longer than the stall
/// timeout, and finally tell every module to stop. `exited` is polled for modules known to have ended
/// (a supervisor's or a thread runner's knowledge). Returns the data items received.
pub fn dt_loop<T: Transport>(
    dt: &mut Dt,
    net: &mut T,
    modules: usize,
    cfg: &LiveConfig,
    exited: &mut dyn FnMut() -> Vec<usize>,
) -> u64 {
    let stall = Duration::from_millis(cfg.stall_timeout_ms);
    let mut holding_since: BTreeMap<usize, Instant> = BTreeMap::new();
    let look = (stall / 20).clamp(Duration::from_millis(1), Duration::from_millis(20));
    let (mut last_close, mut last_look) = (Instant::now(), Instant::now());
    let mut exchanges = 0u64;
    let broadcast = |net: &mut T, msg: &Msg| {
        for m in 0..modules {
            net.send(Peer::Module(m), msg);
        }
    };
    while dt.closed < cfg.periods {
        while dt.open < cfg.periods && dt.open < dt.closed + cfg.window.clamp(1, MAX_WINDOW) {
            let (clock, inputs) = dt.open_next();
            broadcast(net, &Msg::Clock(clock));
            for (to, f) in inputs {
                net.send(to, &Msg::Frame(f));
            }
        }
        if let Some((from, msg)) = net.recv(Duration::from_millis(2)) {
            if let Msg::Frame(f) = &msg {
                exchanges += f.items.len() as u64;
            }
            dt.receive(from, msg);
        }
        for m in exited() {
            dt.exited(m);
        }
        if dt.close_ready() {
            last_close = Instant::now();
            holding_since.clear();
        }
        // Who holds the system up is looked at only when no period has closed for a while (the scan is
        // O(modules + edges)); the stall clock of a module starts when it is first seen holding up.
        let now = Instant::now();
        if now.duration_since(last_close) >= look && now.duration_since(last_look) >= look {
            last_look = now;
            let holding = dt.holding_up();
            holding_since.retain(|m, _| holding.contains(m));
            for &m in &holding {
                holding_since.entry(m).or_insert(now);
            }
            // Only the first in firing order, who waits for nobody, once its own clock has run out.
            if let Some(&m) = holding.first() {
                if holding_since
                    .get(&m)
                    .is_some_and(|&t| now.duration_since(t) >= stall)
                {
                    dt.declare_down(m, Cause::Silent);
                    holding_since.remove(&m);
                }
            }
        }
        if let Some(c) = dt.pending_clock() {
            broadcast(net, &Msg::Clock(c));
        }
        if dt.close_ready() {
            last_close = Instant::now();
            holding_since.clear();
        }
    }
    broadcast(net, &Msg::Stop);
    exchanges
}

/// The report of a single-thread run (lock step or adversarial).
#[allow(clippy::too_many_arguments)]
fn single_thread_report(
    name: &str,
    nodes: &[Node],
    dt: &Dt,
    model: &ParallelModel,
    specs: &[FaultSpec],
    cfg: &LiveConfig,
    exchanges: u64,
    t0: Instant,
) -> Report {
    let traffic = Traffic {
        exchanges,
        late: nodes.iter().map(|n| n.stats.late).sum(),
        seconds: t0.elapsed().as_secs_f64(),
        ..Traffic::default()
    };
    Report::new(name, dt, model, specs, cfg, traffic)
}

/// Deliver one message in a single-thread runner: to a module (unless it crashed) or to the DT.
/// Returns the data items it carried and the module's `Hello` to the DT, if it has one to send.
fn deliver(
    nodes: &mut [Node],
    crashed: &[bool],
    dt: &mut Dt,
    from: Peer,
    to: Peer,
    msg: Msg,
) -> (u64, Option<Msg>) {
    let items = match &msg {
        Msg::Frame(f) => f.items.len() as u64,
        _ => 0,
    };
    let mut hello = None;
    match to {
        Peer::Module(x) if crashed[x] => {}
        Peer::Module(x) => match msg {
            Msg::Clock(c) => {
                if let Reply::Hello(next) = nodes[x].clock(&c) {
                    hello = Some(Msg::Hello { next });
                }
            }
            Msg::Frame(f) => nodes[x].receive(from, f),
            _ => {}
        },
        Peer::Dt => dt.receive(from, msg),
        Peer::Supervisor => {}
    }
    (items, hello)
}

/// Run the system in lock step on one thread: every period, the DT opens it, then the modules fire in
/// firing order with every message delivered at once, until nothing more can happen; a module that
/// then still holds the period up is declared down (quiescence stands in for the stall timeout).
/// Deterministic; the reference semantics.
pub fn run_lockstep(model: &ParallelModel, specs: &[FaultSpec], cfg: &LiveConfig) -> Report {
    let t0 = Instant::now();
    let plan = Plan::new(model);
    let faults = crate::faults::node_faults(specs, &plan);
    let mut nodes: Vec<Node> = (0..model.modules.len())
        .map(|m| Node::new(m, plan.nodes[m].clone(), cfg.model, faults[m].clone()))
        .collect();
    let mut crashed = vec![false; nodes.len()];
    let mut order: Vec<usize> = (0..nodes.len()).collect();
    order.sort_by_key(|&m| plan.rank[m]);
    let mut dt = Dt::new(model, &plan);
    dt.checking = cfg.model;
    let mut exchanges = 0u64;
    let mut queue: VecDeque<(Peer, Peer, Msg)> = VecDeque::new();
    let n = nodes.len();
    let mut stuck = 0;
    while dt.closed < cfg.periods {
        while dt.open < cfg.periods && dt.open <= dt.closed {
            let (clock, inputs) = dt.open_next();
            for m in 0..n {
                queue.push_back((Peer::Dt, Peer::Module(m), Msg::Clock(clock.clone())));
            }
            for (to, f) in inputs {
                queue.push_back((Peer::Dt, to, Msg::Frame(f)));
            }
        }
        loop {
            let mut progress = false;
            while let Some((from, to, msg)) = queue.pop_front() {
                progress = true;
                let (items, hello) = deliver(&mut nodes, &crashed, &mut dt, from, to, msg);
                exchanges += items;
                if let Some(h) = hello {
                    queue.push_back((to, Peer::Dt, h));
                }
            }
            for &m in &order {
                while !crashed[m] && nodes[m].ready() {
                    if nodes[m].crashed(nodes[m].next) {
                        crashed[m] = true;
                        dt.exited(m);
                        break;
                    }
                    for (to, f) in nodes[m].fire() {
                        queue.push_back((Peer::Module(m), to, Msg::Frame(f)));
                    }
                    progress = true;
                }
            }
            if let Some(c) = dt.pending_clock() {
                for m in 0..n {
                    queue.push_back((Peer::Dt, Peer::Module(m), Msg::Clock(c.clone())));
                }
                progress = true;
            }
            if !progress {
                break;
            }
        }
        if dt.close_ready() {
            stuck = 0;
            continue;
        }
        // Quiescent and the period not closed: the first module holding it up is declared down.
        let holding = dt.holding_up();
        if let Some(&m) = holding.first() {
            dt.declare_down(m, Cause::Silent);
        }
        if holding.is_empty() {
            stuck += 1;
            if stuck > 2 {
                break; // cannot happen (the module of lowest rank not heard from holds up); never hang
            }
        }
        if let Some(c) = dt.pending_clock() {
            for m in 0..n {
                queue.push_back((Peer::Dt, Peer::Module(m), Msg::Clock(c.clone())));
            }
        }
    }
    single_thread_report("lockstep", &nodes, &dt, model, specs, cfg, exchanges, t0)
}

/// Run the system on one thread under an adversarial scheduler: at every step one action is taken,
/// chosen at random among all that are possible — deliver the oldest message of any (sender, receiver)
/// pair (so per-pair order holds and no other order does: any delay of any message relative to any
/// other pair's), let any ready module fire, or let the DT open a period. Only when nothing at all can
/// happen does a module that holds up the oldest period get declared down (quiescence stands in for the
/// stall timeout; exits are reported to the DT as delayed messages too). Deterministic for a seed; the
/// tests run it over many seeds to force orders the threads and processes rarely produce.
pub fn run_adversarial(model: &ParallelModel, specs: &[FaultSpec], cfg: &LiveConfig) -> Report {
    run_adversarial_with(model, specs, cfg, 0)
}

/// [`run_adversarial`] where, besides, the DT's only timeout fires too early: at every step, with
/// probability `early_per_mille`/1000, a module that is not down — the first holding up the oldest
/// period, or any module at all — is declared down at once, while its frames may be in flight. This
/// exercises the voiding argument (`docs/runtime.md`, step 3): such runs may have outages and late
/// observations, never an addressing failure.
pub fn run_adversarial_with(
    model: &ParallelModel,
    specs: &[FaultSpec],
    cfg: &LiveConfig,
    early_per_mille: u32,
) -> Report {
    let t0 = Instant::now();
    let plan = Plan::new(model);
    let faults = crate::faults::node_faults(specs, &plan);
    let n = model.modules.len();
    let mut nodes: Vec<Node> = (0..n)
        .map(|m| Node::new(m, plan.nodes[m].clone(), cfg.model, faults[m].clone()))
        .collect();
    let mut crashed = vec![false; n];
    let mut dt = Dt::new(model, &plan);
    dt.checking = cfg.model;
    let mut rng = SplitMix64(cfg.seed ^ 0xA5A5_5A5A_0F0F_F0F0);
    let mut queues: BTreeMap<(Peer, Peer), VecDeque<Msg>> = BTreeMap::new();
    let mut exchanges = 0u64;
    let push = |q: &mut BTreeMap<(Peer, Peer), VecDeque<Msg>>, from: Peer, to: Peer, m: Msg| {
        q.entry((from, to)).or_default().push_back(m);
    };
    let mut stuck = 0;
    while dt.closed < cfg.periods {
        // Every possible action: 0..k deliveries, then firings, then opening a period.
        let heads: Vec<(Peer, Peer)> = queues
            .iter()
            .filter(|(_, v)| !v.is_empty())
            .map(|(&k, _)| k)
            .collect();
        let ready: Vec<usize> = (0..n).filter(|&m| !crashed[m] && nodes[m].ready()).collect();
        let can_open = dt.open < cfg.periods && dt.open < dt.closed + cfg.window.clamp(1, MAX_WINDOW);
        let total = heads.len() + ready.len() + usize::from(can_open);
        if total == 0 {
            if dt.close_ready() {
                continue;
            }
            let holding = dt.holding_up();
            if let Some(&m) = holding.first() {
                dt.declare_down(m, Cause::Silent);
            }
            match dt.pending_clock() {
                Some(c) => {
                    for m in 0..n {
                        push(&mut queues, Peer::Dt, Peer::Module(m), Msg::Clock(c.clone()));
                    }
                    stuck = 0;
                }
                None => {
                    stuck += 1;
                    if stuck > 2 {
                        break; // cannot happen (see run_lockstep); never hang
                    }
                }
            }
            continue;
        }
        if early_per_mille > 0 && rng.below(1000) < early_per_mille as usize {
            let victim = if rng.chance(0.5) {
                dt.holding_up().first().copied()
            } else {
                Some(rng.below(n)).filter(|&m| !dt.is_down(m))
            };
            if let Some(m) = victim {
                dt.declare_down(m, Cause::Silent);
            }
        }
        let pick = rng.below(total);
        if pick < heads.len() {
            let (from, to) = heads[pick];
            let Some(msg) = queues.get_mut(&(from, to)).and_then(|q| q.pop_front()) else {
                continue;
            };
            let (items, hello) = deliver(&mut nodes, &crashed, &mut dt, from, to, msg);
            exchanges += items;
            if let Some(h) = hello {
                push(&mut queues, to, Peer::Dt, h);
            }
        } else if pick < heads.len() + ready.len() {
            let m = ready[pick - heads.len()];
            if nodes[m].crashed(nodes[m].next) {
                crashed[m] = true;
                let notice = Msg::Exited { module: m as u32 };
                push(&mut queues, Peer::Supervisor, Peer::Dt, notice);
            } else {
                for (to, f) in nodes[m].fire() {
                    push(&mut queues, Peer::Module(m), to, Msg::Frame(f));
                }
            }
        } else {
            let (clock, inputs) = dt.open_next();
            for m in 0..n {
                push(&mut queues, Peer::Dt, Peer::Module(m), Msg::Clock(clock.clone()));
            }
            for (to, f) in inputs {
                push(&mut queues, Peer::Dt, to, Msg::Frame(f));
            }
        }
        if dt.close_ready() {
            stuck = 0;
        }
        if let Some(c) = dt.pending_clock() {
            for m in 0..n {
                push(&mut queues, Peer::Dt, Peer::Module(m), Msg::Clock(c.clone()));
            }
        }
    }
    single_thread_report("adversarial", &nodes, &dt, model, specs, cfg, exchanges, t0)
}

/// Announces a module's thread has ended (normally or not) unless disarmed: the thread runner's
/// equivalent of a supervisor seeing a process exit.
struct ExitGuard {
    module: usize,
    tx: mpsc::Sender<usize>,
    armed: bool,
}

impl Drop for ExitGuard {
    fn drop(&mut self) {
        if self.armed {
            let _ = self.tx.send(self.module);
        }
    }
}

/// Run the system on threads: one per module, one for the DT, over channels.
pub fn run_inproc(model: &ParallelModel, specs: &[FaultSpec], cfg: &LiveConfig) -> Report {
    let t0 = Instant::now();
    let plan = Plan::new(model);
    let faults = crate::faults::node_faults(specs, &plan);
    let n = model.modules.len();
    let (txs, rxs): (Vec<_>, Vec<_>) = (0..n).map(|_| mpsc::channel::<(Peer, Msg)>()).unzip();
    let (dt_tx, dt_rx) = mpsc::channel::<(Peer, Msg)>();
    let (exit_tx, exit_rx) = mpsc::channel::<usize>();
    let mut handles = Vec::new();
    for (m, rx) in rxs.into_iter().enumerate() {
        let node = Node::new(m, plan.nodes[m].clone(), cfg.model, faults[m].clone());
        let mut net = Channels {
            me: Peer::Module(m),
            peers: txs.clone(),
            dt: dt_tx.clone(),
            inbox: rx,
        };
        let cfg = cfg.clone();
        let exit_tx = exit_tx.clone();
        handles.push(std::thread::spawn(move || {
            let mut guard = ExitGuard {
                module: m,
                tx: exit_tx,
                armed: true,
            };
            let (stats, end) = node_loop(node, &mut net, &cfg);
            guard.armed = end == End::Crashed;
            stats
        }));
    }
    let mut dt = Dt::new(model, &plan);
    dt.checking = cfg.model;
    let mut net = Channels {
        me: Peer::Dt,
        peers: txs,
        dt: dt_tx,
        inbox: dt_rx,
    };
    let mut exited = || exit_rx.try_iter().collect::<Vec<usize>>();
    let dt_items = dt_loop(&mut dt, &mut net, n, cfg, &mut exited);
    let mut stats = NodeStats::default();
    for h in handles {
        if let Ok(s) = h.join() {
            stats.exchanges += s.exchanges;
            stats.late += s.late;
            stats.malformed += s.malformed;
        }
    }
    let traffic = Traffic {
        exchanges: stats.exchanges + dt_items,
        late: stats.late,
        malformed: stats.malformed,
        seconds: t0.elapsed().as_secs_f64(),
        ..Traffic::default()
    };
    Report::new("inproc", &dt, model, specs, cfg, traffic)
}
