//! System files: every key checked, with its line, column and key path, all problems at once, and
//! the files they name checked too — all before any level runs.

use std::sync::Mutex;

use dyndiag_system::run::{check_system, run_system};
use dyndiag_system::spec::{SystemErrors, SystemSpec};
use proptest::prelude::*;

const EXAMPLE: &str = dyndiag_examples::AUV_SYSTEM.text;

fn resolve(name: &str) -> Result<(String, String), String> {
    dyndiag_examples::builtin(name)
        .map(|f| (f.path.to_string(), f.text.to_string()))
        .ok_or_else(|| format!("cannot read {name}: no such file"))
}

/// A resolver with the built-in files and some of our own.
fn resolve_with(
    extra: &'static [(&'static str, String)],
) -> impl Fn(&str) -> Result<(String, String), String> {
    move |name: &str| match extra.iter().find(|(n, _)| *n == name) {
        Some((n, t)) => Ok((n.to_string(), t.clone())),
        None => resolve(name),
    }
}

/// The example with `from` (which must occur once) replaced by `to`.
fn edit(from: &str, to: &str) -> String {
    assert_eq!(EXAMPLE.matches(from).count(), 1, "{from:?}");
    EXAMPLE.replacen(from, to, 1)
}

fn line_of(text: &str, needle: &str) -> usize {
    text[..text.find(needle).unwrap_or_else(|| panic!("{needle:?}"))]
        .matches('\n')
        .count()
        + 1
}

/// Check `text`, expecting problems; and check that no level ran.
fn problems(text: &str) -> SystemErrors {
    problems_with(text, &resolve)
}

fn problems_with(text: &str, resolve: dyndiag_system::run::Resolver<'_>) -> SystemErrors {
    let stages = Mutex::new(Vec::new());
    let progress = |s: &str| stages.lock().unwrap().push(s.to_string());
    let e = match run_system("system.toml", text, resolve, None, &progress, &|_, _| {}) {
        Ok(_) => panic!("expected problems"),
        Err(e) => e,
    };
    let stages = stages.into_inner().unwrap();
    assert_eq!(
        stages,
        ["checking the system file and the files it names"],
        "nothing runs before the whole file is checked"
    );
    e
}

/// The problem for `key`: on the line of `needle`, its message containing `message`.
fn assert_problem(e: &SystemErrors, text: &str, key: &str, needle: &str, message: &str) {
    let p = e
        .for_key(key)
        .unwrap_or_else(|| panic!("no problem for {key}; got:\n{e}"));
    assert_eq!(p.line, line_of(text, needle), "{p}");
    assert_eq!(p.file, "system.toml");
    assert!(p.message.contains(message), "{p}");
    assert!(
        p.to_string()
            .starts_with(&format!("system.toml:{}:{}: error: {key}: ", p.line, p.column)),
        "{p}"
    );
}

#[test]
fn the_example_is_valid() {
    let c = check_system("system.toml", EXAMPLE, &resolve, false).unwrap();
    assert_eq!(c.spec.units.len(), 2, "the gravimeter and the paper's regime");
    assert_eq!(c.faults.len(), 1);
    assert_eq!(c.spec.computing.live.as_ref().unwrap().periods, 60);
}

#[test]
fn every_key_s_problem_at_once_with_its_line_and_key() {
    let text = edit("link_dim = 1 ", "link_dim = -1 ")
        .replacen("word_bits = 1 ", "word_bits = \"one\" ", 1)
        .replacen("transport = \"inproc\"", "transport = \"tcp\"", 1)
        .replacen("periods = 60", "periods = 0", 1)
        .replacen("runs = 100 ", "runs = 0 ", 1)
        .replacen("seed = 1\n", "seed = -3\n", 1)
        .replacen("[computing.live]", "[computing.live]\nbogus = true", 1);
    let e = problems(&text);
    assert_problem(
        &e,
        &text,
        "computing.link_dim",
        "link_dim = -1",
        "-1: must be at least 1",
    );
    assert_problem(
        &e,
        &text,
        "computing.word_bits",
        "word_bits = \"one\"",
        "expected an integer, found a string",
    );
    assert_problem(
        &e,
        &text,
        "computing.live.transport",
        "transport = \"tcp\"",
        "expected \"inproc\" or \"udp\"",
    );
    assert_problem(&e, &text, "computing.live.periods", "periods = 0", "at least 1");
    assert_problem(
        &e,
        &text,
        "computing.live.bogus",
        "bogus = true",
        "unknown key `bogus`",
    );
    assert_problem(&e, &text, "units[0].runs", "runs = 0", "at least 1");
    assert_problem(&e, &text, "units[0].seed", "seed = -3", "at least 0");
    assert_eq!(e.0.len(), 7, "{e}");
    // In file order.
    assert!(
        e.0.windows(2)
            .all(|w| (w[0].line, w[0].column) <= (w[1].line, w[1].column))
    );
}

#[test]
fn limits_are_checked_with_the_key_that_asks() {
    let text = edit("periods = 60", "periods = 1000000000000")
        .replacen("jitter_us = 50", "jitter_us = 5000000000", 1)
        .replacen("runs = 100 ", "runs = 1000000000000 ", 1);
    let e = problems(&text);
    assert_problem(
        &e,
        &text,
        "computing.live.periods",
        "periods = 1",
        "more than the limit of 100000000 periods",
    );
    assert_problem(
        &e,
        &text,
        "computing.live.jitter_us",
        "jitter_us = 5",
        "more than the limit of 1000000",
    );
    assert_problem(
        &e,
        &text,
        "units[0].runs",
        "runs = 1",
        "more than the limit of 1000000 runs",
    );
    // An integer TOML cannot hold.
    let text = edit("seed = 1 ", "seed = 99999999999999999999999 ");
    assert!(SystemSpec::parse("system.toml", &text).is_err());
}

#[test]
fn transport_inject_link_dim_and_word_bits_are_checked_before_level_one() {
    let text = edit(
        "inject = [\"lost:SONAR_NAV->KF@20\"]",
        "inject = [\"lost:SONAR_NAV->KF@20\", \"lost:A->B\", 3]",
    );
    let e = problems(&text);
    assert_problem(
        &e,
        &text,
        "computing.live.inject[2]",
        "inject = [",
        "expected a string",
    );
    let text = edit(
        "inject = [\"lost:SONAR_NAV->KF@20\"]",
        "inject = [\"lost:SONAR_NAV->KF@20\", \"lost:A->B\"]",
    );
    let e = problems(&text);
    assert_problem(
        &e,
        &text,
        "computing.live.inject[1]",
        "inject = [",
        "unknown module \"A\"",
    );
    let text = edit("word_bits = 1 ", "word_bits = 3 ").replacen("link_dim = 1 ", "link_dim = 4 ", 1);
    let e = problems(&text);
    assert_problem(
        &e,
        &text,
        "computing.word_bits",
        "word_bits = 3",
        "must divide the link dimension",
    );
    let text = edit("transport = \"inproc\"", "transport = \"udp\"");
    let e = problems(&text);
    assert_problem(
        &e,
        &text,
        "computing.live.transport",
        "transport = \"udp\"",
        "not available here",
    );
}

static CHAIN: std::sync::LazyLock<Vec<(&'static str, String)>> = std::sync::LazyLock::new(|| {
    let n = 25_000;
    let edges: Vec<String> = (0..n - 1)
        .map(|i| format!("[\"M{i}\", \"M{}\"]", i + 1))
        .collect();
    let bad_graph = "inputs = [\"A\"]\noutputs = [\"C\"]\nedges = [[\"A\", \"B\"], [\"B\", \"B\"], [\"B\", \"C\"], [\"D\", \"E\"]]\n";
    let plant = dyndiag_examples::builtin("gravimeter.toml").unwrap().text;
    vec![
        (
            "chain.toml",
            format!(
                "inputs = [\"M0\"]\noutputs = [\"M{}\"]\nedges = [{}]\n",
                n - 1,
                edges.join(", ")
            ),
        ),
        ("bad-graph.toml", bad_graph.to_string()),
        ("neg.toml", plant.replace("Ke = \"+10%\"", "Ke = \"-10%\"")),
        (
            "unobservable.toml",
            plant.replace("H = [1, 0, 0, 0]", "H = [0, 0, 0, 1]"),
        ),
        (
            "long.toml",
            plant.replace("duration = 60.0 ", "duration = 999999.0 "),
        ),
        ("typo.toml", plant.replace("[noise]", "[nosie]")),
    ]
});

fn resolver() -> impl Fn(&str) -> Result<(String, String), String> {
    resolve_with(CHAIN.as_slice())
}

#[test]
fn the_files_named_are_checked_with_their_own_lines() {
    let r = resolver();
    // A graph with several problems: all of them, under the key that names it.
    let text = edit("graph = \"software.toml\"", "graph = \"bad-graph.toml\"");
    let e = problems_with(&text, &r);
    assert_problem(
        &e,
        &text,
        "computing.graph",
        "graph = \"bad-graph",
        "the graph bad-graph.toml has problems:",
    );
    let m = &e.for_key("computing.graph").unwrap().message;
    assert!(
        m.contains("bad-graph.toml:3:")
            && m.contains("self-loop")
            && m.contains("lies on no input→output walk"),
        "{m}"
    );
    // A graph whose chain is beyond the parallel model's limits (10⁹ faults): refused, not synthesised.
    let text = edit("graph = \"software.toml\"", "graph = \"chain.toml\"").replacen(
        "host = \"GRAV_RX\"",
        "host = \"M5\"",
        1,
    );
    let t0 = std::time::Instant::now();
    let e = problems_with(&text, &r);
    assert!(t0.elapsed().as_secs() < 20);
    assert_problem(
        &e,
        &text,
        "computing.link_dim",
        "link_dim = 1",
        "chain 0: 25000 links with d = 1, q = 1 have 1250075002 faults",
    );
    // Plants: unreadable, invalid, too long, a fault size the grid asks for, a bank that cannot be
    // designed — every unit's problem at once, each naming the plant file's line.
    let units = [
        "typo.toml",
        "long.toml",
        "neg.toml",
        "unobservable.toml",
        "missing.toml",
    ]
    .iter()
    .map(|p| format!("\n[[units]]\nplant = \"{p}\"\nhost = \"GRAV_RX\"\nruns = 2\n"))
    .collect::<String>();
    let text = format!("{EXAMPLE}{units}");
    let e = problems_with(&text, &r);
    // The added units are numbered after the example's own: unit(1) is the first added.
    let base = EXAMPLE.matches("[[units]]").count();
    let unit = |i: usize| {
        let i = base - 1 + i;
        e.for_key(&format!("units[{i}].plant"))
            .unwrap_or_else(|| panic!("units[{i}]: {e}"))
    };
    assert!(
        unit(1).message.contains("typo.toml:") && unit(1).message.contains("nosie"),
        "{}",
        unit(1)
    );
    assert!(
        unit(2).message.contains("long.toml:111:") && unit(2).message.contains("limit of 10000000"),
        "{}",
        unit(2)
    );
    assert!(
        unit(3).message.contains("neg.toml:104:") && unit(3).message.contains("faults[0].deviations.Ke"),
        "{}",
        unit(3)
    );
    assert!(
        unit(4).message.contains("unobservable.toml:")
            && unit(4).message.contains("banks[0]")
            && unit(4).message.contains("not observable"),
        "{}",
        unit(4)
    );
    assert!(
        unit(5).message.contains("cannot read missing.toml"),
        "{}",
        unit(5)
    );
    // The observability text is said once, not twice.
    assert_eq!(
        unit(4).message.matches("is not observable").count(),
        1,
        "{}",
        unit(4)
    );
    for i in 1..=5 {
        assert_eq!(
            unit(i).line,
            line_of(
                &text,
                &format!(
                    "plant = \"{}\"",
                    [
                        "",
                        "typo.toml",
                        "long.toml",
                        "neg.toml",
                        "unobservable.toml",
                        "missing.toml"
                    ][i]
                )
            )
        );
    }
}

#[test]
fn syntax_errors_are_located() {
    let text = edit("periods = 60", "periods = = 60");
    let e = SystemSpec::parse("system.toml", &text).unwrap_err();
    assert_eq!(e.0[0].line, line_of(&text, "periods = = 60"));
    assert!(
        e.0[0].key.is_empty() && e.0[0].message.starts_with("TOML syntax"),
        "{e}"
    );
    let e = SystemSpec::parse("system.toml", "").unwrap_err();
    assert!(
        e.for_key("name").is_some() && e.for_key("computing").is_some(),
        "{e}"
    );
}

#[test]
fn keys_left_out_get_the_commands_defaults_but_runs_and_transport() {
    use dyndiag_system::spec::defaults;
    let text = "name = \"x\"\n[computing]\ngraph = \"software.toml\"\n[computing.live]\n[[units]]\nplant = \"gravimeter.toml\"\nhost = \"GRAV_RX\"\n";
    let spec = SystemSpec::parse("system.toml", text).unwrap();
    let live = spec.computing.live.as_ref().unwrap();
    let cli = dyndiag_live::live::LiveConfig::default();
    // The same as `dyndiag live`'s.
    assert_eq!((live.periods, live.jitter_us), (cli.periods, cli.jitter_us));
    assert_eq!((live.periods, live.jitter_us), (200, 200));
    // Deliberately not: threads, no processes or ports; half of `dyndiag evaluate`'s runs.
    assert_eq!(live.transport, defaults::TRANSPORT);
    assert_eq!(live.transport, "inproc");
    assert_eq!(spec.units[0].runs, defaults::RUNS);
    assert_eq!(
        2 * defaults::RUNS,
        dyndiag_campaign::CampaignOptions::default().runs
    );
    assert_eq!(
        (
            spec.computing.link_dim,
            spec.computing.word_bits,
            spec.computing.seed
        ),
        (1, 1, 1)
    );
    assert_eq!(spec.units[0].seed, 1);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]
    /// Reading never panics: arbitrary text, and random edits of the example.
    #[test]
    fn the_reader_never_panics(junk in any::<String>(), cut in any::<prop::sample::Index>(), len in 0usize..12, insert in "[\\[\\]{}\"=,.a-z0-9 \\n-]{0,8}") {
        let _ = SystemSpec::parse("j.toml", &junk);
        let chars: Vec<char> = EXAMPLE.chars().collect();
        let i = cut.index(chars.len());
        let mut edited = chars.clone();
        edited.splice(i..(i + len).min(chars.len()), insert.chars());
        let edited: String = edited.into_iter().collect();
        if let Err(e) = SystemSpec::parse("e.toml", &edited) {
            prop_assert!(!e.0.is_empty());
            for p in e.iter() {
                prop_assert!(p.line >= 1 && p.line <= edited.lines().count().max(1) + 1, "{}", p);
            }
        }
    }

    /// Every value in range is read as written; every value out of range is refused at its key.
    #[test]
    fn values_are_read_as_written_or_refused_at_their_key(
        link_dim in -3i64..70, periods in -2i64..200_000_000, runs in -2i64..2_000_000, seed in any::<i64>()
    ) {
        let text = edit("link_dim = 1 ", &format!("link_dim = {link_dim} "))
            .replacen("periods = 60", &format!("periods = {periods}"), 1)
            .replacen("runs = 100 ", &format!("runs = {runs} "), 1)
            .replacen("seed = 1\n", &format!("seed = {seed}\n"), 1);
        let ok_dim = (1..=64).contains(&link_dim);
        let ok_periods = (1..=100_000_000).contains(&periods);
        let ok_runs = (1..=1_000_000).contains(&runs);
        let ok_seed = seed >= 0;
        match SystemSpec::parse("s.toml", &text) {
            Ok(s) => {
                prop_assert!(ok_dim && ok_periods && ok_runs && ok_seed);
                prop_assert_eq!(s.computing.link_dim as i64, link_dim);
                prop_assert_eq!(s.computing.live.unwrap().periods as i64, periods);
                prop_assert_eq!(s.units[0].runs as i64, runs);
                prop_assert_eq!(s.units[0].seed as i64, seed);
            }
            Err(e) => {
                prop_assert_eq!(e.for_key("computing.link_dim").is_some(), !ok_dim);
                prop_assert_eq!(e.for_key("computing.live.periods").is_some(), !ok_periods);
                prop_assert_eq!(e.for_key("units[0].runs").is_some(), !ok_runs);
                prop_assert_eq!(e.for_key("units[0].seed").is_some(), !ok_seed);
            }
        }
    }
}
