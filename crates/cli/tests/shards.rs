//! Campaigns on several machines, as a user runs them: `evaluate --shard I/N` N times and `merge`
//! write what one `evaluate` writes (results.json but its timing, and every other file, byte for
//! byte), directly and through the Slurm job-array script of the docs; shards that do not make one
//! campaign are refused, naming the file, and nothing is written.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const BIN: &str = env!("CARGO_BIN_EXE_dyndiag");

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn dyndiag(args: &[&str]) -> Output {
    Command::new(BIN)
        .args(args)
        .current_dir(repo_root())
        .output()
        .expect("run dyndiag")
}

fn ok(o: &Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn failed(o: &Output) -> String {
    assert_eq!(o.status.code(), Some(1), "{}", String::from_utf8_lossy(&o.stdout));
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// results.json up to its timing block (the last field: the only one that depends on the machine).
fn without_timing(dir: &Path) -> String {
    let text = std::fs::read_to_string(dir.join("results.json")).unwrap();
    let at = text.find("\n  \"timing\": {").expect("a timing block");
    text[..at].to_string()
}

/// OUT holds what one `evaluate` wrote into SINGLE: results.json but its timing, and the CSV and
/// both drawings byte for byte.
fn same_campaign(single: &Path, merged: &Path) {
    assert_eq!(without_timing(merged), without_timing(single));
    for f in ["results.csv", "figure3.svg", "banks.svg"] {
        let (a, b) = (
            std::fs::read(single.join(f)).unwrap(),
            std::fs::read(merged.join(f)).unwrap(),
        );
        assert!(a == b, "{f} differs");
    }
}

/// The gravimeter (its seven banks, three tuned) over 6 s runs, as a file of its own.
fn short_gravimeter(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(repo_root().join("examples/auv/gravimeter.toml")).unwrap();
    assert!(text.contains("duration = 60.0"));
    let file = dir.join("gravimeter.toml");
    std::fs::write(&file, text.replace("duration = 60.0", "duration = 6.0")).unwrap();
    file
}

const FLAGS: [&str; 10] = [
    "--runs",
    "3",
    "--fault-free-runs",
    "2",
    "--tuning-runs",
    "2",
    "--fault-sizes",
    "0.1,1.0",
    "--disturbance-scales",
    "0.5",
];

/// `evaluate PLANT FLAGS --out OUT`, plus `extra`.
fn evaluate(plant: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["evaluate", plant];
    args.extend(FLAGS);
    args.extend(extra);
    args.extend(["--out", s(out)]);
    dyndiag(&args)
}

#[test]
fn three_shards_merged_write_what_one_evaluate_writes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let gravimeter = short_gravimeter(d);
    for plant in [
        s(&gravimeter),
        "examples/dc-motor/motor.toml",
        "examples/dc-motor/motor2.toml",
    ] {
        let single = d.join("single");
        ok(&evaluate(plant, &single, &[]));
        let shards: Vec<PathBuf> = (0..3).map(|i| d.join(format!("shard{i}"))).collect();
        for (i, out) in shards.iter().enumerate() {
            let so = ok(&evaluate(
                plant,
                out,
                &["--shard", &format!("{i}/3"), "--threads", "1"],
            ));
            assert!(so.starts_with(&format!("shard {i}/3: runs ")), "{so}");
            // Only the shard's file.
            let names: Vec<String> = std::fs::read_dir(out)
                .unwrap()
                .map(|e| e.unwrap().file_name().into_string().unwrap())
                .collect();
            assert_eq!(names, ["shard.json"], "{plant}");
        }
        // In another order than written; a folder or its shard.json.
        let merged = d.join("merged");
        let so = ok(&dyndiag(&[
            "merge",
            s(&shards[2]),
            s(&shards[0].join("shard.json")),
            s(&shards[1]),
            "--out",
            s(&merged),
        ]));
        assert!(so.contains(", 3 shards: "), "{so}");
        assert!(so.contains("wrote "), "{so}");
        same_campaign(&single, &merged);
        for p in [&single, &merged] {
            std::fs::remove_dir_all(p).unwrap();
        }
    }
}

#[test]
fn shards_that_do_not_make_one_campaign_are_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let plant = "examples/dc-motor/motor.toml";
    let shard = |i: usize, n: usize, seed: &str| {
        let out = d.join(format!("s{i}of{n}seed{seed}"));
        ok(&evaluate(
            plant,
            &out,
            &["--shard", &format!("{i}/{n}"), "--seed", seed],
        ));
        out
    };
    let (a, b, c) = (shard(0, 3, "1"), shard(1, 3, "1"), shard(2, 3, "1"));
    let out = d.join("out");
    let merge = |dirs: &[&Path]| {
        let mut args = vec!["merge"];
        args.extend(dirs.iter().map(|p| s(p)));
        args.extend(["--out", s(&out)]);
        dyndiag(&args)
    };
    // A shard missing.
    let e = failed(&merge(&[&a, &c]));
    assert!(e.contains("shard 1/3 missing"), "{e}");
    // A shard twice.
    let e = failed(&merge(&[&a, &b, &b]));
    assert!(
        e.contains(&format!("{}: shard 1/3 again", s(&b.join("shard.json")))),
        "{e}"
    );
    // A shard of another seed, named with the first file.
    let other = shard(1, 3, "2");
    let e = failed(&merge(&[&a, &other, &c]));
    assert!(
        e.contains(&format!(
            "{}: not a shard of the same campaign as {}: seed 2, against 1",
            s(&other.join("shard.json")),
            s(&a.join("shard.json"))
        )),
        "{e}"
    );
    // A shard of another count.
    let half = shard(1, 2, "1");
    let e = failed(&merge(&[&a, &half, &c]));
    assert!(e.contains("shard count 2, against 3"), "{e}");
    // Results, not a shard; a folder without one.
    let single = d.join("single");
    ok(&evaluate(plant, &single, &[]));
    let e = failed(&merge(&[&a, &single.join("results.json"), &c]));
    assert!(e.contains("results.json: not a campaign shard"), "{e}");
    let e = failed(&merge(&[&a, &single, &c]));
    assert!(e.contains("cannot read") && e.contains("shard.json"), "{e}");
    assert!(!out.exists(), "nothing written");
    // And the three of them do merge.
    ok(&merge(&[&c, &a, &b]));
    same_campaign(&single, &out);
}

#[test]
fn a_shard_out_of_range_is_refused_before_any_work() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for bad in ["3/3", "0/0", "1", "x/2"] {
        let o = evaluate("examples/dc-motor/motor.toml", &out, &["--shard", bad]);
        assert_eq!(o.status.code(), Some(2), "{bad}");
        assert!(String::from_utf8_lossy(&o.stderr).contains("--shard"), "{bad}");
    }
    assert!(!out.exists());
}

/// The Slurm script of the docs, run as Slurm runs it: once per task of its array (the count read
/// from its `#SBATCH --array` line) with the variables Slurm sets, and a stand-in `sbatch` that
/// records the merge job task 0 submits; then that job's command, as Slurm's `--wrap` runs it
/// (with sh). The merged files are what one `evaluate` writes.
#[test]
fn the_slurm_script_of_the_docs_evaluates_every_shard_and_submits_the_merge() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let script = repo_root().join("docs/slurm-evaluate.sh");
    let text = std::fs::read_to_string(&script).unwrap();
    let range = text
        .lines()
        .find_map(|l| l.strip_prefix("#SBATCH --array="))
        .expect("an #SBATCH --array line");
    let (lo, hi) = range.split_once('-').unwrap();
    assert_eq!(lo, "0", "the shards are numbered from 0");
    let count: usize = hi.parse::<usize>().unwrap() + 1;
    // A stand-in for sbatch: its arguments, one per line, then a job id.
    let log = d.join("sbatch.args");
    let sbatch = d.join("sbatch");
    std::fs::write(
        &sbatch,
        format!(
            "#!/bin/sh\nfor a in \"$@\"; do printf '%s\\n' \"$a\"; done >> '{}'\necho 4243\n",
            log.display()
        ),
    )
    .unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&sbatch, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let plant = "examples/dc-motor/motor2.toml";
    let out = d.join("campaign");
    for task in 0..count {
        let mut cmd = Command::new("bash");
        cmd.arg(&script)
            .args([plant, s(&out)])
            .args(FLAGS)
            .current_dir(repo_root())
            .env("DYNDIAG", BIN)
            .env("SBATCH", &sbatch)
            .env("SLURM_ARRAY_JOB_ID", "4242")
            .env("SLURM_ARRAY_TASK_ID", task.to_string())
            .env("SLURM_ARRAY_TASK_COUNT", count.to_string())
            .env("SLURM_ARRAY_TASK_MIN", "0")
            .env("SLURM_ARRAY_TASK_MAX", (count - 1).to_string())
            .env("SLURM_CPUS_PER_TASK", "1")
            .env_remove("SHARDS");
        let so = ok(&cmd.output().unwrap());
        assert!(so.contains(&format!("shard {task}/{count}: runs ")), "{so}");
        assert!(out.join(format!("shards/{task}/shard.json")).is_file());
    }
    // Task 0 alone submitted one job, after every task of the array.
    let args = std::fs::read_to_string(&log).unwrap();
    let args: Vec<&str> = args.lines().collect();
    assert!(args.contains(&"--dependency=afterok:4242"), "{args:?}");
    let wraps: Vec<&str> = args.iter().filter_map(|a| a.strip_prefix("--wrap=")).collect();
    assert_eq!(wraps.len(), 1, "{args:?}");
    let merge = Command::new("sh")
        .args(["-c", wraps[0]])
        .current_dir(repo_root())
        .output()
        .unwrap();
    let so = ok(&merge);
    assert!(so.contains(&format!(", {count} shards: ")), "{so}");
    let single = d.join("single");
    ok(&evaluate(plant, &single, &[]));
    same_campaign(&single, &out.join("results"));
    // A task run again alone, the count given: its shard again, and no second merge job.
    let before = std::fs::read_to_string(&log).unwrap();
    std::fs::remove_dir_all(out.join("shards/3")).unwrap();
    let mut cmd = Command::new("bash");
    cmd.arg(&script)
        .args([plant, s(&out)])
        .args(FLAGS)
        .current_dir(repo_root())
        .env("DYNDIAG", BIN)
        .env("SBATCH", &sbatch)
        .env("SHARDS", count.to_string())
        .env("SLURM_ARRAY_JOB_ID", "4250")
        .env("SLURM_ARRAY_TASK_ID", "3")
        .env("SLURM_ARRAY_TASK_COUNT", "1")
        .env("SLURM_ARRAY_TASK_MIN", "3")
        .env("SLURM_ARRAY_TASK_MAX", "3");
    let so = ok(&cmd.output().unwrap());
    assert!(so.contains(&format!("shard 3/{count}: runs ")), "{so}");
    assert_eq!(std::fs::read_to_string(&log).unwrap(), before);
    ok(&Command::new("sh")
        .args(["-c", wraps[0]])
        .current_dir(repo_root())
        .output()
        .unwrap());
    same_campaign(&single, &out.join("results"));
    // Without SHARDS, an array not numbered 0..N-1 is refused.
    cmd.env_remove("SHARDS");
    let o = cmd.output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("SHARDS=N"));
    // Outside an array the script says so.
    let o = Command::new("bash")
        .arg(&script)
        .args([plant, s(&out)])
        .current_dir(repo_root())
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("Slurm job array"));
}
