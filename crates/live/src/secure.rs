//! An authenticated, replay-protected, reliable, per-sender in-order datagram endpoint over UDP.
//!
//! Every peer of a run holds the same 32-byte [`Key`] and the same session number (a random `u64`
//! chosen per run). An [`Endpoint`] sends opaque frames to peers named by [`PeerId`]; each
//! (sender, receiver) pair is a stream delivered exactly once and in order while both are alive.
//!
//! # Wire format
//!
//! All integers little-endian; one frame or one acknowledgement per UDP datagram.
//!
//! | offset | size | field |
//! | --- | --- | --- |
//! | 0 | 1 | version, [`VERSION`] |
//! | 1 | 1 | kind: 1 data, 2 ack, 3 skip ([`Kind`]) |
//! | 2 | 8 | session |
//! | 10 | 4 | from (sender's [`PeerId`]) |
//! | 14 | 4 | to (addressee's [`PeerId`]) |
//! | 18 | 8 | seq: data: the frame's number in the (from, to) stream, from 0; ack: cumulative, every seq below it was received; skip: every seq below it was dropped by the sender and will never come |
//! | 26 | 4 | body length (0 for ack and skip, at most [`MAX_BODY`] for data) |
//! | 30 | n | body |
//! | 30 + n | 16 | MAC: HMAC-SHA-256 over bytes `0 .. 30 + n`, the first 16 bytes |
//!
//! A datagram is checked in this order and the first failure drops it, counted in [`Stats`]:
//! 1. framing, from the fixed header alone: the length is within `46 ..= 60_046` and agrees with the
//!    body length field, the version and kind are known, acks and skips have empty bodies —
//!    otherwise `malformed`;
//! 2. the MAC, compared in constant time — otherwise `forged`;
//! 3. `to` is this endpoint, `from` is a peer in the table, `seq` below 2^63 — otherwise `malformed`;
//! 4. the session is this run's — otherwise `replayed`;
//! 5. a data seq already delivered, already buffered or at least [`WINDOW`] beyond the next expected
//!    one, an ack below the last one or beyond what was sent, a skip below the next expected seq —
//!    `replayed` (this also counts the harmless duplicates that retransmission produces).
//!
//! Nothing else is read or acted on before step 2, and nothing is allocated for a datagram before
//! step 5 accepts it: a flood of forged datagrams costs one HMAC each and no memory.
//!
//! # Reliability
//!
//! The receiver delivers each sender's stream in seq order, buffering up to [`WINDOW`] frames that
//! arrive ahead of the next expected one. It acknowledges cumulatively, at most once per
//! [`ACK_DELAY`] per sender, or at once after [`ACK_EVERY`] unacknowledged frames, and again when a
//! duplicate arrives (so a sender whose ack was lost stops). The sender keeps each frame until it is
//! acknowledged, keeps at most [`WINDOW`] frames (and about 1 MiB) in flight, retransmits every frame
//! in flight when the retransmission timer (20 ms, doubling to 200 ms while nothing is acknowledged)
//! expires, and the oldest one after three duplicate acks. Timers run inside [`Endpoint::recv`] and
//! [`Endpoint::send`]; acknowledgements are only read in [`Endpoint::recv`], so call it regularly.
//!
//! A destination's retransmission queue holds at most [`MAX_QUEUE`] frames (and 64 MiB). When it is
//! full, [`Endpoint::send`] still succeeds but drops the oldest unacknowledged frame (counted by
//! [`Endpoint::dropped`]); the sender then sends a *skip* so the receiver stops waiting for it, and
//! the receiver counts the seqs it gave up on ([`Endpoint::skipped`]). The stream stays in order with
//! a hole. Only a peer that does not keep up (or is dead: see [`Endpoint::forget`]) causes this.
//!
//! # Costs
//!
//! One HMAC-SHA-256 per datagram sealed (data frames once: retransmissions resend the sealed bytes)
//! and per datagram received that passes the framing check; one copy of the body on sending and on
//! delivery; O(1) amortised work per frame (queue and ring-buffer operations) plus O(peers) timer
//! checks per call. Memory per peer is bounded: the retransmission queue (≤ 8192 frames, ≤ 64 MiB)
//! and the reorder buffer (≤ 1024 frames); a dead peer's share is freed by [`Endpoint::forget`].

use std::collections::{BTreeMap, VecDeque};
use std::io;
use std::net::{SocketAddr, UdpSocket};
use std::path::Path;
use std::time::{Duration, Instant};

// HMAC-SHA-256 rather than keyed BLAKE3: a standard construction (RFC 2104, FIPS 198-1) whose
// truncation to 128 bits is established practice (RFC 4868), pure Rust without a build script or
// assembly, and hardware-accelerated SHA-256 where the CPU has it. The frames here are small, so the
// MAC costs less than the system calls around it; BLAKE3's speed on large inputs buys little.
use dyndiag_rng::SplitMix64;
use hmac::{Hmac, KeyInit, Mac};
use sha2::Sha256;

/// A peer's identity: a module index, or [`DT`], or [`SUPERVISOR`].
pub type PeerId = u32;
/// The diagnostic tool's [`PeerId`].
pub const DT: PeerId = u32::MAX;
/// The supervisor's [`PeerId`].
pub const SUPERVISOR: PeerId = u32::MAX - 1;

/// The wire format's version byte.
pub const VERSION: u8 = 1;
/// Bytes before the body.
pub const HEADER_LEN: usize = 30;
/// Bytes of MAC after the body.
pub const TAG_LEN: usize = 16;
/// The largest frame body [`Endpoint::send`] takes.
pub const MAX_BODY: usize = 60_000;
/// The largest valid datagram.
pub const MAX_DATAGRAM: usize = HEADER_LEN + MAX_BODY + TAG_LEN;
/// Reorder buffer per sender, and frames in flight per destination.
pub const WINDOW: u64 = 1024;
/// Frames kept for retransmission per destination.
pub const MAX_QUEUE: usize = 8192;
/// Delay before a cumulative ack (at most one per sender per this long).
pub const ACK_DELAY: Duration = Duration::from_millis(2);
/// Unacknowledged frames after which an ack goes at once.
pub const ACK_EVERY: u32 = 32;
/// Initial retransmission timeout.
pub const RTO_MIN: Duration = Duration::from_millis(20);
/// Cap of the retransmission timeout's exponential back-off.
pub const RTO_MAX: Duration = Duration::from_millis(200);

const MAX_QUEUE_BYTES: usize = 64 << 20;
const WINDOW_BYTES: usize = 1 << 20;
const SOCKET_BUFFER: usize = 4 << 20;
const MAX_SEQ: u64 = 1 << 63;
const DRAIN_CAP: usize = 256;

type HmacSha256 = Hmac<Sha256>;

/// A 32-byte shared secret. Cloning copies it; [`Debug`](std::fmt::Debug) does not show it.
#[derive(Clone)]
pub struct Key([u8; 32]);

impl Key {
    /// A new random key from the operating system's randomness. Fails only if the OS has none.
    pub fn generate() -> io::Result<Key> {
        let mut k = [0u8; 32];
        getrandom::fill(&mut k).map_err(|e| io::Error::other(format!("OS randomness: {e}")))?;
        Ok(Key(k))
    }

    /// Parses 64 hex digits (either case), whitespace around allowed. Errors do not echo the input.
    pub fn from_hex(s: &str) -> Result<Key, String> {
        let s = s.trim();
        if s.len() != 64 || !s.bytes().all(|b| b.is_ascii_hexdigit()) {
            return Err(format!(
                "a key is 64 hex digits; got {} characters{}",
                s.chars().count(),
                if s.bytes().all(|b| b.is_ascii_hexdigit()) {
                    ""
                } else {
                    ", not all hex digits"
                }
            ));
        }
        let digit = |b: u8| (b as char).to_digit(16).unwrap_or(0) as u8;
        let mut k = [0u8; 32];
        for (byte, pair) in k.iter_mut().zip(s.as_bytes().chunks_exact(2)) {
            *byte = (digit(pair[0]) << 4) | digit(pair[1]);
        }
        Ok(Key(k))
    }

    /// The key as 64 lowercase hex digits (what [`Key::from_hex`] reads).
    pub fn to_hex(&self) -> String {
        self.0.iter().map(|b| format!("{b:02x}")).collect()
    }

    /// Reads a key file holding the hex key (at most 4 KiB). On unix, refuses a file that group or
    /// others may read or write (the message names the file and its mode). Every error names the file.
    pub fn from_file(path: &Path) -> Result<Key, String> {
        use std::io::Read;
        let shown = path.display();
        let file = std::fs::File::open(path).map_err(|e| format!("key file {shown}: {e}"))?;
        let meta = file.metadata().map_err(|e| format!("key file {shown}: {e}"))?;
        if !meta.is_file() {
            return Err(format!("key file {shown}: not a regular file"));
        }
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            let mode = meta.permissions().mode() & 0o7777;
            if mode & 0o077 != 0 {
                return Err(format!(
                    "key file {shown}: mode {mode:04o} lets group or others read or write it; \
                     make it 0600 (chmod 600)"
                ));
            }
        }
        let mut text = String::new();
        file.take(4096)
            .read_to_string(&mut text)
            .map_err(|e| format!("key file {shown}: {e}"))?;
        Key::from_hex(&text).map_err(|e| format!("key file {shown}: {e}"))
    }
}

impl std::fmt::Debug for Key {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Key(<secret>)")
    }
}

/// Counters of an endpoint's datagrams and frames since [`Endpoint::bind`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Stats {
    /// Datagrams dropped for a bad MAC.
    pub forged: u64,
    /// Authentic datagrams dropped as another session's, already seen, or outside the window
    /// (including duplicates caused by retransmission).
    pub replayed: u64,
    /// Datagrams dropped for their framing, addressee or sender.
    pub malformed: u64,
    /// Data frames sent again after a timeout or duplicate acks.
    pub retransmitted: u64,
    /// Frames handed to the caller by [`Endpoint::recv`].
    pub delivered: u64,
}

/// What a datagram carries.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A frame of the (from, to) stream.
    Data = 1,
    /// A cumulative acknowledgement of the (to, from) stream.
    Ack = 2,
    /// The sender dropped every frame below `seq` unacknowledged (full queue): stop waiting for them.
    Skip = 3,
}

/// A datagram's authenticated header.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Header {
    /// What it carries.
    pub kind: Kind,
    /// The run's session number.
    pub session: u64,
    /// The sender.
    pub from: PeerId,
    /// The addressee.
    pub to: PeerId,
    /// Frame number, cumulative ack or skip point (see the module doc).
    pub seq: u64,
}

impl Header {
    fn new(kind: Kind, session: u64, from: PeerId, to: PeerId, seq: u64) -> Header {
        Header {
            kind,
            session,
            from,
            to,
            seq,
        }
    }
}

/// Why a datagram was dropped; each maps to a [`Stats`] counter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Reject {
    /// Bad framing, addressee or sender.
    Malformed,
    /// Bad MAC.
    Forged,
    /// Authentic but of another session (or, in an endpoint, already seen).
    Replayed,
}

fn le64(b: &[u8], at: usize) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[at..at + 8]);
    u64::from_le_bytes(a)
}

fn le32(b: &[u8], at: usize) -> u32 {
    let mut a = [0u8; 4];
    a.copy_from_slice(&b[at..at + 4]);
    u32::from_le_bytes(a)
}

/// The keyed MAC state, computed once per key (HMAC's inner and outer pads), cloned per datagram.
#[derive(Clone)]
struct Sealer(HmacSha256);

impl Sealer {
    fn new(key: &Key) -> Sealer {
        Sealer(HmacSha256::new_from_slice(&key.0).expect("HMAC takes a key of any length"))
    }

    fn seal(&self, h: &Header, body: &[u8]) -> Vec<u8> {
        let mut out = Vec::with_capacity(HEADER_LEN + body.len() + TAG_LEN);
        out.push(VERSION);
        out.push(h.kind as u8);
        out.extend_from_slice(&h.session.to_le_bytes());
        out.extend_from_slice(&h.from.to_le_bytes());
        out.extend_from_slice(&h.to.to_le_bytes());
        out.extend_from_slice(&h.seq.to_le_bytes());
        out.extend_from_slice(&u32::try_from(body.len()).unwrap_or(u32::MAX).to_le_bytes());
        out.extend_from_slice(body);
        let mut mac = self.0.clone();
        mac.update(&out);
        out.extend_from_slice(&mac.finalize().into_bytes()[..TAG_LEN]);
        out
    }

    fn open<'a>(
        &self,
        session: u64,
        me: PeerId,
        bytes: &'a [u8],
        known: impl Fn(PeerId) -> bool,
    ) -> Result<(Header, &'a [u8]), Reject> {
        let n = bytes.len();
        if !(HEADER_LEN + TAG_LEN..=MAX_DATAGRAM).contains(&n) || bytes[0] != VERSION {
            return Err(Reject::Malformed);
        }
        let body_len = le32(bytes, 26) as usize;
        let kind = match bytes[1] {
            1 => Kind::Data,
            2 => Kind::Ack,
            3 => Kind::Skip,
            _ => return Err(Reject::Malformed),
        };
        if body_len != n - HEADER_LEN - TAG_LEN || (kind != Kind::Data && body_len != 0) {
            return Err(Reject::Malformed);
        }
        let (signed, tag) = bytes.split_at(n - TAG_LEN);
        let mut mac = self.0.clone();
        mac.update(signed);
        mac.verify_truncated_left(tag).map_err(|_| Reject::Forged)?;
        let h = Header::new(
            kind,
            le64(bytes, 2),
            le32(bytes, 10),
            le32(bytes, 14),
            le64(bytes, 18),
        );
        if h.to != me || !known(h.from) || h.seq >= MAX_SEQ {
            return Err(Reject::Malformed);
        }
        if h.session != session {
            return Err(Reject::Replayed);
        }
        Ok((h, &signed[HEADER_LEN..]))
    }
}

/// Seals a datagram: header, body and MAC, as an endpoint of that key sends it. A body over
/// [`MAX_BODY`] gives a datagram every receiver rejects. Costs one HMAC and one copy of the body.
pub fn seal(key: &Key, header: &Header, body: &[u8]) -> Vec<u8> {
    Sealer::new(key).seal(header, body)
}

/// Checks a datagram as an endpoint `me` of session `session` does (framing, MAC, addressee,
/// session; any sender accepted, no seq history) and returns its header and body. Never panics;
/// reads nothing beyond the framing before the MAC is verified. Costs one HMAC.
pub fn open<'a>(key: &Key, session: u64, me: PeerId, bytes: &'a [u8]) -> Result<(Header, &'a [u8]), Reject> {
    Sealer::new(key).open(session, me, bytes, |_| true)
}

/// Deliberate loss, duplication and reordering of outgoing datagrams, for tests.
struct Faults {
    drop: u32,
    duplicate: u32,
    reorder: u32,
    rng: SplitMix64,
    held: Vec<(Instant, SocketAddr, Vec<u8>)>,
}

impl Faults {
    fn next(&mut self) -> u64 {
        self.rng.next_u64()
    }

    fn roll(&mut self, per_mille: u32) -> bool {
        self.next() % 1000 < u64::from(per_mille)
    }

    fn send(&mut self, socket: &UdpSocket, bytes: &[u8], to: SocketAddr, now: Instant) {
        if self.roll(self.drop) {
            return;
        }
        let copies = if self.roll(self.duplicate) { 2 } else { 1 };
        for _ in 0..copies {
            if self.held.len() < 256 && self.roll(self.reorder) {
                let delay = Duration::from_micros(500 + self.next() % 3000);
                self.held.push((now + delay, to, bytes.to_vec()));
            } else {
                let _ = socket.send_to(bytes, to);
            }
        }
    }

    fn release(&mut self, socket: &UdpSocket, now: Instant) -> Option<Instant> {
        self.held.retain(|(at, to, bytes)| {
            let due = *at <= now;
            if due {
                let _ = socket.send_to(bytes, *to);
            }
            !due
        });
        self.held.iter().map(|h| h.0).min()
    }
}

/// The socket, with optional fault injection on the way out. Send errors count as loss.
struct Wire {
    socket: UdpSocket,
    faults: Option<Faults>,
}

impl Wire {
    fn send(&mut self, bytes: &[u8], to: SocketAddr, now: Instant) {
        match &mut self.faults {
            None => {
                let _ = self.socket.send_to(bytes, to);
            }
            Some(f) => f.send(&self.socket, bytes, to, now),
        }
    }

    /// One datagram into `buf`, waiting at most `wait` for one to arrive. The socket is
    /// non-blocking; waiting is `poll` on unix (precise, unlike a socket read timeout), elsewhere a
    /// sleep of at most 1 ms.
    fn read(&mut self, buf: &mut [u8], wait: Duration) -> Option<usize> {
        for attempt in 0..2 {
            match self.socket.recv_from(buf) {
                Ok((n, _)) => return Some(n),
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                    if attempt == 1 || wait.is_zero() {
                        return None;
                    }
                    wait_readable(&self.socket, wait);
                }
                Err(_) => {
                    // Unexpected (e.g. an ICMP error reported on some systems): do not spin.
                    std::thread::sleep(wait.min(Duration::from_millis(1)));
                    return None;
                }
            }
        }
        None
    }
}

#[cfg(unix)]
fn wait_readable(socket: &UdpSocket, wait: Duration) {
    use rustix::event::{PollFd, PollFlags, Timespec, poll};
    let mut fds = [PollFd::new(socket, PollFlags::IN)];
    let timeout = Timespec::try_from(wait).ok();
    let _ = poll(&mut fds, timeout.as_ref());
}

#[cfg(not(unix))]
fn wait_readable(_socket: &UdpSocket, wait: Duration) {
    std::thread::sleep(wait.min(Duration::from_millis(1)));
}

/// Sending state towards one peer. `queue` holds the sealed frames `front_seq() .. next_seq`, the
/// first `sent` of them transmitted at least once.
#[derive(Default)]
struct Tx {
    next_seq: u64,
    acked: u64,
    queue: VecDeque<Vec<u8>>,
    queue_bytes: usize,
    sent: usize,
    inflight_bytes: usize,
    rto: Duration,
    deadline: Option<Instant>,
    dupacks: u32,
}

impl Tx {
    fn front_seq(&self) -> u64 {
        self.next_seq - self.queue.len() as u64
    }

    fn pop_front(&mut self) {
        if let Some(old) = self.queue.pop_front() {
            self.queue_bytes -= old.len();
            if self.sent > 0 {
                self.sent -= 1;
                self.inflight_bytes -= old.len();
            }
        }
    }

    /// Transmits the queued frames the window admits.
    fn pump(&mut self, wire: &mut Wire, addr: SocketAddr, now: Instant) {
        while let Some(d) = self.queue.get(self.sent) {
            if self.sent as u64 >= WINDOW || (self.sent > 0 && self.inflight_bytes + d.len() > WINDOW_BYTES) {
                break;
            }
            wire.send(d, addr, now);
            self.inflight_bytes += d.len();
            self.sent += 1;
            self.deadline.get_or_insert(now + self.rto);
        }
    }
}

/// Receiving state from one peer. `slots[s % WINDOW]` holds frame `s` for `next < s < next + WINDOW`.
#[derive(Default)]
struct Rx {
    next: u64,
    slots: Vec<Option<Vec<u8>>>,
    held: usize,
    ack_pending: bool,
    unacked: u32,
    last_ack: Option<Instant>,
}

impl Rx {
    fn slot(&mut self, seq: u64) -> &mut Option<Vec<u8>> {
        if self.slots.is_empty() {
            self.slots.resize_with(WINDOW as usize, || None);
        }
        &mut self.slots[(seq % WINDOW) as usize]
    }

    /// Moves the frames buffered from `next` on, in order, to `ready`.
    fn drain(&mut self, from: PeerId, ready: &mut VecDeque<(PeerId, Vec<u8>)>) {
        while self.held > 0 {
            let next = self.next;
            match self.slot(next).take() {
                Some(body) => {
                    ready.push_back((from, body));
                    self.held -= 1;
                    self.next += 1;
                }
                None => break,
            }
        }
    }
}

struct Peer {
    addr: SocketAddr,
    tx: Tx,
    rx: Rx,
}

/// A UDP endpoint of one peer: authenticated, replay-protected, reliable and in order per sender.
/// Single-threaded: drive it by calling [`Endpoint::recv`] regularly.
pub struct Endpoint {
    wire: Wire,
    sealer: Sealer,
    session: u64,
    me: PeerId,
    peers: BTreeMap<PeerId, Peer>,
    ready: VecDeque<(PeerId, Vec<u8>)>,
    rbuf: Box<[u8]>,
    stats: Stats,
    dropped: u64,
    skipped: u64,
}

impl Endpoint {
    /// Bind a UDP socket at `addr` (e.g. 127.0.0.1:0) for peer `me`, in session `session` (a random
    /// u64 chosen per run; datagrams of another session are rejected as replayed). Asks for 4 MiB
    /// socket buffers (the OS may grant less). The peer table starts empty: see [`Endpoint::set_peers`].
    pub fn bind(key: Key, session: u64, me: PeerId, addr: SocketAddr) -> io::Result<Endpoint> {
        use socket2::{Domain, Protocol, Socket, Type};
        let socket = Socket::new(Domain::for_address(addr), Type::DGRAM, Some(Protocol::UDP))?;
        let _ = socket.set_recv_buffer_size(SOCKET_BUFFER);
        let _ = socket.set_send_buffer_size(SOCKET_BUFFER);
        socket.bind(&addr.into())?;
        socket.set_nonblocking(true)?;
        Ok(Endpoint {
            wire: Wire {
                socket: socket.into(),
                faults: None,
            },
            sealer: Sealer::new(&key),
            session,
            me,
            peers: BTreeMap::new(),
            ready: VecDeque::new(),
            rbuf: vec![0u8; MAX_DATAGRAM + 1].into_boxed_slice(),
            stats: Stats::default(),
            dropped: 0,
            skipped: 0,
        })
    }

    /// The bound address (with the port the OS chose for port 0).
    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.wire.socket.local_addr()
    }

    /// Who is where. Datagrams claiming any other sender are dropped as malformed; sending to an
    /// unknown peer is a no-op returning Ok(false). Peers kept from the previous table keep their
    /// streams (at the new address); peers left out are forgotten as by [`Endpoint::forget`]. For a
    /// repeated id the last address counts. O(peers log peers).
    pub fn set_peers(&mut self, peers: Vec<(PeerId, SocketAddr)>) {
        let mut old = std::mem::take(&mut self.peers);
        for (id, addr) in peers {
            let (tx, rx) = (
                Tx {
                    rto: RTO_MIN,
                    ..Tx::default()
                },
                Rx::default(),
            );
            let mut p = old.remove(&id).unwrap_or(Peer { addr, tx, rx });
            p.addr = addr;
            self.peers.insert(id, p);
        }
        let kept = &self.peers;
        self.ready.retain(|(p, _)| kept.contains_key(p));
    }

    /// Send one frame (opaque bytes, up to MAX_BODY = 60_000 bytes) to `to`. Exactly-once, in order,
    /// per (sender, receiver) pair, as long as both are alive: kept for retransmission until
    /// acknowledged. Ok(false) for an unknown peer; Err only for a body over [`MAX_BODY`] (socket
    /// errors count as loss and are retransmitted over). When the destination's queue is full the
    /// oldest unacknowledged frame is dropped (see the module doc). Costs one HMAC, one copy of the
    /// body and at most one datagram, plus due timers.
    pub fn send(&mut self, to: PeerId, body: &[u8]) -> io::Result<bool> {
        if body.len() > MAX_BODY {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!("frame of {} bytes; at most {MAX_BODY}", body.len()),
            ));
        }
        let now = Instant::now();
        let Some(peer) = self.peers.get_mut(&to) else {
            return Ok(false);
        };
        let tx = &mut peer.tx;
        let h = Header::new(Kind::Data, self.session, self.me, to, tx.next_seq);
        let datagram = self.sealer.seal(&h, body);
        while !tx.queue.is_empty()
            && (tx.queue.len() >= MAX_QUEUE || tx.queue_bytes + datagram.len() > MAX_QUEUE_BYTES)
        {
            tx.pop_front();
            self.dropped += 1;
            // The timer sends the skip.
            tx.deadline.get_or_insert(now + tx.rto);
        }
        tx.next_seq += 1;
        tx.queue_bytes += datagram.len();
        tx.queue.push_back(datagram);
        tx.pump(&mut self.wire, peer.addr, now);
        self.housekeeping(now);
        Ok(true)
    }

    /// The next frame delivered in order from some peer, waiting at most `timeout`; does the
    /// protocol's housekeeping (acks, retransmissions) while waiting. None on timeout. With a zero
    /// timeout it still reads the datagrams already queued at the socket (up to 256). Never panics,
    /// whatever arrives. Costs per datagram read: one HMAC if the framing is right, one copy of an
    /// accepted body.
    pub fn recv(&mut self, timeout: Duration) -> Option<(PeerId, Vec<u8>)> {
        let deadline = Instant::now().checked_add(timeout);
        let mut drained = 0;
        loop {
            let now = Instant::now();
            let wake = self.housekeeping(now);
            if let Some(frame) = self.ready.pop_front() {
                self.stats.delivered += 1;
                return Some(frame);
            }
            let left = deadline.map_or(Duration::from_secs(1), |d| d.saturating_duration_since(now));
            let wait = wake.map_or(left, |w| left.min(w.saturating_duration_since(now)));
            if left.is_zero() {
                if drained == DRAIN_CAP {
                    return None;
                }
                drained += 1;
            }
            let Some(n) = self.wire.read(&mut self.rbuf, wait) else {
                if left.is_zero() {
                    return None;
                }
                continue;
            };
            self.handle(n, Instant::now());
        }
    }

    /// Counters since [`Endpoint::bind`].
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// Frames this endpoint dropped unacknowledged from full retransmission queues.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Seqs this endpoint stopped waiting for because their sender dropped them (a skip).
    pub fn skipped(&self) -> u64 {
        self.skipped
    }

    /// Forget a peer declared dead: drop its retransmission queue and reorder buffer (bounded memory
    /// when a peer dies), and its frames not yet returned by [`Endpoint::recv`]. It leaves the peer
    /// table: its datagrams count as malformed and sending to it returns Ok(false). Listing it again
    /// in [`Endpoint::set_peers`] starts both streams afresh from seq 0 (sensible only in a new
    /// session).
    pub fn forget(&mut self, peer: PeerId) {
        self.peers.remove(&peer);
        self.ready.retain(|(p, _)| *p != peer);
    }

    /// Frames queued for `to` and not yet acknowledged (0 for an unknown peer): a sender's
    /// back-pressure signal; keep it well below [`MAX_QUEUE`] to never drop a frame. O(log peers).
    pub fn unacked(&self, to: PeerId) -> usize {
        self.peers.get(&to).map_or(0, |p| p.tx.queue.len())
    }

    /// Frames held in memory: queued for retransmission, buffered out of order, or delivered and
    /// not yet returned by [`Endpoint::recv`]. For tests of the memory bounds.
    #[doc(hidden)]
    pub fn buffered(&self) -> usize {
        let held: usize = self.peers.values().map(|p| p.tx.queue.len() + p.rx.held).sum();
        held + self.ready.len()
    }

    /// For tests: drop, duplicate and delay (reorder) outgoing datagrams (data and acks alike) with
    /// the given probabilities in thousandths, from a deterministic generator seeded by `seed`.
    /// All zero turns it off.
    #[doc(hidden)]
    pub fn set_fault_injection(&mut self, drop: u32, duplicate: u32, reorder: u32, seed: u64) {
        self.wire.faults = (drop > 0 || duplicate > 0 || reorder > 0).then(|| Faults {
            drop,
            duplicate,
            reorder,
            rng: SplitMix64(seed),
            held: Vec::new(),
        });
    }

    /// Sends due acks and skips, retransmits on expired timers; returns when next to wake up.
    fn housekeeping(&mut self, now: Instant) -> Option<Instant> {
        let mut wake: Option<Instant> = None;
        let mut at = |t: Instant| wake = Some(wake.map_or(t, |w| w.min(t)));
        for (&id, peer) in self.peers.iter_mut() {
            let rx = &mut peer.rx;
            if rx.ack_pending {
                let due = match rx.last_ack {
                    Some(t) if rx.unacked < ACK_EVERY => t + ACK_DELAY,
                    _ => now,
                };
                if due <= now {
                    let h = Header::new(Kind::Ack, self.session, self.me, id, rx.next);
                    self.wire.send(&self.sealer.seal(&h, &[]), peer.addr, now);
                    rx.ack_pending = false;
                    rx.unacked = 0;
                    rx.last_ack = Some(now);
                } else {
                    at(due);
                }
            }
            let tx = &mut peer.tx;
            if tx.deadline.is_some_and(|d| d <= now) {
                let front = tx.front_seq();
                if front > tx.acked {
                    let h = Header::new(Kind::Skip, self.session, self.me, id, front);
                    self.wire.send(&self.sealer.seal(&h, &[]), peer.addr, now);
                }
                for d in tx.queue.iter().take(tx.sent) {
                    self.wire.send(d, peer.addr, now);
                }
                self.stats.retransmitted += tx.sent as u64;
                tx.rto = (tx.rto * 2).min(RTO_MAX);
                tx.deadline = (tx.sent > 0 || front > tx.acked).then(|| now + tx.rto);
            }
            if let Some(d) = tx.deadline {
                at(d);
            }
        }
        if let Some(f) = &mut self.wire.faults {
            if let Some(t) = f.release(&self.wire.socket, now) {
                at(t);
            }
        }
        wake
    }

    /// Checks and acts on the datagram in `rbuf[..n]`.
    fn handle(&mut self, n: usize, now: Instant) {
        let peers = &self.peers;
        let opened = self
            .sealer
            .open(self.session, self.me, &self.rbuf[..n], |p| peers.contains_key(&p));
        let (h, body) = match opened {
            Ok(x) => x,
            Err(Reject::Malformed) => return self.stats.malformed += 1,
            Err(Reject::Forged) => return self.stats.forged += 1,
            Err(Reject::Replayed) => return self.stats.replayed += 1,
        };
        let Some(peer) = self.peers.get_mut(&h.from) else {
            return; // `open` checked it is known
        };
        match h.kind {
            Kind::Data => {
                let rx = &mut peer.rx;
                if h.seq < rx.next {
                    // Already delivered: our ack may have been lost.
                    rx.ack_pending = true;
                    return self.stats.replayed += 1;
                }
                if h.seq >= rx.next + WINDOW {
                    return self.stats.replayed += 1;
                }
                rx.ack_pending = true;
                if h.seq == rx.next {
                    self.ready.push_back((h.from, body.to_vec()));
                    rx.next += 1;
                    rx.drain(h.from, &mut self.ready);
                } else {
                    let slot = rx.slot(h.seq);
                    if slot.is_some() {
                        return self.stats.replayed += 1;
                    }
                    *slot = Some(body.to_vec());
                    rx.held += 1;
                }
                rx.unacked = rx.unacked.saturating_add(1);
            }
            Kind::Ack => {
                let tx = &mut peer.tx;
                if h.seq > tx.next_seq || h.seq < tx.acked {
                    return self.stats.replayed += 1;
                }
                if h.seq == tx.acked {
                    if tx.sent > 0 && tx.front_seq() == tx.acked {
                        tx.dupacks += 1;
                        if tx.dupacks >= 3 {
                            tx.dupacks = 0;
                            self.wire.send(&tx.queue[0], peer.addr, now);
                            self.stats.retransmitted += 1;
                        }
                    }
                    return;
                }
                tx.acked = h.seq;
                while tx.front_seq() < tx.acked {
                    tx.pop_front();
                }
                tx.rto = RTO_MIN;
                tx.dupacks = 0;
                tx.deadline = (tx.sent > 0 || tx.front_seq() > tx.acked).then(|| now + tx.rto);
                tx.pump(&mut self.wire, peer.addr, now);
            }
            Kind::Skip => {
                let rx = &mut peer.rx;
                if h.seq < rx.next {
                    return self.stats.replayed += 1;
                }
                rx.ack_pending = true;
                rx.unacked = ACK_EVERY;
                while rx.next < h.seq {
                    if rx.held == 0 {
                        self.skipped += h.seq - rx.next;
                        rx.next = h.seq;
                        break;
                    }
                    let next = rx.next;
                    match rx.slot(next).take() {
                        Some(b) => {
                            self.ready.push_back((h.from, b));
                            rx.held -= 1;
                        }
                        None => self.skipped += 1,
                    }
                    rx.next += 1;
                }
                rx.drain(h.from, &mut self.ready);
            }
        }
    }
}
