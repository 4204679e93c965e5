//! `include/dyndiag.h` is what cbindgen generates from `src/lib.rs` with `cbindgen.toml`, byte for
//! byte: its types, prototypes and constants are those of the `extern "C"` functions, and its comments
//! are their doc comments. With `DYNDIAG_WRITE_HEADER=1` the test writes the generated header instead
//! of failing (then review and commit it).

use std::path::PathBuf;

fn manifest_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn generated_header() -> String {
    let dir = manifest_dir();
    let config = cbindgen::Config::from_file(dir.join("cbindgen.toml")).expect("cbindgen.toml reads");
    let bindings = cbindgen::Builder::new()
        .with_crate(&dir)
        .with_config(config)
        .generate()
        .expect("cbindgen generates the header");
    let mut out = Vec::new();
    bindings.write(&mut out);
    String::from_utf8(out).expect("the header is UTF-8")
}

/// The first line where two texts differ, for the failure message.
fn first_difference(a: &str, b: &str) -> String {
    let (mut la, mut lb) = (a.lines(), b.lines());
    for n in 1.. {
        match (la.next(), lb.next()) {
            (None, None) => return "the texts differ only in line endings".into(),
            (x, y) if x == y => {}
            (x, y) => return format!("line {n}:\n  committed: {x:?}\n  generated: {y:?}"),
        }
    }
    unreachable!()
}

#[test]
fn committed_header_is_what_cbindgen_generates() {
    let path = manifest_dir().join("include/dyndiag.h");
    let generated = generated_header();
    if std::env::var_os("DYNDIAG_WRITE_HEADER").is_some() {
        std::fs::write(&path, &generated).expect("header writes");
        return;
    }
    let committed = std::fs::read_to_string(&path).expect("header reads");
    assert!(
        committed == generated,
        "{} is not what cbindgen generates from src/lib.rs ({}); regenerate it with \
         DYNDIAG_WRITE_HEADER=1 cargo test -p dyndiag-embed-c --release --test header, review and commit",
        path.display(),
        first_difference(&committed, &generated)
    );
}

/// `text` without its C comments (`/* ... */` and `// ...` to the end of the line).
fn without_comments(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(i) = rest.find("/*").into_iter().chain(rest.find("//")).min() {
        out.push_str(&rest[..i]);
        let end = if rest[i..].starts_with("/*") { "*/" } else { "\n" };
        rest = rest[i + 2..]
            .find(end)
            .map_or("", |j| &rest[i + 2 + j + end.len()..]);
        out.push(' ');
    }
    out.push_str(rest);
    out
}

#[test]
fn header_uses_only_fixed_width_types() {
    // Types whose width depends on the target would break the ABI on 32-bit or Windows targets, where
    // the Rust side is the same.
    let code = without_comments(&generated_header());
    assert!(
        code.contains("int64_t dd_core_ins"),
        "comments stripped too much:\n{code}"
    );
    for word in code.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')) {
        assert!(
            !matches!(
                word,
                "long" | "int" | "short" | "unsigned" | "signed" | "uintptr_t" | "intptr_t"
            ),
            "the header declares a target-dependent type `{word}`:\n{code}"
        );
    }
}
