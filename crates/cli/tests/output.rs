//! The rules every output follows (docs/outputs.md), checked on the real binary: regular files are
//! replaced atomically with their mode kept, devices and FIFOs are written in place, symlinks are
//! followed, an output that is an input is refused before any work, and `--out DIR` is swapped in
//! whole or not at all.
#![cfg(unix)]

use std::collections::BTreeMap;
use std::fs;
use std::os::unix::fs::{FileTypeExt, MetadataExt, PermissionsExt};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn example(name: &str) -> PathBuf {
    repo_root().join("examples/auv").join(name)
}

/// Run dyndiag in `dir` with `env` set.
fn dyndiag_in(dir: &Path, env: &[(&str, &str)], args: &[&str]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_dyndiag"));
    c.args(args).current_dir(dir);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run dyndiag")
}

fn dyndiag(dir: &Path, args: &[&str]) -> Output {
    dyndiag_in(dir, &[], args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", stderr(o));
}

/// The names in `dir` that look like leftovers of an output (temporary files, staging or old
/// folders).
fn leftovers(dir: &Path) -> Vec<String> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-") || n.contains(".staging-") || n.contains(".old-"))
        .collect()
}

/// Everything about a folder tree that a write could change: per entry, its inode, mode and
/// content (a symlink's target for a link).
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, (u64, u32, Vec<u8>)> {
    let mut out = BTreeMap::new();
    let m = fs::symlink_metadata(dir).unwrap();
    out.insert(PathBuf::new(), (m.ino(), m.mode(), Vec::new()));
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, (u64, u32, Vec<u8>)>) {
        for e in fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            let m = fs::symlink_metadata(&p).unwrap();
            let content = if m.file_type().is_symlink() {
                fs::read_link(&p).unwrap().into_os_string().into_encoded_bytes()
            } else if m.is_dir() {
                walk(root, &p, out);
                Vec::new()
            } else {
                fs::read(&p).unwrap()
            };
            out.insert(
                p.strip_prefix(root).unwrap().to_path_buf(),
                (m.ino(), m.mode(), content),
            );
        }
    }
    walk(dir, dir, &mut out);
    out
}

fn is_paths_json(bytes: &[u8]) -> bool {
    serde_json::from_slice::<serde_json::Value>(bytes).is_ok_and(|v| v["format"] == "dyndiag.paths.v1")
}

/// A quick campaign: two runs of every kind at one cell.
const EVALUATE: [&str; 12] = [
    "--runs",
    "2",
    "--fault-free-runs",
    "2",
    "--tuning-runs",
    "2",
    "--fault-sizes",
    "0.5",
    "--disturbance-scales",
    "0.5",
    "--threads",
    "2",
];

fn evaluate(dir: &Path, env: &[(&str, &str)], seed: &str, out: &Path) -> Output {
    let plant = example("gravimeter.toml");
    let mut args = vec!["evaluate", plant.to_str().unwrap()];
    args.extend(EVALUATE);
    args.extend(["--seed", seed, "--out", out.to_str().unwrap()]);
    dyndiag_in(dir, env, &args)
}

const RESULT_FILES: [&str; 4] = ["results.json", "results.csv", "figure3.svg", "banks.svg"];

#[test]
fn a_regular_file_is_replaced_with_the_new_content_and_its_permissions_kept() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.json");
    fs::write(&out, "old").unwrap();
    fs::set_permissions(&out, fs::Permissions::from_mode(0o640)).unwrap();
    let graph = example("software.toml");
    ok(&dyndiag(
        dir.path(),
        &["paths", graph.to_str().unwrap(), "--json", out.to_str().unwrap()],
    ));
    assert!(is_paths_json(&fs::read(&out).unwrap()));
    let m = fs::symlink_metadata(&out).unwrap();
    assert!(m.file_type().is_file());
    assert_eq!(m.mode() & 0o7777, 0o640);
    assert_eq!(leftovers(dir.path()), Vec::<String>::new());
}

#[test]
fn dev_null_stays_a_character_device() {
    let null = Path::new("/dev/null");
    let before = fs::symlink_metadata(null).unwrap();
    assert!(before.file_type().is_char_device());
    let dir = tempfile::tempdir().unwrap();
    let graph = example("software.toml");
    for cmd in ["paths", "synth"] {
        ok(&dyndiag(
            dir.path(),
            &[cmd, graph.to_str().unwrap(), "--json", "/dev/null"],
        ));
    }
    let after = fs::symlink_metadata(null).unwrap();
    assert!(after.file_type().is_char_device());
    assert_eq!(
        (after.ino(), after.rdev(), after.mode()),
        (before.ino(), before.rdev(), before.mode())
    );
}

#[test]
fn a_fifo_receives_the_bytes_and_stays_a_fifo() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("out.fifo");
    let made = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(made.success());
    // The reader waits for a writer; a FIFO replaced by a file would leave it waiting for ever, so
    // it answers through a channel read with a timeout.
    let (tx, rx) = std::sync::mpsc::channel();
    {
        let fifo = fifo.clone();
        std::thread::spawn(move || tx.send(fs::read(&fifo).unwrap()));
    }
    let graph = example("software.toml");
    ok(&dyndiag(
        dir.path(),
        &["paths", graph.to_str().unwrap(), "--json", fifo.to_str().unwrap()],
    ));
    let bytes = rx
        .recv_timeout(Duration::from_secs(60))
        .expect("the FIFO's reader got the bytes");
    assert!(is_paths_json(&bytes), "{}", String::from_utf8_lossy(&bytes));
    assert!(fs::symlink_metadata(&fifo).unwrap().file_type().is_fifo());
    assert_eq!(leftovers(dir.path()), Vec::<String>::new());
}

#[test]
fn a_symlink_stays_a_symlink_and_its_target_gets_the_content() {
    let dir = tempfile::tempdir().unwrap();
    fs::create_dir(dir.path().join("t")).unwrap();
    let target = dir.path().join("t/real.json");
    fs::write(&target, "old").unwrap();
    fs::set_permissions(&target, fs::Permissions::from_mode(0o600)).unwrap();
    let link = dir.path().join("out.json");
    std::os::unix::fs::symlink("t/real.json", &link).unwrap();
    let graph = example("software.toml");
    ok(&dyndiag(
        dir.path(),
        &["paths", graph.to_str().unwrap(), "--json", link.to_str().unwrap()],
    ));
    assert!(fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
    assert_eq!(fs::read_link(&link).unwrap(), Path::new("t/real.json"));
    assert!(is_paths_json(&fs::read(&target).unwrap()));
    assert_eq!(fs::metadata(&target).unwrap().mode() & 0o7777, 0o600);
    // The temporary file was made next to the target, and is gone.
    assert_eq!(leftovers(dir.path()), Vec::<String>::new());
    assert_eq!(leftovers(&dir.path().join("t")), Vec::<String>::new());
}

#[test]
fn a_dangling_symlink_gets_its_target_created() {
    let dir = tempfile::tempdir().unwrap();
    fs::create_dir(dir.path().join("t")).unwrap();
    let link = dir.path().join("out.json");
    std::os::unix::fs::symlink("t/new.json", &link).unwrap();
    let graph = example("software.toml");
    ok(&dyndiag(
        dir.path(),
        &["paths", graph.to_str().unwrap(), "--json", "out.json"],
    ));
    assert!(fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
    assert!(is_paths_json(&fs::read(dir.path().join("t/new.json")).unwrap()));
}

/// `args` (run in `dir`) must fail with exit code 1 naming `out` and `input`, leaving every file of
/// `dir` as it was.
fn refused(dir: &Path, args: &[&str], out: &str, input: &str) {
    let before = snapshot(dir);
    let o = dyndiag(dir, args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{args:?}: {e}");
    assert!(e.contains(&format!("refusing to write {out}")), "{args:?}: {e}");
    assert!(e.contains(input), "{args:?}: {e}");
    assert_eq!(snapshot(dir), before, "{args:?} changed a file");
}

#[test]
fn an_output_that_is_an_input_is_refused_and_the_input_kept() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fs::copy(example("software.toml"), d.join("g.toml")).unwrap();
    fs::copy(example("gravimeter.toml"), d.join("p.toml")).unwrap();
    ok(&dyndiag(d, &["synth", "g.toml", "--json", "m.json"]));
    let same = "it is the same file as the input";
    refused(d, &["paths", "g.toml", "--json", "g.toml"], "g.toml", same);
    refused(d, &["synth", "g.toml", "--json", "g.toml"], "g.toml", same);
    refused(d, &["verify", "m.json", "--json", "m.json"], "m.json", same);
    refused(
        d,
        &["localise", "m.json", "--failed", "0", "--json", "m.json"],
        "m.json",
        same,
    );
    refused(d, &["render", "m.json", "--svg", "m.json"], "m.json", same);
    refused(
        d,
        &["render", "g.toml", "--svg", "x.svg", "--dot", "g.toml"],
        "g.toml",
        same,
    );
    refused(d, &["simulate", "p.toml", "--csv", "p.toml"], "p.toml", same);
    refused(
        d,
        &["design", "p.toml", "--optimise", "--json", "p.toml"],
        "p.toml",
        same,
    );
    refused(
        d,
        &["live", "g.toml", "--transport", "lockstep", "--json", "g.toml"],
        "g.toml",
        same,
    );
    // The same file under another name: a hard link, a symlink (either way round).
    fs::hard_link(d.join("g.toml"), d.join("hard.toml")).unwrap();
    refused(
        d,
        &["paths", "g.toml", "--json", "hard.toml"],
        "hard.toml",
        "the input g.toml",
    );
    std::os::unix::fs::symlink("g.toml", d.join("link.toml")).unwrap();
    refused(
        d,
        &["paths", "g.toml", "--json", "link.toml"],
        "link.toml",
        "the input g.toml",
    );
    refused(
        d,
        &["paths", "link.toml", "--json", "g.toml"],
        "g.toml",
        "the input link.toml",
    );
    // Also when the output is standard output too (`--json g.toml >> g.toml`).
    let o = Command::new(env!("CARGO_BIN_EXE_dyndiag"))
        .args(["paths", "g.toml", "--json", "g.toml"])
        .current_dir(d)
        .stdout(
            fs::OpenOptions::new()
                .append(true)
                .open(d.join("g.toml"))
                .unwrap(),
        )
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("refusing to write g.toml"), "{}", stderr(&o));
    let original = fs::read(example("software.toml")).unwrap();
    assert_eq!(fs::read(d.join("g.toml")).unwrap(), original);
}

#[test]
fn a_path_that_is_standard_output_is_written_through_it() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.txt");
    let graph = example("software.toml");
    // `dyndiag paths g.toml --json out.txt > out.txt`: the table, then the JSON, both kept.
    let o = Command::new(env!("CARGO_BIN_EXE_dyndiag"))
        .args(["paths", graph.to_str().unwrap(), "--json", out.to_str().unwrap()])
        .stdout(fs::File::create(&out).unwrap())
        .output()
        .unwrap();
    ok(&o);
    let text = fs::read_to_string(&out).unwrap();
    let json = text.find("{\n").expect("the JSON follows the table");
    assert!(text[..json].contains("paths cover all"), "{text}");
    assert!(is_paths_json(&text.as_bytes()[json..]), "{text}");
    assert_eq!(leftovers(dir.path()), Vec::<String>::new());
}

#[test]
fn two_outputs_that_are_one_file_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fs::copy(example("software.toml"), d.join("g.toml")).unwrap();
    refused(
        d,
        &["render", "g.toml", "--svg", "a.out", "--dot", "a.out"],
        "a.out and a.out",
        "they are the same file",
    );
    assert!(!d.join("a.out").exists());
    fs::write(d.join("b.out"), "mine").unwrap();
    std::os::unix::fs::symlink("b.out", d.join("c.out")).unwrap();
    refused(
        d,
        &["render", "g.toml", "--svg", "b.out", "--dot", "c.out"],
        "b.out and c.out",
        "they are the same file",
    );
    refused(
        d,
        &["render", "g.toml", "--svg", "-", "--dot", "-"],
        "- and -",
        "both go to standard output",
    );
}

#[test]
fn an_output_folder_holding_an_input_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // The plant file is the folder's results.csv: refused at once, not after a long campaign.
    fs::create_dir(d.join("ev")).unwrap();
    fs::copy(example("gravimeter.toml"), d.join("ev/results.csv")).unwrap();
    let started = Instant::now();
    refused(
        d,
        &["evaluate", "ev/results.csv", "--runs", "100000", "--out", "ev"],
        "ev/results.csv",
        "the input ev/results.csv",
    );
    assert!(started.elapsed() < Duration::from_secs(10));
    // A system whose graph is the report folder's report.md.
    fs::create_dir(d.join("rep")).unwrap();
    fs::copy(example("software.toml"), d.join("rep/report.md")).unwrap();
    fs::copy(example("gravimeter.toml"), d.join("gravimeter.toml")).unwrap();
    fs::copy(example("gravimeter-paper.toml"), d.join("gravimeter-paper.toml")).unwrap();
    let system = fs::read_to_string(example("system.toml"))
        .unwrap()
        .replace("\"software.toml\"", "\"rep/report.md\"");
    assert!(system.contains("rep/report.md"));
    fs::write(d.join("system.toml"), system).unwrap();
    refused(
        d,
        &["run", "system.toml", "--out", "rep"],
        "rep/report.md",
        "the input rep/report.md",
    );
}

#[test]
fn an_output_folder_that_cannot_be_replaced_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    fs::write(d.join("afile"), "mine").unwrap();
    let o = evaluate(d, &[], "1", &d.join("afile"));
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("exists and is not a folder"),
        "{}",
        stderr(&o)
    );
    assert_eq!(fs::read(d.join("afile")).unwrap(), b"mine");
    // The current folder is replaced as a whole: refused.
    fs::create_dir(d.join("here")).unwrap();
    fs::write(d.join("here/notes.txt"), "mine").unwrap();
    let o = evaluate(&d.join("here"), &[], "1", Path::new("."));
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("current folder"), "{}", stderr(&o));
    assert_eq!(
        fs::read_dir(d.join("here")).unwrap().count(),
        1,
        "nothing written"
    );
}

#[test]
fn a_failure_while_writing_an_output_folder_leaves_it_as_it_was() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("eval");
    ok(&evaluate(d, &[], "1", &out));
    fs::write(out.join("notes.txt"), "mine").unwrap();
    let before = snapshot(&out);
    for after in ["0", "2", "3"] {
        // Test-only fault injection: the (N+1)-th file written into the staging folder fails.
        let o = evaluate(d, &[("DYNDIAG_TEST_FAIL_STAGED_WRITE_AFTER", after)], "2", &out);
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert!(stderr(&o).contains("is left as it was"), "{}", stderr(&o));
        assert_eq!(snapshot(&out), before, "failing after {after} files");
        assert_eq!(leftovers(d), Vec::<String>::new());
    }
    // A folder that does not exist yet stays absent.
    let fresh = d.join("fresh");
    let o = evaluate(d, &[("DYNDIAG_TEST_FAIL_STAGED_WRITE_AFTER", "1")], "2", &fresh);
    assert_eq!(o.status.code(), Some(1));
    assert!(!fresh.exists());
    assert_eq!(leftovers(d), Vec::<String>::new());
}

#[test]
fn a_successful_run_replaces_the_previous_files_and_keeps_the_users() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = d.join("eval");
    fs::create_dir_all(out.join("sub")).unwrap();
    for f in RESULT_FILES {
        fs::write(out.join(f), "previous run").unwrap();
    }
    fs::write(out.join("notes.txt"), "mine").unwrap();
    fs::write(out.join("sub/data.txt"), "mine too").unwrap();
    std::os::unix::fs::symlink("notes.txt", out.join("notes.link")).unwrap();
    fs::set_permissions(&out, fs::Permissions::from_mode(0o750)).unwrap();
    ok(&evaluate(d, &[], "1", &out));
    for f in RESULT_FILES {
        let text = fs::read_to_string(out.join(f)).unwrap();
        assert_ne!(text, "previous run", "{f}");
        assert!(!text.is_empty(), "{f}");
    }
    let v: serde_json::Value =
        serde_json::from_str(&fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    assert_eq!(v["format"], "dyndiag.evaluation.v2");
    assert_eq!(fs::read(out.join("notes.txt")).unwrap(), b"mine");
    assert_eq!(fs::read(out.join("sub/data.txt")).unwrap(), b"mine too");
    assert_eq!(
        fs::read_link(out.join("notes.link")).unwrap(),
        Path::new("notes.txt")
    );
    assert_eq!(fs::metadata(&out).unwrap().mode() & 0o7777, 0o750);
    assert_eq!(leftovers(d), Vec::<String>::new());
    // Again, through a symlink to the folder: the folder is replaced, the link kept.
    let link = d.join("eval.link");
    std::os::unix::fs::symlink("eval", &link).unwrap();
    let before = fs::read(out.join("results.csv")).unwrap();
    ok(&evaluate(d, &[], "3", &link));
    assert!(fs::symlink_metadata(&link).unwrap().file_type().is_symlink());
    assert_ne!(fs::read(out.join("results.csv")).unwrap(), before);
    assert_eq!(fs::read(out.join("notes.txt")).unwrap(), b"mine");
    assert_eq!(leftovers(d), Vec::<String>::new());
}

#[test]
fn simulate_streams_its_csv_through_the_same_rules() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let plant = example("gravimeter.toml");
    let args = |csv: &str| {
        vec![
            "simulate".to_string(),
            plant.display().to_string(),
            "--duration".into(),
            "2".into(),
            "--csv".into(),
            csv.to_string(),
        ]
    };
    let run = |csv: &str| {
        let a = args(csv);
        dyndiag(d, &a.iter().map(String::as_str).collect::<Vec<_>>())
    };
    ok(&run("a.csv"));
    let a = fs::read(d.join("a.csv")).unwrap();
    assert!(a.starts_with(b"t,u,y,"));
    // Over an existing file, through a symlink, and to standard output: the same bytes.
    fs::write(d.join("b.csv"), "old").unwrap();
    std::os::unix::fs::symlink("b.csv", d.join("b.link")).unwrap();
    ok(&run("b.link"));
    assert_eq!(fs::read(d.join("b.csv")).unwrap(), a);
    let o = run("-");
    ok(&o);
    assert!(o.stdout.starts_with(&a));
    assert_eq!(leftovers(d), Vec::<String>::new());
}
