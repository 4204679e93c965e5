//! The report of a live run (`--json FILE`, format `dyndiag.live.v2`) and its one-line verdict.

use serde::{Deserialize, Serialize};

use dyndiag_parallel::synth::ParallelModel;

use crate::dt::{Dt, Failure};
use crate::faults::FaultSpec;
use crate::live::LiveConfig;
use crate::msg::{DT_EDGE, ObsKind};

/// Traffic counts of a run.
#[derive(Clone, Copy, Debug, Default)]
pub struct Traffic {
    /// Data items delivered.
    pub exchanges: u64,
    /// Frames that came for periods no longer waited for.
    pub late: u64,
    /// Datagrams rejected for a bad authentication code.
    pub forged: u64,
    /// Datagrams rejected as replayed (or from another run).
    pub replayed: u64,
    /// Datagrams or messages that could not be used.
    pub malformed: u64,
    /// Wall-clock seconds.
    pub seconds: f64,
}

/// Observations of one kind on one exchange.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Eq)]
pub struct Observation {
    /// `absent` (the sender's frame came without the message), `extra` (more than one message in a
    /// period), `late` (a frame for a period no longer waited for), `misaddressed` (a message labelled
    /// with an exchange the receiver does not have from that sender).
    pub kind: String,
    /// The exchange as labelled, `[A, B]` (`DT` for the diagnostic tool).
    pub exchange: [String; 2],
    /// The sender (differs from `exchange[0]` when a module sends under another's label).
    pub sender: String,
    /// Periods in which it was seen.
    pub count: u64,
    /// The first and last sender periods.
    pub periods: [u64; 2],
}

/// A module not waited for during some periods.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq, Eq)]
pub struct OutageReport {
    /// The module.
    pub module: String,
    /// `silent` (held the system up past the stall timeout), `exited` (its process or thread ended),
    /// `starved` (every module feeding it was down).
    pub cause: String,
    /// Its first period not waited for.
    pub from: u64,
    /// The period from which it was waited for again (re-admitted), if it was.
    pub until: Option<u64>,
    /// The DT's last opened period when it decided.
    pub decided_in: u64,
}

/// Datagrams the transports rejected, summed over every receiver.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq)]
pub struct Rejected {
    /// Bad authentication code.
    pub forged: u64,
    /// Replayed, or from another run.
    pub replayed: u64,
    /// Undecodable, impossible sender, or not the protocol.
    pub malformed: u64,
}

/// What a live run found.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Report {
    /// Always `"dyndiag.live.v2"`.
    pub format: String,
    /// `"inproc"`, `"udp"` or `"lockstep"`.
    pub transport: String,
    /// The one-line verdict: `no fault: …` or `FAULT: …` (addressing faults, module outages, exchange
    /// anomalies).
    pub verdict: String,
    /// Periods asked for.
    pub periods: u64,
    /// Periods closed (every module not down delivered its frame of each); less than `periods` only
    /// if the run ended early.
    pub periods_completed: u64,
    /// Data exchanges delivered between modules (and between modules and the DT).
    pub exchanges: u64,
    /// The faults injected, as given.
    pub faults_injected: Vec<String>,
    /// Whether any evidence of a fault (a failed response, an outage, an exchange anomaly) appeared while
    /// a fault was active.
    pub detected: bool,
    /// The first period with such evidence.
    pub first_detection_period: Option<u64>,
    /// Periods from the start of the first fault to its detection.
    pub detection_latency: Option<u64>,
    /// The length of one full test cycle (longest chain cycle plus its delay), in periods.
    pub full_test_cycle: u64,
    /// Suspected exchanges `[A, B]` (from the syndrome of failed chains).
    pub suspects: Vec<[String; 2]>,
    /// Suspected modules (a failure of the module explains the syndrome, or it stopped responding).
    pub suspect_modules: Vec<String>,
    /// Modules that stopped responding (silent or exited), with the period of the report.
    pub not_responding: Vec<(String, u64)>,
    /// Addressing-fault verdicts (failed responses) before any fault was active: in a fault-free run,
    /// all of them.
    pub false_alarms: usize,
    /// Failed responses in all.
    pub addressing_failures: usize,
    /// Responses compared with their references.
    pub responses_checked: u64,
    /// Responses not compared: their wave was disturbed by an outage (voided, then the chain restarted).
    pub responses_voided: u64,
    /// The chains that failed.
    pub failed_chains: Vec<usize>,
    /// The first failures (at most 20).
    pub failures: Vec<Failure>,
    /// Exchange observations (timing and addressing of single messages), by kind and exchange.
    pub observations: Vec<Observation>,
    /// Modules not waited for during some periods.
    pub outages: Vec<OutageReport>,
    /// Frames that arrived for periods no longer waited for.
    pub late_messages: u64,
    /// Datagrams the transport rejected.
    pub rejected: Rejected,
    /// Wall-clock seconds.
    pub seconds: f64,
    /// Whether the parallel model was on.
    pub model: bool,
}

fn kind_name(k: ObsKind) -> &'static str {
    match k {
        ObsKind::Absent => "absent",
        ObsKind::Extra => "extra",
        ObsKind::Late => "late",
        ObsKind::Misaddressed => "misaddressed",
    }
}

impl Report {
    /// Assemble the report of a run from the DT's state. O(failures + observations + outages).
    pub fn new(
        transport: &str,
        dt: &Dt,
        model: &ParallelModel,
        specs: &[FaultSpec],
        cfg: &LiveConfig,
        t: Traffic,
    ) -> Report {
        let name = |m: u32| {
            if m == DT_EDGE {
                "DT".to_string()
            } else {
                model
                    .modules
                    .get(m as usize)
                    .cloned()
                    .unwrap_or_else(|| format!("#{m}"))
            }
        };
        let exchange = |e: u32, from: u32| -> [String; 2] {
            match model.edges.get(e as usize) {
                Some(&(a, b)) => [name(a as u32), name(b as u32)],
                None => [name(from), "DT".into()],
            }
        };
        let observations: Vec<Observation> = dt
            .observations
            .iter()
            .map(|(&(k, e, from), s)| Observation {
                kind: kind_name(k).into(),
                exchange: exchange(e, from),
                sender: name(from),
                count: s.count,
                periods: [s.first, s.last],
            })
            .collect();
        let outages: Vec<OutageReport> = dt
            .outages
            .iter()
            .map(|o| OutageReport {
                module: name(o.module as u32),
                cause: o.cause.clone(),
                from: o.from,
                until: o.until,
                decided_in: o.decided_in,
            })
            .collect();
        let start = specs.iter().map(|s| s.from).min();
        let false_alarms = dt.failures_before(start.unwrap_or(u64::MAX));
        let first = start.and_then(|s| {
            let f = dt.failures_per_period.keys().copied();
            let o = dt
                .outages
                .iter()
                .filter(|o| o.cause != "starved")
                .map(|o| o.decided_in);
            // The first period at or after the start known to hold the observation.
            let b = dt
                .observations
                .values()
                .map(|v| if v.first >= s { v.first } else { v.last });
            f.chain(o).chain(b).filter(|&p| p >= s).min()
        });
        let (edges, modules) = dt.suspects(model);
        let suspects: Vec<[String; 2]> = edges
            .iter()
            .map(|&(a, b)| [name(a as u32), name(b as u32)])
            .collect();
        let mut r = Report {
            format: "dyndiag.live.v2".into(),
            transport: transport.into(),
            verdict: String::new(),
            periods: cfg.periods,
            periods_completed: dt.closed,
            exchanges: t.exchanges,
            faults_injected: specs.iter().map(|s| s.text.clone()).collect(),
            detected: first.is_some(),
            first_detection_period: first,
            detection_latency: first.zip(start).map(|(f, s)| f - s),
            full_test_cycle: dt.full_cycle(),
            suspects,
            suspect_modules: modules.iter().map(|&m| name(m as u32)).collect(),
            not_responding: dt.silent().iter().map(|(&m, &p)| (name(m as u32), p)).collect(),
            false_alarms,
            addressing_failures: dt.failure_count(),
            responses_checked: dt.checked,
            responses_voided: dt.skipped,
            failed_chains: dt.failed.iter().copied().collect(),
            failures: dt.failures.iter().take(20).cloned().collect(),
            observations,
            outages,
            late_messages: t.late + dt.late_frames,
            rejected: Rejected {
                forged: t.forged,
                replayed: t.replayed,
                malformed: t.malformed + dt.malformed,
            },
            seconds: t.seconds,
            model: cfg.model,
        };
        r.verdict = verdict(&r);
        r
    }
}

/// The one-line verdict of a report: `no fault: …` when no response failed, no module was declared
/// down and no exchange anomaly was seen; otherwise `FAULT: ` and what was found, addressing faults
/// first.
pub fn verdict(r: &Report) -> String {
    let mut parts = Vec::new();
    if r.addressing_failures > 0 {
        let ex = if r.suspects.is_empty() {
            "no single exchange explains it".to_string()
        } else {
            let s: Vec<String> = r.suspects.iter().map(|[a, b]| format!("{a}->{b}")).collect();
            format!("suspected exchanges {}", s.join(", "))
        };
        parts.push(format!(
            "addressing fault ({} of {} responses wrong on {} chains; {ex})",
            r.addressing_failures,
            r.responses_checked,
            r.failed_chains.len()
        ));
    }
    // Outages, one phrase per module (a module can go down and come back many times).
    let mut seen: Vec<&str> = Vec::new();
    let mut starved: Vec<&str> = Vec::new();
    for o in &r.outages {
        if o.cause == "starved" {
            if !starved.contains(&o.module.as_str()) {
                starved.push(&o.module);
            }
            continue;
        }
        if seen.contains(&o.module.as_str()) {
            continue;
        }
        seen.push(&o.module);
        let all: Vec<&OutageReport> = r
            .outages
            .iter()
            .filter(|x| x.module == o.module && x.cause != "starved")
            .collect();
        let times = if all.len() > 1 {
            format!(" ({} times)", all.len())
        } else {
            String::new()
        };
        let last = all[all.len() - 1];
        parts.push(match (o.cause.as_str(), last.until) {
            ("exited", _) => format!("module {} exited (period {})", o.module, o.from),
            (_, Some(u)) => format!(
                "timing fault: module {} stalled from period {}{times}, re-admitted (last at period {u})",
                o.module, o.from
            ),
            _ => format!(
                "module {} stopped responding (period {}){times}",
                o.module, last.from
            ),
        });
    }
    if !starved.is_empty() {
        parts.push(format!("without input: {}", starved.join(", ")));
    }
    if !r.observations.is_empty() {
        let mut kinds: Vec<String> = Vec::new();
        for o in r.observations.iter().take(4) {
            kinds.push(format!(
                "{} {}->{} ({} periods from {})",
                o.kind, o.exchange[0], o.exchange[1], o.count, o.periods[0]
            ));
        }
        if r.observations.len() > 4 {
            kinds.push(format!("{} more", r.observations.len() - 4));
        }
        parts.push(format!("exchange anomalies: {}", kinds.join(", ")));
    }
    if r.periods_completed < r.periods {
        parts.insert(
            0,
            format!(
                "the run ended early, after {} of {} periods",
                r.periods_completed, r.periods
            ),
        );
    }
    if parts.is_empty() {
        if !r.model {
            return "no fault seen (the parallel model was off: no test was run)".into();
        }
        format!(
            "no fault: all {} responses matched their references, every exchange arrived once, every module responded",
            r.responses_checked
        )
    } else {
        format!("FAULT: {}", parts.join("; "))
    }
}
