//! What modules, the diagnostic tool (DT) and the supervisor say to each other, and its byte encoding.
//!
//! The protocol is described in `docs/runtime.md` (§ Execution semantics). In short:
//!
//! - every period, a module sends each out-neighbour (and any other module it addresses that period)
//!   exactly one [`Frame`]: all the data items it sends that peer in that period, possibly none — the
//!   frame is the causal evidence of what was and was not sent;
//! - its frame to the DT goes last and is its heartbeat: the responses of an output module, and what the
//!   module observed about its inputs ([`Obs`]);
//! - the DT licenses periods and announces the decisions every module must share in [`Clock`] messages
//!   (a module fires period `P` only once a clock has opened it);
//! - the sender of a message is not part of it: the transport authenticates it.
//!
//! Encoding: `postcard` (serde). Decoding never panics, and allocates at most in proportion to the
//! datagram (a frame's vectors are bounded by the bytes that carry them).

use serde::{Deserialize, Serialize};

/// The edge label of exchanges with the DT.
pub const DT_EDGE: u32 = u32::MAX;

/// One data exchange: the regular payload and the test words of the exchange's slots.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Item {
    /// The graph edge it travels on, as the sender labels it ([`DT_EDGE`] for exchanges with the DT).
    pub edge: u32,
    /// The regular data.
    pub payload: f64,
    /// Test words, one per slot of the exchange (empty when the parallel model is off).
    pub words: Vec<u64>,
    /// Reset markers, one per slot.
    pub resets: Vec<bool>,
}

/// What a receiver noticed about an exchange (reported to the DT in its next heartbeat).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum ObsKind {
    /// The sender's frame for the period arrived without a message on the exchange.
    Absent,
    /// More than one message on the exchange in one period.
    Extra,
    /// A frame arrived for a period its receiver had stopped waiting for (the sender had been declared
    /// down by the DT).
    Late,
    /// A message labelled with an exchange the receiver does not have from that sender.
    Misaddressed,
}

/// One observation: `kind` of exchange `edge` from `from` in the sender's period `period`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Obs {
    /// What was noticed.
    pub kind: ObsKind,
    /// The exchange label (graph edge id, or [`DT_EDGE`]).
    pub edge: u32,
    /// The sending module ([`DT_EDGE`] for the DT).
    pub from: u32,
    /// The sender's period.
    pub period: u64,
}

/// A module's frame to one peer for one period.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// The sender's period.
    pub period: u64,
    /// Every data item the sender addresses to this peer in this period.
    pub items: Vec<Item>,
    /// Observations (only in frames to the DT).
    pub obs: Vec<Obs>,
}

/// Why the DT stopped waiting for a module.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Cause {
    /// It has not sent its frames for longer than the stall timeout, while it had every input it needed.
    Silent,
    /// It is known to have exited (its process or thread ended).
    Exited,
    /// Every module feeding it forward is down: it cannot fire.
    Starved,
}

/// A decision of the DT that every module applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Event {
    /// Do not wait for `module`'s frames of periods `from` and later (until an [`Event::Up`]).
    Down {
        /// The module.
        module: u32,
        /// Its first period not waited for.
        from: u64,
        /// Why.
        cause: Cause,
    },
    /// `module`'s frames of periods `from` and later are waited for again (`module` itself skips to
    /// period `from`).
    Up {
        /// The module.
        module: u32,
        /// Its first period waited for again.
        from: u64,
    },
    /// Chain `chain` restarts its test cycle from the zero state at wave `wave`.
    Epoch {
        /// The chain.
        chain: u32,
        /// The wave.
        wave: u64,
    },
}

/// From the DT to a module: periods `0..open` may be fired; `events` in order.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Clock {
    /// Number of periods opened so far.
    pub open: u64,
    /// Decisions taken since the previous clock.
    pub events: Vec<Event>,
}

/// Counters a module reports at the end of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct NodeStats {
    /// Data items received.
    pub exchanges: u64,
    /// Frames that arrived for periods no longer waited for.
    pub late: u64,
    /// Datagrams rejected by the transport: bad authentication code.
    pub forged: u64,
    /// Datagrams rejected by the transport: replayed or from another run.
    pub replayed: u64,
    /// Datagrams or messages that could not be decoded, or claimed an impossible sender or period.
    pub malformed: u64,
}

/// One message.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Msg {
    /// A module's (or, to an input module, the DT's) frame of one period.
    Frame(Frame),
    /// The DT's clock.
    Clock(Clock),
    /// From the DT: end of the run.
    Stop,
    /// From a module that learnt it had been declared down while it was alive: its next period.
    Hello {
        /// The period it would fire next.
        next: u64,
    },
    /// From the supervisor (or the thread runner) to the DT: module `module` has exited.
    Exited {
        /// The module.
        module: u32,
    },
    /// From a module to the DT after `Stop`: its counters.
    Stats(NodeStats),
}

impl Msg {
    /// Encode into `out` (cleared first).
    pub fn encode(&self, out: &mut Vec<u8>) {
        out.clear();
        // Serialising plain data into a Vec cannot fail.
        if let Ok(v) = postcard::to_extend(self, std::mem::take(out)) {
            *out = v;
        }
    }

    /// Decode; `None` for anything malformed or with trailing bytes (one message, one encoding). Never
    /// panics.
    pub fn decode(b: &[u8]) -> Option<Msg> {
        match postcard::take_from_bytes::<Msg>(b) {
            Ok((m, [])) => Some(m),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> Msg {
        Msg::Frame(Frame {
            period: 1 << 40,
            items: vec![Item {
                edge: 7,
                payload: -1.5,
                words: (0..11).collect(),
                resets: (0..11).map(|k| k % 3 == 0).collect(),
            }],
            obs: vec![Obs {
                kind: ObsKind::Extra,
                edge: 3,
                from: 2,
                period: 9,
            }],
        })
    }

    #[test]
    fn round_trip_and_truncation() {
        let clock = Msg::Clock(Clock {
            open: 5,
            events: vec![
                Event::Down {
                    module: 3,
                    from: 4,
                    cause: Cause::Silent,
                },
                Event::Up { module: 3, from: 9 },
                Event::Epoch { chain: 1, wave: 9 },
            ],
        });
        let mut b = Vec::new();
        for m in [
            frame(),
            clock,
            Msg::Stop,
            Msg::Hello { next: 3 },
            Msg::Exited { module: 2 },
            Msg::Stats(NodeStats::default()),
        ] {
            m.encode(&mut b);
            assert_eq!(Msg::decode(&b), Some(m.clone()));
            for cut in 0..b.len() {
                assert!(Msg::decode(&b[..cut]).is_none(), "{m:?} cut at {cut}");
            }
            let mut longer = b.clone();
            longer.push(0);
            assert!(Msg::decode(&longer).is_none());
        }
    }

    proptest::proptest! {
        #[test]
        fn decoding_arbitrary_bytes_never_panics(bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..200)) {
            // Whatever decodes re-encodes to a message that decodes and re-encodes identically (payloads
            // may be NaN, so encodings are compared, not values).
            if let Some(m) = Msg::decode(&bytes) {
                let mut b = Vec::new();
                m.encode(&mut b);
                let again = Msg::decode(&b);
                proptest::prop_assert!(again.is_some());
                let mut c = Vec::new();
                again.unwrap().encode(&mut c);
                proptest::prop_assert_eq!(b, c);
            }
        }
    }
}
