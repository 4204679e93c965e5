//! A run stops at the system file's problems before any level runs, each named by its key and line.

use dyndiag_system::run_system;

fn resolve(name: &str) -> Result<(String, String), String> {
    dyndiag_examples::builtin(name)
        .map(|f| (f.path.to_string(), f.text.to_string()))
        .ok_or_else(|| format!("no {name}"))
}

fn short_system() -> String {
    dyndiag_examples::AUV_SYSTEM
        .text
        .replace("runs = 100", "runs = 4")
        .replace("runs = 200", "runs = 4")
        .replace("periods = 60", "periods = 40")
}

#[test]
fn system_files_are_checked() {
    let e = run_system(
        "s.toml",
        "name = \"x\"\n[computing]\ngraph = \"software.toml\"\nbogus = 1\n",
        &resolve,
        None,
        &|_| {},
        &|_, _| {},
    )
    .err()
    .unwrap();
    assert!(
        e.to_string()
            .starts_with("s.toml:4:1: error: computing.bogus: unknown key"),
        "{e}"
    );
    let text = short_system().replace("host = \"GRAV_RX\"", "host = \"NOPE\"");
    let e = run_system("s.toml", &text, &resolve, None, &|_| {}, &|_, _| {})
        .err()
        .unwrap();
    let e = e.for_key("units[0].host").unwrap();
    assert!(e.to_string().contains("not a module"), "{e}");
    let line = text.lines().position(|l| l.contains("NOPE")).unwrap() + 1;
    assert_eq!(e.line, line);
    let text = short_system().replace("graph = \"software.toml\"", "graph = \"missing.toml\"");
    let e = run_system("s.toml", &text, &resolve, None, &|_| {}, &|_, _| {})
        .err()
        .unwrap();
    assert!(e.for_key("computing.graph").is_some(), "{e}");
    let text = short_system().replace("transport = \"inproc\"", "transport = \"udp\"");
    let e = run_system("s.toml", &text, &resolve, None, &|_| {}, &|_, _| {})
        .err()
        .unwrap();
    assert!(e.for_key("computing.live.transport").is_some(), "{e}");
}
