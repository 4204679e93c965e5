//! The secure transport: reliable in-order delivery (also under deliberate loss, duplication and
//! reordering), rejection of forged, misaddressed and replayed datagrams, bounded memory, keys.
//! No timing assertions: loops only have generous hang guards.

use dyndiag_live::secure::{
    self, Endpoint, Header, Key, Kind, MAX_BODY, MAX_QUEUE, PeerId, Reject, Stats, TAG_LEN,
};
use proptest::prelude::*;
use std::net::{SocketAddr, UdpSocket};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

const SESSION: u64 = 0x5eed_0000_1234_abcd;
const A: PeerId = 1;
const B: PeerId = 2;
const ZERO: Duration = Duration::ZERO;
const MS: Duration = Duration::from_millis(1);

fn any_addr() -> SocketAddr {
    "127.0.0.1:0".parse().unwrap()
}

fn key() -> Key {
    Key::from_hex(&"3c".repeat(32)).unwrap()
}

/// Two endpoints A and B that know each other.
fn pair() -> (Endpoint, Endpoint) {
    let mut a = Endpoint::bind(key(), SESSION, A, any_addr()).unwrap();
    let mut b = Endpoint::bind(key(), SESSION, B, any_addr()).unwrap();
    a.set_peers(vec![(B, b.local_addr().unwrap())]);
    b.set_peers(vec![(A, a.local_addr().unwrap())]);
    (a, b)
}

/// Frame `i` of `from`'s stream: distinct contents of varying length.
fn frame(from: PeerId, i: u32) -> Vec<u8> {
    let mut v = Vec::new();
    v.extend_from_slice(&from.to_le_bytes());
    v.extend_from_slice(&i.to_le_bytes());
    v.extend(std::iter::repeat_n((i % 251) as u8, (i % 97) as usize));
    v
}

/// Panics (a hang guard, not a timing assertion) when a loop has run absurdly long.
fn guard(start: Instant) {
    assert!(
        start.elapsed() < Duration::from_secs(120),
        "no progress for two minutes"
    );
}

/// Each endpoint, on its own thread, sends `n` frames to the other interleaved with receiving, and
/// checks that the other's `n` frames arrive exactly once and in order. Both keep serving (acks,
/// retransmissions) until both are done.
fn exchange(a: Endpoint, b: Endpoint, n: u32) -> (Endpoint, Endpoint) {
    let done = Arc::new(AtomicUsize::new(0));
    let run = |mut ep: Endpoint, me: PeerId, other: PeerId, done: Arc<AtomicUsize>| {
        std::thread::spawn(move || {
            let start = Instant::now();
            let (mut sent, mut got, mut finished) = (0u32, 0u32, false);
            while done.load(Ordering::SeqCst) < 2 {
                guard(start);
                // Back-pressure: never let the retransmission queue overflow.
                if sent < n && ep.unacked(other) < 2048 {
                    assert!(ep.send(other, &frame(me, sent)).unwrap());
                    sent += 1;
                }
                let wait = if sent < n { ZERO } else { MS };
                while let Some((from, body)) = ep.recv(wait) {
                    assert_eq!(from, other);
                    assert!(got < n, "more frames than were sent");
                    assert_eq!(body, frame(other, got), "frame {got} out of order or corrupted");
                    got += 1;
                }
                if !finished && sent == n && got == n && ep.buffered() == 0 {
                    finished = true;
                    done.fetch_add(1, Ordering::SeqCst);
                }
            }
            assert_eq!(ep.dropped(), 0);
            assert_eq!(ep.skipped(), 0);
            ep
        })
    };
    let ta = run(a, A, B, done.clone());
    let tb = run(b, B, A, done);
    (ta.join().unwrap(), tb.join().unwrap())
}

#[test]
fn ten_thousand_frames_each_way_exactly_once_in_order() {
    let (a, b) = pair();
    let (a, b) = exchange(a, b, 10_000);
    for ep in [&a, &b] {
        let s = ep.stats();
        assert_eq!(s.delivered, 10_000);
        assert_eq!((s.forged, s.malformed), (0, 0));
    }
}

#[test]
fn lossy_duplicating_reordering_network_still_delivers_exactly_once_in_order() {
    let (mut a, mut b) = pair();
    // 30 % dropped, 5 % duplicated, 10 % delayed (reordered), both ways, acks included.
    a.set_fault_injection(300, 50, 100, 1);
    b.set_fault_injection(300, 50, 100, 2);
    let (a, b) = exchange(a, b, 5_000);
    for ep in [&a, &b] {
        let s = ep.stats();
        assert_eq!(s.delivered, 5_000);
        assert!(s.retransmitted > 0);
        assert!(s.replayed > 0, "duplicates were injected");
        assert_eq!((s.forged, s.malformed), (0, 0));
    }
}

fn seal(key: &Key, kind: Kind, session: u64, from: PeerId, to: PeerId, seq: u64, body: &[u8]) -> Vec<u8> {
    secure::seal(
        key,
        &Header {
            kind,
            session,
            from,
            to,
            seq,
        },
        body,
    )
}

/// Waits until `ep` has counted `more` datagrams beyond `before` (delivering nothing meanwhile).
fn settle(ep: &mut Endpoint, before: Stats, more: u64) -> Stats {
    let total = |s: Stats| s.forged + s.replayed + s.malformed;
    let start = Instant::now();
    while total(ep.stats()) < total(before) + more {
        guard(start);
        assert_eq!(ep.recv(MS), None, "a rejected datagram was delivered");
    }
    ep.stats()
}

#[test]
fn forged_misaddressed_replayed_and_foreign_datagrams_are_rejected_and_counted() {
    let (mut a, mut b) = pair();
    // A reaches B through a spy that forwards and keeps copies; B acks A directly.
    let spy = UdpSocket::bind(any_addr()).unwrap();
    spy.set_nonblocking(true).unwrap();
    let b_addr = b.local_addr().unwrap();
    a.set_peers(vec![(B, spy.local_addr().unwrap())]);
    let mut buf = vec![0u8; 70_000];
    // Forwards what the spy holds; keeps the first datagram of seq `i`.
    let mut forward = |captured: &mut Option<Vec<u8>>, i: u32| {
        while let Ok((n, _)) = spy.recv_from(&mut buf) {
            if captured.is_none() && n >= 26 && buf[18..26] == u64::from(i).to_le_bytes() {
                *captured = Some(buf[..n].to_vec());
            }
            spy.send_to(&buf[..n], b_addr).unwrap();
        }
    };
    // A sends frame `i`; B receives it; A's queue empties. Returns the datagram as A sent it.
    let mut relay = |a: &mut Endpoint, b: &mut Endpoint, i: u32| -> Vec<u8> {
        assert!(a.send(B, &frame(A, i)).unwrap());
        let (mut captured, mut got, start) = (None, false, Instant::now());
        while !got || a.buffered() > 0 {
            guard(start);
            forward(&mut captured, i);
            if let Some(f) = b.recv(MS) {
                assert!(!got);
                assert_eq!(f, (A, frame(A, i)));
                got = true;
            }
            a.recv(ZERO);
        }
        captured.unwrap()
    };
    let first = relay(&mut a, &mut b, 0);
    relay(&mut a, &mut b, 1);

    let attacker = UdpSocket::bind(any_addr()).unwrap();
    let attack = |b: &mut Endpoint, datagram: &[u8]| {
        let before = b.stats();
        attacker.send_to(datagram, b_addr).unwrap();
        let after = settle(b, before, 1);
        Stats {
            forged: after.forged - before.forged,
            replayed: after.replayed - before.replayed,
            malformed: after.malformed - before.malformed,
            retransmitted: 0,
            delivered: after.delivered - before.delivered,
        }
    };
    let only = |forged, replayed, malformed| Stats {
        forged,
        replayed,
        malformed,
        ..Stats::default()
    };

    // Random bytes of random lengths (deterministic generator).
    let mut x = 0x1234_5678_u64;
    for len in [0usize, 1, 17, 45, 46, 47, 100, 1500] {
        let junk: Vec<u8> = (0..len)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                x as u8
            })
            .collect();
        assert_eq!(attack(&mut b, &junk), only(0, 0, 1), "junk of {len} bytes");
    }
    // Correct-looking header (next seq, right session and names) sealed with another key.
    let other = Key::from_hex(&"3d".repeat(32)).unwrap();
    assert_eq!(
        attack(&mut b, &seal(&other, Kind::Data, SESSION, A, B, 2, b"evil")),
        only(1, 0, 0)
    );
    // A forged ack, and a right datagram with its MAC flipped.
    assert_eq!(
        attack(&mut b, &seal(&other, Kind::Ack, SESSION, A, B, 2, b"")),
        only(1, 0, 0)
    );
    let mut flipped = seal(&key(), Kind::Data, SESSION, A, B, 2, b"evil");
    *flipped.last_mut().unwrap() ^= 1;
    assert_eq!(attack(&mut b, &flipped), only(1, 0, 0));
    // The right key but another addressee, or a sender not in B's table.
    assert_eq!(
        attack(&mut b, &seal(&key(), Kind::Data, SESSION, A, 3, 2, b"evil")),
        only(0, 0, 1)
    );
    assert_eq!(
        attack(&mut b, &seal(&key(), Kind::Data, SESSION, 7, B, 0, b"evil")),
        only(0, 0, 1)
    );
    // A's first datagram again, verbatim: a replay.
    assert_eq!(attack(&mut b, &first), only(0, 1, 0));
    // Another session's datagram, with the same key, for the next seq.
    assert_eq!(
        attack(&mut b, &seal(&key(), Kind::Data, SESSION ^ 1, A, B, 2, b"evil")),
        only(0, 1, 0)
    );
    // Authentic but stale or impossible: an ack of frames B never sent, a skip below delivered.
    assert_eq!(
        attack(&mut b, &seal(&key(), Kind::Ack, SESSION, A, B, 1000, b"")),
        only(0, 1, 0)
    );
    assert_eq!(
        attack(&mut b, &seal(&key(), Kind::Skip, SESSION, A, B, 1, b"")),
        only(0, 1, 0)
    );
    // Wrong version, unknown kind, an ack with a body: malformed.
    let mut v2 = seal(&key(), Kind::Data, SESSION, A, B, 2, b"evil");
    v2[0] = 2;
    assert_eq!(attack(&mut b, &v2), only(0, 0, 1));
    let mut k9 = seal(&key(), Kind::Data, SESSION, A, B, 2, b"evil");
    k9[1] = 9;
    assert_eq!(attack(&mut b, &k9), only(0, 0, 1));
    assert_eq!(
        attack(&mut b, &seal(&key(), Kind::Ack, SESSION, A, B, 0, b"x")),
        only(0, 0, 1)
    );

    // The real stream is unaffected: frame 2 (the seq the forgeries claimed) arrives as A sent it.
    relay(&mut a, &mut b, 2);
    relay(&mut a, &mut b, 3);
    assert_eq!(b.stats().delivered, 4);
    assert_eq!(a.stats().forged + a.stats().malformed, 0);
}

#[test]
fn open_and_seal_round_trip_and_reject_tampering() {
    let k = key();
    let d = seal(&k, Kind::Data, SESSION, A, B, 42, b"body");
    let (h, body) = secure::open(&k, SESSION, B, &d).unwrap();
    assert_eq!(
        h,
        Header {
            kind: Kind::Data,
            session: SESSION,
            from: A,
            to: B,
            seq: 42
        }
    );
    assert_eq!(body, b"body");
    assert_eq!(secure::open(&k, SESSION, A, &d), Err(Reject::Malformed));
    assert_eq!(secure::open(&k, SESSION + 1, B, &d), Err(Reject::Replayed));
    assert_eq!(
        secure::open(&Key::generate().unwrap(), SESSION, B, &d),
        Err(Reject::Forged)
    );
    let big = seal(&k, Kind::Data, SESSION, A, B, 0, &vec![7; MAX_BODY]);
    assert!(secure::open(&k, SESSION, B, &big).is_ok());
    let too_big = seal(&k, Kind::Data, SESSION, A, B, 0, &vec![7; MAX_BODY + 1]);
    assert_eq!(secure::open(&k, SESSION, B, &too_big), Err(Reject::Malformed));
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2048))]

    #[test]
    fn opening_arbitrary_bytes_never_panics_nor_accepts(bytes in proptest::collection::vec(any::<u8>(), 0..200)) {
        prop_assert!(secure::open(&key(), SESSION, B, &bytes).is_err());
    }

    #[test]
    fn opening_well_framed_arbitrary_datagrams_never_accepts(
        kind in 0u8..5, session in any::<u64>(), from in any::<u32>(), seq in any::<u64>(),
        body in proptest::collection::vec(any::<u8>(), 0..100), tag in any::<[u8; TAG_LEN]>(),
    ) {
        let mut d = vec![1, kind];
        d.extend_from_slice(&session.to_le_bytes());
        d.extend_from_slice(&from.to_le_bytes());
        d.extend_from_slice(&B.to_le_bytes());
        d.extend_from_slice(&seq.to_le_bytes());
        d.extend_from_slice(&(body.len() as u32).to_le_bytes());
        d.extend_from_slice(&body);
        d.extend_from_slice(&tag);
        prop_assert!(secure::open(&key(), SESSION, B, &d).is_err());
    }

    #[test]
    fn any_single_byte_change_is_rejected(at in 0usize..60, bit in 0u8..8) {
        let d = seal(&key(), Kind::Data, SESSION, A, B, 5, b"0123456789abcd");
        let mut t = d.clone();
        let at = at % d.len();
        t[at] ^= 1 << bit;
        prop_assert!(secure::open(&key(), SESSION, B, &t).is_err());
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn receiving_arbitrary_bytes_never_panics_nor_delivers(
        datagrams in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..300), 1..8),
    ) {
        let (_a, mut b) = pair();
        let sock = UdpSocket::bind(any_addr()).unwrap();
        for d in &datagrams {
            sock.send_to(d, b.local_addr().unwrap()).unwrap();
        }
        let after = settle(&mut b, Stats::default(), datagrams.len() as u64);
        prop_assert_eq!(after.delivered, 0);
        prop_assert_eq!(b.buffered(), 0);
    }
}

#[test]
fn a_flood_of_forged_datagrams_leaves_buffers_empty() {
    let (mut a, mut b) = pair();
    let b_addr = b.local_addr().unwrap();
    let sock = UdpSocket::bind(any_addr()).unwrap();
    let mut x = 0x9e37_79b9_u64;
    let mut rand = move || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        x
    };
    let mut sent = 0u64;
    for _ in 0..500 {
        for _ in 0..200 {
            let len = (rand() % 120) as usize;
            let mut d: Vec<u8> = (0..len).map(|_| rand() as u8).collect();
            if rand() % 2 == 0 {
                // Well framed: from A to B, next seqs, random MAC: reaches the MAC check.
                d = seal(&key(), Kind::Data, SESSION, A, B, rand() % 4, &d);
                let n = d.len();
                for byte in &mut d[n - TAG_LEN..] {
                    *byte = rand() as u8;
                }
            }
            sock.send_to(&d, b_addr).unwrap();
            sent += 1;
        }
        let s = settle(&mut b, Stats::default(), sent);
        assert_eq!(s.forged + s.malformed + s.replayed, sent);
        assert_eq!(b.buffered(), 0);
    }
    assert_eq!(sent, 100_000);
    assert!(b.stats().forged > 40_000 && b.stats().malformed > 40_000);
    assert_eq!(b.stats().replayed, 0);
    assert_eq!(b.stats().delivered, 0);
    // Still in service.
    a.send(B, b"after the flood").unwrap();
    let start = Instant::now();
    loop {
        guard(start);
        a.recv(ZERO);
        if let Some(f) = b.recv(MS) {
            assert_eq!(f, (A, b"after the flood".to_vec()));
            break;
        }
    }
}

#[test]
fn retransmission_queue_is_bounded_and_a_stream_recovers_from_dropped_frames() {
    let (mut a, mut b) = pair();
    let silent = UdpSocket::bind(any_addr()).unwrap();
    a.set_peers(vec![(B, silent.local_addr().unwrap())]);
    let n = MAX_QUEUE as u32 + 808;
    for i in 0..n {
        assert!(a.send(B, &frame(A, i)).unwrap());
    }
    assert_eq!(a.buffered(), MAX_QUEUE);
    assert_eq!(a.unacked(B), MAX_QUEUE);
    assert_eq!(a.dropped(), 808);
    // B becomes reachable: A tells it to skip what was dropped, then delivers the rest in order.
    a.set_peers(vec![(B, b.local_addr().unwrap())]);
    let mut next = 808;
    let start = Instant::now();
    while next < n || a.buffered() > 0 {
        guard(start);
        a.recv(ZERO);
        while let Some((from, body)) = b.recv(MS) {
            assert_eq!((from, body), (A, frame(A, next)));
            next += 1;
        }
    }
    assert_eq!(b.skipped(), 808);
    assert_eq!(b.stats().delivered, u64::from(n) - 808);
}

#[test]
fn unknown_peers_forgotten_peers_and_oversized_frames() {
    let (mut a, b) = pair();
    assert!(!a.send(99, b"nobody").unwrap());
    assert!(a.send(B, &vec![0; MAX_BODY + 1]).is_err());
    let silent = UdpSocket::bind(any_addr()).unwrap();
    a.set_peers(vec![(B, silent.local_addr().unwrap())]);
    for i in 0..100 {
        a.send(B, &frame(A, i)).unwrap();
    }
    assert_eq!(a.buffered(), 100);
    a.forget(B);
    assert_eq!(a.buffered(), 0);
    assert!(!a.send(B, b"gone").unwrap());
    drop(b);
}

#[test]
fn largest_frames_arrive() {
    let (mut a, mut b) = pair();
    let big: Vec<u8> = (0..MAX_BODY).map(|i| (i % 253) as u8).collect();
    for _ in 0..20 {
        a.send(B, &big).unwrap();
    }
    let (mut got, start) = (0, Instant::now());
    while got < 20 || a.buffered() > 0 {
        guard(start);
        a.recv(ZERO);
        if let Some(f) = b.recv(MS) {
            assert_eq!(f, (A, big.clone()));
            got += 1;
        }
    }
}

#[test]
fn keys_round_trip_hide_in_debug_and_check_their_file() {
    let k = Key::generate().unwrap();
    let hex = k.to_hex();
    assert_eq!(hex.len(), 64);
    assert_eq!(
        Key::from_hex(&format!("  {}\n", hex.to_uppercase()))
            .unwrap()
            .to_hex(),
        hex
    );
    let shown = format!("{k:?}");
    assert!(
        !shown.contains(&hex[..8]) && !shown.contains(&hex),
        "Debug shows the key: {shown}"
    );
    assert!(Key::from_hex(&hex[..63]).is_err());
    assert!(Key::from_hex(&format!("{}g", &hex[..63])).is_err());
    assert!(Key::from_hex("").is_err());

    let dir = std::env::temp_dir().join(format!("dyndiag-secure-key-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("key");
    std::fs::write(&path, format!("{hex}\n")).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o644)).unwrap();
        let e = Key::from_file(&path).unwrap_err();
        assert!(
            e.contains(&path.display().to_string()) && e.contains("0644"),
            "{e}"
        );
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o600)).unwrap();
    }
    assert_eq!(Key::from_file(&path).unwrap().to_hex(), hex);
    std::fs::write(&path, "not a key").unwrap();
    let e = Key::from_file(&path).unwrap_err();
    assert!(e.contains(&path.display().to_string()), "{e}");
    let missing = dir.join("missing");
    assert!(
        Key::from_file(&missing)
            .unwrap_err()
            .contains(&missing.display().to_string())
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
