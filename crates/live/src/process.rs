//! The UDP transport with one OS process per module and one for the DT.
//!
//! The supervisor (the `dyndiag live` process) writes a session file (the model, the faults, the
//! settings; no secret), starts the DT and every module as child processes of the same executable
//! (`dyndiag __live-dt SESSION`, `dyndiag __live-node SESSION M`), and gives each, on its standard
//! input, the run's key and session number (never on a command line or in a file); each child binds an
//! authenticated endpoint ([`crate::secure`]) and reports its UDP port (a `PORT n` line on its standard
//! output); the supervisor then sends every child the address book (one JSON line), watches the
//! children, tells the DT at once when a module's process exits (an authenticated `Exited` message),
//! and waits for the DT's report (a JSON line).

use std::io::{BufRead, BufReader, Write};
use std::net::{Ipv4Addr, SocketAddr};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use dyndiag_parallel::export::{from_json, to_doc};
use dyndiag_parallel::synth::ParallelModel;
use dyndiag_parallel::verify::verify;

use crate::dt::Dt;
use crate::faults::{FaultSpec, node_faults, parse};
use crate::live::{LiveConfig, Transport, dt_loop, node_loop};
use crate::msg::{Msg, NodeStats};
use crate::node::Node;
use crate::plan::{Peer, Plan};
use crate::report::{Report, Traffic};
use crate::secure::{self, Endpoint, Key, PeerId};

/// What every child reads from the session file.
#[derive(serde::Serialize, serde::Deserialize)]
struct Session {
    model: serde_json::Value,
    faults: Vec<String>,
    config: LiveConfig,
}

/// The first line a child reads on its standard input.
#[derive(serde::Serialize, serde::Deserialize)]
struct Secret {
    key: String,
    session: u64,
}

/// The address book sent to every child, and written to `--ports-file`.
#[derive(serde::Serialize, serde::Deserialize)]
pub struct Addresses {
    /// UDP port of each module.
    pub modules: Vec<u16>,
    /// UDP port of the DT.
    pub dt: u16,
    /// UDP port of the supervisor.
    pub supervisor: u16,
    /// The run's session number.
    pub session: u64,
}

fn peer_id(p: Peer) -> PeerId {
    match p {
        Peer::Module(m) => m as PeerId,
        Peer::Dt => secure::DT,
        Peer::Supervisor => secure::SUPERVISOR,
    }
}

fn peer_of(id: PeerId) -> Peer {
    match id {
        secure::DT => Peer::Dt,
        secure::SUPERVISOR => Peer::Supervisor,
        m => Peer::Module(m as usize),
    }
}

/// The live system's messages over an authenticated, reliable UDP endpoint.
pub struct Udp {
    ep: Endpoint,
    buf: Vec<u8>,
    undecodable: u64,
}

impl Udp {
    /// An endpoint of peer `me` on an ephemeral port of 127.0.0.1.
    pub fn bind(key: Key, session: u64, me: Peer) -> std::io::Result<Self> {
        let addr = SocketAddr::from((Ipv4Addr::LOCALHOST, 0));
        Ok(Udp {
            ep: Endpoint::bind(key, session, peer_id(me), addr)?,
            buf: Vec::new(),
            undecodable: 0,
        })
    }

    /// The bound port.
    pub fn port(&self) -> u16 {
        self.ep.local_addr().map(|a| a.port()).unwrap_or(0)
    }

    /// Every peer of the run at its port of 127.0.0.1.
    pub fn set_book(&mut self, a: &Addresses) {
        let at = |p: u16| SocketAddr::from((Ipv4Addr::LOCALHOST, p));
        let mut peers: Vec<(PeerId, SocketAddr)> = a
            .modules
            .iter()
            .enumerate()
            .map(|(m, &p)| (m as PeerId, at(p)))
            .collect();
        peers.push((secure::DT, at(a.dt)));
        peers.push((secure::SUPERVISOR, at(a.supervisor)));
        self.ep.set_peers(peers);
    }
}

impl Transport for Udp {
    fn send(&mut self, to: Peer, msg: &Msg) {
        msg.encode(&mut self.buf);
        let _ = self.ep.send(peer_id(to), &self.buf);
    }
    fn recv(&mut self, timeout: Duration) -> Option<(Peer, Msg)> {
        let (from, body) = self.ep.recv(timeout)?;
        match Msg::decode(&body) {
            Some(m) => Some((peer_of(from), m)),
            None => {
                self.undecodable += 1;
                None
            }
        }
    }
    fn rejected(&self) -> (u64, u64, u64) {
        let s = self.ep.stats();
        (s.forged, s.replayed, s.malformed + self.undecodable)
    }
}

fn load(session: &Path) -> Result<(ParallelModel, Vec<FaultSpec>, LiveConfig), String> {
    let text = std::fs::read_to_string(session).map_err(|e| format!("{}: {e}", session.display()))?;
    let s: Session = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", session.display()))?;
    let (_, model) =
        from_json(&session.display().to_string(), &s.model.to_string()).map_err(|e| e.to_string())?;
    let specs = s
        .faults
        .iter()
        .map(|f| parse(f, &model.modules, &model.edges).map_err(|e| e.to_string()))
        .collect::<Result<Vec<_>, _>>()?;
    Ok((model, specs, s.config))
}

fn read_line(what: &str) -> Result<String, String> {
    let mut line = String::new();
    std::io::stdin()
        .lock()
        .read_line(&mut line)
        .map_err(|e| format!("{what}: {e}"))?;
    Ok(line)
}

/// Read the secret, bind, report the port, read the address book.
fn handshake(me: Peer) -> Result<Udp, String> {
    let s: Secret = serde_json::from_str(&read_line("key")?).map_err(|e| format!("key line: {e}"))?;
    let key = Key::from_hex(&s.key)?;
    let mut udp = Udp::bind(key, s.session, me).map_err(|e| e.to_string())?;
    println!("PORT {}", udp.port());
    std::io::stdout().flush().map_err(|e| e.to_string())?;
    let a: Addresses =
        serde_json::from_str(&read_line("address book")?).map_err(|e| format!("address book: {e}"))?;
    udp.set_book(&a);
    Ok(udp)
}

/// The body of a module process.
pub fn node_process(session: &Path, module: usize) -> Result<(), String> {
    let (model, specs, cfg) = load(session)?;
    if module >= model.modules.len() {
        return Err(format!("no module {module}"));
    }
    let plan = Plan::new(&model);
    let faults = node_faults(&specs, &plan);
    let mut udp = handshake(Peer::Module(module))?;
    let node = Node::new(
        module,
        plan.nodes[module].clone(),
        cfg.model,
        faults[module].clone(),
    );
    let (stats, end) = node_loop(node, &mut udp, &cfg);
    if end == crate::live::End::Crashed {
        // The injected crash: the process dies without a word.
        std::process::exit(99);
    }
    // Stay a little so that the endpoint acknowledges the DT's last messages, then report.
    let until = Instant::now() + Duration::from_millis(50);
    while Instant::now() < until {
        let _ = udp.recv(Duration::from_millis(5));
    }
    println!(
        "STATS {}",
        serde_json::to_string(&stats).map_err(|e| e.to_string())?
    );
    Ok(())
}

/// The body of the DT process: prints the report as one JSON line.
pub fn dt_process(session: &Path) -> Result<(), String> {
    let t0 = Instant::now();
    let (model, specs, cfg) = load(session)?;
    let plan = Plan::new(&model);
    let mut udp = handshake(Peer::Dt)?;
    let mut dt = Dt::new(&model, &plan);
    dt.checking = cfg.model;
    let items = dt_loop(&mut dt, &mut udp, model.modules.len(), &cfg, &mut || Vec::new());
    // Let the Stop messages be acknowledged (retransmitted if lost).
    let until = Instant::now() + Duration::from_millis(100);
    while Instant::now() < until {
        let _ = udp.recv(Duration::from_millis(5));
    }
    let (forged, replayed, malformed) = udp.rejected();
    let traffic = Traffic {
        exchanges: items,
        forged,
        replayed,
        malformed,
        seconds: t0.elapsed().as_secs_f64(),
        ..Traffic::default()
    };
    let r = Report::new("udp", &dt, &model, &specs, &cfg, traffic);
    println!("{}", serde_json::to_string(&r).map_err(|e| e.to_string())?);
    Ok(())
}

fn read_port(child: &mut Child) -> Result<(u16, BufReader<std::process::ChildStdout>), String> {
    let out = child.stdout.take().ok_or("no stdout")?;
    let mut reader = BufReader::new(out);
    let mut line = String::new();
    reader.read_line(&mut line).map_err(|e| e.to_string())?;
    let port = line
        .trim()
        .strip_prefix("PORT ")
        .and_then(|p| p.parse().ok())
        .ok_or_else(|| format!("a child did not report its port (said {line:?})"))?;
    Ok((port, reader))
}

/// Writes the bytes as the file at the path, or says why not.
pub type WriteFile = fn(&Path, &[u8]) -> Result<(), String>;

/// Where the supervisor's run keeps its files and secrets.
#[derive(Clone, Debug, Default)]
pub struct UdpOptions {
    /// The run's key (a fresh random one if `None`).
    pub key: Option<Key>,
    /// Write the address book here once known (for tools that talk to the system, and tests).
    pub ports_file: Option<PathBuf>,
    /// How to write `ports_file` (default: `std::fs::write`); a caller with rules of its own for
    /// the files it writes (atomic replacement, devices and FIFOs written in place) passes them here.
    pub write_file: Option<WriteFile>,
}

/// Run the system as OS processes over authenticated UDP. `exe` is the `dyndiag` executable
/// (children are started as `exe __live-dt` / `exe __live-node`); `work` is a folder for the session
/// file.
pub fn run_udp(
    model: &ParallelModel,
    specs: &[FaultSpec],
    cfg: &LiveConfig,
    exe: &Path,
    work: &Path,
) -> Result<Report, String> {
    run_udp_with(model, specs, cfg, exe, work, &UdpOptions::default())
}

/// [`run_udp`] with a given key and an address-book file.
pub fn run_udp_with(
    model: &ParallelModel,
    specs: &[FaultSpec],
    cfg: &LiveConfig,
    exe: &Path,
    work: &Path,
    opts: &UdpOptions,
) -> Result<Report, String> {
    let key = match &opts.key {
        Some(k) => k.clone(),
        None => Key::generate().map_err(|e| format!("cannot draw a key: {e}"))?,
    };
    let session_no = {
        let mut b = [0u8; 8];
        getrandom::fill(&mut b).map_err(|e| format!("cannot draw a session number: {e}"))?;
        u64::from_le_bytes(b)
    };
    let session = work.join(format!("live-session-{}.json", std::process::id()));
    let doc = to_doc(model, &verify(model), None);
    let s = Session {
        model: serde_json::to_value(&doc).map_err(|e| e.to_string())?,
        faults: specs.iter().map(|f| f.text.clone()).collect(),
        config: cfg.clone(),
    };
    std::fs::write(&session, serde_json::to_vec(&s).map_err(|e| e.to_string())?)
        .map_err(|e| format!("{}: {e}", session.display()))?;
    let spawn = |args: &[String]| {
        Command::new(exe)
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .map_err(|e| format!("cannot start {}: {e}", exe.display()))
    };
    let sess = session.display().to_string();
    let mut children: Vec<Child> = Vec::new();
    let result = (|| {
        children.push(spawn(&["__live-dt".into(), sess.clone()])?);
        for m in 0..model.modules.len() {
            children.push(spawn(&["__live-node".into(), sess.clone(), m.to_string()])?);
        }
        let secret = serde_json::to_string(&Secret {
            key: key.to_hex(),
            session: session_no,
        })
        .map_err(|e| e.to_string())?
            + "\n";
        for child in children.iter_mut() {
            if let Some(stdin) = child.stdin.as_mut() {
                stdin.write_all(secret.as_bytes()).map_err(|e| e.to_string())?;
                stdin.flush().map_err(|e| e.to_string())?;
            }
        }
        let mut me = Udp::bind(key.clone(), session_no, Peer::Supervisor).map_err(|e| e.to_string())?;
        let mut ports = Vec::new();
        let mut outs = Vec::new();
        for child in &mut children {
            let (p, r) = read_port(child)?;
            ports.push(p);
            outs.push(r);
        }
        let book = Addresses {
            dt: ports[0],
            modules: ports[1..].to_vec(),
            supervisor: me.port(),
            session: session_no,
        };
        me.set_book(&book);
        let line = serde_json::to_string(&book).map_err(|e| e.to_string())? + "\n";
        if let Some(f) = &opts.ports_file {
            match opts.write_file {
                Some(write) => write(f, line.as_bytes())?,
                None => std::fs::write(f, &line).map_err(|e| format!("{}: {e}", f.display()))?,
            }
        }
        for child in children.iter_mut() {
            if let Some(stdin) = child.stdin.as_mut() {
                stdin.write_all(line.as_bytes()).map_err(|e| e.to_string())?;
                stdin.flush().map_err(|e| e.to_string())?;
            }
        }
        // The DT's report arrives on its standard output; meanwhile, watch the modules.
        let mut outs = outs.into_iter();
        let mut dt_out = outs.next().ok_or("no DT")?;
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            let mut line = String::new();
            let _ = dt_out.read_line(&mut line);
            let _ = tx.send(line);
        });
        let mut reported = vec![false; model.modules.len()];
        let line = loop {
            if let Ok(line) = rx.try_recv() {
                break line;
            }
            if let Ok(Some(st)) = children[0].try_wait() {
                // The DT ended; its last words may still be on the way.
                match rx.recv_timeout(Duration::from_secs(1)) {
                    Ok(line) => break line,
                    Err(_) => return Err(format!("the DT process ended ({st}) without a report")),
                }
            }
            for m in 0..model.modules.len() {
                if !reported[m] && matches!(children[m + 1].try_wait(), Ok(Some(_))) {
                    reported[m] = true;
                    me.send(Peer::Dt, &Msg::Exited { module: m as u32 });
                }
            }
            // Drive the endpoint (acknowledgements, retransmissions).
            let _ = me.recv(Duration::from_millis(5));
        };
        let mut report: Report = serde_json::from_str(&line)
            .map_err(|e| format!("the DT process did not report ({e}; said {line:?})"))?;
        // Collect the modules' counters; stragglers are stopped after a grace period.
        let deadline = Instant::now() + Duration::from_secs(5);
        for (child, mut out) in children[1..].iter_mut().zip(outs) {
            while Instant::now() < deadline {
                if let Ok(Some(_)) = child.try_wait() {
                    break;
                }
                std::thread::sleep(Duration::from_millis(10));
            }
            let _ = child.kill();
            let _ = child.wait();
            let mut rest = String::new();
            let _ = std::io::Read::read_to_string(&mut out, &mut rest);
            for l in rest.lines() {
                if let Some(s) = l
                    .strip_prefix("STATS ")
                    .and_then(|j| serde_json::from_str::<NodeStats>(j).ok())
                {
                    report.exchanges += s.exchanges;
                    report.late_messages += s.late;
                    report.rejected.forged += s.forged;
                    report.rejected.replayed += s.replayed;
                    report.rejected.malformed += s.malformed;
                }
            }
        }
        let (f, r, m) = me.rejected();
        report.rejected.forged += f;
        report.rejected.replayed += r;
        report.rejected.malformed += m;
        Ok(report)
    })();
    for child in children.iter_mut() {
        let _ = child.kill();
        let _ = child.wait();
    }
    let _ = std::fs::remove_file(&session);
    result
}
