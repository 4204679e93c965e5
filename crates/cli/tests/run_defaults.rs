//! `dyndiag run --help` states the defaults a system file's keys have, and they are those of the
//! system reader; the two that differ from the commands' (`evaluate --runs`, `live --transport`)
//! differ as it says, and the live run's others are `live`'s.

use std::process::Command;

use dyndiag_system::spec::defaults;

fn help(command: &str) -> String {
    let o = Command::new(env!("CARGO_BIN_EXE_dyndiag"))
        .args([command, "--help"])
        .output()
        .unwrap();
    assert!(o.status.success());
    String::from_utf8(o.stdout).unwrap()
}

/// The `[default: …]` clap prints for `flag` in `text`.
fn default_of(text: &str, flag: &str) -> String {
    let at = text
        .find(&format!("{flag} <"))
        .unwrap_or_else(|| panic!("{flag}"));
    let rest = &text[at..];
    let d = rest.find("[default: ").unwrap() + 10;
    rest[d..rest[d..].find(']').unwrap() + d].to_string()
}

#[test]
fn run_help_states_the_system_file_defaults() {
    let run = help("run");
    let live = help("live");
    let evaluate = help("evaluate");
    // The same as `live`'s.
    assert_eq!(default_of(&live, "--periods"), defaults::periods().to_string());
    assert_eq!(
        default_of(&live, "--jitter-us"),
        defaults::jitter_us().to_string()
    );
    assert!(run.contains(&format!(
        "live `periods` {} and `jitter_us` {}, as `live`",
        defaults::periods(),
        defaults::jitter_us()
    )));
    // The two that differ, each with the command's value beside it.
    assert_eq!(default_of(&live, "--transport"), "udp");
    assert!(run.contains(&format!(
        "`computing.live.transport` is \"{}\" (`live --transport` is udp",
        defaults::TRANSPORT
    )));
    let runs = default_of(&evaluate, "--runs");
    assert!(run.contains(&format!(
        "`units[i].runs` is {} (`evaluate --runs` is {runs}",
        defaults::RUNS
    )));
}
