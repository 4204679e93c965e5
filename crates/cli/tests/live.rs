//! `dyndiag live` over authenticated UDP with one OS process per module: fault-free on graphs whose
//! outputs feed other modules, every fault kind detected and named, a module process killed from outside
//! (an output included), and forged, replayed and malformed datagrams sent to the running system.

use std::net::UdpSocket;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use dyndiag_live::msg::{Clock, Frame, Item, Msg};
use dyndiag_live::secure::{self, Header, Key, Kind};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn live_on(graph: &Path, args: &[&str]) -> serde_json::Value {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("live.json");
    let o = Command::new(env!("CARGO_BIN_EXE_dyndiag"))
        .arg("live")
        .arg(graph)
        .args(["--transport", "udp"])
        .args(args)
        .arg("--json")
        .arg(&json)
        .current_dir(repo())
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(
        stdout.starts_with(&format!("verdict: {}", r["verdict"].as_str().unwrap())),
        "the verdict is printed first: {stdout}"
    );
    r
}

fn live(args: &[&str]) -> serde_json::Value {
    live_on(Path::new("examples/auv/software.toml"), args)
}

fn assert_clean(r: &serde_json::Value) {
    assert_eq!(r["false_alarms"], 0, "{r}");
    assert_eq!(r["addressing_failures"], 0, "{r}");
    assert_eq!(r["detected"], false, "{r}");
    assert_eq!(r["observations"].as_array().unwrap().len(), 0, "{r}");
    assert_eq!(r["outages"].as_array().unwrap().len(), 0, "{r}");
    assert!(r["verdict"].as_str().unwrap().starts_with("no fault"), "{r}");
    assert!(r["responses_checked"].as_u64().unwrap() > 0, "{r}");
}

#[test]
fn udp_fault_free_on_the_example_and_on_outputs_that_feed_others() {
    let r = live(&["--periods", "200", "--jitter-us", "50"]);
    assert_clean(&r);
    assert!(r["exchanges"].as_u64().unwrap() >= 200 * 40);
    let dir = tempfile::tempdir().unwrap();
    // The smallest case (an output that feeds a module) and an output inside a feedback loop.
    let graphs = [
        "inputs = [\"A\"]\noutputs = [\"A\", \"B\"]\nmodules = [\"A\", \"B\"]\nedges = [[\"A\", \"B\"]]\n",
        "inputs = [\"S\"]\noutputs = [\"C\"]\nmodules = [\"S\", \"P\", \"C\", \"M\"]\nedges = [[\"S\", \"P\"], [\"P\", \"C\"], [\"C\", \"M\"], [\"M\", \"P\"], [\"C\", \"P\"]]\n",
    ];
    for (i, g) in graphs.iter().enumerate() {
        let f = dir.path().join(format!("g{i}.toml"));
        std::fs::write(&f, g).unwrap();
        for jitter in ["0", "100"] {
            let r = live_on(
                &f,
                &["--periods", "300", "--jitter-us", jitter, "--link-dim", "2"],
            );
            assert_clean(&r);
        }
    }
}

#[test]
fn udp_detects_and_names_every_fault_kind() {
    for spec in [
        "lost:SONAR_NAV->KF@20",
        "duplicate:KF->SINS_CORR@20",
        "misroute:KF->NAV_SOL:DSP_DIAG@20",
        "wrong-source:SINS_NAV->KF:GNSS_QC@20",
    ] {
        let r = live(&["--periods", "70", "--inject", spec]);
        assert_eq!(r["detected"], true, "{spec}: {r}");
        assert_eq!(r["false_alarms"], 0, "{spec}: {r}");
        assert!(r["verdict"].as_str().unwrap().starts_with("FAULT"), "{r}");
        let latency = r["detection_latency"].as_u64().unwrap();
        assert!(latency <= r["full_test_cycle"].as_u64().unwrap(), "{spec}: {r}");
        let (a, b) = spec
            .split_once(':')
            .unwrap()
            .1
            .split('@')
            .next()
            .unwrap()
            .split(':')
            .next()
            .unwrap()
            .split_once("->")
            .unwrap();
        let suspects = r["suspects"].as_array().unwrap();
        assert!(suspects.iter().any(|s| s[0] == a && s[1] == b), "{spec}: {r}");
    }
    let r = live(&["--periods", "60", "--inject", "crash:KF@20"]);
    assert!(r["verdict"].as_str().unwrap().contains("module KF exited"), "{r}");
    assert_eq!(r["addressing_failures"], 0, "{r}");
}

/// `dyndiag live` on the example over UDP in the background, its report to `json`.
fn spawn_udp(args: &[&str], json: &Path) -> Child {
    Command::new(env!("CARGO_BIN_EXE_dyndiag"))
        .args(["live", "examples/auv/software.toml", "--transport", "udp"])
        .args(args)
        .arg("--json")
        .arg(json)
        .current_dir(repo())
        .stdout(Stdio::null())
        .spawn()
        .unwrap()
}

/// The child process of `parent` running module `target` (by its index on the command line).
fn module_process(parent: &Child, target: &str) -> Option<String> {
    for entry in std::fs::read_dir("/proc").ok()?.flatten() {
        let Ok(cmd) = std::fs::read(entry.path().join("cmdline")) else {
            continue;
        };
        let args: Vec<&[u8]> = cmd.split(|&b| b == 0).collect();
        let is_node =
            args.iter().any(|a| *a == b"__live-node") && args.iter().rev().nth(1) == Some(&target.as_bytes());
        let stat = std::fs::read_to_string(entry.path().join("stat")).unwrap_or_default();
        let ppid = stat
            .rsplit(')')
            .next()
            .and_then(|s| s.split_whitespace().nth(1))
            .and_then(|p| p.parse::<u32>().ok());
        if is_node && ppid == Some(parent.id()) {
            return Some(entry.file_name().to_string_lossy().to_string());
        }
    }
    None
}

#[test]
fn a_killed_module_process_is_reported_and_the_run_ends_even_an_output() {
    // 15 = SONAR_NAV (inside the system), 22 = DSP_DELIV (an output).
    for (target, name) in [("15", "SONAR_NAV"), ("22", "DSP_DELIV")] {
        let dir = tempfile::tempdir().unwrap();
        let json = dir.path().join("live.json");
        let mut child = spawn_udp(&["--periods", "1000", "--jitter-us", "500"], &json);
        let started = Instant::now();
        let mut killed = false;
        while !killed && started.elapsed() < Duration::from_secs(20) {
            std::thread::sleep(Duration::from_millis(100));
            if let Some(pid) = module_process(&child, target) {
                std::thread::sleep(Duration::from_millis(300));
                killed = Command::new("kill")
                    .args(["-9", &pid])
                    .status()
                    .unwrap()
                    .success();
            }
        }
        assert!(killed, "found and killed the module process");
        // The run ends (it would hang for ever if the DT waited for the dead module).
        let status = child.wait().unwrap();
        assert!(status.success());
        let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let silent = r["not_responding"].as_array().unwrap();
        assert!(silent.iter().any(|s| s[0] == name), "{r}");
        assert!(
            r["verdict"]
                .as_str()
                .unwrap()
                .contains(&format!("module {name} exited")),
            "{r}"
        );
        assert_eq!(r["periods"], 1000);
        assert_eq!(r["addressing_failures"], 0, "{r}");
        assert!(r["failed_chains"].as_array().unwrap().is_empty(), "{r}");
    }
}

#[test]
fn a_frozen_module_process_is_readmitted_when_it_resumes_and_no_alarm_is_raised() {
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("live.json");
    let mut child = spawn_udp(
        &[
            "--periods",
            "3000",
            "--jitter-us",
            "100",
            "--stall-timeout-ms",
            "300",
        ],
        &json,
    );
    // 3 = SINS_NAV, inside the correction loop.
    let started = Instant::now();
    let mut pid = None;
    while pid.is_none() && started.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(100));
        pid = module_process(&child, "3");
    }
    let pid = pid.expect("found the module process");
    std::thread::sleep(Duration::from_millis(300));
    assert!(
        Command::new("kill")
            .args(["-STOP", &pid])
            .status()
            .unwrap()
            .success()
    );
    std::thread::sleep(Duration::from_millis(1500));
    assert!(
        Command::new("kill")
            .args(["-CONT", &pid])
            .status()
            .unwrap()
            .success()
    );
    assert!(child.wait().unwrap().success());
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let o = r["outages"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["module"] == "SINS_NAV")
        .unwrap_or_else(|| panic!("{r}"))
        .clone();
    assert_eq!(o["cause"], "silent", "{r}");
    assert!(o["until"].as_u64().is_some(), "re-admitted: {r}");
    assert_eq!(r["addressing_failures"], 0, "{r}");
    assert!(
        r["verdict"]
            .as_str()
            .unwrap()
            .contains("timing fault: module SINS_NAV"),
        "{r}"
    );
    assert!(r["responses_voided"].as_u64().unwrap() > 0, "{r}");
}

#[test]
fn forged_replayed_and_malformed_datagrams_are_rejected_counted_and_never_acted_on() {
    let dir = tempfile::tempdir().unwrap();
    let key_file = dir.path().join("key");
    let key = Key::generate().unwrap();
    std::fs::write(&key_file, key.to_hex()).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&key_file, std::fs::Permissions::from_mode(0o600)).unwrap();
    }
    let ports = dir.path().join("ports.json");
    let json = dir.path().join("live.json");
    let key_arg = key_file.display().to_string();
    let ports_arg = ports.display().to_string();
    let mut child = spawn_udp(
        &[
            "--periods",
            "600",
            "--jitter-us",
            "300",
            "--key-file",
            &key_arg,
            "--ports-file",
            &ports_arg,
        ],
        &json,
    );
    let started = Instant::now();
    while !ports.exists() && started.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(200));
    let book: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&ports).unwrap()).unwrap();
    let session = book["session"].as_u64().unwrap();
    let dt_port = book["dt"].as_u64().unwrap() as u16;
    let module_ports: Vec<u16> = book["modules"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p.as_u64().unwrap() as u16)
        .collect();
    let sock = UdpSocket::bind("127.0.0.1:0").unwrap();
    let send = |port: u16, bytes: &[u8]| {
        sock.send_to(bytes, ("127.0.0.1", port)).unwrap();
    };
    let body = |m: &Msg| {
        let mut b = Vec::new();
        m.encode(&mut b);
        b
    };
    let wrong = Key::generate().unwrap();
    let stop = body(&Msg::Stop);
    let clock = body(&Msg::Clock(Clock {
        open: u64::MAX,
        events: Vec::new(),
    }));
    let response = body(&Msg::Frame(Frame {
        period: 5,
        items: vec![Item {
            edge: u32::MAX,
            payload: 0.0,
            words: vec![1; 8],
            resets: vec![false; 8],
        }],
        obs: Vec::new(),
    }));
    let header = |from: u32, to: u32, seq: u64, session: u64| Header {
        kind: Kind::Data,
        session,
        from,
        to,
        seq,
    };
    let (mut forged, mut replayed, mut malformed) = (0u64, 0u64, 0u64);
    for round in 0..20u64 {
        for (m, &port) in module_ports.iter().enumerate() {
            let m = m as u32;
            // A forged Stop and a forged Clock "from the DT" (wrong key).
            send(
                port,
                &secure::seal(&wrong, &header(secure::DT, m, 1_000_000 + round, session), &stop),
            );
            send(
                port,
                &secure::seal(&wrong, &header(secure::DT, m, 2_000_000 + round, session), &clock),
            );
            forged += 2;
            // The right key, but a sequence number already delivered: a replay of the DT's first clock.
            send(
                port,
                &secure::seal(&key, &header(secure::DT, m, 0, session), &stop),
            );
            // The right key, another run.
            send(
                port,
                &secure::seal(&key, &header(secure::DT, m, 5 + round, session ^ 1), &stop),
            );
            replayed += 2;
            // Garbage.
            send(port, &[0xAB; 37]);
            malformed += 1;
        }
        // A forged response "from" an output module, and random-header datagrams, to the DT.
        send(
            dt_port,
            &secure::seal(
                &wrong,
                &header(22, secure::DT, 10_000 + round, session),
                &response,
            ),
        );
        forged += 1;
        for k in 0..50u64 {
            let junk: Vec<u8> = (0..64)
                .map(|i| ((i as u64 * 31 + k * 7 + round) % 251) as u8)
                .collect();
            send(dt_port, &junk);
            malformed += 1;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let status = child.wait().unwrap();
    assert!(status.success());
    let r: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_clean(&r);
    assert_eq!(r["periods"], 600);
    let rej = &r["rejected"];
    // Nothing was acted on (the run completed fault-free) and everything was counted. Datagrams that
    // arrived before a receiver bound its book, or after it stopped, may be missing from the counts.
    assert!(
        rej["forged"].as_u64().unwrap() >= forged * 9 / 10,
        "{rej} vs {forged}"
    );
    assert!(
        rej["replayed"].as_u64().unwrap() >= replayed * 9 / 10,
        "{rej} vs {replayed}"
    );
    assert!(
        rej["malformed"].as_u64().unwrap() >= malformed * 9 / 10,
        "{rej} vs {malformed}"
    );
}

#[test]
fn a_key_file_others_can_read_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let key_file = dir.path().join("key");
    std::fs::write(&key_file, Key::generate().unwrap().to_hex()).unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&key_file, std::fs::Permissions::from_mode(0o644)).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_dyndiag"))
            .args(["live", "examples/auv/software.toml", "--key-file"])
            .arg(&key_file)
            .current_dir(repo())
            .output()
            .unwrap();
        assert!(!o.status.success());
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(&key_file.display().to_string()), "{err}");
    }
}
